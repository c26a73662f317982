"""The C-space of the planar 2R arm: C_obs drawn on the torus [−π, π)², and a path planned on it (§6.1.3, §6.2).

What you will see: the planar 2R arm (robokit.load("planar_2r"), two revolute joints about y, links 1 m and
0.8 m) with a ball and a post added as obstacles (robokit.collision.add_obstacle). C_obs is computed on a grid
of (θ₁, θ₂) with pin.computeCollisions: its share of C and a coarse text map of it (# = in collision). Then
the components of C_free on that grid (scipy.ndimage.label), on the square [−π, π]² and on the torus (opposite
edges glued): the start θ = (2.8, 0.4) and the goal (−2.8, −0.4), on either side of the seam θ₁ = ±π, are
apart on the square (the post's band of C_obs spans every θ₂) and together on the torus. Then the problem
planned twice with robokit.planning.plan (RRT-Connect): on the model's own joints, revolute with limits
[−π, π] — the square, whose edges are walls: it runs out of time — and on the same arm with continuous joints
(S¹ × S¹, two coordinates cos θ, sin θ per joint: the torus, where θ₁ = −π and π are one configuration): a
path across the seam. The square [0, 2π]² (or [−π, π]²) "is" the torus only with its opposite edges glued
(robokit's §6.1.3 remark, `robokit errata`). Without --headless: the picture of C_obs with the torus path (a PNG
written in the temporary directory) and the motion animated in Meshcat.
"""

from __future__ import annotations

import io
import itertools
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import collision
from robokit.planning.planner import plan
from robokit.planning.space import ConfigurationSpace
from robokit.tour.chapter6_planning import ARM_GOAL as GOAL
from robokit.tour.chapter6_planning import ARM_START as START
from robokit.tour.chapter6_planning import (  # the scene and grid helpers the tour's picture uses too
    arm_with_obstacles,
    c_obs_grid,
    continuous_2r,
    grid_components,
    nearest_free_cell,
    on_circle,
)


def angles(q: np.ndarray) -> np.ndarray:
    return np.array([math.atan2(q[1], q[0]), math.atan2(q[3], q[2])])


def dense(path_angles: np.ndarray, wrap: bool, per_segment: int = 20) -> np.ndarray:
    """Points along a path given by its angles (k, 2): straight segments in the square, or the short way on
    the torus (``wrap``), for drawing."""
    out = [path_angles[0]]
    for a, b in itertools.pairwise(path_angles):
        d = (b - a + math.pi) % (2 * math.pi) - math.pi if wrap else b - a
        for t in np.linspace(0, 1, per_segment)[1:]:
            out.append(a + t * d)
    P = np.array(out)
    return (P + math.pi) % (2 * math.pi) - math.pi if wrap else P


def figure_png(theta: np.ndarray, grid: np.ndarray, torus: np.ndarray) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 6.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    h = theta[1] - theta[0]
    extent = (theta[0], theta[-1] + h, theta[0], theta[-1] + h)
    ax.imshow(grid.T, origin="lower", extent=extent, cmap="Greys", alpha=0.6, interpolation="nearest")
    jumps = np.flatnonzero(np.any(np.abs(np.diff(torus, axis=0)) > math.pi, axis=1))  # seam crossings
    pieces = np.split(torus, jumps + 1)
    for k, piece in enumerate(pieces):
        ax.plot(
            piece[:, 0],
            piece[:, 1],
            "-",
            color="#1a9e3a",
            lw=2,
            label="torus (continuous joints)" if k == 0 else None,
        )
    ax.plot(*START, "o", color="black")
    ax.plot(*GOAL, "s", color="black")
    ax.set_xlabel("θ₁ [rad]")
    ax.set_ylabel("θ₂ [rad]")
    ax.set_title("C_obs of the planar 2R arm (grey) on the torus [−π, π)², the torus path")
    ax.legend(loc="upper center", fontsize=8)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def main() -> None:
    args = parse_args(__doc__)
    robot = arm_with_obstacles(robokit.load("planar_2r"))
    n = 60 if args.headless else 120
    theta, grid = c_obs_grid(robot, n)
    print(
        f"planar 2R with {collision.obstacle_names(robot)}: C_obs on a {n} × {n} grid of [−π, π)² "
        f"(pin.computeCollisions): {grid.mean():.1%} of C"
    )
    step = n // 30
    print("  θ₂ ↑, θ₁ →  (# in collision)")
    for j in range(n - 1, -1, -2 * step):
        print("  " + "".join("#" if grid[i, j] else "·" for i in range(0, n, step)))

    free = ~grid
    i_s, j_s = nearest_free_cell(theta, grid, START)
    i_g, j_g = nearest_free_cell(theta, grid, GOAL)
    square_parts, torus_parts = grid_components(free, periodic=False), grid_components(free, periodic=True)
    print(
        f"\nC_free's connected components on the grid: {square_parts.max()} on the square [−π, π]² (edges are walls), "
        f"{torus_parts.max()} on the torus (opposite edges glued)"
    )
    print(
        f"  start θ = {START} and goal θ = {GOAL} [rad] in the same component: on the square "
        f"{square_parts[i_s, j_s] == square_parts[i_g, j_g]}, on the torus {torus_parts[i_s, j_s] == torus_parts[i_g, j_g]}"
    )

    limited = plan(robot, START, GOAL, planner="rrt_connect", rng=0, time_limit=0.5 if args.headless else 2.0)
    circle = arm_with_obstacles(continuous_2r())
    space = ConfigurationSpace(circle)
    torus = plan(space, on_circle(START), on_circle(GOAL), planner="rrt_connect", rng=0, time_limit=5.0)
    assert torus.success, torus.reason
    torus_d = space.distance(on_circle(START), on_circle(GOAL))
    print(
        f"\nstraight distance start → goal: {np.linalg.norm(GOAL - START):.3f} rad in the square, {torus_d:.3f} "
        "on the torus"
    )
    print(
        f"RRT-Connect with the model's revolute joints (C = [−π, π]², a square): success {limited.success} "
        f"({limited.reason}, {limited.iterations} iterations, {limited.nodes} nodes): a probabilistically complete "
        "planner cannot tell that no path exists — the post's band of C_obs spans every θ₂"
    )
    torus_angles = np.array([angles(q) for q in torus.path])
    crossings = int(np.sum(np.abs(np.diff(torus_angles[:, 0])) > math.pi))
    print(
        f"RRT-Connect with continuous joints (C = S¹ × S¹, nq = {circle.nq}, nv = {circle.nv}): success "
        f"{torus.success}, {torus.path.shape[0]} waypoints, length {torus.length:.3f} rad, {torus.time_s * 1e3:.0f} "
        f"ms, crossing the seam θ₁ = ±π {crossings} time(s)"
    )
    torus_pts = dense(torus_angles, wrap=True)
    png = figure_png(theta, grid, torus_pts)
    if args.headless:
        print(
            f"\nthe picture of C_obs and the torus path: {len(png)} bytes of PNG (written without --headless)"
        )
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch6_cspace_torus.png"
    out.write_bytes(png)
    print(f"\npicture written: {out}")
    from robokit.viewer import Viewer

    qs = np.array(
        [
            space.interpolate(a, b, t)
            for a, b in zip(torus.path[:-1], torus.path[1:], strict=True)
            for t in np.linspace(0, 1, 15)
        ]
    )

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.0, -4.0, 0.5), target=(0.0, 0.0, 0.0))
        viewer.animate(qs, dt=0.04)

    show(lambda: Viewer(circle), scene)


if __name__ == "__main__":
    main()
