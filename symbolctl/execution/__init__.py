"""Executing a plan on the simulated cell: each step observed and checked against what the plan expected,
and replanned from what is observed when it is not (the paper's replanning strategy)."""
