"""Segmenting a trace into demonstrated skills. `SEGMENTERS` maps a name to a segmenter.

A segment is one demonstration of one skill: its initial and final symbolic states (S0, S1),
the world poses of every entity at both ends, and the taught waypoints in between. `segment`
chooses `events` for a trace with start/stop events and `kinematic` for one without, unless told.

- `events`: a skill spans from a `start <name>` event to the next `stop`; the `waypoint`,
  `grasp` and `release` events in between are its waypoints, in order.
- `kinematic`: for traces without start/stop events, from the TCP's motion (the trace's pose
  samples, which `ground` writes for such logs). The TCP is the entity of type `Gripper`; its
  speed is that of its points within `LEVER` (0.1 m) of it, `sqrt(v² + (LEVER·ω)²)`, by central
  differences of the samples. The TCP is *still* below `STILL_SPEED` (0.01 m/s), and a still spell
  is a *rest* when it lasts at least `rest_s` (default `REST_S`, 0.2 s) or runs to an end of the
  trace. The *scan pose* is given (`scan_pose`), or the pose of the most rests (ties: the longest
  rest time, then the earliest); poses are the same within `SAME_POSE` (1 cm, 5°). A
  demonstration spans from the end of one rest at the scan pose to the start of the next, with
  each entity's mean pose over those rests (a camera's noise averages out) as the poses at its
  ends; one with no symbolic change and no grasp (the arm moved and came back) is not one.
  Its *stops* are the still spells in between and the velocity minima: local minima of the speed
  below `DIP` (0.3) times the lower of the highest speeds on either side before the speed drops
  below the minimum again (so a slowdown counts, the ripple of a steady motion does not). Each
  stop is a `waypoint`, at its first instant. Grasp and release come from the trace's `grasp` and
  `release` events if it has any (a gripper topic grounded as events), else from what moves: an
  object (any other entity) is held over the motion between two stops when it moved in the world
  by more than `SAME_POSE` and its pose relative to the TCP stayed within `SAME_POSE` between the
  two stops (compared at the stops, where the TCP is slow, so the camera's lag does not count).
  The gripper closes at the stop where holding starts and opens at the stop where it ends: a
  `grasp` or `release` after that stop's `waypoint`, at its last instant. So a segment has the
  same kinds of waypoints, in the same order, as one cut by events, and is learnt the same way.
  Limits: a grasp or release at the scan pose itself is not seen; an object pushed along by the
  gripper counts as held; with a camera on the TCP, relative poses that hold still look held.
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
from symbolctl.formats.trace import BOUNDARY_EVENTS, Event, PoseRecord, PoseSample, State, Trace
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose

WAYPOINT_EVENTS = ("waypoint", "grasp", "release")
GRIPPER_EVENTS = ("grasp", "release")
# The kinematic segmenter's thresholds (see the module docstring). A hand-guided or scripted arm
# stops well under 1 cm/s and passes a taught waypoint at a small fraction of its cruising speed;
# 1 cm and 5 deg are several times a camera's pose noise (~1 mm, 0.5 deg) and well under any taught
# motion.
LEVER = 0.1          # m: a rotation counts as the speed of a point this far from the TCP
STILL_SPEED = 0.01   # m/s
REST_S = 0.2         # s
DIP = 0.3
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


@dataclass(frozen=True)
class _Stop:
    """Pose samples `first`..`last` (indices) where the TCP is still, or a velocity minimum (one sample)."""

    first: int
    last: int
    rest: bool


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
    samples = trace.pose_samples()
    if len(samples) < 3:
        raise TraceError(f"{source}: no start/stop events, and no pose samples to find the demonstrations in the "
                         "TCP's motion: ground the log again (then `symbolctl ground` writes them), or record "
                         "start/stop events")
    if tool is None:
        raise TraceError("the kinematic segmenter needs the TCP entity (the one of type Gripper)")
    missing = next((s for s in samples if tool not in s.poses), None)
    if missing is not None:
        raise TraceError(f"{source}: the pose sample at {missing.t_ns / 1e9:.3f} s has no pose of {tool}")
    t = np.array([s.t_ns for s in samples], np.int64)
    tcp = Pose.of([s.poses[tool][0] for s in samples], [s.poses[tool][1] for s in samples])
    stops = _stops(t, _tcp_speed(t, tcp), rest_s)
    rests = [s for s in stops if s.rest]
    if not rests:
        raise TraceError(f"{source}: the TCP never rests (under {STILL_SPEED:g} m/s for at least {rest_s:g} s), so "
                         "no demonstration starts and ends at its scan pose")
    scan = _scan_pose(tcp, t, rests) if scan_pose is None else _given_scan_pose(scan_pose)
    ends = [s for s in rests if _same_pose(Pose(tcp.position[s.first], tcp.orientation[s.first]), scan)]
    if len(ends) < 2:
        p = ", ".join(f"{v:.3f}" for v in scan.position)
        raise TraceError(f"{source}: the TCP rests at its scan pose (at {p}) {len(ends)} time(s), so no "
                         f"demonstration starts and ends there (a rest: under {STILL_SPEED:g} m/s for at least "
                         f"{rest_s:g} s)")
    states = trace.states()
    gripper_events = [e for e in trace.events() if e.kind in GRIPPER_EVENTS]
    segments: list[Segment] = []
    for a, b in zip(ends, ends[1:]):
        inside = [s for s in stops if a.last < s.first and s.last < b.first]
        waypoints = [_sample_event(samples[s.first], "waypoint", states) for s in inside]
        if gripper_events:
            waypoints += [e for e in gripper_events if t[a.last] <= e.t_ns <= t[b.first]]
        else:
            waypoints += [_sample_event(samples[stop.last], kind, states)
                          for stop, kind in _gripper_changes(samples, tcp, tool, [a, *inside, b])]
        waypoints.sort(key=lambda e: e.t_ns)
        start, end = samples[a.last], samples[b.first]
        initial, final = _state_at(states, start.t_ns), _state_at(states, end.t_ns)
        if initial == final and not any(e.kind == "grasp" for e in waypoints):
            continue  # the arm went out and came back without handling anything
        segments.append(Segment(
            index=len(segments), name=None, source=source, t0_ns=start.t_ns, t1_ns=end.t_ns, initial=initial,
            final=final, initial_poses=_mean_poses(samples[a.first:a.last + 1]),
            final_poses=_mean_poses(samples[b.first:b.last + 1]), waypoints=tuple(waypoints)))
    if not segments:
        raise TraceError(f"{source}: the TCP left its scan pose and came back {len(ends) - 1} time(s), but never "
                         "changed the symbolic state or grasped anything")
    return segments


def _tcp_speed(t: np.ndarray, tcp: Pose) -> np.ndarray:
    """The speed (m/s) of the TCP's points within `LEVER` of it at each sample, by central differences."""
    n = len(t)
    before, after = np.maximum(np.arange(n) - 1, 0), np.minimum(np.arange(n) + 1, n - 1)
    dt = (t[after] - t[before]) / 1e9
    moved = np.linalg.norm(tcp.position[after] - tcp.position[before], axis=1)
    turned = so3.angle(so3.multiply(so3.conjugate(tcp.orientation[before]), tcp.orientation[after]))
    return np.hypot(moved, LEVER * turned) / dt


