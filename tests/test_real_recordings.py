"""What real recorders write: JSON and ROS 1 encodings, tf2's rules, joint states with a URDF.

Every log here is written by a real writer: mcap's `Writer` with JSON channels (as foxglove_bridge,
rosbridge and dataset recorders write ROS 2 messages), mcap-ros1-support's writer (as `mcap
convert` makes of a bag), mcap-ros2-support's for CDR.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fixtures_mcap import (
    ARM_JOINTS,
    CELL_URDF,
    Ros1Log,
    Ros2JsonLog,
    Ros2Log,
    joint_angles,
    write_cell_log,
    write_config,
)

from symbolctl.errors import GroundingError, PoseLogError
from symbolctl.formats.config import load_config
from symbolctl.formats.trace import record_to_json
from symbolctl.geometry import so3
from symbolctl.grounding.ground import ground_log
from symbolctl.grounding.tftree import TransformTree
from symbolctl.logs.decoders import POSE_DECODERS, ROS_TF, decoder_for, schema_key
from symbolctl.logs.reader import PoseLogReader
from symbolctl.logs.transforms import Transforms
from symbolctl.logs.urdf import parse_urdf

T0 = 1_700_000_000_000_000_000
S = 1_000_000_000
ID = (0.0, 0.0, 0.0, 1.0)
ARM_URDF = Path(__file__).parent / "data" / "arm.urdf"


def _records(trace: Any) -> list[dict]:
    return [record_to_json(r) for r in trace.records]


def _symbols_of(records: list[dict]) -> list[tuple]:
    """Records without the poses: the states and events a learnt skill depends on."""
    return [(r["t"], r["type"], json.dumps({k: v for k, v in r.items() if k != "poses"}, sort_keys=True))
            for r in records]


def _symbols(trace: Any) -> list[tuple]:
    return _symbols_of(_records(trace))


@pytest.fixture(scope="module")
def cell(tmp_path_factory) -> tuple[Path, Any, list[dict]]:
    """The CDR cell log (3 s), its config, and its grounded records: the reference."""
    d = tmp_path_factory.mktemp("cell")
    config = load_config(write_config(d))
    path = write_cell_log(d / "cdr.mcap", duration_s=3.0)
    return d, config, _records(ground_log([path], config))


# 1. Encodings ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, log_class", [
    ("json", Ros2JsonLog),
    ("json-no-schema", functools.partial(Ros2JsonLog, schemaless=True)),
    ("ros1-tf", Ros1Log),
    ("ros1-tf2", functools.partial(Ros1Log, tf_type="tf2_msgs/TFMessage")),
])
def test_json_and_ros1_recordings_ground_exactly_as_the_cdr_one(cell, name: str, log_class: Any) -> None:
    d, config, reference = cell
    path = write_cell_log(d / f"{name}.mcap", duration_s=3.0, log_class=log_class)
    trace = ground_log([path], config)
    assert _records(trace) == reference  # the same doubles, states, events and poses, bit for bit
    assert trace.header["topics"] == ["/demo/events", "/tf", "/tf_static"]
    assert _records(ground_log([path], config, topics=["/tf", "/tf_static"])) == reference


def test_pose_stamped_in_json_and_ros1_is_a_transform_to_the_topics_frame(tmp_path: Path) -> None:
    for log_class in (Ros2JsonLog, Ros1Log, functools.partial(Ros2JsonLog, schemaless=True)):
        path = tmp_path / "pose.mcap"
        with log_class(path) as log:
            log.pose("/vision/workpiece/pose", T0, "camera_link", (1.0, 2.0, 3.0), (0.0, 0.0, 0.6, 0.8),
                     stamp_ns=T0 - 7)
        reader = PoseLogReader([path])
        tr, _ = reader.read_all()
        assert [reader.frames[tr.parent[0]], reader.frames[tr.child[0]]] == ["camera_link", "workpiece"]
        assert tr.stamp_ns.tolist() == [T0 - 7]
        np.testing.assert_array_equal(tr.translation[0], [1.0, 2.0, 3.0])
        np.testing.assert_array_equal(tr.rotation[0], [0.0, 0.0, 0.6, 0.8])


def test_schema_names_are_matched_by_what_they_name() -> None:
    for spelling in ("tf2_msgs/msg/TFMessage", "tf2_msgs/TFMessage", "tf2_msgs::msg::TFMessage", "tf/tfMessage"):
        assert schema_key(spelling) == ROS_TF
        assert decoder_for(POSE_DECODERS, "ros1", spelling).schema == ROS_TF
        assert decoder_for(POSE_DECODERS, "json", spelling).schema == ROS_TF


def _log_with_unread_topics(path: Path, with_door: bool = True) -> Path:
    """A JSON recording with the cell's world, tcp (and door) frames beside topics that cannot be read."""
    from mcap.writer import Writer
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="fixtures")
        tf_schema = w.register_schema("tf2_msgs/msg/TFMessage", "jsonschema", b"{}")
        tf = w.register_channel("/tf", "json", tf_schema)
        odom = w.register_channel("/odom", "json", w.register_schema("nav_msgs/msg/Odometry", "jsonschema", b"{}"))
        cbor = w.register_channel("/vision/door/pose", "cbor", w.register_schema(
            "geometry_msgs/msg/PoseStamped", "jsonschema", b"{}"))
        image = w.register_channel("/camera/image", "json", 0)
        frames = [("world", "tcp")] + ([("world", "door_marker")] if with_door else [])
        for k in range(3):
            t = T0 + k * S // 10
            msg = {"transforms": [{"header": {"stamp": {"sec": t // S, "nanosec": t % S}, "frame_id": p},
                                   "child_frame_id": c, "transform": {"translation": {"x": 0.1, "y": 0.2, "z": 0.3},
                                                                      "rotation": {"x": 0, "y": 0, "z": 0, "w": 1}}}
                                  for p, c in frames]}
            w.add_message(tf, t, json.dumps(msg).encode(), t)
            w.add_message(odom, t, json.dumps({"header": {}, "child_frame_id": "base", "pose": {
                "pose": {}, "covariance": []}}).encode(), t)
            w.add_message(cbor, t, b"\xa0", t)
            w.add_message(image, t, json.dumps({"width": 2, "data": "AAAA"}).encode(), t)
        w.finish()
    return path


def test_unknown_schemas_are_skipped_and_listed(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path, _CONFIG_TCP_DOOR))
    trace = ground_log([_log_with_unread_topics(tmp_path / "mixed.mcap")], config)
    assert trace.header["topics"] == ["/tf"]
    assert trace.header["stats"]["topics_not_read"] == {
        "/camera/image": "JSON messages without pose fields (no transform fields)",
        "/odom": "JSON messages without pose fields (no transform fields)",
        "/vision/door/pose": "geometry_msgs/msg/PoseStamped (jsonschema, cbor): geometry_msgs/msg/PoseStamped in "
                             "'cbor' encoding, which is not read"}


def test_an_entity_that_never_appears_names_the_pose_topics_not_read(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path, _CONFIG_TCP_DOOR))
    with pytest.raises(GroundingError) as info:
        ground_log([_log_with_unread_topics(tmp_path / "mixed.mcap", with_door=False)], config)
    message = str(info.value)
    assert "frame 'door_marker' of entity Door never appears" in message
    assert ("topics not read: /odom (JSON messages without pose fields (no transform fields)); /vision/door/pose "
            "(geometry_msgs/msg/PoseStamped (jsonschema, cbor): geometry_msgs/msg/PoseStamped in 'cbor' encoding, "
            "which is not read)") in message
    assert "/camera/image" not in message  # not a pose-looking topic


