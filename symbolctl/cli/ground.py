"""`symbolctl ground`: pose logs into a symbolic trace, or a scene into its state."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

NAME = "ground"
EPILOG = ("Examples:\n\n"
          "  symbolctl ground demo.mcap --config configs/machine_tending.yaml -o demo.jsonl\n\n"
          "  symbolctl ground demo.mcap -c configs/machine_tending.yaml --format mcap -o demo.symbols.mcap --json\n\n"
          "  symbolctl ground pr2.bag -c pr2.yaml --urdf pr2.urdf        # a ROS 1 bag; a ROS 2 bag directory alike\n\n"
          "  symbolctl ground scene.yaml -c configs/machine_tending.yaml")


def command(
    inputs: Annotated[list[Path], typer.Argument(help="Pose logs of one recording (in order): MCAP files, "
                                                 "ROS 1 .bag files, ROS 2 bag directories or .db3 files; or one "
                                                 "scene .yaml.")],
    config: Annotated[Path, typer.Option("--config", "-c", help="The relations config.")],
    output: Annotated[Path | None, typer.Option("--output", "-o", help="The trace file (default: the first "
                                                "input with .jsonl, or .symbols.mcap with --format mcap).")] = None,
    fmt: Annotated[str, typer.Option("--format", help="jsonl, or mcap (symbols beside the poses, for "
                                     "Foxglove).")] = "jsonl",
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Pose topics to read (repeatable; "
                                                     "default: every topic with a pose schema).")] = None,
    start: Annotated[float | None, typer.Option("--start", help="Seconds from the log's start where the trace "
                                                "starts.")] = None,
    end: Annotated[float | None, typer.Option("--end", help="Seconds from the log's start where the trace "
                                              "ends.")] = None,
    rate: Annotated[float | None, typer.Option("--rate", help="Evaluate at this rate (Hz, 1e-9 to 1e9; at most "
                                               "1,000,000 instants) instead of at every pose change.")] = None,
    interpolate: Annotated[bool, typer.Option("--interpolate", help="Linear/slerp between transform samples "
                                              "instead of holding the latest.")] = False,
    min_dwell: Annotated[float | None, typer.Option("--min-dwell", help="Seconds a symbol change must persist "
                                                    "to count (default 0.15: ~5 camera frames at 30 Hz).")] = None,
    events_topic: Annotated[str, typer.Option("--events-topic", help="Demonstration events topic.")] = "/demo/events",
    pose_frame: Annotated[list[str] | None, typer.Option("--pose-frame", help="TOPIC=FRAME: the frame a "
                                                         "PoseStamped/PoseInFrame topic places (default: the "
                                                         "topic's last segment that is not 'pose'; "
                                                         "repeatable).")] = None,
    skip_bad: Annotated[bool, typer.Option("--skip-bad", help="Skip zero or NaN quaternions instead of "
                                           "failing.")] = False,
    recover: Annotated[bool, typer.Option("--recover", help="Ground what is intact of a truncated file.")] = False,
    urdf: Annotated[Path | None, typer.Option("--urdf", help="The robot's URDF, for /joint_states (default: the "
                                              "log's /robot_description, or a URDF attached to it).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary (or the scene's state) as "
                                          "JSON.")] = False,
) -> None:
    """Ground pose logs (MCAP, ROS 1 bags, ROS 2 bags: /tf in CDR, ROS 1 or JSON; joint states with a URDF;
    Foxglove transforms) or a scene into symbolic states.

    Every relation of the config is evaluated whenever an input pose changes; changes of the
    symbolic state are kept once they persist --min-dwell seconds, with the demonstration events
    and every entity's world pose at each event (without start/stop events: every 20 ms, for
    learn-skill's kinematic segmenter). Writes the trace atomically; prints a summary.
    """
    from symbolctl.cli import display
    from symbolctl.commands.ground import ground
    from symbolctl.errors import OptionError
    from symbolctl.formats.config import load_config

    cfg = load_config(config)
    pose_frames = {}
    for spec in pose_frame or []:
        topic, sep, frame = spec.partition("=")
        if not sep or not topic or not frame:
            raise typer.BadParameter(f"{spec!r}: expected TOPIC=FRAME", param_hint="--pose-frame")
        pose_frames[topic] = frame
    try:
        result = ground(inputs, cfg, output=output, fmt=fmt, topics=topics or None, start=start, end=end,
                        rate_hz=rate, interpolate=interpolate, min_dwell=min_dwell, events_topic=events_topic,
                        pose_frames=pose_frames or None, skip_bad=skip_bad, recover=recover, urdf=urdf,
                        progress=display.progress_bar)
    except OptionError as exc:
        raise typer.BadParameter(str(exc), param_hint=exc.option) from None
    if result.atoms is not None:
        if as_json:
            display.print_json(result.to_dict())
        else:
            for atom in result.atoms:
                typer.echo(f"{atom[0]}({','.join(atom[1:])})")
        return
    for warning in result.warnings:
        typer.echo(f"warning: {warning}", err=True)
    if as_json:
        display.print_json(result.to_dict())
        return
    trace = result.trace
    out = display.console()
    out.print(f"wrote {trace.output}: {trace.records} records, {trace.state_changes} state changes, "
              f"{trace.events} events over {trace.duration_s:.2f} s")
    if trace.entities_never_seen:
        out.print(f"entities never seen: {', '.join(trace.entities_never_seen)}")
    if trace.topics_not_read:
        out.print("topics not read: " + "; ".join(f"{t} ({why})" for t, why in trace.topics_not_read.items()),
                  markup=False, highlight=False)
