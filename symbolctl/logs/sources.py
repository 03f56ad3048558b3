"""What each input of `ground` is, and the scan that reads it: each becomes the record stream the reader decodes
(Schema and Channel records, then `MessageBlock`s: `symbolctl.logs.scanning`), so a bag is read by the same
decoders as MCAP.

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
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from symbolctl.errors import PoseLogError
from symbolctl.logs.mcap_scan import MAGIC, McapScan
from symbolctl.logs.ros1_bag import ROS1_MAGIC, Ros1BagScan
from symbolctl.logs.rosbag2 import Rosbag2Scan
from symbolctl.logs.scanning import LogScan, cannot_read

ROS1_ANY = b"#ROSBAG V"
SQLITE_MAGIC = b"SQLite format 3\x00"
METADATA = "metadata.yaml"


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
    except OSError as exc:
        raise cannot_read(path, exc) from None


def is_pose_log(path: Path) -> bool:
    """Whether `path` is a log `ground` reads (an MCAP file, a ROS 1 bag, a ROS 2 bag directory or `.db3`); any
    directory counts (reading it then says what it is)."""
    if path.is_dir():
        return True
    if not path.exists():
        return path.suffix.lower() in (".mcap", ".bag", ".db3")
    return describe(first_bytes(path)) in ("an MCAP file", "a ROS 1 bag", "sqlite3")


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


def scan(source: Source) -> LogScan:
    """The scan that reads a source."""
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
