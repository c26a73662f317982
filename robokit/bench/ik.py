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
:data:`MAX_TOTAL_ITERATIONS` steps in all, the tolerances above as their stopping rule (:func:`descend`,
:func:`restarting`). rtb keeps its own.

- ``robokit``: :func:`robokit.ik.solve` with its default options (its own budget and seeded restarts,
  ``rng`` seeded per target; the compiled core when it is built, the note says which ran), imported when the
  topic runs; skipped with a line when it cannot be.
- ``robokit_python``: the same with ``IKOptions(backend="python")`` (the same steps in the Python loop), to
  show what the compiled core buys.
- ``dls``: the baseline the issue names, a plain damped-least-squares loop on raw Pinocchio
  (:mod:`robokit.bench.peers.dls`).
- the peers, one adapter module each in :mod:`robokit.bench.peers` (:data:`PEER_SOLVERS`), when their
  ``[peers]`` extra is installed: ``pink_daqp`` / ``pink_proxqp`` (:mod:`~robokit.bench.peers.pink_`: pink's
  differential IK iterated to convergence on the same Pinocchio model), ``mink``
  (:mod:`~robokit.bench.peers.mink_`: the same loop on MuJoCo's model of the same chain) and ``rtb``
  (:mod:`~robokit.bench.peers.roboticstoolbox_`: the compiled ``ETS.ik_LM``); their docstrings state the
  settings and why.

Each peer's forward kinematics is checked against Pinocchio's on seeded configurations first (metric
``fk_error``); a peer that is missing, fails to build or disagrees is skipped with one line saying why.

**Timing**: every solve is timed alone with ``time.perf_counter_ns`` in this process, solvers interleaved per
target in an order shuffled per target (seeded) so that a slow phase of the machine hits all alike, garbage
collection off inside a target, BLAS on one thread (:func:`robokit.bench.run`). One record per robot and
solver; its ``metrics`` hold ``success_rate``, ``median_s`` and ``p95_s`` (over all targets, failures
included), ``iterations_median`` (where the solver reports them), and the rates and counts above. The record's
own ``median_s`` is the harness's interleaved timing of one representative solve (the first target every
solver solved at its first attempt, from its start), not the problem set's. :func:`summary` prints the
side-by-side table and records the issue's two targets on every robot's set as measured facts: 100 % success
within limits for robokit (metric ``target_success_met``), and its median at or below rtb's ``ik_LM``
(:data:`SPEED_BASELINE`; the fastest peer at 100 % when rtb is not) (metric ``target_speed_met`` and a
``targets`` entry ``{baseline, factor 1, ratio, met}``), then the three ratios of the run in one line.
"""

from __future__ import annotations

import functools
import gc
import math
import random
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import load
from robokit.bench import Case, peers
from robokit.ik.limits import limited_coordinates
from robokit.robot import Robot

__all__ = [
    "FK_TOLERANCE",
    "LIMIT_TOLERANCE",
    "MAX_ITERATIONS",
    "MAX_RESTARTS",
    "MAX_TOTAL_ITERATIONS",
    "N_TARGETS",
    "PEER_SOLVERS",
    "PINK_DAMPING",
    "POSITION_TOLERANCE",
    "QUICK_TARGETS",
    "ROBOTS",
    "ROTATION_TOLERANCE",
    "SOLVERS",
    "SPEED_BASELINE",
    "Attempt",
    "Outcome",
    "Prepared",
    "Problem",
    "Solver",
    "Verdict",
    "cases",
    "check_solution",
    "checked_fk_error",
    "converged",
    "descend",
    "limit_violation",
    "make_problem",
    "pose_errors",
    "restarting",
    "summary",
    "with_restarts",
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
#: Tikhonov damping of pink's and mink's QP (pink's default 1e-12 makes daqp report no solution).
PINK_DAMPING = 1e-8
#: Largest |K_peer(q) − K_pin(q)| (entries of the 4 × 4 placement) with which a peer is timed.
FK_TOLERANCE = 1e-9

#: robot → (Pinocchio frame of the target, the URDF link it is); the models are built in :func:`_load`.
ROBOTS: dict[str, tuple[str, str]] = {
    "panda": ("panda_hand", "panda_hand"),
    "ur5": ("tool0", "tool0"),
    "talos": ("gripper_left_base_link", "gripper_left_base_link"),
}
_TALOS_ARM = tuple(f"arm_left_{i}_joint" for i in range(1, 8))
_PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
#: The peers' solvers: name → (the peer, a key of :data:`robokit.bench.peers.ADAPTERS`; the keyword options
#: of its adapter's ``make_solver``).
PEER_SOLVERS: dict[str, tuple[str, dict[str, Any]]] = {
    "pink_daqp": ("pink", {"qp_solver": "daqp"}),
    "pink_proxqp": ("pink", {"qp_solver": "proxqp"}),
    "mink": ("mink", {}),
    "rtb": ("roboticstoolbox", {}),
}
#: Every solver, in display order (peers only when importable).
SOLVERS = ("robokit", "robokit_python", "dls", *PEER_SOLVERS)

#: The solvers this run's :func:`cases` skipped: solver → why → on which robots (:func:`summary` reports them).
_skipped: dict[str, dict[str, list[str]]] = {}


# -- problem sets --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Problem:
    """A seeded IK problem set on one robot: targets = FK of ``goals``, one start and the restarts per target."""

    name: str
    robot: Robot
    frame: str  #: the Pinocchio frame whose pose is the target
    frame_id: int
    targets: tuple[pin.SE3, ...]  #: M* = K(q*), (N,)
    goals: np.ndarray  #: q* (N, nq), uniform within the limits
    starts: np.ndarray  #: q₀ (N, nq), uniform within the limits
    restarts: np.ndarray  #: (N, MAX_RESTARTS, nq), for the loops written here
    seeds: tuple[int, ...]  #: per target, the seed of robokit's rng
    locked: Mapping[str, float]  #: joints of the URDF locked in ``robot``, at these values [rad or m]
    urdf_path: str
    link: str  #: the URDF link that ``frame`` is (where the peers' chain URDF ends)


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
    if limited_coordinates(model)[0].size == model.nq:
        return rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, size=(*shape, model.nq))
    flat = [robot.random_configuration(rng) for _ in range(int(np.prod(shape)))]
    return np.array(flat).reshape(*shape, model.nq)


def make_problem(name: str, n: int, rng: np.random.Generator) -> Problem:
    """The problem set of robot ``name`` (a key of :data:`ROBOTS`) with ``n`` targets, from ``rng``."""
    robot, locked = _load(name)
    frame, link = ROBOTS[name]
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
        name,
        robot,
        frame,
        fid,
        tuple(targets),
        goals,
        starts,
        restarts,
        seeds,
        locked,
        str(robot.urdf_path),
        link,
    )


# -- the verdict -----------------------------------------------------------------------------------------------


def limit_violation(model: pin.Model, q: np.ndarray) -> float:
    """max over the bounded coordinates of q (nq,) of max(lower − q, q − upper, 0) [rad or m]; ``inf`` for a q
    of the wrong shape or with a non-finite entry. Continuous joints and free-flyers have no position limit."""
    q = np.asarray(q, dtype=float)
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        return math.inf
    idx = limited_coordinates(model)[0]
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
    position_error, rotation_error = pose_errors(data.oMf[frame_id], target)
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


def pose_errors(M: pin.SE3, target: pin.SE3) -> tuple[float, float]:
    """(‖p − p*‖ [m], ‖log₃(R*ᵀ R)‖ [rad]) of the frame pose M = (R, p) against the target M* = (R*, p*)."""
    return (
        float(np.linalg.norm(M.translation - target.translation)),
        float(np.linalg.norm(pin.log3(target.rotation.T @ M.rotation))),
    )


def converged(M: pin.SE3, target: pin.SE3) -> bool:
    """The stopping rule of the loops written here: both tolerances of the verdict hold at the frame pose M."""
    position_error, rotation_error = pose_errors(M, target)
    return position_error <= POSITION_TOLERANCE and rotation_error <= ROTATION_TOLERANCE


# -- solvers: what every loop written here shares ---------------------------------------------------------------


class Outcome(NamedTuple):
    """What a solver returned: its q (nq,), the iterations and restarts it reports (``None``: it does not
    say), and its own success flag."""

    q: np.ndarray
    iterations: int | None
    restarts: int | None
    claimed: bool


#: A prepared solver: target index → Outcome.
Solver = Callable[[int], Outcome]


class Prepared(NamedTuple):
    """A solver made for one :class:`Problem`: what every adapter's ``make_solver`` returns."""

    solve: Solver
    note: str  #: one sentence on what it is and its settings, joined into the records' note
    fk_error: float | None = None  #: a peer's :func:`checked_fk_error` (``None``: Pinocchio's own FK)


