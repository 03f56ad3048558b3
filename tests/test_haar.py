"""Haar-percentile boundaries: exact CDF, symmetry, agreement with sampling."""

import numpy as np
import pytest
from scipy import integrate

from symbolctl.geometry import so3
from symbolctl.symbols import haar


def test_shape_ends_symmetry_and_monotonic():
    for n in (1, 2, 5, 20, 100, 101):
        b = haar.haar_percentile_boundaries(n)
        assert b.shape == (n + 1,)
        assert b[0] == -np.pi and b[-1] == np.pi
        assert np.all(np.diff(b) > 0)
        np.testing.assert_array_equal(b, -b[::-1])
    assert not haar.haar_percentile_boundaries(10).flags.writeable


def test_boundaries_are_the_quantiles_of_the_exact_cdf():
    n = 100
    b = haar.haar_percentile_boundaries(n)
    np.testing.assert_allclose(haar.haar_marginal_cdf(b), np.arange(n + 1) / n, atol=1e-14)


@pytest.mark.parametrize("x", [0.2, 1.9, 3.0])
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
def test_cdf_density_matches_a_2d_quadrature_of_the_haar_density(x):
    # Independent of the 1-D reduction: integrate the density of c = stretch(v) over (y, z).
    # Haar in rotation-vector space is sin²(θ/2)/(2π²θ²) per volume; the stretch's Jacobian
    # makes that sin²(m/2)·m/(2π²‖c‖³) per volume of c, with m = ‖c‖∞ (= θ).
    def density(z, y):
        m = max(x, abs(y), abs(z))
        return np.sin(m / 2) ** 2 * m / (2 * np.pi**2 * (x * x + y * y + z * z) ** 1.5)

    cuts = [-np.pi, -x, x, np.pi]
    f = sum(integrate.dblquad(density, cuts[i], cuts[i + 1], cuts[j], cuts[j + 1],
                              epsabs=1e-10, epsrel=1e-8)[0]
            for i in range(3) for j in range(3))
    h = 1e-5
    df = (haar.haar_marginal_cdf(x + h) - haar.haar_marginal_cdf(x - h)) / (2 * h)
    assert df == pytest.approx(f, rel=1e-6)


def test_agrees_with_a_large_monte_carlo_sample():
    # 3·10⁶ Haar rotations (all three coordinates, which share the marginal): the empirical
    # CDF at each boundary is within 5 standard errors of k/n.
    n = 20
    b = haar.haar_percentile_boundaries(n)
    c = so3.radial_stretch(so3.rotation_vector(so3.haar_random(np.random.default_rng(7), 3_000_000)))
    x = np.sort(c[:, 0])
    empirical = np.searchsorted(x, b, side="right") / len(x)
    p = np.arange(n + 1) / n
    se = np.sqrt(p * (1 - p) / len(x))
    assert np.all(np.abs(empirical - p) <= 5 * se + 1e-12)


def test_boundaries_are_computed_once_per_bin_count():
    first = haar.haar_percentile_boundaries(100)
    assert haar.haar_percentile_boundaries(100) is first  # the cached array, not computed again
    assert haar.haar_percentile_boundaries(np.int64(100)) is first  # however the count is spelt
    assert haar.haar_percentile_boundaries(99) is not first


def test_rejects_zero_bins():
    with pytest.raises(ValueError, match="at least 1"):
        haar.haar_percentile_boundaries(0)
