"""Rigid bilateral contacts (§5.4): the five routes agree, redundant contacts, Baumgarte, the velocity level."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.contact import Contact, jacobian
from robokit.contact.bilateral import BILATERAL_METHODS, bilateral, bilateral_raw
from robokit.contact.kinematics import resolve
from robokit.errors import DimensionError, FrameNotFound, InvalidArgument, NonFiniteInput

FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
SOLES = ("left_sole_link", "right_sole_link")
HALF = 0.1  # free_cube: a 0.2 m cube


def corners(kind: str) -> list[Contact]:
    return [
        Contact("cube", pin.SE3(np.eye(3), np.array([sx * HALF, sy * HALF, -HALF])), kind=kind)
        for sx in (-1, 1)
        for sy in (-1, 1)
    ]


@functools.cache
def chain() -> robokit.Robot:
    return robokit.serial_chain(7)


def state(robot: robokit.Robot, seed: int, scale: float = 0.3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = robot.q0.copy() if robot.model.joints[1].nq == 7 else rng.uniform(-1, 1, robot.nq)
    return q, scale * rng.normal(size=robot.nv), rng.normal(size=robot.nv)


def scenes() -> dict[str, tuple[robokit.Robot, list[Contact]]]:
    return {
        "solo12_points": (cached_robot("solo12"), [Contact(f) for f in FEET]),
        "talos_feet": (cached_robot("talos"), [Contact(f, kind="frame") for f in SOLES]),
        "chain_tip": (chain(), [Contact("tip", kind="frame")]),
    }


def solutions(robot, q, v, tau, contacts, **kw):
    return {m: bilateral(robot, q, v, tau, contacts, method=m, **kw) for m in BILATERAL_METHODS}


@pytest.mark.parametrize("scene", ["solo12_points", "talos_feet", "chain_tip"])
@pytest.mark.parametrize("dt", [None, 1e-3])
def test_the_five_routes_agree(scene: str, dt: float | None) -> None:
    robot, contacts = scenes()[scene]
    q, v, tau = state(robot, 3)
    sols = solutions(robot, q, v, tau, contacts, dt=dt)
    ref = sols["kkt"]
    x_ref = ref.acceleration if dt is None else ref.velocity
    assert x_ref is not None
    for method, s in sols.items():
        x = s.acceleration if dt is None else s.velocity
        assert x is not None and (s.velocity is None) == (dt is None)
        assert s.method == method and s.converged and not s.redundant and s.regularization == 0.0
        assert np.allclose(x, x_ref, atol=1e-8 * max(1.0, np.abs(x_ref).max()), rtol=0), method
        assert np.allclose(s.forces, ref.forces, atol=1e-8 * max(1.0, np.abs(ref.forces).max()), rtol=0), (
            method
        )
        assert s.residuals.dynamics < 1e-8 and s.residuals.constraint < 1e-8, method
        assert s.forces.shape == (sum(c.size for c in contacts),)


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_body_to_body_contacts_agree(dt: float | None) -> None:
    """solo12's foot held on its own base (point), another on a lower leg with an anchor there, a foot on the
    ground: every route holds robokit's constraint (the body–body "pinocchio" route is forwardDynamics(J, γ))."""
    robot = cached_robot("solo12")
    q, v, tau = state(robot, 13)
    anchor = pin.SE3(np.eye(3), np.array([0.01, 0.02, 0.03]))
    contacts = [
        Contact("FR_FOOT", other="base_link"),
        Contact("FL_FOOT", other="HR_LOWER_LEG", anchor=anchor),
    ]
    contacts.append(Contact("HL_FOOT"))
    sols = solutions(robot, q, v, tau, contacts, dt=dt, baumgarte=(10.0, 3.0))
    ref = sols["kkt"]
    x_ref = ref.acceleration if dt is None else ref.velocity
    for method, s in sols.items():
        x = s.acceleration if dt is None else s.velocity
        assert s.converged and s.residuals.constraint < 1e-8, method
        assert np.allclose(x, x_ref, atol=1e-8 * max(1.0, np.abs(x_ref).max())), method


def test_kkt_satisfies_the_equations_of_5_4() -> None:
    robot, contacts = scenes()["talos_feet"]
    q, v, tau = state(robot, 5)
    s = bilateral(robot, q, v, tau, contacts, method="kkt")
    assert s.acceleration is not None
    M = pin.crba(robot.model, robot.model.createData(), q)
    nle = pin.nonLinearEffects(robot.model, robot.model.createData(), q, v)
    J = jacobian(robot, q, contacts)
    assert np.allclose(M @ s.acceleration + nle, tau + J.T @ s.forces, atol=1e-8)  # §5.2
    pin.forwardKinematics(robot.model, robot.data, q, v, s.acceleration)
    for foot in SOLES:  # J_c q̈ + γ_c = 0: the feet do not accelerate (LOCAL spatial acceleration)
        a = pin.getFrameAcceleration(robot.model, robot.data, robot.frame_id(foot), pin.LOCAL).vector
        assert np.allclose(a, 0.0, atol=1e-8)


