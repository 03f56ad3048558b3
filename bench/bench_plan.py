"""Planner speed on the default path, each figure beside a baseline measured in the same run.

    .venv/bin/python bench/bench_plan.py [--quick] [--json] [--out DIR]

1. `symbolctl plan --json` on the committed machine-tending library from the 9 stable poses:
   the median `planner_ms` of the default path (the direct translator, its grounding reused, the
   search process started while the scene is grounded) beside `--translator fast-downward` (Fast
   Downward's own translator, the reference) and unified-planning's OneshotPlanner
   `fast-downward` with `astar(blind())` on the same problems, parsed beforehand. Plan lengths must be identical.
2. A `TaskPlanner` replan (what `replay` does after a skill: plan from another state, the previous
   plan having started the next search process) beside the same replan with nothing started
   ahead and Fast Downward's translator (the path before).
3. The whole `symbolctl plan` process beside the interpreter floor, `python -c "import numpy, yaml"` (and
   `plan` with the skill library not yet in the cache of parsed files, `symbolctl.inputs`).
4. Growth: libraries of 10 skills over 10 poses and of 100 to 1,000 over 100 poses on the default path,
   with Fast Downward's translator beside it (same plan lengths); a table, and a picture in DIR.

Runs alternate between candidate and baseline, and figures are medians: the machine is shared, so
read ratios, not digits. Byte-code caching is switched on for the child processes (the floor has it).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from symbolctl.formats.pddl import Action, Domain  # noqa: E402
from symbolctl.planning.fast_downward import Planner  # noqa: E402

ENTITIES = ("Gripper", "Workpiece", "MachineDoor", "MachineJaws")
TYPES = {"Gripper": "Gripper", "Workpiece": "Workpiece", "MachineDoor": "MachineDoor",
         "MachineJaws": "MachineJaw"}
DOOR_CLOSED, DOOR_OPEN, LOADED = ("isInRelativePosition_43", "isInRelativePosition_41",
                                  "isInRelativePosition_0")
MACHINE_TENDING_EDGES = ((1, 0), (0, 1), (2, 0), (3, 1), (4, 3), (5, 4), (6, 1), (7, 6), (8, 7),
                         (2, 5), (5, 2), (3, 8), (8, 3), (6, 7), (4, 0))
GOAL = frozenset({(LOADED, "MachineJaws", "Workpiece"), (DOOR_CLOSED, "WRF", "MachineDoor")})


def orient(pose: int) -> str:
    # Spread the symbols over the 125 bins of a 5-per-axis partition, like real ones.
    return f"isInRelativeOrientation_{(pose * 37) % 125 if pose < 125 else pose}"


def library(n_poses: int, edges: tuple[tuple[int, int], ...]) -> Domain:
    """Reorientations along `edges`, open/close door, load (from Pose 0 with the door open)."""
    g, w, d, j = "?n0", "?n1", "?n2", "?n3"
    actions = [Action(f"s_{k}", (g, w),
                      frozenset({("isAGripper", g), ("isAWorkpiece", w), (orient(a), g, w)}),
                      frozenset({(orient(b), g, w)}), frozenset({(orient(a), g, w)}))
               for k, (a, b) in enumerate(edges)]
    door = "?n0"
    actions += [
        Action("open_door", (door,), frozenset({("isAMachineDoor", door),
                                                (DOOR_CLOSED, "WRF", door)}),
               frozenset({(DOOR_OPEN, "WRF", door)}), frozenset({(DOOR_CLOSED, "WRF", door)})),
        Action("close_door", (door,), frozenset({("isAMachineDoor", door),
                                                 (DOOR_OPEN, "WRF", door)}),
               frozenset({(DOOR_CLOSED, "WRF", door)}), frozenset({(DOOR_OPEN, "WRF", door)})),
        Action("load", (g, w, d, j),
               frozenset({("isAGripper", g), ("isAWorkpiece", w), ("isAMachineDoor", d),
                          ("isAMachineJaw", j), (orient(0), g, w), (DOOR_OPEN, "WRF", d)}),
               frozenset({(LOADED, j, w), (LOADED, d, w)}), frozenset({(orient(0), g, w)}))]
    predicates = {f"isA{t}": 1 for t in TYPES.values()}
    predicates.update({orient(p): 2 for p in range(n_poses)})
    predicates.update({DOOR_CLOSED: 2, DOOR_OPEN: 2, LOADED: 2})
    return Domain("machine-tending", predicates, ("WRF",), tuple(actions))


def initial_state(pose: int) -> frozenset:
    atoms = {(f"isA{TYPES[e]}", e) for e in ENTITIES}
    atoms |= {(orient(pose), "Gripper", "Workpiece"), (DOOR_CLOSED, "WRF", "MachineDoor")}
    return frozenset(atoms)


def synthetic_edges(n_poses: int, n_skills: int, rng: random.Random) -> tuple:
    """A path n-1 -> … -> 0 (so every pose can be loaded) plus random distinct arcs."""
    edges = {(p, p - 1) for p in range(1, n_poses)}
    while len(edges) < n_skills:
        a, b = rng.randrange(n_poses), rng.randrange(n_poses)
        if a != b:
            edges.add((a, b))
    return tuple(sorted(edges))[:max(n_skills, n_poses - 1)]


def median_ms(samples: list[float]) -> float:
    return statistics.median(samples)


def child_env() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


SCENE = """\
Gripper: {position: [0.4, -0.3, 0.45], orientation: [1, 0, 0, 0]}
Workpiece: {position: [0.4, -0.3, 0.06], orientation: %s}
MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}
MachineJaws: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}
"""


def pose_scenes(tmp: Path) -> list[Path]:
    """Scene files of the 9 stable poses of the tuning examples, the door closed."""
    import yaml

    examples = yaml.safe_load((ROOT / "configs/machine_tending.examples.yaml").read_text())["examples"]
    scenes = []
    for i in range(9):
        pose = next(e for e in examples if e["name"] == f"Pose {i}")["scene"]["Workpiece"]["orientation"]
        scenes.append(tmp / f"pose_{i}.yaml")
        scenes[-1].write_text(SCENE % pose)
    return scenes


def plan_command(scene: Path, output: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "symbolctl", "plan", str(scene), "-l", "domains/machine_tending",
            "-g", "configs/machine_tending.goal.yaml", "-c", "configs/machine_tending.yaml", "-o", str(output),
            "--json", *extra]


def cli_planner_ms(scenes: list[Path], tmp: Path, repeats: int) -> dict[str, tuple[list[float], list[int]]]:
    """`planner_ms` and plan lengths of `plan --json` processes, default and Fast Downward's translator
    alternating."""
    variants = {"default (auto: direct)": (), "--translator fast-downward": ("--translator", "fast-downward")}
    out: dict[str, tuple[list[float], list[int]]] = {name: ([], []) for name in variants}
    for _ in range(repeats):
        for scene in scenes:
            for name, extra in variants.items():
                proc = subprocess.run(plan_command(scene, tmp / "plan.yaml", *extra), cwd=ROOT, env=child_env(),
                                      check=True, capture_output=True, text=True)
                summary = json.loads(proc.stdout)
                out[name][0].append(summary["planner_ms"])
                out[name][1].append(summary["plan_length"])
    return out


def unified_planning_ms(scenes: list[Path], repeats: int) -> tuple[list[float], list[int]]:
    """OneshotPlanner fast-downward, A* search, on the problems `plan` wrote, parsed beforehand (not counted)."""
    import unified_planning.shortcuts as ups
    from unified_planning.io import PDDLReader

    ups.get_environment().credits_stream = None
    problems = [PDDLReader().parse_problem(str(ROOT / "domains/machine_tending/domain.pddl"),
                                           str(scene.with_suffix(".problem.pddl"))) for scene in scenes]
    times, lengths = [], []
    # fast-downward-opt (A* with LM-cut) refuses the axioms Fast Downward's translator makes of the load skill's
    # free place (a forall); A* with blind search takes them and stays optimal.
    with ups.OneshotPlanner(name="fast-downward", params={"fast_downward_search_config": "astar(blind())"}) as engine:
        for _ in range(repeats):
            for problem in problems:
                t = time.perf_counter()
                result = engine.solve(problem)
                times.append((time.perf_counter() - t) * 1e3)
                lengths.append(len(result.plan.actions))
    return times, lengths


def replan_ms(scenes: list[Path], repeats: int) -> dict[str, list[float]]:
    """`TaskPlanner.plan` from each pose in turn, as `replay` replans: 0.1 s after the previous plan (the arm
    moving; a skill takes seconds), which started the next search process. Beside it, alternating, the same
    with nothing started ahead, and with Fast Downward's translator too (the path before)."""
    from symbolctl.formats.config import load_config
    from symbolctl.formats.goal import load_goal
    from symbolctl.formats.skills import load_library
    from symbolctl.grounding.initial_state import initial_scene
    from symbolctl.planning.translators import FastDownwardTranslator
    from symbolctl.planning.waypoints import TaskPlanner

    config = load_config(ROOT / "configs/machine_tending.yaml")
    library = load_library(ROOT / "domains/machine_tending")
    goal = load_goal(ROOT / "configs/machine_tending.goal.yaml", config)
    states = [initial_scene(scene, config)[0] for scene in scenes]
    default = TaskPlanner(library, config)
    reference = Planner(default.domain, translator="fast-downward")
    default.plan(states[-1], goal)  # the first plan grounds the library and starts a search process
    out: dict[str, list[float]] = {"TaskPlanner replan (default)": [], "the whole TaskPlanner.plan call": [],
                                   "nothing started ahead (direct)": [],
                                   "nothing started ahead, Fast Downward's translator": []}
    for _ in range(repeats):
        for state in states:
            time.sleep(0.1)
            t = time.perf_counter()
            r = default.plan(state, goal)  # and starts the next search process
            out["the whole TaskPlanner.plan call"].append((time.perf_counter() - t) * 1e3)
            out["TaskPlanner replan (default)"].append(r.translate_ms + r.search_ms)
            default.planner.close()
            time.sleep(0.1)
            r = default.planner.plan_problem(default.problem(state, goal))
            out["nothing started ahead (direct)"].append(r.translate_ms + r.search_ms)
            time.sleep(0.1)
            reference.sas_translator = FastDownwardTranslator(reference.domain, reference.domain_text)  # no cache
            r = reference.plan_problem(default.problem(state, goal))
            out["nothing started ahead, Fast Downward's translator"].append(r.translate_ms + r.search_ms)
            default.planner.prepare()
    default.planner.close()
    return out


