"""Tour, Chapter 8 — optimal control (§6.3.3, §8): six scenes solved with :mod:`robokit.control`, animated in
Meshcat, with their cost-per-iteration and trajectory plots.

§6.3.3 calls trajectory optimisation local planning: from a guess, a locally optimal motion of the shooting
problem min Σ_t Δt ℓ_t(x_t, u_t) + ℓ_T(x_T) s.t. x_{t+1} = f(x_t, u_t), "using optimal control methods such
as DDP or iLQR". Every number is computed in this run:

(a) the pendulum swing-up with box-DDP [Tassa, Mansard, Todorov 2014] (|u| ≤ 1 N m met exactly) against the
    unbounded FDDP solution [Mastalli et al. 2020], and that solution's torques clipped to the bound;
(b) Crocoddyl's double pendulum (one motor at the shoulder) with FDDP, iLQR [Li, Todorov 2004] and DDP
    [Jacobson, Mayne 1970] — cost per iteration on one plot — and the acrobot (the motor at the elbow);
(c) the Panda reaching a pose around a sphere (the collision cost on Chapter 7's distance) within its torque
    limits (box-DDP): the clearance along the motion, against the same reach without the collision cost;
(d) the UR5's tool following a circle (a translation cost per knot: a time-varying problem);
(e) a quadrotor (Hector: a free-flyer on SE(3), four thrusters, nu = 4 < nv = 6) flying to a pose with thrusts
    in [0, 10] N (box-DDP), against the unbounded FDDP, whose thrusts go negative;
(f) model-predictive control of the Panda reaching a moving target (:class:`robokit.control.MPC` around
    ``dynamics.simulate``): iterations per control step with and without the warm start, solve times and the
    tracking error.

The tour solves smaller problems than the builders' defaults so that the chapter stays fast: the constants
below give its sizes (and the ``quick`` ones of the tests). The full problems — the defaults of the builders
of :mod:`robokit.control.problems` (the pendulum T = 100 knots of Δt = 20 ms, Crocoddyl's double pendulum
T = 100 of 10 ms, the Panda T = 50 of 10 ms, the UR5 T = 100 of 20 ms, the quadrotor T = 100 of 20 ms), each
solved to convergence — are those of the examples ``examples/ch8_optimal_control/*.py``, which call the same
functions (a run, its lines, its figure, its scene).
"""

from __future__ import annotations

import functools
import inspect
import io
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import control
from robokit.control import problems
from robokit.errors import InvalidArgument
from robokit.tour import Chapter, Image, Scene

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robokit.control import MPCResult, ShootingProblem
    from robokit.results import OCPResult
    from robokit.robot import Robot
    from robokit.viewer import Viewer

#: Scene sizes: (horizon T, step Δt [s], iteration budget) for the tour and for ``quick`` (the tests).
PENDULUM, PENDULUM_QUICK = (50, 0.04, 100), (25, 0.08, 100)
TORQUE_LIMIT = 1.0  #: the pendulum's bound |u| ≤ 1 N m
DOUBLE_PENDULUM, DOUBLE_PENDULUM_QUICK = (50, 0.02, 200), (25, 0.04, 200)
#: DDP's iteration budget (its second-order dynamics terms make an iteration several times dearer than iLQR's).
DDP_ITERATIONS, DDP_ITERATIONS_QUICK = 40, 20
ACROBOT, ACROBOT_QUICK = (50, 0.02, 200), (25, 0.04, 200)
PANDA, PANDA_QUICK = (25, 0.02, 60), (25, 0.02, 20)
UR5, UR5_QUICK = (100, 0.02, 100), (50, 0.04, 100)
QUADROTOR, QUADROTOR_QUICK = (50, 0.04, 100), (25, 0.08, 100)
#: MPC: (horizon T, control period Δt [s], iterations per solve, closed-loop duration [s]).
MPC_SIZES, MPC_SIZES_QUICK = (15, 0.02, 10, 0.5), (10, 0.03, 10, 0.3)
HAND = "panda_hand"
TOOL = "tool0"
OBSTACLE = "obstacle"


# -- helpers ---------------------------------------------------------------------------------------------------


def _figure(size: tuple[float, float], rows: int = 1, cols: int = 1) -> tuple[Figure, Any]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # the Agg backend, no pyplot, no display
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)


