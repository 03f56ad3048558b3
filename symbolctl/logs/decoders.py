"""The one table from (message encoding, schema name) to a channel's decoder, for pose and event messages alike.

As mcap's `DecoderFactory.decoder_for(encoding, schema)`, a channel's decoder is looked up, never
chosen by branching: reading another encoding or schema is one entry in `POSE_DECODERS` (with, for
a new schema, a function reading its fields) or in `EVENT_DECODERS`.

What is read:
- ROS 2 `tf2_msgs/msg/TFMessage`, `geometry_msgs/msg/TransformStamped` and
  `geometry_msgs/msg/PoseStamped`: in CDR (`ros2msg` schemas; in bulk by `symbolctl.logs.cdr`, else
  by mcap-ros2-support), in JSON (as foxglove_bridge, rosbridge and dataset recorders write them;
  `jsonschema` or no schema) and in ROS 1 (`ros1msg`; in bulk by `symbolctl.logs.cdr`, else by
  mcap-ros1-support; `tf/tfMessage` is `tf2_msgs/TFMessage`'s ROS 1 ancestor).
- Foxglove, in protobuf or JSON encoding: `foxglove.FrameTransform`, `foxglove.FrameTransforms`,
  `foxglove.PoseInFrame`.
- JSON messages whose schema is missing or unknown: by their fields (`transforms`,
  `child_frame_id` + `transform`, `parent_frame_id`, `header` + `pose`, `frame_id` + `pose`);
  a channel whose first message has none of them is not a pose channel.
- Events and the robot description: `std_msgs/msg/String` (CDR or ROS 1), or JSON with any schema.
- Joint states (`sensor_msgs/msg/JointState`, CDR, JSON or ROS 1): names, positions and stamp.

Schema names are matched by what they name, however spelled: `pkg/msg/Type`, `pkg/Type`
(ROS 1 and some tools), `pkg::msg::Type` (IDL).
"""

from __future__ import annotations

import contextlib
import io
import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from symbolctl.errors import one_line
from symbolctl.logs.cdr import ROS_POSE, ROS_TF, ROS_TRANSFORM
from symbolctl.logs.events import (
    EventParser,
    cdr_string,
    cdr_string_event,
    json_event,
    json_string,
    ros1_string,
    ros1_string_event,
)

ROS_STRING = "std_msgs/msg/String"
ROS_JOINT_STATE = "sensor_msgs/msg/JointState"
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


