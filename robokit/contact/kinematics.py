"""The kinematics of contacts (§5.2, §5.4.1): where a contact is, how fast it moves, and its Jacobian J_c.

For a list of :class:`~robokit._conventions.Contact` (m rows in all: 3 per point contact, 6 per frame contact):

- :func:`jacobian`          J_c(q) ``(m, nv)``: σ = J_c q̇ is the velocity of each contact, in its frame.
- :func:`drift`             γ_c(q, q̇) = J̇_c q̇ ``(m,)``: the contact acceleration at q̈ = 0, so that
  J_c q̈ + γ_c = d/dt (J_c q̇) (§5.4.1: c(q) = 0 ⟹ J_c q̇ = 0 ⟹ J_c q̈ + γ_c = 0).
- :func:`contact_velocity`  J_c q̇ ``(m,)``.
- :func:`position_error`    e ``(m,)``: how far each contact is from its anchor (for Baumgarte's correction).
- :func:`gap`               the signed normal distance of each point contact [m], < 0 when penetrating.

Conventions (one definition, shared with :mod:`robokit.textbook.contact`): the contact frame C is the robot frame
``contact.frame`` composed with ``contact.placement``. A point contact's rows are R_cᵀ(J_C − J_O), with J_C the
world-aligned linear Jacobian of the point C, J_O that of the coincident point of the other side (zero for the
fixed world) and R_c = :func:`~robokit._conventions.contact_rotation` of the world normal; its drift is R_cᵀ
times the classical acceleration of C at q̈ = 0 (minus the other side's), R_c held fixed. A frame contact's rows
are the LOCAL 6-D Jacobian of C (minus the other side's, expressed in C), its drift the LOCAL spatial
acceleration of C at q̈ = 0: these are Pinocchio's ``CONTACT_6D`` conventions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import Contact, contact_rotations, cross_rows
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "contact_velocity",
    "drift",
    "gap",
    "jacobian",
    "point_jacobian",
    "point_rows",
    "position_error",
    "support_masks",
]


def point_rows(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """A ``(K, 3, 6)``: the rows of K point contacts on the WORLD spatial Jacobian of their bodies.

    A point p on a body of WORLD Jacobian J = [J_v; J_ω] moves at J_v q̇ + J_ω q̇ × p, so its rows R_cᵀ J_C of
    J_c are A J with A = [R_cᵀ | (p × tᵢ)ᵢ]: row i is tᵢᵀ J_v + (p × tᵢ)ᵀ J_ω (t₃ = n). The one definition of a
    point contact's rows; the other side uses the same A on its own body's Jacobian.
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    R = contact_rotations(np.asarray(normals, dtype=float).reshape(-1, 3))
    A = np.empty((len(P), 3, 6))
    A[:, :, :3] = R.transpose(0, 2, 1)
    A[:, :, 3:] = cross_rows(P[:, None, :], A[:, :, :3])
    return A


def point_jacobian(
    J_world: np.ndarray,
    masks: np.ndarray,
    points: np.ndarray,
    normals: np.ndarray,
    joints: np.ndarray,
    other_joints: np.ndarray,
) -> np.ndarray:
    """J_c ``(3K, nv)`` of K point contacts given as arrays (the simulator's detected points): world points,
    world normals, the joint carrying each point and the joint of its other side (0: the world), from
    ``data.J`` (after ``pin.computeJointJacobians``) and :func:`support_masks`. One (3K × 6)(6 × nv) product:
    the rows :func:`point_rows` of every contact, restricted to the columns of its body minus its other side's.
    """
    K = len(joints)
    J = (point_rows(points, normals).reshape(3 * K, 6) @ J_world).reshape(K, 3, -1)
    J *= (masks[joints] - masks[other_joints])[:, None, :]
    return J.reshape(3 * K, -1)


def support_masks(model: pin.Model) -> np.ndarray:
    """``(njoints, nv)``: row j is 1 on the velocity coordinates of the joints that support joint j (the columns
    of joint j's Jacobian that may be non-zero), 0 elsewhere; row 0 (the world) is zero. ``mask[j] * data.J`` is
    ``pin.getJointJacobian(model, data, j, pin.WORLD)``."""
    mask = np.zeros((model.njoints, model.nv))
    for j in range(1, model.njoints):
        for s in model.supports[j]:
            if s > 0:
                jm = model.joints[s]
                mask[j, jm.idx_v : jm.idx_v + jm.nv] = 1.0
    return mask


@dataclass(frozen=True)
class Resolved:
    """A contact with its names looked up: the joint that carries C and C's placement in it (jMc); the joint of
    the other side (0: the world) and the anchor's placement in it (None: where C is at the solve's state)."""

    contact: Contact
    joint: int
    placement: pin.SE3  #: jMc
    other_joint: int
    other_placement: pin.SE3 | None  #: the anchor in the other joint's frame (the world's for joint 0)
    rows: slice


