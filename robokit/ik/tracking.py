"""Trajectory tracking by closed-loop inverse kinematics (§4.2): the tracking loop on a :class:`FrameTask`.

The desired motions (:func:`straight_line`, :func:`circle`, any :class:`SE3Trajectory`) are in
:mod:`robokit.ik.trajectory`: a pose M*(t) with its twist ν*(t) in the LOCAL axes of the desired frame.

The tracking law (§4.2, corrected) is the :class:`~robokit.ik.tasks.FrameTask` of the moving target, with ν* as
its feed-forward. With the error e = log6(D), D = M*(t)⁻¹ M(q) (LOCAL axes, [lin; ang]):

    Ḋ = −ν*^ D + D ν^  = D (ν − Ad(D⁻¹) ν*)^          (ν = J(q) q̇, J the LOCAL frame Jacobian)
    ė = Jlog6(D) (ν − Ad(M⁻¹M*) ν*)                     (exact; Jlog6 is the right Jacobian of log6)

The notes write ė = J q̇ − v*, which is the first-order term of this expression (D ≈ I: Jlog6 ≈ I, Ad ≈ I).
Imposing the profile ė = −λ e (eq. 4.2.1) gives the least-squares problem

    min ‖J_e q̇ − b‖² + μ ‖q̇‖²,   J_e = Jlog6(D) J(q),   b = Jlog6(D) Ad(D⁻¹) ν* − λ e,

i.e. A q̇ = b with (A, b) = ``FrameTask(M*(t), frame, gain=λ, velocity=ν*(t)).compute_terms``, solved by damped
least squares (SVD; μ = ``damping``, safe at rank-deficient J_e). When J has full row rank this is
J q̇ = Ad(D⁻¹) ν* − λ e, because Jlog6(e) e = e: for a fixed target (ν* = 0) the first-order law of the notes
(``law="first_order"``: the task's error e with the configuration's LOCAL Jacobian, J q̇ = ν* − λe) is then
exact too, and the two laws differ by Jlog6(D)(I − Ad(D⁻¹)) ν* = O(‖e‖ ‖ν*‖) on a moving target.
(Note the sign: the notes print b = v* + λ(M ⊖ M*), with which the error grows as e^{λt}; it is −λe.)

The step is explicit Euler on the manifold, q_{k+1} = q_k ⊕ q̇_k Δt (``pin.integrate``), so the discrete error
obeys e_{k+1} = (1 − λΔt) e_k + O(Δt²): an initial error decays at the rate −ln(1 − λΔt)/Δt ≈ λ, and while
tracking the error stays ≈ ‖a*‖Δt/(2λ) (a* the desired acceleration: it decreases linearly with Δt).

Joint limits: a box QP, not a clamp. For joints with nq = nv and finite limits (and, with ``velocity_limit``,
for every coordinate), when the damped least-squares q̇ leaves the box of :class:`robokit.ik.bounds.StepBounds`
(lower − q ≤ q̇ Δt ≤ upper − q, |q̇ᵢ| ≤ v̄ᵢ), the same least-squares problem is solved over the box
(:func:`robokit.optimization.box_qp`), so the other joints keep tracking as well as they can; the limited
coordinates of q_{k+1} are then clipped into their range (q + q̇Δt can land one rounding error beyond it).
Continuous joints and free-flyers have no position limits.

Pinocchio 4.1's ``Jlog6`` loses digits for rotation residuals of 1e-4–1e-2 rad (absolute error ~1e-7 near
3e-4 rad); in this law that perturbs q̇ by ~1e-7 relative, far below the discretisation error.

(This module is a little over 400 lines, a third of them this derivation and the documented options: the
loop, its options, its box step and its verdict are one algorithm read together; the trajectories, the
task, the step bounds and the box QP it uses are in their own modules.)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import bound_vector, choice, configuration, flag, scalar, se3, vector
from robokit.errors import InvalidArgument, InvalidConfiguration
from robokit.ik.bounds import StepBounds
from robokit.ik.configuration import Configuration
from robokit.ik.solver import IKOptions, solve
from robokit.ik.tasks import FrameTask
from robokit.ik.trajectory import (
    INTERPOLATIONS,
    PROFILES,
    Circle,
    SE3Trajectory,
    StraightLine,
    circle,
    straight_line,
)
from robokit.optimization import box_qp
from robokit.results import Sampled

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "INTERPOLATIONS",
    "LAWS",
    "PROFILES",
    "SINGULAR_SIGMA",
    "Circle",
    "SE3Trajectory",
    "StraightLine",
    "TrackingOptions",
    "TrackingResult",
    "circle",
    "straight_line",
    "track",
]

#: Tracking laws of :func:`track`: the exact error dynamics, or the notes' first-order ė ≈ J q̇ − ν*.
LAWS = ("exact", "first_order")
#: σ_min(J_e) below which :func:`track` blames a singular configuration for a tracking failure.
SINGULAR_SIGMA = 1e-2
#: The search of the start configuration when ``q0`` is not given: one start from ``robot.q0``, no restart,
#: converged far below the tracking tolerances.
_REACH = IKOptions(
    position_tolerance=1e-11,
    rotation_tolerance=1e-11,
    max_iterations=200,
    max_iterations_per_start=200,
    max_restarts=0,
)


@dataclass(frozen=True, kw_only=True)
class TrackingOptions:
    """The gains, step, tolerances and limits of :func:`track` (validated on construction).

    Attributes:
        gain: λ [1/s] > 0 of the profile ė = −λ e; λ Δt < 2 (the discrete loop e_{k+1} = (1 − λΔt) e_k).
        dt: Δt [s] > 0.
        duration: [s] ≥ 0 tracked (None: the trajectory's ``duration``); ⌊duration/Δt⌋ + 1 samples.
        damping: μ ≥ 0 of the damped least squares (units of J_e²; 0: pseudo-inverse with a rank cut-off).
        feedforward: include ν* (False: pure feedback q̇ = J_e⁺(−λe), which lags by ≈ ‖ν*‖/λ).
        law: ``"exact"`` (the FrameTask with ν* as feed-forward) or ``"first_order"`` (the notes' ė ≈ J q̇ − ν*,
            sign corrected: J q̇ = ν* − λ e).
        position_tolerance [m], rotation_tolerance [rad]: > 0, the bounds for ``success``.
        settling_time: [s] ≥ 0, samples before it are not judged. None: the time the profile ė = −λe takes to
            bring the initial errors within the tolerances, plus 1/λ (0 when they start within).
        velocity_limit: bounds |q̇ᵢ| ≤ v̄ᵢ [rad/s or m/s] added to the box: None (none), ``"model"``
            (``model.velocityLimit``, where finite and non-zero), a number > 0 for every coordinate, or
            ``(nv,)`` values > 0 (``inf`` for no bound, e.g. on a free-flyer's coordinates; stored as a
            tuple, its size checked against the robot by :func:`track`). Without it, damped least squares
            near a singular configuration may ask for hundreds of rad/s.

    Raises:
        InvalidArgument: a value of the wrong type or out of range, an unknown law, λΔt ≥ 2.
        NonFiniteInput: NaN (or inf where a finite number is needed).
    """

    gain: float = 10.0
    dt: float = 1e-3
    duration: float | None = None
    damping: float = 1e-6
    feedforward: bool = True
    law: str = "exact"
    position_tolerance: float = 1e-4
    rotation_tolerance: float = 1e-3
    settling_time: float | None = None
    velocity_limit: float | str | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        name = "TrackingOptions."
        set_(self, "gain", scalar(self.gain, name + "gain", positive=True))
        set_(self, "dt", scalar(self.dt, name + "dt", positive=True))
        if self.gain * self.dt >= 2.0:
            raise InvalidArgument(
                f"TrackingOptions: gain·dt = {self.gain * self.dt:g}, expected < 2 (the discrete error "
                "e_(k+1) = (1 − λΔt) e_k diverges otherwise; ≤ 1 avoids oscillations)"
            )
        if self.duration is not None:
            set_(self, "duration", scalar(self.duration, name + "duration", nonnegative=True))
        set_(self, "damping", scalar(self.damping, name + "damping", nonnegative=True))
        set_(self, "feedforward", flag(self.feedforward, name + "feedforward"))
        set_(self, "law", choice(self.law, LAWS, name + "law"))
        for key in ("position_tolerance", "rotation_tolerance"):
            set_(self, key, scalar(getattr(self, key), name + key, positive=True))
        if self.settling_time is not None:
            set_(self, "settling_time", scalar(self.settling_time, name + "settling_time", nonnegative=True))
        set_(self, "velocity_limit", _velocity_limit(self.velocity_limit))


def _velocity_limit(value: Any) -> float | str | tuple[float, ...] | None:
    """The robot-independent checks of ``velocity_limit`` (its size is checked by :func:`track`)."""
    key = "TrackingOptions.velocity_limit"
    if value is None:
        return None
    if isinstance(value, str):
        return str(choice(value, ("model",), key))
    if np.ndim(value) == 0:
        return scalar(value, key, positive=True)
    arr = np.asarray(value)
    v = bound_vector(arr, arr.shape[0] if arr.ndim == 1 else -1, key)
    if not np.all(v > 0.0):
        raise InvalidArgument(f"{key}: expected values > 0, received {v.tolist()}")
    return tuple(v.tolist())


@dataclass(frozen=True)
class TrackingResult(Sampled):
    """The closed-loop IK motion sampled every ``dt``: ``t[k] = k·dt``, ``q[k]`` the configuration at t[k] and
    ``v[k]`` the joint velocity q̇ applied on [t[k], t[k+1]) (the last row: the law at the final state).

    Errors are those of q[k] against M*(t[k]): ``error`` e = log6(M*⁻¹ M(q)) [lin [m]; ang [rad]] in the
    frame's axes, ``position_error`` ‖p − p*‖ [m], ``rotation_error`` ‖log3(R*ᵀ R)‖ [rad] (the task's
    :meth:`~robokit.ik.tasks.FrameTask.measure`). ``at_limit[k, i]`` is True when coordinate i of the step k
    was held at a bound of the box (position or velocity limit); ``sigma_min[k]`` is the smallest singular
    value of J_e (6 × nv; 0 if nv < 6). ``success``: after ``settling_time`` [s] every sample has its errors
    within the tolerances; ``reason`` says the measured maxima or what broke the tracking.
    ``viewer.animate(result.q, dt=result.dt)`` plays it. Arrays are read-only.
    """

    t: np.ndarray  #: (T,) [s]
    q: np.ndarray  #: (T, nq)
    v: np.ndarray  #: (T, nv)
    error: np.ndarray  #: (T, 6)
    position_error: np.ndarray  #: (T,) [m]
    rotation_error: np.ndarray  #: (T,) [rad]
    position: np.ndarray  #: (T, 3) frame origin [m], world
    target_position: np.ndarray  #: (T, 3) desired origin [m], world
    at_limit: np.ndarray  #: (T, nv) bool
    sigma_min: np.ndarray  #: (T,)
    dt: float
    settling_time: float
    success: bool
    reason: str


class _BoxStep:
    """The least-squares step min ‖A x − b‖² + μ‖x‖² over x = q̇ within the :class:`StepBounds` of the robot."""

    def __init__(self, robot: Robot, damping: float, velocity_limit: Any = None) -> None:
        self.bounds = StepBounds(robot, velocity_limit)
        self.damping = damping
        # the active set needs H = AᵀA + μI positive definite; ProxSuite also takes μ = 0
        self.method = "active_set" if damping > 0.0 else "proxqp"

    def unconstrained(self, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
        """Damped least squares by SVD: x = V diag(σ/(σ² + μ)) Uᵀ b (pseudo-inverse with a cut-off if μ = 0);
        and σ_min of A (0 when A has fewer columns than rows)."""
        U, S, Vt = np.linalg.svd(A, full_matrices=False)
        if self.damping > 0.0:
            inv = S / (S * S + self.damping)
        else:
            cut = S.max(initial=0.0) * max(A.shape) * np.finfo(float).eps
            inv = np.divide(1.0, S, out=np.zeros_like(S), where=cut < S)
        sigma = float(S[-1]) if A.shape[1] >= A.shape[0] and S.size else 0.0
        return Vt.T @ (inv * (U.T @ b)), sigma

    def within_limits(self, q: np.ndarray) -> np.ndarray:
        """``q`` ``(nq,)`` with its position-limited coordinates clipped into [lower, upper], in place: the step
        q + Δt q̇ of a joint sent to its bound can land one rounding error beyond it."""
        b = self.bounds
        q[b.iq] = np.clip(q[b.iq], b.lower, b.upper)
        return q

    def __call__(
        self, A: np.ndarray, b: np.ndarray, q: np.ndarray, dt: float
    ) -> tuple[np.ndarray, float, np.ndarray | None]:
        """(q̇, σ_min, coordinates held at a bound, or None): the unconstrained solution if it lies in the box,
        otherwise the box QP's."""
        x, sigma = self.unconstrained(A, b)
        if not self.bounds.bounded:
            return x, sigma, None
        lo, hi = self.bounds(q, dt)
        if np.all((x >= lo) & (x <= hi)):
            return x, sigma, None
        H = A.T @ A
        H[np.diag_indices_from(H)] += self.damping
        x = box_qp(H, -(A.T @ b), lo, hi, method=self.method)
        scale = 1e-9 * np.maximum(1.0, np.abs(x))
        return x, sigma, (np.abs(x - lo) <= scale) | (np.abs(x - hi) <= scale)


