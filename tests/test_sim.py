"""The simulated cell: IK, grasping, settling, the door, frames, recording format, snapshots."""

from __future__ import annotations

import dataclasses
import re
import zlib
from pathlib import Path

import numpy as np
import pytest

from symbolctl.errors import ConfigError, ReplayError
from symbolctl.formats.cell import CollisionRules, Placement
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import rest_height
from symbolctl.sim import NoGLBackendError, Simulator, render  # before any other mujoco import: it sets MUJOCO_GL
from symbolctl.sim.model import default_cell_path, default_robot_path

ROOT = Path(__file__).resolve().parents[1]
CELL = default_cell_path()
DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # tool z pointing down (the scan pose's orientation)
WP = "workpiece"  # the machine-tending cell's object, articulation and support names
DOOR = "door"


@pytest.fixture(scope="module")
def base_sim() -> Simulator:
    return Simulator.from_cell(CELL, seed=3)


@pytest.fixture
def sim(base_sim: Simulator) -> Simulator:
    # A fresh simulator per test without recompiling the model.
    return Simulator(base_sim.cell, base_sim.cm, seed=3)


def test_the_simulator_is_its_arm_over_one_world_state_and_one_camera(sim: Simulator) -> None:
    # the simulator's state is its world's (what scripts, replay and physics read), the frames its camera's
    assert sim.boxes is sim.world.boxes and sim.joints is sim.world.joints and sim.absent is sim.world.absent
    sim.gripper("close")  # at the scan pose, far from everything: holds nothing
    assert sim.held is sim.world.held is None
    assert sim.camera.world is sim.world and set(sim.scene()) == set(sim.camera.scene())
    tcp = sim.frame_pose("tcp")
    assert np.array_equal(tcp.position, sim.tcp().position) and np.array_equal(tcp.orientation, sim.tcp().orientation)


def _angle_deg(q1: np.ndarray, q2: np.ndarray) -> float:
    return float(np.rad2deg(so3.angle_between(q1, q2)[0]))


def _tool(z: np.ndarray, y: np.ndarray) -> np.ndarray:
    z = np.asarray(z, float) / np.linalg.norm(z)
    y = np.asarray(y, float) - (np.asarray(y, float) @ z) * z
    y /= np.linalg.norm(y)
    return so3.from_matrix(np.stack([np.cross(y, z), y, z], axis=1))[0]


def test_starts_at_the_scan_pose(sim: Simulator) -> None:
    p, q = sim.frame_poses()["tcp"]
    assert np.linalg.norm(p - sim.cell.scan_pose[0]) < 1e-3
    assert _angle_deg(q, sim.cell.scan_pose[1]) < 0.5
    assert sim.resting(WP) == ("Pose 0", "stand") and sim.articulation_state(DOOR) == "closed"


def test_ik_reaches_waypoints_within_tolerance(base_sim: Simulator) -> None:
    # The IK is tested here, not the paths between the targets (tests/test_motion.py): no collision check.
    sim = Simulator(dataclasses.replace(base_sim.cell, collision=CollisionRules(check=False)), base_sim.cm, seed=3)
    targets = [((0.45, -0.2, 0.2), DOWN), ((0.3, 0.3, 0.4), _tool([1, 0, -1], [0, 1, 0])),
               ((0.5, -0.1, 0.15), _tool([0, -1, -1], [1, 0, 0]))]
    for p, q in targets:
        sim.execute_waypoints([{"pose": (np.array(p), q), "gripper": None}])
        tp, tq = sim.frame_poses()["tcp"]
        assert np.linalg.norm(tp - p) < 1e-3
        assert _angle_deg(tq, q) < 0.5
    assert np.all(sim.q >= sim.ik.lower) and np.all(sim.q <= sim.ik.upper)


def test_ik_is_deterministic(base_sim: Simulator) -> None:
    target = (np.array([0.35, 0.25, 0.3]), _tool([1, 0, -1], [0, 1, 0]))
    a = base_sim.ik.solve(*target, base_sim.q)
    b = base_sim.ik.solve(*target, base_sim.q)
    assert a.reached and np.array_equal(a.q, b.q)


