"""Recordings as robots write them: ROS 1 in bulk, ROS 1 `.bag` files and ROS 2 bag directories (written by
rosbags' writers), tf2's frame names and URDF as urdfdom reads it."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fixtures_bags import db3, ros1_bag, ros2_bag, unindexed
from fixtures_mcap import CELL_CONFIG, CELL_URDF, Ros1Log, Ros2Log, write_cell_log, write_config

from symbolctl.formats.config import load_config
from symbolctl.formats.trace import record_to_json
from symbolctl.geometry.so3 import quaternion_norms
from symbolctl.grounding.ground import ground_log
from symbolctl.logs.reader import PoseLogReader, pose_topic_frame

T0 = 1_700_000_000_000_000_000
ROOT = Path(__file__).resolve().parents[1]


def _rows(reader: PoseLogReader, tr) -> list[tuple]:
    return sorted((int(tr.stamp_ns[i]), reader.frames[tr.parent[i]], reader.frames[tr.child[i]],
                   tuple(tr.translation[i].tolist()), tuple(tr.rotation[i].tolist())) for i in range(len(tr)))


def _ros1_reference_rows(path: Path) -> list[tuple]:
    """Every transform of a ROS 1 MCAP, decoded by mcap-ros1-support, with the documented stamp/frame rules."""
    from mcap_ros1.reader import read_ros1_messages
    rows = []
    for m in read_ros1_messages(str(path)):
        topic, msg = m.channel.topic, m.ros_msg
        if m.schema.name in ("tf/tfMessage", "tf2_msgs/TFMessage"):
            items = [(t.header, t.header.frame_id, t.child_frame_id, t.transform.translation, t.transform.rotation)
                     for t in msg.transforms]
        elif m.schema.name == "geometry_msgs/PoseStamped":
            items = [(msg.header, msg.header.frame_id, pose_topic_frame(topic), msg.pose.position,
                      msg.pose.orientation)]
        else:
            continue
        for header, parent, child, p, q in items:
            stamp = header.stamp.secs * 10**9 + header.stamp.nsecs or m.log_time_ns
            qv = np.array([[q.x, q.y, q.z, q.w]])
            qv = qv / quaternion_norms(qv)[:, None]
            rows.append((stamp, parent, child, (p.x, p.y, p.z), tuple(qv[0].tolist())))
    return sorted(rows)


def test_ros1_in_bulk_equals_mcap_ros1_support_bit_for_bit(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    path = tmp_path / "mixed_ros1.mcap"
    names = ["a", "bb", "ccc", "link_1", "link_2", "tool0", "tcp", "frame_long_name_7", ""]
    with Ros1Log(path, tf_type="tf2_msgs/TFMessage") as log:
        for k in range(300):
            t = T0 + k * 7_000_000
            tfs = [(str(rng.choice(names)), str(rng.choice(names)), rng.normal(size=3), rng.normal(size=4))
                   for _ in range(int(rng.integers(0, 5)))]
            # stamps past 2038 (uint32 seconds in ROS 1), zero stamps (the log time's), and ordinary ones
            log.tf(t, tfs, stamp_ns=0 if k % 50 == 0 else (3_000_000_000 * 10**9 + k) if k % 7 == 0 else t - 1234)
            if k % 5 == 0:
                log.pose("/vision/workpiece/pose", t, str(rng.choice(names)), rng.normal(size=3), rng.normal(size=4))
    reader = PoseLogReader([path])
    tr, _ = reader.read_all()
    want = _ros1_reference_rows(path)
    assert len(want) > 500 and _rows(reader, tr) == want  # bit-exact, every stamp, frame and double


# Bags of the shipped demonstrations: the same trace as the MCAP -----------------------------------------------

DEMOS = ("open_door", "load")  # a few for the suite; all 20 were converted once by hand (docs/grounding.md)
CONFIG = ROOT / "configs" / "machine_tending.yaml"
FORMATS = {
    "ros1.bag": lambda src, d: ros1_bag(src, d / "ros1.bag"),
    "ros1-bz2.bag": lambda src, d: ros1_bag(src, d / "ros1-bz2.bag", "bz2"),
    "ros1-lz4-tf1.bag": lambda src, d: ros1_bag(src, d / "ros1-lz4-tf1.bag", "lz4", tf_type="tf/tfMessage"),
    "ros1-unindexed.bag": lambda src, d: unindexed(ros1_bag(src, d / "indexed.bag"), d / "ros1-unindexed.bag"),
    "sqlite3-dir": lambda src, d: ros2_bag(src, d / "sqlite3-dir"),
    "single.db3": lambda src, d: db3(src, d / "single.db3"),
    "mcap-split-3": lambda src, d: ros2_bag(src, d / "mcap-split-3", "mcap", split=3),
}


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The demonstrations recorded on the simulated arm, as `make demo` records them (MCAP)."""
    from symbolctl.commands.record import record
    from symbolctl.sim.model import default_cell_path

    out = tmp_path_factory.mktemp("demos")
    record([ROOT / f"demos/machine_tending/scripts/{s}.yaml" for s in DEMOS], out, default_cell_path())
    return {s: out / f"{s}.mcap" for s in DEMOS}


