"""Orientation partitions by name: how a rotation maps to a cube, and where that cube's bins end.

Each partition maps unit quaternions to three cube coordinates in [−h, h] and splits each axis
into n bins at `boundaries(n)` (n + 1 increasing values from −h to h). Adding a partition is one
entry in `PARTITIONS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from symbolctl.geometry import so3
from symbolctl.symbols import cubochoric
from symbolctl.symbols.haar import haar_percentile_boundaries


@dataclass(frozen=True)
class OrientationPartition:
    name: str
    summary: str
    half_extent: float
    to_cube: Callable[[np.ndarray], np.ndarray]
    boundaries_fn: Callable[[int], np.ndarray]
    paper_std: float | None = None

    def boundaries(self, n: int) -> np.ndarray:
        """The n + 1 bin boundaries per axis (read-only, cached)."""
        return _cached_boundaries(self.name, n)


def _uniform(h: float) -> Callable[[int], np.ndarray]:
    return lambda n: np.linspace(-h, h, n + 1)


def stretched_adjusted_boundaries(n: int) -> np.ndarray:
    """`π·tan(−π/4 + k·π/(2n))`, k = 0…n: equal arcs along a cube face's symmetry axis.

    The paper finds these boundaries as percentiles of equidistant points on the arc that a face's
    symmetry axis maps to; on that line the stretch is `c = π·tan(φ)` with φ ∈ [−π/4, π/4], so
    equal steps in φ are the closed form of its procedure.
    """
    k = np.arange(n + 1)
    b = PI * np.tan(-PI / 4 + k * PI / (2 * n))
    b[0], b[-1] = -PI, PI
    return b


def _stretch_of_rotation_vector(q: np.ndarray) -> np.ndarray:
    return so3.radial_stretch(so3.rotation_vector(q))


PI = np.pi

PARTITIONS: dict[str, OrientationPartition] = {
    p.name: p
    for p in (
        OrientationPartition(
            "sphere-grid", "constant bins over [−π, π]³ on the rotation vector itself",
            PI, so3.rotation_vector, _uniform(PI), paper_std=101.31),
        OrientationPartition(
            "stretched-uniform", "radial stretching to the cube, constant bins (Lambers 2020)",
            PI, _stretch_of_rotation_vector, _uniform(PI), paper_std=47.19),
        OrientationPartition(
            "stretched-adjusted", "radial stretching, bins at π·tan(−π/4 + kπ/2n) (the paper's)",
            PI, _stretch_of_rotation_vector, stretched_adjusted_boundaries, paper_std=24.63),
        OrientationPartition(
            "haar-percentile", "radial stretching, bins at the quantiles of c's Haar marginal",
            PI, _stretch_of_rotation_vector, haar_percentile_boundaries),
        OrientationPartition(
            "cubochoric", "equal-volume map of SO(3) to a cube (Roşca et al. 2014), constant bins",
            cubochoric.HALF_EDGE, cubochoric.to_cube, _uniform(cubochoric.HALF_EDGE)),
    )
}


@lru_cache(maxsize=256)
def _cached_boundaries(name: str, n: int) -> np.ndarray:
    if n < 1:
        raise ValueError(f"bins must be at least 1, got {n}")
    b = np.asarray(PARTITIONS[name].boundaries_fn(n), dtype=np.float64)
    b.flags.writeable = False
    return b


def get_partition(name: str) -> OrientationPartition:
    try:
        return PARTITIONS[name]
    except KeyError:
        raise ValueError(f"unknown orientation partition {name!r}; one of: {', '.join(PARTITIONS)}") from None
