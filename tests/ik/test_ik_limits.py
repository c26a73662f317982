"""robokit.ik.limits: which coordinates are limited, the velocity bounds of a ``velocity_limit`` argument, and the
limits as ik.solve prepares them (bounded, wrapped, one-sided, ±DBL_MAX; project, within, wrap)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput
from robokit.ik.limits import UNBOUNDED, JointLimits, joint_limits, limited_coordinates, velocity_limits


def hand_built() -> robokit.Robot:
    """A free-flyer (no position limits), a prismatic joint with ±DBL_MAX (none), a revolute one limited
    on one side, a revolute one with a range of 4π (wrapped) and one with a range < 2π (bounded)."""
    model = pin.Model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    slider = model.addJoint(base, pin.JointModelPZ(), pin.SE3.Identity(), "slider")
    one = model.addJoint(slider, pin.JointModelRX(), pin.SE3.Identity(), "one_sided")
    wrapped = model.addJoint(one, pin.JointModelRY(), pin.SE3.Identity(), "wrapped")
    bounded = model.addJoint(wrapped, pin.JointModelRZ(), pin.SE3.Identity(), "bounded")
    model.appendBodyToJoint(bounded, pin.Inertia.Random(), pin.SE3.Identity())
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    lo[8], hi[8] = -1.0, np.inf  # one_sided
    lo[9], hi[9] = -2.0 * np.pi, 2.0 * np.pi  # wrapped
    lo[10], hi[10] = -2.5, 2.5  # bounded
    return robokit.Robot(model)


def test_limited_coordinates_are_the_two_sided_vector_coordinates() -> None:
    robot = hand_built()
    iq, iv, lo, hi = limited_coordinates(robot)
    assert iq.tolist() == [9, 10] and iv.tolist() == [8, 9]
    np.testing.assert_array_equal(lo, [-2.0 * np.pi, -2.5])
    np.testing.assert_array_equal(hi, [2.0 * np.pi, 2.5])
    panda = robokit.load("panda")
    iq, iv, lo, hi = limited_coordinates(panda)
    assert iq.size == panda.nq and np.all(np.abs(lo) < UNBOUNDED)
    iq, *_ = limited_coordinates(robokit.load("planar_double_pendulum"))  # continuous joints
    assert iq.size == 0


def test_joint_limits_as_the_solver_prepares_them() -> None:
    robot = hand_built()
    limits = JointLimits(robot.model)
    assert not limits.vector_space and not limits.uniform
    assert limits.bq == [8, 10] and limits.bv == [7, 9] and limits.revolute == [False, True]
    assert limits.lo_b == [-1.0, -2.5] and limits.hi_b == [np.inf, 2.5]
    assert limits.wq == [9]
    q = pin.neutral(robot.model)
    q[8], q[9], q[10] = -3.0, 7.0, 3.0 - 2.0 * np.pi - 1.0  # below, a turn above, a turn below
    assert not limits.within(q) and limits.outside_box(q)
    p = limits.project(q)
    assert limits.within(p) and p is not q
    assert p[8] == -1.0 and p[9] == pytest.approx(7.0 - 2.0 * np.pi)
    assert p[10] == pytest.approx(q[10] + 2.0 * np.pi)  # the same angle, inside
    assert limits.project(p) is p
    dlo, dhi = limits.step_bounds(p)
    assert np.isinf(dlo[[0, 1, 2, 3, 4, 5, 6, 8]]).all() and dlo[7] == -1.0 - p[8] and dhi[7] == np.inf


def test_wrap_into_box_moves_revolute_coordinates_by_a_turn_only_when_that_lands_inside() -> None:
    panda = robokit.load("panda", locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    limits = joint_limits(panda)
    assert limits.uniform and limits.full and all(limits.revolute)
    q = panda.q0.copy()
    q[0] = 3.0  # 3 − 2π = −3.28 < −2.8973: no turn lands inside
    assert not limits.wrap_into_box(q) and q[0] == 3.0
    q[0] = 3.5
    assert limits.wrap_into_box(q) and q[0] == pytest.approx(3.5 - 2.0 * np.pi)
    assert joint_limits(panda) is limits  # cached
    panda.model.upperPositionLimit[0] = 2.0
    assert joint_limits(panda) is not limits  # remade when the limits change


def test_velocity_limits() -> None:
    robot = robokit.load("ur5")
    np.testing.assert_array_equal(velocity_limits(robot, 2.0), np.full(6, 2.0))
    v = np.array([1.0, np.inf, 2.0, 3.0, 4.0, 5.0])
    np.testing.assert_array_equal(velocity_limits(robot, v), v)
    model = velocity_limits(robot, "model")
    np.testing.assert_array_equal(
        model, np.where(robot.model.velocityLimit > 0, robot.model.velocityLimit, np.inf)
    )
    free = velocity_limits(hand_built(), "model")  # 0 and ±DBL_MAX: none
    assert np.isinf(free).all()


@pytest.mark.parametrize(
    ("value", "error"),
    [
        (0.0, InvalidArgument),
        (-1.0, InvalidArgument),
        (True, InvalidArgument),
        ("urdf", InvalidArgument),
        (np.ones(5), DimensionError),
        (np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0]), InvalidArgument),
        (np.array([1.0, np.nan, 1.0, 1.0, 1.0, 1.0]), NonFiniteInput),
        (np.inf, NonFiniteInput),
    ],
)
def test_bad_velocity_limits(value: Any, error: type[Exception]) -> None:
    with pytest.raises(error):
        velocity_limits(robokit.load("ur5"), value)
