"""§3.1: Kᵢ(qᵢ) and Sᵢ(qᵢ) for every joint type — fast (Pinocchio's JointModel.calc) vs textbook (closed
forms), Sᵢ vs finite differences of Kᵢ on the joint's manifold, the notes' revolute example, bad inputs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import kinematics as fast
from robokit.errors import (
    DimensionError,
    InvalidArgument,
    InvalidConfiguration,
    JointNotFound,
    NonFiniteInput,
    RobokitError,
    UnsupportedJoint,
)
from robokit.textbook import kinematics as textbook

AXIS = np.array([1.0, -2.0, 2.0]) / 3.0


def _composite() -> pin.JointModelComposite:
    jc = pin.JointModelComposite(pin.JointModelRX())
    jc.addJoint(
        pin.JointModelSpherical(), pin.SE3(pin.exp3(np.array([0.2, -0.4, 0.1])), np.array([0.3, 0.0, -0.2]))
    )
    jc.addJoint(pin.JointModelPrismaticUnaligned(AXIS), pin.SE3(np.eye(3), np.array([0.0, 0.5, 0.0])))
    return jc


#: name → factory of every joint type covered (fresh objects: pin.Model.addJoint copies them anyway).
JOINTS = {
    "RX": pin.JointModelRX,
    "RY": pin.JointModelRY,
    "RZ": pin.JointModelRZ,
    "revolute_unaligned": lambda: pin.JointModelRevoluteUnaligned(AXIS),
    "RUBX": pin.JointModelRUBX,
    "RUBY": pin.JointModelRUBY,
    "RUBZ": pin.JointModelRUBZ,
    "PX": pin.JointModelPX,
    "PY": pin.JointModelPY,
    "PZ": pin.JointModelPZ,
    "prismatic_unaligned": lambda: pin.JointModelPrismaticUnaligned(AXIS),
    "HX": lambda: pin.JointModelHX(0.3),
    "HY": lambda: pin.JointModelHY(-0.2),
    "HZ": lambda: pin.JointModelHZ(0.05),
    "helical_unaligned": lambda: pin.JointModelHelicalUnaligned(AXIS, 0.4),
    "spherical": pin.JointModelSpherical,
    "spherical_zyx": pin.JointModelSphericalZYX,
    "planar": pin.JointModelPlanar,
    "translation": pin.JointModelTranslation,
    "free_flyer": pin.JointModelFreeFlyer,
    "universal": lambda: pin.JointModelUniversal(np.array([1.0, 0.0, 0.0]), AXIS),
    "ellipsoid": lambda: pin.JointModelEllipsoid(0.1, 0.2, 0.3),
    "composite": _composite,
}

#: a continuous (unbounded) revolute joint about an unaligned axis can only be built from a model file here
URDF_UNBOUNDED_UNALIGNED = """<robot name="one_joint">
  <link name="a"/><link name="b"/>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/><axis xyz="0 0.6 0.8"/></joint>
</robot>"""


def one_joint_robot(kind: str) -> robokit.Robot:
    model = pin.Model()
    if kind == "revolute_unbounded_unaligned":
        model = pin.buildModelFromXML(URDF_UNBOUNDED_UNALIGNED)
        assert model.joints[1].shortname() == "JointModelRevoluteUnboundedUnaligned"
    else:
        model.addJoint(
            0, JOINTS[kind](), pin.SE3(pin.exp3(np.array([0.3, 0.1, -0.2])), np.array([0.1, 0, 0])), "j"
        )
    return robokit.Robot(model)


def random_joint_q(robot: robokit.Robot, rng: np.random.Generator) -> np.ndarray:
    """A seeded random configuration of the robot's single joint (also for composites)."""
    jm = robot.model.joints[1]
    if jm.shortname() != "JointModelComposite":
        return robot.random_configuration(rng)
    quat = rng.normal(size=4)
    return np.concatenate([[rng.uniform(-np.pi, np.pi)], quat / np.linalg.norm(quat), [rng.uniform(-1, 1)]])


