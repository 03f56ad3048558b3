"""Inverse kinematics of the TCP site, with restarts: damped least squares (`ArmIk`), or mink (`MinkArmIk`).

`ArmIk`, the simulator's, is hand-written damped least squares within the joint limits.
`MinkArmIk` solves mink's quadratic program (daqp) at each iteration: the TCP frame task under
the joint limits (`ConfigurationLimit`), the arm's other joints (fingers) frozen, and, for the geom
pairs the caller gives, mink's `CollisionAvoidanceLimit`. Both take the same steps (at most
0.25 rad per joint, scaled so that the step keeps its direction), restarts and tolerances.

mink stays beside the simulator's solver, not in it: on the same 527 targets (every IK call of the
20 demonstrations and the 9 replays, `bench/bench_ik.py`) both reach all of them with the same
residuals, but mink takes about 3× as long per solve (median 1.95 ms against 0.61 ms), and the
simulator solves IK inside its collision search (each way around a collision solves its vias, with
collision-free restarts: `sim.motion`), where that factor would be paid many times over. Its
collision limits only keep an approach from closing in (a seed already in collision stays there),
so the simulator checks whole segments instead (`sim.collision`).

Deterministic: the restarts are drawn from a generator seeded the same way at every call (and
daqp is deterministic), so a target and a start configuration always give the same answer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from symbolctl.geometry import so3

POSITION_TOLERANCE = 1e-3          # m: a waypoint farther than this is not reached
# The other goal configurations of one TCP pose (`alternatives`): for a 6-hinge arm the three branch flips and
# their combinations (7 descents from seeds built from the goal), then this many seeded restarts.
GOAL_RESTARTS = 16
_DISTINCT = 0.05  # rad: two solutions nearer than this in every joint are the same configuration
ANGLE_TOLERANCE = np.deg2rad(0.5)  # rad

_CONVERGED_POSITION = 1e-5
_CONVERGED_ANGLE = 1e-4
_DAMPING = 1e-2
_MAX_STEP = 0.25  # rad per iteration: keeps the linearisation honest far from the target
_ITERATIONS = 150
_MINK_DAMPING = _DAMPING ** 2  # mink adds it to JᵀJ: the same damping as (JJᵀ + λ²I) above
_MINK_SOLVER = "daqp"
# mink's collision limit acts on pairs nearer than this. An iteration moves a point of the arm by up
# to 0.25 rad × its lever arm (~0.9 m): the limit must see an obstacle before the step that would cross it.
_COLLISION_DETECTION = 0.25  # m

# Geom groups for mink's CollisionAvoidanceLimit: ((geoms of A), (geoms of B)) pairs, names or ids.
GeomPairs = Sequence[tuple[Sequence[int | str], Sequence[int | str]]]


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


class _RestartedIk:
    """What both solvers share: the joint ranges, the restarts, the unwrapping and the error.

    A solver gives `data` (its own MjData) and `_descend` (from one seed to the target).
    """

    data: mujoco.MjData

    def __init__(self, model: mujoco.MjModel, site: int, joints: tuple[int, ...], restarts: int, seed: int) -> None:
        self.model = model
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
        self.joint_ids = tuple(int(j) for j in joints)
        self._quat = np.zeros(4)
        self._local = np.zeros(3)

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World pose (position, quaternion x y z w) of the site at arm configuration `q`."""
        self._set(q)
        return self.data.site_xpos[self.site].copy(), so3.from_matrix(self.data.site_xmat[self.site])[0]

    def solve(self, position: np.ndarray, quaternion: np.ndarray, q_start: np.ndarray,
              extra_seeds: tuple[np.ndarray, ...] = (), accept: Callable[[np.ndarray], bool] | None = None
              ) -> IkResult:
        """The configuration reaching the target pose nearest (in joint space) to `q_start`.

        Tries `q_start` first and returns at once if it converges; otherwise tries `extra_seeds`
        and `restarts` seeds drawn around `q_start` and in the joint ranges, and returns the
        converged solution closest to `q_start`, or the one with the smallest residual. With
        `accept` (e.g. "not in collision"), a converged solution it refuses is taken only when
        every converged one is refused.
        """
        target_p, target_wxyz, q_start = self._aim(position, quaternion, q_start)
        first = self._unwrap(self._descend(q_start, target_p, target_wxyz), q_start)
        if first.reached and (accept is None or accept(first.q)):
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
        if accept is not None and reached:
            reached = [r for r in reached if accept(r.q)] or reached
        if reached:
            return min(reached, key=lambda r: float(np.max(np.abs(r.q - q_start))))
        return min(results, key=lambda r: r.position_error + 0.1 * r.angle_error)

    def alternatives(self, position: np.ndarray, quaternion: np.ndarray, goal: np.ndarray, q_start: np.ndarray
                     ) -> list[tuple[str, np.ndarray]]:
        """Other configurations reaching the pose `goal` reaches, each with how it was found, in the order
        a motion planner should try them (the IK's budget for a waypoint's other goals: at most
        7 + `GOAL_RESTARTS` descents of at most 150 iterations each).

        First the arm's other branches, for an arm of 6 hinges (the first three place the wrist, the
        last three turn the tool): from `goal`, the shoulder turned half a turn, the elbow mirrored
        about its straight angle (each with joint 2 turned back toward the wrist), alone and together,
        each descended to the target, then each of those and `goal` with the wrist flipped (joint 4
        and 6 turned half a turn, joint 5 negated) and descended again. Then `GOAL_RESTARTS` seeded
        restarts (drawn as `solve` draws its own, from a generator of their own: the same call gives
        the same list). Only converged solutions distinct from `goal` and from each other (by
        `_DISTINCT` in some joint, unwrapped toward `q_start`).
        """
        target_p, target_wxyz, q_start = self._aim(position, quaternion, q_start)
        found: list[tuple[str, np.ndarray]] = []
        known = [np.asarray(goal, dtype=np.float64)]

        def descend(seed: np.ndarray) -> np.ndarray | None:
            result = self._unwrap(self._descend(np.clip(seed, self.lower, self.upper), target_p, target_wxyz), q_start)
            return result.q if result.reached else None

        def keep(how: str, q_new: np.ndarray | None) -> None:
            if q_new is not None and all(np.max(np.abs(q_new - k)) > _DISTINCT for k in known):
                known.append(q_new)
                found.append((how, q_new))

        if len(self.joint_ids) == 6 and bool(self.hinge.all()):
            arms = [("", known[0])]
            for how in ("shoulder", "elbow", "shoulder and elbow"):
                seed = known[0].copy()
                if "shoulder" in how:
                    seed = self._shoulder_flipped(seed)
                if "elbow" in how:
                    seed = self._elbow_mirrored(seed)
                q_new = descend(seed)
                keep(f"{how} flipped", q_new)
                if q_new is not None:
                    arms.append((how, q_new))
            for how, q_arm in arms:
                seed = q_arm + np.array([0.0, 0.0, 0.0, np.pi, 0.0, np.pi])
                seed[4] = -q_arm[4]
                keep(f"{how + ' and ' if how else ''}wrist flipped", descend(seed))
        rng = np.random.default_rng([self.seed, 1])
        span_lo, span_hi = np.maximum(self.lower, -np.pi), np.minimum(self.upper, np.pi)
        for k in range(GOAL_RESTARTS):
            seed = q_start + rng.uniform(-1.0, 1.0, len(q_start)) if k % 2 == 0 else rng.uniform(span_lo, span_hi)
            keep(f"restart {k + 1}", descend(seed))
        return found

    def _wrist_centre(self) -> np.ndarray:
        """Where the wrist is at the configuration set last: the anchor of the fifth joint."""
        return self.data.xanchor[self.joint_ids[4]].copy()

    def _aimed(self, q: np.ndarray, index: int, point: np.ndarray) -> np.ndarray:
        """`q` with joint `index` turned so that the wrist centre swings toward `point` about its axis."""
        self._set(q)
        anchor, axis = self.data.xanchor[self.joint_ids[index]], self.data.xaxis[self.joint_ids[index]]
        a, b = self._wrist_centre() - anchor, point - anchor
        a, b = a - (a @ axis) * axis, b - (b @ axis) * axis
        out = q.copy()
        out[index] += np.arctan2(axis @ np.cross(a, b), a @ b)
        return out

    def _shoulder_flipped(self, q: np.ndarray) -> np.ndarray:
        """The seed of the other shoulder: joint 1 half a turn round, joint 2 aimed back at the wrist."""
        self._set(q)
        wrist = self._wrist_centre()
        out = q.copy()
        out[0] += np.pi if q[0] + np.pi <= self.upper[0] else -np.pi
        return self._aimed(out, 1, wrist)

    def _elbow_mirrored(self, q: np.ndarray) -> np.ndarray:
        """The seed of the other elbow: joint 3 mirrored about the angle where the arm is straight
        (the wrist farthest from joint 2: |wrist − joint 2|² = c0 + c1 cos q3 + c2 sin q3 for parallel
        joints 2 and 3, fitted from three angles), joint 2 aimed back at the wrist."""
        self._set(q)
        wrist = self._wrist_centre()
        d2 = []
        for angle in (0.0, np.pi / 2, np.pi):
            trial = q.copy()
            trial[2] = angle
            self._set(trial)
            d2.append(float(np.sum((self._wrist_centre() - self.data.xanchor[self.joint_ids[1]]) ** 2)))
        c0 = (d2[0] + d2[2]) / 2
        straight = np.arctan2(d2[1] - c0, d2[0] - c0)
        out = q.copy()
        out[2] = 2 * straight - q[2]
        for turn in (0.0, -2 * np.pi, 2 * np.pi):  # the same angle within the joint's range
            if self.lower[2] <= out[2] + turn <= self.upper[2]:
                out[2] += turn
                break
        return self._aimed(out, 1, wrist)

    def _aim(self, position: np.ndarray, quaternion: np.ndarray, q_start: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The target set for the descents (`_target`) as they take it, position and unit w x y z quaternion,
        and `q_start` clipped into the joint ranges."""
        target_p = np.asarray(position, dtype=np.float64)
        q = np.asarray(quaternion, dtype=np.float64)
        target_wxyz = so3.to_wxyz(q) / np.linalg.norm(q)
        self._target(target_p, target_wxyz)
        return target_p, target_wxyz, np.clip(np.asarray(q_start, dtype=np.float64), self.lower, self.upper)

    def _unwrap(self, result: IkResult, q_ref: np.ndarray) -> IkResult:
        """The same TCP pose with each hinge turned by whole turns to lie nearest `q_ref` (in range)."""
        q = result.q.copy()
        turns = np.round((q_ref - q) / (2 * np.pi)) * self.hinge
        shifted = q + 2 * np.pi * turns
        ok = (shifted >= self.lower) & (shifted <= self.upper)
        q[ok] = shifted[ok]
        return IkResult(q=q, position_error=result.position_error, angle_error=result.angle_error,
                        at_limit=result.at_limit)

    def _target(self, target_p: np.ndarray, target_wxyz: np.ndarray) -> None:
        """Called once per `solve`, before the descents."""

    def _set(self, q: np.ndarray) -> None:
        raise NotImplementedError

    def _descend(self, q: np.ndarray, target_p: np.ndarray, target_wxyz: np.ndarray) -> IkResult:
        raise NotImplementedError

    def _result(self, q: np.ndarray, err_p: np.ndarray, err_r: np.ndarray) -> IkResult:
        tol = 1e-6
        at_limit = tuple(int(i) for i in np.flatnonzero((q <= self.lower + tol) | (q >= self.upper - tol)))
        return IkResult(q=q, position_error=float(np.linalg.norm(err_p)), angle_error=float(np.linalg.norm(err_r)),
                        at_limit=at_limit)

    def _error_here(self, target_p: np.ndarray, target_wxyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position error and rotation-vector error at the configuration set last, both in the world frame."""
        err_p = target_p - self.data.site_xpos[self.site]
        mat = self.data.site_xmat[self.site]
        mujoco.mju_mat2Quat(self._quat, mat)
        mujoco.mju_subQuat(self._local, target_wxyz, self._quat)  # log(current⁻¹ · target), site frame
        return err_p, mat.reshape(3, 3) @ self._local


class ArmIk(_RestartedIk):
    """Damped least squares over the joints `joints` (hinge or slide) of `model` for the pose of site `site`."""

    def __init__(self, model: mujoco.MjModel, site: int, joints: tuple[int, ...], base_qpos: np.ndarray,
                 restarts: int = 8, seed: int = 0) -> None:
        super().__init__(model, site, joints, restarts, seed)
        self.data = mujoco.MjData(model)
        self.data.qpos[:] = base_qpos
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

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
        return self._result(q, err_p, err_r)

    def _error(self, q: np.ndarray, target_p: np.ndarray, target_wxyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._set(q)
        return self._error_here(target_p, target_wxyz)


class MinkArmIk(_RestartedIk):
    """mink over the joints `joints` of `model` for the pose of site `site` (see the module docstring).

    Args:
        model, site, joints, base_qpos, restarts, seed: as `ArmIk`.
        collision_pairs: geom groups kept apart by mink's `CollisionAvoidanceLimit`; none by default
            (the cell declares none yet).
    """

    def __init__(self, model: mujoco.MjModel, site: int, joints: tuple[int, ...], base_qpos: np.ndarray,
                 restarts: int = 8, seed: int = 0, collision_pairs: GeomPairs = ()) -> None:
        import mink  # ~0.3-1 s to import (qpsolvers): only for this solver

        super().__init__(model, site, joints, restarts, seed)
        self._mink = mink
        self.configuration = mink.Configuration(model, np.array(base_qpos, dtype=np.float64))
        self.data = self.configuration.data
        self._task = mink.FrameTask(site, "site", position_cost=1.0, orientation_cost=1.0)
        self._limits = [mink.ConfigurationLimit(model)]
        if collision_pairs:
            self._limits.append(mink.CollisionAvoidanceLimit(model, collision_pairs,
                                                             collision_detection_distance=_COLLISION_DETECTION))
        arm_dofs = set(int(d) for d in self.dofadr)
        others = [d for d in range(model.nv) if d not in arm_dofs]
        self._constraints = [mink.DofFreezingTask(model, others)] if others else []

    def _target(self, target_p: np.ndarray, target_wxyz: np.ndarray) -> None:
        mink = self._mink
        self._task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(target_wxyz), target_p))

    def _set(self, q: np.ndarray) -> None:
        self.data.qpos[self.qadr] = q
        self.configuration.update()

    def _descend(self, q: np.ndarray, target_p: np.ndarray, target_wxyz: np.ndarray) -> IkResult:
        mink = self._mink
        self._set(q)
        err_p, err_r = self._error_here(target_p, target_wxyz)
        for _ in range(_ITERATIONS):
            if np.linalg.norm(err_p) < _CONVERGED_POSITION and np.linalg.norm(err_r) < _CONVERGED_ANGLE:
                break
            try:
                v = mink.solve_ik(self.configuration, [self._task], 1.0, _MINK_SOLVER, damping=_MINK_DAMPING,
                                  limits=self._limits, constraints=self._constraints)
            except mink.NoSolutionFound:
                break  # the limits admit no step from here: report where it got to
            step = np.max(np.abs(v))
            if step > _MAX_STEP:
                v *= _MAX_STEP / step
            self.configuration.integrate_inplace(v, 1.0)
            q = self.data.qpos[self.qadr]
            if np.any((q < self.lower) | (q > self.upper)):  # an unlimited joint past ±2π
                self._set(np.clip(q, self.lower, self.upper))
            err_p, err_r = self._error_here(target_p, target_wxyz)
        return self._result(self.data.qpos[self.qadr].copy(), err_p, err_r)
