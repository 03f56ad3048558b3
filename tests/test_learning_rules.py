"""The learning rules beyond one object per place (issue 21), on the smallest stacking library.

Three pads and three blocks of one type; one demonstration of `stack` (a block from a pad onto a
block) and one of `unstack` (the top block of a tower onto a free pad), given as symbolic states.
The blocks world they should model is written here independently (`true_successors`): the learnt
model is sound when, from every reachable arrangement, its successors are exactly the true ones.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pddl_parser import parse_domain

from symbolctl.errors import LearningError, NoPlanError
from symbolctl.formats import pddl
from symbolctl.formats.config import load_config
from symbolctl.formats.skills import SkillLibrary, library_to_yaml, load_library, save_library
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill
from symbolctl.learning.segment import Segment
from symbolctl.planning.diagnosis import shortest_plan_length_bfs
from symbolctl.planning.relaxed import ground_task
from symbolctl.symbols.relations import position_symbol

PADS = ("pad_a", "pad_b", "pad_c")
BLOCKS = ("blk1", "blk2", "blk3")
OBJECTS = ("tcp", *PADS, *BLOCKS)
BLOCK_M, BLOCK_RHO, PAD_RHO = 0.045, 0.06, 0.03
CONFIG_TEXT = f"""version: 1
name: stacking
entities:
  - {{name: world, frame: world, world: true}}
  - {{name: tcp, type: Gripper, frame: tcp}}
{"".join(f"  - {{name: {p}, type: Pad, frame: {p}}}" + chr(10) for p in PADS)}\
{"".join(f"  - {{name: {b}, type: Block, frame: {b}}}" + chr(10) for b in BLOCKS)}\
relations:
  # A block on a pad: within 3 cm of its top (a block on a block is 4.5 cm higher: not on the pad).
  - {{reference: {{type: Pad}}, target: {{type: Block}}, threshold: {PAD_RHO}, position_bins: 1, orientation_bins: 1}}
  # Block to block: 3 bins per axis over 6 cm, so 'above' and 'below' are different symbols.
  - {{reference: {{type: Block}}, target: {{type: Block}}, threshold: {BLOCK_RHO}, position_bins: 3,
     orientation_bins: 1}}
