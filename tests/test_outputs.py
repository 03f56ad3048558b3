"""What symbolctl writes: never over an input, all or nothing, with the user's umask, paths that resolve
where the user uses them, rosbag2's QoS metadata; and how the CLI ends (one line, exit codes, -h)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from symbolctl.errors import OutputError
from symbolctl.files import atomic_path, check_outputs, write_all_atomic, write_atomic
from symbolctl.formats.config import load_config

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs/machine_tending.yaml"
EXAMPLES = ROOT / "configs/machine_tending.examples.yaml"
GOAL = ROOT / "configs/machine_tending.goal.yaml"
LIBRARY = ROOT / "domains/machine_tending"
sys.path.insert(0, str(ROOT / "tests"))
from fixtures_mcap import CELL_CONFIG, write_cell_log  # noqa: E402
from test_learn import demo_trace, reorientation, write_problem_inputs  # noqa: E402


def snapshot(directory: Path) -> dict[str, bytes]:
    """Every file under `directory` (hidden ones too) and its bytes."""
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def one_error_line(code: int, err: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err


@pytest.fixture(scope="module")
def scene(tmp_path_factory) -> Path:
    """The machine-tending scene with the workpiece in Pose 1, as the camera sees it."""
    from symbolctl.execution.replay import observed_scene
    from symbolctl.formats.cell import Placement
    from symbolctl.sim import Simulator
    from symbolctl.sim.model import default_cell_path

    sim = Simulator.from_cell(default_cell_path())
    sim.place("workpiece", Placement("Pose 1", support="stand"))
    sim.move_to_scan_pose()
    path = tmp_path_factory.mktemp("scene") / "pose_1.yaml"
    lines = [f"{name}: {{position: {[float(v) for v in p]}, orientation: {[float(v) for v in q]}}}"
             for name, (p, q) in observed_scene(sim, load_config(CONFIG)).items() if name != "WRF"]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def inputs(tmp_path, scene) -> dict[str, Path]:
    """Copies of a config, examples, scene, goal and library in one directory (so that outputs may collide)."""
    shutil.copytree(LIBRARY, tmp_path / "lib")
    paths = {"config": tmp_path / "cfg.yaml", "examples": tmp_path / "ex.yaml", "scene": tmp_path / "scene.yaml",
             "goal": tmp_path / "goal.yaml", "skills": tmp_path / "lib/skills.yaml",
             "domain": tmp_path / "lib/domain.pddl"}
    for key, source in (("config", CONFIG), ("examples", EXAMPLES), ("scene", scene), ("goal", GOAL)):
        shutil.copy(source, paths[key])
    return paths


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory, scene) -> Path:
    """A plan of the machine-tending library, written by `symbolctl plan` into its own directory."""
    from symbolctl.cli import main

    path = tmp_path_factory.mktemp("plans") / "sub" / "plan.yaml"
    main(["plan", str(scene), "-l", str(LIBRARY), "-g", str(GOAL), "-c", str(CONFIG), "-o", str(path), "--json"])
    return path


# -- 1. an output never replaces an input ------------------------------------------------------------------------

def test_ground_refuses_to_write_over_its_inputs(tmp_path, inputs, cli) -> None:
    log = tmp_path / "in.mcap"
    log.write_bytes(b"pose log")
    hard = tmp_path / "hard.jsonl"
    os.link(log, hard)
    link = tmp_path / "link.jsonl"
    link.symlink_to(inputs["config"])
    before = snapshot(tmp_path)
    for extra in (["-o", log], ["-o", log, "--format", "mcap"], ["-o", inputs["config"]], ["-o", hard],
                  ["-o", link], ["-o", tmp_path / "." / "in.mcap"]):
        code, _, err = cli(["ground", log, "-c", inputs["config"], *extra])
        one_error_line(code, err)
        assert "would replace the input" in err
    # the default output of a .jsonl input would be the input itself
    code, _, err = cli(["ground", hard, "-c", inputs["config"]])
    one_error_line(code, err)
    assert snapshot(tmp_path) == before


def test_plan_refuses_to_write_over_its_inputs(tmp_path, inputs, cli) -> None:
    goal_named_like_a_problem = tmp_path / "g.problem.pddl"
    shutil.copy(GOAL, goal_named_like_a_problem)
    before = snapshot(tmp_path)
    base = ["plan", inputs["scene"], "-l", tmp_path / "lib", "-g", inputs["goal"], "-c", inputs["config"]]
    for target in ("scene", "goal", "config", "skills", "domain"):
        code, _, err = cli([*base, "-o", inputs[target]])
        one_error_line(code, err)
        assert "would replace the input" in err
    # the problem file beside the plan would replace the goal
    code, _, err = cli(["plan", inputs["scene"], "-l", tmp_path / "lib", "-g", goal_named_like_a_problem,
                        "-c", inputs["config"], "-o", tmp_path / "g.yaml"])
    one_error_line(code, err)
    assert "g.problem.pddl" in err
    assert snapshot(tmp_path) == before


def test_replay_refuses_to_write_over_its_inputs(tmp_path, plan_file, cli) -> None:
    plan = tmp_path / "plan.yaml"
    shutil.copy(plan_file, plan)  # its library is given with -l
    lib_copy = tmp_path / "lib"
    shutil.copytree(LIBRARY, lib_copy)
    cell = tmp_path / "cell.yaml"
    from symbolctl.sim.model import default_cell_path

    shutil.copy(default_cell_path(), cell)
    config = tmp_path / "cfg.yaml"
    shutil.copy(CONFIG, config)
    before = snapshot(tmp_path)
    base = ["replay", plan, "-c", config, "-l", lib_copy, "--cell", cell]
    for extra in (["--record", plan], ["--record", config], ["--record", lib_copy / "skills.yaml"],
                  ["--record", lib_copy / "domain.pddl"], ["--record", cell], ["--snapshots", plan],
                  ["--snapshots", lib_copy / "skills.yaml"]):
        code, _, err = cli([*base, *extra])
        one_error_line(code, err)
        assert "input" in err
    assert snapshot(tmp_path) == before


def test_evaluate_partition_refuses_to_plot_over_its_inputs(tmp_path, inputs, cli) -> None:
    before = snapshot(tmp_path)
    for target in ("config", "examples"):
        code, _, err = cli(["evaluate-partition", inputs["config"], "--examples", inputs["examples"],
                            "--plot", inputs[target]])
        one_error_line(code, err)
        assert "would replace the input" in err
    assert snapshot(tmp_path) == before


def test_learn_skill_refuses_to_write_over_its_inputs(tmp_path, inputs, cli) -> None:
    from symbolctl.formats.trace import write_trace

    trace = tmp_path / "demo.jsonl"
    write_trace(demo_trace([reorientation()]), trace)
    scene_in_out_dir = tmp_path / "out" / "problem.pddl"
    scene_in_out_dir.parent.mkdir()
    shutil.copy(inputs["scene"], scene_in_out_dir)
    trace_in_out_dir = tmp_path / "out2" / "skills.yaml"
    trace_in_out_dir.parent.mkdir()
    shutil.copy(trace, trace_in_out_dir)
    hard_graph = tmp_path / "graph.dot"
    os.link(trace, hard_graph)
    before = snapshot(tmp_path)
    base = ["learn-skill", trace, "-c", inputs["config"]]
    for extra in (["-o", tmp_path / "out", "--problem", scene_in_out_dir, "--goal", inputs["goal"]],
                  ["-o", tmp_path / "lib3", "--graph", hard_graph],
                  ["-o", tmp_path / "lib3", "--graph", inputs["examples"], "--examples", inputs["examples"]],
                  ["-o", tmp_path / "lib3", "--graph", inputs["config"]]):
        code, _, err = cli([*base, *extra])
        one_error_line(code, err)
        assert "would replace the input" in err
    code, _, err = cli(["learn-skill", trace_in_out_dir, "-c", inputs["config"], "-o", tmp_path / "out2"])
    one_error_line(code, err)
    assert snapshot(tmp_path) == before


def test_check_outputs_compares_spellings_and_links(tmp_path) -> None:
    source = tmp_path / "a.yaml"
    source.write_text("x")
    (tmp_path / "d").mkdir()
    for same in (source, tmp_path / "d" / ".." / "a.yaml", Path(os.path.relpath(source))):
        with pytest.raises(OutputError, match="would replace the input"):
            check_outputs([same], [source])
    check_outputs([tmp_path / "b.yaml", None], [source, None])  # another file: fine
    with pytest.raises(OutputError, match="given twice"):
        check_outputs([tmp_path / "b.yaml", tmp_path / "d" / ".." / "b.yaml"], [])


# -- 2. output paths that cannot be files ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cell_log(tmp_path_factory) -> tuple[Path, Path]:
    directory = tmp_path_factory.mktemp("log")
    config = directory / "cell.yaml"
    config.write_text(CELL_CONFIG)
    return write_cell_log(directory / "demo.mcap", duration_s=2.0, events=()), config


def test_unwritable_outputs_are_one_line(tmp_path, cell_log, inputs, plan_file, cli) -> None:
    log, config = cell_log
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    (tmp_path / "dir").mkdir()
    cases = [
        ["ground", log, "-c", config, "-o", tmp_path / "dir"],
        ["ground", log, "-c", config, "-o", a_file / "out.jsonl"],
        ["ground", log, "-c", config, "-o", "/proc/x.jsonl"],
        ["ground", log, "-c", config, "--format", "mcap", "-o", a_file / "sub" / "out.mcap"],
        ["evaluate-partition", CONFIG, "--examples", EXAMPLES, "--plot", tmp_path / "dir"],
        ["evaluate-partition", CONFIG, "--examples", EXAMPLES, "--plot", a_file / "tune.png"],
        ["plan", inputs["scene"], "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "dir"],
        ["plan", inputs["scene"], "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", a_file / "plan.yaml"],
        ["replay", plan_file, "-c", CONFIG, "--record", tmp_path / "dir"],
        ["replay", plan_file, "-c", CONFIG, "--record", a_file / "run.mcap"],
        ["replay", plan_file, "-c", CONFIG, "--snapshots", a_file],
        ["replay", plan_file, "-c", CONFIG, "--snapshots", a_file / "shots"],
    ]
    trace = tmp_path / "demo.jsonl"
    from symbolctl.formats.trace import write_trace

    write_trace(demo_trace([reorientation()]), trace)
    cases += [["learn-skill", trace, "-c", CONFIG, "-o", a_file],
              ["learn-skill", trace, "-c", CONFIG, "-o", tmp_path / "lib2", "--graph", tmp_path / "dir"],
              ["learn-skill", trace, "-c", CONFIG, "-o", tmp_path / "lib2", "--graph", a_file / "g.dot"]]
    (tmp_path / "dir.dot").mkdir()
    cases.append(["learn-skill", trace, "-c", CONFIG, "-o", tmp_path / "lib2", "--graph", tmp_path / "dir.dot"])
    before = snapshot(tmp_path)
    for args in cases:
        code, _, err = cli(args)
        one_error_line(code, err)
        assert "Error:" not in err and "IsADirectory" not in err and "FileNotFound" not in err, (args, err)
        assert "FileExists" not in err and "NotADirectory" not in err, (args, err)
    assert snapshot(tmp_path) == before
    assert not (tmp_path / "lib2").exists()


def test_atomic_writer_names_the_output_when_the_disk_is_full(tmp_path, monkeypatch) -> None:
    def full(self, *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(OutputError, match=r"out\.yaml: cannot write: No space left on device"):
        write_atomic(tmp_path / "out.yaml", "text")
    assert list(tmp_path.iterdir()) == []


# -- 3. all or nothing -------------------------------------------------------------------------------------------

def test_atomic_path_publishes_nothing_on_failure(tmp_path) -> None:
    out = tmp_path / "plan.yaml"
    with pytest.raises(RuntimeError), atomic_path(out) as tmp:
        tmp.write_text("half")
        raise RuntimeError("mid-write")
    assert list(tmp_path.iterdir()) == []
    out.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic_path(out) as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt
    assert out.read_text() == "old" and list(tmp_path.iterdir()) == [out]


def test_a_failed_write_removes_the_directories_it_made(tmp_path) -> None:
    (tmp_path / "kept").mkdir()
    (tmp_path / "kept" / "old.txt").write_text("old")
    with pytest.raises(RuntimeError):
        write_all_atomic({tmp_path / "new/sub/a.txt": "a", tmp_path / "new/b.txt": "b",
                          tmp_path / "kept/deeper/c.txt": "c",
                          tmp_path / "kept/d.png": lambda p: (_ for _ in ()).throw(RuntimeError("no")),
                          })
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == ["kept", "kept/old.txt"]
    write_all_atomic({tmp_path / "new/sub/a.txt": "a"})
    assert (tmp_path / "new/sub/a.txt").read_text() == "a"


def test_write_all_atomic_is_all_or_nothing(tmp_path) -> None:
    def fails(path: Path) -> None:
        path.write_text("half")
        raise RuntimeError("the renderer died")

    with pytest.raises(RuntimeError):
        write_all_atomic({tmp_path / "a.txt": "a", tmp_path / "b.bin": b"b", tmp_path / "c.png": fails})
    assert list(tmp_path.iterdir()) == []
    write_all_atomic({tmp_path / "a.txt": "a", tmp_path / "b.bin": b"b",
                      tmp_path / "c.png": lambda p: p.write_text("c")})
    assert snapshot(tmp_path) == {"a.txt": b"a", "b.bin": b"b", "c.png": b"c"}


def fail_writing(monkeypatch, name_prefix: str) -> None:
    """Make the write of the temp file of the output called `name_prefix...` fail half-way (a full disk)."""
    real = Path.write_text

    def write_text(self, data, *args, **kwargs):
        if self.name.startswith(f".{name_prefix}."):
            real(self, data[: len(data) // 2], *args, **kwargs)
            raise OSError(28, "No space left on device")
        return real(self, data, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", write_text)


@pytest.mark.parametrize("failing", ["skills.yaml", "domain.pddl", "problem.pddl", "graph.dot", "graph.png"])
def test_learn_skill_writes_the_library_all_or_nothing(failing, tmp_path, monkeypatch, cli) -> None:


    trace, scene, goal = write_problem_inputs(tmp_path)
    graph = tmp_path / ("graph.png" if failing == "graph.png" else "graph.dot")
    if failing == "graph.png":
        import symbolctl.planning.skillgraph

        def broken(graph_obj, path):
            Path(path).write_bytes(b"\x89PNG half")
            raise RuntimeError("the renderer died")

        monkeypatch.setattr(symbolctl.planning.skillgraph, "plot_skill_graph", broken)
    else:
        fail_writing(monkeypatch, failing)
    before = snapshot(tmp_path)
    code, _, err = cli(["learn-skill", trace, "-c", CONFIG, "-o", tmp_path / "out", "--problem", scene,
                        "--goal", goal, "--graph", graph])
    one_error_line(code, err)
    assert snapshot(tmp_path) == before  # no skills.yaml, domain.pddl, problem.pddl, graph, nor a temp file
    monkeypatch.undo()
    code, _, err = cli(["learn-skill", trace, "-c", CONFIG, "-o", tmp_path / "out", "--problem", scene,
                        "--goal", goal, "--graph", graph])
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["domain.pddl", "problem.pddl", "skills.yaml"]
    assert graph.exists()


@pytest.mark.parametrize("failing", ["plan.yaml", "plan.problem.pddl"])
def test_plan_writes_plan_and_problem_all_or_nothing(failing, tmp_path, scene, monkeypatch, cli) -> None:
    fail_writing(monkeypatch, failing)
    code, _, err = cli(["plan", scene, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "plan.yaml"])
    one_error_line(code, err)
    assert f"{failing}: cannot write: No space left on device" in err
    assert list(tmp_path.iterdir()) == []


def test_failed_replay_records_nothing(tmp_path, plan_file, monkeypatch, cli) -> None:
    import symbolctl.commands.replay
    from symbolctl.sim import TfRecorder

    aborted = []
    real_abort = TfRecorder.abort

    def abort(self):
        aborted.append(self.messages)
        real_abort(self)

    def crashing_replay(planner, sim, *args, **kwargs):
        sim.move_to_scan_pose()  # records a few messages
        raise RuntimeError("the arm controller crashed")

    monkeypatch.setattr(TfRecorder, "abort", abort)
    monkeypatch.setattr(symbolctl.commands.replay, "execute", crashing_replay)
    code, _, err = cli(["replay", plan_file, "-c", CONFIG, "--record", tmp_path / "run.mcap"])
    one_error_line(code, err)
    assert "RuntimeError: the arm controller crashed" in err
    assert aborted and aborted[0] > 0
    assert list(tmp_path.iterdir()) == []


# -- 4. SIGTERM mid-write -----------------------------------------------------------------------------------------

CHILD = """
import sys, time
from pathlib import Path

