"""Broad phase (§7.1): every method returns exactly the pairs whose world AABBs overlap.

The reference is the textbook ``naive_pairs`` (itself checked against a plain double loop) on the AABBs of
``world_aabbs``; the scenes mix random shapes, rotations and sizes, clusters, rows of objects aligned along an
axis, identical objects, and boxes that touch exactly (dyadic sizes and positions, so the touching is exact
in floating point).
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from robokit.collision.managers import BOUND, METHODS, BroadPhase, broad_phase, world_aabbs
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput, NotARotation
from robokit.textbook.collision import naive_pairs, sweep_and_prune

# --------------------------------------------------------------------------------------------------------
# Scenes


def brute_force(lower: np.ndarray, upper: np.ndarray) -> set[tuple[int, int]]:
    """The definition, pair by pair, axis by axis."""
    n = len(lower)
    return {
        (i, j)
        for i in range(n)
        for j in range(i + 1, n)
        if all(lower[i, k] <= upper[j, k] and lower[j, k] <= upper[i, k] for k in range(3))
    }


def random_shape(rng: np.random.Generator, size: float) -> coal.CollisionGeometry:
    kind = rng.integers(7)
    a, b, c = rng.uniform(0.1, 1.0, 3) * size
    if kind == 0:
        return coal.Box(a, b, c)
    if kind == 1:
        return coal.Sphere(a)
    if kind == 2:
        return coal.Capsule(a / 2, b)
    if kind == 3:
        return coal.Cylinder(a / 2, b)
    if kind == 4:
        return coal.Cone(a / 2, b)
    if kind == 5:
        return coal.Ellipsoid(a, b, c)
    points = coal.StdVec_Vec3s()
    for p in rng.normal(scale=size / 2, size=(10, 3)):
        points.append(p)
    return coal.ConvexBase.convexHull(points, True, "Qt")


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    return np.eye(3) if rng.random() < 0.2 else pin.exp3(rng.normal(size=3))


def touching_boxes(rng: np.random.Generator, n: int) -> list[tuple[coal.CollisionGeometry, pin.SE3]]:
    """Axis-aligned boxes of side 1/2 or 1 at multiples of 1/4: AABBs computed exactly, many touching on a
    face, an edge or a corner, some nested or identical."""
    objects = []
    for _ in range(n):
        side = rng.choice([0.5, 1.0], 3)
        corner = rng.integers(0, 8, 3) * 0.25
        objects.append((coal.Box(*side), pin.SE3(np.eye(3), corner + side / 2)))
    return objects


def scene(rng: np.random.Generator, n: int, kind: str) -> list[tuple[coal.CollisionGeometry, pin.SE3]]:
    if kind == "touching":
        return touching_boxes(rng, n)
    side = 2.0 * n ** (1 / 3)  # about one neighbour per object
    size = rng.uniform(0.3, 1.5, n) * rng.choice([1.0, 0.1, 3.0], n, p=[0.8, 0.1, 0.1])
    if kind == "uniform":
        positions = rng.uniform(0, side, (n, 3))
    elif kind == "clustered":
        centres = rng.uniform(0, side, (4, 3))
        positions = centres[rng.integers(4, size=n)] + rng.normal(scale=0.5, size=(n, 3))
    elif kind == "aligned":  # rows along the axes: the worst case of SaP (§7.1.4)
        positions = np.zeros((n, 3))
        axis = rng.integers(3, size=n)
        positions[np.arange(n), axis] = rng.uniform(0, 4 * side, n)
        positions += rng.normal(scale=0.05, size=(n, 3)) * (rng.random((n, 1)) < 0.5)
    else:
        raise AssertionError(kind)
    objects = [
        (random_shape(rng, s), pin.SE3(random_rotation(rng), p)) for s, p in zip(size, positions, strict=True)
    ]
    for _ in range(n // 10):  # identical objects: the same shape at the same placement, or a copy
        i, j = rng.integers(n, size=2)
        objects[j] = (objects[i][0], objects[i][1].copy())
    return objects + touching_boxes(rng, n // 10)


KINDS = ["uniform", "clustered", "aligned", "touching"]


# --------------------------------------------------------------------------------------------------------
# Textbook layer


@pytest.mark.parametrize("seed", range(6))
def test_naive_pairs_is_the_double_loop(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 40))
    corner = rng.integers(0, 6, (n, 3)) * 0.5  # many exact ties: touching and identical boxes
    lower, upper = corner, corner + rng.choice([0.0, 0.5, 1.0], (n, 3))
    expected = brute_force(lower, upper)
    assert naive_pairs(lower, upper) == expected
    touching = [(i, j) for i, j in expected if np.any(lower[j] == upper[i]) or np.any(lower[i] == upper[j])]
    assert touching or n < 10  # the test covers touching boxes


@pytest.mark.parametrize("kind", KINDS)
def test_sweep_and_prune_matches_naive_on_every_axis(kind: str) -> None:
    rng = np.random.default_rng(7)
    lower, upper = world_aabbs(scene(rng, 300, kind))
    expected = naive_pairs(lower, upper)
    assert expected
    for axis in (0, 1, 2, None):
        pairs, order = sweep_and_prune(lower, upper, axis=axis)
        assert pairs == expected
        sweep = axis if axis is not None else int(np.argmax(np.var(lower + upper, axis=0)))
        assert sorted(order.tolist()) == list(range(len(lower)))
        assert np.all(np.diff(lower[order, sweep]) >= 0)
        # warm start from a wrong order (another axis, or shuffled) changes nothing but the time
        for start in (order[::-1], rng.permutation(len(lower))):
            warm, warm_order = sweep_and_prune(lower, upper, axis=axis, order=start)
            assert warm == expected
            assert np.all(np.diff(lower[warm_order, sweep]) >= 0)


def test_sweep_and_prune_warm_start_follows_motion() -> None:
    rng = np.random.default_rng(3)
    lower = rng.uniform(0, 10, (400, 3))
    upper = lower + rng.uniform(0.1, 1.0, (400, 3))
    pairs, order = sweep_and_prune(lower, upper, axis=0)
    for _ in range(5):  # small motions: the previous order is almost sorted
        step = rng.normal(scale=0.05, size=(400, 3))
        lower, upper = lower + step, upper + step
        pairs, order = sweep_and_prune(lower, upper, axis=0, order=order)
        assert pairs == naive_pairs(lower, upper)
        assert np.all(np.diff(lower[order, 0]) >= 0)


def test_sweep_and_prune_stable_order_for_ties() -> None:
    lower = np.zeros((5, 3))
    upper = np.ones((5, 3))
    pairs, order = sweep_and_prune(lower, upper, axis=2, order=[4, 2, 0, 1, 3])
    assert pairs == {(i, j) for i in range(5) for j in range(i + 1, 5)}
    assert order.tolist() == [4, 2, 0, 1, 3]  # equal keys keep the previous order


def test_textbook_empty_and_single() -> None:
    empty = np.empty((0, 3))
    assert naive_pairs(empty, empty) == set()
    pairs, order = sweep_and_prune(empty, empty)
    assert pairs == set() and order.shape == (0,)
    one = np.zeros((1, 3))
    assert naive_pairs(one, one) == set()
    assert sweep_and_prune(one, one)[0] == set()


def test_textbook_bad_inputs() -> None:
    lower = np.zeros((4, 3))
    upper = np.ones((4, 3))
    with pytest.raises(DimensionError):
        naive_pairs(np.zeros((4, 2)), np.ones((4, 2)))
    with pytest.raises(DimensionError):
        sweep_and_prune(lower, np.ones((5, 3)))
    with pytest.raises(InvalidArgument, match="lower must be ≤ upper"):
        naive_pairs(upper, lower)
    bad = lower.copy()
    bad[2, 1] = np.nan
    with pytest.raises(NonFiniteInput):
        sweep_and_prune(bad, upper)
    with pytest.raises(InvalidArgument, match="real numbers"):  # robokit._validate's error for non-numbers
        naive_pairs(np.array([["a"] * 3] * 4), upper)
    with pytest.raises(InvalidArgument, match="unequal lengths"):
        naive_pairs([[0.0, 0.0, 0.0], [0.0, 0.0]], upper)
    for axis in (3, -1, 1.0, True, "x"):
        with pytest.raises(InvalidArgument, match="axis"):
            sweep_and_prune(lower, upper, axis=axis)
    for order in ([0, 1, 2, 2], [0, 1, 2, 4], [0.0, 1.0, 2.0, 3.0]):
        with pytest.raises(InvalidArgument, match="order"):
            sweep_and_prune(lower, upper, order=order)
    with pytest.raises(DimensionError):
        sweep_and_prune(lower, upper, order=[0, 1, 2])


# --------------------------------------------------------------------------------------------------------
# Fast path: every method, the same pairs


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [10, 100, 500])
def test_every_method_returns_the_naive_pairs(kind: str, n: int) -> None:
    rng = np.random.default_rng(n + len(kind))
    objects = scene(rng, n, kind)
    lower, upper = world_aabbs(objects)
    expected = naive_pairs(lower, upper)
    if n <= 100:
        assert expected == brute_force(lower, upper)
    assert expected  # the scenes are built to have overlaps
    for method in METHODS:
        pairs = broad_phase(objects, method=method)
        assert pairs == expected, (method, sorted(expected - pairs)[:5], sorted(pairs - expected)[:5])
        assert all(type(i) is int and type(j) is int and i < j for i, j in pairs)


@pytest.mark.parametrize("method", METHODS)
def test_incremental_updates_stay_exact(method: str) -> None:
    rng = np.random.default_rng(11)
    objects = scene(rng, 200, "clustered") + scene(rng, 50, "touching")
    # identical boxes: tilted half-spaces (all [−BOUND, BOUND]³) and big obstacles at one place, which
    # Coal's array tree loses track of after updates
    objects += [(coal.Halfspace(random_rotation(rng)[:, 0], 0.1), pin.SE3(random_rotation(rng), np.zeros(3)))]
    objects += [(coal.Halfspace(random_rotation(rng)[:, 0], 0.0), pin.SE3.Identity()) for _ in range(6)]
    objects += [(coal.Box(100.0, 100.0, 100.0), pin.SE3.Identity()) for _ in range(6)]
    shapes = [s for s, _ in objects]
    placements = [M for _, M in objects]
    n = len(objects)
    bp = BroadPhase(objects, method=method)
    assert len(bp) == n and bp.method == method
    assert bp.pairs() == naive_pairs(*world_aabbs(objects))
    for step in range(6):
        moved = rng.choice(n, int(rng.integers(1, n)), replace=False)
        scale = [0.02, 0.5, 5.0][step % 3]  # small, medium and large jumps
        new = {}
        for k in moved.tolist():
            M = placements[k]
            if shapes[k].getNodeType() == coal.NODE_TYPE.GEOM_BOX and np.array_equal(M.rotation, np.eye(3)):
                t = M.translation + rng.integers(-4, 5, 3) * 0.25  # keeps the touching exact
                new[k] = pin.SE3(np.eye(3), t)
            else:
                new[k] = pin.SE3(pin.exp3(rng.normal(scale=0.3, size=3)) @ M.rotation, M.translation)
                new[k].translation += rng.normal(scale=scale, size=3)
        placements = [new.get(k, M) for k, M in enumerate(placements)]
        if step % 2:
            bp.update(new)  # only the moved objects
        else:
            bp.update([M.copy() for M in placements])  # all N placements, most unchanged
        objects = list(zip(shapes, placements, strict=True))
        lower, upper = world_aabbs(objects)
        np.testing.assert_array_equal(bp.aabbs[0], lower)
        np.testing.assert_array_equal(bp.aabbs[1], upper)
        assert bp.pairs() == naive_pairs(lower, upper), (method, step)


def test_world_aabbs_are_coal_aabbs() -> None:
    rng = np.random.default_rng(5)
    objects = scene(rng, 60, "uniform")
    lower, upper = world_aabbs(objects)
    for k, (shape, M) in enumerate(objects):
        obj = coal.CollisionObject(shape, M)
        obj.computeAABB()
        np.testing.assert_array_equal(lower[k], obj.getAABB().min_)
        np.testing.assert_array_equal(upper[k], obj.getAABB().max_)
        assert np.all(lower[k] <= M.translation) and np.all(M.translation <= upper[k])


def test_unbounded_shapes() -> None:
    up = np.array([0.0, 0.0, 1.0])
    floor = coal.Halfspace(up, 0.25)  # z ≤ 0.25
    wall = coal.Plane(np.array([0.0, 2.0, 0.0]), 1.0)  # y = 0.5 (coal normalises n and d)
    flip = pin.SE3(np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, 1.0]))  # exact: floor becomes z ≥ 0.75
    tilt = pin.SE3(pin.exp3(np.array([0.1, 0.0, 0.0])), np.zeros(3))
    spin = pin.SE3(pin.exp3(np.array([0.0, 0.0, 0.7])), np.array([3.0, 4.0, 0.5]))  # about the normal
    lower, upper = world_aabbs(
        [(floor, pin.SE3.Identity()), (floor, flip), (floor, tilt), (wall, pin.SE3.Identity()), (floor, spin)]
    )
    big = np.full(3, BOUND)
    np.testing.assert_array_equal(lower[0], -big)
    np.testing.assert_array_equal(upper[0], [BOUND, BOUND, 0.25])
    np.testing.assert_array_equal(lower[1], [-BOUND, -BOUND, 0.75])
    np.testing.assert_array_equal(upper[1], big)
    np.testing.assert_array_equal(lower[2], -big)  # tilted: unbounded along every axis
    np.testing.assert_array_equal(upper[2], big)
    np.testing.assert_array_equal(lower[3], [-BOUND, 0.5, -BOUND])
    np.testing.assert_array_equal(upper[3], [BOUND, 0.5, BOUND])
    assert upper[4, 2] == pytest.approx(0.75) and upper[4, 0] == BOUND

    # objects above the floor are not paired with it; touching and crossing ones are
    ball = coal.Sphere(0.25)
    objects = [(floor, pin.SE3.Identity())] + [
        (ball, pin.SE3(np.eye(3), np.array([2.0 * k, 0.0, z]))) for k, z in enumerate([0.0, 0.5, 0.75, 3.0])
    ]
    objects.append((wall, pin.SE3.Identity()))
    expected = {(0, 1), (0, 2), (0, 5)}  # ball 1 crosses the floor, ball 2 touches it; the wall crosses it
    assert brute_force(*world_aabbs(objects)) == expected
    for method in METHODS:
        assert broad_phase(objects, method=method) == expected, method


def test_empty_scene_and_one_object() -> None:
    for method in METHODS:
        bp = BroadPhase([], method=method)
        assert len(bp) == 0 and bp.pairs() == set()
        assert bp.aabbs[0].shape == (0, 3)
        bp.update([])
        bp.update({})
        assert bp.pairs() == set()
        one = BroadPhase([(coal.Sphere(1.0), pin.SE3.Identity())], method=method)
        assert one.pairs() == set()
        one.update({0: pin.SE3(np.eye(3), np.ones(3))})
        assert one.pairs() == set()
        np.testing.assert_array_equal(one.aabbs[0], [[0.0, 0.0, 0.0]])


def test_placements_are_copied_and_aabbs_read_only() -> None:
    M = pin.SE3(np.eye(3), np.zeros(3))
    objects = [
        (coal.Box(1.0, 1.0, 1.0), M),
        (coal.Box(1.0, 1.0, 1.0), pin.SE3(np.eye(3), np.array([1.0, 0, 0]))),
    ]
    for method in METHODS:
        bp = BroadPhase(objects, method=method)
        assert bp.pairs() == {(0, 1)}  # touching faces
        M.translation = np.array([-5.0, 0.0, 0.0])  # the caller mutates its own SE3: the scene does not move
        assert bp.pairs() == {(0, 1)}
        bp.update([M, objects[1][1]])  # now it does
        assert bp.pairs() == set()
        bp.update({0: pin.SE3(np.eye(3), np.array([1.0 - 2.0**-40, 0.0, 0.0]))})
        assert bp.pairs() == {(0, 1)}
        M.translation = np.zeros(3)
        lower, _ = bp.aabbs
        with pytest.raises(ValueError):
            lower[0, 0] = 3.0
        pairs = bp.pairs()
        pairs.add((5, 6))  # the returned set is the caller's
        assert bp.pairs() == {(0, 1)}


def test_bad_inputs_raise_typed_errors() -> None:
    box = coal.Box(1.0, 1.0, 1.0)
    ok = [(box, pin.SE3.Identity()), (box, pin.SE3.Identity())]
    with pytest.raises(InvalidArgument, match="dynamic_tree"):
        broad_phase(ok, method="octree")
    with pytest.raises(InvalidArgument, match="interval_tree"):
        BroadPhase(ok, method=None)  # type: ignore[arg-type]
    for objects in (5, "boxes", {0: (box, pin.SE3.Identity())}):
        with pytest.raises(InvalidArgument, match="objects"):
            broad_phase(objects)
    with pytest.raises(InvalidArgument, match=r"objects\[1\]"):
        broad_phase([(box, pin.SE3.Identity()), box])
    with pytest.raises(InvalidArgument, match=r"objects\[0\]\[0\]"):
        broad_phase([("box", pin.SE3.Identity())])
    with pytest.raises(InvalidArgument, match="coal shape"):
        broad_phase([(coal.CollisionObject(box, coal.Transform3s()), pin.SE3.Identity())])
    with pytest.raises(NotARotation):
        broad_phase([(box, pin.SE3(2.0 * np.eye(3), np.zeros(3)))])
    with pytest.raises(DimensionError):
        broad_phase([(box, np.eye(3))])
    nan = np.eye(4)
    nan[0, 3] = np.nan
    with pytest.raises(NonFiniteInput):
        broad_phase([(box, nan)])
    # 4x4 homogeneous matrices are accepted
    assert broad_phase([(box, np.eye(4)), (box, np.eye(4))]) == {(0, 1)}

    bp = BroadPhase(ok, method="sap")
    before = bp.aabbs[0].copy()
    far = pin.SE3(np.eye(3), np.full(3, 10.0))
    with pytest.raises(DimensionError):
        bp.update([far])
    with pytest.raises(InvalidArgument, match="0 … 1"):
        bp.update({2: far})
    for key in (-1, "0", True, 1.0):
        with pytest.raises(InvalidArgument, match="unknown object index"):
            bp.update({key: far})
    with pytest.raises(InvalidArgument, match="placements"):
        bp.update(far)
    with pytest.raises(InvalidArgument, match="placements"):
        bp.update(None)
    with pytest.raises(NotARotation):
        bp.update({0: far, 1: pin.SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3))})
    np.testing.assert_array_equal(bp.aabbs[0], before)  # a failed update changes nothing
    assert bp.pairs() == {(0, 1)}


def test_touching_counts_and_a_one_ulp_gap_does_not() -> None:
    box = coal.Box(1.0, 1.0, 1.0)
    gap = np.nextafter(1.0, 2.0)  # the AABB starts 2.2e-16 m after the other ends
    centres = [(0, 0, 0), (1, 0, 0), (-gap, 0, 0), (0, 1, 1), (0, -gap, -1), (1, -1, -1), (0, 0, gap)]
    objects = [(box, pin.SE3(np.eye(3), np.array(c, dtype=float))) for c in centres]
    expected = brute_force(*world_aabbs(objects))
    assert {(0, 1), (0, 3), (0, 5)} <= expected  # face, edge, corner
    assert not {(0, 2), (0, 4), (0, 6)} & expected  # 1-ulp gaps on x, y and z
    for method in METHODS:
        assert broad_phase(objects, method=method) == expected, method
        bp = BroadPhase(objects[:2], method=method)
        bp.update({1: objects[2][1]})
        assert bp.pairs() == set(), method
        bp.update({1: objects[1][1]})
        assert bp.pairs() == {(0, 1)}, method


@pytest.mark.parametrize("method", METHODS)
def test_updates_stay_exact_with_many_identical_boxes(method: str) -> None:
    """Tilted half-spaces all have the box [−BOUND, BOUND]³: 15 identical boxes among 25 moving cubes (Coal's
    array tree, not offered, misses pairs here after a few updates)."""
    rng = np.random.default_rng(2)

    def placement() -> pin.SE3:
        return pin.SE3(random_rotation(rng), rng.uniform(-3.0, 3.0, 3))

    for _ in range(8):
        objects = [(coal.Box(0.5, 0.5, 0.5), placement()) for _ in range(25)]
        objects += [(coal.Halfspace(random_rotation(rng)[:, 0], 0.0), placement()) for _ in range(15)]
        bp = BroadPhase(objects, method=method)
        for _ in range(9):
            moved = {int(k): placement() for k in rng.choice(len(objects), 13, replace=False)}
            bp.update(moved)
            objects = [(s, moved.get(k, M)) for k, (s, M) in enumerate(objects)]
            assert bp.pairs() == naive_pairs(*world_aabbs(objects))


def test_half_spaces_beyond_the_bound_are_clipped_and_all_methods_agree() -> None:
    """A floor at z ≤ −1e60 m: its box is clipped to ±BOUND like every other, and every method agrees."""
    deep = (coal.Halfspace(np.array([0.0, 0.0, 1.0]), -1e60), pin.SE3.Identity())
    ball = (coal.Sphere(1.0), pin.SE3.Identity())
    lower, upper = world_aabbs([deep, ball])
    assert np.all(lower >= -BOUND) and np.all(upper <= BOUND) and np.all(lower <= upper)
    for method in METHODS:
        assert broad_phase([deep, ball], method=method) == naive_pairs(lower, upper), method


def test_errors_name_the_bad_placement() -> None:
    ok = (coal.Sphere(1.0), pin.SE3.Identity())
    reflection = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(NotARotation, match=r"objects\[1\]\[1\]"):
        BroadPhase([ok, (coal.Sphere(1.0), reflection)])
    bp = BroadPhase([ok, ok, ok])
    with pytest.raises(NotARotation, match=r"placements\[2\]"):
        bp.update({2: reflection})
    squashed = pin.SE3(np.diag([1.0, 2.0, 1.0]), np.zeros(3))  # a pin.SE3 holds any 3×3 block
    with pytest.raises(NotARotation, match=r"placements\[1\]\.rotation"):
        bp.update({1: squashed})
