"""Rotation math on arrays of unit quaternions (x, y, z, w: ROS order), vectorised over N.

Conventions (DESIGN.md): a rotation's vector is `v = r·θ` with θ ∈ [0, π], taken from the
quaternion with w ≥ 0. At w = 0 (θ = π exactly) q and −q give opposite vectors; the tie-break
keeps the first non-zero of (x, y, z) positive, so such a rotation always maps to the same face.
"""

from __future__ import annotations

import numpy as np

PI = np.pi


def as_quaternions(q: np.ndarray) -> np.ndarray:
    """`q` as a float64 array of shape (N, 4)."""
    q = np.asarray(q, dtype=np.float64)
    return q.reshape(-1, 4) if q.ndim == 1 else q


def quaternion_norms(q: np.ndarray) -> np.ndarray:
    """Euclidean norms of quaternions (N, 4); dividing by them is how transforms are normalised.

    Finite components too large to square (1e308) are scaled first instead of overflowing to
    inf, so such a quaternion normalises cleanly and no RuntimeWarning is printed.
    """
    with np.errstate(over="ignore"):
        norm = np.sqrt(np.einsum("ij,ij->i", q, q))
    inf = np.isinf(norm)
    if not inf.any():  # the usual case, without a reduction along each short row (slow in numpy)
        return norm
    huge = inf & np.all(np.isfinite(q), axis=1)
    if huge.any():
        scale = np.max(np.abs(q[huge]), axis=1, keepdims=True)
        norm[huge] = scale[:, 0] * np.sqrt(np.einsum("ij,ij->i", q[huge] / scale, q[huge] / scale))
    return norm


def vector_norms(v: np.ndarray) -> np.ndarray:
    """Euclidean norms of vectors (..., 3): `np.linalg.norm(v, axis=-1)` bit for bit (its squares summed left to
    right), without its reduction along each short row, slow in numpy on the grounding's batches."""
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)


def canonical(q: np.ndarray) -> np.ndarray:
    """The representative with w > 0, or at w = 0 with the first non-zero of x, y, z positive."""
    q = as_quaternions(q)
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    lead = np.where(x != 0, x, np.where(y != 0, y, z))
    flip = (w < 0) | ((w == 0) & (lead < 0))
    return np.where(flip[:, None], -q, q)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b (apply b, then a), broadcast over leading dimensions."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def conjugate(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    u, w = q[..., :3], q[..., 3:4]
    t = 2.0 * cross(u, v)
    return v + w * t + cross(u, t)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis (3), broadcast: `np.cross`'s products and differences, bit for bit, without
    its axis bookkeeping, which costs more than the arithmetic on the batches a transform tree composes."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


_TO_WXYZ = np.array([3, 0, 1, 2])
_FROM_WXYZ = np.array([1, 2, 3, 0])


def to_wxyz(q: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) x y z w as MuJoCo orders them: w x y z (a copy)."""
    return np.asarray(q, dtype=np.float64).take(_TO_WXYZ, axis=-1)


def from_wxyz(q_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's quaternions (..., 4) w x y z as x y z w (a copy)."""
    return np.asarray(q_wxyz, dtype=np.float64).take(_FROM_WXYZ, axis=-1)


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """Rotation vectors `r·θ`, θ ∈ [0, π], of unit quaternions (N, 4) → (N, 3)."""
    q = canonical(q)
    u, w = q[:, :3], q[:, 3]
    s = vector_norms(u)
    theta = 2.0 * np.arctan2(s, w)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 0, theta / s, 2.0)
    return u * scale[:, None]


