"""The ``planning`` benchmark topic: a tiny run writes valid JSON, its verdicts are computed on the paths (a
planner that claims a colliding path is caught), missing peers are skipped with their install command.

No timed assertion: only the presence and finiteness of the figures and the facts the benchmark checks on its
own paths (robokit's certified paths do not collide at the 0.005 rad re-check; a straight segment through an
obstacle does). The tiny run: two problems on the two Panda scenes (pyroboplan's only where it is installed),
one seed, robokit's RRT-Connect and lazy PRM (certified), RRT-Connect with the sampled check, and the peers.
"""

from __future__ import annotations

import json
import math
import sys
import types
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from robokit import bench
from robokit.bench import Case, peers
from robokit.bench import planning as bp
from robokit.planning import scenes

Run = tuple[list[dict[str, object]], list[str], Path]

TINY_SOLVERS = (
    "robokit_rrt_connect",
    "robokit_lazy_prm",
    "robokit_rrt_connect_sampled",
    *bp.PEER_SOLVERS,
)
RECORD_FIELDS = ("topic", "name", "section", "robot", "impl", "median_s", "ratio_to_baseline", "metrics")
METRICS = (
    "plans",
    "success_rate",
    "median_s",
    "p95_s",
    "length_median",
    "shortened_length_median",
    "colliding_raw",
    "colliding_shortened",
    "endpoint_errors",
    "recheck_resolution",
)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Run]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(bp, "QUICK_SCENES", ("pyroboplan_panda", "panda"))
        mp.setattr(bp, "QUICK_PROBLEMS", 2)
        mp.setattr(bp, "SOLVERS", TINY_SOLVERS)
        lines: list[str] = []
        path = tmp_path_factory.mktemp("bench") / "planning.json"
        records = bench.run(["planning"], quick=True, progress=False, echo=lines.append, json_path=str(path))
        yield records, lines, path


def _metrics(r: dict[str, object]) -> dict[str, float]:
    m = r["metrics"]
    assert isinstance(m, dict)
    return m


def test_the_topic_is_registered() -> None:
    assert "planning" in bench.TOPICS and "planning" in bench._topics() and "planning" in bench._summaries()


def test_records_and_json(tiny_run: Run) -> None:
    records, _, path = tiny_run
    assert records
    for r in records:
        for key in RECORD_FIELDS:
            assert key in r, (key, r)
        assert r["topic"] == "planning" and r["name"] == "plan" and r["section"] == "6.4"
        assert isinstance(r["median_s"], float) and math.isfinite(r["median_s"]) and r["median_s"] > 0.0
        m = _metrics(r)
        for key in METRICS:
            assert key in m, (key, r["impl"])
        assert m["plans"] == 2.0 and m["recheck_resolution"] == 0.005 and 0.0 <= m["success_rate"] <= 1.0
        assert (
            isinstance(r["note"], str)
            and "re-checked with raw pin.computeCollisions at 0.005 rad" in r["note"]
        )
    doc = json.loads(path.read_text())
    assert [(x["robot"], x["impl"]) for x in doc["records"]] == [(r["robot"], r["impl"]) for r in records]
    scenes_run = {str(r["robot"]) for r in records}
    assert "panda" in scenes_run
    assert ("pyroboplan_panda" in scenes_run) == (peers.available("pyroboplan") is None)


def test_robokit_paths_are_certified(tiny_run: Run) -> None:
    records, _, _ = tiny_run
    rows = [r for r in records if str(r["impl"]) in ("robokit_rrt_connect", "robokit_lazy_prm")]
    assert {str(r["impl"]) for r in rows} == {"robokit_rrt_connect", "robokit_lazy_prm"}
    for r in rows:
        m = _metrics(r)
        assert m["success_rate"] == 1.0, r["impl"]
        assert m["colliding_raw"] == 0.0 and m["colliding_shortened"] == 0.0 and m["endpoint_errors"] == 0.0
        assert m["shortened_length_median"] <= m["length_median"] + 1e-9
        assert m["checks_median"] > 0 and m["recheck_samples"] > 0
        assert m["configurations_median"] > 0 and m["pair_queries_median"] > 0


def test_summary_states_the_targets_and_the_skipped_peers(tiny_run: Run) -> None:
    records, lines, _ = tiny_run
    text = "\n".join(lines)
    assert "target: 100 % success within 10 s on panda — robokit_rrt_connect 100.0 %: met" in text
    assert "target: no colliding path at the 0.005 rad re-check on panda" in text
    assert "× VAMP" in text
    rk = next(r for r in records if r["robot"] == "panda" and r["impl"] == "robokit_rrt_connect")
    m = _metrics(rk)
    assert m["target_success_met"] == 1.0 and m["target_no_collision_met"] == 1.0
    assert m["vamp_ratio"] == pytest.approx(m["median_s"] / bp.VAMP_MEDIAN_S)
    if peers.available("ompl") is None:
        assert rk["targets"] and rk["targets"][0]["baseline"] == "ompl_rrt_connect"  # type: ignore[index]
        assert {"ompl_rrt_connect", "ompl_prm"} <= {str(r["impl"]) for r in records if r["robot"] == "panda"}
    else:
        assert "peer ompl_rrt_connect skipped (ompl is not importable" in text and peers.INSTALL_HINT in text
        assert "target: median at or below ompl_rrt_connect's on panda — ompl_rrt_connect did not run" in text
    if peers.available("pyroboplan") is not None:
        assert (
            f"scene pyroboplan_panda skipped (pyroboplan is not installed; {scenes.PYROBOPLAN_INSTALL}"
            in text
        )


