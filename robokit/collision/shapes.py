"""Shapes of Chapter 7: thin, validated constructors of Coal geometries.

Every function returns the Coal object itself (``coal.Box``, ``coal.Convex``, ...), so the result can go
straight into ``coal.collide``, a ``pin.GeometryObject`` or any robokit function; robokit adds only the checks
that Coal leaves out (Coal accepts negative radii, and its qhull crashes the interpreter on flat point sets).

Lengths are **full** lengths, as in URDF: ``box(0.2, 0.4, 0.6)`` is 0.2 m wide along x; capsules, cylinders
and cones have their axis along the local z and are centred on the origin (the cone's apex is at z = +length/2).

- :func:`box`, :func:`sphere`, :func:`capsule`, :func:`cylinder`, :func:`cone`, :func:`ellipsoid`   primitives
- :func:`halfspace` (the solid side is n·x ≤ d), :func:`plane` (the surface n·x = d)   unbounded shapes
- :func:`convex_hull`  convex polytope of a point cloud (qhull); :func:`convex_hull_of` that of a shape or mesh
- :func:`mesh`, :func:`load_mesh`  triangle meshes (``coal.BVHModelOBBRSS``), in code or from a file
- :func:`vertices`  the vertices of a polytope or mesh; :func:`is_convex`, :func:`is_bounded`, :func:`spans_volume`
"""

from __future__ import annotations

import os
from typing import Any

import coal
import numpy as np
import scipy.spatial

from robokit import _validate
from robokit.errors import InvalidArgument, ModelFileNotFound, ModelLoadError

__all__ = [
    "BOX_CORNERS",
    "CONVEX_TYPES",
    "box",
    "capsule",
    "cone",
    "convex_hull",
    "convex_hull_of",
    "cylinder",
    "ellipsoid",
    "halfspace",
    "is_bounded",
    "is_convex",
    "load_mesh",
    "mesh",
    "plane",
    "spans_volume",
    "sphere",
    "vertices",
]

#: Coal classes that are convex sets (GJK and Frank-Wolfe apply to them directly).
CONVEX_TYPES: tuple[type, ...] = (
    coal.Box,
    coal.Sphere,
    coal.Capsule,
    coal.Cylinder,
    coal.Cone,
    coal.Ellipsoid,
    coal.ConvexBase,
    coal.Halfspace,
)

#: The 8 corners of the cube [−1, 1]³ (x slowest): a box's corners are BOX_CORNERS · halfSide.
BOX_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
BOX_CORNERS.setflags(write=False)

#: A point set whose smallest principal extent is below this fraction of its largest is flat (no volume).
_FLATNESS = 1e-9


def _length(x: Any, name: str) -> float:
    return _validate.scalar(x, f"{name} [m]", positive=True)


def box(length_x: float, length_y: float, length_z: float) -> coal.Box:
    """Box centred on the origin with **full** side lengths [m] along x, y, z (``.halfSide`` holds halves)."""
    return coal.Box(
        _length(length_x, "length_x"), _length(length_y, "length_y"), _length(length_z, "length_z")
    )


def sphere(radius: float) -> coal.Sphere:
    """Ball of ``radius`` [m] centred on the origin."""
    return coal.Sphere(_length(radius, "radius"))


def capsule(radius: float, length: float) -> coal.Capsule:
    """Segment of ``length`` [m] along z, centred on the origin, swept by a ball of ``radius`` [m]."""
    return coal.Capsule(_length(radius, "radius"), _length(length, "length"))


def cylinder(radius: float, length: float) -> coal.Cylinder:
    """Cylinder of ``radius`` [m] and **full** ``length`` [m] along z, centred on the origin."""
    return coal.Cylinder(_length(radius, "radius"), _length(length, "length"))


def cone(radius: float, length: float) -> coal.Cone:
    """Cone of base ``radius`` [m] and height ``length`` [m] along z: base at z = −length/2, apex at +length/2."""
    return coal.Cone(_length(radius, "radius"), _length(length, "length"))


