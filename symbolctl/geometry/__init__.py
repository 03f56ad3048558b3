"""Rigid-body math: rotations (so3) and poses (pose), vectorised over arrays."""
