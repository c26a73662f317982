"""Shared fixtures: robots are loaded once per session (loading Talos takes ~0.7 s)."""

from __future__ import annotations

import functools
import multiprocessing.process
import os
from collections.abc import Iterator
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import psutil
import pytest

import robokit
from robokit import batch


@functools.cache
def cached_robot(name: str, locked: tuple[str, ...] = ()) -> robokit.Robot:
    return robokit.load(name, locked_joints=locked)


#: A unit axis with no zero component, for the unaligned joints.
AXIS = np.array([2.0, 3.0, -6.0]) / 7.0


def every_joint_kind() -> list[pin.JointModel]:
    """One joint model of each type Pinocchio has (but composite and mimic), fresh objects."""
    return [
        pin.JointModelFreeFlyer(),
        pin.JointModelRX(),
        pin.JointModelRY(),
        pin.JointModelRZ(),
        pin.JointModelRevoluteUnaligned(AXIS),
        pin.JointModelRUBX(),
        pin.JointModelRUBY(),
        pin.JointModelRUBZ(),
        pin.JointModelPX(),
        pin.JointModelPY(),
        pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(AXIS),
        pin.JointModelHX(0.2),
        pin.JointModelHY(0.1),
        pin.JointModelHZ(-0.3),
        pin.JointModelHelicalUnaligned(AXIS, 0.5),
        pin.JointModelSpherical(),
        pin.JointModelSphericalZYX(),
        pin.JointModelPlanar(),
        pin.JointModelTranslation(),
        pin.JointModelUniversal(np.array([0.0, 0.0, 1.0]), AXIS),
        pin.JointModelEllipsoid(0.2, 0.1, 0.3),
    ]


#: The robots the dynamics tests run on: example-robot-data's arms and free-flyers, the course's own models,
#: and a 7-link serial chain built in code (``"serial_chain_7"``).
DYNAMICS_ROBOTS = [
    "panda",
    "ur5",
    "talos",
    "solo12",
    "planar_2r",
    "planar_3r",
    "planar_double_pendulum",
    "free_cube",
    "serial_chain_7",
]


@functools.cache
def dynamics_robot(name: str) -> robokit.Robot:
    """A robot of :data:`DYNAMICS_ROBOTS` (cached)."""
    return robokit.serial_chain(7) if name == "serial_chain_7" else cached_robot(name)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20241119)


@pytest.fixture(scope="session")
def panda() -> robokit.Robot:
    return cached_robot("panda")


@pytest.fixture(scope="session")
def talos() -> robokit.Robot:
    return cached_robot("talos")


@pytest.fixture
def kinematics_calls(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """Counts of the pin.forwardKinematics ("fk") and pin.computeJointJacobians ("jacobians") calls made while
    the test runs."""
    calls = {"fk": 0, "jacobians": 0}
    for key, name in (("fk", "forwardKinematics"), ("jacobians", "computeJointJacobians")):
        original = getattr(pin, name)

        def counted(*args: Any, _key: str = key, _original: Any = original) -> Any:
            calls[_key] += 1
            return _original(*args)

        monkeypatch.setattr(pin, name, counted)
    return calls


def random_convex_shape(rng: np.random.Generator) -> coal.CollisionGeometry:
    """One of the seven bounded convex Coal shapes (box, ellipsoid, cylinder, cone, capsule, sphere, convex
    hull of 30 points), with random sizes of 5 to 30 cm."""
    from robokit.collision import shapes

    a, b, c = rng.uniform(0.05, 0.3, 3)
    kind = rng.integers(7)
    if kind == 6:
        return shapes.convex_hull(rng.normal(size=(30, 3)) * [a, b, c])
    return [
        shapes.box(a, b, c),
        shapes.ellipsoid(a, b, c),
        shapes.cylinder(a, b),
        shapes.cone(a, b),
        shapes.capsule(a, b),
        shapes.sphere(a),
    ][kind]


# -- robokit.batch: a shared Dask cluster, a guard that no process starts, a call log ------------------------


def alive(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie, already ended, counts as gone)."""
    try:
        return psutil.pid_exists(pid) and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.fixture(scope="module")
def dask_client() -> Iterator[Any]:
    """A Client of a LocalCluster of 2 one-thread worker processes on 127.0.0.1, shared by the tests of a
    module (started once: each start costs some seconds on 2 cores), closed at the end; afterwards every
    worker process it had is gone (ended by its id if not)."""
    if not batch.dask_available():
        pytest.skip(f"dask[distributed] is not installed ({batch.DASK_INSTALL})")
    pids: set[int] = set()
    with batch.local_cluster(2) as client:
        pids.update(batch.worker_pids(client).values())
        yield client
        pids.update(batch.worker_pids(client).values())
    left = [pid for pid in pids if pid != os.getpid() and alive(pid)]
    for pid in left:  # a leftover is a bug: end it by its id, then fail
        psutil.Process(pid).kill()
    assert not left, f"worker processes left running after the cluster closed: {left}"


@pytest.fixture
def no_process_starts(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any multiprocessing process start (a ProcessPoolExecutor's workers, a LocalCluster's nannies' workers)
    raises AssertionError during the test: bad arguments must be refused before anything starts."""

    def refuse(self: multiprocessing.process.BaseProcess) -> None:
        raise AssertionError(f"a process was started before the arguments were checked: {self!r}")

    monkeypatch.setattr(multiprocessing.process.BaseProcess, "start", refuse)


@pytest.fixture
def log(tmp_path: Any) -> str:
    """A call log for the counted tasks (one line per call)."""
    return str(tmp_path / "calls.log")
