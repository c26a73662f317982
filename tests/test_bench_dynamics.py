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

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image
from scipy.linalg import cho_factor, cho_solve, lapack

from robokit import bench, load, serial_chain
from robokit.bench import peers
from robokit.bench.dynamics import (
    _SCALING,
    FIT_MIN_N,
    QUICK_SIZES,
    SCALING_IMPLS,
    TARGETS,
    TEXTBOOK_MAX_N,
    _check_lapack,
    _cholesky_solve,
    _exponent_lines,
    _inverse,
    scaling_plot_path,
    summary,
)
from robokit.errors import OutputError, SingularMassMatrix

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
TEXTBOOK_IMPLS = {"textbook_aba", "textbook_naive"}
DENSE_IMPLS = set(SCALING_IMPLS) - TEXTBOOK_IMPLS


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
        # the two O(n) recursions agree to rounding; the naive solve loses digits with cond(M) (2e9 at n = 200)
        if "textbook_aba" in by_impl:
            assert by_impl["textbook_aba"]["max_error"] <= 1e-8  # type: ignore[operator]
            assert by_impl["textbook_naive"]["max_error"] <= 1e-5  # type: ignore[operator]
        assert by_impl["crba_cholesky"]["max_error"] <= 1e-2  # type: ignore[operator]
        assert by_impl["crba_inverse"]["max_error"] <= 1e-2  # type: ignore[operator]
        # the raw LAPACK calls timed give the library routes' results: dpotrf/dpotrs are what cho_factor /
        # cho_solve call (identical), dgetrf + dgetri differ from np.linalg.inv (LU + solve) by ~cond(M)·eps
        cond = by_impl["crba"]["metrics"]["cond_M"]  # type: ignore[index]
        for impl, key, bound in (
            ("cholesky_factor", "rel_diff_scipy", 0.0),
            ("crba_cholesky", "rel_diff_scipy", 1e-12),
            ("inverse", "rel_diff_numpy", 1e-13 * cond),
            ("crba_inverse", "rel_diff_numpy", 1e-13 * cond),
        ):
            d = by_impl[impl]["metrics"][key]  # type: ignore[index]
            assert isinstance(d, float) and 0.0 <= d <= bound, (n, impl, d, cond)


def test_scaling_exponents_are_fitted(quick_run: Run) -> None:
    records, lines, _ = quick_run
    found: dict[str, dict[str, float]] = {}
    for by_impl in _scaling(records).values():
        for impl, r in by_impl.items():
            metrics = r["metrics"]
            assert isinstance(metrics, dict)
            keys = ("scaling_exponent", "scaling_exponent_points", "last_segment_exponent", "all_n_exponent")
            found.setdefault(impl, {k: metrics[k] for k in keys if k in metrics})
            assert {k: metrics[k] for k in keys if k in metrics} == found[impl]  # the same on every n
    assert set(found) == set(SCALING_IMPLS)
    large = [n for n in QUICK_SIZES if n >= FIT_MIN_N]
    assert len(large) >= 3  # the quick run's reported fit rests on three sizes, not two
    for impl, metrics in found.items():
        if impl in TEXTBOOK_IMPLS:  # timed at n ≤ 50 only: no fit over n ≥ 50
            assert set(metrics) == {"last_segment_exponent", "all_n_exponent"}
        else:
            assert metrics["scaling_exponent_points"] == len(large)
        for k in metrics.values():
            assert isinstance(k, float) and math.isfinite(k)
    text = "\n".join(lines)
    header = text.index("exponent k of t ∝ n^k")
    first, segment, whole = (
        text.index(f"n ≥ {FIT_MIN_N} (n = {', '.join(map(str, large))}): aba "),
        text.index(f"last segment n = {QUICK_SIZES[-2]} → {QUICK_SIZES[-1]}: aba "),
        text.index("all n (n = "),
    )
    assert header < first < segment < whole  # the large-n exponent first, the all-n one last and labelled
    assert "crba_inverse " in text[first:segment] and "two points only" not in text
    assert "not evidence of the O(n) / O(n³)" in text.split("textbook (numpy")[1]


def _power_law(ks: dict[str, float], sizes: tuple[int, ...]) -> dict[str, dict[int, float]]:
    """impl → {n: t = 1e-6 (n / 10)^k}: exact power laws."""
    return {impl: {n: 1e-6 * (n / 10) ** k for n in sizes} for impl, k in ks.items()}


def test_exponents_recover_exact_power_laws() -> None:
    ks = {"aba": 1.0, "crba": 2.0, "inverse": 3.0, "textbook_aba": 1.0}
    times = _power_law(ks, (2, 5, 10, 20, 50, 100, 200))
    times["textbook_aba"] = {n: t for n, t in times["textbook_aba"].items() if n <= TEXTBOOK_MAX_N}
    exponents = _SCALING.exponents(times)
    for impl, k in ks.items():
        e = exponents[impl]
        assert e.all_n == pytest.approx(k, abs=1e-12) and e.last_segment == pytest.approx(k, abs=1e-12)
        if impl == "textbook_aba":
            assert e.large_n is None and e.large_n_sizes == () and e.last_segment_sizes == (20, 50)
        else:
            assert e.large_n == pytest.approx(k, abs=1e-12)
            assert e.large_n_sizes == (50, 100, 200) and e.last_segment_sizes == (100, 200)
    # a fixed per-call cost of 1 µs flattens the all-n fit far more than the fit over n ≥ 50
    overhead = {impl: {n: t + 1e-6 for n, t in by_n.items()} for impl, by_n in times.items()}
    e = _SCALING.exponents(overhead)["inverse"]
    assert e.all_n is not None and e.large_n is not None and e.last_segment is not None
    assert e.all_n < e.large_n < e.last_segment < 3.0 and e.large_n > 2.9


