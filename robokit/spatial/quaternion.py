"""Unit quaternions ε = (ε1, ε2, ε3, ε4) = (x, y, z, w) ↔ rotation matrices (§2.3.2).

Coefficient order (x, y, z, w), see the package docstring. ``q`` and ``-q`` are the same rotation;
:func:`matrix_to_quat` returns the representative with w ≥ 0 (tie-break at w = 0 in
:func:`~robokit._conventions.canonical_quaternion`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import canonical_quaternion, unit_vector

__all__ = ["matrix_to_quat", "quat_to_matrix"]


def quat_to_matrix(quat: Any, *, normalize: bool = False) -> np.ndarray:
    """The rotation R_ε (3, 3) of a unit quaternion ``quat`` = (x, y, z, w) (§2.3.2).

    Raises :class:`~robokit.errors.InvalidConfiguration` if |‖quat‖ − 1| > 1e-6, unless ``normalize=True``
    (then any non-zero quaternion is rescaled first). A quaternion within the tolerance is rescaled too.
    """
    return pin.Quaternion(unit_vector(quat, 4, "quat", normalize)).matrix()


def matrix_to_quat(R: Any, *, project: bool = False) -> np.ndarray:
    """The unit quaternion (x, y, z, w) (4,) of a rotation ``R`` (§2.3.2), with w ≥ 0.

    Robust for every rotation, angle π included (Pinocchio/Eigen pick the largest of w², x², y², z² first).
    ``project=True`` replaces a matrix that is not quite a rotation by the nearest one.
    """
    c = pin.Quaternion(_validate.rotation(R, project=project)).coeffs()  # a read-only view
    return canonical_quaternion(c / np.sqrt(c @ c))
