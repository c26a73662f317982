"""The UR5's tool following a circle: a time-varying optimal control problem solved by FDDP (§6.3.3, §8).

What you will see: robokit.control.problems.ur5_path: the UR5's tool0 asked, knot by knot, to be at the point
of a horizontal circle of 10 cm reached at that time (a FrameTranslationCost per knot: the costs change along
the horizon), with state and torque regularisation, once around in 2 s. FDDP [Mastalli et al. 2020] solves it
from the quasi-static guess (the arm held against gravity). Printed: iterations, cost and the distance between
the tool and its circle point (median and max). The figure (tool path
against the circle seen from above, the distance over time) is written to a temporary PNG. Without
--headless: the full problem (T = 100 knots of 20 ms), animated in Meshcat with the circle (black) and the
tool's path (green). With --headless: the tour's size (robokit.tour.chapter8_control.UR5).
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
        run = ch8.ur5_circle(*ch8.UR5)
    else:
        run = ch8.ur5_circle(*ch8.full_problem(problems.ur5_path), 300)
    print("\n".join(ch8.ur5_lines(run)))
    png = ch8.ur5_figure(run)
    if args.headless:
        print(f"\nthe tool path figure: {len(png)} bytes of PNG (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch8_ur5_circle.png"
    out.write_bytes(png)
    print(f"\nthe tool path figure: {out}")
    from robokit.viewer import Viewer

    show(lambda: Viewer(ch8.robot_of(run.problem)), lambda viewer: ch8.draw_ur5(viewer, run))


if __name__ == "__main__":
    main()
