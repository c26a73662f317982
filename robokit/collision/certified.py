"""Certified collision checking of a segment of C (§6.2, §6.4.3): exact along the path, not sampled.

A sampled check (:func:`robokit.collision.segment.segment_in_collision`) tests the geodesic

    γ(t) = q₁ ⊕ t (q₂ ⊖ q₁) = pin.interpolate(model, q₁, q₂, t),   t ∈ [0, 1],

at a fixed resolution and lets a thin overlap between two samples through. This module proves instead that
γ([0, 1]) ⊂ C_free, by the motion bounds of [Schwarzer, Saha, Latombe 2005]:

**Motion bound.** Let Δ = q₂ ⊖ q₁ ∈ T C. Along γ the joint velocities are constant in the tangent space
(each joint moves on its own Lie group with a constant body twist: a revolute angle at a constant rate, a
free-flyer along a screw motion), so every point x of a geometry g moves at a speed

    ‖ẋ(t)‖ ≤ B_g = Σ_k ( ‖Δ_k^lin‖ + r_{g,k} ‖Δ_k^ang‖ ),

the sum over the joints k that carry g, with Δ_k^lin, Δ_k^ang the linear and angular parts of the joint's
twist (a revolute joint: ‖Δ_k^ang‖ = |Δ_k|; a prismatic one: ‖Δ_k^lin‖ = |Δ_k|; a free-flyer: the norms of
v and ω; a planar joint: ‖(v_x, v_y)‖ and |ω|) and r_{g,k} a bound, over the whole segment, on the distance
from the origin of joint k's frame (from its axis, for a revolute joint's own geometries and for the first
joint placement after it) to the points of g: the sum of the norms of the joint placements from k to g's
joint, the translations of the prismatic (free-flyer, planar) joints in between along the segment
(max(|q₁|, |q₂|) for a prismatic coordinate, which is linear in t), and the radius of g about its joint frame
(its vertices, or the centre and radius of a sphere, capsule, cylinder, cone, ellipsoid). The coefficients
are computed once per collision model (:func:`motion_bounds`). On [t₀, t₁] the points of g move at most
B_g · |t₁ − t₀|.

For a pair (g_a, g_b) of robot geometries only the joints between their deepest common ancestor joint and
each of them count (the common motion moves both rigidly and does not change their distance); an obstacle
fixed to the world does not move. So the pair's distance d(t) is B_pair-Lipschitz,
B_pair = B_{g_a | after the ancestor} + B_{g_b | after the ancestor}, and

    d(t₀) + d(t₁) > B_pair (t₁ − t₀) + 2 ε   ⇒   d(t) > ε for all t ∈ [t₀, t₁]

(the two cones d(t₀) − B(t − t₀) and d(t₁) − B(t₁ − t) meet above ε): the pair is certified free on the
interval with the margin ε. Otherwise the interval is bisected (the midpoint first) and only the pairs not yet
certified are evaluated at the midpoint; a sample with d ≤ ε (Coal's verdict for a security margin ε) is a
collision and ends the check; an interval whose motion bound B_pair (t₁ − t₀) falls below ``floor`` without
being certified is reported as a collision too (conservative: the clearance there is within
ε + tolerance + floor of the margin).

**Distances and their accuracy.** The distance at a sample is a lower bound of the true one:

1. the distance between the convex hulls (:func:`robokit.collision.convex.convex_hulls`; K ⊆ conv K, so
   d(conv K_a, conv K_b) ≤ d(K_a, K_b)): one GJK run [Gilbert, Johnson, Keerthi 1988] per pair;
2. only when the hulls are closer than ε + tolerance (they overlap in a concavity where the meshes may not),
   the distance between the meshes themselves (Coal's bounding-volume traversal).

Coal's GJK stops at a tolerance: with its default settings (relative, 10⁻⁶) it overestimated hull distances by
up to 1.1 µm on the Panda scene, so the checker's own copy of the requests runs GJK at 10⁻⁸ (no measurable
extra cost; overestimate ≤ 9·10⁻⁹ m measured), and every distance d̃ enters the test as d̃ − ``tolerance``
(default 10⁻⁶ m). Mesh–mesh distances are exact closed-form triangle distances (Coal's traversal runs with
``abs_err = rel_err = 0``; identical to a 10⁻¹¹ GJK reference to the last bit), mesh–primitive ones run GJK per
triangle. A pair of a triangle mesh and a ``coal.Plane`` (a thin sheet, whose mesh distance Coal 3.0.3 gets
wrong, see :mod:`robokit.collision.checking`) is decided by Coal's collision test and is certified by its
hull distance only.

Meshes are surfaces for Coal (:mod:`robokit.collision.checking`): a body that starts outside a closed mesh
must cross its surface to get in, so certifying the surface distance along a path from a free configuration
certifies the solids too.

**Endpoints.** The distances at an endpoint are cached by configuration (and margin): a tree extends from
the same nodes again and again. At a new endpoint q₂ of a segment from a known q₁, a pair with
d(q₁) − B_pair > ε + tolerance is free on the whole segment by one cone alone; its distance at q₂ is not
computed but recorded as the lower bound d(q₁) − B_pair (computed later only if another segment's test needs
it). On short edges this skips most pairs (on the Panda scene: 90 % of the 124 pairs for 0.2 rad edges).

- :func:`motion_bounds`      the coefficients of B_g and B_pair for a robot (cached per collision model)
- :func:`certified_segment`  the validated check of one segment: a :class:`CertifiedSegment`

The raw engine the planners call thousands of times (endpoint distances cached by configuration, no
validation) is :class:`robokit.planning.edges.EdgeChecker`.
"""

from __future__ import annotations

import math
import weakref
from collections import OrderedDict, deque
from dataclasses import dataclass, field
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.convex import convex_hulls
from robokit.collision.obstacles import _obstacle_ids
from robokit.collision.pairs import link_name
from robokit.collision.shapes import BOX_CORNERS
from robokit.errors import InvalidArgument, UnsupportedJoint
from robokit.robot import Robot

__all__ = [
    "DEFAULT_FLOOR",
    "DEFAULT_TOLERANCE",
    "GJK_TOLERANCE",
    "CertifiedSegment",
    "MotionBounds",
    "certified_segment",
    "motion_bounds",
]

