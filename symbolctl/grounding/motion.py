"""The TCP's stops in its pose samples: the part of the `kinematic` segmenter that needs every sample.

The segmenter (`symbolctl.learning.segment`) cuts a log without start/stop events where the TCP rests
at its scan pose, with waypoints where it stops. What it needs of the motion is the TCP's speed at
every pose sample (the speed of its points within `LEVER`, 0.1 m, of it, `sqrt(v² + (LEVER·ω)²)`, by
central differences), and from that, the *stops*: the *still* spells (the speed below `STILL_SPEED`,
0.01 m/s) and the velocity minima (*dips*: local minima of the speed, not still, below `DIP`, 0.3,
times the lower of the highest speeds on either side before the speed drops below the minimum
again, so a slowdown counts and the ripple of a steady motion does not). None of this depends on the
segmenter's options (`--rest-s`, `--scan-pose`), so `ground` finds the stops while grounding and writes
them instead of the samples (trace version 2, `symbolctl.formats.trace`): each with every entity's
pose at its first and last sample and, for a still spell, each entity's mean pose over it, which is
all the segmenter reads of the samples. A trace's size then grows with the stops, not with its
duration; the segmentation is, bit for bit, the one from the samples (the segmenter finds the stops
of a version 1 trace's samples with the same function).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from symbolctl.formats.trace import POSE_SAMPLE_PERIOD_NS, PoseRecord, Stop
from symbolctl.geometry import so3

if TYPE_CHECKING:
    from symbolctl.formats.config import Config

TCP_TYPE = "Gripper"  # the entity type whose pose is the TCP
LEVER = 0.1          # m: a rotation counts as the speed of a point this far from the TCP
STILL_SPEED = 0.01   # m/s
DIP = 0.3

Poses = Mapping[str, tuple[np.ndarray, np.ndarray]]


def tcp_entities(config: Config) -> list[str]:
    """The entities of type `TCP_TYPE` (a config for learning has one: the TCP)."""
    return [e.name for e in config.entities if e.type == TCP_TYPE]


def thresholds() -> dict[str, float]:
    """The thresholds the stops are found with, as a version 2 trace's header records them."""
    return {"lever_m": LEVER, "still_speed": STILL_SPEED, "dip": DIP}


def tcp_speed(t: np.ndarray, position: np.ndarray, orientation: np.ndarray) -> np.ndarray:
    """The speed (m/s) of the TCP's points within `LEVER` of it at each sample, by central differences."""
    n = len(t)
    before, after = np.maximum(np.arange(n) - 1, 0), np.minimum(np.arange(n) + 1, n - 1)
    dt = (t[after] - t[before]) / 1e9
    moved = np.linalg.norm(position[after] - position[before], axis=1)
    turned = so3.angle_between(orientation[before], orientation[after])
    return np.hypot(moved, LEVER * turned) / dt


def velocity_minima(speed: np.ndarray) -> list[int]:
    """The local minima of `speed` (not still) below `DIP` times the lower of the highest speeds on either
    side before the speed drops below the minimum again (its peaks, as a prominence measures them).

    Each minimum's reach (how far the speed stays at or above it) is found by binary lifting over sparse
    tables of range minima, and the peaks in it from sparse tables of range maxima: O(N log N) for N samples
    however many minima there are (a noisy TCP has a local minimum every few samples; a scan of the whole
    curve per minimum took seconds on an hour of them). Minima and maxima are exact, so the result is the
    plain definition's, index for index (tested against it).
    """
    n = len(speed)
    k = np.arange(1, n - 1)
    minima = k[(speed[k] < speed[k - 1]) & (speed[k] <= speed[k + 1]) & (speed[k] >= STILL_SPEED)]
    if not len(minima):
        return []
    m = speed[minima]
    lows, highs = [speed], [speed]
    while 2 << (len(lows) - 1) <= n:
        half = 1 << (len(lows) - 1)
        lows.append(np.minimum(lows[-1][:-half], lows[-1][half:]))
        highs.append(np.maximum(highs[-1][:-half], highs[-1][half:]))
    # [start, end): the samples around each minimum at or above it (level L covers 2^L samples from an index).
    start, end = minima.copy(), minima + 1
    for level in reversed(range(len(lows))):
        step = 1 << level
        left = np.flatnonzero(start >= step)
        left = left[lows[level][start[left] - step] >= m[left]]
        start[left] -= step
        right = np.flatnonzero(end + step <= n)
        right = right[lows[level][end[right]] >= m[right]]
        end[right] += step
    before, after = _range_max(highs, start, minima), _range_max(highs, minima + 1, end)
    return minima[m <= DIP * np.minimum(before, after)].tolist()


