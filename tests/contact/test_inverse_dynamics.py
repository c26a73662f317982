"""Inverse dynamics with contacts (§5.6): robokit.contact.inverse_dynamics against Pinocchio and against the
forward dynamics of the same contacts.

- Pinocchio's ``contactInverseDynamics`` (compliant point contacts, Todorov's inverse dynamics) and the rigid QP
  answer the same question only when the contact forces are not needed (a fixed-base arm whose held contact
  does not move: both give λ = 0 and τ = RNEA); on the floating base its τ = RNEA(q, q̇, q̈) − J_cᵀλ, evaluated
  at the QP's (q̈, λ), reproduces the QP's τ with zeros on the base rows (an independent equation of motion).
- The τ of the QP fed to the contact forward dynamics (Pinocchio's ``constraintDynamics``, and a dense KKT
  solve) gives back the QP's q̈ and λ: inverse and forward dynamics agree.
- A closed loop (solo12 standing, its base swaying) under the QP as a controller.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit.contact import Contact, drift, jacobian, rigid_constraint_models
from robokit.contact.constraints import _frames
from robokit.contact.inverse_dynamics import (
    AccelerationTask,
    InverseDynamics,
    InverseDynamicsSolution,
    inverse_dynamics_qp,
)
from robokit.contact.kinematics import (
    check_contacts,
    drift_raw,
    jacobian_raw,
    position_error,
    position_error_raw,
    resolve,
)
from robokit.dynamics import simulate
from robokit.errors import DimensionError, FrameNotFound, InvalidArgument, NonFiniteInput
from robokit.ik.configuration import Configuration
from robokit.ik.tasks import ComTask, FrameTask, OrientationTask, PositionTask, PostureTask

FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")


@pytest.fixture(scope="module")
def solo() -> robokit.Robot:
    return robokit.load("solo12")


def _feet(robot: robokit.Robot, q: np.ndarray, mu: float | None = 0.7) -> list[Contact]:
    """The four point feet, anchored where they are at q."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return [
        Contact(f, mu=mu, anchor=pin.SE3(np.eye(3), data.oMf[robot.frame_id(f)].translation.copy()))
        for f in FEET
    ]


def _standing_tasks(robot: robokit.Robot, q: np.ndarray) -> list[AccelerationTask]:
    data = robot.model.createData()
    c0 = pin.centerOfMass(robot.model, data, q)
    return [
        AccelerationTask(ComTask(c0), kp=100.0, weight=10.0),
        AccelerationTask(OrientationTask(np.eye(3), "base_link"), kp=100.0),
        AccelerationTask(PostureTask(q, weights=[0.0] * 6 + [1.0] * 12), kp=10.0, weight=1e-4),  # joints only
    ]


def _mass_matrix(robot: robokit.Robot, q: np.ndarray) -> np.ndarray:
    M = pin.crba(robot.model, robot.model.createData(), q)
    return np.triu(M) + np.triu(M, 1).T


def _kkt(robot, q, v, tau, contacts, baumgarte=(0.0, 0.0)):
    """Bilateral contact forward dynamics, dense KKT: M q̈ − J_cᵀλ = τ − h, J_c q̈ = −γ_c − K_p e − K_d J_c q̇."""
    model, data = robot.model, robot.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    resolved = resolve(robot, check_contacts(contacts))
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    gamma = drift_raw(model, data, resolved)
    pin.computeJointJacobians(model, data, q)
    J = jacobian_raw(model, data, resolved)
    rhs = -gamma - baumgarte[0] * position_error_raw(data, resolved) - baumgarte[1] * (J @ v)
    m = J.shape[0]
    K = np.block([[M, -J.T], [J, np.zeros((m, m))]])
    x = np.linalg.solve(K, np.concatenate([tau - h, rhs]))
    return x[: model.nv], x[model.nv :]


