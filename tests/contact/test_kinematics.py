"""The contact kinematics of the core (§5.2, §5.4.1–5.4.3): J_c and γ_c against finite differences on the
manifold, Delassus' matrix by both routes, Pinocchio's constraint Jacobians against robokit's, bad inputs."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.contact import (
    Contact,
    constraint_models,
    delassus,
    drift,
    gap,
    jacobian,
    position_error,
    rigid_constraint_models,
)
from robokit.contact.kinematics import support_masks
from robokit.errors import DimensionError, FrameNotFound, InvalidArgument, NonFiniteInput

STEP = 1e-6
TILTED = (0.3, -0.2, 1.0)


@functools.cache
def chain() -> robokit.Robot:
    return robokit.serial_chain(7)


def _offset(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(pin.rpy.rpyToMatrix(0.2, -0.1, 0.3), np.array([x, y, z]))


#: Per robot: world point (tilted normal), world frame, body–body point, body–body frame contacts.
CASES: dict[str, list[Contact]] = {
    "free_cube": [
        Contact("cube", _offset(0.1, -0.1, -0.1), normal=TILTED),
        Contact("cube", _offset(0.05, 0.02, 0.1), kind="frame"),
    ],
    "solo12": [
        Contact("FL_FOOT", normal=TILTED),
        Contact("HR_FOOT", _offset(0.01, 0.0, -0.02), kind="frame"),
        Contact("FR_FOOT", other="base_link", normal=(0.0, 1.0, 0.2)),
        Contact("HL_FOOT", kind="frame", other="FR_LOWER_LEG"),
    ],
    "talos": [
        Contact("left_sole_link", _offset(0.05, 0.02, 0.0), normal=TILTED),
        Contact("right_sole_link", kind="frame"),
        Contact("arm_left_7_link", other="torso_2_link"),
        Contact("arm_right_7_link", _offset(0.0, 0.03, 0.05), kind="frame", other="leg_left_4_link"),
    ],
    "serial_chain": [
        Contact("tip", normal=TILTED),
        Contact("link3", _offset(0.05, 0.0, 0.01), kind="frame"),
        Contact("tip", other="link2", normal=(1.0, 0.0, 0.0)),
        Contact("link6", kind="frame", other="link1"),
    ],
}


def robot_of(name: str) -> robokit.Robot:
    return chain() if name == "serial_chain" else cached_robot(name)


def random_state(robot: robokit.Robot, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    if robot.model.joints[1].nq == 7:  # free-flyer: a random base pose, the reference posture's joints
        q = robot.q0.copy()
        q[:3] += rng.normal(size=3) * 0.1
        q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3) * 0.5)).coeffs()
        q[7:] += rng.normal(size=robot.nq - 7) * 0.1
    else:
        q = rng.uniform(-1.0, 1.0, robot.nq)
    return q, rng.normal(size=robot.nv)


def placement(robot: robokit.Robot, q: np.ndarray, frame: str | int, local: pin.SE3) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(frame)] * local


def measured(robot: robokit.Robot, q0: np.ndarray, c: Contact):
    """The quantity whose rate at q0 is J_c q̇: the point's position (relative to the other body's point fixed
    on it at q0) in R_c, or the frame's pose relative to its pose at q0 (relative to the other body)."""
    C0 = placement(robot, q0, c.frame, c.placement)
    other = c.other
    O0 = placement(robot, q0, other, pin.SE3.Identity()) if other is not None else None
    if c.kind == "point":
        local = None if O0 is None else O0.actInv(C0.translation)

        def f(q: np.ndarray) -> np.ndarray:
            p = placement(robot, q, c.frame, c.placement).translation
            if local is not None and other is not None:
                p = p - placement(robot, q, other, pin.SE3.Identity()).act(local)
            return c.rotation.T @ p

        return f
    rel0 = C0 if O0 is None else O0.actInv(C0)

    def g(q: np.ndarray) -> np.ndarray:
        C = placement(robot, q, c.frame, c.placement)
        rel = C if other is None else placement(robot, q, other, pin.SE3.Identity()).actInv(C)
        return pin.log6(rel0.actInv(rel)).vector

    return g


