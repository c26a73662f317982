"""Benchmark topic ``planning`` (§6.4): robokit's planners against OMPL and pyroboplan on seeded problem sets.

**Scenes** (:mod:`robokit.planning.scenes`, :data:`SCENES`; ``--quick``: :data:`QUICK_SCENES`):
``pyroboplan_panda`` — pyroboplan's example scene, its Panda URDF and SRDF read from the installed pyroboplan
package and its five obstacles, 74 collision pairs (skipped with a line when pyroboplan is not installed) —,
``panda`` (the same obstacles around example-robot-data's Panda, 128 pairs), ``talos_arm_shelves`` and
``free_flyer_wall`` (SE(3)). The Panda scenes plan in the arm's 7 joints (fingers locked).

**Problems** (:func:`robokit.planning.scenes.problems`): :data:`N_PROBLEMS` seeded start/goal pairs per scene
(``--quick``: :data:`QUICK_PROBLEMS`), both within the bounds and collision-free, not joined by a free straight
segment; each problem is planned :data:`SEEDS` times (``--quick``: :data:`QUICK_SEEDS`) with different planner
seeds (robokit's ``rng``, pyroboplan's ``rng_seed``; OMPL has one process-wide seed). Every planner gets the same
problems and the wall-clock limit :data:`TIME_LIMIT` per plan.

**Planners** (:data:`SOLVERS`): robokit's ``rrt_connect``, ``prm`` and ``lazy_prm`` through
:func:`robokit.planning.planner.plan` (edges certified by the space's edge check, §6.4.3), then
:func:`robokit.planning.shortcutting.shortcut`; robokit's ``rrt_connect`` again with the sampled edge check at
δ that the peers get (``robokit_rrt_connect_sampled``: the same checker, planner against planner); the peers
(:mod:`robokit.bench.peers.ompl_`: OMPL's RRTConnect and PRM with robokit's raw collision test as validity
checker and motion validation at δ = :data:`RESOLUTION` rad; :mod:`robokit.bench.peers.pyroboplan_`:
pyroboplan's RRT-Connect with checks ≤ δ apart, on its own scene only), each with its own simplification
(OMPL's ``simplifySolution``, pyroboplan's ``shortcut_path``). A missing peer is skipped with one line naming
it and its install command.

**Verdict**, computed here on every returned path, never taken from a planner: the path starts at q_start and
ends at q_goal, and every straight segment between consecutive rows — the geodesic ``pin.interpolate``, the
motion every planner here validated — is re-checked with raw ``pin.computeCollisions`` (stop at the first
colliding pair, its own ``Data``) at samples ≤ :data:`RECHECK_RESOLUTION` apart in the joint-space norm
(10 × finer than δ = 0.05 rad, and the 0.005 rad of the issue): ``colliding`` counts the paths with a colliding
sample, for the raw path and for the shortened one (target: none for robokit).

**Figures**, one record per (scene, planner), in its ``metrics``: ``plans``, ``success_rate`` (a plan within
:data:`TIME_LIMIT`), ``median_s`` and ``p95_s`` of the planning time over all plans (failures at their time),
``shorten_median_s``, ``length_median`` and ``shortened_length_median`` (the manifold metric of the space,
robokit's ``path_length``, on every planner's paths), ``waypoints_median``, ``checks_median`` (robokit: its
``collision_checks`` — configuration tests and edge queries; OMPL: calls of the validity checker, i.e.
``pin.computeCollisions``; pyroboplan: not counted), ``configurations_median`` (the configurations at which
the collision model was evaluated while planning — robokit: its configuration tests and the edge check's
samples, where the certified check computes the distances of the pairs not yet certified; OMPL: its validity
calls) and ``pair_queries_median`` (robokit: pair distance computations of the certified check), ``colliding_raw`` and
``colliding_shortened`` (paths), ``endpoint_errors``. Each plan is timed alone with ``perf_counter`` (the
planner's call; the shortening timed apart), planners interleaved in an order shuffled per problem, garbage
collection off inside a problem, BLAS on one thread. The record's own ``median_s`` is the harness's timing of
one representative plan (the first problem every planner solved), not the problem set's.

:func:`summary` prints the table per scene and the issue's targets as measured facts on robokit's
``rrt_connect`` record of the Panda scenes: 100 % success within :data:`TIME_LIMIT`; its median over OMPL's
RRTConnect median with the same checker (a ``targets`` entry, factor 1); no colliding path, raw or shortened,
at the re-check; and its ratio to VAMP's RRT-Connect median :data:`VAMP_MEDIAN_S` on this scene
[Thomason, Kingston, Kavraki 2024] (the long-range aim; VAMP plans on its own sphere model of the Panda, and
its source build downloads from the internet: it is not run here).
"""

