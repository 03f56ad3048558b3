"""The cubochoric map: round trips, special values, reference values, equal volume."""

import numpy as np
import pytest
from scipy import stats

from symbolctl.geometry import so3
from symbolctl.symbols import cubochoric as cb

H = cb.HALF_EDGE


def _haar(n: int, seed: int) -> np.ndarray:
    return so3.haar_random(np.random.default_rng(seed), n)


def test_round_trip_quaternion_cube_quaternion():
    q = _haar(100_000, 1)
    back = cb.from_cube(cb.to_cube(q))
    assert np.abs(back - so3.canonical(q)).max() < 1e-9


def test_round_trip_cube_quaternion_cube():
    c = np.random.default_rng(2).uniform(-H, H, (100_000, 3))
    assert np.abs(cb.to_cube(cb.from_cube(c)) - c).max() < 1e-9


def test_q_and_minus_q_land_on_the_same_point():
    q = _haar(10_000, 3)
    np.testing.assert_array_equal(cb.to_cube(q), cb.to_cube(-q))


def test_lands_in_the_cube_and_reaches_its_faces_and_corners():
    c = cb.to_cube(_haar(100_000, 4))
    assert np.abs(c).max() <= H
    # 180° rotations: about an axis → a face centre; about a diagonal → a corner.
    c = cb.to_cube(so3.from_axis_angle(np.array([[1.0, 0, 0], [0, -1.0, 0], [1.0, 1.0, 1.0]]),
                                       np.array([np.pi, np.pi, np.pi])))
    np.testing.assert_allclose(c, [[H, 0, 0], [0, -H, 0], [H, H, H]], atol=1e-12)


def test_identity_is_the_centre():
    np.testing.assert_array_equal(cb.to_cube(np.array([0.0, 0.0, 0.0, 1.0])), [[0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(cb.from_cube(np.zeros(3)), [[0.0, 0.0, 0.0, 1.0]])


@pytest.mark.parametrize("theta", [1e-7, 0.3, np.pi / 2, 2.0, np.pi - 1e-6])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_rotation_about_a_coordinate_axis_stays_on_that_axis(theta, axis):
    # On an axis the cube coordinate is the homochoric radius times √(π/6)/SC (paper Eq. 20).
    e = np.eye(3)[axis]
    c = cb.to_cube(so3.from_axis_angle(e[None], np.array([theta])))[0]
    # θ − sin θ by its series where the direct difference cancels.
    w_minus_sin = theta**3 / 6 * (1 - theta**2 / 20) if theta < 1e-3 else theta - np.sin(theta)
    expected = np.sqrt(np.pi / 6) * np.cbrt(0.75 * w_minus_sin) / cb.SC
    np.testing.assert_allclose(c, e * expected, rtol=1e-12, atol=1e-300)
    c_neg = cb.to_cube(so3.from_axis_angle(e[None], np.array([-theta])))[0]
    np.testing.assert_allclose(c_neg, -e * expected, rtol=1e-12, atol=1e-300)


def test_reference_values_of_3drotations():
    # cube → homochoric pairs from orix's test data (generated with De Graef's 3Drotations,
    # rounded to 4 decimals), and the angle of cube (0, 0, 1).
    cube = np.array([[0, 0, 1], [0.1, 0.1, 0.2], [0.1, 0.1, -0.2], [0.5, 0.2, 0.1],
                     [-0.5, -0.2, 0.1], [0.2, 0.5, 0.1], [0.2, -0.5, 0.1], [1.0725, 0, 0]])
    ho = np.array([[0, 0, 1.2407], [0.0785, 0.0785, 0.2219], [0.0785, 0.0785, -0.2219],
                   [0.5879, 0.1801, 0.0827], [-0.5879, -0.1801, 0.0827], [0.1801, 0.5879, 0.0827],
                   [0.1801, -0.5879, 0.0827], [1.3307, 0, 0]])
    np.testing.assert_allclose(cb.cube_to_homochoric(cube), ho, atol=6e-5)
    np.testing.assert_allclose(cb.homochoric_to_cube(cb.cube_to_homochoric(cube)), cube, atol=1e-13)
    assert so3.angle(cb.from_cube(cube[:1]))[0] == pytest.approx(2.8418, abs=1e-4)


def test_haar_rotations_fill_the_cube_uniformly():
    # 8³ equal cells, 2·10⁵ Haar rotations: under uniformity the statistic is χ²(511); a
    # map off by even 1% in volume somewhere would push it far beyond the 1e-4 quantile.
    n_cells, n = 8, 200_000
    c = cb.to_cube(_haar(n, 5))
    counts, _ = np.histogramdd(c, bins=n_cells, range=[(-H, H)] * 3)
    expected = n / n_cells**3
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert chi2 < stats.chi2.ppf(1 - 1e-4, n_cells**3 - 1)
    # Sensitivity check of the test itself: the radially stretched cube (not equal-volume) fails.
    s = so3.radial_stretch(so3.rotation_vector(_haar(n, 5))) * (H / np.pi)
    counts_s, _ = np.histogramdd(s, bins=n_cells, range=[(-H, H)] * 3)
    assert float(((counts_s - expected) ** 2 / expected).sum()) > stats.chi2.ppf(1 - 1e-4, n_cells**3 - 1)


def test_equal_volume_jacobian_is_one():
    # Finite-difference volume of from_cube's image, measured in the homochoric ball where
    # Haar measure is Lebesgue: the Jacobian determinant of cube → ball must be 1 everywhere.
    c = np.random.default_rng(6).uniform(-0.95 * H, 0.95 * H, (200, 3))
    eps = 1e-6
    cols = [(cb.cube_to_homochoric(c + eps * e) - cb.cube_to_homochoric(c - eps * e)) / (2 * eps)
            for e in np.eye(3)]
    jac = np.linalg.det(np.stack(cols, axis=2))
    np.testing.assert_allclose(jac, 1.0, atol=1e-5)


def test_w_zero_tie_break_follows_so3_canonical():
    q = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    c = cb.to_cube(q)
    np.testing.assert_array_equal(c[0], c[1])
    assert c[0, 1] > 0


def test_angle_between_is_the_geodesic_angle_either_way_round():
    a = so3.from_axis_angle(np.array([[0.0, 0, 1], [1.0, 0, 0]]), np.array([0.3, 2.0]))
    b = so3.multiply(a, so3.from_axis_angle(np.array([[1.0, 1, 0], [0, 0, 1.0]]), np.array([0.5, 3.0])))
    assert np.allclose(so3.angle_between(a, b), [0.5, 3.0])
    assert np.allclose(so3.angle_between(b, a), [0.5, 3.0])
    assert np.allclose(so3.angle_between(a, -a), 0.0)  # q and -q are one rotation
