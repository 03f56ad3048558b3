"""CDR (and ROS 1) pose messages in bulk: one message's layout, then the stamps and doubles of every message sharing it,
with numpy.

CDR messages are not decoded one by one. The messages of a channel are grouped by length; one
message per group is parsed to find its layout (where the stamps, frame strings and doubles
sit), every message whose layout-defining bytes (sequence counts, string lengths and string
bytes) equal the parsed one's has the same layout, and its stamps and doubles are then read for
the whole group at once. Anything else (big-endian CDR, other layouts) is left to the reference
decoder (mcap-ros2-support), which is also what the tests compare this against. ROS 1's serialization
(`ros1_layout`) is read the same way, its reference decoder mcap-ros1-support.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

ROS_TF = "tf2_msgs/msg/TFMessage"
ROS_TRANSFORM = "geometry_msgs/msg/TransformStamped"
ROS_POSE = "geometry_msgs/msg/PoseStamped"
CDR_LE = b"\x00\x01"  # the encapsulation header of little-endian plain CDR


@dataclass
class Layout:
    """Where one CDR message's transforms sit: (stamp offset, parent, child, 7 doubles offset) each."""

    items: list[tuple[int, str, str | None, int]] = field(default_factory=list)
    fixed: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    unsigned_sec: bool = False  # ROS 1's time: uint32 seconds (ROS 2's: int32)


def gather(buf: np.ndarray, starts: np.ndarray, skip: int, width: int) -> np.ndarray:
    """Rows of `width` bytes at `starts + skip`, as an (M, width) uint8 array.

    Rows of a window view over `buf`, copied whole: an index per byte (M × width of them) took twenty
    times longer, and was the grounding's largest cost. The view is made by `np.ndarray` itself:
    `sliding_window_view`'s checks took longer than the copy of a chunk's message headers.
    """
    if len(starts) == 0:
        return np.zeros((0, width), np.uint8)
    windows = np.ndarray((len(buf) - width + 1, width), np.uint8, buffer=buf, strides=(1, 1))
    return windows[starts + skip]


def unique(values: np.ndarray) -> np.ndarray:
    """The sorted distinct values of a 1-D integer array: `np.unique`'s result, by a sort.

    `np.unique` hashes, then sorts what it found, and asks `np.ma` whether the array is masked, which
    imports numpy.ma (a twentieth of the `ground` process's start-up) on first use; on the few thousand
    ids and stamps per chunk a sort and a comparison of neighbours take a fraction of its time.
    """
    ordered = np.sort(values)
    if len(ordered) < 2:
        return ordered
    keep = np.empty(len(ordered), bool)
    keep[0] = True
    np.not_equal(ordered[1:], ordered[:-1], out=keep[1:])
    return ordered[keep]


def _align(pos: int, k: int) -> int:
    """`pos` rounded up to a multiple of `k` bytes after CDR's 4-byte encapsulation header (CDR aligns to it)."""
    return 4 + (pos - 4 + k - 1) // k * k


def cdr_layout(schema: str, msg: bytes) -> Layout | None:
    """Parse one little-endian CDR message of a ROS pose schema into its layout (None if it does not fit).

    CDR (XCDR1): a 4-byte encapsulation header, then fields aligned to their size relative to the
    end of that header; a string is a uint32 length (with the NUL), its bytes and the NUL.
    """
    fixed: list[range] = [range(0, 2)]
    layout = Layout()
    n = len(msg)

    def string(pos: int) -> tuple[str, int]:
        pos = _align(pos, 4)
        (length,) = struct.unpack_from("<I", msg, pos)
        end = pos + 4 + length
        if length < 1 or end > n or msg[end - 1] != 0:
            raise ValueError("bad string")
        fixed.append(range(pos, end))
        return msg[pos + 4:end - 1].decode(), end

    def stamped(pos: int, has_child: bool) -> int:
        pos = _align(pos, 4)
        stamp_at = pos
        parent, pos = string(pos + 8)
        child = None
        if has_child:
            child, pos = string(pos)
        pos = _align(pos, 8)
        if pos + 56 > n:
            raise ValueError("short")
        layout.items.append((stamp_at, parent, child, pos))
        return pos + 56

    try:
        if schema == ROS_TF:
            (count,) = struct.unpack_from("<I", msg, 4)
            fixed.append(range(4, 8))
            if count > n // 60:
                return None
            pos = 8
            for _ in range(count):
                pos = stamped(pos, True)
        else:
            pos = stamped(4, schema == ROS_TRANSFORM)
    except (ValueError, struct.error, UnicodeDecodeError):
        return None
    if n - pos > 7:  # more than alignment padding left: not the layout we know
        return None
    layout.fixed = np.concatenate([np.arange(r.start, r.stop) for r in fixed])
    return layout


