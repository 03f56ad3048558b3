# The machine-tending demonstration of reorient_p4_p2: grasp the workpiece in Pose 4, lift, turn it in the air, put it down in Pose 2, retreat.
# Waypoints in the world frame, to the last bit as the taught ones (record with `symbolctl sim record`).
version: 1
seed: 686138921   # the camera noise seed: demos/machine_tending/skill_lists.py skill_seed
arrange:
  workpiece: {pose: Pose 4, support: stand}
  door: closed
segments:
  - skill: reorient_p4_p2
    steps:
      - move: {label: approach, position: [0.4653197264742181, -0.267340136762891, 0.10265986323710904],
                orientation: [0.7045563426109882, 0.45576803893928247, -0.5406250962371619, -0.06000300064686601]}
      - move: {label: grasp, position: [0.4, -0.3, 0.0895],
                orientation: [0.7045563426109882, 0.45576803893928247, -0.5406250962371619, -0.06000300064686601]}
      - grasp
      - move: {label: lift, position: [0.4, -0.3, 0.19],
                orientation: [0.7045563426109882, 0.45576803893928247, -0.5406250962371619, -0.06000300064686601]}
      - move: {label: turn, position: [0.4, -0.3, 0.18],
                orientation: [0.8204732385702833, 0.1759198966061612, 0.33985114297998736, -0.4247082002778668]}
      - move: {label: place, position: [0.4, -0.3, 0.0825],
                orientation: [0.8204732385702833, 0.1759198966061612, 0.33985114297998736, -0.4247082002778668]}
      - release
      - move: {label: retreat, position: [0.36734013676289096, -0.36531972647421806, 0.09265986323710906],
                orientation: [0.8204732385702833, 0.1759198966061612, 0.33985114297998736, -0.4247082002778668]}
      - scan_pose
