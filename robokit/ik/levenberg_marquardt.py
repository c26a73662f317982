"""One start of :func:`robokit.ik.solve`'s search in Python: Levenberg–Marquardt inside the joint limits (§4.1).

For the weighted least-squares problem of :mod:`robokit.ik.solver`, F(q) = ½‖r(q)‖², r = W e(q), with e and
J = ∂e/∂q from the task (``compute_error``, ``compute_jacobian``, ``measure`` on a
:class:`~robokit.ik.configuration.Configuration`: the only definition of them), the Gauss–Newton step of
§4.1, p* = −J⁺f with f = r, damped into Levenberg–Marquardt and kept inside the joint limits:

    δ = argmin_δ ½‖r + J_r δ‖² + ½ λ ‖δ‖²   s.t.   q_lo − q ≤ δ ≤ q_hi − q   (bounded coordinates),
    q ← q ⊕ δ = pin.integrate(model, q, δ),          J_r = W J.

Without active bounds δ = −J_rᵀ (J_r J_rᵀ + λI)⁻¹ r (one m×m Cholesky solve, m = 6 or 3). When that step
leaves the box, bounded revolute coordinates that left their range are first moved by ∓2π when that lands
inside it (same angle, same placement: the Panda's ±2.9 rad joints pass their 0.48 rad gap this way); else
the coordinates that the last box step held at a bound are held there again (δ = 0) and the others take the
damped step, which is the box QP's solution when it stays in the box and the held coordinates' multipliers
still push outwards (the KKT conditions: no QP to solve); otherwise the box QP is solved exactly
(:func:`robokit.optimization.box_qp`, H = J_rᵀJ_r + λI, g = J_rᵀr). λ follows the gain ratio
ρ = (F(q) − F(q ⊕ δ)) / (predicted decrease): accepted steps (ρ > 0) scale λ by max(1/3, 1 − (2ρ − 1)³),
rejected ones by a growing factor 2, 4, 8, … (Nielsen's schedule). A start ends when the tolerances hold,
when an accepted step lowers F by less than 10 % (a local minimum, usually against the limits, or a slow
crawl near a singularity), when no descent step exists, or after ``max_iterations_per_start``.

The compiled core (``_lm.cpp``) runs the same algorithm.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from robokit.ik import search
from robokit.ik.configuration import Configuration
from robokit.ik.limits import JointLimits
from robokit.ik.search import Settings, Start
from robokit.ik.tasks import FrameTask, OrientationTask, PositionTask
from robokit.optimization import active_set, box_qp
from robokit.robot import Robot

__all__ = ["FrameTasks", "Held", "LevenbergMarquardt"]

_perf_counter = time.perf_counter
_integrate = pin.integrate

#: A frame task of solve(): what a target and the weights make.
FrameTasks = FrameTask | PositionTask | OrientationTask

#: The coordinates the last box step left at a bound: (v indices of the free ones, of the held ones, side of
#: each held one: −1 lower, +1 upper), or None.
Held = tuple[np.ndarray, np.ndarray, np.ndarray] | None


class LevenbergMarquardt:
    """One start of the search, in Python: Levenberg–Marquardt on r = W e(q), J_r = W J(q) of the task, with
    e, J and the measured errors from the task on a :class:`Configuration` (kinematics once per q)."""

    def __init__(
        self, robot: Robot, task: FrameTasks, limits: JointLimits, settings: Settings, box_solver: str
    ) -> None:
        self.model, self.task, self.limits, self.settings = robot.model, task, limits, settings
        self.robot, self.box_solver = robot, box_solver
        w = task.weights
        self.w, self.w_rows = w, None if w is None else w[:, None]
        self.deadline = _perf_counter() + settings.time_budget
        self.eye = {k: np.eye(k) for k in {3, 6, robot.model.nv}}

    def evaluate(self, q: np.ndarray) -> tuple[Configuration, np.ndarray]:
        """(configuration, r = W e) at q."""
        configuration = Configuration(self.robot, q, check=False)
        e = self.task.compute_error(configuration)
        return configuration, (e if self.w is None else self.w * e)

    def jacobian(self, configuration: Configuration) -> np.ndarray:
        """J_r = W ∂e/∂q."""
        J = self.task.compute_jacobian(configuration)
        return J if self.w_rows is None else self.w_rows * J

    def integrate(self, q: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """q ⊕ δ (``pin.integrate``; q + δ when every joint is a vector space)."""
        return q + delta if self.limits.vector_space else _integrate(self.model, q, delta)

    def step(
        self, q: np.ndarray, r: np.ndarray, F: float, J: np.ndarray, JJ: np.ndarray, lam: float, held: Held
    ) -> tuple[np.ndarray, float, Held] | None:
        """The damped step within the limits from q (r, F = ½‖r‖², J = J_r there, JJ = JJᵀ when J has no more
        rows than columns, else JᵀJ): (q ⊕ δ, the predicted decrease F − ½‖r + J δ‖², the coordinates it
        holds at a bound), or None when the damped normal equations cannot be factorised.

        The unconstrained step when it stays in the box (after wrapping revolute coordinates by ∓2π where
        that repairs it); else the step with the coordinates that the last box step held at a bound kept
        there, when that is the box QP's solution (:meth:`held_step`); else the box QP's solution."""
        m, nv = J.shape
        if m <= nv:  # δ = −Jᵀ(JJᵀ + λI)⁻¹r: an m×m system; r + Jδ = λy
            _, y, info = dposv(JJ + lam * self.eye[m], r)
            delta = -np.dot(y, J)
            predicted = F - 0.5 * lam * lam * float(y.dot(y))
        else:  # δ = −(JᵀJ + λI)⁻¹Jᵀr
            g = np.dot(r, J)
            _, y, info = dposv(JJ + lam * self.eye[nv], g)
            delta = -y
            predicted = 0.5 * (float(y.dot(g)) + lam * float(y.dot(y)))
        if info != 0:
            return None
        qn = self.integrate(q, delta)
        limits = self.limits
        new_held: Held = None
        if limits.bq and limits.outside_box(qn) and not limits.wrap_into_box(qn):
            trial = self.held_step(q, r, F, J, lam, held) if held is not None and m <= nv else None
            if trial is not None:
                (qn, predicted), new_held = trial, held
            else:
                qn, predicted, new_held = self.box_step(q, r, J, lam, delta)
        limits.wrap(qn)
        return qn, predicted, new_held

    def held_step(
        self, q: np.ndarray, r: np.ndarray, F: float, J: np.ndarray, lam: float, held: tuple[np.ndarray, ...]
    ) -> tuple[np.ndarray, float] | None:
        """The step with the ``held`` coordinates kept at their bound (δ = 0 there), δ_F = −J_Fᵀ(J_F J_Fᵀ + λI)⁻¹r
        on the free ones, when it is the box QP's solution: it stays in the box, and the held coordinates'
        gradient λ J_pᵀ y still pushes them outwards (KKT). (q ⊕ δ, predicted decrease) or None."""
        free, fixed, side = held
        JF = J[:, free]
        _, y, info = dposv(np.dot(JF, JF.T) + lam * self.eye[J.shape[0]], r)
        if info != 0 or float((side * np.dot(y, J[:, fixed])).max()) > 0.0:
            return None
        delta = np.zeros(J.shape[1])
        delta[free] = -np.dot(y, JF)
        qn = self.integrate(q, delta)
        if self.limits.outside_box(qn):
            return None
        return qn, F - 0.5 * lam * lam * float(y.dot(y))

    def box_step(
        self, q: np.ndarray, r: np.ndarray, J: np.ndarray, lam: float, unconstrained: np.ndarray
    ) -> tuple[np.ndarray, float, Held]:
        """The box QP's step from q (:func:`robokit.optimization.box_qp`, H = JᵀJ + λI, g = Jᵀr, whose
        unconstrained minimiser is the step ``unconstrained``): (q ⊕ δ, predicted decrease, the coordinates
        it holds at a bound when some are free too)."""
        nv = J.shape[1]
        lower, upper = self.limits.step_bounds(q)
        H = np.dot(J.T, J) + lam * self.eye[nv]
        if self.box_solver == "active_set":  # the exact box QP from H⁻¹ and the unconstrained minimiser
            delta = active_set(dposv(H, self.eye[nv])[1], unconstrained, lower, upper)
        else:
            delta = box_qp(H, np.dot(r, J), lower, upper, method=self.box_solver)
        qn = self.integrate(q, delta)
        self.limits.clip(qn)  # exact, whatever the rounding
        at_lower, at_upper = delta <= lower, delta >= upper
        fixed = np.flatnonzero(at_lower | at_upper)
        held: Held = None
        if 0 < fixed.size < nv:
            held = (np.flatnonzero(~(at_lower | at_upper)), fixed, np.where(at_upper[fixed], 1.0, -1.0))
        Jd = np.dot(J, delta)
        return qn, -float(r.dot(Jd)) - 0.5 * float(Jd.dot(Jd)), held

    def run(self, q: np.ndarray, it: int, limit: int, per_start: float, detect_stall: bool) -> Start:
        """Levenberg–Marquardt from q until the tolerances hold or the start ends (see the module)."""
        S = self.settings
        measure = self.task.measure
        timed = math.isfinite(self.deadline)
        configuration, r = self.evaluate(q)
        pe, re = measure(configuration)
        F = 0.5 * float(r.dot(r))
        lam0 = lam = nu = 0.0
        run_it = slow = 0
        held: Held = None
        while True:
            # NaN (an error the task does not measure) passes; F is finite unless q is not
            if not pe > S.position_tolerance and not re > S.rotation_tolerance and math.isfinite(F):
                return Start(q, pe, re, F, it, search.START_CONVERGED)
            J = self.jacobian(configuration)
            JJ = np.dot(J, J.T) if J.shape[0] <= J.shape[1] else np.dot(J.T, J)
            if lam0 == 0.0:  # λ₀ relative to the mean of diag(JᵀJ) (the trace of JJᵀ and of JᵀJ)
                lam = lam0 = S.damping * max(float(JJ.trace()) / J.shape[1], 1e-12)
            nu = 2.0
            while True:  # trial steps, λ growing, until one lowers F
                if it >= limit:
                    return Start(q, pe, re, F, it, search.OUT_OF_ITERATIONS)
                if timed and _perf_counter() > self.deadline:
                    return Start(q, pe, re, F, it, search.OUT_OF_TIME)
                it += 1
                run_it += 1
                trial = self.step(q, r, F, J, JJ, lam, held)
                if trial is not None:
                    qn, predicted, held_n = trial
                    configuration_n, rn = self.evaluate(qn)
                    Fn = 0.5 * float(rn.dot(rn))
                    if predicted > 0.0 and Fn < F:  # accepted: gain ratio ρ > 0
                        rho = (F - Fn) / predicted
                        lam = max(lam * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), S.damping_floor * lam0)
                        slow = slow + 1 if F - Fn < S.stall_decrease * F else 0
                        q, configuration, r, F, held = qn, configuration_n, rn, Fn, held_n
                        pe, re = measure(configuration)
                        break
                    if predicted <= S.descent_floor * F:  # no descent direction within the box
                        return Start(q, pe, re, F, it, search.STALLED)
                lam *= nu
                nu *= 2.0
                if lam > S.damping_ceiling * lam0:
                    return Start(q, pe, re, F, it, search.STALLED)
            if detect_stall and slow >= S.stall_steps:
                return Start(q, pe, re, F, it, search.STALLED)
            if run_it >= per_start:
                return Start(q, pe, re, F, it, search.START_CAP)
