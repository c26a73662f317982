"""Errata of Chapter 6 (motion planning), §6.1, §6.3 and §6.4, found by computation; §6.2's are in
:mod:`.chapter7`, next to the collision layer they are measured on.

Each printed claim of §6.1 (configuration spaces), §6.3 (combinatorial planning) and §6.4 (sampling-based
planning) is measured here on the model or the geometry it speaks of: Pinocchio's Lie groups (``SO2``,
``pin.interpolate`` and ``pin.difference`` on Talos and the Panda), Coal's signed distances (the boundary of a
translating disc's C-obstacle), closed-form planar geometry in numpy,
``scipy.spatial`` (``cKDTree`` for nearest neighbours, ``Voronoi`` and ``ConvexHull`` for the cells of a tree)
and ``scipy.ndimage`` (a grid's connected components). The planners measured are small ones written in this
module (a PRM's candidate edges in the plane, RRT's nearest-node rule), so that an erratum measures the notes'
statement itself and not a particular implementation of ``robokit.planning``.

Checked and right as printed (no erratum; the functions below and ``tests/errata/test_errata_ch6.py`` measure
them): §6.1.1 "quaternions of dimension 4 can be used to represent rotations of SO(3), a manifold of dimension
3" (:func:`numerical_dimensions`: nq = nv + 1 for a free-flyer, its tangent rank 3 on the quaternion); §6.3.2
"a simple to implement, O(n log n)-time algorithm" for the sweep with a balanced search tree
(:func:`sweep_work`); Chvátal's theorem of §6.4.4, ⌊n/3⌋ guards always sufficient (:func:`fisk_guards`, Fisk's
proof run on random polygons) and sometimes necessary (:func:`comb_polygon`, whose tooth tips no single point
sees two of: :func:`comb_witnesses_disjoint`).

Bibliographic statements are reading-based (no computation checks them) and are folded into the entry of the
same section: §6.4.4's "PRM ... introduced in 1994" (its first papers, [Kavraki, Latombe 1994] and
[Overmars, Švestka 1994]; the reference article is [Kavraki, Švestka, Latombe, Overmars 1996]) and
"Visibility-PRM, introduced by Laumond in 2000" ([Siméon, Laumond, Nissoux 2000]: three authors). The sweep's
balanced tree is that of [de Berg et al. 2008, ch. 2]; RRT is [LaValle 1998].

Conventions: planar configurations in the unit square [0, 1]² (dimensionless) unless a model is named; angles
in radians; a polygon is a (k, 2) array of vertices in counter-clockwise order.
"""

from __future__ import annotations

import bisect
import functools
import itertools
import math
from collections.abc import Callable

import coal
import numpy as np
import pinocchio as pin
from scipy import ndimage
from scipy.spatial import ConvexHull, Voronoi, cKDTree

from robokit.errata import Erratum, max_error

__all__ = [
    "ERRATA",
    "ONE_DOF_JOINTS",
    "c_obstacle_boundary",
    "candidate_edges",
    "comb_polygon",
    "comb_witnesses_disjoint",
    "fisk_guards",
    "grid_planner_succeeds",
    "growth_exponent",
    "joint_placement",
    "numerical_dimensions",
    "printed_square_distance",
    "rrt_extension_counts",
    "segment_in_polygon",
    "sweep_work",
    "torus_distance",
    "voronoi_areas",
    "wrapped_square_distance",
]


# ---------------------------------------------------------------------------------------------------------
# §6.1.1 and §6.1.3: configuration spaces
# ---------------------------------------------------------------------------------------------------------


def numerical_dimensions(model: pin.Model) -> list[tuple[str, int, int]]:
    """§6.1.1: (joint kind, numerical dimension nq, manifold dimension nv) of each joint of ``model``.

    A free-flyer has nq = 7 (a position and a unit quaternion) for nv = 6; a continuous joint nq = 2 (cos, sin)
    for nv = 1: "the numerical dimension used to represent 𝒞 is not necessarily the same as the actual
    dimension of the manifold".
    """
    return [(joint.shortname(), joint.nq, joint.nv) for joint in model.joints[1:]]


def joint_placement(joint: pin.JointModel, v: np.ndarray) -> pin.SE3:
    """§6.1.2's map of a joint into SE(3): the placement of a joint of kind ``joint`` (alone on a model, at the
    origin) at the configuration neutral ⊕ v, ``v`` in its tangent space (nv,), by ``pin.forwardKinematics``."""
    model = pin.Model()
    model.addJoint(0, joint, pin.SE3.Identity(), "joint")
    data = model.createData()
    pin.forwardKinematics(model, data, pin.integrate(model, pin.neutral(model), np.asarray(v, dtype=float)))
    return data.oMi[1].copy()


#: The one-DoF joints compared by §6.1.2's erratum, with their placement at the angle or length x in closed form.
ONE_DOF_JOINTS: tuple[tuple[str, Callable[[], pin.JointModel], Callable[[float], pin.SE3]], ...] = (
    ("revolute z", pin.JointModelRZ, lambda x: pin.SE3(pin.exp3(np.array([0.0, 0.0, x])), np.zeros(3))),
    ("revolute x", pin.JointModelRX, lambda x: pin.SE3(pin.exp3(np.array([x, 0.0, 0.0])), np.zeros(3))),
    ("prismatic z", pin.JointModelPZ, lambda x: pin.SE3(np.eye(3), np.array([0.0, 0.0, x]))),
    ("continuous z", pin.JointModelRUBZ, lambda x: pin.SE3(pin.exp3(np.array([0.0, 0.0, x])), np.zeros(3))),
)


