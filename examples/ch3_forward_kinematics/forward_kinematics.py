"""Forward kinematics and the Jacobian of the Panda (§3.2.1, §3.2.2).

What you will see: the hand placement ⁰M_hand(q) as the product of ⁱ⁻¹Pᵢ Kᵢ(qᵢ) (robokit's textbook path)
and as Pinocchio computes it, the 6×7 frame Jacobian checked against finite differences on the manifold, and
the frame velocity J(q) q̇. With a viewer, the arm sweeps each joint in turn with the hand frame drawn.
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
from robokit.textbook import kinematics as textbook

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def joint_sweep(robot: robokit.Robot, steps: int = 40) -> np.ndarray:
    """Each joint in turn swings ±0.6 rad around q0 (clipped to the limits): a (nv·steps, nq) sequence."""
    qs = []
    for j in range(robot.nv):
        for s in np.sin(np.linspace(0, 2 * np.pi, steps)):
            q = robot.q0.copy()
            q[j] = np.clip(
                q[j] + 0.6 * s, robot.model.lowerPositionLimit[j], robot.model.upperPositionLimit[j]
            )
            qs.append(q)
    return np.array(qs)


def main() -> None:
    args = parse_args(__doc__)
    np.set_printoptions(precision=4, suppress=True)
    robot = robokit.load("panda", locked_joints=FINGERS)
    q = robot.q0.copy()
    M = kinematics.frame_placement(robot, q, "panda_hand")
    M_tb = textbook.frame_placement(robot, q, "panda_hand")
    print("⁰M_hand(q0) =\n", M.homogeneous)
    print(f"textbook product of ⁱ⁻¹Pᵢ Kᵢ(qᵢ) differs by {np.max(np.abs(M.homogeneous - M_tb)):.1e}")
    J = kinematics.frame_jacobian(robot, q, "panda_hand", "local")
    eps = 1e-6
    fd = np.column_stack(
        [
            pin.log6(
                M.actInv(
                    kinematics.frame_placement(robot, pin.integrate(robot.model, q, eps * e), "panda_hand")
                )
            ).vector
            / eps
            for e in np.eye(robot.nv)
        ]
    )
    print(f"J (local, 6×{robot.nv}) vs forward finite differences: max error {np.max(np.abs(J - fd)):.1e}")
    v = np.linspace(-0.5, 0.5, robot.nv)
    print("frame velocity J q̇ =", kinematics.frame_velocity(robot, q, v, "panda_hand", "local_world_aligned"))
    if args.headless:
        return
    from robokit.viewer import Viewer

    qs = joint_sweep(robot)

    def scene(viewer: Viewer) -> None:
        viewer.show_frames(["panda_hand"], axis_length=0.15)
        viewer.animate(qs, dt=0.03)
        viewer.play(qs, dt=0.03)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
