"""The collision checker (`symbolctl.sim.collision`) on the 9 machine-tending replays: its cost, and what it finds.

    .venv/bin/python bench/bench_collision.py [--quick] [--json]

Every joint-space segment the simulated arm moves along in the 9 replays (one from each stable
pose, the committed library) is checked afterwards: the arm's links, gripper and (while held) the
workpiece against the cell's geoms, finger–workpiece contacts allowed while it is held and
workpiece–stand contacts at grasp and release. The simulator's own check (`sim.motion`, which
stops on a contact and finds paths around) is off here, so that every straight segment is measured;
the figures are the checks per segment, against the fixed step that would give the
same guarantee (every point moving at most 2 × margin between checks), the time per segment, and
the contacts found, by pair: what the shipped cell must fix before replay can fail on a collision.
`--quick` replays 3 poses.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections import defaultdict
from typing import Any

import mujoco
import numpy as np
from cell_replays import CELL, CONFIG, LIBRARY, replay_from_pose

from symbolctl.formats.skills import load_library
from symbolctl.planning.waypoints import TaskPlanner
from symbolctl.sim import Simulator
from symbolctl.sim.collision import CollisionChecker

FINGERS = ("finger_left", "finger_right")


def _segments(pose: int, planner: TaskPlanner) -> tuple[Simulator, list[dict[str, Any]]]:
    """Replay from `pose`; every segment the arm moved along, with the scene at its start."""
    sim = Simulator.from_cell(CELL, seed=pose)
    sim.collisions = None
    segments: list[dict[str, Any]] = []
    move = sim.move_to  # the one place the arm moves between IK solutions
    skill = ["start"]

    def recorded(target, label: str, then: str | None = None, goal: np.ndarray | None = None) -> None:
        before = mujoco.MjData(sim.model)
        mujoco.mj_copyData(before, sim.model, sim.data)
        q0, held = sim.q.copy(), sim.held
        move(target, label, then, goal)
        segments.append({"data": before, "q0": q0, "q1": sim.q.copy(), "held": held, "label": label,
                         "skill": skill[0]})

    sim.move_to = recorded
    result = replay_from_pose(planner, sim, pose, progress=lambda text: skill.__setitem__(0, text.split(": ", 1)[1]))
    assert result.success, f"the replay from Pose {pose} failed"
    return sim, segments


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 poses instead of 9")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    planner = TaskPlanner(load_library(LIBRARY), CONFIG)
    checks, fixed, times = [], [], []
    contacts: dict[tuple[str, str], dict[str, Any]] = defaultdict(lambda: {"segments": 0, "max_depth_mm": 0.0,
                                                                           "skills": set()})
    n_segments = 0
    for pose in range(3 if args.quick else 9):
        sim, segments = _segments(pose, planner)
        checker = CollisionChecker(sim.model, sim.cm.arm_joints)
        tcp_body = sim.model.body(sim.model.site_bodyid[sim.cm.tcp_site]).name
        for seg in segments:
            holding = seg["held"] == "workpiece"
            allowed = [(f, "workpiece") for f in FINGERS]  # at the grasp, and while carrying
            if holding:
                allowed.append(("workpiece", "stand"))      # lifted off it, put down on it
            if seg["held"] == "door":                       # the door slides with the gripper
                allowed += [(f, "door") for f in (*FINGERS, tcp_body)]
            t = time.perf_counter()
            contact = checker.first_contact(seg["data"], seg["q0"], seg["q1"],
                                            carried={"workpiece": tcp_body} if holding else None, allowed=allowed)
            times.append(time.perf_counter() - t)
            checks.append(checker.checks)
            fixed.append(max(1, math.ceil(checker.travel / (2 * checker.margin))) + 1)
            n_segments += 1
            if contact is not None:
                entry = contacts[(contact.moving, contact.static)]
                entry["segments"] += 1
                entry["max_depth_mm"] = max(entry["max_depth_mm"], contact.depth * 1000)
                entry["skills"].add(f"{seg['skill']} ({seg['label']})")
    report = {"segments": n_segments, "checks_per_segment": {"median": statistics.median(checks), "max": max(checks)},
              "fixed_step_checks_per_segment": {"median": statistics.median(fixed), "max": max(fixed)},
              "ms_per_segment": {"median": statistics.median(times) * 1e3, "max": max(times) * 1e3},
              "total_s": sum(times),
              "contacts": [{"moving": a, "static": b, **{**v, "skills": sorted(v["skills"])}}
                           for (a, b), v in sorted(contacts.items())]}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    c, f, ms = report["checks_per_segment"], report["fixed_step_checks_per_segment"], report["ms_per_segment"]
    print(f"{n_segments} segments checked in {report['total_s']:.2f} s: {ms['median']:.2f} ms per segment "
          f"(median; max {ms['max']:.1f} ms)")
    print(f"checks per segment: {c['median']:.0f} median, {c['max']} max; a fixed step with the same guarantee: "
          f"{f['median']:.0f} median, {f['max']} max ({f['median'] / c['median']:.1f}x as many)")
    first_contact = sum(v["segments"] for v in contacts.values())
    print(f"segments with a contact: {first_contact}/{n_segments} (first contact of each segment, by pair):")
    for entry in report["contacts"]:
        skills = ", ".join(entry["skills"][:4]) + (" ..." if len(entry["skills"]) > 4 else "")
        print(f"  {entry['moving']:>14} - {entry['static']:<22} {entry['segments']:3d} segments, up to "
              f"{entry['max_depth_mm']:6.1f} mm deep: {skills}")
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    sys.exit(main())
