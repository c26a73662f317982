"""Robot-level collision checking (§6.2 C_obs, §7): pairs, obstacles, in_collision, distances, convex hulls.

Ground truth is Pinocchio itself, called raw on a separate GeometryData (so the margins robokit writes cannot
leak into the reference), on seeded random Panda configurations.
"""

from __future__ import annotations

import gc
import itertools

import coal
import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit.collision import checking, convex, obstacles, pairs, shapes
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
    assert not obstacles.obstacle_names(robot)  # a copy's obstacles would count as robot geometries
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


def test_the_obstacle_registry_lives_with_chapter_7(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    assert not hasattr(robot, "obstacle_names") and not hasattr(robot, "obstacles_with_obstacles")
    assert (
        obstacles.obstacle_names(robot) == [] and robokit.collision.obstacle_names is obstacles.obstacle_names
    )
    obstacles.add_obstacle(robot, "table", coal.Box(0.5, 1.0, 0.05), translation(0.6, 0, 0.2))
    obstacles.add_obstacle(
        robot, "cup", coal.Sphere(0.03), translation(0, 0, 0.1), link="panda_hand", with_obstacles=True
    )
    names = obstacles.obstacle_names(robot)
    assert names == ["table", "cup"]
    names.append("not an obstacle")  # a new list each time: the registry is not changed through it
    assert obstacles.obstacle_names(robot) == ["table", "cup"]
    assert obstacles.obstacle_names(robot, with_obstacles=True) == ["cup"]
    assert obstacles.obstacle_names(robot, with_obstacles=False) == ["table"]
    with pytest.raises(InvalidArgument, match="with_obstacles: expected a bool"):
        obstacles.obstacle_names(robot, with_obstacles=1)  # type: ignore[arg-type]
    assert obstacles.obstacle_names(fresh(panda)) == []  # another robot has its own registry
    # the registry holds its robots weakly: a robot that goes leaves no entry behind
    entries = len(obstacles._REGISTRY)
    del robot
    gc.collect()
    assert len(obstacles._REGISTRY) == entries - 1


def test_world_obstacle_around_the_hand(panda: robokit.Robot) -> None:
    robot = fresh(panda)
    hand = world_placement(robot, "panda_hand", robot.q0)
    gid = obstacles.add_obstacle(robot, "ball", coal.Sphere(0.05), pin.SE3(np.eye(3), hand.translation))
    assert gid == 17 and obstacles.obstacle_names(robot) == ["ball"]
    assert len(robot.collision_model.collisionPairs) == 44 + 16  # every geometry but the base (joint 0)
    assert robot.visual_model.existGeometryName("ball")
    assert checking.in_collision(robot, robot.q0)
    hit_links = {r.links for r in checking.collisions(robot, robot.q0)}
    assert ("panda_hand", "universe") in hit_links or ("universe", "panda_hand") in hit_links
    obstacles.set_obstacle_placement(robot, "ball", translation(1.5, 0, 0.5))
    assert not checking.in_collision(robot, robot.q0)
    assert np.allclose(obstacles.obstacle_placement(robot, "ball").translation, [1.5, 0, 0.5])
    obstacles.remove_obstacle(robot, "ball")
    assert obstacles.obstacle_names(robot) == [] and pairs.pair_names(robot) == pairs.pair_names(panda)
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
            tuple(obstacles.obstacle_names(robot)),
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
        (InvalidArgument, dict(with_obstacles="no")),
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


#: Five obstacles for the pairing rule: (shape, placement, keywords of add_obstacle).
PAIRING_SCENE = {
    "a": (coal.Sphere(0.1), translation(0.5, 0, 0.5), {}),  # world
    "b": (coal.Sphere(0.1), translation(-0.5, 0, 0.5), {}),  # world
    "tool": (
        coal.Box(0.05, 0.05, 0.1),
        translation(0, 0, 0.1),
        {"link": "panda_hand", "with_obstacles": True},
    ),
    "held": (coal.Sphere(0.03), translation(0, 0.1, 0), {"link": "panda_link3"}),  # joint 3, not asking
    "fixture": (coal.Sphere(0.05), translation(0.3, 0.3, 0), {"link": "panda_link0", "with_obstacles": True}),
}
#: The obstacle–obstacle pairs of that scene: an obstacle asking for them meets every obstacle on another
#: joint; "fixture" is on the base (joint 0, like the world obstacles a and b), so it does not meet them.
PAIRING_EXPECTED = {
    frozenset(p)
    for p in [("tool", "a"), ("tool", "b"), ("tool", "held"), ("tool", "fixture"), ("fixture", "held")]
}


def installed(robot: robokit.Robot) -> list[tuple[int, int]]:
    return sorted((p.first, p.second) for p in robot.collision_model.collisionPairs)


@pytest.mark.parametrize(
    "order",
    [o for k, o in enumerate(itertools.permutations(PAIRING_SCENE)) if k % 7 == 0],  # 18 of the 120 orders
)
def test_obstacle_pairing_does_not_depend_on_the_order(panda: robokit.Robot, order: tuple[str, ...]) -> None:
    robot = fresh(panda)
    for name in order:
        shape, placement, keywords = PAIRING_SCENE[name]
        obstacles.add_obstacle(robot, name, shape, placement, **keywords)
    assert set(obstacles.obstacle_names(robot, with_obstacles=True)) == {"tool", "fixture"}
    names = {frozenset(p) for p in pairs.pair_names(robot)}
    between = {p for p in names if p <= set(PAIRING_SCENE)}
    assert between == PAIRING_EXPECTED
    # each obstacle meets every robot geometry on another joint: 16 for world/base ones, 15 for tool (joint 7
    # carries link7 and the hand), 16 for held (link3 is alone on joint 3)
    robot_names = {go.name for go in panda.collision_model.geometryObjects}
    for name, count in {"a": 16, "b": 16, "fixture": 16, "tool": 15, "held": 16}.items():
        assert sum(name in p and len(p & robot_names) == 1 for p in names) == count
    # environment_pairs reproduces what add_obstacle installed, and the self pairs are untouched
    self_pairs = pairs.self_collision_pairs(robot)
    assert sorted(set(self_pairs) | set(pairs.environment_pairs(robot))) == installed(robot)
    assert not set(self_pairs) & set(pairs.environment_pairs(robot))
    assert pairs.pair_names(robot, self_pairs) == pairs.pair_names(panda)
    # removing one keeps the rule for the others (indices are renumbered)
    obstacles.remove_obstacle(robot, "tool")
    assert obstacles.obstacle_names(robot, with_obstacles=True) == ["fixture"]
    assert sorted(set(pairs.self_collision_pairs(robot)) | set(pairs.environment_pairs(robot))) == installed(
        robot
    )
    assert {p for p in map(frozenset, pairs.pair_names(robot)) if p <= set(PAIRING_SCENE)} == {
        frozenset(("fixture", "held"))
    }


def test_obstacle_pairing_reviewer_case(panda: robokit.Robot) -> None:
    """A tool on the hand asking for obstacles meets the world obstacles added before and after it."""
    robot = fresh(panda)
    obstacles.add_obstacle(robot, "a", coal.Sphere(0.1), translation(0.5, 0, 0.5))
    obstacles.add_obstacle(
        robot, "tool", coal.Box(0.05, 0.05, 0.1), pin.SE3.Identity(), link="panda_hand", with_obstacles=True
    )
    obstacles.add_obstacle(robot, "b", coal.Sphere(0.1), translation(-0.5, 0, 0.5))
    names = {frozenset(p) for p in pairs.pair_names(robot)}
    assert {frozenset(("tool", "a")), frozenset(("tool", "b"))} <= names and frozenset(
        ("a", "b")
    ) not in names
    environment = pairs.environment_pairs(robot)
    assert sorted(set(pairs.self_collision_pairs(robot)) | set(environment)) == installed(robot)
    assert len(environment) == 16 + 16 + 15 + 2
    # a world obstacle asking for obstacles still never meets another world obstacle
    obstacles.add_obstacle(robot, "c", coal.Sphere(0.1), translation(0, 0.5, 0.5), with_obstacles=True)
    names = {frozenset(p) for p in pairs.pair_names(robot)}
    assert frozenset(("c", "tool")) in names and not {frozenset(("c", "a")), frozenset(("c", "b"))} & names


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
        with pytest.raises(InvalidArgument, match="real numbers"):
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
    for bad in ("no", "", 0, 1, None, np.array([True])):  # not coerced with bool(): "no" is not True
        with pytest.raises(InvalidArgument, match="stop_at_first"):
            checking.in_collision(panda, Q_SELF, stop_at_first=bad)
    for flag in (np.bool_(True), np.bool_(False), True, False):  # numpy booleans are booleans
        assert checking.in_collision(panda, Q_SELF, stop_at_first=flag)
        assert not checking.in_collision(panda, q, stop_at_first=flag)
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
    obstacles.add_obstacle(
        robot, "tool", coal.Sphere(0.02), translation(0, 0, 0.1), link="panda_hand", with_obstacles=True
    )
    hulls = convex.convex_hulls(robot)
    cm = hulls.collision_model
    assert obstacles.obstacle_names(hulls) == ["mesh_obstacle", "ball", "tool"]
    assert obstacles.obstacle_names(hulls, with_obstacles=True) == ["tool"]
    assert obstacles.obstacle_names(hulls, with_obstacles=False) == ["mesh_obstacle", "ball"]
    assert pairs.pair_names(hulls) == pairs.pair_names(robot)
    assert pairs.environment_pairs(hulls) == pairs.environment_pairs(robot)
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


# -- penetration depths: meshes flag collisions, hulls measure them --------------------------------------

FLOOR_NORMAL, FLOOR_OFFSET = np.array([0.0, 0.0, 1.0]), 0.0  # the half-space n·x ≤ d


@pytest.fixture(scope="module")
def talos_on_floor(talos: robokit.Robot) -> tuple[robokit.Robot, robokit.Robot]:
    """Talos with a floor half-space z ≤ 0 (meshes), and its convex-hull robot."""
    robot = fresh(talos)
    obstacles.add_obstacle(robot, "floor", coal.Halfspace(FLOOR_NORMAL, FLOOR_OFFSET), pin.SE3.Identity())
    return robot, convex.convex_hulls(robot)


def geometry_placement(robot: robokit.Robot, gid: int, q: np.ndarray) -> pin.SE3:
    cdata = robot.collision_model.createData()
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), robot.collision_model, cdata, q)
    return cdata.oMg[gid]