def ellipsoid(radius_x: float, radius_y: float, radius_z: float) -> coal.Ellipsoid:
    """Ellipsoid with semi-axes [m] along x, y, z, centred on the origin."""
    return coal.Ellipsoid(
        _length(radius_x, "radius_x"), _length(radius_y, "radius_y"), _length(radius_z, "radius_z")
    )


def _unit_normal(normal: Any) -> np.ndarray:
    n = _validate.vector(normal, 3, "normal")
    norm = float(np.linalg.norm(n))
    if not norm > 1e-12:
        raise InvalidArgument(f"normal must be a non-zero 3-vector, got {n.tolist()}")
    return n / norm


def halfspace(normal: Any, offset: float) -> coal.Halfspace:
    """The solid half-space {x | n·x ≤ d} with n = normal/‖normal‖ and d = ``offset`` [m] along n.

    ``halfspace([0, 0, 1], 0)`` is the ground below z = 0: a floor on which robots stand.
    """
    return coal.Halfspace(_unit_normal(normal), _validate.scalar(offset, "offset [m]"))


def plane(normal: Any, offset: float) -> coal.Plane:
    """The infinitely thin plane {x | n·x = d} (n normalised): both sides are free space."""
    return coal.Plane(_unit_normal(normal), _validate.scalar(offset, "offset [m]"))


def _points(points: Any, name: str) -> np.ndarray:
    """An (N, 3) array of points [m], a copy (:func:`robokit._validate.points`)."""
    return np.array(_validate.points(points, name, single=False))


def spans_volume(points: np.ndarray) -> bool:
    """Whether 4 or more points (N, 3) span a solid: their smallest principal extent is not negligible
    (below 1e-9 of the largest) next to their largest — qhull needs it."""
    if len(points) < 4:
        return False
    extents = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return bool(extents[-1] > _FLATNESS * max(extents[0], 1e-300))


def _check_volume(P: np.ndarray, name: str) -> None:
    if not spans_volume(P):
        raise InvalidArgument(
            f"{name}: the {len(P)} points are fewer than 4, or lie on a plane or a line: their convex hull "
            "has no volume"
        )


def convex_hull(points: Any) -> coal.ConvexBase:
    """Convex polytope: the convex hull of ``points`` (N, 3) [m], computed by qhull (through scipy).

    The ``coal.Convex`` is built from scipy's hull (its vertices and outward-oriented triangles), never by
    Coal's own qhull call, which crashes the interpreter on flat and nearly flat point sets.

    Raises:
        InvalidArgument: fewer than 4 points, or points on one plane or line (no volume).
        NonFiniteInput: NaN or infinity in ``points``.
    """
    P = _points(points, "points")
    _check_volume(P, "points")
    try:
        hull = scipy.spatial.ConvexHull(P)
    except scipy.spatial.QhullError as exc:
        raise InvalidArgument(f"points: qhull finds no solid hull: {str(exc).splitlines()[0]}") from exc
    local = {int(v): i for i, v in enumerate(hull.vertices)}
    V = P[hull.vertices]
    cloud, triangles = coal.StdVec_Vec3s(), coal.StdVec_Triangle()
    for p in V:
        cloud.append(p)
    for simplex, plane in zip(hull.simplices, hull.equations, strict=True):
        a, b, c = (local[int(i)] for i in simplex)
        if np.cross(V[b] - V[a], V[c] - V[a]) @ plane[:3] < 0:  # orient every face outwards
            b, c = c, b
        triangles.append(coal.Triangle(a, b, c))
    return coal.Convex(cloud, triangles)


