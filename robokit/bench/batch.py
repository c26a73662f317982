"""Benchmark topic ``batch``: the throughput of :func:`robokit.batch.map` on its engines, and what it costs.

**Workloads** (:data:`WORKLOADS`), made in code from the run's generator, on the Panda with its fingers locked
(``robokit.load("panda", locked_joints=PANDA_FINGERS)``, the 7-DoF arm):

- ``ik`` (§4.1): :data:`N_TARGETS` targets M* = K(q*) of frame ``panda_hand``, the forward kinematics of
  configurations q* uniform within the limits (so that every target is reachable), sent as 4 × 4 matrices;
  the task :func:`solve_target` calls :func:`robokit.ik.solve` from ``q0`` with the item's own generator
  (``rng``, which :func:`robokit.batch.map` passes) and returns the record ``{success, q, iterations,
  restarts, reason}``. The compiled core solves one in about 0.2 ms: a sub-millisecond item.
- ``ik_python`` (§4.1): the same targets solved by the Python loop (``IKOptions(backend="python")``, about
  1.7 ms per target): the same algorithm, items about nine times heavier.
- ``collision`` (§6.2): :data:`N_CONFIGURATIONS` configurations uniform within the limits, around two
  obstacles (:data:`OBSTACLES`, a table and a pillar, so that :func:`robokit.batch.describe` carries obstacles
  to the workers); the task is :func:`robokit.collision.in_collision` itself, about 80 µs per q.
- ``collision_chunking``: the first :data:`N_CHUNKING` of those configurations, on the engines of
  :data:`CHUNK_ENGINES` at their default chunk size and at each size of :data:`CHUNK_SIZES` (items per task):
  how the chunking decides whether an engine helps. (10⁴ rather than 10⁵: at 10 items per task the dask
  engine needs over 2 minutes for 10⁵ here.)

**Engines** (:data:`ENGINES`): ``serial`` (this process, on the caller's Robot object), ``processes`` with 1
and 2 workers (the engine's own pool of spawned processes, started by each call: its start-up, the imports
and the workers' rebuilding of the robot are inside the timed call, as a user pays them), ``dask`` with 1 and
2 workers: one ``LocalCluster`` per worker count (:func:`robokit.batch.local_cluster`: worker processes of one
thread each, bound to 127.0.0.1), started once before the timed calls and closed at the end by this
benchmark. Its start-up (``cluster_start_s``) and the first call on it (``first_map_s``, untimed: the workers
import robokit and build the robot, which they keep for the next calls) are reported apart, not in the
throughput. Beside them, ``loop``: the bare list comprehension in this process, with the item streams of the
spec (``default_rng(SeedSequence(seed).spawn(n)[i])``): what the serial engine itself costs.

**Timing.** Three phases: the engines without a cluster, then the dask cluster of 1 worker, then the one of
2 (one cluster at a time: an idle cluster beside a busy one halved the busy one's throughput here). In each
phase, :data:`ROUNDS` rounds per workload (``--quick``: :data:`QUICK_ROUNDS`); in a round the serial engine
and every configuration of the phase (engine × workers × chunk size) run the whole workload once, in an order
shuffled per round (seeded; the serial engine first in the very first round: its results are the reference),
each call timed alone with ``perf_counter`` around :func:`robokit.batch.map` (garbage collected before). Per
configuration with ``w`` workers (loop: w = 1) and n items, T its median wall time [s] over rounds and T_s the
serial engine's median over the same rounds (``serial_times``):

- ``items_per_s`` = n / T;
- ``speedup`` = the median over rounds of T_s / T in the same round (paired: a slow phase of the machine hits
  both), ``efficiency`` = speedup / w;
- ``overhead_per_item_s`` = (w · T − T_s) / n: the CPU time lost per item against the serial loop when the w
  workers are held for the whole call (process start-up, pickling, scheduling, transfers, the workers'
  robot, and idle workers). 0 for a perfect engine; T_s / n, the item's own time, means each item costs twice.

**Agreement.** Every configuration's results are compared with the serial engine's first run, item by item
(``results_equal``, ``mismatches``, ``first_difference``; ``max_error``: the largest |Δq| of IK, the fraction
of differing booleans of collision): the same success, reason, iterations and bitwise the same q for IK, the
same booleans for collision; every later serial round too. Engines that disagree are printed in capitals.

Without dask (``dask_available()`` false) the dask rows are records with ``skipped`` naming the missing
package and ``pip install "robokit[dask]"``; the rest runs. At the end the benchmark checks that every worker
process of its clusters (by pid) and every child process it started has ended (``processes_ended``; the
resource tracker of :mod:`multiprocessing`, which ends with this process, is named apart).
"""

