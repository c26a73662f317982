"""Chapter 7 — collision detection, on Coal and Pinocchio's geometry models (and §6.2: obstacles, C_obs).

Collision detection runs in two phases (§7): a *broad phase* that keeps only the pairs of objects whose
bounding volumes overlap, and a *narrow phase* that solves, for each remaining pair, the minimum-distance
problem min_{x₁∈A₁, x₂∈A₂} ½‖x₁ − x₂‖² (§7.2.1) — through the Minkowski difference D = A₁ − A₂ (§7.2.2),
by Frank-Wolfe (§7.2.3) or GJK (§7.2.4), and EPA for the penetration depth when 0 ∈ D.

Shapes are Coal shapes (``coal.Box``, ``coal.Convex``, ...); placements are ``pin.SE3``. The textbook
algorithms (support functions, Frank-Wolfe, GJK, naive and sweep-and-prune broad phases) are in
:mod:`robokit.textbook.collision`, in numpy.

- :mod:`.shapes`            validated constructors: ``box``, ``sphere``, ``capsule``, ``cylinder``, ``cone``,
  ``ellipsoid``, ``halfspace``, ``plane``, ``convex_hull``, ``mesh``, ``load_mesh``, ``convex_hull_of``
- :mod:`.bounding_volumes`  §7.1.1–7.1.2: ``BoundingSphere``, ``AABB``, ``OBB`` (PCA), ``ConvexHullBV``
- :mod:`.managers`          §7.1.3–7.1.4: ``broad_phase(objects, method)``, incremental ``BroadPhase``
- :mod:`.narrow_phase`      §7.2: ``distance(shape1, M1, shape2, M2, method)``, ``collide``
- :mod:`.pairs`             §6.2: self-collision and environment pairs, filters by link name
- :mod:`.obstacles`         ``add_obstacle`` (fixed to the world or to a link), ``remove_obstacle``,
  ``obstacle_names``: the obstacles of a robot (Chapter 7's registry, kept here rather than in the Robot)
- :mod:`.convex`            ``convex_hulls(robot)``: a conservative, faster collision model
- :mod:`.checking`          q ∈ C_obs: ``in_collision``, ``collisions``, ``distances``, ``distance_to_collision``
- :mod:`.segment`           ``segment_in_collision(robot, q1, q2, resolution)``, ``check_segment``
- :mod:`.certified`         ``certified_segment(robot, q1, q2)``: a segment proved free by motion bounds (§6.4.3)

Example::

    import numpy as np
    import pinocchio as pin
    import robokit
    from robokit import collision

    robot = robokit.load("panda")
    table = pin.SE3(np.eye(3), np.array([0.6, 0.0, 0.2]))
    collision.add_obstacle(robot, "table", collision.box(0.5, 1.0, 0.05), table)
    collision.in_collision(robot, robot.q0)                  # False: the arm is clear of the table
    collision.distance_to_collision(robot, robot.q0).links   # the closest pair of links (its clearance: .distance)
"""

from __future__ import annotations

from robokit.collision.bounding_volumes import AABB, OBB, BoundingSphere, ConvexHullBV
from robokit.collision.certified import CertifiedSegment, MotionBounds, certified_segment, motion_bounds
from robokit.collision.checking import (
    NO_PAIR,
    PairResult,
    collisions,
    distance_to_collision,
    distances,
    in_collision,
)
from robokit.collision.convex import convex_hulls
from robokit.collision.managers import METHODS as BROAD_PHASE_METHODS
from robokit.collision.managers import BroadPhase, broad_phase, world_aabbs
from robokit.collision.narrow_phase import (
    GJK_VARIANTS,
    CollisionResult,
    Contact,
    DistanceResult,
    collide,
    distance,
)
from robokit.collision.narrow_phase import METHODS as DISTANCE_METHODS
from robokit.collision.obstacles import (
    add_obstacle,
    obstacle_names,
    obstacle_placement,
    remove_obstacle,
    set_obstacle_placement,
)
from robokit.collision.pairs import (
    environment_pairs,
    filter_pairs,
    pair_names,
    self_collision_pairs,
    set_collision_pairs,
)
from robokit.collision.segment import SegmentResult, check_segment, segment_in_collision
from robokit.collision.shapes import (
    box,
    capsule,
    cone,
    convex_hull,
    convex_hull_of,
    cylinder,
    ellipsoid,
    halfspace,
    load_mesh,
    mesh,
    plane,
    sphere,
)

__all__ = [
    "AABB",
    "BROAD_PHASE_METHODS",
    "DISTANCE_METHODS",
    "GJK_VARIANTS",
    "NO_PAIR",
    "OBB",
    "BoundingSphere",
    "BroadPhase",
    "CertifiedSegment",
    "CollisionResult",
    "Contact",
    "ConvexHullBV",
    "DistanceResult",
    "MotionBounds",
    "PairResult",
    "SegmentResult",
    "add_obstacle",
    "box",
    "broad_phase",
    "capsule",
    "certified_segment",
    "check_segment",
    "collide",
    "collisions",
    "cone",
    "convex_hull",
    "convex_hull_of",
    "convex_hulls",
    "cylinder",
    "distance",
    "distance_to_collision",
    "distances",
    "ellipsoid",
    "environment_pairs",
    "filter_pairs",
    "halfspace",
    "in_collision",
    "load_mesh",
    "mesh",
    "motion_bounds",
    "obstacle_names",
    "obstacle_placement",
    "pair_names",
    "plane",
    "remove_obstacle",
    "segment_in_collision",
    "self_collision_pairs",
    "set_collision_pairs",
    "set_obstacle_placement",
    "sphere",
    "world_aabbs",
]
