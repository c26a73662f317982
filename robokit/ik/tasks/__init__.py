"""Tasks of §4.3: the one definition of each residual e(q) and its Jacobian ∂e/∂q, on a Configuration.

A task owns an error e(q) ∈ ℝᵐ that it wants at zero and follows the error correction profile of §4.2,
ė = −λ e (λ = ``gain`` [1/s]). With ė = J q̇ − (what the target's own motion contributes), this is the pair

    A = W ∂e/∂q ∈ ℝ^{m×nv}    (derivative on the manifold: e(q ⊕ δ) = e(q) + J δ + o(‖δ‖), δ ∈ ℝ^nv)
    b = W(−λ e(q) + f) ∈ ℝᵐ   (f: feed-forward of a moving target, zero for a fixed one; W = diag(weights))

which :func:`robokit.ik.solve` (λ aside: it minimises ½‖W e‖²), :func:`robokit.ik.track` and the solvers of
:mod:`robokit.ik.hierarchy` consume (§4.3.1 weighted, §4.3.2 strict, hierarchical QP).

Tasks (motion vectors are [linear; angular], Pinocchio order), arguments (target, frame, *, options):

- :class:`FrameTask`        pose of a frame: e = log₆(M*⁻¹ M(q)) (LOCAL), or decoupled when a weight is zero.
- :class:`PositionTask`     origin of a frame: e = p(q) − p* (world axes).
- :class:`OrientationTask`  rotation of a frame: e = log₃(R*ᵀ R(q)) (frame axes).
- :class:`PostureTask`      configuration: e = q ⊖ q* = ``pin.difference(q*, q)``.
- :class:`ComTask`          centre of mass: e = c(q) − c* (world).
- :class:`JointLimitTask`   joint-limit avoidance: pushes the joints that entered a margin back out of it.

Every task validates its own numbers when built (shapes, finiteness, gain > 0, weights ≥ 0:
:class:`InvalidArgument`, :class:`DimensionError`, :class:`NonFiniteInput`, :class:`NotARotation`; a frame
name given where the target goes: :class:`InvalidArgument`) and its robot-dependent inputs when evaluated
(frame names through ``robot.frame_id``: :class:`FrameNotFound`; posture size against nq).
"""

from robokit.ik.limits import limited_coordinates
from robokit.ik.tasks.base import Task, TaskTerms
from robokit.ik.tasks.com import ComTask
from robokit.ik.tasks.frame import FrameTask, OrientationTask, PositionTask
from robokit.ik.tasks.posture import JointLimitTask, PostureTask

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
