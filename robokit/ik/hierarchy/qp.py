"""The strict hierarchy of §4.3.2 with inequalities: level by level with ProxSuite under bounds on q̇.

    level k:  min_x ½‖Aₖx − bₖ‖² (+ ½λ²‖x − xₖ₋₁*‖²)   s.t.  Aⱼ x = Aⱼ xₖ₋₁*  (j < k),   l ≤ x ≤ u,

then a last level min ½‖x‖² on what freedom remains (see :mod:`robokit.ik.hierarchy`); the bounds of
:func:`hierarchical_qp` are those of one step dt (:class:`robokit.ik.bounds.StepBounds`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from proxsuite import proxqp

from robokit._validate import bound_vector, configuration, integer, scalar
from robokit.errors import InvalidArgument
from robokit.ik.bounds import StepBounds
from robokit.ik.hierarchy.common import (
    RANK_TOLERANCE,
    HierarchyResult,
    check_term_list,
    checked_rank_tolerance,
    level_terms,
    lexicographic_result,
    nothing_to_solve,
    project_level,
)
from robokit.ik.tasks import Task

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["QP_TOLERANCE", "hierarchical_qp", "solve_hqp"]

#: Default absolute tolerance of ProxSuite in :func:`hierarchical_qp`.
QP_TOLERANCE = 1e-10
#: ProxSuite's infeasibility thresholds. Its default 1e-4 misfires here: "primal infeasible" on thin feasible
#: sets, "dual infeasible" on ill-conditioned AₖᵀAₖ; yet every level is feasible by construction (the previous
#: level's point satisfies it) and bounded below (a least-squares cost is ≥ 0).
_INFEASIBILITY = 1e-12

_STATUS_NAMES = {
    proxqp.PROXQP_SOLVED: "solved",
    proxqp.PROXQP_MAX_ITER_REACHED: "max_iter_reached",
    proxqp.PROXQP_PRIMAL_INFEASIBLE: "primal_infeasible",
    proxqp.PROXQP_DUAL_INFEASIBLE: "dual_infeasible",
    proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: "solved_closest_primal_feasible",
    proxqp.PROXQP_NOT_RUN: "not_run",
}


def _solve_level_qp(
    H: np.ndarray,
    g: np.ndarray,
    E: np.ndarray,
    c: np.ndarray,
    lower: np.ndarray | None,
    upper: np.ndarray | None,
    eps: float,
    max_iter: int,
) -> tuple[np.ndarray, np.ndarray, str]:
    """min ½xᵀHx + gᵀx s.t. Ex = c, lower ≤ x ≤ upper with ``proxqp.dense``: (x, box multipliers, status)."""
    n = H.shape[0]
    box = lower is not None
    qp = proxqp.dense.QP(n, E.shape[0], 0, box_constraints=box)
    qp.settings.eps_abs = eps
    qp.settings.eps_rel = 0.0
    qp.settings.eps_primal_inf = _INFEASIBILITY
    qp.settings.eps_dual_inf = _INFEASIBILITY
    qp.settings.check_duality_gap = True  # H is often singular: small KKT residuals alone leave ~1e-6 in cost
    qp.settings.eps_duality_gap_abs = eps
    qp.settings.eps_duality_gap_rel = 0.0
    qp.settings.max_iter = max_iter
    qp.settings.verbose = False
    has_eq = E.shape[0] > 0
    qp.init(
        H,
        g,
        E if has_eq else None,
        c if has_eq else None,
        None,
        None,
        None,
        *((lower, upper) if box else ()),
    )
    qp.solve()
    res = qp.results
    z = np.array(res.z) if box else np.zeros(n)
    return np.array(res.x), z, _STATUS_NAMES.get(res.info.status, str(res.info.status))


def _add_rows(
    R: np.ndarray, Z: np.ndarray, B: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Grow the orthonormal row-space basis R and shrink the null-space basis Z by the rows of B:
    (R, Z, s, Vt, r) with s, Vt the SVD of B Z and r its numerical rank."""
    if B.shape[0] == 0 or Z.shape[1] == 0:
        return R, Z, np.zeros(0), np.zeros((0, 0)), 0
    _, s, Vt, r = project_level(B, Z, tol)
    return np.vstack([R, (Z @ Vt[:r].T).T]), Z @ Vt[r:].T, s, Vt, r


