"""Inverse kinematics of §4.1: the configuration closest to a target, within the joint limits.

Problem (4.1.1) as a weighted least-squares problem on the configuration manifold Q,

    min_{q ∈ Q, q_lo ≤ q ≤ q_hi}  F(q) = ½ ‖W e(q)‖²,   W = diag(w),

with the error e of the kind of target (conventions of Chapter 4, [linear; angular]):

    pose          e = log₆(M*⁻¹ ⁰M_f(q)) ∈ ℝ⁶ (target axes),      J_e = Jlog₆(M*⁻¹ ⁰M_f) · ᶠJ(q)  (LOCAL)
    position      e = p_f(q) − p* ∈ ℝ³ (world axes),               J_e = rows 0:3 of the LOCAL_WORLD_ALIGNED J
    orientation   e = log₃(R*ᵀ R_f(q)) ∈ ℝ³,                       J_e = Jlog₃(R*ᵀ R_f) · rows 3:6 of ᶠJ(q)

A pose whose weights free some axes uses the decoupled error [R*ᵀ(p_f − p*); log₃(R*ᵀR_f)] instead of log₆
(whose linear part mixes the rotation into the translation), so that a zero weight frees exactly that axis.

Resolution: the Gauss–Newton step of §4.1 (p* = −J⁺ f, q ← q ⊕ α p) damped into Levenberg–Marquardt,

    δ = argmin_δ ½‖r + J_r δ‖² + ½ λ ‖δ‖²   s.t.   q_lo − q ≤ δ ≤ q_hi − q   (bounded coordinates),
    q ← q ⊕ δ = pin.integrate(model, q, δ),          r = W e,  J_r = W J_e.

Without active bounds δ = −J_rᵀ (J_r J_rᵀ + λI)⁻¹ r: one 6×6 (3×3) Cholesky solve, well conditioned for a
redundant arm. When that step leaves the box, (i) bounded revolute coordinates that left their range are
moved by ∓2π when that lands inside it (same angle, same placement: the Panda's ±2.9 rad joints pass their
0.48 rad gap this way); else (ii) the coordinates the previous box step left at a limit are held there
(δ = 0) and the step of the others is kept if it stays in the box and the held multipliers still push
outwards — then it is the box QP's solution; else (iii) the box QP is solved exactly by an active-set
method on H⁻¹ (default, :func:`_box_active_set`) or by ProxSuite. λ follows the gain ratio
ρ = (F(q) − F(q ⊕ δ)) / (predicted decrease): accepted steps (ρ > 0) scale λ by max(1/3, 1 − (2ρ − 1)³),
rejected ones by a growing factor 2, 4, 8, … (Nielsen's schedule).

A start is abandoned when an accepted step lowers F by less than 10 % (a local minimum, usually against
the limits, or a slow crawl near a singularity), when no descent step exists, or after
``max_iterations_per_start``; the next start is a random configuration from ``rng``. The best
configuration over all starts is kept, and when no start converges it is refined to a local minimum with
the last iterations of the budget.

Joint limits: coordinates of joints with nq = nv and finite limits (|limit| < 1e10: hand-built models carry
±DBL_MAX for none) stay in [lower, upper] in every iterate (for them q ⊕ δ = q + δ); revolute joints whose
range is at least 2π (the UR5's ±2π) are not bounded but wrapped by multiples of 2π into their range;
continuous (unit-complex) joints, free-flyers and spherical joints have no position limits, and neither do
the coordinates of a composite joint with nq ≠ nv (a composite holding a spherical joint): those limits are
neither enforced nor checked by ``IKResult.success``.

Two implementations of this search take the same steps: the Python one written out below (``_python_run``
and ``_search``), and its line-by-line port to C++ on the same Pinocchio algorithms, :mod:`robokit.ik._lm`
(``_lm.cpp``), built at install time when a C++ compiler is found; both draw the same restarts
(:func:`_restarts`), and they agree on success and reason. Their iteration counts can differ where a start
ends on a threshold (the 10 % stall test, the λ ceiling) by rounding: measured in 4 % of the failed solves
of a sweep of 11 700, and in 1 of 60 reachable ones. ``IKOptions.backend`` chooses ("auto": the compiled one
when it is available); :data:`COMPILED_CORE` says whether it is, and why not.
"""

from __future__ import annotations

import importlib.util
import math
import operator
import secrets
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from proxsuite import proxqp
from scipy.linalg.lapack import dposv

from robokit import _validate
from robokit.errors import DimensionError, InvalidArgument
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

#: Reasons for stopping (``IKResult.reason``).
CONVERGED = "converged"
ITERATION_BUDGET = "iteration budget"
TIME_BUDGET = "time budget"
NO_PROGRESS = "no progress"
REASONS = (CONVERGED, ITERATION_BUDGET, TIME_BUDGET, NO_PROGRESS)

#: Kinds of target: a pin.SE3 or 4×4 matrix, a point (3,), a rotation matrix (3, 3).
TARGET_KINDS = ("pose", "position", "orientation")

#: Solvers of the box-constrained step: robokit's primal active set, or a ProxSuite dense box QP.
BOX_SOLVERS = ("active_set", "proxqp")

#: Implementations of the search: the compiled core when it is available (else Python), or either one.
BACKENDS = ("auto", "compiled", "python")


#: The interface version of robokit/ik/_lm.cpp that this module calls.
_CORE_API = 3


def _load_core() -> tuple[Any, str]:
    """The compiled core and a sentence on its state; ``None`` when it cannot be used."""
    try:
        from robokit.ik import _lm
    except ImportError as exc:
        if importlib.util.find_spec("robokit.ik._lm") is None:
            return None, (
                "not available: not built (the install found no C++17 compiler, or the build failed); "
                "reinstall robokit with one to build it"
            )
        return None, f"not available: it does not load ({exc}); reinstall robokit to rebuild it"
    if pin.__version__ != _lm.PINOCCHIO_VERSION:
        return None, (
            f"not used: built against Pinocchio {_lm.PINOCCHIO_VERSION}, Pinocchio {pin.__version__} is "
            "imported; reinstall robokit to rebuild it"
        )
    if getattr(_lm, "API_VERSION", None) != _CORE_API:
        return None, "not used: built from an older robokit/ik/_lm.cpp; reinstall robokit to rebuild it"
    return _lm, f"robokit.ik._lm, built against Pinocchio {_lm.PINOCCHIO_VERSION}"


