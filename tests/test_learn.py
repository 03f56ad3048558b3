"""learn-skill: segments → action models (Fig. 8), waypoints, the library, PDDL both readers accept."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from pddl_parser import parse_domain

from symbolctl.errors import LearningError, TraceError
from symbolctl.formats import pddl
from symbolctl.formats.config import load_config
from symbolctl.formats.skills import SkillLibrary, library_to_yaml, load_library, save_library
from symbolctl.formats.trace import Event, StateRecord, Trace, write_trace
from symbolctl.geometry import so3
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.skillgraph import skill_graph, to_dot

ROOT = Path(__file__).resolve().parents[1]
CONFIG = load_config(ROOT / "configs/machine_tending.yaml")

ORI = "isInRelativeOrientation_{}"
DOOR_CLOSED = ("isInRelativePosition_42", "WRF", "MachineDoor")
DOOR_OPEN = ("isInRelativePosition_46", "WRF", "MachineDoor")
SCAN = ((0.4, -0.3, 0.45), (1.0, 0.0, 0.0, 0.0))


def pose_of(p, q=(0.0, 0.0, 0.0, 1.0)):
    return (tuple(float(v) for v in p), tuple(float(v) for v in q))


def poses(workpiece=(0.4, -0.3, 0.055), wp_q=(0, 0, 0, 1.0), tcp=SCAN, door=(0.35, 0.35, 0.35)):
    return {"WRF": pose_of((0, 0, 0)), "Gripper": pose_of(*tcp), "Workpiece": pose_of(workpiece, wp_q),
            "MachineDoor": pose_of(door), "MachineJaws": pose_of((0.5, 0.5, 0.2))}


def ori(k: int) -> tuple[str, str, str]:
    return (ORI.format(k), "Gripper", "Workpiece")


def demo_trace(demos, source="demo.mcap", config=CONFIG) -> Trace:
    """Demonstrations as a trace: each (name, S0, S1, [(kind, tcp pose, state, poses)], poses0, poses1)."""
    records = []
    t = 0
    for name, s0, s1, waypoints, p0, p1 in demos:
        records.append(StateRecord(t, s0) if not records else None)
        records.append(Event(t + 1, "start", name, s0, p0))
        for i, (kind, state, ps) in enumerate(waypoints):
            records.append(Event(t + 2 + i, kind, None, state, ps))
        records.append(Event(t + 50, "stop", None, s1, p1))
        t += 100
    header = {"format": "symbolctl-trace", "version": 1,
              "config": {"name": config.name, "hash": config.hash, "path": None},
              "sources": [source], "time_range": [0, t], "entities": [e.name for e in config.entities]}
    return Trace(header=header, records=[r for r in records if r is not None])


def reorientation(name="s_25", src=16, dst=37):
    s0 = frozenset({ori(src), DOOR_CLOSED})
    s1 = frozenset({ori(dst), DOOR_CLOSED})
    above = ((0.4, -0.3, 0.15), (1.0, 0, 0, 0))
    grasp = ((0.4, -0.3, 0.06), (1.0, 0, 0, 0))
    wps = [("waypoint", s0, poses(tcp=above)), ("grasp", s0, poses(tcp=grasp)),
           ("waypoint", s0, poses(tcp=((0.4, -0.3, 0.2), (0.7071068, 0, 0, 0.7071068)))),
           ("release", s1, poses(tcp=grasp))]
    return (name, s0, s1, wps, poses(), poses())


from test_pddl import FIG8  # noqa: E402  (the paper's Fig. 8, as text)


def test_reorientation_has_the_shape_of_figure_8() -> None:
    (seg,) = segment(demo_trace([reorientation()]))
    skill = learn_skill(seg, CONFIG)
    assert pddl.action_pddl(skill.action) == FIG8
    assert skill.demonstrated_with == ("Gripper", "Workpiece")
    assert [w.kind for w in skill.waypoints] == ["waypoint", "grasp", "waypoint", "release", "home"]
    assert [w.gripper for w in skill.waypoints] == [None, "close", None, "open", None]
    # Approach and grasp relative to the workpiece, then (no place target) still the workpiece's start pose.
    assert [w.reference for w in skill.waypoints] == ["?n1", "?n1", "?n1", "?n1", "WRF"]
    np.testing.assert_allclose(skill.waypoints[1].position, [0.0, 0.0, 0.005], atol=1e-9)
    np.testing.assert_allclose(skill.waypoints[-1].position, SCAN[0])


def test_load_skill_takes_the_door_into_its_preconditions() -> None:
    """The paper's support symbol: the Door-Workpiece relation makes the door a parameter of load."""
    loaded = [("isInRelativePosition_0", "MachineJaws", "Workpiece"), ("isInRelativePosition_0", "MachineDoor",
                                                                       "Workpiece")]
    s0 = frozenset({ori(39), DOOR_OPEN})
    s1 = frozenset({DOOR_OPEN, *loaded})
    at_jaws = poses(workpiece=(0.5, 0.5, 0.2), tcp=((0.5, 0.5, 0.21), (1.0, 0, 0, 0)), door=(0.35, 0.75, 0.35))
    wps = [("grasp", s0, poses(tcp=((0.4, -0.3, 0.06), (1.0, 0, 0, 0)), door=(0.35, 0.75, 0.35))),
           ("release", s1, at_jaws)]
    demo = ("load", s0, s1, wps, poses(door=(0.35, 0.75, 0.35)),
            poses(workpiece=(0.5, 0.5, 0.2), door=(0.35, 0.75, 0.35)))
    (seg,) = segment(demo_trace([demo]))
    skill = learn_skill(seg, CONFIG)
    assert skill.demonstrated_with == ("Gripper", "Workpiece", "MachineDoor", "MachineJaws")
    a = skill.action
    assert ("isInRelativePosition_46", "WRF", "?n2") in a.precondition  # the door must be open
    assert ("isInRelativeOrientation_39", "?n0", "?n1") in a.precondition  # only this pose loads
    assert a.add == {("isInRelativePosition_0", "?n3", "?n1"), ("isInRelativePosition_0", "?n2", "?n1")}
    assert skill.object == "?n1" and skill.place_target == "?n3"  # jaws: the tightest relation
    assert [w.reference for w in skill.waypoints] == ["?n1", "?n3", "WRF"]
    np.testing.assert_allclose(skill.waypoints[1].position, [0, 0, 0.01], atol=1e-9)
    assert skill.object_final.reference == "?n3"
    np.testing.assert_allclose(skill.object_final.position, [0, 0, 0], atol=1e-9)


