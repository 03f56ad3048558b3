# The machine-tending demonstration of load: pick the workpiece in Pose 0 from the stand and put it between the jaws.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 621208605   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 0, support: stand}
  door: open
segments:
  - skill: load
    steps:
      - move: {label: approach, position: [0.3434314575050762, -0.3, 0.11156854249492379],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650898]}
      - move: {label: grasp, position: [0.4, -0.3, 0.055],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650898]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.175],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650898]}
      - move: {label: in front of the jaws, position: [0.32322330470336313, 0.48, 0.3767766952966369],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650898]}
      - move: {label: place in the jaws, position: [0.5, 0.48, 0.2],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650898]}
      - release
      - move: {label: retreat, position: [0.32322330470336313, 0.48, 0.3767766952966369],
                orientation: [0.0, 0.9238795325112867, 0.0, 0.3826834323650898]}
      - scan_pose
