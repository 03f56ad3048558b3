"""Machine tending without its support relation: `load` naming the door learns "the door is open".

The shipped config relates the door to the workpiece (Door → Workpiece, 0.3 m) only so that the door
becomes a parameter of `load`, and with it the held atom "the door is open" a precondition. A
demonstration that names the door as an argument does the same without that relation: the load
demonstration is recorded from its script with `arguments: [MachineDoor]` (a `start load MachineDoor`
event), grounded with the config minus that relation, and learnt. The shipped config and library stay
as they are (see the README, learn-skill).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from symbolctl.commands.record import record
from symbolctl.execution.replay import observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.skills import SkillLibrary, load_library
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.waypoints import TaskPlanner
from symbolctl.sim import Simulator
from symbolctl.sim.model import default_cell_path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "demos/machine_tending"))
import skill_lists  # noqa: E402

SUPPORT = "  - {reference: MachineDoor, target: Workpiece, threshold: 0.3, position_bins: 1, orientation_bins: 1}\n"
DOOR_OPEN = ("isInRelativePosition_46", "WRF", "?n0")
SHIPPED = load_config(ROOT / "configs/machine_tending.yaml")


@pytest.fixture(scope="module")
def bare_config(tmp_path_factory):
    text = (ROOT / "configs/machine_tending.yaml").read_text()
    assert SUPPORT in text
    path = tmp_path_factory.mktemp("bare") / "machine_tending.yaml"
    path.write_text(text.replace(SUPPORT, ""))
    return load_config(path)


@pytest.fixture(scope="module")
def load_demos(tmp_path_factory) -> dict[str, Path]:
    """The load demonstration recorded as shipped and with the door named (`arguments: [MachineDoor]`)."""
    out = tmp_path_factory.mktemp("load")
    script = Path(skill_lists.script("load"))
    named = out / "scripts" / "load_named.yaml"
    named.parent.mkdir()
    named.write_text(script.read_text().replace("  - skill: load\n", "  - skill: load\n    arguments: [MachineDoor]\n"))
    record([script, named], out, default_cell_path())
    return {"plain": out / "load.mcap", "named": out / "load_named.mcap"}


def learnt_load(path: Path, config):
    (seg,) = segment(ground_log([path], config))
    return learn_skill(seg, config)


def test_load_naming_the_door_requires_it_open_without_the_support_relation(load_demos, bare_config) -> None:
    named = learnt_load(load_demos["named"], bare_config)
    (start,) = [e for e in ground_log([load_demos["named"]], bare_config).events() if e.kind == "start"]
    assert start.argument == "load MachineDoor"
    assert named.name == "load"
    assert named.demonstrated_with == ("MachineDoor", "Gripper", "Workpiece", "MachineJaws")
    assert DOOR_OPEN in named.action.precondition
    # Without the name the door is no parameter, and nothing says it must be open.
    plain = learnt_load(load_demos["plain"], bare_config)
    assert plain.demonstrated_with == ("Gripper", "Workpiece", "MachineJaws")
    assert not any(a[1:] == ("WRF", "?n0") for a in plain.action.precondition)
    # The named model is the shipped one, less the support atom it no longer has.
    shipped = load_library(ROOT / "domains/machine_tending").skill("load").action
    rename = {"?n0": "?n1", "?n1": "?n2", "?n2": "?n0", "?n3": "?n3"}  # shipped order → named order

    def renamed(atoms):
        return {(a[0], *(rename.get(x, x) for x in a[1:])) for a in atoms}

    support = ("isInRelativePosition_0", "?n0", "?n2")
    assert named.action.precondition == renamed(shipped.precondition)
    assert named.action.add == renamed(shipped.add) - {support}
    assert named.action.delete == renamed(shipped.delete)
    assert {f.place for f in named.action.free_places} == {("isInRelativePosition_0", "?n3", "?x")}


def test_the_task_keeps_its_shortest_plans_with_the_door_named_and_not_without(load_demos, bare_config) -> None:
    """From each of the 9 stable poses: the same plan lengths as the shipped library; without the name,
    the workpiece is loaded through the closed door (the plan is 2 steps shorter)."""
    shipped = load_library(ROOT / "domains/machine_tending")
    others = [s for s in shipped.skills if s.name != "load"]
    assert not any(("isInRelativePosition_0", "MachineDoor", "Workpiece") in s.action.precondition for s in others)

    def planner(load) -> TaskPlanner:
        lib = SkillLibrary("machine_tending", bare_config.name, bare_config.hash, ("WRF",), [*others, load])
        return TaskPlanner(lib, bare_config)

    named = planner(learnt_load(load_demos["named"], bare_config))
    plain = planner(learnt_load(load_demos["plain"], bare_config))
    reference = TaskPlanner(shipped, SHIPPED)
    goal, shipped_goal = (load_goal(ROOT / "configs/machine_tending.goal.yaml", c) for c in (bare_config, SHIPPED))
    for i in range(9):
        sim = Simulator.from_cell(default_cell_path(), seed=0)
        sim.place("workpiece", Placement(f"Pose {i}", support="stand"))
        sim.move_to_scan_pose()
        expected = reference.plan(ground_scene(observed_scene(sim, SHIPPED), SHIPPED), shipped_goal)
        state = ground_scene(observed_scene(sim, bare_config), bare_config)
        got = named.plan(state, goal)
        assert got.length == expected.length and got.optimal, (i, got.actions, expected.actions)
        assert [a[0] for a in got.actions] == [a[0] for a in expected.actions], i
        assert plain.plan(state, goal).length == expected.length - 2, i  # no open_door, no close_door
    for p in (named, plain, reference):
        p.planner.close()