#: Default ``tolerance`` [m]: every Coal distance d̃ counts as the lower bound d̃ − tolerance.
DEFAULT_TOLERANCE = 1e-6
#: Default ``floor`` [m]: an interval whose pair motion bound is below it is not bisected further.
DEFAULT_FLOOR = 1e-6
#: GJK tolerance written into the checker's own distance requests (Coal's default is 1e-6, relative).
GJK_TOLERANCE = 1e-8
#: Endpoint distances kept per robot (least recently used first out).
CACHE_SIZE = 4096

# -- joint kinds ------------------------------------------------------------------------------------------

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_REVOLUTE = {f"JointModelR{a}": a for a in "XYZ"} | {f"JointModelRUB{a}": a for a in "XYZ"}
_REVOLUTE_UNALIGNED = ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned")
_PRISMATIC = {f"JointModelP{a}": a for a in "XYZ"}
_HELICAL = {f"JointModelH{a}": a for a in "XYZ"}


@dataclass(frozen=True)
class _Joint:
    """How one joint moves: ``kind`` in revolute, prismatic, helical, freeflyer, planar, spherical,
    spherical_zyx, universal, translation; its index in q and v; its axis (unit, child frame) when it has a
    fixed one; scales of the angular and linear rates per unit of |Δ| (1-DoF joints)."""

    kind: str
    idx_q: int
    idx_v: int
    axis: np.ndarray | None
    ang: float
    lin: float

    @property
    def rotates(self) -> bool:
        return self.kind not in ("prismatic", "translation", "universe")

    @property
    def translates(self) -> bool:
        return self.kind in ("prismatic", "helical", "freeflyer", "planar", "translation")


def _joint(model: pin.Model, j: int) -> _Joint:
    jm = model.joints[j]
    name = jm.shortname()
    iq, iv = jm.idx_q, jm.idx_v
    if name in _REVOLUTE:
        return _Joint("revolute", iq, iv, np.array(_AXES[_REVOLUTE[name]]), 1.0, 0.0)
    if name in _PRISMATIC:
        return _Joint("prismatic", iq, iv, np.array(_AXES[_PRISMATIC[name]]), 0.0, 1.0)
    if name in _HELICAL or name == "JointModelHelicalUnaligned":
        ext = jm.extract()
        axis = np.array(_AXES[_HELICAL[name]]) if name in _HELICAL else np.array(ext.axis, dtype=float)
        scale = max(1.0, float(np.linalg.norm(axis)))
        return _Joint("helical", iq, iv, axis / np.linalg.norm(axis), scale, abs(float(ext.pitch)) * scale)
    if name in _REVOLUTE_UNALIGNED or name == "JointModelPrismaticUnaligned":
        axis = np.array(jm.extract().axis, dtype=float)
        norm = float(np.linalg.norm(axis))
        if name == "JointModelPrismaticUnaligned":
            return _Joint("prismatic", iq, iv, axis / norm, 0.0, norm)
        return _Joint("revolute", iq, iv, axis / norm, max(1.0, norm), 0.0)
    kinds = {
        "JointModelFreeFlyer": "freeflyer",
        "JointModelPlanar": "planar",
        "JointModelSpherical": "spherical",
        "JointModelSphericalZYX": "spherical_zyx",
        "JointModelUniversal": "universal",
        "JointModelTranslation": "translation",
    }
    if name not in kinds:
        raise UnsupportedJoint(
            f"certified collision checking: joint {model.names[j]!r} is a {name}, whose motion bound is not "
            f"implemented (revolute, continuous, prismatic, helical, free-flyer, planar, spherical, "
            f"universal and translation joints are)"
        )
    return _Joint(kinds[name], iq, iv, None, 1.0, 1.0)


# -- geometry radii ---------------------------------------------------------------------------------------


def _support_points(shape: Any) -> tuple[np.ndarray, float]:
    """Points P and a radius ρ with shape ⊆ conv(P) ⊕ ball(ρ), in the shape's frame."""
    if isinstance(shape, coal.Box):
        return BOX_CORNERS * np.asarray(shape.halfSide), 0.0
    if isinstance(shape, coal.Sphere):
        return np.zeros((1, 3)), float(shape.radius)
    if isinstance(shape, (coal.Capsule, coal.Cylinder, coal.Cone)):  # ⊆ the capsule of the same radius
        h = float(shape.halfLength)
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), float(shape.radius)
    if isinstance(shape, coal.Ellipsoid):
        return np.zeros((1, 3)), float(np.max(shape.radii))
    if isinstance(shape, coal.ConvexBase):
        return np.array(shape.points(), dtype=float), 0.0
    if isinstance(shape, coal.BVHModelBase):
        return np.array(shape.vertices(), dtype=float), 0.0
    if isinstance(shape, (coal.Halfspace, coal.Plane)):
        return np.zeros((1, 3)), math.inf
    shape.computeLocalAABB()  # anything else: its local bounding box (±DBL_MAX when unbounded)
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    if not (np.all(np.abs(lo) < 1e10) and np.all(np.abs(hi) < 1e10)):
        return np.zeros((1, 3)), math.inf
    centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
    return centre + BOX_CORNERS * half, 0.0


# -- the motion bounds ------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Adaptive:
    """The tables of the configuration-dependent radii (see :meth:`MotionBounds.geometry_bounds`), over the
    combinations c = (g, k) of a geometry and a joint of its chain."""

    data: Any
    geometry_joint: np.ndarray  # (ngeoms,) parent joint (an index into ``joints``)
    centre: np.ndarray  # (ngeoms, 3) bounding-sphere centre in the joint frame
    sphere: np.ndarray  # (ngeoms,) its radius
    cg: np.ndarray  # (ncombo,) geometry
    ck: np.ndarray  # (ncombo,) joint
    axis: np.ndarray  # (njoints, 3) unit axis of each joint in its frame (0 without one: origin distance)
    ang_index: np.ndarray  # (ncombo,) index of ‖Δ_k^ang‖ in f
    stacked: np.ndarray  # (3 ncombo, nf): rows of ‖Δ_k^lin‖, r_static ‖Δ_k^ang‖, E_{g,k} (g's motion relative
    # to joint k's frame, static)
    geometry: np.ndarray  # (ngeoms, ncombo): B_g = Σ_k T_{g,k}
    pairs: np.ndarray  # (npairs, ncombo): B_pair = Σ over both sides after the common ancestor


