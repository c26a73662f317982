"""Adapter of mink (on MuJoCo): the loop of the pink adapter, in mink, on MuJoCo's model of the same chain.

The model is MuJoCo's reading of the problem's chain URDF (:func:`robokit.bench.peers.urdf.chain`: the
kinematic chain from the root to the frame, meshes stripped, locked joints baked into fixed joints), with the
static bodies kept (``fusestatic="false"``, so that the frame's body exists), set up by
:func:`robokit.bench.peers.mujoco_.model`. One ``FrameTask`` (costs 1), mink's ``ConfigurationLimit``
(its default gain 0.95), dt = 1, damping :data:`~robokit.bench.ik.PINK_DAMPING`, daqp; its forward
kinematics is checked against Pinocchio's first.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mink
import numpy as np
import pinocchio as pin
from mink.exceptions import MinkError

from robokit.bench.ik import PINK_DAMPING, Prepared, Problem, checked_fk_error, descend, restarting
from robokit.bench.peers import mujoco_, urdf

__all__ = ["QP_SOLVER", "make_solver"]

#: The QP backend mink is run with.
QP_SOLVER = "daqp"


def make_solver(problem: Problem, rng: np.random.Generator) -> Prepared:
    """mink's loop on ``problem``; ``rng`` draws the configurations of the FK check."""
    root = urdf.chain(problem.urdf_path, problem.link, problem.locked)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", fusestatic="false")  # keep the frame's body
    m, _ = mujoco_.model(ET.tostring(root, encoding="unicode"), problem.robot)
    link = problem.link
    configuration = mink.Configuration(m)

    def pose() -> pin.SE3:
        M = configuration.get_transform_frame_to_world(link, "body")
        return pin.SE3(M.rotation().as_matrix(), M.translation())

    def fk(q: np.ndarray) -> np.ndarray:
        configuration.update(q)
        return pose().homogeneous

    fk_error = checked_fk_error("mink", problem, fk, rng)
    task = mink.FrameTask(link, "body", position_cost=1.0, orientation_cost=1.0)
    limits = [mink.ConfigurationLimit(m)]
    targets = [mink.SE3.from_matrix(T.homogeneous) for T in problem.targets]

    def attempt(i: int, q: np.ndarray, budget: int) -> tuple[np.ndarray, int, bool]:
        configuration.update(q)
        task.set_target(targets[i])

        def step() -> None:
            v = mink.solve_ik(
                configuration, [task], 1.0, QP_SOLVER, damping=PINK_DAMPING, safety_break=True, limits=limits
            )
            configuration.integrate_inplace(v, 1.0)

        return descend(
            pose, step, lambda: configuration.q.copy(), problem.targets[i], budget, failures=(MinkError,)
        )

    note = (
        f"mink = mink FrameTask + ConfigurationLimit (gain 0.95), dt 1, damping {PINK_DAMPING:g}, {QP_SOLVER}, "
        f"on MuJoCo {mujoco_.version()}'s model of the chain URDF"
    )
    return Prepared(restarting(problem, attempt), note, fk_error)
