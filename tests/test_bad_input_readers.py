"""Bad input to the YAML readers (config, examples, scene, goal, skill library, plan) and to learn/plan/replay.

Each finding of issue 9 has a test here; then a property-based suite mutates valid documents (wrong
types, missing and extra keys, NaN, huge numbers, deep nesting, unicode, cut or damaged text) and
asserts that a reader returns a value or raises a `SymbolctlError` (exit 2) whose message is one
line, names the file and is short: never another exception, never a hang.
"""

from __future__ import annotations

import copy
import functools
import json
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symbolctl.errors import ConfigError, SymbolctlError
from symbolctl.execution.replay import check_plan
from symbolctl.formats import pddl
from symbolctl.formats.config import MAX_BINS, Config, load_config
from symbolctl.formats.examples import load_examples
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import read_plan
from symbolctl.formats.skills import library_to_yaml, load_library
from symbolctl.grounding.initial_state import initial_scene
from symbolctl.inputs import MAX_ALIAS_NODES, MAX_DEPTH, load_yaml
from symbolctl.planning.waypoints import TaskPlanner
from symbolctl.tuning.report import tuning_report

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs/machine_tending.yaml"
LIBRARY = ROOT / "domains/machine_tending"
GOAL = ROOT / "configs/machine_tending.goal.yaml"
MAX_MESSAGE = 600  # characters of an error line, the file's path (under the tmp directory) included

SCENE = {
    "Gripper": {"position": [0.4, -0.3, 0.45], "orientation": [1.0, 0.0, 0.0, 0.0]},
    "Workpiece": {"position": [0.4, -0.3, 0.055], "orientation": [0.424832, -0.8562, -0.058823, 0.288061]},
    "MachineDoor": {"position": [0.35, 0.7, 0.35], "orientation": [0.0, 0.0, 0.0, 1.0]},
    "MachineJaws": {"position": [0.0, 0.6, 0.3], "orientation": [0.0, 0.0, 0.0, 1.0]},
}
BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 9)}]\n" for i in range(8))


@functools.cache
def config() -> Config:
    return load_config(CONFIG)


@functools.cache
def planner() -> TaskPlanner:
    return TaskPlanner(load_library(LIBRARY), config())


def write(path: Path, text: str | dict | list) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text if isinstance(text, str) else yaml.dump(text, Dumper=yaml.CSafeDumper, sort_keys=False,
                                                                   allow_unicode=True),
                    encoding="utf-8")
    return path


def expect_error(fn: Callable[[], Any], *needles: str) -> str:
    """`fn()` raises a one-line `SymbolctlError` (exit 2) containing every needle; its message."""
    with pytest.raises(SymbolctlError) as info:
        fn()
    message = str(info.value)
    assert info.value.exit_code == 2 and len(message.splitlines()) == 1 and len(message) <= MAX_MESSAGE, message
    for needle in needles:
        assert needle in message, message
    return message


def copy_library(directory: Path, skills: str | None = None, domain: str | None = None) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "skills.yaml").write_text(skills if skills is not None else (LIBRARY / "skills.yaml").read_text())
    (directory / "domain.pddl").write_text(domain if domain is not None else (LIBRARY / "domain.pddl").read_text())
    return directory


@functools.cache
def _committed_library_doc() -> dict:
    return yaml.load((LIBRARY / "skills.yaml").read_text(), Loader=yaml.CSafeLoader)


def library_doc() -> dict:
    """The committed skills.yaml as data (a copy to change)."""
    return copy.deepcopy(_committed_library_doc())


# --- 1. YAML --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("strict", [True, False])
def test_an_alias_bomb_is_refused_fast(tmp_path, strict) -> None:
    path = write(tmp_path / "bomb.yaml", BOMB)
    t0 = time.perf_counter()
    expect_error(lambda: load_yaml(path, strict=strict), "bomb.yaml:", f"more than {MAX_ALIAS_NODES:,} nodes")
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("strict", [True, False])
def test_a_recursive_alias_and_deep_nesting_are_refused(tmp_path, strict) -> None:
    expect_error(lambda: load_yaml(write(tmp_path / "r.yaml", "a: &a [1, *a]\n"), strict=strict),
                 "r.yaml:1:", "recursive alias")
    deep = write(tmp_path / "deep.yaml", "a: " + "[" * 500 + "]" * 500 + "\n")
    expect_error(lambda: load_yaml(deep), "deep.yaml:1:", f"more than {MAX_DEPTH} levels")


