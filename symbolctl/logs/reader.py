"""Reading pose logs (MCAP): transforms and demonstration events, streamed chunk by chunk.

What is read:
- ROS 2 (`ros2msg` schemas, CDR): `tf2_msgs/msg/TFMessage` (on `/tf`, and `/tf_static`, whose
  transforms are static), `geometry_msgs/msg/TransformStamped`, `geometry_msgs/msg/PoseStamped`.
- Foxglove, in protobuf or JSON encoding: `foxglove.FrameTransform`, `foxglove.FrameTransforms`,
  `foxglove.PoseInFrame`.
- Events on the events topic (default `/demo/events`): `std_msgs/msg/String` (CDR) or JSON, whose
  text is `start <skill-name>`, `stop`, `waypoint`, `grasp` or `release` (an optional argument after
  the kind is kept). JSON may be `{"data": "<text>"}`, `{"event": kind, "argument": arg}` or a bare
  string. An event's time is its message's log time.

Rules:
- A transform's time is its own header stamp; a stamp of exactly zero falls back to the message's
  log time.
- A pose message (PoseStamped, PoseInFrame) is a transform from its `frame_id` (parent) to a child
  frame named after the topic: the last topic segment that is not `pose`
  (`/vision/workpiece/pose` → `workpiece`, `/door_marker` → `door_marker`), unless `pose_frames`
  maps the topic to a frame name.
- The file is always read by a linear scan (record after record), so an MCAP without index or
  summary (a crashed recorder) reads the same as a finished one; a file that ends early, or a
  record whose length runs past the end of the file or of its chunk, is an error naming the byte
  offset, or, with `recover=True`, everything before it is used.
- A pose topic's ROS 2 schema text must parse (mcap-ros2-support's parser): else an error names
  the topic and schema, as for any topic that is read but cannot be.
- Quaternions are normalised; those off unit length by more than `NORM_TOLERANCE` are counted. A
  zero or non-finite quaternion (or translation) is an error naming topic, frame and time, or
  with `skip_bad=True` the transform is dropped and counted.

Speed: CDR messages are not decoded one by one. The messages of a chunk are grouped by channel and
length; one message per group is parsed to find its layout (where the stamps, frame strings and
doubles sit), every message whose layout-defining bytes (sequence counts, string lengths and
string bytes) equal the parsed one's has the same layout, and its stamps and doubles are then
read for the whole group at once with numpy. Anything else (big-endian CDR, other layouts) goes
through mcap-ros2-support's decoder, which is also the reference the tests compare against.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import struct
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from symbolctl.errors import GroundingError, PoseLogError
from symbolctl.geometry.so3 import quaternion_norms

MAGIC = b"\x89MCAP0\r\n"
NORM_TOLERANCE = 1e-6
EVENT_KINDS = ("start", "stop", "waypoint", "grasp", "release")
STATIC_TOPICS = ("/tf_static",)

_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_DATA_END = 2, 3, 4, 5, 6, 15
_RECORD = struct.Struct("<BQ")
_MESSAGE_HEADER = 22  # channel u16, sequence u32, log_time u64, publish_time u64
_CDR_LE = b"\x00\x01"

ROS_TF = "tf2_msgs/msg/TFMessage"
ROS_TRANSFORM = "geometry_msgs/msg/TransformStamped"
ROS_POSE = "geometry_msgs/msg/PoseStamped"
ROS_STRING = "std_msgs/msg/String"
FOX_TRANSFORM = "foxglove.FrameTransform"
FOX_TRANSFORMS = "foxglove.FrameTransforms"
FOX_POSE = "foxglove.PoseInFrame"
POSE_SCHEMAS = (ROS_TF, ROS_TRANSFORM, ROS_POSE, FOX_TRANSFORM, FOX_TRANSFORMS, FOX_POSE)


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


@dataclass(frozen=True)
class RawEvent:
    """A demonstration event as logged: log time, kind, optional argument, topic."""

    t_ns: int
    kind: str
    argument: str | None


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
    topic: str
    kind: str | None  # a POSE_SCHEMAS name, "event-cdr", "event-json", or None (not read)
    topic_index: int
    static: bool
    pose_frame: int = -1
    decode: Callable[[bytes], Any] | None = None


def pose_topic_frame(topic: str) -> str:
    """The child frame a pose topic stands for: its last segment that is not `pose`."""
    parts = [p for p in topic.split("/") if p]
    while len(parts) > 1 and parts[-1] == "pose":
        parts.pop()
    return parts[-1] if parts else topic


def _schema_key(name: str) -> str:
    # ROS 2 bags name types "pkg/msg/Type"; some tools drop the "msg" part.
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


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

    def frame_id(self, name: str) -> int:
        """The index of a frame name, adding it to the table."""
        index = self._frame_index.get(name)
        if index is None:
            index = self._frame_index[name] = len(self.frames)
            self.frames.append(name)
        return index

    def batches(self) -> Iterator[Batch]:
        """Yield one `Batch` per chunk of every file; check the chosen topics at the end."""
        for path in self.paths:
            self.path = path
            yield from _FileScan(self, path).batches()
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


def _names(paths: Sequence[Path]) -> str:
    return ", ".join(str(p) for p in paths)


class _Truncated(Exception):
    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class _FileScan:
    """A linear scan of one MCAP file."""

    def __init__(self, reader: PoseLogReader, path: Path) -> None:
        self.r = reader
        self.path = path
        self.schemas: dict[int, tuple[str, str, bytes]] = {}
        self.channels: dict[int, _Channel] = {}
        self.loose = bytearray()  # Message records outside chunks, batched like a chunk

    def batches(self) -> Iterator[Batch]:
        try:
            f = open(self.path, "rb")
        except FileNotFoundError:
            raise PoseLogError(f"{self.path}: no such file") from None
        except OSError as exc:
            raise PoseLogError(f"{self.path}: cannot read: {exc}") from None
        with f:
            size = os.fstat(f.fileno()).st_size
            magic = f.read(len(MAGIC))
            if magic != MAGIC:
                raise PoseLogError(f"{self.path}: not an MCAP file (it does not start with the MCAP magic bytes)")
            offset = len(MAGIC)
            try:
                while True:
                    head = f.read(9)
                    if not head:
                        raise _Truncated(f"{self.path}: truncated at byte {offset}: the file ends without a "
                                         "footer (the recorder did not finish)")
                    if len(head) < 9:
                        raise _Truncated(f"{self.path}: truncated at byte {offset + len(head)}: a record "
                                         f"header starting at byte {offset} is cut off")
                    opcode, length = _RECORD.unpack(head)
                    left = size - offset - 9
                    if length > left:  # checked before reading: garbage after the magic claims exabytes
                        raise _Truncated(f"{self.path}: truncated at byte {size}: the "
                                         f"{_OPCODE_NAMES.get(opcode, f'opcode {opcode:#x}')} record starting "
                                         f"at byte {offset} needs {length} bytes, {max(left, 0)} are left")
                    body = f.read(length)
                    if opcode == _OP_CHUNK:
                        if self.loose:
                            yield self._flush_loose()
                        batch = self._chunk(body, offset)
                        self.r.bytes_done += 9 + length
                        if batch is not None:
                            yield batch
                        if self.r.stop_after_ns is not None and _chunk_start(body) > self.r.stop_after_ns:
                            break
                    else:
                        self.r.bytes_done += 9 + length
                        if opcode == _OP_MESSAGE:
                            self.loose += head + body
                            if len(self.loose) > 1 << 20:
                                yield self._flush_loose()
                        elif opcode == _OP_SCHEMA or opcode == _OP_CHANNEL:
                            self._definition(opcode, body, 0, f"{self.path}: the record at byte {offset}")
                        elif opcode in (_OP_FOOTER, _OP_DATA_END):
                            break
                    offset += 9 + length
            except _Truncated as exc:
                if not self.r.recover:
                    raise PoseLogError(exc.message + " (use --recover to ground what is intact)") from None
                self.r.stats.truncated = exc.message
        if self.loose:
            yield self._flush_loose()

    def _flush_loose(self) -> Batch:
        data = bytes(self.loose)
        self.loose.clear()
        return self._records(data, f"{self.path}: the messages outside chunks")

    def _chunk(self, body: bytes, offset: int) -> Batch | None:
        try:
            start, end, size, crc, clen = struct.unpack_from("<QQQII", body, 0)
            compression = body[32:32 + clen].decode()
            (rlen,) = struct.unpack_from("<Q", body, 32 + clen)
        except (struct.error, UnicodeDecodeError):
            raise _Truncated(f"{self.path}: the chunk at byte {offset} has a corrupt header") from None
        if 40 + clen + rlen > len(body):
            raise _Truncated(f"{self.path}: the chunk at byte {offset} is corrupt (its records run past its end)")
        records = body[40 + clen:40 + clen + rlen]
        where = f"{self.path}: the chunk at byte {offset} (log times {start}..{end} ns)"
        try:
            if compression == "zstd":
                import zstandard
                data = zstandard.ZstdDecompressor().decompress(records, max_output_size=size)
            elif compression == "lz4":
                import lz4.frame
                data = lz4.frame.decompress(records)
            elif compression == "":
                data = records
            else:
                raise PoseLogError(f"{where} uses unsupported compression {compression!r}")
        except PoseLogError:
            raise
        except Exception as exc:
            raise _Truncated(f"{where} cannot be decompressed ({exc})") from None
        if len(data) != size or (crc and zlib.crc32(data) != crc):
            raise _Truncated(f"{where} is corrupt (size or CRC mismatch)")
        return self._records(data, where)

    def _definition(self, opcode: int, data: bytes, pos: int, where: str) -> None:
        try:
            if opcode == _OP_SCHEMA:
                (sid,) = struct.unpack_from("<H", data, pos)
                name, pos = _string(data, pos + 2)
                encoding, pos = _string(data, pos)
                (n,) = struct.unpack_from("<I", data, pos)
                self.schemas[sid] = (name, encoding, bytes(data[pos + 4:pos + 4 + n]))
                return
            cid, sid = struct.unpack_from("<HH", data, pos)
            topic, pos = _string(data, pos + 4)
            encoding, pos = _string(data, pos)
        except (struct.error, UnicodeDecodeError):
            raise _Truncated(f"{where}: a {_OPCODE_NAMES[opcode]} record is corrupt") from None
        if cid not in self.channels:
            self.channels[cid] = self._channel(topic, encoding, sid)

    def _channel(self, topic: str, message_encoding: str, schema_id: int) -> _Channel:
        r = self.r
        name, schema_encoding, schema_data = self.schemas.get(schema_id, ("", "", b""))
        key = _schema_key(name)
        r.topics_seen.setdefault(topic, name or "(no schema)")
        if topic not in r.topic_names:
            r.topic_names.append(topic)
        index = r.topic_names.index(topic)
        described = f"{name or 'no schema'} ({schema_encoding or 'no schema encoding'}, {message_encoding})"
        if topic == r.events_topic:
            r.topics_read.add(topic)
            if message_encoding == "cdr" and key == ROS_STRING:
                return _Channel(topic, "event-cdr", index, False)
            if message_encoding == "json":
                return _Channel(topic, "event-json", index, False)
            raise PoseLogError(f"{self.path}: events topic {topic!r} has schema {described}; "
                               "expected std_msgs/msg/String (CDR) or JSON")
        chosen = r.topics is None or topic in r.topics
        kind = None
        if message_encoding == "cdr" and key in (ROS_TF, ROS_TRANSFORM, ROS_POSE):
            kind = key
        elif message_encoding in ("protobuf", "json") and name in (FOX_TRANSFORM, FOX_TRANSFORMS, FOX_POSE):
            kind = name
        if kind is None:
            if r.topics is not None and chosen:
                raise PoseLogError(f"{self.path}: topic {topic!r} has schema {described}, which is not a "
                                   f"pose schema; readable: {', '.join(POSE_SCHEMAS)} (CDR, protobuf or JSON)")
            return _Channel(topic, None, index, False)
        if not chosen:
            return _Channel(topic, None, index, False)
        r.topics_read.add(topic)
        channel = _Channel(topic, kind, index, topic in STATIC_TOPICS)
        if kind in (ROS_POSE, FOX_POSE):
            channel.pose_frame = r.frame_id(r.pose_frames.get(topic, pose_topic_frame(topic)))
        if message_encoding == "cdr":
            from mcap.records import Schema
            from mcap_ros2.decoder import DecoderFactory
            schema = Schema(id=schema_id, name=name, encoding=schema_encoding, data=schema_data)
            try:
                with contextlib.redirect_stderr(io.StringIO()):  # its parser prints its errors as well
                    channel.decode = DecoderFactory().decoder_for("cdr", schema)
            except Exception as exc:  # a third-party parser on the file's text: any failure is the file's
                raise PoseLogError(f"{self.path}: topic {topic!r}: its {name} schema text cannot be parsed "
                                   f"({type(exc).__name__}: {_first_line(exc)})") from None
        elif message_encoding == "protobuf":
            channel.decode = _protobuf_decoder(name)
        else:
            channel.decode = json.loads
        return channel

    def _records(self, data: bytes, where: str) -> Batch:
        """Walk the records of a chunk; decode the messages of the channels that are read."""
        unpack = _RECORD.unpack_from
        n = len(data)
        pos = 0
        offsets: list[int] = []
        lengths: list[int] = []
        append_offset, append_length = offsets.append, lengths.append
        while pos + 9 <= n:
            opcode, length = unpack(data, pos)
            if pos + 9 + length > n:
                break
            if opcode == _OP_MESSAGE:
                if length < _MESSAGE_HEADER:
                    raise _Truncated(f"{where} is corrupt: a message record of {length} bytes is shorter than "
                                     "a message header")
                append_offset(pos + 9)
                append_length(length)
            elif opcode == _OP_SCHEMA or opcode == _OP_CHANNEL:
                self._definition(opcode, data, pos + 9, where)
            pos += 9 + length
        if pos != n:
            raise _Truncated(f"{where} is corrupt: its last record runs past its end")
        self.r.stats.messages += len(offsets)
        if not offsets:
            return Batch(Transforms.empty(), [], -1)
        buf = np.frombuffer(data, np.uint8)
        off = np.asarray(offsets, np.int64)
        length = np.asarray(lengths, np.int64) - _MESSAGE_HEADER
        channel = _gather(buf, off, 0, 2).view("<u2")[:, 0]
        log_ns = _gather(buf, off, 6, 8).view("<u8")[:, 0].astype(np.int64)
        first = int(log_ns.min())
        if self.r.first_log_ns is None or first < self.r.first_log_ns:
            self.r.first_log_ns = first
        parts: list[Transforms] = []
        events: list[RawEvent] = []
        for cid in np.unique(channel):
            ch = self.channels.get(int(cid))
            if ch is None:
                raise _Truncated(f"{self.path}: a message refers to channel {int(cid)}, which was never "
                                 "defined (corrupt file)")
            if ch.kind is None:
                continue
            rows = np.flatnonzero(channel == cid)
            start = off[rows] + _MESSAGE_HEADER
            if ch.kind in ("event-cdr", "event-json"):
                for i, s in zip(rows, start):
                    events.extend(self._event(ch, data[s:s + length[i]], int(log_ns[i])))
            elif ch.kind in (ROS_TF, ROS_TRANSFORM, ROS_POSE):
                parts.extend(self._cdr(ch, buf, data, start, length[rows], log_ns[rows]))
            else:
                parts.append(self._generic(ch, data, start, length[rows], log_ns[rows]))
        transforms = _sanitise(Transforms.concatenate(parts), self.r, self.path)
        return Batch(transforms, events, int(log_ns.max()))

    def _cdr(self, ch: _Channel, buf: np.ndarray, data: bytes, start: np.ndarray, length: np.ndarray,
             log_ns: np.ndarray) -> list[Transforms]:
        out: list[Transforms] = []
        for size in np.unique(length):
            rows = np.flatnonzero(length == size)
            block = _gather(buf, start[rows], 0, int(size))
            todo = np.arange(len(rows))
            while len(todo):
                first = block[todo[0]].tobytes()
                layout = _cdr_layout(ch.kind, first) if first[:2] == _CDR_LE else None
                if layout is None:
                    s = int(start[rows[todo[0]]])
                    out.append(self._generic(ch, data, np.array([s]), np.array([size]),
                                             log_ns[rows[todo[:1]]]))
                    todo = todo[1:]
                    continue
                fixed = block[np.ix_(todo, layout.fixed)]
                same = np.all(fixed == fixed[0], axis=1)
                match = todo[same]
                out.append(self._from_layout(ch, layout, block[match], log_ns[rows[match]]))
                todo = todo[~same]
        return out

    def _from_layout(self, ch: _Channel, layout: _Layout, block: np.ndarray, log_ns: np.ndarray) -> Transforms:
        parts = []
        m = len(block)
        for stamp_at, parent, child, values_at in layout.items:
            sec = np.ascontiguousarray(block[:, stamp_at:stamp_at + 4]).view("<i4")[:, 0].astype(np.int64)
            nsec = np.ascontiguousarray(block[:, stamp_at + 4:stamp_at + 8]).view("<u4")[:, 0].astype(np.int64)
            values = np.ascontiguousarray(block[:, values_at:values_at + 56]).view("<f8")
            child_id = ch.pose_frame if child is None else self.r.frame_id(child)
            parts.append(Transforms(
                _stamp(sec * 1_000_000_000 + nsec, log_ns), np.full(m, self.r.frame_id(parent), np.int32),
                np.full(m, child_id, np.int32), values[:, :3], values[:, 3:7], np.full(m, ch.static),
                np.full(m, ch.topic_index, np.int32)))
        return Transforms.concatenate(parts)

    def _generic(self, ch: _Channel, data: bytes, start: np.ndarray, length: np.ndarray,
                 log_ns: np.ndarray) -> Transforms:
        """Decode message by message with the reference decoders (CDR) or protobuf/JSON."""
        rows: list[tuple[int, str, str | None, tuple[float, ...]]] = []
        logs: list[int] = []
        for s, n, t in zip(start, length, log_ns):
            raw = data[int(s):int(s) + int(n)]
            try:
                message = ch.decode(raw)  # type: ignore[misc]
                items = _message_transforms(ch.kind, message)
            except Exception as exc:
                raise PoseLogError(f"{self.path}: cannot decode a {ch.kind} message on {ch.topic} at "
                                   f"log time {int(t)} ns: {_first_line(exc)}") from None
            for item in items:
                rows.append(item)
                logs.append(int(t))
        m = len(rows)
        if not m:
            return Transforms.empty()
        values = np.array([r[3] for r in rows], np.float64).reshape(m, 7)
        child = [ch.pose_frame if r[2] is None else self.r.frame_id(r[2]) for r in rows]
        return Transforms(
            _stamp(np.array([r[0] for r in rows], np.int64), np.array(logs, np.int64)),
            np.array([self.r.frame_id(r[1]) for r in rows], np.int32), np.array(child, np.int32),
            values[:, :3], values[:, 3:], np.full(m, ch.static), np.full(m, ch.topic_index, np.int32))

    def _event(self, ch: _Channel, raw: bytes, log_ns: int) -> list[RawEvent]:
        try:
            if ch.kind == "event-cdr":
                (n,) = struct.unpack_from("<I", raw, 4)
                text = raw[8:8 + n - 1].decode()
                kind, argument = _split_event(text)
            else:
                message = json.loads(raw)
                if isinstance(message, str):
                    kind, argument = _split_event(message)
                elif isinstance(message, dict) and isinstance(message.get("data"), str):
                    kind, argument = _split_event(message["data"])
                elif isinstance(message, dict) and isinstance(message.get("event"), str):
                    kind, argument = message["event"].strip(), message.get("argument")
                else:
                    raise ValueError("expected a string, {\"data\": text} or {\"event\": kind}")
        except (ValueError, struct.error, UnicodeDecodeError) as exc:
            raise PoseLogError(f"{self.path}: unreadable event on {ch.topic} at t={log_ns} ns: {exc}") from None
        if kind not in EVENT_KINDS:
            raise PoseLogError(f"{self.path}: unknown event {kind!r} on {ch.topic} at t={log_ns} ns; "
                               f"events are: {', '.join(EVENT_KINDS)}")
        if kind == "start" and not argument:
            raise PoseLogError(f"{self.path}: event 'start' on {ch.topic} at t={log_ns} ns has no skill name")
        return [RawEvent(log_ns, kind, argument or None)]


_OPCODE_NAMES = {1: "Header", 2: "Footer", 3: "Schema", 4: "Channel", 5: "Message", 6: "Chunk",
                 7: "MessageIndex", 8: "ChunkIndex", 9: "Attachment", 10: "AttachmentIndex",
                 11: "Statistics", 12: "Metadata", 13: "MetadataIndex", 14: "SummaryOffset", 15: "DataEnd"}


def _first_line(exc: Exception) -> str:
    """A third-party exception's message as a short single line."""
    lines = str(exc).strip().splitlines() or [type(exc).__name__]
    return lines[0][:200]


