"""The solvers of robokit.control (iLQR, DDP, FDDP, box-DDP; issue 14 §2) on linear and nonlinear problems.

- on a linear system with quadratic costs every solver is exact in one iteration: the finite-horizon LQR's
  cost ½ x₀ᵀP₀x₀, from a feasible guess and (FDDP, box-DDP) from an infeasible one;
- the scenes converge and lower the cost: the double-pendulum swing-up, the Kinova reach, the torque-limited
  pendulum with box-DDP (bounds held exactly), the UR5's path, the quadrotor;
- FDDP from Crocoddyl's guess on Crocoddyl's arm example gives Crocoddyl's 72 iterations and cost 8.125078;
- iLQR, DDP and FDDP reach the same optimum from the same feasible guess;
- a diverging problem or a spent budget ends with converged=False and a reason, never NaN;
- the result is frozen and read-only, and its history has one entry per iteration plus the guess.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np
import pytest

from robokit import control
from robokit.control import problems


@functools.cache
def _kinova(horizon: int) -> control.ShootingProblem:
    """The Kinova reach, built once per horizon (loading the arm is most of a small solve's time); solving a
    problem does not change it."""
    return problems.kinova_reach(horizon=horizon)


# --- a linear-quadratic problem: one Newton step is exact ------------------------------------------------------


def _lq_problem(
    rng: np.random.Generator, n: int = 4, m: int = 2, T: int = 10
) -> tuple[control.ShootingProblem, float]:
    """x⁺ = Ax + Bu, ℓ = ½xᵀQx + ½uᵀRu (Δt = 1), ℓ_T = ½xᵀQ_T x, and the optimal cost ½x₀ᵀP₀x₀ of the
    finite-horizon Riccati recursion."""
    A, B = 0.7 * rng.normal(size=(n, n)), rng.normal(size=(n, m))
    q, r, qT = rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, m), rng.uniform(1.0, 3.0, n)
    d = control.LinearDynamics(A, B)
    knot = control.Knot(d, [control.StateCost(d.state, weights=q), control.ControlCost(m, weights=r)])
    x0 = rng.normal(size=n)
    P = control.ShootingProblem(x0, knot, [control.StateCost(d.state, weights=qT)], horizon=T)
    Pt = np.diag(qT)
    for _ in range(T):
        K = np.linalg.solve(np.diag(r) + B.T @ Pt @ B, B.T @ Pt @ A)
        Pt = np.diag(q) + A.T @ Pt @ (A - B @ K)
    return P, 0.5 * float(x0 @ Pt @ x0)


@pytest.mark.parametrize("solver", control.SOLVERS)
@pytest.mark.parametrize("guess", ["default", "random controls", "infeasible states"])
def test_every_solver_is_exact_in_one_iteration_on_a_linear_quadratic_problem(
    solver: str, guess: str, rng: Any
) -> None:
    P, optimum = _lq_problem(rng)
    T, n, m = P.horizon, P.nx, P.nu
    init: Any = None
    if guess == "random controls":
        init = (None, rng.normal(size=(T, m)))
    elif guess == "infeasible states":  # states that no control reaches: single shooting drops them
        init = (rng.normal(size=(T + 1, n)), rng.normal(size=(T, m)))
    result = control.solve(P, solver=solver, init=init)
    assert result.converged and result.reason == "converged"
    assert result.iterations == 1
    assert result.cost == pytest.approx(optimum, rel=1e-9)
    assert result.feasibility == 0.0
    np.testing.assert_allclose(result.xs, P.rollout(result.us), atol=1e-10)
    np.testing.assert_array_equal(result.xs[0], P.x0)


# --- the scenes ------------------------------------------------------------------------------------------------


def _check_solved(P: control.ShootingProblem, result: control.OCPResult) -> None:
    assert result.converged, result.reason
    assert result.cost < result.history["cost"][0]
    assert np.all(np.isfinite(result.xs)) and np.all(np.isfinite(result.us))
    assert result.xs.shape == (P.horizon + 1, P.nx) and result.us.shape == (P.horizon, P.nu)
    assert result.feasibility == 0.0
    np.testing.assert_allclose(result.xs[0], P.x0, atol=1e-12)
    # a converged multiple-shooting solve has closed its gaps: the states are the rollout of the controls
    np.testing.assert_allclose(result.xs, P.rollout(result.us), atol=1e-8)
    assert P.cost(result.xs, result.us) == pytest.approx(result.cost, rel=1e-10)


@pytest.mark.parametrize(
    ("build", "solver"),
    [
        pytest.param(
            lambda: problems.double_pendulum_swing_up(horizon=50), "fddp", id="double_pendulum-fddp"
        ),
        pytest.param(
            lambda: problems.double_pendulum_swing_up(horizon=50), "ilqr", id="double_pendulum-ilqr"
        ),
        pytest.param(lambda: _kinova(30), "fddp", id="kinova_reach-fddp"),
        pytest.param(lambda: _kinova(30), "ilqr", id="kinova_reach-ilqr"),
        pytest.param(lambda: problems.ur5_path(horizon=30), "fddp", id="ur5_path-fddp"),
        pytest.param(lambda: problems.quadrotor_reach(horizon=30), "fddp", id="quadrotor_reach-fddp"),
    ],
)
def test_the_scenes_converge_and_lower_the_cost(build: Any, solver: str) -> None:
    P = build()
    _check_solved(P, control.solve(P, solver=solver))


def test_the_swing_up_reaches_the_upright_pendulum() -> None:
    P = problems.double_pendulum_swing_up(horizon=50)
    r = control.solve(P)
    q = r.xs[-1, :2]
    assert np.abs(np.sin(q)).max() < 0.05 and np.cos(q).min() > 0.99  # upright (q = 0 mod 2π)


def test_box_ddp_holds_the_torque_limits_exactly_where_fddp_exceeds_them() -> None:
    P = problems.pendulum_swing_up(horizon=40, dt=0.05)  # |u| ≤ 1 N m
    lo, hi = P.running[0].bounds
    free = control.solve(P, solver="fddp")
    _check_solved(P, free)
    assert np.abs(free.us).max() > 1.2  # the unconstrained swing-up needs more torque
    boxed = control.solve(P, solver="box_ddp")
    _check_solved(P, boxed)
    assert np.all(boxed.us >= lo) and np.all(boxed.us <= hi)  # exactly, not to a tolerance
    assert np.isclose(np.abs(boxed.us).max(), 1.0, rtol=0, atol=0)  # the bound is active
    assert boxed.cost >= free.cost  # the constrained optimum costs more
    q = boxed.xs[-1, 0]
    assert np.cos(q) > 0.99


def test_fddp_from_crocoddyl_s_guess_reproduces_crocoddyl_s_arm_example() -> None:
    """Crocoddyl 3.2.1's examples/arm_manipulation_fwddyn.py (its log: 72 iterations, cost 8.125078), with its
    default guess: xs = the state space's zero repeated, us = 0."""
    P = problems.kinova_reach()
    zero = P.state.zero()
    init = (np.tile(zero, (P.horizon + 1, 1)), np.zeros((P.horizon, P.nu)))
    r = control.solve(P, solver="fddp", init=init)
    assert r.converged
    assert r.iterations == 72
    assert r.cost == pytest.approx(8.125078, rel=1e-6)
    assert r.history["feasibility"][0] > 0.0 and r.feasibility == 0.0  # it started infeasible


def test_ilqr_ddp_and_fddp_reach_the_same_optimum_from_the_same_feasible_guess() -> None:
    """On the Kinova reach in 0.2 s (T = 10, 0.1 s, has two local optima: DDP stops at 7.390, iLQR at 7.316,
    each stationary for the other)."""
    P = _kinova(20)
    guess = control.initial_guess(P)
    results = {s: control.solve(P, solver=s, init=guess) for s in ("ilqr", "ddp", "fddp")}
    costs = {s: r.cost for s, r in results.items()}
    for r in results.values():
        _check_solved(P, r)
    assert costs["ddp"] == pytest.approx(costs["ilqr"], rel=1e-8)
    assert costs["fddp"] == pytest.approx(costs["ilqr"], rel=1e-8)
    # the same optimum, up to the last knots' controls that the cost barely sees (6e-4 N m of 27)
    scale = float(np.abs(results["ilqr"].us).max())
    np.testing.assert_allclose(results["ddp"].us, results["ilqr"].us, rtol=0, atol=1e-4 * scale)
    # FDDP from a feasible guess takes iLQR's steps
    assert results["fddp"].iterations == results["ilqr"].iterations


# --- failures end with a reason --------------------------------------------------------------------------------


def _diverging() -> control.ShootingProblem:
    """The double pendulum with Δt = 1 s: its Euler rollout leaves the floating-point range."""
    return problems.double_pendulum_swing_up(horizon=20, dt=1.0)


@pytest.mark.parametrize("solver", control.SOLVERS)
def test_a_diverging_guess_raises_no_overflow_warning(solver: str) -> None:
    """The guess's rollout overflows: numpy's RuntimeWarning (an error in this suite) is not the user's."""
    control.solve(_diverging(), solver=solver, max_iterations=5)


@pytest.mark.parametrize("solver", control.SOLVERS)
def test_a_diverging_problem_ends_unconverged_with_a_reason_and_no_nan(solver: str) -> None:
    r = control.solve(_diverging(), solver=solver, max_iterations=30)
    assert not r.converged and r.reason and r.reason != "converged"
    assert np.all(np.isfinite(r.xs)) and np.all(np.isfinite(r.us))
    assert len(r.history["cost"]) == r.iterations + 1


@pytest.mark.parametrize("solver", control.SOLVERS)
def test_a_spent_iteration_budget_ends_unconverged(solver: str) -> None:
    P = _kinova(10)
    r = control.solve(P, solver=solver, max_iterations=2)
    assert not r.converged and r.reason == "max_iterations" and r.iterations == 2
    assert np.all(np.isfinite(r.xs))
    assert r.cost <= r.history["cost"][0]
    zero = control.solve(P, solver=solver, max_iterations=0)
    assert zero.iterations == 0 and len(zero.history["cost"]) == 1
    np.testing.assert_allclose(zero.us, control.initial_guess(P)[1])


def test_a_spent_time_budget_ends_unconverged() -> None:
    P = _kinova(10)
    r = control.solve(P, options=control.SolverOptions(time_limit=1e-9))
    assert not r.converged and r.reason == "time_limit"
    assert len(r.history["cost"]) == r.iterations + 1


class _Concave(control.LinearDynamics):
    """A linear system whose DDP second-order term turns hugely concave after the first iteration: Q_uu + μI is
    not positive definite for any μ ≤ max_regularization."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.calls = 0

    def hessian_product(self, x: np.ndarray, u: np.ndarray, lam: np.ndarray) -> np.ndarray:
        self.calls += 1
        n = self.state.ndx + self.nu
        return -1e12 * np.eye(n) if self.calls > 5 else np.zeros((n, n))


def test_a_backward_pass_that_cannot_be_regularised_ends_with_the_history_of_its_iterations() -> None:
    d = _Concave([[1.0, 0.1], [0.0, 1.0]], [[0.0], [0.1]])
    knot = control.Knot(d, [control.StateCost(d.state), control.ControlCost(1)])
    P = control.ShootingProblem([1.0, 0.0], knot, [control.StateCost(d.state, weight=10.0)], horizon=5)
    r = control.solve(P, solver="ddp", tolerance=1e-30)
    assert not r.converged and "not positive definite" in r.reason and r.iterations == 1
    assert len(r.history["cost"]) == r.iterations + 1


# --- the result ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("solver", control.SOLVERS)
def test_the_result_is_frozen_read_only_and_its_history_has_one_entry_per_iteration(solver: str) -> None:
    P = _kinova(10)
    seen: list[int] = []
    r = control.solve(P, solver=solver, callback=lambda it, xs, us, cost: seen.append(it))
    assert r.solver == solver and r.converged and r.time_s > 0.0
    assert seen == list(range(1, r.iterations + 1))
    assert set(r.history) == {"cost", "step", "regularization", "feasibility", "stop"}
    for key, values in r.history.items():
        assert values.shape == (r.iterations + 1,), key
        assert not values.flags.writeable
    assert r.history["step"][0] == 0.0 and np.all(r.history["step"][1:] > 0.0)
    assert np.all(np.diff(r.history["cost"]) <= 1e-12 * r.history["cost"][0])  # feasible: a descent
    assert r.history["cost"][-1] == pytest.approx(r.cost)
    assert r.gains.shape == (P.horizon, P.nu, P.ndx)
    for array in (r.xs, r.us, r.gains):
        assert not array.flags.writeable
        with pytest.raises(ValueError):
            array[0] = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.cost = 0.0  # type: ignore[misc]
    # a warm start from the solution is already converged
    again = control.solve(P, solver=solver, init=r)
    assert again.converged and again.iterations <= 1
    assert again.cost == pytest.approx(r.cost, rel=1e-9)
