"""Combinatorial planning in the plane (§6.2.2, §6.3.2): C-obstacles, vertical cells, visibility graph.

Cross-checks: the fast layer against the textbook twin (same C-obstacles, same cells up to ordering, same
visibility graph, same shortest length), the C-obstacle against brute force (hull of vertex differences, and
shapely: p is in it iff the robot translated to p meets the obstacle), completeness on the notes' Figure 6.3
scene (no path) and Figure 6.2 scene (a path), optimality against a fine grid, paths inside 𝒞_free, degenerate
inputs (vertical edges, shared abscissae, touching obstacles) and bad inputs raising typed errors. The O(n log n)
of the sweep against the O(n²) of the slabs is measured by operation counts (printed, loosely bounded).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull
from shapely import affinity
from shapely.geometry import LineString, Point
from shapely.geometry import Polygon as SPolygon

from robokit.errata.chapter7 import corrected_minkowski_obstacle
from robokit.errors import (
    ConfigurationInCollision,
    DimensionError,
    InvalidArgument,
    NonFiniteInput,
    OutsideLimits,
)
from robokit.planning import cells, figures, minkowski, visibility
from robokit.planning.polygons import NOTES_GOAL, NOTES_START, Polygon, PolygonScene, notes_scene
from robokit.textbook import combinatorial as textbook

PLANNERS = [
    ("cells", cells.plan_cells),
    ("cells_textbook", textbook.plan_cells),
    ("vg", visibility.shortest_path),
    ("vg_textbook", textbook.shortest_path),
]


def _convex(rng: np.random.Generator, k: int, lo: float, hi: float) -> np.ndarray:
    pts = rng.uniform(lo, hi, (k, 2))
    return pts[ConvexHull(pts).vertices]


def _canonical(v: np.ndarray) -> np.ndarray:
    return np.roll(v, -int(np.lexsort((v[:, 0], v[:, 1]))[0]), axis=0)


def _random_scene(rng: np.random.Generator, k: int, *, robot: bool = True) -> PolygonScene:
    """k convex obstacles on a jittered grid of a box 10 × 6 (they may overlap: their union is taken)."""
    obstacles = []
    cols = max(1, math.ceil(math.sqrt(k * 10 / 6)))
    for i in range(k):
        cx, cy = (i % cols + 0.5) * 10 / cols, (i // cols + 0.5) * 6 / math.ceil(k / cols)
        obstacles.append(_convex(rng, 5, -0.5, 0.5) * 0.8 + [cx, cy] + rng.uniform(-0.3, 0.3, 2))
    r = _convex(rng, 4, -0.25, 0.3) if robot else None
    return PolygonScene(obstacles, np.array([0.0, 0.0, 10.0, 6.0]), r)


def _free_points(scene: PolygonScene, rng: np.random.Generator, n: int) -> np.ndarray:
    cb = scene.c_bounds
    pts = rng.uniform(cb[:2], cb[2:], (20 * n, 2))
    inner = scene.free_space.buffer(-1e-6)
    keep = shapely.contains_xy(inner, pts[:, 0], pts[:, 1])
    return pts[keep][:n]


# ---------------------------------------------------------------------------------------------------------
# polygons and scenes: validation
# ---------------------------------------------------------------------------------------------------------


def test_polygon_is_read_only_ccw_and_knows_convexity() -> None:
    p = Polygon([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]])
    assert not p.convex and p.area == pytest.approx(3.0)
    assert not p.vertices.flags.writeable
    parts = p.convex_parts()
    assert all(q.convex for q in parts) and sum(q.area for q in parts) == pytest.approx(3.0)
    assert (
        shapely.union_all([q.to_shapely() for q in parts]).symmetric_difference(p.to_shapely()).area < 1e-12
    )


@pytest.mark.parametrize(
    ("vertices", "error", "match"),
    [
        ([[0, 0], [0, 1], [1, 0]], InvalidArgument, "clockwise"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], InvalidArgument, "simple|clockwise|zero area"),
        ([[0, 0], [2, 0], [0, 1], [2, 1]], InvalidArgument, "simple|zero area|clockwise"),
        ([[0, 0], [1, 0]], InvalidArgument, "at least 3"),
        ([[0, 0], [1, 0], [np.nan, 1]], NonFiniteInput, "non-finite"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], DimensionError, "expected shape"),
        ([0.0, 1.0, 2.0], DimensionError, "expected shape"),
        ([["a", "b"], ["c", "d"], ["e", "f"]], InvalidArgument, "real numbers"),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], InvalidArgument, "repeated"),
        ([[0, 0], [1, 0], [2, 0]], InvalidArgument, "zero area"),
    ],
)
def test_bad_polygons_raise_typed_errors(vertices: object, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        Polygon(vertices)  # type: ignore[arg-type]


def test_a_self_intersecting_ccw_polygon_is_refused() -> None:
    # a pentagram-like ring with positive signed area whose edges cross
    with pytest.raises(InvalidArgument, match="simple"):
        Polygon([[0, 0], [4, 0], [4, 3], [1, -1], [0, 3]])


def test_bad_scenes_and_endpoints_raise_typed_errors() -> None:
    square = [[1, 1], [2, 1], [2, 2], [1, 2]]
    with pytest.raises(InvalidArgument, match="x_min < x_max"):
        PolygonScene([square], np.array([0.0, 0.0, -1.0, 3.0]))
    with pytest.raises(DimensionError):
        PolygonScene([square], np.array([0.0, 0.0, 3.0]))
    with pytest.raises(NonFiniteInput):
        PolygonScene([square], np.array([0.0, 0.0, np.nan, 3.0]))
    with pytest.raises(InvalidArgument, match="larger than the workspace"):
        PolygonScene([square], np.array([0.0, 0.0, 3.0, 3.0]), [[0, 0], [4, 0], [4, 1], [0, 1]])
    with pytest.raises(InvalidArgument, match="sequence of polygons"):
        PolygonScene(np.array(square, dtype=float), np.array([0.0, 0.0, 3.0, 3.0]))  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match=r"obstacles\[1\].*clockwise"):
        PolygonScene([square, square[::-1]], np.array([0.0, 0.0, 3.0, 3.0]))
    scene = notes_scene("6.2")
    for _, plan in PLANNERS:
        with pytest.raises(OutsideLimits) as info:
            plan(scene, [0.1, 1.0], NOTES_GOAL)
        assert info.value.joint == "x" and info.value.limits == (0.3, 9.1)
        with pytest.raises(ConfigurationInCollision) as hit:
            plan(scene, NOTES_START, [5.0, 1.0])  # the robot inside the lower block
        assert hit.value.pair == ("robot", "obstacles[0]")
        with pytest.raises(DimensionError):
            plan(scene, [1.0, 1.0, 0.0], NOTES_GOAL)
        with pytest.raises(NonFiniteInput):
            plan(scene, [np.nan, 1.0], NOTES_GOAL)
        with pytest.raises(InvalidArgument):
            plan(scene, ["1", "2"], NOTES_GOAL)
    with pytest.raises(InvalidArgument, match=r"6\.2"):
        notes_scene("6.4")


# ---------------------------------------------------------------------------------------------------------
# §6.2.2: the C-obstacle K_o ⊕ (−K_r)
# ---------------------------------------------------------------------------------------------------------


def test_c_obstacle_matches_the_hull_of_vertex_differences_and_the_errata() -> None:
    rng = np.random.default_rng(0)
    for _ in range(60):
        robot, obstacle = (
            _convex(rng, int(rng.integers(3, 9)), -1, 1),
            _convex(rng, int(rng.integers(3, 12)), -2, 2),
        )
        fast = minkowski.c_obstacle(robot, obstacle)
        slow = textbook.c_obstacle(robot, obstacle)
        assert fast.shape == slow.shape
        np.testing.assert_allclose(fast, slow, atol=1e-12)
        np.testing.assert_allclose(
            _canonical(corrected_minkowski_obstacle(robot, obstacle)), fast, atol=1e-12
        )
        assert Polygon(fast).convex


def test_the_edge_merge_is_linear() -> None:
    rng = np.random.default_rng(1)
    P, Q = _convex(rng, 40, -1, 1), _convex(rng, 40, -1, 1)
    out, comparisons = minkowski._merge(minkowski._strictly_convex(P), minkowski._strictly_convex(Q))
    assert comparisons <= len(P) + len(Q)
    np.testing.assert_allclose(out, minkowski.minkowski_sum(P, Q))


def test_a_point_is_in_the_c_obstacle_iff_the_translated_robot_meets_the_obstacle() -> None:
    rng = np.random.default_rng(2)
    wrong_printed = 0
    for _ in range(10):
        robot, obstacle = _convex(rng, 5, -0.3, 0.9), _convex(rng, 6, -1, 1)
        c_obs = SPolygon(minkowski.c_obstacle(robot, obstacle))
        printed = shapely.MultiPoint(
            (robot[:, None] + obstacle[None]).reshape(-1, 2)
        ).convex_hull  # K_r + K_o
        R, O = SPolygon(robot), SPolygon(obstacle)
        for t in rng.uniform(-2.5, 2.5, (150, 2)):
            if abs(c_obs.exterior.distance(Point(t))) < 1e-6:
                continue
            meets = affinity.translate(R, *t).intersects(O)
            assert c_obs.contains(Point(t)) == meets
            wrong_printed += printed.contains(Point(t)) != meets
    assert wrong_printed > 0  # §6.2.2's printed K_r + K_o misclassifies (the erratum)


def test_non_convex_robot_and_obstacle_are_unions_of_convex_parts() -> None:
    L = np.array([[0.0, 0.0], [1.2, 0.0], [1.2, 0.4], [0.4, 0.4], [0.4, 1.0], [0.0, 1.0]]) - 0.3
    U = np.array([[0, 0], [3, 0], [3, 2], [2, 2], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float) + np.array(
        [3.0, 2.0]
    )
    scene = PolygonScene([U], np.array([0.0, 0.0, 10.0, 6.0]), L)
    c_obs = shapely.union_all([SPolygon(p) for p in scene.c_obstacles[0]])
    R, O = SPolygon(L), SPolygon(U)
    rng = np.random.default_rng(3)
    for t in rng.uniform([0.3, 0.3], [9.0, 5.3], (400, 2)):
        if c_obs.boundary.distance(Point(t)) < 1e-6:
            continue
        assert c_obs.contains(Point(t)) == affinity.translate(R, *t).intersects(O)
    # a point robot: the C-obstacles are the obstacles
    point = PolygonScene([U], np.array([0.0, 0.0, 10.0, 6.0]))
    assert shapely.union_all([SPolygon(p) for p in point.c_obstacles[0]]).symmetric_difference(O).area < 1e-12


# ---------------------------------------------------------------------------------------------------------
# §6.3.2: the vertical cell decomposition
# ---------------------------------------------------------------------------------------------------------


def _outside(scene: PolygonScene, line: LineString | Point) -> float:
    """The length of ``line`` outside the closed 𝒞_free (0 for a point inside)."""
    if isinstance(line, Point):
        return 0.0 if scene.free_space.covers(line) else math.inf
    return float(line.difference(scene.free_space).length)


def _check_decomposition(scene: PolygonScene) -> cells.CellDecomposition:
    fast, slow = cells.vertical_decomposition(scene), textbook.vertical_decomposition(scene)
    assert fast.method == "sweep" and slow.method == "slabs"
    assert fast.keys() == slow.keys()  # the same cells up to ordering
    assert len(fast.walls) == len(slow.walls)
    areas = [SPolygon(c).area if SPolygon(c).is_valid else 0.0 for c in fast.cells]
    assert sum(areas) == pytest.approx(scene.free_space.area, rel=1e-9)  # the cells tile 𝒞_free
    union = shapely.union_all([SPolygon(c).buffer(0) for c in fast.cells])
    assert union.symmetric_difference(scene.free_space).area < 1e-9 * max(1.0, scene.free_space.area)
    # one roadmap component per component of 𝒞_free
    assert len(set(fast.component.tolist())) == len(scene.components)
    # every roadmap edge lies in 𝒞_free
    assert all(_outside(scene, LineString(seg)) < 1e-9 for seg in fast.nodes[fast.edges])
    return fast


@pytest.mark.parametrize("figure", ["6.2", "6.3"])
def test_sweep_and_slabs_agree_on_the_notes_scenes(figure: str) -> None:
    _check_decomposition(notes_scene(figure))


@pytest.mark.parametrize("seed", range(6))
def test_sweep_and_slabs_agree_on_random_scenes(seed: int) -> None:
    rng = np.random.default_rng(10 + seed)
    _check_decomposition(_random_scene(rng, int(rng.integers(3, 12)), robot=bool(seed % 2)))


def test_degenerate_scenes_vertical_edges_shared_abscissae_touching_obstacles() -> None:
    """Axis-aligned squares on a grid (every vertical edge shares its abscissa with others), two squares
    touching along an edge and one touching at a corner, a triangle with a vertex exactly above another's."""
    obstacles = [
        np.array([[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1]], dtype=float)
        for x in (1.0, 3.0, 5.0, 7.0)
        for y in (1.0, 3.5)
    ]
    obstacles.append(np.array([[2.0, 1.0], [3.0, 1.0], [3.0, 2.0], [2.0, 2.0]]))  # shares an edge with two
    obstacles.append(np.array([[8.0, 2.0], [9.0, 2.0], [9.0, 3.0], [8.0, 3.0]]))  # touches (8, 2) only
    obstacles.append(np.array([[5.0, 5.0], [6.0, 5.5], [5.0, 5.8]]))
    scene = PolygonScene(obstacles, np.array([0.0, 0.0, 10.0, 6.0]))
    dec = _check_decomposition(scene)
    assert len(dec.cells) > 10
    start, goal = np.array([0.5, 0.5]), np.array([9.5, 5.5])
    lengths = []
    for _, plan in PLANNERS:
        r = plan(scene, start, goal)
        assert r.success and r.reason == "solved"
        _assert_path_free(scene, r.path, start, goal)
        lengths.append(r.length)
    assert lengths[0] == pytest.approx(lengths[1]) and lengths[2] == pytest.approx(lengths[3])
    assert lengths[2] <= lengths[0] + 1e-12


