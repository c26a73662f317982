"""Chapter 4 in plain numpy: inverse kinematics (§4.1), trajectory tracking (§4.2), task priority (§4.3).

Built on :mod:`robokit.textbook.kinematics` (forward kinematics and Jacobians of §3.2) and
:mod:`robokit.textbook.spatial` (log6, Jlog6, exp6, adjoint of §2.6): the ``pin.Model`` is only read, no
Pinocchio algorithm runs. Poses are 4×4 homogeneous matrices (a ``pin.SE3`` is read through its
``homogeneous``), twists are ``(6,)`` arrays [linear; angular] (Pinocchio order).

The names, argument orders and result fields are those of :mod:`robokit.ik` (``solve(robot, target, frame,
*, q0=…)`` → :class:`IKResult`; ``solve_weighted(terms, weights)``, ``solve_strict(levels)`` →
:class:`HierarchyResult`), so that a test or a benchmark can take either layer; the result types are those of
:mod:`robokit.results`, below both layers (this layer imports nothing from the fast path's ``robokit.ik``). The argument order is that of every
chapter: the robot, its state (q, then v), what is asked (a target), the frame it is asked of, then
keyword-only tuning numbers.

Every formula is the corrected one; the printed ones, evaluated, are in :mod:`robokit.errata.chapter4`:

- §4.1 the Gauss–Newton step is p* = −(JᵀJ)⁻¹Jᵀf (the print drops the transpose) and equals −J⁺f only for a
  J of full column rank; a redundant arm (J 6×7) needs J⁺ = Jᵀ(JJᵀ)⁻¹ — :func:`solve` uses the SVD
  pseudo-inverse, valid for every rank.
- §4.1 the iteration q_{k+1} = q_k ⊕ α p_k (printed q_l) stops with success only when the error is small,
  ‖f(q_k)‖ ≤ ε; a small gradient Jᵀf (the printed test) means a stationary point — local minimum, singular
  configuration — and is reported as a failure when f ≠ 0.
- §4.2 the tracking law is J q̇ = Ad(M⁻¹M*) v* − λ e: the printed b = v* + λe has the wrong sign (the error
  then grows as e^{λt}), and ė = J q̇ − v* holds only at e = 0 (:func:`error_rate` is the exact one).
- §4.3.1 the weighted sum is Σ αᵢ‖Aᵢx − bᵢ‖² (printed with +bᵢ); a large α₁/α₂ is harmless when it is
  solved as stacked least squares (:func:`solve_weighted`): the solution tends to the strict one.
- §4.3.2 the strict hierarchy x* = A₁⁺b₁ + (I − A₁⁺A₁) Ã₂⁺ b̃₂ is right as printed; y = Ã₂⁺b̃₂ is the
  (minimum-norm) least-squares solution of Ã₂y = b̃₂, not an equivalent of the equation. Its pseudo-inverses
  need a rank cut relative to the unprojected task (:data:`RANK_TOLERANCE`).

Conventions (as in ``robokit.ik``): the error of a pose is e = log6(M*⁻¹ M(q)) in the frame's LOCAL axes
with Jacobian J_e = Jlog6(M*⁻¹M) J_local; a position error p(q) − p* (world) with the rows 0:3 of the
LOCAL_WORLD_ALIGNED Jacobian; an orientation error log3(R*ᵀR(q)) with Jlog3(R*ᵀR) times the rows 3:6 of
J_local. Joint limits are not enforced here (§4.1 has none; ``robokit.ik.solve`` does).

- :func:`integrate`          q ⊕ v on the configuration manifold, per joint type.
- :func:`residual`           f(q) and J = ∂f(q ⊕ p)/∂p at p = 0, for a pose, position or orientation target.
- :func:`solve`              the Newton–Raphson (Gauss–Newton) iteration of §4.1, corrected.
- :class:`IKResult`          its outcome: the fields of ``robokit.ik.IKResult`` and the error history.
- :func:`error_rate`         ė of §4.2, exactly: Jlog6(M*⁻¹M) (J q̇ − Ad(M⁻¹M*) v*).
- :func:`tracking_velocity`  the tracking law of §4.2 (4.2.1), corrected.
- :func:`solve_weighted`     the weighted sum of tasks of §4.3.1 (stacked least squares).
- :func:`prioritized`        the notes' two-level projector formula of §4.3.2, as printed.
- :func:`solve_strict`       the strict hierarchy of §4.3.2 for any number of levels.
- :class:`HierarchyResult`   what the two hierarchies return (:mod:`robokit.results`, as in ``robokit.ik``).
- :data:`RANK_TOLERANCE`     the relative rank cut of their pseudo-inverses.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from robokit import _validate, results
from robokit.errors import DimensionError, InvalidArgument, UnsupportedJoint
from robokit.results import HierarchyResult
from robokit.textbook import kinematics as tbk
from robokit.textbook import spatial as tbs

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "CONVERGED",
    "ITERATION_BUDGET",
    "RANK_TOLERANCE",
    "REASONS",
    "STATIONARY_POINT",
    "TARGET_KINDS",
    "HierarchyResult",
    "IKResult",
    "error_rate",
    "integrate",
    "prioritized",
    "residual",
    "solve",
    "solve_strict",
    "solve_weighted",
    "tracking_velocity",
]

#: Kinds of target, as ``robokit.ik``: a pose (pin.SE3 or 4×4), a point (3,), a rotation matrix (3, 3).
TARGET_KINDS = ("pose", "position", "orientation")

#: Why :func:`solve` stopped (``IKResult.reason``).
CONVERGED = "converged"
STATIONARY_POINT = "stationary point"
ITERATION_BUDGET = "iteration budget"
REASONS = (CONVERGED, STATIONARY_POINT, ITERATION_BUDGET)

_TARGET_WORDS = "a pose (pin.SE3 or 4×4), a position (3,) or a rotation (3, 3)"

#: Rank cut of the pseudo-inverses of §4.3.2: a singular value of a projected task Aₖ Pₖ₋₁ below
#: RANK_TOLERANCE·‖Aₖ‖₂ counts as 0. The projection leaves rounding-level singular values (~ε‖Aₖ‖) along the
#: directions the levels above removed; numpy's default cut, relative to the projected matrix's own largest
#: singular value, keeps them when the projection leaves nothing else (levels above that use up every degree
#: of freedom) and then inverts rounding errors into 1e14-sized garbage (measured on random tasks).
RANK_TOLERANCE = 1e-10


# ---------------------------------------------------------------------------------------------------------
# q ⊕ v on the configuration manifold
# ---------------------------------------------------------------------------------------------------------


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of quaternions stored (x, y, z, w)."""
    av, aw, bv, bw = a[:3], a[3], b[:3], b[3]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv), [aw * bw - av @ bv]])


