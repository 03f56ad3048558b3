"""ROS 1 bags (format 2.0), scanned record by record into the records `McapScan` yields: each connection as a
Schema and a Channel record, each chunk's messages as a `MessageBlock`, in time order.

Why a scan of its own for ROS 1 and not rosbags' `rosbag1.Reader`: that one refuses a bag without
index (a recorder that was killed: "Bag is not indexed, reindex before reading"), and it parses the
header of every message in Python; this scan reads a chunk's message headers with numpy when they
share one layout (as every writer writes them), as `McapScan` does. Measured on bench/bench_ground.py's
1M-transform log as a ROS 1 bag (docs/dependencies.md).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from mcap.records import Channel, Schema

from symbolctl.errors import PoseLogError
from symbolctl.logs.cdr import gather
from symbolctl.logs.scanning import CorruptLog, MessageBlock, decompress, open_log

ROS1_MAGIC = b"#ROSBAG V2.0\n"
"""The first line of a ROS 1 bag of format version 2.0."""

# ROS 1 bag record opcodes (the `op` header field)
_MSG_DATA, _BAG_HEADER, _INDEX_DATA, _CHUNK, _CHUNK_INFO, _CONNECTION = 2, 3, 4, 5, 6, 7
_CODECS = {"none": None, "bz2": "bz2", "lz4": "lz4"}  # a chunk's compression → `decompress`'s codec


def _fields(data: bytes, pos: int, end: int, where: str) -> dict[bytes, bytes]:
    """A ROS 1 record header's fields (`name=value`, each after its uint32 length)."""
    out = {}
    while pos < end:
        if pos + 4 > end:
            raise CorruptLog(f"{where}: a record header is corrupt")
        (n,) = struct.unpack_from("<I", data, pos)
        pos += 4
        if pos + n > end:
            raise CorruptLog(f"{where}: a record header is corrupt")
        name, sep, value = bytes(data[pos:pos + n]).partition(b"=")
        if not sep:
            raise CorruptLog(f"{where}: a record header field has no '='")
        out[name] = value
        pos += n
    return out


def _u32(fields: dict[bytes, bytes], name: bytes, where: str) -> int:
    value = fields.get(name)
    if value is None or len(value) != 4:
        raise CorruptLog(f"{where}: a record has no 4-byte {name.decode()!r} field")
    return struct.unpack("<I", value)[0]


def _text(value: bytes | None) -> str:
    return (value or b"").decode("utf-8", "replace")


