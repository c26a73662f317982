"""The task interface of §4.3: an error e(q) driven to zero at the rate ė = −λe (§4.2), written A q̇ = b.

A task evaluates on a :class:`~robokit.ik.configuration.Configuration` (the kinematics computed once):

    e = compute_error(c) ∈ ℝᵐ          unweighted (units: see each task)
    J = compute_jacobian(c) ∈ ℝ^{m×nv} ∂e/∂q on the manifold: e(q ⊕ δ) = e(q) + J δ + o(‖δ‖), δ ∈ ℝ^nv
    f = compute_feedforward(c) ∈ ℝᵐ    what a moving target contributes (None for a fixed one)

and :meth:`Task.compute_terms` gives the pair A = W J, b = W(−λe + f), W = diag(w) the per-row ``weights``
(a zero weight frees that row). A q̇ = b is then ė = −λe on every weighted row: the error-correction profile
of §4.2. The notes write the tasks (A₁, b₁) ≫ (A₂, b₂) and ask for A x = b; §4.3.1 prints ‖A x + b‖, which is
the same problem with b negated (robokit uses A x = b throughout).
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from robokit._validate import integer, scalar, vector
from robokit.errors import DimensionError, InvalidArgument
from robokit.ik.configuration import Configuration

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["Task", "TaskTerms", "WeightedTask"]


class TaskTerms(NamedTuple):
    """The velocity-level equation A q̇ = b of a task at one configuration."""

    A: np.ndarray  #: (m, nv)
    b: np.ndarray  #: (m,)


class Task(abc.ABC):
    """A task: an error e(q) driven to zero at the rate ė = −gain · e (§4.2), written A q̇ = b (§4.3).

    Attributes:
        gain: λ > 0 [1/s].
        weights: per-row weights w ≥ 0 ``(m,)``, or None for all ones (a zero weight frees that row).
    """

    gain: float
    weights: np.ndarray | None

    @abc.abstractmethod
    def compute_error(self, configuration: Configuration) -> np.ndarray:
        """e(q) ``(m,)``, unweighted."""

    @abc.abstractmethod
    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        """∂e/∂q on the manifold ``(m, nv)``, unweighted."""

    def compute_feedforward(self, configuration: Configuration) -> np.ndarray | None:
        """f ``(m,)``: minus the rate of e that the target's own motion causes (None: a fixed target)."""
        return None

    def compute_terms(self, configuration: Configuration) -> TaskTerms:
        """(A, b) at the configuration: A = W ∂e/∂q ``(m, nv)``, b = W(−gain · e + f) ``(m,)``.

        Raises:
            FrameNotFound: unknown frame. DimensionError: weights or a target of the wrong size for the robot.
        """
        e = self.compute_error(configuration)
        A = self.compute_jacobian(configuration)
        b = -self.gain * e
        f = self.compute_feedforward(configuration)
        if f is not None:
            b = b + f
        w = self.weights
        if w is None:
            return TaskTerms(A, b)
        if w.shape != e.shape:
            raise DimensionError(f"{type(self).__name__}.weights", e.shape, w.shape)
        return TaskTerms(w[:, None] * A, w * b)

    # conveniences on (robot, q): validate q, build the Configuration, evaluate

    def compute(self, robot: Robot, q: Any) -> TaskTerms:
        """:meth:`compute_terms` at ``q`` ``(nq,)`` of ``robot``.

        Raises:
            DimensionError, NonFiniteInput, InvalidConfiguration: bad q. FrameNotFound: unknown frame.
        """
        return self.compute_terms(Configuration(robot, q))

    def error(self, robot: Robot, q: Any) -> np.ndarray:
        """The task error e(q) ``(m,)`` (for reports; see the class for its units)."""
        return self.compute_error(Configuration(robot, q))

    def jacobian(self, robot: Robot, q: Any) -> np.ndarray:
        """∂e/∂q on the manifold, ``(m, nv)``."""
        return self.compute_jacobian(Configuration(robot, q))


