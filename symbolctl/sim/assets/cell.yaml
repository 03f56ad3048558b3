# The simulated machine-tending cell: the one source of its geometry.
# World frame = robot base (z up, the table top at z = 0). Lengths in metres, angles in degrees,
# quaternions x y z w. Read by the simulator (symbolctl.sim) and by make_examples.py.
version: 1
scan_pose:            # TCP pose from which the in-hand camera looks at the stand (tool z down)
  position: [0.40, -0.30, 0.45]
  orientation: [1.0, 0.0, 0.0, 0.0]
stand:                # a block on the table; the workpiece rests on its top face
  position: [0.40, -0.30, 0.02]
  size: [0.16, 0.16, 0.04]
workpiece:
  # A 60 x 40 x 30 mm block with three bevelled edges: 6 faces + 3 bevels = 9 stable poses.
  size: [0.06, 0.04, 0.03]
  # The workpiece reference frame (what the camera estimates) relative to the block's axes,
  # as a rotation vector. Chosen so that the 9 stable poses, seen from the TCP at the scan pose,
  # fall in 9 different symbols of the 5-bin stretched-adjusted partition with >= 5.6 deg margin
  # and >= 11 deg from the 180 deg flip (see `symbolctl evaluate-partition`).
  frame_rotvec_deg: [65, -131, -9]
  # Stable poses: the block's rotation on the stand (rotation vector, world frame). The stand's
  # fence fixes the yaw. Pose 0 is the only pose that fits between the jaws.
  stable_poses:
    - {name: Pose 0, rotvec_deg: [0, 0, 0], loadable: true}
    - {name: Pose 1, rotvec_deg: [180, 0, 0]}
    - {name: Pose 2, rotvec_deg: [90, 0, 0]}
    - {name: Pose 3, rotvec_deg: [-90, 0, 0]}
    - {name: Pose 4, rotvec_deg: [0, 90, 0]}
    - {name: Pose 5, rotvec_deg: [0, -90, 0]}
    - {name: Pose 6, rotvec_deg: [45, 0, 0]}
    - {name: Pose 7, rotvec_deg: [0, -45, 0]}
    - {name: Pose 8, rotvec_deg: [135, 0, 0]}
door:
  # A sliding door in the plane x = 0.35 in front of the machine's opening; the marker sits at
  # the door's centre, world-aligned. Stroke along world y, midpoint 0.55 m.
  size: [0.01, 0.40, 0.40]
  closed_marker: [0.35, 0.35, 0.35]
  open_marker: [0.35, 0.75, 0.35]
  handle_offset: [-0.02, -0.15, -0.10]   # where the gripper pushes it, from the marker
jaws:
  # Inside the machine, behind the door; a workpiece within 0.1 m of this frame is loaded.
  position: [0.50, 0.50, 0.20]
  orientation: [0.0, 0.0, 0.0, 1.0]