def from_rotation_vector(v: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of rotation vectors (N, 3)."""
    v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
    theta = np.linalg.norm(v, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(theta > 0, np.sin(theta / 2) / theta, 0.5)
    return np.concatenate([v * k[:, None], np.cos(theta / 2)[:, None]], axis=1)


def radial_stretch(v: np.ndarray) -> np.ndarray:
    """The ball of radius π onto the cube [−π, π]³: `c = v·‖v‖₂/‖v‖∞` (paper Eq. 1), c(0) = 0."""
    v = np.asarray(v, dtype=np.float64)
    n2 = vector_norms(v)[..., None]
    a = np.abs(v)
    # ‖v‖∞ by two elementwise maxima: the same values as np.max along the last axis (NaN too), in a third of its
    # time on the grounding's (N, 3) batches.
    ninf = np.maximum(np.maximum(a[..., 0:1], a[..., 1:2]), a[..., 2:3])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ninf > 0, v * (n2 / ninf), 0.0)


def radial_unstretch(c: np.ndarray) -> np.ndarray:
    """Inverse of `radial_stretch`: `v = c·‖c‖∞/‖c‖₂`."""
    c = np.asarray(c, dtype=np.float64)
    n2 = np.linalg.norm(c, axis=-1, keepdims=True)
    ninf = np.max(np.abs(c), axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n2 > 0, c * (ninf / n2), 0.0)


def angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle θ ∈ [0, π] of unit quaternions (N, 4)."""
    q = as_quaternions(q)
    return 2.0 * np.arctan2(np.linalg.norm(q[:, :3], axis=1), np.abs(q[:, 3]))


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle (rad, in [0, π]) of the rotations from unit quaternions `a` to `b` (N, 4): their geodesic distance."""
    return angle(multiply(conjugate(a), b))


def slerp(q0: np.ndarray, q1: np.ndarray, a: np.ndarray | float) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions (N, 4), or one (4,), by fractions `a` (N,), the short way.

    The grounding's interpolated traces (`tftree`) are made with it, bit for bit: its operations stay as they are.
    """
    one = np.ndim(q0) == 1
    q0, q1 = as_quaternions(q0), as_quaternions(q1)
    a = np.asarray(a, dtype=np.float64).reshape(-1)
    dot = np.einsum("ij,ij->i", q0, q1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.clip(np.abs(dot), -1.0, 1.0)
    theta = np.arccos(dot)
    s = np.sin(theta)
    small = s < 1e-9
    with np.errstate(invalid="ignore", divide="ignore"):
        w0 = np.where(small, 1.0 - a, np.sin((1.0 - a) * theta) / s)
        w1 = np.where(small, a, np.sin(a * theta) / s)
    q = w0[:, None] * q0 + w1[:, None] * q1
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    return q[0] if one else q


def from_axis_angle(axis: np.ndarray, theta: np.ndarray | float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    half = np.asarray(theta, dtype=np.float64)[..., None] / 2
    return np.concatenate([axis * np.sin(half), np.cos(half)], axis=-1)


def from_matrix(m: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) from rotation matrices (N, 3, 3) (Shepperd's method)."""
    m = np.asarray(m, dtype=np.float64).reshape(-1, 3, 3)
    tr = np.trace(m, axis1=1, axis2=2)
    cands = np.stack([
        np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1], 1 + tr], 1),
        np.stack([1 + m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2], m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0],
                  m[:, 2, 1] - m[:, 1, 2]], 1),
        np.stack([m[:, 0, 1] + m[:, 1, 0], 1 - m[:, 0, 0] + m[:, 1, 1] - m[:, 2, 2], m[:, 1, 2] + m[:, 2, 1],
                  m[:, 0, 2] - m[:, 2, 0]], 1),
        np.stack([m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1], 1 - m[:, 0, 0] - m[:, 1, 1] + m[:, 2, 2],
                  m[:, 1, 0] - m[:, 0, 1]], 1),
    ], axis=1)
    diag = np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], 1)
    best = np.argmax(diag, axis=1)
    q = cands[np.arange(len(m)), best]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4)."""
    q = as_quaternions(q)
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)


def haar_random(rng: np.random.Generator, n: int) -> np.ndarray:
    """n rotations uniform under the Haar measure: normalised 4-D Gaussian quaternions."""
    q = rng.standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)