from __future__ import annotations

import functools
import gc
import math
import random
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np
import pinocchio as pin

from robokit.bench import Case, peers
from robokit.robot import Robot

__all__ = [
    "N_PROBLEMS",
    "PEER_SOLVERS",
    "QUICK_PROBLEMS",
    "QUICK_SCENES",
    "QUICK_SEEDS",
    "RECHECK_RESOLUTION",
    "RESOLUTION",
    "RETIME_FAILED_LIMIT",
    "ROBOKIT_PLANNERS",
    "SAMPLED_PLANNERS",
    "SCENES",
    "SEEDS",
    "SOLVERS",
    "TIME_LIMIT",
    "VAMP_MEDIAN_S",
    "Outcome",
    "Prepared",
    "Recheck",
    "Solve",
    "cases",
    "recheck",
    "run_scene",
    "summary",
]

TOPIC = "planning"
SECTION = "6.4"
#: The scenes of a full run and of ``--quick`` (names of :data:`robokit.planning.scenes.SCENES`).
SCENES = ("pyroboplan_panda", "panda", "talos_arm_shelves", "free_flyer_wall")
QUICK_SCENES = ("pyroboplan_panda", "panda", "free_flyer_wall")
#: Problems per scene and planner seeds per problem, full run and ``--quick``.
N_PROBLEMS = 50
QUICK_PROBLEMS = 3
SEEDS = 2
QUICK_SEEDS = 1
#: Wall-clock limit of one plan [s], and of the harness's re-timing of a plan the planner failed.
TIME_LIMIT = 10.0
RETIME_FAILED_LIMIT = 0.5
#: δ: the resolution of the sampled edge checks of the peers [rad] (OMPL's longest valid segment,
#: pyroboplan's max_step_size: consecutive checked states at most δ apart in the joint-space norm).
RESOLUTION = 0.05
#: The re-check of every returned path [rad]: 10 × finer than δ, and the issue's 0.005 rad.
RECHECK_RESOLUTION = min(RESOLUTION / 10.0, 0.005)
#: VAMP's RRT-Connect median on pyroboplan's Panda scene [s] (the issue's figure; not measured here).
VAMP_MEDIAN_S = 0.46e-3
#: robokit's planners timed (names of :data:`robokit.planning.planner.PLANNERS`).
ROBOKIT_PLANNERS = ("rrt_connect", "prm", "lazy_prm")
#: The peers' planners: name → (the peer, a key of :data:`robokit.bench.peers.ADAPTERS`; its options; the
#: scenes it runs on, ``None``: every scene).
PEER_SOLVERS: dict[str, tuple[str, dict[str, Any], tuple[str, ...] | None]] = {
    "ompl_rrt_connect": ("ompl", {"planner": "rrt_connect"}, None),
    "ompl_prm": ("ompl", {"planner": "prm"}, None),
    "pyroboplan_rrt_connect": ("pyroboplan", {}, ("pyroboplan_panda",)),
}
#: robokit's planners run again with the peers' sampled edge check at δ (planner against planner).
SAMPLED_PLANNERS = ("rrt_connect",)
#: Every planner, in display order.
SOLVERS = (
    *(f"robokit_{p}" for p in ROBOKIT_PLANNERS),
    *(f"robokit_{p}_sampled" for p in SAMPLED_PLANNERS),
    *PEER_SOLVERS,
)
#: The planner whose median the speed target compares, and its baseline.
TARGET_SOLVER = "robokit_rrt_connect"
SPEED_BASELINE = "ompl_rrt_connect"
#: The scenes of the success and speed targets.
TARGET_SCENES = ("pyroboplan_panda", "panda")

#: What this run skipped: solver → why → on which scenes (:func:`summary` reports it).
_skipped: dict[str, dict[str, list[str]]] = {}


class Outcome(NamedTuple):
    """What one plan returned: success, the raw path and the shortened one ((k, nq); (0, nq) on failure), the
    planning and shortening times [s] measured around the calls, the collision checks the planner reports
    (``None``: not counted), its reason, and (``None``: not counted) the configurations at which the robot's
    collision model was evaluated while planning (a collision test or the distances of the pairs) and the pair
    distance computations."""

    success: bool
    path: np.ndarray
    shortened: np.ndarray
    plan_s: float
    shorten_s: float
    checks: int | None
    reason: str
    configurations: int | None = None
    pair_queries: int | None = None


