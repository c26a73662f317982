"""optimization.projected_newton (box-DDP's QP, §8) and control.quasi_static (the default guess)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

from robokit import control
from robokit.control import problems
from robokit.optimization import box_qp, projected_newton


@pytest.mark.parametrize("seed", range(8))
def test_projected_newton_meets_the_kkt_conditions_and_matches_scipy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 8))
    A = rng.standard_normal((n, n))
    H = A @ A.T + 0.1 * np.eye(n)
    g = 3.0 * rng.standard_normal(n)
    lower = -rng.uniform(0.1, 1.0, n)
    upper = rng.uniform(0.1, 1.0, n)
    lower[0] = -np.inf  # an unbounded side
    x, free = projected_newton(H, g, lower, upper, np.zeros(n), tolerance=1e-10)
    assert np.all(x >= lower) and np.all(x <= upper)
    grad = H @ x + g
    # KKT: zero gradient on the free variables, the gradient pushing outwards at an active bound
    assert np.abs(grad[free]).max(initial=0.0) < 1e-8
    assert np.all(grad[(x == lower) & ~free] > 0.0) and np.all(grad[(x == upper) & ~free] < 0.0)
    ref = minimize(
        lambda z: 0.5 * z @ H @ z + g @ z,
        np.clip(np.zeros(n), lower, upper),
        jac=lambda z: H @ z + g,
        bounds=list(zip(lower, upper, strict=True)),
        method="L-BFGS-B",
        options={"ftol": 1e-15, "gtol": 1e-12},
    )
    assert 0.5 * x @ H @ x + g @ x <= ref.fun + 1e-9
    np.testing.assert_allclose(x, box_qp(H, g, lower, upper), atol=1e-7)  # the exact active-set method


def test_projected_newton_without_active_bounds_is_the_newton_step() -> None:
    H = np.array([[2.0, 0.5], [0.5, 1.0]])
    g = np.array([0.1, -0.2])
    x, free = projected_newton(H, g, np.full(2, -10.0), np.full(2, 10.0), np.zeros(2))
    np.testing.assert_allclose(x, -np.linalg.solve(H, g), atol=1e-12)
    assert free.all()


def test_quasi_static_holds_the_robot_still() -> None:
    """u = S⁺ G(q̂₀): the Panda's rollout stays at x̂₀; Hector's four thrusts carry its weight."""
    P = problems.panda_reach(horizon=20)
    dyn = P.running[0].dynamics
    u = control.quasi_static(P)
    np.testing.assert_allclose(u, pin.computeGeneralizedGravity(dyn.model, dyn.data, P.x0[:7]), atol=1e-12)
    xs = P.rollout(np.tile(u, (P.horizon, 1)))
    assert np.abs(xs - P.x0).max() < 1e-9
    Q = problems.quadrotor_reach(horizon=5)
    thrust = control.quasi_static(Q)
    robot = Q.running[0].dynamics.robot
    weight = sum(i.mass for i in robot.model.inertias) * 9.81
    np.testing.assert_allclose(thrust, weight / 4.0, rtol=1e-9)
    assert control.quasi_static(Q, Q.x0).shape == (4,)
