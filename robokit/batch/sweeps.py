"""Three sweeps on :func:`robokit.batch.map`: a reachability map (IK, §4.1), a planning benchmark (§6.4) and a
simulation grid (§7's simulator on the incline of §5.5), each a function returning a frozen result with a summary
table and the files it wrote. ``robokit sweep ik | plan | sim`` runs them.

Every sweep is a list of items mapped by a module-level task function (picklable: the workers of the
``"processes"`` and ``"dask"`` engines import it) over one robot rebuilt once per worker; item i draws its
random numbers from its own stream (``np.random.SeedSequence(rng).spawn``), so the three engines give the same
records for the same ``rng`` — only the wall-clock times (``time_s``) differ. A task that raises gives a
:class:`~robokit.batch.Failed` entry, counted in the summary, never a crashed sweep.

- :func:`reachability`  a workspace grid of ≈ ``targets`` cell centres around the frame's reachable set (its
  bounding box over seeded random configurations, padded); each centre a position-only target of
  :func:`robokit.ik.solve` (e = p − p*, §4.1); per cell: success, the q found, the position error, the
  iterations and the translational manipulability [Yoshikawa 1985] at q (NaN where IK failed). A picture of
  the horizontal slice with the most reachable cells.
- :func:`planning_benchmark`  problems × seeds × planners on a scene of :mod:`robokit.planning.scenes`; per plan:
  success, length, iterations, nodes, collision checks, time; per planner: success rate and medians.
- :func:`simulation_grid`  the box on an incline (:func:`robokit.simulation.scenes.box_on_incline`) over
  angle × μ × Δt, each simulated for ``duration`` and compared with Coulomb's law: it sticks while
  tan θ ≤ μ, else slides with a = g (sin θ − μ cos θ).

Identical across engines also needs each task to be a function of its item and stream only: no wall clock
(planners are budgeted by ``max_iterations``, with ``time_limit`` a safety net that a run should not reach; IK
runs without a time budget), no state carried from one item to the next on the worker (each plan gets its own
:class:`~robokit.planning.space.ConfigurationSpace`, each simulation its own scene).
"""

from __future__ import annotations

import functools
import io
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robokit import _validate
from robokit._io import write_bytes_atomic, write_text_atomic
from robokit.errors import InvalidArgument
from robokit.ik.solver import IKOptions, solve
from robokit.kinematics.manipulability import manipulability
from robokit.robot import Robot

__all__ = [
    "PLANNING_PLANNERS",
    "REACHABILITY_OPTIONS",
    "SIM_ANGLES",
    "SIM_DTS",
    "SIM_MUS",
    "PlanningBenchmark",
    "ReachabilityMap",
    "SimulationGrid",
    "coulomb_acceleration",
    "incline_cell",
    "incline_robot",
    "plan_cell",
    "planning_benchmark",
    "reach_cell",
    "reachability",
    "reachability_png",
    "simulation_grid",
    "workspace_bounds",
    "workspace_grid",
]

#: The IK options of :func:`reachability`: a 1 mm tolerance (a map's cells are centimetres wide) and a budget
#: that an unreachable target spends in ≈ 2 ms on the Panda (a reachable one converges in ≈ 0.05 ms): 2000
#: Panda cells take ≈ 2 s of IK in one process. Measured on the 2028-cell Panda map: the defaults of IKOptions
#: (1000 iterations, 100 restarts) and 5 × those budgets reach exactly the same cells, in 2 × and 5 × the time.
REACHABILITY_OPTIONS = IKOptions(position_tolerance=1e-3, max_iterations=600, max_restarts=40)
#: Configurations drawn to bound the frame's workspace, and the padding of that box (a fraction of its size).
WORKSPACE_SAMPLES = 2000
WORKSPACE_PADDING = 0.05
#: The planners :func:`planning_benchmark` runs by default.
PLANNING_PLANNERS = ("rrt_connect", "rrt", "prm")
#: The default grid of :func:`simulation_grid`: θ = 10°, 20°, 30°, 40° [rad], μ, Δt [s].
SIM_ANGLES = (math.radians(10.0), math.radians(20.0), math.radians(30.0), math.radians(40.0))
SIM_MUS = (0.3, 0.5)
SIM_DTS = (2e-3, 5e-3)
#: Gravity of the analytic incline [m/s²] (robokit's models: Pinocchio's default, 9.81 down z).
GRAVITY = 9.81


# -- shared ------------------------------------------------------------------------------------------------


