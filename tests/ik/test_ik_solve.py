"""robokit.ik.solver.solve (§4.1): reachable targets solved within the tolerances and the joint limits,
unreachable ones answered with the closest (locally optimal) configuration, weights, restarts, budgets,
the box-constrained step with ProxSuite, and the typed errors of bad inputs. (The box QP itself:
tests/test_optimization.py; both backends on outcomes: test_ik_compiled.py.)"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    InvalidInput,
    NonFiniteInput,
    NotARotation,
)
from robokit.ik import levenberg_marquardt, search, solver
from robokit.ik.configuration import Configuration
from robokit.ik.limits import joint_limits
from robokit.ik.solver import CONVERGED, ITERATION_BUDGET, NO_PROGRESS, REASONS, TIME_BUDGET, IKOptions, solve

PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
#: The backends available here (the compiled core needs a build with a compiler).
BACKENDS = ("compiled", "python") if "built against" in solver.COMPILED_CORE else ("python",)


@functools.cache
def arm(name: str) -> tuple[robokit.Robot, str]:
    """The benchmark robots of issue 5 and their end-effector frame."""
    if name == "panda":
        return robokit.load("panda", locked_joints=PANDA_FINGERS), "panda_hand"
    if name == "ur5":
        return robokit.load("ur5"), "tool0"
    if name == "talos_arm":
        full = robokit.load("talos", free_flyer=False)
        keep = {f"arm_left_{i}_joint" for i in range(1, 8)}
        locked = [n for n in full.model.names[1:] if n not in keep]
        return robokit.load("talos", free_flyer=False, locked_joints=locked), "gripper_left_base_link"
    if name == "planar_3r":
        return robokit.load("planar_3r"), "ee"
    raise KeyError(name)


def placement(robot: robokit.Robot, q: np.ndarray, frame: str) -> pin.SE3:
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.frame_id(frame)].copy()


def within_limits(robot: robokit.Robot, q: np.ndarray) -> bool:
    m = robot.model
    return bool(np.all(q >= m.lowerPositionLimit) and np.all(q <= m.upperPositionLimit))


def reachable_targets(
    robot: robokit.Robot, frame: str, n: int, seed: int
) -> list[tuple[pin.SE3, np.ndarray]]:
    """n targets made by FK of seeded uniform configurations, each with a seeded random start."""
    rng = np.random.default_rng(seed)
    return [
        (placement(robot, robot.random_configuration(rng), frame), robot.random_configuration(rng))
        for _ in range(n)
    ]


# -- reachable targets -------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["panda", "ur5", "talos_arm"])
def test_reachable_poses_are_solved_within_tolerances_and_limits(name: str) -> None:
    robot, frame = arm(name)
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 25, seed=10)):
        res = solve(robot, target, frame, q0=q0, rng=k)
        assert res.success and res.reason == CONVERGED and res.kind == "pose"
        assert within_limits(robot, res.q)
        # the reported errors are those of the returned q, recomputed here from the FK
        M = placement(robot, res.q, frame)
        pe = np.linalg.norm(M.translation - target.translation)
        re = np.linalg.norm(pin.log3(target.rotation.T @ M.rotation))
        assert pe <= 1e-4 and re <= 1e-3
        assert res.position_error == pytest.approx(pe, abs=1e-12)
        assert res.rotation_error == pytest.approx(re, abs=1e-9)
        assert res.iterations >= 0 and res.restarts >= 0 and res.time_s > 0.0


def test_planar_3r_position_only() -> None:
    robot, frame = arm("planar_3r")
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 30, seed=3)):
        res = solve(robot, target.translation, frame, q0=q0, rng=k)
        assert res.success and res.kind == "position" and np.isnan(res.rotation_error)
        p = placement(robot, res.q, frame).translation
        assert np.linalg.norm(p - target.translation) <= 1e-4
        assert res.position_error == pytest.approx(np.linalg.norm(p - target.translation), abs=1e-12)
        assert within_limits(robot, res.q)


def test_tighter_tolerances_are_met() -> None:
    robot, frame = arm("panda")
    options = IKOptions(position_tolerance=1e-9, rotation_tolerance=1e-9)
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=4)):
        res = solve(robot, target, frame, q0=q0, rng=k, options=options)
        assert res.success and res.position_error <= 1e-9 and res.rotation_error <= 1e-9


def test_start_at_a_solution_takes_no_iteration_and_frame_index_works() -> None:
    robot, frame = arm("ur5")
    q = robot.random_configuration(7)
    res = solve(robot, placement(robot, q, frame), robot.frame_id(frame), q0=q)
    assert res.success and res.iterations == 0 and res.restarts == 0
    np.testing.assert_array_equal(res.q, q)


def test_start_with_a_revolute_joint_a_turn_away_is_wrapped_not_clipped() -> None:
    """q₁ = 3.5 rad is outside the Panda's ±2.8973 but 3.5 − 2π is inside: the start is wrapped, so a
    target made at that very configuration is solved without an iteration."""
    robot, frame = arm("panda")
    q0 = robot.random_configuration(3)
    q0[0] = 3.5
    res = solve(robot, placement(robot, q0, frame), frame, q0=q0)
    assert res.success and res.iterations == 0
    assert res.q[0] == pytest.approx(3.5 - 2.0 * np.pi) and within_limits(robot, res.q)


def test_start_outside_the_limits_is_brought_inside() -> None:
    """The Panda's neutral configuration has q₄ = 0 above its upper limit −0.0698: the start is clipped."""
    robot, frame = arm("panda")
    q0 = robot.neutral()
    assert not within_limits(robot, q0)
    target = placement(robot, robot.random_configuration(2), frame)
    res = solve(robot, target, frame, q0=q0, rng=0)
    assert res.success and within_limits(robot, res.q)