def _state(robot: robokit.Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A standing state perturbed: joints moved a little, base and joints moving."""
    q = robot.q0.copy()
    q[7:] += rng.normal(scale=0.05, size=robot.nv - 6)
    v = rng.normal(scale=0.2, size=robot.nv)
    return q, v


def _feasible_motion(robot, q, v, contacts, rng):
    """A (q̈*, λ*) consistent with the contacts and an unactuated base: the forward dynamics of random joint
    torques with the feet held."""
    tau = np.zeros(robot.nv)
    tau[6:] = rng.normal(scale=0.5, size=robot.nv - 6)
    return _kkt(robot, q, v, tau, contacts)


def _posture_acceleration(robot, q, qdd, weight=1.0):
    """A posture task at the current q (e = 0, J = I) that asks exactly q̈ (K_p = K_v = 0, a* = q̈)."""
    return AccelerationTask(PostureTask(q), kp=0.0, kv=0.0, acceleration=qdd, weight=weight)


# -- (i) against Pinocchio ---------------------------------------------------------------------------------------


def test_fixed_base_held_contact_matches_contact_inverse_dynamics() -> None:
    """Panda, its hand held where it is (v = 0, J_c q̈* = 0): Pinocchio's contactInverseDynamics has no contact
    velocity to resist, λ = 0 and τ = RNEA; the QP, whose only regularisation is on λ, gives the same."""
    robot = robokit.load("panda", locked_joints=("panda_finger_joint1", "panda_finger_joint2"))
    model, rng = robot.model, np.random.default_rng(1)
    q, v = robot.q0.copy(), np.zeros(robot.nv)
    contacts = [Contact("panda_hand", mu=0.5)]
    J = jacobian(robot, q, contacts)
    N = np.eye(robot.nv) - np.linalg.pinv(J) @ J
    qdd = N @ rng.normal(size=robot.nv)  # keeps the hand still
    sol = inverse_dynamics_qp(
        robot, q, v, [_posture_acceleration(robot, q, qdd)], contacts, regularization=(0.0, 0.0, 1.0)
    )
    assert sol.success
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    cms, cds = _point_models(robot, data, contacts)
    pin.computeJointJacobians(model, data, q)
    for cm, cd in zip(cms, cds, strict=True):
        cm.calc(model, data, cd)
    ok, tau_pin, lam_pin = pin.contactInverseDynamics(
        model, data, q, v, qdd, 1e-3, cms, cds, np.zeros(3), pin.ProximalSettings(1e-12, 1e-12, 1e-6, 50)
    )
    assert ok
    np.testing.assert_allclose(sol.acceleration, qdd, atol=1e-8)
    np.testing.assert_allclose(lam_pin, 0.0, atol=1e-8)  # J_c q̈* = 0 to rounding, over R = 1e-6
    np.testing.assert_allclose(sol.forces, lam_pin, atol=1e-8)
    np.testing.assert_allclose(sol.torque, tau_pin, atol=1e-8)
    np.testing.assert_allclose(sol.torque, pin.rnea(model, model.createData(), q, v, qdd), atol=1e-8)


def _point_models(robot, data, contacts):
    """Pinocchio's PointContactConstraintModel list for ``contacts`` (the frames of robokit's conventions)."""
    cms = pin.StdVec_PointContactConstraintModel()
    for r in resolve(robot, check_contacts(contacts)):
        M1, M2 = _frames(data, r)
        cm = pin.PointContactConstraintModel(robot.model, r.other_joint, M1, r.joint, M2)
        cm.setFriction(r.contact.mu or 0.0)
        cms.append(cm)
    return cms, pin.StdVec_PointContactConstraintData([cm.createData() for cm in cms])


def test_floating_base_against_pinocchio_rnea_and_minimum_norm_forces(solo) -> None:
    """solo12, four feet, a feasible q̈* asked by a posture task on every joint: the QP returns q̈*, the
    minimum-norm forces that the unactuated base rows allow (its regularisation is on λ only), and a τ that
    Pinocchio's contactInverseDynamics, at the QP's (q̈, λ), reproduces with zeros on the base."""
    rng = np.random.default_rng(2)
    model = solo.model
    q, v = _state(solo, rng)
    contacts = [Contact(f, mu=0.7) for f in FEET]
    qdd_star, lam_star = _feasible_motion(solo, q, v, contacts, rng)
    sol = inverse_dynamics_qp(
        solo,
        q,
        v,
        [_posture_acceleration(solo, q, qdd_star, weight=1e4)],
        contacts,
        # ε_λ picks λ among the forces the base rows allow (to the QP's tolerance / ε_λ) and trades q̈ for
        # smaller forces by ~ε_λ/w = 1e-7 (measured: 7e-8 in q̈, 1e-8 in λ, both ∝ ε_λ/w)
        regularization=(0.0, 0.0, 1e-3),
        unilateral=False,  # λ* of random torques need not be in the cone: the feet held both ways
    )
    assert sol.success, sol.reason
    np.testing.assert_allclose(sol.acceleration, qdd_star, atol=1e-6, rtol=0.0)
    assert np.abs(sol.acceleration - qdd_star).max() < 1e-9 * np.abs(qdd_star).max() * 1e3
    # λ: argmin ‖λ‖ s.t. the base rows J_uᵀλ = (M q̈ + h)_u
    J = jacobian(solo, q, contacts)
    base = (_mass_matrix(solo, q) @ qdd_star + pin.nonLinearEffects(model, model.createData(), q, v))[:6]
    lam_min = np.linalg.lstsq(J[:, :6].T, base, rcond=None)[0]
    np.testing.assert_allclose(sol.forces, lam_min, atol=1e-7, rtol=0.0)
    _check_solution(solo, q, v, sol, contacts)
    assert np.linalg.norm(sol.forces) <= np.linalg.norm(lam_star) + 1e-9
    # Pinocchio: τ = RNEA(q, q̇, q̈) − J_cᵀλ through its own constraint Jacobian (max_iter = 0 keeps λ)
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    cms, cds = _point_models(solo, data, contacts)
    pin.computeJointJacobians(model, data, q)  # contactInverseDynamics reads data.J without computing it
    for cm, cd in zip(cms, cds, strict=True):
        cm.calc(model, data, cd)
    _, tau_pin, lam_pin = pin.contactInverseDynamics(
        model, data, q, v, sol.acceleration, 1e-3, cms, cds, np.zeros(12),
        pin.ProximalSettings(1e-12, 1e-12, 1e-6, 0), sol.forces.copy(),
    )  # fmt: skip
    np.testing.assert_array_equal(lam_pin, sol.forces)
    np.testing.assert_allclose(tau_pin[:6], 0.0, atol=1e-8)
    np.testing.assert_allclose(tau_pin, sol.torque, atol=1e-8)


# -- (ii) the constraints hold ------------------------------------------------------------------------------------


def _check_solution(robot, q, v, sol: InverseDynamicsSolution, contacts, baumgarte=(0.0, 0.0)) -> None:
    model = robot.model
    M = _mass_matrix(robot, q)
    h = pin.nonLinearEffects(model, model.createData(), q, v)
    J = jacobian(robot, q, contacts)
    eom = M @ sol.acceleration + h - sol.torque - J.T @ sol.forces
    assert np.max(np.abs(eom)) < 1e-8
    held = J @ sol.acceleration + drift(robot, q, v, contacts)
    held += baumgarte[0] * position_error(robot, q, contacts) + baumgarte[1] * (J @ v)
    assert np.max(np.abs(held)) < 1e-8
    np.testing.assert_array_equal(sol.torque[:6], 0.0)
    assert sol.residuals.dynamics < 1e-8 and sol.residuals.constraint < 1e-8
    assert np.all(np.isfinite(sol.acceleration)) and np.all(np.isfinite(sol.forces))


def test_standing_solution_is_physical(solo) -> None:
    q, v = _state(solo, np.random.default_rng(3))
    contacts = _feet(solo, solo.q0)
    sol = inverse_dynamics_qp(solo, q, v, _standing_tasks(solo, solo.q0), contacts, baumgarte=(100.0, 20.0))
    assert sol.success and sol.reason == "converged" and sol.status == "solved"
    _check_solution(solo, q, v, sol, contacts, baumgarte=(100.0, 20.0))
    assert sol.residuals.cone == 0.0
    forces = sol.forces.reshape(4, 3)
    assert np.all(forces[:, 2] > 0.0)
    assert len(sol.task_errors) == len(sol.task_accelerations) == len(sol.task_references) == 3
    np.testing.assert_allclose(sol.force(2), forces[2])


def test_friction_pyramid_active(solo) -> None:
    """A CoM asked 4 m/s² sideways (μ ≥ 0.41 needed) with μ = 0.1: the pyramid binds (a face active at every
    foot, none violated) and the acceleration is not reached; with μ = 1 it is."""
    q, v = solo.q0.copy(), np.zeros(solo.nv)
    c0 = pin.centerOfMass(solo.model, solo.model.createData(), q)
    tasks = [
        AccelerationTask(
            ComTask(c0 + np.array([0.0, 0.01, 0.0])), kp=400.0, weight=10.0
        ),  # asks 20 m/s² sideways
        AccelerationTask(OrientationTask(np.eye(3), "base_link"), kp=100.0),
        AccelerationTask(PostureTask(q), kp=10.0, weight=1e-6),
    ]
    low = inverse_dynamics_qp(solo, q, v, tasks, _feet(solo, q, mu=0.1))
    high = inverse_dynamics_qp(solo, q, v, tasks, _feet(solo, q, mu=1.0))
    assert low.success and high.success
    _check_solution(solo, q, v, low, _feet(solo, q, mu=0.1))
    C = robokit.contact.cones.pyramid(0.1)
    faces = np.array([C @ f for f in low.forces.reshape(4, 3)])
    assert faces.max() < 1e-8  # inside
    assert np.all(faces.max(axis=1) > -1e-6)  # on a face at every foot
    assert low.residuals.cone < 1e-8  # the pyramid is inscribed in the cone: violated to the QP tolerance
    print("friction", low.task_residuals, high.task_residuals)
    assert low.task_residuals[0] > 1.0 and high.task_residuals[0] < 1e-2
    lateral = np.abs(low.forces.reshape(4, 3)[:, :2]).sum()
    assert lateral <= 0.1 * low.forces.reshape(4, 3)[:, 2].sum() * math.sqrt(2) + 1e-8


def test_torque_limits_active(solo) -> None:
    """Limits below what standing still costs: |τ| ≤ τ_max everywhere, some at the bound; the model's limits
    (1000 N·m on solo12) are not active; wrong sizes and signs raise."""
    q, v = solo.q0.copy(), np.zeros(solo.nv)
    contacts, tasks = _feet(solo, q), _standing_tasks(solo, q)
    free = inverse_dynamics_qp(solo, q, v, tasks, contacts)
    limit = 0.8 * float(np.abs(free.torque).max())
    sol = inverse_dynamics_qp(solo, q, v, tasks, contacts, torque_limits=np.full(12, limit))
    assert sol.success, sol.reason
    _check_solution(solo, q, v, sol, contacts)
    assert np.abs(sol.torque).max() <= limit + 1e-8
    assert np.any(np.abs(np.abs(sol.torque) - limit) < 1e-7)
    assert sol.task_residuals.sum() > free.task_residuals.sum()
    full = np.concatenate([np.full(6, np.inf), np.full(12, limit)])  # (nv,) form, base entries ignored
    np.testing.assert_allclose(
        inverse_dynamics_qp(solo, q, v, tasks, contacts, torque_limits=full).torque, sol.torque, atol=1e-8
    )
    model_limits = inverse_dynamics_qp(solo, q, v, tasks, contacts, torque_limits="model")
    np.testing.assert_allclose(model_limits.torque, free.torque, atol=1e-8)


def test_infeasible_limits_report_failure(solo) -> None:
    """Torque limits of 1e-3 N·m with μ = 0.01: the legs cannot carry the base, and letting it fall needs
    tangential forces the pyramid refuses: success False with ProxSuite's reason, and no NaN (never an
    exception for a legitimate failure); the same controller then solves a feasible problem again."""
    q, v = solo.q0.copy(), np.zeros(solo.nv)
    controller = InverseDynamics(
        solo, _standing_tasks(solo, q), _feet(solo, q, mu=0.01), torque_limits=np.full(12, 1e-3)
    )
    sol = controller.solve(q, v)
    assert not sol.success and sol.reason == sol.status == "primal_infeasible"
    for x in (sol.acceleration, sol.torque, sol.forces):
        assert np.all(np.isfinite(x))
    np.testing.assert_array_equal(controller(0.0, q, v), np.zeros(solo.nv))  # no successful τ yet: zeros
    relaxed = InverseDynamics(
        solo, _standing_tasks(solo, q), _feet(solo, q, mu=0.7), torque_limits=np.full(12, 1e-3)
    )
    assert relaxed.solve(q, v).success  # μ = 0.7: the base may fall, the feet held without slipping


# -- (iii) inverse and forward dynamics agree ------------------------------------------------------------------


@pytest.mark.parametrize("feet_moving", [False, True])
def test_torque_through_forward_dynamics_reproduces_the_solution(solo, feet_moving) -> None:
    """The QP's τ applied through Pinocchio's constraintDynamics (feet held, bilateral) and through a dense KKT
    solve gives back the QP's q̈ and λ."""
    rng = np.random.default_rng(4)
    q, v = _state(solo, rng)
    contacts = [Contact(f, mu=0.7) for f in FEET]
    if not feet_moving:  # q̇ in the null space of J_c: the feet at rest
        J = jacobian(solo, q, contacts)
        v = (np.eye(solo.nv) - np.linalg.pinv(J) @ J) @ v
    sol = inverse_dynamics_qp(solo, q, v, _standing_tasks(solo, solo.q0), contacts)
    assert sol.success
    qdd_kkt, lam_kkt = _kkt(solo, q, v, sol.torque, contacts)
    np.testing.assert_allclose(qdd_kkt, sol.acceleration, atol=1e-8)
    np.testing.assert_allclose(lam_kkt, sol.forces, atol=1e-7)
    model = solo.model
    data = model.createData()
    cms, cds = rigid_constraint_models(solo, q, contacts)
    pin.initConstraintDynamics(model, data, cms, cds)
    qdd_pin = pin.constraintDynamics(
        model, data, q, v, sol.torque, cms, cds, pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)
    )
    lam_pin = np.concatenate([cd.contact_force.linear for cd in cds])
    np.testing.assert_allclose(qdd_pin, sol.acceleration, atol=1e-8)
    np.testing.assert_allclose(lam_pin, sol.forces, atol=1e-7)


