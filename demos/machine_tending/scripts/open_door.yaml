# The machine-tending demonstration of open_door: grasp the door's handle, slide the door open, let go, back off.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 856757512   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 0, support: stand}
  door: closed
segments:
  - skill: open_door
    steps:
      - move: {label: approach, position: [0.23343145750507614, 0.19999999999999998, 0.30656854249492377],
                orientation: [0.6532814824381883, 0.6532814824381883, 0.2705980500730985, 0.2705980500730985]}
      - move: {label: grasp handle, position: [0.29, 0.19999999999999998, 0.24999999999999997],
                orientation: [0.6532814824381883, 0.6532814824381883, 0.2705980500730985, 0.2705980500730985]}
      - grasp
      - move: {label: slide, position: [0.29, 0.6, 0.24999999999999997],
                orientation: [0.6532814824381883, 0.6532814824381883, 0.2705980500730985, 0.2705980500730985]}
      - release
      - move: {label: retreat, position: [0.23343145750507614, 0.6, 0.30656854249492377],
                orientation: [0.6532814824381883, 0.6532814824381883, 0.2705980500730985, 0.2705980500730985]}
      - scan_pose
