"""Contract tests of the store of ``robokit.batch.map`` (issue 15, from the issue and the spec): each finished
chunk is written at once as ``chunk-<start>-<stop>.npz`` beside ``manifest.json``, and nothing else is left in
the folder; a sweep interrupted or with chunks lost resumes computing only the missing items (counted through a
call log, see ``_tasks``) and gives the results of an uninterrupted run; another sweep into the same folder
raises StoreMismatch; ``batch.read`` returns the results; records are columns that ``np.load`` reads without
pickle."""

from __future__ import annotations

import json
import os
import re
from collections import Counter
from pathlib import Path
from typing import Any

import _tasks
import numpy as np
import pytest
from _tasks import same

from robokit import batch
from robokit.errors import RobokitError, StoreMismatch

SEED = 7
N = 10
CHUNK = re.compile(r"^chunk-(\d+)-(\d+)\.npz$")


def reference(fn: Any = _tasks.counted, n: int = N, **kwargs: Any) -> list[Any]:
    """The results of an uninterrupted run without a store."""
    return batch.map(fn, list(range(n)), robot="planar_2r", rng=SEED, **kwargs)


def chunks(store: Path) -> dict[str, tuple[int, int]]:
    """The chunk files of ``store`` and their item ranges; fails on any other file but the manifest (a temporary
    file left behind, a half-written chunk)."""
    out = {}
    for name in sorted(os.listdir(store)):
        if name == "manifest.json":
            continue
        m = CHUNK.match(name)
        assert m, f"unexpected file in the store: {name!r} (every file: {sorted(os.listdir(store))})"
        out[name] = (int(m.group(1)), int(m.group(2)))
    return out


def covered(store: Path) -> set[int]:
    """The items the chunk files hold; fails if two chunks overlap."""
    items: list[int] = []
    for start, stop in chunks(store).values():
        assert 0 <= start < stop
        items.extend(range(start, stop))
    assert len(items) == len(set(items)), f"overlapping chunks: {chunks(store)}"
    return set(items)


def called(log: str) -> list[int]:
    return [int(item) for _, item in _tasks.calls(log)]


def test_a_run_writes_chunks_and_a_manifest(tmp_path: Path, log: str) -> None:
    store = tmp_path / "sweep"  # not there yet: created
    results = batch.map(
        _tasks.counted, list(range(N)), robot="planar_2r", rng=SEED, chunk_size=3, store=store, log=log
    )
    assert same(results, reference(log=None))
    assert sorted(called(log)) == list(range(N))
    assert (store / "manifest.json").is_file()
    json.loads((store / "manifest.json").read_text())
    assert sorted(chunks(store).values()) == [(0, 3), (3, 6), (6, 9), (9, 10)]
    assert covered(store) == set(range(N))
    assert same(batch.read(store), results)
    assert same(batch.read(str(store)), results)


def test_a_complete_store_is_read_not_recomputed(tmp_path: Path, log: str) -> None:
    store = str(tmp_path / "sweep")
    first = batch.map(_tasks.counted, list(range(N)), robot="planar_2r", rng=SEED, store=store, log=log)
    n_calls = len(called(log))
    assert n_calls == N
    again = batch.map(_tasks.counted, list(range(N)), robot="planar_2r", rng=SEED, store=store, log=log)
    assert len(called(log)) == n_calls  # nothing computed again
    assert same(again, first)
    chunks(Path(store))


