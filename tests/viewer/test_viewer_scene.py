"""What the viewer sends, read back from the exported page: every Meshcat command of the static HTML is decoded
(base64 + msgpack) and compared with Pinocchio's placements. No browser needed."""

from __future__ import annotations

import base64
import re

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from robokit.viewer import Viewer

_COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')


def scene(html: str) -> list[dict]:
    """The drawing commands embedded in a static Meshcat page, in page order."""
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in _COMMAND.findall(html)]


def last_transforms(commands: list[dict]) -> dict[str, np.ndarray]:
    """Path → 4×4 matrix of the last ``set_transform`` (meshcat sends matrices column-major)."""
    return {
        c["path"]: np.array(c["matrix"], dtype=float).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }


def placements(robot, q) -> tuple[pin.Data, pin.GeometryData]:
    data, gdata = robot.model.createData(), robot.visual_model.createData()
    pin.forwardKinematics(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
    return data, gdata


@pytest.fixture(scope="module")
def viewer(panda):
    with Viewer(panda) as v:
        yield v


def test_display_places_every_visual_geometry_at_oMg(viewer, panda, rng):
    q = panda.random_configuration(rng)
    viewer.display(q)
    np.testing.assert_array_equal(viewer.q, q)
    transforms = last_transforms(scene(viewer.static_html()))
    _, gdata = placements(panda, q)
    assert panda.visual_model.ngeoms == 11
    for gid, g in enumerate(panda.visual_model.geometryObjects):
        expected = gdata.oMg[gid].homogeneous @ np.diag([*g.meshScale, 1.0])
        np.testing.assert_allclose(transforms[f"/meshcat/pinocchio/visuals/{g.name}"], expected, atol=1e-12)
    assert not np.allclose(q, panda.q0)


def test_show_frames_draws_triads_that_follow_display(viewer, panda, rng):
    viewer.show_frames(["panda_hand", "panda_link4"], axis_length=0.2)
    q = panda.random_configuration(rng)
    viewer.display(q)
    commands = scene(viewer.static_html())
    transforms = last_transforms(commands)
    data, _ = placements(panda, q)
    for name in ("panda_hand", "panda_link4"):
        np.testing.assert_allclose(
            transforms[f"/meshcat/pinocchio/frames/{name}"],
            data.oMf[panda.frame_id(name)].homogeneous,
            atol=1e-12,
        )
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert "/meshcat/pinocchio/frames/panda_hand" in objects
    assert "/meshcat/pinocchio/frames/panda_link0" not in objects
    viewer.show_frames([])  # hides them
    visible = [
        c["value"]
        for c in scene(viewer.static_html())
        if c["type"] == "set_property"
        and c["path"] == "/meshcat/pinocchio/frames"
        and c["property"] == "visible"
    ]
    assert visible[-1] is False


def test_markers_and_triads_sit_at_their_world_placements(viewer, rng):
    R = pin.exp3(rng.normal(size=3))
    M = pin.SE3(R, np.array([0.1, -0.2, 0.3]))
    viewer.add_marker("target", [0.5, 0.2, 0.4], radius=0.05, color=0x00FF00)
    viewer.add_marker("pose", M)
    viewer.add_triad("goal", M.homogeneous, scale=0.25)
    commands = scene(viewer.static_html())
    transforms = last_transforms(commands)
    np.testing.assert_allclose(transforms["/meshcat/robokit/markers/target"][:3, 3], [0.5, 0.2, 0.4])
    np.testing.assert_allclose(transforms["/meshcat/robokit/markers/target"][:3, :3], np.eye(3))
    np.testing.assert_allclose(transforms["/meshcat/robokit/markers/pose"], M.homogeneous, atol=1e-12)
    np.testing.assert_allclose(transforms["/meshcat/robokit/triads/goal"], M.homogeneous, atol=1e-12)
    target = next(
        c for c in commands if c["type"] == "set_object" and c["path"] == "/meshcat/robokit/markers/target"
    )
    assert target["object"]["geometries"][0]["radius"] == 0.05
    assert target["object"]["materials"][0]["color"] == 0x00FF00
    viewer.remove("target")
    paths = {c["path"] for c in scene(viewer.static_html())}
    assert "/meshcat/robokit/markers/target" not in paths
    assert "/meshcat/robokit/markers/pose" in paths


def test_set_camera_centres_the_target_and_sends_a_y_up_offset(viewer):
    viewer.set_camera(position=(1.5, 0.8, 1.1), target=(0.1, 0.0, 0.4))
    commands = scene(viewer.static_html())
    transforms = last_transforms(commands)
    np.testing.assert_array_equal(transforms["/Cameras/default"], np.eye(4))
    for path in ("/meshcat", "/Grid", "/Axes"):  # the orbit controls aim at the origin: the drawing moves
        np.testing.assert_allclose(transforms[path][:3, 3], [-0.1, 0.0, -0.4])
    offset = [
        c
        for c in commands
        if c["type"] == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"
    ]
    # world offset (1.4, 0.8, 0.7) in three.js's y-up axes: (x, z, −y)
    np.testing.assert_allclose(offset[-1]["value"], [1.4, 0.7, -0.8], atol=1e-12)


def test_animate_exports_one_keyframe_per_configuration(panda, tmp_path):
    """The saved page holds the animation: tracks of every link, keyed at q_k's placements oMg(q_k)."""
    T, dt = 12, 0.05
    q1 = panda.q0.copy()
    q1[:2] += [1.0, -0.5]
    qs = np.array([pin.interpolate(panda.model, panda.q0, q1, s) for s in np.linspace(0.0, 1.0, T)])
    with Viewer(panda) as viewer:
        viewer.show_frames(["panda_hand"])
        anim = viewer.animate(qs, dt=dt)
        path = viewer.save_html(tmp_path / "anim.html")
    assert path.is_file() and path.stat().st_size > 1_000_000
    html = path.read_text(encoding="utf-8")
    commands = scene(html)
    [cmd] = [c for c in commands if c["type"] == "set_animation"]
    assert commands[-1] is cmd  # after every object and transform, so nothing overwrites the animated poses
    assert cmd["options"] == {"play": True, "repetitions": 1}
    clips = {a["path"]: a["clip"] for a in cmd["animations"]}
    names = [f"/meshcat/pinocchio/visuals/{g.name}" for g in panda.visual_model.geometryObjects]
    assert set(clips) == {*names, "/meshcat/pinocchio/frames/panda_hand"}
    assert len(anim.clips) == len(clips)
    for k in (0, T // 2, T - 1):
        _, gdata = placements(panda, qs[k])
        for gid, name in enumerate(names):
            clip = clips[name]
            assert clip["fps"] == pytest.approx(1.0 / dt)
            tracks = {t["name"]: t for t in clip["tracks"]}
            position, quaternion = tracks[".position"]["keys"], tracks[".quaternion"]["keys"]
            assert [key["time"] for key in position] == list(range(T))
            np.testing.assert_allclose(position[k]["value"], gdata.oMg[gid].translation, atol=1e-12)
            expected = pin.Quaternion(gdata.oMg[gid].rotation).coeffs()  # (x, y, z, w), as three.js stores it
            got = np.array(quaternion[k]["value"])
            assert min(np.linalg.norm(got - expected), np.linalg.norm(got + expected)) < 1e-9
    # the page starts from qs[0]: the stored node transforms are those of display(qs[0])
    _, gdata0 = placements(panda, qs[0])
    np.testing.assert_allclose(last_transforms(commands)[names[3]], gdata0.oMg[3].homogeneous, atol=1e-12)


def test_clear_animation_leaves_an_empty_one(panda):
    qs = np.tile(panda.q0, (3, 1))
    with Viewer(panda) as viewer:
        viewer.animate(qs, dt=0.1)
        viewer.clear_animation()
        [cmd] = [c for c in scene(viewer.static_html()) if c["type"] == "set_animation"]
    assert cmd["animations"] == [] and cmd["options"]["play"] is False


def test_play_ends_at_the_last_configuration(panda):
    qs = np.array([panda.q0 + s * np.eye(panda.nq)[0] for s in np.linspace(0.0, 0.5, 5)])
    with Viewer(panda) as viewer:
        viewer.play(qs, dt=0.001)
        np.testing.assert_array_equal(viewer.q, qs[-1])
        transforms = last_transforms(scene(viewer.static_html()))
    _, gdata = placements(panda, qs[-1])
    name = panda.visual_model.geometryObjects[4].name
    np.testing.assert_allclose(
        transforms[f"/meshcat/pinocchio/visuals/{name}"], gdata.oMg[4].homogeneous, atol=1e-12
    )


def test_collision_viewer_shows_collision_geometry(panda):
    with Viewer(panda, collision=True) as viewer:
        commands = scene(viewer.static_html())
    visible = {
        c["path"]: c["value"] for c in commands if c["type"] == "set_property" and c["property"] == "visible"
    }
    assert visible["/meshcat/pinocchio/collisions"] is True
    assert visible["/meshcat/pinocchio/visuals"] is False
    cnames = {f"/meshcat/pinocchio/collisions/{g.name}" for g in panda.collision_model.geometryObjects}
    assert cnames <= set(last_transforms(commands))


def test_animate_draws_the_arrows_of_every_frame(tmp_path):
    """Force arrows keyed per frame: an arrow from each origin along its vector (scaled), unused ones shrunk."""
    import robokit
    from robokit.errors import DimensionError

    cube = robokit.load("free_cube")
    qs = np.tile(cube.q0, (3, 1))
    arrows = [
        np.array([[0.1, 0.0, 0.0, 0.0, 0.0, 2.0], [0.0, 0.1, 0.0, 1.0, 0.0, 0.0]]),
        np.zeros((0, 6)),
        np.array([[0.0, 0.0, 0.5, 0.0, 0.0, -4.0]]),
    ]
    with Viewer(cube) as viewer:
        viewer.animate(qs, dt=0.1, arrows=arrows, arrow_scale=0.05)
        commands = scene(viewer.static_html())
    [cmd] = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: {t["name"]: t["keys"] for t in a["clip"]["tracks"]} for a in cmd["animations"]}
    first, second = clips["/meshcat/robokit/arrows/0"], clips["/meshcat/robokit/arrows/1"]
    np.testing.assert_allclose(first[".position"][0]["value"], [0.1, 0.0, 0.0])
    np.testing.assert_allclose(first[".scale"][0]["value"], [1.0, 0.1, 1.0])  # 2 × 0.05 m
    np.testing.assert_allclose(first[".scale"][2]["value"], [1.0, 0.2, 1.0])
    np.testing.assert_allclose(second[".scale"][1]["value"], [1e-9] * 3)  # frame 1 has no arrow
    # frame 2 points down: the node's +y axis along −z
    w = np.array(first[".quaternion"][2]["value"])  # (x, y, z, w)
    R = pin.Quaternion(w[3], *w[:3]).toRotationMatrix()
    np.testing.assert_allclose(R[:, 1], [0.0, 0.0, -1.0], atol=1e-12)
    with Viewer(cube) as viewer, pytest.raises(DimensionError, match="arrows"):
        viewer.animate(qs, dt=0.1, arrows=arrows[:2])
