"""Errata of Chapter 5, §5 (introduction), §5.1 (physical equations) and §5.2 (contact forces): the equations
of motion, least action, Gauss's principle and the claims on the RNEA and the ABA, found by computation. The
errata of §5.3–5.6 (contact dynamics and inverse dynamics with contacts) are in :mod:`.chapter5_contacts`.

The ``printed_*`` functions transcribe what §5–5.2 print, in plain numpy on Pinocchio's kinematics; the
``corrected_*`` functions are the corrections. Each erratum of :data:`ERRATA` measures both against a ground
truth on the same random inputs: Pinocchio's dynamics (``pin.aba``, ``pin.rnea``, ``pin.crba``,
``pin.computeCoriolisMatrix``, ``pin.computeGeneralizedGravity``) or a closed form (the harmonic oscillator).
The textbook layer enters once: §5.2's check runs :func:`robokit.textbook.dynamics.forward_dynamics` (ABA),
which keeps the corrected statement (an O(n) recursion that never forms M).

Robots: a free rigid body (a free-flyer joint with one random inertia, built here), the
``planar_double_pendulum`` of robokit, ``panda`` (kinematics and inertias from example-robot-data's URDF, no
meshes) and random serial chains of revolute joints about random axes (``robokit.serial_chain(n,
axes="random")``, whose M(q) has no zero entry). The random rotation ``_random_rotation`` is shared with
:mod:`.chapter5_contacts`, which imports it from here.

Checked and correct as printed (no erratum), by the tests of ``tests/errata/test_errata_ch5.py``:


- §5.1 Newton's equation m_k ẍ_k = f_k "written in the body frame of the body k, whose origin coincides
  with the body's center of mass": correct, with ambiguous notation. Read as the notation says — ẍ_k the
  second time derivative of the centre of mass's position, i.e. its (world) acceleration p̈ expressed in the
  body axes, ẍ_k = Rᵀp̈ — it is Newton's law itself (:func:`newton_equation` against a world-frame
  integration by ``scipy``). That is the reading the sentence allows: in the body frame, whose origin is the
  centre of mass, the centre of mass never moves, so ẍ_k cannot be the second derivative of body-frame
  coordinates; and Euler's equation beside it does not tell the readings apart (ω̇ is the same in both
  frames, ω × ω = 0). Only if ẍ_k is taken for v̇, the derivative of the body-frame velocity v that the
  recursive algorithms and Pinocchio's free-flyer carry, does the term ω × m v go missing: m (v̇ + ω × v) =
  f (:func:`body_velocity_rate`, against ``pin.aba``). Measured as (5.1.3) is, by the better of the
  plausible readings, the printed equation has zero error, so it is no erratum; the textbook RNEA
  (:func:`robokit.textbook.dynamics.inverse_dynamics`) states which v̇ it uses.
- §5.1 Euler's equation I_k ω̇_k + ω_k × I_k ω_k = τ_k in the body frame at the centre of mass
  (:func:`euler_equation` against ``pin.aba`` on a free body, and against a world-frame integration of the
  angular momentum by ``scipy``).
- §5.2 M(q) q̈ + C(q, q̇) + G(q) = τ + J_cᵀ(q) λ_c, with C(q, q̇) the vector of Coriolis and centrifugal
  effects C(q, q̇) q̇ (against ``pin.crba``, ``pin.computeCoriolisMatrix``, ``pin.computeGeneralizedGravity``
  and the joint Jacobian, with λ_c an external force of ``pin.aba`` / ``pin.rnea``), and q̈ =
  ForwardDynamics(q, q̇, τ, λ_c) by the ABA.
- §5.2 the ABA costs O(n) (measured by ``robokit bench dynamics``: its scaling section times ``pin.aba`` on
  serial chains and fits t ∝ n^k, metric ``scaling_exponent``; no timing here), and a contact Jacobian J_c
  is sparse (on Talos, only the joints that support the foot have non-zero columns). The naive direct
  dynamics (form M, then a dense Cholesky solve of n³/3 flops) is O(n³): right, not measured.

Withdrawn after a read under the notes' most natural reading: §5's "the goal of inverse dynamics is to minimize
the gap between the position and speed of the end-effector and the desired trajectory, while taking into
account the dynamics of the robot" (task-space inverse dynamics, as §5.6 develops it, not an error). Its
check kept what is genuinely wrong near it, §5.2's "[inverse dynamics] can also be solved by integrating the
equations of motion over time (recursive Newton-Euler algorithm)", now an error of its own: the RNEA
integrates nothing (one pass over the bodies from the root for velocities and accelerations, one back for
the forces, at one instant); integrating the equations of motion over time is forward dynamics. §5.1's (5.1.3) is exact with C the Coriolis vector, as §5.2–5.6 use it: a
remark on its two loose words ("Coriolis matrix", "F(q)"), no longer an error.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import robokit
from robokit.errata import Erratum, max_error, min_error
from robokit.errors import InvalidArgument
from robokit.textbook import dynamics as textbook

__all__ = [
    "ERRATA",
    "body_accelerations",
    "body_velocity_rate",
    "corrected_equation_of_motion_residual",
    "corrected_gauss_acceleration",
    "euler_equation",
    "free_accelerations",
    "free_body_model",
    "gauss_deviation",
    "kinetic_distance",
    "mass_matrix_density",
    "newton_equation",
    "oscillator_action",
    "oscillator_path",
    "printed_equation_of_motion_residual",
    "printed_gauss_minimiser",
]

_I3 = np.eye(3)


# ---------------------------------------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------------------------------------


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniform random rotation (3, 3): QR of a Gaussian matrix with the sign fixed."""
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def _random_inertia(rng: np.random.Generator, com_scale: float = 0.1) -> pin.Inertia:
    """A physically valid random inertia: mass in [0.5, 2] kg, centre of mass ~ N(0, com_scale²) [m] in the
    joint frame, rotational inertia at the centre of mass of a solid box of random sides [0.05, 0.5] m turned
    by a random rotation (so the triangle inequalities of the principal moments hold)."""
    mass = rng.uniform(0.5, 2.0)
    a, b, c = rng.uniform(0.05, 0.5, 3)
    principal = mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    R = _random_rotation(rng)
    return pin.Inertia(mass, rng.normal(scale=com_scale, size=3), R @ np.diag(principal) @ R.T)


