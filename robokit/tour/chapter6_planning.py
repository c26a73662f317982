"""Tour, Chapter 6 — motion planning: the 2R arm's C-space on the torus, samplers, combinatorial planning in the
plane, PRM against Visibility-PRM, RRT-Connect on the Panda among obstacles, and the claims of §6 checked.

Every number is computed in this run. Images: C_obs of the planar 2R arm on [−π, π)² with the paths planned on
the square (revolute joints) and on the torus (continuous joints); the samplers' point sets (the notes' Figure
6.7); H5's pictures of §6.2.2–6.3.2 (C-obstacles, the vertical cells and their roadmap, the visibility graph).
Scenes: the PRM and Visibility-PRM roadmaps of the planar scene drawn in Meshcat (Viewer.add_segments /
add_points); the Panda's RRT-Connect motion, shortcut and timed, animated among pyroboplan's obstacles, with the
hand's path and a tree grown from the start (the hand positions of its nodes and edges).
"""

from __future__ import annotations

import io
import itertools
import math
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import collision, load
from robokit.errata import chapter6 as errata6
from robokit.robot import Robot, models_dir
from robokit.tour import Chapter, Image, Scene
from robokit.viewer import Viewer

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robokit.planning.space import ConfigurationSpace

#: The 2R arm's obstacles: (name, shape, centre [m]) in its x-z plane.
ARM_OBSTACLES = (
    ("ball", collision.sphere(0.25), (1.1, 0.0, 0.8)),
    ("post", collision.box(0.3, 0.3, 0.6), (-0.9, 0.0, -0.7)),
)
#: The 2R problem [rad]: on either side of the seam θ₁ = ±π.
ARM_START, ARM_GOAL = np.array([2.8, 0.4]), np.array([-2.8, -0.4])
#: Grid of the C_obs picture (quick: coarser).
GRID, GRID_QUICK = 90, 48
#: Samples per sampler in the Figure 6.7 picture.
SAMPLES, SAMPLES_QUICK = 150, 80
#: PRM vs Visibility-PRM: the queries, PRM's sample budgets tried in turn, Visibility-PRM's M.
QUERIES, PRM_SIZES, VISIBILITY_M = 10, (25, 50, 100, 200, 400, 800), 100
#: The Panda's tree drawn: iterations and step [rad].
TREE_ITERATIONS, TREE_ITERATIONS_QUICK, TREE_STEP = 300, 120, 0.3
#: Re-check resolution of the timed Panda motion [rad].
RECHECK = 0.005
HAND = "panda_hand"


# -- plots ----------------------------------------------------------------------------------------------------


def _figure(size: tuple[float, float]) -> tuple[Figure, Any]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # the Agg backend, no pyplot, no display
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=100)
    FigureCanvasAgg(fig)
    return fig, fig.subplots()


def _png(fig: Figure, dpi: float | None = None) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


# -- (a) the 2R arm's C-space on the torus ------------------------------------------------------------------


def arm_with_obstacles(robot: Robot) -> Robot:
    for name, shape, centre in ARM_OBSTACLES:
        placement = pin.SE3(np.eye(3), np.array(centre, dtype=float))
        collision.add_obstacle(robot, name, shape, placement, color=(0.8, 0.4, 0.2, 1.0))
    return robot


def continuous_2r() -> Robot:
    """The planar 2R arm with continuous joints (S¹ × S¹: nq = 4, nv = 2), from its URDF with the joint type
    changed (written to a temporary folder)."""
    urdf = (Path(models_dir()) / "planar_2r.urdf").read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory(
        prefix="robokit_tour_ch6_"
    ) as folder:  # read at load time only (no meshes)
        path = os.path.join(folder, "planar_2r_continuous.urdf")
        Path(path).write_text(urdf.replace('type="revolute"', 'type="continuous"'), encoding="utf-8")
        return load(path, srdf=os.path.join(models_dir(), "planar_2r.srdf"))


