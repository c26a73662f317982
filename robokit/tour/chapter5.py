"""Tour, Chapter 5 (part 1) — inverse and direct dynamics (§5.1–5.2): RNEA ∘ ABA, and two passive motions
simulated on the manifold, their energy T + V tracked with RK4 and with semi-implicit Euler."""

from __future__ import annotations

import io
import time
from typing import TYPE_CHECKING

import numpy as np

from robokit import dynamics, load
from robokit.dynamics import Trajectory
from robokit.robot import PANDA_FINGERS
from robokit.textbook import dynamics as textbook
from robokit.tour import Chapter, Image, Scene
from robokit.viewer import Viewer

if TYPE_CHECKING:
    from robokit.robot import Robot

HAND = "panda_hand"

#: The double pendulum's release: θ₁ = 120° from the downward vertical, θ₂ = −30° relative to rod 1, at rest.
PENDULUM_ANGLES = np.deg2rad([120.0, -30.0])
PENDULUM_DT, PENDULUM_DURATION = 5e-3, 10.0  # [s]
PANDA_DT, PANDA_DURATION = 1e-3, 3.0  # [s]
#: Time between two frames of the exported animations [s] (the simulations are subsampled to it).
FRAME_DT, FRAME_DT_QUICK = 0.04, 0.1
#: Seeded random (q, q̇, τ) of the Panda's inverse ∘ direct dynamics round trip.
ROUND_TRIP_SAMPLES = 20
#: The double pendulum's tip frame (on rod 2, at its far end).
PENDULUM_TIP = "tip"


def energies(robot: Robot, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(T, V) ``(len(traj),)`` each [J] along a trajectory (§5.1: T = ½ q̇ᵀ M(q) q̇, V = −Σ mₖ gᵀ cₖ(q))."""
    T = np.array([dynamics.kinetic_energy(robot, q, v) for q, v in zip(traj.q, traj.v, strict=True)])
    V = np.array([dynamics.potential_energy(robot, q) for q in traj.q])
    return T, V


def timed_simulation(
    robot: Robot, q0: np.ndarray, dt: float, duration: float, integrator: str
) -> tuple[Trajectory, float]:
    """The passive motion (τ = 0) from rest at ``q0``, and the wall-clock time it took [s]."""
    t0 = time.perf_counter()
    traj = dynamics.simulate(
        robot, q0, np.zeros(robot.nv), None, dt=dt, duration=duration, integrator=integrator
    )
    return traj, time.perf_counter() - t0


def energy_plot(title: str, t: np.ndarray, runs: dict[str, tuple[np.ndarray, np.ndarray]]) -> bytes:
    """A PNG: T, V and E = T + V over time for each run (label → (T, V)), and |E(t) − E(0)| on a log scale."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # the Agg backend, no pyplot, no display
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 6.0), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True)
    styles = ("-", "--", ":")
    for (label, (T, V)), style in zip(runs.items(), styles, strict=False):
        E = T + V
        top.plot(t, T, style, color="tab:red", label=f"T ({label})")
        top.plot(t, V, style, color="tab:blue", label=f"V ({label})")
        top.plot(t, E, style, color="black", label=f"E = T + V ({label})")
        bottom.semilogy(t[1:], np.maximum(np.abs(E[1:] - E[0]), 1e-16), style, label=label)
    top.set_ylabel("energy [J]")
    top.set_title(title)
    top.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    top.grid(alpha=0.3)
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("|E(t) − E(0)| [J]")
    bottom.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    bottom.grid(alpha=0.3, which="both")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def _drift(T: np.ndarray, V: np.ndarray) -> float:
    E = T + V
    return float(np.max(np.abs(E - E[0])))


def _round_trip(robot: Robot, rng: np.random.Generator, samples: int) -> tuple[float, float, float, float]:
    """Max over seeded random (q, q̇, τ) of |τ − RNEA(q, q̇, ABA(q, q̇, τ))|, |M q̈ + nle − τ|, and the
    textbook (numpy RNEA, naive dense solve) against Pinocchio: |Δτ|, |Δq̈|."""
    residual = identity = d_tau = d_acc = 0.0
    for _ in range(samples):
        q = robot.random_configuration(rng)
        v = rng.uniform(-2.0, 2.0, robot.nv)
        tau = rng.uniform(-20.0, 20.0, robot.nv)
        a = dynamics.forward_dynamics(robot, q, v, tau)
        back = dynamics.inverse_dynamics(robot, q, v, a)
        residual = max(residual, float(np.max(np.abs(tau - back))))
        M, nle = dynamics.mass_matrix(robot, q), dynamics.nonlinear_effects(robot, q, v)
        identity = max(identity, float(np.max(np.abs(M @ a + nle - tau))))
        d_tau = max(d_tau, float(np.max(np.abs(textbook.inverse_dynamics(robot, q, v, a) - back))))
        d_acc = max(d_acc, float(np.max(np.abs(textbook.forward_dynamics_naive(robot, q, v, tau) - a))))
    return residual, identity, d_tau, d_acc