def test_a_robot_translated_along_a_degenerate_scene_with_a_square_robot() -> None:
    """A square robot among squares: every C-obstacle is a square with vertical sides at shared x."""
    obstacles = [np.array([[x, 1], [x + 1, 1], [x + 1, 4.5], [x, 4.5]], dtype=float) for x in (2.0, 5.0)]
    robot = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    scene = PolygonScene(obstacles, np.array([0.0, 0.0, 8.0, 6.0]), robot)
    _check_decomposition(scene)
    r = visibility.shortest_path(scene, [1.0, 3.0], [7.0, 3.0])
    # over the top of both C-obstacles [1.5, 3.5] × [0.5, 5] and [4.5, 6.5] × [0.5, 5] (below: blocked, their
    # bottom is on 𝒞_box's)
    expected = 2 * math.hypot(0.5, 2.0) + 5.0
    assert r.success and r.length == pytest.approx(expected)


# ---------------------------------------------------------------------------------------------------------
# Planning: complete, correct, optimal
# ---------------------------------------------------------------------------------------------------------


def _assert_path_free(scene: PolygonScene, path: np.ndarray, start: np.ndarray, goal: np.ndarray) -> None:
    assert path.ndim == 2 and path.shape[1] == 2 and not path.flags.writeable
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    line = LineString(path) if len(path) > 1 else Point(path[0])
    assert _outside(scene, line) < 1e-9  # inside the closed 𝒞_free
    c_obs = shapely.union_all([SPolygon(p) for per in scene.c_obstacles for p in per]).buffer(-1e-7)
    assert not line.intersects(c_obs)
    if scene.robot is not None:  # and the robot itself, moved along the path, never overlaps an obstacle
        R = SPolygon(np.asarray(scene.robot))
        obstacles = shapely.union_all([o.to_shapely() for o in scene.obstacles])
        for a, b in itertools.pairwise(path):
            for s in np.linspace(0.0, 1.0, 25):
                t = a + s * (b - a)
                assert affinity.translate(R, *t).intersection(obstacles).area < 1e-6


