"""Chapter 5 (§5.1–5.2) in plain numpy: Newton–Euler, RNEA, CRBA, ABA, Coriolis, energies, Lagrange.

Same names and signatures as :mod:`robokit.dynamics` where both exist. Nothing here calls a Pinocchio
algorithm: the ``pin.Model`` is only *read* — each body's mass mᵢ, centre of mass cᵢ (``inertias[i].lever``,
joint frame) and rotational inertia I_cᵢ about it (``inertias[i].inertia``), the joint placements ⁱ⁻¹Pᵢ, the
parents λ(i), the gravity g and the joints' types and index ranges. The joint models Kᵢ(qᵢ), Sᵢ come from
:mod:`robokit.textbook.kinematics`.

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
:func:`forward_dynamics` O(n d) + the O(n³) Cholesky solve.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg import cho_factor, cho_solve

from robokit._validate import configuration, scalar, tangent, vector
from robokit.errors import DimensionError, InvalidArgument, UnsupportedJoint
from robokit.textbook.kinematics import _adjoint, _inverse, _joint_kinematics, _placements, _skew

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "DoublePendulum",
    "articulated_body",
    "center_of_mass",
    "coriolis_matrix",
    "double_pendulum_angles",
    "double_pendulum_closed_form",
    "double_pendulum_configuration",
    "double_pendulum_parameters",
    "forward_dynamics",
    "gravity",
    "inverse_dynamics",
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

#: Step [rad or m] of the central differences of :func:`lagrange_equations` (≈ ε^{1/3}, ε = 2.2e-16).
LAGRANGE_STEP = 1e-5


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
        tree.X[i] = _adjoint(_inverse(lMi))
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


def _external_forces(model: pin.Model, fext: Sequence[Any] | np.ndarray | None) -> list[np.ndarray] | None:
    """``fext`` checked: one force [f; τ] per joint (index 0, the universe, included and ignored), each a
    ``(6,)`` array or a ``pin.Force``, in the joint's LOCAL frame (Pinocchio's fext)."""
    if fext is None:
        return None
    try:
        n = len(fext)
    except TypeError as exc:
        raise InvalidArgument(
            f"fext: expected a sequence of {model.njoints} forces (one per joint, universe included), "
            f"received {type(fext).__name__}"
        ) from exc
    if n != model.njoints:
        raise DimensionError("fext (one force per joint, universe included)", (model.njoints,), (n,))
    return [vector(getattr(f, "vector", f), 6, f"fext[{i}]") for i, f in enumerate(fext)]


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
    robot: Robot, q: Any, v: Any, a: Any, *, fext: Sequence[Any] | np.ndarray | None = None
) -> np.ndarray:
    """τ = RNEA(q, q̇, q̈) [N·m or N], shape ``(nv,)``: the recursive Newton–Euler algorithm (§5.1–5.2).

    Each body k obeys Newton's and Euler's equations of §5.1, m_k ẍ_k = f_k and
    I_k ω̇_k + ω_k × I_k ω_k = τ_k, written at its centre of mass. In the body frame (the only frame where
    I_k is constant) the linear acceleration of the body-fixed point is v̇ + ω × v, so Newton's equation reads
    m (v̇ + ω × v) = f: the notes omit this ω × m v term (erratum in :mod:`robokit.errata.chapter5`,
    ``printed_newton_body`` / ``corrected_newton_body``).
    Moved to the joint origin, both equations become one spatial equation, f = I a + ν ×* I ν, which is what
    the recursion below uses, in two passes over the tree (λ = λ(i) the parent, q̇ᵢ, q̈ᵢ joint i's slices):

    forward, i = 1 … n (v₀ = 0, a₀ = −g: gravity enters as a fictitious upward base acceleration)::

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
        fext: optional external forces, one ``(6,)`` [f [N]; τ [N·m]] (or ``pin.Force``) per joint, in the
            joint's LOCAL frame, the universe's entry (index 0) ignored — Pinocchio's ``fext``.

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: bad q, v, a or fext.
        UnsupportedJoint: a joint with a q-dependent Sᵢ.
    """
    q = configuration(robot, q)
    v, a = tangent(robot, v), tangent(robot, a, "a")
    forces = _external_forces(robot.model, fext)
    return _rnea(_tree(robot, q), v, a, forces)


def nonlinear_effects(robot: Robot, q: Any, v: Any) -> np.ndarray:
    """nle(q, q̇) = C(q, q̇) q̇ + G(q) = RNEA(q, q̇, 0), shape ``(nv,)`` (§5.2)."""
    q, v = configuration(robot, q), tangent(robot, v)
    return _rnea(_tree(robot, q), v, np.zeros(robot.model.nv), None)


def gravity(robot: Robot, q: Any) -> np.ndarray:
    """G(q) = RNEA(q, 0, 0), shape ``(nv,)`` (§5.2): the torques that hold the robot still."""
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
    """M(q), shape ``(nv, nv)``, full symmetric positive definite: the composite rigid body algorithm (§5.2).

    Backward pass, the inertia of the subtree rooted at i in frame i:  Iᶜᵢ = Iᵢ + Σ_{children c} ᶜX_iᵀ Iᶜ_c ᶜX_i.
    Then M_ii = Sᵢᵀ Iᶜᵢ Sᵢ and, walking from i down to the root with F ← ʲX_λᵀ F (F = Iᶜᵢ Sᵢ first),
    M_ji = Sⱼᵀ F = M_ijᵀ for every ancestor j; the other blocks are zero. O(n d), d the depth of the tree.
    """
    q = configuration(robot, q)
    return _crba(_tree(robot, q), robot.model.nv)


def coriolis_matrix(robot: Robot, q: Any, v: Any) -> np.ndarray:
    """C(q, q̇), shape ``(nv, nv)``, with C q̇ = nle − G and Ṁ − 2C skew-symmetric (§5.2).

    Exact construction (no finite differences; equal to the matrix of the Christoffel symbols of M and to
    Pinocchio's ``computeCoriolisMatrix`` to rounding, ~1e-13 relative), from the factorisation of Echeandia &
    Wensing (2021). Everything in world coordinates: J_b = [Ad(⁰Mⱼ) Sⱼ]_{j ⪯ b} the Jacobian of body b,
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
        Xo = _adjoint(_inverse(oMi[i]))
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


def forward_dynamics(
    robot: Robot, q: Any, v: Any, tau: Any, *, fext: Sequence[Any] | np.ndarray | None = None
) -> np.ndarray:
    """q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q) + Σ Jᵀ fᵉˣᵗ), shape ``(nv,)`` [rad/s² or m/s²]: the naive route of §5.2.

    Builds M with the CRBA and the bias τ₀ = RNEA(q, q̇, 0, fᵉˣᵗ), then solves the dense system
    M q̈ = τ − τ₀ by a Cholesky factorisation (M is symmetric positive definite): O(n³) for the solve, the
    cost the notes contrast with the O(n) articulated body algorithm (:func:`articulated_body`).
    """
    q, v, tau = configuration(robot, q), tangent(robot, v), tangent(robot, tau, "tau")
    forces = _external_forces(robot.model, fext)
    tree = _tree(robot, q)
    nv = robot.model.nv
    bias = _rnea(tree, v, np.zeros(nv), forces)
    return np.asarray(cho_solve(cho_factor(_crba(tree, nv)), tau - bias))


def articulated_body(
    robot: Robot, q: Any, v: Any, tau: Any, *, fext: Sequence[Any] | np.ndarray | None = None
) -> np.ndarray:
    """q̈ = ABA(q, q̇, τ), shape ``(nv,)``: Featherstone's articulated body algorithm, O(n) (§5.2).

    Three passes over the tree (λ the parent, Sᵢ constant):

    1. forward — velocities and bias terms:  vᵢ = ⁱX_λ v_λ + Sᵢ q̇ᵢ,  cᵢ = vᵢ × Sᵢ q̇ᵢ,
       Iᴬᵢ = Iᵢ,  pᴬᵢ = vᵢ ×* Iᵢ vᵢ − fᵢᵉˣᵗ;
    2. backward — articulated inertias: Uᵢ = Iᴬᵢ Sᵢ, Dᵢ = Sᵢᵀ Uᵢ, uᵢ = τᵢ − Sᵢᵀ pᴬᵢ, and the parent receives
       Iᴬ_λ += ⁱX_λᵀ (Iᴬᵢ − Uᵢ Dᵢ⁻¹ Uᵢᵀ) ⁱX_λ,  pᴬ_λ += ⁱX_λᵀ (pᴬᵢ + Iᵃᵢ cᵢ + Uᵢ Dᵢ⁻¹ uᵢ) (Iᵃᵢ the bracket);
    3. forward — accelerations (a₀ = −g):  a′ = ⁱX_λ a_λ + cᵢ,  q̈ᵢ = Dᵢ⁻¹ (uᵢ − Uᵢᵀ a′),  aᵢ = a′ + Sᵢ q̈ᵢ.

    Dᵢ is nvᵢ × nvᵢ (6 × 6 for a free-flyer): each joint costs a constant, whatever the size of the robot.
    """
    q, v, tau = configuration(robot, q), tangent(robot, v), tangent(robot, tau, "tau")
    forces = _external_forces(robot.model, fext)
    tree = _tree(robot, q)
    parents, n = tree.parents, len(tree.parents)
    vel, c = [np.zeros(6)] * n, [np.zeros(6)] * n
    IA = [I.copy() for I in tree.I]
    pA = [np.zeros(6)] * n
    for i in range(1, n):
        vJ = tree.S[i] @ v[tree.cols[i]]
        vel[i] = tree.X[i] @ vel[parents[i]] + vJ
        c[i] = _motion_cross(vel[i]) @ vJ
        pA[i] = _force_cross(vel[i]) @ tree.I[i] @ vel[i]
        if forces is not None:
            pA[i] = pA[i] - forces[i]
    U, Dinv, u = [np.zeros((6, 0))] * n, [np.zeros((0, 0))] * n, [np.zeros(0)] * n
    for i in range(n - 1, 0, -1):
        S = tree.S[i]
        U[i] = IA[i] @ S
        Dinv[i] = np.linalg.inv(S.T @ U[i] + np.diag(tree.armature[tree.cols[i]]))
        u[i] = tau[tree.cols[i]] - S.T @ pA[i]
        lam = parents[i]
        if lam > 0:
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


# -- energies and centre of mass ---------------------------------------------------------------------------


def kinetic_energy(robot: Robot, q: Any, v: Any) -> float:
    """T = ½ Σᵢ vᵢᵀ Iᵢ vᵢ = ½ q̇ᵀ M(q) q̇ [J], vᵢ the body twists of the forward pass."""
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
    manifold, (f(q ⊕ h eₖ) − f(q ⊖ h eₖ)) / 2h with h = ``LAGRANGE_STEP`` = 1e-5: truncation O(h²) and
    rounding ε |f| / h, both ≈ 1e-11 relative; measured against RNEA on the planar arms and on a tree of the
    other vector-space joints: ≤ 1e-10 relative (h = 1e-4: 2e-9, h = 1e-6: 1e-9).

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
        q_plus, q_minus = _retract(robot, q, k, h), _retract(robot, q, k, -h)
        dM[k] = (_lagrange_mass_matrix(robot, q_plus) - _lagrange_mass_matrix(robot, q_minus)) / (2 * h)
        dV[k] = (potential_energy(robot, q_plus) - potential_energy(robot, q_minus)) / (2 * h)
    Mdot = np.einsum("kij,k->ij", dM, v)
    dT_dq = 0.5 * np.einsum("i,kij,j->k", v, dM, v)
    return np.asarray(M @ a + Mdot @ v - dT_dq + dV)


# -- the compound double pendulum in closed form -------------------------------------------------------------


class DoublePendulum(NamedTuple):
    """Parameters of the compound double pendulum: masses [kg], lengths [m] (centre of mass at mid-length),
    inertias about the centres of mass and the joint axis [kg·m²], gravity [m/s²]."""

    m1: float
    m2: float
    l1: float
    l2: float
    I1: float
    I2: float
    g: float


def double_pendulum_parameters(robot: Robot) -> DoublePendulum:
    """The closed form's parameters read from a two-joint model like ``robokit.load("planar_double_pendulum")``:
    mᵢ = ``inertias[i].mass``, Iᵢ = the (y, y) entry of ``inertias[i].inertia``, l₁ = ‖¹P₂‖ (the placement of
    joint 2 on link 1), l₂ = 2 ‖c₂‖ (centre of mass at mid-length), g = ‖``model.gravity.linear``‖."""
    model = robot.model
    if model.njoints != 3:
        raise InvalidArgument(
            f"double_pendulum_parameters: {robot.name!r} has {model.njoints - 1} joints, not 2"
        )
    I1, I2 = model.inertias[1], model.inertias[2]
    return DoublePendulum(
        m1=float(I1.mass),
        m2=float(I2.mass),
        l1=float(np.linalg.norm(model.jointPlacements[2].translation)),
        l2=float(2.0 * np.linalg.norm(I2.lever)),
        I1=float(I1.inertia[1, 1]),
        I2=float(I2.inertia[1, 1]),
        g=float(np.linalg.norm(model.gravity.linear)),
    )


def double_pendulum_angles(robot: Robot, q: Any) -> np.ndarray:
    """(θ₁, θ₂) [rad] from the model's configuration: atan2(sin, cos) of each continuous joint's
    (cos θ, sin θ) pair, or qᵢ itself for a bounded revolute joint; shape ``(njoints − 1,)``."""
    q = configuration(robot, q)
    model = robot.model
    angles = []
    for i in range(1, model.njoints):
        jm = model.joints[i]
        if jm.shortname() in _CIRCLE_JOINTS:
            angles.append(np.arctan2(q[jm.idx_q + 1], q[jm.idx_q]))
        elif jm.nq == 1 and jm.shortname() in _VECTOR_SPACE_JOINTS:
            angles.append(q[jm.idx_q])
        else:
            raise _unsupported(model, i, "double_pendulum_angles reads one angle per joint")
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
    l2: float,
    I1: float,
    I2: float,
    g: float,
) -> np.ndarray:
    """τ (2,) [N·m] of the compound double pendulum (two rods, joints about y, θ = 0 hanging along −z).

    θ₁ is the angle of rod 1 from the downward vertical, θ₂ that of rod 2 relative to rod 1 (the model's
    joint angles, :func:`double_pendulum_angles`); the centres of mass sit at l₁/2 and l₂/2. From
    T = ½ q̇ᵀ M q̇ and V = −m₁ g (l₁/2) cos θ₁ − m₂ g (l₁ cos θ₁ + (l₂/2) cos(θ₁ + θ₂)), with
    r₁ = l₁/2, r₂ = l₂/2 and h = m₂ l₁ r₂ sin θ₂::

        M₁₁ = I₁ + I₂ + m₁ r₁² + m₂ (l₁² + r₂² + 2 l₁ r₂ cos θ₂)
        M₁₂ = I₂ + m₂ (r₂² + l₁ r₂ cos θ₂),   M₂₂ = I₂ + m₂ r₂²
        τ₁ = M₁₁ θ̈₁ + M₁₂ θ̈₂ − h (2 θ̇₁ θ̇₂ + θ̇₂²) + (m₁ r₁ + m₂ l₁) g sin θ₁ + m₂ r₂ g sin(θ₁ + θ₂)
        τ₂ = M₁₂ θ̈₁ + M₂₂ θ̈₂ + h θ̇₁² + m₂ r₂ g sin(θ₁ + θ₂)

    (x = −l sin θ with this axis, the mirror image of the usual drawing: the equations are the same.)
    ``double_pendulum_closed_form(θ, θ̇, θ̈, **double_pendulum_parameters(robot)._asdict())`` reads the
    parameters from the model.
    """
    th, dth, ddth = vector(q_angles, 2, "q_angles"), vector(v, 2, "v"), vector(a, 2, "a")
    m1, m2 = scalar(m1, "m1", nonnegative=True), scalar(m2, "m2", nonnegative=True)
    l1, l2 = scalar(l1, "l1", nonnegative=True), scalar(l2, "l2", nonnegative=True)
    I1, I2 = scalar(I1, "I1", nonnegative=True), scalar(I2, "I2", nonnegative=True)
    g = scalar(g, "g")
    r1, r2 = l1 / 2, l2 / 2
    c2, s2 = np.cos(th[1]), np.sin(th[1])
    s1, s12 = np.sin(th[0]), np.sin(th[0] + th[1])
    M11 = I1 + I2 + m1 * r1**2 + m2 * (l1**2 + r2**2 + 2 * l1 * r2 * c2)
    M12 = I2 + m2 * (r2**2 + l1 * r2 * c2)
    M22 = I2 + m2 * r2**2
    h = m2 * l1 * r2 * s2
    tau1 = (
        M11 * ddth[0]
        + M12 * ddth[1]
        - h * (2 * dth[0] * dth[1] + dth[1] ** 2)
        + (m1 * r1 + m2 * l1) * g * s1
        + m2 * r2 * g * s12
    )
    tau2 = M12 * ddth[0] + M22 * ddth[1] + h * dth[0] ** 2 + m2 * r2 * g * s12
    return np.array([tau1, tau2])
