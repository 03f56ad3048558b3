# The stacking cell: three pads, three blocks of one type. Relations by type expand over every
# ordered pair of distinct entities of those types, in config order.
version: 1
name: stacking
orientation_partition: stretched-adjusted
entities:
  - {name: world, frame: world, world: true}
  # The TCP: the learner stores waypoints from its pose; no relation needs it.
  - {name: tcp, type: Gripper, frame: tcp}
  - {name: pad_a, type: Pad, frame: pad_a}
  - {name: pad_b, type: Pad, frame: pad_b}
  - {name: pad_c, type: Pad, frame: pad_c}
  - {name: blk1, type: Block, frame: blk1}
  - {name: blk2, type: Block, frame: blk2}
  - {name: blk3, type: Block, frame: blk3}
relations:
  # A block stands on the pad: its centre 25 mm above the plate's (a block on that block is 65 mm
  # above, a block on the next pad 150 mm away: both well beyond 45 mm). One bin: on it or not.
  - {reference: {type: Pad}, target: {type: Block}, threshold: 0.045, position_bins: 1, orientation_bins: 1}
  # One block on another: the target's centre 40 mm above the reference's. Three bins per axis over
  # +-60 mm: the middle bin of x and y (within 20 mm), the upper bin of z (20 to 60 mm) is symbol 14,
  # "target on reference" (its mirror, "reference on target", is symbol 12). Two blocks apart in a
  # tower are 80 mm apart: beyond the threshold.
  - {reference: {type: Block}, target: {type: Block}, threshold: 0.06, position_bins: 3, orientation_bins: 1}
