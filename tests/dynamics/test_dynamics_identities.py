"""The fast path of §5.1–5.2 (robokit.dynamics) against raw Pinocchio and the identities of the equation of
motion M(q) q̈ + C(q, q̇) q̇ + G(q) = τ, at seeded random states of every kind of model: fixed-base arms,
free-flyers (talos, solo12, free_cube), continuous joints (double pendulum) and a serial chain built in code.

Tolerances were measured first (worst case over the states below, then a margin of about 10×):
algebraic identities ≤ 5e-13 relative; Ṁ − 2C + (Ṁ − 2C)ᵀ with a central difference (ε = 1e-6) ≤ 7e-9
(talos, where ‖Ṁ‖ ≈ 15); ∂V/∂q − G ≤ 3e-7 on talos, where ‖G‖ ≈ 800 (relative 4e-10).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import DYNAMICS_ROBOTS, dynamics_robot

import robokit
from robokit import dynamics as dyn

ROBOTS = DYNAMICS_ROBOTS
EPS = 1e-6  # central differences: truncation ε² ≈ 1e-12, round-off 1e-16/ε ≈ 1e-10 (relative)


_robot = dynamics_robot


def _states(robot: robokit.Robot, seed: int) -> list[tuple[np.ndarray, ...]]:
    """Seeded random (q, q̇, q̈, τ); talos (nv = 38) gets fewer samples to keep the file fast."""
    rng = np.random.default_rng(seed)
    n = 2 if robot.nv > 30 else 4
    return [
        (robot.random_configuration(rng), *(rng.standard_normal(robot.nv) for _ in range(3)))
        for _ in range(n)
    ]


def _scale(*arrays: np.ndarray) -> float:
    return 1.0 + max(float(np.abs(x).max()) for x in arrays)


@pytest.mark.parametrize("name", ROBOTS)
def test_same_numbers_as_raw_pinocchio(name: str) -> None:
    """robokit only validates and delegates: every term equals Pinocchio's on a fresh Data."""
    robot = _robot(name)
    model = robot.model
    data = model.createData()
    for q, v, a, tau in _states(robot, 1):
        expected = {
            "rnea": pin.rnea(model, data, q, v, a),
            "aba": pin.aba(model, data, q, v, tau),
            "crba": pin.crba(model, data, q),
            "minv": pin.computeMinverse(model, data, q),
            "nle": pin.nonLinearEffects(model, data, q, v),
            "g": pin.computeGeneralizedGravity(model, data, q),
            "c": pin.computeCoriolisMatrix(model, data, q, v),
            "com": pin.centerOfMass(model, data, q),
        }
        got = {
            "rnea": dyn.inverse_dynamics(robot, q, v, a),
            "aba": dyn.forward_dynamics(robot, q, v, tau),
            "crba": dyn.mass_matrix(robot, q),
            "minv": dyn.mass_matrix_inverse(robot, q),
            "nle": dyn.nonlinear_effects(robot, q, v),
            "g": dyn.gravity(robot, q),
            "c": dyn.coriolis_matrix(robot, q, v),
            "com": dyn.center_of_mass(robot, q),
        }
        for key, value in expected.items():
            np.testing.assert_allclose(got[key], value, rtol=1e-14, atol=1e-14, err_msg=key)
        assert dyn.kinetic_energy(robot, q, v) == pytest.approx(pin.computeKineticEnergy(model, data, q, v))
        assert dyn.potential_energy(robot, q) == pytest.approx(pin.computePotentialEnergy(model, data, q))
        assert dyn.total_mass(robot) == pytest.approx(pin.computeTotalMass(model))


@pytest.mark.parametrize("name", ROBOTS)
def test_inverse_and_forward_dynamics_are_inverse(name: str) -> None:
    """τ = RNEA(q, q̇, ABA(q, q̇, τ)) and q̈ = ABA(q, q̇, RNEA(q, q̇, q̈)); both equal M q̈ + nle."""
    robot = _robot(name)
    for q, v, a, tau in _states(robot, 2):
        ddq = dyn.forward_dynamics(robot, q, v, tau)
        np.testing.assert_allclose(
            dyn.inverse_dynamics(robot, q, v, ddq), tau, rtol=0, atol=5e-13 * _scale(ddq)
        )
        tau_a = dyn.inverse_dynamics(robot, q, v, a)
        np.testing.assert_allclose(
            dyn.forward_dynamics(robot, q, v, tau_a), a, rtol=0, atol=5e-13 * _scale(tau_a)
        )
        M, nle = dyn.mass_matrix(robot, q), dyn.nonlinear_effects(robot, q, v)
        np.testing.assert_allclose(M @ a + nle, tau_a, rtol=0, atol=5e-13 * _scale(tau_a, M))


