"""Inverse kinematics of §4.1: the configuration closest to a target, within the joint limits.

Problem (4.1.1) as a weighted least-squares problem on the configuration manifold Q,

    min_{q ∈ Q, q_lo ≤ q ≤ q_hi}  F(q) = ½ ‖r(q)‖²,   r = W e(q),  W = diag(w),

with e and its Jacobian J = ∂e/∂q those of a task of :mod:`robokit.ik.tasks` (the only definition of them):
a pose target is a :class:`FrameTask` (e = log₆(M*⁻¹M), or the decoupled [R*ᵀ(p − p*); log₃(R*ᵀR)] when
some weights are zero, so that a zero weight frees exactly that axis), a point a :class:`PositionTask`
(e = p − p*), a rotation an :class:`OrientationTask` (e = log₃(R*ᵀR)).

Resolution: damped Gauss–Newton (Levenberg–Marquardt) kept inside the joint limits, one start at a time
(:class:`robokit.ik.levenberg_marquardt.LevenbergMarquardt`, where the loop and its box step are written
out); the restarts, the budgets and the refinement of the best configuration are :mod:`robokit.ik.search`'s;
joint limits as :mod:`robokit.ik.limits` defines them.

Two backends run this search: the Python loop, and the compiled core (:mod:`robokit.ik._compiled`,
``_lm.cpp``), an accelerator of the same algorithm on the same Pinocchio functions, built at install time
when a C++ compiler is found. They are tested on outcomes (success, limits, accuracy), not step for step:
their restarts are drawn by different generators. ``IKOptions.backend`` chooses ("auto": the compiled one
when it is available); :data:`COMPILED_CORE` says whether it is, and why not.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import DimensionError, InvalidArgument, InvalidInput
from robokit.ik import _compiled, search
from robokit.ik._compiled import COMPILED_CORE
from robokit.ik.configuration import Configuration
from robokit.ik.levenberg_marquardt import FrameTasks, LevenbergMarquardt
from robokit.ik.limits import joint_limits
from robokit.ik.search import CONVERGED, ITERATION_BUDGET, NO_PROGRESS, REASONS, TIME_BUDGET
from robokit.ik.tasks import FrameTask, OrientationTask, PositionTask
from robokit.ik.tasks.base import target_first
from robokit.optimization import BOX_QP_METHODS
from robokit.results import IKResult
from robokit.robot import Robot

__all__ = [
    "BACKENDS",
    "BOX_SOLVERS",
    "COMPILED_CORE",
    "CONVERGED",
    "ITERATION_BUDGET",
    "NO_PROGRESS",
    "REASONS",
    "TARGET_KINDS",
    "TIME_BUDGET",
    "IKOptions",
    "IKResult",
    "solve",
]

#: Kinds of target: a pin.SE3 or 4×4 matrix, a point (3,), a rotation matrix (3, 3).
TARGET_KINDS = ("pose", "position", "orientation")
#: Solvers of the box-constrained step (:func:`robokit.optimization.box_qp`).
BOX_SOLVERS = BOX_QP_METHODS
#: Implementations of the search: the compiled core when it is available (else Python), or either one.
BACKENDS = ("auto", "compiled", "python")

_perf_counter = time.perf_counter
_integrate = pin.integrate

#: The kind of target of each shape.
_KINDS = {(4, 4): "pose", (3,): "position", (3, 3): "orientation"}


@dataclass(frozen=True)
class IKOptions:
    """Tolerances, weights and budgets of :func:`solve` (validated on construction).

    Attributes:
        position_tolerance: success needs the position error ≤ this [m].
        rotation_tolerance: success needs the rotation error ≤ this [rad].
        weights: per-axis weights w ≥ 0 of the error, (6,) [linear; angular] for a pose, (3,) for a position
            or an orientation; ``None`` means all ones. A zero weight frees the axis (it is then ignored by
            the tolerances too); axes are those of e (pose and orientation: the target frame's; position:
            the world's).
        max_iterations: iteration budget over all starts (one iteration = one trial step); when no start
            has converged, the last min(100, max_iterations // 4) refine the best configuration.
        max_restarts: random restarts allowed after the first start.
        max_iterations_per_start: a start that has not converged after this many iterations is abandoned.
        time_budget: wall-clock budget [s], ``None`` for none (then the result does not depend on the
            machine's speed).
        damping: initial λ₀ relative to the mean of diag(J_rᵀ J_r).
        box_solver: ``"active_set"`` (exact primal active set, the default: fastest here) or ``"proxqp"``
            (ProxSuite's dense QP with box constraints; Python loop only).
        backend: ``"auto"`` (the compiled core when :data:`COMPILED_CORE` says it is available and the box
            solver is the active set, else the Python loop), ``"compiled"`` (the compiled core, an error when
            it cannot be used) or ``"python"``.

    Raises:
        InvalidArgument: a value of the wrong type, out of range, an unknown box solver or backend, or the
            compiled backend with ``box_solver="proxqp"``. NonFiniteInput: NaN or inf.
    """

    position_tolerance: float = 1e-4
    rotation_tolerance: float = 1e-3
    weights: tuple[float, ...] | None = None
    max_iterations: int = 1000
    max_restarts: int = 100
    max_iterations_per_start: int = 60
    time_budget: float | None = None
    damping: float = 1e-2
    box_solver: str = "active_set"
    backend: str = "auto"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("position_tolerance", "rotation_tolerance", "damping"):
            set_(self, name, _validate.scalar(getattr(self, name), f"IKOptions.{name}", positive=True))
        for name in ("max_iterations", "max_iterations_per_start"):
            set_(self, name, _validate.integer(getattr(self, name), f"IKOptions.{name}", minimum=1))
        set_(self, "max_restarts", _validate.integer(self.max_restarts, "IKOptions.max_restarts", minimum=0))
        if self.time_budget is not None:
            set_(
                self,
                "time_budget",
                _validate.scalar(self.time_budget, "IKOptions.time_budget", positive=True),
            )
        _validate.choice(self.box_solver, BOX_SOLVERS, "IKOptions.box_solver")
        _validate.choice(self.backend, BACKENDS, "IKOptions.backend")
        if self.backend == "compiled" and self.box_solver != "active_set":
            raise InvalidArgument(
                "IKOptions: the compiled backend solves the box step with the active set only; use "
                "backend='python' with box_solver='proxqp'"
            )
        if self.weights is not None:
            set_(self, "weights", _weights(self.weights))


def _weights(weights: Any) -> tuple[float, ...]:
    size = np.shape(weights)[0] if np.ndim(weights) == 1 else 6
    if size not in (3, 6):
        raise InvalidArgument(f"IKOptions.weights: expected 3 or 6 numbers, received {weights!r}")
    try:
        w = _validate.vector(weights, size, "IKOptions.weights")
    except InvalidInput as exc:  # not numbers, not finite, not a vector of 3 or 6
        raise InvalidArgument(
            f"IKOptions.weights: expected 3 or 6 finite numbers, received {weights!r}"
        ) from exc
    if np.any(w < 0.0) or not np.any(w > 0.0):
        raise InvalidArgument(f"IKOptions.weights: expected weights ≥ 0, not all zero, received {w.tolist()}")
    return tuple(w.tolist())


_DEFAULT_OPTIONS = IKOptions()


def solve(
    robot: Robot,
    target: Any,
    frame: str | int,
    *,
    q0: Any = None,
    rng: np.random.Generator | int | None = 0,
    options: IKOptions | None = None,
) -> IKResult:
    """A configuration q within the joint limits that puts ``frame`` on ``target`` (§4.1, eq. 4.1.1).

    Args:
        robot: the robot (``robot.data`` is used as workspace).
        target: a ``pin.SE3`` or 4×4 homogeneous matrix (full pose), a point ``(3,)`` [m] in the world
            (position only), or a rotation matrix ``(3, 3)`` (orientation only).
        frame: frame name or index.
        q0: first start, shape ``(nq,)``; ``None`` starts from ``robot.q0``. A start outside the limits is
            brought inside first: revolute joints by multiples of 2π when that is enough, other bounded
            coordinates clipped.
        rng: seed (int ≥ 0) or numpy Generator of the random restarts; default seed 0: the same call on the
            same backend gives the same result when no time budget is set; ``None`` draws fresh entropy.
            Restarts are uniform within the limits on robots whose coordinates are all bounded on both sides
            (Python loop: ``np.random.default_rng(rng)``; compiled core: std::mt19937_64 seeded by the seed,
            or one draw of a Generator), else ``robot.random_configuration`` from
            ``np.random.default_rng(rng)``.
        options: :class:`IKOptions` (tolerances, weights, budgets).

    Returns:
        :class:`IKResult`. An unreachable target is not an error: ``success=False`` and ``q`` the closest
        configuration found over all starts (refined to a local minimum when the budget allows).
        ``robot.data`` is the solver's workspace: afterwards it holds the kinematics of the last trial step,
        not necessarily those of ``result.q``.

    Raises:
        InvalidArgument: ``robot`` is not a Robot, ``options`` is not an IKOptions, the weights do not
            match the kind of target, a frame name where the target goes, or ``rng`` is not a seed, a
            Generator or None. FrameNotFound: unknown frame. DimensionError, NonFiniteInput, NotARotation,
            InvalidConfiguration: a malformed target or q0.
    """
    t_start = _perf_counter()
    if not isinstance(robot, Robot):
        _validate._not_a_robot(robot)
    if options is None:
        options = _DEFAULT_OPTIONS
    elif not isinstance(options, IKOptions):
        raise InvalidArgument(f"options: expected an IKOptions, received {type(options).__name__}")
    fid = robot.frame_id(frame)  # FrameNotFound before anything else
    kind, target = _target(target, options.weights)
    seed = search.seed(rng)  # checks rng
    q_start = robot.q0 if q0 is None else _validate.configuration(robot, q0, "q0")
    limits = joint_limits(robot)
    q = limits.project(q_start)
    time_left = math.inf if options.time_budget is None else t_start + options.time_budget - _perf_counter()
    if robot.model.nv == 0:  # nothing to move: the start is the answer
        pe, re = _task(kind, target, frame, options.weights).measure(Configuration(robot, q, check=False))
        converged = not pe > options.position_tolerance and not re > options.rotation_tolerance
        q, it, restarts, reason, backend = q.copy(), 0, 0, CONVERGED if converged else NO_PROGRESS, "python"
    elif _compiled_backend(options):
        # the core is given the task's data, not the task: building the task costs a good part of a solve
        settings = search.settings(options, time_left=time_left, seed=seed)
        q, pe, re, it, restarts, reason = _compiled.compiled_search(
            robot, limits, fid, kind, target, options.weights, q, rng, settings
        )
        backend = "compiled"
    else:
        settings = search.settings(options, time_left=time_left)
        task = _task(kind, target, frame, options.weights)
        lm = LevenbergMarquardt(robot, task, limits, settings, options.box_solver)
        draw = search.restart_sampler(limits, robot, rng)
        answer, restarts, reason = search.multistart(lm.run, q, draw, settings)
        q, pe, re, it = np.array(answer.q), answer.position_error, answer.rotation_error, answer.iterations
        backend = "python"
    return IKResult(
        success=reason == CONVERGED and limits.within(q) and _validate.all_finite(q),
        q=q,
        position_error=pe,
        rotation_error=re,
        iterations=it,
        restarts=restarts,
        reason=reason,
        time_s=_perf_counter() - t_start,
        kind=kind,
        backend=backend,
    )


def _target(target: Any, weights: tuple[float, ...] | None) -> tuple[str, Any]:
    """The kind of ``target`` and the target checked as its task checks it (a pin.SE3, a (3,) point or a 3×3
    rotation); ``weights`` must match the kind."""
    if isinstance(target, pin.SE3):
        shape: tuple[int, ...] = (4, 4)
    else:
        target_first("solve", target, "solve(robot, target, frame, *, …)")
        try:
            shape = np.shape(target)
        except ValueError:  # a ragged sequence
            shape = (-1,)
    kind = _KINDS.get(shape)
    if kind is None:
        err = DimensionError("target", (4, 4), shape)
        err.args = (
            "target: expected a pin.SE3 or a 4×4 homogeneous matrix (pose), a (3,) point (position) or a 3×3 "
            f"rotation matrix (orientation), received shape {shape}",
        )
        raise err
    m = 6 if kind == "pose" else 3
    if weights is not None and len(weights) != m:
        raise InvalidArgument(
            f"IKOptions.weights: a {kind} target takes {m} weights{' [linear; angular]' if m == 6 else ''}, "
            f"received {len(weights)}"
        )
    if kind == "pose":
        return kind, _validate.se3(target, "target")
    if kind == "position":
        return kind, _validate.vector(target, 3, "target")
    return kind, _validate.rotation(target, "target")


def _task(kind: str, target: Any, frame: str | int, weights: tuple[float, ...] | None) -> FrameTasks:
    """The frame task of a target of that kind, with ``weights``."""
    if kind == "pose":
        return FrameTask(target, frame, weights=weights)
    if kind == "position":
        return PositionTask(target, frame, weights=weights)
    return OrientationTask(target, frame, weights=weights)


def _compiled_backend(options: IKOptions) -> bool:
    """Whether the search runs in the compiled core (``IKOptions.backend``)."""
    if options.backend == "python":
        return False
    if _compiled.CORE is None:
        if options.backend == "compiled":
            raise InvalidArgument(
                f"IKOptions.backend='compiled': the compiled core is {_compiled.COMPILED_CORE}"
            )
        return False
    return options.box_solver == "active_set"
