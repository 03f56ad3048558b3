"""Bad input on the surface added since issue 9: cells, demonstration scripts, JSON and ROS 1 channels, URDFs and
extreme numbers (issue 24).

Each of the issue's 16 findings has a test here, named after its number; then a property suite mutates the
kitting cell and its script (wrong types, extreme values, dangling references) and asserts that every outcome is
a valid result, or a `SymbolctlError` (exit 2) of one line naming the file: never another exception.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import io
import json
import math
import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from fixtures_mcap import CELL_CONFIG, Ros1Log, Ros2JsonLog, ros_tf_message, write_config
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType

from symbolctl.errors import ConfigError, SymbolctlError
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.formats.script import load_script
from symbolctl.formats.skills import load_library
from symbolctl.inputs import MAX_FILE_BYTES
from symbolctl.sim.ik import IkResult
from symbolctl.sim.model import build_model
from symbolctl.sim.simulator import Simulator, ik_residual
from symbolctl.values import MAX_SCRIPT_STEPS

ROOT = Path(__file__).resolve().parents[1]
KITTING = ROOT / "demos/kitting"
CELL = KITTING / "cell.yaml"
SCRIPT = KITTING / "scripts/move_wp1_a1_b1.yaml"
KITTING_CONFIG = KITTING / "kitting.yaml"
MT_CONFIG = ROOT / "configs/machine_tending.yaml"
MT_LIBRARY = ROOT / "domains/machine_tending"
SCENE = """\
Gripper: {position: [0.4, -0.3, 0.45], orientation: [1.0, 0.0, 0.0, 0.0]}
Workpiece: {position: [0.4, -0.3, 0.055], orientation: [0.424832, -0.8562, -0.058823, 0.288061]}
MachineDoor: {position: [0.35, 0.7, 0.35], orientation: [0.0, 0.0, 0.0, 1.0]}
MachineJaws: {position: [0.0, 0.6, 0.3], orientation: [0.0, 0.0, 0.0, 1.0]}
"""
T0 = 1_000_000_000
Q = (0.0, 0.0, 0.0, 1.0)


def one_line_error(code: int, err: str, *needles: str) -> None:
    """Exit 2 and exactly one line on stderr, an `error:` naming every needle, no traceback, no warning."""
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err
    assert "Warning" not in err and "--debug" not in err, err  # not the catch-all of an unexpected exception
    for needle in needles:
        assert needle in err, (needle, err)


def edited(tmp_path: Path, source: Path, old: str, new: str, name: str | None = None) -> Path:
    text = source.read_text()
    assert old in text, old
    path = tmp_path / (name or source.name)
    path.write_text(text.replace(old, new, 1))
    return path


def record(cli, tmp_path: Path, script: Path = SCRIPT, cell: Path = CELL) -> tuple[int, str, str, Path]:
    out = tmp_path / "out" / "demo.mcap"
    code, stdout, err = cli(["sim", "record", script, "--cell", cell, "-o", out])
    return code, stdout, err, out


# --- 1, 2: hangs and blow-ups ---------------------------------------------------------------------------------

@pytest.mark.parametrize("old,new,field", [
    ("seed: 0\n", "seed: 0\ndwell_s: 1.0e+9\n", "dwell_s"),
    ("      - scan_pose", "      - wait: 1.0e+9\n      - scan_pose", "segments[0].steps[9].wait"),
    ("      - scan_pose", "      - wait: 1.0e+300\n      - scan_pose", "segments[0].steps[9].wait"),
    ("      - scan_pose", "      - wait: .inf\n      - scan_pose", "segments[0].steps[9].wait"),
    ("      - scan_pose", "      - wait: -1\n      - scan_pose", "segments[0].steps[9].wait"),
    # each wait within the hour, but not their sum
    ("      - scan_pose", "      - wait: 3000\n      - wait: 3000\n      - scan_pose", "segments[0]: the script waits"),
])
def test_1_a_huge_wait_or_dwell_is_refused_before_recording(cli, tmp_path, old, new, field) -> None:
    code, stdout, err, out = record(cli, tmp_path, edited(tmp_path, SCRIPT, old, new))
    one_line_error(code, err, "move_wp1_a1_b1.yaml:", field)
    assert not (tmp_path / "out").exists() and stdout == ""


def test_1_a_recording_stops_at_the_limit_of_simulated_time(cli, tmp_path, monkeypatch) -> None:
    # Moves take simulated time too, so the recording itself is bounded. The limit is lowered to 3 s here (the
    # script simulates 5.2 s): an hour takes minutes of recording.
    import symbolctl.sim.perform

    monkeypatch.setattr(symbolctl.sim.perform, "MAX_DURATION_S", 3.0)
    code, _, err, _ = record(cli, tmp_path)
    one_line_error(code, err, "move_wp1_a1_b1.yaml:", "the recording passes 3 s of simulated time (the limit)")
    assert not (tmp_path / "out").exists()


def test_2_a_script_over_the_size_limit_is_refused_before_it_is_read(cli, tmp_path) -> None:
    big = tmp_path / "big.yaml"
    big.write_text(SCRIPT.read_text() + "#" * MAX_FILE_BYTES + "\n")
    code, _, err, _ = record(cli, tmp_path, big)
    one_line_error(code, err, f"{big}:1:", "more than the 10,000,000 bytes")
    assert not (tmp_path / "out").exists()


def test_2_a_yaml_file_of_millions_of_values_is_refused_before_they_are_built(cli, tmp_path) -> None:
    # 9.8 MB, under the size limit, of 4.9 million values: parsed, 2.4 GB and 141 s before the limit on values
    big = edited(tmp_path, SCRIPT, "seed: 0", "seed: [" + "0," * 4_900_000 + "0]")
    code, _, err, _ = record(cli, tmp_path, big)
    one_line_error(code, err, f"{big}:4: more than 300,000 values in the file (the limit)")


def test_2_a_script_of_more_than_the_limit_of_steps_is_refused(tmp_path) -> None:
    steps = "      - grasp\n" * MAX_SCRIPT_STEPS  # bare steps: the cheapest to read (3 s for these 10^5)
    path = edited(tmp_path, SCRIPT, "      - scan_pose", steps + "      - scan_pose")
    with pytest.raises(ConfigError, match=r"segments\[0\]\.steps: more than 100,000 steps in the script"):
        load_script(path, cell())


# --- 3, 6, 7: cells -----------------------------------------------------------------------------------------

@functools.cache
def cell():
    return load_cell(CELL)


@pytest.mark.parametrize("old,new,field", [
    ("box: [0.04, 0.04, 0.03]", "box: [1.0e+300, 0.04, 0.03]", "objects.wp1.box"),                    # 3
    ("box: [0.04, 0.04, 0.03]", "box: [1.0e-300, 0.04, 0.03]", "objects.wp1.box"),
    ("min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0]",                                                 # 6
     "min: [-1.0e+160, -1.0e+160, -1.0e+160], max: [1.0e+160, 1.0e+160, 1.0e+160]", "fixtures.table.boxes[0].min"),
    ("min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0]", "min: [-1.0e+20, -1, -1], max: [1.0e+20, 1, 0]",
     "fixtures.table.boxes[0].min"),
    ("position: [0.45, 0.0, 0.45]", "position: [0.45, 0.0, 1.0e+300]", "arm.scan_pose.position"),     # 15
    ("collision: {margin: 0.001}", "collision: {margin: 1.0e+300}", "collision.margin"),
    ("rotvec_deg: [0, 0, 0]", "rotvec_deg: [1.0e+300, 0, 0]", "objects.wp1.stable_poses[0].rotvec_deg"),
])
def test_3_6_15_extreme_cell_values_are_refused_with_their_line(cli, tmp_path, old, new, field) -> None:
    bad = edited(tmp_path, CELL, old, new)
    code, _, err, _ = record(cli, tmp_path, cell=bad)
    one_line_error(code, err, f"{bad}:", field, "each finite" if "[" in new else "")
    assert not (tmp_path / "out").exists()


def test_3_replay_and_replay_physics_refuse_the_cell_too(cli, tmp_path) -> None:
    scene, goal = tmp_path / "scene.yaml", tmp_path / "goal.yaml"
    scene.write_text(SCENE)
    goal.write_text('goal: ["isInRelativePosition_42(WRF, MachineDoor)"]\n')
    plan = tmp_path / "plan.yaml"
    code, _, err = cli(["plan", scene, "-l", MT_LIBRARY, "-g", goal, "-c", MT_CONFIG, "-o", plan])
    assert code == 0, err
    bad = edited(tmp_path, ROOT / "symbolctl/sim/assets/cell.yaml", "box: [0.06, 0.04, 0.03]",
                 "box: [1.0e+300, 0.04, 0.03]")
    for physics in ([], ["--physics"]):
        code, _, err = cli(["replay", plan, "-c", MT_CONFIG, "--cell", bad, *physics])
        one_line_error(code, err, f"{bad}:", "objects.workpiece.box")


def test_6_the_largest_fixture_allowed_still_collides(cli, tmp_path) -> None:
    # A 2 km table whose top is 0.5 m above the arm's base: every link is inside it.
    bad = edited(tmp_path, CELL, "min: [-1.2, -1.2, -0.04], max: [1.2, 1.2, 0.0]",
                 "min: [-1000, -1000, -1], max: [1000, 1000, 0.5]")
    code, _, err, _ = record(cli, tmp_path, cell=bad)
    one_line_error(code, err, "hits table")


def test_7_allowed_pairs_must_name_bodies_or_geoms(cli, tmp_path) -> None:
    bad = edited(tmp_path, CELL, "collision: {margin: 0.001}",
                 "collision: {margin: 0.001, allowed: [[ghost, phantom]]}")
    code, _, err, _ = record(cli, tmp_path, cell=bad)
    one_line_error(code, err, f"{bad}:15: collision.allowed[0]: no body or geom 'ghost'", "link6", "wp1")
    # names of the cell and of the arm are known
    good = edited(tmp_path, CELL, "collision: {margin: 0.001}", "collision: {margin: 0.001, allowed: [[link6, "
                  "tray_a_plate], [wp1, wp1_shape]]}", "good.yaml")
    build_model(load_cell(good))


# --- 4, 8, 13, 14: JSON and ROS 1 channels, URDFs ------------------------------------------------------------

def _json_log(path: Path, bad: Callable[[dict], None] | None = None) -> Path:
    """A JSON log of the cell config's frames, message 5 of /tf edited by `bad`."""
    with Ros2JsonLog(path) as log:
        for k in range(10):
            t = T0 + k * 50_000_000
            msg = {"transforms": [ros_tf_message("world", "tcp", [0.1, 0, 0.3], Q, t),
                                  ros_tf_message("world", "workpiece", [0.2, 0, 0.1], Q, t),
                                  ros_tf_message("world", "door_marker", [0.3, 0, 0.1], Q, t)]}
            if bad is not None and k == 5:
                bad(msg)
            log.write("/tf", "tf2_msgs/msg/TFMessage", t, msg)
    return path


