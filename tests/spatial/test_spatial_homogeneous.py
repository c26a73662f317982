"""Chapter 2, SE(3) as homogeneous matrices (§2.6): group axioms, action on points, adjoint, distances."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import robokit.spatial as fast
import robokit.textbook.spatial as textbook

IMPLS = [pytest.param(fast, id="fast"), pytest.param(textbook, id="textbook")]


def unit(rng: np.random.Generator, n: int = 3) -> np.ndarray:
    x = rng.normal(size=n)
    return x / np.linalg.norm(x)


def H(M) -> np.ndarray:
    return M.homogeneous if isinstance(M, pin.SE3) else np.asarray(M)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    return pin.Quaternion(unit(rng, 4)).matrix()


def random_pose(impl, rng: np.random.Generator) -> np.ndarray:
    return impl.homogeneous(random_rotation(rng), rng.normal(size=3))


def assert_in_se3(M: np.ndarray) -> None:
    assert M.shape == (4, 4)
    np.testing.assert_array_equal(M[3], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(M[:3, :3].T @ M[:3, :3], np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(M[:3, :3]) - 1.0) < 1e-14


@pytest.mark.parametrize("impl", IMPLS)
def test_homogeneous_layout(impl, rng):
    R, p = random_rotation(rng), rng.normal(size=3)
    M = impl.homogeneous(R, p)
    assert isinstance(M, np.ndarray)
    np.testing.assert_array_equal(M[:3, :3], R)
    np.testing.assert_array_equal(M[:3, 3], p)
    np.testing.assert_array_equal(M[3], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(M, pin.SE3(R, p).homogeneous, atol=0)


@pytest.mark.parametrize("impl", IMPLS)
def test_so3_group_axioms(impl, rng):
    for _ in range(20):
        A, B, C = (impl.exp3(rng.uniform(0, math.pi) * unit(rng)) for _ in range(3))
        R = A @ B  # closure
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert abs(np.linalg.det(R) - 1.0) < 1e-14
        np.testing.assert_allclose(impl.log3(R), fast.log3(R), atol=1e-12)  # accepted as a rotation
        np.testing.assert_array_equal(impl.exp3(np.zeros(3)), np.eye(3))  # identity
        np.testing.assert_allclose(impl.log3(A @ A.T), np.zeros(3), atol=1e-15)  # inverse = transpose
        w = impl.log3(A)
        np.testing.assert_allclose(impl.exp3(-w), A.T, atol=1e-14)
        np.testing.assert_allclose((A @ B) @ C, A @ (B @ C), atol=1e-14)  # associativity


@pytest.mark.parametrize("impl", IMPLS)
def test_se3_group_axioms(impl, rng):
    I4 = np.eye(4)
    for _ in range(20):
        A, B, C = (random_pose(impl, rng) for _ in range(3))
        AB = H(impl.compose(A, B))
        assert_in_se3(AB)  # closure
        np.testing.assert_allclose(AB, A @ B, atol=1e-14)
        np.testing.assert_allclose(H(impl.compose(A, I4)), A, atol=0)  # identity
        np.testing.assert_allclose(H(impl.compose(I4, A)), A, atol=0)
        Ainv = H(impl.se3_inverse(A))  # inverse
        assert_in_se3(Ainv)
        np.testing.assert_allclose(Ainv, np.linalg.inv(A), atol=1e-14)
        np.testing.assert_allclose(H(impl.compose(A, Ainv)), I4, atol=1e-14)
        np.testing.assert_allclose(H(impl.compose(Ainv, A)), I4, atol=1e-14)
        np.testing.assert_allclose(  # associativity
            H(impl.compose(impl.compose(A, B), C)), H(impl.compose(A, impl.compose(B, C))), atol=1e-13
        )


@pytest.mark.parametrize("impl", IMPLS)
def test_compose_accepts_pin_se3_and_arrays(impl, rng):
    A, B = pin.SE3.Random(), pin.SE3.Random()
    expected = (A * B).homogeneous
    np.testing.assert_allclose(H(impl.compose(A, B)), expected, atol=1e-14)
    np.testing.assert_allclose(H(impl.compose(A.homogeneous, B)), expected, atol=1e-14)
    np.testing.assert_allclose(H(impl.compose(A, B.homogeneous)), expected, atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
def test_act_on_one_and_many_points(impl, rng):
    M, M2 = random_pose(impl, rng), random_pose(impl, rng)
    p = rng.normal(size=3)
    out = impl.act(M, p)
    assert out.shape == (3,)
    np.testing.assert_allclose(out, (M @ np.append(p, 1.0))[:3], atol=1e-14)
    P = rng.normal(size=(7, 3))
    out = impl.act(M, P)
    assert out.shape == (7, 3)
    for i in range(7):
        np.testing.assert_allclose(out[i], impl.act(M, P[i]), atol=1e-14)
    np.testing.assert_allclose(impl.act(impl.compose(M, M2), P), impl.act(M, impl.act(M2, P)), atol=1e-13)
    assert impl.act(M, np.zeros((0, 3))).shape == (0, 3)
    # rigid: distances between points are preserved (§2.6.1)
    np.testing.assert_allclose(np.linalg.norm(out[0] - out[1]), np.linalg.norm(P[0] - P[1]), atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
def test_adjoint_is_pinocchio_action_and_a_homomorphism(impl, rng):
    for _ in range(10):
        A, B = pin.SE3.Random(), pin.SE3.Random()
        Ad = impl.adjoint(A.homogeneous)
        assert Ad.shape == (6, 6)
        np.testing.assert_allclose(Ad, A.action, atol=1e-14)
        np.testing.assert_allclose(impl.adjoint(impl.compose(A, B)), Ad @ impl.adjoint(B), atol=1e-13)
        np.testing.assert_allclose(impl.adjoint(impl.se3_inverse(A)), np.linalg.inv(Ad), atol=1e-12)
        nu = rng.normal(size=6)  # exp(Ad_M ν) = M exp(ν) M⁻¹
        np.testing.assert_allclose(
            H(impl.exp6(Ad @ nu)), A.homogeneous @ H(impl.exp6(nu)) @ A.inverse().homogeneous, atol=1e-12
        )


# --- distances (§2.5, §2.6.3) -------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
def test_rotation_distance_is_a_bi_invariant_metric(impl, rng):
    for _ in range(30):
        R1, R2, R3, A, B = (random_rotation(rng) for _ in range(5))
        d12 = impl.rotation_distance(R1, R2)
        assert 0.0 < d12 <= math.pi
        assert impl.rotation_distance(R1, R1) == pytest.approx(0.0, abs=1e-15)
        # abs 1e-10: Pinocchio's log3 is good to ~4e-11 only, just below π (see test_spatial_exp_log)
        assert impl.rotation_distance(R2, R1) == pytest.approx(d12, abs=1e-10)
        assert impl.rotation_distance(R1, R3) <= d12 + impl.rotation_distance(R2, R3) + 1e-10
        assert impl.rotation_distance(A @ R1 @ B, A @ R2 @ B) == pytest.approx(d12, abs=1e-10)
    for angle in [1e-9, 1e-5, 1.0, math.pi - 1e-9]:
        R = random_rotation(rng)
        assert impl.rotation_distance(R, R @ impl.exp3(angle * unit(rng))) == pytest.approx(angle, rel=1e-8)


@pytest.mark.parametrize("impl", IMPLS)
def test_pose_distance_symmetric_zero_and_left_invariant(impl, rng):
    for _ in range(30):
        M1, M2, A = (random_pose(impl, rng) for _ in range(3))
        d12 = impl.pose_distance(M1, M2)
        assert d12 > 0.0
        assert impl.pose_distance(M1, M1) == pytest.approx(0.0, abs=1e-15)
        assert impl.pose_distance(M2, M1) == pytest.approx(d12, abs=1e-13)
        assert impl.pose_distance(A @ M1, A @ M2) == pytest.approx(d12, abs=1e-12)
        nu = rng.normal(size=6) * [1, 1, 1, 0.5, 0.5, 0.5]
        assert impl.pose_distance(M1, H(impl.compose(M1, impl.exp6(nu)))) == pytest.approx(np.linalg.norm(nu))


@pytest.mark.parametrize("impl", IMPLS)
def test_pose_distance_is_not_a_metric(impl):
    """‖log6(M1⁻¹M2)‖ can break the triangle inequality: a rotation by 3 rad about z and a 10 m shift."""
    shift = impl.homogeneous(np.eye(3), [10.0, 0.0, 0.0])
    turn_and_shift = impl.homogeneous(impl.rot_z(3.0), [10.0, 0.0, 0.0])
    direct = impl.pose_distance(np.eye(4), turn_and_shift)
    via = impl.pose_distance(np.eye(4), shift) + impl.pose_distance(shift, turn_and_shift)
    assert via == pytest.approx(13.0)
    assert direct > via + 1.0
