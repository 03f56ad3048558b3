"""Demonstration scripts: a YAML sequence of TCP waypoints and gripper actions, recorded on a simulated cell.

A script (version 1) is what a teacher does in kinesthetic teaching, written down:

    version: 1
    seed: 0            # optional: the camera noise and IK seed (`--seed` overrides it)
    dwell_s: 0.3       # optional: seconds at the scan pose before the first start and after each stop
    arrange:           # optional: the initial arrangement (default: where the cell starts everything)
      wp1: {pose: flat, at: slot_a1}       # an object: a stable pose at a frame, or on a support
      blk2: {pose: flat, support: wp1}     # on another object's top face (or an articulation's box)
      wp2: absent                           # or not in the cell at all (the camera does not see it)
      door: closed                          # an articulation: a named state or a joint value
    segments:
      - skill: move                         # `start move` … `stop`
        arguments: [wp1, slot_b1]           # optional: `start move wp1 slot_b1`, the skill's first parameters
        steps:
          - move: {frame: wp1, position: [0, 0, 0], orientation: [1, 0, 0, 0], approach: 0.08}
          - grasp
          - release
          - wait: 0.5
          - scan_pose

Steps:
- `move`: the TCP to `position` (default 0) and `orientation` (x y z w; default the frame's own when the
  frame is `tcp`) given in `frame` (default `world`): any frame the cell publishes, a fixture,
  `<articulation>.handle`, or `tcp` (relative to where the TCP is), taken where it is when the step
  runs; with `state:` an articulation's marker or handle where it is at that state. `approach: d`
  backs off d metres along the tool's z axis. A "waypoint" event on arrival. `label` names it in errors.
- `grasp` (close the gripper on the object or handle within 2 cm, event "grasp"), `release` ("release",
  open it: an object settles), `wait: SECONDS`, `scan_pose` (to the scan pose, no event).
A segment must end at the scan pose. An object that ends inside another object or an articulation's box
(after the arrangement, after a release) is an error naming both. Each `wait` and `dwell_s`, and all of
them together, are at most 1 h, and a script has at most 10^5 steps (`symbolctl.values`: so that no
script records for ever). The recording is exactly what `symbolctl.sim.record` lays out: ROS 2
`/tf_static`, `/tf` and `/demo/events`, with the camera noise of the simulator; the same script, cell,
arm and seed give a byte-identical file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from symbolctl.errors import ConfigError
from symbolctl.formats.cell import Cell
from symbolctl.formats.cell_yaml import placement
from symbolctl.geometry.pose import Pose
from symbolctl.inputs import YamlDoc, load_yaml
from symbolctl.values import MAX_DURATION_S, MAX_SCRIPT_STEPS, Values

SCRIPT_VERSION = 1
DEFAULT_DWELL_S = 0.3


@dataclass(frozen=True)
class Move:
    frame: str
    state: str | float | None
    pose: Pose              # in the frame; the quaternion as written (the IK normalises it)
    approach: float
    label: str


@dataclass(frozen=True)
class Step:
    kind: str               # "move" | "grasp" | "release" | "wait" | "scan_pose"
    at: tuple[Any, ...]     # its key path in the script, for errors
    move: Move | None = None
    seconds: float = 0.0


@dataclass(frozen=True)
class Segment:
    skill: str
    steps: tuple[Step, ...]
    at: tuple[Any, ...]
    arguments: tuple[str, ...] = ()  # entities of the relations config, named in the start event


@dataclass(frozen=True)
class Script:
    doc: YamlDoc
    seed: int
    dwell_s: float
    arrange: dict[str, Any]   # object → Placement (None: absent), articulation → state
    segments: tuple[Segment, ...]

    @property
    def path(self) -> Path:
        return self.doc.path


def frames_of(cell: Cell) -> set[str]:
    """Every frame a script's `move` may name."""
    names = {"world", "tcp"} | set(cell.static_frames()) | {f.name for f in cell.fixtures}
    names |= {o.name for o in cell.objects}
    names |= {a.marker for a in cell.articulations} | {f"{a.name}.handle" for a in cell.articulations}
    return names


