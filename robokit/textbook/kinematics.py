"""Chapter 3 in plain numpy: joint models Kᵢ, Sᵢ (§3.1), direct geometry (§3.2.1), Jacobian (§3.2.2).

Same names and signatures as :mod:`robokit.kinematics`; placements are 4×4 homogeneous matrices and twists
are ``(6,)`` arrays [linear; angular]. Nothing here calls a Pinocchio algorithm: the ``pin.Model`` is only
*read* — ``jointPlacements`` (ⁱ⁻¹Pᵢ), ``parents``, the joints' types, axes, pitches and index ranges, the
frames' parents and placements.

Convention for Sᵢ (as in Pinocchio): Kᵢ(qᵢ)⁻¹ K̇ᵢ(qᵢ) = Sᵢ(qᵢ) vᵢ, the relative twist of the child expressed in
the child joint frame; the notes write the parent-frame form K̇ᵢ Kᵢ⁻¹ (§3.2.2), equal for the revolute,
prismatic and helical joints, different for the others. See :mod:`robokit.kinematics.joints`. The joint
models and their motion subspaces per joint type are those of [Featherstone 2008], ch. 4 (Pinocchio's
convention); the numbering of the tree, λ(i) the parent of joint i, is his too.

Every formula of Chapter 2 used here (exp3 of (2.4.2), corrected, in Rodrigues' form; the quaternion's R_ε
of §2.3.2; the homogeneous matrix, its inverse and composition of §2.6.2; the skew matrix and the adjoint
[Murray, Li, Sastry 1994]) is the one of :mod:`robokit.textbook.spatial`, imported, not written again.
Chapter 3 of the notes numbers no equation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import (
    MANIPULABILITY_PARTS,
    REFERENCE_FRAMES,
    joint_configuration,
    joint_model,
    reference_frame,
)
from robokit._validate import configuration, tangent
from robokit.errors import UnsupportedJoint
from robokit.textbook.spatial import _adjoint, _homogeneous, _quat_to_matrix, _rodrigues, _se3_inverse

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [  # the names of robokit.kinematics (REFERENCE_FRAMES and reference_frame are the same objects)
    "REFERENCE_FRAMES",
    "forward_kinematics",
    "frame_jacobian",
    "frame_placement",
    "frame_velocity",
    "joint_motion_subspace",
    "joint_transform",
    "manipulability",
    "reference_frame",
]

_E = np.eye(3)
_AXES = {"X": _E[0], "Y": _E[1], "Z": _E[2]}


def _revolute_subspace(axis: np.ndarray, pitch: float = 0.0) -> np.ndarray:
    return np.concatenate([pitch * axis, axis]).reshape(6, 1)


def _unbounded_unaligned_axis(jm: pin.JointModel) -> np.ndarray:
    """The axis of a ``JointModelRevoluteUnboundedUnaligned``: Pinocchio 4.1's Python bindings do not expose
    it, so it is read once from the joint's (constant) motion subspace — the only place this module asks a
    Pinocchio joint for a value rather than reading a model field."""
    probe = pin.JointModel(jm)
    probe.setIndexes(1, 0, 0, 0)
    jdata = probe.createData()
    probe.calc(jdata, np.array([1.0, 0.0]))
    return np.array(jdata.S, dtype=float).reshape(6)[3:]


# -- §3.1 joint models ---------------------------------------------------------------------------------------


def _joint_kinematics(jm: pin.JointModel, qj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Kᵢ(qᵢ) as 4×4, Sᵢ(qᵢ) as 6×nvᵢ) of one joint, in closed form, per joint type."""
    kind = jm.shortname()[len("JointModel") :]
    zero = np.zeros(3)
    if kind in ("RX", "RY", "RZ", "RevoluteUnaligned"):  # Q = ℝ (or S¹): rotation of qᵢ about the axis a
        a = _AXES[kind[1]] if len(kind) == 2 else np.asarray(jm.extract().axis, dtype=float)
        return _homogeneous(_rodrigues(a, np.cos(qj[0]), np.sin(qj[0])), zero), _revolute_subspace(a)
    if kind in ("RUBX", "RUBY", "RUBZ", "RevoluteUnboundedUnaligned"):  # S¹ stored as (cos θ, sin θ)
        a = _AXES[kind[3]] if len(kind) == 4 else _unbounded_unaligned_axis(jm)
        return _homogeneous(_rodrigues(a, qj[0], qj[1]), zero), _revolute_subspace(a)
    if kind in ("PX", "PY", "PZ", "PrismaticUnaligned"):  # translation of qᵢ [m] along a
        a = _AXES[kind[1]] if len(kind) == 2 else np.asarray(jm.extract().axis, dtype=float)
        return _homogeneous(_E, qj[0] * a), np.concatenate([a, zero]).reshape(6, 1)
    if kind in ("HX", "HY", "HZ", "HelicalUnaligned"):  # screw: exp_se(3)(qᵢ (h a, a)), pitch h [m/rad]
        ext = jm.extract()
        a = _AXES[kind[1]] if len(kind) == 2 else np.asarray(ext.axis, dtype=float)
        h = float(ext.pitch)
        R = _rodrigues(a, np.cos(qj[0]), np.sin(qj[0]))
        return _homogeneous(R, h * qj[0] * a), _revolute_subspace(a, h)
    if kind == "Spherical":  # SO(3) as a unit quaternion (x, y, z, w); vᵢ = angular velocity, child axes
        S = np.zeros((6, 3))
        S[3:] = _E
        return _homogeneous(_quat_to_matrix(qj), zero), S
    if kind == "SphericalZYX":  # R = Rz(q₀) Ry(q₁) Rx(q₂); vᵢ = (q̇₀, q̇₁, q̇₂)
        Rz, Ry, Rx = (_rodrigues(_E[k], np.cos(t), np.sin(t)) for k, t in zip((2, 1, 0), qj, strict=True))
        S = np.zeros((6, 3))
        S[3:, 0], S[3:, 1], S[3:, 2] = Rx.T @ Ry.T @ _E[2], Rx.T @ _E[1], _E[0]
        return _homogeneous(Rz @ Ry @ Rx, zero), S
    if kind == "Planar":  # SE(2) in the x-y plane: q = (x, y, cos θ, sin θ); vᵢ = (vx, vy, ω), child axes
        S = np.zeros((6, 3))
        S[0, 0] = S[1, 1] = S[5, 2] = 1.0
        return _homogeneous(_rodrigues(_E[2], qj[2], qj[3]), np.array([qj[0], qj[1], 0.0])), S
    if kind == "Translation":  # ℝ³
        return _homogeneous(_E, qj.copy()), np.vstack([_E, np.zeros((3, 3))])
    if kind == "FreeFlyer":  # SE(3) as (p, quaternion); vᵢ = body twist, so Sᵢ = I₆
        return _homogeneous(_quat_to_matrix(qj[3:]), qj[:3].copy()), np.eye(6)
    if kind == "Universal":  # R = R(a₁, q₀) R(a₂, q₁); ω = R(a₂, q₁)ᵀ a₁ q̇₀ + a₂ q̇₁
        ext = jm.extract()
        a1, a2 = np.asarray(ext.axis1, dtype=float), np.asarray(ext.axis2, dtype=float)
        R1 = _rodrigues(a1, np.cos(qj[0]), np.sin(qj[0]))
        R2 = _rodrigues(a2, np.cos(qj[1]), np.sin(qj[1]))
        S = np.zeros((6, 2))
        S[3:, 0], S[3:, 1] = R2.T @ a1, a2
        return _homogeneous(R1 @ R2, zero), S
    if kind == "Ellipsoid":  # R = Rx(q₀) Ry(q₁) Rz(q₂), origin on the ellipsoid: p = diag(r) n, n = R e_z
        ext = jm.extract()
        r = np.array([ext.radius_x, ext.radius_y, ext.radius_z], dtype=float)
        (c0, c1, c2), (s0, s1, s2) = np.cos(qj), np.sin(qj)
        Rx, Ry, Rz = (_rodrigues(_E[k], c, s) for k, c, s in ((0, c0, s0), (1, c1, s1), (2, c2, s2)))
        R = Rx @ Ry @ Rz
        dn = np.array([[0.0, c1, 0.0], [-c0 * c1, s0 * s1, 0.0], [-s0 * c1, -c0 * s1, 0.0]])  # ∂n/∂q
        S = np.zeros((6, 3))
        S[:3] = R.T @ (r[:, None] * dn)  # linear velocity of the origin, child axes
        S[3:, 0], S[3:, 1], S[3:, 2] = Rz.T @ Ry.T @ _E[0], Rz.T @ _E[1], _E[2]
        return _homogeneous(R, r * R[:, 2]), S
    if kind == "Composite":  # K = Π_k ᵏ⁻¹P_k K_k; each S_k transported into the last frame
        ext = jm.extract()
        M, blocks, iq = np.eye(4), [], 0
        for sub, placement in zip(ext.joints, ext.jointPlacements, strict=True):
            Kk, Sk = _joint_kinematics(sub, qj[iq : iq + sub.nq])
            iq += sub.nq
            M = M @ placement.homogeneous @ Kk
            blocks.append((M, Sk))
        S = np.hstack([_adjoint(_se3_inverse(M) @ Mk) @ Sk for Mk, Sk in blocks])
        return M, S
    raise UnsupportedJoint(
        f"robokit.textbook has no closed form for {jm.shortname()} joints "
        "(covered: revolute, continuous revolute, prismatic, helical — aligned or not —, "
        "spherical, spherical ZYX, planar, translation, free-flyer, universal, ellipsoid, "
        "composite); use robokit.kinematics instead"
    )


