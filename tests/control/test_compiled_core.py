"""The two backends of robokit.control.solve, the compiled core (robokit/control/_ddp.cpp) and the Python loop of
robokit.control.ddp, held to the same iterates: the same iterations, stopping reason and per-iteration steps,
costs to 1e-9 relative and trajectories to ~1e-7, on the ready-made problems (flat arms, continuous joints, a
free-flyer, under-actuated robots, time-varying knots, control bounds) and on random problems with every cost
the core evaluates; the backend option and the covering test; the refusal of a stale core; the core's own checks
of what it is given."""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from robokit import control
from robokit.control import _compiled, problems
from robokit.control.ddp import SOLVER_CLASSES
from robokit.control.solve import initial_guess
from robokit.errors import InvalidArgument
from robokit.results import OCPResult
from tests.conftest import cached_robot

core = _compiled.CORE
needs_core = pytest.mark.skipif(core is None, reason=f"compiled core: {_compiled.COMPILED_CORE}")


def _python(
    problem: control.ShootingProblem, solver: str, options: control.SolverOptions, guess: Any
) -> OCPResult:
    xs, us = guess
    return SOLVER_CLASSES[solver](problem, options).solve(xs, us)


def _compiled_solve(
    problem: control.ShootingProblem, solver: str, options: control.SolverOptions, guess: Any
) -> OCPResult:
    assert _compiled.uncovered(problem, solver) is None
    xs, us = guess
    return _compiled.compiled_solve(problem, solver, options, xs, us)


def assert_same(py: OCPResult, cc: OCPResult, *, cost_rtol: float = 1e-9, traj_atol: float = 1e-7) -> None:
    """The same iterates (module docstring)."""
    assert (cc.iterations, cc.converged, cc.reason, cc.solver) == (
        py.iterations,
        py.converged,
        py.reason,
        py.solver,
    )
    assert cc.xs.shape == py.xs.shape and cc.us.shape == py.us.shape and cc.gains.shape == py.gains.shape
    assert abs(cc.cost - py.cost) <= cost_rtol * abs(py.cost)
    np.testing.assert_allclose(cc.xs, py.xs, rtol=0.0, atol=traj_atol)
    np.testing.assert_allclose(cc.us, py.us, rtol=0.0, atol=traj_atol * max(1.0, float(np.abs(py.us).max())))
    scale = max(1.0, float(np.abs(py.gains).max()))
    np.testing.assert_allclose(cc.gains, py.gains, rtol=0.0, atol=1e-5 * scale)
    assert set(cc.history) == set(py.history)
    for key in py.history:
        assert len(cc.history[key]) == len(py.history[key])
    np.testing.assert_array_equal(cc.history["step"], py.history["step"])
    np.testing.assert_array_equal(cc.history["regularization"], py.history["regularization"])
    # (on the way the iterates may part by ~1e-6 where the problem is ill-conditioned; they meet at the end)
    np.testing.assert_allclose(cc.history["cost"], py.history["cost"], rtol=1e-5)
    assert cc.feasibility == pytest.approx(py.feasibility, abs=1e-12)
    for arr in (cc.xs, cc.us, cc.gains, *cc.history.values()):
        assert not arr.flags.writeable


def _crocoddyl_guess(problem: control.ShootingProblem) -> tuple[np.ndarray, np.ndarray]:
    """Crocoddyl's default init: xs = the state's zero repeated, us = 0."""
    T = problem.horizon
    return np.tile(problem.state.zero(), (T + 1, 1)), np.zeros((T, problem.nu))


#: problem, its builder's options, solver, guess ("crocoddyl" or None: control.solve's default)
CASES = [
    ("kinova_reach", {}, "fddp", "crocoddyl"),  # the benchmark: continuous joints, 72 iterations
    ("kinova_reach", {"horizon": 40}, "fddp", None),
    ("double_pendulum_swing_up", {}, "fddp", "crocoddyl"),  # under-actuated (S = [[1], [0]])
    ("double_pendulum_swing_up", {}, "ilqr", None),
    ("panda_reach", {}, "box_ddp", None),  # torque limits active
    ("pendulum_swing_up", {}, "box_ddp", None),
    ("ur5_path", {"horizon": 50}, "fddp", None),  # time-varying knots
    ("quadrotor_reach", {}, "fddp", None),  # a free-flyer: x on SE(3) × R⁶, four thrusters
]


