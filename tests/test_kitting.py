"""The kitting task (issue 12): relations by type, optional entities, waypoints that transfer, free places.

Two trays 0.5 m apart, two slots on each 0.10 m apart, two workpieces of one type
(`demos/kitting/kitting.yaml`). A demonstration is a ROS 2 MCAP written here with the tests' own
writer (tests/fixtures_mcap.py): the trays and slots on /tf_static, the TCP and the parts on /tf,
the events on /demo/events. One move is taught (wp1 from slot_a1 to slot_b1, wp2 in slot_a2) and
planned from every arrangement of the two parts in the four slots.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fixtures_mcap import Ros2Log

from symbolctl.config import load_config
from symbolctl.errors import GroundingError
from symbolctl.geometry.pose import Pose
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.planning.problem import load_goal

ROOT = Path(__file__).resolve().parents[1]
CONFIG_PATH = ROOT / "demos/kitting/kitting.yaml"
CONFIG = load_config(CONFIG_PATH)
GOAL = load_goal(ROOT / "demos/kitting/goal.yaml", CONFIG)

T0 = 1_700_000_000_000_000_000
DOWN = (1.0, 0.0, 0.0, 0.0)  # the TCP points down
IDENTITY = (0.0, 0.0, 0.0, 1.0)
TRAYS = {"tray_a": (0.45, -0.25, 0.10), "tray_b": (0.45, 0.25, 0.10)}
SLOTS = {"slot_a1": ("tray_a", -0.05), "slot_a2": ("tray_a", 0.05),
         "slot_b1": ("tray_b", -0.05), "slot_b2": ("tray_b", 0.05)}
SCAN = np.array([0.30, 0.0, 0.50])
GRASP_HEIGHT, APPROACH_HEIGHT, LIFT_HEIGHT = 0.03, 0.10, 0.15  # TCP above the part's frame


def slot_position(slot: str) -> np.ndarray:
    tray, dx = SLOTS[slot]
    return np.array(TRAYS[tray]) + [dx, 0.0, 0.0]


def up(z: float) -> np.ndarray:
    return np.array([0.0, 0.0, z])


def write_move_demo(path: Path, source: str = "slot_a1", target: str = "slot_b1", part: str = "wp1",
                    others: dict[str, str] | None = None, name: str = "move") -> Path:
    """A demonstration of moving `part` from slot `source` to slot `target` (the other parts at rest in
    their slots), from the scan pose back to it: approach, grasp, lift, carry, place, release, retreat."""
    others = {"wp2": "slot_a2"} if others is None else others
    src, dst = slot_position(source), slot_position(target)
    # TCP keyframes (time s, position, event at that instant); the part rides with the TCP in between
    # the grasp and the release.
    keys = [(0.0, SCAN, None), (0.5, SCAN, f"start {name}"), (1.5, src + up(APPROACH_HEIGHT), "waypoint"),
            (2.0, src + up(GRASP_HEIGHT), "grasp"), (2.5, src + up(LIFT_HEIGHT), "waypoint"),
            (3.5, dst + up(LIFT_HEIGHT), "waypoint"), (4.0, dst + up(GRASP_HEIGHT), "release"),
            (4.5, dst + up(APPROACH_HEIGHT), "waypoint"), (5.5, SCAN, None), (6.0, SCAN, "stop"), (6.5, SCAN, None)]
    times = [k[0] for k in keys]
    with Ros2Log(path) as log:
        statics = [("world", tray, p, IDENTITY) for tray, p in TRAYS.items()]
        statics += [(tray, slot, (dx, 0.0, 0.0), IDENTITY) for slot, (tray, dx) in SLOTS.items()]
        log.tf_static(T0, statics, stamp_ns=0)
        for k in range(int(times[-1] * 50) + 1):
            t = k / 50
            tcp = np.array([np.interp(t, times, [key[1][i] for key in keys]) for i in range(3)])
            carried = src if t <= 2.0 else dst if t >= 4.0 else tcp - up(GRASP_HEIGHT)
            tfs = [("world", "tcp", tcp, DOWN), ("world", part, carried, IDENTITY)]
            tfs += [("world", other, slot_position(slot), IDENTITY) for other, slot in others.items()]
            log.tf(T0 + round(t * 1e9), tfs)
            for key_t, _, event in keys:
                if event is not None and abs(key_t - t) < 1e-9:
                    log.event(T0 + round(t * 1e9), event)
    return path


def test_a_demonstration_without_an_optional_part_grounds_without_it(tmp_path: Path) -> None:
    trace = ground_log([write_move_demo(tmp_path / "alone.mcap", others={})], CONFIG)
    assert trace.header["stats"]["entities_never_seen"] == ["wp2"]
    states = [s for _, s in trace.states()]
    assert states and not any("wp2" in atom for s in states for atom in s)
    assert ("isInRelativePosition_0", "slot_a1", "wp1") in states[0]
    assert ("isInRelativePosition_0", "slot_b1", "wp1") in states[-1]
    # Without the flag a missing entity stays an error (it catches typos in frame names).
    strict = tmp_path / "strict.yaml"
    strict.write_text(CONFIG_PATH.read_text().replace("frame: wp2, optional: true", "frame: wp2"))
    with pytest.raises(GroundingError, match=r"frame 'wp2' of entity wp2 never appears in .*alone.mcap"):
        ground_log([tmp_path / "alone.mcap"], load_config(strict))


def test_ground_warns_once_about_an_absent_optional_entity(tmp_path: Path, cli) -> None:
    log = write_move_demo(tmp_path / "alone.mcap", others={})
    code, _, err = cli(["ground", log, "--config", CONFIG_PATH, "-o", tmp_path / "alone.jsonl"])
    assert code == 0
    assert err.count("warning") == 1
    assert "warning: optional entity wp2 never appears in" in err and "absent from the state" in err


def test_a_scene_may_leave_out_an_optional_entity() -> None:
    scene = {**fixture_poses(), "wp1": Pose.of(slot_position("slot_b2"), IDENTITY)}
    state = ground_scene(scene, CONFIG)
    assert ("isInRelativePosition_0", "tray_b", "wp1") in state
    assert not any("wp2" in atom for atom in state)


def fixture_poses() -> dict[str, Pose]:
    poses = {"world": Pose.identity(), "tcp": Pose.of(SCAN, DOWN)}
    poses.update({tray: Pose.of(p, IDENTITY) for tray, p in TRAYS.items()})
    poses.update({slot: Pose.of(slot_position(slot), IDENTITY) for slot in SLOTS})
    return poses
