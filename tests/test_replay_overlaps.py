"""Replay notices an object a step leaves inside another: the step failed physically, whatever the camera grounds.

The stacking task with its committed library (domains/stacking/, what `make demo` learns: tests/test_stacking.py
checks it), planned from "all on pads" (stack blk2 on blk1, then blk3 on blk2), and one release waypoint of
plan.yaml moved 25 mm off blk1's centre: past the edge of its top face (20 mm), so blk2 drops onto pad_a beside
and into blk1.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from symbolctl.execution.replay import execute, observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import write_plan
from symbolctl.formats.skills import load_library
from symbolctl.grounding.ground import ground_scene
from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan
from symbolctl.sim import Simulator

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "demos/stacking"))
sys.path.insert(0, str(ROOT / "demos"))
import blocks_world  # noqa: E402
import run_demo as stacking  # noqa: E402

CONFIG = load_config(stacking.CONFIG)
GOAL = load_goal(stacking.GOAL, CONFIG)
LIBRARY = ROOT / "domains/stacking"
OFF_THE_EDGE = 0.025  # m: the release beside blk1's centre, past its top face's edge (20 mm); blk1 is 40 mm wide
INSIDE = r"blk2 ends inside blk1 \((\d+\.\d) mm deep\)"


@pytest.fixture(scope="module")
def planner() -> TaskPlanner:
    return TaskPlanner(load_library(LIBRARY), CONFIG)


def _plan_file(planner: TaskPlanner, path: Path, on: dict[str, str]) -> dict[str, Any]:
    """plan.yaml from the scene observed with the blocks arranged as `on`; its document."""
    sim = stacking.arranged(on, seed=0)
    scene = observed_scene(sim, CONFIG)
    state = ground_scene(scene, CONFIG)
    write_plan(waypoint_plan(planner, planner.plan(state, GOAL), state, GOAL, scene, library_path=str(LIBRARY)), path)
    return yaml.safe_load(path.read_text())


def _released_off_the_edge(planner: TaskPlanner, path: Path) -> Path:
    """The "all on pads" plan with its first stack's lowering and release moved OFF_THE_EDGE along x."""
    doc = _plan_file(planner, path, stacking.STARTS["all on pads"])
    assert [(s["skill"], s["arguments"]) for s in doc["steps"]] == [("stack", ["pad_b", "blk1", "blk2"]),
                                                                    ("stack", ["pad_c", "blk2", "blk3"])]
    waypoints = doc["steps"][0]["waypoints"]
    release = next(i for i, w in enumerate(waypoints) if w["kind"] == "release")
    for w in waypoints[release - 1:release + 1]:  # the lowering and the release, at the same pose
        w["position"][0] += OFF_THE_EDGE
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_a_block_released_over_the_edge_fails_its_step_and_stays_where_it_fell(planner, tmp_path, cli) -> None:
    plan = _released_off_the_edge(planner, tmp_path / "plan.yaml")
    code, out, _ = cli(["replay", plan, "--config", stacking.CONFIG, "--cell", stacking.CELL, "--json",
                        "--max-replans", "0", "--snapshots", tmp_path / "shots"])
    result = json.loads(out)
    assert code == 1 and not result["success"]  # a failed replay (docs/replay.md)
    (first,) = result["steps"]
    assert (first["skill"], first["outcome"], first["collision"]) == ("stack", "failed", None)
    assert re.fullmatch(INSIDE + r"; no replans left \(0\)", first["note"]), first["note"]
    assert 14.0 <= float(re.match(INSIDE, first["note"])[1]) <= 17.0  # 40 - 25 mm, and the camera's millimetre
    assert re.fullmatch(r"still so at the end, from step 1, stack\(pad_b, blk1, blk2\): " + INSIDE,
                        result["failure"]), result["failure"]
    # left where it fell, on pad_a beside blk1 (not put back, not hidden): the camera sees it there
    blk1, blk2 = (result["final_scene"][b]["position"] for b in ("blk1", "blk2"))
    assert blk2[0] - blk1[0] == pytest.approx(OFF_THE_EDGE, abs=0.003)
    assert blk2[2] == pytest.approx(blk1[2], abs=0.003)
    if result["snapshot_note"] is None:  # where a GL backend exists
        assert [Path(p).name for p in result["snapshots"]] == ["00_start.png", "01_stack_overlap.png", "01_stack.png"]


def test_no_replan_avoids_a_block_left_inside_another_and_the_failure_says_so(planner, tmp_path, cli) -> None:
    # The replans take blk2 (or blk1) out of the other: lifted from 16 mm inside, it collides, and nothing else
    # builds the tower. The run stops and names both: what failed in the end, and the overlap still there.
    plan = _released_off_the_edge(planner, tmp_path / "plan.yaml")
    code, out, _ = cli(["replay", plan, "--config", stacking.CONFIG, "--cell", stacking.CELL, "--json"])
    result = json.loads(out)
    assert code == 1 and not result["success"]
    assert re.fullmatch(INSIDE, result["steps"][0]["note"])
    tried = result["steps"][1:]
    assert tried and all(s["outcome"] == "failed" and s["collision"] is not None for s in tried)
    assert result["failure"].startswith("step 2, stack(pad_a, blk1, blk2) failed: waypoint ")
    assert re.search(r"; no plan avoids (it|them); still so at the end, from step 1, stack\(pad_b, blk1, blk2\): "
                     + INSIDE + "$", result["failure"]), result["failure"]


class _Sinking(Simulator):
    """The stacking cell where blk3 ends 12 mm inside blk2 after every move of the arm (a stand-in for a world the
    geometry of the demo cannot make: the grounded state is the goal, yet the blocks are inside one another)."""

    moved = False

    def execute_waypoints(self, waypoints: Any) -> None:
        super().execute_waypoints(waypoints)
        self.moved = True

    def overlaps(self) -> list[tuple[str, str, float]]:
        return super().overlaps() + ([("blk2", "blk3", 0.012)] if self.moved else [])


def test_the_goal_observed_with_a_block_inside_another_is_not_reached(planner) -> None:
    on = stacking.STARTS["half built"]
    sim = _Sinking.from_cell(stacking.CELL, seed=0)
    for block in on:  # as stacking.arranged does
        sim.remove(block)
    for block, under in blocks_world.bottom_up(blocks_world.arrangement(on)):
        sim.place(block, Placement("flat", support=under))
    sim.move_to_scan_pose()
    state = ground_scene(observed_scene(sim, CONFIG), CONFIG)
    run = execute(planner, sim, planner.plan(state, GOAL).actions, GOAL)
    (step,) = run.steps
    assert (step.skill, step.arguments, step.outcome) == ("stack", ["pad_a", "blk2", "blk3"], "failed")
    assert step.note == "blk3 ends inside blk2 (12.0 mm deep)"  # the step's object named first
    assert GOAL <= frozenset(tuple(a) for a in run.final_state) and not run.success
    assert run.failure == ("still so at the end, from step 1, stack(pad_a, blk2, blk3): blk3 ends inside blk2 "
                           "(12.0 mm deep); the goal is observed, not reached")
