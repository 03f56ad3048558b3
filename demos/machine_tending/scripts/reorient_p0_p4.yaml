# The machine-tending demonstration of reorient_p0_p4: grasp the workpiece in Pose 0, lift, turn it in the air, put it down in Pose 4, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 1323603019   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 0, support: stand}
  door: closed
segments:
  - skill: reorient_p0_p4
    steps:
      - move: {label: approach, position: [0.3434314575050762, -0.3, 0.11156854249492382],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650897]}
      - move: {label: grasp, position: [0.4, -0.3, 0.055],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650897]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.175],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650897]}
      - move: {label: turn, position: [0.4, -0.3, 0.19],
                orientation: [0.0, 0.9238795325112867, 0.0, -0.38268343236508967]}
      - move: {label: place, position: [0.4, -0.3, 0.07],
                orientation: [0.0, 0.9238795325112867, 0.0, -0.38268343236508967]}
      - release
      - move: {label: retreat, position: [0.4565685424949238, -0.3, 0.1265685424949238],
                orientation: [0.0, 0.9238795325112867, 0.0, -0.38268343236508967]}
      - scan_pose
