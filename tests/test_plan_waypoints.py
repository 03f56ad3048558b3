"""The plan drives the replay: `replay` executes plan.yaml's waypoints (re-anchored to the observed pose of each
one's reference entity), so an edited waypoint is executed, never ignored; one it cannot re-anchor is refused, and
so is an expected_state the library does not give.

The committed library (what `make demo` learns: tests/test_replay.py checks it) and the machine-tending cell.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from symbolctl.cli import main
from symbolctl.execution.replay import observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import read_plan, write_plan
from symbolctl.formats.skills import load_library
from symbolctl.geometry.pose import Pose
from symbolctl.grounding.ground import ground_scene
from symbolctl.planning.waypoints import TaskPlanner, plan_waypoints, resolve_step, waypoint_plan
from symbolctl.sim import Simulator
from symbolctl.sim.model import default_cell_path

ROOT = Path(__file__).resolve().parents[1]
CONFIG_PATH = ROOT / "configs/machine_tending.yaml"
CONFIG = load_config(CONFIG_PATH)
GOAL = load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG)
LIBRARY = ROOT / "domains/machine_tending"
INSIDE_THE_HOUSING = [0.364, 0.75, 0.3]  # in the machine's front wall, beside the door (x 0.361 to 0.367)


@pytest.fixture(scope="module")
def planner() -> TaskPlanner:
    return TaskPlanner(load_library(LIBRARY), CONFIG)


def _plan_file(planner: TaskPlanner, path: Path, pose: str) -> dict[str, Any]:
    """plan.yaml from the scene observed with the workpiece on the stand in `pose`; its document."""
    sim = Simulator.from_cell(default_cell_path())
    sim.place("workpiece", Placement(pose, support="stand"))
    sim.move_to_scan_pose()
    scene = observed_scene(sim, CONFIG)
    state = ground_scene(scene, CONFIG)
    write_plan(waypoint_plan(planner, planner.plan(state, GOAL), state, GOAL, scene, library_path=str(LIBRARY)),
               path)
    return yaml.safe_load(path.read_text())


def _replay(args: list[str], capsys) -> tuple[int, str, str]:
    try:
        main(["replay", *map(str, args)])
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_waypoint_moved_into_the_machine_housing_fails_its_step(planner, tmp_path, capsys) -> None:
    path = tmp_path / "plan.yaml"
    doc = _plan_file(planner, path, "Pose 0")
    assert [s["skill"] for s in doc["steps"]] == ["open_door", "load", "close_door"]
    doc["steps"][0]["waypoints"][0]["position"] = INSIDE_THE_HOUSING
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    code, out, _ = _replay([path, "--config", CONFIG_PATH, "--json"], capsys)
    result = json.loads(out)
    assert code == 1 and not result["success"]
    first = result["steps"][0]
    assert (first["skill"], first["outcome"]) == ("open_door", "failed")
    assert first["note"].startswith("waypoint 1/7 (waypoint): ")
    assert "collision" in first["note"] or "unreachable" in first["note"]
    assert result["failure"].startswith("step 1, open_door(MachineDoor) failed: waypoint 1/7")


def test_an_edited_waypoint_is_where_the_tcp_goes(planner, tmp_path, capsys, monkeypatch) -> None:
    path = tmp_path / "plan.yaml"
    doc = _plan_file(planner, path, "Pose 0")
    waypoints = doc["steps"][0]["waypoints"]
    home = next(i for i, w in enumerate(waypoints) if w["reference"] == CONFIG.world.name)
    at_door = next(i for i, w in enumerate(waypoints) if w["reference"] == "MachineDoor")
    planned = {i: np.array(waypoints[i]["position"]) for i in (home, at_door)}
    for i in (home, at_door):
        waypoints[i]["position"][2] += 0.02  # 2 cm higher
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    executed: list[list[Pose]] = []
    execute_waypoints = Simulator.execute_waypoints

    def logged(self: Simulator, waypoints: list[dict[str, Any]]) -> None:
        executed.append([Pose.of(*w["pose"]) for w in waypoints])
        execute_waypoints(self, waypoints)

    monkeypatch.setattr(Simulator, "execute_waypoints", logged)
    code, out, _ = _replay([path, "--config", CONFIG_PATH, "--json"], capsys)
    assert code == 0 and json.loads(out)["success"]
    # The world-frame waypoint exactly where the file puts it; the door's where the edit put it relative to the
    # door as observed (the camera's 1 mm, 0.5 deg), 2 cm above where the library would have put it.
    np.testing.assert_allclose(executed[0][home].position, planned[home] + [0, 0, 0.02], atol=1e-12)
    moved = executed[0][at_door].position - planned[at_door]
    assert abs(moved[2] - 0.02) < 0.004 and np.linalg.norm(moved[:2]) < 0.004, moved


def test_plan_waypoints_are_re_anchored_to_the_observed_reference(planner, tmp_path) -> None:
    path = tmp_path / "plan.yaml"
    _plan_file(planner, path, "Pose 6")
    plan = read_plan(path)
    local = plan_waypoints(plan, CONFIG)
    expected = plan.expected_poses()
    assert local is not None and expected is not None and len(local) == len(plan.steps)
    # Through the poses the plan expected, each step gives back its own waypoints (to the file's 6 decimals) ...
    for i, (step, own, poses) in enumerate(zip(plan.actions, local, expected)):
        world, _ = resolve_step(planner.library, CONFIG, step, poses, own)
        assert [w["reference"] for w in world] == [w["reference"] for w in plan.steps[i]["waypoints"]]
        for got, written in zip(world, plan.steps[i]["waypoints"]):
            np.testing.assert_allclose(got["position"], written["position"], atol=2e-6)
    # ... and with the workpiece observed 1 cm further and turned 10 deg about the world's z (T), the waypoints
    # relative to it move with it (T * expected * expected^-1 * waypoint = T * waypoint), the world's stay.
    turn = Pose.of([0.01, 0.0, 0.0], [0.0, 0.0, np.sin(np.radians(5)), np.cos(np.radians(5))])
    seen = {**expected[0], "Workpiece": turn @ expected[0]["Workpiece"]}
    world, _ = resolve_step(planner.library, CONFIG, plan.actions[0], seen, local[0])
    written = plan.waypoints()[0]
    assert {w.reference for w in written} == {"Workpiece", CONFIG.world.name}
    for got, w in zip(world, written):
        want = (turn @ w.pose if w.reference == "Workpiece" else w.pose).canonical()
        np.testing.assert_allclose(got["position"], want.position, atol=2e-6)
        np.testing.assert_allclose(got["orientation"], want.orientation, atol=2e-6)


def test_a_plan_without_poses_replays_its_skills_waypoints(planner, tmp_path, capsys) -> None:
    # Planned from a trace without poses: no waypoints in the file, the library's through the observed poses,
    # and the cell as cell.yaml starts it (the workpiece in Pose 0 on the stand, as planned here).
    path = tmp_path / "plan.yaml"
    doc = _plan_file(planner, path, "Pose 0")
    doc["initial_poses"] = None
    for step in doc["steps"]:
        del step["waypoints"], step["expected_poses"]
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    assert read_plan(path).waypoints() is None and plan_waypoints(read_plan(path), CONFIG) is None
    code, out, _ = _replay([path, "--config", CONFIG_PATH, "--json"], capsys)
    result = json.loads(out)
    assert code == 0 and result["success"] and result["replans"] == 0
    assert [s["skill"] for s in result["steps"]] == ["open_door", "load", "close_door"]


@pytest.mark.parametrize(("edit", "message"), [
    (lambda doc: doc["steps"][0]["waypoints"][0].update(reference="Nothing"),
     "steps[0].waypoints[0].reference: 'Nothing' is not an entity of the config machine_tending"),
    (lambda doc: doc["steps"][1]["waypoints"][0].update(gripper="squeeze"),
     "steps[1].waypoints[0].gripper: must be open, close or null, got 'squeeze'"),
    (lambda doc: doc["steps"][0]["waypoints"][2].update(orientation=[0, 0, 0, 0]),
     "steps[0].waypoints[2].orientation: zero quaternion"),
    (lambda doc: doc["steps"][0].pop("waypoints"), "steps[0]: missing field 'waypoints'"),
    (lambda doc: doc.update(initial_poses=None), "steps[0].waypoints: the plan has no initial_poses"),
])
def test_a_plan_waypoint_replay_cannot_execute_is_refused_before_anything_moves(planner, tmp_path, capsys, edit,
                                                                                message) -> None:
    path = tmp_path / "plan.yaml"
    doc = _plan_file(planner, path, "Pose 0")
    edit(doc)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    code, _, err = _replay([path, "--config", CONFIG_PATH, "--record", tmp_path / "run.mcap"], capsys)
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "run.mcap").exists()


def test_a_plan_whose_expected_state_the_library_does_not_give_is_refused(planner, tmp_path, capsys) -> None:
    """The states replay checks its observations against are the library's; a plan showing others is refused, with
    the first step that differs and how, instead of replayed against states it does not show."""
    path = tmp_path / "plan.yaml"
    doc = _plan_file(planner, path, "Pose 0")
    dropped = doc["steps"][1]["expected_state"].pop(0)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    code, _, err = _replay([path, "--config", CONFIG_PATH, "--record", tmp_path / "run.mcap"], capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert (f"steps[1].expected_state: not what skill {doc['steps'][1]['skill']} gives "
            f"(missing ({' '.join(dropped)}); extra nothing): plan again") in err
    assert not (tmp_path / "run.mcap").exists()


def test_an_expected_state_that_is_not_a_list_of_atoms_is_refused_at_its_line(planner, tmp_path, capsys) -> None:
    path = tmp_path / "plan.yaml"
    doc = _plan_file(planner, path, "Pose 0")
    doc["steps"][1]["expected_state"] = [["isAGripper"], "Gripper"]
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    code, _, err = _replay([path, "--config", CONFIG_PATH], capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert f"{path}:" in err and "steps[1].expected_state: must be a list of atoms [predicate, argument, ...]" in err
