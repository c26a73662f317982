"""Analytical derivatives of inverse and direct dynamics (Pinocchio's recursive algorithms, O(n²)).

Derivatives with respect to q are taken along the tangent space, as everywhere in robokit:
∂f/∂q · δq = d/dε f(q ⊕ ε δq) at ε = 0 (so they are ``(nv, nv)`` even when nq > nv). With external forces
(only ``reference="local"``), the forces are held fixed in their frames: a world-fixed force changes its
local expression with q, a term these derivatives do not contain.

- :func:`inverse_dynamics_derivatives`   (∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈ = M(q)).
- :func:`forward_dynamics_derivatives`   (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M(q)⁻¹).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import reference_frame
from robokit._validate import all_finite, configuration, tangent
from robokit.dynamics.equations_of_motion import raise_singular, unsupported
from robokit.dynamics.forces import Forces, in_joint_frames, resolve
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot


def _local_forces(robot: Robot, q: np.ndarray, forces: Forces, reference: Any) -> list[pin.Force]:
    if reference_frame(reference) != pin.ReferenceFrame.LOCAL:
        raise InvalidArgument(
            f"reference: the derivatives take forces fixed in their frames only (reference='local'), "
            f"received {reference!r}: the local expression of a world-fixed force depends on q, which "
            "Pinocchio's derivatives do not differentiate"
        )
    return in_joint_frames(robot, q, resolve(robot, forces), pin.ReferenceFrame.LOCAL)


def inverse_dynamics_derivatives(
    robot: Robot, q: Any, v: Any, a: Any, *, forces: Forces | None = None, reference: Any = "local"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈) of τ = RNEA(q, q̇, q̈, f), each ``(nv, nv)`` (new arrays); ∂τ/∂q̈ = M(q).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad inputs. InvalidArgument: ``reference``
        other than ``"local"`` when forces are given.
    """
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    a = tangent(robot, a, "a")
    model, data = robot.model, robot.data
    try:
        if forces is None:
            reference_frame(reference)  # a bad reference is an error even without forces
            out = pin.computeRNEADerivatives(model, data, q, v, a)
        else:
            out = pin.computeRNEADerivatives(model, data, q, v, a, _local_forces(robot, q, forces, reference))
    except RuntimeError as exc:
        raise unsupported(exc) from exc
    return out[0].copy(), out[1].copy(), out[2].copy()  # the tuple aliases data.dtau_dq, data.dtau_dv, data.M


def forward_dynamics_derivatives(
    robot: Robot, q: Any, v: Any, tau: Any, *, forces: Forces | None = None, reference: Any = "local"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ) of q̈ = ABA(q, q̇, τ, f), each ``(nv, nv)`` (new arrays); ∂q̈/∂τ = M(q)⁻¹.

    Always called with the state (``computeABADerivatives(model, data)`` alone gives wrong results).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad inputs. InvalidArgument: ``reference``
        other than ``"local"`` when forces are given. SingularMassMatrix: M(q) is singular.
    """
    q = configuration(robot, q)
    v = tangent(robot, v, "v")
    tau = tangent(robot, tau, "tau")
    model, data = robot.model, robot.data
    try:
        if forces is None:
            reference_frame(reference)  # a bad reference is an error even without forces
            out = pin.computeABADerivatives(model, data, q, v, tau)
        else:
            fext = _local_forces(robot, q, forces, reference)
            out = pin.computeABADerivatives(model, data, q, v, tau, fext)
    except RuntimeError as exc:
        raise unsupported(exc) from exc
    if not all_finite(out[2]):
        raise_singular(robot, q)
    return out[0].copy(), out[1].copy(), out[2].copy()  # the tuple aliases data.ddq_dq, ddq_dv, Minv
