"""`symbolctl sim`: the simulated cell. `sim record` turns demonstration scripts into MCAP recordings; `sim check`
shows how stably each object rests in each of its stable poses."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

NAME = "sim"
app = typer.Typer(name=NAME, help="The simulated cell: record scripted demonstrations, check a cell.",
                  no_args_is_help=True,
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
    from symbolctl.cli import display
    from symbolctl.commands.record import record

    result = record(scripts, output, cell, robot=robot, tcp_site=tcp_site, seed=seed)
    if as_json:
        display.print_json(result.to_dict())
        return
    out = display.console()
    for r in result.recordings:
        out.print(f"recorded {r.output}: {', '.join(r.skills)} ({r.duration_s:.1f} s simulated, "
                  f"{r.messages} messages, {r.bytes / 1000:.0f} kB, seed {r.seed})")


CHECK_EPILOG = ("Examples:\n\n"
                "  symbolctl sim check symbolctl/sim/assets/cell.yaml\n\n"
                "  symbolctl sim check demos/kitting/cell.yaml --json")


@app.command("check", epilog=CHECK_EPILOG)
def check_command(
    cell: Annotated[Path, typer.Argument(help="The cell (cell.yaml, version 2).")],
    as_json: Annotated[bool, typer.Option("--json", help="Print the margins as JSON, with each support "
                                          "polygon.")] = False,
) -> None:
    """Read and check a cell, and show each object's stable poses: the face each rests on (its support
    polygon) and how far inside it the centre of mass projects (the margin, mm).

    A given stable pose whose margin is under the object's min_stability_mm (default 2) makes the cell
    an error naming the pose and its margin (exit 2); a computed one is dropped, with a note.
    """
    from symbolctl.cli import display
    from symbolctl.commands.check_cell import check_cell

    checked = check_cell(cell)
    if as_json:
        display.print_json(checked.to_dict())
        return
    out = display.console()
    names = sorted({p.name for o in checked.objects for p in o.stable_poses}, key=_pose_order)
    rows = [{"object": o.name, **{n: "" for n in names}, **{p.name: f"{p.margin_mm:.1f}" for p in o.stable_poses}}
            for o in checked.objects]
    out.print(f"{cell}: the centre of mass's margin inside the face each stable pose rests on (mm)")
    display.print_rows(out, rows, ["object", *names])
    for o in checked.objects:
        least, count = o.least, len(o.stable_poses)
        out.print(f"{o.name}: {count} stable pose{'s' if count != 1 else ''}, the least margin "
                  f"{least.margin_mm:.1f} mm ({least.name}; min_stability_mm {o.min_stability_mm:g}); "
                  f"centre of mass {o.centre_of_mass_mm} mm ({o.centre_of_mass})")
        for note in o.notes:
            out.print(f"note: {note}", markup=False, highlight=False)


def _pose_order(name: str) -> tuple[int, str]:
    digits = "".join(ch for ch in name if ch.isdigit())
    return (int(digits) if digits else -1, name)