def _stops(t: np.ndarray, speed: np.ndarray, rest_s: float) -> list[_Stop]:
    """The still spells (rests among them) and the velocity minima, in time order."""
    still = speed < STILL_SPEED
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    stops = [_Stop(int(i), int(j) - 1, (t[j - 1] - t[i]) / 1e9 >= rest_s or i == 0 or j == len(t))
             for i, j in zip(edges[::2], edges[1::2])]
    stops += [_Stop(k, k, False) for k in _velocity_minima(speed)]
    return sorted(stops, key=lambda s: s.first)


def _velocity_minima(speed: np.ndarray) -> list[int]:
    """The local minima of `speed` (not still) below `DIP` times the lower of the highest speeds on either
    side before the speed drops below the minimum again (its peaks, as a prominence measures them)."""
    k = np.arange(1, len(speed) - 1)
    minima = k[(speed[k] < speed[k - 1]) & (speed[k] <= speed[k + 1]) & (speed[k] >= STILL_SPEED)]
    out = []
    for i in minima.tolist():
        m = speed[i]
        lower_before, lower_after = np.flatnonzero(speed[:i] < m), np.flatnonzero(speed[i + 1:] < m)
        start = lower_before[-1] + 1 if len(lower_before) else 0
        end = i + 1 + lower_after[0] if len(lower_after) else len(speed)
        before, after = speed[start:i].max(), speed[i + 1:end].max()
        if m <= DIP * min(before, after):
            out.append(i)
    return out


