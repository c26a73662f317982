"""Delassus' matrix G_c = J_c M⁻¹ J_cᵀ and the free contact acceleration a_{c,f} (§5.4.2–5.4.3).

Eliminating q̈ = q̈_f + M⁻¹J_cᵀλ_c from the KKT system (5.4.5) leaves G_c λ_c + a_{c,f} = 0, with
a_{c,f} = J_c q̈_f + γ_c the contact acceleration the robot would have with no contact force. Two routes to G_c:

- ``method="dense"``: M⁻¹ formed (``pin.computeMinverse``), then J_c M⁻¹ J_cᵀ — O(n³) in general.
- ``method="cholesky"``: §5.4.3's route, Pinocchio's ``ConstraintCholeskyDecomposition`` of the KKT matrix,
  which factorises M along the kinematic tree (its sparsity: no fill-in on a tree) together with the
  constraint rows, and never forms M⁻¹.

``robokit bench contact`` times both on serial chains n = 2 … 200 and on Talos with its two feet welded.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import Contact
from robokit.contact.constraints import constraint_models_raw
from robokit.contact.kinematics import Resolved, check_contacts, drift_raw, jacobian_raw, resolve
from robokit.results import FreeMotion

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["DELASSUS_METHODS", "FreeMotion", "delassus", "free_acceleration"]

#: The routes to G_c.
DELASSUS_METHODS = ("cholesky", "dense")
#: The smallest diagonal shift the constraint Cholesky runs with (then removed): it keeps the factorisation of
#: redundant contacts defined; the removed shift costs ~1e-13 in G_c (measured on a cube's 4 corner contacts).
CHOLESKY_EPSILON = 1e-12


def delassus_dense(model: pin.Model, data: pin.Data, q: np.ndarray, J: np.ndarray) -> np.ndarray:
    Minv = pin.computeMinverse(model, data, q)
    return J @ Minv @ J.T


def delassus_cholesky(
    model: pin.Model, data: pin.Data, q: np.ndarray, resolved: list[Resolved], damping: float = 0.0
) -> np.ndarray:
    """G_c (+ damping·I) through the constraint Cholesky factorisation (after nothing: runs its kinematics)."""
    pin.forwardKinematics(model, data, q)
    cms, cds = constraint_models_raw(model, data, resolved, bilateral=True)
    pin.crba(model, data, q, pin.Convention.WORLD)  # the factorisation reads the WORLD-convention CRBA
    for cm, cd in zip(cms, cds, strict=True):
        cm.calc(model, data, cd)
    chol = pin.ConstraintCholeskyDecomposition(model, data, cms, cds)
    # the factorisation of [[M, J_cᵀ], [J_c, −εI]] breaks down at ε = 0 when J_c is rank-deficient (redundant
    # contacts): it always runs with ε ≥ CHOLESKY_EPSILON, and what was not asked for is taken off again
    eps = max(damping, CHOLESKY_EPSILON)
    chol.compute(model, data, cms, cds, eps)
    G = np.array(chol.getDelassusOperatorCholeskyExpression().matrix(), copy=True)
    if eps != damping:
        G[np.diag_indices_from(G)] -= eps - damping
    return G


def delassus(
    robot: Robot, q: Any, contacts: Sequence[Contact], *, method: str = "cholesky", damping: float = 0.0
) -> np.ndarray:
    """Delassus' matrix G_c(q) = J_c M(q)⁻¹ J_cᵀ ``(m, m)`` (§5.4.2), symmetric positive semi-definite.

    Args:
        robot, q: the robot and its configuration ``(nq,)``.
        contacts: the contacts (J_c as :func:`robokit.contact.jacobian` stacks it).
        method: ``"cholesky"`` (§5.4.3: Pinocchio's constraint Cholesky, M factorised along the tree) or
            ``"dense"`` (M⁻¹ formed).
        damping: ε ≥ 0 added to the diagonal (G_c + εI: the proximal / damped Delassus of redundant contacts).

    Raises:
        InvalidArgument: an unknown method, a negative damping, no contacts. FrameNotFound: an unknown frame.
        DimensionError, NonFiniteInput, InvalidConfiguration: a bad q.
    """
    q = _validate.configuration(robot, q)
    method = _validate.choice(method, DELASSUS_METHODS, "method")
    damping = _validate.scalar(damping, "damping", nonnegative=True)
    resolved = resolve(robot, check_contacts(contacts))
    model, data = robot.model, robot.data
    if method == "cholesky":
        return delassus_cholesky(model, data, q, resolved, damping)
    pin.computeJointJacobians(model, data, q)
    G = delassus_dense(model, data, q, jacobian_raw(model, data, resolved))
    if damping:
        G[np.diag_indices_from(G)] += damping
    return G


def free_acceleration(robot: Robot, q: Any, v: Any, tau: Any, contacts: Sequence[Contact]) -> FreeMotion:
    """q̈_f = M⁻¹(τ − C q̇ − G) (ABA) and the free contact acceleration a_{c,f} = J_c q̈_f + γ_c (§5.4.2).

    Raises: as :func:`delassus`, and for a bad v or τ ``(nv,)``.
    """
    q = _validate.configuration(robot, q)
    v = _validate.tangent(robot, v)
    tau = _validate.vector(tau, robot.nv, "tau")
    resolved = resolve(robot, check_contacts(contacts))
    return free_motion_raw(robot.model, robot.data, q, v, tau, resolved)


def free_motion_raw(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, tau: np.ndarray, resolved: list[Resolved]
) -> FreeMotion:
    a_free = pin.aba(model, data, q, v, tau).copy()
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    gamma = drift_raw(model, data, resolved)
    pin.computeJointJacobians(model, data, q)
    return FreeMotion(a_free, jacobian_raw(model, data, resolved) @ a_free + gamma)
