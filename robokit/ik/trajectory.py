"""Desired motions on SE(3) for trajectory tracking (§4.2): straight lines, circles, their time scalings.

A desired motion is a pose M*(t) ∈ SE(3) with its twist ν*(t) expressed in the LOCAL axes of the desired
frame, [linear [m/s]; angular [rad/s]]: (M*)⁻¹ Ṁ* = ν*^ (the same convention as the LOCAL frame Jacobian, so
that ν* and ν = J(q) q̇ are comparable). Two families are provided:

- :func:`straight_line` from M0 to M1 in ``duration`` [s] with a quintic or constant time scaling s(t), along
  the decoupled path (the origin on the segment [p0, p1], the rotation on the SO(3) geodesic) or along the
  SE(3) geodesic M0 exp(s log(M0⁻¹M1)), a screw motion whose origin follows a helix.
- :func:`circle` the origin on a circle at constant speed, the orientation fixed or turning with the tangent.

Both give ``pose(t)``, ``velocity(t)`` ``(6,)`` and ``acceleration(t)`` ``(6,)`` (= dν*/dt, the LOCAL spatial
acceleration). Any object with ``duration``, ``pose(t)`` and ``velocity(t)`` (:class:`SE3Trajectory`) can be
tracked by :func:`robokit.ik.track`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from robokit._validate import choice, flag, rotation, scalar, se3, vector
from robokit.errors import InvalidArgument

__all__ = [
    "INTERPOLATIONS",
    "PROFILES",
    "Circle",
    "SE3Trajectory",
    "StraightLine",
    "circle",
    "straight_line",
]

#: Time scalings s(τ), τ = t / duration, of :func:`straight_line`.
PROFILES = ("quintic", "constant")
#: Paths of :func:`straight_line`: position on the segment and rotation on the SO(3) geodesic, or the
#: SE(3) geodesic (screw motion).
INTERPOLATIONS = ("decoupled", "screw")


@runtime_checkable
class SE3Trajectory(Protocol):
    """What :func:`track` needs from a desired motion: ``duration`` [s], ``pose(t) -> pin.SE3`` (the desired
    placement ⁰M*(t)) and ``velocity(t) -> (6,)`` (ν*(t) in the LOCAL axes of the desired frame,
    [linear [m/s]; angular [rad/s]], such that (M*)⁻¹ Ṁ* = ν*^)."""

    @property
    def duration(self) -> float: ...

    def pose(self, t: float) -> pin.SE3: ...

    def velocity(self, t: float) -> np.ndarray: ...


# -------------------------------------------------------------------------------------------------------------
# Time scalings
# -------------------------------------------------------------------------------------------------------------


def _scaling(profile: str, t: float, duration: float) -> tuple[float, float, float]:
    """(s, ṡ [1/s], s̈ [1/s²]) at ``t`` [s]: at rest at s = 0 before 0 and at s = 1 from ``duration`` on; the
    motion is on [0, duration) (the constant profile has ṡ = 1/duration at t = 0)."""
    if t < 0.0:
        return 0.0, 0.0, 0.0
    if t >= duration:
        return 1.0, 0.0, 0.0
    tau = t / duration
    if profile == "constant":
        return tau, 1.0 / duration, 0.0
    # quintic: s = 10τ³ − 15τ⁴ + 6τ⁵, zero velocity and acceleration at both ends
    s = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration**2
    return s, ds, dds


def _time(t: Any) -> float:
    return scalar(t, "t")


def _frozen(x: np.ndarray) -> np.ndarray:
    x = np.array(x, dtype=float)
    x.flags.writeable = False
    return x


# -------------------------------------------------------------------------------------------------------------
# Straight line
# -------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StraightLine:
    """From M0 to M1 in ``duration`` [s] (see :func:`straight_line`). ``M0``, ``M1`` are copies."""

    M0: pin.SE3
    M1: pin.SE3
    duration: float
    profile: str = "quintic"
    interpolation: str = "decoupled"
    #: screw: ξ = log6(M0⁻¹ M1) (6,); decoupled: [p1 − p0 (world); log3(R0ᵀ R1)] (6,)
    _xi: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "M0", se3(self.M0, "M0").copy())
        set_(self, "M1", se3(self.M1, "M1").copy())
        set_(self, "duration", scalar(self.duration, "duration", positive=True))
        set_(self, "profile", choice(self.profile, PROFILES, "profile"))
        set_(self, "interpolation", choice(self.interpolation, INTERPOLATIONS, "interpolation"))
        if self.interpolation == "screw":
            xi = pin.log6(self.M0.actInv(self.M1)).vector
        else:
            xi = np.concatenate(
                [
                    self.M1.translation - self.M0.translation,
                    pin.log3(self.M0.rotation.T @ self.M1.rotation),
                ]
            )
        set_(self, "_xi", _frozen(xi))

    def _at(self, s: float) -> pin.SE3:
        if self.interpolation == "screw":
            return self.M0 * pin.exp6(s * self._xi)
        R = self.M0.rotation @ pin.exp3(s * self._xi[3:])
        return pin.SE3(R, self.M0.translation + s * self._xi[:3])

    def pose(self, t: float) -> pin.SE3:
        """M*(t) = M0 exp6(s ξ) (screw) or (R0 exp3(s ω), p0 + s (p1 − p0)) (decoupled)."""
        s, _, _ = _scaling(self.profile, _time(t), self.duration)
        return self._at(s)

    def velocity(self, t: float) -> np.ndarray:
        """ν*(t) ``(6,)`` in the desired frame's axes: ṡ ξ (screw); ṡ [Rᵀ(p1 − p0); ω] (decoupled)."""
        s, ds, _ = _scaling(self.profile, _time(t), self.duration)
        if self.interpolation == "screw":
            return ds * self._xi
        R = self.M0.rotation @ pin.exp3(s * self._xi[3:])
        return ds * np.concatenate([R.T @ self._xi[:3], self._xi[3:]])

    def acceleration(self, t: float) -> np.ndarray:
        """dν*/dt ``(6,)``: s̈ ξ (screw); [s̈ Rᵀ Δp − ṡ² ω × (Rᵀ Δp); s̈ ω] (decoupled)."""
        s, ds, dds = _scaling(self.profile, _time(t), self.duration)
        if self.interpolation == "screw":
            return dds * self._xi
        w = self._xi[3:]
        local = (self.M0.rotation @ pin.exp3(s * w)).T @ self._xi[:3]
        return np.concatenate([dds * local - ds * ds * np.cross(w, local), dds * w])


