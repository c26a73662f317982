"""The errata of §6.1, §6.3 and §6.4 (:mod:`robokit.errata.chapter6`): every erratum is confirmed by computation
with a seeded generator, the checks are reproducible, the module's errata are merged into
``robokit.errata.ERRATA``; the transcriptions and the measuring tools agree with Pinocchio, scipy or closed forms
where the print is right (so that each erratum measures the notes, not a strawman); and the claims of §6 that are
right as printed (the numerical dimension, Chvátal's ⌊n/3⌋, the sweep's O(n log n) with a tree) are checked."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import errata
from robokit.course import SECTIONS
from robokit.errata import chapter6 as ch6

SEEDS = (0, 7, 20241119)
NOTES = Path(
    os.environ.get("ROBOKIT_NOTES", Path(__file__).resolve().parents[2].parent / "shared" / "course-notes.md")
)


# -- the table ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("erratum", ch6.ERRATA, ids=[f"{e.section} {e.title}" for e in ch6.ERRATA])
def test_each_chapter6_erratum_is_confirmed(erratum: errata.Erratum, seed: int) -> None:
    printed, corrected = erratum.check(np.random.default_rng(seed))
    assert math.isfinite(printed) and printed > erratum.threshold, (erratum.title, printed)
    assert corrected < erratum.tolerance, (erratum.title, corrected)


def test_chapter6_errata_are_merged_sorted_and_in_the_notes_sections() -> None:
    merged = errata.ERRATA
    assert all(e in merged for e in ch6.ERRATA)
    assert {e.section.split(".")[0] for e in ch6.ERRATA} == {"6"}
    assert not {e.section for e in ch6.ERRATA} & {"6.2", "6.2.1", "6.2.2"}  # §6.2 is chapter7's
    toc = {number for number, _ in SECTIONS}
    assert all(e.section in toc for e in ch6.ERRATA)
    order = [e.title for e in merged if e in ch6.ERRATA]
    key = lambda e: (errata.KINDS.index(e.kind), tuple(map(int, e.section.split("."))))  # noqa: E731
    assert order == [e.title for e in sorted(ch6.ERRATA, key=key)]
    assert [e.kind for e in ch6.ERRATA].count("error") == 1  # §6.3.2's "even ... resolution complete"


@pytest.mark.parametrize("erratum", ch6.ERRATA, ids=[f"{e.section} {e.title}" for e in ch6.ERRATA])
def test_each_check_is_deterministic_for_a_seed(erratum: errata.Erratum) -> None:
    first = erratum.check(np.random.default_rng(11))
    np.random.default_rng(99).normal(size=10)  # unrelated draws elsewhere change nothing
    assert json.dumps(first) == json.dumps(erratum.check(np.random.default_rng(11)))


def test_errors_come_out_of_the_data() -> None:
    # the disc's: every ray aimed at a corner meets an arc, whatever the inputs (the fraction is 1)
    for e in ch6.ERRATA:
        runs = [e.check(np.random.default_rng(seed)) for seed in range(3)]
        if "disc" in e.title:
            assert {p for p, _ in runs} == {1.0} and len({c for _, c in runs}) > 1
            continue
        assert len({p for p, _ in runs}) > 1, e.title


def test_reading_based_notes_are_marked() -> None:
    (prm,) = [e for e in ch6.ERRATA if e.section == "6.4.4"]
    assert "reading-based" in prm.explanation and "no computation" in prm.explanation
    for key in ("Kavraki, Švestka, Latombe, Overmars 1996", "Siméon, Laumond, Nissoux 2000"):
        assert key in prm.explanation
    (s1,) = [e for e in ch6.ERRATA if "revolute" in e.title]
    assert "reading-based" in s1.explanation and "[0, 1]" in s1.explanation


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_quotes_are_in_the_notes() -> None:
    text = re.sub(r"\s+", " ", NOTES.read_text(encoding="utf-8"))
    for quote in (
        "The configuration space is therefore a torus $T^2 = S^1 \\times S^1$, but can also be seen as "
        "$[0, 2\\pi] \\times [0, 2\\pi]$",
        r"\underbrace{S_1 \times \cdots \times S_1}_{\text{Revolute joints}}",
        "It is extremely efficient for low-dimensional problems, and are *complete* and even sometimes "
        "*resolution complete*",
        "while maintaining a vertically sorted list of edges. This leads to a simple to implement, $O(n \\log n)$",
        "A drawback of PRM is that it samples a lot of useless nodes, which quadratically increases the "
        "collision checking time.",
        "it statistically explores in the *biggest Voronoï cell* of the tree.",
        "3. Steer with 1 unit towards q_{dir}",
        "The difference between the joints is the dimension of the manifold, which can also be seen as the "
        "number of degrees of freedom of the joint.",
        "The robot can be either a point, a polygonal, or even a disc,",
        "The *Probabilistic Roadmap* (PRM) algorithm was introduced in 1994.",
        "the Visibility-PRM algorithm, introduced by Laumond in 2000",
        "guards are always sufficient and sometimes necessary",
    ):
        assert quote in text, quote


# -- §6.1: the square and the torus, the humanoid's intervals ---------------------------------------------------


def test_the_square_distance_is_the_torus_one_away_from_the_seam(rng: np.random.Generator) -> None:
    for _ in range(50):
        a = rng.uniform(0.0, 2 * np.pi, 2)
        b = a + rng.uniform(-3.0, 3.0, 2)  # |Δ| < π: the short way does not cross the seam
        b = np.clip(b, 0.0, 2 * np.pi)
        assert ch6.printed_square_distance(a, b) == pytest.approx(ch6.torus_distance(a, b), abs=1e-12)
        assert ch6.wrapped_square_distance(a, b) == pytest.approx(ch6.torus_distance(a, b), abs=1e-12)
    # across the seam: 0.1 and 2π − 0.1 are 0.2 apart on T², 2π − 0.2 in the square
    a, b = np.array([0.1, 1.0]), np.array([2 * np.pi - 0.1, 1.0])
    assert ch6.torus_distance(a, b) == pytest.approx(0.2, abs=1e-12)
    assert ch6.printed_square_distance(a, b) == pytest.approx(2 * np.pi - 0.2, abs=1e-12)


def test_talos_revolute_joints_all_have_limits_some_wider_than_pi() -> None:
    model = ch6._talos()
    ids, lo, hi = ch6._revolute_coordinates(model)
    kinds = [j.shortname() for j in model.joints[1:]]
    assert kinds.count("JointModelFreeFlyer") == 1 and len(ids) == len(kinds) - 1
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi - lo < 2 * np.pi)
    assert np.any(hi - lo > np.pi)  # where the short way around S¹ can cross the excluded arc
    # a prismatic joint's range is metres, not [0, 1]: the Panda's fingers
    panda = robokit.load("panda")
    fingers = [j.idx_q for j in panda.model.joints[1:] if j.shortname().startswith("JointModelP")]
    assert len(fingers) == 2
    assert np.all(panda.model.upperPositionLimit[fingers] - panda.model.lowerPositionLimit[fingers] < 0.1)


def test_joint_maps_of_one_dimension_differ() -> None:
    """§6.1.2: "a mapping from a manifold of dimension 1 ≤ p ≤ 6 into SE(3)" (right: every joint of the
    models has 1 ≤ nv ≤ 6); revolute and prismatic joints share p = 1 and differ by their map."""
    for name in ("talos", "panda", "solo12"):
        assert all(1 <= nv <= 6 for _, _, nv in ch6.numerical_dimensions(robokit.load(name).model))
    v = np.array([0.7])
    revolute = ch6.joint_placement(pin.JointModelRZ(), v)
    prismatic = ch6.joint_placement(pin.JointModelPZ(), v)
    np.testing.assert_allclose(revolute.translation, 0.0, atol=1e-15)
    np.testing.assert_allclose(prismatic.translation, [0.0, 0.0, 0.7], atol=1e-15)
    continuous = ch6.joint_placement(pin.JointModelRUBZ(), v)  # same map as RZ, another manifold (S¹)
    np.testing.assert_allclose(continuous.homogeneous, revolute.homogeneous, atol=1e-15)
    free = ch6.joint_placement(pin.JointModelFreeFlyer(), np.arange(6) * 0.1)
    np.testing.assert_allclose(
        free.homogeneous, pin.exp6(pin.Motion(np.arange(6) * 0.1)).homogeneous, atol=1e-12
    )


def test_numerical_dimension_of_a_quaternion_is_4_for_3() -> None:
    """§6.1.1, right as printed: nq = 4 for SO(3) (nv = 3), the free-flyer nq = 7 for nv = 6."""
    so3 = pin.liegroups.SO3()
    assert (so3.nq, so3.nv) == (4, 3)
    dims = ch6.numerical_dimensions(robokit.load("talos").model)
    assert dims[0] == ("JointModelFreeFlyer", 7, 6)
    assert all(nq == nv == 1 for _, nq, nv in dims[1:])
    # the tangent rank of random quaternions about one is 3, not 4
    q0 = so3.neutral
    quaternions = [
        pin.Quaternion(pin.exp3(w)).coeffs() for w in np.random.default_rng(3).normal(size=(20, 3))
    ]
    tangents = np.array([so3.difference(q0, q) for q in quaternions])
    assert np.linalg.matrix_rank(tangents) == 3 and tangents.shape[1] == 3


# -- §6.3.2: resolution completeness, the sweep ------------------------------------------------------------------


def test_the_grid_planner_finds_a_gap_that_holds_a_cell() -> None:
    h = 1.0 / ch6.GRID_CELLS
    assert ch6.grid_planner_succeeds(0.4, 2.0 * h, 0.2, 0.8)  # the gap holds at least one whole cell
    assert not ch6.grid_planner_succeeds(0.4 + 0.3 * h, 0.9 * h, 0.2, 0.8)  # narrower than a cell
    assert ch6._exact_planner_succeeds(0.4 + 0.3 * h, 0.9 * h, 0.2, 0.8)  # but a path exists
    assert not ch6._exact_planner_succeeds(0.4, 0.0, 0.2, 0.8)  # no gap, no path


def test_sweep_with_a_tree_is_n_log_n_and_a_list_is_too_when_few_edges_are_active(
    rng: np.random.Generator,
) -> None:
    """§6.3.2, right with a balanced tree: its work / (n log n) stays bounded; a list's grows only when many
    edges are active at once (disjoint x-ranges keep it O(n log n) too)."""
    ratios = []
    for m in (50, 200, 800):
        n = 4 * m
        array_work, tree_work = ch6.sweep_work(*ch6._stacked_edges(rng, m))
        assert tree_work <= 2 * (2 * m) * math.ceil(math.log2(2 * m + 1))
        ratios.append((array_work / (n * math.log2(n)), tree_work / (n * math.log2(n))))
    assert ratios[2][0] > 4 * ratios[0][0] and ratios[2][1] < 1.5 * ratios[0][1]
    # edges one after the other (disjoint x-ranges): at most one active, no moves
    lefts = np.arange(100.0)
    array_work, tree_work = ch6.sweep_work(lefts, lefts + 0.5, rng.uniform(size=100))
    assert array_work <= tree_work == 200  # nothing moved: at most a comparison per event


def test_a_disc_c_obstacle_is_the_rectangle_grown_by_r(rng: np.random.Generator) -> None:
    """The boundary points found by bisection on Coal's signed distance lie at distance r from the rectangle:
    straight along its sides, on arcs of radius r at its corners."""
    import coal

    a, b, r = 0.5, 0.3, 0.2
    P = ch6.c_obstacle_boundary(
        coal.Cylinder(r, 1.0), coal.Box(2 * a, 2 * b, 1.0), rng.uniform(0, 2 * np.pi, 40)
    )
    d = np.hypot(np.maximum(np.abs(P[:, 0]) - a, 0.0), np.maximum(np.abs(P[:, 1]) - b, 0.0))
    np.testing.assert_allclose(d, r, atol=1e-6)
    corner = (np.abs(P[:, 0]) > a) & (np.abs(P[:, 1]) > b)
    side = ~corner
    assert np.all(
        np.isclose(np.abs(P[side, 0]), a + r, atol=1e-6) | np.isclose(np.abs(P[side, 1]), b + r, atol=1e-6)
    )


def test_growth_exponent() -> None:
    n = np.array([10.0, 100.0, 1000.0])
    assert ch6.growth_exponent(n, 3 * n**2) == pytest.approx(2.0)
    assert ch6.growth_exponent(n, n) == pytest.approx(1.0)


# -- §6.4.4: PRM's edges, Chvátal -------------------------------------------------------------------------------


def test_candidate_edges(rng: np.random.Generator) -> None:
    nodes = ch6._free_samples(rng, 300)
    for lo, hi in ch6.PRM_BOXES:
        assert not np.any(np.all((nodes > lo) & (nodes < hi), axis=1))
    k = 10
    assert ch6.candidate_edges(nodes, connect="all") == 300 * 299 // 2
    assert 300 * k // 2 <= ch6.candidate_edges(nodes, connect="knn", k=k) <= 300 * k
    d = np.linalg.norm(nodes[:, None] - nodes[None], axis=2)
    brute = int(np.sum(np.triu(d < 0.15, 1)))
    assert ch6.candidate_edges(nodes, connect="radius", radius=0.15) == brute


def test_the_comb_needs_n_over_3_guards() -> None:
    """Chvátal's "sometimes necessary": the comb of k teeth has n = 3k vertices and no point sees two tips."""
    for k in (2, 3, 4):
        poly = ch6.comb_polygon(k)
        assert len(poly) == 3 * k
        area = 0.5 * np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
        assert area > 0  # counter-clockwise
        guards, triangles = ch6.fisk_guards(poly)
        assert len(guards) == k == len(poly) // 3 and len(triangles) == len(poly) - 2
    assert ch6.comb_witnesses_disjoint(3, grid=25)
    # a tip does see the base below its own tooth
    poly = ch6.comb_polygon(3)
    assert ch6.segment_in_polygon(np.array([2.5, 0.5]), np.array([2.5, 4.0 - 1e-6]), poly)
    assert not ch6.segment_in_polygon(np.array([2.5, 0.5]), np.array([0.5, 4.0 - 1e-6]), poly)