_CONFIG_TCP_DOOR = """\
version: 1
name: tcp_door
entities:
  - {name: World, frame: world, world: true}
  - {name: Gripper, frame: tcp, type: Gripper}
  - {name: Door, frame: door_marker, type: Door}
relations:
  - {reference: World, target: Gripper, threshold: 1.1, position_bins: 4, orientation_bins: 1}
  - {reference: World, target: Door, threshold: 1.1, position_bins: 4, orientation_bins: 1}
"""


# 2. tf2's rules -------------------------------------------------------------------------------------

def _tr(rows: list[tuple], static: bool = False) -> Transforms:
    """Transforms from (stamp, parent, child, translation, rotation) rows."""
    n = len(rows)
    return Transforms(np.array([r[0] for r in rows], np.int64), np.array([r[1] for r in rows], np.int32),
                      np.array([r[2] for r in rows], np.int32), np.array([r[3] for r in rows], float),
                      np.array([r[4] for r in rows], float), np.full(n, static), np.zeros(n, np.int32))


def test_an_edge_both_static_and_timed_takes_the_latest_to_arrive_as_tf2() -> None:
    tree = TransformTree(["world", "a"])
    tree.add(_tr([(5, 0, 1, (1.0, 0.0, 0.0), ID)], static=True))  # latched before the timed samples
    tree.add(_tr([(10, 0, 1, (2.0, 0.0, 0.0), ID), (20, 0, 1, (4.0, 0.0, 0.0), ID)]))
    tree.add(_tr([(15, 0, 1, (3.0, 0.0, 0.0), ID)], static=True))  # arrives between two timed samples
    p, _ = tree.edge_at(1, np.array([5, 9, 10, 14, 15, 19, 20, 99]))
    np.testing.assert_array_equal(p[:, 0], [1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0])
    assert tree.warnings == ["the edge 'world' → 'a' is published both as a static and as a timed transform; as in "
                             "tf2, the latest to arrive wins: the timed samples from the first one on, a static one "
                             "until the next timed sample"]
    assert tree.ready_time([1]) == 5


