# One demonstration of "stack": blk2 from pad_b onto blk1 (on pad_a; blk3 on pad_c).
# Record: symbolctl sim record demos/stacking/scripts/stack_blk2_on_blk1.yaml --cell demos/stacking/cell.yaml -o stack.mcap
version: 1
seed: 0
arrange:
  blk1: {pose: flat, support: pad_a}
  blk2: {pose: flat, support: pad_b}
  blk3: {pose: flat, support: pad_c}
segments:
  - skill: stack
    steps:
      # Tool z down ([1, 0, 0, 0] in these world-aligned frames), fingers closing along y.
      - move: {label: approach, frame: blk2, orientation: [1, 0, 0, 0], approach: 0.10}
      - move: {label: grasp, frame: blk2, orientation: [1, 0, 0, 0]}
      - grasp
      - move: {label: lift, frame: pad_b, position: [0, 0, 0.185], orientation: [1, 0, 0, 0]}
      - move: {label: above the target, frame: blk1, position: [0, 0, 0.16], orientation: [1, 0, 0, 0]}
      - move: {label: lower, frame: blk1, position: [0, 0, 0.042], orientation: [1, 0, 0, 0]}
      - release
      - move: {label: retreat, frame: blk1, position: [0, 0, 0.042], orientation: [1, 0, 0, 0], approach: 0.10}
      - scan_pose