def test_the_lift_is_relative_to_the_object_until_it_clears_its_source() -> None:
    """Decided by where the object is at each waypoint, not by the waypoint's index. With no source
    relation (load's only deactivated atom is the gripper's), clearing is moving more than 2 cm."""
    from symbolctl.learning.learn import LIFT_CLEARANCE_M

    assert LIFT_CLEARANCE_M == 0.02
    loaded = ("isInRelativePosition_0", "MachineJaws", "Workpiece")
    s0, s1 = frozenset({ori(39), DOOR_OPEN}), frozenset({DOOR_OPEN, loaded})
    start, jaws, down = np.array([0.4, -0.3, 0.055]), np.array([0.5, 0.5, 0.2]), (1.0, 0, 0, 0)

    def carried(at, kind="waypoint", state=s0):  # the TCP 1 cm above the workpiece it holds
        return (kind, state, poses(workpiece=tuple(at), tcp=(tuple(np.add(at, [0, 0, 0.01])), down)))

    final = poses(workpiece=tuple(jaws))
    lifts = [carried(start + [0, 0, 0.01]), carried(start + [0, 0, 0.12])]  # a wiggle, then clear of the stand
    demo = ("load", s0, s1, [carried(start, "grasp"), *lifts, carried(jaws + [0, 0, 0.1]),
                             carried(jaws, "release", s1)], poses(), final)
    skill = learn_skill(segment(demo_trace([demo]))[0], CONFIG)
    assert skill.place_target == "?n2"  # the jaws (the door is not in this demonstration's change)
    assert [w.reference for w in skill.waypoints] == ["?n1", "?n1", "?n1", "?n2", "?n2", "WRF"]
    np.testing.assert_allclose(skill.waypoints[2].position, [0, 0, 0.13], atol=1e-9)
    # Straight from the grasp to beside the jaws: the object is nearer its end than its start, a carry.
    direct = ("load", s0, s1, [carried(start, "grasp"), carried(jaws + [0, 0, 0.1]), carried(jaws, "release", s1)],
              poses(), final)
    assert [w.reference for w in learn_skill(segment(demo_trace([direct]))[0], CONFIG).waypoints] == \
        ["?n1", "?n2", "?n2", "WRF"]


