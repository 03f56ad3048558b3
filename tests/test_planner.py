"""Fast Downward in process: shortest plans (vs breadth-first search), validation, limits."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pddl_parser import parse_domain
from test_pddl import (
    DISTANCE_TO_POSE_0,
    ENTITIES,
    GOAL,
    POSE_SYMBOL,
    REORIENTATIONS,
    TEST3_MISSING,
    initial_state,
    machine_tending,
)

from symbolctl.errors import ConfigError, NoPlanError, PlanningError
from symbolctl.formats.pddl import Action, Domain, domain_pddl
from symbolctl.planning.diagnosis import shortest_plan_length_bfs
from symbolctl.planning.engines import plan_with_unified_planning, validate_plan
from symbolctl.planning.fast_downward import Planner
from symbolctl.planning.search_configs import alias_names, alias_search_options

ROOT = Path(__file__).resolve().parents[1]
OBJECTS = ENTITIES + ("WRF",)  # the world frame is a domain constant: the planner leaves it out


@pytest.fixture(scope="module")
def domain() -> Domain:
    return machine_tending()


@pytest.fixture(scope="module")
def planners(domain):
    return {t: Planner(domain, translator=t) for t in ("direct", "fast-downward")}


@pytest.mark.parametrize("pose", sorted(POSE_SYMBOL))
def test_plan_from_every_stable_pose_is_shortest_and_valid(pose, domain, planners):
    init = initial_state(pose)
    shortest = shortest_plan_length_bfs(domain, ENTITIES, init, GOAL)
    assert shortest == DISTANCE_TO_POSE_0[pose] + 3  # + open door, load, close door
    for translator, planner in planners.items():
        result = planner.plan(OBJECTS, init, GOAL)
        assert result.length == result.cost == shortest, translator
        assert result.optimal
        assert result.actions[-3:] == [("open_door", "MachineDoor"),
                                       ("load", "Gripper", "Workpiece", "MachineDoor",
                                        "MachineJaws"),
                                       ("close_door", "MachineDoor")]
        ok, reason = validate_plan(planner.domain_text, planner.problem_text(OBJECTS, init, GOAL),
                                   result.actions)
        assert ok, reason
        assert result.raw_plan_text.splitlines()[-1] == f"; cost = {shortest} (unit cost)"
        assert 0 < result.translate_ms and 0 < result.search_ms <= result.total_ms


def test_direct_translator_matches_the_real_one_on_random_libraries():
    """Random subsets of the skill graph and random start states: same solvability, same length."""
    import random
    rng = random.Random(5)
    for _ in range(12):
        edges = tuple(e for e in REORIENTATIONS if rng.random() < 0.6)
        domain = machine_tending(edges)
        init = initial_state(rng.choice(sorted(POSE_SYMBOL)), door_open=rng.random() < 0.5)
        lengths = []
        for translator in ("direct", "fast-downward"):
            try:
                lengths.append(Planner(domain, translator=translator).plan(OBJECTS, init,
                                                                          GOAL).length)
            except NoPlanError:
                lengths.append(None)
        assert lengths[0] == lengths[1] == shortest_plan_length_bfs(domain, ENTITIES, init, GOAL)


def test_a_planner_is_reused_across_states_and_plans_a_domain_read_back_from_its_text(domain, planners):
    from_text = Planner(parse_domain(domain_pddl(domain)))
    assert from_text.domain == domain
    for pose in (7, 0, 7):
        assert from_text.plan(OBJECTS, initial_state(pose), GOAL).actions == \
            planners["direct"].plan(OBJECTS, initial_state(pose), GOAL).actions


def test_planning_does_not_import_unified_planning():
    code = ("import sys; sys.path.insert(0, 'tests'); from test_pddl import *;"
            "from symbolctl.planning.fast_downward import Planner;"
            "r = Planner(machine_tending()).plan(ENTITIES, initial_state(3), GOAL);"
            "assert r.length == 5;"
            "assert not [m for m in sys.modules if m.startswith('unified_planning')], 'imported'")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_aliases_and_raw_search_strings(domain):
    init = initial_state(8)
    assert "lama-first" in alias_names() and "seq-opt-lmcut" in alias_names()
    assert alias_search_options("seq-opt-lmcut") == ["--search", "astar(lmcut())"]
    lama = Planner(domain, alias="lama-first").plan(OBJECTS, init, GOAL)
    assert not lama.optimal and lama.planner == "fast-downward lama-first"
    assert validate_plan(domain_pddl(domain), Planner(domain).problem_text(OBJECTS, init, GOAL),
                         lama.actions)[0]
    blind = Planner(domain, search="astar(blind())").plan(OBJECTS, init, GOAL)
    assert blind.optimal and blind.length == 6
    bjolp = Planner(domain, alias="seq-opt-bjolp").plan(OBJECTS, init, GOAL)
    assert bjolp.optimal and bjolp.length == 6
    greedy = Planner(domain, search="eager_greedy([ff()])")
    assert not greedy.optimal and greedy.plan(OBJECTS, init, GOAL).length >= 6


@pytest.mark.parametrize("kwargs, message", [
    (dict(alias="no-such-alias"), "unknown Fast Downward alias"),
    (dict(alias="seq-opt-fdss-1"), "is a portfolio"),
    (dict(alias="lama-first", search="astar(blind())"), "not both"),
    (dict(translator="magic"), "unknown translator"),
    (dict(search_time_limit=0), "must be positive"),
])
def test_bad_options_are_config_errors(domain, kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Planner(domain, **kwargs)


def test_unreachable_goal_is_no_plan(domain):
    test3 = machine_tending(tuple(e for e in REORIENTATIONS if e not in TEST3_MISSING))
    for translator in ("direct", "fast-downward"):
        with pytest.raises(NoPlanError) as info:
            Planner(test3, translator=translator).plan(OBJECTS, initial_state(1), GOAL)
        assert info.value.exit_code == 3
        assert str(info.value) == ("no plan: unreachable goal predicates: "
                                   "isInRelativePosition_0(MachineJaws, Workpiece)")


def test_search_proves_unsolvable_when_relaxation_cannot(domain):
    """Without close_door the goal is reachable ignoring deletes, but load needs the door open."""
    no_close = Domain(domain.name, domain.predicates, domain.constants,
                      tuple(a for a in domain.actions if a.name != "close_door"))
    for translator in ("direct", "fast-downward"):
        with pytest.raises(NoPlanError, match="the search proved the task unsolvable"):
            Planner(no_close, translator=translator).plan(OBJECTS, initial_state(0), GOAL)


def switches(n: int) -> tuple[Domain, frozenset, frozenset]:
    """n independent switches, all to be turned on: 2^n states, hard for blind search."""
    actions, predicates = [], {}
    for i in range(n):
        on, off = (f"on_{i}",), (f"off_{i}",)
        predicates.update({on[0]: 0, off[0]: 0})
        actions.append(Action(f"turn_on_{i}", (), frozenset({off}), frozenset({on}),
                              frozenset({off})))
        actions.append(Action(f"turn_off_{i}", (), frozenset({on}), frozenset({off}),
                              frozenset({on})))
    return (Domain("switches", predicates, (), tuple(actions)),
            frozenset((f"off_{i}",) for i in range(n)), frozenset((f"on_{i}",) for i in range(n)))


def test_search_time_limit():
    domain, init, goal = switches(20)  # blind search needs several seconds
    planner = Planner(domain, search="astar(blind())", search_time_limit=0.3)
    with pytest.raises(PlanningError, match=r"search out of time \(limit 0.3 s\)"):
        planner.plan((), init, goal)


def test_translate_time_limit():
    domain, init, goal = switches(20)
    planner = Planner(domain, translator="fast-downward", translate_time_limit=0.001)
    with pytest.raises(PlanningError, match=r"translator out of time \(limit 0.001 s\)"):
        planner.plan((), init, goal)


def test_search_memory_limit():
    domain, init, goal = switches(20)  # a million states do not fit in 25 MB
    planner = Planner(domain, search="astar(blind())", memory_limit_mb=25)
    with pytest.raises(PlanningError, match=r"search out of memory \(limit 25 MB\)"):
        planner.plan((), init, goal)


def fake_binary(tmp_path: Path, script: str) -> Path:
    path = tmp_path / "downward"
    path.write_text(script)
    path.chmod(0o755)
    return path


def test_missing_corrupted_and_crashing_binaries(domain, tmp_path):
    init = initial_state(0)
    with pytest.raises(PlanningError, match="search binary not found: /nonexistent/downward"):
        Planner(domain, binary="/nonexistent/downward").plan(OBJECTS, init, GOAL)
    corrupted = fake_binary(tmp_path, "\x7fELF garbage")
    with pytest.raises(PlanningError, match="cannot run the Fast Downward search binary"):
        Planner(domain, binary=corrupted).plan(OBJECTS, init, GOAL)
    segfault = fake_binary(tmp_path, "#!/bin/sh\nkill -SEGV $$\n")
    with pytest.raises(PlanningError, match="crashed: killed by SIGSEGV"):
        Planner(domain, binary=segfault).plan(OBJECTS, init, GOAL)
    unsupported = fake_binary(tmp_path, "#!/bin/sh\necho 'no axioms here' >&2\nexit 34\n")
    with pytest.raises(PlanningError, match="unsupported.*: no axioms here"):
        Planner(domain, binary=unsupported).plan(OBJECTS, init, GOAL)
    silent = fake_binary(tmp_path, "#!/bin/sh\ncat > /dev/null\nexit 0\n")
    with pytest.raises(PlanningError, match="wrote no plan"):
        Planner(domain, binary=silent).plan(OBJECTS, init, GOAL)


def test_a_directory_the_search_cannot_use_is_one_error(domain, tmp_path, monkeypatch):
    """The planner's directory is unwritable (or gone): a PlanningError naming it, not an OSError."""
    planner = Planner(domain)
    gone = tmp_path / "gone"
    monkeypatch.setattr(planner.searches, "directory", lambda: str(gone))
    planner.prepare()  # errors are left to the plan
    assert planner.searches.spare is None
    with pytest.raises(PlanningError, match=f"cannot make the search's plan pipe in {gone}: No such file"):
        planner.plan(OBJECTS, initial_state(0), GOAL)


