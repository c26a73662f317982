"""Time parameterisation of a planned path (§6.4, post-processing): trapezoidal rest-to-rest profiles.

A planner returns a geometric path: waypoints q_0, …, q_{k−1} joined by the geodesic segments
γ_i(s) = q_i ⊕ s·Δ_i, Δ_i = q_{i+1} ⊖ q_i (``pin.interpolate``, s ∈ [0, 1]), each certified collision-free by
the edge check (§6.4.3). :func:`time_parameterize` gives it a timing s_i(t) per segment:

- the motion stops at every waypoint (rest to rest), so the timed motion is *exactly* the certified path: every
  configuration it passes through lies on one of the checked segments;
- on segment i the velocity is v(t) = ṡ(t)·Δ_i and the acceleration a(t) = s̈(t)·Δ_i (the body velocity of the
  geodesic q_i·exp(sΔ_i) is ṡΔ_i for every joint, free-flyers included), so the box limits |v_k| ≤ v̄_k and
  |a_k| ≤ ā_k become ṡ ≤ ṡ̄ = min_k v̄_k/|Δ_ik| and |s̈| ≤ s̈̄ = min_k ā_k/|Δ_ik|, and all DoFs are synchronised
  by construction (they share s);
- the time-optimal rest-to-rest motion of s from 0 to 1 under those two bounds is the trapezoid (accelerate at
  s̈̄, cruise at ṡ̄, decelerate), or the triangle when ṡ̄² / s̈̄ > 1 (the cruise speed is never reached): the
  duration is T_i = 1/ṡ̄ + ṡ̄/s̈̄, or 2/√s̈̄ for the triangle.

Velocity limits default to ``model.velocityLimit`` (Pinocchio's "no limit" 1.8e308 counts as ∞); Pinocchio
models carry no acceleration limit, so ``acceleration_limits`` defaults to v̄ / :data:`ACCELERATION_TIME` (full
speed in half a second) and must be given for a DoF without a finite velocity limit.

Why not toppra or ruckig. A path made of straight segments has a corner at every interior waypoint, where the
path's tangent jumps: any parameterisation that keeps to the path must stop there, so the time-optimal
parameterisation of *this* path under box velocity and acceleration limits — what TOPP-RA [Pham, Pham 2018]
computes numerically on a grid — is, segment by segment, the closed-form trapezoid above; toppra would add a
dependency and a discretisation for the same answer, and it works on vector-space paths (not the quaternions of a
free-flyer or the unit complex numbers of an S¹ joint). Ruckig [Berscheid, Kröger 2021] plans jerk-limited
motions between states per DoF; with intermediate waypoints its community version does not keep the straight
segments between them, and a timed motion that leaves the certified segments is no longer certified
collision-free. Blending the corners (shorter times) needs the blend re-checked; it is left out.

:func:`check_trajectory` re-checks the timed motion for collision with raw Pinocchio at a stated resolution
(consecutive checked configurations at most ``resolution`` apart in the space's metric, so no joint moves more
than that between two checks); it is a re-check, not a certificate — the certificate is the planner's edge check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import DimensionError, InvalidArgument
from robokit.results import PlanResult, Sampled
from robokit.robot import Robot

__all__ = [
    "ACCELERATION_TIME",
    "DEFAULT_DT",
    "DEFAULT_RESOLUTION",
    "TimedPath",
    "TrajectoryCheck",
    "check_trajectory",
    "time_parameterize",
]

#: Default sampling period of :func:`time_parameterize` [s].
DEFAULT_DT = 0.01
#: Default resolution of :func:`check_trajectory` (the issue's 0.005 rad re-check), in the space's metric.
DEFAULT_RESOLUTION = 0.005
#: Without acceleration limits, ā = v̄ / ACCELERATION_TIME: each DoF reaches its top speed in this time [s].
ACCELERATION_TIME = 0.5
#: Pinocchio's "no limit" (``numeric_limits<double>::max()``) and anything above it counts as ∞.
_NO_LIMIT = 1e300


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class _Profile:
    """Per segment i: Δ_i (nv), start time, duration T_i, acceleration phase t_a, s̈ and peak ṡ."""

    delta: np.ndarray  # (m, nv)
    start: np.ndarray  # (m,) knot times t_i
    duration: np.ndarray  # (m,)
    t_acc: np.ndarray  # (m,)
    acc: np.ndarray  # (m,) s̈ during the ramps
    peak: np.ndarray  # (m,) ṡ at cruise (= acc·t_acc)


@dataclass(frozen=True, eq=False)
class TimedPath(Sampled):
    """A path timed with rest-to-rest trapezoidal profiles per segment (see the module docstring).

    Attributes:
        t: (T,) sample times [s], from 0 to the duration (the last sample exactly at the end).
        q: (T, nq) configurations; v: (T, nv) velocities; a: (T, nv) accelerations (Pinocchio's tangent
            convention: ṡΔ_i and s̈Δ_i); read-only. v and a are 0 at both ends (rest).
        dt: the sampling period [s].
        waypoints: (k, nq) the path's waypoints (consecutive duplicates removed); the motion stops at each.
        knots: (k,) the times at which the waypoints are reached.
        velocity_limits, acceleration_limits: (nv,) the limits used (∞ where none).

    :meth:`at` evaluates the motion at any time; :meth:`sample` resamples it at another period.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    dt: float
    waypoints: np.ndarray
    knots: np.ndarray
    velocity_limits: np.ndarray
    acceleration_limits: np.ndarray
    model: pin.Model = field(repr=False)
    _profile: _Profile = field(repr=False)

    @property
    def duration(self) -> float:
        """Time of the whole motion [s] (the last knot)."""
        return float(self.knots[-1])

    def at(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a) at time ``t`` ∈ [0, duration] [s] (clamped to it)."""
        time = _validate.scalar(t, "t")
        q, v, a = _evaluate(self.model, self.waypoints, self._profile, np.array([time]))
        return q[0], v[0], a[0]

    def sample(self, dt: Any) -> TimedPath:
        """The same motion sampled every ``dt`` [s] (> 0)."""
        step = _validate.scalar(dt, "dt", positive=True)
        return _sampled(
            self.model, self.waypoints, self._profile, step, self.velocity_limits, self.acceleration_limits
        )

    def segment_of(self, t: Any) -> tuple[int, float]:
        """(i, s): the segment [q_i, q_{i+1}] the motion is on at time ``t`` and the fraction s ∈ [0, 1]."""
        time = _validate.scalar(t, "t")
        i, s, _, _ = _phase(self._profile, np.array([time]))
        return int(i[0]), float(s[0])


@dataclass(frozen=True)
class TrajectoryCheck:
    """Outcome of :func:`check_trajectory`.

    Attributes:
        collision_free: no checked configuration is in collision.
        t: the time [s] of the first colliding configuration, or None.
        pair: the names of the first colliding pair of geometries there, or None.
        samples: how many configurations were checked.
        resolution: the largest distance (space metric) between two consecutive checked configurations.
    """

    collision_free: bool
    t: float | None
    pair: tuple[str, str] | None
    samples: int
    resolution: float


# -- the profile ------------------------------------------------------------------------------------------


def _phase(profile: _Profile, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Segment index, s, ṡ, s̈ at each time (clamped to [0, duration])."""
    end = profile.start[-1] + profile.duration[-1]
    times = np.clip(times, 0.0, end)
    i = np.clip(np.searchsorted(profile.start, times, side="right") - 1, 0, len(profile.start) - 1)
    tau = times - profile.start[i]
    T, ta, acc, peak = profile.duration[i], profile.t_acc[i], profile.acc[i], profile.peak[i]
    rising, falling = tau < ta, tau > T - ta
    back = np.maximum(T - tau, 0.0)
    s = np.where(
        rising,
        0.5 * acc * tau**2,
        np.where(falling, 1.0 - 0.5 * acc * back**2, 0.5 * acc * ta**2 + peak * (tau - ta)),
    )
    sd = np.where(rising, acc * tau, np.where(falling, acc * back, peak))
    sdd = np.where(rising, acc, np.where(falling, -acc, 0.0))
    return i, np.clip(s, 0.0, 1.0), sd, sdd