def test_a_skill_that_puts_its_object_into_a_place_requires_the_place_free(tmp_path: Path) -> None:
    """load puts the workpiece between the jaws: no workpiece may be there at the start (the jaws hold
    one). Not the door's relation: the jaws are the place target (the tightest relation)."""
    s0, s1 = frozenset({ori(39), DOOR_OPEN}), frozenset({DOOR_OPEN, ("isInRelativePosition_0", "MachineJaws",
                                                                     "Workpiece")})
    demo = ("load", s0, s1, [], poses(), poses(workpiece=(0.5, 0.5, 0.2)))
    skill = learn_skill(segment(demo_trace([demo]))[0], CONFIG)
    assert skill.action.free_places == {pddl.FreePlace("isAWorkpiece", ("isInRelativePosition_0", "?n2", "?x"))}
    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, ("WRF",))
    add_skill(lib, skill)
    skills_path, domain_path = save_library(lib, tmp_path)
    assert "  free_places:\n  - type: isAWorkpiece\n    place: [isInRelativePosition_0, '?n2', '?x']\n" \
        in skills_path.read_text()
    assert load_library(tmp_path).skills[0].action == skill.action
    assert parse_domain(domain_path.read_text()) == lib.domain()
    # The config's switch turns it off: the same skill without the condition.
    off = tmp_path / "off.yaml"
    off.write_text(CONFIG.path.read_text() + "learning: {places_must_be_free: false}\n")
    plain = learn_skill(segment(demo_trace([demo], config=load_config(off)))[0], load_config(off))
    assert plain.action.free_places == frozenset()
    assert plain.action.precondition == skill.action.precondition
    assert "free_places" not in library_to_yaml(SkillLibrary("m", "m", "h", ("WRF",), [plain]))


def test_a_place_that_held_two_in_the_demonstration_is_not_required_free(tmp_path: Path) -> None:
    """Only what held in the demonstration is learnt: a place another workpiece was in at the start
    evidently holds more than one."""
    path = tmp_path / "two.yaml"
    path.write_text(CONFIG.path.read_text().replace(
        "  - {name: MachineJaws,", "  - {name: Spare, type: Workpiece, frame: spare}\n  - {name: MachineJaws,")
        .replace("relations:\n", "relations:\n  - {reference: MachineJaws, target: Spare, threshold: 0.1, "
                 "position_bins: 1, orientation_bins: 1}\n"))
    two = load_config(path)
    loaded = ("isInRelativePosition_0", "MachineJaws", "Workpiece")
    spare = ("isInRelativePosition_0", "MachineJaws", "Spare")
    for s0, free in ((frozenset({ori(39)}), True), (frozenset({ori(39), spare}), False)):
        demo = ("load", s0, s0 - {ori(39)} | {loaded}, [], poses(), poses(workpiece=(0.5, 0.5, 0.2)))
        skill = learn_skill(segment(demo_trace([demo], config=two))[0], two)
        assert bool(skill.action.free_places) is free


def test_door_skill_is_a_free_world_frame_parameter() -> None:
    s0, s1 = frozenset({ori(39), DOOR_CLOSED}), frozenset({ori(39), DOOR_OPEN})
    demo = ("open_door", s0, s1, [("grasp", s0, poses()), ("release", s1, poses(door=(0.35, 0.75, 0.35)))],
            poses(), poses(door=(0.35, 0.75, 0.35)))
    skill = learn_skill(segment(demo_trace([demo]))[0], CONFIG)
    assert skill.action.parameters == ("?n0",)
    assert skill.action.precondition == {("isAMachineDoor", "?n0"), ("isInRelativePosition_42", "WRF", "?n0")}
    assert skill.object == "?n0" and skill.place_target is None


