"""Inverse dynamics (§5.2): τ = InverseDynamics(q, q̇, q̈, f), the recursive Newton–Euler algorithm (RNEA,
[Luh, Walker, Paul 1980]).

    τ = M(q) q̈ + C(q, q̇) q̇ + G(q) − Σ_k J_kᵀ(q) f_k

RNEA evaluates this at one instant in two passes over the kinematic tree, O(n): forward, each body's
velocity and acceleration from its parent's and its joint's; backward, each body's Newton–Euler force
(§5.1) from its children's, projected on its joint's motion subspace. The numpy version of the two passes
is :func:`robokit.textbook.dynamics.inverse_dynamics` (same name, same arguments).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import reference_frame
from robokit._validate import configuration, tangent
from robokit.dynamics.forces import Forces, in_joint_frames, resolve

if TYPE_CHECKING:
    from robokit.robot import Robot

_rnea = pin.rnea


def inverse_dynamics(
    robot: Robot, q: Any, v: Any, a: Any, *, forces: Forces | None = None, reference: Any = "local"
) -> np.ndarray:
    """τ = M(q) q̈ + C(q, q̇) q̇ + G(q) − Σ Jᵀ f: the joint torques that produce the acceleration ``a``.

    Gravity: uses ``robot.model.gravity`` (default [0, 0, −9.81] m/s²; set it with
    ``robokit.load(..., gravity=…)`` or ``robot.model.gravity``).

    Args:
        robot: the robot.
        q: configuration ``(nq,)``.
        v: velocity q̇ ``(nv,)``.
        a: acceleration q̈ ``(nv,)``.
        forces: external forces on links, ``{frame: pin.Force or (6,) [f; τ]}`` (see
            :mod:`robokit.dynamics.forces`); ``None`` for none.
        reference: frame the forces are expressed in: ``"local"``, ``"world"``, ``"local_world_aligned"``.

    Returns:
        τ ``(nv,)`` [N·m or N] (for a free-flyer, its first six entries are the wrench the base would need).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q, v, a or force. FrameNotFound: a force on
        an unknown frame. InvalidArgument: bad ``forces`` or ``reference``.
    """
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    a = tangent(robot, a, "a")
    if forces is None:
        if type(reference) is not str or reference != "local":
            reference_frame(reference)  # a bad reference is an error even without forces
        return _rnea(robot.model, robot.data, q, v, a)
    fext = in_joint_frames(robot, q, resolve(robot, forces), reference_frame(reference))
    return _rnea(robot.model, robot.data, q, v, a, fext)
