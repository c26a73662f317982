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


@pytest.mark.parametrize("name", ["panda", "planar_3r", "free_cube", "planar_double_pendulum"])
def test_both_layers_use_the_loaded_gravity_in_every_dynamics_function(name, rng):
    """A gravity along no axis (so that no component can be dropped or swapped unseen): the textbook layer,
    which reads ``model.gravity`` itself, agrees with Pinocchio's algorithms, and the weightless robot shows
    that the gravity term is really there."""
    g = (0.7, -1.3, -4.2)
    tilted, weightless = robot(name, g), robot(name, (0.0, 0.0, 0.0))
    for _ in range(2):
        q = tilted.random_configuration(rng)
        v, a, tau = (rng.normal(size=tilted.nv) for _ in range(3))
        fd = dynamics.forward_dynamics(tilted, q, v, tau)
        tau_g = dynamics.inverse_dynamics(tilted, q, v, a)
        np.testing.assert_allclose(textbook.forward_dynamics(tilted, q, v, tau), fd, atol=1e-9)
        np.testing.assert_allclose(textbook.forward_dynamics_naive(tilted, q, v, tau), fd, atol=1e-9)
        np.testing.assert_allclose(textbook.inverse_dynamics(tilted, q, v, a), tau_g, atol=1e-9)
        np.testing.assert_allclose(
            textbook.nonlinear_effects(tilted, q, v), dynamics.nonlinear_effects(tilted, q, v), atol=1e-9
        )
        # τ(g) − τ(0) = G(q) for the loaded g, in both layers
        G = dynamics.gravity(tilted, q)
        np.testing.assert_allclose(tau_g - dynamics.inverse_dynamics(weightless, q, v, a), G, atol=1e-9)
        np.testing.assert_allclose(textbook.gravity(tilted, q), G, atol=1e-9)
        assert np.abs(G).max() > 1e-3  # the gravity term is there
        V = pin.computePotentialEnergy(tilted.model, tilted.data, q)
        np.testing.assert_allclose(textbook.potential_energy(tilted, q), V, atol=1e-12)


def test_simulate_and_the_one_step_integrators_use_the_loaded_gravity():
    """Released at rest with τ = 0, a fixed-base arm first accelerates as q̈ = −M⁻¹G for the loaded gravity."""
    g = (0.7, -1.3, -4.2)
    arm, weightless = robot("planar_3r", g), robot("planar_3r", (0.0, 0.0, 0.0))
    q, zero = arm.q0 + 0.3, np.zeros(arm.nv)
    a0 = dynamics.forward_dynamics(arm, q, zero, zero)
    assert np.abs(a0).max() > 1e-3
    h = 1e-4
    for step in (dynamics.rk4, dynamics.semi_implicit_euler):
        _, v1 = step(arm, q, zero, zero, dt=h)
        np.testing.assert_allclose(v1 / h, a0, rtol=1e-2, atol=1e-6)
        _, v1_free = step(weightless, q, zero, zero, dt=h)
        np.testing.assert_array_equal(v1_free, zero)
    traj = dynamics.simulate(arm, q, zero, None, dt=h, duration=10 * h)
    np.testing.assert_allclose(traj.v[1] / h, a0, rtol=1e-2, atol=1e-6)
    still = dynamics.simulate(weightless, q, zero, None, dt=h, duration=10 * h)
    np.testing.assert_array_equal(still.q[-1], q)
