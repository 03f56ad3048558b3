"""The MCAP container, scanned record by record: schema and channel records, and each chunk's message records.

The file is always read by a linear scan (record after record), so an MCAP without index or
summary (a crashed recorder) reads the same as a finished one; a file that ends early, or a
record whose length runs past the end of the file or of its chunk, is a `CorruptLog` naming the
byte offset.

Why not mcap's own `StreamReader`: it parses every record in Python, the MessageIndex records
too (two `read8` calls per message), where this scan skips what it does not read and hands each
chunk's message records to numpy as offsets. On bench/bench_ground.py's 1M-transform log
(22.6 MB), iterating `StreamReader(f, emit_chunks=True).records` alone took 0.30, 0.35 and 0.60 s
beside 3.37, 4.13 and 6.29 s for the whole `ground_log` (medians of 5, 9 and 5 runs of both in
one process, on a shared machine under varying load): 8 to 10 % of the grounding time added
before a chunk is even decompressed, which would take bench/bench_ground.py below its ratio
against the decode loop. Nor does it check a record's length before reading it or say at which
byte a file ends early, which the errors above and `--recover` need.
"""

from __future__ import annotations

import struct
from collections.abc import Generator, Iterator
from pathlib import Path
from typing import BinaryIO

import numpy as np
from isal.isal_zlib import crc32  # zlib's CRC-32 with ISA-L's SIMD: 5x zlib.crc32 here
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Metadata, Schema

from symbolctl.errors import PoseLogError
from symbolctl.logs.cdr import gather
from symbolctl.logs.scanning import CorruptLog, MessageBlock, decompress, open_log

MAGIC = b"\x89MCAP0\r\n"
"""The bytes every MCAP file starts (and ends) with."""

_RECORD = struct.Struct("<BQ")  # opcode u8, length u64
_MESSAGE_HEADER = 22  # channel u16, sequence u32, log_time u64, publish_time u64
_LOOSE_FLUSH = 1 << 20  # bytes of Message records outside chunks batched like a chunk
_CODECS = {"": None, "zstd": "zstd", "lz4": "lz4"}  # a chunk's compression → `decompress`'s codec


def record_name(opcode: int) -> str:
    """An opcode as the MCAP specification names its record (`MessageIndex`, `DataEnd`)."""
    try:
        return Opcode(opcode).name.title().replace("_", "")
    except ValueError:
        return f"opcode {opcode:#x}"


