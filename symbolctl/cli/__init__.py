"""The `symbolctl` command line: parses options, calls the library, prints results.

Library errors (`symbolctl.errors`) are caught once, in `main`, and shown as one line with a
non-zero exit code; `--debug` shows the traceback instead.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import typer

from symbolctl import __version__
from symbolctl.errors import SymbolctlError

app = typer.Typer(
    name="symbolctl",
    help="Teach a robot arm skills by demonstration: symbols, PDDL skills, plans, replay.",
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

def _version(value: bool) -> None:
    if value:
        typer.echo(f"symbolctl {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks instead of one-line errors."),
    version: bool | None = typer.Option(None, "--version", callback=_version, is_eager=True,
                                           help="Print the version and exit."),
) -> None:
    """`--debug` is read by `main`, before the command runs, so it also covers errors while parsing."""


def print_json(data: Any) -> None:
    typer.echo(json.dumps(data, indent=2, sort_keys=False))


@app.command(
    "evaluate-partition",
    epilog="Examples:\n\n"
    "  symbolctl evaluate-partition configs/machine_tending.yaml --examples configs/machine_tending.examples.yaml\n\n"
    "  symbolctl evaluate-partition --uniformity --samples 10000000 --partition cubochoric --json",
)
def evaluate_partition_command(
    config: Path | None = typer.Argument(None, help="Relations config (YAML) to report on.", show_default=False),
    examples: Path | None = typer.Option(None, "--examples", help="Labelled example scenes (YAML)."),
    tolerance_mm: float = typer.Option(2.0, "--tolerance-mm", help="Warn when an example is closer to a "
                                       "position bin boundary than this."),
    tolerance_deg: float = typer.Option(2.0, "--tolerance-deg", help="Warn when an example is closer to an "
                                        "orientation bin boundary (or to the 180 deg flip) than this."),
    uniformity: bool = typer.Option(False, "--uniformity", help="Run the paper's Table 2 protocol instead: "
                                    "activation counts of Haar-random rotations."),
    bins: int = typer.Option(100, "--bins", min=1, help="--uniformity: bins per axis (100 = 10^6 symbols)."),
    samples: int = typer.Option(10**8, "--samples", min=1, help="--uniformity: number of random rotations."),
    partition: list[str] | None = typer.Option(None, "--partition", help="--uniformity: partition to "
                                                  "evaluate (repeatable; default all five)."),
    seed: int = typer.Option(0, "--seed", help="--uniformity: random seed."),
    plot: Path | None = typer.Option(None, "--plot", help="Write a PNG: the partition with the examples, "
                                        "or with --uniformity the activation histograms."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Is a partition fine enough? The tuning report of a config, or the uniformity of a partition.

    With CONFIG: per relation the symbols and bin boundaries; with --examples the symbol each
    labelled example activates, labels that share a symbol (errors), margins to the nearest bin
    boundary and to the 180 deg flip, and the suggested bin count. Exit 1 on a tuning error.
    With --uniformity: the paper's Table 2 (std of activation counts; lower is more uniform).
    """
    from symbolctl.cli import display
    from symbolctl.files import check_outputs

    check_outputs([plot], [config, examples])
    if uniformity:
        from symbolctl.symbols.partitions import PARTITIONS, get_partition
        from symbolctl.tuning.uniformity import evaluate_uniformity

        names = partition or list(PARTITIONS)
        for name in names:
            try:
                get_partition(name)
            except ValueError as exc:
                raise typer.BadParameter(str(exc), param_hint="--partition") from None
        with display.progress_bar(f"{samples:,} rotations x {len(names)} partitions", samples * len(names)) as advance:
            try:
                results = evaluate_uniformity(names, bins=bins, samples=samples, seed=seed, progress=advance,
                                              keep_counts=plot is not None)
            except ValueError as exc:  # e.g. more bins than the histograms can hold
                raise typer.BadParameter(str(exc), param_hint="--bins/--samples") from None
        if plot is not None:
            from symbolctl.tuning.uniformity import plot_uniformity

            plot_uniformity(results, plot)
        if as_json:
            print_json([r.to_dict() for r in results])
        else:
            display.print_uniformity(results, display.console())
        return

    if config is None:
        raise typer.BadParameter("give a CONFIG file, or --uniformity", param_hint="CONFIG")
    from symbolctl.config import load_config
    from symbolctl.tuning.report import load_examples, tuning_report

    cfg = load_config(config)
    example_list = load_examples(examples, cfg) if examples is not None else []
    report = tuning_report(cfg, example_list, tolerance_mm=tolerance_mm, tolerance_deg=tolerance_deg)
    if plot is not None:
        if not example_list:
            raise typer.BadParameter("--plot needs --examples", param_hint="--plot")
        from symbolctl.tuning.plots import plot_tuning

        plot_tuning(cfg, example_list, plot)
    if as_json:
        print_json(report.to_dict())
    else:
        display.print_tuning_report(report, display.console())
    if report.errors:
        raise typer.Exit(1)