def _set(path: str, value: Any) -> Callable[[dict], None]:
    def edit(msg: dict) -> None:
        *parents, last = path.split(".")
        node = msg["transforms"][0]
        for key in parents:
            node = node[key]
        node[last] = value
    return edit


@pytest.mark.parametrize("field,value,problem", [
    ("header.frame_id", ["a"], "expected a string (ROS string), got an array"),                 # 4
    ("header.stamp.sec", 10**30, "expected an integer that fits ROS int32, got 1000000000000000000000000000000"),
    ("header.stamp.nanosec", -1, "expected an integer that fits ROS uint32, got -1"),
    ("transform.translation.x", True, "expected a number (ROS float64), got a boolean"),          # 8
    ("transform.translation.x", "1.0", "expected a number (ROS float64), got a string"),
    ("child_frame_id", 5, "expected a string (ROS string), got 5"),
    ("transform.rotation", None, "expected an object, got null"),
])
def test_4_8_json_fields_have_the_json_schema_types_of_their_ros_types(cli, tmp_path, field, value, problem) -> None:
    path = _json_log(tmp_path / "bad.mcap", _set(field, value))
    out = tmp_path / "out.jsonl"
    code, _, err = cli(["ground", path, "-c", write_config(tmp_path, CELL_CONFIG), "-o", out])
    one_line_error(code, err, f"{path}: cannot decode a tf2_msgs/msg/TFMessage message on /tf at log time "
                   f"{T0 + 5 * 50_000_000} ns: transforms[0].{field}: {problem}")
    assert err.count(str(path)) == 1 and not out.exists()


