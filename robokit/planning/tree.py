"""Rapidly-exploring random trees (§6.4.5): RRT, RRT-Connect and RRT*.

§6.4.5 grows a tree from the start: pick a random q_dir of C, take the tree's node q nearest to it, and "steer
with 1 unit towards q_dir"; the tree explores the biggest Voronoï cells first (its Voronoï bias). Here the unit
is the ``step`` option, in the metric of the :class:`~robokit.planning.space.ConfigurationSpace` (the weighted
norm of q₁ ⊖ q₀ on the manifold: S¹ joints the short way, free-flyers on SE(3)), and every edge joining two
nodes is certified collision-free by the space's edge check (:mod:`robokit.planning.edges`, §6.4.3), so a
returned path is collision-free along every geodesic segment between consecutive rows, not only at samples.

- :class:`RRT` [LaValle 1998]: one tree from q_start, the goal drawn as q_dir with probability ``goal_bias``
  (the tree then steers towards it), a node within ``step`` of q_goal tries the edge to q_goal.
- :class:`RRTConnect` [Kuffner, LaValle 2000]: a tree at each end; each iteration *extends* one tree by one step
  towards a random q_dir and *connects* the other greedily towards the new node (it keeps stepping while the
  steps are free), then the trees swap roles; optionally the straight edge q_start → q_goal is tried first.
  The default planner of :func:`robokit.planning.plan`.
- :class:`RRTStar` [Karaman, Frazzoli 2011]: RRT whose new node takes, among the nodes within
  r_n = min(γ (log n / n)^{1/d}, step) (d = nv), the parent of least cost-to-come, and then *rewires* those
  nodes through itself when that shortens their path; the cost of the path to q_goal decreases as the tree
  grows (asymptotic optimality for γ > γ* = (2 (1 + 1/d))^{1/d} (μ(C_free)/ζ_d)^{1/d}, ζ_d the volume of the
  unit d-ball), so RRT* uses its whole budget and records the best length over time in
  ``PlanResult.history``.

The inner loops call the space and the edge check raw (the endpoints are validated once by
:class:`~robokit.planning.planner.Run`); nearest neighbours come from
:class:`~robokit.planning.neighbors.NearestNeighbors` (exact, KD-tree on the space's embedding).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from robokit import _validate
from robokit.planning.neighbors import METHODS, NearestNeighbors
from robokit.planning.planner import Planner, Run
from robokit.results import PlanResult

__all__ = [
    "RRT",
    "RRTConnect",
    "RRTConnectOptions",
    "RRTOptions",
    "RRTStar",
    "RRTStarOptions",
    "free_volume_bound",
    "rewiring_gamma",
]

#: The notes' "steer with 1 unit" (§6.4.5): the default step, in the space's metric.
DEFAULT_STEP = 1.0

_NEIGHBOR_METHODS = METHODS
#: The greedy CONNECT's ways of checking its steps (:class:`RRTConnectOptions`).
CONNECT_MODES = ("steps", "prefix")


def _step(value: Any, name: str) -> float:
    return _validate.scalar(value, name, positive=True)


def _bias(value: Any, name: str) -> float:
    bias = _validate.scalar(value, name, nonnegative=True)
    if bias >= 1.0:
        from robokit.errors import InvalidArgument

        raise InvalidArgument(f"{name}: expected a probability in [0, 1), received {bias}")
    return bias


@dataclass(frozen=True)
class RRTOptions:
    """Options of :class:`RRT`.

    Attributes:
        step: the steering distance of §6.4.5 ("steer with 1 unit"), in the space's metric (> 0).
        goal_bias: probability of drawing q_goal as the direction q_dir (in [0, 1)).
        neighbors: ``"kdtree"`` or ``"brute"`` (:class:`~robokit.planning.neighbors.NearestNeighbors`).
    """

    step: float = DEFAULT_STEP
    goal_bias: float = 0.05
    neighbors: str = "kdtree"

    def __post_init__(self) -> None:
        object.__setattr__(self, "step", _step(self.step, "RRTOptions.step"))
        object.__setattr__(self, "goal_bias", _bias(self.goal_bias, "RRTOptions.goal_bias"))
        object.__setattr__(
            self, "neighbors", _validate.choice(self.neighbors, _NEIGHBOR_METHODS, "neighbors")
        )


@dataclass(frozen=True)
class RRTConnectOptions:
    """Options of :class:`RRTConnect`.

    Attributes:
        step: the extension step (§6.4.5's unit), in the space's metric (> 0); the greedy connection also
            leaves a node every ``step`` along the free part of its segment.
        direct: first try the straight edge q_start → q_goal (one edge check; the answer when it is free).
        connect: how the greedy CONNECT checks its steps: ``"steps"`` (Kuffner and LaValle's repeated EXTEND,
            one ``is_free`` per step of length ``step``, stopping at the first step that is not free) or
            ``"prefix"`` (one ``free_prefix`` query on the whole segment, nodes every ``step`` along the free
            part: the same nodes, but the boundary of the free part is located to the edge check's
            resolution, which costs more distance queries than failing one step).
        neighbors: ``"kdtree"`` or ``"brute"``.
    """

    step: float = DEFAULT_STEP
    direct: bool = True
    connect: str = "steps"
    neighbors: str = "kdtree"

    def __post_init__(self) -> None:
        object.__setattr__(self, "step", _step(self.step, "RRTConnectOptions.step"))
        object.__setattr__(self, "direct", _validate.flag(self.direct, "RRTConnectOptions.direct"))
        object.__setattr__(
            self, "connect", _validate.choice(self.connect, CONNECT_MODES, "RRTConnectOptions.connect")
        )
        object.__setattr__(
            self, "neighbors", _validate.choice(self.neighbors, _NEIGHBOR_METHODS, "neighbors")
        )


@dataclass(frozen=True)
class RRTStarOptions:
    """Options of :class:`RRTStar`.

    Attributes:
        step: η, the steering distance and the largest rewiring radius (> 0).
        goal_bias: probability of drawing q_goal as q_dir (in [0, 1)).
        gamma: γ of the rewiring radius r_n = min(γ (log n / n)^{1/d}, η); None: ``gamma_factor`` × γ* with
            μ(C_free) bounded by the volume of the space (:func:`free_volume_bound`).
        gamma_factor: the factor over γ* when ``gamma`` is None (> 1 for asymptotic optimality).
        neighbors: ``"kdtree"`` or ``"brute"``.
    """

    step: float = DEFAULT_STEP
    goal_bias: float = 0.05
    gamma: float | None = None
    gamma_factor: float = 1.1
    neighbors: str = "kdtree"

    def __post_init__(self) -> None:
        object.__setattr__(self, "step", _step(self.step, "RRTStarOptions.step"))
        object.__setattr__(self, "goal_bias", _bias(self.goal_bias, "RRTStarOptions.goal_bias"))
        if self.gamma is not None:
            object.__setattr__(
                self, "gamma", _validate.scalar(self.gamma, "RRTStarOptions.gamma", positive=True)
            )
        object.__setattr__(
            self,
            "gamma_factor",
            _validate.scalar(self.gamma_factor, "RRTStarOptions.gamma_factor", positive=True),
        )
        object.__setattr__(
            self, "neighbors", _validate.choice(self.neighbors, _NEIGHBOR_METHODS, "neighbors")
        )


# -- trees ------------------------------------------------------------------------------------------------


class _Tree:
    """Nodes (their configurations and parents) with a nearest-neighbour index."""

    __slots__ = ("nn", "nodes", "parent")

    def __init__(self, space: Any, root: np.ndarray, method: str) -> None:
        self.nn = NearestNeighbors(space, method=method)
        self.nodes: list[np.ndarray] = []
        self.parent: list[int] = []
        self.add(root, -1)

    def add(self, q: np.ndarray, parent: int) -> int:
        self.nn.add(q)
        self.nodes.append(q)
        self.parent.append(parent)
        return len(self.nodes) - 1

    def branch(self, i: int) -> list[np.ndarray]:
        """The configurations from the root to node i."""
        out = []
        parent, nodes = self.parent, self.nodes
        while i >= 0:
            out.append(nodes[i])
            i = parent[i]
        out.reverse()
        return out


# -- RRT --------------------------------------------------------------------------------------------------


class RRT(Planner, name="rrt", options=RRTOptions):
    """RRT [LaValle 1998] with goal bias (§6.4.5): ``RRT(space, RRTOptions(step=..., goal_bias=...))``.

    Each iteration draws q_dir (q_goal with probability ``goal_bias``, else a uniform sample of the space),
    finds the nearest node q_near, steers ``step`` towards q_dir (q_new = q_dir when closer) and keeps q_new
    when the edge q_near → q_new is certified free; a new node within ``step`` of q_goal tries the edge to it.
    """

    def _solve(self, run: Run) -> PlanResult:
        space, opts = self.space, self.options
        step, bias = opts.step, opts.goal_bias
        qs, qg = run.q_start, run.q_goal
        rng = run.rng
        sample, steer, distance = space.sample, space.steer, space.distance
        is_free = space.edges.is_free
        tree = _Tree(space, qs, opts.neighbors)
        nearest = tree.nn.nearest
        if distance(qs, qg) == 0.0:
            return run.success([qs, qg], iterations=0, nodes=1)
        iterations = 0
        while True:
            reason = run.exhausted(iterations)
            if reason:
                return run.failure(reason, iterations=iterations, nodes=len(tree.nodes))
            iterations += 1
            to_goal = rng.random() < bias
            q_dir = qg if to_goal else sample(rng)
            i_near, d = nearest(q_dir)
            q_near = tree.nodes[i_near]
            q_new = q_dir if d <= step else steer(q_near, q_dir, step)
            if d == 0.0 or not is_free(q_near, q_new):
                continue
            j = tree.add(q_new, i_near)
            if to_goal and d <= step:  # q_new is q_goal
                return run.success(tree.branch(j), iterations=iterations, nodes=len(tree.nodes))
            if distance(q_new, qg) <= step and is_free(q_new, qg):
                k = tree.add(qg, j)
                return run.success(tree.branch(k), iterations=iterations, nodes=len(tree.nodes))


# -- RRT-Connect --------------------------------------------------------------------------------------------


class RRTConnect(Planner, name="rrt_connect", options=RRTConnectOptions):
    """RRT-Connect [Kuffner, LaValle 2000]: two trees, extend one towards a sample, connect the other greedily.

    The greedy CONNECT repeats EXTEND towards the same target q_new while the steps are free; the steps lie on
    the geodesic from the other tree's nearest node q_b to q_new. ``connect="steps"`` (default) checks them one
    by one (``is_free`` per step, the first step not free ends it: a certified check fails fast, the midpoint
    first); ``connect="prefix"`` asks ``free_prefix(q_b, q_new)`` once (the largest t with γ([0, t]) certified
    free) and leaves a node every ``step`` along the free part. Both add the same nodes; on the Panda scene
    the steps cost fewer distance queries (locating the end of the free part precisely is what costs).
    Reaching q_new joins the trees.
    """

    def _solve(self, run: Run) -> PlanResult:
        space, opts = self.space, self.options
        step = opts.step
        qs, qg = run.q_start, run.q_goal
        rng = run.rng
        sample, steer, distance, interpolate = space.sample, space.steer, space.distance, space.interpolate
        edges = space.edges
        is_free = edges.is_free
        free_prefix = edges.free_prefix if opts.connect == "prefix" else None
        if distance(qs, qg) == 0.0:
            return run.success([qs, qg], iterations=0, nodes=2)
        if opts.direct and is_free(qs, qg):
            return run.success([qs, qg], iterations=0, nodes=2)
        a, b = _Tree(space, qs, opts.neighbors), _Tree(space, qg, opts.neighbors)
        a_is_start = True
        iterations = 0
        while True:
            reason = run.exhausted(iterations)
            if reason:
                return run.failure(reason, iterations=iterations, nodes=len(a.nodes) + len(b.nodes))
            iterations += 1
            q_dir = sample(rng)
            # EXTEND tree a by one step towards q_dir
            i_near, d = a.nn.nearest(q_dir)
            q_near = a.nodes[i_near]
            q_new = q_dir if d <= step else steer(q_near, q_dir, step)
            if d > 0.0 and is_free(q_near, q_new):
                i_new = a.add(q_new, i_near)
                # CONNECT tree b greedily towards q_new
                j, d_b = b.nn.nearest(q_new)
                q_b = b.nodes[j]
                if free_prefix is not None:
                    t = free_prefix(q_b, q_new)
                    reached = t >= 1.0
                    n_steps = math.floor(t * d_b / step) if d_b > 0.0 else 0
                    if reached and n_steps * step >= d_b:
                        n_steps -= 1  # the last node is q_new itself
                    for k in range(1, n_steps + 1):
                        j = b.add(interpolate(q_b, q_new, k * step / d_b), j)
                else:
                    reached = True
                    q_from = q_b
                    while True:
                        gap = distance(q_from, q_new)
                        if gap <= step:
                            reached = is_free(q_from, q_new)
                            break
                        q_step = steer(q_from, q_new, step)
                        if not is_free(q_from, q_step):
                            reached = False
                            break
                        j = b.add(q_step, j)
                        q_from = q_step
                if reached:
                    if a_is_start:  # q_start … q_new, then b's node j … q_goal
                        path = a.branch(i_new) + b.branch(j)[::-1]
                    else:  # b grows from q_start: q_start … its node j, then q_new … q_goal
                        path = b.branch(j) + a.branch(i_new)[::-1]
                    return run.success(path, iterations=iterations, nodes=len(a.nodes) + len(b.nodes))
            a, b = b, a
            a_is_start = not a_is_start


# -- RRT* -------------------------------------------------------------------------------------------------


def free_volume_bound(space: Any) -> float:
    """An upper bound of μ(C_free) ≤ μ(C) in the space's weighted metric, for γ* of RRT*.

    Vector-space coordinates contribute w·(upper − lower) (their bounds), an S¹ joint 2π·w, a planar joint's
    angle 2π·w, a spherical (or free-flyer) rotation w³·(4/3)π⁴ (the image of log: the ball of radius π, whose
    Haar density (2 − 2cos θ)/θ² ≤ 1 makes this an upper bound).
    """
    model = space.model
    lower, upper = np.asarray(space.lower), np.asarray(space.upper)
    w = np.asarray(space.weights, dtype=float)
    volume = 1.0
    for joint in model.joints[1:]:
        iq, iv, nq, nv = joint.idx_q, joint.idx_v, joint.nq, joint.nv
        kind = joint.shortname()
        ww = w[iv : iv + nv]
        if nq == nv:  # a vector space (revolute, prismatic, translation, ...): its box
            volume *= float(np.prod(ww * (upper[iq : iq + nq] - lower[iq : iq + nq])))
        elif nq == 2 and nv == 1:  # S¹
            volume *= 2.0 * math.pi * float(ww[0])
        elif "Planar" in kind:  # (x, y, cos θ, sin θ)
            volume *= float(np.prod(ww[:2] * (upper[iq : iq + 2] - lower[iq : iq + 2])))
            volume *= 2.0 * math.pi * float(ww[2])
        elif "FreeFlyer" in kind:  # (p, quaternion)
            volume *= float(np.prod(ww[:3] * (upper[iq : iq + 3] - lower[iq : iq + 3])))
            volume *= float(np.prod(ww[3:])) * 4.0 / 3.0 * math.pi**4
        else:  # spherical
            volume *= float(np.prod(ww)) * 4.0 / 3.0 * math.pi**4
    return volume


def rewiring_gamma(space: Any, factor: float = 1.1) -> float:
    """``factor`` × γ*, γ* = (2 (1 + 1/d))^{1/d} (μ/ζ_d)^{1/d} [Karaman, Frazzoli 2011], d = nv, ζ_d the
    volume of the unit d-ball and μ = :func:`free_volume_bound`."""
    d = int(space.nv)
    zeta = math.pi ** (d / 2.0) / math.gamma(d / 2.0 + 1.0)
    return factor * (2.0 * (1.0 + 1.0 / d)) ** (1.0 / d) * (free_volume_bound(space) / zeta) ** (1.0 / d)


class RRTStar(Planner, name="rrt_star", options=RRTStarOptions):
    """RRT* [Karaman, Frazzoli 2011]: choose the best parent among the near nodes, then rewire them.

    Iteration n: q_new as in RRT (steer ``step`` towards q_dir from the nearest node, the edge certified); the
    near set X_near = the nodes within r_n = min(γ (log n / n)^{1/d}, step); the parent is the near node of
    least c(x) + d(x, q_new) whose edge to q_new is free (tried in that order, the first free one wins); then
    each near node x with c(q_new) + d(q_new, x) < c(x) and a free edge is re-parented to q_new and the new cost
    propagates to its subtree. q_goal joins the tree as a node once reached (and is rewired like any other);
    every decrease of its cost-to-come is recorded as (time [s], length) in ``PlanResult.history``. The run
    continues until the budget is spent (time or ``max_iterations``) and returns the best path then.
    """

    def _solve(self, run: Run) -> PlanResult:
        space, opts = self.space, self.options
        step, bias = opts.step, opts.goal_bias
        qs, qg = run.q_start, run.q_goal
        rng = run.rng
        sample, steer, distance = space.sample, space.steer, space.distance
        is_free = space.edges.is_free
        gamma = opts.gamma if opts.gamma is not None else rewiring_gamma(space, opts.gamma_factor)
        inv_d = 1.0 / max(int(space.nv), 1)
        tree = _Tree(space, qs, opts.neighbors)
        nn = tree.nn
        nodes, parent = tree.nodes, tree.parent
        cost: list[float] = [0.0]
        children: list[list[int]] = [[]]
        goal = -1
        best = math.inf
        history: list[tuple[float, float]] = []
        if distance(qs, qg) == 0.0:
            return run.success([qs, qg], iterations=0, nodes=1)
        iterations = 0
        while True:
            reason = run.exhausted(iterations)
            if reason:
                if goal < 0:
                    return run.failure(reason, iterations=iterations, nodes=len(nodes), history=history)
                return run.success(
                    tree.branch(goal), iterations=iterations, nodes=len(nodes), history=history
                )
            iterations += 1
            to_goal = goal < 0 and rng.random() < bias
            q_dir = qg if to_goal else sample(rng)
            i_near, d = nn.nearest(q_dir)
            if d == 0.0:
                continue
            q_near = nodes[i_near]
            reaches_goal = to_goal and d <= step
            q_new = q_dir if d <= step else steer(q_near, q_dir, step)
            if not is_free(q_near, q_new):
                continue
            n = len(nodes)
            r = min(gamma * (math.log(n + 1) / (n + 1)) ** inv_d, step)
            near_idx, near_dist = nn.radius(q_new, r)
            near: list[int] = near_idx.tolist()
            dists: list[float] = near_dist.tolist()
            # choose the parent: the least c(x) + d(x, q_new) whose edge is free; q_near's edge is known free
            d_near = distance(q_near, q_new)
            best_parent, best_cost = i_near, cost[i_near] + d_near
            order = sorted(range(len(near)), key=lambda m: cost[near[m]] + dists[m])
            for m in order:
                x = near[m]
                c = cost[x] + dists[m]
                if c >= best_cost:
                    break
                if is_free(nodes[x], q_new):
                    best_parent, best_cost = x, c
                    break
            k = tree.add(q_new, best_parent)
            cost.append(best_cost)
            children.append([])
            children[best_parent].append(k)
            if reaches_goal:
                goal = k
            # rewire the near nodes through q_new
            for m, x in enumerate(near):
                if x == best_parent:
                    continue
                c = best_cost + dists[m]
                if c < cost[x] - 1e-12 and is_free(q_new, nodes[x]):
                    children[parent[x]].remove(x)
                    parent[x] = k
                    children[k].append(x)
                    delta = c - cost[x]
                    stack = [x]
                    while stack:  # the subtree's costs drop by the same amount
                        y = stack.pop()
                        cost[y] += delta
                        stack.extend(children[y])
            if goal < 0 and not reaches_goal and distance(q_new, qg) <= step and is_free(q_new, qg):
                goal = tree.add(qg, k)
                cost.append(best_cost + distance(q_new, qg))
                children.append([])
                children[k].append(goal)
            if goal >= 0 and cost[goal] < best - 1e-12:
                best = cost[goal]
                history.append((run.elapsed(), best))
