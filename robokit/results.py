"""Result types that the fast layer and the textbook layer share: each defined once, here, below both.

A concept has one result type whichever layer computes it, so that a test or a benchmark can take either
(``robokit.ik.strict`` and ``robokit.textbook.ik.solve_strict`` both return a :class:`HierarchyResult`).

- :class:`IKResult`         the outcome of an inverse-kinematics solve (§4.1): ``robokit.ik.solve`` returns it,
  ``robokit.textbook.ik.solve`` a subclass that adds the error history.
- :class:`HierarchyResult`  the joint velocity chosen by a combination of tasks (§4.3) and how each level is met.
- :class:`Sampled`          what a motion sampled every ``dt`` offers (``len``, ``duration``): the base of
  ``robokit.dynamics.Trajectory`` and ``robokit.ik.TrackingResult``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["HierarchyResult", "IKResult", "Sampled"]


@dataclass(frozen=True)
class IKResult:
    """Outcome of an inverse-kinematics solve (§4.1).

    Attributes:
        success: the tolerances hold at ``q`` (and, for ``robokit.ik.solve``, ``q`` is within the joint
            limits; §4.1 and its textbook solve have no limits).
        q: the configuration found (the best over all starts when not successful), shape ``(nq,)``.
        position_error: ‖p_f(q) − p*‖ [m] over the weighted axes (NaN for an orientation target).
        rotation_error: ‖log₃(R*ᵀ R_f(q))‖ [rad], the angle of the residual rotation, over the weighted axes
            (NaN for a position target).
        iterations: trial steps taken over all starts.
        restarts: random restarts taken (0 for the textbook solve: §4.1 has one start).
        reason: why the solver stopped (``"converged"`` or the solver's other reasons).
        time_s: wall-clock time of the call [s].
        kind: ``"pose"``, ``"position"`` or ``"orientation"``.
        backend: what ran: ``"compiled"`` or ``"python"`` (``robokit.ik.solve``), ``"textbook"``.
    """

    success: bool
    q: np.ndarray
    position_error: float
    rotation_error: float
    iterations: int
    restarts: int
    reason: str
    time_s: float
    kind: str
    backend: str


@dataclass(frozen=True)
class HierarchyResult:
    """Joint velocity chosen by a combination of tasks (§4.3), and how well each level is met.

    Attributes:
        qdot: q̇ ``(nv,)`` [rad/s or m/s] (the solution x of the stacked problems).
        residuals: ‖Aₖq̇ − bₖ‖ per level ``(K,)`` (per task for the weighted sum).
        ranks: strict and HQP: the rank each level adds to the ones above (in the HQP the bounds held as
            equalities take freedom too, uncounted); weighted: the rank of each Aᵢ.
        condition: weighted: cond(H) of the normal equations H = Σ αᵢAᵢᵀAᵢ + εI (what §4.3.1's α₁ ≫ α₂ makes
            large); strict / HQP: the largest σ_max/σ_min over the projected levels AₖZₖ₋₁ (singular values
            kept).
        statuses: per level: "solved", "empty" (no rows), "no_freedom" (null space used up above), a
            ProxSuite status ("max_iter_reached", "primal_infeasible", ...), or "not_run" after a failure.
        success: every level solved (a level in conflict with the ones above is still "solved": it got the
            best it could; read its residual).
        reason: why not, or "".
        method: "weighted", "strict" or "hqp".
    """

    qdot: np.ndarray
    residuals: np.ndarray
    ranks: tuple[int, ...]
    condition: float
    statuses: tuple[str, ...]
    success: bool
    reason: str
    method: str


class Sampled:
    """A motion sampled at the times ``t`` ``(T,)`` [s]: its number of samples and its duration."""

    t: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """t[-1] − t[0] [s]."""
        return float(self.t[-1] - self.t[0])