def check_contacts(contacts: Any, *, required: bool = True) -> tuple[Contact, ...]:
    """``contacts`` as a tuple of :class:`Contact` (a single Contact is accepted as a list of one).

    Raises:
        InvalidArgument: not Contacts, or an empty list where ``required``.
    """
    if isinstance(contacts, Contact):
        return (contacts,)
    if isinstance(contacts, (str, bytes)) or not isinstance(contacts, Sequence):
        raise InvalidArgument(
            f"contacts: expected a sequence of robokit.contact.Contact, received {contacts!r}"
        )
    out = tuple(contacts)
    bad = [i for i, c in enumerate(out) if not isinstance(c, Contact)]
    if bad:
        raise InvalidArgument(
            f"contacts[{bad[0]}]: expected a robokit.contact.Contact, received {type(out[bad[0]]).__name__}"
        )
    if required and not out:
        raise InvalidArgument("contacts: expected at least one contact, received an empty list")
    return out


def resolve(robot: Robot, contacts: tuple[Contact, ...]) -> list[Resolved]:
    """Look up each contact's frames once (raises FrameNotFound for an unknown frame)."""
    model = robot.model
    out, start = [], 0
    for c in contacts:
        frame = model.frames[robot.frame_id(c.frame)]
        joint, placement = frame.parentJoint, frame.placement * c.placement
        other_joint, other_placement = 0, c.anchor
        if c.other is not None:
            other = model.frames[robot.frame_id(c.other)]
            other_joint = other.parentJoint
            if c.anchor is not None:
                other_placement = other.placement * c.anchor
            if other_joint == joint:
                raise InvalidArgument(
                    f"contact {c.name or c.frame!r}: its frame and its other side {c.other!r} are on the same "
                    "joint, so they cannot move relative to each other"
                )
        out.append(Resolved(c, joint, placement, other_joint, other_placement, slice(start, start + c.size)))
        start += c.size
    return out


def rows(resolved: list[Resolved]) -> int:
    return resolved[-1].rows.stop if resolved else 0


def _state(robot: Robot, q: Any, v: Any = None) -> tuple[np.ndarray, np.ndarray | None]:
    q = _validate.configuration(robot, q)
    return q, None if v is None else _validate.tangent(robot, v)


# -- the raw computations (no validation: callers validated q, v and resolved the contacts) ------------------


def placements(data: pin.Data, r: Resolved) -> tuple[pin.SE3, pin.SE3 | None]:
    """(oMc, the anchor's world placement or None), after forward kinematics."""
    oMc = data.oMi[r.joint] * r.placement
    if r.other_placement is None:
        return oMc, None
    return oMc, data.oMi[r.other_joint] * r.other_placement


def jacobian_raw(model: pin.Model, data: pin.Data, resolved: list[Resolved]) -> np.ndarray:
    """J_c, after ``pin.computeJointJacobians(model, data, q)``."""
    J = np.zeros((rows(resolved), model.nv))
    for r in resolved:
        oMc = data.oMi[r.joint] * r.placement
        Jj = pin.getJointJacobian(model, data, r.joint, pin.WORLD)
        Jo = pin.getJointJacobian(model, data, r.other_joint, pin.WORLD) if r.other_joint else None
        if r.contact.kind == "point":
            A = point_rows(oMc.translation, r.contact.normal)[0]
            J[r.rows] = A @ (Jj if Jo is None else Jj - Jo)
        else:
            action = oMc.inverse().action  # WORLD spatial → C's LOCAL axes (at C's origin)
            J[r.rows] = action @ (Jj if Jo is None else Jj - Jo)
    return J


def _velocity_point(data: pin.Data, joint: int, local_point: np.ndarray) -> np.ndarray:
    """World velocity of a point fixed on ``joint`` (local coordinates), from data.v."""
    v = data.v[joint]
    return data.oMi[joint].rotation @ (v.linear + cross_rows(v.angular, local_point))


def _classical_point(data: pin.Data, joint: int, local_point: np.ndarray) -> np.ndarray:
    """World classical acceleration of a point fixed on ``joint`` (local coordinates), from data.v / data.a."""
    oMj = data.oMi[joint]
    v, a = data.v[joint], data.a[joint]  # LOCAL spatial velocity and acceleration of the joint frame
    w = v.angular
    vp = v.linear + cross_rows(w, local_point)
    ap = a.linear + cross_rows(a.angular, local_point) + cross_rows(w, vp)
    return oMj.rotation @ ap