def test_closed_loop_standing_sway(solo) -> None:
    """solo12 on its four feet under the QP as a controller (τ held over each 2 ms step), the CoM target
    swaying sideways, c*(t) = c₀ + A(1 − cos ωt) e_y with A = 2 cm, ω = 2π rad/s (with ċ*, c̈* fed forward), the feet held by the KKT forward dynamics with the same Baumgarte gains:
    the QP's forces are those of the forward dynamics, they stay in the friction cone with λ_n > 0 (so the
    bilateral simulation is valid for unilateral feet), the CoM follows and the base stays level."""
    q0, v0 = solo.q0.copy(), np.zeros(solo.nv)
    contacts = _feet(solo, q0)
    c0 = pin.centerOfMass(solo.model, solo.model.createData(), q0)
    amp, w = 0.02, 2.0 * math.pi
    gains = (100.0, 20.0)

    def com(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, c = math.sin(w * t), math.cos(w * t)  # starts at rest: c*(0) = c₀, ċ*(0) = 0
        return (
            c0 + np.array([0.0, amp * (1.0 - c), 0.0]),
            np.array([0.0, amp * w * s, 0.0]),
            np.array([0.0, amp * w * w * c, 0.0]),
        )

    def schedule(t: float) -> list[AccelerationTask]:
        p, pd, pdd = com(t)
        tasks = _standing_tasks(solo, q0)
        tasks[0] = AccelerationTask(ComTask(p, velocity=pd), kp=100.0, weight=10.0, acceleration=pdd)
        return tasks

    controller = InverseDynamics(solo, schedule(0.0), contacts, baumgarte=gains, schedule=schedule)
    gaps: list[float] = []

    def contact_dynamics(t, q, v, tau):
        qdd, lam = _kkt(solo, q, v, tau, contacts, gains)
        sol = controller.last
        assert sol is not None and sol.success
        gaps.append(float(np.abs(lam - sol.forces).max()))
        f = lam.reshape(4, 3)
        assert np.all(f[:, 2] > 0.0) and np.all(np.linalg.norm(f[:, :2], axis=1) <= 0.7 * f[:, 2])
        return qdd

    traj = simulate(
        solo, q0, v0, controller, dt=2e-3, duration=0.5, integrator="semi_implicit_euler",
        acceleration=contact_dynamics,
    )  # fmt: skip
    assert traj.success, traj.reason
    data = solo.model.createData()
    com_err, tilt, slip = [], [], []
    for t, q in zip(traj.t, traj.q, strict=True):
        com_err.append(float(np.linalg.norm(pin.centerOfMass(solo.model, data, q) - com(t)[0])))
        tilt.append(float(np.linalg.norm(pin.log3(pin.Quaternion(q[3:7]).toRotationMatrix()))))
        slip.append(float(np.abs(position_error(solo, q, contacts)).max()))
    assert max(gaps) < 1e-6  # the QP's λ is the forward dynamics' λ at every step
    print("closed loop", max(gaps), max(com_err), max(tilt), max(slip))
    assert max(com_err) < 2e-3  # the sway is 4 cm peak to peak
    assert max(tilt) < 1e-2 and max(slip) < 1e-4


# -- the tasks' J̇q̇ ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make",
    [
        lambda q: PositionTask(np.zeros(3), "FL_FOOT"),
        lambda q: ComTask(np.zeros(3)),
        lambda q: OrientationTask(np.eye(3), "base_link"),
        lambda q: FrameTask(pin.SE3.Identity(), "FR_LOWER_LEG"),
        lambda q: FrameTask(pin.SE3.Identity(), "FR_LOWER_LEG", weights=[1, 1, 1, 0, 1, 1]),
    ],
)
def test_task_accelerations_are_the_rate_of_the_task_velocity(solo, make) -> None:
    """J q̈ + J̇ q̇ (the achieved task acceleration) against d/dt (J q̇) by central differences along the motion
    (q̇, q̈): exact for positions and the CoM; for log-map tasks the rate of Jlog is left out (zero at e = 0,
    here measured at the target: the task's target is set to where the frame is)."""
    rng = np.random.default_rng(5)
    q, v = _state(solo, rng)
    a = rng.normal(size=solo.nv)
    task = make(q)
    conf = Configuration(solo, q)
    if isinstance(task, (PositionTask, ComTask)):
        target = task.compute_error(conf) + task.target
    elif isinstance(task, OrientationTask):
        target = conf.placement(task.frame).rotation
    else:
        target = conf.placement(task.frame)
    kwargs = {"weights": task.weights} if isinstance(task, FrameTask) and task.weights is not None else {}
    task = type(task)(target, task.frame, **kwargs) if hasattr(task, "frame") else ComTask(target)
    # q̈ = a on the joints (a posture task too heavy to trade, e = 0); the base is unactuated and without
    # contacts its q̈ is what the dynamics give: J q̈ + J̇q̇ is read with the achieved q̈
    tasks = [
        AccelerationTask(task, kp=0.0, kv=0.0, weight=1e-9),
        AccelerationTask(PostureTask(q), kp=0.0, kv=0.0, acceleration=a, weight=1e3),
    ]
    sol = InverseDynamics(solo, tasks, [], regularization=0.0).solve(q, v)
    qdd = sol.acceleration

    def rate(t: float) -> np.ndarray:
        qt = pin.integrate(solo.model, q, t * v + 0.5 * t * t * qdd)
        vt = v + t * qdd
        c = Configuration(solo, qt)
        return task.compute_jacobian(c) @ vt

    eps = 1e-5
    fd = (rate(eps) - rate(-eps)) / (2 * eps)
    scale = max(1.0, float(np.abs(fd).max()))
    np.testing.assert_allclose(sol.task_accelerations[0], fd, atol=1e-6 * scale)


