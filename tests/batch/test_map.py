"""Contract tests of ``robokit.batch.map`` (issue 15, written from the issue and the spec): the same results on
every engine whatever the chunking and the number of workers, the item streams of
``np.random.SeedSequence(rng).spawn``, the call ``fn(robot, item, **kwargs)`` with ``rng`` only when ``fn`` has
that parameter, the robot in every form it can be given, failed items as ``batch.Failed`` entries, bad arguments
refused before anything starts, the optional Dask, and the progress bar.

The Dask tests share one LocalCluster of 2 workers on 127.0.0.1 (the ``dask_client`` fixture of conftest)."""

from __future__ import annotations

import functools
import os
import pickle
import sys
import threading
from collections import Counter
from pathlib import Path
from typing import Any

import _tasks
import numpy as np
import pinocchio as pin
import pytest
from _tasks import same

import robokit
from robokit import batch, collision, errors
from robokit.collision import pairs
from robokit.errors import (
    DaskUnavailable,
    InvalidArgument,
    ModelFileNotFound,
    ModelNotFound,
    RobokitError,
    RobotMismatch,
)
from robokit.robot import PANDA_FINGERS

ITEMS = list(range(10))
SEED = 7
MODELS = Path(robokit.__file__).resolve().parent.parent / "models"


@functools.cache
def loaded(name: str) -> robokit.Robot:
    return robokit.load(name)


@functools.cache
def expected_draws(name: str, seed: int, n: int) -> list[np.ndarray]:
    return _tasks.expected_draw_fk(loaded(name), list(range(n)), seed)


def run(engine: str, client: Any, fn: Any, items: Any, **kwargs: Any) -> list[Any]:
    """batch.map on ``engine`` (``client`` is used by the dask engine only)."""
    if engine == "dask":
        kwargs["client"] = client
    return batch.map(fn, items, engine=engine, **kwargs)


@pytest.fixture(params=["serial", "processes", "dask"])
def engine(request: pytest.FixtureRequest) -> tuple[str, Any]:
    """Each engine, with the shared Dask client for "dask"."""
    client = request.getfixturevalue("dask_client") if request.param == "dask" else None
    return request.param, client


# -- 1. the same results on every engine, chunking and number of workers ---------------------------------------


def test_the_module_constants() -> None:
    assert batch.ENGINES == ("serial", "processes", "dask")
    assert batch.DASK_INSTALL == 'pip install "robokit[dask]"'
    assert batch.dask_available() is True  # installed in this venv
    assert issubclass(errors.BatchError, RobokitError) and issubclass(errors.BatchError, RuntimeError)
    assert issubclass(errors.DaskUnavailable, errors.BatchError) and issubclass(
        errors.DaskUnavailable, ImportError
    )
    assert issubclass(errors.RobotMismatch, errors.BatchError)
    assert issubclass(errors.StoreMismatch, errors.BatchError)
    for name in ("DaskUnavailable", "RobotMismatch", "StoreMismatch"):  # batch.StoreMismatch, ... (the spec)
        assert getattr(batch, name) is getattr(errors, name), name


@pytest.mark.parametrize("chunk_size", [None, 1, 3])
def test_serial_gives_the_spawned_streams(chunk_size: int | None) -> None:
    results = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=SEED, chunk_size=chunk_size)
    assert isinstance(results, list)
    assert same(results, expected_draws("planar_3r", SEED, len(ITEMS)))


@pytest.mark.parametrize(("workers", "chunk_size"), [(1, 3), (2, 1), (None, None)])
def test_processes_equal_serial(workers: int | None, chunk_size: int | None) -> None:
    """1 and 2 worker processes (None: os.cpu_count(), 2 here), chunks of 1, 3 and the default."""
    results = batch.map(
        _tasks.draw_fk,
        ITEMS,
        robot="planar_3r",
        engine="processes",
        workers=workers,
        chunk_size=chunk_size,
        rng=SEED,
    )
    assert same(results, expected_draws("planar_3r", SEED, len(ITEMS)))


