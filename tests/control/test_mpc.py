"""control.MPC (§8): receding-horizon control closed around robokit's simulators."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robokit import control, simulation
from robokit.control import problems
from robokit.errors import InvalidArgument


def _pendulum_builder() -> tuple[object, control.MPC, np.ndarray]:
    """Hold the single pendulum upright (q = 0) from 0.3 rad off, torque within ±2 N m (box-DDP)."""
    base = problems.pendulum_swing_up(horizon=10)
    robot = base.running[0].dynamics.robot

    def builder(x: np.ndarray, t: float, *, horizon: int, dt: float) -> control.ShootingProblem:
        dyn = control.ForwardDynamics(robot, dt=dt)
        goal = control.PeriodicStateCost(dyn.state, weights=[1.0, 1.0, 0.1], weight=1.0)
        knot = control.Knot(dyn, [control.ControlCost(1, weight=1e-3), goal], lower=[-2.0], upper=[2.0])
        terminal = control.PeriodicStateCost(dyn.state, weights=[1.0, 1.0, 0.1], weight=10.0)
        return control.ShootingProblem(x, knot, [terminal], horizon=horizon)

    mpc = control.MPC(builder, horizon=15, dt=0.02, solver="box_ddp", max_iterations=20)
    return robot, mpc, np.array([0.3, 0.0])


def test_mpc_stabilises_the_pendulum_within_its_torque_bound() -> None:
    robot, mpc, x0 = _pendulum_builder()
    result = mpc.run(robot, x0, duration=1.0)
    traj = result.trajectory
    assert traj.success
    assert len(result.times) == 51  # one solve per control period, and the final sample's
    np.testing.assert_allclose(np.diff(result.times), 0.02, atol=1e-9)
    assert np.all(
        np.abs(traj.tau) <= 2.0 + 1e-9
    )  # u₀ within the bounds, and the feedback on top stays so here
    assert abs(traj.q[-1, 0]) < 0.02 and abs(traj.q[0, 0] - 0.3) < 1e-12
    assert result.iterations.dtype.kind == "i" and result.solve_times.min() > 0.0
    for a in (
        result.times,
        result.solve_times,
        result.iterations,
        result.costs,
        result.converged,
        result.controls,
    ):
        assert not a.flags.writeable


def test_warm_start_saves_iterations() -> None:
    """The shifted previous solution is nearly optimal: fewer iterations per control step than a cold start
    (the Panda's hand following a moving target, the target's motion unknown to each problem)."""
    base = problems.panda_reach(horizon=10, torque_limits=False)
    robot = base.running[0].dynamics.robot
    rotation = base.terminal.costs[0].placement.rotation

    def builder(x: np.ndarray, t: float, *, horizon: int, dt: float) -> control.ShootingProblem:
        dyn = control.ForwardDynamics(robot, dt=dt)
        goal = pin.SE3(rotation, np.array([0.5, 0.15 * np.sin(1.5 * t), 0.4 + 0.1 * np.cos(1.5 * t)]))
        run = [
            control.FramePlacementCost(robot, "panda_hand", goal, weight=1.0),
            control.StateCost(dyn.state, base.x0, weight=1e-1),
            control.ControlCost(7, weight=1e-2),
        ]
        term = [control.FramePlacementCost(robot, "panda_hand", goal, weight=1e2)]
        return control.ShootingProblem(x, control.Knot(dyn, run), term, horizon=horizon)

    iterations = {}
    for warm in (True, False):
        mpc = control.MPC(builder, horizon=20, dt=0.02, warm_start=warm, max_iterations=10)
        result = mpc.run(robot, base.x0, duration=0.4)
        assert result.trajectory.success and result.warm_start is warm
        iterations[warm] = result.mean_iterations
    assert iterations[True] < 0.85 * iterations[False]


def test_mpc_closes_the_loop_around_the_contact_simulator() -> None:
    robot, mpc, x0 = _pendulum_builder()
    sim = simulation.Simulator(robot, dt=0.004)
    result = mpc.run(robot, x0, duration=0.4, simulator=sim)
    assert result.trajectory.success
    assert len(result.times) in (20, 21)
    assert abs(result.trajectory.q[-1, 0]) < abs(x0[0])


def test_bad_mpc_inputs() -> None:
    robot, mpc, x0 = _pendulum_builder()
    with pytest.raises(InvalidArgument):
        control.MPC("not a builder", horizon=5, dt=0.02)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        control.MPC(mpc.problem_builder, horizon=0, dt=0.02)
    with pytest.raises(InvalidArgument):
        control.MPC(mpc.problem_builder, horizon=5, dt=0.0)
    with pytest.raises(InvalidArgument):
        control.MPC(mpc.problem_builder, horizon=5, dt=0.02, solver="sqp")
    wrong = control.MPC(
        lambda x, t, *, horizon, dt: mpc.problem_builder(x, t, horizon=3, dt=dt), horizon=5, dt=0.02
    )
    with pytest.raises(InvalidArgument, match="horizon"):
        wrong.run(robot, x0, duration=0.1)


def test_the_tracking_builder_follows_the_target_over_the_horizon() -> None:
    """problems.panda_tracking: knot k's placement cost is the target of time t + k Δt."""
    base = problems.panda_reach(horizon=5, torque_limits=False)
    robot = base.running[0].dynamics.robot
    P = problems.panda_tracking(robot, base.x0)(base.x0, 0.3, horizon=4, dt=0.02)
    assert P.horizon == 4 and P.name == "panda_tracking"
    for k, knot in enumerate(P.running):
        place = next(c for c in knot.costs if isinstance(c, control.FramePlacementCost))
        assert place.placement.isApprox(problems.moving_target(0.3 + 0.02 * k))
    with pytest.raises(InvalidArgument):
        problems.panda_tracking("panda", base.x0)
