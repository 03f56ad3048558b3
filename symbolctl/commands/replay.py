"""`symbolctl replay`: a plan file replayed on the simulated cell (`symbolctl.execution.replay`), with what
it needs set up: the library, the cell and arm, the perturbations, the recording and the snapshots.

    from pathlib import Path

    from symbolctl.commands.replay import replay
    from symbolctl.formats.config import load_config

    result = replay(Path("plan.yaml"), load_config("configs/machine_tending.yaml"))
    result.success, result.steps[0].outcome
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from symbolctl.errors import ConfigError
from symbolctl.execution.replay import Perturbation, ReplayResult, check_plan, execute, set_up_scene
from symbolctl.formats.config import Config
from symbolctl.planning.waypoints import TaskPlanner, plan_waypoints


def replay(plan_path: Path, config: Config, *, library: Path | None = None, cell: Path | None = None,
           robot: Path | None = None, tcp_site: str | None = None, perturbations: Sequence[str] = (),
           record: Path | None = None, snapshots: Path | None = None, max_replans: int = 5, seed: int = 0,
           physics: bool = False, progress: Callable[[str], None] | None = None) -> ReplayResult:
    """Replay `plan.yaml` on the simulated cell (what `symbolctl replay` does): its steps with its waypoints,
    each re-anchored to the observed pose of its reference entity (`plan_waypoints`).

    Args:
        library: the skill library (default: the one the plan names).
        cell, robot, tcp_site: the simulated cell (default: the machine-tending cell shipped with
            symbolctl) and another MJCF arm.
        perturbations: `Perturbation.parse` texts.
        record: write the run as a ROS 2 MCAP (nothing is left of it when the replay fails).
        snapshots: a directory for a PNG after each step.
        physics: replay under MuJoCo's dynamics (`symbolctl.sim.physics`) instead of kinematics.

    The plan is checked against the config and the library, and every output against the inputs,
    before anything moves. `ReplayResult.record` is `record`.
    """
    from symbolctl.files import check_outputs
    from symbolctl.formats.plan import read_plan
    from symbolctl.formats.skills import DOMAIN_FILE, SKILLS_FILE, load_library
    from symbolctl.sim import Simulator, TfRecorder
    from symbolctl.sim.model import default_cell_path

    default_cell = cell is None
    cell = cell or default_cell_path()
    waypoint_plan = read_plan(plan_path)
    lib_dir = library or (Path(waypoint_plan.library) if waypoint_plan.library else None)
    if lib_dir is None:
        raise ConfigError(f"{plan_path}: the plan names no library: give --library")
    check_outputs([record], [plan_path, config.path, cell, robot, lib_dir / SKILLS_FILE, lib_dir / DOMAIN_FILE,
                             lib_dir], directories=[snapshots])
    planner = TaskPlanner(load_library(lib_dir), config)
    check_plan(waypoint_plan, planner)
    waypoints = plan_waypoints(waypoint_plan, config)
    parsed = [Perturbation.parse(p) for p in perturbations]
    if physics:
        from symbolctl.sim.physics import PhysicsSimulator

        sim = PhysicsSimulator.from_cell(cell, robot=robot, tcp_site=tcp_site, seed=seed)
    else:
        sim = Simulator.from_cell(cell, robot=robot, tcp_site=tcp_site, seed=seed)
    for p in parsed:
        p.check(sim.cell)
    frames = sim.frame_poses()
    for e in config.entities:
        if e.frame not in frames:
            sim.close()
            hint = ("; without --cell the default (machine-tending) cell is used: give the plan's cell with --cell"
                    if default_cell else "")
            raise ConfigError(f"the simulated cell {sim.cell.name!r} ({cell}) has no frame {e.frame!r} for entity "
                              f"{e.name}{hint}")
    try:
        poses = waypoint_plan.initial_poses()
        if poses is not None:
            set_up_scene(sim, config, poses)
        if record is None:
            return execute(planner, sim, waypoint_plan.actions, waypoint_plan.goal, waypoints=waypoints,
                           perturbations=parsed, max_replans=max_replans, snapshots=snapshots, progress=progress)
        with TfRecorder(record) as recorder:
            sim.recorder = recorder
            result = execute(planner, sim, waypoint_plan.actions, waypoint_plan.goal, waypoints=waypoints,
                             perturbations=parsed, max_replans=max_replans, snapshots=snapshots, progress=progress)
            sim.recorder = None
        result.record = str(record)
        return result
    finally:
        sim.close()
