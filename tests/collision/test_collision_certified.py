"""Certified segment checks (robokit.collision.certified): the motion bounds hold, a certified-free segment is
free at a very fine raw re-check, a thin obstacle a coarse sampled check misses is caught, bad inputs raise."""

from __future__ import annotations

import functools
import math

import coal
import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import collision
from robokit.collision import shapes
from robokit.collision.certified import _engine
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput, UnsupportedJoint
from tests.conftest import every_joint_kind

I3 = np.eye(3)


def _se3(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(I3, np.array([x, y, z]))


@functools.cache
def panda_scene() -> robokit.Robot:
    """robokit.load("panda") (9 DoF: the fingers are prismatic) among pyroboplan's five obstacles."""
    robot = robokit.load("panda")
    collision.add_obstacle(robot, "ground", shapes.box(2.0, 2.0, 0.3), _se3(0.0, 0.0, -0.151))
    collision.add_obstacle(robot, "sphere1", shapes.sphere(0.2), _se3(0.0, 0.1, 1.1))
    collision.add_obstacle(robot, "sphere2", shapes.sphere(0.25), _se3(0.5, 0.5, 0.5))
    collision.add_obstacle(robot, "box1", shapes.box(0.25, 0.55, 0.55), _se3(-0.5, 0.5, 0.7))
    collision.add_obstacle(robot, "box2", shapes.box(0.33, 0.33, 0.33), _se3(-0.5, -0.5, 0.75))
    return robot


def free_configurations(robot: robokit.Robot, n: int, rng: np.random.Generator) -> np.ndarray:
    m = robot.model
    out = []
    while len(out) < n:
        q = rng.uniform(m.lowerPositionLimit, m.upperPositionLimit)
        if not collision.in_collision(robot, q):
            out.append(q)
    return np.array(out)


def toward(robot: robokit.Robot, q1: np.ndarray, q2: np.ndarray, step: float) -> np.ndarray:
    """The point of the geodesic q1 → q2 at distance ``step`` (q2 when closer)."""
    delta = pin.difference(robot.model, q1, q2)
    return pin.integrate(robot.model, q1, delta * min(1.0, step / float(np.linalg.norm(delta))))


def geometry_points(go: pin.GeometryObject, rng: np.random.Generator) -> np.ndarray:
    """Points of the geometry in its own frame: vertices, or points on a sphere's surface."""
    g = go.geometry
    if isinstance(g, coal.Sphere):
        u = rng.normal(size=(64, 3))
        pts = u / np.linalg.norm(u, axis=1, keepdims=True) * g.radius
    else:
        pts = shapes.vertices(g)
    return pts


def chain_robot(joints: list[pin.JointModel], rng: np.random.Generator) -> robokit.Robot:
    """A serial chain of the given joints (random placements), each carrying a box or a convex polytope
    (every second joint) or a sphere, and a world box obstacle; bounded limits on every coordinate."""
    model = pin.Model()
    cmodel = pin.GeometryModel()
    parent = 0
    for n, jm in enumerate(joints):
        R = pin.exp3(rng.normal(size=3))
        placement = pin.SE3(R, rng.uniform(-0.3, 0.3, 3)) if n else pin.SE3.Identity()
        parent = model.addJoint(parent, jm, placement, f"j{n}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
        kind = n % 3
        shape = (
            shapes.box(*rng.uniform(0.05, 0.2, 3))
            if kind == 0
            else shapes.convex_hull(rng.normal(size=(20, 3)) * 0.08)
            if kind == 1
            else shapes.sphere(0.07)
        )
        gplace = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.2, 0.2, 3))
        cmodel.addGeometryObject(pin.GeometryObject(f"g{n}", parent, gplace, shape))
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    lo[~np.isfinite(lo) | (lo < -10)] = -1.0
    hi[~np.isfinite(hi) | (hi > 10)] = 1.0
    model.lowerPositionLimit, model.upperPositionLimit = lo, hi
    robot = robokit.Robot(model, cmodel, cmodel.copy(), name="chain")
    collision.add_obstacle(robot, "wall", shapes.box(0.2, 2.0, 2.0), _se3(3.0, 0.0, 0.0))
    pairs = collision.self_collision_pairs(robot, srdf=False, exclude_adjacent=False)
    collision.set_collision_pairs(robot, pairs + collision.environment_pairs(robot))
    return robot


