"""Demonstrations without events: the TCP's stops in traces (version 2; pose samples in version 1), the
kinematic segmenter, and the recorded skills learnt without their /demo/events as with them (issue 12,
part 7; issue 22)."""

from __future__ import annotations

import gzip
import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from fixtures_mcap import CELL_CONFIG, write_cell_log, write_config

from symbolctl.commands.record import record
from symbolctl.errors import TraceError
from symbolctl.formats.config import load_config
from symbolctl.formats.trace import (
    POSE_SAMPLE_PERIOD_NS,
    ChangeRecord,
    Event,
    PoseSample,
    StateRecord,
    Trace,
    check_trace_config,
    read_trace,
    write_trace,
)
from symbolctl.grounding import motion
from symbolctl.grounding.ground import ground_log
from symbolctl.grounding.initial_state import initial_scene
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.segment import default_segmenter, segment
from symbolctl.sim.model import default_cell_path

ROOT = Path(__file__).resolve().parents[1]
CONFIG_PATH = ROOT / "configs/machine_tending.yaml"
CONFIG = load_config(CONFIG_PATH)
# A representative subset of the 20 recorded skills (all 20: demos/machine_tending/compare_segmenters.py):
# the issue's reproduction, a reorientation whose waypoints come out farthest apart, a door skill and the
# load (a place target).
SKILLS = ("reorient_p6_p0", "reorient_p7_p0", "open_door", "load")


def _load(name: str) -> ModuleType:
    path = ROOT / "demos" / "machine_tending" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


compare_segmenters = _load("compare_segmenters")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("demos")
    record([compare_segmenters.skill_lists.script(s) for s in SKILLS], out, default_cell_path())
    return out


# --- the recorded demonstrations -----------------------------------------------------------------

def test_recorded_skills_learn_the_same_models_and_waypoints_without_events(recorded: Path) -> None:
    rows = compare_segmenters.compare(SKILLS, recorded)
    assert [r["skill"] for r in rows] == list(SKILLS)
    for r in rows:
        assert r["segments"] == 1 and r["same_model"], r
        assert r["waypoints"] >= 7 and r["mm"] <= 5.0 and r["deg"] <= 2.0, r


def test_the_issue_reproduction_learns_one_skill_with_waypoints_at_default_settings(recorded, tmp_path, cli) -> None:
    bare = compare_segmenters.without_topic(recorded / "reorient_p6_p0.mcap", tmp_path / "reorient_p6_p0.mcap")
    trace = tmp_path / "demo.jsonl"
    code, _, err = cli(["ground", bare, "-c", CONFIG_PATH, "-o", trace])
    assert code == 0, err
    grounded = read_trace(trace)
    assert grounded.events() == [] and grounded.header["version"] == 2
    stops = grounded.stops()
    assert grounded.header["kinematics"]["samples"] > 100 and len(stops) > 2
    assert all(s.kind == "still" and s.edge for s in (stops[0], stops[-1]))  # at the scan pose, at both ends
    assert [s.t_ns for s in grounded.pose_samples()] == [grounded.header["time_range"][1]]  # the last poses
    code, out, err = cli(["learn-skill", trace, "-c", CONFIG_PATH, "-o", tmp_path / "lib", "--json"])
    assert code == 0, err
    (row,) = json.loads(out)["skills"]
    assert row["waypoints"] == 9 and row["parameters"] == ["Gripper", "Workpiece"]
    skills = (tmp_path / "lib" / "skills.yaml").read_text()
    assert "[isInRelativeOrientation_59, '?n0', '?n1']" in skills.split("add:")[0]          # 59 →
    assert "[isInRelativeOrientation_39, '?n0', '?n1']" in skills.split("add:")[1].split("delete:")[0]  # → 39
    code, out, err = cli(["learn-skill", trace, "-c", CONFIG_PATH, "-o", tmp_path / "named", "--json",
                          "--name", "reorient_p6_p0"])
    assert code == 0 and [r["skill"] for r in json.loads(out)["skills"]] == ["reorient_p6_p0"], err