def straight_line(
    M0: Any, M1: Any, *, duration: float, profile: str = "quintic", interpolation: str = "decoupled"
) -> StraightLine:
    """A motion from ``M0`` to ``M1`` (``pin.SE3`` or 4×4) in ``duration`` [s] > 0, at rest before 0 and after.

    The path parameter s(t) ∈ [0, 1] follows ``profile``: ``"quintic"`` s = 10τ³ − 15τ⁴ + 6τ⁵ (τ = t/duration;
    zero velocity and acceleration at both ends) or ``"constant"`` s = τ (constant speed; ν* jumps at 0 and at
    ``duration``). ``interpolation``:

    - ``"decoupled"`` (default): p(s) = p0 + s (p1 − p0), R(s) = R0 exp3(s log3(R0ᵀR1)): the origin moves on
      the straight segment, the rotation on the SO(3) geodesic (constant angular velocity in the frame's axes).
    - ``"screw"``: the SE(3) geodesic M(s) = M0 exp6(s log6(M0⁻¹M1)), constant ν* direction in the frame's
      axes. It is a screw motion: the origin follows a helix about the screw axis and is on a straight line
      only if the rotation is constant (ω = 0) or the origin lies on the screw axis.

    Raises:
        InvalidArgument: bad duration, profile or interpolation. NotARotation, DimensionError,
        InvalidConfiguration, NonFiniteInput: bad poses.
    """
    return StraightLine(M0, M1, duration, profile, interpolation)


# -------------------------------------------------------------------------------------------------------------
# Circle
# -------------------------------------------------------------------------------------------------------------


def _perpendicular(n: np.ndarray) -> np.ndarray:
    """A unit vector ⟂ n (n unit): n × the world axis least aligned with n."""
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(n)))] = 1.0
    u = np.cross(n, axis)
    return u / np.linalg.norm(u)