def _checked_trajectory(trajectory: Any) -> SE3Trajectory:
    if not isinstance(trajectory, SE3Trajectory):
        raise InvalidArgument(
            "trajectory: expected an object with duration, pose(t) -> pin.SE3 and velocity(t) -> (6,) "
            f"(robokit.ik.straight_line / circle), received {type(trajectory).__name__}"
        )
    return trajectory


def _options(options: Any, gain: Any, dt: Any) -> TrackingOptions:
    """``options`` (default :class:`TrackingOptions`) with the ``gain`` / ``dt`` shortcuts applied."""
    if options is None:
        options = TrackingOptions()
    elif not isinstance(options, TrackingOptions):
        raise InvalidArgument(f"options: expected a TrackingOptions, received {type(options).__name__}")
    overrides = {key: value for key, value in (("gain", gain), ("dt", dt)) if value is not None}
    return dataclasses.replace(options, **overrides) if overrides else options


def _start(
    robot: Robot, trajectory: SE3Trajectory, fid: int, q0: Any, box: _BoxStep
) -> tuple[np.ndarray, str]:
    """The start configuration and a note for the reason: ``q0`` checked within the limits, or (None) the
    configuration that puts the frame at M*(0), by :func:`robokit.ik.solve` from ``robot.q0``."""
    if q0 is None:
        target = se3(trajectory.pose(0.0), "trajectory.pose(0)")
        reached = solve(robot, target, fid, q0=robot.q0, rng=0, options=_REACH)
        note = (
            ""
            if reached.success
            else (
                f"; M*(0) not reached from robot.q0 ({reached.position_error:.3g} m, {reached.rotation_error:.3g} rad)"
            )
        )
        return np.array(reached.q, dtype=float), note
    q = configuration(robot, q0, "q0").copy()
    bounds = box.bounds
    qi = q[bounds.iq]
    bad = np.flatnonzero((qi < bounds.lower - 1e-9) | (qi > bounds.upper + 1e-9))
    if bad.size:
        names = bounds.names(robot)
        raise InvalidConfiguration(
            f"q0: outside the joint limits at {', '.join(names[bounds.iv[i]] for i in bad)}"
        )
    return q, ""


