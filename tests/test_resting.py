"""Objects rest on objects (issue 21): a block on a block, released onto it, carried with it, arranged on it.

The cell (tests/data/resting/blocks_cell.yaml): two pads on a table, three 45 mm blocks; blk2 starts on
blk1 (a two-block tower on pad_a), blk3 on pad_b.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from symbolctl.errors import ConfigError
from symbolctl.execution.replay import Perturbation
from symbolctl.formats.cell import Placement
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.formats.script import load_script
from symbolctl.geometry.pose import Pose
from symbolctl.sim import Simulator
from symbolctl.sim.perform import run_script

DATA = Path(__file__).resolve().parent / "data/resting"
CELL = DATA / "blocks_cell.yaml"
SIDE = 0.045


@pytest.fixture(scope="module")
def cell():
    return load_cell(CELL)


def _sim(cell, seed: int = 0) -> Simulator:
    from symbolctl.sim.model import build_model

    return Simulator(cell, build_model(cell), seed=seed)


def _where(sim: Simulator) -> dict[str, tuple[str, str] | None]:
    return {b: sim.resting(b) for b in ("blk1", "blk2", "blk3")}


def test_an_object_starts_on_another_object(cell) -> None:
    sim = _sim(cell)
    assert _where(sim) == {"blk1": ("flat", "pad_a"), "blk2": ("flat", "blk1"), "blk3": ("flat", "pad_b")}
    assert sim.boxes["blk2"].position[2] == pytest.approx(0.01 + 1.5 * SIDE)
    assert sim.overlaps() == []


def test_a_block_released_over_a_block_settles_on_its_top(cell) -> None:
    sim = _sim(cell)
    run_script(load_script(DATA / "stack_blk3_on_blk2.yaml", cell), sim)
    assert sim.resting("blk3") == ("flat", "blk2")  # not through it, onto pad_a
    assert sim.boxes["blk3"].position[2] == pytest.approx(0.01 + 2.5 * SIDE, abs=1e-9)
    assert sim.overlaps() == []


def test_what_rests_on_a_carried_block_goes_with_it(cell) -> None:
    sim = _sim(cell)
    offset = sim.boxes["blk2"].relative_to(sim.boxes["blk1"])
    run_script(load_script(DATA / "carry_tower.yaml", cell), sim)
    assert sim.resting("blk1") == ("flat", "pad_b") and sim.resting("blk2") == ("flat", "blk1")
    after = sim.boxes["blk2"].relative_to(sim.boxes["blk1"])
    assert np.allclose(after.position, offset.position, atol=1e-9)


def test_place_puts_an_object_on_an_object_and_what_rests_on_it_goes_along(cell) -> None:
    sim = _sim(cell)
    sim.place("blk3", Placement("flat", support="blk2"))           # a three-block tower on pad_a
    assert _where(sim)["blk3"] == ("flat", "blk2")
    sim.place("blk1", Placement("flat", support="pad_b"))          # the tower moves whole
    assert _where(sim) == {"blk1": ("flat", "pad_b"), "blk2": ("flat", "blk1"), "blk3": ("flat", "blk2")}
    assert sim.boxes["blk3"].position[:2] == pytest.approx(cell.fixture("pad_b").pose.position[:2])
    for support, why in (("blk1", "it is the same object"), ("blk3", "blk3 rests on blk1")):
        with pytest.raises(ConfigError, match=f"cannot put blk1 on {support}: {why}"):
            sim.place("blk1", Placement("flat", support=support))


def test_a_perturbation_puts_a_block_on_a_block(cell) -> None:
    sim = _sim(cell)
    p = Perturbation.parse("0:blk3=flat@blk2")
    p.check(cell)
    p.apply(sim)
    assert sim.resting("blk3") == ("flat", "blk2")
    with pytest.raises(ConfigError, match=re.escape("--perturb 1:blk3=flat@blk9: no support 'blk9'")):
        Perturbation.parse("1:blk3=flat@blk9").check(cell)


def test_a_script_arranges_a_stack_whatever_the_order(cell, tmp_path: Path) -> None:
    # blk3 put on blk1 first, then blk1 moved to pad_b (blk2 out of the cell): blk3 goes with blk1
    script = tmp_path / "arrange.yaml"
    script.write_text("version: 1\narrange:\n  blk3: {pose: flat, support: blk1}\n  blk2: absent\n"
                      "  blk1: {pose: flat, support: pad_b}\nsegments:\n  - skill: wait\n    steps: [scan_pose]\n")
    sim = _sim(cell)
    run_script(load_script(script, cell), sim)
    assert _where(sim) == {"blk1": ("flat", "pad_b"), "blk2": None, "blk3": ("flat", "blk1")}


def test_arrange_from_observed_frames_stacks_the_lowest_first(cell) -> None:
    seen = _sim(cell, seed=3)
    seen.place("blk1", Placement("flat", support="blk3"))  # blk1 (with blk2) onto blk3: a tower of three on pad_b
    frames = {name: pose for name, pose in seen.scene().items() if name.startswith("blk")}  # camera noise
    sim = _sim(cell)
    sim.arrange(dict(reversed(list(frames.items()))))  # the top block first: still put last
    assert _where(sim) == {"blk1": ("flat", "blk3"), "blk2": ("flat", "blk1"), "blk3": ("flat", "pad_b")}


def test_a_recording_whose_object_ends_inside_another_is_an_error(tmp_path: Path, cli) -> None:
    # released 30 mm off blk2's axis: its centre is beyond blk2's top face, so it drops onto pad_a, into blk1
    text = (DATA / "stack_blk3_on_blk2.yaml").read_text()
    text = text.replace("position: [0, 0, 0.047]", "position: [0.03, 0, 0.047]")
    script = tmp_path / "off_the_edge.yaml"
    script.write_text(text)
    out = tmp_path / "out.mcap"
    line = text.splitlines().index("      - release") + 1
    code, _, err = cli(["sim", "record", script, "--cell", CELL, "-o", out])
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    where = re.escape(f"{script}:{line}: segments[0].steps[6]: ")
    assert re.search(where + r"blk3 ends inside blk1 \(\d+\.\d mm deep\)", err), err
    assert not out.exists()


@pytest.mark.parametrize("old, new, message", [
    ("start: {pose: flat, support: blk1}", "start: {pose: flat, support: blk2}",
     r"objects\.blk2\.start\.support: an object cannot start on itself"),
    ("start: {pose: flat, support: pad_a}", "start: {pose: flat, support: blk2}",
     r"objects\.blk1\.start\.support: the objects start on each other: blk1 on blk2 on blk1"),
    ("start: {pose: flat, support: pad_b}", "start: {pose: flat, support: blk4}",
     r"objects\.blk3\.start\.support: no support 'blk4' \(a fixture or one of its boxes, an object"),
])
def test_bad_stacks_in_a_cell_are_one_line_errors(tmp_path: Path, old: str, new: str, message: str) -> None:
    text = CELL.read_text()
    assert old in text
    path = tmp_path / "cell.yaml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=re.escape(f"{path}:") + r"\d+: " + message):
        load_cell(path)


def test_a_block_on_a_block_is_carried_in_the_collision_checks(cell) -> None:
    # the carried tower's upper block is no obstacle to the lower one (they touch): the lift is free
    sim = _sim(cell)
    p = sim.boxes["blk1"].position
    down = np.array([1.0, 0.0, 0.0, 0.0])
    sim.move_through(Pose(p + [0, 0, 0.05], down), "approach")
    sim.move_through(Pose(p, down), "grasp", then="close")
    sim.gripper("close")
    assert sim.held == "blk1" and [r for r, _ in sim.world.riders] == ["blk2"]
    sim.move_through(Pose(p + [0, 0, 0.15], down), "lift")
    assert sim.boxes["blk2"].position[2] == pytest.approx(p[2] + 0.15 + SIDE, abs=1e-3)


def test_taking_a_block_out_from_under_another_drops_it(cell) -> None:
    sim = _sim(cell)
    sim.place("blk3", Placement("flat", support="blk2"))
    sim.remove("blk1")
    assert _where(sim) == {"blk1": None, "blk2": ("flat", "pad_a"), "blk3": ("flat", "blk2")}
    assert sim.overlaps() == []