def test_exponent_lines_flag_two_point_fits_and_skip_single_points() -> None:
    sizes = (2, 10, 50, 200)  # two sizes ≥ 50
    times = _power_law({"aba": 1.0, "inverse": 3.0}, sizes)
    text = "\n".join(_exponent_lines(_SCALING.exponents(times), {impl: list(sizes) for impl in times}))
    assert "n ≥ 50 (n = 50, 200) — two points only" in text and "aba 1.00" in text
    sizes = (2, 10, 50)
    times = _power_law({"aba": 1.0}, sizes)
    lines = _exponent_lines(_SCALING.exponents(times), {"aba": list(sizes)})
    assert any("no fit (fewer than two sizes n ≥ 50" in x for x in lines)
    assert any(x.strip().startswith("last segment n = 10 → 50: aba 1.00") for x in lines)


def _spd(n: int, cond: float, rng: np.random.Generator) -> np.ndarray:
    """A random symmetric positive definite (n, n) matrix of condition number ``cond``."""
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return (Q * np.geomspace(1.0, 1.0 / cond, n)) @ Q.T


@pytest.mark.parametrize("seed", [0, 1])
def test_raw_lapack_calls_match_scipy_and_numpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    panda = load("panda")
    chain = serial_chain(100, rng=rng)
    matrices = [
        pin.crba(panda.model, panda.model.createData(), pin.neutral(panda.model)),  # a singular pose
        pin.crba(chain.model, chain.model.createData(), chain.random_configuration(rng)),  # cond ~ 5e7
        _spd(30, 1e10, rng),  # near-singular
        np.array([[2.0]]),
    ]
    for M in matrices:
        n = M.shape[0]
        lwork = int(lapack.dgetri_lwork(n)[0])
        _check_lapack(M, lwork)
        b = rng.normal(size=n)
        x = _cholesky_solve(M, b)
        assert x.shape == (n,)
        np.testing.assert_array_equal(x, cho_solve(cho_factor(M), b))  # the same LAPACK routines
        Minv = _inverse(M, lwork)
        cond = np.linalg.cond(M)
        scale = np.max(np.abs(np.linalg.inv(M)))
        assert np.max(np.abs(Minv - np.linalg.inv(M))) <= 1e-14 * cond * scale, cond
        assert np.max(np.abs(Minv @ M - np.eye(n))) <= 1e-14 * cond


def test_lapack_check_rejects_singular_and_indefinite_matrices() -> None:
    singular = np.array([[1.0, 1.0], [1.0, 1.0]])
    indefinite = np.array([[1.0, 0.0], [0.0, -1.0]])
    for M in (singular, indefinite):
        with pytest.raises(SingularMassMatrix, match=r"dpotrf info = [1-9]"):
            _check_lapack(M, int(lapack.dgetri_lwork(2)[0]))
    with pytest.raises(SingularMassMatrix, match="dgetrf info = 2"):  # LU: the zero pivot is U[1, 1]
        _check_lapack(singular, 8)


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
    for impl, peer, package in (
        ("mujoco", "mujoco", "mujoco"),
        ("rtb", "roboticstoolbox", "roboticstoolbox-python"),
    ):
        ran = [r for r in records if r["impl"] == impl]
        if not ran:
            assert f"peer {package} skipped (" in text
            reason = peers.available(peer)
            if reason is not None:  # not installed: the line says so and how to install the peers
                assert f"peer {package} skipped ({reason})" in text and peers.INSTALL_HINT in reason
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
    scaling = [r for r in doc["records"] if "scaling[" in r["name"]]
    assert scaling and all(isinstance(r["metrics"]["all_n_exponent"], float) for r in scaling)
    assert all(  # written before the JSON
        isinstance(r["metrics"]["scaling_exponent"], float) for r in scaling if r["impl"] in DENSE_IMPLS
    )
    # the thread pools as threadpoolctl reported them inside the run's limit: numpy's BLAS at least, one thread
    pools = doc["machine"]["blas_threads"]
    assert isinstance(pools, list) and any(p["user_api"] == "blas" for p in pools)
    assert all(p["num_threads"] == 1 and p["library"] and p["internal_api"] for p in pools), pools


def test_json_without_thread_pools_says_unknown(tmp_path: Path) -> None:
    path = tmp_path / "x.json"
    bench.write_json(str(path), [], quick=True, seed=3)
    doc = json.loads(path.read_text())
    assert doc["machine"]["blas_threads"] is None and doc["records"] == [] and doc["seed"] == 3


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
