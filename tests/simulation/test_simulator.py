"""The time-stepping simulator (robokit.simulation): honest physics on the shipped scenes, failures, bad inputs."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from robokit.contact.detection import detect
from robokit.dynamics import mechanical_energy
from robokit.errors import DimensionError, InvalidArgument
from robokit.simulation import SimulationResult, Simulator, scenes
from robokit.simulation.scenes import incline_direction

DT = 2e-3
A = 0.1
#: Stated tolerances: rest penetration [m], energy growth per step [J] of one body, and of a stack (where the
#: stabilisation pushes out the penetrations of the impacts, 0.5 m (β δ / dt)² per body: 5e-5 J for δ = 0.1 mm).
REST_PENETRATION = 1e-4
ENERGY_GROWTH = 1e-6
STACK_ENERGY_GROWTH = 2e-4
#: The 8-box stack's bound while the top layer lands: 2e-3 J per step, not STACK_ENERGY_GROWTH, because of
#: Coal. At the step the top layer arrives (0.58 m/s, its box–box pairs touching at 6.5e-13 m), Coal returns
#: one point per box–box patch instead of four, with a normal (0.655, −0.655, −0.377) where the faces' is
#: (0, 0, −1) (its normal of faces touching at ~1e-12 m is ill-conditioned). Nothing stops the boxes that step:
#: they sink 1.3 mm, and the stabilisation pushes them out, gaining ≤ 1.36e-3 J per step for ~5 steps
#: (measured, both backends, and with a zero warm start too: the detection, not the solver; the energy bound
#: of the push-out, 4 · 0.5 m (β δ / dt)² = 3e-2 J for δ = 1.3 mm, is far above it). Whether that step
#: comes depends on the last digits of the state (a run warm-started by point index missed it).
STACK_LANDING_ENERGY_GROWTH = 2e-3


def _energies(robot, result: SimulationResult) -> np.ndarray:
    return np.array([mechanical_energy(robot, q, v) for q, v in zip(result.q, result.v, strict=True)])


def test_dropped_cube_comes_to_rest_and_never_gains_energy():
    robot, q0, v0 = scenes.cube_drop(0.3)
    result = Simulator(robot, dt=DT).run(q0, v0, duration=0.5)
    assert result.success, result.reason
    T = len(result)
    assert result.q.shape == (T, 7) and result.v.shape == (T, 6) and result.tau.shape == (T, 6)
    assert T == 251 and len(result.contacts) == T - 1 and result.iterations.shape == (T - 1,)
    assert result.q[-1][2] == pytest.approx(A / 2, abs=REST_PENETRATION)
    assert np.abs(result.v[-1]).max() < 1e-6
    assert result.penetration[-50:].max() < REST_PENETRATION
    final = detect(robot, result.q[-1])
    assert len(final) == 4 and max(c.penetration for c in final) < REST_PENETRATION
    E = _energies(robot, result)
    assert np.diff(E).max() < ENERGY_GROWTH
    assert E[-1] == pytest.approx(9.81 * A / 2, rel=1e-4)  # all the kinetic energy went into the impact
    # at rest the four contact forces carry the weight, along +z
    points = result.contacts[-1]
    assert len(points.names) == 4
    np.testing.assert_allclose(points.world_forces().sum(axis=0), [0, 0, 9.81], atol=1e-6)
    assert result.complementarity[-1] < 1e-6
    assert result.steps_per_s > 0 and result.converged.all()
    with pytest.raises(ValueError):
        result.q[0, 0] = 1.0  # read-only


@pytest.mark.parametrize("solver", ["pinocchio_pgs", "pinocchio_admm", "pgs", "admm"])
def test_incline_sticks_below_the_friction_angle(solver):
    theta, mu = 0.3, 0.5  # tan θ = 0.31 < μ
    robot, q0, v0 = scenes.box_on_incline(theta, mu=mu)
    result = Simulator(robot, dt=DT, solver=solver).run(q0, v0, duration=0.2)
    assert result.success, result.reason
    d = incline_direction(theta)
    speed_along = result.v[len(result) // 2 :, :3] @ d
    assert np.abs(speed_along).max() < 1e-6


@pytest.mark.parametrize(("theta", "mu"), [(0.6, 0.5), (0.5, 0.3)])
def test_incline_slides_with_coulomb_acceleration(theta, mu):
    robot, q0, v0 = scenes.box_on_incline(theta, mu=mu)
    result = Simulator(robot, dt=DT).run(q0, v0, duration=0.3)
    assert result.success, result.reason
    s = (result.q[:, :3] - result.q[0, :3]) @ incline_direction(theta)
    a_fit = 2.0 * np.polyfit(result.t[10:], s[10:], 2)[0]
    assert a_fit == pytest.approx(9.81 * (math.sin(theta) - mu * math.cos(theta)), rel=0.02)
    assert result.penetration.max() < REST_PENETRATION


def test_eight_boxes_settle_in_two_layers():
    robot, q0, v0 = scenes.boxes(8)
    result = Simulator(robot, dt=DT).run(q0, v0, duration=0.5)
    assert result.success, result.reason
    final = result.q[-1].reshape(8, 7)
    np.testing.assert_allclose(np.sort(final[:, 2]), [0.05] * 4 + [0.15] * 4, atol=1e-3)
    assert np.abs(result.v[-1]).max() < 1e-3
    assert result.penetration[-20:].max() < REST_PENETRATION
    assert any(other >= 0 for other in result.contacts[-1].other)  # body–body contacts hold the top layer
    E = _energies(robot, result)
    landed = 100  # 0.2 s: both layers have landed, and the push-out of the landing's penetration is over
    assert np.diff(E).max() < STACK_LANDING_ENERGY_GROWTH
    assert np.diff(E[landed:]).max() < STACK_ENERGY_GROWTH
    assert np.diff(E[-50:]).max() < ENERGY_GROWTH  # at rest: nothing moves
    assert E[-1] < E[0]
    # the warm start by position: at rest the previous step's forces solve the NCP in a few sweeps
    assert np.median(result.iterations[-50:]) <= 5


def test_warm_start_matches_points_by_position():
    """A patch whose polygon starts at another corner gets its forces back point by point; a point too far
    (> WARM_RADIUS), with a turned normal (> WARM_ANGLE) or of another pair starts from 0."""
    from robokit.contact.detection import RawContacts
    from robokit.simulation.simulator import WARM_ANGLE, WARM_RADIUS, _Warm, _warm_start

    corners = np.array([[0.05, 0.05, 0.0], [-0.05, 0.05, 0.0], [-0.05, -0.05, 0.0], [0.05, -0.05, 0.0]])
    up = np.tile([0.0, 0.0, 1.0], (4, 1))
    lam = np.arange(12.0).reshape(4, 3)
    warm = _Warm(np.zeros(4, dtype=np.intp), corners, up, lam)
    order = [2, 3, 0, 1]
    points = corners[order] + [0.0, 0.0, 0.5 * WARM_RADIUS]  # within the radius
    tilted = np.array([0.0, math.sin(1.5 * WARM_ANGLE), math.cos(1.5 * WARM_ANGLE)])
    point = np.vstack([points, corners[0] + [0.0, 0.0, 1.5 * WARM_RADIUS], corners[1], corners[2]])
    normal = np.vstack([up, up[:1], tilted, up[:1]])
    pair = np.array([0, 0, 0, 0, 0, 0, 1])
    K = len(pair)
    z = np.zeros(K)
    raw = RawContacts(z, z, z, z, point, normal, z, z, pair, [f"k{i}" for i in range(K)])
    lam0 = _warm_start(warm, raw).reshape(K, 3)
    np.testing.assert_array_equal(lam0[:4], lam[order])
    np.testing.assert_array_equal(lam0[4:], 0.0)
    np.testing.assert_array_equal(_warm_start(None, raw), np.zeros(3 * K))


def test_pendulum_hits_the_wall_without_gaining_energy():
    robot, q0, v0 = scenes.pendulum_wall()
    result = Simulator(robot, dt=DT).run(q0, v0, duration=0.9)
    assert result.success, result.reason
    assert any(len(c.names) for c in result.contacts)  # it reached the wall (at t ≈ 0.73 s)
    assert result.penetration.max() < 1e-3
    E = _energies(robot, result)
    # semi-implicit Euler on the double pendulum's M(q) is not symplectic (robokit.dynamics.integration): its
    # energy oscillates by O(dt) within a swing (here < 2e-3 J a step, of a 12 J swing), while the impact only
    # takes energy out
    assert np.diff(E).max() < 5e-3
    hit = next(k for k, c in enumerate(result.contacts) if len(c.names) and c.forces[:, 2].max() > 0)
    assert E[-1] < E[hit] - 1.0


def test_solo12_stands_under_a_posture_controller():
    robot, q0, v0 = scenes.solo12_standing()
    kp, kd = 5.0, 0.2

    def pd(t, q, v):
        tau = np.zeros(robot.nv)
        tau[6:] = kp * (q0[7:] - q[7:]) - kd * v[6:]
        return tau

    result = Simulator(robot, dt=DT).run(q0, v0, duration=0.2, controller=pd)
    assert result.success, result.reason
    assert len(result.contacts[-1].names) == 4
    assert abs(result.q[-1][2] - q0[2]) < 0.03
    assert result.penetration.max() < 1e-3


def test_solver_failure_ends_the_run():
    """on_failure="stop": a solve that stops before the tolerance ends the run; by default ("continue") the run
    goes on with the last iterates and its reason counts them."""
    robot, q0, v0 = scenes.cube_drop(A / 2)
    result = Simulator(robot, dt=DT, max_iterations=1, tolerance=1e-14, on_failure="stop").run(q0, v0, 0.1)
    assert not result.success
    assert "failed" in result.reason and "max_iterations" in result.reason
    assert np.isfinite(result.q).all() and len(result) < 51
    going_on = Simulator(robot, dt=DT, max_iterations=1, tolerance=1e-14).run(q0, v0, duration=0.02)
    assert going_on.success and not going_on.converged.all()
    assert (
        f"{int((~going_on.converged).sum())} of {len(going_on.converged)} solves stopped" in going_on.reason
    )


def test_divergence_ends_the_run_without_nan():
    robot, q0, v0 = scenes.cube_drop(1.0)
    result = Simulator(robot, dt=DT, max_speed=1.0).run(q0, v0, duration=0.5)
    assert not result.success and "diverged" in result.reason
    assert np.isfinite(result.q).all() and np.isfinite(result.v).all()
    assert np.abs(result.v).max() <= 1.0


def test_step_and_reset():
    robot, q0, v0 = scenes.cube_drop(0.3)
    sim = Simulator(robot, dt=DT)
    sim.reset(q0, v0)
    step = sim.step()
    assert step.ok and step.t == pytest.approx(DT) and len(step.contacts.names) == 0
    assert step.v[2] == pytest.approx(-9.81 * DT)
    push = np.zeros(6)
    push[2] = 9.81  # a constant torque that cancels gravity: the cube floats
    result = sim.run(q0, v0, duration=0.05, controller=push)
    np.testing.assert_allclose(result.q[-1], q0, atol=1e-12)
    assert sim.contacts() == []
    with pytest.raises(DimensionError):
        sim.step(np.zeros(3))


@pytest.mark.parametrize(
    "options",
    [
        {"dt": 0.0},
        {"dt": -1e-3},
        {"dt": DT, "model": "magic"},
        {"dt": DT, "solver": "newton"},
        {"dt": DT, "mu": -0.1},
        {"dt": DT, "stabilization": 1.5},
        {"dt": DT, "margin": -1e-3},
        {"dt": DT, "max_iterations": 0},
        {"dt": DT, "on_failure": "ignore"},
        {"dt": True},
    ],
)
def test_bad_options_raise(options):
    robot, _, _ = scenes.cube_drop(0.3)
    with pytest.raises(InvalidArgument):
        Simulator(robot, **options)


def test_bad_run_inputs_raise():
    robot, q0, v0 = scenes.cube_drop(0.3)
    sim = Simulator(robot, dt=DT)
    with pytest.raises(InvalidArgument):
        sim.run(q0, v0, duration=0.0)
    with pytest.raises(DimensionError):
        sim.run(q0[:3], v0, duration=0.1)
    with pytest.raises(InvalidArgument):
        Simulator("cube", dt=DT)
    with pytest.raises(InvalidArgument):
        scenes.box_on_incline(2.0)
    with pytest.raises(InvalidArgument):
        scenes.boxes(0)
    with pytest.raises(InvalidArgument):
        scenes.cube_drop(mu=-1.0)


def test_relaxed_model_rests_the_cube():
    robot, q0, v0 = scenes.cube_drop(0.1)
    result = Simulator(robot, dt=DT, model="relaxed").run(q0, v0, duration=0.25)
    assert result.success, result.reason
    assert result.q[-1][2] == pytest.approx(A / 2, abs=1e-4)


def test_bilateral_model_holds_the_first_contacts():
    robot, q0, v0 = scenes.cube_drop(A / 2)
    v0 = v0.copy()
    v0[0] = 0.3  # a push along x: the held contacts stop it at once
    result = Simulator(robot, dt=DT, model="bilateral", solver="schur").run(q0, v0, duration=0.1)
    assert result.success, result.reason
    assert np.abs(result.v[1:]).max() < 1e-6
    assert len(result.contacts[-1].names) == 4


@pytest.mark.skipif(
    importlib.util.find_spec("robokit.contact.soft") is None, reason="soft model not written yet"
)
def test_soft_model_rests_the_cube_with_the_spring_penetration():
    k = 2e4
    robot, q0, v0 = scenes.cube_drop(0.1)
    result = Simulator(robot, dt=DT, model="soft", stiffness=k, damping=100.0).run(q0, v0, duration=0.4)
    assert result.success, result.reason
    # four springs carry m g: p = m g / (4 k)
    assert A / 2 - result.q[-1][2] == pytest.approx(9.81 / (4 * k), rel=0.05)