def test_a_later_static_transform_that_disagrees_wins_with_one_warning_naming_the_jump() -> None:
    tree = TransformTree(["world", "jaws"])
    tree.add(_tr([(0, 0, 1, (1.0, 0.0, 0.0), ID)], static=True))
    tree.add(_tr([(0, 0, 1, (1.0, 0.0, 0.0), ID)], static=True))  # re-latched, the same: no warning
    assert tree.warnings == []
    tree.add(_tr([(0, 0, 1, (1.0, 0.5, 0.0), ID)], static=True))
    tree.add(_tr([(0, 0, 1, (1.0, 0.7, 0.0), tuple(so3.from_axis_angle(np.array([0, 0, 1.0]), 0.5)))], static=True))
    p, _ = tree.edge_at(1, np.array([0, 10**18]))
    np.testing.assert_array_equal(p[:, 1], [0.7, 0.7])  # the latest wins, at all times
    assert tree.warnings == ["frame 'jaws': a later static transform (parent 'world') moves it by 0.500 m and 0.0°; "
                             "the latest wins, as in tf2"]


def test_a_frame_with_two_parents_takes_its_latest_samples_parent_at_each_time() -> None:
    tree = TransformTree(["world", "table", "tcp", "part"])
    tree.add(_tr([(0, 0, 1, (1.0, 0.0, 0.0), ID), (0, 0, 2, (0.0, 5.0, 0.0), ID)], static=True))
    tree.add(_tr([(10, 1, 3, (0.1, 0.0, 0.0), ID), (30, 2, 3, (0.0, 0.0, -0.2), ID),
                  (40, 1, 3, (0.3, 0.0, 0.0), ID)]))
    assert tree.warnings == ["frame 'part' has more than one parent: 'table' and 'tcp' (from t=30 ns); as in tf2, at "
                             "each time the parent of its latest sample counts"]
    times = np.array([10, 29, 30, 39, 40])
    assert tree.parent_changes(times).tolist() == [2, 4]
    assert [tree.chain(3, 0, at=int(t)) for t in (29, 30, 40)] == [[3, 1], [3, 2], [3, 1]]
    interpolating = TransformTree(["world", "table", "tcp", "part"], interpolate=True)
    interpolating.add(_tr([(10, 1, 3, (0.0, 0.0, 0.0), ID), (30, 2, 3, (1.0, 0.0, 0.0), ID)]))
    p, _ = interpolating.edge_at(3, np.array([20]))
    np.testing.assert_array_equal(p[:, 0], [0.0])  # tf2 does not blend samples of two parents: the earlier holds


