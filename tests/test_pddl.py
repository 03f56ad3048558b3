"""The PDDL data model and writer: Fig. 8 layout, round trips, both readers, name checks.

Also the hand-written machine-tending library (DESIGN.md, "The machine-tending case") that the
planner and diagnosis tests import.
"""

from __future__ import annotations

import io

import pytest
from pddl_parser import parse_domain, parse_problem

from symbolctl.errors import ConfigError
from symbolctl.formats.pddl import (
    Action,
    Domain,
    Problem,
    domain_pddl,
    ground_action,
    problem_pddl,
)

# --- the machine-tending library ---------------------------------------------------------------

ENTITIES = ("Gripper", "Workpiece", "MachineDoor", "MachineJaws")
TYPES = {"Gripper": "Gripper", "Workpiece": "Workpiece", "MachineDoor": "MachineDoor",
         "MachineJaws": "MachineJaw"}
# Stable pose -> orientation symbol of (Gripper, Workpiece); Pose 0 is the only loadable one.
POSE_SYMBOL = {0: 62, 1: 37, 2: 12, 3: 87, 4: 112, 5: 7, 6: 16, 7: 41, 8: 58}
# Reorientation skills (from pose, to pose): a graph like Fig. 7, not fully connected.
REORIENTATIONS = ((1, 0), (0, 1), (2, 0), (3, 1), (4, 3), (5, 4), (6, 1), (7, 6), (8, 7),
                  (2, 5), (5, 2), (3, 8), (8, 3), (6, 7), (4, 0))
# Shortest number of reorientations from each pose to Pose 0 in that graph.
DISTANCE_TO_POSE_0 = {0: 0, 1: 1, 2: 1, 3: 2, 4: 1, 5: 2, 6: 2, 7: 3, 8: 3}
# The paper's Test 3: without these, poses 1, 3, 6, 7, 8 cannot reach Pose 0.
TEST3_MISSING = ((1, 0), (0, 1), (4, 3))
DOOR_CLOSED, DOOR_OPEN = "isInRelativePosition_43", "isInRelativePosition_41"
LOADED = "isInRelativePosition_0"


def orient(pose: int) -> str:
    return f"isInRelativeOrientation_{POSE_SYMBOL[pose]}"


def machine_tending(reorientations=REORIENTATIONS) -> Domain:
    """Reorientations between stable poses, open door, close door, load."""
    g, w, d, j = "?n0", "?n1", "?n2", "?n3"
    actions = []
    for a, b in reorientations:
        actions.append(Action(
            f"reorient_{a}_to_{b}", (g, w),
            frozenset({("isAGripper", g), ("isAWorkpiece", w), (orient(a), g, w)}),
            frozenset({(orient(b), g, w)}), frozenset({(orient(a), g, w)})))
    actions.append(Action("open_door", ("?n0",),
                          frozenset({("isAMachineDoor", "?n0"), (DOOR_CLOSED, "WRF", "?n0")}),
                          frozenset({(DOOR_OPEN, "WRF", "?n0")}),
                          frozenset({(DOOR_CLOSED, "WRF", "?n0")})))
    actions.append(Action("close_door", ("?n0",),
                          frozenset({("isAMachineDoor", "?n0"), (DOOR_OPEN, "WRF", "?n0")}),
                          frozenset({(DOOR_CLOSED, "WRF", "?n0")}),
                          frozenset({(DOOR_OPEN, "WRF", "?n0")})))
    actions.append(Action(
        "load", (g, w, d, j),
        frozenset({("isAGripper", g), ("isAWorkpiece", w), ("isAMachineDoor", d),
                   ("isAMachineJaw", j), (orient(0), g, w), (DOOR_OPEN, "WRF", d)}),
        frozenset({(LOADED, j, w), (LOADED, d, w)}), frozenset({(orient(0), g, w)})))
    predicates = {f"isA{t}": 1 for t in TYPES.values()}
    predicates.update({orient(p): 2 for p in POSE_SYMBOL})
    predicates.update({DOOR_CLOSED: 2, DOOR_OPEN: 2, LOADED: 2})
    return Domain("machine-tending", predicates, ("WRF",), tuple(actions))


