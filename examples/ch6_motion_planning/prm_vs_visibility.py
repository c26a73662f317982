"""PRM against Visibility-PRM on a 2-D scene: how many nodes does each keep for the same queries (§6.4.4)?

What you will see: the planar scene of robokit.planning.scenes (a disc translating in the unit square among four
boxes, with a 10 cm gap) and 20 seeded start/goal problems (scenes.problems: none solved by its straight
segment). PRM (k = 10 nearest neighbours, robokit.planning.roadmap.PRM) is built with more and more samples until
its roadmap answers all 20 queries (PRM.query, Dijkstra on the roadmap); Visibility-PRM (guards and connectors,
Siméon, Laumond and Nissoux 2000) is built until 100 samples in a row add nothing. For each: the nodes and edges
kept, the collision checks spent and the queries solved — Visibility-PRM keeps a few guards where PRM needs
hundreds of nodes. Then the notes' "quadratically increases the collision checking time": PRM's edges against
its nodes with k-nearest connection (linear) and with a fixed radius (quadratic). Without --headless: both
roadmaps drawn in Meshcat over the scene (Viewer.add_segments, add_points) and as a PNG in the temporary
directory.
"""

from __future__ import annotations

import io
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit.planning import scenes
from robokit.planning.roadmap import PRM, PRMOptions, VisibilityPRM, VisibilityPRMOptions

QUERIES = 20
SIZES = (25, 50, 100, 200, 400, 800)  # PRM's sample budgets, tried in turn
Z = 0.06  # height of the drawn roadmaps [m]


def solved(roadmap, problems) -> int:  # type: ignore[no-untyped-def]
    return sum(roadmap.query(qs, qg).success for qs, qg in problems)


def figure_png(scene: scenes.Scene, roadmaps: dict) -> bytes:  # type: ignore[type-arg]
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    fig = Figure(figsize=(9.0, 4.6), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(roadmaps))
    for ax, (title, roadmap) in zip(axes, roadmaps.items(), strict=True):
        for x, y, w, h in scenes.PLANAR_BOXES:
            ax.add_patch(Rectangle((x - w / 2, y - h / 2), w, h, color="0.6"))
        nodes = np.asarray(roadmap.nodes)
        ax.add_collection(LineCollection(list(nodes[roadmap.edges]), colors="#3c78d8", lw=0.6))
        ax.plot(nodes[:, 0], nodes[:, 1], ".", color="#222222", ms=3)
        if isinstance(roadmap, VisibilityPRM):
            g = roadmap.guards
            ax.plot(nodes[g, 0], nodes[g, 1], "o", color="#cc0000", ms=5, label="guards")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_title(f"{title}: {len(roadmap)} nodes, {len(roadmap.edges)} edges", fontsize=9)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_aspect("equal")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def main() -> None:
    args = parse_args(__doc__)
    scene = scenes.planar_scene()
    problems = scenes.problems(scene, QUERIES, 0)
    print(f"{scene.description}; {QUERIES} seeded problems (none solved by its straight segment)")

    prm = None
    for n in SIZES:
        space = scene.space()
        candidate = PRM(space, PRMOptions(k=10), rng=1).build(n)
        built = space.checks
        ok = solved(candidate, problems)
        print(
            f"  PRM, {n:4d} samples: {len(candidate):4d} nodes, {len(candidate.edges):5d} edges, {built:6d} checks "
            f"to build; {ok:2d}/{QUERIES} queries solved"
        )
        prm = candidate
        if ok == QUERIES:
            break
    assert prm is not None
    space = scene.space()
    vis = VisibilityPRM(space, VisibilityPRMOptions(max_failures=100), rng=1).build(5000)
    built = space.checks
    ok_vis = solved(vis, problems)
    print(
        f"  Visibility-PRM: {len(vis)} nodes ({len(vis.guards)} guards, {len(vis.connectors)} connectors), "
        f"{len(vis.edges)} edges, {built} checks, {vis.samples} samples; {ok_vis}/{QUERIES} queries solved"
    )
    print(
        f"  → Visibility-PRM keeps {len(prm) / max(len(vis), 1):.0f}× fewer nodes than PRM for the same queries"
    )

    print("\nPRM's edges (each one collision check of a segment) against its nodes:")
    for options, what in (
        (PRMOptions(k=10), "k = 10 nearest"),
        (PRMOptions(connection="radius", radius=0.2), "radius 0.2"),
    ):
        counts = []
        for n in (100, 300):
            roadmap = PRM(scene.space(), options, rng=2).build(n)
            counts.append((len(roadmap), len(roadmap.edges)))
        (n1, e1), (n2, e2) = counts
        slope = np.log(e2 / e1) / np.log(n2 / n1)
        print(f"  {what:15s}: {n1} nodes → {e1} edges, {n2} nodes → {e2} edges: edges ∝ nodes^{slope:.2f}")
    print("  (quadratic only with a fixed radius or all pairs: robokit's §6.4.4 remark, `robokit errata`)")

    png = figure_png(scene, {"PRM": prm, "Visibility-PRM": vis})
    if args.headless:
        print(f"\nthe two roadmaps' picture: {len(png)} bytes of PNG (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch6_prm_vs_visibility.png"
    out.write_bytes(png)
    print(f"\npicture written: {out}")
    from robokit.viewer import Viewer

    def lift(Q: np.ndarray, dz: float = 0.0) -> np.ndarray:
        return np.column_stack([Q[:, 0], Q[:, 1], np.full(len(Q), Z + dz)])

    def view(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.5, -0.7, 1.5), target=(0.5, 0.5, 0.0))
        for name, roadmap, colour, dz in (("prm", prm, 0x3C78D8, 0.0), ("visibility", vis, 0xCC0000, 0.02)):
            nodes = np.asarray(roadmap.nodes)
            E = roadmap.edges
            viewer.add_points(f"{name}_nodes", lift(nodes, dz), color=colour, size=0.012)
            if len(E):
                viewer.add_segments(
                    f"{name}_edges", lift(nodes[E[:, 0]], dz), lift(nodes[E[:, 1]], dz), color=colour
                )

    show(lambda: Viewer(scene.robot), view)


if __name__ == "__main__":
    main()
