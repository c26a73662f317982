"""The two backends of robokit.simulation.Simulator's rigid NCP step, the compiled step
(robokit/simulation/_step.cpp) and the Python loop, held to the same outcomes: trajectories, contacts, forces,
solver iterations and stick/slip on the cube drop, the incline and the 8-box stack; failures reported alike;
the backend option; the refusal of a stale step; and the step's own checks of what it is given.

Each backend runs on its own copy of the scene: Coal keeps a warm start of its GJK/EPA search in the detector's
GeometryData, so two runs on one robot see different detection histories (on boxes that touch face to face the
contact normals then differ at 1e-6 and the stack's trajectory with them)."""

from __future__ import annotations

import math
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from robokit.errors import InvalidArgument
from robokit.simulation import Simulator, _compiled, scenes
from robokit.simulation.scenes import incline_direction

core = _compiled.CORE
needs_core = pytest.mark.skipif(core is None, reason=f"compiled step: {_compiled.COMPILED_STEP}")

DT = 2e-3
SOLVERS = ("pinocchio_pgs", "pgs")


def _both(make, duration: float, **options):
    """The Python and the compiled run of a fresh copy of the scene each."""
    out = []
    for backend in ("python", "compiled"):
        robot, q0, v0 = make()
        sim = Simulator(robot, dt=DT, backend=backend, **options)
        assert sim.backend == backend
        out.append(sim.run(q0, v0, duration))
    return out


def _by_pair(p) -> tuple[np.ndarray, ...]:
    """Per collision pair (name "geomA|geomB"): the sorted points, penetrations and the sum of the forces. Coal
    may start a patch's polygon at another corner, and then PGS visits the corners in another order and shares
    the load of a redundant patch another way (the same total). The points apart (within the margin) that carry
    no force are left out: at the same state to 1e-16 the two detections once reported a separated box–box patch
    with 4 and with 5 vertices (a vertex twice, 7.8 mm apart, no force)."""
    pairs = np.array([n.split("#")[0] for n in p.names])
    acting = (p.penetration >= 0.0) | np.any(p.forces != 0.0, axis=1)
    out: tuple[list[np.ndarray], ...] = ([], [], [])
    for name in sorted(set(pairs)):
        k = (pairs == name) & acting
        order = np.lexsort(np.round(p.point[k] / 1e-3).T[::-1])
        out[0].append(p.point[k][order])
        out[1].append(p.penetration[k][order])
        out[2].append(p.forces[k].sum(axis=0, keepdims=True))
    return tuple(np.concatenate(x) if x else np.zeros(0) for x in out)


def _agree(a, b, *, q_tol: float, force_tol: float, patch_order: bool = True) -> None:
    assert a.success == b.success and a.reason == b.reason
    assert len(a) == len(b)
    np.testing.assert_allclose(b.q, a.q, atol=q_tol, rtol=0)
    np.testing.assert_allclose(b.v, a.v, atol=1e3 * q_tol, rtol=0)
    np.testing.assert_array_equal(b.t, a.t)
    np.testing.assert_array_equal(b.tau, a.tau)
    for pa, pb in zip(a.contacts, b.contacts, strict=True):
        if patch_order:
            assert pa.names == pb.names
            np.testing.assert_array_equal(pb.frame, pa.frame)
            np.testing.assert_array_equal(pb.other, pa.other)
            np.testing.assert_array_equal(pb.mu, pa.mu)
        else:  # the same pairs (see _by_pair)
            assert {n.split("#")[0] for n in pa.names} == {n.split("#")[0] for n in pb.names}
        if patch_order:
            xa, fa, da = pa.point, pa.forces, pa.penetration
            xb, fb, db = pb.point, pb.forces, pb.penetration
        else:
            (xa, da, fa), (xb, db, fb) = _by_pair(pa), _by_pair(pb)
        np.testing.assert_allclose(xb, xa, atol=q_tol, rtol=0)
        np.testing.assert_allclose(db, da, atol=q_tol, rtol=0)
        np.testing.assert_allclose(fb, fa, atol=force_tol, rtol=0)
    np.testing.assert_array_equal(b.converged, a.converged)
    np.testing.assert_allclose(b.penetration, a.penetration, atol=q_tol, rtol=0)
    assert a.backend == "python" and b.backend == "compiled"


