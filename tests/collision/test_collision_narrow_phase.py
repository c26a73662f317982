"""The fast narrow phase (§7.2): robokit.collision.narrow_phase against closed forms, the textbook GJK and
Frank-Wolfe, Coal's own collide, and the conventions of the witness points."""

from __future__ import annotations

import dataclasses
import itertools

import coal
import numpy as np
import pinocchio as pin
import pytest
from conftest import random_convex_shape

from robokit.collision import DistanceResult, shapes
from robokit.collision.narrow_phase import GJK_VARIANTS, collide, distance
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput, NotARotation
from robokit.textbook import collision as textbook
from robokit.textbook.collision import support_world

I3 = np.eye(3)


def placement(rng: np.random.Generator, spread: float = 0.3) -> pin.SE3:
    return pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-spread, spread, 3))


def random_pairs(seed: int, n: int, spread: float = 0.3) -> list[tuple]:
    rng = np.random.default_rng(seed)
    return [
        (random_convex_shape(rng), placement(rng, spread), random_convex_shape(rng), placement(rng, spread))
        for _ in range(n)
    ]


def at(p, R=I3) -> pin.SE3:
    return pin.SE3(np.asarray(R, float), np.asarray(p, float))


# -- closed forms --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("gap", [0.3, 0.01, -0.05, -0.15])
def test_sphere_sphere_closed_form(gap: float, rng: np.random.Generator) -> None:
    r1, r2 = 0.1, 0.2
    u = rng.normal(size=3)
    u /= np.linalg.norm(u)
    c1 = rng.uniform(-1, 1, 3)
    c2 = c1 + (r1 + r2 + gap) * u
    res = distance(shapes.sphere(r1), at(c1), shapes.sphere(r2), at(c2))
    assert res.distance == pytest.approx(gap, abs=1e-12)
    np.testing.assert_allclose(res.normal, u, atol=1e-12)
    np.testing.assert_allclose(res.points, [c1 + r1 * u, c2 - r2 * u], atol=1e-12)
    assert res.in_collision == (gap < 0) and res.iterations == 0 and res.converged and res.method == "coal"


def box_point_signed_distance(h: np.ndarray, q: np.ndarray) -> float:
    """Signed distance from the point q (box frame) to the box [−h, h]."""
    outside = np.maximum(np.abs(q) - h, 0.0)
    if np.any(outside > 0):
        return float(np.linalg.norm(outside))
    return -float(np.min(h - np.abs(q)))


def test_sphere_box_closed_form(rng: np.random.Generator) -> None:
    box, h = shapes.box(0.4, 0.6, 0.8), np.array([0.2, 0.3, 0.4])
    for _ in range(200):
        Mb = placement(rng)
        r = rng.uniform(0.02, 0.2)
        q = rng.uniform(-0.6, 0.6, 3)  # sphere centre in the box frame
        expected = box_point_signed_distance(h, q) - r
        res = distance(box, Mb, shapes.sphere(r), Mb * at(q))
        assert res.distance == pytest.approx(expected, abs=1e-9)


def test_box_box_axis_aligned_closed_form(rng: np.random.Generator) -> None:
    """Axis-aligned boxes: D is the box of centre c₁ − c₂ and half sides h₁ + h₂, so d is a box-point distance."""
    for _ in range(200):
        h1, h2 = rng.uniform(0.05, 0.3, 3), rng.uniform(0.05, 0.3, 3)
        c1, c2 = rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 3)
        expected = box_point_signed_distance(h1 + h2, c2 - c1)
        if abs(expected) < 1e-4:
            continue
        res = distance(shapes.box(*2 * h1), at(c1), shapes.box(*2 * h2), at(c2), tolerance=1e-9)
        assert res.distance == pytest.approx(expected, abs=1e-6)