def test_aliases_within_the_cap_still_read(tmp_path) -> None:
    path = write(tmp_path / "ok.yaml", "pose: &p [0.1, 0.2, 0.3]\nagain: *p\n")
    assert load_yaml(path).data == {"pose": [0.1, 0.2, 0.3], "again": [0.1, 0.2, 0.3]}


def test_a_merge_key_is_a_clear_error(tmp_path) -> None:
    path = write(tmp_path / "scene.yaml", "base: &b {position: [0, 0, 0]}\nGripper:\n  <<: *b\n"
                 "  orientation: [0, 0, 0, 1]\n")
    expect_error(lambda: load_yaml(path), "scene.yaml:3:", "merge keys (<<) are not supported")


def test_duplicate_and_non_string_keys_name_the_file(tmp_path) -> None:
    dup = write(tmp_path / "cfg.yaml", CONFIG.read_text() + "name: again\n")
    expect_error(lambda: load_config(dup), f"{dup}:", "name: duplicate key")
    key = write(tmp_path / "scene.yaml", "? [Gripper]\n: {position: [0, 0, 0], orientation: [0, 0, 0, 1]}\n")
    expect_error(lambda: initial_scene(key, config()), f"{key}:1:", "keys must be plain scalars")


@pytest.mark.parametrize("strict", [True, False])
def test_a_nul_byte_is_one_line_naming_the_file(tmp_path, strict) -> None:
    path = write(tmp_path / "cfg.yaml", "version: 1\nname: a\x00b\n")
    expect_error(lambda: load_yaml(path, strict=strict), f"{path}:2:", "U+0000")


def test_a_bad_tagged_value_names_the_file(tmp_path) -> None:
    path = write(tmp_path / "cfg.yaml", "version: !!timestamp nope\n")
    expect_error(lambda: load_yaml(path), f"{path}:1:", "not a valid !!timestamp")


def test_a_huge_value_is_not_echoed_whole(tmp_path) -> None:
    text = CONFIG.read_text().replace("name: machine_tending", "name: " + "x" * 1_000_000)
    text = text.replace("{name: Gripper,", "{name: G" + "y" * 1_000_000 + "-,")
    expect_error(lambda: load_config(write(tmp_path / "cfg.yaml", text)), "cfg.yaml:")


# --- 2. Config ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("key", ["position_bins", "orientation_bins"])
@pytest.mark.parametrize("bins", [10**6, 10**9, 2**63, 10**30])
def test_bins_are_capped(tmp_path, key, bins) -> None:
    bins_of = {"position_bins": 1, "orientation_bins": 5, key: bins}
    text = CONFIG.read_text().replace("position_bins: 1, orientation_bins: 5}",
                                      f"position_bins: {bins_of['position_bins']}, "
                                      f"orientation_bins: {bins_of['orientation_bins']}}}", 1)
    assert str(bins) in text
    expect_error(lambda: load_config(write(tmp_path / "cfg.yaml", text)), "cfg.yaml:14:",
                 f"at most {MAX_BINS[key]} bins per axis")


def test_the_largest_bins_load(tmp_path) -> None:
    text = CONFIG.read_text().replace("position_bins: 1, orientation_bins: 5}",
                                      f"position_bins: {MAX_BINS['position_bins']}, "
                                      f"orientation_bins: {MAX_BINS['orientation_bins']}}}", 1)
    relation = load_config(write(tmp_path / "cfg.yaml", text)).relations[0]
    assert (relation.position_bins, relation.orientation_bins) == (100, 32)