@app.command(
    "ground",
    epilog="Examples:\n\n"
    "  symbolctl ground demo.mcap --config configs/machine_tending.yaml -o demo.jsonl\n\n"
    "  symbolctl ground demo.mcap -c configs/machine_tending.yaml --format mcap -o demo.symbols.mcap --json\n\n"
    "  symbolctl ground scene.yaml -c configs/machine_tending.yaml",
)
def ground_command(
    inputs: list[Path] = typer.Argument(..., help="MCAP pose logs of one recording (in order), or one scene .yaml."),
    config: Path = typer.Option(..., "--config", "-c", help="The relations config."),
    output: Path | None = typer.Option(None, "--output", "-o", help="The trace file (default: the first "
                                          "input with .jsonl, or .symbols.mcap with --format mcap)."),
    fmt: str = typer.Option("jsonl", "--format", help="jsonl, or mcap (symbols beside the poses, for Foxglove)."),
    topics: list[str] | None = typer.Option(None, "--topics", help="Pose topics to read (repeatable; "
                                               "default: every topic with a pose schema)."),
    start: float | None = typer.Option(None, "--start", help="Seconds from the log's start where the trace starts."),
    end: float | None = typer.Option(None, "--end", help="Seconds from the log's start where the trace ends."),
    rate: float | None = typer.Option(None, "--rate", help="Evaluate at this rate (Hz, 1e-9 to 1e9; at most "
                                         "1,000,000 instants) instead of at every pose change."),
    interpolate: bool = typer.Option(False, "--interpolate", help="Linear/slerp between transform samples "
                                     "instead of holding the latest."),
    min_dwell: float | None = typer.Option(None, "--min-dwell", help="Seconds a symbol change must persist "
                                              "to count (default 0.15: ~5 camera frames at 30 Hz)."),
    events_topic: str = typer.Option("/demo/events", "--events-topic", help="Demonstration events topic."),
    pose_frame: list[str] | None = typer.Option(None, "--pose-frame", help="TOPIC=FRAME: the frame a "
                                                   "PoseStamped/PoseInFrame topic places (default: the topic's "
                                                   "last segment that is not 'pose'; repeatable)."),
    skip_bad: bool = typer.Option(False, "--skip-bad", help="Skip zero or NaN quaternions instead of failing."),
    recover: bool = typer.Option(False, "--recover", help="Ground what is intact of a truncated file."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary (or the scene's state) as JSON."),
) -> None:
    """Ground MCAP pose logs (ROS 2 /tf, Foxglove transforms) or a scene into symbolic states.

    Every relation of the config is evaluated whenever an input pose changes; changes of the
    symbolic state are kept once they persist --min-dwell seconds, with the demonstration events
    and every entity's world pose at each event. Writes the trace atomically; prints a summary.
    """
    from symbolctl.cli import display
    from symbolctl.files import check_outputs
    from symbolctl.formats.trace import write_trace
    from symbolctl.grounding import ground as grounding

    cfg = _load_config(config)
    if fmt not in ("jsonl", "mcap"):
        raise typer.BadParameter(f"unknown format {fmt!r}; jsonl or mcap", param_hint="--format")
    if len(inputs) == 1 and inputs[0].suffix.lower() in (".yaml", ".yml"):
        from symbolctl.planning.problem import type_atoms

        state = grounding.ground_scene(inputs[0], cfg)
        atoms = sorted(state | type_atoms(cfg))
        if as_json:
            print_json({"scene": str(inputs[0]), "atoms": [list(a) for a in atoms]})
        else:
            for atom in atoms:
                typer.echo(f"{atom[0]}({','.join(atom[1:])})")
        return
    if output is None:
        output = inputs[0].with_suffix(".jsonl" if fmt == "jsonl" else ".symbols.mcap")
    check_outputs([output], [*inputs, config])
    pose_frames = {}
    for spec in pose_frame or []:
        topic, sep, frame = spec.partition("=")
        if not sep or not topic or not frame:
            raise typer.BadParameter(f"{spec!r}: expected TOPIC=FRAME", param_hint="--pose-frame")
        pose_frames[topic] = frame
    total = sum(p.stat().st_size for p in inputs if p.exists())
    options = {} if min_dwell is None else {"min_dwell": min_dwell}
    with display.progress_bar(f"grounding {inputs[0].name}", max(total, 1)) as advance:
        done = [0]

        def progress(read: int, _total: int) -> None:
            advance(read - done[0])
            done[0] = read

        tr = grounding.ground_log(inputs, cfg, topics=topics or None, start=start, end=end, rate_hz=rate,
                                  interpolate=interpolate, events_topic=events_topic, skip_bad=skip_bad,
                                  recover=recover, pose_frames=pose_frames or None, progress=progress, **options)
    write_trace(tr, output, format=fmt)
    summary = {"output": str(output), **tr.summary()}
    if summary.get("renormalised_quaternions"):
        typer.echo(f"warning: {summary['renormalised_quaternions']} quaternions were not unit length "
                   "and were normalised", err=True)
    if summary.get("truncated"):
        typer.echo(f"warning: {summary['truncated']}", err=True)
    if as_json:
        print_json(summary)
        return
    out = display.console()
    out.print(f"wrote {output}: {summary['records']} records, {summary['state_changes']} state changes, "
              f"{summary['events']} events over {summary['duration_s']:.2f} s")
    if summary["entities_never_seen"]:
        out.print(f"entities never seen: {', '.join(summary['entities_never_seen'])}")


def _load_config(path: Path):
    from symbolctl.config import load_config

    return load_config(path)


def _read_traces(paths: list[Path], config) -> list:
    """Traces from .jsonl files, or grounded on the fly from .mcap logs, all made with `config`."""
    from symbolctl.formats import trace
    from symbolctl.formats.trace import check_trace_config
    from symbolctl.grounding import ground as grounding

    traces = []
    for path in paths:
        if path.suffix.lower() == ".mcap":
            traces.append(grounding.ground_log([path], config))
        else:
            tr = trace.read_trace(path)
            check_trace_config(tr, config, path)
            traces.append(tr)
    return traces


def _example_labels(config, examples_path: Path | None, relation) -> dict[str, str]:
    """predicate name → example names, for the relation's symbols (to label graph nodes)."""
    if examples_path is None:
        return {}
    from symbolctl.tuning.report import evaluate_relation, load_examples

    mine = [e for e in load_examples(examples_path, config) if e.relation == (relation.reference, relation.target)]
    report = evaluate_relation(relation, mine, config.orientation_partition, 0.0, 0.0)
    labels: dict[str, list[str]] = {}
    for ex in report.examples:
        for atom in ex.atoms:
            labels.setdefault(atom.split("(")[0], []).append(ex.name)
    return {k: " / ".join(v) for k, v in labels.items()}


@app.command(
    "learn-skill",
    epilog="Examples:\n\n"
    "  symbolctl learn-skill demos/out/*.jsonl --config configs/machine_tending.yaml\n\n"
    "  symbolctl learn-skill new_demo.mcap --config configs/machine_tending.yaml "
    "--library domains/machine_tending --graph graph.png --examples configs/machine_tending.examples.yaml",
)
def learn_skill_command(
    traces: list[Path] = typer.Argument(..., help="Traces (.jsonl from `symbolctl ground`) or MCAP logs."),
    config: Path = typer.Option(..., "--config", "-c", help="The relations config the traces were grounded with."),
    task: str | None = typer.Option(None, "--task", help="PDDL domain name (default: the config's name)."),
    out: Path | None = typer.Option(None, "--out", "-o", help="Where to write skills.yaml and domain.pddl "
                                       "(default: domains/<task>, or the --library directory)."),
    library: Path | None = typer.Option(None, "--library", help="An existing library to add the skills to."),
    segmenter: str = typer.Option("events", "--segmenter", help="How to cut traces into skills: events "
                                  "(start/stop) or rests (states held still)."),
    rest_s: float = typer.Option(2.0, "--rest-s", help="--segmenter rests: how long a state must hold (s)."),
    replace_name: str | None = typer.Option(None, "--replace", help="Replace this skill of the library with "
                                               "the one learnt (one demonstration)."),
    problem_scene: Path | None = typer.Option(None, "--problem", help="Also write problem.pddl from this "
                                                 "scene (.yaml scene, .jsonl trace or .mcap log)..."),
    goal: Path | None = typer.Option(None, "--goal", help="...and this goal file (YAML)."),
    graph: Path | None = typer.Option(None, "--graph", help="Draw the skill graph (Fig. 7): FILE.png or FILE.dot."),
    graph_relation: str | None = typer.Option(None, "--graph-relation", help="REF,TARGET of the graph "
                                                 "(default: the first relation with orientation bins)."),
    examples: Path | None = typer.Option(None, "--examples", help="Tuning examples: label graph nodes."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Segment traces into skills, learn each skill's PDDL action model, write the library.

    Each demonstration (start/stop events) gives one action: preconditions and effects from the
    symbolic states at its start and stop (the paper's Fig. 8), and waypoints stored relative to
    the entity they depend on. Writes DIR/skills.yaml and DIR/domain.pddl; nothing on an error.
    """
    from symbolctl.cli import display
    from symbolctl.errors import ConfigError, LearningError
    from symbolctl.files import check_outputs
    from symbolctl.formats import pddl
    from symbolctl.learning.learn import learn_skill
    from symbolctl.learning.segment import segment
    from symbolctl.skills import DOMAIN_FILE, SKILLS_FILE, SkillLibrary, add_skill, load_library, save_library

    if (problem_scene is None) != (goal is None):
        raise typer.BadParameter("--problem and --goal go together", param_hint="--problem/--goal")
    cfg = _load_config(config)
    if library is not None:
        lib = load_library(library)
        if lib.config_hash != cfg.hash:
            raise ConfigError(f"{library}: the library was learnt with config {lib.config_name!r} "
                              f"(hash {lib.config_hash}), not {cfg.name!r} (hash {cfg.hash})")
    else:
        lib = SkillLibrary(task=task or cfg.name, config_name=cfg.name, config_hash=cfg.hash,
                           constants=(cfg.world.name,))
    out_dir = out or library or Path("domains") / lib.task
    problem_path = out_dir / "problem.pddl" if problem_scene is not None else None
    check_outputs([out_dir / SKILLS_FILE, out_dir / DOMAIN_FILE, problem_path, graph],
                  [*traces, config, examples, problem_scene, goal], directories=[out_dir])
    learnt = []
    for tr in _read_traces(traces, cfg):
        for seg in segment(tr, segmenter, rest_s=rest_s):
            learnt.append(learn_skill(seg, cfg))
    if replace_name is not None and len(learnt) != 1:
        raise LearningError(f"--replace {replace_name} needs exactly one demonstration, got {len(learnt)}")
    rows = []
    for skill in learnt:
        outcome = add_skill(lib, skill, replace_name)
        rows.append({"skill": skill.name, "outcome": outcome, "parameters": list(skill.demonstrated_with),
                     "precondition": len(skill.action.precondition), "add": len(skill.action.add),
                     "delete": len(skill.action.delete), "waypoints": len(skill.waypoints),
                     "source": skill.demonstrations[0]["source"]})
    domain = lib.domain()
    pddl.domain_pddl(domain)  # validates before anything is written
    problem_text = None
    if problem_scene is not None and goal is not None:
        from symbolctl.grounding.initial_state import initial_scene
        from symbolctl.planning.problem import build_problem, load_goal

        state, _ = initial_scene(problem_scene, cfg)
        problem_text = pddl.problem_pddl(build_problem(domain, cfg, state, load_goal(goal, cfg)), domain)
    graph_obj = None
    if graph is not None:
        from symbolctl.planning.skillgraph import default_relation, find_relation, skill_graph

        if graph.suffix.lower() not in (".png", ".dot"):
            raise typer.BadParameter("the graph is FILE.png or FILE.dot", param_hint="--graph")
        relation = find_relation(cfg, graph_relation) if graph_relation else default_relation(cfg)
        graph_obj = skill_graph(lib, cfg, relation, _example_labels(cfg, examples, relation))
    also: dict[Path, Any] = {}  # written with the library, all or nothing
    if problem_path is not None and problem_text is not None:
        also[problem_path] = problem_text
    if graph_obj is not None and graph is not None:
        from symbolctl.planning.skillgraph import plot_skill_graph, to_dot

        drawn = graph_obj
        also[graph] = to_dot(drawn) if graph.suffix.lower() == ".dot" else (lambda tmp: plot_skill_graph(drawn, tmp))
    written = [str(p) for p in (*save_library(lib, out_dir, also), *also)]
    if as_json:
        print_json({"skills": rows, "library_size": len(lib.skills), "written": written,
                    "graph_components": None if graph_obj is None else graph_obj.components(),
                    "graph_stuck": None if graph_obj is None else graph_obj.stuck()})
        return
    out_console = display.console()
    display.print_rows(out_console, rows, ["skill", "outcome", "parameters", "precondition", "add", "delete",
                                           "waypoints", "source"])
    out_console.print(f"library: {len(lib.skills)} skills; wrote {', '.join(written)}")
    if graph_obj is not None:
        def names(nodes: Any) -> str:
            return ", ".join(graph_obj.labels.get(n, n) for n in nodes)

        groups = graph_obj.components()
        if len(groups) > 1:
            out_console.print(f"the skill graph has {len(groups)} disconnected parts: "
                              + " | ".join(names(g) for g in groups))
        if graph_obj.stuck():
            out_console.print(f"no skill sequence leads from {names(graph_obj.stuck())} to "
                              f"{names(sorted(graph_obj.highlight))}: teach a skill that bridges them")


@app.command(
    "plan",
    epilog="Examples:\n\n"
    "  symbolctl plan scene.yaml --library domains/machine_tending --goal configs/machine_tending.goal.yaml "
    "-c configs/machine_tending.yaml -o plan.yaml\n\n"
    "  symbolctl plan run.mcap --at 12.5 --library domains/machine_tending --goal goal.yaml -c config.yaml --json\n\n"
    "  symbolctl plan scene.yaml ... --engine up:pyperplan --validate",
)
def plan_command(
    scene: Path = typer.Argument(..., help="The initial scene: a scene .yaml, a trace .jsonl (its last state) "
                                 "or an MCAP log."),
    library: Path = typer.Option(..., "--library", "-l", help="Skill library directory (skills.yaml, domain.pddl)."),
    goal: Path = typer.Option(..., "--goal", "-g", help="Goal file (YAML): predicates, or a goal scene."),
    config: Path = typer.Option(..., "--config", "-c", help="The relations config."),
    output: Path = typer.Option(Path("plan.yaml"), "--output", "-o", help="The waypoint plan; its problem "
                                "file is written beside it, named after it (plan.yaml: plan.problem.pddl)."),
    at: float | None = typer.Option(None, "--at", help="MCAP scene: seconds from its start (default: its end)."),
    alias: str | None = typer.Option(None, "--alias", help="Fast Downward alias (default seq-opt-lmcut: "
                                        "A* with LM-cut, optimal)."),
    search: str | None = typer.Option(None, "--search", help="A raw Fast Downward --search string."),
    translator: str = typer.Option("fast-downward", "--translator", help="fast-downward (its translator, "
                                   "in-process) or direct (symbolctl's SAS writer for its STRIPS subset: "
                                   "faster, same plans)."),
    invariant_candidates: int = typer.Option(1000, "--invariant-candidates", min=0, help="Fast Downward translator: "
                                             "--invariant-generation-max-candidates (its default, 100000, can "
                                             "take seconds on big libraries)."),
    engine: str | None = typer.Option(None, "--engine", help="up:NAME runs a unified-planning engine instead."),
    translate_time_limit: float | None = typer.Option(None, "--translate-time-limit", help="Seconds."),
    search_time_limit: float | None = typer.Option(None, "--search-time-limit", help="Seconds."),
    memory_limit: int | None = typer.Option(None, "--memory-limit", help="MiB for the search."),
    validate: bool = typer.Option(False, "--validate", help="Check the plan with unified-planning's validator."),
    as_json: bool = typer.Option(False, "--json", help="Print a summary as JSON."),
) -> None:
    """Plan with Fast Downward from a scene to a goal, and write the waypoint plan for the arm.

    Exit 0 with a plan, 3 when the goal cannot be reached (with a diagnosis: which goal
    predicates no skill reaches, and which groups of symbols no skill connects), 2 on errors.
    """
    import dataclasses
    import time

    t_start = time.perf_counter()
    from symbolctl.errors import NoPlanError
    from symbolctl.files import check_outputs
    from symbolctl.formats import pddl
    from symbolctl.grounding.initial_state import initial_scene
    from symbolctl.planning.problem import load_goal
    from symbolctl.planning.waypoints import TaskPlanner, problem_path_of, waypoint_plan, write_plan
    from symbolctl.skills import DOMAIN_FILE, SKILLS_FILE, load_library

    problem_path = problem_path_of(output)
    check_outputs([output, problem_path], [scene, goal, config, library / SKILLS_FILE, library / DOMAIN_FILE, library])
    cfg = _load_config(config)
    lib = load_library(library)
    options = {"alias": alias, "search": search, "translator": translator, "invariant_candidates": invariant_candidates,
               "translate_time_limit": translate_time_limit,
               "search_time_limit": search_time_limit, "memory_limit_mb": memory_limit}
    planner = TaskPlanner(lib, cfg, **{k: v for k, v in options.items() if v is not None})
    state, poses = initial_scene(scene, cfg, at)
    goal_atoms = load_goal(goal, cfg)
    try:
        problem = planner.problem(state, goal_atoms)
        problem_text = pddl.problem_pddl(problem, planner.domain)
        if engine is not None:
            from symbolctl.planning.engines import engine_for
            from symbolctl.planning.waypoints import respell

            run_engine, engine_name = engine_for(engine)
            result = run_engine(planner.planner.domain_text, problem_text, engine_name, timeout=search_time_limit)
            result = dataclasses.replace(result, actions=respell(result.actions, planner.domain, problem.objects))
        else:
            result = planner.planner.plan_problem(problem)
    except NoPlanError as exc:
        reason = str(exc) if str(exc).startswith("no plan") else f"no plan: {exc}"
        lines = [line for line in planner.diagnose(state, goal_atoms).describe() if line not in reason]
        if as_json:
            print_json({"plan": None, "reason": reason, "diagnosis": lines})
        else:
            for line in [reason, *lines]:
                typer.echo(line, err=True)
        raise typer.Exit(NoPlanError.exit_code) from None
    validation = None
    if validate:
        from symbolctl.planning.engines import validate_plan

        ok, reason = validate_plan(planner.planner.domain_text, problem_text, result.actions)
        validation = {"valid": ok, "reason": reason}
    document = waypoint_plan(planner, result, state, goal_atoms, poses, library_path=str(library))
    write_plan(document, output, problem_text)
    total_ms = (time.perf_counter() - t_start) * 1e3
    summary = {"plan_length": result.length, "optimal": result.optimal, "planner": result.planner,
               "planner_ms": round(result.translate_ms + result.search_ms, 3), "total_ms": round(total_ms, 1),
               "actions": document["actions"], "output": str(output), "problem": str(problem_path),
               "validation": validation}
    if as_json:
        print_json(summary)
    else:
        from symbolctl.cli import display

        out = display.console()
        for i, action in enumerate(document["actions"], 1):
            out.print(f"{i:3d}. {action}")
        out.print(f"{result.length} steps ({'optimal' if result.optimal else 'not proven optimal'}, "
                  f"{result.planner}), planner {summary['planner_ms']:.1f} ms; wrote {output} and {problem_path}")
        if validation is not None:
            out.print("validated by unified-planning" if validation["valid"] else f"INVALID: {validation['reason']}")
    if validation is not None and not validation["valid"]:
        raise typer.Exit(1)


@app.command(
    "replay",
    epilog="Examples:\n\n"
    "  symbolctl replay plan.yaml -c configs/machine_tending.yaml --record run.mcap --snapshots shots/\n\n"
    "  symbolctl replay plan.yaml -c configs/machine_tending.yaml --perturb '1:workpiece=Pose 3' --json\n\n"
    "  symbolctl replay plan.yaml -c configs/machine_tending.yaml --robot ~/mujoco_menagerie/universal_robots_ur5e/"
    "ur5e.xml --tcp-site attachment_site",
)
def replay_command(
    plan: Path = typer.Argument(..., help="The waypoint plan (plan.yaml from `symbolctl plan`)."),
    config: Path = typer.Option(..., "--config", "-c", help="The relations config."),
    library: Path | None = typer.Option(None, "--library", "-l", help="Skill library (default: the plan's)."),
    cell: Path | None = typer.Option(None, "--cell", help="The simulated cell (default: the machine-tending cell "
                                     "shipped with symbolctl).", show_default=False),
    robot: Path | None = typer.Option(None, "--robot", help="Another MJCF arm (root at the world origin)."),
    tcp_site: str | None = typer.Option(None, "--tcp-site", help="The TCP site of --robot."),
    perturb: list[str] | None = typer.Option(None, "--perturb", help="K:workpiece=POSE or K:door=open|closed: "
                                                "a disturbance after step K (repeatable)."),
    record: Path | None = typer.Option(None, "--record", help="Record the run as ROS 2 /tf MCAP."),
    snapshots: Path | None = typer.Option(None, "--snapshots", help="Write a PNG after each step here."),
    max_replans: int = typer.Option(5, "--max-replans", min=0, help="How many times to replan at most."),
    seed: int = typer.Option(0, "--seed", help="Seed of the camera noise and the IK restarts."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Execute a plan on the simulated arm, checking the world after each skill and replanning.

    After every skill the scene is observed and grounded; on a mismatch with the state the plan
    expected, the planner plans again from what is observed. Exit 0 only when the goal state is
    observed at the end, 1 when it is not.
    """
    import dataclasses

    from symbolctl.cli import display
    from symbolctl.files import check_outputs
    from symbolctl.planning.waypoints import TaskPlanner, read_plan
    from symbolctl.replay import Perturbation, check_plan, replay, set_up_scene
    from symbolctl.sim import Simulator, TfRecorder
    from symbolctl.sim.cell import default_cell_path
    from symbolctl.skills import DOMAIN_FILE, SKILLS_FILE, load_library

    cell = cell or default_cell_path()
    cfg = _load_config(config)
    waypoint_plan = read_plan(plan)
    lib_dir = library or (Path(waypoint_plan.library) if waypoint_plan.library else None)
    if lib_dir is None:
        raise typer.BadParameter("the plan names no library: give --library", param_hint="--library")
    check_outputs([record], [plan, config, cell, robot, lib_dir / SKILLS_FILE, lib_dir / DOMAIN_FILE, lib_dir],
                  directories=[snapshots])
    planner = TaskPlanner(load_library(lib_dir), cfg)
    check_plan(waypoint_plan, planner)
    perturbations = [Perturbation.parse(p) for p in perturb or []]
    sim = Simulator.from_cell(cell, robot=robot, tcp_site=tcp_site, seed=seed)
    poses = waypoint_plan.initial_poses()
    if poses is not None:
        set_up_scene(sim, cfg, poses)
    err = display.console(stderr=True)
    say = (lambda text: err.print(text)) if not as_json and err.is_terminal else None
    try:
        if record is not None:
            with TfRecorder(record) as recorder:
                sim.recorder = recorder
                result = replay(planner, sim, waypoint_plan.actions, waypoint_plan.goal, perturbations=perturbations,
                                max_replans=max_replans, snapshots=snapshots, progress=say)
                sim.recorder = None
        else:
            result = replay(planner, sim, waypoint_plan.actions, waypoint_plan.goal, perturbations=perturbations,
                            max_replans=max_replans, snapshots=snapshots, progress=say)
    finally:
        sim.close()
    if as_json:
        print_json({**result.to_dict(), "record": None if record is None else str(record)})
    else:
        out = display.console()
        display.print_rows(out, [dataclasses.asdict(s) for s in result.steps],
                           ["index", "skill", "arguments", "outcome", "planner_ms", "note"])
        verdict = "goal reached" if result.success else "goal NOT reached"
        out.print(f"{verdict} after {len([s for s in result.steps if s.skill != '(replan)'])} steps, "
                  f"{result.replans} replans, {result.seconds:.1f} s")
        if result.snapshot_note:
            out.print(result.snapshot_note)
        elif result.snapshots:
            out.print(f"{len(result.snapshots)} snapshots in {snapshots}")
        if record is not None:
            out.print(f"recorded {record}")
    if not result.success:
        raise typer.Exit(1)


MAX_ERROR_CHARS = 300  # an error line longer than this keeps its start and its end around an ellipsis


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that the atomic writers remove their temp files on the way out.

    A BaseException, as KeyboardInterrupt is, so that no `except Exception` in between swallows it.
    """


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated()


def one_line(text: str, limit: int = MAX_ERROR_CHARS) -> str:
    """`text` as one printable line of at most `limit` characters.

    Line breaks and other white space become single spaces, control and format characters (a NUL
    byte, an ANSI escape) are shown escaped, and a long text keeps its start (the file, the
    problem) and its end around an ellipsis.
    """
    import unicodedata

    text = " ".join(text.split())
    if any(unicodedata.category(ch) in ("Cc", "Cf") for ch in text):
        text = "".join(ch.encode("unicode_escape").decode("ascii") if unicodedata.category(ch) in ("Cc", "Cf")
                       else ch for ch in text)
    if len(text) > limit:
        head = limit * 2 // 3
        text = text[:head] + "…" + text[len(text) - (limit - head - 1):]
    return text


def main(argv: list[str] | None = None) -> None:
    """Console entry point: run the app, turning every error into one line and an exit code.

    Exit codes: a library error's own (2 for bad input, 3 for no plan), 2 for any other failure
    (1 is a negative verdict, never a crash), 130 on Ctrl-C, 143 on SIGTERM.
    """
    import signal
    import threading

    args = sys.argv[1:] if argv is None else argv
    debug = "--debug" in args
    # signal handlers can only be set from the main thread (an embedding program may call main elsewhere)
    handles_sigterm = threading.current_thread() is threading.main_thread()
    previous_sigterm = signal.signal(signal.SIGTERM, _raise_terminated) if handles_sigterm else None
    try:
        result = app(args=args, prog_name="symbolctl", standalone_mode=False)
        if isinstance(result, int) and result:  # typer.Exit(code) returns here without standalone mode
            sys.exit(result)
    except SymbolctlError as exc:
        if debug:
            raise
        typer.echo(one_line(f"error: {exc}"), err=True)
        sys.exit(exc.exit_code)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        typer.echo("aborted", err=True)
        sys.exit(130)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except Terminated:
        typer.echo("terminated", err=True)
        sys.exit(128 + signal.SIGTERM)
    except typer.TyperException as exc:  # usage errors: unknown option, missing argument
        exc.message = one_line(exc.message)
        show = getattr(exc, "show", None)
        if show is not None:
            show()
        else:
            typer.echo(f"error: {exc.message}", err=True)
        sys.exit(getattr(exc, "exit_code", 2))
    except Exception as exc:
        if debug:
            raise
        hint = " (run with --debug for the traceback)"
        typer.echo(one_line(f"error: {type(exc).__name__}: {exc}", MAX_ERROR_CHARS - len(hint)) + hint, err=True)
        sys.exit(2)
    finally:
        if handles_sigterm:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous_sigterm is None else previous_sigterm)
