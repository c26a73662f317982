"""Benchmark topic ``control`` (§8): robokit's optimal control solvers against Crocoddyl
[Mastalli et al. 2020] on the same problems, and the textbook iLQR against the fast one.

**Problems** (:data:`PROBLEMS`, built by :mod:`robokit.control.problems`): ``kinova_reach`` and
``double_pendulum_swing_up`` — Crocoddyl's bundled examples ``arm_manipulation_fwddyn.py`` and
``double_pendulum_fwddyn.py`` rebuilt with robokit's classes (FDDP, T = 100) — and ``panda_reach`` (the Panda
within its torque limits: box-constrained).

**Solvers.** robokit: :func:`robokit.control.solve` with ``solver="fddp"``, ``"box_ddp"`` when the problem has
control bounds [Tassa, Mansard, Todorov 2014]. Crocoddyl 3.2.1: ``SolverFDDP``, ``SolverBoxFDDP`` when
bounded, in its own environment (``make peers-control``: Crocoddyl's wheels need Pinocchio 4.0), run by
:mod:`robokit.bench.peers.crocoddyl_` on ``problem.describe()`` — the problem as data: URDF, frames, weights,
horizon, dt, x₀ — and the same initial guess, robokit's default (:func:`robokit.control.initial_guess`),
given to both. Both stop at the same threshold :data:`TOLERANCE` within :data:`MAX_ITERATIONS` iterations.
The textbook iLQR (:func:`robokit.textbook.control.solve`) is compared with the fast ``solver="ilqr"`` from
the same guess.

**Timing.** Every solve is timed alone with ``perf_counter`` (garbage collection off during it), robokit's
solvers :data:`REPEATS` times interleaved in an order shuffled per repeat (``--quick``:
:data:`QUICK_REPEATS`), Crocoddyl the same number of times in its process (one thread, a fresh solver per
solve); a record's ``median_s`` is the median over those solves, ``per_iteration_s`` = median_s / iterations.

**Records**, one per (problem, impl), impl ``robokit`` | ``crocoddyl`` | ``textbook``, with at their top level
``topic, name, impl, solver, final_cost, iterations, converged, median_s, per_iteration_s`` (and ``times``);
``metrics`` hold the comparisons:

- ``cost_agreement`` = |c_rk − c_cr| / |c_cr| (target ≤ :data:`COST_TARGET` on every problem, both solves
  converged: ``target_cost_met``);
- ``ratio_to_crocoddyl``, robokit's median over Crocoddyl's (target ≤ :data:`SPEED_TARGET` on
  :data:`SPEED_PROBLEM`, also the record's ``targets`` entry), and per iteration;
- the **cross-check** ``cross_check_error`` = |P.cost(xs_cr, us_cr) − c_cr| / |c_cr|: robokit's cost of the
  problem evaluated on the trajectory Crocoddyl returns, against the cost Crocoddyl reports — at most
  :data:`CROSS_CHECK`, both solved the same problem;
- the textbook's ``ratio_to_fast_ilqr``, ``cost_agreement`` and ``max_state_difference`` with the fast iLQR;
- in a full run, ``zero_guess_*``: each problem solved once more by both from Crocoddyl's own default guess
  (every x = state.zero(), u = 0), the guess of its examples, whose logs give 72 iterations on the arm (and 53
  on the double pendulum with that example's exact Hessian of the periodic cost; the problem here has the
  Gauss–Newton Hessian of robokit's cost, as Crocoddyl's runner is told).

Without Crocoddyl's environment the topic runs robokit and the textbook alone and says which peer is missing
and how to install it.
"""

from __future__ import annotations

import functools
import gc
import importlib
import math
import random
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from robokit.bench import Case, peers

__all__ = [
    "COST_TARGET",
    "CROSS_CHECK",
    "MAX_ITERATIONS",
    "PROBLEMS",
    "QUICK_PROBLEMS",
    "QUICK_REPEATS",
    "REPEATS",
    "SPEED_PROBLEM",
    "SPEED_TARGET",
    "TOLERANCE",
    "Solved",
    "cases",
    "crocoddyl_solver",
    "robokit_solver",
    "summary",
]

