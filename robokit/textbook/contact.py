"""Chapter 5 (§5.3–5.5) in plain numpy: contact Jacobian J_c, drift γ_c, Delassus G_c, and the soft, rigid
bilateral and rigid unilateral (NCP) contact models.

Same names and signatures as :mod:`robokit.contact`; each function returns a
:class:`robokit.results.ContactSolution` (the solvers) or numpy arrays. The contacts are
:class:`robokit._conventions.Contact` objects, with the conventions every layer shares:

- a point contact (3 rows) constrains the point C = ``frame`` ∘ ``placement``; its rows are
  J_c = R_cᵀ (J_C − J_O), J_C the 3 × nv linear Jacobian of the point C with world axes, J_O that of the point
  of the other side coincident with C (zero for the world), R_c = [t₁ t₂ n] =
  :func:`robokit._conventions.contact_rotation` (``normal``), so that
  λ = [λ_t1, λ_t2, λ_n] and λ_n > 0 pushes ``frame``'s body along +n;
- a frame contact (6 rows, a weld) has J_c = the LOCAL 6 × nv Jacobian of C minus, for a body–body contact,
  the motion of ``other`` expressed at C; λ = [f; τ] in C's axes;
- γ_c = J̇_c q̇, so that J_c q̈ + γ_c = d/dt (J_c q̇) (with R_c held fixed): for a point, R_cᵀ times the
  classical acceleration of C at q̈ = 0 minus that of the other side's coincident point (which slides with C,
  hence a term ω_O × (ṗ_C − v_O)); for a frame, the LOCAL spatial
  acceleration of C at q̈ = 0 minus that of ``other``, plus the transport term of the relative velocity
  (zero when the weld holds). The anchor enters only the position error e (Baumgarte's correction).

The equation of motion is that of §5.2, M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + J_cᵀ λ, with the free acceleration
q̈_f = M⁻¹(τ − C q̇ − G) (the ABA of :mod:`robokit.textbook.dynamics`), the Delassus matrix
G_c = J_c M⁻¹ J_cᵀ and the free contact acceleration a_{c,f} = J_c q̈_f + γ_c (§5.4.2).

Nothing here calls a Pinocchio algorithm: the kinematics (⁰Mᵢ, Sᵢ) are those of
:mod:`robokit.textbook.kinematics`, the mass matrix (CRBA), the ABA and the RNEA those of
:mod:`robokit.textbook.dynamics`. The Cholesky factorisation of §5.4.3 is written out for the tree
(M = LᵀL in reverse topological order, no fill-in, [Featherstone 2008] §6.5); the NCP of §5.5.1 is solved by
projected Gauss–Seidel on its De Saxcé fixed point [De Saxcé, Feng 1998] with the exact projection onto the
second-order (Coulomb) cone [Acary, Brogliato 2008].

Only joints whose motion subspace Sᵢ is constant in the child frame have a drift here (revolute, prismatic,
helical, spherical, planar, translation, free-flyer:
:data:`robokit.textbook.dynamics.CONSTANT_SUBSPACE_JOINTS`).

Cost, n = nv, d the depth of the tree, m the rows of J_c: J_c and γ_c O(n d); the tree Cholesky O(n d²);
G_c by it O(m n d + m² n) against O(n³ + m n²) for the dense route (M⁻¹ by a dense solve).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from robokit import _validate
from robokit._conventions import Contact, contact_residuals
from robokit.errors import InvalidArgument, UnsupportedJoint
from robokit.results import ContactSolution, FreeMotion
from robokit.textbook.dynamics import (
    CONSTANT_SUBSPACE_JOINTS,
    SINGULAR_PIVOT,
    _motion_cross,
    _singular_mass_matrix,
    forward_dynamics,
    inverse_dynamics,
    mass_matrix,
)
from robokit.textbook.kinematics import _joint_kinematics
from robokit.textbook.spatial import _adjoint, _log6, _se3_inverse, _skew

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = [
    "FreeMotion",
    "bilateral",
    "contact_velocity",
    "delassus",
    "drift",
    "free_acceleration",
    "gap",
    "jacobian",
    "position_error",
    "soft",
    "unilateral",
]

#: Methods of :func:`delassus`, :func:`bilateral` and solvers of :func:`unilateral` in this layer (the fast
#: path adds Pinocchio's and ProxSuite's).
DELASSUS_METHODS = ("cholesky", "dense")
BILATERAL_METHODS = ("kkt", "schur")
UNILATERAL_SOLVERS = ("pgs",)

#: Default proximal weight ρ of a redundant bilateral solve, relative to the largest diagonal entry of G_c (the
#: fast path's value): each proximal step contracts the error by ρ/(ρ + g) on an eigenvalue g of G_c, and K(q)
#: with −ρI in its corner stays well conditioned (cond ≈ ‖G_c‖/ρ, rounding ~1e-16/ρ in λ).
PROXIMAL_WEIGHT = 1e-4
#: Singular values of J_c below this fraction of the largest make J_c rank-deficient (redundant contacts).
RANK_TOLERANCE = 1e-9
#: A proximal bilateral solve stops when ‖J_c q̈ + γ_c + Baumgarte‖∞ ≤ this · max(1, ‖a_{c,f}‖∞, ‖rhs‖∞).
BILATERAL_TOLERANCE = 1e-13
#: Proximal iterations of a redundant bilateral solve (each is one solve with the factorised K_ρ).
PROXIMAL_ITERATIONS = 100


# -- the kinematics of the contacts --------------------------------------------------------------------------


class _Pass(NamedTuple):
    """One forward pass over the tree (§3.2): everything with world axes, about the world origin."""

    oMi: list[np.ndarray]  # ⁰Mᵢ (4×4)
    S0: list[np.ndarray]  # Ad(⁰Mᵢ) Sᵢ (6×nvᵢ): joint i's columns of the world Jacobian ⁰J
    nu: list[np.ndarray]  # ν⁰ᵢ (6,): spatial twist of body i
    alpha: list[np.ndarray]  # α⁰ᵢ (6,): spatial acceleration of body i at q̈ = 0 (no gravity)


def _forward_pass(robot: Robot, q: np.ndarray, v: np.ndarray | None) -> _Pass:
    """⁰Mᵢ = ⁰M_λ ⁱ⁻¹Pᵢ Kᵢ(qᵢ) (§3.2.1), ⁰Sᵢ = Ad(⁰Mᵢ) Sᵢ (§3.2.2), and with ``v``::

    ν⁰ᵢ = ν⁰_λ + ⁰Sᵢ q̇ᵢ,   α⁰ᵢ = α⁰_λ + ν⁰ᵢ × ⁰Sᵢ q̇ᵢ   (α⁰₀ = 0, q̈ = 0)

    since d/dt Ad(⁰Mᵢ) x = ν⁰ᵢ × Ad(⁰Mᵢ) x for a constant Sᵢ: α⁰ᵢ is ⁰J̇ᵢ q̇, the bias of the spatial
    acceleration [Featherstone 2008, ch. 5], here without the fictitious gravity acceleration of the RNEA.
    """
    model = robot.model
    n = model.njoints
    zero = np.zeros(6)
    oMi, S0 = [np.eye(4)] * n, [np.zeros((6, 0))] * n
    nu, alpha = [zero] * n, [zero] * n
    for i in range(1, n):
        jm = model.joints[i]
        if v is not None and jm.shortname() not in CONSTANT_SUBSPACE_JOINTS:
            raise UnsupportedJoint(
                f"robokit.textbook.contact: joint {model.names[i]!r} is a {jm.shortname()}: its Sᵢ "
                "depends on qᵢ (the bias Ṡᵢ q̇ᵢ of γ_c is not implemented here); use robokit.contact instead"
            )
        K, S = _joint_kinematics(jm, q[jm.idx_q : jm.idx_q + jm.nq])
        lam = model.parents[i]
        oMi[i] = oMi[lam] @ model.jointPlacements[i].homogeneous @ K
        S0[i] = _adjoint(oMi[i]) @ S
        if v is not None:
            vJ = S0[i] @ v[jm.idx_v : jm.idx_v + jm.nv]
            nu[i] = nu[lam] + vJ
            alpha[i] = alpha[lam] + _motion_cross(nu[i]) @ vJ
    return _Pass(oMi, S0, nu, alpha)


def _world_jacobian(robot: Robot, fp: _Pass, joint: int) -> np.ndarray:
    """⁰J of the body of ``joint`` (6×nv): the columns ⁰Sⱼ of the joints j that carry it, zero elsewhere
    (the spatial Jacobian of :func:`robokit.textbook.kinematics.frame_jacobian`, ``"world"``)."""
    model = robot.model
    J = np.zeros((6, model.nv))
    while joint > 0:
        jm = model.joints[joint]
        J[:, jm.idx_v : jm.idx_v + jm.nv] = fp.S0[joint]
        joint = model.parents[joint]
    return J


class _Side(NamedTuple):
    """A contact read at q: C on joint ``joint``, the other side on joint ``other`` (0: the world)."""

    contact: Contact
    joint: int
    oMc: np.ndarray  # ⁰M_C (4×4)
    other: int
    oMa: np.ndarray  # where the other side holds C, in the world (4×4): the anchor, or ⁰M_C itself


def _sides(robot: Robot, fp: _Pass, contacts: tuple[Contact, ...]) -> list[_Side]:
    model = robot.model
    out = []
    for c in contacts:
        fr = model.frames[robot.frame_id(c.frame)]
        oMc = fp.oMi[fr.parentJoint] @ fr.placement.homogeneous @ c.placement.homogeneous
        other, oMo = 0, np.eye(4)
        if c.other is not None:
            fo = model.frames[robot.frame_id(c.other)]
            other, oMo = fo.parentJoint, fp.oMi[fo.parentJoint] @ fo.placement.homogeneous
            if other == fr.parentJoint:
                raise InvalidArgument(
                    f"contact {c.name or c.frame!r}: its frame and its other side {c.other!r} are on the "
                    "same joint, so they cannot move relative to each other"
                )
        oMa = oMc if c.anchor is None else oMo @ c.anchor.homogeneous
        out.append(_Side(c, fr.parentJoint, oMc, other, oMa))
    return out


def _point_jacobian(J0: np.ndarray, p: np.ndarray) -> np.ndarray:
    """3×nv: ṗ = v⁰ + ω × p = (⁰J_lin − [p]ₓ ⁰J_ang) q̇ for the point p fixed on the body of ⁰J."""
    return J0[:3] - _skew(p) @ J0[3:]


def _point_acceleration(fp: _Pass, joint: int, p: np.ndarray) -> np.ndarray:
    """Classical acceleration p̈ of the point p fixed on body ``joint`` at q̈ = 0 (3,):
    p̈ = α_lin + α_ang × p + ω × ṗ with ṗ = v⁰ + ω × p (ν⁰ = [v⁰; ω], α⁰ the spatial acceleration)."""
    if joint == 0:
        return np.zeros(3)
    nu, alpha = fp.nu[joint], fp.alpha[joint]
    w = nu[3:]
    pdot = nu[:3] + np.cross(w, p)
    return alpha[:3] + np.cross(alpha[3:], p) + np.cross(w, pdot)


def _rows(robot: Robot, fp: _Pass, side: _Side) -> np.ndarray:
    """The contact's rows of J_c (3 or 6 × nv)."""
    J1 = _world_jacobian(robot, fp, side.joint)
    J2 = _world_jacobian(robot, fp, side.other) if side.other > 0 else None
    if side.contact.kind == "point":
        R = side.contact.rotation
        J = _point_jacobian(J1, side.oMc[:3, 3])
        if J2 is not None:  # the other body's point coincident with C
            J = J - _point_jacobian(J2, side.oMc[:3, 3])
        return R.T @ J
    X = _adjoint(_se3_inverse(side.oMc))  # motion at the world origin → at C, in C's axes
    return X @ (J1 if J2 is None else J1 - J2)


