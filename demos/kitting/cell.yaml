# The kitting cell: two trays with two slots each, two workpieces of one shape (format:
# symbolctl/formats/cell.py). World frame = robot base (z up, the table top at z = 0). Lengths in
# metres, angles in degrees, quaternions x y z w.
version: 2
name: kitting
arm:
  robot: built-in       # the A0509-like arm shipped with symbolctl
  tcp_site: tcp
  scan_pose:            # above the middle of the two trays, tool z down: the camera sees both
    position: [0.45, 0.0, 0.45]
    orientation: [1.0, 0.0, 0.0, 0.0]

# Every motion of the arm is checked (symbolctl/sim/motion.py): a clearance below the margin is a
# contact; what grasping, carrying and releasing may touch follows from the objects and handles.
collision: {margin: 0.001}

fixtures:
  table:
    boxes: [{name: table, min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0], rgba: [0.72, 0.68, 0.6, 1]}]
  tray_a:               # a 240 x 140 x 20 mm plate; published, as a tray's marker would be
    position: [0.45, -0.20, 0.01]
    publish: true
    boxes: [{name: tray_a_plate, size: [0.24, 0.14, 0.02], rgba: [0.25, 0.4, 0.6, 1]}]
  tray_b:
    position: [0.45, 0.20, 0.01]
    publish: true
    boxes: [{name: tray_b_plate, size: [0.24, 0.14, 0.02], rgba: [0.3, 0.55, 0.35, 1]}]

frames:
  # The slots: on each tray's top face, 0.10 m apart along x, world-aligned.
  slot_a1: {fixture: tray_a, position: [-0.05, 0.0, 0.01]}
  slot_a2: {fixture: tray_a, position: [0.05, 0.0, 0.01]}
  slot_b1: {fixture: tray_b, position: [-0.05, 0.0, 0.01]}
  slot_b2: {fixture: tray_b, position: [0.05, 0.0, 0.01]}

objects:
  # Two 40 x 40 x 30 mm blocks; each frame is the block's centre, its axes the block's.
  wp1:
    box: [0.04, 0.04, 0.03]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, at: slot_a1}
  wp2:
    box: [0.04, 0.04, 0.03]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, at: slot_a2}
    rgba: [0.85, 0.2, 0.2, 1]
