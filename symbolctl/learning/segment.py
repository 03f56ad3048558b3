"""Segmenting a trace into demonstrated skills. `SEGMENTERS` maps a name to a segmenter.

A segment is one demonstration of one skill: its initial and final symbolic states (S0, S1),
the world poses of every entity at both ends, and the taught waypoints in between. `segment`
chooses `events` for a trace with start/stop events and `kinematic` for one without, unless told.

- `events`: a skill spans from a `start <name>` event to the next `stop`; the `waypoint`,
  `grasp` and `release` events in between are its waypoints, in order.
- `kinematic`: for traces without start/stop events, from the TCP's motion: its *stops* in its pose
  samples (`symbolctl.grounding.motion`), which `ground` finds while grounding such a log and writes
  into its trace (version 2; for a version 1 trace, the segmenter finds them in the trace's pose
  samples). The TCP is the entity of type `Gripper`; its speed is that of its points within `LEVER`
  (0.1 m) of it, `sqrt(v² + (LEVER·ω)²)`, by central differences of the samples. The TCP is *still*
  below `STILL_SPEED` (0.01 m/s), and a still spell is a *rest* when it lasts at least `rest_s`
  (default `REST_S`, 0.2 s) or runs to an end of the trace. The *scan pose* is given (`scan_pose`),
  or the pose of the most rests (ties: the longest rest time, then the earliest); poses are the same
  within `SAME_POSE` (1 cm, 5°). A demonstration spans from the end of one rest at the scan pose to
  the start of the next, with each entity's mean pose over those rests (a camera's noise averages
  out) as the poses at its ends; one with no symbolic change and no grasp (the arm moved and came
  back) is not one. Its *stops* are the still spells in between and the velocity minima: local
  minima of the speed below `DIP` (0.3) times the lower of the highest speeds on either side before
  the speed drops below the minimum again (so a slowdown counts, the ripple of a steady motion does
  not). Each stop is a `waypoint`, at its first instant. Grasp and release come from the trace's
  `grasp` and `release` events if it has any (a gripper topic grounded as events), else from what
  moves: an object (any other entity) is held over the motion between two stops when it moved in the
  world by more than `SAME_POSE` and its pose relative to the TCP stayed within `SAME_POSE` between
  the two stops (compared at the stops, where the TCP is slow, so the camera's lag does not count).
  The gripper closes at the stop where holding starts and opens at the stop where it ends: a `grasp`
  or `release` after that stop's `waypoint`, at its last instant. So a segment has the same kinds of
  waypoints, in the same order, as one cut by events, and is learnt the same way. Limits: a grasp or
  release at the scan pose itself is not seen; an object pushed along by the gripper counts as held;
  with a camera on the TCP, relative poses that hold still look held.
- `rests`: for traces without start/stop events, from the symbolic states alone. The teaching
  protocol has the arm wait at its scan pose between skills, so the symbolic state then holds
  still: a *rest* is a state that holds for at least `rest_s` seconds (default 2 s), and a skill
  spans from the end of one rest to the start of the next rest whose state differs. Poses at the
  ends are those of the nearest events, if any. Limits: holding a grasped part still for longer
  than `rest_s` splits a skill, and a skill has only the waypoints of its events.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symbolctl.errors import TraceError
from symbolctl.formats.trace import BOUNDARY_EVENTS, KINEMATICS_THRESHOLDS, Event, PoseRecord, State, Stop, Trace
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.grounding import motion
from symbolctl.grounding.motion import STILL_SPEED

WAYPOINT_EVENTS = ("waypoint", "grasp", "release")
GRIPPER_EVENTS = ("grasp", "release")
# The kinematic segmenter's thresholds (see the module docstring; LEVER, STILL_SPEED and DIP, which find the
# stops, are in `symbolctl.grounding.motion`). A hand-guided or scripted arm stops well under 1 cm/s and
# passes a taught waypoint at a small fraction of its cruising speed; 1 cm and 5 deg are several times a
# camera's pose noise (~1 mm, 0.5 deg) and well under any taught motion.
REST_S = 0.2         # s
SAME_POSE = (0.01, 5.0)  # m, degrees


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
        raise TraceError(f"{source}: no start/stop events; record them, or use --segmenter kinematic")
    return segments


def segment_by_rests(trace: Trace, rest_s: float | None = None, **_: object) -> list[Segment]:
    """Cut between states that hold still for at least `rest_s` seconds (default 2; see the module docstring)."""
    source = _source(trace)
    rest_s = 2.0 if rest_s is None else rest_s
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


def segment_by_kinematics(trace: Trace, tool: str | None = None, rest_s: float | None = None,
                          scan_pose: Sequence[float] | None = None, **_: object) -> list[Segment]:
    """Cut where the TCP (`tool`) rests at its scan pose; waypoints at its stops (see the module docstring).

    Args:
        tool: the TCP entity (the one of type `Gripper`).
        rest_s: how long the TCP must stay still to rest (default `REST_S`).
        scan_pose: the scan pose in the world frame, `[x, y, z]` or `[x, y, z, qx, qy, qz, qw]`
            (default: the pose of the most rests).
    """
    source = _source(trace)
    rest_s = REST_S if rest_s is None else rest_s
    if not (math.isfinite(rest_s) and rest_s > 0):
        raise TraceError(f"--rest-s must be a positive number of seconds, got {rest_s}")
    stops = _trace_stops(trace, tool, source)
    assert tool is not None  # _trace_stops refuses None
    rests = [s for s in stops if s.kind == "still" and ((s.last_ns - s.t_ns) / 1e9 >= rest_s or s.edge)]
    if not rests:
        raise TraceError(f"{source}: the TCP never rests (under {STILL_SPEED:g} m/s for at least {rest_s:g} s), so "
                         "no demonstration starts and ends at its scan pose")
    scan = _scan_pose(rests, tool) if scan_pose is None else _given_scan_pose(scan_pose)
    ends = [s for s in rests if _same_pose(Pose.of(*s.poses[tool]), scan)]
    if len(ends) < 2:
        p = ", ".join(f"{v:.3f}" for v in scan.position)
        raise TraceError(f"{source}: the TCP rests at its scan pose (at {p}) {len(ends)} time(s), so no "
                         f"demonstration starts and ends there (a rest: under {STILL_SPEED:g} m/s for at least "
                         f"{rest_s:g} s)")
    states = trace.states()
    gripper_events = [e for e in trace.events() if e.kind in GRIPPER_EVENTS]
    segments: list[Segment] = []
    for a, b in zip(ends, ends[1:]):
        inside = [s for s in stops if a.last_ns < s.t_ns and s.last_ns < b.t_ns]
        waypoints = [_stop_event(s.t_ns, s.poses, "waypoint", states) for s in inside]
        if gripper_events:
            waypoints += [e for e in gripper_events if a.last_ns <= e.t_ns <= b.t_ns]
        else:
            waypoints += [_stop_event(stop.last_ns, stop.last_poses, kind, states)
                          for stop, kind in _gripper_changes(tool, [a, *inside, b])]
        waypoints.sort(key=lambda e: e.t_ns)
        initial, final = _state_at(states, a.last_ns), _state_at(states, b.t_ns)
        if initial == final and not any(e.kind == "grasp" for e in waypoints):
            continue  # the arm went out and came back without handling anything
        segments.append(Segment(
            index=len(segments), name=None, source=source, t0_ns=a.last_ns, t1_ns=b.t_ns, initial=initial,
            final=final, initial_poses=a.mean_poses, final_poses=b.mean_poses, waypoints=tuple(waypoints)))
    if not segments:
        raise TraceError(f"{source}: the TCP left its scan pose and came back {len(ends) - 1} time(s), but never "
                         "changed the symbolic state or grasped anything")
    return segments


def _trace_stops(trace: Trace, tool: str | None, source: str) -> list[Stop]:
    """The TCP's stops: those `ground` wrote (version 2), or those of the trace's pose samples (version 1)."""
    kinematics = trace.header.get("kinematics")
    samples = trace.pose_samples() if kinematics is None else []
    if (len(samples) if kinematics is None else kinematics["samples"]) < 3:
        raise TraceError(f"{source}: no start/stop events, and no pose samples to find the demonstrations in the "
                         "TCP's motion: ground the log again (then `symbolctl ground` writes them), or record "
                         "start/stop events")
    if tool is None:
        raise TraceError("the kinematic segmenter needs the TCP entity (the one of type Gripper)")
    if kinematics is None:
        missing = next((s.t_ns for s in samples if tool not in s.poses), None)
    else:
        if kinematics["tool"] != tool:
            raise TraceError(f"{source}: the trace holds the stops of {kinematics['tool'] or 'no TCP'}, not of {tool}: "
                             f"ground the log again with a config whose one entity of type Gripper is {tool}")
        found_with = {k: kinematics[k] for k in KINEMATICS_THRESHOLDS}
        if found_with != motion.thresholds():
            raise TraceError(f"{source}: the trace's stops were found with other thresholds ({found_with}, not "
                             f"{motion.thresholds()}): ground the log again")
        missing = kinematics["missing"]
    if missing is not None:
        raise TraceError(f"{source}: the pose sample at {missing / 1e9:.3f} s has no pose of {tool}")
    if kinematics is not None:
        return trace.stops()
    t = np.array([s.t_ns for s in samples], np.int64)
    nan = ((math.nan,) * 3, (math.nan,) * 4)
    names = dict.fromkeys(name for s in samples for name in s.poses)
    poses = {name: (np.array([s.poses.get(name, nan)[0] for s in samples]),
                    np.array([s.poses.get(name, nan)[1] for s in samples])) for name in names}
    return motion.find_stops(t, poses, tool)


def _same_pose(a: Pose, b: Pose) -> bool:
    """Within `SAME_POSE`; a pose without an orientation (NaN) compares by position alone."""
    if np.linalg.norm(a.position - b.position) > SAME_POSE[0]:
        return False
    if np.isnan(a.orientation).any() or np.isnan(b.orientation).any():
        return True
    return bool(np.rad2deg(so3.angle_between(a.orientation, b.orientation)[0]) <= SAME_POSE[1])


def _scan_pose(rests: list[Stop], tool: str) -> Pose:
    """The TCP pose of the most rests (ties: the longest total rest, then the earliest)."""
    groups: list[list[Stop]] = []
    for rest in rests:
        here = Pose.of(*rest.poses[tool])
        group = next((g for g in groups if _same_pose(Pose.of(*g[0].poses[tool]), here)), None)
        if group is None:
            groups.append([rest])
        else:
            group.append(rest)
    best = max(groups, key=lambda g: (len(g), sum(r.last_ns - r.t_ns for r in g), -g[0].t_ns))
    return Pose.of(*best[0].poses[tool])


def _given_scan_pose(values: Sequence[float]) -> Pose:
    v = [float(x) for x in values]
    if len(v) not in (3, 7) or not all(math.isfinite(x) for x in v):
        raise TraceError(f"--scan-pose needs x,y,z or x,y,z,qx,qy,qz,qw (finite numbers), got {values}")
    if len(v) == 3:
        return Pose.of(v, [np.nan] * 4)
    q = np.asarray(v[3:])
    if np.linalg.norm(q) < 1e-9:
        raise TraceError("--scan-pose has a zero quaternion")
    return Pose.of(v[:3], q / np.linalg.norm(q))


def _gripper_changes(tool: str, stops: list[Stop]) -> list[tuple[Stop, str]]:
    """(stop, "grasp" | "release") where an object starts or stops following the TCP between `stops`."""
    held = [_holds(a.last_poses, b.poses, tool) for a, b in zip(stops, stops[1:])]
    changes = []
    for k in range(1, len(held)):
        if held[k] and not held[k - 1]:
            changes.append((stops[k], "grasp"))
        elif held[k - 1] and not held[k]:
            changes.append((stops[k], "release"))
    return changes


def _holds(before: dict[str, PoseRecord], after: dict[str, PoseRecord], tool: str) -> bool:
    """Does some object move with the TCP from the poses `before` to those `after`?"""
    tcp_i, tcp_j = Pose.of(*before[tool]), Pose.of(*after[tool])
    for name, pose in before.items():
        if name == tool or name not in after:
            continue
        a, b = Pose.of(*pose), Pose.of(*after[name])
        if not _same_pose(a, b) and _same_pose(a.relative_to(tcp_i), b.relative_to(tcp_j)):
            return True
    return False


def _state_at(states: list[tuple[int, State]], t_ns: int) -> State:
    k = bisect.bisect_right([t for t, _ in states], t_ns) - 1
    return states[max(k, 0)][1]


def _stop_event(t_ns: int, poses: dict[str, PoseRecord], kind: str, states: list[tuple[int, State]]) -> Event:
    return Event(t_ns, kind, None, _state_at(states, t_ns), poses)


SEGMENTERS: dict[str, Callable[..., list[Segment]]] = {
    "events": segment_by_events,
    "kinematic": segment_by_kinematics,
    "rests": segment_by_rests,
}


def default_segmenter(trace: Trace) -> str:
    """`events` for a trace with start/stop events, else `kinematic`."""
    return "events" if any(e.kind in BOUNDARY_EVENTS for e in trace.events()) else "kinematic"


def segment(trace: Trace, segmenter: str | None = None, **options: object) -> list[Segment]:
    """The trace's demonstrations, cut by `segmenter` (default: `default_segmenter`)."""
    name = default_segmenter(trace) if segmenter is None else segmenter
    try:
        fn = SEGMENTERS[name]
    except KeyError:
        raise TraceError(f"unknown segmenter {name!r}; one of: {', '.join(SEGMENTERS)}") from None
    return fn(trace, **options)
