"""Rotations in every representation (§2.2.3, §2.3): one rotation as a matrix, Euler angles, quaternion, axis-angle.

What you will see: the same rotation written five ways, the round-trip errors between them (all at machine
precision), the double cover of quaternions (q and −q), and gimbal lock: at pitch β = π/2 only α − γ is defined,
so robokit returns γ = 0 and puts the whole rotation about the vertical in α. With a viewer, the free-flying cube
is shown at that orientation.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import spatial


def main() -> None:
    args = parse_args(__doc__)
    rpy = np.array([0.3, -0.5, 1.2])  # (roll γ, pitch β, yaw α)
    R = spatial.rpy_to_matrix(rpy)
    quat = spatial.matrix_to_quat(R)
    axis, angle = spatial.matrix_to_axis_angle(R)
    w = spatial.log3(R)
    np.set_printoptions(precision=4, suppress=True)
    print("R = R_Z(α) R_Y(β) R_X(γ) =\n", R)
    print("Euler ZYX (γ, β, α)      =", spatial.matrix_to_rpy(R))
    print(
        "quaternion (x, y, z, w)  =",
        quat,
        "   and −q gives the same matrix:",
        np.allclose(spatial.quat_to_matrix(-quat), R),
    )
    print(f"axis-angle               = {axis} , {angle:.4f} rad")
    print("rotation vector log₃(R)  =", w)
    errors = {
        "Euler": spatial.rpy_to_matrix(spatial.matrix_to_rpy(R)),
        "quaternion": spatial.quat_to_matrix(quat),
        "axis-angle": spatial.axis_angle_to_matrix(axis, angle),
        "exp/log": spatial.exp3(w),
    }
    for name, back in errors.items():
        print(f"round trip through {name:<10}: ‖R − R'‖ = {np.linalg.norm(back - R):.1e}")
    locked = spatial.rpy_to_matrix([0.4, np.pi / 2, 0.9])
    print(
        "gimbal lock, β = π/2: (γ, β, α) = (0.4, π/2, 0.9) comes back as",
        spatial.matrix_to_rpy(locked),
        "(same rotation:",
        np.allclose(spatial.rpy_to_matrix(spatial.matrix_to_rpy(locked)), locked),
        ")",
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    cube = robokit.load("free_cube")
    q = cube.neutral()
    q[2] = 0.3
    q[3:7] = quat

    def scene(viewer: Viewer) -> None:
        viewer.display(q)
        viewer.add_triad("world", robokit.spatial.homogeneous(np.eye(3), np.zeros(3)), scale=0.3)

    show(lambda: Viewer(cube), scene)


if __name__ == "__main__":
    main()
