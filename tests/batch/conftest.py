"""Fixtures of the robokit.batch tests: a shared two-worker Dask cluster on 127.0.0.1, a guard that no process
starts, and the paths of the side channels (see ``_tasks``)."""

from __future__ import annotations

import multiprocessing.process
import os
from collections.abc import Iterator
from typing import Any

import psutil
import pytest
from _tasks import alive

from robokit import batch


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
