# A three-block tower on one pad (whichever): blk1 at the bottom, blk2 on it, blk3 on top.
goal:
  - isInRelativePosition_14(blk1, blk2)
  - isInRelativePosition_14(blk2, blk3)
