"""Ten IPC blocksworld trajectories (AMLGym, tests/data/amlgym/) learnt by `learn-skill`, against SAM.

Each trajectory is turned into a symbolic trace: one demonstration per transition, bracketed by
`start <action> <argument> …` and `stop` events whose states are the transition's pre- and
post-state. The traces stay in memory (a trace file holds binary relations only, as grounding
makes them; these domains have unary and 0-ary predicates). They are segmented and learnt as
`learn-skill` does (`segment`, `learn_skill`, `add_skill`) into one library, written and read back,
merging the demonstrations of each action. Its positive preconditions and its effects must be SAM's
on the same transitions (Juba, Le, Stern 2021; written here independently of symbolctl): the
preconditions are the atoms over the action's arguments that hold in every pre-state, the effects
the add and delete lists. The model
must then solve the domain's problems: Fast Downward through symbolctl's planner, each plan valid
in the original domain (unified-planning's validator) and as short as the original domain's own
optimal plan.
"""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

import pytest

from symbolctl.formats import pddl
from symbolctl.formats.config import load_config
from symbolctl.formats.skills import SkillLibrary, load_library, save_library
from symbolctl.formats.trace import Event, StateRecord, Trace
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill, rename_action, role_bijections
from symbolctl.learning.segment import segment
from symbolctl.symbols.predicates import is_type_predicate

DATA = Path(__file__).resolve().parent / "data/amlgym"
TRAJECTORIES = sorted((DATA / "trajectories").glob("*_blocksworld_traj"), key=lambda p: int(p.name.split("_")[0]))
PROBLEMS = sorted((DATA / "problems").glob("*.pddl"), key=lambda p: int(p.name.split("_")[0]))
# 3 to 10 blocks. Left out: 6, 8, 9 (9, 11, 12 blocks), whose optimal plans (A* with LM-cut) took 34 s, 2 s and
# 130 s on the learnt domain here, and problem 6 took 23 s on the original domain through unified-planning too.
SOLVED = [p for p in PROBLEMS if int(p.name.split("_")[0]) not in (6, 8, 9)]

Transition = tuple[frozenset[pddl.Atom], tuple[str, ...], frozenset[pddl.Atom]]


def sexp(text: str) -> list:
    """A PDDL text as nested lists of lower-case tokens."""
    tokens = re.findall(r"[()]|[^\s()]+", re.sub(r";[^\n]*", "", text).lower())
    stack: list[list] = [[]]
    for tok in tokens:
        if tok == "(":
            stack.append([])
        elif tok == ")":
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    return stack[0]


def transitions(path: Path) -> list[Transition]:
    """(pre-state, (action, *arguments), post-state) of a `(:trajectory (:state …) (:action …) …)` file."""
    (body,) = sexp(path.read_text())
    assert body[0] == ":trajectory"
    items = body[1:]
    out = []
    for i in range(0, len(items) - 2, 2):
        (kind_s, *s0), (kind_a, action), (kind_t, *s1) = items[i:i + 3]
        assert (kind_s, kind_a, kind_t) == (":state", ":action", ":state")
        out.append((frozenset(map(tuple, s0)), tuple(action), frozenset(map(tuple, s1))))
    return out


def blocks() -> list[str]:
    names = {x for path in TRAJECTORIES for s0, act, s1 in transitions(path) for a in s0 | s1 for x in a[1:]}
    names |= {x for path in PROBLEMS for x in problem_parts(path)[0]}
    return sorted(names, key=pddl.natural_key)


def problem_parts(path: Path) -> tuple[list[str], frozenset[pddl.Atom], frozenset[pddl.Atom]]:
    """(objects, init, goal) of a typed problem file."""
    (problem,) = sexp(path.read_text())
    parts = {item[0]: item[1:] for item in problem[2:]}
    objects = [o for o in parts[":objects"] if o not in ("-", "block")]
    goal = parts[":goal"][0]
    goal_atoms = goal[1:] if goal[0] == "and" else [goal]
    return objects, frozenset(map(tuple, parts[":init"])), frozenset(map(tuple, goal_atoms))


@pytest.fixture(scope="module")
def config_path(tmp_path_factory) -> Path:
    """Blocks of one type; a world frame and a TCP, as every symbolctl config has (no relation makes these
    symbols: the traces give the states)."""
    lines = ["version: 1", "name: blocksworld", "entities:", "  - {name: world, frame: world, world: true}",
             "  - {name: tcp, type: Gripper, frame: tcp}"]
    lines += [f"  - {{name: {b}, type: Block, frame: {b}}}" for b in blocks()]
    lines += ["relations:",
              "  - {reference: world, target: tcp, threshold: 1.0, position_bins: 1, orientation_bins: 1}"]
    path = tmp_path_factory.mktemp("blocksworld") / "blocksworld.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def traces(config, named: bool) -> list[Trace]:
    """One trace per trajectory; each transition a demonstration, its arguments named (or not)."""
    out = []
    for path in TRAJECTORIES:
        records: list[object] = []
        for k, (s0, action, s1) in enumerate(transitions(path)):
            t = k * 100
            if not records:
                records.append(StateRecord(t, s0))
            text = " ".join(action) if named else action[0]
            records += [Event(t + 1, "start", text, s0, {}), Event(t + 50, "stop", None, s1, {}),
                        StateRecord(t + 50, s1)]
        header = {"format": "symbolctl-trace", "version": 1,
                  "config": {"name": config.name, "hash": config.hash, "path": None},
                  "sources": [path.name], "time_range": [0, len(records) * 100],
                  "entities": [e.name for e in config.entities]}
        out.append(Trace(header=header, records=records))
    return out


