"""Conventions and checks that the fast path and the textbook path share (one definition each).

``robokit.textbook`` imports nothing private from the fast modules (``robokit.spatial``, ``robokit.kinematics``,
``robokit.dynamics``, …): what both layers need beyond :mod:`robokit._validate` lives here, in plain numpy
(Pinocchio only for its joint models and ``ReferenceFrame`` enum), and both layers import it.

- Chapter 2: the tolerances, angles (named ``angle`` by default), unit axes and quaternions, rotation vectors,
  the canonical quaternion sign and the (−π, π] range of the Euler angles (:func:`half_open_angle`).
- Chapter 3: the reference frames of a Jacobian or a force (:data:`REFERENCE_FRAMES`, :func:`reference_frame`),
  and a joint and its own configuration qᵢ (:func:`joint_model`, :func:`joint_configuration`: the unit blocks
  of quaternion and unit-complex joints, :data:`UNIT_BLOCKS`).

The array checks themselves (shapes, finiteness, SO(3)/SE(3) membership, numbers, point sets) are those of
:mod:`robokit._validate`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import InvalidArgument, InvalidConfiguration, UnsupportedJoint

if TYPE_CHECKING:
    from robokit.robot import Robot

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


# -- Chapter 3: reference frames, joints ---------------------------------------------------------------------

#: Reference frames accepted by the Jacobians, frame velocities and external forces of both layers.
REFERENCE_FRAMES: dict[str, pin.ReferenceFrame] = {
    "local": pin.LOCAL,
    "world": pin.WORLD,
    "local_world_aligned": pin.LOCAL_WORLD_ALIGNED,
}


def reference_frame(reference: str | pin.ReferenceFrame) -> pin.ReferenceFrame:
    """``reference`` as a ``pin.ReferenceFrame``; raises :class:`InvalidArgument` listing the choices."""
    try:
        return REFERENCE_FRAMES[reference]
    except (KeyError, TypeError):
        pass
    if type(reference) is pin.ReferenceFrame:
        return reference
    raise InvalidArgument(
        f"reference: expected one of {', '.join(map(repr, REFERENCE_FRAMES))} (or a pin.ReferenceFrame), "
        f"received {reference!r}"
    )


#: Coordinates of qᵢ that must form a unit vector, per joint type: (start, stop) slices of qᵢ.
#: Quaternions are stored (x, y, z, w), unit complex numbers (cos θ, sin θ).
UNIT_BLOCKS: dict[str, tuple[tuple[int, int], ...]] = {
    "JointModelFreeFlyer": ((3, 7),),
    "JointModelSpherical": ((0, 4),),
    "JointModelPlanar": ((2, 4),),
    "JointModelRUBX": ((0, 2),),
    "JointModelRUBY": ((0, 2),),
    "JointModelRUBZ": ((0, 2),),
    "JointModelRevoluteUnboundedUnaligned": ((0, 2),),
}


def joint_model(robot: Robot, joint: str | int) -> tuple[int, pin.JointModel]:
    """Index and ``pin.JointModel`` of ``joint`` (name or index); joint 0, the universe, is refused."""
    jid = robot.joint_id(joint)
    if jid == 0:
        raise InvalidArgument(
            "joint 0 is the universe (the fixed world): it has no Kᵢ nor Sᵢ; valid: 1 … "
            f"{robot.model.njoints - 1} or a joint name"
        )
    return jid, robot.model.joints[jid]


def _unit_blocks(jm: pin.JointModel) -> list[tuple[int, int]]:
    kind = jm.shortname()
    if kind == "JointModelComposite":
        blocks, offset = [], 0
        for sub in jm.extract().joints:
            blocks += [(offset + a, offset + b) for a, b in _unit_blocks(sub)]
            offset += sub.nq
        return blocks
    return list(UNIT_BLOCKS.get(kind, ()))


def joint_configuration(jm: pin.JointModel, q_joint: Any, name: str = "q_joint") -> np.ndarray:
    """``q_joint`` checked as a configuration of the joint ``jm``: shape ``(nqᵢ,)``, finite, unit blocks.

    Raises:
        DimensionError, NonFiniteInput: wrong shape, NaN or inf. InvalidArgument: not real numbers.
        InvalidConfiguration: a quaternion or (cos, sin) pair whose norm is not 1.
        UnsupportedJoint: a mimic joint (its motion is read from the q of the joint it mimics).
    """
    if jm.shortname() == "JointModelMimic":
        raise UnsupportedJoint(
            "mimic joints have no coordinates of their own (nqᵢ = 0): their Kᵢ depends on "
            "the mimicked joint; evaluate that joint instead"
        )
    qj = _validate.vector(q_joint, jm.nq, name)
    for a, b in _unit_blocks(jm):
        norm = math.sqrt(float(qj[a:b] @ qj[a:b]))
        if abs(norm - 1.0) > _validate.NORMALIZATION_TOLERANCE:
            what = "quaternion (x, y, z, w)" if b - a == 4 else "unit complex (cos θ, sin θ)"
            raise InvalidConfiguration(
                f"{name}[{a}:{b}] of {jm.shortname()} is a {what} of norm {norm:.12g}, expected 1 "
                f"(tolerance {_validate.NORMALIZATION_TOLERANCE:g}); normalise it first"
            )
    return qj