TOPIC = "control"
SECTION = "8"
#: The problems (builders of :mod:`robokit.control.problems`), full run and ``--quick``.
PROBLEMS = ("kinova_reach", "double_pendulum_swing_up", "panda_reach")
QUICK_PROBLEMS = PROBLEMS
#: Timed solves per solver, full run and ``--quick``.
REPEATS = 5
QUICK_REPEATS = 1
#: Iterations at most and the stopping threshold, the same for every solver (Crocoddyl's ``th_stop``).
MAX_ITERATIONS = 200
TOLERANCE = 1e-9
#: Threads of both solvers: Crocoddyl's ``nthreads`` and robokit's ``SolverOptions.threads`` (one: a shared
#: 2-core machine, and a like-for-like comparison)
THREADS = 1
#: Targets: the same final cost within 1 % on every problem; robokit's FDDP time per solve ≤ 2× Crocoddyl's
#: on the arm reach.
COST_TARGET = 0.01
SPEED_TARGET = 2.0
SPEED_PROBLEM = "kinova_reach"
#: robokit's cost on Crocoddyl's trajectory against Crocoddyl's cost: the problems are the same.
CROSS_CHECK = 1e-9
#: Seconds allowed to Crocoddyl's subprocess (every problem, every repeat).
RUNNER_TIMEOUT_S = 1800.0

#: What this run skipped: one line each (:func:`summary` prints them).
_skipped: list[str] = []


class Solved(NamedTuple):
    """One solver on one problem: its first solve's outcome and the times of all its solves [s]."""

    solver: str
    cost: float
    iterations: int
    converged: bool
    reason: str
    times: tuple[float, ...]
    xs: np.ndarray
    us: np.ndarray

    @property
    def median_s(self) -> float:
        return float(np.median(self.times)) if self.times else math.nan

    @property
    def per_iteration_s(self) -> float:
        return self.median_s / self.iterations if self.iterations > 0 else math.nan


def robokit_solver(problem: Any) -> str:
    """robokit's solver for ``problem``: ``"box_ddp"`` when it has control bounds, else ``"fddp"``."""
    return "box_ddp" if getattr(problem, "has_bounds", False) else "fddp"


def crocoddyl_solver(problem: Any) -> str:
    """Crocoddyl's: ``"box_fddp"`` (SolverBoxFDDP) when bounded, else ``"fddp"`` (SolverFDDP)."""
    return "box_fddp" if getattr(problem, "has_bounds", False) else "fddp"


def _skip(what: str, exc: BaseException | str) -> None:
    reason = exc if isinstance(exc, str) else peers.skip_reason(exc)
    line = f"{what} skipped ({reason})"
    if line not in _skipped:
        _skipped.append(line)


# -- the solvers ---------------------------------------------------------------------------------------------


def _solved(solver: str, result: Any, times: Sequence[float]) -> Solved:
    return Solved(
        solver,
        float(result.cost),
        int(result.iterations),
        bool(result.converged),
        str(getattr(result, "reason", "")),
        tuple(times),
        np.asarray(result.xs, dtype=float),
        np.asarray(result.us, dtype=float),
    )


def _time_interleaved(
    solvers: Mapping[str, tuple[str, Callable[[], Any]]], repeats: int, rng: np.random.Generator, label: str
) -> dict[str, Solved]:
    """name → Solved: every solver run ``repeats`` times, in an order shuffled per repeat, each solve timed
    alone with garbage collection off; a solver that raises is recorded as skipped (on problem ``label``).

    numpy's floating-point warnings are silenced inside the solves: a trial step that overflows is the
    solver's to reject (its line search refuses non-finite costs), not an error of the benchmark."""
    times: dict[str, list[float]] = {name: [] for name in solvers}
    first: dict[str, Any] = {}
    failed: set[str] = set()
    shuffle = random.Random(int(rng.integers(2**32)))
    perf = time.perf_counter
    was_enabled = gc.isenabled()
    try:
        for _ in range(repeats):
            for name in shuffle.sample(list(solvers), len(solvers)):
                if name in failed:
                    continue
                fn = solvers[name][1]
                gc.collect()
                gc.disable()
                try:
                    with np.errstate(all="ignore"):
                        t0 = perf()
                        result = fn()
                        dt = perf() - t0
                except Exception as exc:
                    failed.add(name)
                    _skip(f"{name} {solvers[name][0]} on {label}", exc)
                    continue
                finally:
                    if was_enabled:
                        gc.enable()
                times[name].append(dt)
                first.setdefault(name, result)
    finally:
        if was_enabled:
            gc.enable()
    return {name: _solved(solvers[name][0], first[name], times[name]) for name in solvers if name in first}


