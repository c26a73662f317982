"""Tasks on one frame (§4.1, §4.2): its pose, its origin, its rotation; motion vectors [linear; angular].

- :class:`FrameTask`        e = log₆(M*⁻¹ M(q)) ∈ ℝ⁶ in the frame's LOCAL axes, J = Jlog₆(M*⁻¹M) · ᶠJ(q);
                            with some weights at zero, the decoupled e = [R*ᵀ(p − p*); log₃(R*ᵀR)].
- :class:`PositionTask`     e = p(q) − p* ∈ ℝ³ (world axes), J = rows 0:3 of the LOCAL_WORLD_ALIGNED Jacobian.
- :class:`OrientationTask`  e = log₃(R*ᵀ R(q)) ∈ ℝ³ (frame axes), J = Jlog₃(R*ᵀR) · rows 3:6 of ᶠJ(q).

Each also gives :meth:`measure`, the (position [m], rotation [rad]) errors that tolerances are judged on, over
the axes whose weight is > 0 (NaN for what the task does not constrain).
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass, field

import numpy as np
import pinocchio as pin

from robokit._validate import rotation, se3, vector
from robokit.ik.configuration import Configuration
from robokit.ik.tasks.base import Mask, WeightedTask, frozen_array, weighted_rows

__all__ = ["FrameTask", "OrientationTask", "PositionTask"]


def _masked_norm(x: np.ndarray, mask: Mask) -> float:
    """‖x‖ over the rows of ``mask`` (see :data:`Mask`)."""
    if mask is False:
        return math.nan
    if mask is not None:
        x = x[mask]
    return math.sqrt(float(x.dot(x)))


@dataclass(frozen=True, eq=False)
class FrameTask(WeightedTask):
    """Pose of ``frame`` at ``target``: e = log₆(M*⁻¹ M(q)) ∈ ℝ⁶ [m; rad], in the frame's LOCAL axes.

    J = Jlog₆(E) · ᶠJ(q), E = M*⁻¹M. With a moving target of twist v* (``velocity``, in the target's own axes,
    as :mod:`robokit.ik.tracking` gives it), E moves as E⁻¹Ė = ν − Ad(E⁻¹) v*, so the feed-forward is
    f = Jlog₆(E) Ad(E⁻¹) v* and A q̇ = b makes ė = −gain · e exactly (to first order in dt).

    When some of the six weights are zero the error is the decoupled e = [R*ᵀ(p − p*); log₃(R*ᵀR)] (target
    axes; ``decoupled`` is True), J = [R*ᵀR ᶠJ_lin; Jlog₃(R*ᵀR) ᶠJ_ang], so that a zero weight frees exactly
    that axis (in log₆ the translation and rotation rows mix); its feed-forward is
    f = [v*_lin + ω* × e_lin; Jlog₃(E_R) E_Rᵀ ω*].

    Args:
        target: desired placement M* (``pin.SE3`` or 4×4 homogeneous matrix).
        frame: frame name or index.
        gain: λ > 0 [1/s].
        velocity: v* ``(6,)`` [m/s; rad/s] in the target's axes, or None for a fixed target.
        weights: ``(6,)`` ≥ 0 [linear; angular] in the target's axes, or None for all ones.

    Raises:
        InvalidArgument: a frame name or index as the target (the order is target, then frame), a bad frame,
            gain or weights. DimensionError, NonFiniteInput, NotARotation, InvalidConfiguration: bad arrays.
    """

    target: pin.SE3
    frame: str | int
    _: KW_ONLY
    velocity: np.ndarray | None = None
    decoupled: bool = field(init=False)

    def __post_init__(self) -> None:
        self._settle(lambda M: pin.SE3(se3(M, "target")), 6, "velocity")  # a copy of M*: no aliasing
        w = self.weights
        object.__setattr__(self, "decoupled", w is not None and bool(np.any(w == 0.0)))
        object.__setattr__(
            self, "_rows", (None, None) if w is None else (weighted_rows(w[:3]), weighted_rows(w[3:]))
        )

    def _evaluate(self, configuration: Configuration) -> tuple[pin.SE3, np.ndarray, np.ndarray]:
        """(E = M*⁻¹ M(q), e, E's translation), once per configuration: the error, its Jacobian and the
        measured errors read them."""
        out = configuration._derived.get(self)
        if out is None:
            E = self.target.actInv(configuration._placement(configuration.frame_id(self.frame)))
            t = E.translation
            e = np.concatenate([t, pin.log3(E.rotation)]) if self.decoupled else pin.log6(E).np
            out = configuration._derived[self] = (E, e, t)
        return out

    def compute_error(self, configuration: Configuration) -> np.ndarray:
        return self._evaluate(configuration)[1].copy()

    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        E = self._evaluate(configuration)[0]
        J = configuration._jacobian(configuration.frame_id(self.frame), pin.LOCAL)
        if not self.decoupled:
            return np.dot(pin.Jlog6(E), J)
        out = np.empty_like(J)
        R = E.rotation
        out[:3] = np.dot(R, J[:3])
        out[3:] = np.dot(pin.Jlog3(R), J[3:])
        return out

    def compute_feedforward(self, configuration: Configuration) -> np.ndarray | None:
        v = self.velocity
        if v is None:
            return None
        E = self._evaluate(configuration)[0]
        if not self.decoupled:
            return pin.Jlog6(E) @ (E.inverse().action @ v)
        R = E.rotation
        return np.concatenate([v[:3] + np.cross(v[3:], E.translation), pin.Jlog3(R) @ (R.T @ v[3:])])

    def measure(self, configuration: Configuration) -> tuple[float, float]:
        """(‖R*ᵀ(p − p*)‖ = ‖p − p*‖ [m], ‖log₃(R*ᵀR)‖ [rad]) over the axes whose weight is > 0 (the target's
        axes; NaN for a block without one). log₃(R*ᵀR) is the angular part of e, decoupled or not (that of
        log₆ is log₃ of the rotation)."""
        _, e, t = self._evaluate(configuration)
        mask_t, mask_r = self._rows
        return _masked_norm(t, mask_t), _masked_norm(e[3:], mask_r)


@dataclass(frozen=True, eq=False)
class PositionTask(WeightedTask):
    """Origin of ``frame`` at ``target``: e = p(q) − p* ∈ ℝ³ [m], world axes.

    J = rows 0:3 of the LOCAL_WORLD_ALIGNED Jacobian (ṗ = J q̇); a moving target adds f = ṗ*.

    Args:
        target: p* ``(3,)`` [m] in the world frame.
        frame: frame name or index.
        gain: λ > 0 [1/s].
        velocity: ṗ* ``(3,)`` [m/s] (world), or None.
        weights: ``(3,)`` ≥ 0 on the world axes, or None.
    """

    target: np.ndarray
    frame: str | int
    _: KW_ONLY
    velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._settle(lambda p: frozen_array(vector(p, 3, "target")), 3, "velocity")

    def compute_error(self, configuration: Configuration) -> np.ndarray:
        return configuration._placement(configuration.frame_id(self.frame)).translation - self.target

    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        # rows 0:3 of the LOCAL_WORLD_ALIGNED Jacobian, R ᶠJ_lin (R ᶠv is ṗ: the origin's velocity, world axes)
        fid = configuration.frame_id(self.frame)
        return configuration._placement(fid).rotation @ configuration._jacobian(fid, pin.LOCAL)[:3]

    def compute_feedforward(self, configuration: Configuration) -> np.ndarray | None:
        return self.velocity

    def measure(self, configuration: Configuration) -> tuple[float, float]:
        """(‖p − p*‖ [m] over the weighted axes, NaN)."""
        return _masked_norm(self.compute_error(configuration), self._rows), math.nan


@dataclass(frozen=True, eq=False)
class OrientationTask(WeightedTask):
    """Rotation of ``frame`` at ``target``: e = log₃(R*ᵀ R(q)) ∈ ℝ³ [rad], in the frame's axes.

    J = Jlog₃(E) · rows 3:6 of ᶠJ(q), E = R*ᵀR. A target turning at ω* (``angular_velocity``, in the
    target's axes) moves E as Eᵀ Ė = [ω − Eᵀω*]ₓ, hence the feed-forward f = Jlog₃(E) Eᵀ ω*.

    Args:
        target: R* (3×3 rotation matrix).
        frame: frame name or index.
        gain: λ > 0 [1/s].
        angular_velocity: ω* ``(3,)`` [rad/s] in the target's axes, or None.
        weights: ``(3,)`` ≥ 0, or None.
    """

    target: np.ndarray
    frame: str | int
    _: KW_ONLY
    angular_velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._settle(lambda R: frozen_array(rotation(R, "target")), 3, "angular_velocity")

    def _evaluate(self, configuration: Configuration) -> tuple[np.ndarray, np.ndarray]:
        """(E = R*ᵀ R(q), e = log₃(E)), once per configuration."""
        out = configuration._derived.get(self)
        if out is None:
            E = np.dot(self.target.T, configuration._placement(configuration.frame_id(self.frame)).rotation)
            out = configuration._derived[self] = (E, pin.log3(E))
        return out

    def compute_error(self, configuration: Configuration) -> np.ndarray:
        return self._evaluate(configuration)[1].copy()

    def compute_jacobian(self, configuration: Configuration) -> np.ndarray:
        E = self._evaluate(configuration)[0]
        return np.dot(
            pin.Jlog3(E), configuration._jacobian(configuration.frame_id(self.frame), pin.LOCAL)[3:]
        )

    def compute_feedforward(self, configuration: Configuration) -> np.ndarray | None:
        w = self.angular_velocity
        if w is None:
            return None
        E = self._evaluate(configuration)[0]
        return pin.Jlog3(E) @ (E.T @ w)

    def measure(self, configuration: Configuration) -> tuple[float, float]:
        """(NaN, ‖log₃(R*ᵀR)‖ [rad] over the weighted axes)."""
        return math.nan, _masked_norm(self._evaluate(configuration)[1], self._rows)
