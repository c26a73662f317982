"""Chapter 5 (§5.1–5.2) in plain numpy: Newton–Euler, RNEA, CRBA, ABA, Coriolis, energies, Lagrange.

Same names and signatures as :mod:`robokit.dynamics` for every concept both have — (robot, q, v, a / τ, *,
forces=, reference=) — and the same meaning: external forces are ``forces={frame: force}``, each a
``pin.Force`` or a ``(6,)`` [f; τ] applied at a frame of the model and expressed in ``reference``
(``"local"``, ``"world"``, ``"local_world_aligned"``; see :func:`joint_forces`). :func:`forward_dynamics` is
the articulated body algorithm (ABA, O(n)) as in the fast path; the naive route, CRBA then a dense Cholesky
solve (O(n³)), is :func:`forward_dynamics_naive`. The Lagrange route and the closed-form double pendulum
exist only here. Nothing here calls a Pinocchio algorithm: the ``pin.Model`` is only *read* — each body's
mass mᵢ, centre of mass cᵢ (``inertias[i].lever``, joint frame) and rotational inertia I_cᵢ about it
(``inertias[i].inertia``), the joint placements ⁱ⁻¹Pᵢ, the frames' placements on their joints, the parents
λ(i), the gravity g (``model.gravity``, Pinocchio's default (0, 0, −9.81) m/s²) and the joints' types and
index ranges. The joint models Kᵢ(qᵢ), Sᵢ come from :mod:`robokit.textbook.kinematics`.

The equation of motion is the notes' (5.1.3), M(q) q̈ + C(q, q̇) − F(q) = 0, written with the terms of §5.2:
M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + Σ_k J_kᵀ(q) f_k (the notes' C is the Coriolis vector C(q, q̇) q̇ and
F = τ + Σ Jᵀ f − G). The recursive algorithms are the ones the notes name in §5.2 and cite by their original
papers (``docs/references.md``): RNEA [Luh, Walker, Paul 1980], CRBA [Walker, Orin 1982], ABA
[Featherstone 1983], all three in the spatial-vector form of [Featherstone 2008]; the Coriolis matrix is
that of [Echeandia, Wensing 2021].

Notation (Pinocchio's, Featherstone's algebra written for it):

- motion vectors (twists, accelerations) are ``(6,)`` arrays ν = [v; ω] (linear first), forces are
  f = [f; τ] (force [N] first, then moment [N·m]), both about and along the frame of the body they refer to;
- vᵢ, aᵢ, fᵢ are the velocity, acceleration and force of body i in its own joint frame;
- ⁱX_λ = Ad(ⁱ⁻¹Mᵢ(qᵢ)⁻¹) maps a motion of the parent frame λ = λ(i) into frame i, and ⁱX_λᵀ maps a force of
  frame i back to λ (power f·ν is frame-independent);
- the spatial inertia about the joint origin is Iᵢ = [[m 1, −m [c]ₓ], [m [c]ₓ, I_c − m [c]ₓ[c]ₓ]] (6×6);
- ν× = [[ω]ₓ, [v]ₓ; 0, [ω]ₓ] is the motion cross product and ν×* = −(ν×)ᵀ the force one.

Joints: every joint whose motion subspace Sᵢ is constant in the child frame — revolute (aligned or not,
bounded or continuous), prismatic, helical, spherical, planar, translation, free-flyer — so that the
acceleration bias Ṡᵢ q̇ᵢ vanishes. The joints with a q-dependent Sᵢ (spherical ZYX, universal, ellipsoid,
composite) and mimic joints raise :class:`~robokit.errors.UnsupportedJoint`, except in
:func:`lagrange_equations`, which only needs the Jacobians and accepts every joint whose configuration space
is a vector space (v = q̇) or a circle, and in :func:`potential_energy` / :func:`center_of_mass` (placements
only). Like Pinocchio, the armature Iₐ (``model.armature``, rotor inertias) is added: τ += Iₐ q̈,
M += diag(Iₐ), Dᵢ += Iₐᵢ in the ABA, T += ½ q̇ᵀ diag(Iₐ) q̇.

Cost: every function first reads the model at q (Kᵢ, ⁱX_λ, Iᵢ per joint, a Python loop); RNEA, ABA and the
kinetic energy are then O(n), the CRBA O(n d) (d the depth of the tree), the Coriolis matrix O(n d) blocks,
:func:`forward_dynamics_naive` O(n d) + the O(n³) Cholesky solve.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg import cho_factor, cho_solve

from robokit._conventions import reference_frame
from robokit._validate import configuration, scalar, tangent, vector
from robokit.errors import InvalidArgument, SingularMassMatrix, UnsupportedJoint
from robokit.textbook.kinematics import _joint_kinematics, _placements
from robokit.textbook.spatial import _adjoint, _se3_inverse, _skew

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "DoublePendulum",
    "center_of_mass",
    "coriolis_matrix",
    "double_pendulum_angles",
    "double_pendulum_closed_form",
    "double_pendulum_configuration",
    "double_pendulum_parameters",
    "forward_dynamics",
    "forward_dynamics_naive",
    "gravity",
    "inverse_dynamics",
    "joint_forces",
    "kinetic_energy",
    "lagrange_equations",
    "mass_matrix",
    "mechanical_energy",
    "nonlinear_effects",
    "potential_energy",
    "total_mass",
]

#: Joint types whose Sᵢ is constant in the child frame (Ṡᵢ = 0): the recursive algorithms support them.
CONSTANT_SUBSPACE_JOINTS = frozenset(
    {
        *(f"JointModel{k}" for k in ("RX", "RY", "RZ", "RevoluteUnaligned")),
        *(f"JointModel{k}" for k in ("RUBX", "RUBY", "RUBZ", "RevoluteUnboundedUnaligned")),
        *(f"JointModel{k}" for k in ("PX", "PY", "PZ", "PrismaticUnaligned")),
        *(f"JointModel{k}" for k in ("HX", "HY", "HZ", "HelicalUnaligned")),
        "JointModelSpherical",
        "JointModelPlanar",
        "JointModelTranslation",
        "JointModelFreeFlyer",
    }
)
#: Joints with qᵢ in a vector space and vᵢ = q̇ᵢ: the Euler–Lagrange route applies as printed.
_VECTOR_SPACE_JOINTS = frozenset(
    {
        *(f"JointModel{k}" for k in ("RX", "RY", "RZ", "RevoluteUnaligned")),
        *(f"JointModel{k}" for k in ("PX", "PY", "PZ", "PrismaticUnaligned")),
        *(f"JointModel{k}" for k in ("HX", "HY", "HZ", "HelicalUnaligned")),
        "JointModelTranslation",
        "JointModelSphericalZYX",
        "JointModelUniversal",
        "JointModelEllipsoid",
    }
)
#: Joints with qᵢ = (cos θ, sin θ) on the circle S¹ and vᵢ = θ̇.
_CIRCLE_JOINTS = frozenset(f"JointModel{k}" for k in ("RUBX", "RUBY", "RUBZ", "RevoluteUnboundedUnaligned"))

#: A pivot of M (Cholesky: Uₖₖ²; ABA: Dᵢ) at most this fraction of its diagonal Mₖₖ means M(q) is singular:
#: exact singularity leaves ~nε ≈ 1e-14; the smallest relative pivot measured on the robots of robokit and a
#: random 200-link chain (cond M = 5e7) is 3.7e-6.
SINGULAR_PIVOT = 1e-11

#: Step h [rad or m] of the Richardson-extrapolated central differences of :func:`lagrange_equations`
#: (truncation O(h⁴), rounding ≈ ε/h; h = 2e-3 had the smallest worst-case error of 1e-2 … 3e-4, measured).
LAGRANGE_STEP = 2e-3


# -- spatial algebra ---------------------------------------------------------------------------------------


def _motion_cross(nu: np.ndarray) -> np.ndarray:
    """ν× (6×6): (ν× m) = [ω × m_v + v × m_ω; ω × m_ω] for ν = [v; ω]."""
    X = np.zeros((6, 6))
    X[:3, :3] = X[3:, 3:] = _skew(nu[3:])
    X[:3, 3:] = _skew(nu[:3])
    return X


def _force_cross(nu: np.ndarray) -> np.ndarray:
    """ν×* = −(ν×)ᵀ (6×6): (ν×* f) = [ω × f; v × f + ω × τ] for f = [f; τ]."""
    return -_motion_cross(nu).T


def _force_cross_of(f: np.ndarray) -> np.ndarray:
    """The skew 6×6 matrix H(f) with H(f) ν = ν ×* f, for all ν."""
    H = np.zeros((6, 6))
    H[:3, 3:] = H[3:, :3] = -_skew(f[:3])
    H[3:, 3:] = -_skew(f[3:])
    return H


def _spatial_inertia(inertia: pin.Inertia) -> np.ndarray:
    """Iᵢ about the joint origin (6×6) from mᵢ, cᵢ and I_cᵢ: [[m 1, −m[c]ₓ], [m[c]ₓ, I_c − m[c]ₓ[c]ₓ]]."""
    m, c = float(inertia.mass), np.asarray(inertia.lever, dtype=float)
    C = _skew(c)
    I = np.zeros((6, 6))
    I[:3, :3] = m * np.eye(3)
    I[:3, 3:] = -m * C
    I[3:, :3] = m * C
    I[3:, 3:] = np.asarray(inertia.inertia, dtype=float) - m * C @ C
    return I


# -- the tree at q -----------------------------------------------------------------------------------------


class _Tree(NamedTuple):
    """The model read at q: for each joint i ≥ 1 (index 0 = universe, unused entries)."""

    parents: list[int]
    cols: list[slice]  # the joint's columns idx_v : idx_v + nvᵢ
    X: list[np.ndarray]  # ⁱX_λ = Ad(ⁱ⁻¹Mᵢ)⁻¹ (6×6)
    S: list[np.ndarray]  # Sᵢ (6×nvᵢ)
    I: list[np.ndarray]  # Iᵢ (6×6), joint frame
    lMi: list[np.ndarray]  # ⁱ⁻¹Mᵢ = ⁱ⁻¹Pᵢ Kᵢ(qᵢ) (4×4)
    a0: np.ndarray  # base acceleration −g (6,) that makes gravity appear in every body
    armature: np.ndarray  # (nv,) reflected rotor inertias Iₐ [kg·m² or kg], ``model.armature``


def _unsupported(model: pin.Model, i: int, what: str) -> UnsupportedJoint:
    kind = model.joints[i].shortname()
    return UnsupportedJoint(f"robokit.textbook.dynamics: joint {model.names[i]!r} is a {kind}: {what}")


def _tree(robot: Robot, q: np.ndarray) -> _Tree:
    model = robot.model
    n = model.njoints
    zero6 = np.zeros((6, 6))
    tree = _Tree(
        parents=list(model.parents),
        cols=[slice(0, 0)] * n,
        X=[zero6] * n,
        S=[np.zeros((6, 0))] * n,
        I=[zero6] * n,
        lMi=[np.eye(4)] * n,
        a0=-np.asarray(model.gravity.vector, dtype=float),
        armature=np.asarray(model.armature, dtype=float),
    )
    for i in range(1, n):
        jm = model.joints[i]
        if jm.shortname() not in CONSTANT_SUBSPACE_JOINTS:
            raise _unsupported(
                model,
                i,
                "its motion subspace Sᵢ depends on qᵢ (the bias Ṡᵢ q̇ᵢ is not implemented here); supported: "
                "revolute, continuous, prismatic, helical, spherical, planar, translation, free-flyer. "
                "Use robokit.dynamics instead",
            )
        K, S = _joint_kinematics(jm, q[jm.idx_q : jm.idx_q + jm.nq])
        lMi = model.jointPlacements[i].homogeneous @ K
        tree.cols[i] = slice(jm.idx_v, jm.idx_v + jm.nv)
        tree.lMi[i] = lMi
        tree.X[i] = _adjoint(_se3_inverse(lMi))
        tree.S[i] = S
        tree.I[i] = _spatial_inertia(model.inertias[i])
    return tree


def _world_placements(tree: _Tree) -> list[np.ndarray]:
    """⁰Mᵢ = ⁰M_λ ⁱ⁻¹Mᵢ (§3.2.1); parents are numbered before their children."""
    oMi = [np.eye(4)] * len(tree.parents)
    for i in range(1, len(tree.parents)):
        oMi[i] = oMi[tree.parents[i]] @ tree.lMi[i]
    return oMi


def _velocities(tree: _Tree, v: np.ndarray) -> list[np.ndarray]:
    """vᵢ = ⁱX_λ v_λ + Sᵢ q̇ᵢ, v₀ = 0 (forward pass)."""
    vel = [np.zeros(6)] * len(tree.parents)
    for i in range(1, len(tree.parents)):
        vel[i] = tree.X[i] @ vel[tree.parents[i]] + tree.S[i] @ v[tree.cols[i]]
    return vel


def _force_vector(x: Any, name: str) -> np.ndarray:
    return vector(getattr(x, "vector", x), 6, name)  # a pin.Force is read through its (6,) vector


def _resolve(robot: Robot, forces: Mapping[Any, Any] | None, reference: Any) -> list[tuple[int, np.ndarray]]:
    """``forces`` checked once: (frame index, (6,) force) pairs; ``reference`` is checked even without
    forces."""
    reference_frame(reference)
    if forces is None:
        return []
    if not isinstance(forces, Mapping):
        raise InvalidArgument(
            f"forces: expected a mapping {{frame name or index: pin.Force or (6,) [f; τ]}}, "
            f"received {type(forces).__name__}"
        )
    return [(robot.frame_id(key), _force_vector(f, f"forces[{key!r}]")) for key, f in forces.items()]


def _joint_forces(
    model: pin.Model, resolved: list[tuple[int, np.ndarray]], rf: pin.ReferenceFrame, oMi: Any
) -> list[np.ndarray] | None:
    """The forces of :func:`_resolve` as one force per joint in its LOCAL frame (see :func:`joint_forces`),
    ``oMi`` the joints' world placements ⁰Mⱼ (4×4, indexed by joint; unread for ``"local"``); None when there
    are none."""
    if not resolved:
        return None
    fext = [np.zeros(6) for _ in range(model.njoints)]
    for fid, f in resolved:
        frame = model.frames[fid]
        j = frame.parentJoint
        jMf = frame.placement.homogeneous
        if rf == pin.ReferenceFrame.LOCAL:  # about and along the frame: ᴬMⱼ = ʲM_f⁻¹
            aMj = _se3_inverse(jMf)
        elif rf == pin.ReferenceFrame.WORLD:  # world axes, about the world origin: ᴬMⱼ = ⁰Mⱼ
            aMj = oMi[j]
        else:  # world axes, about the frame's origin ⁰p_f: ᴬMⱼ = (1, ⁰p_f)⁻¹ ⁰Mⱼ
            aMj = oMi[j].copy()
            aMj[:3, 3] -= (oMi[j] @ jMf)[:3, 3]
        fext[j] = fext[j] + _adjoint(aMj).T @ f
    return fext


def _tree_forces(
    robot: Robot, tree: _Tree, forces: Mapping[Any, Any] | None, reference: Any
) -> list[np.ndarray] | None:
    """``forces`` in ``reference`` as joint forces, the world placements read off the tree at q."""
    resolved = _resolve(robot, forces, reference)
    rf = reference_frame(reference)
    oMi = _world_placements(tree) if resolved and rf != pin.ReferenceFrame.LOCAL else None
    return _joint_forces(robot.model, resolved, rf, oMi)


def joint_forces(
    robot: Robot, q: Any, forces: Mapping[Any, Any], reference: Any = "local"
) -> list[np.ndarray]:
    """The ``njoints`` forces fⱼᵉˣᵗ, each ``(6,)`` [f; τ] in joint j's LOCAL frame (index 0, the universe,
    zero), that ``forces`` amount to: what the recursions below subtract from each body's Newton–Euler force
    (§5.2).

    ``forces`` = ``{frame name or index: pin.Force or (6,) [f [N]; τ [N·m]]}``, expressed in ``reference`` A:
    ``"local"`` (the frame's axes, moment about its origin), ``"world"`` (world axes, moment about the world
    origin) or ``"local_world_aligned"`` (world axes, moment about the frame's origin). A force f given in a
    frame A acts on joint j's body as the dual transform fⱼ = Ad(ᴬMⱼ)ᵀ f, where ᴬMⱼ is the placement of
    joint j in A (power is frame-independent: fⱼ · νⱼ = f · Ad(ᴬMⱼ) νⱼ); forces on frames of the same joint add up.
    Applying f at a frame is the same as adding Jᵀ f to the joint torques, J the frame Jacobian in the same
    reference. The same as :func:`robokit.dynamics.joint_forces`, which returns ``pin.Force`` objects.

    Raises:
        InvalidArgument: ``forces`` is not a mapping, or a bad ``reference``. FrameNotFound: unknown frame.
        DimensionError, NonFiniteInput: a force that is not 6 finite numbers. DimensionError,
        NonFiniteInput, InvalidConfiguration: a bad q.
    """
    q = configuration(robot, q)
    if forces is None:
        raise InvalidArgument("forces: expected a mapping {frame name or index: pin.Force or (6,) [f; τ]}")
    resolved = _resolve(robot, forces, reference)
    rf = reference_frame(reference)
    model = robot.model
    oMi = _placements(model, q, list(range(1, model.njoints))) if rf != pin.ReferenceFrame.LOCAL else None
    fext = _joint_forces(model, resolved, rf, oMi)
    return fext if fext is not None else [np.zeros(6) for _ in range(model.njoints)]


def _rnea(tree: _Tree, v: np.ndarray, a: np.ndarray, fext: list[np.ndarray] | None) -> np.ndarray:
    parents, n = tree.parents, len(tree.parents)
    vel, acc, f = [np.zeros(6)] * n, [tree.a0] * n, [np.zeros(6)] * n
    for i in range(1, n):  # forward pass: velocities and accelerations, root to leaves
        X, S, lam = tree.X[i], tree.S[i], parents[i]
        vJ = S @ v[tree.cols[i]]
        vel[i] = X @ vel[lam] + vJ
        acc[i] = X @ acc[lam] + S @ a[tree.cols[i]] + _motion_cross(vel[i]) @ vJ
        Iv = tree.I[i] @ vel[i]
        f[i] = tree.I[i] @ acc[i] + _force_cross(vel[i]) @ Iv  # Newton–Euler of body i (§5.1)
        if fext is not None:
            f[i] = f[i] - fext[i]
    tau = np.zeros(a.shape[0])
    for i in range(n - 1, 0, -1):  # backward pass: forces, leaves to root
        tau[tree.cols[i]] = tree.S[i].T @ f[i]
        if parents[i] > 0:
            f[parents[i]] = f[parents[i]] + tree.X[i].T @ f[i]
    return tau + tree.armature * a


# -- §5.1–5.2 inverse dynamics -----------------------------------------------------------------------------


def inverse_dynamics(
    robot: Robot, q: Any, v: Any, a: Any, *, forces: Mapping[Any, Any] | None = None, reference: Any = "local"
) -> np.ndarray:
    """τ = M(q) q̈ + C(q, q̇) q̇ + G(q) − Σ Jᵀ f [N·m or N], shape ``(nv,)``: the recursive Newton–Euler
    algorithm (RNEA) of [Luh, Walker, Paul 1980], in the spatial form of [Featherstone 2008, ch. 5] (§5.1–5.2:
    τ = InverseDynamics(q, q̇, q̈, λ_c); (5.1.3) solved for the joint torques).

    Each body k obeys Newton's and Euler's equations of §5.1, m_k ẍ_k = f_k and
    I_k ω̇_k + ω_k × I_k ω_k = τ_k, written at its centre of mass in the body frame (the only frame where
    I_k is constant). There ẍ_k = Rᵀp̈ is the acceleration of the centre of mass expressed in body axes; in
    terms of the body-frame velocity v that the recursion carries it is v̇ + ω × v, so Newton's equation
    reads m (v̇ + ω × v) = f (see the note on §5.1 in :mod:`robokit.errata.chapter5`).
    Moved to the joint origin, both equations become one spatial equation, f = I a + ν ×* I ν, which is what
    the recursion below uses, in two passes over the tree (λ = λ(i) the parent, q̇ᵢ, q̈ᵢ joint i's slices):

    forward, i = 1 … n (v₀ = 0, a₀ = −g with g = ``robot.model.gravity``: gravity enters as a fictitious
    upward base acceleration)::

        vᵢ = ⁱX_λ v_λ + Sᵢ q̇ᵢ
        aᵢ = ⁱX_λ a_λ + Sᵢ q̈ᵢ + vᵢ × Sᵢ q̇ᵢ          (Ṡᵢ q̇ᵢ = 0: Sᵢ constant here)
        fᵢ = Iᵢ aᵢ + vᵢ ×* Iᵢ vᵢ − fᵢᵉˣᵗ

    backward, i = n … 1::

        τᵢ = Sᵢᵀ fᵢ + Iₐᵢ q̈ᵢ,   f_λ += ⁱX_λᵀ fᵢ

    (Iₐ = ``model.armature``, the motors' reflected rotor inertias, zero on most models).

    Args:
        robot: the robot.
        q: configuration ``(nq,)``.
        v: velocity q̇ ``(nv,)`` (Pinocchio's tangent convention; free-flyer: body twist).
        a: acceleration q̈ ``(nv,)``.
        forces: external forces on links, ``{frame: pin.Force or (6,) [f [N]; τ [N·m]]}``; ``None`` for none.
            fᵢᵉˣᵗ above is their sum on body i in its LOCAL frame (:func:`joint_forces`).
        reference: frame the forces are expressed in: ``"local"``, ``"world"``, ``"local_world_aligned"``.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q, v, a or force. FrameNotFound: a force on
        an unknown frame. InvalidArgument: bad ``forces`` or ``reference``.
        UnsupportedJoint: a joint with a q-dependent Sᵢ.
    """
    q = configuration(robot, q)
    v, a = tangent(robot, v), tangent(robot, a, "a")
    tree = _tree(robot, q)
    return _rnea(tree, v, a, _tree_forces(robot, tree, forces, reference))


def nonlinear_effects(robot: Robot, q: Any, v: Any) -> np.ndarray:
    """nle(q, q̇) = C(q, q̇) q̇ + G(q) = RNEA(q, q̇, 0), shape ``(nv,)`` (§5.2; the C of (5.1.3) plus
    gravity)."""
    q, v = configuration(robot, q), tangent(robot, v)
    return _rnea(_tree(robot, q), v, np.zeros(robot.model.nv), None)


def gravity(robot: Robot, q: Any) -> np.ndarray:
    """G(q) = RNEA(q, 0, 0), shape ``(nv,)`` (§5.2): the torques that hold the robot still, for the gravity
    g = ``robot.model.gravity`` (Pinocchio's default (0, 0, −9.81) m/s²)."""
    q = configuration(robot, q)
    zero = np.zeros(robot.model.nv)
    return _rnea(_tree(robot, q), zero, zero, None)


# -- §5.2 mass matrix, Coriolis matrix ---------------------------------------------------------------------


def _crba(tree: _Tree, nv: int) -> np.ndarray:
    parents, n = tree.parents, len(tree.parents)
    Ic = [I.copy() for I in tree.I]
    for i in range(n - 1, 0, -1):  # composite inertias of the subtrees, leaves to root
        if parents[i] > 0:
            Ic[parents[i]] += tree.X[i].T @ Ic[i] @ tree.X[i]
    M = np.zeros((nv, nv))
    for i in range(1, n):
        F = Ic[i] @ tree.S[i]  # force that the subtree of i needs for a unit motion of joint i
        Mii = tree.S[i].T @ F
        M[tree.cols[i], tree.cols[i]] = 0.5 * (Mii + Mii.T)  # symmetric to the last bit (multi-DoF joints)
        j = i
        while parents[j] > 0:  # ... carried down to every ancestor j
            F = tree.X[j].T @ F
            j = parents[j]
            M[tree.cols[j], tree.cols[i]] = tree.S[j].T @ F
            M[tree.cols[i], tree.cols[j]] = M[tree.cols[j], tree.cols[i]].T
    return M + np.diag(tree.armature)


def mass_matrix(robot: Robot, q: Any) -> np.ndarray:
    """M(q), shape ``(nv, nv)``, full symmetric positive definite: the mass matrix of (5.1.3) and §5.2, by the
    composite rigid body algorithm (CRBA) of [Walker, Orin 1982] in the form of [Featherstone 2008, ch. 6].

    Backward pass, the inertia of the subtree rooted at i in frame i:  Iᶜᵢ = Iᵢ + Σ_{children c} ᶜX_iᵀ Iᶜ_c ᶜX_i.
    Then M_ii = Sᵢᵀ Iᶜᵢ Sᵢ and, walking from i down to the root with F ← ʲX_λᵀ F (F = Iᶜᵢ Sᵢ first),
    M_ji = Sⱼᵀ F = M_ijᵀ for every ancestor j; the other blocks are zero. O(n d), d the depth of the tree.
    """
    q = configuration(robot, q)
    return _crba(_tree(robot, q), robot.model.nv)


def coriolis_matrix(robot: Robot, q: Any, v: Any) -> np.ndarray:
    """C(q, q̇), shape ``(nv, nv)``, with C q̇ = nle − G and Ṁ − 2C skew-symmetric (§5.2; C q̇ is the Coriolis
    vector that (5.1.3) writes C(q, q̇)).

    Exact construction (no finite differences; equal to Pinocchio's ``computeCoriolisMatrix`` to rounding,
    ~1e-13 relative), from the factorisation of [Echeandia, Wensing 2021]. Where every joint has v = q̇
    (vector-space joints: revolute, prismatic, helical, ...; and continuous joints, v = θ̇) this C is the
    matrix of the Christoffel symbols of M, C_kj = Σᵢ Γᵢⱼₖ q̇ᵢ with Γᵢⱼₖ = ½(∂ᵢM_kj + ∂ⱼM_ki − ∂ₖM_ij).
    With quasi-velocities (free-flyer, spherical, planar joints: v is a body twist, not a coordinate rate)
    it is not: a free rigid body has a constant M, so zero Christoffel symbols, yet C q̇ = the gyroscopic and
    transport terms (ω × m v, ω × I ω) ≠ 0, which this C carries.

    Everything in world coordinates: J_b = [Ad(⁰Mⱼ) Sⱼ]_{j ⪯ b} the Jacobian of body b,
    J̇_b its columns' derivatives ν⁰ⱼ × Ad(⁰Mⱼ) Sⱼ, I⁰_b its spatial inertia, ν⁰_b = J_b q̇ its twist, and

        C = Σ_b J_bᵀ (I⁰_b J̇_b + B_b J_b),   B_b = ½ (ν⁰_b ×* I⁰_b − I⁰_b ν⁰_b × + H(I⁰_b ν⁰_b)),

    with H(h) ν = ν ×* h. Then C q̇ = Σ J_bᵀ (I⁰_b J̇_b q̇ + ν⁰_b ×* I⁰_b ν⁰_b), the bias force of Newton–Euler,
    and, since İ⁰_b = ν⁰_b ×* I⁰_b − I⁰_b ν⁰_b ×, Ṁ − 2C = Σ (J̇_bᵀ I⁰_b J_b − J_bᵀ I⁰_b J̇_b − J_bᵀ H(I⁰_b ν⁰_b) J_b),
    skew-symmetric because H(h) is. Only bodies of the
    common subtree of two joints contribute to their block, so with composite sums Iᶜ, Bᶜ over subtrees,
    for joint l and each of its ancestors (or itself) k:
    C_kl = Sᵏᵀ (Iᶜ_l Ṡˡ + Bᶜ_l Sˡ) and C_lk = Sˡᵀ (Iᶜ_l Ṡᵏ + Bᶜ_l Sᵏ) (Sʲ, Ṡʲ the world columns).
    """
    q, v = configuration(robot, q), tangent(robot, v)
    tree = _tree(robot, q)
    parents, n, nv = tree.parents, len(tree.parents), robot.model.nv
    oMi = _world_placements(tree)
    vel = _velocities(tree, v)
    S0, dS0 = [np.zeros((6, 0))] * n, [np.zeros((6, 0))] * n
    Ic, Bc = [np.zeros((6, 6)) for _ in range(n)], [np.zeros((6, 6)) for _ in range(n)]
    for i in range(1, n):
        Ad = _adjoint(oMi[i])
        Xo = _adjoint(_se3_inverse(oMi[i]))
        nu = Ad @ vel[i]  # spatial (world) twist of body i
        S0[i] = Ad @ tree.S[i]
        dS0[i] = _motion_cross(nu) @ S0[i]
        I0 = Xo.T @ tree.I[i] @ Xo
        Ic[i] = I0
        Bc[i] = 0.5 * (_force_cross(nu) @ I0 - I0 @ _motion_cross(nu) + _force_cross_of(I0 @ nu))
    for i in range(n - 1, 0, -1):
        if parents[i] > 0:
            Ic[parents[i]] += Ic[i]
            Bc[parents[i]] += Bc[i]
    C = np.zeros((nv, nv))
    for l in range(1, n):
        cl = tree.cols[l]
        Fd, Fb = Ic[l], Bc[l]
        col = Fd @ dS0[l] + Fb @ S0[l]
        k = l
        while k > 0:
            ck = tree.cols[k]
            C[ck, cl] = S0[k].T @ col
            if k != l:
                C[cl, ck] = S0[l].T @ (Fd @ dS0[k] + Fb @ S0[k])
            k = parents[k]
    return C


# -- §5.2 forward dynamics ---------------------------------------------------------------------------------


def _positive_pivots(D: np.ndarray, S: np.ndarray, Ic: np.ndarray, Ia: np.ndarray) -> bool:
    """Whether the ABA pivot D (nvᵢ × nvᵢ) has a Cholesky factor L with every Lₖₖ² > ``SINGULAR_PIVOT`` · Mₖₖ,
    Mᵢᵢ = Sᵀ Iᶜ S + Iₐ the joint's diagonal block of M."""
    if D.shape == (1, 1):  # the common case, without LAPACK calls
        s = S[:, 0]
        return bool(D[0, 0] > SINGULAR_PIVOT * (s @ Ic @ s + Ia[0, 0]))
    try:
        L = np.linalg.cholesky(0.5 * (D + D.T))
    except np.linalg.LinAlgError:
        return False
    return bool(np.all(np.diag(L) ** 2 > SINGULAR_PIVOT * np.diag(S.T @ Ic @ S + Ia)))


def _singular_mass_matrix(robot: Robot, M: np.ndarray, where: str) -> SingularMassMatrix:
    """The error for a singular M(q), naming the joints: those whose column of M is zero (no mass moves with
    them, no armature) or, if there is none, those that take part in a motion q̇ ≠ 0 with M q̇ = 0."""
    model = robot.model
    scale = float(np.abs(M).max())
    owner = [model.names[j] for j in range(1, model.njoints) for _ in range(model.joints[j].nv)]
    zero = [k for k in range(M.shape[0]) if np.abs(M[:, k]).max() <= SINGULAR_PIVOT * scale]
    if zero:
        names = list(dict.fromkeys(owner[k] for k in zero))
        what = (
            "carry no inertia: their columns of M are zero (no body with mass moves with them, no armature)"
        )
    else:
        w, V = np.linalg.eigh(M)
        null = V[:, w <= SINGULAR_PIVOT * max(scale, float(w.max()))]
        if null.size == 0:  # pragma: no cover - the pivot test and eigh disagree only at the threshold
            null = V[:, :1]
        moving = np.abs(null).max(axis=1) > 1e-6
        names = list(dict.fromkeys(owner[k] for k in range(M.shape[0]) if moving[k]))
        what = "move no mass together: a combination of their velocities has zero kinetic energy (M q̇ = 0)"
    listed = ", ".join(repr(n) for n in names)
    return SingularMassMatrix(
        f"robokit.textbook.dynamics.{where}: M(q) of {robot.name!r} is singular, q̈ is undefined; joint(s) "
        f"{listed} {what}. Give them mass or an armature (model.armature), or lock them",
        joints=names,
    )


def forward_dynamics(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    *,
    forces: Mapping[Any, Any] | None = None,
    reference: Any = "local",
) -> np.ndarray:
    """q̈ = M(q)⁻¹ (τ + Σ Jᵀ f − C(q, q̇) q̇ − G(q)), shape ``(nv,)`` [rad/s² or m/s²]: the articulated body
    algorithm (ABA) of [Featherstone 1983], O(n), in the form of [Featherstone 2008, ch. 7] (§5.2:
    q̈ = ForwardDynamics(q, q̇, τ, λ_c), "solved using the articulated body algorithm"; (5.1.3) solved for
    q̈).
    The naive O(n³) route to the same q̈ is :func:`forward_dynamics_naive`.

    Three passes over the tree (λ the parent, Sᵢ constant):

    1. forward — velocities and bias terms:  vᵢ = ⁱX_λ v_λ + Sᵢ q̇ᵢ,  cᵢ = vᵢ × Sᵢ q̇ᵢ,
       Iᴬᵢ = Iᵢ,  pᴬᵢ = vᵢ ×* Iᵢ vᵢ − fᵢᵉˣᵗ;
    2. backward — articulated inertias: Uᵢ = Iᴬᵢ Sᵢ, Dᵢ = Sᵢᵀ Uᵢ + diag(Iₐᵢ), uᵢ = τᵢ − Sᵢᵀ pᴬᵢ, and the
       parent receives Iᴬ_λ += ⁱX_λᵀ (Iᴬᵢ − Uᵢ Dᵢ⁻¹ Uᵢᵀ) ⁱX_λ,  pᴬ_λ += ⁱX_λᵀ (pᴬᵢ + Iᵃᵢ cᵢ + Uᵢ Dᵢ⁻¹ uᵢ)
       (Iᵃᵢ the bracket);
    3. forward — accelerations (a₀ = −g, g = ``robot.model.gravity``):  a′ = ⁱX_λ a_λ + cᵢ,
       q̈ᵢ = Dᵢ⁻¹ (uᵢ − Uᵢᵀ a′),  aᵢ = a′ + Sᵢ q̈ᵢ.

    Iₐᵢ are joint i's entries of the armature Iₐ (``model.armature``, rotor inertias). Dᵢ is nvᵢ × nvᵢ
    (6 × 6 for a free-flyer): each joint costs a constant, whatever the size of the robot. Dᵢ is the pivot
    of M(q) with the subtree of i eliminated first, so M is singular exactly when some
    Dᵢ is: tested against Mᵢᵢ = Sᵢᵀ Iᶜᵢ Sᵢ + diag(Iₐᵢ) (Iᶜᵢ the rigid composite inertia of the subtree,
    accumulated alongside), as in :func:`forward_dynamics_naive`. ``forces`` and ``reference`` are those of
    :func:`inverse_dynamics`; fᵢᵉˣᵗ above is their sum on body i (:func:`joint_forces`).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q, v, τ or force. FrameNotFound: a force on
        an unknown frame. InvalidArgument: bad ``forces`` or ``reference``.
        UnsupportedJoint: a joint with a q-dependent Sᵢ.
        SingularMassMatrix: a pivot Dᵢ has a Cholesky pivot ≤ ``SINGULAR_PIVOT`` · Mᵢᵢ (M(q) singular: some
            joint moves no mass and has no armature); the message and ``.joints`` name the joints.
    """
    q, v, tau = configuration(robot, q), tangent(robot, v), tangent(robot, tau, "tau")
    tree = _tree(robot, q)
    fext = _tree_forces(robot, tree, forces, reference)
    parents, n = tree.parents, len(tree.parents)
    vel, c = [np.zeros(6)] * n, [np.zeros(6)] * n
    IA = [I.copy() for I in tree.I]
    pA = [np.zeros(6)] * n
    for i in range(1, n):
        vJ = tree.S[i] @ v[tree.cols[i]]
        vel[i] = tree.X[i] @ vel[parents[i]] + vJ
        c[i] = _motion_cross(vel[i]) @ vJ
        pA[i] = _force_cross(vel[i]) @ tree.I[i] @ vel[i]
        if fext is not None:
            pA[i] = pA[i] - fext[i]
    U, Dinv, u = [np.zeros((6, 0))] * n, [np.zeros((0, 0))] * n, [np.zeros(0)] * n
    Ic = [I.copy() for I in tree.I]  # rigid composite inertias, only to scale the pivot test
    for i in range(n - 1, 0, -1):
        S, Ia_i = tree.S[i], np.diag(tree.armature[tree.cols[i]])
        U[i] = IA[i] @ S
        D = S.T @ U[i] + Ia_i
        if not _positive_pivots(D, S, Ic[i], Ia_i):
            raise _singular_mass_matrix(robot, _crba(tree, robot.model.nv), "forward_dynamics")
        Dinv[i] = np.linalg.inv(D)
        u[i] = tau[tree.cols[i]] - S.T @ pA[i]
        lam = parents[i]
        if lam > 0:
            Ic[lam] = Ic[lam] + tree.X[i].T @ Ic[i] @ tree.X[i]
            UDinv = U[i] @ Dinv[i]
            Ia = IA[i] - UDinv @ U[i].T
            pa = pA[i] + Ia @ c[i] + UDinv @ u[i]
            IA[lam] = IA[lam] + tree.X[i].T @ Ia @ tree.X[i]
            pA[lam] = pA[lam] + tree.X[i].T @ pa
    acc = [tree.a0] * n
    ddq = np.zeros(robot.model.nv)
    for i in range(1, n):
        a_prime = tree.X[i] @ acc[parents[i]] + c[i]
        ddq[tree.cols[i]] = Dinv[i] @ (u[i] - U[i].T @ a_prime)
        acc[i] = a_prime + tree.S[i] @ ddq[tree.cols[i]]
    return ddq


def forward_dynamics_naive(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    *,
    forces: Mapping[Any, Any] | None = None,
    reference: Any = "local",
) -> np.ndarray:
    """q̈ = M(q)⁻¹ (τ + Σ Jᵀ f − C(q, q̇) q̇ − G(q)), shape ``(nv,)`` [rad/s² or m/s²]: the naive O(n³) route
    of §5.2, the same q̈ as :func:`forward_dynamics` (ABA, O(n)) by another algorithm.

    Builds M with the CRBA and the bias τ₀ = RNEA(q, q̇, 0, f), then solves the dense system
    M q̈ = τ − τ₀ by a Cholesky factorisation (M is symmetric positive definite): O(n³) for the solve, the
    cost the notes contrast with the O(n) articulated body algorithm. Same arguments as
    :func:`forward_dynamics` (``forces``, ``reference`` as in :func:`inverse_dynamics`).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q, v, τ or force. FrameNotFound: a force on
        an unknown frame. InvalidArgument: bad ``forces`` or ``reference``.
        UnsupportedJoint: a joint with a q-dependent Sᵢ.
        SingularMassMatrix: M(q) is singular (a Cholesky pivot Uₖₖ² ≤ ``SINGULAR_PIVOT`` · Mₖₖ): some
            joint moves no mass and has no armature; the message and ``.joints`` name the joints.
    """
    q, v, tau = configuration(robot, q), tangent(robot, v), tangent(robot, tau, "tau")
    tree = _tree(robot, q)
    nv = robot.model.nv
    bias = _rnea(tree, v, np.zeros(nv), _tree_forces(robot, tree, forces, reference))
    M = _crba(tree, nv)
    try:
        factor = cho_factor(M)
    except np.linalg.LinAlgError:
        raise _singular_mass_matrix(robot, M, "forward_dynamics_naive") from None
    pivots = np.diag(factor[0]) ** 2
    if np.any(pivots <= SINGULAR_PIVOT * np.diag(M)):
        raise _singular_mass_matrix(robot, M, "forward_dynamics_naive")
    return np.asarray(cho_solve(factor, tau - bias))


# -- energies and centre of mass ---------------------------------------------------------------------------


def kinetic_energy(robot: Robot, q: Any, v: Any) -> float:
    """T = ½ Σᵢ vᵢᵀ Iᵢ vᵢ + ½ q̇ᵀ diag(Iₐ) q̇ = ½ q̇ᵀ M(q) q̇ [J], vᵢ the body twists of the forward pass and
    Iₐ the armature (``model.armature``, rotor inertias; zero on most models)."""
    q, v = configuration(robot, q), tangent(robot, v)
    tree = _tree(robot, q)
    vel = _velocities(tree, v)
    bodies = sum(0.5 * vel[i] @ tree.I[i] @ vel[i] for i in range(1, len(vel)))
    return float(bodies + 0.5 * v @ (tree.armature * v))


def _centres_of_mass(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(masses (n,), world centres of mass ⁰cᵢ = ⁰Mᵢ cᵢ (n, 3)) of the bodies carried by joints 1 … n.

    The universe's inertia (``model.inertias[0]``: links welded to the world) is left out, as Pinocchio does.
    Only the placements are needed, so every joint type of :mod:`robokit.textbook.kinematics` is accepted.
    """
    model = robot.model
    oMi = _placements(model, q, list(range(1, model.njoints)))
    masses = np.array([model.inertias[i].mass for i in range(1, model.njoints)], dtype=float)
    centres = np.array(
        [oMi[i][:3, :3] @ model.inertias[i].lever + oMi[i][:3, 3] for i in range(1, model.njoints)],
        dtype=float,
    ).reshape(-1, 3)
    return masses, centres


def potential_energy(robot: Robot, q: Any) -> float:
    """V = −Σᵢ mᵢ gᵀ ⁰cᵢ(q) [J] (Pinocchio's convention: V = Σ mᵢ 9.81 zᵢ for g = (0, 0, −9.81))."""
    q = configuration(robot, q)
    masses, centres = _centres_of_mass(robot, q)
    g = np.asarray(robot.model.gravity.linear, dtype=float)
    return float(-(masses @ (centres @ g)))


def mechanical_energy(robot: Robot, q: Any, v: Any) -> float:
    """E = T + V [J]: constant along a passive motion (τ = 0, no friction)."""
    return kinetic_energy(robot, q, v) + potential_energy(robot, q)


def total_mass(robot: Robot) -> float:
    """Σᵢ mᵢ [kg] over the bodies carried by joints (the universe's inertia excluded, as in Pinocchio)."""
    return float(sum(robot.model.inertias[i].mass for i in range(1, robot.model.njoints)))


def center_of_mass(robot: Robot, q: Any) -> np.ndarray:
    """c(q) = Σᵢ mᵢ ⁰cᵢ / Σᵢ mᵢ [m], shape ``(3,)``, world frame.

    Raises:
        InvalidArgument: the model has no mass.
    """
    q = configuration(robot, q)
    masses, centres = _centres_of_mass(robot, q)
    total = masses.sum()
    if not total > 0.0:
        raise InvalidArgument(f"center_of_mass: the bodies of {robot.name!r} have no mass")
    return np.asarray(masses @ centres / total)


# -- Euler–Lagrange ------------------------------------------------------------------------------------------


def _lagrange_check(robot: Robot) -> None:
    model = robot.model
    for i in range(1, model.njoints):
        kind = model.joints[i].shortname()
        if kind not in _VECTOR_SPACE_JOINTS and kind not in _CIRCLE_JOINTS:
            raise _unsupported(
                model,
                i,
                "lagrange_equations needs generalised coordinates with v = q̇ (vector-space joints) or "
                "circle joints; quaternion, planar and composite joints use quasi-velocities. Use "
                "inverse_dynamics instead",
            )


def _retract(robot: Robot, q: np.ndarray, k: int, h: float) -> np.ndarray:
    """q ⊕ h eₖ for vector-space and circle joints (the only ones :func:`lagrange_equations` accepts)."""
    model = robot.model
    out = q.copy()
    for i in range(1, model.njoints):
        jm = model.joints[i]
        if jm.idx_v <= k < jm.idx_v + jm.nv:
            if jm.shortname() in _CIRCLE_JOINTS:  # rotate (cos θ, sin θ) by h
                c, s = q[jm.idx_q], q[jm.idx_q + 1]
                out[jm.idx_q : jm.idx_q + 2] = (c * np.cos(h) - s * np.sin(h), s * np.cos(h) + c * np.sin(h))
            else:
                out[jm.idx_q + k - jm.idx_v] += h
            return out
    raise InvalidArgument(f"no joint owns velocity index {k}")  # pragma: no cover - k < nv by construction


def _lagrange_mass_matrix(robot: Robot, q: np.ndarray) -> np.ndarray:
    """M(q) = Σᵢ mᵢ J_cᵢᵀ J_cᵢ + J_ωᵢᵀ (⁰Rᵢ I_cᵢ ⁰Rᵢᵀ) J_ωᵢ, the Hessian of T in q̇ (exact: T is quadratic).

    J_cᵢ is the Jacobian of the centre of mass ⁰cᵢ, J_ωᵢ the angular rows of body i's world Jacobian
    ⁰Jᵢ = [Ad(⁰Mⱼ) Sⱼ]_{j ⪯ i} (§3.2.2): ċᵢ = v_O + ω × ⁰cᵢ, so J_cᵢ = ⁰Jᵢ,lin − [⁰cᵢ]ₓ ⁰Jᵢ,ang.
    """
    model = robot.model
    nv = model.nv
    oMi, S, J0 = [np.eye(4)] * model.njoints, [np.zeros((6, 0))] * model.njoints, [np.zeros((6, nv))]
    M = np.zeros((nv, nv))
    for i in range(1, model.njoints):
        jm = model.joints[i]
        K, S[i] = _joint_kinematics(jm, q[jm.idx_q : jm.idx_q + jm.nq])
        lam = model.parents[i]
        oMi[i] = oMi[lam] @ model.jointPlacements[i].homogeneous @ K
        J = J0[lam].copy()
        J[:, jm.idx_v : jm.idx_v + jm.nv] = _adjoint(oMi[i]) @ S[i]
        J0.append(J)
        inertia = model.inertias[i]
        R = oMi[i][:3, :3]
        c = R @ inertia.lever + oMi[i][:3, 3]
        Jc = J[:3] - _skew(c) @ J[3:]
        Jw = J[3:]
        M += inertia.mass * Jc.T @ Jc + Jw.T @ (R @ inertia.inertia @ R.T) @ Jw
    return M + np.diag(np.asarray(model.armature, dtype=float))


def lagrange_equations(robot: Robot, q: Any, v: Any, a: Any) -> np.ndarray:
    """τ = d/dt(∂T/∂q̇) − ∂T/∂q + ∂V/∂q [N·m or N], shape ``(nv,)``: Euler–Lagrange, from the energies only.

    With T = ½ q̇ᵀ M(q) q̇ and V(q) = −Σ mᵢ gᵀ ⁰cᵢ(q) (see :func:`potential_energy`)::

        τ = M q̈ + Σₖ (∂M/∂qₖ q̇ₖ) q̇ − ½ [q̇ᵀ (∂M/∂qₖ) q̇]ₖ + [∂V/∂qₖ]ₖ,

    the first two terms being d/dt(M q̇). M(q) is exact (the Hessian of T, from the link Jacobians at the
    centres of mass, :func:`_lagrange_mass_matrix`); ∂M/∂qₖ and ∂V/∂qₖ are central differences on the
    manifold, D(s) = (f(q ⊕ s eₖ) − f(q ⊖ s eₖ)) / 2s, extrapolated (Richardson) to (4 D(h/2) − D(h)) / 3
    with h = ``LAGRANGE_STEP`` = 2e-3: truncation O(h⁴), rounding ≈ ε |f| / h. Measured against
    ``pin.rnea``, relative to max(1, ‖τ‖∞): ≤ 4e-12 over 800 random (q, q̇, q̈) (|q̇ᵢ| up to ~8 rad/s) on each of
    planar_2r, planar_3r and planar_double_pendulum, 400 on a random tree of the other vector-space joints
    and 600 on a two-link continuous arm about unaligned axes (plain central differences at h = 1e-5:
    up to 6e-10).

    Supported: models whose joints all have v = q̇ (revolute, prismatic, helical, translation, spherical
    ZYX, universal, ellipsoid) or live on a circle (continuous revolute, q = (cos θ, sin θ)); for
    quaternion, planar and composite joints the velocities are not coordinate rates and the printed
    equations do not apply as such.

    Raises:
        UnsupportedJoint: a free-flyer, spherical, planar, composite or mimic joint.
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q, v or a.
    """
    q = configuration(robot, q)
    v, a = tangent(robot, v), tangent(robot, a, "a")
    _lagrange_check(robot)
    nv, h = robot.model.nv, LAGRANGE_STEP
    M = _lagrange_mass_matrix(robot, q)
    dM = np.zeros((nv, nv, nv))
    dV = np.zeros(nv)
    for k in range(nv):
        # Richardson: D(s) = (f(q ⊕ s eₖ) − f(q ⊖ s eₖ)) / 2s has error c₂ s² + c₄ s⁴ + …, so
        # (4 D(h/2) − D(h)) / 3 cancels the s² term
        D = {}
        for s in (h, h / 2):
            q_plus, q_minus = _retract(robot, q, k, s), _retract(robot, q, k, -s)
            D[s] = (
                (_lagrange_mass_matrix(robot, q_plus) - _lagrange_mass_matrix(robot, q_minus)) / (2 * s),
                (potential_energy(robot, q_plus) - potential_energy(robot, q_minus)) / (2 * s),
            )
        dM[k] = (4 * D[h / 2][0] - D[h][0]) / 3
        dV[k] = (4 * D[h / 2][1] - D[h][1]) / 3
    Mdot = np.einsum("kij,k->ij", dM, v)
    dT_dq = 0.5 * np.einsum("i,kij,j->k", v, dM, v)
    return np.asarray(M @ a + Mdot @ v - dT_dq + dV)


# -- the compound double pendulum in closed form -------------------------------------------------------------

#: Revolute joints (bounded or continuous, aligned or not): one angle θ each.
_REVOLUTE_JOINTS = frozenset(
    {
        *(f"JointModel{k}" for k in ("RX", "RY", "RZ", "RevoluteUnaligned")),
        *_CIRCLE_JOINTS,
    }
)
#: |R ¹a₂ − ¹a₁| below this: the two joint axes are parallel (and point the same way).
_PARALLEL_TOL = 1e-9


class DoublePendulum(NamedTuple):
    """Parameters of a planar arm of two revolute joints with parallel axes (the compound double pendulum).

    Distances and angles are in the plane normal to the axes (components along the axes do not enter the
    planar dynamics); angles are measured at θ₁ = θ₂ = 0 from the downward direction of gravity in that plane,
    positive about joint 1's axis.

    Attributes:
        m1, m2: masses [kg].
        l1: distance from joint 1 to joint 2 [m].
        r1, r2: distance from joint 1 to centre of mass 1, from joint 2 to centre of mass 2 [m].
        I1, I2: rotational inertias about the centres of mass, around the joint axis [kg·m²].
        g: gravity in the plane [m/s²] (its component along the axes does no work).
        phi1, phi12, phi2: rest directions [rad] of centre of mass 1 (seen from joint 1), of joint 2 (from
            joint 1) and of centre of mass 2 (from joint 2): 0 for rods hanging down, −π/2 for planar_2r's rods
            along +x (axes about y, gravity −z).
    """

    m1: float
    m2: float
    l1: float
    r1: float
    r2: float
    I1: float
    I2: float
    g: float
    phi1: float = 0.0
    phi12: float = 0.0
    phi2: float = 0.0


def _revolute_axis(jm: pin.JointModel) -> np.ndarray:
    """The unit axis (3,) of a revolute joint in its child frame: the angular part of Sᵢ."""
    qj = np.array([1.0, 0.0]) if jm.shortname() in _CIRCLE_JOINTS else np.zeros(1)
    axis = _joint_kinematics(jm, qj)[1][3:, 0]
    return np.asarray(axis / np.linalg.norm(axis))


def double_pendulum_parameters(robot: Robot) -> DoublePendulum:
    """The parameters of :func:`double_pendulum_closed_form`, read from a model of two revolute joints with
    parallel axes, joint 2 carried by joint 1 (``planar_double_pendulum``, ``planar_2r``, ...).

    In joint 1's frame at θ₁ = 0 (a its axis, d the unit projection of the gravity ``model.gravity`` on the
    plane normal to a, e = a × d): every vector p is reduced to its in-plane part p⊥ = p − (a·p) a, of length
    ‖p⊥‖ and direction atan2(e·p, d·p). l₁, φ₁₂ from the placement ¹P₂ of joint 2; r₁, φ₁ from the centre of
    mass c₁ (``inertias[1].lever``); r₂, φ₂ from ¹R₂ c₂; Iᵢ = aᵢᵀ I_cᵢ aᵢ (``inertias[i].inertia``, aᵢ joint
    i's axis in its frame); mᵢ = ``inertias[i].mass``; g = ‖g⊥‖ (if gravity is along the axes, d is any
    direction normal to a and g = 0).

    Raises:
        InvalidArgument: not two joints, joint 2 not carried by joint 1, axes not parallel (or antiparallel:
            flip one), or a non-zero armature (the closed form has no rotor inertia).
        UnsupportedJoint: a joint that is not revolute (prismatic, helical, spherical, ...).
    """
    model = robot.model
    if model.njoints != 3:
        raise InvalidArgument(
            f"double_pendulum_parameters: {robot.name!r} has {model.njoints - 1} joints, not 2"
        )
    for i in (1, 2):
        if model.joints[i].shortname() not in _REVOLUTE_JOINTS:
            raise _unsupported(model, i, "the double pendulum has two revolute joints")
    if model.parents[2] != 1:
        raise InvalidArgument(
            f"double_pendulum_parameters: joint {model.names[2]!r} of {robot.name!r} hangs on the universe, "
            f"not on joint {model.names[1]!r}"
        )
    a1, a2 = _revolute_axis(model.joints[1]), _revolute_axis(model.joints[2])
    P2 = model.jointPlacements[2]
    R12 = np.asarray(P2.rotation, dtype=float)
    if np.linalg.norm(R12 @ a2 - a1) > _PARALLEL_TOL:
        raise InvalidArgument(
            f"double_pendulum_parameters: the axes of {model.names[1]!r} and {model.names[2]!r} are not "
            f"parallel and equally oriented (joint 2's axis in joint 1's frame: {np.round(R12 @ a2, 6)}, "
            f"joint 1's: {np.round(a1, 6)}); the closed form is for a planar arm"
        )
    armature = np.asarray(model.armature, dtype=float)
    if np.any(armature != 0.0):
        raise InvalidArgument(
            f"double_pendulum_parameters: {robot.name!r} has an armature {armature}; the closed form has none"
        )
    g_local = np.asarray(model.jointPlacements[1].rotation, dtype=float).T @ np.asarray(model.gravity.linear)
    g_plane = g_local - (a1 @ g_local) * a1
    g = float(np.linalg.norm(g_plane))
    if g > 0.0:
        d = g_plane / g
    else:  # no gravity in the plane: any in-plane reference direction
        d = np.cross(a1, np.eye(3)[int(np.argmin(np.abs(a1)))])
        d /= np.linalg.norm(d)
    e = np.cross(a1, d)

    def polar(p: np.ndarray) -> tuple[float, float]:
        p = np.asarray(p, dtype=float)
        p = p - (a1 @ p) * a1
        return float(np.linalg.norm(p)), float(np.arctan2(e @ p, d @ p))

    I1, I2 = model.inertias[1], model.inertias[2]
    l1, phi12 = polar(P2.translation)
    r1, phi1 = polar(I1.lever)
    r2, phi2 = polar(R12 @ I2.lever)
    return DoublePendulum(
        m1=float(I1.mass),
        m2=float(I2.mass),
        l1=l1,
        r1=r1,
        r2=r2,
        I1=float(a1 @ I1.inertia @ a1),
        I2=float(a2 @ I2.inertia @ a2),
        g=g,
        phi1=phi1,
        phi12=phi12,
        phi2=phi2,
    )


def double_pendulum_angles(robot: Robot, q: Any) -> np.ndarray:
    """(θ₁, θ₂, …) [rad], shape ``(njoints − 1,)``, from the configuration of a model of revolute joints:
    atan2(sin, cos) of each continuous joint's (cos θ, sin θ) pair, qᵢ itself for a bounded one.

    Raises:
        UnsupportedJoint: a joint that is not revolute (a prismatic joint's qᵢ is a length, not an angle).
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q.
    """
    q = configuration(robot, q)
    model = robot.model
    angles = []
    for i in range(1, model.njoints):
        jm = model.joints[i]
        if jm.shortname() in _CIRCLE_JOINTS:
            angles.append(np.arctan2(q[jm.idx_q + 1], q[jm.idx_q]))
        elif jm.shortname() in _REVOLUTE_JOINTS:
            angles.append(q[jm.idx_q])
        else:
            raise _unsupported(model, i, "double_pendulum_angles reads one angle per revolute joint")
    return np.array(angles, dtype=float)


def double_pendulum_configuration(angles: Any) -> np.ndarray:
    """The model's q = (cos θ₁, sin θ₁, cos θ₂, sin θ₂), shape ``(4,)``, of the continuous-joint pendulum
    ``planar_double_pendulum`` from the angles (θ₁, θ₂) [rad]: the inverse of :func:`double_pendulum_angles`."""
    th = vector(angles, 2, "angles")
    return np.array([np.cos(th[0]), np.sin(th[0]), np.cos(th[1]), np.sin(th[1])])


def double_pendulum_closed_form(
    q_angles: Any,
    v: Any,
    a: Any,
    *,
    m1: float,
    m2: float,
    l1: float,
    r1: float,
    r2: float,
    I1: float,
    I2: float,
    g: float,
    phi1: float = 0.0,
    phi12: float = 0.0,
    phi2: float = 0.0,
) -> np.ndarray:
    """τ (2,) [N·m] of a planar arm of two revolute joints with parallel axes, by Euler–Lagrange in closed form.

    θ₁ is joint 1's angle, θ₂ joint 2's relative to link 1 (the model's joint angles,
    :func:`double_pendulum_angles`), v = (θ̇₁, θ̇₂) [rad/s], a = (θ̈₁, θ̈₂) [rad/s²]; the parameters are those
    of :class:`DoublePendulum` (``double_pendulum_parameters(robot)._asdict()`` reads them from a model).
    In the plane of motion, centre of mass 1 lies at r₁ from joint 1 in the direction ψ₁ = θ₁ + φ₁, joint 2
    at l₁ in the direction ψ₁₂ = θ₁ + φ₁₂ and centre of mass 2 at r₂ from joint 2 in the direction
    ψ₂ = θ₁ + θ₂ + φ₂ (directions from the downward vertical). With T = ½ q̇ᵀ M q̇ and
    V = −g (m₁ r₁ cos ψ₁ + m₂ (l₁ cos ψ₁₂ + r₂ cos ψ₂)), γ = φ₂ − φ₁₂ and h = m₂ l₁ r₂ sin(θ₂ + γ)::

        M₁₁ = I₁ + I₂ + m₁ r₁² + m₂ (l₁² + r₂² + 2 l₁ r₂ cos(θ₂ + γ))
        M₁₂ = I₂ + m₂ (r₂² + l₁ r₂ cos(θ₂ + γ)),   M₂₂ = I₂ + m₂ r₂²
        τ₁ = M₁₁ θ̈₁ + M₁₂ θ̈₂ − h (2 θ̇₁ θ̇₂ + θ̇₂²) + g (m₁ r₁ sin ψ₁ + m₂ l₁ sin ψ₁₂ + m₂ r₂ sin ψ₂)
        τ₂ = M₁₂ θ̈₁ + M₂₂ θ̈₂ + h θ̇₁² + g m₂ r₂ sin ψ₂

    The compound double pendulum of uniform rods hanging at θ = 0 is φ₁ = φ₁₂ = φ₂ = 0, r₁ = l₁/2,
    r₂ = l₂/2 (with the notes' axis about y and gravity −z, x = −l sin θ: the mirror image of the usual
    drawing, the same equations).

    Raises:
        DimensionError, NonFiniteInput: bad angles, v or a.
        InvalidArgument: a negative mass, length or inertia.
    """
    th, dth, ddth = vector(q_angles, 2, "q_angles"), vector(v, 2, "v"), vector(a, 2, "a")
    m1, m2 = scalar(m1, "m1", nonnegative=True), scalar(m2, "m2", nonnegative=True)
    l1 = scalar(l1, "l1", nonnegative=True)
    r1, r2 = scalar(r1, "r1", nonnegative=True), scalar(r2, "r2", nonnegative=True)
    I1, I2 = scalar(I1, "I1", nonnegative=True), scalar(I2, "I2", nonnegative=True)
    g = scalar(g, "g")
    phi1, phi12, phi2 = scalar(phi1, "phi1"), scalar(phi12, "phi12"), scalar(phi2, "phi2")
    rel = th[1] + phi2 - phi12
    c2, s2 = np.cos(rel), np.sin(rel)
    psi1, psi12, psi2 = th[0] + phi1, th[0] + phi12, th[0] + th[1] + phi2
    M11 = I1 + I2 + m1 * r1**2 + m2 * (l1**2 + r2**2 + 2 * l1 * r2 * c2)
    M12 = I2 + m2 * (r2**2 + l1 * r2 * c2)
    M22 = I2 + m2 * r2**2
    h = m2 * l1 * r2 * s2
    g2 = g * m2 * r2 * np.sin(psi2)
    tau1 = (
        M11 * ddth[0]
        + M12 * ddth[1]
        - h * (2 * dth[0] * dth[1] + dth[1] ** 2)
        + g * (m1 * r1 * np.sin(psi1) + m2 * l1 * np.sin(psi12))
        + g2
    )
    tau2 = M12 * ddth[0] + M22 * ddth[1] + h * dth[0] ** 2 + g2
    return np.array([tau1, tau2])
