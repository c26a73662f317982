"""The robot of a sweep, sent to its workers as a description and rebuilt there once.

A :class:`~robokit.Robot` holds Pinocchio and Coal objects (a model, its data, geometry models with meshes) that
are costly to pickle and that a worker needs only once. :func:`describe` turns a robot into a small, frozen,
picklable :class:`RobotDescription`; each worker process (each thread of one) builds the robot from it the first
time a task needs it and keeps it (:func:`instance`).

What a description carries, by kind:

- ``"load"``: a robot from :func:`robokit.load`, as the recipe that built it — the registry name (portable:
  each machine reads its own example-robot-data) or the URDF path (absolute; the file must exist at that path
  on every worker), the SRDF, the free-flyer flag, the locked joints and their values, the gravity — and what
  was done to it after: the obstacles of :func:`robokit.collision.add_obstacle` (their Coal shapes, placements,
  frames, colours), the collision pairs, the friction coefficients of :func:`robokit.contact.set_friction` and
  ``q0``.
- ``"models"``: any other robot (built in code, or a loaded one changed in a way the recipe does not record,
  such as edited joint limits or :func:`robokit.collision.convex_hulls`), and every robot the ``processes``
  engine sends (``describe(robot, models=True)``: the same machine), as its pickled Pinocchio models
  (``pin.Model`` and the collision ``pin.GeometryModel``, meshes included; not the visual model: workers do not
  draw) with the same registries. The workers need the same Pinocchio version; the description is as large as
  the collision meshes (4 MB for the Panda).
- ``"factory"``: a picklable zero-argument callable that returns the robot (``functools.partial(builder, 3)``),
  called once per worker.

:func:`describe` checks its own work: it rebuilds a ``"load"`` description once in the calling process and
compares the :func:`fingerprint` (hashes of the pickled model and collision model, ``q0``, the obstacles and
the friction coefficients) with the robot's; if they differ it describes the robot by its models
instead. A worker compares the robot it built with the same fingerprint and raises :class:`RobotMismatch` when
another machine's files give another robot. Other per-robot state of a chapter (a viewer, a cache) is not sent:
it is rebuilt on demand, as in any fresh process.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cloudpickle
import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import InvalidArgument, RobotMismatch
from robokit.robot import Robot, available_models, load

__all__ = ["KINDS", "RobotDescription", "build", "describe", "fingerprint", "instance"]

#: The kinds of :class:`RobotDescription`.
KINDS = ("load", "models", "factory")


@dataclass(frozen=True)
class Obstacle:
    """One obstacle of :func:`robokit.collision.add_obstacle`: its arguments, as the caller's robot holds it."""

    name: str
    shape: Any  #: the Coal geometry (Coal shapes pickle)
    placement: tuple[tuple[float, ...], ...]  #: 4×4, relative to the parent joint (as the model stores it)
    frame: int  #: frame index; 0 is the world
    color: tuple[float, ...]
    with_obstacles: bool


