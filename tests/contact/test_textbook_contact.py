"""§5.3–5.5 in numpy (robokit.textbook.contact) against finite differences, Pinocchio and the fast path.

J_c and γ_c are checked against Richardson-extrapolated central differences on the manifold (q ⊕ s δ by
pin.integrate): measured ≤ 2e-10 relative, asserted at 1e-8. Against Pinocchio (Jacobians, classical
accelerations, pin.forwardDynamics with J_c and γ_c) the agreement is at rounding level (≤ 1e-12 relative
measured), asserted at 1e-10. PGS is run to tolerance 1e-12 and its residuals asserted below 1e-8.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit._conventions import Contact
from robokit.errors import DimensionError, FrameNotFound, InvalidArgument, NonFiniteInput
from robokit.results import ContactSolution
from robokit.textbook import contact as tc

FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
SOLES = ["left_sole_link", "right_sole_link"]
SIDE = 0.2  # free_cube's side [m]; its mass is 1 kg
MU = 0.5
G0 = 9.81
FD_STEP = 1e-3
FD_TOL = 1e-8
EXACT = 1e-10
PGS_TOL = 1e-12


def rel_err(x: Any, ref: Any) -> float:
    ref = np.asarray(ref, dtype=float)
    return float(np.max(np.abs(np.asarray(x) - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def derivative(f: Callable[[float], np.ndarray], h: float = FD_STEP) -> np.ndarray:
    """d/ds f(s) at 0: central differences D(s), extrapolated (Richardson) to (4 D(h/2) − D(h)) / 3."""

    def central(s: float) -> np.ndarray:
        return (np.asarray(f(s)) - np.asarray(f(-s))) / (2 * s)

    return (4 * central(h / 2) - central(h)) / 3


def acc(sol: ContactSolution) -> np.ndarray:
    assert sol.acceleration is not None and sol.velocity is None
    return sol.acceleration


def vel(sol: ContactSolution) -> np.ndarray:
    assert sol.velocity is not None and sol.acceleration is None
    return sol.velocity


def cube_corners(mu: float | None = MU) -> list[Contact]:
    a = SIDE / 2
    return [
        Contact("cube", pin.SE3(np.eye(3), np.array([sx * a, sy * a, -a])), mu=mu)
        for sx in (-1.0, 1.0)
        for sy in (-1.0, 1.0)
    ]


def cube_at_rest() -> tuple[robokit.Robot, np.ndarray]:
    robot = cached_robot("free_cube")
    q = robot.neutral()
    q[2] = SIDE / 2
    return robot, q


def random_state(robot: robokit.Robot, seed: int, spread: float = 0.3) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    q = pin.integrate(robot.model, robot.q0, spread * rng.standard_normal(robot.nv))
    return q, rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)


def chain_contacts(robot: robokit.Robot, q: np.ndarray) -> list[Contact]:
    """On serial_chain(6): a point contact of the tip with the world along a tilted normal, a frame contact of
    link 3 with the world, and two body–body contacts (tip on link 2, point and frame) anchored where they
    are at ``q`` (so that the anchors are material points of link 2, as finite differences need)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    oM = {f: data.oMf[robot.model.getFrameId(f)] for f in ("tip", "link2")}
    offset = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.02, -0.01, 0.03]))
    anchor = oM["link2"].actInv(oM["tip"] * offset)
    return [
        Contact("tip", normal=(0.2, -0.3, 0.9)),
        Contact("link3", offset, kind="frame"),
        Contact("tip", offset, other="link2", anchor=anchor, normal=(1.0, 0.5, 0.2)),
        Contact("tip", offset, kind="frame", other="link2", anchor=anchor),
    ]


def contact_placements(robot: robokit.Robot, q: np.ndarray, contacts: list[Contact]) -> list[pin.SE3]:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    out = []
    for c in contacts:
        oMc = data.oMf[robot.model.getFrameId(c.frame)] * c.placement
        if c.other is not None:  # the placement of C in the other body's frame
            oMc = data.oMf[robot.model.getFrameId(c.other)].actInv(oMc)
        out.append(oMc)
    return out