def test_an_interrupted_sweep_resumes(tmp_path: Path, log: str) -> None:
    """Items ≥ 5 raise KeyboardInterrupt (chunks of 2): the sweep stops, what was finished is on disk, nothing
    half-written; the resumed sweep computes exactly the items not on disk, once each, and gives the results
    of an uninterrupted run."""
    store = tmp_path / "sweep"
    stop = tmp_path / "stop"
    stop.write_text("5")
    kwargs: dict[str, Any] = {"robot": "planar_2r", "rng": SEED, "chunk_size": 2, "store": store}
    with pytest.raises(KeyboardInterrupt):
        batch.map(_tasks.counted, list(range(N)), log=log, stop=str(stop), **kwargs)
    on_disk = covered(store)
    assert on_disk == {0, 1, 2, 3}, chunks(store)  # the chunks (0, 2) and (2, 4) were finished
    assert batch.read(store, partial=True) == [*reference(n=4, log=None), None, None, None, None, None, None]
    with pytest.raises(RobokitError):
        batch.read(store)  # incomplete
    first_calls = called(log)
    stop.unlink()
    results = batch.map(_tasks.counted, list(range(N)), log=log, stop=str(stop), **kwargs)
    resumed = called(log)[len(first_calls) :]
    assert sorted(resumed) == sorted(set(range(N)) - on_disk), resumed
    assert same(results, reference(log=None))
    assert covered(store) == set(range(N))
    assert same(batch.read(store), results)


@pytest.mark.parametrize(
    ("first", "second"),
    [
        ({"engine": "processes", "workers": 2, "chunk_size": 3}, {"chunk_size": 3}),
        ({"chunk_size": 4}, {"engine": "processes", "workers": 1}),
    ],
    ids=["processes-then-serial", "serial-then-processes-other-chunks"],
)
def test_lost_chunks_are_recomputed_and_only_them(
    tmp_path: Path, log: str, first: dict[str, Any], second: dict[str, Any]
) -> None:
    """Two chunk files removed after a complete run: the second run computes only their items, on any engine
    and chunk size (the store's key is fn, items, robot, rng and kwargs)."""
    store = tmp_path / "sweep"
    items = list(range(N))
    full = batch.map(_tasks.counted, items, robot="planar_2r", rng=SEED, store=store, log=log, **first)
    names = sorted(chunks(store), key=lambda name: chunks(store)[name])
    lost = set()
    for name in (names[0], names[-1]):
        start, stop = chunks(store)[name]
        lost |= set(range(start, stop))
        (store / name).unlink()
    before = len(called(log))
    again = batch.map(_tasks.counted, items, robot="planar_2r", rng=SEED, store=store, log=log, **second)
    assert Counter(called(log)[before:]) == Counter(lost)
    assert same(again, full)
    assert same(again, reference(log=None))
    assert covered(store) == set(items)


def test_another_sweep_into_the_same_folder(tmp_path: Path, log: str) -> None:
    store = tmp_path / "sweep"
    items = list(range(N))
    batch.map(_tasks.counted, items, robot="planar_2r", rng=SEED, store=store, log=log)
    files = {name: (store / name).read_bytes() for name in os.listdir(store)}
    before = len(called(log))
    others: dict[str, tuple[Any, list[int], dict[str, Any]]] = {
        "rng": (_tasks.counted, items, {"robot": "planar_2r", "rng": SEED + 1, "log": log}),
        "items": (_tasks.counted, list(range(N + 1)), {"robot": "planar_2r", "rng": SEED, "log": log}),
        "items' values": (
            _tasks.counted,
            [i + 1 for i in items],
            {"robot": "planar_2r", "rng": SEED, "log": log},
        ),
        "fn": (_tasks.rng_keyword, items, {"robot": "planar_2r", "rng": SEED}),
        "kwargs": (_tasks.counted, items, {"robot": "planar_2r", "rng": SEED, "log": log + ".other"}),
        "robot": (_tasks.counted, items, {"robot": "planar_3r", "rng": SEED, "log": log}),
    }
    for what, (fn, its, kwargs) in others.items():
        with pytest.raises(StoreMismatch):
            batch.map(fn, its, store=store, **kwargs)
        assert len(called(log)) == before, f"another {what}: computed before refusing"
    assert {name: (store / name).read_bytes() for name in os.listdir(store)} == files  # untouched


