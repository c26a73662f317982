"""Errata of Chapter 5, §5.3 (soft contact), §5.4 (rigid bilateral contacts), §5.5 (unilateral and relaxed
contacts) and §5.6 (inverse dynamics with contacts), found by computation. The errata of §5–5.2 (the equations
of motion, least action, Gauss's principle, the RNEA and the ABA) are in :mod:`.chapter5`, whose random
rotations this module imports.

§5.3–5.6 are measured on Pinocchio's contact dynamics (``pin.forwardDynamics`` with the feet's J_c and γ_c,
``pin.ADMMConstraintSolver`` for the NCP), ProxSuite (the relaxed QP), ``pin.log6`` / ``pin.Jlog6`` and
closed forms, on solo12's four point feet and on free boxes built here. Checked and right as printed there (no
erratum): (5.4.3)–(5.4.5), q̈ = q̈_f + M⁻¹J_cᵀλ_c and λ_c = −G_c⁻¹a_{c,f} (the Lagrangian's sign aside); the
primal of §5.4.4; "a trampoline … a very low d to allow the robot to bounce back" (the restitution of (5.3.1)
tends to 1 as the damping does to 0: measured by the §5.3 remark on d, which is (5.3.1)'s b); the NCP's
non-convexity; §5.4.3's first three sentences, for the dense route (forming M⁻¹ is O(n³), G_c = J_cM⁻¹J_cᵀ
then O(m n²), its inversion O(m³)), and "exploit the sparsity in the Cholesky factorization of M(q)".

Also measured with robokit's own contact solvers (``robokit.contact.bilateral`` and ``unilateral``, on Talos's
flat soles and on the simulation scenes' cube) and by counting: §5.4.3's complexity counts the floating-point
operations a Cholesky of M performs (:func:`counted_cholesky`, dense or on the tree's sparsity
:func:`tree_pattern`, against Pinocchio's factor :func:`pinocchio_factor`); the times are those of
``robokit bench contact``. §5.3's restitution is :func:`soft_impact_restitution` (closed form) against
:func:`simulated_restitution` (the impact integrated with the max).

The ``printed_*`` functions transcribe what §5.3–5.6 print, in plain numpy on Pinocchio's kinematics and
contact quantities; the other functions are the corrections. §5.6's gain swap in the objective ½‖ë + K_p ė +
K_v e‖² (:func:`printed_task_space_acceleration` against :func:`task_space_acceleration`) is measured on
``planar_2r`` in closed loop (``pin.rnea``, ``pin.aba``) against its own profile (5.6.2) integrated by
``scipy``; it shares no helper with §5.1–5.2 and lives here with the rest of §5.6. The tests are those of
``tests/errata/test_errata_ch5_contacts.py``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

import robokit
from robokit._conventions import Contact
from robokit.errata import Erratum, max_error, min_error
from robokit.errata.chapter5 import _random_rotation
from robokit.errors import InvalidArgument

__all__ = [
    "ERRATA",
    "contact_dissipation",
    "counted_back_substitution",
    "counted_cholesky",
    "disc_samples",
    "growth_exponent",
    "pinocchio_factor",
    "printed_task_space_acceleration",
    "simulated_restitution",
    "soft_impact_restitution",
    "task_space_acceleration",
    "tree_pattern",
]


# ---------------------------------------------------------------------------------------------------------
# §5.6: task-space inverse dynamics
# ---------------------------------------------------------------------------------------------------------


def _task_acceleration(
    J: np.ndarray, drift: np.ndarray, a_star: np.ndarray, wanted: np.ndarray
) -> np.ndarray:
    """argmin over q̈ of ½‖ë − wanted‖², ë = J q̈ + J̇q̇ − a* (least squares, minimum norm)."""
    rhs = np.asarray(a_star, dtype=float) - np.asarray(drift, dtype=float) + np.asarray(wanted, dtype=float)
    return np.asarray(np.linalg.lstsq(np.asarray(J, dtype=float), rhs, rcond=None)[0])


def printed_task_space_acceleration(
    J: np.ndarray,
    drift: np.ndarray,
    e: np.ndarray,
    e_dot: np.ndarray,
    a_star: np.ndarray,
    Kp: float,
    Kv: float,
) -> np.ndarray:
    """§5.6 as printed: the q̈ of min_{q̈, τ, λ_c} ½‖ë + K_p ė + K_v e‖² s.t. M q̈ + C + G = τ + J_cᵀλ_c.

    With no contact, τ = M q̈ + C + G satisfies the constraint for any q̈, so the problem is the least squares
    in q̈ with ë = J q̈ + J̇q̇ − a*: q̈ = J⁺(a* − J̇q̇ − K_p ė − K_v e). J (m, nv), drift = J̇q̇ (m,), e, ė, a*
    (m,), gains K_p, K_v > 0 as printed (K_p multiplies ė, K_v multiplies e). Returns q̈ (nv,).
    """
    return _task_acceleration(J, drift, a_star, -Kp * np.asarray(e_dot) - Kv * np.asarray(e))


def task_space_acceleration(
    J: np.ndarray,
    drift: np.ndarray,
    e: np.ndarray,
    e_dot: np.ndarray,
    a_star: np.ndarray,
    Kp: float,
    Kv: float,
) -> np.ndarray:
    """The corrected §5.6 objective ½‖ë + K_v ė + K_p e‖², whose zero is the profile (5.6.2) ë = −K_p e − K_v ė:
    q̈ = J⁺(a* − J̇q̇ − K_p e − K_v ė). Same arguments as :func:`printed_task_space_acceleration`."""
    return _task_acceleration(J, drift, a_star, -Kp * np.asarray(e) - Kv * np.asarray(e_dot))


# ---------------------------------------------------------------------------------------------------------
# §5.3–5.6: scenes and contact quantities by Pinocchio (J_c, γ_c, G_c, a_{c,f})
# ---------------------------------------------------------------------------------------------------------

_FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
_GRAVITY = 9.81


@functools.cache
def _solo12() -> robokit.Robot:
    """solo12's kinematics and inertias (example-robot-data's URDF on a free-flyer, no meshes)."""
    from robokit.errata.chapter3 import _robot

    return _robot("solo12")


def _point_contacts(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, frames: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """J_c (3k, nv) and γ_c = J̇_c q̇ (3k,) of point contacts at the origins of ``frames`` (world-aligned axes,
    normal z): the linear rows of the LOCAL_WORLD_ALIGNED frame Jacobians and the classical accelerations of
    the points at q̈ = 0, by Pinocchio."""
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = np.vstack([pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[:3] for f in frames])
    gamma = np.concatenate(
        [pin.getFrameClassicalAcceleration(model, data, f, pin.LOCAL_WORLD_ALIGNED).linear for f in frames]
    )
    return J, gamma


def _mass_matrix(model: pin.Model, q: np.ndarray) -> np.ndarray:
    M = pin.crba(model, model.createData(), q)
    return np.triu(M) + np.triu(M, 1).T


def _solo12_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random state of solo12 near its standing pose q0: joints q0 + N(0, 0.3²), base orientation turned by
    N(0, 0.2²) rad, q̇ ~ N(0, 1), τ ~ N(0, 2²) [N·m]."""
    robot = _solo12()
    model = robot.model
    q = robot.q0.copy()
    q[7:] += rng.normal(scale=0.3, size=model.nq - 7)
    q = pin.integrate(model, q, np.concatenate([np.zeros(3), rng.normal(scale=0.2, size=3), np.zeros(12)]))
    return q, rng.normal(size=model.nv), rng.normal(scale=2.0, size=model.nv)


def _box(mass: float, sides: np.ndarray) -> tuple[pin.Model, int]:
    """A free rigid box (free-flyer joint, body frame at its centre) and its joint id."""
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "box")
    model.appendBodyToJoint(jid, pin.Inertia.FromBox(mass, *sides), pin.SE3.Identity())
    return model, jid


