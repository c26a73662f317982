"""Coulomb's friction cone of §5.5.1, its dual, their exact projections, and the linearised pyramid of §5.5.2.

A point contact's force λ = [λ_t1, λ_t2, λ_n] (the normal LAST, :class:`robokit._conventions.Contact`) obeys
Coulomb's law when it lies in the second-order cone

    K_μ = {λ : ‖λ_T‖ ≤ μ λ_n},          λ_T = (λ_t1, λ_t2),

whose dual cone is K_μ* = {σ : λᵀσ ≥ 0 ∀ λ ∈ K_μ} = {σ : μ‖σ_T‖ ≤ σ_n} = K_{1/μ}, and whose polar cone is
K_μ° = −K_μ*. μ = 0 makes K_0 the normal ray {λ_T = 0, λ_n ≥ 0} (frictionless) and K_0* the half-space
{σ_n ≥ 0}.

The Euclidean projection onto K_μ has three cases [Fukushima, Luo, Tseng 2002] (t = ‖x_T‖, n = x_n):

- t ≤ μ n (x ∈ K_μ): P(x) = x;
- μ t ≤ −n (x ∈ K_μ°): P(x) = 0;
- otherwise the nearest point of the boundary ray through x_T: P(x) = (μ t + n)/(1 + μ²) · [μ x_T/t, 1].

The projection onto the dual cone follows from Moreau's decomposition x = P_K(x) + P_{K°}(x) with
P_K(x) ⊥ P_{K°}(x) [Moreau 1962]: P_{K*}(x) = −P_{K°}(−x) = x + P_K(−x).

The relaxed problem of §5.5.2 solved as a QP replaces K_μ by the inscribed pyramid of k facets (:func:`pyramid`),
C λ ≤ 0, with its vertices on the cone (along t₁, t₂ and their opposites for k = 4).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from robokit import _validate
from robokit.errors import DimensionError, InvalidArgument

__all__ = [
    "cone_distance",
    "dual_cone_distance",
    "in_cone",
    "project3",
    "project_cone",
    "project_dual_cone",
    "pyramid",
]


def _mu(mu: Any, name: str = "mu") -> float:
    return _validate.scalar(mu, name, nonnegative=True)


def _forces(x: Any, name: str) -> np.ndarray:
    arr = _validate._as_float_array(x, name)
    if arr.ndim not in (1, 2) or arr.shape[-1] != 3:
        raise DimensionError(name, (-1, 3), arr.shape)
    _validate.check_finite(arr, name)
    return arr


def project3(t1: float, t2: float, n: float, mu: float) -> tuple[float, float, float]:
    """P_{K_μ}([t1, t2, n]) on plain floats (no checks): the three cases of the module docstring.

    The inner loops (:func:`robokit.contact.ncp.pgs`) call this one; a 3-vector through numpy costs more
    than the arithmetic.
    """
    t = math.hypot(t1, t2)
    if t <= mu * n:  # inside K_μ (μ = 0: on the normal ray, t = 0 ≤ 0)
        return t1, t2, n
    if mu * t <= -n:  # inside the polar cone K_μ° = −K_μ*: projects to the apex
        return 0.0, 0.0, 0.0
    alpha = (mu * t + n) / (1.0 + mu * mu)  # the normal component of the boundary point; > 0 here
    if t == 0.0:  # only reached for μ = 0 and n > 0 … which the first case took; kept for safety
        return 0.0, 0.0, max(n, 0.0)
    scale = alpha * mu / t
    return scale * t1, scale * t2, alpha


def _project_rows(x: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """P_{K_μ} row by row for x ``(k, 3)`` and μ ``(k,)`` (vectorised, no checks)."""
    tt = np.hypot(x[:, 0], x[:, 1])
    n = x[:, 2]
    out = np.empty_like(x)
    inside = tt <= mu * n
    polar = ~inside & (mu * tt <= -n)
    edge = ~(inside | polar)
    out[inside] = x[inside]
    out[polar] = 0.0
    if edge.any():
        m, t, xe = mu[edge], tt[edge], x[edge]
        alpha = (m * t + xe[:, 2]) / (1.0 + m * m)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(t > 0.0, alpha * m / np.where(t > 0.0, t, 1.0), 0.0)
        out[edge, 0] = scale * xe[:, 0]
        out[edge, 1] = scale * xe[:, 1]
        out[edge, 2] = alpha
    return out


def _broadcast_mu(mu: Any, rows: int) -> np.ndarray:
    if np.ndim(mu) == 0:
        return np.full(rows, _mu(mu))
    arr = _validate.vector(mu, rows, "mu")
    if (arr < 0.0).any():
        raise InvalidArgument(f"mu: expected non-negative friction coefficients, received {arr.tolist()}")
    return arr


def project_cone(x: Any, mu: Any) -> np.ndarray:
    """The Euclidean projection of ``x`` onto Coulomb's cone K_μ = {‖λ_T‖ ≤ μ λ_n} (§5.5.1).

    Args:
        x: one force ``(3,)`` = [t1, t2, n] (normal last), or ``(k, 3)`` forces, one per row.
        mu: μ ≥ 0 (μ = 0: the normal ray), one for all rows or ``(k,)``.

    Returns:
        argmin_{y ∈ K_μ} ‖y − x‖, the shape of ``x``.

    Raises:
        DimensionError: ``x`` not (3,) or (k, 3); ``mu`` of the wrong length. NonFiniteInput: NaN or inf.
        InvalidArgument: μ < 0 or not a number.
    """
    arr = _forces(x, "x")
    rows = arr.reshape(-1, 3)
    return _project_rows(rows, _broadcast_mu(mu, rows.shape[0])).reshape(arr.shape)


def project_dual_cone(x: Any, mu: Any) -> np.ndarray:
    """The Euclidean projection onto the dual cone K_μ* = {μ‖σ_T‖ ≤ σ_n} = K_{1/μ}: x + P_{K_μ}(−x) (Moreau).

    μ = 0 gives the half-space {σ_n ≥ 0}. Same arguments, shapes and errors as :func:`project_cone`.
    """
    arr = _forces(x, "x")
    rows = arr.reshape(-1, 3)
    return (rows + _project_rows(-rows, _broadcast_mu(mu, rows.shape[0]))).reshape(arr.shape)


def in_cone(x: Any, mu: Any, *, tolerance: float = 0.0) -> bool | np.ndarray:
    """‖x_T‖ ≤ μ x_n + tolerance (per row for ``(k, 3)``)."""
    arr = _forces(x, "x")
    rows = arr.reshape(-1, 3)
    tol = _validate.scalar(tolerance, "tolerance", nonnegative=True)
    inside = np.hypot(rows[:, 0], rows[:, 1]) <= _broadcast_mu(mu, rows.shape[0]) * rows[:, 2] + tol
    return bool(inside[0]) if arr.ndim == 1 else inside


def cone_distance(x: Any, mu: Any) -> float:
    """max over rows of ‖x − P_{K_μ}(x)‖: how far ``x`` is outside the cone (0 inside) [N]."""
    arr = _forces(x, "x").reshape(-1, 3)
    if arr.shape[0] == 0:
        return 0.0
    d = arr - _project_rows(arr, _broadcast_mu(mu, arr.shape[0]))
    return float(np.sqrt((d * d).sum(axis=1)).max())


def dual_cone_distance(x: Any, mu: Any) -> float:
    """max over rows of ‖x − P_{K_μ*}(x)‖ = ‖P_{K_μ}(−x)‖: how far ``x`` is outside the dual cone."""
    arr = _forces(x, "x").reshape(-1, 3)
    if arr.shape[0] == 0:
        return 0.0
    d = _project_rows(-arr, _broadcast_mu(mu, arr.shape[0]))
    return float(np.sqrt((d * d).sum(axis=1)).max())


def pyramid(mu: Any, facets: int = 4) -> np.ndarray:
    """The inscribed friction pyramid of ``facets`` faces: the matrix C ``(facets, 3)`` with C λ ≤ 0 (§5.5.2).

    Its vertices lie on the cone at the angles 2πj/k in the tangent plane (along ±t₁ and ±t₂ for k = 4, so
    a slip along a tangent axis meets the exact bound μ λ_n); facet j has the outward normal at angle
    θ_j = 2π(j + ½)/k and reads cos θ_j λ_t1 + sin θ_j λ_t2 − μ cos(π/k) λ_n ≤ 0. Inscribed: every λ it
    admits is in K_μ, and it tends to K_μ as k grows (the tangential bound shrinks by at most cos(π/k)).
    For μ > 0 the rows sum to −kμ cos(π/k) λ_n ≤ 0, so λ_n ≥ 0 is implied; for μ = 0 the k rows only force
    λ_T = 0, and the row [0, 0, −1] (λ_n ≥ 0) is appended: k + 1 rows.

    Raises:
        InvalidArgument: μ < 0, facets < 3 or not an integer.
    """
    m = _mu(mu)
    k = _validate.integer(facets, "facets", minimum=3)
    theta = 2.0 * np.pi * (np.arange(k) + 0.5) / k
    C = np.column_stack([np.cos(theta), np.sin(theta), np.full(k, -m * math.cos(math.pi / k))])
    return C if m > 0.0 else np.vstack([C, [0.0, 0.0, -1.0]])