def _star_polygon(rng: np.random.Generator, n: int) -> np.ndarray:
    angles = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    radii = rng.uniform(0.3, 1.0, n)
    return np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])


def test_fisk_guards_are_at_most_n_over_3_and_see_everything(rng: np.random.Generator) -> None:
    """Chvátal's "always sufficient", by Fisk's proof run on random simple polygons: every triangle of the
    triangulation has a guard at a corner, so the guards see the union of the triangles, the polygon."""
    for n in (6, 9, 13, 20):
        poly = _star_polygon(rng, n)
        guards, triangles = ch6.fisk_guards(poly)
        assert len(guards) <= n // 3 and len(triangles) == n - 2
        assert all(set(t) & set(guards) for t in triangles)
        area = lambda P: 0.5 * abs(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))  # noqa: E731
        assert sum(area(poly[list(t)]) for t in triangles) == pytest.approx(area(poly), rel=1e-9)
        for g in guards:  # a guard sees the corners of its triangles
            for t in triangles:
                if g in t:
                    assert all(ch6.segment_in_polygon(poly[g], poly[v], poly) for v in t if v != g)


# -- §6.4.5: Voronoi bias, the step -----------------------------------------------------------------------------


def test_voronoi_areas_tile_the_square(rng: np.random.Generator) -> None:
    nodes = rng.uniform(size=(30, 2))
    areas = ch6.voronoi_areas(nodes)
    assert areas.sum() == pytest.approx(1.0, abs=1e-9) and np.all(areas > 0)
    # Monte Carlo: the nearest-node frequencies of uniform points are the areas
    freq = ch6.rrt_extension_counts(nodes, rng, 50_000) / 50_000
    assert np.max(np.abs(freq - areas)) < 0.015


