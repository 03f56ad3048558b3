"""Grounding: world poses of the config's entities → symbolic states, for pose logs and scenes alike.

For a log, every relation is evaluated at each time an input pose changes (the stamp of a
transform on any edge of a chain from the world to an entity), or on a regular grid with
`rate_hz`, from the first time every entity has a pose. Each relation's symbol pair is debounced:
a new value counts only once it has persisted `min_dwell` seconds, and is then dated to its
onset, so pose noise near a bin boundary does not flicker. The default, 0.15 s, is between 4 and
5 frames of a 30 Hz camera (enough to reject single-frame estimation noise and a few frames of
boundary chatter) and well below the dwell of any deliberate motion (a grasp, a door stroke take
seconds). A relation none of whose values persisted that long takes its last value.

`start` and `end` are seconds from the log's first message; the trace covers [start, end] and its
state at `start` uses the poses held from before it; a `start` after the log's last pose is an
error. Events are dated by their log time. Times are on the trace's clock, the transforms' stamps
(see `symbolctl.logs.clock` for the clock rule: log times moved onto it when they run on another
clock, zero log times ignored), so `time_range` spans the poses, whatever the log times.

The transform tree follows tf2's rules (`symbolctl.grounding.tftree`): what tf2 accepts is
accepted, with a warning in the header's `stats.warnings`.

Limits: `rate_hz` is a finite frequency from `MIN_RATE_HZ` to `MAX_RATE_HZ` (the log's clock
counts nanoseconds), and its grid, from the first instant every entity has a pose to the last
pose sample, has at most `MAX_RATE_INSTANTS` instants; `start`, `end` and `min_dwell` are finite
and ≥ 0, and `start` < `end`.

A scene is one sample: `ground_scene` goes through the same `ground_poses` as the logs, without
debouncing.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from symbolctl.errors import GroundingError
from symbolctl.formats import trace as trace_format
from symbolctl.formats.config import Config
from symbolctl.formats.scene import load_scene
from symbolctl.formats.trace import FORMAT, VERSION, ChangeRecord, Event, State, StateRecord, Trace
from symbolctl.geometry.pose import Pose
from symbolctl.grounding import motion, tftree
from symbolctl.grounding.debounce import Debounce, state_records
from symbolctl.grounding.entity_poses import EntityChains
from symbolctl.grounding.states import RelationCoder, ground_poses

if TYPE_CHECKING:
    from symbolctl.logs.events import RawEvent

DEFAULT_MIN_DWELL_S = 0.15
# Transforms may be logged out of stamp order (a camera estimate is logged after later arm states);
# a time is evaluated once the log has moved this far past it.
REORDER_WINDOW_NS = 1_000_000_000
# The times due are grounded once this many transforms have been read since the last grounding: fewer, larger
# numpy calls (a chunk of bench/bench_ground.py's log holds ~10,600; at 32,768 the whole `ground` process takes
# about a sixth less time than grounding after every chunk).
GROUND_EVERY_TRANSFORMS = 1 << 15
# --rate: a grid finer than the log's nanosecond clock repeats instants, one coarser than 1e-9 Hz
# (a step of 31 years) has a single instant (and its step overflows a float), and a cap on the grid's
# instants keeps a high rate over a long log from running for minutes (10^6 instants of the
# machine-tending cell take about 9 s here; 30 Hz for 9 hours). The grid is grounded in blocks of
# 8,192 instants, so memory stays flat (and the blocks stay in cache: 2.4x faster than 65,536).
MIN_RATE_HZ = 1e-9
MAX_RATE_HZ = 1e9
MAX_RATE_INSTANTS = 1_000_000
_GRID_BLOCK = 1 << 13
# The relation kernel's numba import takes ~0.45 s; a pose pair takes ~0.55 µs in numpy, ~0.03 µs in the kernel
# (measured here): the kernel pays once a grounding has more than ~800,000 pairs left (bench/bench_ground.py's
# 1M transforms make ~350,000).
NUMBA_IMPORT_S = 0.45
_NUMPY_S_PER_PAIR = 0.55e-6
# Times in seconds beyond this (~36 years) are clamped to it: as far past any log's end as needed.
_MAX_SECONDS = (1 << 60) / 1e9


def ground_scene(scene: Mapping[str, Pose] | str | os.PathLike[str], config: Config) -> State:
    """The state of one scene: a mapping entity → (position, quaternion), or a scene YAML path."""
    if isinstance(scene, (str, os.PathLike)):
        scene = load_scene(scene, config)
    positions = {k: np.asarray(v[0], np.float64)[None] for k, v in scene.items()}
    quaternions = {k: np.asarray(v[1], np.float64)[None] for k, v in scene.items()}
    return ground_poses(config, positions, quaternions)[0]


def ground_log(paths: Sequence[str | os.PathLike[str]], config: Config, *, topics: Sequence[str] | None = None,
               start: float | None = None, end: float | None = None, rate_hz: float | None = None,
               interpolate: bool = False, min_dwell: float = DEFAULT_MIN_DWELL_S,
               events_topic: str | None = "/demo/events", skip_bad: bool = False, recover: bool = False,
               pose_frames: Mapping[str, str] | None = None, urdf: str | os.PathLike[str] | None = None,
               progress: Callable[[int, int], None] | None = None) -> Trace:
    """Ground MCAP pose logs into a trace (see the module docstring and `symbolctl.formats.trace`).

    Args:
        paths: MCAP files of one recording, in order.
        config: the relations config; entity frames are frame ids in the logs.
        topics: pose topics to read (None: every topic with a pose schema).
        start: seconds from the log's first message where the trace starts.
        end: seconds from the log's first message where the trace ends.
        rate_hz: evaluate on a regular grid instead of at every pose change.
        interpolate: blend transforms between samples (linear, slerp) instead of holding them.
        min_dwell: seconds a symbol change must persist to count.
        events_topic: the demonstration events topic.
        skip_bad: drop transforms with zero or NaN quaternions instead of failing.
        recover: ground what is intact of a truncated or corrupt file instead of failing.
        pose_frames: child frame per pose topic (PoseStamped, PoseInFrame), overriding the default rule.
        urdf: the robot's URDF, for joint states (default: the one the log holds).
        progress: called with (bytes read, total bytes) after each chunk.

    Returns:
        The trace; `trace.summary()` gives the counts for the CLI.
    """
    _check_options(start=start, end=end, rate_hz=rate_hz, min_dwell=min_dwell)
    g = _LogGrounding(paths, config, topics=topics, start=start, end=end, rate_hz=rate_hz,
                      interpolate=interpolate, min_dwell=min_dwell, events_topic=events_topic,
                      skip_bad=skip_bad, recover=recover, pose_frames=pose_frames, urdf=urdf)
    return g.run(progress)


def _check_options(*, start: float | None, end: float | None, rate_hz: float | None, min_dwell: float) -> None:
    """Refuse options that have no meaning (NaN, negative times, an empty range, an unbounded grid)."""
    for flag, value in (("--start", start), ("--end", end), ("--min-dwell", min_dwell)):
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise GroundingError(f"{flag} must be a finite number of seconds ≥ 0, got {value}")
    if rate_hz is not None and not (math.isfinite(rate_hz) and MIN_RATE_HZ <= rate_hz <= MAX_RATE_HZ):
        raise GroundingError(f"--rate must be a frequency from {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz (the log's "
                             f"clock counts nanoseconds), got {rate_hz}")
    if start is not None and end is not None and not start < end:
        raise GroundingError(f"--end ({end} s) must be after --start ({start} s)")


@contextlib.contextmanager
def _naming(where: object) -> Iterator[None]:
    """Prefix the file being grounded to the errors of the transform tree and of evaluation."""
    try:
        yield
    except GroundingError as exc:
        if str(where) in str(exc):  # named already (the reader's errors, or a nested `_naming`): once is enough
            raise
        raise GroundingError(f"{where}: {exc}") from None


def _seconds_ns(seconds: float) -> int:
    return round(min(seconds, _MAX_SECONDS) * 1e9)


class _LogGrounding:
    def __init__(self, paths: Sequence[str | os.PathLike[str]], config: Config, **opts: Any) -> None:
        self.paths = [Path(p) for p in paths]
        self.config = config
        self.opts = opts
        # The log reader is imported here: grounding a scene (the planner's path) needs none of it.
        from symbolctl.logs.reader import PoseLogReader

        self.reader = PoseLogReader(self.paths, topics=opts["topics"], events_topic=opts["events_topic"],
                                    recover=opts["recover"], skip_bad=opts["skip_bad"],
                                    pose_frames=opts["pose_frames"], urdf=opts["urdf"])
        self.tree = tftree.TransformTree(self.reader.frames, interpolate=opts["interpolate"])
        self.entities = EntityChains(config, self.reader, self.tree)
        self.coder = RelationCoder(config, kernel=False)  # until numba's import pays (`_ground`)
        self.debounce = [Debounce(_seconds_ns(opts["min_dwell"])) for _ in config.relations]
        self.frontier = -(1 << 62)
        self.t_first: int | None = None
        self.t_last: int | None = None
        self.last_log_ns = -(1 << 62)
        self.pending: list[RawEvent] = []
        self.events: list[tuple[RawEvent, dict[str, Pose]]] = []
        self.grid_next = 0
        self.due: int | None = None  # the latest time due for grounding and not yet grounded (`_wait_or_ground`)
        self.due_path: Path | None = None  # the file being read when it fell due (for errors)
        self.due_transforms = 0
        self.last_poses: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.pose_samples = motion.PoseSamples()

    def run(self, progress: Callable[[int, int], None] | None) -> Trace:
        reader = self.reader
        for batch in reader.batches():
            if self.due is not None and (reader.path != self.due_path
                                         or not self.tree.grows_after(batch.transforms, self.due)):
                self._ground_due()
            with _naming(reader.path):
                self.tree.add(batch.transforms)
                if self.entities.stale:
                    self.entities.resolve()  # a parent changed, or a static edge turned timed
                self.pending.extend(batch.events)
                self.last_log_ns = max(self.last_log_ns, batch.max_log_ns)
                if self.opts["end"] is not None and reader.first_log_ns is not None:
                    # The chunks' log times are on the log's clock.
                    reader.stop_after_ns = self._bound("end") - reader.clock.log_to_trace(0) + REORDER_WINDOW_NS
                if batch.max_log_ns >= 0:
                    self._wait_or_ground(batch.max_log_ns - REORDER_WINDOW_NS, len(batch.transforms))
            if progress is not None:
                progress(reader.bytes_done, reader.bytes_total)
        if reader.first_log_ns is None:
            raise GroundingError(f"no pose messages in {', '.join(map(str, self.paths))}")
        self._ground_due()
        with _naming(", ".join(map(str, self.paths))):
            self._evaluate(1 << 62, final=True)
        if self.entities.chains is None:
            self._raise_not_ready()
        if self.t_first is None:
            where = ", ".join(map(str, self.paths))
            data_end = self._data_end()
            if self.opts["start"] is not None and self._bound("start") > data_end:
                raise GroundingError(f"--start {self.opts['start']} s is past the end of {where}: its last pose is "
                                     f"{(data_end - (reader.first_log_ns or 0)) / 1e9:.3f} s after its first message")
            raise GroundingError(f"no poses between start and end in {where}")
        return self._trace()

    def _bound(self, key: str) -> int:
        value = self.opts[key]
        base = self.reader.clock.log_to_trace(self.reader.first_log_ns or 0)
        if value is None:
            return base - (1 << 61) if key == "start" else 1 << 62
        return base + _seconds_ns(value)

    def _data_end(self) -> int:
        """The last pose sample's time (with only static transforms: the last log time)."""
        last = self.tree.last_time(self.entities.edges)
        return max(self.entities.t_ready, self.last_log_ns) if last is None else last

    def _wait_or_ground(self, until: int, transforms: int) -> None:
        """The times up to `until` are due: ground them now, or with those of the next batches.

        Grounding may wait while the next batches only add samples later than the times due, on timed edges the
        tree has, from parents they have had (`run` grounds what is due before any other batch): held samples,
        the times' poses and change times are then what they are now, bit for bit. So it waits, for fewer,
        larger numpy calls, once the trace has begun, when the times are pose changes with samples held, and
        without --start or --end (their bounds move with the log's first log time, which a later chunk may
        lower).
        """
        self.due = until if self.due is None else max(self.due, until)
        self.due_path = self.reader.path
        self.due_transforms += transforms
        o = self.opts
        may_wait = (self.t_first is not None and o["rate_hz"] is None and not o["interpolate"]
                    and o["start"] is None and o["end"] is None)
        if not may_wait or self.due_transforms >= GROUND_EVERY_TRANSFORMS:
            self._ground_due()

    def _ground_due(self) -> None:
        if self.due is not None:
            with _naming(self.due_path):
                self._evaluate(self.due)
            self.due, self.due_transforms = None, 0

    def _evaluate(self, until: int, final: bool = False) -> None:
        """Ground the times up to `until` (log time less the reorder window; at the end, a sentinel)."""
        if self.entities.chains is None and not self.entities.resolve():
            if not self.reader.joints.waiting_for_urdf:  # joint states kept for a URDF still to come need the rest
                self.tree.prune(until)
            return
        start, end = self._bound("start"), self._bound("end")
        hi = min(until, end)
        if self.opts["rate_hz"] is not None:
            # The grid stops at the last pose sample: `until` is a sentinel at the end, and log times
            # may run on another clock than the stamps.
            self._ground_grid(min(hi, self._data_end()), start)
        else:
            lo = max(self.frontier, self.entities.t_ready - 1, start - 1)
            if final:
                hi = min(hi, self._data_end())
            if hi > lo:
                times = self._change_times(lo, hi, start)
                if len(times):
                    self._ground(times)
        due = [e for e in self.pending if e.t_ns <= until]
        if due:
            self.pending = [e for e in self.pending if e.t_ns > until]
            self._event_poses([e for e in due if start <= e.t_ns <= end])
        self.frontier = max(self.frontier, until)
        self.tree.prune(until)

    def _ground_grid(self, hi: int, start: int) -> None:
        """Ground the `rate_hz` grid's instants up to `hi`, from the first instant every entity has a pose."""
        first = max(self.entities.t_ready, start)
        if hi < first:
            return
        rate = self.opts["rate_hz"]
        step = 1e9 / rate
        k1 = int(np.floor((hi - first) / step))
        if k1 >= MAX_RATE_INSTANTS:
            raise GroundingError(f"--rate {rate:g} Hz over {(hi - first) / 1e9:.3f} s of poses is more than "
                                 f"{MAX_RATE_INSTANTS:,} evaluation instants (the limit): lower --rate, or narrow "
                                 "--start/--end")
        for k in range(self.grid_next, k1 + 1, _GRID_BLOCK):
            self._ground(first + np.round(np.arange(k, min(k + _GRID_BLOCK, k1 + 1)) * step).astype(np.int64))
        self.grid_next = max(self.grid_next, k1 + 1)

    def _change_times(self, lo: int, hi: int, start: int) -> np.ndarray:
        """The times in (lo, hi] an input pose changes, and the trace's first instant."""
        first = max(self.entities.t_ready, start)
        times = self.tree.sample_times(self.entities.edges, lo, hi)
        if lo < first <= hi and (not len(times) or times[0] != first):
            # The trace starts at `first` with the poses held from before it.
            times = np.concatenate([[first], times[times > first]])
        return times

    def _ground(self, times: np.ndarray) -> None:
        changes: dict[str, np.ndarray] = {}
        poses = self.entities.poses(times, changes)
        codes = self.coder.codes(poses, changes)
        if not self.coder.kernel and self._numba_pays():
            self.coder.kernel = True
        for d, c in zip(self.debounce, codes):
            d.feed(times, c)
        if self.t_first is None:
            self.t_first = int(times[0])
        self.t_last = int(times[-1])
        self.last_poses = {name: (p[-1].copy(), q[-1].copy()) for name, (p, q) in poses.items()
                           if np.isfinite(p[-1]).all()}
        if self._marks_demonstrations():
            self.pose_samples.clear()
        else:
            self.pose_samples.keep(times, poses, self.t_first)

    def _numba_pays(self) -> bool:
        """Whether the numba relation kernel pays for its import in the rest of this grounding: the pose pairs
        still to ground (projected from those grounded and the bytes read so far) take longer in numpy."""
        done = self.reader.bytes_done
        if not done:
            return False
        rest = self.coder.pairs * max(self.reader.bytes_total - done, 0) / done
        return rest * _NUMPY_S_PER_PAIR > NUMBA_IMPORT_S

    def _marks_demonstrations(self) -> bool:
        return any(raw.kind in trace_format.BOUNDARY_EVENTS for raw, _ in self.events)

    def _event_poses(self, events: list[RawEvent]) -> None:
        if not events:
            return
        times = np.array([e.t_ns for e in events], np.int64)
        early = times < self.entities.t_ready
        if early.any():
            e = events[int(np.flatnonzero(early)[0])]
            raise GroundingError(f"event {e.kind!r} at t={e.t_ns} ns comes before every entity has a pose "
                                 f"(all poses are known from t={self.entities.t_ready} ns)")
        poses = self.entities.poses(times)
        for k, e in enumerate(events):
            self.events.append((e, motion.pose_records(poses, k)))

    def _raise_not_ready(self) -> None:
        r = self.reader
        seen = ", ".join(sorted(r.frames)) or "none"
        where = ", ".join(map(str, self.paths))
        world = self.config.world
        for e in [world] + self.entities.used:
            if r.frame_index(e.frame) is None and not e.optional:
                skipped = r.skipped_pose_topics()
                raise GroundingError(f"frame {e.frame!r} of entity {e.name} never appears in {where}; "
                                     f"frames seen: {seen}" + (f"; topics not read: {skipped}" if skipped else ""))
        for e in self.entities.used:
            if r.frame_index(e.frame) is None:  # an optional entity absent from the log
                continue
            try:
                with _naming(where):
                    chain = self.tree.chain(self.entities.frame(e.frame), self.entities.root())
            except tftree.BrokenChain as b:
                names = [r.frames[f] for f in b.chain] + [r.frames[b.frame]]
                first = self.tree.edges[b.chain[0]].first_ns if b.chain else None
                at = f"; {e.frame!r} first placed at t={first} ns" if first is not None else \
                    f"; {e.frame!r} only ever appears as a parent frame"
                raise GroundingError(
                    f"{where}: broken chain for entity {e.name}: no transform has child frame {r.frames[b.frame]!r} "
                    f"(missing edge ? → {r.frames[b.frame]!r}), so {' → '.join(names)} never reaches the world "
                    f"frame {world.frame!r}{at}") from None
            for c in chain:
                edge = self.tree.edges[c]
                if not edge.static and not len(edge.t):
                    raise GroundingError(f"no usable transform {r.frames[edge.parent]!r} → {r.frames[c]!r} "
                                         f"for entity {e.name} in {where}")
        raise GroundingError(f"no pose messages for the config's entities in {where}")

    def _trace(self) -> Trace:
        assert self.t_first is not None and self.t_last is not None
        records: list[Any] = state_records(self.debounce, self.coder, self.t_first, self.t_last)
        trace = Trace(header={}, records=records)
        states = trace.states()
        events = []
        for raw, poses in self.events:
            # The state at an event: the last state at or before it.
            current = states[0][1]
            for t, s in states:
                if t > raw.t_ns:
                    break
                current = s
            events.append(Event(raw.t_ns, raw.kind, raw.argument, current, poses))
        kinematics: dict[str, Any] | None = None
        motion_records: list[Any] = []
        if not self._marks_demonstrations():
            # The TCP's stops, and the poses at the last instant (what `plan --at` reads of a trace).
            kinematics, stops = self.pose_samples.kinematics(self.config)
            final = trace_format.PoseSample(self.t_last, motion.pose_records(
                {name: (p[None], q[None]) for name, (p, q) in self.last_poses.items()}, 0))
            motion_records = [*stops, final]
        order = {StateRecord: 0, ChangeRecord: 0, Event: 1, trace_format.Stop: 2, trace_format.PoseSample: 3}
        trace.records = sorted(records + events + motion_records, key=lambda r: (r.t_ns, order[type(r)]))
        stats = self.reader.stats
        seen = set(self.reader.frames)
        trace.header = {
            "format": FORMAT, "version": VERSION if kinematics is None else trace_format.KINEMATICS_VERSION,
            "config": {"name": self.config.name, "hash": self.config.hash,
                       "path": str(self.config.path) if self.config.path else None},
            "sources": [str(p) for p in self.paths],
            "topics": sorted(self.reader.topics_read),
            "time_range": [self.t_first, self.t_last],
            "entities": [e.name for e in self.config.entities],
            "min_dwell_s": float(self.opts["min_dwell"]),
            "rate_hz": None if self.opts["rate_hz"] is None else float(self.opts["rate_hz"]),
            "interpolate": bool(self.opts["interpolate"]),
            **({} if kinematics is None else {"kinematics": kinematics}),
            "stats": {"renormalised": stats.renormalised, "skipped": stats.skipped, "truncated": stats.truncated,
                      "entities_never_seen": [e.name for e in self.config.entities
                                              if not e.is_world and e.frame not in seen]},
        }
        # Only when there is something to say: the traces of clean logs keep their bytes.
        if self.tree.warnings:
            trace.header["stats"]["warnings"] = list(self.tree.warnings)
        if self.reader.skipped:
            trace.header["stats"]["topics_not_read"] = dict(sorted(self.reader.skipped.items()))
        if stats.unknown_time:
            trace.header["stats"]["unknown_time"] = stats.unknown_time
        trace.final_poses = self.last_poses
        return trace

