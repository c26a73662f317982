"""The configuration space C of a robot (§6.1): sampling, metric, geodesics and validity on the manifold.

C is a product of the joints' manifolds (§6.1.3): intervals for the bounded revolute and prismatic joints,
circles S¹ for the continuous joints (two coordinates cos θ, sin θ), SO(3) for spherical joints and SE(3) for
free-flyers (unit quaternions: "quaternions of dimension 4 represent SO(3)", §6.1.1), SE(2) for planar joints
(x, y, cos θ, sin θ). Every operation goes through Pinocchio's Lie-group operations on that product:

    q₂ ⊖ q₁ = pin.difference(model, q₁, q₂) ∈ T C (nv),   q ⊕ v = pin.integrate(model, q, v),
    γ(t) = q₁ ⊕ t (q₂ ⊖ q₁) = pin.interpolate(model, q₁, q₂, t)   (the geodesic: the short way round S¹, a
    screw motion of SE(3)),

and the metric of the planners is the weighted norm of the difference,

    d(q₁, q₂) = ‖W (q₂ ⊖ q₁)‖,   W = diag(weights)   ([rad] and [m] mixed unless the weights scale them),

which is symmetric (log(X⁻¹) = −log X) and along which γ has constant speed: d(q₁, γ(t)) = t d(q₁, q₂).

Raw and validated methods. Planners call the metric, the geodesics, the sampler and the validity test
thousands of times, so these are *raw*: they do not validate their arguments (pass float64 arrays of shape
(nq,) holding unit quaternions): :meth:`~ConfigurationSpace.distance`, :meth:`~ConfigurationSpace.distances`,
:meth:`~ConfigurationSpace.difference`, :meth:`~ConfigurationSpace.integrate`,
:meth:`~ConfigurationSpace.tangents`, :meth:`~ConfigurationSpace.interpolate`,
:meth:`~ConfigurationSpace.steer`, :meth:`~ConfigurationSpace.sample`, :meth:`~ConfigurationSpace.samples`,
:meth:`~ConfigurationSpace.from_unit_cube`, :meth:`~ConfigurationSpace.within_limits`,
:meth:`~ConfigurationSpace.is_valid`, :meth:`~ConfigurationSpace.embedding`,
:meth:`~ConfigurationSpace.edge_free`, :meth:`~ConfigurationSpace.free_prefix`. The constructor, :meth:`~ConfigurationSpace.check_endpoint` (a
planner's start and goal) and :meth:`~ConfigurationSpace.path_length` validate theirs.

:meth:`~ConfigurationSpace.distances` and :meth:`~ConfigurationSpace.embedding` are vectorised over rows in
numpy, with the closed forms of Pinocchio's logarithms (S¹: its branches of asin / acos; SO(3): the quaternion logarithm; SE(3):
log₆ = (V(ω)⁻¹ p, ω); SE(2): its planar analogue); they agree with ``pin.difference`` to rounding.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.checking import _MARGINS, _use_margin, collisions
from robokit.errors import (
    ConfigurationInCollision,
    DimensionError,
    InvalidArgument,
    OutsideLimits,
    UnsupportedJoint,
)

if TYPE_CHECKING:
    from robokit.planning.edges import EdgeChecker
    from robokit.robot import Robot

__all__ = ["LIMIT_TOLERANCE", "UNBOUNDED", "ConfigurationSpace"]

#: A limit of magnitude ≥ this (Pinocchio's ±DBL_MAX default, ±inf) is "no limit".
UNBOUNDED = 1e10
#: Slack [rad or m] of the limit tests: a coordinate at most this far outside its limits is within them (an
#: interpolated point may round one ulp past its endpoint).
LIMIT_TOLERANCE = 1e-9

_SQRT_HALF = math.sqrt(0.5)
_EPS2 = np.finfo(float).eps ** 2
#: Pinocchio's Taylor thresholds (TaylorSeriesExpansion<double>::precision<2>, <3>) of its quaternion log3 /
#: log6: on ‖vec(quaternion)‖² and on θ.
_TAYLOR2 = float(np.finfo(float).eps ** (1.0 / 2.0))
_TAYLOR3 = float(np.finfo(float).eps ** (1.0 / 3.0))


def _readonly(x: np.ndarray) -> np.ndarray:
    x.setflags(write=False)
    return x


def _quat_conj_mul(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Components (x, y, z, w) of conj(a) ⊗ b for rows of quaternions stored (x, y, z, w)."""
    ax, ay, az, aw = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    bx, by, bz, bw = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    return (
        aw * bx - bw * ax - (ay * bz - az * by),
        aw * by - bw * ay - (az * bx - ax * bz),
        aw * bz - bw * az - (ax * by - ay * bx),
        aw * bw + ax * bx + ay * by + az * bz,
    )


