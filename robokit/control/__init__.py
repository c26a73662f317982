"""Chapter 8 — optimal control and trajectory optimisation (§6.3.3, §8), on Chapter 5's dynamics.

    min_{x, u}  Σ_{t<T} Δt ℓ_t(x_t, u_t) + ℓ_T(x_T)   s.t.  x_0 = x̂_0,  x_{t+1} = f_t(x_t, u_t)  (,  u⁻ ≤ u_t ≤ u⁺)

§6.3.3 calls this trajectory optimisation, or local planning: from a guess, a local optimum of the motion
("it does not guarantee to explore all the homotopy classes"); the methods it names, DDP and iLQR, are here,
with the feasibility-driven and box-constrained variants and the LQR they generalise.

- States on the robot's manifold (:mod:`~robokit.control.state`): x = (q, v), variations in ℝ²ⁿᵛ.
- Dynamics (:mod:`~robokit.control.dynamics`): :class:`ForwardDynamics` (ABA with Euler or RK4 and their
  analytical derivatives; an actuation matrix for under-actuated robots), :class:`LinearDynamics`.
- Costs (:mod:`~robokit.control.costs`): state, control, frame placement / translation / velocity, CoM, joint
  and control limits, collision distance, periodic state — each a weighted residual ½ w ‖r‖²_a.
- Problems (:mod:`~robokit.control.problem`): :class:`Knot`, :class:`ShootingProblem`; ready-made ones in
  :mod:`robokit.control.problems`.
- Solvers: :func:`solve` (:mod:`~robokit.control.solve`) with ``solver="fddp" | "ddp" | "ilqr" |
  "box_ddp"``, the classes :class:`FDDP`, :class:`DDP`, :class:`ILQR`, :class:`BoxDDP` of
  :mod:`~robokit.control.ddp` with the same :class:`SolverOptions`, one :class:`~robokit.results.OCPResult`;
  :func:`lqr` (finite and infinite horizon).
- :class:`MPC` (:mod:`~robokit.control.mpc`): receding-horizon control closed around ``dynamics.simulate``.

The textbook iLQR (plain loops, the derivation step by step) is :func:`robokit.textbook.control.solve`.
"""

from robokit.control import problems
from robokit.control._compiled import BACKENDS, COMPILED_CORE
from robokit.control.costs import (
    COSTS,
    CollisionCost,
    CoMPositionCost,
    ControlCost,
    ControlLimitCost,
    Cost,
    FramePlacementCost,
    FrameTranslationCost,
    FrameVelocityCost,
    JointLimitCost,
    PeriodicStateCost,
    StateCost,
)
from robokit.control.ddp import DDP, FDDP, ILQR, BoxDDP, Solver
from robokit.control.dynamics import INTEGRATORS, Dynamics, ForwardDynamics, LinearDynamics
from robokit.control.lqr import lqr, riccati
from robokit.control.mpc import MPC, MPCResult
from robokit.control.options import SolverOptions
from robokit.control.problem import Knot, ShootingProblem
from robokit.control.solve import SOLVERS, initial_guess, quasi_static, solve
from robokit.control.state import MultibodyState, State, VectorState
from robokit.results import OCPResult

__all__ = [
    "BACKENDS",
    "COMPILED_CORE",
    "COSTS",
    "DDP",
    "FDDP",
    "ILQR",
    "INTEGRATORS",
    "MPC",
    "SOLVERS",
    "BoxDDP",
    "CoMPositionCost",
    "CollisionCost",
    "ControlCost",
    "ControlLimitCost",
    "Cost",
    "Dynamics",
    "ForwardDynamics",
    "FramePlacementCost",
    "FrameTranslationCost",
    "FrameVelocityCost",
    "JointLimitCost",
    "Knot",
    "LinearDynamics",
    "MPCResult",
    "MultibodyState",
    "OCPResult",
    "PeriodicStateCost",
    "ShootingProblem",
    "Solver",
    "SolverOptions",
    "State",
    "StateCost",
    "VectorState",
    "initial_guess",
    "lqr",
    "problems",
    "quasi_static",
    "riccati",
    "solve",
]