def contact_function(robot: robokit.Robot, q0: np.ndarray, contacts: list[Contact]) -> Callable:
    """s ↦ c(q0 ⊕ s δ) per row: R_cᵀ p_C (point, relative to the other body's anchor point for body–body) and
    log6(C(q0)⁻¹ C(q)) (frame, C in the other body's frame for body–body), whose derivative is J_c δ."""
    C0 = contact_placements(robot, q0, contacts)
    data = robot.model.createData()

    def c_of(q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(robot.model, data, q)
        rows = []
        for c, M, M0 in zip(contacts, contact_placements(robot, q, contacts), C0, strict=True):
            if c.kind == "point":
                p = data.oMf[robot.model.getFrameId(c.frame)] * c.placement
                p_other = np.zeros(3)
                if c.other is not None:
                    p_other = (data.oMf[robot.model.getFrameId(c.other)] * c.anchor).translation
                rows.append(c.rotation.T @ (p.translation - p_other))
            else:
                rows.append(pin.log6(M0.actInv(M)).vector)
        return np.concatenate(rows)

    return c_of


# -- (i) J_c and γ_c ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["solo12", "cube", "chain"])
def test_jacobian_and_drift_are_the_derivatives_of_the_contact_function(case: str) -> None:
    if case == "solo12":
        robot = cached_robot("solo12")
        q, v, _ = random_state(robot, 1)
        contacts = [Contact(f, normal=(0.3, -0.2, 1.0)) for f in FEET[:3]] + [Contact(FEET[3], kind="frame")]
    elif case == "cube":
        robot, _ = cube_at_rest()
        q, v, _ = random_state(robot, 2, spread=1.0)
        contacts = cube_corners()
    else:
        robot = robokit.serial_chain(6, axes="random", rng=3)
        q, v, _ = random_state(robot, 3, spread=1.0)
        contacts = chain_contacts(robot, q)
    model = robot.model
    J = tc.jacobian(robot, q, contacts)
    delta = np.random.default_rng(7).standard_normal(model.nv)
    c_of = contact_function(robot, q, contacts)
    fd = derivative(lambda s: c_of(pin.integrate(model, q, s * delta)))
    assert rel_err(J @ delta, fd) < FD_TOL
    # γ_c = d/dt (J_c(q(t)) q̇) along q(t) = q ⊕ t q̇ (q̈ = 0), R_c and the anchors held fixed
    fd_gamma = derivative(lambda t: tc.jacobian(robot, pin.integrate(model, q, t * v), contacts) @ v)
    assert rel_err(tc.drift(robot, q, v, contacts), fd_gamma) < FD_TOL
    assert np.allclose(tc.contact_velocity(robot, q, v, contacts), J @ v, rtol=0, atol=1e-14)


def test_jacobian_and_drift_match_pinocchio_on_solo12_feet() -> None:
    robot = cached_robot("solo12")
    model, data = robot.model, robot.model.createData()
    q, v, _ = random_state(robot, 4)
    normal = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    points = [Contact(f, normal=normal) for f in FEET]
    frames = [Contact(f, kind="frame") for f in FEET]
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    R = points[0].rotation
    ids = [model.getFrameId(f) for f in FEET]
    J_lwa = [pin.getFrameJacobian(model, data, i, pin.LOCAL_WORLD_ALIGNED)[:3] for i in ids]
    acc = [pin.getFrameClassicalAcceleration(model, data, i, pin.LOCAL_WORLD_ALIGNED).linear for i in ids]
    assert rel_err(tc.jacobian(robot, q, points), np.vstack([R.T @ Ji for Ji in J_lwa])) < EXACT
    assert rel_err(tc.drift(robot, q, v, points), np.concatenate([R.T @ a for a in acc])) < EXACT
    J6 = np.vstack([pin.getFrameJacobian(model, data, i, pin.LOCAL) for i in ids])
    a6 = np.concatenate([pin.getFrameAcceleration(model, data, i, pin.LOCAL).vector for i in ids])
    assert rel_err(tc.jacobian(robot, q, frames), J6) < EXACT
    assert rel_err(tc.drift(robot, q, v, frames), a6) < EXACT


def test_position_error_and_gap() -> None:
    robot, q = cube_at_rest()
    q = q.copy()
    q[2] -= 0.003  # 3 mm into the floor
    a = SIDE / 2
    anchored = [
        Contact("cube", c.placement, anchor=pin.SE3(np.eye(3), c.placement.translation * [1, 1, 0]))
        for c in cube_corners()
    ]
    e = tc.position_error(robot, q, anchored)
    assert np.allclose(e.reshape(4, 3), [[0.0, 0.0, -0.003]] * 4, atol=1e-15)
    assert np.allclose(tc.gap(robot, q, anchored), -0.003, atol=1e-15)
    detected = [Contact("cube", c.placement, penetration=0.002) for c in cube_corners()]
    assert np.allclose(tc.gap(robot, q, detected), -0.002)
    assert np.all(tc.position_error(robot, q, detected) == 0.0)
    weld = Contact("cube", kind="frame", anchor=pin.SE3(np.eye(3), np.array([0.0, 0.0, a])))
    assert np.allclose(tc.position_error(robot, q, [weld]), [0, 0, -0.003, 0, 0, 0], atol=1e-15)
    with pytest.raises(InvalidArgument):  # frame contacts have no normal
        tc.gap(robot, q, [weld])


# -- (ii) the Delassus matrix --------------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["solo12", "chain", "talos"])
def test_delassus_cholesky_equals_dense_and_pinocchio(case: str) -> None:
    if case == "solo12":
        robot = cached_robot("solo12")
        q, _, _ = random_state(robot, 5)
        contacts = [Contact(f) for f in FEET]
    elif case == "talos":
        robot = cached_robot("talos")
        q = robot.q0
        contacts = [Contact(f, kind="frame") for f in SOLES]
    else:
        robot = robokit.serial_chain(12, rng=5)
        q, _, _ = random_state(robot, 5, spread=1.0)
        contacts = [Contact("tip"), Contact("link6", kind="frame")]
    G = tc.delassus(robot, q, contacts)
    Gd = tc.delassus(robot, q, contacts, method="dense")
    assert rel_err(G, Gd) < 1e-12
    assert np.array_equal(G, G.T)
    assert np.linalg.eigvalsh(G).min() > -1e-12 * np.abs(G).max()
    J = tc.jacobian(robot, q, contacts)
    M = pin.crba(robot.model, robot.model.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    assert rel_err(G, J @ np.linalg.solve(M, J.T)) < 1e-11
    assert rel_err(tc.delassus(robot, q, contacts, damping=0.5), G + 0.5 * np.eye(len(G))) < 1e-15


def test_the_tree_cholesky_has_no_fill_in() -> None:
    """M = LᵀL with L zero wherever M is (branches of solo12's tree do not couple)."""
    from robokit.textbook.contact import _ancestors, _dof_parents, _tree_cholesky
    from robokit.textbook.dynamics import mass_matrix

    robot = cached_robot("solo12")
    q, _, _ = random_state(robot, 6)
    M = mass_matrix(robot, q)
    L = _tree_cholesky(robot, M, _ancestors(_dof_parents(robot)))
    assert np.allclose(L, np.tril(L)) and rel_err(L.T @ L, M) < 1e-13
    assert np.all(L[np.tril(np.abs(M) == 0.0)] == 0.0)
    assert np.count_nonzero(np.tril(M) == 0.0) > 0  # the legs are independent branches


# -- (iii) bilateral contacts --------------------------------------------------------------------------------


def check_bilateral(
    robot: robokit.Robot, q, v, tau, contacts, sol: ContactSolution, *, kp=0.0, kd=0.0
) -> None:
    J = tc.jacobian(robot, q, contacts)
    target = -tc.drift(robot, q, v, contacts) - kp * tc.position_error(robot, q, contacts) - kd * (J @ v)
    assert sol.converged and sol.acceleration is not None and sol.velocity is None
    assert rel_err(J @ sol.acceleration, target) < 1e-10
    r = sol.residuals
    assert r.dynamics < 1e-9 * max(1.0, np.abs(tau).max()) and r.constraint < 1e-9


@pytest.mark.parametrize("case", ["solo12", "talos", "chain"])
def test_bilateral_kkt_and_schur_against_pinocchio(case: str) -> None:
    if case == "solo12":
        robot = cached_robot("solo12")
        q, v, tau = random_state(robot, 8)
        contacts = [Contact(f, normal=(0.1, 0.2, 1.0)) for f in FEET]
    elif case == "talos":
        robot = cached_robot("talos")
        q, v, tau = robot.q0, 0.1 * np.ones(robot.nv), np.zeros(robot.nv)
        contacts = [Contact(f, kind="frame") for f in SOLES]
    else:
        robot = robokit.serial_chain(12, axes="random", rng=9)
        q, v, tau = random_state(robot, 9, spread=1.0)
        # 12 rows on 12 DoF: the tip on the world and on link 2 (points), link 8 welded
        contacts = [*(chain_contacts(robot, q)[k] for k in (0, 2)), Contact("link8", kind="frame")]
    model, data = robot.model, robot.model.createData()
    J, gamma = tc.jacobian(robot, q, contacts), tc.drift(robot, q, v, contacts)
    ddq = pin.forwardDynamics(model, data, q, v, tau, J, gamma, 0.0)
    lam = data.lambda_c.copy()
    methods = ["kkt", "schur"] if case != "talos" else ["kkt"]  # Talos is slow in numpy: one solve
    for method in methods:
        sol = tc.bilateral(robot, q, v, tau, contacts, method=method)
        assert sol.method == method and not sol.redundant and sol.regularization == 0.0
        check_bilateral(robot, q, v, tau, contacts, sol)
        assert rel_err(sol.acceleration, ddq) < 1e-10
        assert rel_err(sol.forces, lam) < 1e-10
        assert rel_err(sol.force(len(contacts) - 1), lam[-contacts[-1].size :]) < 1e-10


def test_bilateral_baumgarte_and_velocity_level() -> None:
    robot = cached_robot("solo12")
    q, v, tau = random_state(robot, 10)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    # anchors 1 cm away from the feet: a position error to correct
    contacts = [
        Contact(
            f,
            anchor=pin.SE3(
                np.eye(3), data.oMf[robot.model.getFrameId(f)].translation + np.array([0, 0.01, -0.01])
            ),
        )
        for f in FEET
    ]
    kp, kd = 100.0, 20.0
    for method in ("kkt", "schur"):
        sol = tc.bilateral(robot, q, v, tau, contacts, method=method, baumgarte=(kp, kd))
        check_bilateral(robot, q, v, tau, contacts, sol, kp=kp, kd=kd)
    dt = 1e-3
    sol = tc.bilateral(robot, q, v, tau, contacts, dt=dt, baumgarte=(kp, kd))
    assert sol.acceleration is None and sol.velocity is not None and sol.converged
    J = tc.jacobian(robot, q, contacts)
    e = tc.position_error(robot, q, contacts)
    assert rel_err(J @ sol.velocity, -dt * kp * e) < 1e-12
    v_free = v + dt * tc.free_acceleration(robot, q, v, tau, contacts).acceleration
    M = pin.crba(robot.model, robot.model.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    assert rel_err(M @ (sol.velocity - v_free), dt * J.T @ sol.forces) < 1e-10
    assert sol.residuals.dynamics < 1e-12 and sol.residuals.constraint < 1e-12


def test_redundant_contacts_take_the_proximal_route() -> None:
    """A cube on four corners: 12 rows on 6 DoF, J_c rank 6; the forces are the minimum-norm ones, m g / 4
    each."""
    robot, q = cube_at_rest()
    v, tau = np.zeros(6), np.zeros(6)
    contacts = cube_corners(None)
    sols = [tc.bilateral(robot, q, v, tau, contacts, method=m) for m in ("kkt", "schur")]
    for sol in sols:
        assert sol.redundant and sol.regularization > 0.0 and sol.converged
        check_bilateral(robot, q, v, tau, contacts, sol)
        assert np.allclose(sol.forces.reshape(4, 3), [[0.0, 0.0, G0 / 4]] * 4, atol=1e-9)
        assert np.allclose(acc(sol), 0.0, atol=1e-12)
    assert rel_err(sols[0].forces, sols[1].forces) < 1e-9
    # an explicit damping is the proximal weight
    assert tc.bilateral(robot, q, v, tau, contacts, damping=1e-4).regularization == 1e-4


def test_inconsistent_constraints_are_reported_not_raised() -> None:
    """A 2-link arm whose tip is held in 3-D: J_c is 3 × 2 and γ_c is not in its range while it moves."""
    robot = robokit.serial_chain(2, axes="random", rng=1)
    q, v, tau = np.array([0.3, -0.7]), np.array([1.0, 2.0]), np.zeros(2)
    for method in ("kkt", "schur"):
        sol = tc.bilateral(robot, q, v, tau, [Contact("tip")], method=method)
        assert sol.redundant and not sol.converged and "inconsistent" in sol.reason
        assert np.all(np.isfinite(acc(sol))) and np.all(np.isfinite(sol.forces))


# -- (iv) unilateral contacts: PGS on the NCP ----------------------------------------------------------------


@pytest.mark.parametrize("dt", [None, 1e-3])
@pytest.mark.parametrize("push", [0.0, 3.0, 8.0])
def test_pgs_cube_rests_sticks_and_slides(push: float, dt: float | None) -> None:
    robot, q = cube_at_rest()
    v, tau = np.zeros(6), np.zeros(6)
    tau[0] = push  # a horizontal force [N] on the cube (free-flyer linear x, body axes = world axes here)
    sol = tc.unilateral(robot, q, v, tau, cube_corners(), dt=dt, tolerance=PGS_TOL)
    assert sol.converged and sol.method == "pgs" and sol.reason == "converged"
    total = sol.forces.reshape(4, 3).sum(axis=0)
    friction = min(push, MU * G0)
    assert np.allclose(total, [-friction, 0.0, G0], atol=1e-8)
    assert np.all(sol.forces.reshape(4, 3)[:, 2] >= 0.0)
    motion = acc(sol) if dt is None else vel(sol) / dt
    expected_ax = max(push - MU * G0, 0.0)  # sliding: a = (F − μ m g) / m; sticking: 0
    assert np.allclose(motion[:3], [expected_ax, 0.0, 0.0], atol=1e-8)
    assert np.allclose(motion[3:], 0.0, atol=1e-7)
    sigma_t = tc.jacobian(robot, q, cube_corners()) @ motion
    if push < MU * G0:  # sticking: no tangential contact acceleration
        assert np.allclose(sigma_t.reshape(4, 3)[:, :2], 0.0, atol=1e-8)
    else:  # sliding: friction on the cone's boundary, opposing the slip
        f = sol.forces.reshape(4, 3)
        assert np.allclose(np.linalg.norm(f[:, :2], axis=1), MU * f[:, 2], atol=1e-8)
        assert np.all(f[:, 0] <= 0.0)
    for name, value in sol.residuals._asdict().items():
        assert value < 1e-8, (name, value)


def test_pgs_velocity_level_stabilization_pushes_out_a_penetrating_cube() -> None:
    robot, q = cube_at_rest()
    depth, dt, beta = 0.002, 1e-3, 0.2
    contacts = [Contact("cube", c.placement, mu=MU, penetration=depth) for c in cube_corners()]
    zero = np.zeros(6)
    sol = tc.unilateral(robot, q, zero, zero, contacts, dt=dt, stabilization=beta, tolerance=PGS_TOL)
    assert sol.converged and np.isclose(vel(sol)[2], beta * depth / dt, atol=1e-9)  # σ_n = β depth / dt
    with pytest.raises(InvalidArgument):
        tc.unilateral(robot, q, zero, zero, contacts, stabilization=beta)  # acceleration level


def test_pgs_equals_bilateral_when_every_foot_sticks() -> None:
    """solo12 standing unpowered: the bilateral forces are inside the cones (μ = 0.8), so they solve the NCP,
    which has a unique solution here (J_c full rank); PGS finds them."""
    robot = cached_robot("solo12")
    q, v, tau = robot.q0, np.zeros(robot.nv), np.zeros(robot.nv)
    contacts = [Contact(f, mu=0.8) for f in FEET]
    ref = tc.bilateral(robot, q, v, tau, contacts)
    f = ref.forces.reshape(4, 3)
    assert np.all(np.linalg.norm(f[:, :2], axis=1) < 0.8 * f[:, 2])
    sol = tc.unilateral(robot, q, v, tau, contacts, tolerance=PGS_TOL)
    assert sol.converged
    assert rel_err(sol.forces, ref.forces) < 1e-9
    assert rel_err(sol.acceleration, ref.acceleration) < 1e-8
    assert max(sol.residuals) < 1e-8
    # the same contacts given μ by the call, and a warm start at the solution converges at once
    again = tc.unilateral(robot, q, v, tau, [Contact(f) for f in FEET], mu=0.8, warm_start=sol.forces)
    assert again.iterations <= 2 and all(c.mu == 0.8 for c in again.contacts)


def test_pgs_frame_contacts_are_bilateral_blocks() -> None:
    robot = cached_robot("talos")
    q, v, tau = robot.q0, np.zeros(robot.nv), np.zeros(robot.nv)
    contacts = [Contact(f, kind="frame") for f in SOLES]
    sol = tc.unilateral(robot, q, v, tau, contacts, tolerance=PGS_TOL)
    J = tc.jacobian(robot, q, contacts)
    ddq = pin.forwardDynamics(robot.model, robot.model.createData(), q, v, tau, J, np.zeros(12), 0.0)
    assert sol.converged and rel_err(sol.acceleration, ddq) < 1e-9


def test_cone_projection_cases() -> None:
    from robokit.textbook.contact import _project_cone

    mu = 0.5
    inside = np.array([0.1, -0.2, 1.0])
    assert np.array_equal(_project_cone(inside, mu), inside)
    assert np.array_equal(_project_cone(np.array([0.1, 0.0, -1.0]), mu), np.zeros(3))
    x = np.array([3.0, 4.0, 1.0])
    p = _project_cone(x, mu)
    assert np.isclose(np.linalg.norm(p[:2]), mu * p[2])  # on the boundary
    assert abs((x - p) @ p) < 1e-12  # the residual is orthogonal to the projection (Moreau)
    rng = np.random.default_rng(0)
    for _ in range(200):  # no point of the cone is closer
        y = rng.standard_normal(3)
        y[2] = abs(y[2])
        y[:2] *= mu * y[2] / max(np.linalg.norm(y[:2]), mu * y[2])
        assert np.linalg.norm(x - p) <= np.linalg.norm(x - y) + 1e-12


# -- soft contact (5.3.1) ------------------------------------------------------------------------------------


def test_soft_contact_is_the_spring_damper_of_5_3_1() -> None:
    robot, q = cube_at_rest()
    k, b = 1e4, 50.0
    depth = G0 / (4 * k)  # the static penetration of each corner
    contacts = [Contact("cube", c.placement, penetration=depth) for c in cube_corners()]
    sol = tc.soft(robot, q, np.zeros(6), np.zeros(6), contacts, stiffness=k, damping=b)
    assert np.allclose(sol.forces.reshape(4, 3), [[0.0, 0.0, G0 / 4]] * 4, atol=1e-12)
    assert np.allclose(acc(sol), 0.0, atol=1e-12) and sol.method == "soft"
    v = np.array([0.3, 0.0, -0.1, 0.0, 0.0, 0.0])  # sliding along x, sinking at 0.1 m/s
    sol = tc.soft(robot, q, v, np.zeros(6), contacts, stiffness=k, damping=b, tangential_damping=2.0)
    assert np.allclose(sol.forces.reshape(4, 3), [[-0.6, 0.0, G0 / 4 + 5.0]] * 4, atol=1e-12)
    apart = [Contact("cube", c.placement, penetration=-0.001) for c in cube_corners()]  # 1 mm above
    sol = tc.soft(robot, q, v, np.zeros(6), apart, stiffness=k, damping=b)
    assert np.all(sol.forces == 0.0) and np.allclose(acc(sol)[:3], [0, 0, -G0])
    coulomb = [Contact("cube", c.placement, penetration=depth, mu=0.1) for c in cube_corners()]
    sol = tc.soft(robot, q, v, np.zeros(6), coulomb, stiffness=k, damping=b, tangential_damping=20.0)
    f = sol.forces.reshape(4, 3)
    assert np.allclose(np.abs(f[:, 0]), 0.1 * f[:, 2]) and sol.residuals.cone < 1e-15


# -- (v) bad inputs ------------------------------------------------------------------------------------------


def test_bad_inputs_raise_typed_errors() -> None:
    robot, q = cube_at_rest()
    v, tau = np.zeros(6), np.zeros(6)
    cs = cube_corners()
    with pytest.raises(InvalidArgument):
        tc.jacobian(robot, q, [])
    with pytest.raises(InvalidArgument):
        tc.unilateral(robot, q, v, tau, ["cube"])  # type: ignore[list-item]
    with pytest.raises(FrameNotFound):
        tc.drift(robot, q, v, [Contact("no_such_frame")])
    with pytest.raises(FrameNotFound):
        tc.jacobian(robot, q, [Contact("cube", other="nowhere")])
    for dt in (0.0, -1e-3):
        with pytest.raises(InvalidArgument):
            tc.unilateral(robot, q, v, tau, cs, dt=dt)
        with pytest.raises(InvalidArgument):
            tc.bilateral(robot, q, v, tau, cs, dt=dt)
    with pytest.raises(NonFiniteInput):
        tc.bilateral(robot, q, v, np.full(6, np.nan), cs)
    with pytest.raises(NonFiniteInput):
        tc.unilateral(robot, q, v, [0, 0, np.inf, 0, 0, 0], cs)
    with pytest.raises(DimensionError):
        tc.free_acceleration(robot, q, v, np.zeros(5), cs)
    with pytest.raises(InvalidArgument):
        tc.delassus(robot, q, cs, method="lu")
    with pytest.raises(InvalidArgument):
        tc.delassus(robot, q, cs, damping=-1.0)
    with pytest.raises(InvalidArgument):
        tc.bilateral(robot, q, v, tau, cs, method="pinocchio")  # a fast-path method
    with pytest.raises(InvalidArgument):
        tc.bilateral(robot, q, v, tau, cs, baumgarte=(-1.0, 0.0))
    with pytest.raises(InvalidArgument):
        tc.unilateral(robot, q, v, tau, cs, mu=-0.1)
    with pytest.raises(InvalidArgument):  # a unilateral point contact needs μ
        tc.unilateral(robot, q, v, tau, cube_corners(None))
    with pytest.raises(InvalidArgument):
        tc.jacobian(robot, q, [Contact("cube", other="root_joint")])  # the same joint on both sides
    with pytest.raises(InvalidArgument):
        tc.unilateral(robot, q, v, tau, cs, max_iterations=0)
    with pytest.raises(InvalidArgument):
        tc.soft(robot, q, v, tau, cs, stiffness=-1.0, damping=0.0)
    with pytest.raises(InvalidArgument):
        tc.soft(robot, q, v, tau, [Contact("cube", kind="frame")], stiffness=1.0, damping=0.0)


def test_free_acceleration() -> None:
    robot, q = cube_at_rest()
    fm = tc.free_acceleration(robot, q, np.zeros(6), np.zeros(6), cube_corners())
    assert np.allclose(fm.acceleration, [0, 0, -G0, 0, 0, 0]) and np.allclose(
        fm.contact.reshape(4, 3), [0, 0, -G0]
    )


def test_pgs_reports_non_convergence() -> None:
    robot, q = cube_at_rest()
    sol = tc.unilateral(robot, q, np.zeros(6), np.zeros(6), cube_corners(), max_iterations=2)
    assert not sol.converged and sol.reason == "max_iterations" and sol.iterations == 2
    assert np.all(np.isfinite(sol.forces))


# -- cross-checks against the fast path (robokit.contact), once it is there ----------------------------------


def fast(name: str) -> Any:
    """robokit.contact.<name>, the fast path's twin; the test is skipped until it is written."""
    if importlib.util.find_spec("robokit.contact") is None:
        pytest.skip("robokit.contact (the fast path) is not written yet")
    function = getattr(importlib.import_module("robokit.contact"), name, None)
    if function is None:
        pytest.skip(f"robokit.contact.{name} is not written yet")
    return function


def fast_cases() -> list[tuple[robokit.Robot, np.ndarray, np.ndarray, np.ndarray, list[Contact]]]:
    solo = cached_robot("solo12")
    q, v, tau = random_state(solo, 11)
    chain = robokit.serial_chain(6, axes="random", rng=12)
    qc, vc, tc_ = random_state(chain, 12, spread=1.0)
    return [
        (
            solo,
            q,
            v,
            tau,
            [Contact(f, normal=(0.1, 0.2, 1.0)) for f in FEET[:3]] + [Contact(FEET[3], kind="frame")],
        ),
        (chain, qc, vc, tc_, chain_contacts(chain, qc)),
    ]


def test_kinematics_and_delassus_agree_with_the_fast_path() -> None:
    for robot, q, v, _, contacts in fast_cases():
        assert np.allclose(
            fast("jacobian")(robot, q, contacts), tc.jacobian(robot, q, contacts), rtol=0, atol=1e-8
        )
        assert np.allclose(
            fast("drift")(robot, q, v, contacts), tc.drift(robot, q, v, contacts), rtol=0, atol=1e-8
        )
        assert np.allclose(
            fast("position_error")(robot, q, contacts),
            tc.position_error(robot, q, contacts),
            rtol=0,
            atol=1e-8,
        )
        for method in ("cholesky", "dense"):
            assert np.allclose(
                fast("delassus")(robot, q, contacts, method=method),
                tc.delassus(robot, q, contacts, method=method),
                rtol=0,
                atol=1e-8,
            )


def test_bilateral_and_soft_agree_with_the_fast_path() -> None:
    solo, q, v, tau, contacts = fast_cases()[0]
    cube, qc = cube_at_rest()
    zero = np.zeros(6)
    cases = [(solo, q, v, tau, contacts), (cube, qc, zero, zero, cube_corners(None))]  # full rank, redundant
    for robot, q_, v_, tau_, cs in cases:
        for method in ("kkt", "schur"):
            for options in ({}, {"baumgarte": (100.0, 20.0)}, {"dt": 1e-3, "baumgarte": (100.0, 0.0)}):
                a = fast("bilateral")(robot, q_, v_, tau_, cs, method=method, **options)
                b = tc.bilateral(robot, q_, v_, tau_, cs, method=method, **options)
                ma, mb = (acc(a), acc(b)) if "dt" not in options else (vel(a), vel(b))
                assert rel_err(mb, ma) < 1e-8 and rel_err(b.forces, a.forces) < 1e-8
                assert (a.redundant, a.converged) == (b.redundant, b.converged)
                assert np.isclose(a.regularization, b.regularization, rtol=1e-6)
    soft_contacts = [Contact("cube", c.placement, penetration=0.001, mu=0.3) for c in cube_corners()]
    twist = np.array([0.3, 0.1, -0.1, 0.2, -0.1, 0.3])
    gains = {"stiffness": 1e4, "damping": 50.0, "tangential_damping": 20.0}
    a = fast("soft")(cube, qc, twist, zero, soft_contacts, **gains)
    b = tc.soft(cube, qc, twist, zero, soft_contacts, **gains)
    assert rel_err(b.forces, a.forces) < 1e-12 and rel_err(acc(b), acc(a)) < 1e-12


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_unilateral_agrees_with_the_fast_path(dt: float | None) -> None:
    robot, q = cube_at_rest()
    tau = np.zeros(6)
    tau[0] = 8.0
    a = fast("unilateral")(robot, q, np.zeros(6), tau, cube_corners(), solver="pgs", dt=dt)
    b = tc.unilateral(robot, q, np.zeros(6), tau, cube_corners(), dt=dt, tolerance=PGS_TOL)
    # the corner forces are not unique (four corners, six DoF): compare the totals and the motion
    assert np.allclose(a.forces.reshape(4, 3).sum(0), b.forces.reshape(4, 3).sum(0), atol=1e-6)
    ma = a.acceleration if dt is None else a.velocity
    mb = b.acceleration if dt is None else b.velocity
    assert ma is not None and mb is not None and np.allclose(ma, mb, atol=1e-6)
    solo = cached_robot("solo12")
    contacts = [Contact(f, mu=0.8) for f in FEET]
    zero = np.zeros(solo.nv)
    a = fast("unilateral")(solo, solo.q0, zero, zero, contacts, solver="pgs")
    b = tc.unilateral(solo, solo.q0, zero, zero, contacts, tolerance=PGS_TOL)
    assert rel_err(a.forces, b.forces) < 1e-6