def _corners(sides: np.ndarray) -> np.ndarray:
    """The 8 corners of a box of ``sides`` centred at its origin (8, 3)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    return signs * np.asarray(sides) / 2.0


def _box_contact_problem(
    model: pin.Model,
    jid: int,
    R: np.ndarray,
    points: np.ndarray,
    push: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """G_c and a_{c,f} of point contacts at the box points ``points`` (k, 3) (body frame), the box at rest
    (q̇ = 0) with orientation R, its lowest contact point on the plane z = 0, gravity and a horizontal push
    (3,) [N] at its centre: G_c = J_c M⁻¹ J_cᵀ (``pin.computeMinverse``), a_{c,f} = J_c q̈_f (γ_c = 0 at rest,
    q̈_f = ``pin.aba``)."""
    lowest = points[np.argmin((points @ R.T)[:, 2])]
    q = np.concatenate([-R @ lowest, pin.Quaternion(R).coeffs()])
    frames = [
        model.addFrame(pin.Frame(f"c{i}", jid, pin.SE3(np.eye(3), p), pin.FrameType.OP_FRAME))
        for i, p in enumerate(points)
    ]
    data = model.createData()
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[jid] = pin.Force(R.T @ push, np.zeros(3))
    qdd_f = pin.aba(model, data, q, np.zeros(6), np.zeros(6), fext).copy()
    J, _ = _point_contacts(model, data, q, np.zeros(6), frames)
    G = J @ pin.computeMinverse(model, model.createData(), q) @ J.T
    return 0.5 * (G + G.T), J @ qdd_f


def _pinocchio_ncp(G: np.ndarray, a: np.ndarray, mu: float) -> np.ndarray:
    """The NCP of §5.5.1 (Signorini, Coulomb's cone, De Saxcé's correction) on (G_c, a_{c,f}) by Pinocchio's
    ``ADMMConstraintSolver`` (tolerances 1e-13), for k = len(a)/3 point contacts with friction μ. Returns λ."""
    k = len(a) // 3
    model, jid = _box(1.0, np.ones(3))
    cms = pin.StdVec_ConstraintModel()
    for _ in range(k):  # the constraint models only carry the cones: G_c and a_{c,f} are passed explicitly
        cm = pin.PointContactConstraintModel(model, 0, pin.SE3.Identity(), jid, pin.SE3.Identity())
        cm.setFriction(mu)
        cms.append(pin.ConstraintModel(cm))
    cds = pin.StdVec_ConstraintData([cm.createData() for cm in cms])
    settings = pin.ADMMSolverSettings()
    settings.absolute_feasibility_tol = settings.relative_feasibility_tol = 1e-13
    settings.absolute_complementarity_tol = settings.relative_complementarity_tol = 1e-13
    settings.max_iterations = 10000
    result = pin.ADMMSolverResult()
    pin.ADMMConstraintSolver(len(a)).solve(
        pin.DelassusOperatorDense(np.array(G)), np.array(a), cms, cds, settings, result
    )
    return np.array(result.retrieveConstraintImpulses())


# ---------------------------------------------------------------------------------------------------------
# §5.3 soft contact: the largest stable step of semi-implicit Euler
# ---------------------------------------------------------------------------------------------------------


def soft_contact_force(
    p: np.ndarray, p_dot: np.ndarray, k: float, b: float, clamp: bool = True
) -> np.ndarray:
    """(5.3.1) λ_c = max(−k p − b ṗ, 0) (``clamp=False``: the spring-damper −k p − b ṗ without the max).

    p the penetration coordinate [m] (p < 0 inside the ground), ṗ [m/s], stiffness k [N/m], damping b
    [N·s/m]; arrays broadcast.
    """
    force = -k * np.asarray(p) - b * np.asarray(p_dot)
    return np.maximum(force, 0.0) if clamp else force


def linear_stable_step(mass: float, k: float, b: float) -> float:
    """The largest step h of semi-implicit Euler (q̇ ← q̇ + h q̈, q ← q + h q̇) stable on m p̈ = −k p − b ṗ: the
    spectral radius of its step matrix (``numpy.linalg.eigvals``) ≤ 1, by bisection to 1e-12 relative."""

    def radius(h: float) -> float:
        A = np.array([[1.0, h], [0.0, 1.0]]) @ np.array([[1.0, 0.0], [-h * k / mass, 1.0 - h * b / mass]])
        return float(np.max(np.abs(np.linalg.eigvals(A))))

    lo, hi = 0.0, 4.0 * math.sqrt(mass / k)
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if radius(mid) <= 1.0 + 1e-12 else (lo, mid)
    return lo


def soft_drop_stable_step(
    mass: float, k: float, b: float, steps: np.ndarray, clamp: bool = True, n: int = 4000
) -> float:
    """The largest of ``steps`` h at which a mass dropped on a soft floor (5.3.1) under gravity comes to rest:
    semi-implicit Euler, n steps from 2 cm above the floor at rest, every h of ``steps`` simulated at once;
    stable when the energy above that of rest has dropped below 1e-3 of its initial value. ``clamp=False``
    drops the max (a spring that also pulls). Returns the largest stable h before the first unstable one
    (0.0 if the first is unstable)."""
    h = np.asarray(steps, dtype=float)
    p, v = np.full(h.shape, 0.02), np.zeros(h.shape)

    def energy(p: np.ndarray, v: np.ndarray) -> np.ndarray:
        inside = np.minimum(p, 0.0) if clamp else p
        return 0.5 * mass * v * v + mass * _GRAVITY * p + 0.5 * k * inside * inside

    rest_p = -mass * _GRAVITY / k
    e_rest = float(energy(np.array(rest_p), np.array(0.0)))
    e0 = energy(p, v) - e_rest
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(n):
            v = v + h * (soft_contact_force(p, v, k, b, clamp) / mass - _GRAVITY)
            p = p + h * v
        stable = np.isfinite(p) & (energy(p, v) - e_rest < 1e-3 * e0)
    unstable = np.flatnonzero(~stable)
    last = (unstable[0] if unstable.size else len(h)) - 1
    return float(h[last]) if last >= 0 else 0.0


# ---------------------------------------------------------------------------------------------------------
# §5.4.2 the Lagrangian of (5.4.2), §5.4.4 the dual problem
# ---------------------------------------------------------------------------------------------------------


def printed_lagrangian(
    M: np.ndarray, J: np.ndarray, gamma: np.ndarray, qdd_f: np.ndarray, qdd: np.ndarray, lam: np.ndarray
) -> float:
    """§5.4.2 as printed: ℒ(q̈, λ_c) = ½‖q̈ − q̈_f‖²_M + λ_cᵀ(J_c q̈ + γ_c)."""
    d = np.asarray(qdd) - qdd_f
    return float(0.5 * d @ M @ d + np.asarray(lam) @ (J @ qdd + gamma))


def lagrangian(
    M: np.ndarray, J: np.ndarray, gamma: np.ndarray, qdd_f: np.ndarray, qdd: np.ndarray, lam: np.ndarray
) -> float:
    """The Lagrangian whose stationarity is (5.4.3)–(5.4.5) with λ_c the contact force of §5.2 (M q̈ + C + G =
    τ + J_cᵀλ_c): ℒ = ½‖q̈ − q̈_f‖²_M − λ_cᵀ(J_c q̈ + γ_c)."""
    d = np.asarray(qdd) - qdd_f
    return float(0.5 * d @ M @ d - np.asarray(lam) @ (J @ qdd + gamma))


def gradient(fun: Callable[[np.ndarray], float], x: np.ndarray, step: float = 1.0) -> np.ndarray:
    """∇fun(x) by central differences (exact up to rounding on a quadratic, whatever the step)."""
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = step
        out[i] = (fun(x + e) - fun(x - e)) / (2.0 * step)
    return out


def printed_dual_objective(G: np.ndarray, a: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """§5.4.4 as printed: −½(G_c λ_c + 2λ_cᵀa_{c,f}), a vector G_c λ_c (m,) plus a scalar 2λ_cᵀa_{c,f} (numpy
    adds the scalar to every entry). Returns an array (m,): not an objective one can maximise."""
    lam = np.asarray(lam, dtype=float)
    return np.asarray(-0.5 * (G @ lam + 2.0 * (lam @ a)))


def dual_objective(G: np.ndarray, a: np.ndarray, lam: np.ndarray) -> float:
    """The dual of (5.4.2): −(½λ_cᵀG_cλ_c + λ_cᵀa_{c,f}), maximised by λ_c = −G_c⁻¹a_{c,f}, with the primal's
    optimal value ½‖q̈ − q̈_f‖²_M as its maximum (strong duality)."""
    lam = np.asarray(lam, dtype=float)
    return float(-(0.5 * lam @ G @ lam + lam @ a))


# ---------------------------------------------------------------------------------------------------------
# §5.5.1 the contact problem of one point contact
# ---------------------------------------------------------------------------------------------------------


def _contact_objective(G: np.ndarray, a: np.ndarray, lam: np.ndarray) -> float:
    return float(0.5 * lam @ G @ lam + a @ lam)


def _circle_argmin(fun: Callable[[float], float]) -> float:
    """argmin of a smooth 2π-periodic function: a 720-point grid, then a bounded scalar search (xatol 1e-13)."""
    from scipy.optimize import minimize_scalar

    grid = np.linspace(0.0, 2.0 * np.pi, 721)
    i = int(np.argmin([fun(t) for t in grid]))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, 720)]
    return float(minimize_scalar(fun, bounds=(lo, hi), method="bounded", options={"xatol": 1e-13}).x)


def printed_contact_problem(
    G: np.ndarray, a: np.ndarray, mu: float, reading: str = "signorini"
) -> np.ndarray:
    """§5.5.1's contact problem as printed for one point contact (λ = [λ_x, λ_y, λ_n]): min ½λᵀG_cλ +
    λᵀa_{c,f} subject to Coulomb's cone ‖λ_T‖ ≤ μλ_n and (``reading="signorini"``) Signorini's 0 ≤ λ_n ⊥ a_n
    ≥ 0 with a = G_cλ + a_{c,f}, or (``reading="cone"``) the cone alone (the minimisation the print puts
    first, as a convex problem). Solved exactly: the Signorini branches (λ = 0 if a_{c,f,n} ≥ 0; the closed
    contact a_n = 0 on which λ_n is affine in λ_T, the cone an ellipse), the cone's interior or its surface, each
    a one-dimensional search on a circle. Returns the minimiser λ (3,)."""
    G, a = np.asarray(G, dtype=float), np.asarray(a, dtype=float)
    if reading == "cone":
        lam = -np.linalg.solve(G, a)
        if np.linalg.norm(lam[:2]) <= mu * lam[2]:
            return np.asarray(lam)

        def ray(t: float) -> np.ndarray:
            d = np.array([mu * math.cos(t), mu * math.sin(t), 1.0])
            return max(0.0, -(d @ a) / (d @ G @ d)) * d

        return ray(_circle_argmin(lambda t: _contact_objective(G, a, ray(t))))
    if reading != "signorini":
        raise InvalidArgument(f"reading must be 'signorini' or 'cone', got {reading!r}")
    candidates = [np.zeros(3)] if a[2] >= 0.0 else []
    P = np.array([[1.0, 0.0], [0.0, 1.0], [-G[2, 0] / G[2, 2], -G[2, 1] / G[2, 2]]])  # λ on a_n = 0
    o = np.array([0.0, 0.0, -a[2] / G[2, 2]])
    lam = P @ np.linalg.solve(P.T @ G @ P, -P.T @ (G @ o + a)) + o
    if lam[2] >= 0.0 and np.linalg.norm(lam[:2]) <= mu * lam[2]:
        candidates.append(lam)
    elif a[2] < 0.0:

        def rim(t: float) -> np.ndarray:  # ‖λ_T‖ = μλ_n on a_n = 0
            u = np.array([math.cos(t), math.sin(t)])
            rho = -mu * a[2] / (G[2, 2] + mu * G[2, :2] @ u)
            return np.asarray(P @ (rho * u) + o)

        candidates.append(rim(_circle_argmin(lambda t: _contact_objective(G, a, rim(t)))))
    return min(candidates, key=lambda x: _contact_objective(G, a, x))


def coulomb_contact(G: np.ndarray, a: np.ndarray, mu: float) -> np.ndarray:
    """The NCP of one point contact (Signorini, Coulomb's law with De Saxcé's correction), solved from the law:
    sticking λ = −G_c⁻¹a_{c,f} if it lies in the cone; else sliding, a_n = 0 and λ_T = −μλ_n σ_T/‖σ_T‖ (the
    friction opposes the sliding σ_T = (G_cλ + a_{c,f})_T): a root in the sliding direction's angle θ,
    λ = λ_n [−μ cos θ, −μ sin θ, 1] (``scipy.optimize.brentq`` on a 720-point bracket). Returns λ (3,) (the
    sliding root of largest λ_n if there are several; zeros if a_{c,f,n} ≥ 0 and the contact opens)."""
    from scipy.optimize import brentq

    G, a = np.asarray(G, dtype=float), np.asarray(a, dtype=float)
    lam = -np.linalg.solve(G, a)
    if lam[2] >= 0.0 and np.linalg.norm(lam[:2]) <= mu * lam[2]:
        return np.asarray(lam)
    if a[2] >= 0.0:
        return np.zeros(3)

    def force(t: float) -> np.ndarray:
        w = np.array([-mu * math.cos(t), -mu * math.sin(t), 1.0])
        return np.asarray(w * (-a[2] / (G[2] @ w)))

    def misalignment(t: float) -> float:
        s = G @ force(t) + a
        return math.cos(t) * s[1] - math.sin(t) * s[0]

    grid = np.linspace(0.0, 2.0 * np.pi, 721)
    values = [misalignment(t) for t in grid]
    roots = []
    for i in range(720):
        if values[i] * values[i + 1] <= 0.0:
            t = brentq(misalignment, grid[i], grid[i + 1], xtol=1e-15)
            f, u = force(t), np.array([math.cos(t), math.sin(t)])
            if f[2] > 0.0 and u @ (G @ f + a)[:2] > 0.0:
                roots.append(f)
    return max(roots, key=lambda f: float(f[2])) if roots else np.zeros(3)


# ---------------------------------------------------------------------------------------------------------
# §5.5.2 the relaxed problem
# ---------------------------------------------------------------------------------------------------------


def pyramid(mu: float, k: int) -> np.ndarray:
    """The linearised friction cone of k point contacts: C λ ≥ 0 for μλ_n ± λ_x ≥ 0, μλ_n ± λ_y ≥ 0 (4k, 3k)."""
    block = np.array([[1.0, 0.0, mu], [-1.0, 0.0, mu], [0.0, 1.0, mu], [0.0, -1.0, mu]])
    return np.kron(np.eye(k), block)


def relaxed_forces(G: np.ndarray, a: np.ndarray, R: np.ndarray, mu: float) -> np.ndarray:
    """§5.5.2's relaxed problem without the complementarity line (as its text says): min ½λᵀ(G_c + R)λ +
    λᵀa_{c,f} over the friction pyramid, a convex QP solved by ProxSuite (eps_abs 1e-12), then polished on the
    active set it found. Returns λ."""
    import proxsuite

    k = len(a) // 3
    C = pyramid(mu, k)
    result = proxsuite.proxqp.dense.solve(
        H=np.asarray(G + R, dtype=float),
        g=np.asarray(a, dtype=float),
        C=C,
        l=np.zeros(4 * k),
        u=np.full(4 * k, 1e20),
        eps_abs=1e-12,
        eps_rel=0.0,
    )
    # ProxSuite's last digits vary from call to call (~1e-16): the active set it finds is kept, and λ is the
    # equality-constrained minimiser on it, a deterministic least-squares solve of the KKT system
    H = np.asarray(G + R, dtype=float)
    active = C[C @ result.x < 1e-9 * max(1.0, float(np.abs(result.x).max()))]
    m = len(active)
    K = np.block([[H, active.T], [active, np.zeros((m, m))]])
    rhs = np.concatenate([-np.asarray(a, dtype=float), np.zeros(m)])
    return np.linalg.lstsq(K, rhs, rcond=None)[0][: len(a)]


def printed_relaxed_violation(lam: np.ndarray, sigma: np.ndarray, mu: float) -> float:
    """The violation of §5.5.2's relaxed problem as printed, at forces λ with contact accelerations σ = G_cλ +
    a_{c,f}: its lines ‖λ_T‖ ≤ μλ_n and 0 ≤ λ_n ⊥ a_n ≥ 0 per contact, max over the contacts of
    max(‖λ_T‖ − μλ_n, −λ_n, −a_n, |λ_n a_n| / max(λ_n, 1e-300)) [m/s² for the last three] — the complementarity
    line measured as the normal acceleration a_n of a contact that pushes."""
    lam, sigma = np.asarray(lam).reshape(-1, 3), np.asarray(sigma).reshape(-1, 3)
    worst = 0.0
    for (lx, ly, ln), (_, _, an) in zip(lam, sigma, strict=True):
        worst = max(worst, math.hypot(lx, ly) - mu * ln, -ln, -an, abs(ln * an) / max(ln, 1e-300))
    return worst


# ---------------------------------------------------------------------------------------------------------
# §5.6 the error of (5.6.1) and its rate; the problem's constraints
# ---------------------------------------------------------------------------------------------------------


def printed_error_rate(v: np.ndarray, v_star: np.ndarray) -> np.ndarray:
    """§5.6 as printed: ė = v − v* (the twists of M and M*, each in its own local frame) (6,)."""
    return np.asarray(v, dtype=float) - np.asarray(v_star, dtype=float)


def error_rate(M: pin.SE3, M_star: pin.SE3, v: np.ndarray, v_star: np.ndarray) -> np.ndarray:
    """The rate of e = log₆(M*⁻¹M) (5.6.1) when M moves with body twist v and M* with body twist v*:
    ė = Jlog₆(M*⁻¹M) (v − Ad_{M⁻¹M*} v*) (``pin.Jlog6``); = v − v* at e = 0 only."""
    E = M_star.inverse() * M
    return np.asarray(pin.Jlog6(E) @ (np.asarray(v) - E.inverse().action @ np.asarray(v_star)))


def _tsid_solve(
    M: np.ndarray,
    h: np.ndarray,
    Jc: np.ndarray,
    gamma: np.ndarray,
    Jt: np.ndarray,
    target: np.ndarray,
    constrained: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """min over x = (q̈, τ, λ_c) of ½‖J_t q̈ − target‖² subject to M q̈ + h = τ + J_cᵀλ_c (h = C + G), and, if
    ``constrained``, J_c q̈ + γ_c = 0 and τ on the free-flyer's 6 rows = 0 (an unactuated base). The
    minimum-norm solution of the KKT system (``numpy.linalg.lstsq``). Returns (q̈, τ, λ_c)."""
    nv, m = M.shape[0], Jc.shape[0]
    rows = [np.hstack([M, -np.eye(nv), -Jc.T])]
    rhs = [-h]
    if constrained:
        rows += [
            np.hstack([Jc, np.zeros((m, nv + m))]),
            np.hstack([np.zeros((6, nv)), np.eye(nv)[:6], np.zeros((6, m))]),
        ]
        rhs += [-gamma, np.zeros(6)]
    A, b = np.vstack(rows), np.concatenate(rhs)
    n = 2 * nv + m
    H = np.zeros((n, n))
    H[:nv, :nv] = Jt.T @ Jt
    g = np.zeros(n)
    g[:nv] = -Jt.T @ target
    K = np.block([[H + 1e-12 * np.eye(n), A.T], [A, np.zeros((A.shape[0], A.shape[0]))]])
    x = np.linalg.lstsq(K, np.concatenate([-g, b]), rcond=None)[0][:n]
    return x[:nv], x[nv : 2 * nv], x[2 * nv :]


def printed_task_space_dynamics(
    M: np.ndarray, h: np.ndarray, Jc: np.ndarray, gamma: np.ndarray, Jt: np.ndarray, target: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """§5.6's problem as printed: min_{q̈, τ, λ_c} of the task error subject only to M q̈ + C + G = τ + J_cᵀλ_c
    (the task J_t q̈ = target; τ free on all nv rows, no contact constraint). Returns (q̈, τ, λ_c), the
    minimum-norm solution (the problem has a continuum of them)."""
    return _tsid_solve(M, h, Jc, gamma, Jt, target, constrained=False)


def task_space_dynamics(
    M: np.ndarray, h: np.ndarray, Jc: np.ndarray, gamma: np.ndarray, Jt: np.ndarray, target: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The corrected problem: the dynamics, plus the contacts held (J_c q̈ + γ_c = 0) and no torque on the
    unactuated base (τ = Sᵀτ_a); friction cones and torque limits as inequalities are not needed here."""
    return _tsid_solve(M, h, Jc, gamma, Jt, target, constrained=True)


