"""Solo-12 standing on its four feet under the inverse-dynamics QP of §5.6, closed loop, its base swaying.

What you will see: first one solve of contact.inverse_dynamics_qp at the standing posture, at rest: the QP in
(q̈, τ, λ_c) keeps the centre of mass and the base where they are subject to the equation of motion
M q̈ + C q̇ + G = Sᵀτ + J_cᵀλ_c (the base unactuated), the four feet held (J_c q̈ + γ_c = 0) and each foot's force
in its friction pyramid: the feet carry m g between them, the base gets no torque, and the residuals certify it.
Then the closed loop: contact.InverseDynamics as the controller of robokit.simulation.Simulator (the NCP of
§5.5.1 at the velocity level, the feet's spheres on the floor), the centre of mass asked to sway sideways
c*(t) = c₀ + A sin(ωt) e_y with the error law (5.6.2), ë = a* − K_p e − K_v ė: starting at rest on a target that
already moves, the error settles within a period, then stays small; the feet's normal forces shift from one side
to the other, their sum stays m g, and friction stays inside the cone. With a viewer: the swaying robot with its
foot forces as arrows.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit import contact
from robokit.ik.configuration import Configuration
from robokit.ik.tasks import ComTask, OrientationTask, PostureTask
from robokit.simulation import Simulator, scenes

MU, G = 0.8, 9.81
FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
AMPLITUDE, PERIOD = 0.03, 1.0  # the sway [m], [s]
KP = 100.0  # K_p [1/s²] of the CoM and base tasks (K_v = 2√K_p: critically damped)
DT, DURATION = 5e-3, 2.0  # [s]


def tasks(c0: np.ndarray, q0: np.ndarray, t: float) -> list[contact.AccelerationTask]:
    """The centre of mass on c*(t) (its velocity as the feed-forward, its acceleration as a*), the base level,
    and the joints near the standing posture with a small weight (what the first two leave free)."""
    w = 2.0 * math.pi / PERIOD
    e_y = np.array([0.0, 1.0, 0.0])
    com = ComTask(
        c0 + AMPLITUDE * math.sin(w * t) * e_y, gain=1.0, velocity=AMPLITUDE * w * math.cos(w * t) * e_y
    )
    joints = np.concatenate([np.zeros(6), np.ones(len(q0) - 7)])  # no posture on the floating base
    return [
        contact.AccelerationTask(com, kp=KP, acceleration=-AMPLITUDE * w * w * math.sin(w * t) * e_y),
        contact.AccelerationTask(OrientationTask(np.eye(3), "base_link", gain=1.0), kp=KP),
        contact.AccelerationTask(PostureTask(q0, gain=1.0, weights=joints), kp=10.0, weight=1e-4),
    ]


def main() -> None:
    args = parse_args(__doc__)
    robot, q0, v0 = scenes.solo12_standing(mu=MU)
    feet = [contact.Contact(f, mu=MU, name=f) for f in FEET]
    c0 = Configuration(robot, q0).com().copy()
    mg = sum(inertia.mass for inertia in robot.model.inertias) * G

    # §5.6: one QP at rest, the CoM held where it is
    hold = [
        contact.AccelerationTask(ComTask(c0, gain=1.0), kp=KP),
        contact.AccelerationTask(OrientationTask(np.eye(3), "base_link", gain=1.0), kp=KP),
    ]
    sol = contact.inverse_dynamics_qp(robot, q0, v0, hold, feet, torque_limits="model")
    normals = [float(sol.force(i)[2]) for i in range(len(feet))]
    print(
        f"Solo-12 (nq = {robot.nq}, nv = {robot.nv}) standing, m g = {mg:.3f} N; one QP at rest: {sol.reason}"
    )
    print(f"  foot normal forces {', '.join(f'{f:.3f}' for f in normals)} N, sum {sum(normals):.3f} N")
    print(
        f"  τ on the base {np.max(np.abs(sol.torque[:6])):.1e} (unactuated), joint torques up to "
        f"{np.max(np.abs(sol.torque[6:])):.3f} N·m; |q̈| ≤ {np.max(np.abs(sol.acceleration)):.1e}"
    )
    r = sol.residuals
    print(
        f"  residuals: equation of motion {r.dynamics:.1e} N·m, held feet {r.constraint:.1e} m/s², cone {r.cone:.1e} N;"
        f" {sol.iterations} ProxSuite iterations, {sol.time_s * 1e3:.2f} ms"
    )

    # closed loop: the QP as the simulator's controller, the target moving
    controller = contact.InverseDynamics(robot, tasks(c0, q0, 0.0), feet, schedule=lambda t: tasks(c0, q0, t))
    solves: list[float] = []

    def timed(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = controller(t, q, v)
        solves.append(controller.last.time_s if controller.last else 0.0)
        return tau

    result = Simulator(robot, dt=DT).run(q0, v0, DURATION, controller=timed)
    com = np.array([Configuration(robot, q).com() for q in result.q])
    target = c0[1] + AMPLITUDE * np.sin(2.0 * math.pi / PERIOD * result.t)
    error = np.abs(com[:, 1] - target)
    settled = result.t >= PERIOD
    forces = np.array([c.forces for c in result.contacts])  # (steps, 4 feet, 3)
    total = forces[:, :, 2].sum(axis=1)
    ratio = np.hypot(forces[:, :, 0], forces[:, :, 1]) / forces[:, :, 2]
    print(
        f"\nclosed loop, Δt = {DT * 1e3:g} ms for {DURATION:g} s ({result.reason}), CoM sway ±{AMPLITUDE * 100:g} cm, "
        f"period {PERIOD:g} s:"
    )
    print(
        f"  sideways CoM error: up to {error.max() * 1e3:.2f} mm in the first period (the start at rest), "
        f"{error[settled].max() * 1e3:.2f} mm after; CoM height within {np.ptp(com[:, 2]) * 1e3:.3f} mm"
    )
    print(
        f"  the base's y from {result.q[:, 1].min() * 100:.2f} to {result.q[:, 1].max() * 100:.2f} cm; feet forces: "
        f"each foot's normal force in [{forces[:, :, 2].min():.2f}, {forces[:, :, 2].max():.2f}] N"
    )
    print(
        f"  their sum in [{total.min():.3f}, {total.max():.3f}] N (m g = {mg:.3f}), ‖λ_T‖/λ_n ≤ {ratio.max():.3f} "
        f"< μ = {MU:g}; penetration ≤ {result.penetration.max():.1e} m"
    )
    print(
        f"  per step (medians): the QP {np.median(solves) * 1e3:.2f} ms, the simulator "
        f"{np.median(result.time_s) * 1e3:.2f} ms"
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    stride = 8
    arrows = []
    for i in range(0, len(result.q), stride):
        c = result.contacts[min(i, len(result.contacts) - 1)]
        arrows.append(np.hstack([c.point, c.world_forces()]) if c.names else np.zeros((0, 6)))

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.9, -0.9, 0.5), target=(0.0, 0.0, 0.15))
        viewer.animate(result.q[::stride], dt=stride * DT, arrows=arrows, arrow_scale=0.025, repetitions=3)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
