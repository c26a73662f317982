"""Distances on SO(3) (§2.5) and SE(3) (§2.6.3) built on the logarithm map."""

from __future__ import annotations

import math
from typing import Any

import pinocchio as pin

from robokit import _validate
from robokit.spatial.exp_log import as_se3

__all__ = ["pose_distance", "rotation_distance"]


def rotation_distance(R1: Any, R2: Any, *, project: bool = False) -> float:
    """d(R1, R2) = ‖log3(R1ᵀ R2)‖ ∈ [0, π] [rad] (§2.5): the angle of the rotation from R1 to R2.

    A bi-invariant metric: d(A R1 B, A R2 B) = d(R1, R2) for all rotations A, B.
    """
    R1 = _validate.rotation(R1, "R1", project=project)
    R2 = _validate.rotation(R2, "R2", project=project)
    w = pin.log3(R1.T @ R2)
    return math.sqrt(float(w @ w))


def pose_distance(M1: Any, M2: Any, *, project: bool = False) -> float:
    """d(M1, M2) = ‖log6(M1⁻¹ M2)‖ (§2.6.3), mixing [m] and [rad] with unit weights.

    Symmetric and zero only for M1 = M2; left-invariant, d(A M1, A M2) = d(M1, M2) (not right-invariant).
    """
    nu = pin.log6(as_se3(M1, "M1", project=project).actInv(as_se3(M2, "M2", project=project))).vector
    return math.sqrt(float(nu @ nu))
