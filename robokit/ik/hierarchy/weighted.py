"""The relaxed approach of §4.3.1: min_x Σᵢ αᵢ ‖Aᵢx − bᵢ‖² + ε‖x‖² (weights favour, they do not prioritise)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from robokit._validate import all_finite, choice, scalar, vector
from robokit.errors import InvalidArgument
from robokit.ik.configuration import Configuration
from robokit.ik.hierarchy.common import HierarchyResult, check_tasks, check_term_list, residuals
from robokit.ik.tasks import Task

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["solve_weighted", "weighted"]


def solve_weighted(
    terms: Sequence[tuple[Any, Any]],
    weights: Any,
    *,
    regularization: float = 1e-9,
    method: Literal["lstsq", "normal"] = "lstsq",
) -> HierarchyResult:
    """min_x Σᵢ αᵢ ‖Aᵢx − bᵢ‖² + ε‖x‖² (§4.3.1) on arrays.

    Args:
        terms: the pairs (Aᵢ ``(mᵢ, n)``, bᵢ ``(mᵢ,)``).
        weights: αᵢ > 0, one per pair.
        regularization: ε ≥ 0.
        method: ``"lstsq"`` solves the stacked system [√αᵢAᵢ; √εI] x = [√αᵢbᵢ; 0] by SVD (backward stable);
            ``"normal"`` solves H x = Σ αᵢAᵢᵀbᵢ, H = Σ αᵢAᵢᵀAᵢ + εI, by Cholesky, as a QP solver would (it
            loses about log₁₀ cond(H) digits: the conditioning argument of §4.3.1, measurable).

    Raises:
        InvalidArgument: bad terms, a weight ≤ 0, ε < 0, unknown method. DimensionError: sizes.
    """
    checked = check_term_list(terms, "terms")
    alpha = vector(weights, len(checked), "weights")
    if not np.all(alpha > 0):
        raise InvalidArgument(f"weights: expected positive numbers, received {alpha.tolist()}")
    eps = scalar(regularization, "regularization", nonnegative=True)
    choice(method, ("lstsq", "normal"), "method")
    n = checked[0][0].shape[1]
    H = eps * np.eye(n)
    g = np.zeros(n)
    with np.errstate(over="ignore", invalid="ignore"):  # weights near 1e308: H overflows, said below
        for a, (A, b) in zip(alpha, checked, strict=True):
            H += a * (A.T @ A)
            g += a * (A.T @ b)
    finite = all_finite(H) and all_finite(g)
    ranks = tuple(int(np.linalg.matrix_rank(A)) if A.size else 0 for A, _ in checked)
    condition = float(np.linalg.cond(H)) if finite else np.inf
    ok, reason = True, ""
    if method == "lstsq":
        rows = [np.sqrt(a) * A for a, (A, _) in zip(alpha, checked, strict=True)]
        rhs = [np.sqrt(a) * b for a, (_, b) in zip(alpha, checked, strict=True)]
        if eps > 0:
            rows.append(np.sqrt(eps) * np.eye(n))
            rhs.append(np.zeros(n))
        x = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    elif not finite:
        x, ok, reason = np.zeros(n), False, "H = Σ αᵢAᵢᵀAᵢ + εI overflows: scale the weights down"
    else:
        try:
            L = np.linalg.cholesky(H)
            x = np.linalg.solve(L.T, np.linalg.solve(L, g))
        except np.linalg.LinAlgError:
            x, ok, reason = np.zeros(n), False, "H = Σ αᵢAᵢᵀAᵢ + εI is not positive definite: raise ε"
    if ok and not all_finite(x):
        x, ok, reason = np.zeros(n), False, "non-finite solution"
    status = "solved" if ok else "failed"
    return HierarchyResult(
        x, residuals(checked, x), ranks, condition, (status,) * len(checked), ok, reason, "weighted"
    )


def weighted(
    robot: Robot,
    q: Any,
    tasks: Sequence[Task],
    weights: Any,
    *,
    regularization: float = 1e-9,
    method: Literal["lstsq", "normal"] = "lstsq",
) -> HierarchyResult:
    """q̇ = argmin Σᵢ αᵢ ‖Aᵢ(q) q̇ − bᵢ(q)‖² + ε‖q̇‖² over the ``tasks`` at ``q`` (§4.3.1).

    ``residuals`` are per task. See :func:`solve_weighted` for ``regularization`` and ``method``.

    Raises:
        InvalidArgument: not tasks, weights ≤ 0. DimensionError: one weight per task. Errors of q / tasks.
    """
    checked = check_tasks(tasks, "tasks")
    alpha = vector(weights, len(checked), "weights")
    configuration = Configuration(robot, q)
    return solve_weighted(
        [t.compute_terms(configuration) for t in checked], alpha, regularization=regularization, method=method
    )
