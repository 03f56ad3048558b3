"""Reading MCAP pose logs: the fast CDR path against the reference decoders, formats, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fixtures_mcap import (
    FRAME_TRANSFORM_SCHEMA,
    FRAME_TRANSFORMS_SCHEMA,
    POSE_IN_FRAME_SCHEMA,
    FoxgloveJsonLog,
    FoxgloveProtobufLog,
    Ros2Log,
    fox_transform_json,
    rewrite,
    write_cell_log,
)

from symbolctl.errors import GroundingError, PoseLogError
from symbolctl.geometry.so3 import quaternion_norms
from symbolctl.logs.reader import PoseLogReader, pose_topic_frame

T0 = 1_700_000_000_000_000_000


def _rows(reader: PoseLogReader, tr) -> list[tuple]:
    return sorted((int(tr.stamp_ns[i]), reader.frames[tr.parent[i]], reader.frames[tr.child[i]],
                   tuple(tr.translation[i].tolist()), tuple(tr.rotation[i].tolist())) for i in range(len(tr)))


def _reference_rows(path: Path) -> list[tuple]:
    """Every transform, decoded by mcap-ros2-support, with the documented stamp/frame rules."""
    from mcap_ros2.reader import read_ros2_messages
    rows = []
    for m in read_ros2_messages(str(path)):
        topic, msg = m.channel.topic, m.ros_msg
        if m.schema.name == "tf2_msgs/msg/TFMessage":
            items = [(t.header, t.header.frame_id, t.child_frame_id, t.transform.translation, t.transform.rotation)
                     for t in msg.transforms]
        elif m.schema.name == "geometry_msgs/msg/TransformStamped":
            items = [(msg.header, msg.header.frame_id, msg.child_frame_id, msg.transform.translation,
                      msg.transform.rotation)]
        elif m.schema.name == "geometry_msgs/msg/PoseStamped":
            items = [(msg.header, msg.header.frame_id, pose_topic_frame(topic), msg.pose.position,
                      msg.pose.orientation)]
        else:
            continue
        for header, parent, child, p, q in items:
            stamp = header.stamp.sec * 10**9 + header.stamp.nanosec or m.log_time_ns
            qv = np.array([[q.x, q.y, q.z, q.w]])
            qv = qv / quaternion_norms(qv)[:, None]
            rows.append((stamp, parent, child, (p.x, p.y, p.z), tuple(qv[0].tolist())))
    return sorted(rows)


def test_fast_cdr_path_equals_the_reference_decoder(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    path = tmp_path / "mixed.mcap"
    names = ["a", "bb", "ccc", "link_1", "link_2", "tool0", "tcp", "frame_long_name_7"]
    with Ros2Log(path, chunk_size=4096) as log:
        for k in range(300):
            t = T0 + k * 7_000_000
            n = int(rng.integers(1, 5))
            tfs = [(str(rng.choice(names)), str(rng.choice(names)), rng.normal(size=3), rng.normal(size=4))
                   for _ in range(n)]
            log.tf(t, tfs, stamp_ns=0 if k % 50 == 0 else t - 1234)
            if k % 3 == 0:
                log.transform_stamped("/tool/transform", t, ("world", str(rng.choice(names)),
                                                             rng.normal(size=3), rng.normal(size=4)))
            if k % 5 == 0:
                log.pose("/vision/workpiece/pose", t, str(rng.choice(names)), rng.normal(size=3), rng.normal(size=4))
    reader = PoseLogReader([path])
    tr, _ = reader.read_all()
    assert _rows(reader, tr) == _reference_rows(path)  # bit-exact, every stamp, frame and double
    assert reader.stats.renormalised == len(tr)  # random quaternions are not unit


def test_static_transforms_are_flagged_and_zero_stamps_fall_back_to_log_time(tmp_path: Path) -> None:
    path = write_cell_log(tmp_path / "cell.mcap", duration_s=0.2)
    reader = PoseLogReader([path])
    tr, events = reader.read_all()
    static_children = sorted(reader.frames[c] for c in tr.child[tr.static])
    assert static_children == ["base_link", "camera_link", "tcp", "tool0"]
    assert np.all(tr.stamp_ns[tr.static] == T0)  # written with stamp 0, logged at T0
    cam = np.array([reader.frames[c] == "workpiece" for c in tr.child])
    assert tr.stamp_ns[cam][1] == T0 + round(1e9 / 30)  # the camera's own stamp, not its log time
    assert [e.kind for e in events] == ["start", "grasp", "release", "stop"]


def test_foxglove_protobuf_and_json_read_the_same_transforms(tmp_path: Path) -> None:
    tfs = [("world", "base", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0)),
           ("base", "tcp", (0.1, 0.2, 0.3), (0.0, 0.0, 0.7071067811865476, 0.7071067811865476))]
    pb = FoxgloveProtobufLog(tmp_path / "pb.mcap")
    pb.frame_transform("/tf", T0, tfs[0])
    pb.frame_transforms("/tfs", T0 + 1, tfs[1:])
    pb.pose_in_frame("/workpiece/pose", T0 + 2, "world", (0.5, 0.5, 0.0), (0.0, 0.0, 0.0, 2.0))
    pb.close()
    js = FoxgloveJsonLog(tmp_path / "js.mcap")
    js.write("/tf", FRAME_TRANSFORM_SCHEMA, T0, fox_transform_json(*tfs[0], T0))
    js.write("/tfs", FRAME_TRANSFORMS_SCHEMA, T0 + 1, {"transforms": [fox_transform_json(*tfs[1], T0 + 1)]})
    js.write("/workpiece/pose", POSE_IN_FRAME_SCHEMA, T0 + 2,
             {"timestamp": {"sec": 0, "nsec": 0}, "frame_id": "world",
              "pose": {"position": {"x": 0.5, "y": 0.5, "z": 0.0},
                       "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 2.0}}})
    js.write("/demo/events", None, T0 + 3, {"data": "start pick"})
    js.close()
    results = []
    for name in ("pb.mcap", "js.mcap"):
        reader = PoseLogReader([tmp_path / name])
        tr, events = reader.read_all()
        results.append(_rows(reader, tr))
    assert results[0] == results[1]
    assert results[0][-1] == (T0 + 2, "world", "workpiece", (0.5, 0.5, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert [(e.kind, e.argument) for e in events] == [("start", "pick")]


def test_events_from_std_msgs_string(tmp_path: Path) -> None:
    path = tmp_path / "ev.mcap"
    with Ros2Log(path) as log:
        for k, text in enumerate(["start pick_part", "waypoint", "grasp", "release", "stop"]):
            log.event(T0 + k, text)
    _, events = PoseLogReader([path]).read_all()
    assert [(e.t_ns, e.kind, e.argument) for e in events] == [
        (T0, "start", "pick_part"), (T0 + 1, "waypoint", None), (T0 + 2, "grasp", None),
        (T0 + 3, "release", None), (T0 + 4, "stop", None)]


def test_unknown_event_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "ev.mcap"
    with Ros2Log(path) as log:
        log.event(T0, "jump")
    with pytest.raises(PoseLogError, match=r"unknown event 'jump' on /demo/events at t=1700000000000000000"):
        PoseLogReader([path]).read_all()


def test_pose_topic_frame_rule() -> None:
    assert pose_topic_frame("/vision/workpiece/pose") == "workpiece"
    assert pose_topic_frame("/door_marker") == "door_marker"
    assert pose_topic_frame("/pose") == "pose"


def test_unindexed_and_unchunked_files_read_by_linear_scan(tmp_path: Path) -> None:
    from mcap.writer import IndexType
    src = write_cell_log(tmp_path / "cell.mcap", duration_s=0.5)
    expected_reader = PoseLogReader([src])
    expected = _rows(expected_reader, expected_reader.read_all()[0])
    for name, opts in [("noindex.mcap", dict(index_types=IndexType.NONE, use_summary_offsets=False,
                                            use_statistics=False, repeat_channels=False, repeat_schemas=False)),
                       ("unchunked.mcap", dict(use_chunking=False))]:
        reader = PoseLogReader([rewrite(src, tmp_path / name, **opts)])
        assert _rows(reader, reader.read_all()[0]) == expected


def test_truncated_file_names_the_offset_and_recover_keeps_the_intact_part(tmp_path: Path) -> None:
    src = write_cell_log(tmp_path / "cell.mcap", duration_s=3.0, chunk_size=8192)
    data = src.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    with pytest.raises(PoseLogError, match=r"cut\.mcap: truncated at byte \d+.*--recover"):
        PoseLogReader([cut]).read_all()
    reader = PoseLogReader([cut], recover=True)
    tr, _ = reader.read_all()
    full = PoseLogReader([src])
    full_tr, _ = full.read_all()
    assert 0 < len(tr) < len(full_tr)
    assert reader.stats.truncated is not None and "truncated at byte" in reader.stats.truncated
    assert set(_rows(reader, tr)) <= set(_rows(full, full_tr))


def test_corrupt_chunk_is_reported(tmp_path: Path) -> None:
    src = write_cell_log(tmp_path / "cell.mcap", duration_s=1.0, chunk_size=8192, compression=None)
    data = bytearray(src.read_bytes())
    data[len(data) // 3] ^= 0xFF
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises((PoseLogError, GroundingError)):
        PoseLogReader([bad]).read_all()


def test_not_an_mcap(tmp_path: Path) -> None:
    path = tmp_path / "notes.mcap"
    path.write_text("hello")
    with pytest.raises(PoseLogError, match=r"notes\.mcap: not an MCAP file"):
        PoseLogReader([path]).read_all()
    with pytest.raises(PoseLogError, match="no such file"):
        PoseLogReader([tmp_path / "missing.mcap"]).read_all()


def test_unknown_schema_on_a_chosen_topic(tmp_path: Path) -> None:
    js = FoxgloveJsonLog(tmp_path / "js.mcap")
    js.write("/camera/info", {"title": "foxglove.CameraCalibration", "type": "object"}, T0, {"width": 3})
    js.write("/tf", FRAME_TRANSFORM_SCHEMA, T0,
             fox_transform_json("world", "tcp", (0, 0, 0), (0, 0, 0, 1), T0))
    js.close()
    tr, _ = PoseLogReader([tmp_path / "js.mcap"]).read_all()  # not chosen: ignored
    assert len(tr) == 1
    with pytest.raises(PoseLogError, match=r"topic '/camera/info' has schema foxglove\.CameraCalibration"):
        PoseLogReader([tmp_path / "js.mcap"], topics=["/camera/info"]).read_all()
    with pytest.raises(PoseLogError, match=r"topic '/nope' is not in .*; topics are: /camera/info, /tf"):
        PoseLogReader([tmp_path / "js.mcap"], topics=["/nope"]).read_all()


def _one_tf_log(path: Path, q: tuple) -> Path:
    with Ros2Log(path) as log:
        log.tf(T0, [("world", "tcp", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))])
        log.tf(T0 + 5, [("world", "tcp", (0.0, 0.0, 0.0), q)])
    return path


@pytest.mark.parametrize("q,word", [((0.0, 0.0, 0.0, 0.0), "zero"), ((float("nan"), 0.0, 0.0, 1.0), "NaN")])
def test_zero_or_nan_quaternion_is_an_error_or_skipped(tmp_path: Path, q: tuple, word: str) -> None:
    path = _one_tf_log(tmp_path / "bad.mcap", q)
    with pytest.raises(GroundingError, match=rf"{word} quaternion .* on /tf for 'world' → 'tcp' at t={T0 + 5} ns"):
        PoseLogReader([path]).read_all()
    reader = PoseLogReader([path], skip_bad=True)
    tr, _ = reader.read_all()
    assert len(tr) == 1 and reader.stats.skipped == 1


def test_non_normalised_quaternion_is_normalised_and_counted(tmp_path: Path) -> None:
    path = _one_tf_log(tmp_path / "scaled.mcap", (0.0, 0.0, 0.0, 1.01))
    reader = PoseLogReader([path])
    tr, _ = reader.read_all()
    assert reader.stats.renormalised == 1
    np.testing.assert_allclose(np.linalg.norm(tr.rotation, axis=1), 1.0, rtol=0, atol=1e-15)


def test_json_events_forms(tmp_path: Path) -> None:
    js = FoxgloveJsonLog(tmp_path / "ev.mcap")
    js.write("/demo/events", None, T0, "start pick")
    js.write("/demo/events", None, T0 + 1, {"event": "grasp", "argument": None})
    js.write("/demo/events", None, T0 + 2, {"data": "stop"})
    js.close()
    _, events = PoseLogReader([tmp_path / "ev.mcap"]).read_all()
    assert [(e.kind, e.argument) for e in events] == [("start", "pick"), ("grasp", None), ("stop", None)]
    assert json.dumps(events[0].kind) == '"start"'


def test_garbage_after_the_magic_is_an_error_naming_the_offset(tmp_path: Path) -> None:
    # The first "record" claims 2.6 exabytes: it was read (MemoryError) before its length was checked.
    path = tmp_path / "garbage.mcap"
    path.write_bytes(b"\x89MCAP0\r\n" + b"\x2f" + (2652160930844777009).to_bytes(8, "little") + b"x" * 191)
    with pytest.raises(PoseLogError, match=r"garbage\.mcap: truncated at byte 208: the opcode 0x2f record starting "
                                           r"at byte 8 needs 2652160930844777009 bytes, 191 are left"):
        PoseLogReader([path]).read_all()
    reader = PoseLogReader([path], recover=True)
    assert len(reader.read_all()[0]) == 0 and "byte 8" in reader.stats.truncated


def _with_schema_text(src: Path, dst: Path, name: str, text: bytes) -> Path:
    """A copy of `src` whose schema `name` has the text `text`."""
    return rewrite(src, dst, schema_texts={name: text})


@pytest.mark.parametrize("text, problem", [(b"geometry_msgs/Bad-Name[] transforms\n", "InvalidResourceName"),
                                           (b"float64 x\nfloat64 x\n", "ValueError"),
                                           (b"\xff\xfe", "UnicodeDecodeError")])
def test_a_schema_text_the_ros2_parser_rejects_names_topic_and_schema(tmp_path: Path, capfd, text: bytes,
                                                                      problem: str) -> None:
    src = _one_tf_log(tmp_path / "ok.mcap", (0.0, 0.0, 0.0, 1.0))
    bad = _with_schema_text(src, tmp_path / "bad.mcap", "tf2_msgs/msg/TFMessage", text)
    capfd.readouterr()
    with pytest.raises(PoseLogError, match=rf"bad\.mcap: topic '/tf': its tf2_msgs/msg/TFMessage schema text "
                                           rf"cannot be parsed \({problem}: "):
        PoseLogReader([bad]).read_all()
    assert capfd.readouterr().err == ""  # the parser's own "Error processing ..." print is not shown


def test_a_huge_quaternion_normalises_cleanly_without_warnings(tmp_path: Path) -> None:
    import warnings
    path = _one_tf_log(tmp_path / "huge.mcap", (1e308, 1e308, 0.0, 1.0))
    reader = PoseLogReader([path])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's overflow RuntimeWarnings were printed to stderr
        tr, _ = reader.read_all()
    np.testing.assert_allclose(tr.rotation[1], [0.5 ** 0.5, 0.5 ** 0.5, 0.0, 0.0], rtol=0, atol=1e-15)
    assert reader.stats.renormalised == 1


def test_an_infinite_quaternion_is_named_so(tmp_path: Path) -> None:
    path = _one_tf_log(tmp_path / "inf.mcap", (float("inf"), 0.0, 0.0, 1.0))
    with pytest.raises(GroundingError, match=r"infinite quaternion \[inf, 0\.0, 0\.0, 1\.0\] on /tf"):
        PoseLogReader([path]).read_all()
    reader = PoseLogReader([path], skip_bad=True)
    assert len(reader.read_all()[0]) == 1 and reader.stats.skipped == 1


def test_a_message_outside_chunks_on_an_undefined_channel_is_an_error_not_a_crash(tmp_path: Path) -> None:
    # The messages outside chunks were decoded after the scan's error handling: this escaped as a raw exception.
    from mcap.writer import Writer
    path = tmp_path / "undefined.mcap"
    with open(path, "wb") as f:
        w = Writer(f, use_chunking=False)
        w.start()
        w.add_message(channel_id=9, log_time=1, data=b"\x00\x01\x00\x00", publish_time=1)
        w.finish()
    with pytest.raises(PoseLogError, match=r"undefined\.mcap: a message refers to channel 9, which was never defined "
                                           r"\(corrupt file\) \(use --recover"):
        PoseLogReader([path]).read_all()
    reader = PoseLogReader([path], recover=True)
    assert len(reader.read_all()[0]) == 0 and "channel 9" in reader.stats.truncated


def test_decoders_are_looked_up_by_encoding_and_schema() -> None:
    from symbolctl.logs.decoders import EVENT_DECODERS, POSE_DECODERS, POSE_SCHEMAS, decoder_for
    from symbolctl.logs.events import cdr_string_event, json_event
    assert {d.schema for d in POSE_DECODERS.values()} == set(POSE_SCHEMAS)
    assert decoder_for(POSE_DECODERS, "cdr", "geometry_msgs/PoseStamped").schema == "geometry_msgs/msg/PoseStamped"
    assert decoder_for(POSE_DECODERS, "protobuf", "geometry_msgs/msg/PoseStamped") is None
    assert decoder_for(EVENT_DECODERS, "cdr", "std_msgs/String") is cdr_string_event
    assert decoder_for(EVENT_DECODERS, "json", "anything") is json_event
    assert decoder_for(EVENT_DECODERS, "cdr", "anything") is None
