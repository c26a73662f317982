"""Polygons in the plane and the scene of a translating polygonal robot among polygonal obstacles (§6.2.2).

The body K_r translates without rotating in 𝔼², so its configuration space is 𝒞 = ℝ², the translation t of
its reference point (the errata of §6.2.2: not SE(2)). K_r is given in its own frame, its reference point at
the origin; t + K_r meets an obstacle K_o iff t ∈ K_o ⊕ (−K_r) (the corrected Minkowski construction of the
errata, :func:`robokit.planning.minkowski.c_obstacle`), and 𝒞_obs is the union of these C-obstacles over the
obstacles and over the convex parts of non-convex shapes.

- :class:`Polygon`: a simple polygon, vertices counter-clockwise, validated once at construction (at least 3
  vertices, finite, no repeated consecutive vertex, positive area, not self-intersecting).
- :class:`PolygonScene`: the workspace box, the obstacles and the robot; it computes, once, the C-obstacles,
  the box 𝒞_box of the translations that keep the robot inside the workspace, and the free space
  𝒞_free = 𝒞_box \\ 𝒞_obs (a shapely geometry), whose boundary rings (snapped to a grid of ``SNAP`` × the
  scene's size) are what the combinatorial planners of §6.3.2 read (:mod:`robokit.planning.cells`, :mod:`robokit.planning.visibility` and their textbook
  twins in :mod:`robokit.textbook.combinatorial`).

Convention: 𝒞_free is closed — a translation where the robot touches an obstacle without overlapping it is
free (the semi-free space of [de Berg et al. 2008, ch. 13]); shortest paths slide along the C-obstacles'
boundaries. The union and difference are shapely's (GEOS, floating point): vertices created by the union are
rounded intersections, exact to ~1e-15 relative.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon as _ShapelyPolygon
from shapely.geometry import box as _box
from shapely.geometry.polygon import orient

from robokit import _validate
from robokit.errors import ConfigurationInCollision, InvalidArgument, OutsideLimits

__all__ = ["NOTES_GOAL", "NOTES_START", "SNAP", "Polygon", "PolygonScene", "as_polygon", "notes_scene"]

#: The grid (× the scene's size, at least 1 m) to which the vertices of 𝒞_free are snapped
#: (``shapely.set_precision``): two vertices whose abscissae differ by rounding only get one abscissa, so that
#: an edge that should be vertical is, and the sweep sees one event.
SNAP = 1e-9


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


@dataclass(frozen=True, eq=False)
class Polygon:
    """A simple polygon of the plane: ``vertices`` (k, 2) [m], counter-clockwise, read-only.

    Args:
        vertices: (k, 2) real numbers, k ≥ 3, in counter-clockwise order (the interior on the left of each
            edge), not closed (the last vertex is not the first repeated).
        name: how messages name it (``"obstacle 2"``).

    Raises:
        DimensionError: not (k, 2). NonFiniteInput: NaN or ±inf. InvalidArgument: fewer than 3 vertices, a
            repeated consecutive vertex, zero area, clockwise order (the message says to reverse it), or
            self-intersecting edges (the message gives shapely's reason and the location).
    """

    vertices: np.ndarray
    name: str = "polygon"

    def __post_init__(self) -> None:
        arr = _validate._as_float_array(self.vertices, self.name)  # real numbers, not ragged
        if arr.ndim != 2:
            arr = _validate.matrix(arr, (-1, 2), self.name)  # raises DimensionError
        v = _validate.matrix(arr, (arr.shape[0], 2), self.name).copy()
        if len(v) < 3:
            raise InvalidArgument(f"{self.name}: a polygon needs at least 3 vertices, received {len(v)}")
        if np.any(np.all(v == np.roll(v, -1, axis=0), axis=1)):
            raise InvalidArgument(f"{self.name}: repeated consecutive vertex (an edge of zero length)")
        area = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
        scale = float(np.ptp(v, axis=0).max())
        if abs(area) <= 1e-12 * scale * scale:
            raise InvalidArgument(f"{self.name}: zero area (collinear vertices)")
        if area < 0:
            raise InvalidArgument(
                f"{self.name}: vertices are clockwise (signed area {area:.6g}); give them counter-clockwise "
                "(reverse the order)"
            )
        shape = _ShapelyPolygon(v)
        if not shape.is_valid:
            raise InvalidArgument(f"{self.name}: not a simple polygon ({shapely.is_valid_reason(shape)})")
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    def __len__(self) -> int:
        return len(self.vertices)

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return np.array(self.vertices, dtype=dtype)

    @property
    def convex(self) -> bool:
        """Every turn is to the left (or straight): the polygon is convex."""
        v = self.vertices
        turns = _cross(v, np.roll(v, -1, axis=0), np.roll(v, -2, axis=0))
        scale = float(np.ptp(v, axis=0).max())
        return bool(np.all(turns >= -1e-12 * scale * scale))

    @property
    def area(self) -> float:
        """Area [m²] (> 0: counter-clockwise)."""
        v = self.vertices
        return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))

    def to_shapely(self) -> _ShapelyPolygon:
        """The same polygon as a shapely ``Polygon``."""
        return _ShapelyPolygon(self.vertices)

    def convex_parts(self) -> tuple[Polygon, ...]:
        """Convex polygons whose union is this one: itself if convex, else a constrained Delaunay
        triangulation (shapely ≥ 2.1) whose triangles are merged greedily while the merge stays convex
        (Hertel–Mehlhorn style: at most 4× the minimum number of convex parts)."""
        if self.convex:
            return (self,)
        triangles = shapely.constrained_delaunay_triangles(self.to_shapely())
        parts = [np.asarray(orient(t, 1.0).exterior.coords)[:-1] for t in triangles.geoms]
        merged = True
        while merged:
            merged = False
            for i in range(len(parts)):
                for j in range(i + 1, len(parts)):
                    union = _merge_convex(parts[i], parts[j])
                    if union is not None:
                        parts[i] = union
                        del parts[j]
                        merged = True
                        break
                if merged:
                    break
        return tuple(Polygon(p, name=f"{self.name} part {k}") for k, p in enumerate(parts))


def _merge_convex(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The union of two convex CCW polygons that share a full edge, if convex; else None."""
    na, nb = len(a), len(b)
    for i in range(na):
        p, q = a[i], a[(i + 1) % na]
        for j in range(nb):
            if np.array_equal(b[j], q) and np.array_equal(b[(j + 1) % nb], p):
                ring = [a[(i + 1 + k) % na] for k in range(na)]  # q ... p around a
                ring += [b[(j + 2 + k) % nb] for k in range(nb - 2)]  # b's vertices after p, before q
                r = np.array(ring)
                turns = _cross(r, np.roll(r, -1, axis=0), np.roll(r, -2, axis=0))
                scale = float(np.ptp(r, axis=0).max())
                if np.all(turns > 1e-12 * scale * scale):
                    return r
                if np.all(turns >= -1e-12 * scale * scale):  # collinear vertex left at the seam: drop it
                    return r[np.roll(turns, 1) > 1e-12 * scale * scale]
                return None
    return None


def as_polygon(x: Any, name: str = "polygon") -> Polygon:
    """``x`` as a :class:`Polygon` (a Polygon is returned as it is; an array is validated)."""
    if isinstance(x, Polygon):
        return x
    return Polygon(x, name=name)


@dataclass(frozen=True, eq=False)
class PolygonScene:
    """A translating polygonal robot among polygonal obstacles in a box of the plane (§6.2.2, §6.3.2).

    Args:
        obstacles: the obstacles K_o, each a :class:`Polygon` or (k, 2) CCW vertices [m] (convex or not).
        bounds: the workspace box (x_min, y_min, x_max, y_max) [m]; the robot stays inside it.
        robot: K_r in its own frame (its reference point at the origin), a Polygon or (k, 2) CCW vertices; None
            for a point robot (then 𝒞_obs is the obstacles themselves).

    Attributes (computed once):
        c_obstacles: per obstacle, the tuple of its convex C-obstacle pieces (k, 2) CCW: K_o,i ⊕ (−K_r,j) over
            the convex parts i of the obstacle and j of the robot.
        c_bounds: 𝒞_box = (x_min − min x(K_r), y_min − min y(K_r), x_max − max x(K_r), y_max − max y(K_r)):
            the translations that keep the robot inside the workspace.
        free_space: 𝒞_free = 𝒞_box \\ ∪ C-obstacles, a shapely Polygon or MultiPolygon (empty if none is free).
        rings: the boundary of 𝒞_free as closed polylines (k, 2) (not repeating the first vertex), each
            oriented with 𝒞_free on its left (outer boundaries CCW, holes CW), in the order of the
            components.
        ring_component: the component (index into ``components``) of each ring.
        components: the connected components of 𝒞_free (shapely Polygons).

    Raises:
        InvalidArgument: a bad polygon (see :class:`Polygon`), an empty or inverted box, a robot larger than
            the workspace. DimensionError / NonFiniteInput: bounds not 4 finite numbers.
    """

    obstacles: Sequence[Polygon | np.ndarray]  # a tuple of Polygon once built
    bounds: np.ndarray
    robot: Polygon | np.ndarray | None = None  # a Polygon (or None) once built
    c_obstacles: tuple[tuple[np.ndarray, ...], ...] = field(init=False)
    c_bounds: np.ndarray = field(init=False)
    free_space: Any = field(init=False, repr=False)
    rings: tuple[np.ndarray, ...] = field(init=False, repr=False)
    ring_component: tuple[int, ...] = field(init=False, repr=False)
    components: tuple[Any, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from robokit.planning.minkowski import c_obstacles  # minkowski imports this module

        if isinstance(self.obstacles, (Polygon, np.ndarray)) or not isinstance(self.obstacles, Sequence):
            raise InvalidArgument("obstacles: expected a sequence of polygons (a list of Polygon or (k, 2))")
        obstacles = tuple(as_polygon(o, f"obstacles[{k}]") for k, o in enumerate(self.obstacles))
        b = _validate.vector(self.bounds, 4, "bounds").copy()
        if not (b[0] < b[2] and b[1] < b[3]):
            raise InvalidArgument(f"bounds: expected x_min < x_max and y_min < y_max, received {b.tolist()}")
        robot = None if self.robot is None else as_polygon(self.robot, "robot")
        if robot is None:
            cb = b.copy()
        else:
            lo, hi = robot.vertices.min(axis=0), robot.vertices.max(axis=0)
            cb = np.array([b[0] - lo[0], b[1] - lo[1], b[2] - hi[0], b[3] - hi[1]])
            if not (cb[0] < cb[2] and cb[1] < cb[3]):
                raise InvalidArgument("robot: larger than the workspace box (no translation keeps it inside)")
        pieces = c_obstacles(robot, obstacles)
        box = _box(*cb)
        union = shapely.union_all([_ShapelyPolygon(p) for per in pieces for p in per])
        free = box.difference(union) if not union.is_empty else box
        size = max(1.0, float(np.abs(cb).max()))
        free = shapely.set_precision(free, SNAP * size)  # vertices on a grid: no edge is vertical to 1e-16
        components = tuple(g for g in getattr(free, "geoms", [free]) if not g.is_empty and g.area > 0)
        rings: list[np.ndarray] = []
        owner: list[int] = []
        for c, comp in enumerate(components):
            comp = orient(comp, 1.0)  # exterior CCW, holes CW: the free space on the left of every ring
            for ring in (comp.exterior, *comp.interiors):
                rings.append(np.asarray(ring.coords)[:-1].copy())
                owner.append(c)
        for r in rings:
            r.setflags(write=False)
        b.setflags(write=False)
        cb.setflags(write=False)
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "bounds", b)
        object.__setattr__(self, "robot", robot)
        object.__setattr__(self, "c_obstacles", pieces)
        object.__setattr__(self, "c_bounds", cb)
        object.__setattr__(self, "free_space", free)
        object.__setattr__(self, "rings", tuple(rings))
        object.__setattr__(self, "ring_component", tuple(owner))
        object.__setattr__(self, "components", components)

    @property
    def n_vertices(self) -> int:
        """n of §6.3.2: the number of vertices of the boundary of 𝒞_free."""
        return sum(len(r) for r in self.rings)

    def component_of(self, p: np.ndarray) -> int:
        """The index of the component of 𝒞_free that holds the (validated) point p (closed), or −1."""
        point = shapely.Point(float(p[0]), float(p[1]))
        for c, comp in enumerate(self.components):
            if comp.intersects(point) or comp.distance(point) <= 1e-12:
                return c
        return -1

    def check_point(self, p: Any, name: str = "q") -> np.ndarray:
        """Validate a translation t (2,) [m] a planner starts or ends at, and return it (a copy).

        Raises:
            DimensionError / NonFiniteInput / InvalidArgument: not 2 finite real numbers.
            OutsideLimits: outside 𝒞_box (``joint`` is ``"x"`` or ``"y"``).
            ConfigurationInCollision: t + K_r overlaps an obstacle (t in the interior of its C-obstacle):
                ``pair = ("robot", "obstacles[k]")``.
        """
        t = _validate.vector(p, 2, name).copy()
        cb = self.c_bounds
        for axis, label in enumerate("xy"):
            lo, hi = float(cb[axis]), float(cb[axis + 2])
            if not lo <= t[axis] <= hi:
                raise OutsideLimits(
                    f"{name}: {label} = {t[axis]:.6g} outside the box of the robot's translations [{lo:.6g}, "
                    f"{hi:.6g}]",
                    joint=label,
                    value=float(t[axis]),
                    limits=(lo, hi),
                )
        if self.component_of(t) < 0:
            point = shapely.Point(float(t[0]), float(t[1]))
            for k, per in enumerate(self.c_obstacles):
                if any(_ShapelyPolygon(piece).contains(point) for piece in per):
                    raise ConfigurationInCollision(
                        f"{name}: the robot translated to {t.tolist()} overlaps obstacles[{k}]",
                        pair=("robot", f"obstacles[{k}]"),
                        links=("robot", f"obstacles[{k}]"),
                    )
            raise ConfigurationInCollision(  # pragma: no cover - only rounding at a boundary lands here
                f"{name}: {t.tolist()} is not in the free space",
                pair=("robot", "obstacles"),
                links=("robot", ""),
            )
        return t


#: Start and goal of :func:`notes_scene` [m].
NOTES_START = np.array([1.0, 1.0])
NOTES_GOAL = np.array([8.8, 4.6])
NOTES_START.setflags(write=False)
NOTES_GOAL.setflags(write=False)


def notes_scene(figure: str = "6.2") -> PolygonScene:
    """The scenes of the notes' Figures 6.2 and 6.3 (their pictures are not reproduced in the text; these are
    scenes of the same kind): a wall across the workspace [0, 10] × [0, 6] with an opening between two
    blocks, and an L-shaped robot (an asymmetric body, so that K_o ⊕ (−K_r) ≠ K_o ⊕ K_r, the erratum).

    - ``"6.2"``: the opening (1.6 m) is wider than the robot (1.2 m × 1.0 m): a path exists.
    - ``"6.3"``: the opening (0.8 m) is narrower than the robot in both directions: the C-obstacles of the two
      blocks meet and no path crosses the wall — a complete planner reports that no path exists.

    Start and goal of the figures: :data:`NOTES_START` = (1.0, 1.0) and :data:`NOTES_GOAL` = (8.8, 4.6).
    """
    figure = _validate.choice(figure, ("6.2", "6.3"), "figure")
    gap = 1.6 if figure == "6.2" else 0.8
    low_top = 3.0 - gap / 2
    robot = np.array([[0.0, 0.0], [1.2, 0.0], [1.2, 0.4], [0.4, 0.4], [0.4, 1.0], [0.0, 1.0]])
    robot -= np.array([0.3, 0.3])  # reference point inside the L, not at a symmetry centre
    obstacles = [
        np.array([[4.5, 0.0], [5.5, 0.0], [5.5, low_top], [4.5, low_top]]),  # lower block
        np.array([[4.5, low_top + gap], [5.5, low_top + gap], [5.0, 6.0], [4.5, 6.0]]),  # upper block
        np.array([[2.0, 4.3], [3.2, 4.0], [3.0, 5.2]]),  # a triangle, left
        np.array([[6.8, 1.0], [8.0, 1.2], [8.2, 2.2], [7.4, 2.6], [6.9, 2.0]]),  # a pentagon, right
    ]
    return PolygonScene(obstacles, np.array([0.0, 0.0, 10.0, 6.0]), robot)
