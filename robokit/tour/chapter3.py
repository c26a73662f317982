"""Tour, Chapter 3 — forward kinematics of the Panda: placements, the Jacobian vs finite differences, a sweep."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robokit import kinematics, load
from robokit.robot import PANDA_FINGERS
from robokit.textbook import kinematics as textbook
from robokit.tour import Chapter, Scene
from robokit.viewer import Viewer

HAND = "panda_hand"


def joint_sweep(q0: np.ndarray, lower: np.ndarray, upper: np.ndarray, steps: int) -> np.ndarray:
    """Each joint in turn swings ±0.6 rad around q0, clipped to its limits: a (n·steps, n) sequence."""
    qs = []
    for j in range(q0.size):
        for s in np.sin(np.linspace(0.0, 2.0 * np.pi, steps)):
            q = q0.copy()
            q[j] = np.clip(q[j] + 0.6 * s, lower[j], upper[j])
            qs.append(q)
    return np.array(qs)


def build(quick: bool = False) -> Chapter:
    robot = load("panda", locked_joints=PANDA_FINGERS)
    q = robot.q0.copy()
    M = kinematics.frame_placement(robot, q, HAND)
    J = kinematics.frame_jacobian(robot, q, HAND, "local")
    eps = 1e-6
    fd = np.column_stack(
        [
            pin.log6(
                M.actInv(kinematics.frame_placement(robot, pin.integrate(robot.model, q, eps * e), HAND))
            ).vector
            / (2 * eps)
            - pin.log6(
                M.actInv(kinematics.frame_placement(robot, pin.integrate(robot.model, q, -eps * e), HAND))
            ).vector
            / (2 * eps)
            for e in np.eye(robot.nv)
        ]
    )
    J_tb = textbook.frame_jacobian(robot, q, HAND, "local")
    rng = np.random.default_rng(0)
    qs_random = [robot.random_configuration(rng) for _ in range(20)]
    fk_err = max(
        np.max(
            np.abs(
                kinematics.frame_placement(robot, x, HAND).homogeneous
                - textbook.frame_placement(robot, x, HAND)
            )
        )
        for x in qs_random
    )
    lines = [
        f"Panda with locked fingers: nq = {robot.nq}, nv = {robot.nv}, {robot.model.nframes} frames.",
        f"⁰M_hand(q0): p = {np.array2string(M.translation, precision=4)} m",
        f"  textbook product of ⁱ⁻¹Pᵢ Kᵢ(qᵢ) (§3.2.1) vs Pinocchio, 20 random q: max |Δ| = {fk_err:.1e}",
        f"Jacobian (6×{robot.nv}, local frame, §3.2.2):",
        f"  vs central finite differences on the manifold: max |Δ| = {np.max(np.abs(J - fd)):.1e}",
        f"  textbook (Sᵢ transported by the adjoints) vs Pinocchio: max |Δ| = {np.max(np.abs(J - J_tb)):.1e}",
        f"  rank {np.linalg.matrix_rank(J)}, smallest singular value {np.linalg.svd(J, compute_uv=False)[-1]:.3f}",
    ]
    steps = 20 if quick else 60
    qs = joint_sweep(q, robot.model.lowerPositionLimit, robot.model.upperPositionLimit, steps)
    hand_path = np.array([kinematics.frame_placement(robot, x, HAND).translation for x in qs])
    lines.append(
        f"Scene: each joint swings in turn ({len(qs)} frames); the hand travels "
        f"{np.sum(np.linalg.norm(np.diff(hand_path, axis=0), axis=1)):.2f} m."
    )

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.3, 1.1, 1.0), target=(0.0, 0.0, 0.4))
        viewer.show_frames([HAND], axis_length=0.15)
        viewer.add_marker("hand_at_q0", M.translation, radius=0.02, color=0x22AA22)
        viewer.display(q)
        viewer.animate(qs, dt=0.04)

    return Chapter(
        "3",
        "Forward kinematics",
        lines,
        [Scene("ch3_joint_sweep", "Panda joint sweep with the hand frame", robot, scene)],
    )
