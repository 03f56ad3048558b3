"""The machine-tending cell: its geometry read from cell.yaml, and the MuJoCo model built around an arm.

cell.yaml is the one source of the numbers (DESIGN.md); the machine-tending cell's ships with the
package (`assets/cell.yaml`, `default_cell_path()`). The cell is built with `mujoco.MjSpec`
around any MJCF arm whose root body sits at the world origin (the world frame is the robot base):
the default is `assets/a0509.xml`; another arm is given by its MJCF path and the name of its TCP
site (e.g. MuJoCo Menagerie's `universal_robots_ur5e/ur5e.xml` with `--tcp-site attachment_site`).
Everything the cell adds is kinematic: the workpiece and the door are mocap bodies (so an arm's
keyframes stay valid) and no geom collides.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection

from symbolctl.errors import ConfigError, one_line
from symbolctl.files import YamlDoc, load_yaml
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose

DEFAULT_ROBOT = "a0509.xml"
DEFAULT_CELL = "cell.yaml"  # the machine-tending cell, shipped as package data beside the arm
DEFAULT_TCP_SITE = "tcp"

# A bevel's plane lies at this fraction of the distance from the centre to the edge it cuts. Only
# the picture and the rest heights of the bevel poses depend on it; the stable poses are cell.yaml's.
BEVEL_DEPTH = 0.8


@dataclass(frozen=True)
class StablePose:
    """A rest orientation of the workpiece's block on a flat surface (world frame, yaw fixed)."""

    name: str
    quaternion: np.ndarray
    loadable: bool


@dataclass(frozen=True)
class Cell:
    """The cell's geometry from cell.yaml, in SI units, quaternions x y z w."""

    path: Path
    scan_pose: Pose
    stand_position: np.ndarray
    stand_size: np.ndarray
    workpiece_size: np.ndarray
    workpiece_frame: np.ndarray  # the camera's workpiece frame in the block's axes (quaternion)
    stable_poses: tuple[StablePose, ...]
    door_size: np.ndarray
    door_closed: np.ndarray
    door_open: np.ndarray
    handle_offset: np.ndarray
    jaws: Pose

    @property
    def stand_top(self) -> float:
        return float(self.stand_position[2] + self.stand_size[2] / 2)

    def stable_pose(self, name: str) -> StablePose:
        """The stable pose called `name` ("Pose 3"; "3" and "p3" are accepted too)."""
        wanted = _pose_key(name)
        for pose in self.stable_poses:
            if _pose_key(pose.name) == wanted:
                return pose
        names = ", ".join(p.name for p in self.stable_poses)
        raise ConfigError(f"{self.path}: no stable pose {name!r} (there are: {names})")

    def nearest_stable_pose(self, block_quaternion: np.ndarray) -> tuple[StablePose, float]:
        """The stable pose nearest a block orientation, and the geodesic angle (rad) to it."""
        angles = [so3.angle(so3.multiply(so3.conjugate(s.quaternion), block_quaternion))[0]
                  for s in self.stable_poses]
        k = int(np.argmin(angles))
        return self.stable_poses[k], float(angles[k])


def _pose_key(name: str) -> str:
    text = str(name).strip().lower().replace(" ", "")
    for prefix in ("pose", "p"):
        if text.startswith(prefix) and text[len(prefix):].isdigit():
            return text[len(prefix):]
    return text


