"""Combinatorial planning in the plane in the straightforward way (§6.2.2, §6.3.2): the textbook twins.

Same names and signatures as the fast path (:mod:`robokit.planning.minkowski`, :mod:`robokit.planning.cells`,
:mod:`robokit.planning.visibility`), written the way the notes describe them, with no search structure:

- :func:`c_obstacle`: K_o ⊕ (−K_r) as the convex hull of all n·m vertex differences (scipy's qhull),
  O(nm log nm), against the fast O(n + m) sorted edge merge.
- :func:`vertical_decomposition`: the free intervals of every slab between consecutive vertex abscissae,
  found by testing every edge, merged across a slab boundary unless a vertex lies on the interval there (the
  wall of its vertical ray cuts it): O(n²), against the O(n log n) sweep.
- :func:`visibility_graph`: every pair of vertices tested against every edge, O(n³), and :func:`shortest_path`
  by a heapq Dijkstra.
- :func:`plan_cells`: the roadmap of the cells (centroids + wall midpoints) searched by a heapq Dijkstra.

The scene is a :class:`robokit.planning.polygons.PolygonScene` (read duck-typed: its ``rings``,
``ring_component`` and ``check_point``; validated once when it was built). The two result types,
:class:`CellDecomposition` and :class:`VisibilityGraph`, are defined here once and returned by both layers
(like ``DistanceResult`` of Chapter 7); planners return :class:`robokit.results.PlanResult`.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull

from robokit import _validate
from robokit.results import PlanResult

__all__ = [
    "CellDecomposition",
    "VisibilityGraph",
    "c_obstacle",
    "plan_cells",
    "ring_edges",
    "shortest_path",
    "vertical_decomposition",
    "visibility_graph",
]

#: Relative tolerance of the geometric tests (× the scene's size): overlaps of walls, points on edges.
TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class CellDecomposition:
    """The vertical cell decomposition of 𝒞_free (§6.3.2, Figure 6.6) and its roadmap.

    Attributes:
        cells: (c, 4, 2) trapezoids [m]: (x_l, bottom(x_l)), (x_r, bottom(x_r)), (x_r, top(x_r)), (x_l, top(x_l)),
            counter-clockwise (a corner pair coincides where the cell is a triangle).
        bottom, top: (c, 2, 2) the obstacle (or box) edge bounding each cell below and above, as segments
            (left end, right end).
        walls: (w, 2) int: the cells (left, right) each vertical wall joins.
        wall_segments: (w, 2, 2): the free part of the line x = const that the two cells share (bottom, top).
        nodes: (c + w, 2) the roadmap's vertices: the centroids of the cells, then the midpoints of the walls.
        edges: (2w, 2) int: the roadmap's edges, (cell node, wall node), each a straight segment inside the
            (convex) cell.
        component: (c,) int: the connected component of every cell in the roadmap.
        operations: the geometric predicates evaluated (key comparisons of the sweep, ray-edge and slab-edge
            tests of the textbook slabs): the measure of their O(n log n) vs O(n²).
        method: ``"sweep"`` (fast) or ``"slabs"`` (textbook).
    """

    cells: np.ndarray
    bottom: np.ndarray
    top: np.ndarray
    walls: np.ndarray
    wall_segments: np.ndarray
    nodes: np.ndarray
    edges: np.ndarray
    component: np.ndarray
    operations: int
    method: str

    def __post_init__(self) -> None:
        for a in (self.cells, self.bottom, self.top, self.walls, self.wall_segments, self.nodes, self.edges):
            a.setflags(write=False)
        self.component.setflags(write=False)

    def locate(self, p: np.ndarray) -> int:
        """The index of a (closed) cell that holds the point p (2,), or −1 (p not in 𝒞_free)."""
        x, y = float(p[0]), float(p[1])
        c = self.cells
        scale = max(1.0, float(np.abs(c).max())) if len(c) else 1.0
        tol = TOLERANCE * scale
        xl, xr = c[:, 0, 0], c[:, 1, 0]
        inside = (xl - tol <= x) & (x <= xr + tol)
        t = np.clip((x - xl) / (xr - xl), 0.0, 1.0)
        yb = c[:, 0, 1] + t * (c[:, 1, 1] - c[:, 0, 1])
        yt = c[:, 3, 1] + t * (c[:, 2, 1] - c[:, 3, 1])
        inside &= (yb - tol <= y) & (y <= yt + tol)
        hits = np.flatnonzero(inside)
        return int(hits[0]) if hits.size else -1

    def keys(self, decimals: int = 9) -> set[tuple[float, ...]]:
        """The cells as a set of rounded corner tuples: two decompositions are the same up to ordering iff
        their key sets are equal."""
        return {tuple(np.round(cell.ravel(), decimals) + 0.0) for cell in self.cells}


@dataclass(frozen=True, eq=False)
class VisibilityGraph:
    """The visibility graph of the vertices of 𝒞_free's boundary (the C-obstacles' vertices and 𝒞_box's).

    Attributes:
        nodes: (n, 2) the vertices [m], ring after ring (the order of ``PolygonScene.rings``).
        edges: (E, 2) int, i < j, sorted: the pairs whose straight segment lies in 𝒞_free (closed: it may slide
            along an edge or touch a vertex).
        component: (n,) int: the component of 𝒞_free of each node (edges only join nodes of one component).
        operations: segment–edge tests made (the O(n³) of the textbook; the fast one counts the same tests,
            vectorised).
        method: ``"vectorized"`` (fast) or ``"all_pairs"`` (textbook).
    """

    nodes: np.ndarray
    edges: np.ndarray
    component: np.ndarray
    operations: int
    method: str

    def __post_init__(self) -> None:
        for a in (self.nodes, self.edges, self.component):
            a.setflags(write=False)

    def edge_set(self, decimals: int = 9) -> set[tuple[float, ...]]:
        """The edges as a set of rounded (x_i, y_i, x_j, y_j) with (x_i, y_i) < (x_j, y_j) lexicographically."""
        out = set()
        for i, j in self.edges:
            a, b = (
                tuple(np.round(self.nodes[i], decimals) + 0.0),
                tuple(np.round(self.nodes[j], decimals) + 0.0),
            )
            out.add((*min(a, b), *max(a, b)))
        return out


def ring_edges(scene: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The edges of 𝒞_free's boundary: segments (E, 2, 2) (as the rings run, 𝒞_free on their left), the ring of
    each (E,) and the component of each (E,)."""
    segs, ring, comp = [], [], []
    for k, r in enumerate(scene.rings):
        segs.append(np.stack([r, np.roll(r, -1, axis=0)], axis=1))
        ring += [k] * len(r)
        comp += [scene.ring_component[k]] * len(r)
    if not segs:
        return np.zeros((0, 2, 2)), np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    return np.concatenate(segs), np.array(ring, dtype=int), np.array(comp, dtype=int)


