"""The time-stepping simulator of §7's introduction: (1) detect → (2) resolve → (3) integrate, every ``dt``.

1. **Detect** (:func:`robokit.contact.detect`): the robot's collision pairs (robot–obstacle and body–body)
   through Coal's broad and narrow phases, each colliding pair (or pair closer than ``margin``) as contact
   points with their normal n and signed gap φ = −penetration.
2. **Resolve** with the chosen contact model of §5.3–5.5 (one call per step):

   - ``"ncp"`` (default): the rigid unilateral contact with Coulomb friction of §5.5.1 at the velocity
     (impulse) level [Moreau 1988]: with v_f = q̇ + dt q̈_f, J_c, G_c = J_c M⁻¹ J_cᵀ and the mean forces
     λ = p/dt, σ = dt G_c λ + J_c v_f + s is the contact velocity (plus the shift s below) and λ solves the
     NCP λ ∈ K_μ, σ + μ‖σ_T‖e_n ∈ K_μ*, λ ⊥ σ + μ‖σ_T‖e_n; then v⁺ = v_f + dt M⁻¹ J_cᵀ λ. Solvers:
     ``"pinocchio_pgs"`` (default), ``"pinocchio_admm"`` (Pinocchio 4's constraint solvers on the same G, g)
     and robokit's own ``"pgs"`` / ``"admm"`` (:mod:`robokit.contact.ncp`), warm-started with the previous
     step's λ matched by position (below).
   - ``"relaxed"``: §5.5.2's convex relaxation with regularisation R (:func:`robokit.contact.relaxed`).
   - ``"soft"``: §5.3's spring–damper λ_n = max(−k φ − b φ̇, 0) (:func:`robokit.contact.soft`), an
     acceleration, then semi-implicit Euler v⁺ = q̇ + dt q̈.
   - ``"bilateral"``: §5.4, each contact held as a bilateral constraint from the step it closes on, anchored
     where it closed, for the rest of the run (:func:`robokit.contact.bilateral` at the velocity level: an
     inelastic closing, then it never opens — "while all contacts are closed").

3. **Integrate** on the manifold: q⁺ = q ⊕ dt v⁺ (``pin.integrate``), semi-implicit (symplectic) Euler.

Penetration and gaps (``ncp``): the shift s of the normal rows makes the normal target
σ_n ≥ −φ/dt for a contact still apart (φ > 0: it may close its gap within the step, never overshoot it) and
σ_n ≥ β (−φ)/dt for a penetrating one (φ < 0: Baumgarte-like stabilisation, β = ``stabilization``, the
penetration decays by a factor (1 − β) per step). So resting contacts settle with penetrations that vanish
geometrically (well below 1 mm), and a body falling at speed u touches without penetrating as long as
u·dt ≤ ``margin``.

Warm start (``ncp``): each point starts from the λ of the nearest point of the previous step with contacts
that belongs to the same collision pair, lies within :data:`WARM_RADIUS` = 2 mm of it and has a normal within
:data:`WARM_ANGLE` = 0.1 rad of its own; a point without one starts from 0. Not by name: Coal's contact
patch of two touching boxes starts its polygon at another corner from one step to the next (the same 4–8
points in another order), so point ``#k`` of a step is not point ``#k`` of the previous one. 2 mm is far
below a patch's corner spacing (the 0.1 m boxes' corners are ≥ 1 cm apart even for a sliver of overlap) and
far above how far a resting or slowly sliding point moves in a step (mm/s·dt); the normal's test keeps the
guess of a point whose patch turned (an impact, or Coal's ill-conditioned normal of faces touching at 1e-12 m)
from being handed to a contact in another direction. Measured at the 8-box rest (dt = 2 ms, 34–39 points,
Pinocchio's PGS): 1 sweep per step instead of 80–150 by name. The warm start only changes where the solver
starts: a converged solve meets the same tolerance either way. The compiled step applies the same rule.

A step whose solver fails (not converged, or non-finite forces) or whose state becomes non-finite or faster
than ``max_speed`` ends :meth:`Simulator.run` with ``success=False`` and the reason; the result keeps the states
up to the last good one (never NaN).

Speed: the step works on arrays (no :class:`~robokit.contact.Contact` objects in the ``ncp`` loop; they are
built for the other models, whose functions take them): ids and Jacobian column masks are computed at
construction, Pinocchio's data are reused, and inputs are validated only at the public boundary. Where it is
built, ``model="ncp"`` with ``solver="pinocchio_pgs"`` or ``"pgs"`` runs a compiled step instead
(``backend``, :mod:`robokit.simulation._compiled`): the same step in C++, a whole run in one call when τ is
constant, tested against this loop on outcomes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin
from threadpoolctl import threadpool_limits

from robokit import _validate
from robokit._conventions import Contact, contact_rotations
from robokit.contact.detection import RawContacts, _contacts, _detect_raw
from robokit.contact.kinematics import point_jacobian, support_masks
from robokit.errors import InvalidArgument
from robokit.results import Sampled

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "MODELS",
    "SOLVERS",
    "ContactPoints",
    "SimulationResult",
    "Simulator",
    "SimulatorOptions",
    "StepResult",
]

#: The contact models of :class:`Simulator` (§5.5.1, §5.5.2, §5.3, §5.4).
MODELS = ("ncp", "relaxed", "soft", "bilateral")
#: The solvers of each model (the first is the default).
SOLVERS: dict[str, tuple[str, ...]] = {
    "ncp": ("pinocchio_pgs", "pinocchio_admm", "pgs", "admm"),
    "relaxed": ("exact", "pyramid"),
    "soft": ("soft",),
    "bilateral": ("schur", "kkt", "pinocchio", "primal_qp", "dual_qp"),
}
#: What a failure does: end the run (``"stop"``) or go on with the solver's last iterate (``"continue"``).
ON_FAILURE = ("stop", "continue")
#: Who runs the steps: ``"auto"`` (the compiled step where it is built and covers the model and solver, else the
#: Python loop), ``"compiled"`` (an error where it cannot), ``"python"``.
BACKENDS = ("auto", "compiled", "python")

#: The warm start's rule (module docstring): a point takes the λ of the nearest previous point of its collision
#: pair within WARM_RADIUS [m] whose normal is within WARM_ANGLE [rad] of its own (the compiled step's
#: kWarmRadius, kWarmCos).
WARM_RADIUS = 2e-3
WARM_ANGLE = 0.1

#: u(t, q, q̇) -> τ ``(nv,)`` (as :data:`robokit.dynamics.integration.Controller`).
Controller = Callable[[float, np.ndarray, np.ndarray], Any]


@dataclass(frozen=True)
class SimulatorOptions:
    """The options of a :class:`Simulator`, checked in ``__post_init__`` (see :class:`Simulator`)."""

    dt: float
    model: str = "ncp"
    solver: str | None = None
    mu: float | None = None
    stiffness: float = 2e4
    damping: float = 100.0
    tangential_damping: float = 100.0
    regularization: float = 1e-6
    margin: float = 0.01
    tolerance: float = 1e-8
    max_iterations: int = 500
    stabilization: float = 0.2
    patches: bool = True
    max_speed: float = 1e3
    on_failure: str = "continue"
    backend: str = "auto"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "dt", _validate.scalar(self.dt, "dt [s]", positive=True))
        set_(self, "model", _validate.choice(self.model, MODELS, "model"))
        solvers = SOLVERS[self.model]
        set_(
            self,
            "solver",
            solvers[0] if self.solver is None else _validate.choice(self.solver, solvers, "solver"),
        )
        if self.mu is not None:
            set_(self, "mu", _validate.scalar(self.mu, "mu", nonnegative=True))
        set_(self, "stiffness", _validate.scalar(self.stiffness, "stiffness [N/m]", positive=True))
        set_(self, "damping", _validate.scalar(self.damping, "damping [N·s/m]", nonnegative=True))
        set_(
            self,
            "tangential_damping",
            _validate.scalar(self.tangential_damping, "tangential_damping [N·s/m]", nonnegative=True),
        )
        set_(self, "regularization", _validate.scalar(self.regularization, "regularization", positive=True))
        set_(self, "margin", _validate.scalar(self.margin, "margin [m]", nonnegative=True))
        set_(self, "tolerance", _validate.scalar(self.tolerance, "tolerance", positive=True))
        set_(self, "max_iterations", _validate.integer(self.max_iterations, "max_iterations", minimum=1))
        beta = _validate.scalar(self.stabilization, "stabilization", nonnegative=True)
        if beta > 1.0:
            raise InvalidArgument(f"stabilization: expected β in [0, 1], received {beta}")
        set_(self, "stabilization", beta)
        set_(self, "patches", _validate.flag(self.patches, "patches"))
        set_(self, "max_speed", _validate.scalar(self.max_speed, "max_speed", positive=True))
        set_(self, "on_failure", _validate.choice(self.on_failure, ON_FAILURE, "on_failure"))
        set_(self, "backend", _validate.choice(self.backend, BACKENDS, "backend"))


class ContactPoints(NamedTuple):
    """The contacts of one step as arrays (K contact points), with the forces the model found.

    Attributes:
        names: K names ``"geomA|geomB#k"``; frame / other: (K,) frame indices of the body and of the other side
            (−1: the world); point: (K, 3) world positions [m]; normal: (K, 3) world normals into the body;
        penetration: (K,) [m] (> 0 overlapping, < 0 a gap within the margin); mu: (K,) μ used;
        forces: (K, 3) λ = [λ_t1, λ_t2, λ_n] [N] in each contact's axes R_c = contact_rotation(normal)
            (mean forces over the step at the velocity level).
    """

    names: tuple[str, ...]
    frame: np.ndarray
    other: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    penetration: np.ndarray
    mu: np.ndarray
    forces: np.ndarray

    def world_forces(self) -> np.ndarray:
        """(K, 3) the forces in world coordinates, R_c λ [N] (the arrows a viewer draws at ``point``)."""
        if not self.names:
            return np.zeros((0, 3))
        return np.einsum("kij,kj->ki", contact_rotations(self.normal), self.forces)


class StepResult(NamedTuple):
    """One step of :meth:`Simulator.step`: the new state and what the step found.

    ``ok`` is False when the step failed (``reason`` says why); the simulator's state then stays at the state
    before the step (``on_failure="stop"``) — or, for a non-converged solve with ``on_failure="continue"``,
    moves on with the solver's last iterate (``ok`` True, ``converged`` False).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    contacts: ContactPoints
    iterations: int
    converged: bool
    complementarity: float
    penetration: float
    time_s: float
    ok: bool
    reason: str


