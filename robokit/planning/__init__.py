"""Chapter 6 — motion planning: find a path in C_free from q_start to q_goal (§6.2.2), on the collision layer
of Chapter 7 (:mod:`robokit.collision` holds the obstacles and the pairs).

The configuration space and its tools (§6.1, §6.4.2–6.4.3):

- :mod:`.space`      ``ConfigurationSpace(robot, *, bounds, weights, margin)``: sampling, the metric
  ‖W (q₂ ⊖ q₁)‖, the geodesic, steering, ``is_valid`` (q ∈ C_free within the limits), ``check_endpoint``;
  revolute, continuous (S¹), prismatic, planar (SE(2)), spherical (SO(3)) and free-flyer (SE(3)) joints
- :mod:`.sampling`   §6.4.2: ``uniform``, ``halton``, ``sobol``, ``gaussian``, ``bridge_test``,
  ``obstacle_based`` (each with an explicit ``rng``) and ``sampler_figure`` (the notes' Figure 6.7)
- :mod:`.neighbors`  ``NearestNeighbors(space, method="kdtree" | "brute")``: exact on the manifold
- :mod:`.edges`      §6.4.3: ``EdgeChecker``, the certified edge check planners use (a segment is free when
  the clearance at its ends exceeds how far any point of the robot can move along it; bisection, midpoint
  first), or the sampled one at a fixed resolution for comparison; :func:`robokit.collision.certified_segment`
  is the validated call

The planners (§6.4.4–6.4.5), one entry point and one result (:class:`robokit.results.PlanResult`):

- :mod:`.planner`    ``plan(robot_or_space, q_start, q_goal, *, planner="rrt_connect", rng, time_limit,
  max_iterations, options)`` and one function per planner (``prm``, ``lazy_prm``, ``visibility_prm``, ``rrt``,
  ``rrt_connect``, ``rrt_star``); ``Planner``, the base class (``register`` adds one)
- :mod:`.roadmap`    ``PRM`` (k-nearest or radius connection; build once, query many times), ``LazyPRM``,
  ``VisibilityPRM`` (guards and connectors)
- :mod:`.tree`       ``RRT`` (goal bias, steer with one unit), ``RRTConnect``, ``RRTStar`` (length over time)
- :mod:`.shortcutting` random shortcutting, each shortcut certified like any edge
- :mod:`.timing`     ``time_parameterize``: rest-to-rest trapezoidal profiles within the velocity and
  acceleration limits, ``check_trajectory`` re-checks the timed motion

Combinatorial planning in the plane (§6.2.2, §6.3.2), exact and complete:

- :mod:`.polygons`   ``Polygon``, ``PolygonScene`` (obstacles, workspace, translating robot; C_free),
  ``notes_scene`` (the notes' Figures 6.2 and 6.3)
- :mod:`.minkowski`  the C-obstacle K_o ⊕ (−K_r) (robokit's erratum of §6.2.2), ``minkowski_sum``
- :mod:`.cells`      the vertical cell decomposition by plane sweep, its roadmap and ``plan_cells``
- :mod:`.visibility`  the visibility graph and the ``shortest_path``
- :mod:`.figures`    the pictures of C-obstacles, cells, roadmaps and paths (Figures 6.2–6.6)

And :mod:`.scenes`, the benchmark's and the tour's scenes (pyroboplan's Panda scene, Talos' left arm among
shelves, a free-flyer through a hole in a wall, a planar scene) with seeded start/goal problems.

The textbook twins (plain loops, brute-force neighbours, edges sampled at a fixed resolution, the O(n²)
constructions in the plane) are in :mod:`robokit.textbook.planning`, under the same names. Trajectory
optimisation (§6.3.3) belongs to Chapter 8.

Example::

    import robokit
    from robokit import planning

    scene = planning.panda_scene()                  # the Panda among pyroboplan's five obstacles
    start, goal = next(iter(planning.problems(scene, 1, rng=0)))
    result = planning.plan(scene.robot, start, goal, planner="rrt_connect", rng=0)
    result.success, result.length, result.path.shape                # True, ..., (k, 7)
    space = scene.space()
    path = planning.shortcut(space, result.path, rng=0)             # never longer, each shortcut certified
    timed = planning.time_parameterize(space, path)                 # rest-to-rest, within the limits
"""

