"""Small planning scenes built in code for the RRT, shortcut and timing tests (H4's helper module)."""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import pinocchio as pin

import robokit
from robokit import collision

#: The box obstacle of :func:`box_world`: centre (0, 0), half sizes (HX, HY); the disc robot's radius R.
HX, HY, R = 0.3, 0.5, 0.05
#: Start and goal of :func:`box_world` (either side of the box).
START, GOAL = np.array([-1.0, 0.0]), np.array([1.0, 0.0])


def planar_disc(radius: float = R, extent: float = 1.5) -> robokit.Robot:
    """A disc (a sphere of ``radius`` in the plane z = 0) on two prismatic joints x, y ∈ [−extent, extent]."""
    model = pin.Model()
    jx = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x")
    jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "y")
    model.appendBodyToJoint(jy, pin.Inertia.FromSphere(1.0, radius), pin.SE3.Identity())
    model.lowerPositionLimit[:] = -extent
    model.upperPositionLimit[:] = extent
    model.velocityLimit[:] = [1.0, 0.5]
    gmodel = pin.GeometryModel()
    gmodel.addGeometryObject(pin.GeometryObject("disc", jy, pin.SE3.Identity(), collision.sphere(radius)))
    return robokit.Robot(model, gmodel, gmodel.copy(), name="planar_disc")


def box_world() -> robokit.Robot:
    """The disc robot and one box of half sizes (HX, HY) at the origin (tall in z)."""
    robot = planar_disc()
    collision.add_obstacle(robot, "box", collision.box(2 * HX, 2 * HY, 1.0), pin.SE3.Identity())
    return robot


def box_world_optimum() -> float:
    """Length of the shortest path from START to GOAL around the box inflated by the disc (C_obs = box ⊕ disc):
    tangent to the rounded corner (−HX, HY), the arc, the top edge, and the same on the other side."""
    c = np.array([-HX, HY]) - START
    dist = float(np.hypot(*c))
    phi, beta = math.atan2(c[1], c[0]), math.asin(R / dist)
    return 2.0 * (math.sqrt(dist * dist - R * R) + R * (phi + beta)) + 2.0 * HX


def wall_world(gap: float = 0.3) -> robokit.Robot:
    """The disc robot and a wall x ∈ [−0.05, 0.05] with a gap of width ``gap`` centred at y = 1."""
    robot = planar_disc()
    low = 1.0 - gap / 2 + 1.5  # from y = −1.5 to the gap
    collision.add_obstacle(
        robot,
        "wall_low",
        collision.box(0.1, low, 1.0),
        pin.SE3(np.eye(3), np.array([0.0, -1.5 + low / 2, 0.0])),
    )
    high = 1.5 - (1.0 + gap / 2)
    collision.add_obstacle(
        robot,
        "wall_high",
        collision.box(0.1, high, 1.0),
        pin.SE3(np.eye(3), np.array([0.0, 1.5 - high / 2, 0.0])),
    )
    return robot


def closed_world() -> robokit.Robot:
    """The disc robot and a wall across the whole space at x = 0: no path from x < 0 to x > 0."""
    robot = planar_disc()
    collision.add_obstacle(robot, "wall", collision.box(0.1, 4.0, 1.0), pin.SE3.Identity())
    return robot


#: pyroboplan's obstacles of the Panda example scene (name, shape, position).
PANDA_OBSTACLES = (
    ("ground_plane", (2.0, 2.0, 0.3), (0.0, 0.0, -0.151)),
    ("obstacle_sphere_1", 0.2, (0.0, 0.1, 1.1)),
    ("obstacle_sphere_2", 0.25, (0.5, 0.5, 0.5)),
    ("obstacle_box_1", (0.25, 0.55, 0.55), (-0.5, 0.5, 0.7)),
    ("obstacle_box_2", (0.33, 0.33, 0.33), (-0.5, -0.5, 0.75)),
)


@functools.cache
def panda_world() -> robokit.Robot:
    """robokit.load("panda") with pyroboplan's five obstacles (the ground box not paired with link0)."""
    robot = robokit.load("panda")
    for name, size, xyz in PANDA_OBSTACLES:
        shape = collision.sphere(size) if isinstance(size, float) else collision.box(*size)
        collision.add_obstacle(robot, name, shape, pin.SE3(np.eye(3), np.array(xyz)))
    cm = robot.collision_model
    ground = cm.getGeometryId("ground_plane")
    pairs = [
        (p.first, p.second)
        for p in cm.collisionPairs
        if not (
            ground in (p.first, p.second) and "link0" in cm.geometryObjects[p.first + p.second - ground].name
        )
    ]
    collision.set_collision_pairs(robot, pairs)
    return robot


def free_configurations(robot: robokit.Robot, n: int, seed: int, lower=None, upper=None) -> list[np.ndarray]:
    """n seeded collision-free configurations within the model's limits."""
    rng = np.random.default_rng(seed)
    lo = robot.model.lowerPositionLimit if lower is None else lower
    hi = robot.model.upperPositionLimit if upper is None else upper
    out = []
    while len(out) < n:
        q = rng.uniform(lo, hi)
        if not collision.in_collision(robot, q):
            out.append(q)
    return out


def raw_path_collides(robot: robokit.Robot, path: np.ndarray, step: float = 1e-3) -> bool:
    """Fine raw re-check: pin.computeCollisions along pin.interpolate every ≤ ``step`` (norm of the difference)."""
    model, data = robot.model, robot.model.createData()
    cmodel = robot.collision_model
    cdata = cmodel.createData()
    for a, b in itertools.pairwise(path):
        n = max(1, math.ceil(np.linalg.norm(pin.difference(model, a, b)) / step))
        for k in range(n + 1):
            if pin.computeCollisions(model, data, cmodel, cdata, pin.interpolate(model, a, b, k / n), True):
                return True
    return False