@functools.cache
def _panda() -> robokit.Robot:
    """Panda's kinematics and inertias (example-robot-data's URDF, no meshes), shared with the Chapter 3
    errata (parsed once)."""
    from robokit.errata.chapter3 import _robot

    return _robot("panda")


@functools.cache
def _double_pendulum() -> robokit.Robot:
    return robokit.load("planar_double_pendulum")


# ---------------------------------------------------------------------------------------------------------
# §5.1 Newton-Euler equations of one rigid body
# ---------------------------------------------------------------------------------------------------------


def free_body_model(inertia: pin.Inertia) -> pin.Model:
    """A single rigid body on a free-flyer joint, with no gravity, its frame at the centre of mass.

    Args:
        inertia: its spatial inertia; its centre of mass is moved to the joint origin (the lever is dropped),
            so that the joint frame is the body frame of §5.1 "whose origin coincides with the body's centre of
            mass".

    Returns:
        the model (nq = 7, nv = 6). Pinocchio's free-flyer velocity is the body twist [v; ω] in the body frame,
        and ``pin.aba`` returns its time derivative [v̇; ω̇] (of those body-frame coordinates).
    """
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "body")
    model.appendBodyToJoint(jid, pin.Inertia(inertia.mass, np.zeros(3), inertia.inertia), pin.SE3.Identity())
    model.gravity = pin.Motion.Zero()
    return model


def newton_equation(mass: float, force: np.ndarray) -> np.ndarray:
    """§5.1 Newton's equation m_k ẍ_k = f_k in the body frame (right as printed), solved for ẍ_k = f_k / m_k.

    ẍ_k is the acceleration of the centre of mass, expressed in the body axes: Rᵀp̈ for p the world position
    of the centre of mass and R the body's orientation. mass m [kg], force f (3,) [N] in the body frame.
    Returns ẍ_k (3,) [m/s²].
    """
    return np.asarray(force, dtype=float) / mass