class Solve(Protocol):
    """A prepared planner: (q_start, q_goal, seed) → Outcome, within ``limit`` [s] (``None``: the time limit it
    was made with)."""

    def __call__(
        self, q_start: np.ndarray, q_goal: np.ndarray, seed: int, limit: float | None = None, /
    ) -> Outcome: ...


class Prepared(NamedTuple):
    """A planner made for one scene: what every adapter's ``make_planner`` returns."""

    solve: Solve
    note: str  #: one sentence on what it is and its settings, joined into the records' note


# -- the verdict ---------------------------------------------------------------------------------------------


class Recheck(NamedTuple):
    """The re-check of one path: does a sample of a segment collide; where (segment index, t), how many
    configurations were checked; whether the endpoints are q_start and q_goal."""

    colliding: bool
    segment: int
    t: float
    samples: int
    endpoints_ok: bool


def recheck(
    robot: Robot,
    path: np.ndarray,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    *,
    resolution: float = RECHECK_RESOLUTION,
    data: Any = None,
    collision_data: Any = None,
) -> Recheck:
    """Re-check ``path`` (k, nq) with raw Pinocchio: every geodesic segment between consecutive rows sampled at
    n + 1 points, n = ⌈‖q_{i+1} ⊖ q_i‖ / resolution⌉ (``pin.difference``'s Euclidean norm), each tested with
    ``pin.computeCollisions`` (stop at the first pair) on the robot's collision model, its own Data unless
    given. The endpoints are compared with q_start and q_goal (1e-9, on ``pin.difference``)."""
    model, cmodel = robot.model, robot.collision_model
    data = model.createData() if data is None else data
    cdata = cmodel.createData() if collision_data is None else collision_data
    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[0] == 0:
        return Recheck(False, -1, math.nan, 0, False)
    ends = float(np.linalg.norm(pin.difference(model, P[0], q_start))) <= 1e-9 and (
        float(np.linalg.norm(pin.difference(model, P[-1], q_goal))) <= 1e-9
    )
    compute, interpolate = pin.computeCollisions, pin.interpolate
    samples = 1
    if compute(model, data, cmodel, cdata, P[0], True):
        return Recheck(True, 0, 0.0, samples, ends)
    for i in range(len(P) - 1):
        a, b = P[i], P[i + 1]
        n = max(1, math.ceil(float(np.linalg.norm(pin.difference(model, a, b))) / resolution))
        for k in range(1, n + 1):
            samples += 1
            q = b if k == n else interpolate(model, a, b, k / n)
            if compute(model, data, cmodel, cdata, q, True):
                return Recheck(True, i, k / n, samples, ends)
    return Recheck(False, -1, math.nan, samples, ends)


# -- planners --------------------------------------------------------------------------------------------------


def _robokit_planner(space: Any, planner: str, *, time_limit: float, sampled: bool = False) -> Prepared:
    """robokit's ``planner`` through :func:`robokit.planning.planner.plan` (its default options), then
    :func:`robokit.planning.shortcutting.shortcut` (its defaults), both seeded with the problem's seed.

    ``sampled``: the space's edge check is the sampled one at δ (``EdgeChecker(space, certified=False,
    resolution=RESOLUTION)``, the check OMPL and pyroboplan are given) instead of the certified one: the same
    planner with the peers' checker, to compare planner against planner; its paths may collide between samples.
    """
    from robokit.planning.planner import plan, planner_class
    from robokit.planning.shortcutting import shortcut

    if sampled:
        from robokit.planning.edges import EdgeChecker

        space._edges = EdgeChecker(space, certified=False, resolution=RESOLUTION)  # the space's edge check
    cls = planner_class(planner)
    options = getattr(cls, "Options", None)
    listed = repr(options()) if isinstance(options, type) else "its defaults"
    perf = time.perf_counter
    nq = space.nq
    edges = space.edges

    def solve(q_start: np.ndarray, q_goal: np.ndarray, seed: int, limit: float | None = None) -> Outcome:
        # configurations evaluated = the space's own tests (its checks that are not edge queries) + the edge
        # check's samples; pair queries = the certified check's distance computations (0 when sampled)
        before = (space.checks - edges.checks, edges.samples, edges.queries)
        t0 = perf()
        r = plan(space, q_start, q_goal, planner=planner, rng=seed, time_limit=limit or time_limit)
        plan_s = perf() - t0
        configurations = space.checks - edges.checks - before[0] + edges.samples - before[1]
        queries = edges.queries - before[2]
        checks = int(r.collision_checks)
        if not r.success:
            empty = np.zeros((0, nq))
            return Outcome(False, empty, empty, plan_s, 0.0, checks, str(r.reason), configurations, queries)
        t0 = perf()
        short = shortcut(space, r.path, rng=seed)
        shorten_s = perf() - t0
        path = np.asarray(r.path)
        return Outcome(True, path, np.asarray(short), plan_s, shorten_s, checks, "", configurations, queries)

    how = f"sampled edges at δ = {RESOLUTION:g} rad" if sampled else "certified edges (§6.4.3)"
    note = (
        f"robokit_{planner}{'_sampled' if sampled else ''} = robokit.planning.plan(space, q_start, q_goal, "
        f"planner={planner!r}, rng=seed, time_limit={time_limit:g}) with {listed}, {how}, then "
        "planning.shortcut(space, path, rng=seed) (its defaults, the same edge check)"
    )
    return Prepared(solve, note)


