"""Collision pairs of a robot: which pairs of geometries the collision checker tests (§6.2).

The configuration space obstacle of §6.2 is a union over pairs of bodies,

    C_obs = {q | ∃ i ≠ j ≤ M, φ_i(K_i°) ∩ φ_j(K_j°) ≠ ∅}  ∪  {q | ∃ i ≤ M < j, φ_i(K_i°) ∩ K_j° ≠ ∅},
              (auto-collision)                                    (environment collision)

where K_1..K_M are the robot's geometries moved by the kinematic chain (φ_i) and K_{M+1}..K_N the obstacles.
Pinocchio stores the pairs (i, j) to test in ``collision_model.collisionPairs``; this module builds them:

- :func:`self_collision_pairs`  the auto-collision pairs: every pair of robot geometries, minus the pairs on the
  same joint (rigidly attached: their distance never changes), minus the pairs on adjacent joints (parent and
  child, which touch at the joint by construction), minus the pairs an SRDF disables;
- :func:`environment_pairs`  the environment pairs: each obstacle with every robot geometry on another joint
  (and with the obstacles on other joints when one of the two asked for it);
- :func:`filter_pairs`  keep or drop pairs by link or geometry names; :func:`set_collision_pairs` installs pairs.

A pair is a tuple ``(i, j)`` of geometry indices in ``collision_model.geometryObjects`` with i < j.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import pinocchio as pin

from robokit import _validate
from robokit.collision.obstacles import _obstacle_ids, _pairs_of, _with_obstacles_ids
from robokit.errors import GeometryNotFound, InvalidArgument, ModelFileNotFound, ModelLoadError

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "Pair",
    "environment_pairs",
    "filter_pairs",
    "link_name",
    "pair_names",
    "self_collision_pairs",
    "set_collision_pairs",
]

#: A collision pair: indices (i, j), i < j, of two geometries of ``collision_model.geometryObjects``.
Pair = tuple[int, int]


def link_name(robot: Robot, geometry: int) -> str:
    """Name of the link (body frame) carrying geometry ``geometry``: ``"universe"`` for world obstacles.

    It is the frame ``parentFrame`` of the geometry object, or the name of its joint when that frame is not
    set (geometries built in code without a frame).
    """
    go = robot.collision_model.geometryObjects[geometry]
    model = robot.model
    if 0 <= go.parentFrame < model.nframes and (go.parentFrame > 0 or go.parentJoint == 0):
        return model.frames[go.parentFrame].name
    return model.names[go.parentJoint]


def _robot_ids(robot: Robot) -> list[int]:
    obstacles = _obstacle_ids(robot)
    return [i for i in range(robot.collision_model.ngeoms) if i not in obstacles]


def _adjacent(model: pin.Model, a: int, b: int) -> bool:
    return model.parents[a] == b or model.parents[b] == a


def self_collision_pairs(
    robot: Robot,
    *,
    srdf: str | os.PathLike[str] | bool | None = None,
    exclude_adjacent: bool | None = None,
) -> list[Pair]:
    """Auto-collision pairs of §6.2 among the robot's own geometries (obstacles are left out).

    Starts from every pair of robot geometries on different joints (same joint: fixed relative placement)
    and removes:

    - with ``exclude_adjacent``, the pairs whose joints are parent and child (they touch at the joint);
    - with an SRDF, its ``<disable_collisions>`` pairs (``pin.removeCollisionPairs``).

    Args:
        robot: the robot (not modified; install the result with :func:`set_collision_pairs`).
        srdf: ``None`` uses the robot's own SRDF (``robot.srdf_path``, the file :func:`robokit.load` used);
            ``False`` uses none; a path uses that file.
        exclude_adjacent: ``None`` (default) means ``True`` without an SRDF and ``False`` with one: an SRDF
            already lists the adjacent links that cannot collide and keeps on purpose those that can (Solo-12's
            upper leg and foot meet when the knee folds). With the defaults the result equals the pairs
            :func:`robokit.load` installs: 44 for the Panda, 17 for the UR5, 887 for Talos, 120 for Solo-12.

    Returns:
        Sorted pairs (i, j), i < j.

    Raises:
        ModelFileNotFound: ``srdf`` names no file. ModelLoadError: the SRDF cannot be parsed.
    """
    if srdf is None:
        srdf_path = robot.srdf_path
    elif srdf is False:
        srdf_path = None
    elif srdf is True:
        if robot.srdf_path is None:
            raise InvalidArgument(f"srdf=True: robot {robot.name!r} was not loaded with an SRDF")
        srdf_path = robot.srdf_path
    elif isinstance(srdf, (str, os.PathLike)):
        srdf_path = os.fspath(srdf)
    else:
        raise InvalidArgument(f"srdf: expected a path, None or False, received {type(srdf).__name__}")
    if srdf_path is not None and not os.path.isfile(srdf_path):
        raise ModelFileNotFound(f"SRDF file not found: {srdf_path!r}")
    if exclude_adjacent is None:
        exclude_adjacent = srdf_path is None
    model, cmodel = robot.model, robot.collision_model
    ids = _robot_ids(robot)
    joints = [go.parentJoint for go in cmodel.geometryObjects]
    pairs = [
        (i, j)
        for a, i in enumerate(ids)
        for j in ids[a + 1 :]
        if joints[i] != joints[j] and not (exclude_adjacent and _adjacent(model, joints[i], joints[j]))
    ]
    if srdf_path is None or not pairs:
        return pairs
    scratch = cmodel.copy()  # shares the shapes; only the pair list of the copy is edited
    scratch.removeAllCollisionPairs()
    for i, j in pairs:
        scratch.addCollisionPair(pin.CollisionPair(i, j))
    try:
        pin.removeCollisionPairs(model, scratch, srdf_path, False)
    except (RuntimeError, ValueError) as exc:
        raise ModelLoadError(f"cannot read the SRDF {srdf_path!r}: {exc}") from exc
    return sorted((p.first, p.second) for p in scratch.collisionPairs)


def environment_pairs(robot: Robot) -> list[Pair]:
    """Environment pairs of §6.2: the pairs :func:`~robokit.collision.obstacles.add_obstacle` installed.

    (Exactly those, as long as the pairs were not edited since, e.g. by :func:`set_collision_pairs`.) The rule, which does not depend on the order in which the obstacles were added:

    - each obstacle is paired with every robot geometry not on the obstacle's joint: a world obstacle
      (joint 0) is not paired with the geometries fixed to the world (a robot's base link), an obstacle fixed
      to a link is not paired with that link's own geometries;
    - two obstacles are paired when they are on different joints and at least one of them was added with
      ``with_obstacles=True`` (``obstacle_names(robot, with_obstacles=True)``): an object held by the hand and
      a table. Two world obstacles (both on joint 0) never are.

    Returns:
        Sorted pairs (i, j), i < j.
    """
    obstacles = _obstacle_ids(robot)
    with_obstacles = _with_obstacles_ids(robot)
    pairs: set[Pair] = set()
    for g in obstacles:
        pairs.update(_pairs_of(robot, g, obstacles=obstacles, with_obstacles=with_obstacles))
    return sorted(pairs)


def _names(robot: Robot) -> tuple[dict[str, set[int]], list[str]]:
    """Map every geometry name and link name to the geometry indices it designates."""
    table: dict[str, set[int]] = {}
    for k, go in enumerate(robot.collision_model.geometryObjects):
        table.setdefault(go.name, set()).add(k)
        table.setdefault(link_name(robot, k), set()).add(k)
    return table, sorted(table)


def _resolve(table: dict[str, set[int]], valid: list[str], name: Any, what: str) -> set[int]:
    if not isinstance(name, str):
        raise InvalidArgument(f"{what}: expected link or geometry names, received {type(name).__name__}")
    try:
        return table[name]
    except KeyError:
        raise GeometryNotFound(name, valid) from None


def _selector(
    robot: Robot, names: Iterable[Any] | str, what: str
) -> tuple[set[int], list[tuple[set[int], set[int]]]]:
    """Split ``names`` into single names (match either side of a pair) and name pairs (match that pair)."""
    table, valid = _names(robot)
    if isinstance(names, str):
        names = (names,)
    singles: set[int] = set()
    couples: list[tuple[set[int], set[int]]] = []
    for entry in names:
        if isinstance(entry, (tuple, list)):
            if len(entry) != 2:
                raise InvalidArgument(f"{what}: a pair of names must have 2 entries, received {entry!r}")
            couples.append((_resolve(table, valid, entry[0], what), _resolve(table, valid, entry[1], what)))
        else:
            singles |= _resolve(table, valid, entry, what)
    return singles, couples


def _matches(pair: Pair, singles: set[int], couples: list[tuple[set[int], set[int]]]) -> bool:
    i, j = pair
    if i in singles or j in singles:
        return True
    return any((i in a and j in b) or (i in b and j in a) for a, b in couples)


def _check_pair(robot: Robot, entry: Any) -> Pair:
    """One pair (indices, names or a ``pin.CollisionPair``) as (i, j) geometry indices with i < j."""
    cmodel = robot.collision_model
    n = cmodel.ngeoms
    if isinstance(entry, pin.CollisionPair):
        entry = (entry.first, entry.second)
    if not isinstance(entry, (tuple, list)) or len(entry) != 2:
        raise InvalidArgument(f"pairs: each pair must be (i, j) or (name_i, name_j), received {entry!r}")
    ij = []
    for x in entry:
        if isinstance(x, str):
            if not cmodel.existGeometryName(x):
                raise GeometryNotFound(x, [go.name for go in cmodel.geometryObjects])
            ij.append(cmodel.getGeometryId(x))
        else:  # an index: an int or numpy integer (not a bool, not 1.0) of an existing geometry
            ij.append(_validate.integer(x, "pairs: a geometry index (or name)", minimum=0, maximum=n - 1))
    i, j = ij
    if i == j:
        raise InvalidArgument(
            f"pairs: a geometry cannot be paired with itself ({cmodel.geometryObjects[i].name!r})"
        )
    return (i, j) if i < j else (j, i)


def _check_pairs(robot: Robot, pairs: Iterable[Any]) -> list[Pair]:
    """``pairs`` as sorted, unique (i, j) index pairs with i < j."""
    if isinstance(pairs, (str, bytes)) or not isinstance(pairs, Iterable):
        raise InvalidArgument(f"pairs: expected an iterable of pairs, received {type(pairs).__name__}")
    return sorted({_check_pair(robot, entry) for entry in pairs})


def filter_pairs(
    robot: Robot,
    pairs: Iterable[Any] | None = None,
    *,
    include: Iterable[Any] | str | None = None,
    exclude: Iterable[Any] | str | None = None,
) -> list[Pair]:
    """The pairs (default: the robot's current ones) kept by ``include`` and not removed by ``exclude``.

    Each entry of ``include``/``exclude`` is a link name or a geometry name, which selects every pair with
    that link or geometry on either side, or a 2-tuple of such names, which selects the pairs between them:
    ``exclude=[("panda_link0", "table")]``. ``include=None`` keeps everything.

    Raises:
        GeometryNotFound: an unknown name (the message lists the closest link and geometry names).
    """
    current = _check_pairs(robot, robot.collision_model.collisionPairs if pairs is None else pairs)
    if include is not None:
        singles, couples = _selector(robot, include, "include")
        current = [p for p in current if _matches(p, singles, couples)]
    if exclude is not None:
        singles, couples = _selector(robot, exclude, "exclude")
        current = [p for p in current if not _matches(p, singles, couples)]
    return current


def set_collision_pairs(robot: Robot, pairs: Iterable[Any]) -> None:
    """Replace ``robot.collision_model.collisionPairs`` by ``pairs`` and rebuild ``robot.collision_data``.

    ``pairs``: (i, j) geometry indices, (name_i, name_j) geometry names or ``pin.CollisionPair``s; order and
    duplicates do not matter. Everything is checked before the model changes.

    Raises:
        InvalidArgument: an index out of range, a geometry paired with itself, a malformed entry.
        GeometryNotFound: an unknown geometry name.
    """
    checked = _check_pairs(robot, pairs)
    cmodel = robot.collision_model
    cmodel.removeAllCollisionPairs()
    for i, j in checked:
        cmodel.addCollisionPair(pin.CollisionPair(i, j))
    robot.rebuild_geometry_data()


def pair_names(robot: Robot, pairs: Sequence[Pair] | None = None) -> list[tuple[str, str]]:
    """Geometry names of ``pairs`` (default: the robot's current collision pairs), in the given order."""
    geometry = robot.collision_model.geometryObjects
    if pairs is None:
        pairs = [(p.first, p.second) for p in robot.collision_model.collisionPairs]
    return [(geometry[i].name, geometry[j].name) for i, j in (_check_pair(robot, p) for p in pairs)]
