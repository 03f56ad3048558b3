"""The stacking demo, end to end, through the `symbolctl` command line (the third task of `make demo`).

Three pads, three 40 mm blocks of one type (demos/stacking/cell.yaml):

1. record the two demonstration scripts with `symbolctl sim record`: one `stack` (blk2 from pad_b
   onto blk1) and one `unstack` (blk2, the top of a two-block tower, onto the free pad_c);
2. ground them with the type relations of stacking.yaml and learn the two lifted skills into
   domains/stacking/;
3. from each start arrangement (`STARTS`: all blocks on pads, a block on the wrong block, towers to
   take apart), plan for the three-block tower (goal.yaml) and replay the plan on the simulated arm.
   Each row checks: the plan is exactly as long as the shortest in the true blocks world
   (blocks_world.py, breadth-first search written without the learnt model), the replay reaches the
   goal without a collision, no pad or block ever holds two blocks (in every state the replay
   observed), and the tower stands within 1 cm of where its blocks belong.

    python demos/stacking/run_demo.py [--out out/stacking] [--library domains/stacking]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

import blocks_world  # noqa: E402
from demo_cli import (  # noqa: E402
    crowded_places,
    demo_paths,
    observed_states,
    say,
    shown,
    symbolctl,
    symbolctl_each,
    write_observed_scene,
)

from symbolctl.files import write_atomic  # noqa: E402
from symbolctl.formats.cell import Placement  # noqa: E402
from symbolctl.formats.config import Config, load_config  # noqa: E402
from symbolctl.sim import Simulator  # noqa: E402

CELL = HERE / "cell.yaml"
CONFIG = HERE / "stacking.yaml"
GOAL = HERE / "goal.yaml"
SCRIPTS = (HERE / "scripts/stack_blk2_on_blk1.yaml", HERE / "scripts/unstack_blk2_from_blk1.yaml")
# Start arrangements: block → what it stands on (a pad or a block).
STARTS = {
    "all on pads": {"blk1": "pad_a", "blk2": "pad_b", "blk3": "pad_c"},
    "on pads, reversed": {"blk1": "pad_c", "blk2": "pad_b", "blk3": "pad_a"},
    "blk3 on the wrong block": {"blk1": "pad_a", "blk2": "pad_b", "blk3": "blk1"},
    "tower to take apart": {"blk1": "blk2", "blk2": "pad_b", "blk3": "pad_c"},
    "blk2 on blk3": {"blk1": "pad_c", "blk2": "blk3", "blk3": "pad_a"},
    "upside down": {"blk1": "blk2", "blk2": "blk3", "blk3": "pad_a"},
    "half built": {"blk1": "pad_c", "blk2": "blk1", "blk3": "pad_a"},
}
ON = "isInRelativePosition_14"      # (lower, upper): upper stands on lower (stacking.yaml)
INSIDE = "isInRelativePosition_13"  # (a, b): b's centre within 20 mm of a's: one block inside another
BLOCK = 0.04                        # m: the cubes' edge
ON_PAD = 0.025                      # m: a block's centre above the pad's frame (half the 10 mm plate + 20 mm)
TOLERANCE = 0.01                    # m: how near where it belongs each block of the tower must stand


def arranged(on: dict[str, str], seed: int) -> Simulator:
    """The simulated cell with the blocks arranged as `on` (block → what it stands on), the arm at its scan pose."""
    sim = Simulator.from_cell(CELL, seed=seed)
    for block in on:
        sim.remove(block)  # off the cell's start pads first: a block put on a pad lands on what is there
    for block, under in blocks_world.bottom_up(blocks_world.arrangement(on)):
        sim.place(block, Placement("flat", support=under))
    sim.move_to_scan_pose()
    return sim


def scene_file(path: Path, on: dict[str, str], seed: int) -> Path:
    """The scene the robot observes from its scan pose with the blocks arranged as `on`, as a scene YAML."""
    sim = arranged(on, seed)
    where = ", ".join(f"{block} on {under}" for block, under in sorted(on.items()))
    return write_observed_scene(sim, load_config(CONFIG), path, f"{where} (simulated camera, seed {seed})")


def doubled(state: list[list[str]], config: Config) -> list[str]:
    """What holds two blocks in a state (atoms as lists): a pad under two, a block under two, or a block
    inside another."""
    out = crowded_places(state, config, "Pad", "Block") + crowded_places(state, config, "Block", "Block", {ON})
    inside = {tuple(sorted(atom[1:])) for atom in state if atom[0] == INSIDE}  # both ways round: once
    return out + [f"{a} inside {b}" for a, b in sorted(inside)]


def tower_error(final_scene: dict[str, Any], pads: dict[str, np.ndarray]) -> float:
    """The largest distance (m) of a tower block from where it belongs: above the centre of the pad
    nearest the bottom block, each 40 mm above the one below."""
    at = {name: np.asarray(final_scene[name]["position"]) for name in blocks_world.TOWER}
    bottom = at[blocks_world.TOWER[0]]
    pad = min(pads.values(), key=lambda p: float(np.linalg.norm(p[:2] - bottom[:2])))
    return max(float(np.linalg.norm(at[block] - (pad + [0.0, 0.0, ON_PAD + level * BLOCK])))
               for level, block in enumerate(blocks_world.TOWER))


def main() -> int:
    out, library = demo_paths(__doc__.splitlines()[0], "stacking")
    t_start = time.perf_counter()
    config = load_config(CONFIG)

    say("== Stacking 1. Recording the demonstrations: stack blk2 onto blk1, unstack blk2 from blk1 onto pad_c")
    demos = out / "demos"
    if all((demos / f"{s.stem}.mcap").exists() for s in SCRIPTS):
        say(f"   reusing {shown(demos)}")
    else:
        symbolctl("sim", "record", *SCRIPTS, "--cell", CELL, "-o", demos)

    say("\n== Stacking 2. Grounding them with relations by type, and learning the lifted skills")
    traces = [out / "traces" / f"{s.stem}.jsonl" for s in SCRIPTS]
    say(f"$ symbolctl ground {shown(demos / SCRIPTS[0].stem)}.mcap --config {shown(CONFIG)} -o {shown(traces[0])}"
        "  (and the other)")
    symbolctl_each([("ground", demos / f"{s.stem}.mcap", "--config", CONFIG, "-o", t) for s, t in zip(SCRIPTS, traces)])
    proc = symbolctl("learn-skill", *traces, "--config", CONFIG, "--out", library, "--graph", out / "skill_graph.png",
                     "--json")
    learnt = json.loads(proc.stdout)
    say(f"   {learnt['library_size']} skills: {', '.join(r['skill'] for r in learnt['skills'])} ({shown(library)})")

    say(f"\n== Stacking 3. {len(STARTS)} start arrangements (goal: blk1, blk2, blk3 in a tower on one pad)")
    pads = {name: pose.position for name, pose in Simulator.from_cell(CELL).frame_poses().items()
            if name in blocks_world.PADS}
    plans = {start: out / "plans" / f"{start.replace(' ', '_').replace(',', '')}.yaml" for start in STARTS}
    # each plan, and then each replay, from its own process on every core (they are independent)
    planned = symbolctl_each([("plan", scene_file(out / "scenes" / plans[start].name, on, seed=i), "--library",
                               library, "--goal", GOAL, "--config", CONFIG, "-o", plans[start], "--json")
                              for i, (start, on) in enumerate(STARTS.items())])
    rows = []
    for (start, on), proc in zip(STARTS.items(), planned):
        length = json.loads(proc.stdout)["plan_length"]
        true_shortest = len(blocks_world.shortest_plan(blocks_world.arrangement(on)))
        rows.append({"start": start, "length": length, "true_shortest": true_shortest,
                     "shortest": length == true_shortest})
    replays = [("replay", plans[start], "--config", CONFIG, "--cell", CELL, "--seed", i, "--json")
               for i, start in enumerate(STARTS)]
    for row, proc in zip(rows, symbolctl_each(replays, expect=(0, 1))):
        replayed = json.loads(proc.stdout)
        states = observed_states(replayed)
        row.update(doubled=sorted({d for state in states for d in doubled(state, config)}),
                   success=replayed["success"], replans=replayed["replans"],
                   collisions=sum(s["collision"] is not None for s in replayed["steps"]),
                   tower_mm=round(tower_error(replayed["final_scene"], pads) * 1000, 1))
    say(f"   {'start':24s} {'plan length':>11s} {'true shortest':>13s} {'two on one':>10s} {'tower mm':>9s} "
        f"{'replay':>7s} {'replans':>8s} {'collisions':>10s}")
    for r in rows:
        say(f"   {r['start']:24s} {r['length']:11d} {r['true_shortest']:13d} {', '.join(r['doubled']) or 'none':>10s} "
            f"{r['tower_mm']:9.1f} {'success' if r['success'] else 'FAILED':>7s} {r['replans']:8d} "
            f"{r['collisions']:10d}")
    ok = all(r["success"] and r["shortest"] and not r["doubled"] and not r["collisions"]
             and r["tower_mm"] <= TOLERANCE * 1000 for r in rows)
    say(f"   {sum(r['success'] for r in rows)}/{len(rows)} replays built the tower; every plan as long as the "
        f"true shortest: {all(r['shortest'] for r in rows)}; no pad or block holding two blocks: "
        f"{not any(r['doubled'] for r in rows)}; {sum(r['collisions'] for r in rows)} collisions; tower within "
        f"{TOLERANCE * 100:.0f} cm: {all(r['tower_mm'] <= TOLERANCE * 1000 for r in rows)} "
        f"(worst {max(r['tower_mm'] for r in rows):.1f} mm)")
    write_atomic(out / "summary.json", json.dumps({"rows": rows, "ok": ok}, indent=1) + "\n")
    say(f"\nStacking done in {time.perf_counter() - t_start:.0f} s. Files: {shown(library)}/, "
        f"{shown(out)}/{{demos,traces,scenes,plans}}, {shown(out / 'skill_graph.png')}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
