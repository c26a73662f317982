"""Soft contact (§5.3): the force law (5.3.1), the tangential damper in Coulomb's cone, 6-D springs, and the
largest stable semi-implicit Euler step against a bisection by simulation."""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.contact import Contact, jacobian, position_error
from robokit.contact.soft import largest_stable_step, measure_stable_step, soft, stable_step_bound
from robokit.errors import DimensionError, FrameNotFound, InvalidArgument, NonFiniteInput

HALF = 0.1  # free_cube: a 0.2 m cube of 1 kg
G0 = 9.81


def corner(sx: int, sy: int, **kw: object) -> Contact:
    return Contact(
        "cube",
        pin.SE3(np.eye(3), np.array([sx * HALF, sy * HALF, -HALF])),
        anchor=pin.SE3(np.eye(3), np.array([sx * HALF, sy * HALF, 0.0])),
        **kw,  # type: ignore[arg-type]
    )


def four_corners(**kw: object) -> list[Contact]:
    return [corner(sx, sy, **kw) for sx in (-1, 1) for sy in (-1, 1)]


@functools.cache
def point_mass(mass: float = 50.0) -> robokit.Robot:
    """A free body whose one contact sits at its centre of mass (no torque: one mode of effective mass m)."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(joint, pin.Inertia.FromSphere(mass, 0.05), pin.SE3.Identity())
    model.addFrame(pin.Frame("body", joint, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return robokit.Robot(model, name="point_mass")


def cube_state(z: float, v: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    q = pin.neutral(cached_robot("free_cube").model)
    q[2] = z
    return q, np.zeros(6) if v is None else v


def test_normal_force_is_the_clamped_spring_damper_5_3_1() -> None:
    cube = cached_robot("free_cube")
    k, b = 1e4, 50.0
    contact = [corner(1, 1)]
    for depth, rate in [(1e-3, 0.0), (1e-3, -0.05), (1e-3, 0.5), (-1e-3, 0.0)]:  # > 0: penetrating
        q, v = cube_state(HALF - depth, np.array([0, 0, rate, 0, 0, 0.0]))
        s = soft(cube, q, v, np.zeros(6), contact, stiffness=k, damping=b)
        expected = max(k * depth - b * rate, 0.0)  # p = −depth, ṗ = rate
        assert np.allclose(s.forces, [0.0, 0.0, expected], atol=1e-9)
        assert s.method == "soft" and s.converged and s.acceleration is not None and s.velocity is None
    # at rest at the equilibrium penetration m g / (4k) the cube does not accelerate
    q, v = cube_state(HALF - G0 / (4 * k))
    s = soft(cube, q, v, np.zeros(6), four_corners(), stiffness=k, damping=b)
    assert s.acceleration is not None and np.allclose(s.acceleration, 0.0, atol=1e-9)
    assert np.allclose(s.forces.reshape(4, 3)[:, 2], G0 / 4)


def test_motion_is_aba_with_the_contact_forces() -> None:
    cube = cached_robot("free_cube")
    rng = np.random.default_rng(3)
    q, v = cube_state(HALF - 2e-3, rng.normal(size=6) * 0.1)
    tau = rng.normal(size=6)
    contacts = four_corners(mu=0.4)
    s = soft(cube, q, v, tau, contacts, stiffness=1e4, damping=30.0, tangential_damping=100.0)
    J = jacobian(cube, q, contacts)
    a = pin.aba(cube.model, cube.model.createData(), q, v, tau + J.T @ s.forces)
    assert s.acceleration is not None and np.allclose(s.acceleration, a, atol=1e-12)
    assert s.residuals.dynamics < 1e-10 and s.residuals.cone <= 1e-12
    assert s.residuals.constraint == s.residuals.complementarity == 0.0


def test_tangential_damper_opposes_the_slip_and_stays_in_the_cone() -> None:
    cube = cached_robot("free_cube")
    k, mu = 1e4, 0.5
    q, _ = cube_state(HALF - 1e-3)
    slip = np.array([0.3, -0.4, 0.0])
    v = np.concatenate([slip, np.zeros(3)])
    weak = soft(
        cube, q, v, np.zeros(6), [corner(1, 1, mu=mu)], stiffness=k, damping=0.0, tangential_damping=1.0
    )
    assert np.allclose(weak.forces[:2], -1.0 * slip[:2])  # inside the cone: −b_t σ_T
    strong = soft(
        cube, q, v, np.zeros(6), [corner(1, 1, mu=mu)], stiffness=k, damping=0.0, tangential_damping=1e4
    )
    lam = strong.forces
    assert math.isclose(np.linalg.norm(lam[:2]), mu * lam[2], rel_tol=1e-12)  # on the cone's boundary
    assert np.allclose(lam[:2] / np.linalg.norm(lam[:2]), -slip[:2] / np.linalg.norm(slip[:2]))
    free = soft(cube, q, v, np.zeros(6), [corner(1, 1)], stiffness=k, damping=0.0, tangential_damping=1e4)
    assert np.allclose(free.forces[:2], -1e4 * slip[:2])  # no μ: no cap
    q_up, _ = cube_state(HALF + 1e-3)  # apart: no force at all
    apart = soft(cube, q_up, v, np.zeros(6), [corner(1, 1)], stiffness=k, damping=0.0, tangential_damping=1e4)
    assert np.all(apart.forces == 0.0)


def test_frame_contact_is_a_six_dimensional_spring_damper() -> None:
    robot = robokit.serial_chain(7)
    rng = np.random.default_rng(5)
    q, v, tau = rng.uniform(-1, 1, 7), rng.normal(size=7), rng.normal(size=7)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    anchor = robot.data.oMf[robot.frame_id("tip")] * pin.exp6(
        np.array([0.01, 0.02, -0.01, 0.05, -0.02, 0.03])
    )
    contacts = [Contact("tip", kind="frame", anchor=anchor)]
    k, b = 500.0, 7.0
    s = soft(robot, q, v, tau, contacts, stiffness=k, damping=b)
    e, J = position_error(robot, q, contacts), jacobian(robot, q, contacts)
    assert np.allclose(s.forces, -k * e - b * J @ v, atol=1e-12)


def test_stable_step_formula() -> None:
    assert stable_step_bound(10.0) == pytest.approx(0.2)  # 2/ω without damping
    assert stable_step_bound(10.0, 0.5) == pytest.approx(0.2 * (math.sqrt(1.25) - 0.5))
    robot = point_mass()
    q = pin.neutral(robot.model)
    contact = [Contact("body", anchor=pin.SE3.Identity())]
    st = largest_stable_step(robot, q, contact, stiffness=2e4, damping=0.0)
    assert st.dt == pytest.approx(2.0 / math.sqrt(2e4 / 50.0)) and st.per_contact[0] == pytest.approx(st.dt)
    # the four corners of the 1 kg cube: its rocking modes (the largest eigenvalue of the normal block of G_c)
    # are stiffer than one corner's own G_nn, so the coupled bound is below the per-contact one
    cube = cached_robot("free_cube")
    st4 = largest_stable_step(cube, cube_state(HALF)[0], four_corners(), stiffness=1e4, damping=10.0)
    assert st4.dt < float(np.min(st4.per_contact))


def _measure(
    robot: robokit.Robot, q: np.ndarray, contacts: list[Contact], k: float, b: float, v0: np.ndarray
):
    predicted = largest_stable_step(robot, q, contacts, stiffness=k, damping=b).dt
    measured = measure_stable_step(
        robot,
        q,
        v0,
        contacts,
        stiffness=k,
        damping=b,
        duration=1.0,
        min_steps=300,
        rtol=4e-3,
        bracket=(0.8 * predicted, 1.25 * predicted),
    )
    return predicted, measured


def test_largest_stable_step_shrinks_as_the_inverse_square_root_of_k() -> None:
    """Bisection by simulation (semi-implicit Euler, 1 s or at least 300 steps, stable iff the energy above rest
    has not grown) for k = 1e3 … 1e7, damping ratio 0.1: within 2 % of (2/ω)(√(1 + ζ²) − ζ), ∝ k^(−1/2)."""
    mass, zeta = 50.0, 0.1
    robot = point_mass(mass)
    contact = [Contact("body", anchor=pin.SE3.Identity())]
    ks = [1e3, 1e4, 1e5, 1e6, 1e7]
    measured = []
    for k in ks:
        q = pin.neutral(robot.model)
        q[2] = -mass * G0 / k  # at rest on the spring
        b = 2.0 * zeta * math.sqrt(k * mass)
        v0 = np.array([0.0, 0.0, 1e-3 * mass * G0 / math.sqrt(k * mass), 0.0, 0.0, 0.0])  # stays in contact
        predicted, dt = _measure(robot, q, contact, k, b, v0)
        assert abs(dt / predicted - 1.0) < 0.02, (k, dt, predicted)
        measured.append(dt)
    slope = np.polyfit(np.log(ks), np.log(measured), 1)[0]
    assert abs(slope + 0.5) < 0.01


def test_largest_stable_step_of_a_cube_on_four_soft_corners() -> None:
    cube = cached_robot("free_cube")
    k, zeta = 1e5, 0.1
    q, _ = cube_state(HALF - G0 / (4 * k))
    st = largest_stable_step(cube, q, four_corners(), stiffness=k, damping=0.0)
    g_max = st.omega**2 / k
    b = 2.0 * zeta * math.sqrt(k / g_max)
    depth = G0 / (4 * k)
    v0 = (
        np.array([0.0, 0.0, 0.05, 1.0, 0.5, 0.0]) * 0.1 * depth * math.sqrt(k * g_max)
    )  # rocks, stays in contact
    predicted, dt = _measure(cube, q, four_corners(), k, b, v0)
    assert abs(dt / predicted - 1.0) < 0.02


def test_bad_inputs_raise_typed_errors() -> None:
    cube = cached_robot("free_cube")
    q, v = cube_state(HALF)
    tau = np.zeros(6)
    contacts = four_corners()
    with pytest.raises(InvalidArgument):
        soft(cube, q, v, tau, [], stiffness=1.0, damping=0.0)
    with pytest.raises(FrameNotFound):
        soft(cube, q, v, tau, [Contact("nope")], stiffness=1.0, damping=0.0)
    with pytest.raises(InvalidArgument):
        soft(cube, q, v, tau, contacts, stiffness=-1.0, damping=0.0)
    with pytest.raises(InvalidArgument):
        soft(cube, q, v, tau, contacts, stiffness=1.0, damping=-1.0)
    with pytest.raises(NonFiniteInput):
        soft(cube, q, v, np.full(6, np.nan), contacts, stiffness=1.0, damping=0.0)
    with pytest.raises(NonFiniteInput):
        soft(cube, q, v, tau, contacts, stiffness=math.nan, damping=0.0)
    with pytest.raises(DimensionError):
        soft(cube, q, v[:3], tau, contacts, stiffness=1.0, damping=0.0)
    with pytest.raises(InvalidArgument):
        largest_stable_step(cube, q, contacts, stiffness=0.0)
    with pytest.raises(InvalidArgument):
        measure_stable_step(cube, q, v, contacts, stiffness=1e3, damping=1.0, bracket=(1e-2, 1e-3))
    with pytest.raises(InvalidArgument):
        stable_step_bound(0.0)
