"""The machine-tending cell as the replay benches use it: the committed config, goal and library, and a replay
from one of the 9 stable poses as `make demo` runs it.

Importing it puts the checkout and `demos/machine_tending` on `sys.path`; `skill_lists` (that folder's
demonstration scripts) is imported from here.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "demos/machine_tending"))

import skill_lists  # noqa: E402, F401  (re-exported: the benches import it from here)

from symbolctl.execution.replay import ReplayResult, execute, observed_scene  # noqa: E402
from symbolctl.formats.cell import Placement  # noqa: E402
from symbolctl.formats.config import load_config  # noqa: E402
from symbolctl.formats.goal import load_goal  # noqa: E402
from symbolctl.grounding.ground import ground_scene  # noqa: E402
from symbolctl.planning.waypoints import TaskPlanner  # noqa: E402
from symbolctl.sim import Simulator  # noqa: E402
from symbolctl.sim.model import default_cell_path  # noqa: E402

CONFIG = load_config(ROOT / "configs/machine_tending.yaml")
GOAL = load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG)
LIBRARY = ROOT / "domains/machine_tending"
CELL = default_cell_path()


def replay_from_pose(planner: TaskPlanner, sim: Simulator, pose: int, **options: Any) -> ReplayResult:
    """Put the workpiece on the stand in `Pose {pose}`, move the arm to its scan pose, and replay the plan from
    the scene it observes (`options` go to `replay`). `sim` is made by the caller (`from_cell(CELL, seed=pose)`,
    as `make demo` seeds it), which may set it up first."""
    sim.place("workpiece", Placement(f"Pose {pose}", support="stand"))
    sim.move_to_scan_pose()
    state = ground_scene(observed_scene(sim, CONFIG), CONFIG)
    return execute(planner, sim, planner.plan(state, GOAL).actions, GOAL, **options)
