"""§5.5.1: Coulomb's cone and its projections, robokit's PGS/ADMM on the NCP, `unilateral` and `impact`.

The scene: robokit's free cube (0.2 m, 1 kg) resting on the ground on its four bottom corners (μ = 0.5), pushed
along x by a force on the free flyer. Four redundant corner contacts have non-unique forces: solvers are compared
on the resultant and on the motion, not per corner.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

import robokit
from robokit._conventions import Contact
from robokit.contact import cones, ncp
from robokit.contact.unilateral import UNILATERAL_SOLVERS, impact, unilateral
from robokit.errors import DimensionError, FrameNotFound, InvalidArgument, NonFiniteInput

MU, MASS, G0 = 0.5, 1.0, 9.81
NCP_SOLVERS = ("admm", "pgs", "pinocchio_admm", "pinocchio_pgs")
CORNERS = [np.array([sx * 0.1, sy * 0.1, -0.1]) for sx in (-1, 1) for sy in (-1, 1)]


@pytest.fixture(scope="module")
def cube():
    robot = robokit.load("free_cube")
    q = pin.neutral(robot.model)
    q[2] = 0.1
    contacts = [Contact("cube", pin.SE3(np.eye(3), p), mu=MU) for p in CORNERS]
    return robot, q, contacts


def push(fx: float) -> np.ndarray:
    tau = np.zeros(6)
    tau[0] = fx
    return tau


# -- cones ---------------------------------------------------------------------------------------------------


def _brute_projection(x: np.ndarray, mu: float) -> np.ndarray:
    cons = {"type": "ineq", "fun": lambda y: mu * y[2] - np.hypot(y[0], y[1])}
    start = cones.project_cone(x, mu) + 1e-3  # near, not at, the answer
    res = minimize(lambda y: 0.5 * np.sum((y - x) ** 2), start, constraints=[cons], method="SLSQP", tol=1e-14)
    return res.x


def test_projection_matches_a_constrained_minimisation():
    rng = np.random.default_rng(0)
    for _ in range(15):
        x, mu = rng.normal(size=3), float(rng.uniform(0.1, 1.5))
        assert np.allclose(cones.project_cone(x, mu), _brute_projection(x, mu), atol=1e-6)


def test_projection_three_cases_and_mu_zero():
    assert np.array_equal(cones.project_cone([0.1, 0.2, 1.0], 0.5), [0.1, 0.2, 1.0])  # inside
    assert np.array_equal(cones.project_cone([0.1, 0.0, -1.0], 0.5), [0.0, 0.0, 0.0])  # polar cone
    p = cones.project_cone([2.0, 0.0, 1.0], 0.5)  # boundary: (μt + n)/(1+μ²)·[μ, 0, 1] = 1.6·[0.5, 0, 1]
    assert np.allclose(p, [0.8, 0.0, 1.6])
    assert np.array_equal(cones.project_cone([3.0, -1.0, 2.0], 0.0), [0.0, 0.0, 2.0])  # the normal ray
    assert np.array_equal(cones.project_cone([3.0, -1.0, -2.0], 0.0), [0.0, 0.0, 0.0])
    assert np.array_equal(cones.project_dual_cone([3.0, -1.0, -2.0], 0.0), [3.0, -1.0, 0.0])  # half-space


def test_moreau_decomposition_idempotence_and_duality():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 3)) * 3.0
    mus = rng.uniform(0.0, 2.0, size=200)
    P = cones.project_cone(X, mus)
    D = cones.project_dual_cone(-X, mus)  # P_{K°}(x) = −P_{K*}(−x)
    assert np.allclose(P - D, X, atol=1e-12)  # x = P_K(x) + P_{K°}(x)
    assert np.allclose(np.sum(P * D, axis=1), 0.0, atol=1e-10)  # orthogonal
    assert np.allclose(cones.project_cone(P, mus), P, atol=1e-12)  # idempotent
    assert np.all(cones.in_cone(P, mus, tolerance=1e-12))
    assert cones.cone_distance(P, mus) < 1e-12 and cones.dual_cone_distance(D, mus) < 1e-12
    mu = 0.7  # K_μ* = K_{1/μ}
    assert np.allclose(cones.project_dual_cone(X, mu), cones.project_cone(X, 1.0 / mu), atol=1e-12)


def test_pyramid_is_inscribed_and_touches_the_cone_on_the_axes():
    C = cones.pyramid(MU, 4)
    assert C.shape == (4, 3)
    assert np.all(C @ [MU, 0.0, 1.0] <= 1e-12) and np.any(np.isclose(C @ [MU, 0.0, 1.0], 0.0))
    rng = np.random.default_rng(2)
    for k in (4, 8, 16):
        Ck = cones.pyramid(MU, k)
        Y = rng.normal(size=(500, 3))
        inside = np.all(Y @ Ck.T <= 0.0, axis=1)
        assert np.all(cones.in_cone(Y[inside], MU, tolerance=1e-12))  # inscribed
    assert cones.pyramid(0.0, 4).shape == (5, 3)  # λ_n ≥ 0 appended
    with pytest.raises(InvalidArgument):
        cones.pyramid(MU, 2)
    with pytest.raises(InvalidArgument):
        cones.pyramid(-0.1)
    with pytest.raises(NonFiniteInput):
        cones.project_cone([np.nan, 0.0, 1.0], MU)
    with pytest.raises(DimensionError):
        cones.project_cone([1.0, 2.0], MU)


# -- ncp on a hand-built cube problem (no robot) --------------------------------------------------------------


def _hand_cube(fx: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    inertia = MASS * 0.2**2 / 6.0
    J = np.vstack([np.hstack([np.eye(3), -pin.skew(p)]) for p in CORNERS])  # body at identity
    Minv = np.diag([1 / MASS] * 3 + [1 / inertia] * 3)
    a_free = np.array([fx / MASS, 0.0, -G0, 0.0, 0.0, 0.0])
    return J @ Minv @ J.T, J @ a_free, Minv @ J.T, a_free


@pytest.mark.parametrize("fx", [0.0, 3.0, 8.0])
@pytest.mark.parametrize(
    "solve",
    [ncp.admm, ncp.pgs, lambda *a, **k: ncp.pgs(*a, step="split", **k)],
    ids=["admm", "pgs", "pgs_split"],
)
def test_ncp_solvers_on_a_hand_built_cube(fx, solve):
    G, g, MinvJt, a_free = _hand_cube(fx)
    contacts = [Contact("cube", pin.SE3(np.eye(3), p)) for p in CORNERS]
    res = solve(G, g, contacts, mu=MU)
    assert res.converged and res.reason == "converged" and res.residual.total <= 1e-10
    F = res.forces.reshape(4, 3).sum(axis=0)
    friction = -min(fx, MU * MASS * G0)
    assert np.allclose(F, [friction, 0.0, MASS * G0], atol=1e-8)
    assert np.allclose(res.sigma, G @ res.forces + g)
    qdd = a_free + MinvJt @ res.forces
    assert np.allclose(qdd, [max(fx - MU * MASS * G0, 0.0) / MASS, 0, 0, 0, 0, 0], atol=1e-8)


def test_ncp_warm_start_bilateral_blocks_and_budget():
    G, g, _, _ = _hand_cube(8.0)
    contacts = [Contact("cube", pin.SE3(np.eye(3), p)) for p in CORNERS]
    cold = ncp.admm(G, g, contacts, mu=MU)
    warm = ncp.admm(G, g, contacts, mu=MU, warm_start=cold.forces)
    assert warm.iterations <= 1 and warm.converged
    assert ncp.pgs(G, g, contacts, mu=MU, warm_start=cold.forces).iterations <= 2
    short = ncp.pgs(G, g, contacts, mu=MU, max_iterations=2)
    assert not short.converged and short.reason == "max_iterations" and np.isfinite(short.forces).all()
    # bilateral: all corners held, σ = 0 (the cube does not move although pushed)
    for solve in (ncp.admm, ncp.pgs):
        res = solve(G, g, contacts, bilateral=True, tolerance=1e-9)
        assert res.converged and np.abs(res.sigma).max() <= 1e-9
        assert np.allclose(res.forces.reshape(4, 3).sum(0), [-8.0, 0.0, MASS * G0], atol=1e-7)
    with pytest.raises(InvalidArgument, match="μ"):
        ncp.pgs(G, g, contacts)
    with pytest.raises(InvalidArgument):
        ncp.pgs(G, g, contacts, mu=MU, relaxation=2.5)
    with pytest.raises(DimensionError):
        ncp.admm(G[:6, :6], g, contacts, mu=MU)
    residual = ncp.ncp_residual(cold.forces, cold.sigma, contacts, mu=MU)
    assert residual.total == pytest.approx(cold.residual.total)


# -- unilateral on the robot ------------------------------------------------------------------------------------


@pytest.mark.parametrize("dt", [None, 1e-3])
@pytest.mark.parametrize("fx", [0.0, 3.0, 8.0])
def test_cube_pushed_on_the_ground_every_solver_agrees(cube, fx, dt):
    robot, q, contacts = cube
    v = np.zeros(6)
    friction = -min(fx, MU * MASS * G0)
    slide = max(fx - MU * MASS * G0, 0.0) / MASS  # q̈_x; at the velocity level v⁺_x = dt q̈_x
    expected = np.array([slide if dt is None else dt * slide, 0, 0, 0, 0, 0])
    resultants, motions = [], []
    for solver in NCP_SOLVERS:
        sol = unilateral(robot, q, v, push(fx), contacts, solver=solver, dt=dt, tolerance=1e-11)
        assert sol.converged and sol.method == solver and sol.reason == "converged"
        motion = sol.acceleration if dt is None else sol.velocity
        assert (sol.velocity is None) == (dt is None) and motion is not None
        res = sol.residuals
        assert max(res.dynamics, res.constraint, res.complementarity, res.cone) < 1e-8, (solver, res)
        assert res.dissipation < 1e-6, (solver, res)
        F = sol.forces.reshape(4, 3).sum(axis=0)
        assert np.allclose(F, [friction, 0.0, MASS * G0], atol=1e-6), (solver, F)
        assert np.allclose(motion, expected, atol=1e-8), (solver, motion)
        resultants.append(F)
        motions.append(motion)
    assert np.ptp(np.array(resultants), axis=0).max() < 1e-6
    assert np.ptp(np.array(motions), axis=0).max() < 1e-8


def test_sliding_friction_opposes_the_slip(cube):
    robot, q, contacts = cube
    from robokit.contact import jacobian

    sol = unilateral(robot, q, np.zeros(6), push(8.0), contacts, dt=1e-3)
    assert sol.velocity is not None
    sigma = (jacobian(robot, q, contacts) @ sol.velocity).reshape(4, 3)
    lam = sol.forces.reshape(4, 3)
    for s, f in zip(sigma, lam, strict=True):
        assert s[0] > 0.0 and abs(s[2]) < 1e-9  # slides along +x, stays on the ground
        assert np.allclose(
            f[:2], -MU * f[2] * s[:2] / np.linalg.norm(s[:2]), atol=1e-7
        )  # on the cone, opposing


def test_an_opening_contact_carries_no_force(cube):
    robot, q, contacts = cube
    v = np.zeros(6)
    v[2] = 1.0  # moving up
    for solver in NCP_SOLVERS:
        sol = unilateral(robot, q, v, np.zeros(6), contacts, solver=solver, dt=1e-3)
        assert sol.converged and np.abs(sol.forces).max() < 1e-9
        assert sol.velocity is not None and sol.velocity[2] == pytest.approx(1.0 - 1e-3 * G0)
    up = push(0.0)
    up[2] = 20.0  # lifted harder than gravity: the acceleration level opens too
    sol = unilateral(robot, q, np.zeros(6), up, contacts)
    assert np.abs(sol.forces).max() < 1e-9 and sol.acceleration is not None
    assert sol.acceleration[2] == pytest.approx(20.0 - G0)


@pytest.mark.parametrize("solver", NCP_SOLVERS)
def test_impact_of_a_falling_cube_is_inelastic(cube, solver):
    robot, q, contacts = cube
    v = np.zeros(6)
    v[2] = -1.0
    sol = impact(robot, q, v, contacts, solver=solver)
    assert sol.converged and sol.velocity is not None and sol.acceleration is None
    assert np.allclose(sol.velocity, 0.0, atol=1e-8)
    assert np.allclose(sol.forces.reshape(4, 3).sum(0), [0.0, 0.0, MASS * 1.0], atol=1e-6)  # p = m Δv
    bounce = impact(robot, q, v, contacts, solver=solver, restitution=0.5)
    assert bounce.velocity is not None and bounce.velocity[2] == pytest.approx(0.5, abs=1e-8)


def test_warm_start_and_mu_argument(cube):
    robot, q, _ = cube
    bare = [Contact("cube", pin.SE3(np.eye(3), p)) for p in CORNERS]
    a = unilateral(robot, q, np.zeros(6), push(8.0), bare, mu=MU, dt=1e-3)
    assert all(c.mu == MU for c in a.contacts)
    b = unilateral(robot, q, np.zeros(6), push(8.0), bare, mu=MU, dt=1e-3, warm_start=a.forces)
    assert b.iterations <= 1 and np.allclose(a.velocity, b.velocity, atol=1e-9)
    c = unilateral(
        robot, q, np.zeros(6), push(8.0), bare, mu=MU, dt=1e-3, solver="pinocchio_admm", warm_start=a.forces
    )
    assert c.converged and c.iterations < 20


def test_bad_inputs_raise_typed_errors(cube):
    robot, q, contacts = cube
    v, tau = np.zeros(6), np.zeros(6)
    bare = [Contact("cube", pin.SE3(np.eye(3), p), name=f"corner{i}") for i, p in enumerate(CORNERS)]
    with pytest.raises(InvalidArgument, match="solver"):
        unilateral(robot, q, v, tau, contacts, solver="lemke")
    with pytest.raises(InvalidArgument, match="corner0"):
        unilateral(robot, q, v, tau, bare)
    with pytest.raises(InvalidArgument, match="corner0"):
        impact(robot, q, v, bare)
    for dt in (0.0, -1e-3):
        with pytest.raises(InvalidArgument, match="dt"):
            unilateral(robot, q, v, tau, contacts, dt=dt)
    with pytest.raises(NonFiniteInput):
        unilateral(robot, q, v, np.array([np.nan, 0, 0, 0, 0, 0]), contacts)
    with pytest.raises(NonFiniteInput):
        unilateral(robot, q, v, tau, contacts, dt=float("nan"))
    with pytest.raises(InvalidArgument, match="contact"):
        unilateral(robot, q, v, tau, [])
    with pytest.raises(FrameNotFound):
        unilateral(robot, q, v, tau, [Contact("nowhere", mu=MU)])
    with pytest.raises(InvalidArgument):
        unilateral(robot, q, v, tau, contacts, mu=-0.1)
    with pytest.raises(InvalidArgument):
        impact(robot, q, v, contacts, restitution=1.5)
    with pytest.raises(InvalidArgument):
        impact(robot, q, v, contacts, solver="relaxed_qp")
    with pytest.raises(DimensionError):
        unilateral(robot, q, v, tau, contacts, warm_start=np.zeros(3))
    assert "relaxed_qp" in UNILATERAL_SOLVERS
