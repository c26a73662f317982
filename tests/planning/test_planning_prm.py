"""PRM, lazy PRM and Visibility-PRM (§6.4.4): valid paths (a fine raw re-check), a roadmap built once and
queried many times, the connection rules, lazy checking, and Visibility-PRM's node count against PRM's."""

from __future__ import annotations

import dataclasses
import itertools

import coal
import numpy as np
import pinocchio as pin
import pytest
from _planar_scenes import GOAL, START, closed_scene, colliding_segments, passage_scene, rooms_scene

import robokit
from robokit import collision
from robokit.errors import InvalidArgument
from robokit.planning.roadmap import NO_PATH, PRM, LazyPRM, PRMOptions, VisibilityPRM, VisibilityPRMOptions
from robokit.planning.space import ConfigurationSpace

ROADMAPS = [PRM, LazyPRM, VisibilityPRM]


@pytest.fixture(scope="module")
def passage() -> robokit.Robot:
    return passage_scene()


@pytest.fixture(scope="module")
def rooms() -> robokit.Robot:
    return rooms_scene()


def _check_path(robot: robokit.Robot, space: ConfigurationSpace, result, qs, qg) -> None:
    assert result.success, result.reason
    path = result.path
    assert path.ndim == 2 and path.shape[1] == robot.nq and len(path) >= 2
    assert not path.flags.writeable
    np.testing.assert_array_equal(path[0], qs)
    np.testing.assert_array_equal(path[-1], qg)
    assert all(space.within_limits(q) for q in path)
    assert colliding_segments(robot, path) == []
    assert result.length == pytest.approx(sum(space.distance(a, b) for a, b in itertools.pairwise(path)))
    assert result.reason == "solved" and result.nodes >= 2 and result.collision_checks > 0


# -- options ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [
        {"k": 0},
        {"k": 2.0},
        {"connection": "nearest"},
        {"connection": "radius"},
        {"radius": -0.1},
        {"batch": 0},
        {"cycles": 1},
        {"neighbors": "octree"},
        {"sampler": "random"},
        {"sampler": "gaussian"},
        {"sampler": "bridge_test", "sigma": 0.0},
    ],
)
def test_bad_prm_options_raise(kwargs: dict) -> None:
    with pytest.raises(InvalidArgument):
        PRMOptions(**kwargs)


@pytest.mark.parametrize("kwargs", [{"max_failures": 0}, {"max_failures": True}, {"batch": -1}])
def test_bad_visibility_options_raise(kwargs: dict) -> None:
    with pytest.raises(InvalidArgument):
        VisibilityPRMOptions(**kwargs)


def test_a_roadmap_takes_only_its_own_options(passage: robokit.Robot) -> None:
    with pytest.raises(InvalidArgument, match="PRMOptions"):
        VisibilityPRM(passage, PRMOptions())
    with pytest.raises(InvalidArgument, match="VisibilityPRMOptions"):
        PRM(passage, VisibilityPRMOptions())


def test_build_needs_a_budget(passage: robokit.Robot) -> None:
    with pytest.raises(InvalidArgument):
        PRM(passage).build()
    with pytest.raises(InvalidArgument):
        PRM(passage).build(0)
    with pytest.raises(InvalidArgument):
        PRM(passage).build(10, time_limit=0.0)


# -- solving --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", ROADMAPS, ids=lambda c: c.name)
@pytest.mark.parametrize("seed", [0, 1])
def test_every_roadmap_solves_the_narrow_passage_with_a_valid_path(
    passage: robokit.Robot, cls: type, seed: int
) -> None:
    space = ConfigurationSpace(passage)
    result = cls(space).solve(START, GOAL, rng=seed, time_limit=60.0)
    _check_path(passage, space, result, START, GOAL)
    assert result.planner == cls.name
    assert len(result.path) >= 3  # the straight line crosses the wall


@pytest.mark.parametrize("cls", ROADMAPS, ids=lambda c: c.name)
def test_the_same_seed_gives_the_same_path(rooms: robokit.Robot, cls: type) -> None:
    a = cls(rooms).solve(START, GOAL, rng=3, time_limit=60.0)
    b = cls(rooms).solve(START, GOAL, rng=3, time_limit=60.0)
    np.testing.assert_array_equal(a.path, b.path)
    assert (a.nodes, a.iterations) == (b.nodes, b.iterations)


@pytest.mark.parametrize("cls", ROADMAPS, ids=lambda c: c.name)
def test_no_path_through_a_closed_wall_is_a_failure_with_its_reason(cls: type) -> None:
    robot = closed_scene()
    result = cls(robot).solve(START, GOAL, rng=0, max_iterations=150)
    assert not result.success
    assert result.reason == "iteration limit"
    assert result.path.shape == (0, 2) and result.length == np.inf
    assert result.iterations == 150


