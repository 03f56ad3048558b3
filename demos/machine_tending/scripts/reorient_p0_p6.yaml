# The machine-tending demonstration of reorient_p0_p6: grasp the workpiece in Pose 0, lift, turn it in the air, put it down in Pose 6, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 2699752807   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 0, support: stand}
  door: closed
segments:
  - skill: reorient_p0_p6
    steps:
      - move: {label: approach, position: [0.4, -0.2693853254107928, 0.12891036260090294],
                orientation: [0.6935199226610738, 0.6935199226610738, -0.13794968964147153, 0.13794968964147153]}
      - move: {label: grasp, position: [0.4, -0.3, 0.055],
                orientation: [0.6935199226610738, 0.6935199226610738, -0.13794968964147153, 0.13794968964147153]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.175],
                orientation: [0.6935199226610738, 0.6935199226610738, -0.13794968964147153, 0.13794968964147153]}
      - move: {label: turn, position: [0.4, -0.3, 0.17979898987322332],
                orientation: [0.6935199226610738, 0.6935199226610738, 0.13794968964147147, -0.13794968964147147]}
      - move: {label: place, position: [0.4, -0.3, 0.05979898987322333],
                orientation: [0.6935199226610738, 0.6935199226610738, 0.13794968964147147, -0.13794968964147147]}
      - release
      - move: {label: retreat, position: [0.4, -0.3306146745892072, 0.1337093524741263],
                orientation: [0.6935199226610738, 0.6935199226610738, 0.13794968964147147, -0.13794968964147147]}
      - scan_pose
