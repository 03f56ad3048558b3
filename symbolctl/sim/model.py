"""The MuJoCo model of a cell (`symbolctl.formats.cell.Cell`) built around an arm.

Every geom is a real box, mesh or capsule, named after its box, which the collision checker measures
(MuJoCo's own distances); none collides in MuJoCo's dynamics (contype and conaffinity 0: the
simulator is kinematic), and the objects and articulations are mocap bodies (so an arm's keyframes
stay valid). The dynamic cell of `replay --physics` (`build_model(dynamics=...)`, `sim.physics`) is the
same description with every geom colliding, free objects and jointed articulations.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from symbolctl.errors import ConfigError, one_line
from symbolctl.formats.cell import DEFAULT_TCP_SITE, Box, Cell, CollisionRules
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import turn_down
from symbolctl.sim.collision import has_ancestor

DEFAULT_ROBOT = "a0509.xml"


DEFAULT_CELL = "cell.yaml"  # the machine-tending cell, shipped as package data beside the arm


@dataclass(frozen=True)
class CellModel:
    """The compiled model and where the simulator finds the arm and the cell in it."""

    model: mujoco.MjModel
    tcp_site: int
    chain: tuple[int, ...]          # body ids from the arm's root to the TCP site's body
    arm_joints: tuple[int, ...]     # joints on that chain (the IK's degrees of freedom)
    finger_joints: tuple[int, ...]  # every other joint of the arm (slide fingers)
    home: np.ndarray                # full qpos: the "home" keyframe, or qpos0
    mocap: dict[str, int]           # object or articulation name → its mocap index


def default_robot_path() -> Path:
    return Path(str(resources.files("symbolctl.sim").joinpath("assets", DEFAULT_ROBOT)))


def default_cell_path() -> Path:
    """The machine-tending cell's file, wherever symbolctl is installed (the default of `replay --cell`)."""
    return Path(str(resources.files("symbolctl.sim").joinpath("assets", DEFAULT_CELL)))


