"""Recordings as robots write them: ROS 1 in bulk, ROS 1 `.bag` files and ROS 2 bag directories (written by
rosbags' writers), tf2's frame names and URDF as urdfdom reads it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fixtures_bags import db3, ros1_bag, ros2_bag, unindexed
from fixtures_mcap import Ros1Log

from symbolctl.geometry.so3 import quaternion_norms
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

DEMOS = ("open_door", "load")  # a few for the suite; all 20 were converted once by hand (README)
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
    from symbolctl.sim.cell import default_cell_path
    from symbolctl.sim.script import record_scripts

    out = tmp_path_factory.mktemp("demos")
    record_scripts([ROOT / f"demos/machine_tending/scripts/{s}.yaml" for s in DEMOS], out, default_cell_path())
    return {s: out / f"{s}.mcap" for s in DEMOS}


def _trace_lines(path: Path) -> tuple[dict, list[bytes]]:
    """A trace file's header without `sources`, and its other lines as bytes."""
    lines = path.read_bytes().split(b"\n")
    header = json.loads(lines[0])
    header.pop("sources")
    return header, lines[1:]


@pytest.mark.parametrize("demo", DEMOS)
def test_each_bag_format_grounds_to_the_mcaps_trace_byte_for_byte(demos, demo: str, cli, tmp_path: Path) -> None:
    src = demos[demo]
    code, _, err = cli(["ground", src, "-c", CONFIG, "-o", tmp_path / "mcap.jsonl"])
    assert code == 0, err
    want = _trace_lines(tmp_path / "mcap.jsonl")
    assert len(want[1]) > 5
    for name, make in FORMATS.items():
        log = make(src, tmp_path)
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
    from symbolctl.config import load_config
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
