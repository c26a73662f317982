"""The vertical cell decomposition of 𝒞_free by plane sweep, its roadmap and a complete path query (§6.3.2).

§6.3.2 "Sweep": the vertices are sorted by abscissa and handled from left to right while a vertically sorted
list of the edges that cross the sweep line is maintained [de Berg et al. 2008, ch. 6 and 13]
[Chazelle 1987]. At each event abscissa x the free cells whose closed vertical interval holds a vertex at x
are closed there (their right wall is on the line x), the edges ending at x leave the list, those starting at
x enter it, and new cells open in the free gaps that hold a vertex. A cell is a trapezoid bounded by one edge
below, one above, and two vertical walls; two cells are neighbours where the wall between them has a free
part of positive length. The roadmap (§6.3.2 "Principle") joins the centroid of each cell to the midpoints
of its walls: every roadmap edge is a straight segment inside a convex cell, so it lies in 𝒞_free.

Degenerate inputs (vertical edges, several vertices with one abscissa) are handled by processing all the
vertices of one abscissa as one event (equivalently, the symbolic shear x' = x + εy of de Berg et al., ch. 6.3,
in which no two vertices share an x): a vertical edge spans no slab and never enters the list; its two
vertices close and open cells like any others.

**Complexity, honestly.** The events are sorted once, O(n log n). The sweep-line list is a Python list
sorted by the height of each edge at the current x (``bisect`` with a key evaluated at the current x; the
relative order of two edges never changes while both cross the line, since the boundary of 𝒞_free does not
self-cross). Every search is O(log n) key comparisons, so the comparisons — the geometric predicates,
counted in ``CellDecomposition.operations`` — are O(n log n). A list insertion or deletion moves O(s)
pointers (s ≤ n the edges crossing the line, a C ``memmove``): O(n²) pointer moves in the worst case, with
a constant so small that it is invisible at the sizes planned here (and s ~ √n for scattered obstacles). A
balanced search tree would make the moves O(log n) too (``sortedcontainers.SortedKeyList`` would not do: it
caches each key, and the key — the height at the current x — changes as the line moves; its ``SortedList`` of
edge objects comparing themselves at the current x would, bounding the moves by its load factor, for a
dependency that the sizes planned here do not call for). The textbook twin
(:func:`robokit.textbook.combinatorial.vertical_decomposition`) tests every edge in every slab: O(n²)
predicates.
"""

from __future__ import annotations

import math
import time
from bisect import bisect_left, bisect_right
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from robokit.planning.polygons import PolygonScene
from robokit.results import PlanResult
from robokit.textbook.combinatorial import TOLERANCE, CellDecomposition, assemble_decomposition, ring_edges

__all__ = ["CellDecomposition", "plan_cells", "vertical_decomposition"]