@pytest.mark.parametrize("value", ["[Gripper]", "{a: 1}"])
@pytest.mark.parametrize("key", ["reference", "target"])
def test_a_relation_end_that_is_a_list_or_mapping_is_a_config_error(tmp_path, key, value) -> None:
    text = CONFIG.read_text().replace(f"{key}: {'Gripper' if key == 'reference' else 'Workpiece'},",
                                      f"{key}: {value},", 1)
    expect_error(lambda: load_config(write(tmp_path / "cfg.yaml", text)), "cfg.yaml:14:", "unknown entity")


def test_the_machine_tending_config_keeps_its_hash() -> None:
    assert config().hash == "59d5f4ed2892a23e"


# --- 3. Tuning tolerances -------------------------------------------------------------------------------


@pytest.mark.parametrize("option,value", [("--tolerance-mm", "nan"), ("--tolerance-mm", "-1"),
                                          ("--tolerance-deg", "nan"), ("--tolerance-deg", "inf")])
def test_bad_tolerances_are_refused(cli, option, value) -> None:
    code, _, err = cli(["evaluate-partition", CONFIG, option, value])
    assert code == 2 and err.count("\n") == 1 and option in err, err
    with pytest.raises(SymbolctlError):
        tuning_report(config(), **{option[2:].replace("-", "_"): float(value)})


# --- 4. Scenes, goals, plan --at ------------------------------------------------------------------------


def test_scene_errors_name_the_file(tmp_path) -> None:
    only_world = write(tmp_path / "world.yaml", {"WRF": SCENE["MachineDoor"]})
    expect_error(lambda: initial_scene(only_world, config()), f"{only_world}:", "no pose for entities")
    missing = write(tmp_path / "missing.yaml", {k: v for k, v in SCENE.items() if k != "MachineJaws"})
    expect_error(lambda: initial_scene(missing, config()), f"{missing}:", "no pose for entity MachineJaws")


@pytest.mark.parametrize("atom,needle", [("isInRelativePosition_0()", "takes 2 arguments, got 0"),
                                         ("isInRelativePosition_0(MachineJaws, Workpiece, WRF)",
                                          "takes 2 arguments, got 3"),
                                         ("isAWorkpiece(Workpiece, Gripper)", "takes 1 argument, got 2")])
def test_a_goal_atom_with_the_wrong_arguments_names_the_file(tmp_path, atom, needle) -> None:
    path = write(tmp_path / "goal.yaml", {"goal": [atom]})
    expect_error(lambda: load_goal(path, config()), f"{path}:2:", needle)


def test_a_goal_relation_that_is_not_a_pair_of_names(tmp_path) -> None:
    path = write(tmp_path / "goal.yaml", {"scene": SCENE, "relations": [[["MachineJaws"], "Workpiece"]]})
    expect_error(lambda: load_goal(path, config()), f"{path}:", "is not a relation")


@pytest.mark.parametrize("at", ["-1", "nan", "inf"])
def test_plan_at_must_be_a_time(tmp_path, cli, at) -> None:
    scene = write(tmp_path / "run.mcap", "not read: --at is checked first")
    code, _, err = cli(["plan", scene, "--at", at, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "p.yaml"])
    assert code == 2 and err.count("\n") == 1 and "run.mcap" in err and "--at" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


# --- 5. Skill library -----------------------------------------------------------------------------------


@pytest.mark.parametrize("old,new,needle", [
    ("kind: grasp\n", "kind: fly\n", "kind: must be one of waypoint, grasp, release, home"),
    ("gripper: close\n", "gripper: shut\n", "gripper: must be open, close or null"),
    ("position: [", "position: [.nan, ", "position: expected [x, y, z]"),
])
def test_a_malformed_skill_is_refused(tmp_path, old, new, needle) -> None:
    text = (LIBRARY / "skills.yaml").read_text()
    assert old in text
    lib = copy_library(tmp_path / "lib", skills=text.replace(old, new, 1))
    expect_error(lambda: load_library(lib), "skills.yaml:", needle)


def test_precondition_true_string_is_refused(tmp_path) -> None:
    doc = library_doc()
    doc["skills"][0]["precondition"] = "true"
    lib = copy_library(tmp_path / "lib", skills=yaml.dump(doc, Dumper=yaml.CSafeDumper, sort_keys=False))
    expect_error(lambda: load_library(lib), "skills.yaml:", "skills[0].precondition: must be a list of atoms")


