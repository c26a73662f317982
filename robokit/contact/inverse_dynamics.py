"""Inverse dynamics with contacts (§5.6): the accelerations, torques and contact forces (q̈, τ, λ_c) that best
achieve a set of task accelerations, as one QP in ProxSuite.

Each task k is a Chapter 4 task (:mod:`robokit.ik.tasks`: its error e_k(q) and Jacobian J_k = ∂e_k/∂q, the one
definition of both) with the acceleration-level error law (5.6.2), ë = −K_p e − K_v ė, wrapped in an
:class:`AccelerationTask` (K_p, K_v, weight w_k, reference acceleration a*_k). With ė_k = J_k q̇ − f_k (f_k the
feed-forward of a moving target, :meth:`robokit.ik.tasks.Task.compute_feedforward`; zero for a fixed one) and
ë_k = J_k q̈ + J̇_k q̇ − a*_k, the law asks

    J_k q̈ + J̇_k q̇ = ë*_k := a*_k − K_p e_k − K_v ė_k                                       (5.6.2)

and the QP in x = (q̈, τ_a, λ_c) is

    min  ½ Σ_k w_k ‖W_k (J_k q̈ + J̇_k q̇ − ë*_k)‖² + ½ ε_q̈ ‖q̈‖² + ½ ε_τ ‖τ_a‖² + ½ ε_λ ‖λ_c‖²
    s.t. M(q) q̈ + C(q, q̇) q̇ + G(q) = Sᵀ τ_a + J_cᵀ λ_c                      (§5.2, the equation of motion)
         J_c q̈ + γ_c = −K_p,c e_c − K_d,c J_c q̇                             (§5.4.1 held contacts, Baumgarte)
         C_μ λ_i ≤ 0 for every unilateral point contact i                   (§5.5.2's inscribed friction pyramid)
         −τ_max ≤ τ_a ≤ τ_max                                               (torque limits, where finite)

W_k is the Chapter 4 task's per-row ``weights`` (identity if None). The objective is the corrected one of the
errata (``robokit errata``, §5.6: the printed ½‖ë + K_p ė + K_v e‖² swaps the gains of its own profile
(5.6.2); robokit keeps (5.6.2), K_p on e and K_v on ė). The small regularisation ε (default
:data:`DEFAULT_REGULARIZATION`) makes the solution unique: with four point feet the base rows of the equation of
motion fix only 6 of the 12 force components, and the QP then takes the smallest forces (and torques) that do the
job; it costs an error of order ε/w in the task accelerations.

Actuation: S selects the actuated velocity coordinates. The velocity coordinates of free-flyer joints (the
floating base of a legged robot, free bodies) are unactuated: τ has zeros there (``torque`` is returned
``(nv,)``), so the base moves only through the contact forces.

Contacts (:class:`~robokit._conventions.Contact`, J_c and γ_c = J̇_c q̇ of :mod:`robokit.contact.kinematics`): a
point contact is held (σ = 0) with its force in the pyramid of μ (``unilateral=True``, the default; μ from the
contact or ``mu=``; λ_n ≥ 0 is implied, or added for μ = 0) or free (``unilateral=False``); a frame contact is a
6-D weld with a free wrench. With an anchor, Baumgarte's gains ``baumgarte=(K_p, K_d)`` pull the contact back
[Baumgarte 1972]. The QP is ProxSuite's dense PROX-QP [Bambade et al. 2022].

J̇_k q̇, the task's acceleration at q̈ = 0, from the kinematics at (q, q̇, q̈ = 0):

- :class:`~robokit.ik.tasks.PositionTask`: the classical acceleration of the frame's origin, world axes (exact).
- :class:`~robokit.ik.tasks.ComTask`: the centre of mass's acceleration (``pin.centerOfMass(q, q̇, 0)``, exact).
- :class:`~robokit.ik.tasks.FrameTask`: Jlog₆(E) times the frame's LOCAL spatial acceleration (the same
  reference as its Jacobian Jlog₆(E) ᶠJ); decoupled: [E_R × the LOCAL classical linear acceleration;
  Jlog₃(E_R) ᶠω̇]. :class:`~robokit.ik.tasks.OrientationTask`: Jlog₃(E) ᶠω̇.
- :class:`~robokit.ik.tasks.PostureTask`, :class:`~robokit.ik.tasks.JointLimitTask`: zero.

Approximation (stated): the rate of Jlog₆(E) (Jlog₃(E), and ``pin.dDifference`` for a posture task on a
free-flyer or spherical joint) is left out of J̇_k q̇. It vanishes at e = 0 and is of order ‖e‖ ‖ν‖² near it
(ν the frame's twist), so the law (5.6.2) holds exactly at the target and to first order in e around it; ė_k is
likewise the first-order J_k q̇ − f_k. Position and centre-of-mass tasks have no approximation.

- :class:`InverseDynamics`: the QP built once for a robot, its contacts and its tasks; ``.solve(q, v)`` warm
  starts ProxSuite from the previous solution, and the object is a controller ``controller(t, q, v) -> τ``
  (:data:`robokit.dynamics.integration.Controller`) for closed loops.
- :func:`inverse_dynamics_qp`: one solve.
- :class:`InverseDynamicsSolution`: (q̈, τ, λ_c) and what certifies them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from robokit import _validate
from robokit._conventions import Contact, contact_residuals
from robokit.contact.cones import pyramid
from robokit.contact.constraints import baumgarte_gains
from robokit.contact.kinematics import (
    check_contacts,
    drift_raw,
    jacobian_raw,
    position_error_raw,
    resolve,
    rows,
)
from robokit.errors import DimensionError, InvalidArgument
from robokit.ik.configuration import Configuration
from robokit.ik.tasks import (
    ComTask,
    FrameTask,
    JointLimitTask,
    OrientationTask,
    PositionTask,
    PostureTask,
    Task,
)
from robokit.results import ContactResiduals

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "DEFAULT_REGULARIZATION",
    "AccelerationTask",
    "InverseDynamics",
    "InverseDynamicsSolution",
    "inverse_dynamics_qp",
]

#: (ε_q̈, ε_τ, ε_λ) of the objective: small against task weights of order 1.
DEFAULT_REGULARIZATION = (1e-6, 1e-6, 1e-6)
#: ProxSuite's absolute tolerance on the primal and dual residuals (the equation of motion holds to it).
DEFAULT_TOLERANCE = 1e-10
DEFAULT_MAX_ITERATIONS = 10_000
#: What ProxSuite is given for "no bound".
_PROXQP_INFINITY = 1e20
#: Model effort limits at or above this value mean "no limit" (URDFs without one get numeric max).
_NO_LIMIT = 1e300
#: The task kinds whose J̇ q̇ this module knows (see the module docstring).
TASK_KINDS = (FrameTask, PositionTask, OrientationTask, ComTask, PostureTask, JointLimitTask)
TORQUE_LIMITS = ("model",)

_STATUS_NAMES = {
    proxqp.PROXQP_SOLVED: "solved",
    proxqp.PROXQP_MAX_ITER_REACHED: "max_iter_reached",
    proxqp.PROXQP_PRIMAL_INFEASIBLE: "primal_infeasible",
    proxqp.PROXQP_DUAL_INFEASIBLE: "dual_infeasible",
    proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: "solved_closest_primal_feasible",
    proxqp.PROXQP_NOT_RUN: "not_run",
}


@dataclass(frozen=True)
class AccelerationTask:
    """A Chapter 4 task driven at the acceleration level by the law (5.6.2): ë = a* − K_p e − K_v ė wanted of
    J q̈ + J̇ q̇, with e, J from ``task.compute_error`` / ``compute_jacobian`` and ė = J q̇ − f (first order).

    Args:
        task: a :class:`~robokit.ik.tasks.FrameTask`, ``PositionTask``, ``OrientationTask``, ``ComTask``,
            ``PostureTask`` or ``JointLimitTask`` (its ``gain``, a velocity-level λ, is not used here; its
            per-row ``weights`` W are).
        kp: K_p ≥ 0 [1/s²].
        kv: K_v ≥ 0 [1/s], or None for critical damping K_v = 2√K_p.
        weight: w > 0 of the task in the objective.
        acceleration: a* ``(m,)`` the reference acceleration of the error's coordinates (the rate of the moving
            target's feed-forward), or None for zero. Its size is checked when the task is evaluated.

    Raises:
        InvalidArgument: not one of those tasks, a negative gain, a non-positive weight.
        DimensionError, NonFiniteInput: a bad ``acceleration``.
    """

    task: Task
    _: KW_ONLY
    kp: float
    kv: float | None = None
    weight: float = 1.0
    acceleration: Any = None  #: a read-only (m,) array or None, once built

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.task, TASK_KINDS):
            names = ", ".join(k.__name__ for k in TASK_KINDS)
            raise InvalidArgument(
                f"AccelerationTask.task: expected one of the Chapter 4 tasks {names}, "
                f"received {type(self.task).__name__}"
            )
        kp = _validate.scalar(self.kp, "AccelerationTask.kp", nonnegative=True)
        set_(self, "kp", kp)
        kv = 2.0 * math.sqrt(kp) if self.kv is None else self.kv
        set_(self, "kv", _validate.scalar(kv, "AccelerationTask.kv", nonnegative=True))
        set_(self, "weight", _validate.scalar(self.weight, "AccelerationTask.weight", positive=True))
        if self.acceleration is not None:
            a = np.asarray(self.acceleration)
            if a.ndim != 1:
                raise DimensionError("AccelerationTask.acceleration", (-1,), a.shape)
            a = np.array(_validate.vector(a, a.shape[0], "AccelerationTask.acceleration"), dtype=float)
            a.setflags(write=False)
            set_(self, "acceleration", a)


@dataclass(frozen=True)
class InverseDynamicsSolution:
    """One solve of the inverse-dynamics QP (§5.6).

    Attributes:
        acceleration: q̈ ``(nv,)``.
        torque: τ = Sᵀτ_a ``(nv,)`` [N·m or N]: zero on the unactuated (free-flyer) coordinates.
        forces: λ_c ``(m,)``, per contact in its frame (as :class:`~robokit.results.ContactSolution`).
        contacts: the contacts, in order, each with the μ it used.
        task_errors: e_k per task (unweighted).
        task_accelerations: the achieved J_k q̈ + J̇_k q̇ per task.
        task_references: the wanted ë*_k = a*_k − K_p e_k − K_v ė_k per task (5.6.2).
        task_residuals: ‖W_k(J_k q̈ + J̇_k q̇ − ë*_k)‖ per task ``(K,)``.
        residuals: :class:`~robokit.results.ContactResiduals`: ``dynamics`` the equation of motion's
            ‖M q̈ + C q̇ + G − τ − J_cᵀλ‖∞, ``constraint`` the held contacts' ‖J_c q̈ + γ_c + Baumgarte‖∞,
            ``cone`` how far λ is outside Coulomb's cone (0: the pyramid is inscribed in it).
        objective: the QP's objective at the solution.
        success: ProxSuite solved it (and the result is finite).
        reason: ``"converged"``, or why not (a ProxSuite status such as ``"primal_infeasible"``: the tasks,
            contacts and limits have no common solution, e.g. torque limits too tight to carry the robot).
        status: ProxSuite's status (``"solved"``, ``"max_iter_reached"``, ``"primal_infeasible"``, ...).
        iterations: ProxSuite's iterations.
        time_s: wall-clock time of the solve, kinematics included [s].
    """

    acceleration: np.ndarray
    torque: np.ndarray
    forces: np.ndarray
    contacts: tuple[Contact, ...]
    task_errors: tuple[np.ndarray, ...]
    task_accelerations: tuple[np.ndarray, ...]
    task_references: tuple[np.ndarray, ...]
    task_residuals: np.ndarray
    residuals: ContactResiduals
    objective: float
    success: bool
    reason: str
    status: str
    iterations: int
    time_s: float

    def force(self, i: int) -> np.ndarray:
        """λ of contact ``i`` (3 or 6 entries, in its frame)."""
        start = sum(c.size for c in self.contacts[:i])
        return self.forces[start : start + self.contacts[i].size]


# -- checks ----------------------------------------------------------------------------------------------------


def _check_tasks(robot: Robot, tasks: Any) -> tuple[AccelerationTask, ...]:
    if isinstance(tasks, AccelerationTask):
        tasks = (tasks,)
    if isinstance(tasks, (str, bytes)) or not isinstance(tasks, Sequence):
        raise InvalidArgument(f"tasks: expected a sequence of AccelerationTask, received {tasks!r}")
    out = tuple(tasks)
    if not out:
        raise InvalidArgument("tasks: expected at least one AccelerationTask, received an empty list")
    for i, t in enumerate(out):
        if isinstance(t, Task):
            raise InvalidArgument(
                f"tasks[{i}]: a {type(t).__name__} has no acceleration-level gains: wrap it as "
                "AccelerationTask(task, kp=..., kv=..., weight=...)"
            )
        if not isinstance(t, AccelerationTask):
            raise InvalidArgument(f"tasks[{i}]: expected an AccelerationTask, received {type(t).__name__}")
        frame = getattr(t.task, "frame", None)
        if frame is not None:
            robot.frame_id(frame)  # FrameNotFound now rather than at the first solve
    return out


def _regularization(x: Any) -> tuple[float, float, float]:
    if isinstance(x, (tuple, list)):
        if len(x) != 3:
            raise InvalidArgument(
                f"regularization: expected one number or three (ε_q̈, ε_τ, ε_λ), received {x!r}"
            )
        a, b, c = (_validate.scalar(v, "regularization", nonnegative=True) for v in x)
        return a, b, c
    r = _validate.scalar(x, "regularization", nonnegative=True)
    return r, r, r


def _actuated(robot: Robot) -> np.ndarray:
    """The velocity coordinates that are actuated: all but those of free-flyer joints."""
    model = robot.model
    free = np.zeros(model.nv, dtype=bool)
    for j in model.joints[1:]:
        if j.shortname() == "JointModelFreeFlyer":
            free[j.idx_v : j.idx_v + j.nv] = True
    return np.flatnonzero(~free)


def _torque_limits(robot: Robot, limits: Any, actuated: np.ndarray) -> np.ndarray | None:
    """Per actuated coordinate τ_max > 0 (inf: none), or None for no limit at all."""
    if limits is None:
        return None
    if isinstance(limits, str):
        _validate.choice(limits, TORQUE_LIMITS, "torque_limits")
        lim = np.array(robot.model.effortLimit, dtype=float)[actuated]
        lim[~np.isfinite(lim) | (lim >= _NO_LIMIT) | (lim <= 0.0)] = math.inf
    else:
        arr = _validate._as_float_array(limits, "torque_limits")
        nv, na = robot.nv, actuated.size
        if arr.shape == (nv,):
            lim = _validate.bound_vector(arr, nv, "torque_limits")[actuated].copy()
        elif arr.shape == (na,):
            lim = _validate.bound_vector(arr, na, "torque_limits").copy()
        else:
            raise DimensionError("torque_limits", (nv,) if na == nv else (na,), arr.shape)
        if np.any(lim <= 0.0):
            raise InvalidArgument(
                f"torque_limits: expected limits > 0 (inf for none), received {lim.tolist()}"
            )
    return None if np.all(np.isinf(lim)) else lim


# -- the task terms -----------------------------------------------------------------------------------------


def _task_drift(
    task: Task, configuration: Configuration, model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray
) -> np.ndarray | None:
    """J̇ q̇ of ``task`` (None: zero), with ``data`` after ``forwardKinematics(q, v, 0)`` and frame placements."""
    if isinstance(task, ComTask):
        pin.centerOfMass(model, data, q, v, np.zeros(model.nv), False)
        return np.array(data.acom[0])
    if isinstance(task, (PostureTask, JointLimitTask)):
        return None
    fid = configuration.frame_id(task.frame)  # type: ignore[attr-defined]
    if isinstance(task, PositionTask):
        a = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        return np.array(a.linear)
    R = configuration.placement(fid).rotation
    if isinstance(task, OrientationTask):
        E = task.target.T @ R
        return pin.Jlog3(E) @ pin.getFrameAcceleration(model, data, fid, pin.LOCAL).angular
    assert isinstance(task, FrameTask)
    E_ = task.target.actInv(configuration.placement(fid))
    spatial = pin.getFrameAcceleration(model, data, fid, pin.LOCAL)
    if not task.decoupled:
        return pin.Jlog6(E_) @ spatial.vector
    classical = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL)
    ER = E_.rotation
    return np.concatenate([ER @ classical.linear, pin.Jlog3(ER) @ spatial.angular])


# -- the QP -----------------------------------------------------------------------------------------------------


class InverseDynamics:
    """The inverse-dynamics QP of §5.6 for one robot, its contacts and its tasks, built once and warm-started.

    ``solve(q, v)`` returns an :class:`InverseDynamicsSolution`; the object is also a controller
    ``self(t, q, v) -> τ (nv,)`` for :func:`robokit.dynamics.simulate` and the contact simulator.

    Args:
        robot: the robot.
        tasks: :class:`AccelerationTask` s (at least one).
        contacts: the contacts held (may be empty: a fixed-base arm, or a robot in flight).
        mu: Coulomb's μ ≥ 0 for the point contacts whose own ``mu`` is None.
        torque_limits: None (no limits), ``"model"`` (``model.effortLimit`` on the actuated coordinates; absent
            or ≥ 1e300 entries: none) or τ_max > 0 ``(nv,)`` or ``(n_actuated,)`` (inf: no limit there).
        baumgarte: (K_p, K_d) ≥ 0 of the contact rows: J_c q̈ + γ_c = −K_p e_c − K_d J_c q̇.
        unilateral: point contacts carry a friction pyramid (True) or a free force (False).
        facets: faces of the friction pyramid (:func:`robokit.contact.cones.pyramid`, inscribed in the cone).
        regularization: ε ≥ 0, or (ε_q̈, ε_τ, ε_λ).
        tolerance: ProxSuite's absolute tolerance (> 0). max_iterations: its iteration limit.
        warm_start: start each solve from the previous solution.
        schedule: for the controller form, a function t ↦ the tasks at time t (moving targets); None keeps
            ``tasks``.

    Raises:
        InvalidArgument: no task, a Chapter 4 task not wrapped in AccelerationTask, not Contacts, a unilateral
            point contact without μ, a bad option. FrameNotFound: an unknown frame (task or contact).
        DimensionError, NonFiniteInput: bad torque limits.
    """

    def __init__(
        self,
        robot: Robot,
        tasks: Sequence[AccelerationTask],
        contacts: Sequence[Contact],
        *,
        mu: float | None = None,
        torque_limits: Any = None,
        baumgarte: tuple[float, float] = (0.0, 0.0),
        unilateral: bool = True,
        facets: int = 4,
        regularization: Any = DEFAULT_REGULARIZATION,
        tolerance: float = DEFAULT_TOLERANCE,
        max_iterations: int = DEFAULT_MAX_ITERATIONS,
        warm_start: bool = True,
        schedule: Callable[[float], Sequence[AccelerationTask]] | None = None,
    ) -> None:
        self.robot = robot
        model = robot.model
        self.tasks = _check_tasks(robot, tasks)
        contacts_ = check_contacts(contacts, required=False)
        if mu is not None:
            mu = _validate.scalar(mu, "mu", nonnegative=True)
            contacts_ = tuple(c.with_friction(mu) for c in contacts_)
        self.unilateral = _validate.flag(unilateral, "unilateral")
        if self.unilateral:
            missing = [c for c in contacts_ if c.kind == "point" and c.mu is None]
            if missing:
                raise InvalidArgument(
                    f"contact {missing[0].name or missing[0].frame!r}: a unilateral point contact needs Coulomb's "
                    "μ: give Contact(..., mu=...) or mu=..., or pass unilateral=False for a bilateral point"
                )
        self.contacts = contacts_
        self._resolved = resolve(robot, contacts_)
        self.baumgarte = baumgarte_gains(baumgarte)
        self.regularization = _regularization(regularization)
        self.tolerance = _validate.scalar(tolerance, "tolerance", positive=True)
        self.max_iterations = _validate.integer(max_iterations, "max_iterations", minimum=1)
        self.warm_start = _validate.flag(warm_start, "warm_start")
        if schedule is not None and not callable(schedule):
            raise InvalidArgument(f"schedule: expected a function t -> tasks, received {schedule!r}")
        self.schedule = schedule
        self._actuated = _actuated(robot)
        self.torque_limits = _torque_limits(robot, torque_limits, self._actuated)
        facets = _validate.integer(facets, "facets", minimum=3)

        nv, na, m = model.nv, self._actuated.size, rows(self._resolved)
        self._sizes = (nv, na, m)
        n = nv + na + m
        # constant inequality rows: the friction pyramids, then the torque limits
        blocks, lo, hi = [], [], []
        if self.unilateral:
            for r in self._resolved:
                if r.contact.kind != "point":
                    continue
                P = pyramid(r.contact.mu, facets)
                block = np.zeros((P.shape[0], n))
                block[:, nv + na + r.rows.start : nv + na + r.rows.stop] = P
                blocks.append(block)
                lo.append(np.full(P.shape[0], -_PROXQP_INFINITY))
                hi.append(np.zeros(P.shape[0]))
        if self.torque_limits is not None:
            limited = np.flatnonzero(np.isfinite(self.torque_limits))
            block = np.zeros((limited.size, n))
            block[np.arange(limited.size), nv + limited] = 1.0
            blocks.append(block)
            lo.append(-self.torque_limits[limited])
            hi.append(self.torque_limits[limited])
        self._C = np.vstack(blocks) if blocks else None
        self._l = np.concatenate(lo) if blocks else None
        self._u = np.concatenate(hi) if blocks else None
        n_in = 0 if self._C is None else self._C.shape[0]
        # the constant parts of the equality rows: −Sᵀ in the equation of motion
        self._A = np.zeros((nv + m, n))
        self._A[self._actuated, nv + np.arange(na)] = -1.0
        self._H0 = np.diag(
            np.concatenate(
                [
                    np.full(nv, self.regularization[0]),
                    np.full(na, self.regularization[1]),
                    np.full(m, self.regularization[2]),
                ]
            )
        )
        self._qp = proxqp.dense.QP(n, nv + m, n_in)
        settings = self._qp.settings
        settings.eps_abs = self.tolerance
        settings.eps_rel = 0.0
        settings.max_iter = self.max_iterations
        settings.verbose = False
        self._initialised = False
        self._data = model.createData()  # the dynamics' own data: robot.data holds the tasks' Configuration
        self.last: InverseDynamicsSolution | None = None
        self._last_torque = np.zeros(nv)

    # -- one solve ------------------------------------------------------------------------------------------

    def solve(
        self, q: Any, v: Any, *, tasks: Sequence[AccelerationTask] | None = None
    ) -> InverseDynamicsSolution:
        """(q̈, τ, λ_c) at the state (q ``(nq,)``, q̇ ``(nv,)``); ``tasks`` replaces the tasks (same contacts).

        Raises:
            DimensionError, NonFiniteInput, InvalidConfiguration: a bad q or v. InvalidArgument, FrameNotFound:
            bad tasks. DimensionError: a task's ``acceleration`` of the wrong size.
        """
        q = _validate.configuration(self.robot, q)
        v = _validate.tangent(self.robot, v)
        if tasks is not None:
            self.tasks = _check_tasks(self.robot, tasks)
        return self._solve(q, v)

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The controller form: τ ``(nv,)`` at time t (tasks from ``schedule(t)`` when given). If the solve
        fails, the last successful τ (zeros before any) is returned; ``self.last`` holds the solution."""
        tasks = None if self.schedule is None else self.schedule(t)
        sol = self.solve(q, v, tasks=tasks)
        if sol.success:
            self._last_torque = sol.torque
        return self._last_torque.copy()

    def _solve(self, q: np.ndarray, v: np.ndarray) -> InverseDynamicsSolution:
        start = time.perf_counter()
        model, data = self.robot.model, self._data
        nv, na, m = self._sizes
        resolved = self._resolved
        kp_c, kd_c = self.baumgarte

        # dynamics and contacts in the module's own data
        pin.forwardKinematics(model, data, q, v, np.zeros(nv))
        pin.updateFramePlacements(model, data)
        gamma = drift_raw(model, data, resolved) if m else np.zeros(0)
        task_drifts = []
        configuration = Configuration(self.robot, q, check=False)
        for at in self.tasks:
            task_drifts.append(_task_drift(at.task, configuration, model, data, q, v))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, v)
        pin.computeJointJacobians(model, data, q)
        Jc = jacobian_raw(model, data, resolved) if m else np.zeros((0, nv))
        e_c = position_error_raw(data, resolved) if m else np.zeros(0)
        Jc_v = Jc @ v
        contact_rhs = -gamma - kp_c * e_c - kd_c * Jc_v

        # the tasks' least-squares terms
        H = self._H0.copy()
        g = np.zeros(nv + na + m)
        errors, jacobians, references, weights = [], [], [], []
        for at, drift in zip(self.tasks, task_drifts, strict=True):
            task = at.task
            e = task.compute_error(configuration)
            J = task.compute_jacobian(configuration)
            f = task.compute_feedforward(configuration)
            e_dot = J @ v if f is None else J @ v - f
            ref = -at.kp * e - at.kv * e_dot
            if at.acceleration is not None:
                if at.acceleration.shape != e.shape:
                    raise DimensionError("AccelerationTask.acceleration", e.shape, at.acceleration.shape)
                ref = ref + at.acceleration
            w = task.weights
            w2 = at.weight * (np.ones(e.shape) if w is None else np.asarray(w) ** 2)
            if w is not None and w.shape != e.shape:
                raise DimensionError(f"{type(task).__name__}.weights", e.shape, w.shape)
            target = ref if drift is None else ref - drift  # J q̈ wanted
            H[:nv, :nv] += J.T @ (w2[:, None] * J)
            g[:nv] -= J.T @ (w2 * target)
            errors.append(e)
            jacobians.append(J)
            references.append(ref)
            weights.append(w2)

        A = self._A
        A[:nv, :nv] = M
        A[:nv, nv + na :] = -Jc.T
        A[nv:, :nv] = Jc
        b = np.concatenate([-h, contact_rhs])

        qp = self._qp
        if self._initialised and self.warm_start:
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.update(H, g, A, b, self._C, self._l, self._u)
        else:
            qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
            qp.init(H, g, A, b, self._C, self._l, self._u)
            self._initialised = True
        qp.solve()
        res = qp.results
        status = _STATUS_NAMES.get(res.info.status, str(res.info.status))
        x = np.array(res.x, dtype=float)
        finite = _validate.all_finite(x)
        if not finite:
            x = np.zeros(nv + na + m)
        success = status == "solved" and finite
        if not success:
            self._initialised = False  # the next solve starts cold, not from a failed point
        reason = "converged" if success else (status if finite else f"{status}: non-finite solution")

        qdd, tau_a, lam = x[:nv], x[nv : nv + na], x[nv + na :]
        tau = np.zeros(nv)
        tau[self._actuated] = tau_a
        dynamics = float(np.max(np.abs(M @ qdd + h - tau - Jc.T @ lam))) if nv else 0.0
        sigma = Jc @ qdd - contact_rhs
        residuals = contact_residuals(
            lam, sigma, self.contacts, unilateral=self.unilateral, dynamics=dynamics
        )
        residuals = residuals._replace(constraint=float(np.max(np.abs(sigma))) if m else 0.0)
        achieved = []
        task_res = np.zeros(len(self.tasks))
        objective = 0.5 * float(
            self.regularization[0] * qdd @ qdd + self.regularization[1] * tau_a @ tau_a
        ) + 0.5 * float(self.regularization[2] * lam @ lam)
        for k, (J, drift, ref, w2) in enumerate(
            zip(jacobians, task_drifts, references, weights, strict=True)
        ):
            acc = J @ qdd if drift is None else J @ qdd + drift
            achieved.append(acc)
            d = acc - ref
            task_res[k] = math.sqrt(float(d @ (w2 / self.tasks[k].weight * d)))
            objective += 0.5 * float(d @ (w2 * d))
        sol = InverseDynamicsSolution(
            acceleration=qdd,
            torque=tau,
            forces=lam,
            contacts=self.contacts,
            task_errors=tuple(errors),
            task_accelerations=tuple(achieved),
            task_references=tuple(references),
            task_residuals=task_res,
            residuals=residuals,
            objective=objective,
            success=success,
            reason=reason,
            status=status,
            iterations=int(res.info.iter),
            time_s=time.perf_counter() - start,
        )
        self.last = sol
        return sol


