"""Bounds on the joint velocity of one step (§4.2, §4.3): the position limits over Δt and the velocity limits.

For a step q ⊕ Δt q̇ from q, the coordinates with position limits (:func:`robokit.ik.limits.limited_coordinates`,
where q ⊕ Δt q̇ = q + Δt q̇) need (lower − q)/Δt ≤ q̇ ≤ (upper − q)/Δt, and a velocity limit adds |q̇| ≤ v̄.
:func:`robokit.ik.track` and :func:`robokit.ik.hierarchical_qp` use these bounds, defined here once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from robokit._validate import configuration, flag, scalar
from robokit.ik.limits import limited_coordinates, velocity_limits

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["StepBounds", "velocity_bounds"]


class StepBounds:
    """The bounds l ≤ q̇ ≤ u ``(nv,)`` of one step, prepared once per robot and evaluated at each (q, Δt).

    Attributes:
        iq, iv: configuration and velocity indices of the position-limited coordinates; lower, upper: their
            limits. vmax: the velocity bounds ``(nv,)`` (inf where none), or None.
        bounded: whether any bound exists at all (else every step is unbounded).

    Args:
        robot: the robot.
        velocity_limit: None (none), a number > 0 (every coordinate), ``(nv,)`` values > 0 (inf allowed) or
            ``"model"`` (``robot.model.velocityLimit``, where it is neither 0 nor ±DBL_MAX), see
            :func:`robokit.ik.limits.velocity_limits`.
        position_limits: include the position limits.

    Raises:
        InvalidArgument: a velocity limit ≤ 0 or an unknown string. DimensionError: not (nv,).
    """

    def __init__(self, robot: Robot, velocity_limit: Any = None, *, position_limits: bool = True) -> None:
        self.nv = robot.nv
        if flag(position_limits, "position_limits"):
            self.iq, self.iv, self.lower, self.upper = limited_coordinates(robot)
        else:
            self.iq = self.iv = np.zeros(0, dtype=int)
            self.lower = self.upper = np.zeros(0)
        self.vmax = None if velocity_limit is None else velocity_limits(robot, velocity_limit)
        self.bounded = self.iv.size > 0 or (self.vmax is not None and bool(np.isfinite(self.vmax).any()))

    def __call__(self, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(l, u) ``(nv,)`` [rad/s or m/s] at the valid configuration ``q`` for the step ``dt`` > 0 [s], ±inf
        where unbounded. Where q is already outside its limits by more than v̄·Δt, both bounds are set to ±v̄
        (back towards the range at full speed) so the box is never empty."""
        lower, upper = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        lower[self.iv] = (self.lower - q[self.iq]) / dt
        upper[self.iv] = (self.upper - q[self.iq]) / dt
        vmax = self.vmax
        if vmax is not None:
            below, above = lower > vmax, upper < -vmax  # far outside the range already
            lower = np.maximum(lower, -vmax)
            upper = np.minimum(upper, vmax)
            lower[below] = upper[below] = vmax[below]
            lower[above] = upper[above] = -vmax[above]
        return lower, upper

    def names(self, robot: Robot) -> list[str]:
        """The name of the coordinate behind each velocity index ``(nv,)``: the joint's, with ``[k]`` for
        joints of several coordinates."""
        model = robot.model
        names = [""] * model.nv
        for joint, name in zip(model.joints[1:], model.names[1:], strict=True):
            for k in range(joint.nv):
                names[joint.idx_v + k] = name if joint.nv == 1 else f"{name}[{k}]"
        return names


def velocity_bounds(
    robot: Robot,
    q: Any,
    dt: float,
    *,
    velocity_limit: Any = None,
    position_limits: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds l ≤ q̇ ≤ u ``(nv,)`` [rad/s or m/s] for one step of ``dt`` [s] from ``q`` (±inf where unbounded).

    Position limits (coordinates of :func:`robokit.ik.limits.limited_coordinates`, where q ⊕ dt q̇ =
    q + dt q̇): (lower − q)/dt ≤ q̇ ≤ (upper − q)/dt. Velocity limits: |q̇| ≤ v_max. Where q is already
    outside its limits by more than v_max·dt, both bounds are set to ±v_max (back towards the range at full
    speed) so the box is never empty.

    Args:
        velocity_limit: None (none), a number > 0 (every joint), ``(nv,)`` values > 0 (inf allowed), or
            ``"model"`` for ``robot.model.velocityLimit`` (where it is 0 or ±DBL_MAX: no bound).
        position_limits: include the position limits.

    Raises:
        InvalidArgument: dt ≤ 0, a velocity limit ≤ 0 or an unknown string. DimensionError: wrong size.
    """
    q = configuration(robot, q)
    step_dt = scalar(dt, "dt", positive=True)
    return StepBounds(robot, velocity_limit, position_limits=position_limits)(q, step_dt)
