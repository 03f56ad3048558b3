# open_drawer: take the drawer's handle from above (fingers closing along x), slide it open, let go, back off.
version: 1
arrange:
  part: {pose: flat, support: tray}
  drawer: closed
segments:
  - skill: open_drawer
    steps:
      - move: {label: approach, frame: drawer.handle, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0], approach: 0.08}
      - move: {label: grasp handle, frame: drawer.handle, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - grasp
      - move: {label: slide, frame: drawer.handle, state: open, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - release
      - move: {label: retreat, frame: drawer.handle, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0], approach: 0.08}
      - scan_pose
