"""Errata of Chapter 7 (collision detection) and of §6.2 (obstacles, Minkowski sum), found by computation.

The ``printed_*`` functions transcribe what Chapter 7 and §6.2 print, in plain numpy / scipy / Coal: the
configuration obstacle 𝒞_obs of §6.2.1, the Minkowski sum K_r + K_o of §6.2.2, the "children of the same
node" rule of the dynamic tree (§7.1.3), the narrow-phase problem with the mesh faces as constraints (§7.2.1)
and the Minimum-Norm-Point problem (§7.2.2). The ``corrected_*`` functions are the corrections. Each erratum
of :data:`ERRATA` measures both against the ground truth on the same random inputs:

- Coal (``coal.collide``, ``coal.distance`` with signed distance) for collision and distance of convex
  shapes;
- exact geometry where it exists in closed form (the signed distance of two axis-aligned boxes, the distance
  of an axis-aligned box to a union of boxes), scipy (``ConvexHull``) for polygons and hulls;
- ProxSuite (``proxqp.dense``) to solve the printed quadratic programs as printed.

Four entries are errors (§6.2.2's SE(2) and K_r + K_o, §7.1.3's "same node", §7.2.2's missing ½), the
others remarks, right as printed under a hypothesis they state: ideal links (§6.2.1), touching, not
penetrating shapes (§7.2.1, where "in contact" means intersecting), convex shapes (§7.2.1's meshes, §7.2.3).

A remark that no computation can check (the index typo of §6.2.1's S_q) is folded into the erratum of the same
formula and says that it is reading-based. Everything is built at run time from the seeded generator; the
only model read from disk is Panda's collision geometry (example-robot-data, collision meshes only, cached),
for §6.2.1.

Conventions: points and translations in [m]; a 2-D shape of §6.2.2 is a prism over a convex polygon (CCW
vertices (k, 2)) so that Coal can treat it; a mesh is (vertices (n, 3), triangles (m, 3)) with triangles wound
counter-clockwise seen from outside.
"""

from __future__ import annotations

import functools
import itertools
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import proxsuite
from scipy.spatial import ConvexHull

from robokit.errata import EmptySample, Erratum, max_error
from robokit.errors import InvalidArgument

__all__ = [
    "ERRATA",
    "L_PARTS",
    "L_POLYGON",
    "TreeNode",
    "aabb_signed_distance",
    "box_mesh",
    "build_median_split_tree",
    "corrected_c_obs_pairs",
    "corrected_configuration_space",
    "corrected_minkowski_obstacle",
    "corrected_mnp_value",
    "corrected_tree_candidate_pairs",
    "face_halfspaces",
    "frank_wolfe",
    "in_c_obs",
    "in_polygon",
    "l_prism_mesh",
    "narrow_phase_qp",
    "polygon_prism_mesh",
    "printed_c_obs_pairs",
    "printed_configuration_space",
    "printed_minkowski_obstacle",
    "printed_mnp_value",
    "printed_tree_candidate_pairs",
]

_I3 = np.eye(3)


# ---------------------------------------------------------------------------------------------------------
# Geometry helpers (Coal, meshes, half-spaces)
# ---------------------------------------------------------------------------------------------------------


def _placement(p: Any, R: np.ndarray = _I3) -> coal.Transform3s:
    return coal.Transform3s(np.asarray(R, dtype=float), np.asarray(p, dtype=float))


def _vec3s(points: np.ndarray) -> coal.StdVec_Vec3s:
    out = coal.StdVec_Vec3s()
    for p in np.asarray(points, dtype=float):
        out.append(p)
    return out


def _convex_hull_shape(points: np.ndarray) -> coal.Convex:
    """Coal's convex hull (qhull) of points (n, 3)."""
    return coal.ConvexBase.convexHull(_vec3s(points), True, "Qt")


def _mesh_as_convex(vertices: np.ndarray, triangles: np.ndarray) -> coal.Convex:
    """The mesh handed to Coal as a ``Convex`` as it is (no hull taken): what GJK gets to see of it."""
    tris = coal.StdVec_Triangle()
    for a, b, c in np.asarray(triangles, dtype=int):
        tris.append(coal.Triangle(int(a), int(b), int(c)))
    return coal.Convex(_vec3s(vertices), tris)


def _signed_distance(
    s1: coal.CollisionGeometry, T1: coal.Transform3s, s2: coal.CollisionGeometry, T2: coal.Transform3s
) -> float:
    """Coal's signed distance [m] (negative: penetration depth) between two convex shapes."""
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    return float(coal.distance(s1, T1, s2, T2, req, coal.DistanceResult()))


def _collide(
    s1: coal.CollisionGeometry, T1: coal.Transform3s, s2: coal.CollisionGeometry, T2: coal.Transform3s
) -> bool:
    return bool(coal.collide(s1, T1, s2, T2, coal.CollisionRequest(), coal.CollisionResult()))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniform random rotation (3, 3): QR of a Gaussian matrix with the sign fixed."""
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def polygon_prism_mesh(polygon: np.ndarray, z0: float, z1: float) -> tuple[np.ndarray, np.ndarray]:
    """Triangle mesh of the prism polygon × [z0, z1], outward-facing (CCW seen from outside).

    Args:
        polygon: (k, 2) vertices, counter-clockwise, simple, star-shaped about vertex 0 (the caps are fanned
            from it): convex polygons and the L of :func:`l_prism_mesh` are.
        z0, z1: bottom and top heights [m], z0 < z1.

    Returns:
        vertices (2k, 3) (bottom ring then top ring) and triangles (4k − 4, 3) of vertex indices.
    """
    poly = np.asarray(polygon, dtype=float)
    k = len(poly)
    vertices = np.vstack([np.column_stack([poly, np.full(k, z0)]), np.column_stack([poly, np.full(k, z1)])])
    tris = []
    for a in range(k):
        b = (a + 1) % k
        tris += [(a, b, k + b), (a, k + b, k + a)]  # side quad of edge a → b: normal e × ẑ points out
    for a in range(1, k - 1):
        tris += [(k, k + a, k + a + 1), (0, a + 1, a)]  # top cap (normal +z), bottom cap (normal −z)
    return vertices, np.array(tris, dtype=int)


def box_mesh(
    half_sides: np.ndarray, R: np.ndarray = _I3, p: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Triangle mesh (8 vertices, 12 triangles) of the box of ``half_sides`` (3,) [m] placed at (R, p)."""
    hx, hy, hz = np.asarray(half_sides, dtype=float)
    vertices, tris = polygon_prism_mesh(np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]), -hz, hz)
    return vertices @ np.asarray(R).T + (np.zeros(3) if p is None else np.asarray(p, dtype=float)), tris


