"""Goals and problems: predicates or a goal scene grounded for the user; atoms no skill mentions."""

from __future__ import annotations

from pathlib import Path

import pytest

from symbolctl.errors import ConfigError, NoPlanError
from symbolctl.formats import pddl
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal, parse_atom
from symbolctl.formats.skills import load_library
from symbolctl.planning.problem import build_problem

ROOT = Path(__file__).resolve().parents[1]
CONFIG = load_config(ROOT / "configs/machine_tending.yaml")
LOADED = ("isInRelativePosition_0", "MachineJaws", "Workpiece")
CLOSED = ("isInRelativePosition_42", "WRF", "MachineDoor")


def test_atom_notations() -> None:
    assert parse_atom("isInRelativePosition_0(MachineJaws, Workpiece)") == LOADED
    assert parse_atom("(isInRelativePosition_0 MachineJaws Workpiece)") == LOADED
    with pytest.raises(ValueError, match="not an atom"):
        parse_atom("loaded")


def test_the_machine_tending_goal_file() -> None:
    assert load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG) == {LOADED, CLOSED}


def test_a_goal_scene_is_grounded_for_the_user(tmp_path: Path) -> None:
    path = tmp_path / "goal.yaml"
    path.write_text("scene:\n"
                    "  Workpiece: {position: [0.5, 0.5, 0.21], orientation: [0, 0, 0, 1]}\n"
                    "  MachineJaws: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}\n"
                    "  MachineDoor: {position: [0.35, 0.36, 0.35], orientation: [0, 0, 0, 1]}\n"
                    "relations: [[MachineJaws, Workpiece], [WRF, MachineDoor]]\n")
    assert load_goal(path, CONFIG) == {LOADED, CLOSED}


@pytest.mark.parametrize(("body", "needle"), [
    ("goal: []\n", "must be a non-empty list"),
    ("goal:\n  - isLoaded(Machine)\n", r"goal.yaml:2: goal\[0\]: unknown entity 'Machine'"),
    ("goal:\n  - loaded\n", "not an atom"),
    ("target: x\n", "a goal file has"),
    ("scene:\n  Workpiece: {position: [2, 2, 2], orientation: [0, 0, 0, 1]}\n"
     "  MachineJaws: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}\nrelations: [[MachineJaws, Workpiece]]\n",
     "not active in the goal scene"),
    ("scene:\n  Workpiece: {position: [2, 2, 2], orientation: [0, 0, 0, 1]}\nrelations: [[Workpiece, WRF]]\n",
     "is not a relation"),
])
def test_bad_goal_files(tmp_path: Path, body: str, needle: str) -> None:
    path = tmp_path / "goal.yaml"
    path.write_text(body)
    with pytest.raises(ConfigError, match=needle):
        load_goal(path, CONFIG)


def test_problem_keeps_what_skills_mention_and_refuses_goals_no_skill_reaches() -> None:
    library = load_library(ROOT / "domains/machine_tending")
    domain = library.domain()
    state = {("isInRelativeOrientation_59", "Gripper", "Workpiece"), CLOSED, ("isInRelativeOrientation_5", "X", "Y")}
    problem = build_problem(domain, CONFIG, state, {LOADED, CLOSED})
    assert ("isInRelativeOrientation_5", "X", "Y") not in problem.init  # no skill mentions it
    assert ("isAMachineJaw", "MachineJaws") in problem.init and "WRF" not in problem.objects
    pddl.check_problem(problem, domain)
    with pytest.raises(NoPlanError, match="no skill in the library can make isInRelativePosition_7 true"):
        build_problem(domain, CONFIG, state, {("isInRelativePosition_7", "MachineJaws", "Workpiece")})
