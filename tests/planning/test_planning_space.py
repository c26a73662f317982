"""robokit.planning.space: the configuration space on the manifold (§6.1): metric, geodesics, bounds, validity."""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import collision
from robokit.errors import (
    ConfigurationInCollision,
    DimensionError,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    OutsideLimits,
    UnsupportedJoint,
)
from robokit.planning.space import ConfigurationSpace


def mixed_robot() -> robokit.Robot:
    """A chain of every supported joint kind: free-flyer, planar, continuous, spherical, prismatic, revolute,
    translation, at random placements."""
    model = pin.Model()
    model.name = "mixed"
    rng = np.random.default_rng(3)
    joints = [
        pin.JointModelFreeFlyer(),
        pin.JointModelPlanar(),
        pin.JointModelRUBZ(),
        pin.JointModelSpherical(),
        pin.JointModelPX(),
        pin.JointModelRZ(),
        pin.JointModelTranslation(),
    ]
    for k, joint in enumerate(joints):
        R = pin.exp3(rng.normal(size=3))
        model.addJoint(
            model.njoints - 1, joint, pin.SE3(R, rng.normal(size=3)), f"j{k}_{joint.shortname()[10:]}"
        )
    return robokit.Robot(model)


def mixed_space(weights: bool | str = False) -> ConfigurationSpace:
    """The mixed robot in [−2, 2]; weights: False (all 1), True (random per coordinate), "blocks" (one weight
    per SO(3) / linear / angular block: the norm-only route of distances)."""
    robot = mixed_robot()
    nq, nv = robot.nq, robot.nv
    w = None
    if weights == "blocks":
        w = np.repeat([1.5, 0.7, 2.0, 2.0, 0.3, 1.2, 0.4, 0.9, 1.1, 0.6], [3, 3, 2, 1, 1, 3, 1, 1, 1, 2])
    elif weights:
        w = np.random.default_rng(5).uniform(0.3, 3.0, nv)
    return ConfigurationSpace(robot, bounds=(-2.0 * np.ones(nq), 2.0 * np.ones(nq)), weights=w)


def disc_robot(radius: float = 0.2) -> robokit.Robot:
    """A disc translating in the plane (PX, PY joints in [0, 10]) among three boxes."""
    model = pin.Model()
    model.name = "disc"
    kw = {"max_effort": np.ones(1), "max_velocity": np.ones(1)}
    jx = model.addJoint(
        0,
        pin.JointModelPX(),
        pin.SE3.Identity(),
        "x",
        min_config=np.zeros(1),
        max_config=np.full(1, 10.0),
        **kw,
    )
    jy = model.addJoint(
        jx,
        pin.JointModelPY(),
        pin.SE3.Identity(),
        "y",
        min_config=np.zeros(1),
        max_config=np.full(1, 10.0),
        **kw,
    )
    model.appendBodyToJoint(jy, pin.Inertia.FromSphere(1.0, radius), pin.SE3.Identity())
    frame = model.addBodyFrame("disc_link", jy, pin.SE3.Identity(), model.addJointFrame(jy))
    cmodel = pin.GeometryModel()
    cmodel.addGeometryObject(pin.GeometryObject("disc", jy, frame, pin.SE3.Identity(), coal.Sphere(radius)))
    robot = robokit.Robot(model, cmodel, cmodel.copy())
    boxes = [((3.0, 3.0), (1.0, 2.0)), ((7.0, 6.0), (1.5, 0.5)), ((5.0, 8.5), (3.0, 0.3))]
    for k, (c, h) in enumerate(boxes):
        M = pin.SE3(np.eye(3), np.array([c[0], c[1], 0.0]))
        collision.add_obstacle(robot, f"box{k}", coal.Box(2 * h[0], 2 * h[1], 1.0), M)
    return robot


@pytest.fixture(scope="module")
def panda() -> robokit.Robot:
    return robokit.load("panda")