def segment_distance(a0, a1, b0, b1) -> float:
    """min ‖a(s) − b(t)‖ over s, t ∈ [0, 1], a(s) = a0 + s(a1 − a0), b(t) = b0 + t(b1 − b0), exactly: the minimum
    of this convex quadratic is the interior stationary point if it lies in the square, else on an edge, where
    the minimiser over the free parameter is a clipped 1-D projection."""
    u, v, w = a1 - a0, b1 - b0, a0 - b0

    def dist(s, t):
        return float(np.linalg.norm(w + s * u - t * v))

    candidates = []
    G = np.array([[u @ u, -(u @ v)], [-(u @ v), v @ v]])
    if np.linalg.det(G) > 1e-12:
        s, t = np.linalg.solve(G, [-(u @ w), v @ w])
        if 0 <= s <= 1 and 0 <= t <= 1:
            candidates.append(dist(s, t))
    for s in (0.0, 1.0):
        candidates.append(dist(s, np.clip((w + s * u) @ v / (v @ v), 0, 1)))
    for t in (0.0, 1.0):
        candidates.append(dist(np.clip((t * v - w) @ u / (u @ u), 0, 1), t))
    return min(candidates)


def test_capsule_capsule_closed_form(rng: np.random.Generator) -> None:
    for _ in range(60):
        r1, r2, l1, l2 = *rng.uniform(0.02, 0.1, 2), *rng.uniform(0.1, 0.5, 2)
        M1, M2 = placement(rng, 0.4), placement(rng, 0.4)
        ez = np.array([0, 0, 1.0])
        seg1 = [M1.act(s * l1 / 2 * ez) for s in (-1, 1)]
        seg2 = [M2.act(s * l2 / 2 * ez) for s in (-1, 1)]
        dseg = segment_distance(*seg1, *seg2)
        if dseg < r1 + r2 + 1e-3:
            continue  # penetrating capsules: depth has no simple closed form
        res = distance(shapes.capsule(r1, l1), M1, shapes.capsule(r2, l2), M2)
        assert res.distance == pytest.approx(dseg - r1 - r2, abs=1e-7)


def test_halfspace_and_plane_closed_form() -> None:
    ground = shapes.halfspace([0, 0, 1], 0.1)  # solid below z = 0.1
    ball = shapes.sphere(0.05)
    for z in (0.5, 0.12, 0.0):
        d = distance(ground, pin.SE3.Identity(), ball, at([0.3, -0.2, z])).distance
        assert d == pytest.approx(z - 0.05 - 0.1, abs=1e-12)
    d = distance(shapes.plane([0, 0, 1], 0.1), pin.SE3.Identity(), ball, at([0, 0, -0.3])).distance
    assert d == pytest.approx(0.4 - 0.05, abs=1e-12)


def test_mesh_is_a_surface_for_coal() -> None:
    """A box mesh: outside it the distance is the box's; inside it, the distance to its surface (positive)."""
    box = shapes.box(0.2, 0.2, 0.2)
    V = shapes.vertices(box)
    hull = scipy_hull_triangles(V)
    mesh = shapes.mesh(V, hull)
    ball = shapes.sphere(0.05)
    for x in (0.5, 0.2):
        expected = distance(box, pin.SE3.Identity(), ball, at([x, 0.02, 0])).distance
        res = distance(mesh, pin.SE3.Identity(), ball, at([x, 0.02, 0]))
        assert res.distance == pytest.approx(expected, abs=1e-9)
        assert res.iterations == 0
    inside = distance(mesh, pin.SE3.Identity(), ball, at([0, 0, 0]))
    assert inside.distance == pytest.approx(0.05, abs=1e-9) and not inside.in_collision
    with pytest.raises(InvalidArgument, match="convex hull"):
        distance(mesh, pin.SE3.Identity(), ball, at([0.5, 0, 0]), method="gjk")
    with pytest.raises(InvalidArgument, match="convex hull"):
        distance(ball, pin.SE3.Identity(), mesh, at([0.5, 0, 0]), method="frank_wolfe")
    hulled = distance(shapes.convex_hull_of(mesh), pin.SE3.Identity(), ball, at([0.5, 0, 0]), method="gjk")
    assert hulled.distance == pytest.approx(0.35, abs=1e-8)


def scipy_hull_triangles(V: np.ndarray) -> np.ndarray:
    import scipy.spatial

    return scipy.spatial.ConvexHull(V).simplices.astype(np.int64)


# -- cross-checks -----------------------------------------------------------------------------------------


def test_against_textbook_gjk() -> None:
    for s1, M1, s2, M2 in random_pairs(1, 50):
        fast = distance(s1, M1, s2, M2, tolerance=1e-9)
        slow = distance(s1, M1, s2, M2, method="gjk")
        assert slow.method == "gjk" and slow.converged
        assert fast.distance == pytest.approx(slow.distance, abs=1e-6)
        assert fast.in_collision == slow.in_collision


