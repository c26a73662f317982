"""Benchmark topic ``ik`` (§4.1): inverse kinematics on seeded problem sets, robokit vs a DLS loop vs peers.

    min_q ‖log(K(q)⁻¹ M*)‖,  q within the joint limits        (4.1.1)

**Problem sets**, made in code from the run's generator: on each robot of :data:`ROBOTS` (the Panda with its
fingers locked, frame ``panda_hand``; the UR5, ``tool0``; the left arm of Talos, every other joint locked at
its reference posture, ``gripper_left_base_link``), :data:`N_TARGETS` targets M* = K(q*) (``--quick``:
:data:`QUICK_TARGETS`) by forward kinematics of configurations q* drawn uniformly within the limits
(:meth:`Robot.random_configuration`), and as many starts q₀, drawn the same way. Every solver gets the same
target and the same start; the loops written here (``dls``, pink, mink) also get the same
:data:`MAX_RESTARTS` restart configurations per target (uniform within the limits), drawn once beforehand.

**Verdict**, computed here on the returned q, never taken from a solver's own flag (:func:`check_solution`):
a solve succeeds when q is within the limits (tolerance :data:`LIMIT_TOLERANCE` on every coordinate of a
joint with nq = nv and finite limits) and Pinocchio's forward kinematics of q is within
:data:`POSITION_TOLERANCE` ‖p(q) − p*‖ [m] and :data:`ROTATION_TOLERANCE` ‖log₃(R*ᵀ R(q))‖ [rad] of the
target. What the solver claimed is recorded beside it (``claimed_rate``; ``false_claims``: claimed, failed).

**Solvers**, each with a comparable budget. The loops written here get robokit's default one: an attempt is
abandoned after :data:`MAX_ITERATIONS` steps, at most :data:`MAX_RESTARTS` restarts and
:data:`MAX_TOTAL_ITERATIONS` steps in all, the tolerances above as their stopping rule. rtb keeps its own.

- ``robokit``: :func:`robokit.ik.solver.solve` with its default options (its own budget and seeded restarts,
  ``rng`` seeded per target; the compiled core when it is built, see ``COMPILED_CORE`` in the note), imported
  when the topic runs; skipped with a line when it cannot be.
- ``robokit_python``: the same with ``backend="python"`` (the same steps in the Python loop), to show what
  the compiled core buys.
- ``dls``: the baseline the issue names, a plain damped-least-squares loop on raw Pinocchio —
  δ = −Jᵀ(J Jᵀ + λ I)⁻¹ e with e = log₆(M*⁻¹ K(q)) (LOCAL), J = Jlog₆ · J_LOCAL, λ = :data:`DLS_DAMPING`, full
  steps q ← clamp(q ⊕ δ) (its only limit handling is clamping each step into the limits, which stalls it
  against a limit), restarts from the shared restart configurations.
- ``pink_daqp`` / ``pink_proxqp`` (pin-pink, qpsolvers; when importable): pink's differential IK iterated to
  convergence on the same Pinocchio model: one ``FrameTask`` (position and orientation costs 1), its
  ``ConfigurationLimit`` (default gain 0.5) as the only limit, dt = 1 so a step is the QP's Δq, Tikhonov
  damping :data:`PINK_DAMPING` (pink's default 1e-12 makes daqp fail on near-singular Hessians); ProxQP with
  eps_abs = 1e-10, eps_rel = 0 (qpsolvers' default eps_abs 1e-3 lets each step cross a limit by ~1e-6 rad).
- ``mink`` (mink + MuJoCo; when importable): the same loop in mink, on MuJoCo's model of the same URDF (the
  kinematic chain from the root to the frame, meshes stripped, locked joints baked into fixed joints, the
  static bodies kept: ``fusestatic="false"``), daqp, mink's ``ConfigurationLimit`` (default gain 0.95).
- ``rtb`` (roboticstoolbox-python; when importable): the compiled ``ETS.ik_LM`` (Levenberg-Marquardt,
  Chan's damping, k = 1) on an ERobot read from the same chain URDF (on the Panda: without the finger joints,
  which rtb 1.5 mis-handles), ``joint_limits=True`` (it rejects out-of-limit solutions and searches again),
  its own restart settings (the defaults ``ilimit`` = 30 steps per search, ``slimit`` = 100 searches: up to
  3000 steps, more than the others' 1000; with ilimit 100, slimit 21 it missed 0.8 % of the Panda set),
  ``tol`` = :data:`RTB_TOL` on its residual E = ½ eᵀe (‖e‖ < 1e-4 implies both tolerances; its default 1e-6
  does not). Its restarts draw from its own unseeded generator: its numbers can change from run to run.

Each peer's forward kinematics is checked against Pinocchio's on seeded configurations first (metric
``fk_error``); a peer that is missing, fails to build or disagrees is skipped with one line saying why.

**Timing**: every solve is timed alone with ``time.perf_counter_ns`` in this process, solvers interleaved per
target in an order shuffled per target (seeded) so that a slow phase of the machine hits all alike, garbage
collection off inside a target, BLAS on one thread (:func:`robokit.bench.run`). One record per robot and
solver; its ``metrics`` hold ``success_rate``, ``median_s`` and ``p95_s`` (over all targets, failures
included), ``iterations_median`` (where the solver reports them), and the rates and counts above. The record's
own ``median_s`` is the harness's interleaved timing of one representative solve (the first target every
solver solved at its first attempt, from its start), not the problem set's. :func:`summary` prints the side-by-side table and
records the issue's two targets on the Panda as measured facts: 100 % success within limits for robokit
(metric ``target_success_met``), and its median no slower than the fastest peer that also reaches 100 %
(metric ``target_speed_met`` and a ``targets`` entry ``{baseline, factor 1, ratio, met}``).
"""