def _chunk_start(body: bytes) -> int:
    return struct.unpack_from("<Q", body, 0)[0]


def _string(data: bytes, pos: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", data, pos)
    return bytes(data[pos + 4:pos + 4 + n]).decode(), pos + 4 + n


def _gather(buf: np.ndarray, starts: np.ndarray, skip: int, width: int) -> np.ndarray:
    """Rows of `width` bytes at `starts + skip`, as an (M, width) uint8 array."""
    return buf[(starts + skip)[:, None] + np.arange(width)]


def _stamp(stamp_ns: np.ndarray, log_ns: np.ndarray) -> np.ndarray:
    return np.where(stamp_ns == 0, log_ns, stamp_ns)


def _split_event(text: str) -> tuple[str, str | None]:
    parts = text.strip().split(None, 1)
    if not parts:
        raise ValueError("empty event text")
    return parts[0], (parts[1].strip() if len(parts) > 1 else None)


@dataclass
class _Layout:
    """Where one CDR message's transforms sit: (stamp offset, parent, child, 7 doubles offset) each."""

    items: list[tuple[int, str, str | None, int]] = field(default_factory=list)
    fixed: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


def _cdr_layout(kind: str | None, msg: bytes) -> _Layout | None:
    """Parse one little-endian CDR message of a known pose type into its layout (None if it does not fit).

    CDR (XCDR1): a 4-byte encapsulation header, then fields aligned to their size relative to the
    end of that header; a string is a uint32 length (with the NUL), its bytes and the NUL.
    """
    fixed: list[range] = [range(0, 2)]
    layout = _Layout()
    n = len(msg)

    def align(pos: int, k: int) -> int:
        return 4 + (pos - 4 + k - 1) // k * k

    def string(pos: int) -> tuple[str, int]:
        pos = align(pos, 4)
        (length,) = struct.unpack_from("<I", msg, pos)
        end = pos + 4 + length
        if length < 1 or end > n or msg[end - 1] != 0:
            raise ValueError("bad string")
        fixed.append(range(pos, end))
        return msg[pos + 4:end - 1].decode(), end

    def stamped(pos: int, has_child: bool) -> int:
        pos = align(pos, 4)
        stamp_at = pos
        parent, pos = string(pos + 8)
        child = None
        if has_child:
            child, pos = string(pos)
        pos = align(pos, 8)
        if pos + 56 > n:
            raise ValueError("short")
        layout.items.append((stamp_at, parent, child, pos))
        return pos + 56

    try:
        if kind == ROS_TF:
            (count,) = struct.unpack_from("<I", msg, 4)
            fixed.append(range(4, 8))
            if count > n // 60:
                return None
            pos = 8
            for _ in range(count):
                pos = stamped(pos, True)
        else:
            pos = stamped(4, kind == ROS_TRANSFORM)
    except (ValueError, struct.error, UnicodeDecodeError):
        return None
    if n - pos > 7:  # more than alignment padding left: not the layout we know
        return None
    layout.fixed = np.concatenate([np.arange(r.start, r.stop) for r in fixed])
    return layout


def _protobuf_decoder(name: str) -> Callable[[bytes], Any]:
    from foxglove_schemas_protobuf import FrameTransform_pb2, FrameTransforms_pb2, PoseInFrame_pb2
    cls = {FOX_TRANSFORM: FrameTransform_pb2.FrameTransform, FOX_TRANSFORMS: FrameTransforms_pb2.FrameTransforms,
           FOX_POSE: PoseInFrame_pb2.PoseInFrame}[name]
    return cls.FromString


def _get(message: Any, name: str) -> Any:
    return message[name] if isinstance(message, dict) else getattr(message, name)


def _vec(message: Any, name: str, keys: str) -> tuple[float, ...]:
    value = _get(message, name)
    return tuple(float(_get(value, k)) for k in keys)


def _time_ns(stamp: Any) -> int:
    if isinstance(stamp, dict):
        return int(stamp.get("sec", 0)) * 1_000_000_000 + int(stamp.get("nsec", 0))
    if hasattr(stamp, "seconds"):  # google.protobuf.Timestamp
        return int(stamp.seconds) * 1_000_000_000 + int(stamp.nanos)
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)  # builtin_interfaces/Time