@pytest.mark.parametrize("name", list(CASES))
def test_jacobian_is_the_rate_of_the_contact_by_central_differences(name: str) -> None:
    robot = robot_of(name)
    q, v = random_state(robot, 1)
    for c in CASES[name]:
        f = measured(robot, q, c)
        fd = (f(pin.integrate(robot.model, q, STEP * v)) - f(pin.integrate(robot.model, q, -STEP * v))) / (
            2 * STEP
        )
        J = jacobian(robot, q, [c])
        assert np.allclose(J @ v, fd, atol=1e-7 * max(1.0, np.abs(fd).max())), (name, c)


@pytest.mark.parametrize("name", list(CASES))
def test_drift_is_the_rate_of_the_contact_velocity_at_zero_acceleration(name: str) -> None:
    robot = robot_of(name)
    q, v = random_state(robot, 2)
    contacts = CASES[name]
    step = 1e-5
    plus = jacobian(robot, pin.integrate(robot.model, q, step * v), contacts) @ v
    minus = jacobian(robot, pin.integrate(robot.model, q, -step * v), contacts) @ v
    fd = (plus - minus) / (2 * step)
    gamma = drift(robot, q, v, contacts)
    assert np.allclose(gamma, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


@pytest.mark.parametrize("name", list(CASES))
def test_delassus_cholesky_equals_dense_symmetric_psd_and_damping_adds_identity(name: str) -> None:
    robot = robot_of(name)
    q, _ = random_state(robot, 3)
    contacts = CASES[name]
    G = delassus(robot, q, contacts, method="cholesky")
    Gd = delassus(robot, q, contacts, method="dense")
    J = jacobian(robot, q, contacts)
    M = pin.crba(robot.model, robot.model.createData(), q)
    assert np.allclose(G, Gd, atol=1e-9 * np.abs(Gd).max())
    assert np.allclose(Gd, J @ np.linalg.solve(M, J.T), atol=1e-9 * np.abs(Gd).max())
    assert np.allclose(G, G.T, atol=1e-12 * np.abs(G).max())
    assert np.linalg.eigvalsh(0.5 * (G + G.T)).min() > -1e-9 * np.abs(G).max()
    eps = 1e-3
    for method in ("cholesky", "dense"):
        Ge = delassus(robot, q, contacts, method=method, damping=eps)
        assert np.allclose(Ge - np.eye(len(G)) * eps, Gd, atol=1e-9 * np.abs(Gd).max()), method


def test_delassus_of_redundant_contacts_is_singular_and_finite() -> None:
    robot = cached_robot("free_cube")
    corners = [
        Contact("cube", pin.SE3(np.eye(3), np.array([sx * 0.1, sy * 0.1, -0.1])), kind="frame")
        for sx in (-1, 1)
        for sy in (-1, 1)
    ]
    G = delassus(robot, robot.q0, corners)
    assert np.all(np.isfinite(G)) and np.linalg.matrix_rank(G, tol=1e-9 * np.abs(G).max()) == 6
    assert np.allclose(G, delassus(robot, robot.q0, corners, method="dense"), atol=1e-9)


def _anchored(robot: robokit.Robot, q: np.ndarray) -> list[Contact]:
    """Contacts whose anchors are displaced: a world point, a body–body point (anchor in the other), a frame."""
    first = CASES["solo12"]
    C = placement(robot, q, "HR_FOOT", first[1].placement)
    return [
        Contact("FL_FOOT", normal=TILTED, anchor=pin.SE3(np.eye(3), np.array([0.1, 0.2, -0.01]))),
        Contact("FL_FOOT", other="HR_LOWER_LEG", anchor=pin.SE3(np.eye(3), np.array([0.01, 0.02, 0.03]))),
        Contact(
            "HR_FOOT",
            first[1].placement,
            kind="frame",
            anchor=C * pin.exp6(np.array([0.01, 0.02, 0, 0.1, 0, 0.05])),
        ),
    ]


@pytest.mark.parametrize("name", list(CASES))
def test_pinocchio_constraints_jacobian_equals_robokit_jacobian(name: str) -> None:
    robot = robot_of(name)
    q, _ = random_state(robot, 4)
    contacts = CASES[name] + (_anchored(robot, q) if name == "solo12" else [])
    for bilateral in (False, True):
        cms, cds = constraint_models(robot, q, contacts, bilateral=bilateral)
        model, data = robot.model, robot.data
        pin.forwardKinematics(model, data, q)
        pin.computeJointJacobians(model, data, q)
        for cm, cd in zip(cms, cds, strict=True):
            cm.calc(model, data, cd)
        Jp = np.atleast_2d(pin.getConstraintsJacobian(model, data, cms, cds))
        assert np.allclose(Jp, jacobian(robot, q, contacts), atol=1e-12), (name, bilateral)


def _legacy_jacobians(robot: robokit.Robot, q: np.ndarray, contacts: list[Contact]) -> list[np.ndarray]:
    cms, cds = rigid_constraint_models(robot, q, contacts)
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    masks = support_masks(model)
    out = []
    for cm, cd in zip(cms, cds, strict=True):
        cm.calc(model, data, cd)
        J = np.array(cm.jacobian(model, data, cd))
        # the binding returns a matrix it does not zero: only the columns of the joints that move either side are
        # written (a no-compiler CI run once found garbage in Talos' arm columns of a sole's rows)
        J[:, (masks[cm.joint1_id] + masks[cm.joint2_id]) == 0.0] = 0.0
        out.append(J)
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_legacy_rigid_constraint_jacobian_equals_robokit_jacobian_for_world_contacts(name: str) -> None:
    robot = robot_of(name)
    q, _ = random_state(robot, 5)
    world = [c for c in CASES[name] if c.other is None]
    world.append(Contact(world[0].frame, normal=TILTED, anchor=pin.SE3(np.eye(3), np.array([0.1, 0.2, 0.3]))))
    for c, J in zip(world, _legacy_jacobians(robot, q, world), strict=True):
        assert np.allclose(J, jacobian(robot, q, [c]), atol=1e-12), (name, c)


def test_legacy_rigid_constraint_jacobian_of_body_to_body_and_anchored_frames() -> None:
    robot = cached_robot("solo12")
    q, _ = random_state(robot, 6)
    contacts = [c for c in CASES["solo12"] if c.other is not None] + _anchored(robot, q)[2:]
    for c, J in zip(contacts, _legacy_jacobians(robot, q, contacts), strict=True):
        assert np.allclose(J, jacobian(robot, q, [c]), atol=1e-12), c


def test_position_error_and_gap() -> None:
    robot = cached_robot("free_cube")
    q = robot.q0.copy()
    q[2] = 0.3
    below = Contact(
        "cube",
        pin.SE3(np.eye(3), np.array([0.1, 0.1, -0.1])),
        anchor=pin.SE3(np.eye(3), np.array([0.1, 0.1, 0.0])),
    )
    assert np.allclose(position_error(robot, q, [below]), [0.0, 0.0, 0.2])
    assert np.allclose(gap(robot, q, [below]), [0.2])
    assert np.allclose(gap(robot, q, [Contact("cube", penetration=0.004)]), [-0.004])
    weld = Contact("cube", kind="frame")  # no anchor: held where it is
    assert np.all(position_error(robot, q, [weld]) == 0.0)


def test_bad_inputs_raise_typed_errors() -> None:
    robot = cached_robot("solo12")
    q, _ = random_state(robot, 7)
    contacts = CASES["solo12"]
    with pytest.raises(FrameNotFound):
        jacobian(robot, q, [Contact("no_such_frame")])
    with pytest.raises(FrameNotFound):
        jacobian(robot, q, [Contact("FL_FOOT", other="no_such_frame")])
    with pytest.raises(InvalidArgument):
        jacobian(robot, q, [])
    with pytest.raises(InvalidArgument):
        jacobian(robot, q, ["FL_FOOT"])  # type: ignore[list-item]
    with pytest.raises(InvalidArgument):
        jacobian(robot, q, [Contact("FL_FOOT", other="FL_LOWER_LEG")])  # same joint on both sides
    with pytest.raises(DimensionError):
        jacobian(robot, q[:-1], contacts)
    with pytest.raises(NonFiniteInput):
        drift(robot, q, np.full(robot.nv, np.nan), contacts)
    with pytest.raises(InvalidArgument):
        delassus(robot, q, contacts, method="lu")
    with pytest.raises(InvalidArgument):
        delassus(robot, q, contacts, damping=-1.0)
    with pytest.raises(InvalidArgument):
        gap(robot, q, [Contact("FL_FOOT", kind="frame")])
    with pytest.raises(InvalidArgument):
        rigid_constraint_models(robot, q, contacts, baumgarte=(-1.0, 0.0))
    with pytest.raises(InvalidArgument):
        Contact("FL_FOOT", mu=-0.1)