# --- JSON messages: JSON Schema's types for their ROS types, checked before a field is used ---------------------
# A spec is a field's type ("string", "number", "int32", "uint32"), a mapping of field → spec (each required), a
# one-element list (an array of that spec) or `_TIME` (a stamp, whose fields are named per dialect: each optional).
_WIDTHS = {"int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1)}
_TIME: dict[str, str] = {"sec": "int32", "nanosec": "uint32", "secs": "uint32", "nsec": "uint32", "nsecs": "uint32"}
_FOX_TIME = {"sec": "uint32", "nsec": "uint32"}
_VECTOR = {"x": "number", "y": "number", "z": "number"}
_QUATERNION = {"x": "number", "y": "number", "z": "number", "w": "number"}
_HEADER = {"stamp": _TIME, "frame_id": "string"}
_TRANSFORM_STAMPED = {"header": _HEADER, "child_frame_id": "string",
                      "transform": {"translation": _VECTOR, "rotation": _QUATERNION}}
_FOX_FRAME_TRANSFORM = {"timestamp": _FOX_TIME, "parent_frame_id": "string", "child_frame_id": "string",
                        "translation": _VECTOR, "rotation": _QUATERNION}
JSON_TYPES: dict[str, Any] = {
    ROS_TF: {"transforms": [_TRANSFORM_STAMPED]},
    ROS_TRANSFORM: _TRANSFORM_STAMPED,
    ROS_POSE: {"header": _HEADER, "pose": {"position": _VECTOR, "orientation": _QUATERNION}},
    "foxglove.FrameTransform": _FOX_FRAME_TRANSFORM,
    "foxglove.FrameTransforms": {"transforms": [_FOX_FRAME_TRANSFORM]},
    "foxglove.PoseInFrame": {"timestamp": _FOX_TIME, "frame_id": "string",
                             "pose": {"position": _VECTOR, "orientation": _QUATERNION}},
    "sensor_msgs/msg/JointState": {"header": _HEADER, "name": ["string"], "position": ["number"]},
}


class BadField(ValueError):
    """A JSON message's field of the wrong type; the message names the field."""


def _is_number(value: Any) -> bool:
    """`values.is_number`, its common cases (a float, an int) first: it runs for every number of every message."""
    return (value.__class__ is float or value.__class__ is int) or (
        isinstance(value, (int, float)) and not isinstance(value, bool))


def _test(spec: Any) -> Callable[[Any], bool]:
    """Whether a message fits `spec`, as a function made once per spec: `check_json`'s test without the field
    paths, and without looking at the spec again for every message (together a third of its time)."""
    if isinstance(spec, str):
        if spec == "string":
            return lambda m: m.__class__ is str
        if spec == "number":
            return _is_number
        lo, hi = _WIDTHS[spec]
        return lambda m: m.__class__ is int and lo <= m <= hi
    if isinstance(spec, list):
        item = _test(spec[0])
        return lambda m: m.__class__ is list and all(map(item, m))
    fields = [(key, _test(value)) for key, value in spec.items()]
    optional = spec is _TIME or spec is _FOX_TIME  # a stamp's fields are named per dialect

    def test(m: Any) -> bool:  # loops, not generators: this runs for every field of every message
        if m.__class__ is not dict:
            return False
        for key, fits in fields:
            if key in m:
                if not fits(m[key]):
                    return False
            elif not optional:
                return False
        return True
    return test


_TESTS: dict[int, Callable[[Any], bool]] = {}


def check_json(message: Any, spec: Any, at: str = "") -> Any:
    """`message`, checked against `spec` (`JSON_TYPES`): raises `BadField` naming the first bad field."""
    test = _TESTS.get(id(spec))
    if test is None:
        test = _TESTS[id(spec)] = _test(spec)
    if test(message):  # the common case; only a bad message is walked again for its field
        return message
    if isinstance(spec, str):
        if spec == "string":
            ok = isinstance(message, str)
        else:
            ok = _is_number(message)
            if spec in _WIDTHS:
                lo, hi = _WIDTHS[spec]
                ok = ok and isinstance(message, int) and lo <= message <= hi
        if not ok:
            wanted = {"string": "a string (ROS string)", "number": "a number (ROS float64)"}.get(
                spec, f"an integer that fits ROS {spec}")
            got = repr(message) if _is_number(message) else \
                _json_type(message)
            raise BadField(f"{at or 'the message'}: expected {wanted}, got {got}"[:300])
        return message
    if isinstance(spec, list):
        if not isinstance(message, list):
            raise BadField(f"{at or 'the message'}: expected an array, got {_json_type(message)}")
        for i, item in enumerate(message):
            check_json(item, spec[0], f"{at}[{i}]")
        return message
    if not isinstance(message, dict):
        raise BadField(f"{at or 'the message'}: expected an object, got {_json_type(message)}")
    for key, field_spec in spec.items():
        where = f"{at}.{key}" if at else key
        if key in message:
            check_json(message[key], field_spec, where)
        elif spec is not _TIME and spec is not _FOX_TIME:
            raise BadField(f"{where}: missing")
    return message


def _json_type(value: Any) -> str:
    """A JSON value's type, as JSON Schema names it, with its article."""
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(value), "a number")


def _checked(schema: str, transforms: Callable[[Any], list[TransformRow]]) -> Callable[[Any], list[TransformRow]]:
    """`transforms` of a JSON message checked against its schema's types first."""
    spec = JSON_TYPES[schema]
    return lambda m: transforms(check_json(m, spec))


def _json_joint_state_decoder(schema: Any) -> MessageDecoder:
    spec = JSON_TYPES[ROS_JOINT_STATE]
    return lambda raw: check_json(json.loads(raw), spec)


def _ros1_decoder(schema: Any) -> MessageDecoder | None:
    import logging

    from mcap_ros1.decoder import DecoderFactory

    # Its genpy logs "Characters replaced when decoding…" on the "rosout" logger (stderr, through logging's
    # last resort) for a string that is not UTF-8: a garbage message, which the reader reports as its own error.
    rosout = logging.getLogger("rosout")
    rosout.propagate = False
    if not rosout.handlers:
        rosout.addHandler(logging.NullHandler())
    return DecoderFactory().decoder_for("ros1", schema)


