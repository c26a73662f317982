"""The narrow phase of §7.2: distance, witness points and contacts of one pair of shapes, on Coal.

Given two shapes A₁, A₂ placed by ⁰M₁, ⁰M₂, the narrow phase solves the minimum-norm-point problem of §7.2.1–7.2.2

    d(A₁, A₂) = min_{x₁ ∈ A₁, x₂ ∈ A₂} ‖x₁ − x₂‖ = min_{x ∈ D} ‖x‖,   D = A₁ − A₂ (Minkowski difference),

and, when the shapes overlap (0 ∈ D), the penetration depth: the shortest translation that separates them. Both
are reported as one **signed** distance: d > 0 separated, d < 0 penetrating (depth −d, found by EPA), as in Coal 3.

- :func:`distance`: signed distance, witness points, normal and GJK iteration count. ``method="coal"`` (the fast
  path, GJK + EPA in C++, or a closed form for some pairs), ``"gjk"`` (§7.2.4) or ``"frank_wolfe"`` (§7.2.3), the
  latter two from :mod:`robokit.textbook.collision` (numpy, convex shapes only).
- :func:`collide`: the boolean test with contact points, ``coal.collide`` with a security margin.

Conventions (Coal's, checked in the tests): ``points[0]`` ∈ A₁ and ``points[1]`` ∈ A₂ are the witness points in
the world frame, ``normal`` is the unit vector from shape 1 towards shape 2, and ``points[1] − points[0] = d · normal``
(so for d < 0 the witness points are the two ends of the penetration segment, and moving shape 2 by −d·normal
brings the shapes into contact).

GJK variants (``gjk_variant``): ``"default"`` ([Gilbert, Johnson, Keerthi 1988]), ``"polyak"`` and
``"nesterov"`` (the momentum accelerations of GJK of [Montaut et al. 2022], in which the support direction
averages the past iterates, the way Frank-Wolfe can be accelerated). Coal's own documentation pairs the
accelerated variants with the duality-gap convergence criterion; on Coal 3.0.3 we measured that this is not needed (300 random pairs of boxes, ellipsoids, cylinders,
cones, capsules and 30-point polytopes, tolerance 1e-6): with Coal's default criterion, which stops once
‖x_k‖ − max_j ⟨d_j, w_j⟩/‖d_j‖ ≤ ε(1 + ‖x_k‖) (the best separating plane found so far, a valid lower bound on
‖x*‖ whichever directions the momentum picks), all three variants agree with each other to 1.2e-6, while the
duality-gap criterion needs 50-70 % more iterations ("relative" type) or, with the "absolute" type, only bounds
‖x* − x_k‖² ≤ ε, so the distance is accurate to √ε ≈ 1e-3 only (and "hybrid" + "absolute" misclassified 5 of
the 300 pairs). robokit therefore keeps Coal's default criterion for every variant. On these small shapes Polyak
saves 5-15 % of the iterations and Nesterov costs more: mean GJK iterations over 200 separated pairs (default / Polyak / Nesterov) were
6.3 / 5.7 / 6.7 for 60-point polytopes, 9.9 / 8.7 / 11.9 for ellipsoids, 7.0 / 5.9 / 16.3 for capsule–ellipsoid.
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.shapes import is_bounded, is_convex
from robokit.errors import InvalidArgument
from robokit.textbook import collision as textbook
from robokit.textbook.collision import DistanceResult

__all__ = [
    "GJK_VARIANTS",
    "METHODS",
    "CollisionResult",
    "Contact",
    "DistanceResult",
    "collide",
    "distance",
]

#: Names accepted by ``distance(method=...)``.
METHODS: tuple[str, ...] = ("coal", "gjk", "frank_wolfe")
#: Names accepted by ``distance(gjk_variant=...)`` and the Coal variant each one selects.
GJK_VARIANTS: dict[str, coal.GJKVariant] = {
    "default": coal.GJKVariant.DefaultGJK,
    "polyak": coal.GJKVariant.PolyakAcceleration,
    "nesterov": coal.GJKVariant.NesterovAcceleration,
}

_COAL_GJK_TOLERANCE = coal.DistanceRequest().gjk_tolerance  # 1e-6
_COAL_GJK_MAX_ITERATIONS = coal.DistanceRequest().gjk_max_iterations  # 128

#: |distance| at or above this is Coal's failure sentinel (it returns −max(double) when EPA fails).
_FAILED = 1e300

_G = coal.NODE_TYPE
#: Pairs for which Coal 3.0.3 computes the distance in closed form, without GJK (its shape-shape dispatch
#: table; checked in the tests: a GJK budget of 1 iteration does not change their answer). Any pair with a
#: plane or a half-space is also closed form.
_CLOSED_FORM_PAIRS = frozenset(
    frozenset(pair)
    for pair in [
        (_G.GEOM_BOX, _G.GEOM_SPHERE),
        (_G.GEOM_SPHERE, _G.GEOM_SPHERE),
        (_G.GEOM_SPHERE, _G.GEOM_CAPSULE),
        (_G.GEOM_SPHERE, _G.GEOM_CYLINDER),
        (_G.GEOM_SPHERE, _G.GEOM_TRIANGLE),
        (_G.GEOM_CAPSULE, _G.GEOM_CAPSULE),
        (_G.GEOM_TRIANGLE, _G.GEOM_TRIANGLE),
    ]
)
_FLAT_TYPES = frozenset({_G.GEOM_PLANE, _G.GEOM_HALFSPACE})


@dataclass(frozen=True, eq=False)
class Contact:
    """One contact of :func:`collide` (world frame, read-only arrays).

    Attributes:
        position: (3,) contact point [m]: the midpoint of the two witness points.
        normal: (3,) unit normal from shape 1 towards shape 2.
        penetration_depth: Coal's signed value [m]: < 0 when the shapes overlap (−depth), ≥ 0 when they are
            apart but closer than the security margin. It equals the signed distance of :func:`distance`.
        points: (2, 3) witness points on shape 1 and on shape 2.
    """

    position: np.ndarray
    normal: np.ndarray
    penetration_depth: float
    points: np.ndarray


@dataclass(frozen=True, eq=False)
class CollisionResult:
    """Result of :func:`collide`: ``in_collision`` and up to ``max_contacts`` :class:`Contact` (empty if free)."""

    in_collision: bool
    contacts: tuple[Contact, ...]


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _check_shape(shape: Any, name: str) -> None:
    if not isinstance(shape, coal.CollisionGeometry):
        raise InvalidArgument(
            f"{name}: expected a Coal shape (coal.CollisionGeometry: coal.Box, coal.Sphere, ..., or one made by "
            f"robokit.collision.shapes), received {type(shape).__module__}.{type(shape).__name__}"
        )


@functools.lru_cache(maxsize=64)
def _distance_request(
    variant: coal.GJKVariant, tolerance: float, max_iterations: int
) -> coal.DistanceRequest:
    """A DistanceRequest per configuration, built once. ``coal.distance`` takes it by value (a copy): never mutated."""
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_variant = variant
    req.gjk_tolerance = tolerance
    req.gjk_max_iterations = max_iterations
    return req


@functools.lru_cache(maxsize=64)
def _collision_request(margin: float, max_contacts: int) -> coal.CollisionRequest:
    req = coal.CollisionRequest()
    req.enable_contact = True
    req.security_margin = margin
    req.num_max_contacts = max_contacts
    return req


_GUESS = np.array([1.0, 0.0, 0.0])  # the initial direction of GJK in coal (GJKInitialGuess.DefaultGuess)
_HINT = np.zeros(2, dtype=np.int32)  # support-function warm start: none (a fresh solver per coal.distance)
_scratch = threading.local()  # one MinkowskiDiff + GJK per thread: reused, never shared between threads


_RUNS_GJK: dict[tuple[type, type], bool] = {}  # filled on first use: a Coal class has one node type


def _runs_gjk(shape1: coal.CollisionGeometry, shape2: coal.CollisionGeometry) -> bool:
    """Does ``coal.distance`` solve this pair with one GJK (not a closed form, not a mesh traversal)?"""
    key = (type(shape1), type(shape2))
    runs = _RUNS_GJK.get(key)
    if runs is None:
        node1, node2 = shape1.getNodeType(), shape2.getNodeType()
        runs = _RUNS_GJK[key] = (
            shape1.getObjectType() == coal.OT_GEOM  # meshes, octrees, height fields: one GJK per leaf pair
            and shape2.getObjectType() == coal.OT_GEOM
            and node1 not in _FLAT_TYPES
            and node2 not in _FLAT_TYPES
            and frozenset((node1, node2)) not in _CLOSED_FORM_PAIRS
        )
    return runs


def _gjk_iterations(
    shape1: coal.CollisionGeometry,
    M1: pin.SE3,
    shape2: coal.CollisionGeometry,
    M2: pin.SE3,
    variant: coal.GJKVariant,
    tolerance: float,
    max_iterations: int,
) -> tuple[int, bool]:
    """Re-run the GJK that ``coal.distance`` runs (same Minkowski difference, guess, variant, criterion and
    budget) and read its counter; returns (iterations, converged). About 1-2 µs."""
    try:
        md, solvers = _scratch.md, _scratch.solvers
    except AttributeError:
        md, solvers = _scratch.md, _scratch.solvers = coal.MinkowskiDiff(), {}
    key = (variant, tolerance, max_iterations)
    gjk = solvers.get(key)
    if gjk is None:
        if len(solvers) > 64:
            solvers.clear()
        gjk = solvers[key] = coal.GJK(max_iterations, tolerance)
        gjk.gjk_variant = variant
        gjk.convergence_criterion = coal.GJKConvergenceCriterion.Default
        gjk.convergence_criterion_type = coal.GJKConvergenceCriterionType.Relative
        gjk.setDistanceEarlyBreak(np.finfo(float).max)  # a distance query never stops early
    md.set(shape1, shape2, M1, M2, False)  # False: supports of the cores, radii added after (as coal does)
    status = gjk.evaluate(md, _GUESS, _HINT)  # evaluate re-initialises the solver: no reset needed
    return gjk.getNumIterations(), status != coal.GJKStatus.Failed


def distance(
    shape1: coal.CollisionGeometry,
    M1: pin.SE3,
    shape2: coal.CollisionGeometry,
    M2: pin.SE3,
    *,
    method: str = "coal",
    gjk_variant: str = "default",
    tolerance: float | None = None,
    max_iterations: int | None = None,
) -> DistanceResult:
    """Signed distance between two placed shapes, with witness points and normal (§7.2.1–7.2.4).

    Args:
        shape1, shape2: Coal shapes (primitives, polytopes, or triangle meshes for ``method="coal"``).
        M1, M2: their placements ⁰M₁, ⁰M₂ in the world (``pin.SE3`` or 4×4 homogeneous matrices).
        method: ``"coal"`` (fast, C++), ``"gjk"`` (textbook §7.2.4) or ``"frank_wolfe"`` (textbook §7.2.3).
        gjk_variant: ``"default"``, ``"polyak"`` or ``"nesterov"`` (``method="coal"`` only; see the module doc).
        tolerance: convergence tolerance [m] of GJK (default 1e-6 for Coal, the textbook function's own
            default otherwise). Coal's EPA keeps its tolerance of 1e-6: tighter EPA tolerances (1e-8) make
            Coal 3.0.3's EPA fail on some box–cylinder pairs (it then returns −max(double)).
        max_iterations: GJK iteration budget (Coal default 128; EPA keeps its own budget of 64).

    Returns:
        :class:`DistanceResult` (defined in :mod:`robokit.textbook.collision`: the one result type of the
        textbook ``gjk``/``frank_wolfe`` and of this function; ``method`` says which ran). With
        ``method="coal"``, ``iterations`` is the value of Coal's GJK iteration counter (``GJK.getNumIterations``) for the run ``coal.distance`` makes on this pair: a GJK with the same
        Minkowski difference (the cores of spheres and capsules, radii added at the end), initial direction
        (1, 0, 0), variant, tolerance and budget is re-run on the side (about 1.5 µs) and its counter read.
        One iteration is one support call on D followed by one simplex projection; the last support call, in
        which the convergence test passes, is not counted (nor is the pass in which an accelerated variant
        falls back to plain GJK), nor are the EPA iterations that follow when the shapes overlap (Coal 3.0.3
        does not bind its EPA). ``iterations`` is 0 when no single GJK runs: pairs Coal solves in closed form (sphere–sphere, sphere–box, sphere–capsule, sphere–cylinder,
        capsule–capsule, anything with a plane or a half-space) and meshes (one GJK per pair of triangles that
        survives the bounding-volume tests). With the textbook methods it is that function's own count.

    Meshes (``coal.BVHModel``) are triangle soups for Coal: the distance is between surfaces, ≈ 0 (not a depth)
    when the surfaces cross, and a shape wholly inside a closed mesh is at a positive distance.

    Raises:
        InvalidArgument: a shape that is not a Coal geometry; a non-convex shape with a textbook method (take
            the convex hull, ``robokit.collision.shapes.convex_hull_of(mesh)``, or use ``method="coal"``); an
            unknown method or variant (the message lists the choices); a tolerance ≤ 0 or a budget < 1.
        DimensionError, NonFiniteInput, NotARotation: a bad placement.
    """
    _check_shape(shape1, "shape1")
    _check_shape(shape2, "shape2")
    M1 = _validate.se3(M1, "M1")
    M2 = _validate.se3(M2, "M2")
    tol = None if tolerance is None else _validate.scalar(tolerance, "tolerance [m]", positive=True)
    max_it = (
        None if max_iterations is None else _validate.integer(max_iterations, "max_iterations", minimum=1)
    )
    method = _validate.choice(method, METHODS, "method")
    gjk_variant = _validate.choice(gjk_variant, GJK_VARIANTS, "gjk_variant")
    if method == "coal":
        return _coal_distance(
            shape1,
            M1,
            shape2,
            M2,
            GJK_VARIANTS[gjk_variant],
            _COAL_GJK_TOLERANCE if tol is None else tol,
            _COAL_GJK_MAX_ITERATIONS if max_it is None else max_it,
        )
    return _textbook_distance(method, shape1, M1, shape2, M2, gjk_variant, tol, max_it)


def coal_normal(res: coal.DistanceResult, points: np.ndarray) -> np.ndarray:
    """The unit normal (3,) from shape 1 to shape 2 of a Coal distance result whose witness points are
    ``points`` (2, 3). Coal 3.0.3 leaves ``normal`` unset (denormal garbage) for mesh–mesh pairs; there it is
    rebuilt from the witness points, n = (p₂ − p₁)/d, and is NaN when they coincide (no direction)."""
    n = np.array(res.normal, dtype=float)
    if abs(float(n @ n) - 1.0) < 1e-9:
        return n
    d = float(res.min_distance)
    gap = points[1] - points[0]
    length = float(np.linalg.norm(gap))
    if length == 0.0 or d == 0.0:
        return np.full(3, np.nan)
    return gap / (length if d > 0 else -length)


def _coal_distance(
    shape1: coal.CollisionGeometry,
    M1: pin.SE3,
    shape2: coal.CollisionGeometry,
    M2: pin.SE3,
    variant: coal.GJKVariant,
    tol: float,
    max_it: int,
) -> DistanceResult:
    res = coal.DistanceResult()
    d = coal.distance(shape1, M1, shape2, M2, _distance_request(variant, tol, max_it), res)
    if _runs_gjk(shape1, shape2):
        iterations, converged = _gjk_iterations(shape1, M1, shape2, M2, variant, tol, max_it)
    else:
        iterations, converged = 0, True
    if not -_FAILED < d < _FAILED:  # coal's sentinel ∓max(double): GJK did not run or EPA failed
        converged = False
    points = np.array((res.getNearestPoint1(), res.getNearestPoint2()))
    return DistanceResult(float(d), points, coal_normal(res, points), iterations, d <= 0.0, converged, "coal")


def _textbook_distance(
    method: str,
    shape1: coal.CollisionGeometry,
    M1: pin.SE3,
    shape2: coal.CollisionGeometry,
    M2: pin.SE3,
    gjk_variant: str,
    tol: float | None,
    max_it: int | None,
) -> DistanceResult:
    if gjk_variant != "default":
        raise InvalidArgument(
            f"gjk_variant={gjk_variant!r} selects one of Coal's accelerated GJKs: use it with method='coal' "
            f"(method={method!r} runs the textbook algorithm as written)"
        )
    for name, shape in (("shape1", shape1), ("shape2", shape2)):
        if not is_convex(shape):
            raise InvalidArgument(
                f"{name}: method={method!r} needs a convex shape and {type(shape).__name__} is not one; take "
                f"its convex hull (robokit.collision.shapes.convex_hull_of(mesh)) or use method='coal'"
            )
        if not is_bounded(shape):
            raise InvalidArgument(
                f"{name}: method={method!r} needs a bounded shape (its support function is infinite for a "
                f"{type(shape).__name__}); use method='coal', which has a closed form for it"
            )
    kwargs: dict[str, Any] = {}
    if tol is not None:
        kwargs["tolerance"] = tol
    if max_it is not None:
        kwargs["max_iterations"] = max_it
    fn = textbook.gjk if method == "gjk" else textbook.frank_wolfe
    return fn(shape1, M1, shape2, M2, **kwargs)


def collide(
    shape1: coal.CollisionGeometry,
    M1: pin.SE3,
    shape2: coal.CollisionGeometry,
    M2: pin.SE3,
    *,
    margin: float = 0.0,
    max_contacts: int = 1,
) -> CollisionResult:
    """Are the placed shapes closer than ``margin``? With up to ``max_contacts`` contact points (``coal.collide``).

    Args:
        shape1, shape2: Coal shapes (any, meshes included).
        M1, M2: placements ⁰M₁, ⁰M₂ (``pin.SE3`` or 4×4 matrices).
        margin: Coal's security margin [m]: the pair is reported in collision when the signed distance is
            ≤ ``margin`` (a negative margin demands a penetration deeper than −margin).
        max_contacts: maximum number of contacts returned (only meshes produce more than one).

    Returns:
        :class:`CollisionResult`; each :class:`Contact` carries Coal's signed ``penetration_depth``.

    Raises:
        InvalidArgument: a shape that is not a Coal geometry, a non-real margin, ``max_contacts`` < 1.
        DimensionError, NonFiniteInput, NotARotation: a bad placement; NonFiniteInput: a NaN margin.
    """
    _check_shape(shape1, "shape1")
    _check_shape(shape2, "shape2")
    M1 = _validate.se3(M1, "M1")
    M2 = _validate.se3(M2, "M2")
    req = _collision_request(
        _validate.scalar(margin, "margin [m]"), _validate.integer(max_contacts, "max_contacts", minimum=1)
    )
    res = coal.CollisionResult()
    n = coal.collide(shape1, M1, shape2, M2, req, res)
    contacts = []
    for c in res.getContacts()[:n]:
        points = np.array((c.getNearestPoint1(), c.getNearestPoint2()))
        contacts.append(
            Contact(
                _frozen(np.array(c.pos)),
                _frozen(np.array(c.normal)),
                float(c.penetration_depth),
                _frozen(points),
            )
        )
    return CollisionResult(n > 0, tuple(contacts))
