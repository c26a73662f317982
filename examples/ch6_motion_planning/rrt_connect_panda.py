"""RRT-Connect on the Panda among pyroboplan's obstacles: plan, shortcut, time, re-check (§6.4.5).

What you will see: the Panda (7 DoF, fingers locked) among the five obstacles of pyroboplan's example scene
(robokit.planning.scenes.panda_scene: a ground box, two spheres, two boxes; the collision pairs set as
pyroboplan sets them). Seeded start/goal problems (scenes.problems: collision-free, none solved by its straight
segment) are planned with robokit.planning.plan (RRT-Connect, Kuffner and LaValle 2000; every edge certified
collision-free, not sampled): success, planning time, nodes, collision checks and the path length before and
after random shortcutting (robokit.planning.shortcutting). The first path is then timed with rest-to-rest
trapezoidal profiles within the Panda's velocity limits (robokit.planning.timing.time_parameterize) and the
timed motion re-checked for collision with raw Pinocchio every 0.005 rad (check_trajectory). Without
--headless: the timed motion animated in Meshcat among the obstacles, with the hand's path drawn.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

from robokit.planning import scenes
from robokit.planning.planner import plan
from robokit.planning.shortcutting import shortcut
from robokit.planning.timing import check_trajectory, time_parameterize

HAND = "panda_hand"
RECHECK = 0.005  # [rad]


def hand_positions(robot, qs: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(HAND)
    out = []
    for q in qs:
        pin.framesForwardKinematics(model, data, q)
        out.append(data.oMf[fid].translation.copy())
    return np.array(out)


def main() -> None:
    args = parse_args(__doc__)
    scene = scenes.panda_scene()
    robot = scene.robot
    n = 3 if args.headless else 10
    problems = scenes.problems(scene, n, 0)
    print(
        f"{scene.description}: {len(robot.collision_model.collisionPairs)} collision pairs; {n} seeded problems"
    )
    print(
        f"  {'#':>2s} {'success':>7s} {'time [ms]':>9s} {'nodes':>6s} {'checks':>7s} {'length':>7s} {'shortcut':>8s}"
    )
    first = None
    for k, (qs, qg) in enumerate(problems):
        space = scene.space()
        result = plan(space, qs, qg, planner="rrt_connect", rng=problems.seeds[k], time_limit=10.0)
        if not result.success:
            print(f"  {k:2d} {'False':>7s} {result.time_s * 1e3:9.1f}  ({result.reason})")
            continue
        short = shortcut(space, result, rng=k, iterations=50)
        print(
            f"  {k:2d} {'True':>7s} {result.time_s * 1e3:9.1f} {result.nodes:6d} {result.collision_checks:7d} "
            f"{result.length:7.3f} {space.path_length(short):8.3f}"
        )
        if first is None:
            first = (space, short)
    assert first is not None, "no problem solved"
    space, path = first
    timed = time_parameterize(space, path)
    check = check_trajectory(space, timed, resolution=RECHECK)
    vmax = np.max(np.abs(timed.v) / timed.velocity_limits)
    print(
        f"\nproblem 0, shortcut path of {len(path)} waypoints timed: {timed.duration:.2f} s, {len(timed.t)} samples "
        f"every {timed.dt * 1e3:.0f} ms, peak speed {vmax:.0%} of the velocity limit"
    )
    print(
        f"  re-checked with raw Pinocchio every {RECHECK} rad: {check.samples} configurations, collision-free: "
        f"{check.collision_free}"
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    def view(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.8, -1.6, 1.3), target=(0.0, 0.0, 0.5))
        viewer.add_path("hand", hand_positions(robot, timed.q), color=0x1A9E3A)
        viewer.animate(timed.q, dt=timed.dt)

    show(lambda: Viewer(robot), view)


if __name__ == "__main__":
    main()
