"""The stacking task (issue 21): blocks on blocks, learnt from one `stack` and one `unstack`.

The two scripts of demos/stacking/ are recorded once per module on the simulated cell, grounded and
learnt as `make demo` does (without the command-line processes). The plans from every start of the
demo must be as long as the shortest in the true blocks world (demos/stacking/blocks_world.py,
written without the learnt model), and a tower taken apart and built again on the arm.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from symbolctl.commands.record import record
from symbolctl.errors import ConfigError, NoPlanError
from symbolctl.execution.replay import Perturbation, execute, observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.skills import SkillLibrary, save_library
from symbolctl.grounding.ground import ground_log, ground_scene
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.skillgraph import AWAY, skill_graph
from symbolctl.planning.waypoints import TaskPlanner
from symbolctl.sim import Simulator

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "demos/stacking"))
sys.path.insert(0, str(ROOT / "demos"))
import blocks_world  # noqa: E402
import run_demo as stacking  # noqa: E402

CONFIG = load_config(stacking.CONFIG)
GOAL = load_goal(stacking.GOAL, CONFIG)


# --- the true blocks world ------------------------------------------------------------------------

def test_the_true_blocks_world_finds_the_shortest_tower() -> None:
    lengths = {name: len(blocks_world.shortest_plan(blocks_world.arrangement(on)))
               for name, on in stacking.STARTS.items()}
    assert lengths == {"all on pads": 2, "on pads, reversed": 2, "blk3 on the wrong block": 3,
                       "tower to take apart": 3, "blk2 on blk3": 3, "upside down": 4, "half built": 1}
    tower = blocks_world.arrangement({"blk1": "pad_b", "blk2": "blk1", "blk3": "blk2"})
    assert blocks_world.shortest_plan(tower) == []
    # From the tower only its top can move, onto a free pad; nothing ever stands on two things.
    assert [m for m, _ in blocks_world.moves(tower)] == [("unstack", "blk3", "pad_a"), ("unstack", "blk3", "pad_c")]
    for bad in ({"blk1": "pad_a", "blk2": "pad_a", "blk3": "pad_b"}, {"blk1": "blk2", "blk2": "blk1", "blk3": "pad_a"},
                {"blk1": "pad_a", "blk2": "blk2", "blk3": "pad_b"}, {"blk1": "pad_a", "blk2": "pad_b"}):
        with pytest.raises(ValueError):
            blocks_world.arrangement(bad)


# --- learnt from the recorded demonstrations -----------------------------------------------------

@pytest.fixture(scope="module")
def library(tmp_path_factory) -> SkillLibrary:
    demos = tmp_path_factory.mktemp("stacking")
    record(list(stacking.SCRIPTS), demos, stacking.CELL)
    lib = SkillLibrary("stacking", CONFIG.name, CONFIG.hash, (CONFIG.world.name,))
    for script in stacking.SCRIPTS:
        (seg,) = segment(ground_log([demos / f"{script.stem}.mcap"], CONFIG))
        assert add_skill(lib, learn_skill(seg, CONFIG)) == "added"
    return lib


@pytest.fixture(scope="module")
def planner(library) -> TaskPlanner:
    return TaskPlanner(library, CONFIG)


def test_committed_library_is_what_make_demo_learns(library, tmp_path) -> None:
    save_library(library, tmp_path)
    for name in ("skills.yaml", "domain.pddl"):
        assert (ROOT / "domains/stacking" / name).read_text() == (tmp_path / name).read_text(), name


def observe(on: dict[str, str], seed: int = 0) -> tuple[Simulator, frozenset]:
    sim = stacking.arranged(on, seed)
    return sim, ground_scene(observed_scene(sim, CONFIG), CONFIG)


def test_every_start_plans_as_short_as_the_true_blocks_world(planner) -> None:
    for i, (name, on) in enumerate(stacking.STARTS.items()):
        _, state = observe(on, seed=i)
        plan = planner.plan(state, GOAL)
        assert plan.length == len(blocks_world.shortest_plan(blocks_world.arrangement(on))), (name, plan.actions)


def test_a_block_is_never_stacked_on_itself_nor_a_tower_moved_whole(planner) -> None:
    _, state = observe({"blk1": "pad_a", "blk2": "blk1", "blk3": "pad_c"})
    with pytest.raises(NoPlanError):
        planner.plan(state, frozenset({(stacking.ON, "blk3", "blk3")}))
    # blk1 onto blk3: blk2 must come off first (2 steps), not ride along on blk1 (1 step).
    assert planner.plan(state, frozenset({(stacking.ON, "blk3", "blk1")})).actions[0][0] == "unstack"
    assert planner.plan(state, frozenset({(stacking.ON, "blk3", "blk1")})).length == 2


def test_the_skill_graph_shows_stack_and_unstack_between_two_blocks(library) -> None:
    graph = skill_graph(library, CONFIG)
    assert graph.relation == ("blk1", "blk2") and graph.nodes == (stacking.ON, AWAY)
    assert graph.arcs == ((AWAY, stacking.ON, "stack"), (stacking.ON, AWAY, "unstack"))


def test_a_tower_is_taken_apart_and_built_on_the_arm(planner) -> None:
    on = stacking.STARTS["tower to take apart"]
    sim, state = observe(on, seed=3)
    run = execute(planner, sim, planner.plan(state, GOAL).actions, GOAL)
    assert run.success and run.replans == 0 and [s.skill for s in run.steps] == ["unstack", "stack", "stack"]
    assert all(s.collision is None for s in run.steps)
    for observed in [s.observed_state for s in run.steps]:
        assert stacking.doubled(observed, CONFIG) == []
    pads = {name: pose.position for name, pose in sim.frame_poses().items() if name in blocks_world.PADS}
    assert stacking.tower_error(run.final_scene, pads) <= stacking.TOLERANCE


def test_the_demo_checks_see_a_doubled_place_and_a_leaning_tower() -> None:
    pad, on = "isInRelativePosition_0", stacking.ON
    assert stacking.doubled([[pad, "pad_a", "blk1"], [on, "blk1", "blk2"]], CONFIG) == []
    assert stacking.doubled([[pad, "pad_a", "blk1"], [pad, "pad_a", "blk2"]], CONFIG) == ["pad_a"]
    assert stacking.doubled([[on, "blk1", "blk2"], [on, "blk1", "blk3"]], CONFIG) == ["blk1"]
    inside = [[stacking.INSIDE, "blk1", "blk2"], [stacking.INSIDE, "blk2", "blk1"]]
    assert stacking.doubled(inside, CONFIG) == ["blk1 inside blk2"]
    pads = {"pad_a": [0.45, -0.15, 0.005], "pad_b": [0.45, 0.0, 0.005]}
    tower = {b: {"position": [0.45, -0.15, 0.03 + 0.04 * k]} for k, b in enumerate(blocks_world.TOWER)}
    assert stacking.tower_error(tower, {k: np.asarray(v) for k, v in pads.items()}) == pytest.approx(0.0, abs=1e-9)
    tower["blk3"]["position"][0] += 0.012  # the top block 12 mm off
    assert stacking.tower_error(tower, {k: np.asarray(v) for k, v in pads.items()}) == pytest.approx(0.012)


# --- what the simulator refuses: a block pressed into a block, a place already taken -----------------

def _script(tmp_path: Path, arrange: str, lower: list[float]) -> Path:
    """The demo's `stack` script with another arrangement and its lowering through the heights `lower`
    (the TCP, at the carried block's centre, above blk1's centre)."""
    text = (ROOT / "demos/stacking/scripts/stack_blk2_on_blk1.yaml").read_text()
    head, _, rest = text.partition("arrange:\n")
    rest = rest[rest.index("segments:"):]
    moves = "".join(f"      - move: {{label: lower {z}, frame: blk1, position: [0, 0, {z}], "
                    "orientation: [1, 0, 0, 0]}\n" for z in lower)
    lowering = "      - move: {label: lower, frame: blk1, position: [0, 0, 0.042], orientation: [1, 0, 0, 0]}\n"
    assert lowering in rest
    path = tmp_path / "script.yaml"
    path.write_text(head + "arrange:\n" + arrange + rest.replace(lowering, moves))
    return path


ON_PADS = "".join(f"  {block}: {{pose: flat, support: {pad}}}\n"
                  for block, pad in zip(blocks_world.BLOCKS, blocks_world.PADS))


@pytest.mark.parametrize("deep", [0.030, 0.025])  # 10 and 15 mm into blk1 (its top 20 mm above its centre)
def test_a_carried_block_pressed_into_the_block_below_is_a_collision(tmp_path, cli, deep) -> None:
    # Put down touching blk1 (allowed: at most 2 mm deep at the segment's ends), then pressed on into it:
    # the allowance holds along the whole segment, and the release cannot hide the overlap.
    script = _script(tmp_path, ON_PADS, [0.0405, deep])
    code, out, err = cli(["sim", "record", script, "--cell", stacking.CELL, "-o", tmp_path / "out.mcap"])
    assert code == 2 and out == ""
    assert re.fullmatch(rf"error: {re.escape(str(script))}:\d+: segments\[0\]\.steps\[6\]: lower {deep}: collision: "
                        r"blk2 hits blk1 \(\d+\.\d mm deep\) at \d+% of the segment; \d+ goal configurations tried: "
                        r"\d+ in collision, \d+ no path\n", err), err  # the arm's other configurations too
    assert not (tmp_path / "out.mcap").exists()
    # seated within the allowance it records, and blk2 ends on blk1
    script = _script(tmp_path, ON_PADS, [0.0405, 0.039])
    assert cli(["sim", "record", script, "--cell", stacking.CELL, "-o", tmp_path / "ok.mcap"])[0] == 0


def test_a_block_is_not_put_where_another_block_already_is(tmp_path, cli) -> None:
    sim = Simulator.from_cell(stacking.CELL)
    sim.place("blk1", Placement("flat", support="blk3"))
    taken = ("cannot put blk2 on {}: blk2 would be 40.0 mm inside {}, which is there already "
             "(put it on blk1, or move blk1 first)")
    # onto the block beneath or onto the pad beneath: the place is taken either way, the tower's top is free
    for where, inside in (("blk3", "blk1"), ("pad_c", "blk3")):
        with pytest.raises(ConfigError, match=re.escape(f"--perturb 1:blk2=flat@{where}: "
                                                        + taken.format(where, inside))):
            Perturbation.parse(f"1:blk2=flat@{where}").apply(sim)
    assert sim.resting("blk2") == ("flat", "pad_b_plate") and sim.overlaps() == []  # nothing moved
    Perturbation.parse("1:blk2=flat@blk1").apply(sim)  # on top of the tower: fine
    assert sim.resting("blk2") == ("flat", "blk1")
    # a script's arrangement: one line naming the line, nothing written
    script = _script(tmp_path, "  blk3: {pose: flat, support: pad_c}\n  blk1: {pose: flat, support: blk3}\n"
                     "  blk2: {pose: flat, support: blk3}\n", [0.042])
    code, out, err = cli(["sim", "record", script, "--cell", stacking.CELL, "-o", tmp_path / "out.mcap"])
    assert (code, out) == (2, "") and not (tmp_path / "out.mcap").exists()
    where = rf"error: {re.escape(str(script))}:\d+: arrange\.blk2: "
    assert re.fullmatch(where + re.escape(taken.format("blk3", "blk1")) + "\n", err), err
    # a cell's start
    cell = tmp_path / "cell.yaml"
    cell.write_text(Path(stacking.CELL).read_text().replace("start: {pose: flat, support: pad_b}",
                                                           "start: {pose: flat, support: pad_a}"))
    with pytest.raises(ConfigError, match=re.escape(f"{cell}: objects.blk2.start: " + taken.format("pad_a", "blk1"))):
        Simulator.from_cell(cell)
