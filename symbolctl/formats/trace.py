"""The trace: a grounded demonstration as ordered, timestamped symbolic states and events.

JSON Lines format, version 1 or 2 (one JSON object per line, UTF-8, `\\n` line ends; `\\n` is the
only line break: U+2028, U+2029 and U+0085 in strings are written escaped, and the reader splits on
`\\n` alone). JSON is strict: no NaN or Infinity, nesting at most `MAX_NESTING` levels (a trace
needs 4).

Line 1, the header::

    {"format": "symbolctl-trace", "version": 1,
     "config": {"name": ..., "hash": ..., "path": ...},   # Config.hash: the symbols' definition
     "sources": ["demo.mcap", ...], "topics": ["/tf", "/tf_static", ...],
     "time_range": [t0_ns, t1_ns], "entities": ["World", "Gripper", ...],
     "min_dwell_s": 0.15, "rate_hz": null, "interpolate": false,
     "stats": {"renormalised": 0, "skipped": 0, "truncated": null}}

Then records in time order (t in nanoseconds, the log's clock):

- `{"t": t, "type": "state", "atoms": [[pred, a, b], ...]}` — the full state; the first record.
- `{"t": t, "type": "change", "add": [...], "remove": [...]}` — the state changed at t.
- `{"t": t, "type": "event", "event": "start"|"stop"|"waypoint"|"grasp"|"release",
  "argument": "<skill name>"|null, "atoms": [...], "poses": {entity: {"position": [x, y, z],
  "orientation": [x, y, z, w]}}}` — a demonstration event, the full (debounced) state at that
  instant and every entity's world pose (ROS quaternion order).
- `{"t": t, "type": "stop", ...}` — version 2 only, see below.
- `{"t": t, "type": "poses", "poses": {entity: {"position": [...], "orientation": [...]}}}` — a
  pose sample: every entity's world pose at t.

A trace with start/stop events is version 1 and has no stops or pose samples, so its bytes are as
they were before either record existed.

Version 2 is the trace of a log without start/stop events: version 1 plus what the `kinematic`
segmenter needs of the motion, which it finds in the TCP's pose samples (every entity's world pose at
the first evaluation instant of each `POSE_SAMPLE_PERIOD_NS`, 20 ms, from the trace's first instant).
`ground` takes those samples and writes, instead of them, the TCP's *stops* found in them
(`symbolctl.grounding.motion`: the part of the segmentation that needs every sample and no option):
the header gains `"kinematics": {"tool": entity|null, "samples": N, "missing": t|null,
"lever_m": 0.1, "still_speed": 0.01, "dip": 0.3}` (after `interpolate`: the TCP, the number of pose
samples, the first sample without the TCP's pose, and the thresholds the stops were found with),
and each stop is a record:

- `{"t": t, "type": "stop", "kind": "still", "last": t_last, "edge": bool, "poses": {...},
  "last_poses": {...}, "mean_poses": {...}}` — the TCP still (below `still_speed`) from sample t to
  sample t_last, every entity's pose at both, and each entity's mean pose over the spell's samples;
  `edge`: the spell holds the first or the last sample;
- `{"t": t, "type": "stop", "kind": "dip", "poses": {...}}` — a velocity minimum at sample t.

Its one pose sample is every entity's world pose at the trace's last instant (what `plan --at`
reads). A version 1 trace's pose samples, as `ground` wrote them before version 2, still read and
segment to the same demonstrations. A reader that predates version 2 refuses such a trace by name
("unsupported trace version 2").

An atom is `[predicate, reference, target]`; atom lists are sorted; type predicates (`isA<Type>`)
are not in traces. Keys are written in the order above and floats as Python's shortest
round-trip repr, so the same inputs give byte-identical files.

The MCAP format (`format="mcap"`) holds the same records: `symbolctl.formats.trace_mcap`.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from symbolctl.errors import TraceError
from symbolctl.files import atomic_path
from symbolctl.geometry.pose import Pose
from symbolctl.logs.events import EVENT_KINDS
from symbolctl.values import is_number

if TYPE_CHECKING:
    from symbolctl.formats.config import Config

FORMAT = "symbolctl-trace"
VERSION = 1
KINEMATICS_VERSION = 2  # a trace with stops (a log without start/stop events)
VERSIONS = (VERSION, KINEMATICS_VERSION)
STATE_TOPIC = "/symbolctl/state"
EVENTS_TOPIC = "/symbolctl/events"
STOPS_TOPIC = "/symbolctl/stops"
POSES_TOPIC = "/symbolctl/poses"
STOP_KINDS = ("still", "dip")
KINEMATICS_THRESHOLDS = ("lever_m", "still_speed", "dip")  # the header's record of how the stops were found
BOUNDARY_EVENTS = ("start", "stop")  # a trace with these marks its demonstrations; one without has pose samples
POSE_SAMPLE_PERIOD_NS = 20_000_000  # 50 Hz: well above the bandwidth of a hand-guided arm's motion
MAX_NESTING = 16
# Line breaks to Unicode (str.splitlines, editors) that json.dumps(ensure_ascii=False) leaves raw.
_LINE_SEPARATORS = (("\u2028", "\\u2028"), ("\u2029", "\\u2029"), ("\x85", "\\u0085"))

Atom = tuple[str, str, str]
State = frozenset[Atom]
PoseRecord = tuple[tuple[float, float, float], tuple[float, float, float, float]]
"""A pose as an event holds it: plain floats, position then quaternion x y z w, as read from or written to the
file. Plain tuples, not `Pose`'s arrays, so that records compare equal and hash as values (a trace read back
equals the one written) and serialise as they are; `Pose.of(*record)` computes with one."""


@dataclass(frozen=True)
class StateRecord:
    t_ns: int
    atoms: State


@dataclass(frozen=True)
class ChangeRecord:
    t_ns: int
    add: State
    remove: State


@dataclass(frozen=True)
class Event:
    """A demonstration event with the debounced state and every entity's world pose at that instant."""

    t_ns: int
    kind: str
    argument: str | None
    state: State
    poses: dict[str, PoseRecord]


