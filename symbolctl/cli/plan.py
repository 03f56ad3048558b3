"""`symbolctl plan`: Fast Downward from a scene to a goal, and the waypoint plan for the arm."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

NAME = "plan"
EPILOG = ("Examples:\n\n"
          "  symbolctl plan scene.yaml --library domains/machine_tending --goal configs/machine_tending.goal.yaml "
          "-c configs/machine_tending.yaml -o plan.yaml\n\n"
          "  symbolctl plan run.mcap --at 12.5 --library domains/machine_tending --goal goal.yaml -c config.yaml "
          "--json\n\n"
          "  symbolctl plan scene.yaml ... --engine up:pyperplan --validate")


def command(
    scene: Annotated[Path, typer.Argument(help="The initial scene: a scene .yaml, a trace .jsonl (its last "
                                          "state) or a pose log (MCAP, ROS 1 .bag, ROS 2 bag).")],
    library: Annotated[Path, typer.Option("--library", "-l", help="Skill library directory (skills.yaml, "
                                          "domain.pddl).")],
    goal: Annotated[Path, typer.Option("--goal", "-g", help="Goal file (YAML): predicates, or a goal scene.")],
    config: Annotated[Path, typer.Option("--config", "-c", help="The relations config.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="The waypoint plan; its problem file is written "
                                         "beside it, named after it (plan.yaml: plan.problem.pddl).")] = Path(
        "plan.yaml"),
    at: Annotated[float | None, typer.Option("--at", help="MCAP scene: seconds from its start (default: its "
                                             "end).")] = None,
    alias: Annotated[str | None, typer.Option("--alias", help="Fast Downward alias (default seq-opt-lmcut: "
                                              "A* with LM-cut, optimal).")] = None,
    search: Annotated[str | None, typer.Option("--search", help="A raw Fast Downward --search string.")] = None,
    translator: Annotated[str, typer.Option("--translator", help="auto (direct where it supports the library, "
                                            "else fast-downward; --json says which and why), direct (symbolctl's "
                                            "SAS writer for its STRIPS subset: faster, same plan lengths) or "
                                            "fast-downward (its translator, in-process).")] = "auto",
    invariant_candidates: Annotated[int, typer.Option("--invariant-candidates", min=0, help="Fast Downward "
                                                      "translator: --invariant-generation-max-candidates (its "
                                                      "default, 100000, can take seconds on big "
                                                      "libraries).")] = 1000,
    engine: Annotated[str | None, typer.Option("--engine", help="up:NAME runs a unified-planning engine "
                                               "instead.")] = None,
    translate_time_limit: Annotated[float | None, typer.Option("--translate-time-limit", help="Seconds.")] = None,
    search_time_limit: Annotated[float | None, typer.Option("--search-time-limit", help="Seconds.")] = None,
    memory_limit: Annotated[int | None, typer.Option("--memory-limit", help="MiB for the search.")] = None,
    validate: Annotated[bool, typer.Option("--validate", help="Check the plan with unified-planning's "
                                           "validator.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a summary as JSON.")] = False,
) -> None:
    """Plan with Fast Downward from a scene to a goal, and write the waypoint plan for the arm.

    Exit 0 with a plan, 3 when the goal cannot be reached (with a diagnosis: which goal
    predicates no skill reaches, and which groups of symbols no skill connects), 2 on errors.
    """
    import time

    t_start = time.perf_counter()
    from symbolctl.cli import display
    from symbolctl.commands.plan import plan
    from symbolctl.errors import NoPlanError
    from symbolctl.formats.config import load_config

    outcome = plan(scene, library, goal, load_config(config), output, at=at, engine=engine, validate=validate,
                   started=t_start, alias=alias, search=search, translator=translator,
                   invariant_candidates=invariant_candidates, translate_time_limit=translate_time_limit,
                   search_time_limit=search_time_limit, memory_limit_mb=memory_limit)
    if as_json:
        display.print_json(outcome.to_dict())
    elif outcome.no_plan is not None:
        reason, lines = outcome.no_plan
        for line in [reason, *lines]:
            typer.echo(line, err=True)
    else:
        written = outcome.plan
        out = display.console()
        for i, action in enumerate(written.actions, 1):
            out.print(f"{i:3d}. {action}")
        optimal = "optimal" if written.optimal else "not proven optimal"
        out.print(f"{display.plural(written.plan_length, 'step')} ({optimal}, {written.planner}), planner "
                  f"{written.planner_ms:.1f} ms; wrote {written.output} and {written.problem}")
        if written.validation is not None:
            out.print("validated by unified-planning" if written.validation["valid"]
                      else f"INVALID: {written.validation['reason']}")
    if outcome.no_plan is not None:
        raise typer.Exit(NoPlanError.exit_code)
    if not outcome.valid:
        raise typer.Exit(1)