@pytest.mark.parametrize(
    ("sampler", "sigma"),
    [("halton", None), ("sobol", None), ("gaussian", 0.05), ("bridge_test", 0.1), ("obstacle_based", 0.02)],
)
def test_the_samplers_of_section_6_4_2_feed_the_roadmaps(passage: robokit.Robot, sampler: str, sigma) -> None:
    space = ConfigurationSpace(passage)
    for cls, options in (
        (PRM, PRMOptions(sampler=sampler, sigma=sigma)),
        (VisibilityPRM, VisibilityPRMOptions(sampler=sampler, sigma=sigma)),
    ):
        result = cls(space, options).solve(START, GOAL, rng=0, time_limit=60.0)
        _check_path(passage, space, result, START, GOAL)


# -- build once, query many ---------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", ROADMAPS, ids=lambda c: c.name)
def test_a_roadmap_built_once_answers_many_queries(rooms: robokit.Robot, cls: type) -> None:
    space = ConfigurationSpace(rooms)
    roadmap = cls(space).build(400 if cls is not VisibilityPRM else 3000)
    size, edges = len(roadmap), len(roadmap.edges)
    assert size == len(roadmap.nodes) > 0
    rng = np.random.default_rng(7)
    pairs = []
    while len(pairs) < 5:
        q1, q2 = space.sample(rng), space.sample(rng)
        if space.is_valid(q1) and space.is_valid(q2):
            pairs.append((q1, q2))
    for q1, q2 in pairs:
        result = roadmap.query(q1, q2)
        _check_path(rooms, space, result, q1, q2)
        assert result.iterations == 0 and result.nodes == size
    assert len(roadmap) == size  # queries do not grow the roadmap
    if cls is not LazyPRM:  # lazy PRM drops the edges it found in collision
        assert len(roadmap.edges) == edges
    again = roadmap.query(*pairs[0])
    np.testing.assert_array_equal(again.path, roadmap.query(*pairs[0]).path)


def test_a_query_between_components_reports_no_path() -> None:
    robot = closed_scene()
    roadmap = PRM(robot).build(300)
    assert roadmap.components() >= 2
    result = roadmap.query(START, GOAL)
    assert not result.success and result.reason == NO_PATH
    assert result.path.shape == (0, 2) and result.length == np.inf


def test_the_same_pair_joined_by_a_free_segment_needs_no_roadmap(rooms: robokit.Robot) -> None:
    roadmap = PRM(rooms).build(20)
    q1, q2 = np.array([0.1, 0.1]), np.array([0.2, 0.15])
    result = roadmap.query(q1, q2)
    assert result.success and result.length <= ConfigurationSpace(rooms).distance(q1, q2) + 1e-12


def test_two_builds_continue_the_generator(rooms: robokit.Robot) -> None:
    roadmap = PRM(rooms).build(50)
    first = roadmap.nodes.copy()
    roadmap.build(50)
    assert roadmap.samples == 100
    assert len(np.unique(np.round(roadmap.nodes, 12), axis=0)) == len(roadmap)  # no sample drawn twice
    np.testing.assert_array_equal(roadmap.nodes[: len(first)], first)


# -- the connection rules ---------------------------------------------------------------------------------


def test_roadmap_edges_are_free_and_join_near_nodes(rooms: robokit.Robot) -> None:
    space = ConfigurationSpace(rooms)
    roadmap = PRM(space, PRMOptions(k=6)).build(200)
    nodes, edges = roadmap.nodes, roadmap.edges
    assert len(edges) <= 6 * len(nodes)
    for i, j in edges[::5]:
        assert colliding_segments(rooms, np.array([nodes[i], nodes[j]])) == []


def test_the_kdtree_and_brute_force_build_the_same_roadmap(rooms: robokit.Robot) -> None:
    """Both neighbour structures are exact: the same samples give the same edges, and the same path."""
    for options in (PRMOptions(), PRMOptions(connection="radius", radius=0.2)):
        kd = PRM(rooms, options).build(150)
        brute = PRM(rooms, dataclasses.replace(options, neighbors="brute")).build(150)
        np.testing.assert_array_equal(kd.nodes, brute.nodes)
        np.testing.assert_array_equal(kd.edges, brute.edges)
        np.testing.assert_array_equal(kd.query(START, GOAL).path, brute.query(START, GOAL).path)


def test_radius_connection_joins_only_nodes_within_the_radius(rooms: robokit.Robot) -> None:
    space = ConfigurationSpace(rooms)
    roadmap = PRM(space, PRMOptions(connection="radius", radius=0.15, k=5)).build(200)
    d = [space.distance(roadmap.nodes[i], roadmap.nodes[j]) for i, j in roadmap.edges]
    assert d and max(d) <= 0.15 + 1e-12
    result = roadmap.query(START, GOAL)
    _check_path(rooms, space, result, START, GOAL)


