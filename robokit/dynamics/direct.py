"""Direct (forward) dynamics (§5.2): q̈ = ForwardDynamics(q, q̇, τ, f), the articulated-body algorithm (ABA,
[Featherstone 1983]).

    q̈ = M(q)⁻¹ (τ + Σ_k J_kᵀ(q) f_k − C(q, q̇) q̇ − G(q))

ABA never forms M: three passes over the tree (velocities; articulated-body inertias and bias forces from the
leaves; accelerations from the root), O(n) — against O(n³) for the naive route of forming M and solving,
:func:`robokit.textbook.dynamics.forward_dynamics_naive`. The numpy version of the three passes is
:func:`robokit.textbook.dynamics.forward_dynamics` (same name, same arguments). Without contacts; contact
models plug in through ``simulate(..., acceleration=...)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import reference_frame
from robokit._validate import all_finite, configuration, tangent
from robokit.dynamics.equations_of_motion import raise_singular, unsupported
from robokit.dynamics.forces import Forces, in_joint_frames, resolve

if TYPE_CHECKING:
    from robokit.robot import Robot

_aba = pin.aba


def forward_dynamics(
    robot: Robot, q: Any, v: Any, tau: Any, *, forces: Forces | None = None, reference: Any = "local"
) -> np.ndarray:
    """q̈ = M⁻¹(τ + Σ Jᵀ f − C q̇ − G): the acceleration that the torques ``tau`` and forces produce (ABA).

    Gravity: uses ``robot.model.gravity`` (default [0, 0, −9.81] m/s²; set it with
    ``robokit.load(..., gravity=…)`` or ``robot.model.gravity``).

    Args:
        robot: the robot.
        q: configuration ``(nq,)``.
        v: velocity q̇ ``(nv,)``.
        tau: joint torques τ ``(nv,)`` [N·m or N] (a free-flyer's first six are usually 0: it is unactuated).
        forces: external forces on links, ``{frame: pin.Force or (6,) [f; τ]}`` (see
            :mod:`robokit.dynamics.forces`); ``None`` for none.
        reference: frame the forces are expressed in: ``"local"``, ``"world"``, ``"local_world_aligned"``.

    Returns:
        q̈ ``(nv,)`` (for a free-flyer, the derivative of its body twist coordinates).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q, v, τ or force. FrameNotFound: a force on
        an unknown frame. InvalidArgument: bad ``forces`` or ``reference``. SingularMassMatrix: some degree
        of freedom moves no mass and has no armature.
    """
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    tau = tangent(robot, tau, "tau")
    try:
        if forces is None:
            if type(reference) is not str or reference != "local":
                reference_frame(reference)  # a bad reference is an error even without forces
            a = _aba(robot.model, robot.data, q, v, tau)
        else:
            fext = in_joint_frames(robot, q, resolve(robot, forces), reference_frame(reference))
            a = _aba(robot.model, robot.data, q, v, tau, fext)
    except RuntimeError as exc:
        raise unsupported(exc) from exc
    if not all_finite(a):  # finite inputs, so M(q) is singular
        raise_singular(robot, q)
    return a