def _log3(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ω = log of the rotation of the unit quaternion (x, y, z, w) as Pinocchio's quaternion ``log3``
    computes it (the short way: w ≥ 0, θ = ‖ω‖ ∈ [0, π]); returns (ωx, ωy, ωz, θ)."""
    sign = np.where(w < 0.0, -1.0, 1.0)
    x, y, z, w = x * sign, y * sign, z * sign, w * sign
    s2 = x * x + y * y + z * z
    s = np.sqrt(s2 + _EPS2)
    half = np.arctan2(s, w)
    small = s2 < _TAYLOR2
    wd = np.where(small, w, 1.0)
    theta = np.where(small, 2.0 * (1.0 - s2 / (wd * wd) / 3.0) * (s / wd), 2.0 * half)
    th2 = theta * theta / 4.0
    inv_sinc = np.where(
        small,
        2.0 * (1.0 + th2 / 6.0 + 7.0 / 360.0 * th2 * th2),
        theta / np.where(small, 1.0, np.sin(half)),
    )
    return inv_sinc * x, inv_sinc * y, inv_sinc * z, theta


def _rotate_inverse(a: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Components of R(a)ᵀ v for rows of unit quaternions a (x, y, z, w) and of vectors v."""
    ux, uy, uz, uw = -a[:, 0], -a[:, 1], -a[:, 2], a[:, 3]
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    tx, ty, tz = 2.0 * (uy * vz - uz * vy), 2.0 * (uz * vx - ux * vz), 2.0 * (ux * vy - uy * vx)
    return (
        vx + uw * tx + (uy * tz - uz * ty),
        vy + uw * ty + (uz * tx - ux * tz),
        vz + uw * tz + (ux * ty - uy * tx),
    )


def _angles(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles θ_i ∈ [0, π] of the rotations between the unit quaternions A_i (rows, (x, y, z, w)) and b, and
    the vector parts v_i of b ⊗ conj(A_i) (‖v_i‖ = sin(θ_i / 2), the axis in the world frame), each by one
    product with a 4 × 4 matrix (the scalar part of b ⊗ conj(a) is the 4-D dot product a·b)."""
    bx, by, bz, bw = b
    # v = a_w b_v − b_w a_v + a_v × b_v, linear in a = (a_x, a_y, a_z, a_w)
    M = np.array(
        [
            [-bw, bz, -by, bx],
            [-bz, -bw, bx, by],
            [by, -bx, -bw, bz],
        ]
    )
    v = A @ M.T
    s = np.abs(A @ b)
    theta = 2.0 * np.arctan2(np.sqrt(np.einsum("ij,ij->i", v, v)), s)
    return theta, v


def _se2_log(Q: np.ndarray, q: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pinocchio's SE(2) difference (v_x, v_y, θ) from the rows of Q to q (rows or one) for the planar joint
    at q index i: θ by :func:`_so2_log`, v = α p' + (θ/2) J p', p' = R₀ᵀ Δp, α = |θ| sin|θ| / (2 (1 − cos θ))
    (its Taylor series below 10⁻⁴, as Pinocchio)."""
    c0, s0 = Q[:, i + 2], Q[:, i + 3]
    c1, s1 = q[..., i + 2], q[..., i + 3]
    t = _so2_log(c0 * c1 + s0 * s1, c0 * s1 - s0 * c1)
    dx, dy = q[..., i] - Q[:, i], q[..., i + 1] - Q[:, i + 1]
    px, py = c0 * dx + s0 * dy, -s0 * dx + c0 * dy
    tabs = np.abs(t)
    small = tabs < 1e-4
    ta = np.where(small, 1.0, tabs)
    t2 = t * t
    alpha = np.where(small, 1.0 - t2 / 12.0 - t2 * t2 / 720.0, ta * np.sin(ta) / (2.0 * (1.0 - np.cos(ta))))
    return alpha * px + 0.5 * t * py, alpha * py - 0.5 * t * px, t


def _so2_log(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The angle of the rotation [[c, −s], [s, c]] (c = q₀·q₁, s = q₀ × q₁ of two unit complex numbers) as
    Pinocchio's SO(2) ``log`` computes it: 0 when the trace exceeds 2 (|θ| ≲ 1e-8 with rounding), ±π below −2,
    asin s when the trace exceeds 2 − 10⁻², ±acos c otherwise."""
    tr = 2.0 * c
    sign = np.where(s >= 0.0, 1.0, -1.0)
    return np.where(
        tr > 2.0,
        0.0,
        np.where(
            tr < -2.0,
            sign * math.pi,
            np.where(
                tr > 2.0 - 1e-2, np.arcsin(np.clip(s, -1.0, 1.0)), sign * np.arccos(np.clip(c, -1.0, 1.0))
            ),
        ),
    )


def _rotations(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) stored (x, y, z, w)."""
    x, y, z, w = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
    R = np.empty((*quat.shape[:-1], 3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - z * w)
    R[..., 0, 2] = 2 * (x * z + y * w)
    R[..., 1, 0] = 2 * (x * y + z * w)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - x * w)
    R[..., 2, 0] = 2 * (x * z - y * w)
    R[..., 2, 1] = 2 * (y * z + x * w)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


class ConfigurationSpace:
    """The configuration space C of ``robot`` with its bounds, metric and collision test (§6.1, §6.2).

    Args:
        robot: the robot, whose collision model holds the obstacles and pairs (C_obs, §6.2.1).
        bounds: ``None``, or ``(lower, upper)`` arrays of shape (nq,) overriding the model's position limits
            (NaN or ±inf entries keep the model's limit). Needed for the translations of free-flyers and planar
            joints (Pinocchio's default limits are ±DBL_MAX). The quaternion and unit-complex coordinates are
            not bounded (their entries are ignored). Continuous joints are S¹, whole.
        weights: ``None`` (all 1) or (nv,) positive weights W of the tangent coordinates in the metric.
        margin: safety distance ε ≥ 0 [m]: a configuration closer than ε to collision is invalid.

    Attributes:
        robot, model: the robot and its ``pin.Model``. nq, nv: sizes of q and of the tangent space.
        lower, upper: read-only (nq,) bounds; −inf / +inf on quaternion and unit-complex coordinates.
        weights: read-only (nv,) metric weights. margin: ε [m].
        checks: number of configuration checks (:meth:`is_valid`, :meth:`check_endpoint`) and edge queries
            (the edge checker adds its own) since construction; a plain int a planner may read or reset.

    Raises:
        InvalidArgument: a bad ``bounds`` / ``weights`` / ``margin``, lower > upper, or a coordinate with no
            finite bound (a free-flyer translation, an unbounded revolute joint) — the message names the joint.
        DimensionError, NonFiniteInput: bounds or weights of the wrong shape, NaN weights.
        UnsupportedJoint: a joint whose manifold is none of the above (a composite holding a spherical joint).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        bounds: Any = None,
        weights: Any = None,
        margin: float = 0.0,
    ) -> None:
        try:
            model = robot.model
            _ = robot.q_shape
        except AttributeError:
            _validate._not_a_robot(robot)
        self.robot, self.model = robot, model
        self.nq, self.nv = int(model.nq), int(model.nv)
        self.margin = _validate.scalar(margin, "margin [m]", nonnegative=True)
        self.checks = 0
        self._edges: EdgeChecker | None = None
        nq, nv = self.nq, self.nv
        if weights is None:
            w = np.ones(nv)
        else:
            w = _validate.vector(weights, nv, "weights").copy()
            if not np.all(w > 0.0):
                raise InvalidArgument(f"weights: expected positive numbers, received {w.tolist()}")
        self.weights = _readonly(w)
        self._unit_weights = bool(np.all(w == 1.0))

        # the blocks of the product manifold
        q_joint = np.zeros(nq, dtype=int)  # the joint of each coordinate
        vec_q: list[int] = []  # vector-space coordinates (their tangent index is vec_v)
        vec_v: list[int] = []
        bounded: list[int] = []  # coordinates sampled in [lower, upper]
        s1: list[tuple[int, int]] = []  # continuous joints: (q index of cos, v index)
        so3: list[tuple[int, int]] = []  # spherical: (q start of x, y, z, w, v start)
        se3: list[tuple[int, int]] = []  # free-flyer: (q start, v start)
        se2: list[tuple[int, int]] = []  # planar: (q start, v start)
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            kind, i, k, jq, jv = joint.shortname(), joint.idx_q, joint.idx_v, joint.nq, joint.nv
            q_joint[i : i + jq] = jid
            if kind == "JointModelFreeFlyer":
                se3.append((i, k))
                bounded += [i, i + 1, i + 2]
            elif kind == "JointModelSpherical":
                so3.append((i, k))
            elif kind == "JointModelPlanar":
                se2.append((i, k))
                bounded += [i, i + 1]
            elif jq == 2 and jv == 1:
                s1.append((i, k))
            elif jq == jv:
                vec_q += range(i, i + jq)
                vec_v += range(k, k + jv)
                bounded += range(i, i + jq)
            else:
                raise UnsupportedJoint(
                    f"joint {model.names[jid]!r} ({kind}, nq={jq}, nv={jv}): ConfigurationSpace handles "
                    "vector-space joints, continuous joints (S¹), spherical, free-flyer and planar joints"
                )
        self._q_joint = q_joint
        self._vec_q, self._vec_v = np.array(vec_q, dtype=int), np.array(vec_v, dtype=int)
        self._bounded = np.array(bounded, dtype=int)
        self._s1, self._so3, self._se3, self._se2 = s1, so3, se3, se2
        self._vector_only = not (s1 or so3 or se3 or se2) and vec_q == list(range(nq)) and nq == nv
        # circles (cos, sin coordinates) and quaternions (x, y, z, w) of the sampler
        self._circles = np.array([i for i, _ in s1] + [i + 2 for i, _ in se2], dtype=int)
        self._quats = np.array([i for i, _ in so3] + [i + 3 for i, _ in se3], dtype=int)

        lower = np.array(model.lowerPositionLimit, dtype=float)
        upper = np.array(model.upperPositionLimit, dtype=float)
        if bounds is not None:
            try:
                lo_in, hi_in = bounds
            except (TypeError, ValueError):
                raise InvalidArgument(
                    f"bounds: expected None or a pair (lower, upper) of arrays of shape ({nq},), received "
                    f"{type(bounds).__name__}"
                ) from None
            for given, target, label in ((lo_in, lower, "lower"), (hi_in, upper, "upper")):
                arr = _validate._as_float_array(given, f"bounds[{label}]")
                if arr.shape != (nq,):
                    raise DimensionError(f"bounds[{label}]", (nq,), arr.shape)
                keep = np.isfinite(arr)
                target[keep] = arr[keep]
        free = np.ones(nq, dtype=bool)
        free[self._bounded] = False
        lower[free], upper[free] = -np.inf, np.inf
        for c in self._bounded:
            lo, hi = lower[c], upper[c]
            name = model.names[int(q_joint[c])]
            if not (abs(lo) < UNBOUNDED and abs(hi) < UNBOUNDED):
                raise InvalidArgument(
                    f"bounds: joint {name!r} has no finite limit on coordinate q[{c}] (limits [{lo:g}, {hi:g}]); "
                    "pass bounds=(lower, upper) with finite values there (a free-flyer's or planar joint's "
                    "translation needs them)"
                )
            if lo > hi:
                raise InvalidArgument(
                    f"bounds: joint {name!r}, coordinate q[{c}]: lower {lo:g} > upper {hi:g}"
                )
        self.lower, self.upper = _readonly(lower), _readonly(upper)
        self._lo_t, self._hi_t = lower - LIMIT_TOLERANCE, upper + LIMIT_TOLERANCE
        self._lo_b = lower[self._bounded].copy()
        self._span_b = upper[self._bounded] - self._lo_b
        self._emb_dim = len(vec_q) + 2 * len(s1) + 9 * len(so3) + 12 * len(se3) + 4 * len(se2)
        # the norm-only route of distances(Q, q): rotation blocks whose weights are uniform per block
        self._s1_cos = np.array([i for i, _ in s1], dtype=int)
        self._s1_w2 = np.array([w[k] ** 2 for _, k in s1])
        uniform = all(np.ptp(w[k : k + 3]) == 0.0 for _, k in so3) and all(
            np.ptp(w[k : k + 3]) == 0.0 and np.ptp(w[k + 3 : k + 6]) == 0.0 for _, k in se3
        )
        self._norm_route = uniform and not self._vector_only
        self._vec_w2 = w[self._vec_v] ** 2

    # -- the manifold --------------------------------------------------------------------------------------
    @property
    def sample_dimension(self) -> int:
        """Number of unit-interval coordinates :meth:`from_unit_cube` maps to a configuration: one per bounded
        coordinate, one per circle (continuous or planar angle), three per quaternion (Shoemake's map)."""
        return int(self._bounded.size + self._circles.size + 3 * self._quats.size)

    def difference(self, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
        """q₂ ⊖ q₁ = ``pin.difference(model, q1, q2)`` (nv,): the tangent vector from q₁ to q₂. Raw."""
        return pin.difference(self.model, q1, q2)

    def integrate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """q ⊕ v = ``pin.integrate(model, q, v)``. Raw."""
        return pin.integrate(self.model, q, v)

    def interpolate(self, q1: np.ndarray, q2: np.ndarray, t: float) -> np.ndarray:
        """γ(t) = q₁ ⊕ t (q₂ ⊖ q₁) = ``pin.interpolate(model, q1, q2, t)``: the geodesic of the manifold. Raw."""
        return pin.interpolate(self.model, q1, q2, t)

    def distance(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """d(q₁, q₂) = ‖W (q₂ ⊖ q₁)‖ (module docstring). Raw."""
        v = pin.difference(self.model, q1, q2)
        if not self._unit_weights:
            v = v * self.weights
        return math.sqrt(v.dot(v))

    def tangents(self, Q: np.ndarray, q: np.ndarray) -> np.ndarray:
        """q ⊖ Q_i for the rows of Q (n, nq) (q: (nq,) or (n, nq), row by row): (n, nv), vectorised. Raw."""
        if self._vector_only:
            return q - Q
        Q = np.atleast_2d(Q)
        q = np.broadcast_to(q, Q.shape)
        V = np.empty((Q.shape[0], self.nv))
        if self._vec_q.size:
            V[:, self._vec_v] = q[:, self._vec_q] - Q[:, self._vec_q]
        for i, k in self._s1:
            c0, s0, c1, s1 = Q[:, i], Q[:, i + 1], q[:, i], q[:, i + 1]
            V[:, k] = _so2_log(c0 * c1 + s0 * s1, c0 * s1 - s0 * c1)
        for i, k in self._so3:
            wx, wy, wz, _ = _log3(*_quat_conj_mul(Q[:, i : i + 4], q[:, i : i + 4]))
            V[:, k], V[:, k + 1], V[:, k + 2] = wx, wy, wz
        for i, k in self._se3:
            a = Q[:, i + 3 : i + 7]
            wx, wy, wz, theta = _log3(*_quat_conj_mul(a, q[:, i + 3 : i + 7]))
            px, py, pz = _rotate_inverse(a, q[:, i : i + 3] - Q[:, i : i + 3])
            # Pinocchio's log6: ρ = p − ½ ω × p + β ω × (ω × p), β = 1/θ² − cot(θ/2) / (2θ)
            small = theta <= _TAYLOR3
            th = np.where(small, 1.0, theta)
            beta = np.where(
                small,
                (1.0 / 3.0 - theta * theta / 4.0 / 45.0) / 4.0,
                1.0 / (th * th) - 0.5 / (np.tan(th / 2.0) * th),
            )
            cx, cy, cz = wy * pz - wz * py, wz * px - wx * pz, wx * py - wy * px
            V[:, k] = px - 0.5 * cx + beta * (wy * cz - wz * cy)
            V[:, k + 1] = py - 0.5 * cy + beta * (wz * cx - wx * cz)
            V[:, k + 2] = pz - 0.5 * cz + beta * (wx * cy - wy * cx)
            V[:, k + 3], V[:, k + 4], V[:, k + 5] = wx, wy, wz
        for i, k in self._se2:
            V[:, k], V[:, k + 1], V[:, k + 2] = _se2_log(Q, q, i)
        return V

    def distances(self, Q: np.ndarray, q: np.ndarray) -> np.ndarray:
        """d(Q_i, q) for the rows of Q (n, nq) and one q (nq,): (n,), vectorised (equal to :meth:`distance` to
        rounding; Q of shape (nq,) or (0,) is read as 1 or 0 rows). Raw.

        With uniform weights inside each SO(3) / SE(3) block, only the norms are formed (fewer numpy calls):
        for a relative rotation of angle θ (half angle h, unit quaternion with vector part v, ‖v‖ = sin h) and
        a translation Δp, Pinocchio's log₆ = (ρ, ω) has ‖ω‖ = θ and, V(ω)⁻¹ scaling the component of Δp along
        the axis by 1 and the orthogonal one by h / sin h,

            ‖ρ‖² = ‖Δp‖² + ((h / sin h)² − 1) (‖v‖² ‖Δp‖² − (v·Δp)²) / sin² h.
        """
        if Q.ndim != 2:  # one configuration (nq,), or an empty list of them
            Q = Q.reshape(-1, self.nq)
        if self._norm_route:
            return np.sqrt(self._squared_norms(Q, q))
        V = self.tangents(Q, q)
        if not self._unit_weights:
            V = V * self.weights
        return np.sqrt(np.einsum("ij,ij->i", V, V))

    def _squared_norms(self, Q: np.ndarray, q: np.ndarray) -> np.ndarray:
        """d(Q_i, q)² block by block (the route of :meth:`distances` when the rotation blocks have uniform
        weights)."""
        if self._vec_q.size:
            D = q[self._vec_q] - Q[:, self._vec_q]
            d2 = (
                np.einsum("ij,ij->i", D * self._vec_w2, D)
                if not self._unit_weights
                else np.einsum("ij,ij->i", D, D)
            )
        else:
            d2 = np.zeros(Q.shape[0])
        if self._s1_cos.size:
            c, s = self._s1_cos, self._s1_cos + 1
            c0, s0, c1, s1 = Q[:, c], Q[:, s], q[c], q[s]
            t = _so2_log(c0 * c1 + s0 * s1, c0 * s1 - s0 * c1)
            d2 = d2 + (t * t) @ self._s1_w2
        w = self.weights
        for i, k in self._so3:
            theta = _angles(Q[:, i : i + 4], q[i : i + 4])[0]
            d2 = d2 + w[k] ** 2 * theta * theta
        for i, k in self._se3:
            theta, v = _angles(Q[:, i + 3 : i + 7], q[i + 3 : i + 7])
            dp = q[i : i + 3] - Q[:, i : i + 3]
            dp2 = np.einsum("ij,ij->i", dp, dp)
            vp = np.einsum("ij,ij->i", v, dp)
            v2 = np.einsum("ij,ij->i", v, v)
            small = v2 < 1e-8
            h = 0.5 * theta
            sin2 = np.where(small, 1.0, v2)
            g = np.where(small, 1.0 / 3.0 + 8.0 / 45.0 * h * h, (h * h / sin2 - 1.0) / sin2)
            rho2 = dp2 + g * np.maximum(v2 * dp2 - vp * vp, 0.0)
            d2 = d2 + w[k] ** 2 * rho2 + w[k + 3] ** 2 * theta * theta
        for i, k in self._se2:
            vx, vy, t = _se2_log(Q, q, i)
            d2 = d2 + w[k] ** 2 * vx * vx + w[k + 1] ** 2 * vy * vy + w[k + 2] ** 2 * t * t
        return d2

    def steer(self, q_from: np.ndarray, q_to: np.ndarray, step: float) -> np.ndarray:
        """q_to (the same array) if d(q_from, q_to) ≤ ``step``, else γ(step / d), the point of the geodesic at
        distance ``step`` from q_from (the notes' "steer with 1 unit", §6.4.5). Raw."""
        d = self.distance(q_from, q_to)
        if d <= step:
            return q_to
        return pin.interpolate(self.model, q_from, q_to, step / d)

    def path_length(self, path: Any) -> float:
        """Σ d(p_i, p_{i+1}) over the rows of ``path`` (k, nq) (0 for fewer than two rows). Validated.

        Raises:
            DimensionError: not an array (k, nq). NonFiniteInput, InvalidArgument: bad entries.
        """
        shape = np.shape(path)
        if len(shape) != 2:
            raise DimensionError("path", (-1, self.nq), shape)
        P = _validate.matrix(path, (shape[0], self.nq), "path")
        if P.shape[0] < 2:
            return 0.0
        V = self.tangents(P[:-1], P[1:])
        if not self._unit_weights:
            V = V * self.weights
        return float(np.sqrt(np.einsum("ij,ij->i", V, V)).sum())

    # -- sampling ------------------------------------------------------------------------------------------
    def from_unit_cube(self, U: np.ndarray) -> np.ndarray:
        """Configurations (n, nq) from points U (n, :attr:`sample_dimension`) of [0, 1)^m: bounded coordinates
        lower + u (upper − lower), angles θ = −π + 2π u, quaternions by Shoemake's map of three coordinates
        (uniform on SO(3) for uniform u) [Shoemake 1992]. Uniform U gives the uniform distribution on C. Raw."""
        n = U.shape[0]
        Q = np.zeros((n, self.nq))
        nb, nc = self._bounded.size, self._circles.size
        if nb:
            Q[:, self._bounded] = self._lo_b + U[:, :nb] * self._span_b
        if nc:
            theta = -math.pi + 2.0 * math.pi * U[:, nb : nb + nc]
            Q[:, self._circles], Q[:, self._circles + 1] = np.cos(theta), np.sin(theta)
        for j, i in enumerate(self._quats):
            u1, u2, u3 = (U[:, nb + nc + 3 * j + m] for m in range(3))
            a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
            t2, t3 = 2.0 * math.pi * u2, 2.0 * math.pi * u3
            Q[:, i], Q[:, i + 1], Q[:, i + 2], Q[:, i + 3] = (
                a * np.sin(t2),
                a * np.cos(t2),
                b * np.sin(t3),
                b * np.cos(t3),
            )
        return Q

    def samples(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n configurations (n, nq) uniform on C within the bounds (S¹: uniform angle, SO(3): uniform
        quaternion, Haar measure). Raw."""
        return self.from_unit_cube(rng.random((n, self.sample_dimension)))

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One configuration uniform on C within the bounds, from the numpy Generator ``rng`` (not
        ``pin.randomConfiguration``, which is not seeded). Raw."""
        if self._vector_only:
            return self._lo_b + rng.random(self.nq) * self._span_b
        q = np.empty(self.nq)
        nb, nc, nk = self._bounded.size, self._circles.size, self._quats.size
        if nb:
            q[self._bounded] = self._lo_b + rng.random(nb) * self._span_b
        if nc:
            theta = rng.uniform(-math.pi, math.pi, nc)
            q[self._circles], q[self._circles + 1] = np.cos(theta), np.sin(theta)
        if nk:
            x = rng.standard_normal((nk, 4))
            x /= np.sqrt(np.einsum("ij,ij->i", x, x))[:, None]
            for j, i in enumerate(self._quats):
                q[i : i + 4] = x[j]
        return q

    # -- validity ------------------------------------------------------------------------------------------
    def within_limits(self, q: np.ndarray) -> bool:
        """q within [lower, upper] (± :data:`LIMIT_TOLERANCE`) on its bounded coordinates. Raw."""
        return not bool(((q < self._lo_t) | (q > self._hi_t)).any())

    def is_valid(self, q: np.ndarray) -> bool:
        """q ∈ C_free within the limits: within :meth:`within_limits` and no collision pair closer than
        :attr:`margin` (``pin.computeCollisions``, first pair stops). Counts one check. Raw."""
        self.checks += 1
        if ((q < self._lo_t) | (q > self._hi_t)).any():
            return False
        robot = self.robot
        cdata = robot.collision_data
        if _MARGINS.get(cdata, 0.0) != self.margin:
            _use_margin(cdata, self.margin)
        return not pin.computeCollisions(robot.model, robot.data, robot.collision_model, cdata, q, True)

    def check_endpoint(self, q: Any, name: str = "q") -> np.ndarray:
        """``q`` validated as a planner's start or goal: a copy (nq,) within the limits and in C_free.

        Raises:
            DimensionError, NonFiniteInput, InvalidConfiguration, InvalidArgument: not a configuration.
            OutsideLimits: a coordinate outside its limits (``joint``, ``value``, ``limits`` say which).
            ConfigurationInCollision: a pair closer than the margin (``pair``: geometries, ``links``: links).
        """
        q = np.array(_validate.configuration(self.robot, q, name), dtype=float)
        bad = np.flatnonzero((q < self._lo_t) | (q > self._hi_t))
        if bad.size:
            c = int(bad[0])
            joint = self.model.names[int(self._q_joint[c])]
            lo, hi = float(self.lower[c]), float(self.upper[c])
            raise OutsideLimits(
                f"{name}: joint {joint!r} is outside its limits: q[{c}] = {q[c]:.6g} not in [{lo:.6g}, {hi:.6g}]",
                joint=joint,
                value=float(q[c]),
                limits=(lo, hi),
            )
        self.checks += 1
        hits = collisions(self.robot, q, margin=self.margin)
        if hits:
            p = hits[0]
            within = f" (closer than the margin {self.margin:g} m)" if self.margin > 0 else ""
            raise ConfigurationInCollision(
                f"{name} is in collision{within}: {p.geometries[0]!r} on {p.links[0]!r} and "
                f"{p.geometries[1]!r} on {p.links[1]!r}, distance {p.distance:.3g} m",
                pair=p.geometries,
                links=p.links,
            )
        return q

    # -- edges (the certified check of robokit.planning.edges) -----------------------------------------------
    @property
    def edges(self) -> EdgeChecker:
        """The :class:`~robokit.planning.edges.EdgeChecker` of this space (built on first use, margin
        :attr:`margin`, certified)."""
        if self._edges is None:
            from robokit.planning.edges import EdgeChecker

            self._edges = EdgeChecker(self, margin=self.margin)
        return self._edges

    def edge_free(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        """Whether the geodesic q₁ → q₂ is in C_free, certified (§6.4.3): ``self.edges.is_free``. Raw."""
        return bool(self.edges.is_free(q1, q2))

    def free_prefix(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """The largest t such that γ([0, t]) is certified free: ``self.edges.free_prefix``. Raw."""
        return float(self.edges.free_prefix(q1, q2))

    # -- the embedding of the KD-tree ------------------------------------------------------------------------
    @property
    def embedding_dimension(self) -> int:
        """m, the number of columns of :meth:`embedding`."""
        return self._emb_dim

    def embedding(self, Q: np.ndarray) -> np.ndarray:
        """A Euclidean embedding e: C → ℝᵐ, (n, nq) → (n, m), with ‖e(a) − e(b)‖ ≤ d(a, b) (1-Lipschitz). Raw.

        Blocks: a vector-space coordinate x ↦ w x (exact); a circle θ ↦ w (cos θ, sin θ) (chord 2 sin(|Δθ|/2)
        ≤ arc |Δθ|); a free-flyer (p, R) ↦ (w_v p, w_ω vec(R)/√2), w_v and w_ω the smallest weights of its
        linear and angular coordinates: ‖Δp‖ = ‖V(ω) ρ‖ ≤ ‖ρ‖ for log₆ = (ρ, ω) because ‖V(ω)‖ = 1, and
        ‖R₁ − R₂‖_F / √2 = 2 sin(θ/2) ≤ θ = ‖ω‖; a spherical joint R ↦ w_ω vec(R)/√2; a planar joint (x, y, θ)
        ↦ (w_v x, w_v y, w_θ cos θ, w_θ sin θ) (SE(2)'s V has norm 1 too). So a ball of radius r in ℝᵐ around
        e(q) holds every point within distance r of q: a KD-tree on e gives exact neighbours after re-ranking
        by d (:class:`~robokit.planning.neighbors.NearestNeighbors`).
        """
        Q = np.atleast_2d(Q)
        w = self.weights
        if self._vector_only:
            return Q * w if not self._unit_weights else np.array(Q, dtype=float)
        parts = []
        if self._vec_q.size:
            parts.append(Q[:, self._vec_q] * w[self._vec_v])
        for i, k in self._s1:
            parts.append(w[k] * Q[:, i : i + 2])
        for i, k in self._so3:
            R = _rotations(Q[:, i : i + 4])
            parts.append(w[k : k + 3].min() * _SQRT_HALF * R.reshape(-1, 9))
        for i, k in self._se3:
            parts.append(w[k : k + 3].min() * Q[:, i : i + 3])
            R = _rotations(Q[:, i + 3 : i + 7])
            parts.append(w[k + 3 : k + 6].min() * _SQRT_HALF * R.reshape(-1, 9))
        for i, k in self._se2:
            parts.append(w[k : k + 2].min() * Q[:, i : i + 2])
            parts.append(w[k + 2] * Q[:, i + 2 : i + 4])
        return np.concatenate(parts, axis=1) if parts else np.zeros((Q.shape[0], 0))

    def __repr__(self) -> str:
        return (
            f"ConfigurationSpace({self.robot.name!r}, nq={self.nq}, nv={self.nv}, margin={self.margin:g}, "
            f"checks={self.checks})"
        )
