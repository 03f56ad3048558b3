"""Write configs/machine_tending.examples.yaml from the cell: the labelled tuning examples.

One example per stable pose of the workpiece, seen from the TCP at its scan pose, and the door
open and closed. Run: `.venv/bin/python demos/machine_tending/make_examples.py`; a test checks
that the committed file is what this writes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from symbolctl.files import dump_yaml, load_yaml, write_atomic
from symbolctl.geometry import so3
from symbolctl.sim.cell import default_cell_path

HERE = Path(__file__).resolve().parent
CELL = default_cell_path()
OUT = HERE.parents[1] / "configs" / "machine_tending.examples.yaml"


def _pose(position: np.ndarray, orientation: np.ndarray) -> dict:
    return {"position": [round(float(v), 6) for v in position],
            "orientation": [round(float(v), 6) for v in orientation]}


def stable_pose_world(cell: dict, rotvec_deg: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """World pose of the workpiece reference frame resting on the stand in one stable pose."""
    wp = cell["workpiece"]
    block = so3.from_rotation_vector(np.deg2rad(rotvec_deg))[0]
    frame = so3.from_rotation_vector(np.deg2rad(wp["frame_rotvec_deg"]))[0]
    half = np.asarray(wp["size"]) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    height = -so3.rotate(np.repeat(block[None], 8, 0), corners)[:, 2].min()
    stand = cell["stand"]
    top = stand["position"][2] + stand["size"][2] / 2
    position = np.array([stand["position"][0], stand["position"][1], top + height])
    return position, so3.canonical(so3.multiply(block, frame))[0]


def build_examples(cell: dict) -> dict:
    scan = cell["scan_pose"]
    gripper = _pose(np.asarray(scan["position"]), np.asarray(scan["orientation"]))
    examples = []
    for pose in cell["workpiece"]["stable_poses"]:
        p, q = stable_pose_world(cell, pose["rotvec_deg"])
        examples.append({"name": pose["name"], "relation": ["Gripper", "Workpiece"],
                         "scene": {"Gripper": gripper, "Workpiece": _pose(p, q)}})
    door = cell["door"]
    for label, key in (("door closed", "closed_marker"), ("door open", "open_marker")):
        examples.append({"name": label, "relation": ["WRF", "MachineDoor"],
                         "scene": {"MachineDoor": _pose(np.asarray(door[key]), np.array([0, 0, 0, 1.0]))}})
    return {"version": 1, "config": "machine_tending.yaml", "examples": examples}


def render(cell_path: Path = CELL) -> str:
    # The header names the cell's first home (it moved into the package), so the file stays byte-identical.
    header = ("# Labelled tuning examples for configs/machine_tending.yaml, written by\n"
              "# demos/machine_tending/make_examples.py from demos/machine_tending/cell.yaml.\n")
    return header + dump_yaml(build_examples(load_yaml(cell_path).data))


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else OUT
    write_atomic(out, render())
    print(f"wrote {out}")
