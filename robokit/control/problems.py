"""Ready-made optimal control problems (§8): the scenes of the examples, the tour, the tests and the benchmark.

Each builder returns a :class:`~robokit.control.ShootingProblem` ready for :func:`~robokit.control.solve`;
keyword arguments change the horizon, the step, the target and the weights.

- :func:`pendulum_swing_up`          one pendulum (the double pendulum with its elbow locked) from hanging to
  upright, torque-limited for box-DDP.
- :func:`double_pendulum_swing_up`   Crocoddyl's ``double_pendulum_fwddyn.py`` rebuilt: the double pendulum
  with one motor (the shoulder: the pendubot; ``actuated="elbow"``: the acrobot) swings up.
- :func:`kinova_reach`               Crocoddyl's ``arm_manipulation_fwddyn.py`` rebuilt: the Kinova Gen2 arm
  reaches a placement of its end effector.
- :func:`panda_reach`                the Panda arm reaches a pose within its torque limits (box-DDP), and with
  ``obstacle=True`` around a sphere (the collision cost of Chapter 7).
- :func:`ur5_path`                   the UR5's tool follows a circle (a time-varying translation cost).
- :func:`panda_tracking`             the problem builder of MPC: the Panda's hand following a moving target
  (:func:`moving_target`).
- :func:`quadrotor_reach`            a quadrotor (example-robot-data's Hector: a free-flyer on SE(3) moved by four
  thrusters, nu = 4 < nv = 6) flies to a pose.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from robokit._validate import flag, integer, scalar, se3, vector
from robokit.control.costs import (
    CollisionCost,
    ControlCost,
    FramePlacementCost,
    FrameTranslationCost,
    PeriodicStateCost,
    StateCost,
)
from robokit.control.dynamics import ForwardDynamics
from robokit.control.problem import Knot, ShootingProblem
from robokit.control.state import MultibodyState
from robokit.errors import InvalidArgument
from robokit.robot import PANDA_FINGERS

__all__ = [
    "PROBLEMS",
    "double_pendulum_swing_up",
    "kinova_reach",
    "moving_target",
    "panda_reach",
    "panda_tracking",
    "pendulum_swing_up",
    "quadrotor_actuation",
    "quadrotor_reach",
    "ur5_path",
]

#: The Panda's links that :func:`panda_reach` keeps off its obstacle (with the hand and the fingers).
_FOREARM = ("panda_link4", "panda_link5", "panda_link6", "panda_link7")


def _load(name: str, **options: Any) -> Any:
    from robokit.robot import load

    return load(name, **options)


def pendulum_swing_up(
    *, horizon: int = 100, dt: float = 0.02, torque_limit: float | None = 1.0, weight_terminal: float = 100.0
) -> ShootingProblem:
    """One pendulum (example-robot-data's double pendulum with ``joint2`` locked straight), from hanging
    (q = 3.14: not exactly π, where the cost's gradient vanishes by symmetry) to upright (q = 0) in
    ``horizon`` × ``dt`` [s].

    Costs: running 1e-3 ‖u‖² and 1e-3 of the periodic state cost (sin q, 1 − cos q, 0.1 v), terminal
    ``weight_terminal`` × the same; ``torque_limit`` [N m] bounds |u| for box-DDP (None: no bound).
    """
    robot = _load("double_pendulum", locked_joints={"joint2": [0.0]})
    dyn = ForwardDynamics(robot, dt=dt)
    state = dyn.state
    goal = PeriodicStateCost(state, weights=[1.0, 1.0, 0.1], weight=1e-3)
    run = [ControlCost(dyn.nu, weight=1e-3), goal]
    lim = None if torque_limit is None else scalar(torque_limit, "torque_limit", positive=True)
    knot = Knot(dyn, run, lower=None if lim is None else [-lim], upper=None if lim is None else [lim])
    term = PeriodicStateCost(state, weights=[1.0, 1.0, 0.1], weight=weight_terminal)
    x0 = np.array([3.14, 0.0])  # not exactly π: the hanging equilibrium is a stationary point of the cost
    return ShootingProblem(
        x0, knot, [term], horizon=integer(horizon, "horizon", minimum=1), name="pendulum_swing_up"
    )


def double_pendulum_swing_up(
    *, horizon: int = 100, dt: float = 1e-2, actuated: str = "shoulder", x0: Any = None
) -> ShootingProblem:
    """Crocoddyl's double-pendulum swing-up (``examples/double_pendulum_fwddyn.py``) with robokit's classes:
    one motor (``actuated="shoulder"``, Crocoddyl's ``actLink=1``; ``"elbow"``: the acrobot), Euler steps of
    ``dt`` = 10 ms, T = 100, x₀ = (3.14, 0, 0, 0); running costs (1e-4/Δt) ½‖u‖² and (1e-5/Δt) ½‖r‖²_a with
    r = (sin q, 1 − cos q, v), a = (1, 1, 1, 1, 0.1, 0.1); terminal 100 ½‖r‖²_a."""
    from robokit._validate import choice

    robot = _load("double_pendulum")
    joint = choice(actuated, ("shoulder", "elbow"), "actuated")
    S = [[1.0], [0.0]] if joint == "shoulder" else [[0.0], [1.0]]
    h = scalar(dt, "dt", positive=True)
    dyn = ForwardDynamics(robot, dt=h, actuation=S)
    a = [1.0, 1.0, 1.0, 1.0, 0.1, 0.1]
    run = [ControlCost(1, weight=1e-4 / h), PeriodicStateCost(dyn.state, weights=a, weight=1e-5 / h)]
    term = [PeriodicStateCost(dyn.state, weights=a, weight=100.0)]
    start = np.array([3.14, 0.0, 0.0, 0.0]) if x0 is None else x0
    return ShootingProblem(
        start,
        Knot(dyn, run),
        term,
        horizon=integer(horizon, "horizon", minimum=1),
        name="double_pendulum_swing_up",
    )


def kinova_reach(*, horizon: int = 100, dt: float = 1e-2, target: Any = (0.6, 0.2, 0.5)) -> ShootingProblem:
    """Crocoddyl's arm example (``examples/arm_manipulation_fwddyn.py``) with robokit's classes: the Kinova
    Gen2 (j2s6s200: six joints, three of them continuous) from its ``arm_up`` posture puts the frame
    ``j2s6s200_end_effector`` at ``target`` with the identity rotation. Running costs: placement 1, state
    regularisation (towards x₀) 0.1, control 0.1; terminal placement 1e3; Euler steps of 10 ms, T = 100."""
    robot = _load("kinova")
    dyn = ForwardDynamics(robot, dt=dt)
    q0 = robot.reference_configurations["arm_up"]
    x0 = np.concatenate([q0, np.zeros(robot.nv)])
    goal = pin.SE3(np.eye(3), vector(target, 3, "target"))
    frame = "j2s6s200_end_effector"
    place = FramePlacementCost(robot, frame, goal, weight=1.0)
    run = [place, StateCost(dyn.state, x0, weight=1e-1), ControlCost(dyn.nu, weight=1e-1)]
    term = [FramePlacementCost(robot, frame, goal, weight=1e3)]
    return ShootingProblem(
        x0, Knot(dyn, run), term, horizon=integer(horizon, "horizon", minimum=1), name="kinova_reach"
    )


def panda_reach(
    *,
    horizon: int = 50,
    dt: float = 1e-2,
    target: Any = None,
    torque_limits: bool = True,
    obstacle: bool = False,
    obstacle_radius: float = 0.06,
    safety_distance: float = 0.05,
    collision_weight: float = 1e5,
    obstacle_offset: Any = (0.0, 0.0, 0.0),
) -> ShootingProblem:
    """The Panda arm (fingers locked) from its default posture puts ``panda_hand`` at ``target`` (a placement;
    default: (0.45, 0.3, 0.35) m, pointing down) in ``horizon`` × ``dt`` [s] (0.5 s).

    Costs: running placement 10, state regularisation (towards x₀) 0.1, control 1e-4; terminal placement 1e3.
    The unconstrained optimum asks the wrist (joints 5 and 6) for 26 and 49 N m: with ``torque_limits`` the
    URDF's limits (87 / 12 N m) are box-DDP's control bounds. With ``obstacle=True`` a sphere of
    ``obstacle_radius`` [m] sits at the midpoint of the hand's start and target (+ ``obstacle_offset``), where
    the obstacle-free motion passes 8 cm inside it; :class:`CollisionCost` (weight ``collision_weight``)
    keeps the links 4–7, the hand and the fingers ``safety_distance`` [m] away (the start is 3.8 cm away).
    """
    from robokit.collision import add_obstacle
    from robokit.collision.shapes import sphere

    robot = _load("panda", locked_joints=PANDA_FINGERS)
    dyn = ForwardDynamics(robot, dt=dt)
    x0 = np.concatenate([robot.q0, np.zeros(robot.nv)])
    goal = (
        pin.SE3(pin.utils.rpyToMatrix(np.pi, 0.0, 0.0), np.array([0.45, 0.3, 0.35]))
        if target is None
        else pin.SE3(se3(target, "target"))
    )
    place = FramePlacementCost(robot, "panda_hand", goal, weight=10.0)
    run: list[Any] = [place, StateCost(dyn.state, x0, weight=1e-1), ControlCost(dyn.nu, weight=1e-4)]
    if flag(obstacle, "obstacle"):
        pin.framesForwardKinematics(robot.model, robot.data, robot.q0)
        start = robot.data.oMf[robot.frame_id("panda_hand")].translation
        centre = 0.5 * (start + goal.translation) + np.asarray(obstacle_offset, dtype=float)
        shape = sphere(scalar(obstacle_radius, "obstacle_radius", positive=True))
        add_obstacle(robot, "obstacle", shape, pin.SE3(np.eye(3), centre))
        name = "obstacle"
        for geom in robot.collision_model.geometryObjects:
            if geom.name.startswith(("panda_hand", "panda_leftfinger", "panda_rightfinger", *_FOREARM)):
                run.append(
                    CollisionCost(robot, (geom.name, name), distance=safety_distance, weight=collision_weight)
                )
    limits = robot.model.effortLimit.copy() if flag(torque_limits, "torque_limits") else None
    knot = Knot(dyn, run, lower=None if limits is None else -limits, upper=limits)
    term = [FramePlacementCost(robot, "panda_hand", goal, weight=1e3)]
    return ShootingProblem(x0, knot, term, horizon=integer(horizon, "horizon", minimum=1), name="panda_reach")


def ur5_path(
    *, horizon: int = 100, dt: float = 2e-2, radius: float = 0.1, centre: Any = None, weight: float = 100.0
) -> ShootingProblem:
    """The UR5's ``tool0`` follows a horizontal circle of ``radius`` [m] (default centre: the tool's start
    position shifted by −radius along y) once in ``horizon`` × ``dt`` [s]: knot t carries the translation cost
    of the circle's point at t (a time-varying problem), plus state (towards x₀) and control regularisation."""
    robot = _load("ur5")
    dyn = ForwardDynamics(robot, dt=dt)
    q0 = robot.q0.copy()
    x0 = np.concatenate([q0, np.zeros(robot.nv)])
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    p0 = robot.data.oMf[robot.frame_id("tool0")].translation.copy()
    r = scalar(radius, "radius", positive=True)
    c = p0 - np.array([0.0, r, 0.0]) if centre is None else vector(centre, 3, "centre")
    T = integer(horizon, "horizon", minimum=1)
    reg = [StateCost(dyn.state, x0, weight=1e-2), ControlCost(dyn.nu, weight=1e-4)]

    def point(t: int) -> np.ndarray:
        angle = 2.0 * np.pi * t / T
        return c + r * np.array([np.sin(angle), np.cos(angle), 0.0])

    knots = [
        Knot(dyn, [FrameTranslationCost(robot, "tool0", point(t), weight=weight), *reg]) for t in range(T)
    ]
    term = [FrameTranslationCost(robot, "tool0", point(T), weight=weight * 10.0)]
    return ShootingProblem(x0, knots, term, name="ur5_path")


def quadrotor_actuation(arm: float = 0.1525, torque_coefficient: float = 0.015) -> np.ndarray:
    """S (6 × 4): the body wrench [f; τ] (LOCAL axes, the free-flyer's) of four thrusters of thrust u_i [N]
    along the body z axis at (±arm, 0) and (0, ±arm) in the plus configuration, spinning in alternate directions
    (yaw torque ±c u_i, c = ``torque_coefficient`` [m])."""
    arm = scalar(arm, "arm", positive=True)
    c = scalar(torque_coefficient, "torque_coefficient", nonnegative=True)
    S = np.zeros((6, 4))
    positions = ((arm, 0.0), (0.0, arm), (-arm, 0.0), (0.0, -arm))
    for i, ((x, y), spin) in enumerate(zip(positions, (1.0, -1.0, 1.0, -1.0), strict=True)):
        S[2, i] = 1.0
        S[3, i] = y
        S[4, i] = -x
        S[5, i] = spin * c
    return S


def quadrotor_reach(
    *, horizon: int = 100, dt: float = 2e-2, target: Any = None, thrust_limit: float | None = 10.0
) -> ShootingProblem:
    """Hector (example-robot-data's quadrotor, a free-flyer: x on SE(3) × ℝ⁶) flies from hovering height 1 m
    to ``target`` (default: 1 m ahead, 1.5 m up, level) in ``horizon`` × ``dt`` [s] through four thrusters
    (:func:`quadrotor_actuation`): nu = 4 < nv = 6, under-actuated. Thrusts within [0, ``thrust_limit``] [N]
    for box-DDP (None: unbounded)."""
    robot = _load("hector")
    dyn = ForwardDynamics(robot, dt=dt, actuation=quadrotor_actuation())
    q0 = pin.neutral(robot.model)
    q0[2] = 1.0
    x0 = np.concatenate([q0, np.zeros(robot.nv)])
    goal = pin.SE3(np.eye(3), np.array([1.0, 0.0, 1.5])) if target is None else pin.SE3(se3(target, "target"))
    frame = "base_link"
    place = FramePlacementCost(robot, frame, goal, weight=1.0)
    run = [
        place,
        StateCost(dyn.state, np.concatenate([q0, np.zeros(6)]), weights=[0.0] * 6 + [1.0] * 6, weight=1e-2),
        ControlCost(4, weight=1e-3),
    ]
    lim = None if thrust_limit is None else scalar(thrust_limit, "thrust_limit", positive=True)
    knot = Knot(
        dyn, run, lower=None if lim is None else np.zeros(4), upper=None if lim is None else np.full(4, lim)
    )
    term = [FramePlacementCost(robot, frame, goal, weight=1e3)]
    return ShootingProblem(
        x0, knot, term, horizon=integer(horizon, "horizon", minimum=1), name="quadrotor_reach"
    )


def moving_target(t: float) -> pin.SE3:
    """The moving target of :func:`panda_tracking` at time t [s]: the hand pointing down, its position on an
    ellipse in the plane x = 0.5 m (±0.15 m along y, 0.4 ± 0.1 m in z, 1.5 rad/s)."""
    p = np.array([0.5, 0.15 * np.sin(1.5 * t), 0.4 + 0.1 * np.cos(1.5 * t)])
    return pin.SE3(pin.utils.rpyToMatrix(np.pi, 0.0, 0.0), p)


def panda_tracking(robot: Any, x_ref: Any, *, target: Any = moving_target) -> Any:
    """The problem builder of MPC (:class:`robokit.control.MPC`) for the Panda's hand following ``target(t)``
    (default :func:`moving_target`): ``builder(x, t, *, horizon, dt)`` starts at the measured state x and puts
    knot k's hand at the target of time t + k Δt (the target's motion over the horizon is known). Costs:
    running placement 100, velocity regularisation 0.1 (towards ``x_ref``'s), control 1e-5 (a larger one pulls
    the torques towards zero, against gravity, and the hand sags below the target); terminal placement 1e3.

    Args:
        robot: the Panda (``robokit.load("panda", locked_joints=PANDA_FINGERS)``). x_ref: (nq + nv,) the
            reference state of the velocity regularisation. target: ``target(t) -> pin.SE3``.
    """
    from robokit._validate import robot as check_robot

    check_robot(robot)
    if not callable(target):
        raise InvalidArgument("target: expected target(t) -> pin.SE3")
    dynamics: dict[float, ForwardDynamics] = {}
    velocity_only = np.concatenate([np.zeros(robot.nv), np.ones(robot.nv)])
    reference = MultibodyState(robot).check(x_ref, "x_ref")

    def builder(x: np.ndarray, t: float, *, horizon: int, dt: float) -> ShootingProblem:
        if dt not in dynamics:
            dynamics[dt] = ForwardDynamics(robot, dt=dt)
        dyn = dynamics[dt]
        regularisation = [
            StateCost(dyn.state, reference, weights=velocity_only, weight=1e-1),
            ControlCost(dyn.nu, weight=1e-5),
        ]
        knots = [
            Knot(
                dyn,
                [FramePlacementCost(robot, "panda_hand", target(t + k * dt), weight=1e2), *regularisation],
            )
            for k in range(horizon)
        ]
        term = [FramePlacementCost(robot, "panda_hand", target(t + horizon * dt), weight=1e3)]
        return ShootingProblem(x, knots, term, name="panda_tracking")

    return builder


#: The builders by name.
PROBLEMS = {
    f.__name__: f
    for f in (
        pendulum_swing_up,
        double_pendulum_swing_up,
        kinova_reach,
        panda_reach,
        ur5_path,
        quadrotor_reach,
    )
}
