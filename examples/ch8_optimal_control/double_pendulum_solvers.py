"""Double pendulum and acrobot swing-up: FDDP, iLQR and DDP compared iteration by iteration (§6.3.3, §8).

What you will see: Crocoddyl's double_pendulum_fwddyn.py rebuilt with robokit's classes
(robokit.control.problems.double_pendulum_swing_up: one motor, at the shoulder; the cost on (sin q, 1 − cos q,
q̇) and on u, T = 100 knots of 10 ms) solved by
- iLQR [Li, Todorov 2004]: Gauss–Newton, the dynamics linearised (first order) in the backward pass;
- DDP [Jacobson, Mayne 1970]: the same with the dynamics' second-order terms in the Q-function — dearer per
  iteration;
- FDDP [Mastalli et al. 2020]: multiple shooting; from the same feasible guess its iterates are iLQR's
  (printed: the largest relative difference of their costs), and it also accepts an infeasible guess (the
  states interpolated straight to upright, zero controls: open gaps f(x_t, u_t) ⊖ x_{t+1}, closed during its
  line search).
Then the acrobot (actuated="elbow": the motor at the elbow) by FDDP. Printed: iterations, time per iteration,
final costs and distances to upright; the cost-per-iteration figure (log scale, one line per solver) is
written to a temporary PNG. Without --headless: the full problems, the swing-up animated in Meshcat. With
--headless: the tour's smaller ones (robokit.tour.chapter8_control.DOUBLE_PENDULUM, DDP within
DDP_ITERATIONS).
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
        T, dt, budget = ch8.DOUBLE_PENDULUM
        ddp_budget = ch8.DDP_ITERATIONS
    else:
        (T, dt), budget = ch8.full_problem(problems.double_pendulum_swing_up), 500
        ddp_budget = budget
    run = ch8.double_pendulum(T, dt, budget, ddp_iterations=ddp_budget, infeasible=True)
    acrobot = ch8.double_pendulum(T, dt, budget, actuated="elbow", solvers=("fddp",))
    print("\n".join(ch8.double_pendulum_lines(run, acrobot)))
    png = ch8.cost_figure(
        {
            "double pendulum (motor at the shoulder)": run.results,
            "acrobot (motor at the elbow)": acrobot.results,
        }
    )
    if args.headless:
        print(f"\nthe cost-per-iteration figure: {len(png)} bytes of PNG (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch8_double_pendulum_costs.png"
    out.write_bytes(png)
    print(f"\nthe cost-per-iteration figure: {out}")
    from robokit.viewer import Viewer

    show(lambda: Viewer(ch8.robot_of(run.problem)), lambda viewer: ch8.draw_double_pendulum(viewer, run))


if __name__ == "__main__":
    main()