def body_velocity_rate(mass: float, force: np.ndarray, v: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """The time derivative v̇ of the body-frame velocity v of the centre of mass: m (v̇ + ω × v) = f.

    Since v = Rᵀṗ, v̇ = Rᵀp̈ − ω × v: the other reading of §5.1's ẍ_k (the one recursive algorithms and
    ``pin.aba``'s free-flyer use), under which the printed m ẍ = f would miss ω × m v. mass m [kg], force f
    (3,) [N], v (3,) [m/s] and omega (3,) [rad/s], all in the body frame. Returns v̇ (3,) [m/s²].
    """
    return newton_equation(mass, force) - np.cross(omega, v)


def euler_equation(inertia: np.ndarray, omega: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """§5.1 Euler's equation I ω̇ + ω × I ω = τ (right as printed), solved for ω̇ = I⁻¹(τ − ω × I ω).

    inertia (3, 3) [kg·m²] about the centre of mass, omega (3,) [rad/s], torque (3,) [N·m], all in the body
    frame. Returns ω̇ (3,) [rad/s²].
    """
    inertia = np.asarray(inertia, dtype=float)
    return np.linalg.solve(inertia, np.asarray(torque) - np.cross(omega, inertia @ np.asarray(omega)))


# ---------------------------------------------------------------------------------------------------------
# §5.1 least action: the harmonic oscillator
# ---------------------------------------------------------------------------------------------------------

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(48)

#: A path t ↦ (x(t), ẋ(t)) on arrays of times.
PathFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def oscillator_path(mass: float, stiffness: float, duration: float, x0: float, x1: float) -> PathFn:
    """The true motion of the oscillator m ẍ = −k x from x(0) = x0 to x(T) = x1 (closed form).

    x(t) = x0 cos ω₀t + (x1 − x0 cos ω₀T) / sin ω₀T · sin ω₀t, ω₀ = √(k/m) (T must not be a multiple of π/ω₀,
    where the boundary-value problem is singular). Returns t ↦ (x(t), ẋ(t)) on arrays of times [s] → [m],
    [m/s].
    """
    w = math.sqrt(stiffness / mass)
    b = (x1 - x0 * math.cos(w * duration)) / math.sin(w * duration)

    def path(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        return x0 * np.cos(w * t) + b * np.sin(w * t), w * (-x0 * np.sin(w * t) + b * np.cos(w * t))

    return path


def oscillator_action(mass: float, stiffness: float, duration: float, path: PathFn) -> float:
    """The action S = ∫₀ᵀ (T − V) dt = ∫₀ᵀ (½ m ẋ² − ½ k x²) dt of a path t ↦ (x, ẋ) [J·s].

    48-point Gauss–Legendre quadrature: exact to rounding for the trigonometric paths used here.
    """
    t = 0.5 * duration * (_NODES + 1.0)
    x, xd = path(t)
    return float(0.5 * duration * np.sum(_WEIGHTS * (0.5 * mass * xd**2 - 0.5 * stiffness * x**2)))


def _sine_perturbation(duration: float, coefficients: np.ndarray) -> PathFn:
    """η(t) = Σⱼ cⱼ sin(jπt/T), j = 1 … len(c): a perturbation that keeps both end points."""
    j = np.arange(1, len(coefficients) + 1)
    k = j * np.pi / duration

    def eta(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)[..., None]
        return np.sum(coefficients * np.sin(k * t), axis=-1), np.sum(
            coefficients * k * np.cos(k * t), axis=-1
        )

    return eta


def _shifted(path: PathFn, eta: PathFn, eps: float) -> PathFn:
    def out(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        (x, xd), (e, ed) = path(t), eta(t)
        return x + eps * e, xd + eps * ed

    return out


# ---------------------------------------------------------------------------------------------------------
# §5.1 (5.1.1)-(5.1.2): Gauss's principle of least constraint
# ---------------------------------------------------------------------------------------------------------


def _bodies(model: pin.Model) -> list[int]:
    return [j for j in range(1, model.njoints) if model.inertias[j].mass > 0.0]


def body_accelerations(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """ẍ_k and ω̇_k of every body k (a joint with a mass) for the motion (q, q̇, q̈), in world axes.

    ẍ_k is the classical acceleration of body k's centre of mass [m/s²], ω̇_k its angular acceleration
    [rad/s²]; both (n_bodies, 3), bodies in joint order. By Pinocchio's forward kinematics: with (v, ω) and
    (a, α) the body's spatial velocity and acceleration in its joint frame and c its centre of mass there,
    ẍ = R (a + α × c + ω × (v + ω × c)), ω̇ = R α.
    """
    pin.forwardKinematics(model, data, q, v, a)
    xdd, wd = [], []
    for j in _bodies(model):
        R, c = data.oMi[j].rotation, model.inertias[j].lever
        vj, aj = data.v[j], data.a[j]
        w = vj.angular
        xdd.append(R @ (aj.linear + np.cross(aj.angular, c) + np.cross(w, vj.linear + np.cross(w, c))))
        wd.append(R @ aj.angular)
    return np.array(xdd), np.array(wd)


def _world_inertias(model: pin.Model, data: pin.Data) -> tuple[np.ndarray, np.ndarray]:
    """Masses (n_bodies,) [kg] and rotational inertias about the centres of mass in world axes (n_bodies, 3,
    3) [kg·m²], at the placements of ``data.oMi``."""
    bodies = _bodies(model)
    masses = np.array([model.inertias[j].mass for j in bodies])
    inertias = np.array(
        [data.oMi[j].rotation @ model.inertias[j].inertia @ data.oMi[j].rotation.T for j in bodies]
    )
    return masses, inertias


def free_accelerations(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The accelerations each body would have if it were free (no joint) under gravity alone, world axes.

    ẍ_k = g (``model.gravity``), ω̇_k = −I_k⁻¹(ω_k × I_k ω_k) (Euler's equation with τ = 0). Returns
    (n_bodies, 3) [m/s²] and (n_bodies, 3) [rad/s²].
    """
    pin.forwardKinematics(model, data, q, v)
    _, inertias = _world_inertias(model, data)
    g = np.asarray(model.gravity.linear, dtype=float)
    xdd, wd = [], []
    for j, Iw in zip(_bodies(model), inertias, strict=True):
        w = data.oMi[j].rotation @ data.v[j].angular
        xdd.append(g)
        wd.append(-np.linalg.solve(Iw, np.cross(w, Iw @ w)))
    return np.array(xdd), np.array(wd)


def gauss_deviation(
    masses: np.ndarray,
    inertias: np.ndarray,
    xdd: np.ndarray,
    wd: np.ndarray,
    xdd_ref: np.ndarray,
    wd_ref: np.ndarray,
) -> float:
    """(5.1.1): 𝒟 = Σₖ ½ (ẍₖ − ẍ̲ₖ)ᵀ mₖ (ẍₖ − ẍ̲ₖ) + ½ (ω̇ₖ − ω̲̇ₖ)ᵀ Iₖ (ω̇ₖ − ω̲̇ₖ) [kg·m²/s⁴].

    masses (n,), inertias (n, 3, 3) in the axes of the accelerations (n, 3) each; ``*_ref`` are the
    underlined ones.
    """
    dx, dw = np.asarray(xdd) - xdd_ref, np.asarray(wd) - wd_ref
    return float(
        0.5 * np.sum(masses * np.sum(dx * dx, axis=1)) + 0.5 * np.einsum("ki,kij,kj->", dw, inertias, dw)
    )


def kinetic_distance(
    masses: np.ndarray,
    inertias: np.ndarray,
    xdd: np.ndarray,
    wd: np.ndarray,
    xdd_ref: np.ndarray,
    wd_ref: np.ndarray,
) -> float:
    """√(2𝒟): the distance of two sets of body accelerations in the kinetic metric of (5.1.1) [kg^½·m/s²]."""
    return math.sqrt(gauss_deviation(masses, inertias, xdd, wd, xdd_ref, wd_ref)) * math.sqrt(2.0)


def printed_gauss_minimiser(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, reading: str = "free"
) -> tuple[np.ndarray, np.ndarray]:
    """(5.1.2) as printed: min over ẍ_k, ω̇_k of 𝒟, with no constraint: the minimiser is ẍ_k = ẍ̲_k, ω̇_k = ω̲̇_k.

    The notes call the underlined accelerations "the desired motion" without defining them; ``reading``:
    ``"free"`` (Gauss's free accelerations, :func:`free_accelerations`: the only reading in which 𝒟 is the
    constraint of Gauss's principle) or ``"rest"`` (a desired motion at rest: zero accelerations). Returns
    the minimiser's (ẍ_k, ω̇_k), (n_bodies, 3) each, world axes.

    Raises:
        InvalidArgument: ``reading`` is neither ``"free"`` nor ``"rest"``.
    """
    xdd, wd = free_accelerations(model, data, q, v)
    if reading == "free":
        return xdd, wd
    if reading == "rest":
        return np.zeros_like(xdd), np.zeros_like(wd)
    raise InvalidArgument(f"reading must be 'free' or 'rest', got {reading!r}")


def corrected_gauss_acceleration(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, tau: np.ndarray
) -> np.ndarray:
    """Gauss's principle of least constraint: q̈ = argmin over q̈ of 𝒟(q̈) − τᵀq̈.

    The bodies' accelerations are those the joints allow, ẍ_k = J_k q̈ + J̇_k q̇ and ω̇_k = J_ω,k q̈ + J̇_ω,k q̇
    (affine in q̈: built here from nv + 1 forward-kinematics passes), the underlined ones are the free
    accelerations (:func:`free_accelerations`) and the joint torques τ (nv,) [N·m] add the work term −τᵀq̈.
    𝒟 − τᵀq̈ = ½ q̈ᵀ H q̈ + hᵀ q̈ + const with H = Σ J_kᵀ m_k J_k + J_ω,kᵀ I_k J_ω,k = M(q); its minimiser
    −H⁻¹h solves M q̈ + C(q, q̇) q̇ + G(q) = τ. Returns q̈ (nv,).
    """
    nv = model.nv
    x0, w0 = body_accelerations(model, data, q, v, np.zeros(nv))
    A = np.empty((nv, *x0.shape))
    B = np.empty((nv, *w0.shape))
    for i in range(nv):
        xi, wi = body_accelerations(model, data, q, v, np.eye(nv)[i])
        A[i], B[i] = xi - x0, wi - w0  # column i of J_k, J_ω,k for every body
    masses, inertias = _world_inertias(model, data)
    xf, wf = free_accelerations(model, data, q, v)
    H = np.einsum("k,ikc,jkc->ij", masses, A, A) + np.einsum("ikc,kcd,jkd->ij", B, inertias, B)
    h = np.einsum("k,ikc,kc->i", masses, A, x0 - xf) + np.einsum("ikc,kcd,kd->i", B, inertias, w0 - wf)
    return np.linalg.solve(H, np.asarray(tau, dtype=float) - h)


# ---------------------------------------------------------------------------------------------------------
# §5.1 (5.1.3): the equation of motion in joint space
# ---------------------------------------------------------------------------------------------------------


def printed_equation_of_motion_residual(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray, F: np.ndarray
) -> np.ndarray:
    """(5.1.3) as printed, M(q) q̈ + C(q, q̇) − F = 0, with C(q, q̇) "the Coriolis matrix".

    A matrix (nv, nv) cannot be added to the vectors M q̈ and F: the only defined reading applies it to q̇,
    C(q, q̇) q̇ (``pin.computeCoriolisMatrix``). F (nv,) [N·m] are "the forces applied to the joints". Returns
    the residual M q̈ + C q̇ − F (nv,).
    """
    M = pin.crba(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, v)
    return M @ a + C @ v - np.asarray(F, dtype=float)


def corrected_equation_of_motion_residual(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau: np.ndarray
) -> np.ndarray:
    """M(q) q̈ + C(q, q̇) q̇ + G(q) − τ (nv,): zero on every true motion (§5.2 with no contact)."""
    M = pin.crba(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, v)
    G = pin.computeGeneralizedGravity(model, data, q)
    return M @ a + C @ v + G - np.asarray(tau, dtype=float)


# ---------------------------------------------------------------------------------------------------------
# §5.2: the articulated-body algorithm on a dense mass matrix
# ---------------------------------------------------------------------------------------------------------


def mass_matrix_density(M: np.ndarray, rtol: float = 1e-12) -> float:
    """The fraction of entries of M with |Mᵢⱼ| > rtol · max|M| (1: full; a sparse matrix: ≪ 1)."""
    M = np.asarray(M, dtype=float)
    return float(np.mean(np.abs(M) > rtol * np.abs(M).max()))


# ---------------------------------------------------------------------------------------------------------
# Checks: each returns (printed_error, corrected_error)
# ---------------------------------------------------------------------------------------------------------


def _check_least_action(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(40):
        m, k = rng.uniform(0.5, 2.0), rng.uniform(1.0, 10.0)
        w = math.sqrt(k / m)
        T = rng.uniform(1.1, 1.9) * math.pi / w  # longer than half a period, between two conjugate points
        x0, x1 = rng.uniform(-1.0, 1.0, 2)
        path = oscillator_path(m, k, T, x0, x1)
        s_true = oscillator_action(m, k, T, path)
        t = 0.5 * T * (_NODES + 1.0)  # the quadrature nodes on [0, T]
        eps = rng.uniform(0.05, 0.5)
        # printed: x* minimises S. The half-sine η = sin(πt/T) lowers it; the drop is measured against the
        # kinetic part ½m∫(εη̇)²dt of the perturbation's own action
        eta = _sine_perturbation(T, np.array([1.0]))
        drop = s_true - oscillator_action(m, k, T, _shifted(path, eta, eps))
        kinetic = 0.5 * T * float(np.sum(_WEIGHTS * 0.5 * m * (eps * eta(t)[1]) ** 2))
        printed.append(drop / kinetic)
        # corrected: x* makes S stationary, dS/dε = 0 along any η (central difference: exact up to rounding,
        # S being quadratic in ε), measured against ∫(|∂L/∂ẋ η̇| + |∂L/∂x η|)dt
        eta = _sine_perturbation(T, rng.normal(size=4))
        s_plus = oscillator_action(m, k, T, _shifted(path, eta, eps))
        s_minus = oscillator_action(m, k, T, _shifted(path, eta, -eps))
        (x, xd), (e, ed) = path(t), eta(t)
        size = 0.5 * T * float(np.sum(_WEIGHTS * (np.abs(m * xd * ed) + np.abs(k * x * e))))
        corrected.append(abs(s_plus - s_minus) / (2 * eps) / size)
    # every sample violates minimality: the smallest violation is the measure
    return min_error(printed), max_error(corrected)


def _check_gauss(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for robot, samples in ((_double_pendulum(), 10), (_panda(), 10)):
        model = robot.model
        data = model.createData()
        for _ in range(samples):
            q = robot.random_configuration(rng)
            v = rng.normal(size=model.nv)
            tau = rng.normal(scale=5.0, size=model.nv)
            xt, wt = body_accelerations(model, data, q, v, pin.aba(model, data, q, v, tau))  # the truth
            masses, inertias = _world_inertias(model, data)
            size = kinetic_distance(masses, inertias, xt, wt, np.zeros_like(xt), np.zeros_like(wt))
            xp, wp = printed_gauss_minimiser(model, data, q, v, "free")
            printed.append(kinetic_distance(masses, inertias, xp, wp, xt, wt) / size)
            xc, wc = body_accelerations(
                model, data, q, v, corrected_gauss_acceleration(model, data, q, v, tau)
            )
            corrected.append(kinetic_distance(masses, inertias, xc, wc, xt, wt) / size)
    return max_error(printed), max_error(corrected)


def _check_equation_of_motion(rng: np.random.Generator) -> tuple[float, float]:
    printed: list[float] = []
    corrected: list[float] = []
    for robot in (_double_pendulum(), _panda()):
        model = robot.model
        data = model.createData()
        for _ in range(8):
            q = robot.random_configuration(rng)
            required, scales = [], []
            for _ in range(4):  # four motions through the same q
                v = rng.normal(size=model.nv)
                tau = rng.normal(scale=10.0, size=model.nv)
                a = pin.aba(model, data, q, v, tau)
                M = pin.crba(model, data, q)
                Cv = pin.computeCoriolisMatrix(model, data, q, v) @ v
                G = pin.computeGeneralizedGravity(model, data, q)
                scales.append(sum(float(np.linalg.norm(x)) for x in (M @ a, Cv, G, tau)))
                # the F that the motion requires: F = M q̈ + C(q, q̇)q̇ (= τ − G, gravity's forces included)
                required.append(printed_equation_of_motion_residual(model, data, q, v, a, np.zeros(model.nv)))
                corrected.append(
                    np.linalg.norm(corrected_equation_of_motion_residual(model, data, q, v, a, tau))
                    / scales[-1]
                )
            # printed: F = F(q), a function of q alone: the best one fits the four motions in least squares
            F = np.mean(required, axis=0)
            printed += [np.linalg.norm(r - F) / s for r, s in zip(required, scales, strict=True)]
    return max_error(printed), max_error(corrected)


def _check_rnea_one_instant(rng: np.random.Generator) -> tuple[float, float]:
    robot = _panda()
    model = robot.model
    data = model.createData()
    joint = model.frames[robot.frame_id("panda_hand")].parentJoint
    nv, duration = model.nv, 0.5
    times = 0.5 * duration * (_NODES + 1.0)  # Gauss–Legendre nodes on [0, T]
    printed, corrected = [], []
    for _ in range(10):
        q = robot.random_configuration(rng)
        v, a = rng.normal(size=nv), rng.normal(size=nv)
        # printed: "solved by integrating the equations of motion over time". Two motions that reach the same
        # instant (q, q̇, q̈) at t = T from different pasts (their jerks differ): the time integral of the
        # equations of motion, ∫₀ᵀ (M q̈ + C q̇ + G) dt = ∫₀ᵀ τ dt, depends on that past
        integrals = []
        for jerk in rng.normal(scale=4.0, size=(2, nv)):
            d = times - duration
            path = (
                q + np.outer(d, v) + 0.5 * np.outer(d**2, a) + np.outer(d**3, jerk),
                v + np.outer(d, a) + 3.0 * np.outer(d**2, jerk),
                a + 6.0 * np.outer(d, jerk),
            )
            taus = np.array([pin.rnea(model, data, *state) for state in zip(*path, strict=True)])
            integrals.append(0.5 * duration * (_WEIGHTS @ taus))
        first, second = integrals
        printed.append(np.linalg.norm(first - second) / max(np.linalg.norm(first), np.linalg.norm(second)))
        # corrected: τ = InverseDynamics(q, q̇, q̈, λ_c) from that one instant alone (RNEA) is the torque that
        # produced the motion (q̈ = ABA(q, q̇, τ, λ_c)), whatever came before
        tau = rng.normal(scale=10.0, size=nv)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[joint] = pin.Force(rng.normal(scale=10.0, size=3), rng.normal(scale=1.0, size=3))
        qdd = pin.aba(model, data, q, v, tau, fext)
        corrected.append(np.linalg.norm(pin.rnea(model, data, q, v, qdd, fext) - tau) / np.linalg.norm(tau))
    return min_error(printed), max_error(corrected)


def _check_aba_sparsity(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for n in (6, 12, 24):
        chain = robokit.serial_chain(n, axes="random", rng=rng)
        model, data = chain.model, chain.data
        q = rng.uniform(-np.pi, np.pi, n)
        v = rng.normal(size=n)
        tau = rng.normal(scale=5.0, size=n)
        M = pin.crba(model, data, q)
        printed.append(mass_matrix_density(M))
        dense = np.linalg.solve(M, tau - pin.nonLinearEffects(model, data, q, v))  # the naive O(n³) solve
        qdd = textbook.forward_dynamics(chain, q, v, tau)
        scale = np.linalg.norm(dense)
        corrected.append(
            max(np.linalg.norm(qdd - dense), np.linalg.norm(qdd - pin.aba(model, data, q, v, tau))) / scale
        )
    return min_error(printed), max_error(corrected)


# ---------------------------------------------------------------------------------------------------------
# The errata
# ---------------------------------------------------------------------------------------------------------

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        section="5.1",
        title="the action is least only over short durations: in general it is stationary",
        printed=(
            "Almost all physical problems, from mechanics to relativity, follow the least-action principle. "
            "This principle states that the actual motion of a system is the one that minimizes a certain "
            "quantity, called the action. In mechanics, it corresponds to the minimization of the integral of"
            " the kinetic-potential energies over time."
        ),
        corrected=(
            "Hamilton's principle: the actual motion makes the action S = ∫(T − V)dt stationary, δS = 0 for "
            "every variation that keeps the end points; it is a minimum only over short enough durations "
            "(before the first conjugate point: T < π/ω₀ for an oscillator of pulsation ω₀)"
        ),
        explanation=(
            "For a harmonic oscillator over more than half a period, the variation ε sin(πt/T) lowers the "
            "action of the true motion by ε²T(k − mπ²/T²)/4: the true motion is a saddle point of S, where "
            "only the first variation vanishes."
        ),
        metric=(
            "40 random oscillators m ẍ = −k x over T ∈ [1.1, 1.9]·π/ω₀ with random end points, actions by "
            "48-point Gauss–Legendre quadrature of the closed-form motion x*; printed: min over the samples "
            "of (S[x*] − S[x* + εη])/(½m∫(εη̇)²dt), η = sin(πt/T) (> 0: x* is not the minimiser; exactly "
            "(ω₀T/π)² − 1); corrected: max of the first variation |dS/dε| along a random η = Σⱼ≤₄ cⱼ "
            "sin(jπt/T) (central difference) over ∫(|m ẋ* η̇| + |k x* η|)dt"
        ),
        check=_check_least_action,
        threshold=0.1,
        tolerance=1e-09,
        kind="remark",
        hypothesis=(
            "a short enough duration, before the first conjugate point (T < π/ω₀ for an oscillator of "
            "pulsation ω₀), where the stationary action is a minimum; in general the true motion makes the "
            "action stationary (Hamilton's principle, still called “least action”)"
        ),
    ),
    Erratum(
        section="5.1",
        title="Gauss's principle: 𝒟 is minimised over q̈, against the free motion",
        printed=(
            "𝒟 := Σₖ ½(ẍₖ − ẍ̲ₖ)ᵀ mₖ (ẍₖ − ẍ̲ₖ) + ½(ω̇ₖ − ω̲̇ₖ)ᵀ Iₖ (ω̇ₖ − ω̲̇ₖ) (5.1.1), a kinetic metric "
            "of least deviation between the actual motion of the robot and the desired motion … the "
            "least-action principle states that the actual motion of the robot is the one that minimizes 𝒟 … "
            "min_{ẍₖ, ω̇ₖ} 𝒟 (5.1.2)"
        ),
        corrected=(
            "Gauss's principle of least constraint (not the least-action principle): q̈ = argmin_q̈ 𝒟 − "
            "τᵀq̈, the bodies' accelerations being those the joints allow, ẍₖ = Jₖq̈ + J̇ₖq̇ and ω̇ₖ = "
            "J_ω,ₖq̈ + J̇_ω,ₖq̇, and the underlined ones those body k would have if it were free, ẍ̲ₖ = g "
            "and ω̲̇ₖ = −Iₖ⁻¹(ωₖ × Iₖωₖ) (not a desired motion); the minimiser solves M q̈ + C(q, q̇)q̇ + "
            "G(q) = τ"
        ),
        explanation=(
            "Minimised over the body accelerations with nothing tying them to the joints, 𝒟 ≥ 0 is 0 at ẍₖ = "
            "ẍ̲ₖ, ω̇ₖ = ω̲̇ₖ: the print returns its own underlined accelerations (free fall, with Gauss's), "
            "not the robot's motion, and the motor torques appear nowhere."
        ),
        metric=(
            "kinetic-metric distance √(2𝒟) between the minimiser's body accelerations (ẍₖ, ω̇ₖ, world axes) "
            "and those of the true motion q̈ = pin.aba(q, q̇, τ), over that of the true ones from 0, max "
            "over 10 random (q, q̇, τ) on planar_double_pendulum and 10 on panda; printed: the minimiser of "
            "(5.1.2) as printed, the underlined accelerations read as the free ones; corrected: the "
            "minimiser over q̈ (solved as the quadratic in q̈ it is)"
        ),
        check=_check_gauss,
        threshold=0.1,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "printed_gauss_minimiser: the minimiser of (5.1.2) as printed, min over ẍₖ, ω̇ₖ of 𝒟 with nothing"
            " tying them to the joints (it returns the underlined accelerations, read as the free ones, "
            "Gauss's), on planar_double_pendulum and panda"
        ),
        truth=(
            "the body accelerations of the true motion q̈ = pin.aba(q, q̇, τ), by Pinocchio's forward "
            "kinematics, in the kinetic metric of (5.1.1)"
        ),
    ),
    Erratum(
        section="5.1",
        title="(5.1.3): C(q, q̇) is the Coriolis vector, and F carries τ: it is not a function of q alone",
        printed=(
            "M(q)q̈ + C(q, q̇) − F(q) = 0 (5.1.3) where M(q) is the mass matrix, C(q, q̇) is the Coriolis "
            "matrix, and F(q) is the vector of forces applied to the joints."
        ),
        corrected=(
            "M(q)q̈ + C(q, q̇) − F = 0 with C(q, q̇) the vector of Coriolis and centrifugal forces (the "
            "Coriolis matrix times q̇, as §5.2–5.6 use it) and F = τ − G(q) the generalised forces applied to"
            " the joints, gravity's included (+ J_cᵀλ_c with contacts, §5.2): F depends on the torques τ, it "
            "is F(q, τ), not F(q)"
        ),
        explanation=(
            "Read as §5.2–5.6 use it, with C the Coriolis vector and F the forces applied to the joints, "
            "gravity's included, the equation is exact. Two words are loose: “the Coriolis matrix” (a matrix "
            "cannot be added to the vectors M q̈ and F: it is the matrix times q̇), and “F(q)”: the applied "
            "forces depend on the torques, and no function of q alone fits two motions through the same q "
            "with different torques."
        ),
        metric=(
            "relative residual ‖M q̈ + C q̇ − F‖/(‖M q̈‖ + ‖C q̇‖ + ‖G‖ + ‖τ‖) on true motions q̈ = "
            "pin.aba(q, q̇, τ) (M = pin.crba, C = pin.computeCoriolisMatrix, G = "
            "pin.computeGeneralizedGravity), 8 random q × 4 random (q̇, τ) on planar_double_pendulum and on "
            "panda; printed: F = F(q), a function of q alone (per q, the least-squares F of its 4 motions), "
            "max over the samples; corrected: F = τ − G(q), i.e. M q̈ + C q̇ + G − τ"
        ),
        check=_check_equation_of_motion,
        threshold=0.1,
        tolerance=1e-09,
        kind="remark",
        hypothesis=(
            "C(q, q̇) the Coriolis and centrifugal vector (the Coriolis matrix times q̇) and F the "
            "generalised forces applied to the joints with gravity's, F = τ − G(q): a function of q and of "
            "the torques τ"
        ),
    ),
    Erratum(
        section="5.2",
        title="the ABA is O(n) by recursion on the tree, not by a sparse M",
        printed=(
            "Note that naive algorithms for solving the direct dynamics problem have a complexity of O(n³), "
            "which is prohibitive for large systems. However, the articulated body algorithm has a "
            "complexity of O(n), which makes it tractable for large systems. Such improvements come from the "
            "structure of the mass matrix, which is often sparse since parts of the robots are not "
            "connected."
        ),
        corrected=(
            "The ABA is O(n) because it never forms M: it propagates articulated-body inertias from the "
            "leaves to the root and accelerations back, a fixed amount of work per joint on any tree. M is "
            "full on a serial chain (every joint moves every body after it: n² non-zeros, so any method that "
            "reads M is Ω(n²)); the branch-induced sparsity of M (separate limbs) is what sparse "
            "factorisations of M exploit, not the ABA"
        ),
        explanation=(
            "On a serial chain of revolute joints M(q) has no zero entry, yet the ABA solves M q̈ = τ − C q̇ "
            "− G exactly in a fixed amount of work per joint: the O(n) owes nothing to a sparse M (its "
            "measured exponent is in `robokit bench dynamics`)."
        ),
        metric=(
            "random serial chains of n = 6, 12, 24 revolute joints (robokit.serial_chain, random axes); "
            "printed: the smallest density of M = pin.crba (fraction of entries above 1e-12·max|M|; a sparse "
            "matrix has density ≪ 1); corrected: max relative error of robokit.textbook.dynamics."
            "forward_dynamics (ABA in numpy, M never formed) against the dense solve M⁻¹(τ − nle) and "
            "pin.aba — this shows the recursion is exact on a full M (it needs no sparsity), not its cost: "
            "the O(n) is measured by `robokit bench dynamics` (scaling section, pin.aba on serial chains, "
            "metric scaling_exponent)"
        ),
        check=_check_aba_sparsity,
        threshold=0.5,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "the claim that the O(n) “comes from the structure of the mass matrix, which is often sparse”, on"
            " random serial chains (n = 6, 12, 24) where the ABA is O(n): the density of their M"
        ),
        truth=(
            "M = pin.crba (density 1: no zero entry), and the ABA of robokit.textbook.dynamics.forward_dynamics "
            "(M never formed) exact against the dense solve and pin.aba"
        ),
    ),
    Erratum(
        section="5.2",
        title="the RNEA integrates nothing over time: it evaluates one instant's (q, q̇, q̈, λ_c)",
        printed=(
            "Conversely, the inverse dynamics problem consists in finding the forces applied to the robot "
            "given its motion. Schematically, the problem can be written as: τ = InverseDynamics(q, q̇, q̈, "
            "λ_c). This is used in control, and can also be solved by integrating the equations of motion "
            "over time (recursive Newton-Euler algorithm)."
        ),
        corrected=(
            "τ = InverseDynamics(q, q̇, q̈, λ_c) = M(q)q̈ + C(q, q̇)q̇ + G(q) − J_cᵀλ_c is evaluated at one "
            "instant by the recursive Newton-Euler algorithm: one pass over the bodies from the root for "
            "their velocities and accelerations, one back for the forces; nothing is integrated over time, "
            "and no time history is needed"
        ),
        explanation=(
            "The first two sentences are right; the last one is false. Integrating the equations of motion "
            "over time is what forward dynamics does (a simulation: the motion from the torques), and a time "
            "integral depends on the whole past motion, while the torque at an instant depends on that "
            "instant's (q, q̇, q̈, λ_c) alone, which is all the RNEA it names reads: it integrates nothing."
        ),
        metric=(
            "panda ('panda_hand'), 10 random instants (q, q̇, q̈); printed: relative difference of ∫₀ᵀ τ dt, "
            "the equations of motion M q̈ + C q̇ + G integrated over time (T = 0.5 s, 48-point "
            "Gauss–Legendre, τ(t) by pin.rnea), along two motions that reach the same instant with different "
            "pasts (cubic paths, jerks ~ N(0, 4²)): what is integrated over time depends on the past, min "
            "over the instants; corrected: max ‖RNEA(q, q̇, q̈, f) − τ‖/‖τ‖ from the one instant, q̈ = "
            "pin.aba(q, q̇, τ, f) with random τ and a random external force f on the hand's joint (no time "
            "integration)"
        ),
        check=_check_rnea_one_instant,
        threshold=0.01,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "the claim that τ = InverseDynamics(q, q̇, q̈, λ_c) is solved by integrating the equations of "
            "motion over time: ∫₀ᵀ (M q̈ + C q̇ + G) dt along two motions of panda that reach the same instant "
            "(q, q̇, q̈) from different pasts"
        ),
        truth=(
            "the torque at that instant by pin.rnea (one instant's state, the same for both pasts), checked "
            "against pin.aba with an external force"
        ),
    ),
)