@needs_core
@pytest.mark.parametrize(("name", "kwargs", "solver", "guess"), CASES)
def test_the_backends_give_the_same_iterates(
    name: str, kwargs: dict[str, Any], solver: str, guess: Any
) -> None:
    problem = problems.PROBLEMS[name](**kwargs)
    start = _crocoddyl_guess(problem) if guess == "crocoddyl" else initial_guess(problem)
    options = control.SolverOptions()
    py = _python(problem, solver, options, start)
    cc = _compiled_solve(problem, solver, options, start)
    assert py.converged
    assert_same(py, cc)


@needs_core
def test_the_kinova_benchmark_reproduces_crocoddyls_iterations() -> None:
    """Crocoddyl's arm example from its init: 72 iterations, cost 8.125078 (its reference log)."""
    problem = problems.kinova_reach()
    res = control.solve(problem, init=_crocoddyl_guess(problem), backend="compiled")
    assert res.converged and res.iterations == 72
    assert res.cost == pytest.approx(8.125078, abs=1e-6)


# -- random problems with every cost the core evaluates -----------------------------------------------------


def _ur5_every_cost(rng: np.random.Generator, T: int, integrator: str = "euler") -> control.ShootingProblem:
    """UR5 (revolute joints, nq = nv: the periodic cost applies): two alternating knots with random targets,
    weights and control bounds, and every covered cost."""
    robot = cached_robot("ur5")
    dyn = control.ForwardDynamics(robot, dt=0.02, integrator=integrator)
    S, nv, nu = dyn.state, robot.nv, dyn.nu
    q0 = robot.q0 + 0.3 * rng.uniform(-1.0, 1.0, nv)
    x0 = np.concatenate([q0, 0.2 * rng.normal(size=nv)])
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    M0 = robot.data.oMf[robot.frame_id("tool0")]
    p0 = robot.data.oMf[robot.frame_id("wrist_2_link")].translation

    def knot(lim: float) -> control.Knot:
        target = M0 * pin.exp6(0.2 * rng.normal(size=6))
        costs = [
            control.FramePlacementCost(
                robot, "tool0", target, weights=rng.uniform(0.5, 2.0, 6), weight=rng.uniform(1, 10)
            ),
            control.FrameTranslationCost(robot, "wrist_2_link", p0 + 0.1 * rng.normal(size=3), weight=2.0),
            control.FrameVelocityCost(robot, "tool0", 0.1 * rng.normal(size=6), weights=rng.uniform(0, 1, 6)),
            control.CoMPositionCost(robot, rng.normal(size=3) * 0.1, weights=[1.0, 0.5, 2.0], weight=0.5),
            control.JointLimitCost(robot, lower=q0 - 0.2, upper=q0 + 0.2, velocity=True, weight=10.0),
            control.StateCost(
                S, x0 + 0.1 * rng.normal(size=2 * nv), weights=rng.uniform(0, 1, 2 * nv), weight=0.1
            ),
            control.ControlCost(nu, rng.normal(size=nu), weights=rng.uniform(0.5, 1, nu), weight=1e-3),
            control.ControlLimitCost(nu, -5.0 * np.ones(nu), 5.0 * np.ones(nu), weight=1.0),
            control.PeriodicStateCost(S, weights=rng.uniform(0, 1, 3 * nv), weight=1e-2),
        ]
        return control.Knot(dyn, costs, lower=-lim * np.ones(nu), upper=lim * np.ones(nu))

    a, b = knot(60.0), knot(40.0)
    terminal = [
        control.FramePlacementCost(robot, "tool0", M0 * pin.exp6(0.1 * rng.normal(size=6)), weight=100.0),
        control.StateCost(S, x0, weights=np.r_[np.zeros(nv), np.ones(nv)], weight=1.0),
        control.PeriodicStateCost(S, weights=rng.uniform(0, 1, 3 * nv)),
        control.JointLimitCost(robot, lower=q0 - 0.2, upper=q0 + 0.2, weight=10.0),
        control.CoMPositionCost(robot, np.zeros(3), weight=0.1),
        control.FrameVelocityCost(robot, "tool0", weight=1.0),
    ]
    return control.ShootingProblem(x0, [a if t % 2 else b for t in range(T)], terminal)


