"""The Configuration the tasks read: kinematics computed once, the accessors against Pinocchio on a fresh data,
staleness detected (another Configuration, a Pinocchio call on robot.data), bad inputs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
)
from robokit.ik.configuration import Configuration
from robokit.ik.tasks import FrameTask, PostureTask

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def panda():
    return cached_robot("panda", FINGERS)


def reference(robot, q, frame, ref=pin.LOCAL):
    """Placement and frame Jacobian on a data of their own."""
    data = robot.model.createData()
    fid = robot.frame_id(frame)
    J = pin.computeFrameJacobian(robot.model, data, q, fid, ref)
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[fid].copy(), J


@pytest.mark.parametrize(
    ("name", "frame"), [("panda", "panda_hand"), ("solo12", "FL_FOOT"), ("talos", "left_sole_link")]
)
def test_accessors_match_pinocchio(name, frame, rng) -> None:
    robot = panda() if name == "panda" else cached_robot(name)
    q = robot.random_configuration(rng)
    c = Configuration(robot, q)
    M, _ = reference(robot, q, frame)
    assert c.placement(frame).isApprox(M, 1e-14)
    for key, ref in (
        ("local", pin.LOCAL),
        ("world", pin.WORLD),
        ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED),
    ):
        np.testing.assert_allclose(c.jacobian(frame, key), reference(robot, q, frame, ref)[1], atol=1e-14)
    np.testing.assert_allclose(c.jacobian(robot.frame_id(frame)), reference(robot, q, frame)[1], atol=1e-14)
    data = robot.model.createData()
    np.testing.assert_allclose(c.com(), pin.centerOfMass(robot.model, data, q), atol=1e-14)
    np.testing.assert_allclose(c.com_jacobian(), pin.jacobianCenterOfMass(robot.model, data, q), atol=1e-14)


def test_q_and_placements_are_copies(rng) -> None:
    robot = panda()
    q = robot.random_configuration(rng)
    c = Configuration(robot, q)
    q[0] += 1.0
    assert c.q[0] == q[0] - 1.0 and not c.q.flags.writeable
    M = c.placement("panda_hand")
    M.translation = np.zeros(3)
    assert np.linalg.norm(c.placement("panda_hand").translation) > 0.0


@pytest.mark.parametrize(
    "move",
    [
        "another configuration",
        "another configuration with jacobians",
        "forwardKinematics",
        "computeJointJacobians then forwardKinematics back",
        "framesForwardKinematics",
    ],
)
def test_a_configuration_is_never_silently_stale(move: str, rng) -> None:
    """Whatever moved robot.data since, each read gives this Configuration's values."""
    robot = panda()
    model, data = robot.model, robot.data
    q, other = robot.random_configuration(rng), robot.random_configuration(rng)
    c = Configuration(robot, q)
    M, J = reference(robot, q, "panda_hand")
    c.jacobian("panda_hand")  # data.J computed for q
    if move == "another configuration":
        Configuration(robot, other).placement("panda_hand")
    elif move == "another configuration with jacobians":
        Configuration(robot, other).jacobian("panda_hand")
    elif move == "forwardKinematics":
        pin.forwardKinematics(model, data, other)
    elif move == "computeJointJacobians then forwardKinematics back":  # oMi is q's again, data.J is not
        pin.computeJointJacobians(model, data, other)
        pin.forwardKinematics(model, data, q)
    else:
        pin.framesForwardKinematics(model, data, other)
    assert not c.is_current() or move == "computeJointJacobians then forwardKinematics back"
    np.testing.assert_allclose(c.jacobian("panda_hand"), J, atol=1e-14)
    assert c.placement("panda_hand").isApprox(M, 1e-14)
    assert c.is_current()
    task = FrameTask(M, "panda_hand")
    np.testing.assert_allclose(task.compute_error(c), 0.0, atol=1e-12)


def test_tree_robots_detect_a_move_of_any_branch(rng) -> None:
    """solo12: moving one leg leaves the other legs' placements: every leaf joint is watched."""
    robot = cached_robot("solo12")
    q = robot.random_configuration(rng)
    c = Configuration(robot, q)
    M = c.placement("HR_FOOT")
    for k in range(7, robot.nq):
        moved = q.copy()
        moved[k] += 0.3
        pin.forwardKinematics(robot.model, robot.data, moved)
        assert not c.is_current(), k
        assert c.placement("HR_FOOT").isApprox(M, 1e-14)


def test_the_kinematics_run_once_per_configuration(rng, kinematics_calls) -> None:
    robot = panda()
    calls = kinematics_calls
    q = robot.random_configuration(rng)
    c = Configuration(robot, q)
    tasks = [
        FrameTask(pin.SE3.Identity(), "panda_hand"),
        FrameTask(pin.SE3.Identity(), "panda_link4"),
        PostureTask(q),
    ]
    for task in tasks:
        task.compute_terms(c)
        task.compute_terms(c)
    c.com_jacobian()
    assert calls == {"fk": 1, "jacobians": 1}


def test_check_false_skips_the_validation(rng) -> None:
    robot = panda()
    q = robot.random_configuration(rng)
    np.testing.assert_array_equal(Configuration(robot, q, check=False).q, q)


def test_bad_inputs_raise_typed_errors() -> None:
    robot = panda()
    with pytest.raises(DimensionError):
        Configuration(robot, np.zeros(9))
    with pytest.raises(NonFiniteInput):
        Configuration(robot, np.full(7, np.nan))
    solo = cached_robot("solo12")
    bad = solo.q0.copy()
    bad[3:7] = 2.0
    with pytest.raises(InvalidConfiguration):
        Configuration(solo, bad)
    with pytest.raises(InvalidArgument):
        Configuration(robot.model, robot.q0)  # type: ignore[arg-type]
    c = Configuration(robot, robot.q0)
    with pytest.raises(FrameNotFound):
        c.placement("panda_hnad")
    with pytest.raises(InvalidArgument, match="reference"):
        c.jacobian("panda_hand", "global")


def test_a_dead_robot_leaves_no_data_behind(rng) -> None:
    """The registry of watched data goes with the robot (its views would otherwise keep every data alive)."""
    import gc
    import weakref

    from robokit.robot import Robot

    base = panda()
    robot = Robot(base.model)
    data = weakref.ref(robot.data)
    Configuration(robot, robot.random_configuration(rng)).jacobian("panda_hand")
    del robot
    gc.collect()
    assert data() is None


def test_a_task_reads_its_own_configuration_after_the_data_moved(rng) -> None:
    """What a task derives once per configuration (its residual) stays that configuration's."""
    robot = panda()
    q, other = robot.random_configuration(rng), robot.random_configuration(rng)
    c = Configuration(robot, q)
    task = FrameTask(c.placement("panda_hand"), "panda_hand")
    e0, J0 = task.compute_error(c), task.compute_jacobian(c)
    Configuration(robot, other).jacobian("panda_hand")
    pin.computeJointJacobians(robot.model, robot.data, other)
    np.testing.assert_array_equal(task.compute_error(c), e0)
    np.testing.assert_allclose(task.compute_jacobian(c), J0, atol=1e-14)
    assert max(task.measure(c)) < 1e-12
