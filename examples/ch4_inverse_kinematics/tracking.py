"""Trajectory tracking by closed-loop inverse kinematics: q̇ = J_e⁺ (feed-forward v* − λe) (§4.2).

What you will see: the Panda's hand (fingers locked) follows a straight line, then a circle. At each step
e = log6(M*(t)⁻¹M(q)) and q̇ solves J_e q̇ = (the desired velocity v* carried to the hand) − λe, integrated as
q ⊕ q̇Δt with the joint limits as a box. On the line the hand starts on the path and keeps an error of the
order of ‖a*‖Δt/(2λ); on the circle it starts 4 cm off: the error decays like e^(−λt), then stays small.
Without the feed-forward v*, the hand lags by about ‖v*‖/λ. (The notes print b = v* + λ(M ⊖ M*), whose sign
makes the error grow: see `robokit errata`.) With a viewer: the circle (blue) and the hand's trace (orange).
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
from robokit.ik.tracking import TrackingOptions, TrackingResult, circle, straight_line, track

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
HAND = "panda_hand"
GAIN, DT = 20.0, 0.01  # λ [1/s], Δt [s]


def report(label: str, run: TrackingResult) -> None:
    settled = run.t >= run.settling_time
    print(
        f"{label:34s} max error after t = {run.settling_time:.2f} s: "
        f"{run.position_error[settled].max():.1e} m, {run.rotation_error[settled].max():.1e} rad; "
        f"success {run.success}"
    )


def main() -> None:
    args = parse_args(__doc__)
    robot = robokit.load("panda", locked_joints=FINGERS)
    M0 = kinematics.frame_placement(robot, robot.q0, HAND)
    print(
        f"Panda, hand at q0: p = {np.round(M0.translation, 3) + 0.0} m; λ = {GAIN:g} 1/s, Δt = {DT * 1e3:g} ms"
    )

    # a straight line: 30 cm along y while turning 45° about the hand's z, quintic in time (at rest at both ends)
    M1 = pin.SE3(M0.rotation @ pin.utils.rotate("z", np.pi / 4), M0.translation + np.array([0.0, 0.3, 0.0]))
    line = straight_line(M0, M1, duration=3.0)
    report("straight line, 3 s", track(robot, line, HAND, gain=GAIN, dt=DT, q0=robot.q0))

    # a circle of radius 10 cm in the plane ⟂ x, 4 s per turn, orientation fixed; it starts 4 cm in front of
    # the hand, so the tracking first corrects that error with the profile ė = −λe
    start = M0.translation + np.array([0.04, 0.0, 0.0])
    path = circle(
        start - np.array([0.0, 0.0, 0.1]),
        0.1,
        [1.0, 0.0, 0.0],
        period=4.0,
        orientation=M0.rotation,
        start=[0, 0, 1],
    )
    run = track(robot, path, HAND, gain=GAIN, dt=DT, q0=robot.q0)
    report("circle, starting 4 cm off", run)
    k = int(np.argmax(run.position_error < 1e-3))
    print(
        f"  the error falls from {run.position_error[0]:.3f} m to 1 mm at t = {run.t[k]:.2f} s "
        f"(e₀e^(−λt) predicts {np.log(run.position_error[0] / 1e-3) / GAIN:.2f} s)"
    )
    a = np.linalg.norm(path.acceleration(1.0)[:3])
    print(f"  ‖a*‖Δt/(2λ) = {a * DT / (2 * GAIN):.1e} m: the error left by the Euler step")

    # the feed-forward term matters: without it the hand lags behind the target
    lagging = track(
        robot, path, HAND, q0=robot.q0, options=TrackingOptions(gain=GAIN, dt=DT, feedforward=False)
    )
    v = np.linalg.norm(path.velocity(1.0)[:3])
    print(
        f"  without v*: median error {np.median(lagging.position_error[run.t >= 1.0]):.1e} m, "
        f"‖v*‖/λ = {v / GAIN:.1e} m"
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    def scene(viewer: Viewer) -> None:
        viewer.show_frames([HAND], axis_length=0.1)
        viewer.add_path("circle", run.target_position, color=0x2060E0, closed=True)
        viewer.add_path("trace", run.position, color=0xFF8C00)
        viewer.animate(run.q[::4], dt=4 * run.dt)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