def solve_hqp(
    levels: Sequence[tuple[Any, Any]],
    *,
    lower: Any = None,
    upper: Any = None,
    damping: float = 0.0,
    rank_tolerance: float = RANK_TOLERANCE,
    tolerance: float = QP_TOLERANCE,
    max_iter: int = 10_000,
) -> HierarchyResult:
    """Hierarchical QP on arrays: strict priority (§4.3.2) under the bounds ``lower ≤ x ≤ upper``.

    Level k minimises ½‖Aₖx − bₖ‖² (+ ½λ²‖x − xₖ₋₁*‖² with ``damping`` λ) subject to the optimal values
    Aⱼx = Aⱼxₖ₋₁* of the levels above and the bounds, with ``proxqp.dense`` (absolute tolerance
    ``tolerance``); a final level takes the least-norm x.

    The optimal set of a level is {feasible x : Aₖx = Aₖxₖ*, and xᵢ at its bound wherever the bound's
    multiplier zᵢ* ≠ 0} (complementary slackness holds for every optimal pair), so a bound with a non-zero
    multiplier (|zᵢ| > 100 · ``tolerance`` · max(1, ‖g‖∞)) is turned into the equality xᵢ = boundᵢ for the
    levels below and leaves the box. Without that, the feasible set of the lower levels is often a single
    vertex or a thin face, on which ProxSuite 0.8 reports "primal_infeasible" (about 15 % of random
    3-level problems with cut bounds; with it, none of 400). Each level's x is clipped into the box (ProxSuite
    meets it to ``tolerance``) so that the next level starts from an exactly feasible point.

    A level that ProxSuite does not solve stops the hierarchy: ``qdot`` is the last solved level's x (it
    satisfies the bounds and the levels above), ``success`` is False and ``reason`` names the level.

    Args:
        levels: the pairs (Aₖ ``(mₖ, n)``, bₖ ``(mₖ,)``), highest priority first.
        lower, upper: ``(n,)`` bounds (±inf allowed), or None for none; lower ≤ upper.

    Raises:
        InvalidArgument: bad levels or options, lower > upper. DimensionError: sizes. NonFiniteInput: NaN.
    """
    checked = check_term_list(levels, "levels")
    n = checked[0][0].shape[1]
    lam = scalar(damping, "damping", nonnegative=True)
    tol = checked_rank_tolerance(rank_tolerance)
    eps = scalar(tolerance, "tolerance", positive=True)
    iterations = integer(max_iter, "max_iter", minimum=1)
    lo, hi = _bounds(lower, upper, n)
    box_lo, box_hi = (None, None) if lo is None or hi is None else (lo.copy(), hi.copy())
    x = np.zeros(n) if lo is None or hi is None else np.clip(np.zeros(n), lo, hi)
    Z = np.eye(n)  # orthonormal basis of the directions the levels above leave free
    R = np.zeros((0, n))  # orthonormal basis of the equalities of the levels above (R Z = 0)
    ranks: list[int] = []
    statuses: list[str] = []
    condition = 1.0
    failure = ""
    for k, (A, b) in enumerate(checked):
        if failure:
            ranks.append(0)
            statuses.append("not_run")
            continue
        # a level of 0 = bₖ rows only (an inactive JointLimitTask) has nothing to choose: "solved" as it is
        skipped = nothing_to_solve(A, Z) or (None if A.any() else "solved")
        if skipped:
            ranks.append(0)
            statuses.append(skipped)
            continue
        H = A.T @ A
        g = -(A.T @ b)
        if lam > 0.0:
            H = H + lam * lam * np.eye(n)
            g = g - lam * lam * x
        xk, z, status = _solve_level_qp(H, g, R, R @ x, box_lo, box_hi, eps, iterations)
        statuses.append(status)
        if status != "solved":
            ranks.append(0)
            failure = f"level {k}: ProxSuite returned {status}"
            continue
        x = xk if lo is None or hi is None else np.clip(xk, lo, hi)  # exactly in the box
        R, Z, s, _, r = _add_rows(R, Z, A, tol)
        if r:
            condition = max(condition, float(s[0] / s[r - 1]))
        ranks.append(r)
        if box_lo is not None and box_hi is not None:
            frozen = np.flatnonzero(np.abs(z) > 100.0 * eps * max(1.0, float(np.abs(g).max())))
            if frozen.size:
                R, Z, *_ = _add_rows(R, Z, np.eye(n)[frozen], tol)
                box_lo[frozen], box_hi[frozen] = -np.inf, np.inf  # held by the equality now
    if not failure and Z.shape[1] > 0:  # least norm among what is left
        xk, _, status = _solve_level_qp(np.eye(n), np.zeros(n), R, R @ x, box_lo, box_hi, eps, iterations)
        if status == "solved":
            x = xk if lo is None or hi is None else np.clip(xk, lo, hi)
        else:
            failure = f"least-norm level: ProxSuite returned {status}"
    return lexicographic_result(x, checked, ranks, condition, statuses, failure, "hqp")