from __future__ import annotations

import gc
import importlib.util
import math
import os
import random
import statistics
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from robokit.bench import Case

__all__ = [
    "CHUNK_ENGINES",
    "CHUNK_SIZES",
    "ENGINES",
    "FRAME",
    "N_CHUNKING",
    "N_CONFIGURATIONS",
    "N_TARGETS",
    "OBSTACLES",
    "QUICK_CHUNKING",
    "QUICK_CHUNK_ENGINES",
    "QUICK_CHUNK_SIZES",
    "QUICK_CONFIGURATIONS",
    "QUICK_ROUNDS",
    "QUICK_TARGETS",
    "QUICK_WORKLOADS",
    "ROUNDS",
    "WORKERS",
    "WORKLOADS",
    "Config",
    "cases",
    "same_result",
    "solve_target",
    "summary",
]

TOPIC = "batch"
#: The workloads, in display order, and the section of the notes of each; ``--quick`` runs three.
WORKLOADS = {"ik": "4.1", "ik_python": "4.1", "collision": "6.2", "collision_chunking": "6.2"}
QUICK_WORKLOADS = ("ik", "collision", "collision_chunking")
#: IK targets (``ik``, ``ik_python``) and collision configurations, full run and ``--quick``.
N_TARGETS = 1000
QUICK_TARGETS = 40
N_CONFIGURATIONS = 100_000
QUICK_CONFIGURATIONS = 2000
#: Configurations of the chunking sweep (the first ones of ``collision``), full run and ``--quick``.
N_CHUNKING = 10_000
QUICK_CHUNKING = 1000
#: Timed rounds per workload, full run (a call of 10⁵ collision checks lasts 10 to 30 s: one round; the
#: chunking sweep's calls at 10 items per task as long) and ``--quick``.
ROUNDS = {"ik": 3, "ik_python": 3, "collision": 2, "collision_chunking": 1}
QUICK_ROUNDS = 1
#: Worker counts of the parallel engines.
WORKERS = (1, 2)
ENGINES = ("serial", "processes", "dask")
#: Chunk sizes (items per task) of the chunking sweep (besides the engine's default).
CHUNK_SIZES = (10, 100, 1000, 10_000)
QUICK_CHUNK_SIZES = (10,)
#: The engines and worker count of the chunking sweep, full run and ``--quick``.
CHUNK_ENGINES = (("dask", 2), ("processes", 2))
QUICK_CHUNK_ENGINES = (("dask", 2),)
#: The IK frame.
FRAME = "panda_hand"
#: The obstacles of ``collision``: name → (shape kind, its sizes [m], position of its centre in the world [m]).
OBSTACLES: dict[str, tuple[str, tuple[float, ...], tuple[float, float, float]]] = {
    "table": ("box", (0.8, 1.2, 0.05), (0.5, 0.0, 0.2)),
    "pillar": ("cylinder", (0.1, 1.0), (0.0, 0.5, 0.5)),
}

_find_spec = importlib.util.find_spec

#: What this run skipped, one line each (:func:`summary` prints them).
_skipped: list[str] = []


# -- the tasks (module level: the workers import them by name) -------------------------------------------------


def solve_target(
    robot: Any, target: np.ndarray, *, rng: np.random.Generator, backend: str = "auto"
) -> dict[str, Any]:
    """The ``ik`` task: :func:`robokit.ik.solve` of the 4 × 4 ``target`` of :data:`FRAME` from ``robot.q0``, its
    restarts drawn from the item's ``rng``; the record ``{success, q, iterations, restarts, reason}`` (not the
    IKResult: its ``time_s`` differs from run to run, and the record is what a sweep stores)."""
    from robokit import ik

    options = None if backend == "auto" else ik.IKOptions(backend=backend)
    r = ik.solve(robot, target, FRAME, rng=rng, options=options)
    return {
        "success": bool(r.success),
        "q": np.asarray(r.q, dtype=float),
        "iterations": int(r.iterations),
        "restarts": int(r.restarts),
        "reason": str(r.reason),
    }


