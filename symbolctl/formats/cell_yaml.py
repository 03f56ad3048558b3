"""cell.yaml (version 2): reading and checking the file that describes a cell (`formats.cell.Cell`).

cell.yaml is the one source of a cell's numbers (DESIGN.md); the machine-tending cell's ships with the
package (`assets/cell.yaml`, `default_cell_path()`). A cell has:

- `arm`: the robot (`built-in`, the A0509-like arm shipped here, or an MJCF path relative to the file;
  `--robot` overrides it), the name of its TCP site, and its scan pose (TCP, world frame).
- `fixtures`: named rigid things (table, machine housing, stand, trays), each a pose in the world and a
  list of solid boxes in its frame (`size` + `position`/`orientation`, or `min`/`max` corners). A
  fixture with `publish: true` is a TF frame (on `/tf_static`). The top face of every upright box is a
  support surface: a released object comes to rest on the highest one beneath it (or on another
  object's flat top face, or on an articulation's upright box: `sim.simulator`).
- `frames`: named frames on fixtures (slots, marks, the jaws), published on `/tf_static`. A frame with
  `capture:` holds an object released within `radius` of it in one of the stable poses it `accepts`
  (within `tolerance_deg`), as the machine's jaws do.
- `objects`: movable things the gripper picks, each a box (`box: [x, y, z]`; with `bevel_depth`, every
  given stable pose that rests on no face of the box gets a bevel cut for it, as the machine-tending
  workpiece has), the published frame's offset from the box axes (`frame_position`, `frame_rotvec_deg`),
  its stable poses (each a rotation vector of the box on a flat surface; computed from the convex hull
  when not given) and where it starts: `{pose, support}` centred on the top face of a fixture, a box,
  another object or an articulation's box; or `{pose, at: FRAME}`, which puts the box's *centre* at a
  holder frame (`capture:`), but on a plain frame puts its *bottom* there (it rests on the support
  beneath the frame's x, y). The object's frame is published on `/tf` as a camera estimate.
  Every stable pose is checked: the centre of mass (`centre_of_mass`, box axes, for a part not
  uniformly dense; default the solid's centroid) must project at least `min_stability_mm` (default 2)
  inside the face the pose rests on (its support polygon, `MovableObject.support`). A given pose under
  it is an error naming the pose and its margin; a computed one is dropped, with a note (`notes`).
- `articulations`: sliding or hinged parts (doors, drawers): `joint` (slide | hinge), `axis` (world),
  `pivot` (hinge), `limits` (m or degrees from `pose`, the part's frame at joint value 0), named
  `states`, the `marker` frame published on `/tf` (a camera estimate: the part's frame), the `handle`
  the gripper takes it by, and its boxes.

- `collision` (optional): `check` (default true: every motion of the arm is checked, `sim.motion`),
  `margin` (m, default 0.001: a clearance below it is a contact) and `allowed`, pairs of body or geom
  names that may always touch (the contacts of grasping, carrying and releasing follow from the
  objects and handles, `sim.motion`).

Lengths are metres, angles degrees, quaternions x y z w, and every name is unique in the cell.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from symbolctl.errors import ConfigError
from symbolctl.formats.cell import (
    DEFAULT_TCP_SITE,
    MIN_STABILITY_MM,
    Articulation,
    Box,
    Capture,
    Cell,
    CollisionRules,
    Fixture,
    Frame,
    Handle,
    MovableObject,
    Placement,
    joint_pose,
    stable_pose_key,
    support_names_of,
)
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import (
    StablePose,
    block_vertices,
    mass_properties,
    rest_faces,
    stable_poses_of,
    support_of,
)
from symbolctl.geometry.pose import Pose
from symbolctl.inputs import YamlDoc, load_yaml
from symbolctl.values import MIN_SIZE_M, Values, is_number

BUILT_IN_ROBOT = "built-in"
CELL_VERSION = 2
_GREY = (0.6, 0.6, 0.6, 1.0)


class CellValues(Values):
    """The shared value rules (`symbolctl.values`) and the cell's own compound values: colours and boxes."""

    def rgba(self, at: tuple[Any, ...], data: dict[str, Any], default: tuple[float, ...]) -> tuple[float, ...]:
        if "rgba" not in data:
            return default
        return tuple(float(x) for x in self.vector(at + ("rgba",), data["rgba"], 4, "fraction"))

    def boxes(self, at: tuple[Any, ...], value: Any, frame: Pose, prefix: str) -> tuple[Box, ...]:
        if not isinstance(value, list) or not value:
            raise self.doc.error(at, "expected a non-empty list of boxes")
        out = []
        for i, item in enumerate(value):
            where = at + (i,)
            item = self.mapping(where, item, {"name", "size", "position", "orientation", "min", "max", "rgba"})
            if "size" in item:
                if "min" in item or "max" in item:
                    raise self.doc.error(where, "give either size (and position) or min and max")
                size = self.vector(where + ("size",), item["size"], 3, "size")
                local = self.pose(where, item)
            elif "min" in item and "max" in item:
                lo = self.vector(where + ("min",), item["min"], 3)
                hi = self.vector(where + ("max",), item["max"], 3)
                if np.any(hi - lo < MIN_SIZE_M):
                    raise self.doc.error(where + ("max",), "expected max > min on every axis (by "
                                         f"{MIN_SIZE_M * 1e3:g} mm or more)")
                size, local = hi - lo, Pose((lo + hi) / 2, np.array([0.0, 0.0, 0.0, 1.0]))
            else:
                raise self.doc.error(where, "a box needs size (and position) or min and max")
            name = self.name(where + ("name",), item["name"]) if "name" in item else f"{prefix}_{i}"
            out.append(Box(name, frame @ local, size, self.rgba(where, item, _GREY)))
        return tuple(out)


