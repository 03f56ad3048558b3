"""The `symbolctl` command line: the app, one module per command, and `main`.

Each command parses its options, calls its function in `symbolctl.commands` and prints the result
(`display`); an `OptionError` becomes a usage error of the option it names. Library errors
(`symbolctl.errors`) are caught once, in `main`, and shown as one line with an exit code;
`--debug` shows the traceback instead.
"""

from __future__ import annotations

import sys
from typing import Annotated, Any

# numpy first: every command needs it, and imported before typer builds its app and rich its console it takes
# ~25 ms less (its typing modules allocate much, and the cyclic GC walks whatever is alive: bench_plan's
# `symbolctl plan` process: 2.01x the interpreter's floor with numpy imported later, 1.84x like this).
import numpy  # noqa: F401
import typer

from symbolctl import __version__
from symbolctl.cli import coercion, evaluate_partition, ground, learn_skill, plan, replay, sim
from symbolctl.errors import MAX_ERROR_CHARS, SymbolctlError, one_line

# typer's option values without importing pydantic, for the plain ones; False when typer's internals are not
# the ones `coercion` knows (the CLI works, slower: tests/test_speed.py fails on it)
PLAIN_COERCION = coercion.install()


def _version(value: bool) -> None:
    if value:
        typer.echo(f"symbolctl {__version__}")
        raise typer.Exit()


def _root(
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks instead of one-line errors.")] = False,
    version: Annotated[bool | None, typer.Option("--version", callback=_version, is_eager=True,
                                                 help="Print the version and exit.")] = None,
) -> None:
    """`--debug` is read by `main`, before the command runs, so it also covers errors while parsing."""


COMMANDS = (evaluate_partition, ground, learn_skill, plan, replay)
GROUPS = (sim,)  # commands with subcommands (`symbolctl sim record`): each module has NAME and a typer `app`


def _new_app(commands: tuple = COMMANDS, groups: tuple = GROUPS) -> typer.Typer:
    new = typer.Typer(
        name="symbolctl",
        help="Teach a robot arm skills by demonstration: symbols, PDDL skills, plans, replay.",
        no_args_is_help=True,
        context_settings={"help_option_names": ["-h", "--help"]},
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )
    for command in commands:
        new.command(command.NAME, epilog=command.EPILOG)(command.command)
    for group in groups:
        new.add_typer(group.app, name=group.NAME)
    new.callback()(_root)
    return new


app = _new_app()


def app_for(args: list[str]) -> typer.Typer:
    """The app with only the command `args` name, if they name one (else the whole `app`), which answers
    `args` as the whole app does: typer builds the options of every command it has before it runs one,
    and that is most of its start-up. `main` runs this one."""
    name = next((a for a in args if not a.startswith("-")), None)
    command = next((c for c in COMMANDS if c.NAME == name), None)
    group = next((g for g in GROUPS if g.NAME == name), None)
    if command is not None:
        return _new_app((command,), ())
    return app if group is None else _new_app((), (group,))


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that the atomic writers remove their temp files on the way out.

    A BaseException, as KeyboardInterrupt is, so that no `except Exception` in between swallows it.
    """


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> None:
    """Console entry point: run the app, turning every error into one line and an exit code.

    Exit codes: a library error's own (2 for bad input, 3 for no plan), 2 for any other failure
    (1 is a negative verdict, never a crash), 130 on Ctrl-C, 143 on SIGTERM.
    """
    import warnings

    args = sys.argv[1:] if argv is None else argv
    debug = "--debug" in args
    with warnings.catch_warnings():
        if not debug:
            # One line on stderr: a library's warnings (numpy's floating-point ones) never reach the user; what
            # matters is checked before use (`symbolctl.values`) and said in symbolctl's own words.
            warnings.simplefilter("ignore")
        _main(args, debug)


def _main(args: list[str], debug: bool) -> None:
    import signal
    import threading

    # signal handlers can only be set from the main thread (an embedding program may call main elsewhere)
    handles_sigterm = threading.current_thread() is threading.main_thread()
    previous_sigterm = signal.signal(signal.SIGTERM, _raise_terminated) if handles_sigterm else None
    try:
        result = app_for(args)(args=args, prog_name="symbolctl", standalone_mode=False)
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