# -- agreement -------------------------------------------------------------------------------------------------


def same_result(a: Any, b: Any) -> bool:
    """Exact equality of two results: records key by key, arrays bitwise (``np.array_equal``), failed entries
    by type and message, anything else by ``==``."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_result(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.shape == b.shape
            and bool(np.array_equal(a, b))
        )
    fa, fb = _failed_key(a), _failed_key(b)
    if fa is not None or fb is not None:
        return fa == fb
    return bool(a == b)


def _failed_key(x: Any) -> tuple[str, str] | None:
    if type(x).__name__ == "Failed" and hasattr(x, "message"):
        return (str(x.type), str(x.message))
    return None


def _compare(results: Sequence[Any], reference: Sequence[Any], workload: str) -> tuple[int, float, str]:
    """(mismatches, max_error, first difference) of ``results`` against the serial ``reference``."""
    if len(results) != len(reference):
        return (
            max(len(results), len(reference)),
            math.inf,
            f"{len(results)} results for {len(reference)} items",
        )
    mismatches, error, first = 0, 0.0, ""
    for i, (a, b) in enumerate(zip(results, reference, strict=True)):
        if same_result(a, b):
            continue
        mismatches += 1
        if not first:
            first = f"item {i}: {_short(a)} vs serial {_short(b)}"
        if workload.startswith("ik") and isinstance(a, dict) and isinstance(b, dict):
            try:
                error = max(error, float(np.max(np.abs(np.asarray(a["q"]) - np.asarray(b["q"])))))
            except (KeyError, ValueError, TypeError):
                error = math.inf
        elif not workload.startswith("ik"):
            error += 1.0 / len(reference)
        else:
            error = math.inf
    return mismatches, error, first


def _short(x: Any) -> str:
    text = repr({k: v for k, v in x.items() if k != "q"}) if isinstance(x, dict) else repr(x)
    return text if len(text) <= 160 else text[:157] + "..."


# -- the workloads ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Workload:
    name: str
    robot: Any  #: the caller's Robot (the serial engine uses it; the others get its description)
    items: list[Any]
    fn: Callable[..., Any]
    kwargs: dict[str, Any]
    seed: int  #: the ``rng`` of every call: the same item streams on every engine
    wants_rng: bool  #: ``fn`` takes the item's ``rng``


def _arm() -> Any:
    from robokit import load
    from robokit.robot import PANDA_FINGERS

    return load("panda", locked_joints=PANDA_FINGERS)


def _uniform(robot: Any, n: int, rng: np.random.Generator) -> np.ndarray:
    model = robot.model
    return rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, size=(n, model.nq))


def _ik_targets(robot: Any, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(FRAME)
    targets = []
    for q in _uniform(robot, n, rng):
        pin.framesForwardKinematics(model, data, q)
        targets.append(data.oMf[fid].homogeneous.copy())
    return targets


def _obstacle_robot() -> Any:
    from robokit import collision

    robot = _arm()
    for name, (kind, sizes, centre) in OBSTACLES.items():
        shape = getattr(collision, kind)(*sizes)
        collision.add_obstacle(robot, name, shape, pin.SE3(np.eye(3), np.array(centre)))
    return robot


def _workloads(quick: bool, rng: np.random.Generator) -> list[Workload]:
    from robokit import collision

    n_targets = QUICK_TARGETS if quick else N_TARGETS
    n_configurations = QUICK_CONFIGURATIONS if quick else N_CONFIGURATIONS
    arm = _arm()
    targets = _ik_targets(arm, n_targets, rng)
    seed = int(rng.integers(2**31))
    robot = _obstacle_robot()
    configurations = list(_uniform(robot, n_configurations, rng))
    n_chunking = QUICK_CHUNKING if quick else N_CHUNKING
    every = [
        Workload("ik", arm, targets, solve_target, {}, seed, True),
        Workload("ik_python", arm, targets, solve_target, {"backend": "python"}, seed, True),
        Workload("collision", robot, configurations, collision.in_collision, {}, seed, False),
        Workload(
            "collision_chunking", robot, configurations[:n_chunking], collision.in_collision, {}, seed, False
        ),
    ]
    return [w for w in every if not quick or w.name in QUICK_WORKLOADS]


# -- configurations and clusters -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Config:
    """One timed configuration: an engine, its workers and the chunk size (``None``: the default)."""

    engine: str
    workers: int
    chunk_size: int | None = None

    @property
    def impl(self) -> str:
        if self.engine in ("serial", "loop"):
            return self.engine
        base = f"{self.engine}/{self.workers}"
        return base if self.chunk_size is None else f"{base}/chunk={self.chunk_size}"


def _configs(workload: str, n: int, quick: bool) -> list[Config]:
    if workload != "collision_chunking":
        return [
            Config("serial", 1),
            Config("loop", 1),
            *(Config(engine, w) for engine in ENGINES[1:] for w in WORKERS),
        ]
    sizes = QUICK_CHUNK_SIZES if quick else CHUNK_SIZES
    out = [Config("serial", 1)]
    for engine, w in QUICK_CHUNK_ENGINES if quick else CHUNK_ENGINES:
        default = _chunk_size(n, Config(engine, w))
        # the default first; a size of the sweep that is the default is that row
        out += [Config(engine, w), *(Config(engine, w, c) for c in sizes if c != default)]
    return out


def _dask_missing() -> str | None:
    """None when the dask engine can run, else why not and how to install it."""
    from robokit import batch

    if batch.dask_available():
        return None
    missing = [p for p in ("dask", "distributed") if _find_spec(p) is None]
    what = f"{' and '.join(missing)} not installed" if missing else "dask.distributed cannot be imported"
    return f"{what}: {batch.DASK_INSTALL}"


@dataclass
class _Cluster:
    workers: int
    client: Any = None
    address: str = ""
    start_s: float = math.nan
    close_s: float = math.nan
    pids: tuple[int, ...] = ()
    error: str = ""
    ended: bool | None = None


def _pid_alive(pid: int) -> bool:
    try:
        import psutil

        return bool(psutil.pid_exists(pid) and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE)
    except ImportError:  # pragma: no cover - psutil comes with distributed
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True
    except Exception:  # the process ended between the two calls
        return False


def _wait_ended(pids: Sequence[int], timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while any(_pid_alive(p) for p in pids):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _children() -> dict[int, str]:
    """This process's child processes (recursively): pid → command line."""
    try:
        import psutil
    except ImportError:  # pragma: no cover - psutil comes with distributed
        return {}
    out = {}
    for p in psutil.Process().children(recursive=True):
        try:
            out[p.pid] = " ".join(p.cmdline())
        except psutil.Error:  # it ended meanwhile
            continue
    return out


