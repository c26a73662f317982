"""Six samplers of C on a 2-D scene, as the notes' Figure 6.7: where do they put their points (§6.4.2)?

What you will see: the planar scene of robokit.planning.scenes (a disc of radius 3 cm translating in the unit
square among four boxes, two of them leaving a 10 cm gap: C = [0, 1]², C_obs the boxes grown by the radius).
Each sampler of robokit.planning.sampling draws 200 configurations with the same seed: uniform, Halton and Sobol
(scrambled low-discrepancy sequences, scipy.stats.qmc) spread over all of C, in collision or not; Gaussian
(Boor et al.), the bridge test (Hsu et al.) and obstacle-based (OBPRM, Amato et al.) return free
configurations near C_obs, where narrow passages are (within a budget of attempts: the bridge test returns
fewer rows when it runs out). For each: how many of its points are free, how close to
C_obs they lie (the disc's clearance, robokit.collision.distance_to_collision), how many fall in the gap, the
collision checks spent, and the discrepancy of the free-space-blind ones (scipy.stats.qmc.discrepancy: lower is
more even). Without --headless: the Figure-6.7-like picture (one panel per sampler) written as a PNG in the
temporary directory, and the points drawn in Meshcat over the scene.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.stats import qmc

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit import collision
from robokit.planning import sampling, scenes

N = 200
SIGMA = 0.03  # the Gaussian sampler's offset scale [m]
BRIDGE_SIGMA = (
    0.15  # the bridge test's [m]: wider than the boxes, so that both ends can collide on either side
)
STEP = 0.01  # obstacle-based: the step towards the boundary [m]


def draw(space, name: str, rng: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    if name == "gaussian":
        return sampling.gaussian(space, N, rng, sigma=SIGMA)
    if name == "bridge_test":
        return sampling.bridge_test(space, N, rng, sigma=BRIDGE_SIGMA)
    if name == "obstacle_based":
        return sampling.obstacle_based(space, N, rng, step=STEP)
    return getattr(sampling, name)(space, N, rng)


def in_gap(Q: np.ndarray) -> np.ndarray:
    """Points in the 10 cm gap between the first two boxes (x ∈ [0.45, 0.55], y ∈ [0.5, 0.6])."""
    return (np.abs(Q[:, 0] - 0.5) <= 0.05) & (Q[:, 1] >= 0.5) & (Q[:, 1] <= 0.6)


def main() -> None:
    args = parse_args(__doc__)
    scene = scenes.planar_scene()
    space = scene.space()
    robot = scene.robot
    print(
        f"{scene.description}: C = [0, 1]², {len(scene.obstacles)} obstacles, {N} draws per sampler (seed 0)"
    )
    print(
        f"  {'sampler':15s} {'rows':>5s} {'free':>5s} {'median clearance [mm]':>22s} {'in the gap':>10s} "
        f"{'checks':>7s}  discrepancy"
    )
    samples, medians = {}, {}
    for name in sampling.SAMPLERS:
        before = space.checks
        Q = draw(space, name, 0)
        checks = space.checks - before
        samples[name] = Q
        free = np.array([space.is_valid(q) for q in Q], dtype=bool)
        clearance = np.array([collision.distance_to_collision(robot, q).distance for q in Q[free]])
        blind = name in ("uniform", "halton", "sobol")
        discrepancy = f"{qmc.discrepancy(np.clip(Q, 0.0, 1.0)):.2e}" if blind else ""
        medians[name] = float(np.median(clearance)) if len(clearance) else float("inf")
        print(
            f"  {name:15s} {len(Q):5d} {free.sum():5d} {medians[name] * 1e3:22.1f} {in_gap(Q[free]).sum():10d} "
            f"{checks:7d}  {discrepancy}"
        )
    print(
        f"\nthe Gaussian sampler's free points are {medians['uniform'] / medians['gaussian']:.0f}× closer to C_obs "
        "(median clearance) than uniform ones: they concentrate near its boundary, in the gap too"
    )
    fig = sampling.sampler_figure(space, samples)
    if args.headless:
        print(f"the Figure-6.7-like picture has {len(fig.axes)} panels (written without --headless)")
        return
    out = Path(tempfile.gettempdir()) / "robokit_ch6_samplers.png"
    fig.savefig(out, dpi=120)
    print(f"picture written: {out}")
    from robokit.viewer import Viewer

    colours = (0x888888, 0x3C78D8, 0x6AA84F, 0xE69138, 0xCC0000, 0x674EA7)

    def view(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.5, -0.6, 1.4), target=(0.5, 0.5, 0.0))
        for (name, Q), colour in zip(samples.items(), colours, strict=True):
            viewer.add_points(name, np.column_stack([Q, np.full(len(Q), 0.06)]), color=colour, size=0.012)

    show(lambda: Viewer(robot), view)


if __name__ == "__main__":
    main()