# -- joint limits in every iterate ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["panda", "talos_arm", "ur5"])
def test_every_evaluated_configuration_is_within_the_limits(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every configuration the solver evaluates (trial steps included) satisfies the limits; for the UR5
    (ranges of 4π) the wrapped joints stay in their range too. Recorded in the Python loop (every q it
    evaluates is a Configuration); the compiled core runs the same algorithm (its answers are checked in
    test_ik_compiled)."""
    robot, frame = arm(name)
    seen: list[np.ndarray] = []

    class Recording(Configuration):
        def __init__(self, robot: robokit.Robot, q: Any, *, check: bool = True) -> None:
            seen.append(np.array(q))
            super().__init__(robot, q, check=check)

    monkeypatch.setattr(levenberg_marquardt, "Configuration", Recording)
    python = IKOptions(backend="python")
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=20)):
        solve(robot, target, frame, q0=q0, rng=k, options=python)
    far = pin.SE3(np.eye(3), np.array([3.0, 0.0, 0.5]))
    solve(robot, far, frame, rng=0, options=IKOptions(max_iterations=200, backend="python"))
    assert len(seen) > 100
    assert all(within_limits(robot, q) for q in seen)


def test_ur5_wrapped_joints_stay_in_range_from_a_start_at_the_limits() -> None:
    robot, frame = arm("ur5")
    hi = robot.model.upperPositionLimit
    for k, (target, _) in enumerate(reachable_targets(robot, frame, 10, seed=21)):
        res = solve(robot, target, frame, q0=hi.copy(), rng=k)
        assert res.success and within_limits(robot, res.q)


# -- weights: orientation only, position only, free axes --------------------------------------------------


def test_orientation_only() -> None:
    robot, frame = arm("panda")
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=30)):
        res = solve(robot, target.rotation, frame, q0=q0, rng=k)
        assert res.success and res.kind == "orientation" and np.isnan(res.position_error)
        R = placement(robot, res.q, frame).rotation
        assert np.linalg.norm(pin.log3(target.rotation.T @ R)) <= 1e-3


def test_orientation_with_a_free_axis_aligns_the_other_axis() -> None:
    """Weights (1, 1, 0) leave the rotation about the target's z axis free: R = R* Rz(θ), so the frame's z
    axis matches the target's while θ is whatever the start leads to."""
    robot, frame = arm("panda")
    options = IKOptions(weights=(1.0, 1.0, 0.0))
    angles = []
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=31)):
        res = solve(robot, target.rotation, frame, q0=q0, rng=k, options=options)
        assert res.success
        R = placement(robot, res.q, frame).rotation
        assert np.linalg.norm(R[:, 2] - target.rotation[:, 2]) <= 2e-3
        w = pin.log3(target.rotation.T @ R)
        assert np.linalg.norm(w[:2]) <= 1e-3 and res.rotation_error == pytest.approx(np.linalg.norm(w[:2]))
        angles.append(abs(w[2]))
    assert max(angles) > 1e-2  # the free axis was indeed left free


