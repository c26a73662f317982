"""Bounding volumes (§7.1.1–7.1.2): conservative (they contain the shape, before and after a motion), overlap
tests that never miss a collision, the SAT of OBBs against a linear program, and the tightness trade-off."""

from __future__ import annotations

import dataclasses

import coal
import numpy as np
import pinocchio as pin
import pytest
import scipy.spatial
from conftest import random_convex_shape
from scipy.optimize import linprog, minimize

from robokit.collision import shapes
from robokit.collision.bounding_volumes import AABB, OBB, BoundingSphere, ConvexHullBV
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput, NotARotation
from robokit.textbook.collision import support

BV_TYPES = (BoundingSphere, AABB, OBB, ConvexHullBV)


def placement(rng: np.random.Generator, spread: float = 0.5) -> pin.SE3:
    return pin.SE3(pin.exp3(rng.normal(size=3) * 2), rng.uniform(-spread, spread, 3))


def some_shapes(rng: np.random.Generator) -> dict[str, coal.CollisionGeometry]:
    V = shapes.vertices(shapes.box(0.3, 0.1, 0.2))
    return {
        "box": shapes.box(0.1, 0.2, 0.6),
        "sphere": shapes.sphere(0.12),
        "capsule": shapes.capsule(0.05, 0.4),
        "cylinder": shapes.cylinder(0.08, 0.3),
        "cone": shapes.cone(0.1, 0.35),
        "flat cone": shapes.cone(0.3, 0.1),
        "ellipsoid": shapes.ellipsoid(0.05, 0.1, 0.25),
        "polytope": shapes.convex_hull(rng.normal(size=(40, 3)) * [0.05, 0.1, 0.3]),
        "mesh": shapes.mesh(V, scipy.spatial.ConvexHull(V).simplices.astype(np.int64)),
    }


def inside(shape: coal.CollisionGeometry, X: np.ndarray) -> np.ndarray:
    """Exact membership of local points X (N, 3) in the solid shape."""
    x, y, z = X.T
    if isinstance(shape, coal.Box):
        return np.all(np.abs(X) <= shape.halfSide, axis=1)
    if isinstance(shape, coal.Sphere):
        return np.linalg.norm(X, axis=1) <= shape.radius
    if isinstance(shape, coal.Capsule):
        zc = np.clip(z, -shape.halfLength, shape.halfLength)
        return np.sqrt(x * x + y * y + (z - zc) ** 2) <= shape.radius
    if isinstance(shape, coal.Cylinder):
        return (np.abs(z) <= shape.halfLength) & (np.hypot(x, y) <= shape.radius)
    if isinstance(shape, coal.Cone):
        h = shape.halfLength
        return (np.abs(z) <= h) & (np.hypot(x, y) <= shape.radius * (h - z) / (2 * h))
    if isinstance(shape, coal.Ellipsoid):
        return np.sum((X / np.asarray(shape.radii)) ** 2, axis=1) <= 1.0
    E = scipy.spatial.ConvexHull(shapes.vertices(shape)).equations  # convex polytope or convex mesh
    return np.all(X @ E[:, :3].T + E[:, 3] <= 0.0, axis=1)


def sample(shape: coal.CollisionGeometry, rng: np.random.Generator, n: int = 300) -> np.ndarray:
    """Points of the shape (local frame): interior points by rejection from the local AABB, plus boundary
    points (support points along random directions, the extreme points every BV must reach)."""
    box = AABB.of(shape)
    X = rng.uniform(box.lower, box.upper, size=(4 * n, 3))
    X = X[inside(shape, X)][:n]
    D = rng.normal(size=(n, 3))
    return np.vstack([X, [support(shape, d) for d in D]])


def moved(M: pin.SE3, X: np.ndarray) -> np.ndarray:
    return X @ M.rotation.T + M.translation