def test_traces_of_the_old_version_segment_and_learn_as_the_new_ones(recorded: Path, tmp_path: Path) -> None:
    """tests/data/*.eventless.v1.jsonl.gz: `symbolctl ground` at 14975d6 (before version 2) of the recordings
    without /demo/events, every entity's pose every 20 ms; the stops found while grounding give the same
    demonstrations, bit for bit, from a trace a tenth of the size or less."""
    for skill in ("reorient_p6_p0", "load"):
        old_path = tmp_path / f"{skill}.v1.jsonl"
        old_path.write_bytes(gzip.decompress((ROOT / "tests/data" / f"{skill}.eventless.v1.jsonl.gz").read_bytes()))
        old = read_trace(old_path)
        assert old.header["version"] == 1 and len(old.pose_samples()) > 300 and not old.stops()
        bare = compare_segmenters.without_topic(recorded / f"{skill}.mcap", tmp_path / f"{skill}.mcap")
        new = ground_log([bare], CONFIG)
        new_path = tmp_path / f"{skill}.v2.jsonl"
        write_trace(new, new_path)
        assert new_path.stat().st_size * 10 <= old_path.stat().st_size
        assert [r for r in new.records if isinstance(r, (StateRecord, ChangeRecord))] == \
            [r for r in old.records if isinstance(r, (StateRecord, ChangeRecord))]
        assert new.header["kinematics"]["samples"] == len(old.pose_samples())
        by_old = segment(old, tool="Gripper")
        assert segment(new, tool="Gripper") == by_old == segment(read_trace(new_path), tool="Gripper")
        assert [learn_skill(s, CONFIG) for s in segment(new, tool="Gripper")] == [learn_skill(s, CONFIG)
                                                                                 for s in by_old]


# --- the TCP's stops and pose samples in traces --------------------------------------------------

def test_ground_writes_the_tcps_stops_only_without_start_stop_events(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    with_events = ground_log([write_cell_log(tmp_path / "events.mcap", duration_s=3.0)], config)
    assert with_events.events() and with_events.pose_samples() == [] and with_events.stops() == []
    assert with_events.header["version"] == 1 and "kinematics" not in with_events.header
    bare = write_cell_log(tmp_path / "bare.mcap", duration_s=5.0, events=[(1.0, "grasp")])
    trace = ground_log([bare], config)
    assert [e.kind for e in trace.events()] == ["grasp"] and trace.header["version"] == 2
    kinematics = trace.header["kinematics"]
    assert kinematics["tool"] == "Gripper" and kinematics["missing"] is None
    assert 200 <= kinematics["samples"] <= 5.0 * 1e9 / POSE_SAMPLE_PERIOD_NS + 1  # one sample per 20 ms at most
    # The arm's sweeps slow down once in these 5 s (at 3.32 s) and never stop.
    (dip,) = trace.stops()
    assert dip.kind == "dip" and set(dip.poses) == {e.name for e in config.entities}
    (final,) = trace.pose_samples()
    assert final.t_ns == trace.header["time_range"][1]
    for fmt in ("jsonl", "mcap"):
        path = tmp_path / f"bare.{fmt}"
        write_trace(trace, path, format=fmt)
        back = read_trace(path)
        assert back.records == trace.records and back.header == trace.header
    # A plan from the trace starts from the poses at its last instant, as from the log.
    _, poses = initial_scene(tmp_path / "bare.jsonl", config)
    assert poses is not None and trace.final_poses is not None
    for name, (p, q) in trace.final_poses.items():
        assert poses[name][0].tolist() == p.tolist() and poses[name][1].tolist() == q.tolist()


def test_without_a_single_tcp_or_its_poses_the_trace_says_so_and_the_segmenter_why(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path, CELL_CONFIG_NO_TCP))
    trace = ground_log([write_cell_log(tmp_path / "bare.mcap", duration_s=2.0, events=[])], config)
    assert trace.header["kinematics"]["tool"] is None and trace.stops() == []
    with pytest.raises(TraceError, match=r"bare\.mcap: the trace holds the stops of no TCP, not of Gripper"):
        segment(trace, tool="Gripper")
    missing = v2(pick_and_place())
    missing.header["kinematics"].update(missing=int(1.5e9))
    with pytest.raises(TraceError, match=r"pick\.mcap: the pose sample at 1\.500 s has no pose of Gripper"):
        segment(missing, tool="Gripper")
    other = v2(pick_and_place())
    other.header["kinematics"].update(still_speed=0.02)
    with pytest.raises(TraceError, match=r"pick\.mcap: the trace's stops were found with other thresholds"):
        segment(other, tool="Gripper")
    few = v2(pick_and_place())
    few.header["kinematics"].update(samples=2)
    with pytest.raises(TraceError, match=r"pick\.mcap: no start/stop events, and no pose samples"):
        segment(few, tool="Gripper")


