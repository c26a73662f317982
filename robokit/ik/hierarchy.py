"""Exploiting redundancy (§4.3): several tasks Aᵢ q̇ = bᵢ solved together, relaxed or strictly prioritised.

Three ways to combine the tasks of :mod:`robokit.ik.tasks` (x = q̇ ∈ ℝ^nv throughout):

- :func:`weighted` — the relaxed approach of §4.3.1: min_x Σᵢ αᵢ ‖Aᵢx − bᵢ‖² + ε‖x‖². The regularisation
  ε (``regularization``, default 1e-9) only picks the least-norm x when the stacked Aᵢ do not have full
  column rank. It does not prioritise: a higher-weight task is only *favoured*, and making α₁/α₂ large
  enough to keep it grows the condition number of H = Σ αᵢAᵢᵀAᵢ + εI like α₁/α₂ (§4.3.1's warning).
- :func:`strict` — the strict approach of §4.3.2 for any number of levels, by null-space projection. The
  notes' two-level formula x* = A₁⁺b₁ + (I − A₁⁺A₁) Ã₂⁺ b̃₂, Ã₂ = A₂(I − A₁⁺A₁), b̃₂ = b₂ − A₂A₁⁺b₁,
  extends level by level (Siciliano & Slotine's recursion):

      x₀ = 0,  P₀ = I,
      xₖ = xₖ₋₁ + (AₖPₖ₋₁)⁺ (bₖ − Aₖxₖ₋₁),        Pₖ = Pₖ₋₁ − (AₖPₖ₋₁)⁺(AₖPₖ₋₁)          (eq. 4.3.2′)

  (P₁ = I − A₁⁺A₁, and level 2 is the notes' formula). Pₖ is the orthogonal projector onto
  ker A₁ ∩ … ∩ ker Aₖ; robokit keeps an orthonormal basis Zₖ of that space instead (Pₖ = ZₖZₖᵀ, and
  (AₖZₖ₋₁Zₖ₋₁ᵀ)⁺ = Zₖ₋₁(AₖZₖ₋₁)⁺), read from the SVD of AₖZₖ₋₁: singular values below
  ``rank_tolerance`` · σ_max(Aₖ) count as zero (rank-aware: a level that is partly or wholly in conflict
  with the levels above gets only the directions that are left). With ``damping`` λ > 0 the pseudo-inverse
  is damped, σ/(σ² + λ²): bounded velocities near algorithmic singularities, at the price of a level no
  longer being solved exactly.
- :func:`hierarchical_qp` — the same hierarchy with inequalities (joint position limits turned into bounds
  on q̇ over one step dt, velocity limits), solved level by level with ProxSuite (``proxqp.dense``):

      level k:  min_x ½‖Aₖx − bₖ‖² (+ ½λ²‖x − xₖ₋₁*‖²)   s.t.  Aⱼ x = Aⱼ xₖ₋₁*  (j < k),   l ≤ x ≤ u,

  then a last level min ½‖x‖² on what freedom remains. Since each level's objective is strictly convex in
  Aₖx, all its minimisers share Aₖx*, so these equalities (the slack formulation with the optimal slacks
  kept fixed), together with the bounds whose multiplier is non-zero (held as equalities below, see
  :func:`solve_hqp`), describe exactly the optimal set of the levels above. The stacked equalities are
  compressed to an orthonormal basis of their row space (the same SVD as :func:`strict`). Without
  inequalities the result equals :func:`strict` (both give the least-norm lexicographic optimum).

:func:`solve_weighted`, :func:`solve_strict` and :func:`solve_hqp` do the same on plain arrays (each level
one (A, b) pair), for users who build their own matrices. :func:`step` integrates q̇ on the manifold.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from robokit._validate import _as_float_array, all_finite, configuration, matrix, scalar, tangent, vector
from robokit.errors import DimensionError, InvalidArgument
from robokit.ik.tasks import Task, TaskTerms, limited_coordinates

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "HierarchyResult",
    "hierarchical_qp",
    "solve_hqp",
    "solve_strict",
    "solve_weighted",
    "stack",
    "step",
    "strict",
    "velocity_bounds",
    "weighted",
]

#: Default relative threshold on singular values (σ ≤ tol · σ_max(Aₖ) counts as zero).
RANK_TOLERANCE = 1e-8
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


@dataclass(frozen=True)
class HierarchyResult:
    """Joint velocity chosen by a combination of tasks, and how well each level is met.

    Attributes:
        qdot: q̇ ``(nv,)`` [rad/s or m/s].
        residuals: ‖Aₖq̇ − bₖ‖ per level ``(K,)`` (per task for :func:`weighted`).
        ranks: rank each level adds to the ones above (strict, HQP; in the HQP the bounds held as equalities
            take freedom too, uncounted); the rank of each Aᵢ (weighted).
        condition: weighted: cond(H) of H = Σ αᵢAᵢᵀAᵢ + εI; strict / HQP: the largest σ_max/σ_min over the
            projected levels AₖZₖ₋₁ (singular values kept).
        statuses: per level: "solved", "empty" (no rows), "no_freedom" (null space used up above), a
            ProxSuite status ("max_iter_reached", "primal_infeasible", ...), or "not_run" after a failure.
        success: every level solved (a level in conflict with the ones above is still "solved": it got the
            best it could; read its residual).
        reason: why not, or "".
        method: "weighted", "strict" or "hqp".
    """

    qdot: np.ndarray
    residuals: np.ndarray
    ranks: tuple[int, ...]
    condition: float
    statuses: tuple[str, ...]
    success: bool
    reason: str
    method: str


# -- input checks ------------------------------------------------------------------------------------------


def _check_terms(terms: Any, n: int | None, name: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        A, b = terms
    except (TypeError, ValueError) as exc:
        raise InvalidArgument(f"{name}: expected a pair (A, b), received {type(terms).__name__}") from exc
    try:
        shape = np.shape(A)
    except ValueError as exc:  # ragged nested lists
        raise InvalidArgument(f"{name}.A: expected a matrix (m, n), received ragged rows: {exc}") from exc
    if len(shape) != 2:
        raise InvalidArgument(f"{name}.A: expected a matrix (m, n), received shape {shape}")
    A = matrix(A, (shape[0], shape[1] if n is None else n), f"{name}.A")
    return A, vector(b, A.shape[0], f"{name}.b")


def _check_term_list(levels: Any, name: str) -> list[tuple[np.ndarray, np.ndarray]]:
    if isinstance(levels, (str, bytes)) or not isinstance(levels, Sequence) or len(levels) == 0:
        raise InvalidArgument(f"{name}: expected a non-empty sequence of (A, b) pairs, received {levels!r}")
    first = _check_terms(levels[0], None, f"{name}[0]")
    n = first[0].shape[1]
    return [first] + [_check_terms(t, n, f"{name}[{k}]") for k, t in enumerate(levels[1:], 1)]


def _check_tasks(tasks: Any, name: str) -> list[Task]:
    if isinstance(tasks, Task):
        return [tasks]
    if isinstance(tasks, (str, bytes)) or not isinstance(tasks, Sequence) or len(tasks) == 0:
        raise InvalidArgument(f"{name}: expected a Task or a non-empty sequence of Tasks, received {tasks!r}")
    for i, t in enumerate(tasks):
        if not isinstance(t, Task):
            raise InvalidArgument(
                f"{name}[{i}]: expected a robokit.ik.tasks.Task, received {type(t).__name__}"
            )
    return list(tasks)


def _check_levels(levels: Any) -> list[list[Task]]:
    if isinstance(levels, (str, bytes, Task)) or not isinstance(levels, Sequence) or len(levels) == 0:
        raise InvalidArgument(
            f"levels: expected a non-empty sequence of levels (each a Task or a list of Tasks), "
            f"received {levels!r}"
        )
    return [_check_tasks(level, f"levels[{k}]") for k, level in enumerate(levels)]


def _tolerance(rank_tolerance: Any) -> float:
    tol = scalar(rank_tolerance, "rank_tolerance", positive=True)
    if tol >= 1.0:
        raise InvalidArgument(f"rank_tolerance: expected a number in (0, 1), received {tol}")
    return tol


def stack(robot: Robot, q: Any, tasks: Task | Sequence[Task]) -> TaskTerms:
    """The tasks of one level stacked: A = [A₁; A₂; …] ``(Σmᵢ, nv)``, b = [b₁; b₂; …] at ``q``."""
    checked = _check_tasks(tasks, "tasks")
    q = configuration(robot, q)
    parts = [t.compute(robot, q) for t in checked]
    if len(parts) == 1:
        return parts[0]
    return TaskTerms(np.vstack([p.A for p in parts]), np.concatenate([p.b for p in parts]))


def _residuals(terms: Sequence[tuple[np.ndarray, np.ndarray]], x: np.ndarray) -> np.ndarray:
    return np.array([float(np.linalg.norm(A @ x - b)) for A, b in terms])


# -- §4.3.1 weighted -------------------------------------------------------------------------------------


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
    checked = _check_term_list(terms, "terms")
    alpha = vector(weights, len(checked), "weights")
    if not np.all(alpha > 0):
        raise InvalidArgument(f"weights: expected positive numbers, received {alpha.tolist()}")
    eps = scalar(regularization, "regularization", nonnegative=True)
    if method not in ("lstsq", "normal"):
        raise InvalidArgument(f"method: expected 'lstsq' or 'normal', received {method!r}")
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
        x, _residuals(checked, x), ranks, condition, (status,) * len(checked), ok, reason, "weighted"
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
    checked = _check_tasks(tasks, "tasks")
    alpha = vector(weights, len(checked), "weights")
    q = configuration(robot, q)
    return solve_weighted(
        [t.compute(robot, q) for t in checked], alpha, regularization=regularization, method=method
    )


# -- §4.3.2 strict ---------------------------------------------------------------------------------------


def _project_level(
    A: np.ndarray, Z: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """SVD of A Z: (U, s, Vt, r) with r the number of σ > tol · σ_max(A)."""
    U, s, Vt = np.linalg.svd(A @ Z, full_matrices=True)
    scale = float(np.linalg.norm(A, 2)) if A.size else 0.0
    r = int(np.count_nonzero(s > tol * scale)) if scale > 0 else 0
    return U, s, Vt, r


def solve_strict(
    levels: Sequence[tuple[Any, Any]],
    *,
    damping: float = 0.0,
    rank_tolerance: float = RANK_TOLERANCE,
) -> HierarchyResult:
    """Strict priority (§4.3.2) by null-space projection, any number of levels, on arrays.

    Level k is one pair (Aₖ ``(mₖ, n)``, bₖ ``(mₖ,)``), level 0 first (highest priority). Implements the
    recursion (4.3.2′) of the module docstring with an orthonormal null-space basis: exact and rank-aware
    for ``damping = 0``, damped least squares inside each level for ``damping`` = λ > 0.

    Raises:
        InvalidArgument: bad levels, damping < 0, rank_tolerance ∉ (0, 1). DimensionError: sizes.
    """
    checked = _check_term_list(levels, "levels")
    lam = scalar(damping, "damping", nonnegative=True)
    tol = _tolerance(rank_tolerance)
    n = checked[0][0].shape[1]
    x = np.zeros(n)
    Z = np.eye(n)
    ranks: list[int] = []
    statuses: list[str] = []
    condition = 1.0
    for A, b in checked:
        if A.shape[0] == 0:
            ranks.append(0)
            statuses.append("empty")
            continue
        if Z.shape[1] == 0:
            ranks.append(0)
            statuses.append("no_freedom")
            continue
        U, s, Vt, r = _project_level(A, Z, tol)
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
    ok = all_finite(x)
    if not ok:
        x = np.zeros(n)
    return HierarchyResult(
        x,
        _residuals(checked, x),
        tuple(ranks),
        condition,
        tuple(statuses),
        ok,
        "" if ok else "non-finite solution",
        "strict",
    )


def strict(
    robot: Robot,
    q: Any,
    levels: Sequence[Task | Sequence[Task]],
    *,
    damping: float = 0.0,
    rank_tolerance: float = RANK_TOLERANCE,
) -> HierarchyResult:
    """q̇ of the strict hierarchy ``levels[0] ≫ levels[1] ≫ …`` at ``q`` (§4.3.2, null-space projection).

    Each level is a Task or a list of Tasks (stacked into one Aₖ q̇ = bₖ). Level 0 is met as well as it can
    be (exactly when feasible); each lower level is optimal among the minimisers of the levels above, and
    q̇ has least norm among the remaining solutions. See :func:`solve_strict` for the options.

    Raises:
        InvalidArgument: bad levels or options; the errors of q and of the tasks.
    """
    checked = _check_levels(levels)
    q = configuration(robot, q)
    return solve_strict(
        [stack(robot, q, level) for level in checked], damping=damping, rank_tolerance=rank_tolerance
    )


# -- hierarchical QP with inequalities --------------------------------------------------------------------


def velocity_bounds(
    robot: Robot,
    q: Any,
    dt: float,
    *,
    velocity_limit: Any = None,
    position_limits: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds l ≤ q̇ ≤ u ``(nv,)`` [rad/s or m/s] for one step of ``dt`` [s] (±inf where unbounded).

    Position limits (coordinates of :func:`robokit.ik.tasks.limited_coordinates`, where q ⊕ dt q̇ =
    q + dt q̇): (lower − q)/dt ≤ q̇ ≤ (upper − q)/dt. Velocity limits: |q̇| ≤ v_max. Where q is already
    outside its limits by more than v_max·dt, both bounds are set to ±v_max (back towards the range at full
    speed) so the box is never empty.

    Args:
        velocity_limit: None (none), a number > 0 (every joint), ``(nv,)`` values > 0 (inf allowed), or
            ``"model"`` for ``robot.model.velocityLimit`` (where it is 0 or ±DBL_MAX: no bound).
        position_limits: include the position limits.

    Raises:
        InvalidArgument: dt ≤ 0, a velocity limit ≤ 0 or an unknown string. DimensionError: wrong size.
    """
    q = configuration(robot, q)
    step_dt = scalar(dt, "dt", positive=True)
    nv = robot.nv
    lower, upper = np.full(nv, -np.inf), np.full(nv, np.inf)
    if position_limits:
        iq, iv, lo, hi = limited_coordinates(robot)
        lower[iv] = (lo - q[iq]) / step_dt
        upper[iv] = (hi - q[iq]) / step_dt
    if velocity_limit is not None:
        vmax = _velocity_limit(robot, velocity_limit)
        below, above = lower > vmax, upper < -vmax  # far outside the range already
        lower = np.maximum(lower, -vmax)
        upper = np.minimum(upper, vmax)
        lower[below] = upper[below] = vmax[below]
        lower[above] = upper[above] = -vmax[above]
    return lower, upper


