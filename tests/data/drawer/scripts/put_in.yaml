# put_in: the part from the tray into the open drawer.
version: 1
arrange:
  part: {pose: flat, support: tray}
  drawer: open
segments:
  - skill: put_in
    steps:
      - move: {label: approach, frame: part, orientation: [1, 0, 0, 0], approach: 0.10}
      - move: {label: grasp, frame: part, orientation: [1, 0, 0, 0]}
      - grasp
      - move: {label: lift, frame: tray, position: [0, 0, 0.15], orientation: [1, 0, 0, 0]}
      - move: {label: above the drawer, frame: drawer_marker, position: [0, 0, 0.15], orientation: [1, 0, 0, 0]}
      - move: {label: lower, frame: drawer_marker, position: [0, 0, 0.017], orientation: [1, 0, 0, 0]}
      - release
      - move: {label: retreat, frame: drawer_marker, position: [0, 0, 0.017], orientation: [1, 0, 0, 0], approach: 0.10}
      - scan_pose
