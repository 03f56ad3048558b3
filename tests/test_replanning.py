"""Replanning after a failed step: the failed ground action is avoided from the state it failed in,
and retried once the world has changed.

The committed library (what `make demo` learns: tests/test_replay.py checks it), with one skill's
first waypoint moved out of the arm's reach.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from symbolctl.cli import main
from symbolctl.errors import NoPlanError
from symbolctl.execution.replay import Perturbation, execute, observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import write_plan
from symbolctl.formats.skills import SkillLibrary, Waypoint, load_library, save_library
from symbolctl.grounding.ground import ground_scene
from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan
from symbolctl.sim import Simulator
from symbolctl.sim.model import default_cell_path

ROOT = Path(__file__).resolve().parents[1]
CONFIG_PATH = ROOT / "configs/machine_tending.yaml"
CONFIG = load_config(CONFIG_PATH)
GOAL = load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG)
OUT_OF_REACH = Waypoint("waypoint", "WRF", (2.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def library() -> SkillLibrary:
    return load_library(ROOT / "domains/machine_tending")


def _unreachable(library: SkillLibrary, name: str) -> SkillLibrary:
    """The library with `name`'s first waypoint 2 m away (the arm reaches 0.9 m)."""
    skills = [dataclasses.replace(s, waypoints=(OUT_OF_REACH, *s.waypoints)) if s.name == name else s
              for s in library.skills]
    return dataclasses.replace(library, skills=skills)


def _start(pose: str) -> tuple[Simulator, frozenset]:
    sim = Simulator.from_cell(default_cell_path())
    sim.place("workpiece", Placement(pose, support="stand"))
    sim.move_to_scan_pose()
    return sim, ground_scene(observed_scene(sim, CONFIG), CONFIG)


@pytest.mark.parametrize("translator", ["fast-downward", "direct"])
def test_a_forbidden_ground_action_is_planned_around_with_either_translator(library, translator) -> None:
    planner = TaskPlanner(library, CONFIG, translator=translator)
    _, state = _start("Pose 6")
    first = planner.plan(state, GOAL).actions
    assert first[0] == ("reorient_p6_p0", "Gripper", "Workpiece")
    around = planner.plan(state, GOAL, forbidden=[first[0]]).actions
    assert [a[0] for a in around[:2]] == ["reorient_p6_p2", "reorient_p2_p0"] and first[0] not in around
    with pytest.raises(NoPlanError):
        planner.plan(state, GOAL, forbidden=[("open_door", "MachineDoor")])


def test_an_unreachable_step_with_another_route_replays_by_the_other_route(library) -> None:
    planner = TaskPlanner(_unreachable(library, "reorient_p6_p0"), CONFIG)
    sim, state = _start("Pose 6")
    run = execute(planner, sim, planner.plan(state, GOAL).actions, GOAL)
    assert run.success and run.failure is None and run.replans == 1
    assert [(s.skill, s.outcome) for s in run.steps][:3] == [
        ("reorient_p6_p0", "failed"), ("reorient_p6_p2", "ok"), ("reorient_p2_p0", "ok")]
    assert "unreachable" in run.steps[0].note
    assert run.steps[0].observed_state == [list(a) for a in sorted(state)]  # the arm never got to the workpiece
    assert [s.skill for s in run.steps].count("reorient_p6_p0") == 1


def test_an_unreachable_step_without_another_route_fails_once_with_one_clear_line(library, tmp_path, capsys) -> None:
    lib_dir = tmp_path / "lib"
    save_library(_unreachable(library, "open_door"), lib_dir)
    planner = TaskPlanner(load_library(lib_dir), CONFIG)
    sim, state = _start("Pose 0")
    plan = tmp_path / "plan.yaml"
    write_plan(waypoint_plan(planner, planner.plan(state, GOAL), state, GOAL, observed_scene(sim, CONFIG),
                             library_path=str(lib_dir)), plan)
    args = ["replay", str(plan), "--config", str(CONFIG_PATH), "--max-replans", "5"]
    with pytest.raises(SystemExit) as info:
        main(args)
    out = capsys.readouterr().out
    assert info.value.code == 1
    line = "step 1, open_door(MachineDoor) failed: waypoint 1/8 (waypoint): unreachable: "
    assert line in out and out.count("no plan avoids it") == 1 and "goal NOT reached after 1 step, 1 replan," in out
    assert "None" not in out  # planner_ms of a step not planned again: "-"
    with pytest.raises(SystemExit):
        main(args + ["--json"])
    result = json.loads(capsys.readouterr().out)
    assert result["failure"].startswith(line) and result["failure"].endswith("; no plan avoids it")
    assert [s["outcome"] for s in result["steps"]] == ["failed"] and result["replans"] == 1


def _out_of_reach_while_the_door_is_closed(library: SkillLibrary, name: str) -> SkillLibrary:
    """The library with a first waypoint for `name` relative to the door: 0.3 m beyond the arm's reach
    while the door is closed (its marker at y = 0.35), within it once the door has slid open (y = 0.75)."""
    by_the_door = Waypoint("waypoint", "MachineDoor", (0.0, -1.0, 0.1), (1.0, 0.0, 0.0, 0.0))
    skills = [dataclasses.replace(s, waypoints=(by_the_door, *s.waypoints)) if s.name == name else s
              for s in library.skills]
    return dataclasses.replace(library, skills=skills)


def test_a_failed_step_is_retried_once_the_world_has_changed(library) -> None:
    planner = TaskPlanner(_out_of_reach_while_the_door_is_closed(library, "reorient_p6_p0"), CONFIG)
    sim, state = _start("Pose 6")
    steps = planner.plan(state, GOAL).actions
    assert steps[0] == ("reorient_p6_p0", "Gripper", "Workpiece")
    # The door is opened after the failed step: the state differs, so the shortest plan (reorient_p6_p0
    # again, then load and close) may use the step that failed with the door closed.
    run = execute(planner, sim, steps, GOAL, perturbations=[Perturbation.parse("1:door=open")])
    assert run.success and run.failure is None and run.replans == 1
    assert [(s.skill, s.outcome) for s in run.steps] == [
        ("reorient_p6_p0", "failed"), ("reorient_p6_p0", "ok"), ("load", "ok"), ("close_door", "ok")]
    assert "unreachable" in run.steps[0].note
    # Without the change it is avoided from the same state, as before: the route through Pose 2.
    sim, state = _start("Pose 6")
    again = execute(planner, sim, steps, GOAL)
    assert again.success and [s.skill for s in again.steps][:3] == ["reorient_p6_p0", "reorient_p6_p2",
                                                                     "reorient_p2_p0"]