def load_cell(path: str | os.PathLike[str]) -> Cell:
    """Read and check cell.yaml; a bad value is a `ConfigError` naming its line."""
    doc = load_yaml(path)
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error((), "expected a mapping")
    if data.get("version") != 1:
        raise doc.error(("version",), f"unsupported cell version {data.get('version')!r} (expected 1)")
    wp = _section(doc, "workpiece")
    poses = []
    items = wp.get("stable_poses")
    if not isinstance(items, list) or not items:
        raise doc.error(("workpiece", "stable_poses"), "expected a non-empty list")
    for i, item in enumerate(items):
        at = ("workpiece", "stable_poses", i)
        if not isinstance(item, dict) or "name" not in item:
            raise doc.error(at, "expected {name, rotvec_deg[, loadable]}")
        rotvec = _vector(doc, at + ("rotvec_deg",), item.get("rotvec_deg"), 3)
        poses.append(StablePose(str(item["name"]), so3.from_rotation_vector(np.deg2rad(rotvec))[0],
                                bool(item.get("loadable", False))))
    if sum(p.loadable for p in poses) != 1:
        raise doc.error(("workpiece", "stable_poses"), "exactly one stable pose must be loadable")
    scan = _section(doc, "scan_pose")
    stand = _section(doc, "stand")
    door = _section(doc, "door")
    jaws = _section(doc, "jaws")
    return Cell(
        path=Path(path),
        scan_pose=Pose(_vector(doc, ("scan_pose", "position"), scan.get("position"), 3),
                       _quaternion(doc, ("scan_pose", "orientation"), scan.get("orientation"))),
        stand_position=_vector(doc, ("stand", "position"), stand.get("position"), 3),
        stand_size=_vector(doc, ("stand", "size"), stand.get("size"), 3, positive=True),
        workpiece_size=_vector(doc, ("workpiece", "size"), wp.get("size"), 3, positive=True),
        workpiece_frame=so3.from_rotation_vector(np.deg2rad(
            _vector(doc, ("workpiece", "frame_rotvec_deg"), wp.get("frame_rotvec_deg"), 3)))[0],
        stable_poses=tuple(poses),
        door_size=_vector(doc, ("door", "size"), door.get("size"), 3, positive=True),
        door_closed=_vector(doc, ("door", "closed_marker"), door.get("closed_marker"), 3),
        door_open=_vector(doc, ("door", "open_marker"), door.get("open_marker"), 3),
        handle_offset=_vector(doc, ("door", "handle_offset"), door.get("handle_offset"), 3),
        jaws=Pose(_vector(doc, ("jaws", "position"), jaws.get("position"), 3),
                  _quaternion(doc, ("jaws", "orientation"), jaws.get("orientation"))),
    )


def _section(doc: YamlDoc, key: str) -> dict[str, Any]:
    value = doc.data.get(key)
    if not isinstance(value, dict):
        raise doc.error((key,), "missing or not a mapping")
    return value


def _vector(doc: YamlDoc, at: tuple[Any, ...], value: Any, n: int, positive: bool = False) -> np.ndarray:
    ok = isinstance(value, list) and len(value) == n and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok:
        raise doc.error(at, f"expected a list of {n} numbers")
    out = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(out)) or (positive and np.any(out <= 0)):
        raise doc.error(at, "expected finite" + (" positive" if positive else "") + " numbers")
    return out


def _quaternion(doc: YamlDoc, at: tuple[Any, ...], value: Any) -> np.ndarray:
    q = _vector(doc, at, value, 4)
    norm = np.linalg.norm(q)
    if abs(norm - 1) > 1e-3:
        raise doc.error(at, f"quaternion (x y z w) has norm {norm:.4f}, expected 1")
    return q / norm


# --- the workpiece's shape -------------------------------------------------------------------

def contact_normal(pose: StablePose) -> np.ndarray:
    """The outward normal, in the block's axes, of the face the block rests on in `pose`."""
    return so3.rotate(so3.conjugate(pose.quaternion), np.array([0.0, 0.0, -1.0]))


def block_vertices(cell: Cell) -> np.ndarray:
    """Vertices (M, 3) of the block: a box of `workpiece.size` with one bevel per stable pose that
    rests on no box face (its plane at `BEVEL_DEPTH` of the way to the edge it cuts)."""
    half = cell.workpiece_size / 2
    planes = [np.concatenate([s * np.eye(3)[i], [-half[i]]]) for i in range(3) for s in (1.0, -1.0)]
    for pose in cell.stable_poses:
        n = contact_normal(pose)
        if np.max(np.abs(n)) < 1 - 1e-9:
            corner = np.sign(np.round(n, 9)) * half
            planes.append(np.concatenate([n, [-BEVEL_DEPTH * float(n @ corner)]]))
    hs = HalfspaceIntersection(np.array(planes), np.zeros(3))
    points = hs.intersections
    return points[ConvexHull(points).vertices]


def rest_height(vertices: np.ndarray, quaternion: np.ndarray) -> float:
    """Height of the block's centre above the surface it rests on, rotated by `quaternion`."""
    world = so3.rotate(np.asarray(quaternion)[None], vertices)
    return float(-world[:, 2].min())


# --- the MuJoCo model ------------------------------------------------------------------------

