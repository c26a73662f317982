"""Chapter 6 in plain numpy: the sampling-based planners of §6.4 as the notes describe them.

Each planner is the procedure of §6.4.1 — sample a configuration, check it, add it to a graph whose edges are
collision-free steerable paths — written with loops, the way the notes print it:

- configurations are sampled uniformly within the bounds, joint by joint (angles of continuous joints and
  planar rotations uniform on S¹, quaternions uniform on SO(3) as normalised Gaussian 4-vectors);
- the distance is ‖W · pin.difference(q₁, q₂)‖ and the local path the geodesic ``pin.interpolate`` (§6.1);
- neighbours are found by brute force, one distance per node;
- an edge is checked at a fixed resolution: ``pin.computeCollisions`` at the samples γ(k/n),
  n = ⌈d(q₁, q₂) / resolution⌉, from q₁ to q₂ (§6.4.3). This is the check a fixed resolution implies, and
  it lets a thin obstacle through (``tests/planning/test_planning_textbook.py`` shows one): the fast path
  (:mod:`robokit.planning`) certifies its edges instead [Schwarzer, Saha, Latombe 2005];
- the graph search is Dijkstra's algorithm with a binary heap (``heapq``).

The planners (the names and signature of :mod:`robokit.planning.planner`'s functions):

- :func:`prm` — §6.4.4's PRM [Kavraki, Švestka, Latombe, Overmars 1996]: batches of samples, each free one
  joined to its k nearest nodes, then Dijkstra from q_start to q_goal.
- :func:`lazy_prm` — the edges are checked only on the shortest path, removed when in collision, and the
  search repeated [Bohlin, Kavraki 2000].
- :func:`visibility_prm` — §6.4.4's Visibility-PRM [Siméon, Laumond, Nissoux 2000]: guards and connectors.
- :func:`rrt` — §6.4.5: pick q_dir (q_goal with probability ``goal_bias``), the nearest tree node q, steer
  with 1 unit (``step``, default 1.0) towards q_dir [LaValle 1998].
- :func:`rrt_connect` — two trees, the second one greedily connected to each new node of the first, then
  swapped [Kuffner, LaValle 2000].
- :func:`rrt_star` — RRT whose new node takes the best parent within r_n = min(γ (log n / n)^{1/d}, step) and
  rewires its neighbours through itself [Karaman, Frazzoli 2011]; it spends its whole budget and records
  ``(time, best length)`` in ``history``.
- :func:`plan` — any of them by name.

Options: None, or the fast path's options dataclass of the planner (``robokit.planning.PRMOptions``,
``RRTOptions``, ...: its fields are read by name), or a mapping of field names. Fields read: ``k``, ``batch``
(PRM family); ``max_failures``, ``batch`` (Visibility-PRM); ``step``, ``goal_bias`` (RRT, RRT*); ``gamma``
(RRT*); and ``resolution``, this layer's own: the step of the sampled edge check (default
:data:`FIXED_RESOLUTION`). The first argument is a Robot, or a ``robokit.planning.ConfigurationSpace`` whose
``robot``, ``lower``, ``upper`` and ``weights`` are read.

Every planner returns a :class:`~robokit.results.PlanResult` (the type the fast path returns): a path from
q_start to q_goal, or ``success=False`` with ``reason`` ``"time limit"`` or ``"iteration limit"``.

The combinatorial planners of the plane (§6.2.2, §6.3.2) have their straightforward O(n²) twins in
:mod:`robokit.textbook.combinatorial` (the C-obstacle as the hull of all vertex differences, the cells by a ray
from every vertex against every edge, the visibility graph by every pair against every edge), re-exported here
under the fast path's names: ``c_obstacle``, ``vertical_decomposition``, ``plan_cells``, ``visibility_graph``,
``shortest_path``.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import ConfigurationInCollision, InvalidArgument, OutsideLimits
from robokit.results import PlanResult
from robokit.robot import Robot
from robokit.textbook.combinatorial import (
    CellDecomposition,
    VisibilityGraph,
    c_obstacle,
    plan_cells,
    shortest_path,
    vertical_decomposition,
    visibility_graph,
)

__all__ = [
    "FIXED_RESOLUTION",
    "CellDecomposition",
    "PlanResult",
    "VisibilityGraph",
    "c_obstacle",
    "dijkstra",
    "edge_free",
    "lazy_prm",
    "plan",
    "plan_cells",
    "prm",
    "rrt",
    "rrt_connect",
    "rrt_star",
    "shortest_path",
    "vertical_decomposition",
    "visibility_graph",
    "visibility_prm",
]

#: Default step of the sampled edge check (the tangent norm ‖pin.difference‖ between two samples).
FIXED_RESOLUTION = 0.05

_PLANNERS = ("rrt_connect", "rrt", "rrt_star", "prm", "lazy_prm", "visibility_prm")
_DEFAULTS: dict[str, Any] = {
    "k": 10,
    "batch": 50,
    "max_failures": 100,
    "step": 1.0,
    "goal_bias": 0.05,
    "gamma": None,
    "gamma_factor": 1.1,
    "resolution": FIXED_RESOLUTION,
}


# -- the configuration space, plainly -------------------------------------------------------------------------


class _Space:
    """The robot's configuration space as the notes use it: bounds, sampling, distance, checks."""

    def __init__(self, robot_or_space: Any) -> None:
        if isinstance(robot_or_space, Robot):
            robot = robot_or_space
            lower = np.array(robot.model.lowerPositionLimit, dtype=float)
            upper = np.array(robot.model.upperPositionLimit, dtype=float)
            weights = np.ones(robot.model.nv)
        elif isinstance(getattr(robot_or_space, "robot", None), Robot):  # a ConfigurationSpace
            robot = robot_or_space.robot
            lower = np.array(robot_or_space.lower, dtype=float)
            upper = np.array(robot_or_space.upper, dtype=float)
            weights = np.array(robot_or_space.weights, dtype=float)
        else:
            raise InvalidArgument(
                "robot_or_space: expected a robokit.Robot or a robokit.planning.ConfigurationSpace, received "
                f"{type(robot_or_space).__module__}.{type(robot_or_space).__name__}"
            )
        self.robot, self.model = robot, robot.model
        self.data = robot.model.createData()
        self.cmodel = robot.collision_model
        self.cdata = robot.collision_model.createData()
        self.weights = weights
        self.checks = 0
        # each joint: (kind, idx_q, nq, name) and the bounded coordinates
        self.joints: list[tuple[str, int, int, str]] = []
        bounded = np.zeros(self.model.nq, dtype=bool)
        for jid in range(1, self.model.njoints):
            joint = self.model.joints[jid]
            kind, i, nq, nv = joint.shortname(), joint.idx_q, joint.nq, joint.nv
            name = self.model.names[jid]
            if kind == "JointModelFreeFlyer":
                self.joints.append(("free_flyer", i, nq, name))
                bounded[i : i + 3] = True
            elif kind == "JointModelSpherical":
                self.joints.append(("spherical", i, nq, name))
            elif kind == "JointModelPlanar":
                self.joints.append(("planar", i, nq, name))
                bounded[i : i + 2] = True
            elif nq == 2 and nv == 1:
                self.joints.append(("circle", i, nq, name))
            elif nq == nv:
                self.joints.append(("vector", i, nq, name))
                bounded[i : i + nq] = True
            else:
                raise InvalidArgument(f"joint {name!r} ({kind}): not a joint this layer samples")
            for c in np.flatnonzero(bounded[i : i + nq]) + i:
                if not (abs(lower[c]) < 1e300 and abs(upper[c]) < 1e300):
                    raise InvalidArgument(
                        f"bounds: joint {name!r} has no finite limit on coordinate q[{c}]; pass a "
                        "ConfigurationSpace with bounds"
                    )
        self.bounded = bounded
        self.lower, self.upper = lower, upper

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration uniform within the bounds, joint by joint."""
        q = np.zeros(self.model.nq)
        for kind, i, nq, _ in self.joints:
            lo, hi = self.lower, self.upper
            if kind == "vector":
                q[i : i + nq] = rng.uniform(lo[i : i + nq], hi[i : i + nq])
            elif kind == "circle":
                theta = rng.uniform(-math.pi, math.pi)
                q[i : i + 2] = math.cos(theta), math.sin(theta)
            elif kind == "planar":
                q[i : i + 2] = rng.uniform(lo[i : i + 2], hi[i : i + 2])
                theta = rng.uniform(-math.pi, math.pi)
                q[i + 2 : i + 4] = math.cos(theta), math.sin(theta)
            else:  # quaternions: a normalised Gaussian 4-vector is uniform on S³, hence on SO(3)
                j = i
                if kind == "free_flyer":
                    q[i : i + 3] = rng.uniform(lo[i : i + 3], hi[i : i + 3])
                    j = i + 3
                x = rng.standard_normal(4)
                q[j : j + 4] = x / np.linalg.norm(x)
        return q

    def distance(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """‖W · pin.difference(q₁, q₂)‖."""
        return float(np.linalg.norm(self.weights * pin.difference(self.model, q1, q2)))

    def within(self, q: np.ndarray) -> bool:
        b = self.bounded
        return bool(np.all(q[b] >= self.lower[b] - 1e-12) and np.all(q[b] <= self.upper[b] + 1e-12))

    def collides(self, q: np.ndarray) -> bool:
        """``pin.computeCollisions`` at q (first pair stops)."""
        self.checks += 1
        return bool(pin.computeCollisions(self.model, self.data, self.cmodel, self.cdata, q, True))

    def valid(self, q: np.ndarray) -> bool:
        return self.within(q) and not self.collides(q)

    def edge_free(self, q1: np.ndarray, q2: np.ndarray, resolution: float) -> bool:
        """The samples γ(k/n), k = 1..n−1, n = ⌈d / resolution⌉, free, from q₁ to q₂ (§6.4.3)."""
        n = math.ceil(self.distance(q1, q2) / resolution)
        return all(not self.collides(pin.interpolate(self.model, q1, q2, k / n)) for k in range(1, n))

    def endpoint(self, q: Any, name: str) -> np.ndarray:
        """q validated as a start or goal: a configuration within the bounds and in C_free."""
        q = np.array(_validate.configuration(self.robot, q, name), dtype=float)
        b = self.bounded
        for c in np.flatnonzero(b & ((q < self.lower - 1e-12) | (q > self.upper + 1e-12))):
            joint = next(j[3] for j in self.joints if j[1] <= c < j[1] + j[2])
            lo, hi = float(self.lower[c]), float(self.upper[c])
            raise OutsideLimits(
                f"{name}: joint {joint!r} is outside its limits: q[{c}] = {q[c]:.6g} not in [{lo:.6g}, {hi:.6g}]",
                joint=joint,
                value=float(q[c]),
                limits=(lo, hi),
            )
        pin.computeCollisions(self.model, self.data, self.cmodel, self.cdata, q, False)
        for k, res in enumerate(self.cdata.collisionResults):
            if res.isCollision():
                pair = self.cmodel.collisionPairs[k]
                geoms = [self.cmodel.geometryObjects[pair.first], self.cmodel.geometryObjects[pair.second]]
                names = (geoms[0].name, geoms[1].name)
                links = tuple(  # the body frame carrying it, else its joint ("universe" for the world)
                    self.model.frames[g.parentFrame].name
                    if g.parentFrame > 0 or g.parentJoint == 0
                    else self.model.names[g.parentJoint]
                    for g in geoms
                )
                raise ConfigurationInCollision(
                    f"{name} is in collision: {names[0]!r} on {links[0]!r} and {names[1]!r} on {links[1]!r}",
                    pair=names,
                    links=(links[0], links[1]),
                )
        return q


def edge_free(robot: Robot, q1: Any, q2: Any, *, resolution: float = FIXED_RESOLUTION) -> bool:
    """Whether the geodesic q₁ → q₂ is free at the samples γ(k/n), n = ⌈‖q₂ ⊖ q₁‖ / resolution⌉ (§6.4.3):
    the fixed-resolution check this layer's planners use (endpoints included here).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: a malformed configuration. InvalidArgument:
            resolution ≤ 0.
    """
    q1 = _validate.configuration(robot, q1, "q1")
    q2 = _validate.configuration(robot, q2, "q2")
    step = _validate.scalar(resolution, "resolution", positive=True)
    model, data = robot.model, robot.model.createData()
    cdata = robot.collision_model.createData()
    n = max(1, math.ceil(float(np.linalg.norm(pin.difference(model, q1, q2))) / step))
    for k in range(n + 1):
        if pin.computeCollisions(
            model, data, robot.collision_model, cdata, pin.interpolate(model, q1, q2, k / n), True
        ):
            return False
    return True


def dijkstra(
    adjacency: Mapping[int, Mapping[int, float]] | list[dict[int, float]], source: int, target: int
) -> list[int] | None:
    """The node sequence of a shortest path from ``source`` to ``target`` (Dijkstra's algorithm with a binary
    heap), ``adjacency[i][j]`` the weight of the edge i–j; None when ``target`` is not reachable."""
    best = {source: 0.0}
    parent: dict[int, int] = {}
    heap = [(0.0, source)]
    done: set[int] = set()
    while heap:
        d, i = heapq.heappop(heap)
        if i in done:
            continue
        if i == target:
            path = [i]
            while path[-1] != source:
                path.append(parent[path[-1]])
            return path[::-1]
        done.add(i)
        for j, w in adjacency[i].items():
            nd = d + w
            if j not in done and nd < best.get(j, math.inf):
                best[j], parent[j] = nd, i
                heapq.heappush(heap, (nd, j))
    return None


# -- one call: validation, budget, result ---------------------------------------------------------------------


class _Call:
    def __init__(
        self,
        name: str,
        robot_or_space: Any,
        q_start: Any,
        q_goal: Any,
        rng: Any,
        time_limit: Any,
        max_iterations: Any,
        options: Any,
    ) -> None:
        self.t0 = time.perf_counter()
        self.name = name
        self.space = _Space(robot_or_space)
        self.limit = _validate.scalar(time_limit, "time_limit [s]", positive=True, finite=False)
        self.max_iterations = (
            None if max_iterations is None else _validate.integer(max_iterations, "max_iterations", minimum=1)
        )
        self.rng = _validate.generator(rng)
        self.options = _read_options(options)
        self.resolution = _validate.scalar(self.options["resolution"], "options.resolution", positive=True)
        self.qs = self.space.endpoint(q_start, "q_start")
        self.qg = self.space.endpoint(q_goal, "q_goal")
        self.checks0 = self.space.checks

    def __getitem__(self, key: str) -> Any:
        return self.options[key]

    def stop(self, iterations: int) -> str:
        if self.max_iterations is not None and iterations >= self.max_iterations:
            return "iteration limit"
        if time.perf_counter() - self.t0 >= self.limit:
            return "time limit"
        return ""

    def free(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        return self.space.edge_free(q1, q2, self.resolution)

    def result(
        self,
        path: list[np.ndarray] | None,
        reason: str,
        iterations: int,
        nodes: int,
        history: list[tuple[float, float]] | None = None,
    ) -> PlanResult:
        nq = self.space.model.nq
        if path is None:
            rows, length, ok = np.empty((0, nq)), math.inf, False
        else:
            rows = np.array(path, dtype=float).reshape(-1, nq)
            length = sum(self.space.distance(rows[i], rows[i + 1]) for i in range(len(rows) - 1))
            ok, reason = True, "solved"
        rows.setflags(write=False)
        return PlanResult(
            success=ok,
            path=rows,
            length=float(length),
            reason=reason,
            iterations=int(iterations),
            nodes=int(nodes),
            collision_checks=self.space.checks - self.checks0,
            time_s=time.perf_counter() - self.t0,
            planner=self.name,
            history=tuple(history or ()),
        )


def _read_options(options: Any) -> dict[str, Any]:
    values = dict(_DEFAULTS)
    if options is None:
        return values
    for key in values:
        if isinstance(options, Mapping):
            if key in options:
                values[key] = options[key]
        elif hasattr(options, key):
            values[key] = getattr(options, key)
    if isinstance(options, Mapping):
        unknown = set(options) - set(values)
        if unknown:
            raise InvalidArgument(f"options: unknown fields {sorted(unknown)}; known: {sorted(values)}")
    return values


# -- the roadmaps ---------------------------------------------------------------------------------------------


def _nearest(space: _Space, nodes: list[np.ndarray], q: np.ndarray, k: int) -> list[tuple[float, int]]:
    """The k nearest nodes of q by brute force: (distance, index), nearest first."""
    d = [(space.distance(q, n), i) for i, n in enumerate(nodes)]
    d.sort()
    return d[:k]


def _roadmap_path(nodes: list[np.ndarray], indices: list[int]) -> list[np.ndarray]:
    return [nodes[i] for i in indices]


def _prm(call: _Call, *, lazy: bool) -> PlanResult:
    space = call.space
    nodes = [call.qs, call.qg]
    adjacency: list[dict[int, float]] = [{}, {}]
    checked: set[tuple[int, int]] = set()
    k, batch = int(call["k"]), int(call["batch"])

    def connect(i: int) -> None:
        for d, j in _nearest(space, nodes[:i], nodes[i], k):
            if d > 0.0 and (lazy or call.free(nodes[j], nodes[i])):
                adjacency[i][j] = adjacency[j][i] = d

    connect(1)
    iterations = 0
    while True:
        while True:  # search; lazy: check the path's edges, drop the blocked one, search again
            path = dijkstra(adjacency, 0, 1)
            if path is None or not lazy:
                break
            blocked = None
            for a, b in itertools.pairwise(path):
                key = (min(a, b), max(a, b))
                if key not in checked:
                    if not call.free(nodes[a], nodes[b]):
                        blocked = (a, b)
                        break
                    checked.add(key)
            if blocked is None:
                break
            del adjacency[blocked[0]][blocked[1]], adjacency[blocked[1]][blocked[0]]
        if path is not None:
            return call.result(_roadmap_path(nodes, path), "", iterations, len(nodes))
        for _ in range(batch):
            reason = call.stop(iterations)
            if reason:
                return call.result(None, reason, iterations, len(nodes))
            iterations += 1
            q = space.sample(call.rng)
            if space.valid(q):
                nodes.append(q)
                adjacency.append({})
                connect(len(nodes) - 1)


def _visibility_prm(call: _Call) -> PlanResult:
    space = call.space
    nodes: list[np.ndarray] = []
    adjacency: list[dict[int, float]] = []
    component: list[int] = []  # a label per node
    guards: list[int] = []

    def add(q: np.ndarray, links: list[int], guard: bool) -> None:
        i = len(nodes)
        nodes.append(q)
        adjacency.append({})
        component.append(i)
        if guard:
            guards.append(i)
        for g in links:
            d = space.distance(q, nodes[g])
            adjacency[i][g] = adjacency[g][i] = d
            old, new = component[g], component[i]
            for m in range(len(component)):
                if component[m] == old:
                    component[m] = new

    def visible(q: np.ndarray) -> list[int]:
        seen: dict[int, int] = {}
        for _, g in sorted((space.distance(q, nodes[g]), g) for g in guards):
            if component[g] not in seen and call.free(q, nodes[g]):
                seen[component[g]] = g
        return list(seen.values())

    add(call.qs, [], True)
    add(call.qg, visible(call.qg), True)
    iterations = 0
    while component[0] != component[1]:
        reason = call.stop(iterations)
        if reason:
            return call.result(None, reason, iterations, len(nodes))
        iterations += 1
        q = space.sample(call.rng)
        if not space.valid(q):
            continue
        seen = visible(q)
        if not seen:
            add(q, [], True)
        elif len(seen) >= 2:
            add(q, seen, False)
    path = dijkstra(adjacency, 0, 1)
    assert path is not None
    return call.result(_roadmap_path(nodes, path), "", iterations, len(nodes))


# -- the trees ------------------------------------------------------------------------------------------------


def _steer(space: _Space, q_from: np.ndarray, q_to: np.ndarray, step: float) -> np.ndarray:
    """ "Steer with 1 unit" (§6.4.5): q_to if it is within ``step``, else the geodesic's point at ``step``."""
    d = space.distance(q_from, q_to)
    return q_to if d <= step else pin.interpolate(space.model, q_from, q_to, step / d)