@dataclass(frozen=True, eq=False)
class MotionBounds:
    """Coefficients of the motion bounds of a robot's geometries and collision pairs (module docstring).

    For a segment q₁ → q₂ the bounds are linear in a feature vector f(q₁, q₂) ≥ 0 of the segment (the norms
    ‖Δ_k^lin‖, ‖Δ_k^ang‖ of every joint, and the products ‖Δ_k^ang‖ τ_i of a rotating joint k and a
    translating joint i after it, τ_i the largest translation of joint i along the segment):

        B_g = (geometry_coefficients · f)_g,      B_pair = (pair_coefficients · f)_pair      [m],

    how far any point of geometry g moves in the world along the whole segment, and how much the distance
    of collision pair k can change along it (t ∈ [0, 1]; on [t₀, t₁] multiply by |t₁ − t₀|).

    Attributes:
        joint_names: the model's joint names (index = joint id; 0 is the universe).
        geometry_names: the collision geometries' names (index = geometry id).
        pairs: (npairs, 2) geometry ids of ``collision_model.collisionPairs`` (index = pair id).
        radius: (ngeoms,) [m] bound on the distance of g's points from its joint frame's origin (inf for an
            unbounded shape).
        geometry_coefficients: (ngeoms, nf); pair_coefficients: (npairs, nf). Read-only.

    :meth:`geometry_bounds` and :meth:`pair_bounds` are raw (no validation: pass valid configurations of the
    robot, float64 arrays (nq,)).
    """

    joint_names: tuple[str, ...]
    geometry_names: tuple[str, ...]
    pairs: np.ndarray
    radius: np.ndarray
    geometry_coefficients: np.ndarray
    pair_coefficients: np.ndarray
    _model: pin.Model = field(repr=False)
    _joints: tuple[_Joint, ...] = field(repr=False)
    _combos: np.ndarray = field(repr=False)  # (nc, 2) pairs (k, i): rotating joint k, translating joint i
    _rot1: tuple[np.ndarray, np.ndarray, np.ndarray] = field(repr=False)  # 1-DoF joints: ids, idx_v, scale
    _lin1: tuple[np.ndarray, np.ndarray, np.ndarray] = field(repr=False)
    _tau1: tuple[np.ndarray, np.ndarray, np.ndarray] = field(repr=False)  # 1-DoF translating: ids, idx_q, s
    _multi: tuple[int, ...] = field(repr=False)  # joints with several DoFs
    _adaptive: _Adaptive = field(repr=False)

    def features(self, q1: np.ndarray, q2: np.ndarray, delta: np.ndarray | None = None) -> np.ndarray:
        """f(q₁, q₂) (nf,): [‖Δ^lin‖ per joint, ‖Δ^ang‖ per joint, ‖Δ_k^ang‖ τ_i per combination]. Raw."""
        if delta is None:
            delta = pin.difference(self._model, q1, q2)
        nj = len(self.joint_names)
        lin = np.zeros(nj)
        ang = np.zeros(nj)
        tau = np.zeros(nj)
        ids, iv, s = self._rot1
        if ids.size:
            ang[ids] = s * np.abs(delta[iv])
        ids, iv, s = self._lin1
        if ids.size:
            lin[ids] = s * np.abs(delta[iv])
        ids, iq, s = self._tau1
        if ids.size:
            tau[ids] = s * np.maximum(np.abs(q1[iq]), np.abs(q2[iq]))
        for j in self._multi:
            jt = self._joints[j]
            v, q = jt.idx_v, jt.idx_q
            kind = jt.kind
            if kind == "freeflyer":
                lin[j] = math.sqrt(delta[v] ** 2 + delta[v + 1] ** 2 + delta[v + 2] ** 2)
                ang[j] = math.sqrt(delta[v + 3] ** 2 + delta[v + 4] ** 2 + delta[v + 5] ** 2)
                tau[j] = math.sqrt(q1[q] ** 2 + q1[q + 1] ** 2 + q1[q + 2] ** 2) + lin[j]
            elif kind == "planar":
                lin[j] = math.hypot(delta[v], delta[v + 1])
                ang[j] = abs(delta[v + 2])
                tau[j] = math.hypot(q1[q], q1[q + 1]) + lin[j]
            elif kind == "spherical":
                ang[j] = math.sqrt(delta[v] ** 2 + delta[v + 1] ** 2 + delta[v + 2] ** 2)
            elif kind == "spherical_zyx":  # ω = S(q) q̇ with unit columns
                ang[j] = abs(delta[v]) + abs(delta[v + 1]) + abs(delta[v + 2])
            elif kind == "universal":
                ang[j] = abs(delta[v]) + abs(delta[v + 1])
            else:  # translation: linear in t
                lin[j] = math.sqrt(delta[v] ** 2 + delta[v + 1] ** 2 + delta[v + 2] ** 2)
                tau[j] = max(float(np.linalg.norm(q1[q : q + 3])), float(np.linalg.norm(q2[q : q + 3])))
        combos = self._combos
        if combos.shape[0]:
            return np.concatenate((lin, ang, ang[combos[:, 0]] * tau[combos[:, 1]]))
        return np.concatenate((lin, ang))

    def geometry_bounds(self, q1: np.ndarray, q2: np.ndarray, *, adaptive: bool = False) -> np.ndarray:
        """B_g (ngeoms,) [m]: no point of geometry g moves (in the world) farther than B_g along γ. Raw.

        ``adaptive``: each radius r_{g,k} is also bounded by its value at q₁ plus how far g can move relative
        to joint k's frame (ρ_{g,k}(q₁) + E_{g,k}, the distance of g's bounding sphere from k's axis at q₁
        plus the static bound of the joints after k), and the smaller of the two is used. On the Panda scene
        this saves 5–10 % of the samples of 1–2 rad edges but costs about as much as it saves (reading the
        joint placements from Python), so the checker uses the static bounds (``adaptive=False``)."""
        f = self.features(q1, q2)
        if not adaptive:
            return self.geometry_coefficients @ f
        return self._adaptive.geometry @ self._terms(q1, f, self._adaptive.data)

    def pair_bounds(self, q1: np.ndarray, q2: np.ndarray, *, adaptive: bool = False) -> np.ndarray:
        """B_pair (npairs,) [m]: |d_k(γ(t)) − d_k(γ(s))| ≤ B_pair,k |t − s| for pair k. Raw. ``adaptive``: as
        :meth:`geometry_bounds`."""
        f = self.features(q1, q2)
        if not adaptive:
            return self.pair_coefficients @ f
        return self._adaptive.pairs @ self._terms(q1, f, self._adaptive.data)

    def _terms(self, q1: np.ndarray, f: np.ndarray, data: Any) -> np.ndarray:
        """T_{g,k} = ‖Δ_k^lin‖ + min(r_static, ρ(q₁) + E) ‖Δ_k^ang‖ for every (geometry, joint) of the chains."""
        ad = self._adaptive
        pin.forwardKinematics(self._model, data, q1)
        H = np.array([M.homogeneous for M in data.oMi])
        R, O = H[:, :3, :3], H[:, :3, 3]
        gj = ad.geometry_joint
        C = (R[gj] * ad.centre[:, None, :]).sum(axis=2) + O[gj]  # bounding-sphere centres, world
        Aj = (R * ad.axis[:, None, :]).sum(axis=2)  # joint axes, world (0 for joints without one)
        D = C[ad.cg] - O[ad.ck]  # (ncombo, 3): centre relative to joint k's origin
        A = Aj[ad.ck]
        along = (A * D).sum(axis=1)
        rho = np.sqrt(np.maximum((D * D).sum(axis=1) - along * along, 0.0)) + ad.sphere[ad.cg]
        lin, static, rel = (ad.stacked @ f).reshape(3, -1)
        return lin + np.minimum(static, (rho + rel) * f[ad.ang_index])


