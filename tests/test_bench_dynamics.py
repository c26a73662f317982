"""The ``dynamics`` benchmark topic: one quick run, its records well-formed and its cross-checks passed.

No timed assertion (speed is what the benchmark reports, not what the tests judge): only presence and
finiteness of the measurements, and the facts the benchmark measures on its own inputs (textbook = fast path,
peers = Pinocchio).
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest
from PIL import Image

from robokit import bench
from robokit.bench.dynamics import (
    QUICK_SIZES,
    SCALING_IMPLS,
    TARGETS,
    TEXTBOOK_MAX_N,
    scaling_plot_path,
    summary,
)
from robokit.errors import OutputError

Run = tuple[list[dict[str, object]], list[str], Path]

ROBOT_CONCEPTS = {
    "inverse_dynamics",
    "forward_dynamics",
    "forward_dynamics[naive dense]",
    "mass_matrix",
    "nonlinear_effects",
    "inverse_dynamics_derivatives",
    "forward_dynamics_derivatives",
}
WITHOUT_TEXTBOOK = {"inverse_dynamics_derivatives", "forward_dynamics_derivatives"}


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    lines: list[str] = []
    path = tmp_path_factory.mktemp("bench") / "dynamics.json"
    records = bench.run(["dynamics"], quick=True, progress=False, echo=lines.append, json_path=str(path))
    return records, lines, path


def _by_case(records: list[dict[str, object]]) -> dict[tuple[str, str], dict[str, dict[str, object]]]:
    out: dict[tuple[str, str], dict[str, dict[str, object]]] = {}
    for r in records:
        out.setdefault((str(r["name"]), str(r["robot"])), {})[str(r["impl"])] = r
    return out


def _scaling(records: list[dict[str, object]]) -> dict[int, dict[str, dict[str, object]]]:
    out: dict[int, dict[str, dict[str, object]]] = {}
    for r in records:
        if str(r["name"]).startswith("forward_dynamics scaling[n="):
            out.setdefault(int(str(r["name"]).split("[n=")[1].rstrip("]")), {})[str(r["impl"])] = r
    return out


def test_topic_is_registered() -> None:
    assert "dynamics" in bench.TOPICS


def test_records_are_well_formed(quick_run: Run) -> None:
    records, _, _ = quick_run
    assert records
    for r in records:
        assert r["topic"] == "dynamics" and r["section"] == "5.2", r
        assert isinstance(r["rounds"], int) and r["rounds"] > 0 and isinstance(r["calls_per_round"], int)
        for key in ("median_s", "ratio_to_baseline"):
            x = r[key]
            assert isinstance(x, float) and math.isfinite(x) and x > 0.0, (key, r)
        assert isinstance(r["note"], str) and r["note"]


def test_robot_cases(quick_run: Run) -> None:
    records, _, _ = quick_run
    cases = _by_case(records)
    for robot in TARGETS:
        concepts = {name for name, rb in cases if rb == robot and " vs peers" not in name}
        assert concepts == ROBOT_CONCEPTS, robot
        for concept in concepts:
            impls = set(cases[concept, robot])
            expected = {"robokit", "pinocchio"} | (set() if concept in WITHOUT_TEXTBOOK else {"textbook"})
            assert impls == expected, (concept, robot)
            ratio = cases[concept, robot]["robokit"]["ratio_to_pinocchio"]
            assert isinstance(ratio, float) and math.isfinite(ratio) and ratio > 0.0


def test_exactly_the_four_targets_are_recorded(quick_run: Run) -> None:
    records, _, _ = quick_run
    found = {}
    for r in records:
        for g in r.get("targets", []):  # type: ignore[attr-defined]
            found[str(r["name"]), str(r["robot"]), str(r["impl"])] = g
    assert set(found) == {
        (concept, robot, "robokit")
        for concept in ("inverse_dynamics", "forward_dynamics")
        for robot in TARGETS
    }
    for (_, robot, _), g in found.items():
        assert g["baseline"] == "pinocchio" and g["factor"] == TARGETS[robot]
        assert math.isfinite(g["ratio"]) and g["ratio"] > 0.0
        assert g["met"] == (g["ratio"] <= g["factor"])
    assert TARGETS == {"panda": 2.5, "talos": 1.5}


def test_textbook_agrees_with_the_fast_path(quick_run: Run) -> None:
    records, _, _ = quick_run
    textbook = [r for r in records if r["impl"] == "textbook"]
    assert len(textbook) == 2 * (len(ROBOT_CONCEPTS) - len(WITHOUT_TEXTBOOK))
    for r in textbook:
        err = r["max_error"]
        assert isinstance(err, float) and 0.0 <= err <= 1e-9, r  # seen: ≤ 2.3e-13 (Talos nle)
        if str(r["name"]).startswith("forward_dynamics"):
            cond = r["metrics"]["cond_M_max"]  # type: ignore[index]
            assert math.isfinite(cond) and cond >= 1.0


def test_scaling_cases(quick_run: Run) -> None:
    records, _, _ = quick_run
    scaling = _scaling(records)
    assert tuple(sorted(scaling)) == QUICK_SIZES
    for n, by_impl in scaling.items():
        textbook = {"textbook_aba", "textbook_naive"}
        assert set(by_impl) == (set(SCALING_IMPLS) if n <= TEXTBOOK_MAX_N else set(SCALING_IMPLS) - textbook)
        for impl, r in by_impl.items():
            assert r["robot"] == "serial_chain" and r["baseline"] == "aba"
            assert r["metrics"]["n"] == n  # type: ignore[index]
            err = r["max_error"]
            if impl in ("crba", "cholesky_factor", "inverse"):
                assert err is None  # no q̈ to compare
            else:
                assert isinstance(err, float) and math.isfinite(err)
        # the two O(n) recursions agree to rounding; the naive solve loses digits with cond(M) (7e8 at n = 200)
        if "textbook_aba" in by_impl:
            assert by_impl["textbook_aba"]["max_error"] <= 1e-8  # type: ignore[operator]
            assert by_impl["textbook_naive"]["max_error"] <= 1e-5  # type: ignore[operator]
        assert by_impl["crba_cholesky"]["max_error"] <= 1e-2  # type: ignore[operator]


def test_scaling_exponents_are_fitted(quick_run: Run) -> None:
    records, lines, _ = quick_run
    whole: dict[str, float] = {}
    tail: dict[str, float] = {}
    for by_impl in _scaling(records).values():
        for impl, r in by_impl.items():
            metrics = r["metrics"]
            assert isinstance(metrics, dict)
            whole[impl] = metrics["scaling_exponent"]
            if "tail_exponent" in metrics:
                tail[impl] = metrics["tail_exponent"]
    assert set(whole) == set(SCALING_IMPLS)
    assert set(tail) == set(SCALING_IMPLS) - {"textbook_aba", "textbook_naive"}  # one textbook size ≥ 20
    for k in (*whole.values(), *tail.values()):
        assert isinstance(k, float) and -1.0 < k < 5.0
    text = "\n".join(lines)
    assert "fitted exponent" in text and "aba " in text and "crba_inverse " in text


def test_scaling_plot_is_a_png(quick_run: Run) -> None:
    _, lines, path = quick_run
    png = scaling_plot_path(path)
    assert png == path.parent / "dynamics_dynamics_scaling.png"
    assert any(f"scaling plot: {png}" in x for x in lines)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(png) as image:
        image.verify()
        assert image.format == "PNG" and min(image.size) >= 300
    assert not list(path.parent.glob(".*.tmp"))  # written atomically: no temporary left behind


def test_peers_agree_with_pinocchio_or_are_skipped(quick_run: Run) -> None:
    records, lines, _ = quick_run
    text = "\n".join(lines)
    for impl, package in (("mujoco", "mujoco"), ("rtb", "roboticstoolbox-python")):
        ran = [r for r in records if r["impl"] == impl]
        if not ran:
            assert f"peer {package} skipped (" in text
            continue
        for r in ran:
            assert r["baseline"] == "pinocchio" and " vs peers" in str(r["name"])
            err = r["max_error"]
            assert isinstance(err, float) and err <= 1e-9, r  # same model, same torques / accelerations
        assert f"{impl} " in text.split("peers on the Panda: ")[1]


def test_blas_runs_on_one_thread_during_the_run_only(monkeypatch: pytest.MonkeyPatch) -> None:
    from threadpoolctl import threadpool_info

    before = [pool["num_threads"] for pool in threadpool_info()]
    during: list[list[int]] = []

    def spy(*args: object, **kwargs: object) -> list[dict[str, object]]:
        during.append([pool["num_threads"] for pool in threadpool_info()])
        return []

    monkeypatch.setattr(bench, "_run_topics", spy)
    assert bench.run(["dynamics"], quick=True, progress=False, echo=lambda _: None) == []
    assert during and during[0] and all(n == 1 for n in during[0])  # numpy's BLAS at least
    assert [pool["num_threads"] for pool in threadpool_info()] == before


def test_json_written(quick_run: Run) -> None:
    records, _, path = quick_run
    doc = json.loads(path.read_text())
    assert doc["quick"] is True and len(doc["records"]) == len(records)
    assert all(r["topic"] == "dynamics" for r in doc["records"])
    exponents = [r["metrics"].get("scaling_exponent") for r in doc["records"] if "scaling[" in r["name"]]
    assert exponents and all(isinstance(k, float) for k in exponents)  # written before the JSON


def test_scaling_plot_path() -> None:
    assert scaling_plot_path(None) == Path("bench-results") / "dynamics_scaling.png"
    assert scaling_plot_path("out/run.json") == Path("out") / "run_dynamics_scaling.png"


def test_summary_of_no_records_is_empty(tmp_path: Path) -> None:
    assert summary([], json_path=tmp_path / "x.json") == ""
    assert not list(tmp_path.iterdir())  # no plot without scaling records


def test_unwritable_plot_raises_output_error(quick_run: Run, tmp_path: Path) -> None:
    records, _, _ = quick_run
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(OutputError, match="cannot write"):
        summary(copy.deepcopy(records), json_path=blocker / "run.json")  # its folder is a file
