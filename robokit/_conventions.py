"""Conventions and checks that the fast path and the textbook path share (one definition each).

``robokit.textbook`` imports nothing private from the fast modules (``robokit.spatial``, ``robokit.kinematics``,
``robokit.dynamics``, …): what both layers need beyond :mod:`robokit._validate` lives here, in plain numpy
(Pinocchio only for its joint models and ``ReferenceFrame`` enum), and both layers import it.

- Chapter 2: the tolerances, angles (named ``angle`` by default), unit axes and quaternions, rotation vectors,
  the canonical quaternion sign and the (−π, π] range of the Euler angles (:func:`half_open_angle`).
- Chapter 3: the reference frames of a Jacobian or a force (:data:`REFERENCE_FRAMES`, :func:`reference_frame`),
  and a joint and its own configuration qᵢ (:func:`joint_model`, :func:`joint_configuration`: the unit blocks
  of quaternion and unit-complex joints, :data:`UNIT_BLOCKS`).
- Chapter 8: the solvers' options (:class:`SolverOptions`), the kinematics a knot computes for its costs
  (:class:`Kinematics`) and the default guess (:func:`quasi_static`).
- Chapter 5 (§5.2–5.6): what a contact is (:class:`Contact`), the frame its force λ is expressed in
  (:func:`contact_rotation`: the normal is the z axis, λ = [λ_t1, λ_t2, λ_n] for a point contact) and the
  number of rows it adds (:data:`CONTACT_SIZES`).

The array checks themselves (shapes, finiteness, SO(3)/SE(3) membership, numbers, point sets) are those of
:mod:`robokit._validate`.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass, field, replace
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.errors import InvalidArgument, InvalidConfiguration, UnsupportedJoint

if TYPE_CHECKING:
    from robokit.robot import Robot

#: Tolerance on |‖q‖ − 1| (quaternions) and |‖k‖ − 1| (rotation axes) without ``normalize=True``.
UNIT_TOLERANCE = 1e-6
#: Below this value of cos β = √(r11² + r21²) the Euler angles are at gimbal lock (§2.3.1): a rounding-level
#: threshold, since the convention γ = 0 can only reproduce R to about cos β.
GIMBAL_LOCK_TOLERANCE = 1e-14
#: Largest accepted rotation angle ‖w‖ [rad] of a rotation vector: beyond it the angle modulo 2π has lost
#: its significant digits (and ‖w‖² overflows past 1e154).
MAX_ROTATION_ANGLE = 1e8
#: Tolerance on ‖W + Wᵀ‖_F / max(1, ‖W‖_F) for a matrix to be accepted as skew-symmetric.
SKEW_TOLERANCE = 1e-9
#: Axis returned for the identity rotation, whose axis is undefined (angle 0).
DEFAULT_AXIS = (1.0, 0.0, 0.0)
#: The rows of a frame Jacobian J = [linear; angular] (§3.2.2) that each ``part`` of ``manipulability`` keeps
#: [Yoshikawa 1985] (both layers).
MANIPULABILITY_PARTS: dict[str, slice] = {
    "translation": slice(0, 3),
    "rotation": slice(3, 6),
    "full": slice(0, 6),
}


class AxisAngle(NamedTuple):
    """A rotation as a unit axis ``k`` (3,) and an angle θ [rad] in [0, π] (§2.3.2)."""

    axis: np.ndarray
    angle: float


def scalar(x: Any, name: str = "angle") -> float:
    """``x`` as a finite Python float (:func:`robokit._validate.scalar`, named ``angle`` by default): a 0-d
    array is accepted, another shape raises DimensionError; a bool or a string raises InvalidArgument."""
    return _validate.scalar(x, name)


def unit_vector(x: Any, size: int, name: str, normalize: bool) -> np.ndarray:
    """``x`` as a finite vector of norm 1; rescaled when ``normalize`` is true, otherwise checked.

    Raises :class:`InvalidConfiguration` if |‖x‖ − 1| > :data:`UNIT_TOLERANCE` (and ``normalize`` is false) or
    if ‖x‖ = 0. A vector within the tolerance is rescaled anyway, so that the result is exactly unit.
    """
    arr = _validate.vector(x, size, name)
    scale = float(np.max(np.abs(arr)))  # scale first: ‖x‖² overflows past 1e154 and underflows below 1e-154
    if scale == 0.0:
        raise InvalidConfiguration(f"{name}: expected a unit vector, received the zero vector (no direction)")
    scaled = arr / scale
    r = math.sqrt(float(scaled @ scaled))  # in [1, √size]
    norm = scale * r  # may round to inf for huge inputs: only used in the message below
    if not normalize and abs(norm - 1.0) > UNIT_TOLERANCE:
        raise InvalidConfiguration(
            f"{name}: expected a unit vector, received norm {norm:.9g} (tolerance {UNIT_TOLERANCE:g}); "
            "pass normalize=True to rescale it"
        )
    return scaled / r


def rotation_vector(x: Any, size: int, name: str) -> np.ndarray:
    """``x`` as a finite vector (3,) — or twist (6,), whose last three entries are the rotation — whose angle
    ‖w‖ is at most :data:`MAX_ROTATION_ANGLE`; raises :class:`InvalidConfiguration` beyond."""
    arr = _validate.vector(x, size, name)
    largest = max(map(abs, arr[size - 3 :].tolist()))  # plain floats: a numpy reduction costs µs here
    if largest > MAX_ROTATION_ANGLE:
        raise InvalidConfiguration(
            f"{name}: rotation angle too large (max |w_i| = {largest:.3g} rad > {MAX_ROTATION_ANGLE:g} rad): "
            "reduce it modulo 2π first"
        )
    return arr


#: ``M`` as a checked 4×4 homogeneous matrix (the one SE(3) check lives in :mod:`robokit._validate`).
pose_matrix = _validate.homogeneous_matrix


def skew_defect(W: np.ndarray) -> float:
    """‖W + Wᵀ‖_F / max(1, ‖W‖_F): zero exactly for the matrices of so(3) (§2.4)."""
    return float(np.linalg.norm(W + W.T)) / max(1.0, float(np.linalg.norm(W)))


def canonical_quaternion(q: np.ndarray) -> np.ndarray:
    """The representative of ±q (x, y, z, w) with w > 0; if w = 0, the first non-zero of x, y, z is positive.

    ``q`` and ``-q`` give the same rotation (the double cover of SO(3) by the unit quaternions, §2.3.2); this
    picks one of the two. Modifies and returns ``q``.
    """
    w = q[3]
    if w < 0.0 or (
        w == 0.0 and (q[0] < 0.0 or (q[0] == 0.0 and (q[1] < 0.0 or (q[1] == 0.0 and q[2] < 0.0))))
    ):
        np.negative(q, out=q)
    return q


def half_open_angle(angle: float) -> float:
    """An angle [rad] from ``atan2`` (in [−π, π]) in the half-open range (−π, π] that the Euler angles promise.

    ``atan2(y, x)`` returns −π when x < 0 and y is −0.0, or a negative y too small to move the result off −π
    (y = −1e-16); −π and π name the same rotation, and the range keeps π.
    """
    return math.pi if angle <= -math.pi else angle


# -- Chapter 3: reference frames, joints ---------------------------------------------------------------------

#: Reference frames accepted by the Jacobians, frame velocities and external forces of both layers.
REFERENCE_FRAMES: dict[str, pin.ReferenceFrame] = {
    "local": pin.LOCAL,
    "world": pin.WORLD,
    "local_world_aligned": pin.LOCAL_WORLD_ALIGNED,
}


def reference_frame(reference: str | pin.ReferenceFrame) -> pin.ReferenceFrame:
    """``reference`` as a ``pin.ReferenceFrame``; raises :class:`InvalidArgument` listing the choices."""
    try:
        return REFERENCE_FRAMES[reference]
    except (KeyError, TypeError):
        pass
    if type(reference) is pin.ReferenceFrame:
        return reference
    raise InvalidArgument(
        f"reference: expected one of {', '.join(map(repr, REFERENCE_FRAMES))} (or a pin.ReferenceFrame), "
        f"received {reference!r}"
    )


#: Coordinates of qᵢ that must form a unit vector, per joint type: (start, stop) slices of qᵢ.
#: Quaternions are stored (x, y, z, w), unit complex numbers (cos θ, sin θ).
UNIT_BLOCKS: dict[str, tuple[tuple[int, int], ...]] = {
    "JointModelFreeFlyer": ((3, 7),),
    "JointModelSpherical": ((0, 4),),
    "JointModelPlanar": ((2, 4),),
    "JointModelRUBX": ((0, 2),),
    "JointModelRUBY": ((0, 2),),
    "JointModelRUBZ": ((0, 2),),
    "JointModelRevoluteUnboundedUnaligned": ((0, 2),),
}


def joint_model(robot: Robot, joint: str | int) -> tuple[int, pin.JointModel]:
    """Index and ``pin.JointModel`` of ``joint`` (name or index); joint 0, the universe, is refused."""
    jid = robot.joint_id(joint)
    if jid == 0:
        raise InvalidArgument(
            "joint 0 is the universe (the fixed world): it has no Kᵢ nor Sᵢ; valid: 1 … "
            f"{robot.model.njoints - 1} or a joint name"
        )
    return jid, robot.model.joints[jid]


def _unit_blocks(jm: pin.JointModel) -> list[tuple[int, int]]:
    kind = jm.shortname()
    if kind == "JointModelComposite":
        blocks, offset = [], 0
        for sub in jm.extract().joints:
            blocks += [(offset + a, offset + b) for a, b in _unit_blocks(sub)]
            offset += sub.nq
        return blocks
    return list(UNIT_BLOCKS.get(kind, ()))


def joint_configuration(jm: pin.JointModel, q_joint: Any, name: str = "q_joint") -> np.ndarray:
    """``q_joint`` checked as a configuration of the joint ``jm``: shape ``(nqᵢ,)``, finite, unit blocks.

    Raises:
        DimensionError, NonFiniteInput: wrong shape, NaN or inf. InvalidArgument: not real numbers.
        InvalidConfiguration: a quaternion or (cos, sin) pair whose norm is not 1.
        UnsupportedJoint: a mimic joint (its motion is read from the q of the joint it mimics).
    """
    if jm.shortname() == "JointModelMimic":
        raise UnsupportedJoint(
            "mimic joints have no coordinates of their own (nqᵢ = 0): their Kᵢ depends on "
            "the mimicked joint; evaluate that joint instead"
        )
    qj = _validate.vector(q_joint, jm.nq, name)
    for a, b in _unit_blocks(jm):
        norm = math.sqrt(float(qj[a:b] @ qj[a:b]))
        if abs(norm - 1.0) > _validate.NORMALIZATION_TOLERANCE:
            what = "quaternion (x, y, z, w)" if b - a == 4 else "unit complex (cos θ, sin θ)"
            raise InvalidConfiguration(
                f"{name}[{a}:{b}] of {jm.shortname()} is a {what} of norm {norm:.12g}, expected 1 "
                f"(tolerance {_validate.NORMALIZATION_TOLERANCE:g}); normalise it first"
            )
    return qj


# -- Chapter 5: contacts ------------------------------------------------------------------------------------

#: Rows of J_c (entries of λ) per contact kind: a point contact constrains the 3 coordinates of a point, a
#: frame contact (a 6-D weld) the 6 of a frame.
CONTACT_SIZES: dict[str, int] = {"point": 3, "frame": 6}


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b along the last axis, broadcast (five array operations: ``np.cross`` spends ~10× longer on its axis
    bookkeeping for the few-row arrays of a contact step)."""
    return a[..., _NEXT] * b[..., _NEXT2] - a[..., _NEXT2] * b[..., _NEXT]