@dataclass(frozen=True)
class RobotDescription:
    """What a worker needs to build the robot of a sweep (see the module's docstring for each ``kind``).

    Attributes:
        kind: ``"load"``, ``"models"`` or ``"factory"``.
        source: the registry name or absolute URDF path (``"load"``), the robot's name otherwise.
        options: the keyword arguments of :func:`robokit.load` (``"load"``).
        obstacles: the obstacles added after loading (``"load"``), in the order they were added.
        collision_pairs: the collision pairs, as geometry indices (``"load"``).
        friction: (default μ or None, ((name_a, name_b, μ), ...)).
        q0: the reference configuration.
        models: (model, collision model, obstacle names, names of those added with ``with_obstacles=True``)
            for ``"models"``.
        factory: the callable of ``"factory"``.
        expected: the :func:`fingerprint` of the described robot (empty for ``"factory"``).
        key: a hash of all the above, the same in every process: the worker's cache key.
    """

    kind: str
    source: str
    options: tuple[tuple[str, Any], ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    collision_pairs: tuple[tuple[int, int], ...] = ()
    friction: tuple[float | None, tuple[tuple[str, str, float], ...]] = (None, ())
    q0: tuple[float, ...] = ()
    models: tuple[Any, ...] | None = None
    factory: Callable[[], Robot] | None = None
    expected: tuple[tuple[str, str], ...] = ()
    key: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InvalidArgument(f"kind: expected one of {KINDS}, received {self.kind!r}")
        if not self.key:
            content = (self.kind, self.source, self.options, self.obstacles, self.collision_pairs)
            digest = hashlib.sha256(cloudpickle.dumps((*content, self.friction, self.q0, self.expected)))
            if self.models is not None:
                digest.update(cloudpickle.dumps(self.models))
            if self.factory is not None:
                try:
                    digest.update(cloudpickle.dumps(self.factory))
                except Exception:  # serial runs need no pickling; the other engines refuse it with the reason
                    digest.update(f"unpicklable {id(self.factory)}".encode())
            object.__setattr__(self, "key", digest.hexdigest()[:16])

    def __repr__(self) -> str:
        extra = f", {len(self.obstacles)} obstacles" if self.obstacles else ""
        return f"RobotDescription({self.kind!r}, {self.source!r}{extra}, key={self.key!r})"


# -- the fingerprint --------------------------------------------------------------------------------------------


def _hash(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def fingerprint(robot: Robot) -> dict[str, str]:
    """Hashes of what makes two robots the same for robokit's algorithms, by part: ``model`` (the pickled
    ``pin.Model``: joints, frames, inertias, limits, armature, damping, friction, gravity, reference postures),
    ``collision model`` (the pickled ``pin.GeometryModel``: every geometry with its shape, size and placement,
    and the collision pairs in their order), ``q0``, ``obstacles`` and ``friction`` (the registries of
    :func:`robokit.collision.add_obstacle` and :func:`robokit.contact.set_friction`). The visual model is left
    out: workers do not draw. Two processes that load the same files get the same fingerprint."""
    from robokit.collision.obstacles import obstacle_names

    return {
        "model": _hash(pickle.dumps(robot.model)),
        "collision model": _hash(pickle.dumps(robot.collision_model)),
        "q0": _hash(np.ascontiguousarray(robot.q0, dtype=float).tobytes()),
        "obstacles": _hash(
            repr((obstacle_names(robot), obstacle_names(robot, with_obstacles=True))).encode()
        ),
        "friction": _hash(repr(_friction(robot)).encode()),
    }


def _differences(expected: dict[str, str], found: dict[str, str]) -> list[str]:
    return [part for part in expected if found.get(part) != expected[part]]


# -- describing -------------------------------------------------------------------------------------------------


def _friction(robot: Robot) -> tuple[float | None, tuple[tuple[str, str, float], ...]]:
    from robokit.contact.friction import _entry

    entry = _entry(robot)
    pairs = []
    for k, v in entry.pairs.items():
        a, b = sorted(k)
        pairs.append((a, b, float(v)))
    return entry.default, tuple(sorted(pairs))


def _obstacles(robot: Robot) -> tuple[Obstacle, ...]:
    from robokit.collision.obstacles import obstacle_names

    cmodel = robot.collision_model
    with_obstacles = set(obstacle_names(robot, with_obstacles=True))
    out = []
    for name in obstacle_names(robot):
        go = cmodel.geometryObjects[cmodel.getGeometryId(name)]
        out.append(
            Obstacle(
                name,
                go.geometry,
                tuple(map(tuple, go.placement.homogeneous.tolist())),
                int(go.parentFrame),
                tuple(float(c) for c in go.meshColor),
                name in with_obstacles,
            )
        )
    return tuple(out)


def _registry_names() -> set[str]:
    return {m.name for m in available_models()}


def _load_recipe(robot: Robot) -> tuple[str, tuple[tuple[str, Any], ...]] | None:
    """(source, options) of :func:`robokit.load` that built ``robot``, or None for a robot built in memory."""
    opts = robot.load_options
    if "source" not in opts:
        return None
    source = opts["source"]
    options: dict[str, Any] = {"free_flyer": opts["free_flyer"]}
    if source not in _registry_names():  # a path: absolute, with its package folders and SRDF
        source = os.path.abspath(source)
        options["package_dirs"] = tuple(os.path.abspath(d) for d in opts["package_dirs"])
        if opts.get("srdf") is not None:
            options["srdf"] = os.path.abspath(opts["srdf"])
    if opts["locked_joints"]:
        options["locked_joints"] = tuple((k, tuple(v)) for k, v in opts["locked_joints"].items())
    if opts.get("gravity") is not None:
        options["gravity"] = tuple(opts["gravity"])
    return source, tuple(sorted(options.items()))


#: Robot → {models: (its fingerprint, its description)} from the last :func:`describe`: describing the same
#: unchanged robot again costs a fingerprint, not a rebuild.
_DESCRIBED: weakref.WeakKeyDictionary[Robot, dict[bool, tuple[dict[str, str], RobotDescription]]] = (
    weakref.WeakKeyDictionary()
)
#: (name or path, models, the file's mtime and size) → description, for robots given by name or path.
_BY_SOURCE: dict[tuple[str, bool, tuple[int, ...]], RobotDescription] = {}


def describe(robot: Any, *, models: bool = False) -> RobotDescription:
    """The :class:`RobotDescription` of ``robot``: a :class:`~robokit.Robot`, a registry name or URDF path (loaded
    once here, so that a bad name fails now), a zero-argument callable returning a Robot, or a description
    (returned as it is).

    ``models=True`` describes a Robot by its pickled models even when it came from :func:`robokit.load`.

    Raises:
        InvalidArgument: anything else. ModelNotFound, ModelFileNotFound, ModelLoadError: a bad name or path.
    """
    models = _validate.flag(models, "models")
    if isinstance(robot, RobotDescription):
        return robot
    if isinstance(robot, (str, os.PathLike)):
        source = os.fspath(robot)
        if source not in _registry_names() and (
            source.endswith(".urdf") or os.sep in source or os.path.exists(source)
        ):
            source = os.path.abspath(source)  # a path (load's rule): the same file from any working folder
        try:  # a file edited since is another robot
            stat = os.stat(source)
            stamp: tuple[int, ...] = (stat.st_mtime_ns, stat.st_size)
        except OSError:
            stamp = ()  # a registry name, or a missing file (load says so)
        description = _BY_SOURCE.get((source, models, stamp))
        if description is None:
            loaded = load(source)
            found = fingerprint(loaded)
            description = _described_by_models(loaded, found) if models else _recipe(loaded, found)
            _remember(description, loaded)  # this process's instance: no second load
            _BY_SOURCE[(source, models, stamp)] = description
        return description
    if isinstance(robot, Robot):
        found = fingerprint(robot)
        cached = _DESCRIBED.setdefault(robot, {}).get(models)
        if cached is not None and cached[0] == found:
            return cached[1]
        description = None if models else _described_by_recipe(robot, found)
        if description is None:
            description = _described_by_models(robot, found)
        _DESCRIBED[robot][models] = (found, description)
        return description
    if callable(robot):
        return RobotDescription("factory", getattr(robot, "__name__", type(robot).__name__), factory=robot)
    raise InvalidArgument(
        "robot: expected a registry name, a URDF path, a robokit.Robot, a zero-argument callable returning a "
        f"Robot or a batch.RobotDescription, received {type(robot).__name__}"
    )


def _recipe(robot: Robot, found: dict[str, str]) -> RobotDescription:
    recipe = _load_recipe(robot)
    assert recipe is not None
    source, options = recipe
    return RobotDescription(
        "load",
        source,
        options,
        _obstacles(robot),
        tuple((int(p.first), int(p.second)) for p in robot.collision_model.collisionPairs),
        _friction(robot),
        tuple(robot.q0.tolist()),
        expected=tuple(found.items()),
    )


def _described_by_recipe(robot: Robot, found: dict[str, str]) -> RobotDescription | None:
    """The ``"load"`` description of ``robot`` if rebuilding from it gives the same robot, else None."""
    if _load_recipe(robot) is None:
        return None
    description = _recipe(robot, found)
    try:
        rebuilt = _build(description)
    except Exception:
        return None  # the recipe does not build this robot (a file moved, geometry added by hand): send the models
    if fingerprint(rebuilt) != found:
        return None
    _remember(description, rebuilt)
    return description


def _described_by_models(robot: Robot, found: dict[str, str]) -> RobotDescription:
    from robokit.collision.obstacles import obstacle_names

    models = (
        robot.model.copy(),
        robot.collision_model.copy(),
        tuple(obstacle_names(robot)),
        tuple(obstacle_names(robot, with_obstacles=True)),
    )
    return RobotDescription(
        "models",
        robot.name,
        friction=_friction(robot),
        q0=tuple(robot.q0.tolist()),
        models=models,
        expected=tuple(found.items()),
    )


# -- building ---------------------------------------------------------------------------------------------------


def _build(description: RobotDescription) -> Robot:
    from robokit.collision.obstacles import _REGISTRY, _Obstacles, add_obstacle
    from robokit.contact.friction import set_friction

    if description.kind == "factory":
        assert description.factory is not None
        robot = description.factory()
        if not isinstance(robot, Robot):
            raise InvalidArgument(
                f"robot: the factory {description.source!r} returned a {type(robot).__name__}, not a robokit.Robot"
            )
        return robot
    if description.kind == "load":
        options = dict(description.options)
        if "locked_joints" in options:  # {name: values}, as load takes them
            options["locked_joints"] = {name: list(values) for name, values in options["locked_joints"]}
        robot = load(description.source, **options)
        frames = robot.model.frames
        for ob in description.obstacles:
            M = pin.SE3(np.array(ob.placement))  # relative to the joint, as the caller's model holds it
            add_obstacle(
                robot,
                ob.name,
                ob.shape,
                frames[ob.frame].placement.inverse() * M,
                link=ob.frame if ob.frame else None,
                color=ob.color,
                with_obstacles=ob.with_obstacles,
            )
            for gm in (robot.collision_model, robot.visual_model):  # the caller's placement to the last bit
                gm.geometryObjects[gm.getGeometryId(ob.name)].placement = M
        cmodel = robot.collision_model
        cmodel.removeAllCollisionPairs()
        for i, j in description.collision_pairs:  # in the caller's order (the order of computeCollisions)
            cmodel.addCollisionPair(pin.CollisionPair(i, j))
        robot.rebuild_geometry_data()
    else:
        assert description.models is not None
        model, cmodel, names, with_obstacles = description.models
        robot = Robot(model.copy(), cmodel.copy(), name=description.source)
        if names:
            _REGISTRY[robot] = _Obstacles(list(names), set(with_obstacles))
    default, pairs = description.friction
    set_friction(robot, default)
    for a, b, mu in pairs:
        set_friction(robot, mu, between=(a, b))
    q0 = np.array(description.q0, dtype=float)
    q0.setflags(write=False)
    robot.q0 = q0
    return robot


def build(description: RobotDescription) -> Robot:
    """A new robot from ``description``, checked against the fingerprint of the robot it describes.

    Raises:
        RobotMismatch: the robot built here differs (``differences`` names the parts); ModelNotFound,
        ModelFileNotFound: the name or file is not on this machine.
    """
    robot = _build(description)
    if description.expected:
        expected = dict(description.expected)
        differences = _differences(expected, fingerprint(robot))
        if differences:
            raise RobotMismatch(
                f"the robot built from {description!r} on this worker differs from the caller's in: "
                f"{', '.join(differences)} (other model files at the same path, or another version of "
                "example-robot-data or Pinocchio); pass robot=batch.describe(robot, models=True) to send the "
                "models themselves",
                differences,
            )
    return robot


_LOCAL = threading.local()
#: Robots a thread keeps (one per description it met, the oldest dropped first).
CACHE_SIZE = 4


def _cache() -> dict[str, Robot]:
    robots: dict[str, Robot] = _LOCAL.__dict__.setdefault("robots", {})
    return robots


def _remember(description: RobotDescription, robot: Robot) -> None:
    cache = _cache()
    if len(cache) >= CACHE_SIZE and description.key not in cache:
        cache.pop(next(iter(cache)))
    cache[description.key] = robot


def instance(description: RobotDescription) -> Robot:
    """The robot of ``description`` in this thread: built by :func:`build` the first time, then the same object
    (each thread has its own, since a Robot's ``data`` is a workspace)."""
    robot = _cache().get(description.key)
    if robot is None:
        robot = build(description)
        _remember(description, robot)
    return robot