#: One attempt of a loop on its target: (start, step budget) → (q, steps taken, converged).
Attempt = Callable[[np.ndarray, int], tuple[np.ndarray, int, bool]]


def descend(
    pose: Callable[[], pin.SE3],
    step: Callable[[], object],
    current: Callable[[], np.ndarray],
    target: pin.SE3,
    budget: int,
    *,
    failures: tuple[type[Exception], ...] = (),
) -> tuple[np.ndarray, int, bool]:
    """One attempt of an iterative solver: ``step()`` until the frame pose ``pose()`` is within the
    tolerances of ``target`` (:func:`converged`), at most ``budget`` steps; an exception of ``failures`` (a
    peer's "no solution") ends the attempt as failed. Returns (``current()``, steps taken, converged)."""
    k = 0
    try:
        for k in range(budget + 1):
            if converged(pose(), target):
                return current(), k, True
            if k == budget:
                break
            step()
    except failures:
        return current(), k, False
    return current(), budget, False


def with_restarts(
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
        q, steps, ok = attempt(start.copy(), min(per_start, total - used))
        used += steps
        if ok:
            return Outcome(q, used, k, True)
        if used >= total:
            break
    return Outcome(q, used, k, False)


def restarting(
    problem: Problem, attempt: Callable[[int, np.ndarray, int], tuple[np.ndarray, int, bool]]
) -> Solver:
    """The solver that runs ``attempt(i, start, budget)`` on target i from its start, then from its shared
    restart configurations, within the budget of the loops written here (:func:`with_restarts`)."""

    def solve(i: int) -> Outcome:
        return with_restarts(functools.partial(attempt, i), problem.starts[i], problem.restarts[i])

    return solve


def checked_fk_error(
    peer: str, problem: Problem, fk: Callable[[np.ndarray], np.ndarray], rng: np.random.Generator
) -> float:
    """max |K_peer(q) − K_pin(q)| (entries of the 4 × 4 placement of the target frame) over 5 seeded
    configurations; raises ``RuntimeError`` (the peer is skipped) when it exceeds :data:`FK_TOLERANCE`."""
    model, data = problem.robot.model, problem.robot.model.createData()
    err = 0.0
    for _ in range(5):
        q = problem.robot.random_configuration(rng)
        pin.framesForwardKinematics(model, data, q)
        err = max(err, float(np.max(np.abs(fk(q) - data.oMf[problem.frame_id].homogeneous))))
    if not err <= FK_TOLERANCE:
        raise RuntimeError(f"{peer}'s forward kinematics differs from Pinocchio's by {err:.1e}")
    return err


# -- solvers: robokit, the baseline, the peers --------------------------------------------------------------------


def _robokit_solver(problem: Problem, backend: str) -> Prepared:
    """robokit.ik.solve through its public API only."""
    from dataclasses import asdict

    from robokit import ik
    from robokit.errors import RobokitError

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
            rng=problem.seeds[i],  # a seed per target: robokit's restarts are reproducible
            options=options,
        )
        return Outcome(np.asarray(r.q), int(r.iterations), int(r.restarts), bool(r.success))

    name = "robokit" if backend == "auto" else f"robokit_{backend}"
    note = f"{name} = robokit.ik.solve with IKOptions({listed}), rng seeded per target; the starts ran {ran}"
    if ran != "compiled":  # why not, in robokit's own words: what backend="compiled" answers
        try:
            ik.solve(
                robot,
                problem.targets[0],
                frame,
                q0=problem.starts[0],
                options=ik.IKOptions(backend="compiled"),
            )
        except RobokitError as exc:
            note += f" ({str(exc).splitlines()[0]})"
    return Prepared(solve, note)


