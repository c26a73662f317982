"""§2.3.1: ``matrix_to_rpy`` keeps its documented ranges — pitch in [−π/2, π/2], roll and yaw in (−π, π] — on
every rotation, including the 24 axis-aligned ones whose zero entries make ``atan2`` return −π (issue 11 §5).

Both implementations (fast = Pinocchio-backed, textbook = numpy from the notes) run every test.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest

import robokit.spatial as fast
import robokit.textbook.spatial as textbook
from robokit._conventions import half_open_angle

IMPLS = [pytest.param(fast, id="fast"), pytest.param(textbook, id="textbook")]


def axis_aligned_rotations() -> list[np.ndarray]:
    """The 24 rotations that map each coordinate axis onto a signed coordinate axis: the signed permutation
    matrices of determinant +1 (the rotation group of the cube)."""
    rotations = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            R = np.zeros((3, 3))
            R[range(3), perm] = signs
            if np.linalg.det(R) > 0:
                rotations.append(R)
    return rotations


AXIS_ALIGNED = axis_aligned_rotations()


def with_signed_zeros(R: np.ndarray) -> list[np.ndarray]:
    """``R`` with each of its six zero entries as +0.0 or −0.0: the 64 bit patterns of the same rotation."""
    zeros = list(zip(*np.nonzero(R == 0.0), strict=True))
    variants = []
    for pattern in itertools.product((0.0, -0.0), repeat=len(zeros)):
        S = R.copy()
        for (i, j), z in zip(zeros, pattern, strict=True):
            S[i, j] = z
        variants.append(S)
    return variants


def assert_in_range(rpy: np.ndarray) -> None:
    roll, pitch, yaw = rpy.tolist()
    assert -math.pi / 2 <= pitch <= math.pi / 2, rpy
    assert -math.pi < roll <= math.pi, rpy
    assert -math.pi < yaw <= math.pi, rpy


def test_there_are_24_axis_aligned_rotations():
    assert len(AXIS_ALIGNED) == 24
    assert len({R.tobytes() for R in AXIS_ALIGNED}) == 24
    for R in AXIS_ALIGNED:
        np.testing.assert_array_equal(R.T @ R, np.eye(3))


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("index", range(24))
def test_axis_aligned_rotations_in_range_and_round_trip(impl, index):
    R = AXIS_ALIGNED[index]
    rpy = impl.matrix_to_rpy(R)
    assert_in_range(rpy)
    np.testing.assert_allclose(impl.rpy_to_matrix(rpy), R, atol=1e-15)
    # the angles are multiples of π/2
    np.testing.assert_allclose(rpy / (math.pi / 2), np.round(rpy / (math.pi / 2)), atol=1e-15)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize(
    "R",
    [
        [[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
        [[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]],
        [[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]],
    ],
    ids=["roll", "yaw-pitch-down", "yaw-pitch-up"],
)
def test_the_reported_rotations_give_pi_not_minus_pi(impl, R):
    rpy = impl.matrix_to_rpy(R)
    assert math.pi in rpy.tolist()
    assert_in_range(rpy)


@pytest.mark.parametrize("impl", IMPLS)
def test_every_signed_zero_pattern_stays_in_range(impl):
    """−0.0 and +0.0 are the same number to the caller; they must give angles in the same range."""
    for R in AXIS_ALIGNED:
        expected = impl.matrix_to_rpy(R)
        for S in with_signed_zeros(R):
            rpy = impl.matrix_to_rpy(S)
            assert_in_range(rpy)
            np.testing.assert_allclose(impl.rpy_to_matrix(rpy), R, atol=1e-15)
            np.testing.assert_allclose(rpy, expected, atol=1e-15)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("axis", range(3))
def test_half_turns_built_from_angles_stay_in_range(impl, axis):
    """A half turn from ``rpy_to_matrix`` has entries ±sin π = ±1.2e-16, for which atan2 rounds to ±π."""
    for sign in (1.0, -1.0):
        angles = np.zeros(3)
        angles[axis] = sign * math.pi if axis != 1 else sign * math.pi / 2
        R = impl.rpy_to_matrix(angles)
        for S in (R, R.T):
            rpy = impl.matrix_to_rpy(S)
            assert_in_range(rpy)
            np.testing.assert_allclose(impl.rpy_to_matrix(rpy), S, atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
def test_random_rotations_round_trip_in_range(impl, rng):
    for _ in range(200):
        x = rng.normal(size=4)
        R = pin.Quaternion(x / np.linalg.norm(x)).matrix()
        rpy = impl.matrix_to_rpy(R)
        assert_in_range(rpy)
        np.testing.assert_allclose(impl.rpy_to_matrix(rpy), R, atol=1e-12)


@pytest.mark.parametrize("impl", IMPLS)
def test_angles_on_the_grid_of_quarter_turns(impl):
    """Every (roll, pitch, yaw) on the grid of multiples of π/2 (pitch within ±π/2): in range, round trip."""
    quarter = [k * math.pi / 2 for k in range(-2, 3)]
    for roll, pitch, yaw in itertools.product(quarter, quarter[1:-1], quarter):
        R = impl.rpy_to_matrix([roll, pitch, yaw])
        rpy = impl.matrix_to_rpy(R)
        assert_in_range(rpy)
        np.testing.assert_allclose(impl.rpy_to_matrix(rpy), R, atol=1e-14)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_at_and_near_gimbal_lock_in_range(impl, sign, rng):
    """Pitch ±π/2 exactly and within 1e-17 … 1e-3 of it (cos β around the gimbal-lock threshold), roll and
    yaw drawn over the whole circle, ±π included: the ranges hold and the matrix is reproduced."""
    edges = [-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi]
    cases = [(g, sign * math.pi / 2, a) for g in edges for a in edges]
    for _ in range(300):
        g, a = rng.uniform(-math.pi, math.pi, 2)
        cases.append((g, sign * (math.pi / 2 - 10.0 ** rng.uniform(-17, -3)), a))
    for rpy_in in cases:
        R = fast.rpy_to_matrix(np.array(rpy_in))
        rpy = impl.matrix_to_rpy(R)
        assert_in_range(rpy)
        np.testing.assert_allclose(impl.rpy_to_matrix(rpy), R, atol=1e-9)


def test_half_open_angle():
    assert half_open_angle(-math.pi) == math.pi
    assert half_open_angle(math.pi) == math.pi
    assert half_open_angle(-3.0) == -3.0
    assert half_open_angle(0.0) == 0.0
    assert half_open_angle(math.atan2(-0.0, -1.0)) == math.pi
    assert half_open_angle(math.atan2(-1e-16, -1.0)) == math.pi