def _prepare(name: str, space: Any, seed: int, *, time_limit: float) -> Prepared:
    """Planner ``name`` (of :data:`SOLVERS`) made for the scene of ``space``; a peer's adapter imported here."""
    if name.startswith("robokit_"):
        planner = name[len("robokit_") :]
        sampled = planner.endswith("_sampled")
        planner = planner.removesuffix("_sampled")
        return _robokit_planner(space, planner, time_limit=time_limit, sampled=sampled)
    peer, options, _ = PEER_SOLVERS[name]
    module = peers.adapter(peer)
    if peer == "pyroboplan":
        from robokit.planning.tree import RRTConnectOptions

        prepared: Prepared = module.make_planner(
            space, step=RRTConnectOptions().step, resolution=RESOLUTION, time_limit=time_limit
        )
        return prepared
    prepared = module.make_planner(space, resolution=RESOLUTION, time_limit=time_limit, seed=seed, **options)
    return prepared


def _skip(solver: str, scene: str, exc: BaseException | str) -> None:
    reason = exc if isinstance(exc, str) else peers.skip_reason(exc)
    _skipped.setdefault(solver, {}).setdefault(reason, []).append(scene)


def _skip_lines(scenes: Sequence[str]) -> list[str]:
    lines = []
    for solver, reasons in _skipped.items():
        kind = "peer" if solver in PEER_SOLVERS else ("scene" if solver.startswith("scene ") else "planner")
        label = solver[len("scene ") :] if kind == "scene" else solver
        for reason, where in reasons.items():
            at = "" if kind == "scene" or set(where) >= set(scenes) else f" on {', '.join(where)}"
            lines.append(f"{kind} {label} skipped{at} ({reason})")
    return lines


def _solvers(
    scene: Any, seed: int, *, time_limit: float, solvers: Sequence[str] = SOLVERS
) -> dict[str, Prepared]:
    """The planners of ``solvers`` that could be made for ``scene``, each on its own ConfigurationSpace (its own
    counters and caches); the others recorded as skipped, with why."""
    made: dict[str, Prepared] = {}
    for name in solvers:
        only = PEER_SOLVERS[name][2] if name in PEER_SOLVERS else None
        if only is not None and scene.name not in only:
            continue  # a peer that runs on its own scene only
        try:
            made[name] = _prepare(name, scene.space(), seed, time_limit=time_limit)
        except Exception as exc:
            _skip(name, scene.name, exc)
    return made


# -- timing and figures -------------------------------------------------------------------------------------------


class _Plan(NamedTuple):
    problem: int
    seed: int
    outcome: Outcome


