# The simulated machine-tending cell: the one source of its geometry (format: symbolctl/formats/cell.py).
# World frame = robot base (z up, the table top at z = 0). Lengths in metres, angles in degrees,
# quaternions x y z w. Read by the simulator (symbolctl.sim) and by make_examples.py.
version: 2
name: machine_tending
arm:
  robot: built-in       # the A0509-like arm shipped with symbolctl (symbolctl/sim/assets/a0509.xml)
  tcp_site: tcp
  scan_pose:            # TCP pose from which the in-hand camera looks at the stand (tool z down)
    position: [0.40, -0.30, 0.45]
    orientation: [1.0, 0.0, 0.0, 0.0]

# Every motion of the arm is checked (symbolctl/sim/motion.py): a clearance below the margin is a
# contact; what grasping, carrying and releasing may touch follows from the objects and handles.
collision: {margin: 0.001}

fixtures:
  table:
    boxes: [{name: table, min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0], rgba: [0.72, 0.68, 0.6, 1]}]
  stand:                # a block on the table; the workpiece rests on its top face
    position: [0.40, -0.30, 0.02]
    boxes: [{name: stand, size: [0.16, 0.16, 0.04], rgba: [0.25, 0.4, 0.6, 1]}]
  machine:
    # The housing behind the door: a front wall (x 0.361 to 0.367) with the opening the closed door
    # covers (y 0.15 to 0.55, z 0.15 to 0.55), and a translucent shell so that a camera outside sees
    # the jaws.
    boxes:
      - {name: machine_front_below, min: [0.361, 0.15, 0.0], max: [0.367, 0.55, 0.15], rgba: [0.78, 0.8, 0.74, 1]}
      - {name: machine_front_above, min: [0.361, 0.15, 0.55], max: [0.367, 0.55, 0.63], rgba: [0.78, 0.8, 0.74, 1]}
      - {name: machine_front_post, min: [0.361, 0.10, 0.0], max: [0.367, 0.15, 0.63], rgba: [0.78, 0.8, 0.74, 1]}
      - {name: machine_front_side, min: [0.361, 0.55, 0.0], max: [0.367, 0.95, 0.63], rgba: [0.78, 0.8, 0.74, 1]}
      - {name: machine_back, min: [0.811, 0.10, 0.0], max: [0.817, 0.95, 0.63], rgba: [0.78, 0.8, 0.74, 0.25]}
      - {name: machine_roof, min: [0.361, 0.10, 0.63], max: [0.817, 0.95, 0.636], rgba: [0.78, 0.8, 0.74, 0.25]}
      - {name: machine_side_near, min: [0.361, 0.094, 0.0], max: [0.811, 0.10, 0.63], rgba: [0.78, 0.8, 0.74, 0.25]}
      - {name: machine_side_far, min: [0.361, 0.95, 0.0], max: [0.811, 0.956, 0.63], rgba: [0.78, 0.8, 0.74, 0.25]}
  vice:                 # inside the machine, behind the door: the jaws on a column, 70 mm from the
    position: [0.50, 0.48, 0.20]   # opening's edge (y 0.55), so that the wrist passes it
    boxes:
      - {name: jaws_base, size: [0.10, 0.10, 0.01], position: [0, 0, -0.02], rgba: [0.45, 0.47, 0.5, 1]}
      - {name: jaws_column, size: [0.06, 0.06, 0.18], position: [0, 0, -0.11], rgba: [0.45, 0.47, 0.5, 1]}
      # The jaws clamp the workpiece's lower 7 mm: the gripper's fingers, holding it at its centre, pass above them.
      - {name: jaw_l, size: [0.048, 0.012, 0.015], position: [0, -0.026, -0.0155], rgba: [0.3, 0.3, 0.33, 1]}
      - {name: jaw_r, size: [0.048, 0.012, 0.015], position: [0, 0.026, -0.0155], rgba: [0.3, 0.3, 0.33, 1]}

frames:
  jaws:                 # a workpiece released within 2 cm of this frame, in Pose 0, is clamped (loaded)
    fixture: vice
    capture: {radius: 0.02, tolerance_deg: 20, accepts: {workpiece: [Pose 0]}}

objects:
  workpiece:
    # A 60 x 40 x 30 mm block with three bevelled edges: 6 faces + 3 bevels = 9 stable poses.
    box: [0.06, 0.04, 0.03]
    bevel_depth: 0.8    # a bevel's plane at this fraction of the way from the centre to the edge it cuts
    # Not uniformly dense: its centre of mass (box axes, m) lies toward the bevelled -x, -y end (uniformly
    # dense it would be at [0.6, 0.7, 0.3] mm, and Pose 7 would tip: 4.5 mm outside its bevel). With it every
    # stable pose rests with its centre of mass >= 3.5 mm inside its face (`symbolctl sim check`). No bevel
    # depth alone does it: the Pose 7 bevel holds the centroid only when it cuts the -x face past its middle,
    # and then Pose 5 tips (docs/replay.md, "sim check").
    centre_of_mass: [-0.009, -0.005, 0.002]
    # The workpiece reference frame (what the camera estimates) relative to the block's axes,
    # as a rotation vector. Chosen so that the 9 stable poses, seen from the TCP at the scan pose,
    # fall in 9 different symbols of the 5-bin stretched-adjusted partition with >= 5.6 deg margin
    # and >= 11 deg from the 180 deg flip (see `symbolctl evaluate-partition`).
    frame_rotvec_deg: [65, -131, -9]
    # Stable poses: the block's rotation on the stand (rotation vector, world frame). The stand's
    # fence fixes the yaw. Pose 0 is the only pose that fits between the jaws.
    stable_poses:
      - {name: Pose 0, rotvec_deg: [0, 0, 0]}
      - {name: Pose 1, rotvec_deg: [180, 0, 0]}
      - {name: Pose 2, rotvec_deg: [90, 0, 0]}
      - {name: Pose 3, rotvec_deg: [-90, 0, 0]}
      - {name: Pose 4, rotvec_deg: [0, 90, 0]}
      - {name: Pose 5, rotvec_deg: [0, -90, 0]}
      - {name: Pose 6, rotvec_deg: [45, 0, 0]}
      - {name: Pose 7, rotvec_deg: [0, -45, 0]}
      - {name: Pose 8, rotvec_deg: [135, 0, 0]}
    start: {pose: Pose 0, support: stand}

articulations:
  door:
    # A sliding door in the plane x = 0.35 in front of the machine's opening; the marker sits at
    # the door's centre, world-aligned. Stroke along world y, midpoint 0.55 m.
    joint: slide
    axis: [0, 1, 0]
    limits: [0.0, 0.4]
    position: [0.35, 0.35, 0.35]      # the door's frame (its marker) closed
    states: {closed: 0.0, open: 0.4}
    start: closed
    marker: door_marker
    # The handle stands 55 mm off the panel: the open fingers (45 mm each side) clear the panel at the grasp.
    handle: {position: [-0.06, -0.15, -0.10], radius: 0.008, length: 0.08, axis: [0, 1, 0]}
    boxes:
      - {name: door_panel, size: [0.01, 0.40, 0.40], rgba: [0.55, 0.6, 0.62, 0.85]}
      - {name: door_handle_posta, size: [0.055, 0.01, 0.01], position: [-0.0325, -0.185, -0.10],
         rgba: [0.15, 0.15, 0.15, 1]}
      - {name: door_handle_postb, size: [0.055, 0.01, 0.01], position: [-0.0325, -0.115, -0.10],
         rgba: [0.15, 0.15, 0.15, 1]}
