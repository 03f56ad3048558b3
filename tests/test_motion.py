"""Collision-checked motion in the simulator and in replay (`symbolctl.sim.motion`): a plan whose motion
passes through the cell fails, naming the two bodies, the step, the segment and the depth."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from symbolctl.cli import main
from symbolctl.errors import CollisionError
from symbolctl.execution.replay import observed_scene
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import write_plan
from symbolctl.formats.skills import Waypoint, load_library, save_library
from symbolctl.geometry.pose import Pose
from symbolctl.grounding.ground import ground_scene
from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan
from symbolctl.sim import Simulator
from symbolctl.sim.model import default_cell_path, default_robot_path

ROOT = Path(__file__).resolve().parents[1]
CONFIG_PATH = ROOT / "configs/machine_tending.yaml"
CONFIG = load_config(CONFIG_PATH)
GOAL = load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG)
INTO_THE_STAND = Waypoint("waypoint", "WRF", (0.4, -0.3, 0.03), (1.0, 0.0, 0.0, 0.0))  # 10 mm below its top


def test_a_move_into_a_fixture_stops_at_the_contact_and_names_both_bodies(tmp_path) -> None:
    sim = Simulator.from_cell(default_cell_path())
    start = sim.q.copy()
    with pytest.raises(CollisionError) as info:
        sim.move_through(Pose.of(INTO_THE_STAND.position, INTO_THE_STAND.orientation), "into the stand")
    details = info.value.details
    assert details["static"] == "stand" and details["moving"] in ("finger_left", "finger_right")
    assert details["depth_mm"] > 0 and 0 < details["fraction"] < 1
    assert str(info.value).startswith(f"into the stand: collision: {details['moving']} hits stand (")
    # the arm stopped at the contact (a snapshot shows it), and backs off to the scan pose
    assert sim.q.tolist() != start.tolist() and not sim.at_scan_pose()
    sim.move_to_scan_pose()
    assert sim.at_scan_pose()


def _plan_through_the_stand(tmp_path: Path, cell: Path) -> Path:
    """A plan whose first step, open_door, starts by moving the fingers 10 mm into the stand."""
    library = load_library(ROOT / "domains/machine_tending")
    skills = [dataclasses.replace(s, waypoints=(INTO_THE_STAND, *s.waypoints)) if s.name == "open_door" else s
              for s in library.skills]
    lib_dir = tmp_path / "lib"
    save_library(dataclasses.replace(library, skills=skills), lib_dir)
    planner = TaskPlanner(load_library(lib_dir), CONFIG)
    sim = Simulator.from_cell(cell)
    sim.move_to_scan_pose()
    state = ground_scene(observed_scene(sim, CONFIG), CONFIG)
    plan = tmp_path / "plan.yaml"
    write_plan(waypoint_plan(planner, planner.plan(state, GOAL), state, GOAL, observed_scene(sim, CONFIG),
                             library_path=str(lib_dir)), plan)
    return plan


def test_a_plan_through_the_cell_fails_replay_with_exit_1_naming_the_colliding_bodies(tmp_path, capsys) -> None:
    cell = default_cell_path()
    plan = _plan_through_the_stand(tmp_path, cell)
    args = ["replay", str(plan), "--config", str(CONFIG_PATH), "--cell", str(cell)]
    with pytest.raises(SystemExit) as info:
        main(args + ["--snapshots", str(tmp_path / "snaps")])
    out = capsys.readouterr().out
    assert info.value.code == 1
    line = "step 1, open_door(MachineDoor) failed: waypoint 1/8 (waypoint): collision: finger_"
    assert line in out and " hits stand (" in out and "mm deep) at " in out and "no plan avoids it" in out
    with pytest.raises(SystemExit):
        main(args + ["--json"])
    result = json.loads(capsys.readouterr().out)
    step = result["steps"][0]
    assert step["outcome"] == "failed" and step["collision"]["static"] == "stand"
    assert step["collision"]["moving"].startswith("finger_") and step["collision"]["depth_mm"] > 0
    assert result["failure"].startswith(line)


def test_an_arm_given_with_robot_is_checked_the_same_way(tmp_path, capsys) -> None:
    # The built-in arm under other names stands in for a Menagerie arm (as in test_sim).
    xml = default_robot_path().read_text()
    for old, new in (('"finger_left"', '"left_pad"'), ('"finger_right"', '"right_pad"'),
                     ('site name="tcp"', 'site name="gripper_tip"')):
        xml = xml.replace(old, new)
    robot = tmp_path / "other_arm.xml"
    robot.write_text(xml)
    cell = default_cell_path()
    plan = _plan_through_the_stand(tmp_path, cell)
    with pytest.raises(SystemExit) as info:
        main(["replay", str(plan), "--config", str(CONFIG_PATH), "--cell", str(cell), "--robot", str(robot),
              "--tcp-site", "gripper_tip", "--json"])
    result = json.loads(capsys.readouterr().out)
    assert info.value.code == 1
    assert result["steps"][0]["collision"]["static"] == "stand"
    assert result["steps"][0]["collision"]["moving"] in ("left_pad", "right_pad")
