"""The reachability map: position-only IK (§4.1) at the centres of a workspace grid, and its picture."""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robokit import _validate
from robokit.batch.sweeps._report import Run, columns, markdown, median, num
from robokit.errors import InvalidArgument
from robokit.ik.solver import IKOptions, solve
from robokit.kinematics.manipulability import manipulability
from robokit.robot import Robot

#: The IK options of :func:`reachability`: a 1 mm tolerance (a map's cells are centimetres wide) and a budget
#: that an unreachable target spends in ≈ 2 ms on the Panda (a reachable one converges in ≈ 0.05 ms): 2000
#: Panda cells take ≈ 2 s of IK in one process. Measured on the 2028-cell Panda map: the defaults of IKOptions
#: (1000 iterations, 100 restarts) and 5 × those budgets reach exactly the same cells, in 2 × and 5 × the time.
REACHABILITY_OPTIONS = IKOptions(position_tolerance=1e-3, max_iterations=600, max_restarts=40)
#: Configurations drawn to bound the frame's workspace, and the padding of that box (a fraction of its size).
WORKSPACE_SAMPLES = 2000
WORKSPACE_PADDING = 0.05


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
        robot: the robot (a :class:`~robokit.Robot` with a fixed base; the workers rebuild it from
            :func:`robokit.batch.describe`).
        frame: the frame whose origin is placed.
        targets: about how many cells (≥ 1).
        engine, workers, client, chunk_size, progress, resume: as :func:`robokit.batch.map`.
        rng: seed (int ≥ 0) of the bounds and of every cell's restarts.
        out: a folder for ``cells/`` (the batch store: a rerun resumes; ``resume=False`` starts again),
            ``reachability.npz``, ``reachability.png`` and ``summary.md`` / ``summary.json``; None writes
            nothing.
        options: :class:`~robokit.ik.IKOptions` (default :data:`REACHABILITY_OPTIONS`; no time budget, or the
            map depends on the machine's speed).

    Raises:
        InvalidArgument: a bad argument, or a robot whose root joint is a free-flyer (its base moves, so every
            target is reached: load it with ``free_flyer=False``), before anything runs. FrameNotFound: an
            unknown frame.
    """
    robot = _validate.robot(robot)
    model = robot.model
    if model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer":
        source = robot.load_options.get("source", robot.name)
        raise InvalidArgument(
            f"robot: {robot.name}'s root joint is a free-flyer, so its base moves and IK reaches every target "
            f"(a 100 % map): map it on a fixed base, robokit.load({str(source)!r}, free_flyer=False)"
        )
    fid = robot.frame_id(frame)
    frame_name = model.frames[fid].name
    n = _validate.integer(targets, "targets", minimum=1)
    if options is None:
        options = REACHABILITY_OPTIONS
    elif not isinstance(options, IKOptions):
        raise InvalidArgument(f"options: expected an IKOptions, received {type(options).__name__}")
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
    bounds_seed, cells_seed = np.random.SeedSequence(run.seed).spawn(2)
    lower, upper = workspace_bounds(robot, fid, rng=np.random.default_rng(bounds_seed))
    axes = workspace_grid(lower, upper, n)
    shape = tuple(len(a) for a in axes)
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    items = [tuple(float(c) for c in p) for p in centres]
    records = run.map(
        reach_cell, items, robot=robot, rng=cells_seed, store="cells", frame=frame_name, options=options
    )
    cells = columns(
        records,
        shape,
        {
            "success": (bool, False, ()),
            "manipulability": (float, math.nan, ()),
            "position_error": (float, math.nan, ()),
            "iterations": (np.int64, 0, ()),
            "q": (float, math.nan, (robot.nq,)),
        },
    )
    g, errors, count = cells.arrays, cells.errors, len(items)
    success = g["success"]
    slice_z = int(np.argmax(success.sum(axis=(0, 1))))
    fraction = float(success.mean())
    reached = g["manipulability"][success]
    its = g["iterations"]
    rows = [
        ("robot / frame", f"{robot.name} / {frame_name}"),
        ("grid", f"{shape[0]} × {shape[1]} × {shape[2]} = {count} cells of {_cell(axes)} m"),
        ("box [m]", f"x {_span(axes[0])}, y {_span(axes[1])}, z {_span(axes[2])}"),
        ("reachable", f"{int(success.sum())} cells ({100 * fraction:.1f} %)"),
        (
            "manipulability (reached)",
            f"median {num(median(reached))}, max {num(float(reached.max()) if reached.size else math.nan)}",
        ),
        (
            "IK iterations",
            f"median {num(median(its[success]))} reached, {num(median(its[~success]))} unreachable",
        ),
        ("failed tasks", str(len(errors))),
        ("engine", run.how),
        ("time", f"{run.elapsed:.2f} s ({1e3 * run.elapsed / count:.2f} ms per cell)"),
        ("pictured slice", f"z = {axes[2][slice_z]:.3f} m (index {slice_z}, the most reachable cells)"),
    ]
    table = markdown(("reachability map", ""), rows)
    result = ReachabilityMap(
        robot=robot.name,
        frame=frame_name,
        axes=axes,  # type: ignore[arg-type]
        success=success,
        manipulability=g["manipulability"],
        position_error=g["position_error"],
        iterations=its,
        q=g["q"],
        failed=len(errors),
        errors=tuple(errors[:5]),
        fraction=fraction,
        time_s=run.elapsed,
        engine=engine,
        workers=workers,
        slice_z=slice_z,
        table=table,
    )
    run.write(
        result.files,
        npz="reachability.npz",
        arrays={"x": axes[0], "y": axes[1], "z": axes[2], **g},
        pictures={"reachability.png": lambda: reachability_png(result)},
        title="Reachability map",
        table=table,
        payload={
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
            "manipulability_median": median(reached),
            "failed": len(errors),
            "errors": errors[:5],
            **run.record(),
            "slice_z": float(axes[2][slice_z]),
            "options": {k: getattr(options, k) for k in options.__dataclass_fields__},
        },
    )
    return result


def _cell(axes: Sequence[np.ndarray]) -> str:
    sides = [float(a[1] - a[0]) if len(a) > 1 else math.nan for a in axes]
    return "×".join(num(s, ".3f") for s in sides)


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
