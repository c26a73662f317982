"""Chapter 8 in plain numpy: the iterative LQR of [Li, Todorov 2004] and the LQR, derived step by step.

§6.3.3 names the methods of trajectory optimisation, "optimal control methods such as DDP or iLQR", and §8 is
their chapter. The problem is the shooting problem of :mod:`robokit.control` (read here, never solved by it):

    min_{u_0..T−1}  J(u) = Σ_{t<T} Δt ℓ_t(x_t, u_t) + ℓ_T(x_T),    x_0 = x̂_0,  x_{t+1} = f_t(x_t, u_t)

iLQR keeps only the controls as unknowns (single shooting: the states are the rollout of the controls) and
improves a trajectory (x̄, ū) by solving the linear-quadratic problem of the variations (δx, δu) around it.
One iteration is four steps, each a function below:

1. **Linearise and quadraticise** (:func:`_quadratic_model`): along (x̄, ū), the dynamics to first order,
   δx_{t+1} ≈ F_x δx_t + F_u δu_t (F_x = ∂f/∂x, F_u = ∂f/∂u: the problem's own analytical derivatives), and
   each cost ℓ = ½ w Σᵢ aᵢ rᵢ² of a residual r to second order by Gauss–Newton: ℓ_x = w Rᵀ A r,
   ℓ_xx ≈ w Rᵀ A R (R = ∂r/∂x, A = diag(a)), and the same in u (ℓ_ux = 0: every cost depends on x or on u).
   "Iterative LQR" is this: first-order dynamics and Gauss–Newton costs, where DDP [Jacobson, Mayne 1970]
   would add the dynamics' second derivatives.
2. **Backward pass** (:func:`_backward_pass`): dynamic programming on the quadratic model. The value function
   of the variations, V_t(δx) ≈ ½ δxᵀ V_xx δx + V_xᵀ δx (+ const), starts at the terminal cost, V_x = ℓ_x,T,
   V_xx = ℓ_xx,T, and each knot t = T−1, …, 0 forms the quadratic model of the Q-function
   Q_t(δx, δu) = Δt ℓ_t(x̄ + δx, ū + δu) + V_{t+1}(F_x δx + F_u δu):

       Q_x  = ℓ_x + F_xᵀ V_x′            Q_u  = ℓ_u + F_uᵀ V_x′
       Q_xx = ℓ_xx + F_xᵀ V_xx′ F_x      Q_ux = ℓ_ux + F_uᵀ V_xx′ F_x      Q_uu = ℓ_uu + F_uᵀ V_xx′ F_u

   minimises it in δu, δu* = k + K δx with the feedforward k = −Q_uu⁻¹ Q_u and the feedback K = −Q_uu⁻¹ Q_ux,
   and substitutes back:

       V_x  = Q_x + Kᵀ Q_uu k + Kᵀ Q_u + Q_uxᵀ k
       V_xx = Q_xx + Kᵀ Q_uu K + Kᵀ Q_ux + Q_uxᵀ K.

   Q_uu must be positive definite for δu* to be a minimum: Levenberg–Marquardt regularisation adds μ I to it
   and, as Crocoddyl does [Mastalli et al. 2020] (and :mod:`robokit.control.ddp`), to V_xx; μ grows
   ×``regularization_factor`` until every Q_uu + μ I has a Cholesky factor, and shrinks after good steps
   [Tassa, Erez, Todorov 2012].
3. **Expected decrease**: along δu = α k + K δx the quadratic model changes the cost by
   ΔJ(α) = α Σ_t k_tᵀ Q_u,t + ½ α² Σ_t k_tᵀ Q_uu,t k_t  (≤ 0) [Tassa, Erez, Todorov 2012]; the solve has
   converged when a full step would gain less than ``tolerance``: |ΔJ(1)| < tolerance.
4. **Forward pass with a line search** (:func:`_forward_pass`): the new trajectory is the rollout of the
   policy, x_0 = x̂_0, u_t = ū_t + α k_t + K_t (x_t ⊖ x̄_t), x_{t+1} = f_t(x_t, u_t) (the feedback keeps the
   rollout near the trajectory the model was taken around), for α = 1, ½, ¼, …; the first α whose actual
   decrease is at least ``accept`` × the predicted −ΔJ(α) is taken. No such α: μ grows and the iteration is
   repeated from the same trajectory.

The states live on the robot's manifold (x = (q, v)): every variation is a tangent vector (``state.diff`` for
x ⊖ x̄, ``state.integrate`` for x ⊕ δx), the Jacobians F_x, F_u and R are taken in those coordinates.

:func:`solve` has the name and the signature of :func:`robokit.control.solve`, with ``solver="ilqr"`` the
only choice here, and returns the same :class:`~robokit.results.OCPResult`; it follows the fast path's
decisions (μ schedule, line search, stopping test) so that both reach the same iterates. :func:`lqr` is the
linear-quadratic regulator by the plain Riccati recursion, iterated to its fixed point for the infinite horizon
[Anderson, Moore 1990].

What this layer reads of a problem: ``x0``, ``horizon``, ``nu``, ``state`` (``diff``, ``integrate``,
``check``), the knots' ``dynamics`` (``dt``, ``step``, ``derivatives``) and ``costs`` (``block``, ``needs``,
``robot``, ``weight``, ``weights``, ``residual``, ``jacobian``): the model. It computes the kinematics the costs
read, stacks the derivatives, and runs the passes itself.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from robokit._conventions import Kinematics, SolverOptions, quasi_static
from robokit._validate import choice, integer, linear_quadratic, square_matrix, symmetric
from robokit.errors import InvalidArgument
from robokit.results import OCPResult

__all__ = ["OCPResult", "lqr", "solve"]

#: The only solver of this layer (the fast path has "ilqr", "ddp", "fddp" and "box_ddp").
_SOLVERS = ("ilqr",)

# --- options and inputs ----------------------------------------------------------------------------------------


def _read_options(options: Any, max_iterations: Any, tolerance: Any) -> dict[str, Any]:
    """The fields of the fast path's :class:`~robokit.control.SolverOptions` (one definition of the options and
    their checks for both layers), with the keyword overrides, as a dict."""
    if options is not None and not isinstance(options, SolverOptions):
        raise InvalidArgument(
            f"options: expected a robokit.control.SolverOptions, received {type(options).__name__}"
        )
    o = options or SolverOptions()
    if max_iterations is not None:
        o = dataclasses.replace(o, max_iterations=max_iterations)
    if tolerance is not None:
        o = dataclasses.replace(o, tolerance=tolerance)
    return {f.name: getattr(o, f.name) for f in dataclasses.fields(o)}


def _check_problem(problem: Any) -> None:
    needed = ("x0", "horizon", "nu", "state", "running", "terminal", "check_states", "check_controls")
    if not all(hasattr(problem, name) for name in needed):
        raise InvalidArgument(
            f"problem: expected a robokit.control.ShootingProblem, received {type(problem).__name__}"
        )


def _initial_controls(problem: Any, init: Any) -> np.ndarray:
    """The controls of the guess: the fast path's default (the quasi-static ones, None), a warm start's (an
    OCPResult) or the us of a pair (xs or None, us). Single shooting: the states of a guess are checked, then
    replaced by the rollout of its controls."""
    if init is None:
        return np.tile(quasi_static(problem), (problem.horizon, 1))
    if isinstance(init, OCPResult):
        problem.check_states(init.xs, "init.xs")
        return problem.check_controls(init.us, "init.us").copy()
    try:
        xs, us = init
    except (TypeError, ValueError):
        raise InvalidArgument(
            f"init: expected None, an OCPResult or a pair (xs, us), received {type(init).__name__}"
        ) from None
    if xs is not None:
        problem.check_states(xs, "init xs")
    return problem.check_controls(us, "init us").copy()


# --- the model: kinematics, costs, dynamics --------------------------------------------------------------------


class _Knot:
    """One knot as the textbook reads it: its dynamics (None at the terminal knot), its costs, the factor Δt of
    its running cost (1 at the terminal knot) and the kinematics its costs need."""

    def __init__(self, knot: Any, kinematics: dict[int, Kinematics], ndx: int) -> None:
        self.dynamics = knot.dynamics
        self.costs = tuple(knot.costs)
        self.scale = 1.0 if self.dynamics is None else float(self.dynamics.dt)
        self.needs: frozenset[str] = frozenset().union(*(c.needs for c in self.costs))
        robots = [c.robot for c in self.costs if c.robot is not None]
        self.kin: Kinematics | None = None
        if self.needs and robots:
            key = id(robots[0].model)
            if key not in kinematics:
                kinematics[key] = Kinematics(robots[0])
            self.kin = kinematics[key]
        nv = ndx // 2
        self.slices = {"x": slice(0, ndx), "q": slice(0, nv), "v": slice(nv, ndx)}

    def cost(self, x: np.ndarray, u: np.ndarray | None) -> float:
        """Δt Σ_c ½ w_c Σᵢ a_c,i r_c,i(x, u)² (Δt = 1 at the terminal knot)."""
        if self.kin is not None:
            self.kin.compute(x, self.needs, False)
        total = 0.0
        for c in self.costs:
            r = c.residual(self.kin, x, u)
            a = 1.0 if c.weights is None else c.weights
            total += 0.5 * c.weight * float(np.sum(a * r * r))
        return self.scale * total


def _quadratic_model(
    knots: list[_Knot], xs: np.ndarray, us: np.ndarray, ndx: int, nu: int
) -> tuple[float, dict[str, list[np.ndarray]]]:
    """Step 1: along (x̄, ū), the total cost and, knot by knot, F_x, F_u (the dynamics' derivatives) and the
    Gauss–Newton model of Δt ℓ_t: ℓ_x = Δt Σ_c w Rᵀ A r, ℓ_xx = Δt Σ_c w Rᵀ A R (each cost on its block of x:
    all of it, q or v), ℓ_u, ℓ_uu (the costs on u). Row T: the terminal cost (no F, no ℓ_u)."""
    T = len(knots) - 1
    model: dict[str, list[np.ndarray]] = {k: [] for k in ("Fx", "Fu", "lx", "lu", "lxx", "luu")}
    total = 0.0
    for t, knot in enumerate(knots):
        x = xs[t]
        u = us[t] if t < T else None
        if knot.dynamics is not None:
            _, Fx, Fu = knot.dynamics.derivatives(x, u)
            model["Fx"].append(Fx)
            model["Fu"].append(Fu)
        if knot.kin is not None:
            knot.kin.compute(x, knot.needs, True)
        lx, lxx = np.zeros(ndx), np.zeros((ndx, ndx))
        lu, luu = np.zeros(nu), np.zeros((nu, nu))
        value = 0.0
        for c in knot.costs:
            r = c.residual(knot.kin, x, u)  # the residual …
            R = c.jacobian(knot.kin, x, u, r)  # … and its Jacobian on the cost's block
            a = np.ones(c.nr) if c.weights is None else c.weights
            wa = c.weight * a
            value += 0.5 * float(np.sum(wa * r * r))
            gradient = R.T @ (wa * r)  # w Rᵀ A r
            hessian = R.T @ (wa[:, None] * R)  # w Rᵀ A R (Gauss–Newton: Σ rᵢ ∇²rᵢ dropped)
            if c.block == "u":
                lu += gradient
                luu += hessian
            else:
                s = knot.slices[c.block]
                lx[s] += gradient
                lxx[s, s] += hessian
        h = knot.scale  # the running cost is Δt ℓ_t (the rectangle rule), the terminal one ℓ_T
        model["lx"].append(h * lx)
        model["lxx"].append(h * lxx)
        if t < T:
            model["lu"].append(h * lu)
            model["luu"].append(h * luu)
        total += h * value
    return total, model


def _backward_pass(
    model: dict[str, list[np.ndarray]], mu: float
) -> tuple[np.ndarray, np.ndarray, float, float] | None:
    """Step 2: the Riccati sweep of the value function from t = T − 1 down to 0 (module docstring), with μ on
    Q_uu and V_xx. Returns (k (T, nu), K (T, nu, ndx), Σ kᵀQ_u, Σ kᵀQ_uu k), or None when some Q_uu + μ I is not
    positive definite (then μ must grow)."""
    T = len(model["Fx"])
    ndx = model["lx"][0].shape[0]
    nu = model["lu"][0].shape[0]
    k_all, K_all = np.zeros((T, nu)), np.zeros((T, nu, ndx))
    # the value function at the last knot: the terminal cost's model
    Vx = model["lx"][T].copy()
    Vxx = model["lxx"][T] + mu * np.eye(ndx)
    d1 = d2 = 0.0  # Σ kᵀ Q_u and Σ kᵀ Q_uu k: the expected decrease ΔJ(α) = α d1 + ½ α² d2
    for t in range(T - 1, -1, -1):
        Fx, Fu = model["Fx"][t], model["Fu"][t]
        lx, lu, lxx, luu = model["lx"][t], model["lu"][t], model["lxx"][t], model["luu"][t]
        # the quadratic model of Q_t(δx, δu) = Δt ℓ_t + V_{t+1}(F_x δx + F_u δu)  (ℓ_ux = 0)
        Qx = lx + Fx.T @ Vx
        Qu = lu + Fu.T @ Vx
        Qxx = lxx + Fx.T @ Vxx @ Fx
        Qux = Fu.T @ Vxx @ Fx
        Quu = luu + Fu.T @ Vxx @ Fu + mu * np.eye(nu)  # Levenberg–Marquardt
        # δu* = k + K δx minimises Q_t if Q_uu is positive definite (it has a Cholesky factor)
        try:
            np.linalg.cholesky(Quu)
        except np.linalg.LinAlgError:
            return None
        k = -np.linalg.solve(Quu, Qu)  # feedforward  k = −Q_uu⁻¹ Q_u
        K = -np.linalg.solve(Quu, Qux)  # feedback     K = −Q_uu⁻¹ Q_ux
        # V_t(δx) = Q_t(δx, k + K δx)
        Vx = Qx + K.T @ Quu @ k + K.T @ Qu + Qux.T @ k
        Vxx = Qxx + K.T @ Quu @ K + K.T @ Qux + Qux.T @ K
        Vxx = 0.5 * (Vxx + Vxx.T) + mu * np.eye(ndx)
        k_all[t], K_all[t] = k, K
        d1 += float(k @ Qu)
        d2 += float(k @ Quu @ k)
    return k_all, K_all, d1, d2


def _forward_pass(
    problem: Any,
    knots: list[_Knot],
    xs: np.ndarray,
    us: np.ndarray,
    k: np.ndarray,
    K: np.ndarray,
    alpha: float,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Step 4: the rollout of u_t = ū_t + α k_t + K_t (x_t ⊖ x̄_t) from x̂_0: (xs, us, cost), the cost inf when
    the rollout leaves the finite numbers (the step is then refused)."""
    S = problem.state
    T = problem.horizon
    xs_new, us_new = np.empty_like(xs), np.empty_like(us)
    x = np.array(problem.x0, dtype=float)
    cost = 0.0
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging trial is refused, not an error
        for t in range(T):
            xs_new[t] = x
            u = us[t] + alpha * k[t] + K[t] @ S.diff(xs[t], x)
            us_new[t] = u
            cost += knots[t].cost(x, u)
            x = knots[t].dynamics.step(x, u)
            if not (np.all(np.isfinite(x)) and math.isfinite(cost)):
                return xs_new, us_new, math.inf
        xs_new[T] = x
        cost += knots[T].cost(x, None)
    return xs_new, us_new, cost if math.isfinite(cost) else math.inf


def _rollout(problem: Any, knots: list[_Knot], us: np.ndarray) -> tuple[np.ndarray, float]:
    """The states of the controls from x̂_0 and their cost; if the rollout diverges, the cost is inf and the
    states after the last finite one repeat it (no NaN in a result)."""
    T = problem.horizon
    xs = np.empty((T + 1, problem.state.nx))
    xs[0] = problem.x0
    cost = 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        for t in range(T):
            cost += knots[t].cost(xs[t], us[t])
            x = knots[t].dynamics.step(xs[t], us[t])
            if not (np.all(np.isfinite(x)) and math.isfinite(cost)):
                xs[t + 1 :] = xs[t]
                return xs, math.inf
            xs[t + 1] = x
        cost += knots[T].cost(xs[T], None)
    return xs, cost if math.isfinite(cost) else math.inf


# --- the solver ------------------------------------------------------------------------------------------------


def solve(
    problem: Any,
    *,
    solver: str = "ilqr",
    init: Any = None,
    max_iterations: int | None = None,
    tolerance: float | None = None,
    options: Any = None,
    callback: Any = None,
) -> OCPResult:
    """iLQR [Li, Todorov 2004] on a shooting problem (§6.3.3, §8), the four steps of the module docstring.

    Args:
        problem: a :class:`robokit.control.ShootingProblem` (its control bounds are not read: iLQR has none).
        solver: ``"ilqr"`` only (the fast path :func:`robokit.control.solve` has DDP, FDDP and box-DDP too).
        init: the guess: None (the quasi-static controls holding x̂_0 still against gravity), an OCPResult (a
            warm start: its controls), or a pair (xs or None, us); single shooting keeps only the controls and
            rolls them out.
        max_iterations, tolerance: override those of ``options``.
        options: a :class:`robokit.control.SolverOptions` (its fields are read by name), a mapping of its field
            names, or None for its defaults.
        callback: ``callback(iteration, xs, us, cost)`` after each iteration.

    Returns:
        the :class:`~robokit.results.OCPResult` (``solver="ilqr"``, ``feasibility`` 0: every trajectory is a
        rollout); ``converged=False`` with the reason when the iterations, the time or the regularisation run
        out, or when the guess's rollout diverges (then the cost is inf and the states stop at the last finite
        one).

    Raises:
        InvalidArgument: not a problem, a solver other than "ilqr", bad options, init or callback.
        DimensionError: an init of the wrong shape.
    """
    start = time.perf_counter()
    _check_problem(problem)
    choice(
        solver, _SOLVERS, "solver (the textbook layer has iLQR only; robokit.control.solve has the others)"
    )
    o = _read_options(options, max_iterations, tolerance)
    if callback is not None and not callable(callback):
        raise InvalidArgument("callback: expected callback(iteration, xs, us, cost)")
    us = _initial_controls(problem, init)
    T, nu, ndx = problem.horizon, problem.nu, problem.state.ndx
    kinematics: dict[int, Kinematics] = {}
    knots = [_Knot(knot, kinematics, ndx) for knot in (*problem.running, problem.terminal)]
    history: dict[str, list[float]] = {
        key: [] for key in ("cost", "step", "regularization", "feasibility", "stop")
    }

    def log(cost: float, step: float, mu: float, stop: float) -> None:
        for key, value in zip(history, (cost, step, mu, 0.0, stop), strict=True):
            history[key].append(value)

    def result(xs: np.ndarray, cost: float, iterations: int, converged: bool, reason: str) -> OCPResult:
        return OCPResult(
            xs=xs,
            us=us,
            cost=float(cost),
            iterations=iterations,
            converged=converged,
            reason=reason,
            gains=K,
            feasibility=0.0,
            history=history,
            time_s=time.perf_counter() - start,
            solver="ilqr",
        )

    mu = o["regularization"]
    K = np.zeros((T, nu, ndx))
    xs, cost = _rollout(problem, knots, us)
    if not math.isfinite(cost):
        log(cost, 0.0, mu, math.nan)
        return result(xs, cost, 0, False, "the initial guess gives a non-finite cost or rollout")
    deadline = None if o["time_limit"] is None else start + o["time_limit"]
    reason, converged, iterations = "max_iterations", False, 0
    for it in range(o["max_iterations"] + 1):
        # 1. the linear-quadratic model along the current trajectory
        cost, model = _quadratic_model(knots, xs, us, ndx, nu)
        # 2. the backward pass, μ raised until every Q_uu + μ I is positive definite
        while True:
            sweep = _backward_pass(model, mu)
            if sweep is not None:
                break
            mu *= o["regularization_factor"]
            if mu > o["max_regularization"]:
                break
        if sweep is None:
            reason = f"regularization above {o['max_regularization']:g} (Q_uu not positive definite)"
            if it == 0:
                log(cost, 0.0, mu, math.nan)
            break
        k, K, d1, d2 = sweep
        # 3. the expected change of a full step, ΔJ(1) = d1 + ½ d2: below the tolerance, a local optimum
        stop = abs(d1 + 0.5 * d2)
        if it == 0:
            log(cost, 0.0, mu, stop)
        if stop < o["tolerance"]:
            reason, converged = "converged", True
            break
        if it == o["max_iterations"]:
            break
        if deadline is not None and time.perf_counter() > deadline:
            reason = "time_limit"
            break
        # 4. the forward pass: the first α of the line search whose decrease is ≥ accept × −ΔJ(α)
        accepted = 0.0
        for alpha in o["line_search"]:
            xs_try, us_try, cost_try = _forward_pass(problem, knots, xs, us, k, K, alpha)
            if not math.isfinite(cost_try):
                continue
            predicted = -(alpha * d1 + 0.5 * alpha * alpha * d2)  # −ΔJ(α) = α(1 − α/2) Σ Q_uᵀQ_uu⁻¹Q_u ≥ 0
            actual = cost - cost_try
            # the Armijo-like test; a prediction at the level of rounding (|ΔJ| ≪ tolerance) takes any finite
            # step, and one that rounding made negative none
            if predicted >= 0.0 and (actual >= o["accept"] * predicted or abs(d1) < o["tolerance"] * 1e-3):
                accepted = alpha
                xs, us, cost = xs_try, us_try, cost_try
                break
        iterations = it + 1
        # μ: up when no step (or only a tiny one) was taken, down after a long one
        if accepted == 0.0:
            mu *= o["regularization_factor"]
            if mu > o["max_regularization"]:
                log(cost, 0.0, mu, stop)
                reason = f"regularization above {o['max_regularization']:g} (no step decreases the cost)"
                break
        elif accepted > 0.5:
            mu = max(mu / o["regularization_factor"], o["min_regularization"])
        elif accepted <= o["small_step"]:
            mu *= o["regularization_factor"]
        log(cost, accepted, mu, stop)
        if callback is not None:
            callback(iterations, xs, us, cost)
    return result(xs, cost, iterations, converged, reason)


# --- LQR -------------------------------------------------------------------------------------------------------

#: The infinite-horizon Riccati iteration stops when an update changes P by at most this × max(1, max|P|) …
_RICCATI_TOLERANCE = 1e-13
#: … and gives up after this many updates, or once max|P| exceeds _RICCATI_DIVERGED (the cost-to-go grows
#: without bound: a mode that no control reaches is unstable and seen by Q).
_RICCATI_ITERATIONS = 200_000
_RICCATI_DIVERGED = 1e100


def _riccati_step(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, P: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One step back of the Riccati recursion: K = (R + BᵀPB)⁻¹ BᵀPA, P⁻ = Q + AᵀP(A − BK) (symmetrised).
    It is the backward pass above on x⁺ = Ax + Bu with ℓ = xᵀQx + uᵀRu: Q_uu = R + BᵀPB, Q_ux = BᵀPA."""
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    P_prev = Q + A.T @ P @ (A - B @ K)
    return K, 0.5 * (P_prev + P_prev.T)


def lqr(A: Any, B: Any, Q: Any, R: Any, *, horizon: int | None = None, terminal: Any = None) -> Any:
    """The LQR gain(s) K of u = −K x for x⁺ = A x + B u and the cost Σ_t (x_tᵀQx_t + u_tᵀRu_t) (+ x_TᵀP_T x_T),
    by the Riccati recursion [Anderson, Moore 1990] (§8).

    Finite horizon T: from P_T (``terminal``, default Q) back to t = 0, K_t = (R + BᵀP_{t+1}B)⁻¹BᵀP_{t+1}A and
    P_t = Q + AᵀP_{t+1}(A − BK_t). Infinite horizon: the same recursion iterated from P = Q until P stops
    changing: its fixed point solves the discrete algebraic Riccati equation P = Q + AᵀPA − AᵀPB(R +
    BᵀPB)⁻¹BᵀPA (linear convergence, at the rate of the closed loop's squared spectral radius: the fast path
    uses the doubling algorithm instead). The gain must make A − BK stable; when Q does not see an unstable
    mode the iteration from Q can stop at a solution that does not (P = 0 for A = 2, Q = 0), and it is started
    again from P = Q + I, a terminal cost that sees every mode.

    Args:
        A: (n, n). B: (n, m) (or (n,) for one input). Q: (n, n) symmetric ≥ 0. R: (m, m) symmetric > 0.
        horizon: None for the infinite horizon (one constant gain), or T ≥ 1.
        terminal: P_T (n, n) symmetric ≥ 0 of the finite horizon (default Q).

    Returns:
        K (m, n) when ``horizon`` is None; else the list [K_0, …, K_{T−1}].

    Raises:
        DimensionError, InvalidArgument: bad matrices or horizon (Q not symmetric ≥ 0, R not symmetric > 0).
        InvalidArgument: infinite horizon without a stabilising solution (the iteration diverges: (A, B) not
        stabilisable; it stalls; or no fixed point it reaches stabilises A − BK).
    """
    A_, B_, Q_, R_ = linear_quadratic(A, B, Q, R)
    n = A_.shape[0]
    if horizon is not None:
        T = integer(horizon, "horizon (T)", minimum=1)
        P = (
            Q_.copy()
            if terminal is None
            else symmetric(square_matrix(terminal, n, "terminal"), "terminal", definite=False)
        )
        gains = []
        for _ in range(T):  # t = T − 1, …, 0
            K, P = _riccati_step(A_, B_, Q_, R_, P)
            gains.append(K)
        return gains[::-1]
    if terminal is not None:
        raise InvalidArgument("lqr: terminal= is the final cost of a finite horizon; give horizon= too")
    gain = _riccati_limit(A_, B_, Q_, R_, Q_.copy())
    if gain is None:
        # from P₀ = Q the iteration stops at a solution whose closed loop is unstable when Q does not see an
        # unstable mode (A = 2, Q = 0: P = 0 is a fixed point); a terminal cost that sees every mode, P₀ = Q + I,
        # leads to the stabilising solution whenever (A, B) is stabilisable
        gain = _riccati_limit(A_, B_, Q_, R_, Q_ + np.eye(n))
    if gain is None:
        raise InvalidArgument(
            "lqr: the Riccati iteration converges to no gain whose closed loop A − BK is stable: (A, B) is not "
            "stabilisable, or a mode of A on the unit circle is not seen by Q"
        )
    return gain


def _riccati_limit(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, P: np.ndarray
) -> np.ndarray | None:
    """The gain of the Riccati iteration's fixed point from P, or None when that gain does not make A − BK
    stable (spectral radius < 1). Raises InvalidArgument when the iteration diverges or stalls."""
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(_RICCATI_ITERATIONS):
            _, P_next = _riccati_step(A, B, Q, R, P)
            size = float(np.abs(P_next).max())
            if not math.isfinite(size) or size > _RICCATI_DIVERGED:
                raise InvalidArgument(
                    "lqr: the Riccati iteration diverges: (A, B) is not stabilisable (an unstable mode that no "
                    "control reaches is seen by the cost)"
                )
            change = float(np.abs(P_next - P).max())
            P = P_next
            if change <= _RICCATI_TOLERANCE * max(1.0, size):
                break
        else:
            raise InvalidArgument(
                f"lqr: the Riccati iteration did not converge in {_RICCATI_ITERATIONS} steps (a mode of A on the "
                "unit circle that Q does not see?)"
            )
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K if float(np.abs(np.linalg.eigvals(A - B @ K)).max()) < 1.0 else None
