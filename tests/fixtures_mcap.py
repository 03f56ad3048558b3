"""Pose-log fixtures written by the real writers (mcap-ros2-support, mcap-ros1-support, mcap-protobuf-support,
mcap JSON).

`write_cell_log` records a machine-tending cell like the paper's: a 6-joint arm chain on /tf
(world → base_link static, base_link → link_1 … link_6 moving, link_6 → tool0 → tcp static), a
camera (world → camera_link static) estimating the workpiece and the door marker at 30 Hz with
noise, and demonstration events. `CELL_CONFIG` is its relations config. Other stages' tests reuse
these builders.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symbolctl.geometry import so3

_SEP = "=" * 80 + "\n"
_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_TRANSFORM = "Vector3 translation\nQuaternion rotation\n"
_VECTOR3 = "float64 x\nfloat64 y\nfloat64 z\n"
_QUAT = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
_POINT = "float64 x\nfloat64 y\nfloat64 z\n"
_POSE = "Point position\nQuaternion orientation\n"


def _msgdef(main: str, deps: Sequence[tuple[str, str]]) -> str:
    return main + "".join(f"{_SEP}MSG: {name}\n{text}" for name, text in deps)


TRANSFORM_STAMPED_DEF = _msgdef("std_msgs/Header header\nstring child_frame_id\nTransform transform\n", [
    ("std_msgs/Header", _HEADER), ("builtin_interfaces/Time", _TIME), ("geometry_msgs/Transform", _TRANSFORM),
    ("geometry_msgs/Vector3", _VECTOR3), ("geometry_msgs/Quaternion", _QUAT)])
TF_MESSAGE_DEF = _msgdef("geometry_msgs/TransformStamped[] transforms\n", [
    ("geometry_msgs/TransformStamped", "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"),
    ("std_msgs/Header", _HEADER), ("builtin_interfaces/Time", _TIME), ("geometry_msgs/Transform", _TRANSFORM),
    ("geometry_msgs/Vector3", _VECTOR3), ("geometry_msgs/Quaternion", _QUAT)])
POSE_STAMPED_DEF = _msgdef("std_msgs/Header header\nPose pose\n", [
    ("std_msgs/Header", _HEADER), ("builtin_interfaces/Time", _TIME), ("geometry_msgs/Pose", _POSE),
    ("geometry_msgs/Point", _POINT), ("geometry_msgs/Quaternion", _QUAT)])
STRING_DEF = "string data\n"

Tf = tuple[str, str, Sequence[float], Sequence[float]]  # parent, child, translation, quaternion xyzw


def _stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}


def ros_tf_message(parent: str, child: str, p: Sequence[float], q: Sequence[float], stamp_ns: int,
                   ) -> dict[str, Any]:
    return {"header": {"stamp": _stamp(stamp_ns), "frame_id": parent}, "child_frame_id": child,
            "transform": {"translation": dict(zip("xyz", map(float, p))),
                          "rotation": dict(zip("xyzw", map(float, q)))}}


class Ros2Log:
    """A ROS 2 MCAP written with `mcap_ros2.writer.Writer` (context manager)."""

    def __init__(self, path: Path, chunk_size: int = 1024 * 1024, **kwargs: Any) -> None:
        from mcap_ros2.writer import Writer
        self.file = open(path, "wb")
        self.w = Writer(self.file, chunk_size=chunk_size, **kwargs)
        self.tf_schema = self.w.register_msgdef("tf2_msgs/msg/TFMessage", TF_MESSAGE_DEF)
        self.schemas: dict[str, Any] = {}

    def schema(self, name: str, text: str) -> Any:
        if name not in self.schemas:
            self.schemas[name] = self.w.register_msgdef(name, text)
        return self.schemas[name]

    def tf(self, log_ns: int, transforms: Sequence[Tf], stamp_ns: int | None = None, topic: str = "/tf") -> None:
        stamp = log_ns if stamp_ns is None else stamp_ns
        self.w.write_message(topic, self.tf_schema, {"transforms": [ros_tf_message(*t, stamp) for t in transforms]},
                             log_time=log_ns, publish_time=log_ns)

    def tf_static(self, log_ns: int, transforms: Sequence[Tf], stamp_ns: int | None = None) -> None:
        self.tf(log_ns, transforms, stamp_ns, topic="/tf_static")

    def transform_stamped(self, topic: str, log_ns: int, tf: Tf, stamp_ns: int | None = None) -> None:
        s = self.schema("geometry_msgs/msg/TransformStamped", TRANSFORM_STAMPED_DEF)
        self.w.write_message(topic, s, ros_tf_message(*tf, log_ns if stamp_ns is None else stamp_ns),
                             log_time=log_ns, publish_time=log_ns)

    def pose(self, topic: str, log_ns: int, frame: str, p: Sequence[float], q: Sequence[float],
             stamp_ns: int | None = None) -> None:
        s = self.schema("geometry_msgs/msg/PoseStamped", POSE_STAMPED_DEF)
        stamp = log_ns if stamp_ns is None else stamp_ns
        self.w.write_message(topic, s, {"header": {"stamp": _stamp(stamp), "frame_id": frame},
                                        "pose": {"position": dict(zip("xyz", map(float, p))),
                                                 "orientation": dict(zip("xyzw", map(float, q)))}},
                             log_time=log_ns, publish_time=log_ns)

    def event(self, log_ns: int, text: str, topic: str = "/demo/events") -> None:
        s = self.schema("std_msgs/msg/String", STRING_DEF)
        self.w.write_message(topic, s, {"data": text}, log_time=log_ns, publish_time=log_ns)

    def joint_state(self, log_ns: int, names: Sequence[str], positions: Sequence[float], stamp_ns: int | None = None,
                    topic: str = "/joint_states") -> None:
        s = self.schema("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
        self.w.write_message(topic, s, joint_state_message(log_ns if stamp_ns is None else stamp_ns, names, positions),
                             log_time=log_ns, publish_time=log_ns)

    def robot_description(self, log_ns: int, urdf: str, topic: str = "/robot_description") -> None:
        self.event(log_ns, urdf, topic=topic)

    def close(self) -> None:
        self.w.finish()
        self.file.close()

    def __enter__(self) -> Ros2Log:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


JOINT_STATE_DEF = _msgdef("std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
                          "float64[] effort\n", [("std_msgs/Header", _HEADER), ("builtin_interfaces/Time", _TIME)])


def joint_state_message(stamp_ns: int, names: Sequence[str], positions: Sequence[float]) -> dict[str, Any]:
    return {"header": {"stamp": _stamp(stamp_ns), "frame_id": ""}, "name": list(names),
            "position": [float(x) for x in positions], "velocity": [], "effort": []}


class Ros2JsonLog:
    """ROS 2 messages in JSON, as foxglove_bridge and dataset recorders write them: `mcap.writer.Writer`, JSON
    channels, `jsonschema` schemas named after the ROS 2 types (or no schema at all with `schemaless=True`);
    `writer_options` go to the `Writer` (e.g. `chunk_size`, `index_types`)."""

    def __init__(self, path: Path, schemaless: bool = False, **writer_options: Any) -> None:
        from mcap.writer import Writer
        self.file = open(path, "wb")
        self.w = Writer(self.file, **writer_options)
        self.w.start(profile="", library="fixtures")
        self.schemaless = schemaless
        self.channels: dict[str, int] = {}

    def channel(self, topic: str, schema_name: str) -> int:
        if topic not in self.channels:
            sid = 0 if self.schemaless else self.w.register_schema(
                schema_name, "jsonschema", json.dumps({"title": schema_name, "type": "object"}).encode())
            self.channels[topic] = self.w.register_channel(topic, "json", sid)
        return self.channels[topic]

    def write(self, topic: str, schema_name: str, log_ns: int, message: Any) -> None:
        self.w.add_message(self.channel(topic, schema_name), log_ns, json.dumps(message).encode(), log_ns)

    def tf(self, log_ns: int, transforms: Sequence[Tf], stamp_ns: int | None = None, topic: str = "/tf") -> None:
        stamp = log_ns if stamp_ns is None else stamp_ns
        self.write(topic, "tf2_msgs/msg/TFMessage", log_ns,
                   {"transforms": [ros_tf_message(*t, stamp) for t in transforms]})

    def tf_static(self, log_ns: int, transforms: Sequence[Tf], stamp_ns: int | None = None) -> None:
        self.tf(log_ns, transforms, stamp_ns, topic="/tf_static")

    def pose(self, topic: str, log_ns: int, frame: str, p: Sequence[float], q: Sequence[float],
             stamp_ns: int | None = None) -> None:
        stamp = log_ns if stamp_ns is None else stamp_ns
        self.write(topic, "geometry_msgs/msg/PoseStamped", log_ns,
                   {"header": {"stamp": _stamp(stamp), "frame_id": frame},
                    "pose": {"position": dict(zip("xyz", map(float, p))),
                             "orientation": dict(zip("xyzw", map(float, q)))}})

    def event(self, log_ns: int, text: str, topic: str = "/demo/events") -> None:
        self.write(topic, "std_msgs/msg/String", log_ns, {"data": text})

    def joint_state(self, log_ns: int, names: Sequence[str], positions: Sequence[float], stamp_ns: int | None = None,
                    topic: str = "/joint_states") -> None:
        self.write(topic, "sensor_msgs/msg/JointState", log_ns,
                   joint_state_message(log_ns if stamp_ns is None else stamp_ns, names, positions))

    def robot_description(self, log_ns: int, urdf: str, topic: str = "/robot_description") -> None:
        self.write(topic, "std_msgs/msg/String", log_ns, {"data": urdf})

    def close(self) -> None:
        self.w.finish()
        self.file.close()

    def __enter__(self) -> Ros2JsonLog:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


_ROS1_HEADER = "uint32 seq\ntime stamp\nstring frame_id\n"
_ROS1_TRANSFORM_STAMPED = "Header header\nstring child_frame_id\nTransform transform\n"
ROS1_TYPES = {
    "tf/tfMessage": _msgdef("geometry_msgs/TransformStamped[] transforms\n", [
        ("geometry_msgs/TransformStamped", _ROS1_TRANSFORM_STAMPED), ("std_msgs/Header", _ROS1_HEADER),
        ("geometry_msgs/Transform", _TRANSFORM), ("geometry_msgs/Vector3", _VECTOR3),
        ("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n")]),
    "geometry_msgs/PoseStamped": _msgdef("Header header\nPose pose\n", [
        ("std_msgs/Header", _ROS1_HEADER), ("geometry_msgs/Pose", _POSE), ("geometry_msgs/Point", _POINT),
        ("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n")]),
    "std_msgs/String": "string data\n",
    "sensor_msgs/JointState": _msgdef("Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
                                      "float64[] effort\n", [("std_msgs/Header", _ROS1_HEADER)]),
}


def ros1_message_classes(texts: dict[str, str]) -> dict[str, Any]:
    """The genpy message classes of ROS 1 message definitions {type: text}, and of the types they embed.

    mcap-ros1-support's `Writer` takes genpy messages, and exports no way to make their classes: its
    vendored genpy (`mcap_ros1._vendor.genpy`, which its own decoder uses when ROS 1's genpy is not
    installed) is the one source of them, imported here alone.
    """
    from mcap_ros1._vendor.genpy import dynamic

    types: dict[str, Any] = {}
    for name, text in texts.items():
        types.update(dynamic.generate_dynamic(name, text))
    return types


class Ros1Log:
    """A ROS 1 MCAP (as `mcap convert` makes of a bag) written with `mcap_ros1.writer.Writer`; /tf is
    `tf/tfMessage` (ROS 1's tf package) or, with `tf_type="tf2_msgs/TFMessage"`, tf2's."""

    def __init__(self, path: Path, tf_type: str = "tf/tfMessage") -> None:
        from mcap_ros1.writer import Writer
        self.file = open(path, "wb")
        self.w = Writer(self.file)
        self.tf_type = tf_type
        texts = {**ROS1_TYPES, tf_type: ROS1_TYPES["tf/tfMessage"]}
        self.types = ros1_message_classes(texts)

    def set_header(self, msg: Any, stamp_ns: int, frame: str) -> None:
        # A genpy message's time field is a `genpy.Time` already: set its public secs/nsecs.
        msg.header.stamp.secs, msg.header.stamp.nsecs = divmod(stamp_ns, 1_000_000_000)
        msg.header.frame_id = frame

    def transform_message(self, tf: Tf, stamp_ns: int) -> Any:
        parent, child, p, q = tf
        m = self.types["geometry_msgs/TransformStamped"]()
        self.set_header(m, stamp_ns, parent)
        m.child_frame_id = child
        for k, v in zip("xyz", p):
            setattr(m.transform.translation, k, float(v))
        for k, v in zip("xyzw", q):
            setattr(m.transform.rotation, k, float(v))
        return m

    def tf(self, log_ns: int, transforms: Sequence[Tf], stamp_ns: int | None = None, topic: str = "/tf") -> None:
        m = self.types[self.tf_type]()
        m.transforms = [self.transform_message(t, log_ns if stamp_ns is None else stamp_ns) for t in transforms]
        self.w.write_message(topic, m, log_time=log_ns, publish_time=log_ns)

    def tf_static(self, log_ns: int, transforms: Sequence[Tf], stamp_ns: int | None = None) -> None:
        self.tf(log_ns, transforms, stamp_ns, topic="/tf_static")

    def pose(self, topic: str, log_ns: int, frame: str, p: Sequence[float], q: Sequence[float],
             stamp_ns: int | None = None) -> None:
        m = self.types["geometry_msgs/PoseStamped"]()
        self.set_header(m, log_ns if stamp_ns is None else stamp_ns, frame)
        for k, v in zip("xyz", p):
            setattr(m.pose.position, k, float(v))
        for k, v in zip("xyzw", q):
            setattr(m.pose.orientation, k, float(v))
        self.w.write_message(topic, m, log_time=log_ns, publish_time=log_ns)

    def event(self, log_ns: int, text: str, topic: str = "/demo/events") -> None:
        m = self.types["std_msgs/String"]()
        m.data = text
        self.w.write_message(topic, m, log_time=log_ns, publish_time=log_ns)

    def joint_state(self, log_ns: int, names: Sequence[str], positions: Sequence[float], stamp_ns: int | None = None,
                    topic: str = "/joint_states") -> None:
        m = self.types["sensor_msgs/JointState"]()
        self.set_header(m, log_ns if stamp_ns is None else stamp_ns, "")
        m.name, m.position = list(names), [float(x) for x in positions]
        self.w.write_message(topic, m, log_time=log_ns, publish_time=log_ns)

    def close(self) -> None:
        self.w.finish()
        self.file.close()

    def __enter__(self) -> Ros1Log:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _fox_time(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


def _json_schema(title: str, props: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": props, "required": sorted(props)}


_XYZ = {k: {"type": "number"} for k in "xyz"}
_XYZW = {k: {"type": "number"} for k in "xyzw"}
_TIME_SCHEMA = {"type": "object", "title": "time", "properties": {"sec": {"type": "integer", "minimum": 0},
                                                                  "nsec": {"type": "integer", "minimum": 0}}}
FRAME_TRANSFORM_SCHEMA = _json_schema("foxglove.FrameTransform", {
    "timestamp": _TIME_SCHEMA, "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
    "translation": {"title": "foxglove.Vector3", "type": "object", "properties": _XYZ},
    "rotation": {"title": "foxglove.Quaternion", "type": "object", "properties": _XYZW}})
FRAME_TRANSFORMS_SCHEMA = _json_schema("foxglove.FrameTransforms", {
    "transforms": {"type": "array", "items": FRAME_TRANSFORM_SCHEMA}})
POSE_IN_FRAME_SCHEMA = _json_schema("foxglove.PoseInFrame", {
    "timestamp": _TIME_SCHEMA, "frame_id": {"type": "string"},
    "pose": {"title": "foxglove.Pose", "type": "object", "properties": {
        "position": {"title": "foxglove.Vector3", "type": "object", "properties": _XYZ},
        "orientation": {"title": "foxglove.Quaternion", "type": "object", "properties": _XYZW}}}})


def fox_transform_json(parent: str, child: str, p: Sequence[float], q: Sequence[float], t_ns: int) -> dict[str, Any]:
    return {"timestamp": _fox_time(t_ns), "parent_frame_id": parent, "child_frame_id": child,
            "translation": dict(zip("xyz", map(float, p))), "rotation": dict(zip("xyzw", map(float, q)))}


class FoxgloveJsonLog:
    """Foxglove JSON-encoded messages with the Foxglove JSON schemas, as the Foxglove SDK writes them."""

    def __init__(self, path: Path) -> None:
        from mcap.writer import Writer
        self.file = open(path, "wb")
        self.w = Writer(self.file)
        self.w.start(profile="", library="fixtures")
        self.channels: dict[str, int] = {}

    def channel(self, topic: str, schema: dict[str, Any] | None) -> int:
        if topic not in self.channels:
            sid = 0 if schema is None else self.w.register_schema(
                schema["title"], "jsonschema", json.dumps(schema).encode())
            self.channels[topic] = self.w.register_channel(topic, "json", sid)
        return self.channels[topic]

    def write(self, topic: str, schema: dict[str, Any] | None, log_ns: int, message: Any) -> None:
        self.w.add_message(self.channel(topic, schema), log_ns, json.dumps(message).encode(), log_ns)

    def close(self) -> None:
        self.w.finish()
        self.file.close()


class FoxgloveProtobufLog:
    """Foxglove protobuf messages (`foxglove_schemas_protobuf`) via `mcap_protobuf.writer.Writer`."""

    def __init__(self, path: Path) -> None:
        from mcap_protobuf.writer import Writer
        self.file = open(path, "wb")
        self.w = Writer(self.file)

    def frame_transform(self, topic: str, log_ns: int, tf: Tf, stamp_ns: int | None = None) -> None:
        self.w.write_message(topic, self.frame_transform_message(tf, log_ns if stamp_ns is None else stamp_ns),
                             log_time=log_ns, publish_time=log_ns)

    @staticmethod
    def frame_transform_message(tf: Tf, stamp_ns: int) -> Any:
        from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
        from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
        from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
        from google.protobuf.timestamp_pb2 import Timestamp
        parent, child, p, q = tf
        return FrameTransform(timestamp=Timestamp(seconds=stamp_ns // 10**9, nanos=stamp_ns % 10**9),
                              parent_frame_id=parent, child_frame_id=child,
                              translation=Vector3(x=p[0], y=p[1], z=p[2]),
                              rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))

    def frame_transforms(self, topic: str, log_ns: int, tfs: Sequence[Tf]) -> None:
        from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
        msg = FrameTransforms(transforms=[self.frame_transform_message(t, log_ns) for t in tfs])
        self.w.write_message(topic, msg, log_time=log_ns, publish_time=log_ns)

    def pose_in_frame(self, topic: str, log_ns: int, frame: str, p: Sequence[float], q: Sequence[float]) -> None:
        from foxglove_schemas_protobuf.Pose_pb2 import Pose
        from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
        from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
        from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
        from google.protobuf.timestamp_pb2 import Timestamp
        msg = PoseInFrame(timestamp=Timestamp(seconds=log_ns // 10**9, nanos=log_ns % 10**9), frame_id=frame,
                          pose=Pose(position=Vector3(x=p[0], y=p[1], z=p[2]),
                                    orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])))
        self.w.write_message(topic, msg, log_time=log_ns, publish_time=log_ns)

    def close(self) -> None:
        self.w.finish()
        self.file.close()


# The cell ------------------------------------------------------------------------------------------

CELL_CONFIG = """\
version: 1
name: cell
entities:
  - {name: World, frame: world, world: true}
  - {name: Gripper, frame: tcp, type: Gripper}
  - {name: Workpiece, frame: workpiece, type: Workpiece}
  - {name: Door, frame: door_marker, type: Door}
relations:
  - {reference: Gripper, target: Workpiece, threshold: 0.7, position_bins: 1, orientation_bins: 5}
  - {reference: World, target: Door, threshold: 1.1, position_bins: 4, orientation_bins: 1}
  - {reference: World, target: Gripper, threshold: 1.1, position_bins: 4, orientation_bins: 1}
"""

JOINT_AXES = ("z", "y", "y", "x", "y", "x")
LINK_OFFSETS = ((0, 0, 0.3), (0, 0, 0.1), (0, 0, 0.45), (0.1, 0, 0.0), (0.35, 0, 0), (0.08, 0, 0))
BASE = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
TOOL0 = ((0.05, 0, 0), (0.0, 0.7071067811865476, 0.0, 0.7071067811865476))
TCP = ((0, 0, 0.12), (0.0, 0.0, 0.0, 1.0))
CAMERA = ((1.2, 0.0, 1.5), (0.0, 0.9238795325112867, 0.0, 0.3826834323650898))
WORKPIECE_WORLD = ((0.6, 0.1, 0.2), (0.0, 0.0, 0.0, 1.0))


def _axis_quat(axis: str, angle: np.ndarray) -> np.ndarray:
    a = np.asarray(angle, np.float64)
    q = np.zeros(a.shape + (4,))
    q[..., "xyz".index(axis)] = np.sin(a / 2)
    q[..., 3] = np.cos(a / 2)
    return q


def joint_angles(t_s: np.ndarray) -> np.ndarray:
    """The arm's joint angles (N, 6) at times t (s): smooth sweeps, so the TCP moves through bins."""
    t = np.asarray(t_s, np.float64)[..., None]
    amp = np.array([1.2, 0.5, 0.6, 0.8, 0.7, 1.0])
    freq = np.array([0.11, 0.17, 0.13, 0.23, 0.19, 0.29])
    return amp * np.sin(2 * np.pi * freq * t + np.arange(6))


def door_y(t_s: np.ndarray) -> np.ndarray:
    """The door marker's y (m): closed at 0.2 until 2 s, opens to 0.9 by 4 s (crosses 0.55 at 3 s)."""
    return 0.2 + 0.7 * np.clip((np.asarray(t_s, np.float64) - 2.0) / 2.0, 0.0, 1.0)


DOOR_X, DOOR_Z = 0.9, 0.8


def arm_transforms(t_s: float) -> list[Tf]:
    qj = joint_angles(np.array([t_s]))[0]
    out = []
    parent = "base_link"
    for i in range(6):
        child = f"link_{i + 1}"
        out.append((parent, child, LINK_OFFSETS[i], tuple(_axis_quat(JOINT_AXES[i], qj[i]).tolist())))
        parent = child
    return out


def static_transforms() -> list[Tf]:
    return [("world", "base_link", *BASE), ("link_6", "tool0", *TOOL0), ("tool0", "tcp", *TCP),
            ("world", "camera_link", *CAMERA)]


def camera_estimates(t_s: float, rng: np.random.Generator, noise_m: float,
                     door: Callable[[np.ndarray], np.ndarray] = door_y) -> list[Tf]:
    """Workpiece and door marker as seen from camera_link, with position noise."""
    cp, cq = np.array(CAMERA[0]), np.array(CAMERA[1])
    out = []
    for child, (p, q) in (("workpiece", WORKPIECE_WORLD),
                          ("door_marker", ((DOOR_X, float(door(t_s)), DOOR_Z), (0.0, 0.0, 0.0, 1.0)))):
        pc = so3.rotate(so3.conjugate(cq), np.array(p) - cp) + rng.normal(0, noise_m, 3)
        qc = so3.multiply(so3.conjugate(cq), np.array(q))
        out.append(("camera_link", child, tuple(pc.tolist()), tuple(qc.tolist())))
    return out


ARM_JOINTS = tuple(f"joint_{i + 1}" for i in range(6))
_AXIS_XYZ = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}
CELL_URDF = ("<?xml version=\"1.0\"?>\n<robot name=\"cell_arm\">\n"
             + "".join(f'  <link name="{n}"/>\n' for n in ("base_link", *(f"link_{i + 1}" for i in range(6)),
                                                           "tool0", "tcp", "finger_left", "finger_right"))
             + "".join(f'  <joint name="joint_{i + 1}" type="revolute">\n'
                       f'    <parent link="{"base_link" if i == 0 else f"link_{i}"}"/><child link="link_{i + 1}"/>\n'
                       f'    <origin xyz="{" ".join(map(str, LINK_OFFSETS[i]))}" rpy="0 0 0"/>\n'
                       f'    <axis xyz="{_AXIS_XYZ[JOINT_AXES[i]]}"/>\n'
                       '    <limit lower="-3" upper="3" effort="1" velocity="1"/>\n  </joint>\n' for i in range(6))
             + '  <joint name="flange" type="fixed"><parent link="link_6"/><child link="tool0"/>\n'
               '    <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/></joint>\n'
               '  <joint name="tcp_joint" type="fixed"><parent link="tool0"/><child link="tcp"/>\n'
               '    <origin xyz="0 0 0.12"/></joint>\n'
               '  <joint name="finger_left_joint" type="prismatic"><parent link="tool0"/><child link="finger_left"/>\n'
               '    <origin xyz="0 0.01 0.1"/><axis xyz="0 1 0"/></joint>\n'
               '  <joint name="finger_right_joint" type="prismatic">\n'
               '    <parent link="tool0"/><child link="finger_right"/>\n'
               '    <origin xyz="0 -0.01 0.1"/><axis xyz="0 1 0"/>\n'
               '    <mimic joint="finger_left_joint" multiplier="-1" offset="0"/></joint>\n'
               "</robot>\n")