def mesh(vertices: Any, triangles: Any) -> coal.BVHModelOBBRSS:
    """Triangle mesh from ``vertices`` (N, 3) [m] and ``triangles`` (M, 3) vertex indices.

    The mesh may be non-convex; Coal checks it with its bounding-volume hierarchy (OBB + RSS nodes).
    """
    V = _points(vertices, "vertices")
    T = np.asarray(triangles)
    if T.ndim != 2 or T.shape[1] != 3 or len(T) == 0 or not np.issubdtype(T.dtype, np.integer):
        raise InvalidArgument(
            f"triangles: expected a non-empty (M, 3) integer array, got {T.dtype} {T.shape}"
        )
    if T.min() < 0 or T.max() >= len(V):
        raise InvalidArgument(f"triangles: vertex indices must lie in [0, {len(V) - 1}]")
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(T), len(V))
    bvh.addVertices(V)
    bvh.addTriangles(T.astype(np.int64))
    bvh.endModel()
    return bvh


def load_mesh(path: str | os.PathLike[str], scale: float | Any = 1.0) -> coal.BVHModelOBBRSS:
    """Triangle mesh read from a file (STL, OBJ, DAE, ... via assimp), scaled by ``scale`` (a float or 3 floats).

    Raises:
        ModelFileNotFound: no file at ``path``.
        ModelLoadError: the file cannot be read as a mesh.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ModelFileNotFound(f"mesh file not found: {path!r}")
    if isinstance(scale, (list, tuple)) or (isinstance(scale, np.ndarray) and scale.ndim > 0):
        s = _validate.vector(scale, 3, "scale")  # 3 numbers (ragged or non-numeric sequences refused)
    else:
        s = np.full(3, _validate.scalar(scale, "scale"))  # one number (a bool or a string is refused there)
    if not np.all(s > 0):
        raise InvalidArgument(f"scale must be positive, got {s.tolist()}")
    try:
        return coal.MeshLoader().load(path, s)
    except ValueError as exc:
        first = str(exc).split("message: ", 1)[-1].split("\n")[:2]
        raise ModelLoadError(f"cannot read mesh {path!r}: {' '.join(first).strip()}") from exc


def vertices(shape: coal.CollisionGeometry) -> np.ndarray:
    """Vertices (N, 3) [m] in the shape's frame: the 8 corners of a box, a polytope's points, a mesh's vertices.

    Raises:
        InvalidArgument: for shapes with curved boundaries or unbounded ones (they have no vertices).
    """
    if isinstance(shape, coal.Box):
        return BOX_CORNERS * np.asarray(shape.halfSide)
    if isinstance(shape, coal.ConvexBase):
        return np.array(shape.points(), dtype=float)
    if isinstance(shape, coal.BVHModelBase):
        return np.array(shape.vertices(), dtype=float)
    raise InvalidArgument(
        f"{type(shape).__name__} has no vertices (only boxes, convex polytopes and meshes do)"
    )


def convex_hull_of(shape: coal.CollisionGeometry | str | os.PathLike[str]) -> coal.ConvexBase:
    """Convex hull of a mesh (a ``coal.BVHModel`` or a mesh file), a polytope or a box.

    The hull contains the shape, so a configuration free for the hull is free for the shape (conservative).
    Computed through :func:`convex_hull`, which refuses flat meshes instead of crashing in qhull.
    """
    if isinstance(shape, (str, os.PathLike)):
        shape = load_mesh(shape)
    if not isinstance(shape, coal.CollisionGeometry):
        raise InvalidArgument(f"expected a Coal shape or a mesh path, got {type(shape).__name__}")
    return convex_hull(vertices(shape))


def is_convex(shape: coal.CollisionGeometry) -> bool:
    """True for the shapes GJK and Frank-Wolfe handle as they are (every Coal primitive and polytope)."""
    return isinstance(shape, CONVEX_TYPES)


def is_bounded(shape: coal.CollisionGeometry) -> bool:
    """False for half-spaces and planes (their bounding volumes are infinite)."""
    return not isinstance(shape, (coal.Halfspace, coal.Plane))
