"""A drawer task (issue 21): a cabinet with a sliding drawer, a tray and one part (tests/data/drawer/).

Four demonstrations, each recorded once from its script by `sim record`'s library call: open the
drawer, close it with the part inside, put the part in, take it out. The part rests on the drawer's
floor and slides with it, so the learnt close_drawer keeps the part in the drawer. From every start
(part on the tray or in the drawer, drawer open or closed) and for both goals (put away, taken out),
the plan is as long as breadth-first search's and the kinematic replay reaches the goal; one
replay runs under `--physics`, through the command line.
"""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path

import numpy as np
import pytest

from symbolctl.commands.record import record
from symbolctl.errors import ConfigError
from symbolctl.execution.replay import Perturbation, execute, observed_scene, set_up_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import write_plan
from symbolctl.formats.script import load_script
from symbolctl.formats.skills import SkillLibrary, save_library
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.diagnosis import shortest_plan_length_bfs
from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan
from symbolctl.sim import Simulator

DATA = Path(__file__).resolve().parent / "data/drawer"
CELL = DATA / "cell.yaml"
CONFIG_PATH = DATA / "drawer.yaml"
CONFIG = load_config(CONFIG_PATH)
SKILLS = ("open_drawer", "close_drawer", "put_in", "take_out")
GOALS = {"put_away": load_goal(DATA / "goal.yaml", CONFIG),
         "taken_out": load_goal(DATA / "goal_taken_out.yaml", CONFIG)}
IN_DRAWER, ON_TRAY = ("isInRelativePosition_0", "drawer", "part"), ("isInRelativePosition_0", "tray", "part")
CLOSED, OPEN = ("isInRelativePosition_58", "world", "drawer"), ("isInRelativePosition_42", "world", "drawer")


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("drawer_demos")
    record([DATA / "scripts" / f"{s}.yaml" for s in SKILLS], out, CELL)
    return out


@pytest.fixture(scope="module")
def planner(demos: Path) -> TaskPlanner:
    lib = SkillLibrary("drawer", CONFIG.name, CONFIG.hash, (CONFIG.world.name,))
    for skill in SKILLS:
        for seg in segment(ground_log([demos / f"{skill}.mcap"], CONFIG)):
            assert add_skill(lib, learn_skill(seg, CONFIG)) == "added"
    return TaskPlanner(lib, CONFIG)


def test_the_part_stays_in_the_drawer_as_it_closes(demos: Path) -> None:
    states = [s for _, s in ground_log([demos / "close_drawer.mcap"], CONFIG).states()]
    assert IN_DRAWER in states[0] and OPEN in states[0]
    assert IN_DRAWER in states[-1] and CLOSED in states[-1] and ON_TRAY not in states[-1]
    assert all(IN_DRAWER in s for s in states)  # never out of it on the way


def test_the_learnt_skills_need_the_drawer_open_and_closing_moves_no_part(planner: TaskPlanner) -> None:
    lib = planner.library
    close = lib.skill("close_drawer").action
    assert close.add == {("isInRelativePosition_58", "world", "?n0")}
    assert close.delete == {("isInRelativePosition_42", "world", "?n0")}
    for name in ("put_in", "take_out"):
        action = lib.skill(name).action
        drawer = next(p for p in action.parameters if ("isADrawer", p) in action.precondition)
        assert ("isInRelativePosition_42", "world", drawer) in action.precondition, name


STARTS = list(itertools.product(("tray", "drawer_floor"), ("closed", "open")))


def _observed(where: str, state: str, seed: int) -> dict:
    seen = Simulator.from_cell(CELL, seed=seed)
    seen.set_articulation("drawer", state)
    seen.place("part", Placement("flat", support=where))
    seen.move_to_scan_pose()
    return observed_scene(seen, CONFIG)


@pytest.mark.parametrize("where, state, goal", [(w, s, g) for (w, s) in STARTS for g in GOALS])
def test_every_start_plans_shortest_and_replays_to_the_goal(planner, where: str, state: str, goal: str) -> None:
    scene = _observed(where, state, seed=STARTS.index((where, state)))
    start = ground_scene(scene, CONFIG)
    assert (IN_DRAWER if where == "drawer_floor" else ON_TRAY) in start
    assert (CLOSED if state == "closed" else OPEN) in start
    plan = planner.plan(start, GOALS[goal])
    problem = planner.problem(start, GOALS[goal])
    assert plan.length == shortest_plan_length_bfs(planner.domain, problem.objects, problem.init, problem.goal)
    sim = Simulator.from_cell(CELL, seed=7)
    set_up_scene(sim, CONFIG, scene)  # as `replay` arranges the cell from the plan's poses: the part in the drawer
    assert sim.resting("part") == ("flat", where) and sim.articulation_state("drawer") == state
    run = execute(planner, sim, plan.actions, GOALS[goal])
    assert run.success and run.replans == 0, run
    assert sim.resting("part") == ("flat", "drawer_floor" if goal == "put_away" else "tray")