def _build_bounds(robot: Robot) -> MotionBounds:
    model, cmodel = robot.model, robot.collision_model
    nj = model.njoints
    joints = [_Joint("universe", 0, 0, None, 0.0, 0.0)] + [_joint(model, j) for j in range(1, nj)]
    chains = [list(model.supports[j]) for j in range(nj)]  # [0, ..., j]
    combos: list[tuple[int, int]] = []
    combo_index: dict[tuple[int, int], int] = {}
    for j in range(1, nj):
        chain = chains[j]
        for a, k in enumerate(chain[1:], start=1):
            jk = joints[k]
            if not jk.rotates:
                continue
            for i in chain[a + 1 :]:
                ji = joints[i]
                if ji.translates and (k, i) not in combo_index:
                    combo_index[(k, i)] = len(combos)
                    combos.append((k, i))
    nf = 2 * nj + len(combos)

    ngeoms = cmodel.ngeoms
    radius = np.zeros(ngeoms)
    # per geometry g and joint k on its chain: (linear coefficient, angular coefficient r0, combos)
    rows: list[dict[int, tuple[float, float, list[int]]]] = []
    for g, go in enumerate(cmodel.geometryObjects):
        P, rho = _support_points(go.geometry)
        M = go.placement
        pts = P @ np.asarray(M.rotation).T + np.asarray(M.translation)
        radius[g] = float(np.max(np.linalg.norm(pts, axis=1))) + rho
        chain = chains[go.parentJoint]
        entry: dict[int, tuple[float, float, list[int]]] = {}
        for a, k in enumerate(chain[1:], start=1):
            jk = joints[k]
            after = chain[a + 1 :]
            lin = 1.0 if jk.translates else 0.0
            r0 = 0.0
            tau_combos: list[int] = []
            if jk.rotates:
                axis = jk.axis
                if not after:  # g's own joint: its points' distance from the axis (or the origin)
                    if axis is not None:
                        r0 = float(np.max(np.linalg.norm(np.cross(axis, pts), axis=1))) + rho
                    else:
                        r0 = radius[g]
                else:
                    t1 = np.asarray(model.jointPlacements[after[0]].translation)
                    first = (
                        float(np.linalg.norm(np.cross(axis, t1)))
                        if axis is not None
                        else float(np.linalg.norm(t1))
                    )
                    rest = sum(float(np.linalg.norm(model.jointPlacements[i].translation)) for i in after[1:])
                    r0 = first + rest + radius[g]
                    tau_combos = [combo_index[(k, i)] for i in after if joints[i].translates]
            entry[k] = (lin, r0, tau_combos)
        rows.append(entry)

    def coefficients(g: int, ancestor: int) -> np.ndarray:
        row = np.zeros(nf)
        chain = chains[cmodel.geometryObjects[g].parentJoint]
        for k in chain[chain.index(ancestor) + 1 :]:
            lin, r0, tau_combos = rows[g][k]
            row[k] += lin
            row[nj + k] += r0
            for c in tau_combos:
                row[2 * nj + c] += 1.0
        return row

    G = np.array([coefficients(g, 0) for g in range(ngeoms)]).reshape(ngeoms, nf)
    pair_ids = np.array([(p.first, p.second) for p in cmodel.collisionPairs], dtype=np.intp).reshape(-1, 2)
    Prow = []
    for ga, gb in pair_ids:
        ja, jb = cmodel.geometryObjects[int(ga)].parentJoint, cmodel.geometryObjects[int(gb)].parentJoint
        common = [x for x, y in zip(chains[ja], chains[jb], strict=False) if x == y][-1]
        Prow.append(coefficients(int(ga), common) + coefficients(int(gb), common))
    Pm = np.array(Prow).reshape(len(Prow), nf)

    # configuration-dependent radii: one row per (geometry, joint of its chain)
    cg_list, ck_list = [], []
    for g, go in enumerate(cmodel.geometryObjects):
        for k in chains[go.parentJoint][1:]:
            cg_list.append(g)
            ck_list.append(k)
    nc = len(cg_list)
    lin_rows, rad_rows, rel_rows = np.zeros((nc, nf)), np.zeros((nc, nf)), np.zeros((nc, nf))
    for c, (g, k) in enumerate(zip(cg_list, ck_list, strict=True)):
        lin, r0, tau_combos = rows[g][k]
        lin_rows[c, k] = lin
        rad_rows[c, nj + k] = r0
        for t in tau_combos:
            rad_rows[c, 2 * nj + t] = 1.0
        rel_rows[c] = coefficients(g, k)
    centres, spheres = np.zeros((ngeoms, 3)), np.zeros(ngeoms)
    for g, go in enumerate(cmodel.geometryObjects):
        P, rho = _support_points(go.geometry)
        if not math.isfinite(rho):
            centres[g], spheres[g] = 0.0, 1e12
            continue
        M = go.placement
        pts = P @ np.asarray(M.rotation).T + np.asarray(M.translation)
        centres[g] = (pts.min(axis=0) + pts.max(axis=0)) / 2.0
        spheres[g] = float(np.max(np.linalg.norm(pts - centres[g], axis=1))) + rho
    huge = 1e12  # an unbounded shape's radius: finite, so that 0 · radius stays 0 in the sums below
    for arr in (rad_rows, rel_rows, spheres):
        np.minimum(arr, huge, out=arr)
    geometry_sum = np.zeros((ngeoms, nc))
    for c, g in enumerate(cg_list):
        geometry_sum[g, c] = 1.0
    pair_sum = np.zeros((len(pair_ids), nc))
    for p_, (ga, gb) in enumerate(pair_ids.tolist()):
        ja, jb = cmodel.geometryObjects[ga].parentJoint, cmodel.geometryObjects[gb].parentJoint
        common = [x for x, y in zip(chains[ja], chains[jb], strict=False) if x == y][-1]
        for c, (g, k) in enumerate(zip(cg_list, ck_list, strict=True)):
            if g in (ga, gb):
                chain = chains[cmodel.geometryObjects[g].parentJoint]
                if chain.index(k) > chain.index(common):
                    pair_sum[p_, c] += 1.0
    adaptive = _Adaptive(
        model.createData(),
        np.array([go.parentJoint for go in cmodel.geometryObjects], dtype=np.intp),
        centres,
        spheres,
        np.array(cg_list, dtype=np.intp),
        np.array(ck_list, dtype=np.intp),
        np.array([np.zeros(3) if jt.axis is None else jt.axis for jt in joints]),
        np.array([nj + k for k in ck_list], dtype=np.intp),
        np.vstack((lin_rows, rad_rows, rel_rows)),
        geometry_sum,
        pair_sum,
    )

    def one_dof(pred: Any, attr: str, index: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        sel = [j for j in range(1, nj) if pred(joints[j])]
        return (
            np.array(sel, dtype=np.intp),
            np.array([getattr(joints[j], index) for j in sel], dtype=np.intp),
            np.array([getattr(joints[j], attr) for j in sel], dtype=float),
        )

    single = ("revolute", "prismatic", "helical")
    rot1 = one_dof(lambda jt: jt.kind in ("revolute", "helical"), "ang", "idx_v")
    lin1 = one_dof(lambda jt: jt.kind in ("prismatic", "helical"), "lin", "idx_v")
    tau1 = one_dof(lambda jt: jt.kind in ("prismatic", "helical"), "lin", "idx_q")
    multi = tuple(j for j in range(1, nj) if joints[j].kind not in single)
    for arr in (radius, G, Pm):
        arr.setflags(write=False)
    pair_ids.setflags(write=False)
    combos_arr = np.array(combos, dtype=np.intp).reshape(-1, 2)
    return MotionBounds(
        tuple(model.names),
        tuple(go.name for go in cmodel.geometryObjects),
        pair_ids,
        radius,
        G,
        Pm,
        model,
        tuple(joints),
        combos_arr,
        rot1,
        lin1,
        tau1,
        multi,
        adaptive,
    )


# -- the engine (one per robot, cached) -------------------------------------------------------------------


class _Sample:
    """A configuration γ(t) with the distances d[k] computed there (inf where not computed). At an endpoint,
    ``inferred`` holds the pairs whose d[k] is only the lower bound d_other − B_k carried over from the other
    endpoint (computed when a test needs it); ``key`` is its cache key."""

    __slots__ = ("d", "inferred", "key", "q", "t")

    def __init__(
        self, t: float, q: np.ndarray, d: Any, inferred: set[int] | None = None, key: Any = None
    ) -> None:
        self.t = t
        self.q = q
        self.d = d
        self.inferred = inferred
        self.key = key


class _Outcome:
    """What one run of the engine found (internal; :class:`CertifiedSegment` is the public form)."""

    __slots__ = ("clearance", "distance", "floor", "free", "intervals", "pair", "prefix", "q", "t")

    def __init__(self) -> None:
        self.free = True
        self.t: float | None = None
        self.q: np.ndarray | None = None
        self.pair = -1
        self.distance = math.nan
        self.floor = False
        self.intervals = 0
        self.clearance = math.inf
        self.prefix = 1.0

    def collide(self, t: float, q: np.ndarray, pair: int, distance: float, floor: bool = False) -> _Outcome:
        self.free, self.t, self.q, self.pair, self.distance, self.floor = False, t, q, pair, distance, floor
        return self


class _Engine:
    """Certified segment checks on one robot: its motion bounds, hull and mesh geometry data of its own
    (GJK at :data:`GJK_TOLERANCE`), the distances at recent endpoints. Raw: no validation."""

    def __init__(self, robot: Robot) -> None:
        cmodel = robot.collision_model
        self.cmodel = cmodel
        self.ngeoms = cmodel.ngeoms
        self.npairs = len(cmodel.collisionPairs)
        self.source_cdata = robot.collision_data
        self.bounds = _build_bounds(robot)
        self.model = robot.model
        self.data = robot.model.createData()
        self.hmodel = convex_hulls(robot).collision_model  # same geometries, pairs and order: hulls of meshes
        self.hdata = self.hmodel.createData()  # placed from cmodel's placements (obstacles may move)
        self.mdata = cmodel.createData()
        for gd in (self.hdata, self.mdata):
            for req in gd.distanceRequests:
                req.gjk_tolerance = GJK_TOLERANCE
        active = list(robot.collision_data.activeCollisionPairs)
        self.active = np.array([k for k in range(self.npairs) if active[k]], dtype=np.intp)
        self.active_list: list[int] = self.active.tolist()
        geoms, hgeoms = cmodel.geometryObjects, self.hmodel.geometryObjects
        mesh = [isinstance(go.geometry, coal.BVHModelBase) for go in geoms]
        changed = [
            mesh[g] and not isinstance(hgeoms[g].geometry, coal.BVHModelBase) for g in range(self.ngeoms)
        ]
        plane = [isinstance(go.geometry, coal.Plane) for go in geoms]
        pairs = self.bounds.pairs.tolist()
        #: the hull distance is the distance (no hull replaced a mesh in the pair)
        self.exact = [not (changed[a] or changed[b]) for a, b in pairs]
        #: a mesh and a plane: Coal's mesh distance is wrong there, its collision test decides
        self.hull_only = [(mesh[a] and plane[b]) or (mesh[b] and plane[a]) for a, b in pairs]
        radius = self.bounds.radius
        coef = self.bounds.pair_coefficients
        for k in self.active_list:
            a, b = pairs[k]
            if coef[k].any() and not (math.isfinite(radius[a]) and math.isfinite(radius[b])):
                g = a if not math.isfinite(radius[a]) else b
                raise InvalidArgument(
                    f"certified collision checking: geometry {geoms[g].name!r} is unbounded and moves relative "
                    f"to the other geometry of pair ({geoms[a].name!r}, {geoms[b].name!r}): no motion bound "
                    f"exists; use a bounded shape or deactivate the pair"
                )
        # the obstacles' placements (set_obstacle_placement moves them): a change clears the endpoint cache, and
        # rebuilds the bounds for an obstacle attached to a link
        self.watched = [(g, geoms[g].parentJoint != 0) for g in sorted(_obstacle_ids(robot))]
        self.watched_objects = [geoms[g] for g, _ in self.watched]  # references into cmodel
        self.placements = self._placements()
        #: endpoint distances by (margin, bytes of q): (d, inferred pairs, closest computed pair)
        self.cache: OrderedDict[tuple[float, bytes], tuple[list[float], set[int], int]] = OrderedDict()
        self.margin_written = 0.0
        self.names = [(geoms[a].name, geoms[b].name) for a, b in pairs]
        self.links = [(link_name(robot, a), link_name(robot, b)) for a, b in pairs]
        self.queries = 0
        self.samples = 0
        self._B = np.zeros(self.npairs)  # the pair bounds of the segment being checked

    def _placements(self) -> list[bytes]:
        return [go.placement.homogeneous.tobytes() for go in self.watched_objects]

    def stale(self, robot: Robot) -> bool:
        """Whether the engine no longer matches the robot (rebuild it); clears the endpoint cache when an
        obstacle moved."""
        cmodel = robot.collision_model
        if (
            cmodel is not self.cmodel
            or cmodel.ngeoms != self.ngeoms
            or len(cmodel.collisionPairs) != self.npairs
            or robot.collision_data is not self.source_cdata
        ):
            return True
        if not self.watched:
            return False
        now = self._placements()
        if now == self.placements:
            return False
        if any(
            attached and a != b
            for (_, attached), a, b in zip(self.watched, now, self.placements, strict=True)
        ):
            return True
        self.cache.clear()
        self.placements = now
        return False

    # -- distances at one configuration --------------------------------------------------------------------
    def evaluate(self, q: np.ndarray, pairs: list[int], d: Any, margin: float, tol: float, stop: bool) -> int:
        """Write into d[k] a lower bound (+ tolerance) of the distance at q of each pair k of ``pairs``: the
        hull distance, or the mesh distance when the hulls are closer than margin + tol. Returns the first pair
        in collision (distance ≤ margin, Coal's verdict), or −1; with ``stop`` it returns at that pair."""
        model, data, cmodel, hmodel, hdata = self.model, self.data, self.cmodel, self.hmodel, self.hdata
        pin.updateGeometryPlacements(model, data, cmodel, hdata, q)
        self.samples += 1
        distance = pin.computeDistance
        exact, hull_only = self.exact, self.hull_only
        mesh_ready = False
        hit = -1
        threshold = margin + tol
        n = 0
        for k in pairs:
            dk = distance(hmodel, hdata, k).min_distance
            n += 1
            collides = dk <= margin
            if dk <= threshold and not exact[k]:
                if not mesh_ready:
                    pin.updateGeometryPlacements(model, data, cmodel, self.mdata)
                    mesh_ready = True
                n += 1
                if hull_only[k]:
                    if self.margin_written != margin:
                        for req in self.mdata.collisionRequests:
                            req.security_margin = margin
                        self.margin_written = margin
                    collides = pin.computeCollision(cmodel, self.mdata, k)
                    if collides:
                        dk = -math.inf
                else:
                    dm = distance(cmodel, self.mdata, k).min_distance
                    if dm > dk:
                        dk = dm
                    collides = dk <= margin
            d[k] = dk
            if collides and hit < 0:
                hit = k
                if stop:
                    break
        self.queries += n
        return hit

    def _store(self, key: Any, entry: tuple[list[float], set[int], int]) -> None:
        cache = self.cache
        cache[key] = entry
        if len(cache) > CACHE_SIZE:
            cache.popitem(last=False)

    def _lookup(self, key: Any, margin: float) -> tuple[list[float], set[int], int] | None:
        entry = self.cache.get(key)
        if entry is not None:
            self.cache.move_to_end(key)
        return entry

    def endpoint(self, q: np.ndarray, margin: float, tol: float) -> tuple[_Sample, int]:
        """Every active pair's distance at q (cached), and a colliding pair (or −1)."""
        key = (margin, q.tobytes())
        entry = self._lookup(key, margin)
        if entry is None:
            d = [math.inf] * self.npairs
            hit = self.evaluate(q, self.active_list, d, margin, tol, False)
            closest = min(self.active_list, key=d.__getitem__) if self.active_list else -1
            entry = (d, set(), closest)
            self._store(key, entry)
        d, inferred, closest = entry
        hit = closest if closest >= 0 and d[closest] <= margin else -1
        return _Sample(0.0, q, d, inferred, key), hit

    def _inferred_endpoint(
        self, q: np.ndarray, ref: _Sample, B: list[float], margin: float, tol: float
    ) -> tuple[_Sample, int]:
        """The distances at a new endpoint q from those at the other endpoint ``ref``: a pair with
        d_ref − B_k − tol > margin is free on the whole segment (one cone suffices) and gets the lower bound
        d_ref − B_k; the others are computed. A colliding q is not cached."""
        key = (margin, q.tobytes())
        entry = self._lookup(key, margin)
        if entry is not None:
            d, inferred, closest = entry
            return _Sample(1.0, q, d, inferred, key), (
                closest if closest >= 0 and d[closest] <= margin else -1
            )
        act = self.active
        lower = np.array(ref.d)[act] - self._B[act]
        free = lower > margin + tol
        full = np.full(self.npairs, math.inf)
        full[act[free]] = lower[free]
        d = full.tolist()
        need = act[~free].tolist()
        inferred = set(act[free].tolist())
        hit = self.evaluate(q, need, d, margin, tol, True) if need else -1
        if hit >= 0:
            return _Sample(1.0, q, d, inferred, None), hit
        closest = min(need, key=d.__getitem__) if need else -1
        self._store(key, (d, inferred, closest))
        return _Sample(1.0, q, d, inferred, key), -1

    def _start(self, q1: np.ndarray, q2: np.ndarray, margin: float, tol: float) -> tuple[Any, ...]:
        delta = pin.difference(self.model, q1, q2)
        Barr = self.bounds.pair_coefficients @ self.bounds.features(q1, q2, delta)
        self._B = Barr
        B = Barr.tolist()
        k1, k2 = (margin, q1.tobytes()), (margin, q2.tobytes())
        if k1 in self.cache or k2 not in self.cache:
            s0, hit0 = self.endpoint(q1, margin, tol)
            if hit0 >= 0:
                return s0, None, hit0, -1, B, delta
            s1, hit1 = self._inferred_endpoint(q2, s0, B, margin, tol)
        else:
            s1, hit1 = self.endpoint(q2, margin, tol)
            if hit1 >= 0:
                s1.t = 1.0
                return None, s1, -1, hit1, B, delta
            s0, hit0 = self._inferred_endpoint(q1, s1, B, margin, tol)
        s0.t, s1.t = 0.0, 1.0
        return s0, s1, hit0, hit1, B, delta

    def _refine(self, s: _Sample, pairs: list[int], margin: float, tol: float) -> int:
        """Compute at the endpoint s the distances of ``pairs`` that were only inferred; a colliding pair or −1
        (the endpoint then leaves the cache)."""
        assert s.inferred is not None
        s.inferred.difference_update(pairs)
        hit = self.evaluate(s.q, pairs, s.d, margin, tol, True)
        if hit >= 0 and s.key is not None:
            self.cache.pop(s.key, None)
        return hit

    def _split(
        self, a: _Sample, b: _Sample, P: list[int], B: list[float], margin: float, tol: float, floor: float
    ) -> tuple[list[int], int, int, float, _Sample | None]:
        """Test the pairs P on [a, b]: (the uncertified ones, one of them below the floor or −1, a colliding
        pair found while computing an inferred endpoint distance or −1, the smallest slack, that endpoint)."""
        dt = b.t - a.t
        twice = 2.0 * (margin + tol)
        ad, bd = a.d, b.d
        ai, bi = a.inferred, b.inferred
        F: list[int] = []
        low = -1
        best = math.inf
        redo: list[int] = []
        if len(P) > 24 and type(ad) is list and type(bd) is list:  # many pairs (two endpoints): numpy first
            idx = self.active if P is self.active_list else np.array(P, dtype=np.intp)
            slack_all = np.array(ad)[idx] + np.array(bd)[idx] - self._B[idx] * dt - twice
            ok = slack_all > 0.0
            if ok.any():
                best = float(slack_all[ok].min())
            P = idx[~ok].tolist()
        for k in P:
            bk = B[k] * dt
            slack = ad[k] + bd[k] - bk - twice
            if slack > 0.0:
                if slack < best:
                    best = slack
            elif (ai and k in ai) or (bi and k in bi):
                redo.append(k)
            else:
                F.append(k)
                if bk < floor and low < 0:
                    low = k
        if redo:
            for s, inferred in ((a, ai), (b, bi)):
                if inferred:
                    ks = [k for k in redo if k in inferred]
                    if ks:
                        hit = self._refine(s, ks, margin, tol)
                        if hit >= 0:
                            return F, low, hit, best, s
            for k in redo:
                bk = B[k] * dt
                slack = ad[k] + bd[k] - bk - twice
                if slack > 0.0:
                    if slack < best:
                        best = slack
                else:
                    F.append(k)
                    if bk < floor and low < 0:
                        low = k
        return F, low, -1, best, None

    # -- one segment ---------------------------------------------------------------------------------------
    def check(
        self, q1: np.ndarray, q2: np.ndarray, margin: float, tol: float, floor: float, report: bool = False
    ) -> _Outcome:
        """Certify γ([0, 1]) breadth first (the midpoints first); stop at the first colliding sample or at
        the floor. ``report``: also track the certified clearance (``_Outcome.clearance``)."""
        out = _Outcome()
        s0, s1, hit0, hit1, B, _ = self._start(q1, q2, margin, tol)
        if hit0 >= 0:
            out.prefix = 0.0
            return out.collide(0.0, q1, hit0, float(s0.d[hit0]))
        if hit1 >= 0:
            return out.collide(1.0, q2, hit1, float(s1.d[hit1]))
        model, interpolate, evaluate, split = self.model, pin.interpolate, self.evaluate, self._split
        queue: deque[tuple[_Sample, _Sample, list[int]]] = deque([(s0, s1, self.active_list)])
        best = math.inf
        intervals = 0
        while queue:
            a, b, P = queue.popleft()
            intervals += 1
            F, low, hit, slack, at = split(a, b, P, B, margin, tol, floor)
            if slack < best:
                best = slack
            if at is not None:
                out.intervals = intervals
                return out.collide(at.t, at.q, hit, float(at.d[hit]))
            if not F:
                continue
            tm = 0.5 * (a.t + b.t)
            qm = interpolate(model, q1, q2, tm)
            if low >= 0:
                out.intervals = intervals
                return out.collide(tm, qm, low, float(min(a.d[low], b.d[low])), floor=True)
            dm: dict[int, float] = {}
            hit = evaluate(qm, F, dm, margin, tol, True)
            if hit >= 0:
                out.intervals = intervals
                return out.collide(tm, qm, hit, float(dm[hit]))
            s = _Sample(tm, qm, dm)
            queue.append((a, s, F))
            queue.append((s, b, F))
        out.intervals = intervals
        if report:
            out.clearance = best / 2.0 + margin
        return out

    def prefix(
        self, q1: np.ndarray, q2: np.ndarray, margin: float, tol: float, floor: float, step: float
    ) -> float:
        """The largest t (within ``step`` in the norm of q₂ ⊖ q₁, or exactly 1) with γ([0, t]) certified
        free: intervals left to right (depth first), a colliding sample discards everything to its right."""
        s0, s1, hit0, hit1, B, delta = self._start(q1, q2, margin, tol)
        if s0 is None:  # q2 (cached) collides: q1's distances are needed in full
            s0, hit0 = self.endpoint(q1, margin, tol)
        if hit0 >= 0:
            return 0.0
        if hit1 >= 0:  # q2 collides: its distances are incomplete, compute them all (not cached)
            d1 = [math.inf] * self.npairs
            self.evaluate(q2, self.active_list, d1, margin, tol, False)
            s1 = _Sample(1.0, q2, d1)
        length = float(np.linalg.norm(delta))
        model, interpolate, evaluate, split = self.model, pin.interpolate, self.evaluate, self._split
        stack: list[tuple[_Sample, _Sample, list[int]]] = [(s0, s1, self.active_list)]
        reached = 0.0
        while stack:
            a, b, P = stack.pop()
            F, low, _, _, at = split(a, b, P, B, margin, tol, floor)
            if at is not None:  # an inferred distance at q2 turned out colliding
                if at.t == 0.0:
                    return 0.0
                d1 = [math.inf] * self.npairs
                self.evaluate(q2, self.active_list, d1, margin, tol, False)
                stack = [(s0, _Sample(1.0, q2, d1), self.active_list)]
                reached = 0.0
                continue
            if not F:
                reached = b.t
                continue
            if low >= 0 or (b.t - a.t) * length < step:
                return a.t
            tm = 0.5 * (a.t + b.t)
            qm = interpolate(model, q1, q2, tm)
            dm: dict[int, float] = {}
            s = _Sample(tm, qm, dm)
            if evaluate(qm, F, dm, margin, tol, False) >= 0:
                stack.clear()  # everything right of tm is beyond a collision
            else:
                stack.append((s, b, F))
            stack.append((a, s, F))
        return reached


#: Robot → its engine (rebuilt when the collision model, its pairs or its collision data change).
_ENGINES: weakref.WeakKeyDictionary[Robot, _Engine] = weakref.WeakKeyDictionary()


def _engine(robot: Robot) -> _Engine:
    eng = _ENGINES.get(robot)
    if eng is None or eng.stale(robot):
        eng = _Engine(robot)
        _ENGINES[robot] = eng
    return eng


def motion_bounds(robot: Robot) -> MotionBounds:
    """The :class:`MotionBounds` of ``robot``'s collision geometries and pairs (computed once per collision
    model and cached; rebuilt when the pairs, the geometries or ``robot.collision_data`` change).

    Raises:
        UnsupportedJoint: a joint type without a motion bound (composite, mimic, ellipsoid joints).
        InvalidArgument: an unbounded geometry (half-space, plane) that moves with the robot in an active pair.
    """
    if not isinstance(robot, Robot):
        raise InvalidArgument(f"motion_bounds: expected a Robot, received {type(robot).__name__}")
    return _engine(robot).bounds


# -- the public check -------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CertifiedSegment:
    """Outcome of :func:`certified_segment`.

    Attributes:
        in_collision: the segment could not be certified free: a sample of it is in collision (distance ≤
            margin), or (``floor``) the bisection reached the floor without certifying a pair.
        t: parameter in [0, 1] of the colliding sample found (first in the bisection order, midpoints first),
            or of the interval where the floor was reached; ``None`` when free.
        q: the configuration γ(t) (read-only), ``None`` when free.
        pair: the geometry names of the colliding (or uncertified) pair; links: their links. ``None`` when free.
        distance: the pair's distance at t [m] (Coal; ≤ margin for a colliding sample); NaN when free.
        floor: the verdict comes from the floor (no sample collides; the clearance is below margin +
            tolerance + floor somewhere near t), not from a colliding sample.
        clearance: when free, a certified lower bound of min_t min_pairs d(γ(t)) [m] (≥ the margin); when in
            collision, NaN.
        queries: pair distance computations (hull and mesh); samples: configurations evaluated (endpoints
            included); intervals: intervals examined.
        bound: the largest pair motion bound B_pair of the segment [m] (how much a pair distance can change
            from t = 0 to 1); length: ‖q₂ ⊖ q₁‖.
    """

    in_collision: bool
    t: float | None
    q: np.ndarray | None
    pair: tuple[str, str] | None
    links: tuple[str, str] | None
    distance: float
    floor: bool
    clearance: float
    queries: int
    samples: int
    intervals: int
    bound: float
    length: float

    @property
    def reason(self) -> str:
        """``"free"``, ``"collision"`` (a colliding sample) or ``"floor"`` (not certifiable above the floor)."""
        if not self.in_collision:
            return "free"
        return "floor" if self.floor else "collision"


def certified_segment(
    robot: Robot,
    q1: Any,
    q2: Any,
    *,
    margin: float = 0.0,
    tolerance: float = DEFAULT_TOLERANCE,
    floor: float = DEFAULT_FLOOR,
) -> CertifiedSegment:
    """Certify that the geodesic q₁ → q₂ is in C_free (module docstring), or find where it is not.

    Args:
        robot: the robot with its collision pairs and obstacles (the active pairs of ``robot.collision_data``).
        q1, q2: endpoint configurations (nq,).
        margin: safety distance ε ≥ 0 [m]: the segment is free when every pair stays farther than ε.
        tolerance: ≥ 0 [m], subtracted from every Coal distance (its GJK accuracy; default 1 µm).
        floor: > 0 [m]: an interval whose pair motion bound is below it is reported, not bisected.

    Returns:
        a :class:`CertifiedSegment`; ``in_collision=False`` is a proof (up to ``tolerance``) that
        d_k(γ(t)) > ε for every active pair k and every t ∈ [0, 1].

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: a bad q1 or q2. InvalidArgument: a bad margin,
        tolerance or floor; an unbounded moving geometry. UnsupportedJoint: a joint without a motion bound.
    """
    q1 = _validate.configuration(robot, q1, "q1")
    q2 = _validate.configuration(robot, q2, "q2")
    m = _validate.scalar(margin, "margin [m]", nonnegative=True)
    tol = _validate.scalar(tolerance, "tolerance [m]", nonnegative=True)
    fl = _validate.scalar(floor, "floor [m]", positive=True)
    eng = _engine(robot)
    q1, q2 = np.array(q1, dtype=float), np.array(q2, dtype=float)
    queries, samples = eng.queries, eng.samples
    out = eng.check(q1, q2, m, tol, fl, report=True)
    bounds = eng.bounds.pair_bounds(q1, q2)[eng.active]
    length = float(np.linalg.norm(pin.difference(robot.model, q1, q2)))
    q_out = None
    if out.q is not None:
        q_out = np.array(out.q, dtype=float)
        q_out.setflags(write=False)
    free = out.free
    return CertifiedSegment(
        in_collision=not free,
        t=None if free else out.t,
        q=None if free else q_out,
        pair=None if free else eng.names[out.pair],
        links=None if free else eng.links[out.pair],
        distance=math.nan if free else out.distance,
        floor=out.floor,
        clearance=out.clearance if free else math.nan,
        queries=eng.queries - queries,
        samples=eng.samples - samples,
        intervals=out.intervals,
        bound=float(bounds.max()) if bounds.size else 0.0,
        length=length,
    )
