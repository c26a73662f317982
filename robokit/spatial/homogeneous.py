"""Rigid body transformations M ≃ (t, R) ∈ SE(3) as homogeneous matrices (§2.6.1, §2.6.2).

The fast path computes with ``pin.SE3`` (``M.rotation``, ``M.translation``, ``M.homogeneous``); arguments may
be ``pin.SE3`` or 4×4 homogeneous matrices. :func:`homogeneous` builds the 4×4 matrix itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.spatial.exp_log import as_se3

__all__ = ["act", "adjoint", "compose", "homogeneous", "se3_inverse"]


def homogeneous(R: Any, p: Any, *, project: bool = False) -> np.ndarray:
    """The 4×4 homogeneous matrix [[R, p], [0, 1]] (§2.6.2) of a rotation ``R`` (3, 3) and a translation ``p``
    (3,) [m]. For the ``pin.SE3`` object use ``pin.SE3(R, p)``; every function here accepts both.
    """
    M = np.eye(4)
    M[:3, :3] = _validate.rotation(R, project=project)
    M[:3, 3] = _validate.vector(p, 3, "p")
    return M


def se3_inverse(M: Any, *, project: bool = False) -> pin.SE3:
    """M⁻¹ = [[Rᵀ, −Rᵀ t], [0, 1]] (§2.6.2). Returns ``pin.SE3``."""
    return as_se3(M, project=project).inverse()


def compose(M1: Any, M2: Any, *, project: bool = False) -> pin.SE3:
    """M1 ∘ M2 = M1 M2 = [[R1 R2, R1 t2 + t1], [0, 1]] (§2.6.2). Returns ``pin.SE3``."""
    return as_se3(M1, "M1", project=project) * as_se3(M2, "M2", project=project)


def act(M: Any, pts: Any, *, project: bool = False) -> np.ndarray:
    """The action M(p) = R p + t (§2.6.2) on one point (3,) or on N points (N, 3) [m]; same shape out."""
    M = as_se3(M, project=project)
    pts = _validate.points(pts, "pts")
    if pts.ndim == 1:
        return M.act(pts)
    return pts @ M.rotation.T + M.translation


def adjoint(M: Any, *, project: bool = False) -> np.ndarray:
    """The adjoint (6, 6) Ad_M = [[R, [t]× R], [0, R]] acting on twists [v; w] (``pin.SE3.action``).

    It changes the frame of a twist: for ν expressed in {B} and M = ᴬM_B, Ad_M ν is the same twist in {A}.
    """
    return as_se3(M, project=project).action
