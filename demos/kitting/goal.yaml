# Both workpieces on tray B (in whichever slots).
goal:
  - isInRelativePosition_0(tray_b, wp1)
  - isInRelativePosition_0(tray_b, wp2)