# ---------------------------------------------------------------------------------------------------------
# §5.3 the restitution of one impact on the soft contact (5.3.1)
# ---------------------------------------------------------------------------------------------------------


def soft_impact_restitution(mass: float, k: float, b: float) -> float:
    """The coefficient of restitution e of a mass m hitting the soft floor (5.3.1) (no gravity): the exit speed
    over the impact speed, independent of the impact speed (the model is linear while it pushes).

    The contact pushes, m p̈ = −k p − b ṗ, until its force −k p − b ṗ = m p̈ reaches 0 (the max of (5.3.1)
    switches it off, at p < 0), and the mass leaves at that speed. With ω = √(k/m) and ζ = b/(2√(k m)) the
    force vanishes at ω_d t* = 2 arccos ζ (ζ < 1, ω_d = ω√(1 − ζ²)), where ṗ = ṗ(0) e^{−ζωt*}, so

        e = exp(−2ζ arccos ζ / √(1 − ζ²))   (ζ < 1),   e⁻² (ζ = 1),   exp(−2ζ arcosh ζ / √(ζ² − 1))   (ζ > 1):

    a function of ζ alone, 1 at ζ = 0, decreasing to 0 as ζ → ∞; not exp(−πζ/√(1 − ζ²)), the ratio at p = 0
    of the spring-damper that also pulls [Schwager, Pöschel 2007]. mass [kg], k [N/m], b [N·s/m]."""
    zeta = b / (2.0 * math.sqrt(k * mass))
    if zeta < 1.0:
        ratio = math.acos(zeta) / math.sqrt(1.0 - zeta * zeta)
    elif zeta == 1.0:
        ratio = 1.0
    else:
        ratio = math.acosh(zeta) / math.sqrt(zeta * zeta - 1.0)
    return math.exp(-2.0 * zeta * ratio)


def simulated_restitution(mass: float, k: float, b: float, speed: float = 1.0) -> float:
    """e of the same impact by integrating m p̈ = max(−k p − b ṗ, 0) (5.3.1) from p = 0, ṗ = −speed until p
    returns to 0 (``scipy.integrate.solve_ivp``, DOP853, rtol 1e-12, an event at p = 0): the exit speed over
    ``speed`` (0 if the mass does not come back within 40 periods)."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], max(-k * y[0] - b * y[1], 0.0) / mass]

    def leaves(_t: float, y: np.ndarray) -> float:
        return float(y[0])

    leaves.terminal = True  # type: ignore[attr-defined]
    leaves.direction = 1.0  # type: ignore[attr-defined]
    period = 2.0 * math.pi * math.sqrt(mass / k)
    sol = solve_ivp(
        rhs,
        (0.0, 40.0 * period),
        [0.0, -speed],
        method="DOP853",
        events=leaves,
        rtol=1e-12,
        atol=1e-14 * speed * period,
        max_step=period / 20.0,
    )
    return float(sol.y_events[0][0][1]) / speed if sol.t_events[0].size else 0.0


# ---------------------------------------------------------------------------------------------------------
# §5.4.3 the Cholesky factorisation of M(q), its operations counted
# ---------------------------------------------------------------------------------------------------------


def tree_pattern(robot: robokit.Robot) -> np.ndarray:
    """The structural sparsity of M(q) on the kinematic tree (nv, nv) bool: M_kj may be non-zero only if k = j
    or one of k, j is an ancestor of the other ([Featherstone 2008] §6.5; the expanded parent array of
    :func:`robokit.textbook.contact._dof_parents`)."""
    from robokit.textbook.contact import _ancestors, _dof_parents

    n = robot.model.nv
    S = np.eye(n, dtype=bool)
    for k, a in enumerate(_ancestors(_dof_parents(robot))):
        S[k, a] = S[a, k] = True
    return S


def counted_cholesky(M: np.ndarray, pattern: np.ndarray | None = None) -> tuple[np.ndarray, int, int]:
    """M = LᵀL (L lower triangular) eliminating from the last coordinate (the LTL order of [Featherstone 2008]
    §6.5, from the leaves) and touching only the structurally non-zero entries, with the operations counted.

    Args:
        M: symmetric positive definite (n, n).
        pattern: the structural non-zeros (n, n) bool (:func:`tree_pattern`); None: dense (every entry), the
            dense Cholesky of the print.

    Returns:
        (L, flops, fill): the factor; the floating-point operations performed, a square root, |a| divisions
        and |a|(|a| + 1) multiplications and subtractions per coordinate k, a = the non-zeros of row k left of
        the diagonal, so Σ_k (|a_k| + 1)², i.e. n(n + 1)(2n + 1)/6 ≈ n³/3 dense; the number of entries the
        elimination made non-zero outside ``pattern`` (0 on a tree in this order: no fill-in).
    """
    n = M.shape[0]
    S = np.tril(np.ones((n, n), dtype=bool) if pattern is None else np.asarray(pattern, dtype=bool))
    S |= np.eye(n, dtype=bool)
    H = np.tril(M).astype(float)
    flops = fill = 0
    for k in range(n - 1, -1, -1):
        H[k, k] = math.sqrt(H[k, k])
        a = np.flatnonzero(S[k, :k])
        H[k, a] /= H[k, k]
        block = np.ix_(a, a)
        lower = np.tril(np.ones((a.size, a.size), dtype=bool))
        H[block] -= np.tril(np.outer(H[k, a], H[k, a]))
        fill += int(np.count_nonzero(lower & ~S[block]))
        S[block] = S[block] | lower
        flops += 1 + a.size + 2 * int(np.count_nonzero(lower))
    return H, flops, fill


def counted_back_substitution(L: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, int]:
    """W = L⁻ᵀ B (Lᵀ W = B) by back substitution from the leaves, skipping the zeros of L, with the operations
    counted: per column of B, one division per coordinate k and 2 per non-zero of row k of L left of the
    diagonal, Σ_k (1 + 2 d_k) — O(n d) per column, so W = L⁻ᵀJ_cᵀ costs O(m n d) and G_c = WᵀW another
    m(m + 1)/2 dot products. Returns (W, flops)."""
    W = np.array(B, dtype=float)
    cols = W.shape[1]
    flops = 0
    for k in range(L.shape[0] - 1, -1, -1):
        W[k] /= L[k, k]
        a = np.flatnonzero(L[k, :k])
        W[a] -= np.outer(L[k, a], W[k])
        flops += cols * (1 + 2 * a.size)
    return W, flops


def pinocchio_factor(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """The factor L (M = LᵀL, lower triangular) from Pinocchio's sparse Cholesky: ``pin.crba`` then
    ``pin.cholesky.decompose`` (M = U D Uᵀ, U unit upper triangular), L = √D Uᵀ."""
    data = model.createData()
    pin.crba(model, data, q)
    pin.cholesky.decompose(model, data)
    return np.sqrt(np.asarray(data.D))[:, None] * np.asarray(data.U).T


def growth_exponent(sizes: np.ndarray, counts: np.ndarray) -> float:
    """s of counts ∝ sizes^s, least squares on the logarithms (``numpy.polyfit``)."""
    return float(np.polyfit(np.log(sizes), np.log(counts), 1)[0])


# ---------------------------------------------------------------------------------------------------------
# §5.4.2, §5.5.1 a cube on its four bottom corners (robokit.contact)
# ---------------------------------------------------------------------------------------------------------

_CUBE = 0.1  # side [m] (the simulation scenes' cube: 1 kg)


@functools.cache
def _cube() -> robokit.Robot:
    from robokit.simulation import scenes

    return scenes.cube_drop(_CUBE)[0]


def _cube_contacts(mu: float) -> list[Contact]:
    h = _CUBE / 2.0
    return [
        Contact("box_0_link", placement=pin.SE3(np.eye(3), np.array([sx * h, sy * h, -h])), mu=mu)
        for sx in (-1.0, 1.0)
        for sy in (-1.0, 1.0)
    ]


def _cube_resting(yaw: float) -> np.ndarray:
    """The cube's configuration resting flat on the floor z = 0, turned by ``yaw`` about z."""
    q = _cube().q0.copy()
    q[:3] = [0.0, 0.0, _CUBE / 2.0]
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw)).coeffs()
    return q