def _prepare(name: str, problem: Problem, rng: np.random.Generator) -> Prepared:
    """Solver ``name`` (of :data:`SOLVERS`) made for ``problem``; a peer's adapter is imported here."""
    if name in ("robokit", "robokit_python"):
        return _robokit_solver(problem, "auto" if name == "robokit" else "python")
    if name == "dls":
        from robokit.bench.peers import dls

        return dls.make_solver(problem, rng)
    peer, options = PEER_SOLVERS[name]
    prepared: Prepared = peers.adapter(peer).make_solver(problem, rng, **options)
    return prepared


def _skip(solver: str, robot: str, exc: BaseException) -> None:
    _skipped.setdefault(solver, {}).setdefault(peers.skip_reason(exc), []).append(robot)


def _skip_lines() -> list[str]:
    """One line per skipped solver and reason (the robots named unless it was skipped on all of them)."""
    lines = []
    for solver, reasons in _skipped.items():
        kind = "peer" if solver in PEER_SOLVERS else "solver"
        for reason, robots in reasons.items():
            where = "" if set(robots) == set(ROBOTS) else f" on {', '.join(robots)}"
            lines.append(f"{kind} {solver} skipped{where} ({reason})")
    return lines


def _solvers(problem: Problem, rng: np.random.Generator) -> dict[str, Prepared]:
    """The solvers of :data:`SOLVERS` that could be made for ``problem``; the others are recorded as
    skipped, with why. ``rng`` gives one seed, whatever is installed; each solver draws its checks from its
    own generator of that seed, so that the next robot's problem set does not depend on which peers ran."""
    seed = int(rng.integers(2**63))
    solvers: dict[str, Prepared] = {}
    for k, name in enumerate(SOLVERS):
        try:
            solvers[name] = _prepare(name, problem, np.random.default_rng([seed, k]))
        except Exception as exc:
            _skip(name, problem.name, exc)
    return solvers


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
        prepared = _solvers(problem, rng)
        solvers = {solver: p.solve for solver, p in prepared.items()}
        timed = _time_solvers(problem, solvers, rng)
        metrics: dict[str, dict[str, float]] = {}
        verdicts: dict[str, list[Verdict]] = {}
        for solver, (times, outcomes) in timed.items():
            metrics[solver], verdicts[solver] = _metrics(problem, times, outcomes)
            fk_error = prepared[solver].fk_error
            if fk_error is not None:
                metrics[solver]["fk_error"] = fk_error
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
                + "; ".join(p.note for p in prepared.values())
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


