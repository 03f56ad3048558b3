"""A cell for any task, as symbolctl holds it: its fixtures, frames, movable objects and articulations.

SI units (metres, radians), quaternions x y z w, world poses. Read from `cell.yaml` by
`symbolctl.formats.cell_yaml.load_cell` (the file's keys and rules are described there); the MuJoCo
model is built from a cell by `sim.model`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, TypeVar

import numpy as np

from symbolctl.errors import ConfigError
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import StablePose, Support, support_of
from symbolctl.geometry.pose import Pose

DEFAULT_TCP_SITE = "tcp"
_UPRIGHT = 1e-9  # a box whose z axis is this close to world z has a support face on top
MIN_STABILITY_MM = 2.0  # default: a stable pose's centre of mass at least this far inside the face it rests on


class _HasName(Protocol):
    @property
    def name(self) -> str: ...


Named = TypeVar("Named", bound=_HasName)

@dataclass(frozen=True)
class Box:
    """A solid box: its centre pose in the world and its full extents."""

    name: str
    pose: Pose
    size: np.ndarray
    rgba: tuple[float, ...]

    @property
    def upright(self) -> bool:
        return bool(np.linalg.norm(so3.rotate(self.pose.orientation, np.array([0.0, 0.0, 1.0])) - [0, 0, 1])
                    < _UPRIGHT)

    @property
    def top(self) -> float:
        return float(self.pose.position[2] + self.size[2] / 2)

    def covers(self, point: np.ndarray) -> bool:
        """Whether `point` lies above (or below) the box's footprint."""
        local = self.pose.to_local(point)
        return bool(np.all(np.abs(local[:2]) <= self.size[:2] / 2))


@dataclass(frozen=True)
class Fixture:
    name: str
    pose: Pose
    boxes: tuple[Box, ...]  # world poses
    publish: bool


@dataclass(frozen=True)
class Capture:
    """A holder: an object released within `radius` in an accepted stable pose is held at the frame."""

    radius: float
    tolerance: float  # rad
    accepts: dict[str, tuple[str, ...]]  # object → stable pose names


@dataclass(frozen=True)
class Frame:
    name: str
    pose: Pose  # world
    capture: Capture | None


@dataclass(frozen=True)
class Placement:
    """Where an object starts or is put: a stable pose centred on a support (a fixture or its box,
    another object, an articulation's box) or at a frame (a holder's: the box's centre there; a plain
    frame's: the box resting on the support beneath it)."""

    pose: str
    support: str | None = None
    at: str | None = None


@dataclass(frozen=True)
class MovableObject:
    name: str                      # also its published frame and its MuJoCo body
    size: np.ndarray
    bevel_depth: float | None
    frame: Pose                    # the published frame in the box axes
    stable_poses: tuple[StablePose, ...]
    start: Placement
    rgba: tuple[float, ...]
    vertices: np.ndarray = field(repr=False)  # (M, 3) of the (bevelled) box, box axes
    # where the weight acts (box axes): the solid's centroid, or `centre_of_mass` of cell.yaml for a part
    # that is not uniformly dense (`com_given`); MuJoCo's dynamics then use it (`sim.physics`)
    centre_of_mass: np.ndarray = field(default_factory=lambda: np.zeros(3))
    com_given: bool = False
    min_stability: float = MIN_STABILITY_MM / 1000  # m
    notes: tuple[str, ...] = ()  # computed stable poses dropped for their margin

    def support(self, pose: StablePose) -> Support:
        """The face the object rests on in stable pose `pose`, and its centre of mass's margin inside it."""
        return support_of(self.vertices, pose.quaternion, self.centre_of_mass)

    def stable_pose(self, name: str) -> StablePose:
        """The stable pose called `name` ("Pose 3"; "3" and "p3" are accepted too)."""
        wanted = stable_pose_key(name)
        for pose in self.stable_poses:
            if stable_pose_key(pose.name) == wanted:
                return pose
        names = ", ".join(p.name for p in self.stable_poses)
        raise ConfigError(f"{self.name}: no stable pose {name!r} (there are: {names})")

    def nearest_stable_pose(self, box_quaternion: np.ndarray) -> tuple[StablePose, float]:
        """The stable pose nearest a box orientation, and the geodesic angle (rad) to it."""
        angles = [so3.angle_between(s.quaternion, box_quaternion)[0]
                  for s in self.stable_poses]
        k = int(np.argmin(angles))
        return self.stable_poses[k], float(angles[k])


