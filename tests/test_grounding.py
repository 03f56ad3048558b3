"""Grounding logs and scenes: the cell's states and events, debounce, filters, bad input."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from fixtures_mcap import (
    CELL_CONFIG,
    DOOR_X,
    DOOR_Z,
    FoxgloveProtobufLog,
    Ros2Log,
    world_pose_reference,
    write_cell_log,
    write_config,
)

from symbolctl.errors import ConfigError, GroundingError, PoseLogError
from symbolctl.formats.config import load_config
from symbolctl.formats.trace import read_trace, write_trace
from symbolctl.grounding.ground import DEFAULT_MIN_DWELL_S, ground_log, ground_scene
from symbolctl.grounding.states import ground_poses

T0 = 1_700_000_000_000_000_000


@pytest.fixture(scope="module")
def cell(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    tmp = tmp_path_factory.mktemp("cell")
    return write_cell_log(tmp / "cell.mcap"), load_config(write_config(tmp))


def _door(state: frozenset) -> list[str]:
    return sorted(p for p, a, b in state if b == "Door")


def test_cell_log_grounds_door_opening_at_its_true_time(cell) -> None:
    path, config = cell
    trace = ground_log([path], config)
    # World → Door: 4 bins of 0.55 m per axis; y crosses 0.55 at exactly t = 3 s.
    door_changes = [r for r in trace.records if getattr(r, "add", None) and any(b == "Door" for _, _, b in r.add)]
    assert len(door_changes) == 1
    assert abs(door_changes[0].t_ns - (T0 + 3_000_000_000)) < 40_000_000  # within a camera frame or so
    assert _door(trace.state_at(T0 + 1_000_000_000)) == ["isInRelativePosition_59"]
    assert _door(trace.state_at(T0 + 5_000_000_000)) == ["isInRelativePosition_63"]
    # The first camera estimate is logged 50 ms late but stamped at capture: its stamp counts.
    assert trace.header["time_range"][0] == T0


def test_cell_states_match_exact_poses_and_debounce_keeps_raw_onsets(cell) -> None:
    path, config = cell
    raw = ground_log([path], config, min_dwell=0.0)
    states = raw.states()
    checked = 0
    for (t_a, state), (t_b, _) in zip(states, states[1:] + [(raw.header["time_range"][1], None)]):
        if t_b - t_a < 60_000_000:
            continue
        t = (t_a + t_b) // 2
        t_arm = (t - T0) // 10_000_000 * 10_000_000  # the arm's last sample (100 Hz, held)
        poses = {name: world_pose_reference(frame, s) for name, frame, s in
                 [("Gripper", "tcp", t_arm / 1e9), ("Workpiece", "workpiece", 0.0),
                  ("Door", "door_marker", (t - T0) / 1e9)]}
        expected = ground_poses(config, {k: v[0] for k, v in poses.items()}, {k: v[1] for k, v in poses.items()})[0]
        assert state == expected
        checked += 1
    assert checked >= 10
    debounced = ground_log([path], config)
    raw_times = {t for t, _ in states}
    for t, _ in debounced.states()[1:]:
        assert t in raw_times  # a change is dated to its onset
        for r in debounced.records:
            if getattr(r, "t_ns", None) == t and hasattr(r, "add"):
                assert r.add <= raw.state_at(t)


def test_events_carry_state_and_world_poses(cell) -> None:
    path, config = cell
    trace = ground_log([path], config)
    events = trace.events()
    assert [(e.kind, e.argument) for e in events] == [("start", "open_door"), ("grasp", None), ("release", None),
                                                      ("stop", None)]
    for e in events:
        assert e.state == trace.state_at(e.t_ns)
        assert set(e.poses) == {"World", "Gripper", "Workpiece", "Door"}
        p_ref, _ = world_pose_reference("tcp", (e.t_ns - T0) / 1e9)
        np.testing.assert_allclose(e.poses["Gripper"][0], p_ref, atol=1e-9)
        assert abs(e.poses["Door"][0][0] - DOOR_X) < 0.01 and abs(e.poses["Door"][0][2] - DOOR_Z) < 0.01
        assert abs(e.poses["Workpiece"][0][0] - 0.6) < 0.01  # camera noise is 1 mm
    assert events[0].poses["World"] == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))


def test_debounce_suppresses_boundary_flicker(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    path = write_cell_log(tmp_path / "hover.mcap", duration_s=4.0, noise_m=0.003,
                          door=lambda t: 0.55 + 0.0 * np.asarray(t))
    raw = ground_log([path], config, min_dwell=0.0)
    debounced = ground_log([path], config)
    door_flips = lambda tr: sum(1 for r in tr.records if any(b == "Door" for _, _, b in getattr(r, "add", ())))  # noqa: E731
    assert door_flips(raw) > 10  # the camera noise straddles the 0.55 m boundary
    assert door_flips(debounced) <= 2
    assert DEFAULT_MIN_DWELL_S == 0.15


def test_rate_interpolate_and_time_filters(cell) -> None:
    path, config = cell
    trace = ground_log([path], config, rate_hz=20.0, interpolate=True, start=1.0, end=4.0)
    t0, t1 = trace.header["time_range"]
    assert t0 == T0 + 1_000_000_000 and T0 + 3_900_000_000 <= t1 <= T0 + 4_000_000_000
    assert all((r.t_ns - t0) % 50_000_000 == 0 for r in trace.records if not hasattr(r, "kind"))
    assert [e.kind for e in trace.events()] == ["grasp"]  # 2.5 s; start (0.5 s), release (4.5 s) are outside
    assert trace.header["rate_hz"] == 20.0 and trace.header["interpolate"] is True


def test_grounding_is_deterministic(cell, tmp_path: Path) -> None:
    path, config = cell
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    write_trace(ground_log([path], config), a)
    write_trace(ground_log([path], config), b)
    assert a.read_bytes() == b.read_bytes()


def test_split_recording_reads_like_one(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    whole = ground_log([write_cell_log(tmp_path / "whole.mcap", duration_s=2.0, events=())], config)
    first = write_cell_log(tmp_path / "p1.mcap", duration_s=2.0, events=())
    assert ground_log([first, first], config).states() == whole.states()


def test_frame_never_seen(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path, CELL_CONFIG.replace("frame: door_marker", "frame: door")))
    path = write_cell_log(tmp_path / "cell.mcap", duration_s=0.5)
    with pytest.raises(GroundingError, match=r"frame 'door' of entity Door never appears in .*; frames seen: "
                                             r"base_link, camera_link, door_marker, link_1"):
        ground_log([path], config)


def test_broken_chain_names_the_missing_edge_and_time(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    path = write_cell_log(tmp_path / "cell.mcap", duration_s=0.5, with_camera_static=False)
    with pytest.raises(GroundingError, match=r"broken chain for entity (Workpiece|Door): no transform has child "
                                             r"frame 'camera_link' \(missing edge \? → 'camera_link'\), so "
                                             r"\w+ → camera_link never reaches the world frame 'world'; "
                                             rf"'\w+' first placed at t={T0} ns"):
        ground_log([path], config)


def test_bad_quaternions_error_or_skip_and_renormalised_count(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    bad_at = T0 + 1_000_000_000

    def extra(log: Ros2Log, t: int) -> None:
        if t == bad_at:
            log.tf(t, [("camera_link", "workpiece", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 0.0))], stamp_ns=t)
        if t == bad_at + 10_000_000:
            log.tf(t, [("camera_link", "workpiece", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 3.0))], stamp_ns=t)

    path = write_cell_log(tmp_path / "bad.mcap", duration_s=2.0, extra=extra)
    with pytest.raises(GroundingError,
                       match=rf"zero quaternion .* on /tf for 'camera_link' → 'workpiece' at t={bad_at} ns"):
        ground_log([path], config)
    trace = ground_log([path], config, skip_bad=True)
    summary = trace.summary()
    assert summary["skipped"] == 1 and summary["renormalised_quaternions"] == 1


def test_truncated_log_error_and_recover(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    src = write_cell_log(tmp_path / "cell.mcap", duration_s=4.0, chunk_size=16384)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(src.read_bytes()[: src.stat().st_size * 3 // 4])
    with pytest.raises(PoseLogError, match=r"cut\.mcap: truncated at byte"):
        ground_log([cut], config)
    trace = ground_log([cut], config, recover=True)
    assert trace.summary()["truncated"].startswith(str(cut))
    assert 1.5 < trace.summary()["duration_s"] < 4.0


def test_foxglove_log_grounds_like_the_scene_of_its_poses(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    scene = {"Gripper": ((0.5, 0.1, 0.3), (0.0, 0.0, 0.0, 1.0)), "Workpiece": ((0.6, 0.1, 0.2), (0.0, 0.0, 0.0, 1.0)),
             "Door": ((0.9, 0.8, 0.8), (0.0, 0.0, 0.0, 1.0))}
    log = FoxgloveProtobufLog(tmp_path / "fox.mcap")
    for k in range(10):
        t = T0 + k * 100_000_000
        log.frame_transforms("/tf", t, [("world", "tcp", *scene["Gripper"]), ("world", "door_marker", *scene["Door"])])
        log.pose_in_frame("/workpiece/pose", t, "world", *scene["Workpiece"])
    log.close()
    trace = ground_log([tmp_path / "fox.mcap"], config)
    assert trace.states() == [(T0, ground_scene(scene, config))]
    assert ("isInRelativePosition_63", "World", "Door") in trace.states()[0][1]


def test_ground_scene_yaml_and_its_errors(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    good = tmp_path / "scene.yaml"
    good.write_text("Gripper: {position: [0.5, 0.1, 0.3], orientation: [0, 0, 0, 1]}\n"
                    "Workpiece: {position: [0.6, 0.1, 0.2], orientation: [0, 0, 0, 1]}\n"
                    "Door: {position: [0.9, 0.2, 0.8], orientation: [0, 0, 0, 1]}\n")
    state = ground_scene(good, config)
    assert ("isInRelativePosition_59", "World", "Door") in state
    assert not any(p.startswith("isA") for p, _, _ in state)
    bad = tmp_path / "bad.yaml"
    bad.write_text("Gripper: {position: [0.5, 0.1, 0.3], orientation: [0, 0, 0, 1]}\n"
                   "Workpiece: {position: [0.6, 0.1], orientation: [0, 0, 0, 1]}\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml:2: Workpiece\.position: expected \[x, y, z\] in metres"):
        ground_scene(bad, config)
    bad.write_text("Robot: {position: [0, 0, 0], orientation: [0, 0, 0, 1]}\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml:1: Robot: unknown entity 'Robot'"):
        ground_scene(bad, config)
    bad.write_text("Gripper: {position: [0.5, 0.1, 0.3], orientation: [0, 0, 0, 1]}\n")
    with pytest.raises(ConfigError, match=r"no pose for entities Door, Workpiece"):
        ground_scene(bad, config)


def test_a_world_entity_below_the_tree_root(tmp_path, monkeypatch) -> None:
    """The world entity need not be the root of the TF tree: with `world → base_link` offset and
    the camera's objects hanging off `world`, a config whose world frame is `base_link` gets every
    pose in base_link's frame."""
    import fixtures_mcap

    from symbolctl.geometry import so3
    from symbolctl.symbols.relations import relative_pose

    base = ((0.1, -0.2, 0.05), tuple(so3.from_axis_angle(np.array([0, 0, 1.0]), np.deg2rad(30)).tolist()))
    monkeypatch.setattr(fixtures_mcap, "BASE", base)
    log = fixtures_mcap.write_cell_log(tmp_path / "cell.mcap", noise_m=0.0)
    config = load_config(fixtures_mcap.write_config(
        tmp_path, fixtures_mcap.CELL_CONFIG.replace("frame: world, world: true", "frame: base_link, world: true")))
    trace = ground_log([log], config)
    event = trace.events()[1]
    t_s = (event.t_ns - trace.events()[0].t_ns) / 1e9 + 0.5  # the fixture's events start at 0.5 s
    for entity, frame in (("Gripper", "tcp"), ("Door", "door_marker")):
        p_w, q_w = fixtures_mcap.world_pose_reference(frame, t_s)
        p, q = relative_pose(np.array([base[0]]), np.array([base[1]]), p_w[None], q_w[None])
        np.testing.assert_allclose(event.poses[entity][0], p[0], atol=2e-3)



