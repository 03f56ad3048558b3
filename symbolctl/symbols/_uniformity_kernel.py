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

Mapping. The three maps repeat the numpy API operation by operation — `so3.canonical`,
`so3.rotation_vector`, `so3.radial_stretch` and `cubochoric.to_cube` — so that a quaternion gets
the same symbol here as from `symbols.orientation_symbol` (tests/test_uniformity.py checks it
sample by sample). Change one, change the other.

Binning. Exact `searchsorted(interior, x, side="right")` semantics (upper bin on ties): a
table over equal cells narrower than the narrowest bin gives each cell's bin and the boundary
that may cross it (see `_bin`). Each thread counts into its own histogram row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from symbolctl.symbols.cubochoric import PREF_INV, SC, SERIES_BELOW, SQRT2, SQRT2_PLUS_1, SQRT_PI_6, TWELVE_PI

ROTATION_VECTOR, STRETCHED, CUBOCHORIC = 0, 1, 2
"""Map kinds: v itself (sphere-grid), c = stretch(v), and the cubochoric cube."""

KIND_OF_PARTITION = {
    "sphere-grid": ROTATION_VECTOR,
    "stretched-uniform": STRETCHED,
    "stretched-adjusted": STRETCHED,
    "haar-percentile": STRETCHED,
    "cubochoric": CUBOCHORIC,
}
"""The partitions this kernel maps; others are counted through `symbols.orientation_symbol`."""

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


@nb.njit(inline="always")
def _canonical(x, y, z, w):
    # A select, not a branch: w < 0 is a coin flip, so a branch would mispredict half the time.
    lead = x if x != 0 else (y if y != 0 else z)
    f = -1.0 if (w < 0) | ((w == 0) & (lead < 0)) else 1.0
    return x * f, y * f, z * f, w * f


@nb.njit(inline="always")
def _rotation_vector(x, y, z, w):
    x, y, z, w = _canonical(x, y, z, w)
    s = math.sqrt((x * x + y * y) + z * z)
    theta = 2.0 * math.atan2(s, w)
    scale = theta / s if s > 0 else 2.0
    return x * scale, y * scale, z * scale


@nb.njit(inline="always")
def _stretch(vx, vy, vz):
    n2 = math.sqrt((vx * vx + vy * vy) + vz * vz)
    ninf = max(abs(vx), abs(vy), abs(vz))
    if ninf > 0:
        k = n2 / ninf
        return vx * k, vy * k, vz * k
    return 0.0, 0.0, 0.0


@nb.njit(inline="always")
def _omega_minus_sin(omega):
    if omega < SERIES_BELOW:
        w2 = omega * omega
        return omega * w2 / 6.0 * (1.0 - w2 / 20.0 * (1.0 - w2 / 42.0 * (1.0 - w2 / 72.0 * (1.0 - w2 / 110.0))))
    return omega - math.sin(omega)


@nb.njit(inline="always")
def _cubochoric(x, y, z, w):
    x, y, z, w = _canonical(x, y, z, w)
    s = math.sqrt((x * x + y * y) + z * z)
    omega = 2.0 * math.atan2(s, w)
    f = np.cbrt(0.75 * _omega_minus_sin(omega))
    k = f / s if s > 0 else 0.0
    hx, hy, hz = x * k, y * k, z * k
    ax, ay, az = abs(hx), abs(hy), abs(hz)
    # pyramid: dominant axis last (z: (x, y, z); x: (y, z, x); y: (z, x, y))
    if ax <= az and ay <= az:
        p = 0
        x3, y3, z3 = hx, hy, hz
    elif ay <= ax and az <= ax:
        p = 1
        x3, y3, z3 = hy, hz, hx
    else:
        p = 2
        x3, y3, z3 = hz, hx, hy
    rs = math.sqrt((x3 * x3 + y3 * y3) + z3 * z3)
    kk = math.sqrt(2.0 * rs / (rs + abs(z3))) if rs > 0 else 0.0
    tx = x3 * kk
    ty = y3 * kk
    radius = math.sqrt(tx * tx + ty * ty)
    major_x = abs(ty) <= abs(tx)
    if radius == 0:
        major = 0.0
        minor = 0.0
    else:
        t = ty / tx if major_x else tx / ty
        tau = t / (SQRT2_PLUS_1 * (SQRT2 + math.sqrt(2.0 + t * t)))
        tau2 = tau * tau
        u = 2.0 * math.atan(tau)
        cu = (1.0 - tau2) / (1.0 + tau2)
        major = PREF_INV * radius * math.sqrt((SQRT2 - cu) / (3.0 - 2.0 * SQRT2 * cu))
        major = math.copysign(major, tx) if major_x else math.copysign(major, ty)
        minor = major * (TWELVE_PI * u)
    zc = (-rs if z3 < 0 else rs) * SQRT_PI_6
    if major_x:
        a, b = major / SC, minor / SC
    else:
        a, b = minor / SC, major / SC
    c = zc / SC
    if p == 0:
        return a, b, c
    if p == 1:
        return c, a, b
    return b, c, a


