"""§4.3 tasks: A = ∂e/∂q on the manifold (central finite differences), b = −gain·e + feed-forward, the
feed-forward against a moving target, the closed loop ė = −gain·e, the joint-limit law, and bad inputs."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    NotARotation,
)
from robokit.ik.configuration import Configuration
from robokit.ik.tasks import (
    ComTask,
    FrameTask,
    JointLimitTask,
    OrientationTask,
    PositionTask,
    PostureTask,
    Task,
    limited_coordinates,
)
from robokit.kinematics import frame_placement

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
#: robot → (constructor args, frame): the Panda of Chapter 4, free-flyers (quaternion in q: a quadruped and
#: a humanoid), the planar 3R arm, a pendulum of continuous joints (unit complex numbers in q).
ROBOTS = {
    "panda": (FINGERS, "panda_hand"),
    "solo12": ((), "FL_FOOT"),
    "talos": ((), "arm_left_7_link"),
    "planar_3r": ((), "ee"),
    "double_pendulum_continuous": ((), "link2"),
}
#: Weights that free the y translation and the x rotation of a pose: the decoupled error.
DECOUPLED = [1.0, 0.0, 0.5, 0.0, 3.0, 1.0]
KINDS = ["frame", "frame_weighted", "frame_decoupled", "position", "orientation", "posture", "com"]


def robot_of(name: str) -> robokit.Robot:
    return cached_robot(name, ROBOTS[name][0])


def random_pose(rng: np.random.Generator) -> pin.SE3:
    """A pose whose rotation angle is between 0.3 and 2.5 rad (away from Jlog6's lossy 1e-4..1e-2 zone)."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return pin.SE3(pin.exp3(rng.uniform(0.3, 2.5) * axis), rng.normal(scale=0.5, size=3))


def tasks_for(robot: robokit.Robot, frame: str, q: np.ndarray, rng: np.random.Generator) -> dict[str, Task]:
    """One task of each kind; the pose and rotation targets are placed so that the residual E = M*⁻¹M(q)
    turns by 0.3–2.5 rad (log is ill-conditioned near π, where finite differences lose digits)."""
    M = frame_placement(robot, q, frame)
    return {
        "frame": FrameTask(M * random_pose(rng).inverse(), frame, gain=2.0),
        "frame_weighted": FrameTask(
            M * random_pose(rng).inverse(), frame, gain=2.0, weights=[1.0, 2.0, 0.5, 1.0, 3.0, 0.1]
        ),
        "frame_decoupled": FrameTask(M * random_pose(rng).inverse(), frame, gain=2.0, weights=DECOUPLED),
        "position": PositionTask(rng.normal(size=3), frame, gain=3.0),
        "orientation": OrientationTask(M.rotation @ random_pose(rng).rotation.T, frame, gain=0.5),
        "posture": PostureTask(robot.random_configuration(rng), gain=1.5),
        "com": ComTask(rng.normal(scale=0.2, size=3), gain=4.0),
    }


def fd_jacobian(robot: robokit.Robot, error: Callable[[np.ndarray], np.ndarray], q: np.ndarray) -> np.ndarray:
    """∂e/∂q by central differences along the tangent directions: (e(q ⊕ h eⱼ) − e(q ⊕ −h eⱼ)) / 2h."""
    h = 1e-6
    cols = []
    for j in range(robot.nv):
        d = np.zeros(robot.nv)
        d[j] = h
        cols.append(
            (error(pin.integrate(robot.model, q, d)) - error(pin.integrate(robot.model, q, -d))) / (2 * h)
        )
    return np.array(cols).T


@pytest.mark.parametrize("name", list(ROBOTS))
@pytest.mark.parametrize("kind", KINDS)
def test_jacobian_is_the_derivative_of_the_error_on_the_manifold(name: str, kind: str, rng) -> None:
    robot = robot_of(name)
    for _ in range(2 if name == "talos" else 3):
        q = robot.random_configuration(rng)
        task = tasks_for(robot, ROBOTS[name][1], q, rng)[kind]
        A, b = task.compute(robot, q)
        e = task.error(robot, q)
        J = task.jacobian(robot, q)
        w = np.ones(e.size) if task.weights is None else task.weights
        assert A.shape == J.shape == (e.size, robot.nv)
        np.testing.assert_allclose(A, w[:, None] * J, atol=1e-14)
        np.testing.assert_allclose(J, fd_jacobian(robot, lambda x, t=task: t.error(robot, x), q), atol=2e-7)
        np.testing.assert_allclose(b, -task.gain * w * e, atol=1e-15)  # fixed target: no feed-forward


def test_errors_have_the_notes_meaning(rng) -> None:
    robot = robot_of("panda")
    q = robot.random_configuration(rng)
    target = random_pose(rng)
    M = frame_placement(robot, q, "panda_hand")
    np.testing.assert_allclose(
        FrameTask(target, "panda_hand").error(robot, q), pin.log6(target.inverse() * M).vector, atol=1e-12
    )
    np.testing.assert_allclose(
        PositionTask(target.translation, "panda_hand").error(robot, q), M.translation - target.translation
    )
    np.testing.assert_allclose(
        OrientationTask(target.rotation, "panda_hand").error(robot, q),
        pin.log3(target.rotation.T @ M.rotation),
        atol=1e-12,
    )
    c_star = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(
        ComTask(c_star).error(robot, q), pin.centerOfMass(robot.model, robot.model.createData(), q) - c_star
    )
    # at the target, e = 0 and the pose-task Jacobian is the LOCAL frame Jacobian (Jlog6(I) = I)
    at = FrameTask(M, "panda_hand")
    np.testing.assert_allclose(at.error(robot, q), 0.0, atol=1e-12)
    J = pin.computeFrameJacobian(robot.model, robot.model.createData(), q, robot.frame_id("panda_hand"))
    np.testing.assert_allclose(at.jacobian(robot, q), J, atol=1e-12)
    # posture on vector-space joints: e = q − q*, A = I
    q_star = robot.random_configuration(rng)
    posture = PostureTask(q_star)
    np.testing.assert_allclose(posture.error(robot, q), q - q_star, atol=1e-15)
    np.testing.assert_array_equal(posture.jacobian(robot, q), np.eye(robot.nv))


def test_posture_jacobian_is_not_the_identity_with_a_free_flyer(rng) -> None:
    robot = robot_of("solo12")
    q, q_star = robot.random_configuration(rng), robot.random_configuration(rng)
    A = PostureTask(q_star).jacobian(robot, q)
    assert np.abs(A[3:6, 3:6] - np.eye(3)).max() > 1e-2  # the SO(3) part: inverse right Jacobian of exp
    np.testing.assert_allclose(A[6:, 6:], np.eye(12), atol=1e-15)  # the leg joints are revolute


def test_feed_forward_is_the_target_motion(rng) -> None:
    """With q fixed, the target moving at v* changes e at de/ds = −f (f = b + gain·e): A q̇ = b ⇔ ė = −gain·e."""
    robot = robot_of("panda")
    q = robot.random_configuration(rng)
    h = 1e-6
    M = frame_placement(robot, q, "panda_hand")  # targets with residual rotations of 0.3–2.5 rad
    M0, v_star = M * random_pose(rng).inverse(), rng.normal(size=6)
    p0, pdot = rng.normal(size=3), rng.normal(size=3)
    R0, w_star = M.rotation @ random_pose(rng).rotation.T, rng.normal(size=3)
    c0, cdot = rng.normal(size=3), rng.normal(size=3)
    cases: list[tuple[Callable[[float], Task], Task]] = [
        (
            lambda s: FrameTask(M0 * pin.exp6(s * v_star), "panda_hand"),
            FrameTask(M0, "panda_hand", gain=2.0, velocity=v_star),
        ),
        (
            lambda s: PositionTask(p0 + s * pdot, "panda_hand"),
            PositionTask(p0, "panda_hand", gain=2.0, velocity=pdot),
        ),
        (
            lambda s: OrientationTask(R0 @ pin.exp3(s * w_star), "panda_hand"),
            OrientationTask(R0, "panda_hand", gain=2.0, angular_velocity=w_star),
        ),
        (lambda s: ComTask(c0 + s * cdot), ComTask(c0, gain=2.0, velocity=cdot)),
        (  # the decoupled pose error: f = [v + ω × e_lin; Jlog₃(E) Eᵀ ω]
            lambda s: FrameTask(M0 * pin.exp6(s * v_star), "panda_hand", weights=DECOUPLED),
            FrameTask(M0, "panda_hand", gain=2.0, velocity=v_star, weights=DECOUPLED),
        ),
        (
            lambda s: FrameTask(M0 * pin.exp6(s * v_star), "panda_hand"),
            FrameTask(M0, "panda_hand", gain=2.0, velocity=v_star, weights=[2.0, 1, 1, 1, 1, 0.5]),
        ),
    ]
    configuration = Configuration(robot, q)
    for moving, task in cases:
        de_ds = (moving(h).error(robot, q) - moving(-h).error(robot, q)) / (2 * h)
        f = task.compute_feedforward(configuration)
        assert f is not None
        np.testing.assert_allclose(-de_ds, f, atol=1e-7)
        w = np.ones(f.size) if task.weights is None else task.weights
        _, b = task.compute(robot, q)
        np.testing.assert_allclose(b, w * (f - task.gain * task.error(robot, q)), atol=1e-14)
    for fixed in (PostureTask(q), JointLimitTask(), FrameTask(M0, "panda_hand")):
        assert fixed.compute_feedforward(configuration) is None


def test_the_least_squares_velocity_follows_the_error_profile(rng) -> None:
    """q̇ = A⁺b (A has full row rank on the 7-DoF Panda) gives ė = −gain·e along a moving target."""
    robot = robot_of("panda")
    q = robot.random_configuration(rng)
    M0 = frame_placement(robot, q, "panda_hand") * random_pose(rng).inverse()
    v_star, gain = rng.normal(size=6), 3.0
    task = FrameTask(M0, "panda_hand", gain=gain, velocity=v_star)
    A, b = task.compute(robot, q)
    qdot = np.linalg.pinv(A) @ b
    np.testing.assert_allclose(A @ qdot, b, atol=1e-10)
    h = 1e-6 / max(1.0, float(np.linalg.norm(qdot)))  # near a singularity q̇ is large: keep h‖q̇‖ small

    def e(s: float) -> np.ndarray:
        return FrameTask(M0 * pin.exp6(s * v_star), "panda_hand").error(
            robot, pin.integrate(robot.model, q, s * qdot)
        )

    np.testing.assert_allclose((e(h) - e(-h)) / (2 * h), -gain * e(0.0), rtol=1e-6, atol=1e-6)


# -- joint-limit avoidance --------------------------------------------------------------------------------


def test_joint_limit_task_law(rng) -> None:
    robot = robot_of("panda")
    iq, iv, lo, hi = limited_coordinates(robot)
    assert iq.tolist() == list(range(7)) and iv.tolist() == list(range(7))
    task = JointLimitTask(margin=0.2, gain=5.0)
    q = 0.5 * (lo + hi)
    A, b = task.compute(robot, q)
    assert A.shape == (7, 7) and not A.any() and not b.any()  # inside the safe interval: 0 = 0
    q[1] = lo[1] + 0.05  # 0.15 inside the lower margin
    q[6] = hi[6] - 0.15  # 0.05 inside the upper margin
    e = task.error(robot, q)
    np.testing.assert_allclose(e, [0, -0.15, 0, 0, 0, 0, 0.05], atol=1e-12)
    A, b = task.compute(robot, q)
    expected = np.zeros((7, 7))
    expected[1, 1] = expected[6, 6] = 1.0
    np.testing.assert_array_equal(A, expected)
    np.testing.assert_allclose(b, -5.0 * e)
    np.testing.assert_allclose(A, fd_jacobian(robot, lambda x: task.error(robot, x), q), atol=1e-8)


def test_joint_limit_task_returns_to_the_safe_interval_exponentially() -> None:
    """While active, e_{k+1} = (1 − gain·dt) e_k exactly (the task is linear on revolute joints)."""
    robot = robot_of("planar_3r")
    _, _, lo, _ = limited_coordinates(robot)
    task, dt = JointLimitTask(margin=0.3, gain=4.0), 0.01
    q = np.array([lo[0] + 0.01, 0.2, 0.1])
    errors = [task.error(robot, q)[0]]
    for _ in range(50):
        A, b = task.compute(robot, q)
        q = pin.integrate(robot.model, q, dt * (np.linalg.pinv(A) @ b))
        errors.append(task.error(robot, q)[0])
    np.testing.assert_allclose(errors, -0.29 * (1 - 4.0 * dt) ** np.arange(51), atol=1e-12)
    assert q[1] == 0.2 and q[2] == 0.1  # the other joints are free: a minimum-norm q̇ leaves them


def test_joint_limit_margin_wider_than_the_range_aims_at_the_middle() -> None:
    robot = robot_of("planar_3r")
    task = JointLimitTask(margin=10.0)
    q = np.array([1.0, -0.5, 0.0])
    np.testing.assert_allclose(task.error(robot, q), q, atol=1e-12)  # range ±π: the safe "interval" is {0}


def test_joint_limit_task_without_limited_joints() -> None:
    robot = cached_robot("free_cube")
    A, b = JointLimitTask().compute(robot, robot.q0)
    assert A.shape == (0, 6) and b.shape == (0,)


# -- construction ------------------------------------------------------------------------------------------


def test_tasks_are_frozen_and_copy_their_targets(rng) -> None:
    p = np.array([0.3, 0.0, 0.5])
    task = PositionTask(p, "panda_hand")
    p[0] = 10.0
    assert task.target[0] == 0.3
    with pytest.raises(ValueError, match="read-only"):
        task.target[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        task.gain = 2.0  # type: ignore[misc]
    M = random_pose(rng)
    frame_task = FrameTask(M.homogeneous, "panda_hand")  # a 4×4 matrix works too
    assert isinstance(frame_task.target, pin.SE3) and frame_task.target.isApprox(M)


@pytest.mark.parametrize(
    ("make", "error"),
    [
        (lambda: PositionTask(np.zeros(3), "panda_hand", gain=0.0), InvalidArgument),
        (lambda: PositionTask(np.zeros(3), "panda_hand", gain=-1.0), InvalidArgument),
        (lambda: PositionTask(np.zeros(3), "panda_hand", gain=True), InvalidArgument),
        (lambda: PositionTask(np.zeros(3), "panda_hand", gain=np.nan), NonFiniteInput),
        (lambda: PositionTask(np.zeros(4), "panda_hand"), DimensionError),
        (lambda: PositionTask([0.0, np.inf, 0.0], "panda_hand"), NonFiniteInput),
        (lambda: PositionTask(np.zeros(3), "panda_hand", velocity=np.zeros(6)), DimensionError),
        (lambda: PositionTask(np.zeros(3), 3.5), InvalidArgument),  # type: ignore[arg-type]
        (lambda: FrameTask(np.eye(3), "panda_hand"), DimensionError),
        (lambda: FrameTask(2 * np.eye(4), "panda_hand"), InvalidConfiguration),
        (lambda: FrameTask(pin.SE3.Identity(), "panda_hand", velocity=np.zeros(3)), DimensionError),
        (lambda: OrientationTask(2 * np.eye(3), "panda_hand"), NotARotation),
        (lambda: OrientationTask(np.eye(3), "panda_hand", angular_velocity=np.zeros(2)), DimensionError),
        (lambda: PostureTask(np.zeros((2, 7))), InvalidArgument),
        (lambda: PostureTask(["a", "b"]), InvalidArgument),
        (lambda: ComTask(np.zeros(2)), DimensionError),
        (lambda: JointLimitTask(margin=0.0), InvalidArgument),
        (lambda: JointLimitTask(gain=-2.0), InvalidArgument),
    ],
)
def test_bad_construction_raises_typed_errors(make: Callable[[], Task], error: type[Exception]) -> None:
    with pytest.raises(error):
        make()


def test_bad_evaluation_raises_typed_errors(rng) -> None:
    robot = robot_of("panda")
    with pytest.raises(FrameNotFound, match="panda_hnad"):
        PositionTask(np.zeros(3), "panda_hnad").compute(robot, robot.q0)
    with pytest.raises(FrameNotFound):
        FrameTask(pin.SE3.Identity(), 10_000).error(robot, robot.q0)
    with pytest.raises(DimensionError):
        PostureTask(np.zeros(9)).compute(robot, robot.q0)  # 9 = the Panda with its fingers
    with pytest.raises(DimensionError):
        ComTask(np.zeros(3)).compute(robot, np.zeros(9))
    with pytest.raises(NonFiniteInput):
        JointLimitTask().compute(robot, np.full(7, np.nan))
    solo = robot_of("solo12")
    q = solo.random_configuration(rng)
    q[3:7] *= 2.0  # not a unit quaternion
    with pytest.raises(InvalidConfiguration):
        PostureTask(q).compute(solo, solo.q0)
    with pytest.raises(InvalidConfiguration):
        PostureTask(solo.q0).compute(solo, q)


# -- weights, the decoupled pose error, the measured errors, the argument order ---------------------------


def test_decoupled_pose_error_and_a_zero_weight_frees_its_axis(rng) -> None:
    robot = robot_of("panda")
    q = robot.random_configuration(rng)
    M = frame_placement(robot, q, "panda_hand")
    target = M * random_pose(rng).inverse()
    task = FrameTask(target, "panda_hand", weights=DECOUPLED)
    assert task.decoupled and not FrameTask(target, "panda_hand", weights=[2.0] * 6).decoupled
    E = target.inverse() * M
    np.testing.assert_allclose(
        task.error(robot, q),
        np.concatenate([target.rotation.T @ (M.translation - target.translation), pin.log3(E.rotation)]),
        atol=1e-12,
    )
    # rows 1 and 3 carry zero weight: A q̇ = b says nothing about them
    A, b = task.compute(robot, q)
    assert not A[[1, 3]].any() and not b[[1, 3]].any()
    # moving the target along a freed axis (its own y) changes neither A nor b
    shifted = FrameTask(
        target * pin.SE3(np.eye(3), np.array([0.0, 0.3, 0.0])), "panda_hand", weights=DECOUPLED
    )
    A2, b2 = shifted.compute(robot, q)
    np.testing.assert_allclose(A2, A, atol=1e-12)
    np.testing.assert_allclose(b2, b, atol=1e-12)


def test_measure_is_over_the_weighted_axes(rng) -> None:
    robot = robot_of("panda")
    q = robot.random_configuration(rng)
    configuration = Configuration(robot, q)
    M = configuration.placement("panda_hand")
    target = M * random_pose(rng).inverse()
    E = target.inverse() * M
    d_local = target.rotation.T @ (M.translation - target.translation)
    angle = pin.log3(E.rotation)
    pos, rot = FrameTask(target, "panda_hand").measure(configuration)
    assert pos == pytest.approx(np.linalg.norm(M.translation - target.translation), rel=1e-12)
    assert rot == pytest.approx(np.linalg.norm(angle), rel=1e-12)
    pos, rot = FrameTask(target, "panda_hand", weights=DECOUPLED).measure(configuration)
    assert pos == pytest.approx(np.linalg.norm(d_local[[0, 2]]), rel=1e-12)
    assert rot == pytest.approx(np.linalg.norm(angle[[1, 2]]), rel=1e-12)
    pos, rot = FrameTask(target, "panda_hand", weights=[0, 0, 0, 1, 1, 1]).measure(configuration)
    assert np.isnan(pos) and rot == pytest.approx(np.linalg.norm(angle), rel=1e-12)
    p_star = target.translation
    pos, rot = PositionTask(p_star, "panda_hand", weights=[1.0, 0.0, 2.0]).measure(configuration)
    assert pos == pytest.approx(np.linalg.norm((M.translation - p_star)[[0, 2]]), rel=1e-12) and np.isnan(rot)
    pos, rot = OrientationTask(target.rotation, "panda_hand").measure(configuration)
    assert np.isnan(pos) and rot == pytest.approx(np.linalg.norm(angle), rel=1e-12)


def test_weights_all_ones_are_no_weights_and_posture_weights_are_checked_on_evaluation(rng) -> None:
    robot = robot_of("panda")
    assert FrameTask(pin.SE3.Identity(), "panda_hand", weights=np.ones(6)).weights is None
    w = np.array([1.0, 2.0, 3.0])
    task = ComTask(np.zeros(3), weights=w)
    w[0] = 5.0  # a copy is kept, read-only
    assert task.weights is not None and task.weights[0] == 1.0 and not task.weights.flags.writeable
    q = robot.random_configuration(rng)
    A, _ = PostureTask(robot.q0, weights=np.arange(7.0)).compute(robot, q)
    np.testing.assert_allclose(A, np.diag(np.arange(7.0)), atol=1e-15)
    with pytest.raises(DimensionError):
        PostureTask(robot.q0, weights=np.ones(6)).compute(robot, q)


@pytest.mark.parametrize(
    "make",
    [
        lambda: FrameTask("panda_hand", pin.SE3.Identity()),  # type: ignore[arg-type]
        lambda: PositionTask("panda_hand", np.zeros(3)),  # type: ignore[arg-type]
        lambda: OrientationTask(7, np.eye(3)),  # type: ignore[arg-type]
        lambda: PositionTask(np.int64(3), np.zeros(3)),  # type: ignore[arg-type]
    ],
)
def test_frame_first_calls_say_that_the_target_comes_first(make: Callable[[], Task]) -> None:
    with pytest.raises(
        InvalidArgument, match=r"the target comes first, then the frame: \w+Task\(target, frame"
    ):
        make()


@pytest.mark.parametrize(
    "make",
    [
        lambda: FrameTask(pin.SE3.Identity(), "panda_hand", 2.0),  # type: ignore[misc]
        lambda: PostureTask(np.zeros(7), 2.0),  # type: ignore[misc]
        lambda: JointLimitTask(0.2),  # type: ignore[misc]
    ],
)
def test_options_are_keyword_only(make: Callable[[], Task]) -> None:
    with pytest.raises(TypeError):
        make()


@pytest.mark.parametrize(
    ("weights", "error"),
    [
        ([1.0] * 5, DimensionError),
        ([1.0, -1.0, 1, 1, 1, 1], InvalidArgument),
        ([0.0] * 6, InvalidArgument),
        ([np.nan, 1, 1, 1, 1, 1], NonFiniteInput),
        (np.ones((2, 3)), DimensionError),
        (["a"] * 6, InvalidArgument),
    ],
)
def test_bad_weights_raise_typed_errors(weights: object, error: type[Exception]) -> None:
    with pytest.raises(error):
        FrameTask(pin.SE3.Identity(), "panda_hand", weights=weights)  # type: ignore[arg-type]
