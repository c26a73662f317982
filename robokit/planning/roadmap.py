"""Probabilistic roadmaps (§6.4.4): PRM, lazy PRM and Visibility-PRM, built once and queried many times.

A roadmap G = (V, E) of §6.3.2 built by sampling (§6.4.1): each vertex a configuration of C_free, each edge
the geodesic γ(t) = ``pin.interpolate(q, q', t)`` certified free by the space's edge check
(:mod:`robokit.planning.edges`, [Schwarzer, Saha, Latombe 2005]). A query joins q_start and q_goal to the
roadmap and searches it with Dijkstra's algorithm on a sparse graph (``scipy.sparse.csgraph.dijkstra``),
edge weights the distances of the space (``space.distance``: ‖W · (q' ⊖ q)‖, the metric of the manifold).

- :class:`PRM`  [Kavraki, Švestka, Latombe, Overmars 1996]: each new free sample is joined to its k nearest
  nodes (``connection="k_nearest"``) or to the nodes within a radius (``connection="radius"``), each edge
  checked when it is added. ``cycles=False`` keeps the paper's forest (an edge only between two components:
  fewer checks, longer paths).
- :class:`LazyPRM`  [Bohlin, Kavraki 2000]: the same graph with its edges unchecked; a query searches the
  shortest path, checks its unchecked edges, removes those in collision and searches again, so only the edges
  of candidate paths are ever checked. (The nodes are checked when sampled: one configuration check each,
  cheap next to an edge.)
- :class:`VisibilityPRM`  [Siméon, Laumond, Nissoux 2000]: a sample that sees no guard of the roadmap becomes
  a guard (a new component), one that sees guards of two or more components becomes a connector and merges
  them, any other is dropped. Far fewer nodes than PRM cover C_free (the §6.4.4 art-gallery argument);
  ``max_failures`` consecutive dropped samples estimate that the guards' visibility covers all but about
  1 / max_failures of C_free.

Each class is a :class:`~robokit.planning.planner.Planner`: ``build(n)`` (or a time budget) grows the roadmap,
``query(q_start, q_goal)`` searches it without growing it (many times), and ``solve`` (what
``planning.plan(..., planner="prm")`` runs) adds q_start and q_goal to the roadmap and grows it batch by batch
until they are joined or the budget is spent (``reason`` ``"time limit"`` or ``"iteration limit"``; one
iteration is one sample drawn).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from robokit import _validate
from robokit.errors import InvalidArgument
from robokit.planning import sampling
from robokit.planning.neighbors import NearestNeighbors
from robokit.planning.planner import Planner, Run
from robokit.planning.sampling import SAMPLERS
from robokit.planning.space import ConfigurationSpace
from robokit.results import PlanResult
from robokit.robot import Robot

__all__ = [
    "CONNECTIONS",
    "NO_PATH",
    "PRM",
    "LazyPRM",
    "PRMOptions",
    "VisibilityPRM",
    "VisibilityPRMOptions",
]

#: How :class:`PRM` joins a new node: to its k nearest nodes, or to every node within a radius.
CONNECTIONS = ("k_nearest", "radius")
#: The reason of a query that finds q_start and q_goal in different components of the roadmap.
NO_PATH = "no path in the roadmap"
#: Nearest-neighbour structures (:class:`robokit.planning.neighbors.NearestNeighbors`).
_NEIGHBORS = ("kdtree", "brute")

_UNKNOWN, _FREE, _BLOCKED = 0, 1, -1
#: The samplers that return free configurations near C_obs (they need ``sigma``).
_NEAR_OBSTACLES = ("gaussian", "bridge_test", "obstacle_based")
#: Configurations a sequence or collision-aware sampler is asked for at once.
_DRAWS = 32


@dataclass(frozen=True)
class PRMOptions:
    """Options of :class:`PRM` and :class:`LazyPRM` (validated on construction).

    Attributes:
        connection: ``"k_nearest"`` (default) or ``"radius"``.
        k: neighbours tried per new node (k-nearest), ≥ 1; also the nodes a query joins each endpoint to.
        radius: the connection radius (same unit as ``space.distance``), > 0; required with
            ``connection="radius"``.
        batch: samples drawn between two searches in ``solve``, ≥ 1.
        cycles: join a new node to every neighbour (True, default) or, as [Kavraki, Švestka, Latombe,
            Overmars 1996], only to neighbours in other components (a forest: fewer checks, longer paths).
            Lazy PRM ignores it (its components are unknown until the edges are checked).
        neighbors: ``"kdtree"`` (default) or ``"brute"``: the nearest-neighbour structure.
        sampler: where the nodes come from (§6.4.2): ``"uniform"`` (default), ``"halton"``, ``"sobol"``, or the
            collision-aware ``"gaussian"``, ``"bridge_test"``, ``"obstacle_based"`` of
            :mod:`robokit.planning.sampling` (one iteration = one configuration they return; their own
            attempts are counted in ``collision_checks``).
        sigma: σ of ``"gaussian"`` and ``"bridge_test"``, the step of ``"obstacle_based"`` (> 0, the metric's
            units); required for those three.

    Raises:
        InvalidArgument: a value of the wrong type or out of range; ``connection="radius"`` without a radius;
            a collision-aware sampler without sigma.
    """

    connection: str = "k_nearest"
    k: int = 10
    radius: float | None = None
    batch: int = 50
    cycles: bool = True
    neighbors: str = "kdtree"
    sampler: str = "uniform"
    sigma: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        _validate.choice(self.connection, CONNECTIONS, "PRMOptions.connection")
        set_(self, "k", _validate.integer(self.k, "PRMOptions.k", minimum=1))
        set_(self, "batch", _validate.integer(self.batch, "PRMOptions.batch", minimum=1))
        set_(self, "cycles", _validate.flag(self.cycles, "PRMOptions.cycles"))
        _validate.choice(self.neighbors, _NEIGHBORS, "PRMOptions.neighbors")
        if self.radius is not None:
            set_(self, "radius", _validate.scalar(self.radius, "PRMOptions.radius", positive=True))
        elif self.connection == "radius":
            raise InvalidArgument("PRMOptions: connection='radius' needs a radius (> 0)")
        _sampler_options(self, "PRMOptions")


def _sampler_options(options: Any, name: str) -> None:
    _validate.choice(options.sampler, SAMPLERS, f"{name}.sampler")
    if options.sigma is not None:
        object.__setattr__(options, "sigma", _validate.scalar(options.sigma, f"{name}.sigma", positive=True))
    elif options.sampler in _NEAR_OBSTACLES:
        raise InvalidArgument(f"{name}: sampler={options.sampler!r} needs sigma (> 0)")


@dataclass(frozen=True)
class VisibilityPRMOptions:
    """Options of :class:`VisibilityPRM` (validated on construction).

    Attributes:
        max_failures: ``build`` stops after this many consecutive samples that became neither guard nor
            connector (M of [Siméon, Laumond, Nissoux 2000]: the guards then see about 1 − 1/M of C_free), ≥ 1.
        batch: samples drawn between two checks of the budget in ``solve``, ≥ 1.
        sampler, sigma: as :class:`PRMOptions`.

    Raises:
        InvalidArgument: a value of the wrong type or out of range.
    """

    max_failures: int = 100
    batch: int = 10
    sampler: str = "uniform"
    sigma: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(
            self,
            "max_failures",
            _validate.integer(self.max_failures, "VisibilityPRMOptions.max_failures", minimum=1),
        )
        set_(self, "batch", _validate.integer(self.batch, "VisibilityPRMOptions.batch", minimum=1))
        _sampler_options(self, "VisibilityPRMOptions")


class _Roadmap(Planner):
    """What the three roadmaps share: nodes (a nearest-neighbour structure), edges, components (union-find),
    the sampling of free nodes and the search (Dijkstra on ``scipy.sparse.csgraph``)."""

    options: Any

    def __init__(self, space: ConfigurationSpace | Robot, options: Any = None, *, rng: Any = 0) -> None:
        super().__init__(space, options)
        method = getattr(self.options, "neighbors", "kdtree")
        self._nn = NearestNeighbors(self.space, method=method)
        self._rows: list[int] = []
        self._cols: list[int] = []
        self._weights: list[float] = []
        self._parent: list[int] = []  # union-find over the nodes
        self._rng = _validate.generator(rng)
        self._buffer: list[np.ndarray] = []
        self.samples = 0  #: samples drawn by ``build`` and ``solve`` (free or not)
        #: edges checked (the certified check of the space) by builds, solves and queries
        self.edge_checks = 0

    # -- the graph ----------------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._parent)

    @property
    def nodes(self) -> np.ndarray:
        """The roadmap's configurations, (n, nq), read-only."""
        return self._nn.points

    @property
    def edges(self) -> np.ndarray:
        """The edges (i, j) of the roadmap, (m, 2) (lazy PRM: those not found in collision)."""
        return np.array([(i, j) for i, j, _ in self._edge_list()], dtype=int).reshape(-1, 2)

    def _edge_list(self) -> list[tuple[int, int, float]]:
        return list(zip(self._rows, self._cols, self._weights, strict=True))

    def components(self) -> int:
        """Number of connected components of the roadmap."""
        return len({self._find(i) for i in range(len(self._parent))})

    def _find(self, i: int) -> int:
        parent = self._parent
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def _union(self, i: int, j: int) -> None:
        a, b = self._find(i), self._find(j)
        if a != b:
            self._parent[max(a, b)] = min(a, b)

    def _add_node(self, q: np.ndarray) -> int:
        index = self._nn.add(q)
        self._parent.append(index)
        return index

    def _add_edge(self, i: int, j: int, weight: float) -> None:
        self._rows.append(i)
        self._cols.append(j)
        self._weights.append(weight)
        self._union(i, j)

    def _sample_free(self, rng: np.random.Generator) -> np.ndarray | None:
        """The next sample of the options' sampler; None when it is not in C_free."""
        self.samples += 1
        sampler = self.options.sampler
        space = self.space
        if sampler == "uniform":
            q = space.sample(rng)
            return q if space.is_valid(q) else None
        if not self._buffer:
            if sampler in ("halton", "sobol"):
                draws = getattr(sampling, sampler)(space, _DRAWS, rng)
            elif sampler == "obstacle_based":
                draws = sampling.obstacle_based(space, _DRAWS, rng, step=self.options.sigma)
            else:
                draws = getattr(sampling, sampler)(space, _DRAWS, rng, sigma=self.options.sigma)
            self._buffer = list(draws[::-1])
            if not self._buffer:
                return None
        q = self._buffer.pop()
        if sampler in _NEAR_OBSTACLES:
            return q  # free already
        return q if space.is_valid(q) else None

    def _edge_free(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        self.edge_checks += 1
        return self.space.edge_free(q1, q2)

    def _grow(self, rng: np.random.Generator) -> None:  # pragma: no cover - each roadmap writes it
        raise NotImplementedError

    # -- search ---------------------------------------------------------------------------------------------
    def _shortest(
        self, source: int, target: int, extra: Sequence[tuple[int, int, float]] = (), size: int | None = None
    ) -> list[int] | None:
        """Node indices of the shortest path from ``source`` to ``target`` over the roadmap's edges (and
        ``extra`` ones, on ``size`` nodes), or None."""
        n = len(self._parent) if size is None else size
        rows = self._rows + [e[0] for e in extra]
        cols = self._cols + [e[1] for e in extra]
        weights = self._weights + [e[2] for e in extra]
        return _dijkstra(n, rows, cols, weights, source, target)

    def _path(self, indices: list[int], terminals: dict[int, np.ndarray] | None = None) -> np.ndarray:
        points = self._nn.points
        rows = [terminals[i] if terminals and i in terminals else points[i] for i in indices]
        return np.array(rows, dtype=float)

    # -- the public API ---------------------------------------------------------------------------------------
    def build(self, n: int | None = None, *, time_limit: float | None = None, rng: Any = None) -> _Roadmap:
        """Grow the roadmap by ``n`` samples drawn (free or not), or for ``time_limit`` seconds, whichever
        ends first (at least one of the two); returns the roadmap.

        ``rng``: seed or Generator of these samples; None (default) continues the roadmap's own generator
        (the constructor's ``rng``, seed 0), so that two builds do not draw the same samples.

        Raises:
            InvalidArgument: neither ``n`` nor ``time_limit``, ``n`` < 1, ``time_limit`` ≤ 0, a bad rng.
        """
        if n is None and time_limit is None:
            raise InvalidArgument("build: give n (samples) or time_limit [s], or both")
        count = None if n is None else _validate.integer(n, "n", minimum=1)
        limit = (
            math.inf if time_limit is None else _validate.scalar(time_limit, "time_limit [s]", positive=True)
        )
        generator = self._rng if rng is None else _validate.generator(rng)
        deadline = time.perf_counter() + limit
        start = self.samples
        while not self._done() and (count is None or self.samples - start < count):
            if time.perf_counter() >= deadline:
                break
            self._grow(generator)
        return self

    def _done(self) -> bool:
        return False

    def query(self, q_start: Any, q_goal: Any) -> PlanResult:
        """A path from ``q_start`` to ``q_goal`` through the roadmap as it is (it does not grow): each
        endpoint is joined to the roadmap (as the roadmap's own connection rule joins a node), then Dijkstra.

        Returns ``success=False`` with ``reason`` ``"no path in the roadmap"`` when the endpoints reach
        different components. ``iterations`` is 0, ``nodes`` the roadmap's size.

        Raises:
            as :meth:`solve` for the endpoints (DimensionError, OutsideLimits, ConfigurationInCollision, ...).
        """
        run = Run.start(self.space, self.name, q_start, q_goal, rng=self._rng, time_limit=math.inf)
        path = self._query(run.q_start, run.q_goal)
        if path is None:
            return run.failure(NO_PATH, iterations=0, nodes=len(self))
        return run.success(path, iterations=0, nodes=len(self))

    def _candidates(self, q: np.ndarray) -> np.ndarray:
        """Indices of the nodes a query endpoint ``q`` tries to join, nearest first."""
        count = min(self.options.k, len(self))
        if not count:
            return np.empty(0, dtype=int)
        if self.options.connection == "radius":
            idx, dist = self._nn.radius(q, self.options.radius)
            order = np.argsort(dist, kind="stable")
            return np.asarray(idx, dtype=int)[order]
        idx, _ = self._nn.k_nearest(q, count)
        return np.asarray(idx, dtype=int)

    def _query(self, qs: np.ndarray, qg: np.ndarray) -> np.ndarray | None:
        """Waypoints from qs to qg through the roadmap (eager edges), or None."""
        space = self.space
        n = len(self)
        s, g = n, n + 1
        extra: list[tuple[int, int, float]] = []
        reached: list[set[int]] = []
        for terminal, q in ((s, qs), (g, qg)):
            seen: set[int] = set()
            for i in self._candidates(q):
                root = self._find(int(i))
                if root in seen:  # one edge per component is enough for a path
                    continue
                node = self._nn.points[i]
                if self._edge_free(q, node):
                    seen.add(root)
                    extra.append((terminal, int(i), space.distance(q, node)))
            reached.append(seen)
        if self._edge_free(qs, qg):
            extra.append((s, g, space.distance(qs, qg)))
        elif not reached[0] & reached[1]:
            return None
        indices = self._shortest(s, g, extra, n + 2)
        if indices is None:  # pragma: no cover - the components said they meet
            return None
        return self._path(indices, {s: qs, g: qg})

    def _solve(self, run: Run) -> PlanResult:
        """Add q_start and q_goal as nodes, grow the roadmap until they are joined (or the budget is spent)."""
        if self.space.distance(run.q_start, run.q_goal) == 0.0:
            return run.success([run.q_start, run.q_goal], iterations=0, nodes=len(self))
        s = self._insert(run.q_start)
        g = self._insert(run.q_goal)
        start = self.samples
        while True:
            path = self._search(s, g)
            if path is not None:
                return run.success(path, iterations=self.samples - start, nodes=len(self))
            for _ in range(self._batch()):
                reason = run.exhausted(self.samples - start)
                if reason:
                    return run.failure(reason, iterations=self.samples - start, nodes=len(self))
                self._grow(run.rng)

    def _batch(self) -> int:
        return int(self.options.batch)

    def _insert(self, q: np.ndarray) -> int:  # pragma: no cover - each roadmap writes it
        raise NotImplementedError

    def _search(self, s: int, g: int) -> np.ndarray | None:
        """Waypoints from node s to node g, or None (eager roadmaps: when their components differ)."""
        if self._find(s) != self._find(g):
            return None
        indices = self._shortest(s, g)
        return None if indices is None else self._path(indices)


def _dijkstra(
    n: int, rows: list[int], cols: list[int], weights: list[float], source: int, target: int
) -> list[int] | None:
    """The node sequence of a shortest path from ``source`` to ``target`` in the undirected graph of ``n``
    nodes with the given edges (``scipy.sparse.csgraph.dijkstra``), or None."""
    if source == target:
        return [source]
    graph = csr_matrix(
        (
            np.asarray(weights, dtype=float),
            (np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)),
        ),
        shape=(n, n),
    )
    dist, pred = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
    if not math.isfinite(dist[target]):
        return None
    path = [target]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    path.reverse()
    return path


