"""Chapter 3 — forward kinematics: joint models Kᵢ and Sᵢ (§3.1), placements (§3.2.1), Jacobians (§3.2.2).

The fast path: input validated once, then the cheapest Pinocchio calls. The same names with plain-numpy
formulas live in :mod:`robokit.textbook.kinematics`.

- :func:`joint_transform`        Kᵢ(qᵢ) ∈ SE(3), the joint's own motion (§3.1.1).
- :func:`joint_motion_subspace`  Sᵢ(qᵢ) ∈ ℝ^{6×nvᵢ}, Kᵢ⁻¹K̇ᵢ = Sᵢ vᵢ (§3.1.2).
- :func:`forward_kinematics`     ⁰Mᵢ(q) of all joints (§3.2.1).
- :func:`frame_placement`        ⁰M_f(q) of one frame (§3.2.1).
- :func:`frame_jacobian`         J(q) ∈ ℝ^{6×nv} in the LOCAL, WORLD or LOCAL_WORLD_ALIGNED frame (§3.2.2).
- :func:`frame_velocity`         ν_f = J(q) v (§3.2.2).
"""

from robokit.kinematics.forward import forward_kinematics, frame_placement
from robokit.kinematics.jacobian import REFERENCE_FRAMES, frame_jacobian, frame_velocity, reference_frame
from robokit.kinematics.joints import joint_motion_subspace, joint_transform
from robokit.kinematics.manipulability import MANIPULABILITY_PARTS, manipulability

__all__ = [
    "MANIPULABILITY_PARTS",
    "REFERENCE_FRAMES",
    "forward_kinematics",
    "frame_jacobian",
    "frame_placement",
    "frame_velocity",
    "joint_motion_subspace",
    "joint_transform",
    "manipulability",
    "reference_frame",
]