@dataclass(frozen=True)
class PoseSample:
    """Every entity's world pose at one instant: the kinematics of a trace without events."""

    t_ns: int
    poses: dict[str, PoseRecord]


@dataclass(frozen=True)
class Stop:
    """Where the TCP stops (version 2): still from sample `t_ns` to sample `last_ns`, or a velocity minimum
    (`kind="dip"`, one sample), with every entity's pose at both ends and its mean over a still spell."""

    t_ns: int                          # the first still sample (a dip's one)
    kind: str                          # one of STOP_KINDS
    last_ns: int                       # the last still sample (a dip: t_ns)
    edge: bool                         # the spell holds the trace's first or last sample
    poses: dict[str, PoseRecord]       # at t_ns
    last_poses: dict[str, PoseRecord]  # at last_ns
    mean_poses: dict[str, PoseRecord]  # each entity's mean over the spell

    def pose_maps(self) -> tuple[dict[str, PoseRecord], ...]:
        return (self.poses, self.last_poses, self.mean_poses) if self.kind == "still" else (self.poses,)


Record = StateRecord | ChangeRecord | Event | Stop | PoseSample


@dataclass
class Trace:
    """A header (see the module docstring) and time-ordered records."""

    header: dict[str, Any]
    records: list[Record] = field(default_factory=list)
    final_poses: dict[str, Pose] | None = field(default=None, compare=False, repr=False)
    """Every entity's world pose at the trace's last instant, when grounded from a log (not written)."""

    def states(self) -> list[tuple[int, State]]:
        """(t_ns, full state) at the first record and after each change."""
        out: list[tuple[int, State]] = []
        state: State = frozenset()
        for r in self.records:
            if isinstance(r, StateRecord):
                state = r.atoms
            elif isinstance(r, ChangeRecord):
                state = (state - r.remove) | r.add
            else:
                continue
            out.append((r.t_ns, state))
        return out

    def state_at(self, t_ns: int) -> State:
        """The state in effect at `t_ns` (the last state or change at or before it)."""
        states = self.states()
        if not states or t_ns < states[0][0]:
            raise TraceError(f"t={t_ns} ns is before the trace starts"
                             + (f" (t={states[0][0]} ns)" if states else " (the trace has no states)"))
        current = states[0][1]
        for t, s in states:
            if t > t_ns:
                break
            current = s
        return current

    def events(self) -> list[Event]:
        return [r for r in self.records if isinstance(r, Event)]

    def pose_samples(self) -> list[PoseSample]:
        return [r for r in self.records if isinstance(r, PoseSample)]

    def stops(self) -> list[Stop]:
        return [r for r in self.records if isinstance(r, Stop)]

    def summary(self) -> dict[str, Any]:
        """Counts for the CLI's summary (`--json`)."""
        t0, t1 = self.header.get("time_range") or [0, 0]
        stats = self.header.get("stats", {})
        return {
            "records": len(self.records),
            "state_changes": sum(isinstance(r, ChangeRecord) for r in self.records),
            "events": sum(isinstance(r, Event) for r in self.records),
            "duration_s": (t1 - t0) / 1e9,
            "entities_never_seen": list(stats.get("entities_never_seen", [])),
            "renormalised_quaternions": int(stats.get("renormalised", 0)),
            "skipped": int(stats.get("skipped", 0)),
            "truncated": stats.get("truncated"),
        }