def _guess(problem: Any) -> tuple[np.ndarray, np.ndarray]:
    from robokit.control import initial_guess

    xs, us = initial_guess(problem)
    return np.asarray(xs, dtype=float), np.asarray(us, dtype=float)


def _zero_guess(problem: Any) -> tuple[np.ndarray, np.ndarray]:
    """Crocoddyl's default guess: every state ``state.zero()``, every control 0."""
    x = np.asarray(problem.state.zero(), dtype=float)
    return np.tile(x, (problem.horizon + 1, 1)), np.zeros((problem.horizon, problem.nu))


def _describe(problem: Any, name: str, init: tuple[np.ndarray, np.ndarray] | None) -> dict[str, Any]:
    desc = dict(problem.describe())
    desc["name"] = name
    desc["solver"] = crocoddyl_solver(problem)
    if init is None:
        desc.pop("init", None)
    else:
        desc["init"] = {"xs": init[0].tolist(), "us": init[1].tolist()}
    return desc


def _crocoddyl(
    built: Mapping[str, tuple[Any, tuple[np.ndarray, np.ndarray]]], repeats: int, *, zero_guess: bool
) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
    """(name → Crocoddyl's result from robokit's guess, name → from its own default guess) — one subprocess
    for every problem; ``({}, {})`` with a skip line when the peer is missing or fails."""
    from robokit.bench.peers import crocoddyl_

    reason = crocoddyl_.available()
    if reason is not None:
        _skip("peer crocoddyl", reason)
        return {}, {}
    descs, zero_descs = [], []
    for name, (problem, guess) in built.items():
        try:
            descs.append(_describe(problem, name, guess))
            if zero_guess:
                zero_descs.append(_describe(problem, f"{name}@zero_guess", None))
        except Exception as exc:  # a problem that has no description as data
            _skip(f"peer crocoddyl on {name}", exc)
    if not descs:
        return {}, {}
    try:
        main = crocoddyl_.solve(
            descs,
            max_iterations=MAX_ITERATIONS,
            repeats=repeats,
            threshold=TOLERANCE,
            nthreads=THREADS,
            timeout=RUNNER_TIMEOUT_S,
        )
        zero = (
            crocoddyl_.solve(
                zero_descs,
                max_iterations=MAX_ITERATIONS,
                repeats=1,
                threshold=TOLERANCE,
                nthreads=THREADS,
                timeout=RUNNER_TIMEOUT_S,
            )
            if zero_descs
            else []
        )
    except Exception as exc:
        _skip("peer crocoddyl", exc)
        return {}, {}
    out: dict[str, dict[str, Any]] = {}
    for r in main:
        if "error" in r:
            _skip(f"peer crocoddyl on {r.get('name')}", str(r["error"]))
        else:
            out[str(r["name"])] = r
    zeros = {str(r["name"]).removesuffix("@zero_guess"): r for r in zero if "error" not in r}
    return out, zeros


def _from_crocoddyl(r: Mapping[str, Any]) -> Solved:
    return Solved(
        str(r["solver"]),
        float(r["final_cost"]),
        int(r["iterations"]),
        bool(r["converged"]),
        "converged" if r["converged"] else f"stop {float(r.get('stop', math.nan)):.3g}",
        tuple(float(t) for t in r["times"]),
        np.asarray(r["xs"], dtype=float),
        np.asarray(r["us"], dtype=float),
    )


# -- figures -------------------------------------------------------------------------------------------------