def _quat_exp(w: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of exp3(w): (sin(θ/2) w/θ, cos(θ/2)), θ = ‖w‖."""
    t = math.sqrt(float(w @ w))
    half = math.sin(0.5 * t) / t if t > 1e-6 else 0.5 - t * t / 48.0
    return np.concatenate([half * w, [math.cos(0.5 * t)]])


def integrate(robot: Robot, q: Any, v: Any) -> np.ndarray:
    """q ⊕ v: the configuration reached from ``q`` (nq,) by following the tangent vector ``v`` (nv,) for unit
    time (§4.1's "q_{k+1} = q_k ⊕ α p_k", with v = α p_k), joint by joint, in numpy.

    - joints whose configuration space is a vector space (nqᵢ = nvᵢ: revolute, prismatic, helical, spherical
      ZYX, universal, translation, ellipsoid and composites of them): qᵢ + vᵢ;
    - continuous revolute (cos θ, sin θ): the angle θ + vᵢ;
    - spherical (unit quaternion, x y z w): qᵢ ⊗ exp(vᵢ), the angular velocity in the child frame;
    - free-flyer (p, quaternion): M ⊕ v = M exp6(v), v the body twist [linear; angular] (the quaternion
      of the result taken in q's hemisphere, as Pinocchio does);
    - planar (x, y, cos θ, sin θ): the same in SE(2), v = (vx, vy, ω) in the body frame.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad ``q`` or ``v``.
        UnsupportedJoint: a composite joint holding a quaternion or unit-complex joint (mimic joints).
    """
    q = _validate.configuration(robot, q)
    v = _validate.tangent(robot, v)
    out = q.copy()
    for jm in robot.model.joints[1:]:
        iq, iv, nq, nv = jm.idx_q, jm.idx_v, jm.nq, jm.nv
        qj, vj = q[iq : iq + nq], v[iv : iv + nv]
        kind = jm.shortname()[len("JointModel") :]
        if kind == "Composite" and nq != nv:
            raise UnsupportedJoint(
                f"integrate: composite joint {robot.model.names[jm.id]!r} holds a non-Euclidean joint; "
                "use pinocchio.integrate"
            )
        if nq == nv:
            out[iq : iq + nq] = qj + vj
        elif kind.startswith("RUB") or kind == "RevoluteUnboundedUnaligned":
            c, s = math.cos(vj[0]), math.sin(vj[0])
            out[iq : iq + 2] = c * qj[0] - s * qj[1], s * qj[0] + c * qj[1]
        elif kind == "Spherical":
            out[iq : iq + 4] = _quat_mul(qj, _quat_exp(vj))
        elif kind == "FreeFlyer":
            R = tbs.quat_to_matrix(qj[3:], normalize=True)
            out[iq : iq + 3] = qj[:3] + R @ tbs.exp6(vj)[:3, 3]
            quat = _quat_mul(qj[3:], _quat_exp(vj[3:]))
            out[iq + 3 : iq + 7] = quat if quat @ qj[3:] >= 0.0 else -quat  # q's hemisphere, as Pinocchio
        elif kind == "Planar":
            step = tbs.exp6(np.array([vj[0], vj[1], 0.0, 0.0, 0.0, vj[2]]))
            c, s = qj[2], qj[3]
            R2 = np.array([[c, -s], [s, c]])
            out[iq : iq + 2] = qj[:2] + R2 @ step[:2, 3]
            out[iq + 2 : iq + 4] = R2 @ step[:2, 0]
        else:  # pragma: no cover - every Pinocchio joint with nq ≠ nv is handled above
            raise UnsupportedJoint(f"integrate: no rule for {jm.shortname()} joints")
    return out


# ---------------------------------------------------------------------------------------------------------
# §4.1 the error f(q) and its Jacobian
# ---------------------------------------------------------------------------------------------------------


def _target(target: Any) -> tuple[str, np.ndarray]:
    """("pose", 4×4) / ("position", (3,)) / ("orientation", 3×3) from a target, validated."""
    if isinstance(target, (str, int)) and not isinstance(target, bool):
        raise InvalidArgument(
            f"target: expected {_TARGET_WORDS}, received {type(target).__name__} {target!r}; the target "
            "comes before the frame: solve(robot, target, frame), residual(robot, q, target, frame)"
        )
    if hasattr(target, "homogeneous"):
        return "pose", _validate.homogeneous_matrix(target, "target")
    arr = _validate._as_float_array(target, "target")  # real numbers with a shape (not ragged, not strings)
    if arr.shape == (4, 4):
        return "pose", _validate.homogeneous_matrix(arr, "target")
    if arr.shape == (3,):
        return "position", _validate.vector(arr, 3, "target")
    if arr.shape == (3, 3):
        return "orientation", _validate.rotation(arr, "target")
    raise DimensionError(f"target ({_TARGET_WORDS})", (4, 4), arr.shape)


def _residual(
    robot: Robot, q: np.ndarray, kind: str, target: np.ndarray, frame: int
) -> tuple[np.ndarray, np.ndarray]:
    M = tbk.frame_placement(robot, q, frame)
    J_local = tbk.frame_jacobian(robot, q, frame, "local")
    if kind == "pose":
        X = tbs.compose(tbs.se3_inverse(target), M)  # M*⁻¹ M(q)
        return tbs.log6(X), tbs.jlog6(X) @ J_local
    R = M[:3, :3]
    if kind == "position":
        return M[:3, 3] - target, R @ J_local[:3]
    Rerr = target.T @ R
    return tbs.log3(Rerr), tbs.jlog3(Rerr) @ J_local[3:]


def residual(robot: Robot, q: Any, target: Any, frame: str | int) -> tuple[np.ndarray, np.ndarray]:
    """The error f(q) of §4.1 and its Jacobian J(q) = ∂f(q ⊕ p)/∂p at p = 0.

    - pose target M* (``pin.SE3`` or 4×4): f = log6(M*⁻¹ M(q)) (6,) in the frame's local axes — the same
      norm as the printed (4.1.1) ‖log(⁰K_n(q)⁻¹ M*)‖, whose vector is −f — and J = Jlog6(M*⁻¹M) J_local
      (6, nv): on SE(3) the derivative of the log is not the identity (but Jlog6(X) f = f, so the step −J⁺f
      equals −J_local⁺f whenever J has full row rank);
    - position target p* (3,) [m]: f = p(q) − p* in world axes, J = R(q) J_local[:3] (3, nv);
    - orientation target R* (3, 3): f = log3(R*ᵀ R(q)) (3,) [rad], J = Jlog3(R*ᵀR) J_local[3:] (3, nv).

    Args:
        robot: the robot (its model is only read). q: configuration (nq,).
        target: a pose, a position or a rotation of the frame. frame: frame name or index.

    Raises:
        FrameNotFound: unknown frame. InvalidArgument: a frame name where the target goes (the target comes
        first). DimensionError, NotARotation, InvalidConfiguration, NonFiniteInput: bad ``q`` or ``target``.
    """
    q = _validate.configuration(robot, q)
    kind, goal = _target(target)
    return _residual(robot, q, kind, goal, robot.frame_id(frame))


def _measure(robot: Robot, q: np.ndarray, kind: str, target: np.ndarray, frame: int) -> tuple[float, float]:
    """(‖p − p*‖ [m], ‖log3(R*ᵀR)‖ [rad]) at q, NaN for what the kind of target does not constrain."""
    M = tbk.frame_placement(robot, q, frame)
    if kind == "position":
        return float(np.linalg.norm(M[:3, 3] - target)), math.nan
    R_star = target if kind == "orientation" else target[:3, :3]
    angle = float(np.linalg.norm(tbs.log3(R_star.T @ M[:3, :3])))
    if kind == "orientation":
        return math.nan, angle
    return float(np.linalg.norm(M[:3, 3] - target[:3, 3])), angle


# ---------------------------------------------------------------------------------------------------------
# §4.1 Newton–Raphson
# ---------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class IKResult(results.IKResult):
    """What :func:`solve` returns: :class:`robokit.results.IKResult` (the fields of ``robokit.ik.solve``'s
    result, with the same meaning: ``success`` is ‖f(q)‖ ≤ ``tolerance``, the corrected stopping test of §4.1,
    joint limits not checked; ``restarts`` 0; ``reason`` ``"converged"``, ``"stationary point"`` (‖Jᵀf‖
    small with f ≠ 0: a local minimum or a singular configuration, which the printed test would have called
    converged) or ``"iteration budget"``; ``backend`` ``"textbook"``), and the error history.

    Attributes:
        errors: ‖f(q_j)‖ for j = 0 … k (k + 1,), the error history ([m] and [rad] mixed for a pose).
    """

    errors: np.ndarray


def _step(J: np.ndarray, f: np.ndarray, damping: float) -> np.ndarray:
    """p* = −J⁺ f (SVD pseudo-inverse, any rank), or −(JᵀJ + μI)⁻¹Jᵀ f with damping μ > 0."""
    if damping == 0.0:
        return -np.linalg.pinv(J) @ f
    m, n = J.shape
    if m < n:  # the same step through the smaller system: Jᵀ(JJᵀ + μI)⁻¹
        return -J.T @ np.linalg.solve(J @ J.T + damping * np.eye(m), f)
    return -np.linalg.solve(J.T @ J + damping * np.eye(n), J.T @ f)


def solve(
    robot: Robot,
    target: Any,
    frame: str | int,
    *,
    q0: Any = None,
    step: float = 1.0,
    tolerance: float = 1e-10,
    stationary_tolerance: float = 1e-10,
    max_iterations: int = 100,
    damping: float = 0.0,
) -> IKResult:
    """Newton–Raphson inverse kinematics of §4.1, (4.1.1), as corrected: min_q ½‖f(q)‖² by Gauss–Newton steps.

    At each iterate the linearisation f(q ⊕ p) ≈ f(q) + J(q) p (:func:`residual`) is minimised over p:
    ∇_p ½‖f + Jp‖² = Jᵀ(f + Jp) = 0 gives p* = −(JᵀJ)⁻¹Jᵀ f when J has full column rank, and in general the
    minimum-norm solution p* = −J⁺ f (the SVD pseudo-inverse; Jᵀ(JJᵀ)⁻¹ for a J of full row rank, e.g. the
    6×7 Jacobian of a redundant arm); then q_{k+1} = q_k ⊕ α p_k (:func:`integrate`). ("Newton–Raphson" is
    the notes' name: for a square J it is Newton's method on f(q) = 0; for a rectangular one, Gauss–Newton.)

    Stopping (corrected): success when ‖f(q_k)‖ ≤ ``tolerance``. The printed test ‖J(q)ᵀ f(q)‖ ≤ ε* only
    says that the gradient vanishes, which it also does at a local minimum or a singular configuration with
    f ≠ 0; here ‖Jᵀf‖ ≤ ``stationary_tolerance``·‖J‖_F‖f‖ with ‖f‖ > ``tolerance`` stops with
    ``success=False``, reason ``"stationary point"``.

    Same call as :func:`robokit.ik.solve` (which adds joint limits, restarts and budgets); one start, no
    limits here.

    Args:
        robot: the robot (its model is only read).
        target: a pose (``pin.SE3`` or 4×4), a position (3,) [m] or a rotation (3, 3) of the frame.
        frame: frame name or index.
        q0: starting configuration (nq,); ``None`` starts from ``robot.q0``.
        step: α ∈ (0, 1] (α < 1 damps the steps).
        tolerance: ε on ‖f‖ (> 0).
        stationary_tolerance: on ‖Jᵀf‖/(‖J‖_F‖f‖) (> 0).
        max_iterations: step budget (≥ 0).
        damping: μ ≥ 0; μ > 0 replaces J⁺ by (JᵀJ + μI)⁻¹Jᵀ (Levenberg–Marquardt, not in §4.1:
            [Levenberg 1944], [Marquardt 1963]).

    Returns:
        :class:`IKResult`; an unreachable target is not an error (``success=False``).

    Raises:
        InvalidArgument: a bad option, or a frame name where the target goes. FrameNotFound, DimensionError,
        NotARotation, InvalidConfiguration, NonFiniteInput: bad ``frame``, ``target`` or ``q0``.
    """
    t_start = time.perf_counter()
    q = (robot.q0 if q0 is None else _validate.configuration(robot, q0, "q0")).copy()
    kind, goal = _target(target)
    fid = robot.frame_id(frame)
    alpha = _validate.scalar(step, "step", positive=True)
    if alpha > 1.0:
        raise InvalidArgument(f"step: expected α in (0, 1], received {alpha}")
    tol = _validate.scalar(tolerance, "tolerance", positive=True)
    stationary = _validate.scalar(stationary_tolerance, "stationary_tolerance", positive=True)
    budget = _validate.integer(max_iterations, "max_iterations", minimum=0)
    mu = _validate.scalar(damping, "damping", nonnegative=True)
    errors: list[float] = []
    k, reason = budget, ITERATION_BUDGET
    for j in range(budget + 1):
        f, J = _residual(robot, q, kind, goal, fid)
        norm = float(np.linalg.norm(f))
        errors.append(norm)
        if norm <= tol:
            k, reason = j, CONVERGED
            break
        if np.linalg.norm(J.T @ f) <= stationary * np.linalg.norm(J) * norm:
            k, reason = j, STATIONARY_POINT
            break
        if j < budget:
            q = integrate(robot, q, alpha * _step(J, f, mu))
    position_error, rotation_error = _measure(robot, q, kind, goal, fid)
    return IKResult(
        success=reason == CONVERGED,
        q=q,
        position_error=position_error,
        rotation_error=rotation_error,
        iterations=k,
        restarts=0,
        reason=reason,
        time_s=time.perf_counter() - t_start,
        kind=kind,
        backend="textbook",
        errors=np.array(errors),
    )


# ---------------------------------------------------------------------------------------------------------
# §4.2 trajectory tracking
# ---------------------------------------------------------------------------------------------------------


def _tracking_terms(
    robot: Robot, q: Any, target: Any, frame: str | int, velocity: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(e, J_local, Ad(M⁻¹M*) v*, M*⁻¹M) at q."""
    q = _validate.configuration(robot, q)
    if isinstance(target, (str, int)) and not isinstance(target, bool):
        _target(target)  # raises: the target comes before the frame
    Ms = _validate.homogeneous_matrix(target, "target")
    fid = robot.frame_id(frame)
    vs = np.zeros(6) if velocity is None else _validate.vector(velocity, 6, "velocity")
    M = tbk.frame_placement(robot, q, fid)
    X = tbs.compose(tbs.se3_inverse(Ms), M)
    J = tbk.frame_jacobian(robot, q, fid, "local")
    return tbs.log6(X), J, tbs.adjoint(tbs.se3_inverse(X)) @ vs, X


def error_rate(
    robot: Robot, q: Any, v: Any, target: Any, frame: str | int, *, velocity: Any = None
) -> np.ndarray:
    """ė (6,) of the tracking error e = log6(M*(t)⁻¹ M(q(t))) (§4.2), exactly.

    With X = M*⁻¹M: X⁻¹Ẋ = J_local(q) q̇ − Ad(X⁻¹) v*, so ė = Jlog6(X) (J_local q̇ − Ad(M⁻¹M*) v*). The
    printed "ė = v − v* = J q̇ − v*" is its value at e = 0 only (X = I), and only with both twists in local
    axes.

    Args:
        q: configuration (nq,); v: joint velocity q̇ (nv,).
        target: the desired pose M*(t) (``pin.SE3`` or 4×4); frame: frame name or index.
        velocity: its twist v*(t) = (M*⁻¹ Ṁ*)^∨ (6,) [m/s; rad/s], in the desired frame's own (local) axes
            (as ``robokit.ik.FrameTask``'s ``velocity``); ``None`` for a still target.
    """
    v = _validate.tangent(robot, v, "v")
    _, J, transported, X = _tracking_terms(robot, q, target, frame, velocity)
    return tbs.jlog6(X) @ (J @ v - transported)


def tracking_velocity(
    robot: Robot, q: Any, target: Any, frame: str | int, *, gain: float, velocity: Any = None
) -> np.ndarray:
    """q̇ (nv,) of the tracking law of §4.2, corrected: the minimum-norm solution of (4.2.1),
    min_q̇ ½‖ė + λe‖², i.e. q̇ = J_local⁺ (Ad(M⁻¹M*) v* − λ e).

    With ė from :func:`error_rate`, ė + λe = Jlog6(X)(J q̇ − Ad(X⁻¹)v*) + λe, and Jlog6(X) e = e (the log is
    its own direction), so ė = −λe exactly when J q̇ = Ad(X⁻¹) v* − λ e: the error decays as e(t) =
    e^{−λt} e(0) whenever J_local has full row rank. Two corrections of the print: b = v* − λe, not v* + λe
    (with the printed sign ė = +λe: the error grows as e^{λt}), and v*, the desired twist in the desired
    frame's axes, is moved to the current frame's axes by Ad(M⁻¹M*).

    Args:
        q: configuration (nq,).
        target: desired pose M*(t); frame: frame name or index.
        gain: λ > 0 [1/s].
        velocity: desired twist v*(t) (6,) in its local axes, ``None`` for a still target (see
            :func:`error_rate`).
    """
    lam = _validate.scalar(gain, "gain", positive=True)
    e, J, transported, _ = _tracking_terms(robot, q, target, frame, velocity)
    return np.asarray(np.linalg.pinv(J) @ (transported - lam * e))


# ---------------------------------------------------------------------------------------------------------
# §4.3 redundancy: weighted and strict hierarchies
# ---------------------------------------------------------------------------------------------------------


def _task(A: Any, b: Any, n: int | None, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A task (A (m, n), b (m,)) validated: finite, 2-D A, matching b, n columns when ``n`` is given."""
    arr = _validate._as_float_array(A, f"{name}: A")
    if arr.ndim != 2 or (n is not None and arr.shape[1] != n):
        cols = n if n is not None else (arr.shape[-1] if arr.ndim else 1)
        raise DimensionError(f"{name}: A", (arr.shape[0] if arr.ndim else 1, cols), arr.shape)
    _validate.check_finite(arr, f"{name}: A")
    return arr, _validate.vector(b, arr.shape[0], f"{name}: b")


def _levels(levels: Sequence[tuple[Any, Any]], name: str) -> list[tuple[np.ndarray, np.ndarray]]:
    if isinstance(levels, (str, bytes)) or not isinstance(levels, Sequence) or not levels:
        raise InvalidArgument(f"{name}: expected a non-empty sequence of (A, b) pairs, received {levels!r}")
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for i, level in enumerate(levels):
        if not isinstance(level, (tuple, list)) or len(level) != 2:
            raise InvalidArgument(f"{name}[{i}]: expected an (A, b) pair, received {type(level).__name__}")
        out.append(_task(level[0], level[1], out[0][0].shape[1] if out else None, f"{name}[{i}]"))
    return out


def _result(
    tasks: list[tuple[np.ndarray, np.ndarray]],
    x: np.ndarray,
    ranks: Sequence[int],
    condition: float,
    statuses: Sequence[str],
    method: str,
) -> HierarchyResult:
    ok = bool(np.all(np.isfinite(x)))
    if not ok:
        x = np.zeros_like(x)
    residuals = np.array([float(np.linalg.norm(A @ x - b)) for A, b in tasks])
    reason = "" if ok else "non-finite solution"
    return HierarchyResult(x, residuals, tuple(ranks), condition, tuple(statuses), ok, reason, method)


def solve_weighted(terms: Sequence[tuple[Any, Any]], weights: Sequence[float]) -> HierarchyResult:
    """The relaxed hierarchy of §4.3.1: x = argmin_x Σᵢ αᵢ ‖Aᵢ x − bᵢ‖² (n,), same call as
    :func:`robokit.ik.hierarchy.solve_weighted` (which adds an ε‖x‖² regularisation, 1e-9 by default).

    The print writes ‖Aᵢx + bᵢ‖; the sign here is that of §4.2 and §4.3.2 (‖Ax − b‖). Solved as one stacked
    least-squares problem [√αᵢ Aᵢ] x = [√αᵢ bᵢ] by the SVD (``numpy.linalg.lstsq``, minimum norm), which
    stays accurate for any ratio αᵢ/αⱼ; the normal equations (Σ αᵢAᵢᵀAᵢ) x = Σ αᵢAᵢᵀbᵢ lose digits as
    their condition number (reported as ``condition``) grows like α₁/α₂ (see the §4.3.1 erratum, and
    [Golub, Van Loan 2013], §5.3). As α₁/α₂ → ∞ the solution tends to :func:`solve_strict`'s, at a distance
    O(α₂/α₁).

    Args:
        terms: tasks (Aᵢ (mᵢ, n), bᵢ (mᵢ,)); weights: αᵢ > 0, one per task.

    Raises:
        InvalidArgument: empty terms, a weight that is not positive, or not one weight per task.
        DimensionError, NonFiniteInput: bad matrices.
    """
    tasks = _levels(terms, "terms")
    if isinstance(weights, (str, bytes)) or len(weights) != len(tasks):
        raise InvalidArgument(f"weights: expected {len(tasks)} positive weights, received {weights!r}")
    alphas = [_validate.scalar(w, f"weights[{i}]", positive=True) for i, w in enumerate(weights)]
    A = np.vstack([math.sqrt(a) * Ai for a, (Ai, _) in zip(alphas, tasks, strict=True)])
    b = np.concatenate([math.sqrt(a) * bi for a, (_, bi) in zip(alphas, tasks, strict=True)])
    x = np.asarray(np.linalg.lstsq(A, b, rcond=None)[0])
    s = np.linalg.svd(A, compute_uv=False)  # H = AᵀA: cond(H) = (σ_max/σ_min)² of the stacked A
    n = A.shape[1]
    condition = float((s[0] / s[-1]) ** 2) if s.size == n and s[-1] > 0.0 else math.inf
    ranks = [int(np.linalg.matrix_rank(Ai)) if Ai.size else 0 for Ai, _ in tasks]
    return _result(tasks, x, ranks, condition, ["solved"] * len(tasks), "weighted")


def _pinv(M: np.ndarray, scale: float, tolerance: float = RANK_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """(M⁺, the singular values kept) by the SVD, singular values below tolerance·scale treated as 0
    (scale: ‖A‖₂ of the task before projection)."""
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    keep = s > tolerance * scale
    return np.asarray((Vt[keep].T / s[keep]) @ U[:, keep].T), s[keep]


def _norm2(A: np.ndarray) -> float:
    return float(np.linalg.norm(A, 2)) if A.size else 0.0


def prioritized(A1: Any, b1: Any, A2: Any, b2: Any) -> np.ndarray:
    """The notes' two-level formula of §4.3.2 for (A₁, b₁) ≫ (A₂, b₂), right as printed:

        x* = A₁⁺b₁ + (I − A₁⁺A₁) Ã₂⁺ b̃₂,  Ã₂ = A₂(I − A₁⁺A₁),  b̃₂ = b₂ − A₂A₁⁺b₁

    ([Nakamura, Hanafusa, Yoshikawa 1987]). x* minimises ‖A₂x − b₂‖ over the minimisers of ‖A₁x − b₁‖ (the
    set {A₁x = b₁} when it is not empty), and is the one of least norm. y = Ã₂⁺b̃₂ is the minimum-norm
    least-squares solution of Ã₂y = b̃₂ (the print's "⇔" holds only when that system is solvable, and then y
    is one solution among y + ker Ã₂). The factor (I − A₁⁺A₁) in front of Ã₂⁺ is redundant (Ã₂⁺ already maps
    into ker A₁) and kept as printed. The pseudo-inverses cut singular values below
    :data:`RANK_TOLERANCE`·‖Aᵢ‖₂ (the projection leaves rounding-level ones that must not be inverted). For
    any number of levels, and a :class:`HierarchyResult`, see :func:`solve_strict` (the same x* for two).

    Args:
        A1 (m₁, n), b1 (m₁,), A2 (m₂, n), b2 (m₂,).

    Raises:
        DimensionError, NonFiniteInput: bad shapes or values.
    """
    (A1, b1), (A2, b2) = _levels([(A1, b1), (A2, b2)], "tasks")
    A1p, _ = _pinv(A1, _norm2(A1))
    P1 = np.eye(A1.shape[1]) - A1p @ A1
    x1 = A1p @ b1
    return np.asarray(x1 + P1 @ _pinv(A2 @ P1, _norm2(A2))[0] @ (b2 - A2 @ x1))


def solve_strict(
    levels: Sequence[tuple[Any, Any]], *, rank_tolerance: float = RANK_TOLERANCE
) -> HierarchyResult:
    """The strict hierarchy of §4.3.2 for any number of levels (A₁, b₁) ≫ … ≫ (A_N, b_N), same call as
    :func:`robokit.ik.hierarchy.solve_strict` (which adds a ``damping`` option). Recursively
    ([Siciliano, Slotine 1991]):

        x₀ = 0, P₀ = I;  Ãₖ = Aₖ Pₖ₋₁,  xₖ = xₖ₋₁ + Ãₖ⁺ (bₖ − Aₖ xₖ₋₁),  Pₖ = Pₖ₋₁ − Ãₖ⁺ Ãₖ,

    Pₖ the orthogonal projector onto ker A₁ ∩ … ∩ ker Aₖ. Level k minimises ‖Aₖx − bₖ‖ over the minimisers of
    the levels above; for N = 2 this is :func:`prioritized`'s x*. Once the levels above use up every degree
    of freedom (Pₖ = 0) the levels below change nothing: the rank cut ``rank_tolerance``·‖Aₖ‖₂ keeps the
    rounding left in Ãₖ from being inverted. ``qdot`` of the result is x_N (n,).

    Args:
        levels: the pairs (Aₖ (mₖ, n), bₖ (mₖ,)), highest priority first.
        rank_tolerance: the relative rank cut, in (0, 1) (default :data:`RANK_TOLERANCE`).

    Raises:
        InvalidArgument: empty ``levels``, a rank tolerance outside (0, 1). DimensionError, NonFiniteInput:
        bad matrices.
    """
    tasks = _levels(levels, "levels")
    tol = _validate.scalar(rank_tolerance, "rank_tolerance", positive=True)
    if tol >= 1.0:
        raise InvalidArgument(f"rank_tolerance: expected a number in (0, 1), received {tol}")
    n = tasks[0][0].shape[1]
    x, P = np.zeros(n), np.eye(n)
    free, condition = n, 1.0
    ranks: list[int] = []
    statuses: list[str] = []
    for A, b in tasks:
        if A.shape[0] == 0 or free == 0:
            ranks.append(0)
            statuses.append("empty" if A.shape[0] == 0 else "no_freedom")
            continue
        At = A @ P
        Atp, kept = _pinv(At, _norm2(A), tol)
        x = x + Atp @ (b - A @ x)
        P = P - Atp @ At
        if kept.size:
            condition = max(condition, float(kept[0] / kept[-1]))
        free -= kept.size
        ranks.append(int(kept.size))
        statuses.append("solved")
    return _result(tasks, x, ranks, condition, statuses, "strict")