@pytest.mark.parametrize("record,match", [
    ('{"t": 1, "type": "stop", "kind": "dip", "poses": {}}', r"t\.jsonl:3: unknown record type 'stop' \(.*a stop "
                                                              r"needs a version 2 trace\)"),
    ('{"t": 1, "type": "stop", "kind": "halt", "poses": {}}', r"t\.jsonl:3: unknown stop kind 'halt'"),
    ('{"t": 1, "type": "stop", "kind": "still", "poses": {}}', r"t\.jsonl:3: a still stop's 'last' must be"),
    ('{"t": 1, "type": "stop", "kind": "still", "last": 0, "edge": true, "poses": {}}', r"t\.jsonl:3: a still "
                                                                                       r"stop's 'last' must be"),
    ('{"t": 1, "type": "stop", "kind": "still", "last": 2, "edge": 1, "poses": {}}', r"t\.jsonl:3: .* 'edge' must"),
    ('{"t": 1, "type": "stop", "kind": "still", "last": 2, "edge": true, "poses": {}, "last_poses": {}}',
     r"t\.jsonl:3: 'mean_poses' must map entities to poses"),
])
def test_a_bad_stop_is_named_with_its_line(tmp_path: Path, record: str, match: str) -> None:
    header = {"format": "symbolctl-trace", "version": 1 if "dip" in record else 2,
              "config": {"name": CONFIG.name, "hash": CONFIG.hash, "path": None}, "time_range": [0, 1],
              "entities": [], "kinematics": {"tool": "Gripper", "samples": 3, "missing": None, **motion.thresholds()}}
    path = tmp_path / "t.jsonl"
    path.write_text(json.dumps(header) + '\n{"t": 0, "type": "state", "atoms": []}\n' + record + "\n")
    with pytest.raises(TraceError, match=match):
        read_trace(path)


def test_a_bad_pose_in_a_stop_is_named_with_its_line(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    write_trace(v2(pick_and_place()), path)
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if '"kind":"still"' in line and '"edge":false' in line)
    lines[k] = lines[k].replace('"mean_poses":{"WRF":{"position":[0.0,0.0,0.0],"orientation":[0.0,0.0,0.0,1.0]}',
                                '"mean_poses":{"WRF":{"position":[0.0,0.0,0.0],"orientation":[0.0,0.0,0.0,0.0]}')
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(TraceError, match=rf"t\.jsonl:{k + 1}: the still stop at .* s has a pose of WRF has a zero "
                                         "quaternion"):
        check_trace_config(read_trace(path), CONFIG, path)


def test_a_bad_pose_sample_is_named_with_its_line(tmp_path: Path) -> None:
    header = {"format": "symbolctl-trace", "version": 1,
              "config": {"name": CONFIG.name, "hash": CONFIG.hash, "path": None}, "time_range": [0, 1],
              "entities": []}
    path = tmp_path / "t.jsonl"
    path.write_text(json.dumps(header) + '\n{"t": 0, "type": "state", "atoms": []}\n'
                    '{"t": 1, "type": "poses", "poses": {"Gripper": {"position": [0, 0, 0], '
                    '"orientation": [0, 0, 0, 0]}}}\n')
    with pytest.raises(TraceError, match=r"t\.jsonl:3: the pose sample at 0\.000 s has a pose of Gripper "
                                         r"has a zero quaternion"):
        check_trace_config(read_trace(path), CONFIG, path)
    path.write_text(json.dumps(header) + '\n{"t": 0, "type": "state", "atoms": []}\n'
                    '{"t": 1, "type": "poses", "poses": {"Gripper": {"position": [0, 0]}}}\n')
    with pytest.raises(TraceError, match=r"t\.jsonl:3: pose of 'Gripper' needs 'position'"):
        read_trace(path)


# --- the segmenter's rules on a synthetic demonstration ------------------------------------------