def _trace_lines(path: Path) -> tuple[dict, list[bytes]]:
    """A trace file's header without `sources`, and its other lines as bytes."""
    lines = path.read_bytes().split(b"\n")
    header = json.loads(lines[0])
    header.pop("sources")
    return header, lines[1:]


@pytest.mark.parametrize("demo, formats", [("open_door", tuple(FORMATS)),
                                           ("load", ("ros1.bag", "sqlite3-dir", "mcap-split-3"))])
def test_each_bag_format_grounds_to_the_mcaps_trace_byte_for_byte(demos, demo: str, formats: tuple, cli,
                                                                 tmp_path: Path) -> None:
    src = demos[demo]
    code, _, err = cli(["ground", src, "-c", CONFIG, "-o", tmp_path / "mcap.jsonl"])
    assert code == 0, err
    want = _trace_lines(tmp_path / "mcap.jsonl")
    assert len(want[1]) > 5
    for name in formats:
        log = FORMATS[name](src, tmp_path)
        out = tmp_path / f"{name}.jsonl"
        code, _, err = cli(["ground", log, "-c", CONFIG, "-o", out])
        assert code == 0, (name, err)
        assert _trace_lines(out) == want, name
        assert json.loads(out.read_bytes().split(b"\n")[0])["sources"] == [str(log)]


def test_rosbags_refuses_the_unindexed_bag_that_ground_reads(demos, tmp_path: Path) -> None:
    from rosbags.rosbag1 import Reader, ReaderError

    bag = unindexed(ros1_bag(demos["open_door"], tmp_path / "indexed.bag"), tmp_path / "killed.bag")
    with pytest.raises(ReaderError, match="not indexed"):
        Reader(bag).open()
    tr, events = PoseLogReader([bag]).read_all()
    assert len(tr) > 1000 and len(events) == 8


def test_learn_skill_and_plan_at_take_bags_as_they_take_mcap(demos, cli, tmp_path: Path) -> None:
    from symbolctl.formats.config import load_config
    from symbolctl.grounding.initial_state import initial_scene

    src = demos["open_door"]
    bag = ros1_bag(src, tmp_path / "open_door.bag")
    bag_dir = ros2_bag(src, tmp_path / "open_door_bag", "mcap", split=3)
    outs = []
    for i, log in enumerate((src, bag, bag_dir)):
        code, _, err = cli(["learn-skill", log, "-c", CONFIG, "-o", tmp_path / f"lib{i}"])
        assert code == 0, err
        outs.append((tmp_path / f"lib{i}" / "domain.pddl").read_bytes())
    assert outs[0] == outs[1] == outs[2] and b":action open_door" in outs[0]
    config = load_config(CONFIG)
    state, poses = initial_scene(src, config, 3.0)
    for log in (bag, bag_dir):
        s, p = initial_scene(log, config, 3.0)
        assert s == state and {k: (v[0].tolist(), v[1].tolist()) for k, v in p.items()} == {
            k: (v[0].tolist(), v[1].tolist()) for k, v in poses.items()}


