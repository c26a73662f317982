"""Inverse kinematics of a target pose, position or orientation, within the joint limits (§4.1).

What you will see: on the Panda (fingers locked, frame panda_hand), a reachable target pose made by forward
kinematics of a seeded random configuration, solved from q0 by robokit.ik.solve (Levenberg–Marquardt on the
SE(3) log error e = log6(M*⁻¹M(q)), steps q ⊕ δ, joint limits as a box on δ, seeded random restarts): success,
position and rotation errors, iterations, restarts and time. Then the same hand position alone (3 equations,
4 free directions left) and the orientation alone, and a target out of reach (1.5 m away): success=False with
the closest configuration, no exception. Last, the textbook Newton–Raphson of §4.1 (q ⊕ −J⁺f, no limits)
from the same starts: it converges too, but often to angles beyond the joint limits. With a viewer: the
target as a marker and a triad, and the arm moving from q0 to the solution.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import kinematics
from robokit.ik.solver import IKResult, solve
from robokit.textbook import ik as textbook

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
HAND = "panda_hand"


def report(label: str, result: IKResult) -> None:
    # an orientation-only target has no position error (NaN) and a position-only one no rotation error
    errors = []
    if result.kind != "orientation":
        errors.append(f"position error {result.position_error:.1e} m")
    if result.kind != "position":
        errors.append(f"rotation error {result.rotation_error:.1e} rad")
    print(
        f"{label:22s} success {result.success!s:5s} ({result.reason}): {', '.join(errors)}; "
        f"{result.iterations} iterations, {result.restarts} restarts, {result.time_s * 1e3:.2f} ms"
    )


def main() -> None:
    args = parse_args(__doc__)
    robot = robokit.load("panda", locked_joints=FINGERS)
    rng = np.random.default_rng(3)
    lower, upper = robot.lower_limits, robot.upper_limits

    # §4.1: a target that is reachable by construction, M* = K(q_true)
    q_true = robot.random_configuration(rng)
    target = kinematics.frame_placement(robot, q_true, HAND)
    result = solve(robot, target, HAND, q0=robot.q0, rng=0)
    report("pose from q0", result)
    margin = np.min(np.minimum(result.q - lower, upper - result.q))
    print(f"  smallest margin to a joint limit {margin:.3f} rad (≥ 0: the limits hold)")
    print(f"  ‖q* − q_true‖ = {np.linalg.norm(result.q - q_true):.2f} rad: a 7-joint arm has many solutions")

    # a position (3,) or a rotation (3, 3) as the target: only those equations are solved
    report("position only", solve(robot, target.translation, HAND, q0=robot.q0, rng=0))
    report("orientation only", solve(robot, target.rotation, HAND, q0=robot.q0, rng=0))

    # out of reach: the best configuration found, success=False, never an exception
    far = pin.SE3(target.rotation, np.array([1.5, 0.0, 0.5]))
    unreachable = solve(robot, far, HAND, q0=robot.q0, rng=0)
    report("1.5 m away", unreachable)
    print(f"  the hand stops {unreachable.position_error:.3f} m short, at the edge of the workspace")

    # the textbook Newton-Raphson (§4.1 as corrected) knows no joint limits
    starts = [robot.random_configuration(rng) for _ in range(10)]
    ours = [solve(robot, target, HAND, q0=q, rng=k) for k, q in enumerate(starts)]
    plain = [textbook.solve(robot, target, HAND, q0=q) for q in starts]
    beyond = [float(np.max(np.maximum(lower - r.q, r.q - upper))) for r in plain]
    # the Panda's joints are revolute: an angle beyond a limit may still be allowed modulo 2π
    wrapped = [lower + np.mod(r.q - lower, 2 * np.pi) for r in plain]
    still = sum(bool(np.any(w > upper)) for w in wrapped)
    within = sum(r.success and bool(np.all((lower <= r.q) & (r.q <= upper))) for r in ours)
    print(f"\nfrom {len(starts)} seeded random starts:")
    print(f"  robokit.ik.solve: {within} successes within the joint limits")
    print(
        f"  textbook Newton–Raphson: {sum(r.success for r in plain)} converge, "
        f"{sum(b > 0 for b in beyond)} beyond a joint limit (by up to {max(beyond):.1f} rad); "
        f"{still} still beyond with the angles taken modulo 2π"
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    qs = np.array([pin.interpolate(robot.model, robot.q0, result.q, s) for s in np.linspace(0, 1, 60)])

    def scene(viewer: Viewer) -> None:
        viewer.show_frames([HAND], axis_length=0.12)
        viewer.add_marker("target", target, radius=0.02)
        viewer.add_triad("target_frame", target, scale=0.12)
        viewer.animate(qs, dt=0.04)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