@dataclass(frozen=True)
class Handle:
    position: np.ndarray  # in the part's frame
    radius: float
    length: float
    axis: np.ndarray      # in the part's frame


@dataclass(frozen=True)
class Articulation:
    """A sliding or hinged part. Its joint runs from `limits[0]` to `limits[1]`; the simulator keeps
    it as the fraction s ∈ [0, 1] of that range."""

    name: str
    joint: str                  # "slide" | "hinge"
    axis: np.ndarray            # unit, world
    pivot: np.ndarray           # hinge: a point on the axis (world)
    limits: tuple[float, float]  # m, or rad for a hinge
    base: Pose                  # the part's frame at joint value 0
    states: dict[str, float]    # name → joint value
    marker: str
    handle: Handle
    boxes: tuple[Box, ...]      # in the part's frame
    start: str | float
    lower: Pose = field(repr=False)  # the part at the lower limit
    upper: Pose = field(repr=False)  # the part at the upper limit

    def fraction(self, state: str | float) -> float:
        """The fraction of the range of a named state or a joint value (m, degrees for a hinge)."""
        if isinstance(state, str):
            if state not in self.states:
                raise ConfigError(f"{self.name}: no state {state!r} (there are: {', '.join(self.states)})")
            value = self.states[state]
        else:
            value = float(state) if self.joint == "slide" else float(np.deg2rad(state))
        lo, hi = self.limits
        if not lo - 1e-9 <= value <= hi + 1e-9:
            raise ConfigError(f"{self.name}: {state!r} is outside the joint's limits")
        return float(np.clip((value - lo) / (hi - lo), 0.0, 1.0))

    def part_pose(self, s: float) -> Pose:
        """The part's frame (= the marker) at fraction `s` of the range."""
        if self.joint == "slide":
            p0, p1 = self.lower.position, self.upper.position
            return Pose(p0 + s * (p1 - p0), self.lower.orientation.copy())
        lo, hi = self.limits
        return joint_pose(self.joint, self.axis, self.pivot, self.base, lo + s * (hi - lo))

    def along(self, point: np.ndarray) -> float:
        """Where `point` lies along the joint, as a fraction of the range (the handle's path)."""
        if self.joint == "slide":
            p0, p1 = self.lower.position, self.upper.position
            rail = p1 - p0
            return float((point - p0) @ rail / (rail @ rail))
        ref = self.lower.apply(self.handle.position) - self.pivot
        v = point - self.pivot
        ref = ref - (ref @ self.axis) * self.axis
        v = v - (v @ self.axis) * self.axis
        angle = np.arctan2(np.cross(ref, v) @ self.axis, ref @ v)
        lo, hi = self.limits
        return float(angle / (hi - lo))

    def state_name(self, s: float) -> str | None:
        for name in self.states:
            if abs(self.fraction(name) - s) < 1e-9:
                return name
        return None


def joint_pose(joint: str, axis: np.ndarray, pivot: np.ndarray, base: Pose, value: float) -> Pose:
    """An articulated part's frame at joint value `value` (m along `axis` for a slide, rad about the axis
    through `pivot` for a hinge), from its frame `base` at value 0."""
    if joint == "slide":
        return Pose(base.position + value * axis, base.orientation)
    q = so3.from_axis_angle(axis, value)
    return Pose(pivot - so3.rotate(q, pivot), q) @ base


