"""ROS bags as pose logs, behind the seam `McapScan` is: each input becomes the record stream the reader
decodes (Schema and Channel records, then `MessageBlock`s), so a bag is read by the same decoders as MCAP.

What an input is, is found from its first bytes, never from its name (`sources`):
- an MCAP file: `McapScan`;
- a ROS 1 bag (`#ROSBAG V2.0`), indexed or not, chunks uncompressed, bz2 or lz4: `Ros1BagScan`, a
  linear scan of its records (the messages of each chunk in time order);
- a ROS 2 bag directory (`metadata.yaml` and its storage files): with MCAP storage, its files
  (split by size or duration) are MCAP files, read by `McapScan` one after the other in the order
  of their start times, as one recording; with sqlite3 storage, or compressed, rosbags' reader
  (`Rosbag2Scan`). A file the metadata lists that is missing is an error naming it. Its
  `custom_data` is read as an MCAP metadata record (a `robot_description` or `urdf` key is the URDF);
- a single ROS 2 `.db3` file (sqlite3): rosbags' reader.
Anything else is an error saying what its first bytes show (`describe`).

Why a scan of its own for ROS 1 and not rosbags' `rosbag1.Reader`: that one refuses a bag without
index (a recorder that was killed: "Bag is not indexed, reindex before reading"), and it parses the
header of every message in Python; this scan reads a chunk's message headers with numpy when they
share one layout (as every writer writes them), as `McapScan` does. Measured on bench/bench_ground.py's
1M-transform log as a ROS 1 bag (docs/dependencies.md).
"""

from __future__ import annotations

import bz2
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Schema

from symbolctl.errors import PoseLogError
from symbolctl.logs.cdr import gather
from symbolctl.logs.mcap_scan import MAGIC, CorruptLog, McapScan, MessageBlock

ROS1_MAGIC = b"#ROSBAG V2.0\n"
ROS1_ANY = b"#ROSBAG V"
SQLITE_MAGIC = b"SQLite format 3\x00"
METADATA = "metadata.yaml"
_BLOCK_BYTES = 1 << 20  # messages of rosbags' reader batched like a chunk

# ROS 1 bag record opcodes (the `op` header field)
_MSG_DATA, _BAG_HEADER, _INDEX_DATA, _CHUNK, _CHUNK_INFO, _CONNECTION = 2, 3, 4, 5, 6, 7
_OP_NAMES = {2: "message data", 3: "bag header", 4: "index data", 5: "chunk", 6: "chunk info", 7: "connection"}


@dataclass(frozen=True)
class Source:
    """One thing to scan: an MCAP file, a ROS 1 bag, or a ROS 2 bag for rosbags' reader."""

    path: Path
    kind: str  # "mcap", "ros1" or "rosbag2"
    custom_data: tuple[tuple[str, str], ...] = ()  # a ROS 2 bag directory's metadata.yaml `custom_data`


def describe(first: bytes, path: Path | None = None) -> str:
    """What a file's first bytes (or a directory) show: "an MCAP file", "a ROS 1 bag", "sqlite3", …"""
    if path is not None and path.is_dir():
        if (path / METADATA).exists():
            return "a ROS 2 bag directory"
        if any(p.suffix in (".db3", ".mcap") for p in path.iterdir()):
            return "a ROS 2 bag directory without metadata.yaml"
        return "a directory (no metadata.yaml: not a ROS 2 bag)"
    if first.startswith(MAGIC):
        return "an MCAP file"
    if first.startswith(ROS1_ANY):
        return "a ROS 1 bag"
    if first.startswith(SQLITE_MAGIC):
        return "sqlite3"
    return "unknown"


def first_bytes(path: Path, n: int = 16) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read(n)
    except FileNotFoundError:
        raise PoseLogError(f"{path}: no such file") from None
    except OSError as exc:
        raise PoseLogError(f"{path}: cannot read: {exc.strerror or exc}") from None


def is_pose_log(path: Path) -> bool:
    """Whether `path` is a log `ground` reads (an MCAP file, a ROS 1 bag, a ROS 2 bag directory or `.db3`); any
    directory counts (reading it then says what it is)."""
    if path.is_dir():
        return True
    if not path.exists():
        return path.suffix.lower() in (".mcap", ".bag", ".db3")
    return describe(first_bytes(path)) in ("an MCAP file", "a ROS 1 bag", "sqlite3")


def size_of(path: Path) -> int:
    """Bytes to read (a directory: its files)."""
    try:
        return sum(p.stat().st_size for p in path.iterdir() if p.is_file()) if path.is_dir() else path.stat().st_size
    except OSError:
        return 0