from __future__ import annotations

import functools
import gc
import math
import random
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import load
from robokit.bench import Case
from robokit.robot import Robot

__all__ = [
    "DLS_DAMPING",
    "LIMIT_TOLERANCE",
    "MAX_ITERATIONS",
    "MAX_RESTARTS",
    "MAX_TOTAL_ITERATIONS",
    "N_TARGETS",
    "PINK_DAMPING",
    "POSITION_TOLERANCE",
    "QUICK_TARGETS",
    "ROBOTS",
    "ROTATION_TOLERANCE",
    "SOLVERS",
    "Outcome",
    "Problem",
    "Verdict",
    "cases",
    "chain_urdf",
    "check_solution",
    "dls_solve",
    "limit_violation",
    "make_problem",
    "summary",
]

TOPIC = "ik"
SECTION = "4.1"
#: Targets per robot, full run and ``--quick``.
N_TARGETS = 1000
QUICK_TARGETS = 50
#: The verdict's tolerances: ‖p(q) − p*‖ [m], ‖log₃(R*ᵀ R(q))‖ [rad], and the joint limits [rad or m].
POSITION_TOLERANCE = 1e-4
ROTATION_TOLERANCE = 1e-3
LIMIT_TOLERANCE = 1e-9
#: The budget of the loops written here: steps per start, steps in all, restarts — robokit's default
#: ``IKOptions`` (max_iterations_per_start, max_iterations, max_restarts), so that every loop gets the same.
MAX_ITERATIONS = 60
MAX_TOTAL_ITERATIONS = 1000
MAX_RESTARTS = 100
#: λ of the DLS baseline, δ = −Jᵀ(J Jᵀ + λ I)⁻¹ e.
DLS_DAMPING = 1e-6
#: Tikhonov damping of pink's and mink's QP (pink's default 1e-12 makes daqp report no solution).
PINK_DAMPING = 1e-8
#: rtb's residual tolerance E = ½ eᵀe < RTB_TOL ⇔ ‖e‖ < 1e-4 (e = [Δp; angle·axis]).
RTB_TOL = 0.5 * POSITION_TOLERANCE**2

#: robot → (Pinocchio frame of the target, the URDF link it is); the models are built in :func:`_load`.
ROBOTS: dict[str, tuple[str, str]] = {
    "panda": ("panda_hand", "panda_hand"),
    "ur5": ("tool0", "tool0"),
    "talos": ("gripper_left_base_link", "gripper_left_base_link"),
}
_TALOS_ARM = tuple(f"arm_left_{i}_joint" for i in range(1, 8))
_PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
#: Every solver, in display order (peers only when importable).
SOLVERS = ("robokit", "robokit_python", "dls", "pink_daqp", "pink_proxqp", "mink", "rtb")
_PEERS = ("pink_daqp", "pink_proxqp", "mink", "rtb")

#: The solvers this run's :func:`cases` skipped: solver → why → on which robots (:func:`summary` reports them).
_skipped: dict[str, dict[str, list[str]]] = {}


# -- problem sets --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Problem:
    """A seeded IK problem set on one robot: targets = FK of ``goals``, one start and the restarts per target."""

    name: str
    robot: Robot
    frame: str  #: the Pinocchio frame (and the URDF link) whose pose is the target
    frame_id: int
    targets: tuple[pin.SE3, ...]  #: M* = K(q*), (N,)
    goals: np.ndarray  #: q* (N, nq), uniform within the limits
    starts: np.ndarray  #: q₀ (N, nq), uniform within the limits
    restarts: np.ndarray  #: (N, MAX_RESTARTS, nq), for the loops written here
    seeds: tuple[int, ...]  #: per target, the seed of robokit's rng
    locked: Mapping[str, float]  #: joints of the URDF locked in ``robot``, at these values [rad or m]
    urdf_path: str


def _load(name: str) -> tuple[Robot, dict[str, float]]:
    """The robot of the benchmark and the values of the URDF joints locked in it (1-DoF joints)."""
    if name == "panda":
        full = load("panda")
        robot = load("panda", locked_joints=list(_PANDA_FINGERS))
    elif name == "talos":
        full = load("talos", free_flyer=False)
        robot = load(
            "talos", free_flyer=False, locked_joints=[n for n in full.joint_names[1:] if n not in _TALOS_ARM]
        )
    else:
        full = robot = load(name)
    kept = set(robot.joint_names)
    locked = {
        n: float(full.q0[j.idx_q])
        for n, j in zip(full.joint_names[1:], full.model.joints[1:], strict=True)
        if n not in kept and j.nq == 1
    }
    return robot, locked


