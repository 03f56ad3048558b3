# The machine-tending demonstration of reorient_p7_p5: grasp the workpiece in Pose 7, lift, turn it in the air, put it down in Pose 5, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 2754911332   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 7, support: stand}
  door: closed
segments:
  - skill: reorient_p7_p5
    steps:
      - move: {label: approach, position: [0.4306146745892072, -0.3, 0.13936620672361866],
                orientation: [0.9807852804032304, 0.0, -0.19509032201612822, 0.0]}
      - move: {label: grasp, position: [0.4, -0.3, 0.06545584412271571],
                orientation: [0.9807852804032304, 0.0, -0.19509032201612822, 0.0]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.1854558441227157],
                orientation: [0.9807852804032304, 0.0, -0.19509032201612822, 0.0]}
      - move: {label: turn, position: [0.4, -0.3, 0.19],
                orientation: [0.9807852804032303, 0.0, 0.1950903220161282, 0.0]}
      - move: {label: place, position: [0.4, -0.3, 0.07],
                orientation: [0.9807852804032303, 0.0, 0.1950903220161282, 0.0]}
      - release
      - move: {label: retreat, position: [0.36938532541079283, -0.3, 0.1439103626009029],
                orientation: [0.9807852804032303, 0.0, 0.1950903220161282, 0.0]}
      - scan_pose