def ros1_layout(schema: str, msg: bytes) -> Layout | None:
    """Parse one ROS 1 message of a ROS pose schema into its layout (None if it does not fit).

    ROS 1's serialization: little-endian, no alignment; a string is a uint32 length and its bytes (no
    NUL); a Header is uint32 seq, time (uint32 sec, uint32 nsec), string frame_id. The seq is not part
    of the layout (it differs from message to message); the rest is as in `cdr_layout`.
    """
    fixed: list[range] = []
    layout = Layout(unsigned_sec=True)
    n = len(msg)

    def string(pos: int) -> tuple[str, int]:
        (length,) = struct.unpack_from("<I", msg, pos)
        end = pos + 4 + length
        if end > n:
            raise ValueError("bad string")
        fixed.append(range(pos, end))
        return msg[pos + 4:end].decode(), end

    def stamped(pos: int, has_child: bool) -> int:
        stamp_at = pos + 4  # after the seq
        parent, pos = string(pos + 12)
        child = None
        if has_child:
            child, pos = string(pos)
        if pos + 56 > n:
            raise ValueError("short")
        layout.items.append((stamp_at, parent, child, pos))
        return pos + 56

    try:
        if schema == ROS_TF:
            (count,) = struct.unpack_from("<I", msg, 0)
            fixed.append(range(0, 4))
            if count > n // 76:  # the shortest TransformStamped: header 12 + two empty strings 8 + 56
                return None
            pos = 4
            for _ in range(count):
                pos = stamped(pos, True)
        else:
            pos = stamped(0, schema == ROS_TRANSFORM)
    except (ValueError, struct.error, UnicodeDecodeError):
        return None
    if pos != n:  # no padding in ROS 1: anything left is not the layout we know
        return None
    layout.fixed = np.concatenate([np.arange(r.start, r.stop) for r in fixed])
    return layout


def layout_groups(schema: str, buf: np.ndarray, start: np.ndarray, length: np.ndarray,
                  ros1: bool = False) -> Iterator[tuple[Layout | None, np.ndarray, np.ndarray]]:
    """The messages at `start` (byte offsets into `buf`, `length` bytes each) grouped by layout; CDR, or ROS 1's
    serialization with `ros1`.

    Yields (layout, indices into `start`, the messages' bytes (M, size)); a layout of None is a
    single message this module cannot read, for the reference decoder.
    """
    for size in unique(length):
        rows = np.flatnonzero(length == size)
        block = gather(buf, start[rows], 0, int(size))
        while len(rows):
            first = block[0].tobytes()
            if ros1:
                layout = ros1_layout(schema, first)
            else:
                layout = cdr_layout(schema, first) if first[:2] == CDR_LE else None
            if layout is None:
                yield None, rows[:1], block[:1]
                rows, block = rows[1:], block[1:]
                continue
            fixed = block.take(layout.fixed, axis=1)
            same = np.all(fixed == fixed[0], axis=1)
            if same.all():  # the usual case: the block as it is, not a copy of its rows
                yield layout, rows, block
                break
            yield layout, rows[same], block[same]
            rows, block = rows[~same], block[~same]