def _rods(robot: Robot) -> str:
    """The double pendulum's rods as read from the model: masses ``inertias[i].mass`` [kg] and lengths [m],
    rod 1 from joint 1 to joint 2 (‖¹P₂‖, the placement of joint 2), rod 2 from joint 2 to the tip frame."""
    model = robot.model
    tip = model.frames[robot.frame_id(PENDULUM_TIP)]
    rods = [
        (float(model.inertias[1].mass), float(np.linalg.norm(model.jointPlacements[2].translation))),
        (float(model.inertias[tip.parentJoint].mass), float(np.linalg.norm(tip.placement.translation))),
    ]
    if rods[0] == rods[1]:
        return f"two {rods[0][0]:g} kg, {rods[0][1]:g} m rods"
    return " and ".join(f"a {m:g} kg, {length:g} m rod" for m, length in rods)


def _slides(robot: Robot, joints: tuple[str, ...]) -> str:
    """The travel upper − lower of prismatic joints [cm], from the model's position limits."""
    model = robot.model
    idx = [model.joints[robot.joint_id(j)].idx_q for j in joints]
    travel = {float(model.upperPositionLimit[i] - model.lowerPositionLimit[i]) * 100.0 for i in idx}
    return " and ".join(f"{t:g}" for t in sorted(travel)) + " cm"


def _per_step(seconds: float, traj: Trajectory) -> str:
    per_step = seconds / (len(traj) - 1) * 1e6
    return f"{seconds:.3g} s, {per_step:.0f} µs/step, {traj.duration / seconds:.0f}× real time"