def _message_transforms(kind: str | None, m: Any) -> list[tuple[int, str, str | None, tuple[float, ...]]]:
    """(stamp, parent, child or None for the topic's frame, 7 values) of a decoded message."""
    if kind == ROS_TF:
        return [item for t in m.transforms for item in _message_transforms(ROS_TRANSFORM, t)]
    if kind == ROS_TRANSFORM:
        tr = m.transform
        return [(_time_ns(m.header.stamp), m.header.frame_id, m.child_frame_id,
                 _vec(tr, "translation", "xyz") + _vec(tr, "rotation", "xyzw"))]
    if kind == ROS_POSE:
        return [(_time_ns(m.header.stamp), m.header.frame_id, None,
                 _vec(m.pose, "position", "xyz") + _vec(m.pose, "orientation", "xyzw"))]
    if kind == FOX_TRANSFORMS:
        return [item for t in _get(m, "transforms") for item in _message_transforms(FOX_TRANSFORM, t)]
    if kind == FOX_TRANSFORM:
        return [(_time_ns(_get(m, "timestamp")), _get(m, "parent_frame_id"), _get(m, "child_frame_id"),
                 _vec(m, "translation", "xyz") + _vec(m, "rotation", "xyzw"))]
    if kind == FOX_POSE:
        pose = _get(m, "pose")
        return [(_time_ns(_get(m, "timestamp")), _get(m, "frame_id"), None,
                 _vec(pose, "position", "xyz") + _vec(pose, "orientation", "xyzw"))]
    raise ValueError(f"not a pose type: {kind}")


def _sanitise(tr: Transforms, reader: PoseLogReader, path: Path) -> Transforms:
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
                f"{path}: {what} on {reader.topic_names[tr.topic[i]]} for {reader.frames[tr.parent[i]]!r} → "
                f"{reader.frames[tr.child[i]]!r} at t={int(tr.stamp_ns[i])} ns "
                "(use --skip-bad to drop such transforms)")
        reader.stats.skipped += int(bad.sum())
        keep = ~bad
        tr, norm = tr.select(keep), norm[keep]
    off = np.abs(norm - 1.0) > NORM_TOLERANCE
    reader.stats.renormalised += int(off.sum())
    tr.rotation = tr.rotation / norm[:, None]
    return tr
