"""Reading pose logs (MCAP, ROS 1 bags, ROS 2 bags): transforms and demonstration events, streamed chunk by chunk.

`PoseLogReader` ties the pieces together: `symbolctl.logs.sources` says what each input is and which
scan reads it (`symbolctl.logs.mcap_scan` the MCAP container, `ros1_bag` and `rosbag2` the bags, into
the same records: `symbolctl.logs.scanning`),
`symbolctl.logs.decoders` chooses each channel's decoder from its (encoding, schema) (what is read
is listed there), `symbolctl.logs.cdr` reads ROS 2 messages in bulk, `symbolctl.logs.events` reads
the events (on the events topic, default `/demo/events`).

Rules:
- The clock: a transform's time is its own header stamp (tf2's clock, and the trace's); a stamp of
  exactly zero falls back to the message's log time. Log times are moved onto the stamps' clock
  when the two are different clocks (`CLOCK_SPLIT_NS`: the first timed transform with a stamp and
  a log time has them more than 60 s apart, e.g. a simulated clock): by the difference measured
  there, for the zero stamps and the events alike. A log time of zero is unknown: it does not
  count for the log's start (`first_log_ns`), and a timed transform with neither a stamp nor a log
  time is dropped and counted (`ReadStats.unknown_time`; tf2 would drop it as old data).
- Topics whose schema is not read (an unknown schema, a pose schema in an encoding not read, a
  JSON channel without pose fields, joint states without a URDF) are skipped and listed in
  `skipped` with the reason; with `topics` naming one, it is an error.
- Joint states (`sensor_msgs/msg/JointState`) become the transforms robot_state_publisher would
  publish (`symbolctl.logs.urdf`) once a URDF is known: `urdf` (a file), else the latest of the
  `robot_description` topic's `std_msgs/msg/String` messages (a topic whose last segment is
  `robot_description`), an MCAP attachment (named `*.urdf` or `robot_description*`, or of a media
  type naming urdf) or a metadata record (a `robot_description` or `urdf` key). Attachments and
  metadata are looked up in the file's summary first, so a URDF written at the end of the file is
  known before the first joint state; joint states read before any URDF are kept until one is (and the
  grounding keeps the transforms beside them meanwhile).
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
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from mcap.records import Channel, Metadata, Schema

from symbolctl.errors import GroundingError, PoseLogError, one_line
from symbolctl.files import MAX_FILE_BYTES
from symbolctl.formats.config import tf2_frame_id
from symbolctl.geometry.so3 import quaternion_norms
from symbolctl.logs import cdr, sources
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
    joint_state,
    schema_key,
)
from symbolctl.logs.events import EventParser, RawEvent, read_event
from symbolctl.logs.scanning import CorruptLog, MessageBlock, size_of
from symbolctl.values import MAX_LENGTH_M

if TYPE_CHECKING:  # the URDF's module is imported only when a log has joint states
    from symbolctl.logs.urdf import Robot

NORM_TOLERANCE = 1e-6
STATIC_TOPICS = ("/tf_static",)
CLOCK_SPLIT_NS = 60_000_000_000
DESCRIPTION_TOPIC = "robot_description"  # the last segment of a robot description topic
# A topic that may hold poses, named in the error when an entity never appears.
_POSE_LOOKING = re.compile(r"(^|/)tf(_static)?$|pose|transform|tf2|tfmessage|odom|joint_state", re.IGNORECASE)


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

    def select(self, keep: np.ndarray | slice) -> Transforms:
        """The rows of a slice, a boolean mask or indices (by `np.take`: numpy's fancy indexing copies the rows of
        the (N, 3) and (N, 4) arrays one by one, ten times slower)."""
        if isinstance(keep, slice):
            return Transforms(self.stamp_ns[keep], self.parent[keep], self.child[keep], self.translation[keep],
                              self.rotation[keep], self.static[keep], self.topic[keep])
        rows = np.flatnonzero(keep) if keep.dtype == bool else keep
        return Transforms(*(a.take(rows, axis=0) for a in (self.stamp_ns, self.parent, self.child, self.translation,
                                                             self.rotation, self.static, self.topic)))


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
    unknown_time: int = 0


@dataclass
class _Channel:
    """A channel as read: its decoding (None: not read), or its event parser on the events topic."""

    topic: str
    topic_index: int
    static: bool = False
    decoding: PoseDecoding | None = None
    event: EventParser | None = None
    pose_frame: int = -1
    decode: Any = None  # the message decoder (bytes → message) of a pose or joint state channel
    joint_states: bool = False
    cdr_joint_states: bool = False  # read by `cdr.joint_state` first
    ros1_joint_states: bool = False  # read by `cdr.ros1_joint_state` first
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
        self.clock_offset_ns: int | None = None  # trace clock − log clock, once measured
        self.robot: Robot | None = None  # the URDF's, once known
        self._urdf_given = urdf is not None
        self._joint_topics: dict[str, int] = {}  # joint state topics read → topic index
        self._joint_pending: list[tuple[int, int, int, list[str], list[float]]] = []  # topic, stamp, log time, …
        self._robot_new = False  # its fixed joints are still to be emitted
        self._urdf_may_come = True  # False once a file's summary shows it holds no URDF
        self.use_joint_states = True  # False once the grounding needs none (its chains run through other edges)
        self._joint_children: set[int] = set()  # frames placed by joint states
        self._other_children: set[int] = set()  # frames placed by anything else
        self._indexed_looked_up: set[Path] = set()
        self._kind = "mcap"  # of the file being read (`sources.Source.kind`)
        if urdf is not None:
            self._set_robot(_read_urdf_file(Path(urdf)))

    @property
    def waiting_for_urdf(self) -> bool:
        """Joint states are kept until a URDF is known (so the transforms beside them are needed too)."""
        return self.robot is None and self._urdf_may_come and bool(self._joint_pending)

    def joint_states_needed(self, edges: Sequence[int]) -> bool:
        """Whether one of `edges` (child frames) is placed by joint states alone."""
        return any(c in self._joint_children and c not in self._other_children for c in edges)

    def drop_joint_states(self) -> None:
        """Read no more joint states: the transforms the grounding uses come from elsewhere."""
        self.use_joint_states = False
        self._joint_pending.clear()

    def log_to_trace(self, log_ns: int) -> int:
        """A log time on the trace's clock (the stamps'): see the clock rule."""
        return log_ns + (self.clock_offset_ns or 0)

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
        if self.robot is not None and self.use_joint_states and self._joint_topics and (
                self._joint_pending or self._robot_new):
            # The URDF came after the last joint states (an attachment at the end of a file without summary).
            transforms = _sanitise(_known_times(Transforms.concatenate(self._robot_transforms()), self), self)
            yield Batch(transforms, [], -1)
        self.finish_joint_states()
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
            self._description_record(Metadata(name="custom_data", metadata=dict(source.custom_data)),
                                     f"{(path if path.is_dir() else path.parent) / sources.METADATA}: custom_data")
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
                    self._description_record(record, f"{path}: {type(record).__name__.lower()} {record.name!r}")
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
        if _is_description_topic(topic) and text is not None:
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
                               f"({type(exc).__name__}: {_first_line(exc)})") from None

    def _joint_channel(self, topic: str, index: int, factory: Any, schema: Schema, message_encoding: str) -> _Channel:
        """A joint states channel: read, and turned into transforms once a URDF is known."""
        self.topics_read.add(topic)
        self._joint_topics[topic] = index
        if (self.robot is None and self.path is not None and self._kind == "mcap"
                and self.path not in self._indexed_looked_up):
            self._indexed_looked_up.add(self.path)
            self._indexed_description(self.path)
        return _Channel(topic, index, joint_states=True, decode=self._message_decoder(factory, schema, topic),
                        cdr_joint_states=message_encoding == "cdr", ros1_joint_states=message_encoding == "ros1")

    def _indexed_description(self, path: Path) -> None:
        """A URDF among the attachments and metadata the file's summary indexes (a file without one: none)."""
        from mcap.reader import make_reader

        try:
            with open(path, "rb") as f:
                reader = make_reader(f)
                summary = reader.get_summary()
                if summary is None:
                    return
                for record in [*reader.iter_attachments(), *reader.iter_metadata()]:
                    self._description_record(record, f"{path}: {type(record).__name__.lower()} {record.name!r}")
                # Joint states are kept for a URDF only if the file may still bring one.
                self._urdf_may_come = self.robot is None and any(
                    _is_description_topic(c.topic) for c in summary.channels.values())
        except PoseLogError:
            raise
        except Exception:  # a broken summary: the linear scan reads the records where they are
            return

    def _description_record(self, record: Any, where: str) -> None:
        """An Attachment or Metadata record: the robot's URDF, if it is one."""
        if hasattr(record, "media_type"):
            name, media = record.name.lower(), record.media_type.lower()
            if not (name.endswith(".urdf") or name.startswith(DESCRIPTION_TOPIC) or "urdf" in media):
                return
            texts = [bytes(record.data).decode("utf-8", "replace")]
        else:
            texts = [v for k, v in record.metadata.items() if k in (DESCRIPTION_TOPIC, "urdf")]
        from symbolctl.logs.urdf import looks_like_urdf, parse_urdf

        for text in texts:
            if looks_like_urdf(text):
                self._set_robot(parse_urdf(text, where))

    def _set_robot(self, robot: Robot) -> None:
        """The URDF to use from now on (a file given wins over what the log holds)."""
        if self._urdf_given and self.robot is not None:
            return
        if self.robot is not None and self.robot.joints == robot.joints:
            return
        self.robot = robot
        self._robot_new = True

    def _robot_description(self, ch: _Channel, data: bytes, start: np.ndarray, length: np.ndarray) -> None:
        assert ch.description is not None
        from symbolctl.logs.urdf import parse_urdf

        for s, n in zip(start, length):
            try:
                text = ch.description(data[int(s):int(s) + int(n)])
            except (ValueError, UnicodeDecodeError) as exc:
                raise PoseLogError(f"{self.path}: unreadable robot description on {ch.topic}: {exc}") from None
            self._set_robot(parse_urdf(text, f"{self.path}: {ch.topic}"))

    def _joint_states(self, ch: _Channel, data: bytes, start: np.ndarray, length: np.ndarray,
                      log_ns: np.ndarray) -> None:
        """Decode joint state messages and keep them until `_robot_transforms` turns them into transforms."""
        if not self.use_joint_states or (self.robot is None and not self._urdf_may_come):
            return
        for s, n, t in zip(start.tolist(), length.tolist(), log_ns.tolist()):
            raw = data[s:s + n]
            row = (cdr.joint_state(raw) if ch.cdr_joint_states else
                   cdr.ros1_joint_state(raw) if ch.ros1_joint_states else None)
            if row is None:
                try:
                    row = joint_state(ch.decode(raw))
                except Exception as exc:
                    raise PoseLogError(f"{self.path}: cannot decode a joint state on {ch.topic} at log time {t} ns: "
                                       f"{_first_line(exc)}") from None
            stamp, names, positions = row
            if len(positions) != len(names):
                raise PoseLogError(f"{self.path}: a joint state on {ch.topic} at log time {t} ns has "
                                   f"{len(names)} names and {len(positions)} positions")
            self._joint_pending.append((ch.topic_index, stamp, t, names, positions))

    def _robot_transforms(self) -> list[Transforms]:
        """The URDF's fixed joints (when it is new) and the kept joint states' transforms, once it is known."""
        if self.robot is None:
            return []
        out = []
        topic = next(iter(self._joint_topics.values()), 0)
        if self._robot_new and self._joint_topics:
            self._robot_new = False
            fixed = self.robot.fixed_transforms()
            if fixed:
                m = len(fixed)
                out.append(Transforms(
                    np.zeros(m, np.int64), np.array([self.frame_id(f[0]) for f in fixed], np.int32),
                    np.array([self.frame_id(f[1]) for f in fixed], np.int32),
                    np.array([f[2] for f in fixed], np.float64), np.array([f[3] for f in fixed], np.float64),
                    np.ones(m, bool), np.full(m, topic, np.int32)))
        groups: dict[tuple[int, tuple[str, ...]], list[tuple[int, int, list[float]]]] = {}
        for topic_index, stamp, log, names, positions in self._joint_pending:
            groups.setdefault((topic_index, tuple(names)), []).append((stamp, log, positions))
        self._joint_pending.clear()
        for (topic_index, names), rows in groups.items():
            stamps = self._stamp(np.array([r[0] for r in rows], np.int64), np.array([r[1] for r in rows], np.int64),
                                 False)
            positions = np.array([r[2] for r in rows], np.float64).reshape(len(rows), len(names))
            m = len(stamps)
            for parent, child, p, q in self.robot.joint_transforms(names, positions):
                out.append(Transforms(stamps, np.full(m, self.frame_id(parent), np.int32),
                                      np.full(m, self.frame_id(child), np.int32), p, q, np.zeros(m, bool),
                                      np.full(m, topic_index, np.int32)))
        self._joint_children.update(int(c) for tr in out for c in cdr.unique(tr.child))
        return out

    def finish_joint_states(self) -> None:
        """At the end of the log: joint states that never had a URDF are listed as skipped."""
        if self.robot is None:
            for topic in self._joint_topics:
                self.topics_read.discard(topic)
                self.skipped[topic] = ("sensor_msgs/msg/JointState without a URDF (give --urdf FILE, or record "
                                       "/robot_description)")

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
            elif ch.joint_states:
                self._joint_states(ch, data, block.start[rows], block.length[rows], log_ns[rows])
            elif ch.description is not None:
                self._robot_description(ch, data, block.start[rows], block.length[rows])
        if self._joint_topics and self.use_joint_states:
            self._other_children.update(int(c) for p in parts for c in cdr.unique(p.child))
            if self.robot is not None and (self._joint_pending or self._robot_new):
                parts.extend(self._robot_transforms())
        # Events after the transforms: the clock offset is measured on them.
        events = [read_event(ch.event, data[int(block.start[i]):int(block.start[i]) + int(block.length[i])],
                             self.log_to_trace(int(log_ns[i])), self.path, ch.topic)
                  for ch, rows in event_rows if ch.event is not None for i in rows]
        transforms = _sanitise(_known_times(Transforms.concatenate(parts), self), self)
        return Batch(transforms, events, self.log_to_trace(int(log_ns.max())))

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
                self._stamp(stamp_ns, np.tile(log_ns[rows], k), ch.static), np.repeat(np.array(parents, np.int32), m),
                np.repeat(np.array(children, np.int32), m), values[:, :3], values[:, 3:], np.full(k * m, ch.static),
                np.full(k * m, ch.topic_index, np.int32)))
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
                                   f"log time {int(t)} ns: {_first_line(exc)}") from None
            except Exception as exc:
                raise PoseLogError(f"{self.path}: cannot decode a {ch.decoding.schema} message on {ch.topic} at "
                                   f"log time {int(t)} ns: {_first_line(exc)}") from None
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
            self._stamp(np.array([r[0] for r in rows], np.int64), np.array(logs, np.int64), ch.static),
            np.array([self.frame_id(r[1]) for r in rows], np.int32), np.array(child, np.int32),
            values[:, :3], values[:, 3:], np.full(m, ch.static), np.full(m, ch.topic_index, np.int32))


    def _pose_frame(self, ch: _Channel) -> int:
        """The child frame of a pose channel's poses (named after its topic), added when first needed."""
        if ch.pose_frame < 0:
            ch.pose_frame = self.frame_id(self.pose_frames.get(ch.topic, pose_topic_frame(ch.topic)))
        return ch.pose_frame

    def _stamp(self, stamp_ns: np.ndarray, log_ns: np.ndarray, static: bool) -> np.ndarray:
        """Transforms' times on the trace's clock (the clock rule); 0 where neither time is known."""
        if self.clock_offset_ns is None and not static:
            both = np.flatnonzero((stamp_ns != 0) & (log_ns != 0))
            if len(both):
                diff = int(stamp_ns[both[0]]) - int(log_ns[both[0]])
                self.clock_offset_ns = diff if abs(diff) > CLOCK_SPLIT_NS else 0
        return np.where(stamp_ns != 0, stamp_ns, np.where(log_ns != 0, log_ns + (self.clock_offset_ns or 0), 0))


