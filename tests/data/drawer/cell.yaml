# A cabinet with a sliding drawer, a tray and one part (tests/test_drawer.py): the part rests on the
# drawer's floor and moves with it. World frame = robot base, z up, the table top at z = 0.
version: 2
name: drawer
arm:
  robot: built-in
  tcp_site: tcp
  scan_pose: {position: [0.42, 0.0, 0.45], orientation: [1.0, 0.0, 0.0, 0.0]}
fixtures:
  table:
    boxes: [{name: table, min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0], rgba: [0.72, 0.68, 0.6, 1]}]
  cabinet:              # open at the front (x = 0.46, facing the arm); the closed drawer is under its top
    boxes:
      - {name: cabinet_top, min: [0.46, 0.05, 0.10], max: [0.70, 0.27, 0.11], rgba: [0.55, 0.45, 0.35, 0.6]}
      - {name: cabinet_left, min: [0.46, 0.05, 0.0], max: [0.70, 0.06, 0.10], rgba: [0.55, 0.45, 0.35, 1]}
      - {name: cabinet_right, min: [0.46, 0.26, 0.0], max: [0.70, 0.27, 0.10], rgba: [0.55, 0.45, 0.35, 1]}
      - {name: cabinet_back, min: [0.69, 0.06, 0.0], max: [0.70, 0.26, 0.10], rgba: [0.55, 0.45, 0.35, 1]}
  tray:
    position: [0.42, -0.20, 0.01]
    publish: true
    boxes: [{name: tray, size: [0.14, 0.14, 0.02], rgba: [0.25, 0.4, 0.6, 1]}]
objects:
  part:                 # a 40 x 40 x 30 mm block
    box: [0.04, 0.04, 0.03]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, support: tray}
    rgba: [0.85, 0.2, 0.2, 1]
articulations:
  drawer:
    # Slides out towards the arm (world -x) by 16 cm: open, its floor's middle is clear of the cabinet's top.
    # Its frame (the marker) is the middle of the floor's top face, 12 mm above the table (it runs free of it).
    joint: slide
    axis: [-1, 0, 0]
    limits: [0.0, 0.16]
    position: [0.58, 0.16, 0.012]
    states: {closed: 0.0, open: 0.16}
    start: closed
    marker: drawer_marker
    # A vertical peg 19 cm in front of the floor's middle, taken from above, the fingers closing along x.
    handle: {position: [-0.19, 0.0, 0.06], radius: 0.008, length: 0.04, axis: [0, 0, 1]}
    boxes:
      - {name: drawer_floor, size: [0.20, 0.16, 0.01], position: [0, 0, -0.005], rgba: [0.8, 0.7, 0.5, 1]}
      - {name: drawer_front, min: [-0.11, -0.09, -0.01], max: [-0.10, 0.09, 0.07], rgba: [0.8, 0.7, 0.5, 1]}
      - {name: drawer_back, min: [0.095, -0.09, -0.01], max: [0.105, 0.09, 0.07], rgba: [0.8, 0.7, 0.5, 1]}
      - {name: drawer_left, min: [-0.10, -0.09, -0.01], max: [0.095, -0.08, 0.07], rgba: [0.8, 0.7, 0.5, 1]}
      - {name: drawer_right, min: [-0.10, 0.08, -0.01], max: [0.095, 0.09, 0.07], rgba: [0.8, 0.7, 0.5, 1]}
      - {name: drawer_handle_post, min: [-0.19, -0.005, 0.035], max: [-0.11, 0.005, 0.045], rgba: [0.15, 0.15, 0.15, 1]}
