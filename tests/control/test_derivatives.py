"""Every derivative of robokit.control against central finite differences on the manifold (issue 14 §1).

The solvers move in tangent coordinates: a state varies as x ⊕ δx and a difference of states is read as
x₁ ⊖ x₀ (``pin.integrate`` / ``pin.difference``), so every Jacobian here is checked column by column as

    ∂g/∂δxᵢ ≈ (g(x ⊕ h eᵢ) ⊖ g(x ⊕ −h eᵢ)) / 2h        (central differences, error O(h²))

- the dynamics' Fx, Fu (ForwardDynamics with Euler and RK4 on arms with continuous joints (Kinova) and revolute
  ones (UR5, the double pendulum), Euler on free-flyers (Hector, Iris), with and without an actuation matrix;
  LinearDynamics), and DDP's second-order contraction ``hessian_product`` against second differences of f;
- every cost class: the gradient w RᵀAr against differences of the value, the residual's Jacobian R against
  differences of the residual, and the Gauss–Newton Hessian w RᵀAR that ``add_derivatives`` adds;
- the states' jdiff / jintegrate;
- a knot's stacked derivatives (what one backward pass reads) against differences of the knot's cost.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit import control
from robokit.control import problems
from robokit.control.costs import Kinematics

#: Steps of the central differences of first derivatives and of the second differences of hessian_product.
H1, H2 = 1e-6, 1e-5


def _random_x(
    robot: robokit.Robot, rng: np.random.Generator, spread: float = 0.7, speed: float = 1.0
) -> np.ndarray:
    """A state (q, v) away from the neutral configuration: q = q₀ ⊕ δq, v random (works on free-flyers too)."""
    model = robot.model
    q = pin.integrate(model, pin.neutral(model), spread * rng.normal(size=model.nv))
    return np.concatenate([q, speed * rng.normal(size=model.nv)])


def _minus(S: Any, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """x₁ ⊖ x₀ as ``S.diff``, but with each continuous joint's angle by atan2: Pinocchio 4.1's ⊖ on S¹ returns
    0 for some differences below ~1e-8 rad (e.g. (0.8811088758326237, −0.4729134687540316) to
    (0.8811088794628497, −0.4729134619903747), 7.7e-9 rad apart), which finite differences cannot afford."""
    d = S.diff(x0, x1)
    if isinstance(S, control.MultibodyState):
        for j in S.model.joints[1:]:
            if j.nq == 2 and j.nv == 1:
                (c0, s0), (c1, s1) = x0[j.idx_q : j.idx_q + 2], x1[j.idx_q : j.idx_q + 2]
                d[j.idx_v] = np.arctan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
    return d


def test_pinocchio_s_difference_on_a_continuous_joint_loses_small_angles() -> None:
    """Why :func:`_minus` exists (a Pinocchio 4.1 fact, not robokit's): if this starts failing, drop it."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "j")
    a = np.array([0.8811088758326237, -0.4729134687540316])
    b = np.array([0.8811088794628497, -0.4729134619903747])
    assert pin.difference(model, a, b)[0] == 0.0
    assert np.arctan2(b[1], b[0]) - np.arctan2(a[1], a[0]) == pytest.approx(7.6763e-9, rel=1e-4)


def _fd_columns(g: Callable[[int, float], np.ndarray], n: int, h: float = H1) -> np.ndarray:
    """The matrix whose column i is (g(i, +h) − g(i, −h)) / 2h."""
    return np.column_stack([(g(i, h) - g(i, -h)) / (2.0 * h) for i in range(n)])


def _unit(n: int, i: int, step: float) -> np.ndarray:
    e = np.zeros(n)
    e[i] = step
    return e


def _close(actual: np.ndarray, expected: np.ndarray, tol: float, what: str) -> None:
    """|actual − expected| ≤ tol · max(1, max |expected|), entrywise."""
    scale = max(1.0, float(np.abs(expected).max()))
    err = float(np.abs(actual - expected).max())
    assert err <= tol * scale, f"{what}: max error {err:.3g} > {tol:g} × {scale:.3g}"


# --- the states ------------------------------------------------------------------------------------------------


def _states() -> list[Any]:
    return [
        pytest.param(lambda: control.VectorState(5), id="vector"),
        pytest.param(lambda: control.MultibodyState(cached_robot("kinova")), id="kinova(continuous)"),
        pytest.param(lambda: control.MultibodyState(cached_robot("hector")), id="hector(free-flyer)"),
    ]


def _state_point(S: control.State, rng: np.random.Generator) -> np.ndarray:
    if isinstance(S, control.MultibodyState):
        return _random_x(S.robot, rng)
    return rng.normal(size=S.nx)


@pytest.mark.parametrize("make", _states())
def test_jdiff_and_jintegrate_are_the_derivatives_of_diff_and_integrate(make: Any, rng: Any) -> None:
    S = make()
    x0, x1 = _state_point(S, rng), _state_point(S, rng)
    n = S.ndx
    J0, J1 = S.jdiff(x0, x1)
    # ∂(x₁ ⊖ x₀)/∂x₀: x₀ moves along its tangent; the difference is a vector (ℝⁿᵈˣ), differentiated as one
    fd0 = _fd_columns(lambda i, h: S.diff(S.integrate(x0, _unit(n, i, h)), x1), n)
    fd1 = _fd_columns(lambda i, h: S.diff(x0, S.integrate(x1, _unit(n, i, h))), n)
    _close(J0, fd0, 1e-7, "jdiff ∂/∂x0")
    _close(J1, fd1, 1e-7, "jdiff ∂/∂x1")
    dx = 0.8 * rng.normal(size=n)
    Jx, Jdx = S.jintegrate(x0, dx)
    base = S.integrate(x0, dx)
    fdx = _fd_columns(lambda i, h: S.diff(base, S.integrate(S.integrate(x0, _unit(n, i, h)), dx)), n)
    fddx = _fd_columns(lambda i, h: S.diff(base, S.integrate(x0, dx + _unit(n, i, h))), n)
    _close(Jx, fdx, 1e-7, "jintegrate ∂/∂x")
    _close(Jdx, fddx, 1e-7, "jintegrate ∂/∂dx")
    # ⊕ and ⊖ undo each other
    np.testing.assert_allclose(S.diff(x0, S.integrate(x0, dx)), dx, atol=1e-12)
    assert S.check(S.zero()).shape == (S.nx,)


def test_the_euclidean_flag_is_true_on_revolute_and_continuous_joints_only() -> None:
    assert control.MultibodyState(cached_robot("kinova")).euclidean
    assert control.MultibodyState(cached_robot("ur5")).euclidean
    assert not control.MultibodyState(cached_robot("hector")).euclidean


# --- the dynamics ----------------------------------------------------------------------------------------------


def _actuation(name: str, nv: int, rng: np.random.Generator) -> np.ndarray | None:
    if name == "none":
        return None
    if name == "thrusters":
        return problems.quadrotor_actuation()
    if name == "shoulder":
        return np.array([[1.0], [0.0]])
    if name == "elbow":
        return np.array([[0.0], [1.0]])
    return rng.normal(size=(nv, 3))  # "random": three motors driving every joint


DYNAMICS = [
    ("kinova", "euler", "none"),
    ("kinova", "rk4", "none"),
    ("kinova", "euler", "random"),
    ("kinova", "rk4", "random"),
    ("ur5", "euler", "none"),
    ("ur5", "rk4", "none"),
    ("double_pendulum", "euler", "shoulder"),
    ("double_pendulum", "rk4", "elbow"),
    ("hector", "euler", "none"),
    ("hector", "euler", "thrusters"),
    ("iris", "euler", "none"),
    ("iris", "euler", "thrusters"),
]


def _dynamics(robot_name: str, integrator: str, actuation: str, rng: np.random.Generator) -> Any:
    robot = cached_robot(robot_name)
    S = _actuation(actuation, robot.nv, rng)
    return control.ForwardDynamics(robot, dt=0.02, integrator=integrator, actuation=S)


@pytest.mark.parametrize(("robot_name", "integrator", "actuation"), DYNAMICS)
def test_forward_dynamics_jacobians_match_finite_differences_on_the_manifold(
    robot_name: str, integrator: str, actuation: str, rng: Any
) -> None:
    D = _dynamics(robot_name, integrator, actuation, rng)
    for _ in range(2):
        _check_dynamics(D, _random_x(D.robot, rng, speed=0.5), rng.normal(size=D.nu))


def _check_dynamics(D: Any, x: np.ndarray, u: np.ndarray) -> None:
    S, nu = D.state, D.nu
    xn, Fx, Fu = D.derivatives(x, u)
    np.testing.assert_allclose(xn, D.step(x, u), rtol=0, atol=1e-12)
    assert Fx.shape == (S.ndx, S.ndx) and Fu.shape == (S.ndx, nu)
    fx = _fd_columns(lambda i, h: _minus(S, xn, D.step(S.integrate(x, _unit(S.ndx, i, h)), u)), S.ndx)
    fu = _fd_columns(lambda i, h: _minus(S, xn, D.step(x, u + _unit(nu, i, h))), nu)
    _close(Fx, fx, 1e-7, f"{D!r} Fx")
    _close(Fu, fu, 1e-7, f"{D!r} Fu")


def test_linear_dynamics_jacobians_are_a_and_b(rng: Any) -> None:
    A, B, c = rng.normal(size=(4, 4)), rng.normal(size=(4, 2)), rng.normal(size=4)
    D = control.LinearDynamics(A, B, c)
    x, u = rng.normal(size=4), rng.normal(size=2)
    xn, Fx, Fu = D.derivatives(x, u)
    np.testing.assert_allclose(xn, A @ x + B @ u + c, atol=1e-12)
    fx = _fd_columns(lambda i, h: D.step(x + _unit(4, i, h), u), 4)
    fu = _fd_columns(lambda i, h: D.step(x, u + _unit(2, i, h)), 2)
    np.testing.assert_allclose(Fx, fx, atol=1e-8)
    np.testing.assert_allclose(Fu, fu, atol=1e-8)
    np.testing.assert_array_equal(D.hessian_product(x, u, rng.normal(size=4)), np.zeros((6, 6)))


def _second_differences(D: Any, x: np.ndarray, u: np.ndarray, lam: np.ndarray, h: float = H2) -> np.ndarray:
    """∇²_z (λ · (f(x ⊕ δx, u + δu) ⊖ f(x, u))) at z = 0 by the four-point second difference."""
    S = D.state
    ndx, nu = S.ndx, D.nu
    n = ndx + nu
    base = D.step(x, u)

    def phi(z: np.ndarray) -> float:
        return float(lam @ _minus(S, base, D.step(S.integrate(x, z[:ndx]), u + z[ndx:])))

    Hm = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            ei, ej = _unit(n, i, h), _unit(n, j, h)
            Hm[i, j] = Hm[j, i] = (phi(ei + ej) - phi(ei - ej) - phi(ej - ei) + phi(-ei - ej)) / (4.0 * h * h)
    return Hm


@pytest.mark.parametrize(
    ("robot_name", "integrator", "actuation"),
    [
        ("kinova", "euler", "none"),
        ("ur5", "rk4", "none"),
        ("double_pendulum", "euler", "shoulder"),
        ("double_pendulum", "rk4", "elbow"),
        ("hector", "euler", "thrusters"),
    ],
)
def test_the_ddp_hessian_product_matches_second_differences_of_f(
    robot_name: str, integrator: str, actuation: str, rng: Any
) -> None:
    """Σᵢ λᵢ ∇²fᵢ (the second-order term of DDP's Q), on flat joints (vector spaces, S¹) and on a free-flyer."""
    D = _dynamics(robot_name, integrator, actuation, rng)
    x = _random_x(D.robot, rng, speed=0.5)
    u = rng.normal(size=D.nu)
    lam = rng.normal(size=D.state.ndx)
    Hp = D.hessian_product(x, u, lam)
    np.testing.assert_allclose(Hp, Hp.T, atol=1e-12)
    _close(Hp, _second_differences(D, x, u, lam), 1e-5, f"{D!r} hessian_product")


# --- the costs -------------------------------------------------------------------------------------------------


@functools.cache
def _panda_with_sphere() -> robokit.Robot:
    """A Panda (fingers locked, loaded for this module: add_obstacle changes the robot) with a sphere of 5 cm
    beside its hand."""
    from robokit.collision import add_obstacle
    from robokit.collision.shapes import sphere

    robot = robokit.load("panda", locked_joints=problems.PANDA_FINGERS)
    pin.framesForwardKinematics(robot.model, robot.data, robot.q0)
    hand = robot.data.oMf[robot.frame_id("panda_hand")].translation
    add_obstacle(robot, "ball", sphere(0.05), pin.SE3(np.eye(3), hand + np.array([0.0, 0.17, 0.02])))
    return robot


def _collision_cost(
    robot: robokit.Robot, pair: tuple[str, str], distance: float, *, convex: bool = True
) -> control.CollisionCost:
    return control.CollisionCost(robot, pair, distance=distance, weight=3.0, convex=convex)


def _case(name: str, rng: np.random.Generator) -> tuple[Any, np.ndarray, np.ndarray, Any]:
    """(cost, x, u, state) of a named case: a cost with weights ≠ 1 at a point where it is smooth and active."""
    if name == "state_vector":
        S: Any = control.VectorState(4)
        return (
            control.StateCost(S, rng.normal(size=4), weights=rng.uniform(0.5, 2, 4), weight=0.7),
            rng.normal(size=4),
            rng.normal(size=2),
            S,
        )
    robot_name = {
        "state_kinova": "kinova",
        "state_hector": "hector",
        "control": "ur5",
        "placement_kinova": "kinova",
        "placement_hector": "hector",
        "translation_ur5": "ur5",
        "translation_iris": "iris",
        "velocity_kinova": "kinova",
        "velocity_hector": "hector",
        "com_ur5": "ur5",
        "com_hector": "hector",
        "joint_limits_ur5": "ur5",
        "joint_limits_kinova": "kinova",
        "control_limits": "ur5",
        "periodic": "double_pendulum",
    }.get(name)
    if name.startswith("collision"):
        robot = _panda_with_sphere()
    else:
        assert robot_name is not None, name
        robot = cached_robot(robot_name)
    S = control.MultibodyState(robot)
    nv = robot.nv
    x = _random_x(robot, rng, 0.5 if name.startswith("collision") else 0.7)
    if name.startswith("collision"):
        x[: robot.nq] = pin.integrate(robot.model, robot.q0, 0.05 * rng.normal(size=nv))
    u = 2.0 * rng.normal(size=nv)
    M = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    a6 = rng.uniform(0.5, 2.0, 6)
    a3 = rng.uniform(0.5, 2.0, 3)
    if name in ("state_kinova", "state_hector"):
        cost: Any = control.StateCost(
            S, _random_x(robot, rng), weights=rng.uniform(0.5, 2, S.ndx), weight=0.3
        )
    elif name == "control":
        cost = control.ControlCost(nv, rng.normal(size=nv), weights=rng.uniform(0.5, 2, nv), weight=0.1)
    elif name == "placement_kinova":
        cost = control.FramePlacementCost(robot, "j2s6s200_end_effector", M, weights=a6, weight=2.0)
    elif name == "placement_hector":
        cost = control.FramePlacementCost(robot, "base_link", M, weights=a6, weight=2.0)
    elif name == "translation_ur5":
        cost = control.FrameTranslationCost(robot, "tool0", M.translation, weights=a3, weight=5.0)
    elif name == "translation_iris":
        cost = control.FrameTranslationCost(robot, "iris__rotor_2", M.translation, weights=a3, weight=5.0)
    elif name == "velocity_kinova":
        cost = control.FrameVelocityCost(robot, "j2s6s200_end_effector", rng.normal(size=6), weights=a6)
    elif name == "velocity_hector":
        cost = control.FrameVelocityCost(robot, "base_link", rng.normal(size=6), weights=a6, weight=0.5)
    elif name in ("com_ur5", "com_hector"):
        cost = control.CoMPositionCost(robot, rng.normal(size=3), weights=a3, weight=4.0)
    elif name == "joint_limits_ur5":
        # bounds around q: joint 0, 3 below their lower bound, 1, 4 above their upper one, 2, 5 inside; the
        # speeds: v beyond ±v_max on joints 0 and 2
        q = x[: robot.nq]
        lo, hi = q - 1.0, q + 1.0
        lo[[0, 3]] = q[[0, 3]] + 0.2
        hi[[0, 3]] = q[[0, 3]] + 1.0
        lo[[1, 4]] = q[[1, 4]] - 1.0
        hi[[1, 4]] = q[[1, 4]] - 0.3
        vmax = robot.model.velocityLimit
        x[robot.nq + 0] = vmax[0] + 0.5
        x[robot.nq + 2] = -vmax[2] - 0.4
        x[robot.nq + 1] = 0.5 * vmax[1]
        cost = control.JointLimitCost(robot, lower=lo, upper=hi, velocity=True, weight=3.0)
    elif name == "joint_limits_kinova":
        # the model's limits on the three revolute joints (the continuous ones have none): two outside
        model = robot.model
        limited = [j for j in model.joints[1:] if j.nq == 1]
        x[limited[0].idx_q] = model.upperPositionLimit[limited[0].idx_q] + 0.3
        x[limited[1].idx_q] = model.lowerPositionLimit[limited[1].idx_q] - 0.2
        x[limited[2].idx_q] = 0.5 * (
            model.lowerPositionLimit[limited[2].idx_q] + model.upperPositionLimit[limited[2].idx_q]
        )
        cost = control.JointLimitCost(robot, weight=2.0)
    elif name == "control_limits":
        lo, hi = u - 1.0, u + 1.0
        lo[[0, 2]] = u[[0, 2]] + 0.5
        hi[[0, 2]] = u[[0, 2]] + 2.0
        hi[4] = u[4] - 0.7
        cost = control.ControlLimitCost(nv, lo, hi, weight=2.0)
    elif name == "collision_obstacle":
        cost = _collision_cost(robot, ("panda_hand_0", "ball"), 0.3)
    elif name == "collision_links":  # both geometries move
        cost = _collision_cost(robot, ("panda_hand_0", "panda_link3_0"), 0.6)
    elif name == "collision_mesh":  # the meshes themselves (Coal's BVH distance), not their convex hulls
        cost = _collision_cost(robot, ("panda_link5_0", "ball"), 0.6, convex=False)
    elif name == "periodic":
        cost = control.PeriodicStateCost(S, weights=rng.uniform(0.5, 2, 6), weight=3.0)
    else:
        raise AssertionError(name)
    return cost, x, u, S


COST_CASES = [
    "state_vector",
    "state_kinova",
    "state_hector",
    "control",
    "placement_kinova",
    "placement_hector",
    "translation_ur5",
    "translation_iris",
    "velocity_kinova",
    "velocity_hector",
    "com_ur5",
    "com_hector",
    "joint_limits_ur5",
    "joint_limits_kinova",
    "control_limits",
    "collision_obstacle",
    "collision_links",
    "collision_mesh",
    "periodic",
]


def test_every_cost_class_has_a_case() -> None:
    tested = {type(_case(name, np.random.default_rng(0))[0]) for name in COST_CASES}
    assert tested == set(control.COSTS)


class _Evaluator:
    """ℓ and r of one cost at (x ⊕ δx, u + δu), with the kinematics a knot would compute."""

    def __init__(self, cost: Any, S: Any) -> None:
        self.cost, self.S = cost, S
        self.kin = Kinematics(cost.robot) if cost.robot is not None else None

    def _kin(self, x: np.ndarray, derivatives: bool) -> Any:
        if self.kin is not None:
            self.kin.compute(x, self.cost.needs, derivatives)
        return self.kin

    def residual(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.array(self.cost.residual(self._kin(x, False), x, u), dtype=float)

    def value(self, x: np.ndarray, u: np.ndarray) -> float:
        return self.cost.value_of(self.residual(x, u))

    def at(self, x: np.ndarray, u: np.ndarray, z: np.ndarray, what: str) -> Any:
        ndx = self.S.ndx
        x1, u1 = self.S.integrate(x, z[:ndx]), u + z[ndx:]
        return self.value(x1, u1) if what == "value" else self.residual(x1, u1)


def _block(block: str, ndx: int, nu: int) -> slice:
    nv = ndx // 2
    return {
        "x": slice(0, ndx),
        "q": slice(0, nv),
        "v": slice(nv, ndx),
        "u": slice(ndx, ndx + nu),
    }[block]


@pytest.mark.parametrize("name", COST_CASES)
def test_cost_gradient_and_gauss_newton_hessian_match_finite_differences(name: str, rng: Any) -> None:
    _check_cost(*_case(name, rng), name=name)


def _check_cost(cost: Any, x: np.ndarray, u: np.ndarray, S: Any, *, name: str) -> None:
    nu = len(u)
    ndx = S.ndx
    n = ndx + nu
    ev = _Evaluator(cost, S)
    r = ev.residual(x, u)
    assert r.shape == (cost.nr,)
    assert np.any(r != 0.0), f"{name}: the cost is not active at the test point"
    # analytic: the residual's Jacobian on its block and what add_derivatives adds there
    kin = ev._kin(x, True)
    R_block = cost.jacobian(kin, x, u, cost.residual(kin, x, u))
    sl = _block(cost.block, ndx, nu)
    R = np.zeros((cost.nr, n))
    R[:, sl] = R_block
    size = sl.stop - sl.start
    g, Hm = np.zeros(size), np.zeros((size, size))
    kin = ev._kin(x, True)
    value = cost.add_derivatives(kin, x, u, g, Hm)
    assert value == pytest.approx(ev.value(x, u), rel=1e-12, abs=1e-300)
    # finite differences over every variable z = (δx, δu): the residual does not depend on the others
    R_fd = _fd_columns(lambda i, h: ev.at(x, u, _unit(n, i, h), "residual"), n)
    g_fd = _fd_columns(lambda i, h: np.array([ev.at(x, u, _unit(n, i, h), "value")]), n)[0]
    tol = 5e-6 if name.startswith("collision") else 1e-7
    _close(R, R_fd, tol, f"{name}: residual Jacobian R")
    g_full = np.zeros(n)
    g_full[sl] = g
    _close(g_full, g_fd, tol, f"{name}: gradient w RᵀAr")
    a = np.ones(cost.nr) if cost.weights is None else cost.weights
    np.testing.assert_allclose(Hm, cost.weight * R_block.T @ (a[:, None] * R_block), rtol=1e-12, atol=1e-12)
    H_fd = cost.weight * R_fd.T @ (a[:, None] * R_fd)
    _close(Hm, H_fd[sl, sl], 10 * tol, f"{name}: Gauss–Newton Hessian w RᵀAR")


def test_the_collision_cost_is_zero_beyond_the_safety_distance() -> None:
    robot = _panda_with_sphere()
    cost = _collision_cost(robot, ("panda_hand_0", "ball"), 0.0)
    S = control.MultibodyState(robot)
    x = np.concatenate([robot.q0, np.zeros(robot.nv)])
    ev = _Evaluator(cost, S)
    assert ev.residual(x, np.zeros(robot.nv)) == pytest.approx([0.0])
    kin = ev._kin(x, True)
    np.testing.assert_array_equal(cost.jacobian(kin, x, None, np.zeros(1)), np.zeros((1, robot.nv)))


def test_the_collision_distance_is_coal_s_distance_of_the_pair() -> None:
    """r = d_safe − d: d read back from the residual equals robokit.collision's distance of the pair."""
    from robokit import collision

    robot = _panda_with_sphere()
    cost = _collision_cost(robot, ("panda_hand_0", "ball"), 1.0)
    x = np.concatenate([robot.q0, np.zeros(robot.nv)])
    d = 1.0 - _Evaluator(cost, control.MultibodyState(robot)).residual(x, np.zeros(robot.nv))[0]
    pairs = [p for p in collision.distances(robot, robot.q0) if set(p.geometries) == {"panda_hand_0", "ball"}]
    assert pairs, "robokit.collision pairs the ball with the hand"
    assert d == pytest.approx(pairs[0].distance, abs=1e-9)
    assert 0.0 < d < 0.2


def test_collision_cost_builds_without_a_warning() -> None:
    """Coal 3 deprecated DistanceRequest.enable_nearest_points: setting it warned, an error in this suite."""
    robot = _panda_with_sphere()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        control.CollisionCost(robot, ("panda_hand_0", "ball"), distance=0.05)


# --- a knot's stacked derivatives ------------------------------------------------------------------------------


def _small_problems() -> list[Any]:
    def panda() -> control.ShootingProblem:
        return problems.panda_reach(horizon=2, obstacle=True, safety_distance=0.5)

    def kinova_velocity() -> control.ShootingProblem:
        robot = cached_robot("kinova")
        dyn = control.ForwardDynamics(robot, dt=1e-2)
        frame = "j2s6s200_end_effector"
        knot = control.Knot(dyn, [control.FrameVelocityCost(robot, frame), control.ControlCost(dyn.nu)])
        x0 = np.concatenate([robot.reference_configurations["arm_up"], np.zeros(robot.nv)])
        return control.ShootingProblem(x0, knot, [control.FrameVelocityCost(robot, frame)], horizon=2)

    return [
        pytest.param(lambda: problems.kinova_reach(horizon=2), id="kinova_reach"),
        pytest.param(kinova_velocity, id="kinova_frame_velocity"),
        pytest.param(lambda: problems.double_pendulum_swing_up(horizon=2), id="double_pendulum"),
        pytest.param(lambda: problems.quadrotor_reach(horizon=2), id="quadrotor_reach"),
        pytest.param(lambda: problems.ur5_path(horizon=2), id="ur5_path"),
        pytest.param(panda, id="panda_reach(obstacle)"),
    ]


@pytest.mark.parametrize("build", _small_problems())
def test_the_stacked_knot_derivatives_match_finite_differences_of_the_knot_cost(build: Any, rng: Any) -> None:
    """What the backward pass reads: Fx, Fu of each knot's dynamics, and lx, lu of Δt Σ ℓ (the terminal
    knot unscaled) against differences of the knot's cost; lxx, luu symmetric positive semi-definite."""
    P = build()
    S = P.state
    T, ndx, nu = P.horizon, P.ndx, P.nu
    xs = np.array([S.integrate(P.x0, 0.05 * rng.normal(size=ndx)) for _ in range(T + 1)])
    us = rng.normal(size=(T, nu))
    collisions = [c for c in P.running[0].costs if isinstance(c, control.CollisionCost)]
    if collisions:  # the obstacle's barrier is active at the test point
        assert max(_Evaluator(c, S).residual(xs[0], us[0])[0] for c in collisions) > 0.0
    D = P.derivatives()
    cost = P._calc_diff(xs, us, D)
    assert cost == pytest.approx(P.cost(xs, us), rel=1e-12)
    for t in range(T + 1):
        knot = P.running[t] if t < T else P.terminal
        u = us[t] if t < T else None

        def knot_cost(z: np.ndarray, knot: Any = knot, x: np.ndarray = xs[t], u: Any = u) -> float:
            uz = None if u is None else u + z[ndx:]
            return float(knot.calc(S.integrate(x, z[:ndx]), uz)[1])

        m = ndx + (nu if t < T else 0)
        grad = _fd_columns(lambda i, h, f=knot_cost, m=m: np.array([f(_unit(m, i, h))]), m)[0]
        _close(D.lx[t], grad[:ndx], 1e-6, f"{P.name}: lx[{t}]")
        np.testing.assert_allclose(D.lxx[t], D.lxx[t].T, atol=1e-10)
        assert np.linalg.eigvalsh(D.lxx[t]).min() >= -1e-9 * max(1.0, np.abs(D.lxx[t]).max())
        if t < T:
            _close(D.lu[t], grad[ndx:], 1e-6, f"{P.name}: lu[{t}]")
            dyn = knot.dynamics
            xn, Fx, Fu = dyn.derivatives(xs[t], us[t])
            np.testing.assert_allclose(D.xnext[t], xn, atol=1e-12)
            np.testing.assert_allclose(D.Fx[t], Fx, atol=1e-12)
            np.testing.assert_allclose(D.Fu[t], Fu, atol=1e-12)
            assert np.linalg.eigvalsh(D.luu[t]).min() > 0.0
