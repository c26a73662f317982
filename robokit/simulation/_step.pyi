"""Type stub of the compiled step of robokit.simulation.Simulator (robokit/simulation/_step.cpp)."""

from typing import Any

import numpy as np
import pinocchio as pin

#: The Pinocchio version whose headers the step was compiled against.
PINOCCHIO_VERSION: str
#: The interface of make, reset and run (robokit.simulation._compiled expects its own number).
API_VERSION: int
#: The warm start's matching rule (robokit.simulation.simulator.WARM_RADIUS [m], cos of WARM_ANGLE).
WARM_RADIUS: float
WARM_COS: float

def make(model: pin.Model, pairs: np.ndarray, options: np.ndarray) -> Any:
    """A stepper capsule: pairs (n, 4) [collision pair, sign, joint, other joint], options (9,)."""

def reset(stepper: Any) -> None:
    """Forget the warm starts."""

def run(
    stepper: Any,
    model: pin.Model,
    data: pin.Data,
    geometry_model: pin.GeometryModel,
    geometry_data: pin.GeometryData,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    mu: np.ndarray,
    steps: int,
) -> tuple[int, int, str, float, bytes, bytes, bytes, bytes]:
    """(done, status, message, speed, states, per_step, ids, contacts): see the extension's docstring."""