def atoms_json(state: State) -> list[list[str]]:
    """A state's atoms as a trace writes them: lists, sorted."""
    return [list(a) for a in sorted(state)]


def record_to_json(r: Record) -> dict[str, Any]:
    """A record as its JSONL object (keys in the documented order)."""
    if isinstance(r, StateRecord):
        return {"t": r.t_ns, "type": "state", "atoms": atoms_json(r.atoms)}
    if isinstance(r, ChangeRecord):
        return {"t": r.t_ns, "type": "change", "add": atoms_json(r.add), "remove": atoms_json(r.remove)}
    poses = _poses_json(r.poses)
    if isinstance(r, PoseSample):
        return {"t": r.t_ns, "type": "poses", "poses": poses}
    if isinstance(r, Stop):
        if r.kind == "dip":
            return {"t": r.t_ns, "type": "stop", "kind": r.kind, "poses": poses}
        return {"t": r.t_ns, "type": "stop", "kind": r.kind, "last": r.last_ns, "edge": r.edge, "poses": poses,
                "last_poses": _poses_json(r.last_poses), "mean_poses": _poses_json(r.mean_poses)}
    return {"t": r.t_ns, "type": "event", "event": r.kind, "argument": r.argument, "atoms": atoms_json(r.state),
            "poses": poses}


def _poses_json(poses: dict[str, PoseRecord]) -> dict[str, Any]:
    return {name: {"position": [float(v) for v in p], "orientation": [float(v) for v in q]}
            for name, (p, q) in poses.items()}


