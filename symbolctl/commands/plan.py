"""`symbolctl plan`: scene, goal and library in, plan.yaml and its problem file out.

When there is no plan, nothing is written and the outcome carries the diagnosis instead.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from symbolctl.errors import NoPlanError
from symbolctl.files import check_outputs
from symbolctl.formats.config import Config
from symbolctl.formats.skills import DOMAIN_FILE, SKILLS_FILE


@dataclass(frozen=True)
class WrittenPlan:
    """A plan found and written, as `plan --json` prints it.

    Attributes:
        planner_ms: translating and searching; `total_ms`: the whole call (from `started`).
        translator, translator_fallback: the translator used, and why it fell back (None with an engine).
        actions: the steps as Fast Downward prints them; `output`, `problem`: the files written.
        validation: unified-planning's verdict, `{valid, reason}`, when asked for.
    """

    plan_length: int
    optimal: bool
    planner: str
    planner_ms: float
    translator: str | None
    translator_fallback: str | None
    total_ms: float
    actions: list[str]
    output: str
    problem: str
    validation: dict[str, Any] | None


@dataclass(frozen=True)
class PlanOutcome:
    """What `plan` found: a plan (written), or why there is none (nothing written).

    Attributes:
        plan: the plan written, or None.
        no_plan: when there is no plan: the reason and the diagnosis lines.
    """

    plan: WrittenPlan | None = None
    no_plan: tuple[str, list[str]] | None = None

    @property
    def valid(self) -> bool:
        """False only for a plan that unified-planning's validator refused."""
        return self.plan is None or self.plan.validation is None or bool(self.plan.validation["valid"])

    def to_dict(self) -> dict[str, Any]:
        if self.no_plan is not None:
            reason, lines = self.no_plan
            return {"plan": None, "reason": reason, "diagnosis": lines}
        assert self.plan is not None
        return dataclasses.asdict(self.plan)


def plan(scene: Path, library: Path, goal: Path, config: Config, output: Path = Path("plan.yaml"), *,
         at: float | None = None, engine: str | None = None, validate: bool = False,
         started: float | None = None, **planner_options: Any) -> PlanOutcome:
    """Plan from the scene (.yaml, a trace's last state, or an MCAP log at `at` s) to the goal.

    Args:
        engine: `up:NAME` plans with a unified-planning engine instead of Fast Downward directly.
        validate: check the plan with unified-planning's validator.
        started: the `time.perf_counter()` that `total_ms` counts from (default: this call).
        planner_options: `TaskPlanner`'s (alias, search, translator, limits); None values are left out.

    Writes `output` and its problem file (`problem_path_of`) together, after checking that neither
    replaces an input.
    """
    t_start = time.perf_counter() if started is None else started
    from symbolctl.formats import pddl
    from symbolctl.formats.goal import load_goal
    from symbolctl.formats.plan import problem_path_of, write_plan
    from symbolctl.formats.skills import load_library
    from symbolctl.grounding.initial_state import initial_scene
    from symbolctl.planning.waypoints import TaskPlanner, waypoint_plan

    problem_path = problem_path_of(output)
    check_outputs([output, problem_path], [scene, goal, config.path, library / SKILLS_FILE, library / DOMAIN_FILE,
                                           library])
    planner = TaskPlanner(load_library(library), config, **{k: v for k, v in planner_options.items() if v is not None})
    if engine is None:
        planner.planner.prepare()  # `downward` starts up while the scene is grounded
    state, poses = initial_scene(scene, config, at)
    goal_atoms = load_goal(goal, config, planner.domain.predicates)
    try:
        problem = planner.problem(state, goal_atoms)
        problem_text = pddl.problem_pddl(problem, planner.domain)
        if engine is not None:
            from symbolctl.planning.engines import engine_for
            from symbolctl.planning.waypoints import respell

            run_engine, engine_name = engine_for(engine)
            result = run_engine(planner.planner.domain_text, problem_text, engine_name,
                                timeout=planner_options.get("search_time_limit"))
            result = dataclasses.replace(result, actions=respell(result.actions, planner.domain, problem.objects))
        else:
            result = planner.planner.plan_problem(problem)
    except NoPlanError as exc:
        reason = str(exc) if str(exc).startswith("no plan") else f"no plan: {exc}"
        lines = [line for line in planner.diagnose(state, goal_atoms).describe() if line not in reason]
        return PlanOutcome(no_plan=(reason, lines))
    validation = None
    if validate:
        from symbolctl.planning.engines import validate_plan

        ok, why = validate_plan(planner.planner.domain_text, problem_text, result.actions)
        validation = {"valid": ok, "reason": why}
    document = waypoint_plan(planner, result, state, goal_atoms, poses, library_path=str(library))
    write_plan(document, output, problem_text)
    return PlanOutcome(plan=WrittenPlan(
        plan_length=result.length, optimal=result.optimal, planner=result.planner,
        planner_ms=round(result.translate_ms + result.search_ms, 3),
        translator=None if engine is not None else planner.planner.translator,
        translator_fallback=None if engine is not None else planner.planner.translator_fallback,
        total_ms=round((time.perf_counter() - t_start) * 1e3, 1),
        actions=document["actions"], output=str(output), problem=str(problem_path), validation=validation))
