"""`symbolctl sim record`: demonstration scripts into MCAPs, their errors, and a replay on the kitting cell."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from symbolctl.execution.replay import observed_scene
from symbolctl.formats import pddl
from symbolctl.formats.config import load_config
from symbolctl.formats.plan import write_plan
from symbolctl.formats.skills import Skill, SkillLibrary, Waypoint, save_library
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan
from symbolctl.sim import Simulator

ROOT = Path(__file__).resolve().parents[1]
KITTING = ROOT / "demos/kitting"
CELL = KITTING / "cell.yaml"
SCRIPT = KITTING / "scripts/move_wp1_a1_b1.yaml"

# A quick relations config for the kitting cell: which slot each part is in.
CONFIG = """\
version: 1
name: kitting_test
entities:
  - {name: WRF, frame: world, world: true}
  - {name: Gripper, type: Gripper, frame: tcp}
  - {name: SlotA1, type: Slot, frame: slot_a1}
  - {name: SlotA2, type: Slot, frame: slot_a2}
  - {name: SlotB1, type: Slot, frame: slot_b1}
  - {name: SlotB2, type: Slot, frame: slot_b2}
  - {name: WP1, type: Workpiece, frame: wp1}
  - {name: WP2, type: Workpiece, frame: wp2}
relations:
"""
CONFIG += "".join(f"  - {{reference: {s}, target: {w}, threshold: 0.03, position_bins: 1, orientation_bins: 1}}\n"
                  for w in ("WP1", "WP2") for s in ("SlotA1", "SlotA2", "SlotB1", "SlotB2"))


def _in(slot: str, part: str) -> tuple[str, str, str]:
    return ("isInRelativePosition_0", slot, part)


@pytest.fixture(scope="module")
def config_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("config") / "kitting.yaml"
    path.write_text(CONFIG)
    return path


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from symbolctl.cli import main

    out = tmp_path_factory.mktemp("kitting") / "move.mcap"
    with pytest.raises(SystemExit) as info:
        main(["sim", "record", str(SCRIPT), "--cell", str(CELL), "-o", str(out), "--json"])
        raise SystemExit(0)
    assert info.value.code in (0, None)
    return out


def test_the_kitting_demonstration_records_and_grounds(recorded, config_path, capsys) -> None:
    path = recorded
    with path.open("rb") as f:
        messages = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    events = [m.data for _, c, _, m in messages if c.topic == "/demo/events"]
    assert events == ["start move", "waypoint", "waypoint", "grasp", "waypoint", "waypoint", "waypoint", "waypoint",
                      "release", "waypoint", "stop"]
    static = {t.child_frame_id for _, c, _, m in messages if c.topic == "/tf_static" for t in m.transforms}
    assert {"tray_a", "tray_b", "slot_a1", "slot_a2", "slot_b1", "slot_b2", "tcp"} <= static
    camera = {t.child_frame_id for _, c, _, m in messages if c.topic == "/tf" for t in m.transforms
              if t.header.frame_id == "world" and t.child_frame_id != "base_link"}
    assert camera == {"wp1", "wp2"}
    config = load_config(config_path)
    states = ground_log([path], config).states()
    assert states[0][1] == {_in("SlotA1", "WP1"), _in("SlotA2", "WP2")}
    assert states[-1][1] == {_in("SlotB1", "WP1"), _in("SlotA2", "WP2")}


def test_the_same_script_and_seed_give_the_same_bytes(recorded, tmp_path, cli) -> None:
    path = recorded
    code, out, err = cli(["sim", "record", SCRIPT, "--cell", CELL, "-o", tmp_path / "again.mcap", "--json"])
    assert code == 0, err
    summary = json.loads(out)["recordings"][0]
    assert summary["skills"] == ["move"] and summary["seed"] == 0 and summary["messages"] > 500
    assert (tmp_path / "again.mcap").read_bytes() == path.read_bytes()


def _script(tmp_path: Path, steps: str, name: str = "bad.yaml", extra: str = "") -> Path:
    path = tmp_path / name
    path.write_text("version: 1\n" + extra + "segments:\n  - skill: move\n    steps:\n" + steps)
    return path


@pytest.mark.parametrize("steps, extra, message, line", [
    ("      - move: {frame: slot_c3, orientation: [1, 0, 0, 0]}\n", "", r"segments\[0\]\.steps\[0\]\.move\.frame: no "
     r"frame 'slot_c3' in the cell \(there are: .*slot_a1", 5),
    ("      - scan_pose\n", "arrange:\n  wp3: {pose: flat, at: slot_a1}\n", r"arrange\.wp3: no object or "
     "articulation 'wp3'", 3),
    ("      - scan_pose\n", "arrange:\n  wp1: {pose: flat, at: slot_q}\n", r"arrange\.wp1\.at: no frame 'slot_q'", 3),
    ("      - jump\n", "", r"segments\[0\]\.steps\[0\]: unknown step 'jump'", 5),
    ("      - move: {frame: wp1, state: open, orientation: [1, 0, 0, 0]}\n", "",
     r"segments\[0\]\.steps\[0\]\.move\.state: state: is for an articulation", 5),
    ("      - move: {frame: wp1}\n", "", r"segments\[0\]\.steps\[0\]\.move: missing 'orientation'", 5),
    ("      - move: {position: [1.5, 0, 0.3], orientation: [1, 0, 0, 0], label: far}\n", "",
     r"segments\[0\]\.steps\[0\]: far: unreachable: \d+\.\d mm", 5),
    ("      - grasp\n", "", r"segments\[0\]\.steps\[0\]: grasp: no object or handle within 2 cm", 5),
    ("      - move: {position: [0.45, 0.2, 0.01], orientation: [1, 0, 0, 0], label: into the tray}\n", "",
     r"segments\[0\]\.steps\[0\]: into the tray: collision: finger_(left|right) hits tray_b_plate \(\d+\.\d mm deep\) "
     r"at \d+% of the segment", 5),
    ("      - move: {frame: tcp, position: [0, 0, 0.05]}\n", "", r"segments\[0\]\.steps: the segment does not end at "
     "the scan pose", 4),
])
def test_a_bad_script_is_one_line_naming_its_line_and_writes_nothing(tmp_path, cli, steps, extra, message,
                                                                     line) -> None:
    script = _script(tmp_path, steps, extra=extra)
    code, out, err = cli(["sim", "record", script, "--cell", CELL, "-o", tmp_path / "out" / "demo.mcap"])
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    found = re.search(re.escape(f"{script}:") + r"(\d+): " + message, err)
    assert found, err
    assert int(found.group(1)) == line
    assert not (tmp_path / "out").exists()


def test_several_scripts_record_into_a_directory_all_or_nothing(tmp_path, cli) -> None:
    good = _script(tmp_path, "      - wait: 0.1\n      - scan_pose\n", name="good.yaml")
    code, out, err = cli(["sim", "record", good, SCRIPT, "--cell", CELL, "-o", tmp_path / "demos", "--json"])
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "demos").iterdir()) == ["good.mcap", "move_wp1_a1_b1.mcap"]
    bad = _script(tmp_path, "      - move: {position: [1.5, 0, 0.3], orientation: [1, 0, 0, 0]}\n", name="bad.yaml")
    code, out, err = cli(["sim", "record", good, bad, "--cell", CELL, "-o", tmp_path / "more"])
    assert code == 2 and "bad.yaml:5" in err and not (tmp_path / "more").exists()
    code, out, err = cli(["sim", "record", good, "--cell", CELL, "-o", good])
    assert code == 2 and "would replace the input" in err


def _move_skill() -> Skill:
    """`move ?n0 ?n1 ?n2`: part ?n2 from slot ?n0 into slot ?n1, taught by hand in the world frame (the
    kitting script's waypoints for wp1 from slot_a1 to slot_b1)."""
    down = (1.0, 0.0, 0.0, 0.0)
    poses = [("waypoint", (0.40, -0.20, 0.135), None), ("grasp", (0.40, -0.20, 0.035), "close"),
             ("waypoint", (0.40, -0.20, 0.155), None), ("waypoint", (0.40, 0.20, 0.155), None),
             ("release", (0.40, 0.20, 0.037), "open"), ("waypoint", (0.40, 0.20, 0.137), None),
             ("home", (0.45, 0.0, 0.45), None)]
    action = pddl.Action("move", ("?n0", "?n1", "?n2"),
                         frozenset({("isASlot", "?n0"), ("isASlot", "?n1"), ("isAWorkpiece", "?n2"),
                                    _in("?n0", "?n2")}),
                         frozenset({_in("?n1", "?n2")}), frozenset({_in("?n0", "?n2")}))
    return Skill("move", action, ("SlotA1", "SlotB1", "WP1"), "?n2", "?n1",
                 tuple(Waypoint(kind, "WRF", p, down, gripper) for kind, p, gripper in poses), None)


def _plan_wp1_to_b1(config_path: Path, directory: Path) -> Path:
    """plan.yaml (and its library in `lib/`) in `directory`: WP1 from SlotA1 into SlotB1, one step."""
    config = load_config(config_path)
    library = SkillLibrary("kitting", config.name, config.hash, (config.world.name,), [_move_skill()])
    save_library(library, directory / "lib")
    sim = Simulator.from_cell(CELL)
    scene = observed_scene(sim, config)
    state = ground_scene(scene, config)
    goal = frozenset({_in("SlotB1", "WP1")})
    planner = TaskPlanner(library, config)
    result = planner.plan(state, goal)
    assert [tuple(a) for a in result.actions] == [("move", "SlotA1", "SlotB1", "WP1")]
    write_plan(waypoint_plan(planner, result, state, goal, scene, library_path=str(directory / "lib")),
               directory / "plan.yaml")
    return directory / "plan.yaml"


def test_replay_on_the_kitting_cell_puts_the_part_into_the_target_slot(config_path, tmp_path, cli) -> None:
    config = load_config(config_path)
    _plan_wp1_to_b1(config_path, tmp_path)
    code, out, err = cli(["replay", tmp_path / "plan.yaml", "-c", config_path, "--cell", CELL, "--json",
                          "--record", tmp_path / "run.mcap"])
    assert code == 0, err
    run = json.loads(out)
    assert run["success"] and run["replans"] == 0 and [s["outcome"] for s in run["steps"]] == ["ok"]
    assert sorted(map(tuple, run["final_state"])) == [_in("SlotA2", "WP2"), _in("SlotB1", "WP1")]
    final = ground_log([tmp_path / "run.mcap"], config).states()[-1][1]
    assert final == {_in("SlotB1", "WP1"), _in("SlotA2", "WP2")}


def test_a_perturbation_into_a_taken_place_is_refused_naming_both_parts(config_path, tmp_path, cli) -> None:
    # WP1 is in SlotB1 after step 1: WP2 cannot go there too (it would be inside WP1)
    plan = _plan_wp1_to_b1(config_path, tmp_path)
    code, out, err = cli(["replay", plan, "-c", config_path, "--cell", CELL, "--perturb", "1:wp2=flat@slot_b1",
                          "--record", tmp_path / "run.mcap"])
    assert (code, out) == (2, "")
    assert re.fullmatch(r"error: --perturb 1:wp2=flat@slot_b1: cannot put wp2 on slot_b1: wp2 would be \d+\.\d mm "
                        r"inside wp1, which is there already \(put it on wp1, or move wp1 first\)\n", err), err
    assert not (tmp_path / "run.mcap").exists()


def test_replay_without_cell_says_the_default_cell_was_used(config_path, tmp_path, cli) -> None:
    plan = _plan_wp1_to_b1(config_path, tmp_path)
    code, out, err = cli(["replay", plan, "-c", config_path])
    assert (code, out) == (2, "")
    assert err.startswith("error: the simulated cell 'machine_tending' (") and err.endswith(
        "has no frame 'slot_a1' for entity SlotA1; without --cell the default (machine-tending) cell is used: "
        "give the plan's cell with --cell\n"), err


def test_perturbations_name_the_cells_objects_and_articulations() -> None:
    from symbolctl.errors import ConfigError
    from symbolctl.execution.replay import Perturbation
    from symbolctl.formats.cell import Placement
    from symbolctl.formats.cell_yaml import load_cell
    from symbolctl.sim.model import default_cell_path

    kitting, tending = load_cell(CELL), load_cell(default_cell_path())
    sim = Simulator.from_cell(CELL)
    Perturbation.parse("0:wp2=flat@slot_b2").apply(sim)
    assert sim.resting("wp2") == ("flat", "tray_b_plate")
    assert Perturbation.parse("1:wp1=flat").resolve(kitting) == ("object", Placement("flat", at="slot_a1"))
    assert Perturbation.parse("2:door=open").resolve(tending) == ("articulation", "open")
    for spec, message in (("1:wp3=flat", "no object or articulation 'wp3' in the cell .there are: wp1, wp2"),
                          ("1:wp1=upright", "wp1: no stable pose 'upright'"),
                          ("1:wp1=flat@shelf", ".*no support 'shelf'")):
        with pytest.raises(ConfigError, match=re.escape(f"--perturb {spec}: ") + message):
            Perturbation.parse(spec).check(kitting)
    with pytest.raises(ConfigError, match="no state 'ajar'"):
        Perturbation.parse("1:door=ajar").check(tending)


def test_a_move_relative_to_an_articulations_handle_at_a_state(tmp_path) -> None:
    import numpy as np

    from symbolctl.formats.script import load_script
    from symbolctl.geometry import so3
    from symbolctl.sim.model import default_cell_path
    from symbolctl.sim.perform import target

    script = tmp_path / "door.yaml"
    script.write_text("version: 1\nsegments:\n  - skill: open_door\n    steps:\n"
                      "      - move: {frame: door.handle, state: open, orientation: [0, 0, 0, 1], approach: 0.05}\n"
                      "      - move: {frame: door_marker, position: [0, 0, 0.3], orientation: [1, 0, 0, 0]}\n"
                      "      - scan_pose\n")
    sim = Simulator.from_cell(default_cell_path())
    first, second = (s.move for s in load_script(script, sim.cell).segments[0].steps[:2])
    door = sim.cell.articulation("door")
    goal = target(sim, first)
    assert np.allclose(goal.position, door.upper.position + door.handle.position - [0, 0, 0.05])
    assert np.allclose(target(sim, second).position, sim.marker_pose("door").position + [0, 0, 0.3])
    assert so3.angle(so3.multiply(so3.conjugate(goal.orientation), door.upper.orientation))[0] < 1e-12
