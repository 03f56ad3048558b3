"""The paper's Table 2, measured: the kernel's activation counts against the Haar measure of each symbol.

The expectation is derived from the Haar measure and the partitions' boundaries alone, not from
the kernel. With N rotations over M symbols of Haar probabilities P_i, the counts are
multinomial, and the population std s of the counts (mean exactly N/M) has

    E[s²] = (1/M)·Σ (N·P_i − N/M)² + (1/M)·Σ N·P_i·(1 − P_i) = (N(N − 1)·S2 + N − N²/M) / M,
    Var(s²) = Var(Σ n_i²) / M² = [N(N−1)(6 − 4N)·S2² + 4N(N−1)(N−2)·S3 + 2N(N−1)·S2] / M²,

with S_k = Σ P_i^k (from the multinomial factorial moments E[n_i^(a) n_j^(b)] = N^(a+b) P_i^a P_j^b);
E[s] and sd(s) follow by the delta method. P_i by partition:

- cubochoric: the map is equal-volume and its bins are equal, so P_i = 1/M (the Poisson floor).
- stretched (uniform, adjusted, haar-percentile): c = v·‖v‖₂/‖v‖∞ keeps v's direction and makes
  ‖c‖∞ = θ. Under Haar θ has density (1 − cos θ)/π on [0, π], independent of the direction, which
  is uniform. In the pyramid where c_z = t is largest, c = t·(a, b, 1) with (a, b) gnomonic
  coordinates of the direction, whose solid angle over a rectangle [a0, a1] × [b0, b1] is
  F(a1, b1) − F(a0, b1) − F(a1, b0) + F(a0, b0), F(a, b) = arctan(ab/√(1 + a² + b²)). A cell's
  probability is, per pyramid, a 1-D integral over t of (1 − cos t)/π · solid angle / 4π.
- sphere-grid: in rotation-vector coordinates the Haar density is (1 − cos θ)/(4π² θ²) inside
  the ball θ ≤ π (the angle density over the shell area 4πθ²), 0 outside. A box's probability is
  ∫ ρ·Φ(ρ)·W(ρ) dρ: Φ(ρ) the angle of the circle of radius ρ inside the box's (x, y) rectangle
  (closed form), W(ρ) the integral over the box's z range, cut at the ball.

Each 1-D integral is Gauss–Legendre on the pieces between its kinks, through a cosine map that
absorbs the square-root ends of Φ; 8 nodes a piece give Σ P_i = 1 to 1e-10 at 50 bins, and
expected stds within 1e-7 of those with 16 nodes. The cube's 48 symmetries (signs and permutations of the axes) leave
every partition and the Haar measure unchanged, so only cells with sorted indices in one octant
are integrated.
"""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np
import pytest
from scipy import stats

from symbolctl.symbols.partitions import PARTITIONS
from symbolctl.symbols.relations import orientation_symbol
from symbolctl.tuning import uniformity as U

PI = np.pi
NODES = 8
ALPHA = 1e-4
"""False-alarm probability of each statistical check (the counts are seeded, so a pass is stable)."""
Z = float(stats.norm.isf(ALPHA / 2))  # two-sided: 3.89 sd
PAPER_ROUNDING = 0.005  # the paper gives two decimals