def _is_description_topic(topic: str) -> bool:
    return topic.rstrip("/").rsplit("/", 1)[-1] == DESCRIPTION_TOPIC


def _not_a_pose_topic(path: Path | None, topic: str, described: str, why: str) -> PoseLogError:
    return PoseLogError(f"{path}: topic {topic!r} has schema {described}, which is {why}; readable: "
                        f"{', '.join(POSE_SCHEMAS)} (CDR, ROS 1, protobuf or JSON), and sensor_msgs/msg/JointState "
                        "with a URDF")


def _read_urdf_file(path: Path) -> Robot:
    from symbolctl.logs.urdf import parse_urdf

    try:
        if path.stat().st_size > MAX_FILE_BYTES:  # refused before it is read
            raise PoseLogError(f"--urdf {path}: {path.stat().st_size:,} bytes, more than the {MAX_FILE_BYTES:,} "
                               "bytes an input may have")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PoseLogError(f"--urdf {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PoseLogError(f"--urdf {path}: cannot read: {exc}") from None
    return parse_urdf(text, str(path))


def _known_times(tr: Transforms, reader: PoseLogReader) -> Transforms:
    """Drop timed transforms with neither a stamp nor a log time (counted), as the clock rule says."""
    unknown = (tr.stamp_ns == 0) & ~tr.static
    if not unknown.any():
        return tr
    reader.stats.unknown_time += int(unknown.sum())
    return tr.select(~unknown)


def _names(paths: Sequence[Path]) -> str:
    return ", ".join(str(p) for p in paths)


def _first_line(exc: Exception) -> str:
    """A third-party exception's message as a short single line."""
    lines = str(exc).strip().splitlines() or [type(exc).__name__]
    return one_line(lines[0], 200)


def _sanitise(tr: Transforms, reader: PoseLogReader) -> Transforms:
    """Normalise quaternions (counting those off unit length); zero/NaN ones are errors or dropped."""
    if not len(tr):
        return tr
    norm = quaternion_norms(tr.rotation)
    bad = ~(norm > 1e-9) | ~np.isfinite(norm)
    # A translation is finite and within ±1 km (`symbolctl.values`, as every length symbolctl reads); checked row by
    # row only when one is not: a reduction along rows is slow.
    if not (np.abs(tr.translation) <= MAX_LENGTH_M).all():
        bad |= ~np.all(np.abs(tr.translation) <= MAX_LENGTH_M, axis=1)
    if bad.any():
        if not reader.skip_bad:
            i = int(np.flatnonzero(bad)[0])
            q = tr.rotation[i]
            far = bool(np.isfinite(tr.translation[i]).all())
            what = (f"translation beyond ±{MAX_LENGTH_M:g} m" if far and np.isfinite(norm[i]) and norm[i] > 1e-9 else
                    "non-finite translation" if np.isfinite(norm[i]) and norm[i] > 1e-9 else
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