def on_circle(theta: np.ndarray) -> np.ndarray:
    """(θ₁, θ₂) → (cos θ₁, sin θ₁, cos θ₂, sin θ₂)."""
    return np.array([math.cos(theta[0]), math.sin(theta[0]), math.cos(theta[1]), math.sin(theta[1])])


def c_obs_grid(robot: Robot, n: int) -> tuple[np.ndarray, np.ndarray]:
    """θ (n,) on [−π, π) and the collision grid (n, n) [θ₁ index, θ₂ index] by raw pin.computeCollisions."""
    theta = -math.pi + 2 * math.pi * np.arange(n) / n
    m, d, cm, cd = robot.model, robot.data, robot.collision_model, robot.collision_data
    grid = np.array(
        [[pin.computeCollisions(m, d, cm, cd, np.array([a, b]), True) for b in theta] for a in theta]
    )
    return theta, grid


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + math.pi) % (2 * math.pi) - math.pi


def _dense(path: np.ndarray, wrap: bool, per_segment: int = 20) -> np.ndarray:
    out = [path[0]]
    for a, b in itertools.pairwise(path):
        d = _wrap(b - a) if wrap else b - a
        out += [a + t * d for t in np.linspace(0.0, 1.0, per_segment)[1:]]
    P = np.array(out)
    return _wrap(P) if wrap else P


def nearest_free_cell(theta: np.ndarray, grid: np.ndarray, q: np.ndarray) -> tuple[int, int]:
    """The free cell (i, j) of the grid nearest to q on the torus (the endpoints are free; a coarse grid may
    mark their own cell)."""
    i, j = np.nonzero(~grid)
    d = _wrap(theta[i] - q[0]) ** 2 + _wrap(theta[j] - q[1]) ** 2
    k = int(np.argmin(d))
    return int(i[k]), int(j[k])


def grid_components(free: np.ndarray, periodic: bool) -> np.ndarray:
    """Labels 1, 2, ... of the connected components of the free cells of a 2-D grid (4-neighbours,
    ``scipy.ndimage.label``); ``periodic``: the first and last rows and columns are neighbours (the torus)."""
    from scipy import ndimage

    labels, count = ndimage.label(free)
    if not periodic:
        return np.asarray(labels)
    parent = list(range(count + 1))

    def find(a: int) -> int:
        while parent[a] != a:
            a = parent[a]
        return a

    for a, b in ((labels[0], labels[-1]), (labels[:, 0], labels[:, -1])):
        for x, y in zip(a, b, strict=True):
            if x and y:
                ra, rb = find(int(x)), find(int(y))
                parent[max(ra, rb)] = min(ra, rb)
    roots = sorted({find(k) for k in range(1, count + 1)})
    relabel = np.zeros(count + 1, dtype=int)
    for k in range(1, count + 1):
        relabel[k] = roots.index(find(k)) + 1
    return relabel[labels]


def _torus_png(theta: np.ndarray, grid: np.ndarray, torus: np.ndarray) -> bytes:
    fig, ax = _figure((6.4, 6.0))
    h = theta[1] - theta[0]
    extent = (theta[0], theta[-1] + h, theta[0], theta[-1] + h)
    ax.imshow(grid.T, origin="lower", extent=extent, cmap="Greys", alpha=0.6, interpolation="nearest")
    jumps = np.flatnonzero(np.any(np.abs(np.diff(torus, axis=0)) > math.pi, axis=1))
    for k, piece in enumerate(np.split(torus, jumps + 1)):
        label = "RRT-Connect on the torus S¹ × S¹" if k == 0 else None
        ax.plot(piece[:, 0], piece[:, 1], "-", color="#1a9e3a", lw=2, label=label)
    ax.plot(*ARM_START, "o", color="black", label="start")
    ax.plot(*ARM_GOAL, "s", color="black", label="goal")
    ax.set_xlabel("θ₁ [rad]")
    ax.set_ylabel("θ₂ [rad]")
    ax.set_title("planar 2R: C_obs (grey) on [−π, π)²; the path crosses the seam θ₁ = ±π")
    ax.legend(loc="upper center", fontsize=8)
    return _png(fig)


