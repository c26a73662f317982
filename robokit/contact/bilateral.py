"""Rigid bilateral contacts (§5.4): the least-action QP (5.4.2), its KKT system (5.4.5), the Schur complement
with Delassus' matrix, Pinocchio's ``constraintDynamics`` and the dual maximum-dissipation QP (§5.4.4).

Every contact holds its frame (6 rows) or point (3 rows) bilaterally: with the free acceleration
q̈_f = M⁻¹(τ − C q̇ − G) (ABA, [Featherstone 1983]) the contact accelerations are held at

    J_c q̈ + γ_c = −K_p e − K_d J_c q̇                                     (5.4.2) with Baumgarte's terms

(e = :func:`robokit.contact.position_error`; K_p = K_d = 0 is the notes' J_c q̈ + γ_c = 0; the gains are
Baumgarte's drift correction [Baumgarte 1972]). Five routes to the same (q̈, λ_c), ``method=``:

- ``"kkt"``: the KKT system (5.4.5) K(q) [q̈; −λ_c] = [M q̈_f; −γ_c], K = [[M, J_cᵀ], [J_c, 0]] with M from the
  CRBA, solved densely as a symmetric indefinite system (LDLᵀ, ``scipy.linalg.solve(assume_a="sym")``).
- ``"schur"``: §5.4.2's elimination, λ_c = −G_c⁻¹ a_{c,f}, with G_c from the constraint Cholesky factorisation
  of §5.4.3 (:func:`robokit.contact.delassus`), then q̈ = q̈_f + M⁻¹J_cᵀλ_c (one more ABA with τ + J_cᵀλ_c).
- ``"pinocchio"``: ``pin.constraintDynamics`` on :func:`robokit.contact.rigid_constraint_models` (its
  Baumgarte corrector carries (K_p, K_d)), ``pin.ProximalSettings`` for its proximal loop.
- ``"primal_qp"``: the least-action QP (5.4.2) min ½‖q̈ − q̈_f‖²_M s.t. J_c q̈ = −γ_c − K_p e − K_d J_c q̇ in
  ProxSuite [Bambade et al. 2022]; with ProxSuite's Lagrangian ½‖q̈ − q̈_f‖²_M + yᵀ(J_c q̈ − b) the
  stationarity M(q̈ − q̈_f) + J_cᵀy = 0 against (5.4.3) gives λ_c = −y.
- ``"dual_qp"``: §5.4.4's min ½λᵀG_cλ + λᵀa_{c,f} (maximum dissipation) in ProxSuite, then q̈ as for "schur".

**Redundant contacts.** When J_c is rank-deficient (a cube on its four corners, point or 6-D; solo12 on four
welded feet) K(q) and G_c are singular: q̈ is still unique, λ_c is not (any λ_c + n with J_cᵀn = 0 gives the
same motion). The rank of J_c is measured (singular values above :data:`RANK_TOLERANCE` σ_max), and a
rank-deficient J_c is solved by the proximal point method on the dual [Rockafellar 1976],

    λ_{k+1} = argmin ½λᵀG_cλ + λᵀa_{c,f} + ρ/2 ‖λ − λ_k‖²,   i.e.   (G_c + ρI) λ_{k+1} = ρλ_k − a_{c,f},

from λ_0 = 0: each step is a regular (damped) solve, the iterates converge to the solution closest to λ_0,
the minimum-norm λ_c = −G_c⁺a_{c,f} (the component of λ in ker G_c = ker J_cᵀ never moves). "kkt" runs it on
[[M, J_cᵀ], [J_c, −ρI]], "schur" on the Cholesky factor of G_c + ρI, "pinocchio" through ProximalSettings(ρ)
(Pinocchio's proximal constrained dynamics [Carpentier, Budhiraja, Mansard 2021]), "dual_qp" through ProxSuite's
primal proximal weight ρ, and "primal_qp" through ProxSuite's own proximal multipliers. The result says so:
``redundant=True``, ``regularization=ρ``.

**Velocity level** (``dt`` given, the simulator's semi-implicit Euler step): v_f = q̇ + dt q̈_f, and the
impulse p = dt λ holds J_c v⁺ = −dt K_p e (the fraction K_p dt² of the position error removed in one step;
K_d has no role there, the contact velocity being set rather than damped):
min ½‖v⁺ − v_f‖²_M s.t. J_c v⁺ = −dt K_p e, its KKT system, G_c p = −dt K_p e − J_c v_f, and Pinocchio's
``impulseDynamics`` (restitution 0) for the "pinocchio" route. ``.velocity`` = v⁺, ``.forces`` = p / dt.

:func:`bilateral` checks its inputs; :func:`bilateral_raw` is the same solve on resolved contacts and checked
arrays, for loops (the simulator).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
import scipy.linalg
from proxsuite import proxqp

from robokit import _validate
from robokit._conventions import Contact, contact_residuals
from robokit.contact.constraints import baumgarte_gains, rigid_constraint_models_raw
from robokit.contact.delassus import delassus_cholesky
from robokit.contact.kinematics import (
    Resolved,
    check_contacts,
    drift_raw,
    jacobian_raw,
    position_error_raw,
    resolve,
)
from robokit.results import ContactResiduals, ContactSolution

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["BILATERAL_METHODS", "bilateral", "bilateral_raw", "contact_rank"]

#: The routes of :func:`bilateral`.
BILATERAL_METHODS = ("kkt", "schur", "pinocchio", "primal_qp", "dual_qp")
#: J_c is rank-deficient when a singular value is below this fraction of the largest one.
RANK_TOLERANCE = 1e-9
#: The automatic proximal weight ρ of redundant contacts, relative to the largest diagonal entry of G_c: each
#: proximal step contracts the error by ρ/(ρ + g) on an eigenvalue g of G_c and costs ~1e-16/ρ in rounding.
PROXIMAL_WEIGHT = 1e-4
#: The proximal iterations stop when ‖λ_{k+1} − λ_k‖∞ ≤ PROXIMAL_TOLERANCE (1 + ‖λ_{k+1}‖∞). Not lower: the
#: rounding-level part of a_{c,f} outside the range of J_c moves λ by ~1e-16 ‖a‖/ρ per step, for ever.
PROXIMAL_TOLERANCE = 1e-11
#: At most this many proximal iterations.
PROXIMAL_MAX_ITERATIONS = 100
#: ProxSuite's absolute tolerance (eps_abs; eps_rel = 0).
QP_TOLERANCE = 1e-12
#: A direct solve is "converged" when its residuals are below this, relative to the size of the terms.
RESIDUAL_TOLERANCE = 1e-8


def contact_rank(J: np.ndarray, tolerance: float = RANK_TOLERANCE) -> int:
    """rank J_c: the number of singular values above ``tolerance`` · σ_max (0 for J_c = 0)."""
    if J.size == 0:
        return 0
    s = np.linalg.svd(J, compute_uv=False)
    return int(np.count_nonzero(s > tolerance * s[0])) if s[0] > 0.0 else 0


class _Solve:
    """The data every route shares: x_f (q̈_f or v_f), J_c, the right-hand side b of J_c x = b, and how to
    turn the contact forces λ into x (one ABA with τ + J_cᵀλ)."""

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        q: np.ndarray,
        v: np.ndarray,
        tau: np.ndarray,
        resolved: list[Resolved],
        baumgarte: tuple[float, float],
        dt: float | None,
    ) -> None:
        self.model, self.data, self.q, self.v, self.tau, self.resolved, self.dt = (
            model,
            data,
            q,
            v,
            tau,
            resolved,
            dt,
        )
        self.baumgarte = baumgarte
        self.a_free = pin.aba(model, data, q, v, tau).copy()
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        self.gamma = drift_raw(model, data, resolved)
        kp, kd = baumgarte
        self.error = position_error_raw(data, resolved) if kp else None
        pin.computeJointJacobians(model, data, q)
        self.J = jacobian_raw(model, data, resolved)
        if dt is None:
            self.x_free = self.a_free
            b = -self.gamma
            if kd:
                b = b - kd * (self.J @ v)
        else:
            self.x_free = v + dt * self.a_free
            b = np.zeros(self.J.shape[0])
        if self.error is not None:
            b = b - (kp if dt is None else kp * dt) * self.error
        self.b = b
        self._M: np.ndarray | None = None

    @property
    def M(self) -> np.ndarray:
        if self._M is None:
            self._M = pin.crba(self.model, self.data, self.q).copy()
        return self._M

    def delassus(self, damping: float = 0.0) -> np.ndarray:
        """G_c (+ damping·I), §5.4.3's constraint Cholesky route."""
        return delassus_cholesky(self.model, self.data, self.q, self.resolved, damping)

    def motion(self, y: np.ndarray) -> np.ndarray:
        """x = x_f + M⁻¹J_cᵀy (y = λ, or the impulse p at the velocity level), by ABA with τ + J_cᵀλ."""
        lam = y if self.dt is None else y / self.dt
        a = pin.aba(self.model, self.data, self.q, self.v, self.tau + self.J.T @ lam)
        return a.copy() if self.dt is None else self.v + self.dt * a

    def auto_weight(self) -> float:
        """ρ for redundant contacts: :data:`PROXIMAL_WEIGHT` · max diag G_c."""
        L = scipy.linalg.cho_factor(self.M, lower=True)
        X = scipy.linalg.solve_triangular(L[0], self.J.T, lower=True)
        scale = float(np.max(np.einsum("ij,ij->j", X, X)))
        return PROXIMAL_WEIGHT * (scale if scale > 0.0 else 1.0)


