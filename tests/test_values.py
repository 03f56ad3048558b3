"""The one value checker (`symbolctl.values`): every YAML format names an unknown key and checks a quaternion
with the same rule and the same words, at the file and line of the value."""

from __future__ import annotations

import functools
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from symbolctl.errors import ConfigError
from symbolctl.formats.cell import Cell
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.formats.config import Config, load_config
from symbolctl.formats.examples import load_examples
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import read_plan
from symbolctl.formats.scene import load_scene
from symbolctl.formats.script import load_script
from symbolctl.formats.skills import load_library
from symbolctl.values import QUATERNION_TOLERANCE

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs/machine_tending.yaml"
CELL = ROOT / "symbolctl/sim/assets/cell.yaml"
LIBRARY = ROOT / "domains/machine_tending"
SCENE = {
    "Gripper": {"position": [0.4, -0.3, 0.45], "orientation": [1.0, 0.0, 0.0, 0.0]},
    "Workpiece": {"position": [0.4, -0.3, 0.055], "orientation": [0.424832, -0.8562, -0.058823, 0.288061]},
    "MachineDoor": {"position": [0.35, 0.7, 0.35], "orientation": [0.0, 0.0, 0.0, 1.0]},
    "MachineJaws": {"position": [0.0, 0.6, 0.3], "orientation": [0.0, 0.0, 0.0, 1.0]},
}
SCRIPT = ("version: 1\nsegments:\n  - skill: look\n    steps:\n"
          "      - move: {frame: world, position: [0.4, -0.3, 0.45], orientation: ORIENTATION}\n      - scan_pose\n")
PLAN = ("format: symbolctl-plan\nversion: 1\nconfig: {name: machine_tending, hash: '0'}\ngoal: []\nsteps: []\n")


@functools.cache
def config() -> Config:
    return load_config(CONFIG)


@functools.cache
def cell() -> Cell:
    return load_cell(CELL)


def dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def edited_library(tmp_path: Path, old: str, new: str) -> Path:
    """A copy of the machine-tending library whose skills.yaml has its first `old` replaced by `new`."""
    library = tmp_path / "lib"
    shutil.copytree(LIBRARY, library)
    skills = library / "skills.yaml"
    text = skills.read_text()
    assert old in text
    skills.write_text(text.replace(old, new, 1))
    return library


def with_colour(data: dict[str, Any], *keys: Any) -> dict[str, Any]:
    """`data` with `colour: red` added to the mapping at `keys` (the last key of its mapping)."""
    target = data
    for key in keys:
        target = target[key]
    target["colour"] = "red"
    return data


def unknown_key_cases(tmp_path: Path) -> dict[str, tuple[Path, Callable[[Path], Any], str, str]]:
    """Per format: the file with an unknown key `colour`, its reader, where the key is, and the keys allowed."""
    def file(name: str, text: str) -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    config_data = yaml.safe_load(CONFIG.read_text())
    goal_data = yaml.safe_load((ROOT / "configs/machine_tending.goal.yaml").read_text())
    examples_data = yaml.safe_load((ROOT / "configs/machine_tending.examples.yaml").read_text())
    cell_data = yaml.safe_load(CELL.read_text())
    library = edited_library(tmp_path, "  - kind: waypoint\n", "  - colour: red\n    kind: waypoint\n")
    return {
        "config": (file("config.yaml", dump(with_colour(config_data))), load_config, "colour",
                   "entities, learning, name, orientation_partition, relations, version"),
        "goal": (file("goal.yaml", dump(with_colour(goal_data))), lambda p: load_goal(p, config()), "colour", "goal"),
        "examples": (file("examples.yaml", dump(with_colour(examples_data, "examples", 0))),
                     lambda p: load_examples(p, config()), "examples[0].colour", "label, name, relation, scene"),
        "scene": (file("scene.yaml", dump(with_colour(dict(SCENE), "Gripper"))), lambda p: load_scene(p, config()),
                  "Gripper.colour", "orientation, position"),
        "cell": (file("cell.yaml", dump(with_colour(cell_data, "arm"))), load_cell, "arm.colour",
                 "robot, scan_pose, tcp_site"),
        "script": (file("script.yaml", "colour: red\n" + SCRIPT.replace("ORIENTATION", "[1, 0, 0, 0]")),
                   lambda p: load_script(p, cell()), "colour", "arrange, dwell_s, seed, segments, version"),
        "skill library": (library / "skills.yaml", lambda p: load_library(p.parent), "skills[0].waypoints[0].colour",
                          "gripper, kind, orientation, position, reference"),
        "plan": (file("plan.yaml", PLAN + "colour: red\n"), read_plan, "colour",
                 "actions, config, format, goal, initial_poses, initial_state, library, planner, steps, version"),
    }