def initial_state(pose: int, door_open: bool = False) -> frozenset:
    atoms = {(f"isA{TYPES[e]}", e) for e in ENTITIES}
    atoms.add((orient(pose), "Gripper", "Workpiece"))
    atoms.add((DOOR_OPEN if door_open else DOOR_CLOSED, "WRF", "MachineDoor"))
    return frozenset(atoms)


GOAL = frozenset({(LOADED, "MachineJaws", "Workpiece"), (DOOR_CLOSED, "WRF", "MachineDoor")})


def machine_problem(pose: int) -> Problem:
    return Problem(f"from-pose-{pose}", "machine-tending", ENTITIES, initial_state(pose), GOAL)


# --- Fig. 8 ------------------------------------------------------------------------------------

FIG8 = """\
(:action s_25
:parameters ( ?n0 ?n1 )
:precondition (and
(isAGripper ?n0)
(isAWorkpiece ?n1)
(isInRelativeOrientation_16 ?n0 ?n1)
)
:effect (and
(isInRelativeOrientation_37 ?n0 ?n1)
(not (isInRelativeOrientation_16 ?n0 ?n1))
)
)"""


def fig8_domain() -> Domain:
    action = Action("s_25", ("?n0", "?n1"),
                    frozenset({("isInRelativeOrientation_16", "?n0", "?n1"),
                               ("isAWorkpiece", "?n1"), ("isAGripper", "?n0")}),
                    frozenset({("isInRelativeOrientation_37", "?n0", "?n1")}),
                    frozenset({("isInRelativeOrientation_16", "?n0", "?n1")}))
    return Domain("fig8", {"isAGripper": 1, "isAWorkpiece": 1, "isInRelativeOrientation_16": 2,
                           "isInRelativeOrientation_37": 2}, ("WRF",), (action,))


def test_fig8_action_renders_as_in_the_paper():
    text = domain_pddl(fig8_domain())
    assert FIG8 in text
    assert text.startswith("(define (domain fig8)\n(:requirements :strips)\n(:constants WRF)\n")


def test_predicates_sorted_numerically_and_output_deterministic():
    domain = machine_tending()
    shuffled = Domain(domain.name, dict(reversed(list(domain.predicates.items()))),
                      domain.constants, domain.actions)
    assert domain_pddl(domain) == domain_pddl(shuffled)
    text = domain_pddl(domain)
    # _7 before _12 before _112: numeric, not lexicographic, order.
    assert text.index("isInRelativeOrientation_7 ") < text.index("isInRelativeOrientation_12 ") \
        < text.index("isInRelativeOrientation_112 ")


def test_round_trip_is_identical():
    for domain in (machine_tending(), fig8_domain()):
        text = domain_pddl(domain)
        parsed = parse_domain(text)
        assert parsed == domain
        assert domain_pddl(parsed) == text
    problem = machine_problem(3)
    text = problem_pddl(problem, machine_tending())
    parsed = parse_problem(text, domain=machine_tending())
    assert parsed == problem
    assert problem_pddl(parsed) == text


def test_fast_downward_translator_accepts_domain_and_problem():
    from fast_downward.translate import normalize, options
    from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions

    options.set_options(["domain.pddl", "problem.pddl"])
    for pose in (0, 7):
        domain = lisp_parser.parse_nested_list(io.StringIO(domain_pddl(machine_tending())))
        problem = lisp_parser.parse_nested_list(io.StringIO(problem_pddl(machine_problem(pose))))
        task = parsing_functions.parse_task(domain, problem)
        normalize.normalize(task)
        assert {a.name for a in task.actions} >= {"load", "open_door", "reorient_7_to_6"}
        assert len(task.objects) == 5  # the four entities and the WRF constant


def test_unified_planning_reader_accepts_domain_and_problem():
    from unified_planning.io import PDDLReader

    for domain, problem in ((machine_tending(), machine_problem(5)),
                            (fig8_domain(), Problem("p", "fig8", ("Gripper", "Workpiece"),
                                                    frozenset({("isAGripper", "Gripper")}),
                                                    frozenset()))):
        up_problem = PDDLReader().parse_problem_string(domain_pddl(domain), problem_pddl(problem))
        assert len(up_problem.actions) == len(domain.actions)
        # unified-planning lower-cases every name (PDDL is case-insensitive).
        assert {o.name for o in up_problem.all_objects} == \
            {o.lower() for o in problem.objects} | {"wrf"}


