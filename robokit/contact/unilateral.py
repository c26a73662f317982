"""Rigid unilateral contacts with Coulomb friction (§5.5.1): the NCP at the acceleration or velocity level, and
impacts.

With G_c = J_c M⁻¹ J_cᵀ and a_{c,f} = J_c q̈_f + γ_c (§5.4.2), the contact accelerations are
σ = G_c λ + a_{c,f}, and §5.5.1's conditions — Signorini's 0 ≤ λ_n ⊥ σ_n ≥ 0, Coulomb's ‖λ_T‖ ≤ μ λ_n and
maximal dissipation — are, per point contact, the cone complementarity problem

    λ ∈ K_μ,   σ + μ‖σ_T‖ e_n ∈ K_μ*,   λ ⊥ σ + μ‖σ_T‖ e_n             (:mod:`robokit.contact.ncp`)

(frame contacts are bilateral: σ = 0). At the velocity (impulse) level, step ``dt``, the same problem holds
for the mean force λ = p/dt and the contact velocities σ = J_c v⁺ = dt G_c λ + J_c v_f, v_f = q̇ + dt q̈_f;
then v⁺ = v_f + dt M⁻¹J_cᵀλ (the time-stepping scheme of [Moreau 1988]).

Solvers (``solver=``):

- ``"admm"`` (default: robust on the redundant, singular G_c of a box on four corners, and the fewest
  iterations), ``"pgs"``: robokit's own (:func:`robokit.contact.ncp.admm`, :func:`robokit.contact.ncp.pgs`);
- ``"pinocchio_admm"``, ``"pinocchio_pgs"``: Pinocchio 4's ``ADMMConstraintSolver`` / ``PGSConstraintSolver``
  on the same (G_c, g), with the constraint models of :func:`robokit.contact.constraint_models`;
- ``"relaxed_qp"``: §5.5.2's convex relaxation with the friction pyramid in ProxSuite
  (:func:`robokit.contact.relaxed` with ``regularization=`` :data:`RELAXED_QP_REGULARIZATION`) — not the NCP.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import Contact, contact_residuals
from robokit.contact import ncp as _ncp
from robokit.contact.constraints import constraint_models_raw
from robokit.contact.delassus import delassus_cholesky, delassus_dense, free_motion_raw
from robokit.contact.kinematics import Resolved, check_contacts, gap_raw, jacobian_raw, resolve
from robokit.errors import InvalidArgument
from robokit.results import ContactSolution

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["RELAXED_QP_REGULARIZATION", "UNILATERAL_SOLVERS", "impact", "unilateral"]

#: The solvers of :func:`unilateral`.
UNILATERAL_SOLVERS = ("admm", "pgs", "pinocchio_admm", "pinocchio_pgs", "relaxed_qp")
#: The regularisation R (× I, in the units of G_c: 1/kg at the acceleration level) that
#: ``unilateral(solver="relaxed_qp")`` gives :func:`robokit.contact.relaxed`.
RELAXED_QP_REGULARIZATION = 1e-6
#: Iteration budget of Pinocchio's solvers when ``max_iterations`` is None.
PINOCCHIO_MAX_ITERATIONS = 2000


class ContactProblem(NamedTuple):
    """A contact problem assembled at one state: σ = G λ + g, with λ the (mean) contact forces.

    At the acceleration level G = G_c, g = a_{c,f} (+ Baumgarte); at the velocity level, step dt, G = dt G_c
    and g = J_c v_f (+ the stabilisation shift), so that σ = J_c v⁺.
    """

    robot: Any
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    contacts: tuple[Contact, ...]
    resolved: list[Resolved]
    dt: float | None
    G: np.ndarray
    g: np.ndarray
    J: np.ndarray


def with_friction(contacts: Any, mu: Any) -> tuple[Contact, ...]:
    """``contacts`` checked (non-empty Contacts) with μ given to the point contacts that have none.

    Raises:
        InvalidArgument: empty or not Contacts; μ < 0; a point contact left without μ (named).
    """
    items = check_contacts(contacts)
    default = None if mu is None else _validate.scalar(mu, "mu", nonnegative=True)
    out = tuple(c.with_friction(default) for c in items)
    for i, c in enumerate(out):
        if c.kind == "point" and c.mu is None:
            raise InvalidArgument(
                f"contacts[{i}] ({c.name or repr(c.frame)}): a unilateral point contact needs Coulomb's μ; "
                "give the Contact a mu or pass mu= (none was given)"
            )
    return out


def assemble(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Any,
    *,
    dt: Any,
    mu: Any,
    stabilization: Any = 0.0,
    delassus_method: str = "cholesky",
) -> ContactProblem:
    """Validate the inputs and build the :class:`ContactProblem` (shared by :func:`unilateral` and
    :func:`robokit.contact.relaxed`).

    ``stabilization`` β ∈ [0, 1] (velocity level only): a penetrating point contact (gap < 0) has the normal
    target σ_n ≥ β·(−gap)/dt instead of σ_n ≥ 0 (g_n shifted by β·gap/dt), which pushes it out in 1/β steps.
    """
    q = _validate.configuration(robot, q)
    v = _validate.tangent(robot, v)
    tau = _validate.vector(tau, robot.nv, "tau")
    step = None if dt is None else _validate.scalar(dt, "dt", positive=True)
    beta = _validate.scalar(stabilization, "stabilization", nonnegative=True)
    method = _validate.choice(delassus_method, ("cholesky", "dense"), "delassus_method")
    if beta and step is None:
        raise InvalidArgument("stabilization: only at the velocity level (give dt=)")
    items = with_friction(contacts, mu)
    resolved = resolve(robot, items)
    model, data = robot.model, robot.data
    free = free_motion_raw(model, data, q, v, tau, resolved)
    J = jacobian_raw(model, data, resolved)  # joint Jacobians at q from free_motion_raw
    if beta:
        gaps = gap_raw(data, resolved)
    G = (
        delassus_cholesky(model, data, q, resolved)
        if method == "cholesky"
        else delassus_dense(model, data, q, J)
    )
    G = 0.5 * (G + G.T)
    if step is None:
        return ContactProblem(robot, q, v, tau, items, resolved, None, G, free.contact.copy(), J)
    g = J @ (v + step * free.acceleration)
    if beta:
        for k, r in enumerate(resolved):
            if r.contact.kind == "point" and gaps[k] < 0.0:
                g[r.rows.start + 2] += beta * gaps[k] / step
    return ContactProblem(robot, q, v, tau, items, resolved, step, step * G, g, J)


def finish(
    problem: ContactProblem,
    forces: np.ndarray,
    *,
    iterations: int,
    converged: bool,
    method: str,
    reason: str,
    start: float,
    regularization: float = 0.0,
) -> ContactSolution:
    """The :class:`ContactSolution` of the forces λ: the motion (q̈ = ABA(q, q̇, τ + J_cᵀλ), or v⁺ = q̇ + dt q̈),
    σ = G λ + g and the residuals (:func:`robokit._conventions.contact_residuals`)."""
    model, data = problem.robot.model, problem.robot.data
    q, v, tau = problem.q, problem.v, problem.tau
    generalized = tau + problem.J.T @ forces
    qdd = pin.aba(model, data, q, v, generalized).copy()
    dynamics = float(np.abs(pin.rnea(model, data, q, v, qdd) - generalized).max())
    sigma = problem.G @ forces + problem.g
    m = problem.g.size
    redundant = bool(np.linalg.matrix_rank(problem.J) < m)
    if problem.dt is None:
        acceleration, velocity = qdd, None
    else:
        acceleration, velocity = None, v + problem.dt * qdd
        dynamics *= problem.dt
    residuals = contact_residuals(forces, sigma, problem.contacts, unilateral=True, dynamics=dynamics)
    return ContactSolution(
        acceleration,
        velocity,
        forces,
        problem.contacts,
        residuals,
        int(iterations),
        bool(converged),
        method,
        reason,
        regularization,
        redundant,
        time.perf_counter() - start,
    )


def _pinocchio(problem: ContactProblem, kind: str, tol: float, iters: int, warm: np.ndarray | None) -> Any:
    """Pinocchio 4's ADMM / PGS constraint solver on (G, g) (the notes' recipe: CRBA in the WORLD convention,
    calc of every constraint, a copy of the Delassus matrix, tolerances ~1e-10)."""
    robot = problem.robot
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, problem.q)
    cms, cds = constraint_models_raw(model, data, problem.resolved)
    pin.crba(model, data, problem.q, pin.Convention.WORLD)
    for cm, cd in zip(cms, cds, strict=True):
        cm.calc(model, data, cd)
    m = problem.g.size
    if kind == "admm":
        settings: Any = pin.ADMMSolverSettings()
        result: Any = pin.ADMMSolverResult()
        solver: Any = pin.ADMMConstraintSolver(m)
    else:
        settings, result, solver = pin.PGSSolverSettings(), pin.PGSSolverResult(), pin.PGSConstraintSolver(m)
    settings.absolute_feasibility_tol = settings.relative_feasibility_tol = tol
    settings.absolute_complementarity_tol = settings.relative_complementarity_tol = tol
    settings.max_iterations = iters
    if warm is not None:
        result.setConstraintImpulseGuess(warm)
    G = np.array(problem.G, copy=True)  # the operator must not share (nor change) our matrix
    solver.solve(pin.DelassusOperatorDense(G), problem.g, cms, cds, settings, result)
    forces = np.array(result.retrieveConstraintImpulses(), dtype=float, copy=True)
    return forces, int(result.iterations), bool(result.converged)


def _warm(warm_start: Any, m: int) -> np.ndarray | None:
    return None if warm_start is None else _validate.vector(warm_start, m, "warm_start").copy()


def solve_problem(
    problem: ContactProblem,
    solver: str,
    *,
    tolerance: float,
    max_iterations: int | None,
    warm_start: np.ndarray | None,
    start: float,
) -> ContactSolution:
    """Run one NCP solver on an assembled problem (inputs already checked).

    At the velocity level the solvers see the impulses p = dt λ, σ = G_c p + J_c v_f: the Delassus matrix in its
    own units (1/kg), whatever dt (dt G_c with dt = 1e-3 is a thousand times smaller, far from the penalty and
    step sizes the solvers start from: Pinocchio's ADMM ran out of its 2000 iterations on a Panda there). The
    cone and the complementarity are the same for p and λ."""
    scale = 1.0 if problem.dt is None else problem.dt
    if scale != 1.0:
        scaled = problem._replace(G=problem.G / scale)
        impulses = solve_problem(
            scaled._replace(dt=None),
            solver,
            tolerance=tolerance * scale,  # the residuals in impulse units: what ``tolerance`` asks of λ
            max_iterations=max_iterations,
            warm_start=None if warm_start is None else warm_start * scale,
            start=start,
        )
        return finish(
            problem,
            impulses.forces / scale,
            iterations=impulses.iterations,
            converged=impulses.converged,
            method=impulses.method,
            reason=impulses.reason,
            start=start,
        )
    if solver in ("admm", "pgs"):
        structure = _ncp.blocks(problem.contacts)
        lam0 = np.zeros(problem.g.size) if warm_start is None else warm_start
        if solver == "admm":
            iters = _ncp.ADMM_MAX_ITERATIONS if max_iterations is None else max_iterations
            res = _ncp._admm(problem.G, problem.g, structure, lam0, tolerance, iters, None, True)
        else:
            iters = _ncp.PGS_MAX_ITERATIONS if max_iterations is None else max_iterations
            res = _ncp._pgs(problem.G, problem.g, structure, lam0, tolerance, iters, 1.0, "cone")
        return finish(
            problem,
            res.forces,
            iterations=res.iterations,
            converged=res.converged,
            method=solver,
            reason=res.reason,
            start=start,
        )
    iters = PINOCCHIO_MAX_ITERATIONS if max_iterations is None else max_iterations
    forces, done, ok = _pinocchio(problem, solver.removeprefix("pinocchio_"), tolerance, iters, warm_start)
    if not np.isfinite(forces).all():
        forces, ok, reason = np.zeros_like(forces), False, "diverged"
    else:
        reason = "converged" if ok else "max_iterations"
    return finish(problem, forces, iterations=done, converged=ok, method=solver, reason=reason, start=start)


def unilateral(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    *,
    solver: str = "admm",
    dt: float | None = None,
    mu: float | None = None,
    tolerance: float = 1e-10,
    max_iterations: int | None = None,
    warm_start: Any = None,
    stabilization: float = 0.0,
    delassus_method: str = "cholesky",
) -> ContactSolution:
    """Rigid unilateral contacts with Coulomb friction (§5.5.1): the NCP on (G_c, a_{c,f}), or at the velocity
    level with ``dt``.

    Args:
        robot, q, v, tau: the robot, its state ``(nq,)``, ``(nv,)`` and the joint torques ``(nv,)``.
        contacts: the contacts (point: unilateral with Coulomb's μ; frame: bilateral welds).
        solver: one of :data:`UNILATERAL_SOLVERS` (module docstring); default ``"admm"``.
        dt: None: the acceleration level (``.acceleration`` = q̈); > 0: the velocity (impulse) level of one
            step (``.velocity`` = v⁺, ``.forces`` = the mean forces p/dt).
        mu: Coulomb's μ for the point contacts whose ``mu`` is None.
        tolerance: on the NCP residual (:func:`robokit.contact.ncp.ncp_residual`); Pinocchio's feasibility and
            complementarity tolerances; ProxSuite's eps_abs for ``"relaxed_qp"``.
        max_iterations: None: the solver's default budget.
        warm_start: an initial λ ``(m,)`` (e.g. the previous step's forces).
        stabilization: β ≥ 0, velocity level only: a penetrating contact's normal target σ_n ≥ β·depth/dt.
        delassus_method: ``"cholesky"`` (§5.4.3) or ``"dense"``.

    Returns:
        :class:`robokit.results.ContactSolution`; a solver that does not converge says so (``converged``,
        ``reason``) and returns its last iterate — never NaN.

    Raises:
        InvalidArgument: an unknown solver, empty contacts, a point contact without μ (named), dt ≤ 0.
        FrameNotFound: an unknown frame. DimensionError, NonFiniteInput, InvalidConfiguration: bad arrays.
    """
    start = time.perf_counter()
    name = _validate.choice(solver, UNILATERAL_SOLVERS, "solver")
    tol = _validate.scalar(tolerance, "tolerance", positive=True)
    iters = None if max_iterations is None else _validate.integer(max_iterations, "max_iterations", minimum=1)
    if name == "relaxed_qp":
        from robokit.contact.relaxed import relaxed

        return relaxed(
            robot,
            q,
            v,
            tau,
            contacts,
            regularization=RELAXED_QP_REGULARIZATION,
            cone="pyramid",
            dt=dt,
            mu=mu,
            tolerance=tol,
            max_iterations=iters,
            stabilization=stabilization,
            delassus_method=delassus_method,
        )
    problem = assemble(
        robot, q, v, tau, contacts, dt=dt, mu=mu, stabilization=stabilization, delassus_method=delassus_method
    )
    warm = _warm(warm_start, problem.g.size)
    return solve_problem(problem, name, tolerance=tol, max_iterations=iters, warm_start=warm, start=start)


def impact(
    robot: Robot,
    q: Any,
    v: Any,
    contacts: Sequence[Contact],
    *,
    solver: str = "admm",
    mu: float | None = None,
    restitution: float = 0.0,
    tolerance: float = 1e-10,
    max_iterations: int | None = None,
) -> ContactSolution:
    """The impulse p at the instant of an impact, and the velocity just after it, v⁺ = q̇ + M⁻¹J_cᵀp (§5.5.1 at
    the velocity level with v_f = q̇: no time passes, so neither τ nor gravity act).

    The NCP is solved on (G_c, J_c q̇ + shift) for p: inelastic (``restitution`` e = 0: the contact's normal
    velocity after the impact σ_n⁺ ≥ 0, and = 0 where it pushes); with e ∈ (0, 1] a contact that was approaching
    (σ_n⁻ < 0) gets the target σ_n⁺ ≥ −e σ_n⁻ (Newton's law of restitution).

    Returns:
        :class:`ContactSolution` with ``.velocity`` = v⁺, ``.forces`` = the impulses p [N·s] (no dt here),
        ``.acceleration`` = None; the residuals are those of (p, σ = J_c v⁺ + e σ_n⁻ shift).

    Raises:
        InvalidArgument: an unknown solver (``"relaxed_qp"`` is not offered here), e ∉ [0, 1], empty contacts,
        a contact without μ. FrameNotFound, DimensionError, NonFiniteInput, InvalidConfiguration: as
        :func:`unilateral`.
    """
    start = time.perf_counter()
    name = _validate.choice(solver, UNILATERAL_SOLVERS[:4], "solver")
    e = _validate.scalar(restitution, "restitution", nonnegative=True)
    if e > 1.0:
        raise InvalidArgument(f"restitution: expected e in [0, 1], received {e}")
    tol = _validate.scalar(tolerance, "tolerance", positive=True)
    iters = None if max_iterations is None else _validate.integer(max_iterations, "max_iterations", minimum=1)
    q = _validate.configuration(robot, q)
    v = _validate.tangent(robot, v)
    items = with_friction(contacts, mu)
    resolved = resolve(robot, items)
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, q)
    J = jacobian_raw(model, data, resolved)
    G = delassus_cholesky(model, data, q, resolved)
    G = 0.5 * (G + G.T)
    g = J @ v
    if e:
        for r in resolved:
            if r.contact.kind == "point":
                n = r.rows.start + 2
                g[n] += e * min(g[n], 0.0)
    problem = ContactProblem(robot, q, v, np.zeros(robot.nv), items, resolved, None, G, g, J)
    solution = solve_problem(problem, name, tolerance=tol, max_iterations=iters, warm_start=None, start=start)
    p = solution.forces
    Minv = pin.computeMinverse(model, data, q)
    Minv = np.triu(Minv) + np.triu(Minv, 1).T
    dv = Minv @ (J.T @ p)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    dynamics = float(np.abs(M @ dv - J.T @ p).max())
    sigma = G @ p + g
    residuals = contact_residuals(p, sigma, items, unilateral=True, dynamics=dynamics)
    return ContactSolution(
        None,
        v + dv,
        p,
        items,
        residuals,
        solution.iterations,
        solution.converged,
        name,
        solution.reason,
        0.0,
        solution.redundant,
        time.perf_counter() - start,
    )