# -- (iv) bad inputs ------------------------------------------------------------------------------------------


def test_bad_inputs_raise_typed_errors(solo) -> None:
    q, v = solo.q0.copy(), np.zeros(solo.nv)
    contacts, tasks = _feet(solo, q), _standing_tasks(solo, q)
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, [], contacts)  # no task
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, [ComTask(np.zeros(3))], contacts)  # type: ignore[list-item]
    with pytest.raises(FrameNotFound):
        inverse_dynamics_qp(solo, q, v, tasks, [Contact("no_such_foot", mu=0.5)])
    unknown = AccelerationTask(PositionTask(np.zeros(3), "no_such_frame"), kp=1.0)  # checked with the robot
    with pytest.raises(FrameNotFound):
        inverse_dynamics_qp(solo, q, v, [unknown], contacts)
    q_nan = q.copy()
    q_nan[8] = np.nan
    with pytest.raises(NonFiniteInput):
        inverse_dynamics_qp(solo, q_nan, v, tasks, contacts)
    with pytest.raises(NonFiniteInput):
        inverse_dynamics_qp(solo, q, np.full(solo.nv, np.nan), tasks, contacts)
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, tasks, contacts, mu=-0.1)
    with pytest.raises(InvalidArgument):
        Contact("FL_FOOT", mu=-0.1)
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, tasks, [Contact(f) for f in FEET])  # unilateral without μ
    with pytest.raises(DimensionError):
        inverse_dynamics_qp(solo, q, v, tasks, contacts, torque_limits=np.ones(5))
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, tasks, contacts, torque_limits=-np.ones(12))
    with pytest.raises(NonFiniteInput):
        inverse_dynamics_qp(solo, q, v, tasks, contacts, torque_limits=np.full(12, np.nan))
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, tasks, contacts, torque_limits="urdf")
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, tasks, contacts, regularization=-1.0)
    with pytest.raises(InvalidArgument):
        inverse_dynamics_qp(solo, q, v, tasks, contacts, warp=1.0)
    with pytest.raises(InvalidArgument):
        AccelerationTask(ComTask(np.zeros(3)), kp=-1.0)
    with pytest.raises(InvalidArgument):
        AccelerationTask(ComTask(np.zeros(3)), kp=1.0, weight=0.0)
    with pytest.raises(InvalidArgument):
        AccelerationTask("com", kp=1.0)  # type: ignore[arg-type]
    with pytest.raises(NonFiniteInput):
        AccelerationTask(ComTask(np.zeros(3)), kp=1.0, acceleration=[0.0, np.nan, 0.0])
    with pytest.raises(DimensionError):
        inverse_dynamics_qp(
            solo, q, v, [AccelerationTask(ComTask(np.zeros(3)), kp=1.0, acceleration=np.zeros(2))], contacts
        )
    assert AccelerationTask(ComTask(np.zeros(3)), kp=16.0).kv == 8.0  # critical damping 2√K_p