class McapScan:
    """A linear scan of one MCAP file: `records()` yields its Schema, Channel, Attachment and Metadata
    records and its `MessageBlock`s.

    `bytes_done` counts the bytes scanned so far. On a `CorruptLog`, `pending()` gives the Message
    records outside chunks read before the corruption (everything before it is usable).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.bytes_done = 0
        self._loose = bytearray()

    def records(self) -> Iterator[Schema | Channel | Attachment | Metadata | MessageBlock]:
        f, size = open_log(self.path, MAGIC, "not an MCAP file (it does not start with the MCAP magic bytes)")
        with f:
            offset = len(MAGIC)
            while True:
                head = f.read(9)
                if not head:
                    raise CorruptLog(f"{self.path}: truncated at byte {offset}: the file ends without a "
                                     "footer (the recorder did not finish)")
                if len(head) < 9:
                    raise CorruptLog(f"{self.path}: truncated at byte {offset + len(head)}: a record "
                                     f"header starting at byte {offset} is cut off")
                opcode, length = _RECORD.unpack(head)
                left = size - offset - 9
                if length > left:  # checked before reading: garbage after the magic claims exabytes
                    raise CorruptLog(f"{self.path}: truncated at byte {size}: the {record_name(opcode)} record "
                                     f"starting at byte {offset} needs {length} bytes, {max(left, 0)} are left")
                body = f.read(length)
                if opcode == Opcode.CHUNK:
                    if self._loose:
                        yield self._flush_loose()
                    data, start_ns, where = self._chunk(body, offset)
                    for item in chunk_records(data, start_ns, where, _indexed_offsets(f, size)):
                        if isinstance(item, MessageBlock):  # the chunk's last item
                            self.bytes_done += 9 + length
                        yield item
                else:
                    self.bytes_done += 9 + length
                    if opcode == Opcode.MESSAGE:
                        self._loose += head + body
                        if len(self._loose) > _LOOSE_FLUSH:
                            yield self._flush_loose()
                    elif opcode == Opcode.SCHEMA or opcode == Opcode.CHANNEL:
                        yield _definition(opcode, body, 0, f"{self.path}: the record at byte {offset}")
                    elif opcode == Opcode.ATTACHMENT or opcode == Opcode.METADATA:
                        yield _attachment_or_metadata(opcode, body, f"{self.path}: the record at byte {offset}")
                    elif opcode in (Opcode.FOOTER, Opcode.DATA_END):
                        break
                offset += 9 + length
        if self._loose:
            yield self._flush_loose()

    def pending(self) -> MessageBlock | None:
        """The Message records outside chunks not yet yielded (after a `CorruptLog`), or None."""
        return self._flush_loose() if self._loose else None

    def _flush_loose(self) -> MessageBlock:
        data = bytes(self._loose)
        self._loose.clear()
        (block,) = chunk_records(data, None, f"{self.path}: the messages outside chunks")  # only Message records
        return block  # type: ignore[return-value]

    def _chunk(self, body: bytes, offset: int) -> tuple[bytes, int, str]:
        """A Chunk record's decompressed records, its first log time, and where it is (for errors)."""
        try:
            start, end, size, crc, clen = struct.unpack_from("<QQQII", body, 0)
            compression = body[32:32 + clen].decode()
            (rlen,) = struct.unpack_from("<Q", body, 32 + clen)
        except (struct.error, UnicodeDecodeError):
            raise CorruptLog(f"{self.path}: the chunk at byte {offset} has a corrupt header") from None
        if 40 + clen + rlen > len(body):
            raise CorruptLog(f"{self.path}: the chunk at byte {offset} is corrupt (its records run past its end)")
        records = body[40 + clen:40 + clen + rlen]
        where = f"{self.path}: the chunk at byte {offset} (log times {start}..{end} ns)"
        if compression not in _CODECS:
            raise PoseLogError(f"{where} uses unsupported compression {compression!r}")
        data = decompress(records, _CODECS[compression], where, size)
        if len(data) != size or (crc and crc32(data) != crc):
            raise CorruptLog(f"{where} is corrupt (size or CRC mismatch)")
        return data, start, where


def chunk_records(data: bytes, chunk_start_ns: int | None, where: str,
                   indexed: np.ndarray | None = None) -> Iterator[Schema | Channel | MessageBlock]:
    """The Schema and Channel records of a chunk's records, in order, then its Message records as one block.

    `indexed`: the message offsets the chunk's MessageIndex records give, if any. When they are exactly the
    records a walk from the chunk's start finds (every one a Message record, each ending where the next
    starts, the last at the chunk's end), they are used as they are, with no Python loop over the records;
    otherwise (other records among them, an index that misses a message or is wrong, a corrupt chunk) the
    records are walked one by one, and errors are found as without an index.
    """
    found = None if indexed is None else _indexed_records(data, indexed)
    if found is None:
        found = yield from walk_records(data, where)
    off, lengths = found
    if not len(off):
        empty = np.zeros(0, np.int64)
        yield MessageBlock(data, empty, empty, np.zeros(0, np.uint16), empty, chunk_start_ns, where)
        return
    buf = np.frombuffer(data, np.uint8)
    channel = gather(buf, off, 0, 2).view("<u2")[:, 0]
    log_ns = gather(buf, off, 6, 8).view("<u8")[:, 0].astype(np.int64)
    yield MessageBlock(data, off + _MESSAGE_HEADER, lengths - _MESSAGE_HEADER, channel, log_ns, chunk_start_ns, where)