def _proximal(step: Any, m: int) -> tuple[np.ndarray, int, bool]:
    """λ_{k+1} = step(λ_k) from λ_0 = 0 until the update stalls: (λ, iterations, converged)."""
    lam = np.zeros(m)
    for k in range(1, PROXIMAL_MAX_ITERATIONS + 1):
        new = step(lam)
        change = float(np.max(np.abs(new - lam))) if m else 0.0
        lam = new
        if not np.all(np.isfinite(lam)):
            return lam, k, False
        if change <= PROXIMAL_TOLERANCE * (1.0 + float(np.max(np.abs(lam)))):
            return lam, k, True
    return lam, PROXIMAL_MAX_ITERATIONS, False


def _kkt(s: _Solve, rho: float) -> tuple[np.ndarray, np.ndarray, int, bool, str, float]:
    nv, m = s.J.shape[1], s.J.shape[0]
    M = s.M
    K = np.zeros((nv + m, nv + m))
    K[:nv, :nv] = M
    K[:nv, nv:] = s.J.T
    K[nv:, :nv] = s.J
    top = M @ s.x_free
    if rho == 0.0:
        sol = scipy.linalg.solve(K, np.concatenate([top, s.b]), assume_a="sym", check_finite=False)
        return sol[:nv], -sol[nv:], 1, True, "converged", 0.0
    K[nv:, nv:] = -rho * np.eye(m)
    lu = scipy.linalg.lu_factor(K, check_finite=False)

    def step(lam: np.ndarray) -> np.ndarray:
        return -scipy.linalg.lu_solve(lu, np.concatenate([top, s.b + rho * lam]), check_finite=False)[nv:]

    lam, iterations, ok = _proximal(step, m)
    sol = scipy.linalg.lu_solve(lu, np.concatenate([top, s.b + rho * lam]), check_finite=False)
    return sol[:nv], lam, iterations, ok, "converged" if ok else "max_iterations", rho


