"""What keeps `symbolctl plan` fast: the modules it does not import, typer's option values without pydantic,
and which translator it used."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer
import typer.core
import typer.main
from cli_imports import imported_of, run_reporting_modules
from typer.testing import CliRunner

from symbolctl.cli import COMMANDS, GROUPS, PLAIN_COERCION, app, app_for, coercion

ROOT = Path(__file__).resolve().parents[1]
SCENE = """\
Gripper: {position: [0.4, -0.3, 0.45], orientation: [1, 0, 0, 0]}
Workpiece: {position: [0.4, -0.3, 0.06], orientation: [-0.288061, -0.058823, 0.8562, 0.424832]}
MachineDoor: {position: [0.35, 0.35, 0.35], orientation: [0, 0, 0, 1]}
MachineJaws: {position: [0.5, 0.5, 0.2], orientation: [0, 0, 0, 1]}
"""
# Heavy modules `plan` has no use for on its default path (each costs tens of milliseconds to import or more).
DEFERRED = ("pydantic", "unified_planning", "up_fast_downward", "fast_downward", "mujoco", "matplotlib", "scipy",
            "numba", "mcap", "mcap_ros2", "google.protobuf", "rich", "symbolctl.sim", "symbolctl.tuning",
            "symbolctl.learning", "symbolctl.logs.reader", "symbolctl.planning.engines",
            "symbolctl.planning.diagnosis")


def plan_args(tmp_path: Path) -> list[str]:
    (tmp_path / "scene.yaml").write_text(SCENE)
    return ["plan", str(tmp_path / "scene.yaml"), "-l", str(ROOT / "domains/machine_tending"),
            "-g", str(ROOT / "configs/machine_tending.goal.yaml"), "-c", str(ROOT / "configs/machine_tending.yaml"),
            "-o", str(tmp_path / "plan.yaml"), "--json"]


def test_plan_imports_none_of_the_heavy_modules_it_does_not_need(tmp_path):
    proc, modules = run_reporting_modules(plan_args(tmp_path))
    assert json.loads(proc.stdout)["translator"] == "direct"
    assert imported_of(DEFERRED, modules) == []


def test_plan_json_says_which_translator_ran(tmp_path, cli):
    code, out, err = cli(plan_args(tmp_path))
    assert code == 0, err
    summary = json.loads(out)
    assert (summary["translator"], summary["translator_fallback"], summary["plan_length"]) == ("direct", None, 5)
    code, out, err = cli([*plan_args(tmp_path), "--translator", "fast-downward"])
    assert code == 0, err
    assert (json.loads(out)["translator"], json.loads(out)["plan_length"]) == ("fast-downward", 5)


@pytest.fixture(scope="module")
def commands():
    group = typer.main.get_command(app)
    return list(group.commands.values()), group.make_context("symbolctl", [], resilient_parsing=True)


@pytest.mark.parametrize("args", [["plan", "--help"], ["ground", "-h"], ["--debug", "replay", "--help"],
                                  ["plan", "--no-such-option"], ["plan"], ["--help"], ["no-such-command"],
                                  ["sim", "--help"], ["sim", "record", "--help"]])
def test_main_runs_an_app_of_the_one_command_named_and_it_answers_as_the_whole_app(args):
    named = [c for c in COMMANDS + GROUPS if c.NAME in args]
    assert list(typer.main.get_command(app_for(args)).commands) == ([named[0].NAME] if named else
                                                                      [c.NAME for c in COMMANDS + GROUPS])
    whole = CliRunner().invoke(app, args, prog_name="symbolctl")
    alone = CliRunner().invoke(app_for(args), args, prog_name="symbolctl")
    assert (alone.exit_code, alone.output) == (whole.exit_code, whole.output)
    assert whole.output.strip()


def test_the_typer_internals_plain_coercion_replaces_are_the_ones_it_knows():
    """typer has no public route around pydantic (symbolctl/cli/coercion.py says why): an upgrade of typer that
    changes its internals leaves the CLI working but importing pydantic again, and fails here, first."""
    assert PLAIN_COERCION, ("typer changed: symbolctl.cli.coercion no longer finds typer._coercion.build_runtime_param "
                            "as typer.core's, or typer._param_types.coerce_cli_path; see its docstring")
    param = typer.main.get_command(app).commands["plan"].params[0]
    assert isinstance(typer.core.build_runtime_param(param.type_descriptor), coercion.PlainCoercion)


def _coerced(runtime, param, value, ctx):
    try:
        return "value", repr(runtime.coerce(value, param=param, ctx=ctx))  # repr: nan is nan
    except typer.BadParameter as exc:
        return "error", exc.format_message()


@pytest.mark.parametrize("value", ["12", "007", "-3", "1.0", "1.5", ".5", "-.5", "1e3", "2E-9", "inf", "nan",
                                   "1_000", " 4", "x", "", "plan.yaml", str(ROOT / "configs"), "-", None,
                                   12, 1.5, Path("p.yaml"), ["a", "b"]])
def test_plain_coercion_gives_typers_own_results_and_errors(value, commands):
    """Every option of every command, against the pydantic adapter typer would have built."""
    commands, ctx = commands
    for command in commands:
        for param in command.params:
            if param.type_descriptor.annotation is bool or isinstance(value, list) != (param.nargs == -1
                                                                                         or param.multiple):
                continue
            fast = typer.core.build_runtime_param(param.type_descriptor)
            reference = coercion.typers_coercion(param.type_descriptor)
            assert _coerced(fast, param, value, ctx) == _coerced(reference, param, value, ctx), (command.name,
                                                                                                param.name)


def test_so3_cross_and_rotate_are_numpys_bit_for_bit():
    """The grounding's compositions lost np.cross's overhead, not a bit of its results."""
    import numpy as np

    from symbolctl.geometry import so3

    rng = np.random.default_rng(14)
    for shape_a, shape_b in (((1000, 3), (1000, 3)), ((3,), (7, 3)), ((5, 1, 3), (1, 4, 3))):
        a, b = rng.normal(size=shape_a) * 1e3, rng.normal(size=shape_b)
        assert np.array_equal(so3.cross(a, b), np.cross(a, b))
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(500, 3))
    u, w = q[:, :3], q[:, 3:4]
    t = 2.0 * np.cross(u, v)
    assert np.array_equal(so3.rotate(q, v), v + w * t + np.cross(u, t))
    r = rng.normal(size=(500, 4))
    ax, ay, az, aw = np.moveaxis(q, -1, 0)
    bx, by, bz, bw = np.moveaxis(r, -1, 0)
    assert np.array_equal(so3.multiply(q, r), np.stack([aw * bx + ax * bw + ay * bz - az * by,
                                                        aw * by - ax * bz + ay * bw + az * bx,
                                                        aw * bz + ax * by - ay * bx + az * bw,
                                                        aw * bw - ax * bx - ay * by - az * bz], axis=-1))


@pytest.mark.parametrize("objects", [("wrote out.jsonl: 1537 records, 1533 state changes, 3 events over 641.02 s",),
                                     ("  1. (reorient_p6_p0 gripper workpiece)",), (), ("a", "b"), ("two\nlines",),
                                     ("x" * 160,), ("x " * 81,), ("trailing ",), ("[bold]markup[/bold] [0.1, 0.2]",),
                                     ("an emoji :smile: code",), ("tab\there",), ("90\u00b0 wide \u4e2d",),
                                     ("back\\slash ~ {braces} | pipes",)])
@pytest.mark.parametrize("options", [{}, {"markup": False, "highlight": False, "soft_wrap": True}])
def test_plain_console_prints_what_richs_piped_console_prints(objects, options):
    import io

    from rich.console import Console

    from symbolctl.cli.display import PlainConsole

    ours, theirs = io.StringIO(), io.StringIO()
    PlainConsole(ours).print(*objects, **options)
    Console(file=theirs, width=160, no_color=True, highlight=False, soft_wrap=False).print(*objects, **options)
    assert ours.getvalue() == theirs.getvalue()


def test_plan_printing_plain_text_on_a_pipe_imports_no_rich(tmp_path):
    # run in tmp_path: short paths, lines that need no wrapping
    proc, modules = run_reporting_modules([*plan_args(tmp_path)[:-3], "-o", "plan.yaml"], cwd=tmp_path)
    assert "5 steps (optimal" in proc.stdout
    assert imported_of(["rich"], modules) == []


def test_a_written_file_parsed_once_is_read_back_from_the_cache_by_its_text(tmp_path, monkeypatch):
    """PyYAML builds a skill library's values in Python (most of `load_library`): a parsed written file is kept
    by the hash of its text, so a changed file is parsed again, and a cache that cannot be read is ignored."""
    import yaml

    from symbolctl import inputs
    from symbolctl.errors import ConfigError
    from symbolctl.formats.skills import load_library

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    parsed = load_library(ROOT / "domains/machine_tending")
    (cached,) = (tmp_path / "cache/symbolctl/yaml").iterdir()

    def no_parse(*args, **kwargs):
        raise AssertionError("parsed again")

    monkeypatch.setattr(yaml, "load", no_parse)
    again = load_library(ROOT / "domains/machine_tending")
    assert [s.action for s in again.skills] == [s.action for s in parsed.skills]
    assert again.skills[0].waypoints == parsed.skills[0].waypoints
    monkeypatch.undo()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))

    cached.write_bytes(b"\x00garbage")  # unreadable: parsed again
    assert [s.action for s in load_library(ROOT / "domains/machine_tending").skills] == [
        s.action for s in parsed.skills]
    library = tmp_path / "lib"
    library.mkdir()
    for name in ("skills.yaml", "domain.pddl"):
        (library / name).write_text((ROOT / "domains/machine_tending" / name).read_text())
    load_library(library)
    text = (library / "skills.yaml").read_text()
    (library / "skills.yaml").write_text(text.replace("version: 1", "version: 7", 1))  # another text: parsed
    with pytest.raises(ConfigError, match=r"skills.yaml:2: version: unsupported version 7"):
        load_library(library)
    (tmp_path / "not-a-directory").write_text("")  # a cache that cannot be written is skipped
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "not-a-directory"))
    (library / "skills.yaml").write_text(text + "\n")
    assert len(load_library(library).skills) == len(parsed.skills)
    assert inputs.read_cached(tmp_path / "none") is inputs.NOT_CACHED
