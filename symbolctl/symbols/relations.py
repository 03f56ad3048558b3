"""Relative-position and relative-orientation symbols (paper section 4), vectorised over N poses.

A symbol is a flat bin index `(ix·n + iy)·n + iz` (0-based) of a 3-D partition; −1 means the
symbol is inactive. Positions are binned equally over [−ρ, ρ] and only inside that cube;
orientations through a named partition (`symbolctl.symbols.partitions`), and for a relation only when its
position symbol is active. A coordinate on a boundary goes to the upper bin
(`searchsorted(interior_boundaries, value, side="right")`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from symbolctl.formats.config import Config, Relation
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.symbols.partitions import get_partition
from symbolctl.symbols.predicates import orientation_predicate, position_predicate, type_predicate  # noqa: F401

INACTIVE = -1
# The smallest batch `relation_symbols` gives the numba kernel: `symbolctl.symbols._relation_kernel.MIN_BATCH` (not
# imported: it imports numba). Public as the seam a test lowers to send a short log through the kernel.
KERNEL_MIN_BATCH = 4096


def flat_index(ix: np.ndarray, iy: np.ndarray, iz: np.ndarray, n: int) -> np.ndarray:
    return (ix * n + iy) * n + iz


@lru_cache(maxsize=256)
def position_boundaries(threshold: float, bins: int) -> np.ndarray:
    """The bins + 1 boundaries per axis of a relation's position partition (read-only)."""
    b = np.linspace(-threshold, threshold, bins + 1)
    b.flags.writeable = False
    return b


def bin_index(values: np.ndarray, boundaries: np.ndarray) -> np.ndarray:
    """Per-coordinate bin of `values` (any shape) for `boundaries` (n + 1 values), upper bin on ties."""
    n = len(boundaries) - 1
    idx = np.searchsorted(boundaries[1:-1], values, side="right")
    return np.minimum(idx, n - 1)


def position_symbol(positions: np.ndarray, threshold: float, bins: int) -> np.ndarray:
    """Position symbols of relative positions (N, 3): flat bin index, or −1 outside `[−ρ, ρ]³`."""
    p = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    a = np.abs(p)  # the largest coordinate by two elementwise maxima: np.max along rows is slow in numpy
    active = np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2]) <= threshold
    i = bin_index(p, position_boundaries(float(threshold), int(bins)))
    k = flat_index(i[:, 0], i[:, 1], i[:, 2], bins)
    return np.where(active, k, INACTIVE).astype(np.int64)


def orientation_symbol(quaternions_xyzw: np.ndarray, bins: int,
                       partition: str = "stretched-adjusted") -> np.ndarray:
    """Orientation symbols of relative orientations given as unit quaternions (N, 4), x y z w."""
    part = get_partition(partition)
    if bins == 1:  # one bin per axis: symbol 0 whatever the cube coordinates (the map is skipped, NaN included)
        return np.zeros(len(so3.as_quaternions(quaternions_xyzw)), np.int64)
    c = part.to_cube(so3.as_quaternions(quaternions_xyzw))
    i = bin_index(c, part.boundaries(int(bins)))
    return flat_index(i[:, 0], i[:, 1], i[:, 2], bins).astype(np.int64)


def relative_pose(p_ref: np.ndarray, q_ref: np.ndarray, p_target: np.ndarray, q_target: np.ndarray) -> Pose:
    """The target's pose in the reference frame: `p = R_refᵀ(p_t − p_ref)`, `R = R_refᵀ R_t` (`Pose.relative_to`)."""
    return Pose(p_target, q_target).relative_to(Pose(p_ref, q_ref))


@dataclass(frozen=True)
class RelationSymbols:
    """Both symbols of one relation for N pose pairs (−1 where inactive)."""

    position: np.ndarray
    orientation: np.ndarray


