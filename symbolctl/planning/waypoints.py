"""Planning with a skill library: states to Fast Downward plans to waypoint plans for the arm.

`TaskPlanner` is the in-process API `replay` calls after every skill: the domain is built and
parsed once; each call grounds nothing from disk and starts only the `downward` search binary.

The plan is written as `plan.yaml` (`symbolctl.formats.plan`).

Waypoints resolve through the reference entity's pose before the step: the observed scene for the
first step, and for an entity an earlier step moved, its expected pose. Replaying a plan file maps its
waypoints back into their references' frames (`plan_waypoints`) and out again through the observed poses.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from symbolctl.errors import ConfigError
from symbolctl.formats import pddl
from symbolctl.formats.config import Config
from symbolctl.formats.plan import PLAN_FORMAT, PLAN_VERSION, WaypointPlan, pose_yaml
from symbolctl.formats.skills import SkillLibrary, Waypoint
from symbolctl.geometry.pose import Pose
from symbolctl.planning.fast_downward import Planner, PlanResult
from symbolctl.planning.problem import build_problem

if TYPE_CHECKING:
    from symbolctl.planning.diagnosis import Diagnosis

State = frozenset[pddl.Atom]


class TaskPlanner:
    """A skill library and a config, ready to plan from any state (no re-reading per call)."""

    def __init__(self, library: SkillLibrary, config: Config, **planner_options: Any) -> None:
        library.check_config(config)
        self.library = library
        self.config = config
        self.domain = library.domain()
        self.planner = Planner(self.domain, **planner_options)

    def problem(self, state: Iterable[pddl.Atom], goal: Iterable[pddl.Atom]) -> pddl.Problem:
        return build_problem(self.domain, self.config, state, goal)

    def plan(self, state: Iterable[pddl.Atom], goal: Iterable[pddl.Atom],
             forbidden: Iterable[tuple[str, ...]] = ()) -> PlanResult:
        """A plan from `state` to `goal` that uses none of the ground actions `forbidden`
        ((skill, *arguments)); `NoPlanError` (with what cannot be reached) if there is none.

        Afterwards the next search process is started (`Planner.prepare`): a replan does not wait for it.
        """
        try:
            return self.planner.plan_problem(self.problem(state, goal), forbidden)
        finally:
            self.planner.prepare()

    def diagnose(self, state: Iterable[pddl.Atom], goal: Iterable[pddl.Atom]) -> Diagnosis:
        from symbolctl.planning.diagnosis import diagnose  # only when there is no plan

        p = self.problem(state, goal)
        return diagnose(self.domain, p.objects, p.init, p.goal)


def respell(actions: Iterable[Sequence[str]], domain: pddl.Domain, objects: Iterable[str]) -> list[tuple[str, ...]]:
    """Plan steps with the domain's and the problem's spelling (planners print PDDL names in lower case)."""
    names = {a.name.lower(): a.name for a in domain.actions}
    terms = {o.lower(): o for o in (*domain.constants, *objects)}
    return [(names.get(s[0].lower(), s[0]), *(terms.get(x.lower(), x) for x in s[1:])) for s in actions]


def apply_step(library: SkillLibrary, state: State, step: tuple[str, ...]) -> State:
    """The symbolic state after a grounded step (its effects on `state`)."""
    skill = library.skill(step[0])
    _, add, delete = pddl.ground_action(skill.action, step[1:])
    return (frozenset(state) - delete) | add


def resolve_step(library: SkillLibrary, config: Config, step: tuple[str, ...], poses: Mapping[str, Pose],
                 waypoints: Sequence[Waypoint] | None = None) -> tuple[list[dict[str, Any]], dict[str, Pose]]:
    """A step's waypoints in the world frame, and the poses it is expected to leave its entities in.

    `waypoints`: the step's own, in their reference entities' frames (a plan file's: `plan_waypoints`),
    instead of its skill's.
    """
    skill = library.skill(step[0])
    binding = dict(zip(skill.action.parameters, step[1:]))
    binding[config.world.name] = config.world.name

    def in_world(w: Waypoint) -> Pose:
        """The waypoint in the world frame, through its reference entity's pose (quaternion: `so3.canonical`)."""
        entity = binding.get(w.reference, w.reference)
        if entity == config.world.name:
            reference = Pose.identity()
        elif entity not in poses:
            raise ConfigError(f"step {step[0]}: no pose of {entity} to resolve its waypoints")
        else:
            reference = Pose.of(*poses[entity])
        return (reference @ Pose.of(w.position, w.orientation)).canonical()

    waypoints = [{"kind": w.kind, "reference": binding.get(w.reference, w.reference), **pose_yaml(in_world(w)),
                  "gripper": w.gripper} for w in (skill.waypoints if waypoints is None else waypoints)]
    moved: dict[str, Pose] = {}
    if skill.object is not None and skill.object_final is not None:
        moved[binding[skill.object]] = in_world(skill.object_final)
    return waypoints, moved


def plan_waypoints(plan: WaypointPlan, config: Config) -> list[tuple[Waypoint, ...]] | None:
    """The plan file's waypoints of each step, each in the frame of its reference entity: mapped out of the world
    frame through the pose the plan expected that entity in before the step (`WaypointPlan.expected_poses`).
    `resolve_step` maps them back through the poses observed then: an edited waypoint is executed where the
    edit put it, relative to its reference. None for a plan without poses (it has no waypoints).

    Raises:
        ConfigError: a waypoint's reference is not an entity of `config` (nor its world), or the plan gives
            no pose of it before the step.
    """
    steps, expected = plan.waypoints(), plan.expected_poses()
    if steps is None or expected is None:
        return None
    entities = {e.name for e in config.entities}
    out = []
    for i, (waypoints, poses) in enumerate(zip(steps, expected)):
        local = []
        for j, w in enumerate(waypoints):
            where = f"{plan.path}: steps[{i}].waypoints[{j}].reference"
            if w.reference == config.world.name:
                reference = Pose.identity()
            elif w.reference not in entities:
                raise ConfigError(f"{where}: {w.reference!r} is not an entity of the config {config.name}")
            elif w.reference not in poses:
                raise ConfigError(f"{where}: the plan gives no pose of {w.reference} before this step "
                                  "(in initial_poses or an earlier step's expected_poses)")
            else:
                reference = poses[w.reference]
            p, q = w.pose.relative_to(reference)
            local.append(Waypoint(w.kind, w.reference, tuple(p.tolist()), tuple(q.tolist()), w.gripper))
        out.append(tuple(local))
    return out


def waypoint_plan(planner: TaskPlanner, result: PlanResult, state: State, goal: Iterable[pddl.Atom],
                  poses: Mapping[str, Pose] | None, library_path: str | None = None) -> dict[str, Any]:
    """The plan as the `plan.yaml` document (see the module docstring)."""
    lib, config = planner.library, planner.config
    current = dict(poses or {})
    initial = frozenset(state)
    steps = []
    for step in result.actions:
        state = apply_step(lib, state, step)
        entry: dict[str, Any] = {"skill": step[0], "arguments": list(step[1:]),
                                 "expected_state": [list(a) for a in pddl.sorted_atoms(state)]}
        if poses is not None:
            waypoints, moved = resolve_step(lib, config, step, current)
            current.update(moved)
            entry["waypoints"] = waypoints
            entry["expected_poses"] = {k: pose_yaml(v) for k, v in sorted(moved.items())}
        steps.append(entry)
    return {
        "format": PLAN_FORMAT, "version": PLAN_VERSION,
        "config": {"name": config.name, "hash": config.hash},
        "library": library_path,
        "planner": {"name": result.planner, "optimal": result.optimal},
        "initial_state": [list(a) for a in pddl.sorted_atoms(initial)],
        "initial_poses": None if poses is None else {k: pose_yaml(v) for k, v in sorted(poses.items())},
        "goal": [list(a) for a in pddl.sorted_atoms(goal)],
        "actions": ["(" + " ".join(a.lower() for a in step) + ")" for step in result.actions],
        "steps": steps,
    }
