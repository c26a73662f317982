"""The compiled core of :func:`robokit.control.solve` (``robokit/control/_ddp.cpp``): loading it, what it
covers, and running a solve through it.

The core is an accelerator of the Python loop of :mod:`robokit.control.ddp` (:class:`~robokit.control.ddp.Solver`:
the same backward Riccati sweep, forward pass with its line search and regularisation rules, for ``"ilqr"``,
``"fddp"`` and ``"box_ddp"``) on problems whose running knots all have a :class:`~robokit.control.ForwardDynamics`
(Euler, or RK4 on flat models) on the problem's robot, and whose costs are among :data:`COVERED_COSTS`. It
reads the problem as data (:func:`marshal`: per distinct knot its Δt, integrator, bounds and costs — a cost's
code, frame, weights and reference), runs the whole solve in C++ and returns what :class:`~robokit.results.OCPResult`
holds, so that both backends give the same result type. It is refused when it was built against another
Pinocchio than the one imported, or from another version of ``_ddp.cpp`` (``API_VERSION``).

``solve(..., backend=)``: ``"auto"`` (the core when it is loaded and covers the problem, else the Python loop),
``"python"``, or ``"compiled"`` (:class:`~robokit.errors.InvalidArgument` saying why when it cannot).

The core computes the knots' derivatives on :data:`THREADS` threads (``ROBOKIT_CONTROL_THREADS`` sets it; the
result does not depend on it); the forward pass and the Riccati sweep are sequential, as in Python.
"""

from __future__ import annotations

import importlib.util
import math
import os
import time
from typing import Any

import numpy as np
import pinocchio as pin

from robokit.control.costs import (
    CoMPositionCost,
    ControlCost,
    ControlLimitCost,
    Cost,
    FramePlacementCost,
    FrameTranslationCost,
    FrameVelocityCost,
    JointLimitCost,
    PeriodicStateCost,
    StateCost,
)
from robokit.control.dynamics import ForwardDynamics
from robokit.control.options import SolverOptions
from robokit.control.problem import Knot, ShootingProblem
from robokit.control.state import MultibodyState
from robokit.errors import InvalidArgument
from robokit.results import OCPResult

__all__ = [
    "BACKENDS",
    "COMPILED_CORE",
    "COVERED_COSTS",
    "COVERED_SOLVERS",
    "THREADS",
    "compiled_solve",
    "dispatch",
    "load_core",
    "marshal",
    "uncovered",
]

#: The interface version of robokit/control/_ddp.cpp that this module calls.
_CORE_API = 1

#: The backends of :func:`robokit.control.solve`.
BACKENDS = ("auto", "python", "compiled")

#: The solvers the core runs, by its number of each (DDP's second-order terms are the Python loop's).
COVERED_SOLVERS = {"ilqr": 0, "fddp": 1, "box_ddp": 2}

#: The costs the core evaluates, by its number of each (CollisionCost is the Python loop's).
COVERED_COSTS: dict[type[Cost], int] = {
    StateCost: 0,
    ControlCost: 1,
    FramePlacementCost: 2,
    FrameTranslationCost: 3,
    FrameVelocityCost: 4,
    CoMPositionCost: 5,
    JointLimitCost: 6,
    ControlLimitCost: 7,
    PeriodicStateCost: 8,
}

_INTEGRATORS = {"euler": 0, "rk4": 1}


def _threads() -> int:
    """The threads of the knots' derivatives: ``ROBOKIT_CONTROL_THREADS``, else the CPUs this process may run
    on, at most 4 (the forward pass and the Riccati sweep are sequential; more threads gain little)."""
    env = os.environ.get("ROBOKIT_CONTROL_THREADS")
    if env is not None:
        try:
            return max(1, min(64, int(env)))
        except ValueError:
            pass
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(4, cpus))


#: The threads that compute the knots' derivatives in the core (:func:`_threads`); the results do not depend
#: on it.
THREADS = _threads()


def load_core() -> tuple[Any, str]:
    """The compiled core and a sentence on its state; ``None`` when it cannot be used."""
    try:
        from robokit.control import _ddp
    except ImportError as exc:
        if importlib.util.find_spec("robokit.control._ddp") is None:
            return None, (
                "not available: not built (the install found no C++17 compiler, or the build failed); "
                "reinstall robokit with one to build it"
            )
        return None, f"not available: it does not load ({exc}); reinstall robokit to rebuild it"
    if pin.__version__ != _ddp.PINOCCHIO_VERSION:
        return None, (
            f"not used: built against Pinocchio {_ddp.PINOCCHIO_VERSION}, Pinocchio {pin.__version__} is "
            "imported; reinstall robokit to rebuild it"
        )
    if getattr(_ddp, "API_VERSION", None) != _CORE_API:
        return None, "not used: built from another robokit/control/_ddp.cpp; reinstall robokit to rebuild it"
    return _ddp, f"robokit.control._ddp, built against Pinocchio {_ddp.PINOCCHIO_VERSION}"