def _door_log(path: Path, door_y: list[tuple[int, float]]) -> Path:
    """Gripper and workpiece still; the door marker at (t_ns after T0, y) for each pair."""
    still = (0.0, 0.0, 0.0, 1.0)
    with Ros2Log(path) as log:
        log.tf_static(T0, [("world", "tcp", (0.3, 0.0, 0.5), still), ("world", "workpiece", (0.6, 0.1, 0.2), still)])
        for t, y in door_y:
            log.tf(T0 + t, [("world", "door_marker", (DOOR_X, y, DOOR_Z), still)])
    return path


SECOND = 1_000_000_000


@pytest.mark.parametrize(("blip_ns", "kept"), [(150_000_000, True), (149_999_999, False)])
def test_a_change_that_lasts_exactly_min_dwell_counts(tmp_path: Path, blip_ns: int, kept: bool) -> None:
    # y = 0.7 m is in the next position bin (boundary 0.55 m): a blip of `blip_ns` at 1 s.
    config = load_config(write_config(tmp_path))
    log = _door_log(tmp_path / "blip.mcap", [(0, 0.3), (SECOND, 0.7), (SECOND + blip_ns, 0.3), (3 * SECOND, 0.3)])
    trace = ground_log([log], config, min_dwell=0.15)
    before, during, after = (_door(trace.state_at(T0 + t)) for t in (SECOND // 2, SECOND + blip_ns - 1, 2 * SECOND))
    assert before == after and (during != before) == kept
    assert len(trace.states()) == (3 if kept else 1)


@pytest.mark.parametrize(("tail_ns", "kept"), [(150_000_000, True), (149_999_999, False)])
def test_the_last_change_of_a_log_counts_when_it_lasts_min_dwell_to_the_end(tmp_path: Path, tail_ns: int,
                                                                            kept: bool) -> None:
    config = load_config(write_config(tmp_path))
    log = _door_log(tmp_path / "end.mcap", [(0, 0.3), (SECOND, 0.7), (SECOND + tail_ns, 0.7)])
    trace = ground_log([log], config, min_dwell=0.15)
    assert len(trace.states()) == (2 if kept else 1)


def test_ground_cli_min_dwell(tmp_path: Path, cli) -> None:
    config = write_config(tmp_path)
    log = _door_log(tmp_path / "blip.mcap", [(0, 0.3), (SECOND, 0.7), (SECOND + 200_000_000, 0.3), (3 * SECOND, 0.3)])
    changes = []
    for dwell in ("0.2", "0.2000001"):
        code, out, err = cli(["ground", log, "-c", config, "--min-dwell", dwell, "-o", tmp_path / "t.jsonl", "--json"])
        assert code == 0, err
        changes.append(json.loads(out)["state_changes"])
        assert read_trace(tmp_path / "t.jsonl").header["min_dwell_s"] == float(dwell)
    assert changes == [2, 0]

@pytest.mark.parametrize("rate", [30.0, 1.0])
def test_rate_grid_ends_at_the_last_pose_sample(cell, rate: float) -> None:
    # The grid once ran to the end-of-log sentinel (2^62 ns): "Unable to allocate 651 GiB" at 30 Hz.
    path, config = cell
    trace = ground_log([path], config, rate_hz=rate)
    assert trace.header["time_range"] == [T0, T0 + 6_000_000_000]  # the cell's last pose is at 6 s


def test_rate_grid_is_capped(cell) -> None:
    path, config = cell
    with pytest.raises(GroundingError, match=r"cell.mcap: --rate 1e\+09 Hz over .* s of poses is more than "
                                             r"1,000,000 evaluation instants \(the limit\)"):
        ground_log([path], config, rate_hz=1e9)


@pytest.mark.parametrize("options, match", [
    ({"rate_hz": float("inf")}, r"--rate must be a frequency from 1e-09 to 1e\+09 Hz .*got inf"),
    ({"rate_hz": float("nan")}, r"--rate must be .*got nan"),
    ({"rate_hz": 0.0}, r"--rate must be .*got 0.0"),
    ({"rate_hz": -30.0}, r"--rate must be .*got -30.0"),
    ({"rate_hz": 2e9}, r"--rate must be .*got 2000000000.0"),
    ({"start": float("nan")}, r"--start must be a finite number of seconds ≥ 0, got nan"),
    ({"start": -1.0}, r"--start must be a finite number of seconds ≥ 0, got -1.0"),
    ({"end": float("nan")}, r"--end must be a finite number of seconds ≥ 0, got nan"),
    ({"end": float("inf")}, r"--end must be .*got inf"),
    ({"min_dwell": float("nan")}, r"--min-dwell must be a finite number of seconds ≥ 0, got nan"),
    ({"min_dwell": -0.1}, r"--min-dwell must be .*got -0.1"),
    ({"start": 2.0, "end": 2.0}, r"--end \(2.0 s\) must be after --start \(2.0 s\)"),
    ({"start": 3.0, "end": 1.0}, r"--end \(1.0 s\) must be after --start \(3.0 s\)"),
])
def test_meaningless_options_are_refused(cell, options: dict, match: str) -> None:
    path, config = cell
    with pytest.raises(GroundingError, match=match):
        ground_log([path], config, **options)


@pytest.mark.parametrize("start", [1e6, 6.5, 1e300])
def test_start_past_the_end_of_the_log_is_an_error(cell, start: float) -> None:
    path, config = cell
    with pytest.raises(GroundingError, match=rf"--start {re.escape(str(start))} s is past the end of .*cell.mcap: "
                                             r"its last pose is 6.000 s after its first message"):
        ground_log([path], config, start=start)


def test_huge_finite_times_are_clamped_not_overflowed(cell) -> None:
    path, config = cell
    trace = ground_log([path], config, end=1e300, min_dwell=1e300)
    assert trace.header["time_range"] == [T0, T0 + 6_000_000_000]
    assert len(trace.states()) == 1  # nothing persists for 1e300 s: each relation keeps its last value


def test_cli_refuses_bad_ground_options_with_exit_2(cell, cli, tmp_path: Path) -> None:
    path, _ = cell
    config = write_config(tmp_path)
    out = tmp_path / "out.jsonl"
    for args in (["--rate", "inf"], ["--start", "nan"], ["--min-dwell", "nan"], ["--start", "1e6"]):
        code, stdout, err = cli(["ground", path, "-c", config, "-o", out, *args])
        assert code == 2, (args, err)
        assert err.count("\n") == 1 and err.startswith("error: --"), (args, err)
        assert not out.exists()
    code, stdout, err = cli(["ground", path, "-c", config, "-o", out, "--rate", "30"])
    assert code == 0 and out.exists(), err


def test_a_scene_quaternion_of_huge_components_normalises_without_warnings(tmp_path: Path) -> None:
    import warnings
    config = load_config(write_config(tmp_path))
    identity = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    scene = {"World": identity, "Door": ((0.9, 0.2, 0.8), (0.0, 0.0, 0.0, 1.0)),
             "Workpiece": ((0.6, 0.1, 0.2), (0.0, 0.0, 0.0, 1.0))}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        huge = ground_scene({**scene, "Gripper": ((0.5, 0.0, 0.5), (1e308, 1e308, 0.0, 0.0))}, config)
    assert huge == ground_scene({**scene, "Gripper": ((0.5, 0.0, 0.5), (1.0, 1.0, 0.0, 0.0))}, config)


def test_relation_codes_held_between_the_rows_poses_change_at_are_the_codes_of_every_row(tmp_path):
    """`RelationCoder.codes` with each entity's change rows grounds a relation only where one of its entities
    moves: the same codes as grounding every row, an absent (NaN) entity included."""
    from symbolctl.grounding.states import RelationCoder

    config = load_config(write_config(tmp_path))
    rng = np.random.default_rng(14)
    n = 400
    poses, changes = {}, {}
    for k, e in enumerate(config.entities):
        at = np.flatnonzero(np.r_[True, rng.random(n - 1) < 0.1 * (k + 1)])
        held = np.searchsorted(at, np.arange(n), side="right") - 1
        q = rng.normal(size=(len(at), 4))
        p = rng.uniform(-1, 1, size=(len(at), 3))
        p[rng.random(len(at)) < 0.05] = np.nan
        poses[e.name] = (p[held], (q / np.linalg.norm(q, axis=1, keepdims=True))[held])
        changes[e.name] = at
    coder = RelationCoder(config)
    np.testing.assert_array_equal(coder.codes(poses, changes), coder.codes(poses))
    assert len(set(coder.codes(poses)[0].tolist())) > 3  # a test of several symbols, not of one


def test_grounding_in_blocks_of_batches_gives_the_trace_of_grounding_after_every_batch(tmp_path, monkeypatch):
    """Grounding waits for more batches only while they add samples after the times due (`_wait_or_ground`): a
    sample logged later than the reorder window, a static transform moved mid-log, a frame given a new parent
    (whose chain brings sample times of its own) and a static frame turned timed each ground what is due first,
    so the trace is the one of grounding after every chunk, byte for byte."""
    from symbolctl.grounding import ground

    moved_camera = ((1.2, 0.4, 1.5), (0.0, 0.9238795325112867, 0.0, 0.3826834323650898))

    def extra(log: Ros2Log, t: int) -> None:
        if (t - T0) % 40_000_000 == 0:  # a conveyor no entity uses yet, stamped between the arm's samples
            log.tf(t, [("world", "conveyor", (0.5, 0.0, 0.1), (0.0, 0.0, 0.0, 1.0))], stamp_ns=t - 7_000_000)
        if t == T0 + 2_000_000_000:  # a door estimate logged 1.5 s after its stamp, far away
            log.tf(t, [("camera_link", "door_marker", (5.0, 5.0, 5.0), (0.0, 0.0, 0.0, 1.0))],
                   stamp_ns=t - 1_500_000_000)
        if t == T0 + 3_000_000_000:
            log.tf_static(t, [("world", "camera_link", *moved_camera)], stamp_ns=0)
        if t >= T0 + 4_000_000_000 and (t - T0) % 40_000_000 == 0:  # the workpiece, now on the conveyor
            log.tf(t, [("conveyor", "workpiece", (0.1, 0.1, 0.1), (0.0, 0.0, 0.0, 1.0))], stamp_ns=t - 7_000_000)
        if t == T0 + 4_500_000_000:  # the tool frame's static transform latched again, then published on /tf
            log.tf_static(t, [("link_6", "tool0", (0.05, 0, 0), (0.0, 0.7071067811865476, 0.0, 0.7071067811865476))],
                          stamp_ns=0)
        if t == T0 + 5_000_000_000:
            log.tf(t, [("link_6", "tool0", (0.05, 0, 0), (0.0, 0.7071067811865476, 0.0, 0.7071067811865476))])

    # 25 Hz arm samples leave most 20 ms pose sample periods to other samples; no start/stop events keeps them.
    path = write_cell_log(tmp_path / "cell.mcap", arm_hz=25.0, events=(), extra=extra, chunk_size=4096)
    config = load_config(write_config(tmp_path))
    traces = []
    for every in (0, 1 << 62):  # after every chunk; as late as the rule allows
        monkeypatch.setattr(ground, "GROUND_EVERY_TRANSFORMS", every)
        trace = ground_log([path], config, min_dwell=0.0)
        write_trace(trace, tmp_path / f"{every}.jsonl")
        traces.append((tmp_path / f"{every}.jsonl").read_bytes())
    assert traces[0] == traces[1]
    assert len(trace.header["stats"]["warnings"]) == 3  # the moved static, the second parent, static and timed
