"""Type stub of the compiled core of robokit.ik.solve (robokit/ik/_lm.cpp)."""

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

#: The Pinocchio version whose headers the core was compiled against.
PINOCCHIO_VERSION: str
#: The interface of make_limits and search (robokit.ik.solver expects its own number).
API_VERSION: int

def make_limits(
    nq: int,
    nv: int,
    vector_space: bool,
    bq: list[int],
    bv: list[int],
    lo_b: list[float],
    hi_b: list[float],
    revolute: list[bool],
    wq: list[int],
    lo_w: list[float],
    hi_w: list[float],
    uniform: bool,
    lower: list[float],
    span: list[float],
) -> Any: ...
def search(
    model: pin.Model,
    data: pin.Data,
    limits: Any,
    frame_id: int,
    kind: int,
    target: np.ndarray,
    weights: np.ndarray | None,
    q: np.ndarray,
    out: np.ndarray,
    draw: Callable[[], np.ndarray],
    seed: int,
    max_iterations: int,
    max_restarts: int,
    max_iterations_per_start: int,
    remaining: float,
    position_tolerance: float,
    rotation_tolerance: float,
    damping: float,
) -> tuple[float, float, int, int, int]: ...