@dataclass(frozen=True)
class SimulationResult(Sampled):
    """A simulated motion with contacts, sampled every ``dt``: ``t[k] = k·dt``, state (``q[k]``, ``v[k]``),
    torque ``tau[k]`` applied on [t[k], t[k+1]) (the last row: the controller's output at the final state).

    Per-step entries (index k: the step from sample k to k + 1, T − 1 of them): ``contacts[k]``
    (:class:`ContactPoints`, with the forces), ``forces[k]`` (3K,) the stacked λ of that step [N],
    ``iterations[k]``, ``converged[k]``, ``complementarity[k]`` max over contacts of |λᵀ(σ + μ‖σ_T‖e_n)|
    [N·m/s] (0 for the soft model, which has no complementarity), ``penetration[k]`` the largest penetration
    detected at the start of the step [m] (0 without contact), ``time_s[k]`` the wall-clock time of the step.

    ``success`` is False when the run stopped early (``reason`` says why); the arrays then end at the last good
    state. Arrays are read-only.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    forces: tuple[np.ndarray, ...]
    contacts: tuple[ContactPoints, ...]
    iterations: np.ndarray
    converged: np.ndarray
    complementarity: np.ndarray
    penetration: np.ndarray
    time_s: np.ndarray
    dt: float
    model: str
    solver: str
    success: bool
    reason: str
    backend: str = "python"  #: who ran the steps: ``"python"`` or ``"compiled"``

    @property
    def steps_per_s(self) -> float:
        """Steps per second of wall-clock time (the steps' own time, without the controller)."""
        total = float(self.time_s.sum())
        return len(self.time_s) / total if total > 0.0 else math.inf


def _no_contacts() -> ContactPoints:
    z = np.zeros(0)
    return ContactPoints(
        (),
        np.zeros(0, dtype=np.intp),
        np.zeros(0, dtype=np.intp),
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        z,
        z,
        np.zeros((0, 3)),
    )


class _Kernel:
    """The arrays of one robot that the ``ncp`` step needs, prepared once: the Jacobian column masks of the
    joints (the degrees of freedom that move each joint), a pool of Pinocchio constraint models (their
    friction cones carry μ for Pinocchio's solvers), the solver settings."""

    def __init__(self, robot: Robot, options: SimulatorOptions) -> None:
        model = robot.model
        self.model, self.data = model, robot.data
        self.mask = support_masks(model)
        self.options = options
        self.pool: list[Any] = []
        self.pool_data: list[Any] = []
        self.pool_mu: list[float] = []
        kind = options.solver
        if kind == "pinocchio_admm":
            settings: Any = pin.ADMMSolverSettings()
        else:
            settings = pin.PGSSolverSettings()
        tol = options.tolerance
        settings.absolute_feasibility_tol = settings.relative_feasibility_tol = tol
        # the solvers see impulses p = dt λ (see _ncp_solve): λᵀσ = tol is pᵀσ = dt·tol
        settings.absolute_complementarity_tol = settings.relative_complementarity_tol = tol * options.dt
        settings.max_iterations = options.max_iterations
        self.settings = settings
        self.solvers: dict[int, Any] = {}
        self.last_lists: tuple[np.ndarray, Any, Any] | None = None

    def constraint_lists(self, mus: np.ndarray) -> tuple[Any, Any]:
        """The first K constraint models of the pool, their cones set to μ (K = len(mus)); the lists of the
        previous step when K and μ are the same."""
        last = self.last_lists
        if last is not None and len(last[0]) == len(mus) and np.array_equal(last[0], mus):
            return last[1], last[2]
        K = len(mus)
        while len(self.pool) < K:
            cm = pin.PointContactConstraintModel(self.model, 0, pin.SE3.Identity(), 1, pin.SE3.Identity())
            cm.setFriction(0.0)
            wrapped = pin.ConstraintModel(cm)
            self.pool.append(wrapped)
            self.pool_data.append(wrapped.createData())
            self.pool_mu.append(-1.0)
        cms, cds = pin.StdVec_ConstraintModel(), pin.StdVec_ConstraintData()
        for k in range(K):
            mu = float(mus[k])
            if self.pool_mu[k] != mu:
                self.pool[k].extract().setFriction(mu)
                self.pool_mu[k] = mu
            cms.append(self.pool[k])
            cds.append(self.pool_data[k])
        self.last_lists = (mus.copy(), cms, cds)
        return cms, cds

    def solver(self, m: int) -> Any:
        s = self.solvers.get(m)
        if s is None:
            s = (
                pin.ADMMConstraintSolver
                if self.options.solver == "pinocchio_admm"
                else pin.PGSConstraintSolver
            )(m)
            self.solvers[m] = s
        return s


class Simulator:
    """Time stepping with contacts (§7 intro): detect → resolve → integrate, every ``dt``.

    Args:
        robot: the robot with its collision pairs and obstacles (:mod:`robokit.collision`); μ from
            :func:`robokit.contact.set_friction` (or ``mu``).
        model: ``"ncp"`` (default, §5.5.1), ``"relaxed"`` (§5.5.2), ``"soft"`` (§5.3), ``"bilateral"`` (§5.4).
        solver: the model's solver (:data:`SOLVERS`; None: its first). ``ncp``: ``"pinocchio_pgs"``,
            ``"pinocchio_admm"``, ``"pgs"``, ``"admm"``; ``relaxed``: the cone, ``"exact"`` or ``"pyramid"``;
            ``bilateral``: the method of :func:`robokit.contact.bilateral`.
        dt: the time step [s] > 0 (keyword-only).
        mu: Coulomb's μ ≥ 0 for every contact, overriding the registry; None: the registry's (0 where it has
            none: frictionless).
        stiffness, damping, tangential_damping: the soft model's k [N/m], b [N·s/m] and tangential damping.
        regularization: the relaxed model's R > 0.
        margin: detection margin ε ≥ 0 [m]: pairs closer than ε become contacts (with their gap).
        tolerance, max_iterations: the iterative solvers' stopping rule.
        stabilization: β ∈ [0, 1]: the fraction of a penetration pushed out per step (``ncp``).
        patches: contact patches (a box on a plane: its 4 corners) or one point per pair.
        max_speed: bound on |v⁺ᵢ|; beyond it the state has diverged.
        on_failure: what a solve that stops before the tolerance does: ``"continue"`` (default) goes on with the
            solver's last iterate (cone-feasible, counted in ``converged`` and in the run's ``reason``, as fixed-
            iteration simulators do); ``"stop"`` ends the run there with ``success=False``. A non-finite or
            diverging state (|v| > ``max_speed``) and a solver error always end the run with ``success=False``.
        backend: ``"auto"`` (default): the compiled step (:mod:`robokit.simulation._compiled`) where it is built
            and covers the model and solver (``ncp`` with ``pinocchio_pgs`` or ``pgs``), else the Python loop;
            ``"compiled"``: that step or an error; ``"python"``: the Python loop. :attr:`backend` says which runs.

    Raises:
        InvalidArgument: dt ≤ 0, an unknown model or solver, μ < 0, a bad option.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        model: str = "ncp",
        solver: str | None = None,
        mu: float | None = None,
        stiffness: float = 2e4,
        damping: float = 100.0,
        tangential_damping: float = 100.0,
        regularization: float = 1e-6,
        margin: float = 0.01,
        tolerance: float = 1e-8,
        max_iterations: int = 500,
        stabilization: float = 0.2,
        patches: bool = True,
        max_speed: float = 1e3,
        on_failure: str = "continue",
        backend: str = "auto",
    ) -> None:
        from robokit.robot import Robot

        if not isinstance(robot, Robot):
            raise InvalidArgument(f"robot: expected a robokit.Robot, received {type(robot).__name__}")
        self.robot = robot
        self.options = SimulatorOptions(
            dt,
            model,
            solver,
            mu,
            stiffness,
            damping,
            tangential_damping,
            regularization,
            margin,
            tolerance,
            max_iterations,
            stabilization,
            patches,
            max_speed,
            on_failure,
            backend,
        )
        self._compiled: Any = None
        if self.options.backend != "python":
            from robokit.simulation._compiled import compiled_step

            self._compiled = compiled_step(robot, self.options)
        #: Who runs the steps: ``"compiled"`` or ``"python"``.
        self.backend = "python" if self._compiled is None else "compiled"
        self._kernel = _Kernel(robot, self.options)
        self._resolve = {
            "ncp": self._resolve_ncp,
            "relaxed": self._resolve_relaxed,
            "soft": self._resolve_soft,
            "bilateral": self._resolve_bilateral,
        }[self.options.model]
        self._warm: _Warm | None = None
        self._held: list[Contact] | None = None
        self._held_points: list[np.ndarray] = []
        self._zero = np.zeros(robot.nv)
        self.t = 0.0
        self.q = robot.q0.copy()
        self.v = np.zeros(robot.nv)

    # -- state ----------------------------------------------------------------------------------------------
    def reset(self, q: Any, v: Any = None) -> None:
        """Set the state (q, q̇) and the time to 0; forget the warm starts and the held contacts."""
        self.q = _validate.configuration(self.robot, q, "q").copy()
        self.v = np.zeros(self.robot.nv) if v is None else _validate.tangent(self.robot, v, "v").copy()
        self.t = 0.0
        self._warm = None
        self._held = None
        if self._compiled is not None:
            self._compiled.reset()

    def contacts(self) -> list[Contact]:
        """The contacts detected at the current q (with this simulator's margin and μ)."""
        raw = _detect_raw(self.robot, self.q, self.options.margin, self.options.patches)
        return _contacts(self.robot, raw, self._mu_override())

    def _mu_override(self) -> float | None:
        return self.options.mu

    # -- one step -------------------------------------------------------------------------------------------
    def step(self, tau: Any = None) -> StepResult:
        """Advance the state by one step ``dt`` with the torque ``tau`` (nv,) held (None: zero)."""
        tau_ = self._zero if tau is None else _validate.tangent(self.robot, tau, "tau")
        return self._step(tau_)

    def _step(self, tau: np.ndarray) -> StepResult:
        if self._compiled is not None:
            step = self._compiled.step(self.t, self.q, self.v, tau)
            if step.ok:
                self.q, self.v, self.t = step.q, step.v, step.t
            return step
        start = time.perf_counter()
        opts = self.options
        robot, q, v = self.robot, self.q, self.v
        raw = _detect_raw(robot, q, opts.margin, opts.patches)
        try:
            v_next, points, iterations, converged, comp, reason = self._resolve(raw, q, v, tau)
        except (ArithmeticError, np.linalg.LinAlgError, RuntimeError) as exc:
            return self._failed(raw, f"the {opts.model} solve failed at t = {self.t:.6g} s: {exc}", start)
        pen = float(raw.penetration.max()) if len(raw.key) else 0.0
        pen = max(pen, 0.0)
        if not converged and opts.on_failure == "stop":
            return StepResult(
                self.t,
                q,
                v,
                points,
                iterations,
                False,
                comp,
                pen,
                time.perf_counter() - start,
                False,
                f"the {opts.model} solver ({opts.solver}) failed at t = {self.t:.6g} s: "
                f"{reason} after {iterations} iterations (tolerance {opts.tolerance:g})",
            )
        speed = float(np.abs(v_next).max(initial=0.0))
        if not speed <= opts.max_speed:  # NaN fails too
            what = (
                "the state became non-finite"
                if not math.isfinite(speed)
                else (f"|v| reached {speed:.3g} > max_speed = {opts.max_speed:g}")
            )
            return StepResult(
                self.t,
                q,
                v,
                points,
                iterations,
                converged,
                comp,
                pen,
                time.perf_counter() - start,
                False,
                f"diverged at t = {self.t:.6g} s: {what}",
            )
        q_next = pin.integrate(robot.model, q, opts.dt * v_next)
        if robot.has_normalized_joints:
            q_next = pin.normalize(robot.model, q_next)
        if not _validate.all_finite(q_next):
            return StepResult(
                self.t,
                q,
                v,
                points,
                iterations,
                converged,
                comp,
                pen,
                time.perf_counter() - start,
                False,
                f"diverged at t = {self.t:.6g} s: the state became non-finite",
            )
        self.q, self.v = q_next, v_next
        self.t += opts.dt
        return StepResult(
            self.t,
            q_next,
            v_next,
            points,
            iterations,
            converged,
            comp,
            pen,
            time.perf_counter() - start,
            True,
            reason,
        )

    def _failed(self, raw: RawContacts, reason: str, start: float) -> StepResult:
        points = _points(raw, np.zeros((len(raw.key), 3)), self._mus(raw))
        return StepResult(
            self.t, self.q, self.v, points, 0, False, 0.0, 0.0, time.perf_counter() - start, False, reason
        )

    def _mus(self, raw: RawContacts) -> np.ndarray:
        mu = self.options.mu
        if mu is not None:
            return np.full(len(raw.key), mu)
        return np.where(np.isnan(raw.mu), 0.0, raw.mu)

    def _free(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return v + self.options.dt * pin.aba(self.robot.model, self.robot.data, q, v, tau)

    # -- the models -----------------------------------------------------------------------------------------
    def _resolve_ncp(
        self, raw: RawContacts, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, ContactPoints, int, bool, float, str]:
        opts, kern = self.options, self._kernel
        model, data = kern.model, kern.data
        K = len(raw.key)
        v_free = self._free(q, v, tau)
        if K == 0:
            return v_free, _no_contacts(), 0, True, 0.0, "no contact"
        dt = opts.dt
        mus = self._mus(raw)
        pin.computeJointJacobians(model, data, q)
        J = point_jacobian(data.J, kern.mask, raw.point, raw.normal, raw.joint, raw.other_joint)
        Minv = pin.computeMinverse(model, data, q)
        MJt = Minv @ J.T
        G = dt * (J @ MJt)
        g = J @ v_free
        gap = -raw.penetration
        g[2::3] += np.where(gap > 0.0, gap, opts.stabilization * gap) / dt
        lam0 = _warm_start(self._warm, raw)
        lam, iterations, converged, reason = self._ncp_solve(G, g, mus, lam0)
        v_next = v_free + dt * (MJt @ lam)
        sigma = G @ lam + g
        L, S = lam.reshape(K, 3), sigma.reshape(K, 3)
        slip = np.sqrt(S[:, 0] ** 2 + S[:, 1] ** 2)
        comp = float(np.abs(L[:, 0] * S[:, 0] + L[:, 1] * S[:, 1] + L[:, 2] * (S[:, 2] + mus * slip)).max())
        self._warm = _Warm(raw.pair.copy(), raw.point.copy(), raw.normal.copy(), L.copy())
        return v_next, _points(raw, L, mus), iterations, converged, comp, reason

    def _ncp_solve(
        self, G: np.ndarray, g: np.ndarray, mus: np.ndarray, lam0: np.ndarray
    ) -> tuple[np.ndarray, int, bool, str]:
        opts, kern = self.options, self._kernel
        if opts.solver in ("pgs", "admm"):
            from robokit.contact import ncp as _ncp

            K = len(mus)
            structure = _ncp.NCPBlocks(tuple(range(0, 3 * K, 3)), (3,) * K, tuple(float(m) for m in mus))
            if opts.solver == "pgs":
                res = _ncp._pgs(G, g, structure, lam0, opts.tolerance, opts.max_iterations, 1.0, "cone")
            else:
                res = _ncp._admm(G, g, structure, lam0, opts.tolerance, opts.max_iterations, None, True)
            return res.forces, int(res.iterations), bool(res.converged), res.reason
        cms, cds = kern.constraint_lists(mus)
        result: Any = pin.ADMMSolverResult() if opts.solver == "pinocchio_admm" else pin.PGSSolverResult()
        # Pinocchio's solvers see the impulses p = dt λ and G_c in its own units (as robokit.contact.unilateral
        # hands them): dt G_c, a thousand times smaller at dt = 1 ms, is far from where their penalties start
        dt = opts.dt
        result.setConstraintImpulseGuess(lam0 * dt)
        kern.solver(g.size).solve(pin.DelassusOperatorDense(G / dt), g, cms, cds, kern.settings, result)
        lam = np.array(result.retrieveConstraintImpulses(), dtype=float) / dt
        if not _validate.all_finite(lam):
            return np.zeros_like(lam), int(result.iterations), False, "diverged (non-finite forces)"
        ok = bool(result.converged)
        return lam, int(result.iterations), ok, "converged" if ok else "max_iterations"

    def _contact_objects(self, raw: RawContacts) -> list[Contact]:
        mus = self._mus(raw)
        return [c.with_friction(float(mus[k])) for k, c in enumerate(_contacts(self.robot, raw, None))]

    def _resolve_soft(
        self, raw: RawContacts, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, ContactPoints, int, bool, float, str]:
        soft = _model_function("soft")
        opts = self.options
        raw = _touching(raw)  # these models have no gap: only the points that touch or overlap
        K = len(raw.key)
        if K == 0:
            return self._free(q, v, tau), _no_contacts(), 0, True, 0.0, "no contact"
        contacts = self._contact_objects(raw)
        sol = soft(
            self.robot,
            q,
            v,
            tau,
            contacts,
            stiffness=opts.stiffness,
            damping=opts.damping,
            tangential_damping=opts.tangential_damping,
        )
        assert sol.acceleration is not None
        v_next = v + opts.dt * sol.acceleration
        return v_next, _points(raw, sol.forces.reshape(K, 3), self._mus(raw)), 1, True, 0.0, sol.reason

    def _resolve_relaxed(
        self, raw: RawContacts, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, ContactPoints, int, bool, float, str]:
        relaxed = _model_function("relaxed")
        opts = self.options
        raw = _touching(raw)  # these models have no gap: only the points that touch or overlap
        K = len(raw.key)
        if K == 0:
            return self._free(q, v, tau), _no_contacts(), 0, True, 0.0, "no contact"
        contacts = self._contact_objects(raw)
        sol = relaxed(
            self.robot,
            q,
            v,
            tau,
            contacts,
            regularization=opts.regularization,
            cone=opts.solver,
            dt=opts.dt,
            tolerance=opts.tolerance,
            max_iterations=opts.max_iterations,
            stabilization=opts.stabilization,
        )
        assert sol.velocity is not None
        return (
            sol.velocity,
            _points(raw, sol.forces.reshape(K, 3), self._mus(raw)),
            sol.iterations,
            sol.converged,
            sol.residuals.complementarity,
            sol.reason,
        )

    def _resolve_bilateral(
        self, raw: RawContacts, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, ContactPoints, int, bool, float, str]:
        bilateral = _model_function("bilateral")
        opts = self.options
        # a contact is held from the step it closes on, anchored where it closed (bilateral: it never opens)
        if self._held is None:
            self._held, self._held_points = [], []
        known = {c.name for c in self._held}
        fresh, points = self._anchor(raw, known)
        self._held += fresh
        self._held_points += points
        held = self._held
        if not held:
            return self._free(q, v, tau), _no_contacts(), 0, True, 0.0, "no contact"
        sol = bilateral(self.robot, q, v, tau, held, method=opts.solver, dt=opts.dt)
        assert sol.velocity is not None
        K = len(held)
        pts = ContactPoints(
            tuple(c.name for c in held),
            np.array([self.robot.frame_id(c.frame) for c in held], dtype=np.intp),
            np.array([-1 if c.other is None else self.robot.frame_id(c.other) for c in held], dtype=np.intp),
            np.array(self._held_points),
            np.array([c.normal for c in held]),
            np.zeros(K),
            np.zeros(K),
            sol.forces.reshape(K, 3),
        )
        return sol.velocity, pts, sol.iterations, sol.converged, 0.0, sol.reason

    def _anchor(self, raw: RawContacts, known: set[str]) -> tuple[list[Contact], list[np.ndarray]]:
        """The penetrating or touching contacts not held yet (names not in ``known``), with their anchors (world
        placement of C, or its placement in the other body's frame) so that Baumgarte's correction holds them
        there, and their world points."""
        from dataclasses import replace

        model, data = self.robot.model, self.robot.data
        out, points = [], []
        for k, c in enumerate(_contacts(self.robot, raw, None)):
            if raw.penetration[k] < -1e-9 or c.name in known:  # apart, or held already
                continue
            fr = model.frames[self.robot.frame_id(c.frame)]
            oMc = data.oMi[fr.parentJoint] * fr.placement * c.placement
            if c.other is None:
                anchor = oMc
            else:
                fo = model.frames[self.robot.frame_id(c.other)]
                anchor = (data.oMi[fo.parentJoint] * fo.placement).actInv(oMc)
            out.append(replace(c, mu=None, anchor=anchor))
            points.append(oMc.translation.copy())
        return out, points

    # -- a run ----------------------------------------------------------------------------------------------
    def run(
        self, q0: Any, v0: Any, duration: float, controller: Controller | Any | None = None
    ) -> SimulationResult:
        """Simulate from (q0, v0) for ``duration`` [s] (⌈duration/dt⌉ steps); ``controller(t, q, v) -> τ``
        (nv,) is called once per step (τ held over the step), a constant τ, or None (no actuation).

        Returns:
            the :class:`SimulationResult`; ``success=False`` with the reason when a step failed.

        Raises:
            DimensionError, NonFiniteInput, InvalidConfiguration: bad q0, v0 or controller outputs.
            InvalidArgument: a non-positive duration, a controller that is neither callable nor a torque.
        """
        self.reset(q0, v0)
        span = _validate.scalar(duration, "duration [s]", positive=True)
        if self._compiled is not None:  # no BLAS in the compiled step
            return self._run(span, controller)
        with threadpool_limits(limits=1):  # small dense products: BLAS threads only cost (a shared machine)
            return self._run(span, controller)

    def _run(self, span: float, controller: Any) -> SimulationResult:
        robot, opts = self.robot, self.options
        u = _controller(robot, controller)
        n_steps = max(1, math.ceil(span / opts.dt - 1e-9))
        if self._compiled is not None and not callable(controller):  # τ constant: the whole run in one call
            result, self.t = self._compiled.run(self.t, self.q, self.v, u(self.t, self.q, self.v), n_steps)
            self.q, self.v = result.q[-1].copy(), result.v[-1].copy()
            return result
        qs, vs, taus = [self.q], [self.v], []
        forces, points, iters, conv, comps, pens, times = [], [], [], [], [], [], []
        success, reason = True, f"{n_steps} steps of {opts.dt:g} s"
        tangent = _validate.tangent
        for k in range(n_steps):
            tau = tangent(robot, u(self.t, self.q, self.v), f"controller output at t = {self.t:.6g} s")
            step = self._step(tau)
            if not step.ok:
                success, reason = False, step.reason
                break
            taus.append(tau)
            qs.append(step.q)
            vs.append(step.v)
            points.append(step.contacts)
            forces.append(step.contacts.forces.reshape(-1))
            iters.append(step.iterations)
            conv.append(step.converged)
            comps.append(step.complementarity)
            pens.append(step.penetration)
            times.append(step.time_s)
            del k
        taus.append(tangent(robot, u(self.t, self.q, self.v), "controller output at the final state"))
        unconverged = len(conv) - sum(conv)
        if success and unconverged:
            reason += (
                f"; {unconverged} of {len(conv)} solves stopped before the tolerance {opts.tolerance:g} "
                f"(max_iterations = {opts.max_iterations}): their last iterates were used"
            )
        T = len(qs)
        arrays = [
            np.arange(T) * opts.dt,
            np.array(qs),
            np.array(vs),
            np.array(taus[:T]) if len(taus) >= T else np.array(taus + [taus[-1]] * (T - len(taus))),
            np.array(iters, dtype=int),
            np.array(conv, dtype=bool),
            np.array(comps, dtype=float),
            np.array(pens, dtype=float),
            np.array(times, dtype=float),
        ]
        for arr in arrays:
            arr.flags.writeable = False
        t_arr, q_arr, v_arr, tau_arr, it_arr, cv_arr, comp_arr, pen_arr, time_arr = arrays
        return SimulationResult(
            t_arr,
            q_arr,
            v_arr,
            tau_arr,
            tuple(forces),
            tuple(points),
            it_arr,
            cv_arr,
            comp_arr,
            pen_arr,
            time_arr,
            opts.dt,
            opts.model,
            str(opts.solver),
            success,
            reason,
            self.backend,
        )


class _Warm(NamedTuple):
    """The previous step's contacts that the warm start matches by position: pair (W,), point (W, 3),
    normal (W, 3), λ (W, 3)."""

    pair: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    lam: np.ndarray


_WARM_COS = math.cos(WARM_ANGLE)


def _warm_start(warm: _Warm | None, raw: RawContacts) -> np.ndarray:
    """(3K,) the warm start of the K points of ``raw``: the λ of the nearest previous point of the same pair
    within :data:`WARM_RADIUS` whose normal is within :data:`WARM_ANGLE` of its own, else 0 (the first such
    point on a tie, as the compiled step)."""
    K = len(raw.key)
    lam0 = np.zeros((K, 3))
    if warm is None or len(warm.pair) == 0:
        return lam0.reshape(-1)
    d2 = ((raw.point[:, None, :] - warm.point[None, :, :]) ** 2).sum(axis=2)
    ok = (raw.pair[:, None] == warm.pair[None, :]) & (raw.normal @ warm.normal.T >= _WARM_COS)
    d2 = np.where(ok, d2, np.inf)
    best = d2.argmin(axis=1)
    hit = d2[np.arange(K), best] < WARM_RADIUS**2
    lam0[hit] = warm.lam[best[hit]]
    return lam0.reshape(-1)


def _touching(raw: RawContacts) -> RawContacts:
    """The detected points that touch or overlap (penetration ≥ 0), without those apart within the margin."""
    keep = np.flatnonzero(raw.penetration >= 0.0)
    if len(keep) == len(raw.key):
        return raw
    return RawContacts(
        raw.frame[keep],
        raw.joint[keep],
        raw.other[keep],
        raw.other_joint[keep],
        raw.point[keep],
        raw.normal[keep],
        raw.penetration[keep],
        raw.mu[keep],
        raw.pair[keep],
        [raw.key[i] for i in keep],
    )


def _points(raw: RawContacts, forces: np.ndarray, mus: np.ndarray) -> ContactPoints:
    return ContactPoints(
        tuple(raw.key), raw.frame, raw.other, raw.point, raw.normal, raw.penetration, mus, forces
    )


def _model_function(name: str) -> Any:
    """The contact model ``robokit.contact.<name>.<name>`` (imported when first used)."""
    import importlib

    return getattr(importlib.import_module(f"robokit.contact.{name}"), name)


def _controller(robot: Robot, controller: Any) -> Controller:
    if controller is None:
        zero = np.zeros(robot.nv)
        return lambda t, q, v: zero
    if callable(controller):
        return controller
    tau = _validate.tangent(robot, controller, "controller (a constant torque)")
    return lambda t, q, v: tau