def test_unreachable_waypoint_fails_the_step_naming_it(sim: Simulator) -> None:
    before = sim.q.copy()
    with pytest.raises(ReplayError, match=r"waypoint 2/2 \(far away\): unreachable: \d+\.\d mm"):
        sim.execute_waypoints([{"pose": (np.array([0.4, -0.2, 0.3]), DOWN), "gripper": None},
                               {"pose": (np.array([1.3, 0.0, 0.3]), DOWN), "gripper": None, "label": "far away"}])
    assert not np.array_equal(sim.q, before)  # it moved to the first waypoint, and stopped there
    assert np.linalg.norm(sim.frame_poses()["tcp"][0] - [0.4, -0.2, 0.3]) < 1e-3


def test_a_joint_limit_fails_the_step(tmp_path: Path) -> None:
    # The same arm with the elbow limited to ±30°: the scan pose needs ~34°.
    xml = default_robot_path().read_text()
    xml = xml.replace('name="joint3" range="-2.7925 2.7925"', 'name="joint3" range="-0.35 0.35"')
    robot = tmp_path / "a0509_stiff.xml"
    robot.write_text(xml)
    with pytest.raises(ReplayError, match=r"scan pose is unreachable.*at the limit of|scan pose is unreachable"):
        Simulator.from_cell(CELL, robot=robot)
    xml = default_robot_path().read_text().replace('name="joint3" range="-2.7925 2.7925"',
                                                   'name="joint3" range="-1.2 1.2"')
    robot.write_text(xml)
    sim = Simulator.from_cell(CELL, robot=robot)
    with pytest.raises(ReplayError, match=r"at the limit of joint3"):
        sim.execute_waypoints([{"pose": (np.array([0.15, -0.1, 0.2]), DOWN), "gripper": None}])


def test_grasp_moves_the_workpiece_rigidly_with_the_tcp(sim: Simulator) -> None:
    centre = sim.boxes[WP][0].copy()
    tool = _tool([0, 0, -1], [0, 1, 0])
    sim.execute_waypoints([{"pose": (centre + [0, 0, 0.08], tool), "gripper": None},
                           {"pose": (centre, tool), "gripper": "close"}])
    assert sim.held == WP
    tcp0, wp0 = sim.frame_poses()["tcp"], sim.object_pose(WP)
    turned = _tool([0, -1, -1], [1, 0, 0])
    sim.execute_waypoints([{"pose": (centre + [0.05, 0.02, 0.15], turned), "gripper": None}])
    tcp1, wp1 = sim.frame_poses()["tcp"], sim.object_pose(WP)
    rel0, rel1 = wp0.relative_to(tcp0), wp1.relative_to(tcp1)
    assert _angle_deg(rel0.orientation, rel1.orientation) < 1e-6
    assert np.allclose(rel0.position, rel1.position, atol=1e-9)
    assert np.linalg.norm(wp1[0] - centre - [0.05, 0.02, 0.15]) < 1e-3
    assert sim.resting(WP) is None


def test_closing_far_from_everything_grasps_nothing(sim: Simulator) -> None:
    sim.execute_waypoints([{"pose": (np.array([0.3, -0.3, 0.3]), DOWN), "gripper": "close"}])
    assert sim.held is None


def test_release_settles_into_the_nearest_stable_pose(sim: Simulator) -> None:
    obj, stand = sim.cell.object(WP), sim.cell.support("stand")
    centre = sim.boxes[WP][0].copy()
    grasp = _tool([0, 0, -1], [1, 0, 0])
    turn = so3.from_axis_angle(np.array([1.0, 0.0, 0.0]), np.deg2rad(78.0))  # nearest: Pose 2 (90° about x)
    above = stand.pose.position + [0.01, -0.02, 0.10]
    sim.execute_waypoints([{"pose": (centre, grasp), "gripper": "close"},
                           {"pose": (above, so3.multiply(turn, grasp)), "gripper": "open"}])
    assert sim.held is None
    assert sim.resting(WP) == ("Pose 2", "stand")
    p, q = sim.boxes[WP]
    assert _angle_deg(q, obj.stable_pose("Pose 2").quaternion) < 1e-6
    assert p[2] == pytest.approx(stand.top + rest_height(obj.vertices, q))
    assert np.allclose(p[:2], above[:2], atol=1e-3)  # it drops straight down


