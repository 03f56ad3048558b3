"""Record the machine-tending demonstrations: scripted kinesthetic teaching on the simulated arm.

One MCAP per skill (`<skill>.mcap`): the arm starts at the scan pose, `start <skill>`, moves
through the taught waypoints (a `waypoint` event at each, `grasp` / `release` at the gripper
actions), returns to the scan pose, `stop`. The camera-estimated frames carry ~1 mm / 0.5° noise.

Skills: the reorientations of `REORIENTATIONS` (a graph like the paper's Fig. 7: not fully
connected, some poses need an intermediate one, every pose reaches Pose 0), `open_door`,
`close_door`, `load`. `--skills` records a subset, `--without` leaves skills out (the paper's
Test 3 library misses the bridge `TEST3_MISSING`; Test 4's misses the shortcut `TEST4_SHORTCUT`).
Each skill's noise seed comes from the base seed and the skill's name, so a skill recorded alone
is byte-identical to the same skill recorded with the whole set.

    python demos/machine_tending/record_demos.py OUT_DIR [--skills S ...] [--without S ...]
        [--cell cell.yaml] [--seed N] [--robot ARM.xml --tcp-site NAME] [--list]
"""

from __future__ import annotations

import argparse
import sys
import time
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symbolctl.errors import SymbolctlError
from symbolctl.geometry import so3
from symbolctl.sim import Simulator, TfRecorder
from symbolctl.sim.cell import Cell, default_cell_path, rest_height

HERE = Path(__file__).resolve().parent
DEFAULT_CELL = default_cell_path()

# (from, to) stable-pose indices. Single-step reorientations turn the block by at most 135°
# (the gripper cannot come from below the stand); 1 → 0, 5 → 0 and 8 → 0 need an intermediate pose.
REORIENTATIONS: tuple[tuple[int, int], ...] = (
    (0, 6), (6, 0), (6, 2), (2, 6), (2, 0), (8, 2), (1, 8), (6, 1), (1, 3),
    (3, 0), (0, 4), (4, 0), (4, 2), (0, 7), (7, 0), (7, 5), (5, 7),
)
TEST3_MISSING = ("reorient_p1_p3", "reorient_p8_p2")  # without them Pose 1 and Pose 8 cannot reach Pose 0
TEST3_BRIDGE = "reorient_p8_p2"                      # adding it back bridges the two parts
TEST4_SHORTCUT = "reorient_p4_p0"                    # without it Pose 4 goes 4 → 2 → 0

APPROACH = 0.08  # m back along the tool axis before a grasp and after a release
LIFT = 0.12      # m above the stand while reorienting
INSERT = 0.25    # m back along the tool axis in front of the jaws


def reorientation_name(a: int, b: int) -> str:
    return f"reorient_p{a}_p{b}"


SKILLS: tuple[str, ...] = tuple(reorientation_name(a, b) for a, b in REORIENTATIONS) + (
    "open_door", "close_door", "load")


def tool_quaternion(z_axis: np.ndarray, y_axis: np.ndarray) -> np.ndarray:
    """The TCP orientation whose z (out of the flange) and y (finger closing) axes are given."""
    z = np.asarray(z_axis, dtype=np.float64)
    z = z / np.linalg.norm(z)
    y = np.asarray(y_axis, dtype=np.float64) - (np.asarray(y_axis) @ z) * z
    y = y / np.linalg.norm(y)
    return so3.from_matrix(np.stack([np.cross(y, z), y, z], axis=1))[0]


def _wp(position: np.ndarray, quaternion: np.ndarray, label: str, gripper: str | None = None) -> dict[str, Any]:
    return {"pose": (np.asarray(position, dtype=np.float64), quaternion), "gripper": gripper, "label": label}


def _on_stand(cell: Cell, vertices: np.ndarray, pose_index: int) -> np.ndarray:
    q = cell.stable_poses[pose_index].quaternion
    centre = cell.stand_position.copy()
    centre[2] = cell.stand_top + rest_height(vertices, q)
    return centre


def reorientation_waypoints(cell: Cell, vertices: np.ndarray, a: int, b: int) -> list[dict[str, Any]]:
    """Grasp the block in pose `a`, lift, turn it in the air, put it down in pose `b`, retreat.

    The fingers close along the axis of the turn, and the tool leans back by half the turn at the
    grasp so that it leans forward by half at the place: both as near the vertical as possible.
    """
    qa, qb = cell.stable_poses[a].quaternion, cell.stable_poses[b].quaternion
    delta = so3.multiply(qb, so3.conjugate(qa))
    rv = so3.rotation_vector(delta)[0]
    theta = float(np.linalg.norm(rv))
    axis = rv / theta
    down = np.array([0.0, 0.0, -1.0])
    lean = down - (down @ axis) * axis
    z_grasp = so3.rotate(so3.from_axis_angle(axis, -theta / 2), lean / np.linalg.norm(lean))
    t_grasp = tool_quaternion(z_grasp, axis)
    t_place = so3.multiply(delta, t_grasp)
    z_place = so3.rotate(t_place, np.array([0.0, 0.0, 1.0]))
    ca, cb = _on_stand(cell, vertices, a), _on_stand(cell, vertices, b)
    up = np.array([0.0, 0.0, LIFT])
    return [
        _wp(ca - APPROACH * z_grasp, t_grasp, "approach"),
        _wp(ca, t_grasp, "grasp", "close"),
        _wp(ca + up, t_grasp, "lift"),
        _wp(cb + up, t_place, "turn"),
        _wp(cb, t_place, "place", "open"),
        _wp(cb - APPROACH * z_place, t_place, "retreat"),
    ]


