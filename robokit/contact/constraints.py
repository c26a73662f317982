"""Pinocchio's constraint models built from robokit's contacts, with the conventions of
:mod:`robokit.contact.kinematics` (one definition: the tests check that Pinocchio's J_c is robokit's).

- :func:`constraint_models`        Pinocchio 4's constraint API: ``PointContactConstraintModel`` (unilateral 3-D,
  Coulomb μ) or ``PointAnchorConstraintModel`` (bilateral 3-D) for point contacts, ``FrameAnchorConstraintModel``
  (6-D weld) for frame contacts; for ``ConstraintCholeskyDecomposition`` (§5.4.3) and the ADMM / PGS solvers.
- :func:`rigid_constraint_models`  the legacy ``RigidConstraintModel`` (``CONTACT_3D`` / ``CONTACT_6D``, LOCAL)
  with Baumgarte gains, for ``constraintDynamics`` and ``impulseDynamics``.

Both are built at a configuration q (after forward kinematics): the contact frame's axes are fixed on the
body so that they coincide with R_c (point contacts) at q, which is the moment the solve happens.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import pinocchio as pin

from robokit import _validate
from robokit._conventions import Contact
from robokit.contact.kinematics import Resolved, check_contacts, resolve
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["constraint_models", "rigid_constraint_models"]


def _frames(data: pin.Data, r: Resolved, *, at_anchor: bool = False) -> tuple[pin.SE3, pin.SE3]:
    """(M1 in the other side's joint, M2 in the contact's joint): the two placements of the constraint frame, with
    the axes R_c for a point contact, C's own for a frame contact.

    M2 is C. M1 is C's current placement too — J_c and G_c do not depend on the anchor (robokit's rows compare C
    with the point of the other side coincident with C), and robokit adds the anchor's position error itself —
    except with ``at_anchor`` (the legacy models, whose Baumgarte correction reads the anchor from M1)."""
    oMj, oMo = data.oMi[r.joint], data.oMi[r.other_joint]
    point = r.contact.kind == "point"
    M2 = pin.SE3(oMj.rotation.T @ r.contact.rotation, r.placement.translation) if point else r.placement
    if not at_anchor or r.other_placement is None:
        return oMo.actInv(oMj * M2), M2
    if point:
        anchor = (oMo * r.other_placement).translation
        return oMo.actInv(pin.SE3(r.contact.rotation, anchor)), M2
    return r.other_placement, M2


def constraint_models_raw(
    model: pin.Model, data: pin.Data, resolved: list[Resolved], *, bilateral: bool = False
) -> tuple[Any, Any]:
    """The new-API models and their data (after forward kinematics at q); μ = 0 where a contact has none."""
    cms = pin.StdVec_ConstraintModel()
    for r in resolved:
        M1, M2 = _frames(data, r)
        c = r.contact
        if c.kind == "frame":
            cm = pin.FrameAnchorConstraintModel(model, r.other_joint, M1, r.joint, M2)
        elif bilateral:
            cm = pin.PointAnchorConstraintModel(model, r.other_joint, M1, r.joint, M2)
        else:
            cm = pin.PointContactConstraintModel(model, r.other_joint, M1, r.joint, M2)
            cm.setFriction(0.0 if c.mu is None else c.mu)
        cms.append(pin.ConstraintModel(cm))
    cds = pin.StdVec_ConstraintData([cm.createData() for cm in cms])
    return cms, cds


def constraint_models(
    robot: Robot, q: Any, contacts: Sequence[Contact], *, bilateral: bool = False
) -> tuple[Any, Any]:
    """Pinocchio 4 constraint models (``pin.StdVec_ConstraintModel``) and data for ``contacts`` at ``q``.

    Point contacts become ``PointContactConstraintModel`` (unilateral, Coulomb μ of the contact, 0 if None) or,
    with ``bilateral=True``, ``PointAnchorConstraintModel``; frame contacts ``FrameAnchorConstraintModel``. The
    first joint is the other side (the world: joint 0), the second the contact's: λ acts on the contact's body.
    """
    q = _validate.configuration(robot, q)
    resolved = resolve(robot, check_contacts(contacts))
    pin.forwardKinematics(robot.model, robot.data, q)
    return constraint_models_raw(
        robot.model, robot.data, resolved, bilateral=_validate.flag(bilateral, "bilateral")
    )


def rigid_constraint_models_raw(
    model: pin.Model, data: pin.Data, resolved: list[Resolved], baumgarte: tuple[float, float]
) -> tuple[list[Any], list[Any]]:
    cms = []
    for r in resolved:
        M1, M2 = _frames(data, r, at_anchor=True)  # the legacy model puts the contact's joint first
        kind = pin.ContactType.CONTACT_3D if r.contact.kind == "point" else pin.ContactType.CONTACT_6D
        cm = pin.RigidConstraintModel(kind, model, r.joint, M2, r.other_joint, M1, pin.LOCAL)
        cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(*baumgarte))
        cms.append(cm)
    return cms, [cm.createData() for cm in cms]


def rigid_constraint_models(
    robot: Robot, q: Any, contacts: Sequence[Contact], *, baumgarte: tuple[float, float] = (0.0, 0.0)
) -> tuple[list[Any], list[Any]]:
    """Pinocchio's legacy ``RigidConstraintModel`` list (``CONTACT_3D`` / ``CONTACT_6D``, reference frame LOCAL,
    whose axes are R_c at q for point contacts) and data, with Baumgarte gains (K_p, K_d) ≥ 0.

    Their Jacobian is robokit's J_c, body–body and anchored contacts included (tested; read it with the columns
    of the two sides' joints only: ``cm.jacobian`` returns a matrix whose other columns it leaves unwritten).
    ``bilateral(method="pinocchio")`` hands body–body contacts to ``pin.forwardDynamics`` with robokit's J_c
    and γ_c: ``constraintDynamics`` gave them a q̈ that differed from the KKT solve, and from run to run."""
    q = _validate.configuration(robot, q)
    resolved = resolve(robot, check_contacts(contacts))
    gains = baumgarte_gains(baumgarte)
    pin.forwardKinematics(robot.model, robot.data, q)
    return rigid_constraint_models_raw(robot.model, robot.data, resolved, gains)


def baumgarte_gains(baumgarte: Any) -> tuple[float, float]:
    """(K_p, K_d) checked: two non-negative numbers [1/s², 1/s]."""
    if not isinstance(baumgarte, (tuple, list)) or len(baumgarte) != 2:
        raise InvalidArgument(f"baumgarte: expected two gains (K_p, K_d), received {baumgarte!r}")
    return (
        _validate.scalar(baumgarte[0], "baumgarte K_p", nonnegative=True),
        _validate.scalar(baumgarte[1], "baumgarte K_d", nonnegative=True),
    )