def _is_resource_tracker(cmdline: str) -> bool:
    """multiprocessing's resource tracker, which the first spawned process starts and which ends with this
    process (not a worker: it holds no task)."""
    return "multiprocessing.resource_tracker" in cmdline


# -- the run ---------------------------------------------------------------------------------------------------


@dataclass
class _Row:
    config: Config
    times: list[float]
    chunks: int = 1
    mismatches: int = 0
    max_error: float = 0.0
    first_difference: str = ""
    failures: int = 0
    first_map_s: float | None = None
    error: str = ""
    skipped: str = ""
    #: the serial engine's time in each round this row ran in (its speed-up is paired with them)
    paired: list[float] = field(default_factory=list)


def _map(
    workload: Workload, config: Config, clusters: dict[int, _Cluster], items: Sequence[Any] | None = None
) -> list[Any]:
    from robokit import batch

    work = workload.items if items is None else items
    if config.engine == "loop":  # the bare loop, with the streams the engines give (the spec's formula)
        fn, robot, kwargs = workload.fn, workload.robot, workload.kwargs
        if not workload.wants_rng:
            return [fn(robot, item, **kwargs) for item in work]
        streams = np.random.SeedSequence(workload.seed).spawn(len(work))
        return [
            fn(robot, item, rng=np.random.default_rng(s), **kwargs)
            for item, s in zip(work, streams, strict=True)
        ]
    options: dict[str, Any] = {}
    if config.engine != "serial":
        options["workers"] = config.workers
    if config.engine == "dask":
        options["client"] = clusters[config.workers].client
    if config.chunk_size is not None:
        options["chunk_size"] = config.chunk_size
    return batch.map(
        workload.fn,
        work,
        robot=workload.robot,
        engine=config.engine,
        rng=workload.seed,
        progress=False,
        **options,
        **workload.kwargs,
    )


