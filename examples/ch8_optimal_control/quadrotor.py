"""A quadrotor flying to a pose through four thrusters: box-DDP on SE(3), under-actuated (§6.3.3, §8).

What you will see: robokit.control.problems.quadrotor_reach: example-robot-data's Hector, a free-flyer (x on
SE(3) × ℝ⁶: nq = 7 with a quaternion, nv = 6; differences through pin.difference) moved by four thrusters
along its z axis (an actuation matrix S, 6 × 4: nu = 4 < nv = 6, under-actuated), flies from hovering at 1 m to
a pose 1 m ahead and 0.5 m up. Thrusts are bounded to [0, 10] N — a propeller pushes, it does not pull — by
box-DDP [Tassa, Mansard, Todorov 2014]; the same problem unbounded by FDDP [Mastalli et al. 2020] asks for
negative thrusts. Printed: iterations, costs, the thrust ranges, the final position error. The figure (the
four thrusts of both solutions, the base position against the target) is written to a temporary PNG. Without
--headless: the full problem (T = 100 knots of 20 ms), the flight animated in Meshcat with the base's path and
the target's triad. With --headless: the tour's size (robokit.tour.chapter8_control.QUADROTOR).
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
        run = ch8.quadrotor(*ch8.QUADROTOR)
    else:
        run = ch8.quadrotor(*ch8.full_problem(problems.quadrotor_reach), 300)
    print("\n".join(ch8.quadrotor_lines(run)))
    png = ch8.quadrotor_figure(run)
    if args.headless:
        print(f"\nthe thrust and position figure: {len(png)} bytes of PNG (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch8_quadrotor.png"
    out.write_bytes(png)
    print(f"\nthe thrust and position figure: {out}")
    from robokit.viewer import Viewer

    show(lambda: Viewer(run.robot), lambda viewer: ch8.draw_quadrotor(viewer, run))


if __name__ == "__main__":
    main()
