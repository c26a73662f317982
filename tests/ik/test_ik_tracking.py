"""Trajectory tracking (§4.2): desired motions on SE(3) against finite differences, the closed-loop IK law on
the Panda and the UR5 (accuracy, O(Δt) error, exponential convergence at rate λ, lag without feed-forward,
exact vs first-order law), joint limits, singular configurations, and typed errors."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize

import robokit
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    NotARotation,
)
from robokit.ik import tracking
from robokit.ik.tracking import TrackingOptions, circle, straight_line, track

PANDA_LOCKED = ("panda_finger_joint1", "panda_finger_joint2")
#: A bent, well-conditioned UR5 posture (σ_min(J_e) ≈ 0.2; the UR5's q0 = 0 is the stretched singular arm).
UR5_Q = np.array([0.3, -1.2, 1.6, -1.9, -1.57, 0.4])


@functools.cache
def robot(name: str) -> robokit.Robot:
    return robokit.load(name, locked_joints=list(PANDA_LOCKED) if name == "panda" else [])


FRAMES = {"panda": "panda_hand", "ur5": "tool0"}


def start(name: str) -> tuple[robokit.Robot, np.ndarray, pin.SE3]:
    rob = robot(name)
    q = rob.q0.copy() if name == "panda" else UR5_Q.copy()
    return rob, q, placement(rob, q, FRAMES[name])


def placement(rob: robokit.Robot, q: np.ndarray, frame: str) -> pin.SE3:
    pin.framesForwardKinematics(rob.model, rob.data, q)
    return rob.data.oMf[rob.frame_id(frame)].copy()


def random_pose(rng: np.random.Generator) -> pin.SE3:
    return pin.exp6(np.concatenate([rng.normal(size=3), rng.uniform(-1.0, 1.0, 3)]))


def fd_velocity(traj, t: float, h: float = 1e-5) -> np.ndarray:
    """ν ≈ log6(M(t − h)⁻¹ M(t + h)) / 2h: the LOCAL twist, second order in h."""
    return pin.log6(traj.pose(t - h).actInv(traj.pose(t + h))).vector / (2.0 * h)


def fd_acceleration(traj, t: float, h: float = 1e-5) -> np.ndarray:
    return (traj.velocity(t + h) - traj.velocity(t - h)) / (2.0 * h)


def line_target(M0: pin.SE3) -> pin.SE3:
    """10 cm − 15 cm + 10 cm and a rotation of ~0.5 rad, in the start frame's axes."""
    return M0 * pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.4), np.array([0.1, -0.15, 0.1]))


def circle_through(M0: pin.SE3, **kw) -> tracking.Circle:
    """The 10 cm circle in the world (y, z) plane that starts at M0 with M0's orientation, one turn in 2 s."""
    return circle(
        M0.translation + np.array([0.0, 0.1, 0.0]),
        0.1,
        [1.0, 0.0, 0.0],
        period=2.0,
        orientation=M0.rotation,
        start=[0.0, -1.0, 0.0],
        **kw,
    )


# ---------------------------------------------------------------------------------------------------------
# Desired motions
# ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("interpolation", tracking.INTERPOLATIONS)
@pytest.mark.parametrize("profile", tracking.PROFILES)
def test_straight_line_velocity_and_acceleration_match_finite_differences(rng, interpolation, profile):
    for _ in range(3):
        line = straight_line(
            random_pose(rng), random_pose(rng), duration=1.7, profile=profile, interpolation=interpolation
        )
        for t in rng.uniform(0.01, 1.69, 5):
            np.testing.assert_allclose(line.velocity(t), fd_velocity(line, t), atol=1e-8)
            np.testing.assert_allclose(line.acceleration(t), fd_acceleration(line, t), atol=1e-7)


