"""The terms of the equation of motion (§5.1 (5.1.3), §5.2), each from one Pinocchio algorithm.

    M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + Σ_k J_kᵀ(q) f_k

- :func:`mass_matrix`          M(q) ∈ ℝ^{nv×nv}, symmetric positive definite (CRBA, O(n²)).
- :func:`mass_matrix_inverse`  M(q)⁻¹ (Pinocchio's O(n²) recursion; no dense inversion).
- :func:`coriolis_matrix`      C(q, q̇), the matrix with C q̇ the Coriolis and centrifugal torques and
  Ṁ − 2C skew-symmetric (the notes' (5.1.3) calls C a matrix but writes the vector C(q, q̇) q̇).
- :func:`gravity`              G(q) = ∂V/∂q, the torques that hold the robot still.
- :func:`nonlinear_effects`    C(q, q̇) q̇ + G(q) = RNEA(q, q̇, 0), one O(n) pass.

Velocities are Pinocchio's tangent vectors (a free-flyer's is its body twist [linear; angular] in the base
frame). Units: M [kg, kg·m, kg·m²], torques [N·m] or forces [N] per degree of freedom.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import all_finite, configuration, tangent
from robokit.errors import SingularMassMatrix, UnsupportedJoint

if TYPE_CHECKING:
    from robokit.robot import Robot

_crba = pin.crba
_minverse = pin.computeMinverse
_coriolis = pin.computeCoriolisMatrix
_gravity = pin.computeGeneralizedGravity
_nle = pin.nonLinearEffects


def mass_matrix(robot: Robot, q: Any) -> np.ndarray:
    """M(q) of §5.2, ``(nv, nv)``, the full symmetric matrix (CRBA; Pinocchio 4 fills both triangles).

    The kinetic energy is T = ½ q̇ᵀ M(q) q̇. Raises DimensionError, NonFiniteInput, InvalidConfiguration for
    a bad q.
    """
    q = configuration(robot, q)
    return _crba(robot.model, robot.data, q)


def mass_matrix_inverse(robot: Robot, q: Any) -> np.ndarray:
    """M(q)⁻¹, ``(nv, nv)``, full symmetric, by Pinocchio's recursion (``computeMinverse`` with q: the
    call without q is wrong after a default ABA, see the API notes).

    Raises:
        SingularMassMatrix: some degree of freedom moves no mass and has no armature (M(q) is singular).
    """
    q = configuration(robot, q)
    try:
        Minv = _minverse(robot.model, robot.data, q)
    except RuntimeError as exc:
        raise unsupported(exc) from exc
    if not all_finite(Minv):
        raise_singular(robot, q)
    return Minv


def coriolis_matrix(robot: Robot, q: Any, v: Any) -> np.ndarray:
    """C(q, q̇), ``(nv, nv)``: C q̇ are the Coriolis and centrifugal terms, and Ṁ = C + Cᵀ (so Ṁ − 2C is
    skew-symmetric). C is not unique — only C q̇ is —; this is Pinocchio's choice, which has that property."""
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    return _coriolis(robot.model, robot.data, q, v)


def gravity(robot: Robot, q: Any) -> np.ndarray:
    """G(q), ``(nv,)``: the generalised gravity torques, G = ∂V/∂q. τ = G(q) holds a fixed-base robot at rest
    (for a free-flyer, the first six entries are the wrench the unactuated base would need).

    Gravity: uses ``robot.model.gravity`` (default [0, 0, −9.81] m/s²; set it with
    ``robokit.load(..., gravity=…)`` or ``robot.model.gravity``).
    """
    q = configuration(robot, q)
    return _gravity(robot.model, robot.data, q)


def nonlinear_effects(robot: Robot, q: Any, v: Any) -> np.ndarray:
    """C(q, q̇) q̇ + G(q), ``(nv,)``: what the motors must supply at zero acceleration (RNEA with q̈ = 0).

    Gravity: uses ``robot.model.gravity`` (default [0, 0, −9.81] m/s²; set it with
    ``robokit.load(..., gravity=…)`` or ``robot.model.gravity``).
    """
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    return _nle(robot.model, robot.data, q, v)


def raise_singular(robot: Robot, q: np.ndarray) -> None:
    """Raise :class:`SingularMassMatrix` for a q where a solve with M(q) came out non-finite, naming the joints
    whose degrees of freedom have a zero diagonal entry of M (no mass moves with them, no armature)."""
    M = _crba(robot.model, robot.data, q)
    zero = {int(i) for i in np.flatnonzero(np.diag(M) <= 0.0)}
    model = robot.model
    names = [
        model.names[j]
        for j in range(1, model.njoints)
        if zero & set(range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j]))
    ]
    which = f": joints {names} move no mass and have no armature" if names else " at this configuration"
    raise SingularMassMatrix(
        f"the mass matrix M(q) of {robot.name!r} is singular{which}, so q̈ is undefined; give every moving "
        "joint a body with mass (or a rotor inertia in model.armature)",
        names,
    )


def unsupported(exc: RuntimeError) -> Exception:
    """Pinocchio's RuntimeError for a joint type an algorithm lacks (4.1: mimic joints in ABA, M⁻¹, the
    derivatives, the energies) as robokit's :class:`UnsupportedJoint`; any other RuntimeError unchanged."""
    if "does not support" in str(exc):
        return UnsupportedJoint(
            f"Pinocchio: {exc} Mimic joints are only supported by RNEA, CRBA, C and G here; load the model "
            "without mimic joints (pin.buildModelFromUrdf(..., mimic=False), robokit.load's default)"
        )
    return exc
