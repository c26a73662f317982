"""The broad phase: dynamic AABB trees and Sweep and Prune on moving objects (§7.1.3, §7.1.4).

What you will see: N seeded random objects (boxes, spheres, capsules) flying and tumbling in a cube. At every
time step each method of robokit.collision.BROAD_PHASE_METHODS (all pairs, the textbook Sweep and Prune, and
Coal's dynamic AABB tree, SaP, SSaP and interval tree) returns the pairs whose world AABBs overlap: the same set
for all of them (their count is printed), with the time each method takes per step, for two scene sizes (the
timings are rough: time.perf_counter over a few steps, Python overhead included). Then the remark of §7.1.4
as a measurement: boxes lined up in a row across the sweep axis all overlap on that axis, the sweep tests
every pair, and its time grows as N²; sweeping along the row instead (what axis=None picks) restores it.
With a viewer: the N = 250 objects at the last step, those in an overlapping pair in red inside their
yellow AABBs.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import collision
from robokit.textbook import collision as textbook

Pairs = set[tuple[int, int]]
STEPS, DT = 8, 0.05  # time steps of the motion, and their length [s]
DENSITY = 16.0  # objects per m³


def random_scene(
    n: int, rng: np.random.Generator
) -> tuple[list[coal.CollisionGeometry], list[list[pin.SE3]]]:
    """n shapes (sizes 2-30 cm) and their placements at t = 0, DT, ..., (STEPS − 1)·DT: constant linear and
    angular velocities, bouncing off the walls of a cube of volume n / DENSITY."""
    side = (n / DENSITY) ** (1 / 3)
    shapes = [
        (
            collision.box(*rng.uniform(0.05, 0.2, 3)),
            collision.sphere(rng.uniform(0.03, 0.1)),
            collision.capsule(rng.uniform(0.02, 0.05), rng.uniform(0.1, 0.3)),
        )[k % 3]
        for k in range(n)
    ]
    p0, v, w = rng.uniform(0.0, side, (n, 3)), rng.normal(0.0, 0.5, (n, 3)), rng.normal(0.0, 1.0, (n, 3))
    R0 = [pin.exp3(rng.normal(size=3) * 2.0) for _ in range(n)]
    steps = []
    for t in DT * np.arange(STEPS):
        p = side - np.abs(np.mod(p0 + v * t, 2 * side) - side)  # a bounce is a fold of the straight line
        steps.append([pin.SE3(R0[k] @ pin.exp3(w[k] * t), p[k]) for k in range(n)])
    return shapes, steps


def run(
    method: str, shapes: list[coal.CollisionGeometry], steps: list[list[pin.SE3]]
) -> tuple[list[Pairs], float, float]:
    """The pairs at every step, and the mean times [ms] of one step's ``update`` (new placements: AABBs and
    the method's own structure) and ``pairs`` (the search)."""
    bp = collision.BroadPhase(list(zip(shapes, steps[0], strict=True)), method=method)
    found = [bp.pairs()]
    t_update = t_pairs = 0.0
    for placements in steps[1:]:
        t0 = time.perf_counter()
        bp.update(placements)
        t1 = time.perf_counter()
        found.append(bp.pairs())
        t_update, t_pairs = t_update + t1 - t0, t_pairs + time.perf_counter() - t1
    return found, t_update / (len(steps) - 1) * 1e3, t_pairs / (len(steps) - 1) * 1e3


def overlaps_on_axis(lower: np.ndarray, upper: np.ndarray, axis: int) -> int:
    """K_axis: the number of pairs whose intervals overlap on ``axis`` alone (all the sweep may test)."""
    lo, hi = np.full_like(lower, -1.0), np.full_like(upper, 1.0)
    lo[:, axis], hi[:, axis] = lower[:, axis], upper[:, axis]
    return len(textbook.naive_pairs(lo, hi))