@pytest.mark.parametrize("interpolation", tracking.INTERPOLATIONS)
def test_straight_line_ends_and_rest(rng, interpolation):
    M0, M1 = random_pose(rng), random_pose(rng)
    quintic = straight_line(M0, M1, duration=2.0, interpolation=interpolation)
    assert quintic.pose(0.0).isApprox(M0, 1e-12) and quintic.pose(2.0).isApprox(M1, 1e-10)
    assert quintic.pose(-1.0).isApprox(M0, 1e-12) and quintic.pose(5.0).isApprox(M1, 1e-10)
    for t in (-1.0, 0.0, 2.0, 3.0):  # the quintic starts and ends at rest, and rests outside [0, T]
        np.testing.assert_array_equal(quintic.velocity(t), np.zeros(6))
        np.testing.assert_array_equal(quintic.acceleration(t), np.zeros(6))
    constant = straight_line(M0, M1, duration=2.0, profile="constant", interpolation=interpolation)
    assert np.linalg.norm(constant.velocity(0.0)) > 0.0  # moving on [0, T), at rest from T on
    np.testing.assert_array_equal(constant.velocity(2.0), np.zeros(6))
    assert constant.pose(1.0).isApprox(
        straight_line(M0, M1, duration=2.0, interpolation=interpolation)._at(0.5)
    )


def test_decoupled_line_is_straight_and_screw_line_is_a_helix(rng):
    M0, M1 = random_pose(rng), random_pose(rng)
    p0, p1 = M0.translation, M1.translation
    u = (p1 - p0) / np.linalg.norm(p1 - p0)

    def off_segment(line) -> float:
        ps = np.array([line.pose(t).translation - p0 for t in np.linspace(0.0, 1.0, 21)])
        return float(np.abs(ps - np.outer(ps @ u, u)).max())

    assert off_segment(straight_line(M0, M1, duration=1.0)) < 1e-14
    assert (
        off_segment(straight_line(M0, M1, duration=1.0, interpolation="screw")) > 1e-2
    )  # a helix, off the segment
    same_rotation = pin.SE3(M0.rotation, p1)  # constant rotation: the screw motion is a translation
    assert off_segment(straight_line(M0, same_rotation, duration=1.0, interpolation="screw")) < 1e-14
    # the decoupled rotation is the SO(3) geodesic: the angle to R0 grows linearly in s
    line = straight_line(M0, M1, duration=1.0, profile="constant")
    angles = [np.linalg.norm(pin.log3(M0.rotation.T @ line.pose(s).rotation)) for s in (0.25, 0.5)]
    assert angles[1] == pytest.approx(2.0 * angles[0], rel=1e-12)


@pytest.mark.parametrize("follow_tangent", [False, True])
def test_circle_geometry_and_velocities(rng, follow_tangent):
    c, n = rng.normal(size=3), rng.normal(size=3)
    R0 = pin.exp3(rng.normal(size=3))
    path = circle(c, 0.3, n, period=1.5, orientation=R0, follow_tangent=follow_tangent, turns=1.5)
    n = n / np.linalg.norm(n)
    assert path.duration == pytest.approx(2.25)
    assert path.pose(0.0).rotation == pytest.approx(R0)
    for t in rng.uniform(0.01, 2.24, 6):
        M = path.pose(t)
        assert np.linalg.norm(M.translation - c) == pytest.approx(0.3, rel=1e-14)
        assert (M.translation - c) @ n == pytest.approx(0.0, abs=1e-14)
        nu = path.velocity(t)
        assert np.linalg.norm(nu[:3]) == pytest.approx(2 * np.pi * 0.3 / 1.5, rel=1e-13)  # speed 2πr/T
        np.testing.assert_allclose(nu, fd_velocity(path, t), atol=1e-8)
        np.testing.assert_allclose(path.acceleration(t), fd_acceleration(path, t), atol=1e-7)
        if follow_tangent:  # the frame turns with the tangent: it sees a constant velocity
            np.testing.assert_allclose(nu, path.velocity(0.0), atol=1e-13)
        else:
            np.testing.assert_allclose(M.rotation, R0, atol=1e-15)
    # counter-clockwise about the normal: (p − c) × ṗ is along +n
    p, dp = path.pose(0.3).translation - c, path.pose(0.3).rotation @ path.velocity(0.3)[:3]
    assert np.cross(p, dp) @ n > 0.0
    np.testing.assert_array_equal(path.velocity(2.25), np.zeros(6))


