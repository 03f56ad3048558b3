# take_out: the part from the open drawer onto the tray.
version: 1
arrange:
  drawer: open
  part: {pose: flat, support: drawer_floor}
segments:
  - skill: take_out
    steps:
      - move: {label: approach, frame: part, orientation: [1, 0, 0, 0], approach: 0.10}
      - move: {label: grasp, frame: part, orientation: [1, 0, 0, 0]}
      - grasp
      - move: {label: lift, frame: drawer_marker, position: [0, 0, 0.15], orientation: [1, 0, 0, 0]}
      - move: {label: above the tray, frame: tray, position: [0, 0, 0.15], orientation: [1, 0, 0, 0]}
      - move: {label: lower, frame: tray, position: [0, 0, 0.027], orientation: [1, 0, 0, 0]}
      - release
      - move: {label: retreat, frame: tray, position: [0, 0, 0.027], orientation: [1, 0, 0, 0], approach: 0.10}
      - scan_pose