def build(quick: bool = False) -> Chapter:
    frame_dt = FRAME_DT_QUICK if quick else FRAME_DT

    # (a) the double pendulum released from rest at a large angle: chaotic, a hard test of an integrator
    pendulum = load("planar_double_pendulum")
    q_release = textbook.double_pendulum_configuration(PENDULUM_ANGLES)
    runs = {
        name: timed_simulation(pendulum, q_release, PENDULUM_DT, PENDULUM_DURATION, name)
        for name in ("rk4", "semi_implicit_euler")
    }
    pend_TV = {name: energies(pendulum, traj) for name, (traj, _) in runs.items()}
    pend_drift = {name: _drift(*TV) for name, TV in pend_TV.items()}
    rk4_pend, rk4_pend_s = runs["rk4"]
    euler_pend, euler_pend_s = runs["semi_implicit_euler"]
    E0 = dynamics.mechanical_energy(pendulum, q_release, np.zeros(pendulum.nv))

    # (b) the Panda falling under gravity with τ = 0. The fingers are locked: the simulation knows no joint
    # limits, so the two 15 g prismatic fingers, which nothing holds once τ = 0, would be flung out of the
    # hand along their slides (tens of metres within the fall, measured below) and the scene would show
    # that, not the arm. Locking them welds them to the hand (their mass stays in the hand's inertia).
    panda = load("panda", locked_joints=PANDA_FINGERS)
    fall, fall_s = timed_simulation(panda, panda.q0, PANDA_DT, PANDA_DURATION, "rk4")
    fall_euler, _ = timed_simulation(panda, panda.q0, PANDA_DT, PANDA_DURATION, "semi_implicit_euler")
    fall_TV, fall_euler_TV = energies(panda, fall), energies(panda, fall_euler)
    free = load("panda")
    free_fall, _ = timed_simulation(free, free.q0, PANDA_DT, PANDA_DURATION, "rk4")
    finger_cols = [free.model.joints[free.joint_id(j)].idx_q for j in PANDA_FINGERS]
    finger_travel = float(np.max(np.abs(free_fall.q[:, finger_cols])))

    # inverse ∘ direct dynamics on the full Panda (§5.2), fast path and textbook path
    residual, identity, d_tau, d_acc = _round_trip(free, np.random.default_rng(5), ROUND_TRIP_SAMPLES)

    E_pend = {name: T + V for name, (T, V) in pend_TV.items()}
    euler_drift = pend_drift["semi_implicit_euler"]
    lines = [
        f"Inverse ∘ direct dynamics on the Panda (nv = {free.nv}), {ROUND_TRIP_SAMPLES} seeded random "
        "(q, q̇, τ):",
        f"  max |τ − RNEA(q, q̇, ABA(q, q̇, τ))| = {residual:.1e} N·m,  max |M q̈ + nle − τ| = {identity:.1e} N·m",
        "  textbook (numpy RNEA, two passes; naive dense solve of M q̈ = τ − nle) vs Pinocchio:",
        f"    max |Δτ| = {d_tau:.1e} N·m, max |Δq̈| = {d_acc:.1e} rad/s²",
        f"Double pendulum (nq = {pendulum.nq}, nv = {pendulum.nv}: {_rods(pendulum)}) released from rest at "
        f"θ = ({np.rad2deg(PENDULUM_ANGLES[0]):.0f}°, {np.rad2deg(PENDULUM_ANGLES[1]):.0f}°), τ = 0: "
        f"E₀ = {E0:.4f} J",
        f"  RK4 on the manifold, Δt = {PENDULUM_DT * 1e3:g} ms for {PENDULUM_DURATION:g} s "
        f"({len(rk4_pend) - 1} steps, {_per_step(rk4_pend_s, rk4_pend)}):",
        f"    max |E − E₀| = {pend_drift['rk4']:.1e} J; at the end E − E₀ = {E_pend['rk4'][-1] - E0:+.1e} J",
        f"  semi-implicit Euler, same Δt and duration ({_per_step(euler_pend_s, euler_pend)}):",
        f"    max |E − E₀| = {euler_drift:.1e} J ({euler_drift / pend_drift['rk4']:.1e} times RK4's); "
        f"at the end E − E₀ = {E_pend['semi_implicit_euler'][-1] - E0:+.2f} J",
        f"Panda (fingers locked: nq = nv = {panda.nv}, {dynamics.total_mass(panda):.2f} kg) falling from q0 "
        f"with τ = 0, Δt = {PANDA_DT * 1e3:g} ms for {PANDA_DURATION:g} s:",
        f"  RK4 ({len(fall) - 1} steps, {_per_step(fall_s, fall)}): max |E − E₀| = {_drift(*fall_TV):.1e} J; "
        f"semi-implicit Euler: {_drift(*fall_euler_TV):.1e} J",
        f"  V − V₀ down to {np.min(fall_TV[1] - fall_TV[1][0]):.1f} J, T up to {np.max(fall_TV[0]):.1f} J",
        f"  fingers free (nv = {free.nv}): nothing holds them (no joint limits in the simulation), they slide "
        f"up to {finger_travel:.0f} m",
        f"    along their {_slides(free, PANDA_FINGERS)} slides: hence locked. No friction or self-collision "
        "either: the arm swings through itself.",
    ]

    pend_stride = max(1, round(frame_dt / PENDULUM_DT))
    panda_stride = max(1, round(frame_dt / PANDA_DT))

    def pendulum_scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.0, -3.6, 0.4), target=(0.0, 0.0, -0.2))
        viewer.animate(rk4_pend.q[::pend_stride], dt=pend_stride * rk4_pend.dt)

    def panda_scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.3, 1.0, 0.9), target=(0.0, 0.0, 0.3))
        viewer.animate(fall.q[::panda_stride], dt=panda_stride * fall.dt)

    images = [
        Image(
            "ch5_double_pendulum_energy",
            f"Double pendulum released at rest: T, V, E over {PENDULUM_DURATION:g} s, RK4 vs semi-implicit "
            f"Euler at Δt = {PENDULUM_DT * 1e3:g} ms",
            energy_plot(
                "Double pendulum, τ = 0",
                rk4_pend.t,
                {"RK4": pend_TV["rk4"], "semi-implicit Euler": pend_TV["semi_implicit_euler"]},
            ),
        ),
        Image(
            "ch5_panda_energy",
            f"Panda falling with τ = 0: T, V, E over {PANDA_DURATION:g} s, RK4 vs semi-implicit Euler at "
            f"Δt = {PANDA_DT * 1e3:g} ms",
            energy_plot(
                "Panda (fingers locked), τ = 0",
                fall.t,
                {"RK4": fall_TV, "semi-implicit Euler": fall_euler_TV},
            ),
        ),
    ]
    return Chapter(
        "5",
        "Dynamics (part 1): inverse and direct dynamics",
        lines,
        [
            Scene(
                "ch5_double_pendulum",
                f"Double pendulum released from rest, RK4, {PENDULUM_DURATION:g} s",
                pendulum,
                pendulum_scene,
            ),
            Scene(
                "ch5_panda_fall",
                f"Panda falling under gravity, τ = 0, {PANDA_DURATION:g} s",
                panda,
                panda_scene,
            ),
        ],
        images,
    )
