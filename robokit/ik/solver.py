"""Inverse kinematics of §4.1: the configuration closest to a target, within the joint limits.

Problem (4.1.1) as a weighted least-squares problem on the configuration manifold Q,

    min_{q ∈ Q, q_lo ≤ q ≤ q_hi}  F(q) = ½ ‖r(q)‖²,   r = W e(q),  W = diag(w),

with e and its Jacobian J = ∂e/∂q those of a task of :mod:`robokit.ik.tasks` (the only definition of them):
a pose target is a :class:`FrameTask` (e = log₆(M*⁻¹M), or the decoupled [R*ᵀ(p − p*); log₃(R*ᵀR)] when
some weights are zero, so that a zero weight frees exactly that axis), a point a :class:`PositionTask`
(e = p − p*), a rotation an :class:`OrientationTask` (e = log₃(R*ᵀR)).

Resolution (:class:`_LevenbergMarquardt`): the Gauss–Newton step of §4.1, p* = −J⁺f with f = r, damped
into Levenberg–Marquardt and kept inside the joint limits,

    δ = argmin_δ ½‖r + J_r δ‖² + ½ λ ‖δ‖²   s.t.   q_lo − q ≤ δ ≤ q_hi − q   (bounded coordinates),
    q ← q ⊕ δ = pin.integrate(model, q, δ),          J_r = W J.

Without active bounds δ = −J_rᵀ (J_r J_rᵀ + λI)⁻¹ r (one m×m Cholesky solve, m = 6 or 3). When that step
leaves the box, bounded revolute coordinates that left their range are first moved by ∓2π when that lands
inside it (same angle, same placement: the Panda's ±2.9 rad joints pass their 0.48 rad gap this way);
otherwise the box QP is solved exactly (:func:`robokit.optimization.box_qp`, H = J_rᵀJ_r + λI, g = J_rᵀr).
λ follows the gain ratio ρ = (F(q) − F(q ⊕ δ)) / (predicted decrease): accepted steps (ρ > 0) scale λ by
max(1/3, 1 − (2ρ − 1)³), rejected ones by a growing factor 2, 4, 8, … (Nielsen's schedule). A start ends
when the tolerances hold, when an accepted step lowers F by less than 10 % (a local minimum, usually
against the limits, or a slow crawl near a singularity), when no descent step exists, or after
``max_iterations_per_start``; the restarts, the budgets and the refinement of the best configuration are
:mod:`robokit.ik.search`'s. Joint limits as :mod:`robokit.ik.limits` defines them.

Two backends run this search: the Python loop below, and the compiled core (:mod:`robokit.ik._compiled`,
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
from scipy.linalg.lapack import dposv

from robokit import _validate
from robokit.errors import DimensionError, InvalidArgument, InvalidInput
from robokit.ik import _compiled, search
from robokit.ik._compiled import COMPILED_CORE
from robokit.ik.configuration import Configuration
from robokit.ik.limits import JointLimits, joint_limits
from robokit.ik.search import CONVERGED, ITERATION_BUDGET, NO_PROGRESS, REASONS, TIME_BUDGET, Settings, Start
from robokit.ik.tasks import FrameTask, OrientationTask, PositionTask
from robokit.ik.tasks.base import target_first
from robokit.optimization import BOX_QP_METHODS, active_set, box_qp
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

#: A frame task of solve(): what a target and the weights make.
FrameTasks = FrameTask | PositionTask | OrientationTask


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
        lm = _LevenbergMarquardt(robot, task, limits, settings, options.box_solver)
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


#: The coordinates the last box step left at a bound: (v indices of the free ones, of the held ones, side of
#: each held one: −1 lower, +1 upper), or None.
Held = tuple[np.ndarray, np.ndarray, np.ndarray] | None


class _LevenbergMarquardt:
    """One start of the search, in Python: Levenberg–Marquardt on r = W e(q), J_r = W J(q) of the task, with
    e, J and the measured errors from the task on a :class:`Configuration` (kinematics once per q)."""

    def __init__(
        self, robot: Robot, task: FrameTasks, limits: JointLimits, settings: Settings, box_solver: str
    ) -> None:
        self.model, self.task, self.limits, self.settings = robot.model, task, limits, settings
        self.robot, self.box_solver = robot, box_solver
        w = task.weights
        self.w, self.w_rows = w, None if w is None else w[:, None]
        self.deadline = _perf_counter() + settings.time_budget
        self.eye = {k: np.eye(k) for k in {3, 6, robot.model.nv}}

    def evaluate(self, q: np.ndarray) -> tuple[Configuration, np.ndarray]:
        """(configuration, r = W e) at q."""
        configuration = Configuration(self.robot, q, check=False)
        e = self.task.compute_error(configuration)
        return configuration, (e if self.w is None else self.w * e)

    def jacobian(self, configuration: Configuration) -> np.ndarray:
        """J_r = W ∂e/∂q."""
        J = self.task.compute_jacobian(configuration)
        return J if self.w_rows is None else self.w_rows * J

    def integrate(self, q: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """q ⊕ δ (``pin.integrate``; q + δ when every joint is a vector space)."""
        return q + delta if self.limits.vector_space else _integrate(self.model, q, delta)

    def step(
        self, q: np.ndarray, r: np.ndarray, F: float, J: np.ndarray, JJ: np.ndarray, lam: float, held: Held
    ) -> tuple[np.ndarray, float, Held] | None:
        """The damped step within the limits from q (r, F = ½‖r‖², J = J_r there, JJ = JJᵀ when J has no more
        rows than columns, else JᵀJ): (q ⊕ δ, the predicted decrease F − ½‖r + J δ‖², the coordinates it
        holds at a bound), or None when the damped normal equations cannot be factorised.

        The unconstrained step when it stays in the box (after wrapping revolute coordinates by ∓2π where
        that repairs it); else the step with the coordinates that the last box step held at a bound kept
        there, when that is the box QP's solution (:meth:`held_step`); else the box QP's solution."""
        m, nv = J.shape
        if m <= nv:  # δ = −Jᵀ(JJᵀ + λI)⁻¹r: an m×m system; r + Jδ = λy
            _, y, info = dposv(JJ + lam * self.eye[m], r)
            delta = -np.dot(y, J)
            predicted = F - 0.5 * lam * lam * float(y.dot(y))
        else:  # δ = −(JᵀJ + λI)⁻¹Jᵀr
            g = np.dot(r, J)
            _, y, info = dposv(JJ + lam * self.eye[nv], g)
            delta = -y
            predicted = 0.5 * (float(y.dot(g)) + lam * float(y.dot(y)))
        if info != 0:
            return None
        qn = self.integrate(q, delta)
        limits = self.limits
        new_held: Held = None
        if limits.bq and limits.outside_box(qn) and not limits.wrap_into_box(qn):
            trial = self.held_step(q, r, F, J, lam, held) if held is not None and m <= nv else None
            if trial is not None:
                (qn, predicted), new_held = trial, held
            else:
                qn, predicted, new_held = self.box_step(q, r, J, lam, delta)
        limits.wrap(qn)
        return qn, predicted, new_held

    def held_step(
        self, q: np.ndarray, r: np.ndarray, F: float, J: np.ndarray, lam: float, held: tuple[np.ndarray, ...]
    ) -> tuple[np.ndarray, float] | None:
        """The step with the ``held`` coordinates kept at their bound (δ = 0 there), δ_F = −J_Fᵀ(J_F J_Fᵀ + λI)⁻¹r
        on the free ones, when it is the box QP's solution: it stays in the box, and the held coordinates'
        gradient λ J_pᵀ y still pushes them outwards (KKT). (q ⊕ δ, predicted decrease) or None."""
        free, fixed, side = held
        JF = J[:, free]
        _, y, info = dposv(np.dot(JF, JF.T) + lam * self.eye[J.shape[0]], r)
        if info != 0 or float((side * np.dot(y, J[:, fixed])).max()) > 0.0:
            return None
        delta = np.zeros(J.shape[1])
        delta[free] = -np.dot(y, JF)
        qn = self.integrate(q, delta)
        if self.limits.outside_box(qn):
            return None
        return qn, F - 0.5 * lam * lam * float(y.dot(y))

    def box_step(
        self, q: np.ndarray, r: np.ndarray, J: np.ndarray, lam: float, unconstrained: np.ndarray
    ) -> tuple[np.ndarray, float, Held]:
        """The box QP's step from q (:func:`robokit.optimization.box_qp`, H = JᵀJ + λI, g = Jᵀr, whose
        unconstrained minimiser is the step ``unconstrained``): (q ⊕ δ, predicted decrease, the coordinates
        it holds at a bound when some are free too)."""
        nv = J.shape[1]
        lower, upper = self.limits.step_bounds(q)
        H = np.dot(J.T, J) + lam * self.eye[nv]
        if self.box_solver == "active_set":  # the exact box QP from H⁻¹ and the unconstrained minimiser
            delta = active_set(dposv(H, self.eye[nv])[1], unconstrained, lower, upper)
        else:
            delta = box_qp(H, np.dot(r, J), lower, upper, method=self.box_solver)
        qn = self.integrate(q, delta)
        self.limits.clip(qn)  # exact, whatever the rounding
        at_lower, at_upper = delta <= lower, delta >= upper
        fixed = np.flatnonzero(at_lower | at_upper)
        held: Held = None
        if 0 < fixed.size < nv:
            held = (np.flatnonzero(~(at_lower | at_upper)), fixed, np.where(at_upper[fixed], 1.0, -1.0))
        Jd = np.dot(J, delta)
        return qn, -float(r.dot(Jd)) - 0.5 * float(Jd.dot(Jd)), held

    def run(self, q: np.ndarray, it: int, limit: int, per_start: float, detect_stall: bool) -> Start:
        """Levenberg–Marquardt from q until the tolerances hold or the start ends (see the module)."""
        S = self.settings
        measure = self.task.measure
        timed = math.isfinite(self.deadline)
        configuration, r = self.evaluate(q)
        pe, re = measure(configuration)
        F = 0.5 * float(r.dot(r))
        lam0 = lam = nu = 0.0
        run_it = slow = 0
        held: Held = None
        while True:
            # NaN (an error the task does not measure) passes; F is finite unless q is not
            if not pe > S.position_tolerance and not re > S.rotation_tolerance and math.isfinite(F):
                return Start(q, pe, re, F, it, search.START_CONVERGED)
            J = self.jacobian(configuration)
            JJ = np.dot(J, J.T) if J.shape[0] <= J.shape[1] else np.dot(J.T, J)
            if lam0 == 0.0:  # λ₀ relative to the mean of diag(JᵀJ) (the trace of JJᵀ and of JᵀJ)
                lam = lam0 = S.damping * max(float(JJ.trace()) / J.shape[1], 1e-12)
            nu = 2.0
            while True:  # trial steps, λ growing, until one lowers F
                if it >= limit:
                    return Start(q, pe, re, F, it, search.OUT_OF_ITERATIONS)
                if timed and _perf_counter() > self.deadline:
                    return Start(q, pe, re, F, it, search.OUT_OF_TIME)
                it += 1
                run_it += 1
                trial = self.step(q, r, F, J, JJ, lam, held)
                if trial is not None:
                    qn, predicted, held_n = trial
                    configuration_n, rn = self.evaluate(qn)
                    Fn = 0.5 * float(rn.dot(rn))
                    if predicted > 0.0 and Fn < F:  # accepted: gain ratio ρ > 0
                        rho = (F - Fn) / predicted
                        lam = max(lam * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), S.damping_floor * lam0)
                        slow = slow + 1 if F - Fn < S.stall_decrease * F else 0
                        q, configuration, r, F, held = qn, configuration_n, rn, Fn, held_n
                        pe, re = measure(configuration)
                        break
                    if predicted <= S.descent_floor * F:  # no descent direction within the box
                        return Start(q, pe, re, F, it, search.STALLED)
                lam *= nu
                nu *= 2.0
                if lam > S.damping_ceiling * lam0:
                    return Start(q, pe, re, F, it, search.STALLED)
            if detect_stall and slow >= S.stall_steps:
                return Start(q, pe, re, F, it, search.STALLED)
            if run_it >= per_start:
                return Start(q, pe, re, F, it, search.START_CAP)
