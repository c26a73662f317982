"""The ``control`` benchmark topic and its Crocoddyl peer: the runner script (run in Crocoddyl's own environment),
the adapter that finds that environment and runs the runner, and a quick run of ``robokit bench control``.

Everywhere (CI has no Crocoddyl environment): the two fixtures are Crocoddyl's bundled examples written as
data, the runner imports nothing but the standard library, numpy, pinocchio and crocoddyl, the adapter reports
a missing or wrong environment with ``make peers-control`` and a failing runner as ``PeerFailed``, robokit's
``describe()`` of the two problems is the fixtures' problem, and ``--quick`` runs with the peer missing.
Where Crocoddyl's environment exists (``make peers-control``): the runner reproduces the examples' reference
logs (72 iterations, 8.125078; 53 iterations, 2.059e-02), reports bad problems one by one, and builds every cost
type as robokit defines it (robokit's cost on Crocoddyl's trajectory equals Crocoddyl's cost). No timed assertion.
"""

from __future__ import annotations

import ast
import contextlib
import io
import json
import math
import os
import stat
import sys
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from robokit import bench
from robokit.bench import control as bc
from robokit.bench import peers
from robokit.bench.peers import crocoddyl_
from robokit.errors import InvalidArgument, RobokitError

DATA = Path(__file__).parent / "data"
FIXTURES = ("kinova_reach", "double_pendulum_swing_up")
#: Crocoddyl 3.2.1's reference logs of its examples: iterations, final cost.
REFERENCE = {"kinova_reach": (72, 8.125078008410737), "double_pendulum_swing_up": (53, 0.020587508422885616)}
REQUIRED = ("topic", "name", "impl", "final_cost", "iterations", "median_s")

posix_only = pytest.mark.skipif(os.name == "nt", reason="the fake interpreters are shell scripts")


def _fixture(name: str) -> dict[str, Any]:
    doc: dict[str, Any] = json.loads((DATA / f"{name}.json").read_text(encoding="utf-8"))
    return doc


def _robots_dir() -> str:
    """example-robot-data's ``robots`` folder in robokit's environment (where the fixtures' relative URDFs are)."""
    from example_robot_data.robots_loader import getModelPath

    return str(getModelPath("kinova_description/robots/kinova.urdf"))


def _crocoddyl_reason() -> str | None:
    return crocoddyl_.available()


needs_crocoddyl = pytest.mark.skipif(
    _crocoddyl_reason() is not None, reason=f"no Crocoddyl environment: {_crocoddyl_reason()}"
)


# -- the fixtures: Crocoddyl's examples as data --------------------------------------------------------------


@pytest.mark.parametrize("name", FIXTURES)
def test_fixtures_are_problems_as_data(name: str) -> None:
    p = _fixture(name)
    assert p["name"] == name and p["horizon"] == 100
    assert set(p["model"]) >= {"urdf", "package_dirs", "free_flyer", "locked_joints", "gravity"}
    assert (DATA.parent.parent.parent / "tests").is_dir()  # the fixtures live in the checkout
    assert os.path.isfile(os.path.join(_robots_dir(), p["model"]["urdf"]))
    assert p["dynamics"] == {
        "type": "forward_dynamics",
        "dt": 0.01,
        "integrator": "euler",
        "actuation": None if name == "kinova_reach" else [[1.0], [0.0]],
    }
    kinds = {"state", "control", "frame_placement", "frame_translation", "frame_velocity", "com_position"}
    for cost in p["running_costs"] + p["terminal_costs"]:
        assert cost["type"] in kinds | {"periodic_state"} and cost["weight"] >= 0.0
    weights = {c["type"]: c["weight"] for c in p["running_costs"]}
    if name == "kinova_reach":
        assert weights == {"frame_placement": 1.0, "control": 0.1, "state": 0.1}
        assert (
            p["terminal_costs"][0]["weight"] == 1e3
            and p["terminal_costs"][0]["frame"] == "j2s6s200_end_effector"
        )
        assert np.allclose(np.asarray(p["terminal_costs"][0]["placement"])[:3, 3], [0.6, 0.2, 0.5])
        assert len(p["x0"]) == 15 and p["x0"][9:] == [0.0] * 6
    else:
        assert weights == {"control": 1e-4 / 1e-2, "periodic_state": 1e-5 / 1e-2}
        assert p["terminal_costs"][0]["weight"] == 100.0 and p["x0"] == [3.14, 0.0, 0.0, 0.0]
        assert p["running_costs"][1]["weights"] == [1.0] * 4 + [0.1] * 2


