"""Bad inputs to the Chapter 3 functions raise robokit's typed errors, on the fast and the textbook path."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from conftest import cached_robot

from robokit import kinematics as fast
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    RobokitError,
)
from robokit.textbook import kinematics as textbook

IMPLS = pytest.mark.parametrize("impl", [fast, textbook], ids=["fast", "textbook"])


def _calls(impl: Any, robot: Any, frame: str) -> dict[str, Callable[[Any], object]]:
    """Every function of q, with the other arguments valid."""
    v = np.zeros(robot.nv)
    return {
        "forward_kinematics": lambda q: impl.forward_kinematics(robot, q),
        "frame_placement": lambda q: impl.frame_placement(robot, q, frame),
        "frame_jacobian": lambda q: impl.frame_jacobian(robot, q, frame, "world"),
        "frame_velocity": lambda q: impl.frame_velocity(robot, q, v, frame),
    }


@IMPLS
@pytest.mark.parametrize(("name", "frame"), [("panda", "panda_hand"), ("talos", "gripper_left_base_link")])
def test_wrong_shape(impl: Any, name: str, frame: str) -> None:
    robot = cached_robot(name)
    for fn in _calls(impl, robot, frame).values():
        for bad in (np.zeros(robot.nq - 1), np.zeros((robot.nq, 1)), np.zeros(0), [*robot.q0.tolist(), 0.0]):
            with pytest.raises(DimensionError) as err:
                fn(bad)
            assert err.value.expected == (robot.nq,)
            assert err.value.received == np.shape(bad)
            assert f"expected shape ({robot.nq},)" in str(err.value)


@IMPLS
@pytest.mark.parametrize(("name", "frame"), [("panda", "panda_hand"), ("talos", "gripper_left_base_link")])
def test_non_finite(impl: Any, name: str, frame: str) -> None:
    robot = cached_robot(name)
    for fn in _calls(impl, robot, frame).values():
        for index, value in ((0, np.nan), (robot.nq - 1, np.inf), (robot.nq // 2, -np.inf)):
            q = robot.q0.copy()
            q[index] = value
            with pytest.raises(NonFiniteInput, match=rf"indices \[{index}\]"):
                fn(q)
    v = np.zeros(robot.nv)
    v[-1] = np.nan
    with pytest.raises(NonFiniteInput):
        impl.frame_velocity(robot, robot.q0, v, frame)
    with pytest.raises(DimensionError):
        impl.frame_velocity(robot, robot.q0, np.zeros(robot.nv + 1), frame)


def test_huge_finite_values_are_accepted() -> None:
    """The finiteness test must not reject finite values, even near the float64 maximum."""
    robot = cached_robot("panda")
    q = robot.q0.copy()
    q[7] = 1e305  # a finger (prismatic, no trigonometry); top byte of the float64 is 0x7F
    q[8] = -1.7e308  # top byte 0xFF
    assert np.all(np.isfinite(fast.frame_jacobian(robot, q, "panda_hand")))


@IMPLS
def test_unnormalised_quaternion(impl: Any) -> None:
    robot = cached_robot("talos")
    frame = "gripper_left_base_link"
    for fn in _calls(impl, robot, frame).values():
        q = robot.q0.copy()
        q[3:7] *= 1.01
        with pytest.raises(InvalidConfiguration, match="normalis"):
            fn(q)


def test_continuous_joint_with_unnormalised_unit_complex() -> None:
    robot = cached_robot("planar_double_pendulum")
    for impl in (fast, textbook):
        with pytest.raises(InvalidConfiguration):
            impl.frame_placement(robot, np.array([1.0, 0.5, 1.0, 0.0]), "tip")


@IMPLS
def test_unknown_frame(impl: Any) -> None:
    robot = cached_robot("panda")
    q = robot.q0
    for call in (
        lambda: impl.frame_placement(robot, q, "panda_hnad"),
        lambda: impl.frame_jacobian(robot, q, "panda_hnad", "local"),
        lambda: impl.frame_velocity(robot, q, np.zeros(robot.nv), "panda_hnad"),
    ):
        with pytest.raises(FrameNotFound) as err:
            call()
        assert isinstance(err.value, KeyError) and isinstance(err.value, RobokitError)
        assert "panda_hand" in err.value.closest
        assert "panda_hand" in str(err.value)
    for bad_index in (robot.model.nframes, -1):
        with pytest.raises(FrameNotFound):
            impl.frame_placement(robot, q, bad_index)


@IMPLS
def test_unknown_reference(impl: Any) -> None:
    robot = cached_robot("ur5")
    for bad in ("LOCAL", "global", "", None, 1, True):
        with pytest.raises(InvalidArgument) as err:
            impl.frame_jacobian(robot, robot.q0, "tool0", bad)
        assert isinstance(err.value, ValueError)
        for choice in ("'local'", "'world'", "'local_world_aligned'"):
            assert choice in str(err.value)
        with pytest.raises(InvalidArgument):
            impl.frame_velocity(robot, robot.q0, np.zeros(robot.nv), "tool0", bad)


def test_not_a_number_array() -> None:
    robot = cached_robot("ur5")
    with pytest.raises(InvalidArgument, match="real numbers") as info:
        fast.frame_placement(robot, ["a"] * robot.nq, "tool0")
    assert not isinstance(info.value, InvalidConfiguration)
