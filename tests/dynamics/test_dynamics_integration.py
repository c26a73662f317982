"""Integrating M q̈ + C q̇ + G = τ + Σ Jᵀ f in time on the manifold (§5.2, robokit.dynamics.integration).

What was measured before the tolerances were set (seeded states below):
- order: the error max over the samples against a run with an 8× finer step; halving dt divides RK4's by
  15.9–16.1 (free cube, anisotropic brick), 14.7–15.0 (double pendulum), semi-implicit Euler's by 2.00.
- RK4 energy drift: double pendulum 10 s at dt = 1e-3 from E₀ = −6.78 J: max |E − E₀| = 7.7e-10 J;
  Panda passive fall 1 s at dt = 1e-3 from E₀ ≈ 80 J, joints reaching 60 rad/s: 4.1e-6 J.
- free bodies, 2 s at dt = 1e-3: centre of mass off c₀ + ċ₀t − ½gt²e_z by ≤ 1.9e-10 m, angular momentum
  about it constant to ≤ 5e-13.
- semi-implicit Euler on a single pendulum, 100 s at dt = 1e-2: |E − E₀| ≤ 0.380 J in every 20 s window
  (bounded, no drift). On the double pendulum (M depends on q) this velocity form is not symplectic: E
  drifts upward by ≈ 8e-3 J/s at dt = 1e-3, a rate ∝ dt.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit import dynamics as dyn
from robokit.errors import InvalidArgument

G = 9.81


@functools.cache
def _robot(name: str) -> robokit.Robot:
    """The registry's models, plus two free bodies built from free_cube (whose inertia is isotropic, so it
    spins at constant ω): "brick" with principal moments 0.01/0.02/0.035 kg·m² (it tumbles), "offset" with a
    full inertia tensor and its centre of mass off the frame origin; and the double pendulum with joint2
    locked (a single rigid pendulum, constant M)."""
    if name in ("brick", "offset"):
        model = pin.Model(cached_robot("free_cube").model)
        if name == "brick":
            model.inertias[1] = pin.Inertia(1.0, np.zeros(3), np.diag([0.01, 0.02, 0.035]))
        else:
            inertia = np.array([[0.01, 0.002, 0.0], [0.002, 0.02, 0.001], [0.0, 0.001, 0.035]])
            model.inertias[1] = pin.Inertia(1.5, np.array([0.05, -0.02, 0.1]), inertia)
        return robokit.Robot(model, name=name)
    if name == "single_pendulum":
        return cached_robot("planar_double_pendulum", ("joint2",))
    return cached_robot(name)


def _pendulum_state(robot: robokit.Robot, angles: tuple[float, ...], rates: tuple[float, ...]) -> tuple:
    return pin.integrate(robot.model, robot.neutral(), np.array(angles)), np.array(rates, dtype=float)


def _tumbling(robot: robokit.Robot, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return robot.random_configuration(rng), np.r_[rng.standard_normal(3), 3 * rng.standard_normal(3)]


def _energies(robot: robokit.Robot, traj: dyn.Trajectory) -> np.ndarray:
    return np.array([dyn.mechanical_energy(robot, q, v) for q, v in zip(traj.q, traj.v, strict=True)])


def _max_error(robot: robokit.Robot, traj: dyn.Trajectory, ref: dyn.Trajectory) -> float:
    """max over the samples of ‖q ⊖ q_ref‖ + ‖q̇ − q̇_ref‖, ref sampled at the same times."""
    stride = round(traj.dt / ref.dt)
    rq, rv = ref.q[::stride], ref.v[::stride]
    assert len(rq) == len(traj)
    return max(
        float(np.linalg.norm(pin.difference(robot.model, a, b)) + np.linalg.norm(c - d))
        for a, b, c, d in zip(rq, traj.q, rv, traj.v, strict=True)
    )


def _convergence_ratios(name: str, integrator: str, dts: tuple[float, ...], duration: float) -> list[float]:
    robot = _robot(name)
    if name == "planar_double_pendulum":
        q0, v0 = _pendulum_state(robot, (1.0, -0.5), (0.0, 0.0))
    else:
        q0, v0 = _tumbling(robot, 3)
    ref = dyn.simulate(robot, q0, v0, None, dt=dts[-1] / 8, duration=duration, integrator="rk4")
    errors = [
        _max_error(
            robot, dyn.simulate(robot, q0, v0, None, dt=dt, duration=duration, integrator=integrator), ref
        )
        for dt in dts
    ]
    return [errors[i] / errors[i + 1] for i in range(len(errors) - 1)]


@pytest.mark.parametrize(
    ("name", "dts", "duration"),
    [
        ("free_cube", (0.04, 0.02, 0.01), 2.0),
        ("brick", (0.04, 0.02, 0.01), 2.0),
        ("planar_double_pendulum", (0.01, 0.005, 0.0025), 1.0),
    ],
)
def test_rk4_is_fourth_order(name: str, dts: tuple[float, ...], duration: float) -> None:
    """Halving dt divides the error by 2⁴ = 16, for free-flyers too (the stages live on SE(3) through
    dDifference). Below dt ≈ 5e-3 the free bodies reach a floor of ~1e-10 (Pinocchio's SE(3) log Jacobian
    loses digits at small angles), so the steps stay above it."""
    ratios = _convergence_ratios(name, "rk4", dts, duration)
    assert all(13.0 < r < 19.0 for r in ratios), ratios


@pytest.mark.parametrize(
    ("name", "dts", "duration"),
    [
        ("free_cube", (0.01, 0.005, 0.0025), 2.0),
        ("brick", (0.01, 0.005, 0.0025), 2.0),
        ("planar_double_pendulum", (0.0025, 0.00125, 0.000625), 1.0),
    ],
)
def test_semi_implicit_euler_is_first_order(name: str, dts: tuple[float, ...], duration: float) -> None:
    ratios = _convergence_ratios(name, "semi_implicit_euler", dts, duration)
    assert all(1.8 < r < 2.2 for r in ratios), ratios


@pytest.mark.parametrize("name", ["planar_double_pendulum", "brick", "solo12"])
def test_one_step_functions_are_the_steps_of_simulate(name: str) -> None:
    robot = _robot(name)
    rng = np.random.default_rng(32)
    q, v, tau = robot.random_configuration(rng), rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)
    dt = 1e-3
    for step, integrator in ((dyn.rk4, "rk4"), (dyn.semi_implicit_euler, "semi_implicit_euler")):
        q1, v1 = step(robot, q, v, tau, dt=dt)
        traj = dyn.simulate(robot, q, v, tau, dt=dt, duration=dt, integrator=integrator)
        np.testing.assert_allclose(traj.q[1], pin.normalize(robot.model, q1), atol=1e-15)
        np.testing.assert_array_equal(traj.v[1], v1)
    # semi-implicit Euler by hand: q̇' = q̇ + Δt ABA(q, q̇, τ), q' = q ⊕ Δt q̇'
    q1, v1 = dyn.semi_implicit_euler(robot, q, v, tau, dt=dt)
    v_expected = v + dt * dyn.forward_dynamics(robot, q, v, tau)
    np.testing.assert_allclose(v1, v_expected, atol=1e-13)
    np.testing.assert_allclose(q1, pin.integrate(robot.model, q, dt * v_expected), atol=1e-15)


@pytest.mark.parametrize("reference", ["local", "world", "local_world_aligned"])
def test_step_functions_take_external_forces(reference: str) -> None:
    robot = _robot("panda")
    rng = np.random.default_rng(33)
    q, v, tau = robot.random_configuration(rng), rng.standard_normal(9), rng.standard_normal(9)
    forces = {"panda_hand": 10 * rng.standard_normal(6), "panda_link3": 10 * rng.standard_normal(6)}
    dt = 1e-3
    _, v1 = dyn.semi_implicit_euler(robot, q, v, tau, dt=dt, forces=forces, reference=reference)
    ddq = dyn.forward_dynamics(robot, q, v, tau, forces=forces, reference=reference)
    np.testing.assert_allclose(v1, v + dt * ddq, atol=1e-12)
    # RK4 with the forces differs from RK4 without, and agrees with simulate given the same forces
    _, v4 = dyn.rk4(robot, q, v, tau, dt=dt, forces=forces, reference=reference)
    traj = dyn.simulate(robot, q, v, tau, dt=dt, duration=dt, forces=forces, reference=reference)
    np.testing.assert_allclose(traj.v[1], v4, atol=1e-12)
    assert not np.allclose(v4, dyn.rk4(robot, q, v, tau, dt=dt)[1], atol=1e-6)


def test_double_pendulum_conserves_energy_under_rk4() -> None:
    """Passive double pendulum, 10 s at dt = 1e-3: measured max |E − E₀| = 7.7e-10 J (E₀ = −6.78 J)."""
    robot = _robot("planar_double_pendulum")
    q0, v0 = _pendulum_state(robot, (1.2, 0.0), (0.5, 0.0))
    traj = dyn.simulate(robot, q0, v0, None, dt=1e-3, duration=10.0)
    assert traj.success
    E = _energies(robot, traj)
    assert E[0] == pytest.approx(-6.7761, abs=1e-4)
    assert np.abs(E - E[0]).max() < 8e-9
    assert np.ptp(traj.v[:, 1]) > 3.0  # it does swing


def test_panda_passive_fall_conserves_energy() -> None:
    """Zero torque from a random state, 1 s at dt = 1e-3: measured max |E − E₀| = 4.1e-6 J of E₀ ≈ 80 J."""
    robot = _robot("panda")
    rng = np.random.default_rng(31)
    for _ in range(2):
        q0, v0 = robot.random_configuration(rng), 0.5 * rng.standard_normal(robot.nv)
        traj = dyn.simulate(robot, q0, v0, None, dt=1e-3, duration=1.0)
        E = _energies(robot, traj)
        assert np.abs(E - E[0]).max() < 4e-5
        assert np.abs(traj.v).max() > 10.0  # a real fall, not a robot at rest


@pytest.mark.parametrize("name", ["free_cube", "brick", "offset"])
def test_free_body_centre_of_mass_falls_at_g_and_angular_momentum_is_conserved(name: str) -> None:
    """Gravity is the only force: c(t) = c₀ + ċ₀ t − ½ g t² e_z and L_c (angular momentum about the centre
    of mass, world axes) is constant — while the brick's body-frame ω changes (it tumbles)."""
    robot = _robot(name)
    model, data = robot.model, robot.model.createData()
    q0, v0 = _tumbling(robot, 7)
    traj = dyn.simulate(robot, q0, v0, None, dt=1e-3, duration=2.0)
    pin.centerOfMass(model, data, q0, v0)
    c0, cdot0 = data.com[0].copy(), data.vcom[0].copy()
    Y = model.inertias[1]

    def angular_momentum(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        oMb = pin.XYZQUATToSE3(q)
        h = oMb.act(Y * pin.Motion(v))  # spatial momentum, world axes, about the world origin
        return h.angular - np.cross(dyn.center_of_mass(robot, q), h.linear)

    L0 = angular_momentum(q0, v0)
    for t, q, v in zip(traj.t, traj.q, traj.v, strict=True):
        expected = c0 + cdot0 * t - 0.5 * G * t * t * np.array([0.0, 0.0, 1.0])
        np.testing.assert_allclose(dyn.center_of_mass(robot, q), expected, rtol=0, atol=2e-9)
        np.testing.assert_allclose(angular_momentum(q, v), L0, rtol=0, atol=5e-12)
    if name != "free_cube":
        assert np.abs(traj.v[:, 3:] - v0[3:]).max() > 0.5  # measured 0.87 and 0.88


def test_semi_implicit_euler_energy_error_stays_bounded_on_a_pendulum() -> None:
    """Single rigid pendulum (constant M: the scheme is symplectic Euler), 100 s at dt = 1e-2: the energy
    error oscillates within the same band in every 20 s window (measured 0.380 J each), its mean stays ~0."""
    robot = _robot("single_pendulum")
    assert robot.nv == 1
    q0, v0 = _pendulum_state(robot, (2.5,), (0.0,))
    traj = dyn.simulate(robot, q0, v0, None, dt=1e-2, duration=100.0, integrator="semi_implicit_euler")
    error = _energies(robot, traj) - dyn.mechanical_energy(robot, q0, v0)
    windows = np.array_split(error, 5)
    peaks = [np.abs(w).max() for w in windows]
    assert max(peaks) < 0.45
    assert peaks[-1] < 1.05 * peaks[0]
    assert all(abs(w.mean()) < 0.02 for w in windows)


def test_semi_implicit_euler_energy_drift_on_the_double_pendulum_is_first_order() -> None:
    """With M(q) the velocity-form scheme is not symplectic: E drifts, at a rate that halves with dt."""
    robot = _robot("planar_double_pendulum")
    q0, v0 = _pendulum_state(robot, (1.0, -0.5), (0.0, 0.0))
    E0 = dyn.mechanical_energy(robot, q0, v0)
    drifts = []
    for dt in (4e-3, 2e-3):
        error = (
            _energies(
                robot,
                dyn.simulate(robot, q0, v0, None, dt=dt, duration=40.0, integrator="semi_implicit_euler"),
            )
            - E0
        )
        first, *_, last = np.array_split(error, 4)
        drifts.append(last.mean() - first.mean())
    assert drifts[0] > 0.5  # measured 1.12 J over 30 s, then 0.50 J
    assert 1.8 < drifts[0] / drifts[1] < 2.6  # measured 2.23 (and 2.06 for dt = 2e-3 → 1e-3)


def test_pd_controller_with_gravity_compensation_converges() -> None:
    """τ = Kp (q* ⊖ q) − Kd q̇ + G(q), gains scaled by diag M(q*) (ω = 10 rad/s, critical damping): the Panda
    reaches q* (measured 1e-6 rad after 3 s)."""
    robot = _robot("panda")
    model = robot.model
    target = robot.random_configuration(np.random.default_rng(6))
    inertia = np.diag(dyn.mass_matrix(robot, target))
    Kp, Kd = 100.0 * inertia, 20.0 * inertia

    def controller(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return Kp * pin.difference(model, q, target) - Kd * v + dyn.gravity(robot, q)

    traj = dyn.simulate(robot, robot.q0, np.zeros(robot.nv), controller, dt=2e-3, duration=3.0)
    assert traj.success
    errors = [np.abs(pin.difference(model, q, target)).max() for q in traj.q]
    assert errors[0] > 0.5
    assert errors[500] < errors[0] and errors[1000] < errors[500]  # 1 s, 2 s
    assert errors[-1] < 1e-5
    assert np.abs(traj.v[-1]).max() < 1e-4
    for k in (0, 700, len(traj) - 1):  # tau[k] is the controller's output at the state k
        np.testing.assert_allclose(traj.tau[k], controller(traj.t[k], traj.q[k], traj.v[k]), atol=1e-12)


def test_trajectory_shape_times_and_read_only_arrays() -> None:
    robot = _robot("solo12")
    dt = 1e-3
    traj = dyn.simulate(robot, robot.q0, np.zeros(robot.nv), None, dt=dt, duration=0.05)
    assert traj.success and "50 steps" in traj.reason
    assert traj.integrator == "rk4" and traj.dt == dt
    assert len(traj) == 51
    assert traj.t.shape == (51,) and traj.q.shape == (51, robot.nq) and traj.v.shape == (51, robot.nv)
    assert traj.tau.shape == (51, robot.nv)
    np.testing.assert_allclose(traj.t, np.arange(51) * dt, rtol=0, atol=1e-15)
    assert traj.duration == pytest.approx(0.05)
    np.testing.assert_array_equal(traj.q[0], robot.q0)
    np.testing.assert_array_equal(traj.tau, 0.0)
    assert all(pin.isNormalized(robot.model, q, 1e-12) for q in traj.q)
    for arr in (traj.t, traj.q, traj.v, traj.tau):
        assert not arr.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        traj.success = False  # type: ignore[misc]
    # a duration that is not a multiple of dt: ⌈duration/dt⌉ steps, the last sample after the duration
    odd = dyn.simulate(
        robot, robot.q0, np.zeros(robot.nv), None, dt=dt, duration=0.0105, integrator="semi_implicit_euler"
    )
    assert len(odd) == 12 and odd.t[-1] == pytest.approx(0.011) and odd.integrator == "semi_implicit_euler"
    # a duration shorter than dt still takes one step; the constant-torque controller form
    tau = np.full(robot.nv, 0.1)
    short = dyn.simulate(robot, robot.q0, np.zeros(robot.nv), tau, dt=dt, duration=1e-4)
    assert len(short) == 2
    np.testing.assert_array_equal(short.tau, np.tile(tau, (2, 1)))


@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit_euler"])
def test_a_diverging_simulation_stops_with_success_false(integrator: str) -> None:
    """A stiff PD (Kp = 1e6 N·m/rad on links of ~1e-3 kg·m²) with dt = 0.05 s blows up within a few steps:
    the trajectory ends at the last finite state, with the reason."""
    robot = _robot("panda")
    model = robot.model
    target = robot.random_configuration(np.random.default_rng(6))

    def stiff(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return 1e6 * pin.difference(model, q, target) - 1e3 * v

    traj = dyn.simulate(
        robot, robot.q0, np.zeros(robot.nv), stiff, dt=0.05, duration=5.0, integrator=integrator
    )
    assert not traj.success
    assert "diverged" in traj.reason and "max_speed" in traj.reason and "step too large" in traj.reason
    assert 1 <= len(traj) < 101 and np.abs(traj.v).max() <= 1e4
    assert traj.q.shape == (len(traj), robot.nq) and traj.tau.shape == (len(traj), robot.nv)
    for arr in (traj.t, traj.q, traj.v, traj.tau):
        assert np.isfinite(arr).all()
    assert f"t = {len(traj) * 0.05:.6g} s" in traj.reason


def test_time_varying_forces_through_a_callable() -> None:
    """An upward push m g t (world axes, at the centre of mass) on a translating cube: z̈ = −g + g t, so
    z(t) = z₀ + ż₀ t − ½ g t² + g t³/6, a cubic, which RK4 integrates exactly (the body does not turn, so its
    body-frame velocity is a polynomial too)."""
    robot = _robot("free_cube")
    q0, v0 = _tumbling(robot, 41)
    v0[3:] = 0.0
    m = dyn.total_mass(robot)
    seen: list[float] = []

    def push(t: float, q: np.ndarray, v: np.ndarray) -> dict[str, np.ndarray] | None:
        seen.append(t)
        return None if t == 0.0 else {"cube": np.array([0.0, 0.0, m * G * t, 0.0, 0.0, 0.0])}

    dt = 0.01
    traj = dyn.simulate(
        robot, q0, v0, None, dt=dt, duration=1.0, forces=push, reference="local_world_aligned"
    )
    c0 = dyn.center_of_mass(robot, q0)
    cdot0 = pin.XYZQUATToSE3(q0).rotation @ v0[:3]  # the cube's frame is at its centre of mass
    for t, q in zip(traj.t, traj.q, strict=True):
        expected = c0 + cdot0 * t + np.array([0.0, 0.0, -0.5 * G * t**2 + G * t**3 / 6])
        np.testing.assert_allclose(
            dyn.center_of_mass(robot, q), expected, rtol=0, atol=1e-13
        )  # measured 6e-15
    # RK4 evaluates the forces at t, t + dt/2 (twice) and t + dt of every step
    assert len(seen) == 4 * 100
    np.testing.assert_allclose(seen[:8], [0.0, 0.005, 0.005, 0.01, 0.01, 0.015, 0.015, 0.02], atol=1e-15)


def test_constant_forces_in_simulate() -> None:
    """The weight held up at the centre of mass: with world-aligned axes (re-expressed at every stage) a
    tumbling brick's centre of mass moves in a straight line; a 'local' force fixed in the body does the same
    only while the body does not turn."""
    brick = _robot("brick")
    q0, v0 = _tumbling(brick, 42)
    lift = {"cube": np.array([0.0, 0.0, dyn.total_mass(brick) * G, 0.0, 0.0, 0.0])}
    traj = dyn.simulate(
        brick, q0, v0, None, dt=1e-3, duration=1.0, forces=lift, reference="local_world_aligned"
    )
    c0, cdot0 = dyn.center_of_mass(brick, q0), pin.XYZQUATToSE3(q0).rotation @ v0[:3]
    for t, q in zip(traj.t, traj.q, strict=True):
        np.testing.assert_allclose(
            dyn.center_of_mass(brick, q), c0 + cdot0 * t, rtol=0, atol=3e-11
        )  # 3.2e-12
    cube = _robot("free_cube")
    q0 = cube.random_configuration(np.random.default_rng(43))
    R0 = pin.XYZQUATToSE3(q0).rotation
    v0 = np.r_[R0.T @ np.array([0.3, 0.0, 0.0]), np.zeros(3)]  # translating, not turning
    body_lift = {"cube": np.r_[R0.T @ lift["cube"][:3], np.zeros(3)]}
    traj = dyn.simulate(cube, q0, v0, None, dt=1e-3, duration=1.0, forces=body_lift, reference="local")
    for t, q in zip(traj.t, traj.q, strict=True):
        np.testing.assert_allclose(
            q[:3], q0[:3] + np.array([0.3, 0.0, 0.0]) * t, rtol=0, atol=2e-13
        )  # 1.5e-14


def test_the_acceleration_hook_replaces_aba() -> None:
    """acceleration = ABA(q, q̇, τ − c q̇) (viscous damping in the joints): called with (t, q, q̇, τ) at every
    stage; with semi-implicit Euler it is the same as the controller τ = −c q̇; under RK4 the energy decreases
    monotonically (dE/dt = −c ‖q̇‖²)."""
    robot = _robot("planar_double_pendulum")
    q0, v0 = _pendulum_state(robot, (1.0, -0.5), (0.0, 0.0))
    c = 0.5
    calls: list[tuple[float, np.ndarray]] = []

    def damped(t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        calls.append((t, tau.copy()))
        return dyn.forward_dynamics(robot, q, v, tau - c * v)

    hooked = dyn.simulate(
        robot, q0, v0, None, dt=1e-3, duration=2.0, integrator="semi_implicit_euler", acceleration=damped
    )
    assert len(calls) == 2000 and calls[1][0] == pytest.approx(1e-3)
    assert all(np.all(tau == 0.0) for _, tau in calls)
    controlled = dyn.simulate(
        robot, q0, v0, lambda t, q, v: -c * v, dt=1e-3, duration=2.0, integrator="semi_implicit_euler"
    )
    np.testing.assert_allclose(hooked.q, controlled.q, atol=1e-14)
    np.testing.assert_allclose(hooked.v, controlled.v, atol=1e-14)
    calls.clear()
    traj = dyn.simulate(robot, q0, v0, None, dt=1e-3, duration=5.0, acceleration=damped)
    assert len(calls) == 4 * 5000
    E = _energies(robot, traj)
    assert np.all(np.diff(E) < 1e-12)
    assert E[-1] < E[0] - 1.0


def test_the_acceleration_hook_and_forces_conflict() -> None:
    robot = _robot("free_cube")
    with pytest.raises(InvalidArgument, match="not both"):
        dyn.simulate(
            robot,
            robot.q0,
            np.zeros(6),
            None,
            dt=1e-3,
            duration=0.01,
            forces={"cube": np.zeros(6)},
            acceleration=lambda t, q, v, tau: np.zeros(6),
        )


def test_the_speed_bound_stops_a_divergence_before_overflow() -> None:
    """A stiff PD on the planar 2R arm (Kp = 1e6, dt = 0.05 s) reached |q̇| ≈ 1e26 rad/s in one step without
    overflowing: the speed bound ends it there, and a looser bound lets the same run go further."""
    robot = _robot("planar_2r")
    target = np.array([0.5, -0.5])

    def stiff(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return 1e6 * (target - q) - 1e3 * v

    tight = dyn.simulate(
        robot, np.zeros(2), np.zeros(2), stiff, dt=0.05, duration=1.0, integrator="semi_implicit_euler"
    )
    assert not tight.success and len(tight) == 1 and "max_speed = 10000" in tight.reason
    # the same controller with a fine step is stable and converges
    fine = dyn.simulate(robot, np.zeros(2), np.zeros(2), stiff, dt=1e-5, duration=0.05)
    assert fine.success and np.abs(fine.q[-1] - target).max() < 1e-2
    with pytest.raises(InvalidArgument, match="max_speed"):
        dyn.simulate(robot, np.zeros(2), np.zeros(2), stiff, dt=0.05, duration=1.0, max_speed=0.0)


def test_an_acceleration_hook_that_reuses_its_buffer_is_integrated_right() -> None:
    """RK4 keeps its four stage accelerations: a hook returning the same array each time (as a contact model
    writing into a preallocated buffer would) must give the run of a hook that returns fresh arrays."""
    robot = _robot("planar_double_pendulum")
    q0 = pin.integrate(robot.model, pin.neutral(robot.model), np.array([1.0, 0.5]))
    buffer = np.zeros(robot.nv)

    def reusing(t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        buffer[:] = pin.aba(robot.model, robot.data, q, v, tau)
        return buffer

    plain = dyn.simulate(robot, q0, np.zeros(2), None, dt=1e-3, duration=0.5)
    hooked = dyn.simulate(robot, q0, np.zeros(2), None, dt=1e-3, duration=0.5, acceleration=reusing)
    np.testing.assert_array_equal(hooked.q, plain.q)


def test_time_steps_and_durations_are_keyword_only() -> None:
    """``dt`` and ``duration`` are keyword-only (and required) in simulate and in the one-step integrators: the
    old positional calls raise TypeError instead of silently reading a step as a duration."""
    robot = cached_robot("planar_2r")
    q, zero = robot.q0, np.zeros(robot.nv)
    with pytest.raises(TypeError):
        dyn.simulate(robot, q, zero, None, 1e-3, 0.01)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        dyn.simulate(robot, q, zero, None, 1e-3, duration=0.01)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        dyn.simulate(robot, q, zero, None, duration=0.01)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        dyn.simulate(robot, q, zero, None, dt=1e-3)  # type: ignore[call-arg]
    for step in (dyn.rk4, dyn.semi_implicit_euler):
        with pytest.raises(TypeError):
            step(robot, q, zero, zero, 1e-3)  # type: ignore[call-arg]
        with pytest.raises(TypeError):
            step(robot, q, zero, zero)  # type: ignore[call-arg]
    keyword_only = inspect.Parameter.KEYWORD_ONLY
    params = inspect.signature(dyn.simulate).parameters
    assert list(params)[:4] == ["robot", "q0", "v0", "controller"]
    assert params["dt"].kind == params["duration"].kind == keyword_only
    for step in (dyn.rk4, dyn.semi_implicit_euler):
        assert list(inspect.signature(step).parameters)[:4] == ["robot", "q", "v", "tau"]
        assert inspect.signature(step).parameters["dt"].kind == keyword_only
    traj = dyn.simulate(robot, q, zero, None, dt=1e-3, duration=0.01)
    assert len(traj) == 11 and traj.dt == 1e-3
    np.testing.assert_array_equal(dyn.rk4(robot, q, zero, zero, dt=1e-3)[0], traj.q[1])
