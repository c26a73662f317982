"""Errata of Chapter 2 (position and orientation), found by computation.

The ``printed_*`` functions are the formulas of Chapter 2 transcribed exactly as printed, in plain numpy: no
guard against division by zero, no clipping, no special case the notes do not print. Some of them are right
(they are here because a wrong formula uses them, and the tests check that they agree with Pinocchio); the
wrong ones have an :class:`~robokit.errata.Erratum` in :data:`ERRATA`, whose check measures the printed
formula and the textbook layer (:mod:`robokit.textbook.spatial`) against Pinocchio on the same inputs.

Each entry is an error (the check runs the printed formula or claim itself, as printed, against the truth) or a
remark (true as printed under a hypothesis it leaves unsaid, which the entry states). Withdrawn after a read
under the notes' most natural reading: "SE(3) = ℝ³ × SO(3)" of §2.6.1, a set equality the notes print
correctly (and give no group law for): its stray "x" is mentioned in the §2.6.1 error.

Conventions: rotation vectors w ∈ ℝ³ (3,), rotations R (3, 3), homogeneous transforms M (4, 4), twists
ν = [v; w] (6,), quaternions ε = (ε1, ε2, ε3, ε4) = (x, y, z, w), Euler angles (γ, β, α) = (roll, pitch, yaw).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from robokit import _validate
from robokit.errata import Erratum, max_error, min_error
from robokit.errors import NotARotation
from robokit.textbook import spatial as tb

__all__ = [
    "ERRATA",
    "printed_angular_velocity",
    "printed_exp3",
    "printed_exp6",
    "printed_hat",
    "printed_hat_cubed",
    "printed_hat_squared",
    "printed_is_rigid_motion",
    "printed_is_rotation",
    "printed_log3",
    "printed_log6",
    "printed_matrix_to_quat",
    "printed_matrix_to_rpy",
    "printed_quat_to_matrix",
    "printed_rotation_ode_solution",
    "printed_rpy_to_matrix",
    "printed_se3_distance",
    "printed_se3_inverse",
    "printed_twist_of_curve",
]


# ---------------------------------------------------------------------------------------------------------
# The printed formulas
# ---------------------------------------------------------------------------------------------------------


def printed_is_rotation(R: np.ndarray, tol: float = 1e-9) -> bool:
    """§2.2.3: "R = [X̂ Ŷ Ẑ] ∈ SO(3) if and only if" the three dot products vanish and the columns are unit."""
    X, Y, Z = R[:, 0], R[:, 1], R[:, 2]
    equations = (X @ Y, Y @ Z, Z @ X, X @ X - 1.0, Y @ Y - 1.0, Z @ Z - 1.0)
    return all(abs(e) <= tol for e in equations)


def printed_rpy_to_matrix(gamma: float, beta: float, alpha: float) -> np.ndarray:
    """§2.3.1: ᴬ_B R(γ, β, α) = R_Z(α) R_Y(β) R_X(γ), the three printed matrices multiplied. (3, 3)."""
    ca, sa, cb, sb, cg, sg = (
        np.cos(alpha),
        np.sin(alpha),
        np.cos(beta),
        np.sin(beta),
        np.cos(gamma),
        np.sin(gamma),
    )
    Rz = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cg, -sg], [0.0, sg, cg]])
    return Rz @ Ry @ Rx


def printed_matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """§2.3.1: β = atan2(−r31, √(r11² + r21²)), α = atan2(r21/cos β, r11/cos β),
    γ = atan2(r32/cos β, r33/cos β).

    Returns (γ, β, α) [rad].
    """
    beta = np.arctan2(-R[2, 0], np.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2))
    alpha = np.arctan2(R[1, 0] / np.cos(beta), R[0, 0] / np.cos(beta))
    gamma = np.arctan2(R[2, 1] / np.cos(beta), R[2, 2] / np.cos(beta))
    return float(gamma), float(beta), float(alpha)


def printed_quat_to_matrix(eps: np.ndarray) -> np.ndarray:
    """§2.3.2: the rotation R_ε of the unit quaternion ε = (ε1, ε2, ε3, ε4). Returns (3, 3)."""
    e1, e2, e3, e4 = eps
    return np.array(
        [
            [1 - 2 * e2**2 - 2 * e3**2, 2 * (e1 * e2 - e3 * e4), 2 * (e1 * e3 + e2 * e4)],
            [2 * (e1 * e2 + e3 * e4), 1 - 2 * e1**2 - 2 * e3**2, 2 * (e2 * e3 - e1 * e4)],
            [2 * (e1 * e3 - e2 * e4), 2 * (e2 * e3 + e1 * e4), 1 - 2 * e1**2 - 2 * e2**2],
        ]
    )


def printed_matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """§2.3.2, "the invert operation": ε4 = ½√(1 + r11 + r22 + r33), ε1 = (r32 − r23)/(4ε4), ... (4,)."""
    e4 = 0.5 * np.sqrt(1 + R[0, 0] + R[1, 1] + R[2, 2])
    e1 = (R[2, 1] - R[1, 2]) / (4 * e4)
    e2 = (R[0, 2] - R[2, 0]) / (4 * e4)
    e3 = (R[1, 0] - R[0, 1]) / (4 * e4)
    return np.array([e1, e2, e3, e4])


def printed_angular_velocity(R_dot: np.ndarray) -> np.ndarray:
    """§2.4: "The angular velocity ... is defined as the derivative of the rotation matrix": W = Ṙ (3, 3)."""
    return R_dot


def printed_rotation_ode_solution(R0: np.ndarray, W: np.ndarray, t: float) -> np.ndarray:
    """§2.4: the solution of Ṙ = WR, R(0) = R₀, printed as R(t) = R₀ exp(Wt) (matrix exponential). (3, 3)."""
    return R0 @ expm(W * t)


def printed_hat(w: np.ndarray) -> np.ndarray:
    """§2.4: ŵ = W = [[0, −w_z, w_y], [w_z, 0, −w_x], [−w_y, w_x, 0]] = w × ·. Returns (3, 3)."""
    wx, wy, wz = w
    return np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])


def printed_hat_squared(w: np.ndarray) -> np.ndarray:
    """§2.4: "ŵ² = wwᵀ − I₃". Returns (3, 3)."""
    return np.outer(w, w) - np.eye(3)


def printed_hat_cubed(w: np.ndarray) -> np.ndarray:
    """§2.4: "ŵ³ = −ŵ". Returns (3, 3)."""
    return -printed_hat(w)


def printed_exp3(w: np.ndarray, t: float = 1.0) -> np.ndarray:
    """Eq. (2.4.2), repeated in §2.5: exp(tW) = I₃ + sin(t) ŵ + (1 − cos t)/t ŵ². Returns (3, 3)."""
    W = printed_hat(w)
    return np.eye(3) + np.sin(t) * W + (1 - np.cos(t)) / t * (W @ W)


def printed_log3(R: np.ndarray) -> np.ndarray:
    """§2.5: ‖w‖ = cos⁻¹((Tr R − 1)/2) and w = ‖w‖/(2 sin ‖w‖) (r32 − r23, r13 − r31, r21 − r12). (3,)."""
    norm_w = np.arccos((np.trace(R) - 1) / 2)
    return norm_w / (2 * np.sin(norm_w)) * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def printed_is_rigid_motion(
    g: Callable[[np.ndarray], np.ndarray], points: np.ndarray, tol: float = 1e-9
) -> bool:
    """§2.6.1: g ∈ SE(3) ⇔ ∀x, y: ‖g(x) − g(y)‖ = ‖x − y‖, tested on the pairs (points[2k], points[2k+1]).

    ``g`` is a callable ℝ³ → ℝ³, ``points`` (2n, 3) [m].
    """
    images = np.array([g(p) for p in points])
    d_before = np.linalg.norm(points[0::2] - points[1::2], axis=1)
    d_after = np.linalg.norm(images[0::2] - images[1::2], axis=1)
    return bool(np.all(np.abs(d_after - d_before) <= tol * (1.0 + d_before)))


def printed_se3_inverse(M: np.ndarray) -> np.ndarray:
    """§2.6.2: M⁻¹ = [[Rᵀ, −Rᵀt], [0, 1]]. Returns (4, 4)."""
    R, t = M[:3, :3], M[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ t
    return out


def printed_twist_of_curve(R: np.ndarray, R_dot: np.ndarray, t: np.ndarray, t_dot: np.ndarray) -> np.ndarray:
    """§2.6.3: Ṁ(s)M(s)⁻¹ = [[ṘRᵀ, t − ṘRᵀt], [0₃, 1]] as printed (``t_dot`` is not used: it is not printed).

    Returns (4, 4).
    """
    W = R_dot @ R.T
    out = np.zeros((4, 4))
    out[:3, :3] = W
    out[:3, 3] = t - W @ t
    out[3, 3] = 1.0
    return out


def printed_exp6(nu: np.ndarray) -> np.ndarray:
    """§2.6.3: exp(v, w) = [[exp_so(3)(w), (1/‖w‖)(wwᵀv + (I₃ − exp_so(3)(w)) w × v)], [0, 1]].

    ``nu`` = [v; w] (6,). exp_so(3)(w) is the true rotation exponential (Pinocchio), so that only the printed
    translation is tested. Returns (4, 4).
    """
    v, w = nu[:3], nu[3:]
    R = pin.exp3(w)
    out = np.eye(4)
    out[:3, :3] = R
    out[:3, 3] = (1 / np.linalg.norm(w)) * (np.outer(w, w) @ v + (np.eye(3) - R) @ np.cross(w, v))
    return out


def printed_log6(M: np.ndarray) -> np.ndarray:
    """§2.6.3: w = log_SO(3)(R) and v = ‖w‖(wwᵀ + (I − R)W)⁻¹ t.

    log_SO(3) is the true rotation logarithm (Pinocchio), so that only the printed v is tested (the printed
    log_SO(3) of §2.5 has its own erratum). Returns [v; w] (6,).
    """
    R, t = M[:3, :3], M[:3, 3]
    w = pin.log3(R)
    W = printed_hat(w)
    v = np.linalg.norm(w) * np.linalg.solve(np.outer(w, w) + (np.eye(3) - R) @ W, t)
    return np.concatenate([v, w])


def printed_se3_distance(M1: np.ndarray, M2: np.ndarray) -> float:
    """§2.6.3: d(M₁, M₂) = ‖log_SE(3)(M₁⁻¹M₂)‖ with a correct log_SE(3) (the textbook's) [m and rad mixed]."""
    return float(np.linalg.norm(tb.log6(printed_se3_inverse(M1) @ M2)))


# ---------------------------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------------------------


def _unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    x = rng.normal(size=(n, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def _rotation_vectors(rng: np.random.Generator, n: int, angles: np.ndarray | None = None) -> np.ndarray:
    """n rotation vectors θk: random unit axes k, angles θ uniform in (0, π) unless given (n,)."""
    theta = rng.uniform(0.0, np.pi, size=n) if angles is None else np.asarray(angles, dtype=float)
    return _unit_vectors(rng, n) * theta[:, None]


def _with_near_singular(
    rng: np.random.Generator, n_random: int, singular: tuple[float, ...], n_each: int
) -> np.ndarray:
    """``n_random`` rotation vectors, angles uniform in (0, π), then ``n_each`` per angle of ``singular``."""
    angles = np.concatenate(
        [rng.uniform(0.0, np.pi, n_random), np.repeat(np.asarray(singular, float), n_each)]
    )
    return _rotation_vectors(rng, angles.size, angles)


def _rotation_distance_to_so3(A: np.ndarray) -> float:
    """‖A − Π(A)‖_F, the Frobenius distance of A to the nearest rotation Π(A) (SVD, det forced to +1)."""
    return float(np.linalg.norm(A - _validate.project_to_rotation(A)))


# ---------------------------------------------------------------------------------------------------------
# Checks: each returns (printed_error, corrected_error)
# ---------------------------------------------------------------------------------------------------------


def _check_so3_criterion(rng: np.random.Generator) -> tuple[float, float]:
    rotations = [pin.exp3(w) for w in _rotation_vectors(rng, 100)]
    reflections = [-pin.exp3(w) for w in _rotation_vectors(rng, 100)]
    others = list(rng.normal(size=(100, 3, 3)))
    printed, corrected = [], []
    for A in rotations + reflections + others:
        dist = _rotation_distance_to_so3(A)
        if printed_is_rotation(A):
            printed.append(dist)
        try:
            _validate.rotation(A, tol=1e-9)
        except NotARotation:
            continue
        corrected.append(dist)
    return (
        max_error(printed, "matrices the printed criterion accepts"),
        max_error(corrected, "matrices the corrected criterion accepts"),
    )


def _check_gimbal_lock_claim(rng: np.random.Generator) -> tuple[float, float]:
    n = 200
    gamma, alpha = rng.uniform(-np.pi, np.pi, (2, n))
    beta = rng.uniform(-1.2, 1.2, n)
    sigma_generic = []
    for g, b, a in zip(gamma, beta, alpha, strict=True):
        R = pin.rpy.rpyToMatrix(g, b, a)
        R_other = pin.rpy.rpyToMatrix(g + np.pi, np.pi - b, a + np.pi)  # a second triple of the same rotation
        if np.linalg.norm(R - R_other) <= 1e-12:
            J = pin.rpy.computeRpyJacobian(np.array([g, b, a]))
            sigma_generic.append(np.linalg.svd(J, compute_uv=False)[-1])
    sigma_lock = []
    for sign in (1.0, -1.0):
        for g, a in rng.uniform(-np.pi, np.pi, (50, 2)):
            J = pin.rpy.computeRpyJacobian(np.array([g, sign * np.pi / 2, a]))
            sigma_lock.append(np.linalg.svd(J, compute_uv=False)[-1])
    printed = min_error(sigma_generic, "triples whose second triple gives the same R")
    return printed, max_error(sigma_lock, "triples at β = ±π/2")


def _gimbal_rotations(rng: np.random.Generator) -> list[np.ndarray]:
    rotations = []
    for g, a, b in zip(
        *rng.uniform(-np.pi, np.pi, (2, 200)), rng.uniform(-np.pi / 2, np.pi / 2, 200), strict=True
    ):
        rotations.append(pin.rpy.rpyToMatrix(g, b, a))
    for b in (np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9, -np.pi / 2 + 1e-9):
        for g, a in rng.uniform(-np.pi, np.pi, (25, 2)):
            rotations.append(pin.rpy.rpyToMatrix(g, b, a))
    rotations.append(np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]))  # R_Z(π/2) R_Y(π/2)
    return rotations


def _check_matrix_to_rpy(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    with np.errstate(divide="ignore", invalid="ignore"):
        for R in _gimbal_rotations(rng):
            printed.append(np.linalg.norm(pin.rpy.rpyToMatrix(np.array(printed_matrix_to_rpy(R))) - R))
            corrected.append(np.linalg.norm(pin.rpy.rpyToMatrix(tb.matrix_to_rpy(R)) - R))
    return max_error(printed), max_error(corrected)


def _quat_matrix(eps: np.ndarray) -> np.ndarray:
    """R_ε by Pinocchio (coefficients x, y, z, w; not normalised, so a non-unit ε shows)."""
    return pin.Quaternion(np.asarray(eps, dtype=float)).toRotationMatrix()


def _check_matrix_to_quat(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    ws = _with_near_singular(rng, 200, (np.pi - 1e-7, np.pi - 1e-9, np.pi), 20)
    with np.errstate(divide="ignore", invalid="ignore"):
        for w in ws:
            R = pin.exp3(w)
            printed.append(np.linalg.norm(_quat_matrix(printed_matrix_to_quat(R)) - R))
            corrected.append(np.linalg.norm(_quat_matrix(tb.matrix_to_quat(R)) - R))
    return max_error(printed), max_error(corrected)


def _rotation_curve(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R(s) = exp3(a s + b s²) R₀ at a random s ∈ (0, 1): returns R, Ṙ (central difference, h = 1e-6), a."""
    a, b = rng.normal(size=(2, 3))
    R0 = pin.exp3(_rotation_vectors(rng, 1)[0])
    s, h = rng.uniform(0.0, 1.0), 1e-6

    def R_of(x: float) -> np.ndarray:
        return pin.exp3(a * x + b * x**2) @ R0

    return R_of(s), (R_of(s + h) - R_of(s - h)) / (2 * h), a


def _check_angular_velocity(rng: np.random.Generator) -> tuple[float, float]:
    printed: list[float] = []
    corrected: list[float] = []
    for _ in range(100):
        R, R_dot, _ = _rotation_curve(rng)
        for X, out in ((printed_angular_velocity(R_dot), printed), (R_dot @ R.T, corrected)):
            out.append(np.linalg.norm(X + X.T) / np.linalg.norm(X))
    return max_error(printed), max_error(corrected)


def _check_rotation_ode(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(20):
        w = rng.normal(size=3)
        W = printed_hat(w)
        R0 = pin.exp3(_rotation_vectors(rng, 1)[0])
        T = rng.uniform(0.5, 2.0)
        sol = solve_ivp(
            lambda _s, y, W=W: (W @ y.reshape(3, 3)).ravel(),
            (0.0, T),
            R0.ravel(),
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
        )
        R_ode = sol.y[:, -1].reshape(3, 3)
        printed.append(np.linalg.norm(printed_rotation_ode_solution(R0, W, T) - R_ode))
        corrected.append(np.linalg.norm(tb.exp3(w * T) @ R0 - R_ode))
    return max_error(printed), max_error(corrected)


def _check_nilpotent(rng: np.random.Generator) -> tuple[float, float]:
    ws = _unit_vectors(rng, 200) * rng.uniform(0.1, 10.0, (200, 1))
    printed, corrected = [], []
    for w in ws:
        W = printed_hat(w)
        W3 = W @ W @ W
        n3 = np.linalg.norm(w) ** 3
        printed.append(np.linalg.norm(W3) / n3)
        corrected.append(np.linalg.norm(W3 + (w @ w) * W) / n3)
    return min_error(printed), max_error(corrected)


def _check_hat_identities(rng: np.random.Generator) -> tuple[float, float]:
    ws = _unit_vectors(rng, 200) * np.exp(rng.uniform(np.log(0.1), np.log(10.0), (200, 1)))
    printed, corrected = [], []
    for w in ws:
        W = tb.skew(w)
        W2, W3 = W @ W, W @ W @ W
        n2, n3 = np.linalg.norm(W2), np.linalg.norm(W3)
        printed.append(
            max(
                np.linalg.norm(W2 - printed_hat_squared(w)) / n2,
                np.linalg.norm(W3 - printed_hat_cubed(w)) / n3,
            )
        )
        corrected.append(
            max(
                np.linalg.norm(W2 - (np.outer(w, w) - (w @ w) * np.eye(3))) / n2,
                np.linalg.norm(W3 + (w @ w) * W) / n3,
            )
        )
    return max_error(printed), max_error(corrected)


def _check_exp3(rng: np.random.Generator) -> tuple[float, float]:
    ts = np.concatenate([rng.uniform(0.0, 2 * np.pi, 200), np.repeat([1e-9, 1e-5, np.pi - 1e-9, np.pi], 20)])
    axes = _unit_vectors(rng, ts.size)
    printed, corrected = [], []
    for k, t in zip(axes, ts, strict=True):
        truth = pin.exp3(t * k)
        printed.append(np.linalg.norm(printed_exp3(k, t) - truth))
        corrected.append(np.linalg.norm(tb.exp3(t * k) - truth))
    return max_error(printed), max_error(corrected)


def _check_log3(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    with np.errstate(divide="ignore", invalid="ignore"):
        for w in _with_near_singular(rng, 200, (1e-9, 1e-5, np.pi - 1e-7, np.pi - 1e-9), 20):
            R = pin.exp3(w)
            truth = pin.log3(R)
            printed.append(np.linalg.norm(printed_log3(R) - truth))
            corrected.append(np.linalg.norm(tb.log3(R) - truth))
    return max_error(printed), max_error(corrected)


def _check_log_inverse(rng: np.random.Generator) -> tuple[float, float]:
    beyond = _rotation_vectors(rng, 200, rng.uniform(np.pi + 1e-3, 4 * np.pi, 200))
    printed = [np.linalg.norm(tb.log3(pin.exp3(w)) - w) for w in beyond]
    inside = _rotation_vectors(rng, 200, rng.uniform(0.0, np.pi - 1e-6, 200))
    corrected = [np.linalg.norm(tb.log3(pin.exp3(w)) - w) for w in inside]
    corrected += [np.linalg.norm(pin.exp3(tb.log3(R)) - R) for R in (pin.exp3(w) for w in beyond)]
    return max_error(printed), max_error(corrected)


def _check_rigid_definition(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for k in range(200):
        R = pin.exp3(_rotation_vectors(rng, 1)[0])
        A = R if k % 2 == 0 else -R  # every other map is a reflection composed with a rotation
        t = rng.normal(size=3)

        def g(x: np.ndarray, A: np.ndarray = A, t: np.ndarray = t) -> np.ndarray:
            return A @ x + t

        points = rng.normal(size=(40, 3))
        g0 = g(np.zeros(3))
        linear = np.column_stack([g(e) - g0 for e in np.eye(3)])
        dist = _rotation_distance_to_so3(linear)
        if not printed_is_rigid_motion(g, points):
            continue
        printed.append(dist)
        x, y = points[0::2], points[1::2]
        cross_kept = all(
            np.linalg.norm(np.cross(g(a) - g0, g(b) - g0) - (g(np.cross(a, b)) - g0))
            <= 1e-9 * (1 + np.linalg.norm(a) * np.linalg.norm(b))
            for a, b in zip(x, y, strict=True)
        )
        if cross_kept:
            corrected.append(dist)
    return (
        max_error(printed, "maps the printed criterion accepts"),
        max_error(corrected, "maps that also keep the vector product"),
    )


def _check_twist_of_curve(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    h = 1e-6
    for _ in range(100):
        phi0, phi1 = rng.normal(size=(2, 6))
        s = rng.uniform(0.0, 1.0)

        def M_of(x: float, phi0: np.ndarray = phi0, phi1: np.ndarray = phi1) -> np.ndarray:
            return pin.exp6(phi0 + phi1 * x).homogeneous

        M, M_plus, M_minus = M_of(s), M_of(s + h), M_of(s - h)
        R, t = M[:3, :3], M[:3, 3]
        R_dot, t_dot = (
            (M_plus[:3, :3] - M_minus[:3, :3]) / (2 * h),
            (M_plus[:3, 3] - M_minus[:3, 3]) / (2 * h),
        )
        phi = phi0 + phi1 * s
        nu = pin.exp6(phi).action @ pin.Jexp6(phi) @ phi1  # exact spatial twist ṀM⁻¹ by Pinocchio
        truth = np.zeros((4, 4))
        truth[:3, :3], truth[:3, 3] = pin.skew(nu[3:]), nu[:3]
        printed.append(np.linalg.norm(printed_twist_of_curve(R, R_dot, t, t_dot) - truth))
        W = R_dot @ R.T
        fixed = np.zeros((4, 4))
        fixed[:3, :3], fixed[:3, 3] = W, t_dot - W @ t
        corrected.append(np.linalg.norm(fixed - truth))
    return max_error(printed), max_error(corrected)


def _twists(
    rng: np.random.Generator, n: int, singular: tuple[float, ...], n_each: int, low: float
) -> np.ndarray:
    angles = np.concatenate(
        [rng.uniform(low, np.pi - low, n), np.repeat(np.asarray(singular, float), n_each)]
    )
    w = _rotation_vectors(rng, angles.size, angles)
    return np.hstack([rng.normal(size=w.shape), w])


def _check_exp6(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for nu in _twists(rng, 200, (1e-9, 1e-5, np.pi - 1e-9), 20, 0.05):
        truth = pin.exp6(nu).homogeneous
        printed.append(np.linalg.norm(printed_exp6(nu) - truth))
        corrected.append(np.linalg.norm(tb.exp6(nu) - truth))
    return max_error(printed), max_error(corrected)


def _check_log6(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for nu in _twists(rng, 200, (1e-5,), 20, 1e-3):
        M = pin.exp6(nu)
        truth = pin.log6(M).vector
        printed.append(np.linalg.norm(printed_log6(M.homogeneous) - truth))
        corrected.append(np.linalg.norm(tb.log6(M.homogeneous) - truth))
    return max_error(printed), max_error(corrected)


def _check_se3_distance(rng: np.random.Generator) -> tuple[float, float]:
    def product_metric(A: np.ndarray, B: np.ndarray) -> float:
        theta = np.linalg.norm(tb.log3(A[:3, :3].T @ B[:3, :3]))
        return float(np.hypot(theta, np.linalg.norm(B[:3, 3] - A[:3, 3])))

    printed, corrected = [], []
    for _ in range(1000):
        A, B, C = (pin.exp6(rng.normal(size=6) * rng.uniform(0.1, 3.0)).homogeneous for _ in range(3))
        printed.append(printed_se3_distance(A, C) - printed_se3_distance(A, B) - printed_se3_distance(B, C))
        corrected.append(product_metric(A, C) - product_metric(A, B) - product_metric(B, C))
    # the excess is clipped at 0 (np.maximum keeps a NaN, where the built-in max would drop it)
    return max_error(np.maximum(printed, 0.0)), max_error(np.maximum(corrected, 0.0))


# ---------------------------------------------------------------------------------------------------------
# The errata
# ---------------------------------------------------------------------------------------------------------

_NAN_NOTE = " (nan: the printed formula returned NaN on some of these inputs)"

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        section="2.2.3",
        title="the six orthonormality equations admit reflections",
        printed=(
            "If we write: R = [X̂ Ŷ Ẑ] Then R ∈ SO(3) if and only if: X̂·Ŷ = 0, Ŷ·Ẑ = 0, Ẑ·X̂ = 0 and X̂·X̂ "
            "= 1, Ŷ·Ŷ = 1, Ẑ·Ẑ = 1"
        ),
        corrected="R ∈ SO(3) ⇔ those six equations and det R = +1 (equivalently X̂ × Ŷ = Ẑ), as in (2.2.1)",
        explanation=(
            "The six equations say RᵀR = I₃, which defines O(3): −R and every reflection satisfy them with "
            "det = −1. The condition det R = +1 of (2.2.1) is dropped in the 'if and only if'."
        ),
        metric=(
            "max distance ‖A − Π_SO(3)(A)‖_F to the nearest rotation (SVD) of the matrices the criterion "
            "accepts, among 100 random rotations, 100 reflections −R and 100 random 3×3 matrices; corrected "
            "criterion = robokit._validate.rotation (RRᵀ = I and det R = +1, tolerance 1e-9)"
        ),
        check=_check_so3_criterion,
        threshold=0.5,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "printed_is_rotation(R): the six printed equations, on 100 rotations, 100 reflections −R and 100 "
            "random 3×3 matrices"
        ),
        truth=(
            "the Frobenius distance of R to SO(3) (nearest rotation by the SVD, det forced to +1): 0 exactly "
            "for R ∈ SO(3)"
        ),
    ),
    Erratum(
        section="2.3.1",
        title="“gimbal lock” names the singularity β = ±π/2, not the non-uniqueness",
        printed=(
            "The Euler angles are not unique, as the same rotation can be represented by different sets of "
            "Euler angles. This is called gimbal lock, and is a major drawback of the Euler angles "
            "representation."
        ),
        corrected=(
            "every rotation has two angle triples, (γ, β, α) and (γ + π, π − β, α + π); gimbal lock is the "
            "singularity β = ±π/2, where the map from angle rates to angular velocity loses rank and only "
            "α ∓ γ is defined"
        ),
        explanation=(
            "Away from β = ±π/2 the Euler angles are locally unique and the Jacobian of the angles is well "
            "conditioned although a second triple exists; gimbal lock is the loss of a degree of freedom at "
            "β = ±π/2, not the non-uniqueness."
        ),
        metric=(
            "smallest singular value σ_min of the Euler-angle Jacobian (pin.rpy.computeRpyJacobian); "
            "printed: min over 200 random triples with |β| ≤ 1.2 whose second triple gives the same R (to "
            "1e-12), where the claim would make σ_min = 0; corrected: max σ_min over 100 triples at β = ±π/2"
        ),
        check=_check_gimbal_lock_claim,
        threshold=0.1,
        tolerance=1e-9,
        kind="remark",
        hypothesis=(
            "terminology: “gimbal lock” is the loss of a degree of freedom at β = ±π/2 (the angle rates no "
            "longer span the angular velocities); the non-uniqueness the sentence describes holds at every "
            "rotation, where the angles are still locally unique and well conditioned"
        ),
    ),
    Erratum(
        section="2.3.1",
        title="Euler angles from R: the division by cos β needs cos β ≠ 0",
        printed=(
            "β = atan2(−r31, √(r11² + r21²)), α = atan2(r21/cos β, r11/cos β), "
            "γ = atan2(r32/cos β, r33/cos β)"
        ),
        corrected=(
            "α = atan2(r21, r11), γ = atan2(r32, r33) while cos β > 0; at cos β = 0 (|r31| = 1) only α ∓ γ "
            "is defined: γ = 0, α = atan2(−r12, r22)"
        ),
        explanation=(
            "Dividing by cos β > 0 changes nothing in atan2, and at β = ±π/2 r11, r21, r32, r33 are 0 or "
            "rounding noise: the printed α and γ are then arbitrary and R(γ, β, α) is another rotation."
        ),
        metric=(
            "max round-trip error ‖R(angles(R)) − R‖_F, R(·) = pin.rpy.rpyToMatrix, over 200 random "
            "rotations, 100 at β ∈ {±π/2, ±(π/2 − 1e-9)} and R_Z(π/2)R_Y(π/2) (exact entries)" + _NAN_NOTE
        ),
        check=_check_matrix_to_rpy,
        threshold=0.1,
        tolerance=1e-6,
        kind="remark",
        hypothesis=(
            "cos β ≠ 0 (β ≠ ±π/2): there the printed formula is right (dividing by cos β > 0 changes nothing "
            "in atan2); at gimbal lock its quotients are 0/0 or rounding noise"
        ),
    ),
    Erratum(
        section="2.3.2",
        title="quaternion from R: the division by 4ε₄ needs ε₄ away from 0",
        printed=(
            "ε₄ = ½√(1 + r11 + r22 + r33), ε₁ = (r32 − r23)/(4ε₄), ε₂ = (r13 − r31)/(4ε₄), "
            "ε₃ = (r21 − r12)/(4ε₄)"
        ),
        corrected=(
            "compute first the largest of 4ε₄² = 1 + r11 + r22 + r33, 4ε₁² = 1 + r11 − r22 − r33, ... and "
            "divide by four times that component (≥ ½), e.g. ε₁ = ½√(1 + r11 − r22 − r33), "
            "ε₂ = (r12 + r21)/(4ε₁)"
        ),
        explanation=(
            "At angle θ = π, ε₄ = cos(θ/2) = 0 and the printed formula is 0/0; near π, 1 + Tr R loses all "
            "its digits and the quaternion is wrong by much more than rounding."
        ),
        metric=(
            "max round-trip error ‖R_ε(ε(R)) − R‖_F (R_ε by pin.Quaternion) over 200 random rotations and 20 "
            "per angle θ ∈ {π − 1e-7, π − 1e-9, π}" + _NAN_NOTE
        ),
        check=_check_matrix_to_quat,
        threshold=0.1,
        tolerance=1e-9,
        kind="remark",
        hypothesis=(
            "ε₄ = cos(θ/2) away from 0, i.e. the angle θ away from π: the printed formula is right there; at "
            "θ = π it is 0/0, and near π 1 + Tr R loses its digits"
        ),
    ),
    Erratum(
        section="2.4",
        title="the angular velocity is ṘRᵀ, and so(3) the tangent space at I, not Ṙ and T_R SO(3)",
        printed=(
            "The angular velocity of a body is a vector that describes the rotation of the body in space. It "
            "is defined as the derivative of the rotation matrix with respect to time. Angular velocity "
            "matrices are skew-symmetric matrices, i.e. matrices of the tangent space of SO(3), denoted so(3)"
        ),
        corrected=(
            "the angular velocity w is defined from the derivative of the rotation: W = ŵ = ṘRᵀ ∈ so(3), as "
            "the lines that follow derive (or RᵀṘ in the body frame); so(3) is the tangent space of SO(3) at "
            "the identity, while Ṙ = WR lies in T_R SO(3) = so(3)·R"
        ),
        explanation=(
            "Read whole, the paragraph is right: the angular velocity is a vector w, its matrix W is "
            "skew-symmetric, and the derivation below defines W := ṘRᵀ. Only “defined as the derivative of "
            "the rotation matrix” and “the tangent space of SO(3)” are loose: Ṙ itself is skew-symmetric only"
            " at R = I."
        ),
        metric=(
            "max relative symmetric part ‖X + Xᵀ‖_F / ‖X‖_F of X = Ṙ (printed) and X = ṘRᵀ (corrected), Ṙ by "
            "central differences (h = 1e-6) along 100 random curves R(s) = exp3(as + bs²)R₀"
        ),
        check=_check_angular_velocity,
        threshold=0.1,
        tolerance=1e-6,
        kind="remark",
        hypothesis=(
            "“the derivative of the rotation matrix” read as Ṙ brought back to the identity, ṘRᵀ, and “the "
            "tangent space” as the one at the identity: Ṙ itself is in so(3) only where R = I"
        ),
    ),
    Erratum(
        section="2.4",
        title="Ṙ = WR is solved by exp(Wt)R₀, not R₀exp(Wt)",
        printed=(
            "Note that R(t) is the solution of the differential equation Ṙ = WR, with R(0) = R₀ ∈ SO(3). "
            "The solution is: R(t) = R₀ exp(Wt) where exp(Wt) = Σₙ (Wt)ⁿ/n!"
        ),
        corrected="R(t) = exp(Wt) R₀ (R₀ exp(Wt) solves Ṙ = RW, the body-frame equation)",
        explanation=(
            "d/dt[R₀ exp(Wt)] = R₀W exp(Wt), which equals W R₀ exp(Wt) only when W and R₀ commute (R₀ a "
            "rotation about w)."
        ),
        metric=(
            "max ‖R(t) − R_ode(t)‖_F, R_ode by scipy solve_ivp (DOP853, rtol = atol = 1e-12), over 20 random "
            "(w, R₀, t ∈ [0.5, 2]); corrected R(t) = textbook exp3(wt) R₀"
        ),
        check=_check_rotation_ode,
        threshold=0.1,
        tolerance=1e-8,
        kind="error",
        evaluates=(
            "printed_rotation_ode_solution(R₀, W, t) = R₀ exp(Wt) (scipy expm), on 20 random (w, R₀, t ∈ "
            "[0.5, 2])"
        ),
        truth="the solution of Ṙ = WR, R(0) = R₀ by scipy solve_ivp (DOP853, rtol = atol = 1e-12)",
    ),
    Erratum(
        section="2.4",
        title="skew-symmetric matrices are not nilpotent",
        printed=(
            "We can use the fact that any skew-symmetric matrix W ∈ so(3) is nilpotent, i.e. there exists an "
            "integer n ∈ ℕ such that Wⁿ = 0₃."
        ),
        corrected="W³ = −‖w‖²W (Cayley–Hamilton): the powers of W cycle through W and W², they never vanish",
        explanation=(
            "A nilpotent 3×3 matrix has W³ = 0, but ‖ŵ³‖_F = √2‖w‖³ ≠ 0 for every w ≠ 0 (the eigenvalues of "
            "ŵ are 0, ±i‖w‖); the series (2.4.1) is summed with the cycle W³ = −‖w‖²W instead."
        ),
        metric=(
            "printed: min over 200 random w (‖w‖ ∈ [0.1, 10]) of ‖W³‖_F / ‖w‖³ (0 if W were nilpotent); "
            "corrected: max of ‖W³ + ‖w‖²W‖_F / ‖w‖³, W = textbook skew(w)"
        ),
        check=_check_nilpotent,
        threshold=0.5,
        tolerance=1e-12,
        kind="error",
        evaluates=(
            "the claim “Wⁿ = 0₃ for some n”, on W = printed_hat(w) for 200 random w: a nilpotent 3×3 matrix "
            "has W³ = 0, so ‖W³‖_F/‖w‖³ would be 0"
        ),
        truth="W³ by matrix products (numpy), whose norm is √2‖w‖³ (the eigenvalues of ŵ are 0, ±i‖w‖)",
    ),
    Erratum(
        section="2.4",
        title="ŵ² = wwᵀ − I₃ and ŵ³ = −ŵ need ‖w‖ = 1",
        printed="Therefore, ŵ² = wwᵀ − I₃, and ŵ³ = −ŵ.",
        corrected="ŵ² = wwᵀ − ‖w‖²I₃ and ŵ³ = −‖w‖²ŵ (the printed forms are the case ‖w‖ = 1)",
        explanation="Both identities are stated for any w ∈ ℝ³ but hold only for ‖w‖ = 1.",
        metric=(
            "max relative residual (‖ŵ² − rhs‖_F/‖ŵ²‖_F and ‖ŵ³ − rhs‖_F/‖ŵ³‖_F) over 200 random w with ‖w‖ "
            "log-uniform in [0.1, 10], ŵ = textbook skew(w)"
        ),
        check=_check_hat_identities,
        threshold=0.1,
        tolerance=1e-12,
        kind="remark",
        hypothesis=(
            "‖w‖ = 1 (w a unit axis, as in (2.4.2) where t is the angle); for any w, ŵ² = wwᵀ − ‖w‖²I₃ and ŵ³"
            " = −‖w‖²ŵ"
        ),
    ),
    Erratum(
        section="2.4",
        title="(2.4.2) exp(tW): (1 − cos t)/t instead of 1 − cos t",
        printed="exp_so(3)(tW) = I₃ + sin(t) ŵ + (1 − cos t)/t ŵ²   (2.4.2, and again in §2.5)",
        corrected=(
            "exp(tW) = I₃ + sin(t) ŵ + (1 − cos t) ŵ² for unit w; for any w, with θ = ‖w‖: exp(ŵ) = I₃ + "
            "(sin θ/θ) ŵ + ((1 − cos θ)/θ²) ŵ²"
        ),
        explanation=(
            "Grouping the series with ŵ³ = −ŵ gives the coefficient 1 − cos t of ŵ²; with the printed 1/t "
            "the result is not even a rotation for almost every t (it is right at t = 1)."
        ),
        metric=(
            "max ‖exp_printed − pin.exp3(tw)‖_F over 200 unit w with t ∈ (0, 2π) and 20 per t ∈ {1e-9, 1e-5, "
            "π − 1e-9, π}; corrected = textbook exp3(tw)"
        ),
        check=_check_exp3,
        threshold=0.1,
        tolerance=1e-12,
        kind="error",
        evaluates=(
            "printed_exp3(k, t) = I₃ + sin(t) k̂ + (1 − cos t)/t k̂² for unit axes k (where the identities it"
            " is built from hold), t ∈ (0, 2π) and near 0 and π"
        ),
        truth="pin.exp3(t k)",
    ),
    Erratum(
        section="2.5",
        title="log_SO(3): the division by 2 sin ‖w‖ needs 0 < ‖w‖ < π, away from both",
        printed="‖w‖ = cos⁻¹((Tr R − 1)/2), w = ‖w‖/(2 sin ‖w‖) (r32 − r23, r13 − r31, r21 − r12)",
        corrected=(
            "θ = atan2(½‖(r32 − r23, r13 − r31, r21 − r12)‖, (Tr R − 1)/2); w = (θ/(2 sin θ))(...) with the "
            "series θ/sin θ ≈ 1 + θ²/6 near 0, and near π the axis from the symmetric part (R + Rᵀ)/2 = I + "
            "(1 − cos θ)(kkᵀ − I)"
        ),
        explanation=(
            "At small angles Tr R rounds to 3, ‖w‖ = 0 and the formula is 0/0 (NaN); near π, sin ‖w‖ → 0 and "
            "the antisymmetric part is rounding noise, so w is wrong by orders of magnitude."
        ),
        metric=(
            "max ‖w_printed − pin.log3(R)‖ over 200 random rotations (angle in (0, π)) and 20 per angle "
            "{1e-9, 1e-5, π − 1e-7, π − 1e-9}" + _NAN_NOTE
        ),
        check=_check_log3,
        threshold=1e-3,
        tolerance=1e-7,
        kind="remark",
        hypothesis=(
            "the angle ‖w‖ away from 0 and π: the printed formula is right there; at 0 it is 0/0 (NaN), near "
            "π sin ‖w‖ → 0 and the antisymmetric part is rounding noise"
        ),
    ),
    Erratum(
        section="2.5",
        title="log_SO(3) inverts exp only on ‖w‖ < π",
        printed=(
            "This function is surjective and 2π-periodic. We can define a reciprocal function, the logarithm "
            "map, that is the inverse of the exponential map"
        ),
        corrected=(
            "exp is 2π-periodic hence not injective: log is a right inverse, exp(log R) = R for every R, and "
            "log(exp w) = w only for ‖w‖ < π"
        ),
        explanation=(
            "The text itself notes that exp is 2π-periodic; for ‖w‖ > π, log(exp w) is the principal vector "
            "of norm ≤ π, not w."
        ),
        metric=(
            "printed: max ‖log(exp w) − w‖ over 200 w with ‖w‖ ∈ (π, 4π) (0 if log were the inverse; by the "
            "2π-periodicity each value is a multiple of 2π); corrected: max of ‖log(exp w) − w‖ over 200 w "
            "with ‖w‖ < π − 1e-6 and of ‖exp(log R) − R‖_F over the rotations R = exp(w) of the first set "
            "(log = textbook log3, exp = pin.exp3)"
        ),
        check=_check_log_inverse,
        threshold=0.1,
        tolerance=1e-7,
        kind="remark",
        hypothesis=(
            "exp restricted to ‖w‖ < π (the principal logarithm): a 2π-periodic map has no inverse, and log "
            "is a right inverse, exp(log R) = R"
        ),
    ),
    Erratum(
        section="2.6.1",
        title="distance-preserving maps form E(3), not SE(3)",
        printed=(
            "The group of rigid body transformations is also called the Special Euclidean group (denoted "
            "SE(3)), and defined by: SE(3) = {g : 𝔼³ → 𝔼³ | ∀x, y ∈ 𝔼³, ‖g(x) − g(y)‖ = ‖x − y‖}"
        ),
        corrected=(
            "SE(3) = {g distance-preserving that also preserves the vector product} = {x ↦ Rx + t, R ∈ SO(3)}"
        ),
        explanation=(
            "x ↦ −Rx + t preserves every distance but is a reflection; the vector-product condition stated in"
            " the sentence above the definition is dropped from the set. (The set equality SE(3) = ℝ³ × SO(3)"
            " = {(t, R)} printed below it is right; its stray “x” before “×” is a typo.)"
        ),
        metric=(
            "max distance to SO(3) (‖A − Π_SO(3)(A)‖_F) of the linear part A of the maps g the criterion "
            "accepts, among 100 rigid motions and 100 maps x ↦ −Rx + t, each tested on 20 random point pairs"
        ),
        check=_check_rigid_definition,
        threshold=0.5,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "printed_is_rigid_motion(g, points): the printed condition ‖g(x) − g(y)‖ = ‖x − y‖ on 20 point "
            "pairs, for 100 rigid motions and 100 maps x ↦ −Rx + t"
        ),
        truth=(
            "the distance to SO(3) of the linear part of g (nearest rotation by the SVD): 0 for a rigid "
            "motion, 2 for −R"
        ),
    ),
    Erratum(
        section="2.6.3",
        title="ṀM⁻¹ printed with t for ṫ and 1 for 0",
        printed=(
            "To do so, we consider a curve M(s) ∈ SE(3); we have: Ṁ(s)M(s)⁻¹ = [[Ṙ(s)R(s)ᵀ, t(s) − "
            "Ṙ(s)R(s)ᵀt(s)], [0₃, 1]]"
        ),
        corrected="ṀM⁻¹ = [[ṘRᵀ, ṫ − ṘRᵀt], [0₃, 0]] = [[ŵ, v], [0, 0]] ∈ se(3)",
        explanation=(
            "Ṁ has a zero last row, so ṀM⁻¹ ends with 0, and its translation block is ṫ − ṘRᵀt; the "
            "identification v = ṫ − w × t that follows in the text is the right one."
        ),
        metric=(
            "max ‖ṀM⁻¹_formula − ν̂‖_F over 100 curves M(s) = exp6(φ₀ + φ₁s), Ṙ and ṫ by central differences "
            "(h = 1e-6), exact ν = Ad(exp6(φ)) Jexp6(φ) φ₁ by Pinocchio"
        ),
        check=_check_twist_of_curve,
        threshold=0.1,
        tolerance=1e-6,
        kind="error",
        evaluates=(
            "printed_twist_of_curve(R, Ṙ, t, ṫ) = [[ṘRᵀ, t − ṘRᵀt], [0₃, 1]] along 100 curves M(s) = exp6(φ₀ "
            "+ φ₁s), Ṙ by central differences"
        ),
        truth="the twist ν = Ad(exp6 φ) Jexp6(φ) φ₁ of the curve, by Pinocchio, as the 4×4 matrix ν̂",
    ),
    Erratum(
        section="2.6.3",
        title="exp_se(3) translation: 1/‖w‖ instead of 1/‖w‖²",
        printed="exp_se(3)(v, w) = [[exp_so(3)(w), (1/‖w‖)(wwᵀv + (I₃ − exp_so(3)(w)) w × v)], [0, 1]]",
        corrected=(
            "translation (1/‖w‖²)(wwᵀv + (I₃ − exp_so(3)(w)) w × v) (→ v as w → 0, use the series there)"
        ),
        explanation=(
            "The printed factor is right only for ‖w‖ = 1; at small ‖w‖ the printed translation tends to 0 "
            "instead of v, and at w = 0 it is 0/0."
        ),
        metric=(
            "max ‖exp_printed(v, w) − pin.exp6(v, w)‖_F over 200 random twists (v ~ N(0, I₃), ‖w‖ ∈ (0.05, "
            "π − 0.05)) and 20 per ‖w‖ ∈ {1e-9, 1e-5, π − 1e-9}; corrected = textbook exp6"
        ),
        check=_check_exp6,
        threshold=0.1,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "printed_exp6(v, w): the printed translation (1/‖w‖)(wwᵀv + (I₃ − exp_so(3)(w)) w × v), with the "
            "rotation by pin.exp3 so that only the translation is the print's"
        ),
        truth="pin.exp6(v, w)",
    ),
    Erratum(
        section="2.6.3",
        title="log_SE(3): v = ‖w‖(...)⁻¹t instead of ‖w‖²(...)⁻¹t",
        printed="w = log_SO(3)(R) and v = ‖w‖(wwᵀ + (I − R)W)⁻¹ t",
        corrected=(
            "v = ‖w‖²(wwᵀ + (I − R)W)⁻¹ t, the inverse of the corrected exp_se(3); the matrix is singular at "
            "w = 0 (use v = t there, and the series V(w)⁻¹t near 0)"
        ),
        explanation=(
            "The factor ‖w‖ is right only for ‖w‖ = 1: at small angles the printed v is too large by 1/‖w‖."
        ),
        metric=(
            "max ‖log_printed(M) − pin.log6(M)‖ over 200 M = exp6(v, w) with rotation angle in (1e-3, π − "
            "1e-3) and 20 at angle 1e-5; corrected = textbook log6"
        ),
        check=_check_log6,
        threshold=0.1,
        tolerance=1e-7,
        kind="error",
        evaluates="printed_log6(M): v = ‖w‖(wwᵀ + (I − R)W)⁻¹t, with w = pin.log3(R) so that only v is the print's",
        truth="pin.log6(M)",
    ),
    Erratum(
        section="2.6.3",
        title="d(M₁, M₂) = ‖log(M₁⁻¹M₂)‖ is a notion of distance, not a metric",
        printed=(
            "This allows once again to define a notion of distance between two rigid body transformations: "
            "d(M₁, M₂) = ‖log_SE(3)(M₁⁻¹M₂)‖"
        ),
        corrected=(
            "d is symmetric and left-invariant but violates the triangle inequality; a left-invariant metric "
            "is e.g. √(‖log_SO(3)(R₁ᵀR₂)‖² + ‖t₂ − t₁‖²)"
        ),
        explanation=(
            "Unlike the SO(3) distance of §2.5, the norm of the SE(3) logarithm mixes the rotation into the "
            "translation part v and can make a detour through a third pose shorter than the direct path."
        ),
        metric=(
            "max triangle-inequality excess d(A, C) − d(A, B) − d(B, C) (0 if none) over 1000 random triples "
            "of poses exp6(sξ), ξ ~ N(0, I₆), s ∈ (0.1, 3), log = textbook log6; corrected: the same for "
            "the product metric"
        ),
        check=_check_se3_distance,
        threshold=1e-3,
        tolerance=1e-12,
        kind="remark",
        hypothesis=(
            "“a notion of distance” in the loose sense of a cost (what (4.1.1) minimises): d is symmetric and"
            " left-invariant, but not a metric, for it breaks the triangle inequality"
        ),
    ),
)