@pytest.mark.parametrize("chunk_size", [None, 1, 3])
def test_dask_equals_serial(dask_client: Any, chunk_size: int | None) -> None:
    results = batch.map(
        _tasks.draw_fk,
        ITEMS,
        robot="planar_3r",
        engine="dask",
        client=dask_client,
        chunk_size=chunk_size,
        rng=SEED,
    )
    assert same(results, expected_draws("planar_3r", SEED, len(ITEMS)))


def test_dask_by_scheduler_address(dask_client: Any) -> None:
    address = dask_client.scheduler.address
    assert address.startswith("tcp://127.0.0.1:")
    results = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", engine="dask", client=address, rng=SEED)
    assert same(results, expected_draws("planar_3r", SEED, len(ITEMS)))


def test_ik_on_the_panda_is_the_same_on_every_engine(dask_client: Any) -> None:
    """ik.solve from a random start of the item's stream (restarts seeded by it): bitwise the same q on the
    serial, process and Dask engines, and the same as the streams computed here."""
    panda = loaded("panda")
    targets = [np.array([0.45, -0.2 + 0.05 * i, 0.35 + 0.02 * i]) for i in range(8)]
    children = np.random.SeedSequence(3).spawn(len(targets))
    expected = [
        _tasks.ik_random_start(panda, t, rng=np.random.default_rng(c))
        for t, c in zip(targets, children, strict=True)
    ]
    assert sum(r["success"] for r in expected) >= 6  # the task is a real one
    runs = {
        "serial": batch.map(_tasks.ik_random_start, targets, robot="panda", rng=3),
        "processes": batch.map(
            _tasks.ik_random_start, targets, robot="panda", engine="processes", workers=2, chunk_size=3, rng=3
        ),
        "dask": batch.map(
            _tasks.ik_random_start,
            targets,
            robot="panda",
            engine="dask",
            client=dask_client,
            chunk_size=1,
            rng=3,
        ),
    }
    for name, results in runs.items():
        assert same(results, expected), name


def test_rng_forms() -> None:
    """A fresh SeedSequence is the same as its seed; one with a spawn key gives the children of that
    sequence; equal Generators give equal results (on serial and processes); None draws fresh entropy."""
    n = len(ITEMS)
    by_seed = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=SEED)
    assert same(
        batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=np.random.SeedSequence(SEED)), by_seed
    )

    child = np.random.SeedSequence(11).spawn(3)[2]  # spawn_key (2,)
    first = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=child)
    fresh = np.random.SeedSequence(11).spawn(3)[2]
    assert same(first, _tasks.expected_draw_fk(loaded("planar_3r"), ITEMS, fresh))

    g1 = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=np.random.default_rng(5))
    g2 = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=np.random.default_rng(5))
    assert same(g1, g2)
    g3 = batch.map(
        _tasks.draw_fk, ITEMS, robot="planar_3r", engine="processes", workers=1, rng=np.random.default_rng(5)
    )
    assert same(g1, g3)

    n1 = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=None)
    n2 = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=None)
    assert not same(n1, n2)
    # the streams are independent of each other: all n draws differ
    assert len({float(r[-1]) - i for i, r in enumerate(by_seed)}) == n


def test_a_reused_seed_sequence() -> None:
    """The spec is ambiguous here: "item i gets default_rng(root.spawn(len(items))[i])" (spawn advances the
    root: a second sweep with the same object gets new streams) and "computed from (entropy, spawn_key +
    (i,))" (the same streams again). Either way a sweep's streams are spawned children of the root, those of
    the first sweep again or the next ones: never anything else."""
    root = np.random.SeedSequence(21)
    first = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=root)
    second = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=root)
    children = np.random.SeedSequence(21).spawn(2 * len(ITEMS))
    robot = loaded("planar_3r")
    streams = [np.random.default_rng(c) for c in children]
    expected_first = [_tasks.draw_fk(robot, i, rng=g) for i, g in zip(ITEMS, streams, strict=False)]
    expected_next = [
        _tasks.draw_fk(robot, i, rng=g) for i, g in zip(ITEMS, streams[len(ITEMS) :], strict=True)
    ]
    assert same(first, expected_first)
    assert same(second, expected_first) or same(second, expected_next)


