"""``batch.map``: one robokit call over many items, in this process, in a pool of processes, or on Dask.

Every engine runs the same chunks through the same function (:func:`_call_chunk`): each item i calls
``fn(robot, items[i], **kwargs)``, with ``rng=`` item i's own Generator when ``fn`` takes an ``rng``
(:class:`~robokit.batch.seeds.ItemSeeds`), and an item whose call raises becomes a
:class:`~robokit.batch.failed.Failed` entry. The robot is built once per worker from its description
(:mod:`robokit.batch.robots`). Hence serial, process and Dask runs give the same results, whatever the chunking
or the number of workers.

- ``"serial"``: a loop here (on the Robot given, if one is given).
- ``"processes"``: :class:`concurrent.futures.ProcessPoolExecutor` on this machine (``spawn`` processes: the same
  on Linux, macOS and Windows, and safe beside threads). The function, robot description and arguments go to
  each process once (the robot as its pickled models: the same machine and Pinocchio, and ~0.1 s to build
  where parsing the Panda's URDF and meshes again takes 0.7 s); items and results travel by cloudpickle, so a
  function or a result type defined in a script or a notebook works. Each call starts its pool and ends it
  (about 1.3 s of start-up on 2 cores: interpreters that import robokit and Pinocchio). A process that dies
  breaks the pool: the chunks it had not returned are computed again on a new pool, up to
  :data:`POOL_RESTARTS` times; then what is left runs one item at a time, and an item during which the process
  dies gives a ``Failed`` entry of type ``WorkerDied``.
- ``"dask"``: a ``distributed.Client`` — a running scheduler (``client="tcp://host:8786"`` or a Client), or a
  :func:`local_cluster` started for the call and closed after it. The function, description and arguments are
  one task whose result each worker keeps; each chunk is a task that depends on it. When a worker dies, the
  scheduler computes its tasks again on the others. A chunk that kills the workers running it more than Dask's
  ``allowed-failures`` (3 by default) runs again one item per task, and the item that kills them gives a
  ``Failed`` entry of type ``WorkerDied``, as on the processes engine.

A result that does not pickle cannot leave its worker: it gives a ``Failed`` entry too. Each worker runs its BLAS
on one thread (processes × threads would oversubscribe the cores).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import functools
import hashlib
import importlib.util
import inspect
import logging
import math
import multiprocessing
import os
import pickle
import signal
import sys
import traceback
import types
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import cloudpickle
import numpy as np

from robokit import _validate
from robokit.batch.failed import Failed
from robokit.batch.robots import RobotDescription, describe, fingerprint, instance
from robokit.batch.seeds import ItemSeeds
from robokit.batch.store import Store
from robokit.errors import BatchError, DaskUnavailable, InvalidArgument, RobokitError
from robokit.robot import Robot

__all__ = [
    "DASK_INSTALL",
    "ENGINES",
    "MAX_CHUNK",
    "POOL_RESTARTS",
    "dask_available",
    "local_cluster",
    "map",
    "worker_pids",
]

#: The engines of :func:`map`.
ENGINES = ("serial", "processes", "dask")
#: How to install the ``dask`` engine.
DASK_INSTALL = 'pip install "robokit[dask]"'
#: Largest default chunk (items per task).
MAX_CHUNK = 1000
#: Chunks per worker by default: a few, so that a slow chunk or a lost worker does not leave the others idle.
CHUNKS_PER_WORKER = 4
#: New process pools the ``processes`` engine starts after a worker process died, before it gives up.
POOL_RESTARTS = 3


@dataclass(frozen=True)
class _Job:
    """What every chunk of one sweep shares (sent once per worker)."""

    fn: Callable[..., Any]
    robot: RobotDescription | None  #: None: the serial engine's own Robot
    seeds: ItemSeeds
    wants_rng: bool
    kwargs: Mapping[str, Any]


def _call_chunk(
    job: _Job, robot: Robot, indices: Sequence[int], items: Sequence[Any]
) -> list[tuple[int, Any]]:
    """(index, result or Failed) of each item of one chunk."""
    out: list[tuple[int, Any]] = []
    fn, kwargs = job.fn, job.kwargs
    for i, item in zip(indices, items, strict=True):
        try:
            if job.wants_rng:
                value = fn(robot, item, rng=job.seeds.generator(i), **kwargs)
            else:
                value = fn(robot, item, **kwargs)
        except Exception as exc:  # the item failed, not the sweep
            value = Failed(int(i), type(exc).__name__, str(exc), traceback.format_exc())
        out.append((int(i), value))
    return out


_ONE_THREAD: list[Any] = []


def _pack(outcome: list[tuple[int, Any]]) -> bytes:
    """A chunk's outcome as bytes to leave the worker; a result that does not pickle becomes a Failed entry."""
    try:
        return cloudpickle.dumps(outcome)
    except Exception:
        packable = []
        for i, value in outcome:
            try:
                cloudpickle.dumps(value)
            except Exception as exc:
                value = Failed(
                    i, type(exc).__name__, f"the result does not pickle, so it cannot leave the worker: {exc}"
                )
            packable.append((i, value))
        return cloudpickle.dumps(packable)


