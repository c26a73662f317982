"""robokit.optimization.box_qp: the exact box-constrained QP against brute-force enumeration of the active sets
and against ProxSuite, infinite bounds, the hot-loop entry point, and the typed errors of bad inputs."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest

from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput
from robokit.optimization import BOX_QP_METHODS, active_set, box_qp


def brute_force(H: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Minimiser of ½xᵀHx + gᵀx on the box by trying every active set (3ⁿ of them)."""
    n = g.size
    best, best_x = np.inf, np.zeros(n)
    for sides in itertools.product((-1, 0, 1), repeat=n):
        s = np.array(sides)
        if np.any((s < 0) & ~np.isfinite(lo)) or np.any((s > 0) & ~np.isfinite(hi)):
            continue
        fixed, free = s != 0, s == 0
        x = np.where(s < 0, lo, np.where(s > 0, hi, 0.0))
        if free.any():
            x[free] = np.linalg.solve(H[np.ix_(free, free)], -(g[free] + H[np.ix_(free, fixed)] @ x[fixed]))
        if np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12):
            value = 0.5 * x @ H @ x + g @ x
            if value < best:
                best, best_x = value, x
    return best_x


def random_problem(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    n, m = int(rng.integers(1, 6)), int(rng.integers(1, 7))
    J = rng.normal(size=(m, n))
    H = J.T @ J + 10 ** rng.uniform(-2, 0) * np.eye(n)
    g = rng.normal(size=n)
    lo = -rng.uniform(0.0, 1.0, n) * (rng.random(n) > 0.2)  # some bounds at 0: a coordinate at its limit
    hi = rng.uniform(0.0, 1.0, n)
    lo[rng.random(n) < 0.15] = -np.inf
    hi[rng.random(n) < 0.15] = np.inf
    return H, g, lo, hi


def test_active_set_is_exact_on_random_problems() -> None:
    rng = np.random.default_rng(60)
    for _ in range(300):
        H, g, lo, hi = random_problem(rng)
        x = box_qp(H, g, lo, hi)
        assert np.all(x >= lo) and np.all(x <= hi)
        np.testing.assert_allclose(x, brute_force(H, g, lo, hi), atol=1e-8)


def test_proxqp_agrees_with_the_active_set() -> None:
    rng = np.random.default_rng(61)
    for _ in range(100):
        H, g, lo, hi = random_problem(rng)
        a, b = box_qp(H, g, lo, hi), box_qp(H, g, lo, hi, method="proxqp")
        assert np.all(b >= lo) and np.all(b <= hi)
        np.testing.assert_allclose(a, b, atol=1e-6)


def test_hot_loop_entry_takes_the_inverse_and_the_unconstrained_minimiser() -> None:
    rng = np.random.default_rng(62)
    for _ in range(50):
        H, g, lo, hi = random_problem(rng)
        P = np.linalg.inv(H)
        np.testing.assert_allclose(active_set(P, -P @ g, lo, hi), box_qp(H, g, lo, hi), atol=1e-12)


@pytest.mark.parametrize("method", BOX_QP_METHODS)
def test_an_unbounded_box_gives_the_unconstrained_minimiser_and_n_zero_works(method: str) -> None:
    H = np.array([[2.0, 0.5], [0.5, 1.0]])
    g = np.array([-3.0, 1.0])
    x = box_qp(H, g, np.full(2, -np.inf), np.full(2, np.inf), method=method)
    np.testing.assert_allclose(x, -np.linalg.solve(H, g), atol=1e-8)
    np.testing.assert_allclose(box_qp(H, g, [-1, -1], [1, 1], method=method), [1.0, -1.0], atol=1e-9)
    assert box_qp(np.zeros((0, 0)), np.zeros(0), np.zeros(0), np.zeros(0), method=method).shape == (0,)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"H": np.eye(3)}, DimensionError),
        ({"H": np.ones(2)}, DimensionError),
        ({"g": np.zeros(3)}, DimensionError),
        ({"lower": np.zeros(3)}, DimensionError),
        ({"H": np.array([[1.0, np.nan], [np.nan, 1.0]])}, NonFiniteInput),
        ({"g": np.array([np.inf, 0.0])}, NonFiniteInput),
        ({"upper": np.array([np.nan, 1.0])}, NonFiniteInput),
        ({"lower": np.array([2.0, -1.0])}, InvalidArgument),  # lower > upper
        ({"H": np.array([[1.0, 0.5], [0.0, 1.0]])}, InvalidArgument),  # not symmetric
        ({"H": np.array([[1.0, 0.0], [0.0, -1.0]])}, InvalidArgument),  # not positive definite
        ({"method": "daqp"}, InvalidArgument),
        ({"g": ["a", "b"]}, ValueError),  # robokit's InvalidInput
    ],
)
def test_bad_inputs(kwargs: dict[str, Any], error: type[Exception]) -> None:
    args: dict[str, Any] = {"H": np.eye(2), "g": np.ones(2), "lower": -np.ones(2), "upper": np.ones(2)}
    args.update(kwargs)
    with pytest.raises(error):
        box_qp(**args)