@pytest.mark.parametrize(("name", "plan"), PLANNERS, ids=[p[0] for p in PLANNERS])
def test_complete_no_path_on_figure_6_3_and_a_path_on_figure_6_2(name: str, plan: object) -> None:
    blocked = notes_scene("6.3")
    r = plan(blocked, NOTES_START, NOTES_GOAL)  # type: ignore[operator]
    assert not r.success and r.reason == "no path exists"
    assert r.path.shape == (0, 2) and r.length == math.inf and r.nodes > 0
    assert r.planner.startswith("vertical_cells" if name.startswith("cells") else "visibility_graph")
    open_ = notes_scene("6.2")
    r = plan(open_, NOTES_START, NOTES_GOAL)  # type: ignore[operator]
    assert r.success and r.reason == "solved" and r.collision_checks > 0 and r.time_s >= 0
    assert r.length == pytest.approx(float(np.linalg.norm(np.diff(r.path, axis=0), axis=1).sum()))
    _assert_path_free(open_, r.path, NOTES_START, NOTES_GOAL)


def test_fast_and_textbook_visibility_graphs_are_the_same() -> None:
    for scene in (notes_scene("6.2"), notes_scene("6.3"), _random_scene(np.random.default_rng(5), 6)):
        fast, slow = visibility.visibility_graph(scene), textbook.visibility_graph(scene)
        assert fast.edge_set() == slow.edge_set() and len(fast.edges) > 0
        np.testing.assert_array_equal(fast.component, slow.component)


