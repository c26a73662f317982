"""Pendulum swing-up within a torque bound: box-DDP against the unbounded FDDP (§6.3.3, §8).

What you will see: one pendulum (example-robot-data's double pendulum with its elbow locked,
robokit.control.problems.pendulum_swing_up) swung from hanging (q = 3.14 rad) to upright by trajectory
optimisation — the shooting problem min Σ_t Δt ℓ(x_t, u_t) + ℓ_T(x_T), x_{t+1} = f(x_t, u_t), on ABA integrated
by semi-implicit Euler, a cost on (sin q, 1 − cos q, q̇) and on u. It is solved twice:
- box-DDP [Tassa, Mansard, Todorov 2014] with |u| ≤ 1 N m: the backward pass solves a box-constrained QP per
  knot (projected Newton), so the bound holds exactly (max |u| = 1.0000) and the pendulum still arrives;
- FDDP [Mastalli et al. 2020] without the bound: a slightly lower cost, but a torque beyond 1 N m; its torques
  clipped to ±1 N m and rolled out no longer swing the pendulum up (the rollout ends far from upright).
DDP itself is [Jacobson, Mayne 1970]. Printed: iterations, costs, the torque extremes, the final angles; the
figure (angle and torque, the bounds dotted) is written to a temporary PNG. Without --headless: the full
problem (the builder's T = 100 knots of 20 ms, solved to convergence), animated in Meshcat. With --headless:
the tour's smaller problem (robokit.tour.chapter8_control.PENDULUM).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit.control import problems
from robokit.tour import chapter8_control as ch8


def main() -> None:
    args = parse_args(__doc__)
    if args.headless:
        run = ch8.pendulum(*ch8.PENDULUM)
    else:
        run = ch8.pendulum(*ch8.full_problem(problems.pendulum_swing_up), 500)
    print("\n".join(ch8.pendulum_lines(run)))
    png = ch8.pendulum_figure(run)
    if args.headless:
        print(f"\nthe angle and torque figure: {len(png)} bytes of PNG (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch8_pendulum.png"
    out.write_bytes(png)
    print(f"\nthe angle and torque figure: {out}")
    from robokit.viewer import Viewer

    show(lambda: Viewer(ch8.robot_of(run.problem)), lambda viewer: ch8.draw_pendulum(viewer, run))


if __name__ == "__main__":
    main()
