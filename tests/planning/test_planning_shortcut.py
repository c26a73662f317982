"""Random shortcutting (robokit.planning.shortcutting): shorter or equal, same endpoints, still collision-free."""

from __future__ import annotations

import numpy as np
import pytest
from rrt_scenes import (
    GOAL,
    START,
    box_world,
    box_world_optimum,
    free_configurations,
    panda_world,
    raw_path_collides,
    wall_world,
)

from robokit.errors import DimensionError, InvalidArgument
from robokit.planning.shortcutting import shortcut
from robokit.planning.space import ConfigurationSpace
from robokit.planning.tree import RRT, RRTConnect, RRTOptions


@pytest.mark.parametrize("world", [box_world, wall_world])
def test_shorter_valid_same_endpoints(world) -> None:
    robot = world()
    space = ConfigurationSpace(robot)
    for seed in range(3):
        raw = RRT(space, RRTOptions(step=0.2)).solve(START, GOAL, rng=seed)
        assert raw.success
        before = space.path_length(raw.path)
        for greedy in (False, True):
            short = shortcut(space, raw, rng=seed, iterations=60, greedy=greedy)
            assert np.array_equal(short[0], START) and np.array_equal(short[-1], GOAL)
            assert space.path_length(short) <= before
            assert not raw_path_collides(robot, short, step=1e-3)
            assert not short.flags.writeable


def test_length_never_increases_at_any_iteration_count() -> None:
    robot = wall_world()
    space = ConfigurationSpace(robot)
    raw = RRT(space, RRTOptions(step=0.15)).solve(START, GOAL, rng=2)
    lengths = [space.path_length(raw.path)]
    path = raw.path
    for k in range(30):  # one shortcut attempt at a time, each from the previous result
        path = shortcut(space, path, rng=k, iterations=1, greedy=False)
        lengths.append(space.path_length(path))
    assert all(np.diff(lengths) <= 0.0)
    assert lengths[-1] < lengths[0]


def test_approaches_the_optimum_around_the_box() -> None:
    robot = box_world()
    space = ConfigurationSpace(robot)
    raw = RRT(space, RRTOptions(step=0.2)).solve(START, GOAL, rng=4)
    short = shortcut(space, raw.path, rng=0, iterations=300)
    optimum = box_world_optimum()
    assert optimum - 1e-9 <= space.path_length(short) < 1.1 * optimum
    assert space.path_length(short) < space.path_length(raw.path)


def test_shortcuts_never_cut_through_the_obstacle() -> None:
    robot = box_world()
    space = ConfigurationSpace(robot)
    around = np.array([[-1.0, 0.0], [-1.0, 0.7], [1.0, 0.7], [1.0, 0.0]])
    short = shortcut(space, around, rng=1, iterations=200)
    assert space.path_length(short) < space.path_length(around)
    assert not raw_path_collides(robot, short, step=1e-3)
    above = np.abs(short[:, 0]) <= 0.35  # the rows over the inflated box are above it
    assert np.all(short[above, 1] > 0.5)


def test_reproducible_and_trivial_paths() -> None:
    robot = wall_world()
    space = ConfigurationSpace(robot)
    raw = RRT(space, RRTOptions(step=0.2)).solve(START, GOAL, rng=1)
    a = shortcut(space, raw.path, rng=9, iterations=50, greedy=False)
    b = shortcut(space, raw.path, rng=np.random.default_rng(9), iterations=50, greedy=False)
    assert np.array_equal(a, b)
    straight = np.array([[-1.0, 1.2], [1.0, 1.2]])
    assert np.array_equal(shortcut(space, straight, iterations=10), straight)
    assert np.array_equal(shortcut(space, raw.path, iterations=0, greedy=False), raw.path)


def test_panda_path_shortcut() -> None:
    robot = panda_world()
    space = ConfigurationSpace(robot)
    qs = free_configurations(robot, 4, seed=21)
    for k in range(2):
        raw = RRTConnect(space).solve(qs[2 * k], qs[2 * k + 1], rng=k)
        assert raw.success
        short = shortcut(space, raw, rng=k, iterations=50)
        assert space.path_length(short) <= raw.length
        assert np.array_equal(short[0], raw.path[0]) and np.array_equal(short[-1], raw.path[-1])
        assert not raw_path_collides(robot, short, step=5e-3)


def test_bad_inputs() -> None:
    robot = box_world()
    space = ConfigurationSpace(robot)
    path = np.array([[-1.0, 1.0], [1.0, 1.0]])
    with pytest.raises(InvalidArgument):
        shortcut(space, path, iterations=-1)
    with pytest.raises(InvalidArgument):
        shortcut(space, path, iterations=2.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        shortcut(space, path, greedy=1)  # type: ignore[arg-type]
    with pytest.raises(DimensionError):
        shortcut(space, np.zeros((3, 3)))
    with pytest.raises(InvalidArgument):
        shortcut(space, path, rng=-1)
    with pytest.raises(InvalidArgument):
        shortcut("space", path)
