"""§7.2 textbook narrow phase: support functions, Frank-Wolfe and GJK + EPA against closed forms and Coal.

Random scenes of every pair of shape kinds are built with a known answer, in two families:

- "vertex": for a unit direction n and a signed gap g, shape 2 is placed so that its support point
  s_{A₂}(−n) lands on s_{A₁}(n) + g n. For g > 0 the planes ⟨n, x⟩ = h₁(n) and h₁(n) + g enclose the gap,
  so the distance is exactly g, the witnesses are s_{A₁}(n) and s_{A₁}(n) + g n (unique: with a random n
  both support points are unique) and the normal is n. The closest point of D is then a vertex of D.
- "generic": shape 2 slides along a random direction, away from a placement where both shapes hold a common
  point, until Coal's distance is 0.05 L; there Coal's answer (p₁, p₂, normal n, distance d) is reliable.
  Translating shape 2 by (g − d) n moves D by (d − g) n inside its supporting half-space, so the distance
  becomes g with the same witness on shape 1. On polytopes these contacts are vertex-face or edge-edge: the
  closest point of D lies inside a face of D, where Frank-Wolfe zig-zags (far apart shapes would give
  vertex-vertex contacts, on which Frank-Wolfe ends in a few steps).

For g < 0 the shapes overlap; there Coal is the reference, and each answer is checked against the support
function of D: translating A₂ by depth · normal must bring the shapes into contact, i.e. h_D(normal) = depth.

Regimes (L = 0.3 m, the size of the shapes): separated g = 0.3 L, touching g = ±1e-4 L, penetrating g = −0.05 L.
±1e-4 L = ±3e-5 m can be decided by GJK (its upper and lower bounds on the distance are 1e-10 m apart) and
by Coal (its duality-gap test ‖x‖² − ⟨x, s⟩ ≤ 1e-12 m² bounds the distance error by 1e-12/3e-5 ≈ 3e-8 m).
Frank-Wolfe decides the overlapping side every time (no separating plane exists when 0 ∈ D) but, within its
10⁴ iterations, it certifies a positive gap on generic polytope contacts only from about 1e-2 L on: its
separating plane ⟨x_k, s_k⟩ > 0 needs the direction of x_k right to about gap/size, and it converges like
O(1/k) there. So Frank-Wolfe is compared with Coal at ±1e-2 L; at ±1e-4 L the test checks that it stays sound.

Coal settings: signed distance, DualityGap criterion with an absolute tolerance of 1e-12, EPA tolerance 1e-8.
A tighter EPA tolerance (1e-10 or 1e-12) makes Coal 3.0.3's EPA fail without a warning: it returns
−1.8e308 (−DBL_MAX) or depths that are wrong by up to 0.55 m.
"""

from __future__ import annotations

import functools
from os.path import join
from typing import Any, NamedTuple

import coal
import example_robot_data as erd
import numpy as np
import pinocchio as pin
import pytest

from robokit.collision import shapes
from robokit.errors import DimensionError, InvalidArgument, InvalidConfiguration, NonFiniteInput, NotARotation
from robokit.textbook import collision as tc

L = 0.3  # size of the random shapes [m]
KINDS = ("box", "sphere", "capsule", "cylinder", "cone", "ellipsoid", "hull", "panda")
POLYTOPES = {"box", "hull", "panda"}
REGIMES = {
    "separated": 0.3 * L,
    "touching_apart": 1e-4 * L,
    "touching_overlap": -1e-4 * L,
    "penetrating": -0.05 * L,
}
FW_TOUCHING = {"fw_touching_apart": 1e-2 * L, "fw_touching_overlap": -1e-2 * L}
# Frank-Wolfe runs on 10 of the 64 ordered pairs: a cycle through the kinds (each once as shape 1 and once as
# shape 2, polytopes against curved shapes) and two polytope pairs, where Frank-Wolfe is slowest.
_CYCLE = ("box", "sphere", "hull", "capsule", "panda", "cylinder", "cone", "ellipsoid")
FW_PAIRS = {(_CYCLE[i], _CYCLE[(i + 1) % 8]) for i in range(8)} | {("box", "hull"), ("panda", "hull")}
I = pin.SE3.Identity()


# -- helpers --------------------------------------------------------------------------------------------------


@functools.cache
def panda_mesh() -> coal.BVHModelOBBRSS:
    path = join(erd.getModelPath("panda_description"), "panda_description/meshes/collision/link4.stl")
    bvh = coal.MeshLoader().load(path, np.ones(3))
    bvh.buildConvexHull(True, "Qt")
    return bvh


def hull(points: np.ndarray) -> coal.ConvexBase:
    pts = coal.StdVec_Vec3s()
    for p in points:
        pts.append(p)
    return coal.ConvexBase.convexHull(pts, True, "Qt")