def _chunk_size(n: int, config: Config) -> int:
    """Items per task of a call: the configuration's, or the engine's default for n items on its workers (the
    serial engine runs in chunks too)."""
    if config.chunk_size is not None:
        return config.chunk_size
    if config.engine == "loop":
        return n
    from robokit.batch import engines

    return int(engines._default_chunk(n, config.workers))


def _phase(config: Config) -> int:
    """The phase a configuration runs in: 0 without a cluster, w with the dask cluster of w workers."""
    return config.workers if config.engine == "dask" else 0


def _run_phase(
    workload: Workload,
    rows: dict[str, _Row],
    configs: list[Config],
    clusters: dict[int, _Cluster],
    rounds: int,
    shuffle: random.Random,
    reference: list[list[Any]],
) -> None:
    """``rounds`` rounds of the serial engine and ``configs``, in an order shuffled per round (the serial engine
    first in the very first round: ``reference`` gets its results); each row's times and the serial times of
    the same rounds (``paired``) are appended to ``rows``."""
    from robokit import batch

    serial = Config("serial", 1)
    others = [c for c in configs if not rows[c.impl].skipped and c != serial]
    for _ in range(rounds):
        order = [serial, *shuffle.sample(others, len(others))]
        if reference:  # the reference exists: the serial engine takes its chance in the shuffle
            order = shuffle.sample(order, len(order))
        ran: list[_Row] = []
        t_serial = math.nan
        for c in order:
            row = rows[c.impl]
            if row.error:
                continue
            gc.collect()
            t0 = time.perf_counter()
            try:
                results = _map(workload, c, clusters)
            except Exception as exc:
                row.error = f"{type(exc).__name__}: {exc}"
                continue
            dt = time.perf_counter() - t0
            row.times.append(dt)
            if c == serial:
                t_serial = dt
            else:
                ran.append(row)
            if not reference:
                reference.append(results)
            mismatches, error, first = _compare(results, reference[0], workload.name)
            row.mismatches = max(row.mismatches, mismatches)
            row.max_error = max(row.max_error, error)
            row.first_difference = row.first_difference or first
            row.failures = max(row.failures, len(batch.failures(results)))
            del results
        rows[serial.impl].paired.append(t_serial)
        for row in ran:
            row.paired.append(t_serial)


def _warm_up(workload: Workload, rows: dict[str, _Row], w: int, clusters: dict[int, _Cluster]) -> None:
    """The first call on the cluster of ``w`` workers with this robot (the workers import robokit, build the
    robot and keep it): a few items, untimed in the throughput, its time reported as ``first_map_s``."""
    t0 = time.perf_counter()
    error = ""
    try:
        _map(workload, Config("dask", w), clusters, workload.items[: 4 * w])
    except Exception as exc:
        error = f"{type(exc).__name__}: {exc}"
    dt = time.perf_counter() - t0
    for row in rows.values():
        if row.config.engine == "dask" and row.config.workers == w:
            row.first_map_s = dt
            row.error = row.error or error