def sources(path: Path) -> list[Source]:
    """What one input stands for, in time order; an input of no format read is an error saying what it is."""
    if path.is_dir():
        return _bag_directory(path)
    first = first_bytes(path)
    what = describe(first)
    if what == "an MCAP file":
        return [Source(path, "mcap")]
    if first.startswith(ROS1_MAGIC):
        return [Source(path, "ros1")]
    if what == "sqlite3":
        return [Source(path, "rosbag2")]
    if what == "a ROS 1 bag":
        version = first[len(ROS1_ANY):].split(b"\n")[0].decode("ascii", "replace")
        raise PoseLogError(f"{path}: a ROS 1 bag of format version {version}; only version 2.0 is read")
    raise PoseLogError(f"{path}: not an MCAP file, a ROS 1 bag or a ROS 2 bag: its first bytes {first!r} are "
                       "unknown")


def scan(source: Source) -> Any:
    """The scanner of a source: `records()`, `bytes_done` and `pending()`, as `McapScan`."""
    if source.kind == "mcap":
        return McapScan(source.path)
    if source.kind == "ros1":
        return Ros1BagScan(source.path)
    return Rosbag2Scan(source.path)


def _bag_directory(path: Path) -> list[Source]:
    """A ROS 2 bag directory: its MCAP files in the order of their start times, or the bag for rosbags' reader."""
    import yaml

    meta = path / METADATA
    if not meta.exists():
        raise PoseLogError(f"{path}: {describe(b'', path)}")
    try:
        doc = yaml.safe_load(meta.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        raise PoseLogError(f"{meta}{line}: not YAML: {getattr(exc, 'problem', None) or exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PoseLogError(f"{meta}: cannot read: {exc}") from None
    info = doc.get("rosbag2_bagfile_information") if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise PoseLogError(f"{meta}: no rosbag2_bagfile_information: not a ROS 2 bag's metadata")
    names = info.get("relative_file_paths")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise PoseLogError(f"{meta}: relative_file_paths must list the bag's storage files")
    files = [path / Path(n).name for n in names]  # rosbag2 before version 4 wrote paths with the directory
    missing = [f for f in files if not f.exists()]
    if missing:
        raise PoseLogError(f"{path}: {missing[0].name} is missing: {METADATA} lists {len(files)} storage "
                           f"file{'s' if len(files) > 1 else ''} ({', '.join(f.name for f in files)})")
    custom = info.get("custom_data")
    custom_data = tuple((str(k), str(v)) for k, v in custom.items()) if isinstance(custom, dict) else ()
    compressed = str(info.get("compression_mode") or "").lower() not in ("", "none")
    storage = info.get("storage_identifier")
    expected = {"mcap": "an MCAP file", "sqlite3": "sqlite3"}.get(storage) if not compressed else None
    for f in files:
        found = describe(first_bytes(f))
        if expected is not None and found != expected:
            raise PoseLogError(f"{f}: {METADATA} says {storage} storage, but the file is {found}")
    if storage != "mcap" or compressed:
        return [Source(path, "rosbag2", custom_data)]
    starts = {}
    for entry in info.get("files") or []:  # per-file start times (rosbag2 metadata version 5 on)
        try:
            starts[Path(entry["path"]).name] = int(entry["starting_time"]["nanoseconds_since_epoch"])
        except (KeyError, TypeError, ValueError):
            continue
    order = sorted(range(len(files)), key=lambda i: (starts.get(files[i].name, 0), i))
    # The custom data once, with the first file (a URDF in it is known before the first joint state).
    return [Source(files[i], "mcap", custom_data if k == 0 else ()) for k, i in enumerate(order)]


# ROS 1 -------------------------------------------------------------------------------------------------------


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
        try:
            f = open(self.path, "rb")
        except OSError as exc:
            raise PoseLogError(f"{self.path}: cannot read: {exc.strerror or exc}") from None
        with f:
            size = os.fstat(f.fileno()).st_size
            if f.read(len(ROS1_MAGIC)) != ROS1_MAGIC:
                raise PoseLogError(f"{self.path}: not a ROS 1 bag of format version 2.0")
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
        try:
            if compression == "none":
                out = body
            elif compression == "bz2":
                out = bz2.decompress(body)
            elif compression == "lz4":
                import lz4.frame
                out = lz4.frame.decompress(body)
            else:
                raise PoseLogError(f"{where} uses unsupported compression {compression!r} (none, bz2, lz4 are read)")
        except PoseLogError:
            raise
        except Exception as exc:
            raise CorruptLog(f"{where} cannot be decompressed ({exc})") from None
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


# ROS 2 through rosbags ------------------------------------------------------------------------------------------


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