@dataclass(frozen=True)
class Circle:
    """The origin on a circle, counter-clockwise about ``normal`` (see :func:`circle`)."""

    center: np.ndarray  #: (3,) [m], world
    radius: float  #: [m]
    normal: np.ndarray  #: (3,) unit, world
    period: float  #: [s] per turn
    orientation: np.ndarray | None = None  #: R0 (3, 3), the orientation at t = 0
    follow_tangent: bool = False
    turns: float = 1.0
    start: np.ndarray | None = None  #: (3,) unit direction from the centre to the point at t = 0
    _w: np.ndarray = field(init=False, repr=False, compare=False)  # n × u

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "center", _frozen(vector(self.center, 3, "center")))
        set_(self, "radius", scalar(self.radius, "radius", positive=True))
        n = vector(self.normal, 3, "normal")
        norm = float(np.linalg.norm(n))
        if not norm > 1e-12:
            raise InvalidArgument(f"normal: expected a non-zero vector, received {n}")
        n = n / norm
        set_(self, "normal", _frozen(n))
        set_(self, "period", scalar(self.period, "period", positive=True))
        set_(self, "turns", scalar(self.turns, "turns", positive=True))
        set_(self, "follow_tangent", flag(self.follow_tangent, "follow_tangent"))
        if self.start is None:
            u = _perpendicular(n)
        else:
            s = vector(self.start, 3, "start")
            u = s - (s @ n) * n
            if not np.linalg.norm(u) > 1e-9 * max(1.0, float(np.linalg.norm(s))):
                raise InvalidArgument(f"start: expected a direction not parallel to the normal, received {s}")
            u = u / np.linalg.norm(u)
        set_(self, "start", _frozen(u))
        w = np.cross(n, u)
        set_(self, "_w", _frozen(w))
        if self.orientation is None:
            R0 = np.column_stack([u, w, n])  # x radial, y tangent, z normal
        else:
            R0 = rotation(self.orientation, "orientation")
        set_(self, "orientation", _frozen(R0))

    @property
    def duration(self) -> float:
        """turns × period [s]."""
        return self.turns * self.period

    @property
    def angular_speed(self) -> float:
        """ω₀ = 2π / period [rad/s]."""
        return 2.0 * math.pi / self.period

    def _phase(self, t: float) -> tuple[float, float]:
        """(θ [rad], θ̇ [rad/s]); at rest outside [0, duration)."""
        t = _time(t)
        w0 = self.angular_speed
        if t < 0.0:
            return 0.0, 0.0
        if t >= self.duration:
            return w0 * self.duration, 0.0
        return w0 * t, w0

    def _rotation(self, theta: float) -> np.ndarray:
        R0 = self.orientation
        assert R0 is not None  # set in __post_init__
        return pin.exp3(theta * self.normal) @ R0 if self.follow_tangent else R0

    def pose(self, t: float) -> pin.SE3:
        """p(t) = c + r (cos θ u + sin θ w), θ = 2π t / period; R(t) = R0 or exp3(θ n) R0."""
        theta, _ = self._phase(t)
        assert self.start is not None
        p = self.center + self.radius * (math.cos(theta) * self.start + math.sin(theta) * self._w)
        return pin.SE3(self._rotation(theta), p)

    def velocity(self, t: float) -> np.ndarray:
        """ν*(t) ``(6,)`` in the desired frame's axes: [Rᵀ ṗ; θ̇ R0ᵀ n (if following the tangent, else 0)]."""
        theta, dtheta = self._phase(t)
        assert self.start is not None and self.orientation is not None
        dp = self.radius * dtheta * (-math.sin(theta) * self.start + math.cos(theta) * self._w)
        R = self._rotation(theta)
        omega = dtheta * (self.orientation.T @ self.normal) if self.follow_tangent else np.zeros(3)
        return np.concatenate([R.T @ dp, omega])

    def acceleration(self, t: float) -> np.ndarray:
        """dν*/dt ``(6,)``: [Rᵀ p̈ − ω × (Rᵀ ṗ); 0], p̈ = −r θ̇² (cos θ u + sin θ w)."""
        theta, dtheta = self._phase(t)
        assert self.start is not None
        radial = math.cos(theta) * self.start + math.sin(theta) * self._w
        ddp = -self.radius * dtheta * dtheta * radial
        nu = self.velocity(t)
        R = self._rotation(theta)
        return np.concatenate([R.T @ ddp - np.cross(nu[3:], nu[:3]), np.zeros(3)])


def circle(
    center: Any,
    radius: float,
    normal: Any,
    *,
    period: float,
    orientation: Any = None,
    follow_tangent: bool = False,
    turns: float = 1.0,
    start: Any = None,
) -> Circle:
    """The frame origin on the circle of ``center`` ``(3,)`` [m] and ``radius`` [m] > 0 in the plane ⟂
    ``normal`` ``(3,)``, run counter-clockwise about ``normal`` at constant speed, one turn per ``period``
    [s] > 0, for ``turns`` > 0 turns (``duration`` = turns × period; at rest before 0 and after).

    ``start`` ``(3,)``: direction from the centre to the point at t = 0 (projected on the plane; default a
    fixed perpendicular of ``normal``). ``orientation``: the rotation R0 (3×3) at t = 0; default the circle's
    frame [radial, tangent, normal]. ``follow_tangent=False`` keeps R0; ``True`` turns it about ``normal``
    with the tangent, R(t) = exp3(θ(t) n) R0 (then R(t)ᵀ ṗ is constant: the frame sees the same velocity).

    Raises:
        InvalidArgument: non-positive radius, period or turns, zero normal, start parallel to the normal.
        NotARotation, DimensionError, NonFiniteInput: bad orientation or vectors.
    """
    return Circle(center, radius, normal, period, orientation, follow_tangent, turns, start)