def test_without_cycles_the_roadmap_is_a_forest(rooms: robokit.Robot) -> None:
    roadmap = PRM(rooms, PRMOptions(cycles=False)).build(200)
    assert len(roadmap.edges) == len(roadmap) - roadmap.components()
    with_cycles = PRM(rooms).build(200)
    assert len(with_cycles.edges) > len(with_cycles) - with_cycles.components()


def test_lazy_prm_checks_fewer_edges_than_prm_on_the_same_samples(rooms: robokit.Robot) -> None:
    for seed in range(3):
        eager_planner, lazy_planner = PRM(rooms), LazyPRM(rooms)
        eager = eager_planner.solve(START, GOAL, rng=seed, time_limit=60.0)
        lazy = lazy_planner.solve(START, GOAL, rng=seed, time_limit=60.0)
        assert eager.success and lazy.success
        assert lazy.nodes == eager.nodes  # the same samples; only the edges checked differ
        # the shortest path over the free edges of the same roadmap: the same path
        np.testing.assert_array_equal(lazy.path, eager.path)
        assert lazy_planner.edge_checks < eager_planner.edge_checks / 2
        assert lazy.collision_checks < eager.collision_checks
        assert lazy_planner.edge_checks <= len(lazy_planner._rows)  # each edge checked at most once


# -- Visibility-PRM ---------------------------------------------------------------------------------------


def test_visibility_guards_do_not_see_each_other_and_connectors_join_components(rooms: robokit.Robot) -> None:
    space = ConfigurationSpace(rooms)
    vis = VisibilityPRM(space, VisibilityPRMOptions(max_failures=30)).build(5000)
    assert vis.failures == 30  # stopped by the coverage estimate, not by n
    nodes, guards = vis.nodes, vis.guards.tolist()
    for a, b in itertools.combinations(guards, 2):
        assert not space.edge_free(nodes[a], nodes[b])
    degree = np.bincount(vis.edges.ravel(), minlength=len(vis))
    edges = {tuple(e) for e in vis.edges.tolist()}
    for c in vis.connectors.tolist():
        assert degree[c] >= 2
        assert all(g in guards for e in edges if c in e for g in e if g != c)
    assert len(vis.edges) == len(vis) - vis.components()  # guards and connectors: a forest


def test_visibility_prm_needs_far_fewer_nodes_than_prm(passage: robokit.Robot, rooms: robokit.Robot) -> None:
    """Same scenes, same seeds, both succeed every time; batch=1: each stops at the first sample that joins
    q_start and q_goal, so ``nodes`` is the smallest roadmap that solved it. Measured (20 seeds): passage
    PRM median 18 nodes (8–155) vs Visibility-PRM 5 (5–5); rooms 20.5 (6–49) vs 7 (5–7)."""
    for robot in (passage, rooms):
        prm_nodes, vis_nodes = [], []
        for seed in range(10):
            a = PRM(robot, PRMOptions(batch=1)).solve(START, GOAL, rng=seed, time_limit=60.0)
            b = VisibilityPRM(robot, VisibilityPRMOptions(batch=1)).solve(
                START, GOAL, rng=seed, time_limit=60.0
            )
            assert a.success and b.success
            prm_nodes.append(a.nodes)
            vis_nodes.append(b.nodes)
        assert np.median(prm_nodes) >= 2.5 * np.median(vis_nodes), (prm_nodes, vis_nodes)
        assert max(vis_nodes) <= 7, vis_nodes


# -- a realistic scene ----------------------------------------------------------------------------------------


def test_prm_plans_the_panda_around_a_box() -> None:
    robot = robokit.load("panda")
    collision.add_obstacle(
        robot, "box", coal.Box(0.15, 0.1, 0.4), pin.SE3(np.eye(3), np.array([0.35, 0.0, 0.45]))
    )
    space = ConfigurationSpace(robot)
    q_start = robot.q0.copy()
    q_start[0] = -1.2
    q_goal = robot.q0.copy()
    q_goal[0] = 1.2
    assert colliding_segments(
        robot, np.array([q_start, q_goal]), step=0.01
    )  # the straight motion hits the box
    for cls in (LazyPRM, VisibilityPRM):
        result = cls(space).solve(q_start, q_goal, rng=0, time_limit=30.0)
        _check_path(robot, space, result, q_start, q_goal)


def test_lazy_and_visibility_prm_solve_the_pyroboplan_panda_problems() -> None:
    """The benchmark's Panda scene (five obstacles, 74 pairs): valid paths at a 0.005 rad raw re-check."""
    from robokit.planning import scenes

    scene = scenes.panda_scene()
    space = scene.space()
    problems = scenes.problems(scene, 3, rng=0)
    for (q_start, q_goal), seed in zip(problems, problems.seeds, strict=True):
        for cls in (LazyPRM, VisibilityPRM):
            result = cls(space).solve(q_start, q_goal, rng=seed, time_limit=30.0)
            assert result.success, result.reason
            assert colliding_segments(scene.robot, result.path, step=5e-3) == []
