"""The planners' edge check (robokit.planning.edges.EdgeChecker): certified and sampled modes, free_prefix,
the counters and the endpoint cache, bad inputs."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import collision
from robokit.collision import shapes
from robokit.errors import InvalidArgument
from robokit.planning.edges import EdgeChecker
from robokit.planning.space import ConfigurationSpace
from tests.collision.test_collision_certified import (
    fine_collides,
    free_configurations,
    one_joint_arm,
    panda_scene,
    toward,
)


def test_certified_and_sampled_modes_on_a_thin_plate() -> None:
    robot = one_joint_arm(0.025)
    space = ConfigurationSpace(robot)
    q1, q2 = np.array([0.0]), np.array([1.0])
    certified = EdgeChecker(space)
    sampled = EdgeChecker(space, certified=False, resolution=0.05)
    fine = EdgeChecker(space, certified=False, resolution=0.001)
    assert not certified.is_free(q1, q2)
    assert sampled.is_free(q1, q2)  # the plate is narrower than the sampling
    assert not fine.is_free(q1, q2)
    assert space.checks == 3
    assert certified.checks == sampled.checks == fine.checks == 1
    assert sampled.queries == 0 and sampled.samples == 21  # 0, 1 and the 19 interior samples
    assert certified.samples >= 3 and certified.queries >= 3
    # free_prefix: certified within the resolution before the plate (the tip touches it at about 0.014)
    t = certified.free_prefix(q1, q2)
    first = fine_collides(robot, q1, q2, 10000)[0]
    assert 0.0 < t < first and first - t < 0.02
    assert not collision.certified_segment(robot, q1, pin.interpolate(robot.model, q1, q2, t)).in_collision
    assert sampled.free_prefix(q1, q2) == 1.0
    assert fine.free_prefix(q1, q2) == pytest.approx(first - 0.001, abs=1e-9)
    assert certified.free_prefix(q2, q2) == 1.0 and certified.is_free(q2, q2)


def test_the_margin_of_the_space_is_the_default() -> None:
    robot = one_joint_arm(0.5)
    q1, q2 = np.array([-1.0]), np.array([0.3])  # 0.2 rad short of the plate at 1 m: a 19 cm gap
    assert EdgeChecker(ConfigurationSpace(robot)).is_free(q1, q2)
    assert not EdgeChecker(ConfigurationSpace(robot, margin=0.25)).is_free(q1, q2)
    assert EdgeChecker(ConfigurationSpace(robot, margin=0.25), margin=0.1).is_free(q1, q2)
    assert not EdgeChecker(robot, margin=0.25, certified=False).is_free(q1, q2)
    assert EdgeChecker(robot).margin == 0.0


def test_space_edge_free_delegates_and_counts() -> None:
    robot = panda_scene()
    space = ConfigurationSpace(robot)
    rng = np.random.default_rng(11)
    Q = free_configurations(robot, 12, rng)
    for i in range(0, 12, 2):
        q2 = toward(robot, Q[i], Q[i + 1], 0.8)
        expected = not collision.certified_segment(robot, Q[i], q2).in_collision
        assert space.edge_free(Q[i], q2) is expected
    assert space.checks == 6 and space.edges.checks == 6


def test_endpoint_distances_are_cached() -> None:
    robot = panda_scene()
    rng = np.random.default_rng(5)
    Q = free_configurations(robot, 4, rng)
    edges = EdgeChecker(robot)
    q1, q2 = Q[0], toward(robot, Q[0], Q[1], 0.3)
    edges.is_free(q1, q2)
    first = edges.samples
    edges.is_free(q1, q2)
    second = edges.samples - first
    assert second == first - 2  # the same edge again: only its interior samples are recomputed


def test_certified_edges_on_the_panda_are_free_at_a_fine_raw_recheck() -> None:
    robot = panda_scene()
    rng = np.random.default_rng(21)
    Q = free_configurations(robot, 40, rng)
    certified = EdgeChecker(robot)
    sampled = EdgeChecker(robot, certified=False, resolution=0.05)
    free = 0
    for i in range(0, 40, 2):
        q1, q2 = Q[i], toward(robot, Q[i], Q[i + 1], 0.7)
        ok = certified.is_free(q1, q2)
        if ok:
            free += 1
            assert sampled.is_free(q1, q2)
            assert fine_collides(robot, q1, q2, 700).size == 0
        t = certified.free_prefix(q1, q2)
        assert (t == 1.0) is ok
        if not ok:
            q_t = pin.interpolate(robot.model, q1, q2, t)
            assert t == 0.0 or not collision.certified_segment(robot, q1, q_t).in_collision
    assert free >= 5


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"margin": -0.1}, "margin"),
        ({"resolution": 0.0}, "resolution"),
        ({"resolution": -1.0}, "resolution"),
        ({"certified": "yes"}, "certified"),
        ({"floor": 0.0}, "floor"),
        ({"tolerance": -1.0}, "tolerance"),
    ],
)
def test_bad_arguments_raise(kwargs: dict[str, object], match: str) -> None:
    robot = one_joint_arm(1.0)
    with pytest.raises(InvalidArgument, match=match):
        EdgeChecker(robot, **kwargs)  # type: ignore[arg-type]


def test_not_a_space_raises() -> None:
    with pytest.raises(InvalidArgument, match="ConfigurationSpace or a Robot"):
        EdgeChecker("panda")  # type: ignore[arg-type]
    with pytest.raises(robokit.errors.NonFiniteInput):
        EdgeChecker(one_joint_arm(1.0), resolution=math.inf)


def test_a_sphere_obstacle_dropped_on_a_free_edge_is_seen() -> None:
    robot = one_joint_arm(2.5)
    edges = EdgeChecker(robot)
    q1, q2 = np.array([0.0]), np.array([1.0])
    assert edges.is_free(q1, q2)
    collision.add_obstacle(
        robot, "ball", shapes.sphere(0.02), pin.SE3(np.eye(3), np.array([0.88, 0.48, 0.0]))
    )
    assert not edges.is_free(q1, q2)  # a new obstacle: the engine is rebuilt, the cache dropped


def test_a_chain_of_edges_through_inferred_endpoints_agrees_with_fresh_checks() -> None:
    """Each new endpoint of a walk q0 → q1 → q2 ... carries inferred lower bounds from the previous one; the
    verdicts equal those of a checker whose cache is cleared before every edge."""
    from robokit.collision.certified import _engine

    robot = panda_scene()
    rng = np.random.default_rng(8)
    m = robot.model
    walk = [free_configurations(robot, 1, rng)[0]]
    for _ in range(30):
        walk.append(toward(robot, walk[-1], rng.uniform(m.lowerPositionLimit, m.upperPositionLimit), 0.6))
    edges = EdgeChecker(robot)
    verdicts = [edges.is_free(a, b) for a, b in itertools.pairwise(walk)]
    prefixes = [edges.free_prefix(a, b) for a, b in itertools.pairwise(walk)]
    eng = _engine(robot)
    fresh = []
    for a, b in itertools.pairwise(walk):
        eng.cache.clear()
        fresh.append(edges.is_free(a, b))
    assert verdicts == fresh
    assert [p == 1.0 for p in prefixes] == verdicts
    assert any(verdicts) and not all(verdicts)


def test_free_prefix_when_the_far_end_collides() -> None:
    robot = panda_scene()
    rng = np.random.default_rng(4)
    edges = EdgeChecker(robot, resolution=0.005)
    m = robot.model
    found = 0
    for q1 in free_configurations(robot, 30, rng):
        q2 = rng.uniform(m.lowerPositionLimit, m.upperPositionLimit)
        if not collision.in_collision(robot, q2):
            continue
        found += 1
        t = edges.free_prefix(q1, q2)
        assert 0.0 <= t < 1.0
        hits = fine_collides(robot, q1, q2, 400)
        assert t <= hits[0]
        if t > 0.0:
            assert not collision.certified_segment(robot, q1, pin.interpolate(m, q1, q2, t)).in_collision
    assert found >= 5


def test_checkers_with_different_margins_share_the_engine_safely() -> None:
    robot = panda_scene()
    rng = np.random.default_rng(13)
    Q = free_configurations(robot, 16, rng)
    tight, wide = EdgeChecker(robot), EdgeChecker(robot, margin=0.05)
    for i in range(0, 16, 2):
        q2 = toward(robot, Q[i], Q[i + 1], 0.4)
        for edges, margin in ((tight, 0.0), (wide, 0.05), (tight, 0.0)):
            expected = not collision.certified_segment(robot, Q[i], q2, margin=margin).in_collision
            assert edges.is_free(Q[i], q2) is expected
