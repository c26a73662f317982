"""RRT, RRT-Connect and RRT* (robokit.planning.tree): valid paths, seeds, goal bias, RRT*'s optimality, budgets."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from rrt_scenes import (
    GOAL,
    START,
    box_world,
    box_world_optimum,
    closed_world,
    free_configurations,
    panda_world,
    planar_disc,
    raw_path_collides,
    wall_world,
)

import robokit
from robokit import collision
from robokit.errors import ConfigurationInCollision, InvalidArgument, OutsideLimits
from robokit.planning.edges import EdgeChecker
from robokit.planning.planner import plan
from robokit.planning.space import ConfigurationSpace
from robokit.planning.tree import (
    RRT,
    RRTConnect,
    RRTConnectOptions,
    RRTOptions,
    RRTStar,
    RRTStarOptions,
    free_volume_bound,
    rewiring_gamma,
)

PLANNERS = {
    "rrt": (RRT, RRTOptions),
    "rrt_connect": (RRTConnect, RRTConnectOptions),
    "rrt_star": (RRTStar, RRTStarOptions),
}


def _check_path(robot: robokit.Robot, result, q_start, q_goal, space: ConfigurationSpace) -> None:
    assert result.success and result.reason == "solved"
    path = result.path
    assert path.ndim == 2 and path.shape[1] == robot.nq and len(path) >= 2
    assert np.array_equal(path[0], q_start) and np.array_equal(path[-1], q_goal)
    assert not path.flags.writeable
    assert result.length == pytest.approx(space.path_length(path), rel=1e-12)
    assert np.all(path >= space.lower - 1e-9) and np.all(path <= space.upper + 1e-9)
    assert not raw_path_collides(robot, path, step=1e-3)


@pytest.mark.parametrize("name", list(PLANNERS))
@pytest.mark.parametrize("world", [box_world, wall_world])
def test_paths_are_valid_on_planar_scenes(name: str, world) -> None:
    robot = world()
    space = ConfigurationSpace(robot)
    cls, options = PLANNERS[name]
    opts = options(step=0.3)
    limit = {"max_iterations": 400} if name == "rrt_star" else {}
    for seed in range(3):
        result = cls(space, opts).solve(START, GOAL, rng=seed, time_limit=20.0, **limit)
        _check_path(robot, result, START, GOAL, space)
        assert result.planner == name and result.nodes >= 2 and result.collision_checks > 0


@pytest.mark.parametrize("name", list(PLANNERS))
def test_seeds_are_reproducible(name: str) -> None:
    robot = wall_world()
    cls, options = PLANNERS[name]
    limit = {"max_iterations": 300} if name == "rrt_star" else {}
    runs = [
        cls(ConfigurationSpace(robot), options(step=0.3)).solve(START, GOAL, rng=seed, **limit)
        for seed in (7, 7, 8)
    ]
    assert np.array_equal(runs[0].path, runs[1].path) and runs[0].iterations == runs[1].iterations
    assert runs[0].collision_checks == runs[1].collision_checks
    assert not np.array_equal(runs[0].path, runs[2].path) or runs[0].iterations != runs[2].iterations
    # a Generator is used as it is
    a = plan(
        robot, START, GOAL, planner=name, rng=np.random.default_rng(3), options=options(step=0.3), **limit
    )
    b = plan(robot, START, GOAL, planner=name, rng=3, options=options(step=0.3), **limit)
    assert np.array_equal(a.path, b.path)


@pytest.mark.parametrize("name", list(PLANNERS))
def test_kdtree_and_brute_force_neighbours_give_the_same_tree(name: str) -> None:
    robot = wall_world()
    cls, options = PLANNERS[name]
    limit = {"max_iterations": 300} if name == "rrt_star" else {}
    a = cls(ConfigurationSpace(robot), options(step=0.2, neighbors="kdtree")).solve(
        START, GOAL, rng=5, **limit
    )
    b = cls(ConfigurationSpace(robot), options(step=0.2, neighbors="brute")).solve(
        START, GOAL, rng=5, **limit
    )
    assert np.array_equal(a.path, b.path) and a.nodes == b.nodes


def test_goal_bias_reaches_the_goal_in_fewer_iterations() -> None:
    robot = box_world()
    space = ConfigurationSpace(robot)
    iterations = {}
    for bias in (0.0, 0.3):
        its = [
            RRT(space, RRTOptions(step=0.1, goal_bias=bias)).solve(START, GOAL, rng=seed).iterations
            for seed in range(8)
        ]
        iterations[bias] = float(np.mean(its))
    assert iterations[0.3] < 0.7 * iterations[0.0]


def test_rrt_star_improves_over_time_and_beats_rrt() -> None:
    robot = box_world()
    space = ConfigurationSpace(robot)
    optimum = box_world_optimum()
    star, plain = [], []
    for seed in range(4):
        result = RRTStar(space, RRTStarOptions(step=0.3)).solve(START, GOAL, rng=seed, max_iterations=1500)
        _check_path(robot, result, START, GOAL, space)
        times = [t for t, _ in result.history]
        lengths = [c for _, c in result.history]
        assert len(lengths) >= 2 and all(np.diff(lengths) < 0) and all(np.diff(times) >= 0)
        assert lengths[-1] == pytest.approx(result.length, rel=1e-9)
        assert result.length >= optimum - 1e-9  # no path beats the shortest one around C_obs
        star.append(result.length)
        plain.append(RRT(space, RRTOptions(step=0.3)).solve(START, GOAL, rng=seed).length)
    assert np.mean(star) < np.mean(plain)
    assert np.mean(star) < 1.05 * optimum


def test_rrt_star_radius_constant() -> None:
    space = ConfigurationSpace(box_world())  # [−1.5, 1.5]²: μ = 9, d = 2, ζ₂ = π
    assert free_volume_bound(space) == pytest.approx(9.0)
    assert rewiring_gamma(space, 1.0) == pytest.approx(math.sqrt(3.0) * math.sqrt(9.0 / math.pi))
    assert rewiring_gamma(space, 2.0) == pytest.approx(2.0 * rewiring_gamma(space, 1.0))


@pytest.mark.parametrize("name", list(PLANNERS))
def test_budget_exhaustion_is_a_failure_not_an_error(name: str) -> None:
    robot = closed_world()
    cls, options = PLANNERS[name]
    result = cls(ConfigurationSpace(robot), options(step=0.3)).solve(START, GOAL, rng=0, max_iterations=50)
    assert not result.success and result.reason == "iteration limit"
    assert result.path.shape == (0, 2) and result.length == math.inf and result.iterations == 50
    result = plan(robot, START, GOAL, planner=name, rng=0, time_limit=0.05, options=options(step=0.3))
    assert not result.success and result.reason == "time limit" and result.time_s >= 0.05


def test_rrt_connect_direct_edge_and_identical_endpoints() -> None:
    robot = box_world()
    q1, q2 = np.array([-1.0, 1.0]), np.array([1.0, 1.0])  # above the box: the straight edge is free
    result = plan(robot, q1, q2, planner="rrt_connect")
    assert result.success and result.path.shape == (2, 2) and result.iterations == 0
    result = plan(robot, q1, q2, planner="rrt_connect", options=RRTConnectOptions(direct=False, step=0.5))
    assert result.success and result.iterations >= 1
    for name in PLANNERS:
        same = plan(robot, q1, q1, planner=name, max_iterations=10)
        assert same.success and same.length == 0.0


@pytest.mark.parametrize("name", list(PLANNERS))
def test_a_thin_wall_that_a_sampled_check_misses_is_never_crossed(name: str) -> None:
    """A wall 2 mm thick at x = 0.025, a disc of radius 2 mm: samples every 0.05 along y = 0 step over it."""
    robot = planar_disc(radius=0.002)
    wall = pin.SE3(np.eye(3), np.array([0.025, 0.0, 0.0]))  # across y ∈ [−1.3, 1.3]: pass at |y| > 1.3
    collision.add_obstacle(robot, "wall", collision.box(0.002, 2.6, 1.0), wall)
    space = ConfigurationSpace(robot)
    sampled = EdgeChecker(space, certified=False, resolution=0.05)
    assert sampled.is_free(START, GOAL)  # the sampled check lets the straight edge through the wall
    assert raw_path_collides(robot, np.array([START, GOAL]), step=1e-4)  # which collides
    opts = PLANNERS[name][1](step=1.0)
    limit = {"max_iterations": 300} if name == "rrt_star" else {}
    result = plan(space, START, GOAL, planner=name, rng=0, options=opts, **limit)
    assert result.success
    assert not raw_path_collides(robot, result.path, step=1e-4)
    assert np.max(np.abs(result.path[:, 1])) > 1.3  # it goes round the wall's end


def test_planar_joint_body_around_a_box() -> None:
    """SE(2): a bar on a planar joint (x, y, cos θ, sin θ) passes a gap only when it turns."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(j, pin.Inertia.FromBox(1.0, 0.6, 0.06, 0.06), pin.SE3.Identity())
    gmodel = pin.GeometryModel()
    gmodel.addGeometryObject(pin.GeometryObject("bar", j, pin.SE3.Identity(), collision.box(0.6, 0.06, 0.06)))
    robot = robokit.Robot(model, gmodel, gmodel.copy(), name="bar")
    for name, y in (("wall_low", -1.0), ("wall_high", 1.0)):  # a gap of 0.4 at y ∈ [−0.2, 0.2]
        collision.add_obstacle(
            robot, name, collision.box(0.1, 1.6, 1.0), pin.SE3(np.eye(3), np.array([0, y, 0]))
        )
    lower = np.array([-1.5, -1.5, np.nan, np.nan])
    space = ConfigurationSpace(robot, bounds=(lower, -lower))
    q_start = np.array([-1.0, 0.0, 0.0, 1.0])  # the bar along y: it cannot pass the gap so
    q_goal = np.array([1.0, 0.0, 0.0, 1.0])
    for name in PLANNERS:
        limit = {"max_iterations": 600} if name == "rrt_star" else {}
        opts = PLANNERS[name][1](step=0.3)
        result = plan(space, q_start, q_goal, planner=name, rng=1, options=opts, **limit)
        _check_path(robot, result, q_start, q_goal, space)
        assert np.allclose(np.hypot(result.path[:, 2], result.path[:, 3]), 1.0)


