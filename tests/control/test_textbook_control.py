"""The textbook iLQR and LQR (robokit.textbook.control) against the fast path and SciPy (issue 14 §2).

- the textbook iLQR and ``control.solve(solver="ilqr")`` take the same decisions: same iterations, costs equal to
  1e-8 relative, same trajectories, on a fixed-base arm, an under-actuated pendulum and a free-flyer;
- its options, warm starts, callbacks and errors behave as the fast path's;
- the textbook ``lqr`` (the plain Riccati iteration) against ``control.lqr`` (doubling) and
  ``scipy.linalg.solve_discrete_are``, and the iLQR's feedback gains on a linear-quadratic problem against both.
"""

from __future__ import annotations

import functools
import inspect
from typing import Any

import numpy as np
import pytest
import scipy.linalg

from robokit import control
from robokit.control import problems
from robokit.errors import DimensionError, InvalidArgument
from robokit.results import OCPResult
from robokit.textbook import control as textbook


@functools.cache
def _kinova(horizon: int) -> control.ShootingProblem:
    """The Kinova reach, built once per horizon (solving a problem does not change it)."""
    return problems.kinova_reach(horizon=horizon)


# --- the same iterates -----------------------------------------------------------------------------------------

PROBLEMS = [
    pytest.param(lambda: _kinova(20), id="kinova_reach"),
    pytest.param(lambda: problems.double_pendulum_swing_up(horizon=30), id="double_pendulum_swing_up"),
    pytest.param(lambda: problems.quadrotor_reach(horizon=15), id="quadrotor_reach(free-flyer)"),
]


@pytest.mark.parametrize("build", PROBLEMS)
def test_the_textbook_ilqr_takes_the_fast_ilqr_s_iterates(build: Any) -> None:
    P = build()
    fast = control.solve(P, solver="ilqr", max_iterations=60)
    slow = textbook.solve(P, solver="ilqr", max_iterations=60)
    assert isinstance(slow, OCPResult) and slow.solver == "ilqr"
    assert slow.iterations == fast.iterations
    assert slow.converged == fast.converged and slow.reason == fast.reason
    assert slow.cost == pytest.approx(fast.cost, rel=1e-8)
    assert slow.cost < slow.history["cost"][0]
    np.testing.assert_allclose(slow.us, fast.us, rtol=0, atol=1e-5 * max(1.0, float(np.abs(fast.us).max())))
    np.testing.assert_allclose(slow.history["step"], fast.history["step"])
    np.testing.assert_allclose(slow.history["regularization"], fast.history["regularization"])
    # the intermediate iterates agree to rounding amplified by the swing-up's instability (1e-3 on the double
    # pendulum's 14th iterate), the end to 1e-8
    np.testing.assert_allclose(slow.history["cost"], fast.history["cost"], rtol=1e-2)
    assert slow.xs.shape == (P.horizon + 1, P.nx) and slow.gains.shape == (P.horizon, P.nu, P.ndx)
    assert slow.feasibility == 0.0
    for a in (slow.xs, slow.us, slow.gains, *slow.history.values()):
        assert not a.flags.writeable
    # single shooting: the states are the rollout of the controls
    np.testing.assert_allclose(slow.xs, P.rollout(slow.us), atol=1e-9)
    assert P.cost(slow.xs, slow.us) == pytest.approx(slow.cost, rel=1e-12)


def test_both_layers_read_the_same_solver_options() -> None:
    P = _kinova(10)
    opts = control.SolverOptions(max_iterations=3, regularization=1e-6, line_search=(1.0, 0.5))
    a = textbook.solve(P, options=opts)
    c = control.solve(P, solver="ilqr", options=opts)
    assert a.iterations == c.iterations == 3
    assert a.reason == "max_iterations" and not a.converged
    assert a.cost == pytest.approx(c.cost, rel=1e-10)
    assert len(a.history["cost"]) == a.iterations + 1
    # the keywords override options
    assert textbook.solve(P, options=opts, max_iterations=1).iterations == 1


def test_a_warm_start_from_the_solution_stops_at_once_and_the_callback_sees_each_iteration() -> None:
    P = _kinova(10)
    calls: list[tuple[int, float]] = []
    first = textbook.solve(P, callback=lambda it, xs, us, cost: calls.append((it, cost)))
    assert first.converged
    assert [c[0] for c in calls] == list(range(1, first.iterations + 1))
    assert calls[-1][1] == pytest.approx(first.cost)
    again = textbook.solve(P, init=first)
    assert again.converged and again.iterations <= 1
    assert again.cost == pytest.approx(first.cost, rel=1e-9)
    # a pair (None, us): the rollout of us
    pair = textbook.solve(P, init=(None, first.us), max_iterations=0)
    assert pair.cost == pytest.approx(first.cost, rel=1e-12) and pair.iterations == 0


