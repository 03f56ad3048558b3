"""The whole pipeline on the simulated cell: recorded demos → traces → library → plans → replays.

The demonstrations are recorded once per test session from their scripts (demos/machine_tending/scripts/),
grounded by `ground_log`, learnt by `learn_skill`: what `make demo` does, without the command-line processes.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import pytest

from symbolctl.cli import main
from symbolctl.config import load_config
from symbolctl.formats import pddl
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.diagnosis import shortest_plan_length_bfs
from symbolctl.planning.engines import validate_plan
from symbolctl.planning.problem import load_goal
from symbolctl.planning.waypoints import TaskPlanner, read_plan, waypoint_plan, write_plan
from symbolctl.replay import Perturbation, observed_scene, replay, set_up_scene
from symbolctl.sim import Simulator, TfRecorder
from symbolctl.sim.cell import Placement, default_cell_path
from symbolctl.sim.script import record_scripts
from symbolctl.skills import SkillLibrary, add_skill, save_library

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "demos/machine_tending"))
import skill_lists  # noqa: E402

CONFIG = load_config(ROOT / "configs/machine_tending.yaml")
GOAL = load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG)
CELL = default_cell_path()
POSES = [f"Pose {i}" for i in range(9)]


@pytest.fixture(scope="session")
def demos(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("demos")
    record_scripts([skill_lists.script(s) for s in skill_lists.SKILLS], out, CELL)
    return out


# sha256 of each demonstration as demos/machine_tending/record_demos.py recorded it (the Python program the
# scripts were generated from; removed once they gave the same bytes), with mcap's zstd writer of this venv.
TAUGHT = {
    "close_door": "ebe7dd1d35ed53c66d123426e4188e1c791d8f4b8649a7231b7b472fd8e61ff9",
    "load": "f3504c6e5d49af128bdbd339be73f8045adff8e071fa637e6e55c54e3e83dbeb",
    "open_door": "c17b756213221dba4ecada71d4da31d905cb5f38c28089fd2032116213ed1d78",
    "reorient_p0_p4": "83dbd8e5e45894be89cb58b862db07815217f39fd49fd3d6fab155faf9469003",
    "reorient_p0_p6": "3b7a77e919950c4bbe2ffb7a8b5d7796b7a2283c27e2648895f48d18b36eb7a2",
    "reorient_p0_p7": "07be9cf2d838bb9f966f5baa999aa9e4cc53e4c08b3af888502c5ea82fd6aed4",
    "reorient_p1_p3": "f0b44eff5464606b782bd3194ea60c1d5a12bec8830e91e2cb30b3f9f0e374f6",
    "reorient_p1_p8": "426aafcdbb89a21d41a3f01565e730dd2c5060217bfb8665c0ab35e4fab72b3a",
    "reorient_p2_p0": "c78c2d9c47c3e64ba6fe1229406a913519a049b78dcdcc01e784636d4a954372",
    "reorient_p2_p6": "37f5a71d2948e30a4ab8d07dbe21363d1355500f3c99466cd2a6de14bd7c0b08",
    "reorient_p3_p0": "deaf22e97af7491fc08dfe4205a5bc0a1e31c21cedeb98c5a34fb1bd1be216ee",
    "reorient_p4_p0": "42c6396e6e48ee0713d96743b692025e0636592d01d32b0d0ca2c31e371c9ce4",
    "reorient_p4_p2": "e25833bd7f1c6d0e76e6a3a4fc1094248a928f9b1e40319ebdf64b0a860ab82e",
    "reorient_p5_p7": "2a8b22d7fbb9643a3abbbf0b29cbacefa9e532843c2e3343e29bb1c3b13c6fd9",
    "reorient_p6_p0": "0c04fa81491408d3d668f7915d5a52b56b87cde0b2af1de031bd85fd5cd908e6",
    "reorient_p6_p1": "192851d3a45160cadb5a741968319109b099a9101a33f7b1b74f04586408c5e2",
    "reorient_p6_p2": "c3430399325a5185716276df0717f5dbdb3b72ffda72460f944450ad02089073",
    "reorient_p7_p0": "cf6750a2feb62b006b49c4a8e40e23f78e2f7893eafab738df31277471e2eb16",
    "reorient_p7_p5": "a8af74419b8d8021f21c8ef8950c59ae3ac7322fdfc3697cc5853d304f6ee134",
    "reorient_p8_p2": "4206fe69d8481bfc37a1769595a2aab273645ba5d1d25a10cf0c554ff097311a",
}


def test_the_scripts_record_exactly_the_taught_demonstrations(demos) -> None:
    got = {s: hashlib.sha256((demos / f"{s}.mcap").read_bytes()).hexdigest() for s in skill_lists.SKILLS}
    assert got == TAUGHT


@pytest.fixture(scope="session")
def library(demos) -> SkillLibrary:
    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, (CONFIG.world.name,))
    for skill in skill_lists.SKILLS:
        for seg in segment(ground_log([demos / f"{skill}.mcap"], CONFIG)):
            assert add_skill(lib, learn_skill(seg, CONFIG)) == "added"
    return lib


@pytest.fixture(scope="session")
def planner(library) -> TaskPlanner:
    return TaskPlanner(library, CONFIG)


def start(pose: str, seed: int = 0) -> tuple[Simulator, frozenset]:
    sim = Simulator.from_cell(CELL, seed=seed)
    sim.place("workpiece", Placement(pose, support="stand"))
    sim.move_to_scan_pose()
    return sim, ground_scene(observed_scene(sim, CONFIG), CONFIG)


def test_committed_library_is_what_make_demo_learns(library, tmp_path) -> None:
    save_library(library, tmp_path)
    for name in ("skills.yaml", "domain.pddl"):
        assert (ROOT / "domains/machine_tending" / name).read_text() == (tmp_path / name).read_text(), name


def test_learnt_reorientation_is_figure_8_shaped(library) -> None:
    skill = library.skill("reorient_p6_p1")
    text = pddl.action_pddl(skill.action)
    assert text.splitlines()[1:7] == [":parameters ( ?n0 ?n1 )", ":precondition (and", "(isAGripper ?n0)",
                                      "(isAWorkpiece ?n1)", "(isInRelativeOrientation_59 ?n0 ?n1)", ")"]
    assert skill.action.add == {("isInRelativeOrientation_77", "?n0", "?n1")}


@pytest.mark.parametrize("i", range(9))
def test_every_start_pose_plans_shortest_validates_and_replays(planner, i: int) -> None:
    sim, state = start(POSES[i], seed=i)
    result = planner.plan(state, GOAL)
    problem = planner.problem(state, GOAL)
    assert result.optimal
    assert result.length == shortest_plan_length_bfs(planner.domain, problem.objects, problem.init, problem.goal)
    ok, reason = validate_plan(planner.planner.domain_text, pddl.problem_pddl(problem, planner.domain), result.actions)
    assert ok, reason
    run = replay(planner, sim, result.actions, GOAL)
    assert run.success and run.replans == 0
    assert sim.resting("workpiece") == ("Pose 0", "jaws") and sim.marker_pose("door").position[1] < 0.4


def test_a_disturbance_is_recovered_by_replanning(planner, tmp_path) -> None:
    sim, state = start("Pose 6")
    result = planner.plan(state, GOAL)
    assert result.actions[0][0] == "reorient_p6_p0"
    run = replay(planner, sim, result.actions, GOAL, perturbations=[Perturbation.parse("1:workpiece=Pose 5")])
    assert run.success and run.replans == 1
    assert run.steps[0].outcome == "unexpected state"
    assert [s.skill for s in run.steps[1:3]] == ["reorient_p5_p7", "reorient_p7_p0"]


def test_replay_mcap_grounds_to_the_goal_state(planner, tmp_path) -> None:
    sim, state = start("Pose 3")
    result = planner.plan(state, GOAL)
    with TfRecorder(tmp_path / "run.mcap") as recorder:
        sim.recorder = recorder
        run = replay(planner, sim, result.actions, GOAL)
    assert run.success
    trace = ground_log([tmp_path / "run.mcap"], CONFIG)
    initial, final = trace.states()[0][1], trace.states()[-1][1]
    assert not GOAL <= initial and GOAL <= final


def test_replay_cli_plan_file_and_failure_exit_code(planner, tmp_path, capsys) -> None:
    sim, state = start("Pose 4")
    scene = observed_scene(sim, CONFIG)
    result = planner.plan(state, GOAL)
    path = tmp_path / "plan.yaml"
    lib_dir = tmp_path / "lib"
    save_library(planner.library, lib_dir)
    write_plan(waypoint_plan(planner, result, state, GOAL, scene, library_path=str(lib_dir)), path)
    plan = read_plan(path)
    assert plan.actions == [tuple(a) for a in result.actions]
    grasp = next(w for w in plan.steps[0]["waypoints"] if w["kind"] == "grasp")
    assert abs(grasp["position"][2] - scene["Workpiece"][0][2]) < 0.01  # resolved through the workpiece
    args = ["replay", str(path), "--config", str(ROOT / "configs/machine_tending.yaml"), "--json"]
    main(args)  # returns: exit 0
    assert json.loads(capsys.readouterr().out)["success"] is True
    # After the last step the workpiece is taken out of the jaws and no replan is allowed: exit 1.
    with pytest.raises(SystemExit) as info:
        main(args + ["--perturb", f"{len(plan.steps)}:workpiece=Pose 2", "--max-replans", "0"])
    out = json.loads(capsys.readouterr().out)
    assert info.value.code == 1 and out["success"] is False


def test_set_up_scene_reproduces_a_planned_scene(planner) -> None:
    sim, _ = start("Pose 7")
    sim.set_articulation("door", "open")
    scene = observed_scene(sim, CONFIG)
    other = Simulator.from_cell(CELL)
    set_up_scene(other, CONFIG, scene)
    assert other.resting("workpiece") == ("Pose 7", "stand") and other.articulation_state("door") == "open"


def test_plan_from_a_recorded_run_at_a_time(planner, tmp_path) -> None:
    from symbolctl.grounding.initial_state import initial_scene

    sim, state = start("Pose 2")
    result = planner.plan(state, GOAL)
    with TfRecorder(tmp_path / "run.mcap") as recorder:
        sim.recorder = recorder
        replay(planner, sim, result.actions, GOAL)
    early, poses = initial_scene(tmp_path / "run.mcap", CONFIG, at_s=0.5)
    assert ("isInRelativeOrientation_54", "Gripper", "Workpiece") in early
    assert abs(poses["Workpiece"][0][2] - 0.06) < 0.01
    end, poses = initial_scene(tmp_path / "run.mcap", CONFIG)
    assert GOAL <= end and abs(poses["Workpiece"][0][0] - 0.5) < 0.01
