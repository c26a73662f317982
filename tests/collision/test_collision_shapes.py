"""robokit.collision.shapes: the constructors build the Coal shape they name, with the sizes given (full lengths),
refuse bad sizes, flat point sets (on which Coal's qhull crashes) and unreadable meshes with typed errors."""

from __future__ import annotations

import os

import coal
import example_robot_data as erd
import numpy as np
import pinocchio as pin
import pytest
import scipy.spatial

from robokit.collision import shapes
from robokit.collision.shapes import (
    box,
    capsule,
    cone,
    convex_hull,
    convex_hull_of,
    cylinder,
    ellipsoid,
    halfspace,
    load_mesh,
    mesh,
    plane,
    sphere,
)
from robokit.errors import DimensionError, InvalidArgument, ModelFileNotFound, ModelLoadError, NonFiniteInput

PANDA_LINK4 = os.path.join(
    erd.getModelPath("panda_description"), "panda_description/meshes/collision/link4.stl"
)


def test_primitives_have_the_sizes_given_as_full_lengths() -> None:
    np.testing.assert_array_equal(box(0.2, 0.4, 0.6).halfSide, [0.1, 0.2, 0.3])
    assert sphere(0.1).radius == 0.1
    for make in (capsule, cylinder, cone):
        s = make(0.05, 0.3)
        assert (s.radius, s.halfLength) == (0.05, 0.15)
    np.testing.assert_array_equal(ellipsoid(0.1, 0.2, 0.3).radii, [0.1, 0.2, 0.3])
    assert sphere(1).radius == 1.0  # integers are lengths too


def test_volumes_match_the_closed_forms() -> None:
    r, h = 0.1, 0.4
    cases = {
        box(0.2, 0.3, 0.4): 0.2 * 0.3 * 0.4,
        sphere(r): 4 / 3 * np.pi * r**3,
        cylinder(r, h): np.pi * r**2 * h,
        capsule(r, h): np.pi * r**2 * h + 4 / 3 * np.pi * r**3,
        cone(r, h): np.pi * r**2 * h / 3,
        ellipsoid(0.1, 0.2, 0.3): 4 / 3 * np.pi * 0.1 * 0.2 * 0.3,
    }
    for shape, volume in cases.items():
        assert shape.computeVolume() == pytest.approx(volume, rel=1e-12), type(shape).__name__