def test_position_with_a_free_axis_reaches_an_unreachable_height() -> None:
    """A point 5 m above the Panda cannot be reached, but with weight 0 on z only (x, y) must match."""
    robot, frame = arm("panda")
    options = IKOptions(weights=(1.0, 1.0, 0.0))
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=32)):
        p_star = target.translation + np.array([0.0, 0.0, 5.0])
        res = solve(robot, p_star, frame, q0=q0, rng=k, options=options)
        assert res.success
        p = placement(robot, res.q, frame).translation
        assert np.linalg.norm(p[:2] - p_star[:2]) <= 1e-4 and p_star[2] - p[2] > 3.0
        assert res.position_error == pytest.approx(np.linalg.norm(p[:2] - p_star[:2]), abs=1e-12)
        assert (
            solve(robot, p_star, frame, q0=q0, rng=k, options=IKOptions(max_iterations=300)).success is False
        )


def test_pose_with_free_tool_rotation() -> None:
    """A pose with weight 0 on the angular z axis: the position and the tool axis (z) are matched."""
    robot, frame = arm("ur5")
    options = IKOptions(weights=(1.0, 1.0, 1.0, 1.0, 1.0, 0.0))
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=33)):
        res = solve(robot, target, frame, q0=q0, rng=k, options=options)
        assert res.success and res.kind == "pose"
        M = placement(robot, res.q, frame)
        assert np.linalg.norm(M.translation - target.translation) <= 1e-4
        assert np.linalg.norm(M.rotation[:, 2] - target.rotation[:, 2]) <= 2e-3


def test_pose_with_unit_and_non_unit_positive_weights_reaches_the_same_tolerances() -> None:
    robot, frame = arm("talos_arm")
    options = IKOptions(weights=(2.0, 2.0, 2.0, 0.5, 0.5, 0.5))
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=34)):
        res = solve(robot, target, frame, q0=q0, rng=k, options=options)
        assert res.success and res.position_error <= 1e-4 and res.rotation_error <= 1e-3


# -- unreachable targets -----------------------------------------------------------------------------------


def _projected_gradient(robot: robokit.Robot, q: np.ndarray, frame: str, p_star: np.ndarray) -> np.ndarray:
    """Jᵀe of ½‖p(q) − p*‖², with the components that push a coordinate sitting at a limit outwards removed."""
    m, d = robot.model, robot.data
    fid = robot.frame_id(frame)
    pin.forwardKinematics(m, d, q)
    e = pin.updateFramePlacement(m, d, fid).translation - p_star
    g = pin.computeFrameJacobian(m, d, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3].T @ e
    at_lower = q <= m.lowerPositionLimit + 1e-12
    at_upper = q >= m.upperPositionLimit - 1e-12
    return np.where((at_lower & (g > 0.0)) | (at_upper & (g < 0.0)), 0.0, g)