def test_ground_action_substitutes_parameters_and_keeps_constants():
    open_door = machine_tending().action("OPEN_DOOR")  # PDDL names are case-insensitive
    pre, add, delete = ground_action(open_door, ("MachineDoor",))
    assert pre == {("isAMachineDoor", "MachineDoor"), (DOOR_CLOSED, "WRF", "MachineDoor")}
    assert add == {(DOOR_OPEN, "WRF", "MachineDoor")}
    assert delete == {(DOOR_CLOSED, "WRF", "MachineDoor")}
    with pytest.raises(ConfigError, match="takes 1 arguments"):
        ground_action(open_door, ("A", "B"))


def test_names_differing_only_in_case_are_refused():
    problem = Problem("p", "machine-tending", ("Gripper", "gripper"), frozenset(), frozenset())
    with pytest.raises(ConfigError, match="differ only in case"):
        problem_pddl(problem)
    problem = Problem("p", "machine-tending", ("wrf",), frozenset(), frozenset())
    with pytest.raises(ConfigError, match="'WRF' and 'wrf' differ only in case"):
        problem_pddl(problem, machine_tending())
    domain = Domain("d", {"isAGripper": 1, "isagripper": 1}, (), ())
    with pytest.raises(ConfigError, match="predicates 'isAGripper' and 'isagripper'"):
        domain_pddl(domain)


@pytest.mark.parametrize("change, message", [
    (lambda d: Domain(d.name, {**d.predicates, "bad name": 1}, d.constants, d.actions),
     "not a PDDL name"),
    (lambda d: Domain(d.name, {**d.predicates, "and": 1}, d.constants, d.actions),
     "PDDL keyword"),
    (lambda d: Domain(d.name, {k: v for k, v in d.predicates.items() if k != DOOR_OPEN},
                      d.constants, d.actions), "undeclared predicate"),
    (lambda d: Domain(d.name, {**d.predicates, DOOR_OPEN: 1}, d.constants, d.actions),
     "takes 1 arguments"),
    (lambda d: Domain(d.name, d.predicates, (), d.actions), "unknown argument 'WRF'"),
    (lambda d: Domain(d.name, d.predicates, d.constants, d.actions + d.actions[:1]),
     "declared twice"),
])
def test_invalid_domains_are_refused(change, message):
    with pytest.raises(ConfigError, match=message):
        domain_pddl(change(machine_tending()))


def test_problem_atoms_are_checked_against_the_domain():
    bad = Problem("p", "machine-tending", ENTITIES,
                  initial_state(0) | {(orient(1), "Gripper", "Nobody")}, GOAL)
    with pytest.raises(ConfigError, match="initial state: unknown argument 'Nobody'"):
        problem_pddl(bad, machine_tending())
    with pytest.raises(ConfigError, match="is for domain other"):
        problem_pddl(Problem("p", "other", (), frozenset(), frozenset()), machine_tending())


def test_parse_errors_name_the_line():
    text = domain_pddl(machine_tending()).replace("(:requirements :strips)",
                                                  "(:requirements :typing)")
    with pytest.raises(ConfigError, match=r"domain.pddl:2: only :strips"):
        parse_domain(text)
    with pytest.raises(ConfigError, match="unexpected end of file"):
        parse_domain("(define (domain x)\n(:predicates (p ?a)\n")
    with pytest.raises(ConfigError, match=r"goal.pddl:1: expected 'define'"):
        parse_problem("(problem)", source="goal.pddl")


def test_parser_reads_comments_single_atom_goals_and_lower_case_keywords():
    text = ("; written by hand\n(DEFINE (PROBLEM p) (:DOMAIN machine-tending)\n"
            "(:objects Gripper) (:init (isAGripper Gripper)) ; state\n"
            "(:goal (isAGripper Gripper)))\n")
    problem = parse_problem(text)
    assert problem.goal == {("isAGripper", "Gripper")}
    assert problem.objects == ("Gripper",)
