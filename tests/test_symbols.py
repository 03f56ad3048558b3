"""The symbols library: DESIGN.md's conventions, known values, and vectorised vs per-pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbolctl.formats.config import Relation
from symbolctl.geometry import so3
from symbolctl.symbols import relations as symbols
from symbolctl.symbols.partitions import PARTITIONS, stretched_adjusted_boundaries


def rot(axis: int, degrees: float) -> np.ndarray:
    return so3.from_axis_angle(np.eye(3)[axis], np.deg2rad(degrees))


def test_stretched_adjusted_boundaries_known_values() -> None:
    expected = [-math.pi, -1.600721, -0.497579, 0.497579, 1.600721, math.pi]
    np.testing.assert_allclose(PARTITIONS["stretched-adjusted"].boundaries(5), expected, atol=1e-6)
    np.testing.assert_allclose(stretched_adjusted_boundaries(5), expected, atol=1e-6)


@pytest.mark.parametrize(("axis", "degrees", "symbol"), [
    (0, 0, 62), (0, 90, 87), (0, -90, 37), (1, 90, 67), (1, -90, 57), (2, 90, 63), (2, -90, 61),
])
def test_orientation_symbol_known_values(axis: int, degrees: float, symbol: int) -> None:
    assert symbols.orientation_symbol(rot(axis, degrees)[None], 5)[0] == symbol


def test_identity_is_the_centre_for_every_odd_partition() -> None:
    for name in PARTITIONS:
        k = symbols.orientation_symbol(np.array([[0, 0, 0, 1.0]]), 5, name)[0]
        assert k == 62, name


def test_quaternion_sign_does_not_change_the_symbol() -> None:
    rng = np.random.default_rng(3)
    q = so3.haar_random(rng, 2000)
    for name in PARTITIONS:
        np.testing.assert_array_equal(symbols.orientation_symbol(q, 7, name),
                                      symbols.orientation_symbol(-q, 7, name), err_msg=name)


def test_w_zero_tie_break_is_fixed() -> None:
    q = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-0.6, 0.8, 0.0, 0.0]])
    c = so3.canonical(q)
    np.testing.assert_array_equal(c[0], [0, 1, 0, 0])
    np.testing.assert_array_equal(c[2], [0.6, -0.8, 0, 0])
    assert symbols.orientation_symbol(q[:1], 5)[0] == symbols.orientation_symbol(q[1:2], 5)[0]


def test_radial_stretch_maps_ball_to_cube_and_back() -> None:
    rng = np.random.default_rng(0)
    v = so3.rotation_vector(so3.haar_random(rng, 5000))
    c = so3.radial_stretch(v)
    np.testing.assert_allclose(np.max(np.abs(c), axis=1), np.linalg.norm(v, axis=1), atol=1e-12)
    np.testing.assert_allclose(so3.radial_unstretch(c), v, atol=1e-12)
    assert np.all(so3.radial_stretch(np.zeros((1, 3))) == 0)


def test_rotation_vector_round_trip() -> None:
    rng = np.random.default_rng(1)
    q = so3.canonical(so3.haar_random(rng, 1000))
    np.testing.assert_allclose(so3.canonical(so3.from_rotation_vector(so3.rotation_vector(q))), q, atol=1e-12)


def test_position_symbol_bins_threshold_and_ties() -> None:
    edge = symbols.position_boundaries(0.7, 4)[3]
    p = np.array([[0.0, 0.0, 0.0], [0.7, 0.7, 0.7], [-0.7, -0.7, -0.7], [0.71, 0, 0], [0.2, -0.5, 0.6],
                  [edge, 0, 0]])
    k = symbols.position_symbol(p, 0.7, 4)
    # 0 is a boundary for 4 bins: upper bin (2) on ties; ±ρ is inside; beyond ρ inactive.
    assert k[0] == (2 * 4 + 2) * 4 + 2
    assert k[1] == 63 and k[2] == 0 and k[3] == -1
    assert k[4] == (2 * 4 + 0) * 4 + 3
    assert k[5] == (3 * 4 + 2) * 4 + 2  # on the boundary between bins 2 and 3


def brute_relation(relation: Relation, p_ref, q_ref, p_t, q_t, partition: str) -> tuple[int, int]:
    """One pose pair, with rotation matrices and plain loops: the reference for the vectorised code."""
    r_ref = so3.to_matrix(q_ref)[0]
    r_t = so3.to_matrix(q_t)[0]
    p = r_ref.T @ (p_t - p_ref)
    r = r_ref.T @ r_t
    rho, n = relation.threshold, relation.position_bins
    if max(abs(p)) > rho:
        return -1, -1
    idx = []
    for x in p:
        edges = [-rho + 2 * rho * k / n for k in range(1, n)]
        idx.append(sum(1 for e in edges if x >= e))
    pos = (idx[0] * n + idx[1]) * n + idx[2]
    q = so3.from_matrix(r[None])[0]
    c = PARTITIONS[partition].to_cube(q[None])[0]
    bounds = PARTITIONS[partition].boundaries(relation.orientation_bins)[1:-1]
    m = relation.orientation_bins
    jdx = [sum(1 for e in bounds if x >= e) for x in c]
    return pos, (jdx[0] * m + jdx[1]) * m + jdx[2]


@pytest.mark.parametrize("partition", sorted(PARTITIONS))
def test_vectorised_relation_matches_per_pose(partition: str) -> None:
    rng = np.random.default_rng(7)
    n = 300
    p_ref, p_t = rng.uniform(-0.5, 0.5, (n, 3)), rng.uniform(-0.5, 0.5, (n, 3))
    q_ref, q_t = so3.haar_random(rng, n), so3.haar_random(rng, n)
    for relation in (Relation("A", "B", 0.6, 3, 5), Relation("A", "B", 0.6, 3, 1)):  # one bin: position only
        got = symbols.relation_symbols(relation, p_ref, q_ref, p_t, q_t, partition)
        for i in range(n):
            pos, ori = brute_relation(relation, p_ref[i], q_ref[i:i + 1], p_t[i], q_t[i:i + 1], partition)
            assert got.position[i] == pos
            assert got.orientation[i] == (ori if pos >= 0 else -1)


def test_relative_pose_known_value() -> None:
    p, q = symbols.relative_pose(np.array([[1.0, 0, 0]]), rot(2, 90)[None], np.array([[1.0, 1.0, 0]]),
                                 rot(2, 90)[None])
    np.testing.assert_allclose(p, [[1.0, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(so3.canonical(q), [[0, 0, 0, 1.0]], atol=1e-12)


def test_relation_atoms_follow_figure_8() -> None:
    relation = Relation("Gripper", "Workpiece", 0.7, 1, 5)
    assert symbols.relation_atoms(relation, 0, 16) == [("isInRelativeOrientation_16", "Gripper", "Workpiece")]
    assert symbols.relation_atoms(relation, -1, -1) == []
    door = Relation("WRF", "MachineDoor", 1.1, 4, 1)
    assert symbols.relation_atoms(door, 43, 0) == [("isInRelativePosition_43", "WRF", "MachineDoor")]


def test_margins() -> None:
    np.testing.assert_allclose(symbols.position_margin(np.array([[0.1, 0.2, -0.05]]), 0.7, 1), [0.5])
    # +90 deg about x is 1.7 deg from a boundary with 5 bins (DESIGN.md).
    m = symbols.orientation_margin_deg(rot(0, 90)[None], 5)[0]
    assert 1.6 < m < 1.8
    # The identity sits in the middle of the centre bin: 28.5 deg from its faces along an axis.
    assert 20 < symbols.orientation_margin_deg(np.array([[0, 0, 0, 1.0]]), 5)[0] <= 28.6


@pytest.mark.parametrize("partition", sorted(PARTITIONS))
def test_batch_kernel_gives_the_numpy_symbols(partition: str) -> None:
    """Big batches go through the fused numba kernel: pair for pair the same symbols as numpy."""
    rng = np.random.default_rng(11)
    n = 20_000
    p_ref, p_t = rng.uniform(-0.6, 0.6, (n, 3)), rng.uniform(-0.6, 0.6, (n, 3))
    q_ref, q_t = so3.haar_random(rng, n), so3.haar_random(rng, n)
    # Exact ties: targets on position boundaries, and relative rotations on orientation boundaries.
    edges = symbols.position_boundaries(0.6, 4)
    p_ref[:50], q_ref[:50] = 0.0, [0, 0, 0, 1.0]
    p_t[:50] = rng.choice(edges, (50, 3))
    b = PARTITIONS[partition].boundaries(5)[1:-1]
    if partition in ("sphere-grid", "stretched-uniform", "stretched-adjusted", "haar-percentile"):
        q_ref[50:100] = [0, 0, 0, 1.0]
        q_t[50:100] = so3.from_rotation_vector(np.stack([rng.choice(b, 50), np.zeros(50), np.zeros(50)], 1))
    for relation in (Relation("A", "B", 0.6, 4, 5), Relation("A", "B", 0.6, 1, 1)):
        fast = symbols.relation_symbols(relation, p_ref, q_ref, p_t, q_t, partition)
        slow = symbols.relation_symbols(relation, p_ref, q_ref, p_t, q_t, partition, kernel=False)
        np.testing.assert_array_equal(fast.position, slow.position)
        np.testing.assert_array_equal(fast.orientation, slow.orientation)
        assert (fast.position >= 0).any() and (fast.position < 0).any()


def test_planner_path_imports_neither_numba_nor_unified_planning() -> None:
    import subprocess
    import sys

    code = ("import sys\n"
            "from symbolctl.formats.config import load_config\n"
            "from symbolctl.grounding.ground import ground_scene\n"
            "from symbolctl.planning.waypoints import TaskPlanner\n"
            "import symbolctl.cli\n"
            "c = load_config('configs/machine_tending.yaml')\n"
            "ground_scene({'Gripper': ((0.4, -0.3, 0.45), (1, 0, 0, 0)),"
            " 'Workpiece': ((0.4, -0.3, 0.05), (0, 0, 0, 1)),"
            " 'MachineDoor': ((0.35, 0.35, 0.35), (0, 0, 0, 1)), 'MachineJaws': ((0.5, 0.5, 0.2), (0, 0, 0, 1))}, c)\n"
            "bad = [m for m in ('numba', 'unified_planning', 'mujoco', 'matplotlib', 'mcap') if m in sys.modules]\n"
            "assert not bad, bad\n")
    from pathlib import Path

    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1])


def test_one_orientation_bin_is_symbol_zero_as_every_partitions_map_and_binning_give() -> None:
    """`orientation_symbol` skips the partition's map for one bin per axis: its symbols are the map's and the
    binning's, for any quaternion (the world-relative relations of the configs have one orientation bin)."""
    q = np.vstack([so3.haar_random(np.random.default_rng(14), 200), [[0, 0, 0, 1.0], [0, 0, 0, -1.0], [1, 0, 0, 0],
                                                                     [0, 0, 0, 0], [np.nan] * 4, [np.inf, 0, 0, 1]]])
    for name, part in PARTITIONS.items():
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            i = symbols.bin_index(part.to_cube(q), part.boundaries(1))
        mapped = symbols.flat_index(i[:, 0], i[:, 1], i[:, 2], 1)
        assert symbols.orientation_symbol(q, 1, name).tolist() == mapped.tolist() == [0] * len(q), name
