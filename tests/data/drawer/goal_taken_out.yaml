# The part taken out: on the tray, the drawer closed.
goal:
  - isInRelativePosition_0(tray, part)
  - isInRelativePosition_58(world, drawer)