@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matrix_is_symmetric_positive_definite(name: str) -> None:
    robot = _robot(name)
    for q, *_ in _states(robot, 3):
        M = dyn.mass_matrix(robot, q)
        assert M.shape == (robot.nv, robot.nv)
        np.testing.assert_array_equal(M, M.T)  # Pinocchio 4 fills both triangles
        assert np.linalg.eigvalsh(M).min() > 0.0
        np.linalg.cholesky(M)  # raises LinAlgError if not positive definite
        Minv = dyn.mass_matrix_inverse(robot, q)
        np.testing.assert_allclose(Minv, Minv.T, rtol=0, atol=1e-12 * _scale(Minv))
        np.testing.assert_allclose(Minv @ M, np.eye(robot.nv), rtol=0, atol=2e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_coriolis_and_gravity_make_the_nonlinear_effects(name: str) -> None:
    """C(q, q̇) q̇ + G(q) = nle(q, q̇) = RNEA(q, q̇, 0), G(q) = RNEA(q, 0, 0), C(q, 0) = 0."""
    robot = _robot(name)
    zero = np.zeros(robot.nv)
    for q, v, *_ in _states(robot, 4):
        C, G, nle = (
            dyn.coriolis_matrix(robot, q, v),
            dyn.gravity(robot, q),
            dyn.nonlinear_effects(robot, q, v),
        )
        np.testing.assert_allclose(C @ v + G, nle, rtol=0, atol=5e-13 * _scale(nle, C))
        np.testing.assert_allclose(
            nle, dyn.inverse_dynamics(robot, q, v, zero), rtol=0, atol=1e-13 * _scale(nle)
        )
        np.testing.assert_allclose(
            G, dyn.inverse_dynamics(robot, q, zero, zero), rtol=0, atol=1e-13 * _scale(G)
        )
        np.testing.assert_allclose(dyn.coriolis_matrix(robot, q, zero), 0.0, atol=1e-14)


@pytest.mark.parametrize("name", ROBOTS)
def test_mdot_minus_two_c_is_skew_symmetric(name: str) -> None:
    """Ṁ − 2C is skew (Pinocchio's C, hence Ṁ = C + Cᵀ), Ṁ by central differences along q̇ on the manifold:
    Ṁ ≈ (M(q ⊕ εq̇) − M(q ⊖ εq̇)) / 2ε."""
    robot = _robot(name)
    for q, v, *_ in _states(robot, 5):
        Mdot = (
            dyn.mass_matrix(robot, pin.integrate(robot.model, q, EPS * v))
            - dyn.mass_matrix(robot, pin.integrate(robot.model, q, -EPS * v))
        ) / (2 * EPS)
        C = dyn.coriolis_matrix(robot, q, v)
        S = Mdot - 2 * C
        tol = 1e-8 * _scale(Mdot)  # measured ≤ 5e-10 · (1 + ‖Ṁ‖)
        np.testing.assert_allclose(S + S.T, 0.0, atol=tol)
        np.testing.assert_allclose(Mdot, C + C.T, atol=tol)


@pytest.mark.parametrize("name", ROBOTS)
def test_energies(name: str) -> None:
    """T = ½ q̇ᵀ M q̇, E = T + V, and G = ∂V/∂q (central differences along each tangent direction)."""
    robot = _robot(name)
    for q, v, *_ in _states(robot, 6):
        M = dyn.mass_matrix(robot, q)
        kinetic = dyn.kinetic_energy(robot, q, v)
        assert kinetic == pytest.approx(0.5 * v @ M @ v, rel=1e-13, abs=1e-14)
        assert kinetic > 0.0
        assert dyn.mechanical_energy(robot, q, v) == pytest.approx(
            kinetic + dyn.potential_energy(robot, q), rel=1e-13
        )
        dV = np.array(
            [
                dyn.potential_energy(robot, pin.integrate(robot.model, q, EPS * e))
                - dyn.potential_energy(robot, pin.integrate(robot.model, q, -EPS * e))
                for e in np.eye(robot.nv)
            ]
        ) / (2 * EPS)
        G = dyn.gravity(robot, q)
        np.testing.assert_allclose(dV, G, rtol=0, atol=5e-9 * _scale(G))  # measured ≤ 4e-10 · (1 + ‖G‖)


@pytest.mark.parametrize("name", ROBOTS)
def test_center_of_mass_is_the_mass_weighted_mean_of_the_bodies(name: str) -> None:
    """c = Σ m_k c_k / Σ m_k with c_k = oMi_k · lever_k, from Pinocchio's kinematics and the model's inertias;
    and V = −m gᵀ c (the potential energy of the whole mass at the centre of mass)."""
    robot = _robot(name)
    model, data = robot.model, robot.model.createData()
    masses = np.array([model.inertias[j].mass for j in range(1, model.njoints)])
    assert dyn.total_mass(robot) == pytest.approx(masses.sum(), rel=1e-14)
    for q, *_ in _states(robot, 7):
        pin.forwardKinematics(model, data, q)
        centres = np.array([data.oMi[j].act(model.inertias[j].lever) for j in range(1, model.njoints)])
        c = dyn.center_of_mass(robot, q)
        assert c.shape == (3,)
        np.testing.assert_allclose(c, masses @ centres / masses.sum(), rtol=0, atol=1e-13)
        V = -masses.sum() * model.gravity.linear @ c
        assert dyn.potential_energy(robot, q) == pytest.approx(V, rel=1e-12, abs=1e-12)


def test_a_robot_at_rest_under_gravity_torques_does_not_accelerate() -> None:
    """τ = G(q) holds the arm still: ABA(q, 0, G(q)) = 0 (Panda, at its reference posture and at random)."""
    robot = _robot("panda")
    zero = np.zeros(robot.nv)
    for q in (robot.q0, robot.random_configuration(np.random.default_rng(8))):
        np.testing.assert_allclose(
            dyn.forward_dynamics(robot, q, zero, dyn.gravity(robot, q)), 0.0, atol=1e-10
        )
        free_fall = dyn.forward_dynamics(robot, q, zero, zero)
        np.testing.assert_allclose(
            free_fall, -dyn.mass_matrix_inverse(robot, q) @ dyn.gravity(robot, q), atol=1e-10
        )
        assert np.abs(free_fall).max() > 1.0  # without the torques it falls