def _map(
    task: Callable[..., Any],
    items: Sequence[Any],
    *,
    robot: Any,
    engine: str,
    workers: int | None,
    client: Any,
    rng: Any,
    chunk_size: int | None,
    store: Path | None,
    resume: bool,
    progress: bool | None,
    **kwargs: Any,
) -> list[Any]:
    from robokit import batch

    return list(
        batch.map(
            task,
            items,
            robot=robot,
            engine=engine,
            workers=workers,
            client=client,
            rng=rng,
            chunk_size=chunk_size,
            store=None if store is None else str(store),
            resume=resume,
            progress=progress,
            **kwargs,
        )
    )


def _failed(record: Any) -> bool:
    """An entry of batch.map that is a :class:`~robokit.batch.Failed` (a task that raised)."""
    from robokit import batch

    return isinstance(record, batch.Failed)


def _seed(rng: Any) -> int:
    return _validate.integer(rng, "rng", minimum=0)


def _out(out: Any) -> Path | None:
    if out is None:
        return None
    if not isinstance(out, (str, os.PathLike)):
        raise InvalidArgument(f"out: expected a folder path or None, received {type(out).__name__}")
    return Path(out)


def _median(x: Any) -> float:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.median(a)) if a.size else math.nan


def _num(x: float, spec: str = ".3g") -> str:
    return "–" if not math.isfinite(x) else format(x, spec)


def _markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    line = lambda cells: "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"  # noqa: E731
    return "\n".join(
        [line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *(line(r) for r in rows)]
    )


