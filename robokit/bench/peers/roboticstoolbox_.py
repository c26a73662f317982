"""Adapter of roboticstoolbox-python: its ``Robot`` read from a URDF tree, and its compiled ``ETS.ik_LM``.

``robokit bench dynamics`` times the ``rne`` of :func:`robot` (pure Python). ``robokit bench ik`` runs
:func:`make_solver`: ``ETS.ik_LM`` (C++, Levenberg-Marquardt, Chan's damping, k = 1) on an ERobot of the
problem's chain URDF (:func:`robokit.bench.peers.urdf.chain`; on the Panda without the finger joints, which
rtb 1.5 mis-handles), ``joint_limits=True`` (it rejects out-of-limit solutions and searches again), its own
restart settings (the defaults ``ilimit`` = 30 steps per search, ``slimit`` = 100 searches: up to 3000 steps,
more than the other loops' 1000; with ilimit 100, slimit 21 it missed 0.8 % of the Panda set), ``tol`` =
:data:`TOL` on its residual E = ½ eᵀe (‖e‖ < 1e-4 implies both tolerances; its default 1e-6 does not). Its
restarts draw from its own unseeded generator: its numbers can change from run to run.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import roboticstoolbox as rtb
from roboticstoolbox.models.URDF.URDFRobot import URDF_read

from robokit.bench.ik import POSITION_TOLERANCE, Outcome, Prepared, Problem, checked_fk_error
from robokit.bench.peers import urdf

__all__ = ["TOL", "make_solver", "robot"]

#: ik_LM's residual tolerance E = ½ eᵀe < TOL ⇔ ‖e‖ < 1e-4 (e = [Δp; angle·axis]).
TOL = 0.5 * POSITION_TOLERANCE**2


def robot(root: ET.Element) -> Any:
    """roboticstoolbox-python's ``Robot`` read from the URDF tree (through a temporary file)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "robot.urdf")
        ET.ElementTree(root).write(path)
        elinks, name, _ = URDF_read(path)
    return rtb.Robot(elinks, name=name)


def make_solver(problem: Problem, rng: np.random.Generator) -> Prepared:
    """``ETS.ik_LM`` on ``problem`` with its own budget; ``rng`` draws the configurations of the FK check."""
    ets = robot(urdf.chain(problem.urdf_path, problem.link, problem.locked)).ets(end=problem.link)
    if ets.n != problem.robot.nv:
        raise RuntimeError(f"rtb's chain has {ets.n} joints, Pinocchio's model {problem.robot.nv}")
    fk_error = checked_fk_error("rtb", problem, lambda q: np.asarray(ets.fkine(q).A), rng)
    targets = [T.homogeneous for T in problem.targets]

    def solve(i: int) -> Outcome:
        s = ets.ik_LM(targets[i], q0=problem.starts[i], tol=TOL, joint_limits=True)  # its own budget
        return Outcome(np.asarray(s.q, dtype=float), int(s.iterations), int(s.searches) - 1, bool(s.success))

    note = (
        f"rtb = ETS.ik_LM (C++, method chan, k 1, joint_limits, its default ilimit 30 and slimit 100, tol "
        f"{TOL:g}) on an ERobot of the chain URDF"
    )
    return Prepared(solve, note, fk_error)