def _start_cluster(stack: ExitStack, w: int, reason: str | None) -> _Cluster:
    """The dask cluster of ``w`` workers (:func:`robokit.batch.local_cluster`), timed, closed by ``stack``."""
    from robokit import batch

    cluster = _Cluster(w)
    if reason is not None:
        cluster.error = reason
        return cluster
    t0 = time.perf_counter()
    try:
        cm = batch.local_cluster(workers=w, threads=1)
        client = cm.__enter__()
    except Exception as exc:
        cluster.error = f"LocalCluster of {w} workers failed: {type(exc).__name__}: {exc}"
        return cluster
    cluster.client = client
    cluster.start_s = time.perf_counter() - t0
    cluster.address = str(getattr(client.scheduler, "address", ""))
    cluster.pids = tuple(int(p) for p in batch.worker_pids(client).values())

    def close() -> None:
        t0 = time.perf_counter()
        try:
            cm.__exit__(None, None, None)
        finally:
            cluster.close_s = time.perf_counter() - t0
            cluster.ended = _wait_ended(cluster.pids)
            cluster.client = None

    stack.callback(close)
    return cluster


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    """Run every workload on every configuration (see the module docstring), then yield one :class:`Case`
    per workload, whose ``fields`` hold one record per configuration, and one for the clusters.

    Three phases, each with the serial engine beside: the engines without a cluster, then the dask cluster of
    1 worker, then the one of 2 — one cluster at a time (an idle cluster beside a busy one was measured to
    halve the busy one's throughput on this 2-core machine)."""
    _skipped.clear()
    shuffle = random.Random(int(rng.integers(2**32)))
    workloads = _workloads(quick, rng)
    children_before = _children()
    reason = _dask_missing()
    if reason is not None:
        _skipped.append(f"dask rows skipped ({reason})")
    results: dict[str, dict[str, _Row]] = {}
    configs: dict[str, list[Config]] = {}
    for workload in workloads:
        n = len(workload.items)
        configs[workload.name] = _configs(workload.name, n, quick)
        results[workload.name] = {
            c.impl: _Row(c, [], -(-n // _chunk_size(n, c))) for c in configs[workload.name]
        }
    references: dict[str, list[list[Any]]] = {w.name: [] for w in workloads}
    clusters: dict[int, _Cluster] = {}
    for phase in (0, *WORKERS):
        with ExitStack() as stack:
            if phase:
                clusters[phase] = cluster = _start_cluster(stack, phase, reason)
            for workload in workloads:
                rows = results[workload.name]
                mine = [c for c in configs[workload.name] if c.engine != "serial" and _phase(c) == phase]
                if not mine:
                    continue
                if phase:
                    if cluster.client is None:
                        for c in mine:
                            rows[c.impl].skipped = cluster.error
                        continue
                    _warm_up(workload, rows, phase, clusters)
                rounds = QUICK_ROUNDS if quick else ROUNDS[workload.name]
                _run_phase(workload, rows, mine, clusters, rounds, shuffle, references[workload.name])
    # every process this run started has ended: the clusters' workers by pid, and any child left over
    deadline = time.monotonic() + 10.0
    new = {p: cmd for p, cmd in _children().items() if p not in children_before}
    trackers = sorted(p for p, cmd in new.items() if _is_resource_tracker(cmd))
    leftover = {p for p in new if p not in trackers}
    while leftover and time.monotonic() < deadline:
        time.sleep(0.05)
        leftover = {p for p in leftover if _pid_alive(p)}
    for workload in workloads:
        yield _case(workload, results[workload.name], clusters)
    yield _cluster_case(clusters, sorted(leftover), trackers)


def _case(workload: Workload, rows: dict[str, _Row], clusters: dict[int, _Cluster]) -> Case:
    from robokit import batch

    n = len(workload.items)
    serial = rows["serial"]
    t_serial = statistics.median(serial.times) if serial.times else math.nan
    desc = batch.describe(workload.robot)
    fields: dict[str, dict[str, object]] = {}
    metrics: dict[str, dict[str, float]] = {}
    for impl, row in rows.items():
        c = row.config
        f: dict[str, object] = {
            "engine": c.engine,
            "workers": c.workers,
            "chunk_size": _chunk_size(n, c),
            "default_chunk_size": c.chunk_size is None,
            "chunks": row.chunks,
            "items": n,
            "rounds": len(row.times),
            "calls_per_round": 1,
            "times": list(row.times),
            "robot_description": {
                "kind": desc.kind,
                "key": desc.key,
                "obstacles": [o.name for o in desc.obstacles],
            },
        }
        if row.skipped or (row.error and not row.times):
            f.update(
                median_s=None,
                results_equal=None,
                skipped=row.skipped or None,
                error=row.error or None,
                max_error=None,
            )
            fields[impl] = f
            continue
        t = statistics.median(row.times)
        if c.engine == "serial":
            speedup, overhead = 1.0, 0.0
        else:  # against the serial engine's time in the same rounds (the same phase of the machine)
            pairs = [(s, e) for s, e in zip(row.paired, row.times, strict=True) if e > 0 and math.isfinite(s)]
            speedup = statistics.median(s / e for s, e in pairs) if pairs else math.nan
            t_paired = statistics.median(s for s, _ in pairs) if pairs else math.nan
            overhead = (c.workers * t - t_paired) / n
            f["serial_times"] = [s for s, _ in pairs]
        equal = row.mismatches == 0 and not row.error
        f.update(
            median_s=t,
            items_per_s=n / t,
            speedup=speedup,
            efficiency=speedup / c.workers,
            overhead_per_item_s=overhead,
            ratio_to_baseline=1.0 / speedup if speedup > 0 else None,
            results_equal=equal,
            mismatches=row.mismatches,
            failures=row.failures,
            max_error=row.max_error,
        )
        if row.first_difference:
            f["first_difference"] = row.first_difference
        if row.error:
            f["error"] = row.error
        if c.engine == "dask":
            cl = clusters[c.workers]
            f.update(cluster_start_s=cl.start_s, first_map_s=row.first_map_s, scheduler=cl.address)
        fields[impl] = f
        metrics[impl] = {
            "items_per_s": n / t,
            "speedup": speedup,
            "efficiency": speedup / c.workers,
            "overhead_us_per_item": overhead * 1e6,
        }
    per_item = t_serial / n * 1e6 if math.isfinite(t_serial) else math.nan
    return Case(
        topic=TOPIC,
        name=workload.name,
        section=WORKLOADS[workload.name],
        robot="panda",
        impls={},
        baseline="serial",
        metrics=metrics,
        fields=fields,
        note=f"{n} items, {per_item:.4g} µs each serially; batch.map wall times, speed-up vs the serial engine",
    )


def _cluster_case(clusters: dict[int, _Cluster], leftover: list[int], trackers: list[int]) -> Case:
    fields: dict[str, dict[str, object]] = {}
    for w, cl in clusters.items():
        fields[f"dask/{w}"] = {
            "engine": "dask",
            "workers": w,
            "median_s": None if math.isnan(cl.start_s) else cl.start_s,
            "cluster_start_s": None if math.isnan(cl.start_s) else cl.start_s,
            "cluster_close_s": None if math.isnan(cl.close_s) else cl.close_s,
            "scheduler": cl.address,
            "localhost": cl.address.startswith("tcp://127.0.0.1:") if cl.address else None,
            "worker_pids": list(cl.pids),
            "processes_ended": cl.ended if cl.pids else None,
            "skipped": cl.error or None,
            "rounds": 1,
            "calls_per_round": 1,
        }
    fields["children"] = {
        "leftover_children": leftover,
        "resource_tracker": trackers,
        "processes_ended": not leftover,
        "median_s": None,
    }
    return Case(
        topic=TOPIC,
        name="dask_cluster",
        section="",
        robot="",
        impls={},
        baseline="dask/1",
        fields=fields,
        note="LocalCluster start-up (batch.local_cluster) and close; not in the throughput",
    )


# -- the summary -----------------------------------------------------------------------------------------------


def _num(x: object, spec: str, scale: float = 1.0) -> str:
    width = int(spec.split(".")[0] or 1)
    if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x)):
        return format(float(x) * scale, spec)
    return f"{'—':>{width}}"