def test_a_part_released_a_little_into_the_stand_rests_on_it_not_under_it(sim: Simulator) -> None:
    # A learnt place waypoint carries the camera's millimetre of error: the part may be let go with its
    # lowest point 3 mm inside the stand's top. It rests on the stand (it fell through it to the table).
    centre = sim.boxes[WP][0].copy()
    sim.execute_waypoints([{"pose": (centre, DOWN), "gripper": "close"}])
    sim.collisions = None  # the point here is where it settles, not the check of the motion into the stand
    sim.execute_waypoints([{"pose": (centre - [0.0, 0.0, 0.003], DOWN), "gripper": "open"}])
    assert sim.resting(WP) == ("Pose 0", "stand")
    assert sim.boxes[WP][0][2] == pytest.approx(centre[2])


def test_release_beside_the_stand_lands_on_the_table(sim: Simulator) -> None:
    centre = sim.boxes[WP][0].copy()
    sim.execute_waypoints([{"pose": (centre, DOWN), "gripper": "close"},
                           {"pose": (np.array([0.4, 0.0, 0.2]), DOWN), "gripper": "open"}])
    assert sim.resting(WP) == ("Pose 0", "table")
    assert sim.boxes[WP][0][2] == pytest.approx(rest_height(sim.cell.object(WP).vertices, sim.boxes[WP][1]))


def test_jaws_capture_the_loadable_pose(sim: Simulator) -> None:
    cell = sim.cell
    tool = _tool([1, 0, -1], [0, 1, 0])
    jaws = cell.frame("jaws").pose.position
    sim.set_articulation(DOOR, "open")
    sim.execute_waypoints([{"pose": (sim.boxes[WP][0].copy(), tool), "gripper": "close"},
                           {"pose": (jaws - 0.25 * np.array([1, 0, -1]) / np.sqrt(2), tool), "gripper": None},
                           {"pose": (jaws + [0.005, -0.004, 0.006], tool), "gripper": "open"}])
    assert sim.resting(WP) == ("Pose 0", "jaws")
    assert np.array_equal(sim.boxes[WP][0], jaws)
    assert _angle_deg(sim.boxes[WP][1], cell.object(WP).stable_pose("Pose 0").quaternion) < 1e-6


def test_door_slides_along_its_rail_within_its_stroke(sim: Simulator) -> None:
    door = sim.cell.articulation(DOOR)
    closed, opened = door.lower.position, door.upper.position
    tool = _tool([1, 0, -1], [1, 0, 1])
    handle = sim.handle_pose(DOOR).position
    sim.execute_waypoints([{"pose": (handle, tool), "gripper": "close"}])
    assert sim.held == DOOR
    sim.execute_waypoints([{"pose": (handle + [0.0, 0.2, 0.0], tool), "gripper": None}])
    assert sim.marker_pose(DOOR).position == pytest.approx(closed + [0, 0.2, 0], abs=1e-6)
    sim.execute_waypoints([{"pose": (handle + [-0.01, 0.46, 0.01], tool), "gripper": None}])  # past the stroke
    assert sim.joints[DOOR] == 1.0 and sim.articulation_state(DOOR) == "open"
    assert np.allclose(sim.frame_poses()["door_marker"][0], opened)
    sim.execute_waypoints([{"pose": (handle + [0.0, -0.1, 0.0], tool), "gripper": "open"}])
    assert sim.joints[DOOR] == 0.0 and sim.held is None
    assert np.allclose(sim.frame_poses()["door_marker"][0], closed)
    sim.execute_waypoints([{"pose": (handle + [0.0, 0.2, 0.0], tool), "gripper": None}])
    assert sim.joints[DOOR] == 0.0  # released: moving the gripper no longer moves the door


