"""Checks and conventions shared by the fast path (``robokit.spatial``) and the textbook path.

Plain numpy (no Pinocchio call), so that ``robokit.textbook.spatial`` can use it too. The array checks
themselves (shapes, finiteness, SO(3) membership, numbers) are those of :mod:`robokit._validate`; this module
only adds what Chapter 2 needs on top: angles (named ``angle`` by default), unit axes and quaternions, 4×4
homogeneous matrices with the ``project`` pass-through, point sets, and the canonical quaternion sign.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from robokit import _validate
from robokit.errors import DimensionError, InvalidConfiguration

#: Tolerance on |‖q‖ − 1| (quaternions) and |‖k‖ − 1| (rotation axes) without ``normalize=True``.
UNIT_TOLERANCE = 1e-6
#: Below this value of cos β = √(r11² + r21²) the Euler angles are at gimbal lock (§2.3.1): a rounding-level
#: threshold, since the convention γ = 0 can only reproduce R to about cos β.
GIMBAL_LOCK_TOLERANCE = 1e-14
#: Largest accepted rotation angle ‖w‖ [rad] of a rotation vector: beyond it the angle modulo 2π has lost
#: its significant digits (and ‖w‖² overflows past 1e154).
MAX_ROTATION_ANGLE = 1e8
#: Tolerance on ‖W + Wᵀ‖_F / max(1, ‖W‖_F) for a matrix to be accepted as skew-symmetric.
SKEW_TOLERANCE = 1e-9
#: Axis returned for the identity rotation, whose axis is undefined (angle 0).
DEFAULT_AXIS = (1.0, 0.0, 0.0)


class AxisAngle(NamedTuple):
    """A rotation as a unit axis ``k`` (3,) and an angle θ [rad] in [0, π] (§2.3.2)."""

    axis: np.ndarray
    angle: float


def scalar(x: Any, name: str = "angle") -> float:
    """``x`` as a finite Python float (:func:`robokit._validate.scalar`, named ``angle`` by default): a 0-d
    array is accepted, another shape raises DimensionError; a bool or a string raises InvalidArgument."""
    return _validate.scalar(x, name)


def unit_vector(x: Any, size: int, name: str, normalize: bool) -> np.ndarray:
    """``x`` as a finite vector of norm 1; rescaled when ``normalize`` is true, otherwise checked.

    Raises :class:`InvalidConfiguration` if |‖x‖ − 1| > :data:`UNIT_TOLERANCE` (and ``normalize`` is false) or
    if ‖x‖ = 0. A vector within the tolerance is rescaled anyway, so that the result is exactly unit.
    """
    arr = _validate.vector(x, size, name)
    scale = float(np.max(np.abs(arr)))  # scale first: ‖x‖² overflows past 1e154 and underflows below 1e-154
    if scale == 0.0:
        raise InvalidConfiguration(f"{name}: expected a unit vector, received the zero vector (no direction)")
    scaled = arr / scale
    r = math.sqrt(float(scaled @ scaled))  # in [1, √size]
    norm = scale * r  # may round to inf for huge inputs: only used in the message below
    if not normalize and abs(norm - 1.0) > UNIT_TOLERANCE:
        raise InvalidConfiguration(
            f"{name}: expected a unit vector, received norm {norm:.9g} (tolerance {UNIT_TOLERANCE:g}); "
            "pass normalize=True to rescale it"
        )
    return scaled / r


def rotation_vector(x: Any, size: int, name: str) -> np.ndarray:
    """``x`` as a finite vector (3,) — or twist (6,), whose last three entries are the rotation — whose angle
    ‖w‖ is at most :data:`MAX_ROTATION_ANGLE`; raises :class:`InvalidConfiguration` beyond."""
    arr = _validate.vector(x, size, name)
    largest = max(map(abs, arr[size - 3 :].tolist()))  # plain floats: a numpy reduction costs µs here
    if largest > MAX_ROTATION_ANGLE:
        raise InvalidConfiguration(
            f"{name}: rotation angle too large (max |w_i| = {largest:.3g} rad > {MAX_ROTATION_ANGLE:g} rad): "
            "reduce it modulo 2π first"
        )
    return arr


#: ``M`` as a checked 4×4 homogeneous matrix (the one SE(3) check lives in :mod:`robokit._validate`).
pose_matrix = _validate.homogeneous_matrix


def points(x: Any, name: str = "points") -> np.ndarray:
    """``x`` as finite points: one point of shape (3,) or N points of shape (N, 3)."""
    arr = x if type(x) is np.ndarray and x.dtype == np.float64 else _validate._as_float_array(x, name)
    if arr.ndim == 1:
        return _validate.vector(arr, 3, name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise DimensionError(name, (-1, 3), arr.shape)  # -1: any number of points
    _validate.check_finite(arr, name)
    return arr


def skew_defect(W: np.ndarray) -> float:
    """‖W + Wᵀ‖_F / max(1, ‖W‖_F): zero exactly for the matrices of so(3) (§2.4)."""
    return float(np.linalg.norm(W + W.T)) / max(1.0, float(np.linalg.norm(W)))


def canonical_quaternion(q: np.ndarray) -> np.ndarray:
    """The representative of ±q (x, y, z, w) with w > 0; if w = 0, the first non-zero of x, y, z is positive.

    ``q`` and ``-q`` give the same rotation (the double cover of SO(3) by the unit quaternions, §2.3.2); this
    picks one of the two. Modifies and returns ``q``.
    """
    w = q[3]
    if w < 0.0 or (
        w == 0.0 and (q[0] < 0.0 or (q[0] == 0.0 and (q[1] < 0.0 or (q[1] == 0.0 and q[2] < 0.0))))
    ):
        np.negative(q, out=q)
    return q


def half_open_angle(angle: float) -> float:
    """An angle [rad] from ``atan2`` (in [−π, π]) in the half-open range (−π, π] that the Euler angles promise.

    ``atan2(y, x)`` returns −π when x < 0 and y is −0.0, or a negative y too small to move the result off −π
    (y = −1e-16); −π and π name the same rotation, and the range keeps π.
    """
    return math.pi if angle <= -math.pi else angle