# -- conservative -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("bv_type", BV_TYPES, ids=lambda t: t.__name__)
def test_bounding_volumes_contain_the_shape(bv_type, rng: np.random.Generator) -> None:
    for name, shape in some_shapes(rng).items():
        X = sample(shape, rng)
        for _ in range(3):
            M = placement(rng)
            bv = bv_type.of(shape, M)
            assert np.all(bv.contains(moved(M, X), tol=1e-9)), (bv_type.__name__, name)
            M2 = placement(rng)
            after = bv.transform(M2)  # the BV of the moved shape, without recomputing it
            assert np.all(after.contains(moved(M2 * M, X), tol=1e-9)), (bv_type.__name__, name)


@pytest.mark.parametrize("bv_type", [BoundingSphere, OBB, ConvexHullBV], ids=lambda t: t.__name__)
def test_exact_transforms(bv_type, rng: np.random.Generator) -> None:
    """Spheres, OBBs and hulls move with the shape: transform(M₂) of the BV at M₁ is the BV at M₂M₁."""
    for shape in some_shapes(rng).values():
        M1, M2 = placement(rng), placement(rng)
        a, b = bv_type.of(shape, M1).transform(M2), bv_type.of(shape, M2 * M1)
        assert a.volume == pytest.approx(b.volume, rel=1e-9)
        for field in dataclasses.fields(a):
            np.testing.assert_allclose(getattr(a, field.name), getattr(b, field.name), atol=1e-12)


def test_aabb_transform_is_conservative_and_looser(rng: np.random.Generator) -> None:
    for shape in some_shapes(rng).values():
        M1, M2 = placement(rng), placement(rng)
        moved_box, exact = AABB.of(shape, M1).transform(M2), AABB.of(shape, M2 * M1)
        assert np.all(moved_box.lower <= exact.lower + 1e-12) and np.all(
            exact.upper <= moved_box.upper + 1e-12
        )


def test_aabb_is_tight(rng: np.random.Generator) -> None:
    """Each face of AABB.of touches the shape: the support point along ±eᵢ lies on it."""
    for shape in some_shapes(rng).values():
        M = placement(rng)
        box = AABB.of(shape, M)
        for i in range(3):
            e = np.eye(3)[i]
            top = M.act(support(shape, M.rotation.T @ e))
            bottom = M.act(support(shape, -M.rotation.T @ e))
            assert top[i] == pytest.approx(box.upper[i], abs=1e-12)
            assert bottom[i] == pytest.approx(box.lower[i], abs=1e-12)


def test_aabb_against_coal_compute_aabb(rng: np.random.Generator) -> None:
    """Identity placement: the same box as CollisionObject.computeAABB(). Rotated: coal moves the local AABB
    (AABB.transform's rule), so its box contains ours, and equals it for a box."""
    for name, shape in some_shapes(rng).items():
        for M in (pin.SE3.Identity(), placement(rng)):
            obj = coal.CollisionObject(shape, M)
            obj.computeAABB()
            theirs = obj.getAABB()
            ours = AABB.of(shape, M)
            if M.isIdentity() or name == "box":
                np.testing.assert_allclose(ours.lower, theirs.min_, atol=1e-12)
                np.testing.assert_allclose(ours.upper, theirs.max_, atol=1e-12)
            else:
                assert np.all(theirs.min_ <= ours.lower + 1e-12) and np.all(ours.upper <= theirs.max_ + 1e-12)
                np.testing.assert_allclose(AABB.of(shape).transform(M).lower, theirs.min_, atol=1e-12)


def test_spheres_of_primitives_are_the_smallest() -> None:
    """The closed-form balls touch the shape at points that no smaller ball can all contain."""
    cases = [
        (shapes.box(0.2, 0.4, 0.6), [0, 0, 0], np.linalg.norm([0.1, 0.2, 0.3])),
        (shapes.capsule(0.1, 0.4), [0, 0, 0], 0.3),
        (shapes.cylinder(0.1, 0.4), [0, 0, 0], np.hypot(0.1, 0.2)),
        (shapes.ellipsoid(0.1, 0.3, 0.2), [0, 0, 0], 0.3),
        (shapes.cone(0.1, 0.4), [0, 0, -0.01 / 0.8], 0.2 + 0.01 / 0.8),  # c = −r²/(4h), radius h − c
        (shapes.cone(0.5, 0.2), [0, 0, -0.1], 0.5),  # flat cone: the ball on its base circle
    ]
    for shape, center, radius in cases:
        ball = BoundingSphere.of(shape)
        np.testing.assert_allclose(ball.center, center, atol=1e-15)
        assert ball.radius == pytest.approx(radius, rel=1e-12)