def _run_chunk(job: _Job, chunk: bytes) -> bytes:
    """A chunk on a worker: its robot from the description (built once), BLAS on one thread. Items and results
    travel by cloudpickle, so that the caller's own types (a script's, a notebook's) go both ways."""
    if not _ONE_THREAD:
        from threadpoolctl import threadpool_limits

        _ONE_THREAD.append(threadpool_limits(1))
    assert job.robot is not None
    indices, items = pickle.loads(chunk)
    return _pack(_call_chunk(job, instance(job.robot), indices, items))


# -- the processes engine ---------------------------------------------------------------------------------------

_PROCESS_JOB: list[_Job] = []


def _init_process(job: bytes) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the caller's to handle: it shuts the pool down
    _PROCESS_JOB[:] = [pickle.loads(job)]


def _process_chunk(chunk: bytes) -> bytes:
    return _run_chunk(_PROCESS_JOB[0], chunk)


Chunk = tuple[list[int], bytes]  #: (indices, the pickled (indices, items))


@contextlib.contextmanager
def _pool(job: bytes, workers: int) -> Iterator[concurrent.futures.ProcessPoolExecutor]:
    """A pool of ``workers`` spawned processes holding ``job``; on Ctrl-C, or when the caller stops reading, its
    processes (started here) are ended at once rather than left to finish their chunks."""
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_init_process, initargs=(job,)
    ) as pool:
        try:
            yield pool
        except BaseException:
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def _died(i: int, detail: str = "") -> Failed:
    """Item i during which the worker process died (on every engine the same entry)."""
    return Failed(
        i,
        "WorkerDied",
        "the worker process died while computing this item (the interpreter crashed or was killed: run the item "
        f"with engine='serial' to see how){detail}",
    )


def _processes(job: bytes, chunks: list[Chunk], workers: int) -> Iterator[list[tuple[int, Any]]]:
    pending = dict(enumerate(chunks))
    for _ in range(POOL_RESTARTS + 1):
        with _pool(job, min(workers, len(pending))) as pool:
            futures = {pool.submit(_process_chunk, chunk): k for k, (_, chunk) in pending.items()}
            for future in concurrent.futures.as_completed(futures):
                k = futures[future]
                try:
                    outcome = pickle.loads(future.result())
                except concurrent.futures.process.BrokenProcessPool:
                    break  # a worker died: a new pool computes what is left
                except Exception as exc:
                    raise _chunk_error("processes", pending[k][0], exc) from exc
                del pending[k]
                yield outcome
        if not pending:
            return
    # The pool broke every time: what is left runs one item at a time, in order, on one process, so that an item
    # during which the process dies is known, and becomes a Failed entry.
    queue = [(i, item) for k in sorted(pending) for i, item in zip(*pickle.loads(pending[k][1]), strict=True)]
    while queue:
        with _pool(job, 1) as pool:
            futures_in_order = [
                pool.submit(_process_chunk, cloudpickle.dumps(([i], [item]))) for i, item in queue
            ]
            for n, future in enumerate(futures_in_order):
                try:
                    outcome = pickle.loads(future.result())
                except concurrent.futures.process.BrokenProcessPool:
                    yield [(queue[n][0], _died(queue[n][0]))]
                    queue = queue[n + 1 :]
                    break
                except Exception as exc:
                    raise _chunk_error("processes", [queue[n][0]], exc) from exc
                yield outcome
            else:
                queue = []


