"""The cell description (cell.yaml version 2): reading and checking it, shapes, supports, captures, articulations."""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import numpy as np
import pytest

from symbolctl.errors import ConfigError
from symbolctl.formats.cell import Placement
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import block_vertices, mass_properties, rest_height, stable_poses_of, support_of
from symbolctl.geometry.pose import Pose
from symbolctl.sim import Simulator  # before any other mujoco import: it sets MUJOCO_GL
from symbolctl.sim.model import build_model, default_cell_path

ROOT = Path(__file__).resolve().parents[1]
KITTING = ROOT / "demos/kitting/cell.yaml"
DOWN = np.array([1.0, 0.0, 0.0, 0.0])


def test_the_machine_tending_cell_in_version_2() -> None:
    cell = load_cell(default_cell_path())
    assert cell.name == "machine_tending" and cell.robot is None and cell.tcp_site == "tcp"
    assert [f.name for f in cell.fixtures] == ["table", "stand", "machine", "vice"]
    assert [o.name for o in cell.objects] == ["workpiece"] and [a.name for a in cell.articulations] == ["door"]
    assert list(cell.static_frames()) == ["jaws"]
    jaws = cell.frame("jaws")
    assert np.array_equal(jaws.pose.position, [0.5, 0.48, 0.2]) and jaws.capture.accepts == {"workpiece": ("Pose 0",)}
    # The housing is solid boxes with the opening the closed door covers: no box of the front wall
    # reaches into the opening (y 0.15 … 0.55, z 0.15 … 0.55 at x 0.361 … 0.367).
    opening = np.array([0.364, 0.35, 0.35])
    assert not any(np.all(np.abs(opening - b.pose.position) < b.size / 2) for b in cell.fixture("machine").boxes)
    door = cell.articulation("door")
    assert np.array_equal(door.lower.position, [0.35, 0.35, 0.35]) and np.array_equal(door.upper.position,
                                                                                        [0.35, 0.75, 0.35])


def test_every_geom_is_a_real_geom_that_does_not_collide_yet() -> None:
    cell = load_cell(KITTING)
    model = build_model(cell).model
    names = {model.geom(i).name for i in range(model.ngeom)}
    assert {"table", "tray_a_plate", "tray_b_plate", "wp1_shape", "wp2_shape"} <= names
    assert not model.geom_contype.any() and not model.geom_conaffinity.any()


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("old, new, message", [
    ("version: 2", "version: 1", r"version: unsupported cell version 1 \(expected 2\)"),
    ("    publish: true\n", "    publish: yes please\n", r"fixtures\.tray_a\.publish: expected true or false"),
    ("slot_a2: {fixture: tray_a,", "slot_a2: {fixture: tray_c,", r"frames\.slot_a2\.fixture: no fixture 'tray_c'"),
    ("  slot_b2: {fixture", "  slot_b2: {colour: red, fixture", r"frames\.slot_b2\.colour: unknown key"),
    ("name: tray_b_plate", "name: tray_a_plate", r"fixtures\.tray_b\.boxes\[0\]\.name: the name 'tray_a_plate' is "
     "used twice"),
    ("  wp2:\n", "  slot_a1:\n", r"objects\.slot_a1: the name 'slot_a1' is used twice"),
    ("start: {pose: flat, at: slot_a2}", "start: {pose: upright, at: slot_a2}", r"objects\.wp2\.start\.pose: wp2: "
     "no stable pose 'upright'"),
    ("start: {pose: flat, at: slot_a2}", "start: {pose: flat, at: slot_c9}", r"objects\.wp2\.start\.at: no frame "
     "'slot_c9'"),
    ("start: {pose: flat, at: slot_a2}", "start: {pose: flat, support: shelf}", r"objects\.wp2\.start\.support: no "
     "support 'shelf'"),
    ("box: [0.04, 0.04, 0.03]\n    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]\n    start: {pose: flat, "
     "at: slot_a2}", "box: [0.04, -0.04, 0.03]\n    start: {pose: flat, at: slot_a2}",
     r"objects\.wp2\.box: expected 3 numbers, each finite and from 0\.0001 to 1000 m; got \[0\.04, -0\.04"),
    ("size: [0.24, 0.14, 0.02], rgba: [0.3", "min: [0, 0, 0], max: [0.1, 0.1, 0], rgba: [0.3",
     r"fixtures\.tray_b\.boxes\[0\]\.max: expected max > min"),
    ("orientation: [1.0, 0.0, 0.0, 0.0]", "orientation: [1.0, 0.0, 0.0, 0.5]", r"arm\.scan_pose\.orientation: "
     "quaternion .x y z w. has norm 1.1180"),
    ("collision: {margin: 0.001}", "collision: {check: maybe}", r"collision\.check: expected true or false"),
    ("collision: {margin: 0.001}", "collision: {margin: -0.001}", r"collision\.margin: expected a number above 0"),
    ("collision: {margin: 0.001}", "collision: {allowed: stand}", r"collision\.allowed: expected a list of "
     r"\[name, name\] pairs"),
    ("collision: {margin: 0.001}", "collision: {allowed: [[stand, tray_a, tray_b]]}",
     r"collision\.allowed\[0\]: expected \[name, name\]"),
    ("collision: {margin: 0.001}", "collision: {margin: 0.001, depth: 2}", r"collision\.depth: unknown key"),
])
def test_bad_cells_are_one_line_errors_naming_the_line(tmp_path: Path, old: str, new: str, message: str) -> None:
    text = KITTING.read_text()
    assert old in text
    path = _write(tmp_path, text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=re.escape(f"{path}:") + r"\d+: " + message) as info:
        load_cell(path)
    line = int(str(info.value).split(":")[1])
    changed = text.replace(old, new, 1).splitlines()
    assert any(part in changed[line - 1] for part in re.split(r"[\s\n{}\[\],:]+", new) if len(part) > 2), \
        (line, changed[line - 1])