def build_model(cell: Cell, robot: str | os.PathLike[str] | None = None,
                tcp_site: str | None = None, dynamics: Callable[[mujoco.MjSpec, Cell, str], None] | None = None
                ) -> CellModel:
    """Compile the cell around the arm in `robot` (an MJCF path; default the cell's arm).

    With `dynamics` (`symbolctl.sim.dynamics.add_dynamics`), the same cell for MuJoCo's dynamics: every
    geom collides, each object is a free body and each articulation a body on its joint (not mocap
    bodies), and `dynamics(spec, cell, tcp_site)` adds what the arm needs (actuators, options) before it is compiled.

    Raises:
        ConfigError: the MJCF cannot be read or compiled, or has no site called `tcp_site`.
    """
    path = Path(robot) if robot is not None else (cell.robot or default_robot_path())
    site_name = tcp_site or (cell.tcp_site if robot is None else DEFAULT_TCP_SITE)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except (ValueError, mujoco.FatalError) as exc:
        raise ConfigError(f"{path}: cannot load the robot MJCF: {one_line(str(exc))}") from None
    _add_cell(spec, cell, dynamic=dynamics is not None)
    if dynamics is not None:
        dynamics(spec, cell, site_name)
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
        body = int(model.jnt_bodyid[j])
        if not has_ancestor(model, body, robot_root):
            continue  # the cell's (an object's free joint, a door's slide)
        if model.jnt_type[j] in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
            raise ConfigError(f"{path}: joint {model.joint(j).name!r} is free or ball; "
                              "an arm has hinge and slide joints only")
        if body in on_chain:
            arm_joints.append(j)
        else:
            finger_joints.append(j)
    if len(arm_joints) < 6:
        raise ConfigError(f"{path}: only {len(arm_joints)} joints between the root and site "
                          f"{site_name!r}; an arm needs 6 or more to reach a full pose")
    _check_allowed(cell.collision, model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    home = model.key_qpos[key].copy() if key >= 0 else model.qpos0.copy()
    mocap = {name: int(model.body_mocapid[model.body(name).id])
             for name in [o.name for o in cell.objects] + [a.name for a in cell.articulations]
             if model.body_mocapid[model.body(name).id] >= 0}
    return CellModel(model=model, tcp_site=site, chain=tuple(chain), arm_joints=tuple(arm_joints),
                     finger_joints=tuple(finger_joints), home=home, mocap=mocap)


def _check_allowed(rules: CollisionRules, model: mujoco.MjModel) -> None:
    """Every name of an allowed pair is a body or a geom of the cell or the arm (a typo allows nothing)."""
    bodies = [model.body(b).name for b in range(1, model.nbody)]
    known = set(bodies) | {model.geom(g).name for g in range(model.ngeom)}
    for i, pair in enumerate(rules.allowed):
        for name in pair:
            if name not in known:
                where = rules.allowed_at[i] if i < len(rules.allowed_at) else "collision.allowed"
                raise ConfigError(one_line(f"{where}: no body or geom {name!r} in the cell or the arm (bodies: "
                                           f"{', '.join(bodies)}; or a box's name)", 600))


_BOX = mujoco.mjtGeom.mjGEOM_BOX


# Contact bits of the dynamic cell: a cell geom collides with the arm and with the cell, an arm geom
# only with the cell (an arm's own links never collide: the motion planner keeps them apart).
CELL_CONTACT = {"contype": 1, "conaffinity": 3}


ARM_CONTACT = {"contype": 2, "conaffinity": 0}


_KINEMATIC = {"contype": 0, "conaffinity": 0}


def _geom(parent: Any, kind: Any = _BOX, dynamic: bool = False, **kwargs: Any) -> Any:
    # Real geoms a collision checker can use; they collide in MuJoCo's dynamics only in the dynamic cell.
    return parent.add_geom(type=kind, **(CELL_CONTACT if dynamic else _KINEMATIC), **kwargs)


def _box_geom(parent: Any, box: Box, dynamic: bool) -> None:
    _geom(parent, dynamic=dynamic, name=box.name, pos=box.pose.position, quat=so3.to_wxyz(box.pose.orientation),
          size=box.size / 2, rgba=list(box.rgba))


def _add_cell(spec: mujoco.MjSpec, cell: Cell, dynamic: bool = False) -> None:
    world = spec.worldbody
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    world.add_light(name="cell_key", pos=[0.2, -0.8, 2.0], dir=[0.1, 0.4, -1.0], diffuse=[0.6, 0.6, 0.6])
    for fixture in cell.fixtures:
        for box in fixture.boxes:
            _box_geom(world, box, dynamic)
    for frame in cell.frames:
        world.add_site(name=frame.name, pos=frame.pose.position, quat=so3.to_wxyz(frame.pose.orientation),
                       size=[0.005, 0, 0], rgba=[0.1, 0.6, 0.2, 0.6])
    for obj in cell.objects:
        spec.add_mesh(name=f"{obj.name}_shape", uservert=obj.vertices.ravel().tolist())
        body = world.add_body(name=obj.name, mocap=not dynamic, pos=[0, 0, -1])
        if dynamic:
            body.add_freejoint(name=obj.name)
        _geom(body, mujoco.mjtGeom.mjGEOM_MESH, dynamic, name=f"{obj.name}_shape", meshname=f"{obj.name}_shape",
              rgba=list(obj.rgba))
    for art in cell.articulations:
        body = world.add_body(name=art.name, mocap=not dynamic, pos=art.lower.position,
                              quat=so3.to_wxyz(art.lower.orientation))
        if dynamic:
            # the joint at the lower limit's pose, in the body's frame; its value runs over the range from 0
            inverse = art.lower.inverse()
            body.add_joint(name=art.name, type=mujoco.mjtJoint.mjJNT_SLIDE if art.joint == "slide"
                           else mujoco.mjtJoint.mjJNT_HINGE, axis=so3.rotate(inverse.orientation, art.axis),
                           pos=inverse.apply(art.pivot) if art.joint == "hinge" else [0, 0, 0],
                           range=[0.0, art.limits[1] - art.limits[0]], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
        for box in art.boxes:
            _box_geom(body, box, dynamic)
        h = art.handle
        _geom(body, mujoco.mjtGeom.mjGEOM_CAPSULE, dynamic, name=f"{art.name}_handle",
              size=[h.radius, h.length / 2, 0], pos=h.position, quat=so3.to_wxyz(so3.conjugate(turn_down(-h.axis))),
              rgba=[0.15, 0.15, 0.15, 1])
