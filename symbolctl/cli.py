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
        app(args=args, prog_name="symbolctl", standalone_mode=False)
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
