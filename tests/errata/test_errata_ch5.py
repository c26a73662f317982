"""The errata of §5, §5.1 and §5.2 (the equations of motion, least action, Gauss's principle, the RNEA and the
ABA): every erratum is confirmed by computation with a seeded generator, the checks are reproducible, the
module's errata are merged into ``robokit.errata.ERRATA``, and the transcriptions and corrections agree with
Pinocchio, scipy or closed forms where they should, so that each erratum measures the notes and not a strawman.
The errata of §5.3–5.6 are tested in ``test_errata_ch5_contacts.py``."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

import robokit
from robokit import errata
from robokit.cli import main
from robokit.errata import chapter3 as ch3
from robokit.errata import chapter5 as ch5
from robokit.errors import InvalidArgument

SEEDS = (0, 7, 20241119)
NOTES = Path(
    os.environ.get("ROBOKIT_NOTES", Path(__file__).resolve().parents[2].parent / "shared" / "course-notes.md")
)


def _random_state(robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    nv = robot.model.nv
    return robot.random_configuration(rng), rng.normal(size=nv), rng.normal(scale=5.0, size=nv)


# -- the table ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("erratum", ch5.ERRATA, ids=[f"{e.section} {e.title}" for e in ch5.ERRATA])
def test_each_chapter5_erratum_is_confirmed(erratum: errata.Erratum, seed: int) -> None:
    printed, corrected = erratum.check(np.random.default_rng(seed))
    assert math.isfinite(printed) and printed > erratum.threshold, (erratum.title, printed)
    assert corrected < erratum.tolerance, (erratum.title, corrected)


def test_chapter5_errata_sections() -> None:
    """The merged table (order, counts, fields, sections in the notes) is checked in test_errata_ch2_ch3.py."""
    assert [e.section for e in ch5.ERRATA] == [
        *("5.1", "5.1", "5.1", "5.2", "5.2"),
    ]
    assert [e.kind for e in ch5.ERRATA] == [
        *("remark", "error", "remark", "error", "error"),
    ]


@pytest.mark.parametrize("erratum", ch5.ERRATA, ids=[f"{e.section} {e.title}" for e in ch5.ERRATA])
def test_each_check_is_deterministic_for_a_seed(erratum: errata.Erratum) -> None:
    first = erratum.check(np.random.default_rng(11))
    np.random.default_rng(99).normal(size=10)  # unrelated draws elsewhere change nothing
    assert json.dumps(first) == json.dumps(erratum.check(np.random.default_rng(11)))


def test_errors_come_out_of_the_data() -> None:
    # printed errors that are constants of the mathematics, whatever the inputs: the density of a serial
    # chain's M (1)
    constant = ("sparse M",)
    for e in ch5.ERRATA:
        runs = [e.check(np.random.default_rng(seed)) for seed in range(3)]
        assert len({c for _, c in runs}) > 1, e.title
        if not any(word in e.title for word in constant):
            assert len({p for p, _ in runs}) > 1, e.title


def test_cli_lists_the_chapter5_errata(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["errata", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    for e in ch5.ERRATA:
        assert e.title in out
    assert "NOT CONFIRMED" not in out


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_quotes_are_in_the_notes() -> None:
    text = re.sub(r"\s+", " ", NOTES.read_text(encoding="utf-8"))
    for quote in (
        "the goal of *inverse dynamics* is to minimize the gap between the position and speed of the "
        "end-effector and the desired trajectory",
        r"$$m_k \ddot{x}_k = f_k \quad (\text{Newton's equation})$$",
        "The equations are written in the body frame of the body k , whose origin coincides with the body's "
        "center of mass.",
        "the actual motion of a system is the one that minimizes a certain quantity, called the *action*",
        "it corresponds to the minimization of the integral of the kinetic-potential energies over time",
        "kinetic metric of least deviation between the actual motion of the robot and the desired motion",
        "the least-action principle states that the actual motion of the robot is the one that minimizes",
        r"$$\min_{\ddot{x}_k, \dot{\omega}_k} \mathcal{D} \quad (5.1.2)$$",
        r"$$M(q)\ddot{q} + C(q, \dot{q}) - F(q) = 0 \quad (5.1.3)$$",
        r"$C(q, \dot{q})$ is the Coriolis matrix, and $F(q)$ is the vector of forces applied to the joints",
        "can also be solved by integrating the equations of motion over time (recursive Newton-Euler "
        "algorithm)",
        "Such improvements come from the structure of the mass matrix, which is often sparse since parts of "
        "the robots are not connected.",
        r"I_k \dot{\omega}_k + \underline{\omega}_k \times I_k \underline{\omega}_k = \tau_k",
    ):
        assert quote in text, quote


def test_inverse_dynamics_of_5_is_withdrawn_and_the_rnea_sentence_is_an_error() -> None:
    # §5's "minimize the gap ... desired trajectory" is task-space inverse dynamics (§5.6): no entry; the §5.2
    # sentence on the RNEA is kept, whole, as an error: integrating the equations of motion over time is
    # forward dynamics, and the RNEA it names integrates nothing
    assert not [e for e in ch5.ERRATA if e.section == "5"]
    assert "the goal of inverse dynamics" in ch5.__doc__ and "§5.6" in ch5.__doc__
    (error,) = [e for e in ch5.ERRATA if "RNEA" in e.title]
    assert error.kind == "error" and error.section == "5.2"
    sentence = "can also be solved by integrating the equations of motion over time (recursive Newton-Euler algorithm)."
    assert sentence in error.printed and error.printed.startswith("Conversely, the inverse dynamics problem")
    assert "integrates nothing" in error.title and "forward dynamics" in error.explanation
    assert "no time integration" in error.metric and not error.hypothesis


def test_equation_of_motion_is_exact_with_c_the_vector_and_is_a_remark() -> None:
    (e,) = [e for e in ch5.ERRATA if "(5.1.3)" in e.title]
    assert e.kind == "remark" and "Coriolis" in e.hypothesis and "τ − G(q)" in e.hypothesis
    assert "F = τ − G(q)" in e.metric  # the corrected reading, exact; F = τ (no gravity) is not measured


def test_newton_body_frame_is_no_erratum() -> None:
    # §5.1 m ẍ = f is right under the reading ẍ = Rᵀp̈: it is listed as checked, not as an erratum
    assert not [e for e in ch5.ERRATA if "Newton" in e.title]
    assert "Newton's equation m_k ẍ_k = f_k" in ch5.__doc__
    assert "ẍ_k = Rᵀp̈" in ch5.__doc__


def test_aba_erratum_cites_the_benchmark_for_the_complexity() -> None:
    (erratum,) = [e for e in ch5.ERRATA if "sparse M" in e.title]
    assert "robokit bench dynamics" in erratum.metric and "not its cost" in erratum.metric


# -- §5.1 Newton-Euler ---------------------------------------------------------------------------------------


def _world_free_body(mass: float, I_body: np.ndarray, f_body: np.ndarray, tau_body: np.ndarray):
    """A free rigid body integrated in the world frame only: m p̈ = R f, dL/dt = R τ (L = R I Rᵀ ω the world
    angular momentum), Ṙ = [ω]× R. State (p, ṗ, R (9), L)."""
    I_inv = np.linalg.inv(I_body)

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        R = y[6:15].reshape(3, 3)
        w = R @ I_inv @ R.T @ y[15:18]
        return np.concatenate([y[3:6], R @ f_body / mass, (pin.skew(w) @ R).ravel(), R @ tau_body])

    return rhs


def test_newton_euler_in_the_body_frame_match_a_world_frame_integration(rng: np.random.Generator) -> None:
    """Both readings of §5.1's ẍ_k against a body integrated in the world frame only (the ground truth):
    Rᵀp̈ = f/m (the printed equation) and v̇ = f/m − ω × v for the body-frame velocity v = Rᵀṗ."""
    for _ in range(5):
        inertia = ch5._random_inertia(rng)
        m, I_body = inertia.mass, inertia.inertia
        R0 = ch5._random_rotation(rng)
        v_b, w_b = rng.normal(size=3), rng.normal(scale=2.0, size=3)
        f_b, tau_b = rng.normal(scale=m, size=3), rng.normal(scale=0.1, size=3)
        y0 = np.concatenate([rng.normal(size=3), R0 @ v_b, R0.ravel(), R0 @ I_body @ w_b])
        rhs = _world_free_body(m, I_body, f_b, tau_b)
        h = 2e-4
        body, world = [], []
        for t_end in (h, -h):
            y = solve_ivp(rhs, (0.0, t_end), y0, rtol=1e-12, atol=1e-13).y[:, -1]
            R = y[6:15].reshape(3, 3)
            body.append((R.T @ y[3:6], np.linalg.solve(I_body, R.T @ y[15:18])))
            world.append(y[3:6])
        v_dot = (body[0][0] - body[1][0]) / (2 * h)  # d/dt of the body-frame velocity, by central differences
        w_dot = (body[0][1] - body[1][1]) / (2 * h)
        p_ddot = R0.T @ (world[0] - world[1]) / (2 * h)  # the world acceleration, in body axes
        scale = np.linalg.norm(f_b) / m + np.linalg.norm(w_b) * np.linalg.norm(v_b)
        assert np.linalg.norm(ch5.newton_equation(m, f_b) - p_ddot) < 1e-5 * scale  # as printed
        assert np.linalg.norm(ch5.body_velocity_rate(m, f_b, v_b, w_b) - v_dot) < 1e-5 * scale
        # the two readings differ by ω × v: the notation is ambiguous, not the law
        assert np.linalg.norm(ch5.newton_equation(m, f_b) - v_dot) > 0.05 * scale
        assert np.linalg.norm(ch5.euler_equation(I_body, w_b, tau_b) - w_dot) < 1e-5 * np.linalg.norm(w_dot)


def test_euler_equation_and_both_newton_readings_match_pinocchio(rng: np.random.Generator) -> None:
    for _ in range(10):
        inertia = ch5._random_inertia(rng)
        model = ch5.free_body_model(inertia)
        data = model.createData()
        quat = rng.normal(size=4)
        q = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat)])
        v, w = rng.normal(size=3), rng.normal(scale=2.0, size=3)
        f, tau = rng.normal(size=3), rng.normal(size=3)
        a = pin.aba(
            model, data, q, np.concatenate([v, w]), np.zeros(6), [pin.Force.Zero(), pin.Force(f, tau)]
        )
        np.testing.assert_allclose(ch5.euler_equation(inertia.inertia, w, tau), a[3:], atol=1e-12)
        # pin.aba's linear part is v̇ (body-frame velocity); the centre of mass's classical acceleration in
        # body axes, Rᵀp̈ = v̇ + ω × v, is the printed ẍ = f/m
        np.testing.assert_allclose(ch5.body_velocity_rate(inertia.mass, f, v, w), a[:3], atol=1e-12)
        np.testing.assert_allclose(ch5.newton_equation(inertia.mass, f), a[:3] + np.cross(w, v), atol=1e-12)
        pin.forwardKinematics(model, data, q, np.concatenate([v, w]), a)
        classical = pin.getClassicalAcceleration(model, data, 1, pin.LOCAL).linear
        np.testing.assert_allclose(ch5.newton_equation(inertia.mass, f), classical, atol=1e-12)
        # the readings agree for a body that does not turn, or turns about its velocity
        for omega in (np.zeros(3), 0.7 * v):
            np.testing.assert_allclose(
                ch5.newton_equation(inertia.mass, f),
                ch5.body_velocity_rate(inertia.mass, f, v, omega),
                atol=1e-14,
            )
        # the lever of the inertia is dropped: the body frame is at the centre of mass
        assert np.allclose(model.inertias[1].lever, 0.0)


# -- §5.1 least action ---------------------------------------------------------------------------------------


def test_oscillator_path_is_the_true_motion_and_its_action_is_the_classical_one(
    rng: np.random.Generator,
) -> None:
    for _ in range(5):
        m, k = rng.uniform(0.5, 2.0), rng.uniform(1.0, 10.0)
        w = math.sqrt(k / m)
        T = (rng.uniform(0.3, 0.9) + rng.choice([0.0, 0.8])) * math.pi / w  # away from T = π/ω₀
        x0, x1 = rng.uniform(-1.0, 1.0, 2)
        path = ch5.oscillator_path(m, k, T, x0, x1)
        ends, speeds = path(np.array([0.0, T]))
        np.testing.assert_allclose(ends, [x0, x1], atol=1e-12)
        sol = solve_ivp(
            lambda _t, y, w2: [y[1], -w2 * y[0]],
            (0.0, T),
            [x0, speeds[0]],
            args=(w * w,),
            rtol=1e-11,
            atol=1e-12,
        )
        assert sol.y[0, -1] == pytest.approx(x1, abs=1e-8)
        # S of the true motion: (m ω₀ / (2 sin ω₀T)) ((x₀² + x₁²) cos ω₀T − 2 x₀ x₁)
        s = m * w / (2 * math.sin(w * T)) * ((x0**2 + x1**2) * math.cos(w * T) - 2 * x0 * x1)
        assert ch5.oscillator_action(m, k, T, path) == pytest.approx(s, rel=1e-11, abs=1e-12)


def test_action_is_a_minimum_before_half_a_period_and_a_saddle_after(rng: np.random.Generator) -> None:
    m, k = 1.3, 4.0
    w = math.sqrt(k / m)
    for factor, is_minimum in ((0.8, True), (1.5, False)):
        T = factor * math.pi / w
        path = ch5.oscillator_path(m, k, T, 0.4, -0.2)
        s = ch5.oscillator_action(m, k, T, path)
        changes = []
        for _ in range(30):
            eta = ch5._sine_perturbation(T, rng.normal(size=5) / np.arange(1, 6))
            changes.append(ch5.oscillator_action(m, k, T, ch5._shifted(path, eta, 0.1)) - s)
        assert (min(changes) > 0) == is_minimum
        # the half-sine changes S by exactly ε²T(mπ²/T² − k)/4, whatever the end points
        half = ch5._sine_perturbation(T, np.array([1.0]))
        change = ch5.oscillator_action(m, k, T, ch5._shifted(path, half, 0.1)) - s
        assert change == pytest.approx(0.01 * T * (m * math.pi**2 / T**2 - k) / 4, rel=1e-10)


# -- §5.1 Gauss's principle ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["double_pendulum", "panda"])
def test_gauss_minimiser_is_the_articulated_body_algorithm(name: str, rng: np.random.Generator) -> None:
    robot = ch5._double_pendulum() if name == "double_pendulum" else ch5._panda()
    model, data = robot.model, robot.model.createData()
    for _ in range(5):
        q, v, tau = _random_state(robot, rng)
        qdd = ch5.corrected_gauss_acceleration(model, data, q, v, tau)
        np.testing.assert_allclose(qdd, pin.aba(model, data, q, v, tau), rtol=1e-9, atol=1e-9)

        # 𝒟(q̈) − τᵀq̈ is smallest there
        def objective(a: np.ndarray, q=q, v=v, tau=tau) -> float:
            x, wd = ch5.body_accelerations(model, data, q, v, a)
            masses, inertias = ch5._world_inertias(model, data)
            xf, wf = ch5.free_accelerations(model, data, q, v)
            return ch5.gauss_deviation(masses, inertias, x, wd, xf, wf) - float(tau @ a)

        best = objective(qdd)
        assert all(objective(qdd + 0.1 * rng.normal(size=model.nv)) > best for _ in range(5))


def test_printed_gauss_minimiser_is_the_unconstrained_minimiser(rng: np.random.Generator) -> None:
    robot = ch5._double_pendulum()
    model, data = robot.model, robot.model.createData()
    q, v, _ = _random_state(robot, rng)
    xf, wf = ch5.free_accelerations(model, data, q, v)
    masses, inertias = ch5._world_inertias(model, data)

    def deviation(z: np.ndarray) -> float:
        x, wd = z[:6].reshape(2, 3), z[6:].reshape(2, 3)
        return ch5.gauss_deviation(masses, inertias, x, wd, xf, wf)

    res = minimize(deviation, rng.normal(size=12), method="BFGS", options={"gtol": 1e-10})
    xp, wp = ch5.printed_gauss_minimiser(model, data, q, v, "free")
    np.testing.assert_allclose(res.x[:6].reshape(2, 3), xp, atol=1e-5)
    np.testing.assert_allclose(res.x[6:].reshape(2, 3), wp, atol=1e-3)  # the rods' small axial inertia
    assert res.fun < 1e-9
    xr, wr = ch5.printed_gauss_minimiser(model, data, q, v, "rest")
    assert not xr.any() and not wr.any()
    with pytest.raises(InvalidArgument, match="reading"):
        ch5.printed_gauss_minimiser(model, data, q, v, "desired")


def test_body_accelerations_match_pinocchio_frames_at_the_centres_of_mass(rng: np.random.Generator) -> None:
    robot = ch5._panda()
    model = pin.Model(robot.model)
    frames = [
        model.addFrame(
            pin.Frame(f"com{j}", j, pin.SE3(np.eye(3), model.inertias[j].lever), pin.FrameType.OP_FRAME)
        )
        for j in ch5._bodies(model)
    ]
    data = model.createData()
    q, v, a = _random_state(robot, rng)
    xdd, wd = ch5.body_accelerations(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    for k, fid in enumerate(frames):
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(xdd[k], acc.linear, atol=1e-10)
        np.testing.assert_allclose(wd[k], acc.angular, atol=1e-10)


def test_free_accelerations_are_those_of_a_free_body(rng: np.random.Generator) -> None:
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "body")
    model.appendBodyToJoint(
        jid, ch5._random_inertia(rng), pin.SE3.Identity()
    )  # centre of mass off the origin
    data = model.createData()
    quat = rng.normal(size=4)
    q = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat)])
    v = rng.normal(size=6)
    a = pin.aba(model, data, q, v, np.zeros(6))
    for got, want in zip(
        ch5.body_accelerations(model, data, q, v, a), ch5.free_accelerations(model, data, q, v), strict=True
    ):
        np.testing.assert_allclose(got, want, atol=1e-10)
    np.testing.assert_allclose(ch5.corrected_gauss_acceleration(model, data, q, v, np.zeros(6)), a, atol=1e-9)


# -- §5.1 (5.1.3) and §5.2 -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["double_pendulum", "panda"])
def test_equation_of_motion_residuals(name: str, rng: np.random.Generator) -> None:
    robot = ch5._double_pendulum() if name == "double_pendulum" else ch5._panda()
    model, data = robot.model, robot.model.createData()
    for _ in range(5):
        q, v, tau = _random_state(robot, rng)
        a = pin.aba(model, data, q, v, tau)
        G = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(
            ch5.corrected_equation_of_motion_residual(model, data, q, v, a, tau), 0, atol=1e-9
        )
        # the printed form with F = τ misses exactly −G; it is right once F = τ − G(q)
        np.testing.assert_allclose(
            ch5.printed_equation_of_motion_residual(model, data, q, v, a, tau), -G, atol=1e-9
        )
        np.testing.assert_allclose(
            ch5.printed_equation_of_motion_residual(model, data, q, v, a, tau - G), 0, atol=1e-9
        )
        assert np.linalg.norm(G) > 1.0


def test_equation_with_contact_forces_is_right_with_C_the_vector(rng: np.random.Generator) -> None:
    # §5.2, checked correct: M q̈ + C(q, q̇)q̇ + G = τ + J_cᵀλ_c, for a force λ_c on the hand's joint
    robot = ch5._panda()
    model, data = robot.model, robot.model.createData()
    joint = model.frames[robot.frame_id("panda_hand")].parentJoint
    for _ in range(5):
        q, v, tau = _random_state(robot, rng)
        lam = rng.normal(scale=10.0, size=6)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[joint] = pin.Force(lam)
        a = pin.aba(model, data, q, v, tau, fext)
        Jc = pin.computeJointJacobian(model, data, q, joint)  # LOCAL: the frame λ_c is expressed in
        lhs = (
            pin.crba(model, data, q) @ a
            + pin.computeCoriolisMatrix(model, data, q, v) @ v
            + pin.computeGeneralizedGravity(model, data, q)
        )
        np.testing.assert_allclose(lhs, tau + Jc.T @ lam, atol=1e-9)
        np.testing.assert_allclose(pin.rnea(model, data, q, v, a, fext), tau, atol=1e-9)


def test_contact_jacobian_is_sparse_on_a_tree() -> None:
    # §5.2, checked correct: a foot's Jacobian has zero columns for every joint that does not support it
    robot = ch3._robot("talos")
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id("left_sole_link")
    J = pin.computeFrameJacobian(model, data, robot.q0, fid, pin.LOCAL)
    supporting = {j for j in model.supports[model.frames[fid].parentJoint] if j > 0}
    for j in range(1, model.njoints):
        cols = J[:, model.joints[j].idx_v : model.joints[j].idx_v + model.joints[j].nv]
        assert cols.any() if j in supporting else not cols.any(), model.names[j]
    assert np.mean(np.abs(J).max(axis=0) > 0) < 0.4  # 6 + 6 of 38 columns
    # and Talos's M has branch-induced zeros (separate limbs), a serial chain's none
    assert ch5.mass_matrix_density(pin.crba(model, data, robot.q0)) < 0.6
    chain = robokit.serial_chain(8, axes="random", rng=1)
    assert ch5.mass_matrix_density(pin.crba(chain.model, chain.data, np.zeros(8))) == 1.0


# -- §5.2 the RNEA at one instant --------------------------------------------------------------------------


def test_rnea_reads_one_instant_while_a_time_integral_depends_on_the_past(rng: np.random.Generator) -> None:
    (e,) = [e for e in ch5.ERRATA if "RNEA" in e.title]
    printed, corrected = e.check(rng)
    assert printed > e.threshold and corrected < e.tolerance
    # the RNEA at one instant is M q̈ + C q̇ + G, nothing integrated
    robot = ch5._panda()
    model, data = robot.model, robot.model.createData()
    q, v, tau = _random_state(robot, rng)
    a = pin.aba(model, data, q, v, tau)
    M = pin.crba(model, data, q)
    np.testing.assert_allclose(
        pin.rnea(model, data, q, v, a), M @ a + pin.nonLinearEffects(model, data, q, v), atol=1e-9
    )


# -- §5.2 the articulated-body algorithm ---------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 5, 17])
def test_serial_chains_with_random_axes_have_a_full_mass_matrix(n: int, rng: np.random.Generator) -> None:
    chain = robokit.serial_chain(n, axes="random", rng=rng)
    M = pin.crba(chain.model, chain.data, chain.random_configuration(rng))
    assert ch5.mass_matrix_density(M) == 1.0


def test_mass_matrix_density() -> None:
    assert ch5.mass_matrix_density(np.eye(4)) == 0.25
    assert ch5.mass_matrix_density(np.ones((3, 3))) == 1.0
    assert ch5.mass_matrix_density(np.diag([1.0, 1e-14])) == 0.25
