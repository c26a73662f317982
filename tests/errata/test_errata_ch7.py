"""The errata of Chapter 7 and §6.2: every erratum is confirmed by computation with a seeded generator, the
checks are reproducible, the module's errata are merged into ``robokit.errata.ERRATA``, and the transcriptions
are faithful (the printed formulas agree with the truth where the print is right), so that each erratum
measures the notes and not a strawman."""

from __future__ import annotations

import itertools
import json
import math
import os
import re
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import HalfspaceIntersection

from robokit import errata
from robokit.course import SECTIONS
from robokit.errata import chapter7 as ch7

SEEDS = (0, 20241119)
NOTES = Path(
    os.environ.get("ROBOKIT_NOTES", Path(__file__).resolve().parents[2].parent / "shared" / "course-notes.md")
)
ORIGIN = coal.Transform3s(np.eye(3), np.zeros(3))


def _at(p: np.ndarray, R: np.ndarray | None = None) -> coal.Transform3s:
    return coal.Transform3s(np.eye(3) if R is None else R, np.asarray(p, dtype=float))


def _sd(s1: coal.CollisionGeometry, T1: coal.Transform3s, s2: coal.CollisionGeometry, T2) -> float:
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    return float(coal.distance(s1, T1, s2, T2, req, coal.DistanceResult()))


