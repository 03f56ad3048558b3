"""What every scan of a log container shares: the `MessageBlock`s it yields, `CorruptLog`, opening its file, and
decompressing its chunks.

A scan (`McapScan`, `Ros1BagScan`, `Rosbag2Scan`) is a `LogScan`: its records are mcap's Schema and
Channel records whatever the container (an MCAP file's Attachment and Metadata records too), and
`MessageBlock`s.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, Protocol

import numpy as np
from mcap.records import Attachment, Channel, Metadata, Schema

from symbolctl.errors import PoseLogError


class CorruptLog(Exception):
    """The file ends early or a record is corrupt: `message` names where."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


@dataclass
class MessageBlock:
    """The Message records of one chunk (or of a run outside chunks), as arrays over the chunk's bytes.

    Attributes:
        data: the records' bytes (a decompressed chunk).
        start: where each message's data starts in `data`.
        length: each message's data length.
        channel: each message's channel id.
        log_ns: each message's log time.
        chunk_start_ns: the chunk's first log time from its header (None outside chunks).
        where: the file and chunk, for errors.
    """

    data: bytes
    start: np.ndarray
    length: np.ndarray
    channel: np.ndarray
    log_ns: np.ndarray
    chunk_start_ns: int | None
    where: str

    def __len__(self) -> int:
        return len(self.start)


class LogScan(Protocol):
    """One input's records, in file order; `bytes_done`, the bytes scanned so far; after a `CorruptLog`, `pending()`
    gives the messages read before the corruption and not yet yielded (everything before it is usable), or None."""

    bytes_done: int

    def records(self) -> Iterator[Schema | Channel | Attachment | Metadata | MessageBlock]: ...

    def pending(self) -> MessageBlock | None: ...


def cannot_read(path: Path, exc: OSError) -> PoseLogError:
    """An input the file system will not give, in one line (a missing one says so)."""
    if isinstance(exc, FileNotFoundError):
        return PoseLogError(f"{path}: no such file")
    return PoseLogError(f"{path}: cannot read: {exc.strerror or exc}")


def open_log(path: Path, magic: bytes, not_it: str) -> tuple[BinaryIO, int]:
    """A log file opened, and its size, once its first bytes are `magic` (else an error: `path: not_it`)."""
    try:
        f = open(path, "rb")
    except OSError as exc:
        raise cannot_read(path, exc) from None
    if f.read(len(magic)) != magic:
        f.close()
        raise PoseLogError(f"{path}: {not_it}")
    return f, os.fstat(f.fileno()).st_size


def decompress(data: bytes, codec: str | None, where: str, size: int | None = None) -> bytes:
    """A chunk's bytes decompressed by `codec` ("zstd", "lz4", "bz2"; None: stored as they are); `size`, its
    decompressed size if known (zstd needs it). Bytes the codec cannot decompress are a `CorruptLog`."""
    if codec is None:
        return data
    try:
        if codec == "zstd":
            import zstandard
            return zstandard.ZstdDecompressor().decompress(data, max_output_size=size or 0)
        if codec == "lz4":
            import lz4.frame
            return lz4.frame.decompress(data)
        import bz2
        return bz2.decompress(data)
    except Exception as exc:  # each codec's own errors, on the file's bytes
        raise CorruptLog(f"{where} cannot be decompressed ({exc})") from None


def size_of(path: Path) -> int:
    """Bytes to read (a directory: its files)."""
    try:
        return sum(p.stat().st_size for p in path.iterdir() if p.is_file()) if path.is_dir() else path.stat().st_size
    except OSError:
        return 0
