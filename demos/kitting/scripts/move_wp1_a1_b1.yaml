# One demonstration of "move": wp1 from slot_a1 (wp2 in slot_a2) into slot_b1.
# Record: symbolctl sim record demos/kitting/scripts/move_wp1_a1_b1.yaml --cell demos/kitting/cell.yaml -o move.mcap
version: 1
seed: 0
arrange:
  wp1: {pose: flat, at: slot_a1}
  wp2: {pose: flat, at: slot_a2}
segments:
  - skill: move
    steps:
      # Tool z down ([1, 0, 0, 0] in these world-aligned frames), fingers closing along y.
      - move: {label: approach, frame: wp1, orientation: [1, 0, 0, 0], approach: 0.10}
      - move: {label: grasp, frame: wp1, orientation: [1, 0, 0, 0]}
      - grasp
      - move: {label: lift, frame: slot_a1, position: [0, 0, 0.135], orientation: [1, 0, 0, 0]}
      - move: {label: carry, frame: slot_b1, position: [0, -0.2, 0.165], orientation: [1, 0, 0, 0]}
      - move: {label: above the target, frame: slot_b1, position: [0, 0, 0.135], orientation: [1, 0, 0, 0]}
      - move: {label: lower, frame: slot_b1, position: [0, 0, 0.017], orientation: [1, 0, 0, 0]}
      - release
      - move: {label: retreat, frame: slot_b1, position: [0, 0, 0.017], orientation: [1, 0, 0, 0], approach: 0.10}
      - scan_pose