def test_the_stream_of_an_item_does_not_depend_on_the_others() -> None:
    """Item i's stream is spawn(n)[i], whatever n: a prefix of the items gives a prefix of the results."""
    full = batch.map(_tasks.draw_fk, ITEMS, robot="planar_3r", rng=SEED)
    head = batch.map(_tasks.draw_fk, ITEMS[:4], robot="planar_3r", rng=SEED)
    assert same(head, full[:4])


# -- 2. the call fn(robot, item, **kwargs), rng only when fn has the parameter ---------------------------------


@pytest.mark.parametrize("engine_name", ["serial", "processes"])
def test_the_call(engine_name: str) -> None:
    """fn(robot, item, **kwargs), plus rng= when fn has an rng parameter (keyword-only or not)."""
    items = ["a", "b", "c"]
    workers = 1 if engine_name == "processes" else None
    results = batch.map(_tasks.no_rng, items, robot="planar_2r", engine=engine_name, workers=workers, extra=1)
    assert results == [{"item": x, "kwargs": ["extra"], "robot": "planar_2r", "nq": 2} for x in items]
    children = np.random.SeedSequence(4).spawn(3)
    draws = [float(np.random.default_rng(c).random()) for c in children]
    keyword = batch.map(
        _tasks.rng_keyword,
        [0, 1, 2],
        robot="planar_2r",
        engine=engine_name,
        workers=workers,
        rng=4,
        offset=10,
    )
    assert keyword == [d + 10 + i for i, d in enumerate(draws)]
    if engine_name == "serial":
        bare = batch.map(_tasks.no_rng, items, robot="planar_2r")
        assert [r["kwargs"] for r in bare] == [[], [], []]  # no rng passed to a fn without an rng parameter
        positional = batch.map(_tasks.rng_positional, [0, 1, 2], robot="planar_2r", rng=4)
        assert positional == [d + i for i, d in enumerate(draws)]


def test_items_of_any_sequence_kind() -> None:
    """A tuple, a range and a numpy array of items (rows: one target each) are sequences of items; no items
    give no results."""
    assert batch.map(_tasks.plain, (1, 2, 3), robot="planar_2r") == [1, 2, 3]
    assert batch.map(_tasks.plain, range(3), robot="planar_2r") == [0, 1, 2]
    rows = np.arange(12.0).reshape(4, 3)
    results = batch.map(_tasks.plain, rows, robot="planar_2r")
    assert len(results) == 4
    assert all(np.array_equal(r, row) for r, row in zip(results, rows, strict=True))
    assert batch.map(_tasks.plain, [], robot="planar_2r") == []
    assert batch.map(_tasks.plain, [], robot="planar_2r", engine="processes", workers=2) == []


# -- 2'. the robot in every form ---------------------------------------------------------------------------------


def test_serial_passes_the_callers_robot_itself() -> None:
    robot = robokit.load("planar_2r")
    assert batch.map(_tasks.robot_identity, [0, 1], robot=robot) == [id(robot), id(robot)]


def test_robot_by_path_factory_and_description() -> None:
    """A URDF path (str or Path), a picklable factory, a RobotDescription: each worker's robot is the one
    the caller would load (the registry name is the robot of the engine-equality tests)."""
    urdf = MODELS / "planar_3r.urdf"
    assert urdf.exists()
    assert batch.describe(urdf).key == batch.describe(str(urdf)).key
    by_path = _tasks.robot_summary(robokit.load(str(urdf)), 0)
    assert (
        batch.map(_tasks.robot_summary, [0, 1], robot=str(urdf), engine="processes", workers=1)
        == [by_path] * 2
    )
    reference = _tasks.robot_summary(loaded("planar_3r"), 0)
    forms: dict[str, Any] = {
        "factory": functools.partial(_tasks.build_robot, "planar_3r"),
        "description": batch.describe("planar_3r"),
    }
    for form, robot in forms.items():
        assert batch.map(_tasks.robot_summary, [0, 1], robot=robot) == [reference] * 2, form
        results = batch.map(_tasks.robot_summary, [0, 1], robot=robot, engine="processes", workers=1)
        assert results == [reference] * 2, form


