"""The transform tree: chains against 4x4 matrices, zero-order hold, interpolation, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fixtures_mcap import world_pose_reference, write_cell_log

from symbolctl.errors import GroundingError
from symbolctl.geometry import so3
from symbolctl.grounding.tftree import BrokenChain, TransformTree
from symbolctl.logs.reader import PoseLogReader
from symbolctl.logs.transforms import Transforms

T0 = 1_700_000_000_000_000_000


def _tr(rows: list[tuple[int, int, int, tuple, tuple]], static: bool = False) -> Transforms:
    n = len(rows)
    return Transforms(np.array([r[0] for r in rows], np.int64), np.array([r[1] for r in rows], np.int32),
                      np.array([r[2] for r in rows], np.int32), np.array([r[3] for r in rows], float),
                      np.array([r[4] for r in rows], float), np.full(n, static), np.zeros(n, np.int32))


def test_world_poses_of_the_arm_chain_match_matrix_composition(tmp_path: Path) -> None:
    path = write_cell_log(tmp_path / "cell.mcap", duration_s=1.0)
    reader = PoseLogReader([path])
    tr, _ = reader.read_all()
    tree = TransformTree(reader.frames)
    tree.add(tr)
    idx = {name: i for i, name in enumerate(reader.frames)}
    chain = tree.chain(idx["tcp"], idx["world"])
    assert [reader.frames[c] for c in chain] == ["tcp", "tool0", "link_6", "link_5", "link_4", "link_3",
                                                 "link_2", "link_1", "base_link"]
    times = T0 + np.arange(0, 1_000_000_000, 10_000_000)
    p, q = tree.world_poses({idx["tcp"]: chain}, times)[idx["tcp"]]
    for k in (0, 37, 99):
        p_ref, q_ref = world_pose_reference("tcp", (times[k] - T0) / 1e9)
        np.testing.assert_allclose(p[k], p_ref, atol=1e-12)
        assert so3.angle(so3.multiply(so3.conjugate(q_ref), q[k]))[0] < 1e-9


def test_zero_order_hold_and_interpolation() -> None:
    names = ["world", "a"]
    q1 = so3.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.pi / 2)
    rows = [(0, 0, 1, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), (10, 0, 1, (1.0, 0.0, 0.0), tuple(q1))]
    hold = TransformTree(names)
    hold.add(_tr(rows))
    p, q = hold.edge_at(1, np.array([0, 5, 10, 20]))
    np.testing.assert_array_equal(p[:, 0], [0.0, 0.0, 1.0, 1.0])
    lerp = TransformTree(names, interpolate=True)
    lerp.add(_tr(rows))
    p, q = lerp.edge_at(1, np.array([5, 20]))
    np.testing.assert_allclose(p[:, 0], [0.5, 1.0])
    np.testing.assert_allclose(so3.angle(q), [np.pi / 4, np.pi / 2], atol=1e-12)
    with pytest.raises(GroundingError, match=r"no transform 'world' → 'a' at or before t=-1 ns"):
        hold.edge_at(1, np.array([-1]))


def test_slerp_is_shortest_path_and_unit() -> None:
    q0 = np.array([[0.0, 0.0, 0.0, 1.0]])
    q1 = -so3.from_axis_angle(np.array([[1.0, 0.0, 0.0]]), np.array([0.4]))
    q = so3.slerp(q0, q1, np.array([0.5]))
    np.testing.assert_allclose(so3.angle(q), [0.2], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)


def test_statics_merge_by_child_and_hold_at_all_times() -> None:
    tree = TransformTree(["world", "a", "b"])
    tree.add(_tr([(0, 0, 1, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))], static=True))
    tree.add(_tr([(0, 1, 2, (0.0, 2.0, 0.0), (0.0, 0.0, 0.0, 1.0))], static=True))
    tree.add(_tr([(5, 0, 1, (3.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))], static=True))  # replaces the first
    chain = tree.chain(2, 0)
    p, _ = tree.world_poses({2: chain}, np.array([-100, 10**18]))[2]
    np.testing.assert_allclose(p, [[3.0, 2.0, 0.0]] * 2)
    assert tree.ready_time(chain) == 0


def test_broken_chain_and_tf2s_reparenting_and_static_timed_rules() -> None:
    # Re-parenting and an edge both static and timed were errors; tf2 accepts both (issue 11), and so does the
    # tree, with a warning each (the rules in detail: tests/test_real_recordings.py).
    tree = TransformTree(["world", "a", "b", "cam"])
    tree.add(_tr([(0, 3, 2, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]))
    with pytest.raises(BrokenChain) as info:
        tree.chain(2, 0)
    assert info.value.frame == 3 and info.value.chain == [2]
    tree.add(_tr([(7, 0, 2, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]))
    assert tree.chain(2, 0, at=7) == [2]
    tree.add(_tr([(8, 3, 2, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))], static=True))
    assert tree.edges[2].parents_at(np.array([6, 7, 8, 9])).tolist() == [3, 0, 3, 3]  # the static one at t=8
    assert [w.split(";")[0] for w in tree.warnings] == [
        "frame 'b' has more than one parent: 'cam' and 'world' (from t=7 ns)",
        "the edge 'cam' → 'b' is published both as a static and as a timed transform"]


def test_prune_keeps_the_sample_a_later_hold_needs() -> None:
    tree = TransformTree(["world", "a"])
    tree.add(_tr([(t, 0, 1, (float(t), 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)) for t in range(0, 100, 10)]))
    tree.prune(55)
    assert tree.edges[1].t.tolist() == [50, 60, 70, 80, 90]
    p, _ = tree.edge_at(1, np.array([55, 95]))
    np.testing.assert_array_equal(p[:, 0], [50.0, 90.0])
    assert tree.sample_times([1], 55, 80).tolist() == [60, 70, 80]


def _deep_chain(depth: int) -> tuple[TransformTree, list[int]]:
    """world ← f1 ← f2 ← … ← f<depth>, each 1 mm along x and a quarter turn about z, timed."""
    names = ["world"] + [f"f{k}" for k in range(1, depth + 1)]
    q = tuple(so3.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.pi / 2).tolist())
    tree = TransformTree(names)
    tree.add(_tr([(0, k - 1, k, (0.001, 0.0, 0.0), q) for k in range(1, depth + 1)]))
    return tree, tree.chain(depth, 0)


def test_a_chain_as_deep_as_the_limit_composes_without_recursion() -> None:
    from symbolctl.grounding.tftree import MAX_CHAIN_DEPTH
    tree, chain = _deep_chain(MAX_CHAIN_DEPTH)  # deeper than Python's default recursion limit
    assert len(chain) == MAX_CHAIN_DEPTH
    poses = tree.world_poses({MAX_CHAIN_DEPTH: chain, 4: chain[-4:]}, np.array([0, 5]))
    # 1000 quarter turns are 250 full turns; the 1 mm steps go round a square 250 times: back at x = 0.
    np.testing.assert_allclose(poses[MAX_CHAIN_DEPTH][0], [[0.0, 0.0, 0.0]] * 2, atol=1e-9)
    np.testing.assert_allclose(np.abs(poses[MAX_CHAIN_DEPTH][1][:, 3]), [1.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(poses[4][0][0], [0.0, 0.0, 0.0], atol=1e-15)  # f4 closes the first square


def test_a_chain_deeper_than_the_limit_is_an_error() -> None:
    from symbolctl.grounding.tftree import MAX_CHAIN_DEPTH
    with pytest.raises(GroundingError, match=r"the chain of transforms from frame 'f1001' to the root 'world' is "
                                             r"more than 1,000 frames deep \(the limit\)"):
        _deep_chain(MAX_CHAIN_DEPTH + 1)


def test_held_poses_are_composed_where_a_chain_changes_with_the_bits_of_composing_every_row() -> None:
    """world → a (static) → b (10 ns) → c (static) → d (7 ns) → f (7 ns, d's stamps: one message's transforms)
    → g (10 ns), and world → e (3 ns), at times that fall between samples and on them: each pose equals its chain
    composed edge by edge over all times, bit for bit, and `changes` lists the rows a pose can change at."""
    from symbolctl.geometry.pose import Pose

    rng = np.random.default_rng(14)
    names = ["world", "a", "b", "c", "d", "e", "f", "g"]

    def rows(parent: int, child: int, stamps: np.ndarray) -> list:
        q = rng.normal(size=(len(stamps), 4))
        return [(int(t), parent, child, tuple(rng.normal(size=3)), tuple(qk / np.linalg.norm(qk)))
                for t, qk in zip(stamps, q)]

    tree = TransformTree(names)
    tree.add(_tr(rows(0, 1, np.zeros(1)) + rows(2, 3, np.zeros(1)), static=True))
    tree.add(_tr(rows(1, 2, np.arange(0, 300, 10)) + rows(3, 4, np.arange(0, 300, 7))
                 + rows(0, 5, np.arange(0, 300, 3)) + rows(4, 6, np.arange(0, 300, 7))
                 + rows(6, 7, np.arange(0, 300, 10))))
    chains = {4: tree.chain(4, 0), 2: tree.chain(2, 0), 5: tree.chain(5, 0), 7: tree.chain(7, 0), 0: []}
    times = np.unique(rng.integers(0, 300, 120))
    changes: dict = {}
    held = tree.world_poses(chains, times, changes)
    for frame, chain in chains.items():
        pose = Pose.identity(len(times))
        for c in reversed(chain):
            pose = pose @ tree.edge_at(c, times)
        for got, want in zip(held[frame], pose):
            assert got.shape == want.shape and got.view(np.int64).tobytes() == want.view(np.int64).tobytes()
        rows_changed = changes[frame]
        assert rows_changed[0] == 0 and np.all(np.diff(rows_changed) > 0)
        between = np.setdiff1d(np.arange(len(times)), rows_changed)
        np.testing.assert_array_equal(held[frame][0][between], held[frame][0][between - 1])
    assert len(changes[0]) == 1 and len(changes[2]) < len(changes[4]) < len(times)


def test_a_batch_is_added_child_by_child_in_stamp_order_the_first_read_first() -> None:
    """`add` takes each child's rows as a view when they are one run (as decoded batches come) and gathers them
    otherwise; either way a child's samples are taken in stamp order, the first read first among equal stamps (so
    the later read wins a tie, and a frame's parents appear in stamp order), as a sort by child and stamp gives."""
    rng = np.random.default_rng(14)
    rows = [(int(t), int(rng.choice([0, 1])) if child == 2 else child - 1, child, tuple(rng.normal(size=3).tolist()),
             (0.0, 0.0, 0.0, 1.0)) for child in (1, 2, 3) for t in rng.choice(40, 30)]
    read = [rows[i] for i in rng.permutation(len(rows))]  # the children interleaved: no child is one run
    by_child = sorted(read, key=lambda r: r[2])  # one run per child, stamps out of order (a stable sort)
    by_stamp = sorted(read, key=lambda r: (r[2], r[0]))  # the order a sort by child and stamp gives
    got = []
    for batch in (read, by_child, by_stamp):
        tree = TransformTree(["world", "a", "b", "c"])
        tree.add(_tr(batch))
        for e in tree.edges.values():
            e.settle()
        got.append((tree.warnings, {c: (e.t.tolist(), e.p.tolist(), e.par.tolist(), e.parent)
                                    for c, e in tree.edges.items()}))
    assert got[0] == got[1] == got[2]
    for c, (t, p, par, _) in got[0][1].items():
        want = [r for r in by_stamp if r[2] == c]
        assert (t, p, par) == ([r[0] for r in want], [list(r[3]) for r in want], [r[1] for r in want])
    assert len(got[0][0]) == 1 and "more than one parent" in got[0][0][0]