def test_segment_without_change_is_an_error_naming_a_relation() -> None:
    s = frozenset({ori(39), DOOR_CLOSED})
    turned = poses(wp_q=tuple(so3.from_axis_angle(np.array([1.0, 0, 0]), np.deg2rad(40))))
    (seg,) = segment(demo_trace([("noop", s, s, [], poses(), turned)]))
    with pytest.raises(LearningError, match=r"segment 'noop'.*no symbolic change.*\(Gripper, Workpiece\).*turned 40"):
        learn_skill(seg, CONFIG)


@pytest.mark.parametrize(("events", "needle"), [
    (["start", "waypoint"], "has no matching 'stop'"),
    (["stop"], "without a matching 'start'"),
    (["start", "start", "stop"], "overlapping segments"),
    (["waypoint"], "no start/stop events"),
])
def test_bad_segments(events: list[str], needle: str) -> None:
    s = frozenset({DOOR_CLOSED})
    records = [StateRecord(0, s)] + [Event(i + 1, kind, "x" if kind == "start" else None, s, poses())
                                     for i, kind in enumerate(events)]
    with pytest.raises(TraceError, match=needle):
        segment(Trace(header={"sources": ["a.mcap"]}, records=records))


def test_rests_segmenter_cuts_between_still_states() -> None:
    a, b, c = frozenset({ori(39)}), frozenset({ori(8)}), frozenset({ori(77)})
    s = 1_000_000_000
    records = [StateRecord(0, a), StateRecord(3 * s, frozenset({ori(5)})),
               Event(int(3.1 * s), "grasp", None, a, poses()), StateRecord(int(3.2 * s), b),
               StateRecord(6 * s, c)]
    tr = Trace(header={"sources": ["x"], "time_range": [0, 9 * s]}, records=records)
    segs = segment(tr, "rests", rest_s=2.0)
    assert [(sg.initial, sg.final) for sg in segs] == [(a, b), (b, c)]
    assert [e.kind for e in segs[0].waypoints] == ["grasp"]


def test_entity_unknown_to_the_config() -> None:
    s0 = frozenset({("isInRelativePosition_0", "Robot", "Workpiece")})
    (seg,) = segment(demo_trace([("x", s0, frozenset(), [], poses(), poses())]))
    with pytest.raises(LearningError, match="entity 'Robot'.*not in config"):
        learn_skill(seg, CONFIG)


def test_library_merge_duplicate_replace_and_round_trip(tmp_path: Path) -> None:
    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, ("WRF",))
    first = learn_skill(segment(demo_trace([reorientation("r_a", 16, 37)]))[0], CONFIG)
    assert add_skill(lib, first) == "added"
    # A second demonstration of r_a whose initial state also had the door open: preconditions intersect.
    s0 = frozenset({ori(16), DOOR_CLOSED})
    again = learn_skill(segment(demo_trace([("r_a", s0, frozenset({ori(37), DOOR_CLOSED}), [], poses(),
                                             poses())]))[0], CONFIG)
    assert add_skill(lib, again) == "merged"
    assert len(lib.skill("r_a").demonstrations) == 2
    # Same effects under another name: a duplicate, not added.
    dup = learn_skill(segment(demo_trace([reorientation("r_b", 16, 37)]))[0], CONFIG)
    assert add_skill(lib, dup) == "duplicate of r_a" and len(lib.skills) == 1
    # Same name, other effects: an error that shows the difference.
    other = learn_skill(segment(demo_trace([reorientation("r_a", 16, 8)]))[0], CONFIG)
    with pytest.raises(LearningError, match=r"disagree on the effects: no bijection of the parameters makes them "
                                            r"agree; the closest \(the identity\): add "
                                            r"\(isInRelativeOrientation_37 \?n0 \?n1\) vs "
                                            r"\(isInRelativeOrientation_8 \?n0 \?n1\)"):
        add_skill(lib, other)
    assert add_skill(lib, other, replace_name="r_a") == "replaced"
    assert lib.skill("r_a").action.add == {("isInRelativeOrientation_8", "?n0", "?n1")}
    skills_path, domain_path = save_library(lib, tmp_path / "lib")
    again_lib = load_library(tmp_path / "lib")
    assert library_to_yaml(again_lib) == skills_path.read_text()
    assert parse_domain(domain_path.read_text()) == lib.domain()