def joint_transform(robot: Robot, joint: str | int, q_joint: Any) -> np.ndarray:
    """Kᵢ(qᵢ) of §3.1.1 as a 4×4 homogeneous matrix, without the placement ⁱ⁻¹Pᵢ.

    Closed forms: R = exp3(qᵢ a) = cos qᵢ I + sin qᵢ [a]ₓ + (1 − cos qᵢ) a aᵀ ((2.4.2) corrected, for a unit
    axis a: Rodrigues' formula) for a revolute joint (the notes' matrix for a = e_z), a translation qᵢ a for
    a prismatic joint, exp_se(3)(qᵢ (h a, a)) for a helical one, the quaternion's R_ε (§2.3.2) for spherical
    and free-flyer joints, and so on per joint type [Featherstone 2008, ch. 4].

    Args:
        robot: the robot owning the joint.
        joint: joint name or index (≥ 1).
        q_joint: the joint's slice of q, shape ``(nqᵢ,)``.

    Raises:
        UnsupportedJoint: a joint type without closed form here (mimic).
    """
    _, jm = joint_model(robot, joint)
    return _joint_kinematics(jm, joint_configuration(jm, q_joint))[0]


def joint_motion_subspace(robot: Robot, joint: str | int, q_joint: Any) -> np.ndarray:
    """Sᵢ(qᵢ) of §3.1.2, shape ``(6, nvᵢ)``: Kᵢ⁻¹ K̇ᵢ = Sᵢ vᵢ (child-frame twist [linear; angular]).

    Revolute: Sᵢ = [0; a] (the notes' (0, 0, 0, 0, 0, 1) for a = e_z); prismatic: [a; 0]; helical: [h a; a];
    spherical: [0; I₃]; free-flyer: I₆; spherical ZYX and universal depend on qᵢ [Featherstone 2008, ch. 4].
    """
    _, jm = joint_model(robot, joint)
    return _joint_kinematics(jm, joint_configuration(jm, q_joint))[1]