def track(
    robot: Robot,
    trajectory: SE3Trajectory,
    frame: str | int,
    *,
    q0: Any = None,
    options: TrackingOptions | None = None,
    gain: float | None = None,
    dt: float | None = None,
) -> TrackingResult:
    """Track M*(t) with the frame ``frame`` by closed-loop inverse kinematics (§4.2, corrected; see the module).

    At each t_k = k Δt, on the :class:`~robokit.ik.configuration.Configuration` of q_k: the task
    ``FrameTask(M*(t_k), frame, gain=λ, velocity=ν*(t_k))`` gives J_e q̇ = Jlog6(D) Ad(D⁻¹) ν*(t_k) − λ e, solved
    by damped least squares (a box QP when a joint position or velocity limit binds); q_{k+1} = q_k ⊕ q̇_k Δt.

    Args:
        robot: the robot. trajectory: an :class:`SE3Trajectory` (:func:`straight_line`, :func:`circle`).
        frame: the tracking frame (name or index).
        q0: start configuration ``(nq,)`` within the limits. Default: the configuration that puts the frame at
            M*(0), found by :func:`robokit.ik.solve` from ``robot.q0`` (one start, no restart: no initial error
            when M*(0) is reachable from there).
        options: the :class:`TrackingOptions` (gain, step, law, tolerances, limits); default ``TrackingOptions()``.
        gain, dt: shortcuts that override ``options.gain`` and ``options.dt``:
            ``track(robot, line, "panda_hand", gain=10.0, dt=1e-3)``.

    Returns:
        the :class:`TrackingResult`. A singular configuration or a limit that blocks the motion makes the error
        grow: ``success=False`` with the reason (time, error, limited joints, σ_min(J_e)). Never raises for it.

    Raises:
        InvalidArgument: not a robot, a trajectory or options; bad gain/dt (λΔt ≥ 2); a velocity limit ≤ 0.
        FrameNotFound: unknown frame. DimensionError, NonFiniteInput, InvalidConfiguration: bad q0, q0 outside
        the limits, a velocity limit of the wrong size, or a trajectory returning a bad pose or velocity.
    """
    from robokit.robot import Robot  # deferred: robokit.robot is imported by robokit/__init__

    if not isinstance(robot, Robot):
        raise InvalidArgument(f"robot: expected a robokit.Robot, received {type(robot).__name__}")
    traj = _checked_trajectory(trajectory)
    fid = robot.frame_id(frame)
    opts = _options(options, gain, dt)
    lam, h = opts.gain, opts.dt
    span = scalar(traj.duration if opts.duration is None else opts.duration, "duration", nonnegative=True)
    box = _BoxStep(robot, opts.damping, opts.velocity_limit)
    q, note = _start(robot, traj, fid, q0, box)

    model = robot.model
    n = math.floor(span / h + 1e-9)
    T = n + 1
    qs = np.empty((T, model.nq))
    vs = np.empty((T, model.nv))
    errors = np.empty((T, 6))
    position_error = np.empty(T)
    rotation_error = np.empty(T)
    pos = np.empty((T, 3))
    target_pos = np.empty((T, 3))
    at_limit = np.zeros((T, model.nv), dtype=bool)
    sigmas = np.empty(T)
    normalize = robot.has_normalized_joints
    exact, feedforward = opts.law == "exact", opts.feedforward
    for k in range(T):
        t = k * h
        Md = se3(traj.pose(t), f"trajectory.pose({t:.6g})")
        nu_d = vector(traj.velocity(t), 6, f"trajectory.velocity({t:.6g})")
        configuration_k = Configuration(robot, q, check=False)
        task = FrameTask(Md, fid, gain=lam, velocity=nu_d if feedforward and exact else None)
        e = task.compute_error(configuration_k)
        if exact:
            A, b = task.compute_terms(configuration_k)
        else:  # the notes' ė ≈ J q̇ − ν*: the task's error, the LOCAL Jacobian
            A = configuration_k.jacobian(fid, "local")
            b = nu_d - lam * e if feedforward else -lam * e
        qs[k], errors[k] = q, e
        position_error[k], rotation_error[k] = task.measure(configuration_k)
        pos[k], target_pos[k] = configuration_k.placement(fid).translation, Md.translation
        x, sigmas[k], active = box(A, b, q, h)
        vs[k] = x
        if active is not None:
            at_limit[k] = active
        if k < n:
            q = box.within_limits(pin.integrate(model, q, x * h))
            if normalize:
                q = pin.normalize(model, q)

    tol_p, tol_r = opts.position_tolerance, opts.rotation_tolerance
    settle = opts.settling_time
    if settle is None:
        decades = max(
            0.0,
            math.log(max(position_error[0] / tol_p, 1e-300)),
            math.log(max(rotation_error[0] / tol_r, 1e-300)),
        )
        settle = 0.0 if decades == 0.0 else (decades + 1.0) / lam
    t_arr = np.arange(T) * h
    success, reason = _verdict(
        t_arr, position_error, rotation_error, at_limit, sigmas, settle, opts, box.bounds.names(robot)
    )
    arrays = (t_arr, qs, vs, errors, position_error, rotation_error, pos, target_pos, at_limit, sigmas)
    for arr in arrays:
        arr.flags.writeable = False
    return TrackingResult(*arrays, dt=h, settling_time=settle, success=success, reason=reason + note)


