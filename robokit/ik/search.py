"""The multi-start search of :func:`robokit.ik.solve`: budgets, random restarts, the refinement of the best.

A start is one run of the Levenberg–Marquardt loop (``levenberg_marquardt.LevenbergMarquardt.run``, or the compiled core)
from a configuration, until it converges or stops (a stall, the per-start cap, a budget). :func:`multistart`
starts from q₀, then from random configurations (:func:`restart_sampler`), keeping the best configuration
(lowest F = ½‖W e‖²); when no start converges and the restarts or the iterations run out, the best one is
refined to a local minimum with the last iterations of the budget (``polish_iterations``, at most a quarter
of it). :class:`Settings` holds every number of the search: the options and the constants below, in one
object that the compiled core reads by attribute name.
"""

from __future__ import annotations

import math
import operator
import secrets
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from robokit import _validate

if TYPE_CHECKING:
    from robokit.ik.limits import JointLimits
    from robokit.ik.solver import IKOptions
    from robokit.robot import Robot

__all__ = [
    "CONVERGED",
    "ITERATION_BUDGET",
    "NO_PROGRESS",
    "REASONS",
    "TIME_BUDGET",
    "Settings",
    "Start",
    "multistart",
    "restart_sampler",
    "seed",
    "settings",
]

#: Reasons for stopping (``IKResult.reason``); the compiled core returns their index.
CONVERGED = "converged"
ITERATION_BUDGET = "iteration budget"
TIME_BUDGET = "time budget"
NO_PROGRESS = "no progress"
REASONS = (CONVERGED, ITERATION_BUDGET, TIME_BUDGET, NO_PROGRESS)

#: How one start ended (:attr:`Start.status`).
START_CONVERGED, STALLED, START_CAP, OUT_OF_ITERATIONS, OUT_OF_TIME = range(5)

#: A start stalls after this many accepted steps in a row that each lower F by less than this fraction
#: (chosen by measurement on the Panda, UR5 and Talos-arm problem sets: fewest iterations on average).
STALL_STEPS = 1
STALL_DECREASE = 0.1
#: λ / λ₀ above which no descent step exists at this configuration (a stationary point).
DAMPING_CEILING = 1e8
#: Smallest λ relative to λ₀ (keeps the normal equations, and H⁻¹ in the box QP, well conditioned).
DAMPING_FLOOR = 1e-6
#: A trial step whose predicted decrease is below this fraction of F: no descent direction (stationary).
DESCENT_FLOOR = 1e-15
#: Iterations kept at the end of the budget to refine the best configuration found.
POLISH_ITERATIONS = 100
#: Counts beyond this (a C long long) are the same as no limit; time budgets beyond this many seconds too.
_COUNT_MAX = 2**63 - 1
_TIME_MAX = 1e9


class Settings(NamedTuple):
    """Every number of one search (what crosses to the compiled core, read there by attribute name)."""

    position_tolerance: float  #: [m]
    rotation_tolerance: float  #: [rad]
    damping: float  #: λ₀ relative to the mean of diag(J_rᵀJ_r)
    max_iterations: int  #: over all starts
    max_restarts: int
    max_iterations_per_start: int
    polish_iterations: int  #: kept for the refinement of the best configuration
    time_budget: float  #: [s] left when the search starts; inf: none
    seed: int  #: of the compiled core's uniform restarts (64 bits)
    stall_steps: int = STALL_STEPS
    stall_decrease: float = STALL_DECREASE
    damping_floor: float = DAMPING_FLOOR
    damping_ceiling: float = DAMPING_CEILING
    descent_floor: float = DESCENT_FLOOR


def settings(options: IKOptions, *, time_left: float, seed: int = 0) -> Settings:
    """The :class:`Settings` of ``options`` (budgets clipped to what a C long long holds), ``time_left`` [s]
    of the time budget (inf: none)."""
    base: Settings | None = options.__dict__.get("_settings")  # made once per options
    if base is None:
        base = _settings(options)
        object.__setattr__(options, "_settings", base)
    if time_left == math.inf and seed == 0:
        return base
    # base._replace(time_budget=…, seed=…), without its cost (a solve is some tens of µs)
    return tuple.__new__(
        Settings, (*base[:7], time_left if time_left <= _TIME_MAX else math.inf, seed, *base[9:])
    )


