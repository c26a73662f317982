"""Type stub of the compiled core of robokit.ik.solve (robokit/ik/_lm.cpp)."""

from typing import Any

import numpy as np
import pinocchio as pin

#: The Pinocchio version whose headers the core was compiled against.
PINOCCHIO_VERSION: str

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
) -> Any: ...
def run(
    model: pin.Model,
    data: pin.Data,
    limits: Any,
    frame_id: int,
    kind: int,
    target: np.ndarray,
    weights: np.ndarray | None,
    q: np.ndarray,
    out: np.ndarray,
    it: int,
    limit: int,
    per_start: int,
    detect_stall: bool,
    remaining: float,
    position_tolerance: float,
    rotation_tolerance: float,
    damping: float,
) -> tuple[float, float, float, int, int]: ...
