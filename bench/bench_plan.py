"""Planner speed: `symbolctl.planning.fast_downward.Planner` against unified-planning's OneshotPlanner, same run.

    .venv/bin/python bench/bench_plan.py [--quick] [--json]

1. Machine tending (9 stable poses, 15 reorientation skills, open/close door, load; goal: loaded
   and door closed): median planner time over the 9 start poses, for the direct and the real
   (Fast Downward) translator, and for unified-planning's `fast-downward-opt` and `fast-downward`
   engines on the same, already parsed, problems. Target (issue 5): median ≤ 15 ms (the paper
   reports 150 ms).
2. A fresh process that imports the planner and plans once (the floor of `symbolctl plan`).
3. Growth: synthetic libraries of 10, 100 and 1,000 reorientation skills over 10-100 stable poses.

Times are wall clock, medians over repeats; the machine is shared, so read ratios, not digits.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from symbolctl.formats.pddl import Action, Domain, domain_pddl  # noqa: E402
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


def time_planner(planner: Planner, starts: list[int],
                 repeats: int) -> tuple[list[float], list[int]]:
    times, lengths = [], []
    for _ in range(repeats):
        for pose in starts:
            t = time.perf_counter()
            result = planner.plan(ENTITIES, initial_state(pose), GOAL)
            times.append((time.perf_counter() - t) * 1e3)
            lengths.append(result.length)
    return times, lengths


def time_unified_planning(domain: Domain, starts: list[int], engine_name: str,
                          repeats: int) -> tuple[list[float], list[int]]:
    """OneshotPlanner on problems parsed beforehand (parsing is not counted against it)."""
    import unified_planning.shortcuts as ups
    from unified_planning.io import PDDLReader

    ups.get_environment().credits_stream = None
    planner = Planner(domain)
    problems = [PDDLReader().parse_problem_string(
        domain_pddl(domain), planner.problem_text(ENTITIES, initial_state(p), GOAL))
        for p in starts]
    times, lengths = [], []
    with ups.OneshotPlanner(name=engine_name) as engine:
        for _ in range(repeats):
            for problem in problems:
                t = time.perf_counter()
                result = engine.solve(problem)
                times.append((time.perf_counter() - t) * 1e3)
                lengths.append(len(result.plan.actions))
    return times, lengths


def process_ms(repeats: int) -> list[float]:
    code = ("import sys; sys.path.insert(0, 'bench'); sys.path.insert(0, '.');"
            "from bench_plan import *;"
            "Planner(library(9, MACHINE_TENDING_EDGES)).plan(ENTITIES, initial_state(8), GOAL)")
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
        out.append((time.perf_counter() - t) * 1e3)
    return out


CLI_SCENE = """\
Gripper: {position: [0.4, -0.3, 0.45], orientation: [1, 0, 0, 0]}
Workpiece: {position: [0.4, -0.3, 0.06], orientation: %s}
MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}
MachineJaws: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}
"""


def cli_process_ms(repeats: int, tmp: Path) -> dict[str, list[float]]:
    """Wall time of whole processes on the committed machine-tending library, from Pose 6:
    `symbolctl plan` (both translators), and a process doing the same with unified-planning
    (PDDL reader + OneshotPlanner fast-downward-opt) on the problem `symbolctl plan` wrote."""
    import yaml

    examples = yaml.safe_load((ROOT / "configs/machine_tending.examples.yaml").read_text())["examples"]
    pose6 = next(e for e in examples if e["name"] == "Pose 6")["scene"]["Workpiece"]["orientation"]
    scene = tmp / "scene.yaml"
    scene.write_text(CLI_SCENE % pose6)
    base = [sys.executable, "-m", "symbolctl", "plan", str(scene), "-l", "domains/machine_tending",
            "-g", "configs/machine_tending.goal.yaml", "-c", "configs/machine_tending.yaml",
            "-o", str(tmp / "plan.yaml"), "--json"]
    up = ("import unified_planning.shortcuts as ups\n"
          "from unified_planning.io import PDDLReader\n"
          "ups.get_environment().credits_stream = None\n"
          f"p = PDDLReader().parse_problem('domains/machine_tending/domain.pddl', '{tmp / 'plan.problem.pddl'}')\n"
          "with ups.OneshotPlanner(name='fast-downward-opt') as planner:\n"
          "    assert planner.solve(p).plan is not None\n")
    runs = {"symbolctl plan (default)": base, "symbolctl plan --translator direct": base + ["--translator", "direct"],
            "unified-planning OneshotPlanner process": [sys.executable, "-c", up]}
    out: dict[str, list[float]] = {name: [] for name in runs}
    subprocess.run(base, cwd=ROOT, check=True, capture_output=True)  # writes plan.problem.pddl, warms caches
    for _ in range(repeats):
        for name, cmd in runs.items():
            t = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
            out[name].append((time.perf_counter() - t) * 1e3)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args()
    repeats = 2 if args.quick else 5
    report: dict = {"machine_tending": {}, "growth": []}

    domain = library(9, MACHINE_TENDING_EDGES)
    starts = list(range(9))
    rows = []
    direct_times, direct_lengths = time_planner(Planner(domain, translator="direct"), starts,
                                                repeats)
    rows.append(("symbolctl Planner, --translator direct", direct_times))
    fd_times, fd_lengths = time_planner(Planner(domain, translator="fast-downward"), starts,
                                        repeats)
    rows.append(("symbolctl Planner, Fast Downward translator (default)", fd_times))
    assert fd_lengths == direct_lengths
    for engine in ("fast-downward-opt", "fast-downward"):
        up_times, up_lengths = time_unified_planning(domain, starts, engine, max(1, repeats // 2))
        rows.append((f"unified-planning OneshotPlanner {engine}", up_times))
        if engine == "fast-downward-opt":
            assert up_lengths == direct_lengths[:len(up_lengths)]
            baseline = median_ms(up_times)
    print("Machine tending: 9 start poses, 15 reorientation skills + open/close door + load")
    print(f"plan lengths per start pose: {direct_lengths[:9]}")
    print(f"{'planner':52s} {'median ms':>10s} {'max ms':>8s} {'vs up fd-opt':>13s}")
    for name, times in rows:
        med = median_ms(times)
        print(f"{name:52s} {med:10.1f} {max(times):8.1f} {baseline / med:12.1f}x")
        report["machine_tending"][name] = {"median_ms": round(med, 2),
                                           "max_ms": round(max(times), 2)}
    for label, times in (("default translator", fd_times), ("--translator direct", direct_times)):
        target = median_ms(times)
        print(f"target: median <= 15 ms with the {label}: {'met' if target <= 15 else 'NOT met'} "
              f"({target:.1f} ms; the paper reports 150 ms)")

    proc = process_ms(3 if args.quick else 5)
    print(f"fresh process, import + one plan: median {median_ms(proc):.0f} ms")
    report["process_ms"] = round(median_ms(proc), 1)

    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        cli = cli_process_ms(3 if args.quick else 7, Path(tmp))
    baseline = median_ms(cli["unified-planning OneshotPlanner process"])
    print("\nWhole processes, machine-tending library from Pose 6 (target: symbolctl plan <= 500 ms wall)")
    for name, times in cli.items():
        print(f"{name:52s} {median_ms(times):8.0f} ms {baseline / median_ms(times):8.1f}x")
    report["cli_ms"] = {name: round(median_ms(t), 1) for name, t in cli.items()}

    rng = random.Random(4)
    sizes = [(10, 10), (100, 30), (100, 100), (1000, 100)]
    print("\nGrowth (synthetic libraries; start poses spread over the graph)")
    print(f"{'skills':>6s} {'poses':>6s} {'translator':>14s} {'median ms':>10s} "
          f"{'translate':>10s} {'search':>8s} {'plan len':>9s}")
    for n_skills, n_poses in sizes:
        domain = library(n_poses, synthetic_edges(n_poses, n_skills, rng))
        starts = [n_poses - 1, n_poses // 2, n_poses // 3] if not args.quick else [n_poses - 1]
        for translator in ("direct", "fast-downward"):
            planner = Planner(domain, translator=translator)
            results, times = [], []
            # The real translator's invariant synthesis takes seconds on big libraries: one run.
            slow = translator == "fast-downward" and n_skills >= 100
            for _ in range(1 if slow else max(1, repeats // 2)):
                for pose in starts[:1] if slow else starts:
                    t = time.perf_counter()
                    results.append(planner.plan(ENTITIES, initial_state(pose), GOAL))
                    times.append((time.perf_counter() - t) * 1e3)
            row = {"skills": n_skills, "poses": n_poses, "translator": translator,
                   "median_ms": round(median_ms(times), 2),
                   "translate_ms": round(median_ms([r.translate_ms for r in results]), 2),
                   "search_ms": round(median_ms([r.search_ms for r in results]), 2),
                   "plan_lengths": [r.length for r in results[:len(starts)]]}
            if translator == "direct":
                reference_lengths = row["plan_lengths"]
            assert row["plan_lengths"] == reference_lengths[:len(row["plan_lengths"])]
            report["growth"].append(row)
            print(f"{n_skills:6d} {n_poses:6d} {translator:>14s} {row['median_ms']:10.1f} "
                  f"{row['translate_ms']:10.1f} {row['search_ms']:8.1f} "
                  f"{'/'.join(map(str, row['plan_lengths'])):>9s}")
    if args.json:
        print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