def test_records_are_columns(tmp_path: Path, log: str) -> None:
    """Dict results of str → bool/int/float/str/numpy scalar/ndarray are written as columns: every member of
    every chunk loads without pickle, each key names a column, and batch.read gives the records back."""
    store = tmp_path / "sweep"
    results = batch.map(
        _tasks.counted_record, list(range(7)), robot="planar_3r", rng=SEED, chunk_size=3, store=store, log=log
    )
    assert len(chunks(store)) == 3
    for name in chunks(store):
        with np.load(store / name, allow_pickle=False) as z:
            members = list(z.files)
            arrays = {m: z[m] for m in members}  # raises if a member needs pickle
        assert all(a.dtype != object for a in arrays.values())
        for key in ("ok", "index", "value", "label", "nq", "q"):
            assert any(key in m for m in members), (key, members)
    back = batch.read(store)
    assert same(back, results)
    for r in back:
        assert set(r) == {"ok", "index", "value", "label", "nq", "q"}
        assert isinstance(r["q"], np.ndarray) and r["q"].shape == (3,)
        assert isinstance(r["label"], str)


def test_other_results_round_trip(tmp_path: Path) -> None:
    """Results that are not records (arrays, tuples, None, Failed entries) come back from the store as they
    were."""
    store = tmp_path / "sweep"
    items: list[Any] = [(1, "a"), None, [1.5, 2], {"nested": {"x": 1}}]
    results = batch.map(_tasks.plain, items, robot="planar_2r", store=store)
    assert batch.read(store) == items == results
    store2 = tmp_path / "arrays"
    draws = batch.map(_tasks.draw_fk, list(range(5)), robot="planar_2r", rng=SEED, store=store2, chunk_size=2)
    assert same(batch.read(store2), draws)


def test_failed_entries_are_stored(tmp_path: Path) -> None:
    store = tmp_path / "sweep"
    results = batch.map(_tasks.record_or_fail, list(range(5)), robot="planar_2r", rng=SEED, store=store)
    assert isinstance(results[2], batch.Failed)
    back = batch.read(store)
    assert isinstance(back[2], batch.Failed)
    assert (back[2].index, back[2].type, back[2].message) == (2, "ItemError", "bad item 2")
    assert same([r for i, r in enumerate(back) if i != 2], [r for i, r in enumerate(results) if i != 2])
    chunks(store)


def test_read_of_a_folder_that_is_no_store(tmp_path: Path) -> None:
    with pytest.raises(RobokitError):
        batch.read(tmp_path)
    with pytest.raises(RobokitError):
        batch.read(tmp_path / "missing")


@pytest.mark.parametrize("kind", ["SeedSequence", "Generator"])
def test_resume_with_the_same_rng_object(tmp_path: Path, log: str, kind: str) -> None:
    """The spec: map "again with the same store, fn, items, robot, rng and kwargs computes only the missing
    items". The same SeedSequence (or Generator) object given again is the same rng: the sweep resumes (it
    does not raise StoreMismatch because the first call advanced the object) and gives the first results."""
    store = tmp_path / "sweep"
    rng: Any = np.random.SeedSequence(12) if kind == "SeedSequence" else np.random.default_rng(12)
    items = list(range(6))
    first = batch.map(_tasks.counted, items, robot="planar_2r", rng=rng, chunk_size=2, store=store, log=log)
    lost = sorted(chunks(store))[0]
    (store / lost).unlink()
    before = len(called(log))
    again = batch.map(_tasks.counted, items, robot="planar_2r", rng=rng, chunk_size=2, store=store, log=log)
    assert len(called(log)) - before == 2
    assert same(again, first)


def test_resume_false_starts_again(tmp_path: Path, log: str) -> None:
    """resume=False deletes what the store holds (another sweep's chunks too) and computes every item."""
    store = tmp_path / "store"
    batch.map(_tasks.counted, [0, 1, 2], robot="planar_2r", store=str(store), log=log)
    with pytest.raises(batch.StoreMismatch):
        batch.map(_tasks.counted, [5, 6], robot="planar_2r", store=str(store), log=log)
    again = batch.map(_tasks.counted, [5, 6], robot="planar_2r", store=str(store), log=log, resume=False)
    assert again == batch.read(store) and len(_tasks.calls(log)) == 5
    assert batch.map(_tasks.counted, [5, 6], robot="planar_2r", store=str(store), log=log) == again
    assert len(_tasks.calls(log)) == 5  # the new store resumes: nothing computed again