def sam(all_transitions: list[Transition]) -> dict[str, tuple[frozenset, frozenset, frozenset]]:
    """SAM learning: per action, (preconditions, add, delete) lifted to ?n<i> for the i-th argument."""
    model: dict[str, list] = {}
    def lifted(atoms: frozenset, lift: dict[str, str]) -> frozenset:
        return frozenset((a[0], *(lift[x] for x in a[1:])) for a in atoms if all(x in lift for x in a[1:]))

    for s0, (name, *args), s1 in all_transitions:
        lift = {a: f"?n{i}" for i, a in enumerate(args)}
        pre, add, delete = lifted(s0, lift), lifted(s1 - s0, lift), lifted(s0 - s1, lift)
        if name not in model:
            model[name] = [pre, add, delete]
        else:
            model[name][0] &= pre
            assert (model[name][1], model[name][2]) == (add, delete)  # STRIPS: the same effects every time
    return {name: tuple(m) for name, m in model.items()}


@pytest.fixture(scope="module")
def learnt(tmp_path_factory, config_path):
    """The libraries learnt from the ten traces, arguments named and not, as written and read back."""
    config = load_config(config_path)
    out = {}
    for named in (True, False):
        lib = SkillLibrary("blocksworld", config.name, config.hash, (config.world.name,))
        for trace in traces(config, named):
            for seg in segment(trace):
                add_skill(lib, learn_skill(seg, config))
        root = tmp_path_factory.mktemp("named" if named else "unnamed")
        save_library(lib, root)
        out[named] = load_library(root)
    return out


def all_transitions() -> list[Transition]:
    return [t for path in TRAJECTORIES for t in transitions(path)]


def test_ten_trajectories_merge_into_one_model_per_action_equal_to_sams(learnt) -> None:
    everything = all_transitions()
    counts = defaultdict(int)
    for _, (name, *_), _ in everything:
        counts[name] += 1
    assert len(TRAJECTORIES) == 10 and len(everything) == 173
    assert all(n >= 10 for n in counts.values()), counts  # every action demonstrated many times
    expected = sam(everything)
    lib = learnt[True]
    assert sorted(s.name for s in lib.skills) == sorted(expected) == ["pick_up", "put_down", "stack", "unstack"]
    for skill in lib.skills:
        a = skill.action
        positive = frozenset(x for x in a.precondition if not is_type_predicate(x[0]))
        assert (positive, a.add, a.delete) == expected[skill.name], skill.name
        assert len(skill.demonstrations) == counts[skill.name]
    # The one-shot overfit is gone: after one demonstration stack required (ontable ?n1) of the block below.
    first_stack = next(t for t in everything if t[1][0] == "stack")
    assert ("ontable", first_stack[1][2]) in first_stack[0]
    assert ("ontable", "?n1") not in lib.skill("stack").action.precondition


def test_without_named_arguments_the_demonstrations_still_merge_by_role(learnt) -> None:
    """The parameters then come in config order (which block is ?n0 differs between transitions), and
    the merge maps each demonstration onto the first by role: the same models, up to renaming."""
    for skill in learnt[False].skills:
        named = learnt[True].skill(skill.name).action
        (mapping,) = role_bijections(named, skill.action)
        assert rename_action(skill.action, mapping).precondition == named.precondition, skill.name


@pytest.mark.parametrize("problem", SOLVED, ids=lambda p: p.stem)
def test_the_learnt_model_solves_the_domains_problems(learnt, problem) -> None:
    from symbolctl.planning.engines import plan_with_unified_planning, validate_plan
    from symbolctl.planning.fast_downward import Planner

    domain = learnt[True].domain()
    objects, init, goal = problem_parts(problem)
    planner = Planner(domain)
    try:
        result = planner.plan(objects, init | {("isABlock", o) for o in objects}, goal)
    finally:
        planner.close()
    assert result.optimal
    original_domain, original_problem = (DATA / "blocksworld.pddl").read_text(), problem.read_text()
    assert validate_plan(original_domain, original_problem, result.actions) == (True, "")
    optimum = plan_with_unified_planning(original_domain, original_problem, "fast-downward-opt")
    assert result.length == optimum.length
