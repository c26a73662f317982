"""control.lqr and control.riccati (§8): the infinite-horizon gain against scipy.linalg.solve_discrete_are, the
finite-horizon recursion and its limit, and the typed errors of bad inputs (issue 14 §2)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import scipy.linalg

from robokit import control
from robokit.errors import DimensionError, InvalidArgument, InvalidInput, NonFiniteInput


def _stabilisable(rng: np.random.Generator, n: int, m: int, spread: float) -> tuple[np.ndarray, ...]:
    """A random (A, B) (controllable almost surely; A has unstable modes when spread > ~1/√n), Q ≥ 0 of
    rank ≥ 1 with (A, Q) observable almost surely, R > 0."""
    A = spread * rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    L = rng.normal(size=(n, max(1, n - 1)))
    Q = L @ L.T
    M = rng.normal(size=(m, m))
    R = M @ M.T + 0.1 * np.eye(m)
    return A, B, Q, R


def _scipy_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    return P, np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


@pytest.mark.parametrize("seed", range(8))
def test_the_infinite_horizon_gain_is_scipy_s(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 7)), int(rng.integers(1, 4))
    A, B, Q, R = _stabilisable(rng, n, m, spread=float(rng.uniform(0.3, 1.2)))
    P_ref, K_ref = _scipy_gain(A, B, Q, R)
    P = control.riccati(A, B, Q, R)
    K = control.lqr(A, B, Q, R)
    assert K.shape == (m, n)
    np.testing.assert_allclose(P, P_ref, rtol=1e-8, atol=1e-9 * max(1.0, np.abs(P_ref).max()))
    np.testing.assert_allclose(K, K_ref, rtol=1e-7, atol=1e-9 * max(1.0, np.abs(K_ref).max()))
    np.testing.assert_allclose(P, P.T, atol=1e-12 * max(1.0, np.abs(P).max()))
    assert np.abs(np.linalg.eigvals(A - B @ K)).max() < 1.0  # stabilising
    # P solves the DARE
    residual = Q + A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A) - P
    assert np.abs(residual).max() <= 1e-8 * max(1.0, np.abs(P).max())


def test_the_double_integrator_gain_is_scipy_s() -> None:
    """A marginally stable (Jordan block at 1) system: the classic LQR example."""
    dt = 0.1
    A = np.array([[1.0, dt], [0.0, 1.0]])
    B = np.array([0.5 * dt * dt, dt])  # (n,): one input
    Q, R = np.diag([1.0, 0.1]), 0.01  # a scalar R for m = 1
    _, K_ref = _scipy_gain(A, B.reshape(2, 1), Q, np.array([[R]]))
    np.testing.assert_allclose(control.lqr(A, B, Q, R), K_ref, rtol=1e-9)


def test_finite_horizon_gains_follow_the_riccati_recursion_and_tend_to_the_infinite_one(rng: Any) -> None:
    A, B, Q, R = _stabilisable(rng, 4, 2, spread=0.9)
    PT = 3.0 * np.eye(4)
    gains = control.lqr(A, B, Q, R, horizon=5, terminal=PT)
    assert isinstance(gains, list) and len(gains) == 5
    # the recursion by hand, from the end
    P = PT
    for t in range(4, -1, -1):
        K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        np.testing.assert_allclose(gains[t], K, rtol=1e-12, atol=1e-12)
        P = Q + A.T @ P @ (A - B @ K)
    # a long horizon: the first gains are the infinite-horizon gain, the last ones feel the terminal cost
    long = control.lqr(A, B, Q, R, horizon=300)
    K_inf = control.lqr(A, B, Q, R)
    np.testing.assert_allclose(long[0], K_inf, rtol=1e-8, atol=1e-10)
    assert np.abs(long[-1] - K_inf).max() > 1e-3
    # the default terminal cost is Q
    one = control.lqr(A, B, Q, R, horizon=1)
    np.testing.assert_allclose(one[0], np.linalg.solve(R + B.T @ Q @ B, B.T @ Q @ A), rtol=1e-12)


def test_the_closed_loop_of_the_gain_minimises_the_infinite_horizon_cost(rng: Any) -> None:
    """J(x₀) = x₀ᵀPx₀ is the cost of u = −Kx, and any other stabilising gain costs more."""
    A, B, Q, R = _stabilisable(rng, 3, 1, spread=0.8)
    K, P = control.lqr(A, B, Q, R), control.riccati(A, B, Q, R)
    x0 = rng.normal(size=3)

    def cost(gain: np.ndarray) -> float:
        x, total = x0.copy(), 0.0
        for _ in range(3000):
            u = -gain @ x
            total += float(x @ Q @ x + u @ R @ u)
            x = A @ x + B @ u
        return total

    assert cost(K) == pytest.approx(float(x0 @ P @ x0), rel=1e-9)
    other = K + 0.05 * rng.normal(size=K.shape)
    if np.abs(np.linalg.eigvals(A - B @ other)).max() < 1.0:
        assert cost(other) > cost(K)


# --- bad inputs ------------------------------------------------------------------------------------------------

A2 = np.array([[1.0, 0.1], [0.0, 1.0]])
B2 = np.array([[0.0], [0.1]])


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        ((A2, B2, [[1.0, 0.5], [0.0, 1.0]], [[1.0]]), {}, InvalidArgument, "symmetric"),
        ((A2, B2, -np.eye(2), [[1.0]]), {}, InvalidArgument, "semi-definite"),
        ((A2, B2, np.eye(2), [[0.0]]), {}, InvalidArgument, "positive definite"),
        ((A2, B2, np.eye(2), [[-1.0]]), {}, InvalidArgument, "positive definite"),
        ((A2, np.eye(2), np.eye(2), [[1.0]]), {}, DimensionError, "R"),
        ((A2, B2, np.eye(3), [[1.0]]), {}, DimensionError, "Q"),
        ((A2, np.ones((3, 1)), np.eye(2), [[1.0]]), {}, DimensionError, "B"),
        ((np.ones((2, 3)), B2, np.eye(2), [[1.0]]), {}, DimensionError, "A"),
        ((np.ones(2), B2, np.eye(2), [[1.0]]), {}, DimensionError, "A"),
        (([[1.0, np.nan], [0.0, 1.0]], B2, np.eye(2), [[1.0]]), {}, NonFiniteInput, "A"),
        ((A2, [["a"], ["b"]], np.eye(2), [[1.0]]), {}, InvalidArgument, "B"),
        ((A2, B2, np.eye(2), [[1.0]]), {"horizon": 0}, InvalidArgument, "horizon"),
        ((A2, B2, np.eye(2), [[1.0]]), {"horizon": 2.0}, InvalidArgument, "horizon"),
        ((A2, B2, np.eye(2), [[1.0]]), {"terminal": np.eye(2)}, InvalidArgument, "terminal"),
        ((A2, B2, np.eye(2), [[1.0]]), {"horizon": 3, "terminal": np.eye(3)}, DimensionError, "terminal"),
        ((A2, B2, np.eye(2), [[1.0]]), {"horizon": 3, "terminal": -np.eye(2)}, InvalidArgument, "terminal"),
    ],
    ids=[
        "Q not symmetric",
        "Q not PSD",
        "R singular",
        "R negative",
        "R wrong size",
        "Q wrong size",
        "B wrong height",
        "A not square",
        "A a vector",
        "A with NaN",
        "B strings",
        "horizon 0",
        "horizon a float",
        "terminal without horizon",
        "terminal wrong size",
        "terminal not PSD",
    ],
)
def test_bad_inputs_raise_typed_errors(args: Any, kwargs: Any, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match) as info:
        control.lqr(*args, **kwargs)
    assert isinstance(info.value, InvalidInput)


def test_an_unstabilisable_system_raises_invalid_argument() -> None:
    """diag(2, 0.5) with B = e₂: the unstable mode 2 is reached by no control and Q sees it (and no numpy
    overflow warning on the way: an error in this suite)."""
    with pytest.raises(InvalidArgument, match="stabilis"):
        control.lqr(np.diag([2.0, 0.5]), [[0.0], [1.0]], np.eye(2), [[1.0]])
    with pytest.raises(InvalidArgument, match="stabilis"):
        control.riccati(np.diag([2.0, 0.5]), [[0.0], [1.0]], np.eye(2), [[1.0]])


def test_a_marginal_mode_that_nothing_reaches_or_sees_has_no_stabilising_gain() -> None:
    """A = 1, B = 0, Q = 0: P = 0 solves the DARE but leaves the closed loop at 1 (SciPy: no finite solution)."""
    with pytest.raises(InvalidArgument):
        control.lqr([[1.0]], [[0.0]], [[0.0]], [[1.0]])


def test_the_gain_is_stabilising_when_q_does_not_see_an_unstable_mode() -> None:
    """A = 2, B = 1, Q = 0, R = 1: P = 0 solves the DARE but is not stabilising; SciPy's P = 3, K = 1.5 is."""
    K = control.lqr([[2.0]], [[1.0]], [[0.0]], [[1.0]])
    assert abs(2.0 - float(K[0, 0])) < 1.0
    assert float(K[0, 0]) == pytest.approx(1.5)
    # and on a larger system: one unstable mode unseen by Q, with an observed stable part
    A = np.diag([1.5, 0.5, 0.2])
    B = np.array([[1.0], [1.0], [0.0]])
    Q = np.diag([0.0, 1.0, 1.0])
    _, K_ref = _scipy_gain(A, B, Q, np.eye(1))
    K = control.lqr(A, B, Q, np.eye(1))
    np.testing.assert_allclose(K, K_ref, rtol=1e-8, atol=1e-10)
    assert np.abs(np.linalg.eigvals(A - B @ K)).max() < 1.0