def random_q(robot: robokit.Robot, rng: np.random.Generator) -> np.ndarray:
    m = robot.model
    return pin.randomConfiguration(m, m.lowerPositionLimit, m.upperPositionLimit)


def assert_bounds_hold(
    robot: robokit.Robot, rng: np.random.Generator, segments: int, steps: int = 200
) -> None:
    """Along random segments: every point's arc length ≤ B_g, every pair's distance changes by ≤ B_pair Δt."""
    model, data = robot.model, robot.model.createData()
    cmodel = robot.collision_model
    mb = collision.motion_bounds(robot)
    dmodel = collision.convex_hulls(robot).collision_model  # the pair distances on the hulls (fast)
    gdata = dmodel.createData()
    points = [geometry_points(go, rng) for go in cmodel.geometryObjects]
    ts = np.linspace(0.0, 1.0, steps + 1)
    for _ in range(segments):
        q1, q2 = random_q(robot, rng), random_q(robot, rng)
        Bg = mb.geometry_bounds(
            q1, q2, adaptive=True
        )  # the tighter of the two (the static one is checked too)
        Bp = mb.pair_bounds(q1, q2, adaptive=True)
        assert np.all(Bg <= mb.geometry_bounds(q1, q2) + 1e-12)
        assert np.all(Bp <= mb.pair_bounds(q1, q2) + 1e-12)
        X = []
        D = []
        for t in ts:
            q = pin.interpolate(model, q1, q2, t)
            pin.updateGeometryPlacements(model, data, dmodel, gdata, q)
            placed = [gdata.oMg[g] for g in range(cmodel.ngeoms)]
            X.append(
                [
                    points[g] @ np.asarray(M.rotation).T + np.asarray(M.translation)
                    for g, M in enumerate(placed)
                ]
            )
            D.append(
                [
                    pin.computeDistance(cmodel, gdata, k).min_distance
                    for k in range(len(cmodel.collisionPairs))
                ]
            )
        for g in range(cmodel.ngeoms):
            path = np.array([X[i][g] for i in range(len(ts))])  # (steps+1, npts, 3)
            arc = np.linalg.norm(np.diff(path, axis=0), axis=2).sum(axis=0)
            assert arc.max() <= Bg[g] * (1 + 1e-9) + 1e-12, (mb.geometry_names[g], arc.max(), Bg[g])
        D = np.array(D)
        change = np.abs(np.diff(D, axis=0)).max(axis=0)
        assert np.all(change <= Bp / steps + 1e-6), (change - Bp / steps).max()


def test_motion_bounds_hold_on_the_panda() -> None:
    rng = np.random.default_rng(0)
    robot = panda_scene()
    assert_bounds_hold(robot, rng, segments=4, steps=100)


@pytest.mark.parametrize(
    "names",
    [
        ("JointModelFreeFlyer", "JointModelRZ", "JointModelPX", "JointModelRUBY"),
        (
            "JointModelPlanar",
            "JointModelRevoluteUnaligned",
            "JointModelPrismaticUnaligned",
            "JointModelSpherical",
        ),
        ("JointModelTranslation", "JointModelHZ", "JointModelUniversal", "JointModelSphericalZYX"),
        ("JointModelRX", "JointModelHelicalUnaligned", "JointModelRUBX", "JointModelPY", "JointModelRY"),
    ],
)
def test_motion_bounds_hold_on_every_joint_kind(names: tuple[str, ...]) -> None:
    rng = np.random.default_rng(len(names) + sum(map(len, names)))
    kinds = {jm.shortname(): jm for jm in every_joint_kind()}
    robot = chain_robot([kinds[n] for n in names], rng)
    assert_bounds_hold(robot, rng, segments=6, steps=150)


