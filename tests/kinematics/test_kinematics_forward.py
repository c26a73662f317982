"""§3.2.1 direct geometry: fast vs textbook vs Pinocchio, the chain product ⁰Mₙ = Π ⁱ⁻¹Pᵢ Kᵢ(qᵢ), and the
closed-form positions of the planar arms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

from robokit import kinematics as fast
from robokit.textbook import kinematics as textbook

ROBOTS = ["panda", "ur5", "talos", "solo12", "planar_2r", "planar_3r", "planar_double_pendulum", "free_cube"]


@pytest.mark.parametrize("name", ROBOTS)
def test_joint_placements_fast_textbook_pinocchio(name: str, rng: np.random.Generator) -> None:
    robot = cached_robot(name)
    model, data = robot.model, robot.model.createData()
    for _ in range(4):
        q = robot.random_configuration(rng)
        pin.forwardKinematics(model, data, q)
        placements, matrices = fast.forward_kinematics(robot, q), textbook.forward_kinematics(robot, q)
        assert len(placements) == len(matrices) == model.njoints
        np.testing.assert_array_equal(matrices[0], np.eye(4))
        for i in range(model.njoints):
            np.testing.assert_allclose(placements[i].homogeneous, data.oMi[i].homogeneous, atol=1e-12)
            np.testing.assert_allclose(matrices[i], data.oMi[i].homogeneous, atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_frame_placements_fast_textbook_pinocchio(name: str, rng: np.random.Generator) -> None:
    robot = cached_robot(name)
    model, data = robot.model, robot.model.createData()
    q = robot.random_configuration(rng)
    pin.framesForwardKinematics(model, data, q)
    for fid, frame in enumerate(model.frames):
        expected = data.oMf[fid].homogeneous
        np.testing.assert_allclose(fast.frame_placement(robot, q, fid).homogeneous, expected, atol=1e-12)
        key = frame.name if robot.frame_id(frame.name) == fid else fid  # names may repeat across frame types
        np.testing.assert_allclose(textbook.frame_placement(robot, q, key), expected, atol=1e-12)
    # by name and by index give the same frame
    last = model.frames[-1].name
    assert fast.frame_placement(robot, q, last).isApprox(fast.frame_placement(robot, q, robot.frame_id(last)))


def test_results_are_independent_copies(rng: np.random.Generator) -> None:
    """Pinocchio's data.oMi and data.oMf are overwritten by the next call; robokit's results are not."""
    robot = cached_robot("panda")
    q1, q2 = robot.random_configuration(rng), robot.random_configuration(rng)
    placements, hand = fast.forward_kinematics(robot, q1), fast.frame_placement(robot, q1, "panda_hand")
    saved = [M.homogeneous.copy() for M in placements], hand.homogeneous.copy()
    fast.forward_kinematics(robot, q2)
    fast.frame_placement(robot, q2, "panda_hand")
    for M, H in zip(placements, saved[0], strict=True):
        np.testing.assert_array_equal(M.homogeneous, H)
    np.testing.assert_array_equal(hand.homogeneous, saved[1])


@pytest.mark.parametrize("name", ["panda", "solo12"])
def test_chain_product_of_joint_transforms(name: str, rng: np.random.Generator) -> None:
    """⁰Mₙ(q) = Π_{i ∈ chain} ⁱ⁻¹Pᵢ Kᵢ(qᵢ) (§3.2.1), built from the fast Kᵢ of :func:`joint_transform`."""
    robot = cached_robot(name)
    model = robot.model
    q = robot.random_configuration(rng)
    leaf = model.njoints - 1
    chain = []
    while leaf > 0:
        chain.insert(0, leaf)
        leaf = model.parents[leaf]
    M = pin.SE3.Identity()
    for i in chain:
        jm = model.joints[i]
        M = M * model.jointPlacements[i] * fast.joint_transform(robot, i, q[jm.idx_q : jm.idx_q + jm.nq])
    assert M.isApprox(fast.forward_kinematics(robot, q)[chain[-1]], 1e-12)


def _tip_x_z(lengths: list[float], angles: np.ndarray) -> tuple[float, float]:
    """Planar arm rotating about y: a rotation θ about y maps e_x to (cos θ, 0, −sin θ)."""
    phi = np.cumsum(angles)
    return float(np.sum(np.multiply(lengths, np.cos(phi)))), float(-np.sum(np.multiply(lengths, np.sin(phi))))


@pytest.mark.parametrize(("name", "lengths"), [("planar_2r", [1.0, 0.8]), ("planar_3r", [1.0, 0.8, 0.5])])
def test_planar_arm_end_effector_closed_form(
    name: str, lengths: list[float], rng: np.random.Generator
) -> None:
    robot = cached_robot(name)
    samples = [robot.random_configuration(rng) for _ in range(20)] + [
        np.zeros(robot.nq),
        np.full(robot.nq, np.pi),
    ]
    for q in samples:
        x, z = _tip_x_z(lengths, q)
        for M in (fast.frame_placement(robot, q, "ee").homogeneous, textbook.frame_placement(robot, q, "ee")):
            np.testing.assert_allclose(M[:3, 3], [x, 0.0, z], atol=1e-12)
            # the orientation is a rotation about y by the sum of the angles
            np.testing.assert_allclose(M[:3, :3], pin.exp3(np.array([0.0, np.sum(q), 0.0])), atol=1e-12)
    # stretched along +x at q = 0
    np.testing.assert_allclose(
        fast.frame_placement(robot, np.zeros(robot.nq), "ee").translation, [sum(lengths), 0, 0], atol=1e-15
    )


def test_double_pendulum_tip_closed_form(rng: np.random.Generator) -> None:
    """Continuous joints store (cos θ, sin θ); rods of 1 m hang along −z at θ = 0."""
    robot = cached_robot("planar_double_pendulum")
    for _ in range(10):
        t1, t2 = rng.uniform(-np.pi, np.pi, size=2)
        q = np.array([np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)])
        tip = [-np.sin(t1) - np.sin(t1 + t2), 0.0, -np.cos(t1) - np.cos(t1 + t2)]
        np.testing.assert_allclose(fast.frame_placement(robot, q, "tip").translation, tip, atol=1e-12)
        np.testing.assert_allclose(textbook.frame_placement(robot, q, "tip")[:3, 3], tip, atol=1e-12)


def test_free_cube_placement_is_its_configuration(rng: np.random.Generator) -> None:
    """The free-flyer root: ⁰M₁ = K₁(q) = (p, R(quaternion)) since its joint placement is the identity."""
    robot = cached_robot("free_cube")
    q = robot.random_configuration(rng)
    assert fast.forward_kinematics(robot, q)[1].isApprox(pin.XYZQUATToSE3(q), 1e-12)


def test_inputs_as_lists_and_integer_arrays() -> None:
    robot = cached_robot("planar_2r")
    expected = fast.frame_placement(robot, np.array([1.0, 0.0]), "ee")
    assert fast.frame_placement(robot, [1, 0], "ee").isApprox(expected)
    assert fast.frame_placement(robot, np.array([1, 0]), "ee").isApprox(expected)
    np.testing.assert_allclose(
        textbook.frame_placement(robot, (1, 0), "ee"), expected.homogeneous, atol=1e-15
    )
