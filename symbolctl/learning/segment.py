"""Segmenting a trace into demonstrated skills. `SEGMENTERS` maps a name to a segmenter.

A segment is one demonstration of one skill: its initial and final symbolic states (S0, S1),
the world poses of every entity at both ends, and the taught waypoints in between.

- `events` (default): a skill spans from a `start <name>` event to the next `stop`; the
  `waypoint`, `grasp` and `release` events in between are its waypoints, in order.
- `rests`: for traces without start/stop events. The teaching protocol has the arm wait at its
  scan pose between skills, so the symbolic state then holds still: a *rest* is a state that
  holds for at least `rest_s` seconds (default 2 s), and a skill spans from the end of one rest
  to the start of the next rest whose state differs. Poses at the ends are those of the nearest
  events, if any. Limits: holding a grasped part still for longer than `rest_s` splits a skill;
  record start/stop events where that can happen.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from symbolctl.errors import TraceError
from symbolctl.formats.trace import Event, PoseRecord, State, Trace

WAYPOINT_EVENTS = ("waypoint", "grasp", "release")


@dataclass(frozen=True)
class Segment:
    """One demonstration of one skill, cut from a trace."""

    index: int
    name: str | None
    source: str
    t0_ns: int
    t1_ns: int
    initial: State
    final: State
    initial_poses: dict[str, PoseRecord]
    final_poses: dict[str, PoseRecord]
    waypoints: tuple[Event, ...] = field(default_factory=tuple)

    def describe(self) -> str:
        what = f"'{self.name}'" if self.name else f"#{self.index}"
        return f"segment {what} of {self.source} ({self.t0_ns / 1e9:.3f}-{self.t1_ns / 1e9:.3f} s)"


def _source(trace: Trace) -> str:
    """The recording's file names (not their directories: a library learnt elsewhere is the same)."""
    sources = trace.header.get("sources") or ["trace"]
    return ", ".join(Path(str(s)).name for s in sources)


def segment_by_events(trace: Trace, **_: object) -> list[Segment]:
    """Pair `start <name>` with the next `stop`; anything else between them is a waypoint."""
    source = _source(trace)
    segments: list[Segment] = []
    open_start: Event | None = None
    waypoints: list[Event] = []
    for event in trace.events():
        t = f"{event.t_ns / 1e9:.3f} s"
        if event.kind == "start":
            if open_start is not None:
                raise TraceError(f"{source}: overlapping segments: 'start {event.argument or ''}' at {t} "
                                 f"before the 'stop' of 'start {open_start.argument or ''}' at "
                                 f"{open_start.t_ns / 1e9:.3f} s")
            open_start, waypoints = event, []
        elif event.kind == "stop":
            if open_start is None:
                raise TraceError(f"{source}: 'stop' at {t} without a matching 'start'")
            segments.append(Segment(
                index=len(segments), name=open_start.argument or None, source=source,
                t0_ns=open_start.t_ns, t1_ns=event.t_ns, initial=open_start.state, final=event.state,
                initial_poses=open_start.poses, final_poses=event.poses, waypoints=tuple(waypoints)))
            open_start = None
        elif open_start is not None and event.kind in WAYPOINT_EVENTS:
            waypoints.append(event)
    if open_start is not None:
        raise TraceError(f"{source}: 'start {open_start.argument or ''}' at {open_start.t_ns / 1e9:.3f} s "
                         "has no matching 'stop'")
    if not segments:
        raise TraceError(f"{source}: no start/stop events; record them, or use --segmenter rests")
    return segments


def segment_by_rests(trace: Trace, rest_s: float = 2.0, **_: object) -> list[Segment]:
    """Cut between states that hold still for at least `rest_s` seconds (see the module docstring)."""
    source = _source(trace)
    if not (math.isfinite(rest_s) and rest_s > 0):  # 0 makes every state a rest: a skill per symbol change
        raise TraceError(f"--rest-s must be a positive number of seconds, got {rest_s}")
    states = trace.states()
    if not states:
        raise TraceError(f"{source}: the trace has no states to segment")
    t_end = int(trace.header.get("time_range", [0, states[-1][0]])[1])
    rests: list[tuple[int, int, State]] = []
    for i, (t, state) in enumerate(states):
        t_next = states[i + 1][0] if i + 1 < len(states) else t_end
        if t_next - t >= rest_s * 1e9:
            rests.append((t, t_next, state))
    events = trace.events()
    segments: list[Segment] = []
    for (_, end_a, s_a), (start_b, _, s_b) in zip(rests, rests[1:]):
        if s_a == s_b:
            continue
        inside = tuple(e for e in events if end_a <= e.t_ns <= start_b and e.kind in WAYPOINT_EVENTS)
        segments.append(Segment(
            index=len(segments), name=None, source=source, t0_ns=end_a, t1_ns=start_b, initial=s_a, final=s_b,
            initial_poses=_nearest_poses(events, end_a), final_poses=_nearest_poses(events, start_b),
            waypoints=inside))
    if not segments:
        raise TraceError(f"{source}: no two rests (states held >= {rest_s:g} s) with different states")
    return segments


def _nearest_poses(events: list[Event], t_ns: int) -> dict[str, PoseRecord]:
    if not events:
        return {}
    return min(events, key=lambda e: abs(e.t_ns - t_ns)).poses


SEGMENTERS: dict[str, Callable[..., list[Segment]]] = {
    "events": segment_by_events,
    "rests": segment_by_rests,
}


def segment(trace: Trace, segmenter: str = "events", **options: object) -> list[Segment]:
    try:
        fn = SEGMENTERS[segmenter]
    except KeyError:
        raise TraceError(f"unknown segmenter {segmenter!r}; one of: {', '.join(SEGMENTERS)}") from None
    return fn(trace, **options)
