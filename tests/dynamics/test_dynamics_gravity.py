"""Gravity: every dynamics function uses ``robot.model.gravity``, which ``robokit.load(..., gravity=...)`` sets
(issue 11 §5)."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import dynamics
from robokit.errors import DimensionError, NonFiniteInput, RobokitError
from robokit.textbook import dynamics as textbook

EARTH = 9.81
MOON = 1.62


@functools.cache
def robot(name: str, gravity: tuple[float, ...] | None = None) -> robokit.Robot:
    return robokit.load(name) if gravity is None else robokit.load(name, gravity=list(gravity))


@pytest.mark.parametrize("name", ["panda", "planar_3r", "free_cube", "talos"])
def test_default_gravity_is_pinocchios(name):
    np.testing.assert_array_equal(robot(name).model.gravity.linear, [0.0, 0.0, -EARTH])
    np.testing.assert_array_equal(robot(name).model.gravity.angular, np.zeros(3))


@pytest.mark.parametrize("name", ["panda", "planar_3r", "free_cube", "talos"])
def test_zero_gravity_gives_zero_g(name, rng):
    weightless = robot(name, (0.0, 0.0, 0.0))
    np.testing.assert_array_equal(weightless.model.gravity.vector, np.zeros(6))
    for _ in range(3):
        q = weightless.random_configuration(rng)
        np.testing.assert_array_equal(dynamics.gravity(weightless, q), np.zeros(weightless.nv))
        np.testing.assert_allclose(textbook.gravity(weightless, q), np.zeros(weightless.nv), atol=1e-12)
        # at rest and without torque nothing accelerates
        zero = np.zeros(weightless.nv)
        np.testing.assert_allclose(dynamics.forward_dynamics(weightless, q, zero, zero), zero, atol=1e-9)
        np.testing.assert_allclose(dynamics.inverse_dynamics(weightless, q, zero, zero), zero, atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "planar_3r", "free_cube", "talos"])
def test_moon_gravity_scales_g(name, rng):
    earth, moon = robot(name), robot(name, (0.0, 0.0, -MOON))
    for _ in range(3):
        q = earth.random_configuration(rng)
        G = dynamics.gravity(earth, q)
        np.testing.assert_allclose(dynamics.gravity(moon, q), G * (MOON / EARTH), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(textbook.gravity(moon, q), G * (MOON / EARTH), rtol=1e-9, atol=1e-9)
        zero = np.zeros(earth.nv)
        np.testing.assert_allclose(
            dynamics.inverse_dynamics(moon, q, zero, zero), G * (MOON / EARTH), rtol=1e-12, atol=1e-12
        )


def test_free_fall_follows_the_loaded_gravity():
    """A free body released at rest falls with the acceleration it was loaded with, along its direction."""
    g = np.array([1.0, -2.0, -3.0])
    cube = robot("free_cube", tuple(g))
    q, v = cube.q0, np.zeros(cube.nv)
    a = dynamics.forward_dynamics(cube, q, v, np.zeros(cube.nv))
    R = pin.Quaternion(q[3:7]).matrix()  # the free-flyer's q̈ is the body acceleration, in the body's axes
    np.testing.assert_allclose(R @ a[:3], g, atol=1e-12)
    np.testing.assert_allclose(a[3:], 0.0, atol=1e-12)
    traj = dynamics.simulate(cube, q, v, None, dt=1e-2, duration=0.5)
    assert traj.success
    np.testing.assert_allclose(traj.q[-1][:3] - q[:3], 0.5 * g * 0.5**2, atol=1e-9)


def test_gravity_is_copied_and_other_robots_keep_the_default():
    g = np.array([0.0, 0.0, -MOON])
    moon = robokit.load("planar_2r", gravity=g)
    g[2] = 100.0  # the caller's array is not the model's
    np.testing.assert_array_equal(moon.model.gravity.linear, [0.0, 0.0, -MOON])
    np.testing.assert_array_equal(robokit.load("planar_2r").model.gravity.linear, [0.0, 0.0, -EARTH])


def test_gravity_with_locked_joints_and_a_urdf_path():
    models = robokit.robot.models_dir()
    arm = robokit.load(f"{models}/planar_3r.urdf", gravity=(0.0, 0.0, -MOON))
    np.testing.assert_array_equal(arm.model.gravity.linear, [0.0, 0.0, -MOON])
    panda = robokit.load(
        "panda", locked_joints=("panda_finger_joint1", "panda_finger_joint2"), gravity=[0.0, 0.0, 0.0]
    )
    assert panda.nv == 7
    np.testing.assert_array_equal(dynamics.gravity(panda, panda.q0), np.zeros(7))


@pytest.mark.parametrize(
    ("bad", "error"),
    [
        ([0.0, -9.81], DimensionError),
        ([[0.0, 0.0, -9.81]], DimensionError),
        (9.81, DimensionError),
        ([0.0, 0.0, float("nan")], NonFiniteInput),
        ([0.0, 0.0, float("inf")], NonFiniteInput),
        ("0 0 -9.81", RobokitError),  # an InvalidInput (a ValueError)
        ([True, False, True], RobokitError),
        (pin.Motion.Zero(), RobokitError),
    ],
)
def test_bad_gravity_raises_a_typed_error(bad, error):
    with pytest.raises(error, match="gravity") as info:
        robokit.load("planar_2r", gravity=bad)
    assert isinstance(info.value, ValueError)


def test_gravity_is_keyword_only():
    with pytest.raises(TypeError):
        robokit.load("planar_2r", None, None, None, (), [0.0, 0.0, 0.0])  # type: ignore[misc]
