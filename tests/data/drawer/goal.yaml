# The part put away: in the drawer, the drawer closed (symbol 58 of world → drawer: x 0.58 m; open is 42, x 0.42 m).
goal:
  - isInRelativePosition_0(drawer, part)
  - isInRelativePosition_58(world, drawer)