def _json_value(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return _json_value(x.item())
    if isinstance(x, dict):
        return {k: _json_value(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_value(v) for v in x]
    return x


def _write_summary(out: Path, title: str, table: str, payload: dict[str, Any]) -> dict[str, Path]:
    md = write_text_atomic(out / "summary.md", f"# {title}\n\n{table}\n")
    js = write_text_atomic(
        out / "summary.json", json.dumps(_json_value(payload), indent=1, ensure_ascii=False) + "\n"
    )
    return {"summary.md": md, "summary.json": js}


def _write_npz(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]  # numpy's stub types **kwds as bool
    return write_bytes_atomic(path, buffer.getvalue())


# -- reachability ------------------------------------------------------------------------------------------


def reach_cell(
    robot: Robot,
    target: Any,
    *,
    frame: str,
    options: IKOptions = REACHABILITY_OPTIONS,
    rng: np.random.Generator,
) -> dict[str, Any]:
    """One cell of :func:`reachability`: :func:`robokit.ik.solve` of ``frame`` on the point ``target`` (3,) [m],
    from ``robot.q0`` then restarts drawn from ``rng``; the record ``success``, ``q`` (nq,), ``position_error``
    [m], ``iterations``, ``restarts`` and ``manipulability`` (translation, at q; NaN when IK failed)."""
    result = solve(robot, np.asarray(target, dtype=float), frame, rng=rng, options=options)
    w = manipulability(robot, result.q, frame) if result.success else math.nan
    return {
        "success": bool(result.success),
        "q": np.asarray(result.q, dtype=float),
        "position_error": float(result.position_error),
        "iterations": int(result.iterations),
        "restarts": int(result.restarts),
        "manipulability": float(w),
    }


def workspace_bounds(
    robot: Robot, frame: str | int, *, rng: Any = 0, samples: int = WORKSPACE_SAMPLES
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) (3,) [m] of the box around the positions of ``frame`` at ``samples`` random
    configurations (uniform within the limits, from ``rng``), padded by :data:`WORKSPACE_PADDING` of its size
    on each side (at least 1 cm)."""
    import pinocchio as pin

    gen = _validate.generator(rng)
    fid = robot.frame_id(frame)
    lo, hi = robot.lower_limits, robot.upper_limits
    if not robot.has_normalized_joints and np.all(np.abs(lo) < 1e10) and np.all(np.abs(hi) < 1e10):
        qs = gen.uniform(lo, hi, size=(samples, robot.nq))  # what random_configuration draws, at once
    else:
        qs = np.array([robot.random_configuration(gen) for _ in range(samples)])
    model, data = robot.model, robot.model.createData()
    points = np.empty((samples, 3))
    for k, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        points[k] = pin.updateFramePlacement(model, data, fid).translation
    low, high = points.min(axis=0), points.max(axis=0)
    pad = np.maximum(WORKSPACE_PADDING * (high - low), 0.01)
    return low - pad, high + pad


def workspace_grid(lower: np.ndarray, upper: np.ndarray, targets: int) -> tuple[np.ndarray, ...]:
    """The centres (x, y, z axes) of a grid of cubic cells of side h = (volume / targets)^(1/3) filling the box
    [lower, upper]: nᵢ = max(1, round(Lᵢ / h)) cells along axis i (then stretched to fit: ≈ ``targets`` cells)."""
    size = np.asarray(upper, dtype=float) - np.asarray(lower, dtype=float)
    h = float(np.prod(size) / targets) ** (1.0 / 3.0)
    counts = [max(1, round(float(s) / h)) for s in size]
    return tuple(lo + (np.arange(n) + 0.5) * (s / n) for lo, s, n in zip(lower, size, counts, strict=True))


@dataclass(frozen=True, eq=False)
class ReachabilityMap:
    """The result of :func:`reachability`.

    Attributes:
        robot, frame: what was mapped. axes: (x, y, z) the cell centres along each axis [m].
        success: (nx, ny, nz) IK reached the cell's centre within the tolerance.
        manipulability: (nx, ny, nz) w at the solution (translation, [Yoshikawa 1985]); NaN where unreachable.
            It is w at the configuration IK found: a redundant arm reaches a point in many ways, each with its
            own w (the map measures the solver's answers, not the best posture of each cell).
        position_error: (nx, ny, nz) [m]; iterations: (nx, ny, nz); q: (nx, ny, nz, nq) the configurations found
            (NaN for a failed task).
        failed: tasks that raised (their cells count as unreachable); errors: their messages (at most 5).
        fraction: reachable cells / cells. time_s: wall clock of the sweep. engine, workers: how it ran.
        slice_z: index along z of the pictured slice (the one with the most reachable cells).
        table: the summary (markdown). files: name → path of what was written.
    """

    robot: str
    frame: str
    axes: tuple[np.ndarray, np.ndarray, np.ndarray]
    success: np.ndarray
    manipulability: np.ndarray
    position_error: np.ndarray
    iterations: np.ndarray
    q: np.ndarray
    failed: int
    errors: tuple[str, ...]
    fraction: float
    time_s: float
    engine: str
    workers: int | None
    slice_z: int
    table: str
    files: dict[str, Path] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.success.shape


def reachability(
    robot: Robot,
    frame: str,
    *,
    targets: int = 2000,
    engine: str = "serial",
    workers: int | None = None,
    client: Any = None,
    rng: int = 0,
    out: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    resume: bool = True,
    options: IKOptions | None = None,
    chunk_size: int | None = None,
) -> ReachabilityMap:
    """A reachability map of ``frame``: position-only IK (§4.1) at the centres of a workspace grid.

    The grid (:func:`workspace_grid`) fills the box of :func:`workspace_bounds` (seeded by ``rng``) with
    ≈ ``targets`` cubic cells; cell i is solved by :func:`reach_cell` with the i-th stream of ``rng`` on
    ``engine`` (:func:`robokit.batch.map`).

    Args:
        robot: the robot (a :class:`~robokit.Robot`; the workers rebuild it from :func:`robokit.batch.describe`).
        frame: the frame whose origin is placed.
        targets: about how many cells (≥ 1).
        engine, workers, client, chunk_size, progress, resume: as :func:`robokit.batch.map`.
        rng: seed (int ≥ 0) of the bounds and of every cell's restarts.
        out: a folder for ``cells/`` (the batch store: a rerun resumes; ``resume=False`` starts again), ``reachability.npz``,
            ``reachability.png`` and ``summary.md`` / ``summary.json``; None writes nothing.
        options: :class:`~robokit.ik.IKOptions` (default :data:`REACHABILITY_OPTIONS`; no time budget, or the
            map depends on the machine's speed).

    Raises:
        InvalidArgument: a bad argument (before anything runs). FrameNotFound: an unknown frame.
    """
    robot = _validate.robot(robot)
    fid = robot.frame_id(frame)
    frame_name = robot.model.frames[fid].name
    n = _validate.integer(targets, "targets", minimum=1)
    seed = _seed(rng)
    folder = _out(out)
    if options is None:
        options = REACHABILITY_OPTIONS
    elif not isinstance(options, IKOptions):
        raise InvalidArgument(f"options: expected an IKOptions, received {type(options).__name__}")
    t0 = time.perf_counter()
    bounds_seed, cells_seed = np.random.SeedSequence(seed).spawn(2)
    lower, upper = workspace_bounds(robot, fid, rng=np.random.default_rng(bounds_seed))
    axes = workspace_grid(lower, upper, n)
    shape = tuple(len(a) for a in axes)
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    items = [tuple(float(c) for c in p) for p in centres]
    records = _map(
        reach_cell,
        items,
        robot=robot,
        engine=engine,
        workers=workers,
        client=client,
        rng=cells_seed,
        chunk_size=chunk_size,
        store=None if folder is None else folder / "cells",
        progress=progress,
        resume=resume,
        frame=frame_name,
        options=options,
    )
    elapsed = time.perf_counter() - t0
    count = len(items)
    success = np.zeros(count, dtype=bool)
    w = np.full(count, math.nan)
    err = np.full(count, math.nan)
    its = np.zeros(count, dtype=np.int64)
    qs = np.full((count, robot.nq), math.nan)
    errors: list[str] = []
    for i, r in enumerate(records):
        if _failed(r):
            errors.append(str(r))
            continue
        success[i], w[i], err[i], its[i], qs[i] = (
            r["success"],
            r["manipulability"],
            r["position_error"],
            r["iterations"],
            r["q"],
        )
    grid = lambda a: a.reshape(*shape, *a.shape[1:])  # noqa: E731
    success_g = grid(success)
    slice_z = int(np.argmax(success_g.sum(axis=(0, 1))))
    fraction = float(success.mean())
    reached = w[success]
    rows = [
        ("robot / frame", f"{robot.name} / {frame_name}"),
        ("grid", f"{shape[0]} × {shape[1]} × {shape[2]} = {count} cells of {_cell(axes)} m"),
        ("box [m]", f"x {_span(axes[0])}, y {_span(axes[1])}, z {_span(axes[2])}"),
        ("reachable", f"{int(success.sum())} cells ({100 * fraction:.1f} %)"),
        (
            "manipulability (reached)",
            f"median {_num(_median(reached))}, max {_num(float(reached.max()) if reached.size else math.nan)}",
        ),
        (
            "IK iterations",
            f"median {_num(_median(its[success]))} reached, {_num(_median(its[~success]))} unreachable",
        ),
        ("failed tasks", str(len(errors))),
        ("engine", f"{engine}" + ("" if workers is None else f", {workers} workers")),
        ("time", f"{elapsed:.2f} s ({1e3 * elapsed / count:.2f} ms per cell)"),
        ("pictured slice", f"z = {axes[2][slice_z]:.3f} m (index {slice_z}, the most reachable cells)"),
    ]
    table = _markdown(("reachability map", ""), rows)
    result = ReachabilityMap(
        robot=robot.name,
        frame=frame_name,
        axes=axes,  # type: ignore[arg-type]
        success=success_g,
        manipulability=grid(w),
        position_error=grid(err),
        iterations=grid(its),
        q=grid(qs),
        failed=len(errors),
        errors=tuple(errors[:5]),
        fraction=fraction,
        time_s=elapsed,
        engine=engine,
        workers=workers,
        slice_z=slice_z,
        table=table,
    )
    if folder is not None:
        files = result.files
        if (folder / "cells").exists():
            files["cells"] = folder / "cells"
        files["reachability.npz"] = _write_npz(
            folder / "reachability.npz",
            {
                "x": axes[0],
                "y": axes[1],
                "z": axes[2],
                "success": result.success,
                "manipulability": result.manipulability,
                "position_error": result.position_error,
                "iterations": result.iterations,
                "q": result.q,
            },
        )
        files["reachability.png"] = write_bytes_atomic(folder / "reachability.png", reachability_png(result))
        payload = {
            "sweep": "reachability",
            "robot": robot.name,
            "frame": frame_name,
            "targets": n,
            "cells": count,
            "shape": list(shape),
            "lower": lower.tolist(),
            "upper": upper.tolist(),
            "reachable": int(success.sum()),
            "fraction": fraction,
            "manipulability_median": _median(reached),
            "failed": len(errors),
            "errors": errors[:5],
            "engine": engine,
            "workers": workers,
            "seed": seed,
            "time_s": elapsed,
            "slice_z": float(axes[2][slice_z]),
            "options": {k: getattr(options, k) for k in options.__dataclass_fields__},
        }
        files.update(_write_summary(folder, "Reachability map", table, payload))
    return result


def _cell(axes: Sequence[np.ndarray]) -> str:
    sides = [float(a[1] - a[0]) if len(a) > 1 else math.nan for a in axes]
    return "×".join(_num(s, ".3f") for s in sides)


def _span(a: np.ndarray) -> str:
    return f"[{a[0]:.2f}, {a[-1]:.2f}]"


def reachability_png(result: ReachabilityMap, *, z: int | None = None, dpi: int = 120) -> bytes:
    """The horizontal slice ``z`` (index; default ``result.slice_z``) of the map as a PNG: each cell coloured by
    its manipulability (viridis), unreachable cells grey (Agg, no window)."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    k = result.slice_z if z is None else _validate.integer(z, "z", minimum=0, maximum=result.shape[2] - 1)
    x, y, zs = result.axes
    w = np.ma.masked_invalid(np.where(result.success[:, :, k], result.manipulability[:, :, k], np.nan))
    fig = Figure(figsize=(6.4, 5.2), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    cmap = colormaps["viridis"].with_extremes(bad=(0.78, 0.78, 0.78, 1.0))
    dx = x[1] - x[0] if len(x) > 1 else 0.1
    dy = y[1] - y[0] if len(y) > 1 else 0.1
    extent = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)
    im = ax.imshow(w.T, origin="lower", extent=extent, cmap=cmap, interpolation="nearest", aspect="equal")
    fig.colorbar(im, ax=ax, label="manipulability √det(J Jᵀ) (translation) [m³]")
    reached = int(result.success[:, :, k].sum())
    ax.set_title(
        f"{result.robot} {result.frame}: slice z = {zs[k]:.3f} m, {reached}/{w.size} reachable (grey: not)",
        fontsize=9,
    )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


# -- planning benchmark ------------------------------------------------------------------------------------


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
        time_s, engine, workers, table, files: as :class:`ReachabilityMap`.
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
        engine, workers, client, chunk_size, progress, resume, rng, out: as :func:`reachability` (files: ``plans/``,
            ``planning.npz``, ``summary.md`` / ``summary.json``).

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
    seed = _seed(rng)
    folder = _out(out)
    t0 = time.perf_counter()
    problem_seed, plans_seed = np.random.SeedSequence(seed).spawn(2)
    problem_set = planning_scenes.problems(scene, n_problems, np.random.default_rng(problem_seed))
    items = [
        {"problem": p, "seed": s, "planner": name, "q_start": qs, "q_goal": qg}
        for p, (qs, qg) in enumerate(problem_set)
        for s in range(n_seeds)
        for name in names
    ]
    bounds = None if scene.bounds is None else (np.array(scene.bounds[0]), np.array(scene.bounds[1]))
    raw = _map(
        plan_cell,
        items,
        robot=scene.robot,
        engine=engine,
        workers=workers,
        client=client,
        rng=plans_seed,
        chunk_size=chunk_size,
        store=None if folder is None else folder / "plans",
        progress=progress,
        resume=resume,
        bounds=bounds,
        weights=scene.weights,
        time_limit=limit,
        max_iterations=iterations,
    )
    elapsed = time.perf_counter() - t0
    records: list[dict[str, Any]] = []
    for item, r in zip(items, raw, strict=True):
        head = {"problem": item["problem"], "seed": item["seed"], "planner": item["planner"]}
        if _failed(r):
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
            "length_median": _median([r["length"] for r in ok]),
            "time_median_s": _median([r["time_s"] for r in ran]),
            "checks_median": _median([r["collision_checks"] for r in ran]),
            "failed": len(mine) - len(ran),
        }
        per[name] = stats
        rows.append(
            (
                name,
                str(len(mine)),
                f"{100 * stats['success_rate']:.0f} %",
                _num(stats["length_median"]),
                _num(1e3 * stats["time_median_s"], ".3g"),
                _num(stats["checks_median"], ".0f"),
                str(stats["failed"]),
            )
        )
    table = _markdown(
        ("planner", "plans", "success", "median length", "median time [ms]", "median checks", "failed tasks"),
        rows,
    )
    how = f"{engine}" + ("" if workers is None else f", {workers} workers")
    table += (
        f"\n\nscene {scene.name}: {n_problems} problems × {n_seeds} seeds × {len(names)} planners "
        f"= {len(items)} plans, max_iterations {iterations}, time limit {limit:g} s; {how}; {elapsed:.2f} s"
    )
    result = PlanningBenchmark(
        scene=scene.name,
        planners=names,
        problems=n_problems,
        seeds=n_seeds,
        records=tuple(records),
        per_planner=per,
        time_s=elapsed,
        engine=engine,
        workers=workers,
        table=table,
    )
    if folder is not None:
        files = result.files
        if (folder / "plans").exists():
            files["plans"] = folder / "plans"
        columns = ("success", "length", "iterations", "nodes", "collision_checks", "time_s")
        arrays: dict[str, np.ndarray] = {
            "problem": np.array([r["problem"] for r in records]),
            "seed": np.array([r["seed"] for r in records]),
            "planner": np.array([r["planner"] for r in records]),
            "starts": np.asarray(problem_set.starts),
            "goals": np.asarray(problem_set.goals),
        }
        for c in columns:
            arrays[c] = np.array([r.get(c, math.nan if c != "success" else False) for r in records])
        files["planning.npz"] = _write_npz(folder / "planning.npz", arrays)
        payload = {
            "sweep": "planning",
            "scene": scene.name,
            "planners": list(names),
            "problems": n_problems,
            "seeds": n_seeds,
            "max_iterations": iterations,
            "time_limit": limit,
            "per_planner": per,
            "engine": engine,
            "workers": workers,
            "seed": seed,
            "time_s": elapsed,
        }
        files.update(_write_summary(folder, "Planning benchmark", table, payload))
    return result


# -- simulation grid ---------------------------------------------------------------------------------------


def incline_robot(angle: float = 0.0, mu: float = 0.5, size: float = 0.1, mass: float = 1.0) -> Robot:
    """The robot of :func:`robokit.simulation.scenes.box_on_incline` (a module-level builder: a
    ``functools.partial`` of it is a picklable robot factory for :func:`robokit.batch.map`)."""
    from robokit.simulation import scenes

    return scenes.box_on_incline(angle, mu=mu, size=size, mass=mass)[0]


def coulomb_acceleration(angle: float, mu: float, g: float = GRAVITY) -> float:
    """Coulomb's acceleration of a box down a slope of ``angle`` θ [rad] with friction μ [m/s²]: 0 while
    tan θ ≤ μ (it sticks), else g (sin θ − μ cos θ)."""
    return max(g * (math.sin(angle) - mu * math.cos(angle)), 0.0)


def incline_cell(
    robot: Robot, item: dict[str, float], *, duration: float, size: float = 0.1, mass: float = 1.0
) -> dict[str, Any]:
    """One cell of :func:`simulation_grid`: ``item`` = {``angle`` [rad], ``mu``, ``dt`` [s]}.

    The scene is built here, for the cell (:func:`robokit.simulation.scenes.box_on_incline` with the item's θ
    and μ: both are part of the robot — the incline is its obstacle, μ its friction —, so each cell has its
    own; building it takes ≈ 1 ms against the simulation's milliseconds, and nothing of one cell reaches the
    next). ``robot``, the worker's robot of the batch, is not used. The box, released 0.1 mm above the plane, is
    simulated for ``duration`` [s] (the NCP at the velocity level, §5.5.1); from the step it touched, its
    displacement d and the least-squares slope a of its speed down the slope are measured and compared with
    Coulomb's a* (:func:`coulomb_acceleration`) and d* = v₀ t + ½ a* t² over the same time t, v₀ being its speed
    down the slope when it touched (gained in the 0.1 mm fall). Semi-implicit Euler moves the box by
    v₀ t + ½ a (t² + t Δt): |d − d*| ≈ ½ a* t Δt, first order in Δt.

    Record: ``a``, ``a_coulomb`` [m/s²], ``d``, ``d_coulomb`` [m], ``a_error`` = |a − a*|, ``d_error`` = |d − d*|,
    ``sticks`` (Coulomb: tan θ ≤ μ), ``slid`` (simulated: d > 1 mm), ``success`` (the run finished), ``steps``.
    """
    import pinocchio as pin

    from robokit.simulation import Simulator, scenes

    del robot
    theta, mu, dt = float(item["angle"]), float(item["mu"]), float(item["dt"])
    box, q0, v0 = scenes.box_on_incline(theta, mu=mu, size=size, mass=mass)
    result = Simulator(box, dt=dt).run(q0, v0, duration)
    down = scenes.incline_direction(theta)
    touched = next(
        (k + 1 for k, c in enumerate(result.contacts) if c.names and float(c.penetration.max()) >= -1e-9),
        None,
    )
    a_star = coulomb_acceleration(theta, mu)
    if touched is None or len(result.q) - touched < 3:
        a = d = t = v_touch = math.nan
    else:
        speeds = []
        for q, v in zip(result.q[touched:], result.v[touched:], strict=True):
            R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
            speeds.append(float(down @ (R @ v[:3])))  # a free-flyer's linear velocity is in the body's axes
        d = float(down @ (result.q[-1, :3] - result.q[touched, :3]))
        a = float(np.polyfit(result.t[touched:], speeds, 1)[0])
        t = float(result.t[-1] - result.t[touched])
        v_touch = speeds[0]
    d_star = v_touch * t + 0.5 * a_star * t * t
    return {
        "a": a,
        "a_coulomb": a_star,
        "d": d,
        "d_coulomb": d_star,
        "a_error": abs(a - a_star),
        "d_error": abs(d - d_star),
        "sticks": bool(math.tan(theta) <= mu),
        "slid": bool(d > 1e-3),
        "success": bool(result.success),
        "steps": len(result.q) - 1,
    }


@dataclass(frozen=True, eq=False)
class SimulationGrid:
    """The result of :func:`simulation_grid`.

    Attributes:
        angles [rad], mus, dts [s]: the grid's axes. duration [s].
        a, a_coulomb, d, d_coulomb, a_error, d_error: (n_angle, n_mu, n_dt) the fields of :func:`incline_cell`;
        sticks, slid, success: (n_angle, n_mu, n_dt) booleans. agree: the fraction of cells where the box slid
        exactly when Coulomb says it slides. failed: tasks that raised.
        time_s, engine, workers, table, files: as :class:`ReachabilityMap`.
    """

    angles: np.ndarray
    mus: np.ndarray
    dts: np.ndarray
    duration: float
    a: np.ndarray
    a_coulomb: np.ndarray
    d: np.ndarray
    d_coulomb: np.ndarray
    a_error: np.ndarray
    d_error: np.ndarray
    sticks: np.ndarray
    slid: np.ndarray
    success: np.ndarray
    agree: float
    failed: int
    time_s: float
    engine: str
    workers: int | None
    table: str
    files: dict[str, Path] = field(default_factory=dict)


_SIM_FLOATS = ("a", "a_coulomb", "d", "d_coulomb", "a_error", "d_error")
_SIM_FLAGS = ("sticks", "slid", "success")


def _axis(values: Any, name: str, *, positive: bool = False, nonnegative: bool = False) -> np.ndarray:
    if isinstance(values, (str, bytes)) or np.ndim(values) != 1 or len(values) == 0:
        raise InvalidArgument(f"{name}: expected a non-empty sequence of numbers, received {values!r}")
    return np.array(
        [_validate.scalar(v, name, positive=positive, nonnegative=nonnegative) for v in values], dtype=float
    )


def simulation_grid(
    *,
    angles: Sequence[float] = SIM_ANGLES,
    mus: Sequence[float] = SIM_MUS,
    dts: Sequence[float] = SIM_DTS,
    duration: float = 0.4,
    size: float = 0.1,
    mass: float = 1.0,
    engine: str = "serial",
    workers: int | None = None,
    client: Any = None,
    rng: int = 0,
    out: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    resume: bool = True,
    chunk_size: int | None = None,
) -> SimulationGrid:
    """The box on an incline over ``angles`` × ``mus`` × ``dts``, each cell simulated for ``duration`` and
    compared with Coulomb's law (:func:`incline_cell`).

    The workers' robot is a factory (``functools.partial(incline_robot, size=…, mass=…)``), not the cells'
    robots: each cell builds its own scene, θ and μ being part of it. The simulator draws no random numbers;
    ``rng`` only seeds the batch (and its store's key).

    Args:
        angles: θ [rad], each in [0, π/2). mus: μ ≥ 0. dts: time steps Δt > 0 [s]. duration: [s] (> 0).
        size [m], mass [kg]: the box's.
        engine, workers, client, chunk_size, progress, resume, rng, out: as :func:`reachability` (files: ``cells/``,
            ``simulation.npz``, ``summary.md`` / ``summary.json``).

    Raises:
        InvalidArgument: a bad axis (θ outside [0, π/2), μ < 0, Δt ≤ 0), duration, size or mass.
    """
    th = _axis(angles, "angles [rad]", nonnegative=True)
    if np.any(th >= 0.5 * math.pi):
        raise InvalidArgument(f"angles: expected θ in [0, π/2) rad, received {th.tolist()}")
    mu = _axis(mus, "mus", nonnegative=True)
    dt = _axis(dts, "dts [s]", positive=True)
    span = _validate.scalar(duration, "duration [s]", positive=True)
    a_size = _validate.scalar(size, "size [m]", positive=True)
    a_mass = _validate.scalar(mass, "mass [kg]", positive=True)
    seed = _seed(rng)
    folder = _out(out)
    t0 = time.perf_counter()
    items = [{"angle": float(a), "mu": float(m), "dt": float(h)} for a in th for m in mu for h in dt]
    raw = _map(
        incline_cell,
        items,
        robot=functools.partial(incline_robot, size=a_size, mass=a_mass),
        engine=engine,
        workers=workers,
        client=client,
        rng=seed,
        chunk_size=chunk_size,
        store=None if folder is None else folder / "cells",
        progress=progress,
        resume=resume,
        duration=span,
        size=a_size,
        mass=a_mass,
    )
    elapsed = time.perf_counter() - t0
    shape = (len(th), len(mu), len(dt))
    floats = {k: np.full(len(items), math.nan) for k in _SIM_FLOATS}
    flags = {k: np.zeros(len(items), dtype=bool) for k in _SIM_FLAGS}
    failed = 0
    for i, r in enumerate(raw):
        if _failed(r):
            failed += 1
            continue
        for name in _SIM_FLOATS:
            floats[name][i] = r[name]
        for name in _SIM_FLAGS:
            flags[name][i] = r[name]
    ran = np.array([not _failed(r) for r in raw])
    agree = float(np.mean((flags["slid"] != flags["sticks"])[ran])) if ran.any() else math.nan
    g = {k: v.reshape(shape) for k, v in (floats | flags).items()}
    rows = []
    for i, a in enumerate(th):
        for j, m in enumerate(mu):
            for k, h in enumerate(dt):
                rows.append(
                    (
                        f"{math.degrees(a):.1f}",
                        f"{m:g}",
                        f"{1e3 * h:g}",
                        "sticks" if g["sticks"][i, j, k] else "slides",
                        _num(g["a_coulomb"][i, j, k], ".4f"),
                        _num(g["a"][i, j, k], ".4f"),
                        _num(g["a_error"][i, j, k], ".1e"),
                        _num(1e3 * g["d"][i, j, k], ".3f"),
                        _num(1e3 * g["d_error"][i, j, k], ".2e"),
                    )
                )
    table = _markdown(
        ("θ [°]", "μ", "Δt [ms]", "Coulomb", "a* [m/s²]", "a [m/s²]", "|a − a*|", "d [mm]", "|d − d*| [mm]"),
        rows,
    )
    how = f"{engine}" + ("" if workers is None else f", {workers} workers")
    table += (
        f"\n\nbox on an incline ({a_size:g} m, {a_mass:g} kg), {span:g} s per cell: slid exactly where Coulomb "
        f"slides in {100 * agree:.0f} % of {int(ran.sum())} cells; failed tasks {failed}; {how}; {elapsed:.2f} s"
    )
    result = SimulationGrid(
        angles=th,
        mus=mu,
        dts=dt,
        duration=span,
        a=g["a"],
        a_coulomb=g["a_coulomb"],
        d=g["d"],
        d_coulomb=g["d_coulomb"],
        a_error=g["a_error"],
        d_error=g["d_error"],
        sticks=g["sticks"],
        slid=g["slid"],
        success=g["success"],
        agree=agree,
        failed=failed,
        time_s=elapsed,
        engine=engine,
        workers=workers,
        table=table,
    )
    if folder is not None:
        files = result.files
        if (folder / "cells").exists():
            files["cells"] = folder / "cells"
        files["simulation.npz"] = _write_npz(
            folder / "simulation.npz", {"angles": th, "mus": mu, "dts": dt, **g}
        )
        payload = {
            "sweep": "simulation",
            "scene": "box_on_incline",
            "angles_deg": [math.degrees(a) for a in th],
            "mus": mu.tolist(),
            "dts": dt.tolist(),
            "duration": span,
            "agree": agree,
            "a_error_max": float(np.nanmax(floats["a_error"])) if ran.any() else math.nan,
            "failed": failed,
            "engine": engine,
            "workers": workers,
            "seed": seed,
            "time_s": elapsed,
        }
        files.update(_write_summary(folder, "Simulation grid", table, payload))
    return result
