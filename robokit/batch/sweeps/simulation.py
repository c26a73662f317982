"""The simulation grid: the box on an incline (§5.5) over angle × μ × Δt, against Coulomb's law."""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robokit import _validate
from robokit.batch.sweeps._report import Run, columns, markdown, num
from robokit.errors import InvalidArgument
from robokit.robot import Robot

#: The default grid of :func:`simulation_grid`: θ = 10°, 20°, 30°, 40° [rad], μ, Δt [s].
SIM_ANGLES = (math.radians(10.0), math.radians(20.0), math.radians(30.0), math.radians(40.0))
SIM_MUS = (0.3, 0.5)
SIM_DTS = (2e-3, 5e-3)
#: Gravity of the analytic incline [m/s²] (robokit's models: Pinocchio's default, 9.81 down z).
GRAVITY = 9.81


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
        time_s, engine, workers, table, files: as :class:`~robokit.batch.sweeps.ReachabilityMap`.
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
        engine, workers, client, chunk_size, progress, resume, rng, out: as
            :func:`~robokit.batch.sweeps.reachability` (files: ``cells/``, ``simulation.npz``, ``summary.md`` /
            ``summary.json``).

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
    items = [{"angle": float(a), "mu": float(m), "dt": float(h)} for a in th for m in mu for h in dt]
    raw = run.map(
        incline_cell,
        items,
        robot=functools.partial(incline_robot, size=a_size, mass=a_mass),
        rng=run.seed,
        store="cells",
        duration=span,
        size=a_size,
        mass=a_mass,
    )
    shape = (len(th), len(mu), len(dt))
    cells = columns(
        raw,
        shape,
        {name: (float, math.nan, ()) for name in _SIM_FLOATS}
        | {name: (bool, False, ()) for name in _SIM_FLAGS},
    )
    g, ran = cells.arrays, ~cells.failed
    failed = len(cells.errors)
    agree = float(np.mean((g["slid"] != g["sticks"])[ran])) if ran.any() else math.nan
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
                        num(g["a_coulomb"][i, j, k], ".4f"),
                        num(g["a"][i, j, k], ".4f"),
                        num(g["a_error"][i, j, k], ".1e"),
                        num(1e3 * g["d"][i, j, k], ".3f"),
                        num(1e3 * g["d_error"][i, j, k], ".2e"),
                    )
                )
    table = markdown(
        ("θ [°]", "μ", "Δt [ms]", "Coulomb", "a* [m/s²]", "a [m/s²]", "|a − a*|", "d [mm]", "|d − d*| [mm]"),
        rows,
    )
    table += (
        f"\n\nbox on an incline ({a_size:g} m, {a_mass:g} kg), {span:g} s per cell: slid exactly where Coulomb "
        f"slides in {100 * agree:.0f} % of {int(ran.sum())} cells; failed tasks {failed}; {run.how}; "
        f"{run.elapsed:.2f} s"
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
        time_s=run.elapsed,
        engine=engine,
        workers=workers,
        table=table,
    )
    run.write(
        result.files,
        npz="simulation.npz",
        arrays={"angles": th, "mus": mu, "dts": dt, **g},
        title="Simulation grid",
        table=table,
        payload={
            "sweep": "simulation",
            "scene": "box_on_incline",
            "angles_deg": [math.degrees(a) for a in th],
            "mus": mu.tolist(),
            "dts": dt.tolist(),
            "duration": span,
            "agree": agree,
            "a_error_max": float(np.nanmax(g["a_error"])) if ran.any() else math.nan,
            "failed": failed,
            **run.record(),
        },
    )
    return result
