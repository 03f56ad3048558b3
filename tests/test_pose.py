"""The Pose value type: exact, vectorised rigid-transform algebra, checked against 4x4 matrices."""

from __future__ import annotations

import numpy as np
import pytest

from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose


def random_poses(rng: np.random.Generator, n: int) -> Pose:
    return Pose(rng.normal(size=(n, 3)), so3.haar_random(rng, n))


def matrices(pose: Pose) -> np.ndarray:
    """Homogeneous 4x4 matrices (N, 4, 4) of poses (N,)."""
    n = len(pose.position)
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = so3.to_matrix(pose.orientation)
    m[:, :3, 3] = pose.position
    m[:, 3, 3] = 1.0
    return m


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


def test_compose_is_the_matrix_product(rng) -> None:
    a, b = random_poses(rng, 50), random_poses(rng, 50)
    np.testing.assert_allclose(matrices(a @ b), matrices(a) @ matrices(b), atol=1e-12)
    assert np.array_equal(matrices(a.compose(b)), matrices(a @ b))


def test_compose_is_the_formula_it_replaced(rng) -> None:
    """`p + R p'`, `q ⊗ q'`, operation for operation (the tree, the plan's and the simulator's waypoints)."""
    a, b = random_poses(rng, 20), random_poses(rng, 20)
    c = a @ b
    assert np.array_equal(c.position, a.position + so3.rotate(a.orientation, b.position))
    assert np.array_equal(c.orientation, so3.multiply(a.orientation, b.orientation))


def test_inverse_and_relative_to(rng) -> None:
    a, b = random_poses(rng, 50), random_poses(rng, 50)
    np.testing.assert_allclose(matrices(a.inverse()), np.linalg.inv(matrices(a)), atol=1e-12)
    np.testing.assert_allclose(matrices(b.relative_to(a)), np.linalg.inv(matrices(a)) @ matrices(b), atol=1e-12)
    np.testing.assert_allclose(matrices(a.inverse() @ b), matrices(b.relative_to(a)), atol=1e-12)
    back = a @ b.relative_to(a)
    np.testing.assert_allclose(back.position, b.position, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(back.orientation * b.orientation, axis=-1)), 1.0, atol=1e-12)


def test_relative_to_is_the_papers_formula(rng) -> None:
    """`p = R_refᵀ (p_t − p_ref)`, `R = R_refᵀ R_t`, operation for operation (bit for bit)."""
    ref, target = random_poses(rng, 20), random_poses(rng, 20)
    inv = so3.conjugate(ref.orientation)
    rel = target.relative_to(ref)
    assert np.array_equal(rel.position, so3.rotate(inv, target.position - ref.position))
    assert np.array_equal(rel.orientation, so3.multiply(inv, target.orientation))


def test_one_pose_gives_what_a_batch_of_one_gives(rng) -> None:
    """The learner and the simulator use single poses; the grounding batches: the same bits either way."""
    a, b = random_poses(rng, 1), random_poses(rng, 1)
    a1, b1 = Pose(a.position[0], a.orientation[0]), Pose(b.position[0], b.orientation[0])
    for batch, single in ((a @ b, a1 @ b1), (b.relative_to(a), b1.relative_to(a1)), (a.inverse(), a1.inverse()),
                          (a.canonical(), a1.canonical())):
        assert single.position.shape == (3,) and single.orientation.shape == (4,)
        assert np.array_equal(batch.position[0], single.position)
        assert np.array_equal(batch.orientation[0], single.orientation)


def test_apply_maps_points(rng) -> None:
    a = random_poses(rng, 1)
    points = rng.normal(size=(10, 3))
    homogeneous = np.c_[points, np.ones(10)] @ matrices(a)[0].T
    np.testing.assert_allclose(Pose(a.position[0], a.orientation[0]).apply(points), homogeneous[:, :3], atol=1e-12)


def test_one_pose_broadcasts_against_many(rng) -> None:
    one, many = random_poses(rng, 1), random_poses(rng, 5)
    one = Pose(one.position[0], one.orientation[0])
    composed = one @ many
    assert composed.position.shape == (5, 3) and composed.orientation.shape == (5, 4)
    second = one @ Pose(many.position[2], many.orientation[2])
    np.testing.assert_allclose(composed.position[2], second.position, atol=1e-15)
    np.testing.assert_allclose(composed.orientation[2], second.orientation, atol=1e-15)


def test_a_pose_unpacks_as_the_position_orientation_pair_it_replaced() -> None:
    pose = Pose.of([1, 2, 3], (0, 0, 0, 1))
    p, q = pose
    assert p is pose.position and q is pose[1] is pose.orientation
    assert p.dtype == q.dtype == np.float64 and p.tolist() == [1.0, 2.0, 3.0]


def test_identity_and_canonical() -> None:
    p = Pose.of([1, 2, 3], [0, 0, 0, -1])
    assert np.array_equal((Pose.identity() @ p).position, p.position)
    assert np.array_equal((p @ Pose.identity()).orientation, p.orientation)
    many = Pose.identity(4)
    assert many.position.shape == (4, 3) and np.array_equal(many.orientation, np.tile([0.0, 0, 0, 1], (4, 1)))
    assert Pose.of([0, 0, 0], [0, 0, 0, -1]).canonical().orientation.tolist() == [0, 0, 0, 1]
    flipped = Pose(np.zeros((2, 3)), np.array([[0.0, 0, 0, -1], [0.0, 0, 0, 1]])).canonical()
    assert flipped.orientation.tolist() == [[0, 0, 0, 1], [0, 0, 0, 1]]


def test_mujoco_quaternion_order_round_trips(rng) -> None:
    q = so3.haar_random(rng, 6)
    wxyz = so3.to_wxyz(q)
    assert np.array_equal(wxyz[:, 0], q[:, 3]) and np.array_equal(wxyz[:, 1:], q[:, :3])
    assert np.array_equal(so3.from_wxyz(wxyz), q)
    assert so3.to_wxyz([0.1, 0.2, 0.3, 0.9]).tolist() == [0.9, 0.1, 0.2, 0.3]


def test_slerp_goes_the_short_way_at_a_constant_rate_and_one_pair_is_a_batch_row(rng) -> None:
    # one slerp for the grounding's batches (tftree) and the physics' linear moves (one pair, one fraction)
    a = so3.haar_random(rng, 20)
    b = so3.multiply(a, so3.from_rotation_vector(rng.normal(0.0, 1.0, (20, 3))))
    s = rng.uniform(0.0, 1.0, 20)
    q = so3.slerp(a, -b, s)  # -b: the same rotation, the long way round as quaternions
    np.testing.assert_allclose(so3.angle_between(a, q), s * so3.angle_between(a, b), atol=1e-9)
    np.testing.assert_allclose(so3.angle_between(q, b), (1 - s) * so3.angle_between(a, b), atol=1e-9)
    np.testing.assert_allclose(so3.angle_between(a, so3.slerp(a, b, np.zeros(20))), 0.0, atol=1e-9)
    np.testing.assert_allclose(so3.angle_between(b, so3.slerp(a, b, np.ones(20))), 0.0, atol=1e-7)
    for i in range(3):
        assert np.array_equal(so3.slerp(a[i], b[i], s[i]), so3.slerp(a, b, s)[i])