def contact_dissipation(
    M: np.ndarray, J: np.ndarray, v_free: np.ndarray, impulses: np.ndarray
) -> tuple[np.ndarray, float]:
    """The velocity after one step's contact impulses p, v⁺ = v_f + M⁻¹J_cᵀp, and the kinetic energy they
    remove, D(p) = ½v_fᵀMv_f − ½v⁺ᵀMv⁺ [J] (< 0: the impulses inject energy). Returns (v⁺, D)."""
    v_plus = v_free + np.linalg.solve(M, J.T @ impulses)
    return v_plus, float(0.5 * v_free @ M @ v_free - 0.5 * v_plus @ M @ v_plus)


def disc_samples(rng: np.random.Generator, impulses: np.ndarray, mu: float, count: int) -> list[np.ndarray]:
    """``count`` impulses with the normal parts of ``impulses`` (k contacts, [t1, t2, n] each) and random
    tangential parts in the friction discs ‖p_T‖ ≤ μp_n (uniform angle, radius μp_n√u), then the tangential
    parts reversed (−p_T: friction along the slip) and removed (p_T = 0)."""
    p = np.asarray(impulses, dtype=float).reshape(-1, 3)
    out = []
    for _ in range(count):
        c = p.copy()
        t = rng.uniform(0.0, 2.0 * np.pi, len(p))
        r = mu * p[:, 2] * np.sqrt(rng.uniform(size=len(p)))
        c[:, 0], c[:, 1] = r * np.cos(t), r * np.sin(t)
        out.append(c.ravel())
    reversed_, frictionless = p.copy(), p.copy()
    reversed_[:, :2] *= -1.0
    frictionless[:, :2] = 0.0
    return [*out, reversed_.ravel(), frictionless.ravel()]


# ---------------------------------------------------------------------------------------------------------
# Checks: each returns (printed_error, corrected_error)
# ---------------------------------------------------------------------------------------------------------


@functools.cache
def _planar_2r() -> robokit.Robot:
    return robokit.load("planar_2r")


_PLANE = (0, 2)  # planar_2r moves in the x-z plane: the rows x and z of its frame Jacobian


def _check_task_space_gains(rng: np.random.Generator) -> tuple[float, float]:
    robot = _planar_2r()
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id("ee")
    rows = list(_PLANE)
    duration, steps = 1.0, 200
    h = duration / steps

    def point(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """p, ṗ, J, J̇q̇ of the frame's origin in the plane (world axes), by Pinocchio."""
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[rows]
        drift = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear[rows]
        return data.oMf[fid].translation[rows].copy(), J @ v, J, drift

    printed: list[float] = []
    corrected: list[float] = []
    for _ in range(3):
        q0 = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.6, 2.4)])  # elbow bent: J (2 × 2) invertible
        offset = rng.normal(size=2)
        p_star = point(q0, np.zeros(2))[0] + offset * rng.uniform(0.05, 0.1) / np.linalg.norm(offset)
        Kp, Kv = rng.uniform(20.0, 40.0), rng.uniform(2.0, 6.0)  # stiffness K_p, damping K_v of (5.6.2)
        e0 = point(q0, np.zeros(2))[0] - p_star
        # the truth: the profile (5.6.2) ë = −K_p e − K_v ė from e(0) = e0, ė(0) = 0, by scipy
        profile = solve_ivp(
            lambda _t, y, Kp=Kp, Kv=Kv: np.concatenate([y[2:], -Kp * y[:2] - Kv * y[2:]]),
            (0.0, duration),
            np.concatenate([e0, np.zeros(2)]),
            method="DOP853",
            rtol=1e-12,
            atol=1e-14,
        ).y[:2, -1]
        for law, out in ((printed_task_space_acceleration, printed), (task_space_acceleration, corrected)):

            def rate(
                x: np.ndarray, law=law, p_star=p_star, Kp=Kp, Kv=Kv
            ) -> np.ndarray:  # (q, q̇) → (q̇, q̈): τ from the QP's q̈ (RNEA), the robot moved by it (ABA)
                q, v = x[:2], x[2:]
                p, p_dot, J, drift = point(q, v)
                a = law(J, drift, p - p_star, p_dot, np.zeros(2), Kp, Kv)
                tau = pin.rnea(model, data, q, v, a)
                return np.concatenate([v, pin.aba(model, data, q, v, tau)])

            x = np.concatenate([q0, np.zeros(2)])
            for _ in range(steps):  # classical Runge–Kutta (revolute joints: q + h q̇)
                k1 = rate(x)
                k2 = rate(x + 0.5 * h * k1)
                k3 = rate(x + 0.5 * h * k2)
                k4 = rate(x + h * k3)
                x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            out.append(np.linalg.norm(point(x[:2], np.zeros(2))[0] - p_star - profile) / np.linalg.norm(e0))
    return min_error(printed), max_error(corrected)


def _check_soft_stiffness(rng: np.random.Generator) -> tuple[float, float]:
    mass = rng.uniform(0.5, 2.0)
    zeta = rng.uniform(0.05, 0.2)
    stiffnesses = 10.0 ** np.sort(rng.uniform([2.0, 4.0, 6.0], [2.5, 4.5, 6.5]))
    limits: dict[bool, list[float]] = {True: [], False: []}
    linear = []
    for k in stiffnesses:
        b = 2.0 * zeta * math.sqrt(k * mass)
        h_lin = linear_stable_step(mass, k, b)  # the spring-damper without the max: eigenvalues of the step
        linear.append(h_lin)
        grid = h_lin * np.linspace(0.8, 1.1, 151)
        for clamp, out in limits.items():  # the drop simulated with and without the max
            out.append(soft_drop_stable_step(mass, k, b, grid, clamp))
    logk = np.log(stiffnesses)
    # printed: the stiffness is "because of the max function": without the max, the step limit would not
    # shrink with k. Measured: the exponent s of h_max ∝ k^s without the max, |s|
    printed = abs(float(np.polyfit(logk, np.log(limits[False]), 1)[0]))
    # corrected: h_max ∝ k^(−½) with and without the max (simulated), as the eigenvalues say
    corrected = [abs(float(np.polyfit(logk, np.log(h), 1)[0]) + 0.5) for h in (*limits.values(), linear)]
    return printed, max_error(corrected)


def _at_acceleration(
    L: Callable[..., float],
    M: np.ndarray,
    J: np.ndarray,
    gamma: np.ndarray,
    qdd_f: np.ndarray,
    lam: np.ndarray,
    qdd: np.ndarray,
) -> float:
    return L(M, J, gamma, qdd_f, qdd, lam)


def _check_lagrangian_sign(rng: np.random.Generator) -> tuple[float, float]:
    robot = _solo12()
    model, data = robot.model, robot.model.createData()
    feet = [robot.frame_id(f) for f in _FEET]
    printed: list[float] = []
    corrected: list[float] = []
    for _ in range(4):
        q, v, tau = _solo12_state(rng)
        J, gamma = _point_contacts(model, data, q, v, feet)
        qdd = pin.forwardDynamics(model, data, q, v, tau, J, gamma, 0.0).copy()  # the truth: KKT by Pinocchio
        lam = data.lambda_c.copy()  # the contact force: M q̈ + C + G = τ + J_cᵀλ_c
        M, qdd_f = _mass_matrix(model, q), pin.aba(model, model.createData(), q, v, tau)
        scale = np.linalg.norm(J.T @ lam)
        for L, out in ((printed_lagrangian, printed), (lagrangian, corrected)):
            grad = gradient(functools.partial(_at_acceleration, L, M, J, gamma, qdd_f, lam), qdd)
            out.append(np.linalg.norm(grad) / scale)
    return min_error(printed), max_error(corrected)


def _check_dual_objective(rng: np.random.Generator) -> tuple[float, float]:
    robot = _solo12()
    model, data = robot.model, robot.model.createData()
    feet = [robot.frame_id(f) for f in _FEET]
    printed, corrected = [], []
    for _ in range(4):
        q, v, tau = _solo12_state(rng)
        J, gamma = _point_contacts(model, data, q, v, feet)
        qdd = pin.forwardDynamics(model, data, q, v, tau, J, gamma, 0.0).copy()
        lam = data.lambda_c.copy()
        M = _mass_matrix(model, q)
        qdd_f = pin.aba(model, model.createData(), q, v, tau)
        G = J @ np.linalg.solve(M, J.T)
        a = J @ qdd_f + gamma
        primal = 0.5 * (qdd - qdd_f) @ M @ (qdd - qdd_f)  # the primal's optimal value (strong duality)
        printed.append(float(np.max(np.abs(printed_dual_objective(G, a, lam) - primal))) / primal)
        # corrected: its maximum is the primal optimum, reached at Pinocchio's λ_c (gradient −(G λ + a) = 0)
        corrected.append(
            max(
                abs(dual_objective(G, a, lam) - primal) / primal,
                float(np.linalg.norm(G @ lam + a) / np.linalg.norm(a)),
            )
        )
    return min_error(printed), max_error(corrected)


def _box_on_corner(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float]:
    """G_c, a_{c,f} (3) and μ of a box of random size and mass resting on its lowest corner in a random
    orientation, pushed horizontally at its centre, at rest: a contact that starts to slide."""
    mass, sides = rng.uniform(0.5, 2.0), rng.uniform(0.1, 0.4, 3)
    model, jid = _box(mass, sides)
    push = np.zeros(3)
    push[:2] = rng.normal(scale=2.0 * mass * _GRAVITY, size=2)
    points = _corners(sides)
    R = _random_rotation(rng)
    lowest = points[np.argmin((points @ R.T)[:, 2])]
    G, a = _box_contact_problem(model, jid, R, lowest[None, :], push)
    return G, a, rng.uniform(0.3, 0.6)


