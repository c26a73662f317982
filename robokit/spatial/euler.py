"""Euler angles roll-pitch-yaw: R = R_Z(α) R_Y(β) R_X(γ) (§2.3.1), Pinocchio's ZYX convention.

``rpy = (γ, β, α) = (roll, pitch, yaw)`` [rad]: roll about x first, then pitch about y, then yaw about z, all
about the fixed axes of {A}. :func:`matrix_to_rpy` returns the pitch in [−π/2, π/2] and the roll and yaw in
(−π, π] for every rotation: ``atan2`` gives −π where an entry is −0.0 (``[[0, −1, 0], [−1, 0, 0], [0, 0, −1]]``)
or a tiny negative number, and that −π is returned as π (the same angle).

Gimbal lock. At |β| = π/2 only α − γ (β = π/2) or α + γ (β = −π/2) is defined; the printed inverse formulas
of §2.3.1 divide r21, r11, r32, r33 by cos β, which is 0 there. When cos β = √(r11² + r21²) is at rounding
level (below :data:`GIMBAL_LOCK_TOLERANCE`, 1e-14) the convention is roll γ = 0, and the whole rotation about
the vertical goes into the yaw, α = atan2(−r12, r22). Near (not at) the lock Pinocchio's ``matrixToRpy`` is
used as is: it reconstructs R to rounding error even at β = π/2 − 1e-12, where forcing γ = 0 could only
reproduce R to about cos β.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import GIMBAL_LOCK_TOLERANCE, half_open_angle

__all__ = ["matrix_to_rpy", "rpy_to_matrix"]


def rpy_to_matrix(rpy: Any) -> np.ndarray:
    """The rotation R_Z(α) R_Y(β) R_X(γ) (3, 3) (§2.3.1) of ``rpy = (roll γ, pitch β, yaw α)`` [rad]."""
    return pin.rpy.rpyToMatrix(_validate.vector(rpy, 3, "rpy"))


def matrix_to_rpy(R: Any, *, project: bool = False) -> np.ndarray:
    """The angles (roll γ, pitch β, yaw α) [rad] of a rotation ``R`` (3, 3), inverse of :func:`rpy_to_matrix`.

    Pitch β ∈ [−π/2, π/2], roll γ and yaw α ∈ (−π, π]; at gimbal lock roll γ = 0 (see the module docstring).
    ``project=True`` replaces a matrix that is not quite a rotation by the nearest one instead of raising
    ``NotARotation``. Returns (3,).
    """
    R = _validate.rotation(R, project=project)
    roll, pitch, yaw = pin.rpy.matrixToRpy(R).tolist()
    if math.hypot(R[0, 0], R[1, 0]) < GIMBAL_LOCK_TOLERANCE:
        roll, yaw = 0.0, math.atan2(-R[0, 1], R[1, 1])
    return np.array([half_open_angle(roll), pitch, half_open_angle(yaw)])
