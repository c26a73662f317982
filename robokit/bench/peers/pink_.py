"""Adapter of pink (pin-pink) with qpsolvers' daqp or ProxQP: differential IK iterated to convergence.

On robokit's own Pinocchio model of the problem: one ``FrameTask`` (position and orientation costs 1), pink's
``ConfigurationLimit`` (its default gain 0.5) as the only limit, dt = 1 so that a step is the QP's Δq,
Tikhonov damping :data:`~robokit.bench.ik.PINK_DAMPING` (pink's default 1e-12 makes daqp fail on
near-singular Hessians); ProxQP with eps_abs = 1e-10, eps_rel = 0 (:data:`QP_OPTIONS`: qpsolvers' default
eps_abs 1e-3 lets each step cross a limit by ~1e-6 rad). A ``PinkError`` (no solution, not within the limits)
ends the attempt as failed; restarts and budget are the loops' shared ones.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pink
import qpsolvers
from pink.exceptions import PinkError
from pink.limits import ConfigurationLimit

from robokit.bench.ik import PINK_DAMPING, Prepared, Problem, descend, restarting
from robokit.bench.peers import INSTALL_HINT, PeerUnavailable

__all__ = ["QP_OPTIONS", "make_solver"]

#: qpsolvers backend → the options pink passes to it.
QP_OPTIONS: dict[str, dict[str, float]] = {"daqp": {}, "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0}}


def make_solver(
    problem: Problem, rng: np.random.Generator | None = None, *, qp_solver: str = "daqp"
) -> Prepared:
    """pink's loop on ``problem`` with the QP backend ``qp_solver`` (a key of :data:`QP_OPTIONS`); raises
    :class:`~robokit.bench.peers.PeerUnavailable` when qpsolvers does not have it (``rng`` unused: pink
    works on robokit's model, whose FK is Pinocchio's)."""
    if qp_solver not in QP_OPTIONS or qp_solver not in qpsolvers.available_solvers:
        raise PeerUnavailable(
            f"qpsolvers has no {qp_solver!r} (available: {qpsolvers.available_solvers}); {INSTALL_HINT} to compare"
        )
    model = problem.robot.model
    data = model.createData()
    frame = problem.frame
    limits = [ConfigurationLimit(model)]
    task = pink.FrameTask(frame, position_cost=1.0, orientation_cost=1.0)
    options: dict[str, Any] = QP_OPTIONS[qp_solver]

    def attempt(i: int, q: np.ndarray, budget: int) -> tuple[np.ndarray, int, bool]:
        configuration = pink.Configuration(model, data, q, copy_data=False)
        task.set_target(problem.targets[i])

        def step() -> None:
            v = pink.solve_ik(
                configuration, [task], 1.0, solver=qp_solver, damping=PINK_DAMPING, limits=limits, **options
            )
            configuration.integrate_inplace(v, 1.0)

        return descend(
            lambda: configuration.get_transform_frame_to_world(frame),
            step,
            lambda: configuration.q.copy(),
            problem.targets[i],
            budget,
            failures=(PinkError,),
        )

    extra = ", eps_abs 1e-10, eps_rel 0" if options else ""
    return Prepared(
        restarting(problem, attempt),
        f"pink_{qp_solver} = pink {pink.__version__} FrameTask + ConfigurationLimit (gain 0.5), dt 1, "
        f"damping {PINK_DAMPING:g}, {qp_solver}{extra}",
    )
