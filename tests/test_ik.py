"""The two IK solvers on the cell's arm: mink (`MinkArmIk`) agrees with the simulator's damped least squares."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from symbolctl.geometry import so3
from symbolctl.sim import Simulator
from symbolctl.sim.ik import ArmIk, MinkArmIk
from symbolctl.sim.model import default_cell_path

DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # tool z pointing down (the scan pose's orientation)


def _tool(z: list[float], y: list[float]) -> np.ndarray:
    z_a = np.asarray(z, float) / np.linalg.norm(z)
    y_a = np.asarray(y, float) - (np.asarray(y, float) @ z_a) * z_a
    y_a /= np.linalg.norm(y_a)
    return so3.from_matrix(np.stack([np.cross(y_a, z_a), y_a, z_a], axis=1))[0]


@pytest.fixture(scope="module")
def sim() -> Simulator:
    return Simulator.from_cell(default_cell_path())


def _solvers(sim: Simulator, **mink_options) -> tuple[ArmIk, MinkArmIk]:
    cm = sim.cm
    return (ArmIk(sim.model, cm.tcp_site, cm.arm_joints, cm.home),
            MinkArmIk(sim.model, cm.tcp_site, cm.arm_joints, cm.home, **mink_options))


@pytest.mark.parametrize("target", [((0.45, -0.2, 0.2), DOWN), ((0.3, 0.3, 0.4), _tool([1, 0, -1], [0, 1, 0])),
                                    ((0.5, -0.1, 0.15), _tool([0, -1, -1], [1, 0, 0]))])
def test_mink_reaches_what_damped_least_squares_reaches_on_the_same_branch(sim, target) -> None:
    dls, mink = _solvers(sim)
    a = dls.solve(np.array(target[0]), target[1], sim.q)
    b = mink.solve(np.array(target[0]), target[1], sim.q)
    again = mink.solve(np.array(target[0]), target[1], sim.q)
    assert a.reached and b.reached
    assert np.max(np.abs(a.q - b.q)) < 1e-3
    assert np.array_equal(b.q, again.q)
    assert np.all(b.q >= mink.lower) and np.all(b.q <= mink.upper)
    p, q = mink.fk(b.q)
    assert np.linalg.norm(p - target[0]) < 1e-3


def test_mink_keeps_the_given_geom_pairs_apart(sim) -> None:
    # The stand's top, and a TCP target 2 cm inside it: reachable when nothing collides.
    model = sim.model
    stand = model.geom("stand").id
    hand = [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name in
            ("tool0", "finger_left", "finger_right")]
    top = sim.cell.support("stand")
    target = np.array([*top.pose.position[:2], top.top - 0.02])
    _, free = _solvers(sim)
    assert free.solve(target, DOWN, sim.q).reached
    saved = model.geom_contype.copy(), model.geom_conaffinity.copy()
    try:  # mink's limit keeps only pairs MuJoCo's contype/conaffinity filter would collide
        model.geom_contype[hand + [stand]] = 1
        model.geom_conaffinity[hand + [stand]] = 1
        # No restarts: a random seed inside the stand would stay inside (the limit only stops approaches).
        _, guarded = _solvers(sim, collision_pairs=[(hand, [stand])], restarts=0)
        result = guarded.solve(target, DOWN, sim.q)
        assert not result.reached
        data = mujoco.MjData(model)
        data.qpos[:] = sim.cm.home
        data.qpos[guarded.qadr] = result.q
        mujoco.mj_kinematics(model, data)
        fromto = np.zeros(6)
        assert min(mujoco.mj_geomDistance(model, data, g, stand, 0.1, fromto) for g in hand) > 0
    finally:
        model.geom_contype[:], model.geom_conaffinity[:] = saved
