"""The viewer's Chapter 7 drawings, read back from the exported page: add_shape for every shape of
robokit.collision.shapes, show_collisions against the PairResults it draws, reload after obstacles change, and
robots whose visual model holds half-spaces and planes (which Pinocchio's own Meshcat visualizer cannot draw
with meshcat 0.3.2: robokit shows them as slabs). One Chromium screenshot checks that the highlight is red on
screen, where the pair is."""

from __future__ import annotations

import dataclasses
import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot
from test_viewer_render import needs_browser, rgb  # the screenshot helpers and skip rule of the render tests
from test_viewer_scene import last_transforms, scene

import robokit
from robokit import collision
from robokit.collision import shapes
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput, NotARotation
from robokit.viewer import Viewer, screenshot_file
from robokit.viewer.viewer import UNBOUNDED_SIDE, UNBOUNDED_THICKNESS

FLOAT32 = 23  # meshcat's msgpack extension type of a float32 array


def panda_link5() -> str:
    """Path of the Panda's link-5 collision mesh (an STL file)."""
    return cached_robot("panda").collision_model.geometryObjects[5].meshPath


def objects(commands: list[dict]) -> dict[str, dict]:
    """Path → the last ``set_object`` payload."""
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def geometry(obj: dict) -> dict:
    [g] = obj["geometries"]
    return g


def intrinsic(obj: dict) -> np.ndarray:
    """The object's own matrix inside its node (three.js reads the 16 numbers column-major)."""
    return np.array(obj["object"]["matrix"], dtype=float).reshape(4, 4).T


def positions(obj: dict) -> np.ndarray:
    """(N, 3) vertex positions of a BufferGeometry object."""
    array = geometry(obj)["data"]["attributes"]["position"]["array"]
    assert array.type == FLOAT32
    return np.frombuffer(array.data, dtype="<f4").reshape(-1, 3).astype(float)


def same_points(A: np.ndarray, B: np.ndarray, tol: float) -> bool:
    """Every point of A is within tol of a point of B and conversely (float32 round trip)."""
    D = np.linalg.norm(A[:, None, :] - B[None, :, :], axis=2)
    return bool(D.min(axis=1).max() < tol and D.min(axis=0).max() < tol)


def slab_face(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre of the top face, its unit normal) of a slab drawn with node transform T: the box's local +z."""
    return T[:3, 3] + UNBOUNDED_THICKNESS / 2 * T[:3, 2], T[:3, 2]


def check_slab(obj: dict, T: np.ndarray, oMg: pin.SE3, shape) -> None:
    """A half-space {n·x ≤ d} or plane {n·x = d} of the geometry placed at oMg is a thin square box whose
    top face lies on n·x = d, facing n (the half-space's slab inside the solid)."""
    g = geometry(obj)
    assert g["type"] == "BoxGeometry"
    assert (g["width"], g["height"], g["depth"]) == (UNBOUNDED_SIDE, UNBOUNDED_SIDE, UNBOUNDED_THICKNESS)
    np.testing.assert_allclose(intrinsic(obj), np.eye(4))
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    n, d = np.array(shape.n), float(shape.d)
    top, normal = slab_face(T)
    np.testing.assert_allclose(normal, oMg.rotation @ n, atol=1e-12)
    local_top = oMg.actInv(top)
    assert n @ local_top == pytest.approx(d, abs=1e-12)
    bottom = oMg.actInv(T[:3, 3] - UNBOUNDED_THICKNESS / 2 * T[:3, 2])
    assert n @ bottom == pytest.approx(d - UNBOUNDED_THICKNESS, abs=1e-12)
    # the slab is centred on the foot of the perpendicular from the geometry's origin
    np.testing.assert_allclose(local_top, d * n, atol=1e-12)


def placement(rng: np.random.Generator) -> pin.SE3:
    return pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.5, 0.5, 3))


# -- add_shape --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def light_viewer():
    """A viewer of the planar 3R arm (primitives only: a light page to export again and again)."""
    with Viewer(robokit.load("planar_3r")) as viewer:
        yield viewer


