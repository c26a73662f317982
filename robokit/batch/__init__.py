"""Sweeps: one robokit call mapped over many items, in this process, on a pool of processes, or on Dask.

``batch.map(fn, items, robot=..., engine=...)`` calls ``fn(robot, item, **kwargs)`` for every item and returns
the results in order, identical whatever the engine, the chunking or the number of workers:

- :mod:`.engines`  :func:`map` and its engines ``"serial"``, ``"processes"``, ``"dask"``; :func:`local_cluster`
  (a Dask cluster on 127.0.0.1 whose processes end with the block), :func:`worker_pids`.
- :mod:`.robots`   :class:`RobotDescription`, :func:`describe`, :func:`build`: the robot sent to the workers as
  a description and built once on each (never pickled per item); what can be sent.
- :mod:`.seeds`    one random stream per item, ``SeedSequence(rng).spawn(n)[i]``, computed where the item runs.
- :mod:`.store`    finished chunks written to a folder as ``.npz`` files, so that an interrupted sweep resumes;
  :func:`read`.
- :mod:`.failed`   :class:`Failed`: an item whose call raised (its error's type and message), not a crashed sweep.
- :mod:`.sweeps`   the sweeps of ``robokit sweep``: a reachability map (IK), a planning benchmark, a simulator
  parameter grid.

Example::

    import numpy as np
    import robokit
    from robokit import batch, ik

    robot = robokit.load("panda", locked_joints=robokit.robot.PANDA_FINGERS)
    targets = [...]   # pin.SE3 targets

    def reach(robot, target, rng):
        return ik.solve(robot, target, "panda_hand", rng=rng).success

    ok = batch.map(reach, targets, robot=robot, engine="processes", workers=2)

The ``dask`` engine needs ``dask[distributed]`` (``pip install "robokit[dask]"``); on a cluster, start
``dask scheduler`` and ``dask worker ADDRESS`` on the machines, and pass ``client=ADDRESS``.
"""

from robokit.batch.engines import (
    DASK_INSTALL,
    ENGINES,
    MAX_CHUNK,
    POOL_RESTARTS,
    dask_available,
    local_cluster,
    map,
    worker_pids,
)
from robokit.batch.failed import Failed, failures, succeeded
from robokit.batch.robots import RobotDescription, build, describe, fingerprint
from robokit.batch.seeds import ItemSeeds
from robokit.batch.store import read
from robokit.errors import BatchError, DaskUnavailable, RobotMismatch, StoreMismatch

__all__ = [
    "DASK_INSTALL",
    "ENGINES",
    "MAX_CHUNK",
    "POOL_RESTARTS",
    "BatchError",
    "DaskUnavailable",
    "Failed",
    "ItemSeeds",
    "RobotDescription",
    "RobotMismatch",
    "StoreMismatch",
    "build",
    "dask_available",
    "describe",
    "failures",
    "fingerprint",
    "local_cluster",
    "map",
    "read",
    "succeeded",
    "worker_pids",
]