CELL_CONFIG_NO_TCP = CELL_CONFIG.replace("type: Gripper", "type: Tool")
HZ = 50
SCAN = np.array([0.3, 0.0, 0.5])
PICK = np.array([0.5, 0.0, 0.05])
PLACE = np.array([0.5, 0.2, 0.05])
ABOVE = np.array([0.0, 0.0, 0.1])
S0 = frozenset({("isInRelativeOrientation_59", "Gripper", "Workpiece")})
S1 = frozenset({("isInRelativeOrientation_39", "Gripper", "Workpiece")})


def pick_and_place(corner_overlap_s: float = 0.1, start_s: float = 0.5, excursion: bool = False) -> Trace:
    """A TCP on cosine moves: scan → above the part → down (rest: grasp) → up and over → down (rest:
    release) → scan, with the carry blending into the place move for `corner_overlap_s`; the part
    follows the TCP between the grasp and the release. `excursion`: first out and back, touching nothing."""
    t0 = start_s
    moves = []
    if excursion:
        moves += [(t0, 0.5, np.array([0.0, 0.1, 0.0])), (t0 + 0.5, 0.5, np.array([0.0, -0.1, 0.0]))]
        t0 += 1.5
    moves += [(t0, 1.0, PICK + ABOVE - SCAN), (t0 + 1.0, 0.5, -ABOVE),
              (t0 + 2.0, 1.0, PLACE - PICK + 1.5 * ABOVE), (t0 + 3.0 - corner_overlap_s, 0.8, -1.5 * ABOVE),
              (t0 + 4.3 - corner_overlap_s, 1.0, SCAN - PLACE)]
    grasp_s, release_s = t0 + 1.5, t0 + 3.8 - corner_overlap_s
    t = np.arange(0.0, t0 + 6.0, 1.0 / HZ)
    tcp = np.tile(SCAN, (len(t), 1))
    for start, seconds, delta in moves:
        x = np.clip((t - start) / seconds, 0.0, 1.0)
        tcp += np.outer(0.5 - 0.5 * np.cos(np.pi * x), delta)
    part = np.tile(PICK, (len(t), 1))
    held = (t > grasp_s + 0.25) & (t <= release_s)
    part[held] = tcp[held]
    part[t > release_s] = tcp[np.searchsorted(t, release_s, side="right") - 1]
    ns = np.round(t * 1e9).astype(np.int64)
    identity = (0.0, 0.0, 0.0, 1.0)
    records = [StateRecord(0, S0), ChangeRecord(int(release_s * 1e9), S1, S0)]
    records += [PoseSample(int(k), {"WRF": ((0.0, 0.0, 0.0), identity), "Gripper": (tuple(p.tolist()), identity),
                                    "Workpiece": (tuple(w.tolist()), identity)})
                for k, p, w in zip(ns, tcp, part)]
    records.sort(key=lambda r: (r.t_ns, isinstance(r, PoseSample)))
    header = {"format": "symbolctl-trace", "version": 1,
              "config": {"name": CONFIG.name, "hash": CONFIG.hash, "path": None}, "sources": ["pick.mcap"],
              "time_range": [0, int(ns[-1])], "entities": [e.name for e in CONFIG.entities]}
    return Trace(header=header, records=records)


def v2(trace: Trace) -> Trace:
    """A version 1 trace's pose samples replaced by their stops, as `ground` writes a version 2 trace."""
    samples = trace.pose_samples()
    t = np.array([s.t_ns for s in samples], np.int64)
    poses = {name: (np.array([s.poses[name][0] for s in samples]), np.array([s.poses[name][1] for s in samples]))
             for name in samples[0].poses}
    records = [r for r in trace.records if not isinstance(r, PoseSample)] + motion.find_stops(t, poses, "Gripper")
    header = {**trace.header, "version": 2,
              "kinematics": {"tool": "Gripper", "samples": len(t), "missing": None, **motion.thresholds()}}
    return Trace(header=header, records=sorted(records, key=lambda r: (r.t_ns, not isinstance(r, StateRecord))))


def _kinds_and_times(trace: Trace, **options) -> list[tuple[str, float]]:
    (seg,) = segment(trace, tool="Gripper", **options)
    return [(e.kind, round(e.t_ns / 1e9, 2)) for e in seg.waypoints]


