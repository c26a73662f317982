"""Differential dynamic programming and its variants (§6.3.3, §8): iLQR, DDP, FDDP and box-DDP.

One iteration linearises the dynamics and takes a quadratic model of the costs along the current trajectory
(x̄, ū), solves that linear-quadratic problem by a backward Riccati sweep of the value function V_t(δx) =
½ δxᵀ P_t δx + p_tᵀ δx, and moves along its solution by a forward rollout with a line search on α:

    Q_x = ℓ_x + F_xᵀ g,   Q_u = ℓ_u + F_uᵀ g,          g = p_{t+1} + P_{t+1} f̄_{t+1}   (f̄: the gap, below)
    Q_xx = ℓ_xx + F_xᵀ P_{t+1} F_x,   Q_ux = F_uᵀ P_{t+1} F_x,   Q_uu = ℓ_uu + F_uᵀ P_{t+1} F_u (+ μ I)
    δu = k + K δx,   k = −Q_uu⁻¹ Q_u,   K = −Q_uu⁻¹ Q_ux
    p_t = Q_x + Kᵀ(Q_uu k + Q_u) + Q_uxᵀ k,   P_t = Q_xx + Kᵀ Q_uu K + Kᵀ Q_ux + Q_uxᵀ K

- ``ilqr``  [Li, Todorov 2004]: Gauss–Newton — first-order dynamics, the costs' Gauss–Newton Hessians;
  single shooting (the trajectory is always a rollout of the controls).
- ``ddp``   [Jacobson, Mayne 1970]: iLQR plus the dynamics' second-order terms Σᵢ gᵢ ∇²fᵢ in Q
  (:meth:`robokit.control.dynamics.Dynamics.hessian_product`).
- ``fddp``  [Mastalli et al. 2020]: feasibility-driven DDP on the multiple-shooting problem: the states are
  variables too, the gaps f̄_{t+1} = f(x̄_t, ū_t) ⊖ x̄_{t+1} and f̄_0 = x̂_0 ⊖ x̄_0 enter the backward pass, and the
  forward pass keeps (1 − α) of each, x_{t+1} = f(x_t, u_t) ⊕ (α − 1) f̄_{t+1}: a full step closes them all and
  any warm start (an infeasible guess of the states) can be used.
- ``box_ddp`` [Tassa, Mansard, Todorov 2014]: control bounds u⁻ ≤ u ≤ u⁺ (the knots' ``lower``/``upper``):
  k is the box-QP of Q's u-block solved by projected Newton, the rows of K and of Q_u of the clamped controls
  are zero, the rollout clamps u; on top of FDDP's gaps (the box QPs once the gaps are closed), so infeasible
  warm starts work here too (Crocoddyl's BoxFDDP).

The model of the cost change at step α is ΔJ(α) ≈ α Δ₁ + ½ α² Δ₂ with Δ₁ = Σ kᵀQ_u and Δ₂ = Σ kᵀQ_uu k on a
feasible trajectory; with gaps, FDDP's model [Mastalli et al. 2020] adds Σ (p_t + P_t f̄_t)ᵀ f̄_t to Δ₁ and
−Σ f̄_tᵀ P_t f̄_t to Δ₂, and corrects both by how far the trial moved along the gaps, δv = Σ f̄_tᵀ P_t (x_t ⊖ x̄_t):
Δ₁ − δv, Δ₂ + 2 δv (Crocoddyl's ``expectedImprovement``). A
step is taken when the cost decreases by at least ``accept`` × the predicted decrease (or, while the trajectory
is infeasible and closing its gaps is predicted to raise the cost, when it rises by at most twice as much); μ (Levenberg–Marquardt on Q_uu)
(added to Q_uu and to P_t, as Crocoddyl does) grows ×``regularization_factor`` when Q_uu is not positive definite,
no step is taken or the step is at most ``small_step``, and shrinks after a step α > ½. The solve stops, converged, when the trajectory is feasible and the predicted change of a full step,
|ΔJ(1)| = |Δ₁ + ½ Δ₂|, is below ``tolerance`` (Crocoddyl's test).
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np

from robokit._validate import all_finite
from robokit.control.options import SolverOptions
from robokit.control.problem import Derivatives, ShootingProblem
from robokit.errors import InvalidArgument
from robokit.optimization import projected_newton
from robokit.results import OCPResult

__all__ = ["DDP", "FDDP", "ILQR", "SOLVER_CLASSES", "BoxDDP", "Solver"]


def _held(xs: np.ndarray) -> np.ndarray:
    """``xs`` with each non-finite row replaced by the last finite one before it (the diverged tail of a
    rollout held at its last finite state): an OCPResult never carries NaN states."""
    out = xs.copy()
    for t in range(1, len(out)):
        if not np.all(np.isfinite(out[t])):
            out[t] = out[t - 1]
    return out


class Solver:
    """The DDP family's loop (module docstring); the subclasses set the variant's switches."""

    name: ClassVar[str]
    #: add the dynamics' second-order terms (DDP)
    second_order: ClassVar[bool] = False
    #: multiple shooting with gaps (FDDP, box-DDP); else single shooting (rollouts)
    multiple_shooting: ClassVar[bool] = False
    #: control bounds (box-DDP)
    box: ClassVar[bool] = False

    def __init__(self, problem: ShootingProblem, options: SolverOptions | None = None) -> None:
        if not isinstance(problem, ShootingProblem):
            raise InvalidArgument(f"problem: expected a ShootingProblem, received {type(problem).__name__}")
        if options is not None and not isinstance(options, SolverOptions):
            raise InvalidArgument(f"options: expected a SolverOptions, received {type(options).__name__}")
        self.problem = problem
        self.options = options if options is not None else SolverOptions()
        T, ndx, nu = problem.horizon, problem.ndx, problem.nu
        self._k = np.zeros((T, nu))
        self._K = np.zeros((T, nu, ndx))
        self._Qu = np.zeros((T, nu))
        self._gains = np.zeros((T, nu, ndx))  # K of the last complete backward pass
        self._eye_u = np.eye(nu)
        self._bounds = [k.bounds for k in problem.running] if self.box else [None] * T
        self._P = np.zeros((T + 1, ndx, ndx))  # the value Hessians of an infeasible backward pass
        self._d_gap = (0.0, 0.0)

    # --- the backward pass ---------------------------------------------------------------------------------
    def backward(
        self, D: Derivatives, fs: np.ndarray, xs: np.ndarray, us: np.ndarray, mu: float, feasible: bool = True
    ) -> tuple[float, float] | None:
        """The Riccati sweep; fills k, K, Q_u and returns (Δ₁, Δ₂), or None when some Q_uu + μI is not
        positive definite. Box-DDP solves its box QPs on feasible trajectories only (before, the gaps dominate
        the step and the rollout clamps the controls anyway: Crocoddyl's BoxFDDP rule)."""
        T = D.T
        ndx = self.problem.ndx
        k_all, K_all, Qu_all = self._k, self._K, self._Qu
        Vx, Vxx = D.lx[T].copy(), D.lxx[T].copy()
        diag = np.diag_indices(ndx)
        Vxx[diag] += mu
        gaps = self.multiple_shooting and not feasible
        d1 = d2 = 0.0
        if gaps:
            self._gap_terms(T, Vx, Vxx, fs[T])
            d1, d2 = self._d_gap
        eye_u = self._eye_u
        running = self.problem.running
        for t in range(T - 1, -1, -1):
            Fx, Fu = D.Fx[t], D.Fu[t]
            g = Vx + Vxx @ fs[t + 1] if gaps else Vx
            VFx, VFu = Vxx @ Fx, Vxx @ Fu
            FuT = Fu.T
            Qx = D.lx[t] + Fx.T @ g
            Qu = D.lu[t] + FuT @ g
            Qxx = D.lxx[t] + Fx.T @ VFx
            Qux = FuT @ VFx
            Quu = D.luu[t] + FuT @ VFu
            if self.second_order:
                dyn = running[t].dynamics
                assert dyn is not None
                H = dyn.hessian_product(xs[t], us[t], g)
                Qxx = Qxx + H[:ndx, :ndx]
                Qux = Qux + H[ndx:, :ndx]
                Quu = Quu + H[ndx:, ndx:]
            Quu_r = Quu + mu * eye_u
            try:
                np.linalg.cholesky(Quu_r)
            except np.linalg.LinAlgError:
                return None
            bounds = self._bounds[t] if feasible else None
            if bounds is None:
                kK = np.linalg.solve(Quu_r, np.column_stack([Qu, Qux]))
                k, K = -kK[:, 0], -kK[:, 1:]
            else:  # the box QP of δu, its free rows' gains; the clamped rows of Q_u no longer count
                lo, hi = bounds
                k, free = projected_newton(Quu_r, Qu, lo - us[t], hi - us[t], k_all[t])
                K = np.zeros_like(Qux)
                if free.any():
                    K[free] = -np.linalg.solve(Quu_r[np.ix_(free, free)], Qux[free])
                Qu = np.where(free, Qu, 0.0)
            k_all[t], K_all[t], Qu_all[t] = k, K, Qu
            Quuk = Quu_r @ k
            # K = −Q_uu⁻¹Q_ux: the terms in Q_uu k + Q_u cancel. With bounds (K and Q_u zero on the clamped rows)
            # this drops the clamped rows' Q_uxᵀk from the exact V_x = Q_x + Q_uxᵀk: Crocoddyl's BoxFDDP value
            # function, kept so that both give the same iterates
            Vx = Qx + K.T @ Qu
            Vxx = Qxx + Qux.T @ K
            Vxx = 0.5 * (Vxx + Vxx.T)
            Vxx[diag] += mu
            d1 += float(k @ Qu)
            d2 += float(k @ Quuk)
            if gaps:
                g1, g2 = self._gap_terms(t, Vx, Vxx, fs[t])
                d1 += g1
                d2 += g2
        return d1, d2

    def _gap_terms(self, t: int, Vx: np.ndarray, Vxx: np.ndarray, f: np.ndarray) -> tuple[float, float]:
        """Knot t's gap terms of the model of the cost change [Mastalli et al. 2020]: (V_xᵀ f̄ with V_x the
        gradient at the gap's end, p_t + P_t f̄_t; −f̄ᵀP_t f̄), P_t kept for the trial's correction."""
        Pf = Vxx @ f
        self._P[t] = Vxx
        self._d_gap = (float((Vx + Pf) @ f), -float(f @ Pf))
        return self._d_gap

    def _gap_correction(self, xs: np.ndarray, xs_try: np.ndarray, fs: np.ndarray) -> float:
        """δv = Σ_t f̄_tᵀ P_t (x_t^try ⊖ x̄_t): how far the trial moved along the gaps' directions (Crocoddyl's
        ``dv``); the model becomes ΔJ(α) = α (Δ₁ − δv) + ½ α² (Δ₂ + 2 δv)."""
        S = self.problem.state
        return -sum(float(fs[t] @ (self._P[t] @ S.diff(xs_try[t], xs[t]))) for t in range(len(fs)))

    # --- the forward pass ----------------------------------------------------------------------------------
    def forward(
        self, xs: np.ndarray, us: np.ndarray, fs: np.ndarray, alpha: float
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """The trial (xs, us, cost) at step α: u_t = ū_t + α k_t + K_t (x_t ⊖ x̄_t) (clamped for box-DDP),
        x_0 = x̂_0 ⊕ (α − 1) f̄_0, x_{t+1} = f(x_t, u_t) ⊕ (α − 1) f̄_{t+1}; cost inf when it diverges."""
        P = self.problem
        S = P.state
        T = P.horizon
        xs_new = np.empty_like(xs)
        us_new = np.empty_like(us)
        gaps = self.multiple_shooting and alpha != 1.0
        x = S.integrate(P.x0, (alpha - 1.0) * fs[0]) if gaps else P.x0.copy()
        cost = 0.0
        k_all, K_all = self._k, self._K
        for t, knot in enumerate(P.running):
            xs_new[t] = x
            u = us[t] + alpha * k_all[t] + K_all[t] @ S.diff(xs[t], x)
            bounds = self._bounds[t]
            if bounds is not None:
                u = np.clip(u, bounds[0], bounds[1])
            us_new[t] = u
            xn, c = knot.calc(x, u)
            assert xn is not None
            cost += c
            if not (all_finite(xn) and math.isfinite(cost)):
                return xs_new, us_new, math.inf
            x = S.integrate(xn, (alpha - 1.0) * fs[t + 1]) if gaps else xn
        xs_new[T] = x
        cost += P.terminal.calc(x, None)[1]
        return xs_new, us_new, cost if math.isfinite(cost) else math.inf

    def _gaps(self, D: Derivatives, xs: np.ndarray, fs: np.ndarray) -> float:
        """Fill fs with the dynamics defects and return their largest |entry|."""
        P = self.problem
        S = P.state
        fs[0] = S.diff(xs[0], P.x0)
        for t in range(P.horizon):
            fs[t + 1] = S.diff(xs[t + 1], D.xnext[t])
        return float(np.abs(fs).max())

    # --- the loop ----------------------------------------------------------------------------------------
    def solve(self, xs: np.ndarray, us: np.ndarray, *, callback: Any = None) -> OCPResult:
        """Solve from the guess (xs, us), as :func:`robokit.control.solve.initial_guess` checks and builds it
        (single shooting: xs is replaced by the rollout of us); :func:`robokit.control.solve` is the validated
        entry point, which may also run the compiled core."""
        start = time.perf_counter()
        P, o = self.problem, self.options
        T = P.horizon
        xs, us = xs.copy(), us.copy()
        if self.box:
            for t, b in enumerate(self._bounds):
                if b is not None:
                    us[t] = np.clip(us[t], b[0], b[1])
        if self.multiple_shooting:
            cost = P._cost(xs, us)
        else:
            xs, cost = P._rollout(us)
        hist: dict[str, list[float]] = {
            k: [] for k in ("cost", "step", "regularization", "feasibility", "stop")
        }
        fs = np.zeros((T + 1, P.ndx))
        mu = o.regularization
        if not math.isfinite(cost):  # nothing to linearise: return the guess, its diverged rows held finite
            self._log(hist, math.inf, 0.0, mu, math.nan, math.nan)
            what = (
                "the rollout of the initial controls" if not self.multiple_shooting else "the initial guess"
            )
            return self._result(
                _held(xs),
                us,
                math.inf,
                0,
                False,
                f"{what} diverges (non-finite cost): give a better init"
                + (", or use fddp, which needs no rollout" if not self.multiple_shooting else ""),
                math.nan,
                hist,
                start,
            )
        D = P.derivatives()
        feasible = not self.multiple_shooting
        feas = 0.0
        reason, converged, iterations = "max_iterations", False, 0
        deadline = None if o.time_limit is None else start + o.time_limit
        for it in range(o.max_iterations + 1):
            cost = P._calc_diff(xs, us, D)
            if not feasible:
                feas = self._gaps(D, xs, fs)
                if feas == 0.0:
                    feasible = True
            elif self.multiple_shooting:
                fs[:] = 0.0
            # backward pass, regularised until every Q_uu + μI is positive definite
            while True:
                model = self.backward(D, fs, xs, us, mu, feasible)
                if model is not None:
                    break
                mu *= o.regularization_factor
                if mu > o.max_regularization:
                    break
            if model is not None:
                self._gains[:] = self._K
            if model is None:
                reason = f"regularization above {o.max_regularization:g} (Q_uu not positive definite)"
                if it == 0:  # later iterations logged their entry already
                    self._log(hist, cost, 0.0, mu, feas, math.nan)
                break
            d1, d2 = model
            stop = abs(d1 + 0.5 * d2)
            if it == 0:
                self._log(hist, cost, 0.0, mu, feas, stop)
            if feasible and stop < o.tolerance:
                reason, converged = "converged", True
                break
            if it == o.max_iterations:
                break
            if deadline is not None and time.perf_counter() > deadline:
                reason = "time_limit"
                break
            # line search
            accepted = 0.0
            for alpha in o.line_search:
                with np.errstate(
                    over="ignore", invalid="ignore"
                ):  # a diverging trial is rejected, not reported
                    xs_try, us_try, cost_try = self.forward(xs, us, fs, alpha)
                if not math.isfinite(cost_try):
                    continue
                e1, e2 = d1, d2
                if not feasible:
                    dv = self._gap_correction(xs, xs_try, fs)
                    e1, e2 = d1 - dv, d2 + 2.0 * dv
                expected = -(alpha * e1 + 0.5 * alpha * alpha * e2)
                actual = cost - cost_try
                if expected >= 0.0:
                    ok = actual >= o.accept * expected or abs(e1) < o.tolerance * 1e-3
                else:  # closing gaps may raise the cost: allow up to twice the predicted rise
                    ok = not feasible and actual >= 2.0 * expected
                if ok:
                    accepted = alpha
                    xs, us, cost = xs_try, us_try, cost_try
                    if self.multiple_shooting and alpha == 1.0:
                        feasible = True
                    break
            iterations = it + 1
            if accepted == 0.0:
                mu *= o.regularization_factor
                if mu > o.max_regularization:
                    self._log(hist, cost, 0.0, mu, feas, stop)
                    reason = f"regularization above {o.max_regularization:g} (no step decreases the cost)"
                    break
            elif accepted > 0.5:
                mu = max(mu / o.regularization_factor, o.min_regularization)
            elif accepted <= o.small_step:
                mu *= o.regularization_factor
            if feasible:
                feas = 0.0
            self._log(hist, cost, accepted, mu, feas, stop)
            if callback is not None:
                callback(iterations, xs, us, cost)
        return self._result(
            xs, us, cost, iterations, converged, reason, feas if not feasible else 0.0, hist, start
        )

    @staticmethod
    def _log(
        hist: dict[str, list[float]], cost: float, step: float, mu: float, feas: float, stop: float
    ) -> None:
        for key, value in zip(hist, (cost, step, mu, feas, stop), strict=True):
            hist[key].append(value)

    def _result(
        self,
        xs: np.ndarray,
        us: np.ndarray,
        cost: float,
        iterations: int,
        converged: bool,
        reason: str,
        feasibility: float,
        hist: dict[str, list[float]],
        start: float,
    ) -> OCPResult:
        return OCPResult(
            xs=xs,
            us=us,
            cost=float(cost),
            iterations=iterations,
            converged=converged,
            reason=reason,
            gains=self._gains.copy(),
            feasibility=float(feasibility),
            history=hist,
            time_s=time.perf_counter() - start,
            solver=self.name,
        )


class ILQR(Solver):
    """iLQR [Li, Todorov 2004]: Gauss–Newton DDP on single shooting."""

    name = "ilqr"


class DDP(Solver):
    """DDP [Jacobson, Mayne 1970]: iLQR with the dynamics' second-order terms."""

    name = "ddp"
    second_order = True


class FDDP(Solver):
    """FDDP [Mastalli et al. 2020]: multiple shooting, gaps closed along the line search."""

    name = "fddp"
    multiple_shooting = True


class BoxDDP(Solver):
    """Box-DDP [Tassa, Mansard, Todorov 2014] on FDDP's multiple shooting: hard control bounds."""

    name = "box_ddp"
    multiple_shooting = True
    box = True


#: The solvers by name.
SOLVER_CLASSES: dict[str, type[Solver]] = {c.name: c for c in (ILQR, DDP, FDDP, BoxDDP)}