BOUNDED = {
    "box": lambda: shapes.box(0.2, 0.4, 0.6),
    "sphere": lambda: shapes.sphere(0.15),
    "capsule": lambda: shapes.capsule(0.05, 0.3),
    "cylinder": lambda: shapes.cylinder(0.06, 0.25),
    "cone": lambda: shapes.cone(0.08, 0.3),
    "ellipsoid": lambda: shapes.ellipsoid(0.1, 0.2, 0.3),
    "convex_hull": lambda: shapes.convex_hull(np.random.default_rng(3).normal(size=(25, 3)) * 0.1),
    "mesh": lambda: shapes.mesh(
        [[0, 0, 0], [0.3, 0, 0], [0, 0.2, 0], [0, 0, 0.1]], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    ),
    "load_mesh": lambda: shapes.load_mesh(panda_link5()),
    "convex_hull_of": lambda: shapes.convex_hull_of(panda_link5()),
}


def test_every_shape_constructor_is_covered() -> None:
    helpers = {"BOX_CORNERS", "CONVEX_TYPES", "vertices", "is_convex", "is_bounded", "spans_volume"}
    assert set(shapes.__all__) - helpers == {"halfspace", "plane", *BOUNDED}


@pytest.mark.parametrize("kind", sorted(BOUNDED))
def test_add_shape_draws_a_bounded_shape_at_its_placement(light_viewer, kind: str, rng) -> None:
    shape = BOUNDED[kind]()
    M = placement(rng)
    light_viewer.add_shape(kind, shape, M, color=0x12AB34, opacity=0.4)
    commands = scene(light_viewer.static_html())
    path = f"/meshcat/robokit/shapes/{kind}"
    obj, T = objects(commands)[path], last_transforms(commands)[path]
    np.testing.assert_allclose(T, M.homogeneous, atol=1e-12)  # the node sits at the world placement
    [material] = obj["materials"]
    assert material["color"] == 0x12AB34
    assert material["opacity"] == pytest.approx(0.4) and material["transparent"] is True
    g, A = geometry(obj), intrinsic(obj)
    world = T @ A  # three.js: node transform, then the object's own matrix
    if kind == "box":
        assert g["type"] == "BoxGeometry" and (g["width"], g["height"], g["depth"]) == (0.2, 0.4, 0.6)
        np.testing.assert_allclose(A, np.eye(4))
    elif kind == "sphere":
        assert g["type"] == "SphereGeometry" and g["radius"] == 0.15
    elif kind == "ellipsoid":  # a unit sphere scaled by the semi-axes
        assert g["type"] == "SphereGeometry" and g["radius"] == 1.0
        np.testing.assert_allclose(A, np.diag([0.1, 0.2, 0.3, 1.0]))
    elif kind in ("cylinder", "cone"):
        # three.js cylinders stand along their y axis: the object's matrix turns it onto Coal's z axis
        assert g["type"] == "CylinderGeometry" and g["height"] == pytest.approx(shape.halfLength * 2)
        axis = world[:3, :3] @ [0.0, 1.0, 0.0]
        np.testing.assert_allclose(np.abs(M.rotation.T @ axis), [0, 0, 1], atol=1e-12)
        if kind == "cylinder":
            assert g["radiusTop"] == g["radiusBottom"] == pytest.approx(0.06)
        else:  # Coal's cone: base (radius 0.08) at z = −length/2, apex at +length/2
            (r_apex, y_apex), (r_base, _) = sorted(
                [(g["radiusTop"], 0.5 * g["height"]), (g["radiusBottom"], -0.5 * g["height"])]
            )  # three.js: radiusTop at y = +height/2, radiusBottom at −height/2
            assert r_apex == 0.0 and r_base == pytest.approx(0.08)
            apex = world @ [0.0, y_apex, 0.0, 1.0]
            np.testing.assert_allclose(apex[:3], M.act(np.array([0.0, 0.0, 0.15])), atol=1e-12)
    elif kind == "capsule":  # a tessellated surface at distance r from the segment z ∈ [−L/2, L/2]
        P = positions(obj) @ A[:3, :3].T + A[:3, 3]
        z = np.clip(P[:, 2], -0.15, 0.15)
        dist = np.linalg.norm(P - np.column_stack([0 * z, 0 * z, z]), axis=1)
        np.testing.assert_allclose(dist, 0.05, atol=1e-6)
        assert P[:, 2].min() == pytest.approx(-0.2) and P[:, 2].max() == pytest.approx(0.2)
    else:  # polytopes and meshes: their own vertices, in the shape's frame
        np.testing.assert_allclose(A, np.eye(4))
        assert g["type"] == "BufferGeometry"
        assert same_points(positions(obj), shapes.vertices(shape), tol=1e-6)


