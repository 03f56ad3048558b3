"""Reading pose logs (MCAP, ROS 1 bags, ROS 2 bags): transforms and demonstration events, streamed chunk by chunk.

`PoseLogReader` ties the pieces together: `symbolctl.logs.sources` says what each input is and which
scan reads it (`symbolctl.logs.mcap_scan` the MCAP container, `ros1_bag` and `rosbag2` the bags, into
the same records: `symbolctl.logs.scanning`),
`symbolctl.logs.decoders` chooses each channel's decoder from its (encoding, schema) (what is read
is listed there), `symbolctl.logs.cdr` reads ROS 2 messages in bulk, `symbolctl.logs.events` reads
the events (on the events topic, default `/demo/events`).

Rules:
- The clock: a transform's time is its own header stamp, else its log time moved onto the stamps'
  clock (`symbolctl.logs.clock`).
- Topics whose schema is not read (an unknown schema, a pose schema in an encoding not read, a
  JSON channel without pose fields, joint states without a URDF) are skipped and listed in
  `skipped` with the reason; with `topics` naming one, it is an error.
- Joint states (`sensor_msgs/msg/JointState`) become the transforms robot_state_publisher would
  publish once a URDF is known (`symbolctl.logs.joint_states` says where it may come from).
- A pose message (PoseStamped, PoseInFrame) is a transform from its `frame_id` (parent) to a child
  frame named after the topic: the last topic segment that is not `pose`
  (`/vision/workpiece/pose` → `workpiece`, `/door_marker` → `door_marker`), unless `pose_frames`
  maps the topic to a frame name.
- A file that ends early, or a record whose length runs past the end of the file or of its chunk,
  is an error naming the byte offset, or, with `recover=True`, everything before it is used.
- A pose topic's ROS 2 schema text must parse (mcap-ros2-support's parser): else an error names
  the topic and schema, as for any topic that is read but cannot be.
- Quaternions are normalised, and a zero or non-finite quaternion (or translation) is an error, or
  with `skip_bad=True` the transform is dropped and counted (`symbolctl.logs.transforms`).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Metadata, Schema

from symbolctl.errors import PoseLogError
from symbolctl.formats.config import tf2_frame_id
from symbolctl.logs import cdr, sources
from symbolctl.logs.clock import LogClock
from symbolctl.logs.decoders import (
    EVENT_DECODERS,
    JOINT_STATE_DECODERS,
    JSON_BY_FIELDS,
    POSE_DECODERS,
    POSE_SCHEMAS,
    TEXT_DECODERS,
    NotAPose,
    PoseDecoding,
    TextDecoder,
    decoder_for,
    first_line,
    schema_key,
)
from symbolctl.logs.events import EventParser, RawEvent, read_event
from symbolctl.logs.joint_states import NO_URDF, JointChannel, JointStates, is_description_topic
from symbolctl.logs.scanning import CorruptLog, MessageBlock, size_of
from symbolctl.logs.transforms import Names, ReadStats, Transforms, checked

STATIC_TOPICS = ("/tf_static",)
# A topic that may hold poses, named in the error when an entity never appears.
_POSE_LOOKING = re.compile(r"(^|/)tf(_static)?$|pose|transform|tf2|tfmessage|odom|joint_state", re.IGNORECASE)


@dataclass
class Batch:
    """What one chunk (or a run of unchunked messages) contributed."""

    transforms: Transforms
    events: list[RawEvent]
    max_log_ns: int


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
    joints: JointChannel | None = None  # a joint state channel's (`JointStates`)
    description: TextDecoder | None = None
    read_any: bool = False  # a message of it was read (a JSON channel by fields is then a pose channel)


def pose_topic_frame(topic: str) -> str:
    """The child frame a pose topic stands for: its last segment that is not `pose`."""
    parts = [p for p in topic.split("/") if p]
    while len(parts) > 1 and parts[-1] == "pose":
        parts.pop()
    return parts[-1] if parts else topic


class PoseLogReader:
    """Streams the transforms and events of one or more pose logs, in file order.

    Args:
        paths: MCAP files, ROS 1 bags, ROS 2 bag directories or `.db3` files, read one after the other (e.g. the
            splits of one recording).
        topics: pose topics to read; None reads every topic with a pose schema.
        events_topic: the demonstration events topic (read if present).
        recover: on a truncated or corrupt file, keep what came before instead of failing.
        skip_bad: drop transforms with zero or non-finite quaternions instead of failing.
        pose_frames: child frame per pose topic, overriding `pose_topic_frame`.
        stop_after_ns: stop reading after a chunk whose messages all have later log times.
        urdf: the robot's URDF file, for joint states (else the one the log holds, if any).
    """

    def __init__(self, paths: Sequence[str | os.PathLike[str]], *, topics: Sequence[str] | None = None,
                 events_topic: str | None = "/demo/events", recover: bool = False, skip_bad: bool = False,
                 pose_frames: Mapping[str, str] | None = None, stop_after_ns: int | None = None,
                 urdf: str | os.PathLike[str] | None = None) -> None:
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
        self.bytes_total = sum(size_of(p) for p in self.paths)
        self.bytes_done = 0
        self.path: Path | None = None  # the file being read
        self._schemas: dict[int, Any] = {}  # of the file being read
        self._channels: dict[int, _Channel] = {}
        self.skipped: dict[str, str] = {}  # topic → why it is not read
        self.clock = LogClock()
        self.joints = JointStates(self.frame_id, self.clock, None if urdf is None else Path(urdf))
        self._kind = "mcap"  # of the file being read (`sources.Source.kind`)

    def skipped_pose_topics(self) -> str:
        """The topics that look like poses and were not read, each with why (for errors), or ''."""
        looking = [f"{t} ({why})" for t, why in sorted(self.skipped.items())
                   if _POSE_LOOKING.search(t) or _POSE_LOOKING.search(self.topics_seen.get(t, ""))]
        return "; ".join(looking)

    def frame_id(self, name: str) -> int:
        """The index of a frame name, adding it to the table; `/a` and `a` are one frame (`tf2_frame_id`)."""
        index = self._frame_index.get(name)
        if index is None:
            stripped = tf2_frame_id(name)
            index = self._frame_index.get(stripped)
            if index is None:
                index = self._frame_index[stripped] = len(self.frames)
                self.frames.append(stripped)
            self._frame_index[name] = index
        return index

    def frame_index(self, name: str) -> int | None:
        """The index of a frame name seen so far (in a transform), or None."""
        return self._frame_index.get(tf2_frame_id(name))

    def batches(self) -> Iterator[Batch]:
        """Yield one `Batch` per chunk of every file; check the chosen topics at the end."""
        for path in self.paths:
            for source in sources.sources(path):  # a ROS 2 bag directory: its files, in time order
                self.path = source.path
                yield from self._file_batches(source)
        late = self.joints.late()
        if late is not None:
            yield Batch(self._checked(Transforms.concatenate(late)), [], -1)
        for topic in self.joints.unread_topics():
            self.topics_read.discard(topic)
            self.skipped[topic] = NO_URDF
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

    def _file_batches(self, source: sources.Source) -> Iterator[Batch]:
        """One file's batches; a corrupt file fails, or with `recover` ends where the corruption starts."""
        self._schemas, self._channels = {}, {}
        path = source.path
        self._kind = source.kind
        if source.custom_data:  # a ROS 2 bag's metadata.yaml custom_data: read as an MCAP metadata record
            where = f"{(path if path.is_dir() else path.parent) / sources.METADATA}: custom_data"
            self.joints.description_record(Metadata(name="custom_data", metadata=dict(source.custom_data)), where)
        scan = sources.scan(source)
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
                elif isinstance(record, Channel):
                    if record.id not in self._channels:
                        self._channels[record.id] = self._channel(record)
                else:
                    self.joints.description_record(record, f"{path}: {type(record).__name__.lower()} {record.name!r}")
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
                                   "expected std_msgs/msg/String (CDR or ROS 1) or JSON")
            return _Channel(topic, index, event=parser)
        text = decoder_for(TEXT_DECODERS, message_encoding, name)
        if is_description_topic(topic) and text is not None:
            return _Channel(topic, index, description=text)
        chosen = self.topics is None or topic in self.topics
        joints = JOINT_STATE_DECODERS.get((message_encoding, schema_key(name)))
        decoding: PoseDecoding | None = decoder_for(POSE_DECODERS, message_encoding, name)
        if decoding is None and joints is None and message_encoding == "json":
            decoding = JSON_BY_FIELDS
        if decoding is None and joints is None:
            why = (f"{name} in {message_encoding!r} encoding, which is not read"
                   if schema_key(name) in POSE_SCHEMAS else "not a pose schema")
            if self.topics is not None and chosen:
                raise _not_a_pose_topic(self.path, topic, described, why)
            self.skipped.setdefault(topic, f"{described}: {why}")
            return _Channel(topic, index)
        if not chosen:
            self.skipped.setdefault(topic, "not in --topics")
            return _Channel(topic, index)
        if joints is not None:
            return self._joint_channel(topic, index, joints, schema, message_encoding)
        self.topics_read.add(topic)
        channel = _Channel(topic, index, topic in STATIC_TOPICS, decoding)
        if decoding.child_is_topic:
            self._pose_frame(channel)
        channel.decode = self._message_decoder(decoding.decoder, schema, topic)
        return channel

    def _message_decoder(self, factory: Any, schema: Schema, topic: str) -> Any:
        try:
            return factory(schema)
        except Exception as exc:  # a third-party parser on the file's text: any failure is the file's
            raise PoseLogError(f"{self.path}: topic {topic!r}: its {schema.name} schema text cannot be parsed "
                               f"({type(exc).__name__}: {first_line(exc)})") from None

    def _joint_channel(self, topic: str, index: int, factory: Any, schema: Schema, message_encoding: str) -> _Channel:
        """A joint states channel: read, and turned into transforms once a URDF is known."""
        self.topics_read.add(topic)
        read = self.joints.add_channel(topic, index, message_encoding, self.path if self._kind == "mcap" else None,
                                       lambda: self._message_decoder(factory, schema, topic))
        return _Channel(topic, index, joints=read)


    def _batch(self, block: MessageBlock) -> Batch:
        """Decode a block's messages of the channels that are read."""
        self.stats.messages += len(block)
        if not len(block):
            return Batch(Transforms.empty(), [], -1)
        data, log_ns = block.data, block.log_ns
        known = log_ns[log_ns != 0]  # a log time of zero is unknown (the clock rule)
        if len(known) and (self.first_log_ns is None or int(known.min()) < self.first_log_ns):
            self.first_log_ns = int(known.min())
        buf = np.frombuffer(data, np.uint8)
        parts: list[Transforms] = []
        event_rows: list[tuple[_Channel, np.ndarray]] = []
        for cid in cdr.unique(block.channel):
            ch = self._channels.get(int(cid))
            if ch is None:
                raise CorruptLog(f"{self.path}: a message refers to channel {int(cid)}, which was never "
                                 "defined (corrupt file)")
            rows = np.flatnonzero(block.channel == cid)
            if ch.event is not None:
                event_rows.append((ch, rows))
            elif ch.decoding is not None and (ch.decoding.bulk_cdr or ch.decoding.bulk_ros1):
                parts.extend(self._bulk(ch, buf, data, block.start[rows], block.length[rows], log_ns[rows]))
            elif ch.decoding is not None:
                parts.append(self._one_by_one(ch, data, block.start[rows], block.length[rows], log_ns[rows]))
            elif ch.joints is not None:
                self.joints.keep(ch.joints, ch.topic, data, block.start[rows], block.length[rows], log_ns[rows],
                                 self.path)
            elif ch.description is not None:
                self.joints.description_messages(ch.description, ch.topic, data, block.start[rows],
                                                 block.length[rows], self.path)
        parts.extend(self.joints.beside(parts))
        # Events after the transforms: the clock offset is measured on them.
        events = [read_event(ch.event, data[int(block.start[i]):int(block.start[i]) + int(block.length[i])],
                             self.clock.log_to_trace(int(log_ns[i])), self.path, ch.topic)
                  for ch, rows in event_rows if ch.event is not None for i in rows]
        return Batch(self._checked(Transforms.concatenate(parts)), events, self.clock.log_to_trace(int(log_ns.max())))

    def _bulk(self, ch: _Channel, buf: np.ndarray, data: bytes, start: np.ndarray, length: np.ndarray,
              log_ns: np.ndarray) -> list[Transforms]:
        """CDR or ROS 1 messages by layout (`symbolctl.logs.cdr`); those it cannot read, one by one."""
        assert ch.decoding is not None
        out: list[Transforms] = []
        for layout, rows, block in cdr.layout_groups(ch.decoding.schema, buf, start, length, ch.decoding.bulk_ros1):
            if layout is None:
                out.append(self._one_by_one(ch, data, start[rows], length[rows], log_ns[rows]))
                continue
            stamp_ns, values = cdr.layout_transforms(layout, block)
            m, k = len(rows), len(layout.items)
            parents, children = [], []
            for _, parent, child, _ in layout.items:  # frames numbered as they appear: child, then parent
                children.append(ch.pose_frame if child is None else self.frame_id(child))
                parents.append(self.frame_id(parent))
            out.append(Transforms(
                self.clock.times(stamp_ns, np.tile(log_ns[rows], k), ch.static),
                np.repeat(np.array(parents, np.int32), m), np.repeat(np.array(children, np.int32), m), values[:, :3],
                values[:, 3:], np.full(k * m, ch.static), np.full(k * m, ch.topic_index, np.int32)))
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
            except NotAPose as exc:
                if ch.decoding is JSON_BY_FIELDS and not ch.read_any:
                    # A JSON channel of no known schema whose first message is no pose: not a pose channel.
                    if self.topics is not None:
                        why = f"not a pose schema, and its first message has no pose fields: {exc}"
                        raise _not_a_pose_topic(self.path, ch.topic, f"{self.topics_seen[ch.topic]} (json)",
                                                why) from None
                    ch.decoding = None
                    self.topics_read.discard(ch.topic)
                    self.skipped.setdefault(ch.topic, f"JSON messages without pose fields ({exc})")
                    return Transforms.empty()
                raise PoseLogError(f"{self.path}: cannot decode a {ch.decoding.schema} message on {ch.topic} at "
                                   f"log time {int(t)} ns: {first_line(exc)}") from None
            except Exception as exc:
                raise PoseLogError(f"{self.path}: cannot decode a {ch.decoding.schema} message on {ch.topic} at "
                                   f"log time {int(t)} ns: {first_line(exc)}") from None
            ch.read_any = True
            for item in items:
                rows.append(item)
                logs.append(int(t))
        m = len(rows)
        if not m:
            return Transforms.empty()
        values = np.array([r[3] for r in rows], np.float64).reshape(m, 7)
        child = [self._pose_frame(ch) if r[2] is None else self.frame_id(r[2]) for r in rows]
        return Transforms(
            self.clock.times(np.array([r[0] for r in rows], np.int64), np.array(logs, np.int64), ch.static),
            np.array([self.frame_id(r[1]) for r in rows], np.int32), np.array(child, np.int32),
            values[:, :3], values[:, 3:], np.full(m, ch.static), np.full(m, ch.topic_index, np.int32))


    def _checked(self, transforms: Transforms) -> Transforms:
        """A batch's transforms with unknown times dropped and quaternions normalised (`transforms.checked`)."""
        return checked(transforms, self.stats, self.skip_bad, Names(self.path, self.topic_names, self.frames))

    def _pose_frame(self, ch: _Channel) -> int:
        """The child frame of a pose channel's poses (named after its topic), added when first needed."""
        if ch.pose_frame < 0:
            ch.pose_frame = self.frame_id(self.pose_frames.get(ch.topic, pose_topic_frame(ch.topic)))
        return ch.pose_frame

def _not_a_pose_topic(path: Path | None, topic: str, described: str, why: str) -> PoseLogError:
    return PoseLogError(f"{path}: topic {topic!r} has schema {described}, which is {why}; readable: "
                        f"{', '.join(POSE_SCHEMAS)} (CDR, ROS 1, protobuf or JSON), and sensor_msgs/msg/JointState "
                        "with a URDF")


def _names(paths: Sequence[Path]) -> str:
    return ", ".join(str(p) for p in paths)
