"""§3.2.2 kinematic Jacobian: fast vs textbook vs Pinocchio in the three references, central finite
differences on the manifold, ν = J v, the changes of reference, the planar 2R closed form, singularities."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit import kinematics as fast
from robokit.textbook import kinematics as textbook

REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD, "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}
#: robot → frames to test: an end effector and a frame deep inside the tree
FRAMES = {
    "panda": ["panda_hand", "panda_link4"],
    "ur5": ["tool0", "forearm_link"],
    "talos": ["gripper_left_base_link", "left_sole_link", "head_2_link"],
    "solo12": ["HR_FOOT", "FL_KFE"],
    "planar_2r": ["ee", "link1"],
    "planar_3r": ["ee"],
    "planar_double_pendulum": ["tip"],
    "free_cube": ["cube"],
}
CASES = [(robot, frame) for robot, frames in FRAMES.items() for frame in frames]


def finite_difference_jacobian(
    robot: robokit.Robot, q: np.ndarray, frame: str, reference: str, eps: float = 1e-6
) -> np.ndarray:
    """Column k from ⁰M_f(q ⊕ ±ε eₖ) (``pin.integrate``), by central differences of
    LOCAL: log6(M⁻¹ M±), WORLD: log6(M± M⁻¹), LOCAL_WORLD_ALIGNED: (p±, log3(R± Rᵀ))."""
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(frame)

    def placement(x: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(model, data, x)
        return data.oMf[fid].copy()

    def delta(M: pin.SE3, N: pin.SE3) -> np.ndarray:
        if reference == "local":
            return pin.log6(M.inverse() * N).vector
        if reference == "world":
            return pin.log6(N * M.inverse()).vector
        return np.concatenate([N.translation - M.translation, pin.log3(N.rotation @ M.rotation.T)])

    M = placement(q)
    J = np.zeros((6, model.nv))
    for k in range(model.nv):
        e = np.zeros(model.nv)
        e[k] = eps
        J[:, k] = delta(M, placement(pin.integrate(model, q, e))) - delta(
            M, placement(pin.integrate(model, q, -e))
        )
        J[:, k] /= 2 * eps
    return J


@pytest.mark.parametrize(("name", "frame"), CASES)
def test_jacobian_fast_textbook_pinocchio(name: str, frame: str, rng: np.random.Generator) -> None:
    robot = cached_robot(name)
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(frame)
    for _ in range(3):
        q = robot.random_configuration(rng)
        for ref, rf in REFERENCES.items():
            expected = pin.computeFrameJacobian(model, data, q, fid, rf)
            J = fast.frame_jacobian(robot, q, frame, ref)
            assert J.shape == (6, robot.nv)
            np.testing.assert_allclose(J, expected, atol=1e-12)
            np.testing.assert_allclose(textbook.frame_jacobian(robot, q, frame, ref), expected, atol=1e-12)
    np.testing.assert_array_equal(
        fast.frame_jacobian(robot, q, frame), fast.frame_jacobian(robot, q, frame, "local")
    )


@pytest.mark.parametrize(("name", "frame"), CASES)
@pytest.mark.parametrize("reference", list(REFERENCES))
def test_jacobian_matches_finite_differences(
    name: str, frame: str, reference: str, rng: np.random.Generator
) -> None:
    robot = cached_robot(name)
    q = robot.random_configuration(rng)
    J_fd = finite_difference_jacobian(robot, q, frame, reference)
    np.testing.assert_allclose(fast.frame_jacobian(robot, q, frame, reference), J_fd, atol=1e-6)
    np.testing.assert_allclose(textbook.frame_jacobian(robot, q, frame, reference), J_fd, atol=1e-6)


@pytest.mark.parametrize(("name", "frame"), CASES)
def test_changes_of_reference_and_velocity(name: str, frame: str, rng: np.random.Generator) -> None:
    """LOCAL_WORLD_ALIGNED = blockdiag(R, R) LOCAL, WORLD = Ad(⁰M_f) LOCAL, and ν_f = J v in each frame."""
    robot = cached_robot(name)
    q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
    oMf = fast.frame_placement(robot, q, frame)
    R, Z = oMf.rotation, np.zeros((3, 3))
    J = {ref: fast.frame_jacobian(robot, q, frame, ref) for ref in REFERENCES}
    np.testing.assert_allclose(J["local_world_aligned"], np.block([[R, Z], [Z, R]]) @ J["local"], atol=1e-12)
    np.testing.assert_allclose(J["world"], oMf.action @ J["local"], atol=1e-12)
    for ref in REFERENCES:
        nu = fast.frame_velocity(robot, q, v, frame, ref)
        assert isinstance(nu, pin.Motion)
        np.testing.assert_allclose(nu.vector, J[ref] @ v, atol=1e-10)
        np.testing.assert_allclose(textbook.frame_velocity(robot, q, v, frame, ref), J[ref] @ v, atol=1e-10)
    # the default reference is LOCAL
    np.testing.assert_allclose(fast.frame_velocity(robot, q, v, frame).vector, J["local"] @ v, atol=1e-10)


def test_velocity_is_the_time_derivative_of_the_placement(rng: np.random.Generator) -> None:
    """ṗ of the frame origin = linear part of the LOCAL_WORLD_ALIGNED twist (talos, free-flyer included)."""
    robot = cached_robot("talos")
    q, v, dt = robot.random_configuration(rng), rng.normal(size=robot.nv), 1e-6
    p = [
        fast.frame_placement(
            robot, pin.integrate(robot.model, q, s * dt * v), "gripper_left_base_link"
        ).translation
        for s in (-1, 1)
    ]
    nu = fast.frame_velocity(robot, q, v, "gripper_left_base_link", "local_world_aligned")
    np.testing.assert_allclose(nu.linear, (p[1] - p[0]) / (2 * dt), atol=1e-6)


def test_planar_2r_closed_form(rng: np.random.Generator) -> None:
    """x = L₁c₁ + L₂c₁₂, z = −(L₁s₁ + L₂s₁₂): ∂(x, z)/∂q in the world axes, and ω = (q̇₁ + q̇₂) e_y."""
    robot = cached_robot("planar_2r")
    L1, L2 = 1.0, 0.8
    for _ in range(10):
        q = robot.random_configuration(rng)
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q.sum()), np.cos(q.sum())
        expected = np.zeros((6, 2))
        expected[0] = [-L1 * s1 - L2 * s12, -L2 * s12]
        expected[2] = [-L1 * c1 - L2 * c12, -L2 * c12]
        expected[4] = [1.0, 1.0]
        for impl in (fast, textbook):
            np.testing.assert_allclose(
                impl.frame_jacobian(robot, q, "ee", "local_world_aligned"), expected, atol=1e-12
            )


@pytest.mark.parametrize("q2", [0.0, 1e-9, np.pi])
def test_singular_configurations(q2: float) -> None:
    """Stretched or folded 2R arm: the position Jacobian loses rank; all paths still agree with FD."""
    robot = cached_robot("planar_2r")
    q = np.array([0.4, q2])
    J = fast.frame_jacobian(robot, q, "ee", "local_world_aligned")
    assert np.linalg.svd(J[[0, 2]], compute_uv=False)[-1] < 1e-8
    np.testing.assert_allclose(textbook.frame_jacobian(robot, q, "ee", "local_world_aligned"), J, atol=1e-12)
    np.testing.assert_allclose(
        finite_difference_jacobian(robot, q, "ee", "local_world_aligned"), J, atol=1e-6
    )


def test_notes_printed_jacobian_needs_the_adjoints(rng: np.random.Generator) -> None:
    """The printed J = [S₁ … Sₙ] (each Sᵢ in its own joint frame) is not the Jacobian; transported by the
    adjoints Ad(⁰Mᵢ) it is (WORLD). For the 2R arm (parallel axes) only the angular rows happen to agree."""
    for name, frame in (("panda", "panda_hand"), ("planar_2r", "ee")):
        robot = cached_robot(name)
        q = robot.random_configuration(rng)
        model = robot.model
        printed = np.zeros((6, robot.nv))
        transported = np.zeros((6, robot.nv))
        oMi = fast.forward_kinematics(robot, q)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            S = fast.joint_motion_subspace(robot, j, q[jm.idx_q : jm.idx_q + jm.nq])
            printed[:, jm.idx_v : jm.idx_v + jm.nv] = S
            transported[:, jm.idx_v : jm.idx_v + jm.nv] = oMi[j].action @ S
        J = fast.frame_jacobian(robot, q, frame, "world")
        if name == "panda":  # the fingers do not carry the hand: zero columns
            transported[:, 7:] = 0.0
        np.testing.assert_allclose(transported, J, atol=1e-12)
        assert np.abs(printed[:3] - J[:3]).max() > 0.1
        if name == "planar_2r":
            np.testing.assert_allclose(printed[3:], J[3:], atol=1e-15)


def test_reference_accepts_pinocchio_enums() -> None:
    robot = cached_robot("ur5")
    q = robot.q0
    for ref, rf in REFERENCES.items():
        np.testing.assert_array_equal(
            fast.frame_jacobian(robot, q, "tool0", rf), fast.frame_jacobian(robot, q, "tool0", ref)
        )
        np.testing.assert_allclose(
            textbook.frame_jacobian(robot, q, "tool0", rf),
            textbook.frame_jacobian(robot, q, "tool0", ref),
            atol=0,
        )
    assert fast.reference_frame("world") is pin.WORLD
    assert set(fast.REFERENCE_FRAMES) == set(REFERENCES)
