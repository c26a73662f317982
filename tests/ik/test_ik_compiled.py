"""The compiled core of robokit.ik.solve (robokit/ik/_lm.cpp) against the Python loop it ports: the same steps,
restarts and answers on every kind of target, on robots with bounded, wrapped, continuous and free-flyer
joints; the budgets; the backend option; and the core's own checks of what it is given."""

from __future__ import annotations

import os
import shutil
import sys
import sysconfig
import zlib

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit.errors import InvalidArgument
from robokit.ik import solver
from robokit.ik.solver import ITERATION_BUDGET, TIME_BUDGET, IKOptions, solve

core = solver._CORE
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


@needs_core
@pytest.mark.parametrize(("name", "frame", "load"), CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("kind", list(KINDS))
def test_compiled_and_python_take_the_same_steps(name: str, frame: str, load: dict, kind: str) -> None:
    """Reachable targets: the same success and reason (after at most 300 iterations: some fail, alike); in at
    least 4 of 5 the same iterations and restarts
    and the same q up to rounding (a start that ends on a threshold — the 10 % stall test, the λ ceiling —
    can end one iteration apart: measured once in 175 solves, after 19 restarts). An unreachable target (moved 3 m away; the iteration budget and the final refinement run): both say
    so for the same reason, and each reports the errors of the q it returns — the paths are not compared:
    after hundreds of steps along a flat valley of F the rounding of the two implementations parts them
    (measured: q apart by up to 1e-5, rotation errors by up to 1.5e-4 rad)."""
    robot = robokit.load(name, **load)
    make, extra = KINDS[kind]
    rng = np.random.default_rng(zlib.crc32(f"{name}/{kind}".encode()))
    same = 0
    for k in range(6):
        M = _placement(robot, robot.random_configuration(rng), frame)
        reachable = k < 5
        if not reachable:
            M = pin.SE3(M.rotation, M.translation + np.array([3.0, 0.0, 0.0]))
        q0 = robot.random_configuration(rng)
        target = make(M)
        a, b = (
            solve(
                robot, target, frame, q0=q0, rng=k, options=IKOptions(max_iterations=300, backend=x, **extra)
            )
            for x in ("compiled", "python")
        )
        assert (a.backend, b.backend) == ("compiled", "python")
        assert (a.success, a.reason) == (b.success, b.reason)
        if reachable and (a.iterations, a.restarts) == (b.iterations, b.restarts):
            same += 1
            np.testing.assert_allclose(a.q, b.q, atol=1e-9)
            for x, y in ((a.position_error, b.position_error), (a.rotation_error, b.rotation_error)):
                assert (np.isnan(x) and np.isnan(y)) or abs(x - y) <= 1e-9
        for res in (a, b):  # the errors reported are those of the returned q
            Mq = _placement(robot, res.q, frame)
            if not np.isnan(res.position_error) and kind in ("pose", "position"):
                assert abs(res.position_error - np.linalg.norm(Mq.translation - M.translation)) <= 1e-9
            if not np.isnan(res.rotation_error) and kind in ("pose", "orientation"):
                angle = np.linalg.norm(pin.log3(M.rotation.T @ Mq.rotation))
                assert abs(res.rotation_error - angle) <= 1e-9
    assert same >= 4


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
    monkeypatch.setattr(solver, "_CORE", None)
    monkeypatch.setattr(solver, "COMPILED_CORE", "not available (test)")
    with pytest.raises(InvalidArgument, match="not available"):
        solve(robot, np.array([0.3, 0.2, 0.4]), "tool0", options=IKOptions(backend="compiled"))
    # "auto" falls back to the Python loop
    res = solve(robot, np.array([0.3, 0.2, 0.4]), "tool0")
    assert res.backend == "python" and res.success


def test_a_core_built_for_another_pinocchio_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    if core is None:
        pytest.skip(f"compiled core: {solver.COMPILED_CORE}")
    monkeypatch.setattr(pin, "__version__", "0.0.1")
    loaded, status = solver._load_core()
    assert loaded is None and "built against Pinocchio" in status and "0.0.1" in status


@needs_core
def test_the_core_checks_what_it_is_given() -> None:
    robot = robokit.load("ur5")
    other = robokit.load("panda")
    model, data = robot.model, robot.data
    limits = solver._limits(robot).core()
    target = np.ascontiguousarray(pin.SE3(np.eye(3), np.array([3.0, 0.0, 0.0])).homogeneous).ravel()
    q = robot.q0.copy()

    def search(**kw: object) -> object:
        args = dict(
            model=model, data=data, limits=limits, frame_id=robot.frame_id("tool0"), kind=0, target=target,
            weights=None, q=q, out=np.empty(model.nq), draw=lambda: robot.q0.copy(), seed=0, max_iterations=10,
            max_restarts=3, per_start=60, remaining=np.inf, position_tolerance=1e-4, rotation_tolerance=1e-3,
            damping=1e-2,
        )  # fmt: skip
        args.update(kw)
        return core.search(*args.values())

    *_, it, restarts, reason = search()  # type: ignore[misc]
    assert 0 < it <= 10 and 0 <= restarts <= 3 and reason in range(len(solver.REASONS))
    with pytest.raises(TypeError, match=r"pinocchio\.Model"):
        search(model="model")
    with pytest.raises(ValueError, match="another model"):
        search(model=other.model, data=other.data)
    with pytest.raises(ValueError, match="q: expected 6 numbers"):
        search(q=np.zeros(5))
    with pytest.raises(TypeError, match="float64"):
        search(q=np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="weights"):
        search(weights=np.ones(3))
    with pytest.raises(ValueError, match="out of range"):
        search(frame_id=10**6)
    with pytest.raises(ValueError, match="out of range"):
        search(kind=7)
    with pytest.raises(ValueError, match="callable"):
        search(draw=None)
    # restarts of a robot with unbounded coordinates are drawn by the callable (the Talos free-flyer; a start
    # is abandoned after one iteration)
    talos = robokit.load("talos")
    far = dict(
        model=talos.model, data=talos.data, limits=solver._limits(talos).core(),
        frame_id=talos.frame_id("gripper_left_base_link"), q=talos.q0.copy(), out=np.empty(talos.model.nq),
        max_iterations=500, per_start=1,
    )  # fmt: skip
    with pytest.raises(ValueError, match=r"draw\(\): expected 39 numbers"):
        search(draw=lambda: np.zeros(2), **far)
    with pytest.raises(ZeroDivisionError):
        search(draw=lambda: 1 / 0, **far)  # the callable's error is passed on
    ones = [1.0] * 6
    with pytest.raises(ValueError, match="different lengths"):
        core.make_limits(6, 6, True, [0], [0], [0.0], [1.0], [True], [], [], [], True, ones, ones[:5])
    with pytest.raises(ValueError, match="out of range"):
        core.make_limits(
            6, 6, True, [0, 9], [0, 1], [0.0] * 2, [1.0] * 2, [True] * 2, [], [], [], True, ones, ones
        )
    with pytest.raises(ValueError, match="different lengths"):
        core.make_limits(6, 6, True, [0], [0, 1], [0.0], [1.0], [True], [], [], [], True, ones, ones)
    np.testing.assert_array_equal(q, robot.q0)  # inputs untouched


def test_a_core_with_another_interface_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    if core is None:
        pytest.skip(f"compiled core: {solver.COMPILED_CORE}")
    monkeypatch.setattr(core, "API_VERSION", solver._CORE_API + 1)
    loaded, status = solver._load_core()
    assert loaded is None and "older robokit/ik/_lm.cpp" in status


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
