"""Nearest neighbours in C (§6.4.4–6.4.5): exact, by brute force or by a KD-tree on an embedding.

Planners ask for the nearest node of a tree (RRT), the k nearest or those within a radius (PRM, RRT*), in the
metric d of :class:`~robokit.planning.space.ConfigurationSpace` (a weighted norm of ``pin.difference``: the
short way round S¹, log₆ on SE(3)). Two methods, with the same answers:

- ``"brute"``: d to every point, vectorised (:meth:`ConfigurationSpace.distances`), O(n) per query.
- ``"kdtree"``: scipy's ``cKDTree`` [Bentley 1975] on the embedding e of
  :meth:`ConfigurationSpace.embedding`, a 1-Lipschitz map (‖e(a) − e(b)‖ ≤ d(a, b)), so the ball of radius r
  about e(q) holds every point within d ≤ r of q. A k-nearest query takes the k nearest in the embedding and
  the newest points (below), computes their exact distances, and lets r be the k-th smallest: every one of the
  true k nearest lies within d ≤ r, hence in that ball; the ball's points are re-ranked by d. Answers are
  exact (on Euclidean coordinates the embedding is an isometry and the ball holds only ties). The tree is
  rebuilt when the points added since the last build exceed a quarter of those in it (amortised O(log n) per
  point); the newest points are searched by brute force meanwhile, and so are all of them while they are
  fewer than ``tree_min_points`` (a scipy query costs tens of µs: the vectorised metric is faster on small sets).

Ties are broken by the smaller index in both methods. The query methods are raw (no validation of q; pass
float64 arrays of shape (nq,)): a planner calls them in its inner loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from robokit import _validate
from robokit.errors import InvalidArgument
from robokit.planning.space import ConfigurationSpace

__all__ = ["METHODS", "NearestNeighbors"]

#: The methods of :class:`NearestNeighbors`.
METHODS = ("kdtree", "brute")
#: Below this many points the KD-tree method searches by brute force only: faster there (measured: a query
#: of a free-flyer's tree, its ball and the re-ranking cost as much as the vectorised metric on ~2000 rows).
TREE_MIN_POINTS = 2048
#: The same threshold for a space of Euclidean coordinates only (no S¹, SO(3), SE(3), SE(2) blocks), whose
#: metric is cheapest (the 9-D Panda: brute force and the tree break even near 4000 points).
TREE_MIN_POINTS_EUCLIDEAN = 4096
#: Rebuild the tree when the points outside it exceed this fraction of those in it.
REBUILD_FRACTION = 0.25
# ball radii are widened by this relative slack so that points at exactly the k-th distance are not lost to
# the rounding of the embedding's distances
_SLACK = 1e-9


def _ranked(idx: np.ndarray, dist: np.ndarray, k: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``idx``, ``dist`` sorted by distance then index (the first ``k`` of them)."""
    order = np.lexsort((idx, dist))
    if k is not None:
        order = order[:k]
    return idx[order], dist[order]


