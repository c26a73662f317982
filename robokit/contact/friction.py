"""Coulomb's friction coefficients μ of a robot's contacts (§5.5.1: the cone ‖λ_T‖ ≤ μ λ_n).

Which μ holds between two geometries is the contact chapter's state, so it lives here, not in
:class:`~robokit.Robot` (as the obstacles of Chapter 7 live in :mod:`robokit.collision.obstacles`): a
registry keyed weakly by the robot (an entry goes with its robot).

- :func:`set_friction`  ``set_friction(robot, 0.5)`` sets the robot's default μ (every pair of its geometries);
  ``set_friction(robot, 0.2, between=("box_0", "floor"))`` the μ of one pair of geometry names (either
  order); ``mu=None`` removes the entry.
- :func:`friction`      ``friction(robot, "box_0", "floor")``: the pair's μ, else the robot's default, else None
  (the contact models then take the μ they are given).

:func:`robokit.contact.detect` writes the μ it finds here into each :class:`~robokit.contact.Contact`.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from robokit import _validate
from robokit.errors import GeometryNotFound, InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["friction", "set_friction"]


@dataclass
class _Friction:
    """The friction coefficients of one robot: a default and per pair of geometry names."""

    default: float | None = None
    pairs: dict[frozenset[str], float] = field(default_factory=dict)


#: Robot → its friction coefficients. Weak keys: an entry goes with its robot (a Robot hashes by identity).
_REGISTRY: weakref.WeakKeyDictionary[Robot, _Friction] = weakref.WeakKeyDictionary()
_NONE = _Friction()  # what a robot without an entry has (never modified)
#: Incremented at every change, so that the caches built from the registry (detection) know when to rebuild.
_VERSION = [0]


def _entry(robot: Robot) -> _Friction:
    return _REGISTRY.get(robot, _NONE)


def _geometry_name(robot: Robot, name: Any, what: str) -> str:
    cmodel = robot.collision_model
    if not isinstance(name, str):
        raise InvalidArgument(f"{what}: expected a geometry name, received {name!r}")
    if not cmodel.existGeometryName(name):
        raise GeometryNotFound(name, [go.name for go in cmodel.geometryObjects])
    return name


def _pair(robot: Robot, between: Any) -> frozenset[str]:
    if isinstance(between, str) or not isinstance(between, Sequence) or len(between) != 2:
        raise InvalidArgument(
            f"between: expected a pair of geometry names (name_a, name_b), received {between!r}"
        )
    a = _geometry_name(robot, between[0], "between[0]")
    b = _geometry_name(robot, between[1], "between[1]")
    if a == b:
        raise InvalidArgument(f"between: a geometry has no friction with itself ({a!r})")
    return frozenset((a, b))


def set_friction(robot: Robot, mu: float | None, *, between: Sequence[str] | None = None) -> None:
    """Set Coulomb's μ ≥ 0 of the robot's contacts (§5.5.1): its default, or that of one pair of geometries.

    Args:
        robot: the robot (the registry entry goes with it).
        mu: the friction coefficient (≥ 0), or None to remove the default / the pair's entry.
        between: None for the robot's default (every pair without its own μ), else two geometry names of
            ``robot.collision_model`` (robot geometries or obstacles, either order).

    Raises:
        InvalidArgument: μ < 0 or not a number, a malformed ``between``. NonFiniteInput: μ NaN or inf.
        GeometryNotFound: an unknown geometry name.
    """
    value = None if mu is None else _validate.scalar(mu, "mu", nonnegative=True)
    key = None if between is None else _pair(robot, between)
    entry = _REGISTRY.get(robot)
    if entry is None:
        if value is None:
            return
        entry = _REGISTRY.setdefault(robot, _Friction())
    if key is None:
        entry.default = value
    elif value is None:
        entry.pairs.pop(key, None)
    else:
        entry.pairs[key] = value
    _VERSION[0] += 1


def friction(robot: Robot, geometry_a: str | None = None, geometry_b: str | None = None) -> float | None:
    """μ between the geometries ``geometry_a`` and ``geometry_b``: the pair's own, else the robot's default,
    else None. Without names: the robot's default.

    Raises:
        InvalidArgument: only one name, or a name that is not a string. GeometryNotFound: an unknown name.
    """
    entry = _entry(robot)
    if geometry_a is None and geometry_b is None:
        return entry.default
    if geometry_a is None or geometry_b is None:
        raise InvalidArgument("friction: give both geometry names, or neither (the robot's default)")
    a = _geometry_name(robot, geometry_a, "geometry_a")
    b = _geometry_name(robot, geometry_b, "geometry_b")
    return entry.pairs.get(frozenset((a, b)), entry.default)


def _lookup(robot: Robot, a: str, b: str) -> float | None:
    """:func:`friction` without the checks (names known to exist)."""
    entry = _entry(robot)
    return entry.pairs.get(frozenset((a, b)), entry.default)
