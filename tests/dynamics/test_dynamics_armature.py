"""Rotor inertias (``model.armature``) in the kinetic energy: robokit's T = ½ q̇ᵀ M q̇ for every joint type.

Pinocchio 4.1's ``computeKineticEnergy`` drops the armature of unaligned revolute and helical joints while
``crba`` and ``aba`` keep it; the strict xfail pins that, so the day Pinocchio fixes it the test says so.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import dynamics

_AXIS = np.array([0.0, 0.6, 0.8])
JOINTS = {
    "RX": pin.JointModelRX,
    "RevoluteUnaligned": lambda: pin.JointModelRevoluteUnaligned(_AXIS),
    "PrismaticUnaligned": lambda: pin.JointModelPrismaticUnaligned(_AXIS),
    "RUBZ": pin.JointModelRUBZ,
    "HelicalUnaligned": lambda: pin.JointModelHelicalUnaligned(_AXIS, 0.05),
    "HY": lambda: pin.JointModelHY(0.05),
}


def _arm_with_armature() -> robokit.Robot:
    """A chain of one joint of each type above, with armature 0.3 on every degree of freedom."""
    model = pin.Model()
    parent = 0
    for k, make in enumerate(JOINTS.values()):
        placement = pin.SE3(pin.exp3(np.array([0.3, -0.2, 0.1 * k])), np.array([0.0, 0.1, 0.2]))
        parent = model.addJoint(parent, make(), placement, f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.FromBox(1.0 + k, 0.1, 0.2, 0.3), pin.SE3.Identity())
    model.armature[:] = 0.3
    return robokit.Robot(model)


def test_kinetic_energy_includes_every_armature() -> None:
    robot = _arm_with_armature()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
        M = dynamics.mass_matrix(robot, q)
        T = dynamics.kinetic_energy(robot, q, v)
        assert abs(T - 0.5 * v @ M @ v) <= 1e-13 * T
        E = dynamics.mechanical_energy(robot, q, v)
        assert abs(E - T - dynamics.potential_energy(robot, q)) <= 1e-13 * max(1.0, abs(E))


def test_energy_with_armature_is_conserved_by_the_passive_motion() -> None:
    robot = _arm_with_armature()
    q0 = robot.random_configuration(np.random.default_rng(5))
    traj = dynamics.simulate(robot, q0, np.zeros(robot.nv), None, dt=1e-3, duration=1.0)
    E = np.array([dynamics.mechanical_energy(robot, q, v) for q, v in zip(traj.q, traj.v, strict=True)])
    assert traj.success and np.ptp(E) < 1e-7 * max(1.0, abs(E[0]))


@pytest.mark.xfail(strict=True, reason="Pinocchio 4.1 omits the armature of unaligned joints in T")
def test_pinocchio_kinetic_energy_includes_unaligned_armature() -> None:
    robot = _arm_with_armature()
    q, v = robot.neutral(), np.ones(robot.nv)
    M = pin.crba(robot.model, robot.data, q)
    assert abs(pin.computeKineticEnergy(robot.model, robot.data, q, v) - 0.5 * v @ M @ v) < 1e-9
