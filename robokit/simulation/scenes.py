"""Scenes for the simulator of §7 (detect → resolve → integrate): each one function returning ``(robot, q0, v0)``.

- :func:`cube_drop`        a cube dropped on the floor (the benchmark's box: 0.1 m, 1 kg, μ = 0.5).
- :func:`box_on_incline`   a box resting on a plane tilted by θ: it sticks for tan θ ≤ μ, else slides with
  acceleration g (sin θ − μ cos θ) down the slope.
- :func:`boxes`            n free boxes in one :class:`~robokit.Robot` (one free-flyer per box under the
  universe), in a grid of k × k × k (n = k³: 1, 8, 27) or a column, a little above the floor, so that they drop,
  stack and collide with each other (box–floor and box–box collision pairs).
- :func:`solo12_standing`  Solo-12 in its standing posture with its feet (spheres) on the floor.
- :func:`pendulum_wall`    the double pendulum released from the side, its tip (a sphere) swinging into a wall
  (an impact).

Each robot carries its obstacles (:func:`robokit.collision.add_obstacle`) and its Coulomb μ
(:func:`robokit.contact.set_friction`), so ``Simulator(robot, dt=...)`` runs it as it is.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.obstacles import add_obstacle
from robokit.collision.pairs import self_collision_pairs, set_collision_pairs
from robokit.collision.shapes import convex_hull_of, halfspace
from robokit.contact.friction import set_friction
from robokit.errors import InvalidArgument
from robokit.robot import Robot, load

__all__ = ["BOX_COLOR", "box_on_incline", "boxes", "cube_drop", "pendulum_wall", "solo12_standing"]

#: Viewer colour of the boxes (r, g, b, a).
BOX_COLOR = np.array([0.2, 0.55, 0.9, 1.0])
#: Gap between neighbouring boxes of :func:`boxes` and below the first layer [m].
BOX_GAP = 0.02
#: Radius of the feet of :func:`solo12_standing` [m] (spheres at the FOOT frames).
SOLO12_FOOT_RADIUS = 0.016

State = tuple[Robot, np.ndarray, np.ndarray]


def _box_robot(
    centers: np.ndarray, rotations: list[np.ndarray], size: float, mass: float, name: str
) -> Robot:
    """One free-flyer box per centre (world placement (R, c) at q0), box inertia, coal.Box geometry."""
    model = pin.Model()
    model.name = name
    cmodel, vmodel = pin.GeometryModel(), pin.GeometryModel()
    inertia = pin.Inertia.FromBox(mass, size, size, size)
    q0 = []
    for i, (c, R) in enumerate(zip(centers, rotations, strict=True)):
        jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), f"box_{i}")
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        jframe = model.addJointFrame(jid, 0)
        fid = model.addBodyFrame(f"box_{i}_link", jid, pin.SE3.Identity(), jframe)
        for gm in (cmodel, vmodel):
            go = pin.GeometryObject(f"box_{i}", jid, fid, pin.SE3.Identity(), coal.Box(size, size, size))
            go.meshColor = BOX_COLOR.copy()
            gm.addGeometryObject(go)
        quat = pin.Quaternion(R).coeffs()
        q0.append(np.concatenate([c, quat]))
    robot = Robot(model, cmodel, vmodel, name=name, q0=np.concatenate(q0))
    set_collision_pairs(robot, self_collision_pairs(robot, srdf=False, exclude_adjacent=False))
    return robot


def _box_args(size: float, mass: float, mu: float) -> tuple[float, float, float]:
    return (
        _validate.scalar(size, "size [m]", positive=True),
        _validate.scalar(mass, "mass [kg]", positive=True),
        _validate.scalar(mu, "mu", nonnegative=True),
    )


def _floor(robot: Robot, mu: float, normal: np.ndarray | None = None) -> None:
    n = np.array([0.0, 0.0, 1.0]) if normal is None else normal
    add_obstacle(robot, "floor", halfspace(n, 0.0), pin.SE3.Identity(), color=(0.6, 0.6, 0.6, 1.0))
    set_friction(robot, mu)


def cube_drop(height: float = 0.5, *, size: float = 0.1, mass: float = 1.0, mu: float = 0.5) -> State:
    """A cube of side ``size`` [m] and ``mass`` [kg], its centre at ``height`` [m] above the floor z = 0, at rest.

    Returns (robot, q0, v0): the robot ``"cube_drop"`` (one free-flyer, geometry ``"box_0"`` on frame
    ``"box_0_link"``, the obstacle ``"floor"``, μ = ``mu`` between them).

    Raises:
        InvalidArgument: a non-positive size, mass or height, μ < 0.
    """
    a, m, mu_ = _box_args(size, mass, mu)
    h = _validate.scalar(height, "height [m]", positive=True)
    robot = _box_robot(np.array([[0.0, 0.0, h]]), [np.eye(3)], a, m, "cube_drop")
    _floor(robot, mu_)
    return robot, robot.q0.copy(), np.zeros(robot.nv)


def incline_direction(angle: float) -> np.ndarray:
    """The unit vector down the slope of :func:`box_on_incline` (world): R_y(θ) e_x = (cos θ, 0, −sin θ)."""
    return np.array([math.cos(angle), 0.0, -math.sin(angle)])


def incline_normal(angle: float) -> np.ndarray:
    """The unit normal of the incline of :func:`box_on_incline`: R_y(θ) e_z = (sin θ, 0, cos θ)."""
    return np.array([math.sin(angle), 0.0, math.cos(angle)])


def box_on_incline(
    angle: float = 0.3, *, mu: float = 0.5, size: float = 0.1, mass: float = 1.0, clearance: float = 1e-4
) -> State:
    """A box resting on a plane through the origin tilted by ``angle`` θ [rad] about the world y axis.

    The floor is the half-space below the plane of normal n = (sin θ, 0, cos θ); the box sits on it, its faces
    aligned with the plane, its centre at (size/2 + ``clearance``) n, at rest. Down the slope is
    :func:`incline_direction` (cos θ, 0, −sin θ): with Coulomb's μ the box sticks for tan θ ≤ μ and otherwise
    slides with acceleration g (sin θ − μ cos θ) along it.

    Raises:
        InvalidArgument: θ outside [0, π/2), a non-positive size or mass, μ < 0, a negative clearance.
    """
    a, m, mu_ = _box_args(size, mass, mu)
    theta = _validate.scalar(angle, "angle [rad]")
    if not 0.0 <= theta < 0.5 * math.pi:
        raise InvalidArgument(f"angle: expected θ in [0, π/2) rad, received {theta}")
    gap = _validate.scalar(clearance, "clearance [m]", nonnegative=True)
    n = incline_normal(theta)
    R = pin.AngleAxis(theta, np.array([0.0, 1.0, 0.0])).matrix()
    robot = _box_robot(np.array([(0.5 * a + gap) * n]), [R], a, m, "box_on_incline")
    _floor(robot, mu_, n)
    return robot, robot.q0.copy(), np.zeros(robot.nv)


def box_positions(n: int, size: float, gap: float = BOX_GAP) -> np.ndarray:
    """Centres (n, 3) of :func:`boxes`: a k × k × k grid when n = k³, else a column of n boxes; the lowest layer
    ``gap`` above the floor, neighbours ``gap`` apart, centred on the z axis."""
    k = round(n ** (1.0 / 3.0))
    pitch = size + gap
    if k**3 == n:
        offsets = (np.arange(k) - 0.5 * (k - 1)) * pitch
        return np.array(
            [[x, y, 0.5 * size + gap + layer * pitch] for layer in range(k) for y in offsets for x in offsets]
        )
    return np.array([[0.0, 0.0, 0.5 * size + gap + i * pitch] for i in range(n)])


def boxes(n: int, *, size: float = 0.1, mass: float = 1.0, mu: float = 0.5, gap: float = BOX_GAP) -> State:
    """``n`` free boxes (side ``size`` [m], ``mass`` [kg] each) above the floor, at rest, ready to drop.

    One :class:`~robokit.Robot` ``"boxes_<n>"`` with n free-flyer joints ``box_i`` under the universe (frames
    ``box_i_link``, geometries ``box_i``): every box–box pair and every box–floor pair collide, μ = ``mu``
    everywhere. n = k³ (1, 8, 27) makes a k × k × k grid, other n a column (:func:`box_positions`), ``gap``
    [m] between neighbours and below the lowest layer.

    Raises:
        InvalidArgument: n < 1, a non-positive size, mass or gap, μ < 0.
    """
    count = _validate.integer(n, "n", minimum=1)
    a, m, mu_ = _box_args(size, mass, mu)
    g = _validate.scalar(gap, "gap [m]", positive=True)
    centers = box_positions(count, a, g)
    robot = _box_robot(centers, [np.eye(3)] * count, a, m, f"boxes_{count}")
    _floor(robot, mu_)
    return robot, robot.q0.copy(), np.zeros(robot.nv)


def solo12_standing(*, mu: float = 0.8, foot_radius: float = SOLO12_FOOT_RADIUS) -> State:
    """Solo-12 in its SRDF standing posture, its four feet (spheres of ``foot_radius`` [m] at the ``*_FOOT``
    frames: the collision meshes have no usable feet) touching the floor, at rest.

    The collision model holds the four feet and the convex hull of the base (and the floor): the foot–floor
    pairs are the contacts of standing, the base lands on the floor if the legs fold; the visual model is
    Solo-12's.

    Raises:
        InvalidArgument: μ < 0, a non-positive radius.
    """
    mu_ = _validate.scalar(mu, "mu", nonnegative=True)
    radius = _validate.scalar(foot_radius, "foot_radius [m]", positive=True)
    solo = load("solo12")
    model = solo.model
    cmodel = pin.GeometryModel()
    feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
    for foot in feet:
        fid = model.getFrameId(foot)
        frame = model.frames[fid]
        go = pin.GeometryObject(
            f"{foot}_sphere", frame.parentJoint, fid, frame.placement, coal.Sphere(radius)
        )
        go.meshColor = np.array([0.9, 0.5, 0.1, 1.0])
        cmodel.addGeometryObject(go)
    # the base, as the convex hull of its collision mesh: without a controller the legs fold and the base lands
    base = next(g for g in solo.collision_model.geometryObjects if g.name.startswith("base_link"))
    hull = pin.GeometryObject(
        "base_hull", base.parentJoint, base.parentFrame, base.placement, convex_hull_of(base.geometry)
    )
    hull.meshColor = np.array([0.6, 0.6, 0.6, 1.0])
    cmodel.addGeometryObject(hull)
    q0 = solo.q0.copy()
    data = model.createData()
    pin.framesForwardKinematics(model, data, q0)
    lowest = min(float(data.oMf[model.getFrameId(f)].translation[2]) for f in feet)
    q0[2] += radius - lowest
    robot = Robot(model, cmodel, solo.visual_model, name="solo12_standing", q0=q0)
    _floor(robot, mu_)
    return robot, robot.q0.copy(), np.zeros(robot.nv)


def pendulum_wall(*, angle: float = 1.2, wall: float = 0.8, radius: float = 0.05, mu: float = 0.0) -> State:
    """The double pendulum (two 1 m rods about y, hanging along −z) raised by ``angle`` [rad] to the −x side and
    released at rest, swinging into the wall x = ``wall`` [m] (the half-space x ≥ wall); a sphere of ``radius``
    [m] on its ``tip`` frame is the only geometry paired with the wall (an impact at the tip).

    Raises:
        InvalidArgument: a non-positive radius, μ < 0, a wall beyond the tip's reach (|wall| ≥ 2 − radius).
    """
    theta = _validate.scalar(angle, "angle [rad]")
    x_wall = _validate.scalar(wall, "wall [m]")
    r = _validate.scalar(radius, "radius [m]", positive=True)
    mu_ = _validate.scalar(mu, "mu", nonnegative=True)
    if not abs(x_wall) < 2.0 - r:
        raise InvalidArgument(f"wall: expected |wall| < {2.0 - r} m (the tip's reach), received {x_wall}")
    robot = load("planar_double_pendulum")
    model = robot.model
    tip = model.getFrameId("tip")
    frame = model.frames[tip]
    for gm in (robot.collision_model, robot.visual_model):
        go = pin.GeometryObject("tip_ball", frame.parentJoint, tip, frame.placement, coal.Sphere(r))
        go.meshColor = np.array([0.9, 0.2, 0.2, 1.0])
        gm.addGeometryObject(go)
    robot.collision_model.removeAllCollisionPairs()
    robot.rebuild_geometry_data()
    add_obstacle(robot, "wall", halfspace([-1.0, 0.0, 0.0], -x_wall), pin.SE3.Identity())
    set_collision_pairs(robot, [("tip_ball", "wall")])
    set_friction(robot, mu_)
    q0 = np.array([math.cos(theta), math.sin(theta), 1.0, 0.0])
    return robot, q0, np.zeros(robot.nv)