def _time_solvers(
    problems: Any, solvers: Mapping[str, Solve], seeds: int, rng: np.random.Generator, label: str
) -> dict[str, list[_Plan]]:
    """solver → its plans: every (problem, seed) planned by every solver, interleaved in an order shuffled per
    problem, garbage collection off inside a problem."""
    from tqdm import tqdm

    names = list(solvers)
    plans: dict[str, list[_Plan]] = {name: [] for name in names}
    shuffle = random.Random(int(rng.integers(2**32)))
    was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        for i in tqdm(
            range(len(problems)), desc=f"planning {label}", unit="problem", leave=False, disable=None
        ):
            q_start, q_goal = problems.starts[i], problems.goals[i]
            for j in range(seeds):
                seed = (problems.seeds[i] + 7919 * j) % (2**31 - 1)
                for name in shuffle.sample(names, len(names)):
                    plans[name].append(_Plan(i, seed, solvers[name](q_start, q_goal, seed)))
            gc.collect(1)
    finally:
        if was_enabled:
            gc.enable()
    return plans


def _median(x: Sequence[float]) -> float:
    return float(np.median(x)) if len(x) else math.nan


def _metrics(scene: Any, problems: Any, plans: Sequence[_Plan]) -> dict[str, float]:
    """The record's metrics of one planner on one scene (the paths re-checked here)."""
    robot = scene.robot
    space = scene.space()
    data, cdata = robot.model.createData(), robot.collision_model.createData()
    times = [p.outcome.plan_s for p in plans]
    solved = [p for p in plans if p.outcome.success]
    colliding_raw = colliding_short = endpoint_errors = 0
    samples = 0
    for p in solved:
        qs, qg = problems.starts[p.problem], problems.goals[p.problem]
        for path, is_raw in ((p.outcome.path, True), (p.outcome.shortened, False)):
            r = recheck(robot, path, qs, qg, data=data, collision_data=cdata)
            samples += r.samples
            endpoint_errors += not r.endpoints_ok
            if r.colliding:
                if is_raw:
                    colliding_raw += 1
                else:
                    colliding_short += 1
    n = len(plans)
    checks = [p.outcome.checks for p in plans if p.outcome.checks is not None]
    m: dict[str, float] = {
        "plans": float(n),
        "problems": float(len(problems)),
        "success_rate": len(solved) / n if n else math.nan,
        "median_s": _median(times),
        "p95_s": float(np.percentile(times, 95)) if n else math.nan,
        "solved_median_s": _median([p.outcome.plan_s for p in solved]),
        "shorten_median_s": _median([p.outcome.shorten_s for p in solved]),
        "length_median": _median([space.path_length(p.outcome.path) for p in solved]),
        "shortened_length_median": _median([space.path_length(p.outcome.shortened) for p in solved]),
        "waypoints_median": _median([len(p.outcome.path) for p in solved]),
        "shortened_waypoints_median": _median([len(p.outcome.shortened) for p in solved]),
        "colliding_raw": float(colliding_raw),
        "colliding_shortened": float(colliding_short),
        "endpoint_errors": float(endpoint_errors),
        "recheck_resolution": RECHECK_RESOLUTION,
        "recheck_samples": float(samples),
    }
    if len(checks) == n and n:
        m["checks_median"] = _median([float(c) for c in checks])
    for key, values in (
        ("configurations_median", [p.outcome.configurations for p in plans]),
        ("pair_queries_median", [p.outcome.pair_queries for p in plans]),
    ):
        known = [float(v) for v in values if v is not None]
        if len(known) == n and n:
            m[key] = _median(known)
    return m


def _representative(plans: Mapping[str, Sequence[_Plan]]) -> tuple[int, int, set[str]]:
    """(problem, seed, the planners that solved it) the harness re-times: the first plan solved by the most
    planners."""
    lists = list(plans.values())
    if not lists or not lists[0]:
        return 0, 0, set()
    best, solved = 0, -1
    for k in range(len(lists[0])):
        count = sum(k < len(pl) and pl[k].outcome.success for pl in lists)
        if count > solved:
            best, solved = k, count
    first = lists[0][best]
    who = {name for name, pl in plans.items() if best < len(pl) and pl[best].outcome.success}
    return first.problem, first.seed, who


