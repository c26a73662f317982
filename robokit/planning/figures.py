"""Pictures of combinatorial planning in the plane (the notes' Figures 6.2–6.6), drawn with matplotlib.

Each function builds a ``matplotlib.figure.Figure`` without pyplot (no global state, no window: the Agg
canvas), returns it, and writes it as a PNG when ``save`` is a path:

- :func:`plot_c_obstacles` (Figures 6.2, 6.3): the obstacles K_o, the robot K_r drawn at start and goal, the
  C-obstacles K_o ⊕ (−K_r) in which its reference point may not enter, and a path if given;
- :func:`plot_cells` (Figures 6.5, 6.6): the vertical cell decomposition of 𝒞_free, its walls, its roadmap
  (centroids and wall midpoints) and a path;
- :func:`plot_visibility_graph` (Figure 6.4): the visibility graph and the shortest path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure

from robokit.planning.cells import vertical_decomposition
from robokit.planning.polygons import PolygonScene
from robokit.planning.visibility import visibility_graph
from robokit.results import PlanResult
from robokit.textbook.combinatorial import CellDecomposition, VisibilityGraph

__all__ = ["plot_c_obstacles", "plot_cells", "plot_visibility_graph"]

_OBSTACLE = "#4d4d4d"
_C_OBSTACLE = "#e07b7b"
_ROBOT = "#3a78c2"
_PATH = "#1a9e3a"


def _figure(title: str) -> tuple[Figure, Axes]:
    fig = Figure(figsize=(8.0, 5.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return fig, ax


def _frame(ax: Axes, scene: PolygonScene) -> None:
    b, cb = scene.bounds, scene.c_bounds
    ax.plot([b[0], b[2], b[2], b[0], b[0]], [b[1], b[1], b[3], b[3], b[1]], color="black", lw=1.0)
    ax.plot(
        [cb[0], cb[2], cb[2], cb[0], cb[0]],
        [cb[1], cb[1], cb[3], cb[3], cb[1]],
        color="black",
        lw=0.6,
        ls=":",
    )
    pad = 0.03 * float(max(b[2] - b[0], b[3] - b[1]))
    ax.set_xlim(b[0] - pad, b[2] + pad)
    ax.set_ylim(b[1] - pad, b[3] + pad)


def _c_obstacles(ax: Axes, scene: PolygonScene, alpha: float = 0.45) -> None:
    pieces = [p for per in scene.c_obstacles for p in per]
    ax.add_collection(PolyCollection(pieces, facecolor=_C_OBSTACLE, edgecolor="none", alpha=alpha))
    obstacles = [np.asarray(o) for o in scene.obstacles]
    ax.add_collection(PolyCollection(obstacles, facecolor=_OBSTACLE, edgecolor="black", lw=0.6))


def _path(ax: Axes, result: PlanResult | None, label: str) -> None:
    if result is None:
        return
    if result.success:
        p = result.path
        ax.plot(p[:, 0], p[:, 1], color=_PATH, lw=2.0, label=f"{label}: length {result.length:.3f} m")
        ax.plot(p[[0, -1], 0], p[[0, -1], 1], "o", color=_PATH, ms=6)
    else:
        ax.text(0.02, 0.02, f"{label}: {result.reason}", transform=ax.transAxes, color="crimson", fontsize=10)


def _save(fig: Figure, save: str | Path | None) -> Figure:
    if save is not None:
        fig.savefig(Path(save), dpi=100, bbox_inches="tight")
    return fig


def plot_c_obstacles(
    scene: PolygonScene,
    start: Any = None,
    goal: Any = None,
    *,
    result: PlanResult | None = None,
    save: str | Path | None = None,
) -> Figure:
    """Figures 6.2/6.3: obstacles (grey), C-obstacles K_o ⊕ (−K_r) (red), the robot at start and goal (blue,
    its reference point a dot), 𝒞_box (dotted) and ``result``'s path (green) or its failure reason."""
    fig, ax = _figure("C-obstacles K_o ⊕ (−K_r) of a translating robot (§6.2.2)")
    _frame(ax, scene)
    _c_obstacles(ax, scene)
    for t in (start, goal):
        if t is None:
            continue
        t = np.asarray(t, dtype=float)
        if scene.robot is not None:
            body = np.asarray(scene.robot) + t
            ax.add_collection(PolyCollection([body], facecolor=_ROBOT, edgecolor="black", alpha=0.7, lw=0.6))
        ax.plot(*t, "o", color="black", ms=4)
    _path(ax, result, str(result.planner) if result is not None else "")
    if result is not None and result.success:
        ax.legend(loc="upper right", fontsize=8)
    return _save(fig, save)


def plot_cells(
    scene: PolygonScene,
    decomposition: CellDecomposition | None = None,
    *,
    result: PlanResult | None = None,
    roadmap: bool = True,
    save: str | Path | None = None,
) -> Figure:
    """Figures 6.5/6.6: the trapezoids of the vertical decomposition (pale, one colour per component), their
    walls, the roadmap (cell centroids ●, wall midpoints ◆, edges) and ``result``'s path."""
    dec = vertical_decomposition(scene) if decomposition is None else decomposition
    fig, ax = _figure(f"vertical cell decomposition by sweep (§6.3.2): {len(dec.cells)} cells")
    _frame(ax, scene)
    _c_obstacles(ax, scene, alpha=0.8)
    palette = ["#cfe3f7", "#f7e3c5", "#d8f0d0", "#ead5f2", "#f2d5d5"]
    colours = [palette[int(c) % len(palette)] for c in dec.component]
    ax.add_collection(PolyCollection(list(dec.cells), facecolor=colours, edgecolor="#7f9fbf", lw=0.6))
    if len(dec.wall_segments):
        ax.add_collection(LineCollection(list(dec.wall_segments), colors="#2f5f8f", lw=1.0))
    if roadmap:
        c = len(dec.cells)
        ax.add_collection(
            LineCollection(list(dec.nodes[dec.edges]), colors="#555555", lw=0.6, linestyles="--")
        )
        ax.plot(dec.nodes[:c, 0], dec.nodes[:c, 1], "o", color="#333333", ms=3)
        ax.plot(dec.nodes[c:, 0], dec.nodes[c:, 1], "D", color="#2f5f8f", ms=3)
    _path(ax, result, "roadmap path")
    if result is not None and result.success:
        ax.legend(loc="upper right", fontsize=8)
    return _save(fig, save)


def plot_visibility_graph(
    scene: PolygonScene,
    graph: VisibilityGraph | None = None,
    *,
    result: PlanResult | None = None,
    save: str | Path | None = None,
) -> Figure:
    """Figure 6.4 / §6.3.2: the visibility graph of 𝒞_free's boundary vertices (thin) and the shortest path."""
    vg = visibility_graph(scene) if graph is None else graph
    fig, ax = _figure(f"visibility graph: {len(vg.nodes)} vertices, {len(vg.edges)} edges; the shortest path")
    _frame(ax, scene)
    _c_obstacles(ax, scene, alpha=0.8)
    if len(vg.edges):
        ax.add_collection(LineCollection(list(vg.nodes[vg.edges]), colors="#8a8a8a", lw=0.4))
    ax.plot(vg.nodes[:, 0], vg.nodes[:, 1], ".", color="#333333", ms=3)
    _path(ax, result, "shortest path")
    if result is not None and result.success:
        ax.legend(loc="upper right", fontsize=8)
    return _save(fig, save)
