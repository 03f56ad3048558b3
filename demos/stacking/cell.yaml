# The stacking cell: three pads in a row on the table, three 40 mm cubes of one type (format:
# symbolctl/formats/cell.py). World frame = robot base (z up, the table top at z = 0). Lengths in
# metres, angles in degrees, quaternions x y z w.
version: 2
name: stacking
arm:
  robot: built-in       # the A0509-like arm shipped with symbolctl
  tcp_site: tcp
  scan_pose:            # above the middle pad, tool z down: the camera sees the three pads
    position: [0.45, 0.0, 0.45]
    orientation: [1.0, 0.0, 0.0, 0.0]

collision: {margin: 0.001}

fixtures:
  table:
    boxes: [{name: table, min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0], rgba: [0.72, 0.68, 0.6, 1]}]
  # Three 70 x 70 x 10 mm pads, 0.15 m apart along y; each published (its frame the plate's centre),
  # as a pad's marker would be. A three-block tower on a pad is 120 mm tall.
  pad_a:
    position: [0.45, -0.15, 0.005]
    publish: true
    boxes: [{name: pad_a_plate, size: [0.07, 0.07, 0.01], rgba: [0.25, 0.4, 0.6, 1]}]
  pad_b:
    position: [0.45, 0.0, 0.005]
    publish: true
    boxes: [{name: pad_b_plate, size: [0.07, 0.07, 0.01], rgba: [0.3, 0.55, 0.35, 1]}]
  pad_c:
    position: [0.45, 0.15, 0.005]
    publish: true
    boxes: [{name: pad_c_plate, size: [0.07, 0.07, 0.01], rgba: [0.55, 0.5, 0.3, 1]}]

objects:
  # Three 40 mm cubes; each frame is the cube's centre, its axes the cube's. One stable pose: a cube
  # put down in any other orientation settles flat and world-aligned.
  blk1:
    box: [0.04, 0.04, 0.04]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, support: pad_a}
    rgba: [0.85, 0.2, 0.2, 1]
  blk2:
    box: [0.04, 0.04, 0.04]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, support: pad_b}
    rgba: [0.2, 0.7, 0.3, 1]
  blk3:
    box: [0.04, 0.04, 0.04]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, support: pad_c}
    rgba: [0.2, 0.35, 0.85, 1]
