"""Exact and complete planning for a translating polygon among polygons: C-obstacles, cells, visibility (§6.2.2, §6.3.2).

What you will see: the notes' Figure 6.2 and 6.3 scenes (robokit.planning.polygons.notes_scene): an L-shaped
robot translated without rotating, 𝒞 = ℝ² (robokit's §6.2.2 erratum: not SE(2)), and four obstacles, two of
which form a wall with an opening. The C-obstacles are K_o ⊕ (−K_r) (the erratum: not K_r + K_o), computed
exactly by merging the sorted edges, and checked against the hull of all vertex differences (the textbook).
Then both complete planners of §6.3.2 on both scenes: the vertical cell decomposition by plane sweep and its
roadmap (cell centroids + wall midpoints), and the visibility graph with the shortest path — on Figure 6.2
both find a path (the visibility graph's is the shortest), on Figure 6.3 (the opening narrower than the
robot) both report "no path exists". Last, the sweep's O(n log n) against the textbook's O(n²) slabs, counted
in geometric predicates on scenes of growing n. With --out DIR the pictures (the notes' Figures 6.2–6.6) are
written there as PNGs; without it they go to a temporary directory unless --headless.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from robokit.planning import cells, figures, minkowski, visibility
from robokit.planning.polygons import NOTES_GOAL, NOTES_START, PolygonScene, notes_scene
from robokit.results import PlanResult
from robokit.textbook import combinatorial as textbook


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=(__doc__ or "").strip().splitlines()[0])
    parser.add_argument("--headless", action="store_true", help="print only (used by the tests)")
    parser.add_argument("--out", type=Path, default=None, help="write the PNG figures to this directory")
    return parser.parse_args()


def grid_scene(k: int, rng: np.random.Generator) -> PolygonScene:
    """k random convex obstacles on a jittered grid of [0, 10] × [0, 6] (a point robot)."""
    cols = max(1, math.ceil(math.sqrt(k * 10 / 6)))
    rows = math.ceil(k / cols)
    obstacles = []
    for i in range(k):
        centre = np.array([(i % cols + 0.5) * 10 / cols, (i // cols + 0.5) * 6 / rows])
        angles = np.sort(rng.uniform(0, 2 * np.pi, 5))
        radius = 0.35 * min(10 / cols, 6 / rows)
        obstacles.append(centre + radius * np.column_stack([np.cos(angles), np.sin(angles)]))
    return PolygonScene(obstacles, np.array([0.0, 0.0, 10.0, 6.0]))


def length(result: PlanResult) -> str:
    return f", length {result.length:.3f} m, {len(result.path)} waypoints" if result.success else ""


def main() -> None:
    args = parse_args()
    out = args.out
    if out is None and not args.headless:
        out = Path(tempfile.mkdtemp(prefix="robokit_ch6_plane_"))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)

    scene = notes_scene("6.2")
    robot = np.asarray(scene.robot)
    print("§6.2.2: the robot translates without rotating: 𝒞 = ℝ² (its reference point), not SE(2).")
    worst = 0.0
    for k, obstacle in enumerate(scene.obstacles):
        fast = minkowski.c_obstacle(robot[[0, 1, 2, 4, 5]], obstacle.convex_parts()[0])  # the L's hull
        slow = textbook.c_obstacle(robot[[0, 1, 2, 4, 5]], obstacle.convex_parts()[0])
        worst = max(worst, float(np.abs(fast - slow).max()))
        print(f"  obstacle {k}: {len(obstacle)} vertices, C-obstacle pieces {len(scene.c_obstacles[k])}")
    print(f"  edge merge vs hull of vertex differences: max vertex difference {worst:.1e} m")
    print(f"  free space: {len(scene.components)} component(s), {scene.n_vertices} boundary vertices")

    for figure in ("6.2", "6.3"):
        scene = notes_scene(figure)
        dec = cells.vertical_decomposition(scene)
        vg = visibility.visibility_graph(scene)
        road = cells.plan_cells(scene, NOTES_START, NOTES_GOAL, decomposition=dec)
        best = visibility.shortest_path(scene, NOTES_START, NOTES_GOAL, graph=vg)
        same = dec.keys() == textbook.vertical_decomposition(scene).keys()
        print(f"\nFigure {figure}: start {NOTES_START.tolist()} → goal {NOTES_GOAL.tolist()}")
        print(
            f"  vertical cells: {len(dec.cells)} cells, {len(dec.walls)} walls (textbook slabs agree: {same})"
        )
        print(f"  roadmap path: {road.reason}{length(road)}")
        print(f"  visibility graph: {len(vg.nodes)} vertices, {len(vg.edges)} edges")
        print(f"  shortest path: {best.reason}{length(best)}")
        if out is not None:
            figures.plot_c_obstacles(
                scene, NOTES_START, NOTES_GOAL, result=best, save=out / f"fig{figure}_c_obstacles.png"
            )
            figures.plot_cells(scene, dec, result=road, save=out / f"fig{figure}_cells.png")
            figures.plot_visibility_graph(scene, vg, result=best, save=out / f"fig{figure}_visibility.png")

    print("\n§6.3.2 'Sweep': geometric predicates of the decomposition, and rough times (perf_counter, once)")
    print(f"  {'n':>5s} {'sweep':>8s} {'/ n log₂ n':>10s} {'slabs':>8s} {'/ n²':>6s} {'time ratio':>10s}")
    rng = np.random.default_rng(0)
    for k in (4, 16, 64, 128):
        scene = grid_scene(k, rng)
        n = scene.n_vertices
        t0 = time.perf_counter()
        f = cells.vertical_decomposition(scene).operations
        t1 = time.perf_counter()
        s = textbook.vertical_decomposition(scene).operations
        t2 = time.perf_counter()
        ratio = (t2 - t1) / (t1 - t0)
        print(f"  {n:5d} {f:8d} {f / (n * math.log2(n)):10.2f} {s:8d} {s / n**2:6.2f} {ratio:9.1f}×")
    if out is not None:
        print(f"\nfigures written to {out}")


if __name__ == "__main__":
    main()
