"""Kinematic Jacobian of §3.2.2: J(q) ∈ ℝ^{6×nv} such that the twist of a frame is ν_f = J(q) v.

Rows are [linear; angular]. Joint j contributes the columns of its motion subspace Sⱼ (§3.1.2), expressed
in the frame where the twist is wanted — the notes print J = [S₁ … Sₙ], which only holds once every Sⱼ has
been transported into one common frame by the adjoint of the joint placements:

    LOCAL:                ᶠJ = [ Ad(ᶠMⱼ) Sⱼ ]_{j ∈ chain(f)}       (twist of f in f's own axes)
    WORLD:                ⁰J = Ad(⁰M_f) ᶠJ                          (spatial twist, at the world origin)
    LOCAL_WORLD_ALIGNED:  blockdiag(⁰R_f, ⁰R_f) ᶠJ                  (velocity of f's origin, world axes)

Columns of joints that are not ancestors of f are zero. The reference is a string of
:data:`REFERENCE_FRAMES` (or a ``pin.ReferenceFrame``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import REFERENCE_FRAMES, reference_frame
from robokit._validate import configuration, tangent

if TYPE_CHECKING:
    from robokit.robot import Robot

_compute_frame_jacobian = pin.computeFrameJacobian
_forward_kinematics = pin.forwardKinematics
_get_frame_velocity = pin.getFrameVelocity


def frame_jacobian(
    robot: Robot, q: Any, frame: str | int, reference: str | pin.ReferenceFrame = "local"
) -> np.ndarray:
    """J(q) of the frame ``frame`` (§3.2.2), shape ``(6, nv)``, rows [linear [m/s]; angular [rad/s]].

    Args:
        robot: the robot.
        q: configuration, shape ``(nq,)``.
        frame: frame name or index.
        reference: ``"local"`` (frame axes, the default), ``"world"`` or ``"local_world_aligned"``.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q. FrameNotFound: unknown frame.
        InvalidArgument: unknown reference.
    """
    try:
        rf = REFERENCE_FRAMES[reference]
    except (KeyError, TypeError):
        rf = reference_frame(reference)
    q = configuration(robot, q)
    return _compute_frame_jacobian(robot.model, robot.data, q, robot.frame_id(frame), rf)


def frame_velocity(
    robot: Robot, q: Any, v: Any, frame: str | int, reference: str | pin.ReferenceFrame = "local"
) -> pin.Motion:
    """Twist ν_f = J(q) v of the frame ``frame`` (§3.2.2) as a ``pin.Motion`` [linear [m/s]; angular [rad/s]].

    Args:
        robot: the robot.
        q: configuration, shape ``(nq,)``.
        v: joint velocity (tangent vector), shape ``(nv,)``.
        frame: frame name or index.
        reference: ``"local"``, ``"world"`` or ``"local_world_aligned"``, as in :func:`frame_jacobian`.

    Also leaves the joint velocities in ``robot.data.v``.
    """
    try:
        rf = REFERENCE_FRAMES[reference]
    except (KeyError, TypeError):
        rf = reference_frame(reference)
    q = configuration(robot, q)
    v = tangent(robot, v)
    fid = robot.frame_id(frame)
    model, data = robot.model, robot.data
    _forward_kinematics(model, data, q, v)
    return _get_frame_velocity(model, data, fid, rf)