@functools.cache
def _panda_hand_samples(n: int = 10000) -> np.ndarray:
    """Positions of the Panda's hand at n seeded uniform configurations, (n, 3)."""
    robot, frame = arm("panda")
    m, d = robot.model, robot.data
    fid = robot.frame_id(frame)
    rng = np.random.default_rng(0)
    points = np.empty((n, 3))
    for k in range(n):
        pin.forwardKinematics(m, d, robot.random_configuration(rng))
        points[k] = pin.updateFramePlacement(m, d, fid).translation
    return points


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("direction", [(1.0, 0.3, 0.2), (-0.2, 1.0, -0.5)])
def test_unreachable_point_returns_the_closest_configuration(
    direction: tuple[float, float, float], backend: str
) -> None:
    """A point 2 m beyond the Panda's reach: success=False, never an exception; the error is the distance to
    the workspace (between a rigorous bound and the best of 10 000 random configurations), and the returned
    q is a constrained local minimum (projected gradient ≈ 0)."""
    robot, frame = arm("panda")
    m, d = robot.model, robot.data
    fid = robot.frame_id(frame)
    pin.forwardKinematics(m, d, robot.q0)
    shoulder = d.oMi[2].translation.copy()  # joints 1 and 2 meet here
    points_arr = _panda_hand_samples()
    reach = np.linalg.norm(points_arr - shoulder, axis=1).max()
    u = np.array(direction) / np.linalg.norm(direction)
    p_star = shoulder + (reach + 2.0) * u
    # rigorous: the hand is at most the sum of the link offsets after joint 2 away from the shoulder
    pin.framesForwardKinematics(m, d, robot.q0)
    links = sum(np.linalg.norm(m.jointPlacements[j].translation) for j in range(3, m.njoints))
    links += np.linalg.norm((d.oMi[m.njoints - 1].inverse() * d.oMf[fid]).translation)
    lower_bound = np.linalg.norm(p_star - shoulder) - links
    best_sample = np.linalg.norm(points_arr - p_star, axis=1).min()

    res = solve(robot, p_star, frame, rng=0, options=IKOptions(backend=backend))
    assert not res.success and res.reason in (ITERATION_BUDGET, NO_PROGRESS)
    assert within_limits(robot, res.q)
    assert lower_bound <= res.position_error <= best_sample + 1e-9
    assert res.position_error == pytest.approx(2.0, abs=0.01)
    assert res.restarts > 0 and res.iterations <= IKOptions().max_iterations
    g = _projected_gradient(robot, res.q, frame, p_star)
    assert np.linalg.norm(g) <= 1e-3 * res.position_error


def test_unreachable_pose_never_raises_and_keeps_limits() -> None:
    for name in ("panda", "ur5", "talos_arm"):
        robot, frame = arm(name)
        target = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 1.0), np.array([2.5, -1.0, 1.5]))
        res = solve(robot, target, frame, rng=1, options=IKOptions(max_iterations=300))
        assert not res.success and res.reason in REASONS and res.reason != CONVERGED
        assert within_limits(robot, res.q)
        M = placement(robot, res.q, frame)
        assert res.position_error == pytest.approx(
            np.linalg.norm(M.translation - target.translation), abs=1e-12
        )
        assert res.position_error > 1.0


# -- restarts, seeds and budgets ---------------------------------------------------------------------------


def _target_that_needs_restarts() -> tuple[pin.SE3, np.ndarray]:
    robot, frame = arm("panda")
    alone = IKOptions(max_restarts=0)
    for target, q0 in reachable_targets(robot, frame, 50, seed=40):
        if (
            solve(robot, target, frame, q0=q0, rng=0).restarts >= 2
            and not solve(robot, target, frame, q0=q0, options=alone).success
        ):
            return target, q0
    raise AssertionError("no target among 50 needed two restarts, and failed from its start alone")


def test_restarts_are_counted_and_seeded() -> None:
    robot, frame = arm("panda")
    target, q0 = _target_that_needs_restarts()
    a = solve(robot, target, frame, q0=q0, rng=5)
    b = solve(robot, target, frame, q0=q0, rng=5)
    assert a.success and b.success and a.restarts >= 1
    np.testing.assert_array_equal(a.q, b.q)
    assert (a.iterations, a.restarts) == (b.iterations, b.restarts)
    # a Generator gives one draw as the seed: the same generator state, the same answer
    c, d = (solve(robot, target, frame, q0=q0, rng=np.random.default_rng(5)) for _ in range(2))
    assert c.success and (c.iterations, c.restarts) == (d.iterations, d.restarts)
    np.testing.assert_array_equal(c.q, d.q)
    others = [solve(robot, target, frame, q0=q0, rng=seed) for seed in range(6, 12)]
    assert all(o.success for o in others)
    assert any(not np.array_equal(o.q, a.q) for o in others)  # the seed does drive the restarts
    # without restarts the first start's local minimum is all there is
    alone = solve(robot, target, frame, q0=q0, rng=5, options=IKOptions(max_restarts=0))
    assert alone.restarts == 0 and not alone.success and alone.reason == NO_PROGRESS
    assert within_limits(robot, alone.q)


@pytest.mark.parametrize("backend", BACKENDS)
def test_tiny_time_budget(backend: str) -> None:
    robot, frame = arm("panda")
    target, q0 = reachable_targets(robot, frame, 1, seed=41)[0]
    res = solve(robot, target, frame, q0=q0, rng=0, options=IKOptions(time_budget=1e-9, backend=backend))
    assert not res.success and res.reason == TIME_BUDGET
    assert within_limits(robot, res.q) and res.iterations <= 1


