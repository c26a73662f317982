"""Tasks of §4.3: small objects that give the linear velocity-level equation A q̇ = b at a configuration q.

A task owns an error e(q) ∈ ℝᵐ that it wants at zero and follows the error correction profile of §4.2,
ė = −λ e (λ = ``gain`` [1/s]). With ė = A q̇ − (what the target's own motion contributes), this is the pair

    A = ∂e/∂q ∈ ℝ^{m×nv}      (derivative on the manifold: e(q ⊕ δ) = e(q) + A δ + o(‖δ‖), δ ∈ ℝ^nv)
    b = −λ e(q) + f ∈ ℝᵐ      (f: feed-forward of a moving target, zero for a fixed one)

which the solvers of :mod:`robokit.ik.hierarchy` combine (§4.3.1 weighted, §4.3.2 strict, hierarchical QP).
The notes write the tasks (A₁, b₁) ≫ (A₂, b₂) and ask for A x = b; §4.3.1 prints ‖A x + b‖, which is the
same problem with b negated (robokit uses A x = b throughout).

Tasks (motion vectors are [linear; angular], Pinocchio order):

- :class:`FrameTask`        pose of a frame: e = log₆(M*⁻¹ M(q)) ∈ ℝ⁶ in the frame's LOCAL axes,
                            A = Jlog₆(M*⁻¹M) · ᶠJ(q).
- :class:`PositionTask`     origin of a frame: e = p(q) − p* ∈ ℝ³ (world axes), A = rows 0:3 of the
                            LOCAL_WORLD_ALIGNED Jacobian.
- :class:`OrientationTask`  rotation of a frame: e = log₃(R*ᵀ R(q)) ∈ ℝ³ (frame axes),
                            A = Jlog₃(R*ᵀR) · rows 3:6 of ᶠJ(q).
- :class:`PostureTask`      configuration: e = q ⊖ q* = ``pin.difference(q*, q)`` ∈ ℝ^nv,
                            A = ∂(q ⊖ q*)/∂q (``pin.dDifference``, the identity on vector-space joints).
- :class:`ComTask`          centre of mass: e = c(q) − c* ∈ ℝ³ (world), A = J_c(q) (``pin.jacobianCenterOfMass``).
- :class:`JointLimitTask`   joint-limit avoidance: pushes the joints that entered a margin back out of it.

Every task validates its own numbers when built (shapes, finiteness, gain > 0: :class:`InvalidArgument`,
:class:`DimensionError`, :class:`NonFiniteInput`, :class:`NotARotation`) and its robot-dependent inputs when
evaluated (frame names through ``robot.frame_id``: :class:`FrameNotFound`; posture size against nq).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit._validate import configuration, rotation, scalar, se3, vector
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "ComTask",
    "FrameTask",
    "JointLimitTask",
    "OrientationTask",
    "PositionTask",
    "PostureTask",
    "Task",
    "TaskTerms",
    "limited_coordinates",
]

#: Limits whose magnitude reaches this value are "unbounded" (hand-built models carry ±DBL_MAX).
_UNBOUNDED = 1e10


class TaskTerms(NamedTuple):
    """The velocity-level equation A q̇ = b of a task at one configuration."""

    A: np.ndarray  #: (m, nv)
    b: np.ndarray  #: (m,)


def _frozen_array(x: np.ndarray) -> np.ndarray:
    out = np.array(x, dtype=float)
    out.setflags(write=False)
    return out


def _gain(value: Any) -> float:
    return scalar(value, "gain", positive=True)


def _frame_name(frame: Any) -> str | int:
    if isinstance(frame, bool) or not isinstance(frame, (str, int, np.integer)):
        raise InvalidArgument(f"frame: expected a frame name (str) or index (int), received {frame!r}")
    return frame if isinstance(frame, str) else int(frame)


def _optional_vector(x: Any, size: int, name: str) -> np.ndarray | None:
    return None if x is None else _frozen_array(vector(x, size, name))


class Task(abc.ABC):
    """A task: an error e(q) driven to zero at the rate ė = −gain · e (§4.2), written A q̇ = b (§4.3).

    Subclasses implement :meth:`_evaluate` on an already-validated configuration; the public methods
    validate q once (shape, finiteness, unit quaternions) and run the kinematics once.
    """

    gain: float

    @abc.abstractmethod
    def _evaluate(self, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(e (m,), ∂e/∂q (m, nv), feed-forward (m,) or None) at the validated configuration ``q``."""

    def compute(self, robot: Robot, q: Any) -> TaskTerms:
        """(A, b) at ``q``: A = ∂e/∂q ``(m, nv)``, b = −gain · e + feed-forward ``(m,)``.

        Raises:
            DimensionError, NonFiniteInput, InvalidConfiguration: bad q. FrameNotFound: unknown frame.
        """
        e, A, ff = self._evaluate(robot, configuration(robot, q))
        b = -self.gain * e
        if ff is not None:
            b = b + ff
        return TaskTerms(A, b)

    def error(self, robot: Robot, q: Any) -> np.ndarray:
        """The task error e(q) ``(m,)`` (for reports; see the class for its units)."""
        return self._evaluate(robot, configuration(robot, q))[0]

    def jacobian(self, robot: Robot, q: Any) -> np.ndarray:
        """A = ∂e/∂q on the manifold, ``(m, nv)``."""
        return self._evaluate(robot, configuration(robot, q))[1]


