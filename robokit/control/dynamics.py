"""Discretised dynamics x⁺ = f(x, u) of an optimal control problem (§8, on Chapter 5's dynamics).

- :class:`ForwardDynamics`  the robot's forward dynamics q̈ = ABA(q, v, τ) (§5.2) with τ = S u (S the
  actuation matrix, nv × nu; the identity when every joint is driven), integrated over one step Δt by
  semi-implicit Euler, v⁺ = v + Δt q̈, q⁺ = q ⊕ Δt v⁺ (the integrator of Crocoddyl's
  ``IntegratedActionModelEuler``), or RK4. Its Jacobians Fx = ∂x⁺/∂x and Fu = ∂x⁺/∂u (tangent coordinates,
  :mod:`robokit.control.state`) are the chain rule through the integrator of Pinocchio's analytical ABA
  derivatives ∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ = M⁻¹ [Carpentier, Mansard 2018], never finite differences.
- :class:`LinearDynamics`   x⁺ = A x + B u + c (LQR's system).

Second-order terms. DDP [Jacobson, Mayne 1970] adds Σᵢ λᵢ ∇²fᵢ to the Hessians of its Q-function (λ = V′ₓ,
the gradient of the value function at the next knot). :meth:`Dynamics.hessian_product` gives this contraction
as the Jacobian of z ↦ [Fx Fu]ᵀ λ (z = (δx, δu)), by central differences of the analytical first derivatives
(step 1e-6, error O(h²)): Pinocchio's second-order RNEA derivatives give ∂²τ/∂q², not the ∂²q̈ of ABA, and
their chain rule through M⁻¹ and the integrator costs more than 2(ndx + nu) first-derivative calls. A
documented approximation, which the tests compare with finite differences of f itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import _as_float_array, check_finite, choice, scalar, vector
from robokit._validate import robot as check_robot
from robokit.control.state import MultibodyState, State, VectorState
from robokit.errors import DimensionError, InvalidArgument, UnsupportedJoint

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["INTEGRATORS", "Dynamics", "ForwardDynamics", "LinearDynamics"]

#: The integrators of :class:`ForwardDynamics`.
INTEGRATORS = ("euler", "rk4")

#: Step of the central differences of :meth:`Dynamics.hessian_product`.
_HESSIAN_STEP = 1e-6


class Dynamics:
    """x⁺ = f(x, u) over one step of ``dt`` [s] on ``state``, with ``nu`` controls."""

    state: State
    nu: int
    dt: float

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x⁺ ``(nx,)``."""
        raise NotImplementedError

    def derivatives(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x⁺, Fx = ∂x⁺/∂x (ndx × ndx), Fu = ∂x⁺/∂u (ndx × nu)), in tangent coordinates."""
        raise NotImplementedError

    def hessian_product(self, x: np.ndarray, u: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """Σᵢ λᵢ ∇²_z fᵢ ((ndx + nu) × (ndx + nu), z = (δx, δu)): central differences of the analytical
        [Fx Fu]ᵀ λ along each tangent direction, symmetrised (module docstring)."""
        ndx, nu = self.state.ndx, self.nu
        n = ndx + nu
        H = np.empty((n, n))
        h = _HESSIAN_STEP
        for i in range(n):
            rows = []
            for sign in (1.0, -1.0):
                if i < ndx:
                    dx = np.zeros(ndx)
                    dx[i] = sign * h
                    xi, ui = self.state.integrate(x, dx), u
                else:
                    xi, ui = x, u.copy()
                    ui[i - ndx] += sign * h
                _, Fx, Fu = self.derivatives(xi, ui)
                # F(z) maps into the tangent space at f(z), λ lives at f(z̄): taken as it is (exact on flat
                # spaces; on SO(3)/SE(3) an O(h) approximation of the transport, part of the documented one)
                rows.append(np.concatenate([Fx.T @ lam, Fu.T @ lam]))
            H[i] = (rows[0] - rows[1]) / (2.0 * h)
        return 0.5 * (H + H.T)


class LinearDynamics(Dynamics):
    """x⁺ = A x + B u + c on ℝⁿ (n = A's size), with ``dt`` the time a step stands for (it scales the running
    costs, 1 by default: a discrete-time problem)."""

    def __init__(self, A: Any, B: Any, c: Any = None, *, dt: float = 1.0) -> None:
        A_arr = _as_float_array(A, "A")
        if A_arr.ndim != 2 or A_arr.shape[0] != A_arr.shape[1]:
            raise DimensionError("A (n × n)", (-1, -1), A_arr.shape)
        n = A_arr.shape[0]
        check_finite(A_arr, "A")
        B_arr = _as_float_array(B, "B")
        if B_arr.ndim == 1:
            B_arr = B_arr.reshape(n, -1) if B_arr.shape == (n,) else B_arr
        if B_arr.ndim != 2 or B_arr.shape[0] != n:
            raise DimensionError("B (n × m)", (n, -1), B_arr.shape)
        check_finite(B_arr, "B")
        self.A, self.B = A_arr.copy(), B_arr.copy()
        self.c = np.zeros(n) if c is None else vector(_as_float_array(c, "c"), n, "c").copy()
        for M in (self.A, self.B, self.c):
            M.flags.writeable = False
        self.state = VectorState(n)
        self.nu = self.B.shape[1]
        self.dt = scalar(dt, "dt", positive=True)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self.A @ x + self.B @ u + self.c

    def derivatives(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.step(x, u), self.A, self.B

    def hessian_product(self, x: np.ndarray, u: np.ndarray, lam: np.ndarray) -> np.ndarray:
        n = self.state.ndx + self.nu
        return np.zeros((n, n))

    def __repr__(self) -> str:
        return f"LinearDynamics(n={self.state.nx}, m={self.nu})"


class ForwardDynamics(Dynamics):
    """The robot's forward dynamics (ABA) with τ = S u, discretised over ``dt`` [s] by ``integrator``.

    Args:
        robot: the robot (its ``model.gravity`` applies).
        dt: the step Δt [s] > 0.
        integrator: ``"euler"`` (semi-implicit: v⁺ = v + Δt q̈, q⁺ = q ⊕ Δt v⁺) or ``"rk4"`` (the classical
            scheme on the tangent space at x; joints that are vector spaces or S¹ only — its derivatives on
            SO(3)/SE(3) would need the transport of every stage; use ``"euler"`` there).
        actuation: S ``(nv, nu)``: the joint torques of the controls (an under-actuated robot: the acrobot's
            [[0], [1]], a free-flyer's thrusters); ``None`` for S = I (nu = nv).

    Raises:
        InvalidArgument: bad dt or integrator. DimensionError: S not nv × nu. UnsupportedJoint: RK4 on a
            robot with a free-flyer, planar or spherical joint.
    """

    def __init__(self, robot: Robot, *, dt: float, integrator: str = "euler", actuation: Any = None) -> None:
        self.robot = check_robot(robot)
        self.model = robot.model
        self.data = robot.model.createData()
        self.state: MultibodyState = MultibodyState(robot)
        self.dt = scalar(dt, "dt", positive=True)
        self.integrator = choice(integrator, INTEGRATORS, "integrator")
        nv = robot.model.nv
        if actuation is None:
            self.actuation: np.ndarray | None = None
            self.nu = nv
        else:
            S = _as_float_array(actuation, "actuation")
            if S.ndim == 1 and S.shape == (nv,):
                S = S.reshape(nv, 1)
            if S.ndim != 2 or S.shape[0] != nv or S.shape[1] < 1:
                raise DimensionError(f"actuation (nv × nu, nv = {nv})", (nv, -1), S.shape)
            check_finite(S, "actuation")
            self.actuation = S.copy()
            self.actuation.flags.writeable = False
            self.nu = S.shape[1]
        if self.integrator == "rk4" and not self.state.euclidean:
            raise UnsupportedJoint(
                f"ForwardDynamics(integrator='rk4') on {robot.name!r}: its derivatives are implemented for joints "
                "that are vector spaces or S¹ only (this robot has a free-flyer, planar or spherical joint); "
                "use integrator='euler'"
            )
        self._eye = np.eye(nv)

    # τ = S u
    def _tau(self, u: np.ndarray) -> np.ndarray:
        return u if self.actuation is None else self.actuation @ u

    def _acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return pin.aba(self.model, self.data, q, v, tau)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        nq, dt, model = self.state.nq, self.dt, self.model
        q, v = x[:nq], x[nq:]
        tau = self._tau(u)
        if self.integrator == "euler":
            v1 = v + dt * self._acceleration(q, v, tau)
            return np.concatenate([pin.integrate(model, q, dt * v1), v1])
        # RK4 on the tangent at x (flat joints: q ⊕ δ is exact and its Jacobians are I)
        k1v, k1a = v, self._acceleration(q, v, tau)
        q2, v2 = pin.integrate(model, q, 0.5 * dt * k1v), v + 0.5 * dt * k1a
        k2v, k2a = v2, self._acceleration(q2, v2, tau)
        q3, v3 = pin.integrate(model, q, 0.5 * dt * k2v), v + 0.5 * dt * k2a
        k3v, k3a = v3, self._acceleration(q3, v3, tau)
        q4, v4 = pin.integrate(model, q, dt * k3v), v + dt * k3a
        k4v, k4a = v4, self._acceleration(q4, v4, tau)
        dq = dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        dv = dt / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
        return np.concatenate([pin.integrate(model, q, dq), v + dv])

    def _aba_derivatives(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q̈, ∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂u = M⁻¹S)."""
        # q̈ from ABA itself, not computeABADerivatives' data.ddq (equal to ~1e-11): x⁺ must be step()'s to the bit,
        # or a rollout's gaps f(x_t, u_t) ⊖ x_{t+1} come out ~1e-14 instead of 0 and FDDP takes it as infeasible
        a = pin.aba(self.model, self.data, q, v, tau).copy()
        da_dq, da_dv, Minv = pin.computeABADerivatives(self.model, self.data, q, v, tau)
        da_du = Minv if self.actuation is None else Minv @ self.actuation
        return a, da_dq, da_dv, da_du

    def derivatives(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.integrator == "rk4":
            return self._rk4_derivatives(x, u)
        nq, nv, dt, model = self.state.nq, self.state.nv, self.dt, self.model
        q, v = x[:nq], x[nq:]
        a, da_dq, da_dv, da_du = self._aba_derivatives(q, v, self._tau(u))
        v1 = v + dt * a
        dq = dt * v1
        q1 = pin.integrate(model, q, dq)
        # ∂v⁺/∂(q, v, u) and ∂(Δt v⁺)/∂(q, v, u)
        Fx = np.empty((2 * nv, 2 * nv))
        Fu = np.empty((2 * nv, self.nu))
        dv1_dq, dv1_dv, dv1_du = dt * da_dq, self._eye + dt * da_dv, dt * da_du
        if self.state.euclidean:
            Fx[:nv, :nv] = self._eye + dt * dv1_dq
            Fx[:nv, nv:] = dt * dv1_dv
            Fu[:nv] = dt * dv1_du
        else:
            Jq = pin.dIntegrate(model, q, dq, pin.ArgumentPosition.ARG0)
            Jdq = pin.dIntegrate(model, q, dq, pin.ArgumentPosition.ARG1)
            Fx[:nv, :nv] = Jq + dt * (Jdq @ dv1_dq)
            Fx[:nv, nv:] = dt * (Jdq @ dv1_dv)
            Fu[:nv] = dt * (Jdq @ dv1_du)
        Fx[nv:, :nv] = dv1_dq
        Fx[nv:, nv:] = dv1_dv
        Fu[nv:] = dv1_du
        return np.concatenate([q1, v1]), Fx, Fu

    def _rk4_derivatives(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The chain rule through the four stages; on flat joints every ⊕ has Jacobians I, so stage i's state
        x_i = x ⊕ c_i Δt k_{i−1} varies as δx_i = δx + c_i Δt δk_{i−1} and k_i = g(x_i) as G_i δx_i + G_u,i δu,
        G = [[0, I], [∂q̈/∂q, ∂q̈/∂v]], G_u = [[0], [M⁻¹S]]."""
        nq, nv, dt, model = self.state.nq, self.state.nv, self.dt, self.model
        q, v = x[:nq], x[nq:]
        tau = self._tau(u)
        n, m = 2 * nv, self.nu
        eye = np.eye(n)
        ks, dks_dx, dks_du = [], [], []
        qi, vi = q, v
        dxi_dx, dxi_du = eye, np.zeros((n, m))
        for c in (0.5, 0.5, 1.0, None):
            a, da_dq, da_dv, da_du = self._aba_derivatives(qi, vi, tau)
            k = np.concatenate([vi, a])
            G = np.zeros((n, n))
            G[:nv, nv:] = self._eye
            G[nv:, :nv], G[nv:, nv:] = da_dq, da_dv
            dk_dx = G @ dxi_dx
            dk_du = G @ dxi_du
            dk_du[nv:] += da_du
            ks.append(k)
            dks_dx.append(dk_dx)
            dks_du.append(dk_du)
            if c is None:
                break
            qi = pin.integrate(model, q, c * dt * k[:nv])
            vi = v + c * dt * k[nv:]
            dxi_dx = eye + c * dt * dk_dx
            dxi_du = c * dt * dk_du
        dx = dt / 6.0 * (ks[0] + 2.0 * ks[1] + 2.0 * ks[2] + ks[3])
        Fx = eye + dt / 6.0 * (dks_dx[0] + 2.0 * dks_dx[1] + 2.0 * dks_dx[2] + dks_dx[3])
        Fu = dt / 6.0 * (dks_du[0] + 2.0 * dks_du[1] + 2.0 * dks_du[2] + dks_du[3])
        x1 = np.concatenate([pin.integrate(model, q, dx[:nv]), v + dx[nv:]])
        return x1, Fx, Fu

    def __repr__(self) -> str:
        return f"ForwardDynamics({self.robot.name!r}, dt={self.dt:g}, integrator={self.integrator!r}, nu={self.nu})"


def _check_dynamics(dynamics: Any, name: str = "dynamics") -> Dynamics:
    if not isinstance(dynamics, Dynamics):
        raise InvalidArgument(
            f"{name}: expected a robokit.control dynamics (ForwardDynamics, LinearDynamics), "
            f"received {type(dynamics).__name__}"
        )
    return dynamics