# Errors: what an input is, from its first bytes ---------------------------------------------------------------


def _one_line_error(cli, args: list, tmp_path: Path) -> str:
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = cli(args)
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no partial output
    return err


def test_an_input_of_no_format_read_says_what_its_first_bytes_show(cli, tmp_path: Path) -> None:
    import sqlite3

    cases = {}
    (tmp_path / "notes.bag").write_text("hello, not a bag")
    cases["notes.bag"] = r"notes\.bag: not an MCAP file, a ROS 1 bag or a ROS 2 bag: .* unknown"
    (tmp_path / "old.bag").write_bytes(b"#ROSBAG V1.2\n" + b"\0" * 64)
    cases["old.bag"] = r"old\.bag: a ROS 1 bag of format version 1\.2; only version 2\.0 is read"
    con = sqlite3.connect(tmp_path / "other.db3")
    con.execute("CREATE TABLE t (x)")
    con.commit()
    con.close()
    cases["other.db3"] = r"other\.db3: sqlite3, but not a ROS 2 bag that can be read"
    (tmp_path / "bag_dir").mkdir()
    (tmp_path / "bag_dir" / "bag_dir_0.db3").write_bytes(b"SQLite format 3\0")
    cases["bag_dir"] = r"bag_dir: a ROS 2 bag directory without metadata\.yaml"
    (tmp_path / "empty_dir").mkdir()
    cases["empty_dir"] = r"empty_dir: a directory \(no metadata\.yaml: not a ROS 2 bag\)"
    for name, pattern in cases.items():
        err = _one_line_error(cli, ["ground", tmp_path / name, "-c", CONFIG, "-o", tmp_path / "out.jsonl"], tmp_path)
        assert re.search(pattern, err), (name, err)
    # learn-skill takes logs as ground does, and says the same
    err = _one_line_error(cli, ["learn-skill", tmp_path / "bag_dir", "-c", CONFIG, "-o", tmp_path / "lib"], tmp_path)
    assert re.search(cases["bag_dir"], err), err


def test_a_split_bag_with_a_missing_file_names_it(demos, cli, tmp_path: Path) -> None:
    bag = ros2_bag(demos["open_door"], tmp_path / "split", "mcap", split=3)
    (bag / "split_1.mcap").unlink()
    err = _one_line_error(cli, ["ground", bag, "-c", CONFIG, "-o", tmp_path / "out.jsonl"], tmp_path)
    assert re.search(r"split: split_1\.mcap is missing: metadata\.yaml lists 3 storage files \(split_0\.mcap, "
                     r"split_1\.mcap, split_2\.mcap\)", err), err
    (bag / "split_1.mcap").write_bytes(b"#ROSBAG V2.0\n")
    err = _one_line_error(cli, ["ground", bag, "-c", CONFIG, "-o", tmp_path / "out.jsonl"], tmp_path)
    assert re.search(r"split_1\.mcap: metadata\.yaml says mcap storage, but the file is a ROS 1 bag", err), err
    meta = (bag / "metadata.yaml").read_text()
    (bag / "metadata.yaml").write_text(meta.replace("storage_identifier: mcap", "storage_identifier: sqlite3"))
    err = _one_line_error(cli, ["ground", bag, "-c", CONFIG, "-o", tmp_path / "out.jsonl"], tmp_path)
    assert re.search(r"split_0\.mcap: metadata\.yaml says sqlite3 storage, but the file is an MCAP file", err), err
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n")
    err = _one_line_error(cli, ["ground", bag, "-c", CONFIG, "-o", tmp_path / "out.jsonl"], tmp_path)
    assert re.search(r"split/metadata\.yaml:\d+: not YAML", err), err


