"""Kinetic and potential energy, centre of mass (§5.1: the energies behind Lagrange's equations).

    T(q, q̇) = ½ q̇ᵀ M(q) q̇ = Σ_k ½ m_k ‖ċ_k‖² + ½ ω_kᵀ I_k ω_k,    V(q) = −Σ_k m_k gᵀ c_k(q)

with c_k the centre of mass of body k and g the model's gravity (Pinocchio's default (0, 0, −9.81) m/s², so
V = Σ m_k 9.81 z_k). Without torques, friction or contacts, E = T + V is constant along the motion.

T includes the rotor inertias (``model.armature``, ½ Σ a_j q̇_j²), as M(q) and ABA do. Pinocchio 4.1's
``computeKineticEnergy`` leaves the armature of unaligned revolute and helical joints out (it keeps that of
the aligned ones); :func:`kinetic_energy` adds it back, so that T = ½ q̇ᵀ M q̇ holds for every joint type.
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import configuration, tangent
from robokit.dynamics.equations_of_motion import unsupported

if TYPE_CHECKING:
    from robokit.robot import Robot


#: Joints whose armature Pinocchio 4.1's computeKineticEnergy omits (checked by the tests).
_ARMATURE_OMITTED = ("JointModelRevoluteUnaligned", "JointModelHelicalUnaligned")
_omitted_indices: weakref.WeakKeyDictionary[pin.Model, np.ndarray] = weakref.WeakKeyDictionary()


def _kinetic_energy(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> float:
    try:
        T = pin.computeKineticEnergy(model, data, q, v)
    except RuntimeError as exc:
        raise unsupported(exc) from exc
    idx = _omitted_indices.get(model)
    if idx is None:
        idx = np.array(
            [j.idx_v for j in model.joints[1:] if j.shortname() in _ARMATURE_OMITTED], dtype=np.intp
        )
        _omitted_indices[model] = idx
    if idx.size:
        T += 0.5 * float(model.armature[idx] @ (v[idx] * v[idx]))
    return float(T)


def kinetic_energy(robot: Robot, q: Any, v: Any) -> float:
    """T = ½ q̇ᵀ M(q) q̇ [J] (rotor inertias included)."""
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    return _kinetic_energy(robot.model, robot.data, q, v)


def potential_energy(robot: Robot, q: Any) -> float:
    """V = −Σ m_k gᵀ c_k(q) [J], zero at the height of the world origin."""
    q = configuration(robot, q)
    return _potential_energy(robot.model, robot.data, q)


def _potential_energy(model: pin.Model, data: pin.Data, q: np.ndarray) -> float:
    try:
        return float(pin.computePotentialEnergy(model, data, q))
    except RuntimeError as exc:
        raise unsupported(exc) from exc


def mechanical_energy(robot: Robot, q: Any, v: Any) -> float:
    """E = T + V [J], conserved by the passive motion."""
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    model, data = robot.model, robot.data
    return _kinetic_energy(model, data, q, v) + _potential_energy(model, data, q)


def center_of_mass(robot: Robot, q: Any) -> np.ndarray:
    """c(q) = Σ m_k c_k / Σ m_k ``(3,)`` [m], in the world frame."""
    q = configuration(robot, q)
    return pin.centerOfMass(robot.model, robot.data, q)


def total_mass(robot: Robot) -> float:
    """Σ m_k [kg] over the bodies of the model."""
    return float(pin.computeTotalMass(robot.model))
