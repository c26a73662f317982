"""Tour, Chapter 8 (robokit.tour.chapter8_control): its lines carry the numbers of this run and what they show
(box-DDP meets its bounds, FDDP's iterates are iLQR's, the collision cost keeps the Panda off the sphere, the
thrusts stay ≥ 0, the warm start saves MPC iterations); its images are PNGs; its scenes animate the solutions
with their paths; its helpers measure what they say."""

from __future__ import annotations

import io
import re

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image as PILImage
from test_tour import _line_vertices, _scene_commands

from robokit import control
from robokit.control import problems
from robokit.tour import Chapter
from robokit.tour import chapter8_control as ch8
from robokit.viewer import Viewer

_N = r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"

#: CollisionCost sets coal's deprecated DistanceRequest.enable_nearest_points: a DeprecationWarning, an error
#: under the suite's filterwarnings (it surfaces as a SystemError in the Panda's problem) — not this chapter's.
pytestmark = pytest.mark.filterwarnings("ignore:enable_nearest_points:DeprecationWarning")


@pytest.fixture(scope="module")
def chapter() -> Chapter:
    return ch8.build(quick=True)


@pytest.fixture(scope="module")
def text(chapter: Chapter) -> str:
    return "\n".join(chapter.lines)


def _part(text: str, tag: str) -> str:
    """The lines of part ``tag`` ("(a)" … "(f)") up to the next part."""
    start = text.index(f"\n{tag} ")
    nxt = re.search(r"\n\([a-f]\) ", text[start + 1 :])
    return text[start : start + 1 + nxt.start()] if nxt else text[start:]


def _floats(pattern: str, text: str) -> list[float]:
    match = re.search(pattern, text)
    assert match, pattern
    return [float(x) for x in match.groups()]


def test_heading_parts_and_no_nan(chapter: Chapter, text: str) -> None:
    assert chapter.heading == "Chapter 8 — Optimal control"
    assert "nan" not in text.lower().split()
    for tag in "abcdef":
        assert f"\n({tag}) " in text
    assert "§6.3.3, §8" in text


def test_chapter8_is_registered_in_the_tour() -> None:
    import inspect

    from robokit import tour

    assert "chapter8_control.build(quick)" in inspect.getsource(tour.chapters)


def test_pendulum_box_ddp_meets_the_bound_and_clipping_fails(text: str) -> None:
    part = _part(text, "(a)")
    (u_box,) = _floats(
        r"box-DDP, \|u\| ≤ 1 N m: converged in \d+ iterations, cost \S+, max \|u\| = " + _N, part
    )
    assert 0.9 < u_box <= ch8.TORQUE_LIMIT + 1e-9  # the bound is reached and met
    (angle,) = _floats(r"final angle " + _N + " rad from upright", part)
    assert angle < 1e-3
    u_free, clipped = _floats(
        r"FDDP without the bound: converged in \d+ iterations, cost \S+, max \|u\| = "
        + _N
        + r" N m; its torques clipped to ±1 N m and rolled out end "
        + _N,
        part,
    )
    assert u_free > ch8.TORQUE_LIMIT and clipped > 0.1  # the unbounded optimum needs more; clipped, it fails


def test_double_pendulum_solvers_and_the_acrobot(text: str) -> None:
    part = _part(text, "(b)")
    costs = {}
    for solver in ("fddp", "ilqr"):
        (costs[solver],) = _floats(
            rf"\n    {solver}: converged in \d+ iterations \(\S+ ms each\), cost {_N}", part
        )
    assert costs["fddp"] == pytest.approx(costs["ilqr"], rel=1e-9)
    (same,) = _floats(r"largest relative cost difference over \d+ iterates: " + _N, part)
    assert same < 1e-6  # the same iterates from the same feasible guess
    (ddp_iterations,) = _floats(r"\n    ddp: .*? in (\d+) iterations", part)
    assert 1 <= ddp_iterations <= ch8.DDP_ITERATIONS_QUICK
    ddp_ms, ilqr_ms = _floats(r"a dearer iteration \(" + _N + r" ms against iLQR's " + _N + " ms\\)", part)
    assert ddp_ms > ilqr_ms
    (acro,) = _floats(r"acrobot .*?: FDDP converged in \d+ iterations, cost \S+, final state " + _N, part)
    assert acro < 1e-2