def _quadrotor_every_cost(rng: np.random.Generator, T: int) -> control.ShootingProblem:
    """Hector (a free-flyer: ⊖ and ⊕ on SE(3), their Jacobians) with the costs that apply to it."""
    robot = cached_robot("hector")
    dyn = control.ForwardDynamics(robot, dt=0.02, actuation=problems.quadrotor_actuation())
    S = dyn.state
    q0 = pin.integrate(robot.model, pin.neutral(robot.model), 0.1 * rng.normal(size=6))
    q0[2] += 1.0
    x0 = np.concatenate([q0, 0.1 * rng.normal(size=6)])
    xref = np.concatenate([pin.integrate(robot.model, q0, 0.3 * rng.normal(size=6)), np.zeros(6)])
    frame = robot.model.frames[2].name
    goal = pin.SE3(pin.exp3(0.2 * rng.normal(size=3)), np.array([1.0, 0.2, 1.4]))
    run = [
        control.FramePlacementCost(robot, frame, goal, weights=rng.uniform(0.5, 2, 6)),
        control.FrameTranslationCost(robot, frame, [0.5, 0.0, 1.2], weight=0.5),
        control.FrameVelocityCost(robot, frame, weights=rng.uniform(0, 1, 6), weight=0.1),
        control.CoMPositionCost(robot, [0.8, 0.1, 1.3], weight=0.2),
        control.StateCost(S, xref, weights=rng.uniform(0, 1, 12), weight=1e-2),
        control.ControlCost(4, np.full(4, 4.0), weight=1e-3),
        control.ControlLimitCost(4, np.zeros(4), np.full(4, 8.0), weight=1.0),
    ]
    knot = control.Knot(dyn, run, lower=np.zeros(4), upper=np.full(4, 10.0))
    terminal = [
        control.FramePlacementCost(robot, frame, goal, weight=1e2),
        control.StateCost(S, xref, weight=1.0),
    ]
    return control.ShootingProblem(x0, knot, terminal, horizon=T)


def _kinova_every_cost(rng: np.random.Generator, T: int) -> control.ShootingProblem:
    """Kinova (three continuous joints: nq = 9, nv = 6; joint limits on the bounded ones only)."""
    robot = cached_robot("kinova")
    dyn = control.ForwardDynamics(robot, dt=0.01)
    S = dyn.state
    q0 = robot.reference_configurations["arm_up"]
    x0 = np.concatenate([q0, 0.1 * rng.normal(size=6)])
    frame = "j2s6s200_end_effector"
    run = [
        control.FramePlacementCost(robot, frame, pin.SE3(np.eye(3), np.array([0.5, 0.2, 0.5]))),
        control.FrameVelocityCost(robot, frame, weight=0.1),
        control.JointLimitCost(robot, velocity=True, weight=5.0),
        control.StateCost(S, x0, weights=rng.uniform(0, 1, 12), weight=0.1),
        control.ControlCost(6, weight=0.1),
        control.CoMPositionCost(robot, [0.0, 0.0, 0.5], weight=0.1),
    ]
    return control.ShootingProblem(x0, control.Knot(dyn, run), run[:3], horizon=T)


RANDOM = {
    "ur5": lambda rng: _ur5_every_cost(rng, 16),
    "ur5_rk4": lambda rng: _ur5_every_cost(rng, 12, "rk4"),
    "quadrotor": lambda rng: _quadrotor_every_cost(rng, 16),
    "kinova": lambda rng: _kinova_every_cost(rng, 16),
}