class PRM(_Roadmap, name="prm", options=PRMOptions):
    """The probabilistic roadmap of §6.4.4 [Kavraki, Švestka, Latombe, Overmars 1996].

    ``PRM(space, options=PRMOptions(...), rng=0)``; ``build(n)`` draws n samples and joins each free one to
    its neighbours (k nearest or within a radius, edges certified); ``query(q_start, q_goal)`` searches the
    roadmap as it is; ``solve`` (``plan(..., planner="prm")``) grows it until q_start and q_goal are joined.

    Attributes:
        space, options: as :class:`~robokit.planning.planner.Planner`. nodes (n, nq), edges (m, 2);
        samples: samples drawn so far; ``len(prm)``: nodes.
    """

    def _neighbours(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not len(self):
            return np.empty(0, dtype=int), np.empty(0)
        if self.options.connection == "radius":
            idx, dist = self._nn.radius(q, self.options.radius)
            order = np.argsort(dist, kind="stable")
            return np.asarray(idx, dtype=int)[order], np.asarray(dist, dtype=float)[order]
        idx, dist = self._nn.k_nearest(q, min(self.options.k, len(self)))
        return np.asarray(idx, dtype=int), np.asarray(dist, dtype=float)

    def _connect(self, q: np.ndarray) -> int:
        """Add the free configuration q and its free edges to its neighbours; its index."""
        idx, dist = self._neighbours(q)
        i = self._add_node(q)
        points, cycles = self._nn.points, self.options.cycles
        for j, d in zip(idx.tolist(), dist.tolist(), strict=True):
            if d == 0.0 or (not cycles and self._find(i) == self._find(j)):
                continue
            if self._edge_free(q, points[j]):
                self._add_edge(i, j, d)
        return i

    def _grow(self, rng: np.random.Generator) -> None:
        q = self._sample_free(rng)
        if q is not None:
            self._connect(q)

    def _insert(self, q: np.ndarray) -> int:
        return self._connect(q)


class LazyPRM(PRM, name="lazy_prm", options=PRMOptions):
    """Lazy PRM [Bohlin, Kavraki 2000]: the roadmap of :class:`PRM` with its edges unchecked until a shortest
    path uses them.

    A search runs Dijkstra over the edges not known to collide, checks the unchecked edges of the path found
    (in the order of the path), marks the first one in collision and searches again; a path whose edges are
    all free is the answer. Each roadmap edge is checked at most once over the roadmap's life.

    Attributes:
        as :class:`PRM`; ``edges`` are those not found in collision (unchecked or free).
    """

    def __init__(self, space: ConfigurationSpace | Robot, options: Any = None, *, rng: Any = 0) -> None:
        super().__init__(space, options, rng=rng)
        self._state: list[int] = []  # per edge: unknown, free or blocked
        self._index: dict[tuple[int, int], int] = {}

    def _edge_list(self) -> list[tuple[int, int, float]]:
        return [e for e, s in zip(super()._edge_list(), self._state, strict=True) if s != _BLOCKED]

    def components(self) -> int:
        """Components of the graph of the edges not known to collide (an upper bound on connectivity)."""
        n = len(self)
        edges = self._edge_list()
        graph = csr_matrix(
            (np.ones(len(edges)), ([e[0] for e in edges], [e[1] for e in edges])), shape=(n, n)
        )
        return int(connected_components(graph, directed=False)[0])

    def _connect(self, q: np.ndarray) -> int:
        idx, dist = self._neighbours(q)
        i = self._add_node(q)
        for j, d in zip(idx.tolist(), dist.tolist(), strict=True):
            if d > 0.0:
                self._index[(j, i)] = len(self._rows)
                self._rows.append(j)
                self._cols.append(i)
                self._weights.append(d)
                self._state.append(_UNKNOWN)
        return i

    def _lazy(
        self,
        source: int,
        target: int,
        extra: list[tuple[int, int, float, np.ndarray, np.ndarray]],
        size: int,
    ) -> list[int] | None:
        """Shortest path over the edges not known to collide; check its unchecked edges; repeat."""
        points = self._nn.points
        states = self._state
        extra_state = [_UNKNOWN] * len(extra)
        extra_index = {(e[0], e[1]): k for k, e in enumerate(extra)}
        while True:
            keep = [k for k, s in enumerate(states) if s != _BLOCKED]
            more = [k for k, s in enumerate(extra_state) if s != _BLOCKED]
            rows = [self._rows[k] for k in keep] + [extra[k][0] for k in more]
            cols = [self._cols[k] for k in keep] + [extra[k][1] for k in more]
            weights = [self._weights[k] for k in keep] + [extra[k][2] for k in more]
            path = _dijkstra(size, rows, cols, weights, source, target)
            if path is None:
                return None
            blocked = False
            for a, b in itertools.pairwise(path):
                key = (min(a, b), max(a, b))
                if key in extra_index:
                    k = extra_index[key]
                    if extra_state[k] != _UNKNOWN:
                        continue
                    qa, qb = extra[k][3], extra[k][4]
                else:
                    k = self._index[key]
                    if states[k] != _UNKNOWN:
                        continue
                    qa, qb = points[a], points[b]
                state = _FREE if self._edge_free(qa, qb) else _BLOCKED
                if key in extra_index:
                    extra_state[k] = state
                else:
                    states[k] = state
                if state == _BLOCKED:
                    blocked = True
                    break
            if not blocked:
                return path

    def _search(self, s: int, g: int) -> np.ndarray | None:
        indices = self._lazy(s, g, [], len(self))
        return None if indices is None else self._path(indices)

    def _query(self, qs: np.ndarray, qg: np.ndarray) -> np.ndarray | None:
        n = len(self)
        s, g = n, n + 1
        points, space = self._nn.points, self.space
        extra: list[tuple[int, int, float, np.ndarray, np.ndarray]] = []
        for terminal, q in ((s, qs), (g, qg)):
            for i in self._candidates(q).tolist():
                extra.append((i, terminal, space.distance(q, points[i]), points[i], q))
        extra.append((s, g, space.distance(qs, qg), qs, qg))
        indices = self._lazy(s, g, extra, n + 2)
        return None if indices is None else self._path(indices, {s: qs, g: qg})


class VisibilityPRM(_Roadmap, name="visibility_prm", options=VisibilityPRMOptions):
    """Visibility-PRM [Siméon, Laumond, Nissoux 2000] (§6.4.4): guards and connectors.

    Each free sample q is tested against the guards of each component of the roadmap (nearest guard first,
    one visible guard per component is enough): seeing none, q becomes a guard (a new component); seeing
    guards of two or more components, q becomes a connector, joined to one visible guard of each, which merges
    them; otherwise q is dropped and counts as a failure. ``build`` stops after ``max_failures`` consecutive
    failures (or its n / time budget); ``solve`` inserts q_start and q_goal as guards (each joined to a
    visible guard of every component it sees) and samples until they share a component.

    Attributes:
        as :class:`PRM`; ``guards`` and ``connectors``: node indices; ``failures``: consecutive failures.
    """

    def __init__(self, space: ConfigurationSpace | Robot, options: Any = None, *, rng: Any = 0) -> None:
        super().__init__(space, options, rng=rng)
        self._guards: list[int] = []
        self._guard_points: list[np.ndarray] = []
        self.failures = 0

    @property
    def guards(self) -> np.ndarray:
        """Indices of the guard nodes."""
        return np.array(self._guards, dtype=int)

    @property
    def connectors(self) -> np.ndarray:
        """Indices of the connector nodes."""
        return np.setdiff1d(np.arange(len(self)), self.guards)

    def _visible(self, q: np.ndarray) -> dict[int, int]:
        """One visible guard per component that q sees: component root → guard index."""
        seen: dict[int, int] = {}
        if not self._guards:
            return seen
        order = np.argsort(self.space.distances(np.array(self._guard_points), q), kind="stable")
        points = self._nn.points
        for k in order.tolist():
            guard = self._guards[k]
            root = self._find(guard)
            if root not in seen and self._edge_free(q, points[guard]):
                seen[root] = guard
        return seen

    def _add_guard(self, q: np.ndarray, links: dict[int, int]) -> int:
        i = self._add_node(q)
        self._guards.append(i)
        self._guard_points.append(np.array(q, dtype=float))
        for guard in links.values():
            self._add_edge(i, guard, self.space.distance(q, self._nn.points[guard]))
        return i

    def _grow(self, rng: np.random.Generator) -> None:
        q = self._sample_free(rng)
        if q is None:
            return
        seen = self._visible(q)
        if not seen:
            self._add_guard(q, {})
            self.failures = 0
            return
        self.failures += 1
        if len(seen) >= 2:
            i = self._add_node(q)
            for guard in seen.values():
                self._add_edge(i, guard, self.space.distance(q, self._nn.points[guard]))

    def _done(self) -> bool:
        return self.failures >= self.options.max_failures

    def _insert(self, q: np.ndarray) -> int:
        return self._add_guard(q, self._visible(q))

    def _candidates(self, q: np.ndarray) -> np.ndarray:
        """Every node, nearest first (a query endpoint looks for a visible node of every component)."""
        if not len(self):
            return np.empty(0, dtype=int)
        return np.argsort(self.space.distances(self._nn.points, q), kind="stable")
