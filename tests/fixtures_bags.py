"""Bags written by rosbags' writers, converted from an MCAP recording (CDR, as the simulator and Ros2Log write
them): a ROS 2 bag (sqlite3 or MCAP storage, split into several files as rosbag2 splits), a single `.db3`, and a
ROS 1 bag (messages re-serialised by genpy, mcap-ros1-support's vendored ROS 1 library, with ROS 1's types)."""

from __future__ import annotations

import io
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from fixtures_mcap import ROS1_TYPES, Ros1Log, ros1_message_classes

ROS1_TYPE_OF = {"tf2_msgs/msg/TFMessage": "tf2_msgs/TFMessage", "std_msgs/msg/String": "std_msgs/String",
                "geometry_msgs/msg/PoseStamped": "geometry_msgs/PoseStamped",
                "sensor_msgs/msg/JointState": "sensor_msgs/JointState"}


def _mcap_messages(src: Path) -> list[tuple[str, str, bytes, int, int]]:
    """(topic, schema name, schema text, log time, CDR bytes) of every message, in log time order."""
    from mcap.reader import make_reader
    out = []
    with open(src, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            out.append((channel.topic, schema.name, schema.data, message.log_time, message.data))
    return out


def ros2_bag(src: Path, dst: Path, storage: str = "sqlite3", split: int = 1,
             custom_data: dict[str, str] | None = None) -> Path:
    """The MCAP `src` as a ROS 2 bag directory `dst` (rosbags' writer), its messages copied as they are; with
    `split` > 1 written as that many bags of consecutive messages, merged into one directory with one
    metadata.yaml listing every file, as rosbag2 writes a bag split by size; `custom_data` into its metadata."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    messages = _mcap_messages(src)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    per = -(-len(messages) // split)
    parts = []
    for k in range(split):
        part = dst.parent / f"{dst.name}.part{k}"
        with Writer(part, version=9, storage_plugin=plugin) as w:
            conns: dict[str, Any] = {}
            # Every part has every topic (rosbag2 registers each topic in each file it opens).
            for topic, name, text, _, _ in messages:
                if topic not in conns:
                    conns[topic] = w.add_connection(topic, name, msgdef=text.decode(), rihs01="RIHS01_" + "0" * 64)
            for topic, _, _, t, data in messages[k * per:(k + 1) * per]:
                w.write(conns[topic], t, data)
            for key, value in (custom_data or {}).items():
                w.set_custom_data(key, value)
        parts.append(part)
    if split == 1:
        parts[0].rename(dst)
        return dst
    dst.mkdir()
    metas = []
    for k, part in enumerate(parts):
        meta = yaml.safe_load((part / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        (name,) = meta["relative_file_paths"]
        new = f"{dst.name}_{k}{Path(name).suffix}"
        shutil.move(part / name, dst / new)
        for entry in meta["files"]:
            entry["path"] = new
        meta["relative_file_paths"] = [new]
        metas.append(meta)
        shutil.rmtree(part)
    merged = metas[0]
    merged["relative_file_paths"] = [m["relative_file_paths"][0] for m in metas]
    merged["files"] = [e for m in metas for e in m["files"]]
    merged["message_count"] = sum(m["message_count"] for m in metas)
    for i, topic in enumerate(merged["topics_with_message_count"]):
        topic["message_count"] = sum(m["topics_with_message_count"][i]["message_count"] for m in metas)
    end = max(m["starting_time"]["nanoseconds_since_epoch"] + m["duration"]["nanoseconds"] for m in metas)
    merged["duration"]["nanoseconds"] = end - merged["starting_time"]["nanoseconds_since_epoch"]
    (dst / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": merged}, sort_keys=False))
    return dst


def db3(src: Path, dst: Path) -> Path:
    """The MCAP `src` as a single `.db3` file (the storage file of a sqlite3 ROS 2 bag, without its directory)."""
    bag = ros2_bag(src, dst.parent / (dst.stem + "_bag"))
    (name,) = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["relative_file_paths"]
    shutil.move(bag / name, dst)
    shutil.rmtree(bag)
    return dst


class _Ros1Types:
    def __init__(self) -> None:
        self.texts = {**ROS1_TYPES, "tf2_msgs/TFMessage": ROS1_TYPES["tf/tfMessage"]}
        self.types = ros1_message_classes(self.texts)

    def convert(self, ros2: Any, cls: Any) -> Any:
        """A ROS 2 message (mcap-ros2-support's) as the ROS 1 genpy message of `cls`, field by field."""
        out = cls()
        # `__slots__` and `_slot_types` are the ROS 1 genpy message API (each field and its ROS type), spelt with
        # an underscore by ROS 1 itself, not a private name of a library.
        for slot, kind in zip(cls.__slots__, cls._slot_types):
            if kind == "time":  # a genpy message's time field is a `genpy.Time` already: its public secs/nsecs
                stamp, time = getattr(ros2, slot), getattr(out, slot)
                time.secs, time.nsecs = stamp.sec, stamp.nanosec
                continue
            if slot == "seq":
                continue
            value = getattr(ros2, slot)
            base = kind.split("[")[0]
            sub = self.message_class(base)
            if sub is None:
                setattr(out, slot, list(value) if kind.endswith("]") else value)
            elif kind.endswith("]"):
                setattr(out, slot, [self.convert(v, sub) for v in value])
            else:
                setattr(out, slot, self.convert(value, sub))
        return out

    def message_class(self, base: str) -> Any:
        if base == "time":
            return None
        for name in (base, f"std_msgs/{base}", f"geometry_msgs/{base}"):
            if name in self.types:
                return self.types[name]
        if base == "Header":
            return self.types["std_msgs/Header"]
        return None


def ros1_bag(src: Path, dst: Path, compression: str | None = None, tf_type: str = "tf2_msgs/TFMessage",
             publisher: Callable[[str, int], tuple[str, str]] | None = None, shuffle: int = 0,
             chunk_bytes: int | None = None) -> Path:
    """The MCAP `src` as a ROS 1 bag (rosbags' writer; `compression` "bz2" or "lz4"); /tf in `tf_type`.

    `publisher(topic, k)` gives the k-th message of a topic its (callerid, ROS 1 /tf type): one connection per
    publisher and type, as a bag of several publishers holds them. `shuffle` > 1 writes the messages in a
    different order than their times within each run of that many (the bag's time field keeps their times).
    `chunk_bytes`: the writer's chunk size (default 1 MiB).
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag1 import Writer
    types = _Ros1Types()
    rows = []
    counts: dict[str, int] = {}
    with open(src, "rb") as f:
        for schema, channel, message, ros2 in make_reader(f, decoder_factories=[DecoderFactory()]
                                                          ).iter_decoded_messages(log_time_order=True):
            name = ROS1_TYPE_OF[schema.name]
            caller = "/fixtures"
            k = counts[channel.topic] = counts.get(channel.topic, -1) + 1
            if name == "tf2_msgs/TFMessage":
                name = tf_type
                if publisher is not None:
                    caller, name = publisher(channel.topic, k)
            cls = types.types[name]
            buf = io.BytesIO()
            types.convert(ros2, cls).serialize(buf)
            rows.append((channel.topic, caller, name, message.log_time, buf.getvalue()))
    if shuffle > 1:
        rows = [r for i in range(0, len(rows), shuffle) for r in reversed(rows[i:i + shuffle])]
    w = Writer(dst)
    if chunk_bytes is not None:
        w.chunk_threshold = chunk_bytes
    if compression:
        w.set_compression(getattr(Writer.CompressionFormat, compression.upper()))
    conns: dict[tuple[str, str, str], Any] = {}
    with w:
        for topic, caller, name, t, data in rows:
            if (topic, caller, name) not in conns:
                # `_md5sum` (and `_type` below) are the ROS 1 genpy message API, spelt with an underscore by ROS 1.
                pkg, _, base = name.partition("/")
                conns[topic, caller, name] = w.add_connection(topic, f"{pkg}/msg/{base}", msgdef=types.texts[name],
                                                              md5sum=types.types[name]._md5sum, callerid=caller)
            w.write(conns[topic, caller, name], t, data)
    return dst


def unindexed(bag: Path, dst: Path) -> Path:
    """A ROS 1 bag as a recorder that was killed leaves it: its chunks, no index (the bag header's index_pos 0)."""
    import struct
    data = bytearray(bag.read_bytes())
    at = data.index(b"index_pos=")
    (index_pos,) = struct.unpack_from("<Q", data, at + len(b"index_pos="))
    struct.pack_into("<Q", data, at + len(b"index_pos="), 0)
    dst.write_bytes(bytes(data[:index_pos]))
    return dst


class Ros1BagLog(Ros1Log):
    """A ROS 1 bag written as `Ros1Log` writes its MCAP (the same genpy messages, `write_cell_log`'s interface),
    by rosbags' ROS 1 writer; one connection per topic."""

    def __init__(self, path: Path, tf_type: str = "tf2_msgs/TFMessage") -> None:
        from rosbags.rosbag1 import Writer
        self.tf_type = tf_type
        self.texts = {**ROS1_TYPES, tf_type: ROS1_TYPES["tf/tfMessage"]}
        self.types = ros1_message_classes(self.texts)
        self.bag = Writer(path)
        self.bag.open()
        self.conns: dict[str, Any] = {}
        self.w = self  # Ros1Log writes its messages through self.w.write_message

    def write_message(self, topic: str, msg: Any, log_time: int, publish_time: int) -> None:
        conn = self.conns.get(topic)
        if conn is None:  # `_type`, `_md5sum`: the ROS 1 genpy message API (see `ros1_bag`)
            pkg, _, base = msg._type.partition("/")
            conn = self.conns[topic] = self.bag.add_connection(topic, f"{pkg}/msg/{base}", msgdef=self.texts[msg._type],
                                                               md5sum=msg._md5sum, callerid="/fixtures")
        buf = io.BytesIO()
        msg.serialize(buf)
        self.bag.write(conn, log_time, buf.getvalue())

    def close(self) -> None:
        self.bag.close()
