"""Inverse dynamics of the Panda: τ = RNEA(q, q̇, q̈), the mass matrix M(q) and nle = C q̇ + G (§5.1, §5.2).

What you will see: at a seeded state (q, q̇, q̈) of the Panda (fingers locked, nv = 7), the torque of the
recursive Newton–Euler algorithm, RNEA (Pinocchio, O(n)), against robokit's numpy version of its two passes
(robokit.textbook.dynamics); the mass matrix M(q) of the CRBA, symmetric positive definite; the identities
of the equation of motion (§5.2) M q̈ + nle = τ, C q̇ + G = nle, G = RNEA(q, 0, 0), T = ½ q̇ᵀ M q̇, and
Ṁ − 2C skew-symmetric (Ṁ by central differences along q̇). Last, inverse dynamics as control: the torques
τ(t) = RNEA(q_d, q̇_d, q̈_d) of a desired swing fed open loop to the simulator (ABA, RK4) drift away from it,
while the computed torque RNEA(q, q̇, q̈_d + Kd ė + Kp e), at the measured state, tracks it. With a viewer:
the tracked swing.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import dynamics
from robokit.textbook import dynamics as textbook

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def rough_us(f: Callable[[], Any], n: int) -> float:
    """Mean time of one call of f [µs] over n calls (rough: one pass, time.perf_counter)."""
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n * 1e6


def main() -> None:
    args = parse_args(__doc__)
    np.set_printoptions(precision=3, suppress=True, linewidth=110)
    robot = robokit.load("panda", locked_joints=FINGERS)
    rng = np.random.default_rng(1)
    q = robot.random_configuration(rng)
    v, a = rng.uniform(-1.0, 1.0, robot.nv), rng.uniform(-2.0, 2.0, robot.nv)

    # §5.2: τ = InverseDynamics(q, q̇, q̈) by RNEA, two passes on the Newton–Euler equations of §5.1
    tau = dynamics.inverse_dynamics(robot, q, v, a)
    tau_tb = textbook.inverse_dynamics(robot, q, v, a)
    print(f"Panda, fingers locked (nv = {robot.nv}); seeded q, q̇, q̈")
    print(f"τ = RNEA(q, q̇, q̈) = {tau} N·m")
    print(f"  textbook RNEA (numpy, two passes) differs by {np.max(np.abs(tau - tau_tb)):.1e} N·m")

    # §5.2: M(q) (CRBA) and the nonlinear effects nle = C(q, q̇) q̇ + G(q) = RNEA(q, q̇, 0)
    M, nle = dynamics.mass_matrix(robot, q), dynamics.nonlinear_effects(robot, q, v)
    C, G = dynamics.coriolis_matrix(robot, q, v), dynamics.gravity(robot, q)
    eig = np.linalg.eigvalsh(M)
    print(
        f"\nM(q) (CRBA), {M.shape}: symmetric to {np.max(np.abs(M - M.T)):.0e}, eigenvalues in "
        f"[{eig[0]:.4f}, {eig[-1]:.3f}] kg·m² (positive definite)"
    )
    print(f"  textbook CRBA differs by {np.max(np.abs(M - textbook.mass_matrix(robot, q))):.1e}")
    print(
        f"  |M q̈ + nle − τ|_∞ = {np.max(np.abs(M @ a + nle - tau)):.1e} N·m   (the equation of motion, §5.2)"
    )
    print(f"  |C q̇ + G − nle|_∞ = {np.max(np.abs(C @ v + G - nle)):.1e} N·m")
    zero = np.zeros(robot.nv)
    print(
        f"  |G − RNEA(q, 0, 0)|_∞ = "
        f"{np.max(np.abs(G - dynamics.inverse_dynamics(robot, q, zero, zero))):.1e} N·m"
    )
    T = dynamics.kinetic_energy(robot, q, v)
    print(f"  T = {T:.4f} J, ½ q̇ᵀ M q̇ = {0.5 * v @ M @ v:.4f} J")
    eps = 1e-6
    Mdot = (
        dynamics.mass_matrix(robot, pin.integrate(robot.model, q, eps * v))
        - dynamics.mass_matrix(robot, pin.integrate(robot.model, q, -eps * v))
    ) / (2 * eps)
    N = Mdot - 2 * C
    print(
        f"  Ṁ − 2C skew-symmetric: |N + Nᵀ|_∞ = {np.max(np.abs(N + N.T)):.1e} "
        f"(|N|_∞ = {np.max(np.abs(N)):.2f})"
    )

    us_fast = rough_us(lambda: dynamics.inverse_dynamics(robot, q, v, a), 2000)
    us_tb = rough_us(lambda: textbook.inverse_dynamics(robot, q, v, a), 100)
    print(
        f"\nrough mean time of one RNEA: Pinocchio {us_fast:.1f} µs, textbook {us_tb:.0f} µs "
        f"({us_tb / us_fast:.0f}× slower: Python loops over the joints)"
    )

    # inverse dynamics as control: τ(t) of a desired swing, played open loop through the simulator (§5.2)
    amplitude, omega = np.linspace(0.3, 0.6, robot.nv), 2.0 * np.pi / 2.0  # [rad], [rad/s]

    def desired(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, c = np.sin(omega * t), np.cos(omega * t)
        return robot.q0 + amplitude * s, amplitude * omega * c, -amplitude * omega**2 * s

    def feedforward(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return dynamics.inverse_dynamics(robot, *desired(t))

    def computed_torque(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """RNEA at the measured (q, q̇) with q̈_d corrected by a PD on the error: q̈ = q̈_d + Kd ė + Kp e."""
        qd, vd, ad = desired(t)
        e = pin.difference(robot.model, q, qd)
        return dynamics.inverse_dynamics(robot, q, v, ad + 20.0 * (vd - v) + 100.0 * e)

    q_start, v_start, _ = desired(0.0)
    print(
        "\nτ(t) of a 2 s swing of every joint (inverse dynamics as control), through ABA + RK4 (Δt = 1 ms):"
    )
    runs = {
        name: dynamics.simulate(robot, q_start, v_start, controller, dt=1e-3, duration=2.0)
        for name, controller in (
            ("open loop, τ = RNEA(q_d, q̇_d, q̈_d)", feedforward),
            ("computed torque", computed_torque),
        )
    }
    for name, traj in runs.items():
        err = np.array([np.max(np.abs(qk - desired(tk)[0])) for tk, qk in zip(traj.t, traj.q, strict=True)])
        print(
            f"  {name:38s} max |q − q_d|: {err[traj.t <= 0.5].max():.1e} rad over 0.5 s, "
            f"{err.max():.1e} rad over 2 s"
        )
    print(
        "  open loop, the small error of holding τ over each step is amplified along the swing; the feedback "
        "of the computed torque keeps it small"
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    tracked = runs["computed torque"]
    show(
        lambda: Viewer(robot),
        lambda viewer: viewer.animate(tracked.q[::20], dt=20 * tracked.dt, repetitions=3),
    )


if __name__ == "__main__":
    main()
