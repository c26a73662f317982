"""Type stub of the compiled core of robokit.control.solve (robokit/control/_ddp.cpp)."""

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

#: The Pinocchio version whose headers the core was compiled against.
PINOCCHIO_VERSION: str
#: The interface of solve (robokit.control._compiled expects its own number).
API_VERSION: int

def solve(
    model: pin.Model,
    knots: Sequence[tuple[float, int, np.ndarray | None, np.ndarray | None, Sequence[Any]]],
    index: Sequence[int],
    terminal: Sequence[tuple[int, int, np.ndarray, np.ndarray]],
    actuation: np.ndarray | None,
    x0: np.ndarray,
    settings: tuple[int, float, float, float, float, float, float, float, float, int],
    line_search: np.ndarray,
    variant: int,
    xs: np.ndarray,
    us: np.ndarray,
    K: np.ndarray,
    report: Callable[[int, float], Any] | None,
) -> tuple[float, int, bool, int, float, bytes]:
    """(cost, iterations, converged, reason code, feasibility, history bytes); xs and us receive the answer,
    K the gains."""