def test_circle_default_frame_and_start():
    path = circle([0.0, 0.0, 1.0], 0.5, [0.0, 0.0, 2.0], period=1.0, start=[3.0, 0.0, 7.0])
    M = path.pose(0.0)
    np.testing.assert_allclose(M.translation, [0.5, 0.0, 1.0], atol=1e-15)  # start projected on the plane
    np.testing.assert_allclose(M.rotation, np.eye(3), atol=1e-15)  # [radial, tangent, normal]
    np.testing.assert_allclose(path.pose(0.25).translation, [0.0, 0.5, 1.0], atol=1e-15)


# ---------------------------------------------------------------------------------------------------------
# Tracking
# ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["panda", "ur5"])
@pytest.mark.parametrize("kind", ["line", "screw", "circle"])
def test_tracking_is_accurate_and_error_is_linear_in_dt(name, kind):
    rob, q0, M0 = start(name)
    if kind == "circle":
        traj = circle_through(M0)
    else:
        traj = straight_line(
            M0, line_target(M0), duration=2.0, interpolation="screw" if kind == "screw" else "decoupled"
        )
    worst = {}
    for dt in (2e-3, 1e-3):
        result = track(rob, traj, FRAMES[name], gain=10.0, dt=dt, q0=q0)
        assert not result.at_limit.any() and result.sigma_min.min() > 0.05
        worst[dt] = max(result.position_error.max(), result.rotation_error.max())
    # measured (λ = 10): Δt = 1 ms: 1.5e-5 m / 4.1e-5 rad on the lines, 5.4e-5 m on the circle (Panda);
    # 1.4e-5 m / 3.9e-5 rad and 5.2e-5 m (UR5); the error halves with Δt (feed-forward law: O(Δt/λ))
    assert worst[1e-3] < 6e-5
    assert 1.8 < worst[2e-3] / worst[1e-3] < 2.2
    assert result.success and result.reason.startswith("tracked")
    assert (
        result.q.shape == (2001, rob.nq)
        and result.v.shape == (2001, rob.nv)
        and result.error.shape == (2001, 6)
    )
    np.testing.assert_allclose(result.rotation_error, np.linalg.norm(result.error[:, 3:], axis=1))
    np.testing.assert_allclose(result.target_position[-1], traj.pose(2.0).translation, atol=1e-15)
    np.testing.assert_allclose(
        result.position_error, np.linalg.norm(result.position - result.target_position, axis=1), atol=1e-15
    )


def test_tracking_error_decreases_with_the_gain():
    rob, q0, M0 = start("panda")
    path = circle_through(M0)
    err = {
        lam: track(rob, path, "panda_hand", gain=lam, dt=1e-3, q0=q0).position_error.max() for lam in (5, 20)
    }
    assert 3.0 < err[5] / err[20] < 4.2  # ≈ 1/λ (measured 9.7e-5 m → 2.9e-5 m, ratio 3.4)


def test_result_arrays_are_read_only_and_consistent():
    rob, q0, M0 = start("panda")
    result = track(
        rob, straight_line(M0, line_target(M0), duration=0.1), "panda_hand", gain=10.0, dt=0.01, q0=q0
    )
    assert len(result) == 11 and result.duration == pytest.approx(0.1) and result.dt == 0.01
    for arr in (result.t, result.q, result.v, result.error, result.position_error, result.at_limit):
        with pytest.raises(ValueError):
            arr[0] = 0
    # q[k+1] = q[k] ⊕ v[k] Δt, and the recorded position is the frame's FK
    np.testing.assert_allclose(result.q[1], pin.integrate(rob.model, result.q[0], result.v[0] * 0.01))
    np.testing.assert_allclose(placement(rob, result.q[5], "panda_hand").translation, result.position[5])


