"""Soft contact (§5.3): a spring-damper per contact, and why its stiffness limits the time step.

Per point contact, with p the signed normal distance (:func:`robokit.contact.gap`, < 0 when penetrating) and
ṗ = σ_n its normal velocity (the normal row of J_c q̇),

    λ_n = max(−k p − b ṗ, 0)                                                               (5.3.1)

and, while the contact pushes (λ_n > 0), a damped tangential part λ_T = −b_t σ_T capped to Coulomb's cone
‖λ_T‖ ≤ μ λ_n when the contact has a μ. A frame contact is a 6-D spring-damper on its position error e
(:func:`robokit.contact.position_error`, log₆ of the anchor's pose to C's), λ = −k e − b J_c q̇, bilateral (the
same k [N/m] and [N·m/rad], b [N·s/m] and [N·m·s/rad] on every axis). The motion is then the free dynamics
with these forces, q̈ = ABA(q, q̇, τ + J_cᵀλ) [Featherstone 1983]: no solve, the forces are explicit.

**The stiffness lesson** (§5.3: "it requires a very stable integrator, since the equation is stiff"). Near a
resting state the springs act on the contact coordinates s = J_c q through Delassus' matrix G_c = J_c M⁻¹ J_cᵀ:
the linearised motion is s̈ = −G_s (k s + b ṡ) on the sprung rows (normal rows of point contacts, every row of
frame contacts; G_s their block of G_c), one oscillator ẍ + b g ẋ + k g x = 0 per eigenvalue g of G_s, of
frequency ω = √(k g) (the contact's effective mass is 1/g: 1/G_nn for a single contact) and damping ratio
ζ = b g / (2ω) = b√g / (2√k). Semi-implicit (symplectic) Euler, the simulator's step, updates
v⁺ = v + dt(−ω²x − 2ζω v), x⁺ = x + dt v⁺: with h = ω dt and u = v/ω its matrix is

    A = [[1 − h², h(1 − 2ζh)], [−h, 1 − 2ζh]],   trace T = 2 − h² − 2ζh,   det D = 1 − 2ζh,

and a 2×2 recursion is stable iff |D| < 1 and |T| < 1 + D (Jury's conditions): 2ζh < 2 and h² + 4ζh < 4, the
second being the binding one, so

    dt < (2/ω) (√(1 + ζ²) − ζ)         (dt < 2/ω = 2/√(k g) without damping; damping lowers it),

the smallest over the modes being that of the largest g (both ω and ζ grow with g). The bound shrinks as
k^(−1/2): a contact 100 times stiffer needs a 10 times shorter step. A tangential damper adds the mode
v⁺ = (1 − dt b_t g_T) v, stable iff dt < 2/(b_t g_T) (g_T the largest eigenvalue of the tangential block; the
two bounds are combined by their minimum, exact when the blocks do not couple). :func:`largest_stable_step`
evaluates the bound, :func:`measure_stable_step` finds it by simulation (bisection on dt).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import Contact, contact_residuals
from robokit.contact.delassus import delassus_dense
from robokit.contact.kinematics import (
    Resolved,
    check_contacts,
    gap_raw,
    jacobian_raw,
    position_error_raw,
    resolve,
)
from robokit.errors import InvalidArgument
from robokit.results import ContactSolution

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "StableStep",
    "largest_stable_step",
    "measure_stable_step",
    "soft",
    "soft_forces_raw",
    "soft_raw",
    "stable_step_bound",
]


def soft_forces_raw(
    data: pin.Data,
    resolved: list[Resolved],
    J: np.ndarray,
    v: np.ndarray,
    stiffness: float,
    damping: float,
    tangential_damping: float,
) -> np.ndarray:
    """λ of (5.3.1) per contact (see the module docstring), after ``pin.computeJointJacobians`` at q, with
    J = J_c(q)."""
    sigma = J @ v
    lam = np.zeros(J.shape[0])
    points = [r for r in resolved if r.contact.kind == "point"]
    gaps = gap_raw(data, points) if points else np.zeros(0)
    frames = [r for r in resolved if r.contact.kind == "frame"]
    errors = position_error_raw(data, resolved) if frames else None
    i = 0
    for r in resolved:
        s = sigma[r.rows]
        if r.contact.kind == "frame":
            assert errors is not None
            lam[r.rows] = -stiffness * errors[r.rows] - damping * s
            continue
        normal = max(-stiffness * float(gaps[i]) - damping * float(s[2]), 0.0)
        i += 1
        if normal == 0.0:
            continue
        tangential = -tangential_damping * s[:2]
        mu = r.contact.mu
        if mu is not None:
            norm = math.hypot(float(tangential[0]), float(tangential[1]))
            if norm > mu * normal:
                tangential = tangential * (mu * normal / norm)
        start = r.rows.start
        lam[start : start + 2] = tangential
        lam[start + 2] = normal
    return lam


def soft_raw(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    resolved: list[Resolved],
    *,
    stiffness: float,
    damping: float,
    tangential_damping: float = 0.0,
) -> ContactSolution:
    """:func:`soft` on checked arrays and resolved contacts (no validation, for loops)."""
    start = time.perf_counter()
    pin.computeJointJacobians(model, data, q)  # also the placements gap and position_error read
    J = jacobian_raw(model, data, resolved)
    lam = soft_forces_raw(data, resolved, J, v, stiffness, damping, tangential_damping)
    generalized = J.T @ lam
    a = pin.aba(model, data, q, v, tau + generalized).copy()
    dynamics = float(np.max(np.abs(pin.rnea(model, data, q, v, a) - tau - generalized)))
    contacts = tuple(r.contact for r in resolved)
    # the cone is checked where the contact has a μ (a point contact without μ has no tangential bound)
    checked = lam.copy()
    for r in resolved:
        if r.contact.kind == "point" and r.contact.mu is None:
            checked[r.rows.start : r.rows.start + 2] = 0.0
    residuals = contact_residuals(checked, np.zeros_like(lam), contacts, unilateral=True, dynamics=dynamics)
    return ContactSolution(
        acceleration=a,
        velocity=None,
        forces=lam,
        contacts=contacts,
        residuals=residuals,
        iterations=1,
        converged=bool(np.all(np.isfinite(a))),
        method="soft",
        time_s=time.perf_counter() - start,
    )


def _gains(stiffness: Any, damping: Any, tangential_damping: Any) -> tuple[float, float, float]:
    return (
        _validate.scalar(stiffness, "stiffness", nonnegative=True),
        _validate.scalar(damping, "damping", nonnegative=True),
        _validate.scalar(tangential_damping, "tangential_damping", nonnegative=True),
    )


def soft(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    *,
    stiffness: float,
    damping: float,
    tangential_damping: float = 0.0,
) -> ContactSolution:
    """Soft contact dynamics (§5.3): λ_n = max(−k p − b ṗ, 0) (5.3.1) per point contact (with the damped,
    cone-capped tangential part), a 6-D spring-damper per frame contact, and q̈ = ABA(q, q̇, τ + J_cᵀλ).

    Args:
        robot, q, v, tau: the robot, its state and the joint torques τ ``(nv,)``.
        contacts: the contacts; p is :func:`robokit.contact.gap` (the anchor's normal distance, or
            −``penetration`` for a contact without an anchor), ṗ the normal row of J_c q̇.
        stiffness: k ≥ 0 [N/m]. damping: b ≥ 0 [N·s/m].
        tangential_damping: b_t ≥ 0 [N·s/m]: λ_T = −b_t σ_T while λ_n > 0, within μ λ_n if the contact has μ.

    Returns:
        A :class:`~robokit.results.ContactSolution` (method ``"soft"``) with ``.acceleration`` q̈ and
        ``.forces`` λ; its residuals are the dynamics ‖M q̈ + C q̇ + G − τ − J_cᵀλ‖∞ and the cone violation
        (0 by construction) — the rest is 0: a soft contact constrains nothing.

    Raises:
        InvalidArgument: no contacts, negative gains. FrameNotFound: an unknown frame. DimensionError,
            NonFiniteInput, InvalidConfiguration: bad q, v, τ or gains.
    """
    q = _validate.configuration(robot, q)
    v = _validate.tangent(robot, v, "v")
    tau = _validate.vector(tau, robot.nv, "tau")
    k, b, bt = _gains(stiffness, damping, tangential_damping)
    resolved = resolve(robot, check_contacts(contacts))
    return soft_raw(
        robot.model, robot.data, q, v, tau, resolved, stiffness=k, damping=b, tangential_damping=bt
    )


# -- the largest stable step ---------------------------------------------------------------------------------


class StableStep(NamedTuple):
    """The largest stable semi-implicit Euler step of the linearised soft contacts (module docstring)."""

    dt: float  #: the bound [s] of the coupled system (the largest eigenvalue of the sprung block of G_c)
    omega: float  #: ω = √(k g_max) [rad/s] of that mode
    damping_ratio: float  #: its ζ = b √g_max / (2√k)
    per_contact: (
        np.ndarray
    )  #: each contact's own bound [s], from its diagonal block of G_c (1/G_nn: its mass)


def stable_step_bound(omega: float, damping_ratio: float = 0.0) -> float:
    """(2/ω)(√(1 + ζ²) − ζ) [s]: the largest stable semi-implicit Euler step of ẍ + 2ζω ẋ + ω² x = 0 (module
    docstring; 2/ω for ζ = 0)."""
    omega = _validate.scalar(omega, "omega", positive=True)
    zeta = _validate.scalar(damping_ratio, "damping_ratio", nonnegative=True)
    return 2.0 / omega * (math.sqrt(1.0 + zeta * zeta) - zeta)


def _mode_bound(g: float, k: float, b: float) -> tuple[float, float, float]:
    if g <= 0.0:
        return math.inf, 0.0, 0.0
    omega = math.sqrt(k * g)
    zeta = b * g / (2.0 * omega)
    return 2.0 / omega * (math.sqrt(1.0 + zeta * zeta) - zeta), omega, zeta


def largest_stable_step(
    robot: Robot,
    q: Any,
    contacts: Sequence[Contact],
    *,
    stiffness: float,
    damping: float = 0.0,
    tangential_damping: float = 0.0,
) -> StableStep:
    """The largest time step for which semi-implicit Euler keeps the soft contacts of :func:`soft` stable,
    linearised at q with every contact pushing: dt < (2/ω)(√(1 + ζ²) − ζ), ω = √(k g), ζ = b√g/(2√k), with g
    the largest eigenvalue of the sprung block of G_c (derivation in the module docstring), and the tangential
    dampers' dt < 2/(b_t g_T).

    Raises:
        InvalidArgument: stiffness ≤ 0, negative damping, no contacts. FrameNotFound: an unknown frame.
    """
    q = _validate.configuration(robot, q)
    k = _validate.scalar(stiffness, "stiffness", positive=True)
    _, b, bt = _gains(k, damping, tangential_damping)
    resolved = resolve(robot, check_contacts(contacts))
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, q)
    G = delassus_dense(model, data, q, jacobian_raw(model, data, resolved))
    sprung, tangential, per_contact = [], [], []
    for r in resolved:
        rows = list(range(r.rows.start, r.rows.stop))
        block = rows if r.contact.kind == "frame" else rows[2:]
        sprung += block
        tangential += [] if r.contact.kind == "frame" else rows[:2]
        g_own = float(np.max(np.linalg.eigvalsh(G[np.ix_(block, block)])))
        per_contact.append(_mode_bound(g_own, k, b)[0])
    g_max = float(np.max(np.linalg.eigvalsh(G[np.ix_(sprung, sprung)])))
    dt, omega, zeta = _mode_bound(g_max, k, b)
    if bt > 0.0 and tangential:
        g_t = float(np.max(np.linalg.eigvalsh(G[np.ix_(tangential, tangential)])))
        if g_t > 0.0:
            dt = min(dt, 2.0 / (bt * g_t))
    return StableStep(dt, omega, zeta, np.array(per_contact))


def _energy(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, resolved: list[Resolved], k: float
) -> float:
    """Kinetic + gravity + spring energy [J] (after nothing: runs its kinematics)."""
    kinetic = pin.computeKineticEnergy(model, data, q, v)
    potential = pin.computePotentialEnergy(model, data, q)  # forward kinematics at q done here
    points = [r for r in resolved if r.contact.kind == "point"]
    spring = 0.0
    if points:
        p = np.minimum(gap_raw(data, points), 0.0)
        spring += 0.5 * k * float(p @ p)
    if len(points) < len(resolved):
        e = position_error_raw(data, [r for r in resolved if r.contact.kind == "frame"])
        spring += 0.5 * k * float(e @ e)
    return float(kinetic + potential + spring)


def _stable(
    robot: Robot,
    q0: np.ndarray,
    v0: np.ndarray,
    tau: np.ndarray,
    resolved: list[Resolved],
    k: float,
    b: float,
    bt: float,
    dt: float,
    steps: int,
    growth: float,
) -> bool:
    model, data = robot.model, robot.data
    rest = _energy(model, data, q0, np.zeros(model.nv), resolved, k)
    start = _energy(model, data, q0, v0, resolved, k) - rest
    q, v = q0.copy(), v0.copy()
    for _ in range(steps):
        pin.computeJointJacobians(model, data, q)
        J = jacobian_raw(model, data, resolved)
        lam = soft_forces_raw(data, resolved, J, v, k, b, bt)
        v = v + dt * pin.aba(model, data, q, v, tau + J.T @ lam)  # semi-implicit Euler: v⁺ first,
        q = pin.integrate(model, q, dt * v)  # then q⁺ = q ⊕ dt v⁺
        if not np.all(np.isfinite(v)):
            return False
    return _energy(model, data, q, v, resolved, k) - rest <= growth * start


def measure_stable_step(
    robot: Robot,
    q: Any,
    v: Any,
    contacts: Sequence[Contact],
    *,
    stiffness: float,
    damping: float,
    tangential_damping: float = 0.0,
    tau: Any = None,
    duration: float = 1.0,
    min_steps: int = 500,
    rtol: float = 1e-3,
    bracket: tuple[float, float] | None = None,
) -> float:
    """The largest stable step [s] of :func:`soft` under semi-implicit Euler, measured: from the equilibrium
    ``q`` (at rest under τ and the springs) with the small initial velocity ``v``, a run of ``duration``
    (at least ``min_steps`` steps) is stable when its final energy above the rest energy E(q, 0) has not grown
    beyond the initial ½ vᵀM v (damped runs decay, unstable ones grow geometrically); bisection on dt to
    ``rtol`` within ``bracket`` (default: 0.5 and 2 times :func:`largest_stable_step`, widened until it
    brackets the change).

    Raises:
        InvalidArgument: non-positive stiffness, duration or rtol, negative damping, a bad bracket.
    """
    q = _validate.configuration(robot, q)
    v = _validate.tangent(robot, v, "v")
    tau = np.zeros(robot.nv) if tau is None else _validate.vector(tau, robot.nv, "tau")
    k = _validate.scalar(stiffness, "stiffness", positive=True)
    _, b, bt = _gains(k, damping, tangential_damping)
    duration = _validate.scalar(duration, "duration", positive=True)
    min_steps = _validate.integer(min_steps, "min_steps", minimum=1)
    rtol = _validate.scalar(rtol, "rtol", positive=True)
    resolved = resolve(robot, check_contacts(contacts))
    if bracket is None:
        guess = largest_stable_step(robot, q, contacts, stiffness=k, damping=b, tangential_damping=bt).dt
        lo, hi = 0.5 * guess, 2.0 * guess
    else:
        if not isinstance(bracket, (tuple, list)) or len(bracket) != 2:
            raise InvalidArgument(f"bracket: expected (dt_lo, dt_hi), received {bracket!r}")
        lo = _validate.scalar(bracket[0], "bracket[0]", positive=True)
        hi = _validate.scalar(bracket[1], "bracket[1]", positive=True)
        if not lo < hi:
            raise InvalidArgument(f"bracket: expected dt_lo < dt_hi, received {bracket!r}")

    def stable(dt: float) -> bool:
        steps = max(min_steps, math.ceil(duration / dt))
        return _stable(robot, q, v, tau, resolved, k, b, bt, dt, steps, 1.0)

    for _ in range(20):
        if stable(lo):
            break
        lo, hi = 0.5 * lo, lo
    for _ in range(20):
        if not stable(hi):
            break
        lo, hi = hi, 2.0 * hi
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return 0.5 * (lo + hi)