def _verdict(
    t: np.ndarray,
    position_error: np.ndarray,
    rotation_error: np.ndarray,
    at_limit: np.ndarray,
    sigmas: np.ndarray,
    settle: float,
    opts: TrackingOptions,
    names: list[str],
) -> tuple[bool, str]:
    """(success, reason): every judged sample within the tolerances; else the first sample that is not and
    the worst one, each with its likely cause over the 1/λ before it (limited joints, small σ_min(J_e))."""
    tol_p, tol_r = opts.position_tolerance, opts.rotation_tolerance
    judged = np.flatnonzero(t >= settle - 1e-12)
    if judged.size == 0:
        return False, f"nothing to judge: the settling time {settle:.3g} s exceeds the duration {t[-1]:.3g} s"
    pe, re = position_error[judged], rotation_error[judged]
    measured = (
        f"max position error {pe.max():.3g} m, rotation error {re.max():.3g} rad after t = {settle:.3g} s"
    )
    bad = np.flatnonzero((pe > tol_p) | (re > tol_r))
    if bad.size == 0:
        return True, f"tracked: {measured}"
    span = max(1, round(1.0 / (opts.gain * opts.dt)))

    def cause(k: int) -> str:
        window = slice(max(0, k - span), k + 1)
        causes = []
        limited = np.flatnonzero(at_limit[window].any(axis=0))
        if limited.size:
            causes.append(f"joint limit reached by {', '.join(names[i] for i in limited)}")
        sig = float(sigmas[window].min())
        if sig < SINGULAR_SIGMA:
            causes.append(f"near a singular configuration (σ_min(J_e) = {sig:.2g})")
        return "; ".join(causes) or "the motion is too fast for this gain and step (error O(Δt/λ))"

    first = int(judged[bad[0]])
    worst = int(judged[np.argmax(np.maximum(pe / tol_p, re / tol_r))])
    reason = (
        f"error beyond the tolerances ({tol_p:g} m, {tol_r:g} rad) from t = {t[first]:.4g} s "
        f"({position_error[first]:.3g} m, {rotation_error[first]:.3g} rad): {cause(first)}"
    )
    if worst != first:
        reason += (
            f"; worst at t = {t[worst]:.4g} s ({position_error[worst]:.3g} m, {rotation_error[worst]:.3g} rad): "
            f"{cause(worst)}"
        )
    return False, f"{reason}; {measured}"