def vertical_decomposition(scene: PolygonScene) -> CellDecomposition:
    """The vertical cell decomposition of 𝒞_free of ``scene`` by a left-to-right plane sweep (§6.3.2).

    Returns:
        a :class:`~robokit.textbook.combinatorial.CellDecomposition` (``method="sweep"``): the trapezoids,
        their walls, the roadmap (centroids then wall midpoints) and its components; ``operations`` counts
        the key comparisons of the sweep.
    """
    segs_all = ring_edges(scene)[0]
    keep = segs_all[:, 0, 0] != segs_all[:, 1, 0] if len(segs_all) else np.zeros(0, dtype=bool)
    segs = segs_all[keep].copy()
    free_above = segs[:, 1, 0] > segs[:, 0, 0]  # a ring runs with 𝒞_free on its left
    segs[~free_above] = segs[~free_above][:, ::-1]  # every edge left end first
    X1, Y1, X2, Y2 = (segs[:, i, j].tolist() for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    S = [(y2 - y1) / (x2 - x1) for x1, y1, x2, y2 in zip(X1, Y1, X2, Y2, strict=True)]
    up = free_above.tolist()
    # events: the distinct vertices, grouped by abscissa, with the edges starting and ending at each x
    vertices = np.unique(segs_all[:, 0], axis=0) if len(segs_all) else np.zeros((0, 2))
    starts: dict[float, list[int]] = {}
    ends: dict[float, list[int]] = {}
    for e in range(len(segs)):
        starts.setdefault(X1[e], []).append(e)
        ends.setdefault(X2[e], []).append(e)
    order = np.lexsort((vertices[:, 1], vertices[:, 0]))  # by x, then y: O(n log n)
    groups: list[tuple[float, list[float]]] = []
    for vx, vy in vertices[order].tolist():
        if groups and groups[-1][0] == vx:
            groups[-1][1].append(vy)
        else:
            groups.append((vx, [vy]))

    ops = 0
    x = 0.0

    def y_at(e: int) -> float:
        if x == X2[e]:
            return Y2[e]
        if x == X1[e]:
            return Y1[e]
        return Y1[e] + (x - X1[e]) * S[e]

    def key_left(e: int) -> tuple[float, float]:  # the order just left of x: by height, then by −slope
        nonlocal ops
        ops += 1
        return (y_at(e), -S[e])

    def key_right(e: int) -> tuple[float, float]:  # the order just right of x: by height, then by slope
        nonlocal ops
        ops += 1
        return (y_at(e), S[e])

    status: list[int] = []  # the edges crossing the sweep line, bottom to top
    open_cells: dict[int, tuple[float, int]] = {}  # lower edge of a free gap → (x_l, id) of its open cell
    records: dict[int, tuple[float, float, np.ndarray, np.ndarray]] = {}  # id → (x_l, x_r, bottom, top)
    walls: list[tuple[int, int, float, float, float]] = []
    scale = max(1.0, float(np.abs(vertices).max())) if len(vertices) else 1.0
    tol = TOLERANCE * scale

    def gaps(ys: list[float], key: Any) -> list[int]:
        """Indices g of the free gaps (between status[g − 1] and status[g]) whose closed interval at x holds
        one of the heights ys (sorted), in order, without repetition."""
        out: list[int] = []
        for yv in ys:
            lo = bisect_left(status, (yv, -math.inf), key=key)
            hi = bisect_right(status, (yv, math.inf), key=key)
            for g in range(max(lo, 1), min(hi, len(status) - 1) + 1):
                if up[status[g - 1]] and (not out or g > out[-1]):
                    out.append(g)
        return out

    for x, ys in groups:
        # 1. close the cells whose interval at x holds a vertex (their right wall is on the line x)
        closed = []
        for g in gaps(ys, key_left):
            lower, upper = status[g - 1], status[g]
            xl, cid = open_cells.pop(lower)
            records[cid] = (xl, x, segs[lower], segs[upper])
            closed.append((cid, y_at(lower), y_at(upper)))
        # 2. the edges ending at x leave the list; 3. those starting at x enter it
        for e in ends.get(x, []):
            i = bisect_left(status, (Y2[e], -S[e]), key=key_left)
            while status[i] != e:
                i += 1
            del status[i]
        for e in starts.get(x, []):
            status.insert(bisect_left(status, (Y1[e], S[e]), key=key_right), e)
        # 4. open a cell in every free gap that holds a vertex
        opened = []
        for g in gaps(ys, key_right):
            lower, upper = status[g - 1], status[g]
            cid = len(open_cells) + len(records)
            open_cells[lower] = (x, cid)
            opened.append((cid, y_at(lower), y_at(upper)))
        # 5. walls: the closed and the opened intervals (each sorted by height, disjoint) that overlap
        i = j = 0
        while i < len(closed) and j < len(opened):
            ops += 1
            a, ya0, ya1 = closed[i]
            b, yb0, yb1 = opened[j]
            lo, hi = max(ya0, yb0), min(ya1, yb1)
            if hi - lo > tol:
                walls.append((a, b, x, lo, hi))
            if ya1 < yb1:
                i += 1
            else:
                j += 1
    # cells still open at the end are bounded by edges that end at the last x: none (every gap closes)
    ids = sorted(records)
    renumber = {cid: k for k, cid in enumerate(ids)}
    return assemble_decomposition(
        [records[cid] for cid in ids],
        [(renumber[a], renumber[b], wx, lo, hi) for a, b, wx, lo, hi in walls],
        ops,
        "sweep",
    )


def plan_cells(
    scene: PolygonScene, start: Any, goal: Any, *, decomposition: CellDecomposition | None = None
) -> PlanResult:
    """A path from ``start`` to ``goal`` through the roadmap of the vertical cells (§6.3.2).

    start → the centroid of its cell → the wall midpoints and centroids of the cells crossed → the centroid
    of the goal's cell → goal, the shortest such route in the roadmap (scipy.sparse.csgraph Dijkstra). Every
    segment lies in one convex cell, hence in 𝒞_free. Complete: when start and goal lie in different
    components of 𝒞_free the result is ``success=False`` with reason ``"no path exists"`` (a roadmap of the
    vertical decomposition connects exactly the cells of one component).

    Args:
        scene: the :class:`~robokit.planning.polygons.PolygonScene`.
        start, goal: translations (2,) [m] of the robot's reference point, in 𝒞_free.
        decomposition: the scene's decomposition to reuse for many queries (built here if None).

    Returns:
        :class:`robokit.results.PlanResult`: ``path`` (k, 2), ``length`` (Euclidean), ``nodes`` (roadmap
        nodes), ``collision_checks`` (the sweep's comparisons), ``planner="vertical_cells"``.

    Raises:
        OutsideLimits: start or goal outside 𝒞_box. ConfigurationInCollision: the robot there overlaps an
            obstacle (``pair`` names it). DimensionError, NonFiniteInput, InvalidArgument: not 2 numbers.
    """
    t0 = time.perf_counter()
    s, g = scene.check_point(start, "start"), scene.check_point(goal, "goal")
    dec = vertical_decomposition(scene) if decomposition is None else decomposition
    n = len(dec.nodes)

    def result(success: bool, path: np.ndarray, reason: str) -> PlanResult:
        path.setflags(write=False)
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if success else math.inf
        return PlanResult(
            success, path, length, reason, 1, n, dec.operations, time.perf_counter() - t0, "vertical_cells"
        )

    cs, cg = dec.locate(s), dec.locate(g)
    if cs < 0 or cg < 0 or dec.component[cs] != dec.component[cg]:
        return result(False, np.zeros((0, 2)), "no path exists")
    if cs == cg:
        return result(True, np.array([s, g]), "solved")
    a, b = dec.edges[:, 0], dec.edges[:, 1]
    w = np.linalg.norm(dec.nodes[a] - dec.nodes[b], axis=1)
    graph = coo_matrix((w, (a, b)), shape=(n, n)).tocsr()
    _, pred = dijkstra(graph, directed=False, indices=cs, return_predecessors=True)
    route = [cg]
    while route[-1] != cs:
        route.append(int(pred[route[-1]]))
    return result(True, np.vstack([s, dec.nodes[route[::-1]], g]), "solved")