@dataclass(frozen=True)
class CellModel:
    """The compiled model and where the simulator finds the arm and the cell in it."""

    model: mujoco.MjModel
    tcp_site: int
    chain: tuple[int, ...]          # body ids from the arm's root to the TCP site's body
    arm_joints: tuple[int, ...]     # joints on that chain (the IK's degrees of freedom)
    finger_joints: tuple[int, ...]  # every other joint of the arm (slide fingers)
    home: np.ndarray                # full qpos: the "home" keyframe, or qpos0
    workpiece_mocap: int
    door_mocap: int
    block_vertices: np.ndarray


def default_robot_path() -> Path:
    return Path(str(resources.files("symbolctl.sim").joinpath("assets", DEFAULT_ROBOT)))


def default_cell_path() -> Path:
    """The machine-tending cell's file, wherever symbolctl is installed (the default of `replay --cell`)."""
    return Path(str(resources.files("symbolctl.sim").joinpath("assets", DEFAULT_CELL)))


def build_model(cell: Cell, robot: str | os.PathLike[str] | None = None,
                tcp_site: str | None = None) -> CellModel:
    """Compile the cell around the arm in `robot` (an MJCF path; default the A0509-like arm).

    Raises:
        ConfigError: the MJCF cannot be read or compiled, or has no site called `tcp_site`.
    """
    path = Path(robot) if robot is not None else default_robot_path()
    site_name = tcp_site or DEFAULT_TCP_SITE
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except (ValueError, mujoco.FatalError) as exc:
        raise ConfigError(f"{path}: cannot load the robot MJCF: {one_line(str(exc))}") from None
    vertices = block_vertices(cell)
    _add_cell(spec, cell, vertices)
    try:
        model = spec.compile()
    except (ValueError, mujoco.FatalError) as exc:
        raise ConfigError(f"{path}: cannot compile the cell around this robot: {one_line(str(exc))}") from None
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site_name)
    if site < 0:
        raise ConfigError(f"{path}: no site named {site_name!r} (give the TCP site with --tcp-site)")
    chain = []
    body = int(model.site_bodyid[site])
    while body != 0:
        chain.append(body)
        body = int(model.body_parentid[body])
    chain.reverse()
    robot_root = chain[0]
    on_chain = set(chain)
    arm_joints, finger_joints = [], []
    for j in range(model.njnt):
        jtype = model.jnt_type[j]
        if jtype in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
            raise ConfigError(f"{path}: joint {model.joint(j).name!r} is free or ball; "
                              "an arm has hinge and slide joints only")
        body = int(model.jnt_bodyid[j])
        if body in on_chain:
            arm_joints.append(j)
        elif _has_ancestor(model, body, robot_root):
            finger_joints.append(j)
    if len(arm_joints) < 6:
        raise ConfigError(f"{path}: only {len(arm_joints)} joints between the root and site "
                          f"{site_name!r}; an arm needs 6 or more to reach a full pose")
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    home = model.key_qpos[key].copy() if key >= 0 else model.qpos0.copy()
    return CellModel(
        model=model, tcp_site=site, chain=tuple(chain), arm_joints=tuple(arm_joints),
        finger_joints=tuple(finger_joints), home=home,
        workpiece_mocap=int(model.body_mocapid[model.body("workpiece").id]),
        door_mocap=int(model.body_mocapid[model.body("door").id]),
        block_vertices=vertices)


