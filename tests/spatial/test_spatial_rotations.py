"""Chapter 2, rotation representations (§2.3–2.4): hat map, R_X/R_Y/R_Z, rpy, quaternions, axis-angle.

Every test runs on both implementations (fast = Pinocchio-backed, textbook = numpy from the notes).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import robokit.spatial as fast
import robokit.textbook.spatial as textbook

IMPLS = [pytest.param(fast, id="fast"), pytest.param(textbook, id="textbook")]
#: Angles [rad] where the closed forms are singular or cancel: 0, tiny, small, generic, near π, π.
ANGLES = [0.0, 1e-9, 1e-5, 0.3, 1.0, 2.0, math.pi - 1e-5, math.pi - 1e-9, math.pi]
GIMBAL = [math.pi / 2, -math.pi / 2, math.pi / 2 - 1e-8, -math.pi / 2 + 1e-8, math.pi / 2 - 1e-5]


def unit(rng: np.random.Generator, n: int = 3) -> np.ndarray:
    x = rng.normal(size=n)
    return x / np.linalg.norm(x)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    return pin.Quaternion(unit(rng, 4)).matrix()


def assert_rotation(R: np.ndarray, tol: float = 1e-12) -> None:
    assert R.shape == (3, 3)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=tol)
    assert abs(np.linalg.det(R) - 1.0) < tol


# --- §2.4 hat map -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
def test_skew_is_the_cross_product_and_unskew_inverts_it(impl, rng):
    for _ in range(20):
        w, x = rng.normal(size=3), rng.normal(size=3)
        W = impl.skew(w)
        np.testing.assert_allclose(W @ x, np.cross(w, x), atol=1e-15)
        np.testing.assert_array_equal(W, -W.T)
        np.testing.assert_array_equal(impl.unskew(W), w)


def test_fast_unskew_takes_the_skew_part_textbook_checks():
    A = np.arange(9.0).reshape(3, 3)
    np.testing.assert_allclose(fast.unskew(A), fast.unskew(0.5 * (A - A.T)))
    with pytest.raises(ValueError, match="skew-symmetric"):
        textbook.unskew(A)


# --- §2.3.1 elementary rotations and Euler angles -----------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("angle", [*ANGLES, -1.0, 4.0])
def test_elementary_rotations(impl, angle):
    for i, rot in enumerate((impl.rot_x, impl.rot_y, impl.rot_z)):
        R = rot(angle)
        e = np.eye(3)[i]
        assert_rotation(R)
        np.testing.assert_allclose(R @ e, e, atol=1e-15)  # the axis is fixed
        np.testing.assert_allclose(R, pin.AngleAxis(angle, e).matrix(), atol=1e-15)
    assert isinstance(impl.rot_x(np.float64(0.5)), np.ndarray)
    np.testing.assert_allclose(impl.rot_z(np.array(0.5)), impl.rot_z(0.5))


@pytest.mark.parametrize("impl", IMPLS)
def test_rpy_is_zyx_and_round_trips(impl, rng):
    for _ in range(50):
        rpy = np.array(
            [rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi / 2, np.pi / 2), rng.uniform(-np.pi, np.pi)]
        )
        R = impl.rpy_to_matrix(rpy)
        np.testing.assert_allclose(
            R, impl.rot_z(rpy[2]) @ impl.rot_y(rpy[1]) @ impl.rot_x(rpy[0]), atol=1e-15
        )
        np.testing.assert_allclose(R, pin.rpy.rpyToMatrix(rpy), atol=1e-15)
        np.testing.assert_allclose(impl.matrix_to_rpy(R), rpy, atol=1e-12)


@pytest.mark.parametrize("impl", IMPLS)
def test_matrix_to_rpy_ranges(impl, rng):
    for _ in range(50):
        rpy = impl.matrix_to_rpy(random_rotation(rng))
        assert -np.pi / 2 <= rpy[1] <= np.pi / 2
        assert -np.pi < rpy[0] <= np.pi and -np.pi < rpy[2] <= np.pi  # (−π, π], see test_spatial_rpy_range


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("pitch", GIMBAL)
def test_rpy_at_and_near_gimbal_lock(impl, pitch, rng):
    for _ in range(20):
        rpy = np.array([rng.uniform(-np.pi, np.pi), pitch, rng.uniform(-np.pi, np.pi)])
        R = impl.rpy_to_matrix(rpy)
        back = impl.matrix_to_rpy(R)
        np.testing.assert_allclose(impl.rpy_to_matrix(back), R, atol=1e-14)  # the rotation is recovered
        assert abs(back[1] - pitch) < 1e-7
        if math.cos(pitch) < 1e-9:  # at the lock: roll 0, the vertical rotation is all in the yaw
            assert back[0] == 0.0
            np.testing.assert_allclose(R, impl.rpy_to_matrix([0.0, back[1], back[2]]), atol=1e-14)
        else:  # near (not at) the lock the angles themselves stay accurate to ~1e-16 / cos β
            np.testing.assert_allclose(back, rpy, atol=1e-15 / math.cos(pitch) + 1e-12)


# --- §2.3.2 quaternions -------------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
def test_quaternion_round_trip_and_double_cover(impl, rng):
    for _ in range(50):
        q = unit(rng, 4)
        q *= np.sign(q[3])
        R = impl.quat_to_matrix(q)
        assert_rotation(R)
        np.testing.assert_allclose(R, pin.Quaternion(q).matrix(), atol=1e-15)  # (x, y, z, w) order
        np.testing.assert_allclose(impl.quat_to_matrix(-q), R, atol=1e-15)  # q and −q: the same rotation
        back = impl.matrix_to_quat(R)
        assert back[3] >= 0.0
        np.testing.assert_allclose(back, q, atol=1e-14)
        np.testing.assert_allclose(impl.matrix_to_quat(impl.quat_to_matrix(-q)), q, atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("angle", ANGLES)
def test_matrix_to_quat_at_special_angles(impl, angle, rng):
    axes = [*np.eye(3), -np.eye(3)[1], unit(rng), unit(rng)]
    for k in axes:
        R = pin.AngleAxis(angle, k).matrix()
        q = impl.matrix_to_quat(R)
        expected = np.append(math.sin(angle / 2) * k, math.cos(angle / 2))
        if angle == math.pi:  # w = 0 up to rounding: ±(k, 0), the sign is the tie-break's
            assert abs(q[3]) < 1e-15
            assert np.allclose(q, expected, atol=1e-14) or np.allclose(q, -expected, atol=1e-14)
        else:
            np.testing.assert_allclose(q, expected, atol=1e-14)
        np.testing.assert_allclose(impl.quat_to_matrix(q), R, atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
def test_matrix_to_quat_tie_break_at_w_zero(impl, rng):
    for k in [*np.eye(3), -np.eye(3)[2], np.array([0.0, -0.6, 0.8]), unit(rng), -unit(rng)]:
        R = 2.0 * np.outer(k, k) - np.eye(3)  # rotation by π about k, exactly symmetric: w = 0 exactly
        q = impl.matrix_to_quat(R)
        assert q[3] == 0.0
        first = q[:3][np.flatnonzero(np.abs(q[:3]) > 1e-12)[0]]
        assert first > 0.0
        np.testing.assert_allclose(np.abs(q[:3]), np.abs(k), atol=1e-15)


@pytest.mark.parametrize("impl", IMPLS)
def test_quat_to_matrix_normalize(impl, rng):
    q = unit(rng, 4)
    np.testing.assert_allclose(
        impl.quat_to_matrix(3.0 * q, normalize=True), impl.quat_to_matrix(q), atol=1e-15
    )
    assert_rotation(impl.quat_to_matrix(q * (1 + 5e-7)), tol=1e-14)  # within tolerance: rescaled anyway


# --- §2.3.2 axis-angle --------------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("angle", ANGLES)
def test_axis_angle_round_trip(impl, angle, rng):
    for k in [unit(rng) for _ in range(5)]:
        R = impl.axis_angle_to_matrix(k, angle)
        assert_rotation(R)
        np.testing.assert_allclose(R, pin.AngleAxis(angle, k).matrix(), atol=1e-15)
        np.testing.assert_allclose(
            R, impl.quat_to_matrix(np.append(math.sin(angle / 2) * k, math.cos(angle / 2)))
        )
        axis, theta = impl.matrix_to_axis_angle(R)
        assert 0.0 <= theta <= math.pi
        assert abs(np.linalg.norm(axis) - 1.0) < 1e-15
        assert abs(theta - angle) < 1e-14
        if angle == 0.0:
            np.testing.assert_array_equal(axis, [1.0, 0.0, 0.0])  # documented default
        elif angle == math.pi:
            assert np.allclose(axis, k, atol=1e-14) or np.allclose(axis, -k, atol=1e-14)
        else:
            np.testing.assert_allclose(axis, k, atol=1e-15 / angle + 1e-14)
        np.testing.assert_allclose(impl.axis_angle_to_matrix(axis, theta), R, atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
def test_axis_angle_normalize_and_negative_angle(impl, rng):
    k = unit(rng)
    R = impl.axis_angle_to_matrix(k, 0.7)
    np.testing.assert_allclose(impl.axis_angle_to_matrix(2.5 * k, 0.7, normalize=True), R, atol=1e-15)
    np.testing.assert_allclose(impl.axis_angle_to_matrix(-k, -0.7), R, atol=1e-15)
    result = impl.matrix_to_axis_angle(R)
    assert isinstance(result, fast.AxisAngle) and result.angle == pytest.approx(0.7, abs=1e-15)