def test_4_a_json_translation_beyond_a_kilometre_is_refused(cli, tmp_path) -> None:
    path = _json_log(tmp_path / "far.mcap", _set("transform.translation.x", 1e300))
    code, _, err = cli(["ground", path, "-c", write_config(tmp_path, CELL_CONFIG), "-o", tmp_path / "o.jsonl"])
    one_line_error(code, err, "translation beyond ±1000 m on /tf for 'world' → 'tcp'")


def test_8_a_valid_json_log_still_grounds(cli, tmp_path) -> None:
    code, _, err = cli(["ground", _json_log(tmp_path / "ok.mcap"), "-c", write_config(tmp_path, CELL_CONFIG), "-o",
                        tmp_path / "ok.jsonl"])
    assert code == 0 and err == "", err


def test_13_the_chain_limit_names_the_log_once(cli, tmp_path) -> None:
    chain = [("world", "f1", (0.001, 0.0, 0.0), Q)] + [(f"f{k}", f"f{k + 1}", (0.001, 0.0, 0.0), Q)
                                                        for k in range(1, 1100)]
    path = tmp_path / "deep.mcap"
    with Ros2JsonLog(path) as log:
        log.tf_static(T0, chain + [("f1100", "tcp", (0, 0, 0), Q), ("world", "workpiece", (0.6, 0.1, 0.2), Q),
                                   ("world", "door_marker", (0.9, 0.2, 0.8), Q)])
        log.tf(T0, [("world", "tick", (0, 0, 0), Q)])
    code, _, err = cli(["ground", path, "-c", write_config(tmp_path, CELL_CONFIG), "-o", tmp_path / "o.jsonl"])
    one_line_error(code, err, "more than 1,000 frames deep (the limit)")
    assert err.count("deep.mcap") == 1, err