def _check_joint_maps(rng: np.random.Generator) -> tuple[float, float]:
    xs = rng.uniform(-2.0, 2.0, 20)
    placements = {
        name: [joint_placement(make(), np.array([x])) for x in xs] for name, make, _ in ONE_DOF_JOINTS
    }
    differ = []
    for a, b in itertools.combinations(("revolute z", "revolute x", "prismatic z"), 2):
        differ.append(
            max(
                float(np.linalg.norm(pin.log6(Ma.inverse() * Mb)))
                for Ma, Mb in zip(placements[a], placements[b], strict=True)
            )
        )
    closed_form = [
        float(np.linalg.norm(pin.log6(M.inverse() * form(x))))
        for name, _, form in ONE_DOF_JOINTS
        for M, x in zip(placements[name], xs, strict=True)
    ]
    return min(differ), max_error(closed_form)


_TORUS = pin.liegroups.SO2() * pin.liegroups.SO2()


def _on_torus(theta: np.ndarray) -> np.ndarray:
    """(θ₁, θ₂) → Pinocchio's SO(2) × SO(2) coordinates (cos θ₁, sin θ₁, cos θ₂, sin θ₂)."""
    return np.array([math.cos(theta[0]), math.sin(theta[0]), math.cos(theta[1]), math.sin(theta[1])])


def printed_square_distance(theta1: np.ndarray, theta2: np.ndarray) -> float:
    """§6.1.3 as printed: the double pendulum's 𝒞 "seen as [0, 2π] × [0, 2π]": the Euclidean distance of the
    square, ‖θ₂ − θ₁‖, for angles in [0, 2π)."""
    return float(np.linalg.norm(np.asarray(theta2) - np.asarray(theta1)))


def wrapped_square_distance(theta1: np.ndarray, theta2: np.ndarray) -> float:
    """The square with its opposite edges identified (θ ≡ θ + 2π): ‖wrap(θ₂ − θ₁)‖, wrap into [−π, π)."""
    d = (np.asarray(theta2) - np.asarray(theta1) + math.pi) % (2.0 * math.pi) - math.pi
    return float(np.linalg.norm(d))


def torus_distance(theta1: np.ndarray, theta2: np.ndarray) -> float:
    """The geodesic distance on T² = S¹ × S¹ by Pinocchio: ‖difference‖ on ``SO2() * SO2()``."""
    return float(np.linalg.norm(_TORUS.difference(_on_torus(theta1), _on_torus(theta2))))