def _cspace(quick: bool) -> tuple[list[str], list[Image]]:
    from robokit.planning.planner import plan
    from robokit.planning.space import ConfigurationSpace

    robot = arm_with_obstacles(load("planar_2r"))
    theta, grid = c_obs_grid(robot, GRID_QUICK if quick else GRID)
    cell = [nearest_free_cell(theta, grid, q) for q in (ARM_START, ARM_GOAL)]
    together = {}
    for periodic in (False, True):
        labels = grid_components(~grid, periodic)
        together[periodic] = (int(labels.max()), bool(labels[cell[0]] == labels[cell[1]]))
    limited = plan(robot, ARM_START, ARM_GOAL, planner="rrt_connect", rng=0, time_limit=0.3 if quick else 0.5)
    circle = arm_with_obstacles(continuous_2r())
    space = ConfigurationSpace(circle)
    torus = plan(
        space, on_circle(ARM_START), on_circle(ARM_GOAL), planner="rrt_connect", rng=0, time_limit=5.0
    )
    torus_angles = np.array([[math.atan2(q[1], q[0]), math.atan2(q[3], q[2])] for q in torus.path])
    crossings = int(np.sum(np.abs(np.diff(torus_angles[:, 0])) > math.pi)) if torus.success else 0
    lines = [
        f"(a) The planar 2R arm among a ball and a post: C_obs is {grid.mean():.1%} of [−π, π)² (a {len(theta)}² "
        f"grid of pin.computeCollisions); C_free has {together[False][0]} components on the square (edges are "
        f"walls), {together[True][0]} on the torus (edges glued).",
        f"    θ = {ARM_START.tolist()} → {ARM_GOAL.tolist()} rad (either side of θ₁ = ±π): in one component on the "
        f"square {together[False][1]}, on the torus {together[True][1]}; straight distance "
        f"{errata6.printed_square_distance(ARM_START, ARM_GOAL):.3f} in the square, "
        f"{errata6.torus_distance(ARM_START, ARM_GOAL):.3f} on the torus (Pinocchio's SO2 × SO2).",
        f"    RRT-Connect with revolute joints (the square): success {limited.success} ({limited.reason}); with "
        f"continuous joints (S¹ × S¹, nq = {circle.nq}, nv = {circle.nv}): success {torus.success}, length "
        f"{torus.length:.3f} rad, crossing the seam {crossings} time(s).",
    ]
    images = []
    if torus.success:
        png = _torus_png(theta, grid, _dense(torus_angles, True))
        images.append(
            Image("ch6_cspace_torus", "planar 2R: C_obs on the torus and a path across the seam", png)
        )
    return lines, images


# -- (b) samplers -------------------------------------------------------------------------------------------


def _samplers(quick: bool) -> tuple[list[str], list[Image]]:
    from robokit.planning import sampling, scenes

    scene = scenes.planar_scene()
    space = scene.space()
    n = SAMPLES_QUICK if quick else SAMPLES
    draws = {
        "uniform": lambda: sampling.uniform(space, n, 0),
        "halton": lambda: sampling.halton(space, n, 0),
        "sobol": lambda: sampling.sobol(space, n, 0),
        "gaussian": lambda: sampling.gaussian(space, n, 0, sigma=0.03),
        "bridge_test": lambda: sampling.bridge_test(space, n, 0, sigma=0.15),
        "obstacle_based": lambda: sampling.obstacle_based(space, n, 0, step=0.01),
    }
    samples = {name: f() for name, f in draws.items()}
    medians = {}
    for name, Q in samples.items():
        free = [q for q in Q if space.is_valid(q)]
        d = [collision.distance_to_collision(scene.robot, q).distance for q in free]
        medians[name] = float(np.median(d)) if d else math.inf
    cells = ", ".join(f"{k} {len(samples[k])} rows / {medians[k] * 1e3:.0f} mm" for k in samples)
    lines = [
        f"(b) Samplers (§6.4.2) on {scene.description}, {n} draws each (rows returned / median clearance of the "
        f"free ones): {cells}. Gaussian, bridge test and OBPRM concentrate near C_obs.",
    ]
    fig = sampling.sampler_figure(space, samples)  # one row of panels 3.4 in high: 130 dpi for ≥ 400 pixels
    return lines, [Image("ch6_samplers", "six samplers on a 2-D scene (Figure 6.7)", _png(fig, dpi=130))]


