"""C-obstacles of a translating robot: the Minkowski sum K_o ⊕ (−K_r) (§6.2.2 and its erratum).

With K_r in its own frame (reference point at the origin), t + K_r meets K_o iff t = y − x for some
x ∈ K_r, y ∈ K_o, i.e. t ∈ K_o ⊕ (−K_r) (the printed K_r + K_o is right only for a robot symmetric about its
reference point: ``robokit.errata.chapter7``, §6.2.2). For convex polygons of n and m vertices the sum is the
convex polygon whose edges are those of both, sorted by angle: :func:`minkowski_sum` merges the two edge
sequences in O(n + m) [de Berg et al. 2008, ch. 13.3] [Lozano-Pérez 1983]. Non-convex shapes are unions of
convex parts (:meth:`Polygon.convex_parts`), and the C-obstacle of a union is the union of the pairwise sums
(:func:`c_obstacles`; the union itself is taken by shapely in :class:`~robokit.planning.polygons.PolygonScene`).
The textbook twin (:func:`robokit.textbook.combinatorial.c_obstacle`) takes the convex hull of all n·m vertex
differences, O(nm log nm).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from robokit.errors import InvalidArgument
from robokit.planning.polygons import Polygon, as_polygon

__all__ = ["c_obstacle", "c_obstacles", "minkowski_sum"]


def _start(v: np.ndarray) -> int:
    """Index of the lowest vertex (min y, then min x): where the edge angles start at their smallest."""
    return int(np.lexsort((v[:, 0], v[:, 1]))[0])


def _strictly_convex(v: np.ndarray) -> np.ndarray:
    """The vertices without the collinear ones (a convex CCW polygon)."""
    prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
    turn = (v[:, 0] - prev[:, 0]) * (nxt[:, 1] - v[:, 1]) - (v[:, 1] - prev[:, 1]) * (nxt[:, 0] - v[:, 0])
    scale = float(np.ptp(v, axis=0).max())
    return v[turn > 1e-14 * scale * scale]


def _half(e: np.ndarray) -> int:
    """0 for edge directions of angle in [0, π), 1 for [π, 2π)."""
    return 0 if (e[1] > 0 or (e[1] == 0 and e[0] > 0)) else 1


def _merge(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, int]:
    """P ⊕ Q of two strictly convex CCW vertex arrays, and the number of angle comparisons made."""
    P, Q = np.roll(P, -_start(P), axis=0), np.roll(Q, -_start(Q), axis=0)
    eP, eQ = np.roll(P, -1, axis=0) - P, np.roll(Q, -1, axis=0) - Q
    n, m = len(P), len(Q)
    out = [P[0] + Q[0]]
    i = j = comparisons = 0
    while i < n or j < m:
        if j == m:
            take = 0
        elif i == n:
            take = 1
        else:  # the edge of smaller polar angle (both sequences start at the angle just above 0)
            comparisons += 1
            hp, hq = _half(eP[i]), _half(eQ[j])
            if hp != hq:
                take = 0 if hp < hq else 1
            else:
                c = eP[i, 0] * eQ[j, 1] - eP[i, 1] * eQ[j, 0]
                take = 0 if c > 0 else 1 if c < 0 else 2  # 2: parallel, take both at once
        if take == 0:
            step, i = eP[i], i + 1
        elif take == 1:
            step, j = eQ[j], j + 1
        else:
            step, i, j = eP[i] + eQ[j], i + 1, j + 1
        out.append(out[-1] + step)
    return _strictly_convex(np.array(out[:-1])), comparisons


def minkowski_sum(P: Any, Q: Any) -> np.ndarray:
    """P ⊕ Q = {p + q | p ∈ P, q ∈ Q} of two convex polygons, by merging their edges sorted by angle.

    Args:
        P, Q: convex :class:`~robokit.planning.polygons.Polygon` or (k, 2) CCW vertices [m].

    Returns:
        (k, 2) CCW vertices, strictly convex (no collinear vertex), starting at the lowest (then leftmost).

    Raises:
        InvalidArgument: a polygon that is not convex (use :func:`c_obstacles`, which splits it), or any
            :class:`~robokit.planning.polygons.Polygon` error.
    """
    p, q = as_polygon(P, "P"), as_polygon(Q, "Q")
    for poly in (p, q):
        if not poly.convex:
            raise InvalidArgument(f"{poly.name}: not convex (split it: Polygon.convex_parts, or c_obstacles)")
    return _merge(_strictly_convex(p.vertices), _strictly_convex(q.vertices))[0]


def c_obstacle(robot: Any, obstacle: Any) -> np.ndarray:
    """The C-obstacle of a convex obstacle for a convex robot translated without rotating: K_o ⊕ (−K_r).

    Args:
        robot: K_r in its own frame (reference point at the origin), convex, Polygon or (k, 2) CCW [m].
        obstacle: K_o, convex, Polygon or (k, 2) CCW [m].

    Returns:
        (k, 2) CCW vertices of {t | (t + K_r) ∩ K_o ≠ ∅} (closed), strictly convex, lowest vertex first.
        O(n + m) (sorted edge merge; −K_r is K_r rotated by π, still CCW).
    """
    r, o = as_polygon(robot, "robot"), as_polygon(obstacle, "obstacle")
    return minkowski_sum(o, Polygon(-r.vertices, name="−robot"))


def c_obstacles(robot: Any, obstacles: Sequence[Any]) -> tuple[tuple[np.ndarray, ...], ...]:
    """Per obstacle, the convex pieces of its C-obstacle: K_o,i ⊕ (−K_r,j) over the convex parts i of the
    obstacle and j of the robot (None: a point robot, the pieces are the obstacle's convex parts).

    The C-obstacle of an obstacle is the union of its pieces (exact: ⊕ distributes over ∪).
    """
    robot_parts: tuple[Polygon, ...] | None = None
    if robot is not None:
        robot_parts = tuple(
            Polygon(-p.vertices, name="−robot") for p in as_polygon(robot, "robot").convex_parts()
        )
    out = []
    for k, obstacle in enumerate(obstacles):
        parts = as_polygon(obstacle, f"obstacles[{k}]").convex_parts()
        if robot_parts is None:
            out.append(tuple(_strictly_convex(p.vertices) for p in parts))
        else:
            out.append(
                tuple(
                    _merge(_strictly_convex(p.vertices), _strictly_convex(r.vertices))[0]
                    for p in parts
                    for r in robot_parts
                )
            )
    return tuple(out)