_CORE: Any
#: Whether :func:`solve` can run its compiled core, as a sentence (``"robokit.ik._lm, built against …"``
#: when it can, else why not).
COMPILED_CORE: str
_CORE, COMPILED_CORE = _load_core()

_TWO_PI = 2.0 * math.pi
#: Bound used for the unbounded side of a coordinate limited on one side only.
_BIG = 1e20
#: A start stalls after this many accepted steps in a row that each lower F by less than this fraction
#: (chosen by measurement on the Panda, UR5 and Talos-arm problem sets: fewest iterations on average).
_STALL_STEPS = 1
_STALL_DECREASE = 0.1
#: λ / λ₀ above which no descent step exists at this configuration (a stationary point).
_DAMPING_CEILING = 1e8
#: Smallest λ relative to λ₀ (keeps the normal equations, and H⁻¹ in the box QP, well conditioned).
_DAMPING_FLOOR = 1e-6
#: Iterations kept at the end of the budget to refine the best configuration found.
_POLISH_ITERATIONS = 100

_forward_kinematics = pin.forwardKinematics
_update_frame_placement = pin.updateFramePlacement
_frame_jacobian = pin.computeFrameJacobian
_integrate = pin.integrate
_log6 = pin.log6
_log3 = pin.log3
_jlog6 = pin.Jlog6
_jlog3 = pin.Jlog3
_LOCAL = pin.LOCAL
_LOCAL_WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED
_perf_counter = time.perf_counter


# -- options and result ------------------------------------------------------------------------------------