@pytest.mark.parametrize("case", ["tf cycle", "rate limit"])
def test_13_other_tree_and_rate_errors_name_the_log_once(cli, tmp_path, case) -> None:
    path, args = tmp_path / "log.mcap", []
    if case == "tf cycle":
        with Ros2JsonLog(path) as log:
            for k in range(10):
                log.tf(T0 + k * 50_000_000, [("world", "a", (0.1, 0, 0), Q), ("a", "b", (0.1, 0, 0), Q),
                                             ("b", "a", (0.1, 0, 0), Q), ("b", "tcp", (0.1, 0, 0), Q),
                                             ("world", "workpiece", (0.2, 0, 0), Q),
                                             ("world", "door_marker", (0.3, 0, 0), Q)])
    else:
        _json_log(path)
        args = ["--rate", "1e9"]
    code, _, err = cli(["ground", path, "-c", write_config(tmp_path, CELL_CONFIG), "-o", tmp_path / "o.jsonl", *args])
    one_line_error(code, err, "cycle" if case == "tf cycle" else "evaluation instants (the limit)")
    assert err.count("log.mcap") == 1, err


URDF = """<robot name="r">
  <joint name="j1" type="revolute"><parent link="world"/><child link="l1"/><axis xyz="0 0 1"/>
    <origin xyz="{xyz}"/></joint>
  <joint name="j2" type="fixed"><parent link="l1"/><child link="tcp"/><origin rpy="{rpy}"/></joint>
</robot>"""


@pytest.mark.parametrize("xyz,rpy,needle", [
    ("0 0 1e300", "0 0 0", "URDF joint 'j1': origin xyz '0 0 1e300' is not 3 finite numbers within ±1000 m"),
    ("0 0 0.1", "0 0 1e30", "URDF joint 'j2': origin rpy '0 0 1e30' is not 3 finite numbers within ±6.28319 rad"),
])
def test_13_a_urdf_follows_the_same_rules(cli, tmp_path, xyz, rpy, needle) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(URDF.format(xyz=xyz, rpy=rpy))
    path = tmp_path / "joints.mcap"
    with Ros2JsonLog(path) as log:
        for k in range(10):
            t = T0 + k * 50_000_000
            log.joint_state(t, ["j1"], [0.1 * k])
            log.tf(t, [("world", "workpiece", (0.2, 0, 0), Q), ("world", "door_marker", (0.3, 0, 0), Q)])
    code, _, err = cli(["ground", path, "--urdf", urdf, "-c", write_config(tmp_path, CELL_CONFIG), "-o",
                        tmp_path / "o.jsonl"])
    one_line_error(code, err, needle, str(urdf))