def _branch(nodes: list[np.ndarray], parent: list[int], i: int) -> list[np.ndarray]:
    path = [nodes[i]]
    while parent[i] >= 0:
        i = parent[i]
        path.append(nodes[i])
    return path[::-1]


def _rrt(call: _Call) -> PlanResult:
    space, step, bias = call.space, float(call["step"]), float(call["goal_bias"])
    nodes, parent = [call.qs], [-1]
    iterations = 0
    while True:
        reason = call.stop(iterations)
        if reason:
            return call.result(None, reason, iterations, len(nodes))
        iterations += 1
        q_dir = call.qg if call.rng.random() < bias else space.sample(call.rng)  # 1. a random q_dir
        _, near = _nearest(space, nodes, q_dir, 1)[0]  # 2. the nearest node of the tree
        q_new = _steer(space, nodes[near], q_dir, step)  # 3. steer with 1 unit towards q_dir
        if not space.valid(q_new) or not call.free(nodes[near], q_new):
            continue
        nodes.append(q_new)
        parent.append(near)
        if space.distance(q_new, call.qg) <= step and call.free(q_new, call.qg):
            if space.distance(q_new, call.qg) > 0.0:
                nodes.append(call.qg)
                parent.append(len(nodes) - 2)
            return call.result(_branch(nodes, parent, len(nodes) - 1), "", iterations, len(nodes))


