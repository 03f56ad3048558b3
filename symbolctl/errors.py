"""Typed errors: raised by the library, caught once by the CLI and shown as one line."""

from __future__ import annotations

import unicodedata

MAX_ERROR_CHARS = 300  # an error line longer than this keeps its start and its end around an ellipsis


class SymbolctlError(Exception):
    """Base class. `str(error)` is the one line shown to the user."""

    exit_code = 2


class ConfigError(SymbolctlError):
    """A relations config, examples file, scene or goal file is malformed."""


class OptionError(ConfigError):
    """A command's option (`option`: its flag, or the argument's name) has a value or a combination the
    command cannot use; the command line shows it as a usage error of that option."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(message)
        self.option = option


class PoseLogError(SymbolctlError):
    """A pose log (MCAP) cannot be read or is inconsistent."""


class GroundingError(SymbolctlError):
    """Poses cannot be turned into symbols (missing frame, broken chain, bad quaternion)."""


class TraceError(SymbolctlError):
    """A trace file is malformed or does not match the config."""


class LearningError(SymbolctlError):
    """A skill cannot be learnt from a demonstration segment."""


class PlanningError(SymbolctlError):
    """The planner failed (crash, time or memory limit, unsupported input)."""


class NoPlanError(SymbolctlError):
    """The goal cannot be reached from the initial state: a result, not a failure."""

    exit_code = 3


class ReplayError(SymbolctlError):
    """Executing a plan on the simulated arm failed."""


class CollisionError(ReplayError):
    """The arm's motion hits something (`symbolctl.sim.motion`): the line names the segment, the two
    bodies, the depth and where along the segment; `details` has the same as data (replay's --json)."""

    def __init__(self, message: str, details: dict[str, object]) -> None:
        super().__init__(message)
        self.details = details


class OutputError(SymbolctlError):
    """An output path cannot be written, or would replace one of the command's inputs."""


def one_line(text: str, limit: int = MAX_ERROR_CHARS) -> str:
    """`text` as one printable line of at most `limit` characters.

    Line breaks and other white space become single spaces, control and format characters (a NUL
    byte, an ANSI escape) are shown escaped, and a long text keeps its start (the file, the
    problem) and its end around an ellipsis.
    """
    text = " ".join(text.split())
    if any(unicodedata.category(ch) in ("Cc", "Cf") for ch in text):
        text = "".join(ch.encode("unicode_escape").decode("ascii") if unicodedata.category(ch) in ("Cc", "Cf")
                       else ch for ch in text)
    if len(text) > limit:
        head = limit * 2 // 3
        text = text[:head] + "…" + text[len(text) - (limit - head - 1):]
    return text
