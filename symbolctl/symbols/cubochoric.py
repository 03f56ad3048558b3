"""The equal-volume cubochoric map of SO(3) onto a cube (Roşca, Morawiec, De Graef 2014).

Roşca D., Morawiec A., De Graef M., "A new method of constructing a grid in the space of 3D
rotations and its applications to texture analysis", Modelling Simul. Mater. Sci. Eng. 22 (2014)
075013. A rotation goes quaternion → homochoric vector (the ball of radius (3π/4)^(1/3), where
the Haar measure is the Lebesgue measure) → cubochoric vector (the cube of edge π^(2/3), with the
same volume π²). Both steps preserve volume, so Haar-uniform rotations land uniformly in the cube
and constant bins there have equal probability.

The cube → ball direction and the pyramid bookkeeping follow DAMASK's vectorised
`Rotation.cu2ho` / `Rotation.ho2cu` (python/damask/_rotation.py) and orix's
`orix/quaternion/_conversions.py::cu2ho_single`, which both transcribe the paper's Eqs. (16)–(20).
Two steps are our own, for precision: the inverse of the square-to-disc step solves its angle in
closed form through the half-angle tangent (DAMASK uses `arccos` of a ratio, which loses half
the digits near a symmetry plane), and the homochoric radius → rotation angle step uses Newton's method on
`ω − sin ω = 4|h|³/3` instead of EMsoft's 16-term polynomial fit (good to ~1e-10 only).

Conventions: quaternions are x y z w (ROS order) and are first made canonical with
`so3.canonical` (w ≥ 0; at w = 0 the first non-zero of x, y, z positive), so q and −q land on
the same cube point, and a 180° rotation always on the same face.

`symbolctl/symbols/_orientation_kernel.py` repeats `to_cube` operation by operation for the fused Table 2
kernel; a change here must be made there too (tests/test_uniformity.py checks they agree).
"""

from __future__ import annotations

import numpy as np

from symbolctl.geometry import so3

PI = np.pi
HALF_EDGE = float(PI ** (2 / 3) / 2)
"""Half the cube's edge: the cube is [−HALF_EDGE, HALF_EDGE]³, volume π²."""

BALL_RADIUS = float((3 * PI / 4) ** (1 / 3))
"""Radius of the homochoric ball (volume π², the Haar volume of SO(3) in these units)."""

# The paper's constants: the cube is scaled by SC to half-edge BETA before the pyramid maps.
SC = float((PI / 6) ** (1 / 6))
BETA = float(PI ** (5 / 6) / 6 ** (1 / 6) / 2)
SQRT2 = float(np.sqrt(2.0))
SQRT2_PLUS_1 = SQRT2 + 1.0
PREF = float(BALL_RADIUS * 2 ** 0.25 / BETA)          # square → disc scale (forward)
PREF_INV = float(BETA / (BALL_RADIUS * 2 ** 0.25))    # its inverse
SQRT_6_PI = float(np.sqrt(6 / PI))
SQRT_PI_6 = float(np.sqrt(PI / 6))
SQRT_PI_24 = float(np.sqrt(PI / 24))
PI_12 = PI / 12
TWELVE_PI = 12 / PI
SERIES_BELOW = 0.25  # ω below which ω − sin ω is summed as a series (no cancellation)


def omega_minus_sin(omega: np.ndarray) -> np.ndarray:
    """`ω − sin ω` without cancellation at small ω (Taylor series below 0.25, 5 terms: error < 1e-17)."""
    omega = np.asarray(omega, dtype=np.float64)
    w2 = omega * omega
    series = omega * w2 / 6.0 * (1.0 - w2 / 20.0 * (1.0 - w2 / 42.0 * (1.0 - w2 / 72.0 * (1.0 - w2 / 110.0))))
    return np.where(omega < SERIES_BELOW, series, omega - np.sin(omega))


def _pyramid(xyz: np.ndarray) -> np.ndarray:
    """0 where |z| is largest, 1 where |x| is, 2 where |y| is (ties: z before x before y)."""
    a = np.abs(xyz)
    return np.where((a[:, 0] <= a[:, 2]) & (a[:, 1] <= a[:, 2]), 0,
                    np.where((a[:, 1] <= a[:, 0]) & (a[:, 2] <= a[:, 0]), 1, 2))


# Per pyramid, the permutation that brings its dominant axis last, and the one that undoes it.
_FORWARD = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])
_BACKWARD = np.array([[0, 1, 2], [2, 0, 1], [1, 2, 0]])


def to_homochoric(q_xyzw: np.ndarray) -> np.ndarray:
    """Homochoric vectors `h = r̂·(3(ω − sin ω)/4)^(1/3)` of unit quaternions (N, 4) → (N, 3)."""
    q = so3.canonical(q_xyzw)
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    s = np.sqrt((x * x + y * y) + z * z)
    omega = 2.0 * np.arctan2(s, w)
    f = np.cbrt(0.75 * omega_minus_sin(omega))
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(s > 0, f / s, 0.0)
    return np.stack([x * k, y * k, z * k], axis=1)


