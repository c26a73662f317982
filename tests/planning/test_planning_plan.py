"""planning.plan: one entry point for every planner, its typed errors on bad inputs, and the result of a budget
spent (success False with the reason, path (0, nq), never None)."""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from _planar_scenes import GOAL, START, closed_scene, colliding_segments, passage_scene

import robokit
from robokit.errors import (
    ConfigurationInCollision,
    DimensionError,
    InvalidArgument,
    NonFiniteInput,
    OutsideLimits,
)
from robokit.planning import planner as planner_module
from robokit.planning.planner import PLANNERS, Planner, Run, plan, register
from robokit.planning.roadmap import PRMOptions, VisibilityPRMOptions
from robokit.planning.space import ConfigurationSpace
from robokit.results import PlanResult


@pytest.fixture(scope="module")
def passage() -> robokit.Robot:
    return passage_scene()


def test_the_planners_are_named() -> None:
    assert PLANNERS == ("rrt_connect", "rrt", "rrt_star", "prm", "lazy_prm", "visibility_prm")
    for name in PLANNERS:
        assert planner_module.planner_class(name).name == name
        assert callable(getattr(planner_module, name))


@pytest.mark.parametrize("name", PLANNERS)
def test_every_planner_returns_a_valid_path(passage: robokit.Robot, name: str) -> None:
    budget = 1500 if name == "rrt_star" else 20_000  # RRT* improves its path until the budget is spent
    result = plan(passage, START, GOAL, planner=name, rng=0, time_limit=60.0, max_iterations=budget)
    assert isinstance(result, PlanResult)
    assert result.success, result.reason
    assert result.planner == name and result.reason == "solved"
    path = result.path
    assert path.shape[1] == 2 and len(path) >= 3 and not path.flags.writeable
    np.testing.assert_array_equal(path[0], START)
    np.testing.assert_array_equal(path[-1], GOAL)
    assert colliding_segments(passage, path) == []
    space = ConfigurationSpace(passage)
    assert result.length == pytest.approx(space.path_length(path))
    assert result.time_s > 0 and result.collision_checks > 0 and result.nodes >= 2


@pytest.mark.parametrize("name", PLANNERS)
def test_a_goal_equal_to_the_start_is_a_path_of_length_zero(passage: robokit.Robot, name: str) -> None:
    result = plan(passage, START, START.copy(), planner=name, rng=0, max_iterations=50)
    assert result.success and result.length == 0.0
    assert len(result.path) >= 1
    np.testing.assert_array_equal(result.path[0], START)
    np.testing.assert_array_equal(result.path[-1], START)


@pytest.mark.parametrize("name", ["prm", "rrt_connect"])
def test_the_named_functions_are_plan(passage: robokit.Robot, name: str) -> None:
    a = getattr(planner_module, name)(passage, START, GOAL, rng=4, time_limit=30.0)
    b = plan(passage, START, GOAL, planner=name, rng=4, time_limit=30.0)
    np.testing.assert_array_equal(a.path, b.path)


def test_a_space_is_taken_as_it_is(passage: robokit.Robot) -> None:
    space = ConfigurationSpace(passage, weights=[1.0, 2.0])
    result = plan(space, START, GOAL, planner="prm", rng=0)
    assert result.success
    assert result.length == pytest.approx(space.path_length(result.path))
    assert result.collision_checks <= space.checks


def test_a_generator_is_used_as_it_is(passage: robokit.Robot) -> None:
    a = plan(passage, START, GOAL, planner="prm", rng=np.random.default_rng(5))
    b = plan(passage, START, GOAL, planner="prm", rng=5)
    np.testing.assert_array_equal(a.path, b.path)
    assert plan(passage, START, GOAL, planner="prm", rng=None).success


# -- a budget spent is a result, not an error -----------------------------------------------------------------


@pytest.mark.parametrize("name", PLANNERS)
def test_an_iteration_budget_spent_is_a_failure_with_its_reason(name: str) -> None:
    robot = closed_scene()
    result = plan(robot, START, GOAL, planner=name, rng=0, max_iterations=100)
    assert isinstance(result, PlanResult)
    assert not result.success and result.reason == "iteration limit"
    assert result.path.shape == (0, 2) and not result.path.flags.writeable
    assert result.length == math.inf
    assert result.iterations == 100