@pytest.mark.parametrize("field,value,needle", [
    ("position", [float("nan"), 0, 0], "each finite"), ("position", [float("inf"), 0, 0], "each finite"),
    ("orientation", [0, 0, 0, 0], "zero quaternion"), ("orientation", [0, 0, 1], "a quaternion")])
def test_a_waypoint_that_is_not_a_pose_is_refused(tmp_path, field, value, needle) -> None:
    doc = library_doc()
    doc["skills"][1]["waypoints"][0][field] = value
    lib = copy_library(tmp_path / "lib", skills=yaml.dump(doc, Dumper=yaml.CSafeDumper, sort_keys=False))
    expect_error(lambda: load_library(lib), "skills.yaml:", f"skills[1].waypoints[0].{field}", needle)


def test_skills_null_or_a_truncated_file_is_bad_input_not_no_plan(tmp_path, cli) -> None:
    text = (LIBRARY / "skills.yaml").read_text()
    for name, skills in [("null", text[:text.index("skills:")] + "skills: null\n"),
                         ("half", text[:len(text) // 2]),
                         ("cut_at_a_skill", text[:text.index("- name:", len(text) // 2)])]:
        lib = copy_library(tmp_path / name, skills=skills)
        code, _, err = cli(["plan", tmp_path / "scene.yaml", "-l", lib, "-g", GOAL, "-c", CONFIG,
                            "-o", tmp_path / name / "plan.yaml"])
        assert code == 2 and err.count("\n") == 1 and str(lib) in err, (name, err)


def test_duplicate_skill_names_name_the_file(tmp_path) -> None:
    doc = library_doc()
    doc["skills"][1]["name"] = doc["skills"][0]["name"].upper()
    lib = copy_library(tmp_path / "lib", skills=yaml.dump(doc, Dumper=yaml.CSafeDumper, sort_keys=False))
    expect_error(lambda: load_library(lib), "skills.yaml:", "skills[1].name: duplicate skill name",
                 "(first at skills[0])")


@pytest.mark.parametrize("domain", ["", "(define (domain garbage))\n", None])
def test_domain_pddl_must_be_the_one_skills_yaml_gives(tmp_path, domain) -> None:
    lib = copy_library(tmp_path / "lib", domain=domain if domain is not None else
                       (LIBRARY / "domain.pddl").read_text().replace("isAGripper", "isAGrip"))
    expect_error(lambda: load_library(lib), "domain.pddl", "regenerate with learn-skill")
    (lib / "domain.pddl").unlink()
    expect_error(lambda: load_library(lib), "domain.pddl: no such file")


def test_the_committed_library_reads_and_round_trips() -> None:
    lib = load_library(LIBRARY)
    assert library_to_yaml(lib) == (LIBRARY / "skills.yaml").read_text()
    assert pddl.domain_pddl(lib.domain()) == (LIBRARY / "domain.pddl").read_text()


# --- 6. Learning ----------------------------------------------------------------------------------------


def trace_lines(events: list[dict], config_hash: str | None = None) -> str:
    header = {"format": "symbolctl-trace", "version": 1,
              "config": {"name": "machine_tending", "hash": config_hash or config().hash},
              "sources": ["demo.mcap"], "topics": ["/tf"], "time_range": [0, 4_000_000_000],
              "entities": [e.name for e in config().entities]}
    pose = {"position": [0.4, -0.3, 0.45], "orientation": [1.0, 0.0, 0.0, 0.0]}
    records = [{"t": 0, "type": "state", "atoms": []}]
    for k, event in enumerate(events):
        records.append({"t": (k + 1) * 1_000_000_000, "type": "event", "atoms": [],
                        "poses": {"Gripper": pose, "Workpiece": pose}, **event})
    # "1e999" is written as a number: JSON has no NaN, but 1e999 reads as infinity.
    return "\n".join(json.dumps(r).replace('"1e999"', "1e999") for r in [header, *records]) + "\n"


@pytest.mark.parametrize("events,line,needle", [
    ([{"event": "start", "argument": ""}, {"event": "stop", "argument": None}], 3, "has no skill name"),
    ([{"event": "start", "argument": "pick"},
      {"event": "grasp", "argument": None, "poses": {"Gripper": {"position": ["1e999", 0, 0],
                                                                 "orientation": [0, 0, 0, 1]}}},
      {"event": "stop", "argument": None}], 4, "pose of Gripper is not finite"),
    ([{"event": "start", "argument": "pick"},
      {"event": "waypoint", "argument": None, "poses": {"Gripper": {"position": [0, 0, 0],
                                                                    "orientation": [0, 0, 0, 0]}}},
      {"event": "stop", "argument": None}], 4, "pose of Gripper has a zero quaternion"),
    ([{"event": "start", "argument": "pick", "poses": {"Robot": {"position": [0, 0, 0],
                                                                 "orientation": [0, 0, 0, 1]}}},
      {"event": "stop", "argument": None}], 3, "pose of 'Robot', which is not an entity"),
])
def test_learn_skill_refuses_a_bad_trace_event_with_file_and_line(tmp_path, cli, events, line, needle) -> None:
    trace = tmp_path / "demo.jsonl"
    trace.write_text(trace_lines(events).replace("\n", "\n\n", 1))  # a blank line: lines still count right
    code, _, err = cli(["learn-skill", trace, "-c", CONFIG, "-o", tmp_path / "lib"])
    assert code == 2 and err.count("\n") == 1 and f"{trace}:{line + 1}:" in err and needle in err, err
    assert not (tmp_path / "lib").exists()


@pytest.mark.parametrize("rest_s", ["0", "-1", "nan"])
def test_rest_s_must_be_positive(tmp_path, cli, rest_s) -> None:
    trace = write(tmp_path / "demo.jsonl", trace_lines([]))
    code, _, err = cli(["learn-skill", trace, "-c", CONFIG, "--segmenter", "rests", "--rest-s", rest_s,
                        "-o", tmp_path / "lib"])
    assert code == 2 and err.count("\n") == 1 and "--rest-s must be a positive number" in err, err


def test_a_plan_never_holds_non_finite_numbers(tmp_path) -> None:
    from symbolctl.planning.waypoints import waypoint_plan

    lib = load_library(LIBRARY)
    tp = TaskPlanner(lib, config())
    state, poses = initial_scene(write(tmp_path / "scene.yaml", SCENE), config())
    goal = load_goal(GOAL, config())
    result = tp.plan(state, goal)
    poses["Workpiece"] = (poses["Workpiece"][0] * math.nan, poses["Workpiece"][1])
    expect_error(lambda: waypoint_plan(tp, result, state, goal, poses), "not finite")


# --- 7. Replay ------------------------------------------------------------------------------------------


def plan_doc(**changes: Any) -> dict:
    doc = {"format": "symbolctl-plan", "version": 1, "config": {"name": "machine_tending", "hash": config().hash},
           "library": str(LIBRARY), "goal": [["isInRelativePosition_42", "WRF", "MachineDoor"]],
           "steps": [{"skill": "close_door", "arguments": ["MachineDoor"]}]}
    doc.update(changes)
    return doc


@pytest.mark.parametrize("changes,needle", [
    ({"config": {"name": "other", "hash": "0123456789abcdef"}}, "made with config 'other'"),
    ({"steps": [{"skill": "no_such_skill", "arguments": ["Gripper"]}]}, "steps[0]: the library has no skill"),
    ({"steps": [{"skill": "close_door", "arguments": ["Gripper", "MachineDoor"]}]},
     "has 1 parameters, the step gives 2 arguments"),
])
def test_replay_checks_the_plan_against_config_and_library(tmp_path, cli, changes, needle) -> None:
    assert any(s.name == "close_door" for s in planner().library.skills)
    plan = write(tmp_path / "plan.yaml", plan_doc(**changes))
    code, _, err = cli(["replay", plan, "-c", CONFIG])
    assert code == 2 and err.count("\n") == 1 and str(plan) in err and needle in err, err


# --- 8. Property-based: mutated documents ---------------------------------------------------------------

HUGE = [10**30, 2**63, -(2**63), 10**6, -1, 0, 1e308, -1e308, 5e-324]
LEAVES = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.sampled_from(HUGE),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["", "x" * 100_000, "Gripper", "WRF", "ünï\u2028cödé", "\t", "true", "?n0", "- a", "&a *a"]))
VALUES = st.recursive(LEAVES, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                      st.dictionaries(st.text(max_size=8), inner, max_size=3)),
                      max_leaves=8) | st.builds(lambda: functools.reduce(lambda acc, _: [acc], range(150), []))


def key_paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path into `doc`, down to the depth of the documents mutated (not into a deep value)."""
    out = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for key, value in items:
        out.append(prefix + (key,))
        if len(prefix) < 6:
            out.extend(key_paths(value, prefix + (key,)))
    return out


@st.composite
def mutated(draw, doc: Any) -> Any:
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.integers(1, 3))):
        paths = key_paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = functools.reduce(lambda node, key: node[key], path[:-1], doc)
        operation = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if operation == "replace":
            parent[path[-1]] = draw(VALUES)
        elif operation == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(max_size=8) | st.sampled_from(["name", "extra", "<<"]))] = draw(VALUES)
        else:
            parent.append(draw(VALUES))
    return doc


@st.composite
def damaged_text(draw, text: str) -> str:
    """The text cut short, or with a character inserted (NUL, an alias, a tab...), or an alias bomb appended."""
    operation = draw(st.sampled_from(["cut", "insert", "bomb"]))
    at = draw(st.integers(0, len(text)))
    if operation == "cut":
        return text[:at]
    if operation == "bomb":
        return text + BOMB.replace("a:", "zz:")
    return text[:at] + draw(st.sampled_from(["\x00", "\x07", "*a", "&a ", "\t", ": ", "- ", "<<: ", "{", "'",
                                             "\ufeff", "\u2028", "!!python/name:os.system "])) + text[at:]


def config_doc() -> dict:
    return yaml.safe_load(CONFIG.read_text())


def examples_doc() -> dict:
    doc = yaml.safe_load((ROOT / "configs/machine_tending.examples.yaml").read_text())
    return {**doc, "examples": doc["examples"][:2]}


def small_library_doc() -> dict:
    doc = library_doc()
    return {**doc, "skills": doc["skills"][:2]}


@functools.cache
def small_domain_text() -> str:
    lib = load_library(LIBRARY)
    lib.skills = lib.skills[:2]
    return pddl.domain_pddl(lib.domain())


def read_library(path: Path) -> Any:
    # domain.pddl is what the unmutated library gives: a mutation must be caught in skills.yaml, or match it.
    (path.parent / "domain.pddl").write_text(small_domain_text())
    return load_library(path.parent)


def read_plan_and_check(path: Path) -> Any:
    check_plan(read_plan(path), planner())


READERS: dict[str, tuple[Callable[[], Any], Callable[[Path], Any]]] = {
    "config": (config_doc, load_config),
    "examples": (examples_doc, lambda p: load_examples(p, config())),
    "scene": (lambda: SCENE, lambda p: initial_scene(p, config())),
    "goal": (lambda: yaml.safe_load(GOAL.read_text()), lambda p: load_goal(p, config())),
    "goal_scene": (lambda: {"scene": SCENE, "relations": [["WRF", "MachineDoor"]]},
                   lambda p: load_goal(p, config())),
    "skills": (small_library_doc, read_library),
    "plan": (plan_doc, read_plan_and_check),
}
SUITE = settings(max_examples=25, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def assert_clean(reader: Callable[[Path], Any], path: Path) -> None:
    """The reader returns, or fails with one short line naming the file: nothing else, and not slowly."""
    t0 = time.perf_counter()
    try:
        reader(path)
    except SymbolctlError as exc:
        message = str(exc)
        assert exc.exit_code == 2, message
        assert len(message.splitlines()) == 1 and "\n" not in message, message
        assert len(message) <= MAX_MESSAGE, message[:200]
        assert str(path.parent) in message, message
    assert time.perf_counter() - t0 < 10, "a reader took more than 10 s"


def _file_name(name: str) -> str:
    return "skills.yaml" if name == "skills" else f"{name}.yaml"


@pytest.mark.parametrize("name", list(READERS))
def test_valid_documents_read(name) -> None:
    make, reader = READERS[name]
    with tempfile.TemporaryDirectory() as tmp:
        reader(write(Path(tmp) / _file_name(name), make()))


@pytest.mark.parametrize("name", list(READERS))
@SUITE
@given(data=st.data())
def test_mutated_documents_are_read_or_refused_cleanly(name, data) -> None:
    make, reader = READERS[name]
    doc = data.draw(mutated(make()))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / _file_name(name)
        try:
            write(path, doc)
        except (yaml.YAMLError, ValueError):  # PyYAML cannot write it (e.g. an int too long for str)
            return
        assert_clean(reader, path)


@pytest.mark.parametrize("name", list(READERS))
@SUITE
@given(data=st.data())
def test_damaged_text_is_read_or_refused_cleanly(name, data) -> None:
    make, reader = READERS[name]
    text = yaml.safe_dump(make(), sort_keys=False)
    with tempfile.TemporaryDirectory() as tmp:
        path = write(Path(tmp) / _file_name(name), data.draw(damaged_text(text)))
        assert_clean(reader, path)


# The CLI, in process, on a few such files: exit 2 and one line on stderr.
CLI_CASES = {
    "config bomb": ("config", lambda: CONFIG.read_text() + BOMB.replace("a:", "zz:")),
    "config nul": ("config", lambda: CONFIG.read_text().replace("name: machine", "name: ma\x00chine")),
    "config merge": ("config", lambda: CONFIG.read_text() + "x: &x {a: 1}\ny: {<<: *x}\n"),
    "scene bomb": ("scene", lambda: yaml.safe_dump(SCENE) + BOMB.replace("a:", "zz:")),
    "scene merge": ("scene", lambda: "p: &p {position: [0, 0, 0], orientation: [0, 0, 0, 1]}\nGripper: {<<: *p}\n"),
    "goal three arguments": ("goal", lambda: "goal: [isInRelativePosition_0(MachineJaws, Workpiece, WRF)]\n"),
    "skills bomb": ("skills", lambda: (LIBRARY / "skills.yaml").read_text() + BOMB.replace("a:", "zz:")),
    "plan nan pose": ("plan", lambda: yaml.safe_dump(plan_doc(initial_poses={"Workpiece": {
        "position": [math.nan, 0, 0], "orientation": [0, 0, 0, 1]}}))),
}


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_the_cli_refuses_bad_files_in_one_line(tmp_path, cli, case) -> None:
    kind, make_text = CLI_CASES[case]
    files = {"config": CONFIG, "scene": write(tmp_path / "scene.yaml", SCENE), "goal": GOAL, "skills": LIBRARY}
    if kind == "skills":
        files["skills"] = copy_library(tmp_path / "lib", skills=make_text())
        bad = files["skills"] / "skills.yaml"
    else:
        bad = files[kind] = write(tmp_path / f"bad_{kind}.yaml", make_text())
    if kind == "config":
        args = ["evaluate-partition", bad]
    elif kind == "plan":
        args = ["replay", bad, "-c", CONFIG]
    else:
        args = ["plan", files["scene"], "-l", files["skills"], "-g", files["goal"], "-c", files["config"],
                "-o", tmp_path / "out" / "plan.yaml"]
    code, _, err = cli(args)
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ") and str(bad) in err, err
    assert not (tmp_path / "out").exists()


def test_a_partition_that_is_not_a_name_is_a_config_error(tmp_path: Path) -> None:
    """Found by the mutated-documents property above: a list as the partition gave TypeError."""
    text = (ROOT / "configs/machine_tending.yaml").read_text()
    bad = tmp_path / "cfg.yaml"
    bad.write_text(text.replace("orientation_partition: stretched-adjusted", "orientation_partition: []"))
    with pytest.raises(ConfigError, match=r"cfg.yaml:\d+: orientation_partition: unknown partition \[\]"):
        load_config(bad)