def _drift_rows(fp: _Pass, side: _Side) -> np.ndarray:
    """The contact's entries of γ_c = J̇_c q̇ (3 or 6)."""
    if side.contact.kind == "point":
        p = side.oMc[:3, 3]
        a = _point_acceleration(fp, side.joint, p)
        if side.other > 0:
            # d/dt v_O(p_C(t)) with v_O(p) = v⁰_O + ω_O × p: the material acceleration of the point of O
            # at p_C plus ω_O × (ṗ_C − v_O(p_C)), since the coincident point slides with C
            nu1, nu2 = fp.nu[side.joint], fp.nu[side.other]
            w2 = nu2[3:]
            slip = nu1[:3] + np.cross(nu1[3:], p) - nu2[:3] - np.cross(w2, p)
            a = a - _point_acceleration(fp, side.other, p) - np.cross(w2, slip)
        return side.contact.rotation.T @ a
    X = _adjoint(_se3_inverse(side.oMc))
    gamma = X @ fp.alpha[side.joint]
    if side.other > 0:
        # d/dt (X ν₁ − X ν₂) with X = Ad(⁰M_C)⁻¹ moving with body 1: X α₁ − X α₂ + (ν₁ᶜ − ν₂ᶜ) × ν₂ᶜ,
        # ν₁ᶜ = X ν₁, ν₂ᶜ = X ν₂ (the transport term vanishes when the weld holds, ν₁ᶜ = ν₂ᶜ)
        nu1, nu2 = X @ fp.nu[side.joint], X @ fp.nu[side.other]
        gamma = gamma - X @ fp.alpha[side.other] + _motion_cross(nu1 - nu2) @ nu2
    return gamma