def test_every_stable_pose_the_jaws_and_the_handle_are_reachable_from_the_scan_pose(base_sim: Simulator) -> None:
    cell = base_sim.cell
    obj, stand, door = cell.object(WP), cell.support("stand"), cell.articulation(DOOR)
    scan_q = base_sim.q
    targets = []
    for pose in obj.stable_poses:
        centre = stand.pose.position + [0, 0, stand.size[2] / 2 + rest_height(obj.vertices, pose.quaternion)]
        targets.append((pose.name, centre, DOWN))
    targets.append(("jaws", cell.frame("jaws").pose.position, _tool([1, 0, -1], [0, 1, 0])))
    for name, marker in (("closed handle", door.lower.position), ("open handle", door.upper.position)):
        targets.append((name, marker + door.handle.position, _tool([1, 0, -1], [1, 0, 1])))
    for name, p, q in targets:
        result = base_sim.ik.solve(p, q, scan_q)
        assert result.reached, (name, result.position_error, result.angle_error)


def test_frame_poses_and_scene(sim: Simulator) -> None:
    frames = sim.frame_poses()
    expected = {"world", "base_link", "link1", "link2", "link3", "link4", "link5", "link6", "tool0", "tcp",
                "workpiece", "door_marker", "jaws"}
    assert set(frames) == expected
    for p, q in frames.values():
        assert p.shape == (3,) and q.shape == (4,) and abs(np.linalg.norm(q) - 1) < 1e-9
    # The tool flange and the TCP are 130 mm apart along the tool axis.
    tool0, tcp = frames["tool0"], frames["tcp"]
    assert np.allclose(tcp[0] - tool0[0], so3.rotate(tool0[1], np.array([0, 0, 0.13])), atol=1e-9)
    # The camera's workpiece frame is the block's rotation composed with cell.yaml's frame offset.
    assert _angle_deg(frames["workpiece"][1], sim.cell.object(WP).frame.orientation) < 1e-6  # Pose 0 = identity
    scene = sim.scene()
    assert set(scene) == {"world", "tcp", "workpiece", "door_marker", "jaws"}
    errors = [np.linalg.norm(sim.scene()["workpiece"][0] - frames["workpiece"][0]) for _ in range(400)]
    assert 0.6e-3 < float(np.sqrt(np.mean(np.square(errors)))) < 1.4e-3  # ~1 mm RMS
    angles = [_angle_deg(sim.scene()["door_marker"][1], frames["door_marker"][1]) for _ in range(400)]
    assert 0.3 < float(np.sqrt(np.mean(np.square(angles)))) < 0.7  # ~0.5° RMS
    quiet = Simulator(sim.cell, sim.cm, noise=False).scene()
    assert np.array_equal(quiet["workpiece"][0], frames["workpiece"][0])


def test_noise_is_seeded(base_sim: Simulator) -> None:
    a = Simulator(base_sim.cell, base_sim.cm, seed=11).scene()["workpiece"]
    b = Simulator(base_sim.cell, base_sim.cm, seed=11).scene()["workpiece"]
    c = Simulator(base_sim.cell, base_sim.cm, seed=12).scene()["workpiece"]
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_place_accepts_pose_names_and_rejects_unknown(sim: Simulator) -> None:
    sim.place(WP, Placement("p6", support="stand"))
    assert sim.resting(WP) == ("Pose 6", "stand")
    sim.place(WP, Placement("Pose 4", support="stand"))
    assert sim.resting(WP) == ("Pose 4", "stand")
    with pytest.raises(ConfigError, match="no stable pose 'Pose 12'"):
        sim.place(WP, Placement("Pose 12", support="stand"))
    with pytest.raises(ConfigError, match="no support 'shelf'"):
        sim.place(WP, Placement("Pose 4", support="shelf"))


