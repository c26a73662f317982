"""The costs of an optimal control problem (§8): each a residual r(x, u) and ℓ = ½ w Σᵢ aᵢ rᵢ².

A cost is a weighted least-squares term on a residual: ``weight`` w ≥ 0 and per-row ``weights`` a ≥ 0
(Crocoddyl's weighted-quadratic activation). Its gradient and Gauss–Newton Hessian come from the residual's
Jacobian R:

    ℓ_z = w Rᵀ A r,    ℓ_zz ≈ w Rᵀ A R        (A = diag(a), z = x or u; the second-order term Σ rᵢ ∇²rᵢ is
                                                dropped: Gauss–Newton, exact when r is affine)

The residuals, with Chapter 4's task errors where they are the same thing:

- :class:`StateCost`            r = x ⊖ x*                     (posture and velocity regularisation)
- :class:`ControlCost`          r = u − u*                     (effort)
- :class:`FramePlacementCost`   r = log₆(M*⁻¹ M_f(q))           (§4.1's pose error, LOCAL axes)
- :class:`FrameTranslationCost` r = p_f(q) − p*                 (world axes)
- :class:`FrameVelocityCost`    r = ᶠν_f(q, v) − ν*             (the frame's twist, LOCAL axes)
- :class:`CoMPositionCost`      r = c(q) − c*                   (§5's centre of mass)
- :class:`JointLimitCost`       r = min(q − q⁻, 0) + max(q − q⁺, 0) on the limited joints, and the same on
                                |v| ≤ v_max: zero inside the limits, a quadratic barrier outside
- :class:`ControlLimitCost`     the same barrier on u ∈ [u⁻, u⁺]
- :class:`CollisionCost`        r = max(d_safe − d(q), 0): the distance d of a pair of the robot's geometries
                                (Chapter 7, Coal), ∂d/∂q = n̂ᵀ (J_B(p_B) − J_A(p_A)) at the witness points
- :class:`PeriodicStateCost`    r = (sin q, 1 − cos q, v): an angle cost without the 2π jump (Crocoddyl's
                                double-pendulum cost)

Each cost reads the kinematics its knot computed once for all its costs (``needs``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from robokit._conventions import Kinematics
from robokit._validate import _as_float_array, box_bounds, flag, integer, scalar, se3, vector
from robokit._validate import robot as check_robot
from robokit.control.state import MultibodyState, State
from robokit.errors import GeometryNotFound, InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "COSTS",
    "CoMPositionCost",
    "CollisionCost",
    "ControlCost",
    "ControlLimitCost",
    "Cost",
    "FramePlacementCost",
    "FrameTranslationCost",
    "FrameVelocityCost",
    "JointLimitCost",
    "Kinematics",
    "PeriodicStateCost",
    "StateCost",
]

_LOCAL, _WORLD = pin.ReferenceFrame.LOCAL, pin.ReferenceFrame.WORLD


def _activation(weights: Any, size: int, name: str) -> np.ndarray | None:
    """Per-row weights a ≥ 0 ``(size,)``; None for all ones."""
    if weights is None:
        return None
    a = vector(_as_float_array(weights, name), size, name)
    if np.any(a < 0.0):
        raise InvalidArgument(f"{name}: expected weights ≥ 0, received {a.tolist()}")
    a = a.copy()
    a.flags.writeable = False
    return None if np.all(a == 1.0) else a


class Cost:
    """ℓ(x, u) = ½ w Σᵢ aᵢ rᵢ(x, u)². Subclasses set ``nr`` and implement :meth:`residual` and
    :meth:`jacobian`.

    ``block`` says which variables r depends on: ``"x"`` (the whole tangent of x), ``"q"`` (its first nv
    coordinates only), ``"v"`` (its last nv), or ``"u"``; the knot adds w RᵀAr and w RᵀAR there only.
    ``needs`` lists the kinematics the knot computes before: ``"placements"`` (oMi, oMf on demand),
    ``"jacobians"`` (joint Jacobians, with the derivatives), ``"velocities"``, ``"com"``.
    """

    nr: int
    block: str = "x"
    needs: frozenset[str] = frozenset()
    #: the robot whose kinematics the cost reads (None: a cost on x or u only)
    robot: Robot | None = None

    def __init__(self, weight: float, weights: Any, nr: int, name: str) -> None:
        self.nr = nr
        self.weight = scalar(weight, f"{name}: weight", nonnegative=True)
        self.weights = _activation(weights, nr, f"{name}: weights")
        self._aw: np.ndarray | float = self.weight if self.weights is None else self.weight * self.weights

    # residual and its Jacobian, given the knot's kinematics (model, data at q, v)
    def residual(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        raise NotImplementedError

    def jacobian(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None, r: np.ndarray) -> np.ndarray:
        """∂r/∂(the ``block``), nr × (its size)."""
        raise NotImplementedError

    def value_of(self, r: np.ndarray) -> float:
        """½ w Σ aᵢ rᵢ²."""
        return 0.5 * float(np.dot(self._aw * r, r))

    def add_derivatives(
        self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None, g: np.ndarray, H: np.ndarray
    ) -> float:
        """Add w RᵀAr to ``g`` and w RᵀAR to ``H`` (the slices of the block) and return ℓ."""
        r = self.residual(kin, x, u)
        R = self.jacobian(kin, x, u, r)
        awr = self._aw * r
        g += R.T @ awr
        H += R.T @ (R * self._aw[:, None] if isinstance(self._aw, np.ndarray) else self._aw * R)
        return 0.5 * float(np.dot(awr, r))

    def describe(self) -> dict[str, Any]:
        """The cost as data (the Crocoddyl runner's format, SPEC of ``robokit bench control``)."""
        raise NotImplementedError(f"{type(self).__name__} has no description as data")

    def _common(self, kind: str) -> dict[str, Any]:
        return {
            "type": kind,
            "weight": self.weight,
            "weights": None if self.weights is None else self.weights.tolist(),
        }


def _state(state: Any, name: str) -> State:
    if not isinstance(state, State):
        raise InvalidArgument(
            f"{name}: expected a robokit.control state (MultibodyState(robot), VectorState(n), or "
            f"dynamics.state), received {type(state).__name__}"
        )
    return state


class StateCost(Cost):
    """r = x ⊖ x* ``(ndx,)``: the state's distance to ``reference`` (default: the state space's zero), in the
    tangent at x* (Crocoddyl's ``ResidualModelState``); R = ∂(x ⊖ x*)/∂x."""

    def __init__(
        self, state: State, reference: Any = None, *, weights: Any = None, weight: float = 1.0
    ) -> None:
        self.state = _state(state, "StateCost: state")
        super().__init__(weight, weights, self.state.ndx, "StateCost")
        self.reference = (
            self.state.zero() if reference is None else self.state.check(reference, "StateCost: reference")
        )
        self.reference.flags.writeable = False

    def residual(self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        return self.state.diff(self.reference, x)

    def jacobian(
        self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None, r: np.ndarray
    ) -> np.ndarray:
        if self.state.euclidean:
            return np.eye(self.nr)
        return self.state.jdiff(self.reference, x)[1]

    def describe(self) -> dict[str, Any]:
        return {**self._common("state"), "reference": self.reference.tolist()}


class ControlCost(Cost):
    """r = u − u* ``(nu,)`` (default u* = 0): the control effort."""

    block = "u"

    def __init__(self, nu: int, reference: Any = None, *, weights: Any = None, weight: float = 1.0) -> None:
        nu = integer(nu, "ControlCost: nu", minimum=1)
        super().__init__(weight, weights, nu, "ControlCost")
        self.reference = (
            np.zeros(nu) if reference is None else vector(reference, nu, "ControlCost: reference").copy()
        )
        self.reference.flags.writeable = False
        self._eye = np.eye(nu)

    def residual(self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        assert u is not None
        return u - self.reference

    def jacobian(
        self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None, r: np.ndarray
    ) -> np.ndarray:
        return self._eye

    def describe(self) -> dict[str, Any]:
        return {**self._common("control"), "reference": self.reference.tolist()}


class _FrameCost(Cost):
    block = "q"
    needs = frozenset({"placements", "jacobians"})

    def __init__(self, robot: Robot, frame: Any, weight: float, weights: Any, nr: int, name: str) -> None:
        self.robot = check_robot(robot)
        self.frame_id = robot.frame_id(frame)
        self.frame = robot.model.frames[self.frame_id].name
        super().__init__(weight, weights, nr, name)

    def _placement(self, kin: Kinematics) -> pin.SE3:
        return pin.updateFramePlacement(kin.model, kin.data, self.frame_id)

    def _jacobian(self, kin: Kinematics) -> np.ndarray:
        return pin.getFrameJacobian(kin.model, kin.data, self.frame_id, _LOCAL)


class FramePlacementCost(_FrameCost):
    """r = log₆(M*⁻¹ M_f(q)) ``(6,)`` [m; rad], LOCAL axes (§4.1; Crocoddyl's ``ResidualModelFramePlacement``);
    R = Jlog₆(M*⁻¹M_f) ᶠJ_f(q)."""

    def __init__(
        self, robot: Robot, frame: Any, placement: Any, *, weights: Any = None, weight: float = 1.0
    ) -> None:
        super().__init__(robot, frame, weight, weights, 6, "FramePlacementCost")
        self.placement = pin.SE3(se3(placement, "FramePlacementCost: placement"))
        self._inverse = self.placement.inverse()

    def residual(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        return pin.log6(self._inverse * self._placement(kin)).vector

    def jacobian(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None, r: np.ndarray) -> np.ndarray:
        E = self._inverse * kin.data.oMf[self.frame_id]
        return pin.Jlog6(E) @ self._jacobian(kin)

    def describe(self) -> dict[str, Any]:
        return {
            **self._common("frame_placement"),
            "frame": self.frame,
            "placement": self.placement.homogeneous.tolist(),
        }


class FrameTranslationCost(_FrameCost):
    """r = p_f(q) − p* ``(3,)`` [m] in world axes; R = R_f ᶠJ_f,lin (the LOCAL_WORLD_ALIGNED linear rows)."""

    def __init__(
        self, robot: Robot, frame: Any, position: Any, *, weights: Any = None, weight: float = 1.0
    ) -> None:
        super().__init__(robot, frame, weight, weights, 3, "FrameTranslationCost")
        self.position = vector(position, 3, "FrameTranslationCost: position").copy()
        self.position.flags.writeable = False

    def residual(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        return self._placement(kin).translation - self.position

    def jacobian(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None, r: np.ndarray) -> np.ndarray:
        return kin.data.oMf[self.frame_id].rotation @ self._jacobian(kin)[:3]

    def describe(self) -> dict[str, Any]:
        return {**self._common("frame_translation"), "frame": self.frame, "position": self.position.tolist()}


class FrameVelocityCost(_FrameCost):
    """r = ᶠν_f(q, v) − ν* ``(6,)`` [m/s; rad/s]: the frame's twist in its LOCAL axes; R = [∂ν/∂q, ∂ν/∂v]
    (``pin.getFrameVelocityDerivatives``)."""

    block = "x"  # ν depends on q and v
    needs = frozenset({"placements", "velocities"})

    def __init__(
        self, robot: Robot, frame: Any, velocity: Any = None, *, weights: Any = None, weight: float = 1.0
    ) -> None:
        super().__init__(robot, frame, weight, weights, 6, "FrameVelocityCost")
        self.velocity = (
            np.zeros(6) if velocity is None else vector(velocity, 6, "FrameVelocityCost: velocity").copy()
        )
        self.velocity.flags.writeable = False

    def residual(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        return pin.getFrameVelocity(kin.model, kin.data, self.frame_id, _LOCAL).vector - self.velocity

    def jacobian(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None, r: np.ndarray) -> np.ndarray:
        dv_dq, dv_dv = pin.getFrameVelocityDerivatives(kin.model, kin.data, self.frame_id, _LOCAL)
        return np.hstack([dv_dq, dv_dv])

    def describe(self) -> dict[str, Any]:
        return {**self._common("frame_velocity"), "frame": self.frame, "velocity": self.velocity.tolist()}


class CoMPositionCost(Cost):
    """r = c(q) − c* ``(3,)`` [m]: the centre of mass (§5); R = J_c(q) (``pin.jacobianCenterOfMass``)."""

    block = "q"
    needs = frozenset({"com"})

    def __init__(self, robot: Robot, position: Any, *, weights: Any = None, weight: float = 1.0) -> None:
        self.robot = check_robot(robot)
        super().__init__(weight, weights, 3, "CoMPositionCost")
        self.position = vector(position, 3, "CoMPositionCost: position").copy()
        self.position.flags.writeable = False

    def residual(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        return kin.data.com[0] - self.position

    def jacobian(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None, r: np.ndarray) -> np.ndarray:
        return kin.data.Jcom

    def describe(self) -> dict[str, Any]:
        return {**self._common("com_position"), "position": self.position.tolist()}


def _barrier(z: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """min(z − lower, 0) + max(z − upper, 0): zero inside [lower, upper]."""
    return np.minimum(z - lower, 0.0) + np.maximum(z - upper, 0.0)


class JointLimitCost(Cost):
    """The barrier r = min(q − q⁻, 0) + max(q − q⁺, 0) on the joints with finite limits and one coordinate
    (revolute, prismatic), and, with ``velocity=True``, the same on v ∈ [−v_max, v_max]
    (``model.velocityLimit``); zero inside the limits, so ℓ = ½ w ‖r‖² is a one-sided quadratic penalty.

    Args:
        robot: the robot. lower, upper: q⁻, q⁺ ``(nq,)`` (default: the model's limits; ±inf: no limit).
        velocity: also bound the joint speeds. weight: w ≥ 0.
    """

    block = "x"

    def __init__(
        self,
        robot: Robot,
        *,
        lower: Any = None,
        upper: Any = None,
        velocity: bool = False,
        weight: float = 1.0,
    ) -> None:
        self.robot = check_robot(robot)
        model = robot.model
        lo, hi = box_bounds(
            model.lowerPositionLimit if lower is None else lower,
            model.upperPositionLimit if upper is None else upper,
            model.nq,
            "JointLimitCost",
        )
        rows_q, rows_v = [], []
        for j in model.joints[1:]:
            if j.nq == 1 and j.nv == 1 and (math.isfinite(lo[j.idx_q]) or math.isfinite(hi[j.idx_q])):
                rows_q.append(j.idx_q)
                rows_v.append(j.idx_v)
        self._q_index = np.array(rows_q, dtype=int)
        self._v_of_q = np.array(rows_v, dtype=int)
        self._lo, self._hi = lo[self._q_index], hi[self._q_index]
        self.velocity = flag(velocity, "JointLimitCost: velocity")
        vmax = np.asarray(model.velocityLimit, dtype=float)
        self._v_index = (
            np.flatnonzero(np.isfinite(vmax) & (vmax < 1e300)) if self.velocity else np.zeros(0, int)
        )
        self._vmax = vmax[self._v_index]
        nr = len(self._q_index) + len(self._v_index)
        if nr == 0:
            raise InvalidArgument(f"JointLimitCost: {robot.name!r} has no finite joint limit to bound")
        super().__init__(weight, None, nr, "JointLimitCost")
        self._nq, self._nv = model.nq, model.nv

    def residual(self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        rq = _barrier(x[self._q_index], self._lo, self._hi)
        if not self._v_index.size:
            return rq
        v = x[self._nq + self._v_index]
        return np.concatenate([rq, _barrier(v, -self._vmax, self._vmax)])

    def jacobian(
        self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None, r: np.ndarray
    ) -> np.ndarray:
        R = np.zeros((self.nr, 2 * self._nv))
        n = len(self._q_index)
        active = r != 0.0
        R[np.arange(n)[active[:n]], self._v_of_q[active[:n]]] = 1.0
        rows = np.arange(n, self.nr)[active[n:]]
        R[rows, self._nv + self._v_index[active[n:]]] = 1.0
        return R


class ControlLimitCost(Cost):
    """The barrier r = min(u − u⁻, 0) + max(u − u⁺, 0) ``(nu,)`` (a soft torque limit; box-DDP enforces hard
    ones)."""

    block = "u"

    def __init__(self, nu: int, lower: Any, upper: Any, *, weight: float = 1.0) -> None:
        nu = integer(nu, "ControlLimitCost: nu", minimum=1)
        self.lower, self.upper = box_bounds(lower, upper, nu, "ControlLimitCost")
        for b in (self.lower, self.upper):
            b.flags.writeable = False
        super().__init__(weight, None, nu, "ControlLimitCost")

    def residual(self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        assert u is not None
        return _barrier(u, self.lower, self.upper)

    def jacobian(
        self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None, r: np.ndarray
    ) -> np.ndarray:
        return np.diag((r != 0.0).astype(float))


class CollisionCost(Cost):
    """r = max(d_safe − d(q), 0) ``(1,)`` [m]: keeps a pair of geometries of ``robot.collision_model`` at least
    ``distance`` apart (Chapter 7: Coal's distance between their shapes at their placements).

    With the witness points p_A, p_B and the unit normal n̂ from A to B (d = n̂ᵀ(p_B − p_A)), ∂d/∂q =
    n̂ᵀ(J_B(p_B) − J_A(p_A)) where J(p) = J_lin − [p]× J_ang is the world-frame Jacobian of the point p fixed to
    the body (zero for the world). Exact for convex shapes away from contact; meshes are measured by their
    convex hulls (``convex=True``, the default: GJK's witness points and a distance ≤ the mesh's, so the
    margin is kept conservatively, at ~1 µs a query), or as meshes (``convex=False``: Coal's BVH distance,
    ~50× slower).

    Args:
        robot: the robot (geometries of its collision model, obstacles included).
        pair: (name or index of geometry A, name or index of geometry B).
        distance: d_safe [m] ≥ 0. weight: w ≥ 0. convex: measure meshes by their convex hulls.
    """

    block = "q"
    needs = frozenset({"placements", "jacobians"})

    def __init__(
        self,
        robot: Robot,
        pair: Sequence[Any],
        *,
        distance: float = 0.05,
        weight: float = 1.0,
        convex: bool = True,
    ) -> None:
        self.robot = check_robot(robot)
        gm = robot.collision_model
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise InvalidArgument(
                f"CollisionCost: pair: expected (geometry A, geometry B), received {pair!r}"
            )
        self.geometry_ids = tuple(self._geometry(gm, g) for g in pair)
        if self.geometry_ids[0] == self.geometry_ids[1]:
            raise InvalidArgument(f"CollisionCost: pair: the same geometry twice ({pair!r})")
        self.geometries = tuple(gm.geometryObjects[i].name for i in self.geometry_ids)
        self.distance = scalar(distance, "CollisionCost: distance", nonnegative=True)
        super().__init__(weight, None, 1, "CollisionCost")
        self._objects = [gm.geometryObjects[i] for i in self.geometry_ids]
        self.convex = flag(convex, "CollisionCost: convex")
        self._shapes = [self._shape(o.geometry) for o in self._objects]
        self._request = coal.DistanceRequest()  # Coal 3 always computes the nearest points
        self._result = coal.DistanceResult()
        self._witness: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None

    def _shape(self, geometry: Any) -> Any:
        """The shape Coal measures: a mesh's convex hull when ``convex`` (a flat mesh stays a mesh)."""
        if not self.convex or not isinstance(geometry, coal.BVHModelBase):
            return geometry
        from robokit.collision.shapes import convex_hull_of

        try:
            return convex_hull_of(geometry)
        except InvalidArgument:
            return geometry

    @staticmethod
    def _geometry(gm: pin.GeometryModel, g: Any) -> int:
        names = [o.name for o in gm.geometryObjects]
        if isinstance(g, (int, np.integer)) and not isinstance(g, bool):
            if 0 <= int(g) < len(names):
                return int(g)
        elif isinstance(g, str) and gm.existGeometryName(g):
            return int(gm.getGeometryId(g))
        raise GeometryNotFound(str(g), names)

    def _distance(self, kin: Kinematics) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        data = kin.data
        placements = [data.oMi[o.parentJoint] * o.placement for o in self._objects]
        self._result.clear()
        d = coal.distance(
            self._shapes[0],
            coal.Transform3s(placements[0].rotation, placements[0].translation),
            self._shapes[1],
            coal.Transform3s(placements[1].rotation, placements[1].translation),
            self._request,
            self._result,
        )
        pa, pb = np.array(self._result.getNearestPoint1()), np.array(self._result.getNearestPoint2())
        n = np.array(self._result.normal)
        return float(d), pa, pb, n

    def residual(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        self._witness = self._distance(kin)
        return np.array([max(self.distance - self._witness[0], 0.0)])

    def jacobian(self, kin: Kinematics, x: np.ndarray, u: np.ndarray | None, r: np.ndarray) -> np.ndarray:
        R = np.zeros((1, kin.nv))
        if r[0] == 0.0 or self._witness is None:
            return R
        _, pa, pb, n = self._witness
        dd = np.zeros(kin.nv)
        for sign, obj, p in ((-1.0, self._objects[0], pa), (1.0, self._objects[1], pb)):
            if obj.parentJoint == 0:
                continue
            J = pin.getJointJacobian(kin.model, kin.data, obj.parentJoint, _WORLD)
            Jp = J[:3] - pin.skew(p) @ J[3:]
            dd += sign * (n @ Jp)
        R[0] = -dd
        return R


class PeriodicStateCost(Cost):
    """r = (sin q, 1 − cos q, v) ``(3nv,)``: zero at q = 0 (mod 2π) and v = 0, without the jump of an angle
    difference at ±π (the upright pendulum's cost). Robots whose joints all have one coordinate (nq = nv:
    the revolute joints it is meant for, or prismatic ones)."""

    def __init__(self, state: State, *, weights: Any = None, weight: float = 1.0) -> None:
        self.state = _state(state, "PeriodicStateCost: state")
        if not isinstance(state, MultibodyState) or state.nq != state.nv:
            raise InvalidArgument(
                "PeriodicStateCost: expected the state of a robot whose joints all have one coordinate (nq = nv)"
            )
        self._nv = state.nv
        super().__init__(weight, weights, 3 * state.nv, "PeriodicStateCost")

    def residual(self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        q, v = x[: self._nv], x[self._nv :]
        return np.concatenate([np.sin(q), 1.0 - np.cos(q), v])

    def jacobian(
        self, kin: Kinematics | None, x: np.ndarray, u: np.ndarray | None, r: np.ndarray
    ) -> np.ndarray:
        n = self._nv
        q = x[:n]
        R = np.zeros((3 * n, 2 * n))
        R[np.arange(n), np.arange(n)] = np.cos(q)
        R[n + np.arange(n), np.arange(n)] = np.sin(q)
        R[2 * n + np.arange(n), n + np.arange(n)] = 1.0
        return R

    def describe(self) -> dict[str, Any]:
        return self._common("periodic_state")


#: The cost classes.
COSTS = (
    StateCost,
    ControlCost,
    FramePlacementCost,
    FrameTranslationCost,
    FrameVelocityCost,
    CoMPositionCost,
    JointLimitCost,
    ControlLimitCost,
    CollisionCost,
    PeriodicStateCost,
)