@pytest.mark.parametrize("connect", ["steps", "prefix"])
def test_rrt_connect_modes(connect: str) -> None:
    robot = wall_world(gap=0.15)
    space = ConfigurationSpace(robot)
    for seed in range(3):
        result = RRTConnect(space, RRTConnectOptions(step=0.25, connect=connect)).solve(START, GOAL, rng=seed)
        _check_path(robot, result, START, GOAL, space)
        # every edge is one EXTEND or CONNECT step: at most ``step`` long
        gaps = np.linalg.norm(np.diff(result.path, axis=0), axis=1)
        assert np.all(gaps <= 0.25 + 1e-9)


def test_rrt_connect_on_the_panda_scene() -> None:
    robot = panda_world()
    space = ConfigurationSpace(robot)
    qs = free_configurations(robot, 6, seed=11)
    for k in range(3):
        result = RRTConnect(space).solve(qs[2 * k], qs[2 * k + 1], rng=k, time_limit=10.0)
        _check_path(robot, result, qs[2 * k], qs[2 * k + 1], space)


def test_bad_options_and_endpoints() -> None:
    robot = box_world()
    for options in (RRTOptions, RRTConnectOptions, RRTStarOptions):
        with pytest.raises(InvalidArgument):
            options(step=0.0)
        with pytest.raises(InvalidArgument):
            options(step="1")  # type: ignore[arg-type]
        with pytest.raises(InvalidArgument):
            options(neighbors="octree")
    for options in (RRTOptions, RRTStarOptions):
        with pytest.raises(InvalidArgument):
            options(goal_bias=1.0)
        with pytest.raises(InvalidArgument):
            options(goal_bias=-0.1)
    with pytest.raises(InvalidArgument):
        RRTConnectOptions(direct=1)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="steps"):
        RRTConnectOptions(connect="bisect")
    with pytest.raises(InvalidArgument):
        RRTStarOptions(gamma=-1.0)
    with pytest.raises(InvalidArgument):
        plan(robot, START, GOAL, planner="rrt", options=RRTStarOptions())
    with pytest.raises(ConfigurationInCollision):
        plan(robot, np.zeros(2), GOAL, planner="rrt")
    with pytest.raises(OutsideLimits):
        plan(robot, START, np.array([2.0, 0.0]), planner="rrt_star")
    opts = RRTOptions()
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.step = 2.0  # type: ignore[misc]