def test_panda_keeps_off_the_sphere_within_its_torque_limits(text: str) -> None:
    part = _part(text, "(c)")
    hand, ratio, clear, start = _floats(
        r"hand "
        + _N
        + r" mm from p\*, max \|τ_j\|/τ_max,j = "
        + _N
        + ", min clearance to the sphere "
        + _N
        + r" cm \(at the start "
        + _N,
        part,
    )
    assert hand < 30.0 and ratio <= 1.0 + 1e-9 and clear > 0.0 and start > 0.0
    (baseline,) = _floats(r"without the collision cost: .*?, min clearance " + _N + " cm", part)
    assert baseline < 0.0 < clear  # the reach that ignores the sphere goes through it
    assert "(it passes through the sphere)" in part


def test_ur5_follows_the_circle(text: str) -> None:
    part = _part(text, "(d)")
    assert "circle of radius 10 cm" in part
    median, largest = _floats(r"median " + _N + " mm, max " + _N + " mm", part)
    assert 0.0 < median < 10.0 and median <= largest < 50.0


def test_quadrotor_thrusts_stay_nonnegative_with_box_ddp(text: str) -> None:
    part = _part(text, "(e)")
    assert "nq = 7, nv = 6; four thrusters: nu = 4" in part
    lo, hi, err = _floats(
        r"box-DDP, thrusts in \[0, 10\] N: converged .*?thrusts within \["
        + _N
        + ", "
        + _N
        + r"\] N, final position error "
        + _N,
        part,
    )
    assert lo >= -1e-9 and hi <= 10.0 + 1e-9 and err < 10.0
    (free_lo,) = _floats(r"FDDP unbounded: .*?thrusts within \[" + _N, part)
    assert free_lo < 0.0 and "a propeller that pulls" in part


def test_mpc_warm_start_saves_iterations(text: str) -> None:
    part = _part(text, "(f)")
    warm, cold = (
        _floats(
            label + r": (\d+) solves, " + _N + r" iterations per solve .*?, " + _N + " cm at the end", part
        )
        for label in (r"\n    warm start", r"\n    no warm start")
    )
    assert warm[0] == cold[0] > 5
    assert warm[1] < cold[1]  # fewer iterations per solve when warm-started
    assert warm[2] < 5.0  # the hand has caught up with the moving target (21 cm away at t = 0)


def test_images_are_pngs_and_the_scenes_are_named(chapter: Chapter) -> None:
    names = {image.name for image in chapter.images}
    assert names == {
        "ch8_cost_per_iteration",
        "ch8_pendulum",
        "ch8_panda_obstacle",
        "ch8_ur5_circle",
        "ch8_quadrotor",
        "ch8_mpc",
    }
    for image in chapter.images:
        assert image.title
        with PILImage.open(io.BytesIO(image.png)) as png:
            assert png.format == "PNG" and png.size[0] >= 600 and png.size[1] >= 400  # as test_tour's
    assert [s.name for s in chapter.scenes] == [
        "ch8_pendulum_swing_up",
        "ch8_double_pendulum",
        "ch8_panda_obstacle",
        "ch8_ur5_circle",
        "ch8_quadrotor",
        "ch8_panda_mpc",
    ]


def _commands(chapter: Chapter, name: str) -> list[dict]:
    (scene,) = [s for s in chapter.scenes if s.name == name]
    with Viewer(scene.robot) as viewer:  # the server ends with the block (by its pid)
        scene.build(viewer)
        return _scene_commands(viewer.static_html())


def _animated(commands: list[dict]) -> bool:
    return any(c["type"] == "set_animation" for c in commands)


def test_panda_scene_draws_both_hand_paths_and_the_sphere(chapter: Chapter) -> None:
    commands = _commands(chapter, "ch8_panda_obstacle")
    kind, hand = _line_vertices(commands, "/meshcat/robokit/paths/hand")
    _, free = _line_vertices(commands, "/meshcat/robokit/paths/hand_without_collision_cost")
    T = ch8.PANDA_QUICK[0]
    assert kind == "Line" and len(hand) == len(free) == T + 1
    np.testing.assert_allclose(hand[0], free[0], atol=1e-6)  # the same start
    assert any("obstacle" in c.get("path", "") for c in commands if c["type"] == "set_object")
    assert _animated(commands)


