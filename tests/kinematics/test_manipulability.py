"""Yoshikawa's manipulability w = √det(J Jᵀ): fast vs textbook, the planar 2R closed form l₁ l₂ |sin q₂|, zero at
singularities (never NaN), invariance under the change of reference that only rotates rows, typed errors."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import cached_robot

import robokit
from robokit import kinematics as fast
from robokit.errors import DimensionError, FrameNotFound, InvalidArgument, NonFiniteInput
from robokit.textbook import kinematics as textbook

IMPLS = [fast.manipulability, textbook.manipulability]
IDS = ["fast", "textbook"]
PARTS = ("translation", "rotation", "full")
#: the link lengths of models/planar_2r.urdf [m] (joint2 at x = 1, ee at x = 0.8 on link2)
L1, L2 = 1.0, 0.8


@pytest.mark.parametrize("part", PARTS)
@pytest.mark.parametrize(("name", "frame"), [("panda", "panda_hand"), ("ur5", "tool0"), ("planar_3r", "ee")])
def test_fast_and_textbook_agree(name: str, frame: str, part: str) -> None:
    robot = cached_robot(name)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = robot.random_configuration(rng)
        a = fast.manipulability(robot, q, frame, part=part)
        b = textbook.manipulability(robot, q, frame, part=part)
        assert a >= 0.0
        assert a == pytest.approx(b, rel=1e-7, abs=1e-12)


@pytest.mark.parametrize("impl", IMPLS, ids=IDS)
def test_planar_2r_closed_form(impl) -> None:  # type: ignore[no-untyped-def]
    """The arm moves in the x-z plane: the 3 linear rows have rank ≤ 2 = nv, and w is the area factor of the
    in-plane 2 × 2 Jacobian, |det| = l₁ l₂ |sin q₂|, whatever q₁."""
    robot = cached_robot("planar_2r")
    for q1, q2 in [(0.0, 0.3), (0.7, 1.2), (-2.0, -2.5), (1.0, 0.5 * np.pi)]:
        q = np.array([q1, q2])
        expected = L1 * L2 * abs(np.sin(q2))
        assert impl(robot, q, "ee") == pytest.approx(expected, rel=1e-9)
        J = fast.frame_jacobian(robot, q, "ee", "local_world_aligned")[[0, 2]]  # the in-plane rows x, z
        assert abs(np.linalg.det(J)) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("impl", IMPLS, ids=IDS)
def test_zero_at_a_singularity_never_nan(impl) -> None:  # type: ignore[no-untyped-def]
    planar = cached_robot("planar_2r")
    for q2 in (0.0, np.pi, 1e-12):  # stretched, folded, and a hair away
        w = impl(planar, np.array([0.4, q2]), "ee")
        assert np.isfinite(w) and 0.0 <= w < 1e-11
    panda = cached_robot("panda")
    q = np.zeros(panda.nq)  # the Panda at zero: joints 1, 3, 5 and 7 on one vertical line (wrist singular)
    for part in PARTS:
        w = impl(panda, q, "panda_hand", part=part)
        assert np.isfinite(w) and w >= 0.0
    assert impl(panda, q, "panda_hand", part="full") < 1e-12


def test_the_measure_is_the_product_of_singular_values_and_the_gram_root() -> None:
    robot = cached_robot("panda")
    q = robot.random_configuration(3)
    J = fast.frame_jacobian(robot, q, "panda_hand", "local_world_aligned")
    for part, rows in (("translation", slice(0, 3)), ("rotation", slice(3, 6)), ("full", slice(0, 6))):
        Jp = J[rows]
        assert fast.manipulability(robot, q, "panda_hand", part=part) == pytest.approx(
            np.sqrt(np.linalg.det(Jp @ Jp.T)), rel=1e-9
        )


@pytest.mark.parametrize("part", PARTS)
def test_local_and_world_aligned_give_the_same_measure(part: str) -> None:
    robot = cached_robot("ur5")
    q = robot.random_configuration(11)
    a = fast.manipulability(robot, q, "tool0", part=part, reference="local")
    b = fast.manipulability(robot, q, "tool0", part=part)
    assert a == pytest.approx(b, rel=1e-9)


def test_a_frame_on_the_universe_cannot_move() -> None:
    robot = cached_robot("panda")
    for impl in IMPLS:
        assert impl(robot, robot.q0, "universe") == 0.0


def test_a_robot_without_joints() -> None:
    import pinocchio as pin

    model = pin.Model()
    model.addFrame(pin.Frame("tip", 0, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    robot = robokit.Robot(model)
    for impl in IMPLS:
        assert impl(robot, np.zeros(0), "tip") == 0.0


@pytest.mark.parametrize("impl", IMPLS, ids=IDS)
def test_bad_inputs_raise_typed_errors(impl) -> None:  # type: ignore[no-untyped-def]
    robot = cached_robot("planar_2r")
    q = np.array([0.1, 0.2])
    with pytest.raises(FrameNotFound, match="closest"):
        impl(robot, q, "eee")
    with pytest.raises(DimensionError):
        impl(robot, np.zeros(3), "ee")
    with pytest.raises(NonFiniteInput):
        impl(robot, np.array([np.nan, 0.0]), "ee")
    with pytest.raises(InvalidArgument, match="part"):
        impl(robot, q, "ee", part="linear")
    with pytest.raises(InvalidArgument, match="reference"):
        impl(robot, q, "ee", reference="body")
    with pytest.raises(InvalidArgument):
        impl("planar_2r", q, "ee")
