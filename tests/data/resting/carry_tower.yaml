# The lower block of a two-block tower carried from pad_a to pad_b (blk3 elsewhere): the upper one goes with it.
version: 1
arrange:
  blk3: absent
segments:
  - skill: carry
    steps:
      - move: {label: approach, frame: blk1, orientation: [1, 0, 0, 0], approach: 0.05}
      - move: {label: grasp, frame: blk1, orientation: [1, 0, 0, 0]}
      - grasp
      - move: {label: lift, frame: pad_a, position: [0, 0, 0.20], orientation: [1, 0, 0, 0]}
      - move: {label: above, frame: pad_b, position: [0, 0, 0.20], orientation: [1, 0, 0, 0]}
      - move: {label: lower, frame: pad_b, position: [0, 0, 0.03], orientation: [1, 0, 0, 0]}
      - release
      - move: {label: retreat, frame: pad_b, position: [0, 0, 0.03], orientation: [1, 0, 0, 0], approach: 0.05}
      - scan_pose
