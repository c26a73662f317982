"""The linear-quadratic regulator (§8): u = −K x for x⁺ = A x + B u and the cost Σ xᵀQx + uᵀRu.

- Finite horizon T: the Riccati recursion backwards from P_T (``terminal``, default Q),
      K_t = (R + BᵀP_{t+1}B)⁻¹ BᵀP_{t+1}A,   P_t = Q + AᵀP_{t+1}(A − B K_t),
  gives the time-varying gains K_0 … K_{T−1} (the same recursion as DDP's backward pass, which on a linear
  system with quadratic costs is exact in one iteration).
- Infinite horizon: P solves the discrete algebraic Riccati equation P = Q + AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA,
  here by the doubling algorithm [Anderson 1978] (quadratic convergence: P after 2ᵏ Riccati steps at the
  k-th iteration), and K = (R + BᵀPB)⁻¹BᵀPA [Anderson, Moore 1990]; the tests compare it with
  ``scipy.linalg.solve_discrete_are``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robokit._validate import integer, linear_quadratic, scalar, square_matrix, symmetric
from robokit.errors import InvalidArgument

__all__ = ["lqr", "riccati"]


def _gain(A: np.ndarray, B: np.ndarray, R: np.ndarray, P: np.ndarray) -> np.ndarray:
    BtP = B.T @ P
    return np.linalg.solve(R + BtP @ B, BtP @ A)


def _stabilising(A: np.ndarray, B: np.ndarray, R: np.ndarray, P: np.ndarray) -> bool:
    """The closed loop A − BK of P's gain is Schur-stable (every |eigenvalue| < 1)."""
    K = _gain(A, B, R, P)
    return bool(np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1.0)


def riccati(
    A: Any, B: Any, Q: Any, R: Any, *, tolerance: float = 1e-13, max_iterations: int = 200
) -> np.ndarray:
    """P ≥ 0, the stabilising solution of the discrete algebraic Riccati equation: the doubling algorithm, its
    closed loop checked Schur-stable, else (Q blind to an unstable mode) ``scipy.linalg.solve_discrete_are``.

    Raises:
        DimensionError, InvalidArgument: bad matrices (Q not symmetric positive semi-definite, R not positive
            definite); InvalidArgument: the iteration does not converge ((A, B) not stabilisable, or
            (A, Q) with an unobservable mode on the unit circle).
    """
    A_, B_, Q_, R_ = linear_quadratic(A, B, Q, R)
    tol = scalar(tolerance, "tolerance", positive=True)
    n = A_.shape[0]
    Ak, Gk, Hk = A_.copy(), B_ @ np.linalg.solve(R_, B_.T), Q_.copy()
    eye = np.eye(n)
    P: np.ndarray | None = None
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging doubling is detected, not reported
        for _ in range(integer(max_iterations, "max_iterations", minimum=1)):
            W = eye + Gk @ Hk
            try:
                WiA = np.linalg.solve(W, Ak)
                WiG = np.linalg.solve(W, Gk)
            except np.linalg.LinAlgError:
                break
            H_next = Hk + Ak.T @ Hk @ WiA
            Gk = Gk + Ak @ WiG @ Ak.T
            Ak = Ak @ WiA
            if not np.all(np.isfinite(H_next)):
                break
            change = float(np.abs(H_next - Hk).max())
            Hk = 0.5 * (H_next + H_next.T)
            if change <= tol * max(1.0, float(np.abs(Hk).max())):
                P = Hk
                break
    if P is not None and _stabilising(A_, B_, R_, P):
        return P
    # the doubling from P₀ = Q converges to the stabilising solution when (A, Q) is detectable; when Q does not
    # see an unstable mode it stops at another solution (P = 0 for A = 2, Q = 0): SciPy's generalised-eigenvalue
    # solver finds the stabilising one if it exists
    import scipy.linalg

    try:
        P = 0.5 * (S := scipy.linalg.solve_discrete_are(A_, B_, Q_, R_)) + 0.5 * S.T
    except (np.linalg.LinAlgError, ValueError):
        P = None
    if P is not None and np.all(np.isfinite(P)) and _stabilising(A_, B_, R_, P):
        return P
    raise InvalidArgument(
        "lqr: the Riccati equation has no stabilising solution: (A, B) is not stabilisable, or a mode of A on "
        "the unit circle is not seen by Q"
    )


def lqr(A: Any, B: Any, Q: Any, R: Any, *, horizon: int | None = None, terminal: Any = None) -> Any:
    """The LQR gain(s) K of u = −K x for x⁺ = A x + B u and the cost Σ_t (x_tᵀQx_t + u_tᵀRu_t) (+ x_TᵀP_T x_T).

    Args:
        A: (n, n). B: (n, m) (or (n,) for one input). Q: (n, n) symmetric ≥ 0. R: (m, m) symmetric > 0.
        horizon: None for the infinite horizon (one constant gain), or T ≥ 1 for the finite-horizon
            time-varying gains.
        terminal: P_T (n, n) symmetric ≥ 0 of the finite horizon (default Q).

    Returns:
        K (m, n) when ``horizon`` is None; else the list [K_0, …, K_{T−1}].

    Raises:
        DimensionError, InvalidArgument: bad matrices or horizon; InvalidArgument: no stabilising solution
        (infinite horizon).
    """
    if horizon is None:
        if terminal is not None:
            raise InvalidArgument("lqr: terminal= is the final cost of a finite horizon; give horizon= too")
        A_, B_, _, R_ = linear_quadratic(A, B, Q, R)
        return _gain(A_, B_, R_, riccati(A_, B_, Q, R_))
    T = integer(horizon, "horizon (T)", minimum=1)
    A_, B_, Q_, R_ = linear_quadratic(A, B, Q, R)
    P = (
        Q_.copy()
        if terminal is None
        else symmetric(square_matrix(terminal, A_.shape[0], "terminal"), "terminal", definite=False)
    )
    gains = []
    for _ in range(T):
        K = _gain(A_, B_, R_, P)
        P = Q_ + A_.T @ P @ (A_ - B_ @ K)
        P = 0.5 * (P + P.T)
        gains.append(K)
    return gains[::-1]
