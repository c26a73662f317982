"""The simulator of §7's introduction — detect → resolve → integrate — with the contact models of §5.3–5.5.

- :class:`Simulator`  ``Simulator(robot, model="ncp" | "relaxed" | "soft" | "bilateral", dt=...)``:
  ``step(tau)``, ``run(q0, v0, duration, controller)`` → :class:`SimulationResult` (q, v, τ, the contacts and
  their forces per step, solver iterations and residuals, success and reason).
- :mod:`.scenes`      ready scenes, each ``(robot, q0, v0)``: ``cube_drop``, ``box_on_incline``, ``boxes(n)``,
  ``solo12_standing``, ``pendulum_wall``.

Example::

    from robokit.simulation import Simulator, scenes

    robot, q0, v0 = scenes.cube_drop(height=0.3)
    result = Simulator(robot, dt=2e-3).run(q0, v0, duration=0.5)
    result.q[-1][2]          # 0.05: the cube rests on the floor, its centre half a side up
"""

from __future__ import annotations

from robokit.simulation import scenes
from robokit.simulation.simulator import (
    MODELS,
    SOLVERS,
    ContactPoints,
    SimulationResult,
    Simulator,
    SimulatorOptions,
    StepResult,
)

__all__ = [
    "MODELS",
    "SOLVERS",
    "ContactPoints",
    "SimulationResult",
    "Simulator",
    "SimulatorOptions",
    "StepResult",
    "scenes",
]