@nb.njit(inline="always")
def _map(kind, x, y, z, w):
    if kind == CUBOCHORIC:
        return _cubochoric(x, y, z, w)
    vx, vy, vz = _rotation_vector(x, y, z, w)
    if kind == STRETCHED:
        return _stretch(vx, vy, vz)
    return vx, vy, vz


@nb.njit(inline="always")
def _bin(value, edges, lut, next_edge, lo, inv_cell):
    # `edges` is [−inf, interior boundaries…, +inf] (n + 1 values): bin i is
    # edges[i] ≤ value < edges[i + 1]. Cell j of the table starts in bin lut[j], and
    # next_edge[j] is the first boundary above the cell's start; cells are narrower than any
    # bin, so a value in cell j is in bin lut[j] + (value ≥ next_edge[j]). Both loads depend on
    # j only, so the histogram address does not wait on a chain of loads; the check below is a
    # well-predicted branch that keeps the result exact when rounding put j in a neighbour cell.
    j = (value - lo) * inv_cell
    j = int(min(max(j, 0.0), lut.shape[0] - 1.0))
    i = lut[j] + np.int64(value >= next_edge[j])
    if value < edges[i] or value >= edges[i + 1]:
        while value >= edges[i + 1]:
            i += 1
        while value < edges[i]:
            i -= 1
    return i


@nb.njit(inline="always")
def _symbol(kind, x, y, z, w, edges, lut, next_edge, lo, inv_cell, n):
    cx, cy, cz = _map(kind, x, y, z, w)
    ix = _bin(cx, edges, lut, next_edge, lo, inv_cell)
    iy = _bin(cy, edges, lut, next_edge, lo, inv_cell)
    iz = _bin(cz, edges, lut, next_edge, lo, inv_cell)
    return (ix * n + iy) * n + iz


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
            row[_symbol(kind, x, y, z, w, edges, lut, next_edge, lo, inv_cell, n)] += 1


@nb.njit(parallel=True, cache=True)
def symbols_of(q, kind, edges, lut, next_edge, lo, inv_cell):
    """The symbol of each given quaternion (N, 4) x y z w, exactly as `count_haar` bins it."""
    n = edges.shape[0] - 1
    out = np.empty(q.shape[0], dtype=np.int64)
    for i in nb.prange(q.shape[0]):
        out[i] = _symbol(kind, q[i, 0], q[i, 1], q[i, 2], q[i, 3], edges, lut, next_edge, lo, inv_cell, n)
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


@dataclass(frozen=True)
class Binning:
    """A partition's per-axis binning in the kernel's form (see `_bin`)."""

    edges: np.ndarray
    lut: np.ndarray
    next_edge: np.ndarray
    lo: float
    inv_cell: float

    def args(self) -> tuple:
        """The kernel arguments after `kind`: edges, lut, next_edge, lo, inv_cell."""
        return self.edges, self.lut, self.next_edge, self.lo, self.inv_cell


def binning(bounds: np.ndarray, max_cells: int = 1 << 16) -> Binning:
    """The kernel's binning for boundaries (n + 1 increasing values), same bins as `symbols.bin_index`.

    Cells of the starting-bin table are narrower than the narrowest bin (when that fits in
    `max_cells`; otherwise the check in `_bin` does the extra steps), so each holds at most one
    boundary.
    """
    bounds = np.asarray(bounds, dtype=np.float64)
    n = len(bounds) - 1
    lo, hi = float(bounds[0]), float(bounds[-1])
    narrowest = float(np.min(np.diff(bounds)))
    cells = int(min(max_cells, max(n, np.ceil((hi - lo) / narrowest) + 1)))
    inv_cell = cells / (hi - lo)
    starts = lo + np.arange(cells) / inv_cell
    interior = bounds[1:-1]
    lut = np.minimum(np.searchsorted(interior, starts, side="right"), n - 1).astype(np.int64)
    next_edge = np.append(interior, np.inf)[lut]
    edges = np.concatenate([[-np.inf], interior, [np.inf]])
    return Binning(edges=edges, lut=lut, next_edge=next_edge, lo=lo, inv_cell=inv_cell)