def _uniform_configurations(robot: Robot, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """(*shape, nq) configurations uniform within the limits: vectorised when every joint is a bounded
    vector-space joint (the three robots here), else :meth:`Robot.random_configuration` one by one."""
    model = robot.model
    if _bounded(model).size == model.nq:
        return rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, size=(*shape, model.nq))
    flat = [robot.random_configuration(rng) for _ in range(int(np.prod(shape)))]
    return np.array(flat).reshape(*shape, model.nq)


def make_problem(name: str, n: int, rng: np.random.Generator) -> Problem:
    """The problem set of robot ``name`` (a key of :data:`ROBOTS`) with ``n`` targets, from ``rng``."""
    robot, locked = _load(name)
    frame = ROBOTS[name][0]
    fid = robot.frame_id(frame)
    model, data = robot.model, robot.model.createData()
    goals = np.array([robot.random_configuration(rng) for _ in range(n)])
    starts = np.array([robot.random_configuration(rng) for _ in range(n)])
    restarts = _uniform_configurations(robot, (n, MAX_RESTARTS), rng)
    targets = []
    for q in goals:
        pin.framesForwardKinematics(model, data, q)
        targets.append(data.oMf[fid].copy())
    seeds = tuple(int(s) for s in rng.integers(0, 2**63, size=n))
    return Problem(
        name, robot, frame, fid, tuple(targets), goals, starts, restarts, seeds, locked, str(robot.urdf_path)
    )


# -- the verdict -----------------------------------------------------------------------------------------------


def _bounded(model: pin.Model) -> np.ndarray:
    """Indices of q with a position limit: coordinates of joints with nq = nv and limits below 1e10 in
    magnitude (robokit.ik's cut-off: hand-built models carry ±DBL_MAX for "no limit")."""
    idx = [
        i
        for j in model.joints[1:]
        if j.nq == j.nv
        for i in range(j.idx_q, j.idx_q + j.nq)
        if abs(model.lowerPositionLimit[i]) < 1e10 and abs(model.upperPositionLimit[i]) < 1e10
    ]
    return np.array(idx, dtype=int)


def limit_violation(model: pin.Model, q: np.ndarray) -> float:
    """max over the bounded coordinates of q (nq,) of max(lower − q, q − upper, 0) [rad or m]; ``inf`` for a q
    of the wrong shape or with a non-finite entry. Continuous joints and free-flyers have no position limit."""
    q = np.asarray(q, dtype=float)
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        return math.inf
    idx = _bounded(model)
    if idx.size == 0:
        return 0.0
    lo, hi = model.lowerPositionLimit[idx], model.upperPositionLimit[idx]
    return float(max(0.0, np.max(lo - q[idx]), np.max(q[idx] - hi)))


class Verdict(NamedTuple):
    """The benchmark's own check of a returned q (never the solver's flag)."""

    success: bool  #: within_limits and both errors within tolerance
    within_limits: bool
    within_tolerance: bool
    limit_violation: float  #: [rad or m], see :func:`limit_violation`
    position_error: float  #: ‖p(q) − p*‖ [m]
    rotation_error: float  #: ‖log₃(R*ᵀ R(q))‖ [rad]


def check_solution(
    model: pin.Model,
    frame_id: int,
    target: pin.SE3,
    q: np.ndarray,
    *,
    data: pin.Data | None = None,
    position_tolerance: float = POSITION_TOLERANCE,
    rotation_tolerance: float = ROTATION_TOLERANCE,
    limit_tolerance: float = LIMIT_TOLERANCE,
) -> Verdict:
    """Is q (nq,) a solution of the target M* of frame ``frame_id``? Pinocchio's forward kinematics on its own
    ``data`` (a fresh one by default); the limits with ``limit_tolerance`` on every bounded coordinate."""
    violation = limit_violation(model, q)
    if not math.isfinite(violation):
        return Verdict(False, False, False, violation, math.inf, math.inf)
    data = model.createData() if data is None else data
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    M = data.oMf[frame_id]
    position_error = float(np.linalg.norm(M.translation - target.translation))
    rotation_error = float(np.linalg.norm(pin.log3(target.rotation.T @ M.rotation)))
    within_limits = violation <= limit_tolerance
    within_tolerance = position_error <= position_tolerance and rotation_error <= rotation_tolerance
    return Verdict(
        within_limits and within_tolerance,
        within_limits,
        within_tolerance,
        violation,
        position_error,
        rotation_error,
    )


def _converged(M: pin.SE3, target: pin.SE3) -> bool:
    """The stopping rule of the loops written here: both tolerances hold at the frame pose M."""
    return bool(
        np.linalg.norm(M.translation - target.translation) <= POSITION_TOLERANCE
        and np.linalg.norm(pin.log3(target.rotation.T @ M.rotation)) <= ROTATION_TOLERANCE
    )


