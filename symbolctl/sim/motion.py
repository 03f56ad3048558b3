"""Collision-checked motion of a cell's arm: what may touch in each phase, and the first contact of a segment.

Every joint-space segment the simulator moves the arm along is checked with the cell's
`CollisionChecker` (`symbolctl.sim.collision`: MuJoCo's own distances, every point of the arm
checked at a resolution that misses no contact): the arm's links, the gripper and a carried object
against the fixtures, the articulations and the other objects, closer than the cell's margin
(`collision: margin:`, default 1 mm) being a contact.

Allowed contacts follow the cell's objects and handles, not names in code:
- grasp: on the segment that ends where the gripper closes, the gripper (the TCP's body and the
  bodies below it: the fingers) against the object or handle within the grasp radius of its end;
- release: on the segment that starts where the gripper opened, the gripper against what it let go;
- carry: a held object, and what rests on it, moves with the gripper (never checked against it); it may touch what it
  touches, at most `SEATED` (2 mm: the camera's error) deep, at either end of the segment: lifted
  off its support at the grasp, put down on a support or into a holder (the jaws) at the release;
  and along the whole segment it goes no deeper into that than `SEATED` (pressed into a block it
  was put down on, it collides);
- handle: while the gripper holds an articulation's handle, the gripper against that part (it moves
  along its joint with the gripper: it is checked where it is at the segment's start, against the
  rest of the arm);
- and the pairs the cell lists (`collision: allowed: [[a, b], …]`, body or geom names).

The goal of a move is a TCP pose, not one configuration (`CellCollisions.reach`): when no path
leads to the IK's answer, the pose's other configurations are tried (the arm's other branches,
then seeded restarts: `ArmIk.alternatives`), the first one reachable winning; the next move starts
from it. The search is bounded by counted collision checks (`FIRST_GOAL_BUDGET` for the IK's
answer, `GOAL_BUDGET` for each other, `CHECK_BUDGET` a waypoint), so that a step that cannot be
done fails within seconds, the same way on any machine, and its error says what was tried.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from symbolctl.errors import CollisionError
from symbolctl.geometry import so3
from symbolctl.sim.collision import CollisionChecker, Contact, has_ancestor

if TYPE_CHECKING:
    from symbolctl.sim.simulator import Simulator

GRASP = "grasp"      # the segment ends where the gripper closes
RELEASE = "release"  # the segment ends where the gripper opens
_Z = np.array([0.0, 0.0, 1.0])
SEATED = 2e-3        # m: how deep a carried object may sit in what it is lifted off or put down on
# the ways from one waypoint to the next, tried in this order (`CellCollisions.path`)
PATHS = ("straight", "retracted", "raised", "backed", "backed_retracted", "turned", "scan", "sampled")
RAISE = 0.10         # m: how far above the higher end the raised path passes
RETRACT = 0.30       # m: the retracted path's TCP distance from the arm's base axis (world z through the origin)
BACK_OFF = 0.08      # m: how far the backed paths leave and reach their ends along the tool's z axis
SAMPLES = 300        # RRT-Connect's samples before it gives up
STEP = 0.4           # rad: RRT-Connect's longest edge (each edge checked like any segment)
SHORTCUTS = 60       # tries at joining two points of the sampled path directly
# The collision checks (configurations checked, `CollisionChecker.total`) a waypoint may spend finding a path:
# FIRST_GOAL_BUDGET on the IK's answer (the costliest move of bench_motion's 9 replays and 20 demonstrations on
# the built-in arm took 3,963; the UR5e with its 2F-85 needs RRT-Connect's 61,647 to change branch inside the
# machine), GOAL_BUDGET on each other goal configuration, CHECK_BUDGET on all of them together. Counted, not
# timed, so that a run is the same on any machine; at 0.1 to 0.2 ms a check here (quiet), a waypoint that cannot be
# reached fails within about 10 s.
FIRST_GOAL_BUDGET = 64_000
GOAL_BUDGET = 8_000
CHECK_BUDGET = 72_000


class _Spent(Exception):
    """A goal's `GOAL_BUDGET` is spent (`waypoint`: the waypoint's `CHECK_BUDGET` too)."""

    def __init__(self, waypoint: bool) -> None:
        super().__init__()
        self.waypoint = waypoint


@dataclass(frozen=True)
class Tried:
    """A goal configuration a waypoint tried and why it was not taken."""

    how: str          # "the first" (the IK's answer), a branch ("wrist flipped"), or "restart K"
    q: tuple[float, ...]
    outcome: str      # "in collision at the goal: …" or "no path: …" (the straight segment's contact)

    def describe(self) -> str:
        return f"{self.how}: {self.outcome}"


def collision_error(label: str, contact: Contact, tried: list[Tried] | None = None) -> CollisionError:
    """The failed step's error: one line (the segment, the two bodies, the depth, then how many goal
    configurations were tried and why they were not taken: short, an error line is cut at 300
    characters), and the same as data, each configuration tried with how it was found and why not."""
    text = f"{label}: collision: {contact.describe()}"
    if tried:
        why = {"in collision": sum(t.outcome.startswith("in collision") for t in tried),
               "no path": sum(t.outcome.startswith("no path:") for t in tried),
               "over the budget": sum(t.outcome.startswith("no path within") for t in tried)}
        text += f"; {len(tried)} goal configurations tried: " + ", ".join(f"{n} {k}" for k, n in why.items() if n)
    return CollisionError(text, {
        "segment": label, "moving": contact.moving, "static": contact.static, "moving_geom": contact.moving_geom,
        "static_geom": contact.static_geom, "depth_mm": round(contact.depth * 1000, 3),
        "fraction": round(contact.fraction, 4),
        "tried": [{"how": t.how, "q": [round(v, 4) for v in t.q], "outcome": t.outcome} for t in tried or []]})


@dataclass(frozen=True)
class Phase:
    """What a segment may touch (names as the checker gives them) and what it carries."""

    carried: dict[str, str]
    allowed: tuple[tuple[str, str], ...]
    seated: tuple[tuple[str, str], ...] = ()  # of `allowed`: the held object's, at most `SEATED` deep


class CellCollisions:
    """The collision checks of a simulator's arm in its cell (see the module docstring)."""

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        model = sim.model
        self.checker = CollisionChecker(model, sim.cm.arm_joints, margin=sim.cell.collision.margin)
        tcp_body = int(model.site_bodyid[sim.cm.tcp_site])
        self.tcp_body = model.body(tcp_body).name
        below = [b for b in range(model.nbody) if has_ancestor(model, b, tcp_body)]
        self.gripper = tuple(model.body(b).name for b in below)
        self.extra = tuple(sim.cell.collision.allowed)
        self.released: str | None = None  # what the gripper opened around at the end of the last segment
        self.found = dict.fromkeys(PATHS, 0)  # the paths taken around a collision, by kind
        self.seated = SEATED               # how deep a carried object may sit at a segment's ends (m)
        self.other_goals: dict[str, int] = {}  # the goal configurations other than the IK's first taken, by how
        self.at_goal: str | None = None    # what the goal of the last `path` that failed touches itself, if anything
        self.first_goal_budget = FIRST_GOAL_BUDGET  # collision checks for the IK's answer (`reach`)
        self.goal_budget = GOAL_BUDGET     # for each other goal configuration
        self.budget = CHECK_BUDGET         # and per waypoint
        self._limits: tuple[int, int] | None = None  # the checker's totals at which they are spent

    def phase(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> Phase:
        """The allowed pairs of the segment q0 → q1, which ends with the gripper action `then`."""
        sim = self.sim
        allowed = list(self.extra)
        carried: dict[str, str] = {}
        seated: list[tuple[str, str]] = []
        if sim.held in sim.boxes:
            # what rests on the held object goes with it (`Simulator`): carried too, not an obstacle
            carried = {name: self.tcp_body for name in (sim.held, *(rider for rider, _ in sim.world.riders))}
            touching = [pair for q in (q0, q1) for pair in self.checker.touching(sim.data, q, carried=carried,
                                                                               deepest=self.seated)]
            seated = [(a, b) for a, b in touching if a == sim.held]
            allowed += seated
        elif sim.held is not None:
            allowed += [(g, sim.held) for g in self.gripper]
        if then == GRASP and sim.held is None:
            target = sim.grasp_target(sim.ik.fk(q1)[0])
            if target is not None:
                allowed += [(g, target if target in sim.boxes else f"{target}_handle") for g in self.gripper]
        if self.released is not None:
            allowed += [(g, self.released) for g in self.gripper]
        return Phase(carried, tuple(allowed), tuple(seated))

    def reach(self, q0: np.ndarray, goal: np.ndarray, pose: tuple[np.ndarray, np.ndarray], then: str | None = None
              ) -> tuple[list[np.ndarray], Contact | None, list[Tried]]:
        """A collision-free path from q0 to a configuration at the TCP pose `pose`: `goal` first (the IK's
        answer: when a path leads there, the one `path` finds), then, when none does, its other
        configurations (`ArmIk.alternatives`: the other branches, then seeded restarts), the first
        reachable one winning. A goal in collision itself is not looked for a path to (every way
        around ends there). Returns (the path's points, None, []), or ([goal], the straight
        segment's first contact to `goal`, what was tried).

        Within `FIRST_GOAL_BUDGET` collision checks for `goal`, `GOAL_BUDGET` for each other, and
        `CHECK_BUDGET` for the whole search.
        """
        end = self.checker.total + self.budget
        tried: list[Tried] = []
        first: Contact | None = None
        candidates = None
        how, q = "the first", goal
        while True:
            budget = self.first_goal_budget if candidates is None else self.goal_budget
            self._limits = (min(self.checker.total + budget, end), end)
            try:
                # another goal in collision itself is not tried (the first's is found by `path`, after its straight
                # segment, which costs nothing more when that is free)
                at_goal = None if candidates is None else self._contact_at(q, then)
                if at_goal is not None:
                    tried.append(Tried(how, tuple(q), f"in collision at the goal: {at_goal}"))
                else:
                    points, contact = self.path(q0, q, then)
                    if contact is None:
                        if candidates is not None:
                            self.other_goals[how] = self.other_goals.get(how, 0) + 1
                        return points, None, []
                    first = first or contact
                    tried.append(Tried(how, tuple(q), f"in collision at the goal: {self.at_goal}" if self.at_goal
                                       else f"no path: {contact.describe()}"))
            except _Spent as spent:
                self._limits = None
                if first is None:  # the first goal's straight contact, measured past the budget
                    first = self.first_contact(q0, goal, then)
                    assert first is not None  # `path` looks around only when the straight segment collides
                tried.append(Tried(how, tuple(q), "no path within the budget of "
                                   + (f"{self.budget} checks for the waypoint" if spent.waypoint
                                      else f"{budget} checks for this goal")))
                if spent.waypoint:
                    break
            finally:
                self._limits = None
            if candidates is None:
                candidates = iter(self.sim.ik.alternatives(pose[0], pose[1], goal, q0))
            nxt = next(candidates, None)
            if nxt is None:
                break
            how, q = nxt
        return [goal], first, tried

    def _contact_at(self, q: np.ndarray, then: str | None) -> str | None:
        """What configuration `q` touches that it may not ("wrist_2_link hits door (8.9 mm deep)"), or None."""
        self._spend()
        phase = self.phase(self.sim.q, q, then)
        clearance, pair = self.checker.clearance(self.sim.data, q, carried=phase.carried, allowed=phase.allowed)
        if clearance >= self.checker.margin or pair is None:
            return None
        how = f"{-clearance * 1000:.1f} mm deep" if clearance <= 0 else f"within {clearance * 1000:.1f} mm"
        return f"{pair[0]} hits {pair[1]} ({how})"

    def _spend(self) -> None:
        if self._limits is not None and self.checker.total >= self._limits[0]:
            raise _Spent(self.checker.total >= self._limits[1])

    def first_contact(self, q0: np.ndarray, q1: np.ndarray, then: str | None = None,
                      depth: bool = True) -> Contact | None:
        """The first contact of the segment q0 → q1 (None: collision-free); `depth`: whether its
        deepest penetration is measured (a way around only needs yes or no)."""
        self._spend()
        phase = self.phase(q0, q1, then)
        contact = self.checker.first_contact(self.sim.data, q0, q1, carried=phase.carried, allowed=phase.allowed,
                                             depth=depth)
        if contact is None and phase.seated:
            contact = self.checker.first_contact(self.sim.data, q0, q1, carried=phase.carried, depth=depth,
                                                 only=phase.seated, deepest=self.seated)
        return contact

    def path(self, q0: np.ndarray, q1: np.ndarray, then: str | None = None) -> tuple[list[np.ndarray], Contact | None]:
        """A collision-free joint path from q0 to q1: the configurations after q0 (q1 last), and None;
        or, when no way around is found, [q1] and the straight segment's first contact.

        Tried in order (`PATHS`, measured by bench/bench_motion.py): the straight segment; the TCP
        pulled in to `RETRACT` from the base's axis at the higher end's height, turned there and out
        again (around a fixture's corner the arm would sweep through: of the 63 straight segments that
        collide in bench_motion's 9 replays, 55 go this way, 1 via the scan pose, 7 are sampled, none
        raised); the TCP raised by
        `RAISE` above the higher end, over and down; backed off `BACK_OFF` along the tool's z at both ends (out of a
        handle or a holder first), alone and with the retracted path between; the tool turned first
        where it is, then moved; through the scan pose's configuration; and last a path sampled by
        RRT-Connect (`SAMPLES`, `STEP`), shortcut. None when q1 itself touches what it may not (from
        where the arm is: `at_goal` says what), since every way around ends there.
        """
        contact = self.first_contact(q0, q1, then)
        self.at_goal = None
        if contact is None:
            return [q1], None
        self.at_goal = self._contact_at(q1, then)
        if self.at_goal is not None:  # every way around ends there: none is looked for
            return [q1], contact
        for name in PATHS[1:]:
            vias = getattr(self, f"_via_{name}")(q0, q1, then)
            if vias is None:
                continue
            points = [q0, *vias, q1]
            if all(self.first_contact(a, b, then if b is q1 else None, depth=False) is None
                   for a, b in zip(points, points[1:])):
                self.found[name] += 1
                return [*vias, q1], None
        return [q1], contact

    def _solve(self, position: np.ndarray, quaternion: np.ndarray, q_start: np.ndarray) -> np.ndarray | None:
        result = self.sim.ik.solve(position, quaternion, q_start, accept=lambda q: not self.collides_at(q))
        return result.q if result.reached and not self.collides_at(result.q) else None

    def _via_raised(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> list[np.ndarray] | None:
        (p0, r0), (p1, r1) = self.sim.ik.fk(q0), self.sim.ik.fk(q1)
        height = max(p0[2], p1[2]) + RAISE
        up0 = self._solve(np.array([p0[0], p0[1], height]), r0, q0)
        up1 = None if up0 is None else self._solve(np.array([p1[0], p1[1], height]), r1, q1)
        return None if up1 is None else [up0, up1]

    def _via_retracted(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> list[np.ndarray] | None:
        ends = [self.sim.ik.fk(q0), self.sim.ik.fk(q1)]
        return self._pulled_in(ends, [q0, q1])

    def _via_backed(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> list[np.ndarray] | None:
        backed = self._backed_off(q0, q1)
        return None if backed is None else [q for q, end in zip(backed[1], (q0, q1)) if q is not end]

    def _via_backed_retracted(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> list[np.ndarray] | None:
        backed = self._backed_off(q0, q1)
        if backed is None:
            return None
        ends, (b0, b1) = backed
        inner = self._pulled_in(ends, [b0, b1])
        return None if inner is None else [q for q in (b0, *inner, b1) if q is not q0 and q is not q1]

    def _backed_off(self, q0: np.ndarray, q1: np.ndarray):
        """The TCP `BACK_OFF` back along its own z axis from each end, where the arm reaches that
        (else the end itself): ((pose, pose), (q, q)), or None when neither end backs off."""
        ends, qs = [], []
        for q in (q0, q1):
            p, r = self.sim.ik.fk(q)
            back = p - BACK_OFF * so3.rotate(r, _Z)
            via = self._solve(back, r, q)
            ends.append((p, r) if via is None else (back, r))
            qs.append(q if via is None else via)
        return None if qs[0] is q0 and qs[1] is q1 else (ends, qs)

    def _pulled_in(self, ends, qs: list[np.ndarray]) -> list[np.ndarray] | None:
        """Each end's TCP pulled in to `RETRACT` from the base's axis, at the higher end's height."""
        height = max(p[2] for p, _ in ends)
        vias = []
        for (p, r), q in zip(ends, qs):
            radius = float(np.hypot(p[0], p[1]))
            xy = p[:2] * min(1.0, RETRACT / radius) if radius > 0 else p[:2]
            via = self._solve(np.array([xy[0], xy[1], height]), r, q)
            if via is None:
                return None
            vias.append(via)
        return vias

    def _via_turned(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> list[np.ndarray] | None:
        (p0, _), (_, r1) = self.sim.ik.fk(q0), self.sim.ik.fk(q1)
        turned = self._solve(p0, r1, q1)
        return None if turned is None else [turned]

    def _via_scan(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> list[np.ndarray] | None:
        scan = self.sim.scan_q
        return None if np.array_equal(q0, scan) or np.array_equal(q1, scan) else [scan]

    def _via_sampled(self, q0: np.ndarray, q1: np.ndarray, then: str | None) -> list[np.ndarray] | None:
        """RRT-Connect in joint space (within ±π of the ends' midpoint and the limits), shortcut."""
        rng = np.random.default_rng(0)
        ik = self.sim.ik
        mid = (q0 + q1) / 2
        lo, hi = np.maximum(ik.lower, mid - np.pi), np.minimum(ik.upper, mid + np.pi)
        trees = ([q0], [-1]), ([q1], [-1])
        for k in range(SAMPLES):
            grow, other = trees[k % 2], trees[1 - k % 2]
            new = self._extend(grow, rng.uniform(lo, hi), then)
            if new is None:
                continue
            target = grow[0][new]
            joined = None
            while True:
                step = self._extend(other, target, then)
                if step is None:
                    break
                if np.array_equal(other[0][step], target):
                    joined = step
                    break
            if joined is not None:
                a, b = (grow, other) if k % 2 == 0 else (other, grow)
                ia, ib = (new, joined) if k % 2 == 0 else (joined, new)
                path = _branch(a, ia)[::-1] + _branch(b, ib)
                return self._shortcut(path, then, rng)[1:-1]
        return None

    def _extend(self, tree: tuple[list[np.ndarray], list[int]], toward: np.ndarray, then: str | None) -> int | None:
        """Grow `tree` from its nearest node by at most `STEP` toward `toward`: the new node's index, or None."""
        nodes, parents = tree
        near = int(np.argmin([np.max(np.abs(n - toward)) for n in nodes]))
        delta = toward - nodes[near]
        longest = float(np.max(np.abs(delta)))
        q = toward.copy() if longest <= STEP else nodes[near] + delta * (STEP / longest)
        if self.first_contact(nodes[near], q, None, depth=False) is not None:
            return None
        nodes.append(q)
        parents.append(near)
        return len(nodes) - 1

    def _shortcut(self, path: list[np.ndarray], then: str | None, rng: np.random.Generator) -> list[np.ndarray]:
        for _ in range(SHORTCUTS):
            if len(path) <= 2:
                break
            i, j = sorted(rng.choice(len(path), 2, replace=False))
            if j - i > 1 and self.first_contact(path[i], path[j], None, depth=False) is None:
                path = path[:i + 1] + path[j:]
        return path

    def collides_at(self, q: np.ndarray, then: str | None = None) -> bool:
        """Whether configuration `q` (the end of a segment from where the arm is) touches anything not allowed."""
        self._spend()
        phase = self.phase(self.sim.q, q, then)
        clearance, _ = self.checker.clearance(self.sim.data, q, carried=phase.carried, allowed=phase.allowed)
        return clearance < self.checker.margin


def _branch(tree: tuple[list[np.ndarray], list[int]], index: int) -> list[np.ndarray]:
    """The nodes from `index` back to the tree's root."""
    nodes, parents = tree
    out = []
    while index >= 0:
        out.append(nodes[index])
        index = parents[index]
    return out
