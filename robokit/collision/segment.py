"""Collision checking of a segment of C: is the motion from q₁ to q₂ in C_free (§6.2, §6.4 local paths)?

The path is the geodesic of the configuration manifold (§6.1: revolute joints on S¹, free-flyers on SE(3)),

    γ(t) = q₁ ⊕ t · (q₂ ⊖ q₁) = pin.interpolate(model, q₁, q₂, t),      t ∈ [0, 1],

so a continuous joint goes the short way round and a free-flyer along a screw motion. It is checked at
n + 1 samples t_k = k / n with

    n = ⌈ ‖q₂ ⊖ q₁‖ / resolution ⌉,      ‖·‖ the Euclidean norm of the tangent vector pin.difference(q₁, q₂)

(radians and metres mixed, as in the planners' distance), and because γ has constant velocity on a Lie group,
consecutive samples are exactly ‖q₂ ⊖ q₁‖ / n ≤ ``resolution`` apart in that metric: ‖γ(t_{k+1}) ⊖ γ(t_k)‖ ≤
resolution. (This bounds the step in C, not the distance swept by the links in the workspace; use a margin
ε ≥ r_max · resolution, with r_max the largest distance of a collision point to the joint axes it depends
on, to make the discrete check certify the whole segment.)

Order of the checks: both endpoints, then the interior samples coarse to fine by bisection (midpoint of
[0, n], then the midpoints of the two halves, ...: a van der Corput order on the integer grid), so a
collision in the middle of the segment is found after a few checks.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.checking import PairResult, _result, _table, _use_margin
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["MAX_CHECKS", "SegmentResult", "check_order", "check_segment", "segment_in_collision"]

#: Largest number of samples a segment check accepts (a smaller resolution raises InvalidArgument).
MAX_CHECKS = 10_000_000


@dataclass(frozen=True, eq=False)
class SegmentResult:
    """Outcome of :func:`check_segment`.

    Attributes:
        in_collision: some sample of the segment is in C_obs (with the margin).
        t: parameter in [0, 1] of the colliding sample found (``None`` when free): the first one met in the
            check order, or the smallest colliding sample with ``earliest=True``.
        q: that configuration (nq,) (``None`` when free).
        pair: the first colliding pair at q, with its distance and witness points (``None`` when free).
        checks: number of configurations checked.
        intervals: n, the number of intervals of the sampling (n + 1 samples, t_k = k / n).
        length: ‖q₂ ⊖ q₁‖ (tangent-space norm: [rad] and [m] mixed).
        step: length / n ≤ resolution: the distance between consecutive samples.
    """

    in_collision: bool
    t: float | None
    q: np.ndarray | None
    pair: PairResult | None
    checks: int
    intervals: int
    length: float
    step: float


def _bisection(n: int) -> Iterator[int]:
    """0, n, then the midpoints of [0, n], of its halves, ... breadth first (lazily: no list of n items)."""
    yield 0
    if n == 0:
        return
    yield n
    queue = deque([(0, n)])
    while queue:
        lo, hi = queue.popleft()
        if hi - lo < 2:
            continue
        mid = (lo + hi) // 2
        yield mid
        queue.append((lo, mid))
        queue.append((mid, hi))


def check_order(n: int) -> tuple[int, ...]:
    """Indices k of the samples t_k = k / n in the order they are checked: 0, n, then bisection.

    Every index of 0..n appears once; after the first 2 + (2^j − 1) indices the largest unchecked gap is at
    most ⌈n / 2^j⌉ intervals.
    """
    return tuple(_bisection(_validate.integer(n, "n", minimum=0)))


def _intervals(robot: Robot, q1: np.ndarray, q2: np.ndarray, resolution: Any) -> tuple[int, float]:
    res = _validate.scalar(resolution, "resolution", positive=True)
    length = float(np.linalg.norm(pin.difference(robot.model, q1, q2)))
    ratio = length / res
    if not ratio <= MAX_CHECKS:
        raise InvalidArgument(
            f"resolution = {res:g} would need {ratio:.3g} checks for a segment of length {length:g} "
            f"(at most {MAX_CHECKS}); increase the resolution"
        )
    n = math.ceil(ratio)
    if n > 0 and length / n > res:  # rounding: keep the guarantee step ≤ resolution
        n += 1
    return n, length


def _scan(
    robot: Robot, q1: Any, q2: Any, resolution: Any, margin: Any, earliest: bool
) -> tuple[int, np.ndarray | None, bool, int, int, float]:
    """(hit index or −1, its q, whether the last collision call was on that q, checks, n, length)."""
    q1 = _validate.configuration(robot, q1, "q1")
    q2 = _validate.configuration(robot, q2, "q2")
    n, length = _intervals(robot, q1, q2, resolution)
    cdata = robot.collision_data
    _use_margin(cdata, margin)
    model, data, cmodel = robot.model, robot.data, robot.collision_model
    collide, interpolate = pin.computeCollisions, pin.interpolate
    checks = 0
    checked: set[int] = set()
    for k in _bisection(n):
        q = q1 if k == 0 else (q2 if k == n else interpolate(model, q1, q2, k / n))
        checks += 1
        if collide(model, data, cmodel, cdata, q, True):
            break
        if earliest:
            checked.add(k)
    else:
        return -1, None, True, checks, n, length
    if earliest:  # the unchecked samples before k, in increasing t
        called = False
        for j in range(k):
            if j in checked:
                continue
            qj = q1 if j == 0 else interpolate(model, q1, q2, j / n)
            checks, called = checks + 1, True
            if collide(model, data, cmodel, cdata, qj, True):
                return j, qj, True, checks, n, length
        return k, q, not called, checks, n, length
    return k, q, True, checks, n, length


def check_segment(
    robot: Robot,
    q1: Any,
    q2: Any,
    resolution: float,
    *,
    margin: float = 0.0,
    earliest: bool = False,
) -> SegmentResult:
    """Check the geodesic segment from q₁ to q₂ with samples at most ``resolution`` apart (module docstring).

    Args:
        robot: the robot with its collision pairs and obstacles.
        q1, q2: endpoint configurations (nq,).
        resolution: largest distance between consecutive samples, in the norm of ``pin.difference``
            ([rad] for revolute joints, [m] for prismatic ones and free-flyer translations); > 0.
        margin: safety distance ε ≥ 0 [m] of :func:`~robokit.collision.checking.in_collision`.
        earliest: after the first hit, also check the unchecked samples before it, so that ``t`` is the
            smallest colliding sample (what a planner extending from q₁ needs); otherwise stop at once. A
            ``bool`` (or ``numpy.bool_``).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: a bad q1 or q2.
        InvalidArgument: resolution ≤ 0 or not a number, resolution so small that the check would exceed
            :data:`MAX_CHECKS` samples, a bad margin, ``earliest`` not a bool. NonFiniteInput: NaN or
            infinite resolution.
    """
    earliest = _validate.flag(earliest, "earliest")
    hit, q_hit, fresh, checks, n, length = _scan(robot, q1, q2, resolution, margin, earliest)
    step = length / n if n else 0.0
    if q_hit is None:
        return SegmentResult(False, None, None, None, checks, n, length, step)
    cdata = robot.collision_data
    if not fresh:  # the last collision call was on another (free) sample: redo the reported one
        pin.computeCollisions(robot.model, robot.data, robot.collision_model, cdata, q_hit, True)
    q_out = np.array(q_hit, dtype=float)
    q_out.setflags(write=False)
    return SegmentResult(
        True, hit / n if n else 0.0, q_out, _first_pair(robot, cdata), checks, n, length, step
    )


def _first_pair(robot: Robot, cdata: Any) -> PairResult:
    """The colliding pair of the last ``computeCollisions(..., stop_at_first=True)``: the first one flagged
    (the results after it are stale)."""
    active = cdata.activeCollisionPairs
    for k, res in enumerate(cdata.collisionResults):
        if active[k] and res.isCollision():
            dres = pin.computeDistance(robot.collision_model, cdata, k)
            return _result(_table(robot, cdata)[k], k, dres, True)
    raise RuntimeError("no colliding pair after a collision was reported")  # pragma: no cover


def segment_in_collision(robot: Robot, q1: Any, q2: Any, resolution: float, *, margin: float = 0.0) -> bool:
    """Whether some sample of the segment q₁ → q₂ (at most ``resolution`` apart) is in collision.

    The same check as :func:`check_segment`, stopping at the first colliding sample (see there for the
    metric and the order).
    """
    return _scan(robot, q1, q2, resolution, margin, False)[0] >= 0