real_write_text = Path.write_text

def blocking_write_text(self, data, *args, **kwargs):  # half of plan.yaml in its temp file, then wait
    if not self.name.startswith(".plan.yaml."):
        return real_write_text(self, data, *args, **kwargs)
    real_write_text(self, data[: len(data) // 2], *args, **kwargs)
    Path(sys.argv[1]).touch()
    time.sleep(60)

Path.write_text = blocking_write_text
from symbolctl.cli import main
main(sys.argv[2:])
"""


def test_sigterm_during_a_write_leaves_no_temp_file(tmp_path, scene) -> None:
    out = tmp_path / "out"
    out.mkdir()
    ready = tmp_path / "ready"
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(ready), "plan", str(scene), "-l", str(LIBRARY),
                             "-g", str(GOAL), "-c", str(CONFIG), "-o", str(out / "plan.yaml")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 60
        while not ready.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline
            time.sleep(0.05)
        # mid-write: the problem file complete in its temp file, plan.yaml half written in its own
        assert sorted(p.name.split(".")[1] for p in out.iterdir()) == ["plan", "plan"]
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 143 and err == "terminated\n", err
    assert list(out.iterdir()) == []


# -- 5. file modes -----------------------------------------------------------------------------------------------

@pytest.fixture(params=[0o022, 0o027], ids=["umask022", "umask027"])
def umask(request):
    previous = os.umask(request.param)
    yield request.param
    os.umask(previous)


def test_outputs_are_created_with_the_umask(umask, tmp_path, cell_log, scene, cli) -> None:
    """Every kind of output; the skill graph's PNG goes through the one matplotlib writer (plots.save_figure)."""
    from symbolctl.formats.trace import write_trace
    from symbolctl.sim import TfRecorder

    log, config = cell_log
    for fmt, name in (("jsonl", "t.jsonl"), ("mcap", "t.symbols.mcap")):
        code, _, err = cli(["ground", log, "-c", config, "--format", fmt, "-o", tmp_path / name])
        assert code == 0, err
    code, _, err = cli(["plan", scene, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / "plan.yaml"])
    assert code == 0, err
    trace = tmp_path / "demo.jsonl"
    write_trace(demo_trace([reorientation()]), trace)
    code, _, err = cli(["learn-skill", trace, "-c", CONFIG, "-o", tmp_path / "lib", "--graph", tmp_path / "g.png"])
    assert code == 0, err
    with TfRecorder(tmp_path / "run.mcap") as recorder:
        recorder.event(0, "start x")
    outputs = ["t.jsonl", "t.symbols.mcap", "plan.yaml", "plan.problem.pddl", "demo.jsonl", "lib/skills.yaml",
               "lib/domain.pddl", "g.png", "run.mcap"]
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file()) == sorted(outputs)
    for name in outputs:
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~umask, name


def test_snapshots_are_created_with_the_umask(umask, tmp_path) -> None:
    from symbolctl.sim import NoGLBackendError, Simulator

    sim = Simulator.from_cell(__import__("symbolctl.sim.model", fromlist=["x"]).default_cell_path())
    try:
        sim.render(tmp_path / "shot.png")
    except NoGLBackendError as exc:
        pytest.skip(str(exc))
    finally:
        sim.close()
    assert (tmp_path / "shot.png").stat().st_mode & 0o777 == 0o666 & ~umask


# -- 6, 7. plan outputs: named after the plan; the library relative to it; the cell shipped ----------------------

def test_plans_in_one_directory_keep_their_own_problem(tmp_path, scene, cli) -> None:
    for name in ("a.yaml", "b.yaml"):
        code, out, err = cli(["plan", scene, "-l", LIBRARY, "-g", GOAL, "-c", CONFIG, "-o", tmp_path / name, "--json"])
        assert code == 0, err
        assert json.loads(out)["problem"] == str(tmp_path / name.replace(".yaml", ".problem.pddl"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.problem.pddl", "a.yaml", "b.problem.pddl", "b.yaml"]


def test_plan_stores_the_library_relative_to_itself(plan_file, tmp_path, monkeypatch) -> None:
    from symbolctl.formats.plan import read_plan
    from symbolctl.formats.skills import load_library

    stored = yaml.safe_load(plan_file.read_text())["library"]
    assert not Path(stored).is_absolute()
    assert (plan_file.parent / stored).resolve() == LIBRARY.resolve()
    monkeypatch.chdir(tmp_path)  # read from elsewhere, by a relative path to the plan
    plan = read_plan(os.path.relpath(plan_file))
    assert load_library(plan.library).task == "machine_tending"


def test_the_default_cell_ships_in_the_package(tmp_path) -> None:
    from symbolctl.formats.cell_yaml import load_cell
    from symbolctl.sim.model import default_cell_path

    path = default_cell_path()
    assert path.is_file() and path.parent.parent == ROOT / "symbolctl" / "sim"
    assert len(load_cell(path).object("workpiece").stable_poses) == 9
    assert not (ROOT / "demos/machine_tending/cell.yaml").exists()  # one copy


def test_the_package_build_carries_the_cell_and_replay_finds_it_outside_the_repo(tmp_path) -> None:
    """What setuptools puts into the wheel (its build_py step, from pyproject's package data, on a copy of
    the sources), imported from outside the repo: replay's default cell resolves inside it."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "symbolctl", src / "symbolctl", ignore=shutil.ignore_patterns("__pycache__"))
    # build_py is the step of bdist_wheel that collects the files (the venv has no `wheel` for the rest)
    proc = subprocess.run([sys.executable, "-c", "import setuptools; setuptools.setup()", "-q", "build_py",
                           "--build-lib", str(tmp_path / "site")], cwd=src, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    names = {p.relative_to(tmp_path / "site").as_posix() for p in (tmp_path / "site").rglob("*") if p.is_file()}
    assert "symbolctl/sim/assets/cell.yaml" in names and "symbolctl/sim/assets/a0509.xml" in names
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = ("import inspect, symbolctl.cli.replay as replay, symbolctl.sim.model as c\n"
            "import symbolctl.formats.cell_yaml as f\n"
            "assert inspect.signature(replay.command).parameters['cell'].default is None\n"
            "print(c.default_cell_path(), len(f.load_cell(c.default_cell_path()).object('workpiece').stable_poses))\n")
    run = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(tmp_path / "site")})
    assert run.returncode == 0, run.stderr
    assert run.stdout == f"{tmp_path / 'site/symbolctl/sim/assets/cell.yaml'} 9\n"


# -- 8. rosbag2's QoS metadata -----------------------------------------------------------------------------------

def test_recordings_carry_rosbag2_qos_metadata(tmp_path) -> None:
    from mcap.reader import make_reader

    from symbolctl.sim import TfRecorder

    def record(path: Path) -> None:
        with TfRecorder(path) as recorder:
            recorder.sample(0, static=lambda: [], arm=lambda: [], camera=lambda: [])
            recorder.event(5, "start x")

    record(tmp_path / "a.mcap")
    record(tmp_path / "b.mcap")
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    with open(tmp_path / "a.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert metadata == {"rosbag2": {"ROS_DISTRO": "humble"}}  # rosbag2 then reads the QoS as integers
    durability = {}
    for topic, channel in channels.items():
        (profile,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert profile["history"] == 1 and profile["reliability"] == 1 and profile["liveliness"] == 1
        assert profile["deadline"] == {"sec": 9223372036, "nsec": 854775807}
        assert set(profile) == {"history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
                                "liveliness_lease_duration", "avoid_ros_namespace_conventions"}
        durability[topic] = profile["durability"]
    assert durability == {"/tf_static": 1, "/tf": 2, "/demo/events": 2}  # transient local, volatile


# -- 9, 10. the CLI: -h, completion, one-line errors, exit codes ------------------------------------------------

@pytest.mark.parametrize("command", [[], ["evaluate-partition"], ["ground"], ["learn-skill"], ["plan"], ["replay"]])
def test_h_is_help(command, cli) -> None:
    code, out, _ = cli([*command, "-h"])
    assert code == 0 and "Usage:" in out and "-h, --help" in out


def test_shell_completion_follows_typer(cli) -> None:
    code, out, _ = cli(["--help"])
    assert code == 0 and "--install-completion" in out and "--show-completion" in out


def test_an_unexpected_exception_exits_2_in_one_line(monkeypatch, cli) -> None:
    import symbolctl.formats.config

    def boom(path):
        raise RuntimeError("line one\nline two")

    monkeypatch.setattr(symbolctl.formats.config, "load_config", boom)
    code, _, err = cli(["evaluate-partition", CONFIG])
    one_error_line(code, err)
    assert err == "error: RuntimeError: line one line two (run with --debug for the traceback)\n"
    with pytest.raises(RuntimeError, match="line one"):  # --debug: the exception itself, for its traceback
        cli(["--debug", "evaluate-partition", CONFIG])


def test_a_nul_byte_in_a_config_is_one_line(tmp_path, cli) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(CONFIG.read_text().replace("relations:", "rela\0tions:", 1))
    code, _, err = cli(["evaluate-partition", bad])
    one_error_line(code, err)
    assert str(bad) in err


def test_a_megabyte_entity_name_is_cut(tmp_path, cli) -> None:
    from symbolctl.cli import MAX_ERROR_CHARS

    examples = tmp_path / "examples.yaml"
    examples.write_text("version: 1\nconfig: machine_tending.yaml\nexamples:\n"
                        f"  - {{name: x, relation: [Gripper, {'W' * 10**6}], scene: {{}}}}\n")
    code, _, err = cli(["evaluate-partition", CONFIG, "--examples", examples])
    one_error_line(code, err)
    assert len(err) <= MAX_ERROR_CHARS + 1 and "…" in err and str(examples) in err


def test_one_line() -> None:
    from symbolctl.cli import one_line

    assert one_line("a\nb\r\n\tc\u2028d") == "a b c d"
    assert one_line("nul\0 and \x1b[31mred") == "nul\\x00 and \\x1b[31mred"
    cut = one_line("file.yaml: " + "x" * 1000 + ": the problem", 100)
    assert len(cut) == 100 and cut.startswith("file.yaml: x") and cut.endswith(": the problem")


def test_a_recorder_that_fails_to_start_or_to_finish_leaves_nothing(tmp_path, monkeypatch) -> None:
    from symbolctl.sim import record

    def broken_writer(*args, **kwargs):
        raise OSError("no space left on device")

    with monkeypatch.context() as m:
        m.setattr(record, "Writer", broken_writer)
        with pytest.raises(OSError):
            record.TfRecorder(tmp_path / "run.mcap")
    assert list(tmp_path.iterdir()) == []

    class WriterThatCannotFinish(record.Writer):
        def finish(self):
            raise OSError("no space left on device")

    monkeypatch.setattr(record, "Writer", WriterThatCannotFinish)
    recorder = record.TfRecorder(tmp_path / "run.mcap")
    with pytest.raises(OSError):
        recorder.close()
    assert list(tmp_path.iterdir()) == []