def test_shortest_path_lengths_agree_and_beat_the_roadmap() -> None:
    rng = np.random.default_rng(7)
    for seed in range(3):
        scene = _random_scene(np.random.default_rng(20 + seed), 8)
        vg, tvg = visibility.visibility_graph(scene), textbook.visibility_graph(scene)
        dec = cells.vertical_decomposition(scene)
        pts = _free_points(scene, rng, 8)
        for s, g in zip(pts[::2], pts[1::2], strict=True):
            fast = visibility.shortest_path(scene, s, g, graph=vg)
            slow = textbook.shortest_path(scene, s, g, graph=tvg)
            road = cells.plan_cells(scene, s, g, decomposition=dec)
            assert fast.success == slow.success == road.success
            if fast.success:
                assert fast.length == pytest.approx(slow.length, rel=1e-12)
                assert fast.length <= road.length + 1e-12
                _assert_path_free(scene, fast.path, s, g)
                _assert_path_free(scene, road.path, s, g)
            else:
                assert scene.component_of(s) != scene.component_of(g)


def _grid_length(scene: PolygonScene, s: np.ndarray, g: np.ndarray, h: float) -> float:
    """Shortest path on a 16-connected grid of step h whose every edge lies in 𝒞_free (shapely)."""
    cb = scene.c_bounds
    xs, ys = np.arange(cb[0], cb[2] + 1e-12, h), np.arange(cb[1], cb[3] + 1e-12, h)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    pts = np.vstack([pts, s, g])
    free = scene.free_space.buffer(1e-9)
    shapely.prepare(free)
    nx, ny = len(xs), len(ys)
    index = np.arange(nx * ny).reshape(nx, ny)
    rows, cols = [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)):
        a = index[max(0, -dx) : nx - max(0, dx), max(0, -dy) : ny - max(0, dy)]
        b = index[max(0, dx) : max(0, dx) + a.shape[0], max(0, dy) : max(0, dy) + a.shape[1]]
        rows.append(a.ravel())
        cols.append(b.ravel())
    k = len(pts) - 2
    for extra in (k, k + 1):  # start and goal join their grid neighbours within 2h
        near = np.flatnonzero(np.linalg.norm(pts[:k] - pts[extra], axis=1) <= 2.0 * h)
        rows.append(near)
        cols.append(np.full(len(near), extra))
    A, B = np.concatenate(rows), np.concatenate(cols)
    lines = shapely.linestrings(np.stack([pts[A], pts[B]], axis=1))
    ok = shapely.covers(free, lines)
    A, B = A[ok], B[ok]
    w = np.linalg.norm(pts[A] - pts[B], axis=1)
    graph = coo_matrix((w, (A, B)), shape=(len(pts), len(pts))).tocsr()
    return float(dijkstra(graph, directed=False, indices=k)[k + 1])


