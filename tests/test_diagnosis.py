"""No-plan diagnosis (the paper's Test 3), relaxed grounding and the breadth-first reference."""

from __future__ import annotations

import pytest
from test_pddl import (
    DOOR_CLOSED,
    DOOR_OPEN,
    ENTITIES,
    GOAL,
    LOADED,
    REORIENTATIONS,
    TEST3_MISSING,
    initial_state,
    machine_tending,
    orient,
)

from symbolctl.errors import PlanningError
from symbolctl.formats.pddl import Action, Domain
from symbolctl.planning.diagnosis import (
    diagnose,
    relations_in,
    shortest_plan_length_bfs,
    symbol_graph,
)
from symbolctl.planning.relaxed import ground_library, ground_task, unreachable_goals
from symbolctl.symbols.predicates import symbol_family

ORIENTATION = ("isInRelativeOrientation", "Gripper", "Workpiece")


def library_of_test3() -> Domain:
    return machine_tending(tuple(e for e in REORIENTATIONS if e not in TEST3_MISSING))


def without(domain: Domain, name: str) -> Domain:
    return Domain(domain.name, domain.predicates, domain.constants,
                  tuple(a for a in domain.actions if a.name != name))


def test_test3_names_the_unreachable_goal_and_the_disconnected_groups():
    diagnosis = diagnose(library_of_test3(), ENTITIES, initial_state(1), GOAL)
    assert diagnosis.unreachable == ((LOADED, "MachineJaws", "Workpiece"),)
    (graph,) = diagnosis.graphs
    assert (graph.graph.family, graph.graph.ref, graph.graph.target) == ORIENTATION
    # Poses 0, 2, 4, 5 (symbols 62, 12, 112, 7) and poses 1, 3, 6, 7, 8 (37, 87, 16, 41, 58).
    assert graph.groups == (tuple(orient(p) for p in (5, 2, 0, 4)),
                            tuple(orient(p) for p in (6, 1, 7, 8, 3)))
    assert graph.initial == orient(1) and graph.needed == (orient(0),)
    assert graph.group_of(graph.initial) == 1 and graph.group_of(orient(0)) == 0
    assert not graph.connected
    lines = diagnosis.describe()
    assert lines[0] == "unreachable goal predicates: isInRelativePosition_0(MachineJaws, Workpiece)"
    assert lines[1] == ("isInRelativeOrientation_*(Gripper, Workpiece): 9 symbols, 12 skill arcs, "
                        "2 group(s)")
    assert lines[2] == "  group 1: _7 _12 _62 _112  <- needed by the goal"
    assert lines[3] == "  group 2: _16 _37 _41 _58 _87  <- initial state"
    # Pose 1 has no outgoing skill left: the skill to teach goes from it into group 1.
    assert lines[4] == ("  no skill sequence leads from _37 to _62: teach a skill from one of _37 "
                        "to one of _7 _12 _62 _112")


def test_directed_reachability_matters_within_one_group():
    """Pose 3 -> 1 exists but 1 -> 0 does not: one drawn part, still no way to Pose 0."""
    domain = machine_tending(tuple(e for e in REORIENTATIONS if e != (1, 0)))
    graph = symbol_graph(domain, ENTITIES, initial_state(3), GOAL, *ORIENTATION)
    assert len(graph.groups) == 1 and not graph.connected
    assert orient(0) not in graph.reachable and orient(1) in graph.reachable


def test_missing_open_door_skill_points_at_the_door_relation():
    diagnosis = diagnose(without(machine_tending(), "open_door"), ENTITIES, initial_state(0), GOAL)
    assert diagnosis.unreachable == ((LOADED, "MachineJaws", "Workpiece"),)
    (graph,) = diagnosis.graphs  # the orientations are fine: only the door is reported
    assert (graph.graph.family, graph.graph.ref, graph.graph.target) == ("isInRelativePosition", "WRF",
                                                       "MachineDoor")
    assert graph.initial == DOOR_CLOSED and graph.in_goal == (DOOR_CLOSED,)
    assert graph.enabling == (DOOR_OPEN,) and graph.missing == (DOOR_OPEN,)
    assert graph.arcs == ((DOOR_OPEN, DOOR_CLOSED, "close_door(MachineDoor)"),)


def test_solvable_task_has_nothing_to_report():
    diagnosis = diagnose(machine_tending(), ENTITIES, initial_state(8), GOAL)
    assert diagnosis.unreachable == () and diagnosis.graphs == ()
    assert relations_in(ground_library(machine_tending(), ENTITIES, initial_state(8))) == [
        ("isInRelativeOrientation", "Gripper", "Workpiece"),
        ("isInRelativePosition", "WRF", "MachineDoor")]


def test_relaxed_reachable_but_unsolvable_says_so():
    diagnosis = diagnose(without(machine_tending(), "close_door"), ENTITIES, initial_state(0),
                         GOAL)
    assert diagnosis.unreachable == ()
    assert diagnosis.describe()[0].startswith("every goal predicate is reachable on its own")


def test_explicit_relation_is_always_reported():
    diagnosis = diagnose(machine_tending(), ENTITIES, initial_state(8), GOAL,
                         relations=[ORIENTATION])
    (graph,) = diagnosis.graphs
    assert graph.connected and len(graph.arcs) == 15 and len(graph.groups) == 1


def test_grounding_keeps_only_relaxed_reachable_instances():
    task = ground_task(machine_tending(), ENTITIES, initial_state(0))
    # From Pose 0 only 0 -> 1 -> 0 is reachable among the reorientations.
    assert [g.label for g in task.actions] == [
        "reorient_1_to_0(Gripper, Workpiece)", "reorient_0_to_1(Gripper, Workpiece)",
        "open_door(MachineDoor)", "close_door(MachineDoor)",
        "load(Gripper, Workpiece, MachineDoor, MachineJaws)"]
    assert (orient(2), "Gripper", "Workpiece") not in task.reachable
    assert unreachable_goals(machine_tending(), ENTITIES, initial_state(0), GOAL) == []


def test_parameters_without_preconditions_range_over_objects_and_constants():
    domain = Domain("d", {"seen": 1}, ("WRF",),
                    (Action("look", ("?n0",), frozenset(), frozenset({("seen", "?n0")}),
                            frozenset()),))
    task = ground_task(domain, ("A", "B"), frozenset())
    assert [g.args for g in task.actions] == [("A",), ("B",), ("WRF",)]
    assert task.reachable == {("seen", "A"), ("seen", "B"), ("seen", "WRF")}


def test_breadth_first_search():
    domain = machine_tending()
    assert shortest_plan_length_bfs(domain, ENTITIES, initial_state(7), GOAL) == 6
    # Already loaded with the door closed: nothing to do.
    done = initial_state(0) | GOAL
    assert shortest_plan_length_bfs(domain, ENTITIES, done, GOAL) == 0
    assert shortest_plan_length_bfs(library_of_test3(), ENTITIES, initial_state(1), GOAL) is None
    assert shortest_plan_length_bfs(without(domain, "close_door"), ENTITIES, initial_state(0),
                                    GOAL) is None
    with pytest.raises(PlanningError, match="more than 3 states"):
        shortest_plan_length_bfs(domain, ENTITIES, initial_state(8), GOAL, max_states=3)


def test_symbol_family():
    assert symbol_family("isInRelativeOrientation_16") == ("isInRelativeOrientation", 16)
    assert symbol_family("isAGripper") is None
    assert symbol_family("isAPart_2") is None  # a type named Part_2 is not a symbol of a relation
