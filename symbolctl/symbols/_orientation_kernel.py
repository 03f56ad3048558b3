"""The orientation maps and the exact binning in numba, shared by the two fused kernels.

Mapping. The three maps repeat the numpy API operation by operation — `so3.canonical`,
`so3.rotation_vector`, `so3.radial_stretch` and `cubochoric.to_cube` — so that a quaternion gets
the same symbol here as from `symbols.orientation_symbol` (tests/test_uniformity.py and
tests/test_symbols.py check it sample by sample). Change one, change the other.

Binning. Exact `searchsorted(interior, x, side="right")` semantics (upper bin on ties): a
table over equal cells narrower than the narrowest bin gives each cell's bin and the boundary
that may cross it (see `bin_index`).

Imported only with the kernels that use it: importing numba costs ~0.5 s.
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
def map_to_cube(kind, x, y, z, w):
    if kind == CUBOCHORIC:
        return _cubochoric(x, y, z, w)
    vx, vy, vz = _rotation_vector(x, y, z, w)
    if kind == STRETCHED:
        return _stretch(vx, vy, vz)
    return vx, vy, vz


@nb.njit(inline="always")
def bin_index(value, edges, lut, next_edge, lo, inv_cell):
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
def symbol_index(kind, x, y, z, w, edges, lut, next_edge, lo, inv_cell, n):
    cx, cy, cz = map_to_cube(kind, x, y, z, w)
    ix = bin_index(cx, edges, lut, next_edge, lo, inv_cell)
    iy = bin_index(cy, edges, lut, next_edge, lo, inv_cell)
    iz = bin_index(cz, edges, lut, next_edge, lo, inv_cell)
    return (ix * n + iy) * n + iz


@dataclass(frozen=True)
class Binning:
    """A partition's per-axis binning in the kernel's form (see `bin_index`)."""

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
    `max_cells`; otherwise the check in `bin_index` does the extra steps), so each holds at most one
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
