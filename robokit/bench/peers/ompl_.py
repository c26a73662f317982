"""OMPL's side of ``robokit bench planning``: RRTConnect and PRM of the Open Motion Planning Library
[Sucan, Moll, Kavraki 2012] through its Python bindings (``pip install ompl``, 2.0.1), on robokit's scenes.

What OMPL is given, so that the comparison is planner against planner:

- the state space: a ``RealVectorStateSpace`` of dimension nq with the joint limits of the scene's
  :class:`~robokit.planning.space.ConfigurationSpace` as bounds (vector-space scenes only: OMPL's SE(3)
  interpolation — straight position, slerp rotation — is not Pinocchio's geodesic, so on the free-flyer scene a
  re-check of its waypoints would test other motions than OMPL validated; such scenes raise
  ``NotImplementedError`` and the benchmark skips OMPL there with the reason);
- the state validity checker: robokit's collision test, raw — ``pin.computeCollisions`` with
  ``stop_at_first=True`` on the scene's collision model and pairs (its own ``Data``/``GeometryData``), the call
  :func:`robokit.collision.in_collision` makes after validating q (OMPL's sampler keeps states within the
  bounds);
- motion validation: OMPL's ``DiscreteMotionValidator`` at the benchmark's resolution δ: the longest valid
  segment fraction is δ / (the space's maximum extent), so an edge of length L (Euclidean norm in joint space,
  [rad]: robokit's metric with unit weights) is checked at ⌈L / δ⌉ + 1 states, consecutive ones ≤ δ apart;
- the planners' own defaults otherwise (RRTConnect's range: 0.2 × the maximum extent; PRM's default
  connection strategy, k = 10 nearest neighbours), a fresh planner per problem (PRM's roadmap is not kept
  between queries), the wall-clock limit of the benchmark; a solution counts only when it is exact;
- simplification: ``SimpleSetup.simplifySolution()`` (OMPL's ``PathSimplifier.simplifyMax``: reduce vertices,
  shortcuts, B-spline smoothing, each new motion validated at δ), timed separately.

OMPL's random numbers come from one process-wide seed (``ompl.util.RNG.setSeed``, which must be set before
the first planner is made: :func:`make_planner` sets it once, from the benchmark's seed); a run is
reproducible as a whole, not problem by problem. ``ompl`` is imported at the top: importing this adapter is
the test of whether OMPL can be used (:func:`robokit.bench.peers.adapter`).
"""

from __future__ import annotations

import importlib.metadata
import time
from typing import Any

import numpy as np
import pinocchio as pin
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from robokit.bench.planning import Outcome, Prepared

__all__ = ["PLANNERS", "make_planner", "version"]

#: The OMPL planners the benchmark runs: robokit's name → OMPL's class.
PLANNERS: dict[str, Any] = {"rrt_connect": og.RRTConnect, "prm": og.PRM}

_seeded: list[int] = []


def version() -> str:
    try:
        return importlib.metadata.version("ompl")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - a source build
        return "unknown"


def _vector_bounds(space: Any) -> tuple[np.ndarray, np.ndarray]:
    model = space.model
    if any(j.nq != j.nv for j in model.joints[1:]) or not (
        np.all(np.isfinite(space.lower)) and np.all(np.isfinite(space.upper))
    ):
        raise NotImplementedError(
            "the OMPL adapter plans on a RealVectorStateSpace: this scene has a free-flyer, planar, spherical or "
            "continuous joint (OMPL's interpolation on it is not Pinocchio's geodesic)"
        )
    return np.array(space.lower, dtype=float), np.array(space.upper, dtype=float)


def make_planner(
    space: Any, planner: str, *, resolution: float, time_limit: float, seed: int, simplify: bool = True
) -> Prepared:
    """OMPL's ``planner`` (a key of :data:`PLANNERS`) on ``space`` (a robokit ConfigurationSpace of a scene):
    ``solve(q_start, q_goal, seed) -> Outcome`` (the per-problem seed is not used: OMPL has one process-wide
    seed, ``seed`` here, set on the first call of this function)."""
    if not _seeded:
        ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)
        _seeded.append(int(seed))
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    cls = PLANNERS[planner]
    lower, upper = _vector_bounds(space)
    nq = space.nq
    robot = space.robot
    model, cmodel = robot.model, robot.collision_model
    data, cdata = model.createData(), cmodel.createData()
    compute = pin.computeCollisions

    state_space = ob.RealVectorStateSpace(nq)
    bounds = ob.RealVectorBounds(nq)
    for i in range(nq):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    state_space.setBounds(bounds)
    state_space.setLongestValidSegmentFraction(resolution / state_space.getMaximumExtent())
    setup = og.SimpleSetup(state_space)
    counter = [0]
    q = np.zeros(nq)
    indices = range(nq)

    def valid(state: Any) -> bool:
        counter[0] += 1
        for i in indices:
            q[i] = state[i]
        return not compute(model, data, cmodel, cdata, q, True)

    setup.setStateValidityChecker(valid)
    si = setup.getSpaceInformation()
    setup.setPlanner(cls(si))
    setup.setup()
    segment = state_space.getLongestValidSegmentLength()
    probe = cls(si)
    probe.setup()
    detail = (
        f"range {probe.getRange():.3f} rad" if planner == "rrt_connect" else "default connection strategy"
    )

    def states(path: Any) -> np.ndarray:
        return np.array(
            [[path.getState(k)[i] for i in indices] for k in range(path.getStateCount())], dtype=float
        ).reshape(-1, nq)

    def solve(
        q_start: np.ndarray, q_goal: np.ndarray, problem_seed: int, limit: float | None = None
    ) -> Outcome:
        setup.clear()
        setup.setPlanner(cls(si))
        start, goal = state_space.allocState(), state_space.allocState()
        for i in indices:
            start[i] = float(q_start[i])
            goal[i] = float(q_goal[i])
        setup.setStartAndGoalStates(start, goal)
        counter[0] = 0
        t0 = time.perf_counter()
        status = setup.solve(float(limit or time_limit))
        plan_s = time.perf_counter() - t0
        checks = counter[0]
        if not setup.haveExactSolutionPath():
            empty = np.zeros((0, nq))
            return Outcome(False, empty, empty, plan_s, 0.0, checks, str(status.asString()), checks)
        raw = states(setup.getSolutionPath())
        shortened = raw
        shorten_s = 0.0
        if simplify:
            t0 = time.perf_counter()
            setup.simplifySolution()
            shorten_s = time.perf_counter() - t0
            shortened = states(setup.getSolutionPath())
        return Outcome(True, raw, shortened, plan_s, shorten_s, checks, "", checks)

    note = (
        f"ompl_{planner} = OMPL {version()} og.{cls.__name__} ({detail}) on a RealVectorStateSpace({nq}) with the "
        f"joint limits, validity = raw pin.computeCollisions on the scene's pairs, DiscreteMotionValidator with "
        f"longest valid segment {segment:.4g} rad (= δ), exact solutions only, a fresh planner per problem, "
        "simplifySolution() (simplifyMax) timed apart; one process-wide OMPL seed"
    )
    return Prepared(solve, note)
