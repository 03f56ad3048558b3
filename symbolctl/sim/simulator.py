"""The kinematic simulator of a cell: the arm moves through waypoints, objects follow the gripper.

Generic over the cell's objects, articulations and frames (`symbolctl.formats.cell`). Nothing is
dynamic. The arm follows joint-space paths between IK solutions of its waypoints on a simulated
clock (10 ms ticks); a grasped object moves rigidly with the TCP; a released one is held by a
capture frame (e.g. the machine's jaws) when it is within the frame's radius in a stable pose the
frame accepts, and otherwise settles into its nearest stable pose (by geodesic angle, the yaw
included) on the highest support surface beneath its centre, dropping straight down. A support is the
top face of a fixture's upright box, the flat top face of another object, or an articulation's box that
is upright where the joint is (a drawer's floor, a shelf). An articulation moves only along its joint,
clamped to its limits, while the gripper holds its handle.

What rests on an object or an articulation moves with it, rigidly, and so does what rests on that: a
block on a carried block, a part in a sliding drawer; while it is carried, and when it is put
somewhere (`place`, `set_articulation`: an arrangement, a perturbation). What rests on what is read
from the geometry when the motion starts (an object whose bottom is within `RESTING` of the top of the
support beneath its centre rests on it), so the kinematic and the physics mode agree on it.

A waypoint the arm cannot reach within 1 mm / 0.5° (or only past a joint limit) fails the step with
a `ReplayError`, as on a real arm: the arm stays where it got to.

The camera-estimated frames (each object's frame, each articulation's marker) get seeded noise when
observed (`scene`, recordings): ~1 mm and ~0.5° RMS. Same cell, arm, seed and calls → the same
poses and files.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from symbolctl.errors import ConfigError, ReplayError
from symbolctl.formats.cell import Articulation, Box, Cell, MovableObject, Placement, start_order
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.geometry import so3
from symbolctl.geometry.blocks import rest_height, top_face
from symbolctl.geometry.pose import Pose
from symbolctl.sim.ik import ArmIk, IkResult
from symbolctl.sim.model import CellModel, build_model
from symbolctl.sim.motion import GRASP, RELEASE, CellCollisions, collision_error
from symbolctl.sim.record import TfRecorder, Transform
from symbolctl.sim.render import Snapshotter

TICK_NS = 10_000_000     # the simulated clock's step (100 Hz)
JOINT_SPEED = 1.0        # rad/s (or m/s) of the fastest joint on a path between waypoints
MIN_MOVE_S = 0.3         # s: the shortest move between two waypoints
GRIPPER_S = 0.3          # s: closing or opening the fingers
GRASP_RADIUS = 0.02      # m: closing the gripper this close to an object's centre (or a handle) grasps it
POSITION_NOISE = 1e-3    # m, RMS of the camera's position error
ANGLE_NOISE = np.deg2rad(0.5)  # rad, RMS of the camera's orientation error

RESTING = 1e-3           # m: an object whose bottom is this close to a support's top face rests on it
OVERLAP = 1e-3           # m: two objects (or an object and a moving part) deeper in each other overlap

_OUT_OF_SIGHT = np.array([0.0, 0.0, -10.0])  # where an absent object's body is drawn: under the floor


@dataclass(frozen=True)
class Support:
    """A horizontal face a released object can rest on: a fixture's box, an articulation's box or an
    object, with what it moves with (`owner`: the articulation or the object; None for a fixture)."""

    name: str
    owner: str | None
    top: float
    centre: np.ndarray                  # x, y of the face's middle (where a placement centres an object)
    covers: Callable[[np.ndarray], bool]  # whether a point lies above (or below) the face

Waypoint = Mapping[str, Any]  # {"pose": (position, quaternion x y z w), "gripper": "open"|"close"|None, "label"?}


class Simulator:
    """A cell around a kinematic arm. Build it with `Simulator.from_cell`."""

    def __init__(self, cell: Cell, cm: CellModel, seed: int = 0, noise: bool = True) -> None:
        self.cell = cell
        self.cm = cm
        self.model = cm.model
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = cm.home
        # Two streams of camera noise from one seed: what the robot observes (`scene`) and what a recording
        # writes (`camera_transforms`). With one, recording drew noise the next observation would have
        # drawn, so `--record` changed the observed scene, the waypoints resolved through it and the run
        # (a drawer cell's physics replay failed with it and succeeded without). Either stream alone
        # draws what the single one did: a replay and a recorded demonstration stay byte-identical.
        self.rng = np.random.default_rng(seed)
        self.recording_rng = np.random.default_rng(seed)
        self.noise = noise
        self.t_ns = 0
        self.recorder: TfRecorder | None = None
        self._qadr = np.array([self.model.jnt_qposadr[j] for j in cm.arm_joints])
        self._finger_qadr = np.array([self.model.jnt_qposadr[j] for j in cm.finger_joints], dtype=int)
        self._finger_range = np.array([self.model.jnt_range[j] for j in cm.finger_joints]).reshape(-1, 2)
        self.ik = ArmIk(self.model, cm.tcp_site, cm.arm_joints, cm.home, seed=seed)
        self.q = cm.home[self._qadr].copy()
        self.fingers = self._finger_range[:, 1].copy()
        self._names = [self.model.body(b).name or f"body{b}" for b in cm.chain]
        self._fixed = [bool(self.model.body_jntnum[b] == 0) for b in cm.chain]
        if self._names[0] == "world":
            raise ReplayError("the robot's root body must not be called 'world'")
        self._static = cell.static_frames()
        self.boxes: dict[str, Pose] = {}     # each object's box axes in the world
        self.joints: dict[str, float] = {}   # each articulation's fraction of its range, 0 … 1
        self.absent: set[str] = set()        # objects taken out of the cell (not seen, not graspable)
        self.held: str | None = None         # the object or articulation in the gripper
        self._grip: Pose | None = None       # the held object in the TCP frame
        self._grip_joint = (0.0, 0.0)        # (fraction at the grasp, the TCP along the joint at the grasp)
        self._riders: list[tuple[str, Pose]] = []  # what rests on the held thing, in its frame (`_carry`)
        self._snapshotter: Snapshotter | None = None
        self.collisions = CellCollisions(self) if cell.collision.check else None
        self._stopped_from: np.ndarray | None = None  # where the segment a collision stopped began
        for art in cell.articulations:
            self.set_articulation(art.name, art.start)
        for obj in start_order(cell.objects):
            try:
                self.place(obj.name, obj.start)
            except ConfigError as exc:
                raise ConfigError(f"{cell.path}: objects.{obj.name}.start: {exc}") from None
        guard = self.collisions  # a redundant arm (a Panda) reaches the scan pose in configurations that collide
        result = self.ik.solve(*cell.scan_pose, self.q,
                               accept=None if guard is None else (lambda q: not guard.collides_at(q)))
        if not result.reached:
            raise ReplayError(f"{cell.path}: arm.scan_pose: the scan pose is unreachable for this arm: "
                              f"{ik_residual(result, self.model, self.cm.arm_joints)}")
        self.q = result.q
        self.scan_q = self.q.copy()  # the arm's configuration at the scan pose: where it returns to
        self._update()

    @classmethod
    def from_cell(cls, cell_yaml: str | os.PathLike[str], robot: str | os.PathLike[str] | None = None,
                  tcp_site: str | None = None, seed: int = 0, noise: bool = True) -> Simulator:
        """The cell of `cell_yaml` around the arm `robot` (an MJCF; default the cell's arm).

        The arm starts at the scan pose, every object and articulation where the cell starts it,
        the clock at 0.

        Args:
            cell_yaml: the cell (`symbolctl.sim.model.default_cell_path()`: the machine-tending cell).
            robot: an MJCF arm with its root at the world origin; None for the cell's arm.
            tcp_site: the name of the arm's TCP site (default: the cell's, or "tcp" with `robot`).
            seed: the seed of the camera noise and of the IK restarts.
            noise: add the camera noise to the estimated frames.
        """
        cell = load_cell(cell_yaml)
        return cls(cell, build_model(cell, robot, tcp_site), seed=seed, noise=noise)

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
        riders = self._resting_on(name)
        if placement.support is not None:
            support = self._support(placement.support, name, {rider for rider, _ in riders})
            pose = Pose(np.array([*support.centre, support.top + height]), stable.quaternion.copy())
        else:
            frame = self.cell.frame(placement.at or "")
            if frame.capture is not None:
                pose = Pose(frame.pose.position.copy(), so3.multiply(frame.pose.orientation, stable.quaternion))
            else:
                # the frame marks the surface: the box rests on the support at (or just below) it
                pose, _ = self._on_support(frame.pose.position + [0.0, 0.0, height], stable.quaternion, height,
                                           tolerance=0.01, exclude={name, *(rider for rider, _ in riders)})
        before = dict(self.boxes), set(self.absent), self.held, self._grip, list(self._riders)
        self._let_go(name)
        self.absent.discard(name)
        self.boxes[name] = pose
        self._carry(pose, riders)
        self._update()
        moved = {name, *(rider for rider, _ in riders)}
        placed = set(self.boxes) | {b.name for a in self.cell.articulations for b in a.boxes}  # not: yet to come
        placed -= {n for later in moving_later for n in (later, *(r for r, _ in self._resting_on(later)))} - moved
        taken = [(a, b, depth) if a in moved else (b, a, depth) for a, b, depth in self.overlaps()
                 if (a in moved) != (b in moved) and a in placed and b in placed]
        if taken:
            self.boxes, self.absent, self.held, self._grip, self._riders = before
            self._update()
            mine, other, depth = taken[0]
            hint = ""
            if other in self.boxes:  # the top of what stands there: where it can go instead, if it is flat
                top = max([other, *(rider for rider, _ in self._resting_on(other))],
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
        riders = self._resting_on(name)
        self._let_go(name)
        self.absent.add(name)
        for rider, _ in riders:  # the lowest first: each lands on what is beneath it by then
            obj, (p, q) = self.cell.object(rider), self.boxes[rider]
            self.boxes[rider], _ = self._on_support(p, q, rest_height(obj.vertices, q), tolerance=RESTING,
                                                    exclude={rider})
        self._update()

    def set_articulation(self, name: str, state: str | float) -> None:
        """Put an articulation at a named state ("open") or a joint value (m, or degrees for a hinge),
        releasing its handle if held."""
        art = self.cell.articulation(name)
        fraction = art.fraction(state)
        self._let_go(name)
        riders = self._resting_on(name) if name in self.joints else []
        self.joints[name] = fraction
        self._carry(art.part_pose(fraction), riders)
        self._update()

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
            placement = self._captured_by(obj, p, q)
            if placement is None:
                pose, _ = self._on_support(p, stable.quaternion, height, tolerance=0.01, exclude={name, *pending})
                self._let_go(obj.name)
                self.boxes[obj.name] = pose
                self._update()
            else:
                self.place(obj.name, placement)

    # --- motion ---------------------------------------------------------------------------------

    def move_to_scan_pose(self) -> None:
        """Move the arm to its configuration at the cell's scan pose (no waypoint event); stopped by a
        collision, the arm first backs off along the segment it came by."""
        if self._stopped_from is not None:
            self._follow(self.q.copy(), self._stopped_from)
            self._stopped_from = None
        self._move_to(self.cell.scan_pose, "scan pose", goal=self.scan_q)

    def at_scan_pose(self) -> bool:
        """Whether the TCP is at the scan pose (within the IK's tolerance)."""
        p, q = self._tcp()
        scan = self.cell.scan_pose
        return bool(np.linalg.norm(p - scan.position) <= 1e-3
                    and so3.angle_between(scan.orientation, q)[0] <= np.deg2rad(0.5))

    def move_through(self, pose: Pose, label: str, then: str | None = None) -> None:
        """Move the TCP to a world pose and record a "waypoint" event on arrival; `then` is the gripper
        action that follows there ("close", "open" or None: what the segment may touch, `sim.motion`).

        Raises:
            ReplayError: the pose is unreachable (`label` and the residual); the arm stays where it was.
            CollisionError: the motion hits something; the arm stops where it does.
        """
        self._move_to(pose, label, {"close": GRASP, "open": RELEASE}.get(then or ""))
        self.event("waypoint")

    def execute_waypoints(self, waypoints: Sequence[Waypoint]) -> None:
        """Move the TCP through world-frame waypoints, applying each one's gripper action on arrival.

        A "waypoint" event is recorded on arrival at each, then "grasp" / "release" for a
        gripper action. Closing near an object grasps it, near a handle grasps the handle;
        opening releases what is held.

        Raises:
            ReplayError: a waypoint is unreachable (names it and the residual); the arm stays at
                the last waypoint it reached.
        """
        for i, wp in enumerate(waypoints):
            label = f"waypoint {i + 1}/{len(waypoints)}" + (f" ({wp['label']})" if wp.get("label") else "")
            pose = wp.get("pose")
            if pose is None or len(pose) != 2:
                raise ReplayError(f"{label}: no pose (expected (position, quaternion x y z w))")
            action = wp.get("gripper")
            # a learnt skill arrives at a grasp or release, then closes or opens there (the next waypoint)
            after = waypoints[i + 1] if i + 1 < len(waypoints) else {}
            then = action
            if action is None and after.get("pose") is not None and _same_place(after["pose"], pose):
                then = after.get("gripper")
            self.move_through(Pose.of(*pose), label, then=then)
            if action is not None:
                self.gripper(action)

    def gripper(self, action: str) -> None:
        """Close ("close") or open ("open") the gripper, grasping or releasing (with the event)."""
        if action == "close":
            if self.held is None:
                self._try_grasp()
            self._move_fingers(self._closed_fingers())
            self.event("grasp")
        elif action == "open":
            self.event("release")
            if self.held in self.boxes:
                self._settle(self.held)
            if self.collisions is not None:
                self.collisions.released = self.held
            self.held, self._grip, self._riders = None, None, []
            self._move_fingers(self._finger_range[:, 1])
        else:
            raise ReplayError(f"unknown gripper action {action!r} (expected 'open' or 'close')")

    def wait(self, seconds: float) -> None:
        """Let the clock run (the recorder keeps sampling) without moving."""
        for _ in range(int(round(seconds * 1e9 / TICK_NS))):
            self._tick()

    def event(self, text: str) -> None:
        """Record a demonstration event at the current time (if recording)."""
        if self.recorder is not None:
            self._sample(force=True)
            self.recorder.event(self.t_ns, text)

    # --- observation ----------------------------------------------------------------------------

    def frame_poses(self, noise: bool = False) -> dict[str, Pose]:
        """World poses of every frame: world, the arm's bodies (base_link, link1 … link6, tool0 for
        the built-in arm), tcp, the camera frames (objects, markers), then the cell's static frames;
        `noise` perturbs the camera ones."""
        out: dict[str, Pose] = {"world": Pose.identity()}
        for name, body in zip(self._names, self.cm.chain):
            out[name] = Pose(self.data.xpos[body].copy(), so3.from_wxyz(self.data.xquat[body]))
        out["tcp"] = self._tcp()
        for name, pose in self._camera_truth().items():
            out[name] = self._noisy(pose, self.rng) if noise and self.noise else pose
        for name, pose in self._static.items():
            out[name] = Pose(pose.position.copy(), pose.orientation.copy())
        return out

    def scene(self) -> dict[str, Pose]:
        """What the robot perceives now: the TCP pose, the camera estimates and the static frames."""
        frames = self.frame_poses(noise=True)
        return {name: frames[name] for name in ("world", "tcp", *self._camera_truth(), *self._static)}

    def object_pose(self, name: str) -> Pose:
        """The true pose of object `name`'s published frame (no noise)."""
        return self._camera_truth()[self.cell.object(name).name]

    def frame_pose(self, name: str) -> Pose:
        """The true world pose of any frame the simulator knows (no noise): published frames, the
        fixtures' frames, and `<articulation>.handle` (the handle, in the part's orientation)."""
        truth = self._camera_truth()
        if name in truth:
            return truth[name]
        if name in self._static:
            return self._static[name]
        if name == "tcp":
            return self._tcp()
        if name == "world":
            return Pose.identity()
        for f in self.cell.fixtures:
            if f.name == name:
                return f.pose
        for art in self.cell.articulations:
            if name == f"{art.name}.handle":
                return self.handle_pose(art.name)
        raise ConfigError(f"the cell has no frame {name!r}")

    def resting(self, name: str) -> tuple[str, str] | None:
        """(stable pose, where) for an object at rest: where is the capture frame holding it or the
        support it rests on; None while it is held or anywhere else."""
        if self.held == name or name in self.absent:
            return None
        obj = self.cell.object(name)
        p, q = self.boxes[name]
        for frame in self.cell.frames:
            if frame.capture is not None and np.linalg.norm(p - frame.pose.position) < 1e-9:
                local = so3.multiply(so3.conjugate(frame.pose.orientation), q)
                stable, angle = obj.nearest_stable_pose(local)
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

    def render(self, path_png: str | os.PathLike[str], width: int = 640, height: int = 480) -> None:
        """Save a PNG snapshot of the cell.

        Raises:
            NoGLBackendError: no offscreen GL backend.
        """
        if self._snapshotter is None or (self._snapshotter.width, self._snapshotter.height) != (width, height):
            if self._snapshotter is not None:
                self._snapshotter.close()
            self._snapshotter = Snapshotter(self.model, width, height)
        self._snapshotter.save(self.data, path_png)

    def close(self) -> None:
        """Release the GL context (if a snapshot made one)."""
        if self._snapshotter is not None:
            self._snapshotter.close()
            self._snapshotter = None

    # --- the recorder's transforms --------------------------------------------------------------

    def static_transforms(self) -> list[Transform]:
        """Parent → child transforms that never change: the arm's fixed bodies (world → base_link,
        link6 → tool0), its body → tcp, and world → each static frame of the cell."""
        names, rel_p, rel_q = self._chain_relative()
        static = [(names[i], names[i + 1], rel_p[i], rel_q[i]) for i in range(len(rel_p)) if self._fixed[i]]
        site = self.cm.tcp_site
        static.append((names[-1], "tcp", self.model.site_pos[site].copy(), so3.from_wxyz(self.model.site_quat[site])))
        static += [("world", name, pose.position, pose.orientation) for name, pose in self._static.items()]
        return static

    def arm_transforms(self) -> list[Transform]:
        """Parent → child transforms of the arm's moving bodies (base_link → link1 … link6)."""
        names, rel_p, rel_q = self._chain_relative()
        return [(names[i], names[i + 1], rel_p[i], rel_q[i]) for i in range(len(rel_p)) if not self._fixed[i]]

    def camera_transforms(self, noise: bool = True) -> list[Transform]:
        """World → each object and world → each articulation marker, as the camera estimates them (for a
        recording: the noise from `recording_rng`, not from the observations' stream)."""
        truth = self._camera_truth()
        return [("world", name, *(self._noisy(pose, self.recording_rng) if noise and self.noise else pose))
                for name, pose in truth.items()]

    def _chain_relative(self) -> tuple[list[str], list[np.ndarray], list[np.ndarray]]:
        """Each chain body in its parent's frame (MuJoCo's quaternion functions: this runs at 100 Hz)."""
        rel_p, rel_q = [], []
        parent_p, parent_inv = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
        for body in self.cm.chain:
            p, q = np.zeros(3), np.zeros(4)
            mujoco.mju_rotVecQuat(p, self.data.xpos[body] - parent_p, parent_inv)
            mujoco.mju_mulQuat(q, parent_inv, self.data.xquat[body])
            rel_p.append(p)
            rel_q.append(so3.from_wxyz(q))
            parent_p = self.data.xpos[body]
            parent_inv = np.zeros(4)
            mujoco.mju_negQuat(parent_inv, self.data.xquat[body])
        return ["world"] + self._names, rel_p, rel_q

    # --- internals ------------------------------------------------------------------------------

    def _camera_truth(self) -> dict[str, Pose]:
        out = {obj.name: self.boxes[obj.name] @ obj.frame for obj in self.cell.objects if obj.name not in self.absent}
        for art in self.cell.articulations:
            out[art.marker] = art.part_pose(self.joints[art.name])
        return out

    @staticmethod
    def _noisy(pose: Pose, rng: np.random.Generator) -> Pose:
        p, q = pose
        dp = rng.normal(0.0, POSITION_NOISE / math.sqrt(3), 3)
        dr = rng.normal(0.0, ANGLE_NOISE / math.sqrt(3), 3)
        return Pose(p + dp, so3.multiply(so3.from_rotation_vector(dr)[0], q))

    def _tcp(self) -> Pose:
        site = self.cm.tcp_site
        wxyz = np.zeros(4)
        mujoco.mju_mat2Quat(wxyz, self.data.site_xmat[site])
        return Pose(self.data.site_xpos[site].copy(), so3.from_wxyz(wxyz))

    def _let_go(self, name: str) -> None:
        if self.held == name:
            self.held, self._grip, self._riders = None, None, []

    def _captured_by(self, obj: MovableObject, p: np.ndarray, q: np.ndarray) -> Placement | None:
        """The capture frame that holds `obj` released at (p, q), as a placement, or None."""
        for frame in self.cell.frames:
            accepts = frame.capture.accepts.get(obj.name, ()) if frame.capture is not None else ()
            if not accepts or np.linalg.norm(p - frame.pose.position) > frame.capture.radius:
                continue
            local = so3.multiply(so3.conjugate(frame.pose.orientation), q)
            stable, angle = obj.nearest_stable_pose(local)
            if stable.name in accepts and angle <= frame.capture.tolerance:
                return Placement(stable.name, at=frame.name)
        return None

    def _on_support(self, p: np.ndarray, quaternion: np.ndarray, height: float, tolerance: float,
                    exclude: set[str] = frozenset()) -> tuple[Pose, Support | None]:
        """The box at x, y of `p`, resting on the highest support beneath its lowest point (or left
        where it is when there is none), and that support; `exclude`: objects that are no support."""
        bottom = p[2] - height
        support = self._support_beneath(p, bottom, tolerance, exclude)
        floor = support.top if support is not None else bottom
        return Pose(np.array([p[0], p[1], floor + height]), quaternion.copy()), support

    def _support_beneath(self, p: np.ndarray, bottom: float, tolerance: float, exclude: set[str]) -> Support | None:
        """The highest support under x, y of `p` whose top is at most `tolerance` above `bottom` (None: none)."""
        beneath = [s for s in self.supports(exclude) if s.covers(p) and bottom >= s.top - tolerance]
        return max(beneath, key=lambda s: s.top, default=None)  # the first of the highest: a fixture's

    def _support(self, name: str, placed: str, riders: set[str]) -> Support:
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

    def _resting_on(self, name: str) -> list[tuple[str, Pose]]:
        """What rests on object or articulation `name`, and on that, and so on: each object with its box
        pose in `name`'s frame (an object's box axes, an articulation's part frame)."""
        if name not in self.boxes and name not in self.joints:
            return []  # not in the cell yet
        on: dict[str, str] = {}
        for obj in self.cell.objects:
            if obj.name in self.boxes and obj.name not in self.absent and obj.name != self.held:
                p, q = self.boxes[obj.name]
                bottom = p[2] - rest_height(obj.vertices, q)
                support = self._support_beneath(p, bottom, RESTING, {obj.name})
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

    def _carry(self, frame: Pose, riders: list[tuple[str, Pose]]) -> None:
        """Move what rests on a thing with it, to where the thing's frame is now."""
        for name, relative in riders:
            self.boxes[name] = frame @ relative

    def _move_to(self, pose: Pose, label: str, then: str | None = None, goal: np.ndarray | None = None) -> None:
        """Move the TCP to `pose` (to the arm configuration `goal` when given: no IK)."""
        guard = self.collisions
        if goal is None:
            result = self.ik.solve(pose[0], pose[1], self.q, extra_seeds=(self.cm.home[self._qadr],),
                                   accept=None if guard is None else (lambda q: not guard.collides_at(q, then)))
            if not result.reached:
                raise ReplayError(f"{label}: unreachable: {ik_residual(result, self.model, self.cm.arm_joints)}")
            goal = result.q
        q0, q1 = self.q.copy(), goal.copy()
        path = [q1]
        if guard is not None:
            path, contact, tried = guard.reach(q0, q1, (pose[0], pose[1]), then)
            guard.released = None
            if contact is not None:
                self._follow(q0, q0 + contact.fraction * (q1 - q0))  # a snapshot now shows the contact
                self._stopped_from = q0
                raise collision_error(label, contact, tried)
        self._follow(self.q.copy(), *path)

    def _follow(self, q0: np.ndarray, *points: np.ndarray) -> None:
        """Move the arm along the joint-space path q0 → points… on the clock: one cosine speed profile over
        the whole path, so the arm does not stop at a path's corners (only where a waypoint is)."""
        corners = [q0, *points]
        lengths = [float(np.max(np.abs(b - a))) for a, b in zip(corners, corners[1:])]
        total = sum(lengths)
        seconds = max(MIN_MOVE_S, total / JOINT_SPEED)
        steps = max(1, math.ceil(seconds * 1e9 / TICK_NS))
        ends = np.cumsum(lengths)
        for k in range(1, steps + 1):
            s = 0.5 - 0.5 * math.cos(math.pi * k / steps)
            if len(points) == 1:
                self.q = q0 + s * (points[0] - q0)
            else:
                i = min(int(np.searchsorted(ends, s * total)), len(points) - 1)
                start = ends[i] - lengths[i]
                f = (s * total - start) / lengths[i] if lengths[i] > 0 else 1.0
                self.q = corners[i] + f * (corners[i + 1] - corners[i])
            self._tick()
        self.q = points[-1].copy()

    def _move_fingers(self, target: np.ndarray) -> None:
        f0 = self.fingers.copy()
        steps = max(1, math.ceil(GRIPPER_S * 1e9 / TICK_NS)) if len(f0) else 1
        for k in range(1, steps + 1):
            self.fingers = f0 + (k / steps) * (target - f0)
            self._tick()

    def _closed_fingers(self) -> np.ndarray:
        """Fingers closed onto what is held (its half-width along the tool's y axis), else shut."""
        lo, hi = self._finger_range[:, 0], self._finger_range[:, 1]
        if self.held in self.boxes:
            p_tcp, q_tcp = self._tcp()
            y = so3.rotate(q_tcp, np.array([0.0, 1.0, 0.0]))
            p, q = self.boxes[self.held]
            pts = so3.rotate(q[None], self.cell.object(self.held).vertices) + p - p_tcp
            return np.clip(np.max(np.abs(pts @ y)), lo, hi)
        if self.held in self.joints:
            return np.clip(self.cell.articulation(self.held).handle.radius, lo, hi)
        return lo.copy()

    def grasp_target(self, tcp_position: np.ndarray) -> str | None:
        """The object or articulation whose centre or handle is nearest `tcp_position`, within `GRASP_RADIUS`."""
        near = [(float(np.linalg.norm(pose.position - tcp_position)), name) for name, pose in self.boxes.items()
                if name not in self.absent]
        near += [(float(np.linalg.norm(self.handle_pose(name).position - tcp_position)), name) for name in self.joints]
        distance, name = min(near, default=(np.inf, ""))
        return name if distance <= GRASP_RADIUS else None

    def _try_grasp(self) -> None:
        """Grasp the nearest object centre or handle within `GRASP_RADIUS` of the TCP, if any."""
        tcp = self._tcp()
        name = self.grasp_target(tcp.position)
        if name is not None:
            self._hold(name, tcp)

    def _hold(self, name: str, tcp: Pose) -> None:
        """Hold object or articulation `name` as it is now against the TCP at `tcp`."""
        self._riders = self._resting_on(name)
        self.held = name
        if name in self.boxes:
            self._grip = self.boxes[name].relative_to(tcp)
        else:
            self._grip_joint = (self.joints[name], self.cell.articulation(name).along(tcp.position))

    def _settle(self, name: str) -> None:
        obj = self.cell.object(name)
        p, q = self.boxes[name]
        placement = self._captured_by(obj, p, q)
        if placement is not None:
            frame = self.cell.frame(placement.at or "")
            stable = obj.stable_pose(placement.pose)
            self.boxes[name] = Pose(frame.pose.position.copy(), so3.multiply(frame.pose.orientation, stable.quaternion))
            return
        nearest, _ = obj.nearest_stable_pose(q)
        height = rest_height(obj.vertices, nearest.quaternion)
        # released partly inside a support (a waypoint's camera error), the object rests on it, not
        # under it: a support is beneath while the object's centre is above its top
        riders = {rider for rider, _ in self._riders}
        self.boxes[name], _ = self._on_support(p, nearest.quaternion, height, tolerance=height,
                                               exclude={name, *riders})
        self._carry(self.boxes[name], self._riders)

    def _update(self) -> None:
        """Apply the state to MuJoCo's data, then move what the gripper holds with it."""
        d = self.data
        d.qpos[self._qadr] = self.q
        if len(self._finger_qadr):
            d.qpos[self._finger_qadr] = self.fingers
        mujoco.mj_kinematics(self.model, d)
        if self.held in self.boxes and self._grip is not None:
            self.boxes[self.held] = self._tcp() @ self._grip
            self._carry(self.boxes[self.held], self._riders)
        elif self.held in self.joints:
            s0, along0 = self._grip_joint
            art = self.cell.articulation(self.held)
            self.joints[self.held] = float(np.clip(s0 + art.along(self._tcp()[0]) - along0, 0.0, 1.0))
            self._carry(art.part_pose(self.joints[self.held]), self._riders)
        for name, pose in self.boxes.items():
            d.mocap_pos[self.cm.mocap[name]] = pose.position if name not in self.absent else _OUT_OF_SIGHT
            d.mocap_quat[self.cm.mocap[name]] = so3.to_wxyz(pose.orientation)
        for name, s in self.joints.items():
            part = self.cell.articulation(name).part_pose(s)
            d.mocap_pos[self.cm.mocap[name]] = part.position
            d.mocap_quat[self.cm.mocap[name]] = so3.to_wxyz(part.orientation)
        mujoco.mj_kinematics(self.model, d)

    def _tick(self) -> None:
        self.t_ns += TICK_NS
        self._update()
        self._sample()

    def _sample(self, force: bool = False) -> None:
        if self.recorder is not None:
            self.recorder.sample(self.t_ns, self.static_transforms, self.arm_transforms, self.camera_transforms,
                                 force=force)


def _inside(corners: np.ndarray, point: np.ndarray) -> bool:
    """Whether x, y `point` lies in the convex polygon `corners` (K, 2, in order), its edges included."""
    edges = np.roll(corners, -1, axis=0) - corners
    cross = edges[:, 0] * (point[1] - corners[:, 1]) - edges[:, 1] * (point[0] - corners[:, 0])
    return bool(np.all(cross >= -1e-12) or np.all(cross <= 1e-12))


def _same_place(a: Any, b: Any) -> bool:
    """Whether two waypoint poses put the TCP at one place (within the IK's tolerance)."""
    return bool(np.linalg.norm(np.subtract(Pose.of(*a).position, Pose.of(*b).position)) <= 1e-3)


def _off(art: Articulation, state: str, seen: Pose) -> float:
    """How far an observed marker is from where articulation `art` puts it at `state` (m, + 0.1 m per rad)."""
    want = art.part_pose(art.fraction(state))
    turn = so3.angle_between(want.orientation, seen.orientation)[0]
    return float(np.linalg.norm(seen.position - want.position) + 0.1 * turn)


def ik_residual(result: IkResult, model: mujoco.MjModel, joints: tuple[int, ...]) -> str:
    """How far the IK got, and the arm joints (by name) it left at a limit."""
    text = (f"{result.position_error * 1000:.1f} mm and {np.rad2deg(result.angle_error):.2f} deg from the target "
            f"(tolerance 1 mm, 0.5 deg)")
    if result.at_limit:
        names = [model.joint(joints[i]).name for i in result.at_limit]
        text += f"; at the limit of {', '.join(names)}"
    return text
