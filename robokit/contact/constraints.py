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


def _frames(data: pin.Data, r: Resolved) -> tuple[pin.SE3, pin.SE3]:
    """(M1 in the other side's joint, M2 in the contact's joint): the two placements of the constraint frame.

    For a point contact both have the axes R_c at this instant and sit at C (M2) and at the anchor, or at C when
    there is none (M1). For a frame contact, the frame C itself (M2) and the anchor (or C) in the other joint."""
    oMj, oMo = data.oMi[r.joint], data.oMi[r.other_joint]
    oMc = oMj * r.placement
    if r.contact.kind == "point":
        R = r.contact.rotation
        M2 = pin.SE3(oMj.rotation.T @ R, r.placement.translation)
        anchor = oMc.translation if r.other_placement is None else (oMo * r.other_placement).translation
        M1 = oMo.actInv(pin.SE3(R, anchor))
        return M1, M2
    M1 = oMo.actInv(oMc) if r.other_placement is None else r.other_placement
    return M1, r.placement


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
        M1, M2 = _frames(data, r)  # the legacy model puts the contact's joint first
        kind = pin.ContactType.CONTACT_3D if r.contact.kind == "point" else pin.ContactType.CONTACT_6D
        cm = pin.RigidConstraintModel(kind, model, r.joint, M2, r.other_joint, M1, pin.LOCAL)
        cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(*baumgarte))
        cms.append(cm)
    return cms, [cm.createData() for cm in cms]


def rigid_constraint_models(
    robot: Robot, q: Any, contacts: Sequence[Contact], *, baumgarte: tuple[float, float] = (0.0, 0.0)
) -> tuple[list[Any], list[Any]]:
    """Pinocchio's legacy ``RigidConstraintModel`` list (``CONTACT_3D`` / ``CONTACT_6D``, reference frame LOCAL,
    whose axes are R_c at q for point contacts) and data, with Baumgarte gains (K_p, K_d) ≥ 0."""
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