def test_a_truncated_ros1_bag_names_the_byte_and_recovers_what_is_intact(demos, tmp_path: Path) -> None:
    from symbolctl.errors import PoseLogError

    bag = ros1_bag(demos["load"], tmp_path / "load.bag", chunk_bytes=1 << 15)
    data = bag.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[:len(data) * 2 // 3])  # inside a chunk record
    with pytest.raises(PoseLogError, match=rf"cut\.bag: truncated at byte {len(data) * 2 // 3}: the record starting "
                                           r"at byte \d+ needs \d+ bytes, \d+ are left \(use --recover"):
        PoseLogReader([cut]).read_all()
    reader = PoseLogReader([cut], recover=True)
    tr, _ = reader.read_all()
    whole, _ = PoseLogReader([bag]).read_all()
    assert 0 < len(tr) < len(whole) and "truncated" in reader.stats.truncated


# Several connections on one topic -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cell(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any, Path, list[dict]]:
    """The CDR cell log (3 s), its config, and its grounded records: the reference."""
    d = tmp_path_factory.mktemp("cell")
    config = load_config(write_config(d))
    path = write_cell_log(d / "cdr.mcap", duration_s=3.0)
    return d, config, path, _records(ground_log([path], config))


def _records(trace: Any) -> list[dict]:
    return [record_to_json(r) for r in trace.records]


def test_one_topic_of_several_publishers_and_both_tf_types_is_one_stream_in_time_order(cell) -> None:
    from rosbags.rosbag1 import Reader

    d, config, src, reference = cell
    publishers = [("/robot_state_publisher", "tf2_msgs/TFMessage"), ("/camera_node", "tf2_msgs/TFMessage"),
                  ("/legacy_tf1_node", "tf/tfMessage")]
    # Connections interleaved in the file, and written out of time order (runs of 5 reversed): read in time order.
    bag = ros1_bag(src, d / "publishers.bag", publisher=lambda topic, k: publishers[k % 3], shuffle=5)
    with Reader(bag) as r:
        tf = [(c.ext.callerid, c.msgtype) for c in r.connections if c.topic == "/tf"]
    assert sorted(tf) == sorted([("/robot_state_publisher", "tf2_msgs/msg/TFMessage"),
                                 ("/camera_node", "tf2_msgs/msg/TFMessage"), ("/legacy_tf1_node", "tf/msg/tfMessage")])
    trace = ground_log([bag], config)
    assert _records(trace) == reference
    assert trace.header["topics"] == ["/demo/events", "/tf", "/tf_static"]
    reader = PoseLogReader([bag])
    batches = [b for b in reader.batches() if len(b.transforms)]
    log = [e.t_ns for b in batches for e in b.events]
    assert log == sorted(log) and len(log) == 4


# Frame ids as tf2 sees them -----------------------------------------------------------------------------------


class _SlashedLog(Ros2Log):
    """tf1's spelling: every frame id with a leading slash (on every other message with `every=2`)."""

    def __init__(self, path: Path, every: int = 1) -> None:
        super().__init__(path)
        self.every, self.k = every, 0

    def tf(self, log_ns: int, transforms: Any, stamp_ns: int | None = None, topic: str = "/tf") -> None:
        self.k += 1
        if self.k % self.every == 0:
            transforms = [("/" + p, "/" + c, t, q) for p, c, t, q in transforms]
        super().tf(log_ns, transforms, stamp_ns, topic)


def test_base_link_config_grounds_a_slash_log_and_the_other_way_round(cell) -> None:
    d, config, src, reference = cell
    slashed = write_cell_log(d / "slashed.mcap", duration_s=3.0, log_class=_SlashedLog)
    mixed = write_cell_log(d / "mixed.mcap", duration_s=3.0, log_class=lambda p: _SlashedLog(p, every=2))
    (d / "slash").mkdir(exist_ok=True)
    slash_config = load_config(write_config(d / "slash", CELL_CONFIG.replace("frame: ", "frame: /")))
    assert [e.frame for e in slash_config.entities] == [e.frame for e in config.entities]
    assert slash_config.hash == config.hash
    for log, cfg in ((slashed, config), (src, slash_config), (mixed, config), (mixed, slash_config)):
        assert _records(ground_log([log], cfg)) == reference
    reader = PoseLogReader([mixed])
    reader.read_all()
    assert not any(f.startswith("/") for f in reader.frames)  # "/tcp" and "tcp" are one frame


def test_a_config_naming_a_frame_twice_by_its_slash_is_an_error(tmp_path: Path) -> None:
    from symbolctl.errors import ConfigError

    text = CELL_CONFIG.replace("{name: Door, frame: door_marker", "{name: Door, frame: /tcp")
    with pytest.raises(ConfigError, match=r"frame 'tcp' is already used by entities\[1\]"):
        load_config(write_config(tmp_path, text))


# URDF as urdfdom reads it; joint states and the robot description from bags ------------------------------------


def test_a_urdf_with_double_dashes_in_comments_and_a_bom_loads(tmp_path: Path) -> None:
    from symbolctl.logs.urdf import parse_urdf

    plain = parse_urdf(CELL_URDF, "plain")
    odd = CELL_URDF.replace("<robot", "<!-- generated -- by xacro --- do not edit --->\n<robot", 1)
    path = tmp_path / "pr2-like.urdf"
    path.write_bytes(b"\xef\xbb\xbf" + odd.encode())
    reader = PoseLogReader([], urdf=path)
    assert reader.joints.robot is not None and reader.joints.robot.joints == plain.joints and len(plain.joints) > 3


def test_a_billion_laughs_urdf_is_refused_at_its_first_entity_and_xml_errors_name_file_and_line(
        cell, cli, tmp_path: Path) -> None:
    d, _, src, _ = cell
    laughs = "".join(f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">\n' for i in range(1, 10))
    bomb = tmp_path / "bomb.urdf"
    bomb.write_text(f'<?xml version="1.0"?>\n<!DOCTYPE robot [\n<!ENTITY lol0 "lol">\n{laughs}]>\n'
                    '<robot name="&lol9;"/>\n')
    err = _one_line_error(cli, ["ground", src, "-c", d / "cell.yaml", "--urdf", bomb, "-o", tmp_path / "o.jsonl"],
                          tmp_path)
    assert "bomb.urdf:3: the URDF declares the XML entity 'lol0'; entities are not expanded" in err, err
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="r">\n  <link name="a"/>\n  <joint name="j">\n</robot>\n')
    err = _one_line_error(cli, ["ground", src, "-c", d / "cell.yaml", "--urdf", broken, "-o", tmp_path / "o.jsonl"],
                          tmp_path)
    assert "broken.urdf:4: the URDF is not XML: mismatched tag" in err, err


def test_joint_states_with_the_robot_description_or_custom_data_of_a_bag_ground_as_the_mcap(cell) -> None:
    d, config, _, _ = cell

    def description(log: Ros2Log, t: int) -> None:
        if t == T0:
            log.robot_description(t, CELL_URDF)
    src = write_cell_log(d / "joints.mcap", duration_s=3.0, arm_joint_states=True, extra=description, t0_ns=T0)
    want = _records(ground_log([src], config))
    assert want
    for log in (ros2_bag(src, d / "joints_sqlite3"), ros1_bag(src, d / "joints.bag"),
                ros2_bag(src, d / "joints_split", "mcap", split=3)):
        assert _records(ground_log([log], config)) == want, log
    plain = write_cell_log(d / "joints_plain.mcap", duration_s=3.0, arm_joint_states=True, t0_ns=T0)
    for storage in ("sqlite3", "mcap"):
        bag = ros2_bag(plain, d / f"custom_{storage}", storage, custom_data={"robot_description": CELL_URDF})
        assert _records(ground_log([bag], config)) == want, storage


def test_a_sqlite3_bag_without_message_definitions_reads_them_from_rosbags_type_store(cell) -> None:
    import sqlite3

    d, config, src, reference = cell
    bag = db3(src, d / "pre_iron.db3")
    con = sqlite3.connect(bag)
    # As `ros2 bag record` wrote sqlite3 bags before Iron: database schema 3, no message definitions.
    con.execute("DROP TABLE message_definitions")
    con.execute("UPDATE schema SET schema_version = 3")
    con.commit()
    con.close()
    assert _records(ground_log([bag], config)) == reference


def test_every_pose_schema_reads_from_bags_as_from_mcap(tmp_path: Path) -> None:
    from fixtures_bags import Ros1BagLog

    rng = np.random.default_rng(11)
    cdr = tmp_path / "schemas.mcap"
    with Ros2Log(cdr) as log:
        for k in range(40):
            t = T0 + k * 10_000_000
            log.tf(t, [("world", "/base_link", rng.normal(size=3), rng.normal(size=4))])
            log.transform_stamped("/tool/transform", t, ("base_link", "tool0", rng.normal(size=3), rng.normal(size=4)))
            log.pose("/vision/workpiece/pose", t, "camera", rng.normal(size=3), rng.normal(size=4), stamp_ns=t - 5)
            log.event(t, "waypoint")
    reader = PoseLogReader([cdr])
    want = _rows(reader, reader.read_all()[0])
    assert len(want) == 120 and {r[2] for r in want} == {"base_link", "tool0", "workpiece"}
    for bag in (ros2_bag(cdr, tmp_path / "schemas_sqlite3"), db3(cdr, tmp_path / "schemas.db3"),
                ros2_bag(cdr, tmp_path / "schemas_mcap", "mcap", split=2)):
        r = PoseLogReader([bag])
        tr, events = r.read_all()
        assert _rows(r, tr) == want and len(events) == 40, bag
    # ROS 1 (no TransformStamped topic in ROS 1's fixtures): tf1's and tf2's /tf types and PoseStamped, against
    # the same messages in a ROS 1 MCAP.
    for i, tf_type in enumerate(("tf/tfMessage", "tf2_msgs/TFMessage")):
        paths = (tmp_path / f"ros1_{i}.mcap", tmp_path / f"ros1_{i}.bag")
        for path, cls in zip(paths, (Ros1Log, Ros1BagLog)):
            with cls(path, tf_type=tf_type) as log:
                for k in range(40):
                    t = T0 + k * 10_000_000
                    log.tf(t, [("world", "/base_link", (k, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))])
                    log.pose("/vision/workpiece/pose", t, "camera", (0.0, k, 2.0), (0.0, 0.6, 0.0, 0.8))
                    log.event(t, "waypoint")
        rows = []
        for path in paths:
            r = PoseLogReader([path])
            tr, events = r.read_all()
            rows.append((_rows(r, tr), [(e.t_ns, e.kind) for e in events]))
        assert rows[0] == rows[1] and len(rows[0][0]) == 80 and len(rows[0][1]) == 40


def test_ros1_joint_states_are_read_as_mcap_ros1_support_reads_them(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros1.decoder import DecoderFactory

    from symbolctl.logs.cdr import ros1_joint_state
    from symbolctl.logs.decoders import joint_state

    path = tmp_path / "js_ros1.mcap"
    cases = [([], []), (["a"], [1.5]), (["joint_1", "j2", "gripper_finger_joint"], [0.1, -2.0, 1e-300]),
             (["abc", "defg"], [np.pi, -0.0])]
    with Ros1Log(path) as log:
        for k, (names, positions) in enumerate(cases):
            log.joint_state(T0 + k, names, positions, stamp_ns=3_000_000_000 * 10**9 * (k % 2) + 10**9 * k + 7)
    with open(path, "rb") as f:
        decoded = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert len(decoded) == len(cases)
    for _, _, message, ros in decoded:
        assert ros1_joint_state(message.data) == joint_state(ros)  # the same stamp, names and doubles
    assert ros1_joint_state(bytes(20)) is None  # too short: the reference decoder's