def load_cell(path: str | os.PathLike[str]) -> Cell:
    """Read and check cell.yaml (version 2); a bad value is a `ConfigError` naming its line."""
    doc = load_yaml(path)
    r = CellValues(doc)
    data = r.mapping((), doc.data, {"version", "name", "arm", "fixtures", "frames", "objects", "articulations",
                                    "collision"}, {"version", "arm"})
    if data.get("version") != CELL_VERSION:
        raise doc.error(("version",), f"unsupported cell version {data.get('version')!r} (expected {CELL_VERSION})")
    arm = r.mapping(("arm",), data["arm"], {"robot", "tcp_site", "scan_pose"}, {"scan_pose"})
    robot_text = arm.get("robot", BUILT_IN_ROBOT)
    if not isinstance(robot_text, str) or not robot_text:
        raise doc.error(("arm", "robot"), f"expected {BUILT_IN_ROBOT!r} or an MJCF path")
    robot = None if robot_text == BUILT_IN_ROBOT else (Path(path).parent / robot_text)
    scan = r.mapping(("arm", "scan_pose"), arm["scan_pose"], {"position", "orientation"}, {"position", "orientation"})
    seen: dict[str, tuple[Any, ...]] = {}

    def unique(at: tuple[Any, ...], name: Any) -> str:
        name = r.name(at, name)
        if name in seen or name in ("world", "tcp"):
            raise doc.error(at, f"the name {name!r} is used twice in the cell" if name in seen else
                            f"{name!r} is a frame of its own")
        seen[name] = at
        return name

    fixtures = []
    for name, item in _section(r, data, "fixtures").items():
        at = ("fixtures", name)
        item = r.mapping(at, item, {"position", "orientation", "boxes", "publish"}, {"boxes"})
        name = unique(at, name)
        frame = r.pose(at, item)
        publish = item.get("publish", False)
        if not isinstance(publish, bool):
            raise doc.error(at + ("publish",), "expected true or false")
        boxes = r.boxes(at + ("boxes",), item["boxes"], frame, name)
        for i, b in enumerate(boxes):
            if b.name != name:
                unique(at + ("boxes", i, "name"), b.name)
        fixtures.append(Fixture(name, frame, boxes, publish))
    fixture_poses = {f.name: f.pose for f in fixtures}

    objects_raw = _section(r, data, "objects")
    frames = []
    for name, item in _section(r, data, "frames").items():
        at = ("frames", name)
        item = r.mapping(at, item, {"fixture", "position", "orientation", "capture"})
        name = unique(at, name)
        parent = Pose.identity()
        if "fixture" in item:
            if not isinstance(item["fixture"], str) or item["fixture"] not in fixture_poses:
                raise doc.error(at + ("fixture",), f"no fixture {item['fixture']!r} "
                                f"(there are: {', '.join(fixture_poses)})")
            parent = fixture_poses[item["fixture"]]
        capture = None
        if "capture" in item:
            cat = at + ("capture",)
            c = r.mapping(cat, item["capture"], {"radius", "tolerance_deg", "accepts"}, {"radius", "accepts"})
            accepts = r.mapping(cat + ("accepts",), c["accepts"], set(map(str, objects_raw)))
            if not accepts:
                raise doc.error(cat + ("accepts",), "expected object: [stable pose names]")
            for obj, names in accepts.items():
                if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
                    raise doc.error(cat + ("accepts", obj), "expected a list of stable pose names")
            capture = Capture(r.number(cat + ("radius",), c["radius"], positive=True),
                              float(np.deg2rad(r.number(cat + ("tolerance_deg",), c.get("tolerance_deg", 20.0),
                                                        "deg", positive=True))),
                              {str(k): tuple(v) for k, v in accepts.items()})
        frames.append(Frame(name, parent @ r.pose(at, item), capture))
    frame_names = {f.name for f in frames}
    # read before the objects: an object may start on an articulation's box (a part in a drawer)
    articulations = []
    for name, item in _section(r, data, "articulations").items():
        at = ("articulations", name)
        articulations.append(_articulation(r, at, unique(at, name), item, unique))
    support_names = support_names_of(fixtures, list(map(str, objects_raw)), articulations)  # the objects: not read yet

    objects = []
    for name, item in objects_raw.items():
        objects.append(_object(r, ("objects", name), unique(("objects", name), name), item, frame_names,
                               support_names))
    for f in frames:
        if f.capture is not None:
            for obj, names in f.capture.accepts.items():
                o = next(o for o in objects if o.name == obj)
                for n in names:
                    try:
                        o.stable_pose(n)
                    except ConfigError as exc:
                        raise doc.error(("frames", f.name, "capture", "accepts", obj), str(exc)) from None
    _check_stacking(doc, objects)
    cell_name = data.get("name", Path(path).stem)
    if not isinstance(cell_name, str):
        raise doc.error(("name",), "expected a name")
    return Cell(
        path=Path(path), name=cell_name, robot=robot,
        tcp_site=r.name(("arm", "tcp_site"), arm.get("tcp_site", DEFAULT_TCP_SITE)),
        scan_pose=r.pose(("arm", "scan_pose"), scan, required=True),
        fixtures=tuple(fixtures), frames=tuple(frames), objects=tuple(objects), articulations=tuple(articulations),
        collision=_collision(r, data.get("collision", {})))