def _velocity_limit(robot: Robot, velocity_limit: Any) -> np.ndarray:
    nv = robot.nv
    if isinstance(velocity_limit, str):
        if velocity_limit != "model":
            raise InvalidArgument(
                f"velocity_limit: expected None, a number, an (nv,) array or 'model', received {velocity_limit!r}"
            )
        vmax = np.array(robot.model.velocityLimit, dtype=float)
        # 0 (a URDF without velocity limit) and ±DBL_MAX (free-flyers) mean no bound
        vmax = np.where((vmax > 0.0) & (vmax < 1e300), vmax, np.inf)
    elif np.ndim(velocity_limit) == 0:
        vmax = np.full(nv, scalar(velocity_limit, "velocity_limit", positive=True))
    else:
        arr = _as_float_array(velocity_limit, "velocity_limit")
        if arr.shape != (nv,):
            raise DimensionError("velocity_limit", (nv,), arr.shape)
        if np.isnan(arr).any():
            vector(arr, nv, "velocity_limit")  # NonFiniteInput
        vmax = arr
    if not np.all(vmax > 0):
        raise InvalidArgument(f"velocity_limit: expected values > 0, received {vmax.tolist()}")
    return vmax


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
    _, s, Vt, r = _project_level(B, Z, tol)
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
    checked = _check_term_list(levels, "levels")
    n = checked[0][0].shape[1]
    lam = scalar(damping, "damping", nonnegative=True)
    tol = _tolerance(rank_tolerance)
    eps = scalar(tolerance, "tolerance", positive=True)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise InvalidArgument(f"max_iter: expected an integer ≥ 1, received {max_iter!r}")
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
        if A.shape[0] == 0:
            ranks.append(0)
            statuses.append("empty")
            continue
        if Z.shape[1] == 0:
            ranks.append(0)
            statuses.append("no_freedom")
            continue
        if not A.any():  # only 0 = bₖ rows (an inactive JointLimitTask): nothing to choose
            ranks.append(0)
            statuses.append("solved")
            continue
        H = A.T @ A
        g = -(A.T @ b)
        if lam > 0.0:
            H = H + lam * lam * np.eye(n)
            g = g - lam * lam * x
        xk, z, status = _solve_level_qp(H, g, R, R @ x, box_lo, box_hi, eps, int(max_iter))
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
        xk, _, status = _solve_level_qp(np.eye(n), np.zeros(n), R, R @ x, box_lo, box_hi, eps, int(max_iter))
        if status == "solved":
            x = xk if lo is None or hi is None else np.clip(xk, lo, hi)
        else:
            failure = f"least-norm level: ProxSuite returned {status}"
    ok = not failure and all_finite(x)
    return HierarchyResult(
        x,
        _residuals(checked, x),
        tuple(ranks),
        condition,
        tuple(statuses),
        ok,
        failure or ("" if ok else "non-finite solution"),
        "hqp",
    )


