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
_U32 = struct.Struct("<I")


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


@dataclass(frozen=True)
class _Wire:
    """What CDR (XCDR1, little-endian) and ROS 1's serialization differ in, for the messages read here.

    CDR: a 4-byte encapsulation header (its first two bytes say the byte order), then fields aligned to
    their size relative to the end of that header; a string is a uint32 length (with the NUL), its bytes
    and the NUL; a Header is time (int32 sec, uint32 nanosec), string frame_id. ROS 1: little-endian, no
    header and no alignment; a string is a uint32 length and its bytes (no NUL); a Header is uint32 seq,
    time (uint32 sec, uint32 nsec), string frame_id.
    """

    body: int  # where the fields start
    aligned: bool
    nul: bool  # a string ends with a NUL its length counts
    seq: int  # bytes before a Header's stamp
    header: struct.Struct  # a Header's stamp (sec, nanosec) and its frame_id's length
    shortest_transform: int  # bytes of the shortest TransformStamped: what a TFMessage's count may be at most
    shortest_string: int  # bytes of the shortest string: what a JointState's name count may be at most
    padding: int  # bytes that may follow the last field

    def align(self, pos: int, k: int) -> int:
        """`pos` rounded up to a multiple of `k` bytes after the body's start (CDR aligns to it; ROS 1 does not)."""
        return self.body + (pos - self.body + k - 1) // k * k if self.aligned else pos

    def strings(self, msg: bytes, pos: int, count: int) -> tuple[list[str], list[int], int]:
        """`count` strings one after the other from `pos` on (a string[], or one string): their texts, where each
        one's length starts, and where the last ends; ValueError if one runs past the message or lacks its NUL."""
        texts, starts = [], []
        n, body, aligned, nul = len(msg), self.body, self.aligned, self.nul
        unpack = _U32.unpack_from
        for _ in range(count):  # locals only: a joint state reads a string per joint
            if aligned:
                pos = body + (pos - body + 3) // 4 * 4
            (length,) = unpack(msg, pos)
            end = pos + 4 + length
            if end > n or (nul and (length < 1 or msg[end - 1] != 0)):
                raise ValueError("bad string")
            texts.append(msg[pos + 4:end - nul].decode())
            starts.append(pos)
            pos = end
        return texts, starts, pos


_CDR = _Wire(body=4, aligned=True, nul=True, seq=0, header=struct.Struct("<iII"), shortest_transform=60,
             shortest_string=5, padding=7)
_ROS1 = _Wire(body=0, aligned=False, nul=False, seq=4, header=struct.Struct("<III"), shortest_transform=76,
              shortest_string=4, padding=0)


def cdr_layout(schema: str, msg: bytes) -> Layout | None:
    """Parse one little-endian CDR message of a ROS pose schema into its layout (None if it does not fit)."""
    return _layout(_CDR, schema, msg)


def ros1_layout(schema: str, msg: bytes) -> Layout | None:
    """Parse one ROS 1 message of a ROS pose schema into its layout (None if it does not fit). The Header's seq is
    not part of the layout (it differs from message to message); the rest is as in `cdr_layout`."""
    return _layout(_ROS1, schema, msg)


def _layout(wire: _Wire, schema: str, msg: bytes) -> Layout | None:
    """One message's layout: where its stamps and doubles sit, and which bytes define it (counts, strings)."""
    fixed: list[range] = [range(0, 2)] if wire.body else []  # CDR's byte order
    layout = Layout(unsigned_sec=wire is _ROS1)
    n = len(msg)

    def string(pos: int) -> tuple[str, int]:
        (text,), (at,), end = wire.strings(msg, pos, 1)
        fixed.append(range(at, end))
        return text, end

    def stamped(pos: int, has_child: bool) -> int:
        stamp_at = wire.align(pos, 4) + wire.seq
        parent, pos = string(stamp_at + 8)
        child = None
        if has_child:
            child, pos = string(pos)
        pos = wire.align(pos, 8)
        if pos + 56 > n:
            raise ValueError("short")
        layout.items.append((stamp_at, parent, child, pos))
        return pos + 56

    try:
        if schema == ROS_TF:
            (count,) = struct.unpack_from("<I", msg, wire.body)
            fixed.append(range(wire.body, wire.body + 4))
            if count > n // wire.shortest_transform:
                return None
            pos = wire.body + 4
            for _ in range(count):
                pos = stamped(pos, True)
        else:
            pos = stamped(wire.body, schema == ROS_TRANSFORM)
    except (ValueError, struct.error):  # a UnicodeDecodeError is a ValueError
        return None
    if n - pos > wire.padding:  # more than alignment padding left: not the layout we know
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

    Its fields: header, string[] name, float64[] position (velocity and effort are not read).
    """
    return _joint_state(_CDR, msg) if msg[:2] == CDR_LE else None


def ros1_joint_state(msg: bytes) -> tuple[int, list[str], list[float]] | None:
    """A ROS 1 `sensor_msgs/JointState` as (stamp ns, names, positions), or None when it does not fit: as
    `joint_state` for CDR."""
    return _joint_state(_ROS1, msg)


def _joint_state(wire: _Wire, msg: bytes) -> tuple[int, list[str], list[float]] | None:
    n = len(msg)
    try:
        at = wire.body + wire.seq
        sec, nsec, length = wire.header.unpack_from(msg, at)
        pos = wire.align(at + 12 + length, 4)
        (count,) = _U32.unpack_from(msg, pos)
        pos += 4
        if count > n // wire.shortest_string:
            return None
        names, _, pos = wire.strings(msg, pos, count)
        pos = wire.align(pos, 4)
        (m,) = _U32.unpack_from(msg, pos)
        pos = wire.align(pos + 4, 8) if m else pos + 4
        if pos + 8 * m > n:
            return None
        positions = list(struct.unpack_from(f"<{m}d", msg, pos))
    except (ValueError, struct.error):  # a UnicodeDecodeError is a ValueError
        return None
    return sec * 1_000_000_000 + nsec, names, positions