def _option_number(value: Any, name: str, *, positive: bool = True, integer: bool = False) -> Any:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, np.integer) if integer else (int, float, np.integer, np.floating)
    ):
        kind = "an integer" if integer else "a real number"
        raise InvalidArgument(f"IKOptions.{name}: expected {kind}, received {value!r}")
    if integer:
        number: Any = int(value)
        if number < (1 if positive else 0):
            raise InvalidArgument(
                f"IKOptions.{name}: expected an integer ≥ {int(positive)}, received {number}"
            )
        return number
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        raise InvalidArgument(f"IKOptions.{name}: expected a finite number > 0, received {number}")
    return number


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
        box_solver: ``"active_set"`` (robokit's exact primal active set, the default: fastest here) or
            ``"proxqp"`` (ProxSuite's dense QP with box constraints, reused across iterations; Python loop
            only).
        backend: ``"auto"`` (the compiled core when :data:`COMPILED_CORE` says it is available and the box
            solver is the active set, else the Python loop), ``"compiled"`` (the compiled core, an error when
            it cannot be used) or ``"python"``. Both run the same steps, up to rounding.

    Raises:
        InvalidArgument: a value of the wrong type, not finite, out of range, an unknown box solver or
            backend, or the compiled backend with ``box_solver="proxqp"``.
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
        setattr_ = object.__setattr__
        setattr_(self, "position_tolerance", _option_number(self.position_tolerance, "position_tolerance"))
        setattr_(self, "rotation_tolerance", _option_number(self.rotation_tolerance, "rotation_tolerance"))
        setattr_(self, "damping", _option_number(self.damping, "damping"))
        for name in ("max_iterations", "max_iterations_per_start"):
            setattr_(self, name, _option_number(getattr(self, name), name, integer=True))
        setattr_(
            self,
            "max_restarts",
            _option_number(self.max_restarts, "max_restarts", positive=False, integer=True),
        )
        if self.time_budget is not None:
            setattr_(self, "time_budget", _option_number(self.time_budget, "time_budget"))
        if self.box_solver not in BOX_SOLVERS:
            raise InvalidArgument(
                f"IKOptions.box_solver: expected one of {', '.join(map(repr, BOX_SOLVERS))}, "
                f"received {self.box_solver!r}"
            )
        if self.backend not in BACKENDS:
            raise InvalidArgument(
                f"IKOptions.backend: expected one of {', '.join(map(repr, BACKENDS))}, received {self.backend!r}"
            )
        if self.backend == "compiled" and self.box_solver != "active_set":
            raise InvalidArgument(
                "IKOptions: the compiled backend solves the box step with the active set only; use "
                "backend='python' with box_solver='proxqp'"
            )
        if self.weights is not None:
            setattr_(self, "weights", _weights(self.weights))


def _weights(weights: Any) -> tuple[float, ...]:
    try:
        w = np.asarray(weights)
    except (TypeError, ValueError) as exc:
        raise InvalidArgument(f"IKOptions.weights: expected 3 or 6 numbers, received {weights!r}") from exc
    if w.dtype.kind not in "iuf" or w.shape not in ((3,), (6,)):
        raise InvalidArgument(
            f"IKOptions.weights: expected 3 or 6 real numbers (shape (3,) or (6,)), received shape {w.shape} "
            f"of dtype {w.dtype}"
        )
    w = w.astype(float)
    if not np.all(np.isfinite(w)) or np.any(w < 0.0) or not np.any(w > 0.0):
        raise InvalidArgument(
            f"IKOptions.weights: expected finite weights ≥ 0, not all zero, received {w.tolist()}"
        )
    return tuple(w.tolist())


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve`.

    Attributes:
        success: the tolerances hold at ``q`` and ``q`` is within the joint limits.
        q: the configuration found (the best over all starts when not successful), shape ``(nq,)``.
        position_error: ‖p_f(q) − p*‖ [m] over the weighted axes (NaN for an orientation target).
        rotation_error: ‖log₃(R*ᵀ R_f(q))‖ [rad], the angle of the residual rotation, over the weighted axes
            (NaN for a position target).
        iterations: trial steps taken over all starts.
        restarts: random restarts taken.
        reason: why the solver stopped: one of :data:`REASONS`.
        time_s: wall-clock time of the call [s].
        kind: ``"pose"``, ``"position"`` or ``"orientation"``.
        backend: the implementation of the search that ran: ``"compiled"`` or ``"python"``.
    """

    success: bool
    q: np.ndarray
    position_error: float
    rotation_error: float
    iterations: int
    restarts: int
    reason: str
    time_s: float
    kind: str
    backend: str


_DEFAULT_OPTIONS = IKOptions()


# -- joint limits, prepared once per robot -----------------------------------------------------------------

_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")


class _Limits:
    """The joint limits of a model as :func:`solve` uses them, with the box QP it reuses."""

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        # compared at every call to see a change of the limits
        self.lower_bytes, self.upper_bytes = lo.tobytes(), hi.tobytes()
        self.lower, self.upper = lo, hi
        self.vector_space = model.nq == model.nv and all(j.nq == j.nv for j in model.joints[1:])
        bq, bv, wq, rq = [], [], [], []
        two_sided = 0
        for joint in model.joints[1:]:
            if joint.nq != joint.nv:  # free-flyer, spherical, planar, continuous: no position limits
                continue
            for k in range(joint.nq):
                i = joint.idx_q + k
                low, up = lo[i] > -1e10, hi[i] < 1e10
                if not (low or up):
                    continue
                two_sided += low and up
                revolute = joint.nq == 1 and joint.shortname() in _REVOLUTE and low and up
                if revolute and hi[i] - lo[i] >= _TWO_PI - 1e-6:
                    wq.append(i)
                else:
                    if revolute:
                        rq.append(i)
                    bq.append(i)
                    bv.append(joint.idx_v + k)
        self.n_box = len(bq)
        full = self.vector_space and len(bq) == model.nv
        #: q indices and v indices of the bounded coordinates (a slice when they are all of them)
        self.bq: Any = slice(None) if full else np.array(bq, dtype=int)
        self.bv: Any = slice(None) if full else np.array(bv, dtype=int)
        self.full = full
        self.lo_b = np.where(lo[bq] > -1e10, lo[bq], -_BIG)
        self.hi_b = np.where(hi[bq] < 1e10, hi[bq], _BIG)
        self.wq = np.array(wq, dtype=int)
        self.lo_w, self.hi_w = lo[wq], hi[wq]
        self.n_wrap = len(wq)
        #: bounded revolute coordinates (range < 2π) are wrapped by ∓2π when a step leaves their range and
        #: that lands inside it (same angle modulo 2π, so the same placement); per bounded coordinate:
        #: whether it is revolute, and its index in q
        self.n_rev = len(rq)
        self.revolute = [i in set(rq) for i in bq]
        self.bq_list, self.bv_list = list(bq), list(bv)
        #: (q index, lower, upper) of every limited coordinate, for the final check of a result
        self.checks = [(i, float(lo[i]), float(hi[i])) for i in sorted(bq + wq)]
        #: restarts uniform within the limits: every coordinate a vector coordinate bounded on both sides
        self.uniform = self.vector_space and two_sided == model.nv
        self.span = hi - lo if self.uniform else np.zeros(model.nq)
        self.qp: Any = None
        self._core: Any = None
        #: identity matrices of every size the normal equations take
        self.eye = [np.eye(k) for k in range(max(model.nv, 6) + 1)]

    def core(self) -> Any:
        """These limits as the compiled core takes them (made once)."""
        if self._core is None:
            self._core = _CORE.make_limits(
                self.model.nq,
                self.model.nv,
                self.vector_space,
                self.bq_list,
                self.bv_list,
                self.lo_b.tolist(),
                self.hi_b.tolist(),
                self.revolute,
                self.wq.tolist(),
                self.lo_w.tolist(),
                self.hi_w.tolist(),
                self.uniform,
                self.lower.tolist(),
                self.span.tolist(),
            )
        return self._core

    def is_current(self, model: pin.Model) -> bool:
        return (
            model is self.model
            and model.lowerPositionLimit.tobytes() == self.lower_bytes
            and model.upperPositionLimit.tobytes() == self.upper_bytes
        )

    def project(self, q: np.ndarray) -> np.ndarray:
        """q itself when it is within the limits, else a copy brought inside: wrapped joints and bounded
        revolute ones moved by multiples of 2π into their range when that is possible (same placement),
        the other bounded coordinates clipped."""
        if self.within(q):
            return q
        q = q.copy()
        for i, rev, lo, hi in zip(
            self.bq_list, self.revolute, self.lo_b.tolist(), self.hi_b.tolist(), strict=True
        ):
            x = float(q[i])
            if x < lo or x > hi:
                if rev:
                    y = (
                        x + _TWO_PI * math.ceil((lo - x) / _TWO_PI)
                        if x < lo
                        else x - _TWO_PI * math.ceil((x - hi) / _TWO_PI)
                    )
                    x = y if lo <= y <= hi else x
                q[i] = min(max(x, lo), hi)
        if self.n_wrap:
            self.wrap(q)
        return q

    def wrap(self, q: np.ndarray) -> None:
        """Bring the wrapped revolute coordinates of q into [lower, upper] by multiples of 2π (in place)."""
        x = q[self.wq]
        lo, hi = self.lo_w, self.hi_w
        if ((x < lo) | (x > hi)).any():
            x = np.where(x > hi, x - _TWO_PI * np.ceil((x - hi) / _TWO_PI), x)
            x = np.where(x < lo, x + _TWO_PI * np.ceil((lo - x) / _TWO_PI), x)
            q[self.wq] = np.minimum(np.maximum(x, lo), hi)  # a range of 2π − ε: the clip moves ≤ ε

    def within(self, q: np.ndarray) -> bool:
        """Whether q satisfies every limit exactly (bounded and wrapped coordinates)."""
        x = q.tolist()
        return all(lo <= x[i] <= hi for i, lo, hi in self.checks)


_SPLITMIX_GAMMA = 0x9E3779B97F4A7C15
_MASK64 = (1 << 64) - 1


def _seed(rng: Any) -> int:
    """The 64-bit seed of the uniform restarts: ``rng`` itself (an int ≥ 0, modulo 2⁶⁴), one draw of a
    numpy Generator, or fresh entropy for ``None``.

    Raises:
        InvalidArgument: anything else, or a negative int.
    """
    if rng is None:
        return secrets.randbits(64)
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(0, 2**64, dtype=np.uint64))
    try:
        seed = operator.index(rng)
    except TypeError:
        raise InvalidArgument(
            f"rng: expected a seed (int ≥ 0), a numpy Generator or None, received {type(rng).__name__}"
        ) from None
    if seed < 0 or isinstance(rng, (bool, np.bool_)):
        raise InvalidArgument(f"rng: expected a seed (int ≥ 0), a numpy Generator or None, received {rng!r}")
    return seed & _MASK64


def _restarts(limits: _Limits, robot: Robot, rng: Any, seed: int) -> Callable[[], np.ndarray]:
    """draw() → the next restart configuration (nq,).

    Every coordinate bounded on both sides (the arms): uniform within the limits, lower + (upper − lower) u
    with u = (z ≫ 11) 2⁻⁵³ and z the SplitMix64 stream of ``seed``, the numbers the compiled core draws
    itself (a numpy generator costs 50–80 µs to make when its code is not in the caches, more than a whole
    solve). Otherwise (free-flyers, continuous joints, one-sided limits): ``robot.random_configuration``
    from ``np.random.default_rng(rng)``, brought within the limits."""
    if not limits.uniform:
        gen: np.random.Generator | None = None

        def draw_any() -> np.ndarray:
            nonlocal gen
            if gen is None:
                gen = np.random.default_rng(rng)
            return np.ascontiguousarray(limits.project(robot.random_configuration(gen)), dtype=float)

        return draw_any
    state, nq = seed, robot.model.nq

    def draw_uniform() -> np.ndarray:
        nonlocal state
        u = np.empty(nq)
        for i in range(nq):  # SplitMix64 (Steele, Lea, Flood 2014)
            state = (state + _SPLITMIX_GAMMA) & _MASK64
            z = ((state ^ (state >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
            u[i] = ((z ^ (z >> 31)) >> 11) * 2.0**-53
        return limits.lower + limits.span * u

    return draw_uniform


def _wrap_into_box(
    q: np.ndarray, xb: list[float], lo: list[float], hi: list[float], revolute: list[bool], bq: list[int]
) -> bool:
    """Move every bounded coordinate of q outside its range by ∓2π when it is revolute and that lands inside
    (same angle modulo 2π, so the same placement); in place, and only if every violation is so repaired.

    ``xb`` holds the bounded coordinates of q as floats, ``bq`` their indices in q."""
    moves = []
    for k, (a, lo_k, hi_k) in enumerate(zip(xb, lo, hi, strict=True)):
        if a < lo_k or a > hi_k:
            if not revolute[k]:
                return False
            b = a - _TWO_PI if a > hi_k else a + _TWO_PI
            if b < lo_k or b > hi_k:
                return False
            moves.append((bq[k], b))
    for i, b in moves:
        q[i] = b
    return True


_LIMITS: weakref.WeakKeyDictionary[Robot, _Limits] = weakref.WeakKeyDictionary()


def _limits(robot: Robot) -> _Limits:
    limits = _LIMITS.get(robot)
    if limits is None or not limits.is_current(robot.model):
        limits = _LIMITS[robot] = _Limits(robot.model)
    return limits


# -- the box-constrained step ------------------------------------------------------------------------------


def _held_minimiser(
    P: np.ndarray, xu: np.ndarray, side: list[int], ls: list[float], us: list[float]
) -> tuple[list[float], list[int], list[float], list[float]]:
    """Minimiser of ½xᵀHx + gᵀx with the coordinates W of nonzero ``side`` held at their bound b, and the
    multipliers μ of x_W = b:  P_WW μ = xu_W − b,  x = xu − P_{:,W} μ  (KKT: H x + g + E_W μ = 0).
    Returns (x, W, b, μ) as lists."""
    W = [i for i, s in enumerate(side) if s]
    bound = [ls[i] if side[i] < 0 else us[i] for i in W]
    if len(W) == 1:
        w = W[0]
        mu = [(float(xu[w]) - bound[0]) / float(P[w, w])]
        z = xu - P[:, w] * mu[0]
    elif W:
        mu_arr = dposv(P[W][:, W], xu[W] - bound)[1]
        z = xu - np.dot(P[:, W], mu_arr)
        mu = mu_arr.tolist()
    else:
        return xu.tolist(), W, bound, []
    zs = z.tolist()
    for i, b in zip(W, bound, strict=True):  # exactly at their bounds
        zs[i] = b
    return zs, W, bound, mu


def _wrong_multiplier(side: list[int], W: list[int], mu: list[float]) -> int:
    """The held coordinate whose bound pulls the most (a lower bound needs μ ≤ 0, an upper one μ ≥ 0), or −1."""
    worst, release = 1e-12 * max([1.0, *map(abs, mu)]), -1
    for i, m in zip(W, mu, strict=True):
        if -side[i] * m > worst:
            worst, release = -side[i] * m, i
    return release


def _box_active_set(P: np.ndarray, xu: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """argmin ½ xᵀHx + gᵀx s.t. lo ≤ x ≤ hi, from P = H⁻¹ (H symmetric positive definite, n×n, n small) and
    the unconstrained minimiser xu = −P g: the exact box-constrained step.

    Active-set method on the working set W of coordinates held at a bound, each pass a |W|×|W| solve with
    P (:func:`_held_minimiser`) instead of a new factorisation. It starts with W = the coordinates xu
    violates; while the held minimiser violates other bounds they all join W (block pivoting, usually one
    or two passes); otherwise the bound with the most wrong-signed multiplier leaves W; it stops at the KKT
    point (up to the rounding of P, i.e. the conditioning of H). Should block pivoting cycle, the primal
    method takes over from the clipped point: it walks towards the held minimiser until the first bound on
    the way (which joins W), so its iterates stay feasible and it terminates.
    """
    n = xu.shape[0]
    ls, us = lo.tolist(), hi.tolist()
    xs = xu.tolist()
    side = [-1 if xs[i] < ls[i] else (1 if xs[i] > us[i] else 0) for i in range(n)]
    for _ in range(n + 2):  # block pivoting
        zs, W, _, mu = _held_minimiser(P, xu, side, ls, us)
        added = False
        for i in range(n):
            if not side[i]:
                if zs[i] < ls[i]:
                    side[i], added = -1, True
                elif zs[i] > us[i]:
                    side[i], added = 1, True
        if added:
            continue
        release = _wrong_multiplier(side, W, mu)
        if release < 0:
            return np.minimum(np.maximum(np.array(zs), lo), hi)
        side[release] = 0
    # primal active set from the clipped point (feasible iterates, finite termination)
    xs = [min(max(v, lo_i), hi_i) for v, lo_i, hi_i in zip(zs, ls, us, strict=True)]
    side = [-1 if xs[i] <= ls[i] else (1 if xs[i] >= us[i] else 0) for i in range(n)]
    for _ in range(4 * n + 4):
        zs, W, _, mu = _held_minimiser(P, xu, side, ls, us)
        alpha, block = 1.0, -1
        for i in range(n):
            if side[i]:
                continue
            zi = zs[i]
            if zi < ls[i]:
                a = (ls[i] - xs[i]) / (zi - xs[i])
            elif zi > us[i]:
                a = (us[i] - xs[i]) / (zi - xs[i])
            else:
                continue
            if a < alpha:
                alpha, block = a, i
        if block >= 0:  # walk to the first bound on the way, which joins W
            xs = [xs[i] + alpha * (zs[i] - xs[i]) for i in range(n)]
            side[block] = -1 if zs[block] < ls[block] else 1
            xs[block] = ls[block] if side[block] < 0 else us[block]
            continue
        xs = zs
        release = _wrong_multiplier(side, W, mu)
        if release < 0:
            break
        side[release] = 0
    return np.minimum(np.maximum(np.array(xs), lo), hi)


def _box_proxqp(
    limits: _Limits, H: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray, x: np.ndarray
) -> np.ndarray:
    """The same box QP by ProxSuite: one dense QP with box constraints per robot, updated and warm-started
    from its previous result (an explicit warm start with box constraints is broken in ProxSuite 0.8)."""
    qp = limits.qp
    if qp is None:
        qp = limits.qp = proxqp.dense.QP(g.shape[0], 0, 0, box_constraints=True)
        qp.settings.eps_abs = 1e-10
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.init(H, g, None, None, None, None, None, lo, hi)
    else:
        qp.update(H=H, g=g, l_box=lo, u_box=hi)
    qp.solve()
    if qp.results.info.status != proxqp.PROXQP_SOLVED:
        return np.minimum(np.maximum(x, lo), hi)
    return np.minimum(np.maximum(qp.results.x, lo), hi)


# -- targets and their errors ------------------------------------------------------------------------------

#: residual(q) -> (r = W e, auxiliary data for the Jacobian, position error, rotation error)
_Residual = Callable[[np.ndarray], tuple[np.ndarray, Any, float, float]]
#: jacobian(q, aux) -> W J_e, shape (m, nv)
_Jacobian = Callable[[np.ndarray, Any], np.ndarray]


def _parse_target(target: Any) -> tuple[str, Any]:
    if isinstance(target, pin.SE3):
        M = _validate.se3(target, "target")
        _validate.vector(M.translation, 3, "target.translation")
        return "pose", M
    arr = _validate._as_float_array(target, "target")
    if arr.shape == (4, 4):
        return "pose", _validate.se3(arr, "target")
    if arr.shape == (3,):
        return "position", _validate.vector(arr, 3, "target").copy()
    if arr.shape == (3, 3):
        return "orientation", _validate.rotation(arr, "target").copy()
    err = DimensionError("target", (4, 4), arr.shape)
    err.args = (
        "target: expected a pin.SE3 or a 4×4 homogeneous matrix (pose), a (3,) point (position) or a 3×3 "
        f"rotation matrix (orientation), received shape {arr.shape}",
    )
    raise err


def _masked_norm(x: np.ndarray, mask: np.ndarray | None) -> float:
    if mask is not None:
        x = x[mask]
    return math.sqrt(float(x.dot(x)))


def _weight_vector(weights: tuple[float, ...] | None) -> np.ndarray | None:
    """The weights as an array, ``None`` when they are all ones (no weighting)."""
    return None if weights is None or all(x == 1.0 for x in weights) else np.array(weights)


def _calls(robot: Robot) -> tuple[pin.Model, pin.Data, Any, Any, Any]:
    """Model, data and the Pinocchio calls of the residual closures (bound to locals: looked up once)."""
    return robot.model, robot.data, _forward_kinematics, _update_frame_placement, _frame_jacobian


def _problem(
    robot: Robot, fid: int, kind: str, target: Any, w: np.ndarray | None
) -> tuple[_Residual, _Jacobian]:
    """The residual and Jacobian closures of a target (raw Pinocchio calls only); w from _weight_vector."""
    if kind == "pose":
        if w is None or bool(np.all(w > 0.0)):
            return _pose_problem(robot, fid, target, w)
        return _decoupled_pose_problem(robot, fid, target, w)
    mask = None if w is None or bool(np.all(w > 0.0)) else w > 0.0
    if kind == "position":
        return _position_problem(robot, fid, target, w, mask)
    return _orientation_problem(robot, fid, target, w, mask)


def _pose_problem(
    robot: Robot, fid: int, target: pin.SE3, w: np.ndarray | None
) -> tuple[_Residual, _Jacobian]:
    """e = log₆(M*⁻¹ M_f(q)), J_e = Jlog₆ · ᶠJ (LOCAL); errors ‖R*ᵀ(p − p*)‖ = ‖p − p*‖ and ‖log₃(R*ᵀR)‖."""
    model, data, fk, ufp, jac = _calls(robot)
    Ti = target.inverse()
    wc = None if w is None else w[:, None]

    def residual(q: np.ndarray) -> tuple[np.ndarray, Any, float, float]:
        fk(model, data, q)
        dM = Ti.act(ufp(model, data, fid))
        e = _log6(dM).vector
        t = dM.translation
        a = e[3:]  # the angular part of log₆ is log₃ of the rotation
        pe, re = math.sqrt(t.dot(t)), math.sqrt(a.dot(a))
        return (e if w is None else e * w), dM, pe, re

    def jacobian(q: np.ndarray, dM: Any) -> np.ndarray:
        Jl = _jlog6(dM)
        if wc is not None:
            Jl *= wc
        return np.dot(Jl, jac(model, data, q, fid, _LOCAL))

    return residual, jacobian


def _decoupled_pose_problem(
    robot: Robot, fid: int, target: pin.SE3, w: np.ndarray
) -> tuple[_Residual, _Jacobian]:
    """Some weights are zero: e = [R*ᵀ(p − p*); log₃(R*ᵀR)] (target axes), J_e = [R*ᵀR ᶠJ_lin; Jlog₃ ᶠJ_ang],
    errors over the weighted axes (NaN for a block with no weighted axis)."""
    model, data, fk, ufp, jac = _calls(robot)
    Ti = target.inverse()
    wc = w[:, None]
    mask_t, mask_r = w[:3] > 0.0, w[3:] > 0.0
    any_t, any_r = bool(mask_t.any()), bool(mask_r.any())
    mt = None if mask_t.all() else mask_t
    mr = None if mask_r.all() else mask_r

    def residual(q: np.ndarray) -> tuple[np.ndarray, Any, float, float]:
        fk(model, data, q)
        dM = Ti.act(ufp(model, data, fid))
        e = np.empty(6)
        e[:3] = dM.translation
        e[3:] = _log3(dM.rotation)
        pe = _masked_norm(e[:3], mt) if any_t else math.nan
        re = _masked_norm(e[3:], mr) if any_r else math.nan
        return e * w, dM, pe, re

    def jacobian(q: np.ndarray, dM: Any) -> np.ndarray:
        J = jac(model, data, q, fid, _LOCAL)
        R = dM.rotation
        out = np.empty_like(J)
        out[:3] = np.dot(R, J[:3])
        out[3:] = np.dot(_jlog3(R), J[3:])
        out *= wc
        return out

    return residual, jacobian


def _position_problem(
    robot: Robot, fid: int, p_star: np.ndarray, w: np.ndarray | None, mask: np.ndarray | None
) -> tuple[_Residual, _Jacobian]:
    """e = p_f(q) − p* (world axes), J_e = rows 0:3 of the LOCAL_WORLD_ALIGNED Jacobian."""
    model, data, fk, ufp, jac = _calls(robot)
    wc = None if w is None else w[:, None]

    def residual(q: np.ndarray) -> tuple[np.ndarray, Any, float, float]:
        fk(model, data, q)
        e = ufp(model, data, fid).translation - p_star
        return (e if w is None else e * w), None, _masked_norm(e, mask), math.nan

    def jacobian(q: np.ndarray, aux: Any) -> np.ndarray:
        J = jac(model, data, q, fid, _LOCAL_WORLD_ALIGNED)[:3]
        return J if wc is None else J * wc

    return residual, jacobian


def _orientation_problem(
    robot: Robot, fid: int, R_star: np.ndarray, w: np.ndarray | None, mask: np.ndarray | None
) -> tuple[_Residual, _Jacobian]:
    """e = log₃(R*ᵀ R_f(q)), J_e = Jlog₃(R*ᵀR_f) · rows 3:6 of ᶠJ (LOCAL)."""
    model, data, fk, ufp, jac = _calls(robot)
    Rt = np.ascontiguousarray(R_star.T)
    wc = None if w is None else w[:, None]

    def residual(q: np.ndarray) -> tuple[np.ndarray, Any, float, float]:
        fk(model, data, q)
        Rd = np.dot(Rt, ufp(model, data, fid).rotation)
        e = _log3(Rd)
        return (e if w is None else e * w), Rd, math.nan, _masked_norm(e, mask)

    def jacobian(q: np.ndarray, Rd: Any) -> np.ndarray:
        Jl = _jlog3(Rd)
        if wc is not None:
            Jl *= wc
        return np.dot(Jl, jac(model, data, q, fid, _LOCAL)[3:])

    return residual, jacobian


# -- the solver --------------------------------------------------------------------------------------------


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
        rng: seed (int ≥ 0) or numpy Generator of the random restarts; default seed 0: the same call gives
            the same result when no time budget is set (both backends draw the same restarts); ``None`` draws
            fresh entropy. On robots whose coordinates are all bounded on both sides the restarts are
            uniform within the limits from a SplitMix64 stream of the seed (a Generator gives one draw as
            seed), else ``robot.random_configuration`` from ``np.random.default_rng(rng)``.
        options: :class:`IKOptions` (tolerances, weights, budgets).

    Returns:
        :class:`IKResult`. An unreachable target is not an error: ``success=False`` and ``q`` the closest
        configuration found over all starts (refined to a local minimum when the budget allows).
        ``robot.data`` is the solver's workspace: afterwards it holds the kinematics of the last trial step,
        not necessarily those of ``result.q``.

    Raises:
        InvalidArgument: ``robot`` is not a Robot, ``options`` is not an IKOptions, the weights do not
            match the kind of target, or ``rng`` is not a seed, a Generator or None. FrameNotFound: unknown
            frame. DimensionError, NonFiniteInput, NotARotation, InvalidConfiguration: a malformed target or
            q0.
    """
    t_start = _perf_counter()
    if not isinstance(robot, Robot):
        _validate._not_a_robot(robot)
    if options is None:
        options = _DEFAULT_OPTIONS
    elif not isinstance(options, IKOptions):
        raise InvalidArgument(f"options: expected an IKOptions, received {type(options).__name__}")
    fid = robot.frame_id(frame)
    kind, target = _parse_target(target)
    weights = options.weights
    if weights is not None and len(weights) != (6 if kind == "pose" else 3):
        raise InvalidArgument(
            f"IKOptions.weights: a {kind} target takes {6 if kind == 'pose' else 3} weights"
            f"{' [linear; angular]' if kind == 'pose' else ''}, received {len(weights)}"
        )
    q_start = robot.q0 if q0 is None else _validate.configuration(robot, q0, "q0")
    limits = _limits(robot)
    q = limits.project(q_start)
    w = _weight_vector(weights)
    if robot.model.nv == 0:  # nothing to move: the start is the answer
        _, _, pe, re = _problem(robot, fid, kind, target, w)[0](q)
        converged = not pe > options.position_tolerance and not re > options.rotation_tolerance
        reason = CONVERGED if converged else NO_PROGRESS
        return _result(limits, q, pe, re, 0, 0, t_start, kind, "python", reason)
    if _compiled(options):
        return _compiled_search(robot, limits, fid, kind, target, w, q, rng, options, t_start)
    residual, jacobian = _problem(robot, fid, kind, target, w)
    deadline = math.inf if options.time_budget is None else t_start + options.time_budget
    run = _python_run(robot, limits, residual, jacobian, options, deadline)
    return _search(robot, limits, run, q, rng, options, kind, t_start)


def _compiled(options: IKOptions) -> bool:
    """Whether the search runs in the compiled core (``IKOptions.backend``)."""
    if options.backend == "python":
        return False
    if _CORE is None:
        if options.backend == "compiled":
            raise InvalidArgument(f"IKOptions.backend='compiled': the compiled core is {COMPILED_CORE}")
        return False
    return options.box_solver == "active_set"


_CONVERGED, _STALLED, _START_CAP, _ITERATIONS, _TIME = range(5)


#: run(q, it, limit, per_start, detect_stall) -> (q, pe, re, F, it, status): one start (see _python_run)
_Run = Callable[[np.ndarray, int, int, "int | float", bool], tuple[Any, ...]]


def _python_run(
    robot: Robot,
    limits: _Limits,
    residual: _Residual,
    jacobian: _Jacobian,
    options: IKOptions,
    deadline: float,
) -> _Run:
    """One start of the search, written in Python (the compiled core, ``_lm.cpp``, is its port)."""
    model = robot.model
    nv = model.nv
    ptol, rtol, damping = options.position_tolerance, options.rotation_tolerance, options.damping
    use_qp = options.box_solver == "proxqp"
    vector_space, n_box, n_wrap, full = limits.vector_space, limits.n_box, limits.n_wrap, limits.full
    n_rev = limits.n_rev
    revolute, bq_list = limits.revolute, limits.bq_list
    bq, bv, lo_b, hi_b = limits.bq, limits.bv, limits.lo_b, limits.hi_b

    eye_m = limits.eye
    eye = eye_m[nv]
    timed = math.isfinite(deadline)
    lo_list, hi_list = lo_b.tolist(), hi_b.tolist()
    wq, lo_w, hi_w = limits.wq, limits.lo_w.tolist(), limits.hi_w.tolist()
    wrap_all = vector_space and limits.n_wrap == nv and bool(np.array_equal(wq, np.arange(nv)))

    def box_step(
        q: np.ndarray, s: np.ndarray, J: np.ndarray, JTJ: np.ndarray, g: np.ndarray, lam: float
    ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
        """The box-constrained step from q (s: the unconstrained one, δ = −s): (q ⊕ δ, s = −δ, held), held
        being the bounded coordinates left at a limit (v indices of the free and the held ones, side ∓1)."""
        xq = q[bq]
        if full:
            dlo, dhi = lo_b - xq, hi_b - xq
        else:
            dlo, dhi = np.full(nv, -_BIG), np.full(nv, _BIG)
            dlo[bv], dhi[bv] = lo_b - xq, hi_b - xq
        H = JTJ + lam * eye
        if use_qp:
            delta = _box_proxqp(limits, H, g, dlo, dhi, -s)
        else:
            delta = _box_active_set(dposv(H.T, eye)[1], -s, dlo, dhi)
        qn = q + delta if vector_space else _integrate(model, q, delta)
        qn[bq] = np.minimum(np.maximum(qn[bq], lo_b), hi_b)  # exact, whatever the rounding
        free, held, side = [], [], []
        for i, (d, a, b) in enumerate(zip(delta.tolist(), dlo.tolist(), dhi.tolist(), strict=True)):
            if d <= a or d >= b:
                held.append(i)
                side.append(-1.0 if d <= a else 1.0)
            else:
                free.append(i)
        if not held or not free:
            return qn, -delta, None
        return qn, -delta, (np.array(free), np.array(held), np.array(side))

    def run(
        q: np.ndarray, it: int, limit: int, per_start: int | float, detect_stall: bool
    ) -> tuple[Any, ...]:
        """Levenberg–Marquardt from q (§4.1, damped): (q, pe, re, F, it, status) at the end.

        A trial step is the unconstrained LM step when it stays in the box (after wrapping revolute
        coordinates by ∓2π where that repairs it); else the step with the coordinates that the last box
        step left at a limit held there (δ = 0), when it stays in the box and their multipliers still push
        outwards (then it is the box QP's solution); else the box QP is solved."""
        r, aux, pe, re = residual(q)
        F = 0.5 * float(r.dot(r))
        lam0 = lam = -1.0
        nu = 2.0
        run_it = slow = 0
        held: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        while True:
            # NaN (an error the target does not have) passes; F is finite unless q is not
            if not pe > ptol and not re > rtol and math.isfinite(F):
                return q, pe, re, F, it, _CONVERGED
            J = jacobian(q, aux)
            m = J.shape[0]
            dual = m <= nv
            JTJ = None
            if dual:  # J_r J_rᵀ (m×m, well conditioned for a redundant robot)
                JJ = np.dot(J, J.T)
                I = eye_m[m]
            else:
                JJ = JTJ = np.dot(J.T, J)
                I = eye
            g = None if dual else np.dot(r, J)  # ∇F = J_rᵀ r, computed when needed
            if lam0 < 0.0:
                lam = lam0 = damping * max(float(JJ.trace()) / nv, 1e-12)
            JF = None  # the columns of the free coordinates when some are held, computed when first needed
            while True:  # trial steps, λ growing, until one lowers F
                if it >= limit:
                    return q, pe, re, F, it, _ITERATIONS
                if timed and _perf_counter() > deadline:
                    return q, pe, re, F, it, _TIME
                it += 1
                run_it += 1
                # s = J_rᵀ (J_r J_rᵀ + λI)⁻¹ r = (J_rᵀJ_r + λI)⁻¹ J_rᵀ r; the step is δ = −s
                _, y, info = dposv((JJ + lam * I).T, r if dual else g)
                if info == 0:
                    s = np.dot(y, J) if dual else y
                    # pred: the predicted decrease of ½‖r + J δ‖² (the gain ratio's denominator)
                    if dual:  # J s = r − λy: the linear model is ½λ²‖y‖²
                        pred = F - 0.5 * lam * lam * float(y.dot(y))
                    else:
                        pred = 0.5 * (float(s.dot(g)) + lam * float(s.dot(s)))
                    qn = q - s if vector_space else _integrate(model, q, -s)
                    new_held = None
                    if n_box:
                        xb = (qn if full else qn[bq]).tolist()
                        for a, lo_i, hi_i in zip(xb, lo_list, hi_list, strict=True):
                            if a < lo_i or a > hi_i:  # the step leaves the box
                                if n_rev and _wrap_into_box(qn, xb, lo_list, hi_list, revolute, bq_list):
                                    break
                                qn = None
                                if held is not None and dual:  # hold the coordinates left at a limit
                                    if JF is None:
                                        JF, Jp = J[:, held[0]], J[:, held[1]]
                                        JFJF = np.dot(JF, JF.T)  # J_Fᵀ(J_F J_Fᵀ + λI)⁻¹ holds for any width
                                    yF = dposv((JFJF + lam * I).T, r)[1]
                                    # held multipliers: J_pᵀ(r + Jδ) = λ J_pᵀ y must push outwards
                                    if float((held[2] * np.dot(yF, Jp)).max()) <= 0.0:
                                        sh = np.zeros(nv)
                                        sh[held[0]] = np.dot(yF, JF)
                                        qh = q - sh if vector_space else _integrate(model, q, -sh)
                                        xh = (qh if full else qh[bq]).tolist()
                                        if all(
                                            lo_i <= a <= hi_i
                                            for a, lo_i, hi_i in zip(xh, lo_list, hi_list, strict=True)
                                        ):
                                            qn, s, new_held = qh, sh, held
                                            pred = F - 0.5 * lam * lam * float(yF.dot(yF))
                                if qn is None:
                                    if JTJ is None:
                                        JTJ = np.dot(J.T, J)
                                    if g is None:
                                        g = np.dot(r, J)
                                    qn, s, new_held = box_step(q, s, J, JTJ, g, lam)
                                    Js = np.dot(J, s)
                                    pred = float(s.dot(g)) - 0.5 * float(Js.dot(Js))
                                break
                    if n_wrap:
                        for a, lo_i, hi_i in zip(
                            (qn if wrap_all else qn[wq]).tolist(), lo_w, hi_w, strict=True
                        ):
                            if a < lo_i or a > hi_i:
                                limits.wrap(qn)
                                break
                    rn, auxn, pen, ren = residual(qn)
                    Fn = 0.5 * float(rn.dot(rn))
                    if pred > 0.0 and Fn < F:  # accepted: gain ratio ρ > 0
                        rho = (F - Fn) / pred
                        lam = max(lam * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), _DAMPING_FLOOR * lam0)
                        nu = 2.0
                        slow = slow + 1 if F - Fn < _STALL_DECREASE * F else 0
                        q, r, aux, pe, re, F, held = qn, rn, auxn, pen, ren, Fn, new_held
                        break
                    if pred <= 1e-15 * F:  # no descent direction within the box: a stationary point
                        return q, pe, re, F, it, _STALLED
                lam *= nu
                nu *= 2.0
                if lam > _DAMPING_CEILING * lam0:
                    return q, pe, re, F, it, _STALLED
            if detect_stall and slow >= _STALL_STEPS:
                return q, pe, re, F, it, _STALLED
            if run_it >= per_start:
                return q, pe, re, F, it, _START_CAP

    return run


#: Budgets given to the compiled core are clipped to this (a C long, 32 bits on some platforms).
_LONG_MAX = 2**31 - 1

#: The kinds of target as the compiled core numbers them (a pose with some zero weights is "decoupled").
_CORE_KINDS = {"pose": 0, "decoupled pose": 1, "position": 2, "orientation": 3}


def _compiled_search(
    robot: Robot,
    limits: _Limits,
    fid: int,
    kind: str,
    target: Any,
    w: np.ndarray | None,
    q: np.ndarray,
    rng: np.random.Generator | int | None,
    options: IKOptions,
    t_start: float,
) -> IKResult:
    """:func:`_search` by the compiled core (the same starts, steps and restarts)."""
    model = robot.model
    if kind == "pose":
        code = _CORE_KINDS["pose" if w is None or bool(np.all(w > 0.0)) else "decoupled pose"]
        target = target.homogeneous
    else:
        code = _CORE_KINDS[kind]
    seed = _seed(rng)
    draw = _restarts(limits, robot, rng, seed)
    out = np.empty(model.nq)
    remaining = math.inf if options.time_budget is None else t_start + options.time_budget - _perf_counter()
    pe, re, it, restarts, reason = _CORE.search(
        model,
        robot.data,
        limits.core(),
        fid,
        code,
        np.ascontiguousarray(target, dtype=float).ravel(),
        w,
        np.ascontiguousarray(q, dtype=float),
        out,
        draw,
        seed,
        min(options.max_iterations, _LONG_MAX),  # C longs: larger budgets are the same as no budget
        min(options.max_restarts, _LONG_MAX),
        min(options.max_iterations_per_start, _LONG_MAX),
        remaining,
        options.position_tolerance,
        options.rotation_tolerance,
        options.damping,
    )
    return _result(limits, out, pe, re, it, restarts, t_start, kind, "compiled", REASONS[reason])


def _search(
    robot: Robot,
    limits: _Limits,
    run: _Run,
    q: np.ndarray,
    rng: np.random.Generator | int | None,
    options: IKOptions,
    kind: str,
    t_start: float,
) -> IKResult:
    """Starts from q, then from random configurations, until convergence or a budget ends; then the best
    configuration is refined with the iterations kept for it."""
    budget = options.max_iterations
    main_budget = budget - min(_POLISH_ITERATIONS, budget // 4)
    draw = _restarts(limits, robot, rng, _seed(rng))
    it = restarts = 0
    best: tuple[Any, ...] = ()
    while True:
        q, pe, re, F, it, status = run(q, it, main_budget, options.max_iterations_per_start, True)
        if not best or best[3] > F:
            best = (q, pe, re, F)
        if status == _CONVERGED:
            return _result(limits, q, pe, re, it, restarts, t_start, kind, "python")
        if status == _TIME:
            reason = TIME_BUDGET
            break
        if status == _ITERATIONS or restarts >= options.max_restarts:
            reason = ITERATION_BUDGET if status == _ITERATIONS else NO_PROGRESS
            # refine the best configuration with the iterations kept for it
            q, pe, re, F, it, status = run(best[0], it, budget, math.inf, False)
            if best[3] > F:
                best = (q, pe, re, F)
            if status == _CONVERGED:
                return _result(limits, q, pe, re, it, restarts, t_start, kind, "python")
            if status == _TIME:
                reason = TIME_BUDGET
            break
        q = draw()
        restarts += 1
    q, pe, re, _ = best
    return _result(limits, q, pe, re, it, restarts, t_start, kind, "python", reason)


def _result(
    limits: _Limits,
    q: np.ndarray,
    pe: float,
    re: float,
    it: int,
    restarts: int,
    t_start: float,
    kind: str,
    backend: str,
    reason: str = CONVERGED,
) -> IKResult:
    """The result; success is re-checked here: tolerances met (reason "converged") and limits held."""
    q = np.array(q)
    return IKResult(
        success=reason == CONVERGED and limits.within(q) and bool(np.isfinite(q).all()),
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
