"""Tasks on the configuration itself: a posture q* (§4.3's secondary task) and joint-limit avoidance.

- :class:`PostureTask`     e = q ⊖ q* = ``pin.difference(q*, q)`` ∈ ℝ^nv, J = ∂(q ⊖ q*)/∂q (``pin.dDifference``,
                           the identity on vector-space joints).
- :class:`JointLimitTask`  pushes the joints that entered a margin near a limit back out of it.
"""

from __future__ import annotations

from dataclasses import KW_ONLY, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import configuration as checked_configuration
from robokit._validate import scalar, vector
from robokit.errors import InvalidArgument
from robokit.ik.configuration import Configuration
from robokit.ik.limits import limited_coordinates
from robokit.ik.tasks.base import Task, WeightedTask, frozen_array, gain

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["JointLimitTask", "PostureTask"]


def _configuration_vector(target: Any) -> np.ndarray:
    arr = np.asarray(target)
    if arr.ndim != 1:
        raise InvalidArgument(f"target: expected a configuration vector (nq,), received shape {arr.shape}")
    return frozen_array(vector(arr, arr.shape[0], "target"))


@dataclass(frozen=True, eq=False)
class PostureTask(WeightedTask):
    """Configuration at ``target``: e = q ⊖ q* = ``pin.difference(model, q*, q)`` ∈ ℝ^nv [rad or m].

    J = ∂(q ⊖ q*)/∂q = ``pin.dDifference(model, q*, q, ARG1)`` (nv × nv): the identity for vector-space
    joints, the inverse right Jacobian of the exponential for quaternion / unit-complex joints.

    Args:
        target: q* ``(nq,)``, checked against the robot (shape, finite, unit quaternions) when evaluated.
        gain: λ > 0 [1/s].
        weights: ``(nv,)`` ≥ 0 (checked against the robot when evaluated), or None.
    """

    target: np.ndarray

    def __post_init__(self) -> None:
        self._settle(_configuration_vector, None)

    def _target(self, configuration: Configuration) -> np.ndarray:
        return checked_configuration(configuration.robot, self.target, "target")

    def compute_error(self, configuration: Configuration) -> np.ndarray:
        return pin.difference(configuration.model, self._target(configuration), configuration.q)

    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        return pin.dDifference(configuration.model, self._target(configuration), configuration.q, pin.ARG1)


@dataclass(frozen=True, eq=False)
class JointLimitTask(Task):
    """Joint-limit avoidance: joints that entered a ``margin`` near a limit are pushed back out of it.

    Law. For every limited coordinate i (see :func:`robokit.ik.limits.limited_coordinates`) with range
    [lᵢ, uᵢ], let mᵢ = min(margin, (uᵢ − lᵢ)/2) and the safe interval Sᵢ = [lᵢ + mᵢ, uᵢ − mᵢ]. The error is
    the distance out of it,

        eᵢ(q) = qᵢ − clip(qᵢ, lᵢ + mᵢ, uᵢ − mᵢ)       (0 inside Sᵢ, < 0 near lᵢ, > 0 near uᵢ) [rad or m],

    so J = ∂e/∂q has a 1 at (i, idx_vᵢ) for the coordinates outside Sᵢ and is zero elsewhere (a zero row with
    b = 0 is the empty equation 0 = 0: inactive coordinates leave q̇ free). Then J q̇ = −gain · e gives
    ėᵢ = −gain · eᵢ: a joint inside the margin returns to the safe interval exponentially; outside the
    margin the task says nothing. It is a velocity-level task, not a guarantee: put it at the top of a
    strict hierarchy, or use the position-limit bounds of :func:`robokit.ik.hierarchy.hierarchical_qp`,
    which are hard inequalities. The row count (n_lim) does not depend on q.

    Args:
        margin: width of the avoidance zone inside each limit [rad or m], > 0.
        gain: λ > 0 [1/s].
    """

    _: KW_ONLY
    margin: float = 0.1
    gain: float = 1.0
    weights: None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "margin", scalar(self.margin, "margin", positive=True))
        object.__setattr__(self, "gain", gain(self.gain))
        if self.weights is not None:
            raise InvalidArgument("JointLimitTask: weights are not supported (each row is one joint)")

    def safe_interval(self, robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(idx_q, idx_v, lᵢ + mᵢ, uᵢ − mᵢ) of the limited coordinates, each ``(n_lim,)``."""
        iq, iv, lo, hi = limited_coordinates(robot)
        m = np.minimum(self.margin, 0.5 * (hi - lo))
        return iq, iv, lo + m, hi - m

    def compute_error(self, configuration: Configuration) -> np.ndarray:
        iq, _, lo, hi = self.safe_interval(configuration.robot)
        qi = configuration.q[iq]
        return qi - np.clip(qi, lo, hi)

    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        e = self.compute_error(configuration)
        _, iv, _, _ = self.safe_interval(configuration.robot)
        J = np.zeros((iv.size, configuration.robot.nv))
        active = np.flatnonzero(e != 0.0)
        J[active, iv[active]] = 1.0
        return J
