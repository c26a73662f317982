"""Kinetic and potential energy, centre of mass (§5.1: the energies behind Lagrange's equations).

    T(q, q̇) = ½ q̇ᵀ M(q) q̇ = Σ_k ½ m_k ‖ċ_k‖² + ½ ω_kᵀ I_k ω_k,    V(q) = −Σ_k m_k gᵀ c_k(q)

with c_k the centre of mass of body k and g the model's gravity (Pinocchio's default (0, 0, −9.81) m/s², so
V = Σ m_k 9.81 z_k). Without torques, friction or contacts, E = T + V is constant along the motion.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import configuration, tangent

if TYPE_CHECKING:
    from robokit.robot import Robot


def kinetic_energy(robot: Robot, q: Any, v: Any) -> float:
    """T = ½ q̇ᵀ M(q) q̇ [J]."""
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    return float(pin.computeKineticEnergy(robot.model, robot.data, q, v))


def potential_energy(robot: Robot, q: Any) -> float:
    """V = −Σ m_k gᵀ c_k(q) [J], zero at the height of the world origin."""
    q = configuration(robot, q)
    return float(pin.computePotentialEnergy(robot.model, robot.data, q))


def mechanical_energy(robot: Robot, q: Any, v: Any) -> float:
    """E = T + V [J], conserved by the passive motion."""
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    model, data = robot.model, robot.data
    return float(pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q))


def center_of_mass(robot: Robot, q: Any) -> np.ndarray:
    """c(q) = Σ m_k c_k / Σ m_k ``(3,)`` [m], in the world frame."""
    q = configuration(robot, q)
    return pin.centerOfMass(robot.model, robot.data, q)


def total_mass(robot: Robot) -> float:
    """Σ m_k [kg] over the bodies of the model."""
    return float(pin.computeTotalMass(robot.model))
