"""Tour, Chapter 2 — position and orientation: one rotation in every representation, exp/log, distances."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robokit import load, spatial
from robokit.textbook import spatial as textbook
from robokit.tour import Chapter, Scene
from robokit.viewer import Viewer


def _fmt(x: np.ndarray) -> str:
    return np.array2string(np.asarray(x), precision=4, suppress_small=True, separator=", ")


def build(quick: bool = False) -> Chapter:
    rpy = np.array([0.3, -0.5, 1.2])
    R = spatial.rpy_to_matrix(rpy)
    quat = spatial.matrix_to_quat(R)
    axis, angle = spatial.matrix_to_axis_angle(R)
    w = spatial.log3(R)
    lines = [
        "One rotation, five representations (§2.3):",
        f"  Euler ZYX (γ, β, α) = {_fmt(rpy)}   R = R_Z(α) R_Y(β) R_X(γ)",
        f"  quaternion (x, y, z, w) = {_fmt(quat)}   (−q is the same rotation: double cover)",
        f"  axis-angle = {_fmt(axis)}, {angle:.4f} rad;  rotation vector log₃(R) = {_fmt(w)}",
        "Round trips (‖R − R'‖_F):",
    ]
    for name, back in (
        ("Euler", spatial.rpy_to_matrix(spatial.matrix_to_rpy(R))),
        ("quaternion", spatial.quat_to_matrix(quat)),
        ("axis-angle", spatial.axis_angle_to_matrix(axis, angle)),
        ("exp₃ ∘ log₃", spatial.exp3(w)),
    ):
        lines.append(f"  {name:<12} {np.linalg.norm(back - R):.1e}")
    lines.append("exp/log near the singular angles (fast path vs textbook closed forms, max |Δ|):")
    rng = np.random.default_rng(0)
    for theta in (1e-9, 1e-5, np.pi - 1e-9):
        u = rng.normal(size=3)
        wt = theta * u / np.linalg.norm(u)
        lines.append(
            f"  ‖w‖ = {theta:<14.10g} exp₃ {np.max(np.abs(spatial.exp3(wt) - textbook.exp3(wt))):.1e}"
            f"   log₃∘exp₃ − id {np.max(np.abs(spatial.log3(spatial.exp3(wt)) - wt)):.1e}"
        )
    M1 = pin.SE3(spatial.rot_z(0.4), np.array([0.0, -0.4, 0.3]))
    M2 = pin.SE3(R, np.array([0.3, 0.5, 0.6]))
    lines += [
        "Distances (§2.5, §2.6.3):",
        f"  d(R₁, R₂) = ‖log₃(R₁ᵀR₂)‖ = {spatial.rotation_distance(M1.rotation, M2.rotation):.4f} rad",
        f"  d(M₁, M₂) = ‖log₆(M₁⁻¹M₂)‖ = {spatial.pose_distance(M1, M2):.4f}",
    ]
    cube = load("free_cube")
    steps = 30 if quick else 90
    screw = spatial.log6(M1.actInv(M2))
    qs = np.array([pin.SE3ToXYZQUAT(M1 * spatial.exp6(t * screw)) for t in np.linspace(0.0, 1.0, steps)])

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.4, -1.2, 1.1), target=(0.15, 0.05, 0.45))
        viewer.add_triad("M1", M1, scale=0.25)
        viewer.add_triad("M2", M2, scale=0.25)
        viewer.display(qs[0])
        viewer.animate(qs, dt=3.0 / steps)

    lines.append(
        f"Scene: the cube follows the screw motion M₁ exp₆(t log₆(M₁⁻¹M₂)), t ∈ [0, 1] ({steps} frames)."
    )
    return Chapter(
        "2",
        "Position and orientation",
        lines,
        [Scene("ch2_screw_motion", "Screw motion between two poses (exp₆ / log₆)", cube, scene)],
    )
