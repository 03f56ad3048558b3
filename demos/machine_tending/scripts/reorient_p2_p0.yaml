# The machine-tending demonstration of reorient_p2_p0: grasp the workpiece in Pose 2, lift, turn it in the air, put it down in Pose 0, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 3816855769   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 2, support: stand}
  door: closed
segments:
  - skill: reorient_p2_p0
    steps:
      - move: {label: approach, position: [0.4, -0.35656854249492376, 0.11656854249492382],
                orientation: [0.6532814824381882, -0.6532814824381882, -0.27059805007309845, -0.27059805007309845]}
      - move: {label: grasp, position: [0.4, -0.3, 0.060000000000000005],
                orientation: [0.6532814824381882, -0.6532814824381882, -0.27059805007309845, -0.27059805007309845]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.18],
                orientation: [0.6532814824381882, -0.6532814824381882, -0.27059805007309845, -0.27059805007309845]}
      - move: {label: turn, position: [0.4, -0.3, 0.175],
                orientation: [0.6532814824381882, -0.6532814824381882, 0.2705980500730984, 0.2705980500730984]}
      - move: {label: place, position: [0.4, -0.3, 0.055],
                orientation: [0.6532814824381882, -0.6532814824381882, 0.2705980500730984, 0.2705980500730984]}
      - release
      - move: {label: retreat, position: [0.4, -0.24343145750507622, 0.11156854249492376],
                orientation: [0.6532814824381882, -0.6532814824381882, 0.2705980500730984, 0.2705980500730984]}
      - scan_pose
