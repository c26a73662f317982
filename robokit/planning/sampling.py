"""Samplers of the configuration space (§6.4.2): uniform, quasi-random, and concentrated near C_obs.

"The sampling distribution must be chosen carefully" (§6.4.2, Figure 6.7). Every sampler is one function
``f(space, n, rng, ...)`` on a :class:`~robokit.planning.space.ConfigurationSpace`, with an explicit seeded
``rng`` (a ``numpy.random.Generator``, or an int seed), returning configurations as rows of an array:

- :func:`uniform`: uniform on C within the bounds (S¹: a uniform angle; SO(3): the Haar measure); not
  filtered by collision.
- :func:`halton`, :func:`sobol`: scrambled low-discrepancy sequences (``scipy.stats.qmc``)
  [Halton 1960; Sobol 1967; Owen 1995] on the unit cube of :attr:`ConfigurationSpace.sample_dimension`
  coordinates, mapped by :meth:`ConfigurationSpace.from_unit_cube` (bounded coordinates affinely, angles onto [−π, π), a
  quaternion from three coordinates by Shoemake's map [Shoemake 1992]); not filtered by collision.
- :func:`gaussian` [Boor, Overmars, van der Stappen 1999], :func:`bridge_test` [Hsu et al. 2003],
  :func:`obstacle_based` [Amato et al. 1998]: free configurations near the boundary of C_obs, where narrow
  passages are. Each counts its *attempts* (one uniform draw and what follows from it) and stops after
  ``max_attempts``; it then returns the free samples found so far: **fewer than n rows** (possibly none)
  when the budget runs out. It never raises for that.

The collision-aware samplers use :meth:`ConfigurationSpace.is_valid` (the space's margin; its ``checks``
counter counts their collision checks). A partner drawn outside the bounds is discarded (the bounds are not
obstacles). Their Gaussian offsets are "at distance σ": a direction uniform on the unit sphere of the metric
(‖W v‖ = 1) times |N(0, σ²)|, so the distance d(q₁, q₂) is half-normal with scale σ in any dimension.

:func:`sampler_figure` draws point sets of a 2-D scene as the notes' Figure 6.7 does.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.stats import qmc

from robokit import _validate
from robokit.errors import InvalidArgument
from robokit.planning.space import ConfigurationSpace

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "SAMPLERS",
    "bridge_test",
    "gaussian",
    "halton",
    "obstacle_based",
    "sampler_figure",
    "sobol",
    "uniform",
]

#: The names of the samplers of this module.
SAMPLERS = ("uniform", "halton", "sobol", "gaussian", "bridge_test", "obstacle_based")


def _space(space: Any) -> ConfigurationSpace:
    if not isinstance(space, ConfigurationSpace):
        raise InvalidArgument(
            f"space: expected a robokit.planning.ConfigurationSpace, received {type(space).__name__}"
        )
    return space


def _common(space: Any, n: Any, rng: Any) -> tuple[ConfigurationSpace, int, np.random.Generator]:
    return _space(space), _validate.integer(n, "n", minimum=0), _validate.generator(rng, optional=False)


def _budget(max_attempts: Any, n: int) -> int:
    if max_attempts is None:
        return 100 * n + 100
    return _validate.integer(max_attempts, "max_attempts", minimum=0)


def _rows(space: ConfigurationSpace, out: list[np.ndarray]) -> np.ndarray:
    return np.array(out, dtype=float).reshape(-1, space.nq)


# -- unfiltered samplers ---------------------------------------------------------------------------------------
def uniform(space: ConfigurationSpace, n: int, rng: np.random.Generator | int) -> np.ndarray:
    """n configurations (n, nq) uniform on C within the bounds (:meth:`ConfigurationSpace.samples`).

    Raises:
        InvalidArgument: ``space`` not a ConfigurationSpace, n not an integer ≥ 0, a bad ``rng``.
    """
    space, n, gen = _common(space, n, rng)
    return space.samples(gen, n)


def _qmc(space: ConfigurationSpace, n: int, gen: np.random.Generator, engine: Any) -> np.ndarray:
    d = space.sample_dimension
    if d == 0 or n == 0:
        return space.from_unit_cube(np.zeros((n, d)))
    try:
        sampler = engine(d, scramble=True, rng=gen)
    except TypeError:  # scipy < 1.15 names it seed
        sampler = engine(d, scramble=True, seed=gen)
    with warnings.catch_warnings():  # Sobol's balance warning for n not a power of 2: the prefix is still LDS
        warnings.simplefilter("ignore", UserWarning)
        U = sampler.random(n)
    return space.from_unit_cube(U)


def halton(space: ConfigurationSpace, n: int, rng: np.random.Generator | int) -> np.ndarray:
    """The first n points (n, nq) of a scrambled Halton sequence [Halton 1960] mapped onto C (module
    docstring): a lower discrepancy than uniform samples on the bounded coordinates. Raises as
    :func:`uniform`."""
    space, n, gen = _common(space, n, rng)
    return _qmc(space, n, gen, qmc.Halton)


def sobol(space: ConfigurationSpace, n: int, rng: np.random.Generator | int) -> np.ndarray:
    """The first n points (n, nq) of a scrambled Sobol' sequence [Sobol 1967; Owen 1995] mapped onto C (its
    balance properties are best for n a power of 2; other n give the sequence's prefix). Raises as
    :func:`uniform`."""
    space, n, gen = _common(space, n, rng)
    return _qmc(space, n, gen, qmc.Sobol)


# -- samplers near C_obs -----------------------------------------------------------------------------------------
def _offset(space: ConfigurationSpace, gen: np.random.Generator, distance: float) -> np.ndarray:
    """A tangent vector v with ‖W v‖ = distance in a uniform random direction."""
    u = gen.standard_normal(space.nv) / space.weights
    norm = math.sqrt(float(np.dot(u * space.weights, u * space.weights)))
    return u * (distance / norm) if norm > 0.0 else u


def gaussian(
    space: ConfigurationSpace,
    n: int,
    rng: np.random.Generator | int,
    *,
    sigma: float,
    max_attempts: int | None = None,
) -> np.ndarray:
    """Gaussian sampling [Boor, Overmars, van der Stappen 1999]: up to n free configurations near C_obs.

    Each attempt draws q₁ uniformly and q₂ = q₁ ⊕ v at a half-normal distance of scale σ (module docstring);
    when exactly one of them is free, that one is kept. Its density is that of C_free's boundary blurred by
    the Gaussian.

    Args:
        space, n, rng: as :func:`uniform`.
        sigma: the scale σ > 0 of the distance between the pair (the metric's units).
        max_attempts: pairs drawn at most (default 100 n + 100); fewer than n rows when they run out.

    Returns:
        (k, nq) free configurations, k ≤ n.

    Raises:
        InvalidArgument: as :func:`uniform`; sigma not > 0; max_attempts not an integer ≥ 0.
    """
    space, n, gen = _common(space, n, rng)
    sigma = _validate.scalar(sigma, "sigma", positive=True)
    budget = _budget(max_attempts, n)
    out: list[np.ndarray] = []
    for _ in range(budget):
        if len(out) >= n:
            break
        q1 = space.sample(gen)
        q2 = space.integrate(q1, _offset(space, gen, abs(sigma * gen.standard_normal())))
        if not space.within_limits(q2):
            continue
        free1, free2 = space.is_valid(q1), space.is_valid(q2)
        if free1 != free2:
            out.append(q1 if free1 else q2)
    return _rows(space, out)


def bridge_test(
    space: ConfigurationSpace,
    n: int,
    rng: np.random.Generator | int,
    *,
    sigma: float,
    max_attempts: int | None = None,
) -> np.ndarray:
    """The bridge test [Hsu et al. 2003]: up to n free midpoints of two colliding configurations.

    Each attempt draws q₁ uniformly; if it collides, q₂ = q₁ ⊕ v at a half-normal distance of scale σ; if q₂
    collides too, the midpoint γ(½) of the geodesic (``interpolate(q₁, q₂, 0.5)``) is kept when it is free:
    a "bridge" across a narrow passage of C_free. Arguments, result and errors as :func:`gaussian`.
    """
    space, n, gen = _common(space, n, rng)
    sigma = _validate.scalar(sigma, "sigma", positive=True)
    budget = _budget(max_attempts, n)
    out: list[np.ndarray] = []
    for _ in range(budget):
        if len(out) >= n:
            break
        q1 = space.sample(gen)
        if space.is_valid(q1):
            continue
        q2 = space.integrate(q1, _offset(space, gen, abs(sigma * gen.standard_normal())))
        if not space.within_limits(q2) or space.is_valid(q2):
            continue
        mid = space.interpolate(q1, q2, 0.5)
        if space.is_valid(mid):
            out.append(mid)
    return _rows(space, out)


def obstacle_based(
    space: ConfigurationSpace,
    n: int,
    rng: np.random.Generator | int,
    *,
    step: float,
    tolerance: float | None = None,
    max_steps: int = 100,
    max_attempts: int | None = None,
) -> np.ndarray:
    """Obstacle-based sampling (OBPRM) [Amato et al. 1998]: up to n free configurations on the boundary of C_obs.

    Each attempt draws q_in uniformly; if it collides, it walks from it along a random direction u
    (‖W u‖ = 1), q_in ⊕ j·step·u for j = 1, 2, ... ``max_steps``, to the first free point, then bisects the
    last step down to ``tolerance`` and keeps the free end: within ``tolerance`` of C_obs along u. A walk
    that leaves the bounds, or meets no free point in ``max_steps``, is dropped.

    Args:
        space, n, rng: as :func:`uniform`.
        step: the walk's step > 0 (the metric's units). tolerance: the final gap > 0 (default step / 16).
        max_steps: steps of one walk (≥ 1). max_attempts: uniform draws at most (default 100 n + 100).

    Returns:
        (k, nq) free configurations, k ≤ n (fewer when the attempts run out).

    Raises:
        InvalidArgument: as :func:`uniform`; step, tolerance not > 0; max_steps, max_attempts not integers
        in range.
    """
    space, n, gen = _common(space, n, rng)
    step = _validate.scalar(step, "step", positive=True)
    tol = step / 16.0 if tolerance is None else _validate.scalar(tolerance, "tolerance", positive=True)
    max_steps = _validate.integer(max_steps, "max_steps", minimum=1)
    budget = _budget(max_attempts, n)
    out: list[np.ndarray] = []
    for _ in range(budget):
        if len(out) >= n:
            break
        q_in = space.sample(gen)
        if space.is_valid(q_in):
            continue
        u = _offset(space, gen, 1.0)
        lo = 0.0
        for j in range(1, max_steps + 1):
            q = space.integrate(q_in, (j * step) * u)
            if not space.within_limits(q):
                break
            if space.is_valid(q):
                hi, q_free = j * step, q
                while hi - lo > tol:
                    mid = 0.5 * (lo + hi)
                    qm = space.integrate(q_in, mid * u)
                    if space.is_valid(qm):
                        hi, q_free = mid, qm
                    else:
                        lo = mid
                out.append(q_free)
                break
            lo = j * step
    return _rows(space, out)


# -- the picture of Figure 6.7 -------------------------------------------------------------------------------------
def sampler_figure(
    space: ConfigurationSpace, samples: dict[str, np.ndarray], *, path: str | None = None
) -> Figure:
    """One panel per sampler: the first two coordinates of its points over the footprints (xy projections)
    of the world obstacles of boxes, spheres, cylinders and capsules (a robot translating in the plane:
    C_obs is these footprints grown by the robot's shape). Matplotlib's Agg canvas (no pyplot); writes a PNG to
    ``path`` when given. Returns the Figure.

    Raises:
        InvalidArgument: ``space`` not a ConfigurationSpace, ``samples`` empty or not a dict of (k, nq) arrays.
    """
    import coal
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # the Agg backend, no pyplot, no display
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon
    from scipy.spatial import ConvexHull

    space = _space(space)
    if not isinstance(samples, dict) or not samples:
        raise InvalidArgument("samples: expected a non-empty dict {name: (k, nq) array}")
    arrays = {}
    for name, Q in samples.items():
        shape = np.shape(Q)
        arrays[str(name)] = _validate.matrix(Q, (shape[0] if shape else 0, space.nq), f"samples[{name!r}]")
    cmodel = space.robot.collision_model
    patches = []
    for go in cmodel.geometryObjects:
        if go.parentJoint != 0:
            continue
        M, g = go.placement, go.geometry
        if isinstance(g, coal.Box):
            h = np.asarray(g.halfSide)
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
            xy = (corners @ M.rotation.T + M.translation)[:, :2]
            patches.append(("poly", xy[ConvexHull(xy).vertices]))
        elif isinstance(g, (coal.Sphere, coal.Cylinder, coal.Capsule)):
            patches.append(("circle", (M.translation[:2], float(g.radius))))
    k = len(arrays)
    fig = Figure(figsize=(3.2 * k, 3.4))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, k, squeeze=False)
    lo, hi = space.lower[:2], space.upper[:2]
    for ax, (name, Q) in zip(axes[0], arrays.items(), strict=True):
        for kind, data in patches:
            if kind == "poly":
                ax.add_patch(Polygon(data, closed=True, color="0.6"))
            else:
                ax.add_patch(Circle(data[0], data[1], color="0.6"))
        ax.plot(Q[:, 0], Q[:, 1], ".", ms=2.5)
        ax.set_title(f"{name} ({Q.shape[0]})")
        if np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)):
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
