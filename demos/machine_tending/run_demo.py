"""The machine-tending demo, end to end, through the `symbolctl` command line (`make demo`).

1. tune: the tuning report of configs/machine_tending.yaml with its labelled examples;
2. record the demonstration scripts (scripts/*.yaml) with `symbolctl sim record` (reused when already there);
3. ground each into a trace, and learn the skill library into domains/machine_tending/;
4. for each of the 9 stable poses: plan from the observed scene and replay on the arm;
5. a perturbed run that recovers by replanning (recorded, grounded again: goal reached?);
6. the paper's Test 3 (a missing bridge skill: no plan, the diagnosis, then taught: solved) and
   Test 4 (an added shortcut shortens the plan).

    python demos/machine_tending/run_demo.py [--out out/machine_tending] [--library domains/machine_tending]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

import skill_lists  # noqa: E402
from demo_cli import demo_paths, say, shown, symbolctl, symbolctl_each, write_observed_scene  # noqa: E402

from symbolctl.files import write_atomic  # noqa: E402
from symbolctl.formats.cell import Placement  # noqa: E402
from symbolctl.formats.cell_yaml import load_cell  # noqa: E402
from symbolctl.formats.config import load_config  # noqa: E402
from symbolctl.formats.goal import load_goal  # noqa: E402
from symbolctl.formats.skills import load_library  # noqa: E402
from symbolctl.planning.diagnosis import shortest_plan_length_bfs  # noqa: E402
from symbolctl.planning.waypoints import TaskPlanner  # noqa: E402
from symbolctl.sim import Simulator  # noqa: E402
from symbolctl.sim.model import default_cell_path  # noqa: E402

CONFIG = ROOT / "configs/machine_tending.yaml"
EXAMPLES = ROOT / "configs/machine_tending.examples.yaml"
GOAL = ROOT / "configs/machine_tending.goal.yaml"
CELL = default_cell_path()


def scene_file(path: Path, pose: str, seed: int) -> Path:
    """The scene the robot observes from its scan pose with the workpiece in `pose`, as a scene YAML."""
    sim = Simulator.from_cell(CELL, seed=seed)
    sim.place("workpiece", Placement(pose, support="stand"))
    sim.move_to_scan_pose()
    return write_observed_scene(sim, load_config(CONFIG), path,
                                f"the workpiece in {pose} (simulated camera, seed {seed})")


def _failure(result: dict[str, Any]) -> str | None:
    """Why a `replay --json` run did not reach the goal (None when it did)."""
    if result["success"]:
        return None
    failed = [f"step {s['index']} {s['skill']}: {s['note']}" for s in result["steps"] if s["outcome"] == "failed"]
    return result["failure"] or "; ".join(failed) or "goal not observed"


def learn(traces: list[Path], library: Path, *extra: Any) -> dict[str, Any]:
    proc = symbolctl("learn-skill", *traces, "--config", CONFIG, "--out", library, *extra, "--json", quiet=True)
    return json.loads(proc.stdout)


def plan(scene: Path, library: Path, out: Path, expect: tuple[int, ...] = (0,)) -> tuple[int, dict[str, Any]]:
    proc = symbolctl("plan", scene, "--library", library, "--goal", GOAL, "--config", CONFIG, "-o", out, "--json",
                     expect=expect, quiet=True)
    return proc.returncode, json.loads(proc.stdout)


def main() -> int:
    out, library = demo_paths(__doc__.splitlines()[0], "machine_tending")
    t_start = time.perf_counter()
    config = load_config(CONFIG)

    say("== 1. Tuning the partitions (the paper's Table 3, 9 stable poses, door open/closed)")
    proc = symbolctl("evaluate-partition", CONFIG, "--examples", EXAMPLES, "--plot", out / "tuning.png", "--json")
    report = json.loads(proc.stdout)
    gripper = report["relations"][0]
    say(f"   9 poses -> {len({e['orientation_symbol'] for e in gripper['examples']})} distinct symbols, "
        f"min margin {min(e['orientation_margin_deg'] for e in gripper['examples']):.1f} deg, "
        f"{len(report['errors'])} tuning errors, {len(report['warnings'])} warnings")

    say("\n== 2. Recording the demonstrations on the simulated arm")
    demos = out / "demos"
    missing = [s for s in skill_lists.SKILLS if not (demos / f"{s}.mcap").exists()]
    if missing:
        t = time.perf_counter()
        target = demos / f"{missing[0]}.mcap" if len(missing) == 1 else demos
        symbolctl("sim", "record", *[skill_lists.script(s) for s in missing], "-o", target, quiet=len(missing) > 1)
        if len(missing) > 1:
            say(f"$ symbolctl sim record {shown(skill_lists.SCRIPTS)}/*.yaml -o {shown(demos)}")
        seconds = time.perf_counter() - t
        say(f"   recorded {len(missing)} demonstrations into {shown(demos)} in {seconds:.1f} s")
    else:
        say(f"   reusing the {len(skill_lists.SKILLS)} demonstrations in {shown(demos)}")

    say("\n== 3. Grounding them and learning the skill library")
    traces = {skill: out / "traces" / f"{skill}.jsonl" for skill in skill_lists.SKILLS}
    say(f"$ symbolctl ground {shown(demos / 'load.mcap')} --config {shown(CONFIG)} -o {shown(traces['load'])}"
        "  (and the other 19)")
    symbolctl_each([("ground", demos / f"{skill}.mcap", "--config", CONFIG, "-o", traces[skill])
                    for skill in skill_lists.SKILLS])
    result = learn(list(traces.values()), library, "--graph", out / "skill_graph.png", "--examples", EXAMPLES)
    say(f"$ symbolctl learn-skill {shown(out)}/traces/*.jsonl --config configs/machine_tending.yaml "
        f"--out {shown(library)} --graph ...")
    say(f"   {result['library_size']} skills: {', '.join(r['skill'] for r in result['skills'])}")

    say("\n== 4. Planning and replaying from each of the 9 stable poses (goal: loaded, door closed)")
    lib = load_library(library)
    planner = TaskPlanner(lib, config)
    goal = load_goal(GOAL, config)
    rows, replays = [], []
    for i, pose in enumerate(p.name for p in load_cell(CELL).object("workpiece").stable_poses):
        scene = scene_file(out / "scenes" / f"pose_{i}.yaml", pose, seed=i)
        plan_path = out / "plans" / f"pose_{i}.yaml"
        _, summary = plan(scene, library, plan_path)
        from symbolctl.grounding.initial_state import initial_scene

        state, _ = initial_scene(scene, config)
        problem = planner.problem(state, goal)
        shortest = shortest_plan_length_bfs(planner.domain, problem.objects, problem.init, problem.goal)
        rows.append([pose, summary["plan_length"], summary["plan_length"] == shortest, summary["planner_ms"]])
        replays.append(("replay", plan_path, "--config", CONFIG, "--seed", i, "--json"))
    # after planning (its times are measured alone); each plan replayed kinematically and under physics
    done = symbolctl_each(replays + [(*args, "--physics") for args in replays], expect=(0, 1))
    for row, kinematic, physics in zip(rows, done[:len(rows)], done[len(rows):]):
        replayed, phys = json.loads(kinematic.stdout), json.loads(physics.stdout)
        row += [replayed["success"], replayed["replans"], sum(s["collision"] is not None for s in replayed["steps"]),
                phys["success"], _failure(phys)]
    say(f"   {'start pose':10s} {'plan length':>11s} {'shortest (BFS)':>15s} {'planner ms':>11s} "
        f"{'replay':>7s} {'replans':>8s} {'collisions':>10s} {'physics':>8s}")
    for pose, length, shortest, ms, ok, replans, collisions, phys_ok, why in rows:
        say(f"   {pose:10s} {length:11d} {'yes' if shortest else 'NO':>15s} {ms:11.1f} "
            f"{'success' if ok else 'FAILED':>7s} {replans:8d} {collisions:10d} "
            f"{'success' if phys_ok else 'FAILED':>8s}" + ("" if phys_ok else f"  {why}"))
    successes = sum(r[4] for r in rows)
    mean_ms = sum(r[3] for r in rows) / len(rows)
    say(f"   {successes}/9 replays reached the goal; every plan shortest: {all(r[2] for r in rows)}; "
        f"{sum(r[6] for r in rows)} collisions (every motion checked); mean planner time {mean_ms:.1f} ms "
        "(the paper: 150 ms)")
    say(f"   physics (replay --physics: MuJoCo's dynamics, the part carried by friction): "
        f"{sum(r[7] for r in rows)}/9 reached the goal")

    say("\n== 5. A disturbance: after the first skill somebody puts the workpiece back in Pose 4")
    run = out / "runs" / "perturbed.mcap"
    proc = symbolctl("replay", out / "plans/pose_6.yaml", "--config", CONFIG, "--perturb", "1:workpiece=Pose 4",
                     "--record", run, "--snapshots", out / "snapshots", "--json", expect=(0, 1))
    perturbed = json.loads(proc.stdout)
    say(f"   steps: {' -> '.join(s['skill'] for s in perturbed['steps'])}")
    say(f"   {perturbed['replans']} replan(s); goal reached: {perturbed['success']}"
        + (f"; {perturbed['snapshot_note']}" if perturbed.get("snapshot_note") else
           f"; {len(perturbed['snapshots'])} snapshots in {shown(out / 'snapshots')}"))
    proc = symbolctl("ground", run, "--config", CONFIG, "-o", out / "runs/perturbed.jsonl", "--json")
    from symbolctl.formats.trace import read_trace

    final = read_trace(out / "runs/perturbed.jsonl").states()[-1][1]
    say(f"   the recorded run, grounded again, ends in the goal state: {goal <= final}")

    say("\n== 6. The paper's Test 3: a library missing the bridge between two parts of the graph")
    test3 = out / "test3"
    kept = [traces[s] for s in skill_lists.SKILLS if s not in skill_lists.TEST3_MISSING]
    learnt3 = learn(kept, test3 / "library", "--graph", test3 / "skill_graph.png", "--examples", EXAMPLES)
    labels = {e["atoms"][0].split("(")[0]: e["name"] for e in gripper["examples"]}
    say(f"   the skill graph ({shown(test3 / 'skill_graph.png')}): "
        f"{', '.join(labels.get(n, n) for n in learnt3['graph_stuck'])} cannot reach Pose 0")
    code, diag = plan(out / "scenes/pose_1.yaml", test3 / "library", test3 / "plan.yaml", expect=(3,))
    say(f"   from Pose 1: exit {code}, {diag['reason']}")
    for line in diag["diagnosis"]:
        say(f"     {line}")
    say(f"   the user teaches {skill_lists.TEST3_BRIDGE}:")
    learn([traces[skill_lists.TEST3_BRIDGE]], test3 / "library", "--library", test3 / "library")
    _, solved = plan(out / "scenes/pose_1.yaml", test3 / "library", test3 / "plan.yaml")
    say(f"   from Pose 1 now: {solved['plan_length']} steps: {' '.join(solved['actions'])}")

    say("\n== 7. The paper's Test 4: an added skill shortens the plan")
    test4 = out / "test4"
    kept = [traces[s] for s in skill_lists.SKILLS if s != skill_lists.TEST4_SHORTCUT]
    learn(kept, test4 / "library")
    _, before = plan(out / "scenes/pose_4.yaml", test4 / "library", test4 / "plan.yaml")
    learn([traces[skill_lists.TEST4_SHORTCUT]], test4 / "library", "--library", test4 / "library")
    _, after = plan(out / "scenes/pose_4.yaml", test4 / "library", test4 / "plan.yaml")
    say(f"   from Pose 4: {before['plan_length']} steps; after teaching {skill_lists.TEST4_SHORTCUT}: "
        f"{after['plan_length']} steps")

    say(f"\nDone in {time.perf_counter() - t_start:.0f} s. Files:")
    say(f"   skill library      {shown(library)}/"
        "{skills.yaml, domain.pddl}")
    for label, path in (("skill graph", out / "skill_graph.png"), ("tuning plot", out / "tuning.png"),
                        ("Test 3 graph", test3 / "skill_graph.png"), ("demonstrations", demos),
                        ("traces", out / "traces"), ("plans", out / "plans"), ("perturbed run", run),
                        ("snapshots", out / "snapshots")):
        say(f"   {label:18s} {shown(path)}")
    ok = successes == 9 and all(r[2] for r in rows) and not any(r[6] for r in rows) and perturbed["success"]
    ok = ok and code == 3
    ok = ok and after["plan_length"] < before["plan_length"]
    write_atomic(out / "summary.json", json.dumps({
        "rows": [{"start": pose, "length": length, "shortest": shortest, "planner_ms": ms, "success": success,
                  "replans": replans, "collisions": collisions, "physics": physics, "physics_failure": why}
                 for pose, length, shortest, ms, success, replans, collisions, physics, why in rows],
        "perturbed_success": perturbed["success"], "test3_exit": code,
        "test4_lengths": [before["plan_length"], after["plan_length"]], "ok": ok}, indent=1) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