def test_the_default_guess_is_the_fast_path_s_quasi_static_one() -> None:
    P = problems.quadrotor_reach(horizon=5)
    guess = control.initial_guess(P)
    r = textbook.solve(P, max_iterations=0)
    np.testing.assert_allclose(r.us, guess[1], atol=1e-12)
    assert r.history["cost"][0] == pytest.approx(P.cost(*guess), rel=1e-12)


def test_a_diverging_guess_ends_unconverged_without_nan() -> None:
    d = control.LinearDynamics([[1e200]], [[1.0]])
    P = control.ShootingProblem(
        [1.0], control.Knot(d, [control.StateCost(d.state)]), [control.StateCost(d.state)], horizon=5
    )
    r = textbook.solve(P)
    assert not r.converged and r.iterations == 0 and "non-finite" in r.reason
    assert np.all(np.isfinite(r.xs)) and np.all(np.isfinite(r.us))
    assert len(r.history["cost"]) == 1


def test_the_textbook_refuses_other_solvers_and_bad_inputs() -> None:
    P = _kinova(3)
    for name in ("fddp", "ddp", "box_ddp", "newton"):
        with pytest.raises(InvalidArgument, match="iLQR only"):
            textbook.solve(P, solver=name)
    with pytest.raises(InvalidArgument, match="ShootingProblem"):
        textbook.solve("kinova_reach")
    for bad in ({"max_iterations": 3}, 3):  # the options are the fast path's SolverOptions, nothing else
        with pytest.raises(InvalidArgument, match="SolverOptions"):
            textbook.solve(P, options=bad)
    with pytest.raises(InvalidArgument):
        textbook.solve(P, tolerance=0.0)
    with pytest.raises(InvalidArgument):
        textbook.solve(P, max_iterations=-1)
    with pytest.raises(DimensionError):
        textbook.solve(P, init=(None, np.zeros((P.horizon + 1, P.nu))))
    with pytest.raises(DimensionError):
        textbook.solve(P, init=(np.zeros((P.horizon, P.nx)), np.zeros((P.horizon, P.nu))))
    with pytest.raises(InvalidArgument):
        textbook.solve(P, init=np.zeros(3))
    with pytest.raises(InvalidArgument):
        textbook.solve(P, callback=3)


def _parameters(fn: Any) -> list[tuple[str, Any, Any]]:
    return [(p.name, p.kind, p.default) for p in inspect.signature(fn).parameters.values()]


#: What only the fast path's solve takes: the choice of its compiled core or its Python loop.
FAST_ONLY = {"backend"}


def test_both_layers_are_called_the_same_way() -> None:
    """Same names, kinds and defaults (house rule 2), but the solver's default (the textbook has iLQR only)
    and the fast path's choice of backend (the textbook has one)."""
    assert _parameters(textbook.lqr) == _parameters(control.lqr)
    fast = [p for p in _parameters(control.solve) if p[0] not in FAST_ONLY]
    slow = _parameters(textbook.solve)
    assert [p[:2] for p in fast] == [p[:2] for p in slow]
    assert [p for p in fast if p[0] != "solver"] == [p for p in slow if p[0] != "solver"]
    assert dict((n, d) for n, _, d in slow)["solver"] == "ilqr"
    assert textbook.OCPResult is control.OCPResult


# --- LQR -------------------------------------------------------------------------------------------------------


def _random_system(rng: np.random.Generator, n: int, m: int) -> tuple[np.ndarray, ...]:
    A = rng.normal(size=(n, n)) * 0.6
    B = rng.normal(size=(n, m))
    L = rng.normal(size=(n, n))
    Q = L @ L.T + 0.1 * np.eye(n)
    M = rng.normal(size=(m, m))
    R = M @ M.T + 0.5 * np.eye(m)
    return A, B, Q, R


