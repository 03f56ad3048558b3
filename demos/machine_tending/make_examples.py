"""Write configs/machine_tending.examples.yaml from the cell: the labelled tuning examples.

One example per stable pose of the workpiece, seen from the TCP at its scan pose, and the door
open and closed. Run: `.venv/bin/python demos/machine_tending/make_examples.py`; a test checks
that the committed file is what this writes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from symbolctl.files import dump_yaml, write_atomic
from symbolctl.formats.cell import Cell
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import StablePose
from symbolctl.sim.model import default_cell_path

HERE = Path(__file__).resolve().parent
CELL = default_cell_path()
OUT = HERE.parents[1] / "configs" / "machine_tending.examples.yaml"


def _pose(position: np.ndarray, orientation: np.ndarray) -> dict:
    return {"position": [round(float(v), 6) for v in position],
            "orientation": [round(float(v), 6) for v in orientation]}


def stable_pose_world(cell: Cell, pose: StablePose) -> tuple[np.ndarray, np.ndarray]:
    """World pose of the workpiece reference frame resting on the stand in one stable pose (the
    height of the unbevelled box: the examples are what they were when first written)."""
    wp = cell.object("workpiece")
    half = wp.size / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    height = -so3.rotate(np.repeat(pose.quaternion[None], 8, 0), corners)[:, 2].min()
    stand = cell.support("stand")
    position = np.array([stand.pose.position[0], stand.pose.position[1], stand.top + height])
    return position, so3.canonical(so3.multiply(pose.quaternion, wp.frame.orientation))[0]


def build_examples(cell: Cell) -> dict:
    gripper = _pose(*cell.scan_pose)
    examples = []
    for pose in cell.object("workpiece").stable_poses:
        p, q = stable_pose_world(cell, pose)
        examples.append({"name": pose.name, "relation": ["Gripper", "Workpiece"],
                         "scene": {"Gripper": gripper, "Workpiece": _pose(p, q)}})
    door = cell.articulation("door")
    for label, state in (("door closed", "closed"), ("door open", "open")):
        marker = door.part_pose(door.fraction(state))
        examples.append({"name": label, "relation": ["WRF", "MachineDoor"],
                         "scene": {"MachineDoor": _pose(marker.position, marker.orientation)}})
    return {"version": 1, "config": "machine_tending.yaml", "examples": examples}


def render(cell_path: Path = CELL) -> str:
    # The header names the cell's first home (it moved into the package), so the file stays byte-identical.
    header = ("# Labelled tuning examples for configs/machine_tending.yaml, written by\n"
              "# demos/machine_tending/make_examples.py from demos/machine_tending/cell.yaml.\n")
    return header + dump_yaml(build_examples(load_cell(cell_path)))


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else OUT
    write_atomic(out, render())
    print(f"wrote {out}")
