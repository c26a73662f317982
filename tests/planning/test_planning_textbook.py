"""The textbook twins of the sampling-based planners (robokit.textbook.planning): the same names and signatures
as the fast path, paths on the same scenes, the same typed errors — and a thin obstacle that the fixed-resolution
edge check lets through while the fast path's certified check does not."""

from __future__ import annotations

import inspect
import itertools
import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from _planar_scenes import (
    GOAL,
    START,
    box_at,
    closed_scene,
    colliding_segments,
    disc_robot,
    passage_scene,
    rooms_scene,
)
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

import robokit
from robokit.errors import (
    ConfigurationInCollision,
    DimensionError,
    InvalidArgument,
    NonFiniteInput,
    OutsideLimits,
)
from robokit.planning import planner as fast
from robokit.planning.space import ConfigurationSpace
from robokit.planning.tree import RRTConnectOptions, RRTOptions
from robokit.results import PlanResult
from robokit.textbook import planning as textbook

NAMES = ("plan", "prm", "lazy_prm", "visibility_prm", "rrt", "rrt_connect", "rrt_star")
#: Budgets that let every textbook planner finish quickly on the small scenes (RRT* spends all of its own).
BUDGET = {"rrt_star": 600}
OPTIONS = {"rrt": {"step": 0.2}, "rrt_connect": {"step": 0.2}, "rrt_star": {"step": 0.2}}


@pytest.fixture(scope="module")
def passage() -> robokit.Robot:
    return passage_scene()


@pytest.fixture(scope="module")
def rooms() -> robokit.Robot:
    return rooms_scene()


def _signature(f: object) -> list[tuple[str, object, object]]:
    return [(p.name, p.kind, p.default) for p in inspect.signature(f).parameters.values()]  # type: ignore[arg-type]


@pytest.mark.parametrize("name", NAMES)
def test_both_layers_have_the_same_names_and_signatures(name: str) -> None:
    assert name in textbook.__all__
    assert _signature(getattr(fast, name)) == _signature(getattr(textbook, name))
    assert textbook.PlanResult is PlanResult


@pytest.mark.parametrize("name", fast.PLANNERS)
@pytest.mark.parametrize("scene", ["passage", "rooms"])
def test_both_layers_find_paths_on_the_same_scenes(
    passage: robokit.Robot, rooms: robokit.Robot, name: str, scene: str
) -> None:
    robot = passage if scene == "passage" else rooms
    ours = textbook.plan(
        robot, START, GOAL, planner=name, rng=0, max_iterations=BUDGET.get(name), options=OPTIONS.get(name)
    )
    theirs = fast.plan(robot, START, GOAL, planner=name, rng=0, max_iterations=BUDGET.get(name, 20_000))
    for result in (ours, theirs):
        assert result.success, (result.planner, result.reason)
        assert result.planner == name
        np.testing.assert_array_equal(result.path[0], START)
        np.testing.assert_array_equal(result.path[-1], GOAL)
        assert not result.path.flags.writeable
        space = ConfigurationSpace(robot)
        assert result.length == pytest.approx(space.path_length(result.path))
    for a, b in itertools.pairwise(ours.path):  # free at the textbook's own resolution
        assert textbook.edge_free(robot, a, b, resolution=textbook.FIXED_RESOLUTION)
    assert colliding_segments(robot, theirs.path) == []  # the fast path: free at a fine raw re-check


@pytest.mark.parametrize("name", fast.PLANNERS)
def test_a_goal_equal_to_the_start_is_a_path_of_length_zero(passage: robokit.Robot, name: str) -> None:
    result = textbook.plan(passage, START, START.copy(), planner=name, max_iterations=50)
    assert result.success and result.length == 0.0
    np.testing.assert_array_equal(result.path[-1], START)


def test_rrt_steers_with_one_unit(rooms: robokit.Robot) -> None:
    """§6.4.5: each new node is at most one step from its parent (the last edge joins q_goal)."""
    for step in (0.1, 0.25):
        result = textbook.rrt(rooms, START, GOAL, rng=1, options={"step": step})
        assert result.success
        d = [np.linalg.norm(b - a) for a, b in itertools.pairwise(result.path)]
        assert max(d) <= step + 1e-12