def run_scene(
    name: str,
    n: int,
    seeds: int,
    rng: np.random.Generator,
    *,
    solvers: Sequence[str] = SOLVERS,
    time_limit: float = TIME_LIMIT,
    rounds: int = 3,
) -> Case | None:
    """The :class:`~robokit.bench.Case` of scene ``name`` (``None`` when the scene cannot be built: recorded as
    skipped): ``n`` problems drawn from ``rng``, each planned ``seeds`` times by each planner of ``solvers``."""
    from robokit.planning import scenes

    try:
        scene = scenes.scene(name)
    except Exception as exc:  # pyroboplan's scene without pyroboplan
        _skip(f"scene {name}", name, exc)
        return None
    problems = scenes.problems(scene, n, rng)
    seed = int(rng.integers(2**31 - 1))
    prepared = _solvers(scene, seed, time_limit=time_limit, solvers=solvers)
    if not prepared:
        return None
    solve = {s: p.solve for s, p in prepared.items()}
    plans = _time_solvers(problems, solve, seeds, rng, name)
    metrics = {s: _metrics(scene, problems, pl) for s, pl in plans.items()}
    k, k_seed, solved_k = _representative(plans)
    qs, qg = problems.starts[k], problems.goals[k]
    # the harness re-times that plan; a planner that failed it gets RETIME_FAILED_LIMIT, not the full limit
    impls: dict[str, Callable[[], object]] = {
        s: functools.partial(
            fn, qs, qg, k_seed, None if s in solved_k else min(time_limit, RETIME_FAILED_LIMIT)
        )
        for s, fn in solve.items()
    }
    failed_k = sorted(set(solve) - solved_k)
    pairs = len(scene.robot.collision_model.collisionPairs)
    for m in metrics.values():
        m["collision_pairs"] = float(pairs)
    baseline = SPEED_BASELINE if SPEED_BASELINE in solve else next(iter(solve))
    return Case(
        TOPIC,
        "plan",
        SECTION,
        name,
        impls,
        {},
        baseline=baseline,
        metrics=metrics,
        rounds=rounds,
        note=(
            f"{n} problems on {name} ({scene.description}; nq = {scene.nq}, {pairs} collision pairs) = seeded "
            f"uniform start/goal pairs within the bounds, both free, not joined by a free straight segment "
            f"(sampled at {scenes.PROBLEM_RESOLUTION} rad), {seeds} planner seed(s) each; time limit {time_limit:g} s "
            f"per plan; every path re-checked with raw pin.computeCollisions at {RECHECK_RESOLUTION:g} rad "
            f"(δ = {RESOLUTION:g} rad / 10); metrics median_s / p95_s over all plans (failures included), each "
            f"plan timed alone, planners interleaved in a shuffled order per problem; record median_s = harness "
            f"timing of problem {k} (seed {k_seed})"
            + (
                f", failed by {', '.join(failed_k)}: re-timed with a {RETIME_FAILED_LIMIT:g} s limit"
                if failed_k
                else ""
            )
            + "; "
            + "; ".join(p.note for p in prepared.values())
        ),
    )


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    _skipped.clear()
    n = QUICK_PROBLEMS if quick else N_PROBLEMS
    seeds = QUICK_SEEDS if quick else SEEDS
    for name in QUICK_SCENES if quick else SCENES:
        case = run_scene(name, n, seeds, rng, solvers=SOLVERS, rounds=2 if quick else 3)
        if case is not None:
            yield case


# -- summary -------------------------------------------------------------------------------------------------


def _num(x: object, spec: str, scale: float = 1.0) -> str:
    if isinstance(x, (int, float)) and math.isfinite(float(x)):
        return format(float(x) * scale, spec)
    return f"{'—':>{int(spec.split('.')[0])}}"


def _m(record: dict[str, object]) -> dict[str, float]:
    metrics = record.get("metrics")
    assert isinstance(metrics, dict)
    return metrics