# -- solvers -------------------------------------------------------------------------------------------------


class Outcome(NamedTuple):
    """What a solver returned: its q (nq,), the iterations and restarts it reports (``None``: it does not
    say), and its own success flag."""

    q: np.ndarray
    iterations: int | None
    restarts: int | None
    claimed: bool


#: One attempt of a loop on its target: (start, step budget) → (q, steps taken, converged).
Attempt = Callable[[np.ndarray, int], tuple[np.ndarray, int, bool]]


def _with_restarts(
    attempt: Attempt,
    q0: np.ndarray,
    restarts: np.ndarray,
    *,
    per_start: int | None = None,
    total: int | None = None,
) -> Outcome:
    """Run ``attempt`` from q0, then from each restart configuration (rows of ``restarts``) until one converges,
    each with at most ``per_start`` steps (default :data:`MAX_ITERATIONS`) and all with at most ``total``
    (default :data:`MAX_TOTAL_ITERATIONS`); the q of the last attempt when none converges."""
    per_start = MAX_ITERATIONS if per_start is None else per_start
    total = MAX_TOTAL_ITERATIONS if total is None else total
    used, q, k = 0, q0, 0
    for k, start in enumerate([q0, *restarts]):
        q, steps, converged = attempt(start.copy(), min(per_start, total - used))
        used += steps
        if converged:
            return Outcome(q, used, k, True)
        if used >= total:
            break
    return Outcome(q, used, k, False)


def dls_solve(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    target: pin.SE3,
    q0: np.ndarray,
    restarts: np.ndarray | None = None,
    *,
    damping: float = DLS_DAMPING,
    max_iterations: int | None = None,
    max_total_iterations: int | None = None,
) -> Outcome:
    """The DLS baseline (§4.1 with damping): from q0 (nq,), then from each row of ``restarts`` (R, nq),
    q ← clamp(q ⊕ δ), δ = −Jᵀ(J Jᵀ + λ I)⁻¹ e, e = log₆(M*⁻¹ K(q)) ∈ ℝ⁶ (LOCAL), J = Jlog₆ · J_LOCAL (6, nv),
    λ = ``damping``, clamp = the box of the position limits (coordinates with finite limits), until both
    tolerances hold, at most ``max_iterations`` steps per start (:data:`MAX_ITERATIONS`) and
    ``max_total_iterations`` in all (:data:`MAX_TOTAL_ITERATIONS`). Raw Pinocchio calls only; no other
    limit handling."""
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    eye = damping * np.eye(6)

    def attempt(q: np.ndarray, budget: int) -> tuple[np.ndarray, int, bool]:
        for k in range(budget + 1):
            pin.framesForwardKinematics(model, data, q)
            dM = target.actInv(data.oMf[frame_id])
            if _converged(data.oMf[frame_id], target):
                return q, k, True
            if k == budget:
                break
            J = pin.Jlog6(dM) @ pin.computeFrameJacobian(model, data, q, frame_id, pin.LOCAL)
            e = pin.log6(dM).vector
            q = np.clip(pin.integrate(model, q, -J.T @ np.linalg.solve(J @ J.T + eye, e)), lo, hi)
        return q, budget, False

    restarts = np.empty((0, model.nq)) if restarts is None else restarts
    return _with_restarts(attempt, q0, restarts, per_start=max_iterations, total=max_total_iterations)


#: A prepared solver: target index → Outcome.
Solver = Callable[[int], Outcome]


def _robokit_solver(problem: Problem, backend: str) -> tuple[Solver, str]:
    from dataclasses import asdict

    from robokit.ik import solver as ik

    robot, frame = problem.robot, problem.frame
    options = ik.IKOptions(backend=backend)
    listed = ", ".join(f"{k}={v}" for k, v in asdict(options).items())
    ran = ik.solve(robot, problem.targets[0], frame, q0=problem.starts[0], options=options).backend

    def solve(i: int) -> Outcome:
        r = ik.solve(
            robot,
            problem.targets[i],
            frame,
            q0=problem.starts[i],
            rng=problem.seeds[i],  # a seed: the restarts of these arms come from its SplitMix64 stream
            options=options,
        )
        return Outcome(np.asarray(r.q), int(r.iterations), int(r.restarts), bool(r.success))

    name = "robokit" if backend == "auto" else f"robokit_{backend}"
    note = f"{name} = robokit.ik.solve with IKOptions({listed}), rng seeded per target; the starts ran {ran}"
    if ran != "compiled":
        note += f" (compiled core: {ik.COMPILED_CORE})"
    return solve, note


def _dls_solver(problem: Problem) -> tuple[Solver, str]:
    model = problem.robot.model
    data = model.createData()

    def solve(i: int) -> Outcome:
        return dls_solve(
            model, data, problem.frame_id, problem.targets[i], problem.starts[i], problem.restarts[i]
        )

    return solve, f"dls = the DLS loop on raw Pinocchio (λ = {DLS_DAMPING:g}, steps clamped into the limits)"