def test_the_put_away_plan_replays_under_physics(planner) -> None:
    from symbolctl.sim.physics import PhysicsSimulator

    scene = _observed("tray", "closed", seed=11)
    start = ground_scene(scene, CONFIG)
    plan = planner.plan(start, GOALS["put_away"])
    assert [a[0] for a in plan.actions] == ["open_drawer", "put_in", "close_drawer"]
    sim = PhysicsSimulator.from_cell(CELL, seed=11)
    set_up_scene(sim, CONFIG, scene)
    run = execute(planner, sim, plan.actions, GOALS["put_away"])
    assert run.success and run.replans == 0 and [s.outcome for s in run.steps] == ["ok", "ok", "ok"], run
    # carried on the floor (its bottom on the floor's top, 12 mm up), not shoved along the table by a wall
    part, drawer = sim.boxes["part"], sim.marker_pose("drawer")
    assert part.position[2] - 0.015 == pytest.approx(drawer.position[2], abs=2e-3)
    assert np.linalg.norm(part.position[:2] - drawer.position[:2]) < 0.01


def test_replay_starts_the_cell_from_the_plans_poses_with_the_part_in_the_closed_drawer(planner, tmp_path: Path,
                                                                                         cli) -> None:
    scene = _observed("drawer_floor", "closed", seed=5)  # the cell file starts the part on the tray
    start = ground_scene(scene, CONFIG)
    result = planner.plan(start, GOALS["taken_out"])
    lib, plan = tmp_path / "lib", tmp_path / "plan.yaml"
    save_library(planner.library, lib)
    write_plan(waypoint_plan(planner, result, start, GOALS["taken_out"], scene, library_path=str(lib)), plan)
    code, out, err = cli(["replay", plan, "--config", CONFIG_PATH, "--cell", CELL, "--json"])
    run = json.loads(out)
    assert code == 0 and run["success"] and run["replans"] == 0, err
    assert [s["skill"] for s in run["steps"]] == ["open_drawer", "take_out", "close_drawer"]
    assert [s["outcome"] for s in run["steps"]] == ["ok", "ok", "ok"]
    assert list(IN_DRAWER) in run["steps"][0]["observed_state"]  # opened with the part in it


def test_what_is_in_the_drawer_slides_with_it() -> None:
    sim = Simulator.from_cell(CELL)
    sim.place("part", Placement("flat", support="drawer_floor"))  # closed: under the cabinet's top
    inside = sim.boxes["part"].relative_to(sim.marker_pose("drawer"))
    for state in ("open", "closed", 0.05):
        sim.set_articulation("drawer", state)
        now = sim.boxes["part"].relative_to(sim.marker_pose("drawer"))
        assert np.allclose(now.position, inside.position, atol=1e-12)
        assert sim.resting("part") == ("flat", "drawer_floor")
    Perturbation.parse("0:part=flat@tray").apply(sim)
    sim.set_articulation("drawer", "open")  # the part on the tray stays
    assert sim.resting("part") == ("flat", "tray")
    Perturbation.parse("0:part=flat@drawer_floor").apply(sim)
    assert sim.boxes["part"].position[0] == pytest.approx(0.42)  # centred on the open drawer's floor
    assert sim.overlaps() == []


def test_a_drawer_moved_into_a_part_is_an_error_naming_both(tmp_path: Path) -> None:
    cell = tmp_path / "cell.yaml"
    cell.write_text(CELL.read_text().replace("objects:", "frames:\n  in_front: {position: [0.35, 0.16, 0.0]}\n"
                                             "objects:", 1))
    script = tmp_path / "into.yaml"
    script.write_text("version: 1\narrange:\n  part: {pose: flat, at: in_front}\n  drawer: open\n"
                      "segments:\n  - skill: wait\n    steps: [scan_pose]\n")
    with pytest.raises(ConfigError, match=re.escape(f"{script}:2: arrange: part ends inside drawer's box drawer_")):
        record([script], tmp_path / "out.mcap", cell)
    assert not (tmp_path / "out.mcap").exists()
    with pytest.raises(ConfigError, match="no support 'drawer_lid'"):
        load_script(_write(tmp_path, "version: 1\narrange:\n  part: {pose: flat, support: drawer_lid}\nsegments:\n"
                                     "  - skill: wait\n    steps: [scan_pose]\n"), Simulator.from_cell(CELL).cell)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "script.yaml"
    path.write_text(text)
    return path


def test_a_perturbation_that_moves_the_drawer_into_a_part_is_refused_naming_both(tmp_path: Path) -> None:
    """As a placement into a taken place is: the drawer would pass through the part standing in its way."""
    cell = tmp_path / "cell.yaml"
    cell.write_text(CELL.read_text().replace("objects:", "frames:\n  in_front: {position: [0.35, 0.16, 0.0]}\n"
                                             "objects:", 1))
    sim = Simulator.from_cell(cell)
    sim.place("part", Placement("flat", at="in_front"))
    assert sim.overlaps() == []
    with pytest.raises(ConfigError, match=re.escape("--perturb 0:drawer=open: part ends inside drawer's box drawer_")
                       ) as raised:
        Perturbation.parse("0:drawer=open").apply(sim)
    assert str(raised.value).endswith(": drawer would move into it (move part first)")