def test_14_a_garbage_ros1_string_prints_nothing_of_mcap_ros1(tmp_path, capfd) -> None:
    from mcap_ros1.writer import Writer

    from symbolctl.cli import main

    path = tmp_path / "ros1.mcap"
    log = Ros1Log(path)
    log.file.seek(0)
    log.file.truncate()
    log.w = Writer(log.file, compression=CompressionType.NONE, enable_crcs=False)  # so the bytes can be edited
    for k in range(10):
        log.tf(T0 + k * 50_000_000, [("world", "tcp", (0.1, 0, 0), Q), ("world", "door_marker", (0.3, 0, 0), Q),
                                     ("world", "wrkpiece" if k == 3 else "workpiece", (0.2, 0, 0), Q)])
    log.close()
    data = bytearray(path.read_bytes())
    at = data.find(b"wrkpiece")
    data[at:at + 3] = b"\xff\xfe\xfd"  # not UTF-8
    path.write_bytes(bytes(data))
    code = 0
    try:
        main(["ground", str(path), "-c", str(write_config(tmp_path, CELL_CONFIG)), "-o", str(tmp_path / "o.jsonl")])
    except SystemExit as exc:
        code = exc.code or 0
    out, err = capfd.readouterr()
    # the frame is one no entity uses: grounded without it, and symbolctl's own warning (one line) says why
    assert code == 0 and err == ("warning: frame '\ufffd\ufffd\ufffdpiece': its id in the log is not UTF-8 (the "
                                 "bytes that are not were replaced by U+FFFD); a config cannot name it\n"), err
    assert "Characters replaced" not in out + err


@pytest.mark.parametrize("source,old,new,field", [
    # found by the property suite: a list where a name is looked up gave "TypeError: unhashable type: 'list'"
    (SCRIPT, "frame: slot_b1,", "frame: [slot_b1],", "segments[0].steps[4].move.frame: no frame ['slot_b1']"),
    (SCRIPT, "wp1: {pose: flat, at: slot_a1}", "wp1: {pose: flat, at: [slot_a1]}", "arrange.wp1.at: no frame"),
    (CELL, "start: {pose: flat, at: slot_a1}", "start: {pose: flat, support: [table]}",
     "objects.wp1.start.support: no support"),
    (CELL, "slot_a1: {fixture: tray_a,", "slot_a1: {fixture: [tray_a],", "frames.slot_a1.fixture: no fixture"),
])
def test_a_list_where_a_name_is_expected_is_a_clear_error(tmp_path, source, old, new, field) -> None:
    bad = edited(tmp_path, source, old, new)
    with pytest.raises(ConfigError, match=re.escape(f"{bad}:") + r"\d+: " + re.escape(field)):
        load_script(bad, cell()) if source == SCRIPT else load_cell(bad)


# --- 5, 9, 10, 11, 12: plans, traces, libraries and goals -----------------------------------------------------

@pytest.fixture(scope="module")
def machine_plan(tmp_path_factory) -> Path:
    from symbolctl.commands.plan import plan
    from symbolctl.formats.config import load_config

    tmp = tmp_path_factory.mktemp("plan")
    (tmp / "scene.yaml").write_text(SCENE)
    (tmp / "goal.yaml").write_text('goal: ["isInRelativePosition_42(WRF, MachineDoor)"]\n')
    plan(tmp / "scene.yaml", MT_LIBRARY, tmp / "goal.yaml", load_config(MT_CONFIG), tmp / "plan.yaml")
    return tmp / "plan.yaml"


@pytest.mark.parametrize("old,new,field", [
    ("library: ", "library: 7\nx_library: ", "library: must be the library's directory"),            # 5
    ("planner: {", "planner: 7\nx_planner: {", "planner: must be"),
    ("actions: [", "actions: [7, ", "actions: must be a list of actions"),
])
def test_5_a_plan_s_fields_are_checked_before_use(cli, tmp_path, machine_plan, old, new, field) -> None:
    text = machine_plan.read_text()
    assert old in text
    bad = tmp_path / "plan.yaml"
    bad.write_text(text.replace(old, new, 1).replace("x_library: ", "# ").replace("x_planner: ", "# "))
    code, _, err = cli(["replay", bad, "-c", MT_CONFIG])
    one_line_error(code, err, f"{bad}:", field)


@pytest.fixture(scope="module")
def kitting_trace(tmp_path_factory) -> Path:
    from symbolctl.commands.record import record
    from symbolctl.formats.config import load_config
    from symbolctl.formats.trace import write_trace
    from symbolctl.grounding.ground import ground_log

    tmp = tmp_path_factory.mktemp("trace")
    record([SCRIPT], tmp / "demo.mcap", CELL)
    path = tmp / "demo.jsonl"
    write_trace(ground_log([tmp / "demo.mcap"], load_config(KITTING_CONFIG)), path)
    return path


