"""The relaxed contact problem of §5.5.2: a convex problem in place of the NCP, and what it costs physically.

Dropping the complementarity of §5.5.1 and regularising the forces gives

    min_λ ½ λᵀ(G_c + R)λ + λᵀ a_{c,f}    s.t.   λ_i ∈ K_μ  (each point contact)                    (§5.5.2)

(at the velocity level: dt G_c + R and J_c v_f). Its optimality conditions are σ̂ = (G_c + R)λ + a_{c,f} ∈ K*,
λ ∈ K, λ ⊥ σ̂, so the actual contact acceleration σ = G_c λ + a_{c,f} = σ̂ − Rλ:

- it is not Signorini's σ_n = 0 where λ_n > 0: a resting contact sinks at σ_n = −R λ_n;
- a sticking contact (λ inside the cone, σ̂ = 0) slips at σ_T = −R λ_T: "sliding at rest";
- without De Saxcé's correction, σ̂ ∈ K_μ* means σ̂_n ≥ μ‖σ̂_T‖: a sliding contact separates (σ_n > 0) even
  as R → 0 — the convex relaxation's dilation [Anitescu 2006].

Hence the gap to the NCP grows with R, and vanishes as R → 0 only for sticking or separating contacts.
:func:`relaxation_gap` measures all this against an NCP solve.

Two routes (``cone=``):

- ``"pyramid"``: the inscribed friction pyramid of :func:`robokit.contact.cones.pyramid` (``facets`` rows per
  point contact), a dense QP in ProxSuite [Bambade et al. 2022] — ``method="relaxed_qp"``;
- ``"exact"``: the second-order cones, by robokit's ADMM without De Saxcé's correction
  (:func:`robokit.contact.ncp.admm`'s loop on the convex problem) — ``method="relaxed_exact"``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from proxsuite import proxqp

from robokit import _validate
from robokit._conventions import Contact
from robokit.contact import ncp as _ncp
from robokit.contact.cones import pyramid
from robokit.contact.unilateral import ContactProblem, assemble, finish, solve_problem
from robokit.errors import InvalidArgument
from robokit.results import ContactSolution

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["RELAXED_CONES", "RelaxationGap", "relaxation_gap", "relaxed"]

#: The friction sets of :func:`relaxed`.
RELAXED_CONES = ("pyramid", "exact")
#: ProxSuite's iteration budget when ``max_iterations`` is None.
PROXQP_MAX_ITERATIONS = 10000
#: ProxSuite wants finite bounds: −∞ becomes this.
_PROXQP_INFINITY = 1e20


def _regularization(R: Any, m: int) -> np.ndarray:
    if np.ndim(R) == 0:
        return np.full(m, _validate.scalar(R, "regularization", nonnegative=True))
    arr = _validate.vector(R, m, "regularization")
    if (arr < 0.0).any():
        raise InvalidArgument(f"regularization: expected R ≥ 0 on every row, received {arr.tolist()}")
    return arr.copy()


def _pyramids(problem: ContactProblem, facets: int) -> np.ndarray:
    """C ``(n_in, m)``: the pyramid rows of every point contact, block by block (frame contacts: none)."""
    out = []
    for r in problem.resolved:
        c = r.contact
        if c.kind != "point":
            continue
        P = pyramid(c.mu, facets)
        block = np.zeros((P.shape[0], problem.g.size))
        block[:, r.rows] = P
        out.append(block)
    return np.vstack(out) if out else np.zeros((0, problem.g.size))


def _solve_qp(H: np.ndarray, g: np.ndarray, C: np.ndarray, tol: float, iters: int) -> tuple[np.ndarray, Any]:
    m, n_in = g.size, C.shape[0]
    qp = proxqp.dense.QP(m, 0, n_in)
    qp.settings.eps_abs = tol
    qp.settings.eps_rel = 0.0
    qp.settings.max_iter = iters
    qp.settings.verbose = False
    if n_in:
        qp.init(H, g, None, None, C, np.full(n_in, -_PROXQP_INFINITY), np.zeros(n_in))
    else:
        qp.init(H, g, None, None, None, None, None)
    qp.solve()
    return np.array(qp.results.x, dtype=float, copy=True), qp.results.info


def relaxed(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    *,
    regularization: Any,
    cone: str = "pyramid",
    dt: float | None = None,
    mu: float | None = None,
    facets: int = 4,
    tolerance: float = 1e-10,
    max_iterations: int | None = None,
    stabilization: float = 0.0,
    delassus_method: str = "cholesky",
) -> ContactSolution:
    """The relaxed contact problem of §5.5.2: min ½λᵀ(G_c + R)λ + λᵀa_{c,f} over the friction set.

    Args:
        robot, q, v, tau, contacts, dt, mu, stabilization, delassus_method: as
            :func:`robokit.contact.unilateral`.
        regularization: R ≥ 0, a scalar (R·I) or one weight per row ``(m,)``, in the units of the problem's
            G (G_c at the acceleration level [1/kg], dt G_c at the velocity level [s/kg]).
        cone: ``"pyramid"`` (ProxSuite QP, ``facets`` rows per point contact) or ``"exact"`` (ADMM on the
            second-order cones).
        facets: k ≥ 3 facets of the inscribed pyramid.
        tolerance: ProxSuite's eps_abs / ADMM's residual tolerance (on the convex problem's KKT conditions).
        max_iterations: None: the solver's default budget.

    Returns:
        :class:`ContactSolution` (method ``"relaxed_qp"`` or ``"relaxed_exact"``, ``regularization`` the
        largest R), whose residuals are those of the NCP — the complementarity residual is the gap the
        relaxation leaves (module docstring).

    Raises:
        InvalidArgument: an unknown cone, R < 0, facets < 3, and as :func:`robokit.contact.unilateral`.
    """
    start = time.perf_counter()
    kind = _validate.choice(cone, RELAXED_CONES, "cone")
    k = _validate.integer(facets, "facets", minimum=3)
    tol = _validate.scalar(tolerance, "tolerance", positive=True)
    iters = None if max_iterations is None else _validate.integer(max_iterations, "max_iterations", minimum=1)
    problem = assemble(
        robot, q, v, tau, contacts, dt=dt, mu=mu, stabilization=stabilization, delassus_method=delassus_method
    )
    R = _regularization(regularization, problem.g.size)
    H = problem.G + np.diag(R)
    if kind == "pyramid":
        lam, info = _solve_qp(H, problem.g, _pyramids(problem, k), tol, iters or PROXQP_MAX_ITERATIONS)
        ok = info.status == proxqp.PROXQP_SOLVED
        reason = "converged" if ok else str(info.status).rsplit(".", 1)[-1]
        if not np.isfinite(lam).all():
            lam, ok, reason = np.zeros_like(lam), False, "diverged"
        done, method = int(info.iter), "relaxed_qp"
    else:
        structure = _ncp.blocks(problem.contacts)
        res = _ncp._admm(
            H,
            problem.g,
            structure,
            np.zeros(problem.g.size),
            tol,
            iters or _ncp.ADMM_MAX_ITERATIONS,
            None,
            True,
            desaxce=False,
        )
        lam, ok, reason, done, method = res.forces, res.converged, res.reason, res.iterations, "relaxed_exact"
    return finish(
        problem,
        lam,
        iterations=done,
        converged=ok,
        method=method,
        reason=reason,
        start=start,
        regularization=float(R.max()),
    )


class RelaxationGap(NamedTuple):
    """How far one relaxed solve is from the NCP's (§5.5.2's physical inconsistency), at one R.

    Attributes:
        regularization: R.
        motion_gap: ‖q̈_R − q̈_NCP‖∞ (‖v⁺_R − v⁺_NCP‖∞ at the velocity level).
        force_gap: ‖J_cᵀ(λ_R − λ_NCP)‖∞, the generalised contact forces (the per-contact forces of redundant
            contacts are not unique; these are) [N, N·m].
        slip: the largest tangential contact rate ‖σ_T‖ of the relaxed solution [m/s² or m/s] — at a contact
            the NCP holds sticking, this is the spurious "sliding at rest".
        reference_slip: the same of the NCP solution (0 where it sticks).
        sinking: the largest normal rate into the ground, max(−σ_n, 0), of the relaxed solution.
        lift: the largest normal rate away from the ground, max(σ_n, 0), at a contact that pushes (λ_n > 0):
            the dilation of a sliding contact.
        complementarity: the relaxed solution's NCP complementarity residual.
    """

    regularization: float
    motion_gap: float
    force_gap: float
    slip: float
    reference_slip: float
    sinking: float
    lift: float
    complementarity: float


def _rates(solution: ContactSolution, problem: ContactProblem) -> tuple[float, float, float]:
    sigma = problem.G @ solution.forces + problem.g
    slip = sinking = lift = 0.0
    for r in problem.resolved:
        if r.contact.kind != "point":
            continue
        s, lam = sigma[r.rows], solution.forces[r.rows]
        slip = max(slip, float(np.hypot(s[0], s[1])))
        sinking = max(sinking, -float(s[2]))
        if lam[2] > 0.0:
            lift = max(lift, float(s[2]))
    return slip, sinking, lift


def relaxation_gap(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    regularizations: Sequence[float],
    *,
    cone: str = "pyramid",
    dt: float | None = None,
    mu: float | None = None,
    facets: int = 4,
    reference: str = "admm",
    tolerance: float = 1e-10,
) -> tuple[RelaxationGap, ...]:
    """§5.5.2's physical inconsistency, measured: one :class:`RelaxationGap` per R of ``regularizations``,
    each relaxed solve compared with the NCP solve of ``reference`` (a solver of
    :func:`robokit.contact.unilateral`, not ``"relaxed_qp"``).

    Raises:
        InvalidArgument: an empty list of R, a bad reference, and as :func:`relaxed`.
    """
    values = [_validate.scalar(R, "regularizations[i]", nonnegative=True) for R in regularizations]
    if not values:
        raise InvalidArgument("regularizations: expected at least one R")
    name = _validate.choice(reference, ("admm", "pgs", "pinocchio_admm", "pinocchio_pgs"), "reference")
    problem = assemble(robot, q, v, tau, contacts, dt=dt, mu=mu)
    exact = solve_problem(
        problem, name, tolerance=tolerance, max_iterations=None, warm_start=None, start=time.perf_counter()
    )
    ref_motion = exact.acceleration if exact.acceleration is not None else exact.velocity
    ref_slip = _rates(exact, problem)[0]
    out = []
    for R in values:
        sol = relaxed(
            robot,
            q,
            v,
            tau,
            contacts,
            regularization=R,
            cone=cone,
            dt=dt,
            mu=mu,
            facets=facets,
            tolerance=tolerance,
        )
        motion = sol.acceleration if sol.acceleration is not None else sol.velocity
        assert motion is not None and ref_motion is not None
        slip, sinking, lift = _rates(sol, problem)
        out.append(
            RelaxationGap(
                R,
                float(np.abs(motion - ref_motion).max()),
                float(np.abs(problem.J.T @ (sol.forces - exact.forces)).max()),
                slip,
                ref_slip,
                sinking,
                lift,
                sol.residuals.complementarity,
            )
        )
    return tuple(out)