def test_the_visibility_graph_path_is_optimal_against_a_fine_grid() -> None:
    """Every grid path is a path of 𝒞_free, so it is never shorter than the optimum; a 16-connected grid of
    step h is within ~2.6 % + O(h) of it."""
    scene = notes_scene("6.2")
    for s, g in ((NOTES_START, NOTES_GOAL), (np.array([1.0, 5.0]), np.array([8.8, 0.5]))):
        best = visibility.shortest_path(scene, s, g).length
        grid = _grid_length(scene, s, g, 0.05)
        assert best <= grid + 1e-9
        assert grid <= 1.03 * best + 0.2


def test_a_point_robot_around_one_square_has_the_known_shortest_length() -> None:
    scene = PolygonScene([[[4, 2], [6, 2], [6, 4], [4, 4]]], np.array([0.0, 0.0, 10.0, 6.0]))
    start, goal = np.array([2.0, 3.0]), np.array([8.0, 3.0])
    expected = 2 * math.hypot(2.0, 1.0) + 2.0  # over a corner, along the top, down to the goal
    for _, plan in PLANNERS[2:]:
        r = plan(scene, start, goal)
        assert r.length == pytest.approx(expected)
    r = cells.plan_cells(scene, start, goal)
    assert r.success and r.length >= expected


