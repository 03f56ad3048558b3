# The machine-tending goal (paper section 5.2): the workpiece loaded and the door closed.
goal:
  - isInRelativePosition_0(MachineJaws, Workpiece)
  - isInRelativePosition_42(WRF, MachineDoor)
