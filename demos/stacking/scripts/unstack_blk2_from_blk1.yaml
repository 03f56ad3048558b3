# One demonstration of "unstack": blk2, the top of a two-block tower on pad_a, onto the free pad_c
# (blk3 on pad_b).
# Record: symbolctl sim record demos/stacking/scripts/unstack_blk2_from_blk1.yaml --cell demos/stacking/cell.yaml -o unstack.mcap
version: 1
seed: 0
arrange:
  blk1: {pose: flat, support: pad_a}
  blk2: {pose: flat, support: blk1}
  blk3: {pose: flat, support: pad_b}
segments:
  - skill: unstack
    steps:
      - move: {label: approach, frame: blk2, orientation: [1, 0, 0, 0], approach: 0.10}
      - move: {label: grasp, frame: blk2, orientation: [1, 0, 0, 0]}
      - grasp
      - move: {label: lift, frame: blk1, position: [0, 0, 0.16], orientation: [1, 0, 0, 0]}
      - move: {label: above the target, frame: pad_c, position: [0, 0, 0.185], orientation: [1, 0, 0, 0]}
      - move: {label: lower, frame: pad_c, position: [0, 0, 0.027], orientation: [1, 0, 0, 0]}
      - release
      - move: {label: retreat, frame: pad_c, position: [0, 0, 0.027], orientation: [1, 0, 0, 0], approach: 0.10}
      - scan_pose
