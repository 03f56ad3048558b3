"""The whole pipeline on the simulated cell: recorded demos → traces → library → plans → replays.

The demonstrations are recorded once per test session from their scripts (demos/machine_tending/scripts/),
grounded by `ground_log`, learnt by `learn_skill`: what `make demo` does, without the command-line processes.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from symbolctl.cli import main
from symbolctl.commands.record import record
from symbolctl.execution.replay import Perturbation, execute, observed_scene, set_up_scene
from symbolctl.formats import pddl
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import read_plan, write_plan
from symbolctl.formats.skills import SkillLibrary, save_library
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.diagnosis import shortest_plan_length_bfs
from symbolctl.planning.engines import validate_plan
from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan
from symbolctl.sim import Simulator, TfRecorder
from symbolctl.sim.model import default_cell_path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "demos/machine_tending"))
import skill_lists  # noqa: E402
import taught_demos  # noqa: E402

CONFIG = load_config(ROOT / "configs/machine_tending.yaml")
GOAL = load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG)
CELL = default_cell_path()
POSES = [f"Pose {i}" for i in range(9)]


@pytest.fixture(scope="session")
def demos(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("demos")
    record([skill_lists.script(s) for s in skill_lists.SKILLS], out, CELL)
    return out


def test_the_scripts_record_exactly_the_taught_demonstrations(demos) -> None:
    # The pins name the library versions they were recorded under; a mismatch says which and how to re-pin.
    got = taught_demos.digests(demos)
    assert got == taught_demos.pinned()["sha256"], taught_demos.mismatch_message(got)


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
    run = execute(planner, sim, result.actions, GOAL)
    assert run.success and run.replans == 0
    assert sim.resting("workpiece") == ("Pose 0", "jaws") and sim.marker_pose("door").position[1] < 0.4


def test_a_disturbance_is_recovered_by_replanning(planner, tmp_path) -> None:
    sim, state = start("Pose 6")
    result = planner.plan(state, GOAL)
    assert result.actions[0][0] == "reorient_p6_p0"
    run = execute(planner, sim, result.actions, GOAL, perturbations=[Perturbation.parse("1:workpiece=Pose 5")])
    assert run.success and run.replans == 1
    assert run.steps[0].outcome == "unexpected state"
    assert [s.skill for s in run.steps[1:3]] == ["reorient_p5_p7", "reorient_p7_p0"]


def test_replay_mcap_grounds_to_the_goal_state(planner, tmp_path) -> None:
    sim, state = start("Pose 3")
    result = planner.plan(state, GOAL)
    with TfRecorder(tmp_path / "run.mcap") as recorder:
        sim.recorder = recorder
        run = execute(planner, sim, result.actions, GOAL)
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
        execute(planner, sim, result.actions, GOAL)
    early, poses = initial_scene(tmp_path / "run.mcap", CONFIG, at_s=0.5)
    assert ("isInRelativeOrientation_54", "Gripper", "Workpiece") in early
    assert abs(poses["Workpiece"][0][2] - 0.06) < 0.01
    end, poses = initial_scene(tmp_path / "run.mcap", CONFIG)
    assert GOAL <= end and abs(poses["Workpiece"][0][0] - 0.5) < 0.01


def _replay_joint_path(args: list[str], monkeypatch) -> tuple[list[tuple[int, tuple[float, ...]]], dict | str]:
    """`symbolctl replay ARGS`: the arm's joint configuration at every tick of the clock, and what it printed
    (with --json the result, without what says where the run was recorded and the wall-clock figures)."""
    import contextlib
    import io

    path: list[tuple[int, tuple[float, ...]]] = []
    sample = Simulator.sample

    def logged(self, force: bool = False) -> None:
        if not force:  # once per tick (an event of a recording samples again, at the same time)
            path.append((self.t_ns, tuple(self.q.tolist())))
        sample(self, force)

    with monkeypatch.context() as m:
        m.setattr(Simulator, "sample", logged)
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            main(args)
    if "--json" not in args:
        return path, out.getvalue()
    result = json.loads(out.getvalue())
    for key in ("seconds", "record", "snapshots", "snapshot_note"):
        result.pop(key)
    for step in result["steps"]:
        step.pop("planner_ms")
    return path, result


def test_recording_and_snapshots_leave_the_replay_unchanged(planner, tmp_path, monkeypatch) -> None:
    # The camera samples of a recording draw their noise from a stream of their own: they do not change
    # what the replay observes after each step, hence its waypoints, its motion and its outcome.
    sim, state = start("Pose 7", seed=7)
    path = tmp_path / "plan.yaml"
    save_library(planner.library, tmp_path / "lib")
    write_plan(waypoint_plan(planner, planner.plan(state, GOAL), state, GOAL, observed_scene(sim, CONFIG),
                             library_path=str(tmp_path / "lib")), path)
    args = ["replay", str(path), "--config", str(ROOT / "configs/machine_tending.yaml"), "--seed", "7"]
    plain, text = _replay_joint_path(args, monkeypatch)
    as_json, plain_result = _replay_joint_path(args + ["--json"], monkeypatch)
    observed, observed_result = _replay_joint_path(
        args + ["--json", "--record", str(tmp_path / "run.mcap"), "--snapshots", str(tmp_path / "shots")],
        monkeypatch)
    assert (tmp_path / "run.mcap").stat().st_size > 0 and len(plain) > 1000 and "goal reached" in text
    assert plain_result["success"] and observed_result == plain_result
    assert as_json == plain and observed == plain  # the same joint configuration at the same time, tick by tick