def _targets(scene: str, by: Mapping[str, dict[str, object]]) -> tuple[list[str], list[str]]:
    """The issue's targets on one scene, written into robokit's RRT-Connect record as measured facts: the
    summary's lines and the ratios ("pyroboplan_panda 0.8× ompl_rrt_connect")."""
    rk = by.get(TARGET_SOLVER)
    if rk is None:
        return [f"targets on {scene}: not evaluated ({TARGET_SOLVER} did not run)"], []
    m = _m(rk)
    lines, ratios = [], []
    success = m["success_rate"] == 1.0
    m["target_success_met"] = float(success)
    lines.append(
        f"target: 100 % success within {TIME_LIMIT:g} s on {scene} — {TARGET_SOLVER} "
        f"{100 * m['success_rate']:.1f} %: " + ("met" if success else "MISSED")
    )
    clean = m["colliding_raw"] == 0.0 and m["colliding_shortened"] == 0.0
    m["target_no_collision_met"] = float(clean)
    lines.append(
        f"target: no colliding path at the {RECHECK_RESOLUTION:g} rad re-check on {scene} — {TARGET_SOLVER} "
        f"{m['colliding_raw']:.0f} raw, {m['colliding_shortened']:.0f} shortened: "
        + ("met" if clean else "MISSED")
    )
    base = by.get(SPEED_BASELINE)
    if base is not None:
        ratio = m["median_s"] / _m(base)["median_s"]
        met = ratio <= 1.0
        m["baseline_median_s"] = _m(base)["median_s"]
        m["target_speed_met"] = float(met)
        rk["targets"] = [{"baseline": SPEED_BASELINE, "factor": 1.0, "ratio": ratio, "met": met}]
        ratios.append(f"{scene} {ratio:.2f}× {SPEED_BASELINE}")
        lines.append(
            f"target: median at or below {SPEED_BASELINE}'s ({_m(base)['median_s'] * 1e3:.2f} ms) on {scene} — "
            f"{TARGET_SOLVER} {m['median_s'] * 1e3:.2f} ms = {ratio:.2f}×: " + ("met" if met else "MISSED")
        )
    else:
        lines.append(
            f"target: median at or below {SPEED_BASELINE}'s on {scene} — {SPEED_BASELINE} did not run"
        )
    vamp = m["median_s"] / VAMP_MEDIAN_S
    m["vamp_ratio"] = vamp
    ratios.append(f"{scene} {vamp:.0f}× VAMP")
    lines.append(
        f"aim: VAMP's RRT-Connect median {VAMP_MEDIAN_S * 1e3:.2f} ms (the issue's figure, sphere model, not run "
        f"here) — {TARGET_SOLVER} {m['median_s'] * 1e3:.2f} ms = {vamp:.0f}× VAMP"
    )
    return lines, ratios


def summary(records: list[dict[str, object]]) -> str:
    """The side-by-side table per scene (success, median and p95 planning time, path length before and after
    shortening, checks per plan, colliding paths at the re-check), then the issue's targets on the Panda scenes
    (:data:`TARGET_SCENES`) as measured facts in robokit's RRT-Connect record (metrics
    ``target_success_met``, ``target_no_collision_met``, ``target_speed_met``, ``baseline_median_s``,
    ``vamp_ratio``; a ``targets`` entry ``{baseline, factor 1, ratio, met}`` against OMPL's RRTConnect), the
    ratios in one line, then what was skipped."""
    lines = []
    by_scene: dict[str, dict[str, dict[str, object]]] = {}
    for r in records:
        by_scene.setdefault(str(r["robot"]), {})[str(r["impl"])] = r
    if by_scene:
        lines.append(
            "planning: success = a path within the time limit; median / p95 over all plans; lengths on the "
            "manifold, raw → shortened; checks = the planner's own count, configs = configurations evaluated; "
            f"colliding = paths with a colliding sample at the {RECHECK_RESOLUTION:g} rad raw re-check "
            "(raw / shortened)"
        )
    for scene, by in by_scene.items():
        first = _m(next(iter(by.values())))
        label = f"{scene} ({first['problems']:.0f} problems, {first['plans']:.0f} plans)"
        lines.append(
            f"  {label:<44} {'success':>8} "
            f"{'median ms':>10} {'p95 ms':>10} {'length':>15} {'short ms':>9} {'checks':>8} {'configs':>8} {'colliding':>10}"
        )
        for impl, r in by.items():
            m = _m(r)
            length = f"{_num(m['length_median'], '6.2f')} → {_num(m['shortened_length_median'], '5.2f')}"
            lines.append(
                f"    {impl:<40} {_num(m['success_rate'], '7.1f', 100)}% {_num(m['median_s'], '10.2f', 1e3)} "
                f"{_num(m['p95_s'], '10.2f', 1e3)} {length:>15} {_num(m['shorten_median_s'], '9.2f', 1e3)} "
                f"{_num(m.get('checks_median'), '8.0f')} {_num(m.get('configurations_median'), '8.0f')} "
                f"{m['colliding_raw']:>4.0f} / {m['colliding_shortened']:<3.0f}"
            )
    ratios: list[str] = []
    for scene, by in by_scene.items():
        if scene in TARGET_SCENES:
            target_lines, scene_ratios = _targets(scene, by)
            lines.extend(target_lines)
            ratios.extend(scene_ratios)
    if ratios:
        lines.append(f"{TARGET_SOLVER}'s median over the baselines, this run: " + ", ".join(ratios))
    lines.extend(_skip_lines(list(by_scene)))
    return "\n".join(lines)