def test_waypoints_at_the_stops_and_the_gripper_where_the_part_follows_the_tcp() -> None:
    trace = pick_and_place()
    assert default_segmenter(trace) == "kinematic"
    (seg,) = segment(trace, tool="Gripper")
    assert (seg.initial, seg.final) == (S0, S1)
    assert 0.45 <= seg.t0_ns / 1e9 <= 0.5 and 5.7 <= seg.t1_ns / 1e9 <= 5.75  # the scan rests' end and start
    kinds = _kinds_and_times(trace)
    assert [k for k, _ in kinds] == ["waypoint", "waypoint", "grasp", "waypoint", "waypoint", "release"]
    times = [t for _, t in kinds]
    # Above the part (a stop in passing), at it (the rest, whose end is the grasp), the corner (the carry
    # ends at 3.5 s, the place move starts at 3.4 s), at the place (the rest, whose end is the release).
    assert times[0] == pytest.approx(1.5, abs=0.03) and times[1] == pytest.approx(2.0, abs=0.03)
    assert times[2] == pytest.approx(2.5, abs=0.03) and times[3] == pytest.approx(3.45, abs=0.05)
    assert times[4] == pytest.approx(4.2, abs=0.03) and times[5] == pytest.approx(4.7, abs=0.03)
    np.testing.assert_allclose(seg.initial_poses["Workpiece"][0], PICK)
    np.testing.assert_allclose(seg.final_poses["Workpiece"][0], PLACE, atol=1e-9)


def test_a_corner_blended_at_speed_is_not_a_waypoint() -> None:
    # Overlapping the carry and the place by 0.35 s, the speed dips to ~60 % of the slower move's
    # peak: above DIP, so no waypoint there (0.1 s dips it to ~20 %: a waypoint, above).
    kinds = [k for k, _ in _kinds_and_times(pick_and_place(corner_overlap_s=0.35))]
    assert kinds == ["waypoint", "waypoint", "grasp", "waypoint", "release"]


def test_gripper_events_in_the_trace_are_the_grasp_and_release() -> None:
    trace = pick_and_place()
    state = trace.state_at(0)
    given = [Event(int(2.3e9), "grasp", None, state, {}), Event(int(4.5e9), "release", None, state, {})]
    trace.records = sorted(trace.records + given, key=lambda r: r.t_ns)
    assert default_segmenter(trace) == "kinematic"
    assert [k for k in _kinds_and_times(trace) if k[0] != "waypoint"] == [("grasp", 2.3), ("release", 4.5)]


@pytest.mark.parametrize("options", [{}, {"rest_s": 0.55}, {"scan_pose": list(SCAN)}])
@pytest.mark.parametrize("made", [{}, {"corner_overlap_s": 0.35}, {"excursion": True}, {"start_s": 0.0}])
def test_stops_in_the_trace_segment_as_the_samples_they_were_found_in(tmp_path: Path, made, options) -> None:
    old = pick_and_place(**made)
    path = tmp_path / "t.jsonl"
    write_trace(v2(old), path)
    new = read_trace(path)
    assert new.pose_samples() == [] and new.stops()
    assert _outcome(new, **options) == _outcome(old, **options)


def _outcome(trace: Trace, **options) -> object:
    """The segments, or the error's message."""
    try:
        return segment(trace, tool="Gripper", **options)
    except TraceError as exc:
        return str(exc)


def test_an_excursion_that_changes_nothing_is_not_a_demonstration() -> None:
    segs = segment(pick_and_place(excursion=True), tool="Gripper")
    assert len(segs) == 1 and (segs[0].initial, segs[0].final) == (S0, S1) and segs[0].t0_ns > 1.9e9


def test_the_scan_pose_is_the_most_frequent_rest_or_given() -> None:
    trace = pick_and_place()
    # Given elsewhere: the TCP rests there once (to release the part), so no demonstration starts there.
    with pytest.raises(TraceError, match=r"pick\.mcap: the TCP rests at its scan pose \(at 0\.500, 0\.200, "
                                         r"0\.050\) 1 time\(s\)"):
        segment(trace, tool="Gripper", scan_pose=PLACE)
    # Given where it is (position only, or with the orientation): the same segment as found.
    found = _kinds_and_times(trace)
    assert _kinds_and_times(trace, scan_pose=list(SCAN)) == found
    assert _kinds_and_times(trace, scan_pose=[*SCAN, 0.0, 0.0, 0.0, 1.0]) == found
    # Rests of at least 0.55 s: the grasp and release spells are no longer rests, but still stops.
    assert _kinds_and_times(trace, rest_s=0.55) == found
    with pytest.raises(TraceError, match=r"--scan-pose needs x,y,z or x,y,z,qx,qy,qz,qw"):
        segment(trace, tool="Gripper", scan_pose=[1.0, 2.0])


