"""Joint states (`sensor_msgs/msg/JointState`) as the transforms robot_state_publisher would publish, once the
robot's URDF is known (`symbolctl.logs.urdf`).

Where the URDF comes from: `urdf` (a file), else the latest of the `robot_description` topic's
`std_msgs/msg/String` messages (a topic whose last segment is `robot_description`), an MCAP
attachment (named `*.urdf` or `robot_description*`, or of a media type naming urdf) or a metadata
record (a `robot_description` or `urdf` key). Attachments and metadata are looked up in the file's
summary first, so a URDF written at the end of the file is known before the first joint state;
joint states read before any URDF are kept until one is (and the grounding keeps the transforms
beside them meanwhile).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from symbolctl.errors import PoseLogError
from symbolctl.inputs import MAX_FILE_BYTES
from symbolctl.logs import cdr
from symbolctl.logs.clock import LogClock
from symbolctl.logs.decoders import TextDecoder, first_line, joint_state
from symbolctl.logs.transforms import Transforms

if TYPE_CHECKING:  # the URDF's module is imported only when a log has joint states
    from symbolctl.logs.urdf import Robot

DESCRIPTION_TOPIC = "robot_description"  # the last segment of a robot description topic
NO_URDF = "sensor_msgs/msg/JointState without a URDF (give --urdf FILE, or record /robot_description)"


def is_description_topic(topic: str) -> bool:
    return topic.rstrip("/").rsplit("/", 1)[-1] == DESCRIPTION_TOPIC


@dataclass
class JointChannel:
    """How one joint state channel is read: by `fast` (`cdr.joint_state` and its like), else `decode`."""

    index: int  # its topic's
    decode: Any  # the reference decoder (bytes → message)
    fast: Callable[[bytes], tuple[int, list[str], list[float]] | None] | None


class JointStates:
    """The joint state topics of a log, their messages kept until a URDF is known, and the URDF.

    Args:
        frame_id: the reader's frame table (a frame name → its index, added if new).
        clock: the reader's clock, for the joint states' times.
        urdf: the robot's URDF file (it wins over any the log holds).
    """

    def __init__(self, frame_id: Callable[[str], int], clock: LogClock, urdf: Path | None = None) -> None:
        self.frame_id = frame_id
        self.clock = clock
        self.robot: Robot | None = None  # the URDF's, once known
        self.topics: dict[str, int] = {}  # joint state topics read → topic index
        self.used = True  # False once the grounding needs none (its chains run through other edges)
        self._urdf_given = urdf is not None
        self._pending: list[tuple[int, int, int, list[str], list[float]]] = []  # topic, stamp, log time, …
        self._robot_new = False  # its fixed joints are still to be emitted
        self._urdf_may_come = True  # False once a file's summary shows it holds no URDF
        self._children: set[int] = set()  # frames placed by joint states
        self._other_children: set[int] = set()  # frames placed by anything else
        self._indexed_looked_up: set[Path] = set()
        if urdf is not None:
            self._set_robot(_read_urdf_file(urdf))

    @property
    def waiting_for_urdf(self) -> bool:
        """Joint states are kept until a URDF is known (so the transforms beside them are needed too)."""
        return self.robot is None and self._urdf_may_come and bool(self._pending)

    def needed(self, edges: Sequence[int]) -> bool:
        """Whether one of `edges` (child frames) is placed by joint states alone."""
        return any(c in self._children and c not in self._other_children for c in edges)

    def drop(self) -> None:
        """Read no more joint states: the transforms the grounding uses come from elsewhere."""
        self.used = False
        self._pending.clear()

    def add_channel(self, topic: str, index: int, message_encoding: str, mcap: Path | None,
                    decoder: Callable[[], Any]) -> JointChannel:
        """A joint state channel, read by the reference decoder `decoder()` makes (and first by a fast reader of
        its encoding); `mcap`, the MCAP file it is in, whose summary may index a URDF (looked up first: its errors
        come before the decoder's)."""
        self.topics[topic] = index
        if self.robot is None and mcap is not None and mcap not in self._indexed_looked_up:
            self._indexed_looked_up.add(mcap)
            self._indexed_description(mcap)
        fast = {"cdr": cdr.joint_state, "ros1": cdr.ros1_joint_state}.get(message_encoding)
        return JointChannel(index, decoder(), fast)

    def description_record(self, record: Any, where: str) -> None:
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

    def description_messages(self, decoder: TextDecoder, topic: str, data: bytes, start: np.ndarray,
                             length: np.ndarray, path: Path | None) -> None:
        """Messages of a `robot_description` topic: each one's URDF the robot's from then on."""
        from symbolctl.logs.urdf import parse_urdf

        for s, n in zip(start, length):
            try:
                text = decoder(data[int(s):int(s) + int(n)])
            except (ValueError, UnicodeDecodeError) as exc:
                raise PoseLogError(f"{path}: unreadable robot description on {topic}: {exc}") from None
            self._set_robot(parse_urdf(text, f"{path}: {topic}"))

    def keep(self, read: JointChannel, topic: str, data: bytes, start: np.ndarray, length: np.ndarray,
             log_ns: np.ndarray, path: Path | None) -> None:
        """Decode joint state messages and keep them until `transforms` turns them into transforms."""
        if not self.used or (self.robot is None and not self._urdf_may_come):
            return
        for s, n, t in zip(start.tolist(), length.tolist(), log_ns.tolist()):
            raw = data[s:s + n]
            row = read.fast(raw) if read.fast is not None else None
            if row is None:
                try:
                    row = joint_state(read.decode(raw))
                except Exception as exc:
                    raise PoseLogError(f"{path}: cannot decode a joint state on {topic} at log time {t} ns: "
                                       f"{first_line(exc)}") from None
            stamp, names, positions = row
            if len(positions) != len(names):
                raise PoseLogError(f"{path}: a joint state on {topic} at log time {t} ns has "
                                   f"{len(names)} names and {len(positions)} positions")
            self._pending.append((read.index, stamp, t, names, positions))

    def beside(self, parts: Sequence[Transforms]) -> list[Transforms]:
        """The transforms of the joint states kept, once a URDF is known, to go beside a batch's `parts` (whose
        child frames are then known to be placed by something else too)."""
        if not (self.topics and self.used):
            return []
        self._other_children.update(int(c) for p in parts for c in cdr.unique(p.child))
        return self.transforms() if self.robot is not None and (self._pending or self._robot_new) else []

    def late(self) -> list[Transforms] | None:
        """At the end of the log: the transforms of joint states whose URDF came after them (an attachment at the
        end of a file without summary), or None."""
        if self.robot is not None and self.used and self.topics and (self._pending or self._robot_new):
            return self.transforms()
        return None

    def unread_topics(self) -> list[str]:
        """At the end of the log: the joint state topics that never had a URDF (none was found)."""
        return list(self.topics) if self.robot is None else []

    def transforms(self) -> list[Transforms]:
        """The URDF's fixed joints (when it is new) and the kept joint states' transforms, once it is known."""
        if self.robot is None:
            return []
        out = []
        topic = next(iter(self.topics.values()), 0)
        if self._robot_new and self.topics:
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
        for topic_index, stamp, log, names, positions in self._pending:
            groups.setdefault((topic_index, tuple(names)), []).append((stamp, log, positions))
        self._pending.clear()
        for (topic_index, names), rows in groups.items():
            stamps = self.clock.times(np.array([r[0] for r in rows], np.int64),
                                      np.array([r[1] for r in rows], np.int64), False)
            positions = np.array([r[2] for r in rows], np.float64).reshape(len(rows), len(names))
            m = len(stamps)
            for parent, child, p, q in self.robot.joint_transforms(names, positions):
                out.append(Transforms(stamps, np.full(m, self.frame_id(parent), np.int32),
                                      np.full(m, self.frame_id(child), np.int32), p, q, np.zeros(m, bool),
                                      np.full(m, topic_index, np.int32)))
        self._children.update(int(c) for tr in out for c in cdr.unique(tr.child))
        return out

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
                    self.description_record(record, f"{path}: {type(record).__name__.lower()} {record.name!r}")
                # Joint states are kept for a URDF only if the file may still bring one.
                self._urdf_may_come = self.robot is None and any(
                    is_description_topic(c.topic) for c in summary.channels.values())
        except PoseLogError:
            raise
        except Exception:  # a broken summary: the linear scan reads the records where they are
            return

    def _set_robot(self, robot: Robot) -> None:
        """The URDF to use from now on (a file given wins over what the log holds)."""
        if self._urdf_given and self.robot is not None:
            return
        if self.robot is not None and self.robot.joints == robot.joints:
            return
        self.robot = robot
        self._robot_new = True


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