def _get(message: Any, name: str) -> Any:
    return message[name] if isinstance(message, dict) else getattr(message, name)


def _vec(message: Any, name: str, keys: str) -> tuple[float, ...]:
    value = _get(message, name)
    return tuple(float(_get(value, k)) for k in keys)


def _time_ns(stamp: Any) -> int:
    """A stamp as nanoseconds: Foxglove JSON `{sec, nsec}`, ROS 2 JSON `{sec, nanosec}`, rosbridge's ROS 1
    JSON `{secs, nsecs}`, google.protobuf.Timestamp, builtin_interfaces/Time or ROS 1's time."""
    if isinstance(stamp, dict):
        sec = stamp.get("sec", stamp.get("secs", 0))
        nsec = stamp.get("nanosec", stamp.get("nsec", stamp.get("nsecs", 0)))
        return int(sec) * 1_000_000_000 + int(nsec)
    if hasattr(stamp, "seconds"):  # google.protobuf.Timestamp
        return int(stamp.seconds) * 1_000_000_000 + int(stamp.nanos)
    if hasattr(stamp, "nanosec"):  # builtin_interfaces/Time
        return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return int(stamp.secs) * 1_000_000_000 + int(stamp.nsecs)  # ROS 1 time


def _ros_transform(m: Any) -> list[TransformRow]:
    tr, header = _get(m, "transform"), _get(m, "header")
    return [(_time_ns(_get(header, "stamp")), _get(header, "frame_id"), _get(m, "child_frame_id"),
             _vec(tr, "translation", "xyz") + _vec(tr, "rotation", "xyzw"))]


def _ros_tf(m: Any) -> list[TransformRow]:
    return [item for t in _get(m, "transforms") for item in _ros_transform(t)]


def _ros_pose(m: Any) -> list[TransformRow]:
    pose, header = _get(m, "pose"), _get(m, "header")
    return [(_time_ns(_get(header, "stamp")), _get(header, "frame_id"), None,
             _vec(pose, "position", "xyz") + _vec(pose, "orientation", "xyzw"))]


def _fox_transform(m: Any) -> list[TransformRow]:
    return [(_time_ns(_get(m, "timestamp")), _get(m, "parent_frame_id"), _get(m, "child_frame_id"),
             _vec(m, "translation", "xyz") + _vec(m, "rotation", "xyzw"))]


def _fox_transforms(m: Any) -> list[TransformRow]:
    return [item for t in _get(m, "transforms") for item in _fox_transform(t)]


def _fox_pose(m: Any) -> list[TransformRow]:
    pose = _get(m, "pose")
    return [(_time_ns(_get(m, "timestamp")), _get(m, "frame_id"), None,
             _vec(pose, "position", "xyz") + _vec(pose, "orientation", "xyzw"))]


class NotAPose(ValueError):
    """A JSON message without the fields of any pose message."""


def _json_transform_by_fields(m: Any, at: str = "") -> list[TransformRow]:
    if isinstance(m, dict) and "child_frame_id" in m and "transform" in m and "header" in m:
        return _ros_transform(check_json(m, JSON_TYPES[ROS_TRANSFORM], at))
    if isinstance(m, dict) and "parent_frame_id" in m and "child_frame_id" in m and "translation" in m:
        return _fox_transform(check_json(m, JSON_TYPES[FOX_TRANSFORM], at))
    raise NotAPose("no transform fields")