@pytest.mark.parametrize("name", ["prm", "visibility_prm", "rrt_connect"])
def test_a_time_budget_spent_is_a_failure_with_its_reason(name: str) -> None:
    robot = closed_scene()
    result = plan(robot, START, GOAL, planner=name, rng=0, time_limit=0.2)
    assert not result.success and result.reason == "time limit"
    assert result.path.shape == (0, 2) and result.length == math.inf
    assert result.time_s >= 0.2


# -- bad inputs -------------------------------------------------------------------------------------------


def test_an_unknown_planner_raises_listing_the_planners(passage: robokit.Robot) -> None:
    with pytest.raises(InvalidArgument, match=r"rrt_connect.*visibility_prm.*did you mean 'rrt_connect'"):
        plan(passage, START, GOAL, planner="rrtconnect")
    with pytest.raises(InvalidArgument):
        plan(passage, START, GOAL, planner=3)


@pytest.mark.parametrize("q", [[0.1, 0.2, 0.0], [0.1], [[0.1, 0.2]]])
def test_a_configuration_of_the_wrong_size_raises(passage: robokit.Robot, q: list) -> None:
    with pytest.raises(DimensionError):
        plan(passage, q, GOAL)
    with pytest.raises(DimensionError):
        plan(passage, START, q, planner="prm")


def test_nan_in_a_configuration_raises(passage: robokit.Robot) -> None:
    with pytest.raises(NonFiniteInput):
        plan(passage, [np.nan, 0.2], GOAL)


def test_a_start_in_collision_names_the_pair(passage: robokit.Robot) -> None:
    with pytest.raises(ConfigurationInCollision, match="wall_low") as info:
        plan(passage, [0.5, 0.1], GOAL, planner="prm")
    assert set(info.value.pair) == {"disc", "wall_low"}
    assert set(info.value.links) == {"disc", "universe"}


def test_a_goal_outside_the_limits_names_the_joint(passage: robokit.Robot) -> None:
    with pytest.raises(OutsideLimits, match="'y'") as info:
        plan(passage, START, [0.9, 1.2], planner="visibility_prm")
    assert info.value.joint == "y" and info.value.value == 1.2 and info.value.limits == (0.0, 1.0)


@pytest.mark.parametrize("limit", [0.0, -1.0, "1", True, None])
def test_a_time_limit_that_is_not_positive_raises(passage: robokit.Robot, limit: object) -> None:
    with pytest.raises(InvalidArgument):
        plan(passage, START, GOAL, time_limit=limit)


def test_a_nan_time_limit_raises(passage: robokit.Robot) -> None:
    with pytest.raises(NonFiniteInput):
        plan(passage, START, GOAL, planner="prm", time_limit=float("nan"))


@pytest.mark.parametrize("iterations", [0, -3, 2.5, True])
def test_a_bad_iteration_budget_raises(passage: robokit.Robot, iterations: object) -> None:
    with pytest.raises(InvalidArgument):
        plan(passage, START, GOAL, planner="lazy_prm", max_iterations=iterations)


@pytest.mark.parametrize("rng", [-1, 1.5, "0", True])
def test_a_bad_rng_raises(passage: robokit.Robot, rng: object) -> None:
    with pytest.raises(InvalidArgument, match="rng"):
        plan(passage, START, GOAL, planner="prm", rng=rng)


def test_options_of_another_planner_raise(passage: robokit.Robot) -> None:
    with pytest.raises(InvalidArgument, match="VisibilityPRMOptions"):
        plan(passage, START, GOAL, planner="visibility_prm", options=PRMOptions())
    with pytest.raises(InvalidArgument):
        plan(passage, START, GOAL, planner="prm", options=VisibilityPRMOptions())
    with pytest.raises(InvalidArgument):
        plan(passage, START, GOAL, planner="prm", options={"k": 3})


def test_not_a_robot_raises() -> None:
    with pytest.raises(InvalidArgument, match="robot_or_space"):
        plan("panda", START, GOAL)


def _floating(kind: str) -> robokit.Robot:
    model = pin.Model()
    joint = pin.JointModelFreeFlyer() if kind == "free_flyer" else pin.JointModelPlanar()
    j = model.addJoint(0, joint, pin.SE3.Identity(), "base")
    model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    cmodel = pin.GeometryModel()
    cmodel.addGeometryObject(pin.GeometryObject("ball", j, 0, pin.SE3.Identity(), coal.Sphere(0.1)))
    robot = robokit.Robot(model, cmodel, cmodel.copy(), name=kind)
    robokit.collision.add_obstacle(robot, "pillar", coal.Box(0.2, 0.2, 2.0), pin.SE3.Identity())
    return robot