@needs_core
@pytest.mark.parametrize("solver", ["fddp", "box_ddp", "ilqr"])
@pytest.mark.parametrize("name", list(RANDOM))
def test_every_covered_cost_gives_the_same_iterates(name: str, solver: str) -> None:
    problem = RANDOM[name](np.random.default_rng(14))
    options = control.SolverOptions(max_iterations=8)
    for guess in (initial_guess(problem), _crocoddyl_guess(problem)):
        py = _python(problem, solver, options, guess)
        cc = _compiled_solve(problem, solver, options, guess)
        assert py.iterations >= 1
        assert_same(py, cc)


@needs_core
def test_max_iterations_zero_evaluates_the_guess() -> None:
    problem = problems.pendulum_swing_up(horizon=20)
    options = control.SolverOptions(max_iterations=0)
    guess = initial_guess(problem)
    assert_same(_python(problem, "fddp", options, guess), _compiled_solve(problem, "fddp", options, guess))


@needs_core
def test_a_diverging_guess_ends_the_same_way() -> None:
    """iLQR from Crocoddyl's init on the Kinova: the rollout of u = 0 from the state's zero diverges; both backends
    stop before the first iteration with the same reason, history and trajectory (held at its last finite
    state)."""
    problem = problems.kinova_reach(horizon=100)
    guess = _crocoddyl_guess(problem)
    options = control.SolverOptions()
    py, cc = _python(problem, "ilqr", options, guess), _compiled_solve(problem, "ilqr", options, guess)
    assert (cc.iterations, cc.converged, cc.reason) == (py.iterations, py.converged, py.reason)
    assert (cc.iterations, cc.converged) == (0, False) and "diverges" in cc.reason
    assert cc.cost == py.cost == np.inf and np.isnan(cc.feasibility) and np.isnan(py.feasibility)
    assert np.all(np.isfinite(cc.xs))
    np.testing.assert_array_equal(cc.xs, py.xs)
    np.testing.assert_array_equal(cc.us, py.us)
    for key in py.history:
        np.testing.assert_array_equal(cc.history[key], py.history[key])


@needs_core
def test_the_time_limit_stops_both_backends() -> None:
    problem = problems.double_pendulum_swing_up(horizon=30)
    options = control.SolverOptions(time_limit=1e-9)
    guess = initial_guess(problem)
    for res in (_python(problem, "fddp", options, guess), _compiled_solve(problem, "fddp", options, guess)):
        assert (res.reason, res.iterations, res.converged) == ("time_limit", 0, False)


@needs_core
def test_the_callback_sees_the_same_iterations() -> None:
    problem = problems.double_pendulum_swing_up(horizon=40)
    seen: dict[str, list[tuple[int, float, np.ndarray, np.ndarray]]] = {"python": [], "compiled": []}
    for backend, calls in seen.items():

        def callback(it: int, xs: np.ndarray, us: np.ndarray, cost: float, calls: list[Any] = calls) -> None:
            calls.append((it, cost, xs.copy(), us.copy()))

        control.solve(problem, backend=backend, max_iterations=6, callback=callback)
    py, cc = seen["python"], seen["compiled"]
    assert [c[0] for c in cc] == [c[0] for c in py] == list(range(1, 7))
    for (_, cp, xp, up), (_, ccost, xc, uc) in zip(py, cc, strict=True):
        assert ccost == pytest.approx(cp, rel=1e-9)
        np.testing.assert_allclose(xc, xp, atol=1e-8)
        np.testing.assert_allclose(uc, up, atol=1e-8)


@needs_core
def test_a_callback_that_raises_stops_the_compiled_solve() -> None:
    def callback(it: int, xs: np.ndarray, us: np.ndarray, cost: float) -> None:
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        control.solve(problems.pendulum_swing_up(horizon=10), backend="compiled", callback=callback)


# -- the backend option, the covering test ------------------------------------------------------------------


@needs_core
def test_auto_runs_the_core_where_it_covers_the_problem() -> None:
    problem = problems.ur5_path(horizon=20)
    auto = control.solve(problem)
    compiled = control.solve(problem, backend="compiled")
    python = control.solve(problem, backend="python")
    assert auto.iterations == compiled.iterations == python.iterations
    np.testing.assert_array_equal(auto.xs, compiled.xs)  # the same backend: the same numbers
    np.testing.assert_allclose(compiled.xs, python.xs, atol=1e-9)