def _bounds(lower: Any, upper: Any, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    if lower is None and upper is None:
        return None, None
    out = [
        np.full(n, fill) if value is None else bound_vector(value, n, name)
        for name, value, fill in (("lower", lower, -np.inf), ("upper", upper, np.inf))
    ]
    lo, hi = out
    empty = np.flatnonzero((lo == np.inf) | (hi == -np.inf))
    if empty.size:
        raise InvalidArgument(
            f"lower = +inf or upper = −inf at indices {empty.tolist()}: no finite x satisfies the bounds"
        )
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        raise InvalidArgument(
            f"lower > upper at indices {bad.tolist()}: {lo[bad].tolist()} > {hi[bad].tolist()}"
        )
    return lo, hi


def hierarchical_qp(
    robot: Robot,
    q: Any,
    levels: Sequence[Task | Sequence[Task]],
    *,
    dt: float,
    velocity_limit: Any = None,
    position_limits: bool = True,
    damping: float = 0.0,
    rank_tolerance: float = RANK_TOLERANCE,
    tolerance: float = QP_TOLERANCE,
) -> HierarchyResult:
    """q̇ of the strict hierarchy ``levels`` at ``q`` under joint-position and velocity limits.

    The bounds are those of :func:`robokit.ik.bounds.velocity_bounds` (q ⊕ dt q̇ stays within the position limits; |q̇| ≤
    ``velocity_limit``); the levels are solved one after the other with ProxSuite (:func:`solve_hqp`).
    Without bounds (``position_limits=False``, ``velocity_limit=None``) the result equals :func:`strict`.

    Args:
        robot, q: the robot and its configuration ``(nq,)``.
        levels: highest priority first; each a Task or a list of Tasks.
        dt: the step the bounds are computed for [s].
        velocity_limit: None, a number, ``(nv,)`` or ``"model"`` [rad/s or m/s].
        position_limits: bound q̇ so that q ⊕ dt q̇ stays within the position limits.

    Raises:
        InvalidArgument: bad levels or options; the errors of q and of the tasks.
    """
    terms = level_terms(robot, q, levels)
    bounds = StepBounds(robot, velocity_limit, position_limits=position_limits)
    lo, hi = bounds(configuration(robot, q), scalar(dt, "dt", positive=True))
    bounded = bool(np.isfinite(lo).any() or np.isfinite(hi).any())
    return solve_hqp(
        terms,
        lower=lo if bounded else None,
        upper=hi if bounded else None,
        damping=damping,
        rank_tolerance=rank_tolerance,
        tolerance=tolerance,
    )
