"""Collision checking of joint-space motions with MuJoCo's own distance queries, for any MjModel.

What is checked: the *moving* geoms (every geom on a body below one of the given joints, and the
geoms of the bodies carried along, such as a grasped object; of a robot that has collision geoms,
contype or conaffinity set, those only, not its visual meshes) against the *static* ones (every
geom not on the robot and not carried), except the allowed pairs. The robot's links are not
checked against each other (self-collision is not checked here). Names are body names, or the
geom's name for a geom on the world body (a fixture); allowed pairs are given in those names, or
by the geoms' own names (a door's handle), by the caller (the cell, not this module, says what may touch).

Distances are MuJoCo's `mj_geomDistance`: the signed distance between two geoms, negative when
they penetrate (by the penetration depth), whatever their `contype`/`conaffinity`.

Resolution. Along the straight joint-space segment q(s) = q0 + s·(q1 − q0), s in [0, 1], no point
of a moving geom travels farther than L·Δs while s changes by Δs, with L = Σᵢ |Δqᵢ|·Rᵢ: Rᵢ, the
lever arm of hinge i, bounds the distance from its anchor to any point of a moving geom it carries
(the chain of joint anchors down to the geom's centre, plus the geom's bounding radius: the same
in every configuration), and a slide moves a point by its own travel. A check at s measures the
clearance d, the smallest distance from a moving to a static geom (looked for up to `LOOKAHEAD`,
5 cm), and the next check is at s + d/L: no point can reach a static geom in between. A clearance
below `margin` (default 1 mm) is a contact. So no contact between checks is missed; the checks are
at most 5 cm of travel of the fastest point apart in free space, and `margin` near an obstacle.
A contact's depth is the deepest penetration of that pair found stepping on at that resolution
(`margin` of travel) while they stay in contact.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

LOOKAHEAD = 0.05         # m: distances are looked for up to this; the longest step between checks
DEFAULT_MARGIN = 1e-3    # m: a clearance below this counts as a contact
# as plain ints: an array compared with MuJoCo's enum compares element by element in Python (0.4 ms)
_BOX, _PLANE = int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_PLANE)


@dataclass(frozen=True)
class Contact:
    """The first contact along a segment.

    Attributes:
        moving, static: the two bodies' names (a fixture's geom name when it sits on the world body).
        moving_geom, static_geom: the two geoms' names (or `geom<id>` when unnamed).
        depth: the deepest penetration found (m); negative when they came within the margin
            without touching (minus the clearance).
        fraction: where along the segment it was first found (0 at q0, 1 at q1).
    """

    moving: str
    static: str
    moving_geom: str
    static_geom: str
    depth: float
    fraction: float

    def describe(self) -> str:
        """One line: what hit what, how deep, where along the segment."""
        how = (f"{self.depth * 1000:.1f} mm deep" if self.depth >= 0
               else f"within {-self.depth * 1000:.1f} mm")
        return f"{self.moving} hits {self.static} ({how}) at {self.fraction:.0%} of the segment"


@dataclass(frozen=True)
class _Pairs:
    """Geom pairs to check, (moving a[k], static b[k]), with what the broadphase needs of them (which
    does not change with the configuration): the static box's half sizes (0 for another geom), the
    bounding radius to subtract, which static geom is a plane, and which pairs have no bound."""

    a: np.ndarray
    b: np.ndarray
    half: np.ndarray
    radius: np.ndarray
    plane: np.ndarray
    unbounded: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel, pairs: np.ndarray) -> _Pairs:
        a, b = pairs[:, 0].copy(), pairs[:, 1].copy()
        rb = model.geom_rbound
        box = model.geom_type[b] == _BOX
        plane = model.geom_type[b] == _PLANE
        return cls(a, b, np.where(box[:, None], model.geom_size[b], 0.0), rb[a] + np.where(box, 0.0, rb[b]),
                   plane, ((rb[a] == 0) | (rb[b] == 0)) & ~plane)

    def __len__(self) -> int:
        return len(self.a)


class CollisionChecker:
    """Checks the motions of the joints `joints` of `model` (see the module docstring).

    Args:
        model: any compiled model.
        joints: the joints a segment moves (hinge or slide; the arm's, root first).
        margin: a clearance below this is a contact (m).
    """

    def __init__(self, model: mujoco.MjModel, joints: Sequence[int], margin: float = DEFAULT_MARGIN) -> None:
        if not margin > 0:
            raise ValueError(f"the margin must be positive, got {margin}")
        self.model = model
        self.joints = tuple(int(j) for j in joints)
        self.margin = float(margin)
        self.qadr = np.array([model.jnt_qposadr[j] for j in self.joints], dtype=int)
        self.slide = np.array([model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE for j in self.joints])
        self.data = mujoco.MjData(model)
        self.checks = 0     # checks made by the last `first_contact` (what the resolution costs)
        self.total = 0      # checks made since the checker was built (what a motion's budget counts)
        self.travel = 0.0   # and its L: the farthest a moving point can travel along the segment (m)
        joint_bodies = {int(model.jnt_bodyid[j]) for j in self.joints}
        root = min(joint_bodies, key=lambda b: self._depth(b))
        while model.body_parentid[root] != 0:
            root = int(model.body_parentid[root])
        self._robot = {b for b in range(model.nbody) if has_ancestor(model, b, root)}
        self._moving_bodies = {b for b in range(model.nbody) if any(has_ancestor(model, b, jb) for jb in joint_bodies)}
        # Per geom, whether its body moves with the joints and whether it is part of the robot (fixed per model).
        self._robot_geom = np.isin(model.geom_bodyid, sorted(self._robot))
        # A robot that has collision geoms (contype or conaffinity set, as Menagerie's capsules) is checked
        # with those only, not with its visual meshes (contype 0: MuJoCo's dynamics never collide them
        # either, `sim.physics`); a robot with none (the built-in arm) with all of its geoms.
        colliding = self._robot_geom & ((model.geom_contype != 0) | (model.geom_conaffinity != 0))
        checked = colliding if colliding.any() else self._robot_geom
        self._moving_geom = np.isin(model.geom_bodyid, sorted(self._moving_bodies)) & checked
        self._names = [self._name(g) for g in range(model.ngeom)]
        self._both_names = [(self._names[g], self._geom_name(g)) for g in range(model.ngeom)]
        self._pair_cache: dict[tuple[bytes, bytes, frozenset], _Pairs] = {}  # the pairs of one phase

    # --- public ---------------------------------------------------------------------------------

    def first_contact(self, data: mujoco.MjData, q0: np.ndarray, q1: np.ndarray, *,
                      carried: Mapping[str, str] | None = None,
                      allowed: Iterable[tuple[str, str]] = (), depth: bool = True,
                      only: Iterable[tuple[str, str]] | None = None, deepest: float | None = None) -> Contact | None:
        """The first contact on the joint-space segment q0 → q1, or None.

        Args:
            data: the scene as it is (the rest of its state is copied: the door, the objects).
            q0, q1: the configurations of `joints` at the two ends.
            carried: body name → name of the body carrying it (a grasped object and the gripper's
                body): it moves rigidly with its carrier, as it is placed in `data`.
            allowed: pairs of names (as `Contact` gives them) that may touch.
            depth: whether to measure the contact's deepest penetration (stepping on at the margin's
                resolution); without, its depth is the one where it was found (enough for a yes or no).
            only: check only these pairs (names as in `allowed`).
            deepest: with `only`, a contact is a penetration deeper than this (m) instead of a
                clearance below the margin (pairs that may touch, but only so deep).
        """
        q0, q1 = np.asarray(q0, dtype=np.float64), np.asarray(q1, dtype=np.float64)
        moving, static, grips = self._setup(data, carried or {})
        pairs = self._pairs(moving, static, allowed, only)
        self.checks, self.travel = 0, 0.0
        if len(pairs) == 0:
            return None
        threshold = self.margin if deepest is None else -deepest
        speed = self.travel = self._speed(q0, q1, moving, grips)
        s = 0.0
        while True:
            clearance, pair = self._clearance(q0 + s * (q1 - q0), pairs, grips)
            if clearance < threshold:
                return self._contact(q0, q1, s, speed if depth else 0.0, pair, grips, clearance, threshold)
            if s >= 1.0 or speed == 0.0:
                return None
            # no point gets deeper than the threshold by more than the margin before the next check
            s = min(1.0, s + (clearance - threshold + self.margin) / speed)

    def clearance(self, data: mujoco.MjData, q: np.ndarray, *, carried: Mapping[str, str] | None = None,
                  allowed: Iterable[tuple[str, str]] = ()) -> tuple[float, tuple[str, str] | None]:
        """The smallest distance (m, capped at `LOOKAHEAD`) at configuration `q`, and the two names."""
        moving, static, grips = self._setup(data, carried or {})
        pairs = self._pairs(moving, static, allowed)
        if len(pairs) == 0:
            return LOOKAHEAD, None
        d, pair = self._clearance(np.asarray(q, dtype=np.float64), pairs, grips)
        return d, None if pair is None else (self._names[pair[0]], self._names[pair[1]])

    # --- internals ------------------------------------------------------------------------------

    def _setup(self, data: mujoco.MjData, carried: Mapping[str, str]
               ) -> tuple[np.ndarray, np.ndarray, list[tuple[np.ndarray, int, np.ndarray, np.ndarray]]]:
        """The moving and static geoms, and each carried geom's pose in its carrier's frame."""
        m, d = self.model, self.data
        mujoco.mj_copyData(d, m, data)
        mujoco.mj_kinematics(m, d)
        carried_bodies: dict[int, int] = {}
        for body, carrier in carried.items():
            carried_bodies[self._body(body)] = self._body(carrier)
        grips = []
        for body, carrier in carried_bodies.items():
            geoms = np.flatnonzero(m.geom_bodyid == body)
            rot = d.xmat[carrier].reshape(3, 3)
            rel_pos = (d.geom_xpos[geoms] - d.xpos[carrier]) @ rot       # each row: Rᵀ (p − p_carrier)
            rel_mat = np.einsum("ji,gjk->gik", rot, d.geom_xmat[geoms].reshape(-1, 3, 3))
            grips.append((geoms, carrier, rel_pos, rel_mat))
        is_moving = self._moving_geom | np.isin(m.geom_bodyid, sorted(carried_bodies))
        return np.flatnonzero(is_moving), np.flatnonzero(~is_moving & ~self._robot_geom), grips

    def touching(self, data: mujoco.MjData, q: np.ndarray, *, carried: Mapping[str, str] | None = None,
                 allowed: Iterable[tuple[str, str]] = (), deepest: float = np.inf) -> list[tuple[str, str]]:
        """Every pair of names (moving, static) nearer than the margin at configuration `q`, and
        penetrating by no more than `deepest` (m)."""
        moving, static, grips = self._setup(data, carried or {})
        pairs = self._pairs(moving, static, allowed)
        self._set(np.asarray(q, dtype=np.float64), grips)
        fromto = np.zeros(6)
        out = []
        for a, b in zip(pairs.a, pairs.b):
            name = (self._names[a], self._names[b])
            if name not in out and -deepest <= mujoco.mj_geomDistance(self.model, self.data, int(a), int(b),
                                                                      self.margin, fromto) < self.margin:
                out.append(name)
        return out

    def _pairs(self, moving: np.ndarray, static: np.ndarray, allowed: Iterable[tuple[str, str]],
               only: Iterable[tuple[str, str]] | None = None) -> _Pairs:
        # a pair is allowed by its bodies' names (as `Contact` gives them) or by its geoms' own names
        ok = frozenset(frozenset(p) for p in allowed)
        chosen = None if only is None else frozenset(frozenset(p) for p in only)
        key = (moving.tobytes(), static.tobytes(), ok, chosen)
        if key not in self._pair_cache:
            names = self._both_names
            pairs = [(a, b) for a in moving for b in static
                     if not any(frozenset((x, y)) in ok for x in names[a] for y in names[b])
                     and (chosen is None or any(frozenset((x, y)) in chosen for x in names[a] for y in names[b]))]
            self._pair_cache[key] = _Pairs.of(self.model, np.array(pairs, dtype=int).reshape(-1, 2))
        return self._pair_cache[key]

    def _set(self, q: np.ndarray, grips: list[tuple[np.ndarray, int, np.ndarray, np.ndarray]]) -> None:
        d = self.data
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, d)
        for geoms, carrier, rel_pos, rel_mat in grips:
            rot = d.xmat[carrier].reshape(3, 3)
            d.geom_xpos[geoms] = d.xpos[carrier] + rel_pos @ rot.T
            d.geom_xmat[geoms] = np.einsum("ij,gjk->gik", rot, rel_mat).reshape(-1, 9)
        self.checks += 1
        self.total += 1

    def _clearance(self, q: np.ndarray, pairs: _Pairs, grips) -> tuple[float, tuple[int, int] | None]:
        """The smallest distance over `pairs` at `q` (up to LOOKAHEAD) and the pair at it."""
        self._set(q, grips)
        m, d = self.model, self.data
        a, b, half, radius, plane, unbounded = (pairs.a, pairs.b, pairs.half, pairs.radius, pairs.plane,
                                                pairs.unbounded)
        # Broadphase: a lower bound of each pair's distance: from the moving geom's bounding sphere to
        # the static geom's box (a box geom's own, else its bounding sphere's), or to a plane.
        offset = np.einsum("nji,nj->ni", d.geom_xmat[b].reshape(-1, 3, 3), d.geom_xpos[a] - d.geom_xpos[b])
        bound = np.linalg.norm(np.maximum(np.abs(offset) - half, 0.0), axis=1) - radius
        if plane.any():
            bound[plane] = offset[plane, 2] - m.geom_rbound[a[plane]]
        bound[unbounded] = -np.inf  # always measured
        best, best_pair = LOOKAHEAD, None
        fromto = np.zeros(6)
        near = np.flatnonzero(bound < LOOKAHEAD)
        for k in near[np.argsort(bound[near], kind="stable")]:
            if bound[k] >= best:  # sorted: no pair left can be nearer
                break
            dist = mujoco.mj_geomDistance(m, d, int(a[k]), int(b[k]), best, fromto)
            if dist < best:
                best, best_pair = float(dist), (int(a[k]), int(b[k]))
        return best, best_pair

    def _contact(self, q0: np.ndarray, q1: np.ndarray, s: float, speed: float, pair: tuple[int, int] | None,
                 grips, found: float, threshold: float) -> Contact:
        """The contact of `pair` first found at s (at distance `found`), with its deepest penetration
        while they stay in contact (speed 0: not looked for)."""
        assert pair is not None
        one = _Pairs.of(self.model, np.array([pair], dtype=int))
        first, deepest, t = s, found, s
        step = self.margin / speed if speed > 0 else 1.0
        while speed > 0:
            dist, _ = self._clearance(q0 + t * (q1 - q0), one, grips)
            if dist >= threshold:
                break
            deepest = min(deepest, dist)
            if t >= 1.0:
                break
            t = min(1.0, t + step)
        a, b = pair
        return Contact(moving=self._names[a], static=self._names[b], moving_geom=self._geom_name(a),
                       static_geom=self._geom_name(b), depth=-float(deepest), fraction=float(first))

    def _speed(self, q0: np.ndarray, q1: np.ndarray, moving: np.ndarray, grips) -> float:
        """L: the farthest any moving point travels per unit of s (see the module docstring)."""
        m, d = self.model, self.data
        self._set(q0, grips)
        carrier_of = {int(g): carrier for geoms, carrier, _, _ in grips for g in geoms}
        anchors = d.xanchor[list(self.joints)]
        levers = np.zeros(len(self.joints))
        for g in moving:
            body = carrier_of.get(int(g), int(m.geom_bodyid[g]))
            upstream = [i for i, j in enumerate(self.joints) if has_ancestor(m, body, int(m.jnt_bodyid[j]))]
            reach = np.linalg.norm(d.geom_xpos[g] - anchors[upstream[-1]]) + m.geom_rbound[g] if upstream else 0.0
            for k in range(len(upstream) - 1, -1, -1):
                i = upstream[k]
                levers[i] = max(levers[i], reach)
                if k > 0:
                    prev = upstream[k - 1]
                    reach += np.linalg.norm(anchors[i] - anchors[prev])
                    for slide in (i, prev):  # a slide between the two anchors changes their distance
                        if self.slide[slide]:
                            lo, hi = m.jnt_range[self.joints[slide]]
                            reach += hi - lo
        per_joint = np.where(self.slide, 1.0, levers)
        return float(np.abs(q1 - q0) @ per_joint)

    def _depth(self, body: int) -> int:
        n = 0
        while body != 0:
            body = int(self.model.body_parentid[body])
            n += 1
        return n

    def _body(self, name: str) -> int:
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body < 0:
            raise ValueError(f"no body named {name!r}")
        return body

    def _geom_name(self, g: int) -> str:
        return self.model.geom(g).name or f"geom{g}"

    def _name(self, g: int) -> str:
        body = int(self.model.geom_bodyid[g])
        if body == 0:
            return self._geom_name(g)
        return self.model.body(body).name or f"body{body}"


def has_ancestor(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    """Whether `ancestor` (not the world) is `body` or one of its parents."""
    while body != 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return False
