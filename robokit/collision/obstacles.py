"""Obstacles: the environment bodies K_{M+1}, ..., K_N of §6.2, added to a robot's geometry models.

An obstacle is a Coal shape (see ``robokit.collision.shapes``) held by a ``pin.GeometryObject``: either fixed
to the world (``link=None``: joint 0, its placement is the world placement oM_obstacle), or fixed to a link or
any frame of the robot (a tool, a held object: its placement is given relative to that frame, fMobstacle).
It goes into ``robot.collision_model`` (with the environment collision pairs of §6.2, see
:func:`robokit.collision.pairs.environment_pairs`) and into ``robot.visual_model`` under the same name, so
the viewer draws it. :func:`obstacle_names` lists the obstacles in the order they were added;
``obstacle_names(robot, with_obstacles=True)`` those added with ``with_obstacles=True``, which are also paired
with the other obstacles on other joints (the pairing rule does not depend on the order of the additions).

Which geometries are obstacles is Chapter 7's state, so it lives here, not in :class:`~robokit.Robot`: a
registry keyed weakly by the robot (an entry goes with its robot). A robot built from another one's geometry
models (``Robot(model, robot.collision_model.copy(), ...)``) starts with no obstacles registered: its copies
of them count as robot geometries (:func:`robokit.collision.convex_hulls` carries the registry over).

Adding or removing an obstacle rebuilds ``robot.collision_data`` and ``robot.visual_data`` (fresh requests);
moving one (:func:`set_obstacle_placement`) does not need to.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import GeometryNotFound, InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "DEFAULT_COLOR",
    "add_obstacle",
    "obstacle_names",
    "obstacle_placement",
    "remove_obstacle",
    "set_obstacle_placement",
]

#: Colour (r, g, b, a in [0, 1]) given to obstacles in the viewer unless another is asked.
DEFAULT_COLOR = (0.85, 0.3, 0.25, 0.7)


# -- the registry ---------------------------------------------------------------------------------------------


@dataclass
class _Obstacles:
    """The obstacles of one robot: their names in the order they were added, and those of them added with
    ``with_obstacles=True``."""

    names: list[str] = field(default_factory=list)
    with_obstacles: set[str] = field(default_factory=set)


#: Robot → its obstacles. Weak keys: an entry goes with its robot (a Robot hashes by identity).
_REGISTRY: weakref.WeakKeyDictionary[Robot, _Obstacles] = weakref.WeakKeyDictionary()
_NONE = _Obstacles()  # what a robot without an entry has (never modified)


def _obstacles(robot: Robot) -> _Obstacles:
    return _REGISTRY.get(robot, _NONE)


def obstacle_names(robot: Robot, *, with_obstacles: bool | None = None) -> list[str]:
    """Names of the obstacles :func:`add_obstacle` added to ``robot``, in the order they were added (a new list).

    ``with_obstacles=True`` keeps those added with ``with_obstacles=True`` (also paired with the other
    obstacles), ``False`` the others, ``None`` (default) all.
    """
    entry = _obstacles(robot)
    if with_obstacles is None:
        return list(entry.names)
    wanted = _validate.flag(with_obstacles, "with_obstacles")
    return [name for name in entry.names if (name in entry.with_obstacles) == wanted]


def _copy_obstacles(source: Robot, target: Robot) -> None:
    """Register in ``target`` the obstacles of ``source`` (``target``'s models hold copies of them)."""
    entry = _obstacles(source)
    if entry.names:
        _REGISTRY[target] = _Obstacles(list(entry.names), set(entry.with_obstacles))
    else:
        _REGISTRY.pop(target, None)


def _obstacle_ids(robot: Robot) -> set[int]:
    """Indices of the obstacles in ``robot.collision_model``."""
    cmodel = robot.collision_model
    return {cmodel.getGeometryId(name) for name in _obstacles(robot).names}


def _with_obstacles_ids(robot: Robot) -> set[int]:
    """Indices of the obstacles added with ``with_obstacles=True``."""
    cmodel = robot.collision_model
    return {cmodel.getGeometryId(name) for name in _obstacles(robot).with_obstacles}


def _pairs_of(
    robot: Robot, geometry: int, *, obstacles: set[int], with_obstacles: set[int]
) -> list[tuple[int, int]]:
    """Environment pairs of the obstacle ``geometry`` (the rule of
    :func:`~robokit.collision.pairs.environment_pairs`).

    ``obstacles``: indices of all obstacles; ``with_obstacles``: those paired with other obstacles.
    """
    cmodel = robot.collision_model
    joint = cmodel.geometryObjects[geometry].parentJoint
    mine = geometry in with_obstacles
    out = []
    for k, go in enumerate(cmodel.geometryObjects):
        if k == geometry or go.parentJoint == joint or (k in obstacles and not (mine or k in with_obstacles)):
            continue
        out.append((min(k, geometry), max(k, geometry)))
    return out


# -- adding, removing, moving -------------------------------------------------------------------------------


def _color(color: Any) -> np.ndarray:
    rgba = _validate.vector(color, 4, "color")
    if not np.all((rgba >= 0.0) & (rgba <= 1.0)):
        raise InvalidArgument(f"color: expected r, g, b, a in [0, 1], received {rgba.tolist()}")
    return rgba.copy()


def _attachment(robot: Robot, link: str | int | None, placement: pin.SE3) -> tuple[int, int, pin.SE3]:
    """(parent joint, parent frame, placement relative to the joint) of an obstacle on ``link``."""
    fid = 0 if link is None else robot.frame_id(link)  # frame 0: the universe, at the world origin
    frame = robot.model.frames[fid]
    return frame.parentJoint, fid, frame.placement * placement


def add_obstacle(
    robot: Robot,
    name: str,
    shape: coal.CollisionGeometry,
    placement: Any,
    *,
    link: str | int | None = None,
    color: Any = DEFAULT_COLOR,
    with_obstacles: bool = False,
) -> int:
    """Add the obstacle ``shape`` to the robot's collision and visual models; returns its geometry index.

    Args:
        robot: the robot; its ``collision_model``, ``visual_model``, ``collision_data``, ``visual_data`` and
            :func:`obstacle_names` change.
        name: a name no collision or visual geometry has yet.
        shape: a Coal geometry (``coal.Box``, ``coal.Sphere``, a ``coal.Convex``, a ``coal.BVHModelOBBRSS``...).
        placement: ``pin.SE3`` or 4×4 homogeneous matrix: the obstacle's placement in the world (``link=None``)
            or relative to the frame ``link``.
        link: ``None`` for the world, else a frame name or index of the robot (its parent joint carries it).
        color: viewer colour (r, g, b, a) in [0, 1].
        with_obstacles: also pair it with every other obstacle on another joint, those added before and those
            added after (default: pair it only with the robot's geometries and with the obstacles that asked
            for it); a ``bool``.

    The new collision pairs join the obstacle to every robot geometry on another joint (§6.2, environment
    collision): a world obstacle is not tested against the robot's world-fixed base, nor an obstacle on the
    hand against the hand itself. Two obstacles on different joints are paired when either of them was added
    with ``with_obstacles=True``; two world obstacles never are. The pairs are those of
    :func:`robokit.collision.pairs.environment_pairs`, whatever the order of the additions.

    Raises:
        InvalidArgument: empty or duplicate ``name``, ``shape`` not a Coal geometry, a bad ``color``,
            ``with_obstacles`` not a bool.
        FrameNotFound: unknown ``link``. NotARotation, DimensionError: a bad ``placement``.
        Nothing is changed when an error is raised.
    """
    if not isinstance(name, str) or not name:
        raise InvalidArgument(f"name: expected a non-empty string, received {name!r}")
    cmodel, vmodel = robot.collision_model, robot.visual_model
    if cmodel.existGeometryName(name) or vmodel.existGeometryName(name):
        raise InvalidArgument(
            f"name: the robot already has a geometry named {name!r}; obstacles: {obstacle_names(robot)}"
        )
    if not isinstance(shape, coal.CollisionGeometry):
        raise InvalidArgument(
            f"shape: expected a Coal geometry (coal.Box, coal.Sphere, a mesh, ... see robokit.collision.shapes), "
            f"received {type(shape).__name__}"
        )
    M = _validate.se3(placement, "placement")
    rgba = _color(color)
    with_obstacles = _validate.flag(with_obstacles, "with_obstacles")
    joint, frame, M_joint = _attachment(robot, link, M)

    def make() -> pin.GeometryObject:
        go = pin.GeometryObject(name, joint, frame, pin.SE3(M_joint), shape)
        go.meshColor = rgba
        return go

    gid = -1
    try:
        gid = cmodel.addGeometryObject(make())
        obstacles = _obstacle_ids(robot) | {gid}
        others = _with_obstacles_ids(robot) | ({gid} if with_obstacles else set())
        for i, j in _pairs_of(robot, gid, obstacles=obstacles, with_obstacles=others):
            cmodel.addCollisionPair(pin.CollisionPair(i, j))
        vmodel.addGeometryObject(make())
        entry = _REGISTRY.setdefault(robot, _Obstacles())
        entry.names.append(name)
        if with_obstacles:
            entry.with_obstacles.add(name)
    except BaseException:  # leave nothing half-added
        entry = _obstacles(robot)
        if name in entry.names:
            entry.names.remove(name)
        entry.with_obstacles.discard(name)
        if gid >= 0 and cmodel.existGeometryName(name):
            cmodel.removeGeometryObject(name)
        if vmodel.existGeometryName(name):
            vmodel.removeGeometryObject(name)
        raise
    robot.rebuild_geometry_data()
    return int(gid)


def _check_obstacle(robot: Robot, name: Any) -> str:
    names = _obstacles(robot).names
    if not isinstance(name, str) or name not in names:
        raise GeometryNotFound(str(name), names)
    return name


def remove_obstacle(robot: Robot, name: str) -> None:
    """Remove the obstacle ``name`` and its collision pairs (the other pairs keep their geometries).

    Raises:
        GeometryNotFound: ``name`` is not an obstacle of the robot (robot geometries cannot be removed here).
    """
    _check_obstacle(robot, name)
    robot.collision_model.removeGeometryObject(name)  # also drops its pairs and renumbers the others
    if robot.visual_model.existGeometryName(name):
        robot.visual_model.removeGeometryObject(name)
    entry = _obstacles(robot)
    entry.names.remove(name)
    entry.with_obstacles.discard(name)
    robot.rebuild_geometry_data()


def set_obstacle_placement(robot: Robot, name: str, placement: Any) -> None:
    """Move the obstacle ``name`` to ``placement`` (world placement, or relative to its frame if on a link).

    Only the placement in the models changes: the data and the collision pairs stay as they are.
    """
    _check_obstacle(robot, name)
    M = _validate.se3(placement, "placement")
    cmodel, vmodel = robot.collision_model, robot.visual_model
    go = cmodel.geometryObjects[cmodel.getGeometryId(name)]
    M_joint = robot.model.frames[go.parentFrame].placement * M  # frame 0 (universe) is the identity
    go.placement = M_joint
    if vmodel.existGeometryName(name):
        vmodel.geometryObjects[vmodel.getGeometryId(name)].placement = pin.SE3(M_joint)


def obstacle_placement(robot: Robot, name: str) -> pin.SE3:
    """Placement of the obstacle ``name``: in the world, or relative to its frame if on a link."""
    _check_obstacle(robot, name)
    cmodel = robot.collision_model
    go = cmodel.geometryObjects[cmodel.getGeometryId(name)]
    return robot.model.frames[go.parentFrame].placement.actInv(go.placement)
