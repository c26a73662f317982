"""Frames and homogeneous transformations (§2.2, §2.6.1, §2.6.2): compose, invert, act on points, adjoint.

What you will see: a point expressed in frame {B} mapped to frame {A} by ᴬM_B, the composition ᴬM_C = ᴬM_B ᴮM_C
checked against the 4×4 product, the inverse [Rᵀ, −Rᵀt], and the 6×6 adjoint that carries a twist [v; w]
from one frame to another. With a viewer, the three frames are drawn as triads.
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
    np.set_printoptions(precision=4, suppress=True)
    aMb = spatial.homogeneous(spatial.rot_z(0.6), np.array([0.5, 0.0, 0.2]))
    bMc = spatial.homogeneous(spatial.rot_x(-0.4), np.array([0.0, 0.3, 0.1]))
    aMc = spatial.compose(aMb, bMc)
    p_b = np.array([0.1, 0.2, 0.3])
    print("ᴬM_B (4×4 homogeneous matrix) =\n", aMb)
    print("point ᴮp =", p_b, "→ ᴬp = ᴬM_B ᴮp =", spatial.act(aMb, p_b))
    print("composition equals the 4×4 product:", np.allclose(aMc.homogeneous, aMb @ bMc))
    print("M M⁻¹ = I:", np.allclose(spatial.compose(aMb, spatial.se3_inverse(aMb)).homogeneous, np.eye(4)))
    twist_b = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 1.0])
    print("twist [v; w] in {B} → in {A}: Ad(ᴬM_B) ν =", spatial.adjoint(aMb) @ twist_b)
    if args.headless:
        return
    from robokit.viewer import Viewer

    cube = robokit.load("free_cube")

    def scene(viewer: Viewer) -> None:
        viewer.display(cube.neutral())
        for name, M in {"A": spatial.homogeneous(np.eye(3), np.zeros(3)), "B": aMb, "C": aMc}.items():
            viewer.add_triad(name, M, scale=0.2)

    show(lambda: Viewer(cube), scene)


if __name__ == "__main__":
    main()
