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
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from symbolctl.errors import ConfigError, OutputError, ReplayError
from symbolctl.files import YamlDoc, atomic_paths, check_outputs, load_yaml
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.sim.cell import Cell, ValueReader, build_model, load_cell, placement
from symbolctl.sim.record import TfRecorder
from symbolctl.sim.simulator import GRASP_RADIUS, Simulator
from symbolctl.values import MAX_DURATION_S, MAX_SCRIPT_STEPS

SCRIPT_VERSION = 1
DEFAULT_DWELL_S = 0.3
_Z = np.array([0.0, 0.0, 1.0])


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
    r = ValueReader(doc)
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


def _step(r: ValueReader, at: tuple[Any, ...], value: Any, frames: set[str], joints: dict[str, Any]) -> Step:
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
    position = r.vector(where + ("position",), body["position"], 3) if "position" in body else np.zeros(3)
    if "orientation" in body:
        orientation = r.vector(where + ("orientation",), body["orientation"], 4, "quaternion",
                               "a quaternion [x, y, z, w]")
        if abs(np.linalg.norm(orientation) - 1) > 1e-3:
            raise r.doc.error(where + ("orientation",), "expected a unit quaternion (x y z w)")
    elif frame == "tcp":
        orientation = np.array([0.0, 0.0, 0.0, 1.0])
    else:
        raise r.doc.error(where, "missing 'orientation' (x y z w, in the frame)")
    approach = r.number(where + ("approach",), body.get("approach", 0.0))
    label = body.get("label", "move")
    if not isinstance(label, str):
        raise r.doc.error(where + ("label",), "expected text")
    return Step("move", at, move=Move(frame, state, Pose(position, orientation), approach, label))


def target(sim: Simulator, move: Move) -> Pose:
    """The world pose a move goes to, through its frame's pose now (or at `state`)."""
    if move.frame == "world":
        pose = move.pose
    else:
        if move.state is not None:
            art = next(a for a in sim.cell.articulations if move.frame in (a.marker, f"{a.name}.handle"))
            part = art.part_pose(art.fraction(move.state))
            base = part if move.frame == art.marker else Pose(part.apply(art.handle.position), part.orientation)
        else:
            base = sim.frame_pose(move.frame)
        pose = base @ Pose(move.pose.position, move.pose.orientation / np.linalg.norm(move.pose.orientation))
    if move.approach:
        pose = Pose(pose.position - move.approach * so3.rotate(pose.orientation, _Z), pose.orientation)
    return pose


def run_script(script: Script, sim: Simulator) -> None:
    """Arrange the cell and perform every segment on `sim` (recording when `sim.recorder` is set).

    Raises:
        ConfigError: a step cannot be done (an unreachable waypoint, a grasp with nothing in reach, a
            segment that does not end at the scan pose), naming the script's line.
    """
    doc = script.doc
    order = list(script.arrange)
    for i, (name, value) in enumerate(script.arrange.items()):
        try:
            if value is None:
                sim.remove(name)
            elif name in {o.name for o in sim.cell.objects}:
                sim.place(name, value, moving_later=order[i + 1:])  # in any order: what moves next frees its place
            else:
                sim.set_articulation(name, value)
        except ConfigError as exc:
            raise doc.error(("arrange", name), str(exc)) from None
    _check_overlaps(doc, ("arrange",), sim)
    sim.wait(script.dwell_s)
    for segment in script.segments:
        sim.event(" ".join(("start", segment.skill, *segment.arguments)))
        released = sim.held
        for k, step in enumerate(segment.steps):
            after = segment.steps[k + 1].kind if k + 1 < len(segment.steps) else None
            try:
                _do(sim, step, {"grasp": "close", "release": "open"}.get(after or ""))
            except ReplayError as exc:
                raise doc.error(step.at, str(exc)) from None
            if step.kind == "release":
                _check_overlaps(doc, step.at, sim, released)
            released = sim.held
            if sim.t_ns > MAX_DURATION_S * 1e9:  # moves take time too: the waits alone are checked at load
                raise doc.error(step.at, f"the recording passes {MAX_DURATION_S:g} s of simulated time (the limit)")
        if not sim.at_scan_pose():
            raise doc.error(segment.at + ("steps",), "the segment does not end at the scan pose (end it with "
                            "`- scan_pose`)")
        sim.event("stop")
        sim.wait(script.dwell_s)


