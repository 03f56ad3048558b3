"""Collision-checked motion (`symbolctl.sim.motion`) on the machine-tending cell: which paths it takes, what it costs.

    .venv/bin/python bench/bench_motion.py [--json] [--quick] [--no-arms]

The 20 demonstrations recorded from their scripts and the 9 replays (one from each stable pose,
the committed library), with the cell's collision check: every segment the arm moves along, the
kind of path that served it (`motion.PATHS`: straight, or which way around), the segments no path
served (collisions: 0 for a shipped cell), and the time spent checking and finding paths against
the whole run's. Then the same 9 replays on the arms a user would bring (`arms.py`: the Menagerie
UR5e bare and with its Robotiq 2F-85, a Franka Panda): goals reached, the longest replay, and each
failed step's error (which contact, under which goal configurations). Times are wall clock on a
shared machine: read ratios.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import arms
from cell_replays import CELL, CONFIG, LIBRARY, replay_from_pose, skill_lists

from symbolctl.commands.record import record
from symbolctl.formats.skills import load_library
from symbolctl.planning.waypoints import TaskPlanner
from symbolctl.sim import Simulator, motion


class _Tally:
    """Every waypoint's search (`CellCollisions.reach`): its time, and its contact when no path served it; and
    every path found (`CellCollisions.path`): its kind."""

    def __init__(self) -> None:
        self.kinds = dict.fromkeys(motion.PATHS, 0)
        self.collisions: list[str] = []
        self.seconds = 0.0
        self._path, self._reach = motion.CellCollisions.path, motion.CellCollisions.reach

    def __enter__(self) -> _Tally:
        tally = self

        def reach(guard, q0, goal, pose, then=None):
            t = time.perf_counter()
            points, contact, tried = tally._reach(guard, q0, goal, pose, then)
            tally.seconds += time.perf_counter() - t
            if contact is not None:
                tally.collisions.append(contact.describe())
            return points, contact, tried

        def path(guard, q0, q1, then=None):
            before = dict(guard.found)
            points, contact = tally._path(guard, q0, q1, then)
            if contact is None:
                tally.kinds[next((k for k in motion.PATHS[1:] if guard.found[k] != before[k]), "straight")] += 1
            return points, contact

        motion.CellCollisions.reach, motion.CellCollisions.path = reach, path
        return self

    def __exit__(self, *exc: Any) -> None:
        motion.CellCollisions.path, motion.CellCollisions.reach = self._path, self._reach

    def report(self, total_s: float) -> dict[str, Any]:
        return {"segments": sum(self.kinds.values()) + len(self.collisions), "paths": self.kinds,
                "collisions": self.collisions, "checking_s": round(self.seconds, 2), "total_s": round(total_s, 2)}


def _record() -> dict[str, Any]:
    with _Tally() as tally, tempfile.TemporaryDirectory(prefix="bench-motion-") as tmp:
        t = time.perf_counter()
        record([skill_lists.script(s) for s in skill_lists.SKILLS], Path(tmp), CELL)
        return tally.report(time.perf_counter() - t)


def _replays(poses: list[int], robot: Path | None = None, tcp_site: str | None = None) -> dict[str, Any]:
    planner = TaskPlanner(load_library(LIBRARY), CONFIG)
    reached, longest, longest_cpu, failures, other = 0, 0.0, 0.0, [], {}
    with _Tally() as tally:
        t = time.perf_counter()
        for i in poses:
            one, cpu = time.perf_counter(), time.process_time()
            sim = Simulator.from_cell(CELL, robot=robot, tcp_site=tcp_site, seed=i)
            result = replay_from_pose(planner, sim, i)
            longest = max(longest, time.perf_counter() - one)
            longest_cpu = max(longest_cpu, time.process_time() - cpu)  # this process's: a shared machine's wall lies
            reached += result.success
            for how, n in sim.collisions.other_goals.items():
                other[how] = other.get(how, 0) + n
            if result.failure:
                failures.append(f"Pose {i}: {result.failure}")
                failures += [f"    {s.skill}, {s.collision['segment']}, {t['how']}: {t['outcome']}"
                             for s in result.steps if s.collision for t in s.collision["tried"]]
        return {"goal reached": reached, "longest_s": round(longest, 2), "longest_cpu_s": round(longest_cpu, 2),
                "other goals taken": other,
                "failures": failures,
                **tally.report(time.perf_counter() - t)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--quick", action="store_true", help="3 replays (poses 0, 4, 8)")
    parser.add_argument("--no-arms", action="store_true", help="the built-in arm only")
    parser.add_argument("--arms-only", action="store_true", help="the other arms only")
    parser.add_argument("--unbounded", action="store_true",
                        help="the other arms without the motion search's budgets (motion.*_BUDGET)")
    args = parser.parse_args()
    poses = [0, 4, 8] if args.quick else list(range(9))
    report = {} if args.arms_only else {"20 demonstrations": _record(), f"{len(poses)} replays": _replays(poses)}
    if args.unbounded:
        motion.FIRST_GOAL_BUDGET = motion.GOAL_BUDGET = motion.CHECK_BUDGET = sys.maxsize
    if not args.no_arms:
        with tempfile.TemporaryDirectory(prefix="bench-arms-") as tmp:
            for name, (robot, site) in (("UR5e + Robotiq 2F-85", arms.write_ur5e_2f85(Path(tmp))),
                                        ("UR5e, bare flange", arms.ur5e()),
                                        ("Franka Panda", arms.write_panda(Path(tmp)))):
                bound = ", unbounded search" if args.unbounded else ""
                report[f"{len(poses)} replays, {name} ({site}){bound}"] = _replays(poses, robot, site)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    for name, r in report.items():
        paths = ", ".join(f"{k} {v}" for k, v in r["paths"].items() if v)
        print(f"{name}: {r['segments']} segments ({paths}); {len(r['collisions'])} collisions; "
              f"checking and paths {r['checking_s']:.1f} s of {r['total_s']:.1f} s"
              + (f"; goal reached {r['goal reached']}/{len(poses)}, the longest replay {r['longest_s']:.1f} s "
                 f"(the most CPU one took {r['longest_cpu_s']:.1f} s)"
                 if "goal reached" in r else "")
              + (f"; another goal configuration than the IK's taken {sum(r['other goals taken'].values())} times ("
                 + ", ".join(f"{k} {v}" for k, v in r["other goals taken"].items()) + ")"
                 if r.get("other goals taken") else ""))
        for c in r["collisions"]:
            print(f"    collision: {c}")
        for f in r.get("failures", []):
            print(f"    failed: {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