def _schur(s: _Solve, rho: float) -> tuple[np.ndarray, np.ndarray, int, bool, str, float]:
    G = s.delassus(rho)  # G_c + ρI
    a = s.J @ s.x_free - s.b  # a_{c,f} (with the Baumgarte terms), J_c v_f − target at the velocity level
    factor = scipy.linalg.cho_factor(G, lower=True, check_finite=False)
    if rho == 0.0:
        lam = scipy.linalg.cho_solve(factor, -a, check_finite=False)
        iterations, ok = 1, True
    else:
        lam, iterations, ok = _proximal(
            lambda lk: scipy.linalg.cho_solve(factor, rho * lk - a, check_finite=False), a.size
        )
    return s.motion(lam), lam, iterations, ok, "converged" if ok else "max_iterations", rho


def _pinocchio_kkt(s: _Solve, rho: float) -> tuple[np.ndarray, np.ndarray, int, bool, str, float]:
    """Pinocchio's KKT forward dynamics ``pin.forwardDynamics(q, q̇, τ, J_c, γ, ρ)`` on robokit's J_c and the
    right-hand side b (J_c q̈ = b ⇔ J_c q̈ + γ = 0 with γ = −b; at the velocity level q̈ = (v⁺ − q̇)/dt and
    γ = (J_c q̇ − b)/dt). It solves (G_c + ρI)λ = −(J_c q̈_f + γ) once; the proximal term ρλ_k enters as γ − ρλ_k."""
    model, data = s.model, s.data
    gamma = -s.b if s.dt is None else (s.J @ s.v - s.b) / s.dt

    def run(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = pin.forwardDynamics(model, data, s.q, s.v, s.tau, s.J, gamma - rho * lam, rho).copy()
        return a, data.lambda_c.copy()

    m = s.J.shape[0]
    if rho == 0.0:
        lam, iterations, ok = run(np.zeros(m))[1], 1, True
    else:
        lam, iterations, ok = _proximal(lambda lk: run(lk)[1], m)
    a, lam = run(lam)
    if s.dt is None:
        return a, lam, iterations, ok, "converged" if ok else "max_iterations", rho
    return s.v + s.dt * a, s.dt * lam, iterations, ok, "converged" if ok else "max_iterations", rho


def _pinocchio(s: _Solve, rho: float) -> tuple[np.ndarray, np.ndarray, int, bool, str, float]:
    if any(r.other_joint for r in s.resolved):
        # body–body contacts: the legacy RigidConstraintModel with a second joint does not hold robokit's
        # constraint (it moves the material point of the other body, robokit the coincident one: measured
        # 0.04 m/s² apart on solo12's foot against its base), so Pinocchio's KKT routine gets robokit's J_c, γ_c
        return _pinocchio_kkt(s, rho)
    model, data = s.model, s.data
    pin.forwardKinematics(model, data, s.q)
    cms, cds = rigid_constraint_models_raw(model, data, s.resolved, s.baumgarte)
    pin.initConstraintDynamics(model, data, cms, cds)
    iterations = 1 if rho == 0.0 else PROXIMAL_MAX_ITERATIONS
    settings = pin.ProximalSettings(PROXIMAL_TOLERANCE, PROXIMAL_TOLERANCE, rho, iterations)
    if s.dt is None:
        x = pin.constraintDynamics(model, data, s.q, s.v, s.tau, cms, cds, settings).copy()
        return x, data.lambda_c.copy(), max(int(settings.iter), 1), True, "converged", rho
    # impulseDynamics solves (G_c + ρI) p = −J_c v⁻ once (its ProximalSettings loop does not iterate: measured)
    # and holds J_c v⁺ = 0: the target b and the proximal term ρ p_k enter through the velocity it is given,
    # v⁻ = v_f − J_c⁺(b + ρ p_k) (J_c⁺ the pseudo-inverse: b and p_k lie in the range of J_c), so that
    # J_c v⁻ = J_c v_f − b − ρ p_k; then v⁺ = v_f + M⁻¹J_cᵀp.
    pinv = np.linalg.pinv(s.J)
    one = pin.ProximalSettings(PROXIMAL_TOLERANCE, PROXIMAL_TOLERANCE, rho, 1)

    def impulse(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = s.x_free - pinv @ (s.b + rho * p)
        out = pin.impulseDynamics(model, data, s.q, u, cms, cds, 0.0, one)
        return out + (s.x_free - u), data.impulse_c.copy()

    if rho == 0.0:
        x, y = impulse(np.zeros(s.J.shape[0]))
        return x, y, 1, True, "converged", rho
    y, iterations, ok = _proximal(lambda p: impulse(p)[1], s.J.shape[0])
    x, y = impulse(y)
    return x, y, iterations, ok, "converged" if ok else "max_iterations", rho


def _qp_status(qp: Any) -> tuple[bool, str]:
    status = qp.results.info.status
    if status == proxqp.PROXQP_SOLVED:
        return True, "converged"
    return False, str(status).rsplit(".", 1)[-1].removeprefix("PROXQP_").lower()


def _qp(n: int, n_eq: int) -> Any:
    qp = proxqp.dense.QP(n, n_eq, 0)
    qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS  # start at 0 (the proximal point's λ_0)
    qp.settings.eps_abs = QP_TOLERANCE
    qp.settings.eps_rel = 0.0
    qp.settings.verbose = False
    return qp


def _primal_qp(s: _Solve, rho: float) -> tuple[np.ndarray, np.ndarray, int, bool, str, float]:
    nv, m = s.J.shape[1], s.J.shape[0]
    M = s.M
    qp = _qp(nv, m)
    if rho > 0.0:
        qp.settings.default_mu_eq = rho
    # without the preconditioner (Ruiz scaling changes the metric) ProxSuite's proximal multipliers converge, on
    # redundant contacts, to the y closest to y_0 = 0: the minimum-norm λ, as the other routes
    qp.init(M, -M @ s.x_free, s.J, s.b, None, None, None, compute_preconditioner=rho == 0.0)
    qp.solve()
    ok, reason = _qp_status(qp)
    res = qp.results
    return (
        np.array(res.x),
        -np.array(res.y),
        int(res.info.iter),
        ok,
        reason,
        rho,
    )


def _dual_qp(s: _Solve, rho: float) -> tuple[np.ndarray, np.ndarray, int, bool, str, float]:
    G = s.delassus()
    a = s.J @ s.x_free - s.b
    qp = _qp(a.size, 0)
    if rho > 0.0:
        qp.settings.default_rho = rho
    qp.init(G, a, None, None, None, None, None, compute_preconditioner=rho == 0.0)
    qp.solve()
    ok, reason = _qp_status(qp)
    lam = np.array(qp.results.x)
    return s.motion(lam), lam, int(qp.results.info.iter), ok, reason, rho


_ROUTES = {
    "kkt": _kkt,
    "schur": _schur,
    "pinocchio": _pinocchio,
    "primal_qp": _primal_qp,
    "dual_qp": _dual_qp,
}


def bilateral_raw(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    resolved: list[Resolved],
    *,
    method: str = "kkt",
    baumgarte: tuple[float, float] = (0.0, 0.0),
    damping: float | None = None,
    dt: float | None = None,
) -> ContactSolution:
    """:func:`bilateral` on checked arrays and resolved contacts (:func:`robokit.contact.kinematics.resolve`),
    with a known ``method``, checked gains (K_p, K_d) ≥ 0, ``damping`` None or ≥ 0 and ``dt`` None or > 0: no
    validation, for loops."""
    start = time.perf_counter()
    s = _Solve(model, data, q, v, tau, resolved, baumgarte, dt)
    m = s.J.shape[0]
    redundant = contact_rank(s.J) < m
    rho = 0.0
    if damping:
        rho = float(damping)
    elif redundant:
        rho = s.auto_weight()
    x, y, iterations, ok, reason, weight = _ROUTES[method](s, rho)
    contacts = tuple(r.contact for r in resolved)
    finite = bool(np.all(np.isfinite(x)) and np.all(np.isfinite(y)))
    if not finite:
        x, y, ok, reason = s.x_free.copy(), np.zeros(m), False, "non-finite solution"
    lam = y if dt is None else y / dt
    # certificates: M q̈ + C q̇ + G − τ − J_cᵀλ by RNEA (at the velocity level with q̈ = (v⁺ − q̇)/dt, times dt)
    accel = x if dt is None else (x - v) / dt
    dyn = pin.rnea(model, data, q, v, accel) - tau - s.J.T @ lam
    dynamics = float(np.max(np.abs(dyn))) * (1.0 if dt is None else dt)
    sigma = s.J @ x - s.b  # J_c q̈ + γ_c + K_p e + K_d J_c q̇, or J_c v⁺ + dt K_p e
    residuals: ContactResiduals = contact_residuals(y, sigma, contacts, unilateral=False, dynamics=dynamics)
    if finite:
        scale_f = 1.0 + float(np.max(np.abs(tau))) + float(np.max(np.abs(s.J.T @ lam)))
        scale_c = 1.0 + float(np.max(np.abs(s.J @ s.x_free))) + float(np.max(np.abs(s.b)))
        exact = residuals.dynamics <= RESIDUAL_TOLERANCE * scale_f * (1.0 if dt is None else dt) and (
            residuals.constraint <= RESIDUAL_TOLERANCE * scale_c
        )
        if ok and not exact:
            ok, reason = False, "residual above tolerance"
    return ContactSolution(
        acceleration=x if dt is None else None,
        velocity=None if dt is None else x,
        forces=lam,
        contacts=contacts,
        residuals=residuals,
        iterations=iterations,
        converged=ok,
        method=method,
        reason=reason,
        regularization=weight,
        redundant=redundant,
        time_s=time.perf_counter() - start,
    )


def bilateral(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    *,
    method: str = "kkt",
    baumgarte: tuple[float, float] = (0.0, 0.0),
    damping: float | None = None,
    dt: float | None = None,
) -> ContactSolution:
    """Rigid bilateral contact dynamics (§5.4): q̈ and λ_c with every contact held, J_c q̈ + γ_c = −K_p e −
    K_d J_c q̇ ((5.4.2), (5.4.5)), by one of :data:`BILATERAL_METHODS` (see the module docstring).

    Args:
        robot, q, v, tau: the robot, its state (``(nq,)``, ``(nv,)``) and the joint torques τ ``(nv,)``.
        contacts: the contacts (each point contact is held in its three directions, each frame contact in six).
        method: ``"kkt"`` (5.4.5), ``"schur"`` (§5.4.2–5.4.3), ``"pinocchio"`` (constraintDynamics),
            ``"primal_qp"`` (5.4.2) or ``"dual_qp"`` (§5.4.4).
        baumgarte: (K_p, K_d) ≥ 0 [1/s², 1/s], the drift correction toward each contact's anchor.
        damping: the proximal weight ρ ≥ 0 of the proximal iterations; None (or 0): automatic, 0 when J_c has
            full row rank, :data:`PROXIMAL_WEIGHT` · max diag G_c when the contacts are redundant.
        dt: None for the acceleration level; a step > 0 [s] for the velocity (impulse) level: ``.velocity``
            = v⁺ with J_c v⁺ = −dt K_p e, ``.forces`` = impulse / dt.

    Returns:
        A :class:`~robokit.results.ContactSolution`: ``.acceleration`` q̈ (or ``.velocity`` v⁺), ``.forces``
        λ_c ``(m,)`` in each contact's frame, ``.residuals`` (dynamics ‖M q̈ + C q̇ + G − τ − J_cᵀλ‖∞ and the
        constraint ‖J_c q̈ + γ_c + K_p e + K_d J_c q̇‖∞), ``.redundant`` (J_c rank-deficient: λ_c is then the
        minimum-norm one) and ``.regularization`` ρ.

    Raises:
        InvalidArgument: an unknown method (the message lists them), no contacts, gains or damping < 0,
            dt ≤ 0. FrameNotFound: an unknown frame. DimensionError, NonFiniteInput, InvalidConfiguration:
            bad q, v or τ.
    """
    q = _validate.configuration(robot, q)
    v = _validate.tangent(robot, v, "v")
    tau = _validate.vector(tau, robot.nv, "tau")
    method = _validate.choice(method, BILATERAL_METHODS, "method")
    gains = baumgarte_gains(baumgarte)
    if damping is not None:
        damping = _validate.scalar(damping, "damping", nonnegative=True)
    if dt is not None:
        dt = _validate.scalar(dt, "dt", positive=True)
    resolved = resolve(robot, check_contacts(contacts))
    return bilateral_raw(
        robot.model, robot.data, q, v, tau, resolved, method=method, baumgarte=gains, damping=damping, dt=dt
    )