"""The cell's arm as a URDF: its six revolute joints, tool0 and tcp on fixed joints, and a mimic finger pair."""


def world_pose_reference(frame: str, t_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact (noise-free) world pose of a cell frame at t, composed with 4x4 matrices."""
    def mat(p: Sequence[float], q: Sequence[float]) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = so3.to_matrix(np.asarray(q))[0]
        m[:3, 3] = p
        return m
    if frame == "workpiece":
        return np.array(WORKPIECE_WORLD[0]), np.array(WORKPIECE_WORLD[1])
    if frame == "door_marker":
        return np.array([DOOR_X, float(door_y(t_s)), DOOR_Z]), np.array([0.0, 0.0, 0.0, 1.0])
    m = mat(*BASE)
    for _, child, p, q in arm_transforms(t_s):
        m = m @ mat(p, q)
        if child == frame:
            break
    if frame in ("tool0", "tcp"):
        m = m @ mat(*TOOL0)
    if frame == "tcp":
        m = m @ mat(*TCP)
    return m[:3, 3], so3.from_matrix(m[:3, :3])[0]


def write_cell_log(path: Path, *, duration_s: float = 6.0, arm_hz: float = 100.0, camera_hz: float = 30.0,
                   noise_m: float = 0.001, seed: int = 0, t0_ns: int = 1_700_000_000_000_000_000,
                   events: Sequence[tuple[float, str]] = ((0.5, "start open_door"), (2.5, "grasp"),
                                                          (4.5, "release"), (5.5, "stop")),
                   camera_latency_s: float = 0.05, static_split: bool = True,
                   door: Callable[[np.ndarray], np.ndarray] = door_y, with_camera_static: bool = True,
                   extra: Callable[[Any, int], None] | None = None, log_class: Callable[..., Any] = Ros2Log,
                   arm_joint_states: bool = False, **writer_kwargs: Any) -> Path:
    """Write the cell's log: statics (split over two /tf_static messages), arm at `arm_hz`,
    camera estimates at `camera_hz` stamped `camera_latency_s` before they are logged, events.

    `log_class` is the writer (`Ros2Log`: CDR; `Ros2JsonLog`, `Ros1Log`); with `arm_joint_states` the
    arm is on /joint_states (joints `ARM_JOINTS`) instead of /tf, and tool0 and tcp are left to the
    URDF (`CELL_URDF`), as robot_state_publisher's input."""
    rng = np.random.default_rng(seed)
    with log_class(path, **writer_kwargs) as log:
        statics = static_transforms() if with_camera_static else static_transforms()[:3]
        if arm_joint_states:
            statics = [s for s in statics if s[1] not in ("tool0", "tcp")]
        if static_split:
            log.tf_static(t0_ns, statics[:2], stamp_ns=0)
            log.tf_static(t0_ns, statics[2:], stamp_ns=0)
        else:
            log.tf_static(t0_ns, statics, stamp_ns=0)
        ticks: list[tuple[int, str, Any]] = []
        n_arm = int(duration_s * arm_hz)
        ticks += [(round(k * 1e9 / arm_hz), "arm", None) for k in range(n_arm + 1)]
        n_cam = int(duration_s * camera_hz)
        ticks += [(round(k * 1e9 / camera_hz + camera_latency_s * 1e9), "cam", round(k * 1e9 / camera_hz))
                  for k in range(n_cam + 1)]
        ticks += [(round(t * 1e9), "event", text) for t, text in events]
        for dt, kind, arg in sorted(ticks, key=lambda x: (x[0], x[1])):
            t = t0_ns + dt
            if kind == "arm" and arm_joint_states:
                log.joint_state(t, ARM_JOINTS, joint_angles(np.array([dt / 1e9]))[0])
            elif kind == "arm":
                log.tf(t, arm_transforms(dt / 1e9))
            elif kind == "cam":
                for tf in camera_estimates(arg / 1e9, rng, noise_m, door):
                    log.tf(t, [tf], stamp_ns=t0_ns + arg)
            else:
                log.event(t, arg)
            if extra is not None:
                extra(log, t)
    return path


def write_config(tmp_path: Path, text: str = CELL_CONFIG) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(text)
    return path


def rewrite(src: Path, dst: Path, schema_texts: dict[str, bytes] | None = None, **writer_options: Any) -> Path:
    """Copy an MCAP's schemas, channels and messages with `mcap.writer.Writer` options
    (e.g. `use_chunking=False`, `index_types=IndexType.NONE`, `use_summary_offsets=False`), and
    with the schemas named in `schema_texts` given those texts."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import Writer
    with open(src, "rb") as f, open(dst, "wb") as out:
        w = Writer(out, **writer_options)
        w.start(profile="ros2", library="fixtures")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for rec in StreamReader(f).records:
            if isinstance(rec, Schema) and rec.id not in schemas:
                text = (schema_texts or {}).get(rec.name, rec.data)
                schemas[rec.id] = w.register_schema(rec.name, rec.encoding, text)
            elif isinstance(rec, Channel) and rec.id not in channels:
                channels[rec.id] = w.register_channel(rec.topic, rec.message_encoding, schemas[rec.schema_id])
            elif isinstance(rec, Message):
                w.add_message(channels[rec.channel_id], rec.log_time, rec.data, rec.publish_time)
        w.finish()
    return dst
