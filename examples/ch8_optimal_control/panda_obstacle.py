"""The Panda reaching a pose around a sphere within its torque limits: box-DDP with a collision cost (§6.3.3, §8).

What you will see: robokit.control.problems.panda_reach(obstacle=True): the Panda (fingers locked) puts its
hand, pointing down, at a target in 0.5 s; a sphere sits on the straight way. The running costs are the
hand's placement error (log₆ of Chapter 4), regularisation of the state and the torque, and one
CollisionCost per link near the sphere (links 4–7, the hand, the fingers): r = max(d_safe − d(q), 0) with
Chapter 7's distance d(q) and its gradient from the witness points. The torques are bounded by the URDF's
limits (87 / 12 N m) through box-DDP [Tassa, Mansard, Todorov 2014]. The same reach without the collision cost
is solved too and measured against the same sphere: it passes through it. Printed: iterations, cost, the
hand's final error, max |τ_j|/τ_max,j (1: the bound reached, not exceeded), the clearance (the smallest
distance between the sphere and any of the arm's geometries along the motion). The figure (torques against
their limits, clearance with and without the collision cost) is written to a temporary PNG. Without
--headless: the full problem (T = 50 knots of 10 ms), animated in Meshcat with the hand's paths (green: with
the collision cost; red: without). With --headless: the tour's coarser one (robokit.tour.chapter8_control.PANDA).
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
        run = ch8.panda_obstacle(*ch8.PANDA)
    else:
        run = ch8.panda_obstacle(*ch8.full_problem(problems.panda_reach), 300)
    print("\n".join(ch8.panda_lines(run)))
    png = ch8.panda_figure(run)
    if args.headless:
        print(f"\nthe torque and clearance figure: {len(png)} bytes of PNG (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch8_panda_obstacle.png"
    out.write_bytes(png)
    print(f"\nthe torque and clearance figure: {out}")
    from robokit.viewer import Viewer

    show(lambda: Viewer(run.robot), lambda viewer: ch8.draw_panda(viewer, run))


if __name__ == "__main__":
    main()
