"""Chapter 2, exp and log on SO(3) and SE(3) (§2.4–2.6) and their right Jacobians.

References independent of both implementations: scipy's matrix exponential of [w]× and of the 4×4 twist
matrix, central finite differences on the manifold, and the integral J_r(ν) = ∫₀¹ Ad(exp(−sν)) ds.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

import robokit.spatial as fast
import robokit.textbook.spatial as textbook

IMPLS = [pytest.param(fast, id="fast"), pytest.param(textbook, id="textbook")]
ANGLES = [0.0, 1e-9, 1e-5, 1e-2, 0.3, 1.0, 2.0, math.pi - 1e-5, math.pi - 1e-9]
PI = math.pi


def unit(rng: np.random.Generator, n: int = 3) -> np.ndarray:
    x = rng.normal(size=n)
    return x / np.linalg.norm(x)


def H(M) -> np.ndarray:
    return M.homogeneous if isinstance(M, pin.SE3) else np.asarray(M)


def twist_matrix(nu: np.ndarray) -> np.ndarray:
    X = np.zeros((4, 4))
    X[:3, :3] = pin.skew(nu[3:])
    X[:3, 3] = nu[:3]
    return X


def random_pose(rng: np.random.Generator) -> pin.SE3:
    return pin.SE3(pin.Quaternion(unit(rng, 4)).matrix(), rng.normal(size=3))


# --- SO(3) --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("angle", [*ANGLES, PI])
def test_exp3_is_the_matrix_exponential(impl, angle, rng):
    for _ in range(5):
        w = angle * unit(rng)
        R = impl.exp3(w)
        np.testing.assert_allclose(R, scipy.linalg.expm(pin.skew(w)), atol=1e-14)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("angle", ANGLES)
def test_log3_inverts_exp3_in_the_principal_domain(impl, angle, rng):
    for _ in range(10):
        w = angle * unit(rng)
        np.testing.assert_allclose(impl.log3(impl.exp3(w)), w, rtol=0, atol=1e-14 + 1e-12 * angle)


@pytest.mark.parametrize("angle", [3.1, 3.13, PI - 3.5e-3, PI - 2e-3])
def test_textbook_log3_is_exact_just_below_pi(angle, rng):
    for _ in range(20):
        w = angle * unit(rng)
        np.testing.assert_allclose(textbook.log3(pin.exp3(w)), w, rtol=0, atol=2e-15)


@pytest.mark.xfail(strict=True, reason="Pinocchio 4.1 log3 errs by up to ~4e-11 at ‖w‖ ≈ π − 3.5e-3")
def test_pinocchio_log3_just_below_pi(rng):
    for _ in range(20):
        w = (PI - 3.5e-3) * unit(rng)
        np.testing.assert_allclose(pin.log3(pin.exp3(w)), w, rtol=0, atol=1e-12)


@pytest.mark.parametrize("impl", IMPLS)
def test_log3_at_pi_returns_one_of_the_two_logarithms(impl, rng):
    for k in [*np.eye(3), unit(rng), unit(rng)]:
        R = impl.exp3(PI * k)
        w = impl.log3(R)
        assert abs(np.linalg.norm(w) - PI) < 1e-14
        assert np.allclose(w, PI * k, atol=1e-12) or np.allclose(w, -PI * k, atol=1e-12)
        np.testing.assert_allclose(impl.exp3(w), R, atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
def test_log3_wraps_angles_above_pi(impl, rng):
    for angle in [PI + 1e-6, 4.0, 2 * PI - 1e-3]:
        k = unit(rng)
        w = impl.log3(impl.exp3(angle * k))
        np.testing.assert_allclose(w, -(2 * PI - angle) * k, atol=1e-12)


@pytest.mark.parametrize("impl", IMPLS)
def test_exp3_of_log3_is_identity_on_random_rotations(impl, rng):
    for _ in range(50):
        R = pin.Quaternion(unit(rng, 4)).matrix()
        w = impl.log3(R)
        assert np.linalg.norm(w) <= PI + 1e-15
        np.testing.assert_allclose(impl.exp3(w), R, atol=1e-14)


# --- SE(3) --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("angle", [*ANGLES, PI])
def test_exp6_is_the_matrix_exponential(impl, angle, rng):
    for _ in range(5):
        nu = np.concatenate([rng.normal(size=3), angle * unit(rng)])
        np.testing.assert_allclose(H(impl.exp6(nu)), scipy.linalg.expm(twist_matrix(nu)), atol=1e-13)


@pytest.mark.parametrize("impl", IMPLS)
def test_exp6_screw_advances_by_v_along_the_axis(impl, rng):
    """For v ∥ w the translation is v itself (the printed 1/‖w‖ of §2.6.3 would give ‖w‖ v)."""
    for angle in [0.5, 2.0, 3.0]:
        k = unit(rng)
        M = H(impl.exp6(np.concatenate([1.7 * k, angle * k])))
        np.testing.assert_allclose(M[:3, 3], 1.7 * k, atol=1e-14)
        v = rng.normal(size=3)
        np.testing.assert_allclose(H(impl.exp6(np.concatenate([v, np.zeros(3)])))[:3, 3], v, atol=0)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("angle", ANGLES)
def test_log6_inverts_exp6_in_the_principal_domain(impl, angle, rng):
    for _ in range(10):
        nu = np.concatenate([rng.normal(size=3), angle * unit(rng)])
        np.testing.assert_allclose(impl.log6(impl.exp6(nu)), nu, rtol=0, atol=1e-11)


@pytest.mark.parametrize("impl", IMPLS)
def test_exp6_of_log6_is_identity_on_random_poses(impl, rng):
    for _ in range(50):
        M = random_pose(rng)
        nu = impl.log6(M.homogeneous)
        assert nu.shape == (6,) and np.linalg.norm(nu[3:]) <= PI + 1e-15
        np.testing.assert_allclose(H(impl.exp6(nu)), M.homogeneous, atol=1e-13)
    R_pi = pin.exp3(PI * unit(rng))  # angle π: either logarithm, the exponential is M again
    M = pin.SE3(R_pi, rng.normal(size=3))
    np.testing.assert_allclose(H(impl.exp6(impl.log6(M))), M.homogeneous, atol=1e-13)


# --- Jacobians ----------------------------------------------------------------------------------------------

STEP = 1e-6


def central(f, x: np.ndarray, n: int) -> np.ndarray:
    return np.column_stack([(f(x + STEP * e) - f(x - STEP * e)) / (2 * STEP) for e in np.eye(n)])


def jacobian_inputs(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Rotation parts at 0, 1e-9, 1e-5, generic and π − 1e-3 (far enough from π for a finite difference)."""
    out = []
    for angle in [0.0, 1e-9, 1e-5, 0.4, 1.5, 2.5, PI - 1e-3]:
        w = angle * unit(rng)
        out.append(w if n == 3 else np.concatenate([rng.normal(size=3), w]))
    return out