def make_shape(kind: str, rng: np.random.Generator) -> Any:
    u = rng.uniform
    return {
        "box": lambda: coal.Box(*u(0.05, 0.3, 3)),
        "sphere": lambda: coal.Sphere(u(0.05, 0.2)),
        "capsule": lambda: coal.Capsule(u(0.03, 0.1), u(0.05, 0.3)),
        "cylinder": lambda: coal.Cylinder(u(0.03, 0.1), u(0.05, 0.3)),
        "cone": lambda: coal.Cone(u(0.03, 0.1), u(0.05, 0.3)),
        "ellipsoid": lambda: coal.Ellipsoid(*u(0.05, 0.2, 3)),
        "hull": lambda: hull(rng.normal(size=(30, 3)) * 0.1),
        "panda": lambda: panda_mesh().convex,
    }[kind]()


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return pin.Quaternion(q / np.linalg.norm(q)).toRotationMatrix()


def unit(rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    d = rng.normal(size=(3,) if n is None else (n, 3))
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


class CoalAnswer(NamedTuple):
    distance: float
    points: np.ndarray
    normal: np.ndarray


def coal_distance(s1: Any, M1: pin.SE3, s2: Any, M2: pin.SE3) -> CoalAnswer:
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_convergence_criterion = coal.GJKConvergenceCriterion.DualityGap
    req.gjk_convergence_criterion_type = coal.GJKConvergenceCriterionType.Absolute
    req.gjk_tolerance, req.gjk_max_iterations = 1e-12, 1000
    req.epa_tolerance, req.epa_max_iterations = 1e-8, 256
    res = coal.DistanceResult()
    d = coal.distance(s1, M1, s2, M2, req, res)
    return CoalAnswer(d, np.array([res.getNearestPoint1(), res.getNearestPoint2()]), np.array(res.normal))


def h(shape: Any, M: pin.SE3, u: np.ndarray) -> float:
    """Support function h_A(u) = max_{x ∈ A} ⟨u, x⟩ of the placed shape."""
    return float(u @ tc.support_world(shape, M, u))


def h_D(case: Case, u: np.ndarray) -> float:
    s, _, _ = tc.minkowski_support(case.s1, case.M1, case.s2, case.M2, u)
    return float(u @ s)


def inside(shape: Any, M: pin.SE3, p: np.ndarray, directions: np.ndarray, tol: float = 1e-9) -> bool:
    """p ∈ A, tested by ⟨u, p⟩ ≤ h_A(u) on many directions u (a convex set is the intersection of them)."""
    return all(u @ p <= h(shape, M, u) + tol for u in directions)


class Case(NamedTuple):
    kinds: tuple[str, str]
    s1: Any
    M1: pin.SE3
    s2: Any
    M2: pin.SE3
    n: np.ndarray  # construction direction, unit
    p1: np.ndarray  # s_{A₁}(n): the witness on shape 1 when gap > 0
    gap: float


def build_case(kinds: tuple[str, str], gap: float, family: str, rng: np.random.Generator) -> Case:
    s1, s2 = make_shape(kinds[0], rng), make_shape(kinds[1], rng)
    M1 = pin.SE3(random_rotation(rng), rng.normal(size=3) * 0.1)
    R2, n = random_rotation(rng), unit(rng)
    if family == "vertex":
        p1 = tc.support_world(s1, M1, n)
        M2 = pin.SE3(R2, p1 + gap * n - tc.support_world(s2, pin.SE3(R2, np.zeros(3)), -n))
        return Case(kinds, s1, M1, s2, M2, n, p1, gap)
    # "generic": from a placement where both shapes hold the point c, slide A₂ along n until Coal's distance
    # is 0.05 L (bisection: the distance is increasing in the slide once the shapes are apart)
    axes = np.vstack([np.eye(3), -np.eye(3)])
    c = np.mean([tc.support_world(s1, M1, e) for e in axes], axis=0)  # a convex combination: c ∈ A₁
    c2 = np.mean([tc.support_world(s2, pin.SE3(R2, np.zeros(3)), e) for e in axes], axis=0)
    lo, hi = 0.0, 2.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (
            (mid, hi)
            if coal_distance(s1, M1, s2, pin.SE3(R2, c - c2 + mid * n)).distance < 0.05 * L
            else (lo, mid)
        )
    near = pin.SE3(R2, c - c2 + hi * n)
    ref = coal_distance(s1, M1, s2, near)
    M2 = pin.SE3(R2, near.translation + (gap - ref.distance) * ref.normal)
    return Case(kinds, s1, M1, s2, M2, ref.normal, ref.points[0], gap)


@functools.cache
def scene(regime: str, family: str) -> list[Case]:
    gaps = REGIMES | FW_TOUCHING
    rng = np.random.default_rng(100 * list(gaps).index(regime) + ["vertex", "generic"].index(family) + 7100)
    pairs = [(a, b) for a in KINDS for b in KINDS]
    if regime in FW_TOUCHING:
        pairs = sorted(FW_PAIRS)
    return [build_case(pair, gaps[regime], family, rng) for pair in pairs]


@functools.cache
def coal_answers(regime: str, family: str) -> list[CoalAnswer]:
    return [coal_distance(c.s1, c.M1, c.s2, c.M2) for c in scene(regime, family)]


DIRECTIONS = np.vstack([np.eye(3), -np.eye(3), unit(np.random.default_rng(5), 40)])


# -- support functions (§7.2.3) -------------------------------------------------------------------------------


def surface_samples(shape: Any, rng: np.random.Generator) -> np.ndarray:
    """Points of the shape (local frame) sampled from its geometry, independently of the support code."""
    circle = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
    ring = np.stack([np.cos(circle), np.sin(circle), np.zeros_like(circle)], axis=1)
    sphere = unit(rng, 40_000)
    if isinstance(shape, coal.Box):
        corners = np.array(np.meshgrid(*[[-x, x] for x in shape.halfSide])).reshape(3, -1).T
        return np.vstack([corners, rng.uniform(-1, 1, (1000, 3)) * shape.halfSide])
    if isinstance(shape, coal.Sphere):
        return shape.radius * sphere
    if isinstance(shape, coal.Capsule):
        z = np.array([0.0, 0.0, shape.halfLength])
        return np.vstack([shape.radius * sphere + z, shape.radius * sphere - z])
    if isinstance(shape, coal.Cylinder):
        z = np.array([0.0, 0.0, shape.halfLength])
        return np.vstack([shape.radius * ring + z, shape.radius * ring - z])
    if isinstance(shape, coal.Cone):
        z = np.array([0.0, 0.0, shape.halfLength])
        return np.vstack([z, shape.radius * ring - z])
    if isinstance(shape, coal.Ellipsoid):
        return shape.radii * sphere
    if isinstance(shape, coal.ConvexBase):
        return np.array(shape.points())
    return np.array(shape.vertices())


def in_local_shape(shape: Any, x: np.ndarray, eps: float = 1e-12) -> bool:
    """Closed-form membership test, local frame."""
    if isinstance(shape, coal.Box):
        return bool(np.all(np.abs(x) <= shape.halfSide + eps))
    if isinstance(shape, coal.Sphere):
        return bool(np.linalg.norm(x) <= shape.radius + eps)
    if isinstance(shape, coal.Capsule):
        z = np.clip(x[2], -shape.halfLength, shape.halfLength)
        return bool(np.linalg.norm(x - [0.0, 0.0, z]) <= shape.radius + eps)
    if isinstance(shape, coal.Cylinder):
        return bool(np.linalg.norm(x[:2]) <= shape.radius + eps and abs(x[2]) <= shape.halfLength + eps)
    if isinstance(shape, coal.Cone):
        r = shape.radius * (shape.halfLength - x[2]) / (2 * shape.halfLength)  # apex at +halfLength
        return bool(abs(x[2]) <= shape.halfLength + eps and np.linalg.norm(x[:2]) <= r + eps)
    if isinstance(shape, coal.Ellipsoid):
        return bool(np.sum((x / shape.radii) ** 2) <= 1.0 + eps)
    vertices = np.array(shape.points() if isinstance(shape, coal.ConvexBase) else shape.vertices())
    return bool(np.any(np.all(vertices == x, axis=1)))  # a polytope's support point is one of its vertices


@pytest.mark.parametrize("kind", [*KINDS, "mesh"])
def test_support_is_the_max_over_sampled_points(kind: str) -> None:
    """⟨d, s(d)⟩ ≥ ⟨d, x⟩ for every sample x, s(d) ∈ A, and the max over the samples reaches ⟨d, s(d)⟩
    (exactly on polytopes; to the sampling resolution on curved shapes)."""
    rng = np.random.default_rng(11)
    shape = panda_mesh() if kind == "mesh" else make_shape(kind, rng)
    X = surface_samples(shape, rng)
    exact = kind in POLYTOPES | {"mesh"}
    for d in np.vstack([unit(rng, 50) * rng.uniform(1e-3, 1e3, (50, 1)), np.eye(3), -np.eye(3)]):
        s = tc.support(shape, d)
        best = np.max(X @ d)
        assert d @ s >= best - 1e-12 * np.linalg.norm(d)
        assert d @ s - best <= (1e-12 if exact else 2e-3 * L) * np.linalg.norm(d)
        assert in_local_shape(shape, s)


def test_support_of_a_mesh_is_the_support_of_its_convex_hull() -> None:
    rng = np.random.default_rng(12)
    bvh = panda_mesh()
    for d in unit(rng, 100):
        assert d @ tc.support(bvh, d) == pytest.approx(d @ tc.support(bvh.convex, d), abs=1e-15)


def test_support_closed_forms_ties_and_zero_direction() -> None:
    box, sphere, ellipsoid = coal.Box(0.2, 0.4, 0.6), coal.Sphere(0.5), coal.Ellipsoid(0.1, 0.2, 0.3)
    capsule, cylinder, cone = coal.Capsule(0.1, 0.4), coal.Cylinder(0.1, 0.4), coal.Cone(0.1, 0.4)
    np.testing.assert_array_equal(tc.support(box, [1.0, -2.0, 3.0]), [0.1, -0.2, 0.3])
    np.testing.assert_array_equal(
        tc.support(box, [1.0, 0.0, -0.0]), [0.1, 0.2, 0.3]
    )  # zero counts as positive
    np.testing.assert_allclose(tc.support(sphere, [3.0, 4.0, 0.0]), [0.3, 0.4, 0.0], atol=1e-15)
    np.testing.assert_allclose(tc.support(ellipsoid, [1.0, 0.0, 0.0]), [0.1, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(
        tc.support(capsule, [1.0, 0.0, -1.0]), [0.1 / np.sqrt(2), 0, -0.2 - 0.1 / np.sqrt(2)]
    )
    np.testing.assert_allclose(tc.support(cylinder, [0.0, 2.0, 1.0]), [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(tc.support(cone, [0.0, 0.0, 1.0]), [0.0, 0.0, 0.2])  # apex at +halfLength
    np.testing.assert_allclose(
        tc.support(cone, [0.0, 1.0, -1.0]), [0.0, 0.1, -0.2]
    )  # base rim at −halfLength
    zero = np.zeros(3)  # d = 0: every point maximises; the documented choice is returned
    np.testing.assert_array_equal(tc.support(box, zero), [0.1, 0.2, 0.3])
    for shape in (sphere, ellipsoid):
        np.testing.assert_array_equal(tc.support(shape, zero), zero)
    for shape, z in ((capsule, 0.2), (cylinder, 0.2), (cone, 0.2)):
        np.testing.assert_array_equal(tc.support(shape, zero), [0.0, 0.0, z])
    np.testing.assert_array_equal(tc.support(panda_mesh().convex, zero), panda_mesh().convex.points()[0])
    # positively homogeneous of degree 0, also at the edges of the floating-point range
    rng = np.random.default_rng(13)
    for kind in KINDS:
        shape = make_shape(kind, rng)
        d = unit(rng)
        for scale in (1e-300, 1e-8, 1e8, 1e300):
            np.testing.assert_allclose(tc.support(shape, scale * d), tc.support(shape, d), atol=1e-15)
        assert tc.support(shape, d) is not tc.support(shape, d)  # a new array each call


def test_swept_sphere_radius_inflates_the_support_and_the_distance() -> None:
    box = coal.Box(0.2, 0.2, 0.2)
    box.setSweptSphereRadius(0.05)
    d = np.array([1.0, 2.0, 2.0])
    np.testing.assert_allclose(tc.support(box, d), [0.1, 0.1, 0.1] + 0.05 * d / 3.0)
    M2 = pin.SE3(random_rotation(np.random.default_rng(14)), np.array([0.5, 0.1, 0.0]))
    sphere = coal.Sphere(0.1)
    assert tc.gjk(box, I, sphere, M2).distance == pytest.approx(
        coal_distance(box, I, sphere, M2).distance, abs=1e-9
    )


def test_support_world_and_minkowski_support() -> None:
    rng = np.random.default_rng(15)
    for kind in KINDS:
        s1, s2 = make_shape(kind, rng), make_shape("cone", rng)
        M1, M2 = (pin.SE3(random_rotation(rng), rng.normal(size=3)) for _ in range(2))
        d = unit(rng) * 2.0
        x = tc.support_world(s1, M1, d)
        np.testing.assert_allclose(x, M1.act(tc.support(s1, M1.rotation.T @ d)), atol=1e-14)
        np.testing.assert_array_equal(x, tc.support_world(s1, M1.homogeneous, d))  # a 4×4 matrix works too
        s, x1, x2 = tc.minkowski_support(s1, M1, s2, M2, d)
        np.testing.assert_array_equal(x1, x)
        np.testing.assert_array_equal(x2, tc.support_world(s2, M2, -d))
        np.testing.assert_array_equal(s, x1 - x2)
        assert d @ s == pytest.approx(h(s1, M1, d) + h(s2, M2, -d), abs=1e-14)  # h_D(d) = h₁(d) + h₂(−d)


# -- the simplex subroutine of GJK (§7.2.4) -------------------------------------------------------------------


@pytest.mark.parametrize(
    "P",
    [
        [[1.0, 2.0, 3.0]],
        [[1.0, -1.0, 0.5], [1.0, 1.0, 0.5]],  # segment, closest point inside
        [[1.0, 1.0, 1.0], [2.0, 1.0, 1.0], [1.0, 1.0, 1.0]],  # repeated point
        [[-1.0, 0.3, 0.2], [0.0, 0.3, 0.2], [1.0, 0.3, 0.2]],  # collinear triangle
        [[-1.0, -1.0, 0.1], [2.0, -1.0, 0.1], [-1.0, 2.0, 0.1]],  # triangle above the origin
        [[-1.0, -1.0, 0.1], [2.0, -1.0, 0.1], [-1.0, 2.0, 0.1], [0.5, 0.5, 0.1]],  # flat tetrahedron
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 1.0], [2.0, 0.0, 0.0]],  # closest point is a vertex
        [[1.0, 0.0, 0.0], [1.0, 1e-9, 0.0], [1.0, 0.0, 1e-9], [1.0 + 1e-9, 0.0, 0.0]],  # tiny tetrahedron
    ],
)
def test_closest_point_on_simplex_satisfies_the_optimality_condition(P: list[list[float]]) -> None:
    """v is the closest point of conv(P) to 0 iff v ∈ conv(P) and ⟨v, p − v⟩ ≥ 0 for every vertex p."""
    P = np.array(P)
    v, lam, idx = tc.closest_point_on_simplex(P)
    assert np.all(lam > 0.0) and lam.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(v, lam @ P[idx], atol=1e-15)
    assert np.all((P - v) @ v >= -1e-12)


def test_closest_point_on_random_simplices_and_a_tetrahedron_around_the_origin() -> None:
    rng = np.random.default_rng(16)
    for m in (2, 3, 4) * 100:
        P = rng.normal(size=(m, 3)) + rng.normal(size=3)
        v, lam, idx = tc.closest_point_on_simplex(P)
        np.testing.assert_allclose(v, lam @ P[idx], atol=1e-14)
        assert np.all((P - v) @ v >= -1e-12)
    tetra = np.array([[1.0, 0, 0], [-1, 1, 0], [-1, -1, 1], [-1, -1, -1]])
    v, lam, idx = tc.closest_point_on_simplex(tetra)
    assert np.linalg.norm(v) < 1e-15 and len(idx) == 4


# -- analytic cases -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("distance", [0.3, 1e-5, -1e-5, -0.05])
def test_sphere_sphere_closed_form_and_coal_convention(distance: float) -> None:
    r1, r2 = 0.2, 0.1
    rng = np.random.default_rng(17)
    c1, n = rng.normal(size=3), unit(rng)
    c2 = c1 + (r1 + r2 + distance) * n
    M1, M2 = pin.SE3(random_rotation(rng), c1), pin.SE3(random_rotation(rng), c2)
    expected = np.array([c1 + r1 * n, c2 - r2 * n])
    ref = coal_distance(coal.Sphere(r1), M1, coal.Sphere(r2), M2)
    # apart, D is a ball and GJK lands on the answer; overlapping, EPA approximates the ball by a polytope:
    # depth to τ = 1e-10, but points and normal only to about √(τ·radius) ≈ 1e-5
    atol = 1e-8 if distance > 0 else 1e-4
    for res in (tc.gjk(coal.Sphere(r1), M1, coal.Sphere(r2), M2), ref):
        assert res.distance == pytest.approx(distance, abs=1e-9)
        np.testing.assert_allclose(res.points, expected, atol=atol)
        np.testing.assert_allclose(res.normal, n, atol=atol)
    fw = tc.frank_wolfe(coal.Sphere(r1), M1, coal.Sphere(r2), M2)
    assert fw.in_collision == (distance < 0) and fw.converged
    if distance > 0:
        assert fw.distance == pytest.approx(distance, abs=1e-6)
        np.testing.assert_allclose(fw.points, expected, atol=1e-5)
    else:
        assert fw.distance == 0.0 and np.all(fw.normal == 0.0)  # no EPA in Frank-Wolfe


def test_nearly_concentric_spheres_epa_reports_a_lower_bound() -> None:
    """D is a ball around the origin: EPA must refine it everywhere; out of budget, it says so and its depth is
    the inscribed polytope's, a lower bound."""
    res = tc.gjk(coal.Sphere(0.1), I, coal.Sphere(0.2), pin.SE3(np.eye(3), np.array([1e-3, 0, 0])))
    assert res.in_collision and not res.converged
    assert -(0.3 - 1e-3) <= res.distance < -0.95 * (0.3 - 1e-3)
    np.testing.assert_allclose(res.points[1] - res.points[0], res.distance * res.normal, atol=1e-12)


@pytest.mark.parametrize("gap", [0.05, 1e-6, 0.0, -1e-6, -0.05])
def test_axis_aligned_boxes(gap: float) -> None:
    """Boxes side by side along x with overlaps in y and z larger than |gap|: distance = gap, normal = e_x."""
    b1, b2 = coal.Box(0.2, 0.4, 0.6), coal.Box(0.4, 0.2, 0.2)
    M2 = pin.SE3(np.eye(3), np.array([0.1 + 0.2 + gap, 0.05, -0.1]))
    for impl in (tc.gjk, coal_distance):
        res = impl(b1, I, b2, M2)
        assert res.distance == pytest.approx(gap, abs=1e-9)
        if gap != 0.0:
            np.testing.assert_allclose(res.normal, [1.0, 0.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(res.points[:, 0], [0.1, 0.1 + gap], atol=1e-9)
    g = tc.gjk(b1, I, b2, M2)
    assert g.in_collision == (gap <= 0.0) and g.converged
    assert inside(b1, I, g.points[0], DIRECTIONS) and inside(b2, M2, g.points[1], DIRECTIONS)
    fw = tc.frank_wolfe(b1, I, b2, M2)
    assert fw.in_collision == (gap <= 0.0)
    if gap > 1e-3:
        assert fw.distance == pytest.approx(gap, abs=1e-6) and fw.converged


def test_coplanar_triangles_flat_minkowski_difference() -> None:
    """Two overlapping triangles in one plane: D is flat, EPA cannot blow up a tetrahedron; depth 0."""
    t1 = coal.TriangleP(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t2 = coal.TriangleP(np.array([0.2, 0.2, 0]), np.array([1.2, 0.2, 0]), np.array([0.2, 1.2, 0]))
    res = tc.gjk(t1, I, t2, I)
    assert res.in_collision and res.converged and res.distance == 0.0
    np.testing.assert_allclose(np.abs(res.normal), [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(res.points[0], res.points[1], atol=1e-12)


# -- random pairs of every shape kind against Coal ----------------------------------------------------------


def check_witnesses(case: Case, res: tc.DistanceResult) -> None:
    assert res.points.shape == (2, 3) and res.normal.shape == (3,)
    assert np.linalg.norm(res.normal) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(res.points[1] - res.points[0], res.distance * res.normal, atol=1e-9)
    assert inside(case.s1, case.M1, res.points[0], DIRECTIONS)
    assert inside(case.s2, case.M2, res.points[1], DIRECTIONS)


FAMILIES = pytest.mark.parametrize("family", ["vertex", "generic"])


@FAMILIES
@pytest.mark.parametrize("regime", list(REGIMES))
def test_gjk_against_coal_and_the_construction(regime: str, family: str) -> None:
    coal_wrong = []
    for case, ref in zip(scene(regime, family), coal_answers(regime, family), strict=True):
        res = tc.gjk(case.s1, case.M1, case.s2, case.M2)
        where = f"{case.kinds}, {family} family, regime {regime}"
        polytopes = set(case.kinds) <= POLYTOPES
        assert res.converged, where
        assert res.in_collision == (ref.distance < 0.0) == (case.gap < 0.0), where
        check_witnesses(case, res)
        if case.gap > 0.0:  # the exact answer is known
            exact = 1e-9 if family == "vertex" or polytopes else 1e-7  # "generic": Coal's normal
            assert res.distance == pytest.approx(case.gap, abs=exact), where
            assert ref.distance == pytest.approx(case.gap, abs=1e-6), where
            if polytopes or family == "vertex":  # witnesses: exact on polytopes, to √(τ·radius) on curves
                np.testing.assert_allclose(
                    res.points[0], case.p1, atol=1e-8 if polytopes else 1e-5, err_msg=where
                )
            if case.gap > 1e-2 and (polytopes or family == "vertex"):  # at a gap g, ‖x_k‖ − g ≤ τ only
                # pins the direction of x_k to √(2τ/g): 3e-3 at the touching gap
                tol = 1e-8 if polytopes else 1e-3
                np.testing.assert_allclose(res.normal, case.n, atol=tol, err_msg=where)
        else:  # our normal is a translation direction that achieves our depth: h_D(normal) = depth
            assert h_D(case, res.normal) == pytest.approx(-res.distance, abs=1e-9), where
        if abs(res.distance - ref.distance) > 1e-6:
            coal_wrong.append((case, ref, res))
    for case, ref, res in coal_wrong:  # only where Coal's answer is refuted by its own normal or by ours
        assert case.gap < 0.0
        coal_normal_does_not_separate = h_D(case, ref.normal) > -ref.distance + 1e-7
        ours_is_shallower = -res.distance < -ref.distance - 1e-7  # and h_D(our normal) = our depth, checked
        assert coal_normal_does_not_separate or ours_is_shallower, case.kinds


@FAMILIES
@pytest.mark.parametrize("regime", list(REGIMES) + list(FW_TOUCHING))
def test_frank_wolfe_against_coal(regime: str, family: str) -> None:
    for case, ref in zip(scene(regime, family), coal_answers(regime, family), strict=True):
        if case.kinds not in FW_PAIRS:
            continue
        res = tc.frank_wolfe(case.s1, case.M1, case.s2, case.M2)
        where = f"{case.kinds}, {family} family, regime {regime}"
        overlap = ref.distance < 0.0
        assert overlap == (case.gap < 0.0), where
        if overlap:  # sound: no separating plane exists, so Frank-Wolfe can only report a collision
            assert res.in_collision and res.distance == 0.0 and np.all(res.normal == 0.0), where
            assert inside(case.s1, case.M1, res.points[0], DIRECTIONS), where
            assert inside(case.s2, case.M2, res.points[1], DIRECTIONS), where
            if regime == "penetrating":
                assert res.converged and np.linalg.norm(res.points[0] - res.points[1]) <= 1e-6, where
        elif regime == "touching_apart" and res.in_collision:  # undecided within the budget, and says so
            assert not res.converged and res.iterations == 10_000, where
        else:  # decided: same status as Coal, and ‖x_k‖ is an upper bound on the distance, within 1e-4 when
            # apart; near contact Frank-Wolfe's O(1/k) rate on polytopes leaves ‖x_k‖ − d ≈ 3e-4 after 10⁴ steps
            assert not res.in_collision, where
            check_witnesses(case, res)
            assert res.distance >= case.gap - 1e-7, where
            assert res.distance == pytest.approx(ref.distance, abs=1e-4 if regime == "separated" else 1e-3), (
                where
            )


def test_gjk_needs_far_fewer_iterations_than_frank_wolfe_on_polytopes() -> None:
    """Generic contacts between polytopes, same tolerance 1e-6 m: GJK ends in a few steps, Frank-Wolfe
    zig-zags (its budget is cut to 2000 to keep the test fast)."""
    gjk_its, fw_its = [], []
    for case in scene("separated", "generic"):
        if set(case.kinds) <= POLYTOPES:
            gjk_its.append(tc.gjk(case.s1, case.M1, case.s2, case.M2, tolerance=1e-6).iterations)
            fw = tc.frank_wolfe(case.s1, case.M1, case.s2, case.M2, tolerance=1e-6, max_iterations=2000)
            fw_its.append(fw.iterations)
    assert max(gjk_its) <= 12
    assert np.median(fw_its) >= 20 * np.median(gjk_its)


# -- bad inputs ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "unbounded", [coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0), coal.Plane(np.array([0.0, 0.0, 1.0]), 0.0)]
)
def test_unbounded_shapes_are_rejected(unbounded: Any) -> None:
    box = coal.Box(0.1, 0.1, 0.1)
    calls = [
        lambda: tc.support(unbounded, [0.0, 0.0, 1.0]),
        lambda: tc.support_world(unbounded, I, [0.0, 0.0, 1.0]),
        lambda: tc.minkowski_support(box, I, unbounded, I, [0.0, 0.0, 1.0]),
        lambda: tc.gjk(unbounded, I, box, I),
        lambda: tc.frank_wolfe(box, I, unbounded, I),
    ]
    for call in calls:
        with pytest.raises(InvalidArgument, match="unbounded"):
            call()


@pytest.mark.parametrize("not_a_shape", ["box", None, np.zeros(3), coal.Transform3s()])
def test_non_shapes_are_rejected(not_a_shape: Any) -> None:
    with pytest.raises(InvalidArgument, match="bounded convex Coal shape"):
        tc.support(not_a_shape, [1.0, 0.0, 0.0])
    with pytest.raises(InvalidArgument):
        tc.gjk(coal.Sphere(0.1), I, not_a_shape, I)


@pytest.mark.parametrize(
    ("direction", "error"),
    [
        ([np.nan, 0.0, 0.0], NonFiniteInput),
        ([np.inf, 0.0, 0.0], NonFiniteInput),
        ([1.0, 0.0], DimensionError),
        (np.ones((3, 1)), DimensionError),
        (["x", "y", "z"], InvalidArgument),
    ],
)
def test_bad_directions(direction: Any, error: type[Exception]) -> None:
    box = coal.Box(0.1, 0.1, 0.1)
    for call in (
        lambda: tc.support(box, direction),
        lambda: tc.support_world(box, I, direction),
        lambda: tc.minkowski_support(box, I, box, I, direction),
    ):
        with pytest.raises(error):
            call()


def _with_nan() -> np.ndarray:
    M = np.eye(4)
    M[0, 3] = np.nan
    return M


@pytest.mark.parametrize(
    ("placement", "error"),
    [
        (np.eye(3), DimensionError),
        (2.0 * np.eye(4), InvalidConfiguration),  # last row is not [0 0 0 1]
        (np.diag([1.0, 1.0, -1.0, 1.0]), NotARotation),  # a reflection
        (pin.SE3(2.0 * np.eye(3), np.zeros(3)), NotARotation),  # pin.SE3 accepts any 3×3 block
        (_with_nan(), NonFiniteInput),
        ("identity", InvalidArgument),
    ],
)
def test_bad_placements(placement: Any, error: type[Exception]) -> None:
    box = coal.Box(0.1, 0.1, 0.1)
    for call in (
        lambda: tc.support_world(box, placement, [1.0, 0.0, 0.0]),
        lambda: tc.minkowski_support(box, I, box, placement, [1.0, 0.0, 0.0]),
        lambda: tc.gjk(box, placement, box, I),
        lambda: tc.frank_wolfe(box, I, box, placement),
    ):
        with pytest.raises(error):
            call()


@pytest.mark.parametrize(
    "options",
    [
        {"tolerance": 0.0},
        {"tolerance": -1e-6},
        {"tolerance": np.nan},
        {"tolerance": "1e-6"},
        {"max_iterations": 0},
        {"max_iterations": 2.5},
        {"max_iterations": True},
    ],
)
def test_bad_options(options: dict[str, Any]) -> None:
    box = coal.Box(0.1, 0.1, 0.1)
    error = NonFiniteInput if options.get("tolerance") is np.nan else InvalidArgument
    for algorithm in (tc.gjk, tc.frank_wolfe):
        with pytest.raises(error):
            algorithm(box, I, box, I, **options)
    with pytest.raises(InvalidArgument, match="epa_max_iterations"):
        tc.gjk(box, I, box, I, epa_max_iterations=0)


@pytest.mark.parametrize("P", [np.zeros((5, 3)), np.zeros((3, 2)), np.zeros(3), np.zeros((0, 3))])
def test_closest_point_on_simplex_refuses_what_is_not_a_simplex(P: np.ndarray) -> None:
    with pytest.raises(DimensionError):
        tc.closest_point_on_simplex(P)
    with pytest.raises(NonFiniteInput):
        tc.closest_point_on_simplex(np.array([[np.nan, 0.0, 0.0]]))
    for not_numbers in ([[0.0, 0.0, 1.0], [1.0, 0.0]], [["a", "b", "c"]], [[True, False, True]]):
        with pytest.raises(InvalidArgument, match="real numbers"):
            tc.closest_point_on_simplex(not_numbers)  # type: ignore[arg-type]


def test_away_steps_reach_1e_4_where_plain_frank_wolfe_zig_zags() -> None:
    """Random separated polytope pairs: plain Frank-Wolfe often spends its budget zig-zagging (O(1/k)), the
    away-step variant converges (linearly on polytopes); both are upper bounds and agree with Coal."""
    rng = np.random.default_rng(3)
    hull = shapes.convex_hull(rng.normal(size=(30, 3)) * 0.2)
    polytopes = [coal.Box(0.4, 0.2, 0.6), hull, coal.Box(0.1, 0.3, 0.2)]
    unconverged = {False: 0, True: 0}
    pairs = 0
    while pairs < 12:
        a, b = polytopes[rng.integers(3)], polytopes[rng.integers(3)]
        M1, M2 = (pin.SE3(pin.exp3(rng.normal(size=3) * 2), rng.normal(size=3) * 0.3) for _ in range(2))
        ref = coal_distance(a, M1, b, M2).distance
        if ref <= 1e-3:
            continue
        pairs += 1
        for away in (False, True):
            fw = tc.frank_wolfe(a, M1, b, M2, max_iterations=2000, away_steps=away)
            assert not fw.in_collision and fw.distance >= ref - 1e-9
            if away:
                assert fw.converged and fw.distance - ref < 1e-4
            unconverged[away] += not fw.converged
    assert unconverged[True] == 0 < unconverged[False]
    with pytest.raises(InvalidArgument, match="away_steps"):
        tc.frank_wolfe(a, M1, b, M2, away_steps="yes")