def test_grounding_follows_a_frame_to_its_new_parent(tmp_path: Path) -> None:
    path = tmp_path / "picked.mcap"
    with Ros2Log(path) as log:  # the part on the table until 1.5 s, then in the gripper
        log.tf_static(T0, [("world", "table", (1.0, 0.0, 0.0), ID)], stamp_ns=0)
        for k in range(31):
            t = T0 + k * S // 10
            log.tf(t, [("world", "tcp", (0.5, 0.05 * k, 0.4), ID)])
            log.tf(t, [("table", "part", (0.1, 0.0, 0.0), ID) if k < 15 else ("tcp", "part", (0.0, 0.0, -0.1), ID)])
            if k in (10, 25):
                log.event(t, "grasp" if k == 10 else "release")
    config = load_config(write_config(tmp_path, _CONFIG_TCP_PART))
    trace = ground_log([path], config)
    assert trace.header["stats"]["warnings"] == [
        f"frame 'part' has more than one parent: 'table' and 'tcp' (from t={T0 + 15 * S // 10} ns); as in tf2, at "
        "each time the parent of its latest sample counts"]
    grasp, release = trace.events()
    np.testing.assert_allclose(grasp.poses["Part"][0], [1.1, 0.0, 0.0])  # on the table
    np.testing.assert_allclose(release.poses["Part"][0], [0.5, 0.05 * 25, 0.3])  # carried by the tcp
    np.testing.assert_allclose(trace.final_poses["Part"][0], [0.5, 1.5, 0.3])


_CONFIG_TCP_PART = """\
version: 1
name: tcp_part
entities:
  - {name: World, frame: world, world: true}
  - {name: Gripper, frame: tcp, type: Gripper}
  - {name: Part, frame: part, type: Part}
relations:
  - {reference: World, target: Part, threshold: 2.0, position_bins: 4, orientation_bins: 1}
  - {reference: Gripper, target: Part, threshold: 0.5, position_bins: 1, orientation_bins: 1}
"""


def _franka_like_log(path: Path) -> Path:
    """As the dataset recorder's JSON files: /tf_static and a first /tf logged at time 0, world → base both
    static and timed, base → fr3_link0 and a moving tcp on /tf."""
    with Ros2JsonLog(path) as log:
        log.tf_static(0, [("world", "base", (0.0, 0.0, 0.0), ID), ("base", "fr3_link0", (0.0, 0.0, 0.1), ID)],
                      stamp_ns=0)
        log.tf(0, [("world", "base", (0.0, 0.0, 0.0), ID)], stamp_ns=0)
        for k in range(31):
            t = T0 + k * S // 10
            log.tf(t, [("world", "base", (0.0, 0.0, 0.0), ID), ("fr3_link0", "tcp", (0.1 + 0.02 * k, 0.0, 0.3), ID)])
            if k == 5:
                log.event(t, "start reach")
            if k == 30:
                log.event(t, "stop")
    return path


