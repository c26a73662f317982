"""Shared fixtures: robots are loaded once per session (loading Talos takes ~0.7 s)."""

from __future__ import annotations

import functools
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import pytest

import robokit


@functools.cache
def cached_robot(name: str, locked: tuple[str, ...] = ()) -> robokit.Robot:
    return robokit.load(name, locked_joints=locked)


#: A unit axis with no zero component, for the unaligned joints.
AXIS = np.array([2.0, 3.0, -6.0]) / 7.0


def every_joint_kind() -> list[pin.JointModel]:
    """One joint model of each type Pinocchio has (but composite and mimic), fresh objects."""
    return [
        pin.JointModelFreeFlyer(),
        pin.JointModelRX(),
        pin.JointModelRY(),
        pin.JointModelRZ(),
        pin.JointModelRevoluteUnaligned(AXIS),
        pin.JointModelRUBX(),
        pin.JointModelRUBY(),
        pin.JointModelRUBZ(),
        pin.JointModelPX(),
        pin.JointModelPY(),
        pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(AXIS),
        pin.JointModelHX(0.2),
        pin.JointModelHY(0.1),
        pin.JointModelHZ(-0.3),
        pin.JointModelHelicalUnaligned(AXIS, 0.5),
        pin.JointModelSpherical(),
        pin.JointModelSphericalZYX(),
        pin.JointModelPlanar(),
        pin.JointModelTranslation(),
        pin.JointModelUniversal(np.array([0.0, 0.0, 1.0]), AXIS),
        pin.JointModelEllipsoid(0.2, 0.1, 0.3),
    ]


#: The robots the dynamics tests run on: example-robot-data's arms and free-flyers, the course's own models,
#: and a 7-link serial chain built in code (``"serial_chain_7"``).
DYNAMICS_ROBOTS = [
    "panda",
    "ur5",
    "talos",
    "solo12",
    "planar_2r",
    "planar_3r",
    "planar_double_pendulum",
    "free_cube",
    "serial_chain_7",
]


@functools.cache
def dynamics_robot(name: str) -> robokit.Robot:
    """A robot of :data:`DYNAMICS_ROBOTS` (cached)."""
    return robokit.serial_chain(7) if name == "serial_chain_7" else cached_robot(name)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20241119)


@pytest.fixture(scope="session")
def panda() -> robokit.Robot:
    return cached_robot("panda")


@pytest.fixture(scope="session")
def talos() -> robokit.Robot:
    return cached_robot("talos")


@pytest.fixture
def kinematics_calls(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """Counts of the pin.forwardKinematics ("fk") and pin.computeJointJacobians ("jacobians") calls made while
    the test runs."""
    calls = {"fk": 0, "jacobians": 0}
    for key, name in (("fk", "forwardKinematics"), ("jacobians", "computeJointJacobians")):
        original = getattr(pin, name)

        def counted(*args: Any, _key: str = key, _original: Any = original) -> Any:
            calls[_key] += 1
            return _original(*args)

        monkeypatch.setattr(pin, name, counted)
    return calls


def random_convex_shape(rng: np.random.Generator) -> coal.CollisionGeometry:
    """One of the seven bounded convex Coal shapes (box, ellipsoid, cylinder, cone, capsule, sphere, convex
    hull of 30 points), with random sizes of 5 to 30 cm."""
    from robokit.collision import shapes

    a, b, c = rng.uniform(0.05, 0.3, 3)
    kind = rng.integers(7)
    if kind == 6:
        return shapes.convex_hull(rng.normal(size=(30, 3)) * [a, b, c])
    return [
        shapes.box(a, b, c),
        shapes.ellipsoid(a, b, c),
        shapes.cylinder(a, b),
        shapes.cone(a, b),
        shapes.capsule(a, b),
        shapes.sphere(a),
    ][kind]