class NearestNeighbors:
    """The points of C added so far, with exact nearest, k-nearest and radius queries (module docstring).

    Args:
        space: the configuration space whose metric is used.
        method: ``"kdtree"`` (default) or ``"brute"``.
        tree_min_points: the KD-tree method searches by brute force below this many points (default
            :data:`TREE_MIN_POINTS`, or :data:`TREE_MIN_POINTS_EUCLIDEAN` for a Euclidean space); an int ≥ 1.

    Attributes:
        space, method. points: read-only (n, nq) view of the points, in the order added (index = row).

    Raises:
        InvalidArgument: ``space`` not a ConfigurationSpace, unknown ``method``, a bad ``tree_min_points``.
    """

    def __init__(
        self, space: ConfigurationSpace, *, method: str = "kdtree", tree_min_points: int | None = None
    ) -> None:
        if not isinstance(space, ConfigurationSpace):
            raise InvalidArgument(
                f"space: expected a robokit.planning.ConfigurationSpace, received {type(space).__name__}"
            )
        self.space = space
        self.method: str = _validate.choice(method, METHODS, "method")
        if tree_min_points is None:
            euclidean = space.embedding_dimension == space.nv and space.nq == space.nv
            tree_min_points = TREE_MIN_POINTS_EUCLIDEAN if euclidean else TREE_MIN_POINTS
        self.tree_min_points = _validate.integer(tree_min_points, "tree_min_points", minimum=1)
        self._Q = np.empty((16, space.nq))
        self._n = 0
        self._tree: Any = None
        self._in_tree = 0  # points [0, _in_tree) are in the tree

    def __len__(self) -> int:
        return self._n

    @property
    def points(self) -> np.ndarray:
        """Read-only (n, nq) view of the points (row i: the point of index i)."""
        view = self._Q[: self._n]
        view.setflags(write=False)
        return view

    # -- adding ----------------------------------------------------------------------------------------------
    def _reserve(self, extra: int) -> None:
        need = self._n + extra
        if need > self._Q.shape[0]:
            grown = np.empty((max(need, 2 * self._Q.shape[0]), self.space.nq))
            grown[: self._n] = self._Q[: self._n]
            self._Q = grown

    def add(self, q: np.ndarray) -> int:
        """Add the point q (nq,); returns its index. Raw."""
        if self._n == self._Q.shape[0]:
            self._reserve(1)
        self._Q[self._n] = q
        self._n += 1
        return self._n - 1

    def extend(self, Q: np.ndarray) -> np.ndarray:
        """Add the rows of Q (m, nq); returns their indices (m,). Raw."""
        Q = np.atleast_2d(Q)
        m = Q.shape[0]
        self._reserve(m)
        self._Q[self._n : self._n + m] = Q
        self._n += m
        return np.arange(self._n - m, self._n)

    def _maybe_rebuild(self) -> None:
        n = self._n
        if self.method != "kdtree" or n < self.tree_min_points:
            return
        if self._tree is None or n - self._in_tree > REBUILD_FRACTION * self._in_tree:
            self._tree = cKDTree(self.space.embedding(self._Q[:n]))
            self._in_tree = n

    # -- queries ---------------------------------------------------------------------------------------------
    def _all(self, q: np.ndarray) -> np.ndarray:
        return self.space.distances(self._Q[: self._n], q)

    def nearest(self, q: np.ndarray) -> tuple[int, float]:
        """(index, distance) of the point nearest to q (the smaller index on ties). Raw.

        Raises:
            InvalidArgument: no points yet.
        """
        n = self._n
        if n == 0:
            raise InvalidArgument("nearest: the structure holds no points yet")
        if self.method == "brute" or n < self.tree_min_points:
            d = self.space.distances(self._Q[:n], q)
            i = int(d.argmin())  # the first of equal minima: the smaller index
            return i, float(d[i])
        idx, dist = self.k_nearest(q, 1)
        return int(idx[0]), float(dist[0])

    def k_nearest(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(indices, distances) of the min(k, n) points nearest to q, sorted by distance (then index). Raw.

        Raises:
            InvalidArgument: k not an integer ≥ 1.
        """
        if type(k) is not int or k < 1:
            k = _validate.integer(k, "k", minimum=1)
        n = self._n
        if n == 0:
            return np.empty(0, dtype=int), np.empty(0)
        self._maybe_rebuild()
        if self._tree is None:
            d = self._all(q)
            if k < n:  # the k smallest (all the ties at the k-th value), then sorted
                cut = np.partition(d, k - 1)[k - 1]
                idx = np.flatnonzero(d <= cut)
                return _ranked(idx, d[idx], k)
            return _ranked(np.arange(n), d, k)
        m, space = self._in_tree, self.space
        e = space.embedding(q)[0]
        kk = min(k, m)
        _, cand = self._tree.query(e, kk)
        cand = np.atleast_1d(cand).astype(int)
        newest = np.arange(m, n)
        idx = np.concatenate([cand, newest])
        d = space.distances(self._Q[idx], q)
        r = float(np.partition(d, k - 1)[k - 1]) if idx.size > k else float(d.max())
        # every tree point within d ≤ r is in the embedding's ball of radius r: add those not measured yet
        ball = np.asarray(self._tree.query_ball_point(e, r * (1.0 + _SLACK) + _SLACK), dtype=int)
        seen = np.zeros(m, dtype=bool)
        seen[cand] = True
        extra = ball[~seen[ball]]
        if extra.size:
            idx = np.concatenate([idx, extra])
            d = np.concatenate([d, space.distances(self._Q[extra], q)])
        return _ranked(idx, d, k)

    def radius(self, q: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
        """(indices, distances) of the points within d ≤ r of q, sorted by distance (then index). Raw.

        Raises:
            InvalidArgument, NonFiniteInput: r not a number ≥ 0.
        """
        if type(r) is not float or not r >= 0.0:
            r = _validate.scalar(r, "r", nonnegative=True)
        n = self._n
        if n == 0:
            return np.empty(0, dtype=int), np.empty(0)
        self._maybe_rebuild()
        if self._tree is None:
            idx = np.arange(n)
            d = self._all(q)
        else:
            m, space = self._in_tree, self.space
            e = space.embedding(q)[0]
            ball = np.asarray(self._tree.query_ball_point(e, r * (1.0 + _SLACK) + _SLACK), dtype=int)
            idx = np.concatenate([ball, np.arange(m, n)])
            d = space.distances(self._Q[idx], q)
        keep = d <= r
        return _ranked(idx[keep], d[keep])

    def __repr__(self) -> str:
        return f"NearestNeighbors(method={self.method!r}, points={self._n})"
