# The drawer task's relations (tests/test_drawer.py): the drawer open or closed, the part in the drawer, on the tray.
version: 1
name: drawer
orientation_partition: stretched-adjusted
entities:
  - {name: world, frame: world, world: true}
  - {name: tcp, type: Gripper, frame: tcp}
  - {name: tray, type: Tray, frame: tray}
  - {name: drawer, type: Drawer, frame: drawer_marker}
  - {name: part, type: Part, frame: part}
relations:
  # The drawer's marker is at x 0.58 closed, 0.42 open: two bins of 0.5 m apart, 8 cm inside each.
  - {reference: world, target: drawer, threshold: 1.0, position_bins: 4, orientation_bins: 1}
  # The part is in the drawer (15 mm above its floor's middle), wherever the drawer is.
  - {reference: drawer, target: part, threshold: 0.08, position_bins: 1, orientation_bins: 1}
  # The part is on the tray.
  - {reference: tray, target: part, threshold: 0.06, position_bins: 1, orientation_bins: 1}