# -- (c) combinatorial planning in the plane -------------------------------------------------------------------


def _combinatorial() -> tuple[list[str], list[Image]]:
    from robokit.planning import figures, polygons
    from robokit.planning.cells import plan_cells, vertical_decomposition
    from robokit.planning.visibility import shortest_path

    s, g = polygons.NOTES_START, polygons.NOTES_GOAL
    open_scene, closed_scene = polygons.notes_scene("6.2"), polygons.notes_scene("6.3")
    dec = vertical_decomposition(open_scene)
    by_cells = plan_cells(open_scene, s, g, decomposition=dec)
    by_visibility = shortest_path(open_scene, s, g)
    closed = plan_cells(closed_scene, s, g)
    closed_vis = shortest_path(closed_scene, s, g)
    lines = [
        f"(c) Combinatorial planning (§6.2.2, §6.3.2), an L-shaped robot translating among polygons: vertical "
        f"cells by sweep {len(dec.cells)} cells, path {by_cells.success} of length {by_cells.length:.2f} m; "
        f"visibility graph: shortest path {by_visibility.length:.2f} m; with the opening narrower than the "
        f"robot (Figure 6.3): cells '{closed.reason}', visibility graph '{closed_vis.reason}' (complete).",
    ]
    images = [
        Image(
            "ch6_c_obstacles",
            "C-obstacles K_o ⊕ (−K_r), a path (Figure 6.2)",
            _png(figures.plot_c_obstacles(open_scene, s, g, result=by_visibility)),
        ),
        Image(
            "ch6_no_path",
            "the opening too narrow: no path exists (Figure 6.3)",
            _png(figures.plot_c_obstacles(closed_scene, s, g, result=closed)),
        ),
        Image(
            "ch6_cells",
            "vertical cell decomposition and its roadmap (Figures 6.5–6.6)",
            _png(figures.plot_cells(open_scene, dec, result=by_cells)),
        ),
        Image(
            "ch6_visibility_graph",
            "visibility graph and the shortest path",
            _png(figures.plot_visibility_graph(open_scene, result=by_visibility)),
        ),
    ]
    return lines, images


# -- (d) PRM against Visibility-PRM ------------------------------------------------------------------------------


def _lift(Q: np.ndarray, z: float) -> np.ndarray:
    return np.column_stack([Q[:, 0], Q[:, 1], np.full(len(Q), z)])