def _rel(a: float, b: float) -> float:
    """|a − b| / |b| (inf when b = 0 ≠ a, nan when either is not finite)."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    if b == 0.0:
        return 0.0 if a == 0.0 else math.inf
    return abs(a - b) / abs(b)


def _fields(s: Solved, **extra: object) -> dict[str, object]:
    return {
        "solver": s.solver,
        "final_cost": s.cost,
        "iterations": s.iterations,
        "converged": s.converged,
        "reason": s.reason,
        "median_s": s.median_s,
        "per_iteration_s": s.per_iteration_s,
        "times": list(s.times),
        "rounds": len(s.times),
        "calls_per_round": 1,
        **extra,
    }


def _metrics(s: Solved) -> dict[str, float]:
    return {
        "final_cost": s.cost,
        "iterations": float(s.iterations),
        "converged": float(s.converged),
        "median_s": s.median_s,
        "per_iteration_s": s.per_iteration_s,
    }


def _ratio(a: Solved | None, b: Solved | None) -> float | None:
    if a is None or b is None or not b.median_s > 0:
        return None
    return a.median_s / b.median_s


def _case(
    name: str,
    problem: Any,
    rk: Solved | None,
    cr: Mapping[str, Any] | None,
    tb: Solved | None,
    ilqr: Solved | None,
    zero: tuple[Solved | None, Mapping[str, Any] | None],
    repeats: int,
) -> Case:
    fields: dict[str, dict[str, object]] = {}
    metrics: dict[str, dict[str, float]] = {}
    croco = _from_crocoddyl(cr) if cr is not None else None
    if rk is not None:
        m = _metrics(rk)
        f = _fields(rk, max_error=0.0, ratio_to_robokit=1.0, ratio_to_baseline=1.0)
        if croco is not None:
            agreement = _rel(rk.cost, croco.cost)
            ratio = _ratio(rk, croco)
            m.update(
                cost_agreement=agreement,
                # a target on converged solves only: two diverged solves agreeing prove nothing
                target_cost_met=float(agreement <= COST_TARGET and rk.converged and croco.converged),
                crocoddyl_final_cost=croco.cost,
                crocoddyl_iterations=float(croco.iterations),
                ratio_to_crocoddyl=math.nan if ratio is None else ratio,
                per_iteration_ratio_to_crocoddyl=rk.per_iteration_s / croco.per_iteration_s
                if croco.per_iteration_s > 0
                else math.nan,
            )
            f["ratio_to_crocoddyl"] = ratio
            if name == SPEED_PROBLEM and ratio is not None:
                m["target_speed_met"] = float(ratio <= SPEED_TARGET)
                f["targets"] = [
                    {
                        "baseline": "crocoddyl",
                        "factor": SPEED_TARGET,
                        "ratio": ratio,
                        "met": ratio <= SPEED_TARGET,
                    }
                ]
        zr, _ = zero
        if zr is not None:
            m.update(
                zero_guess_cost=zr.cost,
                zero_guess_iterations=float(zr.iterations),
                zero_guess_converged=float(zr.converged),
                zero_guess_s=zr.median_s,
            )
        fields["robokit"], metrics["robokit"] = f, m
    if croco is not None and cr is not None:
        m = _metrics(croco)
        try:
            with np.errstate(all="ignore"):
                cross = float(problem.cost(croco.xs, croco.us))
        except Exception as exc:
            _skip(f"cross-check on {name}", exc)
            cross = math.nan
        m.update(cross_check_cost=cross, cross_check_error=_rel(cross, croco.cost))
        extra: dict[str, object] = {
            "version": cr.get("crocoddyl"),
            "pinocchio": cr.get("pinocchio"),
            "nthreads": cr.get("nthreads"),
            "max_error": None if rk is None else _rel(croco.cost, rk.cost),
            "ratio_to_robokit": _ratio(croco, rk),
            "ratio_to_baseline": _ratio(croco, rk),
        }
        _, zc = zero
        if zc is not None:
            m.update(
                zero_guess_cost=float(zc["final_cost"]),
                zero_guess_iterations=float(zc["iterations"]),
                zero_guess_converged=float(bool(zc["converged"])),
                zero_guess_s=float(zc["median_s"]),
            )
        fields["crocoddyl"], metrics["crocoddyl"] = _fields(croco, **extra), m
    if tb is not None:
        m = _metrics(tb)
        extra = {"ratio_to_robokit": _ratio(tb, rk), "ratio_to_baseline": _ratio(tb, rk), "max_error": None}
        if ilqr is not None:
            agreement = _rel(tb.cost, ilqr.cost)
            ratio = _ratio(tb, ilqr)
            dx = float(np.max(np.abs(tb.xs - ilqr.xs))) if tb.xs.shape == ilqr.xs.shape else math.nan
            m.update(
                fast_ilqr_cost=ilqr.cost,
                fast_ilqr_iterations=float(ilqr.iterations),
                fast_ilqr_median_s=ilqr.median_s,
                ratio_to_fast_ilqr=math.nan if ratio is None else ratio,
                cost_agreement=agreement,
                max_state_difference=dx,
            )
            extra.update(max_error=agreement, ratio_to_fast_ilqr=ratio)
        fields["textbook"], metrics["textbook"] = _fields(tb, **extra), m
    robot = getattr(getattr(problem, "state", None), "robot", None)
    note = (
        f"{name}: T = {problem.horizon}, nx = {problem.nx}, nu = {problem.nu}; robokit control.solve(solver="
        f"{robokit_solver(problem)!r}) vs Crocoddyl {crocoddyl_solver(problem)} on problem.describe(), both from "
        f"robokit's default guess (control.initial_guess), threshold {TOLERANCE:g}, at most "
        f"{MAX_ITERATIONS} iterations; {repeats} solve(s) per solver, each timed alone (perf_counter, gc off), "
        "robokit's interleaved in a shuffled order, Crocoddyl's in its own process (one thread, a fresh solver "
        "each); textbook iLQR vs control.solve(solver='ilqr') from the same guess"
    )
    return Case(
        TOPIC,
        name,
        SECTION,
        str(getattr(robot, "name", "")) or name,
        {},
        baseline="robokit",
        metrics=metrics,
        note=note,
        fields=fields,
    )


def _robokit(problem: Any, solver: str, guess: tuple[np.ndarray, np.ndarray]) -> Callable[[], Any]:
    from robokit import control

    options = control.SolverOptions(max_iterations=MAX_ITERATIONS, tolerance=TOLERANCE, threads=THREADS)
    return functools.partial(control.solve, problem, solver=solver, init=guess, options=options)


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    from robokit import control

    _skipped.clear()
    repeats = QUICK_REPEATS if quick else REPEATS
    built: dict[str, tuple[Any, tuple[np.ndarray, np.ndarray]]] = {}
    for name in QUICK_PROBLEMS if quick else PROBLEMS:
        try:
            problem = getattr(control.problems, name)()
            with np.errstate(all="ignore"):  # a diverging rollout of the guess is the solver's to handle
                built[name] = (problem, _guess(problem))
        except Exception as exc:
            _skip(f"problem {name}", exc)
    crocoddyl, crocoddyl_zero = _crocoddyl(built, repeats, zero_guess=not quick)
    textbook = importlib.import_module("robokit.textbook.control")  # by name: a test stands a twin in for it
    for name, (problem, guess) in built.items():
        solver = robokit_solver(problem)
        solvers: dict[str, tuple[str, Callable[[], Any]]] = {
            "robokit": (solver, _robokit(problem, solver, guess)),
            "ilqr": ("ilqr", _robokit(problem, "ilqr", guess)),  # the textbook's reference
            "textbook": (
                "ilqr",
                functools.partial(
                    textbook.solve, problem, init=guess, max_iterations=MAX_ITERATIONS, tolerance=TOLERANCE
                ),
            ),
        }
        timed = _time_interleaved(solvers, repeats, rng, name)
        rk = timed.get("robokit")
        zero_rk = None
        if not quick and rk is not None:
            zero = {"robokit (zero guess)": (solver, _robokit(problem, solver, _zero_guess(problem)))}
            zero_rk = _time_interleaved(zero, 1, rng, name).get("robokit (zero guess)")
        yield _case(
            name,
            problem,
            rk,
            crocoddyl.get(name),
            timed.get("textbook"),
            timed.get("ilqr"),
            (zero_rk, crocoddyl_zero.get(name)),
            repeats,
        )


# -- summary -------------------------------------------------------------------------------------------------


def _num(x: object, spec: str, scale: float = 1.0) -> str:
    if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x)):
        return format(float(x) * scale, spec)
    return f"{'—':>{int(spec.split('.')[0])}}"


def _m(record: Mapping[str, object]) -> dict[str, float]:
    metrics = record.get("metrics")
    return metrics if isinstance(metrics, dict) else {}


def summary(records: list[dict[str, object]]) -> str:
    """The side-by-side table (final cost, iterations, converged, ms per solve and per iteration) per problem,
    then the issue's targets as measured facts (cost agreement ≤ 1 % on every problem; robokit's FDDP ≤ 2×
    Crocoddyl's time on the arm reach), the cross-check of the problem definitions, the textbook iLQR against
    the fast one, Crocoddyl's default-guess runs (full runs), and what was skipped."""
    by: dict[str, dict[str, dict[str, object]]] = {}
    for r in records:
        by.setdefault(str(r["name"]), {})[str(r["impl"])] = r
    lines: list[str] = []
    if by:
        lines.append(
            "control: each solve timed alone, median over the repeats; same problem as data, same guess "
            f"(robokit's default), threshold {TOLERANCE:g}, ≤ {MAX_ITERATIONS} iterations"
        )
        lines.append(
            f"  {'problem':<26} {'impl':<10} {'solver':<9} {'final cost':>15} {'iters':>6} {'conv':>5} "
            f"{'ms/solve':>10} {'ms/iter':>9}"
        )
    for name, impls in by.items():
        for impl, r in impls.items():
            lines.append(
                f"  {name:<26} {impl:<10} {r.get('solver', '')!s:<9} {_num(r.get('final_cost'), '15.9e')} "
                f"{_num(r.get('iterations'), '6.0f')} {'yes' if r.get('converged') else 'no':>5} "
                f"{_num(r.get('median_s'), '10.2f', 1e3)} {_num(r.get('per_iteration_s'), '9.3f', 1e3)}"
            )
    for name, impls in by.items():
        rk, cr = impls.get("robokit"), impls.get("crocoddyl")
        if rk is None or cr is None:
            continue
        m = _m(rk)
        agreement = m.get("cost_agreement", math.nan)
        unconverged = [str(x["impl"]) for x in (rk, cr) if not x.get("converged")]
        lines.append(
            f"target: the same final cost within {100 * COST_TARGET:g} % on {name} — |c_rk − c_cr| / c_cr = "
            f"{agreement:.2e}: "
            + ("met" if m.get("target_cost_met") else "MISSED")
            + (f" ({' and '.join(unconverged)} not converged)" if unconverged else "")
        )
        if name == SPEED_PROBLEM:
            ratio = m.get("ratio_to_crocoddyl", math.nan)
            lines.append(
                f"target: robokit {rk.get('solver')} time per solve ≤ {SPEED_TARGET:g}× Crocoddyl's on {name} — "
                f"{_num(rk.get('median_s'), '.1f', 1e3)} ms vs {_num(cr.get('median_s'), '.1f', 1e3)} ms = "
                f"{ratio:.2f}× (per iteration {m.get('per_iteration_ratio_to_crocoddyl', math.nan):.2f}×): "
                + ("met" if ratio <= SPEED_TARGET else "MISSED")
            )
    checks = [
        (name, _m(impls["crocoddyl"]).get("cross_check_error", math.nan))
        for name, impls in by.items()
        if "crocoddyl" in impls
    ]
    if checks:
        ok = all(e <= CROSS_CHECK for _, e in checks)
        lines.append(
            "cross-check: robokit's problem.cost on Crocoddyl's xs, us against Crocoddyl's final cost — "
            + ", ".join(f"{name} {e:.1e}" for name, e in checks)
            + (
                f": ≤ {CROSS_CHECK:g}, the problem definitions are the same"
                if ok
                else f": above {CROSS_CHECK:g} somewhere, the problem definitions DIFFER"
            )
        )
    for name, impls in by.items():
        tb = impls.get("textbook")
        if tb is None:
            continue
        m = _m(tb)
        lines.append(
            f"textbook iLQR vs control.solve(solver='ilqr') on {name}: {_num(m.get('ratio_to_fast_ilqr'), '.1f')}× "
            f"the time, cost agreement {m.get('cost_agreement', math.nan):.1e}, max |Δx| "
            f"{m.get('max_state_difference', math.nan):.1e} ({_num(m.get('iterations'), '.0f')} vs "
            f"{_num(m.get('fast_ilqr_iterations'), '.0f')} iterations)"
        )
    for name, impls in by.items():
        zr, zc = (_m(impls.get("robokit", {})), _m(impls.get("crocoddyl", {})))
        if "zero_guess_cost" in zr or "zero_guess_cost" in zc:
            parts = [
                f"{label} {_num(z.get('zero_guess_cost'), '.6e')} in {_num(z.get('zero_guess_iterations'), '.0f')} "
                f"iterations ({'converged' if z.get('zero_guess_converged') else 'not converged'})"
                for label, z in (("robokit", zr), ("crocoddyl", zc))
                if "zero_guess_cost" in z
            ]
            lines.append(
                f"from Crocoddyl's default guess (x = state.zero(), u = 0) on {name}: " + "; ".join(parts)
            )
    lines.extend(_skipped)
    return "\n".join(lines)