def _settings(options: IKOptions) -> Settings:
    return Settings(
        position_tolerance=options.position_tolerance,
        rotation_tolerance=options.rotation_tolerance,
        damping=options.damping,
        max_iterations=min(options.max_iterations, _COUNT_MAX),
        max_restarts=min(options.max_restarts, _COUNT_MAX),
        max_iterations_per_start=min(options.max_iterations_per_start, _COUNT_MAX),
        polish_iterations=POLISH_ITERATIONS,
        time_budget=math.inf,
        seed=0,
    )


class Start(NamedTuple):
    """How a start ended: its configuration, errors, cost F and the iteration count over all starts."""

    q: np.ndarray
    position_error: float
    rotation_error: float
    cost: float
    iterations: int
    status: int


#: run(q, iterations so far, iteration limit, per-start cap, detect stalls) -> Start
StartRunner = Callable[[np.ndarray, int, int, float, bool], Start]


def multistart(
    run: StartRunner, q: np.ndarray, draw: Callable[[], np.ndarray], settings: Settings
) -> tuple[Start, int, str]:
    """Starts from ``q``, then from ``draw()``, until one converges or a budget ends; then the best
    configuration is refined with the iterations kept for it. Returns (the answer, restarts, reason)."""
    budget = settings.max_iterations
    main_budget = budget - min(settings.polish_iterations, budget // 4)
    restarts = 0
    end = best = run(q, 0, main_budget, settings.max_iterations_per_start, True)
    while True:
        if end.status == START_CONVERGED:
            return end, restarts, CONVERGED
        if end.status == OUT_OF_TIME:
            return best._replace(iterations=end.iterations), restarts, TIME_BUDGET
        if end.status == OUT_OF_ITERATIONS or restarts >= settings.max_restarts:
            reason = ITERATION_BUDGET if end.status == OUT_OF_ITERATIONS else NO_PROGRESS
            end = run(best.q, end.iterations, budget, math.inf, False)  # the refinement
            if end.status == START_CONVERGED:
                return end, restarts, CONVERGED
            if end.status == OUT_OF_TIME:
                reason = TIME_BUDGET
            best = end if end.cost < best.cost else best
            return best._replace(iterations=end.iterations), restarts, reason
        restarts += 1
        end = run(draw(), end.iterations, main_budget, settings.max_iterations_per_start, True)
        best = end if end.cost < best.cost else best


# -- restarts ----------------------------------------------------------------------------------------------


def seed(rng: Any) -> int:
    """A 64-bit seed from ``rng``: the int itself modulo 2⁶⁴, one draw of a Generator, fresh entropy for None.

    Raises:
        InvalidArgument: as :func:`robokit._validate.rng`.
    """
    if type(rng) is int and rng >= 0:  # the common case first
        return rng & (2**64 - 1)
    _validate.rng(rng)
    if rng is None:
        return secrets.randbits(64)
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(0, 2**64, dtype=np.uint64))
    return operator.index(rng) & (2**64 - 1)


def restart_sampler(limits: JointLimits, robot: Robot, rng: Any) -> Callable[[], np.ndarray]:
    """draw() → the next restart configuration ``(nq,)``, from ``np.random.default_rng(rng)`` (made at the
    first draw: a search that converges from q₀ never pays for it).

    Every coordinate bounded on both sides (the arms): uniform within the limits. Otherwise (free-flyers,
    continuous joints, one-sided limits): ``robot.random_configuration``, brought within the limits."""
    generator: np.random.Generator | None = None

    def draw() -> np.ndarray:
        nonlocal generator
        if generator is None:
            generator = np.random.default_rng(rng)
        if limits.uniform:
            return generator.uniform(limits.lower_array, limits.upper_array)
        return np.ascontiguousarray(limits.project(robot.random_configuration(generator)), dtype=float)

    return draw