def _roadmaps() -> tuple[list[str], list[Scene]]:
    from robokit.planning import scenes
    from robokit.planning.roadmap import PRM, PRMOptions, VisibilityPRM, VisibilityPRMOptions

    scene = scenes.planar_scene()
    problems = scenes.problems(scene, QUERIES, 0)
    prm = None
    for n in PRM_SIZES:
        prm = PRM(scene.space(), PRMOptions(k=10), rng=1).build(n)
        solved = sum(prm.query(qs, qg).success for qs, qg in problems)
        if solved == QUERIES:
            break
    assert prm is not None
    vis = VisibilityPRM(scene.space(), VisibilityPRMOptions(max_failures=VISIBILITY_M), rng=1)
    vis.build(5000)
    solved_vis = sum(vis.query(qs, qg).success for qs, qg in problems)
    lines = [
        f"(d) PRM (k = 10) needs {prm.samples} samples, {len(prm)} nodes and {len(prm.edges)} edges to answer "
        f"{solved}/{QUERIES} seeded queries on the planar scene; Visibility-PRM (M = {VISIBILITY_M}) keeps "
        f"{len(vis)} nodes ({len(vis.guards)} guards, {len(vis.connectors)} connectors, {len(vis.edges)} edges) "
        f"and answers {solved_vis}/{QUERIES}.",
    ]

    def build(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.5, -0.7, 1.5), target=(0.5, 0.5, 0.0))
        for name, roadmap, colour, z in (("prm", prm, 0x3C78D8, 0.06), ("visibility", vis, 0xCC0000, 0.08)):
            nodes = np.asarray(roadmap.nodes)
            edges = roadmap.edges
            viewer.add_points(f"{name}_nodes", _lift(nodes, z), color=colour, size=0.012)
            if len(edges):
                viewer.add_segments(
                    f"{name}_edges", _lift(nodes[edges[:, 0]], z), _lift(nodes[edges[:, 1]], z), color=colour
                )
        viewer.display(scene.robot.q0)

    return lines, [Scene("ch6_roadmaps", "PRM (blue) and Visibility-PRM (red) roadmaps", scene.robot, build)]


# -- (e) RRT-Connect on the Panda ---------------------------------------------------------------------------------