ARTICULATED = """\
version: 2
arm: {scan_pose: {position: [0.40, -0.30, 0.45], orientation: [1, 0, 0, 0]}}
collision: {check: false}  # the articulation's kinematics are tested here, not a path to its handle
fixtures:
  table: {boxes: [{name: table, min: [-1, -1, -0.04], max: [1, 1, 0]}]}
  cabinet: {position: [0.5, 0.3, 0.2], boxes: [{size: [0.3, 0.3, 0.4]}]}
articulations:
  lid:
    joint: hinge
    axis: [0, 0, 1]        # a door hinged at its left edge, swinging open about world z
    pivot: [0.34, 0.15, 0.2]
    limits: [0, 90]
    position: [0.34, 0.30, 0.2]
    states: {closed: 0, open: 90}
    start: closed
    marker: lid_marker
    handle: {position: [-0.03, 0.1, 0.0]}
    boxes: [{name: lid_panel, size: [0.01, 0.3, 0.3]}]
"""


def test_a_hinged_articulation_opens_along_its_arc(tmp_path: Path) -> None:
    sim = Simulator.from_cell(_write(tmp_path, ARTICULATED))
    lid = sim.cell.articulation("lid")
    assert sim.articulation_state("lid") == "closed"
    sim.set_articulation("lid", "open")
    marker = sim.marker_pose("lid")
    # 90° about z through the pivot: the marker 0.15 m from the pivot along +y turns to −x of it
    assert np.allclose(marker.position, [0.34 - 0.15, 0.15, 0.2], atol=1e-9)
    assert np.rad2deg(so3.angle(marker.orientation)[0]) == pytest.approx(90)
    sim.set_articulation("lid", 30.0)
    assert sim.joints["lid"] == pytest.approx(1 / 3) and sim.articulation_state("lid") is None
    # grasp the handle and pull it along its arc: the lid follows, clamped at its limits
    sim.set_articulation("lid", "closed")
    tool = so3.from_matrix(np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], dtype=float).T)[0]  # tool z along +x
    handle = sim.handle_pose("lid").position
    sim.execute_waypoints([{"pose": (handle, tool), "gripper": "close"}])
    assert sim.held == "lid"
    pulled = lid.pivot + so3.rotate(so3.from_axis_angle(lid.axis, np.deg2rad(40)), handle - lid.pivot)
    sim.execute_waypoints([{"pose": (pulled, tool), "gripper": "open"}])
    assert sim.joints["lid"] == pytest.approx(40 / 90, abs=1e-3) and sim.held is None
    with pytest.raises(ConfigError, match="lid: no state 'ajar'"):
        sim.set_articulation("lid", "ajar")
    with pytest.raises(ConfigError, match="outside the joint's limits"):
        sim.set_articulation("lid", 120.0)


