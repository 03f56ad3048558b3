"""The kitting task (issue 12): relations by type, optional entities, waypoints that transfer, free places.

Two trays 0.5 m apart, two slots on each 0.10 m apart, two workpieces of one type
(`demos/kitting/kitting.yaml`). A demonstration is a ROS 2 MCAP written here with the tests' own
writer (tests/fixtures_mcap.py): the trays and slots on /tf_static, the TCP and the parts on /tf,
the events on /demo/events. One move is taught (wp1 from slot_a1 to slot_b1, wp2 in slot_a2) and
planned from every arrangement of the two parts in the four slots.
"""

from __future__ import annotations

import importlib.util
import itertools
from pathlib import Path

import numpy as np
import pytest
from fixtures_mcap import Ros2Log

from symbolctl.errors import GroundingError, NoPlanError
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.scene import load_scene
from symbolctl.formats.skills import SkillLibrary
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.diagnosis import shortest_plan_length_bfs
from symbolctl.planning.skillgraph import AWAY, find_relation, skill_graph, to_dot
from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan
from symbolctl.sim import Simulator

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


# --- one move taught, planned from every arrangement ------------------------------------------------

IN = "isInRelativePosition_0"


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> SkillLibrary:
    (seg,) = segment(ground_log([write_move_demo(tmp_path_factory.mktemp("kitting") / "move.mcap")], CONFIG))
    lib = SkillLibrary("kitting", CONFIG.name, CONFIG.hash, (CONFIG.world.name,))
    assert add_skill(lib, learn_skill(seg, CONFIG)) == "added"
    return lib


@pytest.fixture(scope="module")
def planner(library) -> TaskPlanner:
    return TaskPlanner(library, CONFIG)


def scene(wp1: str, wp2: str, offset=(0.0, 0.0, 0.0), yaw_deg: float = 0.0) -> dict[str, Pose]:
    """The cell with the parts in slots `wp1` and `wp2`; wp2 shifted by `offset` and turned by `yaw_deg`."""
    yaw = so3.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.deg2rad(yaw_deg)).reshape(4)
    return {**fixture_poses(), "wp1": Pose.of(slot_position(wp1), IDENTITY),
            "wp2": Pose.of(slot_position(wp2) + offset, yaw)}


def test_the_learnt_move_is_lifted_typed_and_needs_a_free_slot_on_its_own_tray(library) -> None:
    (move,) = library.skills
    a = move.action
    assert move.demonstrated_with == ("tray_a", "tray_b", "slot_a1", "slot_b1", "wp1")
    assert a.parameters == ("?n0", "?n1", "?n2", "?n3", "?n4")
    # The held (Tray, Slot) atoms: the source slot is on the source tray, the target slot on the target tray.
    assert {(IN, "?n0", "?n2"), (IN, "?n1", "?n3")} <= a.precondition
    assert a.add == {(IN, "?n3", "?n4"), (IN, "?n1", "?n4")}
    assert move.object == "?n4" and move.place_target == "?n3"  # the slot: tighter than the tray
    assert {(f.type_predicate, f.place) for f in a.free_places} == {("isAWorkpiece", (IN, "?n3", "?x"))}
    # Approach, grasp and lift relative to the part; carry, release, retreat relative to the slot; home in the world.
    assert [(w.kind, w.reference) for w in move.waypoints] == [
        ("waypoint", "?n4"), ("grasp", "?n4"), ("waypoint", "?n4"), ("waypoint", "?n3"), ("release", "?n3"),
        ("waypoint", "?n3"), ("home", "world")]
    np.testing.assert_allclose(move.waypoints[2].position, [0, 0, LIFT_HEIGHT], atol=1e-6)  # above the part


@pytest.mark.parametrize("target", ["slot_b2", "slot_b1"])
def test_grasp_and_lift_follow_the_part_moved_and_the_place_follows_its_slot(planner, target) -> None:
    """Wrong 1 of issue 12: taught on wp1 (slot_a1 → slot_b1), applied to wp2 in slot_a2. The lift used to
    be stored relative to the place target: into slot_b1 it resolved above slot_a1, 10 cm beside wp2."""
    other = {"slot_b2": "slot_b1", "slot_b1": "slot_b2"}[target]
    poses = scene(other, "slot_a2", offset=(0.008, -0.006, 0.0), yaw_deg=15.0)
    result = planner.plan(ground_scene(poses, CONFIG), GOAL)
    assert result.actions == [("move", "tray_a", "tray_b", "slot_a2", target, "wp2")]
    (step,) = waypoint_plan(planner, result, ground_scene(poses, CONFIG), GOAL, poses)["steps"]
    part, slot = Pose.of(*poses["wp2"]).position, slot_position(target)
    expected = [part + up(APPROACH_HEIGHT), part + up(GRASP_HEIGHT), part + up(LIFT_HEIGHT),
                slot + up(LIFT_HEIGHT), slot + up(GRASP_HEIGHT), slot + up(APPROACH_HEIGHT)]
    assert [w["reference"] for w in step["waypoints"][:6]] == ["wp2"] * 3 + [target] * 3
    for w, where in zip(step["waypoints"], expected):
        assert np.linalg.norm(np.array(w["position"]) - where) < 0.01, (w, where)
    np.testing.assert_allclose(step["waypoints"][-1]["position"], SCAN, atol=1e-6)
    np.testing.assert_allclose(step["expected_poses"]["wp2"]["position"], slot, atol=1e-6)


