"""Reading pose logs (MCAP): transforms and demonstration events, streamed chunk by chunk.

`PoseLogReader` ties the pieces together: `symbolctl.logs.mcap_scan` reads the container,
`symbolctl.logs.decoders` chooses each channel's decoder from its (encoding, schema) (what is read
is listed there), `symbolctl.logs.cdr` reads ROS 2 messages in bulk, `symbolctl.logs.events` reads
the events (on the events topic, default `/demo/events`).

Rules:
- A transform's time is its own header stamp; a stamp of exactly zero falls back to the message's
  log time.
- A pose message (PoseStamped, PoseInFrame) is a transform from its `frame_id` (parent) to a child
  frame named after the topic: the last topic segment that is not `pose`
  (`/vision/workpiece/pose` → `workpiece`, `/door_marker` → `door_marker`), unless `pose_frames`
  maps the topic to a frame name.
- A file that ends early, or a record whose length runs past the end of the file or of its chunk,
  is an error naming the byte offset, or, with `recover=True`, everything before it is used.
- A pose topic's ROS 2 schema text must parse (mcap-ros2-support's parser): else an error names
  the topic and schema, as for any topic that is read but cannot be.
- Quaternions are normalised; those off unit length by more than `NORM_TOLERANCE` are counted. A
  zero or non-finite quaternion (or translation) is an error naming topic, frame and time, or
  with `skip_bad=True` the transform is dropped and counted.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Schema

from symbolctl.errors import GroundingError, PoseLogError, one_line
from symbolctl.geometry.so3 import quaternion_norms
from symbolctl.logs import cdr
from symbolctl.logs.decoders import EVENT_DECODERS, POSE_DECODERS, POSE_SCHEMAS, PoseDecoding, decoder_for
from symbolctl.logs.events import EventParser, RawEvent, read_event
from symbolctl.logs.mcap_scan import CorruptLog, McapScan, MessageBlock

NORM_TOLERANCE = 1e-6
STATIC_TOPICS = ("/tf_static",)


@dataclass
class Transforms:
    """Transforms parent → child as arrays (N samples); frames and topics are indices into tables."""

    stamp_ns: np.ndarray
    parent: np.ndarray
    child: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    static: np.ndarray
    topic: np.ndarray

    def __len__(self) -> int:
        return len(self.stamp_ns)

    @staticmethod
    def empty() -> Transforms:
        return Transforms(np.zeros(0, np.int64), np.zeros(0, np.int32), np.zeros(0, np.int32),
                          np.zeros((0, 3)), np.zeros((0, 4)), np.zeros(0, bool), np.zeros(0, np.int32))

    @staticmethod
    def concatenate(parts: Sequence[Transforms]) -> Transforms:
        if not parts:
            return Transforms.empty()
        if len(parts) == 1:
            return parts[0]
        return Transforms(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                            ("stamp_ns", "parent", "child", "translation", "rotation", "static", "topic")))

    def select(self, keep: np.ndarray) -> Transforms:
        return Transforms(self.stamp_ns[keep], self.parent[keep], self.child[keep], self.translation[keep],
                          self.rotation[keep], self.static[keep], self.topic[keep])


@dataclass
class Batch:
    """What one chunk (or a run of unchunked messages) contributed."""

    transforms: Transforms
    events: list[RawEvent]
    max_log_ns: int


@dataclass
class ReadStats:
    renormalised: int = 0
    skipped: int = 0
    truncated: str | None = None
    messages: int = 0


@dataclass
class _Channel:
    """A channel as read: its decoding (None: not read), or its event parser on the events topic."""

    topic: str
    topic_index: int
    static: bool = False
    decoding: PoseDecoding | None = None
    event: EventParser | None = None
    pose_frame: int = -1
    decode: Any = None  # the message decoder (bytes → message) of a pose channel


def pose_topic_frame(topic: str) -> str:
    """The child frame a pose topic stands for: its last segment that is not `pose`."""
    parts = [p for p in topic.split("/") if p]
    while len(parts) > 1 and parts[-1] == "pose":
        parts.pop()
    return parts[-1] if parts else topic


class PoseLogReader:
    """Streams the transforms and events of one or more MCAP files, in file order.

    Args:
        paths: MCAP files, read one after the other (e.g. the splits of one recording).
        topics: pose topics to read; None reads every topic with a pose schema.
        events_topic: the demonstration events topic (read if present).
        recover: on a truncated or corrupt file, keep what came before instead of failing.
        skip_bad: drop transforms with zero or non-finite quaternions instead of failing.
        pose_frames: child frame per pose topic, overriding `pose_topic_frame`.
        stop_after_ns: stop reading after a chunk whose messages all have later log times.
    """

    def __init__(self, paths: Sequence[str | os.PathLike[str]], *, topics: Sequence[str] | None = None,
                 events_topic: str | None = "/demo/events", recover: bool = False, skip_bad: bool = False,
                 pose_frames: Mapping[str, str] | None = None, stop_after_ns: int | None = None) -> None:
        self.paths = [Path(p) for p in paths]
        self.topics = list(topics) if topics is not None else None
        self.events_topic = events_topic
        self.recover = recover
        self.skip_bad = skip_bad
        self.pose_frames = dict(pose_frames or {})
        self.stop_after_ns = stop_after_ns
        self.frames: list[str] = []
        self._frame_index: dict[str, int] = {}
        self.topic_names: list[str] = []
        self.topics_seen: dict[str, str] = {}
        self.topics_read: set[str] = set()
        self.first_log_ns: int | None = None
        self.stats = ReadStats()
        self.bytes_total = sum(p.stat().st_size for p in self.paths if p.exists())
        self.bytes_done = 0
        self.path: Path | None = None  # the file being read
        self._schemas: dict[int, Any] = {}  # of the file being read
        self._channels: dict[int, _Channel] = {}

    def frame_id(self, name: str) -> int:
        """The index of a frame name, adding it to the table."""
        index = self._frame_index.get(name)
        if index is None:
            index = self._frame_index[name] = len(self.frames)
            self.frames.append(name)
        return index

    def frame_index(self, name: str) -> int | None:
        """The index of a frame name seen so far (in a transform), or None."""
        return self._frame_index.get(name)

    def batches(self) -> Iterator[Batch]:
        """Yield one `Batch` per chunk of every file; check the chosen topics at the end."""
        for path in self.paths:
            self.path = path
            yield from self._file_batches(path)
        if self.topics is not None:
            missing = [t for t in self.topics if t not in self.topics_seen]
            if missing:
                raise PoseLogError(f"topic {missing[0]!r} is not in {_names(self.paths)}; topics are: "
                                   f"{', '.join(sorted(self.topics_seen)) or 'none'}")

    def read_all(self) -> tuple[Transforms, list[RawEvent]]:
        """Everything at once (tests and small files; `batches` streams)."""
        parts, events = [], []
        for batch in self.batches():
            parts.append(batch.transforms)
            events.extend(batch.events)
        return Transforms.concatenate(parts), events

    def _file_batches(self, path: Path) -> Iterator[Batch]:
        """One file's batches; a corrupt file fails, or with `recover` ends where the corruption starts."""
        self._schemas, self._channels = {}, {}
        scan = McapScan(path)
        done_before = self.bytes_done
        records = scan.records()
        corrupt: CorruptLog | None = None
        try:
            for record in records:
                if isinstance(record, MessageBlock):
                    batch = self._batch(record)
                    self.bytes_done = done_before + scan.bytes_done
                    yield batch
                    if (record.chunk_start_ns is not None and self.stop_after_ns is not None
                            and record.chunk_start_ns > self.stop_after_ns):
                        break
                elif isinstance(record, Schema):
                    self._schemas[record.id] = record
                elif record.id not in self._channels:
                    self._channels[record.id] = self._channel(record)
        except CorruptLog as exc:
            corrupt = exc
        finally:
            records.close()
        while corrupt is not None:
            if not self.recover:
                raise PoseLogError(corrupt.message + " (use --recover to ground what is intact)") from None
            self.stats.truncated = corrupt.message
            corrupt, pending = None, scan.pending()  # the messages outside chunks before the corruption
            if pending is not None:
                try:
                    batch = self._batch(pending)
                except CorruptLog as exc:
                    corrupt = exc
                    continue
                self.bytes_done = done_before + scan.bytes_done
                yield batch
        self.bytes_done = done_before + scan.bytes_done

    def _channel(self, record: Channel) -> _Channel:
        """How a channel is read: by the decoder its (encoding, schema) has in the tables, or not at all."""
        topic, message_encoding = record.topic, record.message_encoding
        schema = self._schemas.get(record.schema_id) or Schema(id=record.schema_id, name="", encoding="", data=b"")
        name = schema.name
        self.topics_seen.setdefault(topic, name or "(no schema)")
        if topic not in self.topic_names:
            self.topic_names.append(topic)
        index = self.topic_names.index(topic)
        described = f"{name or 'no schema'} ({schema.encoding or 'no schema encoding'}, {message_encoding})"
        if topic == self.events_topic:
            self.topics_read.add(topic)
            parser = decoder_for(EVENT_DECODERS, message_encoding, name)
            if parser is None:
                raise PoseLogError(f"{self.path}: events topic {topic!r} has schema {described}; "
                                   "expected std_msgs/msg/String (CDR) or JSON")
            return _Channel(topic, index, event=parser)
        chosen = self.topics is None or topic in self.topics
        decoding: PoseDecoding | None = decoder_for(POSE_DECODERS, message_encoding, name)
        if decoding is None:
            if self.topics is not None and chosen:
                raise PoseLogError(f"{self.path}: topic {topic!r} has schema {described}, which is not a "
                                   f"pose schema; readable: {', '.join(POSE_SCHEMAS)} (CDR, protobuf or JSON)")
            return _Channel(topic, index)
        if not chosen:
            return _Channel(topic, index)
        self.topics_read.add(topic)
        channel = _Channel(topic, index, topic in STATIC_TOPICS, decoding)
        if decoding.child_is_topic:
            channel.pose_frame = self.frame_id(self.pose_frames.get(topic, pose_topic_frame(topic)))
        try:
            channel.decode = decoding.decoder(schema)
        except Exception as exc:  # a third-party parser on the file's text: any failure is the file's
            raise PoseLogError(f"{self.path}: topic {topic!r}: its {name} schema text cannot be parsed "
                               f"({type(exc).__name__}: {_first_line(exc)})") from None
        return channel

    def _batch(self, block: MessageBlock) -> Batch:
        """Decode a block's messages of the channels that are read."""
        self.stats.messages += len(block)
        if not len(block):
            return Batch(Transforms.empty(), [], -1)
        data, log_ns = block.data, block.log_ns
        first = int(log_ns.min())
        if self.first_log_ns is None or first < self.first_log_ns:
            self.first_log_ns = first
        buf = np.frombuffer(data, np.uint8)
        parts: list[Transforms] = []
        events: list[RawEvent] = []
        for cid in np.unique(block.channel):
            ch = self._channels.get(int(cid))
            if ch is None:
                raise CorruptLog(f"{self.path}: a message refers to channel {int(cid)}, which was never "
                                 "defined (corrupt file)")
            rows = np.flatnonzero(block.channel == cid)
            if ch.event is not None:
                for i in rows:
                    s = int(block.start[i])
                    events.append(read_event(ch.event, data[s:s + int(block.length[i])], int(log_ns[i]),
                                             self.path, ch.topic))
            elif ch.decoding is not None and ch.decoding.bulk_cdr:
                parts.extend(self._bulk(ch, buf, data, block.start[rows], block.length[rows], log_ns[rows]))
            elif ch.decoding is not None:
                parts.append(self._one_by_one(ch, data, block.start[rows], block.length[rows], log_ns[rows]))
        transforms = _sanitise(Transforms.concatenate(parts), self)
        return Batch(transforms, events, int(log_ns.max()))

    def _bulk(self, ch: _Channel, buf: np.ndarray, data: bytes, start: np.ndarray, length: np.ndarray,
              log_ns: np.ndarray) -> list[Transforms]:
        """CDR messages by layout (`symbolctl.logs.cdr`); those it cannot read, one by one."""
        assert ch.decoding is not None
        out: list[Transforms] = []
        for layout, rows, block in cdr.layout_groups(ch.decoding.schema, buf, start, length):
            if layout is None:
                out.append(self._one_by_one(ch, data, start[rows], length[rows], log_ns[rows]))
                continue
            parts = []
            m = len(rows)
            for stamp_ns, parent, child, values in cdr.layout_transforms(layout, block):
                child_id = ch.pose_frame if child is None else self.frame_id(child)
                parts.append(Transforms(
                    _stamp(stamp_ns, log_ns[rows]), np.full(m, self.frame_id(parent), np.int32),
                    np.full(m, child_id, np.int32), values[:, :3], values[:, 3:7], np.full(m, ch.static),
                    np.full(m, ch.topic_index, np.int32)))
            out.append(Transforms.concatenate(parts))
        return out

    def _one_by_one(self, ch: _Channel, data: bytes, start: np.ndarray, length: np.ndarray,
                    log_ns: np.ndarray) -> Transforms:
        """Decode message by message with the channel's decoder (the reference decoder for CDR)."""
        assert ch.decoding is not None
        rows: list[tuple[int, str, str | None, tuple[float, ...]]] = []
        logs: list[int] = []
        for s, n, t in zip(start, length, log_ns):
            raw = data[int(s):int(s) + int(n)]
            try:
                items = ch.decoding.transforms(ch.decode(raw))
            except Exception as exc:
                raise PoseLogError(f"{self.path}: cannot decode a {ch.decoding.schema} message on {ch.topic} at "
                                   f"log time {int(t)} ns: {_first_line(exc)}") from None
            for item in items:
                rows.append(item)
                logs.append(int(t))
        m = len(rows)
        if not m:
            return Transforms.empty()
        values = np.array([r[3] for r in rows], np.float64).reshape(m, 7)
        child = [ch.pose_frame if r[2] is None else self.frame_id(r[2]) for r in rows]
        return Transforms(
            _stamp(np.array([r[0] for r in rows], np.int64), np.array(logs, np.int64)),
            np.array([self.frame_id(r[1]) for r in rows], np.int32), np.array(child, np.int32),
            values[:, :3], values[:, 3:], np.full(m, ch.static), np.full(m, ch.topic_index, np.int32))