def _error_rows(side: _Side) -> np.ndarray:
    """The contact's entries of the position error e: R_cᵀ(p_C − p_anchor) or log6(⁰M_A⁻¹ ⁰M_C)."""
    c = side.contact
    if c.anchor is None:
        return np.zeros(c.size)
    if c.kind == "point":
        return c.rotation.T @ (side.oMc[:3, 3] - side.oMa[:3, 3])
    aMc = _se3_inverse(side.oMa) @ side.oMc
    return _log6(aMc[:3, :3], aMc[:3, 3])


# -- validation ----------------------------------------------------------------------------------------------


def _contacts(robot: Robot, contacts: Any, mu: float | None = None) -> tuple[Contact, ...]:
    """``contacts`` as a non-empty tuple of Contact whose frames exist (each point contact given ``mu`` if it
    has none)."""
    if isinstance(contacts, Contact):
        contacts = (contacts,)
    if isinstance(contacts, (str, bytes)) or not isinstance(contacts, Sequence):
        raise InvalidArgument(
            f"contacts: expected a sequence of robokit.contact.Contact, received {type(contacts).__name__}"
        )
    if len(contacts) == 0:
        raise InvalidArgument("contacts: expected at least one Contact, received an empty sequence")
    out = []
    for k, c in enumerate(contacts):
        if not isinstance(c, Contact):
            raise InvalidArgument(
                f"contacts[{k}]: expected a robokit.contact.Contact, received {type(c).__name__}"
            )
        robot.frame_id(c.frame)  # FrameNotFound for an unknown frame
        if c.other is not None:
            robot.frame_id(c.other)
        out.append(c.with_friction(mu))
    return tuple(out)


def _state(robot: Robot, q: Any, v: Any = None, tau: Any = None) -> tuple[np.ndarray, ...]:
    out = [_validate.configuration(robot, q)]
    if v is not None:
        out.append(_validate.tangent(robot, v))
    if tau is not None:
        out.append(_validate.tangent(robot, tau, "tau"))
    return tuple(out)


def _time_step(dt: Any) -> float | None:
    return None if dt is None else _validate.scalar(dt, "dt", positive=True)


# -- §5.4.2: J_c, γ_c, the position error --------------------------------------------------------------------


