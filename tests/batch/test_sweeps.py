"""The sweeps of robokit.batch.sweeps: their task functions against facts (a point reached by construction is
reached, one 5 m away is not, the manipulability recorded is kinematics.manipulability at the q found, the
incline against Coulomb's law), the same records on the serial, processes and Dask engines, the files they
write (a valid PNG), and a task that raises counted, not crashing the sweep."""

from __future__ import annotations

import importlib
import json
import math
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import robokit
from robokit import batch, kinematics
from robokit.batch import sweeps
from robokit.errors import FrameNotFound, InvalidArgument

HAND = "panda_hand"
#: cells of the small maps: a 4 × 4 × 2 grid (32 cells)
CELLS = 30


@pytest.fixture(scope="module")
def panda() -> Any:
    return robokit.load("panda")


@pytest.fixture(scope="module")
def serial_map(panda: Any, tmp_path_factory: pytest.TempPathFactory) -> sweeps.ReachabilityMap:
    out = tmp_path_factory.mktemp("reach-serial")
    return sweeps.reachability(panda, HAND, targets=CELLS, engine="serial", rng=5, out=out, progress=False)


def _same_map(a: sweeps.ReachabilityMap, b: sweeps.ReachabilityMap) -> None:
    assert a.shape == b.shape
    for x, y in zip(a.axes, b.axes, strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.success, b.success)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    for name in ("q", "manipulability", "position_error"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)  # NaN equals NaN here


# -- the tasks against facts ------------------------------------------------------------------------------


def test_a_point_reached_by_construction_is_reached(panda: Any) -> None:
    rng = np.random.default_rng(1)
    for k in range(5):
        q = panda.random_configuration(rng)
        p = kinematics.frame_placement(panda, q, HAND).translation
        rec = sweeps.reach_cell(panda, p, frame=HAND, rng=np.random.default_rng(k))
        assert rec["success"], rec
        assert rec["position_error"] <= sweeps.REACHABILITY_OPTIONS.position_tolerance
        found = kinematics.frame_placement(panda, rec["q"], HAND).translation
        assert np.linalg.norm(found - p) <= sweeps.REACHABILITY_OPTIONS.position_tolerance
        assert rec["manipulability"] == kinematics.manipulability(panda, rec["q"], HAND)
        assert rec["manipulability"] > 0.0


def test_a_point_5_m_away_is_not_reached(panda: Any) -> None:
    rec = sweeps.reach_cell(panda, (5.0, 0.0, 0.5), frame=HAND, rng=np.random.default_rng(0))
    assert not rec["success"]
    assert rec["position_error"] > 3.5  # the hand reaches ~1.2 m from the base
    assert math.isnan(rec["manipulability"])
    assert rec["q"].shape == (panda.nq,)


