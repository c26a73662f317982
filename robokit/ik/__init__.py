"""Chapter 4 — inverse kinematics (§4): solving for a pose, tracking a motion, and ordering tasks.

- :func:`solve`  q with ⁰M_frame(q) = M* (§4.1): a full pose, a position or an orientation, per-axis weights;
  damped least squares / Levenberg–Marquardt on the SE(3) log error, steps on the manifold, joint limits held
  in every iterate, seeded restarts, budgets; an :class:`IKResult` that claims success only when the
  tolerances and the limits hold.
- :func:`track`  closed-loop IK along an SE(3) trajectory (§4.2): q̇ from the :class:`FrameTask` of the moving
  target, its velocity as feed-forward and the error correction ė = −λe (:class:`TrackingOptions`);
  :func:`straight_line` and :func:`circle` make trajectories (:mod:`robokit.ik.trajectory`).
- Tasks (§4.3) — :class:`FrameTask`, :class:`PositionTask`, :class:`OrientationTask`, :class:`PostureTask`,
  :class:`ComTask`, :class:`JointLimitTask` — hold the only definition of each error e(q) and its Jacobian,
  evaluated on a :class:`Configuration` (the kinematics computed once), and give (A, b) with A q̇ = b;
  :func:`weighted` (§4.3.1), :func:`strict` (§4.3.2, null-space projection, any number of levels) and
  :func:`hierarchical_qp` (level by level with ProxSuite, with joint position and velocity limits) combine
  them; :func:`priority_demonstration` measures the argument of §4.3.1.

The same formulas in numpy, as the notes print them once corrected, are in :mod:`robokit.textbook.ik`.
"""

from robokit.ik.configuration import Configuration
from robokit.ik.hierarchy import HierarchyResult, hierarchical_qp, step, strict, weighted
from robokit.ik.priority import PriorityDemonstration, priority_demonstration
from robokit.ik.solver import IKOptions, IKResult, solve
from robokit.ik.tasks import (
    ComTask,
    FrameTask,
    JointLimitTask,
    OrientationTask,
    PositionTask,
    PostureTask,
    Task,
    TaskTerms,
)
from robokit.ik.tracking import TrackingOptions, TrackingResult, track
from robokit.ik.trajectory import Circle, SE3Trajectory, StraightLine, circle, straight_line

__all__ = [
    "Circle",
    "ComTask",
    "Configuration",
    "FrameTask",
    "HierarchyResult",
    "IKOptions",
    "IKResult",
    "JointLimitTask",
    "OrientationTask",
    "PositionTask",
    "PostureTask",
    "PriorityDemonstration",
    "SE3Trajectory",
    "StraightLine",
    "Task",
    "TaskTerms",
    "TrackingOptions",
    "TrackingResult",
    "circle",
    "hierarchical_qp",
    "priority_demonstration",
    "solve",
    "step",
    "straight_line",
    "strict",
    "track",
    "weighted",
]
