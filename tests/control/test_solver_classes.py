"""The solver classes of robokit.control (ILQR, DDP, FDDP, BoxDDP): the same options and results as solve()."""

from __future__ import annotations

import numpy as np
import pytest

from robokit import control
from robokit.control import problems
from robokit.errors import InvalidArgument


@pytest.mark.parametrize("cls", [control.ILQR, control.DDP, control.FDDP, control.BoxDDP])
def test_a_solver_class_is_what_solve_runs(cls: type[control.Solver]) -> None:
    P = problems.pendulum_swing_up(horizon=20)
    opts = control.SolverOptions(max_iterations=15)
    direct = cls(P, opts).solve(*control.initial_guess(P))
    via = control.solve(P, solver=cls.name, options=opts, backend="python")
    assert direct.solver == via.solver == cls.name
    assert direct.iterations == via.iterations and direct.cost == pytest.approx(via.cost, rel=1e-12)
    np.testing.assert_allclose(direct.us, via.us, atol=1e-12)
    assert not direct.gains.flags.writeable


def test_solver_classes_refuse_what_is_not_a_problem_or_options() -> None:
    P = problems.pendulum_swing_up(horizon=5)
    with pytest.raises(InvalidArgument, match="ShootingProblem"):
        control.FDDP("pendulum")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="SolverOptions"):
        control.FDDP(P, {"max_iterations": 3})  # type: ignore[arg-type]
