"""Viewer.add_path: a polyline through world points, read back from the exported page (no browser needed)."""

from __future__ import annotations

import numpy as np
import pytest
from test_viewer_scene import last_transforms, scene

from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput
from robokit.viewer import Viewer

#: three.js type code of a Float32Array in meshcat's msgpack encoding.
FLOAT32 = 0x17


@pytest.fixture(scope="module")
def viewer(panda):
    with Viewer(panda) as v:
        yield v


def objects(commands: list[dict]) -> dict[str, dict]:
    """Path → the last ``set_object`` payload."""
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def vertices(obj: dict) -> np.ndarray:
    """(N, 3) vertex positions of a line's BufferGeometry."""
    [geometry] = obj["geometries"]
    array = geometry["data"]["attributes"]["position"]["array"]
    assert array.type == FLOAT32
    return np.frombuffer(array.data, dtype="<f4").reshape(-1, 3).astype(float)


def test_a_path_holds_its_points_in_order_in_world_coordinates(viewer, rng):
    # a seeded helix: the page must keep every vertex (float32) and their order, with an identity node
    t = np.sort(rng.uniform(0.0, 4.0 * np.pi, 50))
    P = np.column_stack([0.4 + 0.1 * np.cos(t), 0.1 * np.sin(t), 0.3 + 0.02 * t])
    viewer.add_path("trace", P, color=0x00AAFF)
    commands = scene(viewer.static_html())
    obj = objects(commands)["/meshcat/robokit/paths/trace"]
    assert obj["object"]["type"] == "Line"
    np.testing.assert_allclose(vertices(obj), P, atol=1e-6)
    [material] = obj["materials"]
    assert material["type"] == "LineBasicMaterial" and material["color"] == 0x00AAFF
    np.testing.assert_array_equal(last_transforms(commands)["/meshcat/robokit/paths/trace"], np.eye(4))
    # a closed path is a line loop (the last point joined to the first), and replaces a path of that name
    square = np.array([[0.0, 0.0, 0.5], [0.2, 0.0, 0.5], [0.2, 0.2, 0.5], [0.0, 0.2, 0.5]])
    viewer.add_path("trace", square, closed=True)
    obj = objects(scene(viewer.static_html()))["/meshcat/robokit/paths/trace"]
    assert obj["object"]["type"] == "LineLoop"
    np.testing.assert_allclose(vertices(obj), square, atol=1e-7)
    viewer.remove("trace")
    assert "/meshcat/robokit/paths/trace" not in {c["path"] for c in scene(viewer.static_html())}


def test_path_inputs(viewer):
    for points in ([[0.0, 0.0, 0.0]], np.zeros((4, 2)), np.zeros(3), np.zeros((2, 3, 1))):
        with pytest.raises(DimensionError):
            viewer.add_path("p", points)
    bad = np.zeros((3, 3))
    bad[1, 2] = np.inf
    with pytest.raises(NonFiniteInput):
        viewer.add_path("p", bad)
    for name in ("", "a//b", None):
        with pytest.raises(InvalidArgument):
            viewer.add_path(name, np.zeros((2, 3)))
    for color in (-1, "orange", True):
        with pytest.raises(InvalidArgument):
            viewer.add_path("p", np.zeros((2, 3)), color=color)
    with pytest.raises(InvalidArgument):
        viewer.add_path("p", np.zeros((2, 3)), closed="yes")
