"""A cube dropped on the floor under soft and rigid contact (§5.3–5.5): the springs' penetration and time step,
the rigid contacts' forces, and the relaxed problem in between.

What you will see: the 1 kg, 0.1 m cube dropped from 15 cm (μ = 0.5), simulated for 0.5 s at Δt = 2 ms by
robokit.simulation.Simulator under the soft spring–damper λ_n = max(−k p − b ṗ, 0) of (5.3.1) at three
stiffnesses, under the rigid NCP of §5.5.1 (Pinocchio's PGS), and under the relaxed problem of §5.5.2: the
deepest penetration, the depth at the end against the springs' static sink m g / 4k, whether the cube has come
to rest, and the energy lost. Then each stiffness against its largest stable step (contact.largest_stable_step,
§5.3's warning that the equation is stiff): the stiffest spring is beyond it at this Δt, and its cube never
rests, it chatters. Then the cube at rest on its four bottom corners: Delassus' matrix G_c (12 × 12, rank 6:
the corners are redundant), dense and by the constraint Cholesky (§5.4.3); the bilateral solve (§5.4) by its
five routes, each corner carrying m g / 4; and the impact at touchdown (contact.impact), inelastic and with
restitution 0.5. With a viewer: the soft, rigid and relaxed drops one after the other, the contact forces as
arrows.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit import contact, dynamics
from robokit.simulation import SimulationResult, Simulator, scenes

SIZE, MASS, MU, G = 0.1, 1.0, 0.5, 9.81
HEIGHT = 0.2  # the centre's height at release [m]: the bottom face 15 cm above the floor
DT, DURATION = 2e-3, 0.5  # [s]
#: k [N/m] (the last one beyond the largest stable step at DT), b [N·s/m] (the tangential damping is the same)
STIFFNESSES, DAMPING = (2e3, 2e4, 2e5), 100.0
LAST = 0.1  # the window at the end of the run where the cube should be at rest [s]
REGULARIZATION = 1e-3  # the relaxed model's R [s/kg]


def lowest_corner(q: np.ndarray) -> np.ndarray:
    """The height of the cube's lowest corner above the floor at each configuration (T, 7) [m]."""
    corners = 0.5 * SIZE * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    heights = []
    for x in q:
        R = pin.Quaternion(x[6], x[3], x[4], x[5]).toRotationMatrix()
        heights.append(float(np.min(x[2] + corners @ R[2])))
    return np.array(heights)


def corners() -> list[contact.Contact]:
    h = 0.5 * SIZE
    return [
        contact.Contact("box_0_link", pin.SE3(np.eye(3), np.array([x * h, y * h, -h])), mu=MU, name=f"c{i}")
        for i, (x, y) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1)))
    ]


