"""Simulated cells: a kinematic arm in MuJoCo (world state, arm motion, camera), its TF recorder, scripts
performed on it, and snapshots.

Offscreen rendering needs a GL backend chosen before MuJoCo is first imported; on a Linux machine
without a display the default is EGL (set `MUJOCO_GL` yourself to choose another).
"""

from __future__ import annotations

import os
import sys

if sys.platform.startswith("linux") and "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from symbolctl.formats.cell import Cell  # noqa: E402
from symbolctl.formats.cell_yaml import load_cell  # noqa: E402
from symbolctl.sim.record import TfRecorder  # noqa: E402
from symbolctl.sim.render import NoGLBackendError  # noqa: E402
from symbolctl.sim.simulator import Simulator  # noqa: E402

__all__ = ["Cell", "NoGLBackendError", "Simulator", "TfRecorder", "load_cell"]