def _names(paths: Sequence[Path]) -> str:
    return ", ".join(str(p) for p in paths)


def _first_line(exc: Exception) -> str:
    """A third-party exception's message as a short single line."""
    lines = str(exc).strip().splitlines() or [type(exc).__name__]
    return one_line(lines[0], 200)


def _stamp(stamp_ns: np.ndarray, log_ns: np.ndarray) -> np.ndarray:
    return np.where(stamp_ns == 0, log_ns, stamp_ns)


def _sanitise(tr: Transforms, reader: PoseLogReader) -> Transforms:
    """Normalise quaternions (counting those off unit length); zero/NaN ones are errors or dropped."""
    if not len(tr):
        return tr
    norm = quaternion_norms(tr.rotation)
    bad = ~(norm > 1e-9) | ~np.isfinite(norm) | ~np.all(np.isfinite(tr.translation), axis=1)
    if bad.any():
        if not reader.skip_bad:
            i = int(np.flatnonzero(bad)[0])
            q = tr.rotation[i]
            what = ("non-finite translation" if np.isfinite(norm[i]) and norm[i] > 1e-9 else
                    f"{'NaN' if np.isnan(q).any() else 'infinite' if np.isinf(q).any() else 'zero'} quaternion "
                    f"{q.tolist()}")
            raise GroundingError(
                f"{reader.path}: {what} on {reader.topic_names[tr.topic[i]]} for {reader.frames[tr.parent[i]]!r} → "
                f"{reader.frames[tr.child[i]]!r} at t={int(tr.stamp_ns[i])} ns "
                "(use --skip-bad to drop such transforms)")
        reader.stats.skipped += int(bad.sum())
        keep = ~bad
        tr, norm = tr.select(keep), norm[keep]
    off = np.abs(norm - 1.0) > NORM_TOLERANCE
    reader.stats.renormalised += int(off.sum())
    tr.rotation = tr.rotation / norm[:, None]
    return tr
