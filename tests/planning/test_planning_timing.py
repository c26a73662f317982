"""Time parameterisation (robokit.planning.timing): rest-to-rest trapezoids within the limits, on the path."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from rrt_scenes import box_world, panda_world, planar_disc

import robokit
from robokit import collision
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput
from robokit.planning.timing import (
    ACCELERATION_TIME,
    TimedPath,
    check_trajectory,
    time_parameterize,
)
from robokit.results import PlanResult

TOL = 1e-9


def _panda_path(seed: int = 0, k: int = 5) -> tuple[robokit.Robot, np.ndarray]:
    robot = panda_world()
    rng = np.random.default_rng(seed)
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    return robot, rng.uniform(lo, hi, size=(k, robot.nq))


def _planar_se2() -> robokit.Robot:
    model = pin.Model()
    model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "base")
    model.velocityLimit[:] = [0.5, 0.3, 1.0]
    return robokit.Robot(model, name="planar_se2")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_limits_respected_by_finite_differences(seed: int) -> None:
    robot, P = _panda_path(seed)
    amax = np.full(robot.nv, 3.0)
    timed = time_parameterize(robot, P, acceleration_limits=amax, dt=0.002)
    vmax = robot.model.velocityLimit
    assert np.all(np.abs(timed.v) <= vmax * (1 + TOL))
    assert np.all(np.abs(timed.a) <= amax * (1 + TOL))
    dt = np.diff(timed.t)[:, None]
    fd_v = (
        np.array([pin.difference(robot.model, a, b) for a, b in zip(timed.q[:-1], timed.q[1:], strict=True)])
        / dt
    )
    assert np.all(np.abs(fd_v) <= vmax * (1 + 1e-6))
    fd_a = np.diff(timed.v, axis=0) / dt
    assert np.all(np.abs(fd_a) <= amax * (1 + 1e-6))
    # second differences of q (the acceleration seen by a controller sampling q only)
    h = timed.dt
    inner = np.flatnonzero(np.abs(np.diff(timed.t) - h) < 1e-12)
    inner = inner[inner + 2 < len(timed.t)]
    dd = (timed.q[inner + 2] - 2 * timed.q[inner + 1] + timed.q[inner]) / h**2
    assert np.all(np.abs(dd) <= amax * (1 + 1e-6))


def test_rest_to_rest_and_synchronised() -> None:
    robot, P = _panda_path(3)
    timed = time_parameterize(robot, P, dt=0.01)
    assert np.array_equal(timed.q[0], P[0]) and np.allclose(timed.q[-1], P[-1], atol=1e-15)
    assert not np.any(timed.v[0]) and not np.any(timed.v[-1])
    assert timed.t[0] == 0.0 and timed.t[-1] == pytest.approx(timed.duration, abs=1e-15)
    assert len(timed.knots) == len(P) and timed.knots[-1] == timed.duration
    for i, t in enumerate(timed.knots):  # every DoF reaches waypoint i at the same time, at rest
        q, v, _ = timed.at(t)
        assert np.allclose(q, P[i], atol=1e-12)
        assert np.allclose(v, 0.0, atol=1e-12)


def test_samples_stay_on_the_segments() -> None:
    robot, P = _panda_path(4, k=6)
    timed = time_parameterize(robot, P, dt=0.01)
    model = robot.model
    for t, q in zip(timed.t, timed.q, strict=True):
        i, s = timed.segment_of(t)
        assert np.allclose(q, pin.interpolate(model, P[i], P[i + 1], s), atol=1e-12)
        # independently of the timing's own bookkeeping: q splits the segment's length exactly
        d = np.linalg.norm
        whole = d(pin.difference(model, P[i], P[i + 1]))
        split = d(pin.difference(model, P[i], q)) + d(pin.difference(model, q, P[i + 1]))
        assert split == pytest.approx(whole, abs=1e-9)


def test_trapezoid_and_triangle_durations() -> None:
    robot = planar_disc()
    v1, a1 = np.array([1.0, 1.0]), np.array([1.0, 1.0])
    # 2 units at v̄ = ā = 1: accelerate 1 s (0.5), cruise 1 s (1), decelerate 1 s (0.5): T = 3
    timed = time_parameterize(robot, [[-1.0, 0.0], [1.0, 0.0]], velocity_limits=v1, acceleration_limits=a1)
    assert timed.duration == pytest.approx(3.0, abs=1e-12)
    assert np.max(np.abs(timed.v[:, 0])) == pytest.approx(1.0, abs=1e-9)
    # 1 unit: the cruise speed is just reached at s = 1/2: the triangle, T = 2
    timed = time_parameterize(robot, [[0.0, 0.0], [1.0, 0.0]], velocity_limits=v1, acceleration_limits=a1)
    assert timed.duration == pytest.approx(2.0, abs=1e-12)
    # 0.25 units: a triangle below the velocity limit, T = 2 √(0.25 / ā) = 1
    timed = time_parameterize(robot, [[0.0, 0.0], [0.25, 0.0]], velocity_limits=v1, acceleration_limits=a1)
    assert timed.duration == pytest.approx(1.0, abs=1e-12)
    assert np.max(np.abs(timed.v)) < 1.0


def test_each_segment_saturates_a_limit() -> None:
    """Time-optimal rest-to-rest: on each segment some DoF reaches its velocity or acceleration limit."""
    robot, P = _panda_path(5)
    amax = np.full(robot.nv, 5.0)
    timed = time_parameterize(robot, P, acceleration_limits=amax, dt=0.001)
    vmax = robot.model.velocityLimit
    for i in range(len(P) - 1):
        on = (timed.t >= timed.knots[i]) & (timed.t <= timed.knots[i + 1])
        ratio_v = np.max(np.abs(timed.v[on]) / vmax)
        ratio_a = np.max(np.abs(timed.a[on]) / amax)
        assert ratio_a == pytest.approx(1.0, abs=1e-12)
        assert ratio_v <= 1 + TOL


def test_default_acceleration_and_resample() -> None:
    robot, P = _panda_path(6)
    timed = time_parameterize(robot, P, dt=0.02)
    assert np.allclose(timed.acceleration_limits, robot.model.velocityLimit / ACCELERATION_TIME)
    finer = timed.sample(0.01)
    assert isinstance(finer, TimedPath) and finer.duration == timed.duration
    assert np.allclose(finer.q[::2][: len(timed) - 1], timed.q[: len(timed) - 1], atol=1e-12)
    assert not timed.q.flags.writeable and not timed.v.flags.writeable


def test_planar_joint_se2() -> None:
    robot = _planar_se2()
    P = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.5, 0.0, 1.0], [0.0, 1.0, -1.0, 0.0]])
    timed = time_parameterize(robot, P, acceleration_limits=[1.0, 1.0, 2.0], dt=0.005)
    assert np.all(np.abs(timed.v) <= np.array([0.5, 0.3, 1.0]) * (1 + TOL))
    assert np.allclose(np.hypot(timed.q[:, 2], timed.q[:, 3]), 1.0, atol=1e-12)
    assert np.allclose(timed.q[-1], P[-1], atol=1e-12)
    fd = np.array([pin.difference(robot.model, a, b) for a, b in zip(timed.q[:-1], timed.q[1:], strict=True)])
    assert np.all(np.abs(fd / np.diff(timed.t)[:, None]) <= np.array([0.5, 0.3, 1.0]) * (1 + 1e-6))


def test_single_waypoint_and_duplicates() -> None:
    robot = planar_disc()
    timed = time_parameterize(robot, [[0.2, 0.3]])
    assert timed.duration == 0.0 and len(timed) == 1
    timed = time_parameterize(robot, [[0.0, 0.0], [0.0, 0.0], [0.5, 0.0], [0.5, 0.0]])
    assert len(timed.waypoints) == 2 and timed.duration > 0


def test_check_trajectory_detects_a_collision_and_passes_a_free_motion() -> None:
    robot = box_world()
    through = time_parameterize(robot, [[-1.0, 0.0], [1.0, 0.0]], acceleration_limits=[1.0, 1.0])
    result = check_trajectory(robot, through, resolution=0.01)
    assert not result.collision_free and result.pair == ("disc", "box")
    assert result.t is not None
    q, _, _ = through.at(result.t)
    assert collision.in_collision(robot, q)  # the reported time is a colliding configuration
    assert abs(q[0]) <= 0.3 + 0.05 + 0.01  # on the box's face, within the resolution
    around = time_parameterize(
        robot, [[-1.0, 0.0], [-1.0, 0.7], [1.0, 0.7], [1.0, 0.0]], acceleration_limits=[1.0, 1.0]
    )
    result = check_trajectory(robot, around, resolution=0.005)
    assert result.collision_free and result.t is None
    assert result.samples >= math.ceil((0.7 + 2.0 + 0.7) / 0.005)


def test_accepts_a_plan_result() -> None:
    robot = planar_disc()
    path = np.array([[0.0, 0.0], [0.5, 0.5]])
    path.setflags(write=False)
    ok = PlanResult(True, path, 0.7, "solved", 1, 2, 0, 0.0, "rrt")
    assert time_parameterize(robot, ok).duration > 0
    failed = PlanResult(False, np.empty((0, 2)), math.inf, "time limit", 1, 2, 0, 0.0, "rrt")
    with pytest.raises(InvalidArgument, match="time limit"):
        time_parameterize(robot, failed)


def test_bad_inputs() -> None:
    robot = planar_disc()
    P = [[0.0, 0.0], [0.5, 0.0]]
    with pytest.raises(InvalidArgument):
        time_parameterize(robot, P, dt=0.0)
    with pytest.raises(DimensionError):
        time_parameterize(robot, P, velocity_limits=[1.0, 1.0, 1.0])
    with pytest.raises(InvalidArgument):
        time_parameterize(robot, P, velocity_limits=[1.0, -1.0])
    with pytest.raises(NonFiniteInput):
        time_parameterize(robot, P, acceleration_limits=[1.0, math.nan])
    with pytest.raises(DimensionError):
        time_parameterize(robot, [[0.0, 0.0, 0.0]])
    with pytest.raises(DimensionError):
        time_parameterize(robot, np.zeros((0, 2)))
    with pytest.raises(InvalidArgument, match="space"):
        time_parameterize("robot", P)
    unlimited = _planar_se2()
    unlimited.model.velocityLimit[:] = unlimited.model.upperVelocityLimit[:] = 1.8e308
    with pytest.raises(InvalidArgument, match="acceleration"):
        time_parameterize(unlimited, [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 0.0]])
    # with explicit acceleration limits and no velocity limit: triangles
    timed = time_parameterize(
        unlimited, [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 0.0]], acceleration_limits=[1.0, 1.0, 1.0]
    )
    assert timed.duration == pytest.approx(2.0)
    timed = time_parameterize(robot, P)
    with pytest.raises(InvalidArgument):
        check_trajectory(robot, timed, resolution=0.0)
    with pytest.raises(InvalidArgument):
        check_trajectory(robot, "timed")  # type: ignore[arg-type]