def test_default_start_reaches_the_first_pose():
    rob, _, M0 = start("panda")
    shifted = M0 * pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.1, -0.3), np.array([0.05, 0.05, -0.1]))
    result = track(
        rob, straight_line(shifted, line_target(shifted), duration=2.0), "panda_hand", gain=10.0, dt=1e-3
    )
    assert np.linalg.norm(result.error[0]) < 1e-9 and result.settling_time == 0.0 and result.success


def offset_start(rob: robokit.Robot, q: np.ndarray, size: float, rng: np.random.Generator) -> np.ndarray:
    d = rng.normal(size=rob.nv)
    return pin.integrate(rob.model, q, d * (size / np.linalg.norm(d)))


@pytest.mark.parametrize("lam", [2.0, 5.0])
def test_initial_error_decays_exponentially_at_rate_lambda(rng, lam):
    rob, q, M0 = start("panda")
    line = straight_line(
        M0, line_target(M0), duration=6.0, profile="constant"
    )  # long enough to settle at λ = 2
    dt = 1e-3
    result = track(rob, line, "panda_hand", gain=lam, dt=dt, q0=offset_start(rob, q, 0.3, rng))
    norm = np.linalg.norm(result.error, axis=1)
    assert norm[0] > 0.1
    window = (norm < 0.5 * norm[0]) & (norm > 1e-2)  # far above the discretisation error (~1e-5)
    slope = np.polyfit(result.t[window], np.log(norm[window]), 1)[0]
    assert slope == pytest.approx(np.log(1.0 - lam * dt) / dt, rel=2e-3)  # ≈ −λ(1 + λΔt/2)
    # the exact law imposes ė = −λe: e(t) = e0 (1 − λΔt)^k, direction included (measured 1e-4 relative)
    ideal = np.outer((1.0 - lam * dt) ** np.arange(len(result.t)), result.error[0])
    assert np.linalg.norm(result.error - ideal, axis=1).max() < 5e-4 * norm[0]
    assert result.success and result.settling_time > 1.0 / lam


def test_first_order_law_of_the_notes_deviates_from_the_profile_on_a_moving_target(rng):
    """ė = Jlog6(D)(ν − Ad(D⁻¹)ν*); the notes' ė ≈ Jq̇ − ν* drops Jlog6 and Ad. Jlog6(e) e = e, so only the
    feed-forward term differs, by Jlog6(D)(I − Ad(D⁻¹))ν* = O(‖e‖‖ν*‖)."""
    rob, q, M0 = start("panda")
    line = straight_line(M0, line_target(M0), duration=2.0, profile="constant")  # ‖ν*‖ ≈ 0.30
    lam, dt = 5.0, 1e-3
    q0 = offset_start(rob, q, 0.6, rng)
    deviation = {}
    for law in tracking.LAWS:
        result = track(rob, line, "panda_hand", gain=lam, dt=dt, q0=q0, options=TrackingOptions(law=law))
        ideal = np.outer((1.0 - lam * dt) ** np.arange(len(result.t)), result.error[0])
        deviation[law] = np.linalg.norm(result.error - ideal, axis=1).max() / np.linalg.norm(result.error[0])
        assert result.success  # both converge: the difference is in the transient
    # measured: exact 1e-4, first order 1e-2 (relative to ‖e0‖ ≈ 0.5)
    assert deviation["exact"] < 5e-4 and deviation["first_order"] > 30 * deviation["exact"]