def homochoric_to_cube(h: np.ndarray) -> np.ndarray:
    """The ball of radius BALL_RADIUS onto the cube (paper's inverse maps, Eqs. (20)–(16))."""
    h = np.asarray(h, dtype=np.float64).reshape(-1, 3)
    p = _pyramid(h)
    hp = np.take_along_axis(h, _FORWARD[p], axis=1)
    x3, y3, z3 = hp[:, 0], hp[:, 1], hp[:, 2]
    rs = np.sqrt((x3 * x3 + y3 * y3) + z3 * z3)
    with np.errstate(invalid="ignore", divide="ignore"):
        # Ball → "sphere grid" cylinder-like coordinates: undo the Lambert step on the pyramid.
        k = np.where(rs > 0, np.sqrt(2.0 * rs / (rs + np.abs(z3))), 0.0)
        tx, ty = x3 * k, y3 * k
        # Disc → square: with t ∈ [−1, 1] the disc's slope, the square's angle
        # u = (π/12)·(minor/major) solves √2·sin u = t·(√2·cos u − 1). In τ = tan(u/2) that is
        # a quadratic whose stable root is τ = t / ((√2 + 1)(√2 + √(2 + t²))); then
        # cos u = (1 − τ²)/(1 + τ²), with no loss of digits anywhere (|τ| ≤ tan(π/24)).
        major_x = np.abs(ty) <= np.abs(tx)
        t = np.where(major_x, ty / tx, tx / ty)
        tau = t / (SQRT2_PLUS_1 * (SQRT2 + np.sqrt(2.0 + t * t)))
        tau2 = tau * tau
        u = 2.0 * np.arctan(tau)
        cu = (1.0 - tau2) / (1.0 + tau2)
        radius = np.sqrt(tx * tx + ty * ty)
        major = PREF_INV * radius * np.sqrt((SQRT2 - cu) / (3.0 - 2.0 * SQRT2 * cu))
        major = np.where(major_x, np.copysign(major, tx), np.copysign(major, ty))
        minor = major * (TWELVE_PI * u)
    on_axis = radius == 0
    major = np.where(on_axis, 0.0, major)
    minor = np.where(on_axis, 0.0, minor)
    zc = np.where(z3 < 0, -rs, rs) * SQRT_PI_6
    c = np.stack([np.where(major_x, major, minor), np.where(major_x, minor, major), zc], axis=1) / SC
    return np.take_along_axis(c, _BACKWARD[p], axis=1)


def to_cube(q_xyzw: np.ndarray) -> np.ndarray:
    """Cubochoric coordinates in [−HALF_EDGE, HALF_EDGE]³ of unit quaternions (N, 4) x y z w.

    Args:
        q_xyzw: unit quaternions, shape (N, 4) or (4,), x y z w; q and −q give the same point.

    Returns:
        (N, 3) cube coordinates; the identity maps to 0, a rotation by θ about a coordinate
        axis to `±(π/6)^(1/2)·(3(θ − sin θ)/4)^(1/3)/SC` on that axis.
    """
    return homochoric_to_cube(to_homochoric(q_xyzw))


def cube_to_homochoric(c: np.ndarray) -> np.ndarray:
    """The cube onto the homochoric ball (paper's Eqs. (16)–(20), as DAMASK's `cu2ho`)."""
    c = np.asarray(c, dtype=np.float64).reshape(-1, 3)
    p = _pyramid(c)
    cp = np.take_along_axis(c, _FORWARD[p], axis=1) * SC
    X, Y, Z = cp[:, 0], cp[:, 1], cp[:, 2]
    major_x = np.abs(Y) <= np.abs(X)
    with np.errstate(invalid="ignore", divide="ignore"):
        major = np.where(major_x, X, Y)
        u = PI_12 * np.where(major_x, Y, X) / major
        cu, su = np.cos(u), np.sin(u)
        qq = PREF * major / np.sqrt(SQRT2 - cu)
        t_major = (SQRT2 * cu - 1.0) * qq
        t_minor = SQRT2 * su * qq
        tx = np.where(major_x, t_major, t_minor)
        ty = np.where(major_x, t_minor, t_major)
        a = tx * tx + ty * ty
        k = np.sqrt(1.0 - a * (PI / 24.0) / (Z * Z))
        hz = SQRT_6_PI * Z - a * SQRT_PI_24 / Z
    on_axis = (X == 0) & (Y == 0)
    h = np.stack([np.where(on_axis, 0.0, tx * k), np.where(on_axis, 0.0, ty * k),
                  np.where(on_axis, SQRT_6_PI * Z, hz)], axis=1)
    h = np.where((Z == 0)[:, None], 0.0, h)
    return np.take_along_axis(h, _BACKWARD[p], axis=1)


def _angle_of_homochoric_radius(r: np.ndarray) -> np.ndarray:
    """ω ∈ [0, π] with `ω − sin ω = 4r³/3` (Newton from the cube-root start, converges from above)."""
    target = (4.0 / 3.0) * r * r * r
    omega = np.minimum(np.cbrt(6.0 * target), PI)  # ω³/6 ≥ ω − sin ω: a start at or below the root
    for _ in range(8):
        slope = 2.0 * np.sin(0.5 * omega) ** 2  # 1 − cos ω without cancellation
        with np.errstate(invalid="ignore", divide="ignore"):
            step = np.where(slope > 0, (omega_minus_sin(omega) - target) / slope, 0.0)
        omega = np.clip(omega - step, 0.0, PI)
    return omega


def homochoric_to_quaternion(h: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) x y z w, canonical, of homochoric vectors (N, 3)."""
    h = np.asarray(h, dtype=np.float64).reshape(-1, 3)
    r = np.sqrt(np.sum(h * h, axis=1))
    omega = _angle_of_homochoric_radius(r)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(r > 0, np.sin(0.5 * omega) / r, 0.0)
    q = np.concatenate([h * k[:, None], np.cos(0.5 * omega)[:, None]], axis=1)
    return so3.canonical(q)


def from_cube(c: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) x y z w with w ≥ 0 of cubochoric coordinates (N, 3): `to_cube`'s inverse.

    Args:
        c: points of the cube [−HALF_EDGE, HALF_EDGE]³, shape (N, 3) or (3,).

    Returns:
        (N, 4) canonical unit quaternions (`so3.canonical`).
    """
    return homochoric_to_quaternion(cube_to_homochoric(c))
