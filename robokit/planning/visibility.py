"""The visibility graph of the C-obstacles and the shortest path of a translating robot (§6.3.2).

In the closed free space 𝒞_free of a polygonal scene, a shortest path from start to goal is a polyline whose
inner vertices are vertices of 𝒞_free's boundary (reflex corners of 𝒞_free: convex corners of the
C-obstacles), each of its segments in 𝒞_free [Lozano-Pérez, Wesley 1979] [de Berg et al. 2008, ch. 15]. So the
graph of the mutually visible boundary vertices, with start and goal added, holds it, and Dijkstra's
algorithm (scipy.sparse.csgraph) finds it: the planner is complete (it reports ``"no path exists"`` when
start and goal lie in different components of 𝒞_free) and optimal.

A segment pq is visible (lies in the closed 𝒞_free) iff it crosses no boundary edge properly and, between
the boundary vertices it passes through, each piece's midpoint is in 𝒞_free (sliding along an edge or
touching a vertex is allowed). Here the tests of one vertex against all the others and all the edges are
numpy arrays: O(n) pairs × O(n) edges per vertex, O(n³) operations in all, vectorised — the same predicates
as the textbook twin (:func:`robokit.textbook.combinatorial.visibility_graph`, three Python loops). Lee's
rotational sweep, O(n² log n) [de Berg et al. 2008, ch. 15.2], is not implemented.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from robokit.planning.polygons import PolygonScene
from robokit.results import PlanResult
from robokit.textbook.combinatorial import TOLERANCE, VisibilityGraph, ring_edges

__all__ = ["VisibilityGraph", "shortest_path", "visibility_graph"]


def _sign(v: np.ndarray, tol: float) -> np.ndarray:
    return np.where(np.abs(v) <= tol, 0, np.sign(v)).astype(np.int8)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


def _in_free(points: np.ndarray, segs: np.ndarray, tol: float) -> np.ndarray:
    """(k,) bool: each point in the closed 𝒞_free (on an edge, or an odd number of crossings to +x)."""
    A, B = segs[:, 0], segs[:, 1]
    d = B - A
    P = points[:, None, :]
    u = np.clip(np.einsum("kej,ej->ke", P - A, d) / np.einsum("ej,ej->e", d, d), 0.0, 1.0)
    on = np.linalg.norm(P - (A + u[..., None] * d), axis=2) <= tol
    y = points[:, 1:2]
    straddle = (A[:, 1] > y) != (B[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = A[:, 0] + (y - A[:, 1]) * d[:, 0] / d[:, 1]
    crossings = np.sum(straddle & (points[:, 0:1] < x_cross), axis=1)
    return on.any(axis=1) | (crossings % 2 == 1)


def _visible_from(
    p: np.ndarray, Q: np.ndarray, segs: np.ndarray, vertices: np.ndarray, tol: float
) -> tuple[np.ndarray, int]:
    """(m,) bool: which segments p → Q[k] lie in the closed 𝒞_free; and the tests made (m × (edges + vertices))."""
    m = len(Q)
    if m == 0:
        return np.zeros(0, dtype=bool), 0
    A, B = segs[None, :, 0], segs[None, :, 1]
    P = np.broadcast_to(p, Q.shape)[:, None, :]
    Qb = Q[:, None, :]
    o1, o2 = _sign(_cross(P, Qb, A), tol), _sign(_cross(P, Qb, B), tol)
    o3, o4 = _sign(_cross(A, B, P), tol), _sign(_cross(A, B, Qb), tol)
    ok = ~np.any((o1 * o2 < 0) & (o3 * o4 < 0), axis=1)
    d = Q - p  # (m, 2)
    length2 = np.maximum(np.einsum("kj,kj->k", d, d), 1e-300)  # q = p: a point, visible iff free
    u = np.einsum("vj,kj->kv", vertices - p, d) / length2[:, None]  # (m, V)
    foot = p + u[..., None] * d[:, None, :]
    touch = (u > 0.0) & (u < 1.0) & (np.linalg.norm(foot - vertices[None], axis=2) <= tol)
    mids, owner = [], []
    for k in np.flatnonzero(ok):
        ts = np.concatenate([[0.0], np.sort(u[k, touch[k]]), [1.0]])
        for a, b in itertools.pairwise(ts.tolist()):
            if b - a > 1e-12:
                mids.append(p + 0.5 * (a + b) * d[k])
                owner.append(k)
    if mids:
        free = _in_free(np.array(mids), segs, tol)
        blocked = np.unique(np.array(owner)[~free])
        ok[blocked] = False
    return ok, m * (segs.shape[0] + len(vertices))


def visibility_graph(scene: PolygonScene) -> VisibilityGraph:
    """The visibility graph of the vertices of 𝒞_free's boundary (C-obstacle and 𝒞_box vertices).

    Returns:
        a :class:`~robokit.textbook.combinatorial.VisibilityGraph` (``method="vectorized"``): nodes in the
        order of the scene's rings, the visible pairs (i < j, within one component of 𝒞_free), and the
        segment–edge and segment–vertex tests made.
    """
    segs, _, comp = ring_edges(scene)
    nodes = segs[:, 0].copy() if len(segs) else np.zeros((0, 2))
    scale = max(1.0, float(np.abs(nodes).max())) if len(nodes) else 1.0
    tol = TOLERANCE * scale
    edges, ops = [], 0
    for i in range(len(nodes)):
        J = np.arange(i + 1, len(nodes))
        J = J[(comp[J] == comp[i]) & np.any(nodes[J] != nodes[i], axis=1)]
        ok, k = _visible_from(nodes[i], nodes[J], segs, nodes, tol)
        ops += k
        edges += [(i, int(j)) for j in J[ok]]
    return VisibilityGraph(nodes, np.array(edges, dtype=int).reshape(-1, 2), comp.copy(), ops, "vectorized")


def shortest_path(
    scene: PolygonScene, start: Any, goal: Any, *, graph: VisibilityGraph | None = None
) -> PlanResult:
    """The shortest path from ``start`` to ``goal`` in the closed 𝒞_free, through the visibility graph.

    Args:
        scene: the :class:`~robokit.planning.polygons.PolygonScene`.
        start, goal: translations (2,) [m] of the robot's reference point, in 𝒞_free.
        graph: the scene's visibility graph to reuse for many queries (built here if None).

    Returns:
        :class:`robokit.results.PlanResult`: ``path`` (k, 2) (start, boundary vertices, goal), ``length`` the
        Euclidean length (the shortest), ``nodes`` (graph nodes + 2), ``collision_checks`` (segment tests),
        ``planner="visibility_graph"``; ``success=False``, reason ``"no path exists"`` when start and goal are
        in different components of 𝒞_free.

    Raises:
        OutsideLimits: start or goal outside 𝒞_box. ConfigurationInCollision: the robot there overlaps an
            obstacle (``pair`` names it). DimensionError, NonFiniteInput, InvalidArgument: not 2 numbers.
    """
    t0 = time.perf_counter()
    s, g = scene.check_point(start, "start"), scene.check_point(goal, "goal")
    vg = visibility_graph(scene) if graph is None else graph
    n = len(vg.nodes)
    cs, cg = scene.component_of(s), scene.component_of(g)

    def result(success: bool, path: np.ndarray, reason: str, ops: int) -> PlanResult:
        path.setflags(write=False)
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if success else math.inf
        return PlanResult(
            success, path, length, reason, 1, n + 2, ops, time.perf_counter() - t0, "visibility_graph"
        )

    if cs != cg:
        return result(False, np.zeros((0, 2)), "no path exists", vg.operations)
    segs = ring_edges(scene)[0]
    scale = max(1.0, float(np.abs(vg.nodes).max())) if n else 1.0
    tol = TOLERANCE * scale
    nodes = np.vstack([vg.nodes, s, g])
    pairs = [vg.edges]
    ops = vg.operations
    for k, c in ((n, cs), (n + 1, cg)):
        J = np.flatnonzero(vg.component == c)
        ok, m = _visible_from(nodes[k], vg.nodes[J], segs, vg.nodes, tol)
        ops += m
        pairs.append(np.column_stack([np.full(int(ok.sum()), k), J[ok]]))
    if np.array_equal(s, g):
        return result(True, np.array([s, g]), "solved", ops)
    ok, m = _visible_from(s, g[None], segs, vg.nodes, tol)
    ops += m
    if ok[0]:
        pairs.append(np.array([[n, n + 1]]))
    E = np.concatenate(pairs).astype(int)
    w = np.maximum(np.linalg.norm(nodes[E[:, 0]] - nodes[E[:, 1]], axis=1), 1e-300)  # 0 would be no edge
    graph_ = coo_matrix((w, (E[:, 0], E[:, 1])), shape=(n + 2, n + 2)).tocsr()
    dist, pred = dijkstra(graph_, directed=False, indices=n, return_predecessors=True)
    if not math.isfinite(dist[n + 1]):  # pragma: no cover - one component of 𝒞_free is path-connected
        return result(False, np.zeros((0, 2)), "no path exists", ops)
    route = [n + 1]
    while route[-1] != n:
        route.append(int(pred[route[-1]]))
    return result(True, nodes[route[::-1]], "solved", ops)
