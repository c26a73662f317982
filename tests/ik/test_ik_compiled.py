"""The two backends of robokit.ik.solve, the compiled core (robokit/ik/_lm.cpp) and the Python loop, held to the
same outcomes (success, limits, accuracy, clean failures) on every kind of target, on robots with bounded,
wrapped, continuous and free-flyer joints; the budgets; the backend option; the refusal of a stale core; and
the core's own checks of what it is given."""

from __future__ import annotations

import os
import shutil
import sys
import sysconfig
import zlib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit.errors import InvalidArgument
from robokit.ik import _compiled, search, solver
from robokit.ik.limits import joint_limits
from robokit.ik.solver import ITERATION_BUDGET, NO_PROGRESS, TIME_BUDGET, IKOptions, solve

core = _compiled.CORE
needs_core = pytest.mark.skipif(core is None, reason=f"compiled core: {solver.COMPILED_CORE}")

#: robot, frame, load options: bounded arms (Panda, Talos arm), ±2π-wrapped (UR5), free-flyer + bounded
#: (Talos), free-flyer (Solo-12), continuous joints (planar double pendulum: unit-complex coordinates)
CASES = [
    ("panda", "panda_hand", {"locked_joints": ["panda_finger_joint1", "panda_finger_joint2"]}),
    ("ur5", "tool0", {}),
    ("talos", "gripper_left_base_link", {}),
    ("solo12", "FL_FOOT", {}),
    ("planar_double_pendulum", "tip", {}),
]

#: kind of target → (how it is made from the frame's pose M, options)
KINDS = {
    "pose": (lambda M: M, {}),
    "weighted pose": (lambda M: M, {"weights": (1.0, 2.0, 0.5, 1.0, 3.0, 1.0)}),
    "decoupled pose": (lambda M: M, {"weights": (1.0, 0.0, 1.0, 0.0, 1.0, 1.0)}),
    "position": (lambda M: M.translation.copy(), {}),
    "weighted position": (lambda M: M.translation.copy(), {"weights": (1.0, 0.0, 2.0)}),
    "orientation": (lambda M: M.rotation.copy(), {}),
    "weighted orientation": (lambda M: M.rotation.copy(), {"weights": (0.0, 1.0, 1.0)}),
}


def _placement(robot: robokit.Robot, q: np.ndarray, frame: str) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(frame)].copy()


def test_the_core_is_built_where_a_compiler_is() -> None:
    """On Linux with a C++ compiler and Python's headers the install builds the core, and it loads. Elsewhere
    the build is attempted but not required: without the core the Python loop runs and COMPILED_CORE says
    why."""
    if not sys.platform.startswith("linux"):
        pytest.skip("the core's build and loading are checked on Linux")
    compiler = str(sysconfig.get_config_var("CXX") or "c++").split()[0]
    if shutil.which(compiler) is None and shutil.which("c++") is None:
        pytest.skip("no C++ compiler on this machine")
    if not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")):
        pytest.skip("no Python headers (python3-dev) on this machine")
    assert core is not None, solver.COMPILED_CORE
    assert solver.COMPILED_CORE.startswith("robokit.ik._lm, built against Pinocchio " + pin.__version__)


def _check_outcome(robot: robokit.Robot, frame: str, kind: str, M: pin.SE3, res: solver.IKResult) -> None:
    """What the benchmark checks of a result: q within the limits (and normalised), the errors reported are
    those of the returned q (from the FK), and success is claimed only when they are within the tolerances."""
    model = robot.model
    assert np.all(np.isfinite(res.q)) and pin.isNormalized(model, res.q, 1e-9)
    for joint in model.joints[1:]:  # joints with nq = nv have position limits (not free-flyers, continuous)
        if joint.nq == joint.nv:
            i = slice(joint.idx_q, joint.idx_q + joint.nq)
            lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
            assert np.all((res.q[i] >= lo) | (lo <= -1e10)) and np.all((res.q[i] <= hi) | (hi >= 1e10))
    Mq = _placement(robot, res.q, frame)
    weights = np.array(KINDS[kind][1].get("weights", (1.0,) * (6 if "pose" in kind else 3)))
    if "pose" in kind:
        dM = M.actInv(Mq)
        t, w = dM.translation, pin.log3(dM.rotation)
        pe = np.linalg.norm(t[weights[:3] > 0]) if np.any(weights[:3] > 0) else np.nan
        re = np.linalg.norm(w[weights[3:] > 0]) if np.any(weights[3:] > 0) else np.nan
    elif "position" in kind:
        pe, re = np.linalg.norm((Mq.translation - M.translation)[weights > 0]), np.nan
    else:
        pe, re = np.nan, np.linalg.norm(pin.log3(M.rotation.T @ Mq.rotation)[weights > 0])
    for x, y in ((res.position_error, pe), (res.rotation_error, re)):
        assert (np.isnan(x) and np.isnan(y)) or abs(x - y) <= 1e-9
    if res.success:
        assert not pe > 1e-4 and not re > 1e-3 and res.reason == "converged"