def _check_torus_square(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for k in range(60):
        if k % 2 == 0:  # a pair on either side of the seam θ = 0 ≡ 2π, in one or both angles
            a = rng.uniform(0.0, 0.3, 2)
            b = 2.0 * math.pi - rng.uniform(0.0, 0.3, 2)
            b[1] = b[1] if k % 4 == 0 else rng.uniform(0.0, 2.0 * math.pi)
        else:
            a, b = rng.uniform(0.0, 2.0 * math.pi, (2, 2))
        truth = torus_distance(a, b)
        printed.append(abs(printed_square_distance(a, b) - truth))
        corrected.append(abs(wrapped_square_distance(a, b) - truth))
    return max_error(printed), max_error(corrected)


@functools.lru_cache(maxsize=1)
def _talos() -> pin.Model:
    import robokit

    return robokit.load("talos").model


def _revolute_coordinates(model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices in q of the revolute (1-coordinate, 1-DoF, not prismatic) joints, and their limits."""
    idx = [
        j.idx_q
        for j in model.joints[1:]
        if j.nq == 1 and j.nv == 1 and "Prismatic" not in j.shortname() and j.shortname()[-2] != "P"
    ]
    ids = np.array(idx, dtype=int)
    return ids, model.lowerPositionLimit[ids], model.upperPositionLimit[ids]


def _leaves_limits_on_s1(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the short way around S¹ from a to b (per coordinate) passes outside [lo, hi] somewhere."""
    d = (b - a + math.pi) % (2.0 * math.pi) - math.pi
    for t in np.linspace(0.0, 1.0, 41):
        x = (a + t * d + math.pi) % (2.0 * math.pi) - math.pi  # the point of S¹, as an angle in [−π, π)
        inside = ((x >= lo - 1e-12) & (x <= hi + 1e-12)) | ((x + 2 * math.pi >= lo) & (x + 2 * math.pi <= hi))
        inside |= (x - 2 * math.pi >= lo) & (x - 2 * math.pi <= hi)
        if not inside.all():
            return True
    return False


def _check_humanoid_s1(rng: np.random.Generator) -> tuple[float, float]:
    model = _talos()
    ids, lo, hi = _revolute_coordinates(model)
    q_ref = pin.neutral(model)
    printed, corrected = [], []
    for _ in range(60):
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        printed.append(float(_leaves_limits_on_s1(a, b, lo, hi)))
        q1, q2 = q_ref.copy(), q_ref.copy()
        q1[ids], q2[ids] = a, b
        out = 0.0
        for t in np.linspace(0.0, 1.0, 21):  # Pinocchio's geodesic of a revolute joint: the interval's
            x = pin.interpolate(model, q1, q2, t)[ids]
            out = max(out, float(np.max(np.maximum(lo - x, x - hi))))
        corrected.append(max(out, 0.0))
    return float(np.mean(printed)), max_error(corrected)


# ---------------------------------------------------------------------------------------------------------
# §6.3.2: completeness, the sweep
# ---------------------------------------------------------------------------------------------------------

#: The resolution-completeness scene: the unit square, a wall x ∈ [0.45, 0.55] with one gap, a grid of cells
#: of side 1/GRID_CELLS.
GRID_CELLS = 20
WALL_COLUMNS = (9, 10)  # the grid columns [0.45, 0.5] and [0.5, 0.55] that the wall fills


def _segment_hits_box(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the closed segment p–q meets the closed box [lo, hi] (Liang–Barsky clipping)."""
    t0, t1 = 0.0, 1.0
    d = q - p
    for k in range(2):
        if abs(d[k]) < 1e-15:
            if not lo[k] <= p[k] <= hi[k]:
                return False
            continue
        a, b = (lo[k] - p[k]) / d[k], (hi[k] - p[k]) / d[k]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
        if t0 > t1:
            return False
    return True


def grid_planner_succeeds(gap_low: float, gap_width: float, start_y: float, goal_y: float) -> bool:
    """A resolution-complete planner on the wall scene: a grid of GRID_CELLS² cells, a cell free when it
    meets no obstacle (conservative), the start's and goal's cells connected through free cells (4-neighbours,
    ``scipy.ndimage.label``)."""
    h = 1.0 / GRID_CELLS
    free = np.ones((GRID_CELLS, GRID_CELLS), dtype=bool)  # [column i (x), row j (y)]
    for i in WALL_COLUMNS:
        for j in range(GRID_CELLS):
            free[i, j] = j * h >= gap_low - 1e-12 and (j + 1) * h <= gap_low + gap_width + 1e-12
    labels, _ = ndimage.label(free)
    start = labels[2, min(int(start_y / h), GRID_CELLS - 1)]
    goal = labels[GRID_CELLS - 3, min(int(goal_y / h), GRID_CELLS - 1)]
    return bool(start and start == goal)


def _exact_planner_succeeds(gap_low: float, gap_width: float, start_y: float, goal_y: float) -> bool:
    """The complete planner on the wall scene: the polyline start → the gap's middle → goal, its segments
    checked exactly against the wall's two boxes."""
    boxes = [
        (np.array([0.45, -1.0]), np.array([0.55, gap_low])),
        (np.array([0.45, gap_low + gap_width]), np.array([0.55, 2.0])),
    ]
    mid = gap_low + 0.5 * gap_width
    path = [np.array(p) for p in ((0.1, start_y), (0.4, mid), (0.6, mid), (0.9, goal_y))]
    return not any(_segment_hits_box(a, b, lo, hi) for a, b in itertools.pairwise(path) for lo, hi in boxes)


def _check_resolution_complete(rng: np.random.Generator) -> tuple[float, float]:
    h = 1.0 / GRID_CELLS
    missed, disagree = [], []
    for _ in range(80):
        gap_low, gap_width = rng.uniform(0.2, 0.7), rng.uniform(0.2 * h, 2.5 * h)
        start_y, goal_y = rng.uniform(0.05, 0.95, 2)
        exact = _exact_planner_succeeds(gap_low, gap_width, start_y, goal_y)
        grid = grid_planner_succeeds(gap_low, gap_width, start_y, goal_y)
        # resolvable at resolution h: the gap holds a whole cell of the grid
        resolvable = math.floor((gap_low + gap_width) / h + 1e-12) - math.ceil(gap_low / h - 1e-12) >= 1
        missed.append(float(exact and not grid))
        disagree.append(float(grid != resolvable) + float(not exact))
    return float(np.mean(missed)), max_error(disagree)


def sweep_work(lefts: np.ndarray, rights: np.ndarray, heights: np.ndarray) -> tuple[int, int]:
    """§6.3.2's sweep over horizontal edges (x from ``lefts`` to ``rights`` at y = ``heights``), the active
    edges kept vertically sorted: (element moves + comparisons with a sorted array (a Python list: an insertion
    or deletion at index i of a list of length L moves L − i elements), comparisons with a balanced search
    tree (⌈log₂(L + 1)⌉ per insertion, search and deletion)).

    Events are visited by abscissa (O(n log n) for the sort, the same for both structures, not counted).
    """
    events = sorted(
        [(float(x), 1, k) for k, x in enumerate(lefts)] + [(float(x), 0, k) for k, x in enumerate(rights)]
    )
    active: list[float] = []
    array_work = tree_work = 0
    for _, kind, k in events:
        y = float(heights[k])
        size = len(active)
        search = math.ceil(math.log2(size + 1)) if size else 0
        i = bisect.bisect_left(active, y)
        if kind == 1:
            active.insert(i, y)
            array_work += search + (size - i)
        else:
            active.pop(i)
            array_work += search + (size - i - 1)
        tree_work += max(search, 1)
    return array_work, tree_work


def _stacked_edges(rng: np.random.Generator, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """m thin slats stacked in y, all crossing the middle of the square: 2m long horizontal edges (the slats'
    tops and bottoms; n = 4m vertices), active all at once across the middle."""
    y = np.sort(rng.uniform(0.0, 1.0, m))
    lefts, rights = rng.uniform(0.0, 0.4, m), rng.uniform(0.6, 1.0, m)
    thickness = 0.1 / m
    return np.tile(lefts, 2), np.tile(rights, 2), np.concatenate([y, y + thickness])


def growth_exponent(sizes: np.ndarray, counts: np.ndarray) -> float:
    """The least-squares slope of log(count) against log(size)."""
    return float(np.polyfit(np.log(np.asarray(sizes, float)), np.log(np.asarray(counts, float)), 1)[0])


def _check_sweep_list(rng: np.random.Generator) -> tuple[float, float]:
    ms = (50, 400)
    ratios: dict[str, list[float]] = {"array": [], "tree": []}  # work / (n log₂ n), n = 4m vertices
    for m in ms:
        n = 4 * m
        array_work, tree_work = sweep_work(*_stacked_edges(rng, m))
        ratios["array"].append(array_work / (n * math.log2(n)))
        ratios["tree"].append(tree_work / (n * math.log2(n)))
    # O(n log n) means work / (n log n) stays bounded: its growth from n = 200 to 1600
    return ratios["array"][1] / ratios["array"][0] - 1.0, abs(ratios["tree"][1] / ratios["tree"][0] - 1.0)


def _prism_distance(shape: coal.CollisionGeometry, t: np.ndarray, obstacle: coal.CollisionGeometry) -> float:
    """Coal's signed distance [m] between ``shape`` translated to (t, 0) and ``obstacle`` at the origin."""
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    T = coal.Transform3s(np.eye(3), np.array([t[0], t[1], 0.0]))
    return float(coal.distance(shape, T, obstacle, coal.Transform3s(), req, coal.DistanceResult()))


def c_obstacle_boundary(
    robot: coal.CollisionGeometry, obstacle: coal.CollisionGeometry, angles: np.ndarray, reach: float = 3.0
) -> np.ndarray:
    """Points (k, 2) of the boundary of the C-obstacle of a translating ``robot`` (a prism over its planar
    shape) around ``obstacle`` (centred at the origin), one along each ray from the origin at ``angles``:
    where Coal's signed distance changes sign, by bisection to 1e-11 m."""
    out = np.empty((len(angles), 2))
    for k, a in enumerate(angles):
        u = np.array([math.cos(a), math.sin(a)])
        lo, hi = 0.0, reach  # in collision at the centre, free at the reach
        while hi - lo > 1e-11:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _prism_distance(robot, mid * u, obstacle) < 0.0 else (lo, mid)
        out[k] = 0.5 * (lo + hi) * u
    return out


def _curved_fraction(
    robot: coal.CollisionGeometry, obstacle: coal.CollisionGeometry, angles: np.ndarray
) -> float:
    """The fraction of the rays at ``angles`` at which the C-obstacle's boundary is curved: the middle of three
    boundary points 1e-3 rad apart lies off the chord of the other two by more than 1e-8 m (a straight edge
    gives 0)."""
    curved = 0
    for a in angles:
        p1, p2, p3 = c_obstacle_boundary(robot, obstacle, np.array([a - 1e-3, a, a + 1e-3]))
        chord = p3 - p1
        off = abs(chord[0] * (p2[1] - p1[1]) - chord[1] * (p2[0] - p1[0])) / float(np.linalg.norm(chord))
        curved += off > 1e-8
    return curved / len(angles)


def _check_disc_robot(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(2):
        a, b = rng.uniform(0.3, 0.8, 2)
        obstacle = coal.Box(2 * a, 2 * b, 1.0)  # an axis-aligned rectangle (a prism), centred at the origin
        r = rng.uniform(0.1, 0.3)
        phi = rng.uniform(
            0.1, 0.5 * math.pi - 0.1, 20
        )  # rays aimed at the C-obstacle's corner (a, b) + r u(φ)
        rays = np.arctan2(b + r * np.sin(phi), a + r * np.cos(phi))
        printed.append(_curved_fraction(coal.Cylinder(r, 1.0), obstacle, rays))  # a disc robot
        sx, sy = rng.uniform(
            0.1, 0.3, 2
        )  # a rectangular robot: its C-obstacle is the rectangle (a + sx, b + sy)
        P = c_obstacle_boundary(coal.Box(2 * sx, 2 * sy, 1.0), obstacle, rng.uniform(0.0, 2.0 * math.pi, 20))
        corrected.append(
            float(np.max(np.abs(np.maximum(np.abs(P[:, 0]) - a - sx, np.abs(P[:, 1]) - b - sy))))
        )
    return float(np.min(printed)), max_error(corrected)


# ---------------------------------------------------------------------------------------------------------
# §6.4.4: PRM's edge checks, Chvátal's art gallery theorem
# ---------------------------------------------------------------------------------------------------------

#: The PRM scene: two boxes (lo, hi) in the unit square.
PRM_BOXES = ((np.array([0.2, 0.1]), np.array([0.4, 0.7])), (np.array([0.6, 0.3]), np.array([0.8, 0.9])))


def _free_samples(rng: np.random.Generator, n: int) -> np.ndarray:
    out = np.empty((0, 2))
    while len(out) < n:
        x = rng.uniform(0.0, 1.0, (2 * n, 2))
        hit = np.zeros(len(x), dtype=bool)
        for lo, hi in PRM_BOXES:
            hit |= np.all((x > lo) & (x < hi), axis=1)
        out = np.vstack([out, x[~hit]])
    return out[:n]


def candidate_edges(nodes: np.ndarray, *, connect: str, radius: float = 0.15, k: int = 10) -> int:
    """The number of edges a PRM checks for collision on ``nodes`` (n, 2): every pair (``"all"``), the pairs
    closer than ``radius`` (``"radius"``), or each node with its ``k`` nearest (``"knn"``, an undirected pair
    checked once); ``scipy.spatial.cKDTree`` finds the neighbours."""
    n = len(nodes)
    if connect == "all":
        return n * (n - 1) // 2
    tree = cKDTree(nodes)
    if connect == "radius":
        return len(tree.query_pairs(radius))
    _, idx = tree.query(nodes, k + 1)
    pairs = {(min(i, int(j)), max(i, int(j))) for i in range(n) for j in idx[i, 1:]}
    return len(pairs)


def _check_prm_quadratic(rng: np.random.Generator) -> tuple[float, float]:
    sizes = np.array([200, 800])
    counts: dict[str, list[int]] = {"all": [], "radius": [], "knn": []}
    for n in sizes:
        nodes = _free_samples(rng, int(n))
        for connect in counts:
            counts[connect].append(candidate_edges(nodes, connect=connect))
    slopes = {c: growth_exponent(sizes, np.array(v)) for c, v in counts.items()}
    printed = abs(slopes["knn"] - 2.0)  # "quadratically": the k-nearest PRM's checks do not grow like n²
    corrected = max(abs(slopes["all"] - 2.0), abs(slopes["radius"] - 2.0), abs(slopes["knn"] - 1.0))
    return printed, corrected


def comb_polygon(k: int) -> np.ndarray:
    """Chvátal's comb: a simple polygon of n = 3k vertices, counter-clockwise, that needs k = n/3 guards.

    A base [0, 2k − 1] × [0, 1] with k triangular teeth of height 3 on top, tooth i over [2i, 2i + 1] with
    its tip at (2i + ½, 4); the outer teeth's outer sides run down to the base's bottom corners. Below a
    tooth's opening, the points that see its tip form a cone too narrow to meet the next tooth's: no point
    sees two tips (:func:`comb_witnesses_disjoint`).
    """
    pts = [(0.0, 0.0), (2.0 * k - 1.0, 0.0)]
    for i in reversed(range(k)):  # right to left along the top: a tooth's right foot, its tip, its left foot
        if i < k - 1:
            pts.append((2.0 * i + 1.0, 1.0))
        pts.append((2.0 * i + 0.5, 4.0))
        if i > 0:
            pts.append((2.0 * i, 1.0))
    return np.array(pts, dtype=float)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _point_in_polygon(p: np.ndarray, poly: np.ndarray) -> bool:
    inside = False
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            inside ^= bool(p[0] < x)
    return inside


def segment_in_polygon(p: np.ndarray, q: np.ndarray, poly: np.ndarray) -> bool:
    """Whether the segment p–q lies in the closed simple polygon ``poly`` (p sees q): it crosses no edge
    properly and its midpoint and sample points are inside (a boundary touch is allowed)."""
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        d1, d2 = _cross(a, b, p), _cross(a, b, q)
        d3, d4 = _cross(p, q, a), _cross(p, q, b)
        if d1 * d2 < -1e-12 and d3 * d4 < -1e-12:
            return False
    for t in np.linspace(0.05, 0.95, 19):
        m = p + t * (q - p)
        if not _point_in_polygon(m, poly) and not _on_boundary(m, poly):
            return False
    return True


def _on_boundary(p: np.ndarray, poly: np.ndarray) -> bool:
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        within_x = min(a[0], b[0]) - 1e-9 <= p[0] <= max(a[0], b[0]) + 1e-9
        within_y = min(a[1], b[1]) - 1e-9 <= p[1] <= max(a[1], b[1]) + 1e-9
        if abs(_cross(a, b, p)) < 1e-9 and within_x and within_y:
            return True
    return False


def comb_witnesses_disjoint(k: int, grid: int = 60) -> bool:
    """Whether no point of a ``grid`` × ``grid`` lattice inside the comb of k teeth sees two tooth tips (the
    tips' middles): then k guards are necessary (each tip needs its own guard)."""
    poly = comb_polygon(k)
    tips = np.array([(2.0 * i + 0.5, 4.0 - 1e-6) for i in range(k)])
    xs = np.linspace(0.01, 2.0 * k - 1.01, grid)
    ys = np.linspace(0.01, 3.99, grid)
    for x in xs:
        for y in ys:
            p = np.array([x, y])
            if not _point_in_polygon(p, poly):
                continue
            if sum(segment_in_polygon(p, t, poly) for t in tips) > 1:
                return False
    return True


def _ear_clipping(poly: np.ndarray) -> list[tuple[int, int, int]]:
    """A triangulation of the simple CCW polygon by ear clipping (O(n³), small polygons)."""
    idx = list(range(len(poly)))
    triangles = []
    while len(idx) > 3:
        for j in range(len(idx)):
            a, b, c = idx[j - 1], idx[j], idx[(j + 1) % len(idx)]
            if _cross(poly[a], poly[b], poly[c]) <= 1e-12:
                continue  # a reflex (or flat) vertex is no ear
            tri = poly[[a, b, c]]
            if any(
                _point_in_polygon(poly[m], tri) for m in idx if m not in (a, b, c)
            ):  # another vertex inside: not an ear
                continue
            triangles.append((a, b, c))
            idx.pop(j)
            break
        else:  # numerical trouble: no ear found
            raise RuntimeError("ear clipping found no ear")
    triangles.append((idx[0], idx[1], idx[2]))
    return triangles


def fisk_guards(poly: np.ndarray) -> tuple[list[int], list[tuple[int, int, int]]]:
    """Fisk's proof of Chvátal's theorem run on ``poly``: triangulate, 3-colour the vertices (every triangle
    gets the three colours, by walking the dual tree), return the smallest colour class (≤ ⌊n/3⌋ vertices,
    one in every triangle, so they see the whole polygon) and the triangles."""
    triangles = _ear_clipping(poly)
    colour: dict[int, int] = {}
    a, b, c = triangles[0]
    colour.update({a: 0, b: 1, c: 2})
    pending = triangles[1:]
    while pending:
        for t in pending:
            known = [v for v in t if v in colour]
            if len(known) >= 2:
                for v in t:
                    if v not in colour:
                        colour[v] = 3 - colour[known[0]] - colour[known[1]]
                pending.remove(t)
                break
        else:
            raise RuntimeError("the triangulation's dual graph is not connected")
    classes = [[v for v, c in colour.items() if c == k] for k in range(3)]
    return min(classes, key=len), triangles


# ---------------------------------------------------------------------------------------------------------
# §6.4.5: trees, Voronoi bias, the step
# ---------------------------------------------------------------------------------------------------------


def voronoi_areas(points: np.ndarray) -> np.ndarray:
    """The areas of the Voronoi cells of ``points`` (n, 2) clipped to the unit square (``scipy.spatial
    .Voronoi`` of the points and their mirror images in the four sides: the cells of the originals are then
    bounded and end on the square's sides), each by ``ConvexHull``."""
    p = np.asarray(points, dtype=float)
    mirrored = [p, p * [-1, 1], p * [-1, 1] + [2, 0], p * [1, -1], p * [1, -1] + [0, 2]]
    vor = Voronoi(np.vstack(mirrored))
    areas = np.empty(len(p))
    for i in range(len(p)):
        region = vor.regions[vor.point_region[i]]
        areas[i] = ConvexHull(vor.vertices[region]).volume
    return areas


def rrt_extension_counts(
    nodes: np.ndarray, rng: np.random.Generator, samples: int, *, rule: str = "rrt"
) -> np.ndarray:
    """How often each node of the tree ``nodes`` (n, 2) is the one extended, over ``samples`` draws: by RRT's
    rule (the nearest node to a uniform q_dir in the unit square, §6.4.5's second procedure) or by the first
    procedure (``"random_node"``: a node picked uniformly, then a random direction)."""
    n = len(nodes)
    if rule == "random_node":
        return np.bincount(rng.integers(0, n, samples), minlength=n)
    _, nearest = cKDTree(nodes).query(rng.uniform(0.0, 1.0, (samples, 2)))
    return np.bincount(nearest, minlength=n)


def _check_voronoi_bias(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(3):
        nodes = rng.uniform(0.0, 1.0, (25, 2))
        areas = voronoi_areas(nodes)
        freq = rrt_extension_counts(nodes, rng, 20_000) / 20_000
        printed.append(1.0 - freq[np.argmax(areas)])  # extensions away from the biggest cell
        corrected.append(float(np.max(np.abs(freq - areas))))  # P(extend i) = area of i's cell
    return float(np.min(printed)), max_error(corrected)


def _steer_unrestricted(rng: np.random.Generator, step: float, samples: int) -> float:
    """The fraction of steers, from a uniform q_near toward a uniform q_dir in the unit square, that a step of
    ``step`` does not shorten (the distance to q_dir is at most the step: the tree jumps straight there)."""
    a, b = rng.uniform(0.0, 1.0, (2, samples, 2))
    return float(np.mean(np.linalg.norm(b - a, axis=1) <= step))


def _check_unit_step(rng: np.random.Generator) -> tuple[float, float]:
    diameter = math.sqrt(2.0)
    return _steer_unrestricted(rng, 1.0, 4000), _steer_unrestricted(rng, 0.05 * diameter, 4000)


# ---------------------------------------------------------------------------------------------------------
# The errata
# ---------------------------------------------------------------------------------------------------------

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        section="6.1.2",
        title="joints of one dimension differ by their map into SE(3), not only by the dimension",
        printed=(
            "Formally, a joint is a mapping from a manifold of dimension 1 ≤ p ≤ 6 into the solid placement "
            "SE(3). The difference between the joints is the dimension of the manifold, which can also be seen "
            "as the number of degrees of freedom of the joint."
        ),
        corrected=(
            "a joint is its manifold 𝒬 (dimension p = nv, its topology: an interval, S¹, SO(3), ...) and its "
            "map 𝒬 → SE(3): a revolute and a prismatic joint (p = 1 both) move the child differently, two "
            "revolute joints about different axes too, and a continuous joint (S¹) differs from a bounded "
            "revolute one (an interval) by its manifold, not its dimension"
        ),
        explanation=(
            "The dimension is one difference between joints, not the only one: the revolute and prismatic "
            "joints, both of dimension 1, map the same coordinate to a rotation or to a translation. What "
            "tells joints of the same dimension apart is the map (Pinocchio's joint models: RX, RY, RZ, PX, "
            "..., the continuous RUBZ)."
        ),
        metric=(
            "placements by pin.forwardKinematics of one-joint models at 20 random coordinates x ∈ [−2, 2]; "
            "printed: the smallest, over the pairs of revolute z, revolute x and prismatic z (all of dimension "
            "1), of the largest ‖log₆(M_a⁻¹ M_b)‖ (0 if joints of one dimension were alike); corrected: the "
            "largest ‖log₆‖ between each joint's placement and its map in closed form (exp3(x axis), x axis)"
        ),
        check=_check_joint_maps,
        threshold=0.1,
        tolerance=1e-12,
        kind="remark",
        hypothesis=(
            "'the difference' as one difference among others: two joints of one dimension still differ by "
            "their map into SE(3) (axis, rotation or translation) and by their manifold's topology"
        ),
    ),
    Erratum(
        section="6.1.3",
        title="the double pendulum's [0, 2π] × [0, 2π] is the torus only with its opposite edges identified",
        printed=(
            "In the case of a double pendulum, the workspace remains 𝔼². Because of the physical constraints "
            "on the structure of the system, the pendulum is parametrized by two angles θ₁ and θ₂. The "
            "configuration space is therefore a torus T² = S¹ × S¹, but can also be seen as [0, 2π] × [0, 2π]."
        ),
        corrected=(
            "T² = [0, 2π] × [0, 2π] with θ = 0 and θ = 2π identified in each angle (the quotient ℝ²/2πℤ²): "
            "distances, straight lines and nearest neighbours wrap, d(θ, θ′) = ‖wrap(θ′ − θ)‖ with wrap into "
            "[−π, π); the plain square puts a wall at the seam"
        ),
        explanation=(
            "As a set of parameters the square covers the torus, but a planner that measures and interpolates "
            "in the square, without the identification, sees two configurations on either side of θ = 0 ≡ 2π "
            "as almost 2π apart and joins them by a straight path across the whole square instead of the short "
            "one across the seam."
        ),
        metric=(
            "max |d − d_T²| [rad] over 60 pairs of angles (half of them on either side of the seam, within "
            "0.3 rad of it); d_T² the geodesic distance on Pinocchio's SO2() × SO2(); printed: the square's "
            "Euclidean distance ‖θ₂ − θ₁‖; corrected: ‖wrap(θ₂ − θ₁)‖"
        ),
        check=_check_torus_square,
        threshold=1.0,
        tolerance=1e-9,
        kind="remark",
        hypothesis=(
            "the edges θ = 0 and θ = 2π of the square are identified (glued) in both angles, so that distances"
            " and straight paths wrap around: only then is the square the torus"
        ),
    ),
    Erratum(
        section="6.1.3",
        title="a revolute joint with limits is an interval, not S¹; [0, 1] is a range after scaling",
        printed=(
            "The same general framework can be applied to more complex systems, such as humanoid robots. The "
            "workspace is 𝔼³, and the configuration q of a robot is represented by the concatenation of the "
            "parameters of each joint: q ∈ SE(3) (Position) × S₁ × ⋯ × S₁ (Revolute joints) × [0, 1] × ⋯ × "
            "[0, 1] (Prismatic & bounded joints)"
        ),
        corrected=(
            "q ∈ SE(3) × (S¹)^c × ∏ₖ [lower_k, upper_k]: S¹ only for the continuous (unlimited) revolute "
            "joints; a revolute joint with limits, as all of a humanoid's are, ranges over the interval of its "
            "limits, as a prismatic joint does over its own (metres, [0, 1] only after scaling), and paths "
            "between two configurations stay inside the interval"
        ),
        explanation=(
            "Every revolute joint of Talos has limits, so its factor is an interval, not the circle: the "
            "interval's geodesic is the plain difference (Pinocchio's revolute joints), while the circle's "
            "short way around can cross the excluded arc when a joint's range exceeds π (Talos' arms rotate "
            "over more than π). The prismatic ranges are lengths in metres (a few centimetres for the Panda's "
            "fingers): [0, 1] is their range scaled, a reading-based part of this remark."
        ),
        metric=(
            "fraction of 60 pairs of Talos configurations (its 32 revolute joints uniform within their limits, "
            "the free-flyer at the origin) whose straight path leaves the limits; printed: each revolute joint "
            "on S¹ (the short way around, 41 points along it); corrected: the largest excess over the limits "
            "[rad] of pin.interpolate (the model's geodesic, 21 points)"
        ),
        check=_check_humanoid_s1,
        threshold=0.1,
        tolerance=1e-12,
        kind="remark",
        hypothesis=(
            "the revolute joints are continuous (no limits); a revolute joint with limits, as every joint of a "
            "humanoid, is the interval of its limits, and [0, 1] stands for a prismatic range once scaled"
        ),
    ),
    Erratum(
        section="6.3.2",
        title="resolution completeness is weaker than completeness, not more ('even')",
        printed=(
            "Combinatorial planning was developed in the 80s, and remains close to the mathematical problem "
            "studied. It is extremely efficient for low-dimensional problems, and are complete and even "
            "sometimes resolution complete."
        ),
        corrected=(
            "complete, or (for the grid and cell methods) only resolution complete: a resolution-complete "
            "planner finds a path when one exists at its resolution, and may report failure on a problem "
            "whose only passages are narrower than a cell; completeness implies resolution completeness, not "
            "the converse"
        ),
        explanation=(
            "'Even' reads resolution completeness as a further guarantee. It is a weaker one: on a wall with a "
            "gap narrower than the grid's cells a resolution-complete planner (an occupancy grid, a cell free "
            "when it meets no obstacle) reports no path although one exists, which an exact (complete) planner "
            "finds."
        ),
        metric=(
            "fraction of 80 scenes (the unit square, a wall x ∈ [0.45, 0.55] with one gap of width U(0.2h, "
            "2.5h) at a random height, h = 1/20 the grid's cell; start x = 0.1, goal x = 0.9 at random "
            "heights), all solvable, on which the resolution-complete planner (the 20 × 20 grid, its free "
            "cells' components by scipy.ndimage.label) fails; corrected: the scenes where its answer differs "
            "from 'the gap holds a whole cell' or where the exact planner fails"
        ),
        check=_check_resolution_complete,
        threshold=0.2,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "the claim that resolution completeness comes on top of completeness: a resolution-complete "
            "planner (20 × 20 occupancy grid) should then solve every solvable scene, on 80 wall-with-a-gap "
            "scenes"
        ),
        truth=(
            "the exact free space (the square minus the wall's two boxes): a path through the gap, its "
            "segments checked against the boxes in closed form with numpy"
        ),
    ),
    Erratum(
        section="6.3.2",
        title="the sweep's sorted edges need a balanced search tree for O(n log n), not a list",
        printed=(
            "We sort the vertices by abscissa coordinate, and we handle extensions from left to right, while "
            "maintaining a vertically sorted list of edges. This leads to a simple to implement, O(n log n)"
            "-time algorithm, where n is the number of vertices of the obstacles."
        ),
        corrected=(
            "maintaining the edges that cross the sweep line, vertically sorted, in a balanced binary search "
            "tree (O(log n) per insertion, deletion and search of the edges above and below a vertex): O(n log "
            "n) in all. In a sorted array (a list) each insertion or deletion moves O(n) entries, O(n²) in all "
            "when O(n) edges are active at once"
        ),
        explanation=(
            "The O(n log n) bound holds for the sweep with a balanced tree [de Berg et al. 2008, ch. 2]; with "
            "a literal sorted list, the updates dominate: obstacles stacked so that most edges cross the "
            "sweep line together make the list's work grow like n², its ratio to n log n growing with n."
        ),
        metric=(
            "growth of (work / n log₂ n) from n = 200 to 1600 vertices (50 and 400 thin slats stacked at "
            "random heights, spanning random x-ranges that all cross the middle), work counted per event: "
            "printed, a sorted Python list (⌈log₂(L+1)⌉ comparisons + the L − i entries moved by an insertion "
            "or deletion at index i); corrected, a balanced tree (⌈log₂(L+1)⌉): |growth|"
        ),
        check=_check_sweep_list,
        threshold=1.0,
        tolerance=0.25,
        kind="remark",
        hypothesis=(
            "the 'sorted list of edges' is a balanced binary search tree (or any ordered structure with "
            "logarithmic insertion, deletion and neighbour search), not an array"
        ),
    ),
    Erratum(
        section="6.3.2",
        title="a disc robot's C-obstacles have circular arcs: C_free is not piecewise linear",
        printed=(
            "In the following, we will assume that 𝒞_free is piecewise linear, that is, it is the union of a "
            "finite number of polytopes. The robot can be either a point, a polygonal, or even a disc, which "
            "has the ability to move without rotation (that is, it can be translated)."
        ),
        corrected=(
            "for a point or a polygonal robot translating among polygons, 𝒞_obs = ∪ K_o ⊕ (−K_r) is a union "
            "of polygons and 𝒞_free is piecewise linear; a disc of radius r gives K_o ⊕ D_r, whose boundary has "
            "a circular arc of radius r at every convex corner of K_o: replace the disc by a circumscribed "
            "polygon (conservative) or use algorithms for arcs"
        ),
        explanation=(
            "The two sentences do not hold together for a disc: the translations t at which a disc touches a "
            "rectangle are the points at distance r from it, whose boundary is straight along the sides and "
            "round at the corners. No finite union of polytopes is that set; the decomposition and visibility "
            "algorithms of the section need their edges straight."
        ),
        metric=(
            "2 random rectangles (half sides U(0.3, 0.8) [m]); boundary points of the C-obstacle found along "
            "rays by bisection on Coal's signed distance (prisms); printed: the smallest fraction, over the 2, "
            "of 20 rays aimed at a corner at which the boundary of a disc's C-obstacle (radius U(0.1, 0.3) m) "
            "is curved (the middle of 3 points 1e-3 rad apart off their chord by > 1e-8 m); corrected: for a "
            "rectangular robot (half sides U(0.1, 0.3) m), the largest distance [m] of 20 boundary points from "
            "the rectangle K_o ⊕ (−K_r)"
        ),
        check=_check_disc_robot,
        threshold=0.5,
        tolerance=1e-5,
        kind="remark",
        hypothesis=(
            "the robot is a point or a polygon (then every C-obstacle K_o ⊕ (−K_r) is a polygon); a disc is "
            "replaced by a polygon that contains it, or the algorithms handle circular arcs"
        ),
    ),
    Erratum(
        section="6.4.4",
        title="PRM's edge checks grow quadratically only with all-pairs or fixed-radius connection",
        printed=(
            "A drawback of PRM is that it samples a lot of useless nodes, which quadratically increases the "
            "collision checking time."
        ),
        corrected=(
            "connecting each node to all others, or to all within a fixed radius, checks Θ(n²) edges; "
            "connecting it to its k nearest neighbours checks at most k n (PRM*'s shrinking radius γ(log n / "
            "n)^{1/d}: O(n log n)). The useless nodes still cost their own checks and their edges: "
            "Visibility-PRM keeps fewer of them"
        ),
        explanation=(
            "The quadratic growth is that of the connection strategy, not of PRM as such. A reading-based note, no "
            "computation checks it: PRM was introduced in 1994 in its first papers [Kavraki, Latombe 1994; "
            "Overmars, Švestka 1994], its reference article being [Kavraki, Švestka, Latombe, Overmars 1996]; "
            "Visibility-PRM is by Siméon, Laumond and Nissoux [Siméon, Laumond, Nissoux 2000], not Laumond "
            "alone."
        ),
        metric=(
            "log-log slopes of the number of candidate edges (the edges a PRM checks) against the number of "
            "nodes n = 200 and 800, uniform in the free part of the unit square with two boxes, neighbours by "
            "scipy.spatial.cKDTree; printed: |slope − 2| for k = 10 nearest; corrected: the largest of |slope − "
            "2| for all pairs and for radius 0.15 and |slope − 1| for k = 10 nearest"
        ),
        check=_check_prm_quadratic,
        threshold=0.5,
        tolerance=0.1,
        kind="remark",
        hypothesis=(
            "the roadmap connects every node to all others, or to all within a fixed radius; with k nearest "
            "neighbours the collision checks grow linearly in the number of nodes"
        ),
    ),
    Erratum(
        section="6.4.5",
        title="RRT extends each node with the probability of its Voronoi cell's area, not the biggest cell",
        printed=(
            "It improves exploration thanks to Voronoï biases: it statistically explores in the biggest "
            "Voronoï cell of the tree."
        ),
        corrected=(
            "each node of the tree is extended with probability vol(its Voronoi cell ∩ 𝒞) / vol(𝒞) (q_dir "
            "uniform): the bigger the cell, the likelier; the biggest cell is the single most likely, but most "
            "extensions happen elsewhere. The first procedure (a random node, a random direction) picks every "
            "node with probability 1/n and has no such bias"
        ),
        explanation=(
            "The Voronoi bias [LaValle 1998] is a statement in probability: the nearest node to a uniform "
            "sample is node i exactly when the sample falls in i's Voronoi cell. 'Explores in the biggest cell' "
            "holds only as 'is drawn most towards the big cells': with 25 nodes, the biggest cell gets a small "
            "share of the extensions."
        ),
        metric=(
            "3 random trees of 25 nodes in the unit square, 20 000 uniform q_dir each (nearest node by "
            "scipy.spatial.cKDTree); printed: the smallest fraction of extensions not at the node of the "
            "biggest cell (what 'explores in the biggest cell' leaves out); corrected: max |frequency − cell "
            "area| over the nodes, the areas by scipy.spatial.Voronoi clipped to the square"
        ),
        check=_check_voronoi_bias,
        threshold=0.5,
        tolerance=0.02,
        kind="remark",
        hypothesis=(
            "'statistically' as 'in probability, in proportion to the cell's area': each node is extended with "
            "the probability of its Voronoi cell, the biggest the most often but not most of the time"
        ),
    ),
    Erratum(
        section="6.4.5",
        title="'steer with 1 unit' needs a unit that is small against the C-space",
        printed=(
            "Pick a random node q_dir of the configuration space. Pick the q in the tree nearest to q_dir. "
            "Steer with 1 unit towards q_dir."
        ),
        corrected=(
            "steer by a step ε chosen for the C-space (a small fraction of its diameter, the coordinates made "
            "commensurate by the metric's weights: radians and metres are not the same unit), q_new = q_dir "
            "when d(q, q_dir) ≤ ε"
        ),
        explanation=(
            "A unit step is no step in a C-space whose extent is of the order of one unit (the unit square of "
            "planar scenes, a prismatic finger of a few centimetres, a wrist's few radians): the tree jumps "
            "straight to q_dir almost every time and loses the incremental growth, and long edges make "
            "collision checks and the Voronoi bias coarse."
        ),
        metric=(
            "fraction of 4000 steers, from a uniform q to a uniform q_dir in the unit square (diameter √2), "
            "that the step does not shorten (d(q, q_dir) ≤ step: the new node is q_dir itself); printed: step "
            "1; corrected: step 0.05 × the diameter"
        ),
        check=_check_unit_step,
        threshold=0.5,
        tolerance=0.05,
        kind="remark",
        hypothesis=(
            "the C-space's extent is many units along every coordinate (the step is small against it) and "
            "its coordinates share one unit; otherwise the step is a fraction of the diameter, with weights"
        ),
    ),
)