def test_a_free_space_with_a_hole_and_an_enclosed_pocket() -> None:
    """A ring of obstacles encloses a pocket: a start inside it and a goal outside have no path."""
    ring = [
        [[3, 1], [7, 1], [7, 1.5], [3, 1.5]],
        [[3, 4.5], [7, 4.5], [7, 5], [3, 5]],
        [[3, 1.5], [3.5, 1.5], [3.5, 4.5], [3, 4.5]],
        [[6.5, 1.5], [7, 1.5], [7, 4.5], [6.5, 4.5]],
    ]
    scene = PolygonScene(ring, np.array([0.0, 0.0, 10.0, 6.0]))
    assert len(scene.components) == 2
    _check_decomposition(scene)
    for _, plan in PLANNERS:
        assert plan(scene, [5.0, 3.0], [1.0, 1.0]).reason == "no path exists"
        r = plan(scene, [4.0, 2.0], [6.0, 4.0])
        assert r.success and r.length >= math.hypot(2.0, 2.0) - 1e-12


# ---------------------------------------------------------------------------------------------------------
# O(n log n) against O(n²), by operation counts
# ---------------------------------------------------------------------------------------------------------


def test_sweep_operations_grow_as_n_log_n_and_slabs_as_n_squared(capsys: pytest.CaptureFixture[str]) -> None:
    rows = []
    for k in (4, 16, 64):
        scene = _random_scene(np.random.default_rng(100 + k), k, robot=False)
        n = scene.n_vertices
        fast, slow = cells.vertical_decomposition(scene), textbook.vertical_decomposition(scene)
        assert fast.keys() == slow.keys()
        rows.append((n, fast.operations, slow.operations))
    with capsys.disabled():
        print("\n  n   sweep ops  ops/(n log2 n)   slab ops  ops/n²")
        for n, f, s in rows:
            print(f"{n:4d} {f:10d} {f / (n * math.log2(n)):14.2f} {s:10d} {s / n**2:7.2f}")
    for n, f, s in rows:
        assert f <= 12 * n * math.log2(n)
        assert s >= 0.1 * n * n
    assert rows[-1][2] / rows[-1][1] > 3 * rows[0][2] / rows[0][1]  # the gap widens with n


# ---------------------------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------------------------


def test_figures_return_a_figure_and_write_pngs(tmp_path: object) -> None:
    from pathlib import Path

    out = Path(str(tmp_path))
    scene = notes_scene("6.2")
    r = visibility.shortest_path(scene, NOTES_START, NOTES_GOAL)
    fig = figures.plot_c_obstacles(scene, NOTES_START, NOTES_GOAL, result=r, save=out / "c.png")
    assert fig.axes and (out / "c.png").stat().st_size > 1000
    figures.plot_cells(scene, result=cells.plan_cells(scene, NOTES_START, NOTES_GOAL), save=out / "cells.png")
    figures.plot_visibility_graph(scene, result=r, save=out / "vg.png")
    blocked = notes_scene("6.3")
    figures.plot_cells(
        blocked, result=cells.plan_cells(blocked, NOTES_START, NOTES_GOAL), save=out / "no.png"
    )
    assert all((out / f).stat().st_size > 1000 for f in ("cells.png", "vg.png", "no.png"))


def test_the_textbook_twins_have_the_fast_names_and_signatures() -> None:
    import inspect

    pairs = [
        (minkowski.c_obstacle, textbook.c_obstacle),
        (cells.vertical_decomposition, textbook.vertical_decomposition),
        (cells.plan_cells, textbook.plan_cells),
        (visibility.visibility_graph, textbook.visibility_graph),
        (visibility.shortest_path, textbook.shortest_path),
    ]
    for fast, slow in pairs:
        assert fast.__name__ == slow.__name__
        a, b = (
            [(p.name, p.kind, p.default) for p in inspect.signature(f).parameters.values()]
            for f in (fast, slow)
        )
        assert a == b, fast.__name__
    assert cells.CellDecomposition is textbook.CellDecomposition  # one result type, both layers
    assert visibility.VisibilityGraph is textbook.VisibilityGraph


def test_c_obstacle_inputs_are_checked() -> None:
    L = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    with pytest.raises(InvalidArgument, match="not convex"):
        minkowski.c_obstacle(L, square)
    with pytest.raises(InvalidArgument, match="clockwise"):
        minkowski.c_obstacle(square[::-1], square)
    for impl in (minkowski.c_obstacle, textbook.c_obstacle):
        with pytest.raises(NonFiniteInput):
            impl([[0, 0], [1, 0], [np.nan, 1]], square)
        with pytest.raises(DimensionError):
            impl([0.0, 1.0, 2.0], square)