def test_both_laws_coincide_for_a_fixed_target(rng):
    """ν* = 0: Jlog6(e) e = e makes (Jlog6 J)⁺ e = J⁺ e when J has full row rank."""
    rob, q, M0 = start("panda")
    still = straight_line(M0, M0, duration=1.0)
    q0 = offset_start(rob, q, 0.5, rng)
    a, b = (
        track(
            rob, still, "panda_hand", gain=5.0, dt=2e-3, q0=q0, options=TrackingOptions(law=law, damping=0.0)
        )
        for law in tracking.LAWS
    )
    assert np.linalg.norm(a.error[0]) > 0.1
    np.testing.assert_allclose(a.q, b.q, atol=1e-9)


@pytest.mark.parametrize("lam", [5.0, 20.0])
@pytest.mark.parametrize("rotating", [False, True])
def test_lag_without_feedforward_is_speed_over_gain(lam, rotating):
    rob, q0, M0 = start("panda")
    M1 = line_target(M0) if rotating else pin.SE3(M0.rotation, M0.translation + np.array([0.1, -0.15, 0.1]))
    line = straight_line(M0, M1, duration=2.0, profile="constant")
    result = track(
        rob, line, "panda_hand", gain=lam, dt=1e-3, q0=q0, options=TrackingOptions(feedforward=False)
    )
    k = 1500  # steady state: 1.5 s ≫ 1/λ
    # e_(k+1) = (1 − λΔt) e_k − ν* Δt: e → −ν*/λ (measured ratio 1.0000 ± 1e-3)
    assert np.linalg.norm(result.error[k]) == pytest.approx(
        np.linalg.norm(line.velocity(1.5)) / lam, rel=2e-3
    )
    if not rotating:
        assert result.position_error[k] == pytest.approx(
            np.linalg.norm([0.1, -0.15, 0.1]) / 2.0 / lam, rel=2e-3
        )
    assert not result.success and "too fast" in result.reason
    with_ff = track(rob, line, "panda_hand", gain=lam, dt=1e-3, q0=q0)
    assert with_ff.position_error[k] < 0.01 * result.position_error[k]


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_joint_limits_are_respected_when_they_block_the_tracking(name):
    """A circle whose orientation turns a full turn with the tangent drives the Panda's joint 5 and the UR5's
    wrist 1 into their limits: the error grows, the limits hold, the reason names the joints."""
    rob, q0, M0 = start(name)
    result = track(rob, circle_through(M0, follow_tangent=True), FRAMES[name], gain=10.0, dt=2e-3, q0=q0)
    lo, hi = rob.model.lowerPositionLimit, rob.model.upperPositionLimit
    assert np.all(result.q >= lo) and np.all(result.q <= hi)
    assert result.at_limit.any() and not result.success
    assert "joint limit reached by" in result.reason
    assert result.position_error.max() > 1e-2


def test_limited_coordinates_never_leave_their_range():
    """An unreachable target drives joints into their limits; q + Δt q̇ of a joint sent to its bound used to
    land one rounding error beyond it (measured 4.4e-16 rad on panda_joint4): q stays in the range exactly."""
    rob = robot("panda")
    far = pin.SE3(np.eye(3), np.array([5.0, 0.0, 0.0]))
    result = track(rob, straight_line(far, far, duration=1.0), "panda_hand", gain=5.0, dt=0.01, q0=rob.q0)
    lo, hi = rob.model.lowerPositionLimit, rob.model.upperPositionLimit
    assert result.at_limit.any() and not result.success
    assert np.all(result.q >= lo) and np.all(result.q <= hi)
    default = track(
        rob, straight_line(far, far, duration=0.1), "panda_hand", gain=5.0, dt=0.01
    )  # _reach's steps too
    assert np.all(default.q >= lo) and np.all(default.q <= hi)


