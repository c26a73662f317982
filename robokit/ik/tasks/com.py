"""The centre-of-mass task: e = c(q) − c* ∈ ℝ³ (world), J = J_c(q) (``pin.jacobianCenterOfMass``)."""

from __future__ import annotations

from dataclasses import KW_ONLY, dataclass
from typing import Any

import numpy as np

from robokit._validate import vector
from robokit.ik.configuration import Configuration
from robokit.ik.tasks.base import Task, frozen_array, gain, optional_vector, target_first, weights

__all__ = ["ComTask"]


@dataclass(frozen=True, eq=False)
class ComTask(Task):
    """Centre of mass at ``target``: e = c(q) − c* ∈ ℝ³ [m], world frame; J = J_c(q), ċ = J_c q̇.

    Args:
        target: c* ``(3,)`` [m].
        gain: λ > 0 [1/s].
        velocity: ċ* ``(3,)`` [m/s], or None.
        weights: ``(3,)`` ≥ 0 on the world axes, or None.
    """

    target: np.ndarray
    _: KW_ONLY
    gain: float = 1.0
    velocity: np.ndarray | None = None
    weights: Any = None  # any (m,) array-like; a read-only array (or None) once built

    def __post_init__(self) -> None:
        target_first("ComTask", self.target, "ComTask(target, *, gain=…)")
        object.__setattr__(self, "target", frozen_array(vector(self.target, 3, "target")))
        object.__setattr__(self, "gain", gain(self.gain))
        object.__setattr__(self, "velocity", optional_vector(self.velocity, 3, "velocity"))
        object.__setattr__(self, "weights", weights(self.weights, 3))

    def compute_error(self, configuration: Configuration) -> np.ndarray:
        return configuration.com() - self.target

    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        return configuration.com_jacobian()

    def compute_feedforward(self, configuration: Configuration) -> np.ndarray | None:
        return self.velocity
