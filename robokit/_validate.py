"""The one place that checks inputs: shapes, finiteness, rotations, configurations.

Public robokit functions validate once at their boundary with these helpers and then call Pinocchio raw.
The checks on configurations are deliberately lean (one shape test, one finiteness test, Pinocchio's own
``isNormalized`` only where the model has quaternion or unit-complex joints): a Panda forward kinematics costs
about half a microsecond, and the validation must not cost more.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit.errors import DimensionError, InvalidConfiguration, NonFiniteInput, NotARotation

if TYPE_CHECKING:
    from robokit.robot import Robot

#: Tolerance on ‖RᵀR − I‖_F and |det R − 1| below which a matrix is accepted as a rotation.
ROTATION_TOLERANCE = 1e-6
#: Tolerance on the norm of quaternions (and unit complex numbers) inside configurations.
NORMALIZATION_TOLERANCE = 1e-8


def _as_float_array(x: Any, name: str) -> np.ndarray:
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidConfiguration(
            f"{name}: expected an array of numbers, received {type(x).__name__}: {exc}"
        ) from exc


def _raise_non_finite(x: np.ndarray, name: str) -> None:
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise NonFiniteInput(f"{name}: non-finite values at indices {bad.tolist()}: {x.ravel()[bad].tolist()}")


def check_finite(x: np.ndarray, name: str) -> None:
    """Raise :class:`NonFiniteInput` if ``x`` holds NaN or ±inf (one cheap reduction, exact fallback)."""
    if not math.isfinite(sum(x.ravel().tolist())):
        _raise_non_finite(x, name)  # the sum may also overflow on huge finite values: then nothing is raised


def vector(x: Any, size: int, name: str = "x") -> np.ndarray:
    """``x`` as a finite float64 vector of shape ``(size,)``."""
    arr = x if type(x) is np.ndarray and x.dtype == np.float64 else _as_float_array(x, name)
    if arr.shape != (size,):
        raise DimensionError(name, (size,), arr.shape)
    check_finite(arr, name)
    return arr


def matrix(x: Any, shape: tuple[int, int], name: str = "M") -> np.ndarray:
    """``x`` as a finite float64 array of the given shape."""
    arr = x if type(x) is np.ndarray and x.dtype == np.float64 else _as_float_array(x, name)
    if arr.shape != shape:
        raise DimensionError(name, shape, arr.shape)
    check_finite(arr, name)
    return arr


def project_to_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation closest to ``R`` in Frobenius norm (polar decomposition by SVD, det forced to +1)."""
    U, _, Vt = np.linalg.svd(R)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0])
    return U @ D @ Vt


def rotation(R: Any, name: str = "R", *, project: bool = False, tol: float = ROTATION_TOLERANCE) -> np.ndarray:
    """``R`` as a rotation matrix of SO(3) (§2.2.3, eq. 2.2.1: RRᵀ = I and det R = +1).

    With ``project=True`` a finite 3×3 matrix is replaced by the nearest rotation instead of being rejected
    (useful for matrices that drifted numerically). Otherwise a matrix whose defect exceeds ``tol`` raises
    :class:`~robokit.errors.NotARotation` with the measured defect.
    """
    arr = matrix(R, (3, 3), name)
    if project:
        return project_to_rotation(arr)
    defect = float(np.linalg.norm(arr.T @ arr - np.eye(3)))
    det = float(np.linalg.det(arr))
    if defect > tol or abs(det - 1.0) > tol:
        what = "a reflection (det −1)" if det < 0 else "not orthonormal"
        raise NotARotation(
            f"{name} is not a rotation matrix: {what}; ‖RᵀR − I‖_F = {defect:.3g}, det R = {det:.6g} "
            f"(tolerance {tol:g}); pass project=True to use the nearest rotation",
            defect,
            det,
        )
    return arr


def se3(M: Any, name: str = "M") -> pin.SE3:
    """``M`` as a ``pin.SE3``: a ``pin.SE3`` is returned as is, a 4×4 homogeneous matrix is checked."""
    if isinstance(M, pin.SE3):
        return M
    arr = matrix(M, (4, 4), name)
    if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0]):
        raise InvalidConfiguration(f"{name}: the last row of a homogeneous matrix must be [0 0 0 1], got {arr[3]}")
    return pin.SE3(rotation(arr[:3, :3], f"{name}[:3, :3]"), arr[:3, 3].copy())


def configuration(robot: Robot, q: Any, name: str = "q") -> np.ndarray:
    """``q`` as a valid configuration of ``robot``: shape ``(nq,)``, finite, unit quaternions.

    Raises :class:`DimensionError`, :class:`NonFiniteInput` or :class:`InvalidConfiguration` with the
    expected and received values. This is the hot-path check of every public kinematics function.
    """
    if type(q) is not np.ndarray:
        q = _as_float_array(q, name)
    if q.shape != robot.q_shape:
        raise DimensionError(name, robot.q_shape, q.shape)
    if not math.isfinite(sum(q.tolist())):
        _raise_non_finite(q, name)
    if robot.has_normalized_joints and not pin.isNormalized(robot.model, q, NORMALIZATION_TOLERANCE):
        raise InvalidConfiguration(
            f"{name}: the quaternion / unit-complex components are not normalised "
            f"(tolerance {NORMALIZATION_TOLERANCE:g}); use pinocchio.normalize(robot.model, q) first"
        )
    return q


def tangent(robot: Robot, v: Any, name: str = "v") -> np.ndarray:
    """``v`` as a finite tangent vector (velocity, acceleration, torque) of shape ``(nv,)``."""
    if type(v) is not np.ndarray:
        v = _as_float_array(v, name)
    if v.shape != robot.v_shape:
        raise DimensionError(name, robot.v_shape, v.shape)
    if not math.isfinite(sum(v.tolist())):
        _raise_non_finite(v, name)
    return v
