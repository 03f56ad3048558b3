"""`symbolctl learn-skill`: segment traces into skills, learn their PDDL models, write the library."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

NAME = "learn-skill"
EPILOG = ("Examples:\n\n"
          "  symbolctl learn-skill demos/out/*.jsonl --config configs/machine_tending.yaml\n\n"
          "  symbolctl learn-skill new_demo.mcap --config configs/machine_tending.yaml "
          "--library domains/machine_tending --graph graph.png --examples configs/machine_tending.examples.yaml\n\n"
          "  symbolctl learn-skill demo_without_events.mcap -c configs/machine_tending.yaml --name reorient_p6_p0")


def command(
    traces: Annotated[list[Path], typer.Argument(help="Traces (.jsonl from `symbolctl ground`) or pose logs "
                                                 "(MCAP, ROS 1 .bag, ROS 2 bag directory or .db3).")],
    config: Annotated[Path, typer.Option("--config", "-c", help="The relations config the traces were "
                                         "grounded with.")],
    task: Annotated[str | None, typer.Option("--task", help="PDDL domain name (default: the config's "
                                             "name).")] = None,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Where to write skills.yaml and domain.pddl "
                                             "(default: domains/<task>, or the --library directory).")] = None,
    library: Annotated[Path | None, typer.Option("--library", help="An existing library to add the skills "
                                                 "to.")] = None,
    segmenter: Annotated[str | None, typer.Option("--segmenter", help="How to cut traces into skills: events "
                                                  "(start/stop), kinematic (the TCP's rests at its scan pose; "
                                                  "the default without start/stop events) or rests (states "
                                                  "held still).")] = None,
    rest_s: Annotated[float | None, typer.Option("--rest-s", help="How long a rest lasts (s): the TCP still "
                                                 "(kinematic, default 0.2) or a state held (rests, default "
                                                 "2).")] = None,
    scan_pose: Annotated[str | None, typer.Option("--scan-pose", metavar="POSE", help="kinematic: the TCP's scan "
                                                  "pose, X,Y,Z or X,Y,Z,QX,QY,QZ,QW in the world frame (default: "
                                                  "where it rests most).")] = None,
    name: Annotated[str | None, typer.Option("--name", metavar="SKILL", help="The skill name of demonstrations "
                                             "without a start event (default: derived from the effects).")] = None,
    arguments: Annotated[str | None, typer.Option("--arguments", metavar="ENTITY,...", help="The skill's first "
                                                  "parameters, in order, for demonstrations without a start event "
                                                  "(a start event names them: `start stack blk2 blk1`).")] = None,
    replace_name: Annotated[str | None, typer.Option("--replace", metavar="SKILL", help="Replace this skill of the "
                                                     "library with the one learnt (one demonstration).")] = None,
    problem_scene: Annotated[Path | None, typer.Option("--problem", help="Also write problem.pddl from this "
                                                       "scene (.yaml scene, .jsonl trace or pose log)...")] = None,
    goal: Annotated[Path | None, typer.Option("--goal", help="...and this goal file (YAML).")] = None,
    graph: Annotated[Path | None, typer.Option("--graph", help="Draw the skill graph (Fig. 7): FILE.png or "
                                               "FILE.dot.")] = None,
    graph_relation: Annotated[str | None, typer.Option("--graph-relation", metavar="REF,TARGET", help="The "
                                                       "relation of the graph (default: the one with the most skill "
                                                       "arcs; ties to the first with orientation bins).")] = None,
    examples: Annotated[Path | None, typer.Option("--examples", help="Tuning examples: label graph "
                                                  "nodes.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Segment traces into skills, learn each skill's PDDL action model, write the library.

    Each demonstration (between start/stop events, or between the TCP's rests at its scan pose in
    a trace without them) gives one action: preconditions and effects from the symbolic states at
    its start and stop (the paper's Fig. 8), and waypoints stored relative to the entity they
    depend on. Writes DIR/skills.yaml and DIR/domain.pddl; nothing on an error.
    """
    from symbolctl.cli import display
    from symbolctl.commands.learn import learn
    from symbolctl.errors import OptionError
    from symbolctl.formats.config import load_config

    try:
        scan = None if scan_pose is None else [float(v) for v in scan_pose.split(",")]
    except ValueError:
        raise typer.BadParameter(f"{scan_pose!r}: expected X,Y,Z or X,Y,Z,QX,QY,QZ,QW",
                                 param_hint="--scan-pose") from None
    try:
        result = learn(traces, load_config(config), library=library, out=out, task=task, segmenter=segmenter,
                       rest_s=rest_s, scan_pose=scan, name=name,
                       arguments=None if arguments is None else [a.strip() for a in arguments.split(",")],
                       replace_name=replace_name, problem_scene=problem_scene,
                       goal=goal, graph=graph, graph_relation=graph_relation, examples=examples)
    except OptionError as exc:
        raise typer.BadParameter(str(exc), param_hint=exc.option) from None
    if as_json:
        display.print_json(result.to_dict())
        return
    out_console = display.console()
    display.print_rows(out_console, result.to_dict()["skills"], ["skill", "outcome", "parameters", "precondition",
                                                                 "add", "delete", "waypoints", "source"])
    out_console.print(f"library: {display.plural(len(result.library.skills), 'skill')}; "
                      f"wrote {', '.join(result.written)}")
    for line in result.graph_findings():
        out_console.print(line)
