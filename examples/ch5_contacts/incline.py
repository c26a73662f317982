"""A box on an incline: Coulomb friction sticks for tan θ ≤ μ and slides at g(sin θ − μ cos θ) above (§5.5).

What you will see: the 1 kg, 0.1 m box resting on a plane tilted by θ (robokit.simulation.scenes.box_on_incline,
μ = 0.5, so the limit is θ = atan μ = 26.6°), for six angles. First the acceleration level (§5.5.1) at rest:
the contacts found by collision detection (contact.detect: the box's four bottom corners, the incline's normal),
then the NCP solved by contact.unilateral (robokit's ADMM) — the box's acceleration down the slope, against
Coulomb's g(sin θ − μ cos θ)⁺ and the residuals that certify it. Then the simulator (detect → resolve →
integrate, the NCP at the velocity level, Δt = 2 ms) for 0.4 s: how far the box went (since it touched) and its fitted
acceleration. Then the friction registry: the same 20° slope with μ lowered to 0.3 (contact.set_friction), where
the box slides. Last, §5.5.2's relaxed problem on the sticking 20° slope: the box creeps ("sliding at rest"), the
more the larger R. With a viewer: the 35° box sliding, the contact forces as arrows (friction up the slope).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit import Robot, contact
from robokit.simulation import SimulationResult, Simulator, scenes

MU, G = 0.5, 9.81
ANGLES = (10.0, 20.0, 25.0, 30.0, 35.0, 45.0)  # [deg]
DT, DURATION = 2e-3, 0.4  # [s]
REGULARIZATIONS = (1e-4, 1e-3, 1e-2)  # the relaxed model's R [s/kg]


def coulomb(theta: float, mu: float) -> float:
    """The acceleration down the slope Coulomb's law predicts [m/s²]: 0 while tan θ ≤ μ."""
    return max(G * (math.sin(theta) - mu * math.cos(theta)), 0.0)


def down_slope(result: SimulationResult, down: np.ndarray) -> tuple[float, float]:
    """(distance travelled down the slope since the box touched [m], the least-squares slope of its speed down
    the slope [m/s²]). The box starts 0.1 mm above the plane: its fall onto it is left out."""
    touched = 1 + next(  # the sample after the step where it touched: that step's impulse is in the past
        k for k, c in enumerate(result.contacts) if c.names and float(c.penetration.max()) >= -1e-9
    )
    speeds = []
    for q, v in zip(result.q[touched:], result.v[touched:], strict=True):
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        speeds.append(float(down @ (R @ v[:3])))  # a free-flyer's linear velocity is in the body's axes
    travel = float(down @ (result.q[-1, :3] - result.q[touched, :3]))
    return travel, float(np.polyfit(result.t[touched:], speeds, 1)[0])


def main() -> None:
    args = parse_args(__doc__)
    print(
        f"A 1 kg, 0.1 m box on an incline, μ = {MU:g}: sticks up to θ = atan μ = {math.degrees(math.atan(MU)):.1f}°"
    )
    print(
        "  θ [°]  tan θ   Coulomb [m/s²] | §5.5.1 at rest: contacts  q̈ down  complementarity  iterations"
        " | simulated: travel [mm]  fitted [m/s²]"
    )
    shown: tuple[Robot, SimulationResult] | None = None
    for deg in ANGLES:
        theta = math.radians(deg)
        robot, q0, v0 = scenes.box_on_incline(angle=theta, mu=MU)
        down = scenes.incline_direction(theta)
        found = contact.detect(robot, q0, margin=1e-3)
        sol = contact.unilateral(robot, q0, v0, np.zeros(robot.nv), found, solver="admm")
        assert sol.acceleration is not None
        R0 = pin.Quaternion(q0[6], q0[3], q0[4], q0[5]).toRotationMatrix()
        instant = float(down @ (R0 @ sol.acceleration[:3]))
        result = Simulator(robot, dt=DT).run(q0, v0, DURATION)
        travel, fitted = down_slope(result, down)
        print(
            f"  {deg:5.1f}  {math.tan(theta):5.3f}  {coulomb(theta, MU):10.4f}     | {len(found):16d}  "
            f"{instant:+7.4f}  {sol.residuals.complementarity:13.1e}  {sol.iterations:10d} | "
            f"{travel * 1e3:19.4f}  {fitted:+12.4f}"
        )
        if deg == 35.0:
            shown = (robot, result)

    theta = math.radians(20.0)
    robot, q0, v0 = scenes.box_on_incline(angle=theta, mu=MU)
    contact.set_friction(robot, 0.3)
    travel, fitted = down_slope(
        Simulator(robot, dt=DT).run(q0, v0, DURATION), scenes.incline_direction(theta)
    )
    print(
        f"\n20° with μ set to {contact.friction(robot)} by contact.set_friction (tan 20° = {math.tan(theta):.3f} > μ): "
        f"travel {travel * 1e3:.1f} mm, fitted {fitted:.4f} m/s² (Coulomb: {coulomb(theta, 0.3):.4f})"
    )

    robot, q0, v0 = scenes.box_on_incline(angle=theta, mu=MU)
    print(f"\nthe relaxed problem (§5.5.2) on the sticking 20° slope, {DURATION:g} s: the box creeps")
    for R in REGULARIZATIONS:
        result = Simulator(robot, dt=DT, model="relaxed", solver="pyramid", regularization=R).run(
            q0, v0, DURATION
        )
        travel, _ = down_slope(result, scenes.incline_direction(theta))
        print(
            f"  R = {R:.0e} s/kg: {travel * 1e3:8.4f} mm down the slope ({travel / DURATION * 1e3:.3f} mm/s)"
        )
    ncp_travel, _ = down_slope(Simulator(robot, dt=DT).run(q0, v0, DURATION), scenes.incline_direction(theta))
    print(f"  the NCP: {ncp_travel * 1e3:.4f} mm")
    if args.headless or shown is None:
        return
    from robokit.viewer import Viewer

    robot, result = shown
    stride = 10
    idx = range(0, len(result.q), stride)
    arrows = []
    for i in idx:
        c = result.contacts[min(i, len(result.contacts) - 1)]
        arrows.append(np.hstack([c.point, c.world_forces()]) if c.names else np.zeros((0, 6)))

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.4, -1.2, 0.2), target=(0.3, 0.0, -0.15))
        viewer.animate(result.q[::stride], dt=stride * DT, arrows=arrows, arrow_scale=0.05, repetitions=3)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
