"""Integrating the equation of motion on the configuration manifold (§5.2, direct dynamics in time).

The state is (q, q̇) with q on the configuration manifold 𝒬 (quaternions, unit complex numbers) and q̇ in its
tangent space; a step moves q with ``pin.integrate`` (q ⊕ δ, the exponential map of each joint), never by
adding vectors to quaternions. Within a step the torque τ is held (zero-order hold, as a digital controller
does), and q̈ = f(t, q, q̇, τ) is by default the articulated-body algorithm (:mod:`robokit.dynamics.direct`).

- :func:`semi_implicit_euler`  q̇' = q̇ + Δt f(q, q̇),  q' = q ⊕ Δt q̇'  (first order). With a constant M
  (a single pendulum) it is symplectic Euler and the energy error stays bounded; with M(q) (the double
  pendulum) this velocity form is not symplectic and the energy drifts slowly, at a rate ∝ Δt.
- :func:`rk4`  the classical fourth-order Runge–Kutta scheme carried onto the manifold [Munthe-Kaas 1999]:
  every stage is q₀ ⊕ Θ, and the stage velocities are pulled back to the tangent space at q₀ by the Jacobian of
  the difference, Θ̇ = ∂(q₁ ⊖ q₀)/∂q₁ · q̇ (``pin.dDifference``, the inverse of the right Jacobian of exp), so
  the order stays 4 for free-flyers and spherical joints too. For models whose joints are all vector spaces
  or S¹ this Jacobian is the identity and is skipped. Pinocchio 4.1's ``dDifference`` on SO(3)/SE(3) is
  accurate to only ~1e-8 for rotation increments of 1e-4–1e-2 rad, so on free bodies the RK4 error levels
  off near 1e-11 (relative) below steps of a few ms instead of decreasing as Δt⁴.
- :func:`simulate`  the loop without contacts: a controller τ = u(t, q, q̇), fixed steps Δt, a
  :class:`Trajectory` that ``Viewer.animate(traj)`` plays.

Time steps and durations are keyword-only everywhere: ``rk4(robot, q, v, tau, dt=1e-3)``,
``simulate(robot, q0, v0, controller, dt=1e-3, duration=1.0)``.

Contact models plug in through ``simulate(..., acceleration=f)``: any ``f(t, q, q̇, τ) -> q̈`` replaces ABA.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import reference_frame
from robokit._validate import _as_float_array, all_finite, choice, configuration, scalar, tangent
from robokit.dynamics.equations_of_motion import unsupported
from robokit.dynamics.forces import Forces, in_joint_frames, resolve
from robokit.errors import DimensionError, InvalidArgument
from robokit.results import Sampled

if TYPE_CHECKING:
    from robokit.robot import Robot

#: u(t, q, q̇) -> τ ``(nv,)``.
Controller = Callable[[float, np.ndarray, np.ndarray], Any]
#: f(t, q, q̇, τ) -> q̈ ``(nv,)``.
Acceleration = Callable[[float, np.ndarray, np.ndarray, np.ndarray], np.ndarray]

#: The integrators of :func:`simulate`.
INTEGRATORS = ("rk4", "semi_implicit_euler")

_ARG1 = pin.ArgumentPosition.ARG1


@dataclass(frozen=True)
class Trajectory(Sampled):
    """A simulated motion sampled every ``dt``: ``t[k] = k·dt``, state (``q[k]``, ``v[k]``), torque ``tau[k]``
    applied on [t[k], t[k+1]) (the last row is the controller's output at the final state).

    Arrays are read-only. ``success`` is False when the simulation stopped early (``reason`` says why: the
    state became non-finite); the arrays then end at the last finite state.
    """

    t: np.ndarray  #: (T,) [s]
    q: np.ndarray  #: (T, nq)
    v: np.ndarray  #: (T, nv)
    tau: np.ndarray  #: (T, nv)
    dt: float
    integrator: str
    success: bool
    reason: str


def _flat(model: pin.Model) -> bool:
    """True when every joint's configuration space is a vector space or S¹ (then ∂(q₁ ⊖ q₀)/∂q₁ = I)."""
    return all(j.nq == j.nv or (j.nq == 2 and j.nv == 1) for j in model.joints[1:])


def _default_acceleration(
    robot: Robot, forces: Forces | Callable[..., Any] | None, reference: Any
) -> Acceleration:
    """ABA with the external forces. A mapping is checked and copied once (changing it later has no
    effect); forces fixed in their frames are converted once, world-referenced ones at each stage (their
    local expression moves with q). A callable ``forces(t, q, v) -> mapping | None`` is called at each stage."""
    model, data = robot.model, robot.data
    aba = pin.aba
    rf = reference_frame(reference)  # checked even without forces: a bad reference is an error
    if forces is None:
        return lambda t, q, v, tau: aba(model, data, q, v, tau)
    if callable(forces):
        force_fn = forces

        def with_forces(t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
            current = force_fn(t, q, v)
            if current is None:
                return aba(model, data, q, v, tau)
            return aba(model, data, q, v, tau, in_joint_frames(robot, q, resolve(robot, current), rf))

        return with_forces
    resolved = resolve(robot, forces)
    if rf == pin.ReferenceFrame.LOCAL:
        fext = in_joint_frames(robot, robot.neutral(), resolved, rf)
        return lambda t, q, v, tau: aba(model, data, q, v, tau, fext)
    return lambda t, q, v, tau: aba(model, data, q, v, tau, in_joint_frames(robot, q, resolved, rf))


def _euler_step(
    model: pin.Model, f: Acceleration, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    v_next = v + dt * f(t, q, v, tau)
    return pin.integrate(model, q, dt * v_next), v_next


def _rk4_step(
    model: pin.Model,
    f: Acceleration,
    t: float,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    dt: float,
    flat: bool,
) -> tuple[np.ndarray, np.ndarray]:
    integrate = pin.integrate
    h = 0.5 * dt
    a1 = f(t, q, v, tau)
    k1 = v
    q2, v2 = integrate(model, q, h * k1), v + h * a1
    a2 = f(t + h, q2, v2, tau)
    k2 = v2 if flat else pin.dDifference(model, q, q2, _ARG1) @ v2
    q3, v3 = integrate(model, q, h * k2), v + h * a2
    a3 = f(t + h, q3, v3, tau)
    k3 = v3 if flat else pin.dDifference(model, q, q3, _ARG1) @ v3
    q4, v4 = integrate(model, q, dt * k3), v + dt * a3
    a4 = f(t + dt, q4, v4, tau)
    k4 = v4 if flat else pin.dDifference(model, q, q4, _ARG1) @ v4
    sixth = dt / 6.0
    return integrate(model, q, sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)), v + sixth * (
        a1 + 2.0 * a2 + 2.0 * a3 + a4
    )


def _advance(
    model: pin.Model,
    integrator: str,
    f: Acceleration,
    t: float,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    dt: float,
    flat: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """One step of ``integrator``, Pinocchio's unsupported-joint RuntimeError turned into robokit's."""
    try:
        if integrator == "rk4":
            return _rk4_step(model, f, t, q, v, tau, dt, flat)
        return _euler_step(model, f, t, q, v, tau, dt)
    except RuntimeError as exc:
        raise unsupported(exc) from exc


def _one_step(
    integrator: str, robot: Robot, q: Any, v: Any, tau: Any, dt: Any, forces: Any, reference: Any, t: Any
) -> tuple[np.ndarray, np.ndarray]:
    q, v, tau = configuration(robot, q), tangent(robot, v, "v"), tangent(robot, tau, "tau")
    h, t = scalar(dt, "dt", positive=True), scalar(t, "t")
    f = _default_acceleration(robot, forces, reference)
    return _advance(robot.model, integrator, f, t, q, v, tau, h, _flat(robot.model))


def semi_implicit_euler(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    *,
    dt: Any,
    forces: Forces | Callable[..., Any] | None = None,
    reference: Any = "local",
    t: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """One step q̇' = q̇ + Δt·ABA(q, q̇, τ), q' = q ⊕ Δt·q̇' (``dt`` [s] > 0, keyword-only) at time ``t`` [s]
    (read by time-varying ``forces(t, q, v)``); returns (q', q̇')."""
    return _one_step("semi_implicit_euler", robot, q, v, tau, dt, forces, reference, t)


def rk4(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    *,
    dt: Any,
    forces: Forces | Callable[..., Any] | None = None,
    reference: Any = "local",
    t: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """One fourth-order Runge–Kutta step on the manifold [Munthe-Kaas 1999] with τ held (``dt`` [s] > 0,
    keyword-only), from time ``t`` [s] (read by time-varying ``forces(t, q, v)``); returns (q', q̇')."""
    return _one_step("rk4", robot, q, v, tau, dt, forces, reference, t)


def _checked(robot: Robot, acceleration: Acceleration) -> Acceleration:
    """The user's ``f(t, q, v, τ)`` with its output copied (RK4 keeps the four stage accelerations: a hook
    that reuses one buffer must not overwrite them) and checked for shape (not finiteness: a diverging model
    ends the simulation with ``success=False`` instead)."""
    shape = robot.v_shape

    def f(t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        a = np.array(_as_float_array(acceleration(t, q, v, tau), f"acceleration output at t = {t:.6g} s"))
        if a.shape != shape:
            raise DimensionError(f"acceleration output at t = {t:.6g} s", shape, a.shape)
        return a

    return f


def _controller(robot: Robot, controller: Controller | Any | None) -> Controller:
    if controller is None:
        zero = np.zeros(robot.nv)
        return lambda t, q, v: zero
    if callable(controller):
        return controller
    tau = tangent(robot, controller, "controller (a constant torque)")
    return lambda t, q, v: tau


def simulate(
    robot: Robot,
    q0: Any,
    v0: Any,
    controller: Controller | Any | None = None,
    *,
    dt: float,
    duration: float,
    integrator: str = "rk4",
    forces: Forces | Callable[..., Any] | None = None,
    reference: Any = "local",
    acceleration: Acceleration | None = None,
    max_speed: float = 1e4,
) -> Trajectory:
    """Simulate the robot without contacts from (q0, v0) for ``duration`` [s] with fixed steps ``dt`` [s].

    Gravity: uses ``robot.model.gravity`` (default [0, 0, −9.81] m/s²; set it with
    ``robokit.load(..., gravity=…)`` or ``robot.model.gravity``); an ``acceleration`` hook
    replaces ABA and with it this gravity.

    Args:
        robot: the robot.
        q0: initial configuration ``(nq,)``; v0: initial velocity ``(nv,)``.
        controller: ``u(t, q, v) -> τ (nv,)`` called once per step (τ held over the step), a constant
            ``(nv,)`` torque, or ``None`` for zero torque (the passive motion).
        dt: step [s] > 0. duration: [s] > 0; the trajectory has ⌈duration/dt⌉ + 1 samples. Both are
            keyword-only (``simulate(robot, q0, v0, controller, dt=1e-3, duration=1.0)``), as every time step
            and duration in robokit.
        integrator: ``"rk4"`` (default) or ``"semi_implicit_euler"``.
        forces: external forces ``{frame: force}`` held during the simulation (see
            :mod:`robokit.dynamics.forces`), or ``forces(t, q, v) -> mapping | None`` for time-varying ones.
        reference: frame of the forces: ``"local"``, ``"world"``, ``"local_world_aligned"``.
        acceleration: ``f(t, q, v, τ) -> q̈`` replacing ABA (where contact models plug in); ``forces`` must
            then be ``None``.
        max_speed: bound on every |q̇ᵢ| [rad/s or m/s]; beyond it the integration has diverged.

    Returns:
        the :class:`Trajectory`. If the integration diverges (a stiff system with too large a step: some
        |q̇ᵢ| > ``max_speed``, or a non-finite state), the simulation stops at the last sample before with
        ``success=False`` and the reason.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q0, v0, or a controller output of the wrong
        size. InvalidArgument: bad dt, duration, integrator, or both ``forces`` and ``acceleration``.
    """
    q = configuration(robot, q0, "q0").copy()
    v = tangent(robot, v0, "v0").copy()
    h = scalar(dt, "dt", positive=True)
    span = scalar(duration, "duration", positive=True)
    speed_bound = scalar(max_speed, "max_speed", positive=True)
    integrator = choice(integrator, INTEGRATORS, "integrator")
    if acceleration is not None and forces is not None:
        raise InvalidArgument("give external forces either as `forces` or inside `acceleration`, not both")
    if acceleration is not None and not callable(acceleration):
        raise InvalidArgument(f"acceleration: expected f(t, q, v, tau) -> q̈, received {acceleration!r}")
    reference_frame(reference)  # checked even where unused (no forces, or an acceleration hook)
    if forces is not None and not (callable(forces) or isinstance(forces, Mapping)):
        raise InvalidArgument(f"forces: expected a mapping or a callable, received {type(forces).__name__}")
    f = (
        _checked(robot, acceleration)
        if acceleration is not None
        else _default_acceleration(robot, forces, reference)
    )
    u = _controller(robot, controller)
    model = robot.model
    flat = _flat(model)
    normalize = robot.has_normalized_joints
    n_steps = max(1, math.ceil(span / h - 1e-9))
    qs, vs, taus = [q], [v], []
    success, reason = True, f"{n_steps} steps of {h:g} s"
    for k in range(n_steps + 1):
        t = k * h
        tau = tangent(robot, u(t, q, v), f"controller output at t = {t:.6g} s")
        taus.append(tau.copy())
        if k == n_steps:
            break
        q, v = _advance(model, integrator, f, t, q, v, tau, h, flat)
        speed = float(np.abs(v).max(initial=0.0))
        if not (all_finite(q) and speed <= speed_bound):  # NaN speeds fail the comparison too
            what = (
                f"|q̇ᵢ| reached {speed:.3g} > max_speed = {speed_bound:g}"
                if all_finite(q) and math.isfinite(speed)
                else "the state became non-finite"
            )
            success = False
            reason = f"diverged at t = {(k + 1) * h:.6g} s: {what} (step too large, or M(q) singular?)"
            break
        if normalize:
            q = pin.normalize(model, q)
        qs.append(q)
        vs.append(v)
    T = len(qs)
    t_arr, q_arr, v_arr, tau_arr = np.arange(T) * h, np.array(qs), np.array(vs), np.array(taus[:T])
    for arr in (t_arr, q_arr, v_arr, tau_arr):
        arr.flags.writeable = False
    return Trajectory(
        t_arr, q_arr, v_arr, tau_arr, dt=h, integrator=integrator, success=success, reason=reason
    )