def _collision(r: CellValues, value: Any) -> CollisionRules:
    """`collision: {check: true, margin: 0.001, allowed: [[a, b], …]}` (each key optional)."""
    at = ("collision",)
    value = r.mapping(at, value, {"check", "margin", "allowed"})
    check = value.get("check", True)
    if not isinstance(check, bool):
        raise r.doc.error(at + ("check",), "expected true or false")
    pairs = value.get("allowed", [])
    if not isinstance(pairs, list):
        raise r.doc.error(at + ("allowed",), "expected a list of [name, name] pairs")
    for i, pair in enumerate(pairs):
        if not isinstance(pair, list) or len(pair) != 2:
            raise r.doc.error(at + ("allowed", i), "expected [name, name]")
        for k, name in enumerate(pair):
            r.name(at + ("allowed", i, k), name)
    where = tuple(f"{r.doc.path}:{r.doc.line(at + ('allowed', i))}: collision.allowed[{i}]" for i in range(len(pairs)))
    return CollisionRules(check, r.number(at + ("margin",), value.get("margin", 1e-3), positive=True),
                          tuple((str(a), str(b)) for a, b in pairs), where)


def _check_stacking(doc: YamlDoc, objects: list[MovableObject]) -> None:
    """An object may start on another object, never on itself or on one resting on it."""
    on = {o.name: o.start.support for o in objects}
    for o in objects:
        chain, below = [o.name], on[o.name]
        while below in on and len(chain) <= len(on):  # a cycle that misses `o` is found at its own objects
            chain.append(below)
            if below == o.name:
                raise doc.error(("objects", o.name, "start", "support"), "an object cannot start on itself"
                                if len(chain) == 2 else f"the objects start on each other: {' on '.join(chain)}")
            below = on[below]


