"""A robot's URDF and its joint states as the transforms robot_state_publisher publishes, vectorised over messages.

robot_state_publisher (ros/robot_state_publisher, src/robot_state_publisher.cpp at 3.3.3, e0f77e6)
publishes, and this module computes the same:
- every fixed joint (and, as kdl_parser converts them, every planar or unknown one) once, as a
  static transform parent link → child link at the joint's origin (`publishFixedTransforms`);
  floating joints are skipped ("Floating joint is not supported");
- for each JointState message, each joint it names that is revolute, continuous or prismatic,
  stamped with the message's stamp: the joint's origin, then a rotation by the position about the
  joint's axis (revolute, continuous) or a translation by it along the axis (prismatic)
  (`publishTransforms`, `segment.pose(q)`); names the URDF does not move are ignored; positions are
  not clamped to the limits;
- a mimic joint, when the message names the joint it mimics and not the mimic joint itself, at
  `position · multiplier + offset` (`callbackJointState`: `joint_positions.insert`, which keeps a
  position the message gives).
Its `publish_frequency` throttle (dropping messages within 1/frequency of the last) is not applied:
every message counts, and the poses at the instants it would publish are the same.

A small parser of its own (xml.etree): the URDF's kinematics are five elements, and the libraries
that read URDF cost more than they give here (yourdfpy imports trimesh and lxml: 1.8 to 2.3 s
at import here, against 10 to 13 ms for xml.etree; MuJoCo merges fixed links into their parents,
so their frames are gone, and wants the meshes). The tests check the poses against yourdfpy's
forward kinematics.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from xml.parsers import expat

import numpy as np

from symbolctl.errors import PoseLogError
from symbolctl.geometry import so3
from symbolctl.inputs import MAX_FILE_BYTES
from symbolctl.values import problem_with, range_text

MOVING = ("revolute", "continuous", "prismatic")
TYPES = (*MOVING, "fixed", "floating", "planar")


@dataclass(frozen=True)
class Joint:
    """One URDF joint: parent link → child link at `origin` (translation, quaternion x y z w)."""

    name: str
    type: str
    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]
    axis: tuple[float, float, float]
    mimic: tuple[str, float, float] | None = None  # (joint mimicked, multiplier, offset)


@dataclass(frozen=True)
class Robot:
    """A URDF's joints; `where` names where it was read from (for messages)."""

    name: str
    joints: tuple[Joint, ...]
    where: str

    @property
    def links(self) -> set[str]:
        return {j.parent for j in self.joints} | {j.child for j in self.joints}

    def fixed_transforms(self) -> list[tuple[str, str, tuple[float, ...], tuple[float, ...]]]:
        """The static transforms: (parent, child, translation, rotation) of each joint that does not move."""
        return [(j.parent, j.child, j.translation, j.rotation) for j in self.joints
                if j.type not in MOVING and j.type != "floating"]

    def joint_transforms(self, names: Sequence[str], positions: np.ndarray
                         ) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """The moving joints' transforms for M messages naming the same joints: positions (M, len(names)).

        Returns (parent, child, translations (M, 3), rotations (M, 4)) per joint moved.
        """
        positions = np.asarray(positions, np.float64).reshape(-1, len(names))
        by_name = {j.name: j for j in self.joints}
        column = {n: k for k, n in enumerate(names)}
        values = {n: positions[:, k] for n, k in column.items()}
        for j in self.joints:
            if j.mimic is not None and j.name not in column and j.mimic[0] in column:
                values[j.name] = values[j.mimic[0]] * j.mimic[1] + j.mimic[2]
        out = []
        for name, q in values.items():
            j = by_name.get(name)
            if j is None or j.type not in MOVING:
                continue
            m = len(q)
            origin_q = np.broadcast_to(np.asarray(j.rotation), (m, 4))
            if j.type == "prismatic":
                p = np.asarray(j.translation) + so3.rotate(origin_q, np.asarray(j.axis) * q[:, None])
                rot = np.array(origin_q)
            else:
                p = np.broadcast_to(np.asarray(j.translation), (m, 3)).copy()
                rot = so3.multiply(origin_q, so3.from_axis_angle(np.asarray(j.axis), q))
            out.append((j.parent, j.child, p, rot))
        return out


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """URDF's rpy (fixed axes x, y, z: R = Rz(yaw)·Ry(pitch)·Rx(roll)) as a quaternion x y z w."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def _floats(text: str | None, n: int, default: tuple[float, ...], what: str, unit: str = "m") -> tuple[float, ...]:
    """`n` numbers of an attribute, each finite and within the range of `unit` (`symbolctl.values`)."""
    if text is None:
        return default
    try:
        values = tuple(float(x) for x in text.split())
    except ValueError:
        values = ()
    if len(values) != n or any(problem_with(v, unit) is not None for v in values):
        raise ValueError(f"{what} {text[:80]!r} is not {n} finite numbers {range_text(unit)}")
    return values


_COMMENT = re.compile(r"<!--(.*?)-->", re.DOTALL)


class _EntityDeclared(Exception):
    pass


def _xml_root(text: str, where: str) -> ET.Element:
    """The URDF's XML as urdfdom reads it (TinyXML): a BOM and `--` inside comments are accepted, which expat
    refuses; entities are never expanded (a DOCTYPE declaring one is refused at its declaration, so a
    billion-laughs file costs nothing). Errors name `where` and the line."""
    text = text.removeprefix("\ufeff")
    # Comments are dropped anyway: blank their dashes (same length, same lines) so expat reads past them.
    text = _COMMENT.sub(lambda m: "<!--" + m.group(1).replace("-", " ") + "-->", text)
    builder = ET.TreeBuilder()
    parser = expat.ParserCreate()

    def entity(name: str, *_: object) -> None:
        raise _EntityDeclared(name)

    parser.EntityDeclHandler = entity
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(text, True)
    except _EntityDeclared as exc:
        raise PoseLogError(f"{where}:{parser.CurrentLineNumber}: the URDF declares the XML entity {exc.args[0]!r}; "
                           "entities are not expanded") from None
    except expat.ExpatError as exc:
        raise PoseLogError(f"{where}:{exc.lineno}: the URDF is not XML: {expat.ErrorString(exc.code)} "
                           f"(column {exc.offset + 1})") from None
    return builder.close()


def parse_urdf(text: str, where: str) -> Robot:
    """A URDF's joints; a URDF that does not parse is a `PoseLogError` naming `where` (and the line, or the
    joint)."""
    if len(text) > MAX_FILE_BYTES:
        raise PoseLogError(f"{where}: the URDF has {len(text):,} characters, more than the {MAX_FILE_BYTES:,} an "
                           "input may have")
    root = _xml_root(text, where)
    if root.tag != "robot":
        raise PoseLogError(f"{where}: the URDF's root element is <{root.tag}>, not <robot>")
    joints = []
    for el in root.findall("joint"):
        name = el.get("name", "")
        try:
            kind = el.get("type", "")
            if kind not in TYPES:
                raise ValueError(f"type {kind!r} is not one of {', '.join(TYPES)}")
            parent, child = el.find("parent"), el.find("child")
            if parent is None or child is None or not parent.get("link") or not child.get("link"):
                raise ValueError("it needs <parent link=...> and <child link=...>")
            origin = el.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, 3, (0.0, 0.0, 0.0), "origin xyz")
            rpy = _floats(origin.get("rpy") if origin is not None else None, 3, (0.0, 0.0, 0.0), "origin rpy", "rad")
            axis_el = el.find("axis")
            axis = np.array(_floats(axis_el.get("xyz") if axis_el is not None else None, 3, (1.0, 0.0, 0.0),
                                    "axis xyz"))
            norm = float(np.linalg.norm(axis))
            if kind in MOVING and norm == 0:
                raise ValueError("its axis is zero")
            mimic_el = el.find("mimic")
            mimic = None
            if mimic_el is not None:
                mimic = (mimic_el.get("joint", ""),
                         _floats(mimic_el.get("multiplier"), 1, (1.0,), "mimic multiplier")[0],
                         _floats(mimic_el.get("offset"), 1, (0.0,), "mimic offset")[0])
        except ValueError as exc:
            raise PoseLogError(f"{where}: URDF joint {name!r}: {exc}") from None
        joints.append(Joint(name, kind, parent.get("link", ""), child.get("link", ""),
                            (xyz[0], xyz[1], xyz[2]), quaternion_from_rpy(*rpy),
                            tuple((axis / norm).tolist()) if norm else (1.0, 0.0, 0.0),  # type: ignore[arg-type]
                            mimic))
    return Robot(root.get("name", ""), tuple(joints), where)


def looks_like_urdf(text: str) -> bool:
    """Whether a text (an attachment, a metadata value) is a URDF."""
    return "<robot" in text[:4096]
