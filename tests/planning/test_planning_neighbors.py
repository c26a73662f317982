"""robokit.planning.neighbors: exact nearest neighbours, brute force and KD-tree on the embedding, agree."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit.errors import InvalidArgument
from robokit.planning import neighbors
from robokit.planning.neighbors import NearestNeighbors
from robokit.planning.space import ConfigurationSpace


def _space(kind: str) -> ConfigurationSpace:
    if kind == "panda":
        return ConfigurationSpace(robokit.load("panda"))
    model = pin.Model()
    joints = {
        "circle": [pin.JointModelRUBZ(), pin.JointModelRUBX()],
        "free_flyer": [pin.JointModelFreeFlyer()],
        "planar": [pin.JointModelPlanar()],
        "spherical": [pin.JointModelSpherical(), pin.JointModelPX()],
        "mixed": [
            pin.JointModelFreeFlyer(),
            pin.JointModelRUBY(),
            pin.JointModelPlanar(),
            pin.JointModelRZ(),
        ],
    }[kind]
    for k, joint in enumerate(joints):
        model.addJoint(model.njoints - 1, joint, pin.SE3.Identity(), f"j{k}")
    robot = robokit.Robot(model)
    w = np.random.default_rng(1).uniform(0.5, 2.0, robot.nv) if kind == "mixed" else None
    return ConfigurationSpace(robot, bounds=(-np.ones(robot.nq), np.ones(robot.nq)), weights=w)


KINDS = ["circle", "free_flyer", "planar", "spherical", "mixed", "panda"]


def brute_force(space: ConfigurationSpace, P: np.ndarray, q: np.ndarray) -> np.ndarray:
    """d(P_i, q) by the scalar metric (pin.difference), one pair at a time."""
    return np.array([space.distance(p, q) for p in P])


@pytest.mark.parametrize("kind", KINDS)
def test_kdtree_and_brute_agree_with_the_scalar_metric(kind: str) -> None:
    space = _space(kind)
    rng = np.random.default_rng(2)
    trees = {m: NearestNeighbors(space, method=m, tree_min_points=64) for m in neighbors.METHODS}
    trees["default"] = NearestNeighbors(space)
    P = space.samples(rng, 700)
    # points near one another too (the KD-tree's ball must not lose them)
    P[600:] = [space.integrate(P[0], 0.05 * rng.normal(size=space.nv)) for _ in range(100)]
    for nn in trees.values():
        nn.extend(P[:400])
        for p in P[400:]:
            nn.add(p)
        assert len(nn) == 700
    queries = np.concatenate([space.samples(rng, 15), P[[0, 3, 650]]])  # also points of the set (d = 0)
    for q in queries:
        d_ref = brute_force(space, P, q)
        order = np.lexsort((np.arange(len(P)), d_ref))
        for nn in trees.values():
            i, d = nn.nearest(q)
            assert i == order[0] and d == pytest.approx(d_ref[i], abs=1e-12)
            for k in (1, 7, 40):
                idx, dist = nn.k_nearest(q, k)
                np.testing.assert_array_equal(idx, order[:k])
                np.testing.assert_allclose(dist, d_ref[order[:k]], rtol=0, atol=1e-12)
                assert np.all(np.diff(dist) >= 0)
            r = float(np.sort(d_ref)[25]) * 1.001
            idx, dist = nn.radius(q, r)
            np.testing.assert_array_equal(np.sort(idx), np.flatnonzero(d_ref <= r))
            np.testing.assert_allclose(dist, np.sort(d_ref[d_ref <= r]), atol=1e-12)


def test_kdtree_stays_exact_while_points_are_added() -> None:
    space = _space("mixed")
    rng = np.random.default_rng(3)
    nn, brute = NearestNeighbors(space, tree_min_points=100), NearestNeighbors(space, method="brute")
    for step in range(30):  # crosses TREE_MIN_POINTS and several rebuilds, with the newest in the buffer
        batch = space.samples(rng, 37)
        nn.extend(batch)
        brute.extend(batch)
        q = space.sample(rng)
        a, b = nn.k_nearest(q, 5), brute.k_nearest(q, 5)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_allclose(a[1], b[1], atol=1e-12)
        i = nn.add(q)
        assert i == 37 * (step + 1) + step and nn.nearest(q) == (i, 0.0)
        brute.add(q)
    assert nn._tree is not None and 0 < nn._in_tree <= len(nn)  # the tree was built (and rebuilt)


def test_points_view_and_small_cases() -> None:
    space = _space("circle")
    nn = NearestNeighbors(space)
    idx, dist = nn.k_nearest(space.sample(np.random.default_rng(0)), 3)
    assert idx.shape == (0,) and dist.shape == (0,)
    assert nn.radius(space.sample(np.random.default_rng(0)), 1.0)[0].shape == (0,)
    with pytest.raises(InvalidArgument):
        nn.nearest(space.sample(np.random.default_rng(0)))
    P = space.samples(np.random.default_rng(1), 5)
    np.testing.assert_array_equal(nn.extend(P), np.arange(5))
    np.testing.assert_array_equal(nn.points, P)
    with pytest.raises(ValueError):
        nn.points[0, 0] = 1.0
    idx, _ = nn.k_nearest(P[2], 10)  # k > n: all of them
    assert sorted(idx.tolist()) == list(range(5)) and idx[0] == 2
    # ties: the smaller index first
    nn.add(P[2])
    assert nn.k_nearest(P[2], 2)[0].tolist() == [2, 5]
    assert repr(nn) == "NearestNeighbors(method='kdtree', points=6)"


def test_bad_arguments() -> None:
    space = _space("circle")
    with pytest.raises(InvalidArgument, match="kdtree"):
        NearestNeighbors(space, method="octree")
    with pytest.raises(InvalidArgument):
        NearestNeighbors("space")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        NearestNeighbors(space, tree_min_points=0)
    assert NearestNeighbors(space).tree_min_points == neighbors.TREE_MIN_POINTS
    assert NearestNeighbors(_space("panda")).tree_min_points == neighbors.TREE_MIN_POINTS_EUCLIDEAN
    nn = NearestNeighbors(space)
    nn.add(space.sample(np.random.default_rng(0)))
    q = space.sample(np.random.default_rng(1))
    for k in (0, 1.5, True):
        with pytest.raises(InvalidArgument):
            nn.k_nearest(q, k)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        nn.radius(q, -1.0)