def pairs(space: ConfigurationSpace, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return space.samples(rng, n), space.samples(rng, n)


# -- the metric -----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("weights", [False, True, "blocks"])
def test_distances_equal_pin_difference_on_every_joint_kind(weights: bool | str) -> None:
    space = mixed_space(weights)
    assert space._norm_route == (weights is not True)  # both routes of distances are tested
    model, w = space.model, space.weights
    A, B = pairs(space, 400, 1)
    rng = np.random.default_rng(2)
    q = B[0]
    # far pairs, near pairs (small angles: the Taylor branches) and pairs near a half turn
    near = np.array(
        [pin.integrate(model, q, 10.0 ** rng.uniform(-9, -2) * rng.normal(size=space.nv)) for _ in range(200)]
    )
    # rotations by nearly a half turn (Pinocchio's branches near π)
    half = []
    for _ in range(200):
        v = 0.01 * rng.normal(size=space.nv)
        for _, k in space._so3 + [(i, k + 3) for i, k in space._se3]:
            u = rng.normal(size=3)
            v[k : k + 3] = u / np.linalg.norm(u) * (math.pi - 10 ** rng.uniform(-9, -1))
        for _, k in space._s1 + [(i, k + 2) for i, k in space._se2]:
            v[k] = (math.pi - 10 ** rng.uniform(-9, -1)) * rng.choice([-1.0, 1.0])
        half.append(pin.integrate(model, q, v))
    for Q in (A, near, np.array(half)):
        ref = np.array([np.linalg.norm(w * pin.difference(model, a, q)) for a in Q])
        one = np.array([space.distance(a, q) for a in Q])
        many = space.distances(Q, q)
        np.testing.assert_allclose(one, ref, rtol=0, atol=1e-15)
        assert np.all(np.abs(many - one) <= 1e-12 * (1.0 + one))
        T = space.tangents(Q, q)
        T_ref = np.array([pin.difference(model, a, q) for a in Q])
        assert np.abs(T - T_ref).max() <= 1e-12 * (1.0 + np.abs(T_ref).max())
    # row by row: tangents(A, B) is difference(A_i, B_i)
    T = space.tangents(A, B)
    T_ref = np.array([pin.difference(model, a, b) for a, b in zip(A, B, strict=True)])
    assert np.abs(T - T_ref).max() <= 1e-12 * (1.0 + np.abs(T_ref).max())


def test_metric_is_symmetric_and_zero_on_the_diagonal() -> None:
    space = mixed_space(weights=True)
    A, B = pairs(space, 200, 4)
    d_ab = np.array([space.distance(a, b) for a, b in zip(A, B, strict=True)])
    d_ba = np.array([space.distance(b, a) for a, b in zip(A, B, strict=True)])
    np.testing.assert_allclose(d_ab, d_ba, rtol=1e-10, atol=1e-12)
    assert np.all(space.distances(A, A[3])[3:4] <= 1e-12)
    assert space.distances(np.array([]), A[0]).shape == (0,)
    assert space.distances(A[1], A[0]) == pytest.approx([space.distance(A[1], A[0])], rel=1e-12)


def test_continuous_joint_goes_the_short_way_round() -> None:
    model = pin.Model()
    model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    space = ConfigurationSpace(robokit.Robot(model))
    a, b = 3.0, -3.0  # 6 rad apart as numbers, 2π − 6 on the circle
    qa, qb = np.array([math.cos(a), math.sin(a)]), np.array([math.cos(b), math.sin(b)])
    assert space.distance(qa, qb) == pytest.approx(2 * math.pi - 6.0, abs=1e-12)
    assert space.distances(qa[None], qb)[0] == pytest.approx(2 * math.pi - 6.0, abs=1e-12)


def test_geodesic_has_constant_speed_and_steer_moves_by_step(panda: robokit.Robot) -> None:
    for space in (mixed_space(weights=True), ConfigurationSpace(panda)):
        A, B = pairs(space, 20, 6)
        for a, b in zip(A, B, strict=True):
            d = space.distance(a, b)
            for t in (0.0, 0.25, 0.5, 1.0):
                assert space.distance(a, space.interpolate(a, b, t)) == pytest.approx(
                    t * d, rel=1e-9, abs=1e-12
                )
            q = space.steer(a, b, 0.3 * d)
            assert space.distance(a, q) == pytest.approx(0.3 * d, rel=1e-9)
            assert space.steer(a, b, 2 * d) is b
            assert (
                space.distance(space.integrate(a, space.difference(a, b)), b) < 1e-9
            )  # q and −q: one rotation


def test_path_length_is_the_sum_of_distances_and_validates(panda: robokit.Robot) -> None:
    space = ConfigurationSpace(panda, weights=np.linspace(1.0, 2.0, panda.nv))
    P = space.samples(np.random.default_rng(0), 6)
    assert space.path_length(P) == pytest.approx(
        sum(space.distance(P[i], P[i + 1]) for i in range(5)), rel=1e-12
    )
    assert space.path_length(P[:1]) == 0.0
    with pytest.raises(DimensionError):
        space.path_length(P[:, :3])
    with pytest.raises(DimensionError):
        space.path_length(P[0])
    P[2, 1] = np.nan
    with pytest.raises(NonFiniteInput):
        space.path_length(P)


# -- the embedding ----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("weights", [False, True, "blocks"])
def test_embedding_is_a_lower_bound_of_the_metric(weights: bool | str) -> None:
    space = mixed_space(weights)
    A, B = pairs(space, 2000, 7)
    rng = np.random.default_rng(8)
    near = np.array([space.integrate(b, 0.01 * rng.normal(size=space.nv)) for b in B[:300]])
    assert space.embedding(A).shape == (2000, space.embedding_dimension)
    for X, Y in ((A, B), (near, B[:300])):
        gap = np.linalg.norm(space.embedding(X) - space.embedding(Y), axis=1)
        d = np.array([space.distance(x, y) for x, y in zip(X, Y, strict=True)])
        assert np.all(gap <= d * (1 + 1e-12) + 1e-12)
        assert np.mean(gap / d) > 0.5  # and not a useless one


def test_embedding_is_an_isometry_on_euclidean_coordinates(panda: robokit.Robot) -> None:
    space = ConfigurationSpace(panda, weights=np.linspace(0.5, 2.0, panda.nv))
    A, B = pairs(space, 100, 9)
    gap = np.linalg.norm(space.embedding(A) - space.embedding(B), axis=1)
    d = np.array([space.distance(a, b) for a, b in zip(A, B, strict=True)])
    np.testing.assert_allclose(gap, d, rtol=1e-12)


# -- sampling -----------------------------------------------------------------------------------------------------------
def test_samples_are_within_bounds_unit_and_reproducible() -> None:
    space = mixed_space()
    Q = space.samples(np.random.default_rng(11), 4000)
    assert all(space.within_limits(q) for q in Q[:200])
    assert np.all(space.lower <= Q) and np.all(space.upper >= Q)
    robot = space.robot
    assert all(pin.isNormalized(robot.model, q, 1e-12) for q in Q[:200])
    np.testing.assert_array_equal(space.samples(np.random.default_rng(11), 4000), Q)
    one = [space.sample(np.random.default_rng(12)) for _ in range(2)]
    np.testing.assert_array_equal(one[0], one[1])
    assert space.within_limits(one[0]) and pin.isNormalized(robot.model, one[0], 1e-12)


def test_samples_are_uniform_on_circles_and_rotations() -> None:
    space = mixed_space()
    n = 20000
    for Q in (
        space.samples(np.random.default_rng(13), n),
        np.array([space.sample(np.random.default_rng(s)) for s in range(3000)]),
    ):
        m = Q.shape[0]
        tol = 5.0 / math.sqrt(m)
        for i, _ in space._s1:  # E[cos θ] = E[sin θ] = 0 for a uniform angle
            assert abs(Q[:, i].mean()) < tol and abs(Q[:, i + 1].mean()) < tol
        for i in space._quats:  # Haar measure: E[R] = 0 and both signs of the quaternion equally likely
            R = np.array([pin.Quaternion(x).matrix() for x in Q[:2000, i : i + 4]])
            assert np.abs(R.mean(axis=0)).max() < 5.0 / math.sqrt(2000)
            assert abs(np.mean(Q[:, i + 3] > 0) - 0.5) < tol
        # the bounded coordinates: uniform in [−2, 2]: mean 0, variance 4/3
        b = Q[:, space._bounded]
        assert np.abs(b.mean(axis=0)).max() < 4 * tol and np.abs(b.var(axis=0) - 4 / 3).max() < 4 * tol


def test_from_unit_cube_maps_corners_to_bounds() -> None:
    space = mixed_space()
    U = np.zeros((1, space.sample_dimension))
    q = space.from_unit_cube(U)[0]
    np.testing.assert_array_equal(q[space._bounded], space.lower[space._bounded])
    assert pin.isNormalized(space.model, q, 1e-12)


# -- bounds, weights, construction errors ------------------------------------------------------------------------------
def test_bounds_override_model_limits_and_keep_them_under_nan(panda: robokit.Robot) -> None:
    nq = panda.nq
    lo, hi = np.full(nq, np.nan), np.full(nq, np.inf)
    lo[0], hi[1] = -1.0, 0.5
    space = ConfigurationSpace(panda, bounds=(lo, hi))
    assert space.lower[0] == -1.0 and space.upper[1] == 0.5
    np.testing.assert_array_equal(space.lower[1:], panda.model.lowerPositionLimit[1:])
    np.testing.assert_array_equal(space.upper[2:], panda.model.upperPositionLimit[2:])
    with pytest.raises(ValueError):
        space.lower[0] = 0.0  # read-only
    Q = space.samples(np.random.default_rng(0), 500)
    assert Q[:, 0].min() >= -1.0 and Q[:, 1].max() <= 0.5


def test_unbounded_translation_raises_naming_the_joint() -> None:
    robot = mixed_robot()
    with pytest.raises(InvalidArgument, match="j0_FreeFlyer"):
        ConfigurationSpace(robot)
    lo, hi = -np.ones(robot.nq), np.ones(robot.nq)
    lo[7] = np.nan  # the planar joint's x keeps the model's (unbounded) limit
    with pytest.raises(InvalidArgument, match="j1_Planar"):
        ConfigurationSpace(robot, bounds=(lo, hi))
    lo[7], hi[7] = 1.0, -1.0
    with pytest.raises(InvalidArgument, match="lower"):
        ConfigurationSpace(robot, bounds=(lo, hi))
    # quaternion and unit-complex coordinates are not bounded: their entries are ignored
    space = ConfigurationSpace(robot, bounds=(-np.ones(robot.nq), np.ones(robot.nq)))
    assert space.lower[3] == -np.inf and space.upper[6] == np.inf


def test_construction_errors() -> None:
    robot = mixed_robot()
    b = (-np.ones(robot.nq), np.ones(robot.nq))
    with pytest.raises(DimensionError):
        ConfigurationSpace(robot, bounds=(np.ones(3), np.ones(3)))
    with pytest.raises(InvalidArgument):
        ConfigurationSpace(robot, bounds=np.ones(3))
    with pytest.raises(InvalidArgument):
        ConfigurationSpace(robot, bounds=b, weights=-np.ones(robot.nv))
    with pytest.raises(DimensionError):
        ConfigurationSpace(robot, bounds=b, weights=np.ones(2))
    with pytest.raises(InvalidArgument):
        ConfigurationSpace(robot, bounds=b, margin=-0.1)
    with pytest.raises(InvalidArgument):
        ConfigurationSpace(robot, bounds=b, margin=True)
    with pytest.raises(InvalidArgument):
        ConfigurationSpace("panda")  # type: ignore[arg-type]
    composite = pin.JointModelComposite(2)
    composite.addJoint(pin.JointModelRX())
    composite.addJoint(pin.JointModelSpherical())
    model = pin.Model()
    model.addJoint(0, composite, pin.SE3.Identity(), "ball_and_hinge")
    with pytest.raises(UnsupportedJoint, match="ball_and_hinge"):
        ConfigurationSpace(robokit.Robot(model))


# -- validity and endpoints -------------------------------------------------------------------------------------------
def test_is_valid_counts_checks_and_applies_limits_and_margin() -> None:
    robot = disc_robot()
    space = ConfigurationSpace(robot)
    assert space.is_valid(np.array([0.5, 0.5])) and space.checks == 1
    assert not space.is_valid(np.array([3.0, 3.0]))  # inside box0
    assert not space.is_valid(np.array([-0.5, 0.5]))  # outside the bounds
    assert space.checks == 3
    q = np.array([1.7, 3.0])  # 0.1 m from box0's face at x = 2 (disc radius 0.2)
    assert space.is_valid(q)
    assert not ConfigurationSpace(robot, margin=0.15).is_valid(q)
    assert space.is_valid(q)  # the margin is written back when it changes
    assert space.within_limits(np.array([10.0 + 1e-12, 0.0])) and not space.within_limits(
        np.array([10.1, 0.0])
    )


def test_check_endpoint_raises_typed_errors_naming_joint_and_pair() -> None:
    robot = disc_robot()
    space = ConfigurationSpace(robot)
    q = space.check_endpoint([0.5, 0.5], "q_start")
    assert isinstance(q, np.ndarray) and q.dtype == float and q.tolist() == [0.5, 0.5]
    with pytest.raises(OutsideLimits) as info:
        space.check_endpoint(np.array([0.5, 11.0]), "q_goal")
    assert info.value.joint == "y" and info.value.value == 11.0 and info.value.limits == (0.0, 10.0)
    assert "q_goal" in str(info.value)
    with pytest.raises(ConfigurationInCollision) as hit:
        space.check_endpoint(np.array([3.0, 3.0]), "q_start")
    assert hit.value.pair == ("disc", "box0") and hit.value.links == ("disc_link", "universe")
    with pytest.raises(ConfigurationInCollision):
        ConfigurationSpace(robot, margin=0.15).check_endpoint(np.array([1.7, 3.0]))
    with pytest.raises(DimensionError):
        space.check_endpoint(np.zeros(3))
    with pytest.raises(NonFiniteInput):
        space.check_endpoint(np.array([np.nan, 1.0]))
    with pytest.raises(InvalidArgument):
        space.check_endpoint("0 0")
    mixed = mixed_space()
    q = mixed.sample(np.random.default_rng(0))
    q[3:7] *= 2.0
    with pytest.raises(InvalidConfiguration):
        mixed.check_endpoint(q)


def test_edge_free_delegates_to_the_edge_checker() -> None:
    pytest.importorskip("robokit.planning.edges")
    space = ConfigurationSpace(disc_robot())
    assert space.edge_free(np.array([0.5, 0.5]), np.array([0.5, 9.5]))
    assert not space.edge_free(np.array([0.5, 3.0]), np.array([5.0, 3.0]))  # through box0
    assert space.edges is space.edges
