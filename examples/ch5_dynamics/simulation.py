"""Simulating the double pendulum: direct dynamics integrated in time on the manifold (§5.2), with its energy.

What you will see: the double pendulum (two continuous joints: q = (cos θ₁, sin θ₁, cos θ₂, sin θ₂), nq = 4,
nv = 2) released from rest at θ = (120°, −30°) with τ = 0. Nothing dissipates, so E = T + V (§5.1) should
stay at E₀: each run of robokit.dynamics.simulate — q̈ from ABA, then a step on the manifold (q ⊕ Δt q̇ keeps
(cos, sin) on the circle) — is judged by max |E − E₀| over 10 s, for RK4 and semi-implicit Euler at
Δt = 10, 5 and 2 ms, with its wall-clock time. The closed-form equations of the double pendulum
(robokit.textbook.dynamics) give the same τ as RNEA along the way. With a viewer: the RK4 motion, handed to
Viewer.animate as the Trajectory itself.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import dynamics
from robokit.textbook import dynamics as textbook

#: q̈ evaluations (ABA calls) per step of each integrator of robokit.dynamics.simulate.
ABA_CALLS_PER_STEP = {"rk4": 4, "semi_implicit_euler": 1}


def _drift(robot: robokit.Robot, traj: dynamics.Trajectory, E0: float) -> float:
    """max over the samples of |E(q, q̇) − E₀| [J], E = T + V."""
    E = np.array([dynamics.mechanical_energy(robot, q, v) for q, v in zip(traj.q, traj.v, strict=True)])
    return float(np.max(np.abs(E - E0)))


def main() -> None:
    args = parse_args(__doc__)
    robot = robokit.load("planar_double_pendulum")
    q0 = textbook.double_pendulum_configuration(np.deg2rad([120.0, -30.0]))
    v0 = np.zeros(robot.nv)
    E0 = dynamics.mechanical_energy(robot, q0, v0)
    print(f"double pendulum: nq = {robot.nq}, nv = {robot.nv}, released at rest, E₀ = T + V = {E0:.4f} J")

    # §5.2: q̈ = ForwardDynamics(q, q̇, 0) (ABA), integrated for 10 s; E(t) tells how good each run is
    duration = 10.0
    print(f"\n{'integrator':22s} {'Δt [ms]':>8s} {'steps':>6s} {'max |E − E₀| [J]':>17s} {'time [s]':>9s}")
    runs, drift = {}, {}
    for integrator in ("rk4", "semi_implicit_euler"):
        for dt in (0.01, 0.005, 0.002):
            t0 = time.perf_counter()
            traj = dynamics.simulate(robot, q0, v0, None, dt=dt, duration=duration, integrator=integrator)
            seconds = time.perf_counter() - t0
            runs[integrator, dt], drift[integrator, dt] = traj, _drift(robot, traj, E0)
            print(
                f"{integrator:22s} {dt * 1e3:8g} {len(traj) - 1:6d} {drift[integrator, dt]:17.2e} "
                f"{seconds:9.3f}"
            )
    rk4, euler = ("rk4", 0.01), ("semi_implicit_euler", 0.002)
    calls = {key: ABA_CALLS_PER_STEP[key[0]] * (len(runs[key]) - 1) for key in (rk4, euler)}
    print(
        f"about the same work, RK4 at {rk4[1] * 1e3:g} ms ({ABA_CALLS_PER_STEP['rk4']} ABA calls per step: "
        f"{calls[rk4]}) and Euler at {euler[1] * 1e3:g} ms ({calls[euler]}): "
        f"max |E − E₀| = {drift[rk4]:.1e} J against {drift[euler]:.1e} J"
    )
    # chaos: the RK4 runs at 5 ms and 2 ms both keep E, and still part ways
    fine, coarse = runs["rk4", 0.002], runs["rk4", 0.005]
    for t in (1.0, 5.0, 10.0):
        gap = np.abs(
            textbook.double_pendulum_angles(robot, fine.q[round(t / 0.002)])
            - textbook.double_pendulum_angles(robot, coarse.q[round(t / 0.005)])
        ).max()
        print(f"  RK4 at 5 ms vs 2 ms, t = {t:4.1f} s: max |Δθ| = {gap:.1e} rad")
    print("  the gap between two accurate runs grows fast with t (chaos): compare energies, not motions")

    # the closed form of the double pendulum (textbook) at ABA's accelerations: τ = 0 along the motion
    traj = runs["rk4", 0.005]
    params = textbook.double_pendulum_parameters(robot)._asdict()
    worst, samples = 0.0, range(0, len(traj) - 1, 100)
    for k in samples:
        a = dynamics.forward_dynamics(robot, traj.q[k], traj.v[k], traj.tau[k])
        angles = textbook.double_pendulum_angles(robot, traj.q[k])
        tau = textbook.double_pendulum_closed_form(angles, traj.v[k], a, **params)
        worst = max(worst, float(np.max(np.abs(tau - traj.tau[k]))))
    print(
        f"\nclosed-form τ(θ, θ̇, θ̈) at ABA's θ̈, {len(samples)} samples of the RK4 run (where τ = 0): "
        f"max |τ| = {worst:.1e} N·m"
    )
    on_circle = np.abs(np.hypot(traj.q[:, 0::2], traj.q[:, 1::2]) - 1.0).max()
    print(f"q stays on the circles: max |‖(cos θᵢ, sin θᵢ)‖ − 1| = {on_circle:.1e}")
    if args.headless:
        return
    from robokit.viewer import Viewer

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.0, -3.6, 0.4), target=(0.0, 0.0, -0.2))
        viewer.animate(traj)  # a Trajectory plays at its own dt

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
