"""What the demos share: running `symbolctl` as a user would, and writing the scene the robot observes."""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
from collections.abc import Collection
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from symbolctl.execution.replay import observed_scene
from symbolctl.files import dump_yaml, write_atomic
from symbolctl.formats.config import Config
from symbolctl.formats.plan import pose_yaml

ROOT = Path(__file__).resolve().parents[1]
SYMBOLCTL = [sys.executable, "-m", "symbolctl"]


def say(text: str = "") -> None:
    print(text, flush=True)


def shown(path: Path) -> Path:
    """A path as the demo prints it: relative to the repository when inside it."""
    return path.relative_to(ROOT) if path.is_relative_to(ROOT) else path


def demo_paths(description: str, task: str) -> tuple[Path, Path]:
    """A demo's `--out` and `--library` (out/<task> and domains/<task> unless given), resolved."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--out", type=Path, default=ROOT / "out" / task)
    parser.add_argument("--library", type=Path, default=ROOT / "domains" / task)
    args = parser.parse_args()
    return args.out.resolve(), args.library.resolve()


def symbolctl(*args: Any, expect: tuple[int, ...] = (0,), quiet: bool = False) -> subprocess.CompletedProcess:
    """Run one `symbolctl` command as a user would, showing it."""
    argv = [str(a) for a in args]
    line = "symbolctl " + " ".join(shlex.quote(str(shown(Path(a))) if a.startswith(str(ROOT)) else a) for a in argv)
    if not quiet:
        say(f"$ {line}")
    proc = subprocess.run(SYMBOLCTL + argv, cwd=ROOT, capture_output=True, text=True)
    if proc.returncode not in expect:
        sys.stderr.write(proc.stdout + proc.stderr)
        raise SystemExit(f"demo: `{line}` exited {proc.returncode}")
    return proc


def symbolctl_each(commands: list[tuple[Any, ...]], expect: tuple[int, ...] = (0,)
                   ) -> list[subprocess.CompletedProcess]:
    """Run independent `symbolctl` commands (not shown) on every core, their results in the given order."""
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        return list(pool.map(lambda args: symbolctl(*args, expect=expect, quiet=True), commands))


def write_observed_scene(sim: Any, config: Config, path: Path, what: str) -> Path:
    """The config's entities as the simulated robot observes them now, as a scene YAML headed by `what`."""
    scene = observed_scene(sim, config)
    data = {name: pose_yaml(pose) for name, pose in scene.items() if name != config.world.name}
    write_atomic(path, f"# Observed from the scan pose, {what}.\n" + dump_yaml(data))
    return path


def observed_states(replayed: dict[str, Any]) -> list[list[list[str]]]:
    """Every state a `replay --json` run observed (atoms as lists): the final one, then each step's."""
    return [replayed["final_state"]] + [s["observed_state"] for s in replayed["steps"]]


def crowded_places(state: list[list[str]], config: Config, place: str, thing: str,
                   predicates: Collection[str] | None = None) -> list[str]:
    """The places (entities of type `place`) that two or more things (of type `thing`) are in, in a state
    (atoms as lists); with `predicates`, only atoms of those predicates count."""
    kind = {e.name: e.type for e in config.entities}
    count: dict[str, int] = {}
    for predicate, reference, *target in state:
        if target and kind.get(reference) == place and kind.get(target[0]) == thing and (
                predicates is None or predicate in predicates):
            count[reference] = count.get(reference, 0) + 1
    return sorted(name for name, n in count.items() if n > 1)