def _indexed_offsets(f: BinaryIO, size: int) -> np.ndarray | None:
    """The message offsets (sorted) the MessageIndex records right after a chunk give; None without one.

    Read ahead, and the file's position put back: the scan reads (and checks) these records again as it
    always has, so a broken one here only means no offsets.
    """
    back = f.tell()
    parts = []
    try:
        while True:
            head = f.read(9)
            if len(head) < 9:
                break
            opcode, length = _RECORD.unpack(head)
            if opcode != Opcode.MESSAGE_INDEX or length > size - f.tell():
                break
            body = f.read(length)
            if len(body) < 6:
                break
            (records,) = struct.unpack_from("<I", body, 2)  # after the channel id: (log time, offset) u64 pairs
            if 6 + records > len(body) or records % 16:
                break
            parts.append(np.frombuffer(body, "<u8", count=records // 8, offset=6)[1::2])
    finally:
        f.seek(back)
    return np.sort(np.concatenate(parts)) if parts else None


def _indexed_records(data: bytes, off: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Message records at `off` (body offsets and lengths), if they are the whole of `data`; else None."""
    n = len(data)
    if n < 9 or not len(off) or off[0] != 0 or off[-1] > n - 9:
        return None
    buf = np.frombuffer(data, np.uint8)
    length = gather(buf, off.astype(np.int64), 1, 8).view("<u8")[:, 0]
    if length.max() > n or length.min() < _MESSAGE_HEADER or not (buf[off] == Opcode.MESSAGE).all():
        return None
    ends = off + 9 + length  # no overflow: both are at most the chunk's length
    if ends[-1] != n or not (ends[:-1] == off[1:]).all():
        return None
    return off.astype(np.int64) + 9, length.astype(np.int64)


def walk_records(data: bytes, where: str) -> Generator[Schema | Channel, None, tuple[np.ndarray, np.ndarray]]:
    """Record by record: yield the Schema and Channel records; return the Message records' body offsets and
    lengths (what `chunk_records` does when a chunk's MessageIndex records do not give them)."""
    unpack = _RECORD.unpack_from
    n = len(data)
    pos = 0
    offsets: list[int] = []
    lengths: list[int] = []
    append_offset, append_length = offsets.append, lengths.append
    while pos + 9 <= n:
        opcode, length = unpack(data, pos)
        if pos + 9 + length > n:
            break
        if opcode == Opcode.MESSAGE:
            if length < _MESSAGE_HEADER:
                raise CorruptLog(f"{where} is corrupt: a message record of {length} bytes is shorter than "
                                 "a message header")
            append_offset(pos + 9)
            append_length(length)
        elif opcode == Opcode.SCHEMA or opcode == Opcode.CHANNEL:
            yield _definition(opcode, data, pos + 9, where)
        pos += 9 + length
    if pos != n:
        raise CorruptLog(f"{where} is corrupt: its last record runs past its end")
    return np.asarray(offsets, np.int64), np.asarray(lengths, np.int64)


def _string(data: bytes, pos: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", data, pos)
    return bytes(data[pos + 4:pos + 4 + n]).decode(), pos + 4 + n


def _attachment_or_metadata(opcode: int, body: bytes, where: str) -> Attachment | Metadata:
    """An Attachment or Metadata record, parsed by mcap's own record reader."""
    import io

    from mcap.data_stream import ReadDataStream

    try:
        stream = ReadDataStream(io.BytesIO(body))
        return Attachment.read(stream) if opcode == Opcode.ATTACHMENT else Metadata.read(stream)
    except Exception:  # mcap's reader on a corrupt record: struct, decode or length errors
        raise CorruptLog(f"{where}: a {record_name(opcode)} record is corrupt") from None


def _definition(opcode: int, data: bytes, pos: int, where: str) -> Schema | Channel:
    """A Schema or Channel record's fields (a channel's metadata is not read)."""
    try:
        if opcode == Opcode.SCHEMA:
            (sid,) = struct.unpack_from("<H", data, pos)
            name, pos = _string(data, pos + 2)
            encoding, pos = _string(data, pos)
            (n,) = struct.unpack_from("<I", data, pos)
            return Schema(id=sid, name=name, encoding=encoding, data=bytes(data[pos + 4:pos + 4 + n]))
        cid, sid = struct.unpack_from("<HH", data, pos)
        topic, pos = _string(data, pos + 4)
        encoding, pos = _string(data, pos)
    except (struct.error, UnicodeDecodeError):
        raise CorruptLog(f"{where}: a {record_name(opcode)} record is corrupt") from None
    return Channel(id=cid, topic=topic, message_encoding=encoding, metadata={}, schema_id=sid)