def _json_by_fields(m: Any) -> list[TransformRow]:
    """A JSON message with no known schema, read by its fields (`NotAPose` when it has none of a pose's)."""
    if not isinstance(m, dict):
        raise NotAPose("not a JSON object")
    if isinstance(m.get("transforms"), list):
        return [item for i, t in enumerate(m["transforms"])
                for item in _json_transform_by_fields(t, f"transforms[{i}]")]
    if isinstance(m.get("pose"), dict) and "position" in m["pose"]:
        if isinstance(m.get("header"), dict):
            return _ros_pose(check_json(m, JSON_TYPES[ROS_POSE]))
        if "frame_id" in m and "timestamp" in m:
            return _fox_pose(check_json(m, JSON_TYPES[FOX_POSE]))
    return _json_transform_by_fields(m)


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
        bulk_ros1: the same, for ROS 1's serialization (`cdr.ros1_layout`).
    """

    schema: str
    decoder: Callable[[Any], MessageDecoder | None]
    transforms: Callable[[Any], list[TransformRow]]
    bulk_cdr: bool = False
    bulk_ros1: bool = False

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
    ("json", FOX_TRANSFORM): PoseDecoding(FOX_TRANSFORM, _json_decoder, _checked(FOX_TRANSFORM, _fox_transform)),
    ("json", FOX_TRANSFORMS): PoseDecoding(FOX_TRANSFORMS, _json_decoder, _checked(FOX_TRANSFORMS, _fox_transforms)),
    ("json", FOX_POSE): PoseDecoding(FOX_POSE, _json_decoder, _checked(FOX_POSE, _fox_pose)),
    ("json", ROS_TF): PoseDecoding(ROS_TF, _json_decoder, _checked(ROS_TF, _ros_tf)),
    ("json", ROS_TRANSFORM): PoseDecoding(ROS_TRANSFORM, _json_decoder, _checked(ROS_TRANSFORM, _ros_transform)),
    ("json", ROS_POSE): PoseDecoding(ROS_POSE, _json_decoder, _checked(ROS_POSE, _ros_pose)),
    ("ros1", ROS_TF): PoseDecoding(ROS_TF, _ros1_decoder, _ros_tf, bulk_ros1=True),
    ("ros1", ROS_TRANSFORM): PoseDecoding(ROS_TRANSFORM, _ros1_decoder, _ros_transform, bulk_ros1=True),
    ("ros1", ROS_POSE): PoseDecoding(ROS_POSE, _ros1_decoder, _ros_pose, bulk_ros1=True),
}
# A JSON channel whose schema names no pose message above (or that has no schema): read by its fields.
JSON_BY_FIELDS = PoseDecoding("JSON by its fields", _json_decoder, _json_by_fields)

EVENT_DECODERS: dict[tuple[str, str], EventParser] = {
    ("cdr", ROS_STRING): cdr_string_event,
    ("ros1", ROS_STRING): ros1_string_event,
    ("json", ANY_SCHEMA): json_event,
}

TextDecoder = Callable[[bytes], str]
"""A `std_msgs/msg/String` message's bytes → its text (the robot description)."""

TEXT_DECODERS: dict[tuple[str, str], TextDecoder] = {
    ("cdr", ROS_STRING): cdr_string,
    ("ros1", ROS_STRING): ros1_string,
    ("json", ANY_SCHEMA): json_string,
}

JointStateRow = tuple[int, list[str], list[float]]
"""A joint state: its stamp (ns), joint names and positions."""


JOINT_STATE_DECODERS: dict[tuple[str, str], Callable[[Any], MessageDecoder | None]] = {
    ("cdr", ROS_JOINT_STATE): _ros2_decoder,
    ("json", ROS_JOINT_STATE): _json_joint_state_decoder,
    ("ros1", ROS_JOINT_STATE): _ros1_decoder,
}


def joint_state(m: Any) -> JointStateRow:
    """A decoded `sensor_msgs/msg/JointState` (any encoding) as (stamp, names, positions)."""
    return (_time_ns(_get(_get(m, "header"), "stamp")), [str(n) for n in _get(m, "name")],
            [float(x) for x in _get(m, "position")])


# ROS 1's tf package named its message tf/tfMessage; tf2_msgs/TFMessage has the same fields.
_SCHEMA_ALIASES = {"tf/msg/tfMessage": ROS_TF}


def schema_key(name: str) -> str:
    """A schema name as the tables spell it ("pkg/msg/Type"), however the file spells it: ROS 2 bags
    name types "pkg/msg/Type", ROS 1 and some tools "pkg/Type", IDL "pkg::msg::Type"."""
    parts = name.strip().replace("::", "/").split("/")
    key = f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else "/".join(parts)
    return _SCHEMA_ALIASES.get(key, key)


def decoder_for(table: dict[tuple[str, str], Any], message_encoding: str, schema_name: str) -> Any:
    """The entry of `table` for a channel's encoding and schema (or for any schema), or None."""
    entry = table.get((message_encoding, schema_key(schema_name)))
    return entry if entry is not None else table.get((message_encoding, ANY_SCHEMA))


def first_line(exc: Exception) -> str:
    """A third-party decoder's (or parser's) exception as a short single line, for the errors naming a message."""
    lines = str(exc).strip().splitlines() or [type(exc).__name__]
    return one_line(lines[0], 200)