def smallest_ball_radius(P: np.ndarray) -> float:
    """The smallest enclosing ball by brute force: min r s.t. ‖p − c‖² ≤ r² (SLSQP on a convex problem)."""
    c0 = P.mean(axis=0)
    r0 = np.sqrt(((P - c0) ** 2).sum(axis=1).max())
    res = minimize(
        lambda x: x[3],
        np.r_[c0, r0],
        constraints=[{"type": "ineq", "fun": lambda x: x[3] ** 2 - ((P - x[:3]) ** 2).sum(axis=1)}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    return float(res.x[3])


def test_sphere_of_point_clouds_is_nearly_the_smallest(rng: np.random.Generator) -> None:
    for _ in range(8):
        P = rng.normal(size=(int(rng.integers(10, 300)), 3)) * rng.uniform(0.05, 0.5, 3)
        hull = shapes.convex_hull(P)
        ball, box = BoundingSphere.of(hull), AABB.of(hull)
        assert np.all(ball.contains(P))
        assert ball.radius <= np.linalg.norm(box.half_extents) + 1e-12  # beats the AABB's circumsphere
        assert smallest_ball_radius(P) * (1 - 1e-6) <= ball.radius <= 1.01 * smallest_ball_radius(P)


# -- overlap tests ----------------------------------------------------------------------------------------


def test_overlaps_never_miss_a_collision() -> None:
    rng = np.random.default_rng(11)
    colliding = 0
    for _ in range(120):
        s1, s2 = random_convex_shape(rng), random_convex_shape(rng)
        M1, M2 = placement(rng, 0.25), placement(rng, 0.25)
        hit = coal.collide(s1, M1, s2, M2, coal.CollisionRequest(), coal.CollisionResult()) > 0
        verdicts = {t.__name__: t.of(s1, M1).overlaps(t.of(s2, M2)) for t in BV_TYPES}
        if hit:
            colliding += 1
            assert all(verdicts.values()), verdicts
    assert colliding > 30


def test_hull_overlap_is_exact_for_polytopes() -> None:
    rng = np.random.default_rng(12)
    for _ in range(60):
        s1 = shapes.convex_hull(rng.normal(size=(20, 3)) * 0.1)
        s2 = shapes.convex_hull(rng.normal(size=(20, 3)) * 0.1)
        M1, M2 = placement(rng, 0.2), placement(rng, 0.2)
        d = coal.distance(s1, M1, s2, M2, coal.DistanceRequest(), coal.DistanceResult())
        if abs(d) < 1e-6:
            continue
        assert ConvexHullBV.of(s1, M1).overlaps(ConvexHullBV.of(s2, M2)) == (d < 0)


def obbs_intersect_lp(a: OBB, b: OBB) -> bool:
    """Brute force: is there an x with |Aᵀ(x − c_a)| ≤ h_a and |Bᵀ(x − c_b)| ≤ h_b? (a feasibility LP)"""
    rows, rhs = [], []
    for box in (a, b):
        for k in range(3):
            axis = box.axes[:, k]
            rows += [axis, -axis]
            rhs += [box.half_extents[k] + axis @ box.center, box.half_extents[k] - axis @ box.center]
    res = linprog(
        np.zeros(3), A_ub=np.array(rows), b_ub=np.array(rhs), bounds=[(None, None)] * 3, method="highs"
    )
    return res.status == 0


def test_obb_sat_against_brute_force() -> None:
    rng = np.random.default_rng(13)
    agree = {True: 0, False: 0}
    quarter_turns = [pin.rpy.rpyToMatrix(*(np.pi / 2 * rng.integers(4, size=3))) for _ in range(4)]
    for k in range(400):
        Ra = pin.exp3(rng.normal(size=3) * 2)
        Rb = (
            Ra @ quarter_turns[k % 4] if k % 3 == 0 else pin.exp3(rng.normal(size=3) * 2)
        )  # parallel edges too
        a = OBB(rng.uniform(-0.3, 0.3, 3), Ra, rng.uniform(0.02, 0.3, 3))
        b = OBB(rng.uniform(-0.3, 0.3, 3), Rb, rng.uniform(0.02, 0.3, 3))
        box_a, box_b = shapes.box(*2 * a.half_extents), shapes.box(*2 * b.half_extents)
        Ma, Mb = pin.SE3(a.axes, a.center), pin.SE3(b.axes, b.center)
        d = coal.distance(box_a, Ma, box_b, Mb, coal.DistanceRequest(), coal.DistanceResult())
        if abs(d) < 1e-6:
            continue  # touching: the LP's and the SAT's tolerances decide differently
        expected = obbs_intersect_lp(a, b)
        assert expected == (d < 0)
        assert a.overlaps(b) == expected == b.overlaps(a)
        agree[expected] += 1
    assert min(agree.values()) > 80


def test_touching_bvs_overlap() -> None:
    assert AABB([0, 0, 0], [1, 1, 1]).overlaps(AABB([1, 0, 0], [2, 1, 1]))
    assert BoundingSphere([0, 0, 0], 1.0).overlaps(BoundingSphere([2, 0, 0], 1.0))
    assert OBB([0, 0, 0], np.eye(3), [0.5, 0.5, 0.5]).overlaps(OBB([1, 0, 0], np.eye(3), [0.5, 0.5, 0.5]))
    assert not OBB([0, 0, 0], np.eye(3), [0.5, 0.5, 0.5]).overlaps(
        OBB([1.01, 0, 0], np.eye(3), [0.5, 0.5, 0.5])
    )


# -- tightness (§7.1.2) -----------------------------------------------------------------------------------------


def elongated_shapes(rng: np.random.Generator) -> dict[str, coal.CollisionGeometry]:
    a = 0.05
    return {
        "box": shapes.box(2 * a, 2 * a, 10 * a),
        "capsule": shapes.capsule(a, 8 * a),
        "cylinder": shapes.cylinder(a, 10 * a),
        "ellipsoid": shapes.ellipsoid(a, a, 5 * a),
        "cone": shapes.cone(a, 10 * a),
        "polytope": shapes.convex_hull(rng.normal(size=(40, 3)) * [a, a, 5 * a]),
    }


def test_volume_ordering_on_elongated_shapes(rng: np.random.Generator) -> None:
    """§7.1.2: tighter BVs are more precise. Measured here (50 random rotations each): hull ≤ OBB ≤ sphere
    always, OBB ≤ AABB in ≥ 90 % of the placements (PCA axes are not optimal), the shape's own volume below all."""
    exact = {"box": 0.1 * 0.1 * 0.5, "ellipsoid": 4 / 3 * np.pi * 0.05 * 0.05 * 0.25}
    for name, shape in elongated_shapes(rng).items():
        obb_wins = 0
        for _ in range(50):
            M = placement(rng)
            hull, obb, aabb, ball = (t.of(shape, M).volume for t in (ConvexHullBV, OBB, AABB, BoundingSphere))
            assert hull <= obb * (1 + 1e-9) and obb <= ball and aabb <= ball, name
            obb_wins += obb <= aabb * (1 + 1e-9)
            if name in exact:
                assert exact[name] <= hull * (1 + 1e-9)
        assert obb_wins >= 45, name


def test_outer_polytopes_of_curved_shapes_are_close() -> None:
    """The hull BV of a curved primitive is a polytope around it, a little larger than the shape."""
    cases = [
        (shapes.sphere(0.1), 4 / 3 * np.pi * 0.1**3, 0.02),
        (shapes.cylinder(0.1, 0.3), np.pi * 0.01 * 0.3, 0.002),
        (shapes.cone(0.1, 0.3), np.pi * 0.01 * 0.3 / 3, 0.002),
        (shapes.ellipsoid(0.1, 0.2, 0.3), 4 / 3 * np.pi * 0.006, 0.02),
        (shapes.capsule(0.1, 0.3), np.pi * 0.01 * 0.3 + 4 / 3 * np.pi * 0.001, 0.02),
    ]
    for shape, volume, excess in cases:
        assert volume <= ConvexHullBV.of(shape).volume <= volume * (1 + excess)


# -- contains, immutability, errors -----------------------------------------------------------------------


def test_contains_shapes_of_arguments() -> None:
    box = AABB([0, 0, 0], [1, 1, 1])
    assert box.contains([0.5, 0.5, 0.5]) is True
    assert box.contains([1.5, 0.5, 0.5]) is False
    np.testing.assert_array_equal(box.contains([[0.5, 0.5, 0.5], [2, 0, 0]]), [True, False])
    assert box.contains([1 + 1e-10, 0, 0]) and not box.contains([1 + 1e-10, 0, 0], tol=0.0)
    with pytest.raises(DimensionError):
        box.contains([[1, 2]])
    with pytest.raises(NonFiniteInput):
        box.contains([np.nan, 0, 0])


def test_bounding_volumes_are_frozen(rng: np.random.Generator) -> None:
    shape = shapes.box(0.1, 0.2, 0.3)
    for t in BV_TYPES:
        bv = t.of(shape)
        field = dataclasses.fields(bv)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(bv, field, None)
        with pytest.raises(ValueError):
            getattr(bv, field)[0] = 1.0


def test_bad_inputs() -> None:
    for t in BV_TYPES:
        with pytest.raises(InvalidArgument, match="unbounded"):
            t.of(shapes.halfspace([0, 0, 1], 0.0))
        with pytest.raises(InvalidArgument, match="unbounded"):
            t.of(shapes.plane([0, 0, 1], 0.0))
        with pytest.raises(InvalidArgument, match="Coal shape"):
            t.of("box")
        with pytest.raises(DimensionError):
            t.of(shapes.sphere(0.1), np.eye(3))
        with pytest.raises(InvalidArgument, match="same kind"):
            t.of(shapes.sphere(0.1)).overlaps(
                AABB([0, 0, 0], [1, 1, 1]) if t is not AABB else OBB.of(shapes.sphere(1))
            )
    with pytest.raises(InvalidArgument, match="exceeds"):
        AABB([0, 0, 1], [1, 1, 0])
    with pytest.raises(InvalidArgument):
        BoundingSphere([0, 0, 0], -1.0)
    with pytest.raises(DimensionError):
        BoundingSphere([0, 0], 1.0)
    with pytest.raises(NotARotation):
        OBB([0, 0, 0], 2 * np.eye(3), [1, 1, 1])
    with pytest.raises(InvalidArgument, match="≥ 0"):
        OBB([0, 0, 0], np.eye(3), [1, -1, 1])
    with pytest.raises(InvalidArgument, match="plane"):
        ConvexHullBV([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    with pytest.raises(NonFiniteInput):
        ConvexHullBV([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.inf]])
    flat = shapes.mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    with pytest.raises(InvalidArgument, match="flat"):
        ConvexHullBV.of(flat)
    assert OBB.of(flat).volume == 0.0  # a flat mesh still has an (empty-volume) box and ball


@pytest.mark.parametrize("points", [["0", "0", "0"], [True, False, True], [[0.0, 0.0, 0.0], [1.0, 0.0]]])
def test_points_must_be_real_numbers(points: object) -> None:
    """Strings, bools and ragged rows are refused (numpy would read the first two as numbers)."""
    box = AABB([0, 0, 0], [1, 1, 1])
    with pytest.raises(InvalidArgument, match="real numbers"):
        box.contains(points)
    with pytest.raises(InvalidArgument, match="real numbers"):
        ConvexHullBV([points] * 4 if not isinstance(points[0], list) else points)
    with pytest.raises(DimensionError):
        box.contains(np.zeros((2, 2)))