def test_against_textbook_frank_wolfe() -> None:
    """Frank-Wolfe's iterate lies in D, so its distance is an upper bound; where it converged, within 1e-4."""
    converged = 0
    for s1, M1, s2, M2 in random_pairs(2, 60, spread=0.5):
        fast = distance(s1, M1, s2, M2, tolerance=1e-9)
        if fast.distance < 1e-3:
            continue  # Frank-Wolfe has no EPA: under contact it only says "in collision"
        slow = distance(s1, M1, s2, M2, method="frank_wolfe", tolerance=1e-6, max_iterations=2000)
        assert slow.distance >= fast.distance - 1e-6
        if slow.converged:
            converged += 1
            assert slow.distance == pytest.approx(fast.distance, abs=1e-4)
    assert converged >= 20


def test_all_gjk_variants_agree() -> None:
    for s1, M1, s2, M2 in random_pairs(3, 150):
        results = [distance(s1, M1, s2, M2, gjk_variant=v) for v in GJK_VARIANTS]
        for r in results[1:]:
            assert r.distance == pytest.approx(results[0].distance, abs=1e-5)
            assert r.in_collision == results[0].in_collision
        assert all(r.converged for r in results)


def test_signed_distance_negative_iff_collide() -> None:
    seen = {True: 0, False: 0}
    for s1, M1, s2, M2 in random_pairs(4, 200):
        d = distance(s1, M1, s2, M2)
        if abs(d.distance) < 1e-6:
            continue
        c = collide(s1, M1, s2, M2)
        assert c.in_collision == (d.distance < 0) == d.in_collision
        seen[c.in_collision] += 1
        if c.in_collision:
            (contact,) = c.contacts
            assert contact.penetration_depth == pytest.approx(d.distance, abs=1e-6)
            np.testing.assert_allclose(contact.position, d.points.mean(axis=0), atol=1e-6)
        else:
            assert c.contacts == ()
    assert min(seen.values()) > 30


def test_witness_point_facts() -> None:
    """p₂ − p₁ = d·n, ‖n‖ = 1, and p₁, p₂ are support points of A₁ along n and of A₂ along −n (apart: the
    closest pair; overlapping: the two ends of the penetration segment)."""
    for s1, M1, s2, M2 in random_pairs(5, 150):
        r = distance(s1, M1, s2, M2)
        p1, p2 = r.points
        n = r.normal
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-9)
        assert np.linalg.norm(p2 - p1) == pytest.approx(abs(r.distance), abs=1e-6)
        np.testing.assert_allclose(p2 - p1, r.distance * n, atol=1e-6)
        assert n @ p1 == pytest.approx(n @ support_world(s1, M1, n), abs=1e-5)
        assert -n @ p2 == pytest.approx(-n @ support_world(s2, M2, -n), abs=1e-5)


def raw_coal_distance(s1, M1, s2, M2, variant: coal.GJKVariant, budget: int) -> tuple[float, np.ndarray]:
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_variant = variant
    req.gjk_max_iterations = budget
    res = coal.DistanceResult()
    return coal.distance(s1, M1, s2, M2, req, res), res.getNearestPoint1().copy()


def test_iterations_count_coal_gjk_run() -> None:
    """coal.distance with a budget of iterations + 1 reproduces the full answer bit for bit (the counted run is
    the one coal makes), and for most pairs a budget of ``iterations`` does not (the count is not too high)."""
    tight = total = 0
    for name, variant in GJK_VARIANTS.items():
        for pair in random_pairs(6, 80):
            r = distance(*pair, gjk_variant=name)
            if r.iterations == 0:  # a closed-form pair (sphere-box, capsule-capsule, ...): no GJK to count
                continue
            d_full, p_full = raw_coal_distance(*pair, variant, 128)
            d, p = raw_coal_distance(*pair, variant, r.iterations + 1)
            assert d == d_full and np.array_equal(p, p_full)
            d, p = raw_coal_distance(*pair, variant, r.iterations)
            tight += d != d_full or not np.array_equal(p, p_full)
            total += 1
    assert total >= 150 and tight >= 0.9 * total