def process_ms(scenes: list[Path], tmp: Path, repeats: int) -> dict[str, list[float]]:
    """Wall time of whole processes, alternating: `symbolctl plan` from Pose 6 and the interpreter floor, and
    `plan` with an empty cache of parsed files (`symbolctl.inputs`: the skill library parsed by PyYAML again)."""
    cold = "symbolctl plan, the skill library not in the cache"
    runs = {"symbolctl plan (default)": plan_command(scenes[6], tmp / "plan.yaml"),
            'floor: python -c "import numpy, yaml"': [sys.executable, "-c", "import numpy, yaml"],
            cold: plan_command(scenes[6], tmp / "plan.yaml")}
    for cmd in runs.values():  # warm the file cache and write the byte-code caches
        subprocess.run(cmd, cwd=ROOT, env=child_env(), check=True, capture_output=True)
    out: dict[str, list[float]] = {name: [] for name in (*runs, *(f"{name}, CPU" for name in runs))}
    for i in range(repeats):
        for name, cmd in runs.items():
            env = child_env() if name != cold else dict(child_env(), XDG_CACHE_HOME=str(tmp / f"cache-{i}"))
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, env=env, check=True, capture_output=True)
            out[name].append((time.perf_counter() - t) * 1e3)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            out[f"{name}, CPU"].append((after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime) * 1e3)
    return out