def test_self_pair_bounds_ignore_the_common_motion() -> None:
    robot = panda_scene()
    mb = collision.motion_bounds(robot)
    names = mb.geometry_names
    q1 = robot.q0.copy()
    q2 = q1.copy()
    q2[0] += 1.0  # joint 1 moves the whole arm rigidly: no self pair changes, every obstacle pair may
    Bp = mb.pair_bounds(q1, q2)
    joint = [go.parentJoint for go in robot.collision_model.geometryObjects]
    for k, (a, b) in enumerate(mb.pairs):
        if joint[a] == 0 or joint[b] == 0:  # an obstacle or the base against a moving link
            assert Bp[k] > 0.0, (names[a], names[b])
        else:
            assert Bp[k] == 0.0, (names[a], names[b])
    assert mb.radius.shape == (robot.collision_model.ngeoms,)
    assert not mb.pair_coefficients.flags.writeable


@functools.cache
def panda_segments() -> tuple[np.ndarray, ...]:
    robot = panda_scene()
    rng = np.random.default_rng(7)
    Q = free_configurations(robot, 80, rng)
    return tuple((Q[2 * i], toward(robot, Q[2 * i], Q[2 * i + 1], 1.0)) for i in range(40))  # type: ignore[misc]


def fine_collides(robot: robokit.Robot, q1: np.ndarray, q2: np.ndarray, n: int) -> np.ndarray:
    """pin.computeCollisions at t = k / n, k = 0..n: the colliding ts."""
    m, d = robot.model, robot.model.createData()
    cm = robot.collision_model
    cd = cm.createData()
    hits = []
    for k in range(n + 1):
        if pin.computeCollisions(m, d, cm, cd, pin.interpolate(m, q1, q2, k / n), True):
            hits.append(k / n)
    return np.array(hits)


def test_certified_free_segments_are_free_at_a_fine_raw_recheck() -> None:
    robot = panda_scene()
    free = colliding = 0
    for q1, q2 in panda_segments():
        res = collision.certified_segment(robot, q1, q2)
        if res.in_collision:
            colliding += 1
            continue
        free += 1
        assert res.clearance > 0.0 and res.t is None and res.pair is None and math.isnan(res.distance)
        assert res.reason == "free"
        assert fine_collides(robot, q1, q2, 1000).size == 0
    assert free >= 15 and colliding >= 5, (free, colliding)


def test_certified_collision_agrees_with_a_fine_recheck() -> None:
    robot = panda_scene()
    report = []
    for q1, q2 in panda_segments():
        res = collision.certified_segment(robot, q1, q2)
        if not res.in_collision:
            continue
        assert res.t is not None and res.q is not None and res.pair is not None and res.links is not None
        assert not res.q.flags.writeable
        if res.floor:
            report.append(res)
            continue
        assert res.reason == "collision" and res.distance <= 0.0
        assert collision.in_collision(robot, res.q)  # the colliding sample is one for Pinocchio too
        hits = fine_collides(robot, q1, q2, 1000)
        assert hits.size > 0
    assert len(report) <= 2  # floor verdicts (clearance within ~µm of contact) are rare on random segments


