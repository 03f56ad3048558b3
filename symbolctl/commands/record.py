"""`symbolctl sim record`: demonstration scripts recorded on the simulated cell, one MCAP each, all or none."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from symbolctl.errors import ConfigError, OutputError
from symbolctl.files import atomic_paths, check_outputs
from symbolctl.formats.cell_yaml import load_cell
from symbolctl.formats.script import load_script
from symbolctl.sim.model import build_model
from symbolctl.sim.perform import run_script
from symbolctl.sim.record import TfRecorder
from symbolctl.sim.simulator import Simulator


@dataclass(frozen=True)
class Recorded:
    script: str
    output: str
    skills: list[str]
    seed: int
    duration_s: float
    messages: int
    bytes: int


def record_scripts(scripts: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str],
                   cell_yaml: str | os.PathLike[str], robot: str | os.PathLike[str] | None = None,
                   tcp_site: str | None = None, seed: int | None = None) -> list[Recorded]:
    """Record each script into an MCAP (what `symbolctl sim record` does): all of them, or none.

    Args:
        scripts: the scripts; every one is read and checked before anything is recorded.
        out: the MCAP for one script; for several, a directory that gets `<script stem>.mcap` each.
        cell_yaml, robot, tcp_site: the cell and (optionally) another MJCF arm and its TCP site.
        seed: overrides every script's own seed.
    """
    paths = [Path(s) for s in scripts]
    if not paths:
        raise ConfigError("no script given")
    out = Path(out)
    if len(paths) == 1:
        outputs = [out]
    else:
        if out.exists() and not out.is_dir():
            raise OutputError(f"{out}: several scripts record into a directory, and this is a file")
        outputs = [out / f"{p.stem}.mcap" for p in paths]
    check_outputs(outputs, [*paths, cell_yaml, robot])
    cell = load_cell(cell_yaml)
    loaded = [load_script(p, cell) for p in paths]
    model = build_model(cell, robot, tcp_site)
    done = []
    with atomic_paths(outputs) as temps:
        for script, tmp, final in zip(loaded, temps, outputs):
            used = script.seed if seed is None else seed
            sim = Simulator(cell, model, seed=used)
            with TfRecorder(tmp) as recorder:
                sim.recorder = recorder
                run_script(script, sim)
            sim.recorder = None
            done.append(Recorded(str(script.path), str(final), [s.skill for s in script.segments], used,
                                 round(sim.t_ns / 1e9, 3), recorder.messages, tmp.stat().st_size))
    return done
