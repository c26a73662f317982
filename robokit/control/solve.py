"""``control.solve``: one entry point for the optimal control solvers of :mod:`robokit.control.ddp` (§8)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from robokit._conventions import quasi_static as _quasi_static
from robokit._validate import choice
from robokit.control._compiled import BACKENDS, COMPILED_CORE, dispatch
from robokit.control.ddp import SOLVER_CLASSES
from robokit.control.options import SolverOptions
from robokit.control.problem import ShootingProblem
from robokit.errors import InvalidArgument
from robokit.results import OCPResult

__all__ = ["BACKENDS", "COMPILED_CORE", "SOLVERS", "initial_guess", "quasi_static", "solve"]

#: The solvers of :func:`solve`.
SOLVERS = tuple(SOLVER_CLASSES)


def initial_guess(problem: ShootingProblem, init: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """The guess (xs, us) from ``init``: None (the quasi-static controls of :func:`quasi_static` and their
    rollout — the robot held still against gravity —, or x̂_0 held where that rollout diverges), an
    :class:`~robokit.results.OCPResult` (a warm start), or a pair (xs or None, us)."""
    if not isinstance(problem, ShootingProblem):
        raise InvalidArgument(
            f"problem: expected a robokit.control.ShootingProblem, received {type(problem).__name__}"
        )
    P = problem
    if init is None:
        us = np.tile(quasi_static(P), (P.horizon, 1))
        xs = None
    elif isinstance(init, OCPResult):
        xs, us = P.check_states(init.xs, "init.xs"), P.check_controls(init.us, "init.us")
    else:
        try:
            xs_in, us_in = init
        except (TypeError, ValueError):
            raise InvalidArgument(
                f"init: expected None, an OCPResult or a pair (xs, us), received {type(init).__name__}"
            ) from None
        us = P.check_controls(us_in, "init us")
        xs = None if xs_in is None else P.check_states(xs_in, "init xs")
    if xs is None:
        xs = P._rollout(us)[0]
        if not np.all(np.isfinite(xs)):
            xs = np.tile(P.x0, (P.horizon + 1, 1))
    return xs, us.copy()


def quasi_static(problem: ShootingProblem, x: Any = None) -> np.ndarray:
    """The controls that hold the configuration of x (default x̂_0) at rest against gravity: the least-squares u
    of S u = G(q) (RNEA at zero velocity and acceleration; S the actuation matrix) for a robot's forward
    dynamics, else 0 — the default guess (:func:`robokit._conventions.quasi_static`, which the textbook layer
    shares). Under-actuated robots get the closest wrench they can produce (a quadrotor's hovering thrusts).

    Raises:
        InvalidArgument: not a problem. DimensionError, NonFiniteInput, InvalidConfiguration: a bad x."""
    if not isinstance(problem, ShootingProblem):
        raise InvalidArgument(
            f"problem: expected a robokit.control.ShootingProblem, received {type(problem).__name__}"
        )
    return _quasi_static(problem, None if x is None else problem.state.check(x, "x"))


def solve(
    problem: ShootingProblem,
    *,
    solver: str = "fddp",
    init: Any = None,
    max_iterations: int | None = None,
    tolerance: float | None = None,
    options: SolverOptions | None = None,
    callback: Any = None,
    backend: str = "auto",
) -> OCPResult:
    """Solve the optimal control ``problem`` (§8).

    Args:
        problem: a :class:`~robokit.control.ShootingProblem`.
        solver: ``"fddp"`` (default: multiple shooting, any warm start), ``"ddp"``, ``"ilqr"`` (single
            shooting: the states are the rollout of the controls) or ``"box_ddp"`` (control bounds of the knots).
        init: the initial guess: None (the quasi-static controls holding x̂_0 against gravity, and their
            rollout), an OCPResult (warm start), or (xs, us) with xs (T + 1, nx) or None (the rollout of us).
        max_iterations, tolerance: override those of ``options``.
        options: :class:`~robokit.control.SolverOptions`.
        callback: ``callback(iteration, xs, us, cost)`` after each iteration.
        backend: ``"auto"`` (the compiled core of :mod:`robokit.control._compiled` when :data:`COMPILED_CORE`
            says it is loaded and it covers the problem and the solver, else the Python loop), ``"python"`` or
            ``"compiled"``: the same algorithm and the same result.

    Returns:
        the :class:`~robokit.results.OCPResult`: ``converged=False`` with the reason when the iterations,
        the time or the regularisation run out — never NaN trajectories (a non-finite trial is rejected).

    Raises:
        InvalidArgument: not a problem, unknown solver or backend, bad options or init, ``backend="compiled"``
            where the core is not loaded or does not cover the problem. DimensionError: an init of the wrong
            shape.
    """
    if not isinstance(problem, ShootingProblem):
        raise InvalidArgument(
            f"problem: expected a robokit.control.ShootingProblem, received {type(problem).__name__}"
        )
    name = choice(solver, SOLVERS, "solver")
    if options is not None and not isinstance(options, SolverOptions):
        raise InvalidArgument(f"options: expected a SolverOptions, received {type(options).__name__}")
    opts = options or SolverOptions()
    if max_iterations is not None:
        opts = dataclasses.replace(opts, max_iterations=max_iterations)
    if tolerance is not None:
        opts = dataclasses.replace(opts, tolerance=tolerance)
    if callback is not None and not callable(callback):
        raise InvalidArgument("callback: expected callback(iteration, xs, us, cost)")
    mode = choice(backend, BACKENDS, "backend")
    xs, us = initial_guess(problem, init)
    result = dispatch(problem, name, opts, xs, us, callback, mode)
    if result is not None:
        return result
    return SOLVER_CLASSES[name](problem, opts).solve(xs, us, callback=callback)
