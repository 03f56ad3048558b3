"""The collision checker on a hand-built model: a link sweeping past thin posts, a carried box, allowed pairs."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from symbolctl.sim.collision import LOOKAHEAD, CollisionChecker

POST_DEG = 3.0  # the thin post stands 3° from the link's middle position, 0.5 m out

ARM = f"""
<mujoco>
  <worldbody>
    <geom name="table" type="plane" size="2 2 0.01"/>
    <geom name="post" type="box" size="0.001 0.001 0.1"
          pos="{0.5 * math.cos(math.radians(POST_DEG))} {0.5 * math.sin(math.radians(POST_DEG))} 0.3"/>
    <geom name="kerb" type="box" size="0.05 0.3 0.01" pos="-0.6 0 0.06"/>
    <body name="base">
      <geom name="base" type="cylinder" size="0.05 0.1" pos="0 0 0.1"/>
      <body name="link" pos="0 0 0.3">
        <joint name="shoulder" type="hinge" axis="0 0 1" range="-3 3"/>
        <geom name="link" type="capsule" fromto="0 0 0 0.6 0 0" size="0.01"/>
        <site name="tip" pos="0.6 0 0"/>
      </body>
    </body>
    <body name="part" mocap="true" pos="0.6 0 0.1">
      <geom name="part" type="box" size="0.02 0.02 0.05"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(ARM)


def _checker(model: mujoco.MjModel) -> tuple[CollisionChecker, mujoco.MjData]:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return CollisionChecker(model, [model.joint("shoulder").id]), data


def test_a_sweep_through_a_thin_post_is_caught_between_coarse_checks(model) -> None:
    checker, data = _checker(model)
    q0, q1 = np.radians([-30.0]), np.radians([30.0])
    # Checked only every 6° (the waypoints and 9 points between), the post is never touched...
    coarse = [checker.clearance(data, q0 + s * (q1 - q0))[0] for s in np.linspace(0, 1, 11)]
    assert min(coarse) > 0.01
    # ...but the link passes through it, and the checker's own resolution finds it.
    contact = checker.first_contact(data, q0, q1)
    assert contact is not None
    assert (contact.moving, contact.static) == ("link", "post")
    assert contact.depth > 0.005  # the 2 mm post goes right into the 10 mm capsule
    hit_deg = POST_DEG - math.degrees((0.01 + 0.001) / 0.5)  # where the capsule's side first reaches the post
    assert abs(contact.fraction - (hit_deg + 30) / 60) < 0.01
    assert "link hits post (" in contact.describe() and "mm deep) at 5" in contact.describe()


def test_free_space_needs_few_checks_and_finds_nothing(model) -> None:
    checker, data = _checker(model)
    assert checker.first_contact(data, np.radians([-30.0]), np.radians([-10.0])) is None
    # 20° of a 0.61 m lever is 0.21 m of travel: at most 0.21 / LOOKAHEAD checks in free space, plus the ends.
    assert checker.checks <= math.ceil(math.radians(20) * 0.61 / LOOKAHEAD) + 2


def test_allowed_pairs_are_not_contacts(model) -> None:
    checker, data = _checker(model)
    q0, q1 = np.radians([-30.0]), np.radians([30.0])
    assert checker.first_contact(data, q0, q1, allowed=[("post", "link")]) is None


def test_a_carried_object_moves_with_its_carrier_and_is_checked(model) -> None:
    checker, data = _checker(model)
    # The part hangs below the link's tip; turning by 180° takes it over the kerb the link clears.
    q0, q1 = np.radians([0.0]), np.radians([180.0])
    assert checker.first_contact(data, q0, q1, allowed=[("post", "link")]) is None
    contact = checker.first_contact(data, q0, q1, carried={"part": "link"}, allowed=[("post", "link")])
    assert contact is not None and (contact.moving, contact.static) == ("part", "kerb")
    assert contact.depth == pytest.approx(0.02, abs=0.002)  # kerb top at 0.07, part bottom at 0.1 - 0.05 = 0.05
    assert "part" not in {n for pair in [checker.clearance(data, q0)[1] or ()] for n in pair}


def test_the_robot_itself_and_the_table_under_its_base_are_not_contacts(model) -> None:
    checker, data = _checker(model)
    d, pair = checker.clearance(data, np.radians([-90.0]))
    assert pair != ("base", "table") and d > 0


@settings(max_examples=10, deadline=None, derandomize=True)
@given(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), st.booleans())
@example(-0.5, 0.5, False)  # through the post
@example(0.0, 3.0, True)    # the carried part over the kerb
def test_no_contact_is_missed_that_dense_sampling_finds(q0: float, q1: float, carry: bool) -> None:
    model = mujoco.MjModel.from_xml_string(ARM)
    checker, data = _checker(model)
    carried = {"part": "link"} if carry else None
    grid = np.linspace(0.0, 1.0, 301)  # 0.02 rad apart at most: the post spans 0.044 rad of the sweep
    dense = [checker.clearance(data, np.array([q0 + s * (q1 - q0)]), carried=carried)[0] for s in grid]
    contact = checker.first_contact(data, np.array([q0]), np.array([q1]), carried=carried)
    touching = [s for s, d in zip(grid, dense) if d < 0]
    if touching:
        assert contact is not None and contact.fraction <= touching[0] + 1e-9
    if contact is not None:  # and nothing is reported that is not within the margin somewhere
        assert min(dense) < checker.margin + 2e-3
