# The machine-tending demonstration of reorient_p6_p1: grasp the workpiece in Pose 6, lift, turn it in the air, put it down in Pose 1, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 468008728   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 6, support: stand}
  door: closed
segments:
  - skill: reorient_p6_p1
    steps:
      - move: {label: approach, position: [0.4, -0.22608963739909704, 0.09041366446243052],
                orientation: [0.5879378012096793, 0.5879378012096793, -0.39284747919355106, 0.39284747919355106]}
      - move: {label: grasp, position: [0.4, -0.3, 0.05979898987322333],
                orientation: [0.5879378012096793, 0.5879378012096793, -0.39284747919355106, 0.39284747919355106]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.17979898987322332],
                orientation: [0.5879378012096793, 0.5879378012096793, -0.39284747919355106, 0.39284747919355106]}
      - move: {label: turn, position: [0.4, -0.3, 0.175],
                orientation: [0.5879378012096793, 0.5879378012096793, 0.392847479193551, -0.392847479193551]}
      - move: {label: place, position: [0.4, -0.3, 0.055],
                orientation: [0.5879378012096793, 0.5879378012096793, 0.392847479193551, -0.392847479193551]}
      - release
      - move: {label: retreat, position: [0.4, -0.37391036260090293, 0.08561467458920717],
                orientation: [0.5879378012096793, 0.5879378012096793, 0.392847479193551, -0.392847479193551]}
      - scan_pose