def test_the_first_procedure_has_no_voronoi_bias(rng: np.random.Generator) -> None:
    nodes = rng.uniform(size=(25, 2))
    areas = ch6.voronoi_areas(nodes)
    freq = ch6.rrt_extension_counts(nodes, rng, 50_000, rule="random_node") / 50_000
    assert np.max(np.abs(freq - 1 / 25)) < 0.01  # uniform over the nodes ...
    assert np.max(np.abs(freq - areas)) > 0.03  # ... not the cells' areas
    rrt = ch6.rrt_extension_counts(nodes, rng, 50_000) / 50_000
    big, small = np.argmax(areas), np.argmin(areas)
    assert rrt[big] > 3 * rrt[small]


def test_unrestricted_steers_follow_the_closed_form(rng: np.random.Generator) -> None:
    # P(‖a − b‖ ≤ s) for two uniform points of the unit square, s ≤ 1: πs² − 8s³/3 + s⁴/2
    for s in (0.1, 0.5, 1.0):
        exact = np.pi * s**2 - 8 * s**3 / 3 + s**4 / 2
        assert ch6._steer_unrestricted(rng, s, 40_000) == pytest.approx(exact, abs=0.01)


# -- cross-checks on robokit.planning (H3's PRM, H5's sweep) -------------------------------------------------------


