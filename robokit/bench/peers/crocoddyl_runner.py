"""Crocoddyl's side of ``robokit bench control``: a standalone script run in Crocoddyl's own environment.

Crocoddyl 3.2.1 (PyPI) is built against Pinocchio 4.0 and is binary-incompatible with the Pinocchio 4.1 robokit
runs on, so this script runs in a separate virtual environment (``make peers-control``: ``pin==4.0.0``,
``crocoddyl==3.2.1``) as a subprocess of :mod:`robokit.bench.peers.crocoddyl_`. It imports **only** the standard
library, numpy, pinocchio and crocoddyl: robokit is not installed there.

Input (a file named on the command line, or stdin), JSON::

    {"problems": [PROBLEM, ...], "solver": "fddp" | "box_fddp" | "ddp" | "box_ddp",
     "max_iterations": 200, "repeats": 5, "threshold": 1e-9, "nthreads": 1}

(a bare PROBLEM or a list of them is read as a request with the defaults). Each PROBLEM is the "problem as data"
of robokit's ``ShootingProblem.describe()``; a PROBLEM may carry its own ``"solver"``. A relative ``"urdf"`` is
looked up in the problem's ``"package_dirs"``, then in the folders given with ``--package-dir``.

How a PROBLEM becomes a Crocoddyl ``ShootingProblem`` [Mastalli et al. 2020]:

- the model: ``pinocchio.buildModelFromUrdf`` (with a ``JointModelFreeFlyer`` root when ``free_flyer``), the
  ``locked_joints`` removed by ``pinocchio.buildReducedModel`` at their values (the rest at the neutral
  configuration), ``model.gravity`` set from ``gravity``; the state ``StateMultibody``;
- the actuation: ``ActuationModelFull`` when ``actuation`` is null, else :class:`SelectionActuation` (τ = S u,
  ∂τ/∂u = S);
- each knot's costs: a ``CostModelSum`` of ``CostModelResidual`` terms (``ResidualModelState``, ``…Control``,
  ``…FramePlacement``, ``…FrameTranslation``, ``…FrameVelocity`` in the frame's local frame) with
  ``ActivationModelQuad`` (``weights`` null) or ``ActivationModelWeightedQuad(weights)``, added with their
  ``weight`` under the names ``"000_state"``, ``"001_control"``, … (Crocoddyl sums its costs in the order of
  their names: the order of the JSON list); ``periodic_state`` is :class:`PeriodicStateCost` (an optional
  ``"hessian": "gauss_newton" | "exact"``, default Gauss–Newton as every residual cost) and ``com_position``
  :class:`CoMPositionCost` (Crocoddyl's free forward dynamics do not compute the centre of mass its
  ``ResidualModelCoMPosition`` reads);
- the dynamics: ``DifferentialActionModelFreeFwdDynamics`` (ABA), integrated by ``IntegratedActionModelEuler``
  with ``dt`` on the running knots (the running cost is dt·ℓ) and 0.0 on the terminal knot (the terminal cost
  unscaled); ``control_bounds`` become the models' ``u_lb`` / ``u_ub`` (read by the box solvers);
- the solver: ``SolverFDDP`` (``fddp``), ``SolverBoxFDDP`` (``box_fddp``), ``SolverDDP``, ``SolverBoxDDP``, with
  ``th_stop = threshold``, started from Crocoddyl's default guess (every state ``state.zero()``, every control
  zero) unless the problem has ``"init": {"xs", "us"}`` (optionally ``"is_feasible"``); the problem's
  ``nthreads`` set to the request's (default 1: one thread, as robokit).

Output (stdout, or ``--output FILE``), JSON: ``{"crocoddyl": version, "pinocchio": version, "numpy": version,
"results": [RESULT, ...]}``, each RESULT ``{name, solver, final_cost, iterations, converged, stop, feasibility,
median_s, times, xs, us, nthreads, crocoddyl, pinocchio}`` — the trajectory, cost and iterations of the first
solve, ``times`` of ``repeats`` solves (a fresh solver each, ``time.perf_counter`` around ``solve`` alone) —, or
``{name, error}`` for a problem that cannot be built or solved. Exit status 0 when the request was read (even
with per-problem errors), 2 when it is not a valid request.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

import crocoddyl
import numpy as np
import pinocchio as pin

__all__ = [
    "SOLVERS",
    "CoMPositionCost",
    "PeriodicStateCost",
    "SelectionActuation",
    "build_problem",
    "main",
    "run",
    "solve_problem",
]

#: Solver names → Crocoddyl's classes.
SOLVERS: dict[str, Any] = {
    "fddp": crocoddyl.SolverFDDP,
    "box_fddp": crocoddyl.SolverBoxFDDP,
    "ddp": crocoddyl.SolverDDP,
    "box_ddp": crocoddyl.SolverBoxDDP,
}

DEFAULTS: dict[str, Any] = {
    "solver": "fddp",
    "max_iterations": 200,
    "repeats": 5,
    "threshold": 1e-9,
    "nthreads": 1,
}


# -- the models Crocoddyl has no C++ class for (or whose C++ class does not fit) ---------------------------


class SelectionActuation(crocoddyl.ActuationModelAbstract):
    """τ = S u with a constant actuation matrix S (nv × nu): ∂τ/∂u = S, ∂τ/∂x = 0. The commands that produce a
    given τ are S⁺ τ (its least-squares inverse)."""

    def __init__(self, state: Any, S: np.ndarray) -> None:
        S = np.asarray(S, dtype=float)
        crocoddyl.ActuationModelAbstract.__init__(self, state, S.shape[1])
        self.S = S
        self.S_pinv = np.linalg.pinv(S)

    def calc(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        if u is not None:
            data.tau[:] = self.S @ u

    def calcDiff(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        pass  # dtau_du = S is set once in createData; dtau_dx stays zero

    def commands(self, data: Any, x: np.ndarray, tau: np.ndarray) -> None:
        data.u[:] = self.S_pinv @ tau

    def torqueTransform(self, data: Any, x: np.ndarray, u: np.ndarray) -> None:
        pass  # Mtau = S⁺ is set once in createData

    def createData(self) -> Any:
        data = crocoddyl.ActuationDataAbstract(self)
        # the bindings hand a matrix with one column (or one row) back as a vector
        data.dtau_du[...] = self.S.reshape(data.dtau_du.shape)
        data.Mtau[...] = self.S_pinv.reshape(data.Mtau.shape)
        data.tau_set = [bool(np.any(row != 0.0)) for row in self.S]
        return data


class _PeriodicStateData(crocoddyl.CostDataAbstract):
    def __init__(self, model: Any, collector: Any) -> None:
        crocoddyl.CostDataAbstract.__init__(self, model, collector)


class PeriodicStateCost(crocoddyl.CostModelAbstract):
    """ℓ = ½ Σᵢ aᵢ rᵢ² on r = (sin q, 1 − cos q, v) (2nq + nv residuals; revolute joints, nq = nv): zero at q = 0
    modulo 2π and v = 0 — the cost of Crocoddyl's double-pendulum example, r = (s₁, s₂, 1 − c₁, 1 − c₂, v₁, v₂).

    ``hessian="gauss_newton"`` (the default, the Hessian of every residual cost of Crocoddyl and of robokit's
    ``PeriodicStateCost``): Rₓᵀ diag(a) Rₓ, per joint a_s c² + a_c s², per velocity a_v. ``hessian="exact"``:
    Σᵢ aᵢ (∇rᵢ ∇rᵢᵀ + rᵢ ∇²rᵢ), per joint a_s (c² − s²) + a_c (s² + (1 − c) c) — the Hessian of Crocoddyl's own
    example (with it the example's 53 iterations are reproduced). ``weights`` are the activation weights a
    (``ActivationModelWeightedQuad``)."""

    HESSIANS = ("gauss_newton", "exact")

    def __init__(self, state: Any, weights: np.ndarray, nu: int, hessian: str = "gauss_newton") -> None:
        if hessian not in self.HESSIANS:
            raise ValueError(f"periodic_state hessian: {hessian!r} is not one of {self.HESSIANS}")
        nq, nv = state.nq, state.nv
        if nq != nv:
            raise ValueError(f"periodic_state needs nq == nv (revolute joints), got nq = {nq}, nv = {nv}")
        a = np.asarray(weights, dtype=float)
        if a.shape != (2 * nq + nv,):
            raise ValueError(f"periodic_state weights: expected {2 * nq + nv} entries, got {a.shape}")
        crocoddyl.CostModelAbstract.__init__(self, state, crocoddyl.ActivationModelWeightedQuad(a), nu)
        self.a = a
        self.nq_ = nq
        self.index_ = np.arange(nq)
        self.exact_ = hessian == "exact"

    def calc(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        n = self.nq_
        q, v = x[:n], x[n:]
        r = np.concatenate([np.sin(q), 1.0 - np.cos(q), v])
        data.residual.r[:] = r
        data.cost = 0.5 * float(np.dot(self.a, r * r))

    def calcDiff(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        n, i = self.nq_, self.index_
        q, v = x[:n], x[n:]
        s, c = np.sin(q), np.cos(q)
        a_s, a_c, a_v = self.a[:n], self.a[n : 2 * n], self.a[2 * n :]
        Rx = data.residual.Rx  # (3n, 2n), written in place; only its diagonal blocks are non-zero
        Rx[i, i] = c
        Rx[n + i, i] = s
        Rx[2 * n + i, n + i] = 1.0
        Lx, Lxx = data.Lx, data.Lxx
        Lx[:n] = a_s * s * c + a_c * (1.0 - c) * s
        Lx[n:] = a_v * v
        if self.exact_:
            Lxx[i, i] = a_s * (c * c - s * s) + a_c * (s * s + (1.0 - c) * c)
        else:
            Lxx[i, i] = a_s * c * c + a_c * s * s
        Lxx[n + i, n + i] = a_v

    def createData(self, collector: Any) -> Any:
        return _PeriodicStateData(self, collector)


class CoMPositionCost(crocoddyl.CostModelAbstract):
    """ℓ = a(c(q) − c*) on the centre of mass c(q) of the whole robot, with ∂r/∂x = (J_c, 0).

    Crocoddyl's ``ResidualModelCoMPosition`` reads ``data.com[0]`` and ``data.Jcom``, which its free forward
    dynamics (``DifferentialActionModelFreeFwdDynamics``) never computes (only the contact dynamics do): under
    it the residual stays −c* with a zero Jacobian (checked on Crocoddyl 3.2.1). This cost computes both
    itself, ``pinocchio.centerOfMass`` and ``pinocchio.jacobianCenterOfMass`` on the knot's Pinocchio data
    (at the knot's own q: the placements the other costs read are unchanged); Gauss–Newton Hessian."""

    def __init__(self, state: Any, model: Any, position: np.ndarray, activation: Any, nu: int) -> None:
        crocoddyl.CostModelAbstract.__init__(self, state, activation, nu)
        self.model_ = model
        self.position_ = np.array(position, dtype=float)
        self.nq_, self.nv_ = state.nq, state.nv

    def calc(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        c = pin.centerOfMass(self.model_, data.shared.pinocchio, x[: self.nq_], False)
        data.residual.r[:] = c - self.position_
        self.activation.calc(data.activation, data.residual.r)
        data.cost = data.activation.a_value

    def calcDiff(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        nv = self.nv_
        J = pin.jacobianCenterOfMass(self.model_, data.shared.pinocchio, x[: self.nq_], False)
        self.activation.calcDiff(data.activation, data.residual.r)
        data.residual.Rx[:, :nv] = J
        data.Lx[:nv] = J.T @ data.activation.Ar
        data.Lxx[:nv, :nv] = J.T @ (data.activation.Arr @ J)


# -- building ------------------------------------------------------------------------------------------------


def _vec(value: Any, name: str, size: int | None = None) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: not a list of numbers ({exc})") from exc
    if a.ndim != 1 or (size is not None and a.shape[0] != size):
        raise ValueError(f"{name}: expected {size if size is not None else 'a'} vector, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite entries")
    return a


def _weight(cost: dict[str, Any], where: str) -> float:
    w = cost.get("weight", 1.0)
    if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or w < 0:
        raise ValueError(f"{where}: weight must be a finite number ≥ 0, got {w!r}")
    return float(w)


def _resolve_urdf(spec: dict[str, Any], extra_dirs: Sequence[str]) -> str:
    urdf = spec.get("urdf")
    if not isinstance(urdf, str) or not urdf:
        raise ValueError("model.urdf: a path is required")
    if os.path.isabs(urdf):
        if not os.path.isfile(urdf):
            raise ValueError(f"model.urdf: no such file {urdf!r}")
        return urdf
    for d in [*(spec.get("package_dirs") or []), *extra_dirs]:
        path = os.path.join(d, urdf)
        if os.path.isfile(path):
            return os.path.abspath(path)
    raise ValueError(f"model.urdf: {urdf!r} is relative and not found in package_dirs or --package-dir")


def load_model(spec: dict[str, Any], extra_dirs: Sequence[str] = ()) -> Any:
    """The Pinocchio model of a problem's ``model`` entry."""
    urdf = _resolve_urdf(spec, list(extra_dirs))
    if spec.get("free_flyer"):
        model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    else:
        model = pin.buildModelFromUrdf(urdf)
    locked = spec.get("locked_joints") or {}
    if locked:
        q_ref = pin.neutral(model)
        ids = []
        for name, value in locked.items():
            if not model.existJointName(name):
                raise ValueError(f"model.locked_joints: no joint {name!r} in {urdf}")
            j = model.getJointId(name)
            joint = model.joints[j]
            values = _vec(np.atleast_1d(value), f"model.locked_joints[{name!r}]", joint.nq)
            q_ref[joint.idx_q : joint.idx_q + joint.nq] = values
            ids.append(j)
        model = pin.buildReducedModel(model, sorted(ids), q_ref)
    gravity = spec.get("gravity")
    if gravity is not None:
        model.gravity = pin.Motion(_vec(gravity, "model.gravity", 3), np.zeros(3))
    return model


def _frame(model: Any, cost: dict[str, Any], where: str) -> int:
    name = cost.get("frame")
    if not isinstance(name, str) or not model.existFrame(name):
        raise ValueError(f"{where}: no frame {name!r} in the model")
    return int(model.getFrameId(name))


def _cost(state: Any, model: Any, nu: int, cost: dict[str, Any], where: str) -> Any:
    kind = cost.get("type")
    weights = cost.get("weights")
    if kind == "periodic_state":
        if weights is None:
            weights = np.ones(2 * state.nq + state.nv)
        return PeriodicStateCost(
            state, _vec(weights, f"{where}.weights"), nu, cost.get("hessian", "gauss_newton")
        )
    if kind == "state":
        ref = cost.get("reference")
        x_ref = state.zero() if ref is None else _vec(ref, f"{where}.reference", state.nx)
        residual = crocoddyl.ResidualModelState(state, x_ref, nu)
    elif kind == "control":
        ref = cost.get("reference")
        u_ref = np.zeros(nu) if ref is None else _vec(ref, f"{where}.reference", nu)
        residual = crocoddyl.ResidualModelControl(state, u_ref)
    elif kind == "frame_placement":
        M = np.asarray(cost.get("placement"), dtype=float)
        if M.shape != (4, 4):
            raise ValueError(f"{where}.placement: expected a 4×4 matrix, got shape {M.shape}")
        placement = pin.SE3(M[:3, :3].copy(), M[:3, 3].copy())
        residual = crocoddyl.ResidualModelFramePlacement(state, _frame(model, cost, where), placement, nu)
    elif kind == "frame_translation":
        p = _vec(cost.get("position"), f"{where}.position", 3)
        residual = crocoddyl.ResidualModelFrameTranslation(state, _frame(model, cost, where), p, nu)
    elif kind == "frame_velocity":
        velocity = cost.get("velocity")
        v = np.zeros(6) if velocity is None else _vec(velocity, f"{where}.velocity", 6)
        residual = crocoddyl.ResidualModelFrameVelocity(
            state, _frame(model, cost, where), pin.Motion(v), pin.ReferenceFrame.LOCAL, nu
        )
    elif kind == "com_position":
        c = _vec(cost.get("position"), f"{where}.position", 3)
        return CoMPositionCost(state, model, c, _activation(weights, 3, where), nu)
    else:
        raise ValueError(f"{where}: unknown cost type {kind!r}")
    return crocoddyl.CostModelResidual(state, _activation(weights, residual.nr, where), residual)


def _activation(weights: Any, nr: int, where: str) -> Any:
    """½ Σ rᵢ² (``weights`` null) or ½ Σ aᵢ rᵢ²."""
    if weights is None:
        return crocoddyl.ActivationModelQuad(nr)
    a = _vec(weights, f"{where}.weights", nr)
    if np.any(a < 0):
        raise ValueError(f"{where}.weights: negative entries")
    return crocoddyl.ActivationModelWeightedQuad(a)


def _costs(state: Any, model: Any, nu: int, costs: list[dict[str, Any]], where: str) -> Any:
    total = crocoddyl.CostModelSum(state, nu)
    for i, cost in enumerate(costs):
        if not isinstance(cost, dict):
            raise ValueError(f"{where}[{i}]: a cost is a JSON object")
        here = f"{where}[{i}]"
        # Crocoddyl's CostModelSum keeps its costs in a map ordered by name: zero-padded indices keep the
        # JSON order (the order of the floating-point sums)
        total.addCost(f"{i:03d}_{cost.get('type')}", _cost(state, model, nu, cost, here), _weight(cost, here))
    return total


def build_problem(problem: dict[str, Any], extra_dirs: Sequence[str] = ()) -> tuple[Any, Any]:
    """(Crocoddyl ShootingProblem, the Pinocchio model) of one problem as data."""
    if not isinstance(problem, dict):
        raise ValueError("a problem is a JSON object")
    model = load_model(problem.get("model") or {}, list(extra_dirs))
    state = crocoddyl.StateMultibody(model)
    dynamics = problem.get("dynamics") or {}
    if dynamics.get("type", "forward_dynamics") != "forward_dynamics":
        raise ValueError(f"dynamics.type: only 'forward_dynamics' is supported, got {dynamics.get('type')!r}")
    if dynamics.get("integrator", "euler") != "euler":
        raise ValueError(
            f"dynamics.integrator: only 'euler' is supported here, got {dynamics.get('integrator')!r}"
        )
    dt = dynamics.get("dt")
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not dt > 0:
        raise ValueError(f"dynamics.dt: a positive number is required, got {dt!r}")
    S = dynamics.get("actuation")
    if S is None:
        actuation = crocoddyl.ActuationModelFull(state)
    else:
        S = np.asarray(S, dtype=float)
        if S.ndim != 2 or S.shape[0] != model.nv:
            raise ValueError(f"dynamics.actuation: expected nv = {model.nv} rows, got shape {S.shape}")
        actuation = SelectionActuation(state, S)
    nu = actuation.nu
    T = problem.get("horizon")
    if isinstance(T, bool) or not isinstance(T, int) or T < 1:
        raise ValueError(f"horizon: an integer ≥ 1 is required, got {T!r}")
    x0 = _vec(problem.get("x0"), "x0", state.nx)
    running_costs = _costs(state, model, nu, problem.get("running_costs") or [], "running_costs")
    terminal_costs = _costs(state, model, nu, problem.get("terminal_costs") or [], "terminal_costs")
    bounds = problem.get("control_bounds")
    running_dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, running_costs)
    terminal_dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, terminal_costs)
    if bounds is not None:
        lower = _vec(bounds.get("lower"), "control_bounds.lower", nu)
        upper = _vec(bounds.get("upper"), "control_bounds.upper", nu)
        if np.any(lower > upper):
            raise ValueError("control_bounds: lower > upper")
        for dam in (running_dam, terminal_dam):
            dam.u_lb, dam.u_ub = lower, upper
    running = crocoddyl.IntegratedActionModelEuler(running_dam, float(dt))
    terminal = crocoddyl.IntegratedActionModelEuler(terminal_dam, 0.0)
    if bounds is not None:
        for m in (running, terminal):
            m.u_lb, m.u_ub = lower, upper
    return crocoddyl.ShootingProblem(x0, [running] * T, terminal), model


def _init(
    problem: dict[str, Any], T: int, nx: int, nu: int
) -> tuple[list[np.ndarray], list[np.ndarray], bool]:
    init = problem.get("init")
    if init is None:
        return [], [], False
    xs = [_vec(x, f"init.xs[{t}]", nx) for t, x in enumerate(init.get("xs") or [])]
    us = [_vec(u, f"init.us[{t}]", nu) for t, u in enumerate(init.get("us") or [])]
    if xs and len(xs) != T + 1:
        raise ValueError(f"init.xs: expected T + 1 = {T + 1} states, got {len(xs)}")
    if us and len(us) != T:
        raise ValueError(f"init.us: expected T = {T} controls, got {len(us)}")
    return xs, us, bool(init.get("is_feasible", False))


def solve_problem(
    problem: dict[str, Any], options: dict[str, Any], extra_dirs: Sequence[str] = ()
) -> dict[str, Any]:
    """Build one problem, solve it ``repeats`` times (a fresh solver each) and return its RESULT."""
    name = str(problem.get("name", "")) if isinstance(problem, dict) else ""
    opts = {**options, **{k: problem[k] for k in ("solver",) if isinstance(problem, dict) and k in problem}}
    solver_name = opts["solver"]
    if solver_name not in SOLVERS:
        raise ValueError(f"solver: {solver_name!r} is not one of {sorted(SOLVERS)}")
    shooting, _ = build_problem(problem, extra_dirs)
    shooting.nthreads = int(opts["nthreads"])
    T, nx = shooting.T, shooting.nx
    nu = shooting.runningModels[0].nu
    xs0, us0, feasible = _init(problem, T, nx, nu)
    cls = SOLVERS[solver_name]
    max_iterations, threshold = int(opts["max_iterations"]), float(opts["threshold"])
    times: list[float] = []
    first: dict[str, Any] = {}
    for k in range(max(1, int(opts["repeats"]))):
        solver = cls(shooting)
        solver.th_stop = threshold
        t0 = time.perf_counter()
        converged = solver.solve(xs0, us0, max_iterations, feasible)
        times.append(time.perf_counter() - t0)
        if k == 0:
            first = {
                "final_cost": float(solver.cost),
                "iterations": int(solver.iter),
                "converged": bool(converged),
                "stop": float(solver.stop),
                "feasibility": float(solver.ffeas),
                "xs": np.array(solver.xs).tolist(),
                "us": np.array(solver.us).tolist(),
            }
    return {
        "name": name,
        "solver": solver_name,
        **first,
        "median_s": float(np.median(times)),
        "times": times,
        "repeats": len(times),
        "max_iterations": max_iterations,
        "threshold": threshold,
        "nthreads": int(shooting.nthreads),
        "crocoddyl": crocoddyl.__version__,
        "pinocchio": pin.__version__,
    }


def _request(doc: Any) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    if isinstance(doc, list):
        return doc, dict(DEFAULTS)
    if isinstance(doc, dict) and "problems" in doc:
        problems = doc["problems"]
        if not isinstance(problems, list):
            raise ValueError("problems: a list is required")
        options = dict(DEFAULTS)
        for key in DEFAULTS:
            if doc.get(key) is not None:
                options[key] = doc[key]
        return problems, options
    if isinstance(doc, dict) and "model" in doc:
        return [doc], dict(DEFAULTS)
    raise ValueError('a request is {"problems": [...], ...}, a list of problems or one problem')


def run(doc: Any, extra_dirs: Sequence[str] = (), overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The output document of a request (parsed JSON)."""
    problems, options = _request(doc)
    options.update({k: v for k, v in (overrides or {}).items() if v is not None})
    if options["solver"] not in SOLVERS:
        raise ValueError(f"solver: {options['solver']!r} is not one of {sorted(SOLVERS)}")
    results = []
    for i, problem in enumerate(problems):
        try:
            results.append(solve_problem(problem, options, list(extra_dirs)))
        except Exception as exc:  # one problem's failure is reported, the others still run
            name = problem.get("name", f"#{i}") if isinstance(problem, dict) else f"#{i}"
            results.append({"name": name, "error": f"{type(exc).__name__}: {exc}"})
    return {
        "crocoddyl": crocoddyl.__version__,
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "results": results,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Solve problems as data with Crocoddyl (robokit bench control)"
    )
    parser.add_argument("request", nargs="?", default="-", help="the request JSON file ('-': stdin)")
    parser.add_argument("--output", "-o", default="-", help="where to write the results JSON ('-': stdout)")
    parser.add_argument("--package-dir", action="append", default=[], help="a folder for relative URDF paths")
    parser.add_argument("--solver", choices=sorted(SOLVERS))
    parser.add_argument("--max-iterations", type=int)
    parser.add_argument("--repeats", type=int)
    parser.add_argument("--threshold", type=float)
    parser.add_argument("--nthreads", type=int)
    args = parser.parse_args(argv)
    try:
        if args.request == "-":
            doc = json.load(sys.stdin)
        else:
            with open(args.request, encoding="utf-8") as f:
                doc = json.load(f)
        overrides = {
            "solver": args.solver,
            "max_iterations": args.max_iterations,
            "repeats": args.repeats,
            "threshold": args.threshold,
            "nthreads": args.nthreads,
        }
        out = _quiet(run, doc, args.package_dir, overrides)
    except (OSError, ValueError) as exc:  # a malformed request or problem: a ValueError saying where
        print(f"crocoddyl_runner: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(out)
    if args.output == "-":
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
    else:
        with open(args.output, "w", encoding="utf-8") as f:
            f.write(text)
    return 0


def _quiet(fn: Any, *args: Any) -> Any:
    """``fn(*args)`` with the standard output (file descriptor 1) sent to the standard error: whatever the
    libraries print there while solving (C++ warnings, callbacks) stays out of the JSON."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        return fn(*args)
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


if __name__ == "__main__":
    sys.exit(main())
