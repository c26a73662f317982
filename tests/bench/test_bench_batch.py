"""The ``batch`` benchmark topic: ``robokit bench batch --quick`` runs every engine × workers (and the chunking
sweep) on the three workloads, every engine's results equal the serial ones, the figures are finite and
positive, the records are JSON, the dask clusters bind to 127.0.0.1 and their worker processes have ended by
their ids. Without dask, the dask rows say which package is missing and how to install it. No timed assertion.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from robokit import batch, bench
from robokit.bench import batch as bb

needs_dask = pytest.mark.skipif(
    not batch.dask_available(), reason=f"dask is not installed: {batch.DASK_INSTALL}"
)

PARALLEL = ("processes/1", "processes/2", "dask/1", "dask/2")


def test_the_topic_is_registered() -> None:
    assert "batch" in bench.TOPICS and "batch" in bench._topics() and "batch" in bench._summaries()


@pytest.fixture(scope="module")
def quick_run(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[tuple[list[dict[str, object]], str, Path]]:
    from robokit.cli import main

    path = tmp_path_factory.mktemp("bench") / "batch.json"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "batch", "--quick", "--no-progress", "--json", str(path)]) == 0
    records = json.loads(path.read_text())["records"]
    yield records, out.getvalue(), path


def _by(records: list[dict[str, object]]) -> dict[tuple[str, str], dict[str, object]]:
    return {(str(r["name"]), str(r["impl"])): r for r in records}


@needs_dask
def test_quick_run_has_every_engine_and_workers(quick_run: tuple[list[dict[str, object]], str, Path]) -> None:
    records, text, path = quick_run
    by = _by(records)
    assert {str(r["name"]) for r in records} == {*bb.QUICK_WORKLOADS, "dask_cluster"}
    sizes = {"ik": bb.QUICK_TARGETS, "collision": bb.QUICK_CONFIGURATIONS}
    for workload, n in sizes.items():
        for impl in ("serial", "loop", *PARALLEL):
            r = by[(workload, impl)]
            assert r["topic"] == "batch" and r["section"] == bb.WORKLOADS[workload] and r["robot"] == "panda"
            assert r["items"] == n and r.get("skipped") is None
            # the serial engine runs beside every phase (without a cluster, with each cluster)
            phases = 1 + len(bb.WORKERS) if impl == "serial" else 1
            assert r["rounds"] == bb.QUICK_ROUNDS * phases and len(r["times"]) == r["rounds"]  # type: ignore[arg-type]
            engine, _, workers = impl.partition("/")
            assert r["engine"] == engine and r["workers"] == (int(workers) if workers else 1)
            assert r["default_chunk_size"] is True
    chunking = [r for r in records if r["name"] == "collision_chunking"]
    assert {r["impl"] for r in chunking} >= {"serial", *(f"{e}/{w}" for e, w in bb.QUICK_CHUNK_ENGINES)}
    rows = {(r["engine"], r["workers"], r["chunk_size"]) for r in chunking}
    for e, w in bb.QUICK_CHUNK_ENGINES:  # every size of the sweep, as a row of its own or the default row
        assert {(e, w, c) for c in bb.QUICK_CHUNK_SIZES} <= rows
    for r in chunking:
        assert r["items"] == bb.QUICK_CHUNKING
        assert r["chunks"] == -(-bb.QUICK_CHUNKING // int(r["chunk_size"]))  # type: ignore[call-overload]
    assert "== bench batch" in text and f"wrote {path}" in text and "speed-up" in text


@needs_dask
def test_every_engine_gives_the_serial_results(quick_run: tuple[list[dict[str, object]], str, Path]) -> None:
    records, text, _ = quick_run
    timed = [r for r in records if r["name"] != "dask_cluster"]
    assert timed
    for r in timed:
        assert r["results_equal"] is True, r
        assert r["mismatches"] == 0 and r["failures"] == 0 and r["max_error"] == 0.0
    assert "every engine's results equal the serial results" in text and "DISAGREE" not in text


@needs_dask
def test_the_figures_are_finite_and_positive(quick_run: tuple[list[dict[str, object]], str, Path]) -> None:
    records, _, _ = quick_run
    for r in records:
        if r["name"] == "dask_cluster":
            continue
        for key in ("median_s", "items_per_s", "speedup", "efficiency"):
            value = r[key]
            assert isinstance(value, float) and math.isfinite(value) and value > 0.0, (r["impl"], key, value)
        assert r["efficiency"] == pytest.approx(float(r["speedup"]) / int(r["workers"]))  # type: ignore[arg-type,call-overload]
        assert isinstance(r["overhead_per_item_s"], float) and math.isfinite(r["overhead_per_item_s"])
        assert r["items_per_s"] == pytest.approx(int(r["items"]) / float(r["median_s"]))  # type: ignore[arg-type,call-overload]
        if r["impl"] == "serial":
            assert r["speedup"] == 1.0 and r["overhead_per_item_s"] == 0.0
        if r["engine"] == "dask":
            assert float(r["cluster_start_s"]) > 0 and float(r["first_map_s"]) > 0  # type: ignore[arg-type]


@needs_dask
def test_the_records_are_json_and_the_robot_carries_its_obstacles(
    quick_run: tuple[list[dict[str, object]], str, Path],
) -> None:
    records, _, path = quick_run
    doc = json.loads(path.read_text())
    assert doc["quick"] is True and doc["records"] == records
    json.dumps(records, allow_nan=False)  # non-finite floats are strings, nothing else needs a converter
    by = _by(records)
    desc = by[("collision", "serial")]["robot_description"]
    assert desc["kind"] == "load" and desc["obstacles"] == list(bb.OBSTACLES)  # type: ignore[index]
    assert by[("ik", "serial")]["robot_description"]["obstacles"] == []  # type: ignore[index]


@needs_dask
def test_the_clusters_are_local_and_their_processes_ended(
    quick_run: tuple[list[dict[str, object]], str, Path],
) -> None:
    records, text, _ = quick_run
    by = _by(records)
    for w in bb.WORKERS:
        r = by[("dask_cluster", f"dask/{w}")]
        assert r["localhost"] is True and str(r["scheduler"]).startswith("tcp://127.0.0.1:")
        pids = r["worker_pids"]
        assert isinstance(pids, list) and len(pids) == w
        assert r["processes_ended"] is True
        assert float(r["cluster_start_s"]) > 0 and float(r["cluster_close_s"]) >= 0  # type: ignore[arg-type]
        for pid in pids:
            assert not bb._pid_alive(int(pid))
    children = by[("dask_cluster", "children")]
    assert children["processes_ended"] is True and children["leftover_children"] == []
    assert "LocalCluster on tcp://127.0.0.1:" in text and "NOT ENDED" not in text
    assert "every process the run started has ended" in text and "LEFT RUNNING" not in text


def test_without_dask_the_dask_rows_say_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """dask reported missing (and its package not found): the dask rows are skipped with the package and the
    install command, serial and processes run (a tiny run: 4 targets, 20 configurations, one worker)."""
    monkeypatch.setattr(batch, "dask_available", lambda: False)
    monkeypatch.setattr(bb, "_find_spec", lambda name: None if name == "distributed" else object())
    monkeypatch.setattr(bb, "QUICK_TARGETS", 4)
    monkeypatch.setattr(bb, "QUICK_CONFIGURATIONS", 20)
    monkeypatch.setattr(bb, "WORKERS", (1,))
    monkeypatch.setattr(bb, "QUICK_WORKLOADS", ("ik", "collision"))
    lines: list[str] = []
    records = bench.run(["batch"], quick=True, progress=False, echo=lines.append)
    text = "\n".join(lines)
    by = _by(records)
    for workload in ("ik", "collision"):
        for impl in ("serial", "loop", "processes/1"):
            assert by[(workload, impl)]["results_equal"] is True
        r = by[(workload, "dask/1")]
        assert r["median_s"] is None and r["results_equal"] is None
        assert "distributed not installed" in str(r["skipped"]) and batch.DASK_INSTALL in str(r["skipped"])
    assert by[("dask_cluster", "dask/1")]["worker_pids"] == []
    assert 'pip install "robokit[dask]"' in text and "dask rows skipped" in text


def test_a_disagreement_is_said_loudly() -> None:
    a = {"success": True, "q": np.zeros(7), "iterations": 3, "restarts": 0, "reason": "converged"}
    b = {**a, "q": np.r_[np.zeros(6), 1e-12]}
    assert bb.same_result(a, dict(a)) and not bb.same_result(a, b)
    assert bb.same_result(np.zeros(3), np.zeros(3)) and not bb.same_result(np.zeros(3), np.zeros(4))
    assert bb.same_result(True, np.True_) and not bb.same_result(True, False)
    mismatches, error, first = bb._compare([a, b], [a, a], "ik")
    assert mismatches == 1 and error == pytest.approx(1e-12) and first.startswith("item 1")
    assert bb._compare([True, False, True], [True, True, True], "collision")[:2] == (1, pytest.approx(1 / 3))
    assert bb._compare([True], [True, True], "collision")[0] == 2
    record = {
        "name": "collision",
        "impl": "dask/2",
        "engine": "dask",
        "workers": 2,
        "items": 3,
        "median_s": 1.0,
        "speedup": 1.0,
        "results_equal": False,
        "mismatches": 1,
        "first_difference": "item 1: False vs serial True",
    }
    text = bb.summary([{**record, "impl": "serial", "engine": "serial", "results_equal": True}, record])
    assert "ENGINES DISAGREE WITH THE SERIAL RUN" in text and "item 1: False vs serial True" in text
    assert " NO" in text


def test_failed_entries_compare_by_type_and_message() -> None:
    def failed(index: int, kind: str, message: str) -> object:
        return batch.Failed(index=index, type=kind, message=message, traceback="")

    assert bb.same_result(failed(0, "ValueError", "x"), failed(0, "ValueError", "x"))
    assert not bb.same_result(failed(0, "ValueError", "x"), failed(0, "ValueError", "y"))
    assert not bb.same_result(failed(0, "ValueError", "x"), True)
