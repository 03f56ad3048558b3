"""The machine-tending demonstration scripts: the skill graph, every script on the arm, the recorded MCAPs."""

from __future__ import annotations

import sys
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from symbolctl.commands.record import record
from symbolctl.formats.script import load_script
from symbolctl.geometry import so3
from symbolctl.sim import Simulator
from symbolctl.sim.model import default_cell_path
from symbolctl.sim.perform import run_script
from symbolctl.sim.record import START_NS

ROOT = Path(__file__).resolve().parents[1]
CELL = default_cell_path()
sys.path.insert(0, str(ROOT / "demos/machine_tending"))
import skill_lists as rd  # noqa: E402


def _distances_to_pose0(arcs: set[tuple[int, int]]) -> dict[int, int]:
    back: dict[int, list[int]] = {}
    for a, b in arcs:
        back.setdefault(b, []).append(a)
    dist, todo = {0: 0}, deque([0])
    while todo:
        node = todo.popleft()
        for prev in back.get(node, []):
            if prev not in dist:
                dist[prev] = dist[node] + 1
                todo.append(prev)
    return dist


def _arcs(names: set[str]) -> set[tuple[int, int]]:
    return {(a, b) for a, b in rd.REORIENTATIONS if rd.reorientation_name(a, b) in names}


def test_the_skill_graph_is_like_fig7() -> None:
    arcs = set(rd.REORIENTATIONS)
    assert 14 <= len(arcs) <= 18 and len(arcs) == len(rd.REORIENTATIONS)
    assert all(a != b for a, b in arcs)
    dist = _distances_to_pose0(arcs)
    assert set(dist) == set(range(9))               # every pose reaches Pose 0
    assert max(dist.values()) >= 2                  # some need an intermediate pose
    assert len(arcs) < 9 * 8                        # not fully connected
    assert len(rd.SKILLS) == len(arcs) + 3 and {"open_door", "close_door", "load"} <= set(rd.SKILLS)


def test_the_test3_and_test4_libraries() -> None:
    full = set(rd.SKILLS)
    test3 = full - set(rd.TEST3_MISSING)
    assert 1 not in _distances_to_pose0(_arcs(test3))          # no plan from Pose 1
    assert 1 in _distances_to_pose0(_arcs(test3 | {rd.TEST3_BRIDGE}))
    test4 = full - {rd.TEST4_SHORTCUT}
    longer = _distances_to_pose0(_arcs(test4))[4]
    shorter = _distances_to_pose0(_arcs(full))[4]
    assert shorter < longer


@pytest.fixture(scope="module")
def base_sim() -> Simulator:
    return Simulator.from_cell(CELL)


def _fresh(base: Simulator, seed: int = 0) -> Simulator:
    return Simulator(base.cell, base.cm, seed=seed)


def test_every_skill_runs_on_the_arm_and_ends_where_it_should(base_sim: Simulator) -> None:
    scan = base_sim.cell.scan_pose
    assert sorted(p.stem for p in rd.SCRIPTS.glob("*.yaml")) == sorted(rd.SKILLS)
    for skill in rd.SKILLS:
        sim = _fresh(base_sim)
        script = load_script(rd.script(skill), sim.cell)
        assert [s.skill for s in script.segments] == [skill] and script.seed == rd.skill_seed(0, skill)
        run_script(script, sim)
        tcp = sim.frame_poses()["tcp"]
        assert np.linalg.norm(tcp[0] - scan[0]) < 1e-3, skill
        assert sim.held is None, skill
        rest, door = sim.resting("workpiece"), sim.articulation_state("door")
        if skill.startswith("reorient_p"):
            b = int(skill.rsplit("_p", 1)[1])
            assert rest == (f"Pose {b}", "stand") and door == "closed", skill
        elif skill == "load":
            assert rest == ("Pose 0", "jaws") and door == "open"
        elif skill == "open_door":
            assert door == "open" and rest == ("Pose 0", "stand")
        elif skill == "close_door":
            assert door == "closed" and rest == ("Pose 0", "jaws")