def _chunk_error(engine: str, indices: Sequence[int], exc: BaseException) -> BaseException:
    """What a chunk that failed as a whole (not one of its items) raises in the caller."""
    if isinstance(exc, RobokitError):
        return exc
    return BatchError(
        f"the {engine} engine failed on items {indices[0]}…{indices[-1]}: {type(exc).__name__}: {exc}"
    )


# -- the dask engine --------------------------------------------------------------------------------------------


def dask_available() -> bool:
    """True when ``dask.distributed`` can be imported (the ``dask`` engine and ``--scheduler``)."""
    return importlib.util.find_spec("distributed") is not None


def _distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise DaskUnavailable(
            f"the dask engine needs dask.distributed, which is not installed: {DASK_INSTALL} "
            "(the serial and processes engines work without it)"
        ) from exc
    return distributed


def worker_pids(client: Any) -> dict[str, int]:
    """The process id of each worker of a ``distributed.Client``'s cluster, by worker address."""
    return {address: int(pid) for address, pid in client.run(os.getpid).items()}


def _end(pids: Iterable[int], timeout: float = 10.0) -> None:
    """End the processes ``pids`` (a cluster's workers, which this process started) that are still running."""
    import psutil

    alive = []
    for pid in set(pids):
        with contextlib.suppress(psutil.NoSuchProcess):
            alive.append(psutil.Process(pid))
    _, alive = psutil.wait_procs(alive, timeout=timeout)
    for proc in alive:
        with contextlib.suppress(psutil.NoSuchProcess):
            proc.kill()
    psutil.wait_procs(alive, timeout=timeout)


@contextlib.contextmanager
def local_cluster(workers: int = 2, *, threads: int = 1) -> Iterator[Any]:
    """A Dask ``LocalCluster`` of ``workers`` worker processes (``threads`` threads each) on 127.0.0.1 (its
    HTTP server, the dashboard's, on a free loopback port), and a ``distributed.Client`` connected to it, which the
    block gets. At the end the client and the
    cluster are closed, and any worker process still running is ended by its id.

    Raises:
        DaskUnavailable: dask.distributed is not installed. InvalidArgument: workers or threads < 1.
    """
    workers = _validate.integer(workers, "workers", minimum=1)
    threads = _validate.integer(threads, "threads", minimum=1)
    distributed = _distributed()
    cluster = distributed.LocalCluster(
        n_workers=workers,
        threads_per_worker=threads,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",  # its HTTP server (health, metrics) on loopback too
        silence_logs=logging.ERROR,
    )
    pids: set[int] = set()
    try:
        client = distributed.Client(cluster)
        try:
            pids.update(worker_pids(client).values())
            yield client
        finally:
            with contextlib.suppress(Exception):
                pids.update(worker_pids(client).values())
            client.close()
    finally:
        cluster.close()
        _end(pids)


def _load_job(job: bytes) -> _Job:
    loaded: _Job = pickle.loads(job)
    return loaded


def _dask(job: bytes, chunks: list[Chunk], client: Any) -> Iterator[list[tuple[int, Any]]]:
    distributed = _distributed()
    shared = client.submit(_load_job, job, pure=False)  # a task, not scattered data: recomputed if lost
    futures = {client.submit(_run_chunk, shared, chunk[1], pure=False): chunk for chunk in chunks}
    running = distributed.as_completed(futures)
    try:
        for future in running:
            indices, payload = futures.pop(future)
            if future.status == "error":
                exc = future.exception()
                if not isinstance(exc, distributed.KilledWorker):
                    raise _chunk_error("dask", indices, exc) from exc
                if len(indices) == 1:  # this item killed every worker that ran it
                    yield [(indices[0], _died(indices[0], f" ({exc})"))]
                    continue
                for i, item in zip(*pickle.loads(payload), strict=True):  # find the item: one per task
                    single = ([i], cloudpickle.dumps(([i], [item])))
                    again = client.submit(_run_chunk, shared, single[1], pure=False)
                    futures[again] = single
                    running.add(again)
                continue
            yield pickle.loads(future.result())
            future.release()
    finally:
        client.cancel([*futures, shared])