@pytest.mark.parametrize("backend", BACKENDS)
def test_iteration_budget(backend: str) -> None:
    robot, frame = arm("talos_arm")
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 5, seed=42)):
        res = solve(robot, target, frame, q0=q0, rng=k, options=IKOptions(max_iterations=2, backend=backend))
        assert res.iterations <= 2 and within_limits(robot, res.q)
        assert res.success or res.reason == ITERATION_BUDGET
    far = pin.SE3(np.eye(3), np.array([0.0, 4.0, 0.0]))
    res = solve(robot, far, frame, rng=0, options=IKOptions(max_iterations=57, backend=backend))
    assert res.reason == ITERATION_BUDGET and res.iterations == 57


def test_result_is_frozen() -> None:
    robot, frame = arm("ur5")
    res = solve(robot, placement(robot, robot.random_configuration(1), frame), frame, rng=0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.success = False  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        IKOptions().max_iterations = 3  # type: ignore[misc]


# -- other joint kinds -------------------------------------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(("name", "frame"), [("planar_double_pendulum", "tip"), ("free_cube", "cube")])
def test_continuous_joints_and_free_flyers(name: str, frame: str, backend: str) -> None:
    """Unit-complex (continuous) joints and a free-flyer: steps by pin.integrate, results normalised."""
    robot = robokit.load(name)
    rng = np.random.default_rng(50)
    options = IKOptions(backend=backend)
    for k in range(10):
        target = placement(robot, robot.random_configuration(rng), frame)
        res = solve(robot, target, frame, q0=robot.random_configuration(rng), rng=k, options=options)
        assert res.success and pin.isNormalized(robot.model, res.q, 1e-10)
        M = placement(robot, res.q, frame)
        assert np.linalg.norm(M.translation - target.translation) <= 1e-4


def test_a_robot_without_joints_answers_with_its_only_configuration() -> None:
    robot = robokit.Robot(pin.Model())
    assert solve(robot, pin.SE3.Identity(), "universe").success
    res = solve(robot, np.array([1.0, 0.0, 0.0]), "universe")
    assert not res.success and res.reason == NO_PROGRESS and res.position_error == pytest.approx(1.0)


# -- the box-constrained step ------------------------------------------------------------------------------


def test_proxqp_box_solver_gives_the_same_results() -> None:
    robot, frame = arm("panda")
    options = IKOptions(box_solver="proxqp")
    for k, (target, q0) in enumerate(reachable_targets(robot, frame, 10, seed=61)):
        a = solve(robot, target, frame, q0=q0, rng=k, options=options)
        b = solve(robot, target, frame, q0=q0, rng=k)
        assert a.success and b.success and within_limits(robot, a.q)


# -- bad inputs --------------------------------------------------------------------------------------------


def test_bad_frame_robot_and_options() -> None:
    robot, frame = arm("panda")
    target = placement(robot, robot.q0, frame)
    with pytest.raises(FrameNotFound) as err:
        solve(robot, target, "panda_hnad")
    assert "panda_hand" in err.value.closest
    with pytest.raises(FrameNotFound):
        solve(robot, target, robot.model.nframes)
    with pytest.raises(InvalidArgument):
        solve(robot.model, target, frame)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        solve(robot, target, frame, options={"max_iterations": 10})  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("target", "error"),
    [
        (np.zeros(2), DimensionError),
        (np.zeros(6), DimensionError),
        (np.zeros((4, 3)), DimensionError),
        (np.eye(4)[:3], DimensionError),
        ([[1.0, 0.0], [0.0, 1.0]], DimensionError),
        (np.array([0.1, np.nan, 0.2]), NonFiniteInput),
        (np.full((3, 3), np.inf), NonFiniteInput),
        (pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0])), NonFiniteInput),
        (np.diag([1.0, 1.0, -1.0]), NotARotation),
        (2.0 * np.eye(3), NotARotation),
        (np.diag([1.0, 1.0, 1.0, 2.0]), InvalidConfiguration),  # last row of a homogeneous matrix
        ("panda_hand", InvalidArgument),  # a frame name where the target goes: the order is target, frame
        (np.array([1, 2, 3j]), InvalidInput),  # not real numbers
    ],
)
def test_bad_targets(target: Any, error: type[Exception]) -> None:
    robot, frame = arm("panda")
    with pytest.raises(error):
        solve(robot, target, frame)


