"""Joint models of §3.1: the joint placement Kᵢ(qᵢ) ∈ SE(3) and the motion subspace Sᵢ(qᵢ) ∈ ℝ^{6×nvᵢ}.

A joint i moves its child body with respect to the joint frame fixed on its parent (§3.1.1):

    Kᵢ : Qᵢ → SE(3),  qᵢ ↦ Kᵢ(qᵢ),

and the joint velocity vᵢ ∈ ℝ^{nvᵢ} gives the relative twist of the child (§3.1.2) through

    Kᵢ(qᵢ)⁻¹ K̇ᵢ(qᵢ) = Sᵢ(qᵢ) vᵢ   (a twist [linear; angular] in the child joint frame).

Convention: the notes write the right-trivialised form K̇ᵢ Kᵢ⁻¹ = Sᵢ q̇ᵢ (twist in the parent joint frame);
Pinocchio, and therefore robokit, uses the left-trivialised (child-frame) form above. Both agree for joints
about or along a fixed axis (revolute, prismatic, helical: Sᵢ is constant) and differ for the others (e.g. for
the free-flyer the child-frame Sᵢ is the identity). For joints whose configuration is not a vector space
(quaternions, unit complex numbers) vᵢ is a tangent vector, not dqᵢ/dt: qᵢ(t + dt) = qᵢ ⊕ vᵢ dt
(``pin.integrate``), and then Kᵢ(qᵢ)⁻¹ Kᵢ(qᵢ ⊕ ε) = exp(Sᵢ ε) + O(‖ε‖²).

The placement of the joint frame on the parent, ⁱ⁻¹Pᵢ (``model.jointPlacements[i]``), is *not* part of Kᵢ:
ⁱ⁻¹Mᵢ(qᵢ) = ⁱ⁻¹Pᵢ Kᵢ(qᵢ) (§3.2.1).

The fast path evaluates Pinocchio's own joint model (``JointModel.calc`` on a copy re-indexed to read the
joint's slice of q); ``robokit.textbook.kinematics`` has the closed form of every joint type.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import joint_configuration, joint_model

if TYPE_CHECKING:
    from robokit.robot import Robot


def _joint_data(robot: Robot, joint: str | int, q_joint: Any) -> tuple[pin.JointModel, pin.JointData]:
    jid, jm = joint_model(robot, joint)
    qj = joint_configuration(jm, q_joint)
    local = pin.JointModel(jm)  # a copy: re-indexed so that calc reads qᵢ from index 0
    local.setIndexes(jid, 0, 0, 0)
    jdata = local.createData()
    local.calc(jdata, qj)
    return local, jdata


def joint_transform(robot: Robot, joint: str | int, q_joint: Any) -> pin.SE3:
    """Kᵢ(qᵢ) of §3.1.1: the motion of joint ``joint`` alone, without its placement ⁱ⁻¹Pᵢ on the parent.

    Args:
        robot: the robot owning the joint.
        joint: joint name or index (≥ 1).
        q_joint: the joint's slice of q, shape ``(nqᵢ,)`` (``q[jm.idx_q : jm.idx_q + jm.nq]``); angles [rad],
            lengths [m], quaternions (x, y, z, w).

    Returns:
        ``pin.SE3`` Kᵢ(qᵢ), the placement of the child joint frame in the parent-side joint frame.
    """
    _, jdata = _joint_data(robot, joint, q_joint)
    return pin.SE3(jdata.M)


def joint_motion_subspace(robot: Robot, joint: str | int, q_joint: Any) -> np.ndarray:
    """Sᵢ(qᵢ) of §3.1.2, shape ``(6, nvᵢ)``, rows [linear; angular]: Kᵢ⁻¹ K̇ᵢ = Sᵢ vᵢ in the child frame.

    Same arguments as :func:`joint_transform`. For revolute joints Sᵢ = [0; a] (unit axis a), for prismatic
    joints [a; 0], for a free-flyer the 6×6 identity (see the module docstring for the convention).
    """
    local, jdata = _joint_data(robot, joint, q_joint)
    return np.array(jdata.S, dtype=float).reshape(6, local.nv)