def test_velocity_limit_inf_means_no_bound():
    """(nv,) values may hold inf (no bound, e.g. a free-flyer's coordinates), as ``"model"`` and
    ``hierarchy.velocity_bounds`` allow; NaN is still refused."""
    rob, q0, M0 = start("panda")
    path = circle_through(M0)
    free = track(rob, path, "panda_hand", gain=10.0, dt=2e-3, q0=q0)
    vmax = np.full(7, np.inf)
    vmax[0] = 0.05  # joint 1 only: it binds
    limited = track(
        rob, path, "panda_hand", gain=10.0, dt=2e-3, q0=q0, options=TrackingOptions(velocity_limit=vmax)
    )
    assert np.abs(limited.v[:, 0]).max() <= 0.05 * (1 + 1e-12) < np.abs(free.v[:, 0]).max()
    unbounded = track(
        rob,
        path,
        "panda_hand",
        gain=10.0,
        dt=2e-3,
        q0=q0,
        options=TrackingOptions(velocity_limit=np.full(7, np.inf)),
    )
    np.testing.assert_array_equal(unbounded.q, free.q)
    vmax[1] = np.nan
    with pytest.raises(NonFiniteInput):
        track(
            rob, path, "panda_hand", gain=10.0, dt=2e-3, q0=q0, options=TrackingOptions(velocity_limit=vmax)
        )


def test_box_step_is_the_bounded_least_squares_solution(rng):
    rob = robot("panda")
    stepper = tracking._BoxStep(rob, 1e-3)
    lo, hi = rob.model.lowerPositionLimit, rob.model.upperPositionLimit
    checked = 0
    for _ in range(20):
        q = rng.uniform(lo, hi)
        A, b, dt = rng.normal(size=(6, 7)), 5.0 * rng.normal(size=6), 0.1
        x, _, active = stepper(A, b, q, dt)
        l_box, u_box = (lo - q) / dt, (hi - q) / dt
        aug = np.vstack([A, np.sqrt(1e-3) * np.eye(7)])
        ref = scipy.optimize.lsq_linear(
            aug, np.concatenate([b, np.zeros(7)]), bounds=(l_box, u_box), tol=1e-14
        )
        np.testing.assert_allclose(x, ref.x, atol=1e-6)
        assert np.all(q + x * dt >= lo) and np.all(q + x * dt <= hi)
        checked += active is not None
    assert checked > 5  # the box was active in most draws


def test_singular_configuration_is_reported():
    """The UR5's q0 = 0 is the stretched arm; a line pulling the tool outward is out of reach."""
    rob = robot("ur5")
    q0 = np.zeros(6)
    M0 = placement(rob, q0, "tool0")
    away = pin.SE3(M0.rotation, M0.translation + 0.2 * M0.translation / np.linalg.norm(M0.translation))
    for damping in (1e-6, 0.0):
        result = track(
            rob,
            straight_line(M0, away, duration=1.0),
            "tool0",
            gain=10.0,
            dt=2e-3,
            q0=q0,
            options=TrackingOptions(damping=damping),
        )
        assert np.isfinite(result.q).all() and np.isfinite(result.v).all()
        assert not result.success and "singular" in result.reason
        assert result.position_error[-1] > 0.1


def test_velocity_limits_bound_the_joint_speeds_near_a_singularity():
    rob = robot("ur5")
    q0 = np.zeros(6)
    M0 = placement(rob, q0, "tool0")
    away = pin.SE3(M0.rotation, M0.translation + 0.2 * M0.translation / np.linalg.norm(M0.translation))
    line = straight_line(M0, away, duration=1.0)
    free = track(rob, line, "tool0", gain=10.0, dt=2e-3, q0=q0)
    assert np.abs(free.v).max() > 100.0  # damped least squares at the stretched arm (measured 347 rad/s)
    limited = track(
        rob, line, "tool0", gain=10.0, dt=2e-3, q0=q0, options=TrackingOptions(velocity_limit="model")
    )
    assert np.all(np.abs(limited.v) <= rob.model.velocityLimit * (1 + 1e-12))
    assert limited.at_limit.any() and not limited.success and "joint limit reached by" in limited.reason
    # a reachable motion within the speeds is tracked as without the bound
    rob, q0, M0 = start("panda")
    path = circle_through(M0)
    a = track(rob, path, "panda_hand", gain=10.0, dt=2e-3, q0=q0)
    b = track(
        rob,
        path,
        "panda_hand",
        gain=10.0,
        dt=2e-3,
        q0=q0,
        options=TrackingOptions(velocity_limit=np.full(7, 10.0)),
    )
    assert np.abs(a.v).max() < 10.0 and not b.at_limit.any()
    np.testing.assert_array_equal(a.q, b.q)
    c = track(rob, path, "panda_hand", gain=10.0, dt=2e-3, q0=q0, options=TrackingOptions(velocity_limit=0.2))
    assert np.abs(c.v).max() <= 0.2 * (1 + 1e-12) and not c.success


