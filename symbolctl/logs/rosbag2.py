"""ROS 2 bags that rosbags reads (sqlite3 storage, a single `.db3`, or compressed), as the records `McapScan`
yields: each connection as a Schema and a Channel record, then the messages in blocks of about a MiB."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Schema

from symbolctl.errors import PoseLogError
from symbolctl.logs.scanning import CorruptLog, MessageBlock, size_of

_BLOCK_BYTES = 1 << 20  # messages of rosbags' reader batched like a chunk


class Rosbag2Scan:
    """A ROS 2 bag read by rosbags (sqlite3 storage, a single `.db3`, or compressed): its connections as Schema
    and Channel records (a type's definition, when the bag has none, from rosbags' ROS 2 type store), then its
    messages in blocks."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.bytes_done = 0
        self._size = size_of(path)

    def pending(self) -> MessageBlock | None:
        return None

    def records(self) -> Iterator[Schema | Channel | MessageBlock]:
        from rosbags.rosbag2 import Reader

        try:
            reader = Reader(self.path)
            reader.open()
        except Exception as exc:  # rosbags' errors, sqlite3's and the file system's: each the file's
            what = "sqlite3, but not" if self.path.is_file() else "not"
            raise PoseLogError(f"{self.path}: {what} a ROS 2 bag that can be read ({_first(exc)})") from None
        try:
            yield from self._records(reader)
        except (PoseLogError, CorruptLog):  # already say which file and what: as they are
            raise
        except Exception as exc:
            raise CorruptLog(f"{self.path}: the ROS 2 bag is corrupt: {_first(exc)}") from None
        finally:
            reader.close()

    def _records(self, reader: Any) -> Iterator[Schema | Channel | MessageBlock]:
        for conn in reader.connections:
            yield Schema(id=conn.id, name=conn.msgtype, encoding="ros2msg", data=_ros2_definition(conn))
            encoding = getattr(conn.ext, "serialization_format", "cdr")
            yield Channel(id=conn.id, topic=conn.topic, message_encoding=encoding, metadata={}, schema_id=conn.id)
        total = max(reader.message_count, 1)
        count = 0
        parts: list[bytes] = []
        ids: list[int] = []
        times: list[int] = []
        size = 0
        for conn, t, raw in reader.messages():
            parts.append(raw)
            ids.append(conn.id)
            times.append(t)
            size += len(raw)
            if size >= _BLOCK_BYTES:
                count += len(ids)
                yield _block(parts, ids, times, f"{self.path}: messages {count - len(ids)}..{count}")
                self.bytes_done = self._size * min(count, total) // total
                parts, ids, times, size = [], [], [], 0
        if ids:
            count += len(ids)
            yield _block(parts, ids, times, f"{self.path}: messages {count - len(ids)}..{count}")
        self.bytes_done = self._size


def _block(parts: list[bytes], ids: list[int], times: list[int], where: str) -> MessageBlock:
    length = np.fromiter((len(p) for p in parts), np.int64, len(parts))
    start = np.zeros(len(parts), np.int64)
    np.cumsum(length[:-1], out=start[1:])
    log_ns = np.asarray(times, np.int64)
    return MessageBlock(b"".join(parts), start, length, np.asarray(ids, np.int64), log_ns, int(log_ns.min()), where)


def _ros2_definition(conn: Any) -> bytes:
    """A connection's message definition (`ros2msg`): the bag's, else rosbags' ROS 2 type store's (sqlite3
    bags before Iron hold none), else none (a pose topic's decoder then says its schema cannot be parsed)."""
    from rosbags.interfaces import MessageDefinitionFormat

    if conn.msgdef.format == MessageDefinitionFormat.MSG and conn.msgdef.data:
        return conn.msgdef.data.encode()
    from rosbags.typesys import Stores, get_typestore

    try:
        return get_typestore(Stores.ROS2_HUMBLE).generate_msgdef(conn.msgtype, ros_version=2)[0].encode()
    except Exception:  # a type the store does not know: not one `ground` reads
        return b""


def _first(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0][:200] if lines else type(exc).__name__