def summary(records: list[dict[str, object]]) -> str:
    """The throughput table per workload (wall time, items/s, speed-up, efficiency, per-item overhead, results
    equal to the serial ones), the clusters' start-up, the verdict on chunking, then any disagreement in
    capitals and what was skipped."""
    lines = [
        f"batch: batch.map wall time per call (median of rounds), on {os.cpu_count()} CPUs; speed-up = "
        "serial / engine (median of per-round ratios), efficiency = speed-up / workers, overhead = "
        "(workers · T − T_serial) / n, the CPU time lost per item; equal = every result is the serial one"
    ]
    by: dict[str, list[dict[str, object]]] = {}
    for r in records:
        by.setdefault(str(r["name"]), []).append(r)
    disagree: list[str] = []
    for name, rows in by.items():
        if name == "dask_cluster":
            continue
        n = rows[0].get("items")
        serial = next((r for r in rows if r["impl"] == "serial"), {})
        per_item = (
            float(serial["median_s"]) / int(n) * 1e6  # type: ignore[arg-type]
            if isinstance(serial.get("median_s"), float) and isinstance(n, int)
            else math.nan
        )
        lines.append(f"  {name} ({n} items, {_num(per_item, '.1f')} µs per item serially)")
        lines.append(
            f"    {'engine':<26} {'chunks':>6} {'wall s':>8} {'items/s':>10} {'speed-up':>8} "
            f"{'effic.':>6} {'overhead µs/item':>16}  equal"
        )
        for r in rows:
            if r.get("median_s") is None:
                why = r.get("skipped") or r.get("error") or "not run"
                lines.append(f"    {r['impl']!s:<26} skipped: {why}")
                continue
            equal = r.get("results_equal")
            if equal is False:
                disagree.append(
                    f"{name} {r['impl']}: {r.get('mismatches')} results differ ({r.get('first_difference', '')})"
                )
            lines.append(
                f"    {r['impl']!s:<26} {_num(r.get('chunks'), '6.0f')} {_num(r['median_s'], '8.3f')} "
                f"{_num(r.get('items_per_s'), '10.0f')} {_num(r.get('speedup'), '8.2f')} "
                f"{_num(r.get('efficiency'), '6.2f')} {_num(r.get('overhead_per_item_s'), '16.1f', 1e6)}  "
                f"{'yes' if equal else 'NO'}"
            )
    for r in by.get("dask_cluster", []):
        if r["impl"] == "children":
            if r.get("leftover_children"):
                lines.append(f"  CHILD PROCESSES LEFT RUNNING: {r['leftover_children']}")
            else:
                tracker = r.get("resource_tracker")
                lines.append(
                    "  every process the run started has ended"
                    + (
                        f" (but multiprocessing's resource tracker {tracker}, which ends with this process)"
                        if tracker
                        else ""
                    )
                )
            continue
        if r.get("skipped"):
            lines.append(f"  {r['impl']}: {r['skipped']}")
            continue
        first = [
            f"{x['name']} {_num(x.get('first_map_s'), '.2f')} s"
            for rows in by.values()
            for x in rows
            if x.get("impl") == r["impl"] and x.get("first_map_s") is not None
        ]
        lines.append(
            f"  {r['impl']} LocalCluster on {r.get('scheduler')}: start-up {_num(r.get('cluster_start_s'), '.2f')} s, "
            f"close {_num(r.get('cluster_close_s'), '.2f')} s, worker processes {r.get('worker_pids')} "
            f"{'ended' if r.get('processes_ended') else 'NOT ENDED'}; first call (imports, robot built): "
            + (", ".join(first) or "—")
        )
    chunk_lines = _chunk_verdict(by.get("collision_chunking", []))
    lines += chunk_lines
    if disagree:
        lines.append("  ENGINES DISAGREE WITH THE SERIAL RUN:")
        lines += [f"    {d}" for d in disagree]
    elif any(r.get("results_equal") for rows in by.values() for r in rows):
        lines.append(
            "  every engine's results equal the serial results (IK: success, q bitwise, iterations; collision: booleans)"
        )
    lines += [f"  {s}" for s in _skipped]
    return "\n".join(lines)


def _chunk_verdict(rows: list[dict[str, object]]) -> list[str]:
    """One line per chunking engine: its speed-up at each chunk size (its default row included), and the best."""
    out = []
    for engine, w in CHUNK_ENGINES:
        prefix = f"{engine}/{w}"
        sweep = sorted(
            (int(r["chunk_size"]), bool(r.get("default_chunk_size")), float(r["speedup"]))  # type: ignore[call-overload,arg-type]
            for r in rows
            if (r["impl"] == prefix or str(r["impl"]).startswith(prefix + "/"))
            and isinstance(r.get("speedup"), float)
        )
        if len(sweep) < 2:
            continue

        def label(size: int, default: bool) -> str:
            return f"{size} (default)" if default else str(size)

        text = ", ".join(f"{label(c, d)}: {s:.2f}×" for c, d, s in sweep)
        best = max(sweep, key=lambda cds: cds[2])
        out.append(
            f"  chunking, {rows[0].get('items')} collision checks on {prefix}: speed-up by chunk size {text}; "
            f"best {label(best[0], best[1])}"
        )
    return out
