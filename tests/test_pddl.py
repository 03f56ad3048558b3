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
    FreePlace,
    Problem,
    domain_pddl,
    ground_action,
    ground_free_places,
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


# --- free places (a quantified negative precondition) -------------------------------------------

IN = "isInRelativePosition_0"
KIT_OBJECTS = ("tray_a", "tray_b", "slot_a1", "slot_a2", "slot_b1", "slot_b2", "wp1", "wp2")
KIT_FREE_PLACE = "(forall (?x) (imply (isAWorkpiece ?x) (not (isInRelativePosition_0 ?n3 ?x))))"


def kitting_move(free: bool = True) -> Domain:
    """The move the learner learns from wp1 slot_a1 -> slot_b1 (see tests/test_kitting.py)."""
    ta, tb, sa, sb, w = "?n0", "?n1", "?n2", "?n3", "?n4"
    move = Action(
        "move", (ta, tb, sa, sb, w),
        frozenset({("isATray", ta), ("isATray", tb), ("isASlot", sa), ("isASlot", sb), ("isAWorkpiece", w),
                   (IN, sa, w), (IN, ta, w), (IN, ta, sa), (IN, tb, sb)}),
        frozenset({(IN, sb, w), (IN, tb, w)}), frozenset({(IN, sa, w), (IN, ta, w)}),
        frozenset({FreePlace("isAWorkpiece", (IN, sb, "?x"))}) if free else frozenset())
    return Domain("kitting", {"isATray": 1, "isASlot": 1, "isAWorkpiece": 1, IN: 2}, ("world",), (move,))


def kitting_init(wp1: str = "slot_a1", wp2: str = "slot_a2") -> frozenset:
    atoms = {("isATray", t) for t in ("tray_a", "tray_b")} | {("isAWorkpiece", w) for w in ("wp1", "wp2")}
    atoms |= {("isASlot", s) for s in KIT_OBJECTS[2:6]}
    atoms |= {(IN, "tray_" + s[5], s) for s in KIT_OBJECTS[2:6]}
    for w, s in (("wp1", wp1), ("wp2", wp2)):
        atoms |= {(IN, s, w), (IN, "tray_" + s[5], w)}
    return frozenset(atoms)


KIT_GOAL = frozenset({(IN, "tray_b", "wp1"), (IN, "tray_b", "wp2")})


def test_a_free_place_is_written_only_where_there_is_one():
    text = domain_pddl(kitting_move())
    assert text.startswith("(define (domain kitting)\n(:requirements :strips :negative-preconditions "
                           ":disjunctive-preconditions :universal-preconditions)\n")
    assert f"(isInRelativePosition_0 ?n2 ?n4)\n{KIT_FREE_PLACE}\n)\n:effect" in text
    without = domain_pddl(kitting_move(free=False))
    assert without.startswith("(define (domain kitting)\n(:requirements :strips)\n")
    assert "forall" not in without
    # The tests' parser reads it back to the same model, and it writes back byte-identically.
    assert parse_domain(text) == kitting_move()
    assert domain_pddl(parse_domain(text)) == text


def test_a_free_place_must_quantify_over_its_own_variable():
    bad = kitting_move()
    move = bad.actions[0]
    for place in ((IN, "?n3", "?n4"), (IN, "?n3", "?y")):
        broken = Domain(bad.name, bad.predicates, bad.constants, (Action(
            move.name, move.parameters, move.precondition, move.add, move.delete,
            frozenset({FreePlace("isAWorkpiece", place)})),))
        with pytest.raises(ConfigError, match="action move"):
            domain_pddl(broken)


def test_both_readers_accept_a_free_place_and_enforce_it():
    """Fast Downward's translator and unified-planning's reader parse it, and both honour it: the only
    plans from wp1 in slot_a1, wp2 in slot_b1 move wp1 into slot_b2."""
    from fast_downward.translate import normalize, options
    from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions
    from unified_planning.io import PDDLReader

    from symbolctl.planning.engines import validate_plan
    from symbolctl.planning.fast_downward import Planner

    domain = kitting_move()
    problem = Problem("p", "kitting", KIT_OBJECTS, kitting_init("slot_a1", "slot_b1"), KIT_GOAL)
    options.set_options(["domain.pddl", "problem.pddl"])
    task = parsing_functions.parse_task(lisp_parser.parse_nested_list(io.StringIO(domain_pddl(domain))),
                                        lisp_parser.parse_nested_list(io.StringIO(problem_pddl(problem))))
    normalize.normalize(task)
    assert [a.name for a in task.actions] == ["move"]
    up_problem = PDDLReader().parse_problem_string(domain_pddl(domain), problem_pddl(problem))
    assert "forall" in str(up_problem.actions[0].preconditions[-1]).lower()
    into_taken = [("move", "tray_a", "tray_b", "slot_a1", "slot_b1", "wp1")]
    into_free = [("move", "tray_a", "tray_b", "slot_a1", "slot_b2", "wp1")]
    assert validate_plan(domain_pddl(domain), problem_pddl(problem), into_free)[0]
    assert not validate_plan(domain_pddl(domain), problem_pddl(problem), into_taken)[0]
    without = kitting_move(free=False)
    assert validate_plan(domain_pddl(without), problem_pddl(problem), into_taken)[0]
    for translator in ("fast-downward", "direct"):
        result = Planner(domain, translator=translator).plan(KIT_OBJECTS, problem.init, KIT_GOAL)
        assert result.actions == into_free, translator
    # unified-planning's Fast Downward engine too (it refuses the axioms a forall becomes, so symbolctl
    # expands the free place over the objects before handing the problem over).
    from symbolctl.planning.engines import plan_with_unified_planning

    assert plan_with_unified_planning(domain_pddl(domain), problem_pddl(problem), "fast-downward-opt").actions \
        == into_free


def test_the_grounding_expands_a_free_place_over_the_objects_of_its_type():
    from symbolctl.planning.diagnosis import diagnose, shortest_plan_length_bfs
    from symbolctl.planning.relaxed import ground_library, ground_task

    domain, init = kitting_move(), kitting_init()
    instance = next(g for g in ground_task(domain, KIT_OBJECTS, init).actions
                    if g.args == ("tray_a", "tray_b", "slot_a1", "slot_b1", "wp1"))
    assert instance.absent == {(IN, "slot_b1", "wp1"), (IN, "slot_b1", "wp2")}
    assert ground_free_places(domain.actions[0], instance.args, init) == instance.absent
    assert all(g.absent for g in ground_library(domain, KIT_OBJECTS, init))
    # Breadth-first search honours it: from both parts on tray A, two moves into the two B slots.
    assert shortest_plan_length_bfs(domain, KIT_OBJECTS, init, KIT_GOAL) == 2
    both_in_b1 = KIT_GOAL | {(IN, "slot_b1", "wp1"), (IN, "slot_b1", "wp2")}
    assert shortest_plan_length_bfs(domain, KIT_OBJECTS, init, both_in_b1) is None
    assert shortest_plan_length_bfs(kitting_move(free=False), KIT_OBJECTS, init, both_in_b1) == 2
    # The diagnosis still reads such a model (both parts in one slot is reachable when deletes are ignored).
    assert diagnose(domain, KIT_OBJECTS, init, both_in_b1).unreachable == ()