def _welded_box() -> robokit.Robot:
    """A free 1 kg box of side 0.1 m with a frame at the centre of its bottom face."""
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "box")
    model.appendBodyToJoint(jid, pin.Inertia.FromBox(1.0, 0.1, 0.1, 0.1), pin.SE3.Identity())
    model.addFrame(pin.Frame("bottom", jid, pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.05])), pin.OP_FRAME))
    q0 = pin.neutral(model)
    q0[2] = 0.05
    return robokit.Robot(model, name="welded_box", q0=q0)


def test_frame_contact_weld_of_a_free_box() -> None:
    """A free box welded by a 6-D frame contact (unactuated: the wrench alone carries it). At rest it holds
    the box with λ = [0, 0, m g, 0, 0, 0] (its bottom's axes); tilted and moving, the wrench fed to the forward
    dynamics (Pinocchio's CONTACT_6D) gives back the QP's q̈ and λ."""
    box = _welded_box()
    contact = [Contact("bottom", kind="frame")]
    q, v = box.q0.copy(), np.zeros(6)
    hold = [AccelerationTask(PostureTask(q), kp=10.0)]
    sol = inverse_dynamics_qp(box, q, v, hold, contact)
    assert sol.success
    np.testing.assert_allclose(sol.forces, [0.0, 0.0, 9.81, 0.0, 0.0, 0.0], atol=1e-8)
    np.testing.assert_allclose(sol.acceleration, 0.0, atol=1e-8)
    np.testing.assert_array_equal(sol.torque, 0.0)
    rng = np.random.default_rng(6)
    q = pin.integrate(box.model, q, rng.normal(scale=0.3, size=6))
    v = rng.normal(size=6)
    sol = inverse_dynamics_qp(box, q, v, hold, contact, baumgarte=(50.0, 10.0))
    assert sol.success
    assert sol.residuals.dynamics < 1e-8 and sol.residuals.constraint < 1e-8
    model, data = box.model, box.model.createData()
    cms, cds = rigid_constraint_models(box, q, contact, baumgarte=(50.0, 10.0))
    pin.initConstraintDynamics(model, data, cms, cds)
    qdd = pin.constraintDynamics(
        model, data, q, v, sol.torque, cms, cds, pin.ProximalSettings(1e-12, 1e-12, 0, 1)
    )
    np.testing.assert_allclose(qdd, sol.acceleration, atol=1e-8)
    np.testing.assert_allclose(cds[0].contact_force.vector, sol.forces, atol=1e-8)