# ---------------------------------------------------------------------------------------------------------
# §6.2.2: the C-obstacle
# ---------------------------------------------------------------------------------------------------------


def c_obstacle(robot: Any, obstacle: Any) -> np.ndarray:
    """K_o ⊕ (−K_r) = {y − x | x ∈ K_r, y ∈ K_o}: the hull of every vertex difference (§6.2.2, corrected).

    Args:
        robot: K_r in its own frame (reference point at the origin), convex, (k, 2) CCW vertices or a Polygon.
        obstacle: K_o, convex, (k, 2) CCW vertices or a Polygon.

    Returns:
        (k, 2) CCW vertices (no collinear vertex), starting at the lowest (then leftmost) vertex.
    """
    r, o = (
        _validate._as_float_array(np.asarray(x), name)
        for x, name in ((robot, "robot"), (obstacle, "obstacle"))
    )
    r = _validate.matrix(r, (len(r), 2) if r.ndim == 2 else (-1, 2), "robot")
    o = _validate.matrix(o, (len(o), 2) if o.ndim == 2 else (-1, 2), "obstacle")
    diffs = (o[None, :, :] - r[:, None, :]).reshape(-1, 2)
    v = diffs[ConvexHull(diffs).vertices]  # counter-clockwise for 2-D input
    start = int(np.lexsort((v[:, 0], v[:, 1]))[0])
    return np.roll(v, -start, axis=0)


