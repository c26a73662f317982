"""Module-level task functions of the robokit.batch tests: importable by worker processes (fork, spawn,
forkserver and Dask's spawned workers all find this folder on ``sys.path``, which pytest's ``prepend`` import
mode puts there and ``multiprocessing`` hands on to spawned children).

Side channels: a task given ``log=<path>`` appends one line ``"<pid> <item>"`` per call to that file (opened in
append mode, one short write per line, so lines of concurrent workers do not interleave), which the tests read
to count the calls; ``stop=<path>`` makes the task raise :class:`KeyboardInterrupt` for every item ≥ the
integer written in that file, while the file exists.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

import robokit
from robokit import collision, ik
from robokit.collision import pairs
from robokit.errors import InvalidArgument


class ItemError(ValueError):
    """The error the failing tasks raise (a class of the caller's own, defined outside robokit)."""


def _log(log: str | None, item: Any) -> None:
    if log is not None:
        with open(log, "a") as f:
            f.write(f"{os.getpid()} {item}\n")


def calls(log: str | os.PathLike[str]) -> list[tuple[int, str]]:
    """The (pid, item) lines written to ``log`` (none when the file does not exist)."""
    if not os.path.exists(log):
        return []
    with open(log) as f:
        return [(int(pid), item) for pid, item in (line.split(" ", 1) for line in f.read().splitlines())]


def _stop(stop: str | None, item: Any) -> None:
    if stop is not None and os.path.exists(stop):
        with open(stop) as f:
            k = int(f.read())
        if int(item) >= k:
            raise KeyboardInterrupt(f"interrupted at item {item}")


def draw_fk(robot: robokit.Robot, item: Any, *, rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    """A random configuration from the item's stream, the world position of the robot's last frame there, and
    one more uniform draw: ``[q..., p (3,), u]`` (everything depends on the stream)."""
    q = robot.random_configuration(rng)
    p = robokit.kinematics.frame_placement(robot, q, robot.model.nframes - 1).translation
    return np.concatenate([q, p, [rng.random() * scale + float(item)]])


def expected_draw_fk(robot: robokit.Robot, items: Any, seed: Any, *, scale: float = 1.0) -> list[np.ndarray]:
    """What :func:`draw_fk` gives over ``items`` with the contract's streams, computed here directly."""
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    children = root.spawn(len(items))
    return [
        draw_fk(robot, item, rng=np.random.default_rng(c), scale=scale)
        for item, c in zip(items, children, strict=True)
    ]


def ik_random_start(robot: robokit.Robot, target: Any, *, rng: np.random.Generator) -> dict[str, Any]:
    """ik.solve of the Panda's hand on the point ``target`` from a random start of the item's stream, its own
    restarts seeded by the same stream: a record."""
    q0 = robot.random_configuration(rng)
    result = ik.solve(robot, np.asarray(target, dtype=float), "panda_hand", q0=q0, rng=rng)
    return {"success": bool(result.success), "q": result.q, "position_error": float(result.position_error)}


def no_rng(robot: robokit.Robot, item: Any, **kwargs: Any) -> dict[str, Any]:
    """Records what it was called with (no ``rng`` parameter: none must be passed, ``**kwargs`` shows it)."""
    return {"item": item, "kwargs": sorted(kwargs), "robot": robot.name, "nq": robot.nq}


def rng_keyword(robot: robokit.Robot, item: Any, *, rng: np.random.Generator, offset: int = 0) -> float:
    """One uniform draw of the item's stream, plus ``offset`` and the item."""
    return float(rng.random()) + offset + float(item)


def rng_positional(robot: robokit.Robot, item: Any, rng: np.random.Generator) -> float:
    """The same as :func:`rng_keyword`, with ``rng`` an ordinary (positional-or-keyword) parameter."""
    return float(rng.random()) + float(item)


def robot_identity(robot: robokit.Robot, item: Any) -> int:
    """``id(robot)``: the serial engine must pass the caller's Robot itself."""
    return id(robot)


def robot_summary(robot: robokit.Robot, item: Any) -> tuple[str, int, int, int]:
    """(name, nq, number of collision geometries, number of collision pairs)."""
    return (
        robot.name,
        robot.nq,
        len(robot.collision_model.geometryObjects),
        len(robot.collision_model.collisionPairs),
    )


def collision_state(robot: robokit.Robot, q: Any) -> tuple[bool, list[str], list[tuple[str, str]]]:
    """in_collision(q), the obstacles and the collision pairs (by name) of the robot the task is given."""
    names = pairs.pair_names(robot)
    return (
        bool(collision.in_collision(robot, np.asarray(q, dtype=float))),
        collision.obstacle_names(robot),
        sorted((min(a, b), max(a, b)) for a, b in names),
    )


def friction_of(robot: robokit.Robot, item: Any) -> float | None:
    """The robot's default Coulomb μ (robokit.contact)."""
    from robokit import contact

    return contact.friction(robot)


def friction_and_summary(robot: robokit.Robot, item: Any) -> tuple[float | None, tuple[str, int, int, int]]:
    return friction_of(robot, item), robot_summary(robot, item)


def limits_of(robot: robokit.Robot, item: Any) -> tuple[list[float], list[float]]:
    return (robot.model.lowerPositionLimit.tolist(), robot.model.upperPositionLimit.tolist())


def fail_on(
    robot: robokit.Robot, item: Any, *, rng: np.random.Generator, bad: tuple[int, ...] = (3,)
) -> float:
    """A draw, except for the items of ``bad``: ItemError("bad item <item>"), or InvalidArgument for item 5."""
    if item in bad:
        if item == 5:
            raise InvalidArgument(f"bad item {item}")
        raise ItemError(f"bad item {item}")
    return float(rng.random())


def counted(
    robot: robokit.Robot,
    item: Any,
    *,
    rng: np.random.Generator,
    log: str | None = None,
    stop: str | None = None,
) -> float:
    """A draw, counted in ``log``, interrupted by ``stop`` (see the module docstring)."""
    _stop(stop, item)
    _log(log, item)
    return float(rng.random()) + float(item)


def counted_record(
    robot: robokit.Robot, item: Any, *, rng: np.random.Generator, log: str | None = None
) -> dict[str, Any]:
    """A record of columns of every kind the store keeps without pickle: bool, int, float, str, numpy scalar,
    ndarray; counted in ``log``."""
    _log(log, item)
    q = robot.random_configuration(rng)
    return {
        "ok": bool(item % 2 == 0),
        "index": int(item),
        "value": float(rng.random()),
        "label": f"item-{item}",
        "nq": np.int64(robot.nq),
        "q": q,
    }


def record_or_fail(robot: robokit.Robot, item: Any, *, rng: np.random.Generator) -> dict[str, Any]:
    """A record, except item 2 which raises ItemError."""
    if item == 2:
        raise ItemError("bad item 2")
    return {"index": int(item), "value": float(rng.random())}


def slow(
    robot: robokit.Robot, item: Any, *, rng: np.random.Generator, log: str | None = None, delay: float = 0.05
) -> np.ndarray:
    """:func:`draw_fk` after ``delay`` seconds of sleep, logged (``pid item``) when it starts."""
    _log(log, item)
    time.sleep(delay)
    return draw_fk(robot, item, rng=rng)


def build_robot(name: str, locked: tuple[str, ...] = ()) -> robokit.Robot:
    """A robot factory (``functools.partial(build_robot, "planar_3r")`` is a picklable zero-argument callable)."""
    return robokit.load(name, locked_joints=locked)


def plain(robot: robokit.Robot, item: Any, **kwargs: Any) -> Any:
    """The item itself."""
    return item


def same(a: Any, b: Any) -> bool:
    """Deep, bitwise equality of results: arrays by ``np.array_equal`` (same dtype kind and shape), dicts,
    lists and tuples element by element, everything else by ``==`` and the same type."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.shape == b.shape
            and a.dtype.kind == b.dtype.kind
            and bool(np.array_equal(a, b))
        )
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b) and (type(a) is type(b) or isinstance(a, np.generic) or isinstance(b, np.generic))


def logged_factory(log: str, name: str = "planar_2r") -> robokit.Robot:
    """A robot factory that logs each build (``pid build``) to ``log``: the tests count the builds."""
    _log(log, "build")
    return robokit.load(name)


def where(robot: robokit.Robot, item: Any) -> int:
    """The pid of the process the item ran in."""
    return os.getpid()