def test_domain_and_problem_pass_fast_downward_and_unified_planning(tmp_path: Path) -> None:
    from unified_planning.io import PDDLReader

    from symbolctl.planning.fast_downward import Planner
    from symbolctl.planning.problem import build_problem

    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, ("WRF",))
    for src, dst in ((16, 37), (37, 39)):
        add_skill(lib, learn_skill(segment(demo_trace([reorientation(f"r_{src}_{dst}", src, dst)]))[0], CONFIG))
    save_library(lib, tmp_path)
    problem = build_problem(lib.domain(), CONFIG, {ori(16), DOOR_CLOSED}, {ori(39)})
    (tmp_path / "problem.pddl").write_text(pddl.problem_pddl(problem, lib.domain()))
    up_problem = PDDLReader().parse_problem(str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl"))
    assert len(up_problem.actions) == 2
    result = Planner(lib.domain()).plan_problem(problem)
    assert [a[0] for a in result.actions] == ["r_16_37", "r_37_39"]


def test_skill_graph_shows_disconnected_parts(tmp_path: Path) -> None:
    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, ("WRF",))
    for src, dst in ((16, 37), (37, 16), (8, 39)):
        add_skill(lib, learn_skill(segment(demo_trace([reorientation(f"r_{src}_{dst}", src, dst)]))[0], CONFIG))
    graph = skill_graph(lib, CONFIG, labels={ORI.format(39): "Pose 0"})
    assert sorted(map(sorted, graph.components())) == [[ORI.format(16), ORI.format(37)],
                                                       [ORI.format(39), ORI.format(8)]]
    assert graph.stuck() == []  # nothing needs a symbol of this relation without changing it
    dot = to_dot(graph)
    assert '"isInRelativeOrientation_16" -> "isInRelativeOrientation_37" [label="r_16_37"];' in dot
    assert 'label="Pose 0\\n(39)"' in dot




def write_problem_inputs(tmp_path: Path) -> tuple[Path, Path, Path]:
    """A trace of two reorientations (16 → 37 → 39), a scene with the workpiece in symbol 16, and a
    goal of symbol 39: (trace, scene, goal)."""
    trace_path = tmp_path / "demo.jsonl"
    write_trace(demo_trace([reorientation("r_16_37", 16, 37), reorientation("r_37_39", 37, 39)]), trace_path)
    scene = tmp_path / "scene.yaml"
    wp_q = so3.canonical(so3.from_rotation_vector(np.deg2rad([[65, -131, -9]])))[0]
    scene.write_text("Gripper: {position: [0.4, -0.3, 0.45], orientation: [1, 0, 0, 0]}\n"
                     f"Workpiece: {{position: [0.4, -0.3, 0.055], orientation: {[float(v) for v in wp_q]}}}\n"
                     "MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}\n"
                     "MachineJaws: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}\n")
    goal = tmp_path / "goal.yaml"
    goal.write_text("goal:\n  - isInRelativeOrientation_39(Gripper, Workpiece)\n")
    return trace_path, scene, goal


def test_cli_learns_writes_problem_and_graph(tmp_path: Path, cli) -> None:
    trace_path, scene, goal = write_problem_inputs(tmp_path)
    out = tmp_path / "lib"
    code, stdout, err = cli(["learn-skill", str(trace_path), "--config", str(ROOT / "configs/machine_tending.yaml"),
                                 "--out", str(out), "--problem", str(scene), "--goal", str(goal),
                                 "--graph", str(tmp_path / "g.dot"), "--json"])
    assert code == 0, err
    data = json.loads(stdout)
    assert [r["outcome"] for r in data["skills"]] == ["added", "added"]
    assert sorted(p.name for p in out.iterdir()) == ["domain.pddl", "problem.pddl", "skills.yaml"]
    assert "(isInRelativeOrientation_39 Gripper Workpiece)" in (out / "problem.pddl").read_text()
    assert (tmp_path / "g.dot").read_text().startswith("digraph")


