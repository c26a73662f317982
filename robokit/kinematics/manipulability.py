"""Yoshikawa's manipulability measure of a frame [Yoshikawa 1985], from the Jacobian of §3.2.2.

For the rows J_p(q) ∈ ℝ^{m×nv} of the frame Jacobian J(q) that a task uses (the m = 3 linear rows, the 3
angular rows, or all 6),

    w(q) = √det(J_p J_pᵀ) = σ₁ σ₂ ⋯ σ_m          (m ≤ nv; σᵢ the singular values of J_p),

the volume (up to a constant) of the velocity ellipsoid {J_p v : ‖v‖ ≤ 1}; w = 0 exactly where J_p loses
rank, at a singular configuration. When the rows outnumber the joints (m > nv: the translation of a planar 2R
arm, whose 3 rows span a plane at most) det(J_p J_pᵀ) is always 0; w is then the product of the nv singular
values, √det(J_pᵀ J_p), the area (volume) of the ellipsoid within the subspace it spans — for the planar 2R
arm of links l₁, l₂, w = l₁ l₂ |sin q₂|.

The product of singular values is computed by an SVD, never as the square root of a determinant: near a
singularity the determinant of the Gram matrix is a difference of nearly equal numbers, and rounds to a tiny
negative number whose root is NaN. The measure depends on the reference of the Jacobian only through a
rotation of its rows for ``"local"`` and ``"local_world_aligned"`` (the same w); ``"world"`` moves the linear
rows to the velocity of the point at the world origin, a different quantity.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import MANIPULABILITY_PARTS, REFERENCE_FRAMES, reference_frame
from robokit._validate import configuration

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["MANIPULABILITY_PARTS", "manipulability"]


_compute_frame_jacobian = pin.computeFrameJacobian
_singular_values = np.linalg.svd


def manipulability(
    robot: Robot,
    q: Any,
    frame: str | int,
    *,
    part: str = "translation",
    reference: str | pin.ReferenceFrame = "local_world_aligned",
) -> float:
    """w(q) = √det(J_p J_pᵀ) of ``frame`` at ``q`` [Yoshikawa 1985]: ≥ 0, 0 at a singularity.

    Args:
        robot: the robot.
        q: configuration, shape ``(nq,)``.
        frame: frame name or index.
        part: the rows of J (§3.2.2) measured: ``"translation"`` (linear velocity of the frame's origin,
            w in m^m), ``"rotation"`` (angular velocity) or ``"full"`` (all six).
        reference: the Jacobian's reference, as :func:`robokit.kinematics.frame_jacobian`;
            ``"local_world_aligned"`` (default) and ``"local"`` give the same w.

    Returns:
        The product of the min(m, nv) singular values of J_p (module docstring): √det(J_p J_pᵀ) when
        m ≤ nv, √det(J_pᵀ J_p) otherwise; a float, never NaN.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q. FrameNotFound: unknown frame.
        InvalidArgument: unknown part or reference.
    """
    rows = MANIPULABILITY_PARTS[_validate.choice(part, tuple(MANIPULABILITY_PARTS), "part")]
    try:
        rf = REFERENCE_FRAMES[reference]
    except (KeyError, TypeError):
        rf = reference_frame(reference)
    q = configuration(robot, q)
    J = _compute_frame_jacobian(robot.model, robot.data, q, robot.frame_id(frame), rf)[rows]
    if J.shape[1] == 0:  # no joint: the frame cannot move
        return 0.0
    return float(np.prod(_singular_values(J, compute_uv=False)))