def test_the_fast_options_are_read_by_field_name(rooms: robokit.Robot) -> None:
    a = textbook.rrt(rooms, START, GOAL, rng=2, options=RRTOptions(step=0.2, goal_bias=0.1))
    b = textbook.rrt(rooms, START, GOAL, rng=2, options={"step": 0.2, "goal_bias": 0.1})
    np.testing.assert_array_equal(a.path, b.path)
    with pytest.raises(InvalidArgument, match="unknown fields"):
        textbook.rrt(rooms, START, GOAL, options={"stepsize": 0.2})


def test_rrt_star_shortens_its_path_over_time(rooms: robokit.Robot) -> None:
    result = textbook.rrt_star(rooms, START, GOAL, rng=0, max_iterations=800, options={"step": 0.2})
    assert result.success and result.iterations == 800
    lengths = [v for _, v in result.history]
    times = [t for t, _ in result.history]
    assert len(lengths) >= 2 and lengths == sorted(lengths, reverse=True) and times == sorted(times)
    assert result.length == pytest.approx(lengths[-1])
    first = textbook.rrt(rooms, START, GOAL, rng=0, options={"step": 0.2})
    assert result.length < first.length


def test_visibility_prm_keeps_fewer_nodes_than_prm_in_the_textbook_too(passage: robokit.Robot) -> None:
    prm = [textbook.prm(passage, START, GOAL, rng=s).nodes for s in range(5)]
    vis = [textbook.visibility_prm(passage, START, GOAL, rng=s).nodes for s in range(5)]
    assert max(vis) < min(prm), (prm, vis)


def test_lazy_prm_checks_fewer_configurations_than_prm(rooms: robokit.Robot) -> None:
    for seed in range(3):
        eager = textbook.prm(rooms, START, GOAL, rng=seed)
        lazy = textbook.lazy_prm(rooms, START, GOAL, rng=seed)
        assert eager.success and lazy.success
        assert lazy.collision_checks < eager.collision_checks


def test_heap_dijkstra_agrees_with_scipy() -> None:
    rng = np.random.default_rng(0)
    n = 60
    adjacency: list[dict[int, float]] = [{} for _ in range(n)]
    rows, cols, weights = [], [], []
    for _ in range(150):
        i, j = (int(x) for x in rng.integers(0, n, 2))
        if i != j and j not in adjacency[i]:
            w = float(rng.uniform(0.1, 2.0))
            adjacency[i][j] = adjacency[j][i] = w
            rows.append(i)
            cols.append(j)
            weights.append(w)
    dist = scipy_dijkstra(csr_matrix((weights, (rows, cols)), shape=(n, n)), directed=False, indices=0)
    for target in range(n):
        path = textbook.dijkstra(adjacency, 0, target)
        if not math.isfinite(dist[target]):
            assert path is None
            continue
        assert path is not None and path[0] == 0 and path[-1] == target
        assert sum(adjacency[a][b] for a, b in itertools.pairwise(path)) == pytest.approx(dist[target])


# -- why the fast path certifies its edges ------------------------------------------------------------------


def _thin_wall() -> robokit.Robot:
    """A sheet 2 mm thick across the whole square and a disc of radius 1 cm: no path exists, and C_obs is a
    band 22 mm wide, narrower than the textbook's 5 cm resolution."""
    robot = disc_robot(0.01)
    box_at(robot, "sheet", (0.499, -0.1), (0.501, 1.1))
    return robot