def _pink_solver(problem: Problem, qp_solver: str) -> tuple[Solver, str]:
    import pink
    import qpsolvers
    from pink.exceptions import PinkError
    from pink.limits import ConfigurationLimit

    if qp_solver not in qpsolvers.available_solvers:
        raise ImportError(f"qpsolvers has no {qp_solver!r} (available: {qpsolvers.available_solvers})")
    model = problem.robot.model
    data = model.createData()
    frame = problem.frame
    limits = [ConfigurationLimit(model)]
    task = pink.FrameTask(frame, position_cost=1.0, orientation_cost=1.0)
    options: dict[str, float] = {"eps_abs": 1e-10, "eps_rel": 0.0} if qp_solver == "proxqp" else {}

    def attempt(i: int, q: np.ndarray, budget: int) -> tuple[np.ndarray, int, bool]:
        target = problem.targets[i]
        configuration = pink.Configuration(model, data, q, copy_data=False)
        task.set_target(target)
        k = 0
        try:
            for k in range(budget + 1):
                if _converged(configuration.get_transform_frame_to_world(frame), target):
                    return configuration.q.copy(), k, True
                if k == budget:
                    break
                v = pink.solve_ik(
                    configuration,
                    [task],
                    1.0,
                    solver=qp_solver,
                    damping=PINK_DAMPING,
                    limits=limits,
                    **options,
                )
                configuration.integrate_inplace(v, 1.0)
        except PinkError:  # NoSolutionFound, NotWithinConfigurationLimits: this attempt failed
            return configuration.q.copy(), k, False
        return configuration.q.copy(), budget, False

    def solve(i: int) -> Outcome:
        return _with_restarts(functools.partial(attempt, i), problem.starts[i], problem.restarts[i])

    extra = ", eps_abs 1e-10, eps_rel 0" if options else ""
    return solve, (
        f"pink_{qp_solver} = pink {pink.__version__} FrameTask + ConfigurationLimit (gain 0.5), dt 1, "
        f"damping {PINK_DAMPING:g}, {qp_solver}{extra}"
    )


