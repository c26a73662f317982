"""A branching tree holding every joint type at once: textbook forward kinematics (the product of ⁱ⁻¹Pᵢ Kᵢ
down each branch, §3.2.1) and Jacobians (§3.2.2) against Pinocchio and finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import every_joint_kind

import robokit
from robokit import kinematics as fast
from robokit.textbook import kinematics as textbook


def every_joint_tree() -> robokit.Robot:
    """Joints added in the order below; joint i hangs on joint (i − 1) // 2 (a binary tree), each with a
    seeded random placement on its parent and an operational frame "tip_i" at a random offset."""
    kinds = every_joint_kind()
    rng = np.random.default_rng(7)
    model = pin.Model()
    for i, jm in enumerate(kinds, start=1):
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.3)
        jid = model.addJoint((i - 1) // 2, jm, placement, f"j{i}")
        assert jid == i
        offset = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.2)
        model.addFrame(pin.Frame(f"tip_{i}", jid, offset, pin.FrameType.OP_FRAME))
    return robokit.Robot(model, name="every_joint_tree")


@pytest.fixture(scope="module")
def tree() -> robokit.Robot:
    return every_joint_tree()


def test_tree_covers_every_joint_type(tree: robokit.Robot) -> None:
    kinds = {j.shortname() for j in tree.model.joints[1:]}
    assert len(kinds) == tree.model.njoints - 1 == 22


def test_tree_forward_kinematics(tree: robokit.Robot, rng: np.random.Generator) -> None:
    model, data = tree.model, tree.model.createData()
    for _ in range(5):
        q = tree.random_configuration(rng)
        pin.framesForwardKinematics(model, data, q)
        for i, (M, H) in enumerate(
            zip(fast.forward_kinematics(tree, q), textbook.forward_kinematics(tree, q), strict=True)
        ):
            np.testing.assert_allclose(M.homogeneous, data.oMi[i].homogeneous, atol=1e-12)
            np.testing.assert_allclose(H, data.oMi[i].homogeneous, atol=1e-12)
        for i in range(1, model.njoints):
            fid = tree.frame_id(f"tip_{i}")
            np.testing.assert_allclose(
                textbook.frame_placement(tree, q, fid), data.oMf[fid].homogeneous, atol=1e-12
            )


@pytest.mark.parametrize("reference", ["local", "world", "local_world_aligned"])
def test_tree_jacobians(tree: robokit.Robot, reference: str, rng: np.random.Generator) -> None:
    """Leaves of the tree (deep chains mixing all types) against Pinocchio and central differences."""
    model, data, eps = tree.model, tree.model.createData(), 1e-6
    rf = fast.reference_frame(reference)
    q = tree.random_configuration(rng)
    for i in range(12, model.njoints):  # the leaves: chains of 3 or 4 joints of mixed types
        frame = f"tip_{i}"
        fid = tree.frame_id(frame)
        expected = pin.computeFrameJacobian(model, data, q, fid, rf)
        np.testing.assert_allclose(fast.frame_jacobian(tree, q, frame, reference), expected, atol=1e-12)
        J = textbook.frame_jacobian(tree, q, frame, reference)
        np.testing.assert_allclose(J, expected, atol=1e-12)
        M = pin.SE3(textbook.frame_placement(tree, q, frame))
        for k in np.flatnonzero(np.abs(J).sum(axis=0)):  # only the columns of the chain
            e = np.zeros(model.nv)
            e[k] = eps
            Mp = pin.SE3(textbook.frame_placement(tree, pin.integrate(model, q, e), frame))
            Mm = pin.SE3(textbook.frame_placement(tree, pin.integrate(model, q, -e), frame))
            if reference == "local":
                col = pin.log6(M.inverse() * Mp).vector - pin.log6(M.inverse() * Mm).vector
            elif reference == "world":
                col = pin.log6(Mp * M.inverse()).vector - pin.log6(Mm * M.inverse()).vector
            else:
                col = np.concatenate(
                    [
                        Mp.translation - Mm.translation,
                        pin.log3(Mp.rotation @ M.rotation.T) - pin.log3(Mm.rotation @ M.rotation.T),
                    ]
                )
            np.testing.assert_allclose(J[:, k], col / (2 * eps), atol=1e-6)
