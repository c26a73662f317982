"""Collision checking of a robot at a configuration q: is q in C_obs (§6.2), which pairs collide, how far.

q ∈ C_obs when one collision pair (i, j) of ``robot.collision_model`` (auto-collision or environment pair, see
:mod:`robokit.collision.pairs`) has φ_i(K_i°) ∩ φ_j(K_j°) ≠ ∅. Pinocchio places every geometry by forward
kinematics (oMg = oMi · iMg) and Coal runs the broad and narrow phases of §7 on each pair.

- :func:`in_collision`  the membership test q ∈ C_obs, a thin wrapper of ``pin.computeCollisions`` (hot path
  of every planner: validation of q, then the raw call);
- :func:`collisions`  the colliding pairs with names, signed distance, witness points and normal;
- :func:`distances`  every pair's signed distance (§7.2.1: min ‖x₁ − x₂‖ when apart, negative when they
  overlap; see below for what the negative values measure);
- :func:`distance_to_collision`  the closest pair: the clearance of q.

Margin: with ``margin = ε > 0`` a pair counts as colliding when its distance is below ε, i.e. q is tested
against the obstacles grown by ε (a safety distance). It is Coal's per-pair ``security_margin``; Coal refuses
negative margins on meshes, so ε ≥ 0. These functions own the margins of ``robot.collision_data``: they are
written only when the requested margin differs from the one last written.

Negative distances. For a pair of convex geometries (primitives, polytopes such as the hulls of
:func:`robokit.collision.convex.convex_hulls`) a negative distance is minus the penetration depth (EPA,
§7.2.4, or Coal's closed forms for primitive pairs such as a polytope and a half-space). For a pair involving a triangle mesh (``coal.BVHModel``) it is not: Coal treats the mesh as
a surface and its traversal of the triangles stops at the first penetrating triangle, so a negative distance
flags a collision but its magnitude is the penetration of that triangle, not the penetration depth, and it
may even decrease as the mesh sinks deeper (a Talos foot mesh sunk 1, 2, 5 cm into a half-space reports
−0.8, −0.41, −3.4 cm; its hull gives −1.05, −2.05, −5.05 cm). A body wholly inside a closed mesh touches no
triangle, so it is not reported at all. Two crossing meshes get distance 0 (not negative) and a NaN normal.
For penetration depths, and to check solids, use the convex hulls: ``convex_hulls(robot)``.

A triangle mesh against a ``coal.Plane`` (an infinitely thin sheet): Coal 3.0.3's *distance* for that pair
is wrong — positive, by up to centimetres, for a mesh that crosses the plane — while its collision test is
right. So :func:`in_collision` and :func:`collisions` are right for such pairs, and :func:`distances` /
:func:`distance_to_collision` are not (a test pins the bug). A floor is a ``coal.Halfspace`` (the solid
below it), which has none of this; a thin sheet can be a flat ``coal.Box``.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.narrow_phase import _frozen, coal_normal
from robokit.collision.pairs import link_name

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["NO_PAIR", "PairResult", "collisions", "distance_to_collision", "distances", "in_collision"]


@dataclass(frozen=True, eq=False)
class PairResult:
    """Result of one collision pair at one configuration (all positions in the world frame).

    Attributes:
        pair: index in ``collision_model.collisionPairs`` (−1 for :data:`NO_PAIR`).
        geometry_ids: (i, j) indices in ``collision_model.geometryObjects``.
        geometries: their names; links: the names of the links (frames) carrying them (``"universe"``: world).
        distance: signed distance [m] between the two geometries, negative when they overlap. For a convex
            pair −distance is the penetration depth; for a pair involving a triangle mesh a value ≤ 0 only
            flags the overlap (0 for two crossing meshes), its magnitude is not the depth (module docstring).
        points: (2, 3) witness points [m], on geometry i then on geometry j (distance = ±‖p_j − p_i‖).
        normal: (3,) unit vector from geometry i towards geometry j (Coal's convention); NaN when it has no
            direction (two mesh surfaces crossing at distance 0).
        in_collision: :func:`collisions`: Coal's verdict with the margin; :func:`distances`: distance ≤ 0.
    """

    pair: int
    geometry_ids: tuple[int, int]
    geometries: tuple[str, str]
    links: tuple[str, str]
    distance: float
    points: np.ndarray
    normal: np.ndarray
    in_collision: bool

    @property
    def penetration(self) -> float:
        """max(0, −distance) [m]: the penetration depth of a convex pair; for a pair involving a triangle
        mesh only a positive number when they overlap, not the depth (use ``convex_hulls`` for depths)."""
        return max(0.0, -self.distance)


#: What :func:`distance_to_collision` returns for a robot without collision pairs: the minimum over an empty
#: set, +inf, with no geometries (names ""), NaN points and normal, not in collision.
NO_PAIR = PairResult(
    -1,
    (-1, -1),
    ("", ""),
    ("", ""),
    math.inf,
    _frozen(np.full((2, 3), np.nan)),
    _frozen(np.full(3, np.nan)),
    False,
)


class _ByIdentity:
    """Values attached to live objects by identity, dropped when the object dies.

    (``pin.GeometryData`` defines ``==`` on contents, which breaks ``weakref.WeakKeyDictionary``.)
    """

    def __init__(self) -> None:
        self._items: dict[int, tuple[weakref.ref[Any], Any]] = {}

    def __contains__(self, obj: Any) -> bool:
        return id(obj) in self._items

    def get(self, obj: Any, default: Any = None) -> Any:
        item = self._items.get(id(obj))
        return default if item is None else item[1]

    def set(self, obj: Any, value: Any) -> None:
        key, items = id(obj), self._items
        item = items.get(key)
        if item is not None:
            items[key] = (item[0], value)
            return

        def forget(_: weakref.ref[Any]) -> None:  # the object died: its id may be reused
            items.pop(key, None)

        items[key] = (weakref.ref(obj, forget), value)

    def pop(self, obj: Any) -> None:
        self._items.pop(id(obj), None)


#: Margin currently written in the requests of a ``GeometryData`` (absent: 0, the value Pinocchio creates).
_MARGINS = _ByIdentity()
#: Per ``GeometryData``: its pairs with geometry and link names, computed once.
_TABLES = _ByIdentity()


def _use_margin(cdata: Any, margin: Any) -> None:
    """Write ``margin`` [m] into every collision request of ``cdata`` if it is not the one already there."""
    m = _validate.scalar(margin, "margin [m]", nonnegative=True)
    if _MARGINS.get(cdata, 0.0) == m:
        return
    for request in cdata.collisionRequests:
        request.security_margin = m
    if m == 0.0:
        _MARGINS.pop(cdata)
    else:
        _MARGINS.set(cdata, m)


def in_collision(robot: Robot, q: Any, *, margin: float = 0.0, stop_at_first: bool = True) -> bool:
    """Whether q ∈ C_obs (§6.2): some collision pair overlaps (or is closer than ``margin`` [m]).

    Args:
        robot: the robot with its collision pairs (and obstacles).
        q: configuration (nq,).
        margin: safety distance ε ≥ 0 [m]: pairs closer than ε count as colliding.
        stop_at_first: stop at the first colliding pair (fastest); ``False`` fills every pair's result in
            ``robot.collision_data.collisionResults``. A ``bool`` (or ``numpy.bool_``).

    Same answer as ``pin.computeCollisions(model, data, collision_model, collision_data, q, stop_at_first)``,
    which it calls after validating q (and writing the margin into the requests when it changed).
    A robot without collision pairs is never in collision.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: a bad q. InvalidArgument: a bad margin, a
        ``stop_at_first`` that is not a bool.
    """
    q = _validate.configuration(robot, q)
    if type(stop_at_first) is not bool:  # the hot path pays one type test
        stop_at_first = _validate.flag(stop_at_first, "stop_at_first")
    cdata = robot.collision_data
    if type(margin) is not float or margin != _MARGINS.get(cdata, 0.0):  # validate and write on change only
        _use_margin(cdata, margin)
    return pin.computeCollisions(robot.model, robot.data, robot.collision_model, cdata, q, stop_at_first)


def _table(robot: Robot, cdata: Any) -> list[tuple[tuple[int, int], tuple[str, str], tuple[str, str]]]:
    table = _TABLES.get(cdata)
    if table is None or len(table) != len(robot.collision_model.collisionPairs):
        geoms = robot.collision_model.geometryObjects
        names = [go.name for go in geoms]
        links = [link_name(robot, k) for k in range(len(names))]
        table = []
        for p in robot.collision_model.collisionPairs:
            i, j = p.first, p.second
            table.append(((i, j), (names[i], names[j]), (links[i], links[j])))
        _TABLES.set(cdata, table)
    return table


def _result(entry: tuple[Any, ...], k: int, dres: Any, in_collision: bool) -> PairResult:
    ids, names, links = entry
    points = np.array([dres.getNearestPoint1(), dres.getNearestPoint2()], dtype=float)
    return PairResult(
        k,
        ids,
        names,
        links,
        float(dres.min_distance),
        _frozen(points),
        _frozen(coal_normal(dres, points)),
        in_collision,
    )


def collisions(robot: Robot, q: Any, *, margin: float = 0.0) -> list[PairResult]:
    """Every colliding pair at q (distance below ``margin`` [m]), in the order of ``collisionPairs``.

    Coal decides which pairs collide (``pin.computeCollisions`` on all pairs); for those pairs the signed
    distance, the witness points and the normal come from ``pin.computeDistance``. For a convex pair
    ``penetration`` is the penetration depth and ``points`` the deepest points (for a pair closer than the
    margin: the distance and the closest points); for a pair involving a triangle mesh they describe one
    penetrating triangle, not the deepest penetration (module docstring; use ``convex_hulls`` for depths).
    """
    in_collision(robot, q, margin=margin, stop_at_first=False)
    cdata, cmodel = robot.collision_data, robot.collision_model
    table = _table(robot, cdata)
    active = cdata.activeCollisionPairs
    out = []
    for k, res in enumerate(cdata.collisionResults):
        if active[k] and res.isCollision():
            out.append(_result(table[k], k, pin.computeDistance(cmodel, cdata, k), True))
    return out


def distances(robot: Robot, q: Any) -> list[PairResult]:
    """Signed distance, witness points and normal of every (active) collision pair at q (§7.2.1).

    ``pin.computeDistances`` after validating q; ``in_collision`` is ``distance ≤ 0`` (K_i ∩ K_j ≠ ∅ for
    closed sets). No margin here: the distances are those of the geometries themselves. A negative distance
    is minus the penetration depth for a convex pair only; for a pair involving a triangle mesh it flags the
    overlap and its magnitude is not the depth (module docstring; use ``convex_hulls`` for depths).
    """
    q = _validate.configuration(robot, q)
    cdata = robot.collision_data
    pin.computeDistances(robot.model, robot.data, robot.collision_model, cdata, q)
    table = _table(robot, cdata)
    active = cdata.activeCollisionPairs
    return [
        _result(table[k], k, dres, dres.min_distance <= 0.0)
        for k, dres in enumerate(cdata.distanceResults)
        if active[k]
    ]


def distance_to_collision(robot: Robot, q: Any) -> PairResult:
    """The closest collision pair at q: its distance is the clearance min_(i,j) d_ij(q) [m] (< 0: collision).

    Equals the minimum of :func:`distances` (the pair ``pin.computeDistances`` returns). A robot without
    collision pairs (or none active) gets :data:`NO_PAIR`: distance +inf, no geometries. When some pair
    involving a triangle mesh overlaps, a negative result only says that q is in collision: its magnitude is
    not a penetration depth and the pair returned need not be the deepest one (module docstring); the convex
    hulls (``convex_hulls``) give depths.
    """
    q = _validate.configuration(robot, q)
    cdata = robot.collision_data
    k = pin.computeDistances(robot.model, robot.data, robot.collision_model, cdata, q)
    if not any(cdata.activeCollisionPairs):
        return NO_PAIR
    dres = cdata.distanceResults[k]
    return _result(_table(robot, cdata)[k], int(k), dres, dres.min_distance <= 0.0)