_NEXT, _NEXT2 = np.array([1, 2, 0]), np.array([2, 0, 1])


def contact_rotations(normals: np.ndarray) -> np.ndarray:
    """R_c = [t₁ t₂ n] ∈ SO(3) ``(K, 3, 3)`` for K unit normals ``(K, 3)`` (world): the axes of point contacts'
    frames, z = the normal.

    t₁ is the world axis least aligned with n, made orthogonal to it (Gram-Schmidt), t₂ = n × t₁: a fixed rule,
    so that both layers, the solvers, the simulator and the viewer express the same λ = [λ_t1, λ_t2, λ_n] in the
    same axes.
    """
    N = np.asarray(normals, dtype=float)
    rows = np.arange(len(N))
    axis = np.abs(N).argmin(axis=1)
    t1 = N * (-N[rows, axis])[:, None]
    t1[rows, axis] += 1.0
    t1 /= np.sqrt((t1 * t1).sum(axis=1))[:, None]
    return np.stack([t1, cross_rows(N, t1), N], axis=2)


def contact_rotation(normal: np.ndarray) -> np.ndarray:
    """R_c ``(3, 3)`` of one unit normal ``(3,)``: :func:`contact_rotations`' rule."""
    return contact_rotations(np.asarray(normal, dtype=float)[None])[0]