def _has_ancestor(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body != 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return False


_BOX = mujoco.mjtGeom.mjGEOM_BOX


def _geom(parent: Any, kind: Any = _BOX, **kwargs: Any) -> Any:
    return parent.add_geom(type=kind, contype=0, conaffinity=0, **kwargs)


def _add_cell(spec: mujoco.MjSpec, cell: Cell, vertices: np.ndarray) -> None:
    world = spec.worldbody
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    world.add_light(name="cell_key", pos=[0.2, -0.8, 2.0], dir=[0.1, 0.4, -1.0], diffuse=[0.6, 0.6, 0.6])
    _geom(world, mujoco.mjtGeom.mjGEOM_PLANE, name="table", size=[1.2, 1.2, 0.01], rgba=[0.72, 0.68, 0.6, 1])
    _geom(world, name="stand", pos=cell.stand_position, size=cell.stand_size / 2, rgba=[0.25, 0.4, 0.6, 1])

    spec.add_mesh(name="workpiece_block", uservert=vertices.ravel().tolist())
    wp = world.add_body(name="workpiece", mocap=True, pos=cell.stand_position + [0, 0, 0.1])
    _geom(wp, mujoco.mjtGeom.mjGEOM_MESH, name="workpiece_block", meshname="workpiece_block",
          rgba=[0.9, 0.55, 0.1, 1])

    door = world.add_body(name="door", mocap=True, pos=cell.door_closed)
    _geom(door, name="door_panel", size=cell.door_size / 2, rgba=[0.55, 0.6, 0.62, 0.85])
    handle = cell.handle_offset
    _geom(door, mujoco.mjtGeom.mjGEOM_CAPSULE, name="door_handle", size=[0.008, 0.04, 0],
          pos=handle, quat=[0.7071068, 0.7071068, 0, 0], rgba=[0.15, 0.15, 0.15, 1])
    face = -cell.door_size[0] / 2
    for dy in (-0.035, 0.035):
        _geom(door, name=f"door_handle_post{'ab'[dy > 0]}", size=[(face - handle[0]) / 2, 0.005, 0.005],
              pos=[(face + handle[0]) / 2, handle[1] + dy, handle[2]], rgba=[0.15, 0.15, 0.15, 1])

    _add_machine(world, cell)
    jaws_p, jaws_q = cell.jaws
    jaws = world.add_body(name="jaws", pos=jaws_p, quat=so3.to_wxyz(jaws_q))
    half = cell.workpiece_size / 2
    below = half[2] + 0.005
    steel = [0.45, 0.47, 0.5, 1]
    _geom(jaws, name="jaws_base", size=[half[0] + 0.02, half[1] + 0.03, 0.005], pos=[0, 0, -below], rgba=steel)
    _geom(jaws, mujoco.mjtGeom.mjGEOM_CYLINDER, name="jaws_column", size=[0.03, (jaws_p[2] - below) / 2],
          pos=[0, 0, -below - (jaws_p[2] - below) / 2], rgba=steel)
    for side in (-1, 1):
        _geom(jaws, name=f"jaw_{'lr'[side > 0]}", size=[half[0] * 0.8, 0.006, half[2]],
              pos=[0, side * (half[1] + 0.006), 0], rgba=[0.3, 0.3, 0.33, 1])


def _add_machine(world: Any, cell: Cell) -> None:
    """A machine housing behind the door: a front wall with the opening the door closes, and a
    translucent shell (so a camera outside sees the jaws)."""
    x = float(cell.door_closed[0]) + cell.door_size[0] / 2 + 0.006
    y0 = float(cell.door_closed[1]) - cell.door_size[1] / 2  # the opening, covered by the closed door
    y1 = float(cell.door_closed[1]) + cell.door_size[1] / 2
    z0 = float(cell.door_closed[2]) - cell.door_size[2] / 2
    z1 = float(cell.door_closed[2]) + cell.door_size[2] / 2
    top = z1 + 0.08
    ymin, ymax = y0 - 0.05, float(cell.door_open[1]) + cell.door_size[1] / 2
    depth = 0.45
    wall, shell = [0.78, 0.8, 0.74, 1], [0.78, 0.8, 0.74, 0.25]

    def box(name: str, lo: list[float], hi: list[float], rgba: list[float]) -> None:
        lo_a, hi_a = np.array(lo), np.array(hi)
        _geom(world, name=name, pos=(lo_a + hi_a) / 2, size=(hi_a - lo_a) / 2, rgba=rgba)

    t = 0.006
    box("machine_front_below", [x, y0, 0], [x + t, y1, z0], wall)
    box("machine_front_above", [x, y0, z1], [x + t, y1, top], wall)
    box("machine_front_post", [x, ymin, 0], [x + t, y0, top], wall)
    box("machine_front_side", [x, y1, 0], [x + t, ymax, top], wall)
    box("machine_back", [x + depth, ymin, 0], [x + depth + t, ymax, top], shell)
    box("machine_roof", [x, ymin, top], [x + depth + t, ymax, top + t], shell)
    box("machine_side_near", [x, ymin - t, 0], [x + depth, ymin, top], shell)
    box("machine_side_far", [x, ymax, 0], [x + depth, ymax + t, top], shell)