def _mesh_volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Signed volume enclosed by a closed mesh (divergence theorem): positive iff the faces point outwards."""
    v = vertices[triangles]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


# -- the table ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module", params=SEEDS)
def results(request: pytest.FixtureRequest) -> list[errata.ErratumResult]:
    return errata.compute(request.param)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("erratum", ch7.ERRATA, ids=[f"{e.section} {e.title}" for e in ch7.ERRATA])
def test_each_chapter7_erratum_is_confirmed(erratum: errata.Erratum, seed: int) -> None:
    printed, corrected = erratum.check(np.random.default_rng(seed))
    assert math.isnan(printed) or printed > erratum.threshold, (erratum.title, printed)
    assert corrected < erratum.tolerance, (erratum.title, corrected)


def test_chapter7_errata_are_confirmed_in_the_merged_table(results: list[errata.ErratumResult]) -> None:
    titles = {e.title for e in ch7.ERRATA}
    mine = [r for r in results if r.title in titles]
    assert len(mine) == len(ch7.ERRATA)
    assert all(r.confirmed for r in mine), [r.title for r in mine if not r.confirmed]


def test_chapter7_errata_are_merged_and_sorted() -> None:
    merged = errata.ERRATA
    for e in ch7.ERRATA:
        assert sum(x is e for x in merged) == 1, e.title
    for kind in errata.KINDS:  # the errors first, then the remarks, each group sorted by section
        keys = [tuple(int(p) for p in e.section.split(".")) for e in merged if e.kind == kind]
        assert keys == sorted(keys)
    assert {e.section.split(".")[0] for e in ch7.ERRATA} == {"6", "7"}
    # stable sort: within a kind and a section the errata keep the module's order
    order = [e.title for e in merged if e in ch7.ERRATA]
    assert order == [
        e.title
        for e in sorted(
            ch7.ERRATA, key=lambda e: (errata.KINDS.index(e.kind), tuple(map(int, e.section.split("."))))
        )
    ]
    toc = {number for number, _ in SECTIONS}
    for e in ch7.ERRATA:
        assert e.section in toc, e.section
        assert e.threshold > e.tolerance > 0
        assert all(getattr(e, f).strip() for f in ("title", "printed", "corrected", "explanation", "metric"))
    assert len({e.title for e in merged}) == len(merged)


@pytest.mark.parametrize("erratum", ch7.ERRATA, ids=[f"{e.section} {e.title}" for e in ch7.ERRATA])
def test_each_check_is_deterministic_for_a_seed(erratum: errata.Erratum) -> None:
    first = erratum.check(np.random.default_rng(11))
    np.random.default_rng(99).normal(size=10)  # unrelated draws elsewhere change nothing
    assert json.dumps(first) == json.dumps(erratum.check(np.random.default_rng(11)))


def test_errors_come_out_of_the_data() -> None:
    # the measured (not structural) errata: their printed error changes with the inputs
    sampled = [e for e in ch7.ERRATA if e.section in {"6.2.1", "7.1.3"} or "K_o − K_r" in e.title]
    sampled += [e for e in ch7.ERRATA if "penetration" in e.title or "Frank-Wolfe" in e.title]
    assert len(sampled) == 5
    for e in sampled:
        printed = {e.check(np.random.default_rng(seed))[0] for seed in range(3)}
        assert len(printed) > 1, e.title


def test_reading_based_remark_is_marked() -> None:
    (e,) = [e for e in ch7.ERRATA if e.section == "6.2.1"]
    assert "φ(M_K°)" in e.printed and "φ_M(K_M°)" in e.corrected
    assert "reading-based" in e.explanation and "no computation" in e.explanation


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_quotes_are_in_the_notes() -> None:
    text = re.sub(r"\s+", " ", NOTES.read_text(encoding="utf-8"))
    for quote in (
        r"S_q = \phi_1(K_1^\circ), \dots, \phi(M_K^\circ), K_{M+1}^\circ, \dots, K_N^\circ",
        r"\exists i \neq j \leq M, \phi_i(K_i^\circ) \cap \phi_j(K_j^\circ) \neq \emptyset",
        "a rigid body K_r that can be translated without rotating. The configuration space is $SE(2)$",
        r"K_r + K_o = \{ x + y \mid x \in K_r, y \in K_o \}",
        "If there is a path outside the Minkowski sum, then it is possible to find a path to move the body",
        "such that any object is in exactly one subpart of the scene. Therefore, two objects are colliding "
        "only if they are children of the same node of the tree",
        "If the minimum is zero, then the two objects are in contact. The solution to this problem is the "
        "contact point. If the shapes are meshes, we can rewrite the problem as:",
        "is the number of faces of the mesh of",
        r"\frac{1}{2} \|x_1 - x_2\|^2 = \min_{x \in \mathcal{D}} \|x\|^2",
        r"where both f and \mathcal{D} are convex. In the case of collision detection:",
        r"\mathcal{D} = \mathcal{A}_1 - \mathcal{A}_2",
    ):
        assert quote in text, quote


# -- §6.2.1 --------------------------------------------------------------------------------------------------


def test_c_obs_pairs_are_bodies_of_different_joints() -> None:
    model, geom_model, q_default = ch7._panda_collision()
    objs = geom_model.geometryObjects
    printed = ch7.printed_c_obs_pairs(model, geom_model)
    corrected = ch7.corrected_c_obs_pairs(model, geom_model)
    assert set(corrected) < set(printed)
    for a, b in printed:
        assert (
            objs[a].parentJoint != objs[b].parentJoint and max(objs[a].parentJoint, objs[b].parentJoint) > 0
        )
    removed = set(printed) - set(corrected)
    for a, b in removed:
        ja, jb = objs[a].parentJoint, objs[b].parentJoint
        assert model.parents[ja] == jb or model.parents[jb] == ja
    # the reference posture: in 𝒞_obs as printed, only through joined bodies; free with the correction
    assert ch7.in_c_obs(model, geom_model, q_default, printed)
    assert set(ch7.in_c_obs(model, geom_model, q_default, printed)) <= removed
    assert not ch7.in_c_obs(model, geom_model, q_default, corrected)


def test_pairs_always_in_contact_are_bodies_joined_by_a_joint(rng: np.random.Generator) -> None:
    model, geom_model, _ = ch7._panda_collision()
    printed = ch7.printed_c_obs_pairs(model, geom_model)
    removed = set(printed) - set(ch7.corrected_c_obs_pairs(model, geom_model))
    qs = [rng.uniform(model.lowerPositionLimit, model.upperPositionLimit) for _ in range(15)]
    always = set.intersection(*(set(ch7.in_c_obs(model, geom_model, q, printed)) for q in qs))
    assert always and always <= removed  # link1–link2, link3–link4, ..., hand–fingers touch at every q


def test_corrected_pairs_leave_out_the_srdf_adjacent_links(panda) -> None:
    model, geom_model, _ = ch7._panda_collision()
    from example_robot_data import getModelPath
    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS["panda"]
    root = getModelPath(os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename))
    srdf = Path(root) / loader.path / loader.srdf_subpath / loader.srdf_filename
    adjacent = {
        frozenset(m)
        for m in re.findall(r'link1="([^"]+)" link2="([^"]+)" reason="Adjacent"', srdf.read_text())
    }
    assert len(adjacent) >= 8
    link = [model.frames[g.parentFrame].name for g in geom_model.geometryObjects]
    kept = {frozenset((link[a], link[b])) for a, b in ch7.corrected_c_obs_pairs(model, geom_model)}
    assert not kept & adjacent
    # and the pairs Pinocchio keeps after the SRDF are all among the corrected ones
    names = [g.name for g in geom_model.geometryObjects]
    corrected = {frozenset((names[a], names[b])) for a, b in ch7.corrected_c_obs_pairs(model, geom_model)}
    objs = panda.collision_model.geometryObjects
    for p in panda.collision_model.collisionPairs:
        assert frozenset((objs[p.first].name, objs[p.second].name)) in corrected


# -- §6.2.2 --------------------------------------------------------------------------------------------------


def test_configuration_space_dimensions() -> None:
    assert ch7.printed_configuration_space().nv == 3 and ch7.corrected_configuration_space().nv == 2
    # the rank measurement sees a third dimension as soon as the body rotates
    lg = pin.liegroups.SE2()
    rng = np.random.default_rng(3)
    q0 = np.array([0.0, 0.0, 1.0, 0.0])
    tangents = []
    for _ in range(10):
        t, th = rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi)
        tangents.append(lg.difference(q0, np.array([*t, np.cos(th), np.sin(th)])))
    assert np.linalg.matrix_rank(np.array(tangents)) == 3


def _regular_polygon(n: int, radius: float, centre: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    a = 2 * np.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(a) + centre[0], radius * np.sin(a) + centre[1]])


def test_minkowski_sum_is_right_for_a_symmetric_robot(rng: np.random.Generator) -> None:
    robot = _regular_polygon(6, 0.4)  # K_r = −K_r about its reference point
    obstacle = ch7._random_convex_polygon(rng, 7, -1.0, 1.0)
    ts = rng.uniform(-2.0, 2.0, (200, 2))
    np.testing.assert_array_equal(
        ch7.in_polygon(ts, ch7.printed_minkowski_obstacle(robot, obstacle)),
        ch7.in_polygon(ts, ch7.corrected_minkowski_obstacle(robot, obstacle)),
    )


def test_corrected_obstacle_is_the_sum_with_the_reflected_robot(rng: np.random.Generator) -> None:
    robot = ch7._random_convex_polygon(rng, 5, -0.3, 0.9)
    obstacle = ch7._random_convex_polygon(rng, 6, -1.0, 1.0)
    ts = rng.uniform(-2.5, 2.5, (300, 2))
    np.testing.assert_array_equal(
        ch7.in_polygon(ts, ch7.corrected_minkowski_obstacle(robot, obstacle)),
        ch7.in_polygon(ts, ch7.printed_minkowski_obstacle(-robot, obstacle)),
    )


def test_minkowski_membership_matches_coal_for_a_triangle() -> None:
    # a robot triangle with its reference point at a corner: K_r + K_o and K_o − K_r are far apart
    robot = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    obstacle = _regular_polygon(4, 0.3, (2.0, 0.0))
    shape_r = ch7._convex_hull_shape(ch7.polygon_prism_mesh(robot, -0.5, 0.5)[0])
    shape_o = ch7._convex_hull_shape(ch7.polygon_prism_mesh(obstacle, -0.5, 0.5)[0])
    for t, colliding in (((1.5, 0.0), True), ((2.5, 0.0), False), ((1.8, -0.6), True), ((1.0, -0.5), False)):
        assert (_sd(shape_r, _at([*t, 0.0]), shape_o, ORIGIN) < 0) == colliding
        assert (
            ch7.in_polygon(np.array([t]), ch7.corrected_minkowski_obstacle(robot, obstacle))[0] == colliding
        )
    # the printed sum gets both wrong: (2.5, 0) is clear but inside it, (1.8, −0.6) collides but is outside
    printed = ch7.printed_minkowski_obstacle(robot, obstacle)
    np.testing.assert_array_equal(ch7.in_polygon(np.array([[2.5, 0.0], [1.8, -0.6]]), printed), [True, False])


# -- §7.1.3 --------------------------------------------------------------------------------------------------


def test_tree_puts_each_object_in_exactly_one_leaf(rng: np.random.Generator) -> None:
    _, lo, hi = ch7._random_box_scene(rng, 37, 2.0)
    tree = ch7.build_median_split_tree(lo, hi, leaf_size=4)
    leaves = ch7._leaves(tree)
    members = sorted(i for leaf in leaves for i in leaf.objects)
    assert members == list(range(37))
    assert all(1 <= len(leaf.objects) <= 4 for leaf in leaves)
    for leaf in leaves:  # each node's volume encloses its objects
        assert (lo[list(leaf.objects)] >= leaf.lo).all() and (hi[list(leaf.objects)] <= leaf.hi).all()


def test_tree_traversal_finds_every_pair_coal_finds(rng: np.random.Generator) -> None:
    shapes, lo, hi = ch7._random_box_scene(rng, 40, 2.0)
    tree = ch7.build_median_split_tree(lo, hi)
    candidates = ch7.corrected_tree_candidate_pairs(tree, lo, hi)
    printed = ch7.printed_tree_candidate_pairs(tree, lo, hi)
    assert printed <= candidates
    # candidates are exactly the pairs with overlapping AABBs, and far fewer than all pairs
    overlapping = {
        (a, b) for a, b in itertools.combinations(range(40), 2) if ch7._overlap(lo[a], hi[a], lo[b], hi[b])
    }
    assert candidates == overlapping and len(candidates) < 40 * 39 // 2 / 4
    # Coal's dynamic AABB tree reports the same broad-phase pairs (CollisionCallBackCollect collects the pairs
    # whose AABBs overlap; the narrow phase is left to the caller)
    objs = [coal.CollisionObject(s, T) for s, T in shapes]
    manager = coal.DynamicAABBTreeCollisionManager()
    for o in objs:
        manager.registerObject(o)
    manager.setup()
    callback = coal.CollisionCallBackCollect(1000)
    manager.collide(callback)
    assert callback.numCollisionPairs() == len(candidates)
    assert all(callback.exist(objs[a], objs[b]) or callback.exist(objs[b], objs[a]) for a, b in candidates)
    found = {(a, b) for a, b in candidates if ch7._collide(*shapes[a], *shapes[b])}
    assert found
    missed = {(a, b) for a, b in found if (a, b) not in printed}
    assert missed  # colliding pairs in different leaves


# -- §7.2.1 --------------------------------------------------------------------------------------------------


def test_meshes_are_closed_and_face_outwards() -> None:
    vertices, triangles = ch7.l_prism_mesh()
    assert vertices.shape == (12, 3) and triangles.shape == (20, 3)
    assert _mesh_volume(vertices, triangles) == pytest.approx(3.0, abs=1e-12)
    edges = [tuple(sorted(e)) for t in triangles for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))]
    assert all(edges.count(e) == 2 for e in set(edges))  # closed 2-manifold
    h = np.array([0.1, 0.2, 0.3])
    bv, bt = ch7.box_mesh(h)
    assert _mesh_volume(bv, bt) == pytest.approx(8 * h.prod(), abs=1e-14)


def test_qp_is_right_for_convex_polytopes(rng: np.random.Generator) -> None:
    for _ in range(10):
        h1, h2 = rng.uniform(0.1, 0.4, (2, 3))
        R1, R2 = ch7._random_rotation(rng), ch7._random_rotation(rng)
        p1, p2 = rng.uniform(-0.5, 0.5, (2, 3))
        value, _, _ = ch7.narrow_phase_qp(
            *ch7.face_halfspaces(*ch7.box_mesh(h1, R1, p1)), *ch7.face_halfspaces(*ch7.box_mesh(h2, R2, p2))
        )
        d = _sd(coal.Box(*(2 * h1)), _at(p1, R1), coal.Box(*(2 * h2)), _at(p2, R2))
        assert math.sqrt(2 * value) == pytest.approx(max(d, 0.0), abs=1e-7)


def test_face_halfspaces_of_the_l_are_its_corner_cube(rng: np.random.Generator) -> None:
    A, b = ch7.face_halfspaces(*ch7.l_prism_mesh())
    corners = HalfspaceIntersection(np.column_stack([A, -b]), np.array([0.5, 0.5, 0.5])).intersections
    np.testing.assert_allclose(corners.min(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(corners.max(axis=0), 1.0, atol=1e-12)
    # two thirds of the L lie outside {x | Ax ≤ b}
    pts = rng.uniform([0, 0, 0], [2, 2, 1], (3000, 3))
    in_l = (pts[:, 0] <= 1) | (pts[:, 1] <= 1)
    in_polytope = (pts @ A.T <= b + 1e-12).all(axis=1)
    assert (in_polytope <= in_l).all()
    assert np.mean(~in_polytope[in_l]) == pytest.approx(2 / 3, abs=0.05)


def test_penetration_minimiser_is_not_unique_and_value_ignores_depth() -> None:
    h = np.array([0.5, 0.5, 0.5])
    values, depths = [], []
    for depth in (0.05, 0.4):
        c2 = np.array([1.0 - depth, 0.0, 0.0])
        A1, b1 = ch7.face_halfspaces(*ch7.box_mesh(h))
        A2, b2 = ch7.face_halfspaces(*ch7.box_mesh(h, p=c2))
        value, _, _ = ch7.narrow_phase_qp(A1, b1, A2, b2)
        values.append(value)
        depths.append(-_sd(coal.Box(1.0, 1.0, 1.0), ORIGIN, coal.Box(1.0, 1.0, 1.0), _at(c2)))
        # every point of the intersection box is a minimiser (x₁ = x₂ = p, value 0): two far-apart ones
        lo, hi = np.array([0.5 - depth, -0.5, -0.5]), np.array([0.5, 0.5, 0.5])
        for p in (lo, hi):
            assert (A1 @ p <= b1 + 1e-12).all() and (A2 @ p <= b2 + 1e-12).all()
        assert np.linalg.norm(hi - lo) > 1.0
    assert max(values) < 1e-12
    np.testing.assert_allclose(depths, [0.05, 0.4], atol=1e-8)
    assert ch7.aabb_signed_distance(np.zeros(3), h, np.array([0.6, 0, 0]), h) == pytest.approx(-0.4)


def test_aabb_signed_distance_matches_coal(rng: np.random.Generator) -> None:
    for _ in range(50):
        h1, h2 = rng.uniform(0.1, 0.6, (2, 3))
        c1, c2 = rng.uniform(-1, 1, (2, 3))
        exact = ch7.aabb_signed_distance(c1, h1, c2, h2)
        assert exact == pytest.approx(
            _sd(coal.Box(*(2 * h1)), _at(c1), coal.Box(*(2 * h2)), _at(c2)), abs=1e-8
        )


# -- §7.2.2 --------------------------------------------------------------------------------------------------


def test_mnp_minimisers_agree_and_printed_value_is_exactly_twice(rng: np.random.Generator) -> None:
    v1 = rng.normal(scale=0.3, size=(8, 3))
    v2 = rng.normal(scale=0.3, size=(8, 3)) + np.array([1.5, 0.0, 0.0])
    req = coal.DistanceRequest()
    res = coal.DistanceResult()
    d = coal.distance(ch7._convex_hull_shape(v1), ORIGIN, ch7._convex_hull_shape(v2), ORIGIN, req, res)
    assert d > 0.05
    D = (v1[:, None, :] - v2[None, :, :]).reshape(-1, 3)
    x = ch7._min_norm_point_of_hull(D)
    np.testing.assert_allclose(x, res.getNearestPoint1() - res.getNearestPoint2(), atol=1e-6)
    assert ch7.printed_mnp_value(D) == pytest.approx(d**2, rel=1e-7)
    assert ch7.corrected_mnp_value(D) == pytest.approx(0.5 * d**2, rel=1e-7)


# -- §7.2.3 --------------------------------------------------------------------------------------------------


def _support(points: np.ndarray):
    return lambda d: points[np.argmin(points @ d)]


def test_frank_wolfe_on_the_l_returns_the_hull_distance() -> None:
    vertices, triangles = ch7.l_prism_mesh()
    h, c = np.array([0.1, 0.1, 0.1]), np.array([1.35, 1.35, 0.5])  # in the notch, clear of the L
    truth = ch7._l_distance_truth_aabb(c, h)
    assert truth == pytest.approx(0.25)
    box_vertices, _ = ch7.box_mesh(h, p=c)
    D = (vertices[:, None, :] - box_vertices[None, :, :]).reshape(-1, 3)  # 𝒟 = L − B (96 points)
    x = ch7.frank_wolfe(_support(D), D[0], 200)
    assert np.linalg.norm(x) < 1e-6  # Frank-Wolfe: 0 ∈ conv(𝒟), a "collision"
    coal_d = _sd(ch7._mesh_as_convex(vertices, triangles), ORIGIN, coal.Box(*(2 * h)), _at(c))
    assert coal_d <= 1e-9  # GJK (accelerated Frank-Wolfe) agrees: it sees the hull too
    # on the convex parts both find the true distance
    parts = []
    for pc, ph in ch7.L_PARTS:
        part_vertices, _ = ch7.box_mesh(ph, p=pc)
        Dk = (part_vertices[:, None, :] - box_vertices[None, :, :]).reshape(-1, 3)
        parts.append(np.linalg.norm(ch7.frank_wolfe(_support(Dk), Dk[0], 2000)))
    assert min(parts) == pytest.approx(truth, abs=1e-3)


def test_l_distance_truth_matches_coal_on_the_parts(rng: np.random.Generator) -> None:
    for _ in range(30):
        h, c = rng.uniform(0.05, 0.3, 3), rng.uniform([-0.5, -0.5, -0.3], [2.5, 2.5, 1.3])
        assert ch7._l_distance_truth_aabb(c, h) == pytest.approx(
            ch7._l_distance_truth(coal.Box(*(2 * h)), _at(c)), abs=1e-8
        )