def test_closed_form_pairs_ignore_the_gjk_budget() -> None:
    """The pairs reported with iterations = 0 are those Coal solves without GJK: a budget of 1 changes nothing,
    the others need more (and report a failure)."""
    rng = np.random.default_rng(7)
    kinds = {
        "box": shapes.box(0.2, 0.3, 0.4),
        "sphere": shapes.sphere(0.15),
        "capsule": shapes.capsule(0.1, 0.3),
        "cylinder": shapes.cylinder(0.1, 0.3),
        "cone": shapes.cone(0.15, 0.3),
        "ellipsoid": shapes.ellipsoid(0.1, 0.2, 0.15),
        "convex": shapes.convex_hull(rng.normal(size=(30, 3)) * 0.15),
        "halfspace": shapes.halfspace([0, 0, 1], -0.6),
    }
    M1, M2 = (
        at([0, 0, 0], pin.rpy.rpyToMatrix(0.3, 0.5, 0.7)),
        at([0.55, 0.2, 0.1], pin.rpy.rpyToMatrix(-1, 0.2, 2)),
    )
    for a, b in itertools.combinations_with_replacement(kinds, 2):
        if a == b == "halfspace":
            continue
        full = distance(kinds[a], M1, kinds[b], M2)
        short = distance(kinds[a], M1, kinds[b], M2, max_iterations=1)
        if full.iterations == 0:
            assert short.distance == full.distance and short.converged, (a, b)
        else:
            assert full.iterations >= 1 and not short.converged and short.distance != full.distance, (a, b)


