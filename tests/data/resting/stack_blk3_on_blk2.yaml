# blk3 from pad_b onto the tower blk1, blk2 on pad_a: released 2 mm above blk2's top, it settles onto it.
version: 1
segments:
  - skill: stack
    steps:
      - move: {label: approach, frame: blk3, orientation: [1, 0, 0, 0], approach: 0.10}
      - move: {label: grasp, frame: blk3, orientation: [1, 0, 0, 0]}
      - grasp
      - move: {label: lift, frame: pad_b, position: [0, 0, 0.20], orientation: [1, 0, 0, 0]}
      - move: {label: above, frame: blk2, position: [0, 0, 0.12], orientation: [1, 0, 0, 0]}
      - move: {label: lower, frame: blk2, position: [0, 0, 0.047], orientation: [1, 0, 0, 0]}
      - release
      - move: {label: retreat, frame: blk2, position: [0, 0, 0.047], orientation: [1, 0, 0, 0], approach: 0.10}
      - scan_pose