def test_a_description_is_picklable_and_stable() -> None:
    a = batch.describe("planar_3r")
    b = pickle.loads(pickle.dumps(a))
    assert b.key == a.key and b == a
    assert batch.describe("planar_3r").key == a.key
    assert batch.describe(robokit.load("planar_3r")).key == a.key
    assert batch.describe("planar_2r").key != a.key
    built = batch.build(a)
    assert isinstance(built, robokit.Robot)
    assert _tasks.robot_summary(built, 0) == _tasks.robot_summary(loaded("planar_3r"), 0)


def table_panda() -> tuple[robokit.Robot, list[np.ndarray]]:
    """The Panda with its fingers locked, a table box across its reach, the self-collision pairs dropped but
    those of the hand (so the robot's pairs differ from a fresh load's), and configurations of which some
    collide with the table and some do not."""
    robot = robokit.load("panda", locked_joints=PANDA_FINGERS)
    hand = robokit.kinematics.frame_placement(robot, robot.q0, "panda_hand")
    collision.add_obstacle(
        robot, "table", collision.shapes.box(0.3, 0.3, 0.05), pin.SE3(np.eye(3), hand.translation)
    )
    kept = (
        pairs.filter_pairs(robot, include=["table"]) + pairs.filter_pairs(robot, include=["panda_hand"])[:3]
    )
    pairs.set_collision_pairs(robot, kept)
    rng = np.random.default_rng(1)
    qs = [robot.q0.copy()] + [robot.random_configuration(rng) for _ in range(11)]
    return robot, qs


def test_the_workers_robot_has_the_obstacles_and_the_pairs(dask_client: Any) -> None:
    robot, qs = table_panda()
    expected = [_tasks.collision_state(robot, q) for q in qs]
    assert expected[0][0] is True  # q0 puts the hand in the table
    assert any(not e[0] for e in expected)
    assert expected[0][1] == ["table"]
    fresh = robokit.load("panda", locked_joints=PANDA_FINGERS)
    assert len(expected[0][2]) != len(fresh.collision_model.collisionPairs)
    for engine_name, kwargs in (
        ("serial", {}),
        ("processes", {"workers": 2, "chunk_size": 2}),
        ("dask", {"client": dask_client, "chunk_size": 3}),
    ):
        results = batch.map(_tasks.collision_state, qs, robot=robot, engine=engine_name, **kwargs)
        assert results == expected, engine_name
    # the caller's robot is untouched by describing it
    assert collision.obstacle_names(robot) == ["table"]
    assert _tasks.collision_state(robot, qs[0]) == expected[0]


def test_the_workers_robot_has_the_friction_and_locked_joints() -> None:
    from robokit import contact

    robot = robokit.load("panda", locked_joints=PANDA_FINGERS)
    contact.set_friction(robot, 0.7)
    expected = (0.7, _tasks.robot_summary(robot, 0))
    assert expected[1][1] == 7
    results = batch.map(_tasks.friction_and_summary, [0, 1], robot=robot, engine="processes", workers=1)
    assert results == [expected] * 2


def test_the_robot_is_built_once_per_worker(dask_client: Any, log: str) -> None:
    """A factory that logs its calls: one build per worker process (chunks of one item: many chunks per
    worker), one in this process on serial."""
    factory = functools.partial(_tasks.logged_factory, log)
    items = list(range(8))
    batch.map(_tasks.where, items, robot=factory, chunk_size=1)
    assert len(_tasks.calls(log)) == 1
    runs = {
        "processes": {"engine": "processes", "workers": 2},
        "dask": {"engine": "dask", "client": dask_client},
    }
    for name, kwargs in runs.items():
        before = len(_tasks.calls(log))
        pids = batch.map(_tasks.where, items, robot=factory, chunk_size=1, **kwargs)
        builds = Counter(pid for pid, _ in _tasks.calls(log)[before:])
        assert set(builds) == set(pids), name  # the builds happened where the items ran
        assert all(n == 1 for n in builds.values()), (name, builds)