@pytest.mark.parametrize("name", FIXTURES)
def test_robokit_describes_the_fixtures_problem(name: str) -> None:
    """robokit's problem builders, as data, are Crocoddyl's examples (the JSON the benchmark sends)."""
    problems = pytest.importorskip("robokit.control.problems")
    problem = getattr(problems, name)()
    d = json.loads(json.dumps(problem.describe()))  # JSON as it is
    f = _fixture(name)
    assert d["name"] == name
    assert os.path.normpath(d["model"]["urdf"]).endswith(os.path.normpath(f["model"]["urdf"]))
    assert os.path.isabs(d["model"]["urdf"]) and os.path.isfile(d["model"]["urdf"])
    assert d["horizon"] == f["horizon"] and d["dynamics"] == f["dynamics"]
    assert np.allclose(d["x0"], f["x0"], rtol=0, atol=1e-12)
    assert np.allclose(d["model"]["gravity"], f["model"]["gravity"])
    assert not d["model"].get("free_flyer") and not d["model"].get("locked_joints")
    assert d.get("control_bounds") is None

    def by_type(costs: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
        out = {c["type"]: {k: v for k, v in c.items() if k != "hessian"} for c in costs}
        assert len(out) == len(costs)
        return out

    for key in ("running_costs", "terminal_costs"):
        mine, theirs = by_type(d[key]), by_type(f[key])
        assert set(mine) == set(theirs), key
        for kind, cost in theirs.items():
            for field, value in cost.items():
                got = mine[kind].get(field)
                if value is None or field in ("type", "frame"):
                    assert got == value or (value is None and got is None) or _zero_reference(field, got), (
                        key,
                        kind,
                        field,
                    )
                else:
                    assert np.allclose(got, value, rtol=1e-12, atol=1e-12), (key, kind, field, got, value)


def _zero_reference(field: str, value: Any) -> bool:
    """A null reference (Crocoddyl's default: zero) may be written out as zeros."""
    return field == "reference" and value is not None and not np.any(np.asarray(value))


def test_the_runner_imports_only_the_standard_library_numpy_pinocchio_and_crocoddyl() -> None:
    tree = ast.parse(crocoddyl_.RUNNER.read_text(encoding="utf-8"))
    modules = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            modules |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, "no relative import: the runner is a standalone script"
            modules.add(str(node.module).split(".")[0])
    allowed = set(sys.stdlib_module_names) | {"numpy", "pinocchio", "crocoddyl"}
    assert modules - allowed == set(), modules - allowed
    assert {"numpy", "pinocchio", "crocoddyl"} <= modules


# -- the adapter ---------------------------------------------------------------------------------------------


def test_the_topic_is_registered() -> None:
    assert "control" in bench.TOPICS and "control" in bench._topics() and "control" in bench._summaries()


def test_a_missing_environment_says_make_peers_control(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv(crocoddyl_.ENV_VAR, str(tmp_path / "no-python"))
    reason = crocoddyl_.available()
    assert reason is not None and "make peers-control" in reason and crocoddyl_.ENV_VAR in reason
    with pytest.raises(peers.PeerUnavailable) as info:
        crocoddyl_.find_python()
    assert isinstance(info.value, ImportError) and isinstance(info.value, RobokitError)
    with pytest.raises(peers.PeerUnavailable, match="make peers-control"):
        crocoddyl_.solve([_fixture("kinova_reach")])
    # without the variable: the checkout's .venv-crocoddyl, here absent
    monkeypatch.delenv(crocoddyl_.ENV_VAR)
    monkeypatch.setattr(crocoddyl_, "default_python", lambda: tmp_path / ".venv-crocoddyl" / "bin" / "python")
    reason = crocoddyl_.available()
    assert reason is not None and "make peers-control" in reason and ".venv-crocoddyl" in reason


def test_the_default_environment_is_in_the_checkout() -> None:
    root = Path(bench.__file__).resolve().parents[2]
    assert crocoddyl_.default_python().parent.parent == root / ".venv-crocoddyl"


def _fake_python(tmp_path: Path, name: str, versions: dict[str, str], runner: str) -> str:
    """A shell script standing for Crocoddyl's interpreter: ``-c`` (the check) prints ``versions``; anything
    else (the runner) runs ``runner``."""
    path = tmp_path / name
    path.write_text(
        f'#!/bin/sh\nif [ "$1" = "-c" ]; then echo \'{json.dumps(versions)}\'; exit 0; fi\n{runner}\n',
        encoding="utf-8",
    )
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


@posix_only
def test_an_environment_with_pinocchio_4_1_is_refused(tmp_path: Path) -> None:
    python = _fake_python(
        tmp_path, "py41", {"crocoddyl": "3.2.1", "pinocchio": "4.1.0", "numpy": "2.0"}, "exit 0"
    )
    reason = crocoddyl_.available(python)
    assert (
        reason is not None
        and "pinocchio 4.1.0" in reason
        and "4.0" in reason
        and "make peers-control" in reason
    )


@posix_only
def test_an_interpreter_without_crocoddyl_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "nocroco"
    path.write_text("#!/bin/sh\necho \"ModuleNotFoundError: No module named 'crocoddyl'\" >&2\nexit 1\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    reason = crocoddyl_.available(str(path))
    assert reason is not None and "No module named 'crocoddyl'" in reason and "make peers-control" in reason


@posix_only
@pytest.mark.parametrize(
    ("runner", "match"),
    [
        ("echo 'Segmentation fault' >&2; exit 139", "exit status 139"),
        ("echo 'not json'", "wrote no results"),
        ("echo '{\"results\": []}'", "1 problems sent"),
    ],
)
def test_a_failing_runner_is_peer_failed(tmp_path: Path, runner: str, match: str) -> None:
    versions = {"crocoddyl": "3.2.1", "pinocchio": "4.0.0", "numpy": "2.0"}
    python = _fake_python(tmp_path, f"py{abs(hash(runner))}", versions, runner)
    assert crocoddyl_.environment(python).pinocchio == "4.0.0"
    with pytest.raises(crocoddyl_.PeerFailed, match=match) as info:
        crocoddyl_.solve([_fixture("kinova_reach")], python=python)
    assert isinstance(info.value, RobokitError) and isinstance(info.value, RuntimeError)


@posix_only
def test_the_runner_is_sent_the_request_on_stdin(tmp_path: Path) -> None:
    """The adapter's request (the problems and the options) is what the runner reads; its answer is returned."""
    versions = {"crocoddyl": "3.2.1", "pinocchio": "4.0.0", "numpy": "2.0"}
    seen = tmp_path / "request.json"
    answer = json.dumps({"results": [{"name": "kinova_reach", "final_cost": 1.0}]})
    python = _fake_python(tmp_path, "echo", versions, f"cat > {seen}; echo '{answer}'")
    out = crocoddyl_.solve(
        [_fixture("kinova_reach")],
        solver="box_fddp",
        repeats=3,
        max_iterations=7,
        python=python,
        threshold=1e-8,
    )
    assert out == [{"name": "kinova_reach", "final_cost": 1.0}]
    sent = json.loads(seen.read_text())
    assert sent["problems"] == [_fixture("kinova_reach")]
    assert (sent["solver"], sent["repeats"], sent["max_iterations"], sent["threshold"], sent["nthreads"]) == (
        "box_fddp",
        3,
        7,
        1e-8,
        1,
    )


def test_the_request_is_validated() -> None:
    doc = crocoddyl_.request([_fixture("kinova_reach")], solver="fddp")
    assert json.loads(json.dumps(doc)) == doc and doc["repeats"] == 5 and doc["max_iterations"] == 200
    with pytest.raises(InvalidArgument):
        crocoddyl_.request([], solver="lbfgs")
    with pytest.raises(InvalidArgument):
        crocoddyl_.request([], repeats=0)
    with pytest.raises(InvalidArgument):
        crocoddyl_.request([{**_fixture("kinova_reach"), "solver": "sqp"}])
    with pytest.raises(InvalidArgument):
        crocoddyl_.request([], threshold=-1.0)


def test_the_solvers_of_a_problem() -> None:
    class Bounded:
        has_bounds = True

    assert (bc.robokit_solver(Bounded()), bc.crocoddyl_solver(Bounded())) == ("box_ddp", "box_fddp")
    assert (bc.robokit_solver(object()), bc.crocoddyl_solver(object())) == ("fddp", "fddp")
    assert set(crocoddyl_.SOLVERS) >= {bc.crocoddyl_solver(Bounded()), bc.crocoddyl_solver(object())}


# -- the runner in Crocoddyl's environment -------------------------------------------------------------------


@needs_crocoddyl
def test_the_runner_reproduces_crocoddyls_reference_logs() -> None:
    problems = [_fixture(name) for name in FIXTURES]
    results = crocoddyl_.solve(problems, repeats=2, package_dirs=[_robots_dir()])
    for name, r in zip(FIXTURES, results, strict=True):
        iterations, cost = REFERENCE[name]
        assert r["name"] == name and "error" not in r, r
        assert r["iterations"] == iterations and r["converged"] is True
        assert r["final_cost"] == pytest.approx(cost, rel=1e-9)
        assert r["crocoddyl"] == "3.2.1" and r["pinocchio"].startswith("4.0.")
        assert len(r["times"]) == 2 and r["median_s"] > 0 and r["nthreads"] == 1
        assert np.asarray(r["xs"]).shape == (101, len(problems[FIXTURES.index(name)]["x0"]))
        assert np.allclose(r["xs"][0], problems[FIXTURES.index(name)]["x0"])


@needs_crocoddyl
def test_the_runner_reports_bad_problems_one_by_one() -> None:
    good = _fixture("double_pendulum_swing_up")
    frame = _fixture("kinova_reach")
    frame["terminal_costs"][0]["frame"] = "no_such_frame"
    bounds = {**good, "name": "bounds", "control_bounds": {"lower": [1.0], "upper": [-1.0]}}
    horizon = {**good, "name": "horizon", "horizon": 0}
    weight = {**good, "name": "weight", "terminal_costs": [{**good["terminal_costs"][0], "weight": -1.0}]}
    size = {**good, "name": "size", "x0": [0.0, 0.0, 0.0]}
    results = crocoddyl_.solve(
        [frame, bounds, horizon, weight, size, good],
        repeats=1,
        max_iterations=3,
        package_dirs=[_robots_dir()],
    )
    errors = [r.get("error", "") for r in results]
    assert "no_such_frame" in errors[0]
    assert "lower > upper" in errors[1]
    assert "horizon" in errors[2]
    assert "weight" in errors[3]
    assert "x0" in errors[4]
    assert "error" not in results[5] and results[5]["iterations"] == 3 and results[5]["converged"] is False


@needs_crocoddyl
def test_the_runner_refuses_a_malformed_request() -> None:
    import subprocess

    python = crocoddyl_.environment().python
    proc = subprocess.run(
        [python, str(crocoddyl_.RUNNER)], input='{"problems": 3}', capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2 and "problems: a list is required" in proc.stderr and proc.stdout == ""


@needs_crocoddyl
def test_every_cost_type_means_the_same_in_crocoddyl() -> None:
    """A short Panda problem (fingers locked, torque bounds) with every cost type the runner knows, built with
    robokit's classes: Crocoddyl's BoxFDDP solves its description, and robokit's cost of that problem on
    Crocoddyl's trajectory is Crocoddyl's cost."""
    control = pytest.importorskip("robokit.control")
    import pinocchio as pin

    from robokit import load

    robot = load("panda", locked_joints=("panda_finger_joint1", "panda_finger_joint2"))
    dyn = control.ForwardDynamics(robot, dt=0.02)
    x0 = np.concatenate([robot.q0, np.zeros(robot.nv)])
    hand = "panda_hand"
    target = pin.SE3(pin.utils.rpyToMatrix(np.pi, 0.0, 0.0), np.array([0.5, 0.1, 0.4]))
    nv = robot.nv
    running = [
        control.FramePlacementCost(robot, hand, target, weights=[1, 1, 1, 0.5, 0.5, 0.5], weight=1.0),
        control.FrameTranslationCost(robot, "panda_link4", [0.3, 0.0, 0.5], weight=0.5),
        control.FrameVelocityCost(robot, hand, np.zeros(6), weights=np.full(6, 0.1), weight=0.2),
        control.CoMPositionCost(robot, [0.1, 0.0, 0.4], weights=[1.0, 1.0, 0.0], weight=0.3),
        control.StateCost(dyn.state, x0, weights=np.r_[np.ones(nv), np.full(nv, 0.1)], weight=0.1),
        control.ControlCost(dyn.nu, np.full(dyn.nu, 0.5), weights=np.linspace(1.0, 2.0, dyn.nu), weight=1e-3),
    ]
    terminal = [control.FramePlacementCost(robot, hand, target, weight=100.0)]
    limit = np.asarray(robot.model.effortLimit, dtype=float)
    knot = control.Knot(dyn, running, lower=-limit, upper=limit)
    problem = control.ShootingProblem(x0, knot, terminal, horizon=10, name="every_cost")
    desc = json.loads(json.dumps(problem.describe()))
    assert {c["type"] for c in desc["running_costs"]} == {
        "frame_placement",
        "frame_translation",
        "frame_velocity",
        "com_position",
        "state",
        "control",
    }
    assert desc["control_bounds"] is not None and desc["model"]["locked_joints"]
    (r,) = crocoddyl_.solve([desc], solver="box_fddp", repeats=1, max_iterations=20)
    assert "error" not in r, r
    assert r["solver"] == "box_fddp" and r["iterations"] >= 1 and math.isfinite(r["final_cost"])
    us = np.asarray(r["us"])
    assert np.all(us <= limit + 1e-9) and np.all(us >= -limit - 1e-9)
    assert problem.cost(r["xs"], r["us"]) == pytest.approx(r["final_cost"], rel=1e-9)


# -- robokit bench control --quick, the peer missing ---------------------------------------------------------


@pytest.fixture(scope="module")
def quick_run(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[tuple[list[dict[str, object]], str, Path]]:
    pytest.importorskip("robokit.control.problems")
    from robokit.cli import main

    path = tmp_path_factory.mktemp("bench") / "control.json"
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out):
        mp.setenv(crocoddyl_.ENV_VAR, str(path.parent / "no-crocoddyl-python"))
        assert main(["bench", "control", "--quick", "--no-progress", "--json", str(path)]) == 0
    records = json.loads(path.read_text())["records"]
    yield records, out.getvalue(), path


def test_quick_run_without_crocoddyl_runs_robokit(
    quick_run: tuple[list[dict[str, object]], str, Path],
) -> None:
    records, text, path = quick_run
    assert records and {r["impl"] for r in records} <= {"robokit", "textbook"}
    for r in records:
        for key in REQUIRED:
            assert key in r, (key, r)
        assert r["topic"] == "control" and r["section"] == "8"
        assert isinstance(r["median_s"], float) and r["median_s"] > 0.0
        assert isinstance(r["iterations"], int) and isinstance(r["final_cost"], float)
    names = {r["name"] for r in records if r["impl"] == "robokit"}
    assert {"kinova_reach", "double_pendulum_swing_up"} <= names
    assert "peer crocoddyl skipped" in text and "make peers-control" in text
    assert "== bench control" in text and f"wrote {path}" in text


# -- the topic on a tiny problem: the textbook plumbing, and Crocoddyl's side where it is installed -----------


@pytest.fixture
def tiny_topic(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """The topic on one short problem (the pendulum — the double pendulum with its elbow locked —, T = 20,
    torque-limited: box-DDP against BoxFDDP) and a textbook twin standing for ``robokit.textbook.control``
    (the fast iLQR under the textbook's name)."""
    problems = pytest.importorskip("robokit.control.problems")
    from robokit import control

    def tiny() -> Any:
        return problems.pendulum_swing_up(horizon=20)

    monkeypatch.setattr(problems, "tiny", tiny, raising=False)
    monkeypatch.setattr(bc, "QUICK_PROBLEMS", ("tiny",))
    textbook = types.ModuleType("robokit.textbook.control")
    textbook.solve = lambda problem, *, init=None, max_iterations=200, tolerance=1e-9: control.solve(  # type: ignore[attr-defined]
        problem, solver="ilqr", init=init, max_iterations=max_iterations, tolerance=tolerance
    )
    monkeypatch.setitem(sys.modules, "robokit.textbook.control", textbook)
    yield


def _run_tiny() -> tuple[dict[tuple[str, str], dict[str, Any]], str]:
    lines: list[str] = []
    records = bench.run(["control"], quick=True, progress=False, echo=lines.append)
    return {(str(r["name"]), str(r["impl"])): r for r in records}, "\n".join(lines)


def test_the_textbook_is_compared_with_the_fast_ilqr(
    tiny_topic: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(crocoddyl_.ENV_VAR, "/no/crocoddyl/python")
    by, text = _run_tiny()
    assert set(by) == {("tiny", "robokit"), ("tiny", "textbook")}
    tb = by[("tiny", "textbook")]
    assert tb["solver"] == "ilqr" and tb["max_error"] == 0.0  # the same solver under two names
    m = tb["metrics"]
    assert m["cost_agreement"] == 0.0 and m["max_state_difference"] == 0.0 and m["ratio_to_fast_ilqr"] > 0
    assert "textbook iLQR vs control.solve(solver='ilqr') on tiny" in text


@needs_crocoddyl
def test_the_topic_compares_with_crocoddyl(tiny_topic: None) -> None:
    by, text = _run_tiny()
    rk, cr = by[("tiny", "robokit")], by[("tiny", "crocoddyl")]
    for r in (rk, cr):
        for key in REQUIRED:
            assert key in r
    assert (rk["solver"], cr["solver"]) == ("box_ddp", "box_fddp")
    assert cr["version"] == "3.2.1" and cr["median_s"] > 0 and rk["converged"] and cr["converged"]
    assert cr["metrics"]["cross_check_error"] <= bc.CROSS_CHECK
    assert rk["metrics"]["cost_agreement"] == pytest.approx(
        abs(rk["final_cost"] - cr["final_cost"]) / cr["final_cost"]
    )
    assert "cross-check: robokit's problem.cost on Crocoddyl's xs, us" in text
    assert "the problem definitions are the same" in text