@contextlib.contextmanager
def _client(client: Any, workers: int | None) -> Iterator[Any]:
    """The Client to run on: ``client`` itself, one connected to the address ``client``, or a local cluster."""
    distributed = _distributed()
    if client is None:
        with local_cluster(workers or os.cpu_count() or 1) as local:
            yield local
        return
    if isinstance(client, str):
        try:
            connected = distributed.Client(client, timeout="10s")
        except ValueError as exc:  # not an address ('nonsense', a missing port)
            raise InvalidArgument(
                f"client: {client!r} is not a scheduler address (tcp://HOST:PORT): {exc}"
            ) from exc
        except (OSError, TimeoutError) as exc:
            raise BatchError(f"cannot reach the Dask scheduler at {client}: {exc}") from exc
        try:
            yield connected
        finally:
            connected.close()
        return
    if not isinstance(client, distributed.Client):
        raise InvalidArgument(
            f"client: expected a distributed.Client or a scheduler address, received {type(client).__name__}"
        )
    yield client


# -- map --------------------------------------------------------------------------------------------------------


def _takes_rng(fn: Callable[..., Any]) -> bool:
    try:
        parameters = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False
    p = parameters.get("rng")
    return p is not None and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)


def _items(items: Any) -> list[Any]:
    if isinstance(items, (str, bytes, Mapping, set, frozenset)) or not isinstance(items, Iterable):
        raise InvalidArgument(
            "items: expected the items in an order (a list, a tuple, an array's rows, an iterator ...), received "
            f"{type(items).__name__}"
        )
    return list(items)


def _default_chunk(n: int, workers: int) -> int:
    return max(1, min(MAX_CHUNK, math.ceil(n / (CHUNKS_PER_WORKER * workers))))