from __future__ import annotations

from robokit.planning.cells import CellDecomposition, plan_cells, vertical_decomposition
from robokit.planning.edges import EdgeChecker
from robokit.planning.figures import plot_c_obstacles, plot_cells, plot_visibility_graph
from robokit.planning.minkowski import c_obstacle, c_obstacles, minkowski_sum
from robokit.planning.neighbors import METHODS as NEIGHBOR_METHODS
from robokit.planning.neighbors import NearestNeighbors
from robokit.planning.planner import (
    ITERATION_LIMIT,
    PLANNERS,
    TIME_LIMIT,
    Planner,
    lazy_prm,
    plan,
    planner_class,
    prm,
    register,
    rrt,
    rrt_connect,
    rrt_star,
    visibility_prm,
)
from robokit.planning.polygons import Polygon, PolygonScene, notes_scene
from robokit.planning.roadmap import PRM, LazyPRM, PRMOptions, VisibilityPRM, VisibilityPRMOptions
from robokit.planning.sampling import (
    SAMPLERS,
    bridge_test,
    gaussian,
    halton,
    obstacle_based,
    sampler_figure,
    sobol,
    uniform,
)
from robokit.planning.scenes import (
    SCENES,
    Problem,
    Scene,
    free_flyer_wall,
    panda_scene,
    planar_scene,
    problems,
    pyroboplan_panda_scene,
    scene,
    talos_arm_shelves,
)
from robokit.planning.shortcutting import shortcut
from robokit.planning.space import ConfigurationSpace
from robokit.planning.timing import TimedPath, TrajectoryCheck, check_trajectory, time_parameterize
from robokit.planning.tree import RRT, RRTConnect, RRTConnectOptions, RRTOptions, RRTStar, RRTStarOptions
from robokit.planning.visibility import VisibilityGraph, shortest_path, visibility_graph

__all__ = [
    "ITERATION_LIMIT",
    "NEIGHBOR_METHODS",
    "PLANNERS",
    "PRM",
    "RRT",
    "SAMPLERS",
    "SCENES",
    "TIME_LIMIT",
    "CellDecomposition",
    "ConfigurationSpace",
    "EdgeChecker",
    "LazyPRM",
    "NearestNeighbors",
    "PRMOptions",
    "Planner",
    "Polygon",
    "PolygonScene",
    "Problem",
    "RRTConnect",
    "RRTConnectOptions",
    "RRTOptions",
    "RRTStar",
    "RRTStarOptions",
    "Scene",
    "TimedPath",
    "TrajectoryCheck",
    "VisibilityGraph",
    "VisibilityPRM",
    "VisibilityPRMOptions",
    "bridge_test",
    "c_obstacle",
    "c_obstacles",
    "check_trajectory",
    "free_flyer_wall",
    "gaussian",
    "halton",
    "lazy_prm",
    "minkowski_sum",
    "notes_scene",
    "obstacle_based",
    "panda_scene",
    "plan",
    "plan_cells",
    "planar_scene",
    "planner_class",
    "plot_c_obstacles",
    "plot_cells",
    "plot_visibility_graph",
    "prm",
    "problems",
    "pyroboplan_panda_scene",
    "register",
    "rrt",
    "rrt_connect",
    "rrt_star",
    "sampler_figure",
    "scene",
    "shortcut",
    "shortest_path",
    "sobol",
    "talos_arm_shelves",
    "time_parameterize",
    "uniform",
    "vertical_decomposition",
    "visibility_graph",
    "visibility_prm",
]