@dataclass(frozen=True)
class CollisionRules:
    """`collision:` of cell.yaml: whether motion is checked, the margin, and pairs that may always touch."""

    check: bool = True
    margin: float = 1e-3                           # m: a clearance below this is a contact
    allowed: tuple[tuple[str, str], ...] = ()      # body or geom names
    # Where each allowed pair is written ("cell.yaml:12: collision.allowed[0]"): its names are checked
    # against the compiled model (the arm's links are the robot MJCF's), `build_model`.
    allowed_at: tuple[str, ...] = field(default=(), compare=False)


@dataclass(frozen=True)
class Cell:
    """A cell's description from cell.yaml, in SI units, quaternions x y z w."""

    path: Path
    name: str
    robot: Path | None     # None: the built-in arm
    tcp_site: str
    scan_pose: Pose
    fixtures: tuple[Fixture, ...]
    frames: tuple[Frame, ...]
    objects: tuple[MovableObject, ...]
    articulations: tuple[Articulation, ...]
    collision: CollisionRules = CollisionRules()

    def object(self, name: str) -> MovableObject:
        return _named(self.path, "object", self.objects, name)

    def articulation(self, name: str) -> Articulation:
        return _named(self.path, "articulation", self.articulations, name)

    def frame(self, name: str) -> Frame:
        return _named(self.path, "frame", self.frames, name)

    def fixture(self, name: str) -> Fixture:
        return _named(self.path, "fixture", self.fixtures, name)

    @property
    def supports(self) -> tuple[Box, ...]:
        """Every fixture box whose top face is horizontal: where released objects come to rest."""
        return tuple(b for f in self.fixtures for b in f.boxes if b.upright)

    def support(self, name: str) -> Box:
        """The support called `name`: a box, or a fixture (its box with the highest top)."""
        for f in self.fixtures:
            boxes = [b for b in f.boxes if b.upright]
            if f.name == name and boxes:
                return max(boxes, key=lambda b: b.top)
            for b in boxes:
                if b.name == name:
                    return b
        raise ConfigError(f"{self.path}: no support {name!r} (a fixture or one of its upright boxes)")

    def support_names(self) -> set[str]:
        """What `Placement.support` may name: a fixture or one of its boxes, an object (its top face), or an
        articulation's box (a drawer's floor: it carries what rests on it)."""
        return support_names_of(self.fixtures, [o.name for o in self.objects], self.articulations)

    def static_frames(self) -> dict[str, Pose]:
        """The frames published on `/tf_static` (world poses): the published fixtures, then the frames."""
        out = {f.name: f.pose for f in self.fixtures if f.publish}
        out.update((f.name, f.pose) for f in self.frames)
        return out


def _named(path: Path, what: str, items: Sequence[Named], name: str) -> Named:
    """The item of `items` called `name`; a `ConfigError` naming the cell and the names there are."""
    for item in items:
        if item.name == name:
            return item
    raise ConfigError(f"{path}: no {what} {name!r} (there are: {', '.join(i.name for i in items) or 'none'})")


def support_names_of(fixtures: Sequence[Fixture], objects: Sequence[str], articulations: Sequence[Articulation]
                     ) -> set[str]:
    """`Cell.support_names`, from the cell's parts (the reader checks the objects' starts before the cell is made)."""
    return ({f.name for f in fixtures} | {b.name for f in fixtures for b in f.boxes} | set(objects)
            | {b.name for a in articulations for b in a.boxes})


def start_order(objects: Sequence[MovableObject]) -> list[MovableObject]:
    """The objects in the order to put them where they start: each after the object it starts on."""
    by_name = {o.name: o for o in objects}
    out: list[MovableObject] = []

    def add(o: MovableObject) -> None:
        if o in out:
            return
        if o.start.support in by_name:
            add(by_name[o.start.support])
        out.append(o)

    for o in objects:
        add(o)
    return out


def stable_pose_key(name: str) -> str:
    """What a stable pose's name compares by: "Pose 3", "pose3", "p3" and "3" name one pose."""
    text = str(name).strip().lower().replace(" ", "")
    for prefix in ("pose", "p"):
        if text.startswith(prefix) and text[len(prefix):].isdigit():
            return text[len(prefix):]
    return text
