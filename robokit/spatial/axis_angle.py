"""Axis-angle: the rotation of angle θ about a unit axis k (§2.3.2), i.e. exp3(θ k) (§2.5)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import DEFAULT_AXIS, AxisAngle, scalar, unit_vector

__all__ = ["AxisAngle", "axis_angle_to_matrix", "matrix_to_axis_angle"]


def axis_angle_to_matrix(axis: Any, angle: Any, *, normalize: bool = False) -> np.ndarray:
    """The rotation (3, 3) of ``angle`` θ [rad] about the unit ``axis`` k (3,) (§2.3.2).

    Raises :class:`~robokit.errors.InvalidConfiguration` if |‖k‖ − 1| > 1e-6, unless ``normalize=True``.
    """
    return pin.AngleAxis(scalar(angle), unit_vector(axis, 3, "axis", normalize)).matrix()


def matrix_to_axis_angle(R: Any, *, project: bool = False) -> AxisAngle:
    """The axis k (3,) and angle θ ∈ [0, π] [rad] of a rotation ``R`` (§2.3.2): R = exp3(θ k).

    At θ = 0 the axis is undefined and :data:`~robokit._conventions.DEFAULT_AXIS` = [1, 0, 0] is returned;
    at θ = π both k and −k are valid. Computed from Pinocchio's ``log3``, accurate near 0 and near π.
    """
    w = pin.log3(_validate.rotation(R, project=project))
    angle = math.sqrt(float(w @ w))
    if angle == 0.0:
        return AxisAngle(np.array(DEFAULT_AXIS), 0.0)
    return AxisAngle(w / angle, min(angle, math.pi))  # ‖w‖ may exceed π by an ulp
