"""IK: mink (`symbolctl.sim.ik.MinkArmIk`) against the simulator's damped least squares (`ArmIk`), same targets.

    .venv/bin/python bench/bench_ik.py [--quick] [--json]

1. The same targets for both: every IK call the simulator makes in the 20 machine-tending
   demonstrations and in the 9 replays (one from each stable pose, the committed library),
   recorded as the simulator makes them (target pose, start configuration, extra seeds). Each
   solver solves each call from the same start: success rate (within 1 mm / 0.5°), residuals,
   time per solve, determinism (a second solve gives the same q, bit for bit), the joint travel
   from the start (the motion the solution asks for), and how far the two solutions lie apart.
2. End to end (not with --quick): the 20 demonstrations recorded and learnt with each solver; the
   MCAPs compared byte for byte, and each learnt library against the committed
   `domains/machine_tending/`.

Times are wall clock; the machine is shared, so read ratios, not digits.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from cell_replays import CELL, CONFIG, LIBRARY, replay_from_pose, skill_lists

from symbolctl.commands.record import record
from symbolctl.formats.skills import SkillLibrary, load_library, save_library
from symbolctl.grounding.ground import ground_log
from symbolctl.learning.learn import learn_skill
from symbolctl.learning.merge import add_skill
from symbolctl.learning.segment import segment
from symbolctl.planning.waypoints import TaskPlanner
from symbolctl.sim import Simulator, simulator
from symbolctl.sim.ik import ArmIk, MinkArmIk

SOLVERS = {"mink": MinkArmIk, "damped least squares": ArmIk}


class _Recorded:
    """One simulator's IK (built with `solver`) and every call made to it."""

    def __init__(self, solver: type, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs
        self.ik = solver(*args, **kwargs)
        self.calls: list[tuple[np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, ...]]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.ik, name)

    def solve(self, position, quaternion, q_start, extra_seeds=(), accept=None):
        """The simulator's solve (its `accept`, "not in collision", included); the target is recorded without
        it, and `_solve_all` solves every target again with each solver the same way."""
        self.calls.append((np.array(position, dtype=float), np.array(quaternion, dtype=float),
                           np.array(q_start, dtype=float), tuple(np.array(s) for s in extra_seeds)))
        return self.ik.solve(position, quaternion, q_start, extra_seeds, accept)


def _with_solver(solver: type, run, *args: Any) -> tuple[Any, list[_Recorded]]:
    """`run(*args)` with every simulator's IK built by `solver`, and the recorded IKs."""
    made: list[_Recorded] = []

    def factory(*a: Any, **k: Any) -> _Recorded:
        made.append(_Recorded(solver, *a, **k))
        return made[-1]

    saved = simulator.ArmIk
    simulator.ArmIk = factory
    try:
        return run(*args), made
    finally:
        simulator.ArmIk = saved


def _replays() -> int:
    planner = TaskPlanner(load_library(LIBRARY), CONFIG)
    reached = 0
    for i in range(9):
        reached += replay_from_pose(planner, Simulator.from_cell(CELL, seed=i), i).success
    return reached


def _record(out: Path) -> None:
    record([skill_lists.script(skill) for skill in skill_lists.SKILLS], out, CELL)


def _learn(demos: Path, out: Path) -> None:
    lib = SkillLibrary("machine_tending", CONFIG.name, CONFIG.hash, (CONFIG.world.name,))
    for skill in skill_lists.SKILLS:
        for seg in segment(ground_log([demos / f"{skill}.mcap"], CONFIG)):
            add_skill(lib, learn_skill(seg, CONFIG))
    save_library(lib, out)


def _library_difference(path: Path, reference: Path) -> dict[str, Any]:
    """How a learnt skills.yaml differs from another: its symbolic parts, waypoints and demonstrations."""
    import yaml

    mine, theirs = (yaml.safe_load(p.read_text())["skills"] for p in (path, reference))
    symbolic = ("name", "parameters", "precondition", "add", "delete", "object", "place_target")
    same_symbols = [{k: s[k] for k in symbolic} for s in mine] == [{k: s[k] for k in symbolic} for s in theirs]
    same_kinds = [[w["kind"] for w in s["waypoints"]] for s in mine] == [[w["kind"] for w in s["waypoints"]]
                                                                          for s in theirs]
    dp = dq = 0.0
    if same_kinds:
        for a, b in zip(mine, theirs):
            for wa, wb in zip(a["waypoints"], b["waypoints"]):
                dp = max(dp, float(np.max(np.abs(np.subtract(wa["position"], wb["position"])))))
                qa, qb = np.array(wa["orientation"]), np.array(wb["orientation"])
                dq = max(dq, float(min(np.max(np.abs(qa - qb)), np.max(np.abs(qa + qb)))))
    durations = sum(a["demonstrations"] != b["demonstrations"] for a, b in zip(mine, theirs))
    return {"same preconditions and effects": same_symbols, "same waypoint kinds": same_kinds,
            "max waypoint position difference (m)": dp, "max waypoint quaternion difference": dq,
            "demonstrations of another duration": durations}


