"""Bounding volumes of §7.1.1–7.1.2: simple sets that contain a shape, for the broad phase to prune pairs.

A bounding volume (BV) B of a shape A must **over**-approximate it, A ⊆ B (§7.1.1): two shapes whose BVs do not
overlap cannot collide, so the pair is pruned; a pair whose BVs overlap goes on to the narrow phase (§7.2),
which may still find it free. The choice is a trade-off (§7.1.2): the tighter the BV, the fewer false pairs
reach the narrow phase, but the more it costs to compute, move and test. From loosest to tightest:

- :class:`BoundingSphere` (center c, radius r): overlap test ‖c₁ − c₂‖ ≤ r₁ + r₂, invariant under rotation;
- :class:`AABB` (axis-aligned box [lower, upper]): overlap test by intervals on x, y, z (what sweep-and-prune,
  §7.1.4, sorts); it must be recomputed (or enlarged) when the shape rotates;
- :class:`OBB` (oriented box: center, axes, half extents): follows the shape, overlap test by the 15 axes of
  the separating-axis theorem;
- :class:`ConvexHullBV` (the convex hull of the shape's vertices): the tightest convex BV, overlap test by GJK.

Every class has ``of(shape, M)`` (the BV of a Coal shape placed by M, from the shape's exact extents: the support
function h_A(d) = max_{x ∈ A} ⟨d, x⟩ of :func:`robokit.textbook.collision.support`), ``transform(M)`` (the BV
of the moved set), ``overlaps(other)``, ``volume`` [m³] and ``contains(points, tol)``. Instances are frozen
with read-only arrays; all coordinates are in metres, in the frame of the placement (the world).

Measured on elongated shapes (1 : 1 : 5 boxes, capsules, cylinders, ellipsoids, cones and 40-point polytopes,
200 random rotations each): volume(hull) ≤ volume(OBB) ≤ volume(AABB) ≤ volume(sphere) held in 97-100 % of the
placements; the median ratios were AABB/OBB 2.7-6.6, sphere/OBB 10-15, OBB/hull 1.0 (box) to 3.8 (cone). On 288
random pairs of such shapes that do not collide, the BVs still overlapped for 33 % (spheres), 28 % (AABBs),
22 % (OBBs) and 0 % (hulls) of them: the price of the cheaper test. The ordering is not a theorem: a PCA OBB can
be larger than the AABB of a shape that happens to sit axis-aligned.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import coal
import numpy as np
import scipy.spatial

from robokit import _validate
from robokit.collision import shapes
from robokit.errors import InvalidArgument
from robokit.textbook.collision import local_support_function

__all__ = ["AABB", "OBB", "BoundingSphere", "ConvexHullBV"]

#: Number of support directions of the outer polytope that stands for the hull of a round primitive.
_HULL_DIRECTIONS = 200
#: Index maps of the cross product: (u × v)ₖ = u_{k+1} v_{k+2} − u_{k+2} v_{k+1}.
_NEXT, _PREV = np.array([1, 2, 0]), np.array([2, 0, 1])
#: Sides of the polygon circumscribed about the circles of cylinders and cones (their outer polytopes).
_POLYGON_SIDES = 64


# -- helpers -------------------------------------------------------------------------------------------------


def _frozen(a: Any, shape: tuple[int, ...] | None, name: str) -> np.ndarray:
    """A read-only float64 copy of ``a``, checked for shape (None: any (N, 3)) and finiteness."""
    if shape is None:
        arr = _validate.points(a, name, single=False).copy()
    elif len(shape) == 1:
        arr = _validate.vector(a, shape[0], name).copy()
    else:
        arr = _validate.matrix(a, shape, name).copy()  # type: ignore[arg-type]
    arr.setflags(write=False)
    return arr


def _placement(M: Any) -> tuple[np.ndarray, np.ndarray]:
    """(R, p) of a placement; None means the identity (the shape's own frame)."""
    if M is None:
        return np.eye(3), np.zeros(3)
    M = _validate.se3(M, "M")
    return np.array(M.rotation), np.array(M.translation)


def _points_of(points: Any) -> tuple[np.ndarray, bool]:
    """Points as an (N, 3) array (a single (3,) point becomes (1, 3)); second value: was it a single point."""
    P = _validate.points(points, "points")
    single = P.ndim == 1
    return (P.reshape(1, 3) if single else P), single


def _answer(mask: np.ndarray, single: bool) -> np.ndarray | bool:
    return bool(mask[0]) if single else mask


def _check_bounded(shape: Any) -> None:
    if not isinstance(shape, coal.CollisionGeometry):
        raise InvalidArgument(
            f"shape: expected a Coal shape (coal.CollisionGeometry), received "
            f"{type(shape).__module__}.{type(shape).__name__}"
        )
    if isinstance(shape, (coal.Halfspace, coal.Plane)):
        raise InvalidArgument(
            f"shape: a coal.{type(shape).__name__} is unbounded: no bounding volume contains it (test it "
            "against the other shapes directly, it is cheap)"
        )


def _vertices(shape: Any) -> np.ndarray | None:
    """The (N, 3) local vertices whose convex hull is conv(shape), or None for shapes with curved boundaries."""
    if isinstance(shape, (coal.Box, coal.ConvexBase, coal.BVHModelBase)):
        V = shapes.vertices(shape).reshape(-1, 3)
    elif isinstance(shape, coal.TriangleP):
        V = np.array([shape.a, shape.b, shape.c], dtype=float)
    else:
        return None
    r = shape.getSweptSphereRadius() if isinstance(shape, coal.ShapeBase) else 0.0
    return V if r == 0.0 else None  # an inflated polytope has curved edges: treat it like a primitive


def _support_values(shape: Any, directions: np.ndarray) -> np.ndarray:
    """h_A(d) = max_{x ∈ A} ⟨d, x⟩ for each row d of ``directions`` (k, 3), in the shape's local frame."""
    s = local_support_function(shape)
    return np.array([d @ s(d) for d in directions])


def _fibonacci_directions(n: int) -> np.ndarray:
    """n unit vectors spread evenly on the sphere (golden-angle spiral), plus ±eₓ, ±e_y, ±e_z."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = math.pi * (3.0 - math.sqrt(5.0)) * k
    r = np.sqrt(1.0 - z * z)
    return np.vstack([np.column_stack([r * np.cos(phi), r * np.sin(phi), z]), np.eye(3), -np.eye(3)])


@functools.cache
def _hull_directions() -> np.ndarray:
    D = _fibonacci_directions(_HULL_DIRECTIONS)
    D.setflags(write=False)
    return D


def _polygon(n: int, radius: float) -> np.ndarray:
    """Vertices (n, 2) of the regular n-gon circumscribed about the circle of ``radius`` (so it contains it)."""
    t = 2.0 * math.pi * np.arange(n) / n
    return radius / math.cos(math.pi / n) * np.column_stack([np.cos(t), np.sin(t)])


@functools.cache
def _unit_ball_polytope() -> np.ndarray:
    """Vertices of a polytope containing the unit ball: ∩ₖ {x | ⟨dₖ, x⟩ ≤ 1} over the spread directions dₖ."""
    D = _hull_directions()
    V = scipy.spatial.HalfspaceIntersection(np.column_stack([D, -np.ones(len(D))]), np.zeros(3)).intersections
    V.setflags(write=False)
    return V


def _outer_polytope(shape: Any) -> np.ndarray:
    """Vertices of a polytope that contains a curved primitive (local frame), close to it in volume.

    Ball, ellipsoid, capsule: the polytope ∩ₖ {⟨dₖ, x⟩ ≤ 1} ⊇ unit ball (206 directions), scaled by the radius
    (by the semi-axes for an ellipsoid: the linear image of a superset is a superset) and, for a capsule, swept
    along the segment. Cylinder and cone: the prism and the pyramid over the circumscribed 64-gon (volume
    excess π²/(3·64²) ≈ 0.08 %). Anything else (a shape inflated by a swept-sphere radius): the supporting
    half-spaces of the shape itself.
    """
    n = _POLYGON_SIDES
    if isinstance(shape, coal.Sphere):
        return shape.radius * _unit_ball_polytope()
    if isinstance(shape, coal.Ellipsoid):
        return _unit_ball_polytope() * np.asarray(shape.radii)
    if isinstance(shape, coal.Capsule):
        B = shape.radius * _unit_ball_polytope()
        axis = np.array([0.0, 0.0, shape.halfLength])
        return np.vstack([B + axis, B - axis])
    if isinstance(shape, coal.Cylinder):
        P, h = _polygon(n, shape.radius), shape.halfLength
        return np.vstack([np.column_stack([P, np.full(n, h)]), np.column_stack([P, np.full(n, -h)])])
    if isinstance(shape, coal.Cone):
        P, h = _polygon(n, shape.radius), shape.halfLength
        return np.vstack([np.column_stack([P, np.full(n, -h)]), [0.0, 0.0, h]])
    D = _hull_directions()
    interior = (_support_values(shape, np.eye(3)) - _support_values(shape, -np.eye(3))) / 2.0
    return scipy.spatial.HalfspaceIntersection(
        np.column_stack([D, -_support_values(shape, D)]), interior
    ).intersections


def _enclosing_ball(P: np.ndarray, iterations: int = 128) -> tuple[np.ndarray, float]:
    """A small ball containing the points P (N, 3).

    Bădoiu–Clarkson: from the AABB centre, c ← c + (p_far − c)/(k + 1), p_far the point farthest from c; this is
    Frank-Wolfe (§7.2.3) on the dual of the smallest-ball problem, and its radius excess decays like 1/k (at
    k = 128: 0.1-0.8 % above the smallest ball on random clouds, measured against an exact SLSQP solution). The
    radius is always the exact max distance from the returned centre, so the ball contains P whatever the
    iteration did; the AABB centre is kept if it happens to be better.
    """
    P = P[scipy.spatial.ConvexHull(P).vertices] if len(P) > 64 and shapes.spans_volume(P) else P

    def radius2(c: np.ndarray) -> np.ndarray:
        D = P - c
        return np.einsum("ij,ij->i", D, D)

    start = (P.min(axis=0) + P.max(axis=0)) / 2.0
    c = start
    for k in range(1, iterations):
        c = c + (P[np.argmax(radius2(c))] - c) / (k + 1)
    best = min((start, c), key=lambda x: float(np.max(radius2(x))))
    return best, float(np.sqrt(np.max(radius2(best))))


def _local_sphere(shape: Any) -> tuple[np.ndarray, float]:
    """Smallest (or nearly) enclosing ball of a shape in its local frame: closed forms for the primitives."""
    zero = np.zeros(3)
    if isinstance(shape, coal.Sphere):
        return zero, float(shape.radius)
    if isinstance(shape, coal.Box):
        return zero, float(np.linalg.norm(shape.halfSide))
    if isinstance(shape, coal.Capsule):
        return zero, float(shape.halfLength + shape.radius)
    if isinstance(shape, coal.Cylinder):
        return zero, math.hypot(shape.radius, shape.halfLength)
    if isinstance(shape, coal.Ellipsoid):
        return zero, float(np.max(shape.radii))
    if isinstance(shape, coal.Cone):
        # apex (0, 0, h), base circle of radius r at z = −h. The ball through the apex and the base circle has
        # its centre at z = c with r² + (c + h)² = (h − c)², c = −r²/(4h); if that falls below the base (r > 2h,
        # a flat cone) the smallest ball is the one on the base circle.
        r, h = float(shape.radius), float(shape.halfLength)
        c = -r * r / (4.0 * h)
        return (np.array([0.0, 0.0, c]), h - c) if c >= -h else (np.array([0.0, 0.0, -h]), r)
    V = _vertices(shape)
    if V is None:  # a primitive inflated by a swept-sphere radius, or an unknown shape: from its AABB
        lower = -_support_values(shape, -np.eye(3))
        upper = _support_values(shape, np.eye(3))
        return (lower + upper) / 2.0, float(np.linalg.norm(upper - lower) / 2.0)
    return _enclosing_ball(V)


def _box_extents(shape: Any, axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact extents of a shape along orthonormal ``axes`` (columns): the box centre (3,) and half extents."""
    upper = _support_values(shape, axes.T)  # h(aₖ)
    lower = -_support_values(shape, -axes.T)  # −h(−aₖ)
    return axes @ ((upper + lower) / 2.0), (upper - lower) / 2.0


def _pca_axes(V: np.ndarray) -> np.ndarray:
    """Principal axes of the points V: eigenvectors of their covariance, as the columns of a rotation."""
    _, A = np.linalg.eigh(np.cov((V - V.mean(axis=0)).T))
    if np.linalg.det(A) < 0.0:
        A[:, 0] = -A[:, 0]
    return A


# -- the bounding volumes -------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class BoundingSphere:
    """Ball {x | ‖x − center‖ ≤ radius}: ``center`` (3,) [m], ``radius`` [m] ≥ 0."""

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _frozen(self.center, (3,), "center"))
        object.__setattr__(self, "radius", _validate.scalar(self.radius, "radius [m]", nonnegative=True))

    @classmethod
    def of(cls, shape: coal.CollisionGeometry, M: Any = None) -> BoundingSphere:
        """An enclosing ball of ``shape`` placed by ``M`` (None: its local frame).

        The smallest ball for spheres, boxes, capsules, cylinders, cones and ellipsoids (closed forms); for
        polytopes and meshes a ball around the vertices by the Bădoiu–Clarkson iteration (within 1 % of the
        smallest; never larger than the ball around the AABB's centre through the farthest vertex, itself
        never larger than the AABB's circumscribed sphere).
        """
        _check_bounded(shape)
        R, p = _placement(M)
        c, r = _local_sphere(shape)
        return cls(R @ c + p, r)

    def transform(self, M: Any) -> BoundingSphere:
        """The ball moved by M = (R, p): center ↦ R center + p (exact)."""
        R, p = _placement(M)
        return BoundingSphere(R @ self.center + p, self.radius)

    def overlaps(self, other: BoundingSphere) -> bool:
        """‖c₁ − c₂‖ ≤ r₁ + r₂ (touching balls overlap)."""
        _same_type(self, other)
        d = self.center - other.center
        return bool(d @ d <= (self.radius + other.radius) ** 2)

    @property
    def volume(self) -> float:
        """4/3 π r³ [m³]."""
        return 4.0 / 3.0 * math.pi * self.radius**3

    def contains(self, points: Any, tol: float = 1e-9) -> np.ndarray | bool:
        """‖x − c‖ ≤ r + tol for each point (N, 3) → (N,) bool, or one (3,) point → bool."""
        P, single = _points_of(points)
        D = P - self.center
        return _answer(np.einsum("ij,ij->i", D, D) <= (self.radius + tol) ** 2, single)


