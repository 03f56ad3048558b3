"""Replaying a waypoint plan on the simulated arm, with the paper's replanning strategy.

After every skill the arm is back at its scan pose; the scene is observed (the camera's estimates,
with their noise), grounded with the same config, and compared with the state the plan expected.
On a mismatch (an execution failure, an external disturbance) the planner plans again from what
is observed, up to `max_replans` times. A waypoint the arm cannot reach fails the step as on a
real arm, and so does a motion that collides (`symbolctl.sim.motion`; a snapshot shows the
contact): the arm goes back to the scan pose, and that ground action (skill and arguments) is
marked failed in the observed symbolic state it was tried in. Every later plan made from that same
state avoids it (the same failure is never retried there); once the world has changed (a block
taken off, a door opened) the planner may choose it again. When no plan from the observed state
avoids the actions that failed in it, the run stops and `ReplayResult.failure` says which skills
failed and why (or, when a failure left the world where no plan starts, that failure). Every retry
is a replan, so `max_replans` bounds the attempts. A step after which an object is inside another
object or an articulation's box (deeper than `sim.world.OVERLAP`; one that was not so before the step)
failed too, whatever the camera grounds: a release over the edge of what is beneath drops the object
beside and into it. The object stays where it is, the step is marked failed as above, and the failure
names both ("blk2 ends inside blk1 (16.0 mm deep)"). Under `--physics` the same check holds, but contacts
push bodies apart (resting ones sit at most 0.4 mm in each other), so it guards against a body held inside
another, not a release over an edge (the object tips off, and what is observed shows where it went).
The run succeeds only when the goal state is observed at the end, with no object a step left inside
another still there.

Before each step its waypoints are resolved through the reference entities' *observed* poses. The steps
of a plan file bring their own waypoints (`planning.waypoints.plan_waypoints`: the file's world-frame
waypoints mapped into their references' frames through the poses the plan expected): those are what
is executed, so an edited waypoint goes where the edit put it. The steps of a replan take their
skills' waypoints from the library.

Perturbations (`--perturb`), by the cell's names: `K:workpiece=Pose 3` puts object `workpiece` into
its stable pose "Pose 3" where the cell starts it (its start support or frame) after step K (1-based),
`K:wp1=flat@slot_b2` at a frame or on a support (a fixture or its box, another object: `blk2=flat@blk1`,
an articulation's box: `part=flat@drawer_floor`), `K:door=open` sets an articulation to a named state
(or a joint value), `0:…` before the first step. What rests on the object or the articulation moves with it.

The cell starts as the plan's initial scene had it (`set_up_scene`: the poses the plan was made from,
`Simulator.arrange`), stacked and contained objects included, not where the cell file starts it.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from symbolctl.errors import CollisionError, ConfigError, LearningError, NoPlanError, ReplayError
from symbolctl.formats import pddl
from symbolctl.formats.config import Config
from symbolctl.formats.plan import WaypointPlan, pose_yaml
from symbolctl.formats.skills import Waypoint
from symbolctl.geometry.pose import Pose
from symbolctl.grounding.ground import ground_scene
from symbolctl.planning.waypoints import TaskPlanner, apply_step, resolve_step

if TYPE_CHECKING:  # the type only: importing the simulator loads MuJoCo
    from symbolctl.formats.cell import Cell, Placement
    from symbolctl.sim import Simulator


@dataclass(frozen=True)
class Perturbation:
    after_step: int
    what: str
    value: str

    @staticmethod
    def parse(spec: str) -> Perturbation:
        try:
            step, rest = spec.split(":", 1)
            what, value = rest.split("=", 1)
            after = int(step)
        except ValueError:
            raise ConfigError(f"--perturb {spec!r}: expected K:OBJECT=POSE[@WHERE] or K:ARTICULATION=STATE") from None
        what, value = what.strip(), value.strip()
        if not what or not value or after < 0:
            raise ConfigError(f"--perturb {spec!r}: expected K:OBJECT=POSE[@WHERE] or K:ARTICULATION=STATE (K >= 0)")
        return Perturbation(after, what, value)

    def check(self, cell: Cell) -> None:
        """Refuse, before anything moves, a name, pose, place or state the cell does not have."""
        try:
            self.resolve(cell)
        except ConfigError as exc:
            raise ConfigError(f"--perturb {self.after_step}:{self.what}={self.value}: {exc}") from None

    def apply(self, sim: Simulator) -> None:
        kind, target = self.resolve(sim.cell)
        try:
            if kind == "object":
                sim.place(self.what, target)
            else:
                before = {frozenset(pair[:2]) for pair in sim.overlaps()}
                sim.set_articulation(self.what, target)
                boxes = {b.name for b in sim.cell.articulation(self.what).boxes}
                into = [pair for pair in sim.overlaps() if pair[1] in boxes and frozenset(pair[:2]) not in before]
                if into:  # as `place` refuses a taken place: the part would pass through what is in its way
                    raise ConfigError(f"{sim.overlap_text(*into[0])}: {self.what} would move into it (move "
                                      f"{into[0][0]} first)")
        except ConfigError as exc:  # a place taken by then: known only when the step is done
            raise ConfigError(f"--perturb {self.after_step}:{self.what}={self.value}: {exc}") from None

    def resolve(self, cell: Cell) -> tuple[str, Placement | str | float]:
        """("object", its `Placement`) or ("articulation", its state or joint value), checked against `cell`."""
        from symbolctl.formats.cell import Placement

        if self.what in {o.name for o in cell.objects}:
            obj = cell.object(self.what)
            pose, _, where = (part.strip() for part in self.value.partition("@"))
            obj.stable_pose(pose)
            if not where:
                return "object", Placement(pose, obj.start.support, obj.start.at)
            if where in {f.name for f in cell.frames}:
                return "object", Placement(pose, at=where)
            if where not in cell.support_names():
                raise ConfigError(f"no support {where!r} (nor a frame: give a frame, a fixture or one of its boxes, an "
                                  "object, or an articulation's box)")
            return "object", Placement(pose, support=where)
        if self.what not in {a.name for a in cell.articulations}:
            names = [o.name for o in cell.objects] + [a.name for a in cell.articulations]
            raise ConfigError(f"no object or articulation {self.what!r} in the cell (there are: {', '.join(names)})")
        art = cell.articulation(self.what)
        try:
            value: str | float = float(self.value)
        except ValueError:
            value = self.value
        art.fraction(value)
        return "articulation", value


@dataclass
class StepRecord:
    index: int
    skill: str
    arguments: list[str]
    outcome: str
    expected_state: list[list[str]]
    observed_state: list[list[str]]
    planner_ms: float | None = None
    note: str = ""
    collision: dict[str, Any] | None = None  # a failed step's contact: segment, bodies, geoms, depth_mm, fraction


@dataclass
class ReplayResult:
    success: bool
    goal: list[list[str]]
    final_state: list[list[str]]
    steps: list[StepRecord] = field(default_factory=list)
    replans: int = 0
    perturbations: list[str] = field(default_factory=list)
    snapshots: list[str] = field(default_factory=list)
    snapshot_note: str | None = None
    failure: str | None = None  # the failed step no plan avoids, and why it failed: the run stopped there
    seconds: float = 0.0
    # the entities' poses as observed at the end (the camera's estimates): name → position, orientation
    final_scene: dict[str, dict[str, list[float]]] = field(default_factory=dict)
    record: str | None = None  # where the run was recorded (`symbolctl replay --record`)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def check_plan(plan: WaypointPlan, planner: TaskPlanner) -> None:
    """A plan replays only with the config it was made with, and with skills its library has."""
    made_with = plan.data["config"]
    planner.config.check_made_with(plan.path, made_with["name"], made_with["hash"], "plan again with this config")
    for i, (name, *arguments) in enumerate(plan.actions):
        try:
            skill = planner.library.skill(name)
        except LearningError:
            raise ConfigError(f"{plan.path}: steps[{i}]: the library has no skill {name!r}") from None
        if len(arguments) != len(skill.action.parameters):
            raise ConfigError(f"{plan.path}: steps[{i}]: skill {skill.name} has {len(skill.action.parameters)} "
                              f"parameters, the step gives {len(arguments)} arguments")
    _check_expected_states(plan, planner)


def _check_expected_states(plan: WaypointPlan, planner: TaskPlanner) -> None:
    """Each step's `expected_state` must be what the library's effects give: replay checks what it observes
    against the library's, so a plan whose states say otherwise is refused (naming the first that differs)
    rather than replayed against states it does not show."""
    initial = plan.data.get("initial_state")
    if initial is None:
        return
    state = frozenset(tuple(a) for a in initial)
    for i, step in enumerate(plan.steps):
        state = apply_step(planner.library, state, (step["skill"], *step["arguments"]))
        written = step.get("expected_state")
        if written is None:
            continue
        shown = frozenset(tuple(a) for a in written)
        if shown != state:
            missing = " ".join(pddl.format_atom(a) for a in pddl.sorted_atoms(state - shown))
            extra = " ".join(pddl.format_atom(a) for a in pddl.sorted_atoms(shown - state))
            raise ConfigError(f"{plan.path}: steps[{i}].expected_state: not what skill {step['skill']} gives "
                              f"(missing {missing or 'nothing'}; extra {extra or 'nothing'}): plan again")


def observed_scene(sim: Simulator, config: Config) -> dict[str, Pose]:
    """The config's entities' world poses as the robot perceives them now."""
    frames = sim.scene()
    scene = {}
    for e in config.entities:
        if e.frame not in frames:
            raise ReplayError(f"the simulated cell has no frame {e.frame!r} for entity {e.name}")
        scene[e.name] = Pose.of(*frames[e.frame])
    return scene


def set_up_scene(sim: Simulator, config: Config, poses: dict[str, Pose]) -> None:
    """Arrange the simulated cell as a plan's initial scene had it: each entity's pose under its frame
    name, which the cell matches to its objects and articulation markers (`Simulator.arrange`)."""
    frame_of = {e.name: e.frame for e in config.entities}
    sim.arrange({frame_of[name]: Pose.of(*pose) for name, pose in poses.items() if name in frame_of})


def _atoms(state: frozenset) -> list[list[str]]:
    return [list(a) for a in pddl.sorted_atoms(state)]


def execute(planner: TaskPlanner, sim: Simulator, steps: Sequence[tuple[str, ...]], goal: frozenset[pddl.Atom], *,
            waypoints: Sequence[Sequence[Waypoint]] | None = None, perturbations: Sequence[Perturbation] = (),
            max_replans: int = 5, snapshots: str | os.PathLike[str] | None = None,
            progress: Callable[[str], None] | None = None) -> ReplayResult:
    """Execute `steps` on `sim`, checking the observed state after each and replanning on a mismatch.

    `waypoints`: each step's own, in their references' frames (a plan file's, `plan_waypoints`), executed
    instead of its skill's; None: the skills'. A replan's steps take their skills'.
    """
    if waypoints is not None and len(waypoints) != len(steps):
        raise ValueError(f"{len(waypoints)} steps' waypoints for {len(steps)} steps")
    t0 = time.perf_counter()
    config, library = planner.config, planner.library
    result = ReplayResult(success=False, goal=_atoms(goal), final_state=[],
                          perturbations=[f"{p.after_step}:{p.what}={p.value}" for p in perturbations])
    snap_dir = Path(snapshots) if snapshots is not None else None
    if snap_dir is not None:
        snap_dir.mkdir(parents=True, exist_ok=True)

    def snapshot(name: str) -> None:
        if snap_dir is None or result.snapshot_note is not None:
            return
        from symbolctl.sim import NoGLBackendError

        try:
            path = snap_dir / f"{name}.png"
            sim.render(path)
            result.snapshots.append(str(path))
        except NoGLBackendError as exc:
            result.snapshot_note = f"snapshots skipped: {exc}"

    for p in perturbations:
        if p.after_step == 0:
            p.apply(sim)
    sim.move_to_scan_pose()
    scene = observed_scene(sim, config)
    state = ground_scene(scene, config)
    snapshot("00_start")
    # each step to do with its own waypoints (None: its skill's)
    queue: list[tuple[tuple[str, ...], Sequence[Waypoint] | None]] = list(
        zip(steps, [None] * len(steps) if waypoints is None else waypoints))
    done = 0
    # (ground action, the observed state it was tried in) → why it failed: plans from that state avoid it
    failed: dict[tuple[tuple[str, ...], frozenset], str] = {}
    # the objects a step left inside one another (the pair) → which step and how: the goal does not count with them
    made_inside: dict[frozenset[str], str] = {}
    frame_of = {e.name: e.frame for e in config.entities}
    while True:
        if not queue:
            if goal <= state:
                break
            if result.replans >= max_replans:
                break
            queue, ms = _replan(planner, state, goal, result, failed)
            result.steps.append(StepRecord(done, "(replan)", [], "goal not observed: replanned", [], _atoms(state), ms))
            if queue is None:
                result.failure = _failure(failed, state)
                break
            continue
        step, own = queue.pop(0)
        done += 1
        expected = apply_step(library, state, step)
        if progress is not None:
            progress(f"step {done}: {step[0]}({', '.join(step[1:])})")
        outcome, note, collision = "ok", "", None
        inside_before = {frozenset(pair[:2]) for pair in sim.overlaps()}
        moves: dict[str, Pose] = {}
        try:
            world, moves = resolve_step(library, config, step, scene, own)
            sim.execute_waypoints([{"pose": Pose.of(w["position"], w["orientation"]),
                                    "gripper": w["gripper"], "label": w["kind"]} for w in world])
        except ReplayError as exc:
            outcome, note = "failed", str(exc)
            if isinstance(exc, CollisionError):
                collision = exc.details
                snapshot(f"{done:02d}_{step[0]}_collision")  # the arm where it stopped, at the contact
            try:
                sim.gripper("open")
                sim.move_to_scan_pose()
            except ReplayError as again:
                raise ReplayError(f"step {done} ({step[0]}) failed and the arm cannot get back to the scan "
                                  f"pose: {again}") from None
        # An object the step left inside another is a physical failure too, whatever the camera grounds it as.
        # It stays where it is (the world is what it is), and the arm is at the step's end, its scan pose.
        inside = _ends_inside(sim, inside_before, {frame_of.get(name, name) for name in moves})
        if inside:
            outcome, note = "failed", "; ".join([*filter(None, [note]), *inside.values()])
            snapshot(f"{done:02d}_{step[0]}_overlap")
        label = f"step {done}, {step[0]}({', '.join(step[1:])})"
        if outcome == "failed":
            failed[tuple(step), state] = f"{label} failed: {note}"
        made_inside.update({pair: f"{label}: {text}" for pair, text in inside.items()})
        for p in perturbations:
            if p.after_step == done:
                p.apply(sim)
        sim.move_to_scan_pose()  # the scan routine: the Gripper relation is defined at the scan pose
        scene = observed_scene(sim, config)
        state = ground_scene(scene, config)
        snapshot(f"{done:02d}_{step[0]}")
        record = StepRecord(done, step[0], list(step[1:]), outcome, _atoms(expected), _atoms(state), note=note,
                            collision=collision)
        result.steps.append(record)
        if state != expected:
            if outcome == "ok":
                record.outcome = "unexpected state"
            if goal <= state:
                queue = []
                continue
            if result.replans >= max_replans:
                record.note = (record.note + "; " if record.note else "") + f"no replans left ({max_replans})"
                break
            queue, record.planner_ms = _replan(planner, state, goal, result, failed)
            if queue is None:
                result.failure = _failure(failed, state)
                record.note = ((record.note + "; " if record.note else "")
                               + ("no plan avoids the failed steps" if _failed_in(failed, state)
                                  else "no plan from the observed state"))
                break
    result.final_state = _atoms(state)
    result.final_scene = {name: pose_yaml(pose) for name, pose in scene.items()}
    result.success = goal <= state
    now_inside = {frozenset(pair[:2]) for pair in sim.overlaps()} if made_inside else set()
    left = [how for pair, how in made_inside.items() if pair in now_inside]
    if left:  # the world is not what its symbols say: part of why the run failed, or all of it
        still = "still so at the end, from " + "; from ".join(left)
        result.failure = f"{result.failure}; {still}" if result.failure else still
        if result.success:
            result.success = False
            result.failure += "; the goal is observed, not reached"
    result.seconds = round(time.perf_counter() - t0, 3)
    return result


def _ends_inside(sim: Simulator, before: set[frozenset[str]], moved: set[str]) -> dict[frozenset[str], str]:
    """The objects inside one another now that were not `before` (the pairs), each as a line naming first the
    object the step `moved` ("blk2 ends inside blk1 (15.0 mm deep)"), the moved object's first."""
    new = [(b, a, d) if b in moved and a not in moved else (a, b, d) for a, b, d in sim.overlaps()
           if frozenset((a, b)) not in before]
    return {frozenset(p[:2]): sim.overlap_text(*p) for p in sorted(new, key=lambda p: p[0] not in moved)}


def _failed_in(failed: dict[tuple[tuple[str, ...], frozenset], str], state: frozenset) -> dict[tuple[str, ...], str]:
    """The ground actions that failed in `state` (what a plan from it must avoid), and why."""
    return {action: why for (action, tried_in), why in failed.items() if tried_in == state}


def _failure(failed: dict[tuple[tuple[str, ...], frozenset], str], state: frozenset) -> str | None:
    """The line saying why the run stopped with no plan from `state`: the steps that failed in it, which no plan
    avoids; or, when the world changed after a failure (a part dropped where no skill takes it), the last failure
    and that no plan starts from where it left the world. None when nothing failed."""
    here = _failed_in(failed, state)
    if here:
        return "; ".join(here.values()) + "; no plan avoids " + ("it" if len(here) == 1 else "them")
    if failed:
        return list(failed.values())[-1] + "; no plan from the state observed after it"
    return None


def _replan(planner: TaskPlanner, state: frozenset, goal: frozenset, result: ReplayResult,
            failed: dict[tuple[tuple[str, ...], frozenset], str]
            ) -> tuple[list[tuple[tuple[str, ...], None]] | None, float | None]:
    """The new plan's steps (each with its skill's waypoints: None) and the planner's time, or (None, None)."""
    result.replans += 1
    try:
        plan = planner.plan(state, goal, forbidden=_failed_in(failed, state))
    except NoPlanError:
        return None, None
    return [(tuple(a), None) for a in plan.actions], round(plan.translate_ms + plan.search_ms, 3)