CORE: Any
#: Whether :func:`robokit.control.solve` can run its compiled core, as a sentence (``"robokit.control._ddp,
#: built against …"`` when it can, else why not).
COMPILED_CORE: str
CORE, COMPILED_CORE = load_core()


def uncovered(problem: ShootingProblem, solver: str) -> str | None:
    """Why the compiled core does not run ``solver`` on ``problem`` (None: it does)."""
    if solver not in COVERED_SOLVERS:
        return (
            f"the compiled core runs the solvers {', '.join(map(repr, COVERED_SOLVERS))}, not {solver!r} "
            "(DDP's second-order terms are the Python loop's)"
        )
    state = problem.state
    if not isinstance(state, MultibodyState):
        return f"the compiled core runs problems on a robot's state, not on {type(state).__name__}"
    model = state.model
    first = problem.running[0].dynamics
    seen: set[int] = set()
    for t, knot in enumerate(problem.running):
        if id(knot) in seen:
            continue
        seen.add(id(knot))
        dyn = knot.dynamics
        if type(dyn) is not ForwardDynamics:
            return f"running[{t}]: the compiled core runs ForwardDynamics, not {type(dyn).__name__}"
        if dyn.model is not model:
            return f"running[{t}]: the dynamics are on another model than the problem's state"
        assert isinstance(first, ForwardDynamics)
        if not _same_actuation(dyn.actuation, first.actuation):
            return f"running[{t}]: the compiled core runs one actuation matrix for every knot"
        why = _uncovered_costs(knot, model, f"running[{t}]")
        if why is not None:
            return why
    return _uncovered_costs(problem.terminal, model, "terminal")