def test_cone_apex_is_at_plus_half_length() -> None:
    c = cone(0.1, 0.4)
    probe = sphere(0.01)
    near_apex = coal.distance(
        c,
        pin.SE3.Identity(),
        probe,
        pin.SE3(np.eye(3), np.array([0, 0, 0.21])),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    near_base = coal.distance(
        c,
        pin.SE3.Identity(),
        probe,
        pin.SE3(np.eye(3), np.array([0, 0, -0.21])),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    assert near_apex == pytest.approx(0.0, abs=1e-9) and near_base == pytest.approx(0.0, abs=1e-9)
    side_top = coal.distance(
        c,
        pin.SE3.Identity(),
        probe,
        pin.SE3(np.eye(3), np.array([0.09, 0, 0.15])),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    assert side_top > 0.05  # the cone is narrow near +z


def test_halfspace_and_plane_are_normalised_and_solid_below() -> None:
    hs = halfspace([0, 0, 2.0], 0.5)
    np.testing.assert_allclose(hs.n, [0, 0, 1])
    assert hs.d == 0.5
    ball = sphere(0.1)
    below = coal.distance(
        hs,
        pin.SE3.Identity(),
        ball,
        pin.SE3(np.eye(3), np.array([0, 0, 0.0])),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    above = coal.distance(
        hs,
        pin.SE3.Identity(),
        ball,
        pin.SE3(np.eye(3), np.array([0, 0, 1.0])),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    assert below < 0 and above == pytest.approx(0.4)
    assert isinstance(plane([1, 0, 0], -1), coal.Plane)
    assert not shapes.is_bounded(hs) and shapes.is_bounded(ball)


def test_convex_hull_keeps_exactly_the_hull_vertices(rng) -> None:
    points = rng.normal(size=(60, 3))
    hull = convex_hull(points)
    expected = points[scipy.spatial.ConvexHull(points).vertices]
    got = shapes.vertices(hull)
    assert len(got) == len(expected)
    assert {tuple(p) for p in np.round(got, 12)} == {tuple(p) for p in np.round(expected, 12)}
    assert hull.computeVolume() == pytest.approx(scipy.spatial.ConvexHull(points).volume, rel=1e-9)
    assert shapes.is_convex(hull)


def test_mesh_and_its_hull(rng) -> None:
    link = load_mesh(PANDA_LINK4)
    assert isinstance(link, coal.BVHModelOBBRSS) and link.num_vertices > 100
    assert not shapes.is_convex(link)
    hull = convex_hull_of(link)
    V = shapes.vertices(link)
    # every mesh vertex is inside the hull (conservative): its support in any direction is not exceeded
    H = shapes.vertices(hull)
    for d in rng.normal(size=(50, 3)):
        assert (V @ d).max() <= (H @ d).max() + 1e-12
    assert convex_hull_of(PANDA_LINK4).num_points == hull.num_points
    scaled = load_mesh(PANDA_LINK4, 2.0)
    np.testing.assert_allclose(shapes.vertices(scaled), 2.0 * V, atol=1e-12)
    tetra = mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    assert (tetra.num_vertices, tetra.num_tris) == (4, 4)
    assert convex_hull_of(tetra).computeVolume() == pytest.approx(1 / 6)
    np.testing.assert_array_equal(shapes.vertices(box(2, 2, 2)).max(axis=0), [1, 1, 1])


@pytest.mark.parametrize(
    "make, error",
    [
        (lambda: box(-0.1, 1, 1), InvalidArgument),
        (lambda: sphere(0.0), InvalidArgument),
        (lambda: sphere(float("nan")), NonFiniteInput),
        (lambda: capsule(0.1, float("inf")), NonFiniteInput),
        (lambda: cylinder(True, 1.0), InvalidArgument),
        (lambda: ellipsoid(0.1, "0.2", 0.3), InvalidArgument),
        (lambda: halfspace([0, 0, 0], 1.0), InvalidArgument),
        (lambda: plane([0, 0, 1], float("nan")), NonFiniteInput),
        (lambda: convex_hull([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), InvalidArgument),
        (lambda: convex_hull([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]), InvalidArgument),  # flat
        (lambda: convex_hull([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3.0]]), InvalidArgument),  # a line
        (lambda: convex_hull(np.zeros((5, 2))), DimensionError),  # a shape error, named as such
        (lambda: convex_hull([["0", "0", "0"]] * 4), InvalidArgument),  # strings are not coordinates
        (lambda: convex_hull(np.eye(4, 3, dtype=bool)), InvalidArgument),
        (lambda: mesh([[0, 0, 0], [1, 0, 0], [0, 1]], [[0, 1, 2]]), InvalidArgument),  # ragged rows
        (lambda: convex_hull([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.nan]]), NonFiniteInput),
        (lambda: mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]]), InvalidArgument),
        (lambda: mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0.0, 1.0, 2.0]]), InvalidArgument),
        (lambda: load_mesh("/no/such/mesh.stl"), ModelFileNotFound),
        (lambda: load_mesh(PANDA_LINK4, -1.0), InvalidArgument),
        (lambda: load_mesh(PANDA_LINK4, "2"), InvalidArgument),
        (lambda: load_mesh(PANDA_LINK4, True), InvalidArgument),
        (lambda: load_mesh(PANDA_LINK4, [[1.0, 1.0], [1.0]]), InvalidArgument),
        (lambda: load_mesh(PANDA_LINK4, (1.0, 2.0)), DimensionError),
        (lambda: shapes.vertices(sphere(0.1)), InvalidArgument),
        (lambda: convex_hull_of(42), InvalidArgument),
    ],
)
def test_bad_inputs_raise_typed_errors(make, error) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error):
        make()


def test_a_flat_mesh_is_refused_before_qhull(tmp_path) -> None:
    flat = mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 1, 2], [1, 2, 3]])
    with pytest.raises(InvalidArgument, match="plane"):
        convex_hull_of(flat)  # Coal's own buildConvexHull segfaults here


def test_an_unreadable_mesh_file_raises_model_load_error(tmp_path) -> None:
    bad = tmp_path / "garbage.stl"
    bad.write_text("not a mesh")
    with pytest.raises(ModelLoadError, match=r"garbage\.stl"):
        load_mesh(bad)


def test_a_nearly_flat_cloud_gets_a_hull_without_crashing(rng) -> None:
    """Coal's own qhull call segfaults on such clouds (z spread 1e-8 of x, y); robokit builds from scipy's."""
    P = rng.normal(size=(50, 3)) * [1.0, 1.0, 1e-8]
    hull = convex_hull(P)
    assert hull.num_points == len(scipy.spatial.ConvexHull(P).vertices)
    d = coal.distance(
        hull,
        pin.SE3.Identity(),
        sphere(0.1),
        pin.SE3(np.eye(3), np.array([0, 0, 1.0])),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    assert d == pytest.approx(0.9, abs=1e-6)
