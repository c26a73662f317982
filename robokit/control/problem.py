"""The shooting problem of optimal control (§8, §6.3.3): T knots of dynamics and cost, and a terminal cost.

    min_{x_0..T, u_0..T−1}   Σ_{t<T} Δt ℓ_t(x_t, u_t) + ℓ_T(x_T)
    subject to               x_0 = x̂_0,   x_{t+1} = f_t(x_t, u_t),   u⁻ ≤ u_t ≤ u⁺ (box-DDP only)

Direct multiple shooting keeps every x_t as a variable and the dynamics as constraints, whose defects
("gaps") f_t(x_t, u_t) ⊖ x_{t+1} FDDP closes while it descends; single shooting (iLQR, DDP) keeps only the
u_t and the states of the rollout x_{t+1} = f_t(x_t, u_t) [Mastalli et al. 2020].

- :class:`Knot`  one time step: a :mod:`dynamics <robokit.control.dynamics>` f_t, the costs of ℓ_t
  (:mod:`robokit.control.costs`, summed and scaled by the dynamics' Δt: the rectangle rule of the running cost's
  integral) and optional control bounds; the terminal knot has no dynamics and an unscaled cost.
- :class:`ShootingProblem`  x̂_0, the T running knots, the terminal knot; :meth:`~ShootingProblem.cost` and
  :meth:`~ShootingProblem.rollout` for any trajectory, and the evaluations the solvers call once per
  iteration into arrays stacked over t.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from robokit._validate import _as_float_array, all_finite, box_bounds, check_finite, integer
from robokit.control.costs import Cost, Kinematics
from robokit.control.dynamics import Dynamics, ForwardDynamics, _check_dynamics
from robokit.control.state import MultibodyState, State
from robokit.errors import DimensionError, InvalidArgument

__all__ = ["Derivatives", "Knot", "ShootingProblem"]


class Knot:
    """One knot: x⁺ = f(x, u) and the cost Δt Σ_c ℓ_c(x, u) (running), or ℓ_T(x) = Σ_c ℓ_c(x) (terminal,
    ``dynamics=None``: give its ``state``).

    Args:
        dynamics: the discretised dynamics (:class:`~robokit.control.ForwardDynamics`,
            :class:`~robokit.control.LinearDynamics`), or None for a terminal knot.
        costs: the costs (:mod:`robokit.control.costs`); a terminal knot's may not depend on u.
        state: the state space (terminal knot; default: the dynamics').
        lower, upper: control bounds u⁻ ≤ u ≤ u⁺ ``(nu,)`` for box-DDP (±inf: none).

    Raises:
        InvalidArgument: not a dynamics, not costs, a cost on u at the terminal knot, a cost on another robot,
            lower > upper. DimensionError: a cost's size does not match the state or the controls.
    """

    def __init__(
        self,
        dynamics: Dynamics | None,
        costs: Sequence[Cost] = (),
        *,
        state: State | None = None,
        lower: Any = None,
        upper: Any = None,
    ) -> None:
        self.dynamics = None if dynamics is None else _check_dynamics(dynamics)
        if self.dynamics is None and state is None:
            raise InvalidArgument("Knot: a terminal knot (dynamics=None) needs its state=")
        self.state: State = self.dynamics.state if self.dynamics is not None else state  # type: ignore[assignment]
        if self.dynamics is not None and state is not None and state.nx != self.dynamics.state.nx:
            raise DimensionError("Knot: state (nx)", (self.dynamics.state.nx,), (state.nx,))
        self.nu = self.dynamics.nu if self.dynamics is not None else 0
        self.scale = self.dynamics.dt if self.dynamics is not None else 1.0
        if isinstance(costs, Cost):
            costs = (costs,)
        self.costs = tuple(costs)
        robot = getattr(self.state, "robot", None)
        for i, c in enumerate(self.costs):
            if not isinstance(c, Cost):
                raise InvalidArgument(
                    f"Knot: costs[{i}]: expected a robokit.control cost, received {type(c).__name__}"
                )
            if c.block == "u" and self.dynamics is None:
                raise InvalidArgument(
                    f"Knot: costs[{i}] ({type(c).__name__}) depends on u; a terminal knot has none"
                )
            if c.block == "u" and c.nr != self.nu:
                raise DimensionError(f"Knot: costs[{i}] ({type(c).__name__}) size (nu)", (self.nu,), (c.nr,))
            if c.robot is not None and (robot is None or c.robot.model is not robot.model):
                raise InvalidArgument(
                    f"Knot: costs[{i}] ({type(c).__name__}) is on another robot than the knot's state"
                )
            cstate = getattr(c, "state", None)
            if cstate is not None and cstate.nx != self.state.nx:
                raise DimensionError(
                    f"Knot: costs[{i}] ({type(c).__name__}) state (nx)", (self.state.nx,), (cstate.nx,)
                )
        self.needs: frozenset[str] = frozenset().union(*(c.needs for c in self.costs))
        self._kin = Kinematics(robot) if self.needs and robot is not None else None
        nv = self.state.ndx // 2
        self._slices = {"x": slice(0, self.state.ndx), "q": slice(0, nv), "v": slice(nv, self.state.ndx)}
        if lower is None and upper is None:
            self.bounds: tuple[np.ndarray, np.ndarray] | None = None
        else:
            if self.dynamics is None:
                raise InvalidArgument("Knot: control bounds on a terminal knot (it has no control)")
            lo, hi = box_bounds(
                np.full(self.nu, -np.inf) if lower is None else lower,
                np.full(self.nu, np.inf) if upper is None else upper,
                self.nu,
                "Knot: control bounds",
            )
            for b in (lo, hi):
                b.flags.writeable = False
            self.bounds = (lo, hi)

    def calc(
        self, x: np.ndarray, u: np.ndarray | None, *, step: bool = True
    ) -> tuple[np.ndarray | None, float]:
        """(x⁺ — None for a terminal knot or with ``step=False`` —, the knot's cost)."""
        if self._kin is not None:
            self._kin.compute(x, self.needs, False)
        cost = 0.0
        for c in self.costs:
            cost += c.value_of(c.residual(self._kin, x, u))  # type: ignore[arg-type]
        xn = self.dynamics.step(x, u) if step and self.dynamics is not None and u is not None else None
        return xn, self.scale * cost

    def calc_diff(self, x: np.ndarray, u: np.ndarray | None, out: Derivatives, t: int) -> float:
        """Write f_t's and ℓ_t's derivatives into row t of ``out`` (scaled by Δt) and return the cost."""
        if self.dynamics is not None and u is not None:
            out.xnext[t], out.Fx[t], out.Fu[t] = self.dynamics.derivatives(x, u)
        if self._kin is not None:
            self._kin.compute(x, self.needs, True)
        lx, lxx = out.lx[t], out.lxx[t]
        lx[:] = 0.0
        lxx[:] = 0.0
        terminal = t == out.T
        if not terminal:
            lu, luu = out.lu[t], out.luu[t]
            lu[:] = 0.0
            luu[:] = 0.0
        cost = 0.0
        sl = self._slices
        for c in self.costs:
            if c.block == "u":
                cost += c.add_derivatives(self._kin, x, u, lu, luu)  # type: ignore[arg-type]
            else:
                s = sl[c.block]
                cost += c.add_derivatives(self._kin, x, u, lx[s], lxx[s, s])  # type: ignore[arg-type]
        if self.scale != 1.0:
            lx *= self.scale
            lxx *= self.scale
            if not terminal:
                lu *= self.scale
                luu *= self.scale
        return self.scale * cost


@dataclass
class Derivatives:
    """The derivatives of every knot at a trajectory, stacked over t (what one backward pass reads).

    Fx (T, ndx, ndx), Fu (T, ndx, nu), xnext (T, nx) = f_t(x_t, u_t); lx (T+1, ndx), lxx (T+1, ndx, ndx) (row T:
    the terminal cost), lu (T, nu), luu (T, nu, nu). The costs are Gauss–Newton and separable in x and u, so
    ℓ_xu = 0.
    """

    T: int
    Fx: np.ndarray
    Fu: np.ndarray
    xnext: np.ndarray
    lx: np.ndarray
    lu: np.ndarray
    lxx: np.ndarray
    luu: np.ndarray

    @classmethod
    def empty(cls, T: int, nx: int, ndx: int, nu: int) -> Derivatives:
        return cls(
            T,
            np.zeros((T, ndx, ndx)),
            np.zeros((T, ndx, nu)),
            np.zeros((T, nx)),
            np.zeros((T + 1, ndx)),
            np.zeros((T, nu)),
            np.zeros((T + 1, ndx, ndx)),
            np.zeros((T, nu, nu)),
        )


class ShootingProblem:
    """x̂_0, T running knots and a terminal knot (module docstring).

    Args:
        x0: the initial state x̂_0 ``(nx,)`` (for a robot, (q, v) with nq + nv entries).
        running: one :class:`Knot` used for every t (give ``horizon``), or a sequence of T knots (time-varying
            costs: a moving target, a path).
        terminal: the terminal :class:`Knot` (dynamics None), or a sequence of costs for one.
        horizon: T ≥ 1 when ``running`` is a single knot.

    Raises:
        InvalidArgument: T < 1, knots that are not Knots, a running knot without dynamics or a terminal one
            with, knots on different state spaces or control sizes. DimensionError, NonFiniteInput,
            InvalidConfiguration: a bad x0.
    """

    def __init__(
        self,
        x0: Any,
        running: Knot | Sequence[Knot],
        terminal: Knot | Sequence[Cost],
        *,
        horizon: int | None = None,
        name: str = "",
    ) -> None:
        if isinstance(running, Knot):
            if horizon is None:
                raise InvalidArgument("ShootingProblem: give horizon= (T) with a single running knot")
            T = integer(horizon, "horizon (T)", minimum=1)
            knots: tuple[Knot, ...] = (running,) * T
        elif isinstance(running, (list, tuple)):
            knots = tuple(running)
            if horizon is not None and integer(horizon, "horizon (T)", minimum=1) != len(knots):
                raise InvalidArgument(f"horizon = {horizon} but {len(knots)} running knots were given")
            if not knots:
                raise InvalidArgument(
                    "horizon (T): expected at least one running knot, received none (T = 0)"
                )
        else:
            raise InvalidArgument(
                f"running: expected a Knot or a sequence of Knots, received {type(running).__name__}"
            )
        for t, k in enumerate(knots):
            if not isinstance(k, Knot):
                raise InvalidArgument(f"running[{t}]: expected a Knot, received {type(k).__name__}")
            if k.dynamics is None:
                raise InvalidArgument(f"running[{t}]: a running knot needs dynamics")
        first = knots[0]
        if isinstance(terminal, (list, tuple, Cost)):
            terminal = Knot(None, terminal, state=first.state)
        elif not isinstance(terminal, Knot):
            raise InvalidArgument(
                f"terminal: expected a Knot or a sequence of costs, received {type(terminal).__name__}"
            )
        if terminal.dynamics is not None:
            raise InvalidArgument("terminal: the terminal knot has no dynamics: Knot(None, costs, state=...)")
        for t, k in enumerate((*knots, terminal)):
            if k.state.nx != first.state.nx or k.state.ndx != first.state.ndx:
                raise DimensionError(
                    f"knot {t}: state size (nx, ndx)",
                    (first.state.nx, first.state.ndx),
                    (k.state.nx, k.state.ndx),
                )
            if k is not terminal and k.nu != first.nu:
                raise DimensionError(f"knot {t}: control size nu", (first.nu,), (k.nu,))
        self.running, self.terminal = knots, terminal
        self.state = first.state
        self.horizon, self.nu = len(knots), first.nu
        self.nx, self.ndx = self.state.nx, self.state.ndx
        x0_arr = self.state.check(x0, "x0")
        x0_arr.flags.writeable = False
        self.x0 = x0_arr
        self.name = name
        self.has_bounds = any(k.bounds is not None for k in knots)

    # --- validated entry points ---------------------------------------------------------------------------
    def check_controls(self, us: Any, name: str = "us") -> np.ndarray:
        arr = _as_float_array(us, name)
        if arr.shape != (self.horizon, self.nu):
            raise DimensionError(f"{name} (T × nu)", (self.horizon, self.nu), arr.shape)
        check_finite(arr, name)
        return arr

    def check_states(self, xs: Any, name: str = "xs") -> np.ndarray:
        arr = _as_float_array(xs, name)
        if arr.shape != (self.horizon + 1, self.nx):
            raise DimensionError(f"{name} ((T + 1) × nx)", (self.horizon + 1, self.nx), arr.shape)
        return np.array([self.state.check(x, f"{name}[{t}]") for t, x in enumerate(arr)])

    def cost(self, xs: Any, us: Any) -> float:
        """Σ_t Δt ℓ_t(x_t, u_t) + ℓ_T(x_T) of a trajectory (the states need not satisfy the dynamics)."""
        return self._cost(self.check_states(xs), self.check_controls(us))

    def rollout(self, us: Any) -> np.ndarray:
        """The states (T + 1, nx) from x̂_0 under the dynamics: x_{t+1} = f_t(x_t, u_t). Non-finite once the
        dynamics diverge (the rows after are NaN)."""
        xs, _ = self._rollout(self.check_controls(us))
        return xs

    # --- unvalidated, for the solvers --------------------------------------------------------------------
    def _cost(self, xs: np.ndarray, us: np.ndarray) -> float:
        """The cost; inf when it overflows (a diverged trajectory), without numpy's warning."""
        total = 0.0
        with np.errstate(over="ignore", invalid="ignore"):
            for t, k in enumerate(self.running):
                total += k.calc(xs[t], us[t], step=False)[1] if k.costs else 0.0
            total += self.terminal.calc(xs[-1], None)[1]
        return total if np.isfinite(total) else np.inf

    def _rollout(self, us: np.ndarray, x0: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """(xs, cost) of the rollout; xs rows after a non-finite state are NaN and the cost is inf (the
        overflow of a diverging rollout raises no numpy warning)."""
        xs = np.full((self.horizon + 1, self.nx), np.nan)
        xs[0] = self.x0 if x0 is None else x0
        cost = 0.0
        with np.errstate(over="ignore", invalid="ignore"):
            for t, k in enumerate(self.running):
                xn, c = k.calc(xs[t], us[t])
                cost += c
                if not all_finite(xn):  # type: ignore[arg-type]
                    return xs, np.inf
                xs[t + 1] = xn
            cost += self.terminal.calc(xs[-1], None)[1]
        return xs, cost if np.isfinite(cost) else np.inf

    def _calc_diff(self, xs: np.ndarray, us: np.ndarray, out: Derivatives) -> float:
        cost = 0.0
        for t, k in enumerate(self.running):
            cost += k.calc_diff(xs[t], us[t], out, t)
        return cost + self.terminal.calc_diff(xs[-1], None, out, self.horizon)

    def derivatives(self) -> Derivatives:
        """Empty stacked arrays for :meth:`_calc_diff`."""
        return Derivatives.empty(self.horizon, self.nx, self.ndx, self.nu)

    # --- as data ----------------------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """The problem as data, for a peer solver in another process (``robokit bench control``): the robot's
        URDF and load options, x̂_0, T, the dynamics and the costs of the first running knot and of the
        terminal knot (time-invariant problems only).

        Raises:
            InvalidArgument: the knots differ over time, the dynamics are not a robot's forward dynamics with
                Euler, or a cost has no description.
        """
        k0 = self.running[0]
        if any(k is not k0 for k in self.running):
            raise InvalidArgument("describe(): time-varying knots have no description as data")
        dyn = k0.dynamics
        if not isinstance(dyn, ForwardDynamics) or not isinstance(self.state, MultibodyState):
            raise InvalidArgument("describe(): only problems on a robot's ForwardDynamics are described")
        if dyn.integrator != "euler":
            raise InvalidArgument(
                f"describe(): only Euler steps are described (this problem: {dyn.integrator})"
            )
        robot = dyn.robot
        if robot.urdf_path is None:
            raise InvalidArgument(f"describe(): {robot.name!r} was not loaded from a URDF file")
        for c in (*k0.costs, *self.terminal.costs):
            if type(c).describe is Cost.describe:
                raise InvalidArgument(f"describe(): {type(c).__name__} has no description as data")
        model_info = getattr(robot, "load_options", None) or {}
        desc: dict[str, Any] = {
            "name": self.name,
            "model": {
                "urdf": robot.urdf_path,
                **model_info,
                "gravity": np.asarray(robot.model.gravity.linear).tolist(),
            },
            "x0": self.x0.tolist(),
            "horizon": self.horizon,
            "dynamics": {
                "type": "forward_dynamics",
                "dt": dyn.dt,
                "integrator": dyn.integrator,
                "actuation": None if dyn.actuation is None else dyn.actuation.tolist(),
            },
            "running_costs": [c.describe() for c in k0.costs],
            "terminal_costs": [c.describe() for c in self.terminal.costs],
            "control_bounds": None
            if k0.bounds is None
            else {"lower": k0.bounds[0].tolist(), "upper": k0.bounds[1].tolist()},
        }
        return desc

    def __repr__(self) -> str:
        return f"ShootingProblem({self.name or '…'}: T={self.horizon}, nx={self.nx}, nu={self.nu})"