@pytest.mark.parametrize(
    ("kind", "normal", "offset"),
    [
        ("halfspace", [0.0, 0.0, 1.0], 0.2),
        ("halfspace", [1.0, -2.0, 0.5], -0.3),
        ("plane", [1.0, 1.0, 0.0], 0.3),
    ],
)
def test_unbounded_shapes_become_slabs_on_their_boundary(light_viewer, kind, normal, offset, rng) -> None:
    shape = getattr(shapes, kind)(normal, offset)
    M = placement(rng)
    light_viewer.add_shape("unbounded", shape, M)
    commands = scene(light_viewer.static_html())
    path = "/meshcat/robokit/shapes/unbounded"
    check_slab(objects(commands)[path], last_transforms(commands)[path], M, shape)


def test_add_shape_replaces_by_name_and_remove_deletes(light_viewer, rng) -> None:
    M1, M2 = placement(rng), placement(rng)
    light_viewer.add_shape("thing", shapes.sphere(0.1), M1)
    light_viewer.add_shape("thing", shapes.box(0.1, 0.2, 0.3), M2, color=0xFF0000)
    light_viewer.add_shape("other", shapes.sphere(0.1), M1)
    commands = scene(light_viewer.static_html())
    path = "/meshcat/robokit/shapes/thing"
    drawn = [c for c in commands if c["type"] == "set_object" and c["path"] == path]
    assert len(drawn) == 1 and geometry(drawn[0]["object"])["type"] == "BoxGeometry"
    assert drawn[0]["object"]["materials"][0]["color"] == 0xFF0000
    np.testing.assert_allclose(last_transforms(commands)[path], M2.homogeneous, atol=1e-12)
    light_viewer.remove("thing")
    paths = {c["path"] for c in scene(light_viewer.static_html())}
    assert path not in paths
    assert "/meshcat/robokit/shapes/other" in paths  # the other shapes stay
    light_viewer.remove("thing")  # removing again is harmless


@pytest.mark.parametrize("shape", [np.zeros(3), "box", pin.SE3.Identity(), None, pin.GeometryModel()])
def test_add_shape_rejects_what_is_not_a_coal_shape(light_viewer, shape) -> None:
    with pytest.raises(InvalidArgument, match="Coal shape"):
        light_viewer.add_shape("bad_shape", shape, pin.SE3.Identity())


@pytest.mark.parametrize(
    ("opacity", "error"),
    [
        *((x, InvalidArgument) for x in (0.0, -0.2, 1.0001, 2, "half", "0.5", True, None)),
        (math.nan, NonFiniteInput),
        (math.inf, NonFiniteInput),
    ],
)
def test_add_shape_rejects_opacity_outside_0_1(light_viewer, opacity, error) -> None:
    with pytest.raises(error, match="opacity"):
        light_viewer.add_shape("bad_opacity", shapes.sphere(0.1), pin.SE3.Identity(), opacity=opacity)


@pytest.mark.parametrize("name", ["", "a//b", "/a", "a/", None, 3, ("a",)])
def test_add_shape_rejects_bad_names(light_viewer, name) -> None:
    with pytest.raises(InvalidArgument, match="name"):
        light_viewer.add_shape(name, shapes.sphere(0.1), pin.SE3.Identity())