def test_a_fixed_resolution_lets_a_thin_obstacle_through() -> None:
    robot = _thin_wall()
    ours = textbook.rrt_connect(robot, START, GOAL, rng=0, options={"step": 0.3})
    assert ours.success  # ... a "path" through the sheet
    crossing = colliding_segments(robot, ours.path)
    assert crossing, "the sampled check saw the sheet on every segment"
    space = ConfigurationSpace(robot)
    for i in crossing:  # the certified check refuses each of those segments
        assert not space.edge_free(ours.path[i], ours.path[i + 1])
        assert textbook.edge_free(robot, ours.path[i], ours.path[i + 1], resolution=textbook.FIXED_RESOLUTION)
        assert not textbook.edge_free(robot, ours.path[i], ours.path[i + 1], resolution=1e-3)
    theirs = fast.rrt_connect(
        robot, START, GOAL, rng=0, max_iterations=300, options=RRTConnectOptions(step=0.3)
    )
    assert not theirs.success and theirs.reason == "iteration limit"
    assert fast.plan(robot, START, GOAL, planner="prm", rng=0, max_iterations=300).success is False


# -- the same typed errors ----------------------------------------------------------------------------------


@pytest.mark.parametrize("impl", [fast.plan, textbook.plan], ids=["fast", "textbook"])
def test_both_layers_raise_the_same_errors(passage: robokit.Robot, impl: object) -> None:
    call = impl  # type: ignore[assignment]
    with pytest.raises(DimensionError):
        call(passage, [0.1, 0.2, 0.3], GOAL)
    with pytest.raises(NonFiniteInput):
        call(passage, [0.1, np.nan], GOAL)
    with pytest.raises(ConfigurationInCollision) as info:
        call(passage, START, [0.5, 0.1], planner="prm")
    assert set(info.value.pair) == {"disc", "wall_low"} and set(info.value.links) == {"disc", "universe"}
    with pytest.raises(OutsideLimits) as limits:
        call(passage, [-0.2, 0.5], GOAL)
    assert limits.value.joint == "x" and limits.value.limits == (0.0, 1.0)
    with pytest.raises(InvalidArgument, match="did you mean 'rrt_star'"):
        call(passage, START, GOAL, planner="rrt_str")
    for bad in (0.0, -2.0, "3"):
        with pytest.raises(InvalidArgument):
            call(passage, START, GOAL, time_limit=bad)
    with pytest.raises(NonFiniteInput):
        call(passage, START, GOAL, time_limit=math.nan)
    with pytest.raises(InvalidArgument):
        call(passage, START, GOAL, max_iterations=0)
    with pytest.raises(InvalidArgument):
        call(passage, START, GOAL, rng=-1)


def test_a_free_flyer_needs_bounds_in_the_textbook_too() -> None:
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    cmodel = pin.GeometryModel()
    cmodel.addGeometryObject(pin.GeometryObject("ball", j, 0, pin.SE3.Identity(), coal.Sphere(0.1)))
    robot = robokit.Robot(model, cmodel, cmodel.copy(), name="ball")
    robokit.collision.add_obstacle(robot, "pillar", coal.Box(0.2, 0.2, 2.0), pin.SE3.Identity())
    qs, qg = pin.neutral(model), pin.neutral(model)
    qs[0], qg[0] = -0.5, 0.5
    with pytest.raises(InvalidArgument, match="'base'"):
        textbook.plan(robot, qs, qg)
    lower, upper = np.full(7, np.nan), np.full(7, np.nan)
    lower[:3], upper[:3] = -1.0, 1.0
    space = ConfigurationSpace(robot, bounds=(lower, upper))
    result = textbook.rrt_connect(space, qs, qg, rng=0, options={"step": 0.3})
    assert result.success
    assert all(abs(np.linalg.norm(q[3:]) - 1.0) < 1e-9 for q in result.path)


@pytest.mark.parametrize("name", fast.PLANNERS)
def test_a_budget_spent_is_a_failure_in_the_textbook_too(name: str) -> None:
    robot = closed_scene()
    result = textbook.plan(robot, START, GOAL, planner=name, rng=0, max_iterations=100)
    assert not result.success and result.reason == "iteration limit"
    assert result.path.shape == (0, 2) and result.length == math.inf and result.iterations == 100
    timed = textbook.plan(robot, START, GOAL, planner=name, rng=0, time_limit=0.1)
    assert not timed.success and timed.reason == "time limit"
