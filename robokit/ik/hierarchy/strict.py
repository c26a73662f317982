"""The strict approach of §4.3.2 for any number of levels, by null-space projection (eq. 4.3.2′)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from robokit._validate import scalar
from robokit.ik.hierarchy import common
from robokit.ik.tasks import Task

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["solve_strict", "strict"]


def solve_strict(
    levels: Sequence[tuple[Any, Any]],
    *,
    damping: float = 0.0,
    rank_tolerance: float = common.RANK_TOLERANCE,
) -> common.HierarchyResult:
    """Strict priority (§4.3.2) by null-space projection, any number of levels, on arrays.

    Level k is one pair (Aₖ ``(mₖ, n)``, bₖ ``(mₖ,)``), level 0 first (highest priority). Implements the
    recursion (4.3.2′) of the module docstring with an orthonormal null-space basis: exact and rank-aware
    for ``damping = 0``, damped least squares inside each level for ``damping`` = λ > 0.

    Raises:
        InvalidArgument: bad levels, damping < 0, rank_tolerance ∉ (0, 1). DimensionError: sizes.
    """
    checked = common.check_term_list(levels, "levels")
    lam = scalar(damping, "damping", nonnegative=True)
    tol = common.checked_rank_tolerance(rank_tolerance)
    n = checked[0][0].shape[1]
    x = np.zeros(n)
    Z = np.eye(n)
    ranks: list[int] = []
    statuses: list[str] = []
    condition = 1.0
    for A, b in checked:
        skipped = common.nothing_to_solve(A, Z)
        if skipped:
            ranks.append(0)
            statuses.append(skipped)
            continue
        U, s, Vt, r = common.project_level(A, Z, tol)
        rhs = b - A @ x
        if lam == 0.0:
            y = Vt[:r].T @ ((U[:, :r].T @ rhs) / s[:r])
        else:
            k = s.size
            y = Vt[:k].T @ ((s / (s * s + lam * lam)) * (U[:, :k].T @ rhs))
        x = x + Z @ y
        if r:
            condition = max(condition, float(s[0] / s[r - 1]))
        Z = Z @ Vt[r:].T
        ranks.append(r)
        statuses.append("solved")
    return common.lexicographic_result(x, checked, ranks, condition, statuses, "", "strict")


def strict(
    robot: Robot,
    q: Any,
    levels: Sequence[Task | Sequence[Task]],
    *,
    damping: float = 0.0,
    rank_tolerance: float = common.RANK_TOLERANCE,
) -> common.HierarchyResult:
    """q̇ of the strict hierarchy ``levels[0] ≫ levels[1] ≫ …`` at ``q`` (§4.3.2, null-space projection).

    Each level is a Task or a list of Tasks (stacked into one Aₖ q̇ = bₖ). Level 0 is met as well as it can
    be (exactly when feasible); each lower level is optimal among the minimisers of the levels above, and
    q̇ has least norm among the remaining solutions. See :func:`solve_strict` for the options.

    Raises:
        InvalidArgument: bad levels or options; the errors of q and of the tasks.
    """
    return solve_strict(common.level_terms(robot, q, levels), damping=damping, rank_tolerance=rank_tolerance)
