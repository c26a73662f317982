"""pyroboplan's side of ``robokit bench planning``: its RRT planner in RRT-Connect mode on its own scene.

pyroboplan 1.3.1 (``pip install --no-deps pyroboplan==1.3.1``: its metadata pins Pinocchio 4.0, its code runs on
4.1) is an educational pure-Python planning library on Pinocchio. The benchmark gives it the scene
:func:`robokit.planning.scenes.pyroboplan_panda_scene` — its own Panda URDF and SRDF, its five obstacles, its
74 collision pairs — as the ``pin.Model`` and ``pin.GeometryModel`` it plans on (the fingers locked, as for the
other planners: 7 DoF), and the same problems.

Settings (``RRTPlannerOptions``): ``rrt_connect=True`` and ``bidirectional_rrt=True`` (RRT-Connect),
``max_step_size`` = the benchmark's resolution δ (its collision checks along an edge are ≤ δ apart in the
joint-space Euclidean norm, its default 0.05), ``max_connection_dist`` = robokit's RRT-Connect step (its
default, ∞, makes an extension fail whenever the whole segment to the sample is not free),
``goal_biasing_probability`` 0, ``collision_distance_padding`` 0, ``max_planning_time`` = the benchmark's
limit, ``rng_seed`` = the problem's seed (pyroboplan seeds numpy's global generator with it). Its path is then
shortened by its own ``shortcut_path`` (100 iterations, checks at δ), timed apart. Its shortened paths are
re-checked like every path, and they collide: ``shortcut_path`` (1.3.1) validates the shortcut q_low → q_high
(q_low on the segment ending at waypoint i = idx_low) but then writes q_low over waypoint i and keeps
``path[:i] + path[idx_high - 1:]``, which drops q_low: the path it returns joins waypoint i − 1 to q_high, a
segment it never checked. pyroboplan prints its
progress; the adapter swallows it. pyroboplan does not count its collision checks (``checks`` is ``None``).

``pyroboplan.planning`` is imported at the top: importing this adapter is the test of whether pyroboplan can
be used (:func:`robokit.bench.peers.adapter`).
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import io
import time
import warnings
from typing import Any

import numpy as np

with warnings.catch_warnings():  # pyroboplan imports meshcat, whose zmq event loop warns of its deprecation
    warnings.simplefilter("ignore", DeprecationWarning)
    from pyroboplan.planning.path_shortcutting import shortcut_path
    from pyroboplan.planning.rrt import RRTPlanner, RRTPlannerOptions

from robokit.bench.planning import Outcome, Prepared

__all__ = ["SHORTCUT_ITERATIONS", "make_planner", "version"]

#: Iterations of pyroboplan's ``shortcut_path`` (its default).
SHORTCUT_ITERATIONS = 100


def version() -> str:
    try:
        return importlib.metadata.version("pyroboplan")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover
        return "unknown"


def make_planner(space: Any, *, step: float, resolution: float, time_limit: float) -> Prepared:
    """pyroboplan's RRT-Connect on ``space`` (the ConfigurationSpace of pyroboplan's scene):
    ``solve(q_start, q_goal, seed) -> Outcome``."""
    robot = space.robot
    model, cmodel = robot.model, robot.collision_model
    nq = space.nq

    def solve(q_start: np.ndarray, q_goal: np.ndarray, seed: int, limit: float | None = None) -> Outcome:
        options = RRTPlannerOptions(
            max_step_size=resolution,
            max_connection_dist=step,
            rrt_connect=True,
            bidirectional_rrt=True,
            max_planning_time=limit or time_limit,
            rng_seed=int(seed) % (2**32),
            goal_biasing_probability=0.0,
            collision_distance_padding=0.0,
        )
        planner = RRTPlanner(model, cmodel, options)
        with contextlib.redirect_stdout(io.StringIO()):
            t0 = time.perf_counter()
            path = planner.plan(np.array(q_start, dtype=float), np.array(q_goal, dtype=float))
            plan_s = time.perf_counter() - t0
            if not path:
                empty = np.zeros((0, nq))
                return Outcome(False, empty, empty, plan_s, 0.0, None, "no path (time limit)")
            raw = np.array(path, dtype=float).reshape(-1, nq)
            t0 = time.perf_counter()
            short = shortcut_path(
                model, cmodel, list(raw), max_iters=SHORTCUT_ITERATIONS, max_step_size=resolution
            )
            shorten_s = time.perf_counter() - t0
        return Outcome(True, raw, np.array(short, dtype=float).reshape(-1, nq), plan_s, shorten_s, None, "")

    note = (
        f"pyroboplan_rrt_connect = pyroboplan {version()} RRTPlanner(rrt_connect=True, bidirectional_rrt=True, "
        f"max_step_size={resolution:g} (= δ), max_connection_dist={step:g} (robokit's step), no goal bias) on its "
        f"own Panda scene (74 pairs), rng_seed = the problem's seed; shortcut_path({SHORTCUT_ITERATIONS} "
        "iterations) timed apart; its checks are not counted"
    )
    return Prepared(solve, note)
