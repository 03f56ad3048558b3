"""Recording the simulated cell as a ROS 2 MCAP: `/tf_static`, `/tf` and `/demo/events`.

Layout (what `symbolctl ground` and Foxglove read):
- `/tf_static` (`tf2_msgs/msg/TFMessage`): the transforms that never change, once at the start.
- `/tf`: the arm's chain (world → base_link → link1 … link6 → tool0) every `tf_period` (100 Hz),
  and the camera-estimated frames (world → workpiece, world → door_marker) every
  `camera_period` (30 Hz), each sample stamped with the simulated time it was taken at.
- `/demo/events` (`std_msgs/msg/String`): `start <skill>`, `stop`, `waypoint`, `grasp`, `release`.

Times come from the simulated clock only (nanoseconds from `START_NS`), so the same run gives a
byte-identical file. The file is written beside its destination and renamed when closed.

The file is written by mcap-ros2-support's own writer (`mcap_ros2.writer.Writer`) from the real
`ros2msg` schema texts below, as `ros2 bag record -s mcap` would lay it out: each channel carries
rosbag2's `offered_qos_profiles` (the QoS its publisher offered, as tf2's broadcasters offer it:
`/tf_static` transient-local, so that `ros2 bag play` latches it for late subscribers), and a
`rosbag2` metadata record names the distribution whose QoS encoding that is.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import IO

import numpy as np
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer

from symbolctl.files import atomic_path

START_NS = 1_700_000_000 * 10**9  # 2023-11-14: any fixed instant; players show it as a date

TF_SCHEMA = "tf2_msgs/msg/TFMessage"
STRING_SCHEMA = "std_msgs/msg/String"

# The message definitions as ROS 2 (rosbag2) stores them: the type, then each nested type.
_SEP = "=" * 80
TF_MSGDEF = f"""geometry_msgs/TransformStamped[] transforms

{_SEP}
MSG: geometry_msgs/TransformStamped
std_msgs/Header header
string child_frame_id
Transform transform

{_SEP}
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id

{_SEP}
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec

{_SEP}
MSG: geometry_msgs/Transform
Vector3 translation
Quaternion rotation

{_SEP}
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z

{_SEP}
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
"""
STRING_MSGDEF = "string data\n"

# rosbag2's QoS YAML (rosbag2_storage/qos.cpp) in the integer encoding of metadata versions <= 8:
# what ROS 2 Humble writes, and what rosbag2's MCAP reader assumes of a file without serialized bag
# metadata in every later distribution too. history 1 = keep last, reliability 1 = reliable,
# durability 1 = transient local and 2 = volatile, liveliness 1 = automatic; durations infinite.
ROS_DISTRO = "humble"
_INFINITE = "\n    sec: 9223372036\n    nsec: 854775807"


def offered_qos_yaml(depth: int, transient_local: bool) -> str:
    """One offered QoS profile as rosbag2 stores it in a channel's `offered_qos_profiles`."""
    return (f"- history: 1\n  depth: {depth}\n  reliability: 1\n  durability: {1 if transient_local else 2}\n"
            f"  deadline:{_INFINITE}\n  lifespan:{_INFINITE}\n  liveliness: 1\n"
            f"  liveliness_lease_duration:{_INFINITE}\n  avoid_ros_namespace_conventions: false\n")


# topic → (schema, offered QoS): tf2's StaticTransformBroadcaster (depth 1, transient local), its
# TransformBroadcaster (depth 100, volatile), and a default publisher (depth 10) for the events.
TOPICS = {
    "/tf_static": (TF_SCHEMA, offered_qos_yaml(1, transient_local=True)),
    "/tf": (TF_SCHEMA, offered_qos_yaml(100, transient_local=False)),
    "/demo/events": (STRING_SCHEMA, offered_qos_yaml(10, transient_local=False)),
}

Transform = tuple[str, str, np.ndarray, np.ndarray]  # parent, child, translation, quaternion x y z w


