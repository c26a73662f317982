"""The centre-of-mass task: e = c(q) − c* ∈ ℝ³ (world), J = J_c(q) (``pin.jacobianCenterOfMass``)."""

from __future__ import annotations

from dataclasses import KW_ONLY, dataclass

import numpy as np

from robokit._validate import vector
from robokit.ik.configuration import Configuration
from robokit.ik.tasks.base import WeightedTask, frozen_array

__all__ = ["ComTask"]


@dataclass(frozen=True, eq=False)
class ComTask(WeightedTask):
    """Centre of mass at ``target``: e = c(q) − c* ∈ ℝ³ [m], world frame; J = J_c(q), ċ = J_c q̇.

    Args:
        target: c* ``(3,)`` [m].
        gain: λ > 0 [1/s].
        velocity: ċ* ``(3,)`` [m/s], or None.
        weights: ``(3,)`` ≥ 0 on the world axes, or None.
    """

    target: np.ndarray
    _: KW_ONLY
    velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._settle(lambda c: frozen_array(vector(c, 3, "target")), 3, "velocity")

    def compute_error(self, configuration: Configuration) -> np.ndarray:
        return configuration.com() - self.target

    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        return configuration.com_jacobian()

    def compute_feedforward(self, configuration: Configuration) -> np.ndarray | None:
        return self.velocity