def _same_actuation(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return a.shape == b.shape and bool(np.array_equal(a, b))


def _uncovered_costs(knot: Knot, model: pin.Model, where: str) -> str | None:
    for i, c in enumerate(knot.costs):
        if type(c) not in COVERED_COSTS:
            return (
                f"{where}.costs[{i}]: the compiled core does not evaluate {type(c).__name__} "
                "(the Python loop does)"
            )
        cstate = getattr(c, "state", None)
        if cstate is not None and not (isinstance(cstate, MultibodyState) and cstate.model is model):
            return f"{where}.costs[{i}] ({type(c).__name__}): its state is not the problem's robot's"
        if c.robot is not None and c.robot.model is not model:
            return f"{where}.costs[{i}] ({type(c).__name__}): on another robot than the problem's"
    return None


def _weights(c: Cost) -> np.ndarray:
    """w a ``(nr,)``: the weight times the activation weights (all ones when None)."""
    aw = c._aw
    if isinstance(aw, np.ndarray):
        return np.ascontiguousarray(aw, dtype=float)
    return np.full(c.nr, float(aw))


def _cost_data(c: Cost) -> tuple[int, int, np.ndarray, np.ndarray]:
    """(code, frame, w a, data) of a covered cost, in the layout of ``_ddp.cpp``'s ``read_cost``."""
    code = COVERED_COSTS[type(c)]
    frame = 0
    if isinstance(c, StateCost | ControlCost):
        data = c.reference
    elif isinstance(c, FrameTranslationCost):
        frame, data = c.frame_id, c.position
    elif isinstance(c, FramePlacementCost):
        frame = c.frame_id
        inv = c._inverse
        data = np.concatenate([np.asarray(inv.rotation).ravel(), np.asarray(inv.translation)])
    elif isinstance(c, FrameVelocityCost):
        frame, data = c.frame_id, c.velocity
    elif isinstance(c, CoMPositionCost):
        data = c.position
    elif isinstance(c, JointLimitCost):
        n, m = len(c._q_index), len(c._v_index)
        data = np.concatenate([[n, m], c._q_index, c._v_of_q, c._lo, c._hi, c._v_index, c._vmax])
    elif isinstance(c, ControlLimitCost):
        data = np.concatenate([c.lower, c.upper])
    else:  # PeriodicStateCost
        data = np.zeros(0)
    return code, int(frame), _weights(c), np.ascontiguousarray(data, dtype=float)


def marshal(problem: ShootingProblem) -> tuple[tuple[Any, ...], list[int], list[Any], np.ndarray | None]:
    """The problem as the core reads it: (the distinct running knots, each (Δt, integrator, lower | None,
    upper | None, costs); the knot of each t; the terminal costs; the actuation matrix S or None). The problem
    must be covered (:func:`uncovered`)."""
    slots: dict[int, int] = {}
    knots: list[Any] = []
    index = []
    done: dict[int, tuple[int, int, np.ndarray, np.ndarray]] = {}  # the costs shared by several knots

    def data(c: Cost) -> tuple[int, int, np.ndarray, np.ndarray]:
        d = done.get(id(c))
        if d is None:
            d = done[id(c)] = _cost_data(c)
        return d

    for knot in problem.running:
        slot = slots.get(id(knot))
        if slot is None:
            slot = slots[id(knot)] = len(knots)
            dyn = knot.dynamics
            assert isinstance(dyn, ForwardDynamics)
            lo, hi = (None, None) if knot.bounds is None else knot.bounds
            knots.append(
                (
                    float(dyn.dt),
                    _INTEGRATORS[dyn.integrator],
                    None if lo is None else np.ascontiguousarray(lo, dtype=float),
                    None if hi is None else np.ascontiguousarray(hi, dtype=float),
                    [data(c) for c in knot.costs],
                )
            )
        index.append(slot)
    terminal = [data(c) for c in problem.terminal.costs]
    dyn0 = problem.running[0].dynamics
    assert isinstance(dyn0, ForwardDynamics)
    S = None if dyn0.actuation is None else np.ascontiguousarray(dyn0.actuation, dtype=float)
    return tuple(knots), index, terminal, S


def _reason(code: int, options: SolverOptions, solver: str) -> str:
    """The Python loop's sentence for the core's reason ``code``."""
    hi = options.max_regularization
    single = solver == "ilqr"  # single shooting: the guess is the rollout of its controls
    what = "the rollout of the initial controls" if single else "the initial guess"
    return (
        "converged",
        "max_iterations",
        "time_limit",
        f"regularization above {hi:g} (Q_uu not positive definite)",
        f"regularization above {hi:g} (no step decreases the cost)",
        f"{what} diverges (non-finite cost): give a better init"
        + (", or use fddp, which needs no rollout" if single else ""),
    )[code]


_HISTORY = ("cost", "step", "regularization", "feasibility", "stop")


def compiled_solve(
    problem: ShootingProblem,
    solver: str,
    options: SolverOptions,
    xs: np.ndarray,
    us: np.ndarray,
    callback: Any = None,
) -> OCPResult:
    """:meth:`robokit.control.ddp.Solver.solve` by the compiled core, from the guess (xs, us) (checked, as
    :func:`robokit.control.solve.initial_guess` gives it); the problem must be covered (:func:`uncovered`)."""
    start = time.perf_counter()
    P, o = problem, options
    knots, index, terminal, S = marshal(P)
    settings = (
        int(o.max_iterations),
        float(o.tolerance),
        float(o.regularization),
        float(o.min_regularization),
        float(o.max_regularization),
        float(o.regularization_factor),
        float(o.accept),
        float(o.small_step),
        math.inf if o.time_limit is None else float(o.time_limit),
        THREADS if o.threads is None else int(o.threads),
    )
    xs_out = np.array(xs, dtype=float, order="C")
    us_out = np.array(us, dtype=float, order="C")
    gains = np.zeros((P.horizon, P.nu, P.ndx))
    report = None
    if callback is not None:

        def report(iterations: int, cost: float) -> None:
            callback(iterations, xs_out.copy(), us_out.copy(), cost)

    state = P.state
    assert isinstance(state, MultibodyState)
    cost, iterations, converged, reason, feasibility, history = CORE.solve(
        state.model,
        knots,
        index,
        terminal,
        S,
        np.ascontiguousarray(P.x0, dtype=float),
        settings,
        np.asarray(o.line_search, dtype=float),
        COVERED_SOLVERS[solver],
        xs_out,
        us_out,
        gains,
        report,
    )
    rows = np.frombuffer(history, dtype=float).reshape(-1, len(_HISTORY))
    return OCPResult(
        xs=xs_out,
        us=us_out,
        cost=float(cost),
        iterations=int(iterations),
        converged=bool(converged),
        reason=_reason(reason, o, solver),
        gains=gains,
        feasibility=float(feasibility),
        history={key: rows[:, i] for i, key in enumerate(_HISTORY)},
        time_s=time.perf_counter() - start,
        solver=solver,
    )


def dispatch(
    problem: ShootingProblem,
    solver: str,
    options: SolverOptions,
    xs: np.ndarray,
    us: np.ndarray,
    callback: Any,
    backend: str,
) -> OCPResult | None:
    """The solve by the compiled core for ``backend`` (``"compiled"``, or ``"auto"`` where the core is loaded and
    covers the problem), None for the Python loop.

    Raises:
        InvalidArgument: ``backend="compiled"`` where the core is not loaded or does not cover the problem.
    """
    if backend == "python":
        return None
    why = uncovered(problem, solver)
    if why is None and CORE is None:
        why = f"robokit.control._ddp is {COMPILED_CORE}"
    if why is not None:
        if backend == "compiled":
            raise InvalidArgument(f"backend='compiled': {why}")
        return None
    return compiled_solve(problem, solver, options, xs, us, callback)
