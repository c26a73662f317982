"""Viewer.add_segments and Viewer.add_points: a roadmap's edges and nodes, read back from the exported page."""

from __future__ import annotations

import numpy as np
import pytest
from test_viewer_path import objects, vertices
from test_viewer_scene import last_transforms, scene

from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput
from robokit.viewer import Viewer


@pytest.fixture(scope="module")
def viewer(panda):
    with Viewer(panda) as v:
        yield v


def test_segments_hold_their_vertex_pairs_in_world_coordinates(viewer, rng):
    starts, ends = rng.uniform(-0.5, 0.5, (2, 30, 3))
    viewer.add_segments("edges", starts, ends, color=0x11AA33)
    commands = scene(viewer.static_html())
    obj = objects(commands)["/meshcat/robokit/segments/edges"]
    assert obj["object"]["type"] == "LineSegments"
    V = vertices(obj)
    np.testing.assert_allclose(V[0::2], starts, atol=1e-6)
    np.testing.assert_allclose(V[1::2], ends, atol=1e-6)
    [material] = obj["materials"]
    assert material["type"] == "LineBasicMaterial" and material["color"] == 0x11AA33
    np.testing.assert_array_equal(last_transforms(commands)["/meshcat/robokit/segments/edges"], np.eye(4))
    viewer.add_segments("edges", starts[:1], ends[:1])  # replaced
    assert len(vertices(objects(scene(viewer.static_html()))["/meshcat/robokit/segments/edges"])) == 2
    viewer.remove("edges")
    assert "/meshcat/robokit/segments/edges" not in {c["path"] for c in scene(viewer.static_html())}


def test_points_are_one_object_with_their_size_and_colour(viewer, rng):
    P = rng.uniform(-0.5, 0.5, (200, 3))
    viewer.add_points("nodes", P, color=0xFF0000, size=0.02)
    obj = objects(scene(viewer.static_html()))["/meshcat/robokit/points/nodes"]
    assert obj["object"]["type"] == "Points"
    np.testing.assert_allclose(vertices(obj), P, atol=1e-6)
    [material] = obj["materials"]
    assert material["type"] == "PointsMaterial" and material["color"] == 0xFF0000
    assert material["size"] == pytest.approx(0.02)
    viewer.remove("nodes")
    assert "/meshcat/robokit/points/nodes" not in {c["path"] for c in scene(viewer.static_html())}


def test_segment_and_point_inputs(viewer):
    with pytest.raises(DimensionError):
        viewer.add_segments("s", np.zeros((3, 3)), np.zeros((2, 3)))
    for bad in (np.zeros((0, 3)), np.zeros((4, 2)), np.zeros(3)):
        with pytest.raises(DimensionError):
            viewer.add_segments("s", bad, bad)
        with pytest.raises(DimensionError):
            viewer.add_points("p", bad)
    with pytest.raises(NonFiniteInput):
        viewer.add_segments("s", [[0.0, 0.0, np.nan]], [[0.0, 0.0, 0.0]])
    with pytest.raises(NonFiniteInput):
        viewer.add_points("p", [[0.0, np.inf, 0.0]])
    with pytest.raises(InvalidArgument):
        viewer.add_points("p", np.zeros((2, 3)), size=0.0)
    with pytest.raises(InvalidArgument):
        viewer.add_segments("", np.zeros((1, 3)), np.ones((1, 3)))
    with pytest.raises(InvalidArgument):
        viewer.add_points("p", np.zeros((2, 3)), color=-1)
