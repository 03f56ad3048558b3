"""What each command does, as a function of typed inputs that returns a typed result: the command line
(`symbolctl.cli`) parses, calls one of these and prints; a Python user calls them directly.

One module per command, each with one function named after it: `tune` (evaluate-partition), `ground`,
`learn` (learn-skill), `plan`, `replay`, `record` (sim record) and `check_cell` (sim check). Each takes
paths, and a loaded `Config` where it needs one (the config knows its own `.path`), and returns a
dataclass whose `to_dict()` is what `--json` prints. An option a command cannot use is an
`errors.OptionError` naming it.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext

Advance = Callable[[int], None]
ProgressBar = Callable[[str, int], AbstractContextManager[Advance]]
"""A progress bar a command draws while it works: `(description, total)` gives a context manager that
yields `advance(n)` (the command line passes `symbolctl.cli.display.progress_bar`)."""


def no_progress(description: str, total: int) -> AbstractContextManager[Advance]:
    """The `ProgressBar` that draws nothing (a command's default)."""
    return nullcontext(lambda n: None)
