"""Adapter of MuJoCo: its model of a URDF, set up to compute what Pinocchio computes, and its dynamics calls.

MuJoCo's compiler reads URDF (same masses and inertias). :func:`model` then removes what Pinocchio's RNEA and
ABA do not have: the URDF's joint damping and friction loss (passive forces) are set to 0, the armature and
gravity are Pinocchio's, and the constraints are disabled (MuJoCo turns a ``<mimic>`` — the Panda's second
finger — into an equality constraint that Pinocchio ignores). Used by ``robokit bench dynamics``
(:func:`dynamics`) and by the mink adapter (:func:`model` of the chain URDF).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import mujoco
import numpy as np

from robokit.robot import Robot

__all__ = ["Dynamics", "dynamics", "model", "version"]


def version() -> str:
    return str(mujoco.__version__)


def model(xml: str, robot: Robot) -> tuple[Any, Any]:
    """(MjModel, MjData) of the URDF ``xml``, set up to compute what Pinocchio computes for ``robot``; raises
    ``RuntimeError`` when MuJoCo's joints are not Pinocchio's (names, order, nv)."""
    m = mujoco.MjModel.from_xml_string(xml)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    if names != list(robot.model.names)[1:] or m.nv != robot.nv:
        raise RuntimeError(f"MuJoCo's joints {names} are not Pinocchio's")
    m.dof_damping[:] = 0.0  # the URDF's <dynamics damping>: a passive force Pinocchio's RNEA/ABA do not have
    m.dof_frictionloss[:] = 0.0
    m.dof_armature[:] = robot.model.armature  # 0 on the Panda
    m.opt.gravity[:] = robot.model.gravity.linear  # both (0, 0, −9.81)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT  # finger <mimic> → an equality constraint
    return m, mujoco.MjData(m)


class Dynamics(NamedTuple):
    """MuJoCo's two dynamics calls on one model, as functions of arrays (nq,), (nv,), (nv,) → (nv,)."""

    inverse: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]  #: (q, v, a) → τ, ``mj_inverse``
    forward: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]  #: (q, v, τ) → a, ``mj_forward``


def dynamics(xml: str, robot: Robot) -> Dynamics:
    """``mj_inverse`` (its position stage also runs CRBA and factorises M) and ``mj_forward`` with
    ``qfrc_applied`` = τ (CRBA and a sparse LDLᵀ solve, not ABA) on :func:`model` of ``xml``. Both write into
    one MjData and return a view of it (``qfrc_inverse``, ``qacc``), valid until the next call."""
    m, d = model(xml, robot)

    def inverse(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        d.qpos[:], d.qvel[:], d.qacc[:] = q, v, a
        mujoco.mj_inverse(m, d)
        return d.qfrc_inverse

    def forward(q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, v, tau
        mujoco.mj_forward(m, d)
        return d.qacc

    return Dynamics(inverse, forward)
