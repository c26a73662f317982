"""Convex hulls of a robot's collision meshes: a conservative, faster collision model (§7.1.2, §7.2).

The convex hull conv(K) of a mesh K contains K, so for every pair

    conv(K_i) ∩ conv(K_j) = ∅  ⇒  K_i ∩ K_j = ∅,      d(conv K_i, conv K_j) ≤ d(K_i, K_j):

a configuration free for the hulls is free for the meshes (the hull model never misses a collision; it may
report a collision the meshes do not have, in the concavities). The narrow phase on two convex polytopes is a
single GJK/EPA run on their support functions (§7.2.4) instead of a traversal of two bounding-volume
hierarchies of triangles, which is why the hull model is faster: on the Panda (44 pairs, 9 meshes),
``pin.computeCollisions`` takes about 15 µs instead of 37 µs and ``pin.computeDistances`` about 38 µs instead
of 2.6 ms (2-core Xeon, medians over random configurations).
"""

from __future__ import annotations

import contextlib

import coal
import numpy as np

from robokit.collision.obstacles import _copy_obstacles, obstacle_names
from robokit.collision.shapes import convex_hull_of
from robokit.errors import InvalidArgument
from robokit.robot import Robot

__all__ = ["convex_hulls"]


def convex_hulls(robot: Robot, *, obstacles: bool = False) -> Robot:
    """A new :class:`~robokit.Robot` whose mesh collision geometries are replaced by their convex hulls.

    Args:
        robot: the robot (unchanged).
        obstacles: also replace the meshes among the obstacles (default: only the robot's own geometries; a
            non-convex obstacle such as a shelf would become a solid block).

    The new robot shares ``robot.model`` (kinematics are not copied; give it no new joints or frames) and has
    its own collision model (same geometry names, order, placements and collision pairs: pair k is the same
    pair in both), its own visual model (a copy: obstacles added later to one robot do not appear in the
    other), the same obstacles (:func:`~robokit.collision.obstacles.obstacle_names`, ``with_obstacles`` kept),
    ``q0`` and reference postures. Primitives
    (boxes, spheres, ...) are kept, and so are flat meshes (all vertices on a plane: their hull has no volume).

    A hull is built from the mesh's vertices as Coal holds them, with the file's ``meshScale`` already applied
    (Talos' right limbs: scale (1, −1, 1), a mirror); its geometry object therefore gets ``meshScale`` = (1, 1,
    1) and an empty ``meshPath``, so the viewer draws the hull where the collision checker sees it instead of
    scaling (mirroring) it a second time or loading the mesh file.
    """
    cmodel = robot.collision_model.copy()  # new GeometryObjects, shapes shared until replaced below
    skip = set() if obstacles else set(obstacle_names(robot))
    for go in cmodel.geometryObjects:
        if isinstance(go.geometry, coal.BVHModelBase) and go.name not in skip:
            with contextlib.suppress(InvalidArgument):  # a flat mesh has no solid hull: it stays a mesh
                go.geometry = convex_hull_of(go.geometry)
                go.meshScale = np.ones(3)
                go.meshPath = ""
    hull_robot = Robot(
        robot.model,
        cmodel,
        robot.visual_model.copy(),
        name=f"{robot.name} (convex hulls)",
        q0=robot.q0,
        urdf_path=robot.urdf_path,
        srdf_path=robot.srdf_path,
    )
    _copy_obstacles(robot, hull_robot)
    hull_robot.reference_configurations = dict(robot.reference_configurations)
    return hull_robot