ARRANGEMENTS = list(itertools.permutations(SLOTS, 2))  # (wp1's slot, wp2's slot): 12 arrangements


def test_every_arrangement_plans_shortest_with_no_slot_given_two_parts(planner) -> None:
    """Wrong 2 of issue 12: both parts on tray B used to take 2 steps that released both in slot_b1."""
    assert len(ARRANGEMENTS) == 12
    for wp1, wp2 in ARRANGEMENTS:
        poses = scene(wp1, wp2)
        state = ground_scene(poses, CONFIG)
        result = planner.plan(state, GOAL)
        problem = planner.problem(state, GOAL)
        shortest = shortest_plan_length_bfs(planner.domain, problem.objects, problem.init, problem.goal)
        on_b = [s.startswith("slot_b") for s in (wp1, wp2)]
        assert result.length == shortest == on_b.count(False), (wp1, wp2, result.actions)
        plan = waypoint_plan(planner, result, state, GOAL, poses)
        at = {w: Pose.of(*poses[w]).position for w in ("wp1", "wp2")}
        for step in plan["steps"]:
            at.update({w: np.array(p["position"]) for w, p in step["expected_poses"].items()})
            slots = [min(SLOTS, key=lambda s: np.linalg.norm(slot_position(s) - at[w])) for w in at]
            assert slots[0] != slots[1], (wp1, wp2, result.actions)
        assert all(at[w][1] > 0.1 for w in at)  # both on tray B (y = 0.25)
        final = frozenset(map(tuple, plan["steps"][-1]["expected_state"])) if plan["steps"] else state
        assert GOAL <= final


def test_the_direct_translator_agrees_and_the_diagnosis_and_graph_read_the_model(planner, library) -> None:
    state = ground_scene(scene("slot_a1", "slot_a2"), CONFIG)
    direct = TaskPlanner(library, CONFIG, translator="direct")
    assert direct.plan(state, GOAL).length == planner.plan(state, GOAL).length == 2
    both_in_b1 = frozenset({(IN, "slot_b1", "wp1"), (IN, "slot_b1", "wp2")})
    with pytest.raises(NoPlanError):
        planner.plan(state, both_in_b1)
    lines = planner.diagnose(state, both_in_b1).describe()
    assert lines[0].startswith("every goal predicate is reachable on its own")


def test_the_skill_graph_of_a_position_relation_has_the_skill_between_its_symbol_and_away(library) -> None:
    """A one-bin position relation: its symbol and `away` (the part beyond the threshold) as nodes."""
    graph = skill_graph(library, CONFIG)  # every relation of wp1 has one arc: the first slot's is chosen
    assert graph.relation == ("slot_a1", "wp1") and graph.kind == "position"
    assert graph.nodes == (IN, AWAY) and graph.arcs == ((IN, AWAY, "move"),)
    into = skill_graph(library, CONFIG, find_relation(CONFIG, "slot_b1,wp1"))
    assert into.arcs == ((AWAY, IN, "move"),) and '"away" -> "isInRelativePosition_0" [label="move"]' in to_dot(into)
    # wp2 did not move in the demonstration: no skill changes its relations as it was demonstrated.
    assert skill_graph(library, CONFIG, find_relation(CONFIG, "slot_a2,wp2")).arcs == ()


def test_learn_skill_draws_the_chosen_position_relation(tmp_path: Path, cli) -> None:
    trace = tmp_path / "move.jsonl"
    assert cli(["ground", write_move_demo(tmp_path / "move.mcap"), "--config", CONFIG_PATH, "-o", trace])[0] == 0
    dot = tmp_path / "graph.dot"
    args = ["learn-skill", trace, "--config", CONFIG_PATH, "--out", tmp_path / "lib", "--graph", dot]
    assert cli(args + ["--graph-relation", "tray_b,wp1"])[0] == 0
    text = dot.read_text()
    assert 'position symbols of (tray_b, wp1)' in text and '"away" -> "isInRelativePosition_0" [label="move"]' in text
    code, _, err = cli(args[:-1] + [tmp_path / "other.dot", "--graph-relation", "tray_c,wp1"])
    assert code == 2 and "error: no relation (tray_c,wp1) in config kitting" in err
    assert not (tmp_path / "other.dot").exists()


def test_the_demo_sets_up_every_start_arrangement(tmp_path) -> None:
    # make demo's kitting runner puts wp1 where the cell starts wp2 (and the other way round): a slot a later
    # part leaves is not a taken place (it was refused once, and only make demo showed it)
    spec = importlib.util.spec_from_file_location("kitting_run_demo", ROOT / "demos/kitting/run_demo.py")
    runner = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(runner)
    config = load_config(runner.CONFIG)
    slots = Simulator.from_cell(runner.CELL).frame_poses()
    for i, (s1, s2) in enumerate(itertools.permutations(runner.SLOTS, 2)):
        scene = load_scene(runner.scene_file(tmp_path / f"{i}.yaml", {"wp1": s1, "wp2": s2}, seed=i), config)
        for part, slot in (("wp1", s1), ("wp2", s2)):
            assert np.linalg.norm(scene[part][0][:2] - slots[slot][0][:2]) < 0.005, (part, slot)