@pytest.mark.parametrize("kind", ["free_flyer", "planar"])
def test_an_unbounded_translation_needs_bounds(kind: str) -> None:
    robot = _floating(kind)
    qs, qg = pin.neutral(robot.model), pin.neutral(robot.model)
    qs[0], qg[0] = -0.5, 0.5
    with pytest.raises(InvalidArgument, match="'base'"):
        plan(robot, qs, qg)
    n = 3 if kind == "free_flyer" else 2
    lower = np.full(robot.nq, np.nan)
    upper = np.full(robot.nq, np.nan)
    lower[:n], upper[:n] = -1.0, 1.0
    space = ConfigurationSpace(robot, bounds=(lower, upper))
    for name in ("rrt_connect", "prm"):
        result = plan(space, qs, qg, planner=name, rng=0, time_limit=30.0)
        assert result.success, result.reason
        assert colliding_segments(robot, result.path) == []


# -- the base class and its registry ------------------------------------------------------------------------


def test_a_planner_subclass_registers_and_runs_through_plan(passage: robokit.Robot) -> None:
    class Straight(Planner):
        """Tries the straight segment only."""

        def _solve(self, run: Run) -> PlanResult:
            if self.space.edge_free(run.q_start, run.q_goal):
                return run.success([run.q_start, run.q_goal], iterations=1, nodes=2)
            return run.failure("blocked", iterations=1, nodes=2)

    try:
        register("straight", Straight)
        blocked = plan(passage, START, GOAL, planner="straight")
        assert not blocked.success and blocked.reason == "blocked" and blocked.planner == "straight"
        free = plan(passage, START, [0.3, 0.3], planner="straight")
        assert free.success and free.length == pytest.approx(math.hypot(0.2, 0.1))
        with pytest.raises(InvalidArgument, match="takes no options"):
            plan(passage, START, GOAL, planner="straight", options=PRMOptions())
    finally:
        planner_module._CLASSES.pop("straight", None)
    with pytest.raises(InvalidArgument):
        register("", Straight)
    with pytest.raises(InvalidArgument):
        register("x", dict)  # type: ignore[arg-type]


def _wheel() -> robokit.Robot:
    """A bar on a continuous joint (S¹: q = (cos θ, sin θ)) with a pillar it must not sweep through."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "spin")
    model.appendBodyToJoint(j, pin.Inertia.FromBox(1.0, 0.6, 0.05, 0.05), pin.SE3.Identity())
    cmodel = pin.GeometryModel()
    bar = pin.SE3(np.eye(3), np.array([0.3, 0.0, 0.0]))
    cmodel.addGeometryObject(pin.GeometryObject("bar", j, 0, bar, coal.Box(0.6, 0.05, 0.05)))
    robot = robokit.Robot(model, cmodel, cmodel.copy(), name="wheel")
    pillar = pin.SE3(np.eye(3), np.array([0.0, 0.4, 0.0]))  # at θ = π/2
    robokit.collision.add_obstacle(robot, "pillar", coal.Box(0.1, 0.1, 0.5), pillar)
    return robot


@pytest.mark.parametrize("name", ["prm", "lazy_prm", "visibility_prm", "rrt_connect"])
def test_a_continuous_joint_is_planned_on_the_circle(name: str) -> None:
    """θ from 170° to −170°: the short way (20°) crosses ±π, and is free; from 10° to 170° the pillar at 90°
    forces the long way round (200°, not 160°)."""
    robot = _wheel()

    def q(deg: float) -> np.ndarray:
        return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])

    short = plan(robot, q(170.0), q(-170.0), planner=name, rng=0)
    assert short.success and short.length == pytest.approx(math.radians(20.0))
    around = plan(robot, q(10.0), q(170.0), planner=name, rng=0, time_limit=30.0)
    assert around.success
    assert around.length >= math.radians(200.0) - 1e-9
    assert colliding_segments(robot, around.path) == []
    assert np.allclose(np.linalg.norm(around.path, axis=1), 1.0)