def layout_transforms(layout: Layout, block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every transform of `layout` in the messages `block` (M of them), transform by transform (each message's
    first, then each message's second, …): header stamps (k·M,) ns and values (k·M, 7), translation x y z and
    rotation x y z w as written.

    Each field is copied once, from a view of its bytes in every message straight into the result.
    """
    m, k = len(block), len(layout.items)
    stamps = np.empty((k, m), np.int64)
    values = np.empty((k, m, 7))
    for i, (stamp_at, _, _, values_at) in enumerate(layout.items):
        stamp = block[:, stamp_at:stamp_at + 8]  # int32 sec (ROS 1: uint32), uint32 nanosec
        sec = stamp.view("<u4" if layout.unsigned_sec else "<i4")[:, 0].astype(np.int64)
        np.add(sec * 1_000_000_000, stamp.view("<u4")[:, 1], out=stamps[i])
        values[i] = block[:, values_at:values_at + 56].view("<f8")
    return stamps.reshape(k * m), values.reshape(k * m, 7)


def joint_state(msg: bytes) -> tuple[int, list[str], list[float]] | None:
    """A little-endian CDR `sensor_msgs/msg/JointState` as (stamp ns, names, positions), or None when it does
    not fit (big-endian, or a layout this reads not): `struct`, about ten times faster than the reference decoder.

    Its fields: header (stamp: int32 sec, uint32 nanosec; string frame_id), string[] name, float64[]
    position (velocity and effort are not read). Alignment as in `cdr_layout`.
    """
    if msg[:2] != CDR_LE:
        return None
    n = len(msg)

    try:
        sec, nsec, length = struct.unpack_from("<iII", msg, 4)
        pos = 16 + length
        pos = _align(pos, 4)
        (count,) = struct.unpack_from("<I", msg, pos)
        pos += 4
        if count > n // 5:
            return None
        names = []
        for _ in range(count):
            pos = _align(pos, 4)
            (length,) = struct.unpack_from("<I", msg, pos)
            end = pos + 4 + length
            if length < 1 or end > n or msg[end - 1] != 0:
                return None
            names.append(msg[pos + 4:end - 1].decode())
            pos = end
        pos = _align(pos, 4)
        (m,) = struct.unpack_from("<I", msg, pos)
        pos = _align(pos + 4, 8) if m else pos + 4
        if pos + 8 * m > n:
            return None
        positions = list(struct.unpack_from(f"<{m}d", msg, pos))
    except (struct.error, UnicodeDecodeError):
        return None
    return sec * 1_000_000_000 + nsec, names, positions


def ros1_joint_state(msg: bytes) -> tuple[int, list[str], list[float]] | None:
    """A ROS 1 `sensor_msgs/JointState` as (stamp ns, names, positions), or None when it does not fit: as
    `joint_state` for CDR. Its fields: header (uint32 seq, time: uint32 sec, uint32 nsec; string frame_id), string[]
    name, float64[] position (velocity and effort are not read); no alignment, strings without NUL."""
    n = len(msg)
    try:
        sec, nsec, length = struct.unpack_from("<III", msg, 4)
        pos = 16 + length
        (count,) = struct.unpack_from("<I", msg, pos)
        pos += 4
        if count > n // 4:
            return None
        names = []
        for _ in range(count):
            (length,) = struct.unpack_from("<I", msg, pos)
            end = pos + 4 + length
            if end > n:
                return None
            names.append(msg[pos + 4:end].decode())
            pos = end
        (m,) = struct.unpack_from("<I", msg, pos)
        pos += 4
        if pos + 8 * m > n:
            return None
        positions = list(struct.unpack_from(f"<{m}d", msg, pos))
    except (struct.error, UnicodeDecodeError):
        return None
    return sec * 1_000_000_000 + nsec, names, positions