def _rrt_connect(call: _Call) -> PlanResult:
    space, step = call.space, float(call["step"])
    trees = [([call.qs], [-1]), ([call.qg], [-1])]
    iterations = 0
    while True:
        reason = call.stop(iterations)
        if reason:
            return call.result(None, reason, iterations, len(trees[0][0]) + len(trees[1][0]))
        iterations += 1
        (nodes_a, parent_a), (nodes_b, parent_b) = trees
        q_rand = space.sample(call.rng)
        _, near = _nearest(space, nodes_a, q_rand, 1)[0]
        q_new = _steer(space, nodes_a[near], q_rand, step)
        if space.valid(q_new) and call.free(nodes_a[near], q_new):
            nodes_a.append(q_new)
            parent_a.append(near)
            _, j = _nearest(space, nodes_b, q_new, 1)[0]  # connect: step greedily from b towards q_new
            while True:
                q = _steer(space, nodes_b[j], q_new, step)
                if not space.valid(q) or not call.free(nodes_b[j], q):
                    break
                nodes_b.append(q)
                parent_b.append(j)
                j = len(nodes_b) - 1
                if space.distance(q, q_new) == 0.0:
                    a = _branch(nodes_a, parent_a, len(nodes_a) - 1)
                    b = _branch(nodes_b, parent_b, j)[::-1][1:]
                    path = a + b if trees[0][0][0] is call.qs else (a + b)[::-1]
                    return call.result(path, "", iterations, len(nodes_a) + len(nodes_b))
        trees.reverse()