def _same_pose(a: Pose, b: Pose) -> bool:
    """Within `SAME_POSE`; a pose without an orientation (NaN) compares by position alone."""
    if np.linalg.norm(a.position - b.position) > SAME_POSE[0]:
        return False
    if np.isnan(a.orientation).any() or np.isnan(b.orientation).any():
        return True
    turn = so3.multiply(so3.conjugate(a.orientation), b.orientation)
    return bool(np.rad2deg(so3.angle(turn)[0]) <= SAME_POSE[1])


def _scan_pose(tcp: Pose, t: np.ndarray, rests: list[_Stop]) -> Pose:
    """The TCP pose of the most rests (ties: the longest total rest, then the earliest)."""
    groups: list[list[_Stop]] = []
    for rest in rests:
        here = Pose(tcp.position[rest.first], tcp.orientation[rest.first])
        group = next((g for g in groups if _same_pose(Pose(tcp.position[g[0].first], tcp.orientation[g[0].first]),
                                                      here)), None)
        if group is None:
            groups.append([rest])
        else:
            group.append(rest)
    best = max(groups, key=lambda g: (len(g), sum(int(t[r.last] - t[r.first]) for r in g), -g[0].first))
    return Pose(tcp.position[best[0].first], tcp.orientation[best[0].first])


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


def _gripper_changes(samples: list[PoseSample], tcp: Pose, tool: str, stops: list[_Stop]
                     ) -> list[tuple[_Stop, str]]:
    """(stop, "grasp" | "release") where an object starts or stops following the TCP between `stops`."""
    held = [_holds(samples, tcp, tool, a.last, b.first) for a, b in zip(stops, stops[1:])]
    changes = []
    for k in range(1, len(held)):
        if held[k] and not held[k - 1]:
            changes.append((stops[k], "grasp"))
        elif held[k - 1] and not held[k]:
            changes.append((stops[k], "release"))
    return changes


def _holds(samples: list[PoseSample], tcp: Pose, tool: str, i: int, j: int) -> bool:
    """Does some object move with the TCP from sample `i` to sample `j`?"""
    tcp_i, tcp_j = (Pose(tcp.position[k], tcp.orientation[k]) for k in (i, j))
    for name, pose in samples[i].poses.items():
        if name == tool or name not in samples[j].poses:
            continue
        before, after = Pose.of(*pose), Pose.of(*samples[j].poses[name])
        if not _same_pose(before, after) and _same_pose(before.relative_to(tcp_i), after.relative_to(tcp_j)):
            return True
    return False


def _mean_poses(samples: list[PoseSample]) -> dict[str, PoseRecord]:
    """Each entity's mean pose over a rest (nothing moves then; the mean quiets a camera's noise)."""
    out: dict[str, PoseRecord] = {}
    for name in samples[0].poses:
        if not all(name in s.poses for s in samples):
            continue
        p = np.mean([s.poses[name][0] for s in samples], axis=0)
        q = np.array([s.poses[name][1] for s in samples])
        q = np.mean(q * np.where(q @ q[0] < 0, -1.0, 1.0)[:, None], axis=0)  # one hemisphere: q and -q are one turn
        out[name] = (tuple(p.tolist()), tuple((q / np.linalg.norm(q)).tolist()))  # type: ignore[assignment]
    return out


def _state_at(states: list[tuple[int, State]], t_ns: int) -> State:
    k = bisect.bisect_right([t for t, _ in states], t_ns) - 1
    return states[max(k, 0)][1]


def _sample_event(sample: PoseSample, kind: str, states: list[tuple[int, State]]) -> Event:
    return Event(sample.t_ns, kind, None, _state_at(states, sample.t_ns), sample.poses)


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