def _placement_and_local_jacobian(robot: Robot, q: np.ndarray, fid: int) -> tuple[pin.SE3, np.ndarray]:
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, q)  # forward kinematics + data.J in one pass
    oMf = pin.updateFramePlacement(model, data, fid)
    return oMf, pin.getFrameJacobian(model, data, fid, pin.LOCAL)


@dataclass(frozen=True, eq=False)
class FrameTask(Task):
    """Pose of ``frame`` at ``target``: e = log₆(M*⁻¹ M(q)) ∈ ℝ⁶ [m; rad], in the frame's LOCAL axes.

    A = Jlog₆(M*⁻¹M) · ᶠJ(q). With a moving target of twist v* (``velocity``, in the target's own axes, as
    ``robokit.ik.tracking`` gives it), E = M*⁻¹M moves as E⁻¹Ė = ν − Ad(E⁻¹) v*, so the feed-forward is
    f = Jlog₆(E) Ad(E⁻¹) v* and A q̇ = b makes ė = −gain · e exactly (to first order in dt).

    Args:
        frame: frame name or index.
        target: desired placement M* (``pin.SE3`` or 4×4 homogeneous matrix).
        gain: λ > 0 [1/s].
        velocity: v* ``(6,)`` [m/s; rad/s] in the target's axes, or None for a fixed target.
    """

    frame: str | int
    target: pin.SE3
    gain: float = 1.0
    velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", _frame_name(self.frame))
        object.__setattr__(self, "target", pin.SE3(se3(self.target, "target")))  # a copy: no aliasing
        object.__setattr__(self, "gain", _gain(self.gain))
        object.__setattr__(self, "velocity", _optional_vector(self.velocity, 6, "velocity"))

    def _evaluate(self, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        oMf, J = _placement_and_local_jacobian(robot, q, robot.frame_id(self.frame))
        E = self.target.actInv(oMf)  # M*⁻¹ M
        Jlog = pin.Jlog6(E)
        ff = None if self.velocity is None else Jlog @ (E.inverse().action @ self.velocity)
        return pin.log6(E).vector, Jlog @ J, ff


@dataclass(frozen=True, eq=False)
class PositionTask(Task):
    """Origin of ``frame`` at ``target``: e = p(q) − p* ∈ ℝ³ [m], world axes.

    A = rows 0:3 of the LOCAL_WORLD_ALIGNED Jacobian (ṗ = A q̇); a moving target adds f = ṗ*.

    Args:
        frame: frame name or index.
        target: p* ``(3,)`` [m] in the world frame.
        gain: λ > 0 [1/s].
        velocity: ṗ* ``(3,)`` [m/s] (world), or None.
    """

    frame: str | int
    target: np.ndarray
    gain: float = 1.0
    velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", _frame_name(self.frame))
        object.__setattr__(self, "target", _frozen_array(vector(self.target, 3, "target")))
        object.__setattr__(self, "gain", _gain(self.gain))
        object.__setattr__(self, "velocity", _optional_vector(self.velocity, 3, "velocity"))

    def _evaluate(self, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        oMf, J = _placement_and_local_jacobian(robot, q, robot.frame_id(self.frame))
        return oMf.translation - self.target, oMf.rotation @ J[:3], self.velocity


@dataclass(frozen=True, eq=False)
class OrientationTask(Task):
    """Rotation of ``frame`` at ``target``: e = log₃(R*ᵀ R(q)) ∈ ℝ³ [rad], in the frame's axes.

    A = Jlog₃(E) · rows 3:6 of ᶠJ(q), E = R*ᵀR. A target turning at ω* (``angular_velocity``, in the
    target's axes) moves E as Eᵀ Ė = [ω − Eᵀω*]ₓ, hence the feed-forward f = Jlog₃(E) Eᵀ ω*.

    Args:
        frame: frame name or index.
        target: R* (3×3 rotation matrix).
        gain: λ > 0 [1/s].
        angular_velocity: ω* ``(3,)`` [rad/s] in the target's axes, or None.
    """

    frame: str | int
    target: np.ndarray
    gain: float = 1.0
    angular_velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", _frame_name(self.frame))
        object.__setattr__(self, "target", _frozen_array(rotation(self.target, "target")))
        object.__setattr__(self, "gain", _gain(self.gain))
        object.__setattr__(
            self, "angular_velocity", _optional_vector(self.angular_velocity, 3, "angular_velocity")
        )

    def _evaluate(self, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        oMf, J = _placement_and_local_jacobian(robot, q, robot.frame_id(self.frame))
        E = self.target.T @ oMf.rotation
        Jlog = pin.Jlog3(E)
        ff = None if self.angular_velocity is None else Jlog @ (E.T @ self.angular_velocity)
        return pin.log3(E), Jlog @ J[3:], ff


@dataclass(frozen=True, eq=False)
class PostureTask(Task):
    """Configuration at ``target``: e = q ⊖ q* = ``pin.difference(model, q*, q)`` ∈ ℝ^nv [rad or m].

    A = ∂(q ⊖ q*)/∂q = ``pin.dDifference(model, q*, q, ARG1)`` (nv × nv): the identity for vector-space
    joints, the inverse right Jacobian of the exponential for quaternion / unit-complex joints.

    Args:
        target: q* ``(nq,)``, checked against the robot (shape, finite, unit quaternions) when evaluated.
        gain: λ > 0 [1/s].
    """

    target: np.ndarray
    gain: float = 1.0

    def __post_init__(self) -> None:
        arr = np.asarray(self.target)
        if arr.ndim != 1:
            raise InvalidArgument(
                f"target: expected a configuration vector (nq,), received shape {arr.shape}"
            )
        object.__setattr__(self, "target", _frozen_array(vector(arr, arr.shape[0], "target")))
        object.__setattr__(self, "gain", _gain(self.gain))

    def _evaluate(self, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        target = configuration(robot, self.target, "target")
        model = robot.model
        e = pin.difference(model, target, q)
        return e, pin.dDifference(model, target, q, pin.ARG1), None


@dataclass(frozen=True, eq=False)
class ComTask(Task):
    """Centre of mass at ``target``: e = c(q) − c* ∈ ℝ³ [m], world frame; A = J_c(q), ċ = J_c q̇.

    Args:
        target: c* ``(3,)`` [m].
        gain: λ > 0 [1/s].
        velocity: ċ* ``(3,)`` [m/s], or None.
    """

    target: np.ndarray
    gain: float = 1.0
    velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", _frozen_array(vector(self.target, 3, "target")))
        object.__setattr__(self, "gain", _gain(self.gain))
        object.__setattr__(self, "velocity", _optional_vector(self.velocity, 3, "velocity"))

    def _evaluate(self, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        Jc = pin.jacobianCenterOfMass(robot.model, robot.data, q)  # also leaves c(q) in data.com[0]
        return robot.data.com[0] - self.target, Jc, self.velocity


def limited_coordinates(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The coordinates that have position limits: (idx_q, idx_v, lower, upper), each ``(n_lim,)``.

    These are the coordinates of joints with nq == nv (revolute, prismatic, ...) whose two limits are finite
    and below 1e10 in magnitude; on them q ⊕ δ = q + δ. Continuous joints (cos/sin), free-flyers and
    spherical joints have no position limits.
    """
    model = robot.model
    iq: list[int] = []
    iv: list[int] = []
    lo_all, hi_all = model.lowerPositionLimit, model.upperPositionLimit
    for joint in model.joints[1:]:
        if joint.nq != joint.nv:
            continue
        for k in range(joint.nq):
            lo, hi = lo_all[joint.idx_q + k], hi_all[joint.idx_q + k]
            if np.isfinite(lo) and np.isfinite(hi) and abs(lo) < _UNBOUNDED and abs(hi) < _UNBOUNDED:
                iq.append(joint.idx_q + k)
                iv.append(joint.idx_v + k)
    idx_q, idx_v = np.array(iq, dtype=int), np.array(iv, dtype=int)
    return idx_q, idx_v, lo_all[idx_q].copy(), hi_all[idx_q].copy()


@dataclass(frozen=True, eq=False)
class JointLimitTask(Task):
    """Joint-limit avoidance: joints that entered a ``margin`` near a limit are pushed back out of it.

    Law. For every limited coordinate i (see :func:`limited_coordinates`) with range [lᵢ, uᵢ], let
    mᵢ = min(margin, (uᵢ − lᵢ)/2) and the safe interval Sᵢ = [lᵢ + mᵢ, uᵢ − mᵢ]. The error is the distance
    out of it,

        eᵢ(q) = qᵢ − clip(qᵢ, lᵢ + mᵢ, uᵢ − mᵢ)       (0 inside Sᵢ, < 0 near lᵢ, > 0 near uᵢ) [rad or m],

    so A = ∂e/∂q has a 1 at (i, idx_vᵢ) for the coordinates outside Sᵢ and is zero elsewhere (a zero row with
    b = 0 is the empty equation 0 = 0: inactive coordinates leave q̇ free). Then A q̇ = −gain · e gives
    ėᵢ = −gain · eᵢ: a joint inside the margin returns to the safe interval exponentially; outside the
    margin the task says nothing. It is a velocity-level task, not a guarantee: put it at the top of a
    strict hierarchy, or use the position-limit bounds of :func:`robokit.ik.hierarchy.hierarchical_qp`,
    which are hard inequalities. The row count (n_lim) does not depend on q.

    Args:
        margin: width of the avoidance zone inside each limit [rad or m], > 0.
        gain: λ > 0 [1/s].
    """

    margin: float = 0.1
    gain: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "margin", scalar(self.margin, "margin", positive=True))
        object.__setattr__(self, "gain", _gain(self.gain))

    def safe_interval(self, robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(idx_q, idx_v, lᵢ + mᵢ, uᵢ − mᵢ) of the limited coordinates, each ``(n_lim,)``."""
        iq, iv, lo, hi = limited_coordinates(robot)
        m = np.minimum(self.margin, 0.5 * (hi - lo))
        return iq, iv, lo + m, hi - m

    def _evaluate(self, robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        iq, iv, lo, hi = self.safe_interval(robot)
        qi = q[iq]
        e = qi - np.clip(qi, lo, hi)
        A = np.zeros((iq.size, robot.nv))
        active = np.flatnonzero(e != 0.0)
        A[active, iv[active]] = 1.0
        return e, A, None