def test_9_a_waypoint_event_without_the_object_s_pose_is_refused(cli, tmp_path, kitting_trace) -> None:
    records, n = [], 0
    for line in kitting_trace.read_text().split("\n"):
        if line.strip():
            r = json.loads(line)
            if r.get("event") == "waypoint":
                n += 1
                if n == 4:  # after the grasp: the object is carried
                    del r["poses"]["wp1"]
            line = json.dumps(r)
        records.append(line)
    bad = tmp_path / "demo.jsonl"
    bad.write_text("\n".join(records))
    code, _, err = cli(["learn-skill", bad, "-c", KITTING_CONFIG, "-o", tmp_path / "lib"])
    one_line_error(code, err, "segment 'move' of demo.mcap", "waypoint event at", "has no pose of wp1")
    assert not (tmp_path / "lib").exists()
    code, _, err = cli(["learn-skill", kitting_trace, "-c", KITTING_CONFIG, "-o", tmp_path / "lib"])
    assert code == 0, err


@pytest.mark.parametrize("old,new,field", [
    ("    reference: ?n1\n", "    reference: ?n9\n", "skills[0].waypoints[0].reference: '?n9' is neither a parameter "
     "of reorient_p0_p6 nor a constant (?n0, ?n1, WRF)"),                                              # 10
    ("  object: ?n1\n", "  object: ?n7\n", "skills[0].object: '?n7' is neither a parameter"),
])
def test_10_waypoint_references_name_a_parameter_or_the_world(tmp_path, old, new, field) -> None:
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "domain.pddl").write_text((MT_LIBRARY / "domain.pddl").read_text())
    edited(lib, MT_LIBRARY / "skills.yaml", old, new)
    with pytest.raises(ConfigError) as info:
        load_library(lib)
    assert f"{lib / 'skills.yaml'}:" in str(info.value) and field in str(info.value), str(info.value)


@pytest.mark.parametrize("translator", ["auto", "direct", "fast-downward"])
@pytest.mark.parametrize("goal", ["isAWorkpiece(Workpiece)", "isInRelativePosition_46(WRF, MachineDoor)"])
def test_11_a_goal_that_already_holds_is_a_plan_of_no_steps(cli, tmp_path, translator, goal) -> None:
    (tmp_path / "scene.yaml").write_text(SCENE)
    (tmp_path / "goal.yaml").write_text(f"goal: ['{goal}']\n")
    code, out, err = cli(["plan", tmp_path / "scene.yaml", "-l", MT_LIBRARY, "-g", tmp_path / "goal.yaml", "-c",
                          MT_CONFIG, "-o", tmp_path / "plan.yaml", "--translator", translator, "--json"])
    assert code == 0, err
    assert json.loads(out)["plan_length"] == 0 and yaml.safe_load((tmp_path / "plan.yaml").read_text())["steps"] == []


