"""`replay --physics` against the kinematic replay on the 9 machine-tending start poses: its cost and its result.

    .venv/bin/python bench/bench_physics.py [--poses 0 1 ...] [--json]

From each stable pose of the workpiece (the committed library, the seed = the pose's number, as in
`make demo`): the kinematic replay (the baseline, measured in the same run) and the physics replay
(`symbolctl.sim.physics`), each its wall and CPU seconds, whether it reached the goal, its replans
and the cause of any failed step; for physics also the simulated seconds and the largest distance of
the TCP from its reference path. Then the medians and their ratio. Wall clock on a shared machine:
read the CPU figures and the ratios.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

from cell_replays import CELL, CONFIG, LIBRARY, replay_from_pose

from symbolctl.formats.skills import load_library
from symbolctl.planning.waypoints import TaskPlanner
from symbolctl.sim import Simulator
from symbolctl.sim.physics import PhysicsSimulator


def run(planner: TaskPlanner, pose: int, cls: type[Simulator]) -> dict[str, Any]:
    """One replay from `pose` on a simulator of class `cls`, timed."""
    wall, cpu = time.perf_counter(), time.process_time()
    sim = cls.from_cell(CELL, seed=pose)
    result = replay_from_pose(planner, sim, pose)
    out = {"pose": pose, "success": result.success, "replans": result.replans,
           "failed_steps": [f"{s.skill}: {s.note}" for s in result.steps if s.outcome == "failed"],
           "wall_s": round(time.perf_counter() - wall, 2), "cpu_s": round(time.process_time() - cpu, 2)}
    if isinstance(sim, PhysicsSimulator):
        out["simulated_s"] = round(sim.t_ns * 1e-9, 2)
        out["tracking_mm"] = round(sim.tracking_error * 1000, 2)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--poses", type=int, nargs="+", default=list(range(9)))
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--quick", action="store_true", help="3 start poses (0, 4, 8)")
    args = parser.parse_args()
    if args.quick:
        args.poses = [0, 4, 8]
    planner = TaskPlanner(load_library(LIBRARY), CONFIG)
    rows = [(run(planner, i, Simulator), run(planner, i, PhysicsSimulator)) for i in args.poses]
    medians = {mode: {k: statistics.median(r[m][k] for r in rows) for k in ("wall_s", "cpu_s")}
               for m, mode in enumerate(("kinematic", "physics"))}
    ratio = {k: round(medians["physics"][k] / medians["kinematic"][k], 2) for k in ("wall_s", "cpu_s")}
    if args.json:
        print(json.dumps({"rows": [{"kinematic": k, "physics": p} for k, p in rows], "medians": medians,
                          "ratio": ratio}, indent=2))
        return 0
    print(f"{'pose':>4} {'kinematic':>9} {'s wall/cpu':>11} {'physics':>8} {'s wall/cpu':>11} {'sim s':>6} "
          f"{'track mm':>8}  failed steps (physics)")
    for k, p in rows:
        print(f"{k['pose']:>4} {'goal' if k['success'] else 'FAILED':>9} {k['wall_s']:>5.1f}/{k['cpu_s']:<5.1f} "
              f"{'goal' if p['success'] else 'FAILED':>8} {p['wall_s']:>5.1f}/{p['cpu_s']:<5.1f} "
              f"{p['simulated_s']:>6.1f} {p['tracking_mm']:>8.1f}  {'; '.join(p['failed_steps']) or '-'}")
    print(f"goal reached: kinematic {sum(k['success'] for k, _ in rows)}/{len(rows)}, "
          f"physics {sum(p['success'] for _, p in rows)}/{len(rows)}")
    print(f"median per replay: kinematic {medians['kinematic']['wall_s']:.1f} s wall, "
          f"{medians['kinematic']['cpu_s']:.1f} s CPU; physics {medians['physics']['wall_s']:.1f} s wall, "
          f"{medians['physics']['cpu_s']:.1f} s CPU; ratio {ratio['wall_s']:.2f}x wall, {ratio['cpu_s']:.2f}x CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