class TfRecorder:
    """Writes TF samples and events to an MCAP at `path` (atomically, on `close`).

    Use as a context manager, or call `close()`; on an exception inside the `with` block the
    partial file is discarded.
    """

    def __init__(self, path: str | os.PathLike[str], tf_rate: float = 100.0, camera_rate: float = 30.0) -> None:
        self.path = Path(path)
        self.tf_period_ns = int(round(1e9 / tf_rate))
        self.camera_period_ns = int(round(1e9 / camera_rate))
        self._atomic = atomic_path(self.path)
        tmp = self._atomic.__enter__()
        self._closed = False
        self._file: IO[bytes] | None = None
        try:
            self._file = open(tmp, "wb")
            self._writer = Writer(self._file, compression=CompressionType.ZSTD)
            self._schemas = {TF_SCHEMA: self._writer.register_msgdef(TF_SCHEMA, TF_MSGDEF),
                             STRING_SCHEMA: self._writer.register_msgdef(STRING_SCHEMA, STRING_MSGDEF)}
            self._register_channels()
        except BaseException:
            self.abort()
            raise
        self._next_tf: int | None = None
        self._next_camera: int | None = None
        self._last_tf: int | None = None
        self.messages = 0

    def __enter__(self) -> TfRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def sample(self, t_ns: int, static: Callable[[], Sequence[Transform]], arm: Callable[[], Sequence[Transform]],
               camera: Callable[[], Sequence[Transform]], force: bool = False) -> None:
        """Publish what is due at simulated time `t_ns` (nanoseconds since `START_NS`).

        The transforms are given as functions, called only when due (so camera noise is drawn
        only for the samples written).

        Args:
            t_ns: the simulated time; calls must not go back in time.
            static: the static transforms, written once, at the first call.
            arm: the arm chain, written when its period is due or when `force` is set.
            camera: the camera-estimated transforms, written when their period is due.
            force: publish the arm chain now (an event is about to be stamped with this time).
        """
        if self._next_tf is None or self._next_camera is None:
            self._write(TF_SCHEMA, "/tf_static", t_ns, static())
            self._next_tf = self._next_camera = t_ns
        if (force and t_ns != self._last_tf) or t_ns >= self._next_tf:
            self._write(TF_SCHEMA, "/tf", t_ns, arm())
            self._last_tf = t_ns
            while self._next_tf <= t_ns:
                self._next_tf += self.tf_period_ns
        if t_ns >= self._next_camera:
            frames = camera()
            if frames:
                self._write(TF_SCHEMA, "/tf", t_ns, frames)
            while self._next_camera <= t_ns:
                self._next_camera += self.camera_period_ns

    def event(self, t_ns: int, text: str) -> None:
        """Publish a demonstration event (`start <skill>`, `stop`, `waypoint`, `grasp`, `release`)."""
        self._add("/demo/events", STRING_SCHEMA, t_ns, {"data": text})

    def close(self) -> None:
        """Finish the MCAP and move it onto `path`."""
        if self._closed:
            return
        try:
            self._writer.finish()
            self._file.close()
        except BaseException:
            self.abort()
            raise
        self._closed = True
        self._atomic.__exit__(None, None, None)

    def abort(self) -> None:
        """Drop the partial file."""
        if self._closed:
            return
        self._closed = True
        if self._file is not None:
            with contextlib.suppress(Exception):
                self._file.close()
        err = RuntimeError("recording aborted")
        with contextlib.suppress(RuntimeError):
            self._atomic.__exit__(RuntimeError, err, None)

    def _register_channels(self) -> None:
        """Every channel up front, with its rosbag2 QoS metadata (mcap-ros2-support's Writer registers
        channels itself on first use, without metadata: its inner MCAP writer and channel table are
        used here so that its `write_message` finds the channels made)."""
        inner = self._writer._writer
        for topic, (schema, qos) in TOPICS.items():
            self._writer._channel_ids[topic] = inner.register_channel(
                topic=topic, message_encoding="cdr", schema_id=self._schemas[schema].id,
                metadata={"offered_qos_profiles": qos})
        self._writer.add_metadata("rosbag2", {"ROS_DISTRO": ROS_DISTRO})

    def _write(self, schema: str, topic: str, t_ns: int, transforms: Sequence[Transform]) -> None:
        sec, nanosec = divmod(START_NS + t_ns, 10**9)
        self._add(topic, schema, t_ns, {"transforms": [
            {"header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": parent}, "child_frame_id": child,
             "transform": {"translation": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
                           "rotation": {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}}}
            for parent, child, p, q in transforms]})

    def _add(self, topic: str, schema: str, t_ns: int, message: dict) -> None:
        stamp = START_NS + t_ns
        self._writer.write_message(topic, self._schemas[schema], message, log_time=stamp, publish_time=stamp,
                                   sequence=self.messages)
        self.messages += 1
