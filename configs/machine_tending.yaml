# The machine-tending cell of the paper (section 5, Table 3).
# Entities name the frames as they appear in the pose logs; the world frame is the robot base.
version: 1
name: machine_tending
orientation_partition: stretched-adjusted
entities:
  - {name: WRF, frame: world, world: true}
  - {name: Gripper, type: Gripper, frame: tcp}
  - {name: Workpiece, type: Workpiece, frame: workpiece}
  - {name: MachineDoor, type: MachineDoor, frame: door_marker}
  - {name: MachineJaws, type: MachineJaw, frame: jaws}
relations:
  # Which of the 9 stable poses the workpiece rests in, seen from the TCP at its scan pose.
  - {reference: Gripper, target: Workpiece, threshold: 0.7, position_bins: 1, orientation_bins: 5}
  # Door open or closed: its stroke runs along world y with the midpoint at 0.55 m, a bin boundary.
  - {reference: WRF, target: MachineDoor, threshold: 1.1, position_bins: 4, orientation_bins: 1}
  # Support symbol: puts the door into the load skill (it must be open to load).
  - {reference: MachineDoor, target: Workpiece, threshold: 0.3, position_bins: 1, orientation_bins: 1}
  # The workpiece is loaded between the jaws.
  - {reference: MachineJaws, target: Workpiece, threshold: 0.1, position_bins: 1, orientation_bins: 1}
