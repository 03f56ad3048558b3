"""Byte-identical outputs across processes: every command run under two PYTHONHASHSEEDs gives the same bytes.

Within one process a set's iteration order is fixed, so same-process reruns cannot show an
output that depends on it; two `python -m symbolctl` processes with different hash seeds can.
Each seed runs the pipeline once in its own directory, with the same relative output paths (some
outputs record the paths they were given).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fixtures_mcap import write_cell_log, write_config

from symbolctl.execution.replay import observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.sim import Simulator
from symbolctl.sim.model import default_cell_path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs/machine_tending.yaml"
HASH_SEEDS = ("0", "12345")


def _pipeline(inputs: Path) -> list[list[str]]:
    """The commands, outputs relative to the working directory (one per seed)."""
    cell_config, log, scene = inputs / "cell.yaml", inputs / "cell.mcap", inputs / "pose_0.yaml"
    return [
        ["ground", log, "-c", cell_config, "--format", "mcap", "-o", "cell.symbols.mcap"],
        ["learn-skill", log, "-c", cell_config, "-o", "lib", "--graph", "graph.png"],
        ["evaluate-partition", CONFIG, "--examples", inputs / "examples.yaml", "--plot", "tune.png"],
        ["plan", scene, "-l", ROOT / "domains/machine_tending", "-g", ROOT / "configs/machine_tending.goal.yaml",
         "-c", CONFIG, "-o", "plan/plan.yaml"],
        ["replay", "plan/plan.yaml", "-c", CONFIG, "--snapshots", "shots", "--json"],
    ]


def _run_all(commands: list[list[str]], workdir: Path, hash_seed: str) -> str:
    """Run each command as its own process; the replay's JSON summary."""
    workdir.mkdir()
    env = {**os.environ, "PYTHONHASHSEED": hash_seed,
           "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    out = ""
    for args in commands:
        done = subprocess.run([sys.executable, "-m", "symbolctl", *map(str, args)], cwd=workdir, env=env,
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, (args[0], hash_seed, done.stderr)
        out = done.stdout
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[list[Path], dict]:
    inputs = tmp_path_factory.mktemp("inputs")
    write_config(inputs)
    write_cell_log(inputs / "cell.mcap")
    # Two of the committed tuning examples, so the tuning plot stays quick.
    text = (ROOT / "configs/machine_tending.examples.yaml").read_text()
    (inputs / "examples.yaml").write_text(text[:text.index("- name: Pose 2")])
    sim = Simulator.from_cell(default_cell_path())
    sim.place("workpiece", Placement("Pose 0", support="stand"))
    sim.move_to_scan_pose()
    (inputs / "pose_0.yaml").write_text("".join(
        f"{name}: {{position: {[float(v) for v in p]}, orientation: {[float(v) for v in q]}}}\n"
        for name, (p, q) in observed_scene(sim, load_config(CONFIG)).items() if name != "WRF"))
    root = tmp_path_factory.mktemp("runs")
    dirs = [root / f"hashseed_{seed}" for seed in HASH_SEEDS]
    with ThreadPoolExecutor(len(HASH_SEEDS)) as pool:
        replays = list(pool.map(_run_all, [_pipeline(inputs)] * len(dirs), dirs, HASH_SEEDS))
    return dirs, json.loads(replays[0])


def _files(directory: Path, pattern: str) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.glob(pattern)) if p.is_file()}


@pytest.mark.parametrize("pattern", ["cell.symbols.mcap", "lib/skills.yaml", "lib/domain.pddl", "graph.png",
                                     "tune.png", "plan/plan.yaml", "plan/*.pddl"])
def test_outputs_are_byte_identical_across_hash_seeds(runs, pattern) -> None:
    dirs, _ = runs
    first, second = (_files(d, pattern) for d in dirs)
    assert first, f"no {pattern} written"
    assert first.keys() == second.keys()
    for name in first:
        assert first[name] == second[name], f"{name} differs between PYTHONHASHSEED {' and '.join(HASH_SEEDS)}"


def test_replay_snapshots_are_byte_identical_across_hash_seeds(runs) -> None:
    dirs, replay = runs
    assert replay["success"]
    if replay["snapshot_note"] is not None:
        assert "no GL backend" in replay["snapshot_note"]
        pytest.skip(replay["snapshot_note"])
    first, second = (_files(d, "shots/*.png") for d in dirs)
    assert len(first) == len(replay["snapshots"]) >= 2
    assert first == second
