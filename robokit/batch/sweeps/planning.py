"""The planning benchmark: problems × seeds × planners on a scene of :mod:`robokit.planning.scenes` (§6.4)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robokit import _validate, batch
from robokit.batch.sweeps._report import Run, markdown, median, num
from robokit.errors import InvalidArgument
from robokit.robot import Robot

#: The planners :func:`planning_benchmark` runs by default.
PLANNING_PLANNERS = ("rrt_connect", "rrt", "prm")


def plan_cell(
    robot: Robot,
    item: dict[str, Any],
    *,
    bounds: tuple[Any, Any] | None = None,
    weights: tuple[float, ...] | None = None,
    time_limit: float = 10.0,
    max_iterations: int | None = None,
    rng: np.random.Generator,
) -> dict[str, Any]:
    """One plan of :func:`planning_benchmark`: ``item`` = {``problem``, ``seed``, ``planner``, ``q_start``,
    ``q_goal``}; a fresh :class:`~robokit.planning.space.ConfigurationSpace` of ``robot`` with the scene's
    ``bounds`` and ``weights``; :func:`robokit.planning.planner.plan` with ``rng`` (the item's stream). The
    record: ``success``, ``length``, ``iterations``, ``nodes``, ``collision_checks``, ``time_s``, ``reason``."""
    from robokit.planning.planner import plan
    from robokit.planning.space import ConfigurationSpace

    space = ConfigurationSpace(robot, bounds=bounds, weights=weights)
    r = plan(
        space,
        item["q_start"],
        item["q_goal"],
        planner=item["planner"],
        rng=rng,
        time_limit=time_limit,
        max_iterations=max_iterations,
    )
    return {
        "success": bool(r.success),
        "length": float(r.length),
        "iterations": int(r.iterations),
        "nodes": int(r.nodes),
        "collision_checks": int(r.collision_checks),
        "time_s": float(r.time_s),
        "reason": str(r.reason),
    }


@dataclass(frozen=True, eq=False)
class PlanningBenchmark:
    """The result of :func:`planning_benchmark`.

    Attributes:
        scene: its name. planners: their names. problems, seeds: how many.
        records: one dict per plan (``problem``, ``seed``, ``planner`` and the fields of :func:`plan_cell`; a
            task that raised: ``success`` False and ``error``), in the order problem, seed, planner.
        per_planner: planner → {``plans``, ``success_rate``, ``length_median`` (over the successes),
            ``time_median_s``, ``checks_median``, ``failed`` (tasks that raised)}.
        time_s, engine, workers, table, files: as :class:`~robokit.batch.sweeps.ReachabilityMap`.
    """

    scene: str
    planners: tuple[str, ...]
    problems: int
    seeds: int
    records: tuple[dict[str, Any], ...]
    per_planner: dict[str, dict[str, float]]
    time_s: float
    engine: str
    workers: int | None
    table: str
    files: dict[str, Path] = field(default_factory=dict)


#: The columns of ``planning.npz`` taken from the records (a task that raised: False, or NaN).
_PLAN_COLUMNS = ("success", "length", "iterations", "nodes", "collision_checks", "time_s")


def planning_benchmark(
    scene: Any,
    *,
    planners: Sequence[str] = PLANNING_PLANNERS,
    problems: int = 5,
    seeds: int = 2,
    time_limit: float = 10.0,
    max_iterations: int | None = 5000,
    engine: str = "serial",
    workers: int | None = None,
    client: Any = None,
    rng: int = 0,
    out: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    resume: bool = True,
    chunk_size: int | None = None,
) -> PlanningBenchmark:
    """``problems`` × ``seeds`` × ``planners`` plans on a planning scene (§6.4).

    The problems are :func:`robokit.planning.scenes.problems` (seeded by ``rng``, drawn here); every plan is
    :func:`plan_cell` on the scene's robot (obstacles and collision pairs included: the workers rebuild it from
    :func:`robokit.batch.describe`) with the scene's bounds and weights, its planner seeded by its own stream.

    Args:
        scene: a :class:`~robokit.planning.scenes.Scene` or the name of one (:data:`~robokit.planning.scenes.SCENES`).
        planners: names of :data:`~robokit.planning.planner.PLANNERS` (the planner registry).
        problems, seeds: start/goal pairs, and plans of each pair by each planner (≥ 1).
        time_limit: wall-clock cap per plan [s]; ``max_iterations``: the budget that decides (None: the time
            limit decides, and the results depend on the machine's speed).
        engine, workers, client, chunk_size, progress, resume, rng, out: as
            :func:`~robokit.batch.sweeps.reachability` (files: ``plans/``, ``planning.npz``, ``summary.md`` /
            ``summary.json``).

    Raises:
        InvalidArgument: an unknown scene or planner, a bad count or budget.
    """
    from robokit.planning import scenes as planning_scenes
    from robokit.planning.planner import planner_class

    if isinstance(scene, str):
        scene = planning_scenes.scene(scene)
    elif not isinstance(scene, planning_scenes.Scene):
        raise InvalidArgument(
            f"scene: expected a planning Scene or a scene name, received {type(scene).__name__}"
        )
    if isinstance(planners, str) or not isinstance(planners, Sequence) or not planners:
        raise InvalidArgument(
            f"planners: expected a non-empty sequence of planner names, received {planners!r}"
        )
    names = tuple(planner_class(p).name for p in planners)
    n_problems = _validate.integer(problems, "problems", minimum=1)
    n_seeds = _validate.integer(seeds, "seeds", minimum=1)
    limit = _validate.scalar(time_limit, "time_limit [s]", positive=True)
    iterations = (
        None if max_iterations is None else _validate.integer(max_iterations, "max_iterations", minimum=1)
    )
    run = Run(
        engine=engine,
        workers=workers,
        client=client,
        rng=rng,
        out=out,
        progress=progress,
        resume=resume,
        chunk_size=chunk_size,
    )
    problem_seed, plans_seed = np.random.SeedSequence(run.seed).spawn(2)
    problem_set = planning_scenes.problems(scene, n_problems, np.random.default_rng(problem_seed))
    items = [
        {"problem": p, "seed": s, "planner": name, "q_start": qs, "q_goal": qg}
        for p, (qs, qg) in enumerate(problem_set)
        for s in range(n_seeds)
        for name in names
    ]
    bounds = None if scene.bounds is None else (np.array(scene.bounds[0]), np.array(scene.bounds[1]))
    raw = run.map(
        plan_cell,
        items,
        robot=scene.robot,
        rng=plans_seed,
        store="plans",
        bounds=bounds,
        weights=scene.weights,
        time_limit=limit,
        max_iterations=iterations,
    )
    records: list[dict[str, Any]] = []
    for item, r in zip(items, raw, strict=True):
        head = {"problem": item["problem"], "seed": item["seed"], "planner": item["planner"]}
        if isinstance(r, batch.Failed):
            records.append({**head, "success": False, "error": str(r)})
        else:
            records.append({**head, **r})
    per: dict[str, dict[str, float]] = {}
    rows = []
    for name in names:
        mine = [r for r in records if r["planner"] == name]
        ok = [r for r in mine if r["success"]]
        ran = [r for r in mine if "error" not in r]
        stats = {
            "plans": len(mine),
            "success_rate": len(ok) / len(mine),
            "length_median": median([r["length"] for r in ok]),
            "time_median_s": median([r["time_s"] for r in ran]),
            "checks_median": median([r["collision_checks"] for r in ran]),
            "failed": len(mine) - len(ran),
        }
        per[name] = stats
        rows.append(
            (
                name,
                str(len(mine)),
                f"{100 * stats['success_rate']:.0f} %",
                num(stats["length_median"]),
                num(1e3 * stats["time_median_s"], ".3g"),
                num(stats["checks_median"], ".0f"),
                str(stats["failed"]),
            )
        )
    table = markdown(
        ("planner", "plans", "success", "median length", "median time [ms]", "median checks", "failed tasks"),
        rows,
    )
    table += (
        f"\n\nscene {scene.name}: {n_problems} problems × {n_seeds} seeds × {len(names)} planners "
        f"= {len(items)} plans, max_iterations {iterations}, time limit {limit:g} s; {run.how}; "
        f"{run.elapsed:.2f} s"
    )
    result = PlanningBenchmark(
        scene=scene.name,
        planners=names,
        problems=n_problems,
        seeds=n_seeds,
        records=tuple(records),
        per_planner=per,
        time_s=run.elapsed,
        engine=engine,
        workers=workers,
        table=table,
    )
    run.write(
        result.files,
        npz="planning.npz",
        arrays={
            "problem": np.array([r["problem"] for r in records]),
            "seed": np.array([r["seed"] for r in records]),
            "planner": np.array([r["planner"] for r in records]),
            "starts": np.asarray(problem_set.starts),
            "goals": np.asarray(problem_set.goals),
            **{
                c: np.array([r.get(c, math.nan if c != "success" else False) for r in records])
                for c in _PLAN_COLUMNS
            },
        },
        title="Planning benchmark",
        table=table,
        payload={
            "sweep": "planning",
            "scene": scene.name,
            "planners": list(names),
            "problems": n_problems,
            "seeds": n_seeds,
            "max_iterations": iterations,
            "time_limit": limit,
            "per_planner": per,
            **run.record(),
        },
    )
    return result
