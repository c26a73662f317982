"""Generic solvers that the chapters share: the box-constrained quadratic program.

    x* = argmin_x ½ xᵀHx + gᵀx   s.t.   lower ≤ x ≤ upper,        H symmetric positive definite (n × n).

It is the bounded least-squares step of inverse kinematics (§4.1: the Levenberg–Marquardt step inside the
joint limits, H = J_rᵀJ_r + λI, g = J_rᵀr) and of closed-loop tracking (§4.2: q̇ inside the position and
velocity limits). Two methods:

- ``"active_set"`` (exact, for small n): the working set W of coordinates held at a bound; with P = H⁻¹
  and the unconstrained minimiser x_u = −P g, the minimiser with W held is x = x_u − P_{:,W} μ where
  P_WW μ = x_u,W − b_W (KKT: Hx + g + E_W μ = 0), one |W|×|W| solve per pass instead of a new
  factorisation (:func:`active_set`, the entry point of hot loops that already hold P and x_u).
- ``"proxqp"``: ProxSuite's dense QP with box constraints [Bambade et al. 2022].

:func:`projected_newton` is a third method, warm-started and returning the free set: box-DDP's QP of each
knot (``robokit.control``, §8).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from proxsuite import proxqp
from scipy.linalg import LinAlgError, cho_factor, cho_solve
from scipy.linalg.lapack import dposv

from robokit import _validate
from robokit.errors import DimensionError, InvalidArgument

__all__ = ["BOX_QP_METHODS", "active_set", "box_qp", "projected_newton"]

#: Methods of :func:`box_qp`.
BOX_QP_METHODS = ("active_set", "proxqp")

#: ProxSuite wants finite bounds: ±inf becomes ±this.
_PROXQP_INFINITY = 1e20
#: Absolute accuracy asked of ProxSuite.
_PROXQP_EPS = 1e-10


def box_qp(H: Any, g: Any, lower: Any, upper: Any, *, method: str = "active_set") -> np.ndarray:
    """argmin_x ½xᵀHx + gᵀx  s.t.  lower ≤ x ≤ upper.

    Args:
        H: symmetric positive definite ``(n, n)``.
        g: ``(n,)``.
        lower, upper: ``(n,)`` bounds, ±inf allowed (no bound), lower ≤ upper.
        method: ``"active_set"`` (exact primal active set, small n) or ``"proxqp"`` (ProxSuite dense box QP;
            H positive semi-definite is then enough).

    Returns:
        x ``(n,)``, within [lower, upper] exactly (the solvers' rounding clipped away).

    Raises:
        DimensionError: sizes that do not match. NonFiniteInput: NaN or inf in H or g, NaN in a bound.
        InvalidArgument: an unknown method, H not symmetric, not positive definite (active set), or
            lower > upper somewhere.
    """
    if method not in BOX_QP_METHODS:
        raise InvalidArgument(
            f"method: expected one of {', '.join(map(repr, BOX_QP_METHODS))}, received {method!r}"
        )
    shape = np.shape(H)
    if len(shape) != 2 or shape[0] != shape[1]:
        raise DimensionError("H", (-1, -1), shape)  # square: n × n
    n = shape[0]
    H = _validate.matrix(H, (n, n), "H")
    g = _validate.vector(g, n, "g")
    lo = _validate.bound_vector(lower, n, "lower")
    hi = _validate.bound_vector(upper, n, "upper")
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        raise InvalidArgument(f"lower > upper at indices {bad.tolist()}: the box is empty")
    if not np.allclose(H, H.T, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(H).max(initial=0.0)))):
        raise InvalidArgument("H: expected a symmetric matrix")
    if n == 0:
        return np.zeros(0)
    if method == "proxqp":
        return _proxqp(H, g, lo, hi)
    try:
        return _active_set_of(H, g, lo, hi)
    except LinAlgError:
        raise InvalidArgument(
            "H: expected a positive definite matrix (its Cholesky factorisation failed)"
        ) from None


def _active_set_of(H: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The active set from H and g (LinAlgError when H is not positive definite)."""
    P = cho_solve(cho_factor(H), np.eye(H.shape[0]))
    return active_set(P, -np.dot(P, g), lo, hi)


def _proxqp(H: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The box QP by ProxSuite (one dense QP), clipped into the box; should ProxSuite not converge, the
    active set's answer (H positive definite) or ProxSuite's last iterate (H singular)."""
    l_box = np.maximum(lo, -_PROXQP_INFINITY)
    u_box = np.minimum(hi, _PROXQP_INFINITY)
    res = proxqp.dense.solve(
        H, g, l_box=l_box, u_box=u_box, eps_abs=_PROXQP_EPS, eps_rel=0.0, max_iter=10_000
    )
    x = np.array(res.x)
    if res.info.status not in (proxqp.PROXQP_SOLVED, proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE):
        try:
            return _active_set_of(H, g, lo, hi)
        except LinAlgError:
            pass
    return np.minimum(np.maximum(x, lo), hi)


# -- the active-set method ---------------------------------------------------------------------------------


def _held_minimiser(
    P: np.ndarray, xu: np.ndarray, side: list[int], ls: list[float], us: list[float]
) -> tuple[list[float], list[int], list[float]]:
    """Minimiser with the coordinates W of nonzero ``side`` held at their bound b, and the multipliers μ of
    x_W = b:  P_WW μ = xu_W − b,  x = xu − P_{:,W} μ.  Returns (x, W, μ) as lists."""
    W = [i for i, s in enumerate(side) if s]
    if not W:
        return xu.tolist(), W, []
    bound = [ls[i] if side[i] < 0 else us[i] for i in W]
    if len(W) == 1:
        w = W[0]
        mu = [(float(xu[w]) - bound[0]) / float(P[w, w])]
        z = xu - P[:, w] * mu[0]
    else:
        mu_arr = dposv(P[W][:, W], xu[W] - bound)[1]
        z = xu - np.dot(P[:, W], mu_arr)
        mu = mu_arr.tolist()
    zs = z.tolist()
    for i, b in zip(W, bound, strict=True):  # exactly at their bounds
        zs[i] = b
    return zs, W, mu


def _wrong_multiplier(side: list[int], W: list[int], mu: list[float]) -> int:
    """The held coordinate whose bound pulls the most (a lower bound needs μ ≤ 0, an upper one μ ≥ 0), or −1."""
    worst, release = 1e-12 * max([1.0, *map(abs, mu)]), -1
    for i, m in zip(W, mu, strict=True):
        if -side[i] * m > worst:
            worst, release = -side[i] * m, i
    return release


def active_set(P: np.ndarray, xu: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """:func:`box_qp` by the active set, from P = H⁻¹ and the unconstrained minimiser xu = −P g (unchecked:
    the entry point of loops that already hold them; ±inf bounds allowed).

    The working set W starts as the coordinates xu violates; while the held minimiser violates other bounds
    they all join W (block pivoting, usually one or two passes); otherwise the bound with the most
    wrong-signed multiplier leaves W; it stops at the KKT point (up to the rounding of P, i.e. the
    conditioning of H). Should block pivoting cycle, the primal method takes over from the clipped point: it
    walks towards the held minimiser until the first bound on the way (which joins W), so its iterates stay
    feasible and it terminates.
    """
    n = xu.shape[0]
    ls, us = lower.tolist(), upper.tolist()
    xs = xu.tolist()
    side = [-1 if xs[i] < ls[i] else (1 if xs[i] > us[i] else 0) for i in range(n)]
    zs = xs
    for _ in range(n + 2):  # block pivoting
        zs, W, mu = _held_minimiser(P, xu, side, ls, us)
        added = False
        for i in range(n):
            if not side[i]:
                if zs[i] < ls[i]:
                    side[i], added = -1, True
                elif zs[i] > us[i]:
                    side[i], added = 1, True
        if added:
            continue
        release = _wrong_multiplier(side, W, mu)
        if release < 0:
            return np.minimum(np.maximum(np.array(zs), lower), upper)
        side[release] = 0
    return _primal_active_set(P, xu, ls, us, zs, lower, upper)


def _primal_active_set(
    P: np.ndarray,
    xu: np.ndarray,
    ls: list[float],
    us: list[float],
    zs: list[float],
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """The primal active-set method from the clipped point zs (feasible iterates, finite termination)."""
    n = len(ls)
    xs = [min(max(v, lo_i), hi_i) for v, lo_i, hi_i in zip(zs, ls, us, strict=True)]
    side = [-1 if xs[i] <= ls[i] else (1 if xs[i] >= us[i] else 0) for i in range(n)]
    for _ in range(4 * n + 4):
        zs, W, mu = _held_minimiser(P, xu, side, ls, us)
        alpha, block = 1.0, -1
        for i in range(n):
            if side[i]:
                continue
            zi = zs[i]
            if zi < ls[i]:
                a = (ls[i] - xs[i]) / (zi - xs[i])
            elif zi > us[i]:
                a = (us[i] - xs[i]) / (zi - xs[i])
            else:
                continue
            if a < alpha:
                alpha, block = a, i
        if block >= 0:  # walk to the first bound on the way, which joins W
            xs = [xs[i] + alpha * (zs[i] - xs[i]) for i in range(n)]
            side[block] = -1 if zs[block] < ls[block] else 1
            xs[block] = ls[block] if side[block] < 0 else us[block]
            continue
        xs = zs
        release = _wrong_multiplier(side, W, mu)
        if release < 0:
            break
        side[release] = 0
    return np.minimum(np.maximum(np.array(xs), lower), upper)


#: The projected search's steps of :func:`projected_newton`.
_PROJECTED_STEPS = tuple(0.5**i for i in range(10))


def projected_newton(
    H: np.ndarray,
    g: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    x0: np.ndarray,
    *,
    max_iterations: int = 100,
    tolerance: float = 1e-5,
) -> tuple[np.ndarray, np.ndarray]:
    """min ½ xᵀHx + gᵀx over lower ≤ x ≤ upper (H positive definite), by projected Newton [Bertsekas 1982]
    as box-DDP uses it [Tassa, Mansard, Todorov 2014]: from x0 clipped to the box, each iteration splits the
    variables into clamped (at a bound the gradient pushes against) and free ones, takes the Newton step of
    the free ones with the clamped ones held, and a projected backtracking search (α = 1, ½, …, 2⁻⁹; a step is
    taken when the decrease is ≥ 0.1 × its first-order prediction); it stops when the free gradient is below
    ``tolerance`` (∞-norm). Crocoddyl's ``BoxQP`` follows the same rules, which the benchmark's comparison
    relies on. Returns (x, the free set of the last iteration as a bool mask).

    Unvalidated (the inner loop of ``robokit.control``'s box-DDP, one call per knot and iteration): H n × n
    positive definite, g, lower ≤ upper and x0 float64 ``(n,)``."""
    x = np.clip(x0, lower, upper)
    free = np.ones(len(x), dtype=bool)
    for _ in range(max_iterations):
        grad = g + H @ x
        free = ~(((x == lower) & (grad > 0.0)) | ((x == upper) & (grad < 0.0)))
        if not free.any():
            break
        gf = grad[free]
        dx = np.zeros_like(x)
        dx[free] = -np.linalg.solve(H[np.ix_(free, free)], gf)
        gstep = np.zeros_like(x)
        gstep[free] = gf
        value = 0.5 * x @ H @ x + g @ x
        for alpha in _PROJECTED_STEPS:
            xn = np.clip(x + alpha * dx, lower, upper)
            if value - (0.5 * xn @ H @ xn + g @ xn) > 0.1 * float(gstep @ (x - xn)):
                x = xn
                break
        if float(np.abs(gf).max()) <= tolerance:
            break
    return x, free