@pytest.mark.parametrize("name", ["config", "goal", "examples", "scene", "cell", "script", "skill library", "plan"])
def test_every_format_names_an_unknown_key_in_the_same_words_at_its_line(tmp_path: Path, name: str) -> None:
    path, read, where, allowed = unknown_key_cases(tmp_path)[name]
    line = next(i for i, text in enumerate(path.read_text().splitlines(), start=1) if "colour" in text)
    with pytest.raises(ConfigError) as info:
        read(path)
    assert str(info.value) == f"{path}:{line}: {where}: unknown key 'colour'; allowed: {allowed}"


def quaternion_cases(tmp_path: Path, q: list[float]) -> dict[str, tuple[Path, Callable[[], Any], str]]:
    """Per format: a file whose one quaternion is `q`, a call reading it, and where the quaternion is."""
    scene = tmp_path / "scene.yaml"
    scene.write_text(dump({**SCENE, "Gripper": {"position": [0.4, -0.3, 0.45], "orientation": q}}))
    cell_data = yaml.safe_load(CELL.read_text())
    cell_data["arm"]["scan_pose"]["orientation"] = q
    cell_path = tmp_path / "cell.yaml"
    cell_path.write_text(dump(cell_data))
    script = tmp_path / "script.yaml"
    flow = yaml.safe_dump(q, default_flow_style=True).strip()  # `.nan` as YAML writes it
    script.write_text(SCRIPT.replace("ORIENTATION", flow))
    first = "    orientation: [0.021702, -0.300345, 0.919238, 0.253621]\n"
    library = edited_library(tmp_path, first, f"    orientation: {flow}\n")
    return {
        "scene": (scene, lambda: load_scene(scene, config()), "Gripper.orientation"),
        "cell": (cell_path, lambda: load_cell(cell_path), "arm.scan_pose.orientation"),
        "script": (script, lambda: load_script(script, cell()), "segments[0].steps[0].move.orientation"),
        "skill library": (library / "skills.yaml", lambda: load_library(library),
                          "skills[0].waypoints[0].orientation"),
    }


@pytest.mark.parametrize("name", ["scene", "cell", "script", "skill library"])
@pytest.mark.parametrize("q, problem", [
    ([0.0, 0.0, 0.0, 1.01], "quaternion (x y z w) has norm 1.0100, expected 1 (within 0.001)"),
    ([0.0, 0.0, 0.0, 0.0], "zero quaternion: not a rotation"),
    ([0.0, 0.0, 0.0, float("nan")], "expected a quaternion [x, y, z, w], each finite"),
])
def test_every_format_checks_a_quaternion_by_the_same_rule(tmp_path: Path, name: str, q: list[float],
                                                           problem: str) -> None:
    path, read, where = quaternion_cases(tmp_path, q)[name]
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(path))}:\d+: {re.escape(where)}: {re.escape(problem)}"):
        read()


def test_a_quaternion_within_the_tolerance_is_read_and_a_scene_normalises_it(tmp_path: Path) -> None:
    q = [0.0, 0.0, 0.0, 1 + QUATERNION_TOLERANCE / 2]
    for name, (_, read, _) in quaternion_cases(tmp_path, q).items():
        assert read() is not None, name
    scene = load_scene(tmp_path / "scene.yaml", config())
    assert np.array_equal(scene["Gripper"].orientation, [0.0, 0.0, 0.0, 1.0])