def test_a_franka_like_json_recording_grounds_over_its_own_time(tmp_path: Path, cli) -> None:
    config = load_config(write_config(tmp_path, _CONFIG_TCP))
    path = _franka_like_log(tmp_path / "fr3.mcap")
    trace = ground_log([path], config)
    assert trace.header["time_range"] == [T0, T0 + 3 * S]
    assert trace.summary()["duration_s"] == 3.0
    assert trace.header["stats"]["unknown_time"] == 1  # the /tf message with neither stamp nor log time
    assert trace.header["stats"]["warnings"] == [
        "the edge 'world' → 'base' is published both as a static and as a timed transform; as in tf2, the latest "
        "to arrive wins: the timed samples from the first one on, a static one until the next timed sample"]
    assert [e.kind for e in trace.events()] == ["start", "stop"]
    code, out, err = cli(["ground", path, "-c", tmp_path / "cell.yaml", "-o", tmp_path / "fr3.jsonl"])
    assert code == 0, err
    assert "over 3.00 s" in out
    assert "warning: the edge 'world' → 'base' is published both as a static and as a timed" in err


_CONFIG_TCP = """\
version: 1
name: tcp
entities:
  - {name: World, frame: world, world: true}
  - {name: Gripper, frame: tcp, type: Gripper}
relations:
  - {reference: World, target: Gripper, threshold: 1.1, position_bins: 4, orientation_bins: 1}
"""