def test_bad_cell_and_robot_are_config_errors(tmp_path: Path) -> None:
    text = CELL.read_text().replace("box: [0.06, 0.04, 0.03]", "box: [0.06, 0.04]")
    bad = tmp_path / "cell.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError, match=re.escape(f"{bad}:") + r"\d+: objects\.workpiece\.box: expected a list of 3"):
        Simulator.from_cell(bad)
    with pytest.raises(ConfigError, match="no site named 'gripper_tip'"):
        Simulator.from_cell(CELL, tcp_site="gripper_tip")
    with pytest.raises(ConfigError, match="cannot load the robot MJCF"):
        Simulator.from_cell(CELL, robot=tmp_path / "missing.xml")


def test_render_one_frame(sim: Simulator, tmp_path: Path) -> None:
    out = tmp_path / "frame.png"
    try:
        sim.render(out, width=160, height=120)
    except NoGLBackendError as exc:
        pytest.skip(f"skipped: no GL backend ({exc})")
    finally:
        sim.close()
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    raw = zlib.decompress(data[data.index(b"IDAT") + 4:data.index(b"IEND") - 8])
    image = np.frombuffer(raw, dtype=np.uint8).reshape(120, 1 + 160 * 3)[:, 1:].reshape(120, 160, 3)
    assert image.std() > 10  # not a blank frame


@pytest.mark.parametrize("failure", [ImportError("libEGL.so.1: cannot open shared object file"),
                                     RuntimeError("Cannot create an EGL context."),
                                     render.mujoco.FatalError("an OpenGL platform library has not been loaded")])
def test_a_gl_context_failure_is_no_gl_backend(sim: Simulator, tmp_path: Path, monkeypatch, failure) -> None:
    def no_context(*args, **kwargs):
        raise failure

    monkeypatch.setattr(render.mujoco, "Renderer", no_context)
    with pytest.raises(NoGLBackendError, match="no GL backend for offscreen rendering .MUJOCO_GL=") as info:
        sim.render(tmp_path / "frame.png", width=160, height=120)
    assert str(failure).split()[0] in str(info.value)
    assert not (tmp_path / "frame.png").exists()


def test_gl_disabled_by_mujoco_gl_is_no_gl_backend(sim: Simulator, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("MUJOCO_GL", "disable")
    with pytest.raises(NoGLBackendError, match="MUJOCO_GL=disable"):
        sim.render(tmp_path / "frame.png", width=160, height=120)


def test_other_renderer_errors_are_not_taken_for_a_missing_gl_backend(sim: Simulator, tmp_path: Path,
                                                                      monkeypatch) -> None:
    # A frame larger than the model's offscreen buffer: MuJoCo refuses it before any GL call.
    with pytest.raises(ValueError, match="framebuffer width"):
        sim.render(tmp_path / "frame.png", width=4000, height=120)

    def broken(*args, **kwargs):
        raise TypeError("a bug in the renderer")

    monkeypatch.setattr(render.mujoco, "Renderer", broken)
    with pytest.raises(TypeError, match="a bug in the renderer"):
        sim.render(tmp_path / "frame.png", width=160, height=120)
    assert not (tmp_path / "frame.png").exists()


def test_another_arm_through_robot_and_tcp_site(tmp_path: Path) -> None:
    # The built-in arm under other names stands in for a Menagerie checkout (UR5e, Panda).
    xml = default_robot_path().read_text()
    for old, new in (('"base_link"', '"base"'), ('"link1"', '"shoulder_link"'), ('"link6"', '"wrist_3_link"'),
                     ('site name="tcp"', 'site name="gripper_tip"')):
        xml = xml.replace(old, new)
    robot = tmp_path / "other_arm.xml"
    robot.write_text(xml)
    sim = Simulator.from_cell(CELL, robot=robot, tcp_site="gripper_tip")
    frames = sim.frame_poses()
    assert {"base", "shoulder_link", "wrist_3_link", "tcp", "workpiece", "door_marker", "jaws"} <= set(frames)
    assert "link1" not in frames
    assert np.linalg.norm(frames["tcp"][0] - sim.cell.scan_pose[0]) < 1e-3
    static = {(parent, child) for parent, child, _, _ in sim.static_transforms()}
    assert ("world", "base") in static and ("tool0", "tcp") in static
