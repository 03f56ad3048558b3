"""The kitting demo, end to end, through the `symbolctl` command line (the second half of `make demo`).

Two trays, two slots each, two workpieces of one type (demos/kitting/cell.yaml):

1. record the one demonstration script (scripts/move_wp1_a1_b1.yaml: wp1 from slot_a1 to slot_b1)
   with `symbolctl sim record`;
2. ground it with the type relations of kitting.yaml and learn the lifted `move` into domains/kitting/;
3. from every start arrangement of the two parts in the four slots (12), plan for "both parts on
   tray B" and replay the plan on the simulated arm. Each row checks: the plan is shortest (BFS),
   no slot ever holds two parts (in every state the replay observed), the grasp and the lift of
   every step are within 1 cm of the part that step moves (and the release within 1 cm of its
   slot), and the goal is reached.

    python demos/kitting/run_demo.py [--out out/kitting] [--library domains/kitting]
"""

from __future__ import annotations

import itertools
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE.parent))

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
from symbolctl.formats.config import load_config  # noqa: E402
from symbolctl.formats.goal import load_goal  # noqa: E402
from symbolctl.formats.plan import read_plan  # noqa: E402
from symbolctl.formats.skills import load_library  # noqa: E402
from symbolctl.geometry.pose import Pose  # noqa: E402
from symbolctl.grounding.initial_state import initial_scene  # noqa: E402
from symbolctl.planning.diagnosis import shortest_plan_length_bfs  # noqa: E402
from symbolctl.planning.waypoints import TaskPlanner  # noqa: E402
from symbolctl.sim import Simulator  # noqa: E402

CELL = HERE / "cell.yaml"
CONFIG = HERE / "kitting.yaml"
GOAL = HERE / "goal.yaml"
SCRIPT = HERE / "scripts/move_wp1_a1_b1.yaml"
SLOTS = ("slot_a1", "slot_a2", "slot_b1", "slot_b2")
PARTS = ("wp1", "wp2")
TOLERANCE = 0.01  # m: how near the part moved (or its slot) the grasp, lift and release must be


def scene_file(path: Path, slots: dict[str, str], seed: int) -> Path:
    """The scene the robot observes from its scan pose with each part in its slot, as a scene YAML."""
    sim = Simulator.from_cell(CELL, seed=seed)
    for part in slots:
        sim.remove(part)  # out of the cell's start slots first: a slot the cell starts another part in is free
    for part, slot in slots.items():
        sim.place(part, Placement("flat", at=slot))
    sim.move_to_scan_pose()
    where = ", ".join(f"{part} in {slot}" for part, slot in slots.items())
    return write_observed_scene(sim, load_config(CONFIG), path, f"{where} (simulated camera, seed {seed})")


def waypoint_misses(plan_path: Path, config: Any, slot_poses: dict[str, Pose]) -> tuple[float, list[str]]:
    """The largest distance (m) of a step's grasp and lift from the part it moves, and of its release from
    the slot it fills, over the plan; and what is off by more than `TOLERANCE`."""
    plan = read_plan(plan_path)
    poses = dict(plan.initial_poses() or {})
    kind = {e.name: e.type for e in config.entities}
    worst, misses = 0.0, []
    for k, step in enumerate(plan.steps, start=1):
        part = next(a for a in step["arguments"] if kind.get(a) == "Workpiece")
        slot = next(a for a in step["arguments"]
                    if kind.get(a) == "Slot" and any(atom[1:] == [a, part] for atom in step["expected_state"]))
        at = poses[part].position
        waypoints = step["waypoints"]
        grasp = next(i for i, w in enumerate(waypoints) if w["kind"] == "grasp")
        release = next(i for i, w in enumerate(waypoints) if w["kind"] == "release")
        checks = [("grasp", np.linalg.norm(np.asarray(waypoints[grasp]["position"]) - at)),
                  # The lift goes straight up from the part: horizontally within the tolerance of it.
                  ("lift", np.linalg.norm(np.asarray(waypoints[grasp + 1]["position"][:2]) - at[:2])),
                  ("release", np.linalg.norm(np.asarray(waypoints[release]["position"][:2])
                                             - slot_poses[slot].position[:2]))]
        for label, distance in checks:
            worst = max(worst, float(distance))
            if distance > TOLERANCE:
                misses.append(f"step {k} {label} {distance * 1000:.0f} mm off")
        for name, pose in (step.get("expected_poses") or {}).items():
            poses[name] = Pose.of(pose["position"], pose["orientation"])
    return worst, misses


