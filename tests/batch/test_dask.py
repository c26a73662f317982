"""robokit.batch on Dask, the faults (issue 15): a worker process killed by its id in the middle of a sweep loses
nothing (its chunks are recomputed, the result set is complete and identical to the serial run); every process
a cluster started is gone once it closes; the dask engine without a client starts its own LocalCluster and
ends it. Each test has its own cluster and is bounded in time: it fails, it does not hang."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
import time
from collections import Counter
from collections.abc import Iterator
from typing import Any

import _tasks
import psutil
import pytest
from _tasks import same
from conftest import alive

import robokit
from robokit import batch

SEED = 7
#: A bound on a sweep of a few seconds (a worker restart costs some seconds on 2 cores).
TIMEOUT = 60.0

pytestmark = pytest.mark.skipif(
    not batch.dask_available(), reason=f"needs dask[distributed]: {batch.DASK_INSTALL}"
)


def _spawned_children() -> set[int]:
    """Pids of this process's live descendants, but multiprocessing's resource tracker (one per process,
    shared, ending with it)."""
    out = set()
    for child in psutil.Process().children(recursive=True):
        try:
            if alive(child.pid) and "resource_tracker" not in " ".join(child.cmdline()):
                out.add(child.pid)
        except psutil.NoSuchProcess:
            pass
    return out


@pytest.fixture
def process_guard() -> Iterator[set[int]]:
    """Pids the test records (its cluster's workers); at the end, these and every descendant started during
    the test must be gone: leftovers are ended by their id and the test fails."""
    before = _spawned_children()
    recorded: set[int] = set()
    yield recorded
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:  # give the closing processes a moment to be reaped
        left = {p for p in recorded if p != os.getpid() and alive(p)} | (_spawned_children() - before)
        if not left:
            return
        time.sleep(0.1)
    for pid in left:
        with contextlib.suppress(psutil.NoSuchProcess):
            psutil.Process(pid).kill()
    pytest.fail(f"processes left running after the cluster closed (ended now by their id): {sorted(left)}")


def _bounded(call: Any, timeout: float) -> Any:
    """``call()`` in a thread, joined with ``timeout``: its result, its exception re-raised, or a failure."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["result"] = call()
        except BaseException as e:
            box["error"] = e

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(timeout)
    if thread.is_alive():
        pytest.fail(f"the sweep did not finish within {timeout} s")
    if "error" in box:
        raise box["error"]
    return box["result"]


@contextlib.contextmanager
def _port_taken(port: int) -> Iterator[None]:
    """Port ``port`` of 127.0.0.1 in use during the block (by this socket, or already by another process)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        with contextlib.suppress(OSError):  # taken already: all the better
            sock.bind(("127.0.0.1", port))
            sock.listen(1)
        yield
    finally:
        sock.close()


def test_local_cluster_and_worker_pids(process_guard: set[int]) -> None:
    """Two one-thread workers on 127.0.0.1, their pids, all gone at the end; with no dashboard, so that the
    cluster starts (without a warning, which the suite makes an error) while port 8787, Dask's default
    dashboard port, is taken — as it is while a ``dask scheduler`` of the README runs on the same machine."""
    with _port_taken(8787), batch.local_cluster(2) as client:
        pids = batch.worker_pids(client)
        process_guard.update(pids.values())
        assert len(pids) == 2
        assert all(address.startswith("tcp://127.0.0.1:") for address in pids)
        assert all(isinstance(pid, int) and pid != os.getpid() and alive(pid) for pid in pids.values())
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        nthreads = client.nthreads()
        assert sorted(nthreads.values()) == [1, 1]  # one thread per worker
        assert set(nthreads) == set(pids)
        # a LocalCluster's nannies run in this process (its event loop), not in processes of their own; were
        # they processes, the guard checks that they end too
        nannies = set(client.run(os.getpid, nanny=True).values())
        process_guard.update(nannies - {os.getpid()})
    assert not any(alive(pid) for pid in pids.values())


def test_a_killed_worker_loses_nothing(tmp_path: Any, process_guard: set[int]) -> None:
    """40 items of 80 ms in chunks of 2 on 2 workers; once 6 items have started, the worker that started the
    last one is killed (SIGKILL, by its pid): the results are complete and those of the serial run, and the
    killed worker's chunk ran again elsewhere."""
    log = str(tmp_path / "calls.log")
    items = list(range(40))
    expected = _tasks.expected_draw_fk(robokit.load("planar_2r"), items, SEED)
    with batch.local_cluster(2) as client:
        pids = batch.worker_pids(client)
        process_guard.update(pids.values())
        box: dict[str, Any] = {}

        def sweep() -> None:
            try:
                box["results"] = batch.map(
                    _tasks.slow,
                    items,
                    robot="planar_2r",
                    engine="dask",
                    client=client,
                    chunk_size=2,
                    rng=SEED,
                    log=log,
                    delay=0.08,
                )
            except BaseException as e:
                box["error"] = e

        thread = threading.Thread(target=sweep, daemon=True)
        thread.start()
        deadline = time.monotonic() + TIMEOUT
        while len(_tasks.calls(log)) < 6:
            assert time.monotonic() < deadline, "the sweep did not start"
            assert thread.is_alive() or len(_tasks.calls(log)) >= 6, f"the sweep ended early: {box}"
            time.sleep(0.01)
        victim, _ = _tasks.calls(log)[-1]
        assert victim in pids.values(), (victim, pids)
        os.kill(victim, signal.SIGKILL)
        thread.join(TIMEOUT)
        assert not thread.is_alive(), f"the sweep did not finish within {TIMEOUT} s of the kill"
        process_guard.update(batch.worker_pids(client).values())  # the nanny's replacement worker too
    assert not alive(victim)
    if "error" in box:
        raise box["error"]
    results = box["results"]
    assert batch.failures(results) == []
    assert same(results, expected)
    calls = _tasks.calls(log)
    assert {item for _, item in calls} == {str(i) for i in items}
    by_victim = {item for pid, item in calls if pid == victim}
    again = [item for item, n in Counter(item for _, item in calls).items() if n > 1]
    assert set(again) & by_victim, (
        f"no item of the killed worker ran again: victim's {by_victim}, again {again}"
    )


def test_the_dask_engine_without_a_client_starts_and_ends_its_cluster(process_guard: set[int]) -> None:
    items = list(range(6))
    expected = _tasks.expected_draw_fk(robokit.load("planar_2r"), items, SEED)
    results = _bounded(
        lambda: batch.map(_tasks.draw_fk, items, robot="planar_2r", engine="dask", workers=2, rng=SEED),
        TIMEOUT,
    )
    assert same(results, expected)
    # process_guard checks that no process it started is left
