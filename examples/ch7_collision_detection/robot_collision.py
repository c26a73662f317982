"""The Panda among obstacles: is q in C_obs, how far is it from it, is a whole motion free (§6.2, §7)?

What you will see: a table, a ball and a post added to the Panda's collision model (robokit.collision
.add_obstacle) with their environment pairs (§6.2), next to the SRDF's self-collision pairs. At the home
posture q0 the arm is free: in_collision is False (True with a safety margin of 15 cm, more than the
clearance) and distance_to_collision gives the clearance, the closest pair of geometries with its witness
points. Bending the shoulder and elbow down drives the fingers into the table: in_collision is True, and
collisions lists the pairs (with the penetration depth of the convex ones). The straight segment q0 → q in C is then checked
at samples at most 0.01 apart (check_segment: the first contact, after how many checks). Last, the same
checks on the convex hulls of the link meshes (convex_hulls: conservative, never a missed collision) are
timed against the meshes on seeded random configurations (roughly, with time.perf_counter). With a viewer: the arm moving from q0 to the first contact, where the colliding pairs
are highlighted in red with their witness points and normals (Viewer.show_collisions).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import collision
from robokit.collision.shapes import is_convex

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def at(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z]))


def describe(pair: collision.PairResult) -> str:
    return f"{pair.geometries[0]} – {pair.geometries[1]}: {pair.distance * 1e3:+.1f} mm"


def timed(f: Callable[[np.ndarray], Any], qs: np.ndarray) -> tuple[list[Any], float]:
    """[f(q) for q in qs] and the mean time of one call [µs] (rough: one pass, time.perf_counter)."""
    t0 = time.perf_counter()
    out = [f(q) for q in qs]
    return out, (time.perf_counter() - t0) / len(qs) * 1e6


def main() -> None:
    args = parse_args(__doc__)
    robot = robokit.load("panda", locked_joints=FINGERS)
    n_self = len(robot.collision_model.collisionPairs)
    wood, blue, grey = (0.75, 0.6, 0.4, 1.0), (0.3, 0.55, 0.9, 1.0), (0.55, 0.55, 0.55, 1.0)  # (r, g, b, a)
    collision.add_obstacle(robot, "table", collision.box(0.6, 1.0, 0.04), at(0.6, 0.0, 0.2), color=wood)
    collision.add_obstacle(robot, "ball", collision.sphere(0.08), at(0.35, 0.35, 0.6), color=blue)
    collision.add_obstacle(robot, "post", collision.cylinder(0.04, 0.8), at(0.3, -0.4, 0.4), color=grey)
    cmodel = robot.collision_model
    print(
        f"Panda (fingers locked, nq = {robot.nq}) and obstacles {collision.obstacle_names(robot)}: {cmodel.ngeoms} "
        f"geometries, {len(cmodel.collisionPairs)} collision pairs = {n_self} self-collision (SRDF) + "
        f"{len(cmodel.collisionPairs) - n_self} link–obstacle pairs"
    )

    q0 = robot.q0.copy()
    clearance = collision.distance_to_collision(robot, q0)
    print(f"\nq0 = {np.round(q0, 3)}")
    print(f"  in_collision: {collision.in_collision(robot, q0)}")
    print(f"  distance_to_collision (the closest pair): {describe(clearance)}")
    print(f"    witness points {np.round(clearance.points, 3).tolist()} [m]")
    print(
        f"  with a safety margin of 0.15 m: in_collision = {collision.in_collision(robot, q0, margin=0.15)}"
    )

    q_hit = q0 + np.array([0.0, 1.0, 0.0, 0.3, 0.0, 0.0, 0.0])  # shoulder and elbow bent down to the table
    print(f"\nq = q0 + (0, 1.0, 0, 0.3, 0, 0, 0): in_collision: {collision.in_collision(robot, q_hit)}")
    for pair in collision.collisions(robot, q_hit):
        convex = all(is_convex(robot.collision_model.geometryObjects[i].geometry) for i in pair.geometry_ids)
        # a mesh's negative distance only flags the overlap (robokit.collision.checking): no depth for it
        depth = f"penetration {pair.penetration * 1e3:.1f} mm" if convex else "a mesh: overlap, depth unknown"
        print(f"  {describe(pair)} ({depth}, links {' – '.join(pair.links)})")
    print(f"  distance_to_collision: {describe(collision.distance_to_collision(robot, q_hit))}")

    resolution = 0.01
    segment = collision.check_segment(robot, q0, q_hit, resolution, earliest=True)
    assert segment.pair is not None and segment.t is not None and segment.q is not None
    print(
        f"\nsegment q0 → q, samples at most {resolution} apart ({segment.intervals + 1} samples, ‖q ⊖ q0‖ = "
        f"{segment.length:.3f}): segment_in_collision = "
        f"{collision.segment_in_collision(robot, q0, q_hit, resolution)}"
    )
    print(
        f"  first contact at t = {segment.t:.2f}, found after {segment.checks} checks: {describe(segment.pair)}"
    )
    q_half = pin.interpolate(robot.model, q0, q_hit, 0.5 * segment.t)
    print(
        f"  the segment q0 → γ({0.5 * segment.t:.2f}) is free: "
        f"{not collision.segment_in_collision(robot, q0, q_half, resolution)}"
    )

    hulls = collision.convex_hulls(robot)
    qs = np.array([robot.random_configuration(np.random.default_rng(seed)) for seed in range(200)])
    results = {
        (name, model): timed(lambda q, f=f, model=model: f(model, q), qs)
        for name, f in (
            ("in_collision", collision.in_collision),
            ("distance_to_collision", collision.distance_to_collision),
        )
        for model in (robot, hulls)
    }
    mesh_hits = np.array(results["in_collision", robot][0])
    hull_hits = np.array(results["in_collision", hulls][0])
    d_mesh = np.array([p.distance for p in results["distance_to_collision", robot][0]])
    d_hull = np.array([p.distance for p in results["distance_to_collision", hulls][0]])
    print(
        f"\nconvex hulls of the link meshes on {len(qs)} seeded random configurations: in collision "
        f"{mesh_hits.sum()} (meshes), {hull_hits.sum()} (hulls); missed by the hulls: "
        f"{(mesh_hits & ~hull_hits).sum()}; clearance d_hull ≤ d_mesh (to GJK's 1 µm tolerance) at "
        f"{(d_hull <= d_mesh + 1e-6).sum()} of them"
    )
    print(f"  {'rough mean time [µs]':24s} {'meshes':>8s} {'hulls':>8s} {'speed-up':>9s}")
    for name in ("in_collision", "distance_to_collision"):
        t_mesh, t_hull = results[name, robot][1], results[name, hulls][1]
        print(f"  {name:24s} {t_mesh:8.0f} {t_hull:8.0f} {t_mesh / t_hull:8.1f}×")
    if args.headless:
        return
    from robokit.viewer import Viewer

    qs_motion = np.array(
        [pin.interpolate(robot.model, q0, q_hit, t) for t in np.linspace(0.0, segment.t, 40)]
    )

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.5, -1.2, 0.9), target=(0.4, 0.0, 0.35))
        viewer.animate(qs_motion, dt=0.05)
        viewer.display(segment.q)
        viewer.show_collisions(collision.collisions(robot, segment.q) or [segment.pair])

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
