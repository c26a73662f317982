"""Chapter 5 (part 2) — contact dynamics (§5.3–5.6), on Pinocchio's constraint algorithms and ProxSuite.

With contacts, the equation of motion of §5.2 gains the forces λ_c through the contact Jacobian:

    M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + J_cᵀ(q) λ_c

and each contact model of the notes is one way to find λ_c:

- §5.3  soft contact: λ_c = max(−k p − b ṗ, 0), a spring-damper on the penetration p  (:func:`soft`).
- §5.4  rigid bilateral contacts: the least-action QP (5.4.2), its KKT system (5.4.5), the Schur complement
  with Delassus' matrix G_c = J_c M⁻¹ J_cᵀ (§5.4.2–5.4.3), the dual maximum-dissipation QP (§5.4.4)
  (:func:`bilateral`, :func:`delassus`, :func:`free_acceleration`).
- §5.5  rigid unilateral contacts with Coulomb friction: the NCP of §5.5.1 (:func:`unilateral`, :func:`impact`)
  and its convex relaxation §5.5.2 (:func:`relaxed`).
- §5.6  inverse dynamics with contacts: a QP in (q̈, τ, λ_c) (:func:`inverse_dynamics_qp`).

A contact is data (:class:`Contact`: a frame of the robot, a point or frame placement on it, point or 6-D frame
kind, Coulomb μ, the other side); :func:`detect` makes them from the collision layer of Chapter 7. Every solve
returns a :class:`ContactSolution`. The same functions in plain numpy, beside the notes' formulas, are in
:mod:`robokit.textbook.contact`.
"""

from __future__ import annotations

from robokit._conventions import CONTACT_SIZES, Contact, contact_rotation
from robokit.contact import cones, ncp
from robokit.contact.bilateral import BILATERAL_METHODS, bilateral, contact_rank
from robokit.contact.constraints import constraint_models, rigid_constraint_models
from robokit.contact.delassus import DELASSUS_METHODS, delassus, free_acceleration
from robokit.contact.detection import detect
from robokit.contact.friction import friction, set_friction
from robokit.contact.inverse_dynamics import (
    AccelerationTask,
    InverseDynamics,
    InverseDynamicsSolution,
    inverse_dynamics_qp,
)
from robokit.contact.kinematics import contact_velocity, drift, gap, jacobian, position_error
from robokit.contact.relaxed import RELAXED_CONES, RelaxationGap, relaxation_gap, relaxed
from robokit.contact.soft import StableStep, largest_stable_step, measure_stable_step, soft, stable_step_bound
from robokit.contact.unilateral import RELAXED_QP_REGULARIZATION, UNILATERAL_SOLVERS, impact, unilateral
from robokit.results import ContactResiduals, ContactSolution, FreeMotion

__all__ = [
    "BILATERAL_METHODS",
    "CONTACT_SIZES",
    "DELASSUS_METHODS",
    "RELAXED_CONES",
    "RELAXED_QP_REGULARIZATION",
    "UNILATERAL_SOLVERS",
    "AccelerationTask",
    "Contact",
    "ContactResiduals",
    "ContactSolution",
    "FreeMotion",
    "InverseDynamics",
    "InverseDynamicsSolution",
    "RelaxationGap",
    "StableStep",
    "bilateral",
    "cones",
    "constraint_models",
    "contact_rank",
    "contact_rotation",
    "contact_velocity",
    "delassus",
    "detect",
    "drift",
    "free_acceleration",
    "friction",
    "gap",
    "impact",
    "inverse_dynamics_qp",
    "jacobian",
    "largest_stable_step",
    "measure_stable_step",
    "ncp",
    "position_error",
    "relaxation_gap",
    "relaxed",
    "rigid_constraint_models",
    "set_friction",
    "soft",
    "stable_step_bound",
    "unilateral",
]
