"""Segment checks (§6.2, local paths of §6.4): samples on the manifold geodesic, at most `resolution` apart.

A spy on ``pin.computeCollisions`` records every configuration checked, so the tests see the sampling itself:
where the samples are (on pin.interpolate's geodesic: the short way round for continuous joints, a screw
motion for a free-flyer), how far apart (the guaranteed step in the norm of pin.difference) and in what order.
"""

from __future__ import annotations

import itertools
import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.collision import checking, obstacles, pairs, segment
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput


def fresh(robot: robokit.Robot) -> robokit.Robot:
    out = robokit.Robot(
        robot.model, robot.collision_model.copy(), robot.visual_model.copy(), name=robot.name, q0=robot.q0
    )
    assert not obstacles.obstacle_names(robot)  # a copy's obstacles would count as robot geometries
    return out


def translation(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], dtype=float))


@pytest.fixture
def spy(monkeypatch: pytest.MonkeyPatch) -> list[np.ndarray]:
    """Every configuration given to pin.computeCollisions during the test, in call order."""
    seen: list[np.ndarray] = []
    original = pin.computeCollisions

    def recording(*args):  # (model, data, cmodel, cdata, q, stop) or (cmodel, cdata, stop)
        if len(args) == 6:
            seen.append(np.array(args[4], dtype=float))
        return original(*args)

    monkeypatch.setattr(pin, "computeCollisions", recording)
    return seen


def angle_pendulum(theta1: float, theta2: float) -> np.ndarray:
    """Configuration of the double pendulum (continuous joints: cos, sin of each angle)."""
    return np.array([math.cos(theta1), math.sin(theta1), math.cos(theta2), math.sin(theta2)])


def assert_grid(robot: robokit.Robot, q1, q2, result, seen, resolution: float) -> None:
    """The checked configurations are exactly γ(k/n), k = 0..n, n = ⌈L/resolution⌉, steps ≤ resolution."""
    model = robot.model
    n = result.intervals
    length = np.linalg.norm(pin.difference(model, q1, q2))
    assert np.isclose(result.length, length) and n == max(math.ceil(length / resolution - 1e-12), 0)
    assert result.step <= resolution and result.checks == len(seen) == n + 1
    grid = [pin.interpolate(model, q1, q2, k / n) for k in range(n + 1)] if n else [q1]
    order = segment.check_order(n)
    for k, q in zip(order, seen, strict=True):
        assert np.allclose(q, grid[k], atol=1e-12)  # the k-th sample of the check order
    for a, b in itertools.pairwise(grid):
        step = np.linalg.norm(pin.difference(model, a, b))
        assert step <= resolution * (1 + 1e-9) and np.isclose(step, length / n, rtol=1e-7, atol=1e-12)


def test_check_order_is_a_bisection() -> None:
    assert segment.check_order(0) == (0,)
    assert segment.check_order(1) == (0, 1)
    assert segment.check_order(8) == (0, 8, 4, 2, 6, 1, 3, 5, 7)  # van der Corput on 8 intervals
    for n in range(60):
        order = segment.check_order(n)
        assert sorted(order) == list(range(n + 1)) and order[:2] == ((0, n) if n else (0,))
        if n >= 2:
            assert order[2] == n // 2
        # after 2 + (2^j − 1) checks, no unchecked gap is longer than ⌈n / 2^j⌉ intervals
        for j in range(1, 7):
            m = min(len(order), 2 + 2**j - 1)
            done = sorted(order[:m])
            assert max(np.diff(done), default=0) <= math.ceil(n / 2**j) or m == len(order)