@dataclass(frozen=True, eq=False, kw_only=True)
class WeightedTask(Task):
    """A task with the two keyword-only options every target task has: ``gain`` λ > 0 [1/s] and per-row
    ``weights`` (any (m,) array-like ≥ 0, not all zero; a read-only array, or None for all ones, once built)."""

    gain: float = 1.0
    weights: Any = None
    #: the rows that measured errors count (:func:`weighted_rows` of the weights)
    _rows: Any = field(default=None, init=False, repr=False)

    def _settle(self, convert: Callable[[Any], Any], rows: int | None, motion: str | None = None) -> None:
        """Check and store the fields: the target (refused when it is a frame name or index, the old
        (frame, target) order; else ``convert(target)``), the frame (if the task has one), the gain, the
        target's motion field named ``motion`` ``(rows,)`` and the weights ``(rows,)`` (rows None: known only
        when evaluated)."""
        name = type(self).__name__
        has_frame = hasattr(self, "frame")
        target = getattr(self, "target")  # noqa: B009 - a field of every subclass, not of this class
        target_first(name, target, f"{name}(target{', frame' if has_frame else ''}, *, gain=…)")
        set_ = object.__setattr__
        set_(self, "target", convert(target))
        if has_frame:
            set_(self, "frame", frame_name(getattr(self, "frame")))  # noqa: B009
        set_(self, "gain", gain(self.gain))
        if motion is not None and rows is not None:
            set_(self, motion, optional_vector(getattr(self, motion), rows, motion))
        set_(self, "weights", weights(self.weights, rows))
        set_(self, "_rows", weighted_rows(self.weights))


# -- construction helpers shared by the tasks ---------------------------------------------------------------


def frozen_array(x: Any) -> np.ndarray:
    out = np.array(x, dtype=float)
    out.setflags(write=False)
    return out


def gain(value: Any) -> float:
    return scalar(value, "gain", positive=True)


def frame_name(frame: Any) -> str | int:
    """A frame name, or an index ≥ 0 (checked against the robot when the task is evaluated)."""
    if isinstance(frame, str):
        return frame
    try:
        return integer(frame, "frame", minimum=0)
    except InvalidArgument:
        raise InvalidArgument(
            f"frame: expected a frame name (str) or index (int ≥ 0), received {frame!r}"
        ) from None


def target_first(task: str, target: Any, signature: str) -> None:
    """A frame name or index where the target goes: the arguments are in the old (frame, target) order."""
    if isinstance(target, (str, int, np.integer)) and not isinstance(target, (bool, np.bool_)):
        raise InvalidArgument(
            f"{task}: the target comes first, then the frame: {signature}; received {target!r} as the target "
            "(a frame name or index: swap the two arguments)"
        )


def optional_vector(x: Any, size: int, name: str) -> np.ndarray | None:
    return None if x is None else frozen_array(vector(x, size, name))


def weights(w: Any, size: int | None, name: str = "weights") -> np.ndarray | None:
    """Per-row weights ≥ 0, not all zero, ``(size,)`` (any length when ``size`` is None: checked when the task
    is evaluated, and kept even when all ones); None when ``w`` is None or all ones."""
    if w is None:
        return None
    arr = np.asarray(w)
    if arr.ndim != 1:
        raise DimensionError(name, (size if size is not None else -1,), arr.shape)
    arr = vector(arr, arr.shape[0] if size is None else size, name)
    if not (np.all(arr >= 0.0) and np.any(arr > 0.0)):
        raise InvalidArgument(f"{name}: expected weights ≥ 0, not all zero, received {arr.tolist()}")
    return None if size is not None and np.all(arr == 1.0) else frozen_array(arr)


#: The rows a measured error counts: None (all), an index array, or False (none: the error is NaN).
Mask = np.ndarray | bool | None


def weighted_rows(w: np.ndarray | None) -> Mask:
    """The rows whose weight is > 0, of weights ``w`` (None: all ones)."""
    if w is None or bool(np.all(w > 0.0)):
        return None
    rows = np.flatnonzero(w > 0.0)
    return rows if rows.size else False