def test_robokit_prm_edges_grow_like_the_errata_counts() -> None:
    """§6.4.4's remark on robokit's own PRM (planar disc scene, certified edges): edges ∝ n with k nearest
    neighbours, ∝ n² with a fixed radius."""
    from robokit.planning import scenes
    from robokit.planning.roadmap import PRM, PRMOptions

    scene = scenes.planar_scene()
    slopes = {}
    for name, options in (("knn", PRMOptions(k=8)), ("radius", PRMOptions(connection="radius", radius=0.2))):
        sizes, edges = [], []
        for n in (100, 300):
            roadmap = PRM(scene.space(), options, rng=4).build(n)
            sizes.append(len(roadmap))
            edges.append(len(roadmap.edges))
        slopes[name] = ch6.growth_exponent(np.array(sizes), np.array(edges))
    assert slopes["knn"] < 1.4 and slopes["radius"] > 1.7


def test_robokit_sweep_is_n_log_n() -> None:
    """§6.3.2, right as printed for robokit's sweep (robokit.planning.cells): its comparisons / (n log n)
    stay bounded on scattered squares, n = 4m vertices."""
    from robokit.planning.cells import vertical_decomposition
    from robokit.planning.polygons import PolygonScene

    rng = np.random.default_rng(5)
    ratios = []
    for m in (8, 32, 128):
        centres = np.column_stack([np.arange(m) * 3.0 + rng.uniform(0, 1, m), rng.uniform(1, 9, m)])
        squares = [c + np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) for c in centres]
        plane = PolygonScene(squares, np.array([-1.0, -1.0, 3.0 * m + 2.0, 11.0]))
        n = 4 * m
        ratios.append(vertical_decomposition(plane).operations / (n * math.log2(n)))
    assert max(ratios) < 2 * min(ratios)
