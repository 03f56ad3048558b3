"""`symbolctl sim`: the simulated cell. `sim record` turns demonstration scripts into MCAP recordings."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

NAME = "sim"
app = typer.Typer(name=NAME, help="The simulated cell: record scripted demonstrations.", no_args_is_help=True,
                  context_settings={"help_option_names": ["-h", "--help"]}, rich_markup_mode=None)

RECORD_EPILOG = ("Examples:\n\n"
                 "  symbolctl sim record demos/kitting/scripts/move_wp1_a1_b1.yaml --cell demos/kitting/cell.yaml "
                 "-o move.mcap\n\n"
                 "  symbolctl sim record demos/machine_tending/scripts/*.yaml -o out/demos --json\n\n"
                 "  symbolctl sim record script.yaml -o demo.mcap --seed 3 --robot ur5e.xml --tcp-site attachment_site")


@app.command("record", epilog=RECORD_EPILOG)
def record_command(
    scripts: Annotated[list[Path], typer.Argument(help="Demonstration scripts (YAML, version 1).")],
    output: Annotated[Path, typer.Option("--output", "-o", help="The MCAP; with several scripts a directory "
                                         "that gets <script name>.mcap each.")],
    cell: Annotated[Path | None, typer.Option("--cell", help="The cell (default: the machine-tending cell "
                                              "shipped with symbolctl).", show_default=False)] = None,
    seed: Annotated[int | None, typer.Option("--seed", min=0, help="Seed of the camera noise and the IK restarts "
                                             "(default: each script's own, else 0).")] = None,
    robot: Annotated[Path | None, typer.Option("--robot", help="Another MJCF arm (root at the world "
                                               "origin).")] = None,
    tcp_site: Annotated[str | None, typer.Option("--tcp-site", help="The TCP site of --robot.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Record demonstration scripts on the simulated arm, as a real recording: ROS 2 /tf, /tf_static and
    /demo/events, with the camera's noise.

    A script arranges the cell and lists segments (a skill name and its steps: TCP waypoints relative to
    the cell's frames, grasp, release, wait, scan_pose). Every script is checked before anything is
    recorded; an unknown frame or an unreachable waypoint is an error naming the script's line, and
    nothing is written. The same script and seed give a byte-identical file.
    """
    import dataclasses

    from symbolctl.cli import display
    from symbolctl.sim.cell import default_cell_path
    from symbolctl.sim.script import record_scripts

    done = record_scripts(scripts, output, cell or default_cell_path(), robot=robot, tcp_site=tcp_site, seed=seed)
    if as_json:
        display.print_json({"recordings": [dataclasses.asdict(r) for r in done]})
        return
    out = display.console()
    for r in done:
        out.print(f"recorded {r.output}: {', '.join(r.skills)} ({r.duration_s:.1f} s simulated, "
                  f"{r.messages} messages, {r.bytes / 1000:.0f} kB, seed {r.seed})")