def test_add_shape_rejects_bad_placements_and_colors(light_viewer) -> None:
    sphere = shapes.sphere(0.1)
    with pytest.raises(DimensionError):
        light_viewer.add_shape("bad", sphere, np.eye(3))
    with pytest.raises(NotARotation):
        light_viewer.add_shape("bad", sphere, np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(NonFiniteInput):
        light_viewer.add_shape("bad", sphere, [0.0, math.nan, 0.0])
    for color in (-1, 0x1000000, 1.5, True, "red", (1.0, 0.0, 0.0)):
        with pytest.raises(InvalidArgument, match="color"):
            light_viewer.add_shape("bad", sphere, pin.SE3.Identity(), color=color)
    paths = {c["path"] for c in scene(light_viewer.static_html())}
    assert not {p for p in paths if p.startswith("/meshcat/robokit/shapes/bad")}  # nothing half-drawn


# -- show_collisions --------------------------------------------------------------------------------------


def panda_with_ball() -> robokit.Robot:
    """A fresh Panda (its geometry models may be edited) with a ball between the fingers at q0."""
    robot = robokit.load("panda")
    collision.add_obstacle(
        robot, "ball", shapes.sphere(0.05), pin.SE3(np.eye(3), np.array([0.307, 0.0, 0.5]))
    )
    return robot


@pytest.fixture(scope="module")
def ball_robot() -> robokit.Robot:
    return panda_with_ball()


@pytest.fixture(scope="module")
def ball_viewer(ball_robot):
    with Viewer(ball_robot) as viewer:
        yield viewer


def collision_paths(commands: list[dict]) -> set[str]:
    return {c["path"] for c in commands if c["path"].startswith("/meshcat/robokit/collisions/")}


def check_highlight(
    commands: list[dict], k: int, pair, robot, q, color: int, length: float, radius: float
) -> None:
    """Pair k of the highlight: both geometries at oMg(q), the witness balls on the witness points, the
    segment p₁ → p₂ and the normal p₁ → p₁ + length·n."""
    cmodel = robot.collision_model
    data, gdata = robot.model.createData(), cmodel.createData()
    pin.updateGeometryPlacements(robot.model, data, cmodel, gdata, q)
    objs, transforms = objects(commands), last_transforms(commands)
    base = f"/meshcat/robokit/collisions/{k}"
    for side, gid in enumerate(pair.geometry_ids):
        g = cmodel.geometryObjects[gid]
        obj = objs[f"{base}/geometry{side + 1}"]
        # Coal's vertices already carry meshScale (Talos' right side: (1, −1, 1)): placed at oMg, not scaled again
        np.testing.assert_allclose(
            transforms[f"{base}/geometry{side + 1}"], gdata.oMg[gid].homogeneous, atol=1e-12
        )
        [material] = obj["materials"]
        assert material["color"] == color and material["opacity"] == 0.5
        if isinstance(g.geometry, coal.BVHModelBase):
            assert same_points(positions(obj), shapes.vertices(g.geometry), tol=1e-6)
        ball = objs[f"{base}/point{side + 1}"]
        assert geometry(ball)["type"] == "SphereGeometry" and geometry(ball)["radius"] == radius
        assert ball["materials"][0]["color"] == color
        T = transforms[f"{base}/point{side + 1}"]
        np.testing.assert_allclose(T[:3, :3], np.eye(3))
        np.testing.assert_allclose(T[:3, 3], pair.points[side], atol=1e-12)
    line = objs[f"{base}/witness"]
    assert line["object"]["type"] == "LineSegments"
    assert line["materials"][0]["color"] == color
    P, n = pair.points, pair.normal
    np.testing.assert_allclose(positions(line), [P[0], P[1], P[0], P[0] + length * n], atol=1e-6)


def test_show_collisions_draws_each_colliding_pair(ball_viewer, ball_robot) -> None:
    q = ball_robot.q0
    ball_viewer.display(q)
    hits = collision.collisions(ball_robot, q)
    assert len(hits) >= 2 and all("ball" in h.geometries for h in hits)
    assert all(h.distance < 0 for h in hits)
    ball_viewer.show_collisions(hits, color=0x00FFAA, normal_length=0.2, point_radius=0.02)
    commands = scene(ball_viewer.static_html())
    for k, pair in enumerate(hits):
        check_highlight(commands, k, pair, ball_robot, q, 0x00FFAA, 0.2, 0.02)
    expected = {
        f"/meshcat/robokit/collisions/{k}/{part}"
        for k in range(len(hits))
        for part in ("geometry1", "geometry2", "point1", "point2", "witness")
    }
    assert collision_paths(commands) == expected


def test_show_collisions_does_not_mirror_mirrored_meshes_again(talos) -> None:
    """Talos' right-side meshes have meshScale (1, −1, 1), already applied to Coal's vertices."""
    mirrored = [k for k, g in enumerate(talos.collision_model.geometryObjects) if np.prod(g.meshScale) < 0]
    pair = next(p for p in collision.distances(talos, talos.q0) if set(p.geometry_ids) & set(mirrored))
    with Viewer(talos) as viewer:
        viewer.show_collisions(pair)
        check_highlight(scene(viewer.static_html()), 0, pair, talos, talos.q0, 0xFF2020, 0.1, 0.01)


def test_show_collisions_of_separated_pairs_at_another_configuration(ball_viewer, ball_robot, rng) -> None:
    """Witness points and normal of a pair apart (distance > 0, p₂ − p₁ = d·n), placed at the q shown."""
    q = ball_robot.random_configuration(rng)
    ball_viewer.display(q)
    closest = collision.distance_to_collision(ball_robot, q)
    # pairs with the ball: Coal 3.0.3 leaves the normal of a mesh–mesh distance unset (≈ 1e-321)
    others = [p for p in collision.distances(ball_robot, q) if "ball" in p.geometries][:2]
    ball_viewer.show_collisions(closest)  # a single PairResult is accepted
    commands = scene(ball_viewer.static_html())
    check_highlight(commands, 0, closest, ball_robot, q, 0xFF2020, 0.1, 0.01)
    assert {p.rsplit("/", 2)[1] for p in collision_paths(commands)} == {"0"}
    ball_viewer.show_collisions(others)  # a new call replaces the highlight
    commands = scene(ball_viewer.static_html())
    for k, pair in enumerate(others):
        np.testing.assert_allclose(pair.points[1] - pair.points[0], pair.distance * pair.normal, atol=1e-9)
        check_highlight(commands, k, pair, ball_robot, q, 0xFF2020, 0.1, 0.01)
    assert len(collision_paths(commands)) == 5 * len(others)
    ball_viewer.show_collisions([])
    assert not collision_paths(scene(ball_viewer.static_html()))


def test_show_collisions_rejects_bad_pairs_and_keeps_the_highlight(ball_viewer, ball_robot) -> None:
    q = ball_robot.q0
    ball_viewer.display(q)
    hits = collision.collisions(ball_robot, q)
    ball_viewer.show_collisions(hits)
    before = collision_paths(scene(ball_viewer.static_html()))
    n = ball_robot.collision_model.ngeoms
    good = hits[0]
    for bad in ([object()], ["ab"], [3], 5, None, "pairs", [good, {"geometry_ids": (0, 1)}]):
        with pytest.raises(InvalidArgument, match="pairs"):
            ball_viewer.show_collisions(bad)
    for ids in ((0, n), (-1, 0), (0, 1, 2), (0,), ("a", 1)):
        with pytest.raises(InvalidArgument, match="pairs"):
            ball_viewer.show_collisions([good, dataclasses.replace(good, geometry_ids=ids)])
    with pytest.raises(InvalidArgument, match="geometry ids"):
        ball_viewer.show_collisions(collision.NO_PAIR)  # what distance_to_collision gives with no pair
    with pytest.raises(DimensionError):
        ball_viewer.show_collisions(dataclasses.replace(good, points=np.zeros(3)))
    with pytest.raises(NonFiniteInput):
        ball_viewer.show_collisions(dataclasses.replace(good, normal=np.array([0.0, math.nan, 1.0])))
    for kwargs in ({"normal_length": 0.0}, {"point_radius": -0.01}, {"color": -5}, {"color": "red"}):
        with pytest.raises(InvalidArgument):
            ball_viewer.show_collisions(hits, **kwargs)
    assert collision_paths(scene(ball_viewer.static_html())) == before  # nothing changed


# -- reload -----------------------------------------------------------------------------------------------


def test_reload_shows_added_obstacles_and_drops_removed_ones(rng) -> None:
    robot = robokit.load("panda")
    crate = shapes.box(0.2, 0.3, 0.1)
    M = pin.SE3(pin.utils.rotate("z", 0.4), np.array([0.5, -0.3, 0.05]))
    path = "/meshcat/pinocchio/visuals/crate"
    with Viewer(robot) as viewer:
        q = robot.random_configuration(rng)
        viewer.display(q)
        viewer.show_frames(["panda_hand"])
        collision.add_obstacle(robot, "crate", crate, M)
        assert path not in objects(scene(viewer.static_html()))  # the page shows the old model until reload
        viewer.reload()
        commands = scene(viewer.static_html())
        g = geometry(objects(commands)[path])
        assert g["type"] == "BoxGeometry" and (g["width"], g["height"], g["depth"]) == pytest.approx(
            (0.2, 0.3, 0.1)
        )
        transforms = last_transforms(commands)
        np.testing.assert_allclose(transforms[path], M.homogeneous, atol=1e-12)
        # the configuration shown and the triads of show_frames stay
        np.testing.assert_array_equal(viewer.q, q)
        data, gdata = robot.model.createData(), robot.visual_model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
        for gid, go in enumerate(robot.visual_model.geometryObjects):
            np.testing.assert_allclose(
                transforms[f"/meshcat/pinocchio/visuals/{go.name}"], gdata.oMg[gid].homogeneous, atol=1e-12
            )
        np.testing.assert_allclose(
            transforms["/meshcat/pinocchio/frames/panda_hand"],
            data.oMf[robot.frame_id("panda_hand")].homogeneous,
            atol=1e-12,
        )
        collision.remove_obstacle(robot, "crate")
        viewer.reload()
        paths = {c["path"] for c in scene(viewer.static_html())}
        assert not {p for p in paths if "crate" in p}
        assert "/meshcat/pinocchio/visuals/panda_link4_0" in paths


def test_reload_keeps_the_collision_display(rng) -> None:
    robot = robokit.load("planar_3r")
    with Viewer(robot, collision=True) as viewer:
        collision.add_obstacle(
            robot, "ball", shapes.sphere(0.1), pin.SE3(np.eye(3), np.array([0.5, 0.0, 0.2]))
        )
        viewer.reload()
        commands = scene(viewer.static_html())
    visible = {
        c["path"]: c["value"] for c in commands if c["type"] == "set_property" and c["property"] == "visible"
    }
    assert visible["/meshcat/pinocchio/collisions"] is True and visible["/meshcat/pinocchio/visuals"] is False
    assert "/meshcat/pinocchio/collisions/ball" in objects(commands)


# -- unbounded shapes in a robot's models ----------------------------------------------------------------


def test_robot_with_half_spaces_and_planes_displays(rng) -> None:
    """A floor, a wall and a plate held by the hand: drawn as slabs, and the rest of the robot unchanged
    (same mesh files, same placements oMg(q)). Pinocchio's visualizer alone warns or fails on these."""
    robot = robokit.load("panda")
    floor = shapes.halfspace([0.0, 0.0, 1.0], -0.01)
    wall = shapes.plane([0.0, -1.0, 0.0], 0.6)
    plate = shapes.halfspace([1.0, 0.0, 1.0], 0.05)
    collision.add_obstacle(robot, "floor", floor, pin.SE3.Identity())
    collision.add_obstacle(
        robot, "wall", wall, pin.SE3(pin.utils.rotate("z", 0.3), np.array([0.1, 0.0, 0.0]))
    )
    collision.add_obstacle(robot, "plate", plate, placement(rng), link="panda_hand")
    q = robot.random_configuration(rng)
    with Viewer(robokit.load("panda")) as plain:  # the reference: the Panda without unbounded shapes
        reference = objects(scene(plain.static_html()))
    with Viewer(robot) as viewer:
        viewer.display(q)
        commands = scene(viewer.static_html())
        viewer.animate(np.array([robot.q0, q]), dt=0.1)
        [animation] = [c for c in scene(viewer.static_html()) if c["type"] == "set_animation"]
    with Viewer(robot, collision=True) as collisions_viewer:
        collisions_viewer.display(q)
        ccommands = scene(collisions_viewer.static_html())
    objs, transforms = objects(commands), last_transforms(commands)
    data, gdata = robot.model.createData(), robot.visual_model.createData()
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata, q)
    for gid, go in enumerate(robot.visual_model.geometryObjects):
        path = f"/meshcat/pinocchio/visuals/{go.name}"
        if go.name in ("floor", "wall", "plate"):
            check_slab(objs[path], transforms[path], gdata.oMg[gid], go.geometry)
            # the animation's last keyframe puts the slab where display(q) put it (the plate follows the hand)
            [clip] = [a["clip"] for a in animation["animations"] if a["path"] == path]
            keys = {t["name"]: t["keys"] for t in clip["tracks"]}
            np.testing.assert_allclose(keys[".position"][-1]["value"], transforms[path][:3, 3], atol=1e-12)
        else:
            drawn, plain_link = objs[path]["object"], reference[path]["object"]
            assert drawn["type"] == "_meshfile_object"  # the link's own mesh file (a textured DAE)
            assert (drawn["format"], drawn["data"]) == (plain_link["format"], plain_link["data"])
            np.testing.assert_allclose(transforms[path], gdata.oMg[gid].homogeneous, atol=1e-12)
    cobjs, ctransforms = objects(ccommands), last_transforms(ccommands)
    cdata = robot.collision_model.createData()
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, cdata, q)
    for name in ("floor", "wall", "plate"):
        gid = robot.collision_model.getGeometryId(name)
        path = f"/meshcat/pinocchio/collisions/{name}"
        check_slab(
            cobjs[path],
            ctransforms[path],
            cdata.oMg[gid],
            robot.collision_model.geometryObjects[gid].geometry,
        )


