# The machine-tending demonstration of reorient_p7_p0: grasp the workpiece in Pose 7, lift, turn it in the air, put it down in Pose 0, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 3562957035   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 7, support: stand}
  door: closed
segments:
  - skill: reorient_p7_p0
    steps:
      - move: {label: approach, position: [0.36938532541079283, -0.3, 0.13936620672361866],
                orientation: [0.0, 0.9807852804032304, 0.0, 0.19509032201612825]}
      - move: {label: grasp, position: [0.4, -0.3, 0.06545584412271571],
                orientation: [0.0, 0.9807852804032304, 0.0, 0.19509032201612825]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.1854558441227157],
                orientation: [0.0, 0.9807852804032304, 0.0, 0.19509032201612825]}
      - move: {label: turn, position: [0.4, -0.3, 0.175],
                orientation: [0.0, 0.9807852804032304, 0.0, -0.19509032201612828]}
      - move: {label: place, position: [0.4, -0.3, 0.055],
                orientation: [0.0, 0.9807852804032304, 0.0, -0.19509032201612828]}
      - release
      - move: {label: retreat, position: [0.4306146745892072, -0.3, 0.12891036260090294],
                orientation: [0.0, 0.9807852804032304, 0.0, -0.19509032201612828]}
      - scan_pose
