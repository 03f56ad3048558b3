"""The waypoint plan: what `symbolctl plan` writes and `symbolctl replay` executes.

Waypoint plan (`plan.yaml`), format `symbolctl-plan` version 1:

```yaml
format: symbolctl-plan
version: 1
config: {name: machine_tending, hash: ...}
library: ../domains/machine_tending   # relative to this file's directory (or absolute)
planner: {name: fast-downward seq-opt-lmcut, optimal: true}   # timings: `symbolctl plan --json`
initial_state: [[isInRelativeOrientation_59, Gripper, Workpiece], ...]
initial_poses: {Workpiece: {position: [...], orientation: [...]}, ...}   # the scene planned from
goal: [[isInRelativePosition_0, MachineJaws, Workpiece], ...]
actions: ["(reorient_p6_p0 gripper workpiece)", ...]   # as Fast Downward prints them
steps:
  - skill: reorient_p6_p0
    arguments: [Gripper, Workpiece]
    expected_state: [...]                              # the symbolic state after the step
    waypoints:                                         # TCP poses in the world frame, in order
      - {kind: grasp, reference: Workpiece, position: [x, y, z], orientation: [x, y, z, w], gripper: close}
    expected_poses:                                    # where the entities the step moves end up
      Workpiece: {position: [...], orientation: [...]}
```

The waypoints are what `replay` executes: each was computed through the pose the plan expected its
`reference` in before the step (`initial_poses`, or an earlier step's `expected_poses`), and is
re-anchored to the reference's observed pose (`planning.waypoints.plan_waypoints`). A plan without
poses (`initial_poses: null`, planned from a trace without them) has no waypoints nor expected poses.

The problem file planned is written beside the plan, named after it (`plan.yaml`:
`plan.problem.pddl`), so that plans in one directory keep their own.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from symbolctl.errors import PlanningError
from symbolctl.files import dump_yaml, write_all_atomic
from symbolctl.formats import pddl
from symbolctl.geometry.pose import Pose
from symbolctl.inputs import KeyPath, YamlDoc, load_written
from symbolctl.values import Values, check_keys

PLAN_FORMAT = "symbolctl-plan"
PLAN_VERSION = 1
_PLAN_KEYS = ("format", "version", "config", "library", "planner", "initial_state", "initial_poses", "goal", "actions",
              "steps")


def pose_yaml(pose: Pose) -> dict[str, list[float]]:
    """A pose as YAML/JSON writes it: position and orientation, rounded to 6 decimals (um, 1e-6)."""
    p, q = pose
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):  # YAML would hold `.nan`
        raise PlanningError(f"a pose in the plan is not finite: position {list(p)}, orientation {list(q)}")
    return {"position": [round(float(v), 6) for v in p], "orientation": [round(float(v), 6) for v in q]}


@dataclass(frozen=True)
class WaypointPlan:
    """A `plan.yaml` read back."""

    path: Path
    data: dict[str, Any]

    @property
    def steps(self) -> list[dict[str, Any]]:
        return self.data["steps"]

    @property
    def goal(self) -> frozenset[pddl.Atom]:
        return frozenset(tuple(a) for a in self.data["goal"])

    @property
    def library(self) -> str | None:
        """The library's directory as a path from here: stored relative to the plan's own directory."""
        library = self.data.get("library")
        return None if library is None else str(self.path.parent / library)

    @property
    def actions(self) -> list[tuple[str, ...]]:
        return [(s["skill"], *s["arguments"]) for s in self.steps]

    def initial_poses(self) -> dict[str, Pose] | None:
        poses = self.data.get("initial_poses")
        if poses is None:
            return None
        return {k: Pose.of(v["position"], v["orientation"]) for k, v in poses.items()}

    def waypoints(self) -> list[list[PlanWaypoint]] | None:
        """Each step's waypoints as the file gives them (world frame); None for a plan without poses."""
        if self.data.get("initial_poses") is None:
            return None
        return [[PlanWaypoint(w["kind"], w["reference"], _unit_pose(w), w["gripper"]) for w in s["waypoints"]]
                for s in self.steps]

    def expected_poses(self) -> list[dict[str, Pose]] | None:
        """The poses the plan expects the entities in before each step: `initial_poses`, each entity's then
        replaced by the `expected_poses` of the last earlier step that moved it. None for a plan without poses."""
        poses = self.data.get("initial_poses")
        if poses is None:
            return None
        current = {k: _unit_pose(v) for k, v in poses.items()}
        before = []
        for step in self.steps:
            before.append(dict(current))
            current.update({k: _unit_pose(v) for k, v in step["expected_poses"].items()})
        return before


@dataclass(frozen=True)
class PlanWaypoint:
    """A step's waypoint as `plan.yaml` gives it: the TCP pose in the world frame, the entity (or the world) it
    was resolved through, and the gripper command on arrival ("open", "close" or None)."""

    kind: str
    reference: str
    pose: Pose
    gripper: str | None


def _unit_pose(value: dict[str, Any]) -> Pose:
    """A pose read back (checked by `read_plan`), its quaternion normalised: the file rounds it to 6 decimals."""
    q = np.asarray(value["orientation"], dtype=np.float64)
    return Pose.of(value["position"], q / np.linalg.norm(q))


def problem_path_of(plan_path: str | os.PathLike[str]) -> Path:
    """Where the problem file of a plan goes: beside it, named after it (`plan.yaml` → `plan.problem.pddl`)."""
    plan_path = Path(plan_path)
    return plan_path.with_name(f"{plan_path.stem}.problem.pddl")