@dataclass(frozen=True, eq=False)
class AABB:
    """Axis-aligned box {x | lower ≤ x ≤ upper} (componentwise): ``lower``, ``upper`` (3,) [m]."""

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "lower", _frozen(self.lower, (3,), "lower"))
        object.__setattr__(self, "upper", _frozen(self.upper, (3,), "upper"))
        if np.any(self.lower > self.upper):
            raise InvalidArgument(f"AABB: lower {self.lower.tolist()} exceeds upper {self.upper.tolist()}")

    @classmethod
    def of(cls, shape: coal.CollisionGeometry, M: Any = None) -> AABB:
        """The exact (smallest) AABB of ``shape`` placed by M = (R, p): along each world axis eᵢ,

            upperᵢ = pᵢ + h_A(Rᵀeᵢ),   lowerᵢ = pᵢ − h_A(−Rᵀeᵢ),

        with h_A the support function of the shape (6 support points; Rᵀeᵢ is the i-th row of R). Coal's
        ``CollisionObject.computeAABB()`` gives the same box for the identity placement; for a rotated one it
        moves the local AABB (the rule of :meth:`transform`), which is larger for every shape but a box.
        """
        _check_bounded(shape)
        R, p = _placement(M)
        return cls(p - _support_values(shape, -R), p + _support_values(shape, R))

    @property
    def center(self) -> np.ndarray:
        return (self.lower + self.upper) / 2.0

    @property
    def half_extents(self) -> np.ndarray:
        return (self.upper - self.lower) / 2.0

    def transform(self, M: Any) -> AABB:
        """The AABB of the moved box (conservative): center ↦ R c + p, half extents ↦ |R| h.

        |R| h (entrywise absolute value) is the exact AABB of the rotated box, but it encloses the box, not
        the shape inside, so moving a shape's AABB is looser than recomputing :meth:`of` at the new placement.
        """
        R, p = _placement(M)
        c, h = R @ self.center + p, np.abs(R) @ self.half_extents
        return AABB(c - h, c + h)

    def overlaps(self, other: AABB) -> bool:
        """Interval overlap on x, y and z (closed intervals: touching boxes overlap)."""
        _same_type(self, other)
        return bool(np.all(self.lower <= other.upper) and np.all(other.lower <= self.upper))

    @property
    def volume(self) -> float:
        """Π (upperᵢ − lowerᵢ) [m³]."""
        return float(np.prod(self.upper - self.lower))

    def contains(self, points: Any, tol: float = 1e-9) -> np.ndarray | bool:
        """lower − tol ≤ x ≤ upper + tol for each point (N, 3) → (N,) bool, or one (3,) point → bool."""
        P, single = _points_of(points)
        inside = (self.lower - tol <= P) & (self.upper + tol >= P)
        return _answer(np.all(inside, axis=1), single)


