"""The kinematic simulator of a cell: the arm moves through waypoints, objects follow the gripper.

Generic over the cell's objects, articulations and frames (`symbolctl.formats.cell`). Nothing is
dynamic. The arm follows joint-space paths between IK solutions of its waypoints on a simulated
clock (10 ms ticks); a grasped object moves rigidly with the TCP; a released one comes to rest where
`sim.world` says (held by a capture frame, or in its nearest stable pose on the support beneath). An
articulation moves only along its joint, clamped to its limits, while the gripper holds its handle.

A waypoint the arm cannot reach within 1 mm / 0.5° (or only past a joint limit) fails the step with
a `ReplayError`, as on a real arm: the arm stays where it got to.

`Simulator` is the arm's motion on the clock (what `PhysicsSimulator` replaces with dynamics), composed
with the cell's world state (`sim.world.World`: what is where, the scene set-up) and its camera
(`sim.camera.Camera`: the frames, the noisy observations, the TF outputs); its public methods are the
ones replay, scripts and tests use, each world or camera one handed to its owner.
"""

from __future__ import annotations

import math
import os
from collections.abc import Collection, Mapping, Sequence
from typing import Any

import mujoco
import numpy as np

from symbolctl.errors import ReplayError
from symbolctl.formats.cell import Cell, Placement
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.sim.camera import Camera
from symbolctl.sim.ik import ArmIk, IkResult
from symbolctl.sim.model import CellModel, build_model
from symbolctl.sim.motion import GRASP, RELEASE, CellCollisions, collision_error
from symbolctl.sim.record import TfRecorder, Transform
from symbolctl.sim.render import Snapshotter
from symbolctl.sim.world import Support, World

TICK_NS = 10_000_000     # the simulated clock's step (100 Hz)
JOINT_SPEED = 1.0        # rad/s (or m/s) of the fastest joint on a path between waypoints
MIN_MOVE_S = 0.3         # s: the shortest move between two waypoints
GRIPPER_S = 0.3          # s: closing or opening the fingers

OUT_OF_SIGHT = np.array([0.0, 0.0, -10.0])  # where an absent object's body is drawn: under the floor

# A waypoint in the world frame, as `execute_waypoints` takes it (not `formats.skills.Waypoint`, which is
# relative to an entity): {"pose": (position, quaternion x y z w), "gripper": "open"|"close"|None, "label"?}
WorldWaypoint = Mapping[str, Any]