def _rrt_star(call: _Call) -> PlanResult:
    space, step, bias = call.space, float(call["step"]), float(call["goal_bias"])
    d = space.model.nv
    gamma = call["gamma"]
    if gamma is None:  # γ* of [Karaman, Frazzoli 2011], μ(C_free) ≤ the box of the bounds × 2π per other DoF
        spans = (space.upper - space.lower)[space.bounded]
        volume = float(np.prod(spans)) * (2.0 * math.pi) ** max(d - spans.size, 0)
        ball = math.pi ** (d / 2) / math.gamma(d / 2 + 1)
        gamma = (
            float(call["gamma_factor"]) * (2.0 * (1.0 + 1.0 / d)) ** (1.0 / d) * (volume / ball) ** (1.0 / d)
        )
    nodes, parent, cost = [call.qs], [-1], [0.0]
    goal = -1
    history: list[tuple[float, float]] = []
    iterations = 0
    while True:
        reason = call.stop(iterations)
        if reason:
            if goal >= 0:
                return call.result(_branch(nodes, parent, goal), "", iterations, len(nodes), history)
            return call.result(None, reason, iterations, len(nodes), history)
        iterations += 1
        q_dir = call.qg if call.rng.random() < bias else space.sample(call.rng)
        _, near = _nearest(space, nodes, q_dir, 1)[0]
        q_new = _steer(space, nodes[near], q_dir, step)
        if not space.valid(q_new) or not call.free(nodes[near], q_new):
            continue
        n = len(nodes) + 1
        radius = min(gamma * (math.log(n) / n) ** (1.0 / d), step)
        around = [(space.distance(q_new, nodes[i]), i) for i in range(len(nodes))]
        around = [(dist, i) for dist, i in around if dist <= radius or i == near]
        best, best_cost = near, cost[near] + space.distance(nodes[near], q_new)
        for dist, i in around:  # the parent of least cost-to-come
            if i != near and cost[i] + dist < best_cost and call.free(nodes[i], q_new):
                best, best_cost = i, cost[i] + dist
        nodes.append(q_new)
        parent.append(best)
        cost.append(best_cost)
        new = len(nodes) - 1
        for dist, i in around:  # rewire: through q_new when it shortens i's path
            if i != best and best_cost + dist < cost[i] - 1e-12 and call.free(q_new, nodes[i]):
                _reroute(parent, cost, i, new, best_cost + dist)
        to_goal = best_cost + space.distance(q_new, call.qg)
        if (
            space.distance(q_new, call.qg) <= step
            and (goal < 0 or to_goal < cost[goal] - 1e-12)
            and call.free(q_new, call.qg)
        ):
            if goal < 0:
                nodes.append(call.qg)
                parent.append(new)
                cost.append(to_goal)
                goal = len(nodes) - 1
            else:
                _reroute(parent, cost, goal, new, to_goal)
        if goal >= 0 and (not history or cost[goal] < history[-1][1] - 1e-12):
            history.append((time.perf_counter() - call.t0, cost[goal]))


