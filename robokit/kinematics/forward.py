"""Direct geometry of §3.2.1: placements of every joint and of any frame.

For a kinematic tree, joint i of parent λ(i) is placed by the product over the chain from the root

    ⁰Mᵢ(q) = ⁰M_λ(i)(q) · ^λ(i)Pᵢ · Kᵢ(qᵢ),   ⁰M₀ = I,

and a frame f fixed on joint j = parent(f) with placement ʲP_f by ⁰M_f = ⁰Mⱼ · ʲP_f. Pinocchio computes the
product (``forwardKinematics``) and the frame placement (``updateFramePlacement``); robokit validates q once
and calls them. The results also stay in ``robot.data`` (``oMi`` for all joints, ``oMf[f]`` for the frame).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pinocchio as pin

from robokit._validate import configuration

if TYPE_CHECKING:
    from robokit.robot import Robot

_forward_kinematics = pin.forwardKinematics
_update_frame_placement = pin.updateFramePlacement


def forward_kinematics(robot: Robot, q: Any) -> list[pin.SE3]:
    """⁰Mᵢ(q) for every joint (§3.2.1), index 0 being the universe (identity).

    Args:
        robot: the robot.
        q: configuration, shape ``(nq,)`` (angles [rad], lengths [m], quaternions (x, y, z, w)).

    Returns:
        ``njoints`` independent ``pin.SE3`` copies: ``result[i]`` is the placement of joint i in the world.
    """
    q = configuration(robot, q)
    data = robot.data
    _forward_kinematics(robot.model, data, q)
    return data.oMi.tolist(True)  # deep copy: without it the elements alias data.oMi


def frame_placement(robot: Robot, q: Any, frame: str | int) -> pin.SE3:
    """⁰M_f(q): the placement of the frame ``frame`` (name or index) in the world (§3.2.1).

    Args:
        robot: the robot.
        q: configuration, shape ``(nq,)``.
        frame: frame name (``"panda_hand"``) or index in ``robot.model.frames``.

    Returns:
        ``pin.SE3`` (a copy; translation [m]).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q. FrameNotFound: unknown frame.
    """
    q = configuration(robot, q)
    fid = robot.frame_id(frame)
    model, data = robot.model, robot.data
    _forward_kinematics(model, data, q)
    return _update_frame_placement(model, data, fid)
