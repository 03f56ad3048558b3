"""Recordings as robots write them: ROS 1 in bulk, ROS 1 `.bag` files and ROS 2 bag directories (written by
rosbags' writers), tf2's frame names and URDF as urdfdom reads it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from fixtures_mcap import Ros1Log

from symbolctl.geometry.so3 import quaternion_norms
from symbolctl.logs.reader import PoseLogReader, pose_topic_frame

T0 = 1_700_000_000_000_000_000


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
