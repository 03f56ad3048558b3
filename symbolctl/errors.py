"""Typed errors: raised by the library, caught once by the CLI and shown as one line."""

from __future__ import annotations


class SymbolctlError(Exception):
    """Base class. `str(error)` is the one line shown to the user."""

    exit_code = 2


class ConfigError(SymbolctlError):
    """A relations config, examples file, scene or goal file is malformed."""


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


class OutputError(SymbolctlError):
    """An output path cannot be written, or would replace one of the command's inputs."""