def _check_contact_problem(rng: np.random.Generator) -> tuple[float, float]:
    readings: dict[str, list[float]] = {"signorini": [], "cone": []}
    corrected: list[float] = []
    sliding = 0
    while sliding < 6:
        G, a, mu = _box_on_corner(rng)
        lam = _pinocchio_ncp(G, a, mu)  # the truth
        sigma = G @ lam + a
        if np.linalg.norm(sigma[:2]) < 1e-3 * np.linalg.norm(a) or lam[2] <= 0.0:
            continue  # sticking or open: the printed problem agrees there; the entry is about sliding
        sliding += 1
        for reading, out in readings.items():
            out.append(np.linalg.norm(printed_contact_problem(G, a, mu, reading) - lam) / np.linalg.norm(lam))
        corrected.append(np.linalg.norm(coulomb_contact(G, a, mu) - lam) / np.linalg.norm(lam))
    # the better of the two readings of the print (with or without its Signorini line)
    return min(max_error(v) for v in readings.values()), max_error(corrected)


def _check_relaxed(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(4):
        mass, sides = rng.uniform(0.5, 2.0), rng.uniform(0.1, 0.4, 3)
        mu = rng.uniform(0.4, 0.8)
        model, jid = _box(mass, sides)
        push = np.zeros(3)
        push[:2] = rng.normal(size=2)
        push *= (
            rng.uniform(0.1, 0.3) * mu * mass * _GRAVITY / np.linalg.norm(push)
        )  # well below μ m g: sticks
        points = _corners(sides)
        bottom = points[points[:, 2] < 0.0]  # the 4 corners of its bottom face, resting flat
        G, a = _box_contact_problem(model, jid, np.eye(3), bottom, push)
        r = rng.uniform(0.05, 0.2) * float(np.mean(np.diag(G)))
        lam = relaxed_forces(G, a, r * np.eye(12), mu)  # the relaxed problem, as its text describes it
        sigma = G @ lam + a
        printed.append(printed_relaxed_violation(lam, sigma, mu) / _GRAVITY)
        # corrected: the convex problem's solution accelerates the contacts by σ = −Rλ (it sinks and slides)
        corrected.append(np.linalg.norm(sigma + r * lam) / np.linalg.norm(r * lam))
    return min_error(printed), max_error(corrected)


def _check_tsid_constraints(rng: np.random.Generator) -> tuple[float, float]:
    robot = _solo12()
    model, data = robot.model, robot.model.createData()
    feet = [robot.frame_id(f) for f in _FEET]
    base = robot.frame_id("base_link")
    printed: list[float] = []
    corrected: list[float] = []
    for _ in range(3):
        q, v, _ = _solo12_state(rng)
        v *= 0.2
        J, gamma = _point_contacts(model, data, q, v, feet)
        M = _mass_matrix(model, q)
        h = pin.nonLinearEffects(model, model.createData(), q, v)
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        Jt = pin.computeFrameJacobian(model, data, q, base, pin.LOCAL)
        drift = pin.getFrameAcceleration(model, data, base, pin.LOCAL).vector
        target = rng.normal(size=6) - drift  # ë = J_t q̈ + J̇_t q̇ − a* = 0 for a random a* (e = ė = 0)
        for solve, out in ((printed_task_space_dynamics, printed), (task_space_dynamics, corrected)):
            qdd, tau, _ = solve(M, h, J, gamma, Jt, target)
            actuated = tau.copy()
            actuated[:6] = 0.0  # solo12's motors: no torque on the free-flyer
            true = pin.forwardDynamics(
                model, data, q, v, actuated, J, gamma, 0.0
            )  # the robot, feet on the ground
            out.append(np.linalg.norm(qdd - true) / np.linalg.norm(qdd))
    return min_error(printed), max_error(corrected)


def _check_error_rate(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(10):
        M_star = pin.SE3(_random_rotation(rng), rng.normal(size=3))
        e0 = rng.normal(size=6)
        e0 *= rng.uniform(0.5, 1.5) / np.linalg.norm(e0)  # an error of 0.5–1.5 (rad, m)
        M = M_star * pin.exp6(e0)
        v, v_star = rng.normal(size=6), rng.normal(size=6)
        dt = 1e-5

        def e(t: float, M=M, M_star=M_star, v=v, v_star=v_star) -> np.ndarray:
            return np.asarray(
                pin.log6((M_star * pin.exp6(t * v_star)).inverse() * (M * pin.exp6(t * v))).vector
            )

        rate = (e(dt) - e(-dt)) / (2.0 * dt)  # the truth: d/dt of (5.6.1) along the two motions
        scale = np.linalg.norm(rate)
        printed.append(np.linalg.norm(printed_error_rate(v, v_star) - rate) / scale)
        corrected.append(np.linalg.norm(error_rate(M, M_star, v, v_star) - rate) / scale)
    return min_error(printed), max_error(corrected)


def _check_soft_damping(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(3):
        mass, k = rng.uniform(0.5, 2.0), 10.0 ** rng.uniform(3.0, 5.0)
        b = 2.0 * rng.uniform(0.2, 0.6) * math.sqrt(k * mass)  # ζ ∈ [0.2, 0.6]
        # printed: "higher d, higher dissipation" across contacts: twice the damping on a contact 16 times
        # stiffer (half the damping ratio ζ) removes less of the impact's kinetic energy, 1 − e²
        lost = [1.0 - soft_impact_restitution(mass, s, d) ** 2 for s, d in ((k, b), (16.0 * k, 2.0 * b))]
        printed.append(lost[0] - lost[1])
        # corrected: at fixed k and m, 1 − e² grows with b (ζ from 0, the trampoline's elastic bounce, to 3);
        # e depends on ζ alone; the closed form is the simulated impact (with the max)
        grid = np.linspace(0.0, 3.0, 31) * 2.0 * math.sqrt(k * mass)
        e = np.array([soft_impact_restitution(mass, k, x) for x in grid])
        scale = rng.uniform(0.2, 5.0)
        e_b = soft_impact_restitution(mass, k, b)
        corrected += [
            float(np.max(np.maximum(-np.diff(1.0 - e**2), 0.0))),
            abs(1.0 - e[0]),
            abs(soft_impact_restitution(scale * mass, k, math.sqrt(scale) * b) - e_b),
        ]
        for x, ex in ((0.0, e[0]), (b, e_b), (grid[-1], e[-1])):
            corrected.append(abs(simulated_restitution(mass, k, float(x), rng.uniform(0.5, 2.0)) - ex))
    return min_error(printed), max_error(corrected)


_SOLES = ("left_sole_link", "right_sole_link")


def _sole_corners(mu: float) -> list[Contact]:
    """Talos's two flat soles, each on the 4 corners of a 0.2 m × 0.1 m rectangle in its sole frame (point
    contacts, normal z): 24 rows of rank 12, every sole's 4 corners sharing its 6 degrees of freedom."""
    return [
        Contact(sole, placement=pin.SE3(np.eye(3), np.array([sx * 0.1, sy * 0.05, 0.0])), mu=mu)
        for sole in _SOLES
        for sx in (-1.0, 1.0)
        for sy in (-1.0, 1.0)
    ]


def _check_redundant_contacts(rng: np.random.Generator) -> tuple[float, float]:
    from scipy.linalg import null_space

    from robokit import contact
    from robokit.errata.chapter3 import _robot

    robot = _robot("talos")
    model, data = robot.model, robot.model.createData()
    contacts = _sole_corners(0.5)
    printed, corrected = [], []
    for corner in rng.permutation(len(contacts))[:3]:
        q = robot.q0.copy()
        q[7:] += rng.normal(scale=0.1, size=model.nq - 7)
        J = contact.jacobian(robot, q, contacts)
        N = null_space(J.T)  # ker J_cᵀ: the forces that move nothing (J_c has rank 12 < 24)
        K = null_space(J)
        v = K @ rng.normal(scale=0.5, size=K.shape[1])  # a velocity the soles allow (J_c q̇ = 0)
        gamma = contact.drift(robot, q, v, contacts)
        tau = np.concatenate([np.zeros(6), rng.normal(scale=5.0, size=model.nv - 6)])  # the motors only
        solution = contact.bilateral(robot, q, v, tau, contacts)  # the minimum-norm λ_c
        lam = np.asarray(solution.forces)
        rows = slice(3 * int(corner), 3 * int(corner) + 3)
        other = lam + N @ np.linalg.lstsq(N[rows], -lam[rows], rcond=None)[0]  # that corner unloaded
        printed.append(float(np.linalg.norm(other - lam) / np.linalg.norm(lam)))
        accelerations = [pin.aba(model, data, q, v, tau + J.T @ f).copy() for f in (lam, other)]
        scale = float(np.linalg.norm(accelerations[0]))
        free = float(np.linalg.norm(J @ pin.aba(model, data, q, v, tau) + gamma))
        corrected += [
            float(np.linalg.norm(accelerations[1] - accelerations[0])) / scale,
            float(np.linalg.norm(accelerations[0] - solution.acceleration)) / scale,
            float(np.linalg.norm(other[rows]) / np.linalg.norm(lam)),
            *(float(np.linalg.norm(J @ a + gamma)) / free for a in accelerations),
        ]
    return min_error(printed), max_error(corrected)


_CHAINS = (16, 32, 64)


def _check_cholesky_complexity(rng: np.random.Generator) -> tuple[float, float]:
    from robokit.errata.chapter3 import _robot
    from robokit.textbook.contact import _ancestors, _dof_parents, _tree_cholesky

    dense_chain, tree_chain = [], []
    corrected: list[float] = []
    robots = [robokit.serial_chain(n, axes="random", rng=rng) for n in _CHAINS]
    robots += [_robot("solo12"), _robot("talos")]
    for robot in robots:
        model, n = robot.model, robot.model.nv
        q = robot.random_configuration(rng)
        M = _mass_matrix(model, q)
        S = tree_pattern(robot)
        truth = pinocchio_factor(model, q)
        L_dense, dense, _ = counted_cholesky(M)
        L_tree, tree, fill = counted_cholesky(M, S)
        depth = np.array([a.size for a in _ancestors(_dof_parents(robot))])
        L_textbook = _tree_cholesky(robot, M, _ancestors(_dof_parents(robot)))
        scale = float(np.linalg.norm(truth))
        corrected += [
            float(np.abs(M[~S]).max(initial=0.0) / np.abs(M).max()),  # M has the tree's sparsity
            abs(dense - n * (n + 1) * (2 * n + 1) / 6) / dense,  # a dense Cholesky: ≈ n³/3 flops
            abs(tree - float(np.sum((depth + 1) ** 2))) / tree,  # the tree's: Σ (d_k + 1)²
            float(fill),
            *(float(np.linalg.norm(L - truth)) / scale for L in (L_dense, L_tree, L_textbook)),
        ]
        if model.name.startswith("serial_chain"):
            dense_chain.append(dense)
            tree_chain.append(tree)
            continue
        # G_c given the factor: W = L⁻ᵀJ_cᵀ (O(m n d)), G_c = WᵀW, against J_c M⁻¹ J_cᵀ by Pinocchio
        frames = list(_FEET) if robot.name == "solo12" else ["left_sole_link", "right_sole_link"]
        J, _ = _point_contacts(model, model.createData(), q, np.zeros(n), [robot.frame_id(f) for f in frames])
        W, flops = counted_back_substitution(L_tree, J.T)
        G = J @ pin.computeMinverse(model, model.createData(), q) @ J.T
        G = np.triu(G) + np.triu(G, 1).T
        corrected += [
            float(np.linalg.norm(W.T @ W - G) / np.linalg.norm(G)),
            abs(flops - J.shape[0] * float(np.sum(1 + 2 * depth))) / flops,
        ]
    sizes = np.array(_CHAINS, dtype=float)
    # printed: "O(n²) when using a dense Cholesky" (or, read as the sparse one: O(n²)): the growth exponent of
    # the counted flops on serial chains, dense and tree-sparse (a chain has no sparsity: the same count)
    printed = min(growth_exponent(sizes, np.array(c, dtype=float)) for c in (dense_chain, tree_chain)) - 2.0
    return printed, max_error(corrected)


def _check_maximum_dissipation(rng: np.random.Generator) -> tuple[float, float]:
    from robokit import contact

    robot = _cube()
    model, data = robot.model, robot.model.createData()
    dt = 1e-3
    printed, corrected = [], []
    for _ in range(3):
        mu = rng.uniform(0.3, 0.8)
        contacts = _cube_contacts(mu)
        q = _cube_resting(rng.uniform(-np.pi, np.pi))
        v = np.zeros(6)  # sliding on the floor (body axes: horizontal) and spinning about z; every corner
        heading = rng.uniform(0.0, 2.0 * np.pi)  # slides (|v| ≥ 0.3 m/s > |ω| · 0.071 m)
        v[:2] = rng.uniform(0.3, 1.5) * np.array([math.cos(heading), math.sin(heading)])
        v[5] = rng.uniform(-3.0, 3.0)
        solution = contact.unilateral(
            robot, q, v, np.zeros(6), contacts, dt=dt, solver="pinocchio_admm", tolerance=1e-12
        )
        p = dt * np.asarray(solution.forces)
        J = contact.jacobian(robot, q, contacts)
        M = _mass_matrix(model, q)
        v_free = v + dt * pin.aba(model, data, q, v, np.zeros(6))
        kinetic = float(0.5 * v_free @ M @ v_free)
        v_plus, best = contact_dissipation(M, J, v_free, p)
        sigma = (J @ v_plus).reshape(4, 3)
        samples = [contact_dissipation(M, J, v_free, c)[1] for c in disc_samples(rng, p, mu, 200)]
        # printed: "dissipate at most the kinetic energy" admits every force of the friction discs (with the
        # normal impulses of the solution): how far below the contact's dissipation D* they go, relative
        admitted = [d for d in samples if d <= kinetic]
        printed.append((best - min_error(admitted, "admitted forces")) / best)
        # corrected: each corner's friction opposes its slip at the cone's boundary, and no force of the discs
        # dissipates more (maximum dissipation); v⁺ is the solver's
        tangential = p.reshape(4, 3)
        for (pt1, pt2, pn), (s1, s2, _) in zip(tangential, sigma, strict=True):
            if pn <= 1e-9 * tangential[:, 2].max():
                continue  # an unloaded corner (the normal impulses of 4 corners are not unique): no friction
            slip = np.array([s1, s2])
            corrected.append(
                float(np.linalg.norm(np.array([pt1, pt2]) / (mu * pn) + slip / np.linalg.norm(slip)))
            )
        corrected += [
            max(max(samples) - best, 0.0) / best,
            float(np.linalg.norm(v_plus - solution.velocity) / np.linalg.norm(v)),
        ]
    return min_error(printed), max_error(corrected)


# ---------------------------------------------------------------------------------------------------------
# The errata
# ---------------------------------------------------------------------------------------------------------

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        section="5.3",
        title="the soft contact is stiff because of k, not because of the max",
        printed=(
            "Despite being simple and easy, the soft contact model is not relevant for rigid interfaces (when "
            "k → +∞). Furthermore, it requires a very stable integrator, since the equation is stiff (because "
            "of the max function)."
        ),
        corrected=(
            "it requires small time steps (or an implicit integrator), since the equation is stiff because of "
            "the stiffness k: the contact oscillates at ω = √(k/m), and semi-implicit Euler is stable only for "
            "h ≲ 2/ω ∝ k^(−½), with or without the max; the max only makes the force non-smooth (at the "
            "step limit, the contact's entry and exit cost up to ~10 % of it)"
        ),
        explanation=(
            "The spring-damper −k p − b ṗ without the max has the same step limit, shrinking as k^(−½): the "
            "stiffness is k's. The max makes (5.3.1) piecewise linear, which the eigenvalues of one step do not"
            " see; simulated drops lose stability at 0.9–1.0 of the linear limit, not at a smaller power of k."
        ),
        metric=(
            "a mass m ∈ [0.5, 2] kg dropped from 2 cm on the soft floor (5.3.1) under gravity, damping ratio ζ ∈"
            " [0.05, 0.2] (b = 2ζ√(km)), three stiffnesses k spanning 10²–10⁶·⁵ N/m; the largest stable step "
            "of semi-implicit Euler, by simulation (4000 steps, 151 steps h on [0.8, 1.1]× the linear limit; "
            "stable: the energy above rest falls below 1e-3 of its start) with and without the max, and from "
            "the eigenvalues of the linear step matrix (numpy); printed: |s| for h_max ∝ k^s without the max "
            "(the print's cause removed: 0 if the max made it stiff); corrected: max |s + ½| over the three "
            "(with the max, without, eigenvalues)"
        ),
        check=_check_soft_stiffness,
        threshold=0.25,
        tolerance=0.05,
        kind="error",
        evaluates=(
            "the claim that the equation is stiff “because of the max function”: the step limit of "
            "semi-implicit Euler on the spring-damper with the max removed, as a function of k"
        ),
        truth=(
            "the largest stable step from the eigenvalues of the semi-implicit Euler step matrix (numpy), ∝ "
            "k^(−½), and the simulated drops with and without the max"
        ),
    ),
    Erratum(
        section="5.3",
        title="“d” is (5.3.1)'s b, and what an impact dissipates grows with ζ = b/(2√(km)), not with b alone",
        printed=(
            "Lower values of k correspond to softer contacts, while higher values of k correspond to harder "
            "objects. Higher values of d also mean higher energy dissipation; in the case of a trampoline, for "
            "instance, we would have a very low d to allow the robot to bounce back."
        ),
        corrected=(
            "Higher values of the damping b of (5.3.1) (the notes' d) mean higher energy dissipation at a given "
            "stiffness k and mass m: an impact gives back the fraction e² of its kinetic energy, the restitution "
            "e a function of the damping ratio ζ = b/(2√(km)) alone, decreasing from e = 1 at b = 0 (the "
            "trampoline's elastic bounce: right) through e = e⁻² at ζ = 1 to 0 as ζ → ∞ (the max ends the push "
            "when the force reaches 0, before p = 0 [Schwager, Pöschel 2007]); a contact 16 times stiffer "
            "needs 4 times the damping to dissipate as much"
        ),
        explanation=(
            "(5.3.1) names the damping b; d appears in this sentence only. The claim holds at fixed k and m (1 − "
            "e² increases with b, measured up to ζ = 3), but the dissipation is ζ's: twice the damping on a "
            "contact 16 times stiffer halves ζ and dissipates less."
        ),
        metric=(
            "a mass m ∈ [0.5, 2] kg hitting the floor (5.3.1) without gravity, k ∈ 10³–10⁵ N/m, ζ ∈ [0.2, 0.6], "
            "3 samples; e = exit over impact speed in closed form (soft_impact_restitution: the speed at the force's "
            "zero), checked against the impact integrated with the max (scipy solve_ivp, DOP853, "
            "an event at p = 0) at b = 0, b and ζ = 3; printed: the fraction 1 − e² dissipated by (k, b) minus "
            "that by (16k, 2b), where the larger b dissipates less, min over the samples; corrected: max of "
            "the decrease of 1 − e² along 31 values of b (ζ ∈ [0, 3]) at fixed k and m, |1 − e(b = 0)|, "
            "|e(m, k, b) − e(sm, k, √s b)| (the same ζ) and |e_closed − e_simulated|"
        ),
        check=_check_soft_damping,
        threshold=0.05,
        tolerance=1e-06,
        kind="remark",
        hypothesis=(
            "d is the damping coefficient b of (5.3.1), and the stiffness k and the mass m are held fixed: "
            "what one impact dissipates is set by the damping ratio ζ = b/(2√(km)), not by b alone"
        ),
    ),
    Erratum(
        section="5.4.2",
        title="the Lagrangian's sign: +λ_cᵀ(J_c q̈ + γ_c) does not give (5.4.3)",
        printed=(
            "ℒ(q̈, λ_c) = ½‖q̈ − q̈_f‖²_M(q) + λ_cᵀ(J_c(q)q̈ + γ_c(q, q̇)) where λ_c, the dual variable (or "
            "Lagrange multiplier), corresponds to the contact forces. The KKT conditions of the QP problem are "
            "given by: ∇_q̈ ℒ = M(q)(q̈ − q̈_f) − J_cᵀ(q)λ_c = 0 (5.4.3)"
        ),
        corrected=(
            "ℒ(q̈, λ_c) = ½‖q̈ − q̈_f‖²_M − λ_cᵀ(J_c q̈ + γ_c), whose gradient is (5.4.3) M(q̈ − q̈_f) − J_cᵀλ_c "
            "= 0, with λ_c the contact force of §5.2 (M q̈ + C + G = τ + J_cᵀλ_c); (5.4.3)–(5.4.5) and λ_c = "
            "−G_c⁻¹a_{c,f} are right as printed"
        ),
        explanation=(
            "The gradient of the printed ℒ is M(q̈ − q̈_f) + J_cᵀλ_c, not (5.4.3): at the true motion and "
            "contact forces it is 2J_cᵀλ_c, not 0. The printed ℒ is stationary at the multiplier −λ_c, the "
            "opposite of the contact force it says λ_c is; the sign slip is in ℒ, every line after it holds."
        ),
        metric=(
            "solo12, 4 point feet (world-aligned, J_c and γ_c by Pinocchio), 4 random states (q near q0, q̇, "
            "τ random); (q̈, λ_c) by pin.forwardDynamics (the KKT system, λ_c = data.lambda_c, checked to "
            "satisfy M q̈ + C + G = τ + J_cᵀλ_c); ‖∇_q̈ ℒ(q̈, λ_c)‖/‖J_cᵀλ_c‖ by central differences (exact on "
            "a quadratic); printed: ℒ as printed, min over the states (= 2); corrected: ℒ with −λ_cᵀ, max"
        ),
        check=_check_lagrangian_sign,
        threshold=0.5,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "printed_lagrangian: the gradient in q̈ of ℒ as printed (central differences), at the true motion "
            "and contact forces of solo12 on its four feet"
        ),
        truth=(
            "the KKT solution of pin.forwardDynamics with the feet's J_c, γ_c (q̈ and λ_c = data.lambda_c), at "
            "which the Lagrangian's gradient must vanish"
        ),
    ),
    Erratum(
        section="5.4.2",
        title="one, multiple or no solution: q̈ is unique whenever feasible, only λ_c can be multiple",
        printed=(
            "Note that there might be one, multiple, or no solution to this problem. This depends on whether "
            "J_c(q) is full rank, not full rank, or if γ_c(q, q̇) is not in the range space of J_c(q)."
        ),
        corrected=(
            "(5.4.2) has exactly one solution q̈ whenever J_c q̈ = −γ_c is feasible (M(q) ≻ 0 makes it strictly "
            "convex in q̈), and none when −γ_c is not in the range of J_c; the KKT system (5.4.5) has one "
            "solution (q̈, λ_c) when J_c has full row rank, and when it has not, λ_c is defined up to ker J_cᵀ "
            "(forces that cancel, J_cᵀn = 0) while q̈ = q̈_f + M⁻¹J_cᵀλ_c stays the same"
        ),
        explanation=(
            "Redundant contacts (a flat foot on its four corners) leave the forces undetermined, not the motion:"
            " every λ_c + n with J_cᵀn = 0 gives the same J_cᵀλ_c, hence the same q̈. “Multiple solutions” is "
            "true of λ_c only; the motion a simulator needs is unique."
        ),
        metric=(
            "Talos near q0 (joints + N(0, 0.1²)), each sole on the 4 corners of a 0.2 m × 0.1 m rectangle (8 "
            "point contacts held bilaterally: J_c 24 × 38 of rank 12, robokit.contact.jacobian), q̇ random in "
            "ker J_c, random motor torques, 3 samples; λ₁ the minimum-norm forces of robokit.contact.bilateral, "
            "λ₂ = λ₁ + n, n ∈ ker J_cᵀ (scipy null_space) unloading one random corner; q̈ᵢ = pin.aba(q, q̇, τ + "
            "J_cᵀλᵢ); printed: ‖λ₂ − λ₁‖/‖λ₁‖ (the forces are multiple), min; corrected: max of ‖q̈₂ − q̈₁‖/‖q̈₁‖,"
            " ‖q̈₁ − q̈_bilateral‖/‖q̈₁‖, the unloaded corner's force over ‖λ₁‖ and ‖J_c q̈ᵢ + γ_c‖/‖J_c q̈_f + "
            "γ_c‖ (both hold the soles)"
        ),
        check=_check_redundant_contacts,
        threshold=0.02,
        tolerance=1e-09,
        kind="remark",
        hypothesis=(
            "the multiplicity is that of the contact forces λ_c only: the motion q̈ is unique whenever the "
            "constraint J_c q̈ + γ_c = 0 is feasible, because M(q) ≻ 0 makes (5.4.2) strictly convex in q̈"
        ),
    ),
    Erratum(
        section="5.4.3",
        title="a dense Cholesky is O(n³), not O(n²); the sparse one costs Σ(d_k + 1)², O(n d²)",
        printed=(
            "The bottleneck of this method is the computation and inversion of G_c(q), which has a complexity "
            "of O(n³): G_c(q) := J_c(q)M(q)⁻¹J_c(q)ᵀ. This is prohibitive for large systems, as the inversion "
            "of M(q) has a complexity of O(n³). A solution is to exploit the sparsity in the Cholesky "
            "factorization of M(q). This reduced the complexity to O(n²) when using a dense Cholesky "
            "decomposition."
        ),
        corrected=(
            "A dense Cholesky of M costs n(n + 1)(2n + 1)/6 ≈ n³/3 flops: O(n³), like the inversion. The sparse "
            "one (LTL from the leaves, [Featherstone 2008] §6.5: no fill-in, L has the sparsity of M) costs "
            "Σ_k (d_k + 1)², d_k the number of ancestors of coordinate k: O(n d²) on a tree of depth d, O(n) at "
            "bounded depth (a legged robot) but n³/3 on a serial chain (d = n), no better than dense. Given the "
            "factor, W = L⁻ᵀJ_cᵀ costs m Σ_k (1 + 2d_k) = O(m n d) and G_c = WᵀW O(m² n), then its inversion "
            "O(m³) in the m contact rows. The first three sentences are right (for the dense route)"
        ),
        explanation=(
            "A dense Cholesky is never O(n²): it does n³/3 flops whatever the robot. The sparse factorisation's "
            "cost is the tree's, not n's: on a serial chain M is full and it does exactly the dense count; on "
            "Solo-12 or Talos a fraction of it (the timings are in `robokit bench contact`)."
        ),
        metric=(
            "the Cholesky of M = pin.crba at a random q performed with its operations counted (counted_cholesky:"
            " a square root, |a| divisions and |a|(|a| + 1) multiply-subtracts per coordinate), dense and "
            "restricted to the tree's sparsity (tree_pattern), on random serial chains of n = 16, 32, 64 "
            "revolute joints (robokit.serial_chain, random axes), solo12 and talos; printed: the growth "
            "exponent s of the counted flops (∝ n^s, least squares on the chains) under the better of the two "
            "readings (dense, or sparse), minus the printed 2; corrected: max over the robots of the relative "
            "gaps between the counts and n(n + 1)(2n + 1)/6 (dense) and Σ(d_k + 1)² (tree), the fill-in (0), "
            "the entries of M outside the tree's pattern, the factors (both counted ones and robokit.textbook."
            "contact's tree Cholesky) against Pinocchio's, and on solo12 (4 feet) and talos (2 soles) G_c = WᵀW "
            "against J_c M⁻¹J_cᵀ (pin.computeMinverse), W's count against m Σ(1 + 2d_k). Counts, not times: "
            "the timings are `robokit bench contact` (its Delassus section: dense vs cholesky on serial chains "
            "and Talos, metric scaling_exponent)"
        ),
        check=_check_cholesky_complexity,
        threshold=0.5,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "the claim that the complexity is O(n²) when using a dense Cholesky decomposition (or the sparse "
            "one): the growth exponent of the flops counted in a Cholesky of M on serial chains n = 16, 32, 64"
        ),
        truth=(
            "the factor of Pinocchio's sparse Cholesky (pin.cholesky.decompose after pin.crba, M = U D Uᵀ, L = "
            "√D Uᵀ), which the counted factorisations reproduce, and their counts against n(n + 1)(2n + 1)/6 "
            "and Σ(d_k + 1)² (numpy)"
        ),
    ),
    Erratum(
        section="5.4.4",
        title="the dual objective −½(G_cλ_c + 2λ_cᵀa_{c,f}) misses a λ_cᵀ and is not a_c",
        printed=(
            "This corresponds to the dual problem of the least-action principle, formally: max_{λ_c} −½ "
            "(G_c(q)λ_c + 2λ_cᵀa_{c,f}(q, q̇, q̈_f)), the bracket labelled a_c(q, q̇, q̈_f), which is the dual "
            "of the least-action principle (primal)"
        ),
        corrected=(
            "max_{λ_c} −½(λ_cᵀG_c(q)λ_c + 2λ_cᵀa_{c,f}) = −(½λ_cᵀG_cλ_c + λ_cᵀa_{c,f}), the scalar of the "
            "minimisation printed just above it with its sign changed; its maximum, at λ_c = −G_c⁻¹a_{c,f}, "
            "is the primal's optimal value ½‖q̈ − q̈_f‖²_M. The contact acceleration a_c = G_cλ_c + a_{c,f} "
            "(0 at the solution) is its gradient's opposite, not the objective"
        ),
        explanation=(
            "G_cλ_c is a vector and 2λ_cᵀa_{c,f} a scalar: the printed bracket is no objective (numpy adds the "
            "scalar to every entry) and the underbrace names it a_c, the contact acceleration G_cλ_c + a_{c,f}. "
            "With the missing λ_cᵀ it is the dual, and its value at the solution equals the primal optimum."
        ),
        metric=(
            "solo12, 4 point feet, 4 random states; G_c = J_c M⁻¹J_cᵀ, a_{c,f} = J_c q̈_f + γ_c (pin.crba, "
            "pin.aba), λ_c and q̈ by pin.forwardDynamics; the primal's optimal value p* = ½‖q̈ − q̈_f‖²_M; "
            "printed: max over the entries of |−½(G_cλ_c + 2λ_cᵀa_{c,f}) − p*|/p* (strong duality, entry by "
            "entry), min over the states; corrected: max of |dual(λ_c) − p*|/p* and ‖G_cλ_c + a_{c,f}‖/‖a_{c,f}‖"
            " (the dual's gradient at Pinocchio's λ_c)"
        ),
        check=_check_dual_objective,
        threshold=0.1,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "printed_dual_objective(G_c, a_{c,f}, λ_c) = −½(G_cλ_c + 2λ_cᵀa_{c,f}) at the contact forces of "
            "solo12 on its four feet, compared with the primal's optimum (strong duality)"
        ),
        truth=(
            "the primal optimum ½‖q̈ − q̈_f‖²_M of the KKT solution by pin.forwardDynamics (q̈_f by pin.aba, M "
            "by pin.crba)"
        ),
    ),
    Erratum(
        section="5.5.1",
        title="maximum dissipation is a maximum over the friction disc, not “at most the kinetic energy”",
        printed=(
            "When dealing with unilateral contact conditions, three conditions must be satisfied: 1. Maximum "
            "dissipation states that the contact forces should dissipate at most the kinetic energy: min_{λ_c} "
            "½λ_cᵀG_c(q)λ_c + λ_cᵀa_{c,f}(q, q̇, q̈_f)"
        ),
        corrected=(
            "Maximum dissipation states that, given the normal force, friction is the force of the disc ‖λ_T‖ ≤ "
            "μλ_n that dissipates the most power, λ_T = argmax −λ_Tᵀσ_T: it opposes the slip at the disc's "
            "boundary, λ_T = −μλ_n σ_T/‖σ_T‖ (or σ_T = 0: sticking) [Moreau 1988]; at the velocity level the "
            "friction impulses minimise the kinetic energy left after the step. “At most the kinetic energy” is "
            "passivity, which every force of the disc satisfies"
        ),
        explanation=(
            "Any contact impulse leaves a non-negative kinetic energy, so it “dissipates at most the kinetic "
            "energy”: the bound holds for every force of the friction disc, friction pushing along the slip "
            "(which injects energy) included, and selects none. On a sliding, spinning cube the solved friction "
            "opposes each corner's slip, and no force of the discs dissipates more."
        ),
        metric=(
            "a 0.1 m, 1 kg cube flat on its 4 bottom corners (robokit.simulation.scenes.cube_drop), sliding at "
            "0.3–1.5 m/s and spinning at up to 3 rad/s about z (every corner slides), μ ∈ [0.3, 0.8], one step dt = 1 ms by "
            "robokit.contact.unilateral (solver pinocchio_admm, tolerance 1e-12), 3 samples; D(p) = ½v_fᵀMv_f − "
            "½v⁺ᵀMv⁺, the energy impulses p remove; 200 random impulses with the solution's normal parts and "
            "tangential parts in the discs, then its friction reversed and removed; printed: (D* − min D)/D* "
            "over those that satisfy the printed bound D ≤ ½v_fᵀMv_f (all of them), min over the samples; "
            "corrected: max of ‖p_T/(μp_n) + σ_T/‖σ_T‖‖ per loaded corner, (max D − D*)⁺/D* over the sampled impulses "
            "and ‖v⁺ − v⁺_solver‖/‖q̇‖"
        ),
        check=_check_maximum_dissipation,
        threshold=0.5,
        tolerance=1e-08,
        kind="error",
        evaluates=(
            "the claim that maximum dissipation is the condition that the contact forces dissipate at most the "
            "kinetic energy, as a condition on the friction of a sliding cube: which impulses of the friction "
            "discs it admits"
        ),
        truth=(
            "the NCP solution by Pinocchio's ADMMConstraintSolver (robokit.contact.unilateral, solver "
            "pinocchio_admm): the energy D* its impulses remove and each corner's slip σ_T = J_c v⁺"
        ),
    ),
    Erratum(
        section="5.5.1",
        title="Coulomb's law is not a minimisation: the printed problem's friction does not oppose sliding",
        printed=(
            "The contact problem then corresponds to a Nonlinear Complementarity Problem (NCP): { min_{λ_c} "
            "½λ_cᵀG_c(q)λ_c + λ_cᵀa_{c,f}(q, q̇, q̈_f); 0 ≤ λ_{c,n} ⊥ a_{c,n} ≥ 0; √(λ_{c,x}² + λ_{c,y}²) ≤ "
            "μλ_{c,n} } which is non-convex, hence hard to solve."
        ),
        corrected=(
            "the NCP on the contact forces λ_c and accelerations a_c = G_cλ_c + a_{c,f}, per contact: λ_c ∈ "
            "K_μ = {‖λ_T‖ ≤ μλ_n}, ã_c = a_c + μ‖a_T‖e_n ∈ K_μ* and λ_c ⊥ ã_c (De Saxcé's correction), i.e. "
            "Signorini, and either sticking (a_T = 0) or sliding with λ_T = −μλ_n a_T/‖a_T‖ (maximum "
            "dissipation: the friction opposes the sliding). It is no minimisation: minimising ½λᵀG_cλ + "
            "λᵀa_{c,f} over the cone (the convex, Anitescu, problem) makes a sliding contact separate, a_n = "
            "μ‖a_T‖ > 0, and adding Signorini's line does not orient the friction against the sliding"
        ),
        explanation=(
            "On a sliding contact the two problems differ. Without the Signorini line, the minimiser's optimality"
            " a_c ∈ K_μ* lifts the contact off (a_n = μ‖a_T‖). With it, the minimum over the closed contact "
            "(a_n = 0) puts λ_T where the ellipse ‖λ_T‖ ≤ μλ_n(λ_T) meets the objective, so λ_T is not opposite "
            "to a_T whenever G_c couples the normal and tangential rows."
        ),
        metric=(
            "a box (sides 0.1–0.4 m, 0.5–2 kg) at rest on its lowest corner in a random orientation, pushed "
            "horizontally at its centre (~N(0, (2mg)²) per axis), μ ∈ [0.3, 0.6]; G_c, a_{c,f} of the corner "
            "by Pinocchio; the first 6 samples whose true contact slides; ‖λ − λ*‖/‖λ*‖, λ* by Pinocchio's "
            "ADMMConstraintSolver (tolerances 1e-13); printed: the exact minimiser of the printed problem, "
            "max over the samples, under the better of its two readings (with its Signorini line, or the "
            "minimisation over the cone alone); corrected: the NCP solved from Coulomb's law (numpy, scipy "
            "brentq), max"
        ),
        check=_check_contact_problem,
        threshold=0.01,
        tolerance=1e-08,
        kind="error",
        evaluates=(
            "printed_contact_problem(G_c, a_{c,f}, μ): the exact minimiser of the printed problem (with its "
            "Signorini line, or over the cone alone), on a box sliding on one corner"
        ),
        truth=(
            "the NCP solution by Pinocchio's ADMMConstraintSolver (Signorini, Coulomb's cone, De Saxcé's "
            "correction)"
        ),
    ),
    Erratum(
        section="5.5.2",
        title="the relaxed problem still lists the complementarity it removes: R > 0 violates it",
        printed=(
            "This is done by removing the complementarity condition, and by regularizing the forces: { min_{λ_c}"
            " ½λ_cᵀ(G_c(q) + R)λ_c + λ_cᵀa_{c,f}(q, q̇, q̈_f); √(λ_{c,x}² + λ_{c,y}²) ≤ μλ_{c,n}; 0 ≤ λ_{c,n} ⊥"
            " a_{c,n} ≥ 0 } where R is a regularization term. This problem becomes convex"
        ),
        corrected=(
            "{ min_{λ_c} ½λ_cᵀ(G_c + R)λ_c + λ_cᵀa_{c,f}; ‖λ_T‖ ≤ μλ_n } without the complementarity line, a "
            "convex problem; its solution accelerates the contacts by a_c = G_cλ_c + a_{c,f} = −Rλ_c where the "
            "forces are inside the cone: a resting box sinks (a_n = −Rλ_n < 0) and slides (a_T = −Rλ_T), the "
            "“physical inconsistencies”, which vanish as R → 0"
        ),
        explanation=(
            "The printed system keeps 0 ≤ λ_n ⊥ a_n ≥ 0 that the sentence says is removed; with it the problem is"
            " not convex, and the solution of the convex problem violates it: on a box resting flat, every "
            "contact pushes (λ_n > 0) while its normal acceleration is −Rλ_n < 0."
        ),
        metric=(
            "a box (sides 0.1–0.4 m, 0.5–2 kg) resting flat on its 4 bottom corners, pushed horizontally at "
            "10–30 % of μmg (it sticks), μ ∈ [0.4, 0.8], R = r I with r ∈ [0.05, 0.2]× the mean diagonal of "
            "G_c (Pinocchio); λ the relaxed problem's solution (ProxSuite, friction pyramid, eps 1e-12); printed:"
            " the violation of the printed lines at λ, max over the contacts of the cone's and "
            "Signorini's violations (the complementarity as |λ_n a_n|/λ_n), over g, min over 4 boxes; "
            "corrected: ‖a_c + Rλ‖/‖Rλ‖, max"
        ),
        check=_check_relaxed,
        threshold=0.01,
        tolerance=1e-08,
        kind="error",
        evaluates=(
            "the printed relaxed system, its complementarity line included (printed_relaxed_violation), at the "
            "solution of the convex relaxed problem its text describes, on a box resting flat"
        ),
        truth=(
            "the relaxed problem solved by ProxSuite on Pinocchio's Delassus matrix and free contact "
            "acceleration (numpy), a convex QP"
        ),
    ),
    Erratum(
        section="5.6",
        title="the objective ‖ë + K_p ė + K_v e‖ swaps the gains of its own profile (5.6.2)",
        printed=(
            "We can then solve the following optimization problem: min_{q̈, τ, λ_c} ½‖ë + K_p ė + K_v e‖² "
            "s.t. M(q)q̈ + C(q, q̇) + G(q) = τ + J_cᵀ(q)λ_c with λ_c the contact forces."
        ),
        corrected=(
            "min_{q̈, τ, λ_c} ½‖ë + K_v ė + K_p e‖² s.t. the same dynamics, whose zero is the profile (5.6.2) "
            "ë = −K_p e − K_v ė (K_p the stiffness on e, K_v the damping on ė)"
        ),
        explanation=(
            "(5.6.2) two lines above puts K_p on e and K_v on ė; the objective puts K_p on ė and K_v on e. "
            "Driven to its zero it imposes ë = −K_v e − K_p ė, another error dynamics: with a stiff K_p and a "
            "light K_v (say 30 and 4) the profile settles in about a second, the printed one is overdamped "
            "and still has most of its error then."
        ),
        metric=(
            "planar_2r ('ee', a position error e = p − p* in its x-z plane, so that ë = J q̈ + J̇q̇ − a* holds "
            "exactly and only the gains are the print's), 3 still targets 0.05–0.1 m from rest at an elbow "
            "in [0.6, 2.4] rad, K_p ∈ [20, 40], K_v ∈ [2, 6]; the problem solved at every instant (no "
            "contact: τ = RNEA of its q̈), the robot moved by pin.aba(q, q̇, τ), RK4 over T = 1 s (200 "
            "steps); ‖e(T) − e_(5.6.2)(T)‖/‖e(0)‖, e_(5.6.2) the profile from the same e(0), ė(0) = 0 by "
            "scipy solve_ivp; printed: the objective as printed, min over the targets; corrected: "
            "‖ë + K_v ė + K_p e‖, max"
        ),
        check=_check_task_space_gains,
        threshold=0.1,
        tolerance=1e-06,
        kind="error",
        evaluates=(
            "printed_task_space_acceleration(J, J̇q̇, e, ė, a*, K_p, K_v): the q̈ minimising ½‖ë + K_p ė + "
            "K_v e‖² (least squares; τ by RNEA satisfies the constraint), in closed loop on planar_2r"
        ),
        truth=(
            "the error profile (5.6.2) ë = −K_p e − K_v ė by scipy solve_ivp (DOP853), against e(T) of the "
            "robot by Pinocchio's forward kinematics (pin.aba moving it)"
        ),
    ),
    Erratum(
        section="5.6",
        title="the problem constrains only the dynamics: the contacts slip and the base is actuated",
        printed=(
            "We can then solve the following optimization problem: min_{q̈, τ, λ_c} ½‖ë + K_p ė + K_v e‖² "
            "s.t. M(q)q̈ + C(q, q̇) + G(q) = τ + J_cᵀ(q)λ_c with λ_c the contact forces."
        ),
        corrected=(
            "the same objective subject to M q̈ + C + G = Sᵀτ + J_cᵀλ_c (no torque on the unactuated "
            "free-flyer), the contacts held, J_c q̈ + γ_c = 0, and, as inequalities, λ_c in the friction "
            "cones (pyramids) and τ within its limits"
        ),
        explanation=(
            "With the dynamics as the only constraint, τ ∈ ℝ^nv is free, so any q̈ satisfies it (τ = M q̈ + C + "
            "G − J_cᵀλ_c for any λ_c): the problem ignores the contacts, λ_c is arbitrary, and the solution "
            "pushes the floating base with torques no motor has; applied to the robot standing on its feet, "
            "that τ gives another motion."
        ),
        metric=(
            "solo12 near q0, 4 point feet on the ground, 3 random states (q̇ ~ N(0, 0.2²)), a random base "
            "acceleration task (6-D, LOCAL, e = ė = 0 so only the constraints matter); the problem's "
            "minimum-norm solution (q̈, τ, λ_c) (numpy lstsq on its KKT system); ‖q̈ − q̈_true‖/‖q̈‖ with "
            "q̈_true = pin.forwardDynamics(q, q̇, τ with its base rows zeroed, J_c, γ_c), the motion of the "
            "robot on its feet; printed: the problem as printed, min; corrected: with J_c q̈ + γ_c = 0 and "
            "τ_base = 0, max"
        ),
        check=_check_tsid_constraints,
        threshold=0.1,
        tolerance=1e-08,
        kind="error",
        evaluates=(
            "printed_task_space_dynamics: the solution of the problem as printed (dynamics the only "
            "constraint), its τ applied to solo12 standing on its four feet"
        ),
        truth=(
            "the rigid-contact motion of solo12 under that τ (unactuated base) by pin.forwardDynamics with the "
            "feet's J_c, γ_c"
        ),
    ),
    Erratum(
        section="5.6",
        title="ė = v − v* holds at e = 0 only: ė = Jlog₆(e)(v − Ad v*)",
        printed=(
            "Consider the actual position and speed of the end effector, (M, v, a). … e := M ⊖ M* = "
            "log_SE(3)((M*)⁻¹M) (5.6.1). The error in velocity space is given by: ė = v − v* and the "
            "acceleration of the error is: ë = a − a* = J(q)q̈ + J̇(q, q̇)q̇ − a*"
        ),
        corrected=(
            "ė = Jlog₆(M*⁻¹M)(v − Ad_{M⁻¹M*}v*), v and v* the twists of M and M* in their own local frames, "
            "which is v − v* at e = 0; likewise ë = a − a* only to first order in e. v − v* is the usual "
            "velocity error of task-space control, whose law (5.6.2) still drives e to 0"
        ),
        explanation=(
            "The log is not linear: away from the target the derivative of (5.6.1) is Jlog₆(e) applied to the "
            "relative twist, with v* moved to M's frame by the adjoint; for an error of 0.5–1.5 rad or m, "
            "v − v* is off by about 10 %."
        ),
        metric=(
            "10 random targets M* (uniform rotation, N(0, 1) translation), M = M* exp₆(e₀) with ‖e₀‖ ∈ [0.5, "
            "1.5], random body twists v, v* ~ N(0, 1); the truth: d/dt log₆((M* exp₆(t v*))⁻¹ M exp₆(t v)) "
            "at t = 0 (central difference, 1e-5, pin.log6); relative error; printed: ė = v − v*, min; corrected:"
            " Jlog₆ (pin.Jlog6) of the relative twist, max"
        ),
        check=_check_error_rate,
        threshold=0.01,
        tolerance=1e-07,
        kind="remark",
        hypothesis=(
            "a small error e (near the target), where Jlog₆(e) ≈ I and Ad_{M⁻¹M*} ≈ I, or the velocity error "
            "taken as the twist difference v − v* by definition rather than as the derivative of (5.6.1)"
        ),
    ),
)
