"""Demonstration events: their kinds, and an event message (a CDR or ROS 1 string, or JSON) read as one.

An event's text is `start <skill-name>`, `stop`, `waypoint`, `grasp` or `release` (an optional
argument after the kind is kept). JSON may be `{"data": "<text>"}`, `{"event": kind, "argument":
arg}` or a bare string. An event's time is its message's log time.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from symbolctl.errors import PoseLogError

EVENT_KINDS = ("start", "stop", "waypoint", "grasp", "release")

EventParser = Callable[[bytes], tuple[str, str | None]]
"""An event message's bytes → (kind, argument or None); raises ValueError, struct.error or UnicodeDecodeError."""


@dataclass(frozen=True)
class RawEvent:
    """A demonstration event as logged: log time, kind, optional argument."""

    t_ns: int
    kind: str
    argument: str | None


def split_event(text: str) -> tuple[str, str | None]:
    """`kind [argument]` → (kind, argument or None)."""
    parts = text.strip().split(None, 1)
    if not parts:
        raise ValueError("empty event text")
    return parts[0], (parts[1].strip() if len(parts) > 1 else None)


def cdr_string(raw: bytes) -> str:
    """A `std_msgs/msg/String` in little-endian CDR: the encapsulation header, a uint32 length with the NUL, text."""
    (n,) = struct.unpack_from("<I", raw, 4)
    return raw[8:8 + n - 1].decode()


def ros1_string(raw: bytes) -> str:
    """A `std_msgs/String` in ROS 1 serialization: a uint32 length, the text (no NUL)."""
    (n,) = struct.unpack_from("<I", raw, 0)
    if 4 + n > len(raw):
        raise ValueError(f"a string of {n} bytes in a message of {len(raw)}")
    return raw[4:4 + n].decode()


def _json_text(message: object) -> str | None:
    if isinstance(message, str):
        return message
    if isinstance(message, dict) and isinstance(message.get("data"), str):
        return message["data"]
    return None


def json_string(raw: bytes) -> str:
    """A JSON `std_msgs/msg/String` (`{"data": text}`) or a bare JSON string."""
    text = _json_text(json.loads(raw))
    if text is None:
        raise ValueError("expected a string or {\"data\": text}")
    return text


def cdr_string_event(raw: bytes) -> tuple[str, str | None]:
    """A CDR `std_msgs/msg/String` event."""
    return split_event(cdr_string(raw))


def ros1_string_event(raw: bytes) -> tuple[str, str | None]:
    """A ROS 1 `std_msgs/String` event."""
    return split_event(ros1_string(raw))


def json_event(raw: bytes) -> tuple[str, str | None]:
    """A JSON event: a bare string, `{"data": text}` or `{"event": kind, "argument": arg}`."""
    message = json.loads(raw)
    text = _json_text(message)
    if text is not None:
        return split_event(text)
    if isinstance(message, dict) and isinstance(message.get("event"), str):
        argument = message.get("argument")
        if argument is not None and not isinstance(argument, str):  # a skill's name, or nothing
            raise ValueError(f"argument: expected a string or null, got {type(argument).__name__}")
        return message["event"].strip(), argument
    raise ValueError("expected a string, {\"data\": text} or {\"event\": kind}")


def read_event(parse: EventParser, raw: bytes, log_ns: int, path: Path | None, topic: str) -> RawEvent:
    """One event message as a `RawEvent`; an unreadable or unknown one is a `PoseLogError` naming where and when."""
    try:
        kind, argument = parse(raw)
    except (ValueError, struct.error, UnicodeDecodeError) as exc:
        raise PoseLogError(f"{path}: unreadable event on {topic} at t={log_ns} ns: {exc}") from None
    if kind not in EVENT_KINDS:
        raise PoseLogError(f"{path}: unknown event {kind!r} on {topic} at t={log_ns} ns; "
                           f"events are: {', '.join(EVENT_KINDS)}")
    if kind == "start" and not argument:
        raise PoseLogError(f"{path}: event 'start' on {topic} at t={log_ns} ns has no skill name")
    return RawEvent(log_ns, kind, argument or None)
