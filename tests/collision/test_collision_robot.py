"""Robot-level collision checking (§6.2 C_obs, §7): pairs, obstacles, in_collision, distances, convex hulls.

Ground truth is Pinocchio itself, called raw on a separate GeometryData (so the margins robokit writes cannot
leak into the reference), on seeded random Panda configurations.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.collision import checking, convex, obstacles, pairs
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    GeometryNotFound,
    InvalidArgument,
    InvalidConfiguration,
    ModelFileNotFound,
    NonFiniteInput,
    NotARotation,
)

#: A self-colliding Panda configuration (link5 against the right finger), from the API notes §6.
Q_SELF = np.array([-2.005, 0.338, -1.936, -0.139, -0.258, 0.035, -0.306, 0.03, 0.034])


def fresh(robot: robokit.Robot) -> robokit.Robot:
    """A copy of ``robot`` whose geometry models can be edited (shapes shared, kinematics shared)."""
    out = robokit.Robot(
        robot.model,
        robot.collision_model.copy(),
        robot.visual_model.copy(),
        name=robot.name,
        q0=robot.q0,
        srdf_path=robot.srdf_path,
    )
    out.obstacle_names = list(robot.obstacle_names)
    return out


def translation(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], dtype=float))


def raw_collision(robot: robokit.Robot, q: np.ndarray, margin: float = 0.0, stop: bool = True) -> bool:
    cdata = robot.collision_model.createData()
    for request in cdata.collisionRequests:
        request.security_margin = margin
    return pin.computeCollisions(robot.model, robot.model.createData(), robot.collision_model, cdata, q, stop)


def world_placement(robot: robokit.Robot, frame: str, q: np.ndarray) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(frame)]


@pytest.fixture
def scene(panda: robokit.Robot) -> robokit.Robot:
    """The Panda with ten seeded obstacles (boxes, spheres, capsules) in its workspace."""
    robot = fresh(panda)
    gen = np.random.default_rng(7)
    for k in range(10):
        shape = [coal.Box(0.1, 0.2, 0.1), coal.Sphere(0.08), coal.Capsule(0.05, 0.2)][k % 3]
        obstacles.add_obstacle(
            robot, f"obstacle{k}", shape, translation(*gen.uniform([-0.8, -0.8, 0], [0.8, 0.8, 1]))
        )
    return robot


# -- pairs ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "count"), [("panda", 44), ("ur5", 17), ("talos", 887)])
def test_default_self_collision_pairs_are_the_loaded_ones(name: str, count: int) -> None:
    robot = cached_robot(name)
    loaded = sorted((p.first, p.second) for p in robot.collision_model.collisionPairs)
    assert len(loaded) == count
    assert pairs.self_collision_pairs(robot) == loaded


def test_self_collision_pairs_structure(panda: robokit.Robot) -> None:
    model, geoms = panda.model, panda.collision_model.geometryObjects
    everything = pairs.self_collision_pairs(panda, srdf=False, exclude_adjacent=False)
    n = panda.collision_model.ngeoms
    same_joint = sum(geoms[i].parentJoint == geoms[j].parentJoint for i in range(n) for j in range(i + 1, n))
    assert len(everything) == n * (n - 1) // 2 - same_joint == 123  # what addAllCollisionPairs gives
    no_adjacent = pairs.self_collision_pairs(panda, srdf=False)
    dropped = set(everything) - set(no_adjacent)
    assert set(no_adjacent) <= set(everything)
    for i, j in dropped:
        a, b = geoms[i].parentJoint, geoms[j].parentJoint
        assert model.parents[a] == b or model.parents[b] == a
    with_srdf = pairs.self_collision_pairs(panda, exclude_adjacent=True)
    assert set(with_srdf) <= set(no_adjacent) and len(with_srdf) == 44
    assert pairs.self_collision_pairs(panda, srdf=panda.srdf_path) == with_srdf


def test_self_collision_pairs_leave_obstacles_out(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    obstacles.add_obstacle(robot, "tool", coal.Sphere(0.02), translation(0, 0, 0.1), link="panda_hand")
    assert pairs.self_collision_pairs(robot) == pairs.self_collision_pairs(panda)
    gid = robot.collision_model.getGeometryId("tool")
    assert all(gid in p for p in pairs.environment_pairs(robot))


def test_set_and_filter_pairs(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    geoms = robot.collision_model.geometryObjects
    hand = pairs.filter_pairs(robot, include="panda_hand")  # a link name
    assert hand and all("panda_hand_0" in (geoms[i].name, geoms[j].name) for i, j in hand)
    fingers = pairs.filter_pairs(robot, include=["panda_leftfinger", "panda_rightfinger"])
    no_fingers = pairs.filter_pairs(robot, exclude=["panda_leftfinger", "panda_rightfinger"])
    assert len(fingers) + len(no_fingers) == 44 and not set(fingers) & set(no_fingers)
    one = pairs.filter_pairs(
        robot, include=[("panda_link0", "panda_link5_0")]
    )  # link name with geometry name
    assert pairs.pair_names(robot, one) == [("panda_link0_0", "panda_link5_0")]
    pairs.set_collision_pairs(robot, [("panda_link5_0", "panda_link0_0"), (4, 0), (0, 4)])
    assert pairs.pair_names(robot) == [("panda_link0_0", "panda_link4_0"), ("panda_link0_0", "panda_link5_0")]
    assert len(robot.collision_data.collisionResults) == 2  # the data was rebuilt
    assert not checking.in_collision(robot, Q_SELF)  # link5-finger pairs are gone
    pairs.set_collision_pairs(robot, pairs.self_collision_pairs(robot))
    assert checking.in_collision(robot, Q_SELF)


def test_pair_errors(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    before = pairs.pair_names(robot)
    with pytest.raises(GeometryNotFound, match="panda_hand") as info:
        pairs.filter_pairs(robot, include=["panda_hnd"])
    assert "panda_hand" in info.value.closest
    with pytest.raises(GeometryNotFound):
        pairs.filter_pairs(robot, exclude=[("panda_hand", "table")])
    for bad in (
        [(0, 0)],
        [(0, 99)],
        [(0, -1)],
        [(0,)],
        [("panda_link0_0", "nope")],
        [(0.5, 1)],
        [(True, 1)],
        3,
    ):
        with pytest.raises((InvalidArgument, GeometryNotFound)):
            pairs.set_collision_pairs(robot, bad)
    assert pairs.pair_names(robot) == before  # nothing changed
    with pytest.raises(ModelFileNotFound):
        pairs.self_collision_pairs(robot, srdf="/no/such/file.srdf")
    with pytest.raises(InvalidArgument):
        pairs.self_collision_pairs(robot, srdf=3)  # type: ignore[arg-type]


# -- in_collision against raw Pinocchio -------------------------------------------------------------------


def test_in_collision_is_raw_pinocchio(scene: robokit.Robot, rng: np.random.Generator) -> None:
    qs = [scene.random_configuration(rng) for _ in range(150)]
    answers = []
    for q in qs:
        for margin in (0.0, 0.03, 0.0):  # back to 0: the margin written before must be undone
            expected = raw_collision(scene, q, margin)
            assert checking.in_collision(scene, q, margin=margin) == expected
            assert checking.in_collision(scene, q, margin=margin, stop_at_first=False) == expected
            answers.append(expected)
    assert 0 < sum(answers) < len(answers)  # both outcomes are exercised
    assert raw_collision(scene, Q_SELF) and checking.in_collision(scene, Q_SELF)


def test_known_self_collision(panda: robokit.Robot) -> None:
    assert checking.in_collision(panda, Q_SELF) and not checking.in_collision(panda, panda.q0)
    found = checking.collisions(panda, Q_SELF)
    assert {r.links for r in found} == {("panda_link5", "panda_rightfinger")}
    assert [r.pair for r in found] == [40, 41, 42, 43]
    for r in found:
        assert r.in_collision and r.distance < 0 and r.penetration == -r.distance
        assert r.points.shape == (2, 3) and np.isclose(np.linalg.norm(r.normal), 1.0)
        assert r.geometries == tuple(panda.collision_model.geometryObjects[i].name for i in r.geometry_ids)
    assert checking.collisions(panda, panda.q0) == []


def test_margin_semantics(panda: robokit.Robot) -> None:
    """A pair at distance d collides with a margin above d, not below (Coal's security margin)."""
    robot = fresh(panda)
    closest = checking.distance_to_collision(robot, robot.q0)
    d = closest.distance
    assert 0.01 < d < 1.0
    assert not checking.in_collision(robot, robot.q0, margin=d - 1e-4)
    assert checking.in_collision(robot, robot.q0, margin=d + 1e-4)
    hit = checking.collisions(robot, robot.q0, margin=d + 1e-4)
    assert closest.pair in [r.pair for r in hit]
    assert all(d - 1e-9 <= r.distance < d + 1e-4 for r in hit)  # exactly the pairs closer than the margin
    assert not checking.in_collision(robot, robot.q0)  # margin back to 0
    assert all(r.security_margin == 0.0 for r in robot.collision_data.collisionRequests)
    # two obstacles overlapping on the same joint (the world and the fixed base): never paired
    obstacles.add_obstacle(robot, "slab", coal.Box(0.2, 0.2, 0.02), translation(2.0, 0, 0.01))
    obstacles.add_obstacle(
        robot, "ball", coal.Sphere(0.1), translation(2.0, 0, 0.05), link="panda_link0", with_obstacles=True
    )
    assert checking.distance_to_collision(robot, robot.q0).distance > 0.01
    assert not checking.in_collision(robot, robot.q0)
    # a ball on link1 above the slab, at a known distance
    robot2 = fresh(panda)
    obstacles.add_obstacle(robot2, "slab", coal.Box(0.2, 0.2, 0.02), translation(2.0, 0, 0.01))
    obstacles.add_obstacle(
        robot2, "ball", coal.Sphere(0.1), translation(2.0, 0, 0.17), link="panda_link1", with_obstacles=True
    )
    q = robot2.q0.copy()
    q[0] = 0.0  # link1 turns about z through the origin: the ball stays at (2, 0, 0.17 + 0.333)
    gap = checking.distances(robot2, q)
    ball_slab = [r for r in gap if set(r.geometries) == {"slab", "ball"}]
    assert len(ball_slab) == 1 and np.isclose(ball_slab[0].distance, 0.17 + 0.333 - 0.1 - 0.02)
    d = ball_slab[0].distance
    pairs.set_collision_pairs(robot2, [("slab", "ball")])  # the robot's own pairs are closer than d
    assert not checking.in_collision(robot2, q, margin=d - 1e-6)
    assert checking.in_collision(robot2, q, margin=d + 1e-6)


def test_margin_survives_data_rebuild(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    d = checking.distance_to_collision(robot, robot.q0).distance
    assert checking.in_collision(robot, robot.q0, margin=d + 1e-3)
    old = robot.collision_data
    assert old in checking._MARGINS
    obstacles.add_obstacle(robot, "far", coal.Sphere(0.1), translation(5, 5, 5))  # new collision_data
    del old
    assert robot.collision_data not in checking._MARGINS
    assert not checking.in_collision(robot, robot.q0)
    assert checking.in_collision(robot, robot.q0, margin=d + 1e-3)


# -- distances --------------------------------------------------------------------------------------------


def test_distances_match_pinocchio(scene: robokit.Robot, rng: np.random.Generator) -> None:
    hull_scene = convex.convex_hulls(scene)  # fast and convex: witness points are exact
    for robot in (scene, hull_scene):
        for _ in range(5):
            q = robot.random_configuration(rng)
            cdata = robot.collision_model.createData()
            k = pin.computeDistances(robot.model, robot.model.createData(), robot.collision_model, cdata, q)
            all_pairs = checking.distances(robot, q)
            closest = checking.distance_to_collision(robot, q)
            assert len(all_pairs) == len(robot.collision_model.collisionPairs)
            assert closest.pair == k == min(all_pairs, key=lambda r: r.distance).pair
            assert np.isclose(closest.distance, min(r.distance for r in all_pairs), rtol=1e-12, atol=1e-15)
            assert np.isclose(closest.distance, cdata.distanceResults[k].min_distance)
            for r in all_pairs:
                assert r.in_collision == (r.distance <= 0)
                assert np.isclose(r.distance, cdata.distanceResults[r.pair].min_distance)
            if robot is hull_scene:
                for r in all_pairs:
                    gap = np.linalg.norm(r.points[1] - r.points[0])
                    assert np.isclose(gap, abs(r.distance), atol=1e-5)
                    if r.distance > 1e-5:
                        assert np.allclose(r.points[1] - r.points[0], r.distance * r.normal, atol=1e-5)


def test_robot_without_pairs() -> None:
    robot = cached_robot("planar_double_pendulum")
    assert len(robot.collision_model.collisionPairs) == 0
    q = robot.q0
    assert not checking.in_collision(robot, q) and not checking.in_collision(robot, q, margin=0.5)
    assert checking.collisions(robot, q) == [] and checking.distances(robot, q) == []
    result = checking.distance_to_collision(robot, q)
    assert result is checking.NO_PAIR and result.distance == np.inf and result.pair == -1


# -- obstacles --------------------------------------------------------------------------------------------


def test_world_obstacle_around_the_hand(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    hand = world_placement(robot, "panda_hand", robot.q0)
    gid = obstacles.add_obstacle(robot, "ball", coal.Sphere(0.05), pin.SE3(np.eye(3), hand.translation))
    assert gid == 17 and robot.obstacle_names == ["ball"]
    assert len(robot.collision_model.collisionPairs) == 44 + 16  # every geometry but the base (joint 0)
    assert robot.visual_model.existGeometryName("ball")
    assert checking.in_collision(robot, robot.q0)
    hit_links = {r.links for r in checking.collisions(robot, robot.q0)}
    assert ("panda_hand", "universe") in hit_links or ("universe", "panda_hand") in hit_links
    obstacles.set_obstacle_placement(robot, "ball", translation(1.5, 0, 0.5))
    assert not checking.in_collision(robot, robot.q0)
    assert np.allclose(obstacles.obstacle_placement(robot, "ball").translation, [1.5, 0, 0.5])
    obstacles.remove_obstacle(robot, "ball")
    assert robot.obstacle_names == [] and pairs.pair_names(robot) == pairs.pair_names(panda)
    assert not robot.visual_model.existGeometryName("ball")


def test_obstacle_fixed_to_a_link(panda: robokit.Robot) -> None:
    """A box carried by the hand, placed (in the hand frame) across the base: it hits the base.

    (Meshes are surfaces: a box wholly inside the base mesh would not touch a triangle; this one is larger
    than the base.)"""
    robot = fresh(panda)
    q = robot.q0
    hand = world_placement(robot, "panda_hand", q)
    at_base = hand.actInv(translation(0, 0, 0.05))  # hand^-1 · (world pose at the base)
    obstacles.add_obstacle(robot, "carried", coal.Box(0.3, 0.3, 0.05), at_base, link="panda_hand")
    assert len(robot.collision_model.collisionPairs) == 44 + 15  # not link7 nor the hand (same joint 7)
    gid = robot.collision_model.getGeometryId("carried")
    assert robot.collision_model.geometryObjects[gid].parentJoint == robot.joint_id("panda_joint7")
    cdata = robot.collision_model.createData()
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), robot.collision_model, cdata, q)
    assert np.allclose(cdata.oMg[gid].translation, [0, 0, 0.05], atol=1e-12)
    assert np.allclose(obstacles.obstacle_placement(robot, "carried").homogeneous, at_base.homogeneous)
    hits = checking.collisions(robot, q)
    assert {r.links for r in hits} == {("panda_link0", "panda_hand")}
    q_moved = q.copy()
    q_moved[3] += 0.5  # the elbow moves the hand, and the box with it, away from the base
    assert not checking.in_collision(robot, q_moved)
    # carried object against a world obstacle: paired only when asked
    obstacles.remove_obstacle(robot, "carried")
    tool = pin.SE3(np.eye(3), np.array([0, 0, 0.3]))  # 0.3 m in front of the hand
    tool_world = hand * tool
    obstacles.add_obstacle(
        robot, "table", coal.Box(0.1, 0.1, 0.1), pin.SE3(np.eye(3), tool_world.translation)
    )
    obstacles.add_obstacle(robot, "probe", coal.Sphere(0.02), tool, link="panda_hand")
    assert not checking.in_collision(robot, q)
    obstacles.remove_obstacle(robot, "probe")
    obstacles.add_obstacle(robot, "probe", coal.Sphere(0.02), tool, link="panda_hand", with_obstacles=True)
    assert {r.geometries for r in checking.collisions(robot, q)} == {("table", "probe")}


def test_obstacle_errors_change_nothing(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    obstacles.add_obstacle(robot, "box", coal.Box(0.1, 0.1, 0.1), translation(1, 0, 0))

    def state() -> tuple:
        return (
            robot.collision_model.ngeoms,
            robot.visual_model.ngeoms,
            tuple(pairs.pair_names(robot)),
            tuple(robot.obstacle_names),
        )

    before = state()
    sphere = coal.Sphere(0.1)
    bad_rotation = np.eye(4)
    bad_rotation[0, 0] = 2.0
    cases = [
        (InvalidArgument, dict(name="box")),  # duplicate obstacle
        (InvalidArgument, dict(name="panda_hand_0")),  # a robot geometry's name
        (InvalidArgument, dict(name="")),
        (InvalidArgument, dict(shape=np.ones(3))),
        (FrameNotFound, dict(link="panda_hnd")),
        (NotARotation, dict(placement=bad_rotation)),
        (DimensionError, dict(placement=np.eye(3))),
        (InvalidArgument, dict(color=(1, 0, 0, 2))),
        (DimensionError, dict(color=(1, 0, 0))),
        (InvalidArgument, dict(with_obstacles=1)),
    ]
    for error, change in cases:
        kwargs = dict(name="new", shape=sphere, placement=translation(0, 1, 0)) | change
        name, shape, placement = kwargs.pop("name"), kwargs.pop("shape"), kwargs.pop("placement")
        with pytest.raises(error):
            obstacles.add_obstacle(robot, name, shape, placement, **kwargs)
        assert state() == before
    with pytest.raises(GeometryNotFound, match="box"):
        obstacles.remove_obstacle(robot, "bx")
    with pytest.raises(GeometryNotFound):
        obstacles.remove_obstacle(robot, "panda_hand_0")  # robot geometries are not obstacles
    with pytest.raises(GeometryNotFound):
        obstacles.set_obstacle_placement(robot, "nope", translation(0, 0, 0))
    assert state() == before


def test_checking_input_errors(panda: robokit.Robot) -> None:
    q = panda.q0
    for fn in (
        checking.in_collision,
        checking.collisions,
        checking.distances,
        checking.distance_to_collision,
    ):
        with pytest.raises(DimensionError):
            fn(panda, q[:-1])
        with pytest.raises(NonFiniteInput):
            fn(panda, np.where(np.arange(panda.nq) == 2, np.nan, q))
        with pytest.raises(InvalidConfiguration):
            fn(panda, ["a"] * panda.nq)
        with pytest.raises(InvalidArgument):
            fn(panda.model, q)
    for bad, error in (
        (-0.01, InvalidArgument),
        (np.nan, NonFiniteInput),
        ("0.1", InvalidArgument),
        (True, InvalidArgument),
    ):
        with pytest.raises(error):
            checking.in_collision(panda, q, margin=bad)
        with pytest.raises(error):
            checking.collisions(panda, q, margin=bad)
    cube = cached_robot("free_cube")
    with pytest.raises(InvalidConfiguration, match="normalised"):
        checking.in_collision(cube, np.array([0, 0, 0, 0, 0, 0, 2.0]))


# -- convex hulls -----------------------------------------------------------------------------------------


def test_convex_hulls_are_conservative(panda: robokit.Robot, rng: np.random.Generator) -> None:
    hulls = convex.convex_hulls(panda)
    assert hulls.model is panda.model and hulls is not panda
    assert pairs.pair_names(hulls) == pairs.pair_names(panda)
    for mesh_go, hull_go in zip(
        panda.collision_model.geometryObjects, hulls.collision_model.geometryObjects, strict=True
    ):
        assert mesh_go.name == hull_go.name and mesh_go.parentJoint == hull_go.parentJoint
        if isinstance(mesh_go.geometry, coal.BVHModelBase):
            assert isinstance(hull_go.geometry, coal.ConvexBase)
        else:
            assert type(hull_go.geometry) is type(mesh_go.geometry)
    assert all(  # the original is untouched
        isinstance(go.geometry, (coal.BVHModelBase, coal.Box)) for go in panda.collision_model.geometryObjects
    )
    mesh_hits = 0
    for _ in range(300):
        q = panda.random_configuration(rng)
        mesh, hull = checking.in_collision(panda, q), checking.in_collision(hulls, q)
        assert hull or not mesh  # hull-free ⇒ mesh-free; mesh collision ⇒ hull collision
        mesh_hits += mesh
    assert mesh_hits > 0
    q = Q_SELF
    assert checking.in_collision(hulls, q)
    for m, h in zip(checking.distances(panda, panda.q0), checking.distances(hulls, panda.q0), strict=True):
        assert h.distance <= m.distance + 1e-6  # d(conv A, conv B) ≤ d(A, B)


def test_convex_hulls_keep_obstacles(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    link4 = panda.collision_model.geometryObjects[panda.collision_model.getGeometryId("panda_link4_0")]
    obstacles.add_obstacle(robot, "mesh_obstacle", link4.geometry, translation(1, 0, 0))
    obstacles.add_obstacle(robot, "ball", coal.Sphere(0.1), translation(0, 1, 0))
    hulls = convex.convex_hulls(robot)
    cm = hulls.collision_model
    assert hulls.obstacle_names == ["mesh_obstacle", "ball"]
    assert isinstance(cm.geometryObjects[cm.getGeometryId("mesh_obstacle")].geometry, coal.BVHModelBase)
    both = convex.convex_hulls(robot, obstacles=True).collision_model
    assert isinstance(both.geometryObjects[both.getGeometryId("mesh_obstacle")].geometry, coal.ConvexBase)
    obstacles.add_obstacle(hulls, "only_in_hulls", coal.Sphere(0.1), translation(0, -1, 0))
    assert not robot.collision_model.existGeometryName("only_in_hulls")
    assert not robot.visual_model.existGeometryName("only_in_hulls")


def test_distances_normals_are_unit_and_join_the_witness_points(rng) -> None:
    """p₂ − p₁ = d·n for every pair apart, mesh–mesh pairs included (Coal 3.0.3 leaves their normal unset)."""
    panda = cached_robot("panda")
    for _ in range(5):
        for pair in checking.distances(panda, panda.random_configuration(rng)):
            if pair.distance > 1e-9:
                np.testing.assert_allclose(np.linalg.norm(pair.normal), 1.0, atol=1e-12)
                np.testing.assert_allclose(
                    pair.points[1] - pair.points[0], pair.distance * pair.normal, atol=1e-9
                )