def test_stable_poses_are_computed_from_the_convex_hull() -> None:
    size = np.array([0.06, 0.04, 0.03])
    vertices = block_vertices(size, (), None)
    poses = stable_poses_of(vertices)
    assert len(poses) == 6 and [p.name for p in poses] == [f"Pose {i}" for i in range(6)]
    heights = [rest_height(vertices, p.quaternion) for p in poses]
    assert heights == sorted(heights) and heights[0] == pytest.approx(0.015) and heights[-1] == pytest.approx(0.03)
    for p in poses:  # each rests flat on a face: the lowest vertices form a face of 4
        z = so3.rotate(p.quaternion[None], vertices)[:, 2]
        assert np.sum(np.abs(z - z.min()) < 1e-9) == 4


def test_a_cell_without_stable_poses_computes_them(tmp_path: Path) -> None:
    text = KITTING.read_text().replace("    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]\n    start: {pose: "
                                       "flat, at: slot_a2}", "    start: {pose: Pose 0, at: slot_a2}")
    cell = load_cell(_write(tmp_path, text))
    assert len(cell.object("wp2").stable_poses) == 6 and len(cell.object("wp1").stable_poses) == 1


def test_the_mass_properties_of_a_box_and_of_the_bevelled_workpiece() -> None:
    size = np.array([0.06, 0.04, 0.03])
    volume, centroid, inertia = mass_properties(block_vertices(size, (), None))
    assert volume == pytest.approx(np.prod(size)) and np.allclose(centroid, 0, atol=1e-15)
    assert np.allclose(inertia, np.diag([(size[1] ** 2 + size[2] ** 2), (size[0] ** 2 + size[2] ** 2),
                                         (size[0] ** 2 + size[1] ** 2)]) * volume / 12, rtol=1e-9, atol=1e-20)
    # the bevels take material off the -x and -y edges: uniformly dense, its centroid moves away from them
    workpiece = load_cell(default_cell_path()).object("workpiece")
    _, centroid, _ = mass_properties(workpiece.vertices)
    assert np.allclose(centroid * 1000, [0.583, 0.726, 0.256], atol=1e-3)


def test_every_stable_pose_of_the_shipped_workpiece_rests_3_mm_inside_its_face() -> None:
    workpiece = load_cell(default_cell_path()).object("workpiece")
    margins = {p.name: workpiece.support(p).margin * 1000 for p in workpiece.stable_poses}
    assert len(margins) == 9 and min(margins.values()) >= 3.0, margins
    assert workpiece.com_given and np.allclose(workpiece.centre_of_mass, [-0.009, -0.005, 0.002])
    # uniformly dense, Pose 7 would tip over its bevel's edge and Poses 6 and 8 rest within 1.1 mm of theirs
    _, centroid, _ = mass_properties(workpiece.vertices)
    uniform = {p.name: support_of(workpiece.vertices, p.quaternion, centroid).margin * 1000
               for p in workpiece.stable_poses}
    assert [round(uniform[f"Pose {i}"], 1) for i in (6, 7, 8)] == [1.1, -4.5, 0.7]


def test_a_support_polygon_is_the_face_and_an_edge_is_no_support() -> None:
    vertices = block_vertices(np.array([0.06, 0.04, 0.03]), (), None)
    flat = support_of(vertices, np.array([0.0, 0.0, 0.0, 1.0]), np.array([0.01, 0.0, 0.0]))
    assert flat.kind == "face" and len(flat.polygon) == 4 and np.allclose(flat.polygon[:, 2], -0.015)
    assert flat.margin == pytest.approx(0.02)  # 30 mm to the +x edge less 10 mm, 20 mm to the y edges
    edge = support_of(vertices, so3.from_axis_angle(np.array([1.0, 0.0, 0.0]), np.pi / 4), np.zeros(3))
    assert edge.kind == "edge" and edge.margin < 0


def test_a_given_stable_pose_that_tips_is_an_error_naming_its_margin(tmp_path: Path) -> None:
    text = default_cell_path().read_text()
    line = next(x for x in text.splitlines() if x.strip().startswith("centre_of_mass:"))
    path = _write(tmp_path, text.replace(line + "\n", ""))
    with pytest.raises(ConfigError, match=re.escape(f"{path}:") + r"\d+: objects\.workpiece\.stable_poses\[6\]: "
                       r"Pose 6 of workpiece is not stable: its centre of mass is only 1\.1 mm inside the face it "
                       r"rests on \(min_stability_mm: 2;") as info:
        load_cell(path)
    number = int(str(info.value).split(":")[1])
    assert "Pose 6" in text.replace(line + "\n", "").splitlines()[number - 1]
    path = _write(tmp_path, text.replace(line + "\n", "").replace("bevel_depth: 0.8", "min_stability_mm: 0.5\n"
                                                                     "    bevel_depth: 0.8"))
    with pytest.raises(ConfigError, match=r"stable_poses\[7\]: Pose 7 of workpiece is not stable: its centre of "
                       r"mass is 4\.5 mm outside the face it rests on \(min_stability_mm: 0\.5"):
        load_cell(path)
    path = _write(tmp_path, text.replace("centre_of_mass: [-0.009,", "centre_of_mass: [-0.031,"))
    with pytest.raises(ConfigError, match=r"objects\.workpiece\.centre_of_mass: the centre of mass must lie inside"):
        load_cell(path)