def test_the_same_stream_gives_the_same_cell(panda: Any) -> None:
    a = sweeps.reach_cell(panda, (0.3, 0.8, 0.9), frame=HAND, rng=np.random.default_rng(3))
    b = sweeps.reach_cell(panda, (0.3, 0.8, 0.9), frame=HAND, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(a["q"], b["q"])
    assert a["iterations"] == b["iterations"]


def test_the_workspace_grid() -> None:
    lo, hi = np.array([-1.0, -0.5, 0.0]), np.array([1.0, 0.5, 1.0])
    x, y, z = sweeps.workspace_grid(lo, hi, 2000)
    assert 1500 <= len(x) * len(y) * len(z) <= 2500
    for axis, a, b in zip((x, y, z), lo, hi, strict=True):
        assert a < axis[0] < axis[-1] < b
        np.testing.assert_allclose(np.diff(axis), (b - a) / len(axis))
    assert [len(a) for a in sweeps.workspace_grid(lo, hi, 1)] == [2, 1, 1]  # cubic cells: 2 m × 1 m × 1 m


def test_the_workspace_bounds_hold_the_reachable_points(panda: Any) -> None:
    lo, hi = sweeps.workspace_bounds(panda, HAND, rng=0, samples=500)
    rng = np.random.default_rng(9)
    for _ in range(50):
        p = kinematics.frame_placement(panda, panda.random_configuration(rng), HAND).translation
        assert np.all(p > lo - 0.05) and np.all(p < hi + 0.05)
    assert hi[2] - lo[2] > 1.0  # the Panda reaches over a metre in height


def test_the_incline_cell_against_coulomb() -> None:
    robot = sweeps.incline_robot()
    sticks = sweeps.incline_cell(robot, {"angle": math.radians(15.0), "mu": 0.5, "dt": 5e-3}, duration=0.3)
    assert sticks["sticks"] and not sticks["slid"] and sticks["success"]
    assert sticks["a_coulomb"] == 0.0 and abs(sticks["a"]) < 0.02 and sticks["d"] < 1e-4
    slides = sweeps.incline_cell(robot, {"angle": math.radians(40.0), "mu": 0.3, "dt": 5e-3}, duration=0.3)
    a_star = 9.81 * (math.sin(math.radians(40.0)) - 0.3 * math.cos(math.radians(40.0)))
    assert slides["a_coulomb"] == pytest.approx(a_star)
    assert not slides["sticks"] and slides["slid"]
    assert slides["a"] == pytest.approx(a_star, rel=0.02)
    assert slides["d_error"] < 0.1 * slides["d_coulomb"]


def test_the_incline_displacement_error_is_first_order_in_dt() -> None:
    """Semi-implicit Euler slides the box by v₀t + ½a(t² + tΔt): |d − d*| = ½ a* t Δt, halved with Δt."""
    robot = sweeps.incline_robot()
    errors = []
    for dt in (4e-3, 2e-3):
        cell = sweeps.incline_cell(robot, {"angle": math.radians(40.0), "mu": 0.3, "dt": dt}, duration=0.3)
        assert cell["d_error"] == pytest.approx(0.5 * cell["a_coulomb"] * 0.3 * dt, rel=0.1)
        errors.append(cell["d_error"])
    assert errors[1] == pytest.approx(errors[0] / 2, rel=0.1)


# -- the sweeps ---------------------------------------------------------------------------------------------


def test_a_small_map_and_its_files(serial_map: sweeps.ReachabilityMap, panda: Any) -> None:
    m = serial_map
    assert m.success.size >= 20 and m.success.shape == m.manipulability.shape == m.iterations.shape
    assert m.q.shape == (*m.shape, panda.nq)
    assert 0.2 < m.fraction < 0.9 and m.failed == 0
    assert np.all(np.isnan(m.manipulability[~m.success]))
    assert np.all(m.manipulability[m.success] > 0.0)
    i = tuple(np.argwhere(m.success)[0])
    assert m.manipulability[i] == kinematics.manipulability(panda, m.q[i], HAND)
    assert m.slice_z == int(np.argmax(m.success.sum(axis=(0, 1))))
    assert set(m.files) == {"cells", "reachability.npz", "reachability.png", "summary.md", "summary.json"}
    png = Path(m.files["reachability.png"]).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
    width, height = struct.unpack(">II", png[16:24])
    assert 400 <= width <= 2000 and 300 <= height <= 2000 and len(png) > 5000
    with np.load(m.files["reachability.npz"]) as z:
        np.testing.assert_array_equal(z["success"], m.success)
        np.testing.assert_array_equal(z["z"], m.axes[2])
    summary = json.loads(Path(m.files["summary.json"]).read_text())
    assert summary["cells"] == m.success.size and summary["reachable"] == int(m.success.sum())
    assert "reachable" in Path(m.files["summary.md"]).read_text() and "reachable" in m.table
    assert len(batch.read(m.files["cells"])) == m.success.size


def test_processes_give_the_serial_map(serial_map: sweeps.ReachabilityMap, panda: Any) -> None:
    m = sweeps.reachability(
        panda, HAND, targets=CELLS, engine="processes", workers=2, chunk_size=7, rng=5, progress=False
    )
    _same_map(serial_map, m)
    assert m.files == {}


def test_dask_gives_the_serial_map(serial_map: sweeps.ReachabilityMap, panda: Any, dask_client: Any) -> None:
    m = sweeps.reachability(
        panda, HAND, targets=CELLS, engine="dask", client=dask_client, rng=5, progress=False
    )
    _same_map(serial_map, m)


def test_another_seed_another_map(serial_map: sweeps.ReachabilityMap, panda: Any) -> None:
    m = sweeps.reachability(panda, HAND, targets=CELLS, rng=6, progress=False)
    assert not np.array_equal(serial_map.axes[0], m.axes[0])  # the bounds are sampled from the seed


def test_bad_arguments_are_refused_before_anything_runs(panda: Any) -> None:
    with pytest.raises(FrameNotFound):
        sweeps.reachability(panda, "panda_hnd", targets=10)
    with pytest.raises(InvalidArgument):
        sweeps.reachability(panda, HAND, targets=0)
    with pytest.raises(InvalidArgument):
        sweeps.reachability("panda", HAND, targets=10)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        sweeps.reachability(panda, HAND, targets=10, options={"max_restarts": 1})  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        sweeps.reachability(panda, HAND, targets=10, rng=-1)
    with pytest.raises(InvalidArgument, match="planner"):
        sweeps.planning_benchmark("planar", planners=("rrt_conect",))
    with pytest.raises(InvalidArgument, match="scene"):
        sweeps.planning_benchmark("plannar")
    with pytest.raises(InvalidArgument, match="angle"):
        sweeps.simulation_grid(angles=(2.0,))
    with pytest.raises(InvalidArgument):
        sweeps.simulation_grid(dts=())


def test_a_free_flying_robot_is_refused_before_anything_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Its base moves, so every target would be reached (a 100 % map): the message says how to fix the base."""
    solo = robokit.load("solo12")
    assert solo.model.joints[1].shortname() == "JointModelFreeFlyer"

    def nothing_runs(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("the sweep ran")

    with monkeypatch.context() as patch:
        patch.setattr(
            importlib.import_module("robokit.batch.sweeps.reachability_map"), "workspace_bounds", nothing_runs
        )
        patch.setattr(batch, "map", nothing_runs)
        with pytest.raises(InvalidArgument, match=r"free-flyer.*robokit\.load\('solo12', free_flyer=False\)"):
            sweeps.reachability(solo, "FL_FOOT", targets=10, progress=False)
    fixed = robokit.load("solo12", free_flyer=False)  # as the message says: the leg's own reach
    m = sweeps.reachability(fixed, "FL_FOOT", targets=27, progress=False)
    assert m.failed == 0 and 0.0 < m.fraction < 1.0


def _plans(result: sweeps.PlanningBenchmark) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k != "time_s"} for r in result.records]  # the clock differs


def test_planning_benchmark_serial_equals_dask(tmp_path: Path, dask_client: Any) -> None:
    """On the module's warm cluster (a processes pool would spend seconds starting for 12 plans)."""
    kwargs: dict[str, Any] = {"planners": ("rrt_connect", "prm"), "problems": 3, "seeds": 2, "rng": 1}
    a = sweeps.planning_benchmark("planar", out=tmp_path, progress=False, **kwargs)
    b = sweeps.planning_benchmark("planar", engine="dask", client=dask_client, progress=False, **kwargs)
    assert len(a.records) == 3 * 2 * 2
    assert _plans(a) == _plans(b)
    assert [(r["problem"], r["seed"], r["planner"]) for r in a.records][:3] == [
        (0, 0, "rrt_connect"),
        (0, 0, "prm"),
        (0, 1, "rrt_connect"),
    ]
    for name in ("rrt_connect", "prm"):
        stats = a.per_planner[name]
        assert stats["plans"] == 6 and stats["success_rate"] == 1.0 and stats["failed"] == 0
        assert stats["length_median"] > 0.0 and stats["checks_median"] > 0
        assert name in a.table
    assert set(a.files) == {"plans", "planning.npz", "summary.md", "summary.json"}
    assert json.loads(a.files["summary.json"].read_text())["per_planner"]["prm"]["plans"] == 6


def test_a_plan_that_raises_is_counted_not_fatal(monkeypatch: pytest.MonkeyPatch) -> None:
    real = sweeps.plan_cell

    def flaky(robot: Any, item: dict[str, Any], *, rng: np.random.Generator, **kwargs: Any) -> dict[str, Any]:
        if item["problem"] == 1:
            raise RuntimeError("boom")
        return real(robot, item, rng=rng, **kwargs)

    monkeypatch.setattr(sweeps.planning, "plan_cell", flaky)
    r = sweeps.planning_benchmark("planar", planners=("rrt_connect",), problems=2, seeds=1, progress=False)
    assert r.per_planner["rrt_connect"]["failed"] == 1
    assert r.per_planner["rrt_connect"]["success_rate"] == 0.5
    assert r.records[1]["error"] == "RuntimeError: boom"


def test_simulation_grid_serial_equals_dask(tmp_path: Path, dask_client: Any) -> None:
    kwargs: dict[str, Any] = {
        "angles": (math.radians(15.0), math.radians(40.0)),
        "mus": (0.3, 0.5),
        "dts": (5e-3,),
        "duration": 0.25,
    }
    a = sweeps.simulation_grid(out=tmp_path, progress=False, **kwargs)
    b = sweeps.simulation_grid(engine="dask", client=dask_client, chunk_size=1, progress=False, **kwargs)
    assert a.a.shape == (2, 2, 1)
    for name in ("a", "d", "a_error", "d_error", "sticks", "slid", "success"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(
        a.sticks[:, :, 0], [[True, True], [False, False]]
    )  # tan 15° < 0.3 < tan 40°
    assert a.agree == 1.0 and a.failed == 0
    assert np.all(a.a_error[~a.sticks] < 0.05)
    assert set(a.files) == {"cells", "simulation.npz", "summary.md", "summary.json"}
    assert "Coulomb" in a.table