def test_a_worker_that_builds_another_robot(tmp_path: Path) -> None:
    """A description of a robot whose URDF has changed on disk since (as another machine's files would):
    the worker's rebuilt robot differs, and the sweep raises RobotMismatch rather than run on it."""
    urdf = tmp_path / "arm.urdf"
    text = (MODELS / "planar_2r.urdf").read_text()
    urdf.write_text(text)
    description = batch.describe(robokit.load(str(urdf)))
    assert 'upper="3.14159"' in text
    urdf.write_text(text.replace('upper="3.14159"', 'upper="2.0"', 1))
    with pytest.raises(RobotMismatch):
        batch.map(_tasks.plain, [0, 1], robot=description, engine="processes", workers=1)


def test_a_robot_changed_in_memory_is_sent_as_it_is() -> None:
    """Edited joint limits and a robot built in code: the workers' robot is the caller's, or the sweep says it
    cannot be (RobotMismatch) — never a silently different robot."""
    robot = robokit.load("planar_3r")
    robot.model.upperPositionLimit[:] = 0.25
    chain = robokit.serial_chain(3)
    for r in (robot, chain):
        try:
            results = batch.map(_tasks.limits_of, [0, 1], robot=r, engine="processes", workers=1)
        except RobotMismatch:
            continue
        assert results == [_tasks.limits_of(r, 0)] * 2


# -- 3. failed items ----------------------------------------------------------------------------------------------


def test_a_failed_item_is_an_entry_not_a_crash(engine: tuple[str, Any]) -> None:
    name, client = engine
    items = list(range(8))
    kwargs: dict[str, Any] = {"chunk_size": 2} if name != "serial" else {}
    if name == "processes":
        kwargs["workers"] = 2
    results = run(name, client, _tasks.fail_on, items, robot="planar_2r", rng=SEED, bad=(3, 5), **kwargs)
    assert len(results) == len(items)
    children = np.random.SeedSequence(SEED).spawn(len(items))
    for i, r in enumerate(results):
        if i in (3, 5):
            assert isinstance(r, batch.Failed), (i, r)
        else:
            assert r == float(np.random.default_rng(children[i]).random()), i
    f3, f5 = results[3], results[5]
    assert (f3.index, f3.type, f3.message) == (3, "ItemError", "bad item 3")
    assert (f5.index, f5.type, f5.message) == (5, "InvalidArgument", "bad item 5")
    assert not f3 and not f5
    assert str(f3) == "ItemError: bad item 3"
    assert str(f5) == "InvalidArgument: bad item 5"
    assert isinstance(f3.traceback, str) and "ItemError" in f3.traceback and "fail_on" in f3.traceback
    assert batch.failures(results) == [f3, f5]
    good = batch.succeeded(results)
    assert [r for r in good] == [r for i, r in enumerate(results) if i not in (3, 5)]


def test_failed_is_a_frozen_picklable_dataclass() -> None:
    import dataclasses

    [failed] = batch.map(_tasks.fail_on, [3], robot="planar_2r")
    assert isinstance(failed, batch.Failed)
    assert dataclasses.is_dataclass(batch.Failed)
    with pytest.raises(dataclasses.FrozenInstanceError):
        failed.index = 0  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(failed)) == failed


# -- 6. bad arguments, refused before anything starts -------------------------------------------------------------


def _bad_lock_fn() -> Any:
    return functools.partial(_tasks.plain, lock=threading.Lock())  # callable, and no pickler can send it


