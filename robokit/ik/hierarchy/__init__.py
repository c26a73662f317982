"""Exploiting redundancy (§4.3): several tasks Aᵢ q̇ = bᵢ solved together, relaxed or strictly prioritised.

Three ways to combine the tasks of :mod:`robokit.ik.tasks` (x = q̇ ∈ ℝ^nv throughout):

- :func:`weighted` — the relaxed approach of §4.3.1: min_x Σᵢ αᵢ ‖Aᵢx − bᵢ‖² + ε‖x‖². The regularisation
  ε (``regularization``, default 1e-9) only picks the least-norm x when the stacked Aᵢ do not have full
  column rank. It does not prioritise: a higher-weight task is only *favoured*, and making α₁/α₂ large
  enough to keep it grows the condition number of H = Σ αᵢAᵢᵀAᵢ + εI like α₁/α₂ (§4.3.1's warning).
- :func:`strict` — the strict approach of §4.3.2 for any number of levels, by null-space projection. The
  notes' two-level formula x* = A₁⁺b₁ + (I − A₁⁺A₁) Ã₂⁺ b̃₂, Ã₂ = A₂(I − A₁⁺A₁), b̃₂ = b₂ − A₂A₁⁺b₁,
  extends level by level (Siciliano & Slotine's recursion):

      x₀ = 0,  P₀ = I,
      xₖ = xₖ₋₁ + (AₖPₖ₋₁)⁺ (bₖ − Aₖxₖ₋₁),        Pₖ = Pₖ₋₁ − (AₖPₖ₋₁)⁺(AₖPₖ₋₁)          (eq. 4.3.2′)

  (P₁ = I − A₁⁺A₁, and level 2 is the notes' formula). Pₖ is the orthogonal projector onto
  ker A₁ ∩ … ∩ ker Aₖ; robokit keeps an orthonormal basis Zₖ of that space instead (Pₖ = ZₖZₖᵀ, and
  (AₖZₖ₋₁Zₖ₋₁ᵀ)⁺ = Zₖ₋₁(AₖZₖ₋₁)⁺), read from the SVD of AₖZₖ₋₁: singular values below
  ``rank_tolerance`` · σ_max(Aₖ) count as zero (rank-aware: a level that is partly or wholly in conflict
  with the levels above gets only the directions that are left). With ``damping`` λ > 0 the pseudo-inverse
  is damped, σ/(σ² + λ²): bounded velocities near algorithmic singularities, at the price of a level no
  longer being solved exactly.
- :func:`hierarchical_qp` — the same hierarchy with inequalities (joint position limits turned into bounds
  on q̇ over one step dt, velocity limits), solved level by level with ProxSuite (``proxqp.dense``):

      level k:  min_x ½‖Aₖx − bₖ‖² (+ ½λ²‖x − xₖ₋₁*‖²)   s.t.  Aⱼ x = Aⱼ xₖ₋₁*  (j < k),   l ≤ x ≤ u,

  then a last level min ½‖x‖² on what freedom remains. Since each level's objective is strictly convex in
  Aₖx, all its minimisers share Aₖx*, so these equalities (the slack formulation with the optimal slacks
  kept fixed), together with the bounds whose multiplier is non-zero (held as equalities below, see
  :func:`solve_hqp`), describe exactly the optimal set of the levels above. The stacked equalities are
  compressed to an orthonormal basis of their row space (the same SVD as :func:`strict`). Without
  inequalities the result equals :func:`strict` (both give the least-norm lexicographic optimum).

:func:`solve_weighted`, :func:`solve_strict` and :func:`solve_hqp` do the same on plain arrays (each level
one (A, b) pair), for users who build their own matrices. :func:`step` integrates q̇ on the manifold.

Every function on (robot, q) builds one :class:`~robokit.ik.configuration.Configuration` and evaluates all the
tasks of all the levels on it: the kinematics run once per q, however many tasks. The modules:
:mod:`~robokit.ik.hierarchy.common` (the result, the input checks, :func:`stack`, :func:`step`),
:mod:`~robokit.ik.hierarchy.weighted` (§4.3.1), :mod:`~robokit.ik.hierarchy.strict` (§4.3.2),
:mod:`~robokit.ik.hierarchy.qp` (the hierarchical QP); the bounds on q̇ are in :mod:`robokit.ik.bounds`.
"""

from __future__ import annotations

from robokit.ik.bounds import velocity_bounds
from robokit.ik.hierarchy.common import RANK_TOLERANCE, HierarchyResult, stack, stack_terms, step
from robokit.ik.hierarchy.qp import QP_TOLERANCE, hierarchical_qp, solve_hqp
from robokit.ik.hierarchy.strict import solve_strict, strict
from robokit.ik.hierarchy.weighted import solve_weighted, weighted

__all__ = [
    "QP_TOLERANCE",
    "RANK_TOLERANCE",
    "HierarchyResult",
    "hierarchical_qp",
    "solve_hqp",
    "solve_strict",
    "solve_weighted",
    "stack",
    "stack_terms",
    "step",
    "strict",
    "velocity_bounds",
    "weighted",
]
