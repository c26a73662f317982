"""robokit.load and Robot: every model source, reduced models, name lookups and clear errors."""

from __future__ import annotations

import importlib.resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    JointNotFound,
    ModelFileNotFound,
    ModelLoadError,
    ModelNotFound,
    NonFiniteInput,
)

OWN = {"planar_2r": (2, 2), "planar_3r": (3, 3), "planar_double_pendulum": (4, 2), "free_cube": (7, 6)}


@pytest.mark.parametrize("name", sorted(OWN))
def test_course_models_load_from_package_data(name: str) -> None:
    robot = robokit.load(name)
    assert (robot.nq, robot.nv) == OWN[name]
    assert Path(robot.urdf_path).exists()
    assert robot.collision_model.ngeoms >= 1 and robot.visual_model.ngeoms >= 1
    assert all(body.mass > 0 for body in robot.model.inertias[1:])  # real inertias, no massless links
    files = {p.name for p in importlib.resources.files("robokit.models").iterdir()}
    assert Path(robot.urdf_path).name in files


def test_planar_arm_geometry() -> None:
    robot = cached_robot("planar_3r")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.zeros(3))
    np.testing.assert_allclose(data.oMf[robot.frame_id("ee")].translation, [2.3, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(robot.q0, [0.3, 0.6, -0.4])  # the SRDF "default" posture
    assert len(robot.collision_model.collisionPairs) == 1  # 3 pairs, minus the 2 adjacent ones of the SRDF


@pytest.mark.parametrize(
    ("name", "nq", "nv"),
    [("panda", 9, 9), ("ur5", 6, 6), ("talos", 39, 38), ("solo12", 19, 18), ("double_pendulum", 2, 2)],
)
def test_example_robot_data_models(name: str, nq: int, nv: int) -> None:
    robot = cached_robot(name)
    assert (robot.nq, robot.nv) == (nq, nv)
    assert pin.isNormalized(robot.model, robot.q0)
    assert robot.q_shape == (nq,)
    assert robot.has_normalized_joints == (nq != nv)


def test_reference_posture_comes_from_the_srdf() -> None:
    talos = cached_robot("talos")
    np.testing.assert_allclose(talos.q0, talos.reference_configurations["half_sitting"])
    assert not talos.q0.flags.writeable  # q0 is shared: users copy it before editing


def test_locked_joints_give_a_reduced_model() -> None:
    fingers = ("panda_finger_joint1", "panda_finger_joint2")
    arm = robokit.load("panda", locked_joints=fingers)
    full = cached_robot("panda")
    assert (arm.nq, arm.nv) == (7, 7)
    np.testing.assert_allclose(arm.q0, full.q0[:7])
    d_arm, d_full = arm.model.createData(), full.model.createData()
    pin.framesForwardKinematics(arm.model, d_arm, arm.q0)
    pin.framesForwardKinematics(full.model, d_full, full.q0)
    assert d_arm.oMf[arm.frame_id("panda_hand")].isApprox(d_full.oMf[full.frame_id("panda_hand")])
    opened = robokit.load("panda", locked_joints={"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03})
    pin.framesForwardKinematics(opened.model, d_arm, opened.q0)
    assert d_arm.oMf[opened.frame_id("panda_leftfinger")].translation[1] != pytest.approx(
        d_full.oMf[full.frame_id("panda_leftfinger")].translation[1]
    )
    with pytest.raises(JointNotFound, match="panda_finger_joint1"):
        robokit.load("panda", locked_joints=["panda_finger_joint"])
    with pytest.raises(InvalidConfiguration, match="outside the joint limits"):
        robokit.load("panda", locked_joints={"panda_finger_joint1": 1.0})
    with pytest.raises(DimensionError):
        robokit.load("panda", locked_joints={"panda_finger_joint1": [0.0, 0.0]})


def test_free_flyer_can_be_added_or_removed() -> None:
    floating = robokit.load("ur5", free_flyer=True)
    assert (floating.nq, floating.nv) == (13, 12)
    assert floating.model.joints[1].shortname() == "JointModelFreeFlyer"
    fixed_cube = robokit.load("free_cube", free_flyer=False)
    assert fixed_cube.nq == 0


def test_urdf_path_with_srdf(tmp_path: Path) -> None:
    models = Path(robokit.robot.models_dir())
    robot = robokit.load(models / "planar_3r.urdf", srdf=models / "planar_3r.srdf")
    assert robot.name == "planar_3r" and len(robot.collision_model.collisionPairs) == 1
    no_srdf = robokit.load(str(models / "planar_3r.urdf"))
    assert len(no_srdf.collision_model.collisionPairs) == 0
    np.testing.assert_array_equal(no_srdf.q0, np.zeros(3))


def test_load_errors(tmp_path: Path) -> None:
    with pytest.raises(ModelNotFound) as info:
        robokit.load("pandaa")
    assert isinstance(info.value, KeyError) and "panda" in info.value.closest
    assert "closest: panda" in str(info.value)
    with pytest.raises(ModelFileNotFound):
        robokit.load(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ModelLoadError, match=r"bad\.urdf"):
        robokit.load(bad)
    with pytest.raises(ModelFileNotFound):
        robokit.load(Path(robokit.robot.models_dir()) / "planar_2r.urdf", srdf=tmp_path / "none.srdf")
    with pytest.raises(ModelLoadError, match="its own SRDF"):
        robokit.load("panda", srdf=tmp_path / "x.srdf")


def test_frame_and_joint_lookup() -> None:
    panda = cached_robot("panda")
    assert panda.frame_id("panda_hand") == panda.model.getFrameId("panda_hand")
    assert panda.frame_id(3) == 3
    with pytest.raises(FrameNotFound) as info:
        panda.frame_id("panda_hnd")
    assert isinstance(info.value, KeyError) and info.value.closest[0] == "panda_hand"
    with pytest.raises(FrameNotFound):
        panda.frame_id(panda.model.nframes)  # Pinocchio's "not found" index is not a frame
    with pytest.raises(FrameNotFound):
        panda.frame_id(True)
    assert panda.joint_id("panda_joint7") == 7
    with pytest.raises(JointNotFound, match="panda_joint7"):
        panda.joint_id("panda_joint77")


@pytest.mark.parametrize("name", ["panda", "talos", "solo12", "planar_double_pendulum", "free_cube"])
def test_random_configuration_is_seeded_valid_and_within_limits(name: str) -> None:
    robot = cached_robot(name)
    a, b = robot.random_configuration(7), robot.random_configuration(7)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, robot.random_configuration(8))
    for q in (robot.random_configuration(np.random.default_rng(s)) for s in range(20)):
        assert pin.isNormalized(robot.model, q, 1e-12)
        lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
        for j in robot.model.joints[1:]:
            if j.nq == j.nv:
                s = slice(j.idx_q, j.idx_q + j.nq)
                assert np.all(q[s] >= lo[s]) and np.all(q[s] <= hi[s])


def test_locked_joints_values_are_validated() -> None:
    one = robokit.load("panda", locked_joints="panda_finger_joint1")  # one name, not its letters
    assert one.nq == 8
    with pytest.raises(NonFiniteInput):
        robokit.load("panda", locked_joints={"panda_joint1": np.nan})
    with pytest.raises(NonFiniteInput):
        robokit.load("talos", locked_joints={"root_joint": [0, 0, 1, 0, 0, 0, np.nan]})
    with pytest.raises(InvalidConfiguration, match="normalised"):
        robokit.load("talos", locked_joints={"root_joint": [0, 0, 1, 0, 0, 0, 2.0]})
    fixed = robokit.load("talos", locked_joints={"root_joint": [0, 0, 1.0, 0, 0, 0, 1.0]})
    assert (fixed.nq, fixed.nv) == (32, 32)


def test_random_configuration_of_unbounded_and_composite_joints() -> None:
    model = pin.Model()
    composite = pin.JointModelComposite(pin.JointModelRX())
    composite.addJoint(pin.JointModelRY())
    j = model.addJoint(0, composite, pin.SE3.Identity(), "wrist")
    model.addJoint(j, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.addJoint(j, pin.JointModelPZ(), pin.SE3.Identity(), "slider")
    robot = robokit.Robot(model)
    for seed in range(10):
        q = robot.random_configuration(seed)
        assert np.all(np.isfinite(q)) and pin.isNormalized(model, q, 1e-12)
        assert np.all(np.abs(q[:2]) <= np.pi) and abs(q[6]) <= 1.0


def test_sdf_models_say_why_they_cannot_load() -> None:
    cassie = next(m for m in robokit.available_models() if m.name == "cassie")
    assert "SDF" in cassie.description
    if not hasattr(pin, "buildModelFromSdf"):
        with pytest.raises(ModelLoadError, match="SDFormat"):
            robokit.load("cassie")


def test_unresolved_mesh_paths_hint_at_package_dirs(tmp_path: Path) -> None:
    urdf = tmp_path / "r.urdf"
    urdf.write_text(
        "<robot name='r'><link name='a'><visual><geometry><mesh filename='package://nowhere_pkg/m.stl'/>"
        "</geometry></visual></link></robot>"
    )
    with pytest.raises(ModelLoadError, match="package_dirs"):
        robokit.load(urdf)


def test_serial_chain_is_a_seeded_chain_of_revolute_links() -> None:
    chain = robokit.serial_chain(12, link_length=0.3, rng=4)
    model = chain.model
    assert (chain.nq, chain.nv, model.njoints) == (12, 12, 13)
    assert list(model.parents)[1:] == list(range(12))
    assert all(j.shortname() in ("JointModelRX", "JointModelRY", "JointModelRZ") for j in model.joints[1:])
    assert np.array_equal(model.lowerPositionLimit, -np.pi * np.ones(12))
    # the same seed gives the same chain; the tip is 12 links of 0.3 m away at the neutral configuration
    other = robokit.serial_chain(12, link_length=0.3, rng=4)
    assert [j.shortname() for j in other.model.joints] == [j.shortname() for j in model.joints]
    assert all(a == b for a, b in zip(other.model.inertias, model.inertias, strict=True))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    assert np.allclose(data.oMf[chain.frame_id("tip")].translation, [0.0, 0.0, 12 * 0.3])
    for i in range(1, 13):
        inertia = model.inertias[i]
        assert 0.5 <= inertia.mass <= 2.0 and np.allclose(inertia.lever, [0.0, 0.0, 0.15])
        assert np.all(np.linalg.eigvalsh(inertia.inertia) > 0)
    # the mass matrix of the chain is dense at a random configuration (the point of §5.2's O(n) claim)
    M = pin.crba(model, data, chain.random_configuration(0))
    assert np.all(np.linalg.eigvalsh(M) > 0)


@pytest.mark.parametrize("bad", [0, -3, 2.5, "7", True, 501])
def test_serial_chain_rejects_bad_sizes(bad: object) -> None:
    with pytest.raises(InvalidArgument):
        robokit.serial_chain(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("axes", ["XYZ", "", True, None, ("x", "y", "z")])
def test_serial_chain_rejects_bad_axes(axes: object) -> None:
    with pytest.raises(InvalidArgument, match="axes: expected one of 'xyz', 'random'"):
        robokit.serial_chain(3, axes=axes)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("q0", "error"),
    [
        (["0", "0"], InvalidArgument),  # numpy would read these strings as numbers
        ([True, False], InvalidArgument),
        ([0.0, float("nan")], NonFiniteInput),
        ([0.0, 0.0, 0.0], DimensionError),
    ],
)
def test_robot_checks_its_reference_posture(q0: object, error: type[Exception]) -> None:
    model = cached_robot("planar_2r").model
    with pytest.raises(error, match="q0"):
        robokit.Robot(model, q0=q0)  # type: ignore[arg-type]
    q = np.array([0.1, 0.2])
    robot = robokit.Robot(model, q0=q)
    q[0] = 5.0  # the robot keeps its own copy, read-only
    assert robot.q0[0] == 0.1 and not robot.q0.flags.writeable


def test_robot_refuses_a_reference_posture_with_a_quaternion_that_is_not_unit() -> None:
    model = cached_robot("free_cube").model
    with pytest.raises(InvalidConfiguration, match="q0"):
        robokit.Robot(model, q0=np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0])


def test_serial_chain_rejects_bad_link_length() -> None:
    with pytest.raises(InvalidArgument):
        robokit.serial_chain(3, link_length=0.0)
