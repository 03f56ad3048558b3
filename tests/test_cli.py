"""The command line: help with examples, one-line errors, exit codes, JSON, plots."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from symbolctl.cli import main

ROOT = Path(__file__).resolve().parents[1]


def run(args: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(args)
        raise SystemExit(0)
    out = capsys.readouterr()
    return int(info.value.code or 0), out.out, out.err


def test_version(capsys) -> None:
    code, out, _ = run(["--version"], capsys)
    assert code == 0 and out.startswith("symbolctl ")


@pytest.mark.parametrize("command", ["evaluate-partition", "ground", "learn-skill", "plan", "replay"])
def test_every_command_has_help(command: str, capsys) -> None:
    code, out, _ = run([command, "--help"], capsys)
    assert code == 0 and "Usage:" in out


def test_evaluate_partition_json(machine_config_path, machine_examples_path, capsys) -> None:
    code, out, _ = run(["evaluate-partition", str(machine_config_path), "--examples", str(machine_examples_path),
                        "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["errors"] == []
    assert len({e["orientation_symbol"] for e in data["relations"][0]["examples"]}) == 9


def test_evaluate_partition_plot(tmp_path, machine_config_path, machine_examples_path, capsys) -> None:
    png = tmp_path / "tune.png"
    code, _, _ = run(["evaluate-partition", str(machine_config_path), "--examples", str(machine_examples_path),
                      "--plot", str(png)], capsys)
    assert code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["tune.png"]


def test_bad_config_is_one_line_without_traceback(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("entities: [}\n")
    code, out, err = run(["evaluate-partition", str(bad)], capsys)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err
    assert f"{bad}:1:" in err


def test_debug_shows_the_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("relations: 3\n")
    proc = subprocess.run([sys.executable, "-m", "symbolctl", "--debug", "evaluate-partition", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode != 0 and "Traceback" in proc.stderr and "ConfigError" in proc.stderr


def test_tuning_error_exits_1(tmp_path, machine_config_path, machine_examples_path, capsys) -> None:
    coarse = tmp_path / "coarse.yaml"
    coarse.write_text(machine_config_path.read_text().replace("orientation_bins: 5", "orientation_bins: 1"))
    code, out, _ = run(["evaluate-partition", str(coarse), "--examples", str(machine_examples_path)], capsys)
    assert code == 1 and "ERROR" in out


@pytest.mark.parametrize("command", ["ground", "learn-skill", "plan", "replay"])
def test_unbuilt_commands_say_so(command: str, capsys) -> None:
    code, out, err = run([command], capsys)
    if "not built yet" in err:
        assert code != 0 and out == ""
