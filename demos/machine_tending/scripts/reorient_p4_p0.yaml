# The machine-tending demonstration of reorient_p4_p0: grasp the workpiece in Pose 4, lift, turn it in the air, put it down in Pose 0, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 3337340677   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 4, support: stand}
  door: closed
segments:
  - skill: reorient_p4_p0
    steps:
      - move: {label: approach, position: [0.45656854249492385, -0.3, 0.12656854249492383],
                orientation: [0.9238795325112867, 0.0, -0.3826834323650897, 0.0]}
      - move: {label: grasp, position: [0.4, -0.3, 0.07],
                orientation: [0.9238795325112867, 0.0, -0.3826834323650897, 0.0]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.19],
                orientation: [0.9238795325112867, 0.0, -0.3826834323650897, 0.0]}
      - move: {label: turn, position: [0.4, -0.3, 0.175],
                orientation: [0.9238795325112867, 0.0, 0.38268343236508967, 0.0]}
      - move: {label: place, position: [0.4, -0.3, 0.055],
                orientation: [0.9238795325112867, 0.0, 0.38268343236508967, 0.0]}
      - release
      - move: {label: retreat, position: [0.34343145750507625, -0.3, 0.11156854249492379],
                orientation: [0.9238795325112867, 0.0, 0.38268343236508967, 0.0]}
      - scan_pose
