"""Joint limits as inverse kinematics uses them (§4.1, §4.2, §4.3), defined once.

- A position limit counts when its magnitude is below :data:`UNBOUNDED` (1e10): URDF limits do, the ±DBL_MAX
  that hand-built models carry for "none" (and ±inf) do not. Only coordinates of joints with nq = nv
  (revolute, prismatic, helical, a composite of those) have position limits; on them q ⊕ δ = q + δ.
  Continuous (unit-complex) joints, free-flyers, spherical and planar joints have none, and neither do the
  coordinates of a composite joint with nq ≠ nv.
- :func:`limited_coordinates`: the coordinates limited on both sides (the tasks, hierarchies, tracking).
- :func:`velocity_limits`: the velocity bounds v̄ (nv,) of a ``velocity_limit`` argument.
- :class:`JointLimits` (:func:`joint_limits`): the limits prepared for :func:`robokit.ik.solve`: bounded
  coordinates (one or two sides) kept in [lower, upper] by the box step, revolute joints whose range is at
  least 2π (the UR5's ±2π) wrapped by multiples of 2π instead of bounded, bounded revolute ones moved by ∓2π
  when a step leaves their range and that lands inside it (same angle, same placement).
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import InvalidArgument
from robokit.robot import Robot

__all__ = ["UNBOUNDED", "JointLimits", "joint_limits", "limited_coordinates", "velocity_limits"]

#: Limits whose magnitude reaches this value are "unbounded" (hand-built models carry ±DBL_MAX).
UNBOUNDED = 1e10
#: Model velocity limits at or above this (±DBL_MAX of free-flyers) mean "none", as 0 does (a URDF without one).
_NO_VELOCITY_LIMIT = 1e300

_TWO_PI = 2.0 * math.pi
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")


def _vector_coordinates(model: pin.Model) -> list[tuple[int, int, pin.JointModel]]:
    """(q index, v index, joint) of every coordinate of a joint with nq = nv."""
    return [
        (joint.idx_q + k, joint.idx_v + k, joint)
        for joint in model.joints[1:]
        if joint.nq == joint.nv
        for k in range(joint.nq)
    ]


def limited_coordinates(robot: Robot | pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The coordinates limited on both sides: (idx_q, idx_v, lower, upper), each ``(n_lim,)``, of a robot or
    of a bare ``pin.Model``.

    Coordinates of joints with nq = nv whose two limits are below :data:`UNBOUNDED` in magnitude; on them
    q ⊕ δ = q + δ.
    """
    model = robot if isinstance(robot, pin.Model) else robot.model
    lo_all, hi_all = model.lowerPositionLimit, model.upperPositionLimit
    both = [
        (i, j)
        for i, j, _ in _vector_coordinates(model)
        if abs(lo_all[i]) < UNBOUNDED and abs(hi_all[i]) < UNBOUNDED
    ]
    idx_q = np.array([i for i, _ in both], dtype=int)
    idx_v = np.array([j for _, j in both], dtype=int)
    return idx_q, idx_v, lo_all[idx_q].copy(), hi_all[idx_q].copy()


def velocity_limits(robot: Robot, velocity_limit: Any) -> np.ndarray:
    """The velocity bounds v̄ ``(nv,)`` [rad/s or m/s], inf where there is none, of ``velocity_limit``:

    a number > 0 (every coordinate), ``(nv,)`` values > 0 (inf allowed), or ``"model"`` for
    ``robot.model.velocityLimit`` (where it is 0 or ±DBL_MAX: no bound). ``None`` is for the callers to
    handle (no velocity limit at all).

    Raises:
        InvalidArgument: a value ≤ 0, an unknown string, anything else. DimensionError: not (nv,).
        NonFiniteInput: NaN.
    """
    nv = robot.nv
    if isinstance(velocity_limit, str):
        if velocity_limit != "model":
            raise InvalidArgument(
                "velocity_limit: expected None, a number, an (nv,) array or 'model', "
                f"received {velocity_limit!r}"
            )
        v = np.array(robot.model.velocityLimit, dtype=float)
        return np.where((v > 0.0) & (v < _NO_VELOCITY_LIMIT), v, np.inf)
    if np.ndim(velocity_limit) == 0:
        return np.full(nv, _validate.scalar(velocity_limit, "velocity_limit", positive=True))
    v = np.array(_validate.bound_vector(velocity_limit, nv, "velocity_limit"))
    if not np.all(v > 0.0):
        raise InvalidArgument(f"velocity_limit: expected values > 0, received {v.tolist()}")
    return v


