"""Chapter 2 — position and orientation: rotations, their representations, exp/log on SO(3) and SE(3).

The fast path: each function validates its inputs once (:mod:`robokit._validate`) and then calls Pinocchio.
``robokit.textbook.spatial`` has the same names and signatures, written in numpy from the notes' formulas.

Conventions (fixed here, once, for the whole package):

- **Quaternions** are stored as (x, y, z, w) = (ε1, ε2, ε3, ε4) of §2.3.2: vector part first, scalar last.
  That is the order of Pinocchio's ``Quaternion.coeffs()``, of a free-flyer configuration ``q[3:7]`` and of
  XYZQUAT (but *not* of the four-scalar constructor ``pin.Quaternion(w, x, y, z)``).
  :func:`matrix_to_quat` returns the representative with w ≥ 0.
- **Euler angles** are rpy = (roll γ, pitch β, yaw α), R = R_Z(α) R_Y(β) R_X(γ) (§2.3.1, Pinocchio's ZYX);
  at gimbal lock the roll is 0 (see :mod:`robokit.spatial.euler`).
- **Twists** are [v; w] = [linear; angular] (6,), the order of Pinocchio's ``Motion``; the SE(3) Jacobians and
  :func:`adjoint` act on this order.
- **SE(3)** arguments may be ``pin.SE3`` or 4×4 homogeneous matrices; SE(3)-valued results are ``pin.SE3``
  (except :func:`homogeneous`, which builds the 4×4 matrix).
- Every function that takes a rotation matrix has ``project: bool = False``: with ``True`` a matrix that is
  not quite a rotation is replaced by the nearest one instead of raising ``NotARotation``.

Modules: ``skew`` (hat map, R_X/R_Y/R_Z), ``euler`` (rpy), ``quaternion``, ``axis_angle``, ``exp_log``
(exp3/log3/exp6/log6 and their Jacobians), ``homogeneous`` (SE(3) as 4×4 matrices, adjoint), ``distance``.
"""

from robokit._conventions import AxisAngle
from robokit.spatial.axis_angle import axis_angle_to_matrix, matrix_to_axis_angle
from robokit.spatial.distance import pose_distance, rotation_distance
from robokit.spatial.euler import matrix_to_rpy, rpy_to_matrix
from robokit.spatial.exp_log import exp3, exp6, jexp3, jexp6, jlog3, jlog6, log3, log6
from robokit.spatial.homogeneous import act, adjoint, compose, homogeneous, se3_inverse
from robokit.spatial.quaternion import matrix_to_quat, quat_to_matrix
from robokit.spatial.skew import rot_x, rot_y, rot_z, skew, unskew

__all__ = [
    "AxisAngle",
    "act",
    "adjoint",
    "axis_angle_to_matrix",
    "compose",
    "exp3",
    "exp6",
    "homogeneous",
    "jexp3",
    "jexp6",
    "jlog3",
    "jlog6",
    "log3",
    "log6",
    "matrix_to_axis_angle",
    "matrix_to_quat",
    "matrix_to_rpy",
    "pose_distance",
    "quat_to_matrix",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_distance",
    "rpy_to_matrix",
    "se3_inverse",
    "skew",
    "unskew",
]
