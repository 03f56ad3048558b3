"""The one table from (message encoding, schema name) to a channel's decoder, for pose and event messages alike.

As mcap's `DecoderFactory.decoder_for(encoding, schema)`, a channel's decoder is looked up, never
chosen by branching: reading another encoding or schema is one entry in `POSE_DECODERS` (with, for
a new schema, a function reading its fields) or in `EVENT_DECODERS`.

What is read:
- ROS 2 (`ros2msg` schemas, CDR): `tf2_msgs/msg/TFMessage`, `geometry_msgs/msg/TransformStamped`,
  `geometry_msgs/msg/PoseStamped` (in bulk by `symbolctl.logs.cdr`, else by mcap-ros2-support).
- Foxglove, in protobuf or JSON encoding: `foxglove.FrameTransform`, `foxglove.FrameTransforms`,
  `foxglove.PoseInFrame`.
- Events: `std_msgs/msg/String` (CDR), or JSON with any schema.
"""

from __future__ import annotations

import contextlib
import io
import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from symbolctl.logs.cdr import ROS_POSE, ROS_TF, ROS_TRANSFORM
from symbolctl.logs.events import EventParser, cdr_string_event, json_event

ROS_STRING = "std_msgs/msg/String"
FOX_TRANSFORM = "foxglove.FrameTransform"
FOX_TRANSFORMS = "foxglove.FrameTransforms"
FOX_POSE = "foxglove.PoseInFrame"
POSE_SCHEMAS = (ROS_TF, ROS_TRANSFORM, ROS_POSE, FOX_TRANSFORM, FOX_TRANSFORMS, FOX_POSE)
ANY_SCHEMA = "*"

MessageDecoder = Callable[[bytes], Any]
TransformRow = tuple[int, str, str | None, tuple[float, ...]]


def _ros2_decoder(schema: Any) -> MessageDecoder | None:
    from mcap_ros2.decoder import DecoderFactory

    with contextlib.redirect_stderr(io.StringIO()):  # its parser prints its errors as well
        return DecoderFactory().decoder_for("cdr", schema)


def _protobuf_decoder(schema: Any) -> MessageDecoder:
    from foxglove_schemas_protobuf import FrameTransform_pb2, FrameTransforms_pb2, PoseInFrame_pb2
    cls = {FOX_TRANSFORM: FrameTransform_pb2.FrameTransform, FOX_TRANSFORMS: FrameTransforms_pb2.FrameTransforms,
           FOX_POSE: PoseInFrame_pb2.PoseInFrame}[schema.name]
    return cls.FromString


def _json_decoder(schema: Any) -> MessageDecoder:
    return json.loads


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


def _ros_transform(m: Any) -> list[TransformRow]:
    tr = m.transform
    return [(_time_ns(m.header.stamp), m.header.frame_id, m.child_frame_id,
             _vec(tr, "translation", "xyz") + _vec(tr, "rotation", "xyzw"))]


def _ros_tf(m: Any) -> list[TransformRow]:
    return [item for t in m.transforms for item in _ros_transform(t)]


def _ros_pose(m: Any) -> list[TransformRow]:
    return [(_time_ns(m.header.stamp), m.header.frame_id, None,
             _vec(m.pose, "position", "xyz") + _vec(m.pose, "orientation", "xyzw"))]


def _fox_transform(m: Any) -> list[TransformRow]:
    return [(_time_ns(_get(m, "timestamp")), _get(m, "parent_frame_id"), _get(m, "child_frame_id"),
             _vec(m, "translation", "xyz") + _vec(m, "rotation", "xyzw"))]


def _fox_transforms(m: Any) -> list[TransformRow]:
    return [item for t in _get(m, "transforms") for item in _fox_transform(t)]


def _fox_pose(m: Any) -> list[TransformRow]:
    pose = _get(m, "pose")
    return [(_time_ns(_get(m, "timestamp")), _get(m, "frame_id"), None,
             _vec(pose, "position", "xyz") + _vec(pose, "orientation", "xyzw"))]


@dataclass(frozen=True)
class PoseDecoding:
    """How one (encoding, schema) pair's messages become transforms.

    Attributes:
        schema: the pose schema's name.
        decoder: the mcap `Schema` record → a message decoder (bytes → message); None when the
            schema's encoding is not the one the decoder reads (its messages then cannot be decoded).
        transforms: a decoded message → its (stamp, parent, child or None for the topic's frame,
            translation x y z and rotation x y z w).
        bulk_cdr: its messages may be read in bulk by `symbolctl.logs.cdr` (else one by one).
    """

    schema: str
    decoder: Callable[[Any], MessageDecoder | None]
    transforms: Callable[[Any], list[TransformRow]]
    bulk_cdr: bool = False

    @property
    def child_is_topic(self) -> bool:
        """A pose in a frame: its child frame is named after the topic."""
        return self.schema in (ROS_POSE, FOX_POSE)


POSE_DECODERS: dict[tuple[str, str], PoseDecoding] = {
    ("cdr", ROS_TF): PoseDecoding(ROS_TF, _ros2_decoder, _ros_tf, bulk_cdr=True),
    ("cdr", ROS_TRANSFORM): PoseDecoding(ROS_TRANSFORM, _ros2_decoder, _ros_transform, bulk_cdr=True),
    ("cdr", ROS_POSE): PoseDecoding(ROS_POSE, _ros2_decoder, _ros_pose, bulk_cdr=True),
    ("protobuf", FOX_TRANSFORM): PoseDecoding(FOX_TRANSFORM, _protobuf_decoder, _fox_transform),
    ("protobuf", FOX_TRANSFORMS): PoseDecoding(FOX_TRANSFORMS, _protobuf_decoder, _fox_transforms),
    ("protobuf", FOX_POSE): PoseDecoding(FOX_POSE, _protobuf_decoder, _fox_pose),
    ("json", FOX_TRANSFORM): PoseDecoding(FOX_TRANSFORM, _json_decoder, _fox_transform),
    ("json", FOX_TRANSFORMS): PoseDecoding(FOX_TRANSFORMS, _json_decoder, _fox_transforms),
    ("json", FOX_POSE): PoseDecoding(FOX_POSE, _json_decoder, _fox_pose),
}

EVENT_DECODERS: dict[tuple[str, str], EventParser] = {
    ("cdr", ROS_STRING): cdr_string_event,
    ("json", ANY_SCHEMA): json_event,
}


def schema_key(name: str) -> str:
    """A schema name as the tables spell it: ROS 2 bags name types "pkg/msg/Type"; some tools drop the "msg"."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


def decoder_for(table: dict[tuple[str, str], Any], message_encoding: str, schema_name: str) -> Any:
    """The entry of `table` for a channel's encoding and schema (or for any schema), or None."""
    entry = table.get((message_encoding, schema_key(schema_name)))
    return entry if entry is not None else table.get((message_encoding, ANY_SCHEMA))