def _time_of(profile: _Profile, i: int, s: float) -> float:
    """The time at which segment i reaches the fraction s (the inverse of s_i(t))."""
    T, ta, acc, peak = (
        float(profile.duration[i]),
        float(profile.t_acc[i]),
        float(profile.acc[i]),
        float(profile.peak[i]),
    )
    s_ramp = 0.5 * acc * ta * ta
    if s <= s_ramp:
        tau = math.sqrt(2.0 * s / acc)
    elif s >= 1.0 - s_ramp:
        tau = T - math.sqrt(max(2.0 * (1.0 - s) / acc, 0.0))
    else:
        tau = ta + (s - s_ramp) / peak
    return float(profile.start[i]) + tau


def _evaluate(
    model: pin.Model, waypoints: np.ndarray, profile: _Profile, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    i, s, sd, sdd = _phase(profile, times)
    delta = profile.delta[i]
    integrate = pin.integrate
    q = np.empty((len(times), model.nq))
    for n in range(len(times)):
        q[n] = integrate(model, waypoints[i[n]], s[n] * delta[n])
    return q, sd[:, None] * delta, sdd[:, None] * delta


def _sampled(
    model: pin.Model,
    waypoints: np.ndarray,
    profile: _Profile,
    dt: float,
    vmax: np.ndarray,
    amax: np.ndarray,
) -> TimedPath:
    end = float(profile.start[-1] + profile.duration[-1])
    n = math.floor(end / dt + 1e-9)
    times = np.arange(n + 1) * dt
    if times[-1] < end - 1e-12:
        times = np.append(times, end)
    else:
        times[-1] = end
    q, v, a = _evaluate(model, waypoints, profile, times)
    if len(times) > 0:  # exact rest at both ends (the formulas give 0 up to rounding)
        v[0] = v[-1] = 0.0
        q[-1] = waypoints[-1]
    knots = np.append(profile.start, end)
    return TimedPath(
        t=_frozen(times),
        q=_frozen(q),
        v=_frozen(v),
        a=_frozen(a),
        dt=dt,
        waypoints=waypoints,
        knots=_frozen(knots),
        velocity_limits=vmax,
        acceleration_limits=amax,
        model=model,
        _profile=profile,
    )


# -- the public functions ---------------------------------------------------------------------------------


def _robot_of(space: Any) -> Robot:
    robot = getattr(space, "robot", space)
    if not isinstance(robot, Robot):
        raise InvalidArgument(
            f"space: expected a robokit.planning.ConfigurationSpace or a robokit Robot, received "
            f"{type(space).__name__}"
        )
    return robot


def _waypoints(robot: Robot, path: Any) -> np.ndarray:
    """The path as a (k, nq) array of valid configurations, k ≥ 1 (a PlanResult gives its path)."""
    if isinstance(path, PlanResult):
        if not path.success:
            raise InvalidArgument(f"path: the PlanResult is a failure ({path.reason!r}), it has no path")
        path = path.path
    P = np.asarray(path) if not isinstance(path, np.ndarray) else path
    if P.ndim != 2 or P.shape[1] != robot.nq or P.shape[0] < 1:
        raise DimensionError("path (k ≥ 1 rows)", (-1, robot.nq), P.shape)
    P = _validate.matrix(P, P.shape, "path")
    for r in range(len(P)):
        _validate.configuration(robot, P[r], f"path[{r}]")
    return P


def _limits(x: Any, default: np.ndarray, nv: int, name: str) -> np.ndarray:
    if x is None:
        lim = np.array(default, dtype=float)
    else:
        lim = _validate.bound_vector(x, nv, name).copy()
        if np.any(lim <= 0.0):
            raise InvalidArgument(f"{name}: expected positive limits (∞ for none), received {lim}")
    lim[lim >= _NO_LIMIT] = np.inf
    return lim


def time_parameterize(
    space: Any,
    path: Any,
    *,
    velocity_limits: Any = None,
    acceleration_limits: Any = None,
    dt: float = DEFAULT_DT,
) -> TimedPath:
    """Time the path with rest-to-rest trapezoidal (or triangular) profiles per segment, all DoFs synchronised.

    Args:
        space: a :class:`~robokit.planning.space.ConfigurationSpace` (or the Robot itself).
        path: (k, nq) waypoints, or a successful :class:`~robokit.results.PlanResult`.
        velocity_limits: (nv,) v̄ > 0 [rad/s, m/s] (∞ for none); default ``model.velocityLimit``.
        acceleration_limits: (nv,) ā > 0; default v̄ / :data:`ACCELERATION_TIME`.
        dt: sampling period of the returned arrays [s] (> 0).

    Returns:
        A :class:`TimedPath`: the time-optimal motion along this path that stops at each waypoint, within the
        limits (see the module docstring for the formulas).

    Raises:
        DimensionError: a path not (k, nq), limits not (nv,). NonFiniteInput: NaN in them.
        InvalidArgument: non-positive limits or ``dt``; a DoF that moves with no finite acceleration limit.
        InvalidConfiguration: a waypoint that is not a configuration (a quaternion not unit).
    """
    robot = _robot_of(space)
    model = robot.model
    P = _waypoints(robot, path)
    step = _validate.scalar(dt, "dt", positive=True)
    vmax = _limits(velocity_limits, model.velocityLimit, robot.nv, "velocity_limits")
    amax = _limits(acceleration_limits, vmax / ACCELERATION_TIME, robot.nv, "acceleration_limits")
    deltas = [pin.difference(model, P[i], P[i + 1]) for i in range(len(P) - 1)]
    keep = [0] + [i + 1 for i, d in enumerate(deltas) if np.any(d != 0.0)]
    P = _frozen(P[keep])
    D = np.array([deltas[i - 1] for i in keep[1:]]).reshape(len(keep) - 1, robot.nv)
    m = len(D)
    durations, t_acc, acc, peak = (
        np.zeros(max(m, 1)),
        np.zeros(max(m, 1)),
        np.ones(max(m, 1)),
        np.zeros(max(m, 1)),
    )
    with np.errstate(divide="ignore"):
        for i in range(m):
            moving = np.abs(D[i]) > 0.0
            bad = moving & ~np.isfinite(amax)
            if np.any(bad):
                raise InvalidArgument(
                    f"acceleration_limits: DoF {np.flatnonzero(bad).tolist()} moves but has no finite "
                    "acceleration limit (nor a finite velocity limit to derive one from); "
                    "give acceleration_limits"
                )
            sd_max = float(np.min(vmax[moving] / np.abs(D[i][moving])))
            sdd_max = float(np.min(amax[moving] / np.abs(D[i][moving])))
            if sd_max * sd_max >= sdd_max:  # triangle: the cruise speed is not reached within s ∈ [0, 1]
                ta = 1.0 / math.sqrt(sdd_max)
                durations[i], t_acc[i], acc[i], peak[i] = 2.0 * ta, ta, sdd_max, sdd_max * ta
            else:
                ta = sd_max / sdd_max
                durations[i], t_acc[i], acc[i], peak[i] = 1.0 / sd_max + ta, ta, sdd_max, sd_max
    if m == 0:  # a single configuration: a motion of zero duration
        D = np.zeros((1, robot.nv))
    start = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
    profile = _Profile(
        delta=_frozen(D),
        start=_frozen(start),
        duration=_frozen(durations),
        t_acc=_frozen(t_acc),
        acc=_frozen(acc),
        peak=_frozen(peak),
    )
    if m == 0:
        P = _frozen(np.vstack([P[0], P[0]]))
    return _sampled(model, P, profile, step, _frozen(vmax), _frozen(amax))


def check_trajectory(
    space: Any, timed: TimedPath, *, resolution: float = DEFAULT_RESOLUTION
) -> TrajectoryCheck:
    """Re-check the timed motion for collision with raw ``pin.computeCollisions`` (no margin).

    On each segment the motion is evaluated (:meth:`TimedPath.at`'s formulas) at the times where it has
    covered n_i + 1 equally spaced fractions of the segment, n_i = ⌈d(q_i, q_{i+1}) / resolution⌉, so that two
    consecutive checked configurations are at most ``resolution`` apart in the space's metric (the weighted
    norm of q₁ ⊖ q₀; with unit weights no joint moves more than ``resolution`` between checks). This is the
    issue's re-check of a planned motion at a stated resolution; the certificate is the planner's edge check.

    Args:
        space: the ConfigurationSpace (its metric; its robot's collision model and pairs) or the Robot.
        timed: the :class:`TimedPath` of :func:`time_parameterize`.
        resolution: > 0, in the metric's units (default :data:`DEFAULT_RESOLUTION`).
    """
    robot = _robot_of(space)
    if not isinstance(timed, TimedPath):
        raise InvalidArgument(f"timed: expected a TimedPath, received {type(timed).__name__}")
    res = _validate.scalar(resolution, "resolution", positive=True)
    model, data = robot.model, robot.model.createData()
    cmodel = robot.collision_model
    cdata = cmodel.createData()  # fresh: zero margins whatever the space set on the robot's own data
    weights = getattr(space, "weights", None)
    w = np.ones(robot.nv) if weights is None else np.asarray(weights, dtype=float)
    profile, P = timed._profile, timed.waypoints
    samples = 0
    for i in range(len(profile.duration)):
        if profile.duration[i] == 0.0:
            continue
        n = max(1, math.ceil(float(np.linalg.norm(w * profile.delta[i])) / res))
        for j in range(n + 1) if i == 0 else range(1, n + 1):
            time = _time_of(profile, i, j / n)
            q, _, _ = _evaluate(model, P, profile, np.array([time]))
            samples += 1
            if pin.computeCollisions(model, data, cmodel, cdata, q[0], True):
                pair = None
                for k, result in enumerate(cdata.collisionResults):
                    if result.isCollision():
                        cp = cmodel.collisionPairs[k]
                        pair = (cmodel.geometryObjects[cp.first].name, cmodel.geometryObjects[cp.second].name)
                        break
                return TrajectoryCheck(False, time, pair, samples, res)
    if samples == 0:  # zero duration: the one configuration
        samples = 1
        if pin.computeCollisions(model, data, cmodel, cdata, P[0], True):
            return TrajectoryCheck(False, 0.0, None, samples, res)
    return TrajectoryCheck(True, None, None, samples, res)