def floor_pair(results: list[checking.PairResult], geometry: str) -> checking.PairResult:
    (found,) = [r for r in results if set(r.geometries) == {geometry, "floor"}]
    return found


@pytest.mark.parametrize("sink", [0.01, 0.05])
def test_hull_depths_are_exact_mesh_distances_only_flag(
    talos_on_floor: tuple[robokit.Robot, robokit.Robot], sink: float
) -> None:
    """The documented behaviour of checking.py: a sunk foot's hull depth against a half-space is exact,
    min over the hull vertices of n·x − d; the mesh pair is flagged (negative) but is no depth measure."""
    robot, hulls = talos_on_floor
    foot = "leg_left_6_link_0"
    gid = robot.collision_model.getGeometryId(foot)
    mesh = robot.collision_model.geometryObjects[gid].geometry
    hull = hulls.collision_model.geometryObjects[gid].geometry
    assert isinstance(mesh, coal.BVHModelBase) and isinstance(hull, coal.ConvexBase)
    q = robot.q0.copy()
    q[2] -= sink  # the free-flyer base goes down: both feet sink
    M = geometry_placement(hulls, gid, q)
    exact = float(np.min(shapes.vertices(hull) @ M.rotation.T @ FLOOR_NORMAL + M.translation @ FLOOR_NORMAL))
    exact -= FLOOR_OFFSET
    # the solid's depth into a half-space is reached at a vertex, and the hull keeps the extreme vertices
    solid = np.min(shapes.vertices(mesh) @ M.rotation.T @ FLOOR_NORMAL + M.translation @ FLOOR_NORMAL)
    assert exact == pytest.approx(solid - FLOOR_OFFSET, abs=1e-12) and exact < -sink + 0.001
    hull_pair = floor_pair(checking.distances(hulls, q), foot)
    assert hull_pair.distance == pytest.approx(exact, abs=1e-6)
    assert hull_pair.penetration == pytest.approx(-exact, abs=1e-6) and hull_pair.in_collision
    assert floor_pair(checking.collisions(hulls, q), foot).penetration == pytest.approx(-exact, abs=1e-6)
    # the mesh pair: a negative distance (the collision is flagged), but only the penetration of one
    # triangle, so no deeper than the solid (Coal 3: -0.008 m at 1 cm, -0.034 m at 5 cm)
    mesh_pair = floor_pair(checking.distances(robot, q), foot)
    assert mesh_pair.in_collision and exact - 1e-9 <= mesh_pair.distance < 0.0
    assert checking.in_collision(robot, q) and checking.in_collision(hulls, q)