# ---------------------------------------------------------------------------------------------------------
# Typed errors
# ---------------------------------------------------------------------------------------------------------


def test_bad_trajectory_arguments_raise():
    M = pin.SE3.Identity()
    with pytest.raises(InvalidArgument, match="profile"):
        straight_line(M, M, duration=1.0, profile="cubic")
    with pytest.raises(InvalidArgument, match="interpolation"):
        straight_line(M, M, duration=1.0, interpolation="linear")
    with pytest.raises(InvalidArgument, match="duration"):
        straight_line(M, M, duration=0.0)
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(NotARotation):
        straight_line(bad, M, duration=1.0)
    with pytest.raises(DimensionError):
        straight_line(np.eye(3), M, duration=1.0)
    with pytest.raises(NonFiniteInput):
        straight_line(M, M, duration=1.0).pose(float("nan"))
    with pytest.raises(InvalidArgument, match="radius"):
        circle([0, 0, 0], -1.0, [0, 0, 1], period=1.0)
    with pytest.raises(InvalidArgument, match="normal"):
        circle([0, 0, 0], 1.0, [0, 0, 0], period=1.0)
    with pytest.raises(InvalidArgument, match="period"):
        circle([0, 0, 0], 1.0, [0, 0, 1], period=0.0)
    with pytest.raises(InvalidArgument, match="start"):
        circle([0, 0, 0], 1.0, [0, 0, 1], period=1.0, start=[0, 0, 2])
    with pytest.raises(NotARotation):
        circle([0, 0, 0], 1.0, [0, 0, 1], period=1.0, orientation=2 * np.eye(3))
    with pytest.raises(DimensionError):
        circle([0, 0], 1.0, [0, 0, 1], period=1.0)
    with pytest.raises(InvalidArgument, match="follow_tangent"):
        circle([0, 0, 0], 1.0, [0, 0, 1], period=1.0, follow_tangent="yes")


class _Broken:
    duration = 1.0

    def pose(self, t):
        return pin.SE3.Identity()

    def velocity(self, t):
        return np.zeros(5)