@needs_core
@pytest.mark.parametrize("solver", SOLVERS)
def test_cube_drop_agrees(solver: str) -> None:
    """The drop from 10 cm: free fall, impact, rest on the 4 corners — the same states to 1e-12 m, the same
    contacts (names, points, forces), the same solver iterations."""
    a, b = _both(lambda: scenes.cube_drop(0.1), 0.2, solver=solver)
    assert a.success
    _agree(a, b, q_tol=1e-12, force_tol=1e-8)
    np.testing.assert_array_equal(b.iterations, a.iterations)
    assert len(b.contacts[-1].names) == 4
    np.testing.assert_allclose(b.contacts[-1].world_forces().sum(axis=0), [0, 0, 9.81], atol=1e-6)
    assert b.steps_per_s > 0 and (b.time_s > 0).all()


@needs_core
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(("theta", "sticks"), [(0.3, True), (0.6, False)])
def test_incline_agrees_on_stick_and_slip(solver: str, theta: float, sticks: bool) -> None:
    a, b = _both(lambda: scenes.box_on_incline(theta, mu=0.5), 0.2, solver=solver)
    _agree(a, b, q_tol=1e-9, force_tol=1e-6)
    d = incline_direction(theta)
    for r in (a, b):
        speed = r.v[len(r) // 2 :, :3] @ d
        assert (np.abs(speed).max() < 1e-6) == sticks


@needs_core
def test_eight_boxes_agree() -> None:
    """The 2×2×2 stack for 0.2 s (the fall, the bottom layer's impact, the top layer's) with robokit's PGS:
    the same contact pairs every step and states within 1e-6 (a box–box patch's points may come in another order:
    the same points, the same total force)."""
    a, b = _both(lambda: scenes.boxes(8), 0.2, solver="pgs")
    assert a.success
    _agree(a, b, q_tol=1e-6, force_tol=1e-2, patch_order=False)
    assert max(len(p.names) for p in b.contacts) >= 32


@needs_core
def test_eight_boxes_agree_until_the_boxes_touch_with_pinocchios_pgs() -> None:
    """Pinocchio's PGS (the default solver): the same contacts and states to 1e-9 up to the first box–box
    contact; after it the two runs stay within a millimetre (face-to-face touching boxes make Coal's normals
    sensitive at 1e-6 to rounding, and Pinocchio's relative stopping rule amplifies it)."""
    a, b = _both(lambda: scenes.boxes(8), 0.2)
    assert a.solver == b.solver == "pinocchio_pgs"
    touch = next(  # the first step with a box–box contact force ("box_i|box_j#k")
        k
        for k, p in enumerate(a.contacts)
        if any("|box_" in n and f[2] > 0.0 for n, f in zip(p.names, p.forces, strict=True))
    )
    np.testing.assert_allclose(b.q[: touch + 1], a.q[: touch + 1], atol=1e-9, rtol=0)
    for k in range(touch):
        assert a.contacts[k].names == b.contacts[k].names
    assert np.abs(b.q - a.q).max() < 1e-3
    assert b.success and b.converged.all()


@needs_core
@pytest.mark.parametrize(("scene", "duration"), [(scenes.solo12_standing, 0.1), (scenes.pendulum_wall, 0.9)])
def test_articulated_robots_agree(scene, duration: float) -> None:
    """Solo-12 standing on its four feet (a free flyer and its legs: J_c on the supports of each foot) and the
    double pendulum hitting the wall (a fixed base): the same trajectories to 1e-12."""
    a, b = _both(scene, duration)
    assert a.success and any(len(p.names) for p in b.contacts)
    _agree(a, b, q_tol=1e-12, force_tol=1e-8)


@needs_core
def test_a_controller_runs_the_compiled_step_each_step() -> None:
    """A Python controller: the compiled step once per step, the same trajectory as the Python loop."""

    def push(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = np.zeros(6)
        tau[0] = 3.0 if t > 0.05 else 0.0  # below μ m g = 4.9 N: the cube sticks
        return tau

    out = []
    for backend in ("python", "compiled"):
        robot, q0, v0 = scenes.cube_drop(0.06)
        out.append(Simulator(robot, dt=DT, backend=backend).run(q0, v0, 0.12, push))
    a, b = out
    _agree(a, b, q_tol=1e-12, force_tol=1e-8)
    assert b.tau[-1][0] == 3.0


@needs_core
def test_constant_torque_and_step_by_step() -> None:
    """A constant τ runs in one call; step() and run() give the same states; the simulator's time and state
    follow, reset() forgets the warm starts (the same run again)."""
    robot, q0, v0 = scenes.box_on_incline(0.3, mu=0.5)
    sim = Simulator(robot, dt=DT, backend="compiled")
    tau = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
    run = sim.run(q0, v0, 0.05, tau)
    assert sim.t == pytest.approx(0.05) and np.array_equal(sim.q, run.q[-1])
    np.testing.assert_array_equal(run.tau, np.tile(tau, (len(run), 1)))
    again = sim.run(q0, v0, 0.05, tau)
    np.testing.assert_array_equal(again.q, run.q)
    np.testing.assert_array_equal(again.iterations, run.iterations)
    sim.reset(q0, v0)
    for k in range(len(run) - 1):
        step = sim.step(tau)
        assert step.ok and step.t == pytest.approx((k + 1) * DT)
        np.testing.assert_allclose(step.q, run.q[k + 1], atol=1e-14, rtol=0)
        assert step.contacts.names == run.contacts[k].names
        assert step.iterations == run.iterations[k] and step.time_s > 0
    python = Simulator(robot, dt=DT, backend="python")
    python.reset(q0, v0)
    for _ in range(3):
        ps = python.step(tau)
    sim.reset(q0, v0)
    for _ in range(3):
        cs = sim.step(tau)
    assert ps.reason == cs.reason and ps.converged == cs.converged
    np.testing.assert_allclose(cs.q, ps.q, atol=1e-12, rtol=0)


@needs_core
@pytest.mark.parametrize(
    ("height", "options"),
    [
        (0.06, {"max_iterations": 1, "on_failure": "stop"}),  # the solver stops before converging
        (0.3, {"max_speed": 0.5}),  # the cube falls faster than that
        (0.06, {"max_iterations": 1, "on_failure": "stop", "solver": "pgs"}),
    ],
)
def test_failures_are_reported_alike(height: float, options: dict) -> None:
    a, b = _both(lambda: scenes.cube_drop(height), 0.3, **options)
    assert not a.success and not b.success
    assert b.reason == a.reason, (a.reason, b.reason)
    assert len(a) == len(b) and np.isfinite(b.q).all() and np.isfinite(b.v).all()
    np.testing.assert_allclose(b.q, a.q, atol=1e-12, rtol=0)
    # a failed step leaves the state where it was, and says why
    robot, q0, v0 = scenes.cube_drop(height)
    sim = Simulator(robot, dt=DT, backend="compiled", **options)
    sim.reset(q0, v0)
    for _ in range(200):
        step = sim.step()
        if not step.ok:
            break
    assert not step.ok and step.reason == b.reason
    np.testing.assert_array_equal(sim.q, b.q[-1])
    np.testing.assert_array_equal(step.q, b.q[-1])


@needs_core
def test_continue_goes_on_with_the_last_iterate() -> None:
    a, b = _both(lambda: scenes.cube_drop(0.05), 0.15, max_iterations=2, on_failure="continue")
    assert a.success and b.success and not b.converged.all()
    _agree(a, b, q_tol=1e-12, force_tol=1e-8)


@needs_core
def test_the_friction_registry_reaches_the_step() -> None:
    """μ from robokit.contact.set_friction, changed between runs: the compiled step reads the new μ (the
    contacts report it) and slides where the Python loop does."""
    from robokit.contact import set_friction

    out = []
    for backend in ("python", "compiled"):
        robot, q0, v0 = scenes.box_on_incline(0.3, mu=0.5)
        sim = Simulator(robot, dt=DT, backend=backend)
        sticks = sim.run(q0, v0, 0.05)
        set_friction(robot, 0.1)
        slides = sim.run(q0, v0, 0.05)
        out.append((sticks, slides))
    (a1, a2), (b1, b2) = out
    _agree(a1, b1, q_tol=1e-9, force_tol=1e-6)
    _agree(a2, b2, q_tol=1e-9, force_tol=1e-6)
    assert b1.contacts[-1].mu[0] == 0.5 and b2.contacts[-1].mu[0] == 0.1
    d = incline_direction(0.3)
    assert abs(b2.v[-1, :3] @ d) > 10 * abs(b1.v[-1, :3] @ d)


def test_the_backend_option() -> None:
    robot, _, _ = scenes.cube_drop(0.1)
    assert Simulator(robot, dt=DT, backend="python").backend == "python"
    assert Simulator(robot, dt=DT, model="soft").backend == "python"  # auto: not covered
    assert Simulator(robot, dt=DT, solver="admm").backend == "python"
    auto = Simulator(robot, dt=DT)
    assert auto.options.backend == "auto"
    assert auto.backend == ("python" if core is None else "compiled")
    with pytest.raises(InvalidArgument, match="backend"):
        Simulator(robot, dt=DT, backend="fast")
    with pytest.raises(InvalidArgument, match="backend"):
        Simulator(robot, dt=DT, backend=True)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="compiled step runs model"):
        Simulator(robot, dt=DT, model="relaxed", backend="compiled")
    with pytest.raises(InvalidArgument, match="not 'pinocchio_admm'"):
        Simulator(robot, dt=DT, solver="pinocchio_admm", backend="compiled")
    # the Python loop runs the models the compiled step does not cover
    result = Simulator(robot, dt=DT, model="soft").run(*scenes.cube_drop(0.1)[1:], 0.01)
    assert result.backend == "python"


def test_compiled_backend_without_the_step_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_compiled, "CORE", None)
    monkeypatch.setattr(_compiled, "COMPILED_STEP", "not available (test)")
    robot, _, _ = scenes.cube_drop(0.1)
    with pytest.raises(InvalidArgument, match="not available"):
        Simulator(robot, dt=DT, backend="compiled")
    assert Simulator(robot, dt=DT).backend == "python"