def _frame_reference(x: Any, name: str) -> str | int:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (str, int, np.integer)):
        raise InvalidArgument(f"{name}: expected a frame name or index, received {x!r}")
    return x if isinstance(x, str) else int(x)


@dataclass(frozen=True, eq=False)
class Contact:
    """One contact of the robot with the world or with another of its bodies (§5.2: a block of J_c and of λ_c).

    The contact frame C sits on the robot frame ``frame`` at ``placement`` (in that frame's axes). Its force
    λ is what the other side applies to the robot at C, expressed in the contact frame:

    - ``kind="point"`` (3 rows): a point contact, λ = [λ_t1, λ_t2, λ_n] [N] in the axes R_c =
      :func:`contact_rotation` (``normal``), whose z axis is the world-frame ``normal`` pointing from the other
      side into the robot (λ_n > 0 pushes the robot away). Unilateral models (§5.5) read Coulomb's ``mu``;
      bilateral ones (§5.4) hold the point fixed in all three directions.
    - ``kind="frame"`` (6 rows): a weld of the frame C, λ = [f; τ] [N; N·m] in C's own (LOCAL) axes, as
      Pinocchio's 6-D contacts; always bilateral (``mu`` must be None).

    The other side is the fixed world (``other=None``) or the frame ``other`` of the same robot (body–body
    contacts: λ acts on ``frame`` and −λ on ``other``). ``anchor`` is where the other side holds the contact
    (for Baumgarte's position error): a placement in the world (``other=None``) or in ``other``'s frame;
    None means "where C is at the state of the solve" (no position error). ``penetration`` [m] is the depth of
    overlap along the normal that detection measured (> 0: overlapping; ≤ 0: apart, within the margin).

    Contacts compare by identity (they hold arrays and placements); two contacts are the same contact when
    they are the same object.

    Raises:
        InvalidArgument: a bad frame reference or kind, μ < 0, a friction coefficient on a frame contact.
        InvalidConfiguration: a zero normal. DimensionError, NonFiniteInput, NotARotation: bad arrays.
    """

    frame: str | int
    placement: pin.SE3 = field(default_factory=pin.SE3.Identity)
    _: KW_ONLY
    kind: str = "point"
    mu: float | None = None
    normal: Any = (0.0, 0.0, 1.0)
    other: str | int | None = None
    anchor: pin.SE3 | None = None
    penetration: float = 0.0
    name: str = ""
    _rotation: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "frame", _frame_reference(self.frame, "Contact.frame"))
        set_(self, "placement", pin.SE3(_validate.se3(self.placement, "Contact.placement")))
        set_(self, "kind", _validate.choice(self.kind, tuple(CONTACT_SIZES), "Contact.kind"))
        if self.mu is not None:
            if self.kind == "frame":
                raise InvalidArgument(
                    "Contact.mu: a frame contact is a bilateral weld (§5.4) and has no friction coefficient; "
                    "use kind='point' contacts for Coulomb friction"
                )
            set_(self, "mu", _validate.scalar(self.mu, "Contact.mu", nonnegative=True))
        n = unit_vector(self.normal, 3, "Contact.normal", normalize=True)
        n.setflags(write=False)
        set_(self, "normal", n)
        R = contact_rotation(n)
        R.setflags(write=False)
        set_(self, "_rotation", R)
        if self.other is not None:
            set_(self, "other", _frame_reference(self.other, "Contact.other"))
        if self.anchor is not None:
            set_(self, "anchor", pin.SE3(_validate.se3(self.anchor, "Contact.anchor")))
        set_(self, "penetration", _validate.scalar(self.penetration, "Contact.penetration"))
        if not isinstance(self.name, str):
            raise InvalidArgument(f"Contact.name: expected a string, received {self.name!r}")

    @property
    def size(self) -> int:
        """Rows of J_c and entries of λ: 3 (point) or 6 (frame)."""
        return CONTACT_SIZES[self.kind]

    @property
    def rotation(self) -> np.ndarray:
        """R_c ``(3, 3)``: the world axes of a point contact's λ (:func:`contact_rotation` of the normal; read-only,
        computed once)."""
        return self._rotation

    def with_friction(self, mu: float | None) -> Contact:
        """This contact with Coulomb's μ (a point contact whose ``mu`` is None takes ``mu``)."""
        if self.kind == "frame" or self.mu is not None or mu is None:
            return self
        return replace(self, mu=mu)