# -- on screen --------------------------------------------------------------------------------------------


def project(points: np.ndarray, position: np.ndarray, width: int = 1024, height: int = 768) -> np.ndarray:
    """Pixel coordinates (N, 2) of world points (N, 3) seen by meshcat's default camera (vertical field of
    view 75°, z up) placed at ``position`` and looking at the world origin."""
    f = -position / np.linalg.norm(position)
    right = np.cross(f, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    d = points - position
    x, y, z = d @ right, d @ up, d @ f
    s = height / 2 / math.tan(math.radians(75.0) / 2)
    return np.column_stack([width / 2 + s * x / z, height / 2 - s * y / z])


@pytest.mark.browser
@needs_browser
def test_exported_highlight_is_red_where_the_pair_is(tmp_path) -> None:
    """The planar arm (recoloured light grey) touches a grey ball; the page with show_collisions differs from
    the page without it by red pixels (R − max(G, B) > 60, absent from the reference), nearly all of them on
    the highlighted link and ball as projected by the camera, and both witness points project into them."""
    robot = robokit.load("planar_3r")
    for go in robot.visual_model.geometryObjects:
        go.meshColor = np.array([0.85, 0.85, 0.85, 1.0])
    collision.add_obstacle(
        robot,
        "ball",
        shapes.sphere(0.12),
        pin.SE3(np.eye(3), np.array([1.25, 0.0, -0.5])),
        color=(0.7, 0.7, 0.7, 1.0),
    )
    [hit] = collision.collisions(robot, robot.q0)
    assert set(hit.geometries) == {"link2_0", "ball"}
    camera = np.array([1.0, -2.2, -0.2])
    with Viewer(robot) as viewer:
        viewer.set_camera(position=camera, target=(0.0, 0.0, 0.0))  # the page's camera looks at the origin
        reference = screenshot_file(viewer.save_html(tmp_path / "plain.html"), tmp_path / "plain.png")
        viewer.show_collisions([hit], point_radius=0.02)
        highlighted = screenshot_file(viewer.save_html(tmp_path / "hit.html"), tmp_path / "hit.png")
    before, after = rgb(reference), rgb(highlighted)
    redness = lambda im: im[..., 0] - np.maximum(im[..., 1], im[..., 2])  # noqa: E731
    changed = np.abs(after - before).max(axis=2) > 48
    red = changed & (redness(after) > 60) & (redness(before) < 20)
    assert red.mean() > 0.003, f"only {red.sum()} red pixels"
    # where the pair is: the projected world boxes of the two geometries (plus a margin for the balls)
    cmodel, data = robot.collision_model, robot.model.createData()
    gdata = cmodel.createData()
    pin.updateGeometryPlacements(robot.model, data, cmodel, gdata, robot.q0)
    lower, upper = collision.world_aabbs(
        [(cmodel.geometryObjects[g].geometry, gdata.oMg[g]) for g in hit.geometry_ids]
    )
    corners = np.array(
        [
            np.where([i, j, k], upper[b], lower[b])
            for b in (0, 1)
            for i in (0, 1)
            for j in (0, 1)
            for k in (0, 1)
        ]
    )
    (u0, v0), (u1, v1) = project(corners, camera).min(axis=0) - 10, project(corners, camera).max(axis=0) + 10
    vs, us = np.nonzero(red)
    inside = (u0 <= us) & (us <= u1) & (v0 <= vs) & (vs <= v1)
    assert inside.mean() > 0.95, f"{inside.mean():.1%} of the red pixels on the pair"
    for u, v in np.round(project(hit.points, camera)).astype(int):
        assert red[v - 3 : v + 4, u - 3 : u + 4].any(), f"no red at the witness point's pixel ({u}, {v})"


def test_show_collisions_accepts_crossing_meshes_without_a_normal(panda, rng) -> None:
    """Two crossing mesh surfaces: distance 0 and a NaN normal (PairResult); the highlight has no normal line."""
    for _ in range(500):
        q = panda.random_configuration(rng)
        pairs = [p for p in collision.collisions(panda, q) if np.isnan(p.normal).all()]
        if pairs:
            break
    else:
        pytest.skip("no crossing mesh pair in 500 seeded configurations")
    with Viewer(panda) as viewer:
        viewer.display(q)
        viewer.show_collisions(pairs[:1])
        line = objects(scene(viewer.static_html()))["/meshcat/robokit/collisions/0/witness"]
    np.testing.assert_allclose(positions(line), pairs[0].points, atol=1e-6)  # p₁ → p₂ only


def test_moved_obstacles_are_followed_with_a_half_space_in_the_scene() -> None:
    """With a half-space the viewer draws a copy of the models (slabs): it still follows set_obstacle_placement."""
    robot = robokit.load("panda")
    collision.add_obstacle(robot, "floor", collision.halfspace([0, 0, 1], -0.01), pin.SE3.Identity())
    collision.add_obstacle(
        robot, "ball", collision.sphere(0.1), pin.SE3(np.eye(3), np.array([0.5, 0.0, 0.4]))
    )
    with Viewer(robot) as viewer:
        moved = pin.SE3(np.eye(3), np.array([0.1, 0.2, 0.9]))
        collision.set_obstacle_placement(robot, "ball", moved)
        viewer.display(robot.q0)
        transforms = last_transforms(scene(viewer.static_html()))
    np.testing.assert_allclose(transforms["/meshcat/pinocchio/visuals/ball"][:3, 3], moved.translation)
