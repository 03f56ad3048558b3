"""Shared test helpers."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

import symbolctl.sim  # noqa: F401  first: it picks MuJoCo's GL backend, which must precede any `import mujoco`
from symbolctl.cli import main

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.fixture
def machine_config_path() -> Path:
    return CONFIGS / "machine_tending.yaml"


@pytest.fixture
def machine_examples_path() -> Path:
    return CONFIGS / "machine_tending.examples.yaml"


@pytest.fixture
def cli(capsys) -> Callable[..., tuple[int, str, str]]:
    """Run `symbolctl ARGS` in process: (exit code, stdout, stderr)."""
    def run(args: list) -> tuple[int, str, str]:
        with pytest.raises(SystemExit) as info:
            main([str(a) for a in args])
            raise SystemExit(0)
        captured = capsys.readouterr()
        return int(info.value.code or 0), captured.out, captured.err

    return run