def aligned_row(n: int, rng: np.random.Generator) -> list[tuple[coal.Box, pin.SE3]]:
    """n boxes of 10 cm in a row along y, 9 cm apart (neighbours overlap), all at nearly the same x."""
    box = collision.box(0.1, 0.1, 0.1)
    return [(box, pin.SE3(np.eye(3), np.array([rng.normal(0.0, 0.005), 0.09 * k, 0.0]))) for k in range(n)]


def main() -> None:
    args = parse_args(__doc__)
    rng = np.random.default_rng(11)
    scene_shapes: list[coal.CollisionGeometry] = []
    scene_steps: list[list[pin.SE3]] = []
    scene_pairs: Pairs = set()
    for n in (250, 1000):
        shapes, steps = random_scene(n, rng)
        results = {method: run(method, shapes, steps) for method in collision.BROAD_PHASE_METHODS}
        reference = results["naive"][0]
        agree = all(found == reference for found, _, _ in results.values())
        counts = [len(p) for p in reference]
        print(
            f"\nN = {n} moving objects, {STEPS} steps: {min(counts)}–{max(counts)} overlapping AABB pairs per step "
            f"(of {n * (n - 1) // 2}); all {len(results)} methods return the same pairs at every step: {agree}"
        )
        print(f"  {'method':19s} {'update [ms]':>12s} {'pairs [ms]':>11s}   per step (rough)")
        for method, (_, t_update, t_pairs) in results.items():
            print(f"  {method:19s} {t_update:12.2f} {t_pairs:11.2f}")
        if not scene_shapes:  # the viewer draws the smaller scene
            scene_shapes, scene_steps, scene_pairs = shapes, steps, reference[-1]
    print(
        "  update: the N world AABBs (Coal's computeAABB formula, vectorised in numpy) and the method's"
        "\n  own structure; pairs: the search itself, all N(N − 1)/2 pairs for naive (numpy, O(N²))."
    )

    print("\n§7.1.4: boxes in a row along y, at the same x (neighbours overlap), textbook Sweep and Prune:")
    for n in (500, 1000, 2000):
        lower, upper = collision.world_aabbs(aligned_row(n, rng))
        line = f"  N = {n:4d}:"
        for axis, name in ((0, "x (across the row)"), (None, "axis=None")):
            t0 = time.perf_counter()
            pairs, _ = textbook.sweep_and_prune(lower, upper, axis=axis)
            ms = (time.perf_counter() - t0) * 1e3
            line += f"  sweep along {name}: {ms:6.1f} ms,"
        Kx, Ky = overlaps_on_axis(lower, upper, 0), overlaps_on_axis(lower, upper, 1)
        print(f"{line} {len(pairs)} pairs; overlapping on x alone: {Kx}, on y alone: {Ky}")
    print(
        "  Along x every interval overlaps every other: the active list holds them all and the sweep tests all"
        "\n  N(N − 1)/2 pairs (time ×4 when N doubles); along y (the axis of largest spread) it tests ~N."
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    final = scene_steps[-1]
    lower, upper = collision.world_aabbs(list(zip(scene_shapes, final, strict=True)))
    in_pair = {i for pair in scene_pairs for i in pair}

    def scene(viewer: Viewer) -> None:
        viewer.viz.displayVisuals(False)  # objects only, no robot
        side = (len(scene_shapes) / DENSITY) ** (1 / 3)
        viewer.set_camera(
            position=(2.2 * side, 1.6 * side, 1.4 * side), target=(side / 2, side / 2, side / 2)
        )
        for k, (shape, M) in enumerate(zip(scene_shapes, final, strict=True)):
            viewer.add_shape(f"object{k}", shape, M, color=0xE04040 if k in in_pair else 0x4C9BE8)
            if k in in_pair:
                box = collision.box(*(upper[k] - lower[k]))
                M_box = pin.SE3(np.eye(3), (upper[k] + lower[k]) / 2)
                viewer.add_shape(f"aabb{k}", box, M_box, color=0xF2C94C, opacity=0.25)

    show(lambda: Viewer(robokit.load("planar_3r")), scene)


if __name__ == "__main__":
    main()