# ---------------------------------------------------------------------------------------------------------
# §6.3.2: the vertical cell decomposition, by rays and slabs
# ---------------------------------------------------------------------------------------------------------


def _heights(seg: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Heights (c,) of the segments seg (c, 2, 2) (left end first) at the abscissae x (c,) within them, the
    end heights exactly at the ends."""
    (x1, y1), (x2, y2) = seg[:, 0].T, seg[:, 1].T
    with np.errstate(divide="ignore", invalid="ignore"):
        y = y1 + (x - x1) * (y2 - y1) / (x2 - x1)
    return np.where(x == x1, y1, np.where(x == x2, y2, y))


def _centroids(quads: np.ndarray) -> np.ndarray:
    """Centroids (c, 2) of convex quadrilaterals (c, 4, 2) (two corners may coincide)."""
    x, y = quads[..., 0], quads[..., 1]
    xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cross = x * yn - xn * y
    a = cross.sum(axis=1) / 2.0
    safe = np.where(np.abs(a) > 1e-300, a, 1.0)
    c = np.column_stack([((x + xn) * cross).sum(axis=1), ((y + yn) * cross).sum(axis=1)]) / (
        6.0 * safe[:, None]
    )
    return np.where(np.abs(a)[:, None] > 1e-300, c, quads.mean(axis=1))


def _components(n: int, pairs: list[tuple[int, int]]) -> np.ndarray:
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in pairs:
        parent[find(a)] = find(b)
    roots = [find(i) for i in range(n)]
    labels = {r: k for k, r in enumerate(dict.fromkeys(roots))}
    return np.array([labels[r] for r in roots], dtype=int)


def assemble_decomposition(
    records: list[tuple[float, float, np.ndarray, np.ndarray]],
    walls: list[tuple[int, int, float, float, float]],
    operations: int,
    method: str,
) -> CellDecomposition:
    """The :class:`CellDecomposition` of cells (x_l, x_r, bottom segment, top segment) and walls (left cell,
    right cell, x, y_bottom, y_top): the roadmap of centroids and wall midpoints (shared by both layers)."""
    c = len(records)
    xl = np.array([r[0] for r in records], dtype=float)
    xr = np.array([r[1] for r in records], dtype=float)
    bottom = np.array([r[2] for r in records], dtype=float).reshape(c, 2, 2)
    top = np.array([r[3] for r in records], dtype=float).reshape(c, 2, 2)
    cells = np.stack(
        [
            np.column_stack([xl, _heights(bottom, xl)]),
            np.column_stack([xr, _heights(bottom, xr)]),
            np.column_stack([xr, _heights(top, xr)]),
            np.column_stack([xl, _heights(top, xl)]),
        ],
        axis=1,
    ).reshape(c, 4, 2)
    centroids = _centroids(cells).reshape(c, 2)
    w = len(walls)
    wall_pairs = np.array([(a, b) for a, b, *_ in walls], dtype=int).reshape(w, 2)
    wall_segments = np.array([[[x, y0], [x, y1]] for *_, x, y0, y1 in walls]).reshape(w, 2, 2)
    mids = wall_segments.mean(axis=1)
    nodes = np.vstack([centroids, mids])
    edges = np.array(
        [(a, c + k) for k, (a, _) in enumerate(wall_pairs)]
        + [(b, c + k) for k, (_, b) in enumerate(wall_pairs)],
        dtype=int,
    ).reshape(2 * w, 2)
    component = _components(c, [(int(a), int(b)) for a, b in wall_pairs])
    return CellDecomposition(
        cells, bottom, top, wall_pairs, wall_segments, nodes, edges, component, operations, method
    )


def _nonvertical(scene: Any) -> tuple[np.ndarray, np.ndarray]:
    """The non-vertical edges of 𝒞_free's boundary, left end first (E, 2, 2), and whether 𝒞_free lies above."""
    segs = ring_edges(scene)[0]
    keep = segs[:, 0, 0] != segs[:, 1, 0]
    segs = segs[keep]
    free_above = segs[:, 1, 0] > segs[:, 0, 0]  # running rightwards with 𝒞_free on the left: free above
    flip = ~free_above
    segs[flip] = segs[flip][:, ::-1]
    return segs, free_above


def _y_at(seg: np.ndarray, x: float) -> float:
    (x1, y1), (x2, y2) = seg
    if x == x1:
        return float(y1)
    if x == x2:
        return float(y2)
    return float(y1 + (x - x1) * (y2 - y1) / (x2 - x1))


def vertical_decomposition(scene: Any) -> CellDecomposition:
    """The vertical cell decomposition of 𝒞_free by slabs (§6.3.2, textbook: O(n²)).

    The vertex abscissae x₀ < x₁ < … cut the plane into slabs; in every slab the free intervals are found by
    testing every edge (those that span the slab, sorted by height at its middle, a gap being free when
    𝒞_free lies above its lower edge). An interval bounded by the same two edges in neighbouring slabs is
    one cell unless a vertex at their common abscissa lies on it, i.e. the vertical ray cast from that vertex
    stops on these two edges (its wall cuts the cell): every vertex at the boundary is tested against every
    interval. Shared abscissae and vertical edges need nothing special: vertices of equal x are one slab
    boundary, and a vertical edge spans no slab.
    """
    segs, free_above = _nonvertical(scene)
    vertices = np.unique(np.concatenate(scene.rings), axis=0) if scene.rings else np.zeros((0, 2))
    xs = np.unique(vertices[:, 0])
    at_x: dict[float, list[float]] = {}
    for vx, vy in vertices:
        at_x.setdefault(float(vx), []).append(float(vy))
    ops = 0
    records: list[tuple[float, float, np.ndarray, np.ndarray]] = []
    pending: dict[tuple[int, int], float] = {}  # the open cells: (bottom edge, top edge) → x_l
    for i in range(len(xs) - 1):
        x0, x1 = float(xs[i]), float(xs[i + 1])
        xm = 0.5 * (x0 + x1)
        crossing = []
        for e, seg in enumerate(segs):  # every edge tested against the slab
            ops += 1
            if seg[0, 0] <= x0 and seg[1, 0] >= x1:
                crossing.append((_y_at(seg, xm), e))
        crossing.sort()
        gaps = [
            (crossing[k][1], crossing[k + 1][1])
            for k in range(len(crossing) - 1)
            if free_above[crossing[k][1]]
        ]
        current = set(gaps)
        for key in list(pending):  # close the cells that do not continue, or that a vertex at x0 cuts
            b, t = key
            yb, yt = _y_at(segs[b], x0), _y_at(segs[t], x0)
            ops += len(at_x[x0])
            if key not in current or any(yb <= vy <= yt for vy in at_x[x0]):
                records.append((pending.pop(key), x0, segs[b], segs[t]))
        for key in gaps:
            if key not in pending:
                pending[key] = x0
    for key, xl in pending.items():
        records.append((xl, float(xs[-1]), segs[key[0]], segs[key[1]]))
    # the walls: cells closing and opening at one x whose intervals overlap over a positive length
    scale = max(1.0, float(np.abs(vertices).max())) if len(vertices) else 1.0
    walls = []
    by_left: dict[float, list[int]] = {}
    for k, (xl, _, _, _) in enumerate(records):
        by_left.setdefault(xl, []).append(k)
    for a, (_, x, ba, ta) in enumerate(records):
        for b in by_left.get(x, []):
            ops += 1
            lo = max(_y_at(ba, x), _y_at(records[b][2], x))
            hi = min(_y_at(ta, x), _y_at(records[b][3], x))
            if hi - lo > TOLERANCE * scale:
                walls.append((a, b, x, lo, hi))
    return assemble_decomposition(records, walls, ops, "slabs")


def _dijkstra(n: int, adjacency: list[list[tuple[int, float]]], source: int) -> tuple[list[float], list[int]]:
    dist, prev = [math.inf] * n, [-1] * n
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, w in adjacency[u]:
            if d + w < dist[v]:
                dist[v], prev[v] = d + w, u
                heapq.heappush(heap, (d + w, v))
    return dist, prev


def _failure(planner: str, reason: str, nodes: int, ops: int, t0: float) -> PlanResult:
    return PlanResult(
        False, _readonly(np.zeros((0, 2))), math.inf, reason, 1, nodes, ops, time.perf_counter() - t0, planner
    )


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _success(planner: str, path: np.ndarray, nodes: int, ops: int, t0: float) -> PlanResult:
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    return PlanResult(
        True, _readonly(path), length, "solved", 1, nodes, ops, time.perf_counter() - t0, planner
    )


def plan_cells(
    scene: Any, start: Any, goal: Any, *, decomposition: CellDecomposition | None = None
) -> PlanResult:
    """A path from ``start`` to ``goal`` through the roadmap of the vertical cells (§6.3.2): start → the
    centroid of its cell → wall midpoints and centroids → the goal's cell → goal (heapq Dijkstra). Complete:
    ``success=False``, reason ``"no path exists"`` when the two cells are in different components.

    Args:
        scene: a ``PolygonScene``. start, goal: translations (2,) [m] in 𝒞_free.
        decomposition: a decomposition of ``scene`` to reuse (built by :func:`vertical_decomposition` if None).

    Raises:
        OutsideLimits, ConfigurationInCollision, DimensionError, NonFiniteInput: from ``scene.check_point``.
    """
    t0 = time.perf_counter()
    s, g = scene.check_point(start, "start"), scene.check_point(goal, "goal")
    dec = vertical_decomposition(scene) if decomposition is None else decomposition
    name = "vertical_cells (textbook)"
    cs, cg = dec.locate(s), dec.locate(g)
    if cs < 0 or cg < 0:  # pragma: no cover - check_point accepted the points: only rounding lands here
        return _failure(name, "no path exists", len(dec.nodes), dec.operations, t0)
    if dec.component[cs] != dec.component[cg]:
        return _failure(name, "no path exists", len(dec.nodes), dec.operations, t0)
    if cs == cg:
        return _success(name, np.array([s, g]), len(dec.nodes), dec.operations, t0)
    n = len(dec.nodes)
    adjacency: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for a, b in dec.edges:
        w = float(np.linalg.norm(dec.nodes[a] - dec.nodes[b]))
        adjacency[a].append((int(b), w))
        adjacency[b].append((int(a), w))
    _, prev = _dijkstra(n, adjacency, cs)
    route = [cg]
    while route[-1] != cs:
        route.append(prev[route[-1]])
    path = np.vstack([s, dec.nodes[route[::-1]], g])
    return _success(name, path, n, dec.operations, t0)


# ---------------------------------------------------------------------------------------------------------
# The visibility graph and the shortest path
# ---------------------------------------------------------------------------------------------------------


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray, tol: float) -> int:
    v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return 0 if abs(v) <= tol else (1 if v > 0 else -1)