def _fixed_origin(joint: ET.Element, value: float) -> None:
    """Turn a 1-DoF URDF ``joint`` into a fixed joint at ``value`` [rad or m]: its origin becomes
    origin · exp(value · axis)."""
    origin = joint.find("origin")
    xyz = np.array(
        [float(x) for x in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    )
    rpy = np.array(
        [float(x) for x in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    )
    axis_el = joint.find("axis")
    axis = np.array(
        [float(x) for x in (axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0").split()]
    )
    axis = axis / np.linalg.norm(axis)
    M = pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)
    if joint.get("type") == "prismatic":
        M = M * pin.SE3(np.eye(3), value * axis)
    else:
        M = M * pin.SE3(pin.AngleAxis(value, axis).matrix(), np.zeros(3))
    for child in list(joint):
        if child.tag not in ("parent", "child"):
            joint.remove(child)
    ET.SubElement(
        joint,
        "origin",
        xyz=" ".join(repr(float(x)) for x in M.translation),
        rpy=" ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(M.rotation)),
    )
    joint.set("type", "fixed")


def chain_urdf(path: str, end_link: str, locked: Mapping[str, float]) -> ET.Element:
    """The URDF of the kinematic chain from the root link to ``end_link``: only its links (without
    ``<visual>`` and ``<collision>``) and joints, the ``locked`` joints made fixed at their value. On the Panda
    the fingers, on Talos the legs, the other arm and the head fall off."""
    from robokit.bench.dynamics import _urdf_without_meshes

    root = _urdf_without_meshes(path)
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}  # type: ignore[union-attr]
    links = {x.get("name"): x for x in root.findall("link")}
    chain_links, chain_joints = [end_link], []
    while chain_links[-1] in joints:
        joint = joints[chain_links[-1]]
        chain_joints.append(joint)
        chain_links.append(joint.find("parent").get("link"))  # type: ignore[union-attr,arg-type]
    out = ET.Element("robot", name=root.get("name", "robot"))
    for name in reversed(chain_links):
        out.append(links[name])
    for joint in reversed(chain_joints):
        out.append(joint)
        if joint.get("name") in locked:
            _fixed_origin(joint, locked[str(joint.get("name"))])
    return out


def _fk_error(problem: Problem, fk: Callable[[np.ndarray], np.ndarray], rng: np.random.Generator) -> float:
    """max |K_peer(q) − K_pin(q)| (entries of the 4 × 4 placement) over 5 seeded configurations."""
    model, data = problem.robot.model, problem.robot.model.createData()
    err = 0.0
    for _ in range(5):
        q = problem.robot.random_configuration(rng)
        pin.framesForwardKinematics(model, data, q)
        err = max(err, float(np.max(np.abs(fk(q) - data.oMf[problem.frame_id].homogeneous))))
    return err


def _check_fk(name: str, error: float) -> None:
    if not error <= 1e-9:
        raise RuntimeError(f"{name}'s forward kinematics differs from Pinocchio's by {error:.1e}")


def _mink_solver(problem: Problem, rng: np.random.Generator) -> tuple[Solver, str, float]:
    import mink
    from mink.exceptions import MinkError

    from robokit.bench.dynamics import _mujoco_panda

    root = chain_urdf(problem.urdf_path, ROBOTS[problem.name][1], problem.locked)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", fusestatic="false")  # keep the frame's body
    mujoco, m, _ = _mujoco_panda(ET.tostring(root, encoding="unicode"), problem.robot)
    link = ROBOTS[problem.name][1]
    configuration = mink.Configuration(m)

    def fk(q: np.ndarray) -> np.ndarray:
        configuration.update(q)
        return np.asarray(configuration.get_transform_frame_to_world(link, "body").as_matrix())

    fk_error = _fk_error(problem, fk, rng)
    _check_fk("mink", fk_error)
    qp_solver = "daqp"
    task = mink.FrameTask(link, "body", position_cost=1.0, orientation_cost=1.0)
    limits = [mink.ConfigurationLimit(m)]
    targets = [mink.SE3.from_matrix(T.homogeneous) for T in problem.targets]

    def attempt(i: int, q: np.ndarray, budget: int) -> tuple[np.ndarray, int, bool]:
        target = problem.targets[i]
        configuration.update(q)
        task.set_target(targets[i])
        k = 0
        try:
            for k in range(budget + 1):
                M = configuration.get_transform_frame_to_world(link, "body")
                if _converged(pin.SE3(M.rotation().as_matrix(), M.translation()), target):
                    return configuration.q.copy(), k, True
                if k == budget:
                    break
                v = mink.solve_ik(
                    configuration,
                    [task],
                    1.0,
                    qp_solver,
                    damping=PINK_DAMPING,
                    safety_break=True,
                    limits=limits,
                )
                configuration.integrate_inplace(v, 1.0)
        except MinkError:
            return configuration.q.copy(), k, False
        return configuration.q.copy(), budget, False

    def solve(i: int) -> Outcome:
        return _with_restarts(functools.partial(attempt, i), problem.starts[i], problem.restarts[i])

    note = (
        f"mink = mink FrameTask + ConfigurationLimit (gain 0.95), dt 1, damping {PINK_DAMPING:g}, {qp_solver}, "
        f"on MuJoCo {mujoco.__version__}'s model of the chain URDF"
    )
    return solve, note, fk_error


def _rtb_solver(problem: Problem, rng: np.random.Generator) -> tuple[Solver, str, float]:
    from robokit.bench.dynamics import _rtb_robot

    link = ROBOTS[problem.name][1]
    robot = _rtb_robot(chain_urdf(problem.urdf_path, link, problem.locked))
    ets = robot.ets(end=link)
    if ets.n != problem.robot.nv:
        raise RuntimeError(f"rtb's chain has {ets.n} joints, Pinocchio's model {problem.robot.nv}")
    fk_error = _fk_error(problem, lambda q: np.asarray(ets.fkine(q).A), rng)
    _check_fk("rtb", fk_error)
    targets = [T.homogeneous for T in problem.targets]

    def solve(i: int) -> Outcome:
        s = ets.ik_LM(targets[i], q0=problem.starts[i], tol=RTB_TOL, joint_limits=True)  # its own budget
        return Outcome(np.asarray(s.q, dtype=float), int(s.iterations), int(s.searches) - 1, bool(s.success))

    note = (
        f"rtb = ETS.ik_LM (C++, method chan, k 1, joint_limits, its default ilimit 30 and slimit 100, tol "
        f"{RTB_TOL:g}) on an ERobot of the chain URDF"
    )
    return solve, note, fk_error


def _skip(solver: str, robot: str, exc: BaseException) -> None:
    reason = f"{type(exc).__name__}: {exc}".splitlines()[0]
    if isinstance(exc, ImportError) and solver in _PEERS:
        reason += "; pip install robokit[peers] to compare"
    _skipped.setdefault(solver, {}).setdefault(reason, []).append(robot)


def _skip_lines() -> list[str]:
    """One line per skipped solver and reason (the robots named unless it was skipped on all of them)."""
    lines = []
    for solver, reasons in _skipped.items():
        kind = "peer" if solver in _PEERS else "solver"
        for reason, robots in reasons.items():
            where = "" if set(robots) == set(ROBOTS) else f" on {', '.join(robots)}"
            lines.append(f"{kind} {solver} skipped{where} ({reason})")
    return lines


def _solvers(
    problem: Problem, rng: np.random.Generator
) -> tuple[dict[str, Solver], dict[str, str], dict[str, float]]:
    """The available solvers prepared for ``problem``, their notes and their FK errors (peers)."""
    solvers: dict[str, Solver] = {}
    notes: dict[str, str] = {}
    fk_errors: dict[str, float] = {}
    makers: dict[str, Callable[[], tuple[Any, ...]]] = {
        "robokit": lambda: _robokit_solver(problem, "auto"),
        "robokit_python": lambda: _robokit_solver(problem, "python"),
        "dls": lambda: _dls_solver(problem),
        "pink_daqp": lambda: _pink_solver(problem, "daqp"),
        "pink_proxqp": lambda: _pink_solver(problem, "proxqp"),
        "mink": lambda: _mink_solver(problem, rng),
        "rtb": lambda: _rtb_solver(problem, rng),
    }
    for name in SOLVERS:
        try:
            made = makers[name]()
        except Exception as exc:
            _skip(name, problem.name, exc)
            continue
        solvers[name], notes[name] = made[0], made[1]
        if len(made) > 2:
            fk_errors[name] = made[2]
    return solvers, notes, fk_errors


# -- timing --------------------------------------------------------------------------------------------------


def _time_solvers(
    problem: Problem, solvers: Mapping[str, Solver], rng: np.random.Generator
) -> dict[str, tuple[np.ndarray, list[Outcome]]]:
    """solver → (time of each solve [s] (N,), outcomes): every target solved by every solver, interleaved in an
    order shuffled per target, each solve timed alone with ``perf_counter_ns``, garbage collection off."""
    from tqdm import tqdm

    n = len(problem.targets)
    names = list(solvers)
    times = {name: np.empty(n) for name in names}
    outcomes: dict[str, list[Outcome]] = {name: [] for name in names}
    shuffle = random.Random(int(rng.integers(2**32)))
    perf = time.perf_counter_ns
    was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()  # no collector pause inside a timed solve; the young generations are collected between targets
    try:
        for i in tqdm(range(n), desc=f"ik {problem.name}", unit="target", leave=False, disable=None):
            for name in shuffle.sample(names, len(names)):
                solve = solvers[name]
                t0 = perf()
                out = solve(i)
                t1 = perf()
                times[name][i] = (t1 - t0) * 1e-9
                outcomes[name].append(out)
            gc.collect(1)  # ~0.2 ms; a full collection takes ~0.1 s with the peers' modules loaded
    finally:
        if was_enabled:
            gc.enable()
    return {name: (times[name], outcomes[name]) for name in names}


def _metrics(
    problem: Problem, times: np.ndarray, outcomes: Sequence[Outcome]
) -> tuple[dict[str, float], list[Verdict]]:
    """The record's metrics of one solver on one problem set, and the per-target verdicts."""
    model, data = problem.robot.model, problem.robot.model.createData()
    verdicts = [
        check_solution(model, problem.frame_id, T, out.q, data=data)
        for T, out in zip(problem.targets, outcomes, strict=True)
    ]
    n = len(verdicts)
    ok = [v.success for v in verdicts]
    claimed = [o.claimed for o in outcomes]
    m: dict[str, float] = {
        "n_targets": float(n),
        "success_rate": sum(ok) / n,
        "within_limits_rate": sum(v.within_limits for v in verdicts) / n,
        "within_tolerance_rate": sum(v.within_tolerance for v in verdicts) / n,
        "claimed_rate": sum(claimed) / n,
        "false_claims": float(sum(c and not s for c, s in zip(claimed, ok, strict=True))),
        "median_s": float(np.median(times)),
        "p95_s": float(np.percentile(times, 95)),
    }
    iterations = [o.iterations for o in outcomes if o.iterations is not None]
    if len(iterations) == n:
        m["iterations_median"] = float(np.median(iterations))
    restarts = [o.restarts for o in outcomes if o.restarts is not None]
    if len(restarts) == n:
        m["restarts_mean"] = float(np.mean(restarts))
    return m, verdicts


def _representative(
    timed: Mapping[str, tuple[np.ndarray, list[Outcome]]], verdicts: Mapping[str, list[Verdict]]
) -> int:
    """The target the harness re-times: the first that every solver solved at its first attempt, else the first
    that every solver solved, else 0."""
    n = len(next(iter(verdicts.values()), []))
    solved = [i for i in range(n) if all(v[i].success for v in verdicts.values())]
    first_try = [i for i in solved if all(out[i].restarts in (0, None) for _, out in timed.values())]
    return (first_try or solved or [0])[0]


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    _skipped.clear()
    n = QUICK_TARGETS if quick else N_TARGETS
    for name in ROBOTS:
        problem = make_problem(name, n, rng)
        solvers, notes, fk_errors = _solvers(problem, rng)
        timed = _time_solvers(problem, solvers, rng)
        metrics: dict[str, dict[str, float]] = {}
        verdicts: dict[str, list[Verdict]] = {}
        for solver, (times, outcomes) in timed.items():
            metrics[solver], verdicts[solver] = _metrics(problem, times, outcomes)
            if solver in fk_errors:
                metrics[solver]["fk_error"] = fk_errors[solver]
        k = _representative(timed, verdicts)
        yield Case(
            TOPIC,
            "inverse_kinematics",
            SECTION,
            name,
            {solver: functools.partial(solve, k) for solver, solve in solvers.items()},
            {solver: max(v.limit_violation for v in vs) for solver, vs in verdicts.items()},
            baseline="robokit" if "robokit" in solvers else "dls",
            metrics=metrics,
            rounds=7 if quick else 15,
            note=(
                f"{n} targets on {name} (nv = {problem.robot.nv}, frame {problem.frame}) = FK of seeded uniform "
                "configurations within the limits, seeded uniform starts; success = q within the limits (1e-9) and "
                f"‖Δp‖ ≤ {POSITION_TOLERANCE:g} m, ‖Δθ‖ ≤ {ROTATION_TOLERANCE:g} rad by Pinocchio FK, checked here; "
                "metrics median_s / p95_s over all targets, each solve timed alone (perf_counter_ns), solvers "
                f"interleaved in a shuffled order per target; record median_s = harness timing of target {k}; "
                f"max_error = max joint-limit violation [rad]; budget of the loops written here: "
                f"{MAX_ITERATIONS} steps per start, {MAX_TOTAL_ITERATIONS} in all, {MAX_RESTARTS} restarts; "
                + "; ".join(notes.values())
            ),
        )


# -- summary -------------------------------------------------------------------------------------------------


def _num(x: object, spec: str, scale: float = 1.0) -> str:
    """``x × scale`` formatted with ``spec`` (e.g. ``"9.3f"``), a dash of the same width when missing."""
    if isinstance(x, (int, float)) and math.isfinite(float(x)):
        return format(float(x) * scale, spec)
    return f"{'—':>{int(spec.split('.')[0])}}"


def _m(record: dict[str, object]) -> dict[str, float]:
    metrics = record.get("metrics")
    assert isinstance(metrics, dict)
    return metrics


def summary(records: list[dict[str, object]]) -> str:
    """The side-by-side table per robot (success within limits, median and p95 time over the targets,
    iterations), then the issue's two targets on the Panda as measured facts, written into robokit's Panda
    record (metrics ``target_success_met``, ``target_speed_met`` (1 or 0), ``fastest_full_peer_median_s``, and
    a ``targets`` entry ``{baseline, factor 1, ratio, met}`` when some peer reached 100 %; without one the speed
    target has nothing to compare with: met, metric ``target_speed_vacuous`` = 1), then the solvers skipped."""
    if not records:
        return ""
    lines = [
        "ik: success = within the joint limits and the tolerances, checked here on the returned q; median and "
        "p95 over all targets (failures included), each solve timed alone"
    ]
    by_robot: dict[str, dict[str, dict[str, object]]] = {}
    for r in records:
        by_robot.setdefault(str(r["robot"]), {})[str(r["impl"])] = r
    for robot, by in by_robot.items():
        n = int(_m(next(iter(by.values())))["n_targets"])
        lines.append(
            f"  {robot + f' ({n} targets)':<22} {'success':>8} {'claimed':>8} {'median ms':>9} {'p95 ms':>9} "
            f"{'iter med':>8} {'restarts':>8}"
        )
        for impl, r in by.items():
            m = _m(r)
            lines.append(
                f"    {impl:<20} {_num(m['success_rate'], '7.1f', 100)}% {_num(m['claimed_rate'], '7.1f', 100)}% "
                f"{_num(m['median_s'], '9.3f', 1e3)} {_num(m['p95_s'], '9.3f', 1e3)} "
                f"{_num(m.get('iterations_median'), '8.0f')} {_num(m.get('restarts_mean'), '8.2f')}"
            )
    panda = by_robot.get("panda", {})
    rk = panda.get("robokit")
    if rk is None:
        lines.append("targets on the Panda: not evaluated (robokit.ik.solve did not run)")
    else:
        m = _m(rk)
        success_met = m["success_rate"] == 1.0
        m["target_success_met"] = float(success_met)
        lines.append(
            f"target: 100 % success within limits on the Panda — robokit {100 * m['success_rate']:.1f} %: "
            + ("met" if success_met else "MISSED")
        )
        full = {
            impl: _m(r)["median_s"]
            for impl, r in panda.items()
            if impl in _PEERS and _m(r)["success_rate"] == 1.0
        }
        if full:
            fastest = min(full, key=full.__getitem__)
            ratio = m["median_s"] / full[fastest]
            speed_met = ratio <= 1.0
            m["fastest_full_peer_median_s"] = full[fastest]
            rk["targets"] = [{"baseline": fastest, "factor": 1.0, "ratio": ratio, "met": speed_met}]
            lines.append(
                f"target: median no slower than the fastest peer at 100 % on the Panda ({fastest} "
                f"{full[fastest] * 1e3:.3f} ms) — robokit {m['median_s'] * 1e3:.3f} ms = {ratio:.2f}×: "
                + ("met" if speed_met else "MISSED")
            )
        else:
            speed_met = True
            m["target_speed_vacuous"] = 1.0
            lines.append(
                "target: median no slower than the fastest peer at 100 % on the Panda — no peer reached 100 %: "
                "nothing to compare with (met)"
            )
        m["target_speed_met"] = float(speed_met)
    lines.extend(_skip_lines())
    return "\n".join(lines)