def _read(path: Path) -> tuple[dict[str, int], list[tuple[int, str]], dict[tuple[str, str], list]]:
    topics: dict[str, int] = {}
    events: list[tuple[int, str]] = []
    frames: dict[tuple[str, str], list] = {}
    with path.open("rb") as f:
        decoded = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    for _, channel, message, msg in decoded:
        topics[channel.topic] = topics.get(channel.topic, 0) + 1
        if channel.topic == "/demo/events":
            events.append((message.log_time, msg.data))
            continue
        for t in msg.transforms:
            stamp = t.header.stamp.sec * 10**9 + t.header.stamp.nanosec
            tr, rot = t.transform.translation, t.transform.rotation
            frames.setdefault((t.header.frame_id, t.child_frame_id), []).append(
                (stamp, np.array([tr.x, tr.y, tr.z]), np.array([rot.x, rot.y, rot.z, rot.w]), channel.topic))
    return topics, events, frames


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("demos")
    record([rd.script("reorient_p6_p1"), rd.script("open_door")], out, CELL)
    return out


def test_a_recorded_demonstration_reads_back(recorded: Path, base_sim: Simulator) -> None:
    topics, events, frames = _read(recorded / "reorient_p6_p1.mcap")
    assert topics["/tf_static"] == 1 and topics["/tf"] > 500 and topics["/demo/events"] == 10
    texts = [e for _, e in events]
    assert texts == ["start reorient_p6_p1", "waypoint", "waypoint", "grasp", "waypoint", "waypoint",
                     "waypoint", "release", "waypoint", "stop"]
    times = [t for t, _ in events]
    assert times == sorted(times) and times[0] > START_NS
    chain = ["world", "base_link", "link1", "link2", "link3", "link4", "link5", "link6", "tool0"]
    for parent, child in zip(chain, chain[1:]):
        assert (parent, child) in frames
    static = {k for k, v in frames.items() if v[0][3] == "/tf_static"}
    assert static == {("world", "base_link"), ("link6", "tool0"), ("tool0", "tcp"), ("world", "jaws")}
    # 100 Hz arm chain, ~30 Hz camera frames.
    arm = [s for s, *_ in frames[("link5", "link6")]]
    camera = [s for s, *_ in frames[("world", "workpiece")]]
    duration = (arm[-1] - arm[0]) / 1e9
    assert len(arm) / duration == pytest.approx(100, rel=0.05)
    assert len(camera) / duration == pytest.approx(30, rel=0.1)
    assert ("world", "door_marker") in frames
    # At start the workpiece rests in Pose 6, at stop in Pose 1 (within the camera noise).
    cell = base_sim.cell

    def workpiece_at(t: int) -> np.ndarray:
        return min(frames[("world", "workpiece")], key=lambda f: abs(f[0] - t))[2]

    wp = cell.object("workpiece")
    for t, pose in ((times[0], "Pose 6"), (times[-1], "Pose 1")):
        want = so3.multiply(wp.stable_pose(pose).quaternion, wp.frame.orientation)
        err = np.rad2deg(so3.angle(so3.multiply(so3.conjugate(want), workpiece_at(t)))[0])
        assert err < 2.0, (pose, err)
    # The camera noise is ~1 mm: the resting workpiece's position scatters by about that much.
    before = np.array([p for s, p, *_ in frames[("world", "workpiece")] if s <= times[0]])
    assert 0.2e-3 < float(np.mean(np.std(before, axis=0))) < 1.2e-3


def test_the_door_demonstration_moves_the_marker_along_y(recorded: Path, base_sim: Simulator) -> None:
    _, events, frames = _read(recorded / "open_door.mcap")
    assert [e for _, e in events][0] == "start open_door"
    marker = frames[("world", "door_marker")]
    first, last = marker[0][1], marker[-1][1]
    door = base_sim.cell.articulation("door")
    assert np.allclose(first, door.lower.position, atol=5e-3)
    assert np.allclose(last, door.upper.position, atol=5e-3)


def test_recording_is_deterministic_and_seeded(recorded: Path, tmp_path: Path) -> None:
    (again,) = record([rd.script("reorient_p6_p1")], tmp_path / "again.mcap", CELL).recordings
    assert Path(again.output).read_bytes() == (recorded / "reorient_p6_p1.mcap").read_bytes()
    (other,) = record([rd.script("reorient_p6_p1")], tmp_path / "other.mcap", CELL, seed=1).recordings
    assert other.seed == 1 and Path(other.output).read_bytes() != Path(again.output).read_bytes()


def test_demonstrations_are_small(recorded: Path) -> None:
    sizes = [p.stat().st_size for p in recorded.glob("*.mcap")]
    assert len(sizes) == 2 and max(sizes) < 300_000  # the 20 together stay well under 5 MB