def _in_free(p: np.ndarray, segs: np.ndarray, tol: float) -> bool:
    """p in the closed 𝒞_free: on an edge, or an odd number of boundary crossings of a ray to +x."""
    inside = False
    for (x1, y1), (x2, y2) in segs:
        dx, dy = x2 - x1, y2 - y1
        length2 = dx * dx + dy * dy
        u = ((p[0] - x1) * dx + (p[1] - y1) * dy) / length2
        u = min(max(u, 0.0), 1.0)
        if math.hypot(p[0] - x1 - u * dx, p[1] - y1 - u * dy) <= tol:
            return True
        if (y1 > p[1]) != (y2 > p[1]) and p[0] < x1 + (p[1] - y1) * dx / dy:
            inside = not inside
    return inside


def _visible(
    p: np.ndarray, q: np.ndarray, segs: np.ndarray, points: np.ndarray, tol: float
) -> tuple[bool, int]:
    """The closed segment pq lies in 𝒞_free: it crosses no edge properly, and between the vertices it touches
    each piece's midpoint is in 𝒞_free. Returns (visible, tests made)."""
    ops = 0
    for a, b in segs:
        ops += 1
        o1, o2 = _orient(p, q, a, tol), _orient(p, q, b, tol)
        o3, o4 = _orient(a, b, p, tol), _orient(a, b, q, tol)
        if o1 * o2 < 0 and o3 * o4 < 0:
            return False, ops
    d = q - p
    length2 = max(float(d @ d), 1e-300)  # q = p: a point, visible iff free
    ts = [0.0, 1.0]
    for v in points:
        ops += 1
        u = float((v - p) @ d) / length2
        if 0.0 < u < 1.0 and np.linalg.norm(p + u * d - v) <= tol:
            ts.append(u)
    ts.sort()
    for t_a, t_b in itertools.pairwise(ts):
        if t_b - t_a > 1e-12 and not _in_free(p + 0.5 * (t_a + t_b) * d, segs, tol):
            return False, ops
    return True, ops