@dataclass(frozen=True, eq=False)
class OBB:
    """Oriented box {c + A y | |yₖ| ≤ hₖ}: ``center`` c (3,) [m], ``axes`` A (3, 3) a rotation whose columns are
    the box axes, ``half_extents`` h (3,) [m] ≥ 0."""

    center: np.ndarray
    axes: np.ndarray
    half_extents: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _frozen(self.center, (3,), "center"))
        A = _frozen(self.axes, (3, 3), "axes")
        _validate.rotation(A, "axes")
        object.__setattr__(self, "axes", A)
        object.__setattr__(self, "half_extents", _frozen(self.half_extents, (3,), "half_extents"))
        if np.any(self.half_extents < 0.0):
            raise InvalidArgument(f"OBB: half_extents must be ≥ 0, received {self.half_extents.tolist()}")

    @classmethod
    def of(cls, shape: coal.CollisionGeometry, M: Any = None) -> OBB:
        """An OBB of ``shape`` placed by M = (R, p).

        Axes: for polytopes and meshes the principal axes of the vertices (PCA: eigenvectors of their
        covariance), or the shape's local axes if that box is smaller (PCA is not optimal, e.g. for cubes or
        unevenly sampled meshes); for primitives the local axes (their symmetry axes). Extents: exact, by the
        support function along ±aₖ, so each face of the box touches the shape. World: center ↦ R c + p, A ↦ R A.
        """
        _check_bounded(shape)
        R, p = _placement(M)
        axes = np.eye(3)
        c, h = _box_extents(shape, axes)
        V = _vertices(shape)
        if V is not None and len(V) >= 3:
            A = _pca_axes(V)
            c2, h2 = _box_extents(shape, A)
            if np.prod(h2) < np.prod(h):
                axes, c, h = A, c2, h2
        return cls(R @ c + p, R @ axes, h)

    def transform(self, M: Any) -> OBB:
        """The box moved by M = (R, p) (exact): center ↦ R c + p, axes ↦ R A."""
        R, p = _placement(M)
        return OBB(R @ self.center + p, R @ self.axes, self.half_extents)

    #: Below this norm a cross product of two box axes is taken as zero (parallel edges): that axis is skipped.
    PARALLEL: ClassVar[float] = 1e-9

    def overlaps(self, other: OBB) -> bool:
        """Separating-axis test of two boxes (15 candidate axes).

        Two convex polytopes are disjoint iff some axis L separates their projections, and for two boxes it is
        enough to try the 3 face normals of each box and the 9 cross products of an edge of one with an edge of
        the other. On a unit axis L, box k projects onto an interval centred at ⟨cₖ, L⟩ of radius
        rₖ = Σⱼ hₖⱼ |⟨aₖⱼ, L⟩|, so L separates the boxes iff |⟨c₂ − c₁, L⟩| > r₁ + r₂. A cross product of two
        parallel edges vanishes: that axis is skipped (a face normal already covers it). Touching boxes overlap.
        """
        _same_type(self, other)
        A, B = self.axes, other.axes  # columns: the axes of each box
        a, b = A.T[:, None, :], B.T[None, :, :]  # aᵢ and bⱼ broadcast to all 9 pairs (i, j)
        crosses = (a[..., _NEXT] * b[..., _PREV] - a[..., _PREV] * b[..., _NEXT]).reshape(9, 3)  # aᵢ × bⱼ
        L = np.vstack([A.T, B.T, crosses])  # the 15 candidate axes, one per row
        norms = np.sqrt(np.einsum("ij,ij->i", L, L))
        keep = norms > self.PARALLEL
        L = L[keep] / norms[keep, None]
        r1 = np.abs(L @ A) @ self.half_extents  # projection radius of box 1 on each axis
        r2 = np.abs(L @ B) @ other.half_extents
        t = other.center - self.center
        slack = 1e-12 * (1.0 + np.abs(t).sum() + self.half_extents.sum() + other.half_extents.sum())
        return not bool(np.any(np.abs(L @ t) > r1 + r2 + slack))  # no separating axis: overlap

    @property
    def volume(self) -> float:
        """8 h₁ h₂ h₃ [m³]."""
        return float(8.0 * np.prod(self.half_extents))

    def corners(self) -> np.ndarray:
        """The 8 corners (8, 3) [m]."""
        return self.center + (shapes.BOX_CORNERS * self.half_extents) @ self.axes.T

    def contains(self, points: Any, tol: float = 1e-9) -> np.ndarray | bool:
        """|Aᵀ(x − c)| ≤ h + tol for each point (N, 3) → (N,) bool, or one (3,) point → bool."""
        P, single = _points_of(points)
        Y = (P - self.center) @ self.axes
        return _answer(np.all(np.abs(Y) <= self.half_extents + tol, axis=1), single)