def test_an_unknown_backend_is_a_typed_error() -> None:
    with pytest.raises(InvalidArgument, match="backend"):
        control.solve(problems.pendulum_swing_up(horizon=5), backend="cuda")


@pytest.mark.parametrize(
    ("build", "solver", "why"),
    [
        (lambda: problems.pendulum_swing_up(horizon=5), "ddp", "second-order"),
        (lambda: problems.panda_reach(horizon=5, obstacle=True), "fddp", "CollisionCost"),
        (
            lambda: control.ShootingProblem(
                np.zeros(2), control.Knot(control.LinearDynamics(np.eye(2), np.ones((2, 1)))), [], horizon=3
            ),
            "fddp",
            "robot's state",
        ),
    ],
)
def test_what_the_core_does_not_cover_runs_in_python(build: Any, solver: str, why: str) -> None:
    problem = build()
    assert why in (_compiled.uncovered(problem, solver) or "")
    with pytest.raises(InvalidArgument, match=f"backend='compiled'.*{why}"):
        control.solve(problem, solver=solver, backend="compiled", max_iterations=1)
    auto = control.solve(problem, solver=solver, max_iterations=1)
    python = control.solve(problem, solver=solver, max_iterations=1, backend="python")
    np.testing.assert_array_equal(auto.xs, python.xs)


def test_a_subclassed_cost_or_dynamics_is_not_covered() -> None:
    robot = cached_robot("double_pendulum")

    class Effort(control.ControlCost):
        pass

    class Dyn(control.ForwardDynamics):
        pass

    dyn = control.ForwardDynamics(robot, dt=0.01)
    p1 = control.ShootingProblem(np.zeros(4), control.Knot(dyn, [Effort(2)]), [], horizon=3)
    assert "Effort" in (_compiled.uncovered(p1, "fddp") or "")
    p2 = control.ShootingProblem(
        np.zeros(4), control.Knot(Dyn(robot, dt=0.01), [control.ControlCost(2)]), [], horizon=3
    )
    assert "Dyn" in (_compiled.uncovered(p2, "fddp") or "")
    other = control.ForwardDynamics(robot, dt=0.01, actuation=[[1.0], [0.0]])
    mixed = [
        control.Knot(other, [control.ControlCost(1)]),
        control.Knot(
            control.ForwardDynamics(robot, dt=0.01, actuation=[[0.0], [1.0]]), [control.ControlCost(1)]
        ),
    ]
    p3 = control.ShootingProblem(np.zeros(4), mixed, [])
    assert "actuation" in (_compiled.uncovered(p3, "fddp") or "")


def test_compiled_without_the_core_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_compiled, "CORE", None)
    monkeypatch.setattr(_compiled, "COMPILED_CORE", "not available (test)")
    problem = problems.pendulum_swing_up(horizon=10)
    with pytest.raises(InvalidArgument, match="not available"):
        control.solve(problem, backend="compiled")
    assert control.solve(problem).converged  # "auto": the Python loop


@needs_core
def test_a_core_built_for_another_pinocchio_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pin, "__version__", "0.0.1")
    loaded, status = _compiled.load_core()
    assert loaded is None and "built against Pinocchio" in status and "0.0.1" in status


@needs_core
def test_a_core_with_another_interface_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(core, "API_VERSION", _compiled._CORE_API + 1)
    loaded, status = _compiled.load_core()
    assert loaded is None and "another robokit/control/_ddp.cpp" in status


def test_compiled_core_says_which_backend_runs() -> None:
    module = importlib.import_module("robokit.control.solve")  # (control.solve is the function)
    assert module.COMPILED_CORE == _compiled.COMPILED_CORE
    assert ("robokit.control._ddp, built against" in _compiled.COMPILED_CORE) == (core is not None)


# -- the core's own checks of what it is given ----------------------------------------------------------------