def test_collide_margin_and_contacts() -> None:
    box, ball = shapes.box(0.2, 0.2, 0.2), shapes.sphere(0.05)
    M1, M2 = pin.SE3.Identity(), at([0.2, 0, 0])  # gap 0.05
    assert not collide(box, M1, ball, M2).in_collision
    assert not collide(box, M1, ball, M2, margin=0.04).in_collision
    near = collide(box, M1, ball, M2, margin=0.06)
    assert near.in_collision
    assert near.contacts[0].penetration_depth == pytest.approx(0.05, abs=1e-12)
    deep = collide(box, M1, ball, at([0.12, 0, 0]))
    (c,) = deep.contacts
    assert c.penetration_depth == pytest.approx(-0.03, abs=1e-12)
    np.testing.assert_allclose(c.normal, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(c.points, [[0.1, 0, 0], [0.07, 0, 0]], atol=1e-12)
    assert not collide(box, M1, ball, at([0.12, 0, 0]), margin=-0.04).in_collision


def test_collide_mesh_many_contacts() -> None:
    V = shapes.vertices(shapes.box(0.4, 0.4, 0.4))
    mesh = shapes.mesh(V, scipy_hull_triangles(V))
    slab = shapes.box(1.0, 1.0, 0.05)
    one = collide(mesh, pin.SE3.Identity(), slab, at([0, 0, 0.19]))
    many = collide(mesh, pin.SE3.Identity(), slab, at([0, 0, 0.19]), max_contacts=8)
    assert one.in_collision and len(one.contacts) == 1
    assert 1 < len(many.contacts) <= 8


def test_results_are_frozen() -> None:
    r = distance(shapes.sphere(0.1), pin.SE3.Identity(), shapes.box(0.1, 0.1, 0.1), at([1, 0, 0]))
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.distance = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        r.points[0, 0] = 1.0
    c = collide(shapes.sphere(0.1), pin.SE3.Identity(), shapes.sphere(0.1), at([0.1, 0, 0]))
    with pytest.raises(ValueError):
        c.contacts[0].normal[0] = 0.0


NARROW_PHASE = {
    "coal": lambda s1, M1, s2, M2: distance(s1, M1, s2, M2),
    "fast_gjk": lambda s1, M1, s2, M2: distance(s1, M1, s2, M2, method="gjk"),
    "fast_frank_wolfe": lambda s1, M1, s2, M2: distance(s1, M1, s2, M2, method="frank_wolfe"),
    "textbook_gjk": textbook.gjk,
    "textbook_frank_wolfe": textbook.frank_wolfe,
}


@pytest.mark.parametrize("impl", list(NARROW_PHASE))
def test_one_result_type_for_both_layers(impl: str) -> None:
    """The fast ``distance(..., method=)`` and the textbook ``gjk``/``frank_wolfe`` return the same frozen
    class (defined once, in robokit.textbook.collision), with the same fields and read-only arrays."""
    assert DistanceResult is textbook.DistanceResult
    r = NARROW_PHASE[impl](shapes.sphere(0.1), pin.SE3.Identity(), shapes.box(0.1, 0.1, 0.1), at([1, 0, 0]))
    assert type(r) is DistanceResult
    assert [f.name for f in dataclasses.fields(r)] == [
        "distance",
        "points",
        "normal",
        "iterations",
        "in_collision",
        "converged",
        "method",
    ]
    assert r.method == impl.removeprefix("fast_").removeprefix("textbook_")
    assert r.distance == pytest.approx(0.85, abs=1e-5)
    assert r.points.shape == (2, 3) and r.normal.shape == (3,)
    np.testing.assert_allclose(r.points[1] - r.points[0], r.distance * r.normal, atol=1e-6)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.distance = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        r.normal[0] = 1.0
    with pytest.raises(ValueError):
        r.points[0, 0] = 1.0


def test_textbook_method_returns_the_textbook_result_itself() -> None:
    """``distance(..., method="gjk")`` is the textbook call: the same numbers, field by field."""
    for s1, M1, s2, M2 in random_pairs(9, 10):
        for method, fn in (("gjk", textbook.gjk), ("frank_wolfe", textbook.frank_wolfe)):
            a, b = distance(s1, M1, s2, M2, method=method), fn(s1, M1, s2, M2)
            assert (a.distance, a.iterations, a.in_collision, a.converged, a.method) == (
                b.distance,
                b.iterations,
                b.in_collision,
                b.converged,
                b.method,
            )
            np.testing.assert_array_equal(a.points, b.points)
            np.testing.assert_array_equal(a.normal, b.normal)


def test_homogeneous_matrices_are_placements() -> None:
    s1, M1, s2, M2 = random_pairs(8, 1)[0]
    assert distance(s1, M1.homogeneous, s2, M2.homogeneous).distance == distance(s1, M1, s2, M2).distance


# -- bad inputs -----------------------------------------------------------------------------------------------


def test_bad_inputs() -> None:
    s, M = shapes.sphere(0.1), pin.SE3.Identity()
    with pytest.raises(InvalidArgument, match="Coal shape"):
        distance("sphere", M, s, M)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="Coal shape"):
        collide(s, M, None, M)  # type: ignore[arg-type]
    with pytest.raises(DimensionError):
        distance(s, np.eye(3), s, M)
    with pytest.raises(NonFiniteInput):
        distance(s, M, s, np.full((4, 4), np.nan))
    with pytest.raises(NotARotation):
        distance(s, pin.SE3(2 * np.eye(3), np.zeros(3)), s, M)
    with pytest.raises(InvalidArgument, match="'coal', 'gjk', 'frank_wolfe'"):
        distance(s, M, s, M, method="epa")
    with pytest.raises(InvalidArgument, match="'default', 'polyak', 'nesterov'"):
        distance(s, M, s, M, gjk_variant="momentum")
    with pytest.raises(InvalidArgument, match="method='coal'"):
        distance(s, M, s, M, method="gjk", gjk_variant="nesterov")
    with pytest.raises(InvalidArgument, match="gjk_variant: expected one of"):  # not "use it with coal"
        distance(s, M, s, M, method="gjk", gjk_variant="momentum")
    for bad in (True, 0, None, np.array(["coal"])):
        with pytest.raises(InvalidArgument, match="method: expected one of"):
            distance(s, M, s, M, method=bad)  # type: ignore[arg-type]
        with pytest.raises(InvalidArgument, match="gjk_variant: expected one of"):
            distance(s, M, s, M, gjk_variant=bad)  # type: ignore[arg-type]
    assert distance(s, M, s, M, method=np.str_("gjk")).method == "gjk"  # numpy's strings are strings
    with pytest.raises(InvalidArgument, match="positive"):
        distance(s, M, s, M, tolerance=0.0)
    with pytest.raises(NonFiniteInput):
        distance(s, M, s, M, tolerance=float("nan"))
    for bad in (0, True, 2.5):
        with pytest.raises(InvalidArgument, match="max_iterations"):
            distance(s, M, s, M, max_iterations=bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="bounded"):
        distance(shapes.halfspace([0, 0, 1], 0), M, s, M, method="gjk")
    with pytest.raises(NonFiniteInput):
        collide(s, M, s, M, margin=float("inf"))
    with pytest.raises(InvalidArgument, match="max_contacts"):
        collide(s, M, s, M, max_contacts=0)
