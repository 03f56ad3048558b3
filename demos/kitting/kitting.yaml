# The kitting cell: two trays (0.5 m apart), two slots on each (0.10 m apart), two workpieces of one type.
# Relations by type expand over every ordered pair of distinct entities of those types, in config order.
version: 1
name: kitting
orientation_partition: stretched-adjusted
entities:
  - {name: world, frame: world, world: true}
  # The TCP: the learner stores waypoints from its pose; no relation needs it.
  - {name: tcp, type: Gripper, frame: tcp}
  - {name: tray_a, type: Tray, frame: tray_a}
  - {name: tray_b, type: Tray, frame: tray_b}
  - {name: slot_a1, type: Slot, frame: slot_a1}
  - {name: slot_a2, type: Slot, frame: slot_a2}
  - {name: slot_b1, type: Slot, frame: slot_b1}
  - {name: slot_b2, type: Slot, frame: slot_b2}
  # A demonstration may leave a workpiece out of the cell.
  - {name: wp1, type: Workpiece, frame: wp1, optional: true}
  - {name: wp2, type: Workpiece, frame: wp2, optional: true}
relations:
  # A part is in a slot: 3 cm, well under half the 10 cm between slots.
  - {reference: {type: Slot}, target: {type: Workpiece}, threshold: 0.03, position_bins: 1, orientation_bins: 1}
  # A part is on a tray: 15 cm covers both slots (5 cm from the tray's centre), far from the other tray.
  - {reference: {type: Tray}, target: {type: Workpiece}, threshold: 0.15, position_bins: 1, orientation_bins: 1}
  # Which tray a slot is on. Always held, so a learnt move requires it of its source and destination:
  # a move cannot be instantiated with a slot of one tray and the other tray.
  - {reference: {type: Tray}, target: {type: Slot}, threshold: 0.15, position_bins: 1, orientation_bins: 1}
