"""Chapter 5 (part 1) — dynamics without contacts (§5.1–5.2), on Pinocchio.

    M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + Σ_k J_kᵀ(q) f_k        (§5.2; the notes' λ_c are the f_k)

Each function computes one side or one term, validates its inputs once and calls one Pinocchio algorithm:

- :func:`inverse_dynamics`      τ from (q, q̇, q̈, f): RNEA, O(n).
- :func:`forward_dynamics`      q̈ from (q, q̇, τ, f): ABA, O(n).
- :func:`mass_matrix`           M(q): CRBA, full symmetric;  :func:`mass_matrix_inverse` M(q)⁻¹.
- :func:`coriolis_matrix`       C(q, q̇) with Ṁ − 2C skew-symmetric;  :func:`nonlinear_effects` C q̇ + G;
  :func:`gravity` G(q).
- :func:`kinetic_energy` T, :func:`potential_energy` V, :func:`mechanical_energy` T + V,
  :func:`center_of_mass`, :func:`total_mass`.
- :func:`inverse_dynamics_derivatives`, :func:`forward_dynamics_derivatives`: analytical ∂/∂q, ∂/∂q̇, ∂/∂(q̈|τ).
- :func:`semi_implicit_euler`, :func:`rk4`: one step on the manifold; :func:`simulate` the loop, returning a
  :class:`Trajectory`.

External forces f_k are ``{frame: force}`` mappings (:mod:`robokit.dynamics.forces`). The same names and
signatures with plain-numpy recursions (``inverse_dynamics`` = RNEA, ``mass_matrix`` = CRBA,
``forward_dynamics`` = ABA, ``forces=``/``reference=`` alike) live in :mod:`robokit.textbook.dynamics`, with
what only the textbook has: ``forward_dynamics_naive`` (M⁻¹(τ − C − G), O(n³)) and Lagrange's equations.
Time steps and durations are keyword-only: ``simulate(robot, q0, v0, controller, dt=…, duration=…)``.
"""

from robokit.dynamics.derivatives import forward_dynamics_derivatives, inverse_dynamics_derivatives
from robokit.dynamics.direct import forward_dynamics
from robokit.dynamics.energy import (
    center_of_mass,
    kinetic_energy,
    mechanical_energy,
    potential_energy,
    total_mass,
)
from robokit.dynamics.equations_of_motion import (
    coriolis_matrix,
    gravity,
    mass_matrix,
    mass_matrix_inverse,
    nonlinear_effects,
)
from robokit.dynamics.forces import joint_forces
from robokit.dynamics.integration import INTEGRATORS, Trajectory, rk4, semi_implicit_euler, simulate
from robokit.dynamics.inverse import inverse_dynamics

__all__ = [
    "INTEGRATORS",
    "Trajectory",
    "center_of_mass",
    "coriolis_matrix",
    "forward_dynamics",
    "forward_dynamics_derivatives",
    "gravity",
    "inverse_dynamics",
    "inverse_dynamics_derivatives",
    "joint_forces",
    "kinetic_energy",
    "mass_matrix",
    "mass_matrix_inverse",
    "mechanical_energy",
    "nonlinear_effects",
    "potential_energy",
    "rk4",
    "semi_implicit_euler",
    "simulate",
    "total_mass",
]
