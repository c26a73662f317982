"""Model-predictive control (§8): solve the optimal control problem over a receding horizon, apply its first
control, measure the state, solve again.

Every control period Δt the controller builds the problem from the measured state x̂ and the time t (a moving
target moves with t), warm-starts the solver with the previous solution shifted by one knot — (x_1 … x_T, f(x_T, ū)) and
(u_1 … u_{T−1}, ū), ū the quasi-static control at x_T — and applies u = u_0 + K_0 (x ⊖ x_0) (the solution's feedback gain, so that
the simulator's finer steps between two solves see a locally optimal policy, not a constant torque). The
warm start is what makes MPC affordable: the shifted solution is nearly optimal, so a few iterations suffice
(``MPCResult.iterations`` shows it; ``warm_start=False`` solves each problem from the default guess, the
quasi-static controls of :func:`~robokit.control.solve.quasi_static`).

:meth:`MPC.run` closes the loop around robokit's simulators: :func:`robokit.dynamics.simulate` (no contacts:
ABA and RK4 at ``sim_dt``) or a :class:`robokit.simulation.Simulator` (contacts), whose ``controller(t, q, v)``
MPC is.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from robokit._validate import choice, flag, integer, scalar
from robokit.control.options import SolverOptions
from robokit.control.problem import ShootingProblem
from robokit.control.solve import SOLVERS, quasi_static, solve
from robokit.errors import InvalidArgument
from robokit.results import OCPResult

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["MPC", "MPCResult"]

#: ``problem_builder(x, t, *, horizon, dt) -> ShootingProblem``: the problem from the measured state x at
#: time t [s].
ProblemBuilder = Callable[..., ShootingProblem]


@dataclass(frozen=True, eq=False)
class MPCResult:
    """A closed-loop run of :class:`MPC`.

    Attributes:
        trajectory: the simulated motion (:class:`robokit.dynamics.Trajectory`, or the contact simulator's
            ``SimulationResult``).
        times: (n,) the times of the n solves [s].
        solve_times: (n,) wall-clock time of each solve [s].
        iterations: (n,) solver iterations of each solve.
        costs: (n,) optimal cost of each solve.
        converged: (n,) whether each solve converged.
        controls: (n, nu) the first control u_0 of each solve.
        warm_start: whether the solves were warm-started.
    """

    trajectory: Any
    times: np.ndarray
    solve_times: np.ndarray
    iterations: np.ndarray
    costs: np.ndarray
    converged: np.ndarray
    controls: np.ndarray
    warm_start: bool

    @property
    def median_solve_time(self) -> float:
        """Median wall-clock time of a solve [s]."""
        return float(np.median(self.solve_times))

    @property
    def mean_iterations(self) -> float:
        """Mean iterations per solve."""
        return float(np.mean(self.iterations))


def _shift(result: OCPResult, problem: ShootingProblem) -> tuple[np.ndarray, np.ndarray]:
    """The previous solution one knot later: (x_1 … x_T, f(x_T, ū)) and (u_1 … u_{T−1}, ū), ū the control that
    holds x_T's configuration against gravity (:func:`~robokit.control.solve.quasi_static`; repeating u_{T−1}
    instead may be far from it at the end of a fast motion), x_1 replaced by the measured state."""
    dyn = problem.running[-1].dynamics
    assert dyn is not None
    u_tail = quasi_static(problem, result.xs[-1])
    xs = np.vstack([result.xs[1:], dyn.step(result.xs[-1], u_tail)])
    us = np.vstack([result.us[1:], u_tail])
    xs[0] = problem.x0
    return xs, us


class MPC:
    """Receding-horizon control (module docstring).

    Args:
        problem_builder: ``problem_builder(x, t, horizon=T, dt=Δt) -> ShootingProblem`` with x̂_0 = x (the
            measured state) and the costs of time t [s]; its knots' dynamics step Δt.
        horizon: T ≥ 1 knots. dt: the control period Δt [s] > 0, also the problems' step.
        solver: a solver of :func:`robokit.control.solve` (``"fddp"`` by default).
        warm_start: start each solve from the previous solution shifted by one knot.
        max_iterations: iterations per solve (a real-time budget), overriding ``options``; 10 when neither
            gives it.
        options: further :class:`SolverOptions`.
        feedback: apply u_0 + K_0 (x ⊖ x_0) between solves (else u_0 held).

    Raises:
        InvalidArgument: a builder that is not callable, bad horizon, dt, solver or options.
    """

    def __init__(
        self,
        problem_builder: ProblemBuilder,
        *,
        horizon: int,
        dt: float,
        solver: str = "fddp",
        warm_start: bool = True,
        max_iterations: int | None = None,
        options: SolverOptions | None = None,
        feedback: bool = True,
    ) -> None:
        if not callable(problem_builder):
            raise InvalidArgument(
                "problem_builder: expected problem_builder(x, t, horizon=T, dt=dt) -> ShootingProblem"
            )
        self.problem_builder = problem_builder
        self.horizon = integer(horizon, "horizon (T)", minimum=1)
        self.dt = scalar(dt, "dt", positive=True)
        self.solver = choice(solver, SOLVERS, "solver")
        self.warm_start = flag(warm_start, "warm_start")
        self.feedback = flag(feedback, "feedback")
        if options is not None and not isinstance(options, SolverOptions):
            raise InvalidArgument(f"options: expected a SolverOptions, received {type(options).__name__}")
        opts = SolverOptions(max_iterations=10) if options is None else options
        if max_iterations is not None:
            opts = dataclasses.replace(
                opts, max_iterations=integer(max_iterations, "max_iterations", minimum=1)
            )
        self.options = opts
        self.reset()

    def reset(self) -> None:
        """Forget the previous solution and the records (a new run)."""
        self._last: OCPResult | None = None
        self._state: Any = None
        self._next_solve = 0.0
        self._records: list[tuple[float, float, int, float, bool, np.ndarray]] = []

    def solve(self, x: np.ndarray, t: float) -> OCPResult:
        """One solve of the problem at (x, t), warm-started from the previous one (recorded)."""
        problem = self.problem_builder(x, t, horizon=self.horizon, dt=self.dt)
        if not isinstance(problem, ShootingProblem):
            raise InvalidArgument(
                f"problem_builder returned {type(problem).__name__}, expected a ShootingProblem"
            )
        if problem.horizon != self.horizon:
            raise InvalidArgument(
                f"problem_builder returned T = {problem.horizon}, expected horizon = {self.horizon}"
            )
        init = _shift(self._last, problem) if self.warm_start and self._last is not None else None
        start = time.perf_counter()
        result = solve(problem, solver=self.solver, init=init, options=self.options)
        elapsed = time.perf_counter() - start
        self._last, self._state = result, problem.state
        self._records.append(
            (t, elapsed, result.iterations, result.cost, result.converged, result.us[0].copy())
        )
        return result

    def control(self, t: float, x: np.ndarray) -> np.ndarray:
        """The control at time t and state x: a new solve every ``dt``, and between solves u_0 + K_0 (x ⊖ x_0)."""
        if self._last is None or t >= self._next_solve - 1e-12:
            self.solve(x, t)
            self._next_solve = (math.floor(t / self.dt + 1e-9) + 1) * self.dt
        last = self._last
        assert last is not None
        u = last.us[0]
        if self.feedback:
            u = u + last.gains[0] @ self._state.diff(last.xs[0], x)
        return u

    def run(
        self,
        robot: Robot,
        x0: Any,
        *,
        duration: float,
        sim_dt: float | None = None,
        simulator: Any = None,
    ) -> MPCResult:
        """Close the loop for ``duration`` [s] from x0 = (q0, v0).

        Args:
            robot: the simulated robot (the problems' robot, or a perturbed copy of it: model errors).
            x0: (nq + nv,) initial state.
            duration: [s] > 0.
            sim_dt: the simulator's step for :func:`robokit.dynamics.simulate` (default: ``dt``/5; RK4).
            simulator: a :class:`robokit.simulation.Simulator` to use instead (its own step).

        Returns:
            the :class:`MPCResult`.
        """
        from robokit._validate import robot as check_robot
        from robokit.dynamics import simulate

        check_robot(robot)
        self.reset()
        span = scalar(duration, "duration", positive=True)
        probe = self.problem_builder(np.asarray(x0, dtype=float), 0.0, horizon=self.horizon, dt=self.dt)
        x0_arr = probe.state.check(x0, "x0")
        nq = robot.model.nq
        dyn = probe.running[0].dynamics
        S = getattr(dyn, "actuation", None)

        def controller(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
            u = self.control(t, np.concatenate([q, v]))
            return u if S is None else S @ u

        q0, v0 = x0_arr[:nq], x0_arr[nq:]
        if simulator is not None:
            traj = simulator.run(q0, v0, span, controller)
        else:
            h = self.dt / 5.0 if sim_dt is None else scalar(sim_dt, "sim_dt", positive=True)
            traj = simulate(robot, q0, v0, controller, dt=h, duration=span, integrator="rk4")
        recs = self._records
        columns: list[np.ndarray] = [
            np.array([r[i] for r in recs], dtype=d) for i, d in enumerate((float, float, int, float, bool))
        ]
        controls = np.array([r[5] for r in recs])
        for a in (*columns, controls):
            a.flags.writeable = False
        times, solve_times, iterations, costs, converged = columns
        return MPCResult(traj, times, solve_times, iterations, costs, converged, controls, self.warm_start)