def jacobian(robot: Robot, q: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """J_c(q) ``(m, nv)``: the rows of every contact stacked in order, each in its contact frame (§5.4.1: the
    Jacobian of the contact function c(q), J_c q̇ = ċ).

    Point contact: R_cᵀ (J_C − J_O), J_C = ⁰J_lin − [p_C]ₓ ⁰J_ang the linear Jacobian of the point C with
    world axes (⁰J the spatial Jacobian of its body, [Murray, Li, Sastry 1994] §3.4, as in
    :func:`robokit.textbook.kinematics.frame_jacobian`), J_O the same for the other body's point at p_C. Frame
    contact: Ad(⁰M_C)⁻¹ (⁰J₁ − ⁰J₂), the LOCAL Jacobian of C minus the other body's motion at C.

    Raises:
        InvalidArgument: ``contacts`` empty or not Contacts, a contact whose frame and other side are on the
        same joint. FrameNotFound: an unknown frame. DimensionError, NonFiniteInput, InvalidConfiguration: a
        bad q.
    """
    (q,) = _state(robot, q)
    cs = _contacts(robot, contacts)
    fp = _forward_pass(robot, q, None)
    return np.vstack([_rows(robot, fp, s) for s in _sides(robot, fp, cs)])


def drift(robot: Robot, q: Any, v: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """γ_c(q, q̇) = J̇_c q̇ ``(m,)`` (the term of (5.4.2) and (5.4.4)): J_c q̈ + γ_c = d/dt (J_c q̇).

    Point contact: R_cᵀ (p̈_C − p̈_O − ω_O × (ṗ_C − ṗ_O)) at q̈ = 0, p̈ = α_lin + α_ang × p + ω × (v⁰ + ω × p)
    the classical acceleration of a point fixed on its body (α⁰ = ⁰J̇ q̇, :func:`_forward_pass`), O the other
    body's point coincident with C (it slides with C: the last term; zero for the world). Frame contact:
    X α₁ − X α₂ + (X ν₁ − X ν₂) × X ν₂ with X = Ad(⁰M_C)⁻¹ (the LOCAL spatial acceleration of C at q̈ = 0
    minus the other body's, and the transport of the relative twist, zero for the world).

    Raises:
        UnsupportedJoint: a joint with a q-dependent Sᵢ. Otherwise as :func:`jacobian`, and a bad v.
    """
    q, v = _state(robot, q, v)
    cs = _contacts(robot, contacts)
    fp = _forward_pass(robot, q, v)
    return np.concatenate([_drift_rows(fp, s) for s in _sides(robot, fp, cs)])


def contact_velocity(robot: Robot, q: Any, v: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """J_c(q) q̇ ``(m,)``: the velocity of each contact relative to the other side, in its contact frame."""
    q, v = _state(robot, q, v)
    return jacobian(robot, q, contacts) @ v


def position_error(robot: Robot, q: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """e ``(m,)``, the error Baumgarte's correction drives to 0 (§5.4): R_cᵀ (p_C − p_anchor) for a point
    contact, log6(⁰M_A⁻¹ ⁰M_C) = [v; ω] for a frame contact (§2.6.3, A the anchor's world placement); zero for
    a contact without anchor (it is where it is held)."""
    (q,) = _state(robot, q)
    cs = _contacts(robot, contacts)
    fp = _forward_pass(robot, q, None)
    return np.concatenate([_error_rows(s) for s in _sides(robot, fp, cs)])


def gap(robot: Robot, q: Any, contacts: Sequence[Contact]) -> np.ndarray:
    """Signed normal distance [m] of each point contact ``(k,)`` (frame contacts are skipped), < 0 when
    penetrating: e_n, the normal entry of :func:`position_error`, with an anchor; −``penetration`` without.

    Raises:
        InvalidArgument: no point contact among ``contacts``; otherwise as :func:`jacobian`.
    """
    (q,) = _state(robot, q)
    cs = _contacts(robot, contacts)
    if all(c.kind != "point" for c in cs):
        raise InvalidArgument("gap: expected at least one point contact (frame contacts have no normal)")
    fp = _forward_pass(robot, q, None)
    return np.array(
        [
            _error_rows(s)[2] if s.contact.anchor is not None else -s.contact.penetration
            for s in _sides(robot, fp, cs)
            if s.contact.kind == "point"
        ],
        dtype=float,
    )


# -- §5.4.3: the Delassus matrix, by the tree's Cholesky factorisation ---------------------------------------


def _dof_parents(robot: Robot) -> list[int]:
    """λ(k) for each velocity coordinate k (−1: none): the previous coordinate of the same joint, else the
    last coordinate of the parent joint — the expanded parent array of [Featherstone 2008] §6.5, with which
    M(q) has M_kj = 0 unless one of k, j is an ancestor of the other."""
    model = robot.model
    parent = [-1] * model.nv
    for i in range(1, model.njoints):
        jm = model.joints[i]
        lam = model.parents[i]
        last = model.joints[lam].idx_v + model.joints[lam].nv - 1 if lam > 0 else -1
        for r in range(jm.nv):
            parent[jm.idx_v + r] = last if r == 0 else jm.idx_v + r - 1
    return parent


def _ancestors(parent: list[int]) -> list[np.ndarray]:
    """For each coordinate k, its ancestors λ(k), λ(λ(k)), … in increasing order (the path to the root)."""
    out: list[np.ndarray] = []
    for k in range(len(parent)):
        lam = parent[k]
        out.append(np.append(out[lam], lam) if lam >= 0 else np.zeros(0, dtype=int))
    return out


def _tree_cholesky(robot: Robot, M: np.ndarray, ancestors: list[np.ndarray]) -> np.ndarray:
    """L lower-triangular with M = Lᵀ L and the sparsity of M (no fill-in): the LTL factorisation of
    [Featherstone 2008] §6.5, eliminating from the leaves (k = n−1 … 0, reverse topological order), with
    a = the ancestors of k::

        L_kk = √H_kk;   H_ka ← H_ka / L_kk;   H_ij ← H_ij − H_ki H_kj  for i, j ∈ a, j ⪯ i

    Coordinate k only touches the rows and columns of its ancestors (written here as one update of the
    a × a block's lower triangle): O(n d²) with d the depth of the tree, against O(n³) for a dense
    Cholesky; on a serial chain (d = n) it is no cheaper, on a legged robot (d ≈ 6 + a leg) it is.

    Raises:
        SingularMassMatrix: a pivot H_kk ≤ ``SINGULAR_PIVOT`` · M_kk.
    """
    H = np.tril(M).astype(float)
    for k in range(M.shape[0] - 1, -1, -1):
        if not H[k, k] > SINGULAR_PIVOT * M[k, k]:
            raise _singular_mass_matrix(robot, M, "delassus")
        H[k, k] = math.sqrt(H[k, k])
        a = ancestors[k]
        if a.size:
            H[k, a] /= H[k, k]
            l_ka = H[k, a]
            H[np.ix_(a, a)] -= np.tril(np.outer(l_ka, l_ka))
    return H


def _solve_upper(L: np.ndarray, ancestors: list[np.ndarray], B: np.ndarray) -> np.ndarray:
    """X = L⁻ᵀ B: Lᵀ X = B by back substitution from the leaves; column k of L has entries only at k and
    its ancestors, so each solved row is subtracted from its ancestors' rows. O(n d) per column of B."""
    X = np.array(B, dtype=float)
    for k in range(L.shape[0] - 1, -1, -1):
        X[k] /= L[k, k]
        a = ancestors[k]
        X[a] -= np.outer(L[k, a], X[k])
    return X


def _solve_lower(L: np.ndarray, ancestors: list[np.ndarray], B: np.ndarray) -> np.ndarray:
    """X = L⁻¹ B: L X = B by forward substitution from the root; row k of L has entries only at k and its
    ancestors. O(n d) per column of B."""
    X = np.array(B, dtype=float)
    for k in range(L.shape[0]):
        a = ancestors[k]
        X[k] = (X[k] - L[k, a] @ X[a]) / L[k, k]
    return X


class _Factor(NamedTuple):
    """M(q) = Lᵀ L on the tree and W = L⁻ᵀ J_cᵀ, so that G_c = Wᵀ W and M⁻¹ J_cᵀ λ = L⁻¹ W λ."""

    L: np.ndarray
    ancestors: list[np.ndarray]
    W: np.ndarray


def _factor(robot: Robot, M: np.ndarray, J: np.ndarray) -> _Factor:
    ancestors = _ancestors(_dof_parents(robot))
    L = _tree_cholesky(robot, M, ancestors)
    return _Factor(L, ancestors, _solve_upper(L, ancestors, J.T))


def _delassus(robot: Robot, M: np.ndarray, J: np.ndarray, method: str) -> tuple[np.ndarray, _Factor | None]:
    if method == "dense":
        try:
            G = J @ np.linalg.solve(M, J.T)
        except np.linalg.LinAlgError:
            raise _singular_mass_matrix(robot, M, "delassus") from None
        return 0.5 * (G + G.T), None
    f = _factor(robot, M, J)
    return f.W.T @ f.W, f


def delassus(
    robot: Robot, q: Any, contacts: Sequence[Contact], *, method: str = "cholesky", damping: float = 0.0
) -> np.ndarray:
    """G_c(q) = J_c M(q)⁻¹ J_cᵀ ``(m, m)`` (Delassus' matrix, §5.4.2), plus ``damping`` · I.

    - ``"cholesky"`` (§5.4.3, exploiting the sparsity of M): M = Lᵀ L by the tree factorisation
      (:func:`_tree_cholesky`, O(n d²)), W = L⁻ᵀ J_cᵀ by sparse back substitution (O(m n d)), G_c = Wᵀ W
      (O(m² n)), symmetric positive semi-definite by construction. (The notes write M = L Lᵀ and W = L⁻¹ J_cᵀ;
      factoring from the leaves gives the transpose, with no fill-in.)
    - ``"dense"``: M from the CRBA, M⁻¹ J_cᵀ by a dense solve (O(n³ + m n²)), G_c = J_c (M⁻¹ J_cᵀ),
      symmetrised.

    Raises:
        InvalidArgument: a bad method, damping < 0, contacts as in :func:`jacobian`.
        SingularMassMatrix: M(q) singular.
    """
    (q,) = _state(robot, q)
    method = _validate.choice(method, DELASSUS_METHODS, "method")
    damping = _validate.scalar(damping, "damping", nonnegative=True)
    J = jacobian(robot, q, contacts)
    G, _ = _delassus(robot, mass_matrix(robot, q), J, method)
    return G + damping * np.eye(G.shape[0])


def free_acceleration(robot: Robot, q: Any, v: Any, tau: Any, contacts: Sequence[Contact]) -> FreeMotion:
    """q̈_f = M⁻¹(τ − C q̇ − G) (the ABA) and the free contact acceleration a_{c,f} = J_c q̈_f + γ_c (§5.4.2):
    the motion without the contacts, and how the contacts would accelerate apart under it."""
    q, v, tau = _state(robot, q, v, tau)
    qdd = forward_dynamics(robot, q, v, tau)
    return FreeMotion(qdd, jacobian(robot, q, contacts) @ qdd + drift(robot, q, v, contacts))


# -- residuals -----------------------------------------------------------------------------------------------


def _dynamics_residual(
    robot: Robot,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    J: np.ndarray,
    forces: np.ndarray,
    motion: np.ndarray,
    dt: float | None,
) -> float:
    """‖M q̈ + C q̇ + G − τ − J_cᵀλ‖∞ by the RNEA (§5.2), or at the velocity level (``motion`` = v⁺)
    ‖M (v⁺ − q̇) − dt (τ − C q̇ − G) − dt J_cᵀ λ‖∞ = dt ‖RNEA(q, q̇, (v⁺ − q̇)/dt) − τ − J_cᵀλ‖∞."""
    if dt is None:
        return float(np.max(np.abs(inverse_dynamics(robot, q, v, motion) - tau - J.T @ forces)))
    return dt * float(np.max(np.abs(inverse_dynamics(robot, q, v, (motion - v) / dt) - tau - J.T @ forces)))


# -- §5.3: soft contact -------------------------------------------------------------------------------------


def soft(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    *,
    stiffness: float,
    damping: float,
    tangential_damping: float = 0.0,
) -> ContactSolution:
    """The spring-damper contact of (5.3.1): λ_n = max(−k p − b ṗ, 0) per point contact, then
    q̈ = M⁻¹(τ + J_cᵀ λ − C q̇ − G) (the ABA with the contact forces).

    p is the signed normal distance (:func:`gap`, < 0 penetrating: the notes' p, with which −k p pushes the
    body out) and ṗ its rate, the normal entry of J_c q̇; k = ``stiffness`` [N/m], b = ``damping`` [N·s/m].
    The force acts only while the contact is closed (p ≤ 0). The optional tangential part is a viscous
    friction λ_T = −b_T ṗ_T (b_T = ``tangential_damping``), clipped to Coulomb's disc ‖λ_T‖ ≤ μ λ_n when the
    contact has a μ. Only point contacts: a 6-D weld has no penetration.

    Raises:
        InvalidArgument: a negative gain, a frame contact; otherwise as :func:`jacobian` and bad v, τ.
    """
    start_time = time.perf_counter()
    q, v, tau = _state(robot, q, v, tau)
    cs = _contacts(robot, contacts)
    k = _validate.scalar(stiffness, "stiffness", nonnegative=True)
    b = _validate.scalar(damping, "damping", nonnegative=True)
    bt = _validate.scalar(tangential_damping, "tangential_damping", nonnegative=True)
    if any(c.kind != "point" for c in cs):
        raise InvalidArgument("soft: the spring-damper of (5.3.1) is for point contacts (kind='point')")
    J = jacobian(robot, q, cs)
    p = gap(robot, q, cs)
    pdot = J @ v
    lam = np.zeros(J.shape[0])
    for i, c in enumerate(cs):
        if p[i] > 0.0:
            continue
        n = max(-k * p[i] - b * pdot[3 * i + 2], 0.0)
        t = -bt * pdot[3 * i : 3 * i + 2]
        tn = float(np.linalg.norm(t))
        if c.mu is not None and tn > c.mu * n:
            t = t * (c.mu * n / tn)
        lam[3 * i : 3 * i + 3] = (t[0], t[1], n)
    qdd = forward_dynamics(robot, q, v, tau + J.T @ lam)
    # no constraint: only the equation of motion and Coulomb's disc are checked (σ = 0 stands for "none")
    dyn = _dynamics_residual(robot, q, v, tau, J, lam, qdd, None)
    res = contact_residuals(lam, np.zeros_like(lam), cs, unilateral=True, dynamics=dyn)
    return ContactSolution(
        acceleration=qdd,
        velocity=None,
        forces=lam,
        contacts=cs,
        residuals=res,
        iterations=1,
        converged=True,
        method="soft",
        time_s=time.perf_counter() - start_time,
    )


# -- §5.4: rigid bilateral contacts --------------------------------------------------------------------------


def _gains(baumgarte: Any) -> tuple[float, float]:
    if isinstance(baumgarte, (str, bytes)):
        raise InvalidArgument(f"baumgarte: expected (K_p, K_d), received {baumgarte!r}")
    g = _validate.vector(baumgarte, 2, "baumgarte")
    if np.any(g < 0.0):
        raise InvalidArgument(f"baumgarte: expected gains (K_p, K_d) ≥ 0, received {tuple(g.tolist())}")
    return float(g[0]), float(g[1])


def _redundant(J: np.ndarray) -> bool:
    """J_c rank-deficient: a singular value ≤ ``RANK_TOLERANCE`` · σ_max (or more rows than nv)."""
    if J.shape[0] > J.shape[1]:
        return True
    s = np.linalg.svd(J, compute_uv=False)
    return bool(s[-1] <= RANK_TOLERANCE * s[0])


def bilateral(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    *,
    method: str = "kkt",
    baumgarte: Any = (0.0, 0.0),
    damping: float | None = None,
    dt: float | None = None,
) -> ContactSolution:
    """Rigid bilateral contacts (§5.4): the least-action problem (5.4.2), min ½‖q̈ − q̈_f‖²_M s.t.
    J_c q̈ + γ_c = −K_p e − K_d J_c q̇ (the drift correction of [Baumgarte 1972], e = :func:`position_error`).

    - ``"kkt"``: its KKT conditions (5.4.3)–(5.4.4) as the one linear system (5.4.5),
      K(q) [q̈; −λ] = [M q̈_f; −γ_c − K_p e − K_d J_c q̇], K = [[M, J_cᵀ], [J_c, 0]], solved densely.
    - ``"schur"``: the three steps after (5.4.5): G_c λ + a_{c,f} = 0 with G_c by the tree Cholesky
      (:func:`delassus`), λ = −G_c⁻¹ a_{c,f}, q̈ = q̈_f + M⁻¹ J_cᵀ λ (= q̈_f + L⁻¹ W λ).

    With ``dt``, the velocity (impulse) level: v_f = q̇ + dt q̈_f, the same problem on v⁺ and the impulse
    p = dt λ, J_c v⁺ = −dt K_p e (K_d is not used: the velocity of the rows is driven to zero in one step),
    so that M(v⁺ − v_f) = J_cᵀ p; ``.velocity`` = v⁺ and ``.forces`` = p / dt.

    Redundant contacts (J_c rank-deficient: K(q) and G_c singular, λ not unique) and ``damping`` = ρ > 0 take
    the proximal route: λ_{k+1} = argmin ½λᵀG_cλ + λᵀa + (ρ/2)‖λ − λ_k‖², i.e. K with −ρI in its corner and
    −γ_c + ρλ_k in the right-hand side (or (G_c + ρI) λ_{k+1} = ρλ_k − a), from λ₀ = 0, until the constraint
    holds: it converges to the minimum-norm forces when the constraints are consistent.
    ``damping`` None chooses ρ = ``PROXIMAL_WEIGHT`` · max diag(G_c) when J_c is rank-deficient; 0 forces
    the exact solve (a rank-deficient J_c then still takes the default ρ). The result's ``redundant`` and
    ``regularization`` (ρ) say which route ran.

    Raises:
        InvalidArgument: bad method, gains, damping < 0, dt ≤ 0; contacts as in :func:`jacobian`.
    """
    start_time = time.perf_counter()
    q, v, tau = _state(robot, q, v, tau)
    cs = _contacts(robot, contacts)
    method = _validate.choice(method, BILATERAL_METHODS, "method")
    kp, kd = _gains(baumgarte)
    rho = None if damping is None else _validate.scalar(damping, "damping", nonnegative=True)
    h = _time_step(dt)
    M = mass_matrix(robot, q)
    J = jacobian(robot, q, cs)
    m, nv = J.shape
    qdd_f = forward_dynamics(robot, q, v, tau)
    e = position_error(robot, q, cs)
    if h is None:  # J q̈ = rhs
        rhs = -drift(robot, q, v, cs) - kp * e - kd * (J @ v)
        free = qdd_f
    else:  # J v⁺ = rhs
        rhs = -h * kp * e
        free = v + h * qdd_f
    G, factor = _delassus(robot, M, J, "cholesky" if method == "schur" else "dense")
    redundant = _redundant(J)
    if redundant and not rho:
        scale = float(np.max(np.diag(G)))
        rho = PROXIMAL_WEIGHT * (scale if scale > 0.0 else 1.0)
    rho = rho or 0.0
    tol = BILATERAL_TOLERANCE * max(1.0, float(np.max(np.abs(rhs))), float(np.max(np.abs(J @ free))))
    lam = np.zeros(m)
    iterations = 0
    if method == "kkt":
        K = np.zeros((nv + m, nv + m))
        K[:nv, :nv], K[:nv, nv:], K[nv:, :nv] = M, J.T, J
        K[nv:, nv:] = -rho * np.eye(m)
        top = M @ free
        while True:
            iterations += 1
            x = np.linalg.solve(K, np.concatenate([top, rhs + rho * lam]))
            motion, lam = x[:nv], -x[nv:]
            residual = float(np.max(np.abs(J @ motion - rhs)))
            if rho == 0.0 or residual <= tol or iterations >= PROXIMAL_ITERATIONS:
                break
    else:
        assert factor is not None
        a = J @ free - rhs  # σ = G λ + a
        C = np.linalg.cholesky(G + rho * np.eye(m))
        while True:
            iterations += 1
            lam = np.linalg.solve(C.T, np.linalg.solve(C, rho * lam - a))
            residual = float(np.max(np.abs(G @ lam + a)))
            if rho == 0.0 or residual <= tol or iterations >= PROXIMAL_ITERATIONS:
                break
        motion = free + _solve_lower(factor.L, factor.ancestors, factor.W @ lam)
        residual = float(np.max(np.abs(J @ motion - rhs)))
    forces = lam if h is None else lam / h
    dyn = _dynamics_residual(robot, q, v, tau, J, forces, motion, h)
    res = contact_residuals(forces, J @ motion - rhs, cs, unilateral=False, dynamics=dyn)
    converged = bool(np.all(np.isfinite(motion))) and residual <= max(
        tol, 1e-9 * max(1.0, rho * np.abs(lam).max())
    )
    return ContactSolution(
        acceleration=motion if h is None else None,
        velocity=None if h is None else motion,
        forces=forces,
        contacts=cs,
        residuals=res,
        iterations=iterations,
        converged=converged,
        method=method,
        reason="converged" if converged else "inconsistent constraints (J_c q̈ + γ_c = 0 has no solution)",
        regularization=rho,
        redundant=redundant,
        time_s=time.perf_counter() - start_time,
    )


# -- §5.5.1: rigid unilateral contacts, the NCP by projected Gauss–Seidel ------------------------------------


def _project_cone(lam: np.ndarray, mu: float) -> np.ndarray:
    """P_K(λ), the Euclidean projection onto Coulomb's cone K_μ = {‖λ_T‖ ≤ μ λ_n} (a second-order cone), for
    λ = [λ_t1, λ_t2, λ_n]; three cases, with t = ‖λ_T‖:

    1. inside, t ≤ μ λ_n: λ itself;
    2. in the polar cone K° = {μ t ≤ −λ_n} (the directions at more than 90° from every force of K): 0;
    3. otherwise the nearest point of the boundary ray through λ_T: with the ray's unit direction
       d = (μ λ_T/t, 1)/√(1 + μ²), P_K(λ) = (λ·d) d = s (μ λ_T/t, 1), s = (μ t + λ_n)/(1 + μ²).
    """
    t = math.hypot(lam[0], lam[1])
    n = lam[2]
    if t <= mu * n:
        return lam
    if mu * t <= -n:
        return np.zeros(3)
    s = (mu * t + n) / (1.0 + mu * mu)
    return np.array([mu * s * lam[0] / t, mu * s * lam[1] / t, s])


def _de_saxce(sigma: np.ndarray, mu: float) -> np.ndarray:
    """σ̃ = σ + μ‖σ_T‖ e_n, De Saxcé's modified contact velocity (acceleration): the NCP of §5.5.1 (Signorini
    and Coulomb with maximal dissipation) is exactly λ ∈ K_μ, σ̃ ∈ K_μ*, λ ⊥ σ̃ [De Saxcé, Feng 1998]."""
    out = sigma.copy()
    out[2] += mu * math.hypot(sigma[0], sigma[1])
    return out


def unilateral(
    robot: Robot,
    q: Any,
    v: Any,
    tau: Any,
    contacts: Sequence[Contact],
    *,
    solver: str = "pgs",
    dt: float | None = None,
    mu: float | None = None,
    tolerance: float = 1e-10,
    max_iterations: int = 5000,
    warm_start: Any = None,
    stabilization: float = 0.0,
) -> ContactSolution:
    """Rigid unilateral contacts with Coulomb friction (§5.5.1): the NCP on (λ, σ), σ = G_c λ + a_{c,f},

        λ_i ∈ K_μ = {‖λ_T‖ ≤ μ λ_n},   σ̃_i = σ_i + μ‖σ_T,i‖ e_n ∈ K_μ*,   λ_i ⊥ σ̃_i

    for each point contact i (Signorini's 0 ≤ λ_n ⊥ σ_n ≥ 0 and Coulomb's law with maximal dissipation in one
    complementarity over a cone, [De Saxcé, Feng 1998]); frame contacts are bilateral blocks (σ_i = 0, λ_i
    free). Equivalently λ_i = P_K(λ_i − ρ_i σ̃_i) for any ρ_i > 0, which projected Gauss–Seidel (``"pgs"``)
    iterates block by block with the latest values of the others [Acary, Brogliato 2008]::

        σ_i = a_i + Σ_j G_ij λ_j,   λ_i ← P_K(λ_i − ρ_i σ̃_i)       (point contact, ρ_i = 1/λ_max(G_ii))
        λ_i ← λ_i − G_ii⁺ σ_i                                       (frame contact: the block solved exactly)

    with :func:`_project_cone` the exact projection onto the second-order cone. It stops when one sweep
    moves no λ_i by more than ``tolerance`` · max(1 N, ‖λ‖∞) (impulses: dt times that), or after
    ``max_iterations`` sweeps
    (``converged=False``, ``reason="max_iterations"``). Then q̈ = q̈_f + M⁻¹ J_cᵀ λ.

    With ``dt`` the velocity (impulse) level: a = J_c v_f (v_f = q̇ + dt q̈_f), λ the impulses p, and
    v⁺ = v_f + M⁻¹ J_cᵀ p; ``.velocity`` = v⁺, ``.forces`` = p / dt. ``stabilization`` β ≥ 0 (velocity
    level only): a penetrating point contact (gap p < 0, :func:`gap`) has the normal target σ_n ≥ −β p / dt
    instead of σ_n ≥ 0 (a_n shifted by β p / dt), which pushes it out in about 1/β steps. ``mu`` is Coulomb's
    coefficient of the point contacts whose ``mu`` is None. ``warm_start``: an initial λ (forces; the
    impulses are dt times them).

    Raises:
        InvalidArgument: bad solver, μ < 0, a point contact left without μ, dt ≤ 0, tolerance ≤ 0,
        max_iterations < 1, stabilization < 0 or without dt; contacts as in :func:`jacobian`.
        DimensionError, NonFiniteInput: a bad warm start, q, v or τ.
    """
    start_time = time.perf_counter()
    q, v, tau = _state(robot, q, v, tau)
    _validate.choice(solver, UNILATERAL_SOLVERS, "solver")
    mu_default = None if mu is None else _validate.scalar(mu, "mu", nonnegative=True)
    cs = _contacts(robot, contacts, mu_default)
    for i, c in enumerate(cs):
        if c.kind == "point" and c.mu is None:
            raise InvalidArgument(
                f"contacts[{i}] ({c.name or repr(c.frame)}): a unilateral point contact needs Coulomb's μ; "
                "give the Contact a mu or pass mu= (none was given)"
            )
    h = _time_step(dt)
    tol = _validate.scalar(tolerance, "tolerance", positive=True)
    max_it = _validate.integer(max_iterations, "max_iterations", minimum=1)
    beta = _validate.scalar(stabilization, "stabilization", nonnegative=True)
    if beta and h is None:
        raise InvalidArgument("stabilization: only at the velocity level (give dt=)")
    M = mass_matrix(robot, q)
    J = jacobian(robot, q, cs)
    m = J.shape[0]
    qdd_f = forward_dynamics(robot, q, v, tau)
    if h is None:
        free = qdd_f
        a = J @ qdd_f + drift(robot, q, v, cs)
    else:
        free = v + h * qdd_f
        a = J @ free
        if beta:
            gaps = iter(gap(robot, q, cs))
            row = 0
            for c in cs:
                if c.kind == "point" and (p := next(gaps)) < 0.0:
                    a[row + 2] += beta * p / h
                row += c.size
    G, factor = _delassus(robot, M, J, "cholesky")
    assert factor is not None
    lam = np.zeros(m) if warm_start is None else _validate.vector(warm_start, m, "warm_start").copy()
    if h is not None:
        lam *= h
    blocks: list[tuple[slice, float | None, Any]] = []  # (rows, μ or None for a bilateral block, ρ or G_ii⁺)
    start = 0
    for c in cs:
        sl = slice(start, start + c.size)
        Gii = G[sl, sl]
        if c.kind == "point":
            assert c.mu is not None
            largest = float(
                np.linalg.eigvalsh(Gii)[-1]
            )  # 0: the contact cannot move (a body fixed to the world)
            blocks.append((sl, c.mu, 1.0 / largest if largest > 0.0 else 0.0))
        else:
            blocks.append((sl, None, np.linalg.pinv(Gii)))
        start += c.size
    scale = 1.0 if h is None else h  # the tolerance is on forces: impulses are dt times them
    iterations, converged = 0, False
    while iterations < max_it:
        iterations += 1
        change = 0.0
        for sl, mu_i, step in blocks:
            sigma = a[sl] + G[sl] @ lam
            old = lam[sl].copy()
            if mu_i is None:
                lam[sl] = old - step @ sigma
            else:
                lam[sl] = _project_cone(old - step * _de_saxce(sigma, mu_i), mu_i)
            change = max(change, float(np.max(np.abs(lam[sl] - old))))
        if change <= tol * max(scale, float(np.max(np.abs(lam)))):
            converged = True
            break
    sigma = G @ lam + a
    motion = free + _solve_lower(factor.L, factor.ancestors, factor.W @ lam)
    forces = lam if h is None else lam / h
    dyn = _dynamics_residual(robot, q, v, tau, J, forces, motion, h)
    res = contact_residuals(forces, sigma, cs, unilateral=True, dynamics=dyn)
    return ContactSolution(
        acceleration=motion if h is None else None,
        velocity=None if h is None else motion,
        forces=forces,
        contacts=cs,
        residuals=res,
        iterations=iterations,
        converged=converged,
        method="pgs",
        reason="converged" if converged else "max_iterations",
        redundant=_redundant(J),
        time_s=time.perf_counter() - start_time,
    )