def test_a_computed_stable_pose_too_near_an_edge_is_dropped_with_a_note(tmp_path: Path) -> None:
    # a 40 x 40 x 30 mm block weighted 1 mm from its +x face: on the four faces around x it rests 1 mm from an edge
    text = KITTING.read_text().replace("    stable_poses: [{name: flat, rotvec_deg: [0, 0, 0]}]\n    start: {pose: "
                                       "flat, at: slot_a2}", "    centre_of_mass: [0.019, 0, 0]\n"
                                       "    start: {pose: Pose 0, at: slot_a2}")
    wp2 = load_cell(_write(tmp_path, text)).object("wp2")
    assert len(wp2.stable_poses) == 2 and len(wp2.notes) == 4
    assert all(abs(so3.rotate(so3.conjugate(p.quaternion), np.array([0.0, 0.0, -1.0]))[0]) > 0.99
               for p in wp2.stable_poses)  # on the +x and -x faces only
    assert "wp2: the face with normal [0.0, 1.0, 0.0] (box axes) is not a stable pose: the centre of mass is 1.0 mm " \
           "inside it, min_stability_mm is 2" in wp2.notes


def test_sim_check_shows_the_margins_of_every_stable_pose(tmp_path: Path, cli) -> None:
    code, out, _ = cli(["sim", "check", "--help"])
    assert code == 0 and "symbolctl sim check demos/kitting/cell.yaml --json" in out
    code, out, _ = cli(["sim", "check", default_cell_path()])
    assert code == 0
    rows = [line.split() for line in out.splitlines()]
    assert rows[1] == ["object", *[t for i in range(9) for t in ("Pose", str(i))]]
    assert rows[2] == ["workpiece", "8.0", "8.0", "6.0", "13.0", "13.0", "8.0", "3.5", "3.5", "3.5"]
    code, out, _ = cli(["sim", "check", default_cell_path(), "--json"])
    workpiece = json.loads(out)["objects"][0]
    assert code == 0 and workpiece["centre_of_mass"] == "given" and workpiece["min_stability_mm"] == 2
    seven = workpiece["stable_poses"][7]
    assert seven["name"] == "Pose 7" and seven["rests_on"] == "face" and seven["margin_mm"] == 3.54
    assert len(seven["support_polygon_mm"]) == 5
    bad = _write(tmp_path, default_cell_path().read_text().replace("centre_of_mass: [-0.009,", "centre_of_mass: [0.0,"))
    code, out, err = cli(["sim", "check", bad])
    assert code == 2 and out == "" and err.startswith("error: ") and len(err.strip().splitlines()) == 1
    assert "Pose 7 of workpiece is not stable: its centre of mass is" in err


@pytest.fixture(scope="module")
def kitting() -> Simulator:
    return Simulator.from_cell(KITTING, seed=1)


def test_the_kitting_cell_publishes_its_trays_and_slots(kitting: Simulator) -> None:
    static = {child: p for parent, child, p, _ in kitting.static_transforms() if parent == "world"}
    assert {"tray_a", "tray_b", "slot_a1", "slot_a2", "slot_b1", "slot_b2"} <= set(static)
    assert np.linalg.norm(static["slot_a1"] - static["slot_a2"]) == pytest.approx(0.10)
    assert set(kitting.scene()) == {"world", "tcp", "wp1", "wp2", "tray_a", "tray_b", "slot_a1", "slot_a2",
                                    "slot_b1", "slot_b2"}
    for wp, slot in (("wp1", "slot_a1"), ("wp2", "slot_a2")):
        assert kitting.resting(wp) == ("flat", "tray_a_plate")
        assert np.allclose(kitting.object_pose(wp).position, static[slot] + [0, 0, 0.015], atol=1e-12)