def _check_overlaps(doc: YamlDoc, at: tuple[Any, ...], sim: Simulator, released: str | None = None) -> None:
    """A recording in which an object ends inside another object or a moving part is an error, naming both
    (the object just `released` first)."""
    pairs = [(b, a, d) if b == released else (a, b, d) for a, b, d in sim.overlaps()]
    for name, other, depth in sorted(pairs, key=lambda pair: pair[0] != released):
        owner = next((f"{a.name}'s box {other}" for a in sim.cell.articulations if other in {b.name for b in a.boxes}),
                     other)
        raise doc.error(at, f"{name} ends inside {owner} ({depth * 1000:.1f} mm deep): released over "
                        "the edge of what is beneath it, or a part moved into it")


def _do(sim: Simulator, step: Step, then: str | None) -> None:
    if step.kind == "move":
        sim.move_through(target(sim, step.move), step.move.label, then)
    elif step.kind == "grasp":
        if sim.held is not None:
            raise ReplayError(f"grasp: already holding {sim.held}")
        sim.gripper("close")
        if sim.held is None:
            raise ReplayError(f"grasp: no object or handle within {GRASP_RADIUS * 100:.0f} cm of the TCP")
    elif step.kind == "release":
        if sim.held is None:
            raise ReplayError("release: the gripper holds nothing")
        sim.gripper("open")
    elif step.kind == "wait":
        sim.wait(step.seconds)
    else:
        sim.move_to_scan_pose()


@dataclass(frozen=True)
class Recorded:
    script: str
    output: str
    skills: list[str]
    seed: int
    duration_s: float
    messages: int
    bytes: int


def record_scripts(scripts: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str],
                   cell_yaml: str | os.PathLike[str], robot: str | os.PathLike[str] | None = None,
                   tcp_site: str | None = None, seed: int | None = None) -> list[Recorded]:
    """Record each script into an MCAP (what `symbolctl sim record` does): all of them, or none.

    Args:
        scripts: the scripts; every one is read and checked before anything is recorded.
        out: the MCAP for one script; for several, a directory that gets `<script stem>.mcap` each.
        cell_yaml, robot, tcp_site: the cell and (optionally) another MJCF arm and its TCP site.
        seed: overrides every script's own seed.
    """
    paths = [Path(s) for s in scripts]
    if not paths:
        raise ConfigError("no script given")
    out = Path(out)
    if len(paths) == 1:
        outputs = [out]
    else:
        if out.exists() and not out.is_dir():
            raise OutputError(f"{out}: several scripts record into a directory, and this is a file")
        outputs = [out / f"{p.stem}.mcap" for p in paths]
    check_outputs(outputs, [*paths, cell_yaml, robot])
    cell = load_cell(cell_yaml)
    loaded = [load_script(p, cell) for p in paths]
    model = build_model(cell, robot, tcp_site)
    done = []
    with atomic_paths(outputs) as temps:
        for script, tmp, final in zip(loaded, temps, outputs):
            used = script.seed if seed is None else seed
            sim = Simulator(cell, model, seed=used)
            with TfRecorder(tmp) as recorder:
                sim.recorder = recorder
                run_script(script, sim)
            sim.recorder = None
            done.append(Recorded(str(script.path), str(final), [s.skill for s in script.segments], used,
                                 round(sim.t_ns / 1e9, 3), recorder.messages, tmp.stat().st_size))
    return done
