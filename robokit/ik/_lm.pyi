"""Type stub of the compiled core of robokit.ik.solve (robokit/ik/_lm.cpp)."""

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

#: The Pinocchio version whose headers the core was compiled against.
PINOCCHIO_VERSION: str
#: The interface of make_limits and search (robokit.ik._compiled expects its own number).
API_VERSION: int

def make_limits(limits: Any) -> Any:
    """A capsule of a robokit.ik.limits.JointLimits (read by attribute name)."""

def search(
    model: pin.Model,
    data: pin.Data,
    limits: Any,
    problem: Any,
    settings: Any,
    q: np.ndarray,
    draw: Callable[[], np.ndarray],
) -> tuple[float, float, int, int, int]:
    """(position error, rotation error, iterations, restarts, reason index); the answer is written into q."""