def test_max_step_on_the_panda(panda: robokit.Robot, spy, rng: np.random.Generator) -> None:
    robot = fresh(panda)
    pairs.set_collision_pairs(robot, [])  # nothing collides: every sample is checked
    for resolution in (0.05, 0.3, 10.0):
        q1, q2 = robot.random_configuration(rng), robot.random_configuration(rng)
        spy.clear()
        result = segment.check_segment(robot, q1, q2, resolution)
        assert not result.in_collision and result.t is None and result.pair is None
        assert_grid(robot, q1, q2, result, spy, resolution)
    spy.clear()
    result = segment.check_segment(robot, robot.q0, robot.q0, 0.1)  # a segment of length 0: one check
    assert result.intervals == 0 and result.checks == len(spy) == 1


def test_continuous_joints_go_the_short_way(spy) -> None:
    """170° → −170° passes through 180° (pendulum pointing up), where an obstacle is; not through 0°."""
    robot = fresh(cached_robot("planar_double_pendulum"))
    q1, q2 = angle_pendulum(np.radians(170), 0.0), angle_pendulum(np.radians(-170), 0.0)
    resolution = 0.05
    free = segment.check_segment(robot, q1, q2, resolution)  # no pairs yet: all samples
    assert_grid(robot, q1, q2, free, spy, resolution)
    assert np.isclose(free.length, np.radians(20))
    angles = np.degrees(np.arctan2([q[1] for q in spy], [q[0] for q in spy])) % 360
    assert np.all((angles >= 170 - 1e-9) & (angles <= 190 + 1e-9))
    obstacles.add_obstacle(robot, "above", coal.Sphere(0.05), translation(0, 0, 0.5))
    assert not checking.in_collision(robot, q1) and not checking.in_collision(robot, q2)
    assert checking.in_collision(robot, angle_pendulum(np.pi, 0.0))
    spy.clear()
    hit = segment.check_segment(robot, q1, q2, resolution)
    assert hit.in_collision and 0 < hit.t < 1 and hit.pair is not None
    assert hit.pair.geometries[1] == "above" and hit.pair.links[1] == "universe"
    assert checking.in_collision(robot, hit.q)
    assert np.allclose(hit.q, pin.interpolate(robot.model, q1, q2, hit.t))
    assert segment.segment_in_collision(robot, q1, q2, resolution)
    down1, down2 = angle_pendulum(np.radians(10), 0.0), angle_pendulum(np.radians(-10), 0.0)
    assert not segment.segment_in_collision(robot, down1, down2, resolution)