@pytest.mark.parametrize("impl", IMPLS)
def test_jexp3_against_finite_differences(impl, rng):
    for w in jacobian_inputs(rng, 3):
        R = pin.exp3(w)
        fd = central(lambda x, R=R: pin.log3(R.T @ pin.exp3(x)), w, 3)
        np.testing.assert_allclose(impl.jexp3(w), fd, atol=1e-8)


@pytest.mark.parametrize("impl", IMPLS)
def test_jlog3_against_finite_differences(impl, rng):
    for w in jacobian_inputs(rng, 3):
        R = pin.exp3(w)
        fd = central(lambda d, R=R: pin.log3(R @ pin.exp3(d)), np.zeros(3), 3)
        np.testing.assert_allclose(impl.jlog3(R), fd, atol=1e-8)
        np.testing.assert_allclose(impl.jlog3(R) @ impl.jexp3(w), np.eye(3), atol=1e-12)


@pytest.mark.parametrize("impl", IMPLS)
def test_jexp6_against_finite_differences(impl, rng):
    for nu in jacobian_inputs(rng, 6):
        Minv = pin.exp6(nu).inverse()
        fd = central(lambda x, Minv=Minv: pin.log6(Minv * pin.exp6(x)).vector, nu, 6)
        np.testing.assert_allclose(impl.jexp6(nu), fd, atol=1e-8)


@pytest.mark.parametrize("impl", IMPLS)
def test_jlog6_against_finite_differences(impl, rng):
    for nu in jacobian_inputs(rng, 6):
        M = pin.exp6(nu)
        fd = central(lambda d, M=M: pin.log6(M * pin.exp6(d)).vector, np.zeros(6), 6)
        np.testing.assert_allclose(impl.jlog6(M.homogeneous), fd, atol=1e-8)
        np.testing.assert_allclose(impl.jlog6(M) @ impl.jexp6(nu), np.eye(6), atol=1e-11)


def integral_right_jacobian(nu: np.ndarray) -> np.ndarray:
    """J_r(ν) = ∫₀¹ Ad(exp(−sν)) ds by 30-point Gauss–Legendre (exact to rounding for these ν)."""
    x, weights = np.polynomial.legendre.leggauss(30)
    return sum(
        0.5 * wi * textbook.adjoint(scipy.linalg.expm(twist_matrix(-0.5 * (xi + 1) * nu)))
        for xi, wi in zip(x, weights, strict=True)
    )


@pytest.mark.parametrize("angle", [1e-4, 3e-4, 1e-3, 1e-2, 0.1, 1.0])
def test_textbook_se3_jacobians_stay_exact_at_small_angles(angle, rng):
    for _ in range(3):
        nu = np.concatenate([rng.normal(size=3), angle * unit(rng)])
        J = integral_right_jacobian(nu)
        np.testing.assert_allclose(textbook.jexp6(nu), J, atol=1e-13)
        np.testing.assert_allclose(textbook.jlog6(textbook.exp6(nu)), np.linalg.inv(J), atol=1e-13)


@pytest.mark.xfail(strict=True, reason="Pinocchio 4.1 Jexp6/Jlog6 lose 5-6 digits near ‖w‖ = 3e-4")
def test_pinocchio_se3_jacobians_at_small_angles(rng):
    nu = np.concatenate([rng.normal(size=3), 3e-4 * unit(rng)])
    J = integral_right_jacobian(nu)
    np.testing.assert_allclose(pin.Jexp6(nu), J, atol=1e-9)