def json_text(obj: Any) -> str:
    """The JSON text of one line of a trace (or one of its MCAP messages): compact, strict, one line."""
    text = json.dumps(obj, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    if not text.isascii():  # the separators can only be inside strings, where the escape means the same
        for raw, escaped in _LINE_SEPARATORS:
            text = text.replace(raw, escaped)
    return text


def write_trace(trace: Trace, path: str | os.PathLike[str], format: str = "jsonl") -> None:
    """Write a trace atomically as JSON Lines or as MCAP (see the module docstring)."""
    if format == "jsonl":
        lines = [json_text(trace.header)] + [json_text(record_to_json(r)) for r in trace.records]
        with atomic_path(path) as tmp:
            tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    elif format == "mcap":
        from symbolctl.formats.trace_mcap import write_trace_mcap  # the container's code, loaded when used

        with atomic_path(path) as tmp:
            write_trace_mcap(trace, tmp)
    else:
        raise TraceError(f"unknown trace format {format!r}; formats are: jsonl, mcap")


def read_trace(path: str | os.PathLike[str]) -> Trace:
    """Read a trace (JSON Lines or MCAP); any problem is a `TraceError` naming the file and line."""
    from symbolctl.logs.mcap_scan import MAGIC  # the container's module, loaded once a file is read

    path = Path(path)
    try:
        with open(path, "rb") as f:
            magic = f.read(len(MAGIC))
    except FileNotFoundError:
        raise TraceError(f"{path}: no such file") from None
    except OSError as exc:
        raise TraceError(f"{path}: cannot read: {exc}") from None
    if magic == MAGIC:
        from symbolctl.formats.trace_mcap import read_trace_mcap

        return read_trace_mcap(path)
    lines = path.read_bytes().split(b"\n")  # not splitlines: it also breaks at U+2028, U+0085, ...
    if lines[-1] == b"":
        lines.pop()
    text_lines = []
    for i, line in enumerate(lines, start=1):
        try:
            text_lines.append(line.decode("utf-8"))
        except UnicodeDecodeError:
            raise TraceError(f"{path}:{i}: not a symbolctl trace (not UTF-8 text)") from None
    return parse_trace_lines(path, text_lines)


def parse_trace_lines(path: Path, lines: list[str]) -> Trace:
    if not lines:
        raise TraceError(f"{path}:1: empty file, not a symbolctl trace")
    header = parse_json_line(path, 1, lines[0])
    _check_header(path, 1, header)
    trace = Trace(header=header)
    have_state = False
    last_t = None
    for i, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        obj = parse_json_line(path, i, line)
        record = _record(path, i, obj, not have_state, header["version"])
        if last_t is not None and record.t_ns < last_t:
            raise TraceError(f"{path}:{i}: records out of time order (t={record.t_ns} after t={last_t})")
        last_t = record.t_ns
        have_state = True
        trace.records.append(record)
    return trace


def parse_json_line(path: Path, line: int, text: str) -> Any:
    """One line's JSON value; invalid, non-finite or too deeply nested JSON is a `TraceError` at `path:line`."""
    try:
        value = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise TraceError(f"{path}:{line}: invalid JSON: {exc.msg} (column {exc.colno})") from None
    except RecursionError:
        raise TraceError(f"{path}:{line}: JSON nested more than {MAX_NESTING} levels deep") from None
    except ValueError as exc:  # NaN/Infinity, an integer of more than 4,300 digits
        raise TraceError(f"{path}:{line}: invalid JSON: {exc}") from None
    if _nested_deeper_than(value, MAX_NESTING, text):
        raise TraceError(f"{path}:{line}: JSON nested more than {MAX_NESTING} levels deep")
    return value


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def _nested_deeper_than(value: Any, limit: int, text: str) -> bool:
    if text.count("[") + text.count("{") <= limit:  # cannot nest deeper than its brackets
        return False
    stack = [(value, 1)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, (dict, list)):
            if depth > limit:
                return True
            stack.extend((c, depth + 1) for c in (v.values() if isinstance(v, dict) else v))
    return False


def _check_header(path: Path, line: int, header: Any) -> None:
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise TraceError(f"{path}:{line}: not a symbolctl trace (the header must have \"format\": \"{FORMAT}\")")
    version = header.get("version")
    if version not in VERSIONS or isinstance(version, bool):
        raise TraceError(f"{path}:{line}: unsupported trace version {version!r} "
                         f"(this symbolctl reads versions {', '.join(map(str, VERSIONS))})")
    for key in ("config", "time_range", "entities"):
        if key not in header:
            raise TraceError(f"{path}:{line}: the header has no {key!r}")
    if version == KINEMATICS_VERSION:
        _check_kinematics(path, line, header.get("kinematics"))


def _check_kinematics(path: Path, line: int, kin: Any) -> None:
    """A version 2 header's `kinematics` (see the module docstring)."""
    def integer(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    if not isinstance(kin, dict):
        raise TraceError(f"{path}:{line}: a version 2 header needs 'kinematics' (an object)")
    problems = [
        ("tool", kin.get("tool") is None or isinstance(kin.get("tool"), str), "an entity name or null"),
        ("samples", integer(kin.get("samples")) and kin["samples"] >= 0, "a count"),
        ("missing", kin.get("missing") is None or integer(kin.get("missing")), "a time in nanoseconds or null"),
        *((k, is_number(kin.get(k)), "a number") for k in KINEMATICS_THRESHOLDS)]
    for key, ok, what in problems:
        if not ok:
            raise TraceError(f"{path}:{line}: the header's kinematics.{key} must be {what}")


def _atom_list(path: Path, line: int, value: Any, key: str) -> State:
    if not isinstance(value, list) or not all(
            isinstance(a, list) and len(a) == 3 and all(isinstance(x, str) for x in a) for a in value):
        raise TraceError(f"{path}:{line}: {key!r} must be a list of [predicate, argument, argument]")
    return frozenset(tuple(a) for a in value)  # type: ignore[misc]


def _record(path: Path, line: int, obj: Any, first: bool, version: int) -> Record:
    if not isinstance(obj, dict):
        raise TraceError(f"{path}:{line}: a record must be a JSON object")
    t = obj.get("t")
    if not isinstance(t, int) or isinstance(t, bool):
        raise TraceError(f"{path}:{line}: 't' must be an integer time in nanoseconds")
    kind = obj.get("type")
    if first and kind != "state":
        raise TraceError(f"{path}:{line}: the first record must be a full 'state', not {kind!r}")
    if kind == "state":
        return StateRecord(t, _atom_list(path, line, obj.get("atoms"), "atoms"))
    if kind == "change":
        return ChangeRecord(t, _atom_list(path, line, obj.get("add"), "add"),
                            _atom_list(path, line, obj.get("remove"), "remove"))
    if kind == "event":
        event = obj.get("event")
        if event not in EVENT_KINDS:
            raise TraceError(f"{path}:{line}: unknown event {event!r}; events are: {', '.join(EVENT_KINDS)}")
        argument = obj.get("argument")
        if argument is not None and not isinstance(argument, str):
            raise TraceError(f"{path}:{line}: 'argument' must be a string or null")
        return Event(t, event, argument, _atom_list(path, line, obj.get("atoms"), "atoms"), _poses(path, line, obj))
    if kind == "poses":
        return PoseSample(t, _poses(path, line, obj))
    if kind == "stop" and version == KINEMATICS_VERSION:
        return _stop(path, line, t, obj)
    raise TraceError(f"{path}:{line}: unknown record type {kind!r} ("
                     + ("state, change, event, stop or poses)" if version == KINEMATICS_VERSION else
                        "state, change, event or poses; a stop needs a version 2 trace)"))


def _stop(path: Path, line: int, t: int, obj: dict[str, Any]) -> Stop:
    kind = obj.get("kind")
    if kind not in STOP_KINDS:
        raise TraceError(f"{path}:{line}: unknown stop kind {kind!r}; kinds are: {', '.join(STOP_KINDS)}")
    poses = _poses(path, line, obj)
    if kind == "dip":
        return Stop(t, kind, t, False, poses, poses, poses)
    last, edge = obj.get("last"), obj.get("edge")
    if not isinstance(last, int) or isinstance(last, bool) or last < t:
        raise TraceError(f"{path}:{line}: a still stop's 'last' must be an integer time in nanoseconds, not before "
                         "its 't'")
    if not isinstance(edge, bool):
        raise TraceError(f"{path}:{line}: a still stop's 'edge' must be true or false")
    return Stop(t, kind, last, edge, poses, _poses(path, line, obj, "last_poses"),
                _poses(path, line, obj, "mean_poses"))


def _poses(path: Path, line: int, obj: dict[str, Any], key: str = "poses") -> dict[str, PoseRecord]:
    poses = obj.get(key)
    if not isinstance(poses, dict):
        raise TraceError(f"{path}:{line}: {key!r} must map entities to poses")
    out: dict[str, PoseRecord] = {}
    for name, pose in poses.items():
        try:
            p = tuple(float(v) for v in pose["position"])
            q = tuple(float(v) for v in pose["orientation"])
        except (TypeError, KeyError, ValueError):
            raise TraceError(f"{path}:{line}: pose of {name!r} needs 'position' [x, y, z] and "
                             "'orientation' [x, y, z, w]") from None
        if len(p) != 3 or len(q) != 4:
            raise TraceError(f"{path}:{line}: pose of {name!r} needs 3 position and 4 orientation values")
        out[name] = (p, q)  # type: ignore[assignment]
    return out


def check_trace_config(tr: Trace, config: Config, path: str | os.PathLike[str]) -> None:
    """A trace must fit `config`: made with it (another config has other symbols), and every event's
    poses of the config's entities, finite, with non-zero quaternions (learning and planning use them).
    A `start` needs a skill name, as `ground` requires of the log."""
    header = tr.header.get("config") or {}
    config.check_made_with(path, header.get("name"), header.get("hash"), "ground it again with this config")
    names = {e.name for e in config.entities}
    for index, record in enumerate(tr.records):
        if getattr(record, "kind", None) == "start" and not (record.argument or "").strip():
            raise TraceError(f"{_record_place(path, index)}: the start event at {record.t_ns / 1e9:.3f} s "
                             "has no skill name")
        pose_maps = record.pose_maps() if isinstance(record, Stop) else (getattr(record, "poses", {}),)
        for name, (p, q) in (item for poses in pose_maps for item in poses.items()):
            if name not in names:
                problem = f"pose of {name!r}, which is not an entity of config {config.name!r}"
            elif not all(math.isfinite(v) for v in (*p, *q)):
                problem = f"pose of {name} is not finite"
            elif math.hypot(*q) < 1e-9:
                problem = f"pose of {name} has a zero quaternion"
            else:
                continue
            what = (f"the {record.kind} event" if isinstance(record, Event) else
                    f"the {record.kind} stop" if isinstance(record, Stop) else "the pose sample")
            raise TraceError(f"{_record_place(path, index)}: {what} at {record.t_ns / 1e9:.3f} s has a {problem}")


def _record_place(path: str | os.PathLike[str], index: int) -> str:
    """`file:line` of a trace's `index`-th record (after the header, blank lines skipped); an MCAP's name."""
    if Path(path).suffix.lower() != ".jsonl":
        return str(path)
    lines = Path(path).read_text(encoding="utf-8").split("\n")  # as the trace reader: not at U+2028
    records = [i for i, line in enumerate(lines[1:], start=2) if line.strip()]
    return f"{path}:{records[index]}" if index < len(records) else str(path)
