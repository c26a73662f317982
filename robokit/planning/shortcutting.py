"""Path shortening by shortcuts (§6.4, post-processing): every shortcut is an edge certified free.

A sampling-based planner's path zigzags (§6.4.5's random steps); a *shortcut* joins two points of the path by
the geodesic segment between them (``pin.interpolate``) when that segment is collision-free, and drops what lay
between. :func:`shortcut` does

1. optionally (``greedy=True``) a deterministic pass: from each kept waypoint q_i, the farthest later waypoint
   q_j whose edge q_i → q_j is free (tried from the last one down) becomes the next kept one;
2. ``iterations`` random shortcuts [Geraerts, Overmars 2007]: two arc-length positions u < v drawn uniformly
   on the path, the points γ(u), γ(v) on their segments, and the edge γ(u) → γ(v) kept when it is certified
   free by the space's edge check (:mod:`robokit.planning.edges`) and shorter than the part it replaces.

A shortcut is accepted only when it makes the path shorter in the space's metric (the comparison is explicit:
on SE(3) the metric of log₆ need not obey the triangle inequality), so the length never increases; the new
points lie on the old, certified segments (a sub-segment of a geodesic segment is the same curve), so every
segment of the result is certified free.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robokit import _validate
from robokit.planning.planner import as_space
from robokit.planning.timing import _waypoints

__all__ = ["shortcut"]

#: A shortcut must shorten the path by this fraction of its length at least (rounding never lengthens it).
_GAIN = 1e-9


def _greedy(P: list[np.ndarray], distance: Any, is_free: Any) -> list[np.ndarray]:
    out = [P[0]]
    i, k = 0, len(P)
    while i < k - 1:
        nxt = i + 1
        along = 0.0
        lengths = [distance(P[m], P[m + 1]) for m in range(i, k - 1)]
        cumulative = np.cumsum(lengths)  # cumulative[m - i - 1] = length from P[i] to P[m]
        for j in range(k - 1, i + 1, -1):
            along = float(cumulative[j - i - 1])
            direct = distance(P[i], P[j])
            if direct < along * (1.0 - _GAIN) and is_free(P[i], P[j]):
                nxt = j
                break
        out.append(P[nxt])
        i = nxt
    return out


def shortcut(
    space: Any,
    path: Any,
    *,
    rng: Any = 0,
    iterations: int = 100,
    greedy: bool = True,
) -> np.ndarray:
    """A shorter path with the same endpoints, each new edge certified free.

    Args:
        space: the :class:`~robokit.planning.space.ConfigurationSpace` the path was planned in (its metric and
            edge check), or a Robot (a space with the defaults).
        path: (k, nq) waypoints from q_start to q_goal, or a successful :class:`~robokit.results.PlanResult`.
        rng: seed (int ≥ 0), numpy Generator or None of the random shortcuts.
        iterations: number of random shortcut attempts (≥ 0).
        greedy: first run the deterministic farthest-visible-waypoint pass.

    Returns:
        (m, nq) read-only waypoints, m ≤ k + iterations (a shortcut adds two points and drops one at least),
        first and last rows those of ``path``; its length (``space.path_length``) is at most that of ``path``.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: a malformed path. InvalidArgument: a bad
        ``iterations``, ``greedy`` or ``rng``; a failed PlanResult.
    """
    space = as_space(space)
    P0 = _waypoints(space.robot, path)
    n_iter = _validate.integer(iterations, "iterations", minimum=0)
    do_greedy = _validate.flag(greedy, "greedy")
    generator = _validate.generator(rng)
    distance, interpolate = space.distance, space.interpolate
    is_free = space.edges.is_free
    P = [np.array(row) for row in P0]
    if do_greedy and len(P) > 2:
        P = _greedy(P, distance, is_free)
    for _ in range(n_iter):
        k = len(P)
        if k < 3:
            break
        lengths = np.array([distance(P[m], P[m + 1]) for m in range(k - 1)])
        cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
        total = float(cumulative[-1])
        if total <= 0.0:
            break
        u, v = np.sort(generator.uniform(0.0, total, size=2))
        i = min(int(np.searchsorted(cumulative, u, side="right")) - 1, k - 2)
        j = min(int(np.searchsorted(cumulative, v, side="right")) - 1, k - 2)
        if i == j or lengths[i] == 0.0 or lengths[j] == 0.0:
            continue
        s_u = min(max((u - cumulative[i]) / lengths[i], 0.0), 1.0)
        s_v = min(max((v - cumulative[j]) / lengths[j], 0.0), 1.0)
        p_u = interpolate(P[i], P[i + 1], s_u)
        p_v = interpolate(P[j], P[j + 1], s_v)
        # the part replaced, measured as the path will be (its pieces on the old segments)
        old = distance(p_u, P[i + 1]) + float(cumulative[j] - cumulative[i + 1]) + distance(P[j], p_v)
        new = distance(p_u, p_v)
        if not new < old - _GAIN * total:
            continue
        head = P[: i + 1] + ([p_u] if distance(P[i], p_u) > 0.0 else [])
        tail = ([p_v] if distance(p_v, P[j + 1]) > 0.0 else []) + P[j + 1 :]
        a, b = head[-1], tail[0]
        if not is_free(a, b):
            continue
        P = head + tail
    out = np.array(P, dtype=float).reshape(-1, space.nq)
    out.setflags(write=False)
    return out