def _raw_call(problem: control.ShootingProblem, **change: Any) -> Any:
    knots, index, terminal, S = _compiled.marshal(problem)
    T, nx, nu, ndx = problem.horizon, problem.nx, problem.nu, problem.ndx
    xs, us = initial_guess(problem)
    args: dict[str, Any] = dict(
        model=problem.state.model,
        knots=knots,
        index=index,
        terminal=terminal,
        actuation=S,
        x0=np.array(problem.x0),
        settings=(5, 1e-9, 1e-9, 1e-9, 1e9, 10.0, 0.1, 0.01, np.inf, 1),
        line_search=np.array([1.0, 0.5]),
        variant=1,
        xs=np.array(xs),
        us=np.array(us),
        K=np.zeros((T, nu, ndx)),
        report=None,
    )
    assert xs.shape == (T + 1, nx)
    args.update(change)
    return core.solve(*args.values())  # in the order of the core's signature


@needs_core
@pytest.mark.parametrize(
    ("change", "error", "match"),
    [
        ({"model": "kinova"}, TypeError, "pinocchio.Model"),
        ({"xs": np.zeros((3, 2))}, ValueError, "xs"),
        ({"us": np.zeros((10, 2), dtype=np.float32)}, TypeError, "float64"),
        ({"K": np.zeros(3)}, ValueError, "K"),
        ({"x0": np.zeros(3)}, ValueError, "x0"),
        ({"variant": 3}, ValueError, "variant"),
        ({"index": [0] * 9 + [5]}, ValueError, "knot index"),
        ({"index": []}, ValueError, "T must be"),
        ({"terminal": [(42, 0, np.ones(1), np.zeros(0))]}, ValueError, "unknown cost"),
        ({"terminal": [(0, 0, np.ones(3), np.zeros(2))]}, ValueError, "weights"),
        ({"terminal": [(1, 0, np.ones(1), np.zeros(1))]}, ValueError, "terminal"),
        ({"terminal": [(2, 10_000, np.ones(6), np.zeros(12))]}, ValueError, "frame"),
        ({"report": 3}, TypeError, "report"),
        ({"line_search": np.zeros(0)}, ValueError, "options"),
    ],
)
def test_the_core_checks_its_arguments(change: dict[str, Any], error: type[Exception], match: str) -> None:
    problem = problems.pendulum_swing_up(horizon=10)
    with pytest.raises(error, match=match):
        _raw_call(problem, **change)


@needs_core
def test_options_reach_the_core() -> None:
    """A different line search, regularisation and acceptance: the same iterates again."""
    problem = problems.double_pendulum_swing_up(horizon=40)
    options = control.SolverOptions(
        line_search=(1.0, 0.3, 0.1),
        regularization=1e-6,
        regularization_factor=4.0,
        accept=0.3,
        small_step=0.05,
    )
    guess = initial_guess(problem)
    options = dataclasses.replace(options, max_iterations=15)
    assert_same(_python(problem, "fddp", options, guess), _compiled_solve(problem, "fddp", options, guess))


@needs_core
@pytest.mark.parametrize("name", ["ur5", "quadrotor"])
def test_the_result_does_not_depend_on_the_threads(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The knots' derivatives on 1, 2 or 3 threads: bitwise the same solve."""
    problem = RANDOM[name](np.random.default_rng(3))
    options = control.SolverOptions(max_iterations=6)
    guess = initial_guess(problem)
    results = []
    for threads in (1, 2, 3):
        monkeypatch.setattr(_compiled, "THREADS", threads)
        results.append(_compiled_solve(problem, "fddp", options, guess))
    for res in results[1:]:
        np.testing.assert_array_equal(res.xs, results[0].xs)
        np.testing.assert_array_equal(res.us, results[0].us)
        np.testing.assert_array_equal(res.gains, results[0].gains)
        assert res.cost == results[0].cost and res.iterations == results[0].iterations


def test_the_threads_come_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROBOKIT_CONTROL_THREADS", "3")
    assert _compiled._threads() == 3
    monkeypatch.setenv("ROBOKIT_CONTROL_THREADS", "many")
    assert 1 <= _compiled._threads() <= 4
    monkeypatch.delenv("ROBOKIT_CONTROL_THREADS")
    assert 1 <= _compiled._threads() <= 4
