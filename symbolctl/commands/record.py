"""`symbolctl sim record`: demonstration scripts recorded on the simulated cell, one MCAP each, all or none."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from symbolctl.errors import ConfigError, OutputError
from symbolctl.files import atomic_paths, check_outputs
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.formats.script import load_script
from symbolctl.sim.model import build_model, default_cell_path
from symbolctl.sim.perform import run_script
from symbolctl.sim.record import TfRecorder
from symbolctl.sim.simulator import Simulator


@dataclass(frozen=True)
class Recorded:
    """One script's recording: the script, the MCAP, its skills, the seed used, the simulated time, how many
    messages and bytes."""

    script: str
    output: str
    skills: list[str]
    seed: int
    duration_s: float
    messages: int
    bytes: int


@dataclass(frozen=True)
class RecordResult:
    """What `record` wrote: one `Recorded` per script, in order."""

    recordings: list[Recorded]

    def to_dict(self) -> dict[str, Any]:
        return {"recordings": [dataclasses.asdict(r) for r in self.recordings]}


def record(scripts: Sequence[str | os.PathLike[str]], output: str | os.PathLike[str],
           cell: str | os.PathLike[str] | None = None, *, robot: str | os.PathLike[str] | None = None,
           tcp_site: str | None = None, seed: int | None = None) -> RecordResult:
    """Record each script into an MCAP: all of them, or none.

    Args:
        scripts: the scripts; every one is read and checked before anything is recorded.
        output: the MCAP for one script; for several, a directory that gets `<script stem>.mcap` each.
        cell, robot, tcp_site: the cell (default: the machine-tending cell shipped with symbolctl) and
            (optionally) another MJCF arm and its TCP site.
        seed: overrides every script's own seed.
    """
    paths = [Path(s) for s in scripts]
    if not paths:
        raise ConfigError("no script given")
    out = Path(output)
    cell_yaml = default_cell_path() if cell is None else cell
    if len(paths) == 1:
        outputs = [out]
    else:
        if out.exists() and not out.is_dir():
            raise OutputError(f"{out}: several scripts record into a directory, and this is a file")
        outputs = [out / f"{p.stem}.mcap" for p in paths]
    check_outputs(outputs, [*paths, cell_yaml, robot])
    loaded_cell = load_cell(cell_yaml)
    loaded = [load_script(p, loaded_cell) for p in paths]
    model = build_model(loaded_cell, robot, tcp_site)
    done = []
    with atomic_paths(outputs) as temps:
        for script, tmp, final in zip(loaded, temps, outputs):
            used = script.seed if seed is None else seed
            sim = Simulator(loaded_cell, model, seed=used)
            with TfRecorder(tmp) as recorder:
                sim.recorder = recorder
                run_script(script, sim)
            sim.recorder = None
            done.append(Recorded(str(script.path), str(final), [s.skill for s in script.segments], used,
                                 round(sim.t_ns / 1e9, 3), recorder.messages, tmp.stat().st_size))
    return RecordResult(done)