def test_free_flyer_moves_along_a_screw(spy) -> None:
    """free_cube: samples are M1 · exp(t · log(M1⁻¹ M2)) (SE(3) geodesic), unit quaternions, equal steps."""
    robot = fresh(cached_robot("free_cube"))
    M1 = pin.SE3(pin.utils.rotate("x", 0.3), np.array([0.0, 0.0, 0.0]))
    M2 = pin.SE3(pin.utils.rotate("z", np.pi / 2), np.array([1.0, 0.0, 0.0]))
    q1, q2 = pin.SE3ToXYZQUAT(M1), pin.SE3ToXYZQUAT(M2)
    resolution = 0.1
    result = segment.check_segment(robot, q1, q2, resolution)
    assert_grid(robot, q1, q2, result, spy, resolution)
    twist = pin.log6(M1.actInv(M2))
    assert np.isclose(result.length, np.linalg.norm(twist.vector))
    order = segment.check_order(result.intervals)
    for k, q in zip(order, spy, strict=True):
        assert np.isclose(np.linalg.norm(q[3:]), 1.0)
        expected = M1 * pin.exp6(twist * (k / result.intervals))
        assert np.allclose(pin.XYZQUATToSE3(q).homogeneous, expected.homogeneous, atol=1e-9)
    obstacles.add_obstacle(robot, "wall", coal.Box(0.1, 1.0, 1.0), translation(0.5, 0, 0))
    spy.clear()
    hit = segment.check_segment(robot, q1, q2, resolution)
    assert (
        hit.in_collision and hit.checks == 3 and np.isclose(hit.t, (result.intervals // 2) / result.intervals)
    )
    assert hit.pair.geometries == ("cube_0", "wall") and hit.pair.links == ("cube", "universe")


@pytest.fixture
def arm_and_box(panda: robokit.Robot) -> tuple[robokit.Robot, np.ndarray, np.ndarray]:
    """Panda sweeping joint 1 from −1 to +1 rad through q0, with a box where the hand is at q0."""
    robot = fresh(panda)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q0)
    hand = data.oMf[robot.frame_id("panda_hand")].translation
    obstacles.add_obstacle(robot, "box", coal.Box(0.15, 0.15, 0.15), pin.SE3(np.eye(3), hand))
    q1, q2 = robot.q0.copy(), robot.q0.copy()
    q1[0], q2[0] = -1.0, 1.0
    return robot, q1, q2


def test_segment_through_an_obstacle(arm_and_box, spy) -> None:
    robot, q1, q2 = arm_and_box
    assert not checking.in_collision(robot, q1) and not checking.in_collision(robot, q2)
    resolution = 0.01
    hit = segment.check_segment(robot, q1, q2, resolution)
    assert hit.in_collision and hit.intervals == 200 and hit.checks == 3  # 0, n, then the midpoint hits
    assert hit.t == 0.5 and "box" in hit.pair.geometries and checking.in_collision(robot, hit.q)
    assert hit.pair.in_collision and hit.pair.distance <= 0
    assert segment.segment_in_collision(robot, q1, q2, resolution)
    early = segment.check_segment(robot, q1, q2, resolution, earliest=True)
    assert early.in_collision and early.t <= hit.t
    before = pin.interpolate(robot.model, q1, q2, early.t - 1 / early.intervals)
    assert checking.in_collision(robot, early.q) and not checking.in_collision(robot, before)
    assert np.allclose(early.q, pin.interpolate(robot.model, q1, q2, early.t))
    # the same answer from a dense scan of the grid
    first = next(
        k for k in range(201) if checking.in_collision(robot, pin.interpolate(robot.model, q1, q2, k / 200))
    )
    assert early.t == first / 200
    # a margin larger than the self-distance at q1 makes the very first sample collide
    spy.clear()
    wide = segment.check_segment(robot, q1, q2, resolution, margin=0.3)
    assert wide.t == 0.0 and wide.checks == 1 and len(spy) == 1
    assert not checking.in_collision(robot, q1)  # the margin does not stick


def test_segment_input_errors(arm_and_box) -> None:
    robot, q1, q2 = arm_and_box
    for bad in (0.0, -0.1, "0.1", True, None):
        with pytest.raises(InvalidArgument):
            segment.check_segment(robot, q1, q2, bad)
    for bad in (np.nan, np.inf):
        with pytest.raises(NonFiniteInput):
            segment.segment_in_collision(robot, q1, q2, bad)
    with pytest.raises(InvalidArgument, match="increase the resolution"):
        segment.check_segment(robot, q1, q2, 1e-9)
    with pytest.raises(DimensionError):
        segment.check_segment(robot, q1[:-1], q2, 0.1)
    with pytest.raises(NonFiniteInput):
        segment.segment_in_collision(robot, q1, np.full(robot.nq, np.nan), 0.1)
    with pytest.raises(InvalidArgument):
        segment.check_segment(robot, q1, q2, 0.1, margin=-0.01)
    with pytest.raises(InvalidArgument):
        segment.check_order(-1)
    for bad in ("no", "", 0, 1, None, np.array([True])):  # not coerced with bool(): "no" is not True
        with pytest.raises(InvalidArgument, match="earliest"):
            segment.check_segment(robot, q1, q2, 0.1, earliest=bad)
    for flag in (False, True):  # numpy booleans are booleans
        expected = segment.check_segment(robot, q1, q2, 0.01, earliest=flag)
        got = segment.check_segment(robot, q1, q2, 0.01, earliest=np.bool_(flag))
        assert got.in_collision and got.t == expected.t and got.checks == expected.checks