def main() -> int:
    out, library = demo_paths(__doc__.splitlines()[0], "kitting")
    t_start = time.perf_counter()
    config = load_config(CONFIG)

    say("== Kitting 1. Recording the demonstration: wp1 from slot_a1 to slot_b1 (wp2 in slot_a2)")
    demo = out / "demos" / f"{SCRIPT.stem}.mcap"
    if demo.exists():
        say(f"   reusing {shown(demo)}")
    else:
        symbolctl("sim", "record", SCRIPT, "--cell", CELL, "-o", demo)

    say("\n== Kitting 2. Grounding it with relations by type, and learning the lifted skill")
    proc = symbolctl("evaluate-partition", CONFIG, "--json", quiet=True)
    relations = json.loads(proc.stdout)["relations"]
    say(f"   kitting.yaml's 3 type relations expand to {len(relations)} entity pairs")
    trace = out / "traces" / f"{SCRIPT.stem}.jsonl"
    symbolctl("ground", demo, "--config", CONFIG, "-o", trace)
    proc = symbolctl("learn-skill", trace, "--config", CONFIG, "--out", library, "--graph", out / "skill_graph.png",
                     "--json")
    learnt = json.loads(proc.stdout)
    say(f"   {learnt['library_size']} skill: {', '.join(r['skill'] for r in learnt['skills'])} "
        f"({shown(library)})")

    say("\n== Kitting 3. Every start arrangement of the two parts in the four slots (goal: both on tray B)")
    planner = TaskPlanner(load_library(library), config)
    goal = load_goal(GOAL, config)
    slot_poses = {name: Pose.of(*pose) for name, pose in Simulator.from_cell(CELL).frame_poses().items()
                  if name in SLOTS}
    rows, replays = [], []
    for i, (s1, s2) in enumerate(itertools.permutations(SLOTS, 2)):
        name = f"{s1[5:]}_{s2[5:]}"
        scene = scene_file(out / "scenes" / f"{name}.yaml", {"wp1": s1, "wp2": s2}, seed=i)
        plan_path = out / "plans" / f"{name}.yaml"
        proc = symbolctl("plan", scene, "--library", library, "--goal", GOAL, "--config", CONFIG, "-o", plan_path,
                         "--json", quiet=True)
        summary = json.loads(proc.stdout)
        state, _ = initial_scene(scene, config)
        problem = planner.problem(state, goal)
        shortest = shortest_plan_length_bfs(planner.domain, problem.objects, problem.init, problem.goal)
        worst, misses = waypoint_misses(plan_path, config, slot_poses)
        rows.append({"start": f"wp1 {s1[5:]}, wp2 {s2[5:]}", "length": summary["plan_length"],
                     "shortest": summary["plan_length"] == shortest, "worst_mm": worst * 1000, "misses": misses})
        replays.append(("replay", plan_path, "--config", CONFIG, "--cell", CELL, "--seed", i, "--json"))
    for row, proc in zip(rows, symbolctl_each(replays, expect=(0, 1))):
        replayed = json.loads(proc.stdout)
        states = observed_states(replayed)
        crowded = sorted({slot for state in states for slot in crowded_places(state, config, "Slot", "Workpiece")})
        row.update(crowded=crowded, success=replayed["success"], replans=replayed["replans"])
    say(f"   {'start':16s} {'plan length':>11s} {'shortest (BFS)':>15s} {'two in a slot':>14s} "
        f"{'worst wp mm':>12s} {'replay':>7s} {'replans':>8s}")
    for r in rows:
        say(f"   {r['start']:16s} {r['length']:11d} {'yes' if r['shortest'] else 'NO':>15s} "
            f"{', '.join(r['crowded']) or 'none':>14s} {r['worst_mm']:12.1f} "
            f"{'success' if r['success'] else 'FAILED':>7s} {r['replans']:8d}")
        for miss in r["misses"]:
            say(f"     {miss}")
    ok = all(r["success"] and r["shortest"] and not r["crowded"] and not r["misses"] for r in rows)
    successes = sum(r["success"] for r in rows)
    say(f"   {successes}/{len(rows)} replays reached the goal; "
        f"every plan shortest: {all(r['shortest'] for r in rows)}; "
        f"no slot with two parts: {not any(r['crowded'] for r in rows)}; grasp, lift and release within "
        f"{TOLERANCE * 100:.0f} cm: {not any(r['misses'] for r in rows)} "
        f"(worst {max(r['worst_mm'] for r in rows):.1f} mm)")
    write_atomic(out / "summary.json", json.dumps({"rows": rows, "ok": ok}, indent=1) + "\n")
    say(f"\nKitting done in {time.perf_counter() - t_start:.0f} s. Files: {shown(library)}/, "
        f"{shown(out)}/{{demos,traces,scenes,plans}}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