def contact_residuals(
    forces: np.ndarray,
    sigma: np.ndarray,
    contacts: tuple[Contact, ...],
    *,
    unilateral: bool,
    dynamics: float = 0.0,
    slip_tolerance: float = 1e-9,
) -> Any:
    """The :class:`robokit.results.ContactResiduals` of forces λ ``(m,)`` and contact rates σ ``(m,)`` (σ = G_c λ
    + a_{c,f} at the acceleration level, σ = J_c v⁺ at the velocity level), with ``dynamics`` the solver's own
    equation-of-motion residual.

    With ``unilateral`` each point contact is one of §5.5.1's NCP blocks (λ ∈ K_μ, σ + μ‖σ_T‖e_n ∈ K_μ*, and the
    two orthogonal; μ from the contact, 0 if None) and each frame contact a bilateral block (σ = 0); otherwise
    every block is bilateral (§5.4). A contact slides when ‖σ_T‖ > ``slip_tolerance``.
    """
    from robokit.results import ContactResiduals

    constraint = complementarity = cone = dissipation = 0.0
    start = 0
    for c in contacts:
        lam, s = forces[start : start + c.size], sigma[start : start + c.size]
        start += c.size
        if not unilateral or c.kind == "frame":
            constraint = max(constraint, float(np.max(np.abs(s))))
            continue
        mu = 0.0 if c.mu is None else c.mu
        lam_t, lam_n = lam[:2], float(lam[2])
        slip = math.hypot(float(s[0]), float(s[1]))
        norm_t = math.hypot(float(lam_t[0]), float(lam_t[1]))
        constraint = max(constraint, -float(s[2]))
        cone = max(cone, norm_t - mu * lam_n, -lam_n)
        complementarity = max(complementarity, abs(float(lam_t @ s[:2]) + lam_n * (float(s[2]) + mu * slip)))
        if slip > slip_tolerance:
            dissipation = max(dissipation, float(np.linalg.norm(lam_t + mu * lam_n * s[:2] / slip)))
    return ContactResiduals(
        float(dynamics), max(constraint, 0.0), complementarity, max(cone, 0.0), dissipation
    )


