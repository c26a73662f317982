"""Exponential and logarithm maps of SO(3) and SE(3) and their right Jacobians (§2.4, §2.5, §2.6.3).

Twists ν = [v; w] are [linear; angular] (Pinocchio's order). The Jacobians are the *right* Jacobians that
Pinocchio defines, i.e. perturbations on the right, in the local frame:

- ``exp3(w + δ) ≈ exp3(w) · exp3(jexp3(w) δ)``,   ``log3(R · exp3(δ)) ≈ log3(R) + jlog3(R) δ``,
- ``exp6(ν + δ) ≈ exp6(ν) · exp6(jexp6(ν) δ)``,   ``log6(M · exp6(δ)) ≈ log6(M) + jlog6(M) δ``.

SE(3)-valued results are ``pin.SE3``; SE(3) arguments may be ``pin.SE3`` or 4×4 homogeneous matrices.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import rotation_vector

__all__ = ["exp3", "exp6", "jexp3", "jexp6", "jlog3", "jlog6", "log3", "log6"]


#: ``M`` (``pin.SE3`` or 4×4) as a ``pin.SE3`` whose rotation block is checked (or projected).
as_se3 = _validate.se3


def exp3(w: Any) -> np.ndarray:
    """exp: so(3) → SO(3) (§2.4, eq. 2.4.1): the rotation (3, 3) of the rotation vector ``w`` (3,) [rad]."""
    return pin.exp3(rotation_vector(w, 3, "w"))


def log3(R: Any, *, project: bool = False) -> np.ndarray:
    """log: SO(3) → so(3) (§2.5): the rotation vector w (3,) with ‖w‖ ∈ [0, π] and exp3(w) = R.

    At ‖w‖ = π both w and −w are logarithms. ``project=True`` first replaces ``R`` by the nearest rotation.
    Pinocchio 4.1 is accurate to ~1e-15 except just below π (errors up to ~4e-11 near ‖w‖ = π − 3.5e-3).
    """
    return pin.log3(_validate.rotation(R, project=project))


def exp6(nu: Any) -> pin.SE3:
    """exp: se(3) → SE(3) (§2.6.3) of the twist ``nu`` = [v; w] (6,) ([m], [rad]). Returns ``pin.SE3``."""
    return pin.exp6(rotation_vector(nu, 6, "nu"))


def log6(M: Any, *, project: bool = False) -> np.ndarray:
    """log: SE(3) → se(3) (§2.6.3): the twist [v; w] (6,) with ‖w‖ ∈ [0, π] and exp6([v; w]) = M."""
    return pin.log6(as_se3(M, project=project)).vector


def jexp3(w: Any) -> np.ndarray:
    """Right Jacobian (3, 3) of exp3 at ``w`` (3,): exp3(w + δ) ≈ exp3(w) exp3(jexp3(w) δ)."""
    return pin.Jexp3(rotation_vector(w, 3, "w"))


def jlog3(R: Any, *, project: bool = False) -> np.ndarray:
    """Right Jacobian (3, 3) of log3 at ``R``: log3(R exp3(δ)) ≈ log3(R) + jlog3(R) δ.

    It is the inverse of jexp3(log3 R).
    """
    return pin.Jlog3(_validate.rotation(R, project=project))


def jexp6(nu: Any) -> np.ndarray:
    """Right Jacobian (6, 6) of exp6 at ``nu`` = [v; w]: exp6(ν + δ) ≈ exp6(ν) exp6(jexp6(ν) δ).

    Pinocchio 4.1 loses up to 6 digits for 1e-4 < ‖w‖ < 1e-2 (the textbook version does not).
    """
    return pin.Jexp6(rotation_vector(nu, 6, "nu"))


def jlog6(M: Any, *, project: bool = False) -> np.ndarray:
    """Right Jacobian (6, 6) of log6 at ``M``: log6(M exp6(δ)) ≈ log6(M) + jlog6(M) δ.

    It is the inverse of jexp6(log6 M). Pinocchio 4.1 loses up to 6 digits for 1e-4 < ‖w‖ < 1e-2 (the
    textbook version does not); see ``tests/spatial/test_spatial_exp_log.py``.
    """
    return pin.Jlog6(as_se3(M, project=project))
