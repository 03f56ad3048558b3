"""PLACEHOLDER: being written (cubochoric map, Haar-percentile boundaries)."""

import numpy as np

HALF_EDGE = float(np.pi ** (2 / 3) / 2)


def to_cube(q):
    raise NotImplementedError


def haar_percentile_boundaries(n):
    raise NotImplementedError
