"""What the combinations of tasks share: the result, the input checks, the stacking of a level, the step."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import all_finite, matrix, scalar, tangent, vector
from robokit.errors import InvalidArgument
from robokit.ik.configuration import Configuration
from robokit.ik.tasks import Task, TaskTerms
from robokit.results import HierarchyResult

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["RANK_TOLERANCE", "HierarchyResult", "stack", "stack_terms", "step"]

#: Default relative threshold on singular values (σ ≤ tol · σ_max(Aₖ) counts as zero).
RANK_TOLERANCE = 1e-8


# -- input checks ------------------------------------------------------------------------------------------


def check_terms(terms: Any, n: int | None, name: str) -> tuple[np.ndarray, np.ndarray]:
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


def check_term_list(levels: Any, name: str) -> list[tuple[np.ndarray, np.ndarray]]:
    if isinstance(levels, (str, bytes)) or not isinstance(levels, Sequence) or len(levels) == 0:
        raise InvalidArgument(f"{name}: expected a non-empty sequence of (A, b) pairs, received {levels!r}")
    first = check_terms(levels[0], None, f"{name}[0]")
    n = first[0].shape[1]
    return [first] + [check_terms(t, n, f"{name}[{k}]") for k, t in enumerate(levels[1:], 1)]


def check_tasks(tasks: Any, name: str) -> list[Task]:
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


def check_levels(levels: Any) -> list[list[Task]]:
    if isinstance(levels, (str, bytes, Task)) or not isinstance(levels, Sequence) or len(levels) == 0:
        raise InvalidArgument(
            f"levels: expected a non-empty sequence of levels (each a Task or a list of Tasks), "
            f"received {levels!r}"
        )
    return [check_tasks(level, f"levels[{k}]") for k, level in enumerate(levels)]


def checked_rank_tolerance(rank_tolerance: Any) -> float:
    tol = scalar(rank_tolerance, "rank_tolerance", positive=True)
    if tol >= 1.0:
        raise InvalidArgument(f"rank_tolerance: expected a number in (0, 1), received {tol}")
    return tol


def stack_terms(configuration: Configuration, tasks: Task | Sequence[Task]) -> TaskTerms:
    """The tasks of one level stacked on one configuration: A = [A₁; A₂; …] ``(Σmᵢ, nv)``, b = [b₁; b₂; …]."""
    parts = [t.compute_terms(configuration) for t in check_tasks(tasks, "tasks")]
    if len(parts) == 1:
        return parts[0]
    return TaskTerms(np.vstack([p.A for p in parts]), np.concatenate([p.b for p in parts]))


def stack(robot: Robot, q: Any, tasks: Task | Sequence[Task]) -> TaskTerms:
    """The tasks of one level stacked at ``q``: A = [A₁; A₂; …] ``(Σmᵢ, nv)``, b = [b₁; b₂; …]."""
    return stack_terms(Configuration(robot, q), tasks)


def level_terms(robot: Robot, q: Any, levels: Sequence[Task | Sequence[Task]]) -> list[TaskTerms]:
    """Each level's stacked (A, b), every task evaluated on one Configuration of ``q``."""
    checked = check_levels(levels)
    configuration = Configuration(robot, q)
    return [stack_terms(configuration, level) for level in checked]


def residuals(terms: Sequence[tuple[np.ndarray, np.ndarray]], x: np.ndarray) -> np.ndarray:
    return np.array([float(np.linalg.norm(A @ x - b)) for A, b in terms])


def nothing_to_solve(A: np.ndarray, Z: np.ndarray) -> str | None:
    """The status of a level with nothing to solve: ``"empty"`` (no rows), ``"no_freedom"`` (the levels above
    used up the null space), else None."""
    if A.shape[0] == 0:
        return "empty"
    return "no_freedom" if Z.shape[1] == 0 else None


def lexicographic_result(
    x: np.ndarray,
    terms: Sequence[tuple[np.ndarray, np.ndarray]],
    ranks: list[int],
    condition: float,
    statuses: list[str],
    failure: str,
    method: str,
) -> HierarchyResult:
    """The :class:`HierarchyResult` of a level-by-level solve (strict, HQP); a non-finite x becomes 0."""
    finite = all_finite(x)
    if not finite:
        x = np.zeros_like(x)
    ok = finite and not failure
    reason = failure or ("" if finite else "non-finite solution")
    return HierarchyResult(
        x, residuals(terms, x), tuple(ranks), condition, tuple(statuses), ok, reason, method
    )


def project_level(A: np.ndarray, Z: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """SVD of A Z: (U, s, Vt, r) with r the number of σ > tol · σ_max(A)."""
    U, s, Vt = np.linalg.svd(A @ Z, full_matrices=True)
    scale = float(np.linalg.norm(A, 2)) if A.size else 0.0
    r = int(np.count_nonzero(s > tol * scale)) if scale > 0 else 0
    return U, s, Vt, r


def step(robot: Robot, q: Any, qdot: Any, *, dt: float) -> np.ndarray:
    """q ⊕ dt·q̇ = ``pin.integrate(model, q, dt q̇)`` ``(nq,)``: one explicit Euler step on the manifold."""
    q = Configuration(robot, q).q
    v = tangent(robot, qdot, "qdot")
    return pin.integrate(robot.model, q, scalar(dt, "dt", positive=True) * v)
