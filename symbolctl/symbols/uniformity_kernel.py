"""Fused numba kernel for the Table 2 protocol: sample Haar rotations, map, bin, count.

Imported only by `symbolctl.tuning.uniformity` (lazily), never on the planner's path: importing numba
costs ~0.5 s.

Sampling. Sample i of a run is a pure function of (seed, i). Its uniforms come from a
counter-based generator: the SplitMix64 finaliser (Steele, Lea, Flood 2014; Java's
SplittableRandom) of `stream_i + j·γ`, j = 1, 2, …, where `stream_i = mix(key(seed) + (i+1)·γ)`
and γ is the golden-ratio increment. The quaternion is Marsaglia's (1972, "Choosing a point from
the surface of a sphere", Ann. Math. Stat. 43) exact uniform point on S³: (x₁, x₂) and (x₃, x₄)
uniform in the unit disc by rejection from the square, s₁, s₂ their squared norms,
`q = (x₁, x₂, x₃·√((1−s₁)/s₂), x₄·√((1−s₁)/s₂))`. Uniform on S³ is the Haar measure on SO(3),
the same law as normalised 4-D Gaussians (`so3.haar_random`) or Shoemake's method, but with no
logarithm or trigonometry: ~2× faster than Shoemake here. Because each sample has its own
stream, the counts do not depend on chunking or on the number of threads, and every partition
of a run sees the same rotations.

Mapping and binning: `symbolctl.symbols._orientation_kernel`, shared with the relation kernel,
exactly as `symbols.orientation_symbol` does it (tests/test_uniformity.py checks it sample by
sample). Each thread counts into its own histogram row.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# KIND_OF_PARTITION and binning are part of this kernel's API too: its callers pass their results back in.
from symbolctl.symbols._orientation_kernel import KIND_OF_PARTITION, Binning, binning, symbol_index  # noqa: F401

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2^-53


@nb.njit(inline="always")
def _mix(z):
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def seed_key(seed: int) -> np.uint64:
    """The stream key of a seed (any Python int; reduced modulo 2^64)."""
    # A np.uint64, not an int: numba would type an int as int64, and int64 + uint64 is float64.
    return np.uint64(_mix(np.uint64(int(seed) % (1 << 64))))


@nb.njit(inline="always")
def _uniform(stream, j):
    """The j-th uniform on [0, 1) of a stream: 53 bits of SplitMix64(stream + j·γ)."""
    return float(_mix(stream + np.uint64(j) * _GAMMA) >> _S11) * _TO_UNIT


@nb.njit(inline="always")
def _haar(key, i):
    """Sample i: Marsaglia's uniform point on S³ from the counter stream of (key, i)."""
    stream = _mix(np.uint64(key) + (np.uint64(i) + np.uint64(1)) * _GAMMA)
    j = 1
    while True:
        x1 = 2.0 * _uniform(stream, j) - 1.0
        x2 = 2.0 * _uniform(stream, j + 1) - 1.0
        j += 2
        s1 = x1 * x1 + x2 * x2
        if s1 < 1.0:
            break
    while True:
        x3 = 2.0 * _uniform(stream, j) - 1.0
        x4 = 2.0 * _uniform(stream, j + 1) - 1.0
        j += 2
        s2 = x3 * x3 + x4 * x4
        if 0.0 < s2 < 1.0:
            break
    k = math.sqrt((1.0 - s1) / s2)
    return x1, x2, x3 * k, x4 * k


@nb.njit(parallel=True, cache=True)
def count_haar(hist, key, start, count, kind, edges, lut, next_edge, lo, inv_cell):
    """Add the symbols of Haar samples start … start + count − 1 to `hist` (one row per block).

    Rows are int32 to halve the cache footprint of 10^6-symbol histograms; callers keep
    `count` below 2^31 and add the rows into int64 totals after each call.
    """
    n = edges.shape[0] - 1
    blocks = hist.shape[0]
    for blk in nb.prange(blocks):
        a = start + (count * blk) // blocks
        b = start + (count * (blk + 1)) // blocks
        row = hist[blk]
        for i in range(a, b):
            x, y, z, w = _haar(key, i)
            row[symbol_index(kind, x, y, z, w, edges, lut, next_edge, lo, inv_cell, n)] += 1


@nb.njit(parallel=True, cache=True)
def symbols_of(q, kind, edges, lut, next_edge, lo, inv_cell):
    """The symbol of each given quaternion (N, 4) x y z w, exactly as `count_haar` bins it."""
    n = edges.shape[0] - 1
    out = np.empty(q.shape[0], dtype=np.int64)
    for i in nb.prange(q.shape[0]):
        out[i] = symbol_index(kind, q[i, 0], q[i, 1], q[i, 2], q[i, 3], edges, lut, next_edge, lo, inv_cell, n)
    return out


@nb.njit(parallel=True, cache=True)
def haar_quaternions(key, start, count):
    """The kernel's Haar samples start … start + count − 1 as an array (count, 4), x y z w."""
    out = np.empty((count, 4), dtype=np.float64)
    for k in nb.prange(count):
        x, y, z, w = _haar(key, start + k)
        out[k, 0] = x
        out[k, 1] = y
        out[k, 2] = z
        out[k, 3] = w
    return out
