"""The compiled core of :func:`robokit.ik.solve` (``robokit/ik/_lm.cpp``): loading it, and running the search.

The core is an accelerator of the three frame tasks that solve() builds for its Python loop; it reads the
task's data (target, frame, weights, whether the pose error is decoupled: :class:`CoreProblem`), the joint limits
(:class:`~robokit.ik.limits.JointLimits`, once per robot) and the :class:`~robokit.ik.search.Settings`,
and runs the whole multi-start search in C++. It is refused when it was built against another Pinocchio
than the one imported, or from another version of ``_lm.cpp`` (``API_VERSION``).
"""

from __future__ import annotations

import importlib.util
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit.ik.limits import JointLimits
from robokit.ik.search import REASONS, Settings, restart_sampler
from robokit.robot import Robot

__all__ = ["COMPILED_CORE", "CoreProblem", "compiled_search", "load_core"]

#: The interface version of robokit/ik/_lm.cpp that this module calls.
_CORE_API = 4

#: The kinds of problem as the core numbers them.
_POSE, _DECOUPLED_POSE, _POSITION, _ORIENTATION = range(4)


def load_core() -> tuple[Any, str]:
    """The compiled core and a sentence on its state; ``None`` when it cannot be used."""
    try:
        from robokit.ik import _lm
    except ImportError as exc:
        if importlib.util.find_spec("robokit.ik._lm") is None:
            return None, (
                "not available: not built (the install found no C++17 compiler, or the build failed); "
                "reinstall robokit with one to build it"
            )
        return None, f"not available: it does not load ({exc}); reinstall robokit to rebuild it"
    if pin.__version__ != _lm.PINOCCHIO_VERSION:
        return None, (
            f"not used: built against Pinocchio {_lm.PINOCCHIO_VERSION}, Pinocchio {pin.__version__} is "
            "imported; reinstall robokit to rebuild it"
        )
    if getattr(_lm, "API_VERSION", None) != _CORE_API:
        return None, "not used: built from another robokit/ik/_lm.cpp; reinstall robokit to rebuild it"
    return _lm, f"robokit.ik._lm, built against Pinocchio {_lm.PINOCCHIO_VERSION}"


CORE: Any
#: Whether :func:`robokit.ik.solve` can run its compiled core, as a sentence (``"robokit.ik._lm, built
#: against …"`` when it can, else why not).
COMPILED_CORE: str
CORE, COMPILED_CORE = load_core()


class CoreProblem(NamedTuple):
    """A frame task as the core reads it: the data of the FrameTask, PositionTask or OrientationTask that
    solve() would build (the same checked target, frame and weights)."""

    frame_id: int
    kind: int  #: 0 pose, 1 decoupled pose, 2 position, 3 orientation
    target: Any  #: M* (pin.SE3) for a pose, p* (3,) for a position, R* (3, 3) for an orientation
    weights: np.ndarray | None  #: (m,), None for all ones


def core_problem(frame_id: int, kind: str, target: Any, weights: tuple[float, ...] | None) -> CoreProblem:
    """The problem of a checked target of ``kind`` ("pose", "position", "orientation"): as the tasks do, a
    pose with a zero weight is the decoupled pose error (:attr:`FrameTask.decoupled`), all-one weights none."""
    w = None if weights is None or all(x == 1.0 for x in weights) else np.array(weights)
    if kind == "pose":
        code = _DECOUPLED_POSE if weights is not None and 0.0 in weights else _POSE
    else:
        code = _POSITION if kind == "position" else _ORIENTATION
        target = np.ascontiguousarray(target, dtype=float)  # R* may be a column-major view
    return CoreProblem(frame_id, code, target, w)


def compiled_search(
    robot: Robot,
    limits: JointLimits,
    frame_id: int,
    kind: str,
    target: Any,
    weights: tuple[float, ...] | None,
    q: np.ndarray,
    rng: Any,
    settings: Settings,
) -> tuple[np.ndarray, float, float, int, int, str]:
    """:func:`robokit.ik.search.multistart` by the compiled core, for a checked target of ``kind``: (q,
    position error, rotation error, iterations, restarts, reason)."""
    if limits.compiled is None:
        limits.compiled = CORE.make_limits(limits)
    # the core draws uniform restarts itself; the others through numpy (robot.random_configuration)
    draw = _no_draw if limits.uniform else restart_sampler(limits, robot, rng)
    out = np.array(q)  # the core writes the answer here
    problem = core_problem(frame_id, kind, target, weights)
    pe, re, it, restarts, reason = CORE.search(
        robot.model, robot.data, limits.compiled, problem, settings, out, draw
    )
    return out, pe, re, it, restarts, REASONS[reason]


def _no_draw() -> np.ndarray:
    raise AssertionError("the compiled core draws the restarts of fully bounded robots itself")
