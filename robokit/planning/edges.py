"""Edge checks of the sampling-based planners (§6.4.3): is the local path between two nodes in C_free?

An edge of a roadmap or a tree is the geodesic γ(t) = ``pin.interpolate(model, q₁, q₂, t)``, t ∈ [0, 1]
(§6.4.4). :class:`EdgeChecker` is the engine every planner of :mod:`robokit.planning` calls for it, raw (no
validation: planners pass valid float64 configurations), in one of two modes:

- **certified** (default): :mod:`robokit.collision.certified` — the distances at the endpoints against the
  motion bound of every collision pair [Schwarzer, Saha, Latombe 2005], bisecting (the midpoint first) only
  the pairs not yet certified. ``is_free`` is a proof that the whole segment is free (with the margin), not a
  sampled guess: a thin obstacle between two samples cannot slip through. The distances at the endpoints are
  cached by configuration (a tree extends from the same nodes again and again), the convex hulls give the
  distance of a pair unless they touch, the first colliding sample ends the check.
- **sampled** (``certified=False``): the notes' and most libraries' check — ``pin.computeCollisions`` at
  samples at most ``resolution`` apart in the norm of q₂ ⊖ q₁ (the endpoints included, the interior in the
  bisection order of :func:`robokit.collision.segment.check_order`), for comparison: it lets an overlap
  narrower than the resolution through (the issue's OMPL paths validated at 0.05 rad collide at 0.005 rad).

``free_prefix(q₁, q₂)`` is the largest t such that γ([0, t]) is free (certified: to within ``resolution`` in
the norm of q₂ ⊖ q₁; sampled: the last sample before the first colliding one), for RRT's extend step
(§6.4.5: "early termination when an obstacle is encountered").
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.certified import DEFAULT_FLOOR, DEFAULT_TOLERANCE, _engine
from robokit.collision.checking import _MARGINS, _use_margin
from robokit.collision.segment import _bisection
from robokit.errors import InvalidArgument
from robokit.robot import Robot

if TYPE_CHECKING:
    from robokit.planning.space import ConfigurationSpace

__all__ = ["DEFAULT_PREFIX_RESOLUTION", "DEFAULT_RESOLUTION", "EdgeChecker"]

#: Sample spacing of the sampled mode when none is given (the benchmark's 0.05 rad).
DEFAULT_RESOLUTION = 0.05
#: Precision of the certified ``free_prefix`` when no resolution is given (norm of q₂ ⊖ q₁).
DEFAULT_PREFIX_RESOLUTION = 0.01
#: Endpoint verdicts kept by the sampled mode.
_CACHE_SIZE = 4096


class EdgeChecker:
    """The edge check of the planners (module docstring): ``is_free(q1, q2)``, ``free_prefix(q1, q2)``.

    Args:
        space: a :class:`~robokit.planning.space.ConfigurationSpace` (its robot; every edge query adds one to
            its ``checks``) or a :class:`~robokit.Robot`.
        margin: safety distance ε ≥ 0 [m]; ``None`` (default) takes the space's ``margin`` (0 for a Robot).
        certified: the certified check (default) or the sampled one at ``resolution``.
        resolution: > 0 ([rad] and [m] mixed, the norm of ``pin.difference``): the sampled mode's largest
            spacing of samples (default :data:`DEFAULT_RESOLUTION`), the certified ``free_prefix``'s precision
            (default :data:`DEFAULT_PREFIX_RESOLUTION`).
        tolerance, floor: [m] of :func:`robokit.collision.certified_segment` (certified mode).

    Attributes:
        checks: edge queries (``is_free`` and ``free_prefix`` calls) since construction.
        samples: configurations evaluated (certified: distances at a configuration, cached endpoints not
            counted again; sampled: ``pin.computeCollisions`` calls).
        queries: pair distance computations of the certified mode (0 in the sampled mode).

    Raw: ``is_free`` and ``free_prefix`` do not validate q1, q2 (float64 arrays (nq,), unit quaternions).

    Raises:
        InvalidArgument: a bad margin, resolution, tolerance or floor; ``certified`` not a bool; ``space``
            neither a ConfigurationSpace nor a Robot. UnsupportedJoint: (certified) a joint without a motion
            bound.
    """

    def __init__(
        self,
        space: ConfigurationSpace | Robot,
        *,
        margin: float | None = None,
        certified: bool = True,
        resolution: float | None = None,
        tolerance: float = DEFAULT_TOLERANCE,
        floor: float = DEFAULT_FLOOR,
    ) -> None:
        if isinstance(space, Robot):
            robot, self.space = space, None
            default_margin = 0.0
        elif isinstance(getattr(space, "robot", None), Robot):
            robot, self.space = space.robot, space
            default_margin = float(getattr(space, "margin", 0.0))
        else:
            raise InvalidArgument(
                f"EdgeChecker: expected a ConfigurationSpace or a Robot, received {type(space).__name__}"
            )
        self.robot = robot
        self.margin = (
            default_margin if margin is None else _validate.scalar(margin, "margin [m]", nonnegative=True)
        )
        self.certified = _validate.flag(certified, "certified")
        default = DEFAULT_PREFIX_RESOLUTION if self.certified else DEFAULT_RESOLUTION
        self.resolution = (
            default if resolution is None else _validate.scalar(resolution, "resolution", positive=True)
        )
        self.tolerance = _validate.scalar(tolerance, "tolerance [m]", nonnegative=True)
        self.floor = _validate.scalar(floor, "floor [m]", positive=True)
        self.checks = 0
        self.samples = 0
        self.queries = 0
        self._counts = hasattr(self.space, "checks")
        self._valid: OrderedDict[bytes, bool] = OrderedDict()
        if self.certified:
            _engine(robot)  # build the bounds and hulls now (and raise here for an unsupported model)

    def __repr__(self) -> str:
        mode = "certified" if self.certified else f"sampled at {self.resolution:g}"
        return f"EdgeChecker({self.robot.name!r}, {mode}, margin={self.margin:g}, checks={self.checks})"

    def _count(self) -> None:
        self.checks += 1
        if self._counts:
            self.space.checks += 1  # type: ignore[union-attr]

    # -- certified ---------------------------------------------------------------------------------------------
    def _certified(self, q1: np.ndarray, q2: np.ndarray, prefix: bool) -> Any:
        eng = _engine(self.robot)
        queries, samples = eng.queries, eng.samples
        if prefix:
            result: Any = eng.prefix(q1, q2, self.margin, self.tolerance, self.floor, self.resolution)
        else:
            result = eng.check(q1, q2, self.margin, self.tolerance, self.floor).free
        self.queries += eng.queries - queries
        self.samples += eng.samples - samples
        return result

    # -- sampled -----------------------------------------------------------------------------------------------
    def _collides(self, q: np.ndarray) -> bool:
        robot = self.robot
        self.samples += 1
        return bool(
            pin.computeCollisions(
                robot.model, robot.data, robot.collision_model, robot.collision_data, q, True
            )
        )

    def _endpoint_free(self, q: np.ndarray) -> bool:
        key = q.tobytes()
        cache = self._valid
        free = cache.get(key)
        if free is None:
            free = not self._collides(q)
            cache[key] = free
            if len(cache) > _CACHE_SIZE:
                cache.popitem(last=False)
        else:
            cache.move_to_end(key)
        return free

    def _intervals(self, q1: np.ndarray, q2: np.ndarray) -> int:
        length = float(np.linalg.norm(pin.difference(self.robot.model, q1, q2)))
        n = math.ceil(length / self.resolution)
        if n > 0 and length / n > self.resolution:
            n += 1
        return n

    def _prepare_margin(self) -> None:
        cdata = self.robot.collision_data
        if _MARGINS.get(cdata, 0.0) != self.margin:
            _use_margin(cdata, self.margin)

    def _sampled_free(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        self._prepare_margin()
        if not (self._endpoint_free(q1) and self._endpoint_free(q2)):
            return False
        n = self._intervals(q1, q2)
        model, interpolate = self.robot.model, pin.interpolate
        for k in _bisection(n):
            if 0 < k < n and self._collides(interpolate(model, q1, q2, k / n)):
                return False
        return True

    def _sampled_prefix(self, q1: np.ndarray, q2: np.ndarray) -> float:
        self._prepare_margin()
        if not self._endpoint_free(q1):
            return 0.0
        n = self._intervals(q1, q2)
        model, interpolate = self.robot.model, pin.interpolate
        for k in range(1, n):
            if self._collides(interpolate(model, q1, q2, k / n)):
                return (k - 1) / n
        return 1.0 if n == 0 or self._endpoint_free(q2) else (n - 1) / n

    # -- the interface of the planners ---------------------------------------------------------------------------
    def is_free(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        """Whether the edge γ([0, 1]) from q₁ to q₂ is free: certified (a proof, with the margin) or at the
        samples (sampled mode). Counts one check. Raw."""
        self._count()
        if self.certified:
            return bool(self._certified(q1, q2, False))
        return self._sampled_free(q1, q2)

    def free_prefix(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """The largest t ∈ [0, 1] with γ([0, t]) free: 1.0 for a free edge, 0.0 when q₁ is in collision
        (certified: within ``resolution`` of the first point that could not be certified, in the norm of
        q₂ ⊖ q₁; sampled: the last free sample before the first colliding one). Counts one check. Raw."""
        self._count()
        if self.certified:
            return float(self._certified(q1, q2, True))
        return self._sampled_prefix(q1, q2)