def _solve_all(solver: type, recorded: list[_Recorded]) -> dict[str, Any]:
    times, pos, ang, travel, reached, same, qs = [], [], [], [], 0, 0, []
    for rec in recorded:
        ik = solver(*rec.args, **rec.kwargs)
        for p, q, q0, extra in rec.calls:
            t = time.perf_counter()
            result = ik.solve(p, q, q0, extra)
            times.append(time.perf_counter() - t)
            again = ik.solve(p, q, q0, extra)
            same += bool(np.array_equal(result.q, again.q))
            reached += result.reached
            pos.append(result.position_error)
            ang.append(result.angle_error)
            travel.append(float(np.max(np.abs(result.q - q0))))
            qs.append(result.q)
    n = len(times)
    return {"calls": n, "reached": reached, "deterministic": same,
            "median_ms": statistics.median(times) * 1e3, "p95_ms": float(np.percentile(times, 95)) * 1e3,
            "total_s": sum(times), "median_position_um": statistics.median(pos) * 1e6,
            "max_position_um": max(pos) * 1e6, "median_angle_udeg": float(np.rad2deg(statistics.median(ang))) * 1e6,
            "max_angle_udeg": float(np.rad2deg(max(ang))) * 1e6, "travel_rad": sum(travel), "q": qs}


def _end_to_end(tmp: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, solver in SOLVERS.items():
        demos, lib = tmp / name / "demos", tmp / name / "lib"
        t = time.perf_counter()
        _with_solver(solver, _record, demos)
        record_s = time.perf_counter() - t
        _learn(demos, lib)
        out[name] = {"record_s": record_s, "demos": demos,
                     "domain.pddl as committed": (lib / "domain.pddl").read_bytes()
                     == (LIBRARY / "domain.pddl").read_bytes(),
                     "skills.yaml as committed": (lib / "skills.yaml").read_bytes()
                     == (LIBRARY / "skills.yaml").read_bytes(),
                     **_library_difference(lib / "skills.yaml", LIBRARY / "skills.yaml")}
    a, b = (out[name]["demos"] for name in SOLVERS)
    out["identical_mcaps"] = sum((a / f"{s}.mcap").read_bytes() == (b / f"{s}.mcap").read_bytes()
                                 for s in skill_lists.SKILLS)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="only the solves on the recorded targets")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory(prefix="bench-ik-") as tmp:
        _, demo_iks = _with_solver(ArmIk, _record, Path(tmp) / "targets")
    replayed, replay_iks = _with_solver(ArmIk, _replays)
    recorded = demo_iks + replay_iks
    results = {name: _solve_all(solver, recorded) for name, solver in SOLVERS.items()}
    mink_q, dls_q = (results[name].pop("q") for name in SOLVERS)
    apart = [float(np.max(np.abs(a - b))) for a, b in zip(mink_q, dls_q)]
    report: dict[str, Any] = {"targets": {"demonstrations": sum(len(r.calls) for r in demo_iks),
                                          "replays": sum(len(r.calls) for r in replay_iks),
                                          "replays reaching the goal": replayed},
                              **results,
                              "joint_space_apart_rad": {"median": statistics.median(apart), "max": max(apart),
                                                        "same branch (< 1e-3 rad)": sum(d < 1e-3 for d in apart)}}
    if not args.quick:
        with tempfile.TemporaryDirectory(prefix="bench-ik-") as tmp:
            end = _end_to_end(Path(tmp))
        for name in SOLVERS:
            end[name].pop("demos")
        report["end_to_end"] = end
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    t = report["targets"]
    print(f"targets: {t['demonstrations']} IK calls in the 20 demonstrations, {t['replays']} in the 9 replays "
          f"({replayed}/9 reach the goal)")
    m, d = results["mink"], results["damped least squares"]
    rows = [("reached (1 mm / 0.5 deg)", "reached", "{:.0f}"),
            ("deterministic (same q twice)", "deterministic", "{:.0f}"),
            ("time per solve, median (ms)", "median_ms", "{:.3f}"), ("time per solve, p95 (ms)", "p95_ms", "{:.3f}"),
            ("time, all solves (s)", "total_s", "{:.2f}"),
            ("position residual, median (um)", "median_position_um", "{:.3f}"),
            ("position residual, max (um)", "max_position_um", "{:.3f}"),
            ("angle residual, median (udeg)", "median_angle_udeg", "{:.3f}"),
            ("angle residual, max (udeg)", "max_angle_udeg", "{:.3f}"),
            ("joint travel, sum of max |q - q_start| (rad)", "travel_rad", "{:.2f}")]
    print(f"{'':46} {'mink':>12} {'DLS (simulator)':>15} {'ratio':>8}")
    for label, key, fmt in rows:
        ratio = m[key] / d[key] if d[key] else float("nan")
        print(f"{label:46} {fmt.format(m[key]):>12} {fmt.format(d[key]):>15} {ratio:>7.2f}x")
    a = report["joint_space_apart_rad"]
    print(f"mink vs DLS solutions: max |dq| median {a['median']:.2e} rad, max {a['max']:.2e} rad; "
          f"{a['same branch (< 1e-3 rad)']}/{len(apart)} within 1e-3 rad")
    if "end_to_end" in report:
        end = report["end_to_end"]
        for name in SOLVERS:
            e = end[name]
            print(f"end to end, {name}: 20 demonstrations recorded in {e['record_s']:.1f} s; learnt against "
                  f"domains/machine_tending/: domain.pddl identical {e['domain.pddl as committed']}, skills.yaml "
                  f"identical {e['skills.yaml as committed']} (same preconditions and effects "
                  f"{e['same preconditions and effects']}, same waypoint kinds {e['same waypoint kinds']}, waypoints "
                  f"up to {e['max waypoint position difference (m)'] * 1e6:.0f} um and "
                  f"{e['max waypoint quaternion difference']:.1e} in a quaternion component apart, "
                  f"{e['demonstrations of another duration']}/20 demonstrations of another duration)")
        print(f"end to end: {end['identical_mcaps']}/20 demonstration MCAPs byte-identical between the solvers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
