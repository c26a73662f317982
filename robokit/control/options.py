"""The options of the optimal control solvers (§8): one frozen dataclass for the whole DDP family."""

from __future__ import annotations

from dataclasses import dataclass

from robokit._validate import integer, scalar
from robokit.errors import InvalidArgument

__all__ = ["SolverOptions"]


@dataclass(frozen=True)
class SolverOptions:
    """Options of :func:`robokit.control.solve` (every solver reads the same ones).

    Attributes:
        max_iterations: iterations at most (≥ 0; 0 evaluates the guess only).
        tolerance: stop when the trajectory is feasible and the predicted change of a full step |ΔJ(1)| is below it.
        regularization: the initial μ added to Q_uu (Levenberg–Marquardt); min_regularization,
            max_regularization its range (above the maximum the solve stops, not converged);
            regularization_factor: its growth/shrink factor (> 1).
        line_search: the step lengths α tried, in order (each in (0, 1]).
        accept: a step is taken when the cost drops by ≥ accept × the predicted drop (0 < accept < 1).
        small_step: an accepted step α ≤ small_step also grows μ (a step that small means the quadratic model is
            poor far from here: a larger μ shortens and turns the next direction towards the gradient).
        time_limit: wall-clock budget [s] (None: none); the solve stops after the iteration that exceeds it.
    """

    max_iterations: int = 200
    tolerance: float = 1e-9
    regularization: float = 1e-9
    min_regularization: float = 1e-9
    max_regularization: float = 1e9
    regularization_factor: float = 10.0
    line_search: tuple[float, ...] = tuple(0.5**i for i in range(10))
    accept: float = 0.1
    small_step: float = 0.01
    time_limit: float | None = None

    def __post_init__(self) -> None:
        integer(self.max_iterations, "SolverOptions.max_iterations", minimum=0)
        scalar(self.tolerance, "SolverOptions.tolerance", positive=True)
        lo = scalar(self.min_regularization, "SolverOptions.min_regularization", nonnegative=True)
        hi = scalar(self.max_regularization, "SolverOptions.max_regularization", positive=True)
        mu = scalar(self.regularization, "SolverOptions.regularization", nonnegative=True)
        if not lo <= mu <= hi:
            raise InvalidArgument(
                f"SolverOptions: expected min_regularization ≤ regularization ≤ max_regularization, received "
                f"{lo:g}, {mu:g}, {hi:g}"
            )
        if not scalar(self.regularization_factor, "SolverOptions.regularization_factor") > 1.0:
            raise InvalidArgument(
                f"SolverOptions.regularization_factor: expected > 1, received {self.regularization_factor}"
            )
        alphas = tuple(self.line_search)
        if not alphas or any(not 0.0 < scalar(a, "SolverOptions.line_search[i]") <= 1.0 for a in alphas):
            raise InvalidArgument(
                f"SolverOptions.line_search: expected steps in (0, 1], received {self.line_search!r}"
            )
        object.__setattr__(self, "line_search", tuple(float(a) for a in alphas))
        if not 0.0 < scalar(self.accept, "SolverOptions.accept") < 1.0:
            raise InvalidArgument(f"SolverOptions.accept: expected 0 < accept < 1, received {self.accept}")
        if not 0.0 <= scalar(self.small_step, "SolverOptions.small_step") < 1.0:
            raise InvalidArgument(
                f"SolverOptions.small_step: expected 0 ≤ small_step < 1, received {self.small_step}"
            )
        if self.time_limit is not None:
            scalar(self.time_limit, "SolverOptions.time_limit", positive=True)