def visibility_graph(scene: Any) -> VisibilityGraph:
    """The visibility graph of 𝒞_free's boundary vertices: every pair tested against every edge (O(n³)).

    Nodes of different components of 𝒞_free are never joined (a segment through a point where two
    C-obstacles touch would join them with zero clearance: the decomposition does not count such a contact
    either).
    """
    segs, _, comp = ring_edges(scene)
    nodes = segs[:, 0].copy() if len(segs) else np.zeros((0, 2))
    scale = max(1.0, float(np.abs(nodes).max())) if len(nodes) else 1.0
    tol = TOLERANCE * scale
    edges, ops = [], 0
    for i, j in itertools.combinations(range(len(nodes)), 2):
        if comp[i] != comp[j] or np.array_equal(nodes[i], nodes[j]):
            continue
        ok, k = _visible(nodes[i], nodes[j], segs, nodes, tol)
        ops += k
        if ok:
            edges.append((i, j))
    return VisibilityGraph(nodes, np.array(edges, dtype=int).reshape(-1, 2), comp.copy(), ops, "all_pairs")


def shortest_path(scene: Any, start: Any, goal: Any, *, graph: VisibilityGraph | None = None) -> PlanResult:
    """The shortest path from ``start`` to ``goal`` in the closed 𝒞_free (§6.3.2): the visibility graph with
    start and goal added (each tested against every edge), searched by a heapq Dijkstra. Complete: reason
    ``"no path exists"`` when they are in different components of 𝒞_free.

    Raises:
        OutsideLimits, ConfigurationInCollision, DimensionError, NonFiniteInput: from ``scene.check_point``.
    """
    t0 = time.perf_counter()
    s, g = scene.check_point(start, "start"), scene.check_point(goal, "goal")
    vg = visibility_graph(scene) if graph is None else graph
    name = "visibility_graph (textbook)"
    cs, cg = scene.component_of(s), scene.component_of(g)
    segs = ring_edges(scene)[0]
    scale = max(1.0, float(np.abs(vg.nodes).max())) if len(vg.nodes) else 1.0
    tol = TOLERANCE * scale
    n = len(vg.nodes)
    if cs != cg:
        return _failure(name, "no path exists", n + 2, vg.operations, t0)
    nodes = np.vstack([vg.nodes, s, g])
    adjacency: list[list[tuple[int, float]]] = [[] for _ in range(n + 2)]

    def link(a: int, b: int) -> None:
        w = float(np.linalg.norm(nodes[a] - nodes[b]))
        adjacency[a].append((b, w))
        adjacency[b].append((a, w))

    for i, j in vg.edges:
        link(int(i), int(j))
    ops = vg.operations
    for k, c in ((n, cs), (n + 1, cg)):
        for i in range(n):
            if vg.component[i] == c:
                ok, m = _visible(nodes[k], nodes[i], segs, vg.nodes, tol)
                ops += m
                if ok:
                    link(k, i)
    ok, m = _visible(s, g, segs, vg.nodes, tol) if not np.array_equal(s, g) else (True, 0)
    ops += m
    if ok:
        link(n, n + 1)
    dist, prev = _dijkstra(n + 2, adjacency, n)
    if not math.isfinite(dist[n + 1]):  # pragma: no cover - one component of a polygon is path-connected
        return _failure(name, "no path exists", n + 2, ops, t0)
    route = [n + 1]
    while route[-1] != n:
        route.append(prev[route[-1]])
    return _success(name, nodes[route[::-1]], n + 2, ops, t0)