# --- Chapter 8: the options of the optimal control solvers, the kinematics their costs read, the default guess


@dataclass(frozen=True)
class SolverOptions:
    """Options of :func:`robokit.control.solve` (every solver reads the same ones).

    Attributes:
        max_iterations: iterations at most (≥ 0; 0 evaluates the guess only).
        tolerance: stop when the trajectory is feasible and the predicted change of a full step |ΔJ(1)| is below it.
        regularization: the initial μ added to Q_uu (Levenberg–Marquardt); min_regularization,
            max_regularization its range (above the maximum the solve stops, not converged);
            regularization_factor: its growth/shrink factor (> 1).
        line_search: the step lengths α tried, in order (each in (0, 1]).
        accept: a step is taken when the cost drops by ≥ accept × the predicted drop (0 < accept < 1).
        small_step: an accepted step α ≤ small_step also grows μ (a step that small means the quadratic model is
            poor far from here: a larger μ shortens and turns the next direction towards the gradient).
        time_limit: wall-clock budget [s] (None: none); the solve stops after the iteration that exceeds it.
        threads: threads of the compiled core's derivatives (None: ``robokit.control._compiled.THREADS``, from
            ``ROBOKIT_CONTROL_THREADS`` or the CPUs, at most 4); the result does not depend on it, and the
            Python loop runs on one.
    """

    max_iterations: int = 200
    tolerance: float = 1e-9
    regularization: float = 1e-9
    min_regularization: float = 1e-9
    max_regularization: float = 1e9
    regularization_factor: float = 10.0
    line_search: tuple[float, ...] = tuple(0.5**i for i in range(10))
    accept: float = 0.1
    small_step: float = 0.01
    time_limit: float | None = None
    threads: int | None = None

    def __post_init__(self) -> None:
        _validate.integer(self.max_iterations, "SolverOptions.max_iterations", minimum=0)
        _validate.scalar(self.tolerance, "SolverOptions.tolerance", positive=True)
        lo = _validate.scalar(self.min_regularization, "SolverOptions.min_regularization", nonnegative=True)
        hi = _validate.scalar(self.max_regularization, "SolverOptions.max_regularization", positive=True)
        mu = _validate.scalar(self.regularization, "SolverOptions.regularization", nonnegative=True)
        if not lo <= mu <= hi:
            raise InvalidArgument(
                f"SolverOptions: expected min_regularization ≤ regularization ≤ max_regularization, received "
                f"{lo:g}, {mu:g}, {hi:g}"
            )
        if not _validate.scalar(self.regularization_factor, "SolverOptions.regularization_factor") > 1.0:
            raise InvalidArgument(
                f"SolverOptions.regularization_factor: expected > 1, received {self.regularization_factor}"
            )
        alphas = tuple(self.line_search)
        if not alphas or any(
            not 0.0 < _validate.scalar(a, "SolverOptions.line_search[i]") <= 1.0 for a in alphas
        ):
            raise InvalidArgument(
                f"SolverOptions.line_search: expected steps in (0, 1], received {self.line_search!r}"
            )
        object.__setattr__(self, "line_search", tuple(float(a) for a in alphas))
        if not 0.0 < _validate.scalar(self.accept, "SolverOptions.accept") < 1.0:
            raise InvalidArgument(f"SolverOptions.accept: expected 0 < accept < 1, received {self.accept}")
        if not 0.0 <= _validate.scalar(self.small_step, "SolverOptions.small_step") < 1.0:
            raise InvalidArgument(
                f"SolverOptions.small_step: expected 0 ≤ small_step < 1, received {self.small_step}"
            )
        if self.time_limit is not None:
            _validate.scalar(self.time_limit, "SolverOptions.time_limit", positive=True)
        if self.threads is not None:
            _validate.integer(self.threads, "SolverOptions.threads", minimum=1)


