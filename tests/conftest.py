"""Shared fixtures: robots are loaded once per session (loading Talos takes ~0.7 s)."""

from __future__ import annotations

import functools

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