@pytest.mark.parametrize(
    ("robot_name", "kind"), [("free_cube", "point"), ("free_cube", "frame"), ("solo12", "frame")]
)
@pytest.mark.parametrize("dt", [None, 1e-3])
def test_redundant_contacts_are_detected_and_solved_by_the_proximal_method(
    robot_name: str, kind: str, dt: float | None
) -> None:
    robot = cached_robot(robot_name)
    contacts = corners(kind) if robot_name == "free_cube" else [Contact(f, kind="frame") for f in FEET]
    q = robot.q0.copy()
    v = np.zeros(robot.nv) if dt is None else 0.2 * np.random.default_rng(1).normal(size=robot.nv)
    tau = np.random.default_rng(2).normal(size=robot.nv)
    J = jacobian(robot, q, contacts)
    assert np.linalg.matrix_rank(J) < J.shape[0]
    sols = solutions(robot, q, v, tau, contacts, dt=dt)
    ref = sols["kkt"]
    x_ref = ref.acceleration if dt is None else ref.velocity
    # the minimum-norm forces: −G⁺ a_cf (a_cf = J q̈_f + γ, or J v_f at the velocity level)
    M = pin.crba(robot.model, robot.model.createData(), q)
    G = J @ np.linalg.solve(M, J.T)
    x_free = pin.aba(robot.model, robot.model.createData(), q, v, tau)
    gamma = robokit.contact.drift(robot, q, v, contacts)
    a = J @ x_free + gamma if dt is None else J @ (v + dt * x_free)
    lam_min = -np.linalg.pinv(G, rcond=1e-10) @ a / (1.0 if dt is None else dt)
    for method, s in sols.items():
        x = s.acceleration if dt is None else s.velocity
        assert s.redundant and s.regularization > 0.0 and s.converged, (method, s.reason)
        assert np.allclose(x, x_ref, atol=1e-8, rtol=0), method  # q̈ is unique
        assert np.allclose(s.forces, lam_min, atol=1e-7 * max(1.0, np.abs(lam_min).max()), rtol=0), method
        assert s.residuals.constraint < 1e-8 and s.residuals.dynamics < 1e-8, method


def test_cube_on_four_corners_carries_its_weight_equally() -> None:
    robot = cached_robot("free_cube")
    s = bilateral(robot, robot.q0, np.zeros(6), np.zeros(6), corners("point"), method="schur")
    mg = -robot.model.gravity.linear[2] * sum(i.mass for i in robot.model.inertias)
    assert np.allclose(s.forces.reshape(4, 3), [[0.0, 0.0, mg / 4]] * 4, atol=1e-9)
    assert s.redundant and s.acceleration is not None and np.allclose(s.acceleration, 0.0, atol=1e-12)


def test_a_given_damping_is_the_proximal_weight_and_keeps_the_exact_solution() -> None:
    robot, contacts = scenes()["solo12_points"]
    q, v, tau = state(robot, 7)
    exact = bilateral(robot, q, v, tau, contacts)
    for method in ("kkt", "schur", "pinocchio"):
        s = bilateral(robot, q, v, tau, contacts, method=method, damping=1e-3)
        assert s.regularization == 1e-3 and s.iterations > 1 and s.converged
        assert s.acceleration is not None and exact.acceleration is not None
        assert np.allclose(s.acceleration, exact.acceleration, atol=1e-8)


def test_baumgarte_terms_match_pinocchio_and_are_the_constraint_of_the_solution() -> None:
    robot = cached_robot("solo12")
    q, v, tau = state(robot, 9)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    offset = np.array([0.01, -0.004, -0.01])
    contacts = [
        Contact(f, anchor=pin.SE3(np.eye(3), robot.data.oMf[robot.frame_id(f)].translation + offset))
        for f in FEET
    ]
    gains = (100.0, 20.0)
    sols = solutions(robot, q, v, tau, contacts, baumgarte=gains)
    e = robokit.contact.position_error(robot, q, contacts)
    J, gamma = jacobian(robot, q, contacts), robokit.contact.drift(robot, q, v, contacts)
    for method, s in sols.items():
        assert s.acceleration is not None and s.converged, method
        target = -gamma - gains[0] * e - gains[1] * J @ v
        assert np.allclose(J @ s.acceleration, target, atol=1e-9), method
        assert np.allclose(s.acceleration, sols["kkt"].acceleration, atol=1e-8), method