def _section(r: CellValues, data: dict[str, Any], key: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise r.doc.error((key,), "expected a mapping of names")
    return value


def _object(r: CellValues, at: tuple[Any, ...], name: str, item: Any, frames: set[str], supports: set[str]
            ) -> MovableObject:
    item = r.mapping(at, item, {"box", "bevel_depth", "frame_position", "frame_rotvec_deg", "stable_poses", "start",
                                "rgba", "centre_of_mass", "min_stability_mm"}, {"box", "start"})
    size = r.vector(at + ("box",), item["box"], 3, "size")
    bevel = None
    if "bevel_depth" in item:
        bevel = r.number(at + ("bevel_depth",), item["bevel_depth"], "fraction", positive=True)
        if bevel >= 1:
            raise r.doc.error(at + ("bevel_depth",), "expected a fraction between 0 and 1")
    frame = Pose(r.vector(at + ("frame_position",), item["frame_position"], 3) if "frame_position" in item
                 else np.zeros(3),
                 so3.from_rotation_vector(np.deg2rad(r.vector(at + ("frame_rotvec_deg",), item["frame_rotvec_deg"],
                                                              3, "deg")))[0]
                 if "frame_rotvec_deg" in item else np.array([0.0, 0.0, 0.0, 1.0]))
    if "stable_poses" in item:
        items = item["stable_poses"]
        if not isinstance(items, list) or not items:
            raise r.doc.error(at + ("stable_poses",), "expected a non-empty list")
        poses = []
        for i, p in enumerate(items):
            where = at + ("stable_poses", i)
            p = r.mapping(where, p, {"name", "rotvec_deg"}, {"name", "rotvec_deg"})
            rotvec = r.vector(where + ("rotvec_deg",), p["rotvec_deg"], 3, "deg")
            poses.append(StablePose(r.name(where + ("name",), str(p["name"])),
                                    so3.from_rotation_vector(np.deg2rad(rotvec))[0]))
        if len({stable_pose_key(p.name) for p in poses}) != len(poses):
            raise r.doc.error(at + ("stable_poses",), "two stable poses have the same name")
    try:
        vertices = block_vertices(size, poses, bevel) if "stable_poses" in item else block_vertices(size, (), None)
        com, com_given, min_mm, poses, notes = _stability(r, at, name, item, vertices,
                                                          poses if "stable_poses" in item else None)
    except QhullError as exc:  # within the limits this is a shape too thin for Qhull's precision
        shape = "the box and its bevels make" if bevel else "the box makes"
        raise r.doc.error(at + ("box",), f"{shape} no solid shape (Qhull: {str(exc).split(':')[0]})") from None
    start = placement(r, at + ("start",), item["start"], frames, supports)
    obj = MovableObject(name, size, bevel, frame, tuple(poses), start, r.rgba(at, item, (0.9, 0.55, 0.1, 1.0)),
                        vertices, com, com_given, min_mm / 1000, tuple(notes))
    try:
        obj.stable_pose(start.pose)
    except ConfigError as exc:
        raise r.doc.error(at + ("start", "pose"), str(exc)) from None
    return obj


def _stability(r: CellValues, at: tuple[Any, ...], name: str, item: dict[str, Any], vertices: np.ndarray,
               poses: list[StablePose] | None) -> tuple[np.ndarray, bool, float, list[StablePose], list[str]]:
    """The object's centre of mass (given or the solid's centroid), whether it was given, `min_stability_mm`, its
    stable poses (given, each checked; or computed, those too near an edge dropped with a note) and the notes."""
    com_given = "centre_of_mass" in item
    com = r.vector(at + ("centre_of_mass",), item["centre_of_mass"], 3) if com_given else mass_properties(vertices)[1]
    if com_given and np.any(ConvexHull(vertices).equations @ np.append(com, 1.0) >= 0):
        raise r.doc.error(at + ("centre_of_mass",), "the centre of mass must lie inside the object")
    min_mm = r.number(at + ("min_stability_mm",), item.get("min_stability_mm", MIN_STABILITY_MM), "mm", positive=True)
    notes = []
    if poses is None:
        # computed: every face the centre of mass projects inside; those too near an edge are dropped
        for normal, _, support in rest_faces(vertices, com):
            if 1e-9 < support.margin < min_mm / 1000:
                notes.append(f"{name}: the face with normal {np.round(normal, 3).tolist()} (box axes) is not a "
                             f"stable pose: the centre of mass is {support.margin * 1000:.1f} mm inside it, "
                             f"min_stability_mm is {min_mm:g}")
        return com, com_given, min_mm, stable_poses_of(vertices, com, min_mm / 1000), notes
    for i, pose in enumerate(poses):
        support = support_of(vertices, pose.quaternion, com)
        if support.margin < min_mm / 1000:
            where = "only {:.1f} mm inside" if support.margin >= 0 else "{:.1f} mm outside"
            raise r.doc.error(at + ("stable_poses", i), f"{pose.name} of {name} is not stable: its centre of mass "
                              f"is {where.format(abs(support.margin) * 1000)} the {support.kind} it "
                              f"rests on (min_stability_mm: {min_mm:g}; `symbolctl sim check` shows the margins)")
    return com, com_given, min_mm, poses, notes


def placement(r: Values, at: tuple[Any, ...], value: Any, frames: set[str], supports: set[str]) -> Placement:
    """`{pose: P, support: S}` or `{pose: P, at: FRAME}` (also what a script's arrangement uses); `supports`:
    `Cell.support_names()`."""
    value = r.mapping(at, value, {"pose", "support", "at"}, {"pose"})
    if ("support" in value) == ("at" in value):
        raise r.doc.error(at, "give either support: FIXTURE_OBJECT_OR_BOX or at: FRAME")
    if "support" in value and (not isinstance(value["support"], str) or value["support"] not in supports):
        raise r.doc.error(at + ("support",), f"no support {value['support']!r} (a fixture or one of its boxes, "
                          "an object, or an articulation's box)")
    if "at" in value and (not isinstance(value["at"], str) or value["at"] not in frames):
        raise r.doc.error(at + ("at",), f"no frame {value['at']!r} (there are: {', '.join(sorted(frames)) or 'none'})")
    return Placement(str(value["pose"]), value.get("support"), value.get("at"))


def _articulation(r: CellValues, at: tuple[Any, ...], name: str, item: Any, unique: Any) -> Articulation:
    item = r.mapping(at, item, {"joint", "axis", "pivot", "limits", "position", "orientation", "states", "start",
                                "marker", "handle", "boxes"},
                     {"joint", "axis", "limits", "states", "start", "marker", "handle", "boxes"})
    joint = item["joint"]
    if joint not in ("slide", "hinge"):
        raise r.doc.error(at + ("joint",), "expected slide or hinge")
    axis = r.unit(at + ("axis",), item["axis"])
    pivot = r.vector(at + ("pivot",), item["pivot"], 3) if joint == "hinge" and "pivot" in item else None
    if joint == "hinge" and pivot is None:
        raise r.doc.error(at, "a hinge needs a pivot (a point on its axis)")
    to_si = (lambda v: v) if joint == "slide" else np.deg2rad
    unit = "m" if joint == "slide" else "deg"
    limits = r.vector(at + ("limits",), item["limits"], 2, unit)
    if limits[1] <= limits[0]:
        raise r.doc.error(at + ("limits",), "expected [lower, upper] with lower < upper")
    lo, hi = float(to_si(limits[0])), float(to_si(limits[1]))
    states = item["states"]
    if not isinstance(states, dict):
        raise r.doc.error(at + ("states",), "expected state: joint value, e.g. {closed: 0.0, open: 0.4}")
    values = {}
    for key, v in states.items():
        value = float(to_si(r.number(at + ("states", key), v, unit)))
        if not lo - 1e-9 <= value <= hi + 1e-9:
            raise r.doc.error(at + ("states", key), "outside the limits")
        values[str(key)] = value
    if not values:
        raise r.doc.error(at + ("states",), "expected at least one named state (e.g. open, closed)")
    start = item["start"]
    if not (isinstance(start, str) and start in values) and not is_number(start):
        raise r.doc.error(at + ("start",), f"expected a state ({', '.join(values)}) or a joint value")
    if is_number(start) and not lo - 1e-9 <= float(to_si(r.number(at + ("start",), start, unit))) <= hi + 1e-9:
        raise r.doc.error(at + ("start",), "outside the limits")
    base = r.pose(at, item)
    handle = r.mapping(at + ("handle",), item["handle"], {"position", "radius", "length", "axis"}, {"position"})
    part = Pose.identity()
    hd = Handle(r.vector(at + ("handle", "position"), handle["position"], 3),
                r.number(at + ("handle", "radius"), handle.get("radius", 0.008), "size"),
                r.number(at + ("handle", "length"), handle.get("length", 0.08), "size"),
                r.unit(at + ("handle", "axis"), handle.get("axis", [0, 1, 0])))
    boxes = r.boxes(at + ("boxes",), item["boxes"], part, name)
    for i, b in enumerate(boxes):
        unique(at + ("boxes", i, "name"), b.name)
    marker = unique(at + ("marker",), item["marker"])
    lower, upper = (joint_pose(joint, axis, pivot, base, v) for v in (lo, hi))
    return Articulation(name, joint, axis, pivot if pivot is not None else np.zeros(3), (lo, hi), base, values,
                        marker, hd, boxes, start, lower, upper)