BAD_ARGUMENTS: list[tuple[str, dict[str, Any], type[Exception]]] = [
    ("unknown engine", {"engine": "threads"}, InvalidArgument),
    ("engine not a str", {"engine": 3}, InvalidArgument),
    ("workers=0", {"engine": "processes", "workers": 0}, InvalidArgument),
    ("workers<0", {"engine": "processes", "workers": -2}, InvalidArgument),
    ("workers float", {"engine": "processes", "workers": 1.5}, InvalidArgument),
    ("workers bool", {"engine": "processes", "workers": True}, InvalidArgument),
    ("workers=0 dask", {"engine": "dask", "workers": 0}, InvalidArgument),
    ("rng=-1", {"rng": -1}, InvalidArgument),
    ("rng str", {"rng": "a"}, InvalidArgument),
    ("rng float", {"rng": 1.5}, InvalidArgument),
    ("rng bool", {"rng": True}, InvalidArgument),
    ("chunk_size=0", {"chunk_size": 0}, InvalidArgument),
    ("chunk_size str", {"chunk_size": "3"}, InvalidArgument),
    ("progress str", {"progress": "yes"}, InvalidArgument),
    ("client on serial", {"client": "tcp://127.0.0.1:1"}, InvalidArgument),
    ("client not a Client", {"engine": "dask", "client": 3}, InvalidArgument),
    ("unknown robot", {"robot": "no_such_robot"}, ModelNotFound),
    ("missing URDF", {"robot": "/nonexistent/robot.urdf"}, ModelFileNotFound),
    ("robot a number", {"robot": 42}, InvalidArgument),
    ("unknown robot on processes", {"robot": "pandaa", "engine": "processes"}, ModelNotFound),
    ("unknown robot on dask", {"robot": "pandaa", "engine": "dask", "workers": 1}, ModelNotFound),
]


@pytest.mark.parametrize(("case", "kwargs", "error"), BAD_ARGUMENTS, ids=[c[0] for c in BAD_ARGUMENTS])
def test_bad_arguments(
    case: str, kwargs: dict[str, Any], error: type[Exception], log: str, no_process_starts: None
) -> None:
    kwargs = {"robot": "planar_2r", **kwargs}
    with pytest.raises(error):
        batch.map(_tasks.counted, [0, 1, 2], log=log, **kwargs)
    assert _tasks.calls(log) == []


@pytest.mark.parametrize("engine_name", ["serial", "processes", "dask"])
def test_fn_not_callable(engine_name: str, no_process_starts: None) -> None:
    with pytest.raises(InvalidArgument):
        batch.map(3, [0, 1], robot="planar_2r", engine=engine_name, workers=1)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "items", [5, None, {1, 2}, {"a": 1}, "abc"], ids=["int", "None", "set", "dict", "str"]
)
def test_items_not_a_sequence(items: Any, no_process_starts: None) -> None:
    """Not a sequence (an unordered set, a mapping, a number) or a string (a sequence of characters, surely a
    mistake): InvalidArgument."""
    with pytest.raises(InvalidArgument):
        batch.map(_tasks.plain, items, robot="planar_2r")


def test_items_a_generator(no_process_starts: None) -> None:
    """An iterator has an order: its items are taken in that order (a set has none and is refused above)."""
    assert batch.map(_tasks.plain, (i for i in range(3)), robot="planar_2r") == batch.map(
        _tasks.plain, [0, 1, 2], robot="planar_2r"
    )


def test_an_unpicklable_fn_on_processes(no_process_starts: None) -> None:
    with pytest.raises(InvalidArgument):
        batch.map(_bad_lock_fn(), [0, 1], robot="planar_2r", engine="processes", workers=1)


def test_an_unpicklable_robot_factory_on_processes(no_process_starts: None) -> None:
    lock = threading.Lock()
    with pytest.raises(InvalidArgument):
        batch.map(
            _tasks.plain,
            [0, 1],
            robot=functools.partial(_tasks.build_robot, "planar_2r", lock),  # type: ignore[arg-type]
            engine="processes",
            workers=1,
        )


def test_a_lambda_on_processes() -> None:
    """The spec: fn "not picklable for processes" raises InvalidArgument. A lambda is not picklable by
    pickle; if the processes engine sends functions with cloudpickle it runs. Either is the contract; a crash,
    a hang or a BrokenProcessPool is not."""
    try:
        results = batch.map(
            lambda robot, item: item * 2, [1, 2, 3], robot="planar_2r", engine="processes", workers=1
        )
    except InvalidArgument:
        return
    assert results == [2, 4, 6]


