"""Inverse kinematics of the TCP site: damped least squares within the joint limits, with restarts.

Deterministic: the restarts are drawn from a generator seeded the same way at every call, so a
target and a start configuration always give the same answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from symbolctl.geometry import so3

POSITION_TOLERANCE = 1e-3          # m: a waypoint farther than this is not reached
ANGLE_TOLERANCE = np.deg2rad(0.5)  # rad

_CONVERGED_POSITION = 1e-5
_CONVERGED_ANGLE = 1e-4
_DAMPING = 1e-2
_MAX_STEP = 0.25  # rad per iteration: keeps the linearisation honest far from the target
_ITERATIONS = 150


@dataclass(frozen=True)
class IkResult:
    """A configuration of the arm's joints and how far its TCP is from the target."""

    q: np.ndarray
    position_error: float  # m
    angle_error: float     # rad
    at_limit: tuple[int, ...]  # arm-joint indices sitting on a limit

    @property
    def reached(self) -> bool:
        return self.position_error <= POSITION_TOLERANCE and self.angle_error <= ANGLE_TOLERANCE


class ArmIk:
    """IK over the joints `joints` (hinge or slide) of `model` for the pose of site `site`."""

    def __init__(self, model: mujoco.MjModel, site: int, joints: tuple[int, ...], base_qpos: np.ndarray,
                 restarts: int = 8, seed: int = 0) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.data.qpos[:] = base_qpos
        self.site = site
        self.qadr = np.array([model.jnt_qposadr[j] for j in joints])
        self.dofadr = np.array([model.jnt_dofadr[j] for j in joints])
        lo, hi = [], []
        for j in joints:
            if model.jnt_limited[j]:
                lo.append(model.jnt_range[j, 0])
                hi.append(model.jnt_range[j, 1])
            else:
                lo.append(-2 * np.pi)
                hi.append(2 * np.pi)
        self.lower = np.array(lo)
        self.upper = np.array(hi)
        self.hinge = np.array([model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in joints])
        self.restarts = restarts
        self.seed = seed
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._quat = np.zeros(4)
        self._local = np.zeros(3)

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World pose (position, quaternion x y z w) of the site at arm configuration `q`."""
        self._set(q)
        return self.data.site_xpos[self.site].copy(), so3.from_matrix(self.data.site_xmat[self.site])[0]

    def solve(self, position: np.ndarray, quaternion: np.ndarray, q_start: np.ndarray,
              extra_seeds: tuple[np.ndarray, ...] = ()) -> IkResult:
        """The configuration reaching the target pose nearest (in joint space) to `q_start`.

        Tries `q_start` first and returns at once if it converges; otherwise tries `extra_seeds`
        and `restarts` seeds drawn around `q_start` and in the joint ranges, and returns the
        converged solution closest to `q_start`, or the one with the smallest residual.
        """
        target_p = np.asarray(position, dtype=np.float64)
        q = np.asarray(quaternion, dtype=np.float64)
        target_wxyz = so3.to_wxyz(q) / np.linalg.norm(q)
        q_start = np.clip(np.asarray(q_start, dtype=np.float64), self.lower, self.upper)
        first = self._unwrap(self._descend(q_start, target_p, target_wxyz), q_start)
        if first.reached:
            return first
        rng = np.random.default_rng(self.seed)
        n = len(q_start)
        span_lo, span_hi = np.maximum(self.lower, -np.pi), np.minimum(self.upper, np.pi)
        seeds = list(extra_seeds)
        for k in range(self.restarts):
            if k % 2 == 0:
                seeds.append(q_start + rng.uniform(-1.0, 1.0, n))
            else:
                seeds.append(rng.uniform(span_lo, span_hi))
        results = [first] + [self._unwrap(self._descend(np.clip(s, self.lower, self.upper), target_p, target_wxyz),
                                          q_start) for s in seeds]
        reached = [r for r in results if r.reached]
        if reached:
            return min(reached, key=lambda r: float(np.max(np.abs(r.q - q_start))))
        return min(results, key=lambda r: r.position_error + 0.1 * r.angle_error)

    def _unwrap(self, result: IkResult, q_ref: np.ndarray) -> IkResult:
        """The same TCP pose with each hinge turned by whole turns to lie nearest `q_ref` (in range)."""
        q = result.q.copy()
        turns = np.round((q_ref - q) / (2 * np.pi)) * self.hinge
        shifted = q + 2 * np.pi * turns
        ok = (shifted >= self.lower) & (shifted <= self.upper)
        q[ok] = shifted[ok]
        return IkResult(q=q, position_error=result.position_error, angle_error=result.angle_error,
                        at_limit=result.at_limit)

    def _set(self, q: np.ndarray) -> None:
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)

    def _descend(self, q: np.ndarray, target_p: np.ndarray, target_wxyz: np.ndarray) -> IkResult:
        q = q.copy()
        err_p, err_r = self._error(q, target_p, target_wxyz)
        for _ in range(_ITERATIONS):
            if np.linalg.norm(err_p) < _CONVERGED_POSITION and np.linalg.norm(err_r) < _CONVERGED_ANGLE:
                break
            mujoco.mj_comPos(self.model, self.data)
            mujoco.mj_jacSite(self.model, self.data, self._jacp, self._jacr, self.site)
            jac = np.vstack([self._jacp[:, self.dofadr], self._jacr[:, self.dofadr]])
            err = np.concatenate([err_p, err_r])
            dq = jac.T @ np.linalg.solve(jac @ jac.T + _DAMPING ** 2 * np.eye(6), err)
            step = np.max(np.abs(dq))
            if step > _MAX_STEP:
                dq *= _MAX_STEP / step
            q = np.clip(q + dq, self.lower, self.upper)
            err_p, err_r = self._error(q, target_p, target_wxyz)
        tol = 1e-6
        at_limit = tuple(int(i) for i in np.flatnonzero((q <= self.lower + tol) | (q >= self.upper - tol)))
        return IkResult(q=q, position_error=float(np.linalg.norm(err_p)), angle_error=float(np.linalg.norm(err_r)),
                        at_limit=at_limit)

    def _error(self, q: np.ndarray, target_p: np.ndarray, target_wxyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position error and rotation-vector error, both in the world frame."""
        self._set(q)
        err_p = target_p - self.data.site_xpos[self.site]
        mat = self.data.site_xmat[self.site]
        mujoco.mju_mat2Quat(self._quat, mat)
        mujoco.mju_subQuat(self._local, target_wxyz, self._quat)  # log(current⁻¹ · target), site frame
        return err_p, mat.reshape(3, 3) @ self._local
