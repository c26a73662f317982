"""Direct dynamics: q̈ = ForwardDynamics(q, q̇, τ, f) by the articulated body algorithm and by the naive
solve of M q̈ = τ − nle; an external force on the hand (§5.2).

What you will see: on the Panda (fingers locked), ABA (Pinocchio, O(n)) against the naive route (form M by
the CRBA, solve the dense system, O(n³)) and robokit's numpy versions of both (robokit.textbook.dynamics).
Then a 30 N push along the world x axis at the hand, given three ways — world axes at the hand's origin
("local_world_aligned"), the same wrench about the world origin ("world": [f; p × f]), or in the hand's own
axes ("local": Rᵀ f) — gives one q̈, the one of ABA with τ + Jᵀ f (the J_cᵀ λ_c term of §5.2). Then
timings on serial chains of 10, 40 and 160 links (BLAS on one thread, medians over interleaved rounds): the
measured time ratios and the slope k of t ∝ nᵏ fitted to them, for ABA and the naive route. With a viewer:
the arm, held against gravity by τ = G(q), pushed sideways by a constant 20 N at the hand.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import dynamics, kinematics
from robokit.bench.dynamics import SIZES as BENCH_SIZES
from robokit.bench.timing import Timing, compare, ratio
from robokit.textbook import dynamics as textbook

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
HAND = "panda_hand"
#: Lengths n of the serial chains timed (each ×4 the previous one).
CHAIN_SIZES = (10, 40, 160)
#: Rounds of the side-by-side timing (robokit.bench.timing.compare): each reported time is a median over them.
ROUNDS = 11


def naive(robot: robokit.Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """q̈ = M⁻¹ (τ − nle) with M from the CRBA and a Cholesky solve (Pinocchio's terms, dense algebra)."""
    M = dynamics.mass_matrix(robot, q)
    return np.asarray(cho_solve(cho_factor(M), tau - dynamics.nonlinear_effects(robot, q, v)))


def chain_timings(rng: np.random.Generator) -> dict[int, dict[str, Timing]]:
    """n → {"aba", "naive"} → Timing of q̈ on a seeded serial chain of n revolute links, for n in CHAIN_SIZES.

    The BLAS/LAPACK thread pools are held to one thread: with several, the dense solve's time is mostly the
    threads' start-up and contention on a shared machine (four runs at n = 160 once gave 0.5 to 55 ms)."""
    timings: dict[int, dict[str, Timing]] = {}
    with threadpool_limits(limits=1):
        for n in CHAIN_SIZES:
            chain = robokit.serial_chain(n, rng=0)
            q = chain.random_configuration(rng)
            v, tau = rng.uniform(-0.5, 0.5, n), rng.uniform(-5.0, 5.0, n)
            timings[n] = compare(
                {
                    "aba": functools.partial(dynamics.forward_dynamics, chain, q, v, tau),
                    "naive": functools.partial(naive, chain, q, v, tau),
                },
                rounds=ROUNDS,
            )
    return timings


def fitted_slope(n: tuple[int, ...], seconds: np.ndarray) -> float:
    """k of t ∝ nᵏ: least-squares slope of log t against log n."""
    return float(np.polyfit(np.log(n), np.log(seconds), 1)[0])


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
        ("textbook ABA (numpy, three passes)", textbook.forward_dynamics(robot, q, v, tau)),
        ("textbook naive (numpy CRBA + Cholesky)", textbook.forward_dynamics_naive(robot, q, v, tau)),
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
    a_tb = textbook.forward_dynamics(robot, q, v, tau, forces={HAND: f}, reference="local_world_aligned")
    print(f"  textbook ABA, the same call:               {np.max(np.abs(a_tb - a_f)):.1e}")
    wrong = dynamics.forward_dynamics(robot, q, v, tau, forces={HAND: f}, reference="world")
    print(
        f"  [f; 0] with reference='world' is a force through the world origin instead: q̈ moves by "
        f"{np.max(np.abs(wrong - a_f)):.2f} rad/s²"
    )

    # ABA's O(n) against the naive route's O(n²) CRBA + O(n³) factorisation (§5.2), measured on serial chains
    timings = chain_timings(rng)
    print(f"\nserial chains, BLAS on 1 thread, median of {ROUNDS} rounds [µs]:")
    print(f"  {'n':>5s} {'ABA':>9s} {'CRBA + nle + Cholesky':>22s} {'naive / ABA':>12s}")
    for n, t in timings.items():
        paired = ratio(t["naive"], t["aba"])
        print(f"  {n:5d} {t['aba'].median_s * 1e6:9.1f} {t['naive'].median_s * 1e6:22.1f} {paired:12.1f}")
    step = CHAIN_SIZES[1] / CHAIN_SIZES[0]  # n grows by this factor from one size to the next
    print(
        f"  time ratio per n × {step:g} (its local slope log ratio / log {step:g}), "
        "and k of t ∝ nᵏ fitted to all:"
    )
    steepest = 0.0
    for impl, label in (("aba", "ABA"), ("naive", "naive")):
        seconds = np.array([timings[n][impl].median_s for n in CHAIN_SIZES])
        growth = seconds[1:] / seconds[:-1]
        local = np.log(growth) / np.log(step)
        steps = ", ".join(f"×{g:.1f} (k = {k:.2f})" for g, k in zip(growth, local, strict=True))
        print(f"    {label:6s} {steps}; fitted k = {fitted_slope(CHAIN_SIZES, seconds):.2f}")
        if impl == "naive":
            steepest = float(local.max())
    print(
        f"  O(n) would give k = 1 (×{step:g}), O(n²) k = 2 (×{step**2:g}), O(n³) k = 3 (×{step**3:g}). "
        f"The naive route's steepest step is k = {steepest:.2f}:"
    )
    print(
        "  at these sizes LAPACK's O(n³) factorisation is still hidden; `robokit bench dynamics` measures "
        "the scaling properly"
    )
    print(f"  (each part alone, n up to {max(BENCH_SIZES)}) and writes the log-log plot.")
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
