"""The command line: help with examples, one-line errors, exit codes, JSON, plots."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]




def test_version(cli) -> None:
    code, out, _ = cli(["--version"])
    assert code == 0 and out.startswith("symbolctl ")


@pytest.mark.parametrize("command", ["evaluate-partition", "ground", "learn-skill", "plan", "replay"])
def test_every_command_has_help(command: str, cli) -> None:
    code, out, _ = cli([command, "--help"])
    assert code == 0 and "Usage:" in out


def test_evaluate_partition_json(machine_config_path, machine_examples_path, cli) -> None:
    code, out, _ = cli(["evaluate-partition", str(machine_config_path), "--examples", str(machine_examples_path),
                        "--json"])
    assert code == 0
    data = json.loads(out)
    assert data["errors"] == []
    assert len({e["orientation_symbol"] for e in data["relations"][0]["examples"]}) == 9


def test_evaluate_partition_plot(tmp_path, machine_config_path, machine_examples_path, cli) -> None:
    png = tmp_path / "tune.png"
    code, _, _ = cli(["evaluate-partition", str(machine_config_path), "--examples", str(machine_examples_path),
                      "--plot", str(png)])
    assert code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["tune.png"]


def test_bad_config_is_one_line_without_traceback(tmp_path, cli) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("entities: [}\n")
    code, out, err = cli(["evaluate-partition", str(bad)])
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err
    assert f"{bad}:1:" in err


def test_debug_shows_the_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("relations: 3\n")
    proc = subprocess.run([sys.executable, "-m", "symbolctl", "--debug", "evaluate-partition", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode != 0 and "Traceback" in proc.stderr and "ConfigError" in proc.stderr


def test_tuning_error_exits_1(tmp_path, machine_config_path, machine_examples_path, cli) -> None:
    coarse = tmp_path / "coarse.yaml"
    coarse.write_text(machine_config_path.read_text().replace("orientation_bins: 5", "orientation_bins: 1"))
    code, out, _ = cli(["evaluate-partition", str(coarse), "--examples", str(machine_examples_path)])
    assert code == 1 and "ERROR" in out


@pytest.mark.parametrize("command", ["ground", "learn-skill", "plan", "replay"])
def test_missing_arguments_are_a_usage_error(command: str, cli) -> None:
    code, out, err = cli([command])
    assert code == 2 and "Usage:" in err and "Traceback" not in err and out == ""