@pytest.mark.parametrize("link", ["leg_right_3_link_0", "arm_right_1_link_0"])
def test_convex_hulls_are_not_mirrored(
    talos_on_floor: tuple[robokit.Robot, robokit.Robot], link: str
) -> None:
    """Talos' right-side meshes have meshScale (1, −1, 1), already applied to the BVH vertices: the hull
    objects get scale 1 and no mesh file, so what the viewer draws (placement · diag(scale) · v) lies where
    the mesh is in its parent joint's frame."""
    robot, hulls = talos_on_floor
    gid = robot.collision_model.getGeometryId(link)
    mesh_go, hull_go = robot.collision_model.geometryObjects[gid], hulls.collision_model.geometryObjects[gid]
    assert np.allclose(mesh_go.meshScale, [1.0, -1.0, 1.0])  # the file's mirror, already in Coal's vertices:
    in_file = shapes.vertices(shapes.load_mesh(mesh_go.meshPath))
    assert np.array_equal(in_file * mesh_go.meshScale, shapes.vertices(mesh_go.geometry))
    assert np.array_equal(hull_go.meshScale, np.ones(3)) and hull_go.meshPath == ""
    assert hull_go.parentJoint == mesh_go.parentJoint and hull_go.parentFrame == mesh_go.parentFrame
    assert np.allclose(hull_go.placement.homogeneous, mesh_go.placement.homogeneous)

    def drawn(go: pin.GeometryObject, scale: np.ndarray) -> np.ndarray:  # vertices in the joint frame
        return (shapes.vertices(go.geometry) * scale) @ go.placement.rotation.T + go.placement.translation

    checked = drawn(mesh_go, np.ones(3))  # the mesh as Coal checks it
    lo, hi = checked.min(axis=0), checked.max(axis=0)
    shown = drawn(hull_go, hull_go.meshScale)
    assert np.all(shown >= lo - 1e-12) and np.all(shown <= hi + 1e-12)
    # the hull keeps the mesh's extreme vertices: same bounds
    assert np.allclose(shown.min(axis=0), lo) and np.allclose(shown.max(axis=0), hi)
    mirrored = drawn(hull_go, mesh_go.meshScale)  # what keeping the mesh's scale would have drawn
    assert not (np.all(mirrored >= lo - 1e-3) and np.all(mirrored <= hi + 1e-3))