def test_ur5_and_mpc_scenes_draw_their_paths(chapter: Chapter) -> None:
    commands = _commands(chapter, "ch8_ur5_circle")
    kind, circle = _line_vertices(commands, "/meshcat/robokit/paths/circle")
    assert kind == "LineLoop" and len(circle) == ch8.UR5_QUICK[0] + 1
    centre = circle[:-1].mean(axis=0)
    np.testing.assert_allclose(np.linalg.norm(circle - centre, axis=1), 0.1, atol=2e-3)
    assert _animated(commands)
    commands = _commands(chapter, "ch8_panda_mpc")
    _, target = _line_vertices(commands, "/meshcat/robokit/paths/target")
    np.testing.assert_allclose(target[:, 0], 0.5, atol=1e-6)  # the target moves in the plane x = 0.5 m
    assert _animated(commands)


# -- the helpers ---------------------------------------------------------------------------------------------


def test_full_problem_reads_the_builders_defaults() -> None:
    assert ch8.full_problem(problems.pendulum_swing_up) == (100, 0.02)
    assert ch8.full_size(problems.double_pendulum_swing_up) == "T = 100, Δt = 10 ms"


def test_interpolated_guess_is_infeasible_between_its_ends() -> None:
    P = problems.double_pendulum_swing_up(horizon=10, dt=0.02)
    goal = np.zeros(4)
    xs, us = ch8.interpolated_guess(P, goal)
    assert xs.shape == (11, 4) and us.shape == (10, 1) and not us.any()
    np.testing.assert_allclose(xs[0], P.x0)
    np.testing.assert_allclose(xs[-1], goal, atol=1e-12)
    np.testing.assert_allclose(xs[5], 0.5 * P.x0, atol=1e-12)
    assert np.max(np.abs(P.rollout(us) - xs)) > 0.1  # the dynamics do not follow it


def test_upright_error_wraps_angles() -> None:
    xs = np.array([[0.0, 0.0], [2 * np.pi + 0.01, -0.02]])
    assert ch8.upright_error(xs, 2) == pytest.approx(0.02)
    assert ch8.upright_error(np.array([[np.pi]]), 1) == pytest.approx(np.pi)


def test_clearance_and_frame_positions_measure_the_panda_scene() -> None:
    from robokit.collision import distances

    P = problems.panda_reach(horizon=2, obstacle=True)
    robot = ch8.robot_of(P)
    qs = np.array([robot.q0, robot.q0 + 0.1])
    d = ch8.clearance(robot, qs)
    expected = [min(p.distance for p in distances(robot, q) if "obstacle" in p.geometries) for q in qs]
    np.testing.assert_allclose(d, expected)
    hand = ch8.frame_positions(robot, qs, ch8.HAND)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, qs[1])
    np.testing.assert_allclose(hand[1], data.oMf[robot.frame_id(ch8.HAND)].translation)
    assert ch8.goal_placement(P).isApprox(P.terminal.costs[0].placement)
    np.testing.assert_allclose(ch8.upper_bounds(P), robot.model.effortLimit)


def test_circle_points_are_the_knots_translation_targets() -> None:
    P = problems.ur5_path(horizon=8)
    points = ch8.circle_points(P)
    assert points.shape == (9, 3)
    np.testing.assert_allclose(points[0], points[-1], atol=1e-12)  # once around
    np.testing.assert_allclose(np.linalg.norm(points - points[:-1].mean(axis=0), axis=1), 0.1, atol=1e-12)


def test_mpc_builder_follows_the_target_over_the_horizon() -> None:
    robot = ch8.robot_of(problems.panda_reach(horizon=2, torque_limits=False))
    x0 = np.concatenate([robot.q0, np.zeros(robot.nv)])
    P = ch8.mpc_builder(robot, x0)(x0, 0.3, horizon=4, dt=0.02)
    assert isinstance(P, control.ShootingProblem) and P.horizon == 4
    np.testing.assert_allclose(P.x0, x0)
    for k, knot in enumerate(P.running):
        place = next(c for c in knot.costs if isinstance(c, control.FramePlacementCost))
        assert place.placement.isApprox(ch8.mpc_target(0.3 + 0.02 * k))
    assert ch8.goal_placement(P).isApprox(ch8.mpc_target(0.3 + 0.08))
    assert ch8.mpc_target(0.0).translation == pytest.approx([0.5, 0.0, 0.5])