def test_12_an_unknown_goal_predicate_lists_the_known_ones(cli, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # a short path: the whole list fits in the line
    (tmp_path / "scene.yaml").write_text(SCENE)
    goal = Path("goal.yaml")
    goal.write_text('goal: ["isFlying(Workpiece)"]\n')
    code, _, err = cli(["plan", tmp_path / "scene.yaml", "-l", MT_LIBRARY, "-g", goal, "-c", MT_CONFIG, "-o",
                        tmp_path / "plan.yaml"])
    one_line_error(code, err, f"{goal}:1: goal[0]: no predicate 'isFlying'; those of the library are isAGripper, "
                   "isAMachineDoor, isAMachineJaw, isAWorkpiece; isInRelativePosition_<k> for k in 0, 42, 46; "
                   "isInRelativeOrientation_<k> for k in 8, 24, 39")
    # a symbol of the config that no skill reaches is still "no plan" (exit 3), not bad input
    goal.write_text('goal: ["isInRelativePosition_7(WRF, MachineDoor)"]\n')
    code, _, err = cli(["plan", tmp_path / "scene.yaml", "-l", MT_LIBRARY, "-g", goal, "-c", MT_CONFIG, "-o",
                        tmp_path / "plan.yaml"])
    assert code == 3, err


# --- 15: extreme numbers in configs, scenes, scripts ---------------------------------------------------------

@pytest.mark.parametrize("kind", ["threshold", "scene", "script"])
def test_15_values_near_the_float_limit_are_refused_without_numpy_warnings(cli, tmp_path, kind) -> None:
    scene, goal = tmp_path / "scene.yaml", tmp_path / "goal.yaml"
    scene.write_text(SCENE)
    goal.write_text('goal: ["isInRelativePosition_42(WRF, MachineDoor)"]\n')
    config = MT_CONFIG
    if kind == "threshold":
        config = edited(tmp_path, MT_CONFIG, "threshold: 0.7,", "threshold: 1.0e+308,")
        bad, field = config, "threshold: must be a positive, finite distance in metres, at most 1000 m"
    elif kind == "scene":
        scene.write_text(SCENE.replace("[0.4, -0.3, 0.45]", "[1.0e+300, -0.3, 0.45]"))
        bad, field = scene, "Gripper.position: expected [x, y, z] in metres, each finite and within ±1000 m"
    if kind == "script":
        bad = edited(tmp_path, SCRIPT, "position: [0, 0, 0.135]", "position: [0, 0, 1.0e+307]")
        code, _, err, _ = record(cli, tmp_path, bad)
        field = "segments[0].steps[3].move.position"
    else:
        code, _, err = cli(["plan", scene, "-l", MT_LIBRARY, "-g", goal, "-c", config, "-o", tmp_path / "plan.yaml"])
    one_line_error(code, err, f"{bad}:", field)


# --- 16: an unreachable pose names its joints ------------------------------------------------------------------

def test_16_a_joint_at_its_limit_is_named() -> None:
    cm = build_model(cell())
    text = ik_residual(IkResult(np.zeros(6), 0.01, 0.1, (2,)), cm.model, cm.arm_joints)
    assert text.endswith(f"at the limit of {cm.model.joint(cm.arm_joints[2]).name}") and "of 2" not in text, text


def test_16_an_unreachable_scan_pose_names_the_joint(tmp_path) -> None:
    bad = edited(tmp_path, CELL, "position: [0.45, 0.0, 0.45]", "position: [0.0, 0.0, 1.5]")
    cm = build_model(load_cell(bad))
    with pytest.raises(SymbolctlError, match="the scan pose is unreachable for this arm") as info:
        Simulator(load_cell(bad), cm)
    message = str(info.value)
    if "at the limit of " in message:
        names = message.rsplit("at the limit of ", 1)[1].split(", ")
        assert set(names) <= {cm.model.joint(j).name for j in cm.arm_joints}, message


# --- the property suite: mutated cells and scripts ---------------------------------------------------------------

# By type, by extreme value, and by dangling reference (a name of another section, or of nothing).
TYPES = st.sampled_from([None, True, "text", "", [], {}, [1, 2], {"a": 1}, 0, -1, 1.5])
EXTREMES = st.sampled_from([1e300, -1e300, 1e308, 5e-324, -0.0, 1e9, 1e20, 10**30, -(10**30), math.nan, math.inf,
                            -math.inf, 1e-300, 3600.5, 1000.5])
REFERENCES = st.sampled_from(["ghost", "tray_a", "tray_a_plate", "slot_a1", "wp1", "wp2", "table", "world", "tcp",
                              "link6", "flat", "absent", "scan_pose"])
VALUES = TYPES | EXTREMES | REFERENCES | st.lists(EXTREMES | TYPES, min_size=1, max_size=4)


def key_paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for key, value in items:
        out.append(prefix + (key,))
        out.extend(key_paths(value, prefix + (key,)))
    return out


@st.composite
def mutated(draw, doc: Any) -> Any:
    """The document with 1 to 3 values replaced, a number scaled to an extreme, a key deleted or added."""
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.integers(1, 3))):
        paths = key_paths(doc)
        if not paths:  # everything deleted
            break
        path = draw(st.sampled_from(paths))
        parent = functools.reduce(lambda node, key: node[key], path[:-1], doc)
        operation = draw(st.sampled_from(["replace", "replace", "extreme", "delete", "add"]))
        value = copy.deepcopy(draw(VALUES))  # sampled values are shared objects: a list must not end up in itself
        if operation == "replace":
            parent[path[-1]] = value
        elif operation == "extreme":
            parent[path[-1]] = draw(EXTREMES)
        elif operation == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(REFERENCES | st.sampled_from(["extra", "name", "support", "at"]))] = value
        else:
            parent.append(value)
    return doc