def test_validate_plan_rejects_bad_plans(domain, planners):
    problem = planners["direct"].problem_text(OBJECTS, initial_state(1), GOAL)
    text = domain_pddl(domain)
    skipped_door = [("reorient_1_to_0", "Gripper", "Workpiece"),
                    ("load", "Gripper", "Workpiece", "MachineDoor", "MachineJaws")]
    ok, reason = validate_plan(text, problem, skipped_door)
    assert not ok and reason.startswith("inapplicable action: load(gripper")
    ok, reason = validate_plan(text, problem, [("reorient_1_to_0", "Gripper", "Workpiece")])
    assert not ok and reason == "unsatisfied goals"
    assert validate_plan(text, problem, [("fly", "Gripper")]) == (False,
                                                                  "step 1: unknown action fly")


def test_unified_planning_engine_gives_a_plan_of_the_same_length(domain, planners):
    init = initial_state(7)
    problem = planners["direct"].problem_text(OBJECTS, init, GOAL)
    result = plan_with_unified_planning(domain_pddl(domain), problem, "fast-downward-opt")
    assert result.planner == "up:fast-downward-opt" and result.optimal
    assert result.length == 6
    assert validate_plan(domain_pddl(domain), problem, result.actions)[0]
    with pytest.raises(PlanningError, match="unified-planning engine 'no-such-engine'"):
        plan_with_unified_planning(domain_pddl(domain), problem, "no-such-engine")


