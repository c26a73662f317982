"""The narrow phase: distance, witness points and penetration by Coal, GJK + EPA and Frank-Wolfe (§7.2).

What you will see: a shape A₂ slid along x towards a fixed shape A₁, from about 12 cm apart to a penetration of 7-10 cm,
for two pairs: a box and an ellipsoid, then two ellipsoids. At each step the signed distance
min_{x₁∈A₁, x₂∈A₂} ‖x₁ − x₂‖ (§7.2.1; negative: the penetration depth) by Coal (C++ GJK + EPA), by the
textbook GJK + EPA (§7.2.4) and by Frank-Wolfe (§7.2.3), all on support points of D = A₁ − A₂ (§7.2.2),
with their iteration counts. GJK agrees with Coal to the micrometre; Frank-Wolfe, which only moves towards one
support point at a time, crawls along the box's flat face (thousands of iterations, stopped by its budget)
but is quick on two ellipsoids, whose D is strictly convex; it has no EPA and reports 0 once the shapes touch.
With a viewer: the box, the ellipsoid before contact (blue, closest points and the normal in green) and in
penetration (translucent red, EPA's deepest points and the normal in red).
"""

from __future__ import annotations

import sys
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import collision

M1 = pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.4, 0.1), np.zeros(3))  # placement of A₁ (fixed)
R2 = pin.rpy.rpyToMatrix(-0.3, 0.5, 0.8)  # orientation of A₂ (it only translates)
OFFSETS = np.linspace(0.3, 0.05, 6)  # x of A₂'s centre [m], separated → penetrating
FW_BUDGET = 2000  # Frank-Wolfe iteration budget


def placement2(x: float) -> pin.SE3:
    return pin.SE3(R2, np.array([x, 0.02, 0.01]))


def sweep(title: str, shape1: coal.CollisionGeometry, shape2: coal.CollisionGeometry) -> None:
    print(f"\n{title}: signed distance [mm] (iterations) as A₂ slides towards A₁")
    print(f"  {'x [m]':>6s} {'Coal':>16s} {'textbook GJK+EPA':>20s} {'Frank-Wolfe':>22s}   |p₂ − p₁ − d n|")
    worst = 0.0
    for x in OFFSETS:
        M2 = placement2(x)
        coal_r = collision.distance(shape1, M1, shape2, M2, method="coal")
        gjk_r = collision.distance(shape1, M1, shape2, M2, method="gjk")
        fw_r = collision.distance(shape1, M1, shape2, M2, method="frank_wolfe", max_iterations=FW_BUDGET)
        worst = max(worst, abs(coal_r.distance - gjk_r.distance))
        P = coal_r.points
        residual = np.linalg.norm(P[1] - P[0] - coal_r.distance * coal_r.normal)
        fw = f"{fw_r.distance * 1e3:9.3f} ({fw_r.iterations:4d}{'' if fw_r.converged else ', budget'})"
        print(
            f"  {x:6.3f} {coal_r.distance * 1e3:9.3f} ({coal_r.iterations:3d}) "
            f"{gjk_r.distance * 1e3:12.3f} ({gjk_r.iterations:3d}) {fw:>22s}   {residual:.1e}"
        )
    print(f"  largest |Coal − textbook GJK| = {worst * 1e3:.1e} mm")


def main() -> None:
    args = parse_args(__doc__)
    box, ellipsoid = collision.box(0.16, 0.1, 0.24), collision.ellipsoid(0.06, 0.1, 0.04)
    sweep("A₁ a 16×10×24 cm box, A₂ an ellipsoid of semi-axes 6, 10, 4 cm", box, ellipsoid)
    sweep(
        "A₁ an ellipsoid of semi-axes 8, 5, 12 cm, A₂ the ellipsoid above",
        collision.ellipsoid(0.08, 0.05, 0.12),
        ellipsoid,
    )
    print(
        "\nCoal's counts are GJK iterations only (EPA's are not exposed); the textbook GJK counts GJK + EPA."
        "\nUnder penetration the witness points are the deepest points of each shape, and p₂ − p₁ = d n still."
    )
    if args.headless:
        return
    import meshcat.geometry as mg

    from robokit.viewer import Viewer

    def line(viewer: Viewer, name: str, a: np.ndarray, b: np.ndarray, color: int) -> None:
        """A segment a → b, drawn with meshcat directly (``viewer.vis``) under robokit's shapes."""
        points = mg.PointsGeometry(np.stack([a, b]).T)
        viewer.vis[f"robokit/shapes/{name}"].set_object(
            mg.LineSegments(points, mg.LineBasicMaterial(color=color))
        )

    def scene(viewer: Viewer) -> None:
        viewer.viz.displayVisuals(False)  # the shapes only, no robot
        viewer.set_camera(position=(0.2, -0.6, 0.2), target=(0.12, 0.0, 0.0))
        viewer.add_shape("box", box, M1, color=0xB0B0B0)
        for name, x, color, opacity in (
            ("apart", OFFSETS[1], 0x4C9BE8, 1.0),
            ("deep", OFFSETS[-2], 0xE04040, 0.4),
        ):
            M2 = placement2(x)
            r = collision.distance(box, M1, ellipsoid, M2)
            mark = 0x20C020 if name == "apart" else 0xE02020
            viewer.add_shape(name, ellipsoid, M2, color=color, opacity=opacity)
            for k in (0, 1):
                viewer.add_marker(f"{name}_p{k + 1}", r.points[k], radius=0.006, color=mark)
            line(viewer, f"{name}_normal", r.points[0], r.points[0] + 0.08 * r.normal, mark)

    show(lambda: Viewer(robokit.load("planar_3r")), scene)


if __name__ == "__main__":
    main()