class Simulator:
    """A cell around a kinematic arm. Build it with `Simulator.from_cell`."""

    def __init__(self, cell: Cell, cm: CellModel, seed: int = 0, noise: bool = True) -> None:
        self.cell = cell
        self.cm = cm
        self.model = cm.model
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = cm.home
        self.t_ns = 0
        self.recorder: TfRecorder | None = None
        self._qadr = np.array([self.model.jnt_qposadr[j] for j in cm.arm_joints])
        self._finger_qadr = np.array([self.model.jnt_qposadr[j] for j in cm.finger_joints], dtype=int)
        self._finger_range = np.array([self.model.jnt_range[j] for j in cm.finger_joints]).reshape(-1, 2)
        self.ik = ArmIk(self.model, cm.tcp_site, cm.arm_joints, cm.home, seed=seed)
        self.q = cm.home[self._qadr].copy()
        self.fingers = self._finger_range[:, 1].copy()
        self.world = World(cell, self.model, self.data, self._update)
        self.camera = Camera(cell, cm, self.data, self.world, seed=seed, noise=noise)
        self._snapshotter: Snapshotter | None = None
        self.collisions = CellCollisions(self) if cell.collision.check else None
        self._stopped_from: np.ndarray | None = None  # where the segment a collision stopped began
        self.world.set_up()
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

    # --- the world state (`World`) --------------------------------------------------------------

    @property
    def boxes(self) -> dict[str, Pose]:
        """Each object's box axes in the world (`World.boxes`)."""
        return self.world.boxes

    @property
    def joints(self) -> dict[str, float]:
        """Each articulation's fraction of its range, 0 … 1 (`World.joints`)."""
        return self.world.joints

    @property
    def absent(self) -> set[str]:
        """The objects taken out of the cell (`World.absent`)."""
        return self.world.absent

    @property
    def held(self) -> str | None:
        """The object or articulation in the gripper (`World.held`)."""
        return self.world.held

    def place(self, name: str, placement: Placement, moving_later: Collection[str] = ()) -> None:
        """Put object `name` in a stable pose (`World.place`)."""
        self.world.place(name, placement, moving_later)

    def remove(self, name: str) -> None:
        """Take object `name` out of the cell (`World.remove`)."""
        self.world.remove(name)

    def set_articulation(self, name: str, state: str | float) -> None:
        """Put an articulation at a named state or a joint value (`World.set_articulation`)."""
        self.world.set_articulation(name, state)

    def arrange(self, frames: Mapping[str, Pose]) -> None:
        """Put the movable parts where `frames` have them (`World.arrange`)."""
        self.world.arrange(frames)

    def resting(self, name: str) -> tuple[str, str] | None:
        """(stable pose, where) for an object at rest, else None (`World.resting`)."""
        return self.world.resting(name)

    def supports(self, exclude: set[str] = frozenset()) -> list[Support]:
        """Where a released object can come to rest now (`World.supports`)."""
        return self.world.supports(exclude)

    def overlaps(self) -> list[tuple[str, str, float]]:
        """Objects inside another object or a moving part (`World.overlaps`)."""
        return self.world.overlaps()

    def overlap_text(self, name: str, other: str, depth: float) -> str:
        """An overlap as a user reads it, "blk3 ends inside blk1 (15.0 mm deep)" (`World.overlap_text`)."""
        return self.world.overlap_text(name, other, depth)

    def articulation_state(self, name: str) -> str | None:
        """The named state an articulation is at, or None between states."""
        return self.world.articulation_state(name)

    def marker_pose(self, name: str) -> Pose:
        """Articulation `name`'s part frame (its marker), true pose."""
        return self.world.marker_pose(name)

    def handle_pose(self, name: str) -> Pose:
        """Where the gripper takes articulation `name`: its handle, in the part's orientation."""
        return self.world.handle_pose(name)

    def grasp_target(self, tcp_position: np.ndarray) -> str | None:
        """What closing the gripper at `tcp_position` would grasp (`World.grasp_target`)."""
        return self.world.grasp_target(tcp_position)

    # --- motion ---------------------------------------------------------------------------------

    def move_to_scan_pose(self) -> None:
        """Move the arm to its configuration at the cell's scan pose (no waypoint event); stopped by a
        collision, the arm first backs off along the segment it came by."""
        if self._stopped_from is not None:
            self._follow(self.q.copy(), self._stopped_from)
            self._stopped_from = None
        self.move_to(self.cell.scan_pose, "scan pose", goal=self.scan_q)

    def at_scan_pose(self) -> bool:
        """Whether the TCP is at the scan pose (within the IK's tolerance)."""
        p, q = self.tcp()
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
        self.move_to(pose, label, {"close": GRASP, "open": RELEASE}.get(then or ""))
        self.event("waypoint")

    def execute_waypoints(self, waypoints: Sequence[WorldWaypoint]) -> None:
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
                tcp = self.tcp()
                target = self.world.grasp_target(tcp.position)
                if target is not None:
                    self.world.hold(target, tcp)
            self._move_fingers(self._closed_fingers())
            self.event("grasp")
        elif action == "open":
            self.event("release")
            if self.held in self.boxes:
                self.world.settle(self.held)
            released = self.world.release()
            if self.collisions is not None:
                self.collisions.released = released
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
            self.sample(force=True)
            self.recorder.event(self.t_ns, text)

    # --- observation (`Camera`) -----------------------------------------------------------------

    def tcp(self) -> Pose:
        """The TCP's world pose now."""
        return self.camera.tcp()

    def frame_poses(self, noise: bool = False) -> dict[str, Pose]:
        """World poses of every frame, `noise` perturbing the camera's (`Camera.frame_poses`)."""
        return self.camera.frame_poses(noise)

    def scene(self) -> dict[str, Pose]:
        """What the robot perceives now: the TCP pose, the camera estimates and the static frames."""
        return self.camera.scene()

    def object_pose(self, name: str) -> Pose:
        """The true pose of object `name`'s published frame (no noise)."""
        return self.world.camera_truth()[self.cell.object(name).name]

    def frame_pose(self, name: str) -> Pose:
        """The true world pose of any frame the simulator knows, no noise (`Camera.frame_pose`)."""
        return self.camera.frame_pose(name)

    def static_transforms(self) -> list[Transform]:
        """Parent → child transforms that never change (`Camera.static_transforms`)."""
        return self.camera.static_transforms()

    def arm_transforms(self) -> list[Transform]:
        """Parent → child transforms of the arm's moving bodies (`Camera.arm_transforms`)."""
        return self.camera.arm_transforms()

    def camera_transforms(self, noise: bool = True) -> list[Transform]:
        """World → each camera frame, as the camera estimates them for a recording (`Camera.camera_transforms`)."""
        return self.camera.camera_transforms(noise)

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

    # --- internals ------------------------------------------------------------------------------

    def move_to(self, pose: Pose, label: str, then: str | None = None, goal: np.ndarray | None = None) -> None:
        """Move the TCP to `pose` (to the arm configuration `goal` when given: no IK), with no event: the one place
        the arm moves between IK solutions (`move_through` and `move_to_scan_pose` go through it)."""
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
            p_tcp, q_tcp = self.tcp()
            y = so3.rotate(q_tcp, np.array([0.0, 1.0, 0.0]))
            p, q = self.boxes[self.held]
            pts = so3.rotate(q[None], self.cell.object(self.held).vertices) + p - p_tcp
            return np.clip(np.max(np.abs(pts @ y)), lo, hi)
        if self.held in self.joints:
            return np.clip(self.cell.articulation(self.held).handle.radius, lo, hi)
        return lo.copy()

    def _update(self) -> None:
        """Apply the state to MuJoCo's data, then move what the gripper holds with it."""
        d = self.data
        d.qpos[self._qadr] = self.q
        if len(self._finger_qadr):
            d.qpos[self._finger_qadr] = self.fingers
        mujoco.mj_kinematics(self.model, d)
        self.world.follow_tcp(self.tcp())
        for name, pose in self.boxes.items():
            d.mocap_pos[self.cm.mocap[name]] = pose.position if name not in self.absent else OUT_OF_SIGHT
            d.mocap_quat[self.cm.mocap[name]] = so3.to_wxyz(pose.orientation)
        for name, s in self.joints.items():
            part = self.cell.articulation(name).part_pose(s)
            d.mocap_pos[self.cm.mocap[name]] = part.position
            d.mocap_quat[self.cm.mocap[name]] = so3.to_wxyz(part.orientation)
        mujoco.mj_kinematics(self.model, d)

    def _tick(self) -> None:
        self.t_ns += TICK_NS
        self._update()
        self.sample()

    def sample(self, force: bool = False) -> None:
        """Hand the recorder (if any) the transforms of this tick (`force`: also when it would skip it: an event's).

        Called once per tick, and again at an event: the seam a test or a benchmark wraps to watch the arm.
        """
        if self.recorder is not None:
            self.recorder.sample(self.t_ns, self.static_transforms, self.arm_transforms, self.camera_transforms,
                                 force=force)


def _same_place(a: Any, b: Any) -> bool:
    """Whether two waypoint poses put the TCP at one place (within the IK's tolerance)."""
    return bool(np.linalg.norm(np.subtract(Pose.of(*a).position, Pose.of(*b).position)) <= 1e-3)


def ik_residual(result: IkResult, model: mujoco.MjModel, joints: tuple[int, ...]) -> str:
    """How far the IK got, and the arm joints (by name) it left at a limit."""
    text = (f"{result.position_error * 1000:.1f} mm and {np.rad2deg(result.angle_error):.2f} deg from the target "
            f"(tolerance 1 mm, 0.5 deg)")
    if result.at_limit:
        names = [model.joint(joints[i]).name for i in result.at_limit]
        text += f"; at the limit of {', '.join(names)}"
    return text