def test_plans_map_back_to_the_original_spelling(domain, planners):
    result = planners["fast-downward"].plan(OBJECTS, initial_state(2), GOAL)
    # Fast Downward prints lower case; the result keeps the domain's and the config's spelling.
    assert "(reorient_2_to_0 gripper workpiece)" in result.raw_plan_text
    assert result.actions[0] == ("reorient_2_to_0", "Gripper", "Workpiece")


def test_no_files_left_in_the_working_directory(domain, planners, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    planners["direct"].plan(OBJECTS, initial_state(3), GOAL)
    assert os.listdir(tmp_path) == []


# --- the default path: the direct translator, its reused grounding, a search process started ahead ----------------


def test_auto_is_the_default_and_picks_direct_for_strips(domain):
    planner = Planner(domain)
    assert (planner.translator, planner.translator_fallback) == ("direct", None)


def test_auto_falls_back_to_fast_downward_and_says_why_for_what_direct_cannot_write(domain):
    """An action with a field beyond what the direct writer knows (here conditional effects) is not its."""
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class ActionWithCondition(Action):
        conditional_effects: tuple = ()

    load = domain.action("load")
    fields = {f.name: getattr(load, f.name) for f in dataclasses.fields(Action)}
    guarded = Domain(domain.name, domain.predicates, domain.constants,
                     tuple(ActionWithCondition(**fields, conditional_effects=(("p", "w"),)) if a is load else a
                           for a in domain.actions))
    planner = Planner(guarded)
    assert planner.translator == "fast-downward"
    assert planner.translator_fallback == "direct translator: action load has conditional effects (beyond STRIPS)"
    with pytest.raises(ConfigError, match="the direct translator cannot write this library: action load has "
                                          "conditional effects"):
        Planner(guarded, translator="direct")


def test_direct_grounds_once_per_object_set_and_sets_only_the_initial_state(domain, monkeypatch):
    from symbolctl.planning import translators

    calls = []
    real = translators.ground_library
    monkeypatch.setattr(translators, "ground_library", lambda *args: calls.append(args) or real(*args))
    planner = Planner(domain, translator="direct")
    lengths = [planner.plan(OBJECTS, initial_state(pose), GOAL).length for pose in sorted(POSE_SYMBOL)]
    assert lengths == [DISTANCE_TO_POSE_0[pose] + 3 for pose in sorted(POSE_SYMBOL)]
    assert len(calls) == 1
    planner.plan(OBJECTS + ("Spare",), initial_state(0), GOAL)  # another object set: grounded anew
    assert len(calls) == 2


def test_fast_downward_translations_are_kept_per_problem(domain, monkeypatch):
    from fast_downward.translate import main as translate_main

    planner = Planner(domain, translator="fast-downward")
    calls = []
    real = translate_main.pddl_to_sas
    monkeypatch.setattr(translate_main, "pddl_to_sas", lambda task: calls.append(1) or real(task))
    first = planner.plan(OBJECTS, initial_state(4), GOAL)
    again = planner.plan(OBJECTS, initial_state(4), GOAL)
    other = planner.plan(OBJECTS, initial_state(5), GOAL)
    assert first.actions == again.actions and other.length == DISTANCE_TO_POSE_0[5] + 3
    assert len(calls) == 2


def test_a_search_process_started_ahead_is_used_and_none_is_left_behind(domain, tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    planner = Planner(domain)
    planner.prepare()
    ahead = planner.searches.spare.proc
    assert ahead.poll() is None  # waiting for its task
    assert planner.plan(OBJECTS, initial_state(6), GOAL).length == DISTANCE_TO_POSE_0[6] + 3
    assert planner.searches.spare is None and ahead.wait(timeout=30) == 0  # it exits once its plan is returned
    planner.prepare()
    waiting = planner.searches.spare.proc
    planner.close()
    assert waiting.poll() is not None and os.listdir(tmp_path) == []
    planner.prepare()
    planner.searches.spare.proc.kill()  # a process that died while it waited is replaced, not reported
    planner.searches.spare.proc.wait()
    assert planner.plan(OBJECTS, initial_state(6), GOAL).length == DISTANCE_TO_POSE_0[6] + 3
    planner.close()  # waits for the search that returned its plan to exit
    assert os.listdir(tmp_path) == []


def test_a_waiting_search_process_reads_the_start_of_the_next_task_ahead(domain, tmp_path, monkeypatch):
    """The direct translator starts every task of an object set alike (its variables): the process started
    ahead is given that start while it waits. A task that starts otherwise (another object set) goes to a new
    process, whole."""
    import tempfile

    from symbolctl.planning.search_runner import SearchProcess

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    planner = Planner(domain, translator="direct")
    given = []
    real_run = SearchProcess.run
    monkeypatch.setattr(SearchProcess, "run",
                        lambda search, task, timeout: given.append((search.given, task)) or real_run(search, task,
                                                                                                     timeout))
    assert planner.plan(OBJECTS, initial_state(6), GOAL).length == DISTANCE_TO_POSE_0[6] + 3
    planner.prepare()
    ahead = planner.searches.spare
    start = ahead.given
    assert start.startswith(b"begin_version") and start.endswith(b"end_variable\n0\n")  # no mutex groups
    assert planner.plan(OBJECTS, initial_state(2), GOAL).length == DISTANCE_TO_POSE_0[2] + 3
    assert given[-1][0] == start and given[-1][1].startswith(start)  # the rest of it went to the same process
    planner.prepare()
    spare = planner.searches.spare
    with_spare = frozenset(initial_state(0)) | {("isAWorkpiece", "Spare")}
    assert planner.plan(OBJECTS + ("Spare",), with_spare, GOAL).length == DISTANCE_TO_POSE_0[0] + 3
    assert spare.proc.returncode is not None  # replaced: a new process, given the start of this task
    assert given[-1][0] != start and given[-1][1].startswith(given[-1][0])
    planner.close()
    assert os.listdir(tmp_path) == []


def test_a_plan_starts_no_thread_and_its_process_is_reaped_later(domain, tmp_path, monkeypatch):
    """The search that returned its plan is waited for at the next process start, or when the planner is closed
    or dropped: no thread per plan (starting one cost more than 1 ms of the plan's time)."""
    import gc
    import tempfile
    import threading

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    planner = Planner(domain)
    threads = threading.active_count()
    for pose in (6, 2, 4):
        time.sleep(0.5)  # the previous search has exited: it is reaped when the next process starts
        assert planner.plan(OBJECTS, initial_state(pose), GOAL).length == DISTANCE_TO_POSE_0[pose] + 3
        assert threading.active_count() == threads and len(planner.searches.finishing) == 1
    returned = [search.proc for search in planner.searches.finishing]
    del planner
    gc.collect()
    assert all(proc.returncode is not None for proc in returned) and os.listdir(tmp_path) == []


def test_a_plan_is_returned_once_written_not_when_the_search_exits(domain, tmp_path, monkeypatch):
    """`downward` closes the plan file, prints its cost, then prints statistics, frees and exits (as long as
    the search on these tasks): the plan is returned at the cost line; `close` waits for the exit. An anytime
    search (`iterated`) may write a better plan after the first, so it is waited for."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    slow_exit = fake_binary(tmp_path, "#!/bin/sh\ncat > /dev/null\nfor a; do plan=$a; done\n"  # the plan file, last
                                      "echo '; cost = 0 (unit cost)' > \"$plan\"\n"
                                      "echo '[t=0.001s, 1 KB] Plan cost: 0'\nsleep 2\nexit 0\n")
    for search, returns_before_exit in (("astar(lmcut())", True), ("iterated([astar(blind())])", False)):
        planner = Planner(domain, search=search, binary=slow_exit)
        start = time.perf_counter()
        assert planner.plan(OBJECTS, initial_state(0), GOAL).length == 0
        assert (time.perf_counter() - start < 1.5) == returns_before_exit, search
        planner.close()
        assert time.perf_counter() - start >= 2 and os.listdir(tmp_path / "tmp") == []


SCENE = """\
Gripper: {position: [0.4, -0.3, 0.45], orientation: [1, 0, 0, 0]}
Workpiece: {position: [0.4, -0.3, 0.06], orientation: %s}
MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}
MachineJaws: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}
"""


def shipped_task_planners(tmp_path):
    """TaskPlanners on the committed machine-tending library (one per translator), its goal, and the
    states of the 9 stable poses of the tuning examples."""
    import yaml

    from symbolctl.formats.config import load_config
    from symbolctl.formats.goal import load_goal
    from symbolctl.formats.skills import load_library
    from symbolctl.grounding.initial_state import initial_scene
    from symbolctl.planning.waypoints import TaskPlanner

    config = load_config(ROOT / "configs/machine_tending.yaml")
    library = load_library(ROOT / "domains/machine_tending")
    examples = yaml.safe_load((ROOT / "configs/machine_tending.examples.yaml").read_text())["examples"]
    states = []
    for i in range(9):
        pose = next(e for e in examples if e["name"] == f"Pose {i}")["scene"]["Workpiece"]["orientation"]
        (tmp_path / f"pose_{i}.yaml").write_text(SCENE % pose)
        states.append(initial_scene(tmp_path / f"pose_{i}.yaml", config)[0])
    planners = {t: TaskPlanner(library, config, translator=t) for t in ("auto", "fast-downward")}
    return planners, load_goal(ROOT / "configs/machine_tending.goal.yaml", config), states


def test_shipped_library_plans_as_short_as_with_fast_downwards_translator(tmp_path):
    planners, goal, states = shipped_task_planners(tmp_path)
    assert planners["auto"].planner.translator == "direct"
    for state in states:
        problem = planners["auto"].problem(state, goal)
        shortest = shortest_plan_length_bfs(planners["auto"].domain, problem.objects, problem.init, problem.goal)
        lengths = {t: p.plan(state, goal).length for t, p in planners.items()}
        assert lengths == {"auto": shortest, "fast-downward": shortest}
    for planner in planners.values():  # each plan started the next replan's search process
        assert planner.planner.searches.spare is not None
        planner.planner.close()
        assert planner.planner.searches.spare is None


def test_a_generated_100_pose_library_plans_as_short_as_with_fast_downwards_translator():
    """bench_plan's generator: a path through 100 poses to the loadable one, plus random arcs."""
    import random

    sys.path.insert(0, str(ROOT / "bench"))
    from bench_plan import ENTITIES as BENCH_ENTITIES
    from bench_plan import GOAL as BENCH_GOAL
    from bench_plan import initial_state as bench_initial_state
    from bench_plan import library, synthetic_edges

    domain = library(100, synthetic_edges(100, 150, random.Random(14)))
    direct, reference = Planner(domain), Planner(domain, translator="fast-downward")
    assert direct.translator == "direct"
    for pose in (99, 57, 23, 1):
        init = bench_initial_state(pose)
        shortest = shortest_plan_length_bfs(domain, BENCH_ENTITIES, init, BENCH_GOAL)
        assert direct.plan(BENCH_ENTITIES, init, BENCH_GOAL).length == shortest
        assert reference.plan(BENCH_ENTITIES, init, BENCH_GOAL).length == shortest