def growth(quick: bool, repeats: int) -> list[dict]:
    """Planner time against library size on the default path (search process started ahead, 0.1 s before
    each plan), Fast Downward's translator beside it (nothing started ahead: the path before); the first
    default plan of a library grounds it."""
    from symbolctl.planning.translators import FastDownwardTranslator

    rng = random.Random(4)
    sizes = [(10, 10), (100, 100), (300, 100), (1000, 100)]
    rows = []
    print(f"{'skills':>6s} {'poses':>6s} {'default ms':>10s} {'translate':>9s} {'search':>7s} {'1st plan':>8s} "
          f"{'fd-translator ms':>16s} {'ratio':>6s} {'plan lengths':>13s}")
    for n_skills, n_poses in sizes:
        domain = library(n_poses, synthetic_edges(n_poses, n_skills, rng))
        starts = [n_poses - 1, n_poses // 2, n_poses // 3]
        default, reference = Planner(domain), Planner(domain, translator="fast-downward")
        first = default.plan(ENTITIES, initial_state(starts[0]), GOAL)
        results, reference_ms, lengths, reference_lengths = [], [], [], []
        for _ in range(1 if quick else repeats):
            for pose in starts:
                default.prepare()
                time.sleep(0.1)
                results.append(default.plan(ENTITIES, initial_state(pose), GOAL))
                ref = reference.plan_problem(reference.problem(ENTITIES, initial_state(pose), GOAL))
                reference.sas_translator = FastDownwardTranslator(domain, reference.domain_text)  # no cache
                reference_ms.append(ref.translate_ms + ref.search_ms)
                lengths.append(results[-1].length)
                reference_lengths.append(ref.length)
        default.close()
        assert lengths == reference_lengths, (n_skills, n_poses, lengths, reference_lengths)
        row = {"skills": n_skills, "poses": n_poses,
               "median_ms": round(median_ms([r.translate_ms + r.search_ms for r in results]), 2),
               "translate_ms": round(median_ms([r.translate_ms for r in results]), 2),
               "search_ms": round(median_ms([r.search_ms for r in results]), 2),
               "first_plan_ms": round(first.translate_ms + first.search_ms, 2),
               "fast_downward_translator_ms": round(median_ms(reference_ms), 2),
               "plan_lengths": lengths[:len(starts)]}
        rows.append(row)
        print(f"{n_skills:6d} {n_poses:6d} {row['median_ms']:10.1f} {row['translate_ms']:9.2f} "
              f"{row['search_ms']:7.1f} {row['first_plan_ms']:8.1f} {row['fast_downward_translator_ms']:16.1f} "
              f"{row['fast_downward_translator_ms'] / row['median_ms']:5.1f}x "
              f"{'/'.join(map(str, row['plan_lengths'])):>13s}")
    return rows


def growth_plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for key, label in (("median_ms", "default (direct translator)"),
                       ("first_plan_ms", "default, first plan of a library (grounds it)"),
                       ("fast_downward_translator_ms", "Fast Downward's translator")):
        ax.plot([r["skills"] for r in rows], [r[key] for r in rows], marker="o", label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("skills in the library (10 poses, then 100)")
    ax.set_ylabel("planner ms (median of 3 start poses)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "bench", help="where the growth picture goes")
    args = parser.parse_args()
    repeats = 1 if args.quick else 3
    report: dict = {}
    import tempfile

    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        scenes = pose_scenes(tmp)
        for scene in scenes:  # the problem files unified-planning reads
            subprocess.run(plan_command(scene, scene.with_suffix(".plan.yaml")), cwd=ROOT, env=child_env(),
                           check=True, capture_output=True)
            scene.with_suffix(".plan.problem.pddl").rename(scene.with_suffix(".problem.pddl"))
        cli = cli_planner_ms(scenes, tmp, repeats)
        up_times, up_lengths = unified_planning_ms(scenes, 1)
        default_ms, default_lengths = cli["default (auto: direct)"]
        fd_ms, fd_lengths = cli["--translator fast-downward"]
        assert default_lengths == fd_lengths and default_lengths[:9] == up_lengths, (default_lengths, fd_lengths)
        print("1. symbolctl plan --json, machine-tending library, 9 start poses "
              f"(plan lengths {default_lengths[:9]}, identical with each translator)")
        baseline = median_ms(up_times)
        print(f"   {'planner':54s} {'median ms':>9s} {'ratio':>7s}")
        for name, times in (("planner_ms, default (direct translator)", default_ms),
                            ("planner_ms, --translator fast-downward", fd_ms),
                            ("unified-planning OneshotPlanner fast-downward astar", up_times)):
            print(f"   {name:54s} {median_ms(times):9.1f} {baseline / median_ms(times):6.1f}x")
        verdict = "met" if median_ms(default_ms) <= 10 else "NOT met"
        print(f"   target: default median <= 10 ms: {verdict} ({median_ms(default_ms):.1f} ms; "
              f"{median_ms(fd_ms) / median_ms(default_ms):.1f}x faster than Fast Downward's translator, "
              f"{baseline / median_ms(default_ms):.0f}x than unified-planning)")
        report["planner_ms"] = {"default": median_ms(default_ms), "fast_downward_translator": median_ms(fd_ms),
                                "unified_planning": baseline}

        replans = replan_ms(scenes, repeats)
        print("\n2. TaskPlanner replans, machine-tending library, from each pose in turn")
        before = median_ms(replans["nothing started ahead, Fast Downward's translator"])
        for name, times in replans.items():
            print(f"   {name:54s} {median_ms(times):9.1f} {before / median_ms(times):6.1f}x")
        replan = median_ms(replans["TaskPlanner replan (default)"])
        print(f"   target: replan <= 5 ms: {'met' if replan <= 5 else 'NOT met'} ({replan:.1f} ms)")
        report["replan_ms"] = {name: median_ms(times) for name, times in replans.items()}

        processes = process_ms(scenes, tmp, 5 if args.quick else 11)
        floor_name = 'floor: python -c "import numpy, yaml"'
        plan_wall, floor = median_ms(processes["symbolctl plan (default)"]), median_ms(processes[floor_name])
        plan_cpu = median_ms(processes["symbolctl plan (default), CPU"])
        floor_cpu = median_ms(processes[f"{floor_name}, CPU"])
        print("\n3. Whole processes, from Pose 6 (wall, and CPU: user + system, downward included)")
        for name, times in processes.items():
            print(f"   {name:54s} {median_ms(times):9.0f} ms")
        print(f"   target: plan <= 2x the floor: {'met' if plan_wall <= 2 * floor else 'NOT met'} "
              f"({plan_wall / floor:.2f}x wall, {plan_cpu / floor_cpu:.2f}x CPU)")
        report["process_ms"] = {"plan": plan_wall, "floor": floor, "plan_cpu": plan_cpu, "floor_cpu": floor_cpu}

    print("\n4. Growth (synthetic libraries; 3 start poses spread over the graph)")
    report["growth"] = growth(args.quick, repeats)
    picture = args.out / "plan_growth.png"
    growth_plot(report["growth"], picture)
    print(f"   picture: {picture}")
    if args.json:
        print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