class Ros1BagScan:
    """A linear scan of a ROS 1 bag (format 2.0): its connections as Schema and Channel records, then each chunk's
    messages as a `MessageBlock` in time order (the index is not needed, so a bag without one reads the same)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.bytes_done = 0
        self._template: tuple[bytes, np.ndarray, int, int] | None = None  # a message header's layout

    def pending(self) -> MessageBlock | None:
        return None

    def records(self) -> Iterator[Schema | Channel | MessageBlock]:
        f, size = open_log(self.path, ROS1_MAGIC, "not a ROS 1 bag of format version 2.0")
        with f:
            pos = len(ROS1_MAGIC)
            truncated = f"{self.path}: truncated at byte {size}:"
            while pos < size:  # record by record, each chunk read (and decompressed) alone: memory stays flat
                head = f.read(4)
                if len(head) < 4:
                    raise CorruptLog(f"{truncated} a record header starting at byte {pos} is cut off")
                (hl,) = struct.unpack("<I", head)
                if pos + 8 + hl > size:
                    raise CorruptLog(f"{truncated} the record starting at byte {pos} needs {hl + 8} bytes or more, "
                                     f"{size - pos} are left")
                header = f.read(hl)
                (dl,) = struct.unpack("<I", f.read(4))
                end = pos + 8 + hl + dl
                if end > size:
                    raise CorruptLog(f"{truncated} the record starting at byte {pos} needs {end - pos} bytes, "
                                     f"{size - pos} are left")
                where = f"{self.path}: the record at byte {pos}"
                fields = _fields(header, 0, hl, where)
                op = fields.get(b"op", b"\x00")[0]
                if op not in (_CHUNK, _CONNECTION, _MSG_DATA):  # the index, the bag header: not needed
                    f.seek(dl, os.SEEK_CUR)
                    self.bytes_done = pos = end
                    continue
                body = f.read(dl)
                self.bytes_done = pos = end  # before the chunk's block is yielded, as `McapScan` counts
                if op == _CHUNK:
                    where = f"{self.path}: the chunk at byte {end - 8 - hl - dl}"
                    yield from self._chunk(self._decompress(fields, body, where), where)
                elif op == _CONNECTION:
                    yield from self._connection(fields, body, 0, dl, where)
                else:  # a message outside chunks (no writer does this, but the format allows it)
                    yield from self._chunk(head + header + struct.pack("<I", dl) + body, where)

    def _decompress(self, fields: dict[bytes, bytes], body: bytes, where: str) -> bytes:
        compression = _text(fields.get(b"compression"))
        if compression not in _CODECS:
            raise PoseLogError(f"{where} uses unsupported compression {compression!r} (none, bz2, lz4 are read)")
        out = decompress(body, _CODECS[compression], where)
        size = fields.get(b"size")
        if size is not None and len(size) == 4 and struct.unpack("<I", size)[0] != len(out):
            raise CorruptLog(f"{where} is corrupt (its size does not match)")
        return out

    def _connection(self, fields: dict[bytes, bytes], data: bytes, data_at: int, end: int,
                    where: str) -> Iterator[Schema | Channel]:
        conn = _u32(fields, b"conn", where)
        info = _fields(data, data_at, end, where)
        topic = _text(fields.get(b"topic") or info.get(b"topic"))
        yield Schema(id=conn + 1, name=_text(info.get(b"type")), encoding="ros1msg",
                     data=info.get(b"message_definition", b""))
        yield Channel(id=conn, topic=topic, message_encoding="ros1", metadata={}, schema_id=conn + 1)

    def _chunk(self, data: bytes, where: str) -> Iterator[Schema | Channel | MessageBlock]:
        """A chunk's connection records, then its messages as one block, in time order."""
        n = len(data)
        pos = 0
        at: list[int] = []
        header_len: list[int] = []
        data_len: list[int] = []
        unpack = struct.unpack_from
        while pos < n:  # record by record: only the two lengths; the message headers are read below
            if pos + 4 > n:
                raise CorruptLog(f"{where} is corrupt: its last record runs past its end")
            (hl,) = unpack("<I", data, pos)
            if pos + 8 + hl > n:
                raise CorruptLog(f"{where} is corrupt: its last record runs past its end")
            (dl,) = unpack("<I", data, pos + 4 + hl)
            if pos + 8 + hl + dl > n:
                raise CorruptLog(f"{where} is corrupt: its last record runs past its end")
            at.append(pos)
            header_len.append(hl)
            data_len.append(dl)
            pos += 8 + hl + dl
        pos_a = np.asarray(at, np.int64)
        hl_a = np.asarray(header_len, np.int64)
        dl_a = np.asarray(data_len, np.int64)
        conn = np.full(len(at), -1, np.int64)
        sec = np.zeros(len(at), np.int64)
        nsec = np.zeros(len(at), np.int64)
        done = np.zeros(len(at), bool)
        buf = np.frombuffer(data, np.uint8)
        if self._template is None:
            self._learn_template(data, pos_a, hl_a, where)
        if self._template is not None:  # every message header of the writer's layout, read at once
            template, varies, conn_at, time_at = self._template
            rows = np.flatnonzero(hl_a == len(template))
            if len(rows):
                headers = gather(buf, pos_a[rows] + 4, 0, len(template))
                same = np.all(headers[:, ~varies] == np.frombuffer(template, np.uint8)[~varies], axis=1)
                rows, headers = rows[same], headers[same]
                conn[rows] = headers[:, conn_at:conn_at + 4].copy().view("<u4")[:, 0]
                stamp = headers[:, time_at:time_at + 8].copy().view("<u4")
                sec[rows], nsec[rows] = stamp[:, 0], stamp[:, 1]
                done[rows] = True
        for i in np.flatnonzero(~done).tolist():  # other records (connections), or other header layouts
            p = int(pos_a[i])
            fields = _fields(data, p + 4, p + 4 + int(hl_a[i]), where)
            op = fields.get(b"op", b"\x00")[0]
            if op == _CONNECTION:
                yield from self._connection(fields, data, p + 8 + int(hl_a[i]), p + 8 + int(hl_a[i] + dl_a[i]),
                                            where)
            elif op == _MSG_DATA:
                conn[i] = _u32(fields, b"conn", where)
                t = fields.get(b"time", b"")
                if len(t) != 8:
                    raise CorruptLog(f"{where}: a message has no 8-byte 'time' field")
                sec[i], nsec[i] = struct.unpack("<II", t)
        msg = np.flatnonzero(conn >= 0)
        log_ns = sec[msg] * 1_000_000_000 + nsec[msg]
        order = np.argsort(log_ns, kind="stable")  # as rosbag play and rosbags' reader: in time order
        msg, log_ns = msg[order], log_ns[order]
        start = pos_a[msg] + 8 + hl_a[msg]
        yield MessageBlock(data, start, dl_a[msg], conn[msg], log_ns,
                           int(log_ns.min()) if len(log_ns) else None, where)

    def _learn_template(self, data: bytes, pos: np.ndarray, hl: np.ndarray, where: str) -> None:
        """The layout of the first message header with op, conn and time fields alone: its bytes, which of them
        vary (the values of conn and time), and where those values are."""
        for p, h in zip(pos.tolist(), hl.tolist()):
            fields = _fields(data, p + 4, p + 4 + h, where)
            if fields.get(b"op") != bytes([_MSG_DATA]) or set(fields) != {b"op", b"conn", b"time"}:
                continue
            header = bytes(data[p + 4:p + 4 + h])
            varies = np.zeros(h, bool)
            offsets = {}
            q = 0
            while q < h:
                (k,) = struct.unpack_from("<I", header, q)
                name = header[q + 4:q + 4 + k].partition(b"=")[0]
                value_at = q + 4 + len(name) + 1
                offsets[name] = value_at
                if name != b"op":
                    varies[value_at:q + 4 + k] = True
                q += 4 + k
            if len(fields[b"conn"]) == 4 and len(fields[b"time"]) == 8:
                self._template = (header, varies, offsets[b"conn"], offsets[b"time"])
            return
