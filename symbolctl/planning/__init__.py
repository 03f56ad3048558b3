"""Planning: problems, Fast Downward, waypoint plans, and why there is no plan.

`symbolctl.planning.TaskPlanner` is the documented entry point; it is imported on first use so that
importing a planning submodule stays cheap.
"""

from __future__ import annotations

from typing import Any


def __getattr__(name: str) -> Any:
    if name == "TaskPlanner":
        from symbolctl.planning.waypoints import TaskPlanner

        return TaskPlanner
    raise AttributeError(name)
