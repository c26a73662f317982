"""The argument of §4.3.1, measured: weights do not prioritise, a strict hierarchy does.

Two conflicting tasks on the Panda (fingers locked): level 1 keeps the hand where it is (a
:class:`~robokit.ik.tasks.PositionTask` on ``panda_hand``), level 2 pulls the arm towards a posture q*
whose hand is far away (a :class:`~robokit.ik.tasks.PostureTask`; the default q* even puts joint 6 beyond
its lower limit). From the same q₀, the closed loop q ← q ⊕ dt q̇ runs with q̇ from

- :func:`~robokit.ik.hierarchy.weighted` for several ratios α₁/α₂: the hand drifts away and settles where
  the two weighted gradients balance, at a distance that shrinks only like α₂/α₁;
- :func:`~robokit.ik.hierarchy.strict`: the hand stays (error at the level of the Euler step), but nothing
  stops joint 6 from crossing its limit;
- :func:`~robokit.ik.hierarchy.hierarchical_qp`: the hand stays and the joint limits hold.

A second measurement, at q₀ only, sweeps α₁/α₂ from 1 to 10¹⁶: cond(H) grows like α₁/α₂, the weighted
solution approaches the strict one like α₂/α₁ (lstsq) — until, solved by the normal equations as a QP
solver would, rounding takes over (about cond(H) · 10⁻¹⁶) and the error grows again: the "numerically
unstable problem" of §4.3.1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from robokit._validate import configuration, scalar, vector
from robokit.errors import InvalidArgument
from robokit.ik import hierarchy
from robokit.ik.limits import limited_coordinates
from robokit.ik.tasks import PositionTask, PostureTask
from robokit.kinematics import frame_placement
from robokit.robot import PANDA_FINGERS

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["PANDA_FINGERS", "PriorityDemonstration", "default_posture", "priority_demonstration"]

#: The finger joints locked in the Chapter 4 Panda (nv = 7).

#: Offsets from the Panda's q₀ of the default far posture [rad]; joint 6 is then sent to q₆ = −1 rad,
#: beyond its lower limit (−0.0175 rad).
_PANDA_OFFSETS = np.array([1.2, 0.5, -0.8, 0.6, 0.9, 0.0, 0.7])
_PANDA_JOINT6 = -1.0


@dataclass(frozen=True)
class PriorityDemonstration:
    """The runs of :func:`priority_demonstration` (T + 1 samples, R weighted runs, S sweep points).

    Attributes:
        robot_name, frame: the robot and the frame of the top task.
        target: p* ``(3,)`` [m] the top task keeps (the frame's position at q₀).
        posture: q* ``(nq,)`` of the second task.
        t: times ``(T+1,)`` [s].
        ratios: α₁/α₂ of the weighted runs ``(R,)``.
        q_weighted, q_strict, q_hqp: configurations ``(R, T+1, nq)``, ``(T+1, nq)``, ``(T+1, nq)``.
        top_error_weighted, top_error_strict, top_error_hqp: ‖p(q) − p*‖ [m], ``(R, T+1)`` / ``(T+1,)``.
        posture_error_weighted, posture_error_strict, posture_error_hqp: ‖q ⊖ q*‖ [rad], same shapes.
        limit_violation_weighted, limit_violation_strict, limit_violation_hqp: the largest distance of a
            joint beyond its position limit (0 when all hold) [rad], same shapes.
        sweep_ratios: α₁/α₂ of the conditioning sweep at q₀ ``(S,)``.
        sweep_condition: cond(H), H = α₁A₁ᵀA₁ + α₂A₂ᵀA₂ + εI ``(S,)``.
        sweep_deviation_lstsq, sweep_deviation_normal: ‖q̇_weighted − q̇_strict‖ / ‖q̇_strict‖ ``(S,)`` with
            the weighted problem solved by SVD least squares / by the normal equations (Cholesky of H).
        sweep_top_residual: ‖A₁q̇ − b₁‖ of the weighted (lstsq) solution [m/s] ``(S,)``.
    """

    robot_name: str
    frame: str
    target: np.ndarray
    posture: np.ndarray
    t: np.ndarray
    ratios: np.ndarray
    q_weighted: np.ndarray
    q_strict: np.ndarray
    q_hqp: np.ndarray
    top_error_weighted: np.ndarray
    top_error_strict: np.ndarray
    top_error_hqp: np.ndarray
    posture_error_weighted: np.ndarray
    posture_error_strict: np.ndarray
    posture_error_hqp: np.ndarray
    limit_violation_weighted: np.ndarray
    limit_violation_strict: np.ndarray
    limit_violation_hqp: np.ndarray
    sweep_ratios: np.ndarray
    sweep_condition: np.ndarray
    sweep_deviation_lstsq: np.ndarray
    sweep_deviation_normal: np.ndarray
    sweep_top_residual: np.ndarray


def default_posture(robot: Robot) -> np.ndarray:
    """The default far posture of the demonstration for the Panda with locked fingers ``(7,)`` [rad].

    Raises:
        InvalidArgument: a robot other than the Panda with locked fingers (give your own posture then).
    """
    arm = [f"panda_joint{i}" for i in range(1, 8)]
    if list(robot.model.names[1:]) != arm:
        raise InvalidArgument(
            f"default_posture: defined for the Panda with locked fingers (joints {', '.join(arm)}), received "
            f"{robot.name!r} with joints {list(robot.model.names[1:])}; pass a posture of your own"
        )
    q = np.clip(robot.q0 + _PANDA_OFFSETS, robot.lower_limits + 0.2, robot.upper_limits - 0.2)
    q[5] = _PANDA_JOINT6
    return q


def priority_demonstration(
    robot: Robot | None = None,
    frame: str | None = None,
    posture: Any = None,
    *,
    q0: Any = None,
    ratios: Sequence[float] = (1.0, 10.0, 100.0, 1000.0),
    dt: float = 0.01,
    duration: float = 3.0,
    top_gain: float = 10.0,
    posture_gain: float = 1.0,
    velocity_limit: Any = "model",
) -> PriorityDemonstration:
    """Run the two-task demonstration of §4.3.1 (see the module docstring) and return every measurement.

    Args:
        robot: defaults to ``robokit.load("panda", locked_joints=PANDA_FINGERS)``.
        frame: frame of the top task (default ``"panda_hand"``, required with another robot).
        posture: q* of the second task (default :func:`default_posture`, required with another robot).
        q0: start configuration (default ``robot.q0``); the top task keeps the frame's position there.
        ratios: the α₁/α₂ of the weighted runs (α₂ = 1), each > 0.
        dt: integration step [s]; duration: simulated time [s].
        top_gain, posture_gain: the gains λ of the two tasks [1/s].
        velocity_limit: the velocity limit of the HQP run (see :func:`robokit.ik.hierarchy.velocity_bounds`).

    Raises:
        InvalidArgument: missing frame / posture for a robot other than the default one, bad numbers.
    """
    if robot is None:
        import robokit

        robot = robokit.load("panda", locked_joints=list(PANDA_FINGERS))
        frame = "panda_hand" if frame is None else frame
        posture = default_posture(robot) if posture is None else posture
    if frame is None or posture is None:
        raise InvalidArgument("frame and posture: both are required when a robot is given")
    start = configuration(robot, robot.q0 if q0 is None else q0, "q0")
    alphas = vector(ratios, int(np.size(ratios)), "ratios")  # real numbers only: no bool, no strings
    if alphas.size == 0 or not np.all(alphas > 0):
        raise InvalidArgument(f"ratios: expected a non-empty list of numbers > 0, received {ratios!r}")
    h = scalar(dt, "dt", positive=True)
    steps = round(scalar(duration, "duration", positive=True) / h)
    if steps < 1:
        raise InvalidArgument(f"duration: expected at least one step of dt = {h}, received {duration}")

    target = frame_placement(robot, start, frame).translation.copy()
    top = PositionTask(target, frame, gain=top_gain)
    second = PostureTask(posture, gain=posture_gain)
    iq, _, lo, hi = limited_coordinates(robot)

    def run(solve: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        qs = np.empty((steps + 1, robot.nq))
        qs[0] = start
        for k in range(steps):
            qs[k + 1] = hierarchy.step(robot, qs[k], solve(qs[k]).qdot, dt=h)
        top_err = np.array([np.linalg.norm(top.error(robot, q)) for q in qs])
        post_err = np.array([np.linalg.norm(second.error(robot, q)) for q in qs])
        viol = np.maximum(0.0, np.max(np.maximum(lo - qs[:, iq], qs[:, iq] - hi), axis=1, initial=0.0))
        return qs, top_err, post_err, viol

    weighted_runs = [
        run(lambda q, a=a: hierarchy.weighted(robot, q, [top, second], [a, 1.0])) for a in alphas
    ]
    strict_run = run(lambda q: hierarchy.strict(robot, q, [top, second]))
    hqp_run = run(
        lambda q: hierarchy.hierarchical_qp(robot, q, [top, second], dt=h, velocity_limit=velocity_limit)
    )

    # conditioning sweep at q0
    terms = [top.compute(robot, start), second.compute(robot, start)]
    x_strict = hierarchy.solve_strict(terms).qdot
    scale = max(float(np.linalg.norm(x_strict)), np.finfo(float).tiny)
    sweep = 10.0 ** np.arange(0, 17, 1.0)
    cond, dev_l, dev_n, top_res = [], [], [], []
    for a in sweep:
        wl = hierarchy.solve_weighted(terms, [a, 1.0], method="lstsq")
        wn = hierarchy.solve_weighted(terms, [a, 1.0], method="normal")
        cond.append(wl.condition)
        dev_l.append(np.linalg.norm(wl.qdot - x_strict) / scale)
        dev_n.append(np.linalg.norm(wn.qdot - x_strict) / scale if wn.success else np.inf)
        top_res.append(wl.residuals[0])

    # per measure (configurations, top error, posture error, limit violation): weighted, strict, HQP
    runs = [
        array
        for i in range(4)
        for array in (np.stack([r[i] for r in weighted_runs]), strict_run[i], hqp_run[i])
    ]
    sweeps = [sweep, np.array(cond), np.array(dev_l), np.array(dev_n), np.array(top_res)]
    head = [robot.name, str(frame), target, np.array(second.target), h * np.arange(steps + 1), alphas.copy()]
    fields: list[Any] = [*head, *runs, *sweeps]  # in the order of PriorityDemonstration's fields
    return PriorityDemonstration(*fields)