#: How the summary names each robot's problem set in its target lines.
_DISPLAY = {"panda": "the Panda", "ur5": "the UR5", "talos": "the Talos arm"}
#: The peer whose median the issue's speed target names (roboticstoolbox's compiled ik_LM).
SPEED_BASELINE = "rtb"


def _targets(robot: str, by: Mapping[str, dict[str, object]]) -> tuple[list[str], str | None]:
    """The issue's two targets on one robot's problem set, written into robokit's record as measured facts:
    the summary's lines, and the ratio of robokit's median to the baseline's ("ur5 0.93× rtb"; ``None``
    without a baseline)."""
    where = _DISPLAY.get(robot, robot)
    rk = by.get("robokit")
    if rk is None:
        return [f"targets on {where}: not evaluated (robokit.ik.solve did not run)"], None
    m = _m(rk)
    success_met = m["success_rate"] == 1.0
    m["target_success_met"] = float(success_met)
    lines = [
        f"target: 100 % success within limits on {where} — robokit {100 * m['success_rate']:.1f} %: "
        + ("met" if success_met else "MISSED")
    ]
    full = {
        impl: _m(r)["median_s"]
        for impl, r in by.items()
        if impl in PEER_SOLVERS and _m(r)["success_rate"] == 1.0
    }
    ratio_text = None
    if full:
        # the peer the issue names when it reached 100 % here, else the fastest peer that did
        baseline = SPEED_BASELINE if SPEED_BASELINE in full else min(full, key=full.__getitem__)
        ratio = m["median_s"] / full[baseline]
        speed_met = ratio <= 1.0
        m["baseline_median_s"] = full[baseline]
        m["fastest_full_peer_median_s"] = min(full.values())
        rk["targets"] = [{"baseline": baseline, "factor": 1.0, "ratio": ratio, "met": speed_met}]
        ratio_text = f"{robot} {ratio:.2f}× {baseline}"
        lines.append(
            f"target: median at or below {baseline}'s at 100 % on {where} ({full[baseline] * 1e3:.3f} ms) — "
            f"robokit {m['median_s'] * 1e3:.3f} ms = {ratio:.2f}×: " + ("met" if speed_met else "MISSED")
        )
    else:
        speed_met = True
        m["target_speed_vacuous"] = 1.0
        ran = "no peer reached 100 %" if any(impl in PEER_SOLVERS for impl in by) else "no peer ran"
        lines.append(
            f"target: median at or below a peer's at 100 % on {where} — {ran}: nothing to compare with (met)"
        )
    m["target_speed_met"] = float(speed_met)
    return lines, ratio_text


def summary(records: list[dict[str, object]]) -> str:
    """The side-by-side table per robot (success within limits, median and p95 time over the targets,
    iterations), then the issue's two targets on every robot's problem set as measured facts, written into
    robokit's record of that robot: 100 % success within limits (metric ``target_success_met``), and a median
    at or below :data:`SPEED_BASELINE`'s (rtb's ``ik_LM``) when it reached 100 % there, else the fastest peer
    that did (metric ``target_speed_met`` (1 or 0), ``baseline_median_s``, ``fastest_full_peer_median_s``, and
    a ``targets`` entry ``{baseline, factor 1, ratio, met}``; without any peer at 100 % the speed target has
    nothing to compare with: met, metric ``target_speed_vacuous`` = 1); then the ratios of the run in one line,
    then the solvers skipped."""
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
    ratios = []
    for robot, by in by_robot.items():
        target_lines, ratio = _targets(robot, by)
        lines.extend(target_lines)
        if ratio is not None:
            ratios.append(ratio)
    if ratios:
        lines.append("robokit's median over the baseline's, this run: " + ", ".join(ratios))
    lines.extend(_skip_lines())
    return "\n".join(lines)