# -- the verdict ------------------------------------------------------------------------------------------------


def test_recheck_finds_a_segment_through_an_obstacle() -> None:
    s = scenes.planar_scene()
    robot = s.robot
    a, b, c = np.array([0.3, 0.3]), np.array([0.65, 0.3]), np.array([0.3, 0.55])
    through = bp.recheck(robot, np.array([a, b]), a, b)
    assert through.colliding and through.segment == 0 and 0.0 < through.t < 1.0 and through.endpoints_ok
    detour = np.array([a, c, [0.65, 0.55], b])  # through the gap: free
    assert not bp.recheck(robot, detour, a, b).colliding
    assert not bp.recheck(robot, detour, a, c).endpoints_ok  # does not end at the goal
    empty = bp.recheck(robot, np.zeros((0, 2)), a, b)
    assert not empty.colliding and not empty.endpoints_ok
    # the samples are ≤ resolution apart: a 0.4 m segment at 0.005 → 80 intervals (the first sample is q₀)
    assert bp.recheck(robot, np.array([[0.3, 0.55], [0.7, 0.55]]), c, c).samples == 81


def _straight_line_peer(monkeypatch: pytest.MonkeyPatch) -> None:
    """A fake peer whose planner claims the straight segment start → goal: the benchmark must catch it."""

    def make_planner(space: object, **_: object) -> bp.Prepared:
        def solve(
            q_start: np.ndarray, q_goal: np.ndarray, seed: int, limit: float | None = None
        ) -> bp.Outcome:
            path = np.array([q_start, q_goal])
            return bp.Outcome(True, path, path, 1e-4, 0.0, 2, "")

        return bp.Prepared(solve, "fake_straight = start → goal, claimed free")

    module = types.ModuleType("robokit.bench.peers.fake_")
    module.make_planner = make_planner  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "robokit.bench.peers.fake_", module)
    monkeypatch.setitem(peers.ADAPTERS, "fake", ("fake_", "fake-peer"))
    monkeypatch.setitem(bp.PEER_SOLVERS, "fake_straight", ("fake", {"planner": "straight"}, None))


def test_a_planner_claiming_a_colliding_path_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    _straight_line_peer(monkeypatch)
    bp._skipped.clear()
    case = bp.run_scene(
        "planar", 3, 1, np.random.default_rng(0), solvers=("robokit_rrt_connect", "fake_straight"), rounds=1
    )
    assert isinstance(case, Case) and set(case.impls) == {"robokit_rrt_connect", "fake_straight"}
    fake, rk = case.metrics["fake_straight"], case.metrics["robokit_rrt_connect"]
    # every problem's straight segment collides (problems() keeps no free one): all 3 claimed paths collide
    assert fake["success_rate"] == 1.0 and fake["colliding_raw"] == 3.0 and fake["colliding_shortened"] == 3.0
    assert rk["success_rate"] == 1.0 and rk["colliding_raw"] == 0.0 and rk["colliding_shortened"] == 0.0
    assert case.baseline == "robokit_rrt_connect" and "fake_straight = start → goal" in case.note


def test_a_peer_that_cannot_plan_the_scene_is_skipped_with_why(monkeypatch: pytest.MonkeyPatch) -> None:
    def make_planner(space: object, **_: object) -> bp.Prepared:
        raise NotImplementedError("no SE(3) here")

    module = types.ModuleType("robokit.bench.peers.fake_")
    module.make_planner = make_planner  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "robokit.bench.peers.fake_", module)
    monkeypatch.setitem(peers.ADAPTERS, "fake", ("fake_", "fake-peer"))
    monkeypatch.setitem(bp.PEER_SOLVERS, "fake_se3", ("fake", {}, None))
    bp._skipped.clear()
    case = bp.run_scene("planar", 2, 1, np.random.default_rng(1), solvers=("robokit_rrt_connect", "fake_se3"))
    assert case is not None and set(case.impls) == {"robokit_rrt_connect"}
    assert bp._skip_lines(["planar"]) == ["peer fake_se3 skipped (NotImplementedError: no SE(3) here)"]


# -- missing peers -------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("peer", "module", "hint"),
    [
        ("ompl", "ompl", peers.INSTALL_HINT),
        ("pyroboplan", "pyroboplan", "pip install --no-deps pyroboplan==1.3.1"),
    ],
)
def test_a_missing_planning_peer_says_what_to_install(
    peer: str, module: str, hint: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in [
        m for m in sys.modules if m.startswith(f"{module}.")
    ]:  # its submodules, when imported already
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, module, None)
    monkeypatch.delitem(sys.modules, f"robokit.bench.peers.{peer}_", raising=False)
    reason = peers.available(peer)
    assert reason is not None and reason.startswith(f"{peer} is not importable (") and hint in reason
    assert peers.INSTALL_HINT in reason  # every peer's line names the extra too
    with pytest.raises(peers.PeerUnavailable):
        peers.adapter(peer)


def test_the_peers_are_registered() -> None:
    assert peers.ADAPTERS["ompl"] == ("ompl_", "ompl")
    assert peers.ADAPTERS["pyroboplan"] == ("pyroboplan_", "pyroboplan")
    assert set(bp.PEER_SOLVERS) == {"ompl_rrt_connect", "ompl_prm", "pyroboplan_rrt_connect"}
    assert bp.RECHECK_RESOLUTION == pytest.approx(bp.RESOLUTION / 10) == pytest.approx(0.005)
