"""The MCAP encoding of a trace (`symbolctl.formats.trace`, `format="mcap"`), for Foxglove.

The header as metadata `symbolctl-trace` (key `header`), the state as JSON messages on
`/symbolctl/state` (`{"atoms": full state, "add": [...], "remove": [...]}`, one per state or change
record), events on `/symbolctl/events` (the JSONL event object), stops on `/symbolctl/stops` and pose
samples on `/symbolctl/poses` (their JSONL objects), beside a copy of the source's pose and event
topics, so Foxglove shows symbols next to the poses. Imported only when an MCAP trace is written or
read, as the `mcap` package is.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from symbolctl.errors import TraceError
from symbolctl.formats.trace import (
    EVENTS_TOPIC,
    POSES_TOPIC,
    STATE_TOPIC,
    STOPS_TOPIC,
    Event,
    PoseSample,
    State,
    StateRecord,
    Stop,
    Trace,
    atoms_json,
    json_text,
    parse_json_line,
    parse_trace_lines,
    record_to_json,
)

_STATE_SCHEMA = {
    "title": "symbolctl.State", "type": "object",
    "properties": {"atoms": {"type": "array", "items": {"type": "array", "items": {"type": "string"}}},
                   "add": {"type": "array"}, "remove": {"type": "array"}},
}
_EVENT_SCHEMA = {"title": "symbolctl.Event", "type": "object",
                 "properties": {"event": {"type": "string"}, "argument": {"type": ["string", "null"]}}}
_POSES_SCHEMA = {"title": "symbolctl.Poses", "type": "object", "properties": {"poses": {"type": "object"}}}
_STOP_SCHEMA = {"title": "symbolctl.Stop", "type": "object",
                "properties": {"kind": {"type": "string"}, "poses": {"type": "object"}}}


def write_trace_mcap(trace: Trace, path: Path) -> None:
    """Write `trace` to `path` as MCAP (see the module docstring); `trace.write_trace` makes it atomic."""
    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="symbolctl")
        w.add_metadata("symbolctl-trace", {"header": json_text(trace.header)})
        _copy_sources(trace, w)
        state_ch = w.register_channel(STATE_TOPIC, "json", w.register_schema(
            "symbolctl.State", "jsonschema", json_text(_STATE_SCHEMA).encode()))
        event_ch = w.register_channel(EVENTS_TOPIC, "json", w.register_schema(
            "symbolctl.Event", "jsonschema", json_text(_EVENT_SCHEMA).encode()))
        poses_ch = stops_ch = None
        state: State = frozenset()
        for r in trace.records:
            if isinstance(r, Event):
                w.add_message(event_ch, r.t_ns, json_text(record_to_json(r)).encode(), r.t_ns)
                continue
            if isinstance(r, Stop):
                if stops_ch is None:  # registered only when used, as the pose samples' channel
                    stops_ch = w.register_channel(STOPS_TOPIC, "json", w.register_schema(
                        "symbolctl.Stop", "jsonschema", json_text(_STOP_SCHEMA).encode()))
                w.add_message(stops_ch, r.t_ns, json_text(record_to_json(r)).encode(), r.t_ns)
                continue
            if isinstance(r, PoseSample):
                if poses_ch is None:  # registered only when used: a trace with events writes what it did
                    poses_ch = w.register_channel(POSES_TOPIC, "json", w.register_schema(
                        "symbolctl.Poses", "jsonschema", json_text(_POSES_SCHEMA).encode()))
                w.add_message(poses_ch, r.t_ns, json_text(record_to_json(r)).encode(), r.t_ns)
                continue
            if isinstance(r, StateRecord):
                state, add, remove = r.atoms, r.atoms, frozenset()
            else:
                state, add, remove = (state - r.remove) | r.add, r.add, r.remove
            msg = {"atoms": atoms_json(state), "add": atoms_json(add), "remove": atoms_json(remove)}
            w.add_message(state_ch, r.t_ns, json_text(msg).encode(), r.t_ns)
        w.finish()


def _copy_sources(trace: Trace, w: Any) -> None:
    """Copy the pose and event topics of the source logs (up to any truncation) into `w`."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    topics = set(trace.header.get("topics", []))
    for source in trace.header.get("sources", []):
        schemas: dict[int, int] = {}
        channels: dict[int, int | None] = {}
        pending: dict[int, Schema] = {}
        try:
            with open(source, "rb") as f:
                for rec in StreamReader(f).records:
                    if isinstance(rec, Schema):
                        pending[rec.id] = rec
                    elif isinstance(rec, Channel) and rec.id not in channels:
                        if rec.topic not in topics:
                            channels[rec.id] = None
                            continue
                        if rec.schema_id and rec.schema_id not in schemas:
                            s = pending[rec.schema_id]
                            schemas[rec.schema_id] = w.register_schema(s.name, s.encoding, s.data)
                        channels[rec.id] = w.register_channel(rec.topic, rec.message_encoding,
                                                              schemas.get(rec.schema_id, 0))
                    elif isinstance(rec, Message) and channels.get(rec.channel_id) is not None:
                        w.add_message(channels[rec.channel_id], rec.log_time, rec.data, rec.publish_time,
                                      rec.sequence)
        except FileNotFoundError:
            raise TraceError(f"{source}: the trace's source log is gone; cannot copy its pose topics") from None
        except Exception:
            # A truncated source was grounded with recover: copy what is intact, as grounding did.
            pass


def read_trace_mcap(path: Path) -> Trace:
    """Read a trace MCAP back: its records as JSON lines, checked as `trace.read_trace` checks a JSONL file."""
    from mcap.reader import make_reader

    header = None
    topics = [STATE_TOPIC, EVENTS_TOPIC, STOPS_TOPIC, POSES_TOPIC]
    rows: list[tuple[int, int, int, bytes]] = []
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            for meta in reader.iter_metadata():
                if meta.name == "symbolctl-trace":
                    header = meta.metadata.get("header")
            f.seek(0)
            reader = make_reader(f)
            for _, channel, message in reader.iter_messages(topics=topics):
                rows.append((message.log_time, topics.index(channel.topic), len(rows), message.data))
    except Exception as exc:
        raise TraceError(f"{path}: cannot read the trace MCAP: {exc}") from None
    # State, then events, stops and pose samples at the same instant, as in the JSONL file.
    rows.sort()
    lines: list[str] = []
    first = True
    for t, kind, _, data in rows:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise TraceError(f"{path}: the message on {topics[kind]} at log time {t} ns is not UTF-8 text") from None
        if kind > 0:  # an event, a stop or a pose sample: its JSONL object
            lines.append(text)
            continue
        obj = parse_json_line(path, len(lines) + 2, text)
        keys = ("atoms",) if first else ("add", "remove")
        if not isinstance(obj, dict) or any(k not in obj for k in keys):
            raise TraceError(f"{path}: the message on {STATE_TOPIC} at log time {t} ns is not a state (it needs "
                             f"{' and '.join(repr(k) for k in keys)})")
        rec = ({"t": t, "type": "state", "atoms": obj["atoms"]} if first else
               {"t": t, "type": "change", "add": obj["add"], "remove": obj["remove"]})
        lines.append(json.dumps(rec))
        first = False
    if header is None:
        raise TraceError(f"{path}: an MCAP without 'symbolctl-trace' metadata is not a symbolctl trace")
    return parse_trace_lines(path, [header] + lines)