#: The L-shaped prism of §7.2.1's erratum (× [0, 1] in z): the union of the boxes [0, 2]×[0, 1]×[0, 1] and
#: [0, 1]×[1, 2]×[0, 1].
L_POLYGON = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]])
#: Its two convex parts, as (centre, half sides) of axis-aligned boxes [m].
L_PARTS = (
    (np.array([1.0, 0.5, 0.5]), np.array([1.0, 0.5, 0.5])),
    (np.array([0.5, 1.5, 0.5]), np.array([0.5, 0.5, 0.5])),
)


def l_prism_mesh() -> tuple[np.ndarray, np.ndarray]:
    """The non-convex L-shaped prism ``L_POLYGON`` × [0, 1] as a closed mesh (12 vertices, 20 triangles)."""
    return polygon_prism_mesh(L_POLYGON, 0.0, 1.0)


def face_halfspaces(vertices: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """§7.2.1: one row per face of the mesh: A (m, 3) the unit outward normals nₖ, b (m,) with bₖ = nₖ·vₖ [m].

    {x | A x ≤ b} is the intersection of the half-spaces behind every face: the solid itself if and only if
    the mesh bounds a convex polytope.
    """
    v = np.asarray(vertices, dtype=float)[np.asarray(triangles, dtype=int)]  # (m, 3 corners, 3)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.einsum("ij,ij->i", n, v[:, 0])


def narrow_phase_qp(
    A1: np.ndarray, b1: np.ndarray, A2: np.ndarray, b2: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray]:
    """§7.2.1 as printed: min_{x₁, x₂} ½‖x₁ − x₂‖² s.t. A₁x₁ ≤ b₁, A₂x₂ ≤ b₂, solved by ProxSuite (dense).

    Returns the optimal value ½‖x₁ − x₂‖² [m²] and a minimiser x₁, x₂ (3,) each.
    """
    n1, n2 = len(b1), len(b2)
    H = np.block([[_I3, -_I3], [-_I3, _I3]])
    C = np.zeros((n1 + n2, 6))
    C[:n1, :3], C[n1:, 3:] = A1, A2
    qp = proxsuite.proxqp.dense.QP(6, 0, n1 + n2)
    qp.settings.eps_abs = 1e-11
    qp.settings.eps_rel = 0.0
    qp.settings.verbose = False
    qp.init(H, np.zeros(6), None, None, C, None, np.concatenate([b1, b2]))
    qp.solve()
    x = np.array(qp.results.x)
    return 0.5 * float(np.sum((x[:3] - x[3:]) ** 2)), x[:3], x[3:]


def aabb_signed_distance(c1: np.ndarray, h1: np.ndarray, c2: np.ndarray, h2: np.ndarray) -> float:
    """Exact signed distance [m] of two axis-aligned boxes (centres c, half sides h, (3,) each).

    Separated: the norm of the per-axis gaps; overlapping: minus the penetration depth, the smallest overlap
    along an axis (the shortest translation that separates two axis-aligned boxes is along an axis).
    """
    overlap = np.asarray(h1) + np.asarray(h2) - np.abs(np.asarray(c2) - np.asarray(c1))
    if (overlap > 0).all():
        return -float(overlap.min())
    return float(np.linalg.norm(np.maximum(-overlap, 0.0)))


def frank_wolfe(support: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, iterations: int) -> np.ndarray:
    """§7.2.3: Frank-Wolfe on min_{x∈𝒟} ½‖x‖², given only the support point s(d) = argmin_{y∈𝒟} ⟨y, d⟩.

    Step 1: ∇f(xₖ) = xₖ; step 2: sₖ = s(xₖ); step 3: xₖ₊₁ = xₖ + γ(sₖ − xₖ) with the exact line search
    γ = clip(⟨xₖ, xₖ − sₖ⟩ / ‖xₖ − sₖ‖², 0, 1) (the notes only say "towards sₖ"). Returns the last iterate
    (3,).
    """
    x = np.asarray(x0, dtype=float)
    for _ in range(iterations):
        s = support(x)
        step = x - s
        denom = float(step @ step)
        if denom == 0.0:
            break
        x = x - min(max(float(x @ step) / denom, 0.0), 1.0) * step
    return x


# ---------------------------------------------------------------------------------------------------------
# §6.2.1: the configuration obstacle 𝒞_obs
# ---------------------------------------------------------------------------------------------------------


def printed_c_obs_pairs(model: pin.Model, geom_model: pin.GeometryModel) -> list[tuple[int, int]]:
    """§6.2.1 as printed: the pairs of bodies whose intersection puts q in 𝒞_obs.

    "∃ i ≠ j ≤ M, φᵢ(Kᵢ°) ∩ φⱼ(Kⱼ°) ≠ ∅" (auto-collision: every pair of distinct moving bodies) "or ∃ i ≤ M,
    j > M, φᵢ(Kᵢ°) ∩ Kⱼ° ≠ ∅" (environment: a moving body and a fixed one). A body is the geometry carried by
    one joint (geometries on the same joint are one rigid body); geometries on the universe (joint 0) are the
    fixed Kⱼ°, j > M. Returns pairs of geometry indices. ``model`` is unused by the print (same signature as
    :func:`corrected_c_obs_pairs`).
    """
    del model
    joints = [g.parentJoint for g in geom_model.geometryObjects]
    return [
        (a, b)
        for a, b in itertools.combinations(range(len(joints)), 2)
        if joints[a] != joints[b] and max(joints[a], joints[b]) > 0
    ]


def corrected_c_obs_pairs(model: pin.Model, geom_model: pin.GeometryModel) -> list[tuple[int, int]]:
    """The printed pairs without those of two bodies joined by a joint (parent and child in the tree).

    Two bodies joined by a joint touch along it by construction; 𝒞_obs is defined over a set P of collision
    pairs that leaves them out (Pinocchio/SRDF ``disable_collisions ... reason="Adjacent"``). Returns pairs of
    geometry indices.
    """
    joints = [g.parentJoint for g in geom_model.geometryObjects]
    parents = model.parents
    return [
        (a, b)
        for a, b in printed_c_obs_pairs(model, geom_model)
        if parents[joints[a]] != joints[b] and parents[joints[b]] != joints[a]
    ]


def in_c_obs(
    model: pin.Model,
    geom_model: pin.GeometryModel,
    q: np.ndarray,
    pairs: Sequence[tuple[int, int]],
) -> list[tuple[int, int]]:
    """The pairs of ``pairs`` whose geometries intersect at q (q ∈ 𝒞_obs iff the list is not empty), by
    Coal."""
    data, geom_data = model.createData(), geom_model.createData()
    pin.updateGeometryPlacements(model, data, geom_model, geom_data, q)
    objs = geom_model.geometryObjects
    return [
        (a, b)
        for a, b in pairs
        if _collide(objs[a].geometry, geom_data.oMg[a], objs[b].geometry, geom_data.oMg[b])
    ]


@functools.cache
def _panda_collision() -> tuple[pin.Model, pin.GeometryModel, np.ndarray]:
    """Panda's kinematics and collision geometry (example-robot-data; no visual meshes) and its SRDF posture
    ``default``."""
    from example_robot_data import getModelPath
    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS["panda"]
    relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    root = getModelPath(relative)
    urdf = os.path.join(root, relative)
    model = pin.buildModelFromUrdf(urdf)
    package_dirs = [root, os.path.join(getModelPath("panda_description"), "..", "..")]
    geom_model = pin.buildGeomFromUrdf(model, urdf, pin.COLLISION, package_dirs=package_dirs)
    srdf = os.path.join(root, loader.path, loader.srdf_subpath, loader.srdf_filename)
    pin.loadReferenceConfigurations(model, srdf, False)
    return model, geom_model, np.array(model.referenceConfigurations[loader.ref_posture])


# ---------------------------------------------------------------------------------------------------------
# §6.2.2: translating a rigid body in 𝔼²
# ---------------------------------------------------------------------------------------------------------


def printed_configuration_space() -> pin.LieGroup:
    """§6.2.2 as printed: "The configuration space is SE(2)" (for a body translated without rotating)."""
    return pin.liegroups.SE2()


def corrected_configuration_space() -> pin.LieGroup:
    """The configuration space of a body translated without rotating in 𝔼²: its translation t ∈ ℝ²."""
    return pin.liegroups.R2()


def _hull_2d(points: np.ndarray) -> np.ndarray:
    """Vertices (k, 2) of the convex hull of 2-D points, counter-clockwise (scipy/qhull)."""
    return points[ConvexHull(points).vertices]


def printed_minkowski_obstacle(robot: np.ndarray, obstacle: np.ndarray) -> np.ndarray:
    """§6.2.2 as printed: K_r + K_o = {x + y | x ∈ K_r, y ∈ K_o}, for convex polygons (vertices (k, 2)).

    Returns the CCW vertices of the sum (the hull of the pairwise vertex sums).
    """
    return _hull_2d((np.asarray(robot)[:, None, :] + np.asarray(obstacle)[None, :, :]).reshape(-1, 2))


def corrected_minkowski_obstacle(robot: np.ndarray, obstacle: np.ndarray) -> np.ndarray:
    """The translations t that make t + K_r meet K_o: K_o ⊕ (−K_r) = {y − x | x ∈ K_r, y ∈ K_o}.

    K_r is given in its own frame (its reference point at the origin), as vertices (k, 2). Returns CCW
    vertices.
    """
    return _hull_2d((np.asarray(obstacle)[None, :, :] - np.asarray(robot)[:, None, :]).reshape(-1, 2))


def in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Membership (n,) bool of 2-D points (n, 2) in a convex polygon (vertices (k, 2)), closed.

    By the facet equations of scipy's ``ConvexHull`` (n·x + c ≤ 0 inside, unit outward n): exact up to
    rounding, which only matters within ~1e-12 [m] of the boundary.
    """
    eq = ConvexHull(polygon).equations
    return np.all(np.asarray(points) @ eq[:, :2].T + eq[:, 2] <= 1e-12, axis=1)


def _random_convex_polygon(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    return _hull_2d(rng.uniform(lo, hi, (n, 2)))


# ---------------------------------------------------------------------------------------------------------
# §7.1.3: the dynamic tree
# ---------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TreeNode:
    """A node of a bounding-volume tree: the AABB (lo, hi) (3,) of all its objects [m]; a leaf holds
    objects."""

    lo: np.ndarray
    hi: np.ndarray
    objects: tuple[int, ...] = ()
    left: TreeNode | None = None
    right: TreeNode | None = None

    @property
    def is_leaf(self) -> bool:
        return self.left is None

    @property
    def children(self) -> tuple[TreeNode, TreeNode]:
        """(left, right) of an inner node (a node is a leaf or has both)."""
        if self.left is None or self.right is None:
            raise InvalidArgument("TreeNode.children: a leaf has no children")
        return self.left, self.right


def build_median_split_tree(lo: np.ndarray, hi: np.ndarray, leaf_size: int = 4) -> TreeNode:
    """A binary AABB tree of the objects with AABBs (lo, hi) (n, 3): each node splits its objects in two
    halves at the median of their centres along the axis where the centres spread most, down to leaves of at
    most ``leaf_size`` objects. Every object is in exactly one leaf (§7.1.3's "exactly one subpart")."""

    def build(idx: np.ndarray) -> TreeNode:
        box_lo, box_hi = lo[idx].min(axis=0), hi[idx].max(axis=0)
        if len(idx) <= leaf_size:
            return TreeNode(box_lo, box_hi, tuple(int(i) for i in idx))
        centres = 0.5 * (lo[idx] + hi[idx])
        axis = int(np.argmax(centres.max(axis=0) - centres.min(axis=0)))
        order = idx[np.argsort(centres[:, axis], kind="stable")]
        half = len(order) // 2
        return TreeNode(box_lo, box_hi, left=build(order[:half]), right=build(order[half:]))

    return build(np.arange(len(lo)))


def _overlap(lo1: np.ndarray, hi1: np.ndarray, lo2: np.ndarray, hi2: np.ndarray) -> bool:
    return bool((lo1 <= hi2).all() and (lo2 <= hi1).all())


def _leaves(node: TreeNode) -> list[TreeNode]:
    if node.is_leaf:
        return [node]
    left, right = node.children
    return _leaves(left) + _leaves(right)


def printed_tree_candidate_pairs(tree: TreeNode, lo: np.ndarray, hi: np.ndarray) -> set[tuple[int, int]]:
    """§7.1.3 as printed: "two objects are colliding only if they are children of the same node": the pairs of
    objects of one leaf whose AABBs overlap (those are the narrow-phase tests)."""
    return {
        (min(a, b), max(a, b))
        for leaf in _leaves(tree)
        for a, b in itertools.combinations(leaf.objects, 2)
        if _overlap(lo[a], hi[a], lo[b], hi[b])
    }


def corrected_tree_candidate_pairs(tree: TreeNode, lo: np.ndarray, hi: np.ndarray) -> set[tuple[int, int]]:
    """The tree traversal: two objects can collide only if their AABBs overlap, hence only if the volumes of
    every pair of nodes holding them overlap. Descend into the pairs of nodes (own subtree and across
    subtrees) whose AABBs overlap; return the object pairs with overlapping AABBs found that way."""
    out: set[tuple[int, int]] = set()

    def cross(m: TreeNode, n: TreeNode) -> None:
        if not _overlap(m.lo, m.hi, n.lo, n.hi):
            return
        if m.is_leaf and n.is_leaf:
            for a in m.objects:
                for b in n.objects:
                    if _overlap(lo[a], hi[a], lo[b], hi[b]):
                        out.add((min(a, b), max(a, b)))
        elif m.is_leaf:
            for child in n.children:
                cross(m, child)
        else:
            for child in m.children:
                cross(child, n)

    def own(n: TreeNode) -> None:
        if n.is_leaf:
            for a, b in itertools.combinations(n.objects, 2):
                if _overlap(lo[a], hi[a], lo[b], hi[b]):
                    out.add((min(a, b), max(a, b)))
            return
        left, right = n.children
        own(left)
        own(right)
        cross(left, right)

    own(tree)
    return out


def _random_box_scene(
    rng: np.random.Generator, n: int, size: float
) -> tuple[list[tuple[coal.Box, coal.Transform3s]], np.ndarray, np.ndarray]:
    """n randomly rotated boxes (half sides U(0.05, 0.25) [m]) with centres uniform in [0, size]³; returns the
    (shape, placement) pairs and their world AABBs lo, hi (n, 3)."""
    objs, lo, hi = [], np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        h, R, c = rng.uniform(0.05, 0.25, 3), _random_rotation(rng), rng.uniform(0.0, size, 3)
        objs.append((coal.Box(*(2 * h)), _placement(c, R)))
        extent = np.abs(R) @ h
        lo[i], hi[i] = c - extent, c + extent
    return objs, lo, hi


# ---------------------------------------------------------------------------------------------------------
# §7.2.2: the Minimum-Norm-Point problem
# ---------------------------------------------------------------------------------------------------------


def _min_norm_point_of_hull(points: np.ndarray) -> np.ndarray:
    """argmin_{x ∈ conv(points)} ‖x‖ for points (n, 3), as the QP over the simplex of weights λ (ProxSuite):
    min ½‖Pᵀλ‖² s.t. Σλ = 1, λ ≥ 0."""
    P = np.asarray(points, dtype=float)
    n = len(P)
    qp = proxsuite.proxqp.dense.QP(n, 1, n)
    qp.settings.eps_abs = 1e-12
    qp.settings.eps_rel = 0.0
    qp.settings.verbose = False
    qp.init(P @ P.T, np.zeros(n), np.ones((1, n)), np.ones(1), np.eye(n), np.zeros(n), np.full(n, 1.0))
    qp.solve()
    # ProxSuite's last digits vary from call to call (vectorised reductions); polish on the active set
    # {λᵢ > 0}, where the minimiser solves an equality-constrained least-squares problem, so that the
    # measured numbers are the same for the same seed
    active = np.flatnonzero(np.asarray(qp.results.x) > 1e-9)
    A = P[active]
    k = len(active)
    kkt = np.block([[A @ A.T, np.ones((k, 1))], [np.ones((1, k)), np.zeros((1, 1))]])
    lam = np.linalg.lstsq(kkt, np.r_[np.zeros(k), 1.0], rcond=None)[0][:k]
    return lam @ A


def printed_mnp_value(difference_points: np.ndarray) -> float:
    """§7.2.2 as printed, right-hand side: min_{x∈𝒟} ‖x‖² [m²], 𝒟 = conv(difference_points (n, 3))."""
    x = _min_norm_point_of_hull(difference_points)
    return float(x @ x)


def corrected_mnp_value(difference_points: np.ndarray) -> float:
    """The corrected right-hand side min_{x∈𝒟} ½‖x‖² [m²] (the same ½ as on the left)."""
    return 0.5 * printed_mnp_value(difference_points)


# ---------------------------------------------------------------------------------------------------------
# Checks: each returns (printed_error, corrected_error)
# ---------------------------------------------------------------------------------------------------------


def _check_c_obs_adjacent_bodies(rng: np.random.Generator) -> tuple[float, float]:
    model, geom_model, q_default = _panda_collision()
    printed_pairs = printed_c_obs_pairs(model, geom_model)
    corrected_pairs = set(corrected_c_obs_pairs(model, geom_model))
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    samples = [q_default] + [rng.uniform(lo, hi) for _ in range(29)]
    hits = [set(in_c_obs(model, geom_model, q, printed_pairs)) for q in samples]
    always = set.intersection(*hits)  # pairs in contact in every sampled configuration (measured)

    def wrongly_in_c_obs(pairs: set[tuple[int, int]]) -> float:
        # in 𝒞_obs by the definition, but only through pairs that are in contact whatever q is
        return float(np.mean([bool(h & pairs) and (h & pairs) <= always for h in hits]))

    return wrongly_in_c_obs(set(printed_pairs)), wrongly_in_c_obs(corrected_pairs)


def _check_translation_space(rng: np.random.Generator) -> tuple[float, float]:
    lg = pin.liegroups.SE2()  # the placements of the body, in SE(2) (x, y, cos θ, sin θ)
    ts = rng.uniform(-2.0, 2.0, (30, 2))
    q_ref = np.array([*ts[0], 1.0, 0.0])  # the body translated, never rotated: θ = 0
    tangents = np.array([lg.difference(q_ref, np.array([*t, 1.0, 0.0])) for t in ts[1:]])
    s = np.linalg.svd(tangents, compute_uv=False)
    reached = int(np.sum(s > 1e-9 * s[0]))  # dimension of the set of placements the motion reaches
    printed = abs(printed_configuration_space().nv - reached)
    corrected = abs(corrected_configuration_space().nv - reached)
    return float(printed), float(corrected)


def _check_minkowski(rng: np.random.Generator) -> tuple[float, float]:
    printed_wrong = corrected_wrong = counted = 0
    for _ in range(8):
        robot = _random_convex_polygon(rng, 5, -0.3, 0.9)  # reference point (origin) near, not at, its centre
        obstacle = _random_convex_polygon(rng, 6, -1.0, 1.0)
        robot_shape = _convex_hull_shape(polygon_prism_mesh(robot, -0.5, 0.5)[0])
        obstacle_shape = _convex_hull_shape(polygon_prism_mesh(obstacle, -0.5, 0.5)[0])
        ts = rng.uniform(-2.5, 2.5, (150, 2))
        sd = np.array(
            [
                _signed_distance(robot_shape, _placement([*t, 0.0]), obstacle_shape, _placement(np.zeros(3)))
                for t in ts
            ]
        )
        keep = np.abs(sd) > 1e-6  # leave out the translations where the two only touch
        colliding = sd[keep] < 0.0
        ts = ts[keep]
        printed_wrong += int(np.sum(in_polygon(ts, printed_minkowski_obstacle(robot, obstacle)) != colliding))
        corrected_wrong += int(
            np.sum(in_polygon(ts, corrected_minkowski_obstacle(robot, obstacle)) != colliding)
        )
        counted += len(ts)
    if counted == 0:
        raise EmptySample("empty sample (translations away from contact): the check measured nothing")
    return printed_wrong / counted, corrected_wrong / counted


def _check_dynamic_tree(rng: np.random.Generator) -> tuple[float, float]:
    missed_printed = missed_corrected = total = 0
    for _ in range(3):
        objs, lo, hi = _random_box_scene(rng, 40, 2.0)
        truth = {
            (a, b)
            for a, b in itertools.combinations(range(len(objs)), 2)
            if _collide(objs[a][0], objs[a][1], objs[b][0], objs[b][1])
        }
        tree = build_median_split_tree(lo, hi, leaf_size=4)
        for candidates, is_printed in (
            (printed_tree_candidate_pairs(tree, lo, hi), True),
            (corrected_tree_candidate_pairs(tree, lo, hi), False),
        ):
            found = {
                (a, b) for a, b in candidates if _collide(objs[a][0], objs[a][1], objs[b][0], objs[b][1])
            }
            missed = len(truth - found)
            if is_printed:
                missed_printed += missed
            else:
                missed_corrected += missed
        total += len(truth)
    if total == 0:
        raise EmptySample("empty sample (colliding pairs in the scenes): the check measured nothing")
    return missed_printed / total, missed_corrected / total


def _check_contact_under_penetration(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(60):
        h1, h2 = rng.uniform(0.2, 1.0, 3), rng.uniform(0.2, 1.0, 3)
        c1 = rng.uniform(-1.0, 1.0, 3)
        c2 = c1 + rng.uniform(-0.95, 0.95, 3) * (h1 + h2)  # overlapping on every axis: penetration
        sd = aabb_signed_distance(c1, h1, c2, h2)
        value, _, _ = narrow_phase_qp(
            *face_halfspaces(*box_mesh(h1, p=c1)), *face_halfspaces(*box_mesh(h2, p=c2))
        )
        printed.append(
            abs(np.sqrt(2.0 * value) - sd)
        )  # the printed value read as a distance: 0 for every depth
        coal_sd = _signed_distance(coal.Box(*(2 * h1)), _placement(c1), coal.Box(*(2 * h2)), _placement(c2))
        corrected.append(abs(coal_sd - sd))
    return max_error(printed), max_error(corrected)


def _l_distance_truth_aabb(c: np.ndarray, h: np.ndarray) -> float:
    """Exact distance [m] (0 if they meet) from the axis-aligned box (c, h) to the L-prism (L_PARTS)."""
    return max(0.0, min(aabb_signed_distance(pc, ph, c, h) for pc, ph in L_PARTS))


def _l_distance_truth(shape: coal.Box, T: coal.Transform3s) -> float:
    """Distance [m] (0 if they meet) from a convex shape to the L-prism: the smallest over its two convex
    parts (the distance to a union is the smallest distance to a part), by Coal."""
    d = min(_signed_distance(coal.Box(*(2 * ph)), _placement(pc), shape, T) for pc, ph in L_PARTS)
    return max(0.0, d)


def _check_mesh_halfspaces(rng: np.random.Generator) -> tuple[float, float]:
    A_l, b_l = face_halfspaces(*l_prism_mesh())
    parts = [face_halfspaces(*box_mesh(ph, p=pc)) for pc, ph in L_PARTS]
    printed, corrected = [], []
    for _ in range(40):
        h, R, c = (
            rng.uniform(0.1, 0.3, 3),
            _random_rotation(rng),
            rng.uniform([-0.5, -0.5, -0.3], [2.5, 2.5, 1.3]),
        )
        truth = _l_distance_truth(coal.Box(*(2 * h)), _placement(c, R))
        A2, b2 = face_halfspaces(*box_mesh(h, R, c))
        printed.append(abs(np.sqrt(2.0 * narrow_phase_qp(A_l, b_l, A2, b2)[0]) - truth))
        d_parts = min(np.sqrt(2.0 * narrow_phase_qp(A, b, A2, b2)[0]) for A, b in parts)
        corrected.append(abs(d_parts - truth))
    return max_error(printed), max_error(corrected)


def _check_mnp_half(rng: np.random.Generator) -> tuple[float, float]:
    printed: list[float] = []
    corrected: list[float] = []
    while len(printed) < 20:
        v1 = rng.normal(scale=0.3, size=(8, 3))
        v2 = rng.normal(scale=0.3, size=(8, 3)) + rng.normal(size=3) * 1.5
        d = _signed_distance(
            _convex_hull_shape(v1), _placement(np.zeros(3)), _convex_hull_shape(v2), _placement(np.zeros(3))
        )
        if d < 0.05:  # the printed identity is about separated shapes (both sides are 0 on contact)
            continue
        lhs = 0.5 * d**2  # min_{x₁∈𝒜₁, x₂∈𝒜₂} ½‖x₁ − x₂‖², by GJK on the pair
        D = (v1[:, None, :] - v2[None, :, :]).reshape(-1, 3)  # 𝒟 = 𝒜₁ − 𝒜₂, explicitly (its hull)
        printed.append(abs(printed_mnp_value(D) / lhs - 1.0))
        corrected.append(abs(corrected_mnp_value(D) / lhs - 1.0))
    return max_error(printed), max_error(corrected)


def _check_nonconvex_difference(rng: np.random.Generator) -> tuple[float, float]:
    l_shape = _mesh_as_convex(*l_prism_mesh())
    printed, corrected = [], []
    for _ in range(40):
        # axis-aligned boxes around the notch [1, 2]×[1, 2] of the L, where conv(L) and L differ
        h, c = rng.uniform(0.05, 0.2, 3), rng.uniform([0.9, 0.9, 0.0], [2.3, 2.3, 1.0])
        truth = _l_distance_truth_aabb(c, h)
        box, T = coal.Box(*(2 * h)), _placement(c)
        printed.append(abs(max(0.0, _signed_distance(l_shape, _placement(np.zeros(3)), box, T)) - truth))
        d_parts = min(_signed_distance(coal.Box(*(2 * ph)), _placement(pc), box, T) for pc, ph in L_PARTS)
        corrected.append(abs(max(0.0, d_parts) - truth))
    return max_error(printed), max_error(corrected)


# ---------------------------------------------------------------------------------------------------------
# The errata
# ---------------------------------------------------------------------------------------------------------

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        section="6.2.1",
        title="𝒞_obs over every pair i ≠ j: real bodies joined by a joint overlap at every q",
        printed=(
            "Given a physical state S_q of the form S_q = φ₁(K₁°), …, φ(M_K°), K_{M+1}°, …, K_N° we can "
            "define the space of configurations 𝒞_obs that are in collision with the obstacles: 𝒞_obs = {q ∈ "
            "𝒞 | ∃ i ≠ j ≤ M, φᵢ(Kᵢ°) ∩ φⱼ(Kⱼ°) ≠ ∅ (Auto-collision) or ∃ i ≤ M, j > M, φᵢ(Kᵢ°) ∩ Kⱼ° ≠ ∅ "
            "(Environment collision)}"
        ),
        corrected=(
            "S_q = φ₁(K₁°), …, φ_M(K_M°), K_{M+1}°, …, K_N°; 𝒞_obs = {q ∈ 𝒞 | ∃ (i, j) ∈ P, φᵢ(Kᵢ°) ∩ "
            "φⱼ(Kⱼ°) ≠ ∅ (with φⱼ = id for j > M)}, P the collision pairs: every pair i ≠ j except two "
            "bodies joined by a joint, which touch at every q (and any pair a robot's SRDF declares never or "
            "always in contact)"
        ),
        explanation=(
            "For ideal links whose interiors stay apart at the joints the definition is right. But real "
            "collision meshes of a parent link and its child overlap along the joint that joins them, so, "
            "taken over every pair i ≠ j, the auto-collision term holds at every q: 𝒞_obs = 𝒞 and 𝒞_free = "
            "∅, the robot's reference posture included. The index typo φ(M_K°) for φ_M(K_M°) is a "
            "reading-based remark: no computation checks it."
        ),
        metric=(
            "fraction of 30 Panda configurations (its SRDF posture 'default' and 29 uniform within the joint "
            "limits) that the definition puts in 𝒞_obs only through pairs found in contact in all 30 of them "
            "(Coal collide on Panda's collision meshes; a body = the geometries of one joint, those of the "
            "universe are the fixed Kⱼ°); printed: every pair of bodies i ≠ j; corrected: without the pairs "
            "of parent and child bodies"
        ),
        check=_check_c_obs_adjacent_bodies,
        threshold=0.5,
        tolerance=1e-9,
        kind="remark",
        hypothesis=(
            "ideal bodies whose interiors Kᵢ° do not meet where they are joined (the ° of the print allows "
            "links that touch on their boundaries only); with real collision meshes, which overlap at the "
            "joints, the pairs of adjacent bodies are left out of the auto-collision term"
        ),
    ),
    Erratum(
        section="6.2.2",
        title="a body translated without rotating has 𝒞 = ℝ², not SE(2)",
        printed=(
            "Let us consider the workspace 𝔼² and a rigid body K_r that can be translated without rotating. "
            "The configuration space is SE(2), and the obstacles are represented by a set of points in the "
            "workspace."
        ),
        corrected=(
            "𝒞 = ℝ², the translation t of the body's reference point (2 degrees of freedom); SE(2) (3 "
            "degrees of freedom) is the configuration space of a body that also rotates"
        ),
        explanation=(
            "Without rotation the placements of K_r are (t, R = I), a 2-dimensional subset of the "
            "3-dimensional SE(2); the obstacles of the next paragraph (a Minkowski construction in the "
            "plane) live in ℝ²."
        ),
        metric=(
            "|dim 𝒞 − r|: r = numerical rank (singular values > 1e-9 × the largest) of the SE(2) tangents "
            "pin.liegroups.SE2().difference(q₀, q_k) from one placement of the body to 29 others, translated "
            "by random t ∈ [−2, 2]² [m] and never rotated; dim 𝒞 from Pinocchio: SE2().nv printed, R2().nv "
            "corrected"
        ),
        check=_check_translation_space,
        threshold=0.5,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "printed_configuration_space() = SE(2): its dimension, pin.liegroups.SE2().nv = 3, for a body "
            "translated and never rotated"
        ),
        truth=(
            "the numerical rank of the SE(2) tangents pin.liegroups.SE2().difference(q₀, q_k) from one "
            "placement of the body to 29 translated ones: 2"
        ),
    ),
    Erratum(
        section="6.2.2",
        title="the obstacle of a translated robot is K_o − K_r, not K_r + K_o",
        printed=(
            "It is handy to compute the Minkowski sum of the robot K_r and the obstacles K_o: K_r + K_o = {x "
            "+ y | x ∈ K_r, y ∈ K_o}. If there is a path outside the Minkowski sum, then it is possible to "
            "find a path to move the body without rotating it."
        ),
        corrected=(
            "with K_r in its own frame (its reference point at the origin), t + K_r meets K_o if and only if "
            "t ∈ K_o ⊕ (−K_r) = K_o − K_r = {y − x | x ∈ K_r, y ∈ K_o}: the configuration obstacle, outside "
            "which the reference point moves; K_r + K_o is right only when K_r = −K_r (symmetric about its "
            "reference point)"
        ),
        explanation=(
            "(t + K_r) ∩ K_o ≠ ∅ ⟺ t + x = y for some x ∈ K_r, y ∈ K_o ⟺ t ∈ K_o − K_r. The printed sum "
            "grows the obstacle by the robot instead of by the robot reflected through its reference point: "
            "for an asymmetric robot it marks free translations as colliding and colliding ones as free, so "
            "a path outside it may collide and a real path may be missed."
        ),
        metric=(
            "misclassification rate of translations t (150 per scene, uniform in [−2.5, 2.5]² [m]; 8 scenes "
            "of a random convex robot, hull of 5 points in [−0.3, 0.9]², its reference point at the origin, "
            "and a random convex obstacle, hull of 6 points in [−1, 1]², both prisms × [−0.5, 0.5]) against "
            "Coal: t + K_r collides iff Coal's signed distance < 0 (translations with |signed distance| ≤ "
            "1e-6 m left out); printed: t ∈ K_r + K_o; corrected: t ∈ K_o − K_r (hulls of the vertex sums / "
            "differences)"
        ),
        check=_check_minkowski,
        threshold=0.02,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "printed_minkowski_obstacle(K_r, K_o) = K_r + K_o (hull of the vertex sums) as the set of "
            "translations t for which t + K_r collides, on 8 scenes of random convex polygons, 150 "
            "translations each"
        ),
        truth="Coal's signed distance between the prisms t + K_r and K_o (they collide iff it is < 0)",
    ),
    Erratum(
        section="7.1.3",
        title="objects in different nodes of the tree can collide",
        printed=(
            "The idea is to split the scene into primitives that are easy to compute, for instance AABBs, "
            "such that any object is in exactly one subpart of the scene. Therefore, two objects are "
            "colliding only if they are children of the same node of the tree, which drastically reduces the "
            "number of collisions to check."
        ),
        corrected=(
            "each object is in one leaf, but the volumes of different nodes overlap: two objects can collide "
            "only if their AABBs overlap, hence only if the volumes of the nodes that hold them overlap; the "
            "traversal tests pairs of nodes, within one subtree and across two, whenever their volumes "
            "overlap, and prunes a pair of nodes whose volumes are disjoint"
        ),
        explanation=(
            "Two objects on either side of a split (in different subtrees) can touch: being in one subpart "
            "does not keep an object away from the others. Testing only the objects of one node misses those "
            "collisions; what the tree prunes is the pairs of disjoint volumes."
        ),
        metric=(
            "fraction of the colliding pairs (truth: Coal collide on every pair) missed, over 3 scenes of 40 "
            "randomly rotated boxes (half sides U(0.05, 0.25) [m], centres uniform in [0, 2]³) in a "
            "median-split AABB tree with leaves of at most 4 objects; printed: narrow phase on the pairs of "
            "one leaf; corrected: on the pairs found by the overlapping-volume traversal"
        ),
        check=_check_dynamic_tree,
        threshold=0.05,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "printed_tree_candidate_pairs(tree): the pairs of objects that are children of the same node (one"
            " leaf) of a median-split AABB tree, on 3 scenes of 40 randomly rotated boxes"
        ),
        truth="coal.collide on every pair of boxes",
    ),
    Erratum(
        section="7.2.1",
        title=(
            "the zero minimum and its solution carry no penetration depth: a contact point needs touching "
            "shapes"
        ),
        printed=(
            "Formally, given two objects 𝒜₁ and 𝒜₂ we want to solve the following optimization problem: "
            "min_{x₁∈𝒜₁, x₂∈𝒜₂} ½‖x₁ − x₂‖². If the minimum is zero, then the two objects are in contact. The"
            " solution to this problem is the contact point."
        ),
        corrected=(
            "the minimum is zero if and only if the objects meet (“in contact”: touching or intersecting), "
            "and when they just touch the solution x₁ = x₂ is the contact point. When they penetrate, every "
            "point of 𝒜₁ ∩ 𝒜₂ is a solution and the value is 0 at every depth: contact then needs the signed "
            "distance, minus the penetration depth min{‖t‖ | (𝒜₁ + t) ∩ 𝒜₂ = ∅} (EPA after GJK), with its "
            "normal and witness points"
        ),
        explanation=(
            "With “in contact” meaning “intersecting”, both sentences are right for shapes that touch. They "
            "leave out penetration, the normal case after a simulator's time step: there the problem returns "
            "0 and an arbitrary point of the shared volume whether the shapes overlap by a micrometre or by a"
            " metre, while contact resolution needs the depth and the normal."
        ),
        metric=(
            "max |d − sd| [m] over 60 penetrating pairs of axis-aligned boxes (half sides U(0.2, 1) [m]), sd "
            "the exact signed distance (minus the smallest per-axis overlap); printed: d = √(2 × the optimal "
            "value) of the printed problem (ProxSuite with the boxes' faces, which are convex: the QP is "
            "right for them); corrected: d = Coal's signed distance"
        ),
        check=_check_contact_under_penetration,
        threshold=0.05,
        tolerance=1e-6,
        kind="remark",
        hypothesis=(
            "the shapes touch without penetrating (they meet on their boundaries only): then the zero minimum"
            " is the contact and its solution the contact point; penetrating shapes need the signed distance "
            "(depth, normal, witness points)"
        ),
    ),
    Erratum(
        section="7.2.1",
        title="the face half-spaces of a mesh are the solid only for a convex mesh",
        printed=(
            "If the shapes are meshes, we can rewrite the problem as: min_{x₁, x₂} ½‖x₁ − x₂‖² s.t. A₁x₁ ≤ "
            "b₁, A₂x₂ ≤ b₂ where the sizes of the matrix A₁ (respectively A₂) is the number of faces of the "
            "mesh of 𝒜₁ (respectively 𝒜₂)."
        ),
        corrected=(
            "only for convex polytopes is {x | Ax ≤ b} (one row per face) the solid. A non-convex mesh is "
            "split into convex parts 𝒜 = ∪ₖ Pₖ, and the distance is the smallest over the parts: min_k min "
            "½‖x₁ − x₂‖² s.t. A_{Pₖ}x₁ ≤ b_{Pₖ}, A₂x₂ ≤ b₂"
        ),
        explanation=(
            "The half-space behind a face of a non-convex mesh cuts off the part of the solid beyond its "
            "plane: for an L-shaped prism the face half-spaces intersect in its corner only, so the printed "
            "QP measures the distance to that corner and misses collisions with the arms."
        ),
        metric=(
            "max |√(2v) − d| [m] over 40 randomly rotated boxes (half sides U(0.1, 0.3) [m], centres uniform "
            "in [−0.5, 2.5]² × [−0.3, 1.3]) near the L-prism [0, 2]×[0, 1]×[0, 1] ∪ [0, 1]×[1, 2]×[0, 1] (a "
            "closed mesh of 20 triangles, one row of A per triangle), d = the true distance (0 if they meet) "
            "by Coal on the L's two convex boxes; printed: v = the QP's value with the L's mesh (ProxSuite); "
            "corrected: the smallest v over the QPs of the two convex parts"
        ),
        check=_check_mesh_halfspaces,
        threshold=0.1,
        tolerance=1e-6,
        kind="remark",
        hypothesis=(
            "convex meshes (the boundaries of convex polytopes): only then is {x | Ax ≤ b}, one row per face,"
            " the solid; a non-convex mesh is split into convex parts"
        ),
    ),
    Erratum(
        section="7.2.2",
        title="Minimum Norm Point: the ½ is missing on the right",
        printed=(
            "Hence, we can formally rewrite the optimization problem as a Minimum Norm Point (MNP) problem: "
            "min_{x₁∈𝒜₁, x₂∈𝒜₂} ½‖x₁ − x₂‖² = min_{x∈𝒟} ‖x‖²"
        ),
        corrected="min_{x₁∈𝒜₁, x₂∈𝒜₂} ½‖x₁ − x₂‖² = min_{x∈𝒟} ½‖x‖² (the minimisers match: x = x₁ − x₂)",
        explanation=(
            "x ranges over 𝒟 = {x₁ − x₂} exactly as x₁ − x₂ does on the left, so the two sides are the same "
            "problem only with the same factor; as printed the right side is twice the left (the minimisers "
            "agree, the values do not)."
        ),
        metric=(
            "max |right/left − 1| over 20 separated pairs (Coal distance ≥ 0.05 m) of convex hulls of 8 "
            "random points each; left = ½d², d by Coal (GJK on the pair); right by ProxSuite on the explicit "
            "𝒟 = conv{vᵢ − wⱼ} (64 points: the minimum norm point over the simplex of weights)"
        ),
        check=_check_mnp_half,
        threshold=0.5,
        tolerance=1e-6,
        kind="error",
        evaluates=(
            "printed_mnp_value(𝒟) = min_{x∈𝒟} ‖x‖² (the right side as printed) on the explicit 𝒟 = conv{vᵢ − "
            "wⱼ} by ProxSuite, for 20 separated pairs of random convex hulls"
        ),
        truth="the left side ½d², d the distance of the pair by Coal (GJK)",
    ),
    Erratum(
        section="7.2.3",
        title="Frank-Wolfe needs 𝒟 convex: 𝒜₁ − 𝒜₂ is, for convex shapes",
        printed=(
            "The Frank-Wolfe algorithm solves a problem of the form: min_{x∈𝒟} f(x) where both f and 𝒟 are "
            "convex. In the case of collision detection: f(x) = ½‖x‖² and 𝒟 = 𝒜₁ − 𝒜₂"
        ),
        corrected=(
            "𝒟 = 𝒜₁ − 𝒜₂ is convex when 𝒜₁ and 𝒜₂ are, so the narrow phase runs on convex shapes "
            "(primitives, convex hulls, convex parts). Frank-Wolfe and GJK see 𝒟 only through its support "
            "points, which are those of conv(𝒜₁) − conv(𝒜₂): on a non-convex shape they return the distance "
            "between convex hulls; split it into convex parts and take the smallest distance"
        ),
        explanation=(
            "The convexity the algorithm needs is dropped when it is applied to 𝒟 = 𝒜₁ − 𝒜₂, after §7.2.1 "
            "has allowed meshes: for a box in the notch of an L-shaped prism, Frank-Wolfe / GJK report a "
            "collision (distance 0 to the hull) although the box is clear of the L."
        ),
        metric=(
            "max |d − d_true| [m] over 40 axis-aligned boxes (half sides U(0.05, 0.2) [m], centres uniform "
            "in [0.9, 2.3]² × [0, 1]) around the notch of the L-prism of §7.2.1's erratum; d_true exact (the "
            "closed-form distance of axis-aligned boxes to the L's two boxes); printed: Coal's GJK distance "
            "(clipped at 0) with the L's mesh passed as one shape; corrected: the smallest GJK distance to "
            "the two convex parts"
        ),
        check=_check_nonconvex_difference,
        threshold=0.1,
        tolerance=1e-6,
        kind="remark",
        hypothesis=(
            "𝒜₁ and 𝒜₂ convex (then 𝒟 = 𝒜₁ − 𝒜₂ is convex, as the algorithm requires); on a non-convex shape "
            "the support points see only its convex hull"
        ),
    ),
)