@pytest.mark.parametrize(("n", "m"), [(1, 1), (2, 1), (4, 2), (6, 3)])
def test_the_textbook_lqr_matches_the_fast_one_and_scipy(n: int, m: int, rng: Any) -> None:
    A, B, Q, R = _random_system(rng, n, m)
    P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K_scipy = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    K_text = textbook.lqr(A, B, Q, R)
    K_fast = control.lqr(A, B, Q, R)
    np.testing.assert_allclose(K_text, K_scipy, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(K_text, K_fast, rtol=1e-8, atol=1e-10)
    assert np.abs(np.linalg.eigvals(A - B @ K_text)).max() < 1.0
    gains_text = textbook.lqr(A, B, Q, R, horizon=15, terminal=2.0 * Q)
    gains_fast = control.lqr(A, B, Q, R, horizon=15, terminal=2.0 * Q)
    assert len(gains_text) == 15
    for Kt, Kf in zip(gains_text, gains_fast, strict=True):
        np.testing.assert_allclose(Kt, Kf, rtol=1e-10, atol=1e-12)


def test_the_textbook_lqr_refuses_what_the_fast_one_refuses() -> None:
    A, B, Q, R = np.array([[1.0, 0.1], [0.0, 1.0]]), np.array([[0.0], [0.1]]), np.eye(2), np.eye(1)
    bad: list[tuple[tuple[Any, ...], dict[str, Any], type[Exception]]] = [
        ((A, B, [[1.0, 2.0], [0.0, 1.0]], R), {}, InvalidArgument),  # Q not symmetric
        ((A, B, -np.eye(2), R), {}, InvalidArgument),  # Q not ≥ 0
        ((A, B, Q, [[0.0]]), {}, InvalidArgument),  # R not > 0
        ((A, B, Q, np.eye(2)), {}, DimensionError),  # R of the wrong size
        ((A, np.ones((3, 1)), Q, R), {}, DimensionError),  # B of the wrong height
        ((np.ones((2, 3)), B, Q, R), {}, DimensionError),  # A not square
        ((A, B, Q, R), {"horizon": 0}, InvalidArgument),
        ((A, B, Q, R), {"terminal": Q}, InvalidArgument),  # terminal without a horizon
        ((np.diag([2.0, 0.5]), [[0.0], [1.0]], Q, R), {}, InvalidArgument),  # unstabilisable
    ]
    for args, kwargs, error in bad:
        for impl in (textbook.lqr, control.lqr):
            with pytest.raises(error):
                impl(*args, **kwargs)


def test_the_textbook_lqr_finds_the_stabilising_gain_when_q_is_blind_to_an_unstable_mode() -> None:
    """Q = 0 on an unstable A: the iteration from P = Q stays at P = 0 (K = 0, A unstable); started again from
    P = Q + I it reaches SciPy's stabilising P = 3 (K = 1.5), as the fast path does."""
    assert scipy.linalg.solve_discrete_are([[2.0]], [[1.0]], [[0.0]], [[1.0]]) == pytest.approx(3.0)
    K = textbook.lqr([[2.0]], [[1.0]], [[0.0]], [[1.0]])
    assert float(K[0, 0]) == pytest.approx(1.5, rel=1e-10)
    np.testing.assert_allclose(K, control.lqr([[2.0]], [[1.0]], [[0.0]], [[1.0]]), rtol=1e-10)
    # a marginal mode that no control reaches and Q does not see: no stabilising gain at all
    for impl in (textbook.lqr, control.lqr):
        with pytest.raises(InvalidArgument):
            impl([[1.0]], [[0.0]], [[0.0]], [[1.0]])


def test_ilqr_on_a_linear_quadratic_problem_is_lqr_in_one_iteration(rng: Any) -> None:
    """x⁺ = Ax + Bu, ℓ = ½xᵀQx + ½uᵀRu, ℓ_T = ½xᵀQ_T x: one Newton step is exact, and the iLQR's feedback
    gains are −K_t of the finite-horizon LQR (same Riccati recursion)."""
    n, m, T = 4, 2, 12
    A, B, _, _ = _random_system(rng, n, m)
    q, r, qT = rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, m), rng.uniform(1.0, 3.0, n)
    d = control.LinearDynamics(A, B)
    knot = control.Knot(d, [control.StateCost(d.state, weights=q), control.ControlCost(m, weights=r)])
    P = control.ShootingProblem(rng.normal(size=n), knot, [control.StateCost(d.state, weights=qT)], horizon=T)
    result = textbook.solve(P, options=control.SolverOptions(regularization=0.0, min_regularization=0.0))
    assert result.converged and result.iterations == 1
    gains = textbook.lqr(A, B, np.diag(q), np.diag(r), horizon=T, terminal=np.diag(qT))
    for t in range(T):
        np.testing.assert_allclose(result.gains[t], -gains[t], rtol=1e-8, atol=1e-10)
    # the optimal controls are the LQR policy's along its own rollout
    for t in range(T):
        np.testing.assert_allclose(result.us[t], -gains[t] @ result.xs[t], atol=1e-8)