def test_warm_start_and_options(solo) -> None:
    q, v = _state(solo, np.random.default_rng(7))
    contacts, tasks = _feet(solo, solo.q0), _standing_tasks(solo, solo.q0)
    controller = InverseDynamics(solo, tasks, contacts)
    first = controller.solve(q, v)
    again = controller.solve(q, v)  # warm: from the previous solution
    assert first.success and again.success and again.iterations <= first.iterations
    np.testing.assert_allclose(again.torque, first.torque, atol=1e-8)
    cold = InverseDynamics(solo, tasks, contacts, warm_start=False)
    np.testing.assert_allclose(cold.solve(q, v).torque, first.torque, atol=1e-8)
    np.testing.assert_allclose(controller(0.0, q, v), first.torque, atol=1e-8)
    bilateral = inverse_dynamics_qp(solo, q, v, tasks, [Contact(f) for f in FEET], unilateral=False)
    assert bilateral.success  # no μ needed when the point contacts are bilateral
    with pytest.raises(InvalidArgument):
        InverseDynamics(solo, tasks, contacts, schedule=3.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        InverseDynamics(solo, tasks, contacts, facets=2)
    with pytest.raises(InvalidArgument):
        InverseDynamics(solo, tasks, contacts, baumgarte=(-1.0, 0.0))
