"""The ``ik`` benchmark topic: one quick run, its records well-formed, and the benchmark's own verdict checked.

No timed assertion: speeds are what the benchmark reports. The tests check the measurements' presence and
ranges, the verdict (a q outside the limits or off the tolerances is not counted, whatever the solver says),
the DLS baseline on easy targets, and how the summary turns the records into the issue's two targets. The peer
adapters themselves (discovery, missing peers, the chain URDF they read) are tested in test_bench_peers.py.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robokit import bench
from robokit.bench import ik, peers
from robokit.bench.ik import (
    LIMIT_TOLERANCE,
    MAX_ITERATIONS,
    POSITION_TOLERANCE,
    QUICK_TARGETS,
    ROBOTS,
    ROTATION_TOLERANCE,
    SOLVERS,
    check_solution,
    limit_violation,
    make_problem,
    summary,
)
from robokit.bench.peers import dls

Run = tuple[list[dict[str, object]], list[str], Path]
RATES = ("success_rate", "within_limits_rate", "within_tolerance_rate", "claimed_rate")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    lines: list[str] = []
    path = tmp_path_factory.mktemp("bench") / "ik.json"
    records = bench.run(["ik"], quick=True, progress=False, echo=lines.append, json_path=str(path))
    return records, lines, path


@pytest.fixture(scope="module")
def panda_problem() -> ik.Problem:
    return make_problem("panda", 20, np.random.default_rng(7))


def _metrics(r: dict[str, object]) -> dict[str, float]:
    m = r["metrics"]
    assert isinstance(m, dict)
    return m


# -- the quick run ------------------------------------------------------------------------------------------


def test_topic_is_registered() -> None:
    assert "ik" in bench.TOPICS
    assert "ik" in bench._topics() and "ik" in bench._summaries()


def test_records_are_well_formed(quick_run: Run) -> None:
    records, _, _ = quick_run
    assert records
    seen = set()
    for r in records:
        assert r["topic"] == "ik" and r["section"] == "4.1" and r["name"] == "inverse_kinematics", r
        assert r["robot"] in ROBOTS and r["impl"] in SOLVERS
        assert (r["robot"], r["impl"]) not in seen  # one record per robot and solver
        seen.add((r["robot"], r["impl"]))
        assert isinstance(r["note"], str) and f"{QUICK_TARGETS} targets on {r['robot']}" in r["note"]
        assert isinstance(r["median_s"], float) and math.isfinite(r["median_s"]) and r["median_s"] > 0.0
        violation = r["max_error"]  # the worst joint-limit violation of the returned q
        assert isinstance(violation, float) and violation >= 0.0
        m = _metrics(r)
        assert m["n_targets"] == QUICK_TARGETS
        for key in RATES:
            assert 0.0 <= m[key] <= 1.0, (key, r)
            assert m[key] * QUICK_TARGETS == pytest.approx(round(m[key] * QUICK_TARGETS))  # a count / n
        assert m["success_rate"] <= min(m["within_limits_rate"], m["within_tolerance_rate"])
        assert m["false_claims"] == int(m["false_claims"]) and 0 <= m["false_claims"] <= QUICK_TARGETS
        assert m["claimed_rate"] - m["false_claims"] / QUICK_TARGETS <= m["success_rate"] + 1e-12
        assert 0.0 < m["median_s"] <= m["p95_s"] and math.isfinite(m["p95_s"])
        if "iterations_median" in m:
            assert m["iterations_median"] >= 0.0
        if "restarts_mean" in m:
            assert 0.0 <= m["restarts_mean"] <= ik.MAX_RESTARTS + 1
    # the baseline runs on every robot
    assert {robot for robot, impl in seen if impl == "dls"} == set(ROBOTS)


def test_dls_reports_iterations_and_keeps_the_limits(quick_run: Run) -> None:
    records, _, _ = quick_run
    for r in records:
        if r["impl"] == "dls":
            m = _metrics(r)
            assert m["within_limits_rate"] == 1.0 and r["max_error"] == 0.0  # clamped into the box
            assert m["false_claims"] == 0.0  # its stopping rule is the verdict's tolerance
            assert 0.0 < m["iterations_median"] <= MAX_ITERATIONS * (ik.MAX_RESTARTS + 1)
            assert m["success_rate"] > 0.5


def test_peers_ran_or_were_skipped(quick_run: Run) -> None:
    records, lines, _ = quick_run
    text = "\n".join(lines)
    for solver in SOLVERS:
        ran = {str(r["robot"]) for r in records if r["impl"] == solver}
        if ran != set(ROBOTS):
            kind = "peer" if solver in ik.PEER_SOLVERS else "solver"
            assert f"{kind} {solver} skipped" in text, solver
            assert text.count(f"{kind} {solver} skipped") <= len(ROBOTS) - len(ran)  # one line, not per robot
            if solver in ik.PEER_SOLVERS:
                reason = peers.available(ik.PEER_SOLVERS[solver][0])
                if reason is not None:  # missing: the line says which and how to install the peers
                    assert f"peer {solver} skipped ({reason})" in text
                    assert peers.INSTALL_HINT in reason
        for r in records:
            if r["impl"] == solver and solver in ("mink", "rtb"):
                assert _metrics(r)["fk_error"] <= 1e-9  # checked before it ran


def test_summary_is_printed_with_the_targets(quick_run: Run) -> None:
    records, lines, _ = quick_run
    text = "\n".join(lines)
    assert "ik: success = within the joint limits" in text
    for robot in ROBOTS:
        assert f"{robot} ({QUICK_TARGETS} targets)" in text
    if any(r["impl"] == "robokit" and r["robot"] == "panda" for r in records):
        assert "target: 100 % success within limits on the Panda" in text
        rk = next(r for r in records if r["impl"] == "robokit" and r["robot"] == "panda")
        assert _metrics(rk)["target_success_met"] in (0.0, 1.0)
        assert _metrics(rk)["target_speed_met"] in (0.0, 1.0)
    else:
        assert "targets on the Panda: not evaluated" in text


def test_json_written(quick_run: Run) -> None:
    records, _, path = quick_run
    doc = json.loads(path.read_text())
    assert doc["quick"] is True and len(doc["records"]) == len(records)
    for r in doc["records"]:
        assert r["topic"] == "ik" and isinstance(r["metrics"]["success_rate"], float)


# -- the problem sets ---------------------------------------------------------------------------------------


def test_problem_sets_are_seeded_and_within_limits(panda_problem: ik.Problem) -> None:
    p = panda_problem
    again = make_problem("panda", 20, np.random.default_rng(7))
    np.testing.assert_array_equal(p.goals, again.goals)
    np.testing.assert_array_equal(p.starts, again.starts)
    np.testing.assert_array_equal(p.restarts, again.restarts)
    assert p.seeds == again.seeds
    model = p.robot.model
    assert model.nv == 7 and p.frame == "panda_hand"
    assert p.restarts.shape == (20, ik.MAX_RESTARTS, 7)
    for q in [*p.goals, *p.starts, *p.restarts.reshape(-1, 7)]:
        assert limit_violation(model, q) == 0.0
    for T, q in zip(p.targets, p.goals, strict=True):  # the targets are reachable: FK of the goals
        v = check_solution(model, p.frame_id, T, q)
        assert v.success and v.position_error < 1e-15 and v.rotation_error < 1e-12
    assert not np.allclose(p.goals, p.starts)


# -- the verdict -------------------------------------------------------------------------------------------


def test_a_q_outside_the_limits_is_not_counted(panda_problem: ik.Problem) -> None:
    p = panda_problem
    model, data = p.robot.model, p.robot.model.createData()
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for excess, counted in ((1e-6, False), (2 * LIMIT_TOLERANCE, False), (0.5 * LIMIT_TOLERANCE, True)):
        for j, side in ((3, hi), (5, lo)):
            q = p.goals[0].copy()
            q[j] = side[j] + (excess if side is hi else -excess)
            pin.framesForwardKinematics(model, data, q)
            target = data.oMf[p.frame_id].copy()  # the pose is exact: only the limits decide
            v = check_solution(model, p.frame_id, target, q)
            assert v.within_tolerance and v.position_error < 1e-15
            assert v.limit_violation == pytest.approx(excess, rel=1e-6)
            assert v.within_limits is counted and v.success is counted


def test_the_pose_tolerances_decide(panda_problem: ik.Problem) -> None:
    p = panda_problem
    model = p.robot.model
    q, T = p.goals[1], p.targets[1]
    rng = np.random.default_rng(3)
    for _ in range(5):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        for factor, ok in ((0.5, True), (2.0, False)):
            moved = pin.SE3(T.rotation, T.translation + factor * POSITION_TOLERANCE * u)
            v = check_solution(model, p.frame_id, moved, q)
            assert v.position_error == pytest.approx(factor * POSITION_TOLERANCE, rel=1e-9)
            assert v.within_limits and v.success is ok and v.rotation_error < 1e-12
            turned = pin.SE3(T.rotation @ pin.exp3(factor * ROTATION_TOLERANCE * u), T.translation)
            v = check_solution(model, p.frame_id, turned, q)
            assert v.rotation_error == pytest.approx(factor * ROTATION_TOLERANCE, rel=1e-9)
            assert v.success is ok and v.position_error < 1e-15


def test_malformed_q_is_never_a_solution(panda_problem: ik.Problem) -> None:
    p = panda_problem
    model = p.robot.model
    q = p.goals[2].copy()
    q[0] = np.nan
    for bad in (q, p.goals[2][:6], np.full(7, np.inf)):
        v = check_solution(model, p.frame_id, p.targets[2], bad)
        assert not v.success and not v.within_limits and v.limit_violation == math.inf


def test_limit_violation_ignores_unbounded_joints() -> None:
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "continuous")
    model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3])), "bounded")
    model.lowerPositionLimit[2], model.upperPositionLimit[2] = -1.0, 1.0
    model.lowerPositionLimit[:2], model.upperPositionLimit[:2] = -1.0, 1.0  # not position limits (cos, sin)
    q = np.array([-1.0, 0.0, 0.25])  # θ = π on the continuous joint: cos θ = −1, on the "limit"
    assert limit_violation(model, q) == 0.0
    q[2] = 1.5
    assert limit_violation(model, q) == pytest.approx(0.5)
    q[2] = -1.25
    assert limit_violation(model, q) == pytest.approx(0.25)


# -- the DLS baseline --------------------------------------------------------------------------------------


def test_dls_solves_easy_targets(panda_problem: ik.Problem) -> None:
    """From a start 0.1 rad away from a goal inside the limits, the plain DLS loop converges at its first start,
    in a few Gauss-Newton steps (more when the goal touches a limit: the clamp slows it there)."""
    p = panda_problem
    model, data = p.robot.model, p.robot.model.createData()
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    rng = np.random.default_rng(11)
    iterations = []
    for T, goal in zip(p.targets, p.goals, strict=True):
        start = np.clip(goal + rng.uniform(-0.1, 0.1, 7), lo, hi)
        out = dls.solve(model, data, p.frame_id, T, start)
        v = check_solution(model, p.frame_id, T, out.q)
        assert out.claimed and v.success, (v, out.iterations)
        assert out.restarts == 0 and out.iterations is not None and 0 < out.iterations <= MAX_ITERATIONS
        iterations.append(out.iterations)
    assert np.median(iterations) <= 6


def test_dls_fails_honestly_and_stays_in_the_limits(panda_problem: ik.Problem) -> None:
    p = panda_problem
    model, data = p.robot.model, p.robot.model.createData()
    far = pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.5]))  # 2 m away: out of the Panda's reach (~0.85 m)
    out = dls.solve(model, data, p.frame_id, far, p.starts[0], p.restarts[0][:2], max_iterations=30)
    assert not out.claimed and out.iterations == 3 * 30 and out.restarts == 2
    assert limit_violation(model, out.q) == 0.0  # clamped: it pushes into the limits, never past them
    assert not check_solution(model, p.frame_id, far, out.q).success


def test_dls_budget_caps_the_total_iterations(panda_problem: ik.Problem) -> None:
    p = panda_problem
    model, data = p.robot.model, p.robot.model.createData()
    far = pin.SE3(np.eye(3), np.array([0.0, 2.0, 0.5]))
    out = dls.solve(
        model, data, p.frame_id, far, p.starts[1], p.restarts[1], max_iterations=30, max_total_iterations=70
    )
    assert not out.claimed and out.iterations == 70 and out.restarts == 2  # 30 + 30 + 10 steps


def test_dls_restarts_when_an_attempt_fails(panda_problem: ik.Problem) -> None:
    p = panda_problem
    model, data = p.robot.model, p.robot.model.createData()
    # a first attempt with no step at all cannot converge from a far start; the restart at the goal does
    out = dls.solve(model, data, p.frame_id, p.targets[3], p.starts[3], p.goals[3][None, :], max_iterations=0)
    assert out.claimed and out.restarts == 1 and out.iterations == 0
    np.testing.assert_array_equal(out.q, p.goals[3])


# -- the targets in the summary ----------------------------------------------------------------------------


def _record(robot: str, impl: str, success: float, median: float) -> dict[str, object]:
    metrics = {"n_targets": 10.0, "success_rate": success, "claimed_rate": success, "median_s": median}
    return {"robot": robot, "impl": impl, "metrics": {**metrics, "p95_s": 2 * median}}


def test_summary_records_the_targets_as_facts() -> None:
    base = [
        _record("panda", "dls", 0.9, 1e-3),
        _record("panda", "pink_daqp", 1.0, 2e-3),
        _record("panda", "rtb", 1.0, 5e-4),
        _record("panda", "mink", 0.8, 1e-4),  # faster, but not at 100 %: not the comparison
        _record("ur5", "rtb", 1.0, 1e-5),  # another robot: not the comparison
    ]
    for success, median, success_met, speed_met in (
        (1.0, 4e-4, True, True),
        (1.0, 6e-4, True, False),
        (0.99, 4e-4, False, True),
    ):
        records = [*copy.deepcopy(base), _record("panda", "robokit", success, median)]
        text = summary(records)
        rk = _metrics(records[-1])
        assert rk["target_success_met"] == float(success_met) and rk["target_speed_met"] == float(speed_met)
        assert rk["baseline_median_s"] == rk["fastest_full_peer_median_s"] == 5e-4
        (target,) = records[-1]["targets"]  # type: ignore[misc]
        assert target["baseline"] == "rtb" and target["ratio"] == pytest.approx(median / 5e-4)
        assert target["met"] is speed_met
        assert ("MISSED" in text) is not (success_met and speed_met)
    # every robot's set has the two targets, against rtb's ik_LM where it reached 100 % (the baseline,
    # even when another peer at 100 % is faster), and the run's ratios are listed on one line
    records = [
        _record("ur5", "pink_daqp", 1.0, 1e-4),
        _record("ur5", "rtb", 1.0, 2e-4),
        _record("ur5", "robokit", 1.0, 3e-4),
        _record("talos", "rtb", 0.9, 1e-4),
        _record("talos", "pink_daqp", 1.0, 6e-4),
        _record("talos", "robokit", 1.0, 3e-4),
    ]
    text = summary(records)
    ur5, talos = _metrics(records[2]), _metrics(records[5])
    assert records[2]["targets"][0]["baseline"] == "rtb" and ur5["target_speed_met"] == 0.0  # type: ignore[index]
    assert ur5["baseline_median_s"] == 2e-4 and ur5["fastest_full_peer_median_s"] == 1e-4
    assert records[5]["targets"][0]["baseline"] == "pink_daqp" and talos["target_speed_met"] == 1.0  # type: ignore[index]
    assert "on the UR5" in text and "on the Talos arm" in text and "targets on the Panda" not in text
    assert "this run: ur5 1.50× rtb, talos 0.50× pink_daqp" in text
    # no peer at 100 %: nothing to compare with
    records = [_record("panda", "mink", 0.5, 1e-4), _record("panda", "robokit", 1.0, 1.0)]
    text = summary(records)
    rk = _metrics(records[-1])
    assert (
        rk["target_speed_met"] == 1.0 and rk["target_speed_vacuous"] == 1.0 and "targets" not in records[-1]
    )
    assert "no peer reached 100 %" in text
    assert "no peer ran" in summary([_record("ur5", "dls", 1.0, 1e-3), _record("ur5", "robokit", 1.0, 1e-3)])
    # without robokit the targets are not evaluated
    assert "not evaluated" in summary([_record("panda", "dls", 1.0, 1e-3)])
    assert summary([]) == ""
