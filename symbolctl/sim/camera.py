"""What a simulated cell shows: its frames' poses, the camera's noisy estimates and the TF a recording writes.

The camera-estimated frames (each object's frame, each articulation's marker) get seeded noise when
observed (`scene`, recordings): ~1 mm and ~0.5° RMS. Same cell, arm, seed and calls → the same
poses and files.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from symbolctl.errors import ConfigError, ReplayError
from symbolctl.formats.cell import Cell
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.sim.model import CellModel
from symbolctl.sim.record import Transform
from symbolctl.sim.world import World

POSITION_NOISE = 1e-3    # m, RMS of the camera's position error
ANGLE_NOISE = np.deg2rad(0.5)  # rad, RMS of the camera's orientation error


def site_pose(model: mujoco.MjModel, data: mujoco.MjData, site: int) -> Pose:
    """The world pose of a site (the TCP) as MuJoCo's kinematics put it."""
    wxyz = np.zeros(4)
    mujoco.mju_mat2Quat(wxyz, data.site_xmat[site])
    return Pose(data.site_xpos[site].copy(), so3.from_wxyz(wxyz))


class Camera:
    """The frames of a cell around its arm, true or as the camera estimates them (see the module docstring)."""

    def __init__(self, cell: Cell, cm: CellModel, data: mujoco.MjData, world: World, seed: int = 0,
                 noise: bool = True) -> None:
        self.cell = cell
        self.cm = cm
        self.model = cm.model
        self.data = data
        self.world = world
        # Two streams of camera noise from one seed: what the robot observes (`scene`) and what a recording
        # writes (`camera_transforms`). With one, recording drew noise the next observation would have
        # drawn, so `--record` changed the observed scene, the waypoints resolved through it and the run
        # (a drawer cell's physics replay failed with it and succeeded without). Either stream alone
        # draws what the single one did: a replay and a recorded demonstration stay byte-identical.
        self.rng = np.random.default_rng(seed)
        self.recording_rng = np.random.default_rng(seed)
        self.noise = noise
        self.names = [self.model.body(b).name or f"body{b}" for b in cm.chain]
        self.fixed = [bool(self.model.body_jntnum[b] == 0) for b in cm.chain]
        if self.names[0] == "world":
            raise ReplayError("the robot's root body must not be called 'world'")
        self.static = cell.static_frames()

    def tcp(self) -> Pose:
        """The TCP's world pose now."""
        return site_pose(self.model, self.data, self.cm.tcp_site)

    def frame_poses(self, noise: bool = False) -> dict[str, Pose]:
        """World poses of every frame: world, the arm's bodies (base_link, link1 … link6, tool0 for
        the built-in arm), tcp, the camera frames (objects, markers), then the cell's static frames;
        `noise` perturbs the camera ones."""
        out: dict[str, Pose] = {"world": Pose.identity()}
        for name, body in zip(self.names, self.cm.chain):
            out[name] = Pose(self.data.xpos[body].copy(), so3.from_wxyz(self.data.xquat[body]))
        out["tcp"] = self.tcp()
        for name, pose in self.world.camera_truth().items():
            out[name] = _noisy(pose, self.rng) if noise and self.noise else pose
        for name, pose in self.static.items():
            out[name] = Pose(pose.position.copy(), pose.orientation.copy())
        return out

    def scene(self) -> dict[str, Pose]:
        """What the robot perceives now: the TCP pose, the camera estimates and the static frames."""
        frames = self.frame_poses(noise=True)
        return {name: frames[name] for name in ("world", "tcp", *self.world.camera_truth(), *self.static)}

    def frame_pose(self, name: str) -> Pose:
        """The true world pose of any frame the simulator knows (no noise): published frames, the
        fixtures' frames, and `<articulation>.handle` (the handle, in the part's orientation)."""
        truth = self.world.camera_truth()
        if name in truth:
            return truth[name]
        if name in self.static:
            return self.static[name]
        if name == "tcp":
            return self.tcp()
        if name == "world":
            return Pose.identity()
        for f in self.cell.fixtures:
            if f.name == name:
                return f.pose
        for art in self.cell.articulations:
            if name == f"{art.name}.handle":
                return self.world.handle_pose(art.name)
        raise ConfigError(f"the cell has no frame {name!r}")

    # --- the recorder's transforms --------------------------------------------------------------

    def static_transforms(self) -> list[Transform]:
        """Parent → child transforms that never change: the arm's fixed bodies (world → base_link,
        link6 → tool0), its body → tcp, and world → each static frame of the cell."""
        names, rel_p, rel_q = self._chain_relative()
        static = [(names[i], names[i + 1], rel_p[i], rel_q[i]) for i in range(len(rel_p)) if self.fixed[i]]
        site = self.cm.tcp_site
        static.append((names[-1], "tcp", self.model.site_pos[site].copy(), so3.from_wxyz(self.model.site_quat[site])))
        static += [("world", name, pose.position, pose.orientation) for name, pose in self.static.items()]
        return static

    def arm_transforms(self) -> list[Transform]:
        """Parent → child transforms of the arm's moving bodies (base_link → link1 … link6)."""
        names, rel_p, rel_q = self._chain_relative()
        return [(names[i], names[i + 1], rel_p[i], rel_q[i]) for i in range(len(rel_p)) if not self.fixed[i]]

    def camera_transforms(self, noise: bool = True) -> list[Transform]:
        """World → each object and world → each articulation marker, as the camera estimates them (for a
        recording: the noise from `recording_rng`, not from the observations' stream)."""
        truth = self.world.camera_truth()
        return [("world", name, *(_noisy(pose, self.recording_rng) if noise and self.noise else pose))
                for name, pose in truth.items()]

    def _chain_relative(self) -> tuple[list[str], list[np.ndarray], list[np.ndarray]]:
        """Each chain body in its parent's frame. MuJoCo's quaternion functions, not `Pose.relative_to`:
        this runs at 100 Hz, and the recordings pinned by tests/data/taught_demos.json hold their bits."""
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
        return ["world"] + self.names, rel_p, rel_q


def _noisy(pose: Pose, rng: np.random.Generator) -> Pose:
    p, q = pose
    dp = rng.normal(0.0, POSITION_NOISE / math.sqrt(3), 3)
    dr = rng.normal(0.0, ANGLE_NOISE / math.sqrt(3), 3)
    return Pose(p + dp, so3.multiply(so3.from_rotation_vector(dr)[0], q))