def test_bad_tracking_arguments_raise():
    rob, q0, M0 = start("panda")
    line = straight_line(M0, line_target(M0), duration=0.1)
    ok = {"gain": 10.0, "dt": 0.01, "q0": q0}
    with pytest.raises(InvalidArgument, match="robot"):
        track(rob.model, line, "panda_hand", **ok)
    with pytest.raises(InvalidArgument, match="trajectory"):
        track(rob, M0, "panda_hand", **ok)
    with pytest.raises(FrameNotFound):
        track(rob, line, "panda_hnd", **ok)
    for key, value in [("gain", 0.0), ("gain", 300.0), ("dt", -1.0), ("gain", True), ("dt", "0.01")]:
        with pytest.raises(InvalidArgument):  # the shortcuts are validated as the options' fields
            track(rob, line, "panda_hand", **{**ok, key: value})
    with pytest.raises(InvalidArgument, match="TrackingOptions"):
        track(rob, line, "panda_hand", q0=q0, options={"gain": 10.0})  # type: ignore[arg-type]
    with pytest.raises(TypeError):  # the loose keywords are fields of TrackingOptions now
        track(rob, line, "panda_hand", **ok, law="exact")  # type: ignore[call-arg]
    with pytest.raises(DimensionError):
        track(rob, line, "panda_hand", **{**ok, "q0": q0[:5]})
    with pytest.raises(DimensionError):
        track(rob, line, "panda_hand", **ok, options=TrackingOptions(velocity_limit=np.ones(6)))
    with pytest.raises(NonFiniteInput):
        track(rob, line, "panda_hand", **{**ok, "q0": np.full(7, np.nan)})
    outside = q0.copy()
    outside[3] = 0.5  # panda_joint4 ∈ [−3.07, −0.07]
    with pytest.raises(InvalidConfiguration, match="panda_joint4"):
        track(rob, line, "panda_hand", **{**ok, "q0": outside})
    with pytest.raises(DimensionError, match="velocity"):
        track(rob, _Broken(), "panda_hand", **ok)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("gain", 0.0),
        ("gain", True),
        ("gain", "10"),
        ("dt", -1.0),
        ("duration", -1.0),
        ("damping", -1e-3),
        ("law", "notes"),
        ("feedforward", 1),
        ("position_tolerance", 0.0),
        ("rotation_tolerance", -1.0),
        ("settling_time", -0.1),
        ("velocity_limit", "urdf"),
        ("velocity_limit", 0.0),
        ("velocity_limit", True),
        ("velocity_limit", np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0])),
    ],
)
def test_tracking_options_are_validated(key, value):
    with pytest.raises(InvalidArgument):
        TrackingOptions(**{key: value})


def test_tracking_options_are_frozen_keyword_only_and_checked_together():
    options = TrackingOptions(gain=20.0, dt=0.01, velocity_limit=[1.0, np.inf])
    assert options.velocity_limit == (1.0, np.inf) and options.law == "exact"
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.gain = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        TrackingOptions(10.0)  # type: ignore[misc]
    with pytest.raises(InvalidArgument, match="gain·dt"):
        TrackingOptions(gain=150.0, dt=0.02)  # λΔt = 3
    with pytest.raises(NonFiniteInput):
        TrackingOptions(velocity_limit=[1.0, np.nan])
    with pytest.raises(NonFiniteInput):
        TrackingOptions(damping=np.inf)


def test_gain_and_dt_shortcuts_override_the_options():
    rob, q0, M0 = start("panda")
    line = straight_line(M0, line_target(M0), duration=0.1)
    a = track(rob, line, "panda_hand", gain=10.0, dt=0.01, q0=q0)
    b = track(rob, line, "panda_hand", q0=q0, options=TrackingOptions(gain=10.0, dt=0.01))
    c = track(rob, line, "panda_hand", q0=q0, options=TrackingOptions(gain=3.0, dt=0.05), gain=10.0, dt=0.01)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.q, c.q)
    assert a.dt == c.dt == 0.01


def test_the_exact_law_is_the_frame_task_with_the_target_velocity_as_feed_forward(rng):
    """v[k] solves the A q̇ = b of FrameTask(M*(t_k), frame, gain=λ, velocity=ν*(t_k)) at q[k] (no limit binds)."""
    from robokit.ik.configuration import Configuration
    from robokit.ik.tasks import FrameTask

    rob, q0, M0 = start("panda")
    line = straight_line(M0, line_target(M0), duration=0.5)
    options = TrackingOptions(gain=10.0, dt=0.01, damping=0.0)  # undamped: A q̇ = b exactly
    result = track(rob, line, "panda_hand", q0=offset_start(rob, q0, 0.2, rng), options=options)
    for k in (0, 17, 40):
        c = Configuration(rob, result.q[k])
        task = FrameTask(line.pose(result.t[k]), "panda_hand", gain=10.0, velocity=line.velocity(result.t[k]))
        A, b = task.compute_terms(c)
        np.testing.assert_allclose(A @ result.v[k], b, atol=1e-10)
        np.testing.assert_allclose(result.error[k], task.compute_error(c), atol=1e-15)
        assert (result.position_error[k], result.rotation_error[k]) == task.measure(c)
