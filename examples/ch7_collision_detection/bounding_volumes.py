"""Bounding volumes and their tightness trade-off (§7.1.1, §7.1.2).

What you will see: two elongated shapes, the convex hull of the Panda's link-5 collision mesh and a capsule,
each with its four bounding volumes B ⊇ A: bounding sphere, AABB, OBB and convex hull. The volumes side by
side (loosest to tightest; only the AABB's depends on how the shape is turned), the time to compute and to
test each (rough, time.perf_counter), and how often two BVs overlap while the shapes themselves do not (the
*false overlaps* that the broad phase hands to the narrow phase) on seeded random pairs. No BV ever misses a
collision (A ⊆ B). With a viewer, both shapes stand tilted inside their translucent BVs (sphere grey, AABB
yellow, OBB green, hull blue).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import collision

BVS = (collision.BoundingSphere, collision.AABB, collision.OBB, collision.ConvexHullBV)
NAMES = ("sphere", "AABB", "OBB", "hull")
COLORS = (0xB0B0B0, 0xF2C94C, 0x4CAF50, 0x2D7FF9)
#: a tilted placement: turned about x, y and z, so that the shape is not aligned with the world axes
TILT = pin.rpy.rpyToMatrix(0.5, 0.7, 0.3)


def rough_time(f: Callable[[], object], repeat: int) -> float:
    """Mean wall time of ``f()`` [µs] over ``repeat`` calls (rough: one run, no warm-up statistics)."""
    t0 = time.perf_counter()
    for _ in range(repeat):
        f()
    return (time.perf_counter() - t0) / repeat * 1e6


def false_overlaps(
    shape: coal.CollisionGeometry, rng: np.random.Generator, count: int = 40, half: float = 0.2
) -> tuple[int, int, np.ndarray, np.ndarray]:
    """``count`` seeded random placements of ``shape`` in a cube of half side ``half`` [m], all their pairs:
    (number of pairs, of free pairs, false overlaps of each BV among the free pairs, misses of each BV)."""
    placements = [
        pin.SE3(pin.exp3(rng.normal(size=3) * 2.0), rng.uniform(-half, half, 3)) for _ in range(count)
    ]
    local = [bv.of(shape) for bv in BVS]
    placed = [
        [bv.of(shape, M) if bv is collision.AABB else local[k].transform(M) for M in placements]
        for k, bv in enumerate(BVS)
    ]  # the AABB is recomputed from the shape (moving the box would enlarge it); the others move exactly
    pairs = free = 0
    false, missed = np.zeros(len(BVS), dtype=int), np.zeros(len(BVS), dtype=int)
    for i in range(count):
        for j in range(i + 1, count):
            hit = collision.collide(shape, placements[i], shape, placements[j]).in_collision
            overlap = np.array([placed[k][i].overlaps(placed[k][j]) for k in range(len(BVS))])
            pairs += 1
            free += not hit
            false += overlap & (not hit)
            missed += ~overlap & hit
    return pairs, free, false, missed


def main() -> None:
    args = parse_args(__doc__)
    rng = np.random.default_rng(7)
    robot = robokit.load("panda")
    link5 = robot.collision_model.geometryObjects[robot.collision_model.getGeometryId("panda_link5_0")]
    shapes = {
        "Panda link 5 (hull of its mesh)": collision.convex_hull_of(link5.geometry),
        "capsule r = 4 cm, length 30 cm": collision.capsule(0.04, 0.3),
    }
    placements = {}
    for k, (title, shape) in enumerate(shapes.items()):
        M = pin.SE3(TILT, np.array([0.0, 0.45 * k, 0.3]))
        placements[title] = M
        bvs = [bv.of(shape, M) for bv in BVS]
        volume = shape.computeVolume()  # Coal's exact volume of the shape itself [m³]
        turned = [
            collision.AABB.of(shape, pin.SE3(pin.exp3(rng.normal(size=3) * 2.0), np.zeros(3)))
            for _ in range(200)
        ]
        aabb = np.array([b.volume for b in turned])
        print(f"\n{title}, tilted; the shape's own volume is {volume * 1e6:.0f} cm³. Its BVs, loosest first:")
        print(f"  {'BV':7s} {'volume [cm³]':>12s} {'/ shape':>8s} {'compute [µs]':>13s} {'test [µs]':>10s}")
        for name, bv, b in zip(NAMES, BVS, bvs, strict=True):
            other = b.transform(pin.SE3(np.eye(3), np.array([0.05, 0.0, 0.0])))
            b.overlaps(other)  # warm-up: the hull builds its Coal polytope on the first test
            t_of = rough_time(lambda bv=bv, shape=shape, M=M: bv.of(shape, M), 20)
            t_test = rough_time(lambda b=b, other=other: b.overlaps(other), 200)
            print(f"  {name:7s} {b.volume * 1e6:12.0f} {b.volume / volume:8.2f} {t_of:13.0f} {t_test:10.1f}")
        print(
            f"  the AABB over 200 random orientations: {aabb.min() * 1e6:.0f} – {aabb.max() * 1e6:.0f} cm³ "
            f"(median {np.median(aabb) * 1e6:.0f}); the sphere, OBB and hull turn with the shape"
        )
        pairs, free, false, missed = false_overlaps(shape, rng)
        rates = ", ".join(f"{n} {f / free:.0%}" for n, f in zip(NAMES, false, strict=True))
        print(
            f"  {pairs} seeded random pairs, {free} of them apart: BVs that overlap anyway (false overlaps): "
            f"{rates}; collisions missed: {int(missed.sum())}"
        )
    print(
        "\nThe tighter the BV, the fewer false pairs reach the narrow phase, but the more it costs: a hull needs"
        "\nqhull to build and a GJK run to test, a sphere one distance. Timings are rough (time.perf_counter, a"
        "\nfew hundred calls) and include Python's overhead: the OBB's 15-axis test runs in numpy, the hull's"
        "\nGJK in C++ (Coal), so here the OBB test is not cheaper than the hull's, as it would be in C++."
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    def scene(viewer: Viewer) -> None:
        viewer.viz.displayVisuals(False)  # the shapes only, no robot
        viewer.set_camera(position=(0.75, 0.55, 0.55), target=(0.0, 0.22, 0.3))
        for k, (title, shape) in enumerate(shapes.items()):
            M = placements[title]
            viewer.add_shape(f"shape{k}", shape, M, color=0xD04040)
            sphere, aabb = collision.BoundingSphere.of(shape, M), collision.AABB.of(shape, M)
            obb, hull = collision.OBB.of(shape, M), collision.ConvexHullBV.of(shape, M)
            drawn = [
                (collision.sphere(sphere.radius), pin.SE3(np.eye(3), sphere.center)),
                (collision.box(*(aabb.upper - aabb.lower)), pin.SE3(np.eye(3), aabb.center)),
                (collision.box(*(2 * obb.half_extents)), pin.SE3(obb.axes, obb.center)),
                (collision.convex_hull(hull.points), pin.SE3.Identity()),
            ]
            for name, color, (volume, placement) in zip(NAMES, COLORS, drawn, strict=True):
                viewer.add_shape(f"{name}{k}", volume, placement, color=color, opacity=0.2)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
