"""The hat map w ↦ [w]× onto so(3) and the elementary rotations R_X, R_Y, R_Z (§2.3.1, §2.4)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import scalar

__all__ = ["rot_x", "rot_y", "rot_z", "skew", "unskew"]


def skew(w: Any) -> np.ndarray:
    """The skew-symmetric matrix ŵ = [w]× of ``w`` (3,), so that ŵ x = w × x (§2.4). Returns (3, 3)."""
    return pin.skew(_validate.vector(w, 3, "w"))


def unskew(W: Any) -> np.ndarray:
    """The vector w (3,) of a matrix W = ŵ of so(3) (§2.4), the inverse of :func:`skew`.

    Fast path: W is not checked for skew-symmetry (that costs more than the call itself); the result is the
    vector of the skew-symmetric part ½(W − Wᵀ). ``robokit.textbook.spatial.unskew`` checks and raises.
    """
    return pin.unSkew(_validate.matrix(W, (3, 3), "W"))


def rot_x(angle: Any) -> np.ndarray:
    """Elementary rotation R_X(γ) about the x axis by ``angle`` [rad] (§2.3.1). Returns (3, 3)."""
    return pin.rpy.rpyToMatrix(scalar(angle), 0.0, 0.0)


def rot_y(angle: Any) -> np.ndarray:
    """Elementary rotation R_Y(β) about the y axis by ``angle`` [rad] (§2.3.1). Returns (3, 3)."""
    return pin.rpy.rpyToMatrix(0.0, scalar(angle), 0.0)


def rot_z(angle: Any) -> np.ndarray:
    """Elementary rotation R_Z(α) about the z axis by ``angle`` [rad] (§2.3.1). Returns (3, 3)."""
    return pin.rpy.rpyToMatrix(0.0, 0.0, scalar(angle))