def test_the_default_segmenter_follows_the_events() -> None:
    trace = pick_and_place()
    trace.records.insert(1, Event(1, "start", "x", S0, {}))
    assert default_segmenter(trace) == "events"
    with pytest.raises(TraceError, match="has no matching 'stop'"):
        segment(trace, tool="Gripper")


def test_without_pose_samples_or_rests_it_says_why() -> None:
    bare = Trace(header={"sources": ["a.mcap"]}, records=[StateRecord(0, S0)])
    with pytest.raises(TraceError, match=r"a\.mcap: no start/stop events, and no pose samples"):
        segment(bare, tool="Gripper")
    with pytest.raises(TraceError, match=r"--rest-s must be a positive number of seconds, got 0"):
        segment(pick_and_place(), tool="Gripper", rest_s=0.0)
    # Recorded from the moment the arm leaves its scan pose to when it is back: one rest, at the end.
    cut = pick_and_place()
    cut.records = [r for r in cut.records if not isinstance(r, PoseSample) or r.t_ns >= 0.6e9]
    with pytest.raises(TraceError, match=r"rests at its scan pose \(at 0\.300, 0\.000, 0\.500\) 1 time\(s\)"):
        segment(cut, tool="Gripper")
    cut.records = [r for r in cut.records if not isinstance(r, PoseSample) or r.t_ns <= 1.4e9]  # always moving
    with pytest.raises(TraceError, match=r"pick\.mcap: the TCP never rests \(under 0\.01 m/s for at least 0\.2 s\)"):
        segment(cut, tool="Gripper")


def test_a_trace_without_events_gives_a_plan_its_last_poses(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    write_trace(pick_and_place(), path)
    state, poses = initial_scene(path, CONFIG)
    assert state == S1 and poses is not None
    np.testing.assert_allclose(poses["Gripper"][0], SCAN, atol=1e-9)
    np.testing.assert_allclose(poses["Workpiece"][0], PLACE, atol=1e-9)


def test_learn_skill_cli_refuses_a_malformed_scan_pose(tmp_path: Path, cli) -> None:
    trace = tmp_path / "t.jsonl"
    write_trace(pick_and_place(), trace)
    code, _, err = cli(["learn-skill", trace, "-c", CONFIG_PATH, "-o", tmp_path / "lib", "--scan-pose", "1,x,3"])
    assert code == 2 and "--scan-pose" in err and "X,Y,Z" in err and not (tmp_path / "lib").exists(), err


def _velocity_minima_by_definition(speed: np.ndarray) -> list[int]:
    """The velocity minima by their definition (as the segmenter computed them before issue 22): for each local
    minimum, a scan of the whole curve for where the speed drops below it on either side."""
    k = np.arange(1, len(speed) - 1)
    minima = k[(speed[k] < speed[k - 1]) & (speed[k] <= speed[k + 1]) & (speed[k] >= motion.STILL_SPEED)]
    out = []
    for i in minima.tolist():
        m = speed[i]
        lower_before, lower_after = np.flatnonzero(speed[:i] < m), np.flatnonzero(speed[i + 1:] < m)
        start = lower_before[-1] + 1 if len(lower_before) else 0
        end = i + 1 + lower_after[0] if len(lower_after) else len(speed)
        if m <= motion.DIP * min(speed[start:i].max(), speed[i + 1:end].max()):
            out.append(i)
    return out


def test_velocity_minima_are_those_of_the_definition_index_for_index() -> None:
    rng = np.random.default_rng(0)
    for trial in range(310):
        n = int(rng.integers(0, 80)) if trial < 300 else int(rng.integers(500, 1500))
        curves = (rng.random(n), rng.integers(0, 5, n) / 10.0,  # ties and plateaus
                  np.abs(np.sin(np.linspace(0.0, rng.random() * 60, n))) * rng.random(n) ** 0.2 + 0.02)
        for speed in curves:
            assert motion.velocity_minima(speed) == _velocity_minima_by_definition(speed), (trial, speed.tolist())