def _png(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def robot_of(problem: ShootingProblem) -> Robot:
    """The robot whose forward dynamics the problem's knots integrate."""
    dyn = problem.running[0].dynamics
    if not isinstance(dyn, control.ForwardDynamics):
        raise InvalidArgument(
            f"{problem.name or 'problem'}: expected a robot's forward dynamics in its knots"
        )
    return dyn.robot


def _dt(problem: ShootingProblem) -> float:
    """The step Δt [s] of the problem's first knot."""
    dyn = problem.running[0].dynamics
    assert dyn is not None  # a running knot has dynamics
    return float(dyn.dt)


def goal_placement(problem: ShootingProblem) -> pin.SE3:
    """The placement asked by the terminal knot's :class:`~robokit.control.FramePlacementCost`."""
    cost = next(c for c in problem.terminal.costs if isinstance(c, control.FramePlacementCost))
    return cost.placement


def upper_bounds(problem: ShootingProblem) -> np.ndarray:
    """The control bounds u⁺ of the first knot (its ``Knot.bounds``)."""
    bounds = problem.running[0].bounds
    if bounds is None:
        raise InvalidArgument(f"{problem.name or 'problem'}: its knots have no control bounds")
    return np.asarray(bounds[1])


def frame_positions(robot: Robot, qs: np.ndarray, frame: str) -> np.ndarray:
    """World positions (n, 3) [m] of ``frame`` at the configurations ``qs`` (n, nq)."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(frame)
    out = np.empty((len(qs), 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(model, data, q)
        out[k] = data.oMf[fid].translation
    return out


def clearance(robot: Robot, qs: np.ndarray, obstacle: str = OBSTACLE) -> np.ndarray:
    """(n,) the smallest distance [m] between ``obstacle`` and any geometry of the robot at each configuration
    (Chapter 7: Coal's distances of every collision pair with the obstacle; < 0: penetration)."""
    from robokit.collision import distances

    out = np.empty(len(qs))
    for k, q in enumerate(qs):
        out[k] = min(p.distance for p in distances(robot, q) if obstacle in p.geometries)
    return out


def upright_error(xs: np.ndarray, nq: int) -> float:
    """max over the joints of |q_j| wrapped to (−π, π] at the last state: the distance to upright [rad]."""
    q = xs[-1, :nq]
    return float(np.max(np.abs(np.arctan2(np.sin(q), np.cos(q)))))


def interpolated_guess(problem: ShootingProblem, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An infeasible guess for FDDP: states on the straight line x_t = x̂_0 ⊕ (t/T)(goal ⊖ x̂_0) (which the
    dynamics do not follow: every gap f(x_t, u_t) ⊖ x_{t+1} is open), and zero controls."""
    S, T = problem.state, problem.horizon
    d = S.diff(problem.x0, goal)
    xs = np.array([S.integrate(problem.x0, (t / T) * d) for t in range(T + 1)])
    return xs, np.zeros((T, problem.nu))


def _solve(problem: ShootingProblem, solver: str, max_iterations: int, init: Any = None) -> OCPResult:
    return control.solve(problem, solver=solver, max_iterations=max_iterations, init=init)


def _per_iteration_ms(result: OCPResult) -> float:
    return result.time_s / max(result.iterations, 1) * 1e3


def _status(result: OCPResult) -> str:
    return "converged" if result.converged else f"stopped ({result.reason})"


# -- (a) pendulum: box-DDP against unbounded FDDP -----------------------------------------------------------


@dataclass(frozen=True)
class PendulumRun:
    """The pendulum swing-up solved within |u| ≤ ``limit`` (box-DDP) and without the bound (FDDP)."""

    problem: ShootingProblem
    bounded: OCPResult
    free: OCPResult
    limit: float


def pendulum(horizon: int, dt: float, max_iterations: int, *, limit: float = TORQUE_LIMIT) -> PendulumRun:
    """:func:`~robokit.control.problems.pendulum_swing_up` with box-DDP, and the same problem unbounded
    with FDDP."""
    bounded = problems.pendulum_swing_up(horizon=horizon, dt=dt, torque_limit=limit)
    free = problems.pendulum_swing_up(horizon=horizon, dt=dt, torque_limit=None)
    return PendulumRun(
        bounded, _solve(bounded, "box_ddp", max_iterations), _solve(free, "fddp", max_iterations), limit
    )


def pendulum_figure(run: PendulumRun) -> bytes:
    """A PNG: the angle q(t) and the torque u(t) of both solutions, the bounds ±limit dotted."""
    dt = _dt(run.problem)
    t = dt * np.arange(run.problem.horizon + 1)
    fig, ax = _figure((11.0, 4.4), 1, 2)
    for result, label, style in (
        (run.bounded, f"box-DDP, |u| ≤ {run.limit:g} N m", "-"),
        (run.free, "FDDP, unbounded", "--"),
    ):
        ax[0, 0].plot(t, result.xs[:, 0], style, label=label)
        ax[0, 1].step(t[:-1], result.us[:, 0], style, where="post", label=label)
    for sign in (-1.0, 1.0):
        ax[0, 1].axhline(sign * run.limit, color="black", lw=0.8, ls=":")
    ax[0, 0].axhline(0.0, color="grey", lw=0.8)
    ax[0, 0].set(xlabel="t [s]", ylabel="q [rad]", title="pendulum angle (π hanging → 0 upright)")
    ax[0, 1].set(xlabel="t [s]", ylabel="u [N m]", title=f"torque (dotted: the bounds ±{run.limit:g} N m)")
    for a in ax[0]:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return _png(fig)


# -- (b) double pendulum: FDDP, iLQR, DDP ------------------------------------------------------------------


@dataclass(frozen=True)
class DoublePendulumRun:
    """The double pendulum swing-up solved by several solvers (label → result)."""

    problem: ShootingProblem
    results: dict[str, OCPResult]


def double_pendulum(
    horizon: int,
    dt: float,
    max_iterations: int,
    *,
    actuated: str = "shoulder",
    solvers: Sequence[str] = ("fddp", "ilqr", "ddp"),
    ddp_iterations: int | None = None,
    infeasible: bool = False,
) -> DoublePendulumRun:
    """:func:`~robokit.control.problems.double_pendulum_swing_up` with each of ``solvers`` from the default
    guess (DDP within ``ddp_iterations``), and FDDP from :func:`interpolated_guess` (``infeasible``)."""
    P = problems.double_pendulum_swing_up(horizon=horizon, dt=dt, actuated=actuated)
    results: dict[str, OCPResult] = {}
    for s in solvers:
        budget = ddp_iterations if s == "ddp" and ddp_iterations is not None else max_iterations
        results[s] = _solve(P, s, budget)
    if infeasible:
        guess = interpolated_guess(P, np.zeros(P.state.nx))
        results["fddp, infeasible guess"] = _solve(P, "fddp", max_iterations, init=guess)
    return DoublePendulumRun(P, results)


#: Line styles of the cost-per-iteration plot, by label.
_STYLES = {"ilqr": ("-", 2.5), "fddp": ("--", 1.5), "ddp": ("-.", 1.5)}


def cost_figure(panels: dict[str, dict[str, OCPResult]]) -> bytes:
    """A PNG: for each panel (title → label → result), the cost of every iterate (index 0: the guess) on a log
    scale."""
    n = len(panels)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = _figure((4.2 * cols, 3.4 * rows), rows, cols)
    for k, (title, runs) in enumerate(panels.items()):
        ax = axes[k // cols, k % cols]
        for label, result in runs.items():
            style, width = _STYLES.get(label, ("-", 1.2))
            cost = np.asarray(result.history["cost"])
            ax.semilogy(np.arange(len(cost)), cost, style, lw=width, label=f"{label} ({result.iterations})")
        ax.set(xlabel="iteration", ylabel="cost", title=title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    for k in range(n, rows * cols):
        axes[k // cols, k % cols].set_visible(False)
    return _png(fig)


# -- (c) the Panda around a sphere ------------------------------------------------------------------------------


@dataclass(frozen=True)
class PandaRun:
    """The Panda's reach around the sphere (box-DDP with the collision cost) and the same reach without it."""

    problem: ShootingProblem
    result: OCPResult
    baseline: OCPResult
    clearance: np.ndarray  #: (T + 1,) [m] along ``result``
    baseline_clearance: np.ndarray  #: (T + 1,) [m] along ``baseline`` (the sphere ignored)
    safety: float  #: the collision cost's d_safe [m]

    @property
    def robot(self) -> Robot:
        return robot_of(self.problem)

    @property
    def goal(self) -> pin.SE3:
        return goal_placement(self.problem)

    @property
    def radius(self) -> float:
        """The sphere's radius [m]."""
        gm = self.robot.collision_model
        return float(gm.geometryObjects[gm.getGeometryId(OBSTACLE)].geometry.radius)

    def hand_error(self, result: OCPResult) -> float:
        """‖p_hand(x_T) − p*‖ [m]."""
        p = frame_positions(self.robot, result.xs[-1:, : self.robot.nq], HAND)[0]
        return float(np.linalg.norm(p - self.goal.translation))


def panda_obstacle(horizon: int, dt: float, max_iterations: int, **options: Any) -> PandaRun:
    """:func:`~robokit.control.problems.panda_reach` with ``obstacle=True`` (collision costs, torque limits;
    ``options``: the builder's target, obstacle radius, ...) by box-DDP, and the same reach without the
    obstacle (its clearance measured against the same sphere)."""
    P = problems.panda_reach(horizon=horizon, dt=dt, obstacle=True, **options)
    goal = goal_placement(P)
    free_options = {k: v for k, v in options.items() if not k.startswith(("obstacle", "collision", "safety"))}
    free = problems.panda_reach(horizon=horizon, dt=dt, obstacle=False, **{**free_options, "target": goal})
    result = _solve(P, "box_ddp", max_iterations)
    baseline = _solve(free, "box_ddp", max_iterations)
    robot = robot_of(P)
    nq = robot.nq
    safety = next(c.distance for c in P.running[0].costs if isinstance(c, control.CollisionCost))
    return PandaRun(
        P,
        result,
        baseline,
        clearance(robot, result.xs[:, :nq]),
        clearance(robot, baseline.xs[:, :nq]),
        safety,
    )


def panda_figure(run: PandaRun) -> bytes:
    """A PNG: |τ_j| / τ_max,j of each joint along the motion (1: the limit), and the clearance to the sphere
    with and without the collision cost (dotted: d_safe and 0)."""
    P = run.problem
    dt = _dt(P)
    t = dt * np.arange(P.horizon + 1)
    limits = upper_bounds(P)
    fig, ax = _figure((11.0, 4.4), 1, 2)
    ratio = np.abs(run.result.us) / limits
    for j in range(ratio.shape[1]):
        ax[0, 0].step(t[:-1], ratio[:, j], where="post", label=f"joint {j + 1} ({limits[j]:g} N m)")
    ax[0, 0].axhline(1.0, color="black", lw=0.8, ls=":")
    ax[0, 0].set(xlabel="t [s]", ylabel="|τ_j| / τ_max,j", title="torques against their limits (box-DDP)")
    ax[0, 1].plot(t, run.clearance * 100, label="with the collision cost")
    ax[0, 1].plot(t, run.baseline_clearance * 100, "--", label="without it")
    ax[0, 1].axhline(run.safety * 100, color="black", lw=0.8, ls=":")
    ax[0, 1].axhline(0.0, color="red", lw=0.8)
    ax[0, 1].set(xlabel="t [s]", ylabel="clearance [cm]", title="min distance arm – sphere (dotted: d_safe)")
    for a in ax[0]:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    return _png(fig)


# -- (d) the UR5 along a circle -----------------------------------------------------------------------------


@dataclass(frozen=True)
class UR5Run:
    problem: ShootingProblem
    result: OCPResult
    circle: np.ndarray  #: (T + 1, 3) the desired tool positions of the knots [m]
    tool: np.ndarray  #: (T + 1, 3) the tool's positions along the solution [m]

    @property
    def errors(self) -> np.ndarray:
        return np.asarray(np.linalg.norm(self.tool - self.circle, axis=1))


def circle_points(problem: ShootingProblem) -> np.ndarray:
    """(T + 1, 3) the positions asked of the tool by the knots' translation costs (the terminal one last)."""
    knots = [*problem.running, problem.terminal]
    return np.array(
        [next(c for c in k.costs if isinstance(c, control.FrameTranslationCost)).position for k in knots]
    )


def ur5_circle(horizon: int, dt: float, max_iterations: int) -> UR5Run:
    """:func:`~robokit.control.problems.ur5_path` with FDDP."""
    P = problems.ur5_path(horizon=horizon, dt=dt)
    result = _solve(P, "fddp", max_iterations)
    robot = robot_of(P)
    return UR5Run(P, result, circle_points(P), frame_positions(robot, result.xs[:, : robot.nq], TOOL))


def ur5_figure(run: UR5Run) -> bytes:
    """A PNG: the tool's path and the circle seen from above, and the distance between them per knot."""
    fig, ax = _figure((11.0, 4.4), 1, 2)
    ax[0, 0].plot(run.circle[:, 0], run.circle[:, 1], ":", color="black", label="the circle")
    ax[0, 0].plot(run.tool[:, 0], run.tool[:, 1], label="tool0 (FDDP)")
    ax[0, 0].plot(*run.tool[0, :2], "o", color="tab:blue", label="start")
    ax[0, 0].set(xlabel="x [m]", ylabel="y [m]", title="UR5 tool path, top view")
    ax[0, 0].set_aspect("equal", adjustable="datalim")
    dt = _dt(run.problem)
    t = dt * np.arange(len(run.tool))
    ax[0, 1].plot(t, run.errors * 1e3)
    ax[0, 1].set(xlabel="t [s]", ylabel="‖p_tool − p_circle(t)‖ [mm]", title="distance to the circle's point")
    for a in ax[0]:
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8)
    return _png(fig)


# -- (e) the quadrotor ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class QuadrotorRun:
    problem: ShootingProblem
    bounded: OCPResult  #: box-DDP, thrusts in [0, limit]
    free: OCPResult  #: FDDP, unbounded

    @property
    def robot(self) -> Robot:
        return robot_of(self.problem)

    @property
    def goal(self) -> pin.SE3:
        return goal_placement(self.problem)

    @property
    def limit(self) -> float:
        return float(upper_bounds(self.problem)[0])

    def position_error(self, result: OCPResult) -> float:
        return float(np.linalg.norm(result.xs[-1, :3] - self.goal.translation))


def quadrotor(horizon: int, dt: float, max_iterations: int) -> QuadrotorRun:
    """:func:`~robokit.control.problems.quadrotor_reach` with box-DDP, and unbounded with FDDP."""
    P = problems.quadrotor_reach(horizon=horizon, dt=dt)
    free = problems.quadrotor_reach(horizon=horizon, dt=dt, thrust_limit=None)
    return QuadrotorRun(P, _solve(P, "box_ddp", max_iterations), _solve(free, "fddp", max_iterations))


def quadrotor_figure(run: QuadrotorRun) -> bytes:
    """A PNG: the four thrusts of box-DDP (dotted: 0 and the limit) and of the unbounded FDDP, and the base
    position against the target."""
    P = run.problem
    dt = _dt(P)
    t = dt * np.arange(P.horizon + 1)
    fig, ax = _figure((11.0, 4.4), 1, 2)
    for i in range(4):
        line = ax[0, 0].step(t[:-1], run.bounded.us[:, i], where="post", label=f"u{i + 1} box-DDP")[0]
        ax[0, 0].step(t[:-1], run.free.us[:, i], "--", where="post", color=line.get_color(), lw=0.8)
    for bound in (0.0, run.limit):
        ax[0, 0].axhline(bound, color="black", lw=0.8, ls=":")
    ax[0, 0].set(
        xlabel="t [s]",
        ylabel="thrust [N]",
        title=f"thrusts: box-DDP in [0, {run.limit:g}] N; dashed: FDDP, unbounded",
    )
    for k, name in enumerate("xyz"):
        line = ax[0, 1].plot(t, run.bounded.xs[:, k], label=name)[0]
        ax[0, 1].axhline(run.goal.translation[k], color=line.get_color(), lw=0.8, ls=":")
    ax[0, 1].set(xlabel="t [s]", ylabel="base position [m]", title="base position (dotted: the target)")
    for a in ax[0]:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    return _png(fig)


# -- (f) MPC of the Panda reaching a moving target ----------------------------------------------------------------


#: The moving target and the MPC problems of the scene (robokit.control.problems, which the tour consumes).
mpc_target = problems.moving_target
mpc_builder = problems.panda_tracking


@dataclass(frozen=True)
class MPCRun:
    """Two closed-loop runs of the same MPC: warm-started and from the default guess at every solve."""

    robot: Robot
    warm: MPCResult
    cold: MPCResult
    horizon: int
    dt: float
    max_iterations: int
    duration: float

    def tracking_error(self, result: MPCResult) -> tuple[np.ndarray, np.ndarray]:
        """(t, ‖p_hand(t) − p*(t)‖ [m]) along the closed-loop motion."""
        traj = result.trajectory
        hand = frame_positions(self.robot, traj.q, HAND)
        targets = np.array([mpc_target(float(t)).translation for t in traj.t])
        return np.asarray(traj.t), np.linalg.norm(hand - targets, axis=1)


def mpc(horizon: int, dt: float, max_iterations: int, duration: float) -> MPCRun:
    """The Panda (fingers locked) under :class:`~robokit.control.MPC` (FDDP, ``max_iterations`` per solve)
    for ``duration`` [s], warm-started and from zero controls each step."""
    robot = robot_of(problems.panda_reach(torque_limits=False))
    x0 = np.concatenate([robot.q0, np.zeros(robot.nv)])
    builder = mpc_builder(robot, x0)
    runs = []
    for warm in (True, False):
        controller = control.MPC(
            builder, horizon=horizon, dt=dt, warm_start=warm, max_iterations=max_iterations
        )
        runs.append(controller.run(robot, x0, duration=duration))
    return MPCRun(robot, runs[0], runs[1], horizon, dt, max_iterations, duration)


def mpc_figure(run: MPCRun) -> bytes:
    """A PNG: iterations per control step and solve time per step, warm-started and not, and the hand's
    tracking error."""
    fig, ax = _figure((13.0, 4.0), 1, 3)
    for result, label, style in ((run.warm, "warm start", "-"), (run.cold, "no warm start", "--")):
        ax[0, 0].step(result.times, result.iterations, style, where="post", label=label)
        ax[0, 1].plot(result.times, result.solve_times * 1e3, style, label=label)
        t, e = run.tracking_error(result)
        ax[0, 2].plot(t, e * 100, style, label=label)
    ax[0, 0].set(xlabel="t [s]", ylabel="iterations", title="FDDP iterations per control step")
    ax[0, 1].set(xlabel="t [s]", ylabel="solve time [ms]", title="solve time per control step")
    ax[0, 2].set(xlabel="t [s]", ylabel="‖p_hand − p*(t)‖ [cm]", title="tracking error of the moving target")
    for a in ax[0]:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return _png(fig)


# -- the lines of each scene ------------------------------------------------------------------------------------


def full_problem(builder: Callable[..., Any]) -> tuple[int, float]:
    """(T, Δt [s]): the builder's default horizon and step, the full problem of the examples."""
    defaults = {k: p.default for k, p in inspect.signature(builder).parameters.items()}
    return int(defaults["horizon"]), float(defaults["dt"])


def full_size(builder: Callable[..., Any]) -> str:
    """The builder's default horizon and step as text: "T = 100, Δt = 20 ms"."""
    T, dt = full_problem(builder)
    return f"T = {T}, Δt = {dt * 1e3:g} ms"


def _size(problem: ShootingProblem) -> tuple[int, float]:
    return problem.horizon, _dt(problem)


def _took(seconds: float | None) -> str:
    return "" if seconds is None else f" [{seconds:.1f} s]"


def pendulum_lines(run: PendulumRun, seconds: float | None = None) -> list[str]:
    """The text of scene (a)."""
    T, dt = _size(run.problem)
    b, f = run.bounded, run.free
    at_bound = float(np.mean(np.abs(b.us) >= run.limit - 1e-9))
    clipped = run.problem.rollout(np.clip(f.us, -run.limit, run.limit))
    return [
        f"(a) Pendulum swing-up from q = {run.problem.x0[0]:g} rad (hanging) to upright, T = {T} knots of Δt = "
        f"{dt * 1e3:g} ms (the full problem: {full_size(problems.pendulum_swing_up)}){_took(seconds)}:",
        f"    box-DDP, |u| ≤ {run.limit:g} N m: {_status(b)} in {b.iterations} iterations, cost {b.cost:.4e}, "
        f"max |u| = {np.max(np.abs(b.us)):.4f} N m (at the bound {at_bound:.0%} of the time), final angle "
        f"{upright_error(b.xs, 1):.1e} rad from upright.",
        f"    FDDP without the bound: {_status(f)} in {f.iterations} iterations, cost {f.cost:.4e}, max |u| = "
        f"{np.max(np.abs(f.us)):.4f} N m; its torques clipped to ±{run.limit:g} N m and rolled out end "
        f"{upright_error(clipped, 1):.2f} rad from upright.",
    ]


def double_pendulum_lines(
    run: DoublePendulumRun, acrobot: DoublePendulumRun | None = None, seconds: float | None = None
) -> list[str]:
    """The text of scene (b): each solver of ``run``, FDDP against iLQR, DDP's cost per iteration, the
    acrobot."""
    T, dt = _size(run.problem)
    r = run.results
    lines = [
        f"(b) Double pendulum swing-up (Crocoddyl's double_pendulum_fwddyn.py, the motor at the shoulder), T = {T} "
        f"knots of Δt = {dt * 1e3:g} ms (the full problem: {full_size(problems.double_pendulum_swing_up)})"
        f"{_took(seconds)}:",
        *(
            f"    {label}: {_status(res)} in {res.iterations} iterations ({_per_iteration_ms(res):.1f} ms each), "
            f"cost {res.cost:.5e}, final state {upright_error(res.xs, 2):.1e} rad from upright"
            for label, res in r.items()
        ),
    ]
    if "fddp" in r and "ilqr" in r:
        hf, hi = r["fddp"].history["cost"], r["ilqr"].history["cost"]
        n = min(len(hf), len(hi))
        same = float(np.max(np.abs(hf[:n] - hi[:n]) / np.abs(hi[:n])))
        line = (
            f"    from the same feasible guess FDDP's iterates are iLQR's (largest relative cost difference over "
            f"{n} iterates: {same:.1e})"
        )
        if "ddp" in r:
            line += (
                f"; DDP adds the dynamics' second-order terms to the Q-function: a dearer iteration "
                f"({_per_iteration_ms(r['ddp']):.1f} ms against iLQR's {_per_iteration_ms(r['ilqr']):.1f} ms)"
            )
        lines.append(line + ".")
    if acrobot is not None:
        Ta, _ = _size(acrobot.problem)
        a = acrobot.results["fddp"]
        lines.append(
            f"    the acrobot (the motor at the elbow), T = {Ta}: FDDP {_status(a)} in {a.iterations} iterations, "
            f"cost {a.cost:.5e}, final state {upright_error(a.xs, 2):.1e} rad from upright."
        )
    return lines


def panda_lines(run: PandaRun, seconds: float | None = None) -> list[str]:
    """The text of scene (c)."""
    T, dt = _size(run.problem)
    res, base = run.result, run.baseline
    limits = upper_bounds(run.problem)
    through = " (it passes through the sphere)" if np.min(run.baseline_clearance) < 0.0 else ""
    return [
        f"(c) Panda reaching p* = {tuple(round(float(x), 3) for x in run.goal.translation)} m (hand down) in "
        f"{T * dt:g} s (T = {T}, Δt = {dt * 1e3:g} ms; the full problem: {full_size(problems.panda_reach)}) "
        f"around a sphere of radius {run.radius * 100:g} cm, box-DDP with the torque limits and collision costs "
        f"(d_safe = {run.safety * 100:g} cm){_took(seconds)}:",
        f"    {_status(res)} in {res.iterations} iterations, cost {res.cost:.4f}, hand "
        f"{run.hand_error(res) * 1e3:.1f} mm from p*, max |τ_j|/τ_max,j = {np.max(np.abs(res.us) / limits):.3f}, "
        f"min clearance to the sphere {np.min(run.clearance) * 100:.1f} cm (at the start "
        f"{run.clearance[0] * 100:.1f} cm).",
        f"    the same reach without the collision cost: {_status(base)} in {base.iterations} iterations, cost "
        f"{base.cost:.4f}, min clearance {np.min(run.baseline_clearance) * 100:.1f} cm{through}.",
    ]


def ur5_lines(run: UR5Run, seconds: float | None = None) -> list[str]:
    """The text of scene (d)."""
    T, dt = _size(run.problem)
    res = run.result
    radius = float(np.linalg.norm(run.circle[0] - run.circle[T // 2]) / 2) if T % 2 == 0 else math.nan
    return [
        f"(d) UR5 tool0 along a circle of radius {radius * 100:.0f} cm in {T * dt:g} s (T = {T}: a translation "
        f"cost per knot; the full problem: {full_size(problems.ur5_path)}), FDDP: {_status(res)} in "
        f"{res.iterations} iterations, cost {res.cost:.4f}; distance to the circle's point: median "
        f"{np.median(run.errors) * 1e3:.1f} mm, max {np.max(run.errors) * 1e3:.1f} mm{_took(seconds)}.",
    ]


def quadrotor_lines(run: QuadrotorRun, seconds: float | None = None) -> list[str]:
    """The text of scene (e)."""
    T, dt = _size(run.problem)
    b, f = run.bounded, run.free
    pulls = " (a negative thrust: a propeller that pulls)" if f.us.min() < 0.0 else ""
    return [
        f"(e) Quadrotor (Hector, x on SE(3) × ℝ⁶: nq = {run.robot.nq}, nv = {run.robot.nv}; four thrusters: nu = "
        f"{run.problem.nu}) from hovering at {run.problem.x0[2]:g} m to "
        f"{tuple(round(float(x), 3) for x in run.goal.translation)} m in {T * dt:g} s (T = {T}; the full "
        f"problem: {full_size(problems.quadrotor_reach)}){_took(seconds)}:",
        f"    box-DDP, thrusts in [0, {run.limit:g}] N: {_status(b)} in {b.iterations} iterations, cost "
        f"{b.cost:.4f}, thrusts within [{b.us.min():.3f}, {b.us.max():.3f}] N, final position error "
        f"{run.position_error(b) * 1e3:.2f} mm.",
        f"    FDDP unbounded: {_status(f)} in {f.iterations} iterations, cost {f.cost:.4f}, thrusts within "
        f"[{f.us.min():.3f}, {f.us.max():.3f}] N{pulls}.",
    ]


def mpc_lines(run: MPCRun, seconds: float | None = None) -> list[str]:
    """The text of scene (f)."""
    w, c = run.warm, run.cold
    budget = run.max_iterations
    out = [
        f"(f) MPC of the Panda reaching a moving target: FDDP over T = {run.horizon} knots of Δt = "
        f"{run.dt * 1e3:g} ms, at most {budget} iterations per solve, closed around dynamics.simulate (RK4) for "
        f"{run.duration:g} s{_took(seconds)}:",
    ]
    for label, res in (("warm start", w), ("no warm start", c)):
        _, e = run.tracking_error(res)
        out.append(
            f"    {label}: {len(res.times)} solves, {res.mean_iterations:.1f} iterations per solve "
            f"({int(np.sum(res.iterations >= budget))} at the budget), median solve "
            f"{res.median_solve_time * 1e3:.0f} ms; tracking error {e[0] * 100:.1f} cm at t = 0, max "
            f"{np.max(e[len(e) // 2 :]) * 100:.2f} cm over the second half, {e[-1] * 100:.2f} cm at the end."
        )
    return out


# -- the scenes ---------------------------------------------------------------------------------------------------


def draw_pendulum(viewer: Viewer, run: PendulumRun) -> None:
    """The box-DDP swing-up, animated."""
    viewer.set_camera(position=(0.0, -3.0, 0.3), target=(0.0, 0.0, 0.0))
    viewer.animate(run.bounded.xs[:, :1], dt=_dt(run.problem))


def draw_double_pendulum(viewer: Viewer, run: DoublePendulumRun, solver: str = "fddp") -> None:
    """The swing-up of ``solver``, animated."""
    viewer.set_camera(position=(0.0, -3.6, 0.3), target=(0.0, 0.0, 0.0))
    viewer.animate(run.results[solver].xs[:, :2], dt=_dt(run.problem))


def draw_panda(viewer: Viewer, run: PandaRun) -> None:
    """The reach around the sphere animated, the hand's path (green) and that of the reach without the
    collision cost (red), the target's triad."""
    robot, nq = run.robot, run.robot.nq
    viewer.set_camera(position=(1.4, 1.4, 1.0), target=(0.3, 0.15, 0.4))
    viewer.add_triad("target", run.goal, scale=0.1)
    viewer.add_path(
        "hand_without_collision_cost", frame_positions(robot, run.baseline.xs[:, :nq], HAND), color=0xCC0000
    )
    viewer.add_path("hand", frame_positions(robot, run.result.xs[:, :nq], HAND), color=0x1A9E3A)
    viewer.animate(run.result.xs[:, :nq], dt=_dt(run.problem))


def draw_ur5(viewer: Viewer, run: UR5Run) -> None:
    """The motion animated, the circle (black) and the tool's path (green)."""
    nq = robot_of(run.problem).nq
    viewer.set_camera(position=(1.6, -1.2, 1.0), target=(0.5, 0.0, 0.4))
    viewer.add_path("circle", run.circle, color=0x222222, closed=True)
    viewer.add_path("tool", run.tool, color=0x1A9E3A)
    viewer.animate(run.result.xs[:, :nq], dt=_dt(run.problem))


def draw_quadrotor(viewer: Viewer, run: QuadrotorRun) -> None:
    """The box-DDP flight animated, the base's path, the target's triad."""
    nq = run.robot.nq
    viewer.set_camera(position=(0.5, -2.5, 1.8), target=(0.5, 0.0, 1.2))
    viewer.add_triad("target", run.goal, scale=0.3)
    viewer.add_path("base", run.bounded.xs[:, :3], color=0x1A9E3A)
    viewer.animate(run.bounded.xs[:, :nq], dt=_dt(run.problem))


def draw_mpc(viewer: Viewer, run: MPCRun, frame_dt: float = 0.02) -> None:
    """The warm-started closed loop animated (a frame every ``frame_dt``), the target's path (red) and the
    hand's (green)."""
    traj = run.warm.trajectory
    stride = max(1, round(frame_dt / traj.dt))
    viewer.set_camera(position=(1.6, -1.2, 1.0), target=(0.4, 0.0, 0.4))
    ts = np.linspace(0.0, float(traj.t[-1]), 60)
    viewer.add_path("target", np.array([mpc_target(float(t)).translation for t in ts]), color=0xCC0000)
    viewer.add_path("hand", frame_positions(run.robot, traj.q, HAND), color=0x1A9E3A)
    viewer.animate(traj.q[::stride], dt=stride * traj.dt)


# -- the chapter ----------------------------------------------------------------------------------------------


def _timed(f: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = f(*args, **kwargs)
    return out, time.perf_counter() - t0


def build(quick: bool = False) -> Chapter:
    pend, s_a = _timed(pendulum, *(PENDULUM_QUICK if quick else PENDULUM))
    T, dt, iters = DOUBLE_PENDULUM_QUICK if quick else DOUBLE_PENDULUM
    ddp_budget = DDP_ITERATIONS_QUICK if quick else DDP_ITERATIONS
    dp, s_b = _timed(double_pendulum, T, dt, iters, ddp_iterations=ddp_budget)
    acro, s_b2 = _timed(
        double_pendulum, *(ACROBOT_QUICK if quick else ACROBOT), actuated="elbow", solvers=("fddp",)
    )
    panda, s_c = _timed(panda_obstacle, *(PANDA_QUICK if quick else PANDA))
    ur5, s_d = _timed(ur5_circle, *(UR5_QUICK if quick else UR5))
    quad, s_e = _timed(quadrotor, *(QUADROTOR_QUICK if quick else QUADROTOR))
    mpc_run, s_f = _timed(mpc, *(MPC_SIZES_QUICK if quick else MPC_SIZES))
    lines = [
        "Trajectory optimisation (§6.3.3, §8): the shooting problem min Σ Δt ℓ(x_t, u_t) + ℓ_T(x_T), x_{t+1} = "
        "f(x_t, u_t) on Chapter 5's dynamics (ABA, semi-implicit Euler, analytical derivatives), solved by "
        "robokit.control.solve: iLQR, DDP, FDDP, box-DDP. The tour's problems are smaller than the examples' "
        "(examples/ch8_optimal_control: the full problems, solved to convergence).",
        *pendulum_lines(pend, s_a),
        *double_pendulum_lines(dp, acro, s_b + s_b2),
        *panda_lines(panda, s_c),
        *ur5_lines(ur5, s_d),
        *quadrotor_lines(quad, s_e),
        *mpc_lines(mpc_run, s_f),
    ]
    costs = {
        "pendulum": {"box-DDP |u| ≤ 1": pend.bounded, "FDDP unbounded": pend.free},
        "double pendulum (motor at the shoulder)": dp.results,
        "acrobot (motor at the elbow)": acro.results,
        "Panda around the sphere": {"box-DDP": panda.result, "box-DDP, no collision cost": panda.baseline},
        "UR5 circle": {"fddp": ur5.result},
        "quadrotor": {"box-DDP thrust ≥ 0": quad.bounded, "FDDP unbounded": quad.free},
    }
    images = [
        Image(
            "ch8_cost_per_iteration",
            "cost per iteration of every solve of the chapter (log scale)",
            cost_figure(costs),
        ),
        Image(
            "ch8_pendulum",
            "pendulum swing-up: angle and torque, box-DDP within ±1 N m against unbounded FDDP",
            pendulum_figure(pend),
        ),
        Image(
            "ch8_panda_obstacle",
            "Panda around the sphere: torques against their limits, clearance",
            panda_figure(panda),
        ),
        Image("ch8_ur5_circle", "UR5: the tool's path against the circle", ur5_figure(ur5)),
        Image("ch8_quadrotor", "quadrotor: thrusts and base position", quadrotor_figure(quad)),
        Image(
            "ch8_mpc", "MPC: iterations and solve time per control step, tracking error", mpc_figure(mpc_run)
        ),
    ]
    scenes = [
        Scene(
            "ch8_pendulum_swing_up",
            "pendulum swing-up, box-DDP (|u| ≤ 1 N m)",
            robot_of(pend.problem),
            functools.partial(draw_pendulum, run=pend),
        ),
        Scene(
            "ch8_double_pendulum",
            "double pendulum swing-up, FDDP",
            robot_of(dp.problem),
            functools.partial(draw_double_pendulum, run=dp),
        ),
        Scene(
            "ch8_panda_obstacle",
            "Panda: the reach around the sphere (green), without the collision cost (red)",
            panda.robot,
            functools.partial(draw_panda, run=panda),
        ),
        Scene(
            "ch8_ur5_circle",
            "UR5: the tool along the circle",
            robot_of(ur5.problem),
            functools.partial(draw_ur5, run=ur5),
        ),
        Scene(
            "ch8_quadrotor",
            "quadrotor: the flight to the target (box-DDP, thrusts ≥ 0)",
            quad.robot,
            functools.partial(draw_quadrotor, run=quad),
        ),
        Scene(
            "ch8_panda_mpc",
            "Panda under MPC: the hand (green) after the moving target (red)",
            mpc_run.robot,
            functools.partial(draw_mpc, run=mpc_run),
        ),
    ]
    return Chapter("8", "Optimal control", lines, scenes, images)
