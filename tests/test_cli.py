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


# The commands layer: what the command line calls is a Python function of typed inputs with a typed result.

@pytest.mark.parametrize(("module", "function"), [("tune", "tune"), ("ground", "ground"), ("learn", "learn"),
                                                  ("plan", "plan"), ("record", "record"), ("replay", "replay"),
                                                  ("check_cell", "check_cell")])
def test_each_command_module_has_one_function_named_after_the_command(module: str, function: str) -> None:
    import importlib
    import inspect

    command = getattr(importlib.import_module(f"symbolctl.commands.{module}"), function)
    parameters = inspect.signature(command).parameters
    assert inspect.isfunction(command) and "config_path" not in parameters  # a Config knows its own .path


def test_json_prints_the_command_functions_result(machine_config_path, machine_examples_path, cli) -> None:
    from symbolctl.commands.check_cell import check_cell
    from symbolctl.commands.tune import tune
    from symbolctl.formats.config import load_config

    code, out, _ = cli(["evaluate-partition", machine_config_path, "--examples", machine_examples_path, "--json"])
    result = tune(load_config(machine_config_path), examples=machine_examples_path)
    assert code == 0 and json.loads(out) == result.to_dict() and result.errors == []
    cell = ROOT / "demos/kitting/cell.yaml"
    code, out, _ = cli(["sim", "check", cell, "--json"])
    checked = check_cell(cell)
    assert code == 0 and json.loads(out) == checked.to_dict()
    assert all(o.least.margin_mm == min(p.margin_mm for p in o.stable_poses) for o in checked.objects)


def test_a_command_refuses_an_option_with_an_error_the_cli_shows_as_a_usage_error(tmp_path, machine_config_path,
                                                                                  cli) -> None:
    from symbolctl.commands.learn import learn
    from symbolctl.commands.tune import tune
    from symbolctl.errors import OptionError
    from symbolctl.formats.config import load_config

    with pytest.raises(OptionError, match="give a CONFIG file, or --uniformity") as info:
        tune()
    assert info.value.option == "CONFIG"
    with pytest.raises(OptionError, match="--problem and --goal go together") as info:
        learn([tmp_path / "t.jsonl"], load_config(machine_config_path), problem_scene=tmp_path / "scene.yaml")
    assert info.value.option == "--problem/--goal"
    code, out, err = cli(["learn-skill", tmp_path / "t.jsonl", "-c", machine_config_path, "--goal", "g.yaml"])
    assert (code, out) == (2, "") and "Usage:" in err
    assert "Invalid value for --problem/--goal: --problem and --goal go together" in err