def hand_positions(robot: Robot, qs: np.ndarray) -> np.ndarray:
    """World positions (k, 3) [m] of the Panda's hand frame at the configurations ``qs``."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(HAND)
    out = np.empty((len(qs), 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(model, data, q)
        out[k] = data.oMf[fid].translation
    return out


def grow_tree(
    space: ConfigurationSpace, root: np.ndarray, rng: np.random.Generator, iterations: int, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """A tree grown from ``root`` by §6.4.5's RRT rule (q_dir uniform, the nearest node steered ``step``
    towards it, kept when the edge is certified free), for drawing: nodes (n, nq) and parents (n,) (−1 at the
    root)."""
    from robokit.planning.neighbors import NearestNeighbors

    nn = NearestNeighbors(space)
    nn.add(root)
    nodes, parents = [root], [-1]
    for _ in range(iterations):
        q_dir = space.sample(rng)
        i, d = nn.nearest(q_dir)
        if d == 0.0:
            continue
        q_new = space.steer(nodes[i], q_dir, step)
        if space.edge_free(nodes[i], q_new):
            nn.add(q_new)
            nodes.append(q_new)
            parents.append(i)
    return np.array(nodes), np.array(parents)


def _panda(quick: bool) -> tuple[list[str], list[Scene]]:
    from robokit.planning import scenes
    from robokit.planning.planner import plan
    from robokit.planning.shortcutting import shortcut
    from robokit.planning.timing import check_trajectory, time_parameterize

    scene = scenes.panda_scene()
    robot = scene.robot
    problem = scenes.problems(scene, 1, 3)
    qs, qg = problem.starts[0], problem.goals[0]
    space = scene.space()
    result = plan(space, qs, qg, planner="rrt_connect", rng=problem.seeds[0], time_limit=10.0)
    lines = [
        f"(e) RRT-Connect on {scene.description} ({len(robot.collision_model.collisionPairs)} pairs), a seeded "
        f"problem: success {result.success} in {result.time_s * 1e3:.0f} ms, {result.nodes} nodes, "
        f"{result.collision_checks} collision checks, length {result.length:.3f} rad (certified edges)."
    ]
    if not result.success:
        return lines, []
    short = shortcut(space, result, rng=0, iterations=50)
    timed = time_parameterize(space, short)
    check = check_trajectory(space, timed, resolution=RECHECK)
    lines.append(
        f"    shortcut: {len(short)} waypoints, length {space.path_length(short):.3f} rad; timed rest-to-rest "
        f"within the velocity limits: {timed.duration:.2f} s; re-checked every {RECHECK} rad with raw Pinocchio "
        f"({check.samples} configurations): collision-free {check.collision_free}."
    )
    tree_nodes, parents = grow_tree(
        space, qs, np.random.default_rng(0), TREE_ITERATIONS_QUICK if quick else TREE_ITERATIONS, TREE_STEP
    )
    hands = hand_positions(robot, tree_nodes)
    child = np.flatnonzero(parents >= 0)
    lines.append(
        f"    the tree drawn from q_start: {len(tree_nodes)} nodes after "
        f"{TREE_ITERATIONS_QUICK if quick else TREE_ITERATIONS} RRT iterations of step {TREE_STEP} rad (their "
        "hand positions and edges)."
    )
    frames = timed.sample(0.1 if quick else 0.04)

    def build(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.8, -1.6, 1.3), target=(0.0, 0.0, 0.5))
        if len(child):
            viewer.add_segments("tree", hands[parents[child]], hands[child], color=0x888888)
        viewer.add_points("tree_nodes", hands, color=0x444444, size=0.01)
        viewer.add_path("hand", hand_positions(robot, frames.q), color=0x1A9E3A)
        viewer.animate(frames.q, dt=frames.dt)
        viewer.display(frames.q[-1])

    return lines, [
        Scene("ch6_panda_rrt_connect", "Panda: RRT-Connect motion among the obstacles, a tree", robot, build)
    ]


# -- (f) the claims of §6 checked, and its errata ------------------------------------------------------------------


def _claims() -> list[str]:
    from robokit.planning import scenes
    from robokit.planning.cells import vertical_decomposition
    from robokit.planning.polygons import PolygonScene

    flyer = scenes.free_flyer_wall().robot
    dims = errata6.numerical_dimensions(flyer.model)
    comb = errata6.comb_polygon(4)
    guards, _ = errata6.fisk_guards(comb)
    rng = np.random.default_rng(0)
    ratios = []
    for m in (8, 32):  # m small squares scattered in a row of cells: n = 4m vertices
        centres = np.column_stack([np.arange(m) * 3.0 + rng.uniform(0, 1, m), rng.uniform(1, 9, m)])
        squares = [c + np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) for c in centres]
        plane = PolygonScene(squares, np.array([-1.0, -1.0, 3.0 * m + 2.0, 11.0]))
        n = 4 * m
        ratios.append(vertical_decomposition(plane).operations / (n * math.log2(n)))
    return [
        f"(f) Right as printed: §6.1.1, the free-flyer's numerical dimension nq = {dims[0][1]} for nv = "
        f"{dims[0][2]} (a quaternion, 4 numbers for SO(3)); §6.4.4 Chvátal, the comb of n = {len(comb)} vertices "
        f"needs n/3 guards and Fisk's 3-colouring places {len(guards)} = ⌊n/3⌋; §6.3.2 the sweep's comparisons / "
        f"(n log₂ n) go from {ratios[0]:.2f} (n = 32) to {ratios[1]:.2f} (n = 128): O(n log n).",
    ]


def _errata() -> list[str]:
    from robokit.errata import chapter7

    entries = [*errata6.ERRATA, *(e for e in chapter7.ERRATA if e.section.startswith("6"))]
    gen = np.random.default_rng(0)
    out = [f"(g) The errata of §6 ({len(entries)}; `robokit errata` explains each), measured now:"]
    for e in sorted(entries, key=lambda e: (e.kind != "error", tuple(map(int, e.section.split("."))))):
        printed, corrected = e.check(gen)
        out.append(f"    §{e.section} [{e.kind}] {e.title}: printed {printed:.3g}, corrected {corrected:.2g}")
    return out


def build(quick: bool = False) -> Chapter:
    lines: list[str] = []
    images: list[Image] = []
    scenes_: list[Scene] = []
    for part in (_cspace(quick), _samplers(quick), _combinatorial()):
        lines += part[0]
        images += part[1]
    for part2 in (_roadmaps(), _panda(quick)):
        lines += part2[0]
        scenes_ += part2[1]
    lines += _claims()
    lines += _errata()
    return Chapter("6", "Motion planning", lines, scenes_, images)