def test_baumgarte_frame_anchors_displaced() -> None:
    robot = cached_robot("talos")
    q, v, tau = state(robot, 11, scale=0.1)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    twist = np.array([0.01, -0.005, 0.002, 0.01, 0.02, -0.01])
    contacts = [
        Contact(f, kind="frame", anchor=robot.data.oMf[robot.frame_id(f)] * pin.exp6(twist)) for f in SOLES
    ]
    gains = (50.0, 10.0)
    e = robokit.contact.position_error(robot, q, contacts)
    J, gamma = jacobian(robot, q, contacts), robokit.contact.drift(robot, q, v, contacts)
    target = -gamma - gains[0] * e - gains[1] * J @ v
    for method in ("kkt", "pinocchio", "primal_qp"):
        s = bilateral(robot, q, v, tau, contacts, method=method, baumgarte=gains)
        assert s.acceleration is not None and s.converged, method
        assert np.allclose(J @ s.acceleration, target, atol=1e-8), method


def test_baumgarte_frame_anchors_displaced_delassus_routes() -> None:
    robot = cached_robot("talos")
    q, v, tau = state(robot, 11, scale=0.1)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    twist = np.array([0.01, -0.005, 0.002, 0.01, 0.02, -0.01])
    contacts = [
        Contact(f, kind="frame", anchor=robot.data.oMf[robot.frame_id(f)] * pin.exp6(twist)) for f in SOLES
    ]
    ref = bilateral(robot, q, v, tau, contacts, method="kkt", baumgarte=(50.0, 10.0))
    for method in ("schur", "dual_qp"):
        s = bilateral(robot, q, v, tau, contacts, method=method, baumgarte=(50.0, 10.0))
        assert s.acceleration is not None and ref.acceleration is not None
        assert np.allclose(s.acceleration, ref.acceleration, atol=1e-8), method


@pytest.mark.parametrize("dt", [None, 2e-3])
def test_a_displaced_anchor_is_pulled_back_under_simulation(dt: float | None) -> None:
    """A serial chain's tip held by a point contact whose anchor is 1 cm away: with Baumgarte's gains the
    position error decays (semi-implicit Euler, 1 s; τ = G(q) so that only the correction moves the chain)."""
    robot = chain()
    model, data = robot.model, robot.data
    q = np.random.default_rng(4).uniform(-0.5, 0.5, robot.nq)
    pin.framesForwardKinematics(model, data, q)
    anchor = pin.SE3(np.eye(3), data.oMf[robot.frame_id("tip")].translation + np.array([0.01, 0.0, 0.0]))
    contacts = [Contact("tip", anchor=anchor)]
    resolved = resolve(robot, tuple(contacts))
    e0 = np.linalg.norm(robokit.contact.position_error(robot, q, contacts))
    assert abs(e0 - 0.01) < 1e-12
    v, step = np.zeros(robot.nv), 2e-3
    gains = (400.0, 40.0) if dt is None else (1.0 / (10 * step * step), 0.0)
    for _ in range(500):
        tau = pin.computeGeneralizedGravity(model, data, q).copy()
        s = bilateral_raw(model, data, q, v, tau, resolved, method="schur", baumgarte=gains, dt=dt)
        if dt is None:
            assert s.acceleration is not None
            v = v + step * s.acceleration
        else:
            assert s.velocity is not None
            v = s.velocity
        q = pin.integrate(model, q, step * v)
    e1 = np.linalg.norm(robokit.contact.position_error(robot, q, contacts))
    assert e1 < 5e-3 * e0  # 1 cm → < 50 µm (what is left is the step's second-order drift)


def test_bad_inputs_raise_typed_errors() -> None:
    robot, contacts = scenes()["solo12_points"]
    q, v, tau = state(robot, 1)
    with pytest.raises(InvalidArgument, match="kkt"):
        bilateral(robot, q, v, tau, contacts, method="lu")
    with pytest.raises(InvalidArgument):
        bilateral(robot, q, v, tau, [])
    with pytest.raises(FrameNotFound):
        bilateral(robot, q, v, tau, [Contact("no_such_foot")])
    with pytest.raises(InvalidArgument):
        bilateral(robot, q, v, tau, contacts, dt=0.0)
    with pytest.raises(InvalidArgument):
        bilateral(robot, q, v, tau, contacts, dt=-1e-3)
    with pytest.raises(NonFiniteInput):
        bilateral(robot, q, v, np.full(robot.nv, np.nan), contacts)
    with pytest.raises(DimensionError):
        bilateral(robot, q, v, tau[:-1], contacts)
    with pytest.raises(InvalidArgument):
        bilateral(robot, q, v, tau, contacts, damping=-1.0)
    with pytest.raises(InvalidArgument):
        bilateral(robot, q, v, tau, contacts, baumgarte=(1.0,))  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        bilateral(robot, q, v, tau, contacts, baumgarte=(-1.0, 0.0))
    with pytest.raises(InvalidArgument):
        bilateral(robot, q, v, tau, "FL_FOOT")  # type: ignore[arg-type]