"""
ON_PAD = "isInRelativePosition_0"
# The symbols of a block 45 mm above and below another, as the partition bins them.
ABOVE, BELOW = (f"isInRelativePosition_{int(position_symbol(np.array([[0, 0, z]]), BLOCK_RHO, 3)[0])}"
                for z in (BLOCK_M, -BLOCK_M))
ALL_ON_PADS = {"blk1": "pad_a", "blk2": "pad_b", "blk3": "pad_c"}


@pytest.fixture(scope="module")
def config_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("stacking") / "stacking.yaml"
    path.write_text(CONFIG_TEXT)
    return path


@pytest.fixture(scope="module")
def config(config_path):
    return load_config(config_path)


def atoms(arrangement: dict[str, str]) -> frozenset[pddl.Atom]:
    """The symbolic state of blocks on supports (block → pad or block), as grounding gives it."""
    out = set()
    for block, support in arrangement.items():
        if support in PADS:
            out.add((ON_PAD, support, block))
        else:
            out |= {(ABOVE, support, block), (BELOW, block, support)}
    return frozenset(out)


def demo(name: str | None, before: dict[str, str], after: dict[str, str], index: int = 0) -> Segment:
    return Segment(index=index, name=name, source="stacking.mcap", t0_ns=index * 10, t1_ns=index * 10 + 5,
                   initial=atoms(before), final=atoms(after), initial_poses={}, final_poses={})


STACK = ("stack", ALL_ON_PADS, {**ALL_ON_PADS, "blk2": "blk1"})  # blk2 from pad_b onto blk1
UNSTACK = ("unstack", {**ALL_ON_PADS, "blk2": "blk1"}, ALL_ON_PADS)  # blk2 from blk1 onto the free pad_b


def library(config, *demos: tuple) -> SkillLibrary:
    lib = SkillLibrary("stacking", config.name, config.hash, (config.world.name,))
    for i, (name, before, after) in enumerate(demos):
        add_skill(lib, learn_skill(demo(name, before, after, i), config))
    return lib


def types() -> frozenset[pddl.Atom]:
    return frozenset({("isAPad", p) for p in PADS} | {("isABlock", b) for b in BLOCKS})


# --- the true blocks world, written independently of the learnt model ------------------------------


def clear(arrangement: dict[str, str], thing: str) -> bool:
    return thing not in arrangement.values()


def true_successors(arrangement: dict[str, str]) -> set[frozenset[pddl.Atom]]:
    """The two moves taught: a clear block from a pad onto another clear block, and a clear block from
    a block onto a free pad."""
    out = set()
    for b in BLOCKS:
        if not clear(arrangement, b):
            continue
        if arrangement[b] in PADS:
            out |= {atoms({**arrangement, b: c}) for c in BLOCKS if c != b and clear(arrangement, c)}
        else:
            out |= {atoms({**arrangement, b: p}) for p in PADS if clear(arrangement, p)}
    return out


def reachable_arrangements() -> list[dict[str, str]]:
    seen, frontier, out = {atoms(ALL_ON_PADS)}, [ALL_ON_PADS], [ALL_ON_PADS]
    while frontier:
        nxt = []
        for arrangement in frontier:
            for b, support in itertools.product(BLOCKS, PADS + BLOCKS):
                moved = {**arrangement, b: support}
                state = atoms(moved)
                if state in true_successors(arrangement) and state not in seen:
                    seen.add(state)
                    nxt.append(moved)
        out += nxt
        frontier = nxt
    return out


def unsound_steps(domain: pddl.Domain) -> list[str]:
    """Every step the model allows that the true world does not (or the reverse), from every reachable
    arrangement, as `state: action`."""
    wrong = []
    for arrangement in reachable_arrangements():
        state = atoms(arrangement) | types()
        actions = ground_task(domain, OBJECTS, state).actions
        model = {g.label: ((state - g.delete) | g.add) - types() for g in actions if g.applicable(state)}
        truth = true_successors(arrangement)
        wrong += [f"{arrangement}: {label}" for label, s in model.items() if s not in truth]
        wrong += [f"{arrangement}: no action reaches {sorted(s)}" for s in truth if s not in model.values()]
    return wrong


def test_the_true_world_has_the_expected_size() -> None:
    # Three blocks on three pads: one per pad (3! = 6), a tower of two and one block (6 orders x 3 x 2 pads
    # = 36), a tower of three (6 orders x 3 pads = 18): all reachable by the two moves.
    arrangements = reachable_arrangements()
    assert len({atoms(a) for a in arrangements}) == len(arrangements) == 6 + 36 + 18
    assert (ABOVE, BELOW) == ("isInRelativePosition_14", "isInRelativePosition_12")


# --- 2. parameters that were different stay different -----------------------------------------------


def test_the_learnt_stack_requires_different_blocks_and_says_so_in_pddl_and_skills_yaml(config, tmp_path) -> None:
    lib = library(config, STACK, UNSTACK)
    stack = lib.skill("stack")
    assert stack.demonstrated_with == ("pad_b", "blk1", "blk2")
    assert stack.action.distinct == {("?n1", "?n2")}  # the two blocks; the pad is of another type
    text = pddl.domain_pddl(lib.domain())
    assert "(:requirements :strips :equality :negative-preconditions" in text
    assert "(not (= ?n1 ?n2))" in pddl.action_pddl(stack.action)
    skills_path, domain_path = save_library(lib, tmp_path)
    assert "  distinct:\n  - ['?n1', '?n2']\n" in skills_path.read_text()
    assert load_library(tmp_path).skills == lib.skills
    assert parse_domain(domain_path.read_text()) == lib.domain()


@pytest.fixture(scope="module")
def self_stack(config) -> tuple[pddl.Domain, pddl.Domain, pddl.Problem]:
    """The learnt domain, the same without the distinct pairs, and a problem whose only plan stacks blk1
    onto itself: `(stack pad_a blk1 blk1)`."""
    domain = library(config, STACK, UNSTACK).domain()
    without = replace(domain, actions=tuple(replace(a, distinct=frozenset()) for a in domain.actions))
    problem = pddl.Problem("self", "stacking", OBJECTS, atoms(ALL_ON_PADS) | types(),
                           frozenset({(ABOVE, "blk1", "blk1")}))
    return domain, without, problem


SELF_STACK = [("stack", "pad_a", "blk1", "blk1")]


@pytest.mark.parametrize("translator", ["direct", "fast-downward"])
def test_no_translator_plans_a_block_onto_itself(self_stack, translator) -> None:
    from symbolctl.planning.fast_downward import Planner

    domain, without, problem = self_stack
    loose = Planner(without, translator=translator)
    assert loose.plan(problem.objects, problem.init, problem.goal).actions == SELF_STACK
    strict = Planner(domain, translator=translator)
    assert strict.translator == translator
    with pytest.raises(NoPlanError):
        strict.plan(problem.objects, problem.init, problem.goal)
    loose.close()
    strict.close()


def test_breadth_first_search_and_unified_planning_read_the_distinct_pairs(self_stack) -> None:
    from symbolctl.planning.engines import plan_with_unified_planning, validate_plan

    domain, without, problem = self_stack
    assert shortest_plan_length_bfs(without, problem.objects, problem.init, problem.goal) == 1
    assert shortest_plan_length_bfs(domain, problem.objects, problem.init, problem.goal) is None
    strict, loose, text = pddl.domain_pddl(domain), pddl.domain_pddl(without), pddl.problem_pddl(problem)
    assert validate_plan(loose, text, SELF_STACK) == (True, "")
    ok, why = validate_plan(strict, text, SELF_STACK)  # what `plan --validate` runs
    assert not ok and "stack(pad_a, blk1, blk1)" in why
    assert plan_with_unified_planning(loose, text, "fast-downward-opt").actions == SELF_STACK
    with pytest.raises(NoPlanError):
        plan_with_unified_planning(strict, text, "fast-downward-opt")


# --- 3. the moved object must be free ---------------------------------------------------------------


def free_of(skill, predicate: str) -> set[tuple]:
    return {f.place for f in skill.action.free_places if f.place[0] == predicate}


def test_nothing_may_stand_on_the_block_moved(config) -> None:
    lib = library(config, STACK, UNSTACK)
    stack, unstack = lib.skill("stack"), lib.skill("unstack")
    assert stack.object == "?n2" and unstack.object == "?n2"
    # The moved block (the object, first after the predicate) has no block above it; the target block
    # has none either (its place must be free: the older rule).
    assert free_of(stack, ABOVE) == {(ABOVE, "?n2", "?x"), (ABOVE, "?n1", "?x")}
    assert free_of(unstack, ABOVE) == {(ABOVE, "?n2", "?x")}  # from its source symbol: blk2 was above blk1
    assert free_of(unstack, ON_PAD) == {(ON_PAD, "?n0", "?x")}  # the pad it goes to is free
    assert "place: [isInRelativePosition_14, '?n2', '?x']" in library_to_yaml(lib)


def test_the_smallest_stacking_library_is_sound_with_both_rules_and_unsound_without_either(config, tmp_path):
    assert unsound_steps(library(config, STACK, UNSTACK).domain()) == []
    off = tmp_path / "off.yaml"
    off.write_text(CONFIG_TEXT + "learning: {objects_must_be_free: false}\n")
    loose = library(load_config(off), STACK, UNSTACK)
    wrong = unsound_steps(loose.domain())
    # A tower moves whole: blk1 is stacked onto blk3 with blk2 still on it.
    assert any("{'blk1': 'pad_a', 'blk2': 'blk1', 'blk3': 'pad_c'}: stack(pad_a, blk3, blk1)" in w for w in wrong)
    domain = library(config, STACK, UNSTACK).domain()
    no_distinct = replace(domain, actions=tuple(replace(a, distinct=frozenset()) for a in domain.actions))
    assert any(w.endswith("stack(pad_a, blk1, blk1)") for w in unsound_steps(no_distinct))
    # Shorter than any real solution: blk1 onto blk3 takes 2 steps (blk2 off first), not 1.
    start, goal = atoms({"blk1": "pad_a", "blk2": "blk1", "blk3": "pad_c"}) | types(), {(ABOVE, "blk3", "blk1")}
    assert shortest_plan_length_bfs(loose.domain(), OBJECTS, start, goal) == 1
    assert shortest_plan_length_bfs(domain, OBJECTS, start, goal) == 2


def test_a_second_demonstration_with_a_block_on_the_moved_one_drops_the_condition(config) -> None:
    lib = library(config, STACK)
    assert (ABOVE, "?n2", "?x") in free_of(lib.skill("stack"), ABOVE)
    # blk1 carried from pad_a onto blk2 with blk3 on top of it: the moved block was not free. Its
    # parameters in config order are (pad_a, blk1, blk2): the object is ?n1 here, ?n2 in the first.
    tower = {"blk1": "pad_a", "blk2": "pad_b", "blk3": "blk1"}
    second = learn_skill(demo("stack", tower, {**tower, "blk1": "blk2"}, 1), config)
    assert second.object == "?n1" and free_of(second, ABOVE) == {(ABOVE, "?n2", "?x")}
    assert add_skill(lib, second) == "merged"
    merged = lib.skill("stack")
    assert free_of(merged, ABOVE) == {(ABOVE, "?n1", "?x")}  # the target's place stays; the object's went
    assert merged.action.parameters == ("?n0", "?n1", "?n2") and merged.object == "?n2"
    # Held atoms intersect under the bijection too: blk3 on blk1 was not among the parameters' atoms.
    assert merged.action.precondition == lib.skills[0].action.precondition
    assert len(merged.demonstrations) == 2


def test_machine_tending_and_kitting_learn_no_free_object() -> None:
    """Their objects (the workpieces) are nobody's reference in their configs: nothing can stand on them.
    The shipped libraries are checked byte for byte elsewhere (test_replay, the kitting demo)."""
    root = Path(__file__).resolve().parents[1]
    for path in (root / "domains/machine_tending", root / "domains/kitting"):
        for skill in load_library(path).skills:
            assert all(f.place[1] != skill.object for f in skill.action.free_places), (path, skill.name)


# --- 4. demonstrations merged by role ---------------------------------------------------------------


def test_several_bijections_choose_the_one_keeping_the_most_preconditions(config) -> None:
    """Two pads named as arguments play no part in the effects: both orders fit them. The second
    demonstration names them the other way round; the merge pairs them as their held atoms do."""
    first = learn_skill(demo("stack blk2 blk1 pad_a pad_c", ALL_ON_PADS, STACK[2]), config)
    assert first.action.parameters == ("?n0", "?n1", "?n2", "?n3", "?n4")
    assert first.demonstrated_with == ("blk2", "blk1", "pad_a", "pad_c", "pad_b")
    assert (ON_PAD, "?n2", "?n1") in first.action.precondition  # blk1 on pad_a; blk3 is no parameter
    lib = SkillLibrary("stacking", config.name, config.hash, ("world",), [first])
    second = learn_skill(demo("stack blk2 blk1 pad_c pad_a", ALL_ON_PADS, STACK[2], 1), config)
    assert add_skill(lib, second) == "merged"
    assert lib.skills[0].action.precondition == first.action.precondition


def test_the_same_model_under_another_name_is_a_duplicate_whatever_its_parameters_order(config) -> None:
    lib = library(config, STACK)
    again = learn_skill(demo("put_on blk2 blk1", *STACK[1:], 1), config)
    assert again.action.parameters == ("?n0", "?n1", "?n2") and again.demonstrated_with[0] == "blk2"
    assert add_skill(lib, again) == "duplicate of stack" and len(lib.skills) == 1


def test_no_bijection_is_an_error_that_shows_the_closest_match(config) -> None:
    lib = library(config, STACK)
    # "stack" demonstrated by putting blk2 from blk1 onto a pad: the effects cannot agree.
    wrong = learn_skill(demo("stack", *UNSTACK[1:], 1), config)
    with pytest.raises(LearningError) as info:
        add_skill(lib, wrong)
    message = str(info.value)
    assert message.startswith("skill stack: the demonstrations disagree on the effects: no bijection of the "
                              "parameters makes them agree; the closest (")
    assert f"add ({ABOVE} ?n1 ?n2), ({BELOW} ?n2 ?n1) vs ({ON_PAD} ?n0 ?n2)" in message
    other_types = learn_skill(demo("stack blk2 blk1 pad_a", ALL_ON_PADS, STACK[2], 2), config)
    with pytest.raises(LearningError, match=r"no bijection of the parameters keeps their types: \?n0 isAPad"):
        add_skill(lib, other_types)


# --- 5. demonstrations name their arguments ---------------------------------------------------------


def test_named_arguments_come_first_in_their_order(config) -> None:
    named = learn_skill(demo("stack blk2 blk1", *STACK[1:]), config)
    assert named.name == "stack" and named.demonstrated_with == ("blk2", "blk1", "pad_b")
    assert named.object == "?n0" and named.place_target == "?n1"
    unnamed = learn_skill(demo("stack", *STACK[1:]), config)
    assert unnamed.demonstrated_with == ("pad_b", "blk1", "blk2")
    by_option = learn_skill(demo(None, *STACK[1:]), config, "stack", ["blk2", "blk1"])
    assert by_option.action == named.action


@pytest.mark.parametrize(("name", "arguments", "error"), [
    ("stack blk2 blk9", None, r"'start stack blk2 blk9' names the arguments blk2, but 'blk9' is no entity"),
    (None, ["blk2", "blk2"], r"argument 'blk2' is named twice"),
    (None, ["world"], r"argument 'world' is the world frame"),
    (None, ["blk9"], r"argument 'blk9' is not an entity of config stacking"),
])
def test_bad_arguments_are_errors_naming_the_demonstration(config, name, arguments, error) -> None:
    with pytest.raises(LearningError, match=r"segment .*stacking.mcap.*" + error):
        learn_skill(demo(name, *STACK[1:]), config, "stack", arguments)


def test_a_name_with_spaces_and_no_entity_is_still_a_name(config) -> None:
    assert learn_skill(demo("put it on top", *STACK[1:]), config).name == "put_it_on_top"


def learn_cli(cli, tmp_path: Path, config_path: Path, trace: Path, *extra) -> tuple[int, str, str]:
    return cli(["learn-skill", trace, "-c", config_path, "-o", tmp_path / "lib", "--json", *extra])


def segments_trace(tmp_path: Path, config, events: bool) -> Path:
    """One stack demonstration as a trace file, with start/stop events or only states (`rests`)."""
    from symbolctl.formats.trace import Event, StateRecord, Trace, write_trace

    s0, s1 = atoms(ALL_ON_PADS), atoms(STACK[2])
    second = 5_000_000_000
    records: list[object] = [StateRecord(0, s0)]
    if events:
        records += [Event(1, "start", "stack blk2 blk1", s0, {}), Event(3 * second, "stop", None, s1, {})]
    records.append(StateRecord(3 * second, s1))
    header = {"format": "symbolctl-trace", "version": 1, "config": {"name": config.name, "hash": config.hash,
                                                                    "path": None},
              "sources": ["stack.mcap"], "time_range": [0, 6 * second], "entities": [e.name for e in config.entities]}
    path = tmp_path / ("events.jsonl" if events else "states.jsonl")
    write_trace(Trace(header=header, records=records), path)
    return path


def test_arguments_from_the_start_event_and_from_the_command_line(cli, tmp_path, config, config_path) -> None:
    code, out, err = learn_cli(cli, tmp_path, config_path, segments_trace(tmp_path, config, True))
    assert code == 0, err
    assert load_library(tmp_path / "lib").skill("stack").demonstrated_with == ("blk2", "blk1", "pad_b")
    states = segments_trace(tmp_path, config, False)
    code, out, err = learn_cli(cli, tmp_path / "b", config_path, states, "--segmenter", "rests", "--name", "stack",
                               "--arguments", "blk2,blk1")
    assert code == 0, err
    by_option, by_event = (load_library(path).skill("stack") for path in (tmp_path / "b/lib", tmp_path / "lib"))
    assert by_option.action == by_event.action
    code, out, err = learn_cli(cli, tmp_path / "c", config_path, states, "--segmenter", "rests", "--arguments",
                               "blk2,nothing")
    assert code == 2 and err.startswith("error: ") and "argument 'nothing' is not an entity" in err
    assert "Traceback" not in err and not (tmp_path / "c/lib").exists()


def test_a_script_segment_names_its_arguments_in_the_start_event(tmp_path) -> None:
    from symbolctl.errors import ConfigError
    from symbolctl.formats.cell_yaml import load_cell
    from symbolctl.formats.script import load_script
    from symbolctl.sim.model import default_cell_path

    root = Path(__file__).resolve().parents[1]
    text = (root / "demos/machine_tending/scripts/load.yaml").read_text()
    named = tmp_path / "load.yaml"
    named.write_text(text.replace("  - skill: load\n", "  - skill: load\n    arguments: [MachineDoor]\n"))
    cell = load_cell(default_cell_path())
    assert load_script(named, cell).segments[0].arguments == ("MachineDoor",)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  - skill: load\n", "  - skill: load\n    arguments: [Machine Door]\n"))
    with pytest.raises(ConfigError, match=r"bad.yaml:\d+: .*an entity name without spaces"):
        load_script(bad, cell)



def test_objects_must_be_free_is_true_or_false(tmp_path) -> None:
    from symbolctl.errors import ConfigError

    path = tmp_path / "c.yaml"
    path.write_text(CONFIG_TEXT + "learning: {objects_must_be_free: 1}\n")
    with pytest.raises(ConfigError, match=r"c.yaml:\d+: .*objects_must_be_free.*must be true or false"):
        load_config(path)


@pytest.mark.parametrize(("bad", "error"), [
    ("  - ['?n1']\n", r"skills.yaml:\d+: .*distinct.*must be a list of parameter pairs"),
    ("  - ['?n1', '?n7']\n", r"skills.yaml:\d+: .*distinct parameters must be two of its parameters"),
])
def test_a_malformed_distinct_pair_in_skills_yaml_is_an_error_naming_the_line(config, tmp_path, bad, error) -> None:
    from symbolctl.errors import ConfigError

    save_library(library(config, STACK), tmp_path)
    path = tmp_path / "skills.yaml"
    text = path.read_text()
    assert "  distinct:\n  - ['?n1', '?n2']\n" in text
    path.write_text(text.replace("  distinct:\n  - ['?n1', '?n2']\n", "  distinct:\n" + bad))
    with pytest.raises(ConfigError, match=error):
        load_library(tmp_path)