@pytest.mark.xfail(strict=True, reason="Coal 3.0.3: the distance of a triangle mesh to a coal.Plane is wrong")
def test_mesh_plane_distances_agree_with_the_collision_test() -> None:
    """Pins the Coal bug documented in robokit.collision.checking: for a link mesh that crosses a plane,
    computeCollisions says collision while the distance is positive."""
    robot = robokit.load("panda")
    plane_id = obstacles.add_obstacle(
        robot, "sheet", coal.Plane(np.array([0.0, 0.0, 1.0]), 0.3), pin.SE3.Identity()
    )
    rng = np.random.default_rng(4)
    for _ in range(60):
        q = robot.random_configuration(rng)
        for pair in checking.collisions(robot, q):
            if plane_id in pair.geometry_ids:
                other = next(i for i in pair.geometry_ids if i != plane_id)
                if isinstance(robot.collision_model.geometryObjects[other].geometry, coal.BVHModelBase):
                    distance = checking.distances(robot, q)[pair.pair].distance
                    assert distance <= 0.0, (pair.geometries, distance)


def test_crossing_meshes_have_distance_zero_and_no_normal(rng: np.random.Generator) -> None:
    """As documented: two crossing mesh surfaces get distance 0 and a NaN normal (not a negative depth)."""
    panda = cached_robot("panda")
    seen = 0
    for _ in range(300):
        for pair in checking.collisions(panda, panda.random_configuration(rng)):
            shapes_ = [panda.collision_model.geometryObjects[i].geometry for i in pair.geometry_ids]
            if all(isinstance(s, coal.BVHModelBase) for s in shapes_):
                assert pair.distance == 0.0 and np.isnan(pair.normal).all() and pair.penetration == 0.0
                seen += 1
    assert seen > 0


@pytest.mark.parametrize("name", ["ur5", "talos", "solo12"])
def test_convex_hulls_are_conservative_on_other_robots(name: str) -> None:
    """Hull-free ⇒ mesh-free on other robots too (Talos' right side has mirrored meshes)."""
    robot = cached_robot(name)
    hulls = convex.convex_hulls(robot)
    rng = np.random.default_rng(17)
    mesh_hits = 0
    for _ in range(60):
        q = robot.random_configuration(rng)
        mesh = checking.in_collision(robot, q)
        assert checking.in_collision(hulls, q) or not mesh
        mesh_hits += mesh
    assert mesh_hits > 0  # the sample does test the implication
