"""The kinematic simulator of the cell: the arm moves through waypoints, objects follow the gripper.

Nothing is dynamic. The arm follows joint-space paths between IK solutions of its waypoints on a
simulated clock (10 ms ticks); a grasped workpiece moves rigidly with the TCP; a released one
settles into the nearest of the cell's stable poses (by geodesic angle; the stand's fence keeps
the yaw) on the surface under it: the jaws (which hold it in the loadable pose when it is released
within their capture radius in that pose), the stand top, or the table. The door moves only along
its rail, clamped to its stroke, while the gripper holds its handle. A waypoint the arm cannot
reach within 1 mm / 0.5° (or only past a joint limit) fails the step with a `ReplayError`, as on
a real arm: the arm stays where it got to.

The camera-estimated frames (workpiece, door_marker) get seeded noise when observed (`scene`,
recordings): ~1 mm and ~0.5° RMS. Same cell, arm, seed and calls → the same poses and files.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np

from symbolctl.errors import ReplayError
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.sim.cell import Cell, CellModel, build_model, load_cell, rest_height
from symbolctl.sim.ik import ArmIk, IkResult
from symbolctl.sim.record import TfRecorder, Transform
from symbolctl.sim.render import Snapshotter

TICK_NS = 10_000_000     # the simulated clock's step (100 Hz)
JOINT_SPEED = 1.0        # rad/s (or m/s) of the fastest joint on a path between waypoints
MIN_MOVE_S = 0.3         # s: the shortest move between two waypoints
GRIPPER_S = 0.3          # s: closing or opening the fingers
GRASP_RADIUS = 0.02      # m: closing the gripper this close to the workpiece centre (or handle) grasps it
JAWS_CAPTURE = 0.02      # m: a workpiece released this close to the jaws, in the loadable pose, is clamped
LOADABLE_TOLERANCE = np.deg2rad(20.0)  # rad: how far from the loadable pose the jaws still accept it
POSITION_NOISE = 1e-3    # m, RMS of the camera's position error
ANGLE_NOISE = np.deg2rad(0.5)  # rad, RMS of the camera's orientation error

ENTITY_FRAMES = ("world", "tcp", "workpiece", "door_marker", "jaws")

Waypoint = Mapping[str, Any]  # {"pose": (position, quaternion x y z w), "gripper": "open"|"close"|None, "label"?}


class Simulator:
    """The machine-tending cell around a kinematic arm. Build it with `Simulator.from_cell`."""

    def __init__(self, cell: Cell, cm: CellModel, seed: int = 0, noise: bool = True) -> None:
        self.cell = cell
        self.cm = cm
        self.model = cm.model
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = cm.home
        self.rng = np.random.default_rng(seed)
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
        self.block = Pose.identity()
        self.door = 0.0  # 0 closed … 1 open, along the rail
        self.held: str | None = None
        self._grip: Pose | None = None   # the held workpiece in the TCP frame
        self._grip_door = (0.0, 0.0)     # (door at grasp, TCP along the rail at grasp)
        self._snapshotter: Snapshotter | None = None
        self.set_door(False)
        self.set_workpiece_pose(next(p.name for p in cell.stable_poses if p.loadable))
        result = self.ik.solve(*cell.scan_pose, self.q)
        if not result.reached:
            raise ReplayError(f"the scan pose is unreachable for this arm: {_residual(result)}")
        self.q = result.q
        self._update()

    @classmethod
    def from_cell(cls, cell_yaml: str | os.PathLike[str], robot: str | os.PathLike[str] | None = None,
                  tcp_site: str | None = None, seed: int = 0, noise: bool = True) -> Simulator:
        """The cell of `cell_yaml` around the arm `robot` (an MJCF; default the A0509-like arm).

        The arm starts at the scan pose, the door closed, the workpiece on the stand in the
        loadable pose, the clock at 0.

        Args:
            cell_yaml: the cell geometry (`symbolctl.sim.cell.default_cell_path()`: the machine-tending cell).
            robot: an MJCF arm with its root at the world origin; None for the built-in one.
            tcp_site: the name of the arm's TCP site (default "tcp").
            seed: the seed of the camera noise and of the IK restarts.
            noise: add the camera noise to the estimated frames.
        """
        cell = load_cell(cell_yaml)
        return cls(cell, build_model(cell, robot, tcp_site), seed=seed, noise=noise)

    # --- state set from outside (scene set-up, perturbations) ---------------------------------

    def set_workpiece_pose(self, name: str) -> None:
        """Put the workpiece on the stand, centred, in the stable pose `name` ("Pose 3")."""
        pose = self.cell.stable_pose(name)
        height = rest_height(self.cm.block_vertices, pose.quaternion)
        centre = self.cell.stand_position.copy()
        centre[2] = self.cell.stand_top + height
        if self.held == "workpiece":
            self.held, self._grip = None, None
        self.block = Pose(centre, pose.quaternion.copy())
        self._update()

    def set_workpiece_in_jaws(self) -> None:
        """Put the workpiece between the jaws, in the loadable pose (a loaded machine)."""
        loadable = next(p for p in self.cell.stable_poses if p.loadable)
        if self.held == "workpiece":
            self.held, self._grip = None, None
        self.block = Pose(self.cell.jaws[0].copy(), so3.multiply(self.cell.jaws[1], loadable.quaternion))
        self._update()

    def arrange(self, frames: Mapping[str, Pose]) -> None:
        """Put the movable parts where `frames` (world poses, by the frame names this cell publishes) had
        them: the door open or closed by its marker, the workpiece in the jaws or in its nearest
        stable pose on the stand."""
        cell = self.cell
        if "door_marker" in frames:
            p = frames["door_marker"].position
            self.set_door(bool(np.linalg.norm(p - cell.door_open) < np.linalg.norm(p - cell.door_closed)))
        if "workpiece" in frames:
            p, q = frames["workpiece"]
            if np.linalg.norm(p - cell.jaws[0]) < 0.05:
                self.set_workpiece_in_jaws()
                return
            nearest, _ = cell.nearest_stable_pose(so3.multiply(q, so3.conjugate(cell.workpiece_frame)))
            self.set_workpiece_pose(nearest.name)

    def set_door(self, open: bool) -> None:
        """Put the door fully open or closed (releasing its handle if held)."""
        if self.held == "door":
            self.held = None
        self.door = 1.0 if open else 0.0
        self._update()

    # --- motion ---------------------------------------------------------------------------------

    def move_to_scan_pose(self) -> None:
        """Move the TCP to the cell's scan pose (no waypoint event)."""
        self._move_to(self.cell.scan_pose, "scan pose")

    def execute_waypoints(self, waypoints: Sequence[Waypoint]) -> None:
        """Move the TCP through world-frame waypoints, applying each one's gripper action on arrival.

        A "waypoint" event is recorded on arrival at each, then "grasp" / "release" for a
        gripper action. Closing near the workpiece grasps it, near the door handle grasps the
        handle; opening releases what is held.

        Raises:
            ReplayError: a waypoint is unreachable (names it and the residual); the arm stays at
                the last waypoint it reached.
        """
        for i, wp in enumerate(waypoints):
            label = f"waypoint {i + 1}/{len(waypoints)}" + (f" ({wp['label']})" if wp.get("label") else "")
            pose = wp.get("pose")
            if pose is None or len(pose) != 2:
                raise ReplayError(f"{label}: no pose (expected (position, quaternion x y z w))")
            self._move_to(Pose.of(*pose), label)
            self.event("waypoint")
            action = wp.get("gripper")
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
            if self.held == "workpiece":
                self._settle()
            self.held, self._grip = None, None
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
        the built-in arm), tcp, workpiece, door_marker and jaws; `noise` perturbs the camera ones."""
        out: dict[str, Pose] = {"world": Pose.identity()}
        for name, body in zip(self._names, self.cm.chain):
            out[name] = Pose(self.data.xpos[body].copy(), so3.from_wxyz(self.data.xquat[body]))
        out["tcp"] = self._tcp()
        for name, pose in self._camera_truth().items():
            out[name] = self._noisy(pose) if noise and self.noise else pose
        out["jaws"] = Pose(self.cell.jaws[0].copy(), self.cell.jaws[1].copy())
        return out

    def scene(self) -> dict[str, Pose]:
        """What the robot perceives now: the TCP pose and the camera estimates of the entity frames."""
        frames = self.frame_poses(noise=True)
        return {name: frames[name] for name in ENTITY_FRAMES}

    def workpiece_pose(self) -> Pose:
        """The true pose of the camera's workpiece frame (no noise)."""
        return self._camera_truth()["workpiece"]

    def resting_pose(self) -> str | None:
        """The stable pose the workpiece rests in on the stand, or None (held, in the jaws, elsewhere)."""
        if self.held is not None or self.in_jaws():
            return None
        p, q = self.block
        for pose in self.cell.stable_poses:
            if so3.angle(so3.multiply(so3.conjugate(pose.quaternion), q))[0] < 1e-6:
                on_stand = abs(p[2] - self.cell.stand_top - rest_height(self.cm.block_vertices, q)) < 1e-9
                return pose.name if on_stand else None
        return None

    def in_jaws(self) -> bool:
        return self.held is None and bool(np.linalg.norm(self.block[0] - self.cell.jaws[0]) < 1e-9)

    def door_position(self) -> np.ndarray:
        """The door marker's true position."""
        return self.cell.door_closed + self.door * (self.cell.door_open - self.cell.door_closed)

    def handle_position(self) -> np.ndarray:
        return self.door_position() + self.cell.handle_offset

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
        link6 → tool0), its body → tcp, and world → jaws."""
        names, rel_p, rel_q = self._chain_relative()
        static = [(names[i], names[i + 1], rel_p[i], rel_q[i]) for i in range(len(rel_p)) if self._fixed[i]]
        site = self.cm.tcp_site
        static.append((names[-1], "tcp", self.model.site_pos[site].copy(), so3.from_wxyz(self.model.site_quat[site])))
        static.append(("world", "jaws", self.cell.jaws[0], self.cell.jaws[1]))
        return static

    def arm_transforms(self) -> list[Transform]:
        """Parent → child transforms of the arm's moving bodies (base_link → link1 … link6)."""
        names, rel_p, rel_q = self._chain_relative()
        return [(names[i], names[i + 1], rel_p[i], rel_q[i]) for i in range(len(rel_p)) if not self._fixed[i]]

    def camera_transforms(self, noise: bool = True) -> list[Transform]:
        """World → workpiece and world → door_marker, as the camera estimates them."""
        truth = self._camera_truth()
        return [("world", name, *(self._noisy(pose) if noise and self.noise else pose)) for name, pose in truth.items()]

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
        p, q = self.block
        return {"workpiece": Pose(p.copy(), so3.multiply(q, self.cell.workpiece_frame)),
                "door_marker": Pose(self.door_position(), np.array([0.0, 0.0, 0.0, 1.0]))}

    def _noisy(self, pose: Pose) -> Pose:
        p, q = pose
        dp = self.rng.normal(0.0, POSITION_NOISE / math.sqrt(3), 3)
        dr = self.rng.normal(0.0, ANGLE_NOISE / math.sqrt(3), 3)
        return Pose(p + dp, so3.multiply(so3.from_rotation_vector(dr)[0], q))

    def _tcp(self) -> Pose:
        site = self.cm.tcp_site
        wxyz = np.zeros(4)
        mujoco.mju_mat2Quat(wxyz, self.data.site_xmat[site])
        return Pose(self.data.site_xpos[site].copy(), so3.from_wxyz(wxyz))

    def _move_to(self, pose: Pose, label: str) -> None:
        result = self.ik.solve(pose[0], pose[1], self.q, extra_seeds=(self.cm.home[self._qadr],))
        if not result.reached:
            raise ReplayError(f"{label}: unreachable: {_residual(result, self.model, self.cm.arm_joints)}")
        q0, q1 = self.q.copy(), result.q
        seconds = max(MIN_MOVE_S, float(np.max(np.abs(q1 - q0))) / JOINT_SPEED)
        steps = max(1, math.ceil(seconds * 1e9 / TICK_NS))
        for k in range(1, steps + 1):
            s = 0.5 - 0.5 * math.cos(math.pi * k / steps)
            self.q = q0 + s * (q1 - q0)
            self._tick()
        self.q = q1.copy()

    def _move_fingers(self, target: np.ndarray) -> None:
        f0 = self.fingers.copy()
        steps = max(1, math.ceil(GRIPPER_S * 1e9 / TICK_NS)) if len(f0) else 1
        for k in range(1, steps + 1):
            self.fingers = f0 + (k / steps) * (target - f0)
            self._tick()

    def _closed_fingers(self) -> np.ndarray:
        """Fingers closed onto what is held (its half-width along the tool's y axis), else shut."""
        lo, hi = self._finger_range[:, 0], self._finger_range[:, 1]
        if self.held == "workpiece":
            p_tcp, q_tcp = self._tcp()
            y = so3.rotate(q_tcp, np.array([0.0, 1.0, 0.0]))
            p, q = self.block
            pts = so3.rotate(q[None], self.cm.block_vertices) + p - p_tcp
            return np.clip(np.max(np.abs(pts @ y)), lo, hi)
        if self.held == "door":
            return np.clip(0.008, lo, hi)
        return lo.copy()

    def _try_grasp(self) -> None:
        tcp = self._tcp()
        if np.linalg.norm(self.block.position - tcp.position) <= GRASP_RADIUS:
            self.held = "workpiece"
            self._grip = self.block.relative_to(tcp)
        elif np.linalg.norm(self.handle_position() - tcp.position) <= GRASP_RADIUS:
            self.held = "door"
            self._grip_door = (self.door, self._along_rail(tcp.position))

    def _along_rail(self, p: np.ndarray) -> float:
        rail = self.cell.door_open - self.cell.door_closed
        return float((p - self.cell.door_closed) @ rail / (rail @ rail))

    def _settle(self) -> None:
        p, q = self.block
        nearest, angle = self.cell.nearest_stable_pose(q)
        jaws_p, jaws_q = self.cell.jaws
        if (nearest.loadable and angle <= LOADABLE_TOLERANCE
                and np.linalg.norm(p - jaws_p) <= JAWS_CAPTURE):
            self.block = Pose(jaws_p.copy(), so3.multiply(jaws_q, nearest.quaternion))
            return
        height = rest_height(self.cm.block_vertices, nearest.quaternion)
        half = self.cell.stand_size[:2] / 2
        over_stand = (np.all(np.abs(p[:2] - self.cell.stand_position[:2]) <= half)
                      and p[2] - height >= self.cell.stand_top - 1e-3)
        floor = self.cell.stand_top if over_stand else 0.0
        self.block = Pose(np.array([p[0], p[1], floor + height]), nearest.quaternion.copy())

    def _update(self) -> None:
        """Apply the state to MuJoCo's data, then move what the gripper holds with it."""
        d = self.data
        d.qpos[self._qadr] = self.q
        if len(self._finger_qadr):
            d.qpos[self._finger_qadr] = self.fingers
        mujoco.mj_kinematics(self.model, d)
        if self.held == "workpiece" and self._grip is not None:
            self.block = self._tcp() @ self._grip
        elif self.held == "door":
            door0, along0 = self._grip_door
            self.door = float(np.clip(door0 + self._along_rail(self._tcp()[0]) - along0, 0.0, 1.0))
        d.mocap_pos[self.cm.workpiece_mocap] = self.block[0]
        d.mocap_quat[self.cm.workpiece_mocap] = so3.to_wxyz(self.block.orientation)
        d.mocap_pos[self.cm.door_mocap] = self.door_position()
        mujoco.mj_kinematics(self.model, d)

    def _tick(self) -> None:
        self.t_ns += TICK_NS
        self._update()
        self._sample()

    def _sample(self, force: bool = False) -> None:
        if self.recorder is not None:
            self.recorder.sample(self.t_ns, self.static_transforms, self.arm_transforms, self.camera_transforms,
                                 force=force)


def _residual(result: IkResult, model: mujoco.MjModel | None = None, joints: tuple[int, ...] = ()) -> str:
    text = (f"{result.position_error * 1000:.1f} mm and {np.rad2deg(result.angle_error):.2f} deg from the target "
            f"(tolerance 1 mm, 0.5 deg)")
    if result.at_limit:
        names = [model.joint(joints[i]).name if model is not None and joints else str(i) for i in result.at_limit]
        text += f"; at the limit of {', '.join(names)}"
    return text
