# close_drawer: take the drawer's handle from above (fingers closing along x), slide it closed, let go, back off.
version: 1
arrange:
  part: {pose: flat, support: drawer_floor}
  drawer: open
segments:
  - skill: close_drawer
    steps:
      - move: {label: approach, frame: drawer.handle, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0], approach: 0.08}
      - move: {label: grasp handle, frame: drawer.handle, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - grasp
      - move: {label: slide, frame: drawer.handle, state: closed, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - release
      - move: {label: retreat, frame: drawer.handle, orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0], approach: 0.08}
      - scan_pose