def _range_max(highs: list[np.ndarray], lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """max(speed[lo:hi]) for each pair (hi > lo): the larger of two overlapping power-of-two ranges."""
    levels = np.frexp((hi - lo).astype(np.float64))[1] - 1  # floor(log2(length)), exact for integers
    out = np.empty(len(lo))
    for level in range(int(levels.max()) + 1 if len(levels) else 0):  # not np.unique: its first call imports ~0.3 s
        rows = np.flatnonzero(levels == level)
        out[rows] = np.maximum(highs[level][lo[rows]], highs[level][hi[rows] - (1 << level)])
    return out


def pose_records(poses: Poses, k: int) -> dict[str, PoseRecord]:
    """The `k`-th sample of every entity that has a pose then (finite), as a trace record holds it."""
    return {name: (tuple(p[k].tolist()), tuple(q[k].tolist())) for name, (p, q) in poses.items()  # type: ignore[misc]
            if np.isfinite(p[k]).all()}


def mean_poses(poses: Poses, first: int, last: int) -> dict[str, PoseRecord]:
    """Each entity's mean pose over samples `first`..`last`, of those with a pose at all of them (nothing moves
    then; the mean quiets a camera's noise)."""
    out: dict[str, PoseRecord] = {}
    for name, (p_all, q_all) in poses.items():
        if not np.isfinite(p_all[first:last + 1]).all():
            continue
        p = np.mean(p_all[first:last + 1].copy(), axis=0)
        q = q_all[first:last + 1].copy()
        q = np.mean(q * np.where(q @ q[0] < 0, -1.0, 1.0)[:, None], axis=0)  # one hemisphere: q and -q are one turn
        out[name] = (tuple(p.tolist()), tuple((q / np.linalg.norm(q)).tolist()))  # type: ignore[assignment]
    return out


def find_stops(t: np.ndarray, poses: Poses, tool: str) -> list[Stop]:
    """The TCP's still spells and velocity minima in pose samples, in time order.

    Args:
        t: the samples' times (N,), increasing.
        poses: entity → (positions (N, 3), quaternions (N, 4)) in the world frame; NaN where an entity has no
            pose; `tool` has a pose at every sample.
        tool: the TCP entity.
    """
    position, orientation = poses[tool]
    speed = tcp_speed(t, position, orientation)
    n = len(t)
    still = speed < STILL_SPEED
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    stops = [Stop(int(t[i]), "still", int(t[j - 1]), bool(i == 0 or j == n), pose_records(poses, i),
                  pose_records(poses, j - 1), mean_poses(poses, i, j - 1))
             for i, j in zip(edges[::2].tolist(), edges[1::2].tolist())]
    for k in velocity_minima(speed):
        at = pose_records(poses, k)
        stops.append(Stop(int(t[k]), "dip", int(t[k]), False, at, at, at))
    return sorted(stops, key=lambda s: s.t_ns)


class PoseSamples:
    """The poses at the first instant of each sample period (`POSE_SAMPLE_PERIOD_NS`) of a log being grounded,
    kept as arrays, for the TCP's stops (`kinematics`)."""

    def __init__(self) -> None:
        self.blocks: list[tuple[np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]] = []
        self.last_period = -1

    def clear(self) -> None:
        """Keep none: an event marks a demonstration (the poses at its events are all the trace carries)."""
        self.blocks.clear()

    def keep(self, times: np.ndarray, poses: Poses, t_first: int) -> None:
        """Keep the samples of the periods `times` (increasing, later than those kept before) begin."""
        period = (times - t_first) // POSE_SAMPLE_PERIOD_NS
        first = np.flatnonzero(np.diff(period, prepend=self.last_period) > 0)
        if len(first):
            self.last_period = int(period[first[-1]])
            self.blocks.append((times[first], {name: (p[first], q[first]) for name, (p, q) in poses.items()}))

    def kinematics(self, config: Config) -> tuple[dict[str, Any], list[Stop]]:
        """The trace header's `kinematics` and the TCP's stops in the samples (trace version 2): what the
        kinematic segmenter needs of them. Consumes the samples."""
        tools = tcp_entities(config)
        tool = tools[0] if len(tools) == 1 else None
        t = np.concatenate([times for times, _ in self.blocks]) if self.blocks else np.zeros(0, np.int64)
        stops: list[Stop] = []
        missing = None
        if tool is not None and len(t) >= 3:
            poses = {}
            for name in list(self.blocks[0][1]):  # an entity at a time: its blocks freed as it is joined
                blocks = [block.pop(name) for _, block in self.blocks]
                poses[name] = (np.concatenate([b[0] for b in blocks]), np.concatenate([b[1] for b in blocks]))
                del blocks
            placed = np.isfinite(poses[tool][0]).all(axis=1)
            if placed.all():
                stops = find_stops(t, poses, tool)
            else:
                missing = int(t[np.argmin(placed)])
        return {"tool": tool, "samples": len(t), "missing": missing, **thresholds()}, stops