def test_a_release_comes_to_rest_on_the_support_beneath(kitting: Simulator) -> None:
    sim = Simulator(kitting.cell, kitting.cm)
    wp = sim.boxes["wp1"].position.copy()
    slot_b2 = sim.cell.frame("slot_b2").pose.position
    turned = so3.multiply(so3.from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.2), DOWN)
    sim.execute_waypoints([{"pose": (wp, DOWN), "gripper": "close"},
                           {"pose": (slot_b2 + [0.004, -0.003, 0.06], turned), "gripper": "open"}])
    assert sim.resting("wp1") == ("flat", "tray_b_plate")  # the yaw snaps back to the stable pose
    assert np.allclose(sim.boxes["wp1"].position, slot_b2 + [0.004, -0.003, 0.015], atol=1e-3)
    # off the trays: the table
    sim.execute_waypoints([{"pose": (sim.boxes["wp1"].position, DOWN), "gripper": "close"},
                           {"pose": (np.array([0.3, 0.0, 0.1]), DOWN), "gripper": "open"}])
    assert sim.resting("wp1") == ("flat", "table")


def test_arrange_puts_objects_where_observed_frames_have_them(kitting: Simulator) -> None:
    sim = Simulator(kitting.cell, kitting.cm)
    slot = sim.cell.frame("slot_b2").pose
    seen = Pose(slot.position + [0.0008, -0.0005, 0.0154], so3.from_axis_angle(np.array([1.0, 0, 0]), 0.01))
    sim.arrange({"wp2": seen, "wp1": sim.object_pose("wp1")})
    assert sim.resting("wp2") == ("flat", "tray_b_plate") and sim.resting("wp1") == ("flat", "tray_a_plate")
    assert np.allclose(sim.boxes["wp2"].position[:2], seen.position[:2]) and sim.boxes["wp2"].position[2] == 0.035
    sim.place("wp2", Placement("flat", at="slot_a2"))
    assert np.allclose(sim.object_pose("wp2").position, sim.cell.frame("slot_a2").pose.position + [0, 0, 0.015])


MACHINE_TENDING_NAMES = re.compile(r"workpiece|door_marker|\bdoor\b|jaws|\bstand\b|loadable|pose ?0", re.IGNORECASE)


def _named(path: Path) -> list[str]:
    """The identifiers and the string literals (not docstrings) of a module."""
    tree = ast.parse(path.read_text())
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)) and node.body
                  and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant)}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            out.append(node.id)
        elif isinstance(node, ast.Attribute):
            out.append(node.attr)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out.append(node.name)
        elif isinstance(node, ast.arg):
            out.append(node.arg)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            out.append(node.value)
    return out


def test_the_simulator_and_replay_name_no_machine_tending_frame() -> None:
    sources = sorted([*(ROOT / "symbolctl/sim").glob("*.py"), ROOT / "symbolctl/formats/cell.py",
                      ROOT / "symbolctl/formats/cell_yaml.py",
                      ROOT / "symbolctl/formats/script.py", *(ROOT / "symbolctl/execution").glob("*.py"),
                      ROOT / "symbolctl/commands/replay.py", ROOT / "symbolctl/commands/record.py"])
    offences = [f"{path.name}: {name!r}" for path in sources for name in _named(path)
                if MACHINE_TENDING_NAMES.search(name)]
    assert offences == []


def test_an_absent_object_is_neither_seen_nor_grasped(kitting: Simulator, tmp_path: Path) -> None:
    from symbolctl.formats.script import load_script
    from symbolctl.sim.perform import run_script

    sim = Simulator(kitting.cell, kitting.cm)
    script = tmp_path / "without_wp2.yaml"
    script.write_text("version: 1\ndwell_s: 0\narrange:\n  wp2: absent\nsegments:\n  - skill: look\n    steps:\n"
                      "      - scan_pose\n")
    run_script(load_script(script, sim.cell), sim)
    assert "wp2" not in sim.scene() and "wp2" not in {c for _, c, *_ in sim.camera_transforms()}
    assert sim.resting("wp2") is None
    sim.execute_waypoints([{"pose": (sim.boxes["wp2"].position, DOWN), "gripper": "close"}])
    assert sim.held is None
    sim.gripper("open")
    sim.place("wp2", Placement("flat", at="slot_b2"))
    assert "wp2" in sim.scene() and sim.resting("wp2") == ("flat", "tray_b_plate")