class Kinematics:
    """The kinematics a knot computes once for its costs: the robot's model, a ``data`` of its own at (q, v)."""

    def __init__(self, robot: Robot) -> None:
        self.robot = _validate.robot(robot)
        self.model = robot.model
        self.data = robot.model.createData()
        self.nq, self.nv = robot.model.nq, robot.model.nv

    def compute(self, x: np.ndarray, needs: frozenset[str], derivatives: bool) -> None:
        model, data = self.model, self.data
        q, v = x[: self.nq], x[self.nq :]
        if "velocities" in needs and derivatives:
            pin.computeForwardKinematicsDerivatives(model, data, q, v, np.zeros(self.nv))
        elif "velocities" in needs:
            pin.forwardKinematics(model, data, q, v)
        elif derivatives and "jacobians" in needs:
            pin.computeJointJacobians(model, data, q)
        else:
            pin.forwardKinematics(model, data, q)
        if "com" in needs:
            if derivatives:
                pin.jacobianCenterOfMass(model, data, q, False)
            else:
                pin.centerOfMass(model, data, q, False)


def quasi_static(problem: Any, x: np.ndarray | None = None) -> np.ndarray:
    """The controls that hold the configuration of x (default x̂_0) of an optimal control problem at rest
    against gravity — the default guess of both layers' solvers (§8): the least-squares u of S u = G(q) (RNEA
    at zero velocity and acceleration; S the actuation matrix, I when every joint is driven) when the first
    knot's dynamics are a robot's, else 0. Under-actuated robots get the closest wrench they can produce (a
    quadrotor's hovering thrusts). Unvalidated: ``robokit.control.quasi_static`` checks its arguments."""
    dyn = problem.running[0].dynamics
    robot = getattr(dyn, "robot", None)
    if robot is None:
        return np.zeros(problem.nu)
    model = robot.model
    q = (problem.x0 if x is None else x)[: model.nq]
    g = pin.rnea(model, model.createData(), q, np.zeros(model.nv), np.zeros(model.nv)).copy()
    S = getattr(dyn, "actuation", None)
    return g if S is None else np.linalg.lstsq(S, g, rcond=None)[0]
