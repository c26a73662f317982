"""Joints as maps Kᵢ : Qᵢ → SE(3) with motion subspaces Sᵢ (§3.1.1, §3.1.2).

What you will see: for each joint of the planar 3R arm and for the free-flyer root of the cube, the joint
placement Kᵢ(qᵢ), its motion subspace Sᵢ, and the check that Kᵢ(qᵢ)⁻¹ Kᵢ(qᵢ ⊕ ε) ≈ exp₆(Sᵢ ε): Sᵢ q̇ᵢ is the
joint's velocity. The revolute joint of the notes (§3.1.1) is a rotation about z; the planar arm's joints turn
about y, so their Sᵢ is [0 0 0 0 1 0]ᵀ.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args

import robokit
from robokit import kinematics


def main() -> None:
    parse_args(__doc__)
    np.set_printoptions(precision=4, suppress=True)
    rng = np.random.default_rng(0)
    for name, joint in (("planar_3r", "joint2"), ("free_cube", "root_joint")):
        robot = robokit.load(name)
        jm = robot.model.joints[robot.joint_id(joint)]
        q = robot.random_configuration(rng)
        qj = q[jm.idx_q : jm.idx_q + jm.nq]
        K = kinematics.joint_transform(robot, joint, qj)
        S = kinematics.joint_motion_subspace(robot, joint, qj)
        print(f"\n{name} / {joint} ({jm.shortname()}, nq={jm.nq}, nv={jm.nv})")
        print("K(q) =\n", K.homogeneous)
        print("S(q) =\n", S)
        eps = 1e-7 * rng.normal(size=jm.nv)
        q2 = pin.integrate(robot.model, q, np.pad(eps, (jm.idx_v, robot.nv - jm.idx_v - jm.nv)))
        K2 = kinematics.joint_transform(robot, joint, q2[jm.idx_q : jm.idx_q + jm.nq])
        err = np.linalg.norm(pin.log6(K.actInv(K2)).vector - S @ eps) / np.linalg.norm(eps)
        print(f"‖log₆(K(q)⁻¹ K(q ⊕ ε)) − S ε‖ / ‖ε‖ = {err:.1e}")


if __name__ == "__main__":
    main()