def test_stamps_on_a_simulated_clock_move_the_log_times_onto_it(tmp_path: Path) -> None:
    sim0 = 10 * S  # the simulation's clock starts at 10 s; the recorder logs wall time
    path = tmp_path / "sim.mcap"
    with Ros2Log(path) as log:
        log.tf_static(T0, [("world", "base", (0.0, 0.0, 0.0), ID)], stamp_ns=0)
        for k in range(31):
            log.tf(T0 + k * S // 10 + 3_000_000, [("base", "tcp", (0.1 + 0.02 * k, 0.0, 0.3), ID)],
                   stamp_ns=sim0 + k * S // 10)
        log.event(T0 + S // 2, "start reach")
        log.event(T0 + 3 * S, "stop")
    config = load_config(write_config(tmp_path, _CONFIG_TCP))
    trace = ground_log([path], config)
    offset = sim0 - T0 - 3_000_000  # measured on the first timed transform
    assert trace.header["time_range"] == [sim0, sim0 + 3 * S]
    assert [e.t_ns for e in trace.events()] == [T0 + S // 2 + offset, T0 + 3 * S + offset]
    late = ground_log([path], config, start=1.0)  # seconds from the log's first message, on the trace's clock
    assert late.header["time_range"][0] == T0 + offset + S


def test_a_static_transform_latched_before_the_recording_still_holds(tmp_path: Path) -> None:
    path = tmp_path / "latched.mcap"
    with Ros2JsonLog(path) as log:
        log.tf_static(T0, [("world", "base", (0.0, 0.0, 0.5), ID)], stamp_ns=T0 - 3600 * S)
        for k in range(11):
            log.tf(T0 + k * S // 10, [("base", "tcp", (0.1, 0.0, 0.1 * k), ID)])
    trace = ground_log([path], load_config(write_config(tmp_path, _CONFIG_TCP)))
    assert trace.header["time_range"] == [T0, T0 + S]
    np.testing.assert_allclose(trace.final_poses["Gripper"][0], [0.1, 0.0, 1.5])


# 3. Joint states and a URDF, as robot_state_publisher ---------------------------------------------

def _compose(transforms: list[tuple], link: str, root: str) -> np.ndarray:
    """A link's pose in `root` as a 4x4 matrix, from (parent, child, p, q) transforms."""
    by_child = {c: (p_, np.asarray(p), np.asarray(q)) for p_, c, p, q in transforms}
    m = np.eye(4)
    while link != root:
        parent, p, q = by_child[link]
        step = np.eye(4)
        step[:3, :3] = so3.to_matrix(q.reshape(1, 4))[0]
        step[:3, 3] = p
        m = step @ m
        link = parent
    return m


def test_forward_kinematics_match_yourdfpy() -> None:
    import yourdfpy
    robot = parse_urdf(ARM_URDF.read_text(), str(ARM_URDF))
    reference = yourdfpy.URDF.load(str(ARM_URDF), load_meshes=False, build_collision_scene_graph=False,
                                   load_collision_meshes=False)
    rng = np.random.default_rng(0)
    names = ["pan", "lift", "extend", "finger_left_joint"]
    configs = rng.uniform([-3, -2, 0, 0], [3, 2, 0.2, 0.04], (20, 4))
    moving = robot.joint_transforms(names, configs)
    fixed = robot.fixed_transforms()
    assert {c for _, c, _, _ in moving} == {"shoulder", "upper_arm", "forearm", "finger_left", "finger_right"}
    assert [c for _, c, _, _ in fixed] == ["flange"]  # the floating joint is not published
    for k, cfg in enumerate(configs):
        reference.update_cfg(dict(zip(names, cfg)))
        transforms = fixed + [(p_, c, p[k], q[k]) for p_, c, p, q in moving]
        for link in ("shoulder", "upper_arm", "forearm", "flange", "finger_left", "finger_right"):
            np.testing.assert_allclose(_compose(transforms, link, "base"), reference.get_transform(link, "base"),
                                       atol=1e-12)


def test_cdr_joint_states_are_read_as_mcap_ros2_support_reads_them(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from symbolctl.logs.cdr import joint_state as fast_joint_state
    from symbolctl.logs.decoders import joint_state

    path = tmp_path / "js.mcap"
    cases = [([], []), (["a"], [1.5]), (["joint_1", "j2", "gripper_finger_joint"], [0.1, -2.0, 1e-300]),
             (["abc", "defg"], [np.pi, -0.0])]
    with Ros2Log(path) as log:
        for k, (names, positions) in enumerate(cases):
            log.joint_state(T0 + k, names, positions, stamp_ns=T0 + 10**9 * k + 7)
    with open(path, "rb") as f:
        decoded = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert len(decoded) == len(cases)
    for _, _, message, ros in decoded:
        assert fast_joint_state(message.data) == joint_state(ros)  # the same stamp, names and doubles
    assert fast_joint_state(b"\x00\x00\x00\x00" + bytes(40)) is None  # big-endian CDR: the reference decoder's


def test_joint_states_follow_robot_state_publishers_rules() -> None:
    robot = parse_urdf(ARM_URDF.read_text(), "arm.urdf")
    moved = robot.joint_transforms(["extend", "unknown", "flange_joint"], np.array([[0.1, 1.0, 2.0]]))
    assert [c for _, c, _, _ in moved] == ["forearm"]  # names the URDF does not move are ignored
    mimic = dict((c, p) for _, c, p, _ in robot.joint_transforms(["finger_left_joint"], np.array([[0.03]])))
    np.testing.assert_allclose(mimic["finger_right"][0], [0.0, -0.02 - 0.03 + 0.001, 0.05])
    given = dict((c, p) for _, c, p, _ in robot.joint_transforms(["finger_left_joint", "finger_right_joint"],
                                                                 np.array([[0.03, -0.01]])))
    np.testing.assert_allclose(given["finger_right"][0], [0.0, -0.03, 0.05])  # a position given is kept
    beyond = dict((c, p) for _, c, p, _ in robot.joint_transforms(["extend"], np.array([[5.0]])))
    assert beyond["forearm"][0][0] > 4  # not clamped to the limits


def _urdf_sources(d: Path) -> dict[str, tuple[Path, dict]]:
    """The cell with its arm on /joint_states and the URDF in each of the places it may come from."""
    def description(log: Ros2Log, t: int) -> None:
        if t == T0:
            log.robot_description(t, CELL_URDF)
    out = {"topic": (write_cell_log(d / "topic.mcap", duration_s=3.0, arm_joint_states=True, extra=description), {}),
           "json-topic": (write_cell_log(d / "json-topic.mcap", duration_s=3.0, arm_joint_states=True,
                                         extra=description, log_class=Ros2JsonLog), {})}
    (d / "cell.urdf").write_text(CELL_URDF)
    out["--urdf"] = (write_cell_log(d / "plain.mcap", duration_s=3.0, arm_joint_states=True),
                     {"urdf": d / "cell.urdf"})
    for kind in ("attachment", "metadata"):
        def add(log: Ros2Log, t: int, kind: str = kind) -> None:
            if t == T0 + 2 * S:  # in the middle of the file: found through the summary's index
                if kind == "attachment":
                    log.w.add_attachment(t, t, "fr3.urdf", "application/xml", CELL_URDF.encode())
                else:
                    log.w.add_metadata("robot", {"robot_description": CELL_URDF})
        out[kind] = (write_cell_log(d / f"{kind}.mcap", duration_s=3.0, arm_joint_states=True, extra=add), {})
    return out


def test_joint_states_and_a_urdf_ground_to_the_same_states_as_the_links_on_tf(cell) -> None:
    d, config, reference = cell
    expected = _symbols_of(reference)
    for source, (path, options) in _urdf_sources(d).items():
        trace = ground_log([path], config, **options)
        assert _symbols(trace) == expected, source
        assert "/joint_states" in trace.header["topics"], source
        for got, want in zip(_records(trace), reference):
            if "poses" in want:
                for entity, pose in want["poses"].items():
                    np.testing.assert_allclose(got["poses"][entity]["position"], pose["position"], atol=1e-12)
                    np.testing.assert_allclose(got["poses"][entity]["orientation"], pose["orientation"], atol=1e-12)


def test_a_urdf_attached_at_the_end_of_a_file_without_summary_is_used_when_reached(cell) -> None:
    from mcap.writer import IndexType
    d, config, reference = cell

    def attach(log: Ros2JsonLog, t: int) -> None:
        if t == T0 + 3 * S:
            log.w.add_attachment(t, t, "robot_description.urdf", "text/xml", CELL_URDF.encode())
    path = write_cell_log(d / "late.mcap", duration_s=3.0, arm_joint_states=True, extra=attach,
                          log_class=Ros2JsonLog, chunk_size=4096, index_types=IndexType.NONE,
                          use_summary_offsets=False, repeat_channels=False, repeat_schemas=False,
                          use_statistics=False)
    from mcap.reader import make_reader
    with open(path, "rb") as f:
        assert make_reader(f).get_summary() is None  # no index to find the attachment by
    trace = ground_log([path], config)
    assert "/joint_states" in trace.header["topics"]
    assert _symbols(trace) == _symbols_of(reference)  # the joint states and the transforms beside them were kept


def _joint_states_beside_tf(path: Path, with_urdf: bool) -> Path:
    """The cell with its arm on /tf and on /joint_states (robot_state_publisher ran while recording)."""
    written: set[int] = set()

    def joint_states_too(log: Ros2Log, t: int) -> None:
        dt = t - T0
        if dt % 10_000_000 == 0 and dt <= 3 * S and t not in written:  # each arm tick (100 Hz), once
            written.add(t)
            log.joint_state(t, ARM_JOINTS, joint_angles(np.array([dt / 1e9]))[0])
        if t == T0 and with_urdf:
            log.robot_description(t, CELL_URDF)
    return write_cell_log(path, duration_s=3.0, extra=joint_states_too)


def test_joint_states_with_the_same_links_also_on_tf_give_the_same_symbols(cell) -> None:
    d, config, reference = cell
    trace = ground_log([_joint_states_beside_tf(d / "both.mcap", with_urdf=True)], config)
    assert trace.header["topics"] == ["/demo/events", "/joint_states", "/tf", "/tf_static"]
    assert _symbols(trace) == _symbols_of(reference)
    assert "warnings" not in trace.header["stats"]  # the same transforms twice: nothing to warn about


def test_joint_states_are_no_longer_decoded_once_the_chains_run_through_tf(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))

    def joint_states(log: Ros2Log, t: int) -> None:
        if t == T0:
            log.robot_description(t, CELL_URDF)
        if (t - T0) % 100_000_000 == 0:  # from 1 s on, joint states that cannot be read (5 positions, 6 names)
            log.joint_state(t, ARM_JOINTS, joint_angles(np.array([(t - T0) / 1e9]))[0][:5 if t - T0 >= S else 6])
    path = write_cell_log(tmp_path / "tf_and_js.mcap", duration_s=3.0, extra=joint_states, chunk_size=16_384)
    with pytest.raises(PoseLogError, match=r"a joint state on /joint_states at log time \d+ ns has 6 names and 5"):
        PoseLogReader([path]).read_all()  # read on their own, they are an error
    trace = ground_log([path], config)  # the arm is on /tf: after the first chunks they are not decoded
    assert trace.header["time_range"] == [T0, T0 + 3 * S]


def test_joint_states_beside_tf_without_a_urdf_are_listed_not_read(cell) -> None:
    d, config, reference = cell
    trace = ground_log([_joint_states_beside_tf(d / "no_urdf.mcap", with_urdf=False)], config)
    assert _records(trace) == reference
    assert trace.header["stats"]["topics_not_read"] == {
        "/joint_states": "sensor_msgs/msg/JointState without a URDF (give --urdf FILE, or record /robot_description)"}


def test_joint_states_without_a_urdf_are_named_when_the_tcp_never_appears(tmp_path: Path) -> None:
    config = load_config(write_config(tmp_path))
    path = write_cell_log(tmp_path / "no_urdf.mcap", duration_s=1.0, arm_joint_states=True)
    with pytest.raises(GroundingError, match=r"frame 'tcp' of entity Gripper never appears .*topics not read: "
                                             r"/joint_states \(sensor_msgs/msg/JointState without a URDF \(give "
                                             r"--urdf FILE, or record /robot_description\)\)"):
        ground_log([path], config)


def test_a_bad_urdf_is_one_line_naming_it(tmp_path: Path, cli) -> None:
    config = load_config(write_config(tmp_path))
    path = write_cell_log(tmp_path / "cell.mcap", duration_s=1.0, arm_joint_states=True)
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><joint name="j1" type="revolute"><parent link="a"/></joint></robot>')
    with pytest.raises(PoseLogError, match=r"bad\.urdf: URDF joint 'j1': it needs <parent link=\.\.\.> and "
                                           r"<child link=\.\.\.>"):
        ground_log([path], config, urdf=bad)
    bad.write_text("<robot")
    code, out, err = cli(["ground", path, "-c", tmp_path / "cell.yaml", "--urdf", bad])
    assert code == 2 and err.startswith("error: ") and "bad.urdf:1: the URDF is not XML" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "cell.jsonl").exists()
    code, out, err = cli(["ground", path, "-c", tmp_path / "cell.yaml", "--urdf", tmp_path / "none.urdf"])
    assert code == 2 and "none.urdf: no such file" in err


def test_ground_refuses_to_write_its_trace_over_the_urdf(tmp_path: Path, cli) -> None:
    write_config(tmp_path)
    urdf = tmp_path / "cell.urdf"
    urdf.write_text(CELL_URDF)
    path = write_cell_log(tmp_path / "js.mcap", duration_s=1.0, arm_joint_states=True)
    code, out, err = cli(["ground", path, "-c", tmp_path / "cell.yaml", "--urdf", urdf, "-o", urdf])
    assert code == 2 and "cell.urdf" in err and len(err.strip().splitlines()) == 1, err
    assert urdf.read_text() == CELL_URDF


def test_the_cli_grounds_joint_states_with_urdf(tmp_path: Path, cli) -> None:
    write_config(tmp_path)
    (tmp_path / "cell.urdf").write_text(CELL_URDF)
    path = write_cell_log(tmp_path / "js.mcap", duration_s=3.0, arm_joint_states=True)
    code, out, err = cli(["ground", path, "-c", tmp_path / "cell.yaml", "--urdf", tmp_path / "cell.urdf", "--json"])
    assert code == 0, err
    summary = json.loads(out)
    assert summary["entities_never_seen"] == [] and summary["warnings"] == [] and summary["events"] == 4
    assert summary["topics_not_read"] == {}