class JointLimits:
    """The joint limits of a model as :func:`robokit.ik.solve` uses them (built once per robot and limits).

    Attributes (q and v indices, bounds; read by the compiled core by these names):
        nq, nv: of the model. vector_space: every joint has nq = nv (then q ⊕ δ = q + δ).
        bq, bv: q and v indices of the bounded coordinates (lists); lo_b, hi_b: their bounds, ±inf on
            an unbounded side; revolute: per bounded coordinate, whether it is a revolute one
            (range < 2π, moved by ∓2π when that lands inside).
        wq: q indices of the wrapped coordinates (revolute, range ≥ 2π); lo_w, hi_w: their ranges.
        uniform: every coordinate is a vector coordinate bounded on both sides (restarts can be drawn
            uniformly within [lower, lower + span]); lower, span: (nq,) lists.
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        self.lower_array, self.upper_array = lo, hi
        # views of the model's own limits (Pinocchio's arrays share its memory; self.model keeps it alive),
        # compared at every call with the bytes the limits had: a change of the limits is seen, no copy made
        self._views = (model.lowerPositionLimit, model.upperPositionLimit)
        self._bytes = lo.tobytes() + hi.tobytes()
        self.nq, self.nv = model.nq, model.nv
        self.vector_space = model.nq == model.nv and all(j.nq == j.nv for j in model.joints[1:])
        bq, bv, wq, revolute = [], [], [], []
        two_sided = 0
        for i, j, joint in _vector_coordinates(model):
            low, up = bool(abs(lo[i]) < UNBOUNDED), bool(abs(hi[i]) < UNBOUNDED)
            if not (low or up):
                continue
            two_sided += low and up
            rev = joint.nq == 1 and joint.shortname() in _REVOLUTE and low and up
            if rev and hi[i] - lo[i] >= _TWO_PI - 1e-6:
                wq.append(i)
            else:
                bq.append(i)
                bv.append(j)
                revolute.append(rev)
        self.bq, self.bv, self.revolute, self.wq = bq, bv, revolute, wq
        self.any_revolute = any(revolute)
        self.lo_b = [float(lo[i]) if abs(lo[i]) < UNBOUNDED else -math.inf for i in bq]
        self.hi_b = [float(hi[i]) if abs(hi[i]) < UNBOUNDED else math.inf for i in bq]
        self.lo_w, self.hi_w = [float(lo[i]) for i in wq], [float(hi[i]) for i in wq]
        #: every coordinate of q bounded (then the bounded ones are q itself, in order)
        self.full = self.vector_space and bq == list(range(model.nq))
        self.uniform = self.vector_space and two_sided == model.nv
        self.lower = lo.tolist()
        self.span = (hi - lo).tolist() if self.uniform else [0.0] * model.nq
        #: (q index, lower, upper) of every limited coordinate, for the final check of a result; of the
        #: bounded ones, for the box test of a step
        self._checks = [(i, float(lo[i]), float(hi[i])) for i in sorted(bq + wq)]
        self._box = list(zip(bq, self.lo_b, self.hi_b, strict=True))
        #: numpy views for the vectorised operations
        self.bq_array, self.bv_array = np.array(bq, dtype=int), np.array(bv, dtype=int)
        self.lo_b_array, self.hi_b_array = np.array(self.lo_b), np.array(self.hi_b)
        self.wq_array = np.array(wq, dtype=int)
        self.lo_w_array, self.hi_w_array = np.array(self.lo_w), np.array(self.hi_w)
        #: what a caller attaches (the compiled core's copy of these limits)
        self.compiled: Any = None

    def is_current(self, model: pin.Model) -> bool:
        """Whether these limits are still those of ``model`` (the same object, limits unchanged)."""
        lower, upper = self._views
        return model is self.model and lower.tobytes() + upper.tobytes() == self._bytes

    def within(self, q: np.ndarray) -> bool:
        """Whether q satisfies every limit exactly (bounded and wrapped coordinates)."""
        x = q.tolist()
        for i, lo, hi in self._checks:  # noqa: SIM110 - a loop, no generator: this runs twice per solve
            if not lo <= x[i] <= hi:
                return False
        return True

    def outside_box(self, q: np.ndarray) -> bool:
        """Whether a bounded coordinate of q is outside its bounds."""
        x = q.tolist()
        for i, lo, hi in self._box:  # noqa: SIM110 - a loop, no generator: this runs at every trial step
            if not lo <= x[i] <= hi:
                return True
        return False

    def step_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (nv,) of a step δ from q: lower − q ≤ δ ≤ upper − q on the bounded coordinates, ∓inf on
        the others."""
        dlo, dhi = np.full(self.nv, -math.inf), np.full(self.nv, math.inf)
        x = q[self.bq_array]
        dlo[self.bv_array] = self.lo_b_array - x
        dhi[self.bv_array] = self.hi_b_array - x
        return dlo, dhi

    def clip(self, q: np.ndarray) -> None:
        """The bounded coordinates of q clipped into their bounds (in place): exact, whatever the rounding."""
        q[self.bq_array] = np.minimum(np.maximum(q[self.bq_array], self.lo_b_array), self.hi_b_array)

    def wrap_into_box(self, q: np.ndarray) -> bool:
        """Every bounded coordinate of q outside its range moved by ∓2π when it is revolute and that lands
        inside (same angle modulo 2π, so the same placement); in place, and only if every violation is so
        repaired."""
        x = q.tolist()
        moves = []
        for i, rev, lo, hi in zip(self.bq, self.revolute, self.lo_b, self.hi_b, strict=True):
            a = x[i]
            if a < lo or a > hi:
                b = a - _TWO_PI if a > hi else a + _TWO_PI
                if not rev or b < lo or b > hi:
                    return False
                moves.append((i, b))
        for i, b in moves:
            q[i] = b
        return True

    def wrap(self, q: np.ndarray) -> None:
        """The wrapped revolute coordinates of q brought into [lower, upper] by multiples of 2π (in place)."""
        if not self.wq:
            return
        x = q[self.wq_array]
        lo, hi = self.lo_w_array, self.hi_w_array
        if ((x < lo) | (x > hi)).any():
            x = np.where(x > hi, x - _TWO_PI * np.ceil((x - hi) / _TWO_PI), x)
            x = np.where(x < lo, x + _TWO_PI * np.ceil((lo - x) / _TWO_PI), x)
            q[self.wq_array] = np.minimum(np.maximum(x, lo), hi)  # a range of 2π − ε: the clip moves ≤ ε

    def project(self, q: np.ndarray) -> np.ndarray:
        """q itself when it is within the limits, else a copy brought inside: wrapped joints and bounded
        revolute ones moved by multiples of 2π into their range when that is possible (same placement), the
        other bounded coordinates clipped."""
        if self.within(q):
            return q
        q = q.copy()
        for i, rev, lo, hi in zip(self.bq, self.revolute, self.lo_b, self.hi_b, strict=True):
            x = float(q[i])
            if x < lo or x > hi:
                if rev:
                    y = (
                        x + _TWO_PI * math.ceil((lo - x) / _TWO_PI)
                        if x < lo
                        else x - _TWO_PI * math.ceil((x - hi) / _TWO_PI)
                    )
                    x = y if lo <= y <= hi else x
                q[i] = min(max(x, lo), hi)
        self.wrap(q)
        return q


#: id(robot) → (a weak reference to the robot, its limits): a plain dict, looked up at every solve
_LIMITS: dict[int, tuple[weakref.ref[Robot], JointLimits]] = {}


def joint_limits(robot: Robot) -> JointLimits:
    """The :class:`JointLimits` of ``robot``, made once and remade when its model's limits change."""
    entry = _LIMITS.get(id(robot))
    if entry is not None and entry[0]() is robot and entry[1].is_current(robot.model):
        return entry[1]
    key = id(robot)
    limits = JointLimits(robot.model)
    _LIMITS[key] = (weakref.ref(robot, lambda _: _LIMITS.pop(key, None)), limits)
    return limits