def _canonical(obj: Any) -> Any:
    """``obj`` as plain values for a digest: a dataclass by its fields (not the caches an object may keep in its
    ``__dict__``), arrays by dtype, shape and bytes, containers element by element."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = dataclasses.fields(obj)
        return (type(obj).__qualname__, tuple((f.name, _canonical(getattr(obj, f.name))) for f in fields))
    if isinstance(obj, np.ndarray):
        return ("ndarray", obj.dtype.str, obj.shape, np.ascontiguousarray(obj).tobytes())
    if isinstance(obj, Mapping):
        return (
            "mapping",
            tuple(sorted(((repr(k), _canonical(v)) for k, v in obj.items()), key=lambda kv: kv[0])),
        )
    if isinstance(obj, (list, tuple)):
        return (type(obj).__name__, tuple(_canonical(v) for v in obj))
    return obj


def _function(fn: Any) -> Any:
    """What identifies ``fn`` for a store beyond its name: its code and constants, defaults, a partial's
    arguments, a callable object's fields (editing a function's body, or another lambda, is another sweep)."""

    def code(c: types.CodeType) -> Any:
        consts = tuple(code(k) if isinstance(k, types.CodeType) else repr(k) for k in c.co_consts)
        return (c.co_code, consts, c.co_names)

    if isinstance(fn, functools.partial):
        return ("partial", _function(fn.func), _canonical(fn.args), _canonical(fn.keywords))
    if isinstance(fn, types.MethodType):
        return ("method", _function(fn.__func__), _canonical(fn.__self__))
    if hasattr(fn, "__code__"):
        return (code(fn.__code__), _canonical(fn.__defaults__), _canonical(fn.__kwdefaults__))
    return (type(fn).__module__, type(fn).__qualname__, _canonical(fn))


def _identity(fn: Callable[..., Any], items: list[Any], job: _Job, robot_key: str) -> dict[str, Any]:
    """What the manifest of a store records of a sweep, by part (a mismatch names the parts that differ)."""

    def digest(content: Any, what: str) -> str:
        try:
            payload = pickle.dumps(_canonical(content), protocol=4)
        except Exception:
            try:
                payload = cloudpickle.dumps(_canonical(content), protocol=4)
            except Exception as exc:
                raise InvalidArgument(f"store: the {what} of a stored sweep must pickle: {exc}") from exc
        return hashlib.sha256(payload).hexdigest()

    s = job.seeds
    name = getattr(fn, "__qualname__", type(fn).__name__)
    return {
        "function": f"{getattr(fn, '__module__', '?')}.{name}",
        "function digest": digest(_function(fn), "function"),
        "items digest": digest(items, "items"),
        "arguments digest": digest(dict(job.kwargs), "arguments"),
        "robot": robot_key,
        "rng": repr((s.entropy, s.spawn_key, s.pool_size, s.first)),
    }


def map(
    fn: Callable[..., Any],
    items: Iterable[Any],
    *,
    robot: Any,
    engine: str = "serial",
    workers: int | None = None,
    client: Any = None,
    rng: Any = 0,
    chunk_size: int | None = None,
    store: str | os.PathLike[str] | None = None,
    resume: bool = True,
    progress: bool | None = None,
    **kwargs: Any,
) -> list[Any]:
    """``[fn(robot, item, **kwargs) for item in items]``, computed by ``engine``, the same on every engine.

    Args:
        fn: any picklable function (a module's, or the caller's own: it is sent by cloudpickle), called as
            ``fn(robot, item, **kwargs)``; when it has a parameter ``rng``, it also gets ``rng=`` the item's own
            ``np.random.Generator``. It should not change the robot's model: a worker keeps its robot for the
            next items.
        items: the items, in order (any iterable but a string, a mapping or a set; each must pickle for the
            processes and dask engines).
        robot: a registry name (``"panda"``), a URDF path, a :class:`~robokit.Robot` (its obstacles, collision
            pairs and friction included), a zero-argument callable returning a Robot, or a
            :class:`~robokit.batch.RobotDescription`; each worker builds it once (:mod:`robokit.batch.robots`
            says what can be sent). The serial engine calls ``fn`` on a Robot given as such.
        engine: ``"serial"``, ``"processes"`` or ``"dask"`` (see the module's docstring).
        workers: processes of the ``processes`` engine, or of the local cluster of the ``dask`` engine (default:
            the number of CPUs); unused by ``"serial"`` and by a given ``client``.
        client: the ``dask`` engine's ``distributed.Client``, or a scheduler address (``"tcp://127.0.0.1:8786"``);
            None starts a local cluster for this call.
        rng: the root of the items' streams: a seed (int ≥ 0), a ``np.random.SeedSequence``, a Generator or None
            (fresh entropy); item i gets ``default_rng(SeedSequence(rng).spawn(len(items))[i])``. A SeedSequence
            or a Generator (its bit generator's SeedSequence: ``default_rng(5)`` gives the streams of ``5``) is
            not advanced: given again, it gives the same streams, as a resume needs; give two sweeps two seeds.
        chunk_size: items per task (default: about 4 chunks per worker, at most :data:`MAX_CHUNK`); the results
            do not depend on it.
        store: a folder to write each finished chunk to (:mod:`robokit.batch.store`); given again with the same
            function, items, robot, seed and arguments, only the missing items are computed (resume).
        resume: False deletes what ``store`` holds (of this sweep or another) and starts again.
        progress: a tqdm bar on stderr (None: when stderr is a terminal).
        kwargs: passed to every call of ``fn``.

    Returns:
        the list of results in the order of ``items``; an item whose call raised gives a
        :class:`~robokit.batch.Failed` in its place (:func:`~robokit.batch.failures` lists them).

    Raises:
        InvalidArgument: an unknown engine, workers < 1, ``fn`` not callable, a ``client`` without the dask
            engine, something that does not pickle for the processes or dask engine — before any worker starts.
        ModelNotFound, ModelFileNotFound: a bad robot name or path. DaskUnavailable: the dask engine without
            dask.distributed. StoreMismatch: ``store`` holds another sweep. RobotMismatch: a worker built
            another robot from the description. BatchError: the engine failed (not an item).
    """
    from tqdm.auto import tqdm

    engine = _validate.choice(engine, ENGINES, "engine")
    if not callable(fn):
        raise InvalidArgument(f"fn: expected a function, received {type(fn).__name__}")
    if workers is not None:
        workers = _validate.integer(workers, "workers", minimum=1)
    if client is not None and engine != "dask":
        raise InvalidArgument(f"client: a Dask client or address is for engine='dask', not {engine!r}")
    if chunk_size is not None:
        chunk_size = _validate.integer(chunk_size, "chunk_size", minimum=1)
    show = sys.stderr.isatty() if progress is None else _validate.flag(progress, "progress")
    work = _items(items)
    n = len(work)
    seeds = ItemSeeds.of(rng)
    if engine == "dask":
        _distributed()  # DaskUnavailable now, before anything is built
    own = robot if engine == "serial" and isinstance(robot, Robot) else None
    # the processes engine runs on this machine, with this Pinocchio: the pickled models build in ~0.1 s where
    # the recipe parses the URDF and its meshes again (0.7 s for the Panda); Dask's workers may be elsewhere
    description = None if own is not None else describe(robot, models=engine == "processes")
    job = _Job(fn, description, seeds, _takes_rng(fn), dict(kwargs))

    payload = b""
    if engine != "serial":
        try:
            payload = cloudpickle.dumps(job)
        except Exception as exc:
            raise InvalidArgument(
                f"fn, robot and kwargs must pickle for the {engine} engine: {type(exc).__name__}: {exc}"
            ) from exc

    results: list[Any] = [None] * n
    writer = None
    if store is not None:
        # the robot's fingerprint, the same whichever way it is sent (a store resumes on any engine)
        if own is not None:
            key = repr(tuple(fingerprint(own).items()))
        else:
            assert description is not None
            key = repr(description.expected) if description.expected else description.key
        writer = Store(store, n, _identity(fn, work, job, key), fresh=not _validate.flag(resume, "resume"))
        for i, value in writer.done.items():
            results[i] = value
    pending = [i for i in range(n) if writer is None or i not in writer.done]
    if not pending:
        return results

    def chunks(size: int) -> list[tuple[list[int], list[Any]]]:
        return [
            (pending[k : k + size], [work[i] for i in pending[k : k + size]])
            for k in range(0, len(pending), size)
        ]

    def packed(size: int) -> list[Chunk]:
        out = []
        for indices, its in chunks(size):
            try:
                out.append((indices, cloudpickle.dumps((indices, its))))
            except Exception as exc:
                raise InvalidArgument(
                    f"items: item {indices[0]}…{indices[-1]} does not pickle for the {engine} engine: {exc}"
                ) from exc
        return out

    bar = tqdm(
        total=n,
        initial=n - len(pending),
        disable=not show,
        unit="item",
        desc=f"{getattr(fn, '__name__', 'fn')} [{engine}]",
        file=sys.stderr,
    )
    try:
        outcomes: Iterable[list[tuple[int, Any]]]
        with contextlib.ExitStack() as stack:
            if engine == "serial":
                target = own if own is not None else instance(description)  # type: ignore[arg-type]
                size = chunk_size or _default_chunk(len(pending), 1)
                outcomes = (_call_chunk(job, target, *chunk) for chunk in chunks(size))
                if writer is not None:  # what is stored is what a worker would send: results that pickle
                    outcomes = (pickle.loads(_pack(outcome)) for outcome in outcomes)
            elif engine == "processes":
                count = workers or os.cpu_count() or 1
                outcomes = _processes(
                    payload, packed(chunk_size or _default_chunk(len(pending), count)), count
                )
            elif client is None:  # the chunks packed (items checked) before the local cluster starts
                count = workers or os.cpu_count() or 1
                local_chunks = packed(chunk_size or _default_chunk(len(pending), count))
                outcomes = _dask(payload, local_chunks, stack.enter_context(_client(None, count)))
            else:
                dask_client = stack.enter_context(_client(client, workers))
                count = sum(dask_client.nthreads().values()) or 1
                outcomes = _dask(
                    payload, packed(chunk_size or _default_chunk(len(pending), count)), dask_client
                )
            for outcome in outcomes:
                for i, value in outcome:
                    results[i] = value
                if writer is not None:
                    writer.write(outcome)
                bar.update(len(outcome))
    finally:
        bar.close()
    return results
