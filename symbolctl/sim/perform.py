"""Performing a demonstration script (`symbolctl.formats.script`) on the simulated cell: the arrangement,
then every segment's steps, with the events a teacher's button presses would give."""

from __future__ import annotations

from typing import Any

import numpy as np

from symbolctl.errors import ConfigError, ReplayError
from symbolctl.formats.script import Move, Script, Step
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.inputs import YamlDoc
from symbolctl.sim.simulator import Simulator
from symbolctl.sim.world import GRASP_RADIUS
from symbolctl.values import MAX_DURATION_S

_Z = np.array([0.0, 0.0, 1.0])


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
        raise doc.error(at, f"{sim.overlap_text(name, other, depth)}: released over the edge of what is beneath it, "
                        "or a part moved into it")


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