def _reroute(parent: list[int], cost: list[float], i: int, new_parent: int, new_cost: float) -> None:
    """Make ``new_parent`` the parent of node i at cost-to-come ``new_cost``; i's subtree follows."""
    delta = new_cost - cost[i]
    parent[i] = new_parent
    stack = [i]
    while stack:
        m = stack.pop()
        cost[m] += delta
        stack += [c for c in range(len(parent)) if parent[c] == m]


# -- the public functions ---------------------------------------------------------------------------------


_RUN = {
    "prm": lambda call: _prm(call, lazy=False),
    "lazy_prm": lambda call: _prm(call, lazy=True),
    "visibility_prm": _visibility_prm,
    "rrt": _rrt,
    "rrt_connect": _rrt_connect,
    "rrt_star": _rrt_star,
}


def plan(
    robot_or_space: Any,
    q_start: Any,
    q_goal: Any,
    *,
    planner: str = "rrt_connect",
    rng: Any = 0,
    time_limit: float = 10.0,
    max_iterations: int | None = None,
    options: Any = None,
) -> PlanResult:
    """A path from ``q_start`` to ``q_goal`` by the planner named ``planner`` (``"rrt_connect"``, ``"rrt"``,
    ``"rrt_star"``, ``"prm"``, ``"lazy_prm"``, ``"visibility_prm"``), its edges checked at a fixed
    resolution (§6.4.3). Arguments and result as ``robokit.planning.plan``; options: see the module.

    Raises:
        InvalidArgument: unknown planner, time_limit ≤ 0, a bad rng or max_iterations, unknown option fields,
            an unbounded coordinate. NonFiniteInput, DimensionError: a malformed endpoint or number.
            OutsideLimits, ConfigurationInCollision: an endpoint outside the bounds or in C_obs.
    """
    name = _validate.choice(planner, _PLANNERS, "planner")
    call = _Call(name, robot_or_space, q_start, q_goal, rng, time_limit, max_iterations, options)
    if call.space.distance(call.qs, call.qg) == 0.0:  # already there
        return call.result([call.qs, call.qg], "", 0, 1)
    return _RUN[name](call)