# -- §3.2.1 direct geometry ----------------------------------------------------------------------------------


def _chain(model: pin.Model, joint: int) -> list[int]:
    """Joints from the root down to ``joint`` (its support), following ``model.parents``."""
    chain = []
    while joint > 0:
        chain.append(joint)
        joint = model.parents[joint]
    return chain[::-1]


def _placements(model: pin.Model, q: np.ndarray, joints: list[int]) -> dict[int, np.ndarray]:
    """⁰Mᵢ = ⁰M_λ(i) ⁱ⁻¹Pᵢ Kᵢ(qᵢ) for ``joints``, listed parents first (§3.2.1)."""
    oMi = {0: np.eye(4)}
    for i in joints:
        jm = model.joints[i]
        K, _ = _joint_kinematics(jm, q[jm.idx_q : jm.idx_q + jm.nq])
        oMi[i] = oMi[model.parents[i]] @ model.jointPlacements[i].homogeneous @ K
    return oMi


def forward_kinematics(robot: Robot, q: Any) -> list[np.ndarray]:
    """⁰Mᵢ(q) of every joint as 4×4 matrices (index 0 = universe = I): the product of ⁱ⁻¹Pᵢ Kᵢ(qᵢ) down
    each branch of the tree, ⁰Mᵢ = ⁰M_λ(i) ⁱ⁻¹Pᵢ Kᵢ(qᵢ) with λ(i) the parent of i (§3.2.1)."""
    q = configuration(robot, q)
    model = robot.model
    oMi = _placements(model, q, list(range(1, model.njoints)))  # Pinocchio numbers parents before children
    return [oMi[i] for i in range(model.njoints)]


