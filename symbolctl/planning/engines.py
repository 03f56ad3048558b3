"""Other planners through unified-planning, and plan validation; engines looked up in `ENGINES`.

`symbolctl plan --engine up:NAME` runs unified-planning's engine NAME on the same PDDL instead of
Fast Downward directly: `ENGINES` maps the prefix before the colon to the function that runs it.
unified-planning is imported only here, never on the default planning path (its import alone takes
over a second).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from symbolctl.errors import ConfigError, NoPlanError, PlanningError, one_line
from symbolctl.planning.fast_downward import PlanResult


def _up_problem(domain_text: str, problem_text: str) -> Any:
    from unified_planning.io import PDDLReader
    try:
        return PDDLReader().parse_problem_string(domain_text, problem_text)
    except Exception as exc:  # its parser raises many types; the message is what matters
        raise PlanningError(f"unified-planning cannot read the PDDL: {one_line(str(exc))}"
                            ) from None


def _expand_free_places(problem: Any) -> None:
    """Expand each free place (`forall (?x) (imply (isA<Type> ?x) (not place))`) over the objects whose
    type atom holds initially, in place: the engines hand the PDDL to Fast Downward, whose translator
    turns a quantified precondition into axioms that its optimal search (LM-cut) refuses. Type
    predicates are static, so this is the same condition (as symbolctl's own translators expand it)."""
    em = problem.environment.expression_manager
    for action in problem.actions:
        conditions = [part for c in action.preconditions for part in (c.args if c.is_and() else (c,))]
        if not any(c.is_forall() for c in conditions):
            continue
        action.clear_preconditions()
        for condition in conditions:
            if not condition.is_forall():
                action.add_precondition(condition)
                continue
            (variable,) = condition.variables()
            is_type, place = condition.arg(0).args  # (imply (isA<Type> ?x) (not place))
            for obj in problem.objects(variable.type):
                if problem.initial_value(is_type.substitute({variable: em.ObjectExp(obj)})).is_true():
                    action.add_precondition(place.substitute({variable: em.ObjectExp(obj)}))


def plan_with_unified_planning(domain_text: str, problem_text: str, engine_name: str,
                               timeout: float | None = None) -> PlanResult:
    """Plan with any installed unified-planning engine (`symbolctl plan --engine up:NAME`).

    Note: `fast-downward-opt` reports SOLVED_SATISFICING unless the problem has a plan-length
    metric, so `optimal` is set from the engine's name for the Fast Downward engines.
    """
    start = time.perf_counter()
    import unified_planning.shortcuts as ups
    from unified_planning.engines import PlanGenerationResultStatus as Status

    problem = _up_problem(domain_text, problem_text)
    _expand_free_places(problem)
    ups.get_environment().credits_stream = None
    try:
        engine = ups.OneshotPlanner(name=engine_name)
    except Exception as exc:
        raise PlanningError(f"unified-planning engine {engine_name!r}: {one_line(str(exc))}"
                            ) from None
    solve_start = time.perf_counter()
    with engine:
        result = engine.solve(problem, timeout=timeout)
    done = time.perf_counter()
    if result.status in (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY):
        raise NoPlanError(f"no plan: {engine_name} reports {result.status.name}")
    if result.plan is None:
        raise PlanningError(f"unified-planning engine {engine_name}: {result.status.name}")
    actions = [(ai.action.name, *(str(p) for p in ai.actual_parameters))
               for ai in result.plan.actions]
    optimal = result.status == Status.SOLVED_OPTIMALLY or engine_name == "fast-downward-opt"
    return PlanResult(actions, len(actions), optimal, (solve_start - start) * 1e3,
                      (done - solve_start) * 1e3, (done - start) * 1e3, f"up:{engine_name}",
                      "\n".join("(" + " ".join(a) + ")" for a in actions) + "\n")


def validate_plan(domain_text: str, problem_text: str,
                  actions: Sequence[Sequence[str]]) -> tuple[bool, str]:
    """Check a plan with unified-planning's sequential plan validator.

    Returns:
        (True, "") if the plan is executable and reaches the goal, else (False, the reason).
    """
    import unified_planning.shortcuts as ups
    from unified_planning.engines.plan_validator import SequentialPlanValidator
    from unified_planning.plans import ActionInstance, SequentialPlan

    problem = _up_problem(domain_text, problem_text)
    up_actions = {a.name.lower(): a for a in problem.actions}
    up_objects = {o.name.lower(): o for o in problem.all_objects}
    steps = []
    for i, step in enumerate(actions, start=1):
        name, *args = step
        if name.lower() not in up_actions:
            return False, f"step {i}: unknown action {name}"
        unknown = [a for a in args if a.lower() not in up_objects]
        if unknown:
            return False, f"step {i}: unknown object {unknown[0]}"
        try:
            steps.append(ActionInstance(up_actions[name.lower()],
                                        [up_objects[a.lower()] for a in args]))
        except Exception as exc:
            return False, f"step {i}: {one_line(str(exc))}"
    ups.get_environment().credits_stream = None
    with SequentialPlanValidator() as validator:
        result = validator.validate(problem, SequentialPlan(steps))
    if result.status.name == "VALID":
        return True, ""
    reason = result.reason.name.lower().replace("_", " ") if result.reason else "invalid"
    if result.inapplicable_action is not None:
        reason += f": {result.inapplicable_action}"
    return False, reason


# prefix → run(domain_text, problem_text, engine_name, timeout) -> PlanResult
ENGINES: dict[str, Callable[..., PlanResult]] = {"up": plan_with_unified_planning}


def engine_for(spec: str) -> tuple[Callable[..., PlanResult], str]:
    """`up:NAME` → (the function that runs such engines, NAME)."""
    prefix, sep, name = spec.partition(":")
    if not sep or prefix not in ENGINES or not name:
        known = ", ".join(f"{p}:NAME" for p in ENGINES)
        raise ConfigError(f"--engine {spec!r}: expected {known}, e.g. up:fast-downward-opt")
    return ENGINES[prefix], name
