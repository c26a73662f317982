"""Chapter 2 — position and orientation, written in numpy from the formulas of the notes.

Same names and signatures as :mod:`robokit.spatial` (the fast path), but every SE(3) value is a 4×4 numpy
homogeneous matrix (a ``pin.SE3`` argument is read through its ``homogeneous`` attribute). Conventions are
those of the :mod:`robokit.spatial` docstring: quaternions (x, y, z, w), rpy = (roll γ, pitch β, yaw α),
twists [v; w]. A rotation argument is checked to lie in SO(3) as (2.2.1) defines it (RRᵀ = I₃, det R = +1,
by :func:`robokit._validate.rotation`).

Each formula of the textbook layer is written once, here: every public function checks its input and calls
an unchecked core (``_skew``, ``_exp3``, ``_log3``, ``_homogeneous``, ``_se3_inverse``, ``_adjoint``,
``_quat_to_matrix``, …) that :mod:`robokit.textbook.kinematics`, :mod:`robokit.textbook.ik` and
:mod:`robokit.textbook.dynamics` reuse on arrays they have already checked.

Where the notes' printed formula is wrong or breaks down numerically, this file keeps the corrected version
and says so at the function (the printed versions, evaluated, live in ``robokit.errata``):

- (2.4.2) prints (1 − cos t)/t in front of ŵ²; the correct factor is (1 − cos t) for a unit ŵ, i.e.
  (1 − cos θ)/θ² for ŵ = [w]× with θ = ‖w‖ (:func:`exp3`).
- §2.5, log: the printed w = ‖w‖/(2 sin‖w‖)·(r32 − r23, …) is 0/0 at θ = 0 and loses the axis at θ = π;
  :func:`log3` uses a Taylor series near 0 and the symmetric part of R near π.
- §2.6.3, exp: 1/‖w‖ must be 1/‖w‖²; log: ‖w‖ must be ‖w‖² (:func:`exp6`, :func:`log6`).
- §2.3.1, rpy from R: the division by cos β fails at gimbal lock (:func:`matrix_to_rpy`).
- §2.3.2, quaternion from R: the division by 4ε4 fails at angle π (:func:`matrix_to_quat`, by Shepperd's
  method [Shepperd 1978]).

Near θ = 0 every coefficient such as sin θ/θ or (θ − sin θ)/θ³ is evaluated by its Taylor series (below
θ = 1, where ten terms reach rounding error) instead of the closed form, which cancels catastrophically there.
The Jacobians (:func:`jexp3`, …) are not in the notes; they are the standard closed-form right Jacobians of
SO(3) and SE(3) [Barfoot 2017; Solà, Deray, Atchuthan 2018], in the convention Pinocchio uses (see
:mod:`robokit.spatial.exp_log`). The adjoint is not in the notes either [Murray, Li, Sastry 1994].
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from robokit import _validate
from robokit._conventions import (
    DEFAULT_AXIS,
    GIMBAL_LOCK_TOLERANCE,
    SKEW_TOLERANCE,
    AxisAngle,
    canonical_quaternion,
    half_open_angle,
    pose_matrix,
    rotation_vector,
    scalar,
    skew_defect,
    unit_vector,
)
from robokit.errors import InvalidConfiguration

__all__ = [
    "AxisAngle",
    "act",
    "adjoint",
    "axis_angle_to_matrix",
    "compose",
    "exp3",
    "exp6",
    "homogeneous",
    "jexp3",
    "jexp6",
    "jlog3",
    "jlog6",
    "log3",
    "log6",
    "matrix_to_axis_angle",
    "matrix_to_quat",
    "matrix_to_rpy",
    "pose_distance",
    "quat_to_matrix",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_distance",
    "rpy_to_matrix",
    "se3_inverse",
    "skew",
    "unskew",
]

# ---------------------------------------------------------------------------------------------------------
# Scalar coefficients of the closed forms, with their Taylor series in θ² below SERIES_BELOW.
# ---------------------------------------------------------------------------------------------------------

#: Below this angle [rad] the coefficients are summed from their Taylor series (ten terms).
SERIES_BELOW = 1.0
#: Below this angle [rad] exp6/log6 use the V-matrix form instead of the (corrected) §2.6.3 formula, whose
#: two terms of size θ²‖v‖ cancel and leave a relative error of about ε/θ.
SMALL_ROTATION = 0.1
#: Above this angle [rad] log3 takes the axis from the symmetric part of R (the antisymmetric part ~ sin θ).
NEAR_PI = 2.0 * math.pi / 3.0

_TERMS = 10
_BERNOULLI_2N = [Fraction(1, 6), Fraction(1, 30), Fraction(1, 42), Fraction(1, 30), Fraction(5, 66)]
_BERNOULLI_2N += [Fraction(691, 2730), Fraction(7, 6), Fraction(3617, 510), Fraction(43867, 798)]
_BERNOULLI_2N += [Fraction(174611, 330)]  # |B_2|, |B_4|, …, |B_20|


def _alternating(n: int, weight: int = 0) -> tuple[float, ...]:
    """Coefficients of Σ_k (−1)^k (k + 1)^weight θ^{2k} / (2k + n)!."""
    return tuple((-1) ** k * (k + 1) ** weight / math.factorial(2 * k + n) for k in range(_TERMS))


_A_SERIES = _alternating(1)  # sin θ / θ
_B_SERIES = _alternating(2)  # (1 − cos θ) / θ²
_C_SERIES = _alternating(3)  # (θ − sin θ) / θ³
_D_SERIES = _alternating(4)  # (θ²/2 + cos θ − 1) / θ⁴
_E_SERIES = _alternating(5, weight=1)  # (2θ − 3 sin θ + θ cos θ) / (2θ⁵)
_F_SERIES = tuple(float(b / math.factorial(2 * n)) for n, b in enumerate(_BERNOULLI_2N, start=1))
# F(θ) = (1 − (θ/2) cot(θ/2)) / θ² = Σ_{n≥1} |B_2n| θ^{2n−2} / (2n)!


def _horner(coefficients: tuple[float, ...], theta2: float) -> float:
    acc = 0.0
    for c in reversed(coefficients):
        acc = acc * theta2 + c
    return acc


def _A(t: float) -> float:
    return _horner(_A_SERIES, t * t) if t < SERIES_BELOW else math.sin(t) / t


def _B(t: float) -> float:
    return _horner(_B_SERIES, t * t) if t < SERIES_BELOW else (1.0 - math.cos(t)) / (t * t)


def _C(t: float) -> float:
    return _horner(_C_SERIES, t * t) if t < SERIES_BELOW else (t - math.sin(t)) / t**3


def _D(t: float) -> float:
    return _horner(_D_SERIES, t * t) if t < SERIES_BELOW else (0.5 * t * t + math.cos(t) - 1.0) / t**4


def _E(t: float) -> float:
    return (
        _horner(_E_SERIES, t * t)
        if t < SERIES_BELOW
        else (2 * t - 3 * math.sin(t) + t * math.cos(t)) / (2 * t**5)
    )


def _F(t: float) -> float:
    if t < SERIES_BELOW:
        return _horner(_F_SERIES, t * t)
    half = 0.5 * t
    return (1.0 - half * math.cos(half) / math.sin(half)) / (t * t)


def _norm(x: np.ndarray) -> float:
    return math.sqrt(float(x @ x))


# ---------------------------------------------------------------------------------------------------------
# §2.4 — so(3), the hat map; §2.3.1 — elementary rotations
# ---------------------------------------------------------------------------------------------------------


def _skew(w: np.ndarray) -> np.ndarray:
    x, y, z = w.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def skew(w: Any) -> np.ndarray:
    """ŵ = [w]× (3, 3), the matrix of so(3) with ŵ x = w × x (§2.4, the matrix printed after (2.4.1))."""
    return _skew(_validate.vector(w, 3, "w"))


def unskew(W: Any) -> np.ndarray:
    """w = (w_x, w_y, w_z) (3,) of W = ŵ ∈ so(3) (§2.4). Checks Wᵀ = −W.

    Raises :class:`~robokit.errors.InvalidConfiguration` if ‖W + Wᵀ‖_F / max(1, ‖W‖_F) > 1e-9.
    """
    W = _validate.matrix(W, (3, 3), "W")
    defect = skew_defect(W)
    if defect > SKEW_TOLERANCE:
        raise InvalidConfiguration(
            f"W is not skew-symmetric: ‖W + Wᵀ‖_F / max(1, ‖W‖_F) = {defect:.3g} "
            f"(tolerance {SKEW_TOLERANCE:g})"
        )
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


def rot_x(angle: Any) -> np.ndarray:
    """R_X(γ) = [[1, 0, 0], [0, cos γ, −sin γ], [0, sin γ, cos γ]] (§2.3.1), ``angle`` [rad]."""
    c, s = math.cos(scalar(angle)), math.sin(scalar(angle))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: Any) -> np.ndarray:
    """R_Y(β) = [[cos β, 0, sin β], [0, 1, 0], [−sin β, 0, cos β]] (§2.3.1), ``angle`` [rad]."""
    c, s = math.cos(scalar(angle)), math.sin(scalar(angle))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: Any) -> np.ndarray:
    """R_Z(α) = [[cos α, −sin α, 0], [sin α, cos α, 0], [0, 0, 1]] (§2.3.1), ``angle`` [rad]."""
    c, s = math.cos(scalar(angle)), math.sin(scalar(angle))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ---------------------------------------------------------------------------------------------------------
# §2.3.1 — Euler angles
# ---------------------------------------------------------------------------------------------------------


def rpy_to_matrix(rpy: Any) -> np.ndarray:
    """ᴬ_B R(γ, β, α) = R_Z(α) R_Y(β) R_X(γ) (§2.3.1) of ``rpy = (roll γ, pitch β, yaw α)`` [rad]."""
    gamma, beta, alpha = _validate.vector(rpy, 3, "rpy").tolist()
    return rot_z(alpha) @ rot_y(beta) @ rot_x(gamma)


def matrix_to_rpy(R: Any, *, project: bool = False) -> np.ndarray:
    """(roll γ, pitch β, yaw α) [rad] (3,) of a rotation ``R``, inverse of :func:`rpy_to_matrix` (§2.3.1).

    The notes print β = atan2(−r31, √(r11² + r21²)), α = atan2(r21/cos β, r11/cos β) and
    γ = atan2(r32/cos β, r33/cos β). Here:

    - β as printed, so β ∈ [−π/2, π/2] and cos β = √(r11² + r21²) ≥ 0;
    - α = atan2(r21, r11): dividing both arguments by cos β > 0 does not change atan2;
    - γ from R_Z(α)ᵀ R = R_Y(β) R_X(γ), whose second row is (0, cos γ, −sin γ): unlike the printed γ, whose
      arguments are both of size cos β, this stays exact when cos β is tiny (β = π/2 − 1e-8);
    - at gimbal lock, cos β < 1e-14, the printed formula divides by 0 and only α ∓ γ is defined: γ = 0 and
      α = atan2(−r12, r22) (R_Z(α) R_Y(±π/2) has second column (−sin α, cos α, 0));
    - γ, α ∈ (−π, π]: an atan2 of −π (a −0.0 argument) is returned as π.
    """
    R = _validate.rotation(R, project=project)
    cos_beta = math.hypot(R[0, 0], R[1, 0])
    beta = math.atan2(-R[2, 0], cos_beta)
    if cos_beta < GIMBAL_LOCK_TOLERANCE:
        return np.array([0.0, beta, half_open_angle(math.atan2(-R[0, 1], R[1, 1]))])
    alpha = math.atan2(R[1, 0], R[0, 0])
    ca, sa = math.cos(alpha), math.sin(alpha)
    gamma = math.atan2(sa * R[0, 2] - ca * R[1, 2], ca * R[1, 1] - sa * R[0, 1])
    return np.array([half_open_angle(gamma), beta, half_open_angle(alpha)])


# ---------------------------------------------------------------------------------------------------------
# §2.3.2 — quaternions and axis-angle
# ---------------------------------------------------------------------------------------------------------


def _quat_to_matrix(e: np.ndarray) -> np.ndarray:
    e1, e2, e3, e4 = e.tolist()
    return np.array(
        [
            [1 - 2 * e2 * e2 - 2 * e3 * e3, 2 * (e1 * e2 - e3 * e4), 2 * (e1 * e3 + e2 * e4)],
            [2 * (e1 * e2 + e3 * e4), 1 - 2 * e1 * e1 - 2 * e3 * e3, 2 * (e2 * e3 - e1 * e4)],
            [2 * (e1 * e3 - e2 * e4), 2 * (e2 * e3 + e1 * e4), 1 - 2 * e1 * e1 - 2 * e2 * e2],
        ]
    )


def quat_to_matrix(quat: Any, *, normalize: bool = False) -> np.ndarray:
    """R_ε (3, 3) of the unit quaternion ε = ``quat`` = (ε1, ε2, ε3, ε4) = (x, y, z, w) (§2.3.2, as printed).

    Raises :class:`~robokit.errors.InvalidConfiguration` if |‖ε‖ − 1| > 1e-6, unless ``normalize=True``.
    """
    return _quat_to_matrix(unit_vector(quat, 4, "quat", normalize))


def matrix_to_quat(R: Any, *, project: bool = False) -> np.ndarray:
    """The unit quaternion (x, y, z, w) (4,) of a rotation ``R`` (§2.3.2), with w ≥ 0.

    The notes print ε4 = ½√(1 + r11 + r22 + r33) and ε1 = (r32 − r23)/(4ε4), …, which divides by 0 at angle π
    (ε4 = 0) and loses precision near it. Shepperd's method computes first the largest of the four
    components from the diagonal (4ε_i² = 1 + 2 r_ii − tr R, 4ε4² = 1 + tr R) and the others from sums and
    differences of off-diagonal pairs divided by it; the printed formula is the branch where ε4 is largest
    [Shepperd 1978].
    """
    R = _validate.rotation(R, project=project)
    r11, r22, r33 = R[0, 0], R[1, 1], R[2, 2]
    trace = r11 + r22 + r33
    i = int(np.argmax([r11, r22, r33, trace]))
    if i == 3:  # the printed branch
        e4 = 0.5 * math.sqrt(1.0 + trace)
        q = [
            (R[2, 1] - R[1, 2]) / (4 * e4),
            (R[0, 2] - R[2, 0]) / (4 * e4),
            (R[1, 0] - R[0, 1]) / (4 * e4),
            e4,
        ]
    elif i == 0:
        e1 = 0.5 * math.sqrt(1.0 + r11 - r22 - r33)
        q = [
            e1,
            (R[0, 1] + R[1, 0]) / (4 * e1),
            (R[0, 2] + R[2, 0]) / (4 * e1),
            (R[2, 1] - R[1, 2]) / (4 * e1),
        ]
    elif i == 1:
        e2 = 0.5 * math.sqrt(1.0 - r11 + r22 - r33)
        q = [
            (R[0, 1] + R[1, 0]) / (4 * e2),
            e2,
            (R[1, 2] + R[2, 1]) / (4 * e2),
            (R[0, 2] - R[2, 0]) / (4 * e2),
        ]
    else:
        e3 = 0.5 * math.sqrt(1.0 - r11 - r22 + r33)
        q = [
            (R[0, 2] + R[2, 0]) / (4 * e3),
            (R[1, 2] + R[2, 1]) / (4 * e3),
            e3,
            (R[1, 0] - R[0, 1]) / (4 * e3),
        ]
    e = np.array(q)
    return canonical_quaternion(e / _norm(e))


def axis_angle_to_matrix(axis: Any, angle: Any, *, normalize: bool = False) -> np.ndarray:
    """The rotation (3, 3) of ``angle`` θ [rad] about the unit ``axis`` k (3,), through the quaternion of
    §2.3.2: ε = (k sin θ/2, cos θ/2), R = R_ε.

    Raises :class:`~robokit.errors.InvalidConfiguration` if |‖k‖ − 1| > 1e-6, unless ``normalize=True``.
    """
    half = 0.5 * scalar(angle)
    k = unit_vector(axis, 3, "axis", normalize)
    return _quat_to_matrix(np.append(math.sin(half) * k, math.cos(half)))


def matrix_to_axis_angle(R: Any, *, project: bool = False) -> AxisAngle:
    """Axis k (3,) and angle θ ∈ [0, π] [rad] of ``R`` (§2.3.2), from w = log3(R) = θ k (§2.5).

    At θ = 0 the axis is undefined and [1, 0, 0] is returned; at θ = π both k and −k are valid.
    """
    w = _log3(_validate.rotation(R, project=project))
    angle = _norm(w)
    if angle == 0.0:
        return AxisAngle(np.array(DEFAULT_AXIS), 0.0)
    return AxisAngle(w / angle, min(angle, math.pi))  # ‖w‖ may exceed π by an ulp


# ---------------------------------------------------------------------------------------------------------
# §2.4–2.5 — exp and log on SO(3)
# ---------------------------------------------------------------------------------------------------------


def _exp3(w: np.ndarray) -> np.ndarray:
    t = _norm(w)
    W = _skew(w)
    return np.eye(3) + _A(t) * W + _B(t) * (W @ W)


def _rodrigues(k: np.ndarray, c: float, s: float) -> np.ndarray:
    """exp3(θ k) for a unit axis ``k`` from c = cos θ and s = sin θ: R = c I + s [k]× + (1 − c) k kᵀ, i.e.
    (2.4.2) corrected, I + sin θ k̂ + (1 − cos θ) k̂² with k̂² = k kᵀ − I (Rodrigues' formula). The form for
    callers that hold (cos θ, sin θ) rather than θ — continuous and planar joints store them — or a fixed unit
    axis (:mod:`robokit.textbook.kinematics`)."""
    return c * np.eye(3) + s * _skew(k) + (1.0 - c) * np.outer(k, k)


def exp3(w: Any) -> np.ndarray:
    """exp(ŵ) (3, 3) of the rotation vector ``w`` (3,) [rad] (§2.4, (2.4.1)–(2.4.2), corrected).

    exp(ŵ) = I + (sin θ/θ) ŵ + ((1 − cos θ)/θ²) ŵ², θ = ‖w‖. For a unit axis and angle t this is
    I + sin t ŵ + (1 − cos t) ŵ²: the printed (2.4.2) has (1 − cos t)/t, which is wrong.
    """
    return _exp3(rotation_vector(w, 3, "w"))


def _log3(R: np.ndarray) -> np.ndarray:
    a = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])  # = sin θ · k
    c = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))  # = cos θ
    t = math.atan2(_norm(a), c)
    if t < NEAR_PI:
        return a / _A(t)  # = θ/(2 sin θ) · (r32 − r23, r13 − r31, r21 − r12), finite at θ = 0
    B = 0.5 * (R + R.T) - c * np.eye(3)  # = (1 − cos θ) k kᵀ
    i = int(np.argmax(np.diag(B)))
    k = B[:, i] / math.sqrt(B[i, i] * (1.0 - c))
    if k @ a < 0.0:  # the sign of k is that of the antisymmetric part, sin θ k with sin θ > 0
        k = -k
    return t * k


def log3(R: Any, *, project: bool = False) -> np.ndarray:
    """w = log(R) (3,), ‖w‖ ∈ [0, π] [rad] (§2.5), inverse of :func:`exp3` on that domain.

    The notes give ‖w‖ = arccos((tr R − 1)/2) and w = ‖w‖/(2 sin‖w‖) · (r32 − r23, r13 − r31, r21 − r12).
    Here θ = ‖w‖ = atan2(‖a‖, (tr R − 1)/2) with a = ½(r32 − r23, …) = sin θ k — the same angle, but
    accurate near 0 and π where arccos loses half the digits; θ/sin θ is summed from its series near 0
    (the printed 0/0); above θ = 2π/3 the axis comes from the symmetric part ½(R + Rᵀ) − cos θ I =
    (1 − cos θ) k kᵀ (column of its largest diagonal entry), its sign from a, since a ≈ 0 at θ = π.
    """
    return _log3(_validate.rotation(R, project=project))


def _jexp3(w: np.ndarray) -> np.ndarray:
    t = _norm(w)
    W = _skew(w)
    return np.eye(3) - _B(t) * W + _C(t) * (W @ W)


def jexp3(w: Any) -> np.ndarray:
    """Right Jacobian (3, 3) of exp3: I − ((1 − cos θ)/θ²) ŵ + ((θ − sin θ)/θ³) ŵ² (not in the notes;
    [Barfoot 2017], [Solà, Deray, Atchuthan 2018])."""
    return _jexp3(rotation_vector(w, 3, "w"))


def _jlog3_of(w: np.ndarray) -> np.ndarray:
    W = _skew(w)
    return np.eye(3) + 0.5 * W + _F(_norm(w)) * (W @ W)


def jlog3(R: Any, *, project: bool = False) -> np.ndarray:
    """Right Jacobian (3, 3) of log3, the inverse of jexp3(log3 R) (not in the notes; [Barfoot 2017]):
    I + ½ ŵ + (1/θ² − (1 + cos θ)/(2θ sin θ)) ŵ², the last factor = (1 − (θ/2) cot(θ/2))/θ², finite at π.
    """
    return _jlog3_of(_log3(_validate.rotation(R, project=project)))


# ---------------------------------------------------------------------------------------------------------
# §2.6 — SE(3): homogeneous matrices, exp and log
# ---------------------------------------------------------------------------------------------------------


def _pose(M: Any, name: str, project: bool) -> tuple[np.ndarray, np.ndarray]:
    arr = pose_matrix(M, name, project=project)
    return arr[:3, :3], arr[:3, 3]


def _homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3] = R
    M[:3, 3] = p
    return M


def homogeneous(R: Any, p: Any, *, project: bool = False) -> np.ndarray:
    """M = [[R, p], [0₃, 1]] (4, 4) (§2.6.2) of a rotation ``R`` and a translation ``p`` (3,) [m]."""
    return _homogeneous(_validate.rotation(R, project=project), _validate.vector(p, 3, "p"))


def _se3_inverse(M: np.ndarray) -> np.ndarray:
    R, t = M[:3, :3], M[:3, 3]
    return _homogeneous(R.T, -R.T @ t)


def se3_inverse(M: Any, *, project: bool = False) -> np.ndarray:
    """M⁻¹ = [[Rᵀ, −Rᵀ t], [0₃, 1]] (4, 4) (§2.6.2)."""
    return _se3_inverse(pose_matrix(M, "M", project=project))


def compose(M1: Any, M2: Any, *, project: bool = False) -> np.ndarray:
    """M1 ∘ M2 = M1 M2 = [[R1 R2, R1 t2 + t1], [0₃, 1]] (4, 4) (§2.6.2)."""
    R1, t1 = _pose(M1, "M1", project)
    R2, t2 = _pose(M2, "M2", project)
    return _homogeneous(R1 @ R2, R1 @ t2 + t1)


def act(M: Any, pts: Any, *, project: bool = False) -> np.ndarray:
    """M(p) = R p + t (§2.6.2) for one point (3,) or N points (N, 3) [m]; same shape out."""
    R, t = _pose(M, "M", project)
    pts = _validate.points(pts, "pts")
    return R @ pts + t if pts.ndim == 1 else pts @ R.T + t


def _adjoint(M: np.ndarray) -> np.ndarray:
    R, t = M[:3, :3], M[:3, 3]
    out = np.zeros((6, 6))
    out[:3, :3] = out[3:, 3:] = R
    out[:3, 3:] = _skew(t) @ R
    return out


def adjoint(M: Any, *, project: bool = False) -> np.ndarray:
    """Ad_M = [[R, [t]× R], [0, R]] (6, 6) on twists [v; w] (not in the notes; [Murray, Li, Sastry 1994],
    §2.4): the twist ν of {B} seen in {A} for M = ᴬM_B, from M [ŵ v; 0 0] M⁻¹ with the velocities of §2.6.3.
    """
    return _adjoint(pose_matrix(M, "M", project=project))


def _exp6(nu: np.ndarray) -> np.ndarray:
    v, w = nu[:3], nu[3:]
    t = _norm(w)
    R = _exp3(w)
    if t >= SMALL_ROTATION:  # §2.6.3 with 1/‖w‖², not the printed 1/‖w‖
        p = (w * (w @ v) + (np.eye(3) - R) @ np.cross(w, v)) / (t * t)
    else:  # the same, p = V v with V = I + ((1 − cos θ)/θ²) ŵ + ((θ − sin θ)/θ³) ŵ², without cancellation
        wv = np.cross(w, v)
        p = v + _B(t) * wv + _C(t) * np.cross(w, wv)
    return _homogeneous(R, p)


def exp6(nu: Any) -> np.ndarray:
    """exp(ν) (4, 4) of the twist ``nu`` = [v; w] (6,) ([m], [rad]) (§2.6.3, corrected).

    Rotation exp3(w); translation (w wᵀ v + (I − exp3(w)) (w × v))/‖w‖². The notes print 1/‖w‖, which is
    wrong (for v ∥ w the screw advances by v; the printed formula gives ‖w‖ v). Below
    θ = 0.1 the equivalent V v = v + ((1 − cos θ)/θ²) w × v + ((θ − sin θ)/θ³) w × (w × v) is used.
    """
    return _exp6(rotation_vector(nu, 6, "nu"))


def _log6(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    w = _log3(R)
    t = _norm(w)
    if t >= SMALL_ROTATION:  # §2.6.3 with ‖w‖², not the printed ‖w‖
        v = t * t * np.linalg.solve(np.outer(w, w) + (np.eye(3) - R) @ _skew(w), p)
    else:  # V⁻¹ p = p − ½ w × p + F(θ) w × (w × p)
        wp = np.cross(w, p)
        v = p - 0.5 * wp + _F(t) * np.cross(w, wp)
    return np.concatenate([v, w])


def log6(M: Any, *, project: bool = False) -> np.ndarray:
    """log(M) = [v; w] (6,), ‖w‖ ∈ [0, π] (§2.6.3, corrected), inverse of :func:`exp6` on that domain.

    w = log3(R) and v = ‖w‖² (w wᵀ + (I − R) ŵ)⁻¹ t: the notes print ‖w‖, which is wrong (the matrix is
    ‖w‖² V, V → I at θ → 0). Below θ = 0.1: v = V⁻¹ t = t − ½ w × t + ((1 − (θ/2) cot(θ/2))/θ²) w × (w × t).
    """
    return _log6(*_pose(M, "M", project))


def _Q(rho: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Off-diagonal block of the *left* Jacobian of exp6 at [ρ; φ]."""
    t = _norm(phi)
    P, Rh = _skew(phi), _skew(rho)
    PR, RP, PRP = P @ Rh, Rh @ P, P @ Rh @ P
    return (
        0.5 * Rh
        + _C(t) * (PR + RP + PRP)
        + _D(t) * (P @ PR + RP @ P - 3.0 * PRP)
        + _E(t) * (PRP @ P + P @ PRP)
    )


def jexp6(nu: Any) -> np.ndarray:
    """Right Jacobian (6, 6) of exp6 at ``nu`` = [v; w] (not in the notes): [[J, Q], [0, J]] with
    J = jexp3(w) and Q the closed-form coupling block of [Barfoot 2017] evaluated at −ν (the right Jacobian
    at ν is the left Jacobian at −ν).
    """
    nu = rotation_vector(nu, 6, "nu")
    out = np.zeros((6, 6))
    out[:3, :3] = out[3:, 3:] = _jexp3(nu[3:])
    out[:3, 3:] = _Q(-nu[:3], -nu[3:])
    return out


def jlog6(M: Any, *, project: bool = False) -> np.ndarray:
    """Right Jacobian (6, 6) of log6 at ``M`` (not in the notes; [Barfoot 2017]), the block inverse of
    jexp6(log6 M): [[J⁻¹, −J⁻¹ Q J⁻¹], [0, J⁻¹]] with J⁻¹ = jlog3(R).
    """
    nu = _log6(*_pose(M, "M", project))
    Jinv = _jlog3_of(nu[3:])
    out = np.zeros((6, 6))
    out[:3, :3] = out[3:, 3:] = Jinv
    out[:3, 3:] = -Jinv @ _Q(-nu[:3], -nu[3:]) @ Jinv
    return out


# ---------------------------------------------------------------------------------------------------------
# §2.5, §2.6.3 — distances
# ---------------------------------------------------------------------------------------------------------


def rotation_distance(R1: Any, R2: Any, *, project: bool = False) -> float:
    """d(R1, R2) = ‖log(R1ᵀ R2)‖ ∈ [0, π] [rad] (§2.5)."""
    R1 = _validate.rotation(R1, "R1", project=project)
    R2 = _validate.rotation(R2, "R2", project=project)
    return _norm(_log3(R1.T @ R2))


def pose_distance(M1: Any, M2: Any, *, project: bool = False) -> float:
    """d(M1, M2) = ‖log(M1⁻¹ M2)‖ (§2.6.3), mixing [m] and [rad] with unit weights."""
    R1, t1 = _pose(M1, "M1", project)
    R2, t2 = _pose(M2, "M2", project)
    return _norm(_log6(R1.T @ R2, R1.T @ (t2 - t1)))
