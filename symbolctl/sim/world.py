"""The world state of a simulated cell: where each object is, each articulation's state, what the gripper holds.

Also the rules of where things come to rest, kinematically: a released object is held by a capture frame
(e.g. the machine's jaws) when it is within the frame's radius in a stable pose the frame accepts, and
otherwise settles into its nearest stable pose (by geodesic angle, the yaw included) on the highest
support surface beneath its centre, dropping straight down. A support is the top face of a fixture's
upright box, the flat top face of another object, or an articulation's box that is upright where the
joint is (a drawer's floor, a shelf).

What rests on an object or an articulation moves with it, rigidly, and so does what rests on that: a
block on a carried block, a part in a sliding drawer; while it is carried, and when it is put
somewhere (`place`, `set_articulation`: an arrangement, a perturbation). What rests on what is read
from the geometry when the motion starts (an object whose bottom is within `RESTING` of the top of the
support beneath its centre rests on it), so the kinematic and the physics mode agree on it.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from symbolctl.errors import ConfigError
from symbolctl.formats.cell import Articulation, Box, Cell, MovableObject, Placement, start_order
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import rest_height, top_face
from symbolctl.geometry.pose import Pose

GRASP_RADIUS = 0.02      # m: closing the gripper this close to an object's centre (or a handle) grasps it
RESTING = 1e-3           # m: an object whose bottom is this close to a support's top face rests on it
OVERLAP = 1e-3           # m: two objects (or an object and a moving part) deeper in each other overlap


@dataclass(frozen=True)
class Support:
    """A horizontal face a released object can rest on: a fixture's box, an articulation's box or an
    object, with what it moves with (`owner`: the articulation or the object; None for a fixture)."""

    name: str
    owner: str | None
    top: float
    centre: np.ndarray                  # x, y of the face's middle (where a placement centres an object)
    covers: Callable[[np.ndarray], bool]  # whether a point lies above (or below) the face


class World:
    """What is where in a cell (see the module docstring).

    `sync` writes the state into MuJoCo's data (the simulator's: kinematic or physics); the world calls it
    whenever it has changed the state, so that what MuJoCo measures (`overlaps`) is the state's.
    """

    def __init__(self, cell: Cell, model: mujoco.MjModel, data: mujoco.MjData, sync: Callable[[], None]) -> None:
        self.cell = cell
        self.model = model
        self.data = data
        self.sync = sync
        self.boxes: dict[str, Pose] = {}     # each object's box axes in the world
        self.joints: dict[str, float] = {}   # each articulation's fraction of its range, 0 … 1
        self.absent: set[str] = set()        # objects taken out of the cell (not seen, not graspable)
        self.held: str | None = None         # the object or articulation in the gripper
        self.grip: Pose | None = None        # the held object in the TCP frame
        self.grip_joint = (0.0, 0.0)         # (fraction at the grasp, the TCP along the joint at the grasp)
        self.riders: list[tuple[str, Pose]] = []  # what rests on the held thing, in its frame (`carry`)

    def set_up(self) -> None:
        """Every articulation and object where the cell starts it."""
        for art in self.cell.articulations:
            self.set_articulation(art.name, art.start)
        for obj in start_order(self.cell.objects):
            try:
                self.place(obj.name, obj.start)
            except ConfigError as exc:
                raise ConfigError(f"{self.cell.path}: objects.{obj.name}.start: {exc}") from None

    # --- state set from outside (scene set-up, perturbations, scripts) ---------------------------

    def place(self, name: str, placement: Placement, moving_later: Collection[str] = ()) -> None:
        """Put object `name` in a stable pose: centred on a support's top face (`placement.support`: a
        fixture or its box, another object, an articulation's box), held by a capture frame, or at another
        frame's x, y on the support beneath it (`placement.at`). What rests on it goes with it.
        `moving_later`: objects about to be put elsewhere (an arrangement's next ones): a place they, or
        what rests on them, take now is not taken.

        Raises:
            ConfigError: no such object, stable pose, support or frame; a support that rests on the object,
                or an articulation's box that is not horizontal where the joint is; a place taken: the
                object (or what rests on it) would be inside another object or a moving part (nothing
                is moved then).
        """
        obj = self.cell.object(name)
        stable = obj.stable_pose(placement.pose)
        height = rest_height(obj.vertices, stable.quaternion)
        riders = self.resting_on(name)
        if placement.support is not None:
            support = self.named_support(placement.support, name, {rider for rider, _ in riders})
            pose = Pose(np.array([*support.centre, support.top + height]), stable.quaternion.copy())
        else:
            frame = self.cell.frame(placement.at or "")
            if frame.capture is not None:
                pose = Pose(frame.pose.position.copy(), so3.multiply(frame.pose.orientation, stable.quaternion))
            else:
                # the frame marks the surface: the box rests on the support at (or just below) it
                pose, _ = self.on_support(frame.pose.position + [0.0, 0.0, height], stable.quaternion, height,
                                          tolerance=0.01, exclude={name, *(rider for rider, _ in riders)})
        before = dict(self.boxes), set(self.absent), self.held, self.grip, list(self.riders)
        self.let_go(name)
        self.absent.discard(name)
        self.boxes[name] = pose
        self.carry(pose, riders)
        self.sync()
        moved = {name, *(rider for rider, _ in riders)}
        placed = set(self.boxes) | {b.name for a in self.cell.articulations for b in a.boxes}  # not: yet to come
        placed -= {n for later in moving_later for n in (later, *(r for r, _ in self.resting_on(later)))} - moved
        taken = [(a, b, depth) if a in moved else (b, a, depth) for a, b, depth in self.overlaps()
                 if (a in moved) != (b in moved) and a in placed and b in placed]
        if taken:
            self.boxes, self.absent, self.held, self.grip, self.riders = before
            self.sync()
            mine, other, depth = taken[0]
            hint = ""
            if other in self.boxes:  # the top of what stands there: where it can go instead, if it is flat
                top = max([other, *(rider for rider, _ in self.resting_on(other))],
                          key=lambda n: self.boxes[n].position[2])
                flat = any(support.name == top for support in self.supports(exclude={name}))
                hint = f" (put it on {top}, or move {top} first)" if flat else f" (move {top} first)"
            raise ConfigError(f"cannot put {name} on {placement.support or placement.at}: {mine} would be "
                              f"{depth * 1000:.1f} mm inside {other}, which is there already{hint}")

    def remove(self, name: str) -> None:
        """Take object `name` out of the cell: the camera no longer sees it and the gripper cannot take
        it, until it is placed again (a demonstration without it). What rested on it drops onto the
        support beneath."""
        self.cell.object(name)
        riders = self.resting_on(name)
        self.let_go(name)
        self.absent.add(name)
        for rider, _ in riders:  # the lowest first: each lands on what is beneath it by then
            obj, (p, q) = self.cell.object(rider), self.boxes[rider]
            self.boxes[rider], _ = self.on_support(p, q, rest_height(obj.vertices, q), tolerance=RESTING,
                                                   exclude={rider})
        self.sync()

    def set_articulation(self, name: str, state: str | float) -> None:
        """Put an articulation at a named state ("open") or a joint value (m, or degrees for a hinge),
        releasing its handle if held."""
        art = self.cell.articulation(name)
        fraction = art.fraction(state)
        self.let_go(name)
        riders = self.resting_on(name) if name in self.joints else []
        self.joints[name] = fraction
        self.carry(art.part_pose(fraction), riders)
        self.sync()

    def arrange(self, frames: Mapping[str, Pose]) -> None:
        """Put the movable parts where `frames` (world poses, by the frame names this cell publishes)
        have them: each articulation at the named state nearest its marker; each object held by a
        capture frame within whose radius it is, else in its nearest stable pose on the support beneath
        (a fixture, an articulation's box, or an object arranged before it: the lowest are put first)."""
        for art in self.cell.articulations:
            if art.marker in frames:
                seen = Pose.of(*frames[art.marker])
                self.set_articulation(art.name, min(art.states, key=lambda state, a=art: _off(a, state, seen)))
        observed = {}
        for obj in self.cell.objects:
            if obj.name in frames:
                p, q = Pose.of(*frames[obj.name]) @ obj.frame.inverse()
                stable, _ = obj.nearest_stable_pose(q)
                observed[obj.name] = (p, q, stable, rest_height(obj.vertices, stable.quaternion))
        pending = set(observed)
        for name in sorted(observed, key=lambda n: observed[n][0][2] - observed[n][3]):  # stable: the cell's order
            obj, (p, q, stable, height) = self.cell.object(name), observed[name]
            pending.discard(name)
            placement = self.captured_by(obj, p, q)
            if placement is None:
                pose, _ = self.on_support(p, stable.quaternion, height, tolerance=0.01, exclude={name, *pending})
                self.let_go(obj.name)
                self.boxes[obj.name] = pose
                self.sync()
            else:
                self.place(obj.name, placement)

    # --- the gripper's hold ---------------------------------------------------------------------

    def hold(self, name: str, tcp: Pose) -> None:
        """Hold object or articulation `name` as it is now against the TCP at `tcp`."""
        self.riders = self.resting_on(name)
        self.held = name
        if name in self.boxes:
            self.grip = self.boxes[name].relative_to(tcp)
        else:
            self.grip_joint = (self.joints[name], self.cell.articulation(name).along(tcp.position))

    def let_go(self, name: str) -> None:
        """Stop holding `name` (if held): it stays where it is."""
        if self.held == name:
            self.release()

    def release(self) -> str | None:
        """Stop holding what is held; returns it (None: nothing was)."""
        held = self.held
        self.held, self.grip, self.riders = None, None, []
        return held

    def follow_tcp(self, tcp: Pose) -> None:
        """Move what the gripper holds with the TCP at `tcp`: an object rigidly, a handle along its joint
        (clamped to its limits), and what rests on either with it."""
        if self.held in self.boxes and self.grip is not None:
            self.boxes[self.held] = tcp @ self.grip
            self.carry(self.boxes[self.held], self.riders)
        elif self.held in self.joints:
            self.joints[self.held] = self.pulled_to(tcp)
            self.carry(self.marker_pose(self.held), self.riders)

    def pulled_to(self, tcp: Pose) -> float:
        """The fraction of its range the held articulation's handle is taken to by the TCP at `tcp`."""
        assert self.held is not None
        s0, along0 = self.grip_joint
        return float(np.clip(s0 + self.cell.articulation(self.held).along(tcp.position) - along0, 0.0, 1.0))

    def settle(self, name: str) -> None:
        """Object `name`, released where it is, comes to rest (see the module docstring), with what rests on it."""
        obj = self.cell.object(name)
        p, q = self.boxes[name]
        placement = self.captured_by(obj, p, q)
        if placement is not None:
            frame = self.cell.frame(placement.at or "")
            stable = obj.stable_pose(placement.pose)
            self.boxes[name] = Pose(frame.pose.position.copy(), so3.multiply(frame.pose.orientation, stable.quaternion))
            return
        nearest, _ = obj.nearest_stable_pose(q)
        height = rest_height(obj.vertices, nearest.quaternion)
        # released partly inside a support (a waypoint's camera error), the object rests on it, not
        # under it: a support is beneath while the object's centre is above its top
        riders = {rider for rider, _ in self.riders}
        self.boxes[name], _ = self.on_support(p, nearest.quaternion, height, tolerance=height,
                                              exclude={name, *riders})
        self.carry(self.boxes[name], self.riders)

    def grasp_target(self, tcp_position: np.ndarray) -> str | None:
        """The object or articulation whose centre or handle is nearest `tcp_position`, within `GRASP_RADIUS`."""
        near = [(float(np.linalg.norm(pose.position - tcp_position)), name) for name, pose in self.boxes.items()
                if name not in self.absent]
        near += [(float(np.linalg.norm(self.handle_pose(name).position - tcp_position)), name) for name in self.joints]
        distance, name = min(near, default=(np.inf, ""))
        return name if distance <= GRASP_RADIUS else None

    # --- what is where --------------------------------------------------------------------------

    def camera_truth(self) -> dict[str, Pose]:
        """The true world pose of each frame the camera estimates: each present object's, each articulation's marker."""
        out = {obj.name: self.boxes[obj.name] @ obj.frame for obj in self.cell.objects if obj.name not in self.absent}
        for art in self.cell.articulations:
            out[art.marker] = art.part_pose(self.joints[art.name])
        return out

    def resting(self, name: str) -> tuple[str, str] | None:
        """(stable pose, where) for an object at rest: where is the capture frame holding it or the
        support it rests on; None while it is held or anywhere else."""
        if self.held == name or name in self.absent:
            return None
        obj = self.cell.object(name)
        p, q = self.boxes[name]
        for frame in self.cell.frames:
            if frame.capture is not None and np.linalg.norm(p - frame.pose.position) < 1e-9:
                stable, angle = obj.nearest_stable_pose(Pose(p, q).relative_to(frame.pose).orientation)
                return (stable.name, frame.name) if angle < 1e-6 else None
        stable, angle = obj.nearest_stable_pose(q)
        if angle >= 1e-6:
            return None
        height = rest_height(obj.vertices, q)
        for support in self.supports(exclude={name}):
            if support.covers(p) and abs(p[2] - support.top - height) < 1e-9:
                return stable.name, support.name
        return None

    def supports(self, exclude: set[str] = frozenset()) -> list[Support]:
        """Where a released object can come to rest now: the fixtures' upright boxes, the articulations'
        boxes that are upright where their joints are, and the flat top faces of the objects in the cell
        (not held, not in `exclude`), in that order."""
        out = [Support(box.name, None, box.top, box.pose.position[:2], box.covers) for box in self.cell.supports]
        for art in self.cell.articulations:
            part = art.part_pose(self.joints[art.name])
            for b in art.boxes:
                box = Box(b.name, part @ b.pose, b.size, b.rgba)
                if box.upright:
                    out.append(Support(box.name, art.name, box.top, box.pose.position[:2], box.covers))
        for obj in self.cell.objects:
            if obj.name in exclude or obj.name in self.absent or obj.name == self.held or obj.name not in self.boxes:
                continue
            face = top_face(obj.vertices, self.boxes[obj.name])
            if face is not None:
                top, corners = face
                out.append(Support(obj.name, obj.name, top, corners.mean(axis=0),
                                   lambda point, c=corners: _inside(c, point[:2])))
        return out

    def overlaps(self) -> list[tuple[str, str, float]]:
        """Objects inside another object or a moving part (deeper than `OVERLAP`): (object, the other
        object or the articulation's box, depth m), in the cell's order."""
        m, d = self.model, self.data
        present = [o.name for o in self.cell.objects if o.name not in self.absent]
        geom = {name: m.geom(f"{name}_shape").id for name in present}
        others = [(name, geom[name]) for name in present] + [
            (b.name, m.geom(b.name).id) for a in self.cell.articulations for b in a.boxes]
        out, fromto = [], np.zeros(6)
        for i, name in enumerate(present):
            for other, g in others:
                if other == name or (other in geom and present.index(other) <= i):
                    continue
                distance = mujoco.mj_geomDistance(m, d, geom[name], g, OVERLAP, fromto)
                if distance < -OVERLAP:
                    out.append((name, other, -float(distance)))
        return out

    def overlap_text(self, name: str, other: str, depth: float) -> str:
        """An overlap (`overlaps`) as a user reads it: "blk3 ends inside blk1 (15.0 mm deep)", an articulation's
        box named with its articulation ("part ends inside drawer's box drawer_floor (…)")."""
        owner = next((f"{a.name}'s box {other}" for a in self.cell.articulations if other in {b.name for b in a.boxes}),
                     other)
        return f"{name} ends inside {owner} ({depth * 1000:.1f} mm deep)"

    def articulation_state(self, name: str) -> str | None:
        """The named state an articulation is at ("open"), or None between states."""
        return self.cell.articulation(name).state_name(self.joints[name])

    def marker_pose(self, name: str) -> Pose:
        """Articulation `name`'s part frame (its marker), true pose."""
        return self.cell.articulation(name).part_pose(self.joints[name])

    def handle_pose(self, name: str) -> Pose:
        """Where the gripper takes articulation `name`: its handle, in the part's orientation."""
        art = self.cell.articulation(name)
        part = art.part_pose(self.joints[name])
        return Pose(part.apply(art.handle.position), part.orientation)

    def captured_by(self, obj: MovableObject, p: np.ndarray, q: np.ndarray) -> Placement | None:
        """The capture frame that holds `obj` released at (p, q), as a placement, or None."""
        for frame in self.cell.frames:
            accepts = frame.capture.accepts.get(obj.name, ()) if frame.capture is not None else ()
            if not accepts or np.linalg.norm(p - frame.pose.position) > frame.capture.radius:
                continue
            stable, angle = obj.nearest_stable_pose(Pose(p, q).relative_to(frame.pose).orientation)
            if stable.name in accepts and angle <= frame.capture.tolerance:
                return Placement(stable.name, at=frame.name)
        return None

    def on_support(self, p: np.ndarray, quaternion: np.ndarray, height: float, tolerance: float,
                   exclude: set[str] = frozenset()) -> tuple[Pose, Support | None]:
        """The box at x, y of `p`, resting on the highest support beneath its lowest point (or left
        where it is when there is none), and that support; `exclude`: objects that are no support."""
        bottom = p[2] - height
        support = self.support_beneath(p, bottom, tolerance, exclude)
        floor = support.top if support is not None else bottom
        return Pose(np.array([p[0], p[1], floor + height]), quaternion.copy()), support

    def support_beneath(self, p: np.ndarray, bottom: float, tolerance: float, exclude: set[str]) -> Support | None:
        """The highest support under x, y of `p` whose top is at most `tolerance` above `bottom` (None: none)."""
        beneath = [s for s in self.supports(exclude) if s.covers(p) and bottom >= s.top - tolerance]
        return max(beneath, key=lambda s: s.top, default=None)  # the first of the highest: a fixture's

    def named_support(self, name: str, placed: str, riders: set[str]) -> Support:
        """The support called `name` (a fixture's: its highest box) for object `placed`, or a `ConfigError`."""
        if name == placed or name in riders:
            raise ConfigError(f"cannot put {placed} on {name}: " + ("it is the same object" if name == placed
                                                                     else f"{name} rests on {placed}"))
        if any(f.name == name for f in self.cell.fixtures):
            name = self.cell.support(name).name
        for support in self.supports(exclude={placed}):
            if support.name == name:
                return support
        if name in self.absent or name == self.held:
            raise ConfigError(f"cannot put {placed} on {name}: it is {'held' if name == self.held else 'absent'}")
        moving = {b.name for a in self.cell.articulations for b in a.boxes}
        raise ConfigError(f"no support {name!r}: " + (
            "its top is not a flat face" if name in self.boxes else
            "not horizontal where its articulation is now" if name in moving else
            "not an upright box" if name in self.cell.support_names() else
            "a fixture or one of its boxes, an object, or an articulation's box"))

    def resting_on(self, name: str) -> list[tuple[str, Pose]]:
        """What rests on object or articulation `name`, and on that, and so on: each object with its box
        pose in `name`'s frame (an object's box axes, an articulation's part frame)."""
        if name not in self.boxes and name not in self.joints:
            return []  # not in the cell yet
        on: dict[str, str] = {}
        for obj in self.cell.objects:
            if obj.name in self.boxes and obj.name not in self.absent and obj.name != self.held:
                p, q = self.boxes[obj.name]
                bottom = p[2] - rest_height(obj.vertices, q)
                support = self.support_beneath(p, bottom, RESTING, {obj.name})
                if support is not None and support.owner is not None and bottom - support.top <= RESTING:
                    on[obj.name] = support.owner
        frame = self.boxes[name] if name in self.boxes else self.marker_pose(name)
        riders, below = [], {name}
        while True:
            more = [o for o, owner in on.items() if owner in below and o not in below]
            if not more:
                return [(o, self.boxes[o].relative_to(frame)) for o in riders]
            riders += more
            below.update(more)

    def carry(self, frame: Pose, riders: list[tuple[str, Pose]]) -> None:
        """Move what rests on a thing with it, to where the thing's frame is now."""
        for name, relative in riders:
            self.boxes[name] = frame @ relative


def _inside(corners: np.ndarray, point: np.ndarray) -> bool:
    """Whether x, y `point` lies in the convex polygon `corners` (K, 2, in order), its edges included."""
    edges = np.roll(corners, -1, axis=0) - corners
    cross = edges[:, 0] * (point[1] - corners[:, 1]) - edges[:, 1] * (point[0] - corners[:, 0])
    return bool(np.all(cross >= -1e-12) or np.all(cross <= 1e-12))


def _off(art: Articulation, state: str, seen: Pose) -> float:
    """How far an observed marker is from where articulation `art` puts it at `state` (m, + 0.1 m per rad)."""
    want = art.part_pose(art.fraction(state))
    turn = so3.angle_between(want.orientation, seen.orientation)[0]
    return float(np.linalg.norm(seen.position - want.position) + 0.1 * turn)