def drift_raw(model: pin.Model, data: pin.Data, resolved: list[Resolved]) -> np.ndarray:
    """γ_c, after ``pin.forwardKinematics(model, data, q, v, 0)``."""
    gamma = np.zeros(rows(resolved))
    for r in resolved:
        c = r.contact
        if c.kind == "point":
            a = _classical_point(data, r.joint, r.placement.translation)
            if r.other_joint:
                # σ compares the velocities of C and of the other body's point coincident with C: that point
                # changes as C slides, adding ω_O × (v_C − v_O) to the other side's material acceleration
                oMo = data.oMi[r.other_joint]
                p_o = oMo.actInv((data.oMi[r.joint] * r.placement).translation)
                w_o = oMo.rotation @ data.v[r.other_joint].angular
                v_rel = _velocity_point(data, r.joint, r.placement.translation) - _velocity_point(
                    data, r.other_joint, p_o
                )
                a = a - _classical_point(data, r.other_joint, p_o) - cross_rows(w_o, v_rel)
            gamma[r.rows] = c.rotation.T @ a
        else:
            aC = r.placement.actInv(data.a[r.joint]).vector
            if r.other_joint:
                oMc = data.oMi[r.joint] * r.placement
                cMo = oMc.actInv(data.oMi[r.other_joint])
                vC = r.placement.actInv(data.v[r.joint])
                vO = cMo.act(data.v[r.other_joint])  # the other body's velocity, in C's axes at C
                # d/dt of (ν_C − ᶜX_o ν_O) at q̈ = 0: the other side's acceleration moved to C, and the rate of
                # the transform itself, d/dt(ᶜX_o) ν_O = −ν_C × ᶜX_o ν_O
                aO = cMo.act(data.a[r.other_joint])
                aC = aC - aO.vector + vC.cross(vO).vector
            gamma[r.rows] = aC
    return gamma


def position_error_raw(data: pin.Data, resolved: list[Resolved]) -> np.ndarray:
    """e, after forward kinematics."""
    e = np.zeros(rows(resolved))
    for r in resolved:
        oMc, oMa = placements(data, r)
        if oMa is None:
            continue
        if r.contact.kind == "point":
            e[r.rows] = r.contact.rotation.T @ (oMc.translation - oMa.translation)
        else:
            e[r.rows] = pin.log6(oMa.actInv(oMc)).vector
    return e


# -- the public functions ------------------------------------------------------------------------------------


def jacobian(robot: Robot, q: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """J_c(q) ``(m, nv)``: the stacked contact Jacobians, each in its contact's frame (§5.2, §5.4.1).

    Raises:
        InvalidArgument: no contacts, or not Contacts. FrameNotFound: an unknown frame.
        DimensionError, NonFiniteInput, InvalidConfiguration: a bad q.
    """
    q, _ = _state(robot, q)
    resolved = resolve(robot, check_contacts(contacts))
    pin.computeJointJacobians(robot.model, robot.data, q)
    return jacobian_raw(robot.model, robot.data, resolved)


def drift(robot: Robot, q: Any, v: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """γ_c(q, q̇) = J̇_c(q, q̇) q̇ ``(m,)`` (§5.4.1): the contact accelerations when q̈ = 0.

    Raises: as :func:`jacobian`, and for a bad v.
    """
    q, v_ = _state(robot, q, v)
    resolved = resolve(robot, check_contacts(contacts))
    pin.forwardKinematics(robot.model, robot.data, q, v_, np.zeros(robot.nv))
    return drift_raw(robot.model, robot.data, resolved)


def contact_velocity(robot: Robot, q: Any, v: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """σ = J_c(q) q̇ ``(m,)``: each contact's velocity in its frame [m/s; rad/s]."""
    _, v_ = _state(robot, q, v)
    return jacobian(robot, q, contacts) @ v_


def position_error(robot: Robot, q: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """e ``(m,)``: a point contact's R_cᵀ(p_C − p_anchor) [m], a frame contact's log₆(anchor⁻¹ · C) [m; rad];
    zero for a contact without an anchor (it is held where it is)."""
    q, _ = _state(robot, q)
    resolved = resolve(robot, check_contacts(contacts))
    pin.forwardKinematics(robot.model, robot.data, q)
    return position_error_raw(robot.data, resolved)


def gap(robot: Robot, q: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """The signed normal distance of each point contact ``(k,)`` [m], < 0 when penetrating (§5.3's p): the
    normal component of :func:`position_error` for a contact with an anchor, else −``contact.penetration``
    (what detection measured). Frame contacts are skipped.

    Raises:
        InvalidArgument: no point contact among ``contacts``.
    """
    q, _ = _state(robot, q)
    contacts_ = check_contacts(contacts)
    resolved = [r for r in resolve(robot, contacts_) if r.contact.kind == "point"]
    if not resolved:
        raise InvalidArgument("gap: expected at least one point contact (frame contacts have no normal)")
    pin.forwardKinematics(robot.model, robot.data, q)
    return gap_raw(robot.data, resolved)


def gap_raw(data: pin.Data, resolved: list[Resolved]) -> np.ndarray:
    out = []
    for r in resolved:
        oMc, oMa = placements(data, r)
        if oMa is None:
            out.append(-r.contact.penetration)
        else:
            out.append(float(r.contact.normal @ (oMc.translation - oMa.translation)))
    return np.array(out)
