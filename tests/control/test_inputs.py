"""Bad inputs to robokit.control raise typed errors of robokit.errors (issue 14, "Done when"): mismatched state
sizes (x0, costs on another state, an init of the wrong shape), negative weights, unknown frames and
geometries, T = 0, bounds with lower > upper, unknown solvers, bad SolverOptions, and the dynamics' and
problems' own arguments. Each error is also the built-in a user would catch (ValueError, KeyError)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from conftest import cached_robot

from robokit import control
from robokit.control import problems
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    GeometryNotFound,
    InvalidArgument,
    InvalidConfiguration,
    InvalidInput,
    NameNotFound,
    NonFiniteInput,
    UnsupportedJoint,
)
from robokit.textbook import control as textbook

SOLVES = [pytest.param(control.solve, id="fast"), pytest.param(textbook.solve, id="textbook")]


def _kinova() -> tuple[Any, control.ForwardDynamics, np.ndarray]:
    robot = cached_robot("kinova")
    dyn = control.ForwardDynamics(robot, dt=1e-2)
    x0 = np.concatenate([robot.reference_configurations["arm_up"], np.zeros(robot.nv)])
    return robot, dyn, x0


def _problem(T: int = 3) -> control.ShootingProblem:
    _, dyn, x0 = _kinova()
    knot = control.Knot(dyn, [control.StateCost(dyn.state, x0), control.ControlCost(dyn.nu)])
    return control.ShootingProblem(x0, knot, [control.StateCost(dyn.state, x0)], horizon=T)


def _raises(error: type[Exception], call: Callable[[], Any], match: str | None = None) -> Exception:
    with pytest.raises(error, match=match) as info:
        call()
    return info.value


# --- mismatched state sizes ------------------------------------------------------------------------------------


def test_an_initial_state_of_the_wrong_size_or_off_the_manifold_is_refused() -> None:
    robot, dyn, x0 = _kinova()
    knot = control.Knot(dyn, [control.ControlCost(dyn.nu)])
    err = _raises(DimensionError, lambda: control.ShootingProblem(x0[:-1], knot, [], horizon=2), "x0")
    assert isinstance(err, ValueError)
    _raises(DimensionError, lambda: control.ShootingProblem(np.zeros(2 * robot.nv), knot, [], horizon=2))
    bad = x0.copy()
    bad[0] = 3.0  # a continuous joint's (cos, sin) off the unit circle
    _raises(InvalidConfiguration, lambda: control.ShootingProblem(bad, knot, [], horizon=2))
    nan = x0.copy()
    nan[-1] = np.nan
    _raises(NonFiniteInput, lambda: control.ShootingProblem(nan, knot, [], horizon=2))
    hector = cached_robot("hector")
    fly = control.Knot(control.ForwardDynamics(hector, dt=0.1), [])
    q = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0])  # a quaternion of norm √2
    _raises(InvalidConfiguration, lambda: control.ShootingProblem(np.r_[q, np.zeros(6)], fly, [], horizon=2))


def test_costs_on_another_state_or_robot_are_refused() -> None:
    _, dyn, _ = _kinova()
    other = cached_robot("ur5")
    _raises(DimensionError, lambda: control.Knot(dyn, [control.StateCost(control.VectorState(3))]), "state")
    _raises(DimensionError, lambda: control.Knot(dyn, [control.ControlCost(dyn.nu + 1)]), "nu")
    _raises(
        InvalidArgument,
        lambda: control.Knot(dyn, [control.FrameTranslationCost(other, "tool0", np.zeros(3))]),
        "another robot",
    )
    _raises(DimensionError, lambda: control.StateCost(dyn.state, np.zeros(3)), "reference")
    _raises(InvalidArgument, lambda: control.StateCost("kinova"), "state")  # type: ignore[arg-type]
    _raises(InvalidArgument, lambda: control.Knot(dyn, ["a cost"]), "cost")  # type: ignore[list-item]
    _raises(DimensionError, lambda: control.ControlCost(3, reference=np.zeros(4)), "reference")


def test_knots_of_different_sizes_do_not_make_a_problem() -> None:
    robot, dyn, x0 = _kinova()
    shoulder = control.ForwardDynamics(robot, dt=1e-2, actuation=np.eye(robot.nv)[:, :2])
    knots = [control.Knot(dyn, []), control.Knot(shoulder, [])]
    _raises(DimensionError, lambda: control.ShootingProblem(x0, knots, []), "nu")
    pendulum = control.ForwardDynamics(cached_robot("double_pendulum"), dt=1e-2)
    mixed = [control.Knot(dyn, []), control.Knot(pendulum, [])]
    _raises(DimensionError, lambda: control.ShootingProblem(x0, mixed, []), "state")
    terminal = control.Knot(None, [], state=pendulum.state)
    _raises(DimensionError, lambda: control.ShootingProblem(x0, control.Knot(dyn, []), terminal, horizon=2))


@pytest.mark.parametrize("solve", SOLVES)
def test_an_init_of_the_wrong_shape_is_refused(solve: Any) -> None:
    P = _problem()
    T, nx, nu = P.horizon, P.nx, P.nu
    _raises(DimensionError, lambda: solve(P, init=(None, np.zeros((T + 1, nu)))), "us")
    _raises(DimensionError, lambda: solve(P, init=(None, np.zeros((T, nu + 1)))), "us")
    _raises(DimensionError, lambda: solve(P, init=(np.zeros((T, nx)), np.zeros((T, nu)))), "xs")
    _raises(DimensionError, lambda: solve(P, init=(np.zeros((T + 1, nx - 1)), np.zeros((T, nu)))), "xs")
    _raises(NonFiniteInput, lambda: solve(P, init=(None, np.full((T, nu), np.nan))))
    _raises(InvalidArgument, lambda: solve(P, init=(None, [["a"] * nu] * T)), "real numbers")
    _raises(InvalidArgument, lambda: solve(P, init="zeros"))
    _raises(InvalidArgument, lambda: solve(P, init=(1, 2, 3)))
    # states off the manifold: a continuous joint's (cos, sin) of norm ≠ 1
    xs = np.tile(P.x0, (T + 1, 1))
    xs[1, 0] = 5.0
    _raises(InvalidConfiguration, lambda: solve(P, init=(xs, np.zeros((T, nu)))))


def test_a_trajectory_of_the_wrong_shape_has_no_cost_and_no_rollout() -> None:
    P = _problem()
    T, nx, nu = P.horizon, P.nx, P.nu
    _raises(DimensionError, lambda: P.cost(np.zeros((T, nx)), np.zeros((T, nu))))
    _raises(DimensionError, lambda: P.cost(np.tile(P.x0, (T + 1, 1)), np.zeros((T - 1, nu))))
    _raises(DimensionError, lambda: P.rollout(np.zeros((T, nu + 2))))
    _raises(NonFiniteInput, lambda: P.rollout(np.full((T, nu), np.inf)))


# --- weights, names, horizons, bounds --------------------------------------------------------------------------


def _costs(robot: Any, dyn: Any, **kwargs: Any) -> list[Callable[[], Any]]:
    """Every cost class built with ``kwargs`` (weight=…)."""
    frame = "j2s6s200_end_effector"
    out = [
        lambda: control.StateCost(dyn.state, **kwargs),
        lambda: control.ControlCost(dyn.nu, **kwargs),
        lambda: control.FramePlacementCost(robot, frame, np.eye(4), **kwargs),
        lambda: control.FrameTranslationCost(robot, frame, np.zeros(3), **kwargs),
        lambda: control.FrameVelocityCost(robot, frame, **kwargs),
        lambda: control.CoMPositionCost(robot, np.zeros(3), **kwargs),
        lambda: control.JointLimitCost(robot, **kwargs),
        lambda: control.ControlLimitCost(dyn.nu, -np.ones(dyn.nu), np.ones(dyn.nu), **kwargs),
        lambda: control.CollisionCost(robot, (0, 1), **kwargs),
        lambda: control.PeriodicStateCost(control.MultibodyState(cached_robot("double_pendulum")), **kwargs),
    ]
    assert len(out) == len(control.COSTS)
    return out


@pytest.mark.parametrize("weight", [-1.0, -1e-12, np.nan, "1.0", True, None])
def test_a_negative_or_non_numeric_weight_is_refused_by_every_cost(weight: Any) -> None:
    robot, dyn, _ = _kinova()
    for build in _costs(robot, dyn, weight=weight):
        err = _raises(InvalidInput, build)
        assert isinstance(err, (InvalidArgument, NonFiniteInput)), type(err)


def test_negative_row_weights_are_refused() -> None:
    robot, dyn, _ = _kinova()
    a6 = [1.0, 1.0, -0.5, 1.0, 1.0, 1.0]
    _raises(InvalidArgument, lambda: control.StateCost(dyn.state, weights=-np.ones(dyn.state.ndx)), "≥ 0")
    _raises(InvalidArgument, lambda: control.ControlCost(dyn.nu, weights=-np.ones(dyn.nu)), "≥ 0")
    frame = "j2s6s200_end_effector"
    _raises(InvalidArgument, lambda: control.FramePlacementCost(robot, frame, np.eye(4), weights=a6), "≥ 0")
    _raises(DimensionError, lambda: control.FramePlacementCost(robot, frame, np.eye(4), weights=[1.0] * 5))
    _raises(InvalidArgument, lambda: control.CoMPositionCost(robot, np.zeros(3), weights=[1, -1, 1]), "≥ 0")


def test_an_unknown_frame_is_a_frame_not_found_with_the_closest_names() -> None:
    robot, _, _ = _kinova()
    for build in (
        lambda: control.FramePlacementCost(robot, "j2s6s200_end_efector", np.eye(4)),
        lambda: control.FrameTranslationCost(robot, "j2s6s200_end_efector", np.zeros(3)),
        lambda: control.FrameVelocityCost(robot, "j2s6s200_end_efector"),
    ):
        err = _raises(FrameNotFound, build)
        assert isinstance(err, KeyError) and isinstance(err, NameNotFound)
        assert "j2s6s200_end_effector" in err.closest  # type: ignore[attr-defined]
    _raises(FrameNotFound, lambda: control.FramePlacementCost(robot, 10_000, np.eye(4)))


def test_an_unknown_geometry_is_a_geometry_not_found() -> None:
    robot = cached_robot("panda")
    names = [g.name for g in robot.collision_model.geometryObjects]
    err = _raises(GeometryNotFound, lambda: control.CollisionCost(robot, ("panda_hand_O", names[1])))
    assert isinstance(err, KeyError) and "panda_hand_0" in err.closest  # type: ignore[attr-defined]
    _raises(InvalidArgument, lambda: control.CollisionCost(robot, (names[0], names[0])), "same geometry")
    _raises(InvalidArgument, lambda: control.CollisionCost(robot, names[0]), "pair")
    _raises(InvalidArgument, lambda: control.CollisionCost(robot, (names[0], names[1], names[2])), "pair")


@pytest.mark.parametrize("index", [17, -1], ids=["past the end", "negative"])
def test_an_unknown_geometry_index_is_a_geometry_not_found(index: int) -> None:
    robot = cached_robot("panda")
    assert len(robot.collision_model.geometryObjects) <= 17
    _raises(GeometryNotFound, lambda: control.CollisionCost(robot, (0, index)))


def test_a_horizon_of_zero_is_refused() -> None:
    _, dyn, x0 = _kinova()
    knot = control.Knot(dyn, [control.ControlCost(dyn.nu)])
    _raises(InvalidArgument, lambda: control.ShootingProblem(x0, knot, [], horizon=0), "T")
    _raises(InvalidArgument, lambda: control.ShootingProblem(x0, [], []), "T = 0")
    _raises(InvalidArgument, lambda: control.ShootingProblem(x0, knot, []), "horizon")
    _raises(InvalidArgument, lambda: control.ShootingProblem(x0, knot, [], horizon=2.0))  # type: ignore[arg-type]
    _raises(InvalidArgument, lambda: control.ShootingProblem(x0, [knot, knot], [], horizon=3), "2 running")
    for build in problems.PROBLEMS.values():
        _raises(InvalidArgument, lambda build=build: build(horizon=0), "horizon")
    _raises(InvalidArgument, lambda: control.lqr(np.eye(2), np.eye(2), np.eye(2), np.eye(2), horizon=0))


def test_bounds_with_lower_above_upper_are_refused() -> None:
    robot, dyn, _ = _kinova()
    nu = dyn.nu
    lo, hi = -np.ones(nu), np.ones(nu)
    lo[2], hi[2] = 1.0, -1.0
    err = _raises(InvalidArgument, lambda: control.Knot(dyn, [], lower=lo, upper=hi), "lower > upper")
    assert "[2]" in str(err)
    _raises(InvalidArgument, lambda: control.ControlLimitCost(nu, lo, hi), "lower > upper")
    _raises(
        InvalidArgument,
        lambda: control.JointLimitCost(robot, lower=np.ones(robot.nq), upper=np.zeros(robot.nq)),
    )
    _raises(DimensionError, lambda: control.Knot(dyn, [], lower=-np.ones(nu + 1)))
    _raises(NonFiniteInput, lambda: control.Knot(dyn, [], lower=np.full(nu, np.nan)))
    _raises(InvalidArgument, lambda: control.Knot(None, [], state=dyn.state, lower=lo), "terminal")
    # ±inf: no bound
    knot = control.Knot(dyn, [], lower=np.full(nu, -np.inf), upper=np.full(nu, np.inf))
    assert knot.bounds is not None


# --- solvers and options ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("solve", SOLVES)
def test_an_unknown_solver_is_refused_with_the_closest_name(solve: Any) -> None:
    P = _problem()
    err = _raises(InvalidArgument, lambda: solve(P, solver="ilqrr"))
    assert "ilqr" in str(err)
    _raises(InvalidArgument, lambda: solve(P, solver=None))
    _raises(InvalidArgument, lambda: solve(P, solver="ILQR"))
    _raises(InvalidArgument, lambda: solve("not a problem"), "ShootingProblem")


def test_the_fast_path_suggests_its_solvers() -> None:
    err = _raises(InvalidArgument, lambda: control.solve(_problem(), solver="box-ddp"))
    assert "box_ddp" in str(err)


@pytest.mark.parametrize(
    "fields",
    [
        {"max_iterations": -1},
        {"max_iterations": 2.5},
        {"max_iterations": True},
        {"tolerance": 0.0},
        {"tolerance": -1e-9},
        {"tolerance": "1e-9"},
        {"regularization": -1.0},
        {"regularization": 1e-12},  # below min_regularization
        {"regularization": 1e10},  # above max_regularization
        {"min_regularization": -1.0},
        {"max_regularization": 0.0},
        {"regularization_factor": 1.0},
        {"regularization_factor": 0.5},
        {"line_search": ()},
        {"line_search": (1.0, 0.0)},
        {"line_search": (1.5,)},
        {"accept": 0.0},
        {"accept": 1.0},
        {"small_step": 1.0},
        {"small_step": -0.1},
        {"time_limit": 0.0},
        {"time_limit": -1.0},
        {"tolerance": np.nan},
    ],
    ids=lambda f: ",".join(f"{k}={v!r}" for k, v in f.items()),
)
def test_bad_solver_options_are_refused(fields: dict[str, Any]) -> None:
    err = _raises(InvalidInput, lambda: control.SolverOptions(**fields))
    assert isinstance(err, (InvalidArgument, NonFiniteInput))
    # the same values through the textbook layer's mapping of options
    _raises(InvalidInput, lambda: textbook.solve(_problem(), options=fields))


def test_options_of_another_type_and_bad_overrides_are_refused() -> None:
    P = _problem()
    _raises(InvalidArgument, lambda: control.solve(P, options={"max_iterations": 3}), "SolverOptions")
    _raises(InvalidArgument, lambda: control.solve(P, max_iterations=-1))
    _raises(InvalidArgument, lambda: control.solve(P, tolerance=0.0))
    _raises(InvalidArgument, lambda: control.solve(P, callback="print"), "callback")
    options = control.SolverOptions()
    with pytest.raises(AttributeError):  # frozen
        options.tolerance = 1.0  # type: ignore[misc]


# --- dynamics and problem builders -----------------------------------------------------------------------------


def test_bad_dynamics_are_refused() -> None:
    robot = cached_robot("kinova")
    _raises(InvalidArgument, lambda: control.ForwardDynamics(robot, dt=0.0), "dt")
    _raises(InvalidArgument, lambda: control.ForwardDynamics(robot, dt=-0.01), "dt")
    _raises(InvalidArgument, lambda: control.ForwardDynamics(robot, dt="0.01"), "dt")  # type: ignore[arg-type]
    _raises(InvalidArgument, lambda: control.ForwardDynamics(robot, dt=0.01, integrator="rk45"), "integrator")
    _raises(DimensionError, lambda: control.ForwardDynamics(robot, dt=0.01, actuation=np.eye(5)), "actuation")
    _raises(DimensionError, lambda: control.ForwardDynamics(robot, dt=0.01, actuation=np.zeros((6, 0))))
    _raises(
        NonFiniteInput, lambda: control.ForwardDynamics(robot, dt=0.01, actuation=np.full((6, 2), np.nan))
    )
    err = _raises(
        UnsupportedJoint, lambda: control.ForwardDynamics(cached_robot("hector"), dt=0.01, integrator="rk4")
    )
    assert isinstance(err, NotImplementedError) and "euler" in str(err)
    _raises(DimensionError, lambda: control.LinearDynamics(np.ones((2, 3)), np.ones((2, 1))), "A")
    _raises(DimensionError, lambda: control.LinearDynamics(np.eye(2), np.ones((3, 1))), "B")
    _raises(NonFiniteInput, lambda: control.LinearDynamics(np.full((2, 2), np.inf), np.ones((2, 1))))
    _raises(InvalidArgument, lambda: control.LinearDynamics(np.eye(2), np.ones((2, 1)), dt=0.0), "dt")
    _raises(InvalidArgument, lambda: control.Knot("dynamics", []), "dynamics")  # type: ignore[arg-type]
    _raises(InvalidArgument, lambda: control.Knot(None, []), "state")
    _raises(InvalidArgument, lambda: control.VectorState(0))


def test_a_terminal_knot_takes_no_control_cost_and_a_running_knot_needs_dynamics() -> None:
    _, dyn, x0 = _kinova()
    _raises(InvalidArgument, lambda: control.Knot(None, [control.ControlCost(dyn.nu)], state=dyn.state), "u")
    _raises(
        InvalidArgument, lambda: control.ShootingProblem(x0, [control.ControlCost(dyn.nu)], [], horizon=2)
    )
    terminal = control.Knot(None, [], state=dyn.state)
    _raises(InvalidArgument, lambda: control.ShootingProblem(x0, [terminal], []), "dynamics")


def test_the_problem_builders_check_their_arguments() -> None:
    _raises(InvalidArgument, lambda: problems.double_pendulum_swing_up(actuated="wrist"), "actuated")
    _raises(InvalidArgument, lambda: problems.pendulum_swing_up(torque_limit=-1.0), "torque_limit")
    _raises(InvalidArgument, lambda: problems.kinova_reach(dt=0.0), "dt")
    _raises(DimensionError, lambda: problems.kinova_reach(target=(0.1, 0.2)), "target")
    _raises(DimensionError, lambda: problems.double_pendulum_swing_up(x0=np.zeros(3)), "x0")
    _raises(InvalidArgument, lambda: problems.ur5_path(radius=0.0), "radius")
