"""Grounding files: pose logs into a trace file, or a scene file into its atoms (what `symbolctl ground` does)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from symbolctl.files import check_outputs
from symbolctl.formats.config import Config

if TYPE_CHECKING:  # for the scene's atoms' type only: grounding a log needs nothing of the PDDL writer
    from symbolctl.formats import pddl

FORMATS = ("jsonl", "mcap")


def default_output(first_input: Path, fmt: str) -> Path:
    """The first input with `.jsonl`, or `.symbols.mcap` for `fmt="mcap"`."""
    return first_input.with_suffix(".jsonl" if fmt == "jsonl" else ".symbols.mcap")


def scene_atoms(path: str | os.PathLike[str], config: Config) -> list[pddl.Atom]:
    """A scene's state with the static type atoms, sorted."""
    from symbolctl.grounding.ground import ground_scene
    from symbolctl.symbols.relations import type_atoms

    return sorted(ground_scene(path, config) | type_atoms(config))


def ground_to_file(inputs: Sequence[Path], config: Config, config_path: Path, output: Path | None, fmt: str,
                   **options: Any) -> dict[str, Any]:
    """Ground the logs (`ground_log`'s `options`) and write the trace atomically; its summary.

    The output (default: `default_output`) is checked before any work: it must not replace an
    input, the config and a `--urdf` file included.
    """
    from symbolctl.formats.trace import write_trace
    from symbolctl.grounding.ground import ground_log

    output = output if output is not None else default_output(inputs[0], fmt)
    urdf = options.get("urdf")
    check_outputs([output], [*inputs, config_path, *([urdf] if urdf is not None else [])])
    trace = ground_log(inputs, config, **options)
    write_trace(trace, output, format=fmt)
    stats = trace.header.get("stats", {})
    return {"output": str(output), **trace.summary(), "warnings": list(stats.get("warnings", [])),
            "topics_not_read": dict(stats.get("topics_not_read", {}))}
