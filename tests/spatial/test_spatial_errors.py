"""Chapter 2: every bad input raises the typed robokit error; ``project=True`` repairs a drifted rotation."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import robokit.spatial as fast
import robokit.textbook.spatial as textbook
from robokit import _validate
from robokit.errors import (
    DimensionError,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    NotARotation,
    RobokitError,
)

IMPLS = [pytest.param(fast, id="fast"), pytest.param(textbook, id="textbook")]
P = np.array([0.1, -0.2, 0.3])

# Every function that takes a rotation: how to call it with the rotation R (any keyword passed through).
ROTATION_CALLS = {
    "matrix_to_rpy": lambda m, R, **kw: m.matrix_to_rpy(R, **kw),
    "matrix_to_quat": lambda m, R, **kw: m.matrix_to_quat(R, **kw),
    "matrix_to_axis_angle": lambda m, R, **kw: m.matrix_to_axis_angle(R, **kw),
    "log3": lambda m, R, **kw: m.log3(R, **kw),
    "jlog3": lambda m, R, **kw: m.jlog3(R, **kw),
    "homogeneous": lambda m, R, **kw: m.homogeneous(R, P, **kw),
    "rotation_distance.R1": lambda m, R, **kw: m.rotation_distance(R, np.eye(3), **kw),
    "rotation_distance.R2": lambda m, R, **kw: m.rotation_distance(np.eye(3), R, **kw),
}


def pose_of(R: np.ndarray) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3], M[:3, 3] = R, P
    return M


# Every function that takes a pose: how to call it with the 4×4 matrix M.
POSE_CALLS = {
    "log6": lambda m, M, **kw: m.log6(M, **kw),
    "jlog6": lambda m, M, **kw: m.jlog6(M, **kw),
    "se3_inverse": lambda m, M, **kw: m.se3_inverse(M, **kw),
    "compose.M1": lambda m, M, **kw: m.compose(M, np.eye(4), **kw),
    "compose.M2": lambda m, M, **kw: m.compose(np.eye(4), M, **kw),
    "act": lambda m, M, **kw: m.act(M, P, **kw),
    "adjoint": lambda m, M, **kw: m.adjoint(M, **kw),
    "pose_distance.M1": lambda m, M, **kw: m.pose_distance(M, np.eye(4), **kw),
    "pose_distance.M2": lambda m, M, **kw: m.pose_distance(np.eye(4), M, **kw),
}


def flat(x) -> np.ndarray:
    """Any result (array, float, pin.SE3, AxisAngle) as one flat array."""
    if isinstance(x, tuple):
        return np.concatenate([flat(v) for v in x])
    return np.ravel(x.homogeneous if isinstance(x, pin.SE3) else x)


def reflection() -> np.ndarray:
    return np.diag([1.0, 1.0, -1.0])


def sheared(rng: np.random.Generator, size: float) -> np.ndarray:
    return pin.exp3(rng.normal(size=3)) + size * rng.normal(size=(3, 3))


def test_errors_are_typed_and_builtin():
    for error in (DimensionError, InvalidConfiguration, NonFiniteInput, NotARotation):
        assert issubclass(error, RobokitError) and issubclass(error, ValueError)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("call", ROTATION_CALLS.values(), ids=ROTATION_CALLS.keys())
def test_bad_rotations_raise(impl, call, rng):
    with pytest.raises(NotARotation, match="det") as info:
        call(impl, reflection())
    assert info.value.determinant == pytest.approx(-1.0)
    with pytest.raises(NotARotation, match="not orthonormal") as info:
        call(impl, sheared(rng, 1e-3))
    assert info.value.orthogonality_defect > 1e-4
    R = pin.exp3(rng.normal(size=3))
    R[1, 2] = np.nan
    with pytest.raises(NonFiniteInput):
        call(impl, R)
    for shape in [(3,), (3, 4), (4, 4), (2, 3, 3)]:
        with pytest.raises(DimensionError):
            call(impl, np.zeros(shape))
    with pytest.raises(InvalidArgument, match="real numbers"):
        call(impl, "not a matrix")


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("call", POSE_CALLS.values(), ids=POSE_CALLS.keys())
def test_bad_poses_raise(impl, call, rng):
    with pytest.raises(NotARotation):
        call(impl, pose_of(reflection()))
    with pytest.raises(NotARotation):
        call(impl, pose_of(sheared(rng, 1e-3)))
    M = pose_of(np.eye(3))
    M[3] = [0.0, 0.0, 1.0, 1.0]
    with pytest.raises(InvalidConfiguration, match="last row"):
        call(impl, M)
    M = pose_of(np.eye(3))
    M[0, 3] = np.inf
    with pytest.raises(NonFiniteInput):
        call(impl, M)
    for shape in [(3, 3), (4,), (4, 3)]:
        with pytest.raises(DimensionError):
            call(impl, np.zeros(shape))


@pytest.mark.parametrize("impl", IMPLS)
def test_bad_vectors_and_scalars_raise(impl):
    bad_shapes = [
        (impl.skew, (np.zeros(4),)),
        (impl.unskew, (np.zeros((3, 4)),)),
        (impl.rpy_to_matrix, (np.zeros(2),)),
        (impl.quat_to_matrix, (np.array([0.0, 0.0, 1.0]),)),
        (impl.axis_angle_to_matrix, (np.zeros(4), 0.1)),
        (impl.axis_angle_to_matrix, (np.array([1.0, 0, 0]), np.zeros(2))),
        (impl.exp3, (np.zeros(6),)),
        (impl.jexp3, (np.zeros(2),)),
        (impl.exp6, (np.zeros(5),)),
        (impl.jexp6, (np.zeros((6, 1)),)),
        (impl.homogeneous, (np.eye(3), np.zeros(4))),
        (impl.act, (np.eye(4), np.zeros((5, 2)))),
        (impl.act, (np.eye(4), np.zeros((2, 3, 3)))),
        (impl.rot_x, (np.zeros(2),)),
    ]
    for function, args in bad_shapes:
        with pytest.raises(DimensionError):
            function(*args)
    for function, args in [
        (impl.skew, (np.array([0.0, np.nan, 0.0]),)),
        (impl.exp3, (np.array([0.0, np.nan, 0.0]),)),
        (impl.exp6, (np.array([0.0, 0, 0, 0, np.inf, 0]),)),
        (impl.jexp6, (np.full(6, np.nan),)),
        (impl.rpy_to_matrix, (np.array([np.nan, 0, 0]),)),
        (impl.quat_to_matrix, (np.array([0.0, 0, np.nan, 1.0]),)),
        (impl.axis_angle_to_matrix, (np.array([1.0, 0, 0]), math.nan)),
        (impl.rot_y, (math.inf,)),
        (impl.act, (np.eye(4), np.array([[0.0, 0, 0], [0, np.nan, 0]]))),
        (impl.unskew, (np.full((3, 3), np.nan),)),
    ]:
        with pytest.raises(NonFiniteInput):
            function(*args)
    for angle in ("ninety degrees", "0.5", True, np.bool_(False), None, [0.5]):
        with pytest.raises(InvalidArgument, match="angle: expected a real number"):
            impl.rot_z(angle)


@pytest.mark.parametrize("impl", IMPLS)
def test_non_unit_quaternions_and_axes_raise_unless_normalized(impl):
    with pytest.raises(InvalidConfiguration, match="normalize=True"):
        impl.quat_to_matrix(np.array([0.0, 0.0, 0.0, 2.0]))
    with pytest.raises(InvalidConfiguration, match="normalize=True"):
        impl.quat_to_matrix(np.array([0.0, 0.0, 0.0, 1.0 + 2e-6]))
    with pytest.raises(InvalidConfiguration, match="normalize=True"):
        impl.axis_angle_to_matrix(np.array([0.0, 0.0, 0.5]), 1.0)
    for normalize in (False, True):
        with pytest.raises(InvalidConfiguration, match="zero"):
            impl.quat_to_matrix(np.zeros(4), normalize=normalize)
        with pytest.raises(InvalidConfiguration, match="zero"):
            impl.axis_angle_to_matrix(np.zeros(3), 1.0, normalize=normalize)


def test_textbook_unskew_rejects_non_skew_matrices():
    with pytest.raises(InvalidConfiguration, match="skew-symmetric"):
        textbook.unskew(np.eye(3))
    W = pin.skew(np.array([1.0, 2.0, 3.0]))
    W[0, 0] = 1e-6
    with pytest.raises(InvalidConfiguration):
        textbook.unskew(W)


# --- project=True -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("call", ROTATION_CALLS.values(), ids=ROTATION_CALLS.keys())
def test_project_accepts_a_drifted_rotation(impl, call, rng):
    R_true = pin.exp3(rng.normal(size=3))
    R_drift = R_true + 1e-4 * rng.normal(size=(3, 3))
    with pytest.raises(NotARotation):
        call(impl, R_drift)
    R_near = _validate.project_to_rotation(R_drift)
    np.testing.assert_allclose(flat(call(impl, R_drift, project=True)), flat(call(impl, R_near)), atol=1e-12)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("call", POSE_CALLS.values(), ids=POSE_CALLS.keys())
def test_project_accepts_a_drifted_pose(impl, call, rng):
    M_drift = pose_of(pin.exp3(rng.normal(size=3)) + 1e-4 * rng.normal(size=(3, 3)))
    M_near = pose_of(_validate.project_to_rotation(M_drift[:3, :3]))
    expected = flat(call(impl, M_near))
    np.testing.assert_allclose(flat(call(impl, M_drift, project=True)), expected, atol=1e-12)
    if impl is fast:  # a pin.SE3 holding a drifted rotation is projected too
        np.testing.assert_allclose(flat(call(impl, pin.SE3(M_drift), project=True)), expected, atol=1e-12)


@pytest.mark.parametrize("impl", IMPLS)
def test_project_returns_the_nearest_rotation(impl, rng):
    for _ in range(10):
        R_true = pin.exp3(rng.normal(size=3))
        R_drift = R_true + 1e-3 * rng.normal(size=(3, 3))
        R = impl.homogeneous(R_drift, P, project=True)[:3, :3]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        assert np.linalg.norm(R - R_drift) <= np.linalg.norm(R_true - R_drift)
        for _ in range(5):  # no other rotation nearby is closer
            other = R @ pin.exp3(1e-4 * rng.normal(size=3))
            assert np.linalg.norm(R - R_drift) <= np.linalg.norm(other - R_drift)


# -- inputs found by review: huge values, pin.SE3 holding a non-rotation, gimbal-lock neighbourhood ------------


@pytest.mark.parametrize("impl", [fast, textbook], ids=["fast", "textbook"])
def test_huge_rotation_vectors_raise(impl) -> None:
    for fn, x in (
        (impl.exp3, [1e200, 0, 0]),
        (impl.jexp3, [0, 1e9, 0]),
        (impl.exp6, [0, 0, 0, 1e200, 0, 0]),
        (impl.jexp6, [0, 0, 0, 0, 0, 1e9]),
    ):
        with pytest.raises(InvalidConfiguration, match="too large"):
            fn(np.array(x, dtype=float))


@pytest.mark.parametrize("impl", [fast, textbook], ids=["fast", "textbook"])
def test_normalize_huge_and_tiny_axes(impl) -> None:
    R = impl.axis_angle_to_matrix([1e200, 0, 0], 1.0, normalize=True)
    np.testing.assert_allclose(R, pin.exp3(np.array([1.0, 0, 0])), atol=1e-15)
    np.testing.assert_allclose(
        impl.quat_to_matrix([1e200, 0, 0, 0], normalize=True), np.diag([1.0, -1, -1]), atol=1e-15
    )
    np.testing.assert_allclose(
        impl.quat_to_matrix([0, 0, 1e-200, 0], normalize=True), np.diag([-1.0, -1, 1]), atol=1e-15
    )


def test_fast_path_checks_the_rotation_inside_a_pin_se3() -> None:
    bad = pin.SE3(np.diag([2.0, 1.0, 1.0]), np.zeros(3))
    for fn in (
        fast.log6,
        fast.jlog6,
        fast.se3_inverse,
        fast.adjoint,
        lambda M: fast.compose(M, M),
        lambda M: fast.act(M, np.zeros(3)),
        lambda M: fast.pose_distance(M, pin.SE3.Identity()),
    ):
        with pytest.raises(NotARotation):
            fn(bad)
    near = pin.SE3(pin.exp3(np.array([0.1, 0.2, 0.3])) + 1e-4, np.zeros(3))
    assert np.allclose(fast.log6(near, project=True)[3:], [0.1, 0.2, 0.3], atol=1e-3)


@pytest.mark.parametrize("impl", [fast, textbook], ids=["fast", "textbook"])
@pytest.mark.parametrize("gap", [1e-15, 1e-13, 1e-12, 1e-10, 1e-9, 1e-7])
def test_rpy_round_trip_near_gimbal_lock(impl, gap: float, rng) -> None:
    for _ in range(50):
        roll, yaw = rng.uniform(-np.pi, np.pi, 2)
        for pitch in (np.pi / 2 - gap, -np.pi / 2 + gap):
            R = pin.rpy.rpyToMatrix(roll, pitch, yaw)
            np.testing.assert_allclose(impl.rpy_to_matrix(impl.matrix_to_rpy(R)), R, atol=1e-13)