def inverse_dynamics_qp(
    robot: Robot,
    q: Any,
    v: Any,
    tasks: Sequence[AccelerationTask],
    contacts: Sequence[Contact],
    *,
    mu: float | None = None,
    torque_limits: Any = None,
    **options: Any,
) -> InverseDynamicsSolution:
    """The (q̈, τ, λ_c) of §5.6 at the state (q, q̇): the task accelerations (5.6.2) met as well as the equation
    of motion, the held contacts, the friction pyramids and the torque limits allow (one ProxSuite QP; see the
    module docstring for the problem).

    Args:
        robot, q, v: the robot and its state ``(nq,)``, ``(nv,)``.
        tasks: :class:`AccelerationTask` s. contacts: the contacts held (may be empty).
        mu, torque_limits, options: as :class:`InverseDynamics` (``baumgarte``, ``unilateral``, ``facets``,
            ``regularization``, ``tolerance``, ``max_iterations``).

    Returns:
        :class:`InverseDynamicsSolution` (``success=False`` with a reason when the QP has no solution).

    Raises: as :class:`InverseDynamics` and :meth:`InverseDynamics.solve`.
    """
    bad = set(options) - {
        "baumgarte",
        "unilateral",
        "facets",
        "regularization",
        "tolerance",
        "max_iterations",
    }
    if bad:
        raise InvalidArgument(f"inverse_dynamics_qp: unknown options {sorted(bad)}")
    return InverseDynamics(robot, tasks, contacts, mu=mu, torque_limits=torque_limits, **options).solve(q, v)