ALL_KINDS = [*JOINTS, "revolute_unbounded_unaligned"]


@pytest.mark.parametrize("kind", ALL_KINDS)
def test_fast_matches_textbook(kind: str, rng: np.random.Generator) -> None:
    robot = one_joint_robot(kind)
    jm = robot.model.joints[1]
    for _ in range(5):
        q = random_joint_q(robot, rng)
        K_fast, S_fast = fast.joint_transform(robot, "j", q), fast.joint_motion_subspace(robot, "j", q)
        K_text, S_text = textbook.joint_transform(robot, 1, q), textbook.joint_motion_subspace(robot, 1, q)
        assert isinstance(K_fast, pin.SE3)
        assert S_fast.shape == S_text.shape == (6, jm.nv)
        np.testing.assert_allclose(K_fast.homogeneous, K_text, atol=1e-12)
        np.testing.assert_allclose(S_fast, S_text, atol=1e-12)
        # Kᵢ excludes the joint placement ⁱ⁻¹Pᵢ: ⁰M₁ = ⁰P₁ K₁ (§3.2.1)
        oM1 = textbook.forward_kinematics(robot, q)[1]
        np.testing.assert_allclose(oM1, robot.model.jointPlacements[1].homogeneous @ K_text, atol=1e-12)


@pytest.mark.parametrize("kind", ALL_KINDS)
def test_motion_subspace_is_derivative_of_joint_transform(kind: str, rng: np.random.Generator) -> None:
    """Kᵢ(q)⁻¹ Kᵢ(q ⊕ ε eₖ) = exp(ε Sᵢ eₖ) + O(ε²): column k of Sᵢ by central differences of log6."""
    robot = one_joint_robot(kind)
    model, eps = robot.model, 1e-6
    for _ in range(3):
        q = random_joint_q(robot, rng)
        K = fast.joint_transform(robot, 1, q)
        S_fd = np.zeros((6, model.nv))
        for k in range(model.nv):
            e = np.zeros(model.nv)
            e[k] = eps
            plus = pin.log6(K.inverse() * fast.joint_transform(robot, 1, pin.integrate(model, q, e))).vector
            minus = pin.log6(K.inverse() * fast.joint_transform(robot, 1, pin.integrate(model, q, -e))).vector
            S_fd[:, k] = (plus - minus) / (2 * eps)
        np.testing.assert_allclose(textbook.joint_motion_subspace(robot, 1, q), S_fd, atol=1e-7)


def test_revolute_z_matches_the_notes() -> None:
    """§3.1.1/§3.1.2: K(q) = [[cos q, −sin q, 0, 0], [sin q, cos q, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
    S = (0, 0, 0, 0, 0, 1)."""
    robot = one_joint_robot("RZ")
    for q in (0.0, 0.7, -2.5, np.pi):
        c, s = np.cos(q), np.sin(q)
        K = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
        np.testing.assert_allclose(fast.joint_transform(robot, 1, [q]).homogeneous, K, atol=1e-15)
        np.testing.assert_allclose(textbook.joint_transform(robot, 1, [q]), K, atol=1e-15)
        np.testing.assert_array_equal(
            fast.joint_motion_subspace(robot, 1, [q]), [[0], [0], [0], [0], [0], [1]]
        )


def test_closed_forms_of_simple_joints() -> None:
    q = np.array([0.4, -1.1, 2.0])
    np.testing.assert_allclose(textbook.joint_transform(one_joint_robot("translation"), 1, q)[:3, 3], q)
    np.testing.assert_allclose(
        textbook.joint_motion_subspace(one_joint_robot("free_flyer"), 1, [1, 2, 3, 0, 0, 0, 1]), np.eye(6)
    )
    # helical: a screw of pitch h: after one turn the child has moved 2π h along the axis, unrotated
    K = textbook.joint_transform(one_joint_robot("helical_unaligned"), 1, [2 * np.pi])
    np.testing.assert_allclose(
        K, np.block([[np.eye(3), (2 * np.pi * 0.4 * AXIS)[:, None]], [np.zeros((1, 3)), 1]]), atol=1e-12
    )
    # continuous joint: (cos θ, sin θ) and the angle θ give the same placement as a bounded revolute joint
    theta = 0.83
    np.testing.assert_allclose(
        textbook.joint_transform(one_joint_robot("RUBY"), 1, [np.cos(theta), np.sin(theta)]),
        textbook.joint_transform(one_joint_robot("RY"), 1, [theta]),
        atol=1e-15,
    )