def _bounds(lower: Any, upper: Any, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    if lower is None and upper is None:
        return None, None
    out = []
    for name, value, fill in (("lower", lower, -np.inf), ("upper", upper, np.inf)):
        if value is None:
            out.append(np.full(n, fill))
            continue
        arr = _as_float_array(value, name)
        if arr.shape != (n,):
            raise DimensionError(name, (n,), arr.shape)
        if np.isnan(arr).any():
            vector(arr, n, name)  # NonFiniteInput with the indices
        out.append(arr)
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

    The bounds are those of :func:`velocity_bounds` (q ⊕ dt q̇ stays within the position limits; |q̇| ≤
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
    checked = _check_levels(levels)
    q = configuration(robot, q)
    lo, hi = velocity_bounds(robot, q, dt, velocity_limit=velocity_limit, position_limits=position_limits)
    bounded = bool(np.isfinite(lo).any() or np.isfinite(hi).any())
    return solve_hqp(
        [stack(robot, q, level) for level in checked],
        lower=lo if bounded else None,
        upper=hi if bounded else None,
        damping=damping,
        rank_tolerance=rank_tolerance,
        tolerance=tolerance,
    )


def step(robot: Robot, q: Any, qdot: Any, dt: float) -> np.ndarray:
    """q ⊕ dt·q̇ = ``pin.integrate(model, q, dt q̇)`` ``(nq,)``: one explicit Euler step on the manifold."""
    q = configuration(robot, q)
    v = tangent(robot, qdot, "qdot")
    return pin.integrate(robot.model, q, scalar(dt, "dt", positive=True) * v)
