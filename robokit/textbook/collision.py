"""Chapter 7 in plain numpy: the broad phase on AABBs (§7.1) and the narrow phase on D = A₁ − A₂ (§7.2).

**Broad phase (§7.1.4).** A scene of N objects is summarised by the world AABBs of its objects: ``lower`` and
``upper``, both (N, 3) [m], box k being [lower[k, 0], upper[k, 0]] × [lower[k, 1], upper[k, 1]] ×
[lower[k, 2], upper[k, 2]]. Two boxes overlap iff their intervals overlap on each of the three axes, and two
closed intervals [a, b] and [c, d] overlap iff a ≤ d and c ≤ b: boxes that only touch count as overlapping
(a broad phase may report a pair too many, never one too few, §7.1.1).

- :func:`naive_pairs` tests all N(N − 1)/2 pairs: O(N²), the reference every other method is checked against.
- :func:`sweep_and_prune` (§7.1.4; [Baraff 1992], [Cohen, Lin, Manocha, Ponamgi 1995]) sorts the intervals
  along one axis and sweeps them, testing the other two axes only for the pairs whose intervals overlap on
  the sweep axis.

Both return the pairs (i, j), i < j, as a set of tuples of Python ints.

**Narrow phase (§7.2).** Notation of the notes (§7.2.1-§7.2.4): two convex shapes A₁, A₂ placed in the world
by M₁, M₂ ∈ SE(3); their Minkowski difference D := A₁ − A₂ = {x₁ − x₂ | x₁ ∈ A₁, x₂ ∈ A₂} (§7.2.2); the shapes
touch iff 0 ∈ D, and their distance solves the minimum-norm-point problem min_{x ∈ D} ½‖x‖² (§7.2.2). D is
never built: every algorithm here only asks for *support points* (§7.2.3)

    s_D(d) = argmax_{y ∈ D} ⟨d, y⟩ = s_{A₁}(d) − s_{A₂}(−d),

which :func:`support` (local frame of one shape), :func:`support_world` and :func:`minkowski_support` compute
for every bounded convex Coal shape, reading the parameters off the ``coal`` objects (nothing here calls a
Coal algorithm). On these, :func:`frank_wolfe` (§7.2.3, [Frank, Wolfe 1956]) and :func:`gjk` (§7.2.4,
[Gilbert, Johnson, Keerthi 1988], with EPA [van den Bergen 2001] for the penetration) solve the narrow phase
and return a :class:`DistanceResult`, the type that ``robokit.collision.distance(..., method=)`` returns too.
Chapter 7 of the notes numbers no equation: the functions cite their sections; references are in
``docs/references.md``.

Convention of the result (the same as ``coal.distance`` with ``DistanceRequest.enable_signed_distance = True``,
checked against Coal 3.0.3 on separated and penetrating spheres, boxes and polytopes):

- ``distance`` is signed: ‖p₂ − p₁‖ > 0 when the shapes are apart, −(penetration depth) < 0 when they overlap.
  The penetration depth is the length of the shortest translation of A₂ that brings the shapes into contact.
- ``points = [p₁; p₂]`` (2, 3) [m], world frame: p₁ ∈ A₁ and p₂ ∈ A₂ (``getNearestPoint1/2``). Apart: the
  closest pair. Overlapping: p₁ is the deepest point of A₁ along the normal, p₂ that of A₂ against it.
- ``normal`` (3,) unit, world frame, from shape 1 towards shape 2 (Coal's ``DistanceResult.normal``). In
  both cases **p₂ − p₁ = distance · normal**: apart, normal = (p₂ − p₁)/‖p₂ − p₁‖; overlapping, translating A₂ by
  −distance · normal = depth · normal brings the shapes into contact.
- In terms of D, with x* = p₁ − p₂: apart, x* is the point of D closest to the origin and normal = −x*/‖x*‖;
  overlapping, x* is the point of the boundary ∂D closest to the origin and normal = +x*/‖x*‖.

Frank-Wolfe has no EPA: under penetration it reports ``distance = 0`` and ``normal = 0`` (see
:func:`frank_wolfe`). Tolerances are in metres: both algorithms stop when the upper bound ‖x_k‖ on the
distance and the lower bound ⟨x_k, s_k⟩/‖x_k‖ (a separating plane) differ by less than ``tolerance``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._validate import se3, vector
from robokit.errors import DimensionError, InvalidArgument

__all__ = [
    "DistanceResult",
    "SupportFunction",
    "closest_point_on_simplex",
    "frank_wolfe",
    "gjk",
    "local_support_function",
    "minkowski_support",
    "naive_pairs",
    "support",
    "support_world",
    "sweep_and_prune",
]

#: A local support function d ↦ s_A(d) of one shape, (3,) → (3,).
SupportFunction = Callable[[np.ndarray], np.ndarray]

_EX = np.array([1.0, 0.0, 0.0])
_AXES = np.eye(3)
#: Simplices whose edge matrix has a singular-value ratio below this are treated as degenerate (GJK).
_DEGENERACY = 1e-12


# -- §7.2.3 support points of one shape --------------------------------------------------------------------
#
# Ties (several maximisers of ⟨d, x⟩) are broken deterministically, always by a point of the support set:
# a zero component of d counts as positive (box, axis of capsule/cylinder/cone), a zero direction inside a
# round part gives the centre of that part (sphere, ellipsoid, disc of a cylinder or cone, cap sphere of a
# capsule), the cone prefers its apex, and a polytope returns the maximising vertex of lowest index. So
# d = 0 gives: box (+hx, +hy, +hz); sphere and ellipsoid the centre; capsule and cylinder (0, 0, +h); cone
# its apex; polytopes and meshes vertex 0.


def _unit(d: np.ndarray) -> np.ndarray:
    """d/‖d‖, and 0 for d = 0; d is first scaled by max |dᵢ| so that tiny or huge d neither under- nor
    overflows."""
    m = max(map(abs, d.tolist()))
    if m == 0.0:
        return np.zeros_like(d)
    d = d / m
    return d / math.sqrt(d @ d)


def _box(h: np.ndarray) -> SupportFunction:
    """Box [−h, h] (h = ``halfSide``): s(d) = (sign dᵢ · hᵢ)ᵢ."""
    return lambda d: np.where(d >= 0.0, h, -h)


def _sphere(r: float) -> SupportFunction:
    """Ball of radius r: s(d) = r d/‖d‖."""
    return lambda d: r * _unit(d)


def _capsule(r: float, h: float) -> SupportFunction:
    """Segment [−h, h]·e_z inflated by a ball of radius r: s(d) = sign(d_z) h e_z + r d/‖d‖."""

    def s(d: np.ndarray) -> np.ndarray:
        x = r * _unit(d)
        x[2] += h if d[2] >= 0.0 else -h
        return x

    return s


def _cylinder(r: float, h: float) -> SupportFunction:
    """Disc of radius r in the xy-plane extruded over z ∈ [−h, h]: s(d) = (r u_xy, sign(d_z) h), u_xy the unit
    of (d_x, d_y)."""

    def s(d: np.ndarray) -> np.ndarray:
        u = _unit(d[:2])
        return np.array([r * u[0], r * u[1], h if d[2] >= 0.0 else -h])

    return s


def _cone(r: float, h: float) -> SupportFunction:
    """Coal's cone: apex (0, 0, +h), base disc of radius r at z = −h. The maximiser is the apex or a point of the
    base rim (r u_xy, −h), whichever has the larger ⟨d, x⟩ (the apex on a tie)."""

    def s(d: np.ndarray) -> np.ndarray:
        u = _unit(d[:2])
        rim = np.array([r * u[0], r * u[1], -h])
        return np.array([0.0, 0.0, h]) if h * d[2] >= rim @ d else rim

    return s


def _ellipsoid(a: np.ndarray) -> SupportFunction:
    """{x | Σ xᵢ²/aᵢ² ≤ 1}: s(d) = diag(a)² d / ‖diag(a) d‖ (the image of the unit ball's support under
    x ↦ diag(a) x)."""
    a2 = a * a

    def s(d: np.ndarray) -> np.ndarray:
        u = _unit(d)
        n = math.sqrt(a2 @ (u * u))
        return a2 * u / n if n > 0.0 else np.zeros(3)

    return s


def _points(P: np.ndarray) -> SupportFunction:
    """conv(P), P (N, 3): s(d) = P[argmax_i ⟨d, pᵢ⟩] (one matrix-vector product; first maximiser on ties)."""
    return lambda d: P[np.argmax(P @ d)].copy()


def _inflated(s: SupportFunction, radius: float) -> SupportFunction:
    """A ⊕ ball(radius) (Coal's swept-sphere radius): s(d) + radius d/‖d‖."""
    return lambda d: s(d) + radius * _unit(d)


_VALID = (
    "coal.Box, Sphere, Capsule, Cylinder, Cone, Ellipsoid, ConvexBase/Convex, TriangleP, "
    "BVHModelBase (its convex hull)"
)


def local_support_function(shape: Any) -> SupportFunction:
    """The support function d ↦ s_A(d) of a Coal shape in its local frame (§7.2.3), parameters read once.

    :func:`support` is this function applied once, with validation; the algorithms below build it once per
    query. A ``coal.BVHModel*`` (triangle mesh or point cloud) is taken as the convex hull of its vertices:
    max over the vertices is exactly the support function of that hull. Raises
    :class:`~robokit.errors.InvalidArgument` for unbounded shapes (``Halfspace``, ``Plane``) and non-shapes.
    """
    if isinstance(shape, coal.Box):
        s = _box(np.array(shape.halfSide, dtype=float))
    elif isinstance(shape, coal.Sphere):
        s = _sphere(float(shape.radius))
    elif isinstance(shape, coal.Capsule):
        s = _capsule(float(shape.radius), float(shape.halfLength))
    elif isinstance(shape, coal.Cylinder):
        s = _cylinder(float(shape.radius), float(shape.halfLength))
    elif isinstance(shape, coal.Cone):
        s = _cone(float(shape.radius), float(shape.halfLength))
    elif isinstance(shape, coal.Ellipsoid):
        s = _ellipsoid(np.array(shape.radii, dtype=float))
    elif isinstance(shape, coal.ConvexBase):
        s = _points(np.array(shape.points(), dtype=float).reshape(-1, 3))
    elif isinstance(shape, coal.TriangleP):
        s = _points(np.array([shape.a, shape.b, shape.c], dtype=float))
    elif isinstance(shape, coal.BVHModelBase):
        P = np.array(shape.vertices(), dtype=float).reshape(-1, 3)
        if len(P) == 0:
            raise InvalidArgument(
                "shape: this coal BVH model has no vertices (was beginModel/endModel called?)"
            )
        s = _points(P)
    elif isinstance(shape, (coal.Halfspace, coal.Plane)):
        raise InvalidArgument(
            f"shape: a coal.{type(shape).__name__} is unbounded, its support function is +∞ in every direction "
            f"not normal to it; the support-point algorithms of §7.2 need bounded convex shapes ({_VALID})"
        )
    else:
        raise InvalidArgument(
            f"shape: expected a bounded convex Coal shape ({_VALID}), received "
            f"{type(shape).__module__}.{type(shape).__name__}"
        )
    radius = float(shape.getSweptSphereRadius()) if isinstance(shape, coal.ShapeBase) else 0.0
    return _inflated(s, radius) if radius > 0.0 else s


def support(shape: Any, direction: Any) -> np.ndarray:
    """Support point s_A(d) = argmax_{x ∈ A} ⟨d, x⟩ of a convex Coal shape, in its LOCAL frame (§7.2.3) [m].

    ``direction`` d (3,) need not be unit; d = 0 and ties return a deterministic maximiser (module comment
    above :func:`_unit`; e.g. a box returns its (+, +, +) corner for d = 0). Shapes: ``coal.Box``, ``Sphere``,
    ``Capsule``, ``Cylinder``, ``Cone`` (apex at +halfLength on z), ``Ellipsoid``, ``ConvexBase``/``Convex``
    and ``TriangleP`` (max over the vertices), ``BVHModel*`` (max over the vertices = support of the convex
    hull of the mesh), each inflated by its swept-sphere radius if set. Returns a new (3,) array.

    Raises :class:`~robokit.errors.InvalidArgument` for ``Halfspace``/``Plane`` (unbounded) and other objects,
    :class:`~robokit.errors.DimensionError` / :class:`~robokit.errors.NonFiniteInput` for a bad direction.
    """
    d = vector(direction, 3, "direction")
    return local_support_function(shape)(d)


def support_world(shape: Any, M: Any, direction: Any) -> np.ndarray:
    """Support point of the shape placed by M = (R, p) ∈ SE(3), world frame: s(d) = R s_A(Rᵀd) + p [m].

    ``M`` is a ``pin.SE3`` (or a 4×4 homogeneous matrix), validated by :func:`robokit._validate.se3`.
    """
    M = se3(M, "M")
    d = vector(direction, 3, "direction")
    return M.rotation @ local_support_function(shape)(M.rotation.T @ d) + M.translation


def minkowski_support(
    shape1: Any, M1: Any, shape2: Any, M2: Any, direction: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Support point of D = A₁ − A₂ (§7.2.2): (s, s₁, s₂) with s₁ = s_{A₁}(d), s₂ = s_{A₂}(−d), s = s₁ − s₂,
    all (3,) in the world frame [m]; s maximises ⟨d, y⟩ over y ∈ D."""
    D = _MinkowskiDifference(shape1, se3(M1, "M1"), shape2, se3(M2, "M2"))
    return D.support(vector(direction, 3, "direction"))


class _MinkowskiDifference:
    """D = A₁ − A₂ seen only through its support function (§7.2.2), with the placements cached as arrays."""

    def __init__(self, shape1: Any, M1: pin.SE3, shape2: Any, M2: pin.SE3) -> None:
        self.s1, self.s2 = local_support_function(shape1), local_support_function(shape2)
        self.R1, self.p1 = np.array(M1.rotation), np.array(M1.translation)
        self.R2, self.p2 = np.array(M2.rotation), np.array(M2.translation)

    def support(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x1 = self.R1 @ self.s1(self.R1.T @ d) + self.p1
        x2 = self.R2 @ self.s2(-(self.R2.T @ d)) + self.p2
        return x1 - x2, x1, x2

    def initial_direction(self) -> np.ndarray:
        """p₂ − p₁ (from the origin of shape 1 to that of shape 2; e_x if they coincide): D lies around p₁ − p₂,
        so the origin of the space of D is on the side of D that s_D(p₂ − p₁) reaches."""
        d = self.p2 - self.p1
        return d if d @ d > 0.0 else _EX.copy()


# -- result ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class DistanceResult:
    """Result of a narrow-phase query, the one type of both layers: :func:`gjk` and :func:`frank_wolfe` here,
    ``robokit.collision.distance(..., method=)`` in the fast path (which returns this class). Conventions of
    ``coal.distance`` (module docstring); read-only arrays.

    Attributes:
        distance: signed distance [m]: > 0 apart, < 0 overlapping (−penetration depth, EPA), 0 touching;
            ``points[1] − points[0] = distance · normal``.
        points: (2, 3) [m], world frame, [witness p₁ ∈ A₁; witness p₂ ∈ A₂].
        normal: (3,) unit, world frame, from shape 1 towards shape 2 (zero where an algorithm has none:
            Frank-Wolfe under contact; NaN where Coal gives none: meshes whose witness points coincide).
        iterations: the algorithm's own count — here, support-point evaluations of the main loop (GJK: GJK +
            EPA); with ``method="coal"``, Coal's GJK iteration counter (see ``robokit.collision.distance``).
        in_collision: the shapes touch or overlap (0 ∈ D was decided, or separation could not be certified,
            see ``converged``; for Coal, ``distance <= 0``).
        converged: the stopping test was met within the budget.
        method: the algorithm that produced it: ``"gjk"``, ``"frank_wolfe"`` or ``"coal"``.
    """

    distance: float
    points: np.ndarray
    normal: np.ndarray
    iterations: int
    in_collision: bool
    converged: bool
    method: str

    def __post_init__(self) -> None:
        self.points.setflags(write=False)
        self.normal.setflags(write=False)


def _separated(
    p1: np.ndarray, p2: np.ndarray, iterations: int, converged: bool, method: str
) -> DistanceResult:
    x = p1 - p2  # the point of D found, x* ≈ argmin ‖x‖
    dist = float(np.linalg.norm(x))
    return DistanceResult(dist, np.array([p1, p2]), -x / dist, iterations, False, converged, method)


# -- §7.2.3 Frank-Wolfe ------------------------------------------------------------------------------------


class _Atoms:
    """Frank-Wolfe's iterate as a convex combination x_k = Σᵢ λᵢ (s₁ᵢ − s₂ᵢ) of the support pairs met so far."""

    def __init__(self, s1: np.ndarray, s2: np.ndarray) -> None:
        self.row: dict[bytes, int] = {}  # (s₁, s₂) → row of S1, S2, lam
        self.S1, self.S2, self.lam = np.empty((64, 3)), np.empty((64, 3)), np.zeros(64)
        self.lam[0] = 1.0
        self._atom(s1, s2)

    def _atom(self, s1: np.ndarray, s2: np.ndarray) -> int:
        """Row of the pair (s₁, s₂), added with weight 0 if new (a vertex met again is merged)."""
        key = s1.tobytes() + s2.tobytes()
        if key not in self.row:
            n = len(self.row)
            if n == len(self.lam):  # grow the arrays by doubling
                self.S1, self.S2 = (
                    np.vstack([self.S1, np.empty((n, 3))]),
                    np.vstack([self.S2, np.empty((n, 3))]),
                )
                self.lam = np.concatenate([self.lam, np.zeros(n)])
            self.row[key] = n
            self.S1[n], self.S2[n] = s1, s2
        return self.row[key]

    def step(self, gamma: float, s1: np.ndarray, s2: np.ndarray) -> None:
        """x ← (1 − γ) x + γ (s₁ − s₂): λ ← (1 − γ) λ, then γ more on the atom (s₁, s₂)."""
        self.lam[: len(self.row)] *= 1.0 - gamma
        i = self._atom(s1, s2)  # may grow self.lam: look it up after
        self.lam[i] += gamma

    def away(self, x: np.ndarray) -> tuple[int, np.ndarray]:
        """The active atom v_a = s₁ₐ − s₂ₐ (λₐ > 0) most in the direction of ∇f(x) = x: the one to move away from."""
        n = len(self.row)
        V = self.S1[:n] - self.S2[:n]
        scores = np.where(self.lam[:n] > 0.0, V @ x, -math.inf)
        a = int(np.argmax(scores))
        return a, V[a]

    def away_step(self, gamma: float, a: int) -> None:
        """x ← x + γ (x − v_a): λ ← (1 + γ) λ, then γ less on atom a (γ = λₐ/(1 − λₐ) drops it)."""
        n = len(self.row)
        self.lam[:n] *= 1.0 + gamma
        self.lam[a] = max(0.0, self.lam[a] - gamma)

    def witnesses(self) -> tuple[np.ndarray, np.ndarray]:
        """p₁ = Σ λᵢ s₁ᵢ ∈ A₁ and p₂ = Σ λᵢ s₂ᵢ ∈ A₂ over the active atoms (λᵢ > 0; γ_k = 1 wipes the others)."""
        n = len(self.row)
        active = self.lam[:n] > 0.0
        w = self.lam[:n][active] / self.lam[:n][active].sum()
        return w @ self.S1[:n][active], w @ self.S2[:n][active]


def frank_wolfe(
    shape1: Any,
    M1: Any,
    shape2: Any,
    M2: Any,
    *,
    tolerance: float = 1e-6,
    max_iterations: int = 10_000,
    away_steps: bool = False,
) -> DistanceResult:
    """Distance between two convex shapes by the Frank-Wolfe algorithm of §7.2.3 [Frank, Wolfe 1956] on
    min_{x ∈ D} f(x) = ½‖x‖²; returns a :class:`DistanceResult` (``method="frank_wolfe"``).

    Iteration k, from x_k ∈ D (x₀ = s_D(p₂ − p₁), a support point facing the origin):

    1. ∇f(x_k) = x_k;
    2. s_k = argmin_{y ∈ D} ⟨y, x_k⟩ = s_D(−x_k) (one support point of each shape, :func:`minkowski_support`);
    3. the Frank-Wolfe duality gap g_k = ⟨x_k, x_k − s_k⟩ ≥ f(x_k) − f* bounds the error, and
       ⟨x_k, s_k⟩/‖x_k‖ = ‖x_k‖ − g_k/‖x_k‖ = min_{y ∈ D} ⟨y, x_k/‖x_k‖⟩ is a lower bound on the distance
       (the plane through s_k normal to x_k separates the origin from D when it is > 0);
    4. exact line search on the quadratic: x_{k+1} = x_k + γ_k (s_k − x_k),
       γ_k = clip(g_k / ‖s_k − x_k‖², 0, 1).

    x_k is kept as a convex combination Σᵢ λᵢ (s₁ᵢ − s₂ᵢ) of the support pairs met so far (the active atoms,
    merged when a vertex comes back, dropped when γ_k = 1 wipes them out), so the witness points are
    p₁ = Σ λᵢ s₁ᵢ ∈ A₁ and p₂ = Σ λᵢ s₂ᵢ ∈ A₂, and p₁ − p₂ = x_k.

    Stopping (``tolerance`` τ [m]):

    - g_k ≤ τ ‖x_k‖ (upper and lower bounds less than τ apart): separated, ``distance`` = ‖x_k‖ (at most τ
      above the true distance), ``converged=True``;
    - ‖x_k‖ ≤ τ: contact (the shapes are within τ of each other), ``in_collision=True``, ``converged=True``;
    - budget ``max_iterations`` spent: ``converged=False``; if some iterate certified separation (a lower
      bound > 0) the shapes are reported apart with ``distance`` = ‖x_k‖ (an upper bound); otherwise
      ``in_collision=True`` (no certificate = collision, the safe answer).

    There is no EPA for Frank-Wolfe: whenever ``in_collision`` the result has ``distance = 0``, ``normal = 0``
    and points [p₁; p₂] from the current combination (‖p₁ − p₂‖ = ‖x_k‖, at most τ when converged). Frank-Wolfe
    converges like O(1/k) when the closest point of D lies inside a face of a polytope (it zig-zags between
    vertices) and when the origin is barely inside D; linearly on strictly convex D (spheres, ellipsoids).
    So on polytopes apart by a few millimetres it often spends its whole budget: ``converged=False``, and the
    distance it returns is an upper bound that may still be ~1e-3 m too large — read ``converged`` before
    trusting the digits. That slowness, against GJK's few iterations, is what §7.2.4's "acceleration" buys.

    ``away_steps=True`` (not in the notes: the away-step variant of [Wolfe 1970]) cures the zig-zag: when
    moving *away* from the active atom v_a most aligned with ∇f, d = x_k − v_a, descends faster than the Frank-Wolfe
    direction (⟨x_k, v_a⟩ − ‖x_k‖² > g_k), the step goes that way, γ ≤ λₐ/(1 − λₐ) so the weights stay ≥ 0
    (γ at its bound drops the atom). On polytopes it converges linearly; GJK goes further and re-solves the
    whole active simplex exactly at every iteration.
    """
    tol, budget = (
        _validate.scalar(tolerance, "tolerance [m]", positive=True),
        _validate.integer(max_iterations, "max_iterations", minimum=1),
    )
    if type(away_steps) is not bool:
        raise InvalidArgument(f"away_steps: expected True or False, received {away_steps!r}")
    D = _MinkowskiDifference(shape1, se3(M1, "M1"), shape2, se3(M2, "M2"))

    x, s1, s2 = D.support(D.initial_direction())
    atoms = _Atoms(s1, s2)
    best_lower, iterations, status = -math.inf, budget, "budget"
    for k in range(budget):
        norm_x = math.sqrt(x @ x)
        if norm_x <= tol:
            iterations, status = k, "contact"
            break
        s, s1, s2 = D.support(-x)  # s_k = argmin_{y ∈ D} ⟨y, ∇f(x_k)⟩
        gap = x @ (x - s)  # Frank-Wolfe duality gap g_k
        best_lower = max(best_lower, (x @ s) / norm_x)
        if gap <= tol * norm_x:
            iterations, status = k + 1, "separated"
            break
        if away_steps:
            a, v = atoms.away(x)
            away_gap = x @ v - x @ x  # descent of f along x_k − v_a
            if away_gap > gap and atoms.lam[a] < 1.0:
                d = x - v
                gamma = min(away_gap / (d @ d), atoms.lam[a] / (1.0 - atoms.lam[a]))
                x = x + gamma * d
                atoms.away_step(gamma, a)
                continue
        step = s - x
        gamma = min(1.0, max(0.0, gap / (step @ step)))  # exact line search on ½‖x_k + γ (s_k − x_k)‖²
        x = x + gamma * step
        atoms.step(gamma, s1, s2)

    p1, p2 = atoms.witnesses()
    if status == "separated" or (status == "budget" and best_lower > 0.0):
        return _separated(p1, p2, iterations, status == "separated", "frank_wolfe")
    return DistanceResult(
        0.0, np.array([p1, p2]), np.zeros(3), iterations, True, status == "contact", "frank_wolfe"
    )


# -- §7.2.4 GJK: the simplex subroutine ----------------------------------------------------------------------


def _affine_projection(P: np.ndarray) -> np.ndarray | None:
    """Barycentric weights λ (m,) of the projection of the origin onto the affine hull of the m ≤ 4 points P,
    i.e. λ minimising ‖Σ λᵢ pᵢ‖ with Σ λᵢ = 1; None if the points are affinely dependent (degenerate).

    Write x = p₀ + Eᵀμ with the edge matrix E = [p₁ − p₀; …] ((m − 1, 3)); μ is the least-squares solution of
    Eᵀμ = −p₀, computed from the SVD E = U Σ Vᵀ as μ = −U Σ⁻¹ Vᵀ p₀ (no normal equations, which would square
    the condition number), and λ = (1 − Σ μ, μ).
    """
    if len(P) == 1:
        return np.ones(1)
    E = P[1:] - P[0]
    U, sv, Vt = np.linalg.svd(E, full_matrices=False)
    if sv[-1] <= _DEGENERACY * sv[0]:
        return None
    mu = -(U @ ((Vt @ P[0]) / sv))
    return np.concatenate([[1.0 - mu.sum()], mu])


def closest_point_on_simplex(P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest point to the origin of conv(P) for a point, segment, triangle or tetrahedron P (m, 3), m ≤ 4.

    Returns (v, λ, idx): v = λ @ P[idx] (3,), the barycentric weights λ > 0 and the indices idx of the
    smallest sub-simplex containing v (GJK keeps only those vertices).

    The closest point lies in the relative interior of one face of the simplex (a vertex, an edge, a triangle
    or the whole tetrahedron), and there it is the projection of the origin onto that face's affine hull, with
    all barycentric weights ≥ 0. So: project onto the hull of every subset of P (15 for a tetrahedron) and keep,
    among the projections whose weights are all ≥ 0, the one of least norm (smaller subsets first, so ties
    keep the smallest simplex). Every candidate is a genuine point of conv(P) (weights ≥ 0 summing to 1), so
    rounding can cost optimality but never feasibility; affinely dependent subsets (flat tetrahedron, collinear
    triangle, repeated points) are skipped, their closest point being attained on a smaller subset. A
    tetrahedron that contains the origin returns v ≈ 0 with its 4 vertices.

    Raises:
        DimensionError: P is not (m, 3) with 1 ≤ m ≤ 4. NonFiniteInput: NaN or infinity in P.
        InvalidArgument: P is not made of real numbers (strings, bools, rows of unequal lengths).
    """
    name = "P (a simplex: 1 to 4 points)"
    arr = _validate._as_float_array(P, name)  # refuses strings, bools and ragged rows
    m = len(arr) if arr.ndim == 2 else 0
    return _closest_point_on_simplex(_validate.matrix(arr, (m if 1 <= m <= 4 else -1, 3), name))


def _closest_point_on_simplex(P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`closest_point_on_simplex` without the input checks (GJK's inner loop)."""
    i = int(np.argmin(np.einsum("ij,ij->i", P, P)))  # the nearest vertex: always a candidate
    best = (float(P[i] @ P[i]), P[i], np.ones(1), np.array([i]))
    for size in range(2, len(P) + 1):
        for subset in itertools.combinations(range(len(P)), size):
            idx = np.array(subset)
            lam = _affine_projection(P[idx])
            if lam is None or np.any(lam < 0.0):
                continue
            v = lam @ P[idx]
            if v @ v < best[0]:
                best = (float(v @ v), v, lam, idx)
    _, v, lam, idx = best
    keep = lam > 0.0
    return v, lam[keep] / lam[keep].sum(), idx[keep]


# -- §7.2.4 GJK and EPA -------------------------------------------------------------------------------------


def gjk(
    shape1: Any,
    M1: Any,
    shape2: Any,
    M2: Any,
    *,
    tolerance: float = 1e-10,
    max_iterations: int = 128,
    epa_max_iterations: int = 256,
) -> DistanceResult:
    """Signed distance by GJK (§7.2.4, [Gilbert, Johnson, Keerthi 1988]), with EPA [van den Bergen 2001] for
    the penetration depth when 0 ∈ D; returns a :class:`DistanceResult` (``method="gjk"``).

    GJK is Frank-Wolfe (§7.2.3) on min_{x ∈ D} ½‖x‖² where the line search over [x_k, s_k] is replaced by the
    exact minimisation over the simplex W_k spanned by the last support points (a *fully corrective* step):
    x_{k+1} = argmin_{x ∈ conv(W_k ∪ {s_k})} ‖x‖ (:func:`closest_point_on_simplex`), keeping only the vertices
    of the face that holds x_{k+1} (at most 4 in 3D). Same support points s_k = s_D(−x_k), duality gap
    g_k = ⟨x_k, x_k − s_k⟩ and stopping test g_k ≤ τ‖x_k‖ as :func:`frank_wolfe`; on polytopes GJK ends in
    finitely many steps, on curved shapes it converges much faster than Frank-Wolfe. Witness points come from
    the barycentric weights: x_k = Σ λᵢ (s₁ᵢ − s₂ᵢ), p₁ = Σ λᵢ s₁ᵢ, p₂ = Σ λᵢ s₂ᵢ.

    When ‖x_k‖ ≤ τ (the simplex reached the origin: a tetrahedron containing it, or a lower-dimensional simplex
    through it) the shapes overlap or touch, and EPA (:func:`_epa`) grows a polytope inside D from that simplex
    (blown up to a tetrahedron first) until its face nearest to the origin lies on ∂D within τ: that face gives
    the penetration depth, the normal and, by barycentric weights, the witness points. If GJK spends its budget
    without a separating plane it reports ``in_collision=True``, ``distance = 0``, ``converged=False``. If it
    stalls (a support point comes back: the rounding limit) it stops: apart if a separating plane was found,
    with ``converged`` telling whether the gap test holds within 10³ ε of the scale, else as that budget case.

    ``tolerance`` τ [m] serves GJK and EPA; ``iterations`` counts GJK plus EPA support-point evaluations.
    """
    tol, budget = (
        _validate.scalar(tolerance, "tolerance [m]", positive=True),
        _validate.integer(max_iterations, "max_iterations", minimum=1),
    )
    epa_budget = _validate.integer(epa_max_iterations, "epa_max_iterations", minimum=1)
    D = _MinkowskiDifference(shape1, se3(M1, "M1"), shape2, se3(M2, "M2"))

    s, s1, s2 = D.support(D.initial_direction())
    W, W1, W2 = s[None], s1[None], s2[None]  # simplex vertices in D and their pairs (s₁, s₂)
    lam = np.ones(1)
    x = s
    best_lower = -math.inf
    for k in range(budget):
        norm_x = math.sqrt(x @ x)
        if norm_x <= tol:
            return _epa(D, W, W1, W2, lam, tol, epa_budget, k)
        s, s1, s2 = D.support(-x)
        gap = x @ (x - s)
        best_lower = max(best_lower, (x @ s) / norm_x)
        if gap <= tol * norm_x:
            return _separated(lam @ W1, lam @ W2, k + 1, True, "gjk")
        if np.any(np.all(s == W, axis=1)):  # no new vertex: the rounding limit is reached
            if best_lower <= 0.0:
                break
            scale = max(norm_x, math.sqrt(s @ s))
            return _separated(
                lam @ W1, lam @ W2, k + 1, bool(gap <= 1e3 * np.finfo(float).eps * scale * scale), "gjk"
            )
        W, W1, W2 = np.vstack([W, s]), np.vstack([W1, s1]), np.vstack([W2, s2])
        x, lam, idx = _closest_point_on_simplex(W)
        W, W1, W2 = W[idx], W1[idx], W2[idx]
        if len(idx) == 4:  # a tetrahedron containing the origin: 0 ∈ D
            return _epa(D, W, W1, W2, lam, tol, epa_budget, k + 1)
    else:
        k = budget
    if best_lower > 0.0:
        return _separated(lam @ W1, lam @ W2, k, False, "gjk")
    return DistanceResult(0.0, np.array([lam @ W1, lam @ W2]), np.zeros(3), k, True, False, "gjk")


def _orthonormal_complement(W: np.ndarray) -> np.ndarray:
    """Unit directions orthogonal to the affine hull of the m < 4 points W ((3 − m + 1) rows, or 6 for a point:
    ±e_x, ±e_y, ±e_z), each followed by its opposite: the directions EPA searches to blow a simplex up."""
    if len(W) == 1:
        return np.vstack([_AXES, -_AXES])
    _, _, Vt = np.linalg.svd(W[1:] - W[0])  # rows of Vt beyond rank(E) span the orthogonal complement
    N = Vt[len(W) - 1 :]
    return np.vstack([np.vstack([n, -n]) for n in N])


class _Polytope:
    """The EPA polytope: triangles (i, j, k) over the vertex list V, oriented outwards (counter-clockwise seen
    from outside), with their planes (unit normal n, offset d = ⟨n, a⟩) and the map directed edge → face."""

    def __init__(self, V: list[np.ndarray]) -> None:
        self.V = V
        self.faces: dict[int, tuple[int, int, int]] = {}
        self.planes: dict[int, tuple[np.ndarray, float]] = {}
        self.edge_face: dict[tuple[int, int], int] = {}
        self._next = 0
        for i, j, k, opposite in ((0, 1, 2, 3), (0, 1, 3, 2), (0, 2, 3, 1), (1, 2, 3, 0)):
            outward = np.cross(V[j] - V[i], V[k] - V[i]) @ (V[i] - V[opposite]) > 0.0
            self.add_face((i, j, k) if outward else (i, k, j))

    def add_face(self, face: tuple[int, int, int]) -> None:
        a, b, c = (self.V[i] for i in face)
        n = np.cross(b - a, c - a)
        n = n / max(np.linalg.norm(n), np.finfo(float).tiny)
        self.faces[self._next], self.planes[self._next] = face, (n, float(n @ a))
        for e in range(3):
            self.edge_face[face[e], face[(e + 1) % 3]] = self._next
        self._next += 1

    def remove_face(self, f: int) -> None:
        face = self.faces.pop(f)
        del self.planes[f]
        for e in range(3):
            del self.edge_face[face[e], face[(e + 1) % 3]]

    def closest_face(self) -> int:
        return min(self.planes, key=lambda f: self.planes[f][1])

    def barycentric(self, face: int) -> tuple[np.ndarray, np.ndarray]:
        """Weights λ (3,) and vertex indices of x* = d n, the projection of the origin on the plane of ``face``.

        A flat face of D is triangulated into coplanar triangles with the same plane; x* lies in one of them,
        not necessarily in ``face``: among the triangles of that plane, take the one where x* is inside (all
        λ ≥ 0, or the least negative), then clip rounding."""
        n, d = self.planes[face]
        coplanar = [
            f for f, (m, e) in self.planes.items() if abs(e - d) <= 1e-9 * max(d, 1.0) and m @ n > 1 - 1e-9
        ]
        best: tuple[float, np.ndarray, np.ndarray] | None = None
        for f in coplanar:
            idx = np.array(self.faces[f])
            lam = _affine_projection(np.array([self.V[i] for i in idx]) - d * n)
            if lam is not None and (best is None or lam.min() > best[0]):
                best = (float(lam.min()), lam, idx)
        if best is None:  # a sliver face: its centroid
            return np.ones(3) / 3, np.array(self.faces[face])
        lam = np.clip(best[1], 0.0, None)
        return lam / lam.sum(), best[2]

    def expand(self, start: int, m: int) -> None:
        """Add vertex m, seen from face ``start``: flood the faces that see it (⟨n, w⟩ > d) from ``start``
        across shared edges, delete them, and join m to the horizon, the boundary edges of the flooded region
        (flooding from one face keeps that region connected even when rounding blurs visibility)."""
        w = self.V[m]

        def sees(f: int) -> bool:
            n, d = self.planes[f]
            return bool(n @ w - d > 0.0)

        visible, stack, horizon = {start}, [start], []
        while stack:
            face = self.faces[stack.pop()]
            for e in range(3):
                a, b = face[e], face[(e + 1) % 3]
                neighbour = self.edge_face[b, a]
                if neighbour in visible:
                    continue
                if sees(neighbour):
                    visible.add(neighbour)
                    stack.append(neighbour)
                else:
                    horizon.append((a, b))
        for f in visible:
            self.remove_face(f)
        for a, b in horizon:
            self.add_face((a, b, m))


def _epa(
    D: _MinkowskiDifference,
    W: np.ndarray,
    W1: np.ndarray,
    W2: np.ndarray,
    lam: np.ndarray,
    tol: float,
    budget: int,
    gjk_iterations: int,
) -> DistanceResult:
    """Expanding Polytope Algorithm [van den Bergen 2001]: penetration depth, normal and witness points when
    0 ∈ D (not in the notes, which stop at §7.2.4's distance).

    1. Blow the final GJK simplex W (origin ≈ Σ λᵢ wᵢ) up to a tetrahedron: add support points s_D(±n) along
       directions n orthogonal to its affine hull until it is 3-dimensional. If D has no extent there (D is
       flat through the origin), the origin is on ∂D: depth 0, normal n, common point p₁ ≈ p₂ from λ.
    2. Loop on the polytope P ⊂ D (triangles oriented outwards, unit normals nⱼ, offsets dⱼ = ⟨nⱼ, aⱼ⟩ ≥ 0):
       take the face nearest to the origin (least dⱼ) and w = s_D(nⱼ). If ⟨nⱼ, w⟩ − dⱼ ≤ τ that face is on ∂D
       within τ: depth = dⱼ, normal = nⱼ, x* = dⱼ nⱼ. Otherwise add w: delete the faces that w sees
       (⟨nᵢ, w⟩ > dᵢ), and join w to the horizon (the edges of the deleted region that only one deleted face has).
    3. Witness points from the barycentric weights of x* in the final face: p₁ = Σ λᵢ s₁ᵢ, p₂ = Σ λᵢ s₂ᵢ, so
       x* = p₁ − p₂ and p₂ − p₁ = −depth · normal (coal's convention).

    P ⊂ D contains the origin, so the least face offset is a lower bound on the depth and h_D(nⱼ) = ⟨nⱼ, w⟩ an
    upper bound: when the budget ends first (``converged=False``; slow when ∂D is round all around the origin,
    e.g. nearly concentric spheres) the reported depth is the lower bound.
    """
    V, V1, V2 = [*W], [*W1], [*W2]  # polytope vertices in D and their pairs (s₁, s₂)

    def add_vertex(s: np.ndarray, s1: np.ndarray, s2: np.ndarray) -> int:
        V.append(s)
        V1.append(s1)
        V2.append(s2)
        return len(V) - 1

    evaluations = 0
    while len(V) < 4:
        for n in _orthonormal_complement(np.array(V)):
            s, s1, s2 = D.support(n)
            evaluations += 1
            if n @ (s - V[0]) > tol:
                add_vertex(s, s1, s2)
                break
        else:  # D is flat through the origin (up to τ): touching, depth 0
            n = _orthonormal_complement(np.array(V))[0]
            p1, p2 = lam @ W1, lam @ W2
            return DistanceResult(
                0.0, np.array([p1, p2]), n.copy(), gjk_iterations + evaluations, True, True, "gjk"
            )

    P = _Polytope(V)
    converged = broken = False
    face = P.closest_face()
    for _ in range(budget):
        n, d = P.planes[face]
        s, s1, s2 = D.support(n)
        evaluations += 1
        if n @ s - d <= tol:  # the face lies on ∂D within τ
            converged = True
            break
        triangle = P.faces[face]
        P.expand(face, add_vertex(s, s1, s2))
        nearest = P.closest_face()
        if P.planes[nearest][1] < d - tol:  # rounding broke the convexity of P: keep the last good face
            broken = True
            break
        face = nearest
    if broken:  # that face was deleted by the failed expansion: the weights of x* in its triangle, clipped
        idx = np.array(triangle)
        mu = _affine_projection(np.array([V[i] for i in idx]) - d * n)
        weights = np.ones(3) / 3 if mu is None else np.clip(mu, 0.0, None) / np.clip(mu, 0.0, None).sum()
    else:
        n, d = P.planes[face]
        weights, idx = P.barycentric(face)
    p1, p2 = weights @ np.array([V1[i] for i in idx]), weights @ np.array([V2[i] for i in idx])
    return DistanceResult(
        -max(d, 0.0), np.array([p1, p2]), n.copy(), gjk_iterations + evaluations, True, converged, "gjk"
    )


# ---------------------------------------------------------------------------------------------------------
# §7.1 The broad phase
# ---------------------------------------------------------------------------------------------------------
def _boxes(lower: Any, upper: Any) -> tuple[np.ndarray, np.ndarray]:
    """``lower`` and ``upper`` as finite float64 arrays of the same shape (N, 3) with lower ≤ upper."""
    lo = _validate._as_float_array(lower, "lower")  # refuses strings, bools and ragged rows
    n = lo.shape[0] if lo.ndim else 1
    lo = _validate.matrix(lo, (n, 3), "lower")
    hi = _validate.matrix(upper, (n, 3), "upper")
    bad = np.flatnonzero(np.any(lo > hi, axis=1))
    if bad.size:
        k = int(bad[0])
        raise InvalidArgument(
            f"lower must be ≤ upper on every axis; box {k} has lower {lo[k].tolist()} and upper "
            f"{hi[k].tolist()} ({bad.size} such boxes)"
        )
    return lo, hi


def naive_pairs(lower: Any, upper: Any) -> set[tuple[int, int]]:
    """All pairs (i, j), i < j, whose closed boxes overlap, by testing every pair (§7.1.4, the baseline).

    Args:
        lower, upper: (N, 3) corners of the world AABBs [m], lower ≤ upper.

    Row i is compared with rows i + 1 … N − 1 in one vectorised test, so the N(N − 1)/2 tests cost N numpy
    calls: about 0.15 s for N = 10 000 on one core (the quadratic cost is still there, in C).
    """
    lo, hi = _boxes(lower, upper)
    n = len(lo)
    lo_t, hi_t = np.ascontiguousarray(lo.T), np.ascontiguousarray(hi.T)  # one contiguous row per axis
    pairs: set[tuple[int, int]] = set()
    for i in range(n - 1):
        overlap = (lo_t[0, i] <= hi_t[0, i + 1 :]) & (lo_t[0, i + 1 :] <= hi_t[0, i])
        for axis in (1, 2):
            overlap &= (lo_t[axis, i] <= hi_t[axis, i + 1 :]) & (lo_t[axis, i + 1 :] <= hi_t[axis, i])
        pairs.update((i, j) for j in (np.flatnonzero(overlap) + (i + 1)).tolist())
    return pairs


def _sweep_axis(lo: np.ndarray, hi: np.ndarray) -> int:
    """The axis along which the box centres spread the most (largest variance): the fewest intervals overlap
    along it, so the sweep keeps the shortest active list."""
    if len(lo) < 2:
        return 0
    return int(np.argmax(np.var(0.5 * (lo + hi), axis=0)))


def _permutation(order: Any, n: int) -> np.ndarray:
    arr = np.asarray(order)
    if arr.shape != (n,):
        raise DimensionError("order", (n,), arr.shape)
    if arr.dtype.kind not in "iu":
        raise InvalidArgument(f"order: expected integer indices, received an array of dtype {arr.dtype}")
    arr = arr.astype(np.intp, copy=False)
    if n and (arr.min() < 0 or arr.max() >= n or not np.all(np.bincount(arr, minlength=n) == 1)):
        raise InvalidArgument(
            f"order: expected a permutation of 0 … {n - 1} (the order returned by the last call)"
        )
    return arr


def sweep_and_prune(
    lower: Any, upper: Any, *, axis: int | None = None, order: Any = None
) -> tuple[set[tuple[int, int]], np.ndarray]:
    """Sweep and Prune (§7.1.4; [Baraff 1992], [Cohen, Lin, Manocha, Ponamgi 1995]): the pairs (i, j), i < j,
    whose closed boxes overlap.

    Args:
        lower, upper: (N, 3) corners of the world AABBs [m], lower ≤ upper.
        axis: sweep axis 0, 1 or 2; ``None`` takes the axis of largest spread of the box centres.
        order: (N,) permutation returned by the previous call on the same objects (warm start, see below).

    Returns:
        ``(pairs, order)``: the set of overlapping pairs and the (N,) permutation that sorts the boxes by
        their lower end along the sweep axis (pass it back as ``order`` on the next call).

    The algorithm of the notes:

    1. **Sort** the interval endpoints along the sweep axis, starts before ends at equal coordinates (closed
       intervals: touching boxes overlap).
    2. **Sweep** them in order, keeping the *active list* of the intervals that have started and not ended.
       At the start of interval i, every active interval j overlaps i on the sweep axis (j started before i
       and has not ended), so only the two **other axes** are tested for the pair (i, j); i then joins the
       list. At the end of an interval it leaves the list.

    An end only removes its interval from the list, so instead of sorting the N ends with the N starts, this
    code drops from the list, at each start, the intervals whose end lies strictly before that start. The
    active list is the same at every start, and only the N starts are sorted.

    Temporal coherence: between two time steps the objects move a little, so the order of the previous step
    is almost the order of this one. Starting the sort from it (``order``) with a stable sort (numpy's
    timsort, which detects the sorted runs) costs about O(N) instead of O(N log N) (measured for N = 10 000:
    0.09 ms instead of 0.7 ms). The result never depends on ``order``, only the time does.

    Cost: O(N log N) for the sort plus O(N + K_axis) for the sweep, where K_axis is the number of pairs that
    overlap on the sweep axis alone. The notes warn that this degrades when many objects are *aligned* along
    the sweep axis: their intervals on that axis all overlap, the active list holds them all, and the sweep
    tests all N(N − 1)/2 pairs, as the naive method does. Measured (one core): unit boxes with the same
    x-interval, spaced along y, take 32 ms (N = 1 000) and 124 ms (N = 2 000: ×4, quadratic) swept along x,
    but 0.5 ms and 1 ms swept along y, the axis that ``axis=None`` picks. No axis helps when rows of objects
    lie along all three axes at once (a third of them along each): every sweep axis then has a crowded row.
    """
    lo, hi = _boxes(lower, upper)
    n = len(lo)
    axis = _sweep_axis(lo, hi) if axis is None else int(_validate.choice(axis, (0, 1, 2, None), "axis"))
    order = np.arange(n) if order is None else _permutation(order, n)

    # 1. Sort the starts along the axis, from the previous order (a stable sort of nearly sorted data).
    order = order[np.argsort(lo[order, axis], kind="stable")]

    # 2. Sweep: test each new interval against the active list on the two other axes (plain Python floats:
    #    the active list is short in a well-spread scene, where numpy's per-call cost would dominate).
    u, v = (k for k in range(3) if k != axis)
    start, end = lo[:, axis].tolist(), hi[:, axis].tolist()
    lo_u, hi_u, lo_v, hi_v = lo[:, u].tolist(), hi[:, u].tolist(), lo[:, v].tolist(), hi[:, v].tolist()
    pairs: set[tuple[int, int]] = set()
    active: list[int] = []
    for i in order.tolist():
        active = [j for j in active if end[j] >= start[i]]  # the intervals that ended before this start leave
        for j in active:
            if lo_u[j] <= hi_u[i] and lo_u[i] <= hi_u[j] and lo_v[j] <= hi_v[i] and lo_v[i] <= hi_v[j]:
                pairs.add((j, i) if j < i else (i, j))
        active.append(i)
    return pairs, order