@pytest.mark.parametrize(("name", "frame", "load"), CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("backend", ("compiled", "python"))
def test_both_backends_solve_reachable_targets_and_fail_cleanly_on_unreachable_ones(
    name: str, frame: str, load: dict, kind: str, backend: str
) -> None:
    """Reachable targets (FK of seeded configurations): solved within the tolerances and the limits, on
    every kind of target and robot. A target moved 3 m away (reachable by a free-flyer): no success, a
    budget or "no progress" as the reason, q within the limits and the errors it reports those of q. The
    same checks on both backends."""
    if backend == "compiled" and core is None:
        pytest.skip(f"compiled core: {solver.COMPILED_CORE}")
    robot = robokit.load(name, **load)
    make, extra = KINDS[kind]
    rng = np.random.default_rng(zlib.crc32(f"{name}/{kind}".encode()))
    options = IKOptions(backend=backend, **extra)
    floating = robot.model.joints[1].shortname() == "JointModelFreeFlyer"
    for k in range(6):
        M = _placement(robot, robot.random_configuration(rng), frame)
        reachable = k < 5
        if not reachable:
            M = pin.SE3(M.rotation, M.translation + np.array([3.0, 0.0, 0.0]))
            options = IKOptions(backend=backend, max_iterations=300, **extra)
        res = solve(robot, make(M), frame, q0=robot.random_configuration(rng), rng=k, options=options)
        assert res.backend == backend
        _check_outcome(robot, frame, kind, M, res)
        if reachable or floating or "orientation" in kind:  # a free-flyer moves 3 m; a rotation ignores them
            assert res.success, (k, res)
        else:
            assert not res.success and res.reason in (ITERATION_BUDGET, NO_PROGRESS)


def test_the_core_is_compiled_with_the_flags_of_pinocchios_cmake_package() -> None:
    """setup.py asks CMake what a consumer of pinocchio::pinocchio_default is compiled with (no hand-kept list):
    Pinocchio's own definitions and its include directory."""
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
    flags = helpers["pinocchio_flags"](prefix, cmake)  # type: ignore[operator]
    assert "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION" in flags["definitions"]
    assert any(d.startswith("BOOST_MPL_LIMIT_LIST_SIZE=") for d in flags["definitions"])
    assert str(prefix / "include") in flags["include_directories"]
    assert flags["cxx_standard"] and int(flags["cxx_standard"][0]) >= 17
    assert Path(flags["library"][0]).name.startswith("libpinocchio_default")


@needs_core
def test_compiled_is_the_default_and_python_can_be_chosen() -> None:
    robot = robokit.load("ur5")
    M = _placement(robot, robot.random_configuration(3), "tool0")
    assert solve(robot, M, "tool0", rng=0).backend == "compiled"
    assert solve(robot, M, "tool0", rng=0, options=IKOptions(backend="python")).backend == "python"
    # the ProxSuite box step exists in the Python loop only
    assert solve(robot, M, "tool0", rng=0, options=IKOptions(box_solver="proxqp")).backend == "python"


@needs_core
def test_budgets_in_the_core() -> None:
    robot = robokit.load("panda", locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    far = pin.SE3(np.eye(3), np.array([3.0, 0.0, 0.5]))
    res = solve(robot, far, "panda_hand", rng=0, options=IKOptions(max_iterations=57, backend="compiled"))
    assert res.reason == ITERATION_BUDGET and res.iterations == 57 and not res.success
    res = solve(robot, far, "panda_hand", rng=0, options=IKOptions(time_budget=1e-3, backend="compiled"))
    assert res.reason == TIME_BUDGET and not res.success and res.time_s < 0.5


def test_compiled_backend_without_the_core_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    robot = robokit.load("ur5")
    monkeypatch.setattr(_compiled, "CORE", None)
    monkeypatch.setattr(_compiled, "COMPILED_CORE", "not available (test)")
    with pytest.raises(InvalidArgument, match="not available"):
        solve(robot, np.array([0.3, 0.2, 0.4]), "tool0", options=IKOptions(backend="compiled"))
    # "auto" falls back to the Python loop
    res = solve(robot, np.array([0.3, 0.2, 0.4]), "tool0")
    assert res.backend == "python" and res.success


def test_a_core_built_for_another_pinocchio_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    if core is None:
        pytest.skip(f"compiled core: {solver.COMPILED_CORE}")
    monkeypatch.setattr(pin, "__version__", "0.0.1")
    loaded, status = _compiled.load_core()
    assert loaded is None and "built against Pinocchio" in status and "0.0.1" in status


class _Limits:
    """Stand-in for a JointLimits with the attributes make_limits reads."""

    def __init__(self, **fields: object) -> None:
        ones = [1.0] * 6
        defaults = dict(
            nq=6, nv=6, vector_space=True, bq=[0], bv=[0], lo_b=[0.0], hi_b=[1.0], revolute=[True], wq=[],
            lo_w=[], hi_w=[], uniform=True, lower=ones, span=ones,
        )  # fmt: skip
        defaults.update(fields)
        self.__dict__.update(defaults)


@needs_core
def test_the_core_checks_what_it_is_given() -> None:
    robot = robokit.load("ur5")
    other = robokit.load("panda")
    model, data = robot.model, robot.data
    limits = core.make_limits(joint_limits(robot))
    target = pin.SE3(np.eye(3), np.array([3.0, 0.0, 0.0]))
    problem = _compiled.CoreProblem(robot.frame_id("tool0"), 0, target, None)
    settings = search.settings(IKOptions(max_iterations=10, max_restarts=3), time_left=np.inf, seed=0)
    q0 = robot.q0.copy()

    def run(**kw: object) -> object:
        args = dict(
            model=model, data=data, limits=limits, problem=problem, settings=settings, q=q0.copy(),
            draw=lambda: robot.q0.copy(),
        )  # fmt: skip
        args.update(kw)
        return core.search(*args.values())

    *_, it, restarts, reason = run()  # type: ignore[misc]
    assert 0 < it <= 10 and 0 <= restarts <= 3 and reason in range(len(search.REASONS))
    with pytest.raises(TypeError, match=r"pinocchio\.Model"):
        run(model="model")
    with pytest.raises(ValueError, match="another model"):
        run(model=other.model, data=other.data)
    with pytest.raises(ValueError, match="q: expected 6 numbers"):
        run(q=np.zeros(5))
    with pytest.raises(TypeError, match="float64"):
        run(q=np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="weights"):
        run(problem=problem._replace(weights=np.ones(3)))
    with pytest.raises(ValueError, match="out of range"):
        run(problem=problem._replace(frame_id=10**6))
    with pytest.raises(ValueError, match="out of range"):
        run(problem=problem._replace(kind=7))
    with pytest.raises(TypeError, match=r"pinocchio\.SE3"):
        run(problem=problem._replace(target=np.zeros(3)))
    with pytest.raises(ValueError, match="target: expected 3 numbers"):
        run(problem=problem._replace(kind=2, target=np.zeros(4)))
    with pytest.raises(AttributeError, match="position_tolerance"):
        run(settings=tuple(settings))
    with pytest.raises(ValueError, match="budgets"):
        run(settings=settings._replace(max_iterations=0))
    with pytest.raises(ValueError, match="callable"):
        run(draw=None)
    # restarts of a robot with unbounded coordinates are drawn by the callable (the Talos free-flyer; a start
    # is abandoned after one iteration)
    talos = robokit.load("talos")
    far = dict(
        model=talos.model, data=talos.data, limits=core.make_limits(joint_limits(talos)), q=talos.q0.copy(),
        problem=problem._replace(frame_id=talos.frame_id("gripper_left_base_link")),
        settings=settings._replace(max_iterations=500, max_iterations_per_start=1),
    )  # fmt: skip
    with pytest.raises(ValueError, match=r"draw\(\): expected 39 numbers"):
        run(draw=lambda: np.zeros(2), **far)
    with pytest.raises(ZeroDivisionError):
        run(draw=lambda: 1 / 0, **far)  # the callable's error is passed on
    with pytest.raises(ValueError, match="different lengths"):
        core.make_limits(_Limits(span=[1.0] * 5))
    with pytest.raises(ValueError, match="out of range"):
        core.make_limits(_Limits(bq=[0, 9], bv=[0, 1], lo_b=[0.0] * 2, hi_b=[1.0] * 2, revolute=[True] * 2))
    with pytest.raises(ValueError, match="different lengths"):
        core.make_limits(_Limits(bv=[0, 1]))
    with pytest.raises(AttributeError, match="nq"):
        core.make_limits(object())
    np.testing.assert_array_equal(q0, robot.q0)  # inputs untouched


def test_a_core_with_another_interface_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    if core is None:
        pytest.skip(f"compiled core: {solver.COMPILED_CORE}")
    monkeypatch.setattr(core, "API_VERSION", _compiled._CORE_API + 1)
    loaded, status = _compiled.load_core()
    assert loaded is None and "another robokit/ik/_lm.cpp" in status


# -- what the review of the compiled core found (each case on both backends) --------------------------------

BOTH = ("compiled", "python") if core is not None else ("python",)


@pytest.mark.parametrize("backend", BOTH)
def test_one_sided_limits_never_give_a_non_finite_success(backend: str) -> None:
    """A coordinate limited on one side only: the restarts stay finite (they draw through
    robot.random_configuration, not uniformly over an infinite range) and no success is claimed for a
    non-finite q; a target the robot reaches is still solved."""
    robot = robokit.load("ur5")
    robot.model.lowerPositionLimit[1], robot.model.upperPositionLimit[1] = -1.0, np.inf
    robot.model.upperPositionLimit[2] = 1e300
    far = pin.SE3(np.eye(3), np.array([5.0, 5.0, -3.0]))
    options = IKOptions(max_iterations=300, max_restarts=3, backend=backend)
    res = solve(robot, far, "tool0", rng=0, options=options)
    assert not res.success and np.all(np.isfinite(res.q)) and res.q[1] >= -1.0
    goal = robot.q0.copy()
    goal[1] = 0.3
    res = solve(robot, _placement(robot, goal, "tool0"), "tool0", rng=1, options=IKOptions(backend=backend))
    assert res.success and np.all(np.isfinite(res.q)) and res.q[1] >= -1.0


@pytest.mark.parametrize("backend", BOTH)
def test_huge_budgets_mean_no_budget(backend: str) -> None:
    robot = robokit.load("ur5")
    M = _placement(robot, robot.random_configuration(4), "tool0")
    for options in (
        IKOptions(time_budget=1e10, backend=backend),  # beyond the clock's range in nanoseconds
        IKOptions(max_iterations=2**63, max_restarts=2**63, max_iterations_per_start=2**63, backend=backend),
    ):
        res = solve(robot, M, "tool0", rng=0, options=options)
        assert res.success and res.reason == "converged"


@pytest.mark.parametrize("backend", BOTH)
def test_default_unbounded_limits_of_a_hand_built_free_flyer(backend: str) -> None:
    """pin.Model's default limits (±DBL_MAX) on a free-flyer and a prismatic joint: no overflow warning
    (pytest turns warnings into errors), the target reached."""
    model = pin.Model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    slider = model.addJoint(base, pin.JointModelPZ(), pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.0])), "slider")
    model.appendBodyToJoint(slider, pin.Inertia.Random(), pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", slider, pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.2])), pin.OP_FRAME))
    robot = robokit.Robot(model)
    target = pin.SE3(pin.exp3(np.array([0.3, -0.2, 0.5])), np.array([0.4, -0.1, 0.7]))
    res = solve(robot, target, "tip", rng=0, options=IKOptions(backend=backend))
    assert res.success and np.all(np.isfinite(res.q))


@needs_core
def test_a_signal_interrupts_the_compiled_search() -> None:
    """The core holds the GIL (it works in robot.data) but checks for signals: Ctrl-C (here a timer's
    handler that raises) stops a long search with the handler's exception."""
    import signal

    if not hasattr(signal, "setitimer"):
        pytest.skip("no interval timer on this platform")

    def handler(signum: int, frame: object) -> None:
        raise TimeoutError("interrupted")

    robot = robokit.load("ur5")
    far = pin.SE3(np.eye(3), np.array([5.0, 0.0, 0.0]))
    previous = signal.signal(signal.SIGALRM, handler)
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.2)
        with pytest.raises(TimeoutError, match="interrupted"):
            solve(
                robot,
                far,
                "tool0",
                rng=0,
                options=IKOptions(max_iterations=10**9, max_restarts=10**9, backend="compiled"),
            )
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
