"""`replay --physics`: the cell under MuJoCo's dynamics instead of kinematics.

The physics model is built from the same cell description as the kinematic one (`build_model` with
`sim.dynamics.add_dynamics`, where the contact and material parameters named below are), so any cell
works: every geom collides (the arm with the cell, the cell with itself; the arm's own links do not,
the motion planner keeps them apart), each object is a free body
(aluminium, 2700 kg/m³), each articulation a body on its damped slide or hinge joint. Nothing is
welded or coupled kinematically:

- the arm's joints are driven by position actuators that track the joint path the kinematic motion
  planner gives for each segment (`sim.motion`: the same IK, the same collision-checked paths, the
  same cosine speed profile and timing), the reference taken at every 2 ms step with its velocity
  fed forward, and the arm's weight cancelled by `gravcomp`; each joint's gains put it at
  `BANDWIDTH_HZ`, critically damped, from the joint-space inertia at the scan pose; a segment ends
  when the arm has settled;
- the fingers are position actuators whose force is limited to `FINGER_FORCE`, coupled softly to
  each other: closing, they stop on what is between them, and the part is carried by friction
  (`FINGER_FRICTION`, condim 4, stiff contacts that take the finger's parameters);
- opened, they let go, and the part falls and settles by contact;
- a door moves on its joint only because the fingers around its handle pull it. While the gripper
  holds a handle the TCP moves along straight lines (`_move_linearly`: the planner's segment bent
  onto the line), as a robot's linear move: the straight joint-space segment bows the TCP 56 mm off
  the door's rail, which pulls the fingers off the handle;
- between skills the arm goes back to the scan pose's joint configuration of the start (a taught
  home), not to the IK solution nearest where it is: the wrist then does not wind up over a run
  (it did: a close_door grasped with joint 6 at 6.23 rad, its limit 2π, and could not slide the door);
- a capture frame (the machine's jaws) is a clamp: its boxes near the frame have compliant contacts
  (`HOLDER_SOLREF`), so that a part carried a few millimetres off in the grasp is pressed into jaws
  exactly its width (rigid, it lands on a jaw's top).

MuJoCo's settings are the ones its model gallery (mujoco_menagerie) uses for grasping: a 2 ms step,
the `implicitfast` integrator, elliptic friction cones with `impratio` 10 (the Kinova Gen3 with the
Robotiq 2F-85), joint armature 0.1 and stiff, damped position gains (the Franka Panda's kp 2000 to
4500 with kv a tenth: here ω² and 2ω times each joint's inertia).

A step fails, as in the kinematic mode (`ReplayError`), when physics does what a real cell would:
the fingers close on an object or handle without both touching it, the part slips in the grasp by
more than `SLIP_POSITION` or `SLIP_ANGLE` relative to the TCP during a move, a held door lags the
gripper by more than `DOOR_LAG`, or a straight line along a door's joint is out of the arm's reach.
After each skill the scene is observed from the physics state through the same frames and camera
noise as the kinematic mode. On one thread MuJoCo is deterministic: the same cell, plan and seed
give the same result, bit for bit.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np

from symbolctl.errors import ReplayError
from symbolctl.formats.cell import Cell
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.geometry import so3
from symbolctl.geometry.pose import Pose
from symbolctl.sim.collision import has_ancestor
from symbolctl.sim.dynamics import TIMESTEP, add_dynamics
from symbolctl.sim.model import CellModel, build_model
from symbolctl.sim.motion import collision_error
from symbolctl.sim.simulator import GRIPPER_S, JOINT_SPEED, MIN_MOVE_S, OUT_OF_SIGHT, TICK_NS, Simulator

SUBSTEPS = round(TICK_NS * 1e-9 / TIMESTEP)
BANDWIDTH_HZ = 20.0         # each arm joint's closed-loop natural frequency (critically damped)
FINGER_KP = 3000.0          # N/m: a finger's position gain (saturates FINGER_FORCE 7 mm past contact)
FINGER_FORCE = 20.0         # N: a finger's force limit, the grip
SETTLE_S = 1.0              # s: the longest an arm waits at a segment's end to come to rest
DROP_S = 2.0                # s: the longest a released part is given to come to rest
SETTLED_Q = 2e-4            # rad (or m): the arm has arrived when within this of the segment's end ...
SETTLED_QDOT = 1e-2         # rad/s: ... and slower than this
SETTLED_SPEED = 5e-3        # m/s: an object at rest moves slower than this (its points within 0.1 m)
SLIP_POSITION = 0.01        # m: a held part farther than this from where it was grasped, relative to the TCP, slipped
SLIP_ANGLE = np.deg2rad(10.0)
DOOR_LAG = 0.02             # m (or rad): a held articulation farther than this from where the gripper took it
LINEAR_STEP = 0.01          # m: a linear move's IK points are this far apart ...
LINEAR_TURN = np.deg2rad(2.0)  # ... and turn the tool this much at most
LINEAR_JUMP = 0.2           # rad: a joint moving farther between two of them is a jump between configurations


class PhysicsSimulator(Simulator):
    """The cell under MuJoCo's dynamics (see the module docstring). Build it with `PhysicsSimulator.from_cell`."""

    def __init__(self, cell: Cell, cm: CellModel, seed: int = 0, noise: bool = True) -> None:
        m = cm.model
        self._arm_act = np.array([_actuator_of(m, j) for j in cm.arm_joints], dtype=int)
        self._finger_act = np.array([_actuator_of(m, j) for j in cm.finger_joints], dtype=int)
        self.finger_bodies = tuple(int(m.jnt_bodyid[j]) for j in cm.finger_joints)
        self._object_adr = {o.name: int(m.jnt_qposadr[m.joint(o.name).id]) for o in cell.objects}
        self._object_dof = {o.name: int(m.jnt_dofadr[m.joint(o.name).id]) for o in cell.objects}
        self._art_adr = {a.name: int(m.jnt_qposadr[m.joint(a.name).id]) for a in cell.articulations}
        self._q_ref: np.ndarray | None = None
        # the path being followed: its knots, its pieces' lengths, its start and duration (ns)
        self._segment: tuple[np.ndarray, np.ndarray, int, int] | None = None
        self._v_ref = np.zeros(len(cm.arm_joints))
        self._finger_ref = np.array([m.jnt_range[j, 1] for j in cm.finger_joints])
        self.tracking_error = 0.0  # m: the largest TCP distance from the reference path so far
        super().__init__(cell, cm, seed=seed, noise=noise)
        if self.collisions is not None:
            # a carried part may meet its support or holder as deep as it may have slipped in the grasp:
            # the contact pushes it back in the fingers (and a slip beyond fails the step)
            self.collisions.seated = SLIP_POSITION
        self._set_gains()
        self._q_ref = self.q.copy()
        self._update()
        self._settle_objects()

    @classmethod
    def from_cell(cls, cell_yaml: str | os.PathLike[str], robot: str | os.PathLike[str] | None = None,
                  tcp_site: str | None = None, seed: int = 0, noise: bool = True) -> PhysicsSimulator:
        """The cell of `cell_yaml` around the arm `robot`, under MuJoCo's dynamics (as `Simulator.from_cell`)."""
        cell = load_cell(cell_yaml)
        return cls(cell, build_model(cell, robot, tcp_site, dynamics=add_dynamics), seed=seed, noise=noise)

    def _set_gains(self) -> None:
        """Each arm joint at `BANDWIDTH_HZ`, critically damped, from its inertia at the scan pose; the
        fingers stiff and force-limited."""
        m, d = self.model, self.data
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        omega = 2 * math.pi * BANDWIDTH_HZ
        for act, joint in zip(self._arm_act, self.cm.arm_joints):
            inertia = full[m.jnt_dofadr[joint], m.jnt_dofadr[joint]]
            _set_position_gains(m, act, inertia * omega ** 2, 2 * inertia * omega)
        for act, joint in zip(self._finger_act, self.cm.finger_joints):
            inertia = full[m.jnt_dofadr[joint], m.jnt_dofadr[joint]]
            _set_position_gains(m, act, FINGER_KP, 2 * math.sqrt(FINGER_KP * inertia))
            m.actuator_forcelimited[act] = 1
            m.actuator_forcerange[act] = [-FINGER_FORCE, FINGER_FORCE]

    # --- motion ---------------------------------------------------------------------------------

    def move_to_scan_pose(self) -> None:
        """As the kinematic mode (to the scan pose's joint configuration from the start, by the
        collision-checked path), then let the objects come to rest."""
        super().move_to_scan_pose()
        self._check_hold("scan pose")
        self._settle_objects()

    def gripper(self, action: str) -> None:
        """Close or open the fingers under their force limit; closing near an object or a handle holds
        it when both fingers touch it (by friction: nothing is welded).

        Raises:
            ReplayError: the fingers closed on nothing though an object or handle was between them.
        """
        lo, hi = self._finger_range[:, 0], self._finger_range[:, 1]
        if action == "close":
            target = self.grasp_target(self.tcp().position) if self.held is None else None
            self._move_fingers(lo)
            if target is not None:
                body = self.model.body(target).id
                touching = [self.touches(f, body) for f in self.finger_bodies]
                if not all(touching):
                    raise ReplayError(f"grasp: the fingers closed without holding {target} (touched by "
                                      f"{sum(touching)} of {len(touching)} fingers)")
                self.world.hold(target, self.tcp())
            self.event("grasp")
        elif action == "open":
            self.event("release")
            released = self.world.release()
            self._move_fingers(hi)
            if released in self.boxes:
                self._settle_objects(DROP_S)
            if self.collisions is not None:
                self.collisions.released = released
        else:
            raise ReplayError(f"unknown gripper action {action!r} (expected 'open' or 'close')")

    def move_to(self, pose: Pose, label: str, then: str | None = None, goal: np.ndarray | None = None) -> None:
        if self.held in self.joints:
            self._move_linearly(pose, label)
        else:
            super().move_to(pose, label, then, goal)
        self._check_hold(label)

    def _move_linearly(self, pose: Pose, label: str) -> None:
        """Move the TCP along the straight line to `pose` (a robot's linear move): a held handle can only go
        along its joint, and the straight joint-space segment bows the TCP off the line (56 mm at the middle
        of the door's slide). The segment the kinematic mode would take, from here to the IK solution of
        `pose`, bent onto the line: every `LINEAR_STEP` the IK solution of the line's point nearest that
        segment's point, collision-checked like any segment, all followed as one path on the cosine profile.

        Raises:
            ReplayError: the pose, or a point of the line, is unreachable, or the arm would have to jump
                between configurations (the arm stays where it is).
            CollisionError: a piece of the line hits something.
        """
        p0, r0 = self.tcp()
        p1, r1 = pose
        end = self.ik.solve(p1, r1, self.q, extra_seeds=(self.cm.home[self._qadr],))
        if not end.reached:
            raise ReplayError(f"{label}: unreachable: {end.position_error * 1000:.1f} mm and "
                              f"{np.rad2deg(end.angle_error):.2f} deg from the target")
        q0, q1 = self.q.copy(), end.q
        turn = float(so3.angle_between(r0, r1)[0])
        n = max(1, math.ceil(max(float(np.linalg.norm(p1 - p0)) / LINEAR_STEP, turn / LINEAR_TURN)))
        knots = [q0]
        for k in range(1, n + 1):
            s = k / n
            result = self.ik.solve(p0 + s * (p1 - p0), so3.slerp(r0, r1, s), q0 + s * (q1 - q0),
                                   extra_seeds=(knots[-1],))
            jump = float(np.max(np.abs(result.q - knots[-1])))
            if not result.reached or jump > LINEAR_JUMP:
                why = (f"{result.position_error * 1000:.1f} mm from it" if not result.reached
                       else f"the arm would jump {jump:.2f} rad")
                raise ReplayError(f"{label}: no straight line to the target at {s:.0%} of it: {why}")
            if self.collisions is not None:
                contact = self.collisions.first_contact(knots[-1], result.q)
                if contact is not None:
                    raise collision_error(label, contact)
            knots.append(result.q)
        self._follow_path(np.array(knots))

    def _check_hold(self, label: str) -> None:
        """Fail the step when what the gripper holds did not follow it."""
        grip = self.world.grip
        if self.held in self.boxes and grip is not None:
            now = self.boxes[self.held].relative_to(self.tcp())
            moved = float(np.linalg.norm(now.position - grip.position))
            turned = float(so3.angle_between(grip.orientation, now.orientation)[0])
            if moved > SLIP_POSITION or turned > SLIP_ANGLE:
                name = self.world.release()
                raise ReplayError(f"{label}: {name} slipped in the grasp (moved {moved * 1000:.0f} mm and turned "
                                  f"{np.rad2deg(turned):.0f} deg relative to the TCP)")
        elif self.held in self.joints:
            art = self.cell.articulation(self.held)
            pulled = self.world.pulled_to(self.tcp())
            span = art.limits[1] - art.limits[0]
            if abs(pulled - self.joints[self.held]) * span > DOOR_LAG:
                state = art.state_name(pulled)
                unit, scale = ("m", 1.0) if art.joint == "slide" else ("deg", float(np.rad2deg(1.0)))
                name = self.held
                raise ReplayError(f"{label}: {name} did not follow the gripper"
                                  + (f" to {state}" if state else "")
                                  + f": {(art.limits[0] + self.joints[name] * span) * scale:.3f} {unit}, the "
                                  f"gripper took it to {(art.limits[0] + pulled * span) * scale:.3f} {unit}")

    def _follow(self, q0: np.ndarray, *points: np.ndarray) -> None:
        """Track the joint-space path q0 → points… piece by piece, each on the kinematic mode's cosine
        profile (its reference taken at every physics step) and settled at its end (at most `SETTLE_S`):
        through a path's corners on one profile the TCP strayed up to 10.4 mm from the checked path,
        piece by piece 3 mm (`bench/bench_physics.py`)."""
        for a, b in zip((q0, *points), points):
            self._follow_path(np.array([a, b]))

    def _follow_path(self, knots: np.ndarray) -> None:
        """Track the joint-space polyline through `knots` on one cosine profile over its length (each
        piece's fastest joint's travel), timed as the kinematic mode times it, then settle at its end."""
        lengths = np.max(np.abs(np.diff(knots, axis=0)), axis=1)
        seconds = max(MIN_MOVE_S, float(lengths.sum()) / JOINT_SPEED)
        steps = max(1, math.ceil(seconds * 1e9 / TICK_NS))
        self._segment = (knots, lengths, self.t_ns, steps * TICK_NS)
        for _ in range(steps):
            self._tick()
            self._measure_tracking()
        self._segment = None
        q1 = knots[-1]
        self._q_ref, self._v_ref = q1.copy(), np.zeros_like(q1)
        qvel = self._arm_qvel()
        for _ in range(round(SETTLE_S * 1e9 / TICK_NS)):
            if np.max(np.abs(self.q - q1)) < SETTLED_Q and np.max(np.abs(self.data.qvel[qvel])) < SETTLED_QDOT:
                break
            self._tick()

    def _reference(self, t_ns: int) -> None:
        """The arm's reference position and velocity at time `t_ns` of the path being followed."""
        if self._segment is None:
            return
        knots, lengths, start, duration = self._segment
        total = float(lengths.sum())
        phase = math.pi * min(1.0, (t_ns - start) / duration)
        along = (0.5 - 0.5 * math.cos(phase)) * total
        ends = np.cumsum(lengths)
        i = min(int(np.searchsorted(ends, along)), len(lengths) - 1)
        dq = knots[i + 1] - knots[i]
        if lengths[i] == 0:
            self._q_ref, self._v_ref = knots[i + 1].copy(), np.zeros_like(dq)
            return
        self._q_ref = knots[i] + (along - (ends[i] - lengths[i])) / lengths[i] * dq
        self._v_ref = (math.pi / (2 * duration * 1e-9)) * math.sin(phase) * total * dq / lengths[i]

    def _move_fingers(self, target: np.ndarray) -> None:
        """Ramp the fingers' set point to `target` over `GRIPPER_S`, then as long again to squeeze or open."""
        f0 = self._finger_ref.copy()
        steps = max(1, math.ceil(GRIPPER_S * 1e9 / TICK_NS))
        for k in range(1, 2 * steps + 1):
            self._finger_ref = f0 + (min(k, steps) / steps) * (target - f0)
            self._tick()

    def _settle_objects(self, seconds: float = SETTLE_S) -> None:
        """Run the clock until every object is at rest (at most `seconds`)."""
        for _ in range(round(seconds * 1e9 / TICK_NS)):
            if all(self.object_speed(name) < SETTLED_SPEED for name in self.boxes if name not in self.absent):
                return
            self._tick()

    # --- the physics state ----------------------------------------------------------------------

    def _update(self) -> None:
        """Write the state set from outside (a placement, a door's state, the arm) into the physics, at rest."""
        m, d = self.model, self.data
        d.qpos[self._qadr] = self.q
        d.qpos[self._finger_qadr] = self.fingers
        for name, pose in self.boxes.items():
            adr = self._object_adr[name]
            d.qpos[adr:adr + 3] = pose.position if name not in self.absent else OUT_OF_SIGHT
            d.qpos[adr + 3:adr + 7] = so3.to_wxyz(pose.orientation)
        for name, s in self.joints.items():
            art = self.cell.articulation(name)
            d.qpos[self._art_adr[name]] = s * (art.limits[1] - art.limits[0])
        d.qvel[:] = 0.0
        if self._q_ref is not None:
            self._q_ref, self._v_ref = self.q.copy(), np.zeros_like(self.q)
            self._set_controls()
        mujoco.mj_forward(m, d)

    def _tick(self) -> None:
        self.t_ns += TICK_NS
        for name in self.absent:
            adr, dof = self._object_adr[name], self._object_dof[name]
            self.data.qpos[adr:adr + 3] = OUT_OF_SIGHT
            self.data.qvel[dof:dof + 6] = 0.0
        for k in range(1, SUBSTEPS + 1):
            self._reference(self.t_ns - TICK_NS + k * TICK_NS // SUBSTEPS)  # where the arm should be after this step
            self._set_controls()
            mujoco.mj_step(self.model, self.data)
        mujoco.mj_kinematics(self.model, self.data)
        self._read_state()
        self.sample()

    def _set_controls(self) -> None:
        d, m = self.data, self.model
        if self._q_ref is not None:
            kp, kv = m.actuator_gainprm[self._arm_act, 0], -m.actuator_biasprm[self._arm_act, 2]
            d.ctrl[self._arm_act] = self._q_ref + kv / kp * self._v_ref  # the reference velocity fed forward
        d.ctrl[self._finger_act] = self._finger_ref

    def _read_state(self) -> None:
        d = self.data
        self.q = d.qpos[self._qadr].copy()
        self.fingers = d.qpos[self._finger_qadr].copy()
        for name in self.boxes:
            if name not in self.absent:
                body = self.model.body(name).id
                self.boxes[name] = Pose(d.xpos[body].copy(), so3.from_wxyz(d.xquat[body]))
        for name in self.joints:
            art = self.cell.articulation(name)
            self.joints[name] = float(np.clip(d.qpos[self._art_adr[name]] / (art.limits[1] - art.limits[0]), 0, 1))

    def _measure_tracking(self) -> None:
        reference = self.ik.fk(self._q_ref)[0]
        self.tracking_error = max(self.tracking_error, float(np.linalg.norm(self.tcp().position - reference)))

    def _arm_qvel(self) -> np.ndarray:
        return np.array([self.model.jnt_dofadr[j] for j in self.cm.arm_joints], dtype=int)

    def object_speed(self, name: str) -> float:
        """The fastest speed of the object's points within 0.1 m of its centre (m/s)."""
        dof = self._object_dof[name]
        v = self.data.qvel[dof:dof + 6]
        return float(np.linalg.norm(v[:3]) + 0.1 * np.linalg.norm(v[3:]))

    def touches(self, body_a: int, body_b: int) -> bool:
        """Whether a geom of `body_a` (or below it) is in contact with a geom of `body_b`."""
        m, d = self.model, self.data
        for g1, g2 in zip(d.contact.geom1[:d.ncon], d.contact.geom2[:d.ncon]):
            ba, bb = int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2])
            if (has_ancestor(m, ba, body_a) and bb == body_b) or (has_ancestor(m, bb, body_a) and ba == body_b):
                return True
        return False


def _actuator_of(model: mujoco.MjModel, joint: int) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{model.joint(joint).name}_position")


def _set_position_gains(model: mujoco.MjModel, actuator: int, kp: float, kv: float) -> None:
    model.actuator_gainprm[actuator, 0] = kp
    model.actuator_biasprm[actuator, 1] = -kp
    model.actuator_biasprm[actuator, 2] = -kv