def _pieces(breaks: np.ndarray, lo: np.ndarray, hi: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights (..., pieces·m) of a Gauss rule on [lo, hi], split at `breaks` (..., k)."""
    s, w = np.polynomial.legendre.leggauss(m)
    s, w = (s + 1) / 2, w / 2
    edges = np.sort(np.concatenate([lo[..., None], np.clip(breaks, lo[..., None], hi[..., None]),
                                    hi[..., None]], axis=-1), axis=-1)
    a, b = edges[..., :-1, None], edges[..., 1:, None]
    # x = a + (b − a)(1 − cos πs)/2: x − a ∝ s² at both ends, so √(x − a) ends become smooth.
    x = a + (b - a) * (1 - np.cos(PI * s)) / 2
    wx = (b - a) * PI * np.sin(PI * s) / 2 * w
    shape = x.shape[:-2] + (-1,)
    return x.reshape(shape), wx.reshape(shape)


def _solid_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solid angle of the gnomonic rectangle [0, a] × [0, b] on the plane at distance 1."""
    return np.arctan(a * b / np.sqrt(1 + a * a + b * b))


def _stretched_box(x0, x1, y0, y1, z0, z1):
    """Haar probability of c ∈ [x0, x1] × [y0, y1] × [z0, z1] ⊂ [0, π]³, c the stretched vector."""
    total = 0.0
    for t0, t1, u0, u1, w0, w1 in ((z0, z1, x0, x1, y0, y1), (x0, x1, y0, y1, z0, z1), (y0, y1, z0, z1, x0, x1)):
        t, wt = _pieces(np.stack([u0, u1, w0, w1], axis=-1), t0, t1, NODES)
        t_pos = np.where(t > 0, t, 1.0)  # t = 0 only in zero-width pieces (weight 0)
        a0, a1, b0, b1 = (np.minimum(v[..., None] / t_pos, 1.0) for v in (u0, u1, w0, w1))
        omega = _solid_angle(a1, b1) - _solid_angle(a0, b1) - _solid_angle(a1, b0) + _solid_angle(a0, b0)
        total = total + np.sum(wt * (1 - np.cos(t)) / PI * omega / (4 * PI), axis=-1)
    return total


def _rotation_vector_box(x0, x1, y0, y1, z0, z1):
    """Haar probability of v ∈ [x0, x1] × [y0, y1] × [z0, z1] ⊂ [0, π]³, v the rotation vector.

    The z range is cut at the ball; z0 > 0 wherever the cut applies (z is the box's largest axis).
    """
    r_full = np.sqrt(np.maximum(PI**2 - z1**2, 0))  # below: the whole z range is in the ball
    r_none = np.sqrt(np.maximum(PI**2 - z0**2, 0))  # above: none of it
    breaks = np.stack([x0, x1, y0, y1, np.hypot(x0, y1), np.hypot(x1, y0), r_full, r_none], axis=-1)
    rho, w_rho = _pieces(breaks, np.hypot(x0, y0), np.hypot(x1, y1), NODES)
    r = np.where(rho > 0, rho, 1.0)  # ρ = 0 only in zero-width pieces

    def arc(f, v):
        return f(np.clip(v[..., None] / r, 0, 1))

    phi = np.maximum(np.minimum(arc(np.arccos, x0), arc(np.arcsin, y1))
                     - np.maximum(arc(np.arccos, x1), arc(np.arcsin, y0)), 0)
    z_top = np.clip(np.sqrt(np.maximum(PI**2 - rho**2, 0)), z0[..., None], z1[..., None])
    s, w = np.polynomial.legendre.leggauss(NODES)
    half = (z_top[..., None] - z0[..., None, None]) / 2
    theta = np.sqrt(rho[..., None] ** 2 + (z0[..., None, None] + half * (s + 1)) ** 2)
    density = np.sinc(theta / (2 * PI)) ** 2 / (8 * PI**2)  # (1 − cos θ)/(4π²θ²)
    return np.sum(w_rho * rho * phi * np.sum(density * w * half, axis=-1), axis=-1)


@cache
def cell_probabilities(partition: str, bins: int) -> np.ndarray:
    """The Haar probability of each of the partition's bins³ symbols, flat index (ix·n + iy)·n + iz."""
    if partition == "cubochoric":
        return np.full(bins**3, 1.0 / bins**3)
    assert bins % 2 == 0, "the octant decomposition needs 0 as a boundary"
    half = bins // 2
    upper = np.asarray(PARTITIONS[partition].boundaries(bins))[half:]  # 0 … π
    sorted_cells = np.array(list(itertools.combinations_with_replacement(range(half), 3)))
    box = [upper[sorted_cells[:, k] + d] for k in range(3) for d in (0, 1)]
    box_probability = _rotation_vector_box if partition == "sphere-grid" else _stretched_box
    p = np.concatenate([box_probability(*(b[i:i + 2000] for b in box)) for i in range(0, len(sorted_cells), 2000)])
    octant = np.empty((half, half, half))
    for perm in itertools.permutations(range(3)):
        octant[tuple(sorted_cells[:, k] for k in perm)] = p
    for axis in range(3):
        octant = np.concatenate([np.flip(octant, axis), octant], axis=axis)
    return octant.reshape(-1)


def expected_std(p: np.ndarray, samples: int) -> tuple[float, float]:
    """E[s] and sd(s) of the population std of multinomial(samples, p) counts (module docstring)."""
    n, m = float(samples), len(p)
    s2, s3 = float(np.sum(p**2)), float(np.sum(p**3))
    mean_s2 = (n * (n - 1) * s2 + n - n * n / m) / m
    var_s2 = (n * (n - 1) * (6 - 4 * n) * s2**2 + 4 * n * (n - 1) * (n - 2) * s3 + 2 * n * (n - 1) * s2) / m**2
    return float(np.sqrt(mean_s2) - var_s2 / (8 * mean_s2**1.5)), float(np.sqrt(var_s2 / (4 * mean_s2)))


def chi_square_upper_bound(expected: np.ndarray) -> tuple[np.ndarray, float]:
    """Pooling of cells with an expected count under 5 (into one cell), and the χ² bound at ALPHA."""
    small = expected < 5
    cells = int(np.count_nonzero(~small)) + int(small.any())
    return small, float(stats.chi2.isf(ALPHA, cells - 1))


def chi_square(counts: np.ndarray, expected: np.ndarray) -> tuple[float, float]:
    small, bound = chi_square_upper_bound(expected)
    observed = np.append(counts[~small], counts[small].sum()) if small.any() else counts
    wanted = np.append(expected[~small], expected[small].sum()) if small.any() else expected
    return float(np.sum((observed - wanted) ** 2 / wanted)), bound


STRETCHED = ["stretched-uniform", "stretched-adjusted", "haar-percentile"]
BINS, SAMPLES, SEED = 50, 12_500_000, 0  # 125,000 symbols, mean 100 as in the paper's protocol


@pytest.mark.parametrize("partition", ["sphere-grid", *STRETCHED])
def test_derived_probabilities_are_a_distribution_with_the_expected_shape(partition):
    p = cell_probabilities(partition, BINS)
    assert p.min() >= 0 and p.sum() == pytest.approx(1.0, abs=1e-9)
    cube = p.reshape(BINS, BINS, BINS)
    np.testing.assert_allclose(cube, np.transpose(cube, (2, 0, 1)), rtol=1e-12, atol=1e-18)
    if partition == "haar-percentile":
        # Its boundaries are the quantiles of c_x's marginal (haar.py, derived another way).
        np.testing.assert_allclose(cube.sum(axis=(1, 2)), 1 / BINS, rtol=1e-9)
    if partition == "sphere-grid":
        # Corners of [−π, π]³ lie outside the ball of rotation vectors: never activated.
        assert cube[0, 0, 0] == 0 and cube[BINS // 2, BINS // 2, BINS // 2] > 0


@pytest.mark.parametrize("partition", ["sphere-grid", *STRETCHED])
def test_derived_probabilities_fit_an_independent_numpy_sample(partition):
    # Another sampler (normalised 4-D Gaussians from numpy's Generator) through the numpy path.
    n, bins = 300_000, 6
    q = np.random.default_rng(2024).standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    counts = np.bincount(orientation_symbol(q, bins, partition), minlength=bins**3)
    value, bound = chi_square(counts, n * cell_probabilities(partition, bins))
    assert value < bound


@pytest.mark.parametrize("partition", list(PARTITIONS))
def test_kernel_table2_at_50_bins_matches_the_haar_measure(partition):
    p = cell_probabilities(partition, BINS)
    counts = U.activation_counts(partition, BINS, SAMPLES, seed=SEED)
    row = U.summarise(partition, BINS, SAMPLES, SEED, counts, seconds=0.0)
    mean, sd = expected_std(p, SAMPLES)
    assert abs(row.std - mean) < Z * sd, (row.std, mean, sd)
    # Every symbol's count, not just their spread: outside the ball nothing, elsewhere N·P_i.
    assert not counts[p == 0].any()
    value, bound = chi_square(counts[p > 0], SAMPLES * p[p > 0])
    assert value < bound


# The paper's Table 2 (10^8 rotations, 100³ symbols) and docs/symbols.md's figures for the other two
# (this kernel, seed 0): each a single draw around the derived expectation.
TABLE2 = {"sphere-grid": (101.31, 101.30), "stretched-uniform": (47.19, 47.18), "stretched-adjusted": (24.63, 24.63),
          "haar-percentile": (None, 20.98), "cubochoric": (None, 10.00)}


@pytest.mark.parametrize("partition", list(TABLE2))
def test_the_paper_and_readme_table2_are_the_derived_expectation(partition):
    mean, sd = expected_std(cell_probabilities(partition, 100), 10**8)
    for value in TABLE2[partition]:
        if value is not None:
            assert abs(value - mean) < Z * sd + PAPER_ROUNDING, (value, mean, sd)
    assert PARTITIONS[partition].paper_std == TABLE2[partition][0]