def test_the_serial_engine_takes_any_callable() -> None:
    """The serial engine sends nothing: a lambda, a closure, an unpicklable partial all run."""
    offset = 3
    assert batch.map(lambda robot, item: item + offset, [1, 2], robot="planar_2r") == [4, 5]
    assert batch.map(_bad_lock_fn(), [1, 2], robot="planar_2r") == [1, 2]


# -- Dask unavailable ---------------------------------------------------------------------------------------------


def test_without_dask(monkeypatch: pytest.MonkeyPatch) -> None:
    """dask[distributed] not importable (simulated: None in sys.modules): the dask engine and local_cluster
    raise DaskUnavailable (an ImportError saying how to install it), serial and processes still run."""
    for name in ("dask", "distributed", "dask.distributed"):
        monkeypatch.setitem(sys.modules, name, None)
    assert batch.dask_available() is False
    with pytest.raises(DaskUnavailable, match=r'pip install "robokit\[dask\]"') as info:
        batch.map(_tasks.plain, [0, 1], robot="planar_2r", engine="dask", workers=1)
    assert isinstance(info.value, ImportError)
    with pytest.raises(DaskUnavailable):
        batch.map(_tasks.plain, [0, 1], robot="planar_2r", engine="dask", client="tcp://127.0.0.1:8786")
    with pytest.raises(DaskUnavailable), batch.local_cluster(1):
        pass
    assert batch.map(_tasks.plain, [0, 1], robot="planar_2r") == [0, 1]
    assert batch.map(_tasks.plain, [0, 1], robot="planar_2r", engine="processes", workers=1) == [0, 1]


# -- 7. progress --------------------------------------------------------------------------------------------------


def test_progress_bar_on_serial(capfd: pytest.CaptureFixture[str]) -> None:
    batch.map(_tasks.plain, list(range(7)), robot="planar_2r", progress=True)
    err = capfd.readouterr().err
    assert "7/7" in err and "100%" in err, err
    batch.map(_tasks.plain, list(range(7)), robot="planar_2r", progress=False)
    assert capfd.readouterr().err == ""
    batch.map(_tasks.plain, list(range(7)), robot="planar_2r")  # None: stderr is not a terminal under pytest
    assert capfd.readouterr().err == ""


def test_progress_bar_on_processes(capfd: pytest.CaptureFixture[str]) -> None:
    batch.map(_tasks.plain, list(range(6)), robot="planar_2r", engine="processes", workers=1, progress=True)
    err = capfd.readouterr().err
    assert "100%" in err, err


def test_progress_bar_on_dask(dask_client: Any, capfd: pytest.CaptureFixture[str]) -> None:
    batch.map(
        _tasks.plain, list(range(6)), robot="planar_2r", engine="dask", client=dask_client, progress=True
    )
    captured = capfd.readouterr()
    assert "100%" in captured.err + captured.out, captured


def test_a_dask_sweep_stores_and_resumes_elsewhere(dask_client: Any, tmp_path: Path, log: str) -> None:
    """A store written by the Dask engine, one chunk lost, resumed serially: only that chunk's items are
    computed again, and the results are the serial run's."""
    store = tmp_path / "sweep"
    items = list(range(8))
    full = batch.map(
        _tasks.counted,
        items,
        robot="planar_2r",
        engine="dask",
        client=dask_client,
        chunk_size=3,
        rng=SEED,
        store=store,
        log=log,
    )
    assert sorted(int(i) for _, i in _tasks.calls(log)) == items
    ranges = {
        name: tuple(int(k) for k in name[len("chunk-") : -len(".npz")].split("-"))
        for name in os.listdir(store)
        if name.startswith("chunk-")
    }
    assert sorted(ranges.values()) == [(0, 3), (3, 6), (6, 8)], sorted(os.listdir(store))
    [lost] = [name for name, r in ranges.items() if r == (3, 6)]
    (store / lost).unlink()
    before = len(_tasks.calls(log))
    again = batch.map(_tasks.counted, items, robot="planar_2r", rng=SEED, store=store, log=log)
    assert sorted(int(i) for _, i in _tasks.calls(log)[before:]) == [3, 4, 5]
    assert same(again, full)
    assert same(full, batch.map(_tasks.counted, items, robot="planar_2r", rng=SEED))