def write_plan(document: dict[str, Any], path: str | os.PathLike[str], problem_text: str | None = None) -> None:
    """Write `plan.yaml` (and its problem file, both or neither).

    The document's `library` (a path from the current directory) is stored relative to the plan's
    directory, so that the plan can be replayed from anywhere.
    """
    path = Path(path)
    library = document.get("library")
    if library is not None:
        document = {**document, "library": Path(os.path.relpath(os.path.abspath(library),
                                                                os.path.abspath(path.parent))).as_posix()}
    contents: dict[Path, str] = {path: dump_yaml(document)}
    if problem_text is not None:
        contents = {problem_path_of(path): problem_text, **contents}
    write_all_atomic(contents)


def read_plan(path: str | os.PathLike[str]) -> WaypointPlan:
    doc = load_written(path, PLAN_FORMAT, PLAN_VERSION, "waypoint plan")
    data = doc.data
    check_keys(doc, (), data, _PLAN_KEYS, required=("config", "goal", "steps"))
    config = data["config"]
    if not isinstance(config, dict) or not all(isinstance(config.get(k), str) for k in ("name", "hash")):
        raise doc.error(("config",), "must be {name: ..., hash: ...}: the config the plan was made with")
    if not isinstance(data["goal"], list) or not all(_is_atom(a) for a in data["goal"]):
        raise doc.error(("goal",), "must be a list of atoms [predicate, argument, ...]")
    if not isinstance(data["steps"], list):
        raise doc.error(("steps",), "must be a list of steps")
    for i, step in enumerate(data["steps"]):
        if (not isinstance(step, dict) or not isinstance(step.get("arguments"), list)
                or not _is_atom([step.get("skill"), *step["arguments"]])):
            raise doc.error(("steps", i), "a step has a 'skill' name and its 'arguments' (a list of entities)")
        if "expected_state" in step and (not isinstance(step["expected_state"], list)
                                         or not all(_is_atom(a) for a in step["expected_state"])):
            raise doc.error(("steps", i, "expected_state"), "must be a list of atoms [predicate, argument, ...]")
    # The other fields as the library's are checked: each of its type, before any is used.
    library = data.get("library")
    if library is not None and (not isinstance(library, str) or not library):
        raise doc.error(("library",), f"must be the library's directory (a path), got {library!r}")
    planner = data.get("planner")
    if planner is not None and (not isinstance(planner, dict) or not isinstance(planner.get("name"), str)
                                or not isinstance(planner.get("optimal"), bool)):
        raise doc.error(("planner",), "must be {name: ..., optimal: true|false}")
    if "initial_state" in data and (not isinstance(data["initial_state"], list)
                                    or not all(_is_atom(a) for a in data["initial_state"])):
        raise doc.error(("initial_state",), "must be a list of atoms [predicate, argument, ...]")
    if "actions" in data and (not isinstance(data["actions"], list)
                              or not all(isinstance(a, str) for a in data["actions"])):
        raise doc.error(("actions",), "must be a list of actions, e.g. '(load gripper workpiece)'")
    poses = data.get("initial_poses")
    if poses is not None:
        from symbolctl.formats.scene import parse_pose

        if not isinstance(poses, dict):
            raise doc.error(("initial_poses",), "must map entities to poses")
        for name, pose in poses.items():
            parse_pose(doc, ("initial_poses", name), pose)
    for i, step in enumerate(data["steps"]):
        _check_step_waypoints(doc, ("steps", i), step, posed=poses is not None)
    return WaypointPlan(Path(path), data)


_WAYPOINT_KEYS = ("kind", "reference", "position", "orientation", "gripper")


def _check_step_waypoints(doc: YamlDoc, at: KeyPath, step: dict[str, Any], posed: bool) -> None:
    """A step's `waypoints` and `expected_poses`, which `replay` executes and re-anchors with: in a plan with
    `initial_poses` every step has both, in a plan without (nothing to re-anchor them with) none has them."""
    from symbolctl.formats.scene import parse_pose

    for key in ("waypoints", "expected_poses"):
        if posed and key not in step:
            raise doc.error(at, f"missing field {key!r} (the plan has initial_poses: each step gives its "
                            "waypoints and expected_poses)")
        if not posed and key in step:
            raise doc.error(at + (key,), "the plan has no initial_poses to re-anchor waypoints with: "
                            f"remove {key!r} or give initial_poses")
    if not posed:
        return
    if not isinstance(step["waypoints"], list):
        raise doc.error(at + ("waypoints",), "must be a list of waypoints {kind, reference, position, "
                        "orientation, gripper}")
    for j, waypoint in enumerate(step["waypoints"]):
        here = at + ("waypoints", j)
        Values(doc).mapping(here, waypoint, _WAYPOINT_KEYS, _WAYPOINT_KEYS)
        Values(doc).name(here + ("kind",), waypoint["kind"])
        Values(doc).name(here + ("reference",), waypoint["reference"])
        if waypoint["gripper"] not in (None, "open", "close"):
            raise doc.error(here + ("gripper",), f"must be open, close or null, got {waypoint['gripper']!r}")
        parse_pose(doc, here, {k: waypoint[k] for k in ("position", "orientation")})
    if not isinstance(step["expected_poses"], dict):
        raise doc.error(at + ("expected_poses",), "must map entities to poses")
    for name, pose in step["expected_poses"].items():
        parse_pose(doc, at + ("expected_poses", name), pose)


def _is_atom(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(x, str) and x for x in value)
