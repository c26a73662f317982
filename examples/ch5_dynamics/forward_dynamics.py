"""Direct dynamics: q̈ = ForwardDynamics(q, q̇, τ, f) by the articulated body algorithm and by the naive
solve of M q̈ = τ − nle; an external force on the hand (§5.2).

What you will see: on the Panda (fingers locked), ABA (Pinocchio, O(n)) against the naive route (form M by
the CRBA, solve the dense system, O(n³)) and robokit's numpy versions of both (robokit.textbook.dynamics).
Then a 30 N push along the world x axis at the hand, given three ways — world axes at the hand's origin
("local_world_aligned"), the same wrench about the world origin ("world": [f; p × f]), or in the hand's own
axes ("local": Rᵀ f) — gives one q̈, the one of ABA with τ + Jᵀ f (the J_cᵀ λ_c term of §5.2). Rough
timings on serial chains of 10 to 160 links show ABA's O(n) against the naive route. With a viewer: the
arm, held against gravity by τ = G(q), pushed sideways by a constant 20 N at the hand.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg import cho_factor, cho_solve

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import dynamics, kinematics
from robokit.dynamics.forces import joint_forces
from robokit.textbook import dynamics as textbook

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
HAND = "panda_hand"


def rough_us(f: Callable[[], Any], n: int) -> float:
    """Mean time of one call of f [µs] over n calls (rough: one pass, time.perf_counter)."""
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n * 1e6


def naive(robot: robokit.Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """q̈ = M⁻¹ (τ − nle) with M from the CRBA and a Cholesky solve (Pinocchio's terms, dense algebra)."""
    M = dynamics.mass_matrix(robot, q)
    return np.asarray(cho_solve(cho_factor(M), tau - dynamics.nonlinear_effects(robot, q, v)))


def main() -> None:
    args = parse_args(__doc__)
    np.set_printoptions(precision=4, suppress=True, linewidth=110)
    robot = robokit.load("panda", locked_joints=FINGERS)
    rng = np.random.default_rng(2)
    q = robot.random_configuration(rng)
    v, tau = rng.uniform(-1.0, 1.0, robot.nv), rng.uniform(-10.0, 10.0, robot.nv)

    # §5.2: q̈ = ForwardDynamics(q, q̇, τ), ABA, and the naive O(n³) route
    a = dynamics.forward_dynamics(robot, q, v, tau)
    print(f"Panda, fingers locked (nv = {robot.nv}); seeded q, q̇, τ")
    print(f"q̈ = ABA(q, q̇, τ) = {a} rad/s²")
    for name, other in (
        ("naive M⁻¹(τ − nle), Pinocchio's M and nle", naive(robot, q, v, tau)),
        ("textbook ABA (numpy, three passes)", textbook.articulated_body(robot, q, v, tau)),
        ("textbook naive (numpy CRBA + Cholesky)", textbook.forward_dynamics(robot, q, v, tau)),
    ):
        print(f"  {name:44s} differs by {np.max(np.abs(other - a)):.1e}")
    back = dynamics.inverse_dynamics(robot, q, v, a)
    print(f"  |τ − RNEA(q, q̇, ABA(q, q̇, τ))|_∞ = {np.max(np.abs(tau - back)):.1e} N·m")

    # §5.2: an external force f on the hand — a push of 30 N along world x, at the hand's origin
    f = np.array([30.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # [f [N]; moment [N·m]]
    hand = kinematics.frame_placement(robot, q, HAND)
    p, R = hand.translation, hand.rotation
    as_world = np.concatenate([f[:3], np.cross(p, f[:3])])  # the same wrench, moment about the world origin
    as_local = np.concatenate([R.T @ f[:3], np.zeros(3)])  # the same force in the hand's axes
    a_f = dynamics.forward_dynamics(robot, q, v, tau, forces={HAND: f}, reference="local_world_aligned")
    J = kinematics.frame_jacobian(robot, q, HAND, "local_world_aligned")
    a_jt = dynamics.forward_dynamics(robot, q, v, tau + J.T @ f)
    print(f"\n30 N along world x at the hand (p = {p} m): q̈ = {a_f} rad/s²")
    print(f"  vs ABA(q, q̇, τ + Jᵀ f), J in world axes at the hand: {np.max(np.abs(a_f - a_jt)):.1e}")
    for reference, wrench in (("world", as_world), ("local", as_local)):
        other = dynamics.forward_dynamics(robot, q, v, tau, forces={HAND: wrench}, reference=reference)
        print(f"  given as reference={reference!r:8s} {wrench}: differs by {np.max(np.abs(other - a_f)):.1e}")
    fext = joint_forces(robot, q, {HAND: f}, "local_world_aligned")  # one force per joint, what pin.aba takes
    a_tb = textbook.forward_dynamics(robot, q, v, tau, fext=fext)
    print(f"  textbook naive with the same joint forces: {np.max(np.abs(a_tb - a_f)):.1e}")
    wrong = dynamics.forward_dynamics(robot, q, v, tau, forces={HAND: f}, reference="world")
    print(
        f"  [f; 0] with reference='world' is a force through the world origin instead: q̈ moves by "
        f"{np.max(np.abs(wrong - a_f)):.2f} rad/s²"
    )

    # O(n) against O(n³): serial chains of n links built in code (rough timings, one process)
    print(f"\n{'rough mean time [µs]':22s} {'ABA':>8s} {'CRBA + nle + Cholesky':>22s}")
    for n in (10, 40, 160):
        chain = robokit.serial_chain(n, rng=0)
        qc = chain.random_configuration(rng)
        vc, tauc = rng.uniform(-0.5, 0.5, n), rng.uniform(-5.0, 5.0, n)
        calls = 4000 // n
        t_aba = rough_us(lambda c=chain, x=qc, y=vc, z=tauc: dynamics.forward_dynamics(c, x, y, z), calls)
        t_naive = rough_us(lambda c=chain, x=qc, y=vc, z=tauc: naive(c, x, y, z), calls)
        print(f"  serial chain, n = {n:<4d} {t_aba:8.1f} {t_naive:22.1f}")
    print("  ABA is O(n); the naive route pays O(n²) for the CRBA and O(n³) for the factorisation (§5.2)")
    if args.headless:
        return
    from robokit.viewer import Viewer

    # τ = G(q) holds the arm against gravity, so the push alone moves it (a world-fixed direction: lwa)
    push = dynamics.simulate(
        robot,
        robot.q0,
        np.zeros(robot.nv),
        lambda t, q, v: dynamics.gravity(robot, q),
        dt=1e-3,
        duration=1.5,
        forces={HAND: [0.0, 20.0, 0.0, 0.0, 0.0, 0.0]},
        reference="local_world_aligned",
    )
    show(lambda: Viewer(robot), lambda viewer: viewer.animate(push.q[::20], dt=20 * push.dt, repetitions=3))


if __name__ == "__main__":
    main()
