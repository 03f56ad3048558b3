"""The `symbolctl` command line: parses options, calls the library, prints results.

Library errors (`symbolctl.errors`) are caught once, in `main`, and shown as one line with a
non-zero exit code; `--debug` shows the traceback instead.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Optional

import typer

from symbolctl import __version__
from symbolctl.errors import NotBuiltError, SymbolctlError

app = typer.Typer(
    name="symbolctl",
    help="Teach a robot arm skills by demonstration: symbols, PDDL skills, plans, replay.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

_state: dict[str, bool] = {"debug": False}


def _version(value: bool) -> None:
    if value:
        typer.echo(f"symbolctl {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks instead of one-line errors."),
    version: Optional[bool] = typer.Option(None, "--version", callback=_version, is_eager=True,
                                           help="Print the version and exit."),
) -> None:
    _state["debug"] = debug


def print_json(data: Any) -> None:
    typer.echo(json.dumps(data, indent=2, sort_keys=False))


def _not_built(command: str, issue: str) -> None:
    raise NotBuiltError(f"'symbolctl {command}' is not built yet ({issue})")


@app.command(
    "evaluate-partition",
    epilog="Examples:\n\n"
    "  symbolctl evaluate-partition configs/machine_tending.yaml --examples configs/machine_tending.examples.yaml\n\n"
    "  symbolctl evaluate-partition --uniformity --samples 10000000 --partition cubochoric --json",
)
def evaluate_partition_command(
    config: Optional[Path] = typer.Argument(None, help="Relations config (YAML) to report on.", show_default=False),
    examples: Optional[Path] = typer.Option(None, "--examples", help="Labelled example scenes (YAML)."),
    tolerance_mm: float = typer.Option(2.0, "--tolerance-mm", help="Warn when an example is closer to a "
                                       "position bin boundary than this."),
    tolerance_deg: float = typer.Option(2.0, "--tolerance-deg", help="Warn when an example is closer to an "
                                        "orientation bin boundary (or to the 180 deg flip) than this."),
    uniformity: bool = typer.Option(False, "--uniformity", help="Run the paper's Table 2 protocol instead: "
                                    "activation counts of Haar-random rotations."),
    bins: int = typer.Option(100, "--bins", min=1, help="--uniformity: bins per axis (100 = 10^6 symbols)."),
    samples: int = typer.Option(10**8, "--samples", min=1, help="--uniformity: number of random rotations."),
    partition: Optional[list[str]] = typer.Option(None, "--partition", help="--uniformity: partition to "
                                                  "evaluate (repeatable; default all five)."),
    seed: int = typer.Option(0, "--seed", help="--uniformity: random seed."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write a PNG: the partition with the examples, "
                                        "or with --uniformity the activation histograms."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Is a partition fine enough? The tuning report of a config, or the uniformity of a partition.

    With CONFIG: per relation the symbols and bin boundaries; with --examples the symbol each
    labelled example activates, labels that share a symbol (errors), margins to the nearest bin
    boundary and to the 180 deg flip, and the suggested bin count. Exit 1 on a tuning error.
    With --uniformity: the paper's Table 2 (std of activation counts; lower is more uniform).
    """
    from symbolctl import display

    if uniformity:
        from symbolctl.partitions import PARTITIONS, get_partition
        from symbolctl.uniformity import evaluate_uniformity

        names = partition or list(PARTITIONS)
        for name in names:
            try:
                get_partition(name)
            except ValueError as exc:
                raise typer.BadParameter(str(exc), param_hint="--partition") from None
        with display.progress_bar(f"{samples:,} rotations x {len(names)} partitions", samples) as advance:
            results = evaluate_uniformity(names, bins=bins, samples=samples, seed=seed, progress=advance,
                                          keep_counts=plot is not None)
        if plot is not None:
            from symbolctl.uniformity import plot_uniformity

            plot_uniformity(results, plot)
        if as_json:
            print_json([r.to_dict() for r in results])
        else:
            display.print_uniformity(results, display.console())
        return

    if config is None:
        raise typer.BadParameter("give a CONFIG file, or --uniformity", param_hint="CONFIG")
    from symbolctl.config import load_config
    from symbolctl.tuning import load_examples, tuning_report

    cfg = load_config(config)
    example_list = load_examples(examples, cfg) if examples is not None else []
    report = tuning_report(cfg, example_list, tolerance_mm=tolerance_mm, tolerance_deg=tolerance_deg)
    if plot is not None:
        if not example_list:
            raise typer.BadParameter("--plot needs --examples", param_hint="--plot")
        from symbolctl.plots import plot_tuning

        plot_tuning(cfg, example_list, plot)
    if as_json:
        print_json(report.to_dict())
    else:
        display.print_tuning_report(report, display.console())
    if report.errors:
        raise typer.Exit(1)


@app.command("ground")
def ground_command() -> None:
    """Ground MCAP pose logs or scene files into symbolic state traces (not built yet)."""
    _not_built("ground", "see the ground issue")


@app.command("learn-skill")
def learn_skill_command() -> None:
    """Segment traces into skills and learn their PDDL action models (not built yet)."""
    _not_built("learn-skill", "see the learn-skill issue")


@app.command("plan")
def plan_command() -> None:
    """Plan with Fast Downward and write a waypoint plan (not built yet)."""
    _not_built("plan", "see the plan issue")


@app.command("replay")
def replay_command() -> None:
    """Replay a waypoint plan on the simulated arm (not built yet)."""
    _not_built("replay", "see the replay issue")


def main(argv: list[str] | None = None) -> None:
    """Console entry point: run the app, turning library errors into one line and an exit code."""
    args = sys.argv[1:] if argv is None else argv
    debug = "--debug" in args
    try:
        result = app(args=args, prog_name="symbolctl", standalone_mode=False)
        if isinstance(result, int) and result:  # typer.Exit(code) returns here without standalone mode
            sys.exit(result)
    except SymbolctlError as exc:
        if debug:
            raise
        typer.echo(f"error: {exc}", err=True)
        sys.exit(exc.exit_code)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        typer.echo("aborted", err=True)
        sys.exit(130)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except typer.TyperException as exc:  # usage errors: unknown option, missing argument
        show = getattr(exc, "show", None)
        if show is not None:
            show()
        else:
            typer.echo(f"error: {exc}", err=True)
        sys.exit(getattr(exc, "exit_code", 2))
    except Exception as exc:
        if debug:
            raise
        typer.echo(f"error: {type(exc).__name__}: {exc} (run with --debug for the traceback)", err=True)
        sys.exit(1)
