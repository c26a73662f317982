"""Model-predictive control of the Panda reaching a moving target, with and without the warm start (§8).

What you will see: robokit.control.MPC closed around robokit's simulator (dynamics.simulate: ABA and RK4 at a
fifth of the control period). Every control period Δt = 20 ms it builds the optimal control problem from the
measured state — knot k places the hand at the target of time t + kΔt (the target moves on an ellipse,
robokit.control.problems.moving_target), with velocity and torque regularisation — solves it by FDDP
[Mastalli et al. 2020] within 10 iterations, applies u_0 and, until the next solve, u_0 + K_0 (x ⊖ x_0) with
the solution's feedback gain. Warm-started (the previous solution shifted by one knot) a solve needs a few
iterations; from the default guess at every step it needs more, and often spends its whole budget. Printed:
solves, iterations per solve, the median solve time, the hand's tracking error. The figure (iterations and
solve time per control step, tracking error, both runs) is written to a temporary PNG. Without --headless: a
horizon of 20 knots for 2 s, the closed loop animated in Meshcat with the target's path (red) and the hand's
(green). With --headless: the tour's run (robokit.tour.chapter8_control.MPC_SIZES).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit.tour import chapter8_control as ch8

FULL = (20, 0.02, 10, 2.0)  # horizon T, control period Δt [s], iterations per solve, duration [s]


def main() -> None:
    args = parse_args(__doc__)
    run = ch8.mpc(*(ch8.MPC_SIZES if args.headless else FULL))
    print("\n".join(ch8.mpc_lines(run)))
    png = ch8.mpc_figure(run)
    if args.headless:
        print(f"\nthe MPC figure: {len(png)} bytes of PNG (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch8_mpc.png"
    out.write_bytes(png)
    print(f"\nthe MPC figure: {out}")
    from robokit.viewer import Viewer

    show(lambda: Viewer(run.robot), lambda viewer: ch8.draw_mpc(viewer, run))


if __name__ == "__main__":
    main()
