"""`symbolctl replay`: execute a plan on the simulated arm, checking the world after each skill."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

NAME = "replay"
EPILOG = ("Examples:\n\n"
          "  symbolctl replay plan.yaml -c configs/machine_tending.yaml --record run.mcap --snapshots shots/\n\n"
          "  symbolctl replay plan.yaml -c configs/machine_tending.yaml --perturb '1:workpiece=Pose 3' --json\n\n"
          "  symbolctl replay plan.yaml -c configs/machine_tending.yaml --robot ~/mujoco_menagerie/"
          "universal_robots_ur5e/ur5e.xml --tcp-site attachment_site\n\n"
          "  symbolctl replay plan.yaml -c configs/machine_tending.yaml --physics   # MuJoCo's dynamics: "
          "the part carried by friction")


def command(
    plan: Annotated[Path, typer.Argument(help="The waypoint plan (plan.yaml from `symbolctl plan`).")],
    config: Annotated[Path, typer.Option("--config", "-c", help="The relations config.")],
    library: Annotated[Path | None, typer.Option("--library", "-l", help="Skill library (default: the "
                                                 "plan's).")] = None,
    cell: Annotated[Path | None, typer.Option("--cell", help="The simulated cell (default: the machine-tending "
                                              "cell shipped with symbolctl).", show_default=False)] = None,
    robot: Annotated[Path | None, typer.Option("--robot", help="Another MJCF arm (root at the world "
                                               "origin).")] = None,
    tcp_site: Annotated[str | None, typer.Option("--tcp-site", help="The TCP site of --robot.")] = None,
    perturb: Annotated[list[str] | None, typer.Option("--perturb", help="K:OBJECT=POSE[@WHERE] or "
                                                      "K:ARTICULATION=STATE, by the cell's names (e.g. "
                                                      "1:workpiece=Pose 3, 2:door=open, 1:blk3=flat@blk1): a "
                                                      "disturbance after step K (repeatable); WHERE is a frame, a "
                                                      "fixture or its box, an object or an articulation's box.")
                 ] = None,
    record: Annotated[Path | None, typer.Option("--record", help="Record the run as ROS 2 /tf MCAP.")] = None,
    snapshots: Annotated[Path | None, typer.Option("--snapshots", help="Write a PNG after each step "
                                                   "here.")] = None,
    max_replans: Annotated[int, typer.Option("--max-replans", min=0, help="How many times to replan at "
                                             "most.")] = 5,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the camera noise and the IK restarts.")] = 0,
    physics: Annotated[bool, typer.Option("--physics", help="Replay under MuJoCo's dynamics: the arm's actuators "
                                          "track the planned joint paths, the fingers hold the part by friction, "
                                          "a released part falls, the door moves on its joint (about 3x the "
                                          "time).")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Execute a plan on the simulated arm, checking the world after each skill and replanning.

    After every skill the scene is observed and grounded; on a mismatch with the state the plan
    expected, the planner plans again from what is observed. Exit 0 only when the goal state is
    observed at the end, 1 when it is not.
    """
    import dataclasses

    from symbolctl.cli import display
    from symbolctl.commands.replay import replay
    from symbolctl.formats.config import load_config

    err = display.console(stderr=True)
    say = (lambda text: err.print(text)) if not as_json and err.is_terminal else None
    result = replay(plan, load_config(config), library=library, cell=cell, robot=robot, tcp_site=tcp_site,
                    perturbations=perturb or [], record=record, snapshots=snapshots, max_replans=max_replans,
                    seed=seed, physics=physics, progress=say)
    if as_json:
        display.print_json(result.to_dict())
    else:
        out = display.console()
        # planner_ms: "-" for a step not planned again (None in --json)
        rows = [{**dataclasses.asdict(s), "planner_ms": "-" if s.planner_ms is None else s.planner_ms}
                for s in result.steps]
        display.print_rows(out, rows, ["index", "skill", "arguments", "outcome", "planner_ms", "note"])
        if result.failure:
            out.print(result.failure, markup=False, highlight=False, soft_wrap=True)
        verdict = "goal reached" if result.success else "goal NOT reached"
        steps = len([s for s in result.steps if s.skill != "(replan)"])
        out.print(f"{verdict} after {display.plural(steps, 'step')}, {display.plural(result.replans, 'replan')}, "
                  f"{result.seconds:.1f} s")
        if result.snapshot_note:
            out.print(result.snapshot_note)
        elif result.snapshots:
            out.print(f"{len(result.snapshots)} snapshots in {snapshots}")
        if record is not None:
            out.print(f"recorded {record}")
    if not result.success:
        raise typer.Exit(1)
