"""A reachability map: position-only IK (§4.1) at every cell of a workspace grid, on one engine or several.

What you will see: the Panda's hand mapped over a grid around its workspace (the box of the
hand's positions at seeded random configurations, padded): each cell's centre is a target p* for
robokit.ik.solve (e = p − p*, restarts from the cell's own random stream), and each reached cell records
Yoshikawa's manipulability √det(J Jᵀ) of the translation at the configuration found (kinematics.manipulability).
The sweep runs twice through robokit.batch — in this process, then on a pool of 2 worker processes — and the
two maps are compared cell by cell: identical, because cell i draws from SeedSequence(seed).spawn(n)[i] wherever
it runs. Then the map's summary and the slice with the most reachable cells, as text (a PNG of it is written
with --out). With a viewer: the arm at the configurations found along the slice's middle row.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import show

import robokit
from robokit.batch import sweeps

HAND = "panda_hand"


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=(__doc__ or "").strip().splitlines()[0])
    parser.add_argument(
        "--headless", action="store_true", help="print only, open no viewer (used by the tests)"
    )
    parser.add_argument("--targets", type=int, default=300, help="about how many grid cells (default 300)")
    parser.add_argument("--out", help="write the map's files (npz, PNG, summary) to this folder")
    return parser.parse_args()


def picture(m: sweeps.ReachabilityMap) -> str:
    """The pictured slice as characters: '#' high manipulability, '+' medium, '.' low, ' ' unreachable."""
    k = m.slice_z
    w = m.manipulability[:, :, k]
    top = float(np.nanmax(m.manipulability)) if m.success.any() else 1.0
    rows = []
    for j in reversed(range(w.shape[1])):  # y up
        cells = []
        for i in range(w.shape[0]):
            if not m.success[i, j, k]:
                cells.append("  ")
            else:
                r = w[i, j] / top
                cells.append("##" if r > 2 / 3 else "++" if r > 1 / 3 else "..")
        rows.append("    |" + "".join(cells) + "|")
    return "\n".join(rows)


def main() -> None:
    args = parse_args()
    robot = robokit.load("panda")  # as `robokit sweep ik panda panda_hand`; the fingers do not move the hand
    serial = sweeps.reachability(robot, HAND, targets=args.targets, engine="serial", rng=0, progress=False)
    pool = sweeps.reachability(
        robot, HAND, targets=args.targets, engine="processes", workers=2, rng=0, out=args.out, progress=False
    )
    print(pool.table)
    same = all(
        np.array_equal(getattr(serial, name), getattr(pool, name), equal_nan=True)
        for name in ("success", "q", "manipulability", "iterations")
    )
    print(
        f"\nserial ({serial.time_s:.2f} s) and 2 processes ({pool.time_s:.2f} s, workers started included): "
        f"{'identical' if same else 'DIFFERENT'} maps, cell by cell (success, q, manipulability, iterations)"
    )
    x, y, z = pool.axes
    print(
        f"\nslice z = {z[pool.slice_z]:.2f} m seen from above (x → {x[0]:.2f}..{x[-1]:.2f} m, "
        f"y ↑ {y[0]:.2f}..{y[-1]:.2f} m; '#' w > 2/3 of the map's largest, '+' > 1/3, '.' lower, blank: unreachable)"
    )
    print(picture(pool))
    reached = pool.manipulability[pool.success]
    X, Y, _ = np.meshgrid(x, y, z, indexing="ij")
    near = np.hypot(X, Y) < 0.3  # cells within 0.3 m of the base's vertical axis (joint 1's)
    print(
        f"\n{100 * pool.fraction:.1f} % of the box is reachable; manipulability from {reached.min():.3g} to "
        f"{reached.max():.3g} m³, median {np.median(pool.manipulability[pool.success & near]):.3g} within 0.3 m "
        f"of the base's axis against {np.median(pool.manipulability[pool.success & ~near]):.3g} farther out: "
        "over the base the hand loses a direction of motion. w is taken at the configuration IK found (a 7-joint "
        "arm reaches a point in many ways, each with its own w): the map measures the solver's answers, not the "
        "best posture per cell"
    )
    for name, path in pool.files.items():
        print(f"wrote {name}: {path}")
    if args.headless:
        return
    from robokit.viewer import Viewer

    j = pool.shape[1] // 2
    qs = [pool.q[i, j, pool.slice_z] for i in range(pool.shape[0]) if pool.success[i, j, pool.slice_z]]

    def scene(viewer: Viewer) -> None:
        viewer.animate(np.array(qs), dt=0.5, repetitions=3)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
