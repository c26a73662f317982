"""The ``contact`` benchmark topic: one quick run, its records well-formed and its cross-checks passed.

No timed assertion: only presence and finiteness of the measurements and the facts the benchmark measures on
its own inputs (every Delassus route gives the same G_c, the solvers converge, the incline sticks and slides
as Coulomb says, MuJoCo's rest state is robokit's where MuJoCo is installed).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterator
from functools import partial
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from robokit import bench
from robokit.bench import contact, peers

Run = tuple[list[dict[str, object]], list[str], Path]

SIM_FIELDS = ("topic", "name", "section", "robot", "impl", "median_s", "max_error", "steps_per_s")
RECORD_FIELDS = ("topic", "name", "section", "robot", "impl", "median_s", "max_error", "ratio_to_robokit")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Run]:
    """A quick run of the topic (registered for the run if robokit.bench does not list it yet)."""
    with pytest.MonkeyPatch.context() as mp:
        if "contact" not in bench._topics():
            topics, summaries = bench._topics, bench._summaries
            mp.setattr(bench, "_topics", lambda: {**topics(), "contact": contact.cases})
            mp.setattr(
                bench,
                "_summaries",
                lambda json_path=None: {
                    **summaries(json_path),
                    "contact": partial(contact.summary, json_path=json_path),
                },
            )
        lines: list[str] = []
        path = tmp_path_factory.mktemp("bench") / "contact.json"
        records = bench.run(["contact"], quick=True, progress=False, echo=lines.append, json_path=str(path))
        yield records, lines, path


def _by(records: list[dict[str, object]]) -> dict[tuple[str, str], dict[str, dict[str, object]]]:
    out: dict[tuple[str, str], dict[str, dict[str, object]]] = {}
    for r in records:
        out.setdefault((str(r["name"]), str(r["robot"])), {})[str(r["impl"])] = r
    return out


def _metrics(r: dict[str, object]) -> dict[str, float]:
    m = r.get("metrics", {})
    assert isinstance(m, dict)
    return m


def test_records_have_the_common_fields(quick_run: Run) -> None:
    records, _, path = quick_run
    assert records
    for r in records:
        for key in RECORD_FIELDS:
            assert key in r, (key, r)
        assert r["topic"] == "contact"
        t = r["median_s"]
        assert isinstance(t, float) and math.isfinite(t) and t > 0.0, r
        assert isinstance(r["note"], str) and r["note"]
    doc = json.loads(path.read_text())
    assert [x["name"] for x in doc["records"]] == [r["name"] for r in records]


def test_simulator_records_follow_the_contract(quick_run: Run) -> None:
    records, lines, _ = quick_run
    sim = {(str(r["name"]), str(r["impl"])): r for r in records if r["name"] in contact.SIM_SCENES}
    assert {name for name, _ in sim} == set(contact.QUICK_SIM_SCENES)
    mujoco = peers.available("mujoco") is None
    for name in contact.QUICK_SIM_SCENES:
        impls = {"robokit", "mujoco"} if mujoco else {"robokit"}
        assert {impl for n, impl in sim if n == name} == impls
        for impl in impls:
            r = sim[name, impl]
            for key in SIM_FIELDS:
                assert key in r, (key, r)
            assert r["robot"] == name
            steps = r["steps_per_s"]
            assert isinstance(steps, float) and math.isfinite(steps) and steps > 0.0
            assert steps == pytest.approx(1.0 / r["median_s"])  # type: ignore[operator]
        m = _metrics(sim[name, "robokit"])
        assert m["unconverged_steps"] == 0.0 and m["rest_error_m"] < contact.REST_TOLERANCE, m
    text = "\n".join(lines)
    if not mujoco:
        assert "peer mujoco skipped (mujoco is not importable" in text and peers.INSTALL_HINT in text


def test_the_step_profile_covers_the_step(quick_run: Run) -> None:
    records, _, _ = quick_run
    for r in records:
        if r["name"] in contact.TARGET_SCENES and r["impl"] == "robokit":
            m = _metrics(r)
            parts = [v for k, v in m.items() if k.startswith("profile_") and k != "profile_profiled_step_s"]
            assert len(parts) == len(contact.PROFILE_FUNCTIONS) + 3
            assert all(0.0 <= p <= 1.0 for p in parts) and sum(parts) == pytest.approx(1.0, abs=0.02)
            assert m["profile_detection"] > 0.0 and m["pinocchio_calls_s"] > 0.0


def test_incline_sticks_and_slides_as_coulomb_says(quick_run: Run) -> None:
    records, _, _ = quick_run
    for r in records:
        if r["name"] == "incline":
            m = _metrics(r)
            assert m["sticks"] == 1.0 and m["slides"] == 1.0, (r["impl"], m)
            if r["impl"] == "robokit":  # rigid contact: g (sin θ − μ cos θ) to the solver's tolerance
                assert m["slip_acceleration_error"] < 1e-3 and m["stick_displacement_m"] < 1e-4


def test_delassus_routes_agree_and_the_scaling_is_fitted(quick_run: Run) -> None:
    records, lines, path = quick_run
    cases = _by(records)
    chains = {name: by for (name, robot), by in cases.items() if robot == "serial_chain"}
    sizes = sorted(int(name.split("[n=")[1].rstrip("]")) for name in chains)
    assert tuple(sizes) == contact.QUICK_SIZES
    for name, by in chains.items():
        n = int(name.split("[n=")[1].rstrip("]"))
        expected = {"cholesky", "dense", "pinocchio", "pinocchio_cholesky", "pinocchio_dense"}
        if n <= contact.QUICK_TEXTBOOK_MAX_N:
            expected |= {"textbook_cholesky", "textbook_dense"}
        assert set(by) == expected, name
        scale = _metrics(by["cholesky"])["max_abs_G"]
        for impl, r in by.items():
            err = r["max_error"]
            assert isinstance(err, float) and err <= 1e-8 * max(1.0, scale), (name, impl, err)
            m = _metrics(r)
            assert m["n"] == n and math.isfinite(m["all_n_exponent"])
            if not impl.startswith("textbook_"):  # timed at n ≤ 10 only in the quick run: no n ≥ 50 fit
                assert m["scaling_exponent_points"] == 3.0 and math.isfinite(m["scaling_exponent"])
    talos = cases["delassus", "talos"]
    assert _metrics(talos["cholesky"])["rows"] == 12.0 and _metrics(talos["cholesky"])["n"] == 38.0
    assert all(r["max_error"] <= 1e-8 for r in talos.values())  # type: ignore[operator]
    text = "\n".join(lines)
    assert "k of t ∝ n^k over n ≥ 50" in text
    plot = contact.scaling_plot_path(path)
    assert plot.exists() and f"scaling plot: {plot}" in text
    with Image.open(plot) as image:
        assert image.format == "PNG" and image.size[0] > 500


def test_solvers_reach_the_tolerance_on_one_box(quick_run: Run) -> None:
    records, _, _ = quick_run
    by = _by(records)["unilateral[boxes_1]", "boxes_1"]
    assert set(by) <= set(contact.SOLVERS) and {"pgs", "admm", "textbook_pgs"} <= set(by)
    for impl, r in by.items():
        m = _metrics(r)
        assert m["contacts"] == 4.0 and m["converged"] == 1.0 and m["iterations"] >= 1.0, (impl, m)
        # the NCP's solvers to ~tolerance; the relaxed QP solves another (convex) problem, close to it
        bound = 1e-5 if impl == "relaxed_qp" else 1e-7
        assert m["ncp_residual"] <= bound and r["max_error"] <= 1e-5, (impl, m, r["max_error"])  # type: ignore[operator]


def test_bilateral_textbook_kkt_matches_the_fast_path(quick_run: Run) -> None:
    records, lines, _ = quick_run
    rows = [r for r in records if r["name"] == "bilateral"]
    if not rows:
        assert any("bilateral" in line and "skipped" in line for line in lines)
        pytest.skip("robokit.contact.bilateral not there yet")
    assert {str(r["robot"]) for r in rows} == {"solo12", "talos"}
    for r in rows:
        if r["impl"] != "robokit":
            assert isinstance(r["max_error"], float) and r["max_error"] <= 1e-8, r


# -- pieces ---------------------------------------------------------------------------------------------------


def test_fit_acceleration_and_resting() -> None:
    t = np.linspace(0.0, 1.0, 101)
    assert contact._fit_acceleration(t, 0.3 + 0.1 * t + 0.5 * 1.49 * t**2) == pytest.approx(1.49)
    from robokit.simulation import scenes

    robot, q0, _ = scenes.boxes(8)
    z = contact.resting(robot, q0).reshape(-1, 7)[:, 2]
    np.testing.assert_allclose(np.sort(z), [0.05] * 4 + [0.15] * 4)


def test_profile_step_of_a_plain_function() -> None:
    out = contact.profile_step(lambda: sum(range(100)), 10)
    assert (
        out["outside_step"] == pytest.approx(1.0) and out["detection"] == 0.0 and out["profiled_step_s"] > 0
    )


def test_a_missing_mujoco_is_a_peer_unavailable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)
    for name in ("robokit.bench.peers.mujoco_", "robokit.bench.peers.mujoco_contact"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    with pytest.raises(peers.PeerUnavailable, match="mujoco is not importable") as info:
        contact._mujoco()
    assert peers.INSTALL_HINT in str(info.value)


def test_installed_mujoco_scene_is_robokits() -> None:
    if peers.available("mujoco") is not None:
        pytest.skip('mujoco not installed (the peers extra: pip install -e ".[peers]")')
    from robokit.bench.peers import mujoco_contact as mc
    from robokit.simulation import scenes

    robot, q0, _ = scenes.box_on_incline(0.6)
    boxes, halfspaces = contact.describe(robot, q0)
    s = mc.scene(boxes, halfspaces, dt=contact.DT, mu=contact.MU)
    assert s.model.nbody == 2 and s.model.ngeom == 2 and s.model.opt.timestep == contact.DT
    np.testing.assert_allclose(s.model.body_mass[1], 1.0)
    np.testing.assert_allclose(s.positions()[0], q0[:3])
    # the plane's z axis is the incline's normal
    np.testing.assert_allclose(
        s.data.geom_xmat[0].reshape(3, 3)[:, 2], scenes.incline_normal(0.6), atol=1e-12
    )


def test_installed_mujoco_rests_where_robokit_does(quick_run: Run) -> None:
    if peers.available("mujoco") is not None:
        pytest.skip('mujoco not installed (the peers extra: pip install -e ".[peers]")')
    records, _, _ = quick_run
    for r in records:
        if r["name"] in ("boxes_1", "boxes_8"):
            m = _metrics(r)
            assert m["rest_difference_m"] <= contact.REST_TOLERANCE and m["rest_within_tolerance"] == 1.0
