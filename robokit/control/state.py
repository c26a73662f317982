"""The state x = (q, v) of an optimal control problem (§8), on the robot's manifold.

An optimal control problem searches trajectories of states; with joints whose configuration is not a vector
(free-flyers, continuous joints), x lives on 𝒳 = 𝒬 × ℝⁿᵛ and its variations in the tangent space ℝ²ⁿᵛ:

    x₁ ⊖ x₀ = (q₁ ⊖ q₀, v₁ − v₀)        (``pin.difference``)
    x ⊕ δx  = (q ⊕ δq, v + δv)           (``pin.integrate``)

Every derivative of a dynamics or a cost is taken in these tangent coordinates (Fx is 2nv × 2nv, not
(nq + nv)²), and the solvers move along them: the quadratic models of DDP live on the tangent space at the
current trajectory [Mastalli et al. 2020].

- :class:`MultibodyState`  the state of a robot, (q, v) with nx = nq + nv and ndx = 2nv.
- :class:`VectorState`     ℝⁿ (the discrete linear systems of LQR): ⊖ and ⊕ are − and +.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import _as_float_array, configuration, integer, tangent, vector
from robokit._validate import robot as check_robot
from robokit.errors import DimensionError

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["MultibodyState", "State", "VectorState"]

_ARG0, _ARG1 = pin.ArgumentPosition.ARG0, pin.ArgumentPosition.ARG1


class State:
    """The interface of a state space: ``nx`` coordinates, ``ndx`` tangent coordinates, ⊖, ⊕ and their
    Jacobians. Subclasses: :class:`MultibodyState`, :class:`VectorState`."""

    nx: int
    ndx: int
    #: True when ⊖ and ⊕ are − and + (their Jacobians are ±I)
    euclidean: bool

    def diff(self, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
        """x₁ ⊖ x₀ ``(ndx,)``: the tangent vector at x₀ that ⊕ carries to x₁."""
        raise NotImplementedError

    def integrate(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """x ⊕ δx ``(nx,)``."""
        raise NotImplementedError

    def jdiff(self, x0: np.ndarray, x1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(∂(x₁ ⊖ x₀)/∂x₀, ∂(x₁ ⊖ x₀)/∂x₁), each ndx × ndx."""
        raise NotImplementedError

    def jintegrate(self, x: np.ndarray, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(∂(x ⊕ δx)/∂x, ∂(x ⊕ δx)/∂δx), each ndx × ndx."""
        raise NotImplementedError

    def zero(self) -> np.ndarray:
        """The origin of the space (the neutral configuration and zero velocity)."""
        raise NotImplementedError

    def check(self, x: Any, name: str = "x") -> np.ndarray:
        """``x`` validated: a finite float64 ``(nx,)`` state (unit quaternions for a robot's joints)."""
        raise NotImplementedError


class VectorState(State):
    """ℝⁿ: x₁ ⊖ x₀ = x₁ − x₀ and x ⊕ δx = x + δx."""

    euclidean = True

    def __init__(self, n: int) -> None:
        self.nx = self.ndx = integer(n, "n (state size)", minimum=1)
        self._eye = np.eye(self.nx)

    def diff(self, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
        return x1 - x0

    def integrate(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        return x + dx

    def jdiff(self, x0: np.ndarray, x1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return -self._eye, self._eye.copy()

    def jintegrate(self, x: np.ndarray, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._eye.copy(), self._eye.copy()

    def zero(self) -> np.ndarray:
        return np.zeros(self.nx)

    def check(self, x: Any, name: str = "x") -> np.ndarray:
        return vector(x, self.nx, name).copy()

    def __repr__(self) -> str:
        return f"VectorState({self.nx})"


def _flat(model: pin.Model) -> bool:
    """True when every joint's configuration space is a vector space or S¹ (then ∂⊕/∂x = ∂⊕/∂δx = I and
    ∂⊖/∂x₁ = −∂⊖/∂x₀ = I)."""
    return all(j.nq == j.nv or (j.nq == 2 and j.nv == 1) for j in model.joints[1:])


class MultibodyState(State):
    """The state x = (q, v) of ``robot``: nx = nq + nv coordinates, ndx = 2nv tangent ones.

    ``euclidean`` is True when every joint is a vector space or S¹ (revolute, prismatic, continuous): then the
    Jacobians of ⊖ and ⊕ are ±I and the solvers skip them.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = check_robot(robot)
        self.model = robot.model
        self.nq, self.nv = robot.model.nq, robot.model.nv
        self.nx, self.ndx = self.nq + self.nv, 2 * self.nv
        self.euclidean = _flat(robot.model)
        self._eye = np.eye(self.ndx)

    def diff(self, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
        nq = self.nq
        return np.concatenate([pin.difference(self.model, x0[:nq], x1[:nq]), x1[nq:] - x0[nq:]])

    def integrate(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        nq, nv = self.nq, self.nv
        return np.concatenate([pin.integrate(self.model, x[:nq], dx[:nv]), x[nq:] + dx[nv:]])

    def jdiff(self, x0: np.ndarray, x1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.euclidean:
            return -self._eye, self._eye.copy()
        nq, nv = self.nq, self.nv
        J0, J1 = self._eye.copy(), self._eye.copy()
        J0[nv:, nv:] *= -1.0
        J0[:nv, :nv], J1[:nv, :nv] = pin.dDifference(self.model, x0[:nq], x1[:nq])
        return J0, J1

    def jintegrate(self, x: np.ndarray, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.euclidean:
            return self._eye.copy(), self._eye.copy()
        nq, nv = self.nq, self.nv
        Jx, Jdx = self._eye.copy(), self._eye.copy()
        q, dq = x[:nq], dx[:nv]
        Jx[:nv, :nv] = pin.dIntegrate(self.model, q, dq, _ARG0)
        Jdx[:nv, :nv] = pin.dIntegrate(self.model, q, dq, _ARG1)
        return Jx, Jdx

    def zero(self) -> np.ndarray:
        return np.concatenate([pin.neutral(self.model), np.zeros(self.nv)])

    def check(self, x: Any, name: str = "x") -> np.ndarray:
        arr = _as_float_array(x, name)
        if arr.shape != (self.nx,):
            raise DimensionError(
                f"{name} (the state (q, v): nq = {self.nq}, nv = {self.nv})", (self.nx,), arr.shape
            )
        q = configuration(self.robot, arr[: self.nq], f"{name}[:nq] (q)")
        v = tangent(self.robot, arr[self.nq :], f"{name}[nq:] (v)")
        return np.concatenate([q, v])

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) of ``x``."""
        return x[: self.nq], x[self.nq :]

    def __repr__(self) -> str:
        return f"MultibodyState({self.robot.name!r}, nq={self.nq}, nv={self.nv})"