def _named(name: str, doc: str) -> Any:
    """:func:`plan` with ``planner=name``: the same arguments but ``planner``, the same result."""

    def call(
        robot_or_space: Any,
        q_start: Any,
        q_goal: Any,
        *,
        rng: Any = 0,
        time_limit: float = 10.0,
        max_iterations: int | None = None,
        options: Any = None,
    ) -> PlanResult:
        return plan(
            robot_or_space,
            q_start,
            q_goal,
            planner=name,
            rng=rng,
            time_limit=time_limit,
            max_iterations=max_iterations,
            options=options,
        )

    call.__name__ = call.__qualname__ = name
    call.__doc__ = f"{doc}; see :func:`plan`."
    return call


prm = _named("prm", "PRM (§6.4.4): batches of samples joined to their k nearest nodes, Dijkstra")
lazy_prm = _named("lazy_prm", "Lazy PRM: the edges checked on the shortest path only")
visibility_prm = _named("visibility_prm", "Visibility-PRM (§6.4.4): guards and connectors")
rrt = _named("rrt", "RRT (§6.4.5): nearest node, steer with 1 unit towards q_dir")
rrt_connect = _named("rrt_connect", "RRT-Connect: two trees, the second greedily connected to the first")
rrt_star = _named("rrt_star", "RRT*: best parent and rewiring within r_n; runs its whole budget")
