"""Shared fixtures: robots are loaded once per session (loading Talos takes ~0.7 s)."""

from __future__ import annotations

import functools

import coal
import numpy as np
import pytest

import robokit


@functools.cache
def cached_robot(name: str, locked: tuple[str, ...] = ()) -> robokit.Robot:
    return robokit.load(name, locked_joints=locked)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20241119)


@pytest.fixture(scope="session")
def panda() -> robokit.Robot:
    return cached_robot("panda")


@pytest.fixture(scope="session")
def talos() -> robokit.Robot:
    return cached_robot("talos")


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
