"""`replay --physics` (`symbolctl.sim.physics`): the part carried by friction, dropped by the opened fingers,
the door moved on its joint by the gripper, and a whole machine-tending replay, deterministic."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from symbolctl.cli import main
from symbolctl.errors import ReplayError
from symbolctl.execution.replay import observed_scene
from symbolctl.formats.cell import Placement
from symbolctl.formats.config import load_config
from symbolctl.formats.goal import load_goal
from symbolctl.formats.plan import write_plan
from symbolctl.formats.skills import load_library, save_library
from symbolctl.geometry.blocks import mass_properties
from symbolctl.geometry.pose import Pose
from symbolctl.grounding.ground import ground_scene
from symbolctl.planning.waypoints import TaskPlanner, resolve_step, waypoint_plan
from symbolctl.sim import dynamics, physics
from symbolctl.sim.model import build_model, default_cell_path
from symbolctl.sim.physics import PhysicsSimulator

ROOT = Path(__file__).resolve().parents[1]
CONFIG_PATH = ROOT / "configs/machine_tending.yaml"
CONFIG = load_config(CONFIG_PATH)
GOAL = load_goal(ROOT / "configs/machine_tending.goal.yaml", CONFIG)
DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # tool z down, the fingers closing along world y
STAND_TOP = 0.04


def _sim() -> PhysicsSimulator:
    return PhysicsSimulator.from_cell(default_cell_path(), noise=False)


def _grasp(sim: PhysicsSimulator) -> np.ndarray:
    """Grasp the workpiece where it starts (Pose 0 on the stand) at its centre, from above; its centre."""
    centre = sim.boxes["workpiece"].position.copy()
    sim.execute_waypoints([{"pose": Pose(centre + [0, 0, 0.1], DOWN), "gripper": None},
                           {"pose": Pose(centre.copy(), DOWN), "gripper": "close"}])
    assert sim.held == "workpiece"
    return centre


def _on_the_stand(sim: PhysicsSimulator) -> bool:
    p, q = sim.boxes["workpiece"]
    upright = abs(abs(q[3]) - 1.0) < 1e-3  # Pose 0 is the identity
    return bool(upright and abs(p[2] - (STAND_TOP + 0.015)) < 1e-3 and np.all(np.abs(p[:2] - [0.40, -0.30]) < 0.08))


def test_the_part_is_a_free_body_carried_by_friction_and_put_back_on_its_support() -> None:
    sim = _sim()
    model = sim.model
    assert model.neq == 0 or all(model.eq_type[i] != mujoco.mjtEq.mjEQ_WELD for i in range(model.neq))
    assert model.jnt_type[model.joint("workpiece").id] == mujoco.mjtJoint.mjJNT_FREE
    centre = _grasp(sim)
    lifted = centre + [0.0, 0.10, 0.15]
    sim.execute_waypoints([{"pose": Pose(centre + [0, 0, 0.15], DOWN), "gripper": None},
                           {"pose": Pose(lifted, DOWN), "gripper": None}])
    carried = sim.boxes["workpiece"].position
    assert carried[2] > centre[2] + 0.14 and np.linalg.norm(carried - sim.tcp().position) < 0.01
    assert all(sim.touches(f, model.body("workpiece").id) for f in sim.finger_bodies)  # held by the fingers
    sim.execute_waypoints([{"pose": Pose(centre + [0, 0, 0.15], DOWN), "gripper": None},
                           {"pose": Pose(centre + [0, 0, 0.001], DOWN), "gripper": "open"},
                           {"pose": Pose(centre + [0, 0, 0.1], DOWN), "gripper": None}])
    assert sim.held is None and _on_the_stand(sim)
    assert sim.tracking_error < 0.005  # the actuators track the planned joint path within 5 mm at the TCP


def test_the_part_drops_when_the_fingers_open_mid_air_and_settles_on_the_stand() -> None:
    sim = _sim()
    centre = _grasp(sim)
    sim.execute_waypoints([{"pose": Pose(centre + [0, 0, 0.08], DOWN), "gripper": None}])
    assert sim.boxes["workpiece"].position[2] > centre[2] + 0.07
    sim.gripper("open")  # 65 mm above the stand: it falls, and comes to rest by contact
    assert sim.held is None and sim.object_speed("workpiece") < physics.SETTLED_SPEED
    assert _on_the_stand(sim)


def test_a_part_that_slips_in_a_weak_grasp_fails_the_move(monkeypatch) -> None:
    monkeypatch.setattr(physics, "FINGER_FORCE", 0.3)  # 0.9 N of friction for a 1.8 N part
    sim = _sim()
    centre = _grasp(sim)
    with pytest.raises(ReplayError, match=r"^lift: workpiece slipped in the grasp \(moved \d+ mm"):
        sim.move_through(Pose(centre + [0, 0, 0.15], DOWN), "lift")


def test_the_gripper_slides_the_door_open_on_its_joint() -> None:
    sim = _sim()
    library = load_library(ROOT / "domains/machine_tending")
    waypoints, _ = resolve_step(library, CONFIG, ("open_door", "MachineDoor"), observed_scene(sim, CONFIG))
    assert sim.joints["door"] == 0.0
    door = sim.model.body("door").id
    sim.execute_waypoints([{"pose": Pose.of(w["position"], w["orientation"]), "gripper": w["gripper"],
                            "label": w["kind"]} for w in waypoints])
    # on its slide joint, pulled by the fingers around its handle: at open (0.4 m) within the lag allowed
    assert sim.data.qpos[sim.model.jnt_qposadr[sim.model.joint("door").id]] > 0.4 - physics.DOOR_LAG
    assert np.allclose(sim.data.xpos[door][[0, 2]], [0.35, 0.35], atol=1e-6)
    assert ground_scene(observed_scene(sim, CONFIG), CONFIG) >= {("isInRelativePosition_46", "WRF", "MachineDoor")}


@pytest.fixture(scope="module")
def physics_replays(tmp_path_factory) -> list[tuple[int, str, list]]:
    """The machine-tending replay from Pose 0 under physics, twice, through the CLI: (exit code, --json, the
    arm's joint configuration at every tick). The second run also records an MCAP and writes snapshots."""
    tmp = tmp_path_factory.mktemp("physics")
    planner = TaskPlanner(load_library(ROOT / "domains/machine_tending"), CONFIG)
    sim = PhysicsSimulator.from_cell(default_cell_path())
    scene = observed_scene(sim, CONFIG)
    state = ground_scene(scene, CONFIG)
    lib_dir = tmp / "lib"
    save_library(planner.library, lib_dir)
    write_plan(waypoint_plan(planner, planner.plan(state, GOAL), state, GOAL, scene, library_path=str(lib_dir)),
               tmp / "plan.yaml")
    runs = []
    for observing in ([], ["--record", str(tmp / "run.mcap"), "--snapshots", str(tmp / "shots")]):
        out, path = io.StringIO(), []
        sample = PhysicsSimulator.sample

        def logged(self, force: bool = False, path=path, sample=sample) -> None:
            if not force:  # once per tick (an event of a recording samples again, at the same time)
                path.append((self.t_ns, tuple(self.q.tolist())))
            sample(self, force)

        with pytest.MonkeyPatch.context() as m, contextlib.redirect_stdout(out):
            m.setattr(PhysicsSimulator, "sample", logged)
            try:
                main(["replay", str(tmp / "plan.yaml"), "--config", str(CONFIG_PATH), "--physics", "--json",
                      *observing])
                code = 0
            except SystemExit as exc:
                code = int(exc.code or 0)
        runs.append((code, out.getvalue(), path))
    assert (tmp / "run.mcap").stat().st_size > 0
    return runs


def test_a_physics_replay_loads_the_machine(physics_replays) -> None:
    code, text, _ = physics_replays[0]
    result = json.loads(text)
    assert code == 0 and result["success"] and result["failure"] is None
    assert [s["skill"] for s in result["steps"]] == ["open_door", "load", "close_door"]
    assert all(s["outcome"] == "ok" for s in result["steps"])


def _without_wall_clock(text: str) -> str:
    """The --json text without its wall-clock figures (the run's seconds, the planner's milliseconds) and
    without what says where a run was recorded (`record`, `snapshots`, `snapshot_note`)."""
    result = json.loads(text)
    for key in ("seconds", "record", "snapshots", "snapshot_note"):
        result.pop(key)
    for step in result["steps"]:
        step.pop("planner_ms")
    return json.dumps(result)


def test_a_physics_replay_is_deterministic_and_recording_does_not_change_it(physics_replays) -> None:
    # The same plan and seed, without and with --record and --snapshots: the same outcome, and the arm at
    # the same joint configuration at every tick of the clock (bit for bit).
    (code_a, a, path_a), (code_b, b, path_b) = physics_replays
    assert code_a == code_b == 0 and '"seconds"' in a and len(path_a) > 1000
    assert _without_wall_clock(a) == _without_wall_clock(b)
    assert path_a == path_b


def _rests(sim: PhysicsSimulator, pose: str) -> tuple[str, float]:
    """Put the workpiece on the stand in `pose` and let 1 s pass: the stable pose it is nearest, and how far (deg)."""
    sim.place("workpiece", Placement(pose, support="stand"))
    sim.wait(1.0)
    nearest, angle = sim.cell.object("workpiece").nearest_stable_pose(sim.boxes["workpiece"].orientation)
    return nearest.name, float(np.rad2deg(angle))


def test_the_workpiece_stays_in_each_of_its_9_stable_poses_on_the_stand() -> None:
    # cell.yaml's centre of mass is the body's (MuJoCo's inertial frame), its mass the aluminium solid's; in each
    # pose it is >= 3.5 mm inside the face it rests on (`sim check`): put there, it stays
    sim = _sim()
    body = sim.model.body("workpiece").id
    obj = sim.cell.object("workpiece")
    volume, centroid, _ = mass_properties(obj.vertices)
    assert np.allclose(sim.model.body_ipos[body], obj.centre_of_mass) and sim.model.body_mass[body] == \
        pytest.approx(dynamics.PART_DENSITY * volume)
    for pose in obj.stable_poses:
        name, angle = _rests(sim, pose.name)
        assert name == pose.name and angle < 1.0, (pose.name, name, angle)
    # uniformly dense (its centre of mass the centroid, 4.5 mm outside Pose 7's face), Pose 7 tips onto Pose 0
    uniform = dataclasses.replace(sim.cell, objects=(dataclasses.replace(obj, centre_of_mass=centroid),))
    assert _rests(PhysicsSimulator(uniform, build_model(uniform, dynamics=dynamics.add_dynamics), noise=False),
                  "Pose 7")[0] == "Pose 0"
