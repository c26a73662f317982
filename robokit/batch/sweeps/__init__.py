"""Three sweeps on :func:`robokit.batch.map`: a reachability map (IK, §4.1), a planning benchmark (§6.4) and a
simulation grid (§7's simulator on the incline of §5.5), each a function returning a frozen result with a summary
table and the files it wrote. ``robokit sweep ik | plan | sim`` runs them.

Every sweep is a list of items mapped by a module-level task function (picklable: the workers of the
``"processes"`` and ``"dask"`` engines import it) over one robot rebuilt once per worker; item i draws its
random numbers from its own stream (``np.random.SeedSequence(rng).spawn``), so the three engines give the same
records for the same ``rng`` — only the wall-clock times (``time_s``) differ. A task that raises gives a
:class:`~robokit.batch.Failed` entry, counted in the summary, never a crashed sweep.

- :func:`reachability`  a workspace grid of ≈ ``targets`` cell centres around the frame's reachable set (its
  bounding box over seeded random configurations, padded); each centre a position-only target of
  :func:`robokit.ik.solve` (e = p − p*, §4.1); per cell: success, the q found, the position error, the
  iterations and the translational manipulability [Yoshikawa 1985] at q (NaN where IK failed). A picture of
  the horizontal slice with the most reachable cells.
- :func:`planning_benchmark`  problems × seeds × planners on a scene of :mod:`robokit.planning.scenes`; per plan:
  success, length, iterations, nodes, collision checks, time; per planner: success rate and medians.
- :func:`simulation_grid`  the box on an incline (:func:`robokit.simulation.scenes.box_on_incline`) over
  angle × μ × Δt, each simulated for ``duration`` and compared with Coulomb's law: it sticks while
  tan θ ≤ μ, else slides with a = g (sin θ − μ cos θ).

Identical across engines also needs each task to be a function of its item and stream only: no wall clock
(planners are budgeted by ``max_iterations``, with ``time_limit`` a safety net that a run should not reach; IK
runs without a time budget), no state carried from one item to the next on the worker (each plan gets its own
:class:`~robokit.planning.space.ConfigurationSpace`, each simulation its own scene).
"""

from robokit.batch.sweeps.planning import PLANNING_PLANNERS, PlanningBenchmark, plan_cell, planning_benchmark
from robokit.batch.sweeps.reachability_map import (
    REACHABILITY_OPTIONS,
    WORKSPACE_PADDING,
    WORKSPACE_SAMPLES,
    ReachabilityMap,
    reach_cell,
    reachability,
    reachability_png,
    workspace_bounds,
    workspace_grid,
)
from robokit.batch.sweeps.simulation import (
    GRAVITY,
    SIM_ANGLES,
    SIM_DTS,
    SIM_MUS,
    SimulationGrid,
    coulomb_acceleration,
    incline_cell,
    incline_robot,
    simulation_grid,
)

__all__ = [
    "GRAVITY",
    "PLANNING_PLANNERS",
    "REACHABILITY_OPTIONS",
    "SIM_ANGLES",
    "SIM_DTS",
    "SIM_MUS",
    "WORKSPACE_PADDING",
    "WORKSPACE_SAMPLES",
    "PlanningBenchmark",
    "ReachabilityMap",
    "SimulationGrid",
    "coulomb_acceleration",
    "incline_cell",
    "incline_robot",
    "plan_cell",
    "planning_benchmark",
    "reach_cell",
    "reachability",
    "reachability_png",
    "simulation_grid",
    "workspace_bounds",
    "workspace_grid",
]
