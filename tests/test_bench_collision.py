"""The ``collision`` benchmark topic: one quick run, its records well-formed and its cross-checks passed.

No timed assertion: only the presence and finiteness of the measurements, and the facts the benchmark checks
on its own inputs (all broad-phase methods find the same pairs, Coal's variants agree with raw Coal, the
convex hulls never miss a mesh collision, robokit answers as the raw Pinocchio call).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from robokit import bench
from robokit.bench.collision import N_CONFIGURATIONS, summary
from robokit.collision.managers import METHODS

BROAD_IMPLS = {*METHODS, "update_only"}
NARROW_IMPLS = {
    "coal_raw",
    "coal_default",
    "coal_polyak",
    "coal_nesterov",
    "gjk",
    "frank_wolfe",
    "frank_wolfe_away",
}


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[dict[str, object]], list[str], Path]:
    lines: list[str] = []
    path = tmp_path_factory.mktemp("bench") / "collision.json"
    records = bench.run(["collision"], quick=True, progress=False, echo=lines.append, json_path=str(path))
    return records, lines, path


def _cases(records: list[dict[str, object]]) -> dict[str, dict[str, dict[str, object]]]:
    out: dict[str, dict[str, dict[str, object]]] = {}
    for r in records:
        out.setdefault(str(r["name"]), {})[str(r["impl"])] = r
    return out


def test_topic_is_registered() -> None:
    assert "collision" in bench.TOPICS


def test_every_case_has_its_impls_and_finite_medians(
    quick_run: tuple[list[dict[str, object]], list[str], Path],
) -> None:
    records, _, _ = quick_run
    cases = _cases(records)
    broad = [n for n in cases if n.startswith("broad_phase[")]
    narrow = [n for n in cases if n.startswith("distance ")]
    assert {n.split("[N=")[1].rstrip("]") for n in broad} == {"10", "100", "1000"}  # --quick: no N = 10 000
    assert len(narrow) == 6  # box, sphere, hull × separated, penetrating
    for name in broad:
        assert set(cases[name]) == BROAD_IMPLS
    for name in narrow:
        assert set(cases[name]) == NARROW_IMPLS
    robot = [n for n in cases if n not in broad and n not in narrow]
    assert len(robot) == 4
    for name in robot:
        expected = {"robokit", "pinocchio"} if name.startswith("in_collision[") else {"meshes", "hulls"}
        assert set(cases[name]) == expected, name
    for r in records:
        t = r["median_s"]
        assert isinstance(t, float) and math.isfinite(t) and t > 0.0, r
        ratio = r["ratio_to_baseline"]
        assert isinstance(ratio, float) and math.isfinite(ratio) and ratio > 0.0, r


def test_broad_phase_methods_agree(quick_run: tuple[list[dict[str, object]], list[str], Path]) -> None:
    records, _, _ = quick_run
    for r in records:
        if str(r["name"]).startswith("broad_phase[") and r["impl"] != "update_only":
            assert r["max_error"] == 0.0, r  # no pair found by one method and not by naive, or vice versa
            metrics = r["metrics"]
            assert isinstance(metrics, dict) and metrics["pairs"] > 0
            assert r["baseline"] == "naive"


def test_scaling_exponents_are_fitted(quick_run: tuple[list[dict[str, object]], list[str], Path]) -> None:
    records, lines, _ = quick_run
    exponents = {
        str(r["impl"]): r["metrics"]["scaling_exponent"]  # type: ignore[index]
        for r in records
        if str(r["name"]).startswith("broad_phase[")
    }
    assert set(exponents) == BROAD_IMPLS
    assert all(isinstance(k, float) and math.isfinite(k) for k in exponents.values())
    text = "\n".join(lines)
    assert "fitted exponent" in text and "speed-up" in text


def test_narrow_phase_cross_checks(quick_run: tuple[list[dict[str, object]], list[str], Path]) -> None:
    records, _, _ = quick_run
    for r in records:
        name, impl = str(r["name"]), str(r["impl"])
        if not name.startswith("distance "):
            continue
        assert r["baseline"] == "coal_default"
        err = r["max_error"]
        assert isinstance(err, float) and math.isfinite(err)
        if impl.startswith("coal_"):
            assert err <= 1e-5, r  # the three GJK variants and raw Coal give the same distance
        if impl != "coal_raw":
            metrics = r["metrics"]
            assert isinstance(metrics, dict)
            assert math.isfinite(metrics["iterations"]) and metrics["iterations"] >= 0
            assert metrics["wrong_verdict"] == 0, r
            if name.startswith("distance sphere–sphere") and impl.startswith("coal_"):
                assert metrics["iterations"] == 0  # Coal's closed form: no GJK
        if impl == "gjk":
            assert err <= 1e-4, r


def test_robot_cases(quick_run: tuple[list[dict[str, object]], list[str], Path]) -> None:
    records, _, _ = quick_run
    cases = _cases(records)
    for label in ("meshes", "hulls"):
        (name,) = [n for n in cases if n.startswith(f"in_collision[{label}]")]
        rk, raw = cases[name]["robokit"], cases[name]["pinocchio"]
        assert raw["max_error"] == 0.0  # same answer at every configuration
        (target,) = rk["targets"]  # type: ignore[misc]
        assert target["baseline"] == "pinocchio" and target["factor"] == 1.1
        assert isinstance(target["ratio"], float) and math.isfinite(target["ratio"]) and target["ratio"] > 0
        colliding = rk["metrics"]["colliding"]  # type: ignore[index]
        assert 0 < colliding < N_CONFIGURATIONS  # a mix of free and colliding queries
    (name,) = [n for n in cases if n.startswith("in_collision meshes→hulls")]
    hulls = cases[name]["hulls"]
    assert hulls["baseline"] == "meshes"
    assert hulls["metrics"]["missed"] == 0  # type: ignore[index]  # hulls contain the meshes: conservative


def test_json_written(quick_run: tuple[list[dict[str, object]], list[str], Path]) -> None:
    records, _, path = quick_run
    doc = json.loads(path.read_text())
    assert doc["quick"] is True and len(doc["records"]) == len(records)
    assert all(r["topic"] == "collision" for r in doc["records"])


def test_summary_of_no_records_is_empty() -> None:
    assert summary([]) == ""
