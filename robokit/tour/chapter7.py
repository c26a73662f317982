"""Tour, Chapter 7 — collision detection: the Panda among obstacles, broad phase then narrow phase."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robokit import collision, load
from robokit.robot import PANDA_FINGERS, Robot
from robokit.textbook import collision as textbook
from robokit.tour import Chapter, Scene
from robokit.viewer import Viewer


def _at(x: float, y: float, z: float, yaw: float = 0.0) -> pin.SE3:
    return pin.SE3(pin.utils.rotate("z", yaw), np.array([x, y, z]))


def cluttered_panda() -> Robot:
    """The Panda (fingers locked) with a table, a shelf post, a ball, a capsule bar and a cylinder can."""
    robot = load("panda", locked_joints=PANDA_FINGERS)
    obstacles = [
        ("table", collision.box(0.6, 1.2, 0.04), _at(0.65, 0.0, 0.18)),
        ("post", collision.box(0.06, 0.06, 0.9), _at(0.45, -0.45, 0.65)),
        ("ball", collision.sphere(0.09), _at(0.45, 0.35, 0.55)),
        (
            "bar",
            collision.capsule(0.03, 0.8),
            pin.SE3(pin.utils.rotate("x", np.pi / 2), np.array([0.55, 0, 0.9])),
        ),
        ("can", collision.cylinder(0.05, 0.16), _at(0.6, 0.15, 0.28)),
    ]
    for name, shape, placement in obstacles:
        collision.add_obstacle(robot, name, shape, placement, color=(0.85, 0.6, 0.2, 1.0))
    return robot


def _colliding_configuration(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """A seeded random configuration that hits an obstacle (an environment pair, not a self-collision)."""
    obstacles = set(collision.obstacle_names(robot))
    for _ in range(10_000):
        q = robot.random_configuration(rng)
        hits = collision.collisions(robot, q)
        if hits and all(obstacles & set(p.geometries) for p in hits):
            return q
    raise RuntimeError("no configuration touching an obstacle found in 10 000 samples")


def _as_hulls(meshes: int) -> str:
    return ["", " (the mesh taken as its convex hull)", " (the meshes taken as their convex hulls)"][meshes]


def build(quick: bool = False) -> Chapter:
    robot = cluttered_panda()
    rng = np.random.default_rng(7)
    q_hit = _colliding_configuration(robot, rng)
    q_free = robot.q0.copy()
    hits = collision.collisions(robot, q_hit)
    segment = collision.check_segment(robot, q_free, q_hit, 0.01, earliest=True)
    t_stop = float(segment.t) if segment.t is not None else 1.0

    # broad phase then narrow phase on the geometries placed at q_hit (§7.1 then §7.2)
    cmodel, cdata = robot.collision_model, robot.collision_model.createData()
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), cmodel, cdata, q_hit)
    objects = [(g.geometry, cdata.oMg[k]) for k, g in enumerate(cmodel.geometryObjects)]
    listed = {(min(p.first, p.second), max(p.first, p.second)) for p in cmodel.collisionPairs}
    overlapping = collision.broad_phase(objects, method="dynamic_tree") & listed
    agree = all(collision.broad_phase(objects, method=m) & listed == overlapping for m in ("naive", "sap"))
    colliding = {tuple(sorted(p.geometry_ids)) for p in collision.collisions(robot, q_hit)}

    # the pair met first along the segment, through the narrow phases (as convex hulls: GJK needs convexity)
    contact = segment.pair if segment.pair is not None else hits[0]
    q_contact = segment.q if segment.q is not None else q_hit
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), cmodel, cdata, q_contact)
    i, j = contact.geometry_ids
    shapes = [cmodel.geometryObjects[k].geometry for k in (i, j)]
    meshes = [not collision.shapes.is_convex(s) for s in shapes]
    hulls = [collision.convex_hull_of(s) if mesh else s for s, mesh in zip(shapes, meshes, strict=True)]
    M1, M2 = cdata.oMg[i], cdata.oMg[j]
    coal_d = collision.distance(hulls[0], M1, hulls[1], M2)
    gjk_d = textbook.gjk(hulls[0], M1, hulls[1], M2)
    fw_d = textbook.frank_wolfe(hulls[0], M1, hulls[1], M2)
    lines = [
        f"Panda (fingers locked) with {len(collision.obstacle_names(robot))} obstacles: "
        f"{cmodel.ngeoms} geometries, {len(cmodel.collisionPairs)} collision pairs (SRDF self-collision pairs "
        "and link-obstacle pairs, §6.2).",
        f"A seeded random configuration q in C_obs: {len(hits)} pairs collide there, all link–obstacle.",
        f"Broad phase (§7.1, AABBs in a dynamic tree): {len(overlapping)} of the {len(listed)} pairs have "
        f"overlapping boxes (naive and sweep-and-prune agree: {agree}); narrow phase (§7.2): "
        f"{len(colliding)} of them collide.",
        f"Segment q0 → q (resolution 0.01 in C): {segment.intervals + 1} samples; the first contact is at "
        f"t = {t_stop:.3f} ({segment.checks} checks): {contact.links[0]} ({contact.geometries[0]}) "
        f"hits {contact.geometries[1]}.",
        f"Narrow phase on that pair{_as_hulls(sum(meshes))}: Coal GJK+EPA "
        "signed distance "
        f"{coal_d.distance * 1000:.2f} mm "
        f"in {coal_d.iterations} GJK iterations (its EPA steps are not exposed); textbook GJK+EPA "
        f"{gjk_d.distance * 1000:.2f} mm in {gjk_d.iterations} GJK and EPA iterations; Frank-Wolfe (no EPA: 0 under penetration) {fw_d.distance * 1000:.2f} mm in "
        f"{fw_d.iterations} iterations.",
    ]
    steps = 25 if quick else 80
    qs = np.array([pin.interpolate(robot.model, q_free, q_hit, t) for t in np.linspace(0.0, t_stop, steps)])

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.5, -1.3, 1.0), target=(0.4, 0.0, 0.4))
        viewer.animate(qs, dt=0.04)
        viewer.display(qs[-1])
        viewer.show_collisions(collision.collisions(robot, qs[-1]) or [contact])

    return Chapter(
        "7",
        "Collision detection",
        lines,
        [
            Scene(
                "ch7_obstacles", "Panda moving into an obstacle; the colliding pair highlighted", robot, scene
            )
        ],
    )