def _door_tool() -> np.ndarray:
    # Leaning 45° towards the machine, fingers closing across the handle bar (which runs along y).
    z = np.array([1.0, 0.0, -1.0])
    return tool_quaternion(z, np.cross(z, [0.0, 1.0, 0.0]))


def door_waypoints(cell: Cell, open_it: bool) -> list[dict[str, Any]]:
    """Grasp the handle, slide the door to the other end of its stroke, let go, back off."""
    tool = _door_tool()
    z = so3.rotate(tool, np.array([0.0, 0.0, 1.0]))
    start, end = (cell.door_closed, cell.door_open) if open_it else (cell.door_open, cell.door_closed)
    h0, h1 = start + cell.handle_offset, end + cell.handle_offset
    return [
        _wp(h0 - APPROACH * z, tool, "approach"),
        _wp(h0, tool, "grasp handle", "close"),
        _wp(h1, tool, "slide", "open"),
        _wp(h1 - APPROACH * z, tool, "retreat"),
    ]


def load_waypoints(cell: Cell, vertices: np.ndarray) -> list[dict[str, Any]]:
    """Pick the block in the loadable pose from the stand and put it between the jaws."""
    loadable = next(i for i, p in enumerate(cell.stable_poses) if p.loadable)
    z = np.array([1.0, 0.0, -1.0]) / np.sqrt(2)
    tool = tool_quaternion(z, [0.0, 1.0, 0.0])
    c = _on_stand(cell, vertices, loadable)
    jaws = cell.jaws[0]
    return [
        _wp(c - APPROACH * z, tool, "approach"),
        _wp(c, tool, "grasp", "close"),
        _wp(c + [0.0, 0.0, LIFT], tool, "lift"),
        _wp(jaws - INSERT * z, tool, "in front of the jaws"),
        _wp(jaws, tool, "place in the jaws", "open"),
        _wp(jaws - INSERT * z, tool, "retreat"),
    ]


def prepare(sim: Simulator, skill: str) -> list[dict[str, Any]]:
    """Set the cell up for `skill`'s demonstration and return its taught waypoints."""
    cell, vertices = sim.cell, sim.cm.block_vertices
    if skill.startswith("reorient_p"):
        a, b = (int(part[1:]) for part in skill[len("reorient_"):].split("_"))
        sim.set_door(False)
        sim.set_workpiece_pose(cell.stable_poses[a].name)
        return reorientation_waypoints(cell, vertices, a, b)
    loadable = next(p.name for p in cell.stable_poses if p.loadable)
    if skill == "open_door":
        sim.set_door(False)
        sim.set_workpiece_pose(loadable)
        return door_waypoints(cell, True)
    if skill == "close_door":
        sim.set_door(True)
        sim.set_workpiece_in_jaws()
        return door_waypoints(cell, False)
    if skill == "load":
        sim.set_door(True)
        sim.set_workpiece_pose(loadable)
        return load_waypoints(cell, vertices)
    raise SymbolctlError(f"unknown skill {skill!r} (see --list)")


def skill_seed(seed: int, skill: str) -> int:
    return (seed * 1_000_003 + zlib.crc32(skill.encode())) % 2**32


DWELL_S = 0.3  # s at the scan pose before `start` and after `stop`, so the camera sees the scene


def record_demo(skill: str, path: str | Path, cell_yaml: str | Path = DEFAULT_CELL, seed: int = 0,
                robot: str | Path | None = None, tcp_site: str | None = None) -> Path:
    """Record one demonstration of `skill` into the MCAP `path`."""
    sim = Simulator.from_cell(cell_yaml, robot=robot, tcp_site=tcp_site, seed=skill_seed(seed, skill))
    waypoints = prepare(sim, skill)
    with TfRecorder(path) as rec:
        sim.recorder = rec
        sim.wait(DWELL_S)
        sim.event(f"start {skill}")
        sim.execute_waypoints(waypoints)
        sim.move_to_scan_pose()
        sim.event("stop")
        sim.wait(DWELL_S)
    sim.recorder = None
    return Path(path)


def record_demos(out_dir: str | Path, skills: Sequence[str] = SKILLS, cell_yaml: str | Path = DEFAULT_CELL,
                 seed: int = 0, robot: str | Path | None = None, tcp_site: str | None = None) -> list[Path]:
    """Record `skills` into `out_dir`, one `<skill>.mcap` each."""
    unknown = [s for s in skills if s not in SKILLS]
    if unknown:
        raise SymbolctlError(f"unknown skill(s): {', '.join(unknown)} (see --list)")
    out = Path(out_dir)
    return [record_demo(s, out / f"{s}.mcap", cell_yaml, seed, robot, tcp_site) for s in skills]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out_dir", nargs="?", help="directory for the MCAPs")
    parser.add_argument("--skills", nargs="+", default=None, help="record only these skills")
    parser.add_argument("--without", nargs="+", default=(), help="leave these skills out")
    parser.add_argument("--cell", default=str(DEFAULT_CELL))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--robot", default=None, help="an MJCF arm (default: the built-in A0509-like arm)")
    parser.add_argument("--tcp-site", default=None, help="the robot's TCP site (default: tcp)")
    parser.add_argument("--list", action="store_true", help="list the skills and exit")
    args = parser.parse_args(argv)
    if args.list:
        print("\n".join(SKILLS))
        return 0
    if not args.out_dir:
        parser.error("OUT_DIR is required")
    skills = [s for s in (args.skills or SKILLS) if s not in set(args.without)]
    start = time.perf_counter()
    try:
        paths = record_demos(args.out_dir, skills, args.cell, args.seed, args.robot, args.tcp_site)
    except SymbolctlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    total = sum(p.stat().st_size for p in paths)
    print(f"recorded {len(paths)} demonstrations into {args.out_dir}: {total / 1e6:.2f} MB, "
          f"{time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