def dump(path: Path, doc: Any) -> bool:
    try:
        path.write_text(yaml.safe_dump(doc, sort_keys=False, allow_unicode=True))
    except (yaml.YAMLError, ValueError):  # PyYAML cannot write it (an int too long for str)
        return False
    return True


def assert_clean(fn: Callable[[], Any], path: Path) -> Any:
    """`fn()` returns, or raises a one-line `SymbolctlError` (exit 2) naming the file."""
    try:
        return fn()
    except SymbolctlError as exc:
        message = str(exc)
        assert exc.exit_code == 2 and "\n" not in message and len(message) <= 600, message
        assert str(path.parent) in message or path.name in message, message
        return None


SUITE = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.mark.parametrize("source", [CELL, ROOT / "symbolctl/sim/assets/cell.yaml"], ids=["kitting", "machine"])
@settings(SUITE, max_examples=30)
@given(data=st.data())
def test_mutated_cells_load_build_and_place_or_are_refused_cleanly(source, data) -> None:
    """The machine-tending cell has what the kitting cell lacks: a door, a capture frame, a bevelled workpiece."""
    doc = data.draw(mutated(yaml.safe_load(source.read_text())))
    with tempfile.TemporaryDirectory() as tmp, np.errstate(over="raise", invalid="raise", divide="raise"):
        path = Path(tmp) / "cell.yaml"
        if dump(path, doc):
            assert_clean(lambda: Simulator(load_cell(path), build_model(load_cell(path)), noise=False), path)


@SUITE
@given(data=st.data())
def test_mutated_scripts_load_or_are_refused_cleanly(data) -> None:
    doc = data.draw(mutated(yaml.safe_load(SCRIPT.read_text())))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "script.yaml"
        if dump(path, doc):
            assert_clean(lambda: load_script(path, cell()), path)


@settings(SUITE, max_examples=8)
@given(data=st.data())
def test_mutated_scripts_record_or_fail_in_one_line(data, tmp_path_factory) -> None:
    """The whole command: exit 0 with a readable MCAP of the script's skills, or exit 2 with one line, no file."""
    from symbolctl.cli import main

    doc = data.draw(mutated(yaml.safe_load(SCRIPT.read_text())))
    tmp = tmp_path_factory.mktemp("record")
    path, out = tmp / "script.yaml", tmp / "out" / "demo.mcap"
    if not dump(path, doc):
        return
    err = io.StringIO()
    with pytest.raises(SystemExit) as info, contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        main(["sim", "record", str(path), "--cell", str(CELL), "-o", str(out)])
    code = info.value.code or 0
    assert code in (0, 2), (code, err.getvalue())
    if code == 0:
        with out.open("rb") as f:
            events = [m for _, ch, m in make_reader(f).iter_messages() if ch.topic == "/demo/events"]
        assert events and err.getvalue() == "", err.getvalue()
    else:
        assert err.getvalue().count("\n") == 1 and err.getvalue().startswith("error: "), err.getvalue()
        assert "--debug" not in err.getvalue() and not (tmp / "out").exists(), err.getvalue()


@settings(SUITE, max_examples=25)
@given(data=st.data())
def test_mutated_json_messages_ground_or_are_refused_cleanly(data, tmp_path_factory) -> None:
    """A JSON /tf message (with a schema or without) and an event mutated as the cells are: grounded, or one line."""
    from symbolctl.formats.config import load_config
    from symbolctl.grounding.ground import ground_log

    tmp = tmp_path_factory.mktemp("json")
    path = tmp / "log.mcap"
    with Ros2JsonLog(path, schemaless=data.draw(st.booleans())) as log:
        for k in range(6):
            t = T0 + k * 50_000_000
            msg = {"transforms": [ros_tf_message("world", "tcp", [0.1, 0, 0.3], Q, t),
                                  ros_tf_message("world", "workpiece", [0.2, 0, 0.1], Q, t),
                                  ros_tf_message("world", "door_marker", [0.3, 0, 0.1], Q, t)]}
            log.write("/tf", "tf2_msgs/msg/TFMessage", t, data.draw(mutated(msg)) if k == 3 else msg)
        log.write("/demo/events", "std_msgs/msg/String", T0, data.draw(mutated({"event": "start", "argument": "x"})))
    config = load_config(write_config(tmp, CELL_CONFIG))
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        assert_clean(lambda: ground_log([path], config), path)
