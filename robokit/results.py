"""Result types that the fast layer and the textbook layer share: each defined once, here, below both.

A concept has one result type whichever layer computes it, so that a test or a benchmark can take either
(``robokit.ik.strict`` and ``robokit.textbook.ik.solve_strict`` both return a :class:`HierarchyResult`).

- :class:`IKResult`         the outcome of an inverse-kinematics solve (§4.1): ``robokit.ik.solve`` returns it,
  ``robokit.textbook.ik.solve`` a subclass that adds the error history.
- :class:`HierarchyResult`  the joint velocity chosen by a combination of tasks (§4.3) and how each level is met.
- :class:`ContactSolution`  q̈ (or v⁺) and the contact forces λ of one contact solve (§5.3–5.5), with the
  :class:`ContactResiduals` that certify it: every model of ``robokit.contact`` and of
  ``robokit.textbook.contact`` returns it.
- :class:`FreeMotion`       q̈_f and the free contact acceleration a_{c,f} (§5.4.2).
- :class:`PlanResult`       the outcome of a motion planner (§6.3–6.4): every planner of ``robokit.planning`` and
  of ``robokit.textbook.planning`` returns it.
- :class:`OCPResult`        the outcome of an optimal control solver (§8): every solver of ``robokit.control`` and
  the textbook iLQR of ``robokit.textbook.control`` return it.
- :class:`Sampled`          what a motion sampled every ``dt`` offers (``len``, ``duration``): the base of
  ``robokit.dynamics.Trajectory`` and ``robokit.ik.TrackingResult``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from robokit._conventions import Contact

__all__ = [
    "ContactResiduals",
    "ContactSolution",
    "FreeMotion",
    "HierarchyResult",
    "IKResult",
    "OCPResult",
    "PlanResult",
    "Sampled",
]


@dataclass(frozen=True)
class IKResult:
    """Outcome of an inverse-kinematics solve (§4.1).

    Attributes:
        success: the tolerances hold at ``q`` (and, for ``robokit.ik.solve``, ``q`` is within the joint
            limits; §4.1 and its textbook solve have no limits).
        q: the configuration found (the best over all starts when not successful), shape ``(nq,)``.
        position_error: ‖p_f(q) − p*‖ [m] over the weighted axes (NaN for an orientation target).
        rotation_error: ‖log₃(R*ᵀ R_f(q))‖ [rad], the angle of the residual rotation, over the weighted axes
            (NaN for a position target).
        iterations: trial steps taken over all starts.
        restarts: random restarts taken (0 for the textbook solve: §4.1 has one start).
        reason: why the solver stopped (``"converged"`` or the solver's other reasons).
        time_s: wall-clock time of the call [s].
        kind: ``"pose"``, ``"position"`` or ``"orientation"``.
        backend: what ran: ``"compiled"`` or ``"python"`` (``robokit.ik.solve``), ``"textbook"``.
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


@dataclass(frozen=True)
class HierarchyResult:
    """Joint velocity chosen by a combination of tasks (§4.3), and how well each level is met.

    Attributes:
        qdot: q̇ ``(nv,)`` [rad/s or m/s] (the solution x of the stacked problems).
        residuals: ‖Aₖq̇ − bₖ‖ per level ``(K,)`` (per task for the weighted sum).
        ranks: strict and HQP: the rank each level adds to the ones above (in the HQP the bounds held as
            equalities take freedom too, uncounted); weighted: the rank of each Aᵢ.
        condition: weighted: cond(H) of the normal equations H = Σ αᵢAᵢᵀAᵢ + εI (what §4.3.1's α₁ ≫ α₂ makes
            large); strict / HQP: the largest σ_max/σ_min over the projected levels AₖZₖ₋₁ (singular values
            kept).
        statuses: per level: "solved", "empty" (no rows), "no_freedom" (null space used up above), a
            ProxSuite status ("max_iter_reached", "primal_infeasible", ...), or "not_run" after a failure.
        success: every level solved (a level in conflict with the ones above is still "solved": it got the
            best it could; read its residual).
        reason: why not, or "".
        method: "weighted", "strict" or "hqp".
    """

    qdot: np.ndarray
    residuals: np.ndarray
    ranks: tuple[int, ...]
    condition: float
    statuses: tuple[str, ...]
    success: bool
    reason: str
    method: str


class FreeMotion(NamedTuple):
    """The motion with no contact force (§5.4.1–5.4.2), as ``free_acceleration`` of both layers returns it."""

    acceleration: np.ndarray  #: q̈_f = M⁻¹(τ − C(q, q̇)q̇ − G(q)) ``(nv,)``
    contact: np.ndarray  #: a_{c,f} = J_c q̈_f + γ_c ``(m,)``


class ContactResiduals(NamedTuple):
    """What certifies a contact solve; each is ≥ 0, and 0.0 where the model does not constrain it.

    Attributes:
        dynamics: ‖M q̈ + C(q, q̇) + G(q) − τ − J_cᵀλ‖∞ [N·m] (§5.2), or at the velocity level
            ‖M(v⁺ − q̇) − dt(τ − C − G) − dt J_cᵀλ‖∞ [N·m·s].
        constraint: bilateral rows: ‖J_c q̈ + γ_c + Baumgarte‖∞ (‖J_c v⁺ − target‖∞ at the velocity level);
            unilateral rows: the worst negative normal rate max(−σ_n, 0) [m/s² or m/s].
        complementarity: max over contacts of |λ_cᵀ(σ_c + μ‖σ_T‖ e_n)| (Signorini's λ_n σ_n = 0 with De Saxcé's
            correction, which also vanishes when a sliding contact's friction lies on the cone's boundary
            opposing the slip) [N·m/s² or N·m/s]; the gap to the NCP that §5.5.2's relaxation leaves.
        cone: max over contacts of max(‖λ_T‖ − μ λ_n, −λ_n, 0) [N]: how far λ is outside Coulomb's cone.
        dissipation: max over sliding contacts (‖σ_T‖ > 0) of ‖λ_T + μ λ_n σ_T/‖σ_T‖‖ [N]: how far friction is
            from maximal dissipation (opposing the slip with all the cone allows).
    """

    dynamics: float = 0.0
    constraint: float = 0.0
    complementarity: float = 0.0
    cone: float = 0.0
    dissipation: float = 0.0


@dataclass(frozen=True)
class ContactSolution:
    """One solve of a contact model (§5.3–5.5): the motion, the forces and what certifies them.

    Attributes:
        acceleration: q̈ ``(nv,)`` of an acceleration-level solve; None at the velocity (impulse) level.
        velocity: v⁺ ``(nv,)`` after a velocity-level (impulse) solve of step ``dt``; None at the acceleration
            level.
        forces: λ ``(m,)``: per contact, in its frame ([λ_t1, λ_t2, λ_n] [N] for a point, [f; τ] for a frame,
            :class:`robokit._conventions.Contact`), stacked in the order of ``contacts``. At the velocity level
            these are the mean forces over the step, impulse / dt.
        contacts: the contacts solved, in order (each with the μ it used).
        residuals: the :class:`ContactResiduals` of this solution.
        iterations: iterations of an iterative solver (1 for a direct factorisation).
        converged: the solver reached its tolerance (a direct solve: its residuals are at rounding level).
        method: what ran (``"kkt"``, ``"schur"``, ``"pinocchio"``, ``"primal_qp"``, ``"dual_qp"``, ``"pgs"``,
            ``"admm"``, ``"pinocchio_pgs"``, ``"pinocchio_admm"``, ``"relaxed_qp"``, ``"soft"``, ...).
        reason: ``"converged"``, or why not (``"max_iterations"``, a ProxSuite status, ...).
        regularization: the proximal / damping weight the solve added to G_c (0 for an exact solve); > 0 when
            J_c is rank-deficient (redundant contacts) and the solve took the proximal route.
        redundant: J_c was found rank-deficient (the forces are then the minimum-norm / proximal ones).
        time_s: wall-clock time of the solve [s].
    """

    acceleration: np.ndarray | None
    velocity: np.ndarray | None
    forces: np.ndarray
    contacts: tuple[Contact, ...]
    residuals: ContactResiduals
    iterations: int
    converged: bool
    method: str
    reason: str = "converged"
    regularization: float = 0.0
    redundant: bool = False
    time_s: float = 0.0

    def force(self, i: int) -> np.ndarray:
        """λ of contact ``i`` (3 or 6 entries, in its frame)."""
        start = sum(c.size for c in self.contacts[:i])
        return self.forces[start : start + self.contacts[i].size]


class Sampled:
    """A motion sampled at the times ``t`` ``(T,)`` [s]: its number of samples and its duration."""

    t: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """t[-1] − t[0] [s]."""
        return float(self.t[-1] - self.t[0])


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Outcome of a motion planner (§6.3–6.4): a path in C_free from q_start to q_goal, or why there is none.

    Attributes:
        success: a path was found; then every straight segment (geodesic of the manifold, ``pin.interpolate``)
            between consecutive rows of ``path`` is collision-free as the planner's edge check states.
        path: (k, nq) read-only waypoints, first row q_start and last row q_goal; (0, nq) on failure.
        length: Σ of the distances between consecutive rows (the planner's metric on the manifold); ``inf``
            on failure.
        reason: ``"solved"``, or why not (``"time limit"``, ``"iteration limit"``, ``"no path in the roadmap"``,
            ``"no path exists"`` for a complete planner).
        iterations: iterations of the planner's main loop.
        nodes: configurations in the roadmap or tree(s) when it stopped.
        collision_checks: configurations and edge pieces checked (the edge check's count of distance or
            collision queries).
        time_s: wall-clock time of the call [s].
        planner: the planner's name.
        history: planner-specific series (RRT*: ``(time_s, best length)`` pairs), empty when none.
    """

    success: bool
    path: np.ndarray
    length: float
    reason: str
    iterations: int
    nodes: int
    collision_checks: int
    time_s: float
    planner: str
    history: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True, eq=False)
class OCPResult:
    """Outcome of an optimal control solver (§8): a trajectory (x_0..T, u_0..T−1), its cost and how the solver
    got there.

    Attributes:
        xs: (T + 1, nx) read-only states; x_0 = x̂_0 once the solver reached feasibility.
        us: (T, nu) read-only controls.
        cost: Σ_t Δt ℓ_t(x_t, u_t) + ℓ_T(x_T) at (xs, us).
        iterations: iterations done (backward pass + line search).
        converged: the stopping test held (expected decrease below ``tolerance`` on a feasible trajectory).
        reason: ``"converged"``, or why not (``"max_iterations"``, ``"time_limit"``, ``"regularization above …"``,
            ``"the rollout of the initial controls diverges …"``, …).
        gains: (T, nu, ndx) read-only feedback gains K_t of the last backward pass: u = u_t + K_t (x ⊖ x_t) is the
            locally optimal policy around the trajectory (MPC and tracking use it).
        feasibility: max_t ‖gap_t‖∞ of the dynamics defects f_t(x_t, u_t) ⊖ x_{t+1} (and x̂_0 ⊖ x_0); 0 for
            single-shooting solvers.
        history: per-iteration series (a read-only mapping of read-only arrays) of length ``iterations + 1``
            (index 0: the initial guess): ``cost``, ``step`` (the accepted α, 0 when none), ``regularization`` (μ),
            ``feasibility``, ``stop`` (the expected decrease).
        time_s: wall-clock time of the solve [s].
        solver: the solver's name.
    """

    xs: np.ndarray
    us: np.ndarray
    cost: float
    iterations: int
    converged: bool
    reason: str
    gains: np.ndarray
    feasibility: float
    history: Mapping[str, Any]
    time_s: float
    solver: str

    def __post_init__(self) -> None:
        """Freeze what the solvers hand over: xs, us and gains read-only, each history series a read-only
        float array in a read-only mapping."""
        for a in (self.xs, self.us, self.gains):
            a.flags.writeable = False
        series = {}
        for key, values in dict(self.history).items():
            arr = np.array(values, dtype=float)
            arr.flags.writeable = False
            series[key] = arr
        object.__setattr__(self, "history", MappingProxyType(series))

    @property
    def success(self) -> bool:
        """``converged`` (the name the other results use)."""
        return self.converged
