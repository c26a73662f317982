"""Small scenes built in code for the PRM, dispatcher and textbook tests: a disc translating in the unit square
(two prismatic joints x, y), walls added with ``collision.add_obstacle``; and a fine raw re-check of a path."""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

import robokit
from robokit import collision

#: Radius of the disc robot [m].
RADIUS = 0.05


def disc_robot(radius: float = RADIUS, *, size: float = 1.0, height: float = 0.02) -> robokit.Robot:
    """A cylinder of ``radius`` translating in [0, size]² (joints "x", "y"; geometry "disc" on link "disc")."""
    model = pin.Model()
    jx = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x")
    jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "y")
    model.appendBodyToJoint(jy, pin.Inertia.FromCylinder(1.0, radius, height), pin.SE3.Identity())
    frame = model.addFrame(pin.Frame("disc", jy, 0, pin.SE3.Identity(), pin.FrameType.BODY))
    model.lowerPositionLimit = np.zeros(2)
    model.upperPositionLimit = np.full(2, size)
    cmodel = pin.GeometryModel()
    cmodel.addGeometryObject(
        pin.GeometryObject("disc", jy, frame, pin.SE3.Identity(), coal.Cylinder(radius, height))
    )
    return robokit.Robot(model, cmodel, cmodel.copy(), name="disc", q0=np.array([0.1, 0.5]))


def box_at(robot: robokit.Robot, name: str, lo: tuple[float, float], hi: tuple[float, float]) -> None:
    """A world box covering [lo, hi] in (x, y) (tall in z)."""
    centre = pin.SE3(np.eye(3), np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0]))
    collision.add_obstacle(robot, name, coal.Box(hi[0] - lo[0], hi[1] - lo[1], 0.2), centre)


def passage_scene(gap: float = 0.16, *, thickness: float = 0.1) -> robokit.Robot:
    """A wall at x = 0.5 across the square with an opening of width ``gap`` centred at y = 0.5 (a narrow
    passage of width gap − 2·RADIUS in C)."""
    robot = disc_robot()
    x0, x1 = 0.5 - thickness / 2, 0.5 + thickness / 2
    box_at(robot, "wall_low", (x0, -0.1), (x1, 0.5 - gap / 2))
    box_at(robot, "wall_high", (x0, 0.5 + gap / 2), (x1, 1.1))
    return robot


def closed_scene() -> robokit.Robot:
    """A wall across the whole square: no path from x < 0.45 to x > 0.55."""
    robot = disc_robot()
    box_at(robot, "wall", (0.45, -0.1), (0.55, 1.1))
    return robot


def rooms_scene() -> robokit.Robot:
    """Three rooms joined by two openings on opposite sides (a path must zig-zag)."""
    robot = disc_robot()
    box_at(robot, "wall_a", (0.32, -0.1), (0.36, 0.78))
    box_at(robot, "wall_b", (0.64, 0.22), (0.68, 1.1))
    return robot


START = np.array([0.1, 0.2])
GOAL = np.array([0.9, 0.2])


def colliding_segments(robot: robokit.Robot, path: np.ndarray, step: float = 1e-3) -> list[int]:
    """Indices i of the segments path[i] → path[i+1] that a raw re-check finds in collision:
    ``pin.computeCollisions`` at ``pin.interpolate`` samples ≤ ``step`` apart (tangent norm)."""
    model, data = robot.model, robot.data
    cmodel, cdata = robot.collision_model, robot.collision_model.createData()
    bad = []
    for i in range(len(path) - 1):
        q1, q2 = path[i], path[i + 1]
        n = max(1, math.ceil(np.linalg.norm(pin.difference(model, q1, q2)) / step))
        for k in range(n + 1):
            if pin.computeCollisions(model, data, cmodel, cdata, pin.interpolate(model, q1, q2, k / n), True):
                bad.append(i)
                break
    return bad
