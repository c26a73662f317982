"""Trajectory tracking by closed-loop inverse kinematics (§4.2): desired motions on SE(3) and the tracking loop.

A desired motion is a pose M*(t) ∈ SE(3) with its twist ν*(t) expressed in the LOCAL axes of the desired
frame, [linear [m/s]; angular [rad/s]]: (M*)⁻¹ Ṁ* = ν*^ (the same convention as the LOCAL frame Jacobian, so
that ν* and ν = J(q) q̇ are comparable). Two families are provided:

- :func:`straight_line` from M0 to M1 in ``duration`` [s] with a quintic or constant time scaling s(t), along
  the decoupled path (the origin on the segment [p0, p1], the rotation on the SO(3) geodesic) or along the
  SE(3) geodesic M0 exp(s log(M0⁻¹M1)), a screw motion whose origin follows a helix.
- :func:`circle` the origin on a circle at constant speed, the orientation fixed or turning with the tangent.

Both give ``pose(t)``, ``velocity(t)`` ``(6,)`` and ``acceleration(t)`` ``(6,)`` (= dν*/dt, the LOCAL spatial
acceleration). Any object with ``duration``, ``pose(t)`` and ``velocity(t)`` (:class:`SE3Trajectory`) can be
tracked.

The tracking law (§4.2, corrected). With the error e = log6(D), D = M*(t)⁻¹ M(q) (LOCAL axes, [lin; ang]):

    Ḋ = −ν*^ D + D ν^  = D (ν − Ad(D⁻¹) ν*)^          (ν = J(q) q̇, J the LOCAL frame Jacobian)
    ė = Jlog6(D) (ν − Ad(M⁻¹M*) ν*)                     (exact; Jlog6 is the right Jacobian of log6)

The notes write ė = J q̇ − v*, which is the first-order term of this expression (D ≈ I: Jlog6 ≈ I, Ad ≈ I).
Imposing the profile ė = −λ e (eq. 4.2.1) gives the least-squares problem

    min ‖J_e q̇ − b‖² + μ ‖q̇‖²,   J_e = Jlog6(D) J(q),   b = Jlog6(D) Ad(D⁻¹) ν* − λ e,

solved by damped least squares (SVD; μ = ``damping``, safe at rank-deficient J_e). When J has full row rank
this is J q̇ = Ad(D⁻¹) ν* − λ e, because Jlog6(e) e = e: for a fixed target (ν* = 0) the first-order law of the
notes is then exact too, and the two laws differ by Jlog6(D)(I − Ad(D⁻¹)) ν* = O(‖e‖ ‖ν*‖) on a moving target.
(Note the sign: the notes print b = v* + λ(M ⊖ M*), with which the error grows as e^{λt}; it is −λe.)

The step is explicit Euler on the manifold, q_{k+1} = q_k ⊕ q̇_k Δt (``pin.integrate``), so the discrete error
obeys e_{k+1} = (1 − λΔt) e_k + O(Δt²): an initial error decays at the rate −ln(1 − λΔt)/Δt ≈ λ, and while
tracking the error stays ≈ ‖a*‖Δt/(2λ) (a* the desired acceleration: it decreases linearly with Δt).

Joint limits: a box QP, not a clamp. For joints with nq = nv and finite limits (and, with ``velocity_limit``,
for every coordinate), when the damped least-squares q̇ leaves the box lower − q ≤ q̇ Δt ≤ upper − q,
|q̇ᵢ| ≤ v̄ᵢ, the same least-squares problem is solved over the box (ProxSuite), so the other joints keep
tracking as well as they can; the result is then clipped into the box to remove the QP's residual (≤ 1e-10),
and the limited coordinates of q_{k+1} into their range (q + q̇Δt can land one rounding error beyond it).
Continuous joints and free-flyers have no position limits.

Pinocchio 4.1's ``Jlog6`` loses digits for rotation residuals of 1e-4–1e-2 rad (absolute error ~1e-7 near
3e-4 rad); in this law that perturbs q̇ by ~1e-7 relative, far below the discretisation error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from robokit._validate import _as_float_array, configuration, rotation, scalar, se3, vector
from robokit.errors import DimensionError, InvalidArgument, InvalidConfiguration

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "INTERPOLATIONS",
    "LAWS",
    "PROFILES",
    "SINGULAR_SIGMA",
    "Circle",
    "SE3Trajectory",
    "StraightLine",
    "TrackingResult",
    "circle",
    "straight_line",
    "track",
]

#: Time scalings s(τ), τ = t / duration, of :func:`straight_line`.
PROFILES = ("quintic", "constant")
#: Paths of :func:`straight_line`: position on the segment and rotation on the SO(3) geodesic, or the
#: SE(3) geodesic (screw motion).
INTERPOLATIONS = ("decoupled", "screw")
#: Tracking laws of :func:`track`: the exact error dynamics, or the notes' first-order ė ≈ J q̇ − ν*.
LAWS = ("exact", "first_order")

#: Bound used for the unlimited coordinates in the box QP (ProxSuite wants finite bounds).
_UNBOUNDED = 1e20
_EPS_QP = 1e-10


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
        if self.profile not in PROFILES:
            raise InvalidArgument(f"profile: expected one of {PROFILES}, received {self.profile!r}")
        if self.interpolation not in INTERPOLATIONS:
            raise InvalidArgument(
                f"interpolation: expected one of {INTERPOLATIONS}, received {self.interpolation!r}"
            )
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
    M0: Any, M1: Any, duration: float, *, profile: str = "quintic", interpolation: str = "decoupled"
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
        if not isinstance(self.follow_tangent, (bool, np.bool_)):
            raise InvalidArgument(f"follow_tangent: expected a bool, received {self.follow_tangent!r}")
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


# -------------------------------------------------------------------------------------------------------------
# Tracking
# -------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrackingResult:
    """The closed-loop IK motion sampled every ``dt``: ``t[k] = k·dt``, ``q[k]`` the configuration at t[k] and
    ``v[k]`` the joint velocity q̇ applied on [t[k], t[k+1]) (the last row: the law at the final state).

    Errors are those of q[k] against M*(t[k]): ``error`` e = log6(M*⁻¹ M(q)) [lin [m]; ang [rad]] in the
    frame's axes, ``position_error`` ‖p − p*‖ [m], ``rotation_error`` ‖log3(R*ᵀ R)‖ [rad]. ``at_limit[k, i]``
    is True when coordinate i of the step k was held at a bound of the box (position or velocity limit); ``sigma_min[k]`` is the smallest
    singular value of J_e (6 × nv; 0 if nv < 6). ``success``: after ``settling_time`` [s] every sample has its
    errors within the tolerances; ``reason`` says the measured maxima or what broke the tracking.
    ``viewer.animate(result.q, dt=result.dt)`` plays it. Arrays are read-only.
    """

    t: np.ndarray  #: (T,) [s]
    q: np.ndarray  #: (T, nq)
    v: np.ndarray  #: (T, nv)
    error: np.ndarray  #: (T, 6)
    position_error: np.ndarray  #: (T,) [m]
    rotation_error: np.ndarray  #: (T,) [rad]
    position: np.ndarray  #: (T, 3) frame origin [m], world
    target_position: np.ndarray  #: (T, 3) desired origin [m], world
    at_limit: np.ndarray  #: (T, nv) bool
    sigma_min: np.ndarray  #: (T,)
    dt: float
    settling_time: float
    success: bool
    reason: str

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """t[-1] − t[0] [s]."""
        return float(self.t[-1] - self.t[0])


def _limit_indices(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """(velocity indices, configuration indices) of the coordinates with finite position limits (joints with
    nq = nv, for which q ⊕ δ = q + δ)."""
    iv, iq = [], []
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for joint in model.joints[1:]:
        if joint.nq != joint.nv:
            continue
        for k in range(joint.nq):
            j = joint.idx_q + k
            if abs(lo[j]) < 1e300 and abs(hi[j]) < 1e300 and lo[j] <= hi[j]:
                iv.append(joint.idx_v + k)
                iq.append(j)
    return np.array(iv, dtype=int), np.array(iq, dtype=int)


class _Stepper:
    """The least-squares step min ‖A x − b‖² + μ‖x‖² over x = q̇ in the box of the joint position limits
    (lower − q ≤ x Δt ≤ upper − q) and of the velocity bounds |xᵢ| ≤ v̄ᵢ (``speed``, inf where none)."""

    def __init__(self, robot: Robot, damping: float, speed: np.ndarray | None = None) -> None:
        model = robot.model
        self.nv = model.nv
        self.damping = damping
        self.iv, self.iq = _limit_indices(model)
        self.lower = model.lowerPositionLimit[self.iq]
        self.upper = model.upperPositionLimit[self.iq]
        self.speed = np.full(self.nv, np.inf) if speed is None else speed
        self.bounded = self.iv.size > 0 or bool(np.isfinite(self.speed).any())
        self.names = [""] * model.nv
        for joint, name in zip(model.joints[1:], model.names[1:], strict=True):
            for k in range(joint.nv):
                self.names[joint.idx_v + k] = name if joint.nv == 1 else f"{name}[{k}]"

    def unconstrained(self, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
        """Damped least squares by SVD: x = V diag(σ/(σ² + μ)) Uᵀ b (pseudo-inverse with a cut-off if μ = 0);
        and σ_min of A (0 when A has fewer columns than rows)."""
        U, S, Vt = np.linalg.svd(A, full_matrices=False)
        if self.damping > 0.0:
            inv = S / (S * S + self.damping)
        else:
            cut = S.max(initial=0.0) * max(A.shape) * np.finfo(float).eps
            inv = np.divide(1.0, S, out=np.zeros_like(S), where=cut < S)
        sigma = float(S[-1]) if A.shape[1] >= A.shape[0] and S.size else 0.0
        return Vt.T @ (inv * (U.T @ b)), sigma

    def within_limits(self, q: np.ndarray) -> np.ndarray:
        """``q`` ``(nq,)`` with its position-limited coordinates clipped into [lower, upper], in place: the step
        q + Δt q̇ of a joint sent to its bound can land one rounding error beyond it."""
        q[self.iq] = np.clip(q[self.iq], self.lower, self.upper)
        return q

    def position_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on the step δ at the position-limited coordinates ``iv``: lower − q ≤ δ ≤ upper − q."""
        qi = q[self.iq]
        return self.lower - qi, self.upper - qi

    def box(self, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(l, u) ``(nv,)`` with l ≤ q̇ ≤ u (±inf where unbounded); 0 always inside (a joint beyond a limit by
        rounding is held, never pushed)."""
        lo, hi = -self.speed.copy(), self.speed.copy()
        if self.iv.size:
            dlo, dhi = self.position_bounds(q)
            lo[self.iv] = np.maximum(lo[self.iv], np.minimum(dlo, 0.0) / dt)
            hi[self.iv] = np.minimum(hi[self.iv], np.maximum(dhi, 0.0) / dt)
        return lo, hi

    def step(
        self, A: np.ndarray, b: np.ndarray, q: np.ndarray, dt: float
    ) -> tuple[np.ndarray, float, np.ndarray | None]:
        """(q̇, σ_min, coordinates held at a bound, or None): the unconstrained solution if it lies in the box,
        otherwise the box QP's (ProxSuite), clipped into the box."""
        x, sigma = self.unconstrained(A, b)
        if not self.bounded:
            return x, sigma, None
        lo, hi = self.box(q, dt)
        if np.all((x >= lo) & (x <= hi)):
            return x, sigma, None
        H = A.T @ A + self.damping * np.eye(self.nv)
        l_box = np.where(np.isfinite(lo), lo, -_UNBOUNDED)
        u_box = np.where(np.isfinite(hi), hi, _UNBOUNDED)
        res = proxqp.dense.solve(H, -A.T @ b, l_box=l_box, u_box=u_box, eps_abs=_EPS_QP, max_iter=10_000)
        if res.info.status in (proxqp.PROXQP_SOLVED, proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE):
            x = np.array(res.x)
        # else: keep the unconstrained x, clipped below (a QP over a box is always feasible: rare)
        x = np.clip(x, lo, hi)
        scale = 1e-9 * np.maximum(1.0, np.abs(x))
        return x, sigma, (np.abs(x - lo) <= scale) | (np.abs(x - hi) <= scale)


def _law(
    law: str, D: pin.SE3, J: np.ndarray, nu_d: np.ndarray, e: np.ndarray, gain: float, feedforward: bool
) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) of A q̇ = b: exact  Jlog6(D) J q̇ = Jlog6(D) Ad(D⁻¹) ν* − λe;  first order  J q̇ = ν* − λe."""
    if law == "exact":
        Jl = pin.Jlog6(D)
        A = Jl @ J
        b = -gain * e
        if feedforward:
            b = b + Jl @ D.actInv(pin.Motion(nu_d)).vector
        return A, b
    return J, (nu_d - gain * e) if feedforward else -gain * e


def _reach(
    robot: Robot, fid: int, target: pin.SE3, q: np.ndarray, stepper: _Stepper
) -> tuple[np.ndarray, float]:
    """Damped Gauss–Newton from ``q`` to ``target`` within the limits (steps of at most 0.5 in norm); returns
    (q, ‖e‖) after convergence to 1e-10 or 200 iterations."""
    model, data = robot.model, robot.data
    norm = math.inf
    for _ in range(200):
        pin.computeJointJacobians(model, data, q)
        D = target.actInv(pin.updateFramePlacement(model, data, fid))
        e = pin.log6(D).vector
        norm = float(np.linalg.norm(e))
        if norm < 1e-10:
            break
        A = pin.Jlog6(D) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL)
        x, _, _ = stepper.step(A, -e, q, 1.0)
        n = float(np.linalg.norm(x))
        if n > 0.5:
            x, _, _ = stepper.step(A, -e * (0.5 / n), q, 1.0)
        q = stepper.within_limits(pin.integrate(model, q, x))
    return q, norm


def _checked_trajectory(trajectory: Any) -> SE3Trajectory:
    if not isinstance(trajectory, SE3Trajectory):
        raise InvalidArgument(
            "trajectory: expected an object with duration, pose(t) -> pin.SE3 and velocity(t) -> (6,) "
            f"(robokit.ik.tracking.straight_line / circle), received {type(trajectory).__name__}"
        )
    return trajectory


def _speed_bounds(robot: Robot, velocity_limit: Any) -> np.ndarray | None:
    """The bounds v̄ ``(nv,)`` (inf where none) of ``velocity_limit``, or None."""
    if velocity_limit is None:
        return None
    if isinstance(velocity_limit, str):
        if velocity_limit != "model":
            raise InvalidArgument(
                f"velocity_limit: expected None, 'model', a number or (nv,) values, received {velocity_limit!r}"
            )
        v = np.array(robot.model.velocityLimit, dtype=float)
        return np.where((v > 0.0) & (v < 1e300), v, np.inf)
    if np.ndim(velocity_limit) == 0:
        return np.full(robot.nv, scalar(velocity_limit, "velocity_limit", positive=True))
    v = np.array(_as_float_array(velocity_limit, "velocity_limit"))  # +inf allowed: no bound there
    if v.shape != (robot.nv,):
        raise DimensionError("velocity_limit", (robot.nv,), v.shape)
    if np.isnan(v).any():
        vector(v, robot.nv, "velocity_limit")  # NonFiniteInput with the indices
    if not np.all(v > 0.0):
        raise InvalidArgument(f"velocity_limit: expected values > 0, received {v}")
    return v


def track(
    robot: Robot,
    trajectory: SE3Trajectory,
    frame: str | int,
    *,
    gain: float,
    dt: float,
    q0: Any = None,
    duration: float | None = None,
    damping: float = 1e-6,
    feedforward: bool = True,
    law: str = "exact",
    position_tolerance: float = 1e-4,
    rotation_tolerance: float = 1e-3,
    settling_time: float | None = None,
    velocity_limit: Any = None,
) -> TrackingResult:
    """Track M*(t) with the frame ``frame`` by closed-loop inverse kinematics (§4.2, corrected; see the module).

    At each t_k = k Δt: e = log6(M*(t_k)⁻¹ M(q_k)); q̇_k solves J_e q̇ = Jlog6(D) Ad(D⁻¹) ν*(t_k) − λ e by damped
    least squares (a box QP when a joint position or velocity limit binds); q_{k+1} = q_k ⊕ q̇_k Δt.

    Args:
        robot: the robot. trajectory: an :class:`SE3Trajectory` (:func:`straight_line`, :func:`circle`).
        frame: the tracking frame (name or index).
        gain: λ [1/s] > 0 of the profile ė = −λ e; λ Δt < 2 (the discrete loop e_{k+1} = (1 − λΔt) e_k).
        dt: Δt [s] > 0. duration: [s] ≥ 0 tracked (default ``trajectory.duration``); ⌊duration/Δt⌋ + 1 samples.
        q0: start configuration ``(nq,)`` within the limits. Default: the configuration that puts the frame at
            M*(0), found by damped Gauss–Newton from ``robot.q0`` with the same limited step (no initial error
            when M*(0) is reachable).
        damping: μ ≥ 0 of the damped least squares (units of J_e²; 0: pseudo-inverse with a rank cut-off).
        feedforward: include ν* (False: pure feedback q̇ = J_e⁺(−λe), which lags by ≈ ‖ν*‖/λ).
        law: ``"exact"`` (default) or ``"first_order"`` (the notes' ė ≈ J q̇ − ν*, sign corrected:
            J q̇ = ν* − λ e).
        position_tolerance [m], rotation_tolerance [rad]: > 0, the bounds for ``success``.
        settling_time: [s] ≥ 0, samples before it are not judged. Default: the time the profile ė = −λe takes to
            bring the initial errors within the tolerances, plus 1/λ (0 when they start within).
        velocity_limit: bounds |q̇ᵢ| ≤ v̄ᵢ [rad/s or m/s] added to the box: ``None`` (default, none), ``"model"``
            (``model.velocityLimit``, where finite), a number > 0 for every coordinate, or ``(nv,)`` values > 0
            (``inf`` for no bound, e.g. on a free-flyer's coordinates).
            Without it, damped least squares near a singular configuration may ask for hundreds of rad/s.

    Returns:
        the :class:`TrackingResult`. A singular configuration or a limit that blocks the motion makes the error
        grow: ``success=False`` with the reason (time, error, limited joints, σ_min(J_e)). Never raises for it.

    Raises:
        InvalidArgument: not a robot or a trajectory, bad gain/dt/duration/damping/law/tolerances/velocity
        limit, λΔt ≥ 2.
        FrameNotFound: unknown frame. DimensionError, NonFiniteInput, InvalidConfiguration: bad q0, q0 outside
        the limits, or a trajectory returning a bad pose or velocity.
    """
    from robokit.robot import Robot  # deferred: robokit.robot is imported by robokit/__init__

    if not isinstance(robot, Robot):
        raise InvalidArgument(f"robot: expected a robokit.Robot, received {type(robot).__name__}")
    traj = _checked_trajectory(trajectory)
    fid = robot.frame_id(frame)
    lam = scalar(gain, "gain", positive=True)
    h = scalar(dt, "dt", positive=True)
    if lam * h >= 2.0:
        raise InvalidArgument(
            f"gain·dt = {lam * h:g}: expected < 2 (the discrete error e_(k+1) = (1 − λΔt) e_k diverges "
            "otherwise; ≤ 1 avoids oscillations)"
        )
    span = scalar(traj.duration if duration is None else duration, "duration", nonnegative=True)
    mu = scalar(damping, "damping", nonnegative=True)
    if law not in LAWS:
        raise InvalidArgument(f"law: expected one of {LAWS}, received {law!r}")
    if not isinstance(feedforward, (bool, np.bool_)):
        raise InvalidArgument(f"feedforward: expected a bool, received {feedforward!r}")
    tol_p = scalar(position_tolerance, "position_tolerance", positive=True)
    tol_r = scalar(rotation_tolerance, "rotation_tolerance", positive=True)
    settle = None if settling_time is None else scalar(settling_time, "settling_time", nonnegative=True)

    speed = _speed_bounds(robot, velocity_limit)

    model, data = robot.model, robot.data
    stepper = _Stepper(robot, mu, speed)
    note = ""
    if q0 is None:
        q, residual = _reach(
            robot, fid, se3(traj.pose(0.0), "trajectory.pose(0)"), robot.q0.copy(), _Stepper(robot, mu)
        )
        if residual > 1e-8:
            note = f"; M*(0) not reached from robot.q0 (‖e‖ = {residual:.3g})"
    else:
        q = configuration(robot, q0, "q0").copy()
        lo, hi = stepper.position_bounds(q)
        bad = np.flatnonzero((lo > 1e-9) | (hi < -1e-9))
        if bad.size:
            names = [stepper.names[stepper.iv[i]] for i in bad]
            raise InvalidConfiguration(f"q0: outside the joint limits at {', '.join(names)}")

    n = math.floor(span / h + 1e-9)
    T = n + 1
    qs = np.empty((T, model.nq))
    vs = np.empty((T, model.nv))
    errors = np.empty((T, 6))
    pos = np.empty((T, 3))
    target_pos = np.empty((T, 3))
    at_limit = np.zeros((T, model.nv), dtype=bool)
    sigmas = np.empty(T)
    normalize = robot.has_normalized_joints
    for k in range(T):
        t = k * h
        Md = se3(traj.pose(t), f"trajectory.pose({t:.6g})")
        nu_d = vector(traj.velocity(t), 6, f"trajectory.velocity({t:.6g})")
        pin.computeJointJacobians(model, data, q)
        M = pin.updateFramePlacement(model, data, fid)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL)
        D = Md.actInv(M)
        e = pin.log6(D).vector
        qs[k], errors[k] = q, e
        pos[k], target_pos[k] = M.translation, Md.translation
        A, b = _law(law, D, J, nu_d, e, lam, bool(feedforward))
        x, sigmas[k], active = stepper.step(A, b, q, h)
        vs[k] = x
        if active is not None:
            at_limit[k] = active
        if k < n:
            q = stepper.within_limits(pin.integrate(model, q, x * h))
            if normalize:
                q = pin.normalize(model, q)

    position_error = np.linalg.norm(pos - target_pos, axis=1)
    rotation_error = np.linalg.norm(errors[:, 3:], axis=1)
    if settle is None:
        decades = max(
            0.0,
            math.log(max(position_error[0] / tol_p, 1e-300)),
            math.log(max(rotation_error[0] / tol_r, 1e-300)),
        )
        settle = 0.0 if decades == 0.0 else (decades + 1.0) / lam
    success, reason = _verdict(
        np.arange(T) * h,
        position_error,
        rotation_error,
        at_limit,
        sigmas,
        settle,
        tol_p,
        tol_r,
        stepper.names,
        lam,
        h,
    )
    t_arr = np.arange(T) * h
    for arr in (t_arr, qs, vs, errors, position_error, rotation_error, pos, target_pos, at_limit, sigmas):
        arr.flags.writeable = False
    return TrackingResult(
        t=t_arr,
        q=qs,
        v=vs,
        error=errors,
        position_error=position_error,
        rotation_error=rotation_error,
        position=pos,
        target_position=target_pos,
        at_limit=at_limit,
        sigma_min=sigmas,
        dt=h,
        settling_time=settle,
        success=success,
        reason=reason + note,
    )


#: σ_min(J_e) below which :func:`track` blames a singular configuration for a tracking failure.
SINGULAR_SIGMA = 1e-2


def _verdict(
    t: np.ndarray,
    position_error: np.ndarray,
    rotation_error: np.ndarray,
    at_limit: np.ndarray,
    sigmas: np.ndarray,
    settle: float,
    tol_p: float,
    tol_r: float,
    names: list[str],
    lam: float,
    h: float,
) -> tuple[bool, str]:
    """(success, reason): every judged sample within the tolerances; else the first sample that is not and
    the worst one, each with its likely cause over the 1/λ before it (limited joints, small σ_min(J_e))."""
    judged = np.flatnonzero(t >= settle - 1e-12)
    if judged.size == 0:
        return False, f"nothing to judge: the settling time {settle:.3g} s exceeds the duration {t[-1]:.3g} s"
    pe, re = position_error[judged], rotation_error[judged]
    measured = (
        f"max position error {pe.max():.3g} m, rotation error {re.max():.3g} rad after t = {settle:.3g} s"
    )
    bad = np.flatnonzero((pe > tol_p) | (re > tol_r))
    if bad.size == 0:
        return True, f"tracked: {measured}"
    span = max(1, round(1.0 / (lam * h)))

    def cause(k: int) -> str:
        window = slice(max(0, k - span), k + 1)
        causes = []
        limited = np.flatnonzero(at_limit[window].any(axis=0))
        if limited.size:
            causes.append(f"joint limit reached by {', '.join(names[i] for i in limited)}")
        sig = float(sigmas[window].min())
        if sig < SINGULAR_SIGMA:
            causes.append(f"near a singular configuration (σ_min(J_e) = {sig:.2g})")
        return "; ".join(causes) or "the motion is too fast for this gain and step (error O(Δt/λ))"

    first = int(judged[bad[0]])
    worst = int(judged[np.argmax(np.maximum(pe / tol_p, re / tol_r))])
    reason = (
        f"error beyond the tolerances ({tol_p:g} m, {tol_r:g} rad) from t = {t[first]:.4g} s "
        f"({position_error[first]:.3g} m, {rotation_error[first]:.3g} rad): {cause(first)}"
    )
    if worst != first:
        reason += (
            f"; worst at t = {t[worst]:.4g} s ({position_error[worst]:.3g} m, {rotation_error[worst]:.3g} rad): "
            f"{cause(worst)}"
        )
    return False, f"{reason}; {measured}"
