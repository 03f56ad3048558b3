"""The command line over the pipeline: ground, plan (and its no-plan exit), bad input leaves no file."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

from symbolctl.execution.replay import observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.sim import Simulator
from symbolctl.sim.model import default_cell_path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs/machine_tending.yaml"
GOAL = ROOT / "configs/machine_tending.goal.yaml"
LIBRARY = ROOT / "domains/machine_tending"
sys.path.insert(0, str(ROOT / "tests"))
from fixtures_mcap import write_cell_log  # noqa: E402


@pytest.fixture(scope="module")
def scene_pose_1(tmp_path_factory) -> Path:
    sim = Simulator.from_cell(default_cell_path())
    sim.place("workpiece", Placement("Pose 1", support="stand"))
    sim.move_to_scan_pose()
    config = load_config(CONFIG)
    path = tmp_path_factory.mktemp("scene") / "pose_1.yaml"
    lines = [f"{name}: {{position: {[float(v) for v in p]}, orientation: {[float(v) for v in q]}}}"
             for name, (p, q) in observed_scene(sim, config).items() if name != "WRF"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_plan_writes_plan_and_problem(tmp_path, scene_pose_1, cli) -> None:
    code, out, err = cli(["plan", scene_pose_1, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "plan.yaml",
                          "--json", "--validate"])
    assert code == 0, err
    summary = json.loads(out)
    assert summary["plan_length"] == 5 and summary["optimal"] and summary["validation"]["valid"]
    assert summary["actions"][:2] == ["(reorient_p1_p3 gripper workpiece)", "(reorient_p3_p0 gripper workpiece)"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.problem.pddl", "plan.yaml"]
    assert summary["problem"] == str(tmp_path / "plan.problem.pddl")
    first = (tmp_path / "plan.yaml").read_bytes()
    cli(["plan", scene_pose_1, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "plan.yaml", "--json"])
    assert (tmp_path / "plan.yaml").read_bytes() == first  # deterministic


def test_plan_validate_exits_1_on_an_invalid_plan_and_0_on_a_valid_one(tmp_path, scene_pose_1, cli,
                                                                       monkeypatch) -> None:
    import dataclasses

    from symbolctl.planning.fast_downward import Planner

    args = ["plan", scene_pose_1, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "plan.yaml", "--validate"]
    code, out, err = cli(args)
    assert code == 0, err
    assert "validated by unified-planning" in out and "INVALID" not in out
    plan_problem = Planner.plan_problem

    def without_its_first_step(self, problem):
        # The second step needs the pose the first one makes: the plan is not applicable.
        result = plan_problem(self, problem)
        return dataclasses.replace(result, actions=result.actions[1:])

    monkeypatch.setattr(Planner, "plan_problem", without_its_first_step)
    code, out, err = cli(args)
    assert code == 1, err
    assert "INVALID" in out and "validated by" not in out
    code, out, _ = cli([*args, "--json"])
    assert code == 1 and json.loads(out)["validation"]["valid"] is False


def test_direct_translator_and_unified_planning_engine_agree(tmp_path, scene_pose_1, cli) -> None:
    lengths = []
    for extra in (["--translator", "direct"], ["--engine", "up:fast-downward-opt"]):
        code, out, err = cli(["plan", scene_pose_1, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG,
                              "-o", tmp_path / "plan.yaml", "--json", *extra])
        assert code == 0, err
        lengths.append(json.loads(out)["plan_length"])
    assert lengths == [5, 5]


def test_no_plan_exits_3_with_a_diagnosis_and_writes_nothing(tmp_path, scene_pose_1, cli) -> None:
    lib = tmp_path / "lib"
    shutil.copytree(LIBRARY, lib)
    text = (lib / "skills.yaml").read_text()
    # Drop the bridges out of Pose 1's part of the graph (the paper's Test 3), by relearning without them.
    from symbolctl.formats.skills import load_library, save_library

    library = load_library(lib)
    library.skills = [s for s in library.skills if s.name not in ("reorient_p1_p3", "reorient_p8_p2")]
    save_library(library, lib)
    assert (lib / "skills.yaml").read_text() != text
    out_dir = tmp_path / "out"
    code, out, err = cli(["plan", scene_pose_1, "-l", lib, "-g", GOAL, "-c", CONFIG, "-o", out_dir / "plan.yaml"])
    assert code == 3
    assert "no plan" in err and "isInRelativePosition_0(MachineJaws, Workpiece)" in err
    assert "teach a skill from one of _77 _78" in err
    assert not out_dir.exists()


def test_plan_errors_are_one_line(tmp_path, scene_pose_1, cli) -> None:
    bad_goal = tmp_path / "goal.yaml"
    bad_goal.write_text("goal:\n  - isLoaded(Machine)\n")
    code, _, err = cli(["plan", scene_pose_1, "-l", LIBRARY, "-g", bad_goal, "-c", CONFIG, "-o",
                        tmp_path / "plan.yaml"])
    assert code == 2 and err.count("\n") == 1 and "goal.yaml:2" in err and "unknown entity 'Machine'" in err
    code, _, err = cli(["plan", scene_pose_1, "-l", tmp_path / "nowhere", "-g", GOAL, "-c", CONFIG])
    assert code == 2 and "skills.yaml: no such file" in err
    assert not (tmp_path / "plan.yaml").exists()


def test_planner_time_limit_is_a_clear_error(tmp_path, scene_pose_1, cli) -> None:
    code, _, err = cli(["plan", scene_pose_1, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "plan.yaml",
                        "--search-time-limit", "0.000001"])
    assert code == 2 and "out of time" in err and err.count("\n") == 1
    assert not (tmp_path / "plan.yaml").exists()


def test_ground_cli_log_to_trace_and_mcap(tmp_path, cli) -> None:
    from fixtures_mcap import CELL_CONFIG

    config = tmp_path / "cell.yaml"
    config.write_text(CELL_CONFIG)
    log = write_cell_log(tmp_path / "cell.mcap")
    code, out, err = cli(["ground", log, "-c", config, "-o", tmp_path / "cell.jsonl", "--json"])
    assert code == 0, err
    summary = json.loads(out)
    assert summary["events"] == 4 and summary["state_changes"] > 0
    assert (tmp_path / "cell.jsonl").read_text().startswith('{"format":"symbolctl-trace"')
    code, out, err = cli(["ground", log, "-c", config, "--format", "mcap", "-o", tmp_path / "cell.symbols.mcap"])
    assert code == 0 and (tmp_path / "cell.symbols.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"


def test_ground_cli_truncated_log_fails_cleanly_or_recovers(tmp_path, cli) -> None:
    from fixtures_mcap import CELL_CONFIG

    config = tmp_path / "cell.yaml"
    config.write_text(CELL_CONFIG)
    log = write_cell_log(tmp_path / "cell.mcap", chunk_size=4096)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(log.read_bytes()[: log.stat().st_size // 2])
    code, _, err = cli(["ground", cut, "-c", config, "-o", tmp_path / "cut.jsonl"])
    assert code == 2 and err.count("\n") == 1 and "cut.mcap" in err and "Traceback" not in err
    assert not (tmp_path / "cut.jsonl").exists()
    code, _, err = cli(["ground", cut, "-c", config, "-o", tmp_path / "cut.jsonl", "--recover"])
    assert code == 0 and (tmp_path / "cut.jsonl").exists()


def test_ground_cli_scene_prints_state_with_types(tmp_path, scene_pose_1, cli) -> None:
    code, out, _ = cli(["ground", scene_pose_1, "-c", CONFIG])
    assert code == 0
    lines = out.splitlines()
    assert {"isAGripper(Gripper)", "isAMachineDoor(MachineDoor)", "isAMachineJaw(MachineJaws)",
            "isAWorkpiece(Workpiece)", "isInRelativeOrientation_77(Gripper,Workpiece)",
            "isInRelativePosition_42(WRF,MachineDoor)"} == set(lines)
    assert lines == sorted(lines)