def test_cli_refuses_a_trace_of_another_config_and_writes_nothing(tmp_path: Path, cli) -> None:
    other = tmp_path / "other.yaml"
    other.write_text((ROOT / "configs/machine_tending.yaml").read_text().replace("threshold: 0.7", "threshold: 0.8"))
    trace_path = tmp_path / "demo.jsonl"
    write_trace(demo_trace([reorientation()], config=load_config(other)), trace_path)
    out = tmp_path / "lib"
    code, stdout, err = cli(["learn-skill", str(trace_path), "--config", str(ROOT / "configs/machine_tending.yaml"),
                                 "--out", str(out)])
    assert code == 2 and "made with config" in err and err.count("\n") == 1
    assert not out.exists()


def test_malformed_library_names_file_and_line(tmp_path: Path) -> None:
    from symbolctl.errors import ConfigError

    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, ("WRF",))
    add_skill(lib, learn_skill(segment(demo_trace([reorientation()]))[0], CONFIG))
    skills_path, _ = save_library(lib, tmp_path)
    text = skills_path.read_text()
    skills_path.write_text(text.replace("  add:\n", "  added:\n"))
    line = text.splitlines().index("- name: s_25") + 1
    with pytest.raises(ConfigError, match=rf"skills\.yaml:{line}: skills\[0\]: malformed skill: missing or wrong "
                                          r"field 'add'"):
        load_library(tmp_path)
    skills_path.write_text(text.replace("version: 1", "version: 7"))
    with pytest.raises(ConfigError, match=r"skills\.yaml:2: version: unsupported version 7"):
        load_library(tmp_path)


def test_skill_graph_marks_the_symbols_that_cannot_reach_what_the_goal_needs() -> None:
    """The paper's Test 3 at a glance: 77 → 78 only, while loading needs 39."""
    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, ("WRF",))
    for src, dst in ((77, 78), (59, 77), (59, 39), (8, 39)):
        add_skill(lib, learn_skill(segment(demo_trace([reorientation(f"r_{src}_{dst}", src, dst)]))[0], CONFIG))
    s0, s1 = frozenset({ori(39), DOOR_OPEN}), frozenset({DOOR_OPEN, ("isInRelativePosition_0", "MachineJaws",
                                                                     "Workpiece")})
    add_skill(lib, learn_skill(segment(demo_trace([("load", s0, s1, [], poses(), poses())]))[0], CONFIG))
    graph = skill_graph(lib, CONFIG)
    assert graph.highlight == {ORI.format(39)}
    assert graph.stuck() == [ORI.format(77), ORI.format(78)]
    assert 'color="#cc0000"' in to_dot(graph)


def test_demonstrated_names_become_pddl_names() -> None:
    from symbolctl.learning.learn import pddl_name

    assert pddl_name("reorient_p6_p1") == "reorient_p6_p1"
    assert pddl_name("pick up the box!") == "pick_up_the_box"
    assert pddl_name("2nd try") == "s_2nd_try"
    (seg,) = segment(demo_trace([reorientation("turn it over", 16, 37)]))
    assert learn_skill(seg, CONFIG).action.name == "turn_it_over"


def test_a_graph_that_is_neither_png_nor_dot_is_refused_before_anything_is_written(tmp_path: Path, cli) -> None:
    out = tmp_path / "lib"
    code, _, err = cli(["learn-skill", ROOT / "tests" / "does_not_matter.jsonl", "-c", CONFIG.path, "-o", out,
                        "--graph", tmp_path / "graph.svg"])
    assert code == 2 and "graph.svg: the skill graph is drawn as FILE.png or FILE.dot" in err
    assert err.count("\n") == 1 and not out.exists()