def main() -> None:
    args = parse_args(__doc__)
    robot, q0, v0 = scenes.cube_drop(height=HEIGHT, size=SIZE, mass=MASS, mu=MU)
    E0 = dynamics.mechanical_energy(robot, q0, v0)
    runs: dict[str, SimulationResult] = {}
    for k in STIFFNESSES:
        runs[f"soft k = {k:.0e} N/m"] = Simulator(
            robot, dt=DT, model="soft", stiffness=k, damping=DAMPING
        ).run(q0, v0, DURATION)
    runs["rigid NCP (PGS)"] = Simulator(robot, dt=DT).run(q0, v0, DURATION)
    runs[f"relaxed R = {REGULARIZATION:g}"] = Simulator(
        robot, dt=DT, model="relaxed", solver="pyramid", regularization=REGULARIZATION
    ).run(q0, v0, DURATION)

    print(
        f"A {MASS:g} kg, {SIZE:g} m cube dropped from {(HEIGHT - SIZE / 2) * 100:g} cm, Δt = {DT * 1e3:g} ms"
    )
    print(
        f"  {'model':22s} {'max depth':>10s} {'at the end':>11s} {'m g / 4k':>9s}   {f'max |ż| in the last {LAST:g} s':>25s}"
        f" {'E lost':>8s} {'µs/step':>8s}"
    )
    for label, r in runs.items():
        h = lowest_corner(r.q)
        E = dynamics.mechanical_energy(robot, r.q[-1], r.v[-1])
        k = r.model == "soft" and float(label.split("= ")[1].split()[0])
        sink = f"{MASS * G / (4 * k) * 1e3:6.3f} mm" if k else "        —"
        moving = float(np.max(np.abs(r.v[r.t >= r.t[-1] - LAST, 2])))
        print(
            f"  {label:22s} {max(-h.min(), 0.0) * 1e3:7.3f} mm {max(-h[-1], 0.0) * 1e3:8.3f} mm {sink}   "
            f"{moving:21.2e} m/s {E0 - E:6.3f} J {np.median(r.time_s) * 1e6:8.0f}"
        )

    # §5.3: the largest stable step shrinks like k^(−1/2); beyond it the soft simulation blows up
    rest = q0.copy()
    rest[2] = SIZE / 2
    anchored = [
        contact.Contact(
            c.frame, c.placement, mu=MU, anchor=pin.SE3(np.eye(3), c.placement.translation * [1, 1, 0])
        )
        for c in corners()
    ]
    print(
        f"\nlargest stable step of semi-implicit Euler (b = {DAMPING:g} N·s/m) against Δt = {DT * 1e3:g} ms:"
    )
    for k in STIFFNESSES:
        bound = contact.largest_stable_step(robot, rest, anchored, stiffness=k, damping=DAMPING)
        verdict = (
            "stable" if bound.dt > DT else "UNSTABLE: the contact chatters instead of resting (the table)"
        )
        print(
            f"  k = {k:.0e} N/m: ω = {bound.omega:7.1f} rad/s, ζ = {bound.damping_ratio:.3f}, "
            f"dt < {bound.dt * 1e3:.3f} ms — {verdict}"
        )

    # §5.4: the cube at rest on its four bottom corners
    feet = corners()
    zero = np.zeros(robot.nv)
    dense = contact.delassus(robot, rest, feet, method="dense")
    chol = contact.delassus(robot, rest, feet, method="cholesky")
    J = contact.jacobian(robot, rest, feet)
    print(
        f"\nat rest on its 4 corners: G_c {dense.shape}, rank {contact.contact_rank(J)} (6 dof: redundant); "
        f"dense vs constraint Cholesky: max |ΔG| = {np.max(np.abs(dense - chol)):.1e}"
    )
    for method in contact.BILATERAL_METHODS:
        sol = contact.bilateral(robot, rest, zero, zero, feet, method=method)
        normals = ", ".join(f"{sol.force(i)[2]:.4f}" for i in range(len(feet)))
        assert sol.acceleration is not None
        print(
            f"  bilateral {method:10s}: λ_n = {normals} N, |q̈| = {np.max(np.abs(sol.acceleration)):.1e}, "
            f"{'converged' if sol.converged else sol.reason} ({sol.iterations} it.), redundant {sol.redundant}"
        )
    print(f"  (m g / 4 = {MASS * G / 4:.4f} N: the minimum-norm split of the weight)")

    # §5.5.1: the impact at touchdown, the velocity jump v⁺ = q̇ + M⁻¹J_cᵀp
    fall = np.zeros(robot.nv)
    fall[0], fall[2] = 0.5, -np.sqrt(2 * G * (HEIGHT - SIZE / 2))
    print(f"\nthe impact at touchdown, q̇⁻ = ({fall[0]:g}, 0, {fall[2]:.3f}) m/s:")
    for e in (0.0, 0.5):
        hit = contact.impact(robot, rest, fall, feet, restitution=e)
        assert hit.velocity is not None
        p = sum(hit.force(i)[2] for i in range(len(feet)))
        print(
            f"  restitution {e:g}: q̇⁺ = ({hit.velocity[0]:.3f}, {hit.velocity[1]:.3f}, {hit.velocity[2]:.3f}) m/s, "
            f"normal impulse {p:.3f} N·s (m Δv_z = {MASS * (hit.velocity[2] - fall[2]):.3f}), friction slowed "
            f"x by {fall[0] - hit.velocity[0]:.3f} m/s (≤ μ Δv_z = {MU * (hit.velocity[2] - fall[2]):.3f})"
        )
    if args.headless:
        return
    from robokit.viewer import Viewer

    stride = 10
    order = [next(iter(runs)), "rigid NCP (PGS)", f"relaxed R = {REGULARIZATION:g}"]
    qs, arrows = [], []
    for label in order:
        r = runs[label]
        for i in range(0, len(r.q), stride):
            qs.append(r.q[i])
            c = r.contacts[min(i, len(r.contacts) - 1)]
            arrows.append(np.hstack([c.point, c.world_forces()]) if c.names else np.zeros((0, 6)))

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.5, -0.6, 0.3), target=(0.0, 0.0, 0.05))
        viewer.animate(np.array(qs), dt=stride * DT, arrows=arrows, arrow_scale=0.02, repetitions=3)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