def relation_symbols(relation: Relation, p_ref: np.ndarray, q_ref: np.ndarray, p_target: np.ndarray,
                     q_target: np.ndarray, partition: str = "stretched-adjusted",
                     kernel: bool = True) -> RelationSymbols:
    """Ground one relation over N pose pairs at once (positions (N, 3), quaternions (N, 4)).

    Batches of `_relation_kernel.MIN_BATCH` pairs or more go through a fused, parallel numba
    kernel that gives the same symbols (and imports numba on first use); smaller ones stay here,
    and so do all with `kernel=False` (for a caller whose work is too small for numba's import to pay).
    """
    p_ref = np.asarray(p_ref, dtype=np.float64).reshape(-1, 3)
    if kernel and len(p_ref) >= KERNEL_MIN_BATCH:
        from symbolctl.symbols import _relation_kernel

        pos, ori = _relation_kernel.relation_symbols(
            p_ref, np.asarray(q_ref).reshape(-1, 4), np.asarray(p_target).reshape(-1, 3),
            np.asarray(q_target).reshape(-1, 4), relation.threshold,
            position_boundaries(relation.threshold, relation.position_bins), partition,
            get_partition(partition).boundaries(relation.orientation_bins))
        return RelationSymbols(position=pos, orientation=ori)
    target, reference = Pose(p_target, q_target), Pose(p_ref, q_ref)
    if relation.orientation_bins == 1:  # its orientation symbol is 0 whatever the orientation (`orientation_symbol`)
        pos = position_symbol(target.position_relative_to(reference).reshape(-1, 3), relation.threshold,
                              relation.position_bins)
        return RelationSymbols(position=pos, orientation=np.where(pos >= 0, 0, INACTIVE))
    p, q = target.relative_to(reference)
    pos = position_symbol(p.reshape(-1, 3), relation.threshold, relation.position_bins)
    ori = orientation_symbol(q.reshape(-1, 4), relation.orientation_bins, partition)
    ori = np.where(pos >= 0, ori, INACTIVE)
    return RelationSymbols(position=pos, orientation=ori)


def relation_atoms(relation: Relation, position: int, orientation: int) -> list[tuple[str, str, str]]:
    """The predicates `(name, reference, target)` a relation contributes for one pair of symbols."""
    atoms = []
    if position >= 0 and relation.emits_position:
        atoms.append((position_predicate(int(position)), relation.reference, relation.target))
    if orientation >= 0 and relation.emits_orientation:
        atoms.append((orientation_predicate(int(orientation)), relation.reference, relation.target))
    return atoms


def _fibonacci_directions(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    phi = np.pi * (1 + 5 ** 0.5) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def orientation_margin_deg(quaternions_xyzw: np.ndarray, bins: int, partition: str = "stretched-adjusted",
                           max_deg: float = 45.0, directions: int = 256) -> np.ndarray:
    """The smallest rotation (degrees) that changes each orientation's symbol.

    Searched along `directions` rotation axes spread over the sphere, in 0.25° steps up to
    `max_deg` and refined by bisection; the result is an upper bound on the true margin that is
    tight to the spacing of the axes. Returns `max_deg` where no change was found.
    """
    q = so3.as_quaternions(quaternions_xyzw)
    axes = _fibonacci_directions(directions)
    steps = np.arange(0.25, max_deg + 1e-9, 0.25)
    out = np.full(len(q), max_deg)
    for i, qi in enumerate(q):
        k0 = orientation_symbol(qi, bins, partition)[0]
        rot = so3.from_axis_angle(np.repeat(axes, len(steps), 0), np.deg2rad(np.tile(steps, len(axes))))
        k = orientation_symbol(so3.multiply(qi[None], rot), bins, partition).reshape(len(axes), len(steps))
        changed = k != k0
        hit = changed.any(axis=1)
        if not hit.any():
            continue
        first = changed.argmax(axis=1)[hit]
        hit_axes = axes[hit]
        lo = np.where(first > 0, steps[np.maximum(first - 1, 0)], 0.0)
        hi = steps[first]
        for _ in range(20):
            mid = (lo + hi) / 2
            km = orientation_symbol(so3.multiply(qi[None], so3.from_axis_angle(hit_axes, np.deg2rad(mid))), bins,
                                    partition)
            same = km == k0
            lo = np.where(same, mid, lo)
            hi = np.where(same, hi, mid)
        out[i] = hi.min()
    return out


def position_margin(positions: np.ndarray, threshold: float, bins: int) -> np.ndarray:
    """Distance (m) from each relative position to the nearest face of its bin (or of the cube)."""
    p = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    b = position_boundaries(float(threshold), int(bins))
    return np.min(np.abs(p[:, :, None] - b[None, None, :]), axis=(1, 2))


def type_atoms(config: Config) -> frozenset[tuple[str, ...]]:
    """The static `isA<Type>(entity)` atoms of every non-world entity."""
    return frozenset((type_predicate(e.type), e.name) for e in config.entities if not e.is_world)