def frame_placement(robot: Robot, q: Any, frame: str | int) -> np.ndarray:
    """⁰M_f(q) = ⁰Mⱼ(q) ʲP_f as a 4×4 matrix, j the parent joint of the frame (§3.2.1); only the chain from
    the root to j is multiplied."""
    q = configuration(robot, q)
    fr = robot.model.frames[robot.frame_id(frame)]
    oMi = _placements(robot.model, q, _chain(robot.model, fr.parentJoint))
    return oMi[fr.parentJoint] @ fr.placement.homogeneous


# -- §3.2.2 kinematic Jacobian -------------------------------------------------------------------------------


def frame_jacobian(
    robot: Robot, q: Any, frame: str | int, reference: str | pin.ReferenceFrame = "local"
) -> np.ndarray:
    """J(q) of the frame, shape ``(6, nv)``, rows [linear; angular], from the joints' Sⱼ (§3.2.2).

    Correction of the notes: they print J(q) = [S₁(q₁) … Sₙ(qₙ)], but each Sⱼ is a twist in joint j's own
    frame, and twists in different frames cannot be added. Each block must first be transported into one
    common frame by the adjoint of the joint placement (the spatial manipulator Jacobian of
    [Murray, Li, Sastry 1994], §3.4, with Sⱼ in place of the twists ξⱼ):

        ⁰J = [ Ad(⁰Mⱼ(q)) Sⱼ(qⱼ) ]_{j ∈ chain(f)}   (WORLD: spatial twist at the world origin),
        ᶠJ = Ad(⁰M_f)⁻¹ ⁰J                         (LOCAL),
        blockdiag(⁰R_f, ⁰R_f) ᶠJ                   (LOCAL_WORLD_ALIGNED),

    with zero columns for the joints that do not carry the frame. For a serial chain of revolute joints
    with all axes parallel and no offsets the printed form is accidentally right in the angular rows.
    """
    rf = reference_frame(reference)
    q = configuration(robot, q)
    model = robot.model
    fr = model.frames[robot.frame_id(frame)]
    chain = _chain(model, fr.parentJoint)
    oMi = _placements(model, q, chain)
    J0 = np.zeros((6, model.nv))
    for j in chain:
        jm = model.joints[j]
        _, S = _joint_kinematics(jm, q[jm.idx_q : jm.idx_q + jm.nq])
        J0[:, jm.idx_v : jm.idx_v + jm.nv] = _adjoint(oMi[j]) @ S
    if rf == pin.WORLD:
        return J0
    oMf = oMi[fr.parentJoint] @ fr.placement.homogeneous
    J_local = _adjoint(_se3_inverse(oMf)) @ J0
    if rf == pin.LOCAL:
        return J_local
    R = oMf[:3, :3]
    return np.vstack([R @ J_local[:3], R @ J_local[3:]])


def frame_velocity(
    robot: Robot, q: Any, v: Any, frame: str | int, reference: str | pin.ReferenceFrame = "local"
) -> np.ndarray:
    """Twist ν_f = J(q) v of the frame (§3.2.2), shape ``(6,)`` [linear [m/s]; angular [rad/s]]."""
    v = tangent(robot, v)
    return frame_jacobian(robot, q, frame, reference) @ v


# -- manipulability [Yoshikawa 1985] -------------------------------------------------------------------------


def manipulability(
    robot: Robot,
    q: Any,
    frame: str | int,
    *,
    part: str = "translation",
    reference: str | pin.ReferenceFrame = "local_world_aligned",
) -> float:
    """Yoshikawa's measure w = √det(J_p J_pᵀ) [Yoshikawa 1985] of the rows J_p of :func:`frame_jacobian`
    (``part``: ``"translation"``, ``"rotation"`` or ``"full"``), as he defines it: the determinant of the Gram
    matrix. When the rows outnumber the joints (m > nv) J_p J_pᵀ is singular at every q, and the determinant
    of the other Gram matrix J_pᵀ J_p is taken (the product of the same nonzero singular values); a
    determinant that rounds below zero at a singularity is 0. The fast path takes the singular values."""
    from robokit._validate import choice

    rows = MANIPULABILITY_PARTS[choice(part, tuple(MANIPULABILITY_PARTS), "part")]
    J = frame_jacobian(robot, q, frame, reference)[rows]
    if J.shape[1] == 0:  # no joint: the frame cannot move
        return 0.0
    gram = J @ J.T if J.shape[0] <= J.shape[1] else J.T @ J
    return float(np.sqrt(max(float(np.linalg.det(gram)), 0.0)))