def one_joint_arm(wall_angle: float) -> robokit.Robot:
    """A revolute arm about z with a 1 cm sphere at 1 m, and a 2 mm radial plate at ``wall_angle``."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    model.addFrame(pin.Frame("link", j, 0, pin.SE3.Identity(), pin.FrameType.BODY))
    model.lowerPositionLimit, model.upperPositionLimit = np.array([-3.0]), np.array([3.0])
    cmodel = pin.GeometryModel()
    cmodel.addGeometryObject(pin.GeometryObject("tip", j, _se3(1.0, 0.0, 0.0), shapes.sphere(0.01)))
    robot = robokit.Robot(model, cmodel, cmodel.copy(), name="arm")
    c, s = math.cos(wall_angle), math.sin(wall_angle)
    plate = pin.SE3(pin.utils.rotate("z", wall_angle), np.array([c, s, 0.0]))
    collision.add_obstacle(robot, "plate", shapes.box(0.2, 0.002, 0.2), plate)
    return robot


def test_a_thin_plate_between_two_samples_is_caught() -> None:
    robot = one_joint_arm(0.025)
    q1, q2 = np.array([0.0]), np.array([1.0])
    assert not collision.segment_in_collision(robot, q1, q2, 0.05)  # the sampled check lets it through
    assert collision.segment_in_collision(robot, q1, q2, 0.001)
    res = collision.certified_segment(robot, q1, q2)
    assert res.in_collision and res.pair == ("tip", "plate")
    assert 0.01 < res.t < 0.04
    far = collision.certified_segment(robot, np.array([0.1]), np.array([1.0]))
    assert not far.in_collision and far.clearance > 0.0


def test_a_thin_plate_in_the_panda_scene_is_caught() -> None:
    """Joint 1 sweeps the stretched arm by 1 rad; a 2 mm plate stands where a fingertip passes midway between
    two samples 0.05 rad apart: the sampled check misses it, the certified one does not."""
    robot = robokit.load("panda")
    q1 = np.array([0.0, 1.2, 0.0, -0.3, 0.0, 1.5, 2.356, 0.02, 0.02])  # fingers side by side radially
    q2 = q1.copy()
    q2[0] += 1.0
    model, data = robot.model, robot.model.createData()
    cmodel = robot.collision_model
    gid = cmodel.getGeometryId("panda_leftfinger_3")
    half = np.asarray(cmodel.geometryObjects[gid].geometry.halfSide)
    gdata = cmodel.createData()
    t_mid = 10.5 / 20  # midway between samples 10 and 11 of a 0.05 rad sampling (n = 20)
    pin.updateGeometryPlacements(model, data, cmodel, gdata, pin.interpolate(model, q1, q2, t_mid))
    M = gdata.oMg[gid]
    axis = np.asarray(M.rotation[:, 2])
    tip = M.act(np.array([0.0, 0.0, half[2]]))  # the centre of the finger box's far face
    assert np.hypot(tip[0], tip[1]) > 0.6  # 3 cm of motion between samples
    motion = np.cross([0.0, 0.0, 1.0], tip / np.hypot(tip[0], tip[1]))
    motion[2] = 0.0
    motion -= axis * (motion @ axis)
    motion /= np.linalg.norm(motion)
    R = np.column_stack([motion, axis, np.cross(motion, axis)])  # the plate's 2 mm side along the motion
    collision.add_obstacle(robot, "plate", shapes.box(0.002, 0.006, 0.006), pin.SE3(R, tip + 0.001 * axis))
    assert not collision.segment_in_collision(robot, q1, q2, 0.05)
    assert collision.segment_in_collision(robot, q1, q2, 0.0005)
    res = collision.certified_segment(robot, q1, q2)
    assert res.in_collision and res.pair is not None and "plate" in res.pair
    assert res.t is not None and abs(res.t - t_mid) < 0.03


def test_margin_and_counters() -> None:
    robot = one_joint_arm(0.5)
    q1, q2 = np.array([-1.0]), np.array([0.3])
    res = collision.certified_segment(robot, q1, q2)
    assert not res.in_collision
    gap = 1.0 * math.sin(0.2) - 0.001 - 0.01  # the plate at 0.5 rad, the arm stops at 0.3 rad
    assert res.clearance <= gap + 1e-6
    assert collision.certified_segment(robot, q1, q2, margin=gap + 0.005).in_collision
    assert not collision.certified_segment(robot, q1, q2, margin=gap - 0.005).in_collision
    assert res.queries >= 2 and res.samples >= 2 and res.intervals >= 1
    assert res.bound == pytest.approx(1.3 * 1.01, rel=1e-9)  # 1.3 rad at the sphere's far point (1 + 0.01 m)
    assert res.length == pytest.approx(1.3)


def two_cubes_mesh() -> coal.BVHModelOBBRSS:
    """One triangle mesh of two 10 cm cubes centred at x = ±0.15 m: its convex hull spans the 20 cm gap."""
    corners = shapes.BOX_CORNERS * 0.05
    faces = [
        (0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
        (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3),
    ]  # fmt: skip
    shift = np.array([0.15, 0.0, 0.0])
    vertices = np.vstack([corners - shift, corners + shift])
    triangles = np.array(faces + [(a + 8, b + 8, c + 8) for a, b, c in faces])
    return shapes.mesh(vertices, triangles)


def test_hull_overlap_falls_back_to_the_meshes() -> None:
    """A ball in the gap of a two-cube mesh: the hull overlaps it all along the motion, the mesh never does."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    model.lowerPositionLimit, model.upperPositionLimit = np.array([-3.0]), np.array([3.0])
    cmodel = pin.GeometryModel()
    cmodel.addGeometryObject(pin.GeometryObject("cubes", j, pin.SE3.Identity(), two_cubes_mesh()))
    robot = robokit.Robot(model, cmodel, cmodel.copy(), name="cubes")
    collision.add_obstacle(robot, "ball", shapes.sphere(0.03), _se3(0.0, 0.0, 0.0))
    eng = _engine(robot)
    assert eng.exact == [False]
    q1, q2 = np.array([0.0]), np.array([2.0])  # the cubes turn about the ball: 7 cm of clearance throughout
    res = collision.certified_segment(robot, q1, q2)
    assert not res.in_collision
    assert res.queries >= 2 * res.samples  # every sample needed the hull and then the mesh
    assert 0.0 < res.clearance <= 0.07 + 1e-9  # a certified lower bound of the true 7 cm
    assert not collision.certified_segment(robot, q1, q2, margin=0.06).in_collision
    assert collision.certified_segment(robot, q1, q2, margin=0.08).in_collision


