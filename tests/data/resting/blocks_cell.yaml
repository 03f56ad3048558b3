# Three 45 mm blocks and two pads on a table: objects resting on objects (tests/test_resting.py).
version: 2
name: blocks
arm:
  robot: built-in
  tcp_site: tcp
  scan_pose: {position: [0.45, 0.0, 0.45], orientation: [1.0, 0.0, 0.0, 0.0]}
fixtures:
  table:
    boxes: [{name: table, min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0]}]
  pad_a:
    position: [0.45, -0.12, 0.005]
    publish: true
    boxes: [{name: pad_a, size: [0.08, 0.08, 0.01]}]
  pad_b:
    position: [0.45, 0.12, 0.005]
    publish: true
    boxes: [{name: pad_b, size: [0.08, 0.08, 0.01]}]
objects:
  blk1:
    box: [0.045, 0.045, 0.045]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, support: pad_a}
  blk2:
    box: [0.045, 0.045, 0.045]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, support: blk1}     # a two-block tower on pad_a
    rgba: [0.85, 0.2, 0.2, 1]
  blk3:
    box: [0.045, 0.045, 0.045]
    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]
    start: {pose: flat, support: pad_b}
    rgba: [0.2, 0.5, 0.85, 1]
