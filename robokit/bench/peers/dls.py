"""The baseline the issue names: a plain damped-least-squares loop on raw Pinocchio (no peer: always there).

    δ = −Jᵀ(J Jᵀ + λ I)⁻¹ e,  e = log₆(M*⁻¹ K(q)) ∈ ℝ⁶ (LOCAL),  J = Jlog₆ · J_LOCAL,  q ← clamp(q ⊕ δ)

λ = :data:`DAMPING`, full steps, clamped into the box of the position limits — its only limit handling, which
stalls it against a limit —, restarted from the problem's shared restart configurations within the budget
of the loops written here (:func:`robokit.bench.ik.with_restarts`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robokit.bench.ik import Outcome, Prepared, Problem, descend, with_restarts

__all__ = ["DAMPING", "make_solver", "solve"]

#: λ of δ = −Jᵀ(J Jᵀ + λ I)⁻¹ e.
DAMPING = 1e-6


def solve(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    target: pin.SE3,
    q0: np.ndarray,
    restarts: np.ndarray | None = None,
    *,
    damping: float = DAMPING,
    max_iterations: int | None = None,
    max_total_iterations: int | None = None,
) -> Outcome:
    """The DLS loop (§4.1 with damping) from q0 (nq,), then from each row of ``restarts`` (R, nq), until both
    tolerances of the verdict hold, at most ``max_iterations`` steps per start
    (:data:`~robokit.bench.ik.MAX_ITERATIONS`) and ``max_total_iterations`` in all
    (:data:`~robokit.bench.ik.MAX_TOTAL_ITERATIONS`). Raw Pinocchio calls only, on ``data``."""
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    eye = damping * np.eye(6)

    def attempt(q: np.ndarray, budget: int) -> tuple[np.ndarray, int, bool]:
        state = [q]

        def pose() -> pin.SE3:
            pin.framesForwardKinematics(model, data, state[0])
            return data.oMf[frame_id]

        def step() -> None:  # right after pose(): data holds K(q)
            dM = target.actInv(data.oMf[frame_id])
            J = pin.Jlog6(dM) @ pin.computeFrameJacobian(model, data, state[0], frame_id, pin.LOCAL)
            delta = -J.T @ np.linalg.solve(J @ J.T + eye, pin.log6(dM).vector)
            state[0] = np.clip(pin.integrate(model, state[0], delta), lo, hi)

        return descend(pose, step, lambda: state[0], target, budget)

    restarts = np.empty((0, model.nq)) if restarts is None else restarts
    return with_restarts(attempt, q0, restarts, per_start=max_iterations, total=max_total_iterations)


def make_solver(problem: Problem, rng: np.random.Generator | None = None) -> Prepared:
    """:func:`solve` on ``problem``'s targets, starts and restarts (``rng`` unused: nothing to check)."""
    model = problem.robot.model
    data = model.createData()

    def solve_target(i: int) -> Outcome:
        return solve(
            model, data, problem.frame_id, problem.targets[i], problem.starts[i], problem.restarts[i]
        )

    return Prepared(
        solve_target,
        f"dls = the DLS loop on raw Pinocchio (λ = {DAMPING:g}, steps clamped into the limits)",
    )