@needs_core
def test_a_stale_step_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(core, "PINOCCHIO_VERSION", "0.0.1")
    mod, why = _compiled.load_core()
    assert mod is None and "built against Pinocchio 0.0.1" in why
    monkeypatch.undo()
    monkeypatch.setattr(core, "API_VERSION", -1)
    mod, why = _compiled.load_core()
    assert mod is None and "another robokit/simulation/_step.cpp" in why


@needs_core
def test_the_step_checks_what_it_is_given() -> None:
    import pinocchio as pin

    robot, q0, _ = scenes.cube_drop(0.1)
    sim = Simulator(robot, dt=DT, backend="compiled")
    sim.step()  # makes the stepper
    cs = sim._compiled
    assert cs is not None
    det = cs._prepare()
    stepper, model, data = cs._stepper, robot.model, robot.data
    z6 = np.zeros(6)
    good = (stepper, model, data, det.cmodel, det.gdata, np.array(q0, float), z6, z6, cs._mu, 1)

    def call(**changes):
        args = list(good)
        names = ["stepper", "model", "data", "gm", "gd", "q", "v", "tau", "mu", "steps"]
        for k, v in changes.items():
            args[names.index(k)] = v
        return core.run(*args)

    assert call()[0] == 1
    with pytest.raises(ValueError, match="q: expected 7"):
        call(q=np.zeros(6))
    with pytest.raises(TypeError, match="float64"):
        call(v=np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        call(tau=np.full(6, np.nan))
    with pytest.raises(ValueError, match="mu"):
        call(mu=-np.ones_like(cs._mu))
    with pytest.raises(ValueError, match="steps"):
        call(steps=0)
    with pytest.raises(TypeError, match=r"pinocchio\.Model"):
        call(model=data)
    with pytest.raises(TypeError, match=r"pinocchio\.GeometryData"):
        call(gd=det.cmodel)
    with pytest.raises(ValueError, match="another model"):
        other = pin.buildSampleModelHumanoidRandom()
        call(model=other, data=other.createData())
    with pytest.raises(ValueError, match="PyCapsule"):
        call(stepper=object())
    with pytest.raises(ValueError, match="options"):
        core.make(model, np.zeros((0, 4)), np.zeros(9))
    with pytest.raises(ValueError, match="joint index"):
        core.make(model, np.array([[0.0, 1.0, 99.0, 0.0]]), np.array([DT, 1e-8, 10, 0.2, 1e3, 1, 1, 1, 0]))
    with pytest.raises(ValueError, match="4 columns"):
        core.make(model, np.zeros(3), np.array([DT, 1e-8, 10, 0.2, 1e3, 1, 1, 1, 0]))


def test_the_step_is_built_with_the_flags_of_pinocchios_collision_package() -> None:
    """setup.py asks CMake what a consumer of pinocchio::pinocchio_collision is compiled and linked with:
    Pinocchio's collision definitions, and the libraries of pinocchio_collision, pinocchio_default and coal."""
    source = (Path(__file__).parents[2] / "setup.py").read_text()
    helpers: dict[str, object] = {"__file__": "setup.py"}
    exec(compile(source.split("\nsetup(\n")[0], "setup.py", "exec"), helpers)  # everything but setup()
    prefix, cmake = helpers["_cmeel_prefix"](), helpers["_cmake"]()  # type: ignore[operator]
    if prefix is None or cmake is None or shutil.which("c++") is None:
        pytest.skip("no Pinocchio CMake package, cmake or C++ compiler here")
    if not any(prefix.glob("share/eigen3/cmake/Eigen3Config.cmake")):
        pytest.skip(
            "Eigen's CMake package is not installed here (pip install -e '.[dev]' brings cmeel-eigen)"
        )
    target, libraries = helpers["_TARGETS"]["robokit.simulation._step"]  # type: ignore[index]
    flags = helpers["pinocchio_flags"](prefix, cmake, target, libraries)  # type: ignore[operator]
    assert "PINOCCHIO_WITH_COLLISION" in flags["definitions"]
    names = [Path(f).name for f in flags["libraries"]]
    assert [n.split(".")[0] for n in names] == ["libpinocchio_collision", "libpinocchio_default", "libcoal"]


@needs_core
def test_options_reach_the_step() -> None:
    """The margin, β, patches and μ of the options: the compiled step follows each as the Python loop does."""
    for options in ({"margin": 0.0}, {"stabilization": 0.0}, {"patches": False}, {"mu": 0.1}):
        a, b = _both(lambda: scenes.box_on_incline(0.4, mu=0.5), 0.06, **options)
        _agree(a, b, q_tol=1e-9, force_tol=1e-6)
    robot = scenes.cube_drop(0.1)[0]
    opts = Simulator(robot, dt=DT).options
    assert replace(opts, backend="python").backend == "python"
    with pytest.raises(InvalidArgument):
        replace(opts, backend="gpu")


@needs_core
def test_the_warm_start_rule_is_the_python_loops() -> None:
    """The compiled step matches the warm start by position with the simulator's radius and angle."""
    from robokit.simulation import simulator

    assert core.WARM_RADIUS == simulator.WARM_RADIUS
    assert pytest.approx(math.cos(simulator.WARM_ANGLE), rel=0, abs=1e-15) == core.WARM_COS
