"""`symbolctl ground`: pose logs into a trace file, or a scene file into its atoms."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from symbolctl.commands import Advance, ProgressBar, no_progress
from symbolctl.errors import OptionError
from symbolctl.files import check_outputs
from symbolctl.formats.config import Config

if TYPE_CHECKING:  # for the scene's atoms' type only: grounding a log needs nothing of the PDDL writer
    from symbolctl.formats import pddl

FORMATS = ("jsonl", "mcap")
SCENE_SUFFIXES = (".yaml", ".yml")


@dataclass(frozen=True)
class WrittenTrace:
    """A trace grounded from pose logs and written, as `ground --json` prints it: its path, its counts
    (`formats.trace.Trace.summary`), the grounding's warnings and the topics it did not read (and why)."""

    output: str
    records: int
    state_changes: int
    events: int
    duration_s: float
    entities_never_seen: list[str]
    renormalised_quaternions: int
    skipped: int
    truncated: str | None
    warnings: list[str]
    topics_not_read: dict[str, str]


@dataclass(frozen=True)
class GroundResult:
    """What `ground` made.

    Attributes:
        trace: for pose logs, the trace written.
        warnings: for pose logs, every warning, in order: the grounding's, renormalised quaternions,
            a truncated file, optional entities never seen.
        scene, atoms: for a scene file, its path and its state with the static type atoms, sorted.
    """

    trace: WrittenTrace | None = None
    warnings: list[str] = field(default_factory=list)
    scene: Path | None = None
    atoms: list[pddl.Atom] | None = None

    def to_dict(self) -> dict[str, Any]:
        if self.atoms is not None:
            return {"scene": str(self.scene), "atoms": [list(a) for a in self.atoms]}
        assert self.trace is not None
        return dataclasses.asdict(self.trace)


def default_output(first_input: Path, fmt: str) -> Path:
    """The first input with `.jsonl`, or `.symbols.mcap` for `fmt="mcap"`."""
    return first_input.with_suffix(".jsonl" if fmt == "jsonl" else ".symbols.mcap")


def scene_atoms(path: str | os.PathLike[str], config: Config) -> list[pddl.Atom]:
    """A scene's state with the static type atoms, sorted."""
    from symbolctl.grounding.ground import ground_scene
    from symbolctl.symbols.relations import type_atoms

    return sorted(ground_scene(path, config) | type_atoms(config))


def ground(inputs: Sequence[Path], config: Config, *, output: Path | None = None, fmt: str = "jsonl",
           topics: Sequence[str] | None = None, start: float | None = None, end: float | None = None,
           rate_hz: float | None = None, interpolate: bool = False, min_dwell: float | None = None,
           events_topic: str = "/demo/events", pose_frames: Mapping[str, str] | None = None,
           skip_bad: bool = False, recover: bool = False, urdf: Path | None = None,
           progress: ProgressBar = no_progress) -> GroundResult:
    """Ground one scene file (`.yaml`) into its atoms, or pose logs of one recording into a trace file.

    Args:
        output: the trace file (default: `default_output`), written atomically; checked before any
            work not to replace an input, the config and `urdf` included.
        fmt: one of `FORMATS`.
        topics, start, end, rate_hz, interpolate, min_dwell, events_topic, pose_frames, skip_bad,
            recover, urdf: `grounding.ground.ground_log`'s (min_dwell None: its default).
        progress: drawn over the bytes read.

    Raises:
        OptionError: `fmt` is not one of `FORMATS`.
    """
    if fmt not in FORMATS:
        raise OptionError("--format", f"unknown format {fmt!r}; {' or '.join(FORMATS)}")
    if len(inputs) == 1 and inputs[0].suffix.lower() in SCENE_SUFFIXES:
        return GroundResult(scene=inputs[0], atoms=scene_atoms(inputs[0], config))
    from symbolctl.formats.trace import write_trace
    from symbolctl.grounding.ground import ground_log
    from symbolctl.logs.scanning import size_of

    output = output if output is not None else default_output(inputs[0], fmt)
    check_outputs([output], [*inputs, config.path, urdf])
    options = {} if min_dwell is None else {"min_dwell": min_dwell}
    total = sum(size_of(p) for p in inputs)
    with progress(f"grounding {inputs[0].name}", max(total, 1)) as advance:
        trace = ground_log(inputs, config, topics=topics, start=start, end=end, rate_hz=rate_hz,
                           interpolate=interpolate, events_topic=events_topic, skip_bad=skip_bad, recover=recover,
                           pose_frames=pose_frames, urdf=urdf, progress=_bytes_read(advance), **options)
    write_trace(trace, output, format=fmt)
    stats = trace.header.get("stats", {})
    written = WrittenTrace(output=str(output), **trace.summary(), warnings=list(stats.get("warnings", [])),
                           topics_not_read=dict(stats.get("topics_not_read", {})))
    return GroundResult(trace=written, warnings=_warnings(written, config, inputs))


def _bytes_read(advance: Advance) -> Callable[[int, int], None]:
    """A reader's `progress(bytes read so far, total)` callback that advances a progress bar."""
    done = [0]

    def progress(read: int, _total: int) -> None:
        advance(read - done[0])
        done[0] = read

    return progress


def _warnings(trace: WrittenTrace, config: Config, inputs: Sequence[Path]) -> list[str]:
    out = list(trace.warnings)
    if trace.renormalised_quaternions:
        out.append(f"{trace.renormalised_quaternions} quaternions were not unit length and were normalised")
    if trace.truncated:
        out.append(str(trace.truncated))
    absent = [e.name for e in config.entities if e.optional and e.name in trace.entities_never_seen]
    if absent:
        one = len(absent) == 1
        out.append(f"optional {'entity' if one else 'entities'} {', '.join(absent)} never "
                   f"{'appears' if one else 'appear'} in {', '.join(map(str, inputs))}: absent from the state")
    return out