def test_obstacles_moved_after_the_first_check_are_seen() -> None:
    robot = one_joint_arm(2.0)
    q1, q2 = np.array([0.0]), np.array([1.0])
    assert not collision.certified_segment(robot, q1, q2).in_collision
    collision.set_obstacle_placement(
        robot, "plate", pin.SE3(pin.utils.rotate("z", 0.5), np.array([0.877, 0.479, 0.0]))
    )
    assert collision.certified_segment(robot, q1, q2).in_collision


def test_bad_inputs_raise_typed_errors() -> None:
    robot = one_joint_arm(2.0)
    q = np.array([0.0])
    with pytest.raises(DimensionError):
        collision.certified_segment(robot, np.zeros(2), q)
    with pytest.raises(NonFiniteInput):
        collision.certified_segment(robot, q, np.array([math.nan]))
    with pytest.raises(InvalidArgument):
        collision.certified_segment(robot, q, q, margin=-1.0)
    with pytest.raises(InvalidArgument):
        collision.certified_segment(robot, q, q, floor=0.0)
    with pytest.raises(InvalidArgument):
        collision.certified_segment(robot, q, q, tolerance=-1e-3)
    with pytest.raises(InvalidArgument):
        collision.certified_segment(robot, q, q, margin=True)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        collision.certified_segment("panda", q, q)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        collision.motion_bounds("panda")  # type: ignore[arg-type]


def test_unsupported_joints_and_unbounded_moving_shapes_raise() -> None:
    rng = np.random.default_rng(3)
    ellipsoid = next(jm for jm in every_joint_kind() if jm.shortname() == "JointModelEllipsoid")
    robot = chain_robot([pin.JointModelRZ(), ellipsoid], rng)
    with pytest.raises(UnsupportedJoint, match="j1"):
        collision.motion_bounds(robot)
    arm = one_joint_arm(2.0)
    collision.add_obstacle(
        arm,
        "floor",
        shapes.halfspace([0.0, 0.0, 1.0], -1.0),
        pin.SE3.Identity(),
        link="link",
        with_obstacles=True,
    )
    collision.add_obstacle(arm, "box", shapes.box(0.1, 0.1, 0.1), _se3(0.0, 0.0, 3.0))
    with pytest.raises(InvalidArgument, match="floor"):
        collision.certified_segment(arm, np.array([0.0]), np.array([1.0]))