def load_script(path: str | os.PathLike[str], cell: Cell) -> Script:
    """Read and check a demonstration script against `cell`; a bad value is a `ConfigError` naming its line."""
    doc = load_yaml(path)
    r = Values(doc)
    data = r.mapping((), doc.data, {"version", "seed", "dwell_s", "arrange", "segments"}, {"version", "segments"})
    if data["version"] != SCRIPT_VERSION:
        raise doc.error(("version",), f"unsupported script version {data['version']!r} (expected {SCRIPT_VERSION})")
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed < 2**63:
        raise doc.error(("seed",), "expected a non-negative integer")
    dwell = r.number(("dwell_s",), data.get("dwell_s", DEFAULT_DWELL_S), "s")
    frames = frames_of(cell)
    static = {f.name for f in cell.frames}
    supports = cell.support_names()
    arrange: dict[str, Any] = {}
    raw = data.get("arrange", {})
    if not isinstance(raw, dict):
        raise doc.error(("arrange",), "expected a mapping: object: {pose, support | at} or absent, "
                        "articulation: state")
    objects = {o.name: o for o in cell.objects}
    joints = {a.name: a for a in cell.articulations}
    for name, value in raw.items():
        at = ("arrange", name)
        if name in objects and value == "absent":
            arrange[name] = None
        elif name in objects:
            where = placement(r, at, value, static, supports)
            _check(doc, at + ("pose",), objects[name].stable_pose, where.pose)
            arrange[name] = where
        elif name in joints:
            _check(doc, at, joints[name].fraction, _state(doc, at, value))
            arrange[name] = value
        else:
            raise doc.error(at, f"no object or articulation {name!r} in the cell "
                            f"(there are: {', '.join([*objects, *joints]) or 'none'})")
    items = data["segments"]
    if not isinstance(items, list) or not items:
        raise doc.error(("segments",), "expected a non-empty list of {skill, steps}")
    segments = []
    steps_total = 0
    seconds = dwell
    for i, item in enumerate(items):
        at = ("segments", i)
        item = r.mapping(at, item, {"skill", "arguments", "steps"}, {"skill", "steps"})
        skill = r.name(at + ("skill",), item["skill"])
        if any(c.isspace() for c in skill):
            raise doc.error(at + ("skill",), "a skill name has no spaces")
        arguments = item.get("arguments", [])
        if not isinstance(arguments, list):
            raise doc.error(at + ("arguments",), "expected a list of entity names, e.g. [blk2, blk1]")
        for k, arg in enumerate(arguments):
            if not isinstance(arg, str) or not arg or any(c.isspace() for c in arg):
                raise doc.error(at + ("arguments", k), f"expected an entity name without spaces, got {arg!r}")
        steps = item["steps"]
        if not isinstance(steps, list) or not steps:
            raise doc.error(at + ("steps",), "expected a non-empty list of steps")
        steps_total += len(steps)
        if steps_total > MAX_SCRIPT_STEPS:
            raise doc.error(at + ("steps",), f"more than {MAX_SCRIPT_STEPS:,} steps in the script (the limit)")
        segment = Segment(skill, tuple(_step(r, at + ("steps", k), s, frames, joints) for k, s in enumerate(steps)),
                          at, tuple(arguments))
        # the time the script stands still (waits, and the dwell after each stop) is bounded as one duration is
        seconds += dwell + sum(step.seconds for step in segment.steps)
        if seconds > MAX_DURATION_S:
            raise doc.error(at, f"the script waits more than {MAX_DURATION_S:g} s in all (the limit: dwell_s "
                            "and every wait, up to this segment)")
        segments.append(segment)
    return Script(doc, seed, dwell, arrange, tuple(segments))


def _check(doc: YamlDoc, at: tuple[Any, ...], call: Any, *args: Any) -> None:
    """`call(*args)`, its `ConfigError` re-raised at the script's line."""
    try:
        call(*args)
    except ConfigError as exc:
        raise doc.error(at, str(exc)) from None


def _state(doc: YamlDoc, at: tuple[Any, ...], value: Any) -> str | float:
    if isinstance(value, str) or (isinstance(value, (int, float)) and not isinstance(value, bool)):
        return value
    raise doc.error(at, "expected a state name (open, closed, …) or a joint value")


_BARE = ("grasp", "release", "scan_pose")


def _step(r: Values, at: tuple[Any, ...], value: Any, frames: set[str], joints: dict[str, Any]) -> Step:
    if isinstance(value, str):
        if value not in _BARE:
            raise r.doc.error(at, f"unknown step {value!r} (expected move, grasp, release, wait or scan_pose)")
        return Step(value, at)
    if not isinstance(value, dict) or len(value) != 1:
        raise r.doc.error(at, "expected one of: {move: {...}}, {wait: SECONDS}, grasp, release, scan_pose")
    (kind, body), = value.items()
    if kind == "wait":
        return Step("wait", at, seconds=r.number(at + ("wait",), body, "s"))
    if kind != "move":
        raise r.doc.error(at, f"unknown step {kind!r} (expected move, grasp, release, wait or scan_pose)")
    where = at + ("move",)
    body = r.mapping(where, body, {"frame", "state", "position", "orientation", "approach", "label"})
    frame = body.get("frame", "world")
    if not isinstance(frame, str) or frame not in frames:
        raise r.doc.error(where + ("frame",), f"no frame {frame!r} in the cell "
                          f"(there are: {', '.join(sorted(frames))})")
    state = None
    if "state" in body:
        owner = next((a for a in joints.values() if frame in (a.marker, f"{a.name}.handle")), None)
        if owner is None:
            raise r.doc.error(where + ("state",), "state: is for an articulation's marker or handle frame")
        state = _state(r.doc, where + ("state",), body["state"])
        _check(r.doc, where + ("state",), owner.fraction, state)
    position = r.position(where + ("position",), body["position"]) if "position" in body else np.zeros(3)
    if "orientation" in body:
        orientation = r.quaternion(where + ("orientation",), body["orientation"], normalise=False)
    elif frame == "tcp":
        orientation = np.array([0.0, 0.0, 0.0, 1.0])
    else:
        raise r.doc.error(where, "missing 'orientation' (x y z w, in the frame)")
    approach = r.number(where + ("approach",), body.get("approach", 0.0))
    label = body.get("label", "move")
    if not isinstance(label, str):
        raise r.doc.error(where + ("label",), "expected text")
    return Step("move", at, move=Move(frame, state, Pose(position, orientation), approach, label))