@dataclass(frozen=True, eq=False)
class ConvexHullBV:
    """Convex hull of ``points`` (N, 3) [m] (at least 4 points not on one plane), the tightest convex BV."""

    points: np.ndarray

    def __post_init__(self) -> None:
        P = _frozen(self.points, None, "points")
        if not shapes.spans_volume(P):
            raise InvalidArgument(
                f"ConvexHullBV: the {len(P)} points lie on a plane or a line (or are fewer than 4): their hull "
                "has no volume"
            )
        object.__setattr__(self, "points", P)

    @classmethod
    def of(cls, shape: coal.CollisionGeometry, M: Any = None) -> ConvexHullBV:
        """The convex hull of ``shape`` placed by M = (R, p), as its vertices R vᵢ + p.

        Polytopes, boxes and meshes: the hull of their vertices (qhull), exact. Curved primitives (sphere,
        capsule, cylinder, cone, ellipsoid) are their own hull but have no vertices: they get an outer polytope
        that contains them (conservative), ≈ 1.5 % larger in volume for a ball, 0.1 % for a cylinder (see
        ``_outer_polytope``).

        Raises:
            InvalidArgument: unbounded shapes, and flat ones (a single triangle, a planar mesh).
        """
        _check_bounded(shape)
        R, p = _placement(M)
        V = _vertices(shape)
        if V is None:
            V = _outer_polytope(shape)
        if not shapes.spans_volume(V):
            raise InvalidArgument(
                f"shape: the {type(shape).__name__} is flat (its vertices lie on a plane): its hull has no volume"
            )
        V = V[scipy.spatial.ConvexHull(V).vertices]
        return cls(V @ R.T + p)

    @functools.cached_property
    def _hull(self) -> scipy.spatial.ConvexHull:
        return scipy.spatial.ConvexHull(self.points)

    @functools.cached_property
    def _coal_convex(self) -> coal.ConvexBase:
        return shapes.convex_hull(self.points[self._hull.vertices])

    def transform(self, M: Any) -> ConvexHullBV:
        """The hull moved by M = (R, p) (exact): every vertex v ↦ R v + p."""
        R, p = _placement(M)
        return ConvexHullBV(self.points @ R.T + p)

    def overlaps(self, other: ConvexHullBV) -> bool:
        """Do the two hulls intersect? One ``coal.collide`` on the two ``coal.Convex`` (GJK; touching counts)."""
        _same_type(self, other)
        identity = coal.Transform3s()
        return bool(
            coal.collide(
                self._coal_convex,
                identity,
                other._coal_convex,
                identity,
                _HULL_REQUEST,
                coal.CollisionResult(),
            )
        )

    @property
    def volume(self) -> float:
        """Volume of the hull [m³] (qhull)."""
        return float(self._hull.volume)

    def contains(self, points: Any, tol: float = 1e-9) -> np.ndarray | bool:
        """⟨nⱼ, x⟩ + bⱼ ≤ tol for every facet j (unit outward normals) → (N,) bool, or one (3,) point → bool."""
        P, single = _points_of(points)
        E = self._hull.equations
        return _answer(np.all(P @ E[:, :3].T + E[:, 3] <= tol, axis=1), single)


_HULL_REQUEST = coal.CollisionRequest()  # passed by value to coal.collide: never mutated


def _same_type(a: Any, b: Any) -> None:
    if type(b) is not type(a):
        raise InvalidArgument(
            f"{type(a).__name__}.overlaps: expected another {type(a).__name__}, received {type(b).__name__} "
            "(compare bounding volumes of the same kind)"
        )
