"""The exponential and logarithm maps (§2.4, §2.5, §2.6.3) and the distances they give.

What you will see: exp₃/log₃ and exp₆/log₆ as inverse maps (round trips at machine precision, also at angles
1e-9 and π − 1e-9 where the printed closed forms divide by zero), the right Jacobian of log₆ against finite
differences, and the distances d(R₁, R₂) = ‖log₃(R₁ᵀR₂)‖ and d(M₁, M₂) = ‖log₆(M₁⁻¹M₂)‖. With a viewer, the cube
follows the screw motion t ↦ M₁ exp₆(t log₆(M₁⁻¹M₂)) between two poses.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import spatial


def main() -> None:
    args = parse_args(__doc__)
    rng = np.random.default_rng(2)
    for theta in (1e-9, 0.5, np.pi - 1e-9):
        axis = rng.normal(size=3)
        w = theta * axis / np.linalg.norm(axis)
        print(
            f"‖w‖ = {theta:<12.10g} ‖log₃(exp₃(w)) − w‖ = {np.linalg.norm(spatial.log3(spatial.exp3(w)) - w):.1e}"
        )
    nu = np.array([0.3, -0.2, 0.5, 0.4, 1.1, -0.7])  # twist [v; w]
    M = spatial.exp6(nu)
    print(f"‖log₆(exp₆(ν)) − ν‖ = {np.linalg.norm(spatial.log6(M) - nu):.1e}")
    eps, J = 1e-6, spatial.jlog6(M)
    fd = np.column_stack(
        [
            (spatial.log6(M * pin.exp6(eps * e)) - spatial.log6(M * pin.exp6(-eps * e))) / (2 * eps)
            for e in np.eye(6)
        ]
    )
    print(f"Jlog₆ vs central finite differences: max error {np.max(np.abs(J - fd)):.1e}")
    M1, M2 = pin.SE3.Identity(), M
    print(
        f"d(R₁, R₂) = {spatial.rotation_distance(M1.rotation, M2.rotation):.4f} rad,"
        f" d(M₁, M₂) = {spatial.pose_distance(M1, M2):.4f}"
    )
    if args.headless:
        return
    from robokit.viewer import Viewer

    cube = robokit.load("free_cube")
    qs = np.array(
        [pin.SE3ToXYZQUAT(M1 * spatial.exp6(t * spatial.log6(M1.actInv(M2)))) for t in np.linspace(0, 1, 60)]
    )

    def scene(viewer: Viewer) -> None:
        viewer.animate(qs, dt=0.05)
        viewer.play(qs, dt=0.05)

    show(lambda: Viewer(cube), scene)


if __name__ == "__main__":
    main()