def test_bad_target_shape_message_lists_the_accepted_kinds() -> None:
    robot, frame = arm("panda")
    with pytest.raises(DimensionError, match=r"pin\.SE3.*\(3,\).*3×3.*received shape \(2, 2\)"):
        solve(robot, np.eye(2), frame)


def test_bad_start() -> None:
    robot, frame = arm("panda")
    target = placement(robot, robot.q0, frame)
    with pytest.raises(DimensionError):
        solve(robot, target, frame, q0=np.zeros(robot.nq + 2))
    q = robot.q0.copy()
    q[3] = np.nan
    with pytest.raises(NonFiniteInput):
        solve(robot, target, frame, q0=q)


def test_weights_must_match_the_target_kind() -> None:
    robot, frame = arm("panda")
    M = placement(robot, robot.q0, frame)
    with pytest.raises(InvalidArgument, match="6 weights"):
        solve(robot, M, frame, options=IKOptions(weights=(1.0, 1.0, 1.0)))
    with pytest.raises(InvalidArgument, match="3 weights"):
        solve(robot, M.translation, frame, options=IKOptions(weights=(1.0,) * 6))
    with pytest.raises(InvalidArgument, match="3 weights"):
        solve(robot, M.rotation, frame, options=IKOptions(weights=(1.0,) * 6))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"weights": (1.0, -1.0, 1.0)},
        {"weights": (0.0, 0.0, 0.0)},
        {"weights": (1.0, np.nan, 1.0)},
        {"weights": (1.0, 1.0)},
        {"weights": np.ones((2, 3))},
        {"weights": ("a", "b", "c")},
        {"position_tolerance": 0.0},
        {"position_tolerance": -1e-4},
        {"rotation_tolerance": np.nan},
        {"rotation_tolerance": "1e-3"},
        {"max_iterations": 0},
        {"max_iterations": 10.0},
        {"max_iterations": True},
        {"max_restarts": -1},
        {"max_iterations_per_start": 0},
        {"time_budget": 0.0},
        {"time_budget": np.inf},
        {"damping": -1.0},
        {"box_solver": "daqp"},
        {"backend": "fortran"},
        {"backend": "compiled", "box_solver": "proxqp"},
    ],
)
def test_bad_options(kwargs: dict[str, Any]) -> None:
    with pytest.raises((InvalidArgument, NonFiniteInput)):  # NaN, inf: NonFiniteInput
        IKOptions(**kwargs)


def test_options_normalise_their_values() -> None:
    options = IKOptions(weights=np.array([1, 2, 3]), max_iterations=np.int64(50), time_budget=1)
    assert options.weights == (1.0, 2.0, 3.0) and isinstance(options.max_iterations, int)
    assert options.time_budget == 1.0 and options.max_restarts == IKOptions().max_restarts


def test_restarts_are_uniform_within_the_limits_and_the_rng_is_checked() -> None:
    """The restarts of a bounded arm (Python loop): within [lower, upper], mean and spread of a uniform law;
    a bad rng is refused before any work."""
    robot, frame = arm("panda")
    limits = joint_limits(robot)
    draw = search.restart_sampler(limits, robot, 123)
    x = np.array([draw() for _ in range(4000)])
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    assert np.all(x >= lo) and np.all(x <= hi)
    u = (x - lo) / (hi - lo)
    np.testing.assert_allclose(u.mean(axis=0), 0.5, atol=0.02)  # σ of the mean: 0.0046
    np.testing.assert_allclose(u.var(axis=0), 1.0 / 12.0, atol=0.006)
    assert abs(np.corrcoef(u[:-1, 0], u[1:, 0])[0, 1]) < 0.05  # no serial correlation
    again = search.restart_sampler(limits, robot, 123)
    np.testing.assert_array_equal(again(), x[0])
    assert search.seed(2**64 + 3) == 3 and 0 <= search.seed(None) < 2**64
    target = placement(robot, robot.q0, frame)
    for bad in (-1, 1.5, "seed", True):
        with pytest.raises(InvalidArgument, match="rng"):
            solve(robot, target, frame, rng=bad)