def test_near_singular_joint_configurations() -> None:
    """Spherical ZYX at the gimbal lock (pitch ±π/2): Sᵢ loses rank, and both paths still agree."""
    robot = one_joint_robot("spherical_zyx")
    for pitch in (np.pi / 2, np.pi / 2 - 1e-9, -np.pi / 2):
        q = np.array([0.3, pitch, -0.5])
        S = fast.joint_motion_subspace(robot, 1, q)
        np.testing.assert_allclose(S, textbook.joint_motion_subspace(robot, 1, q), atol=1e-12)
        assert np.linalg.svd(S[3:], compute_uv=False)[-1] < 1e-8
    # a free-flyer quaternion close to −1 (same rotation as +1: the double cover)
    ff = one_joint_robot("free_flyer")
    K1 = fast.joint_transform(ff, 1, [0, 0, 0, 0, 0, 0, 1.0])
    K2 = textbook.joint_transform(ff, 1, [0, 0, 0, 0, 0, 0, -1.0])
    np.testing.assert_allclose(K1.homogeneous, K2, atol=1e-15)


@pytest.mark.parametrize("impl", [fast, textbook], ids=["fast", "textbook"])
def test_bad_joint_inputs(impl: object) -> None:
    sph = one_joint_robot("spherical")
    with pytest.raises(DimensionError) as err:
        impl.joint_transform(sph, "j", np.zeros(3))  # type: ignore[attr-defined]
    assert err.value.expected == (4,) and err.value.received == (3,)
    with pytest.raises(InvalidConfiguration, match="norm"):
        impl.joint_motion_subspace(sph, "j", [0.0, 0.0, 0.0, 2.0])  # type: ignore[attr-defined]
    with pytest.raises(NonFiniteInput):
        impl.joint_transform(sph, "j", [0.0, 0.0, np.nan, 1.0])  # type: ignore[attr-defined]
    with pytest.raises(InvalidConfiguration, match="unit complex"):
        impl.joint_transform(one_joint_robot("RUBZ"), 1, [1.0, 1.0])  # type: ignore[attr-defined]
    with pytest.raises(InvalidConfiguration, match="norm"):  # the quaternion inside a composite joint
        impl.joint_transform(one_joint_robot("composite"), 1, [0.1, 0, 0, 0, 0.5, 0.2])  # type: ignore[attr-defined]
    with pytest.raises(JointNotFound) as missing:
        impl.joint_transform(sph, "jj", np.array([0, 0, 0, 1.0]))  # type: ignore[attr-defined]
    assert "j" in missing.value.closest
    with pytest.raises(InvalidArgument, match="universe"):
        impl.joint_transform(sph, 0, np.array([0, 0, 0, 1.0]))  # type: ignore[attr-defined]


def test_mimic_joint_is_refused_with_a_typed_error() -> None:
    model = pin.Model()
    leader = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "leader")
    model.addJoint(
        leader, pin.JointModelMimic(model.joints[leader], 2.0, 0.1), pin.SE3.Identity(), "follower"
    )
    robot = robokit.Robot(model)
    for impl in (fast, textbook):
        with pytest.raises(UnsupportedJoint, match="mimic") as err:
            impl.joint_transform(robot, "follower", np.zeros(0))
        assert isinstance(err.value, RobokitError) and isinstance(err.value, NotImplementedError)
    with pytest.raises(UnsupportedJoint):
        textbook.forward_kinematics(robot, np.array([0.3]))
