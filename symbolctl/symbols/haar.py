"""Bin boundaries on the radially stretched cube at the quantiles of its Haar marginal.

Under Haar-uniform rotations the rotation vector `v = r̂·θ` has a radial density (angle density
`(1 − cos θ)/π` on [0, π]) and a uniform direction, independent of θ. Radial stretching
`c = v·‖v‖₂/‖v‖∞` keeps the direction and makes `‖c‖∞ = θ`, so:

- in the two pyramids where |c_x| is largest (probability 1/3), `c_x = ±θ`;
- in the four others (probability 2/3), `c_x = θ·a` with `a = r̂_x/|r̂_major| ∈ [−1, 1]`, a
  gnomonic coordinate on a cube face, independent of θ. On a face the gnomonic density is
  `∝ (1 + a² + b²)^(−3/2)`; integrating out b gives `a`'s CDF in closed form,
  `H(a) = 1/2 + (3/π)·arctan(a/√(2 + a²))`.

Hence, for x ∈ [0, π], with `G(x) = (x − sin x)/π` the CDF of θ,

    P(c_x ≤ x) = (1 + G(x))/6 + (2/3)·[G(x) + ∫_x^π (1 − cos θ)/π · H(x/θ) dθ],

and P(c_x ≤ −x) = 1 − P(c_x ≤ x). The one remaining integral has a smooth integrand and is
done by Gauss–Legendre quadrature; the quantiles by bisection to machine precision. The result
is exact to ~1e-14 (tests/test_haar.py checks it against quadrature of the full 2-D marginal
and against a Monte-Carlo sample).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

PI = np.pi


@lru_cache(maxsize=1)
def _gauss_legendre() -> tuple[np.ndarray, np.ndarray]:
    """The 64 Gauss–Legendre nodes and weights, computed on first use: numpy.polynomial takes ~10 ms to import,
    which every command importing the partitions (the config does) would pay."""
    return np.polynomial.legendre.leggauss(64)


_BISECTIONS = 60  # π/2^60 ≈ 3e-18: below one ulp of any boundary


def haar_marginal_cdf(x: np.ndarray) -> np.ndarray:
    """P(c_x ≤ x) for Haar-uniform rotations, c the radially stretched rotation vector.

    Args:
        x: values in [−π, π], any shape.

    Returns:
        The CDF at x, same shape.
    """
    x = np.asarray(x, dtype=np.float64)
    a = np.abs(x)
    upper = _upper_cdf(a.reshape(-1)).reshape(a.shape)
    return np.where(x >= 0, upper, 1.0 - upper)


def _upper_cdf(a: np.ndarray) -> np.ndarray:
    """P(c_x ≤ a) for a ∈ [0, π] (flat array)."""
    a = np.clip(a, 0.0, PI)
    g = (a - np.sin(a)) / PI
    # θ from a to π at the Gauss–Legendre nodes, one row per a.
    nodes, weights = _gauss_legendre()
    half = 0.5 * (PI - a)[:, None]
    theta = half * (nodes[None, :] + 1.0) + a[:, None]
    h = 0.5 + (3.0 / PI) * np.arctan(a[:, None] / np.sqrt(2.0 * theta * theta + a[:, None] ** 2))
    integral = np.sum(weights[None, :] * (1.0 - np.cos(theta)) / PI * h, axis=1) * half[:, 0]
    return (1.0 + g) / 6.0 + (2.0 / 3.0) * (g + integral)


@lru_cache(maxsize=64)
def _boundaries(n: int) -> np.ndarray:
    targets = np.arange(n + 1) / n
    upper = targets[targets > 0.5]  # solve the upper half; the lower half is its mirror image
    lo = np.zeros_like(upper)
    hi = np.full_like(upper, PI)
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        below = _upper_cdf(mid) < upper
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    x_upper = 0.5 * (lo + hi)
    middle = [0.0] if n % 2 == 0 else []
    b = np.concatenate([-x_upper[::-1], middle, x_upper])
    b[0], b[-1] = -PI, PI
    b.flags.writeable = False
    return b


def haar_percentile_boundaries(n: int) -> np.ndarray:
    """The n + 1 boundaries, −π to π, that split c_x into n bins of equal Haar probability.

    Args:
        n: number of bins per axis (≥ 1).

    Returns:
        Read-only increasing array of n + 1 values, symmetric about 0 (cached per n).
    """
    if n < 1:
        raise ValueError(f"bins must be at least 1, got {n}")
    return _boundaries(int(n))
