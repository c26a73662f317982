"""Errata of Chapter 4 (inverse kinematics: §4.1 Newton–Raphson, §4.2 trajectory tracking, §4.3 task
priority), found by computation.

The ``printed_*`` functions transcribe what §4 prints, in plain numpy; the corrections are those of the
textbook layer :mod:`robokit.textbook.ik`, which every check runs. Each erratum of :data:`ERRATA` measures the
printed and the corrected formula against a ground truth on the same random inputs: Pinocchio's kinematics
(``pin.framesForwardKinematics``, ``pin.computeFrameJacobian``, ``pin.log6``, ``pin.Jlog6``), central finite
differences of the tracking error, or brute-force nested least squares (null-space bases by the SVD) for the
task hierarchies.

Robots: ``panda`` with its fingers locked (frame ``panda_hand``, nv = 7: a redundant arm), ``ur5`` (frame
``tool0``, nv = 6) — both kinematics only, from example-robot-data's URDF, shared with the Chapter 3 errata —
and robokit's ``planar_2r`` (frame ``ee``, links 1.0 m and 0.8 m, moving in the x-z plane).

Checked and correct as printed (no erratum), by the tests of ``tests/errata/test_errata_ch4.py`` and
``tests/ik/test_ik_textbook.py``:

- §4.1 (4.1.1) min_q ‖log(⁰K_n(q)⁻¹ M*)‖: log(M(q)⁻¹M*) = −log(M*⁻¹M(q)) exactly (the log of the inverse),
  so it has the norm of the error e = log(M*⁻¹M) used in §4.2 and the same minimisers as min ½‖f‖²; only
  the sign of the vector differs, which is why J must be ∂f/∂x of the f one uses.
- §4.1 J(x) = ∂f/∂x(x) and ∇_p ½‖f + Jp‖² = Jᵀ(f + Jp). For f = log6(M*⁻¹M(q)) and steps q ⊕ p this J is
  Jlog6(M*⁻¹M) J_local (:func:`robokit.textbook.ik.residual`, against finite differences). The candidate "the
  first-order model needs Jlog6, not J_local" is no erratum of §4.1, which never equates J with the
  kinematic Jacobian; and it would change no step that §4.1 takes with a J of full row rank: f = log X is a
  fixed vector of the log's Jacobian, Jlog6(X) f = f, so Jlog6·J p = −f and J_local p = −f have the same
  solutions and the minimum-norm step −J⁺f is the same with or without Jlog6. Measured: identical
  Gauss–Newton iterates, to rounding, on the Panda and the UR5. Jlog6 changes the gradient Jᵀf (on SE(3)
  Jlog6ᵀ f ≠ f; on SO(3) Jlog3ᵀ f = f) and the least-squares steps where J p = −f has no exact solution
  (m > rank J). §4.2 is where the print does drop Jlog6 (ė = J q̇ − v* for any q̇), and that is an erratum
  below.
- §4.1 "Newton–Raphson": for a square J it is Newton's method on f(q) = 0; for a rectangular J the method
  (p = −J⁺f) is Gauss–Newton. A name, not a formula.
- §4.2 M(q(t)) = ⨉_{i=0}^n K_i(q_i(t)): right when K_i is read as §3.1's relative placement q_i ↦ M_i(q_i)
  of two adjacent frames (= ⁱ⁻¹Pᵢ Kᵢ(qᵢ) in §3.2.1's notation, where Kᵢ alone omits the placements ⁱ⁻¹Pᵢ)
  and the end effector as the last joint's frame; a reading makes it right, so it is not recorded.
- §4.2 v(t) = J(q(t)) q̇(t), e = M ⊖ M* = log(M*⁻¹M) (Pinocchio's difference convention), the profile
  ė = −λe and the problem (4.2.1) min ½‖ė + λe‖²; the norm as displayed, ‖J q̇ − v* + λe‖, is ė + λe: only
  the b read off from it is wrong (erratum below).
- §4.3 "minimize the energy consumption of the robot by minimizing the norm of the joint speeds": loose, not
  recorded. ‖q̇‖² is a proxy: the kinetic energy ½q̇ᵀM(q)q̇ of a task velocity is least for the
  inertia-weighted pseudo-inverse M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹, and the minimum-norm q̇ = J⁺v spends more (measured on
  the Panda: from under 1 % to over 100 % more, depending on q); but the notes define no energy model
  (kinetic energy, motor losses), so no computation can decide which one the sentence means.
- §4.3.2 x* = A⁺b solves min ‖Ax − b‖, every least-squares solution is A⁺b + (I − A⁺A)y, I − A⁺A is the
  orthogonal projector onto ker A, and the final formula x* = A₁⁺b₁ + (I − A₁⁺A₁)Ã₂⁺b̃₂ is the strict
  hierarchy's (minimum-norm) solution, against brute-force nested least squares.

Three entries are errors (the missing transpose of §4.1, its q_l for q_k, which makes the printed iteration
step from the wrong iterate, and the sign of b in §4.2), the others remarks (true as printed under a
hypothesis they state). Read under the notes' most natural reading, §4.1's "‖Jᵀf‖ ≤ ε*" is the standard
first-order test (a remark on when it bounds ‖f‖) and §4.3.1's "α₁ ≫ α₂ … numerically unstable" is the
ill-conditioning of the normal equations (a remark on how far it goes).

Remarks that no computation can check are folded into the entry of the same formula and marked
reading-based: §4.1's min_p ½‖f(x₀ + p)‖² "=" ½‖f(x) + J(x)p‖² (x₀ for x, and an approximation written as
an equality) into the normal-equations erratum; §4.3.1's ‖A₁x + b₁‖ (the sign of §4.2 and §4.3.2 is ‖Ax − b‖) into the §4.3.1 erratum;
§4.3.2's min ‖A₂x + b₂‖ s.t. A₁x = b (sign, and b for b₁) into the §4.3.2 erratum.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

import robokit
from robokit.errata import Erratum, max_error, min_error
from robokit.errors import DimensionError, InvalidArgument
from robokit.textbook import ik as textbook

__all__ = [
    "ERRATA",
    "MANIFOLD_READINGS",
    "nested_least_squares",
    "printed_converged",
    "printed_error_rate",
    "printed_manifold_iteration",
    "printed_newton_raphson",
    "printed_newton_step",
    "printed_pseudo_inverse",
    "printed_tracking_velocity",
    "reach_fraction",
    "weighted_normal_equations",
]


# ---------------------------------------------------------------------------------------------------------
# Robots and Pinocchio ground truth
# ---------------------------------------------------------------------------------------------------------


@functools.cache
def _panda() -> robokit.Robot:
    """Panda's arm (kinematics only, example-robot-data's URDF), fingers locked at 0: nq = nv = 7."""
    from robokit.errata.chapter3 import _robot

    model = _robot("panda").model
    fingers = [model.getJointId(f"panda_finger_joint{i}") for i in (1, 2)]
    return robokit.Robot(pin.buildReducedModel(model, fingers, pin.neutral(model)), name="panda")


@functools.cache
def _ur5() -> robokit.Robot:
    from robokit.errata.chapter3 import _robot

    return _robot("ur5")


@functools.cache
def _planar_2r() -> robokit.Robot:
    return robokit.load("planar_2r")


def _placement(robot: robokit.Robot, data: pin.Data, q: np.ndarray, fid: int) -> pin.SE3:
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[fid].copy()


def _pose_error(
    robot: robokit.Robot, data: pin.Data, q: np.ndarray, fid: int, M_star: pin.SE3
) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's e = log6(M*⁻¹M(q)) (6,) and J_e = Jlog6(M*⁻¹M) J_local (6, nv)."""
    X = M_star.inverse() * _placement(robot, data, q, fid)
    J = pin.computeFrameJacobian(robot.model, data, q, fid, pin.LOCAL)
    return pin.log6(X).vector, pin.Jlog6(X) @ J


def _random_pose_error(rng: np.random.Generator, low: float, high: float) -> np.ndarray:
    """A twist e (6,) of random direction with ‖e‖ uniform in [low, high]."""
    e = rng.normal(size=6)
    return e * (rng.uniform(low, high) / np.linalg.norm(e))


# ---------------------------------------------------------------------------------------------------------
# §4.1 as printed
# ---------------------------------------------------------------------------------------------------------


def printed_newton_step(J: np.ndarray, f: np.ndarray) -> np.ndarray:
    """§4.1 as printed: p* = −(J(x)ᵀJ(x))⁻¹ J(x) f(x).

    J f is defined only for a square J (n = m: 6 joints for a pose): J (m, n) acts on ℝⁿ and f ∈ ℝᵐ.

    Raises:
        DimensionError: J is not square (J f undefined).
    """
    J, f = np.asarray(J, dtype=float), np.asarray(f, dtype=float)
    if J.shape[1] != f.shape[0]:
        raise DimensionError("f in J(x) f(x) (as printed)", (J.shape[1],), f.shape)
    return np.asarray(-np.linalg.solve(J.T @ J, J @ f))


def printed_pseudo_inverse(J: np.ndarray) -> np.ndarray:
    """§4.1 / §4.2 as printed: J⁺ = (JᵀJ)⁻¹Jᵀ (n, m), by an LU solve. When LAPACK finds JᵀJ exactly singular
    (a zero pivot) the inverse does not exist and every entry is +inf; usually rounding hides the singularity
    and, for a J of full row rank, the solve returns a right inverse of J that is J⁺ plus an arbitrary part in
    ker J (the right-hand side Jᵀ lies in the range of JᵀJ)."""
    J = np.asarray(J, dtype=float)
    try:
        return np.asarray(np.linalg.solve(J.T @ J, J.T))
    except np.linalg.LinAlgError:
        return np.full(J.T.shape, math.inf)


def printed_converged(J: np.ndarray, f: np.ndarray, epsilon: float) -> bool:
    """§4.1's stopping test as printed: ‖J(x)ᵀ f(x)‖ ≤ ε*."""
    return bool(np.linalg.norm(np.asarray(J).T @ np.asarray(f)) <= epsilon)


def printed_newton_raphson(
    robot: robokit.Robot, target: Any, frame: str | int, q0: np.ndarray, epsilon: float, max_iterations: int
) -> tuple[np.ndarray, int, bool]:
    """§4.1's iteration q_{k+1} = q_k ⊕ p_k, p_k = −J⁺f (the corrected step, so that only the stopping test
    differs from :func:`robokit.textbook.ik.solve`), stopped by the printed test
    ‖Jᵀf‖ ≤ ε*. Returns (q_k, k, whether the printed test stopped it within ``max_iterations``)."""
    q = np.array(q0, dtype=float)
    for k in range(max_iterations + 1):
        f, J = textbook.residual(robot, q, target, frame)
        if printed_converged(J, f, epsilon):
            return q, k, True
        if k < max_iterations:
            q = textbook.integrate(robot, q, -np.linalg.pinv(J) @ f)
    return q, max_iterations, False


#: The readings of the undefined index l of §4.1's q_{k+1} = q_l ⊕ α p_k: a fixed earlier iterate (the start,
#: l = 0) or the one before the current (l = k − 1, with q₋₁ = q₀).
MANIFOLD_READINGS: tuple[str, ...] = ("start", "previous")


def printed_manifold_iteration(
    robot: robokit.Robot,
    target: Any,
    frame: str | int,
    q0: np.ndarray,
    iterations: int,
    *,
    reading: str,
    alpha: float = 1.0,
) -> list[np.ndarray]:
    """§4.1's iteration on a manifold as printed: q_{k+1} = q_l ⊕ α p_k, p_k = −J(q_k)⁺ f(q_k).

    The step p_k is the corrected one (:func:`robokit.textbook.ik.residual`, the SVD pseudo-inverse) and ⊕ is
    :func:`robokit.textbook.ik.integrate`, so that only the index l is the print's. The print does not define
    l: ``reading`` ``"start"`` takes l = 0, ``"previous"`` l = k − 1 (q₋₁ = q₀) (:data:`MANIFOLD_READINGS`).
    Returns the iterates q₀ … q_N (N = ``iterations``), each (nq,).

    Raises:
        InvalidArgument: ``reading`` is not one of :data:`MANIFOLD_READINGS`.
    """
    if reading not in MANIFOLD_READINGS:
        raise InvalidArgument(f"reading must be one of {MANIFOLD_READINGS}, got {reading!r}")
    iterates = [np.array(q0, dtype=float)]
    for k in range(iterations):
        f, J = textbook.residual(robot, iterates[k], target, frame)
        p = -np.linalg.pinv(J) @ f
        base = iterates[0] if reading == "start" else iterates[max(k - 1, 0)]
        iterates.append(textbook.integrate(robot, base, alpha * p))
    return iterates


# ---------------------------------------------------------------------------------------------------------
# §4.2 as printed
# ---------------------------------------------------------------------------------------------------------


def printed_error_rate(J: np.ndarray, qdot: np.ndarray, v_star: np.ndarray) -> np.ndarray:
    """§4.2 as printed: ė = v − v* = J(q) q̇ − v* (6,), with J and v* in one frame (the reading's)."""
    return np.asarray(np.asarray(J) @ np.asarray(qdot) - np.asarray(v_star))


def printed_tracking_velocity(J: np.ndarray, e: np.ndarray, v_star: np.ndarray, gain: float) -> np.ndarray:
    """§4.2 as printed: x* = A⁺b with A = J(q) and b = v* + λ(M(q) ⊖ M*) = v* + λe (the pseudo-inverse by
    the SVD, so that only b is the print's)."""
    return np.asarray(np.linalg.pinv(J) @ (np.asarray(v_star) + gain * np.asarray(e)))


# ---------------------------------------------------------------------------------------------------------
# §4.3 helpers
# ---------------------------------------------------------------------------------------------------------


def weighted_normal_equations(
    levels: Sequence[tuple[np.ndarray, np.ndarray]], weights: Sequence[float]
) -> np.ndarray:
    """§4.3.1's weighted problem min Σ αᵢ‖Aᵢx − bᵢ‖² solved by its normal equations
    (Σ αᵢAᵢᵀAᵢ) x = Σ αᵢAᵢᵀbᵢ (LU): the way whose condition number grows like α₁/α₂ (what a QP solver
    given the Hessian does); :func:`robokit.textbook.ik.solve_weighted` solves the same problem by stacked least
    squares."""
    H = sum(w * A.T @ A for w, (A, _) in zip(weights, levels, strict=True))
    g = sum(w * A.T @ b for w, (A, b) in zip(weights, levels, strict=True))
    return np.asarray(np.linalg.solve(H, g))


def _null_space(A: np.ndarray) -> np.ndarray:
    """An orthonormal basis (n, k) of ker A, by the SVD (rank cut at max(m, n)·ε·σ_max)."""
    _, s, Vt = np.linalg.svd(A)
    cut = max(A.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    rank = int(np.sum(s > cut))
    return np.asarray(Vt[rank:].T)


def nested_least_squares(levels: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The strict hierarchy by brute force (the ground truth of §4.3.2): level k minimises ‖Aₖx − bₖ‖ over
    the minimisers of the levels above, parametrised explicitly as x + N z with N an orthonormal basis of the
    null space left (SVD), z by ``numpy.linalg.lstsq`` (minimum norm, so the result is the minimum-norm
    point of the last solution set). Returns x (n,)."""
    n = levels[0][0].shape[1]
    x, N = np.zeros(n), np.eye(n)
    for A, b in levels:
        AN = A @ N
        z = np.linalg.lstsq(AN, b - A @ x, rcond=None)[0]
        x = x + N @ z
        N = N @ _null_space(AN) if N.shape[1] else N
    return x


def reach_fraction(
    levels: Sequence[tuple[np.ndarray, np.ndarray]], x: np.ndarray, x_strict: np.ndarray
) -> float:
    """How far ``x`` gets on the second task, as a fraction of what the strict hierarchy gets:
    (‖r₂(x₁)‖ − ‖r₂(x)‖)/(‖r₂(x₁)‖ − ‖r₂(x*)‖), rᵢ(x) = Aᵢx − bᵢ, x₁ = A₁⁺b₁ (the first task alone, which
    ignores the target) and x* the strict solution: 0 = no closer to the target than ignoring it, 1 = as
    close as the strict hierarchy."""
    (A1, b1), (A2, b2) = levels
    x1 = np.linalg.pinv(A1) @ b1
    r = [float(np.linalg.norm(A2 @ y - b2)) for y in (x1, x, x_strict)]
    return (r[0] - r[1]) / (r[0] - r[2])


def _random_tasks(
    rng: np.random.Generator, m1: int, m2: int, n: int = 7, rank1: int | None = None
) -> list[tuple[np.ndarray, np.ndarray]]:
    A1 = rng.normal(size=(m1, n))
    if rank1 is not None:  # a rank-deficient first task: A₁x = b₁ then has no solution for a random b₁
        A1 = rng.normal(size=(m1, rank1)) @ rng.normal(size=(rank1, n))
    return [(A1, rng.normal(size=m1)), (rng.normal(size=(m2, n)), rng.normal(size=m2))]


# ---------------------------------------------------------------------------------------------------------
# The checks
# ---------------------------------------------------------------------------------------------------------


def _check_normal_equations(rng: np.random.Generator) -> tuple[float, float]:
    robot = _ur5()  # J (6 × 6): the only shape for which the printed J f is defined
    data = robot.model.createData()
    fid = robot.frame_id("tool0")
    printed: list[float] = []
    corrected: list[float] = []
    for _ in range(12):
        q = robot.random_configuration(rng)
        target = _placement(robot, data, robot.random_configuration(rng), fid)
        f, J = _pose_error(robot, data, q, fid, target)
        scale = np.linalg.norm(J.T @ f)
        for p, out in ((printed_newton_step(J, f), printed), (-np.linalg.solve(J.T @ J, J.T @ f), corrected)):
            out.append(np.linalg.norm(J.T @ (f + J @ p)) / scale)  # the normal equations Jᵀ(f + Jp*) = 0
    return min_error(printed), max_error(corrected)


def _check_pseudo_inverse(rng: np.random.Generator) -> tuple[float, float]:
    robot = _panda()  # J (6 × 7): rank 6, so JᵀJ (7 × 7) is singular
    data = robot.model.createData()
    fid = robot.frame_id("panda_hand")
    printed, corrected = [], []
    for _ in range(12):
        q = robot.random_configuration(rng)
        target = _placement(robot, data, robot.random_configuration(rng), fid)
        _, J = _pose_error(robot, data, q, fid, target)
        truth = np.linalg.pinv(J)  # Moore–Penrose by the SVD
        scale = np.linalg.norm(truth)
        printed.append(np.linalg.norm(printed_pseudo_inverse(J) - truth) / scale)
        corrected.append(np.linalg.norm(J.T @ np.linalg.inv(J @ J.T) - truth) / scale)
    return min_error(printed), max_error(corrected)


def _check_stopping_test(rng: np.random.Generator) -> tuple[float, float]:
    epsilon, budget = 1e-10, 60
    runs: list[tuple[robokit.Robot, str, Any, np.ndarray]] = []
    planar = _planar_2r()
    for folded in (False, False, True):
        # a start at a singular configuration (arm stretched, q₂ = 0, or folded, q₂ = π) and a position target
        # on the arm's line: f ⊥ range(J), so Jᵀf = 0 although the target is 0.1 m to 1.5 m away
        theta = rng.uniform(-np.pi, np.pi)
        direction = np.array([math.cos(theta), 0.0, -math.sin(theta)])
        if folded:
            reach = rng.uniform(0.3, 1.5)
        else:
            reach = rng.uniform(0.3, 1.6) if rng.random() < 0.5 else rng.uniform(2.0, 3.0)
        runs.append((planar, "ee", reach * direction, np.array([theta, math.pi if folded else 0.0])))
    ur5 = _ur5()
    data = ur5.model.createData()
    fid = ur5.frame_id("tool0")
    q_singular = np.zeros(6)  # UR5's zero posture: elbow stretched, J of rank 5
    J = pin.computeFrameJacobian(ur5.model, data, q_singular, fid, pin.LOCAL)
    u = np.linalg.svd(J)[0][:, -1]  # uᵀJ = 0
    for _ in range(2):
        # M* = M(q₀) exp6(−ξ) with Jlog6(exp6 ξ)ᵀ ξ = s u, i.e. the fixed point ξ = Jexp6(ξ)ᵀ(s u): then f = ξ
        # and J_eᵀ f = J_localᵀ Jlog6ᵀ ξ = s J_localᵀ u = 0
        s = rng.uniform(0.05, 0.2) * rng.choice([-1.0, 1.0])
        xi = s * u
        for _ in range(40):
            xi = pin.Jexp6(xi).T @ (s * u)
        runs.append((ur5, "tool0", _placement(ur5, data, q_singular, fid) * pin.exp6(-xi), q_singular))
    planar_data = planar.model.createData()
    for _ in range(4):  # reachable targets from generic starts
        goal = _placement(planar, planar_data, planar.random_configuration(rng), planar.frame_id("ee"))
        runs.append((planar, "ee", goal.translation, planar.random_configuration(rng)))
        q_goal = ur5.random_configuration(rng)
        runs.append(
            (ur5, "tool0", _placement(ur5, data, q_goal, fid), q_goal + rng.normal(scale=0.2, size=6))
        )
    printed, corrected = [], []
    for robot, frame, target, q0 in runs:
        q, _, stopped = printed_newton_raphson(robot, target, frame, q0, epsilon, budget)
        if stopped:  # the printed test says: precision ε* reached
            printed.append(np.linalg.norm(textbook.residual(robot, q, target, frame)[0]))
        result = textbook.solve(robot, target, frame, q0=q0, tolerance=epsilon, max_iterations=budget)
        if result.success:
            corrected.append(np.linalg.norm(_truth_residual(robot, result.q, frame, target)))
    return max_error(printed, "runs stopped by the printed test"), max_error(corrected, "successful runs")


def _truth_residual(robot: robokit.Robot, q: np.ndarray, frame: str, target: Any) -> np.ndarray:
    """f(q) by Pinocchio: log6(M*⁻¹M) for a pose target, p(q) − p* for a position."""
    data = robot.model.createData()
    M = _placement(robot, data, q, robot.frame_id(frame))
    if isinstance(target, pin.SE3):
        return np.asarray(pin.log6(target.inverse() * M).vector)
    return np.asarray(M.translation - target)


def _check_manifold_iteration(rng: np.random.Generator) -> tuple[float, float]:
    robot = _ur5()
    data = robot.model.createData()
    fid = robot.frame_id("tool0")
    iterations = 40
    printed, corrected = [], []
    for _ in range(6):
        q_goal = robot.random_configuration(rng)
        while _smallest_singular_value(robot, data, q_goal, fid) < 0.1:  # a well-conditioned solution
            q_goal = robot.random_configuration(rng)
        target = _placement(robot, data, q_goal, fid)
        q0 = q_goal + rng.normal(scale=0.1, size=robot.model.nv)  # a reachable target 0.1 rad per joint away

        start = float(np.linalg.norm(_truth_residual(robot, q0, "tool0", target)))

        def settled(
            q_last: np.ndarray, q_before: np.ndarray, target: pin.SE3 = target, start: float = start
        ) -> float:
            # an iteration that converges ends with both last iterates on the target (Pinocchio's f): the
            # larger of their errors, as a fraction of the start's
            errors = [np.linalg.norm(_truth_residual(robot, q, "tool0", target)) for q in (q_last, q_before)]
            return float(max(errors) / start)

        by_reading = []
        for reading in MANIFOLD_READINGS:
            iterates = printed_manifold_iteration(robot, target, "tool0", q0, iterations, reading=reading)
            by_reading.append(settled(iterates[-1], iterates[-2]))
        printed.append(min(by_reading))  # the print is given its best reading of l
        iterates = [q0]  # q_{k+1} = q_k ⊕ p_k
        for _ in range(iterations):
            f, J = textbook.residual(robot, iterates[-1], target, "tool0")
            iterates.append(textbook.integrate(robot, iterates[-1], -np.linalg.pinv(J) @ f))
        corrected.append(settled(iterates[-1], iterates[-2]))
    return min_error(printed), max_error(corrected)


def _check_error_rate(rng: np.random.Generator) -> tuple[float, float]:
    robot = _panda()
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id("panda_hand")
    h = 1e-6
    readings: dict[str, list[float]] = {"local": [], "world": [], "local_world_aligned": []}
    corrected = []
    for _ in range(8):
        q = robot.random_configuration(rng)
        M = _placement(robot, data, q, fid)
        M_star = M * pin.exp6(-_random_pose_error(rng, 0.05, 0.5))  # e = log6(M*⁻¹M) of that size
        qdot, v_star = rng.normal(size=model.nv), rng.normal(size=6)  # v*: M*⁻¹Ṁ*, in M*'s own axes

        def error(t: float, q=q, qdot=qdot, M_star=M_star, v_star=v_star) -> np.ndarray:
            desired = M_star * pin.exp6(t * v_star)
            return np.asarray(pin.log6(desired.inverse() * _placement(robot, data, q + t * qdot, fid)).vector)

        truth = (error(h) - error(-h)) / (2 * h)  # central difference (Panda's joints: q ⊕ t q̇ = q + t q̇)
        scale = np.linalg.norm(truth)
        for name, rf in (
            ("local", pin.LOCAL),
            ("world", pin.WORLD),
            ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED),
        ):
            J = pin.computeFrameJacobian(model, data, q, fid, rf)
            if rf == pin.LOCAL:
                vs = v_star
            elif rf == pin.WORLD:
                vs = M_star.action @ v_star  # the desired spatial twist at the world origin
            else:
                vs = np.concatenate([M_star.rotation @ v_star[:3], M_star.rotation @ v_star[3:]])
            readings[name].append(np.linalg.norm(printed_error_rate(J, qdot, vs) - truth) / scale)
        rate = textbook.error_rate(robot, q, qdot, M_star, fid, velocity=v_star)
        corrected.append(np.linalg.norm(rate - truth) / scale)
    # the print says in which frame neither v nor v* is: it is given its best reading
    return min_error([max_error(errs) for errs in readings.values()]), max_error(corrected)


def _rk4(
    law: Callable[[np.ndarray, float], np.ndarray], q0: np.ndarray, duration: float, steps: int
) -> np.ndarray:
    """q(T) of q̇ = law(q, t) by classical Runge–Kutta (Euclidean joints: q + h k)."""
    q, h = np.array(q0, dtype=float), duration / steps
    for i in range(steps):
        t = i * h
        k1 = law(q, t)
        k2 = law(q + 0.5 * h * k1, t + 0.5 * h)
        k3 = law(q + 0.5 * h * k2, t + 0.5 * h)
        k4 = law(q + h * k3, t + h)
        q = q + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


def _smallest_singular_value(robot: robokit.Robot, data: pin.Data, q: np.ndarray, fid: int) -> float:
    return float(np.linalg.svd(pin.computeFrameJacobian(robot.model, data, q, fid, pin.LOCAL))[1][-1])


def _check_tracking_sign(rng: np.random.Generator) -> tuple[float, float]:
    robot = _panda()
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id("panda_hand")
    printed: list[float] = []
    corrected: list[float] = []
    for moving in (False, True, True):
        q0 = robot.random_configuration(rng)
        while _smallest_singular_value(robot, data, q0, fid) < 0.1:  # ė = −λe needs J of full row rank
            q0 = robot.random_configuration(rng)
        e0 = _random_pose_error(rng, 0.05, 0.15)
        M0 = _placement(robot, data, q0, fid) * pin.exp6(-e0)  # e(0) = e0
        v_star = _random_pose_error(rng, 0.05, 0.2) if moving else np.zeros(6)  # a screw motion, or still
        lam = rng.uniform(2.0, 4.0)
        duration = 1.0 / lam

        def desired(t: float, M0=M0, v_star=v_star) -> pin.SE3:
            return M0 * pin.exp6(t * v_star)

        def printed_law(q: np.ndarray, t: float, desired=desired, v_star=v_star, lam=lam) -> np.ndarray:
            e = pin.log6(desired(t).inverse() * _placement(robot, data, q, fid)).vector
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)  # the local reading: v = J q̇
            return printed_tracking_velocity(J, e, v_star, lam)

        def corrected_law(q: np.ndarray, t: float, desired=desired, v_star=v_star, lam=lam) -> np.ndarray:
            return textbook.tracking_velocity(robot, q, desired(t), fid, gain=lam, velocity=v_star)

        profile = math.exp(-lam * duration) * e0  # ė = −λe: e(T) = e^{−λT} e(0)
        for law, out in ((printed_law, printed), (corrected_law, corrected)):
            qT = _rk4(law, q0, duration, 30)
            eT = pin.log6(desired(duration).inverse() * _placement(robot, data, qT, fid)).vector
            out.append(np.linalg.norm(eT - profile) / np.linalg.norm(e0))
    return min_error(printed), max_error(corrected)


def _check_weighted_claim(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    for _ in range(6):
        m1 = int(rng.integers(2, 5))
        levels = _random_tasks(rng, m1, int(rng.integers(8 - m1, 7)))  # m₁ + m₂ > n = 7: the tasks conflict
        x_strict = nested_least_squares(levels)
        for ratio in (1e4, 1e6, 1e8, 1e10):  # α₁/α₂ ≫ 1, solved by the normal equations
            printed.append(reach_fraction(levels, weighted_normal_equations(levels, (ratio, 1.0)), x_strict))
        x_weighted = textbook.solve_weighted(levels, (1e12, 1.0)).qdot
        corrected.append(np.linalg.norm(x_weighted - x_strict) / np.linalg.norm(x_strict))
    return min_error(printed), max_error(corrected)


def _check_projector(rng: np.random.Generator) -> tuple[float, float]:
    printed, corrected = [], []
    samples = []
    for _ in range(4):
        m1 = int(rng.integers(2, 5))
        samples.append(("conflicting", _random_tasks(rng, m1, int(rng.integers(8 - m1, 7)))))
    samples += [
        ("compatible", _random_tasks(rng, 2, 3)),
        ("infeasible A₁", _random_tasks(rng, 4, 4, rank1=2)),
    ]
    rtol = textbook.RANK_TOLERANCE
    for kind, levels in samples:
        (A1, b1), (A2, b2) = levels
        A1p = np.linalg.pinv(A1, rtol=rtol)
        A2t = A2 @ (np.eye(A1.shape[1]) - A1p @ A1)
        b2t = b2 - A2 @ A1p @ b1
        y = np.linalg.pinv(A2t, rtol=rtol) @ b2t
        residual = np.linalg.norm(A2t @ y - b2t)
        if kind == "conflicting":  # the printed "⇔": does y = Ã₂⁺b̃₂ satisfy Ã₂y = b̃₂?
            printed.append(residual / np.linalg.norm(b2t))
        best = np.linalg.norm(A2t @ np.linalg.lstsq(A2t, b2t, rcond=rtol)[0] - b2t)
        truth = nested_least_squares(levels)
        x = textbook.prioritized(A1, b1, A2, b2)
        corrected.append(
            max(np.linalg.norm(x - truth) / np.linalg.norm(truth), (residual - best) / np.linalg.norm(b2t))
        )
    return max_error(printed), max_error(corrected)


# ---------------------------------------------------------------------------------------------------------
# The errata
# ---------------------------------------------------------------------------------------------------------

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        section="4.1",
        title="the Gauss–Newton step is −(JᵀJ)⁻¹Jᵀf: the transpose is missing",
        printed=(
            "∇_p(½‖f(x) + J(x)p‖²) = 0 ⇔ J(x)ᵀ(f(x) + J(x)p*) = 0 ⇔ p* = −(J(x)ᵀJ(x))⁻¹ J(x) f(x) "
            "(and, reading-based, the line above it: min_p ½‖f(x₀ + p)‖² = min_p ½‖f(x) + J(x)p‖²)"
        ),
        corrected=(
            "p* = −(J(x)ᵀJ(x))⁻¹ J(x)ᵀ f(x), the solution of the normal equations JᵀJ p* = −Jᵀf (for a J of "
            "full column rank); and min_p ½‖f(x + p)‖² ≈ min_p ½‖f(x) + J(x)p‖², the first-order model at "
            "x (not x₀), an approximation, not an equality"
        ),
        explanation=(
            "J(x) f(x) is not even defined unless J is square (J is m × n, f ∈ ℝᵐ): not for a pose of a "
            "7-joint arm (6 × 7) nor a planar arm; where it is defined (6 joints) the printed p* does not "
            "solve the normal equations of the line above."
        ),
        metric=(
            "ur5 ('tool0', J_e = Jlog6·J_local 6 × 6, the only shape where J f is defined), 12 random q and "
            "random reachable targets, f = log6(M*⁻¹M(q)) by Pinocchio; relative residual of the normal "
            "equations ‖Jᵀ(f + Jp*)‖/‖Jᵀf‖; printed: min over the samples, corrected: max"
        ),
        check=_check_normal_equations,
        threshold=0.1,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "printed_newton_step(J, f) = −(JᵀJ)⁻¹ J f on ur5 ('tool0', J_e 6 × 6: the only shape where J f is"
            " defined), 12 random q and reachable targets"
        ),
        truth=(
            "the normal equations Jᵀ(f + Jp*) = 0 of the line above, with f = log6(M*⁻¹M(q)) and J_e = "
            "Jlog6·J_local by Pinocchio"
        ),
    ),
    Erratum(
        section="4.1",
        title="(JᵀJ)⁻¹Jᵀ = J⁺ needs full column rank, which a redundant arm's J lacks",
        printed=(
            "(§4.1) p* = −(J(x)ᵀJ(x))⁻¹ J(x) f(x) ⇔ p* = −J(x)⁺ f(x), where J(x)⁺ is the Moore-Penrose "
            "pseudoinverse of J(x). (§4.2) x* = A⁺b = (AᵀA)⁻¹Aᵀb"
        ),
        corrected=(
            "J⁺ = (JᵀJ)⁻¹Jᵀ only if J has full column rank (more task rows than joints); for full row rank "
            "(a redundant arm: J 6 × 7 of rank 6) JᵀJ is singular and J⁺ = Jᵀ(JJᵀ)⁻¹; in general J⁺ by the "
            "SVD. Then p* = −J⁺f is the minimum-norm solution of the normal equations, which have infinitely "
            "many (p* + ker J), so the “⇔” holds only with full column rank"
        ),
        explanation=(
            "For the Panda (7 joints) JᵀJ is a 7 × 7 matrix of rank 6 (condition number 1e16–1e17): LAPACK "
            "finds its zero pivot on about one q in eight; otherwise an LU solve returns J⁺ plus a "
            "rounding-made part in ker J — the step still solves J p = −f, but with an arbitrary joint "
            "self-motion of the size of the step — and the explicit inverse not even a right inverse of J. "
            "The same holds for (AᵀA)⁻¹Aᵀ in the tracking law of §4.2."
        ),
        metric=(
            "panda with fingers locked ('panda_hand', J_e = Jlog6·J_local 6 × 7), 12 random q and targets; "
            "relative error ‖X − J⁺‖_F/‖J⁺‖_F against the SVD pseudo-inverse (numpy.linalg.pinv); printed: X "
            "= (JᵀJ)⁻¹Jᵀ (LU solve), min over the samples (a sample where LAPACK finds JᵀJ exactly singular, "
            "about one q in eight, counts as +inf); corrected: X = Jᵀ(JJᵀ)⁻¹, max"
        ),
        check=_check_pseudo_inverse,
        threshold=0.001,
        tolerance=1e-08,
        kind="remark",
        hypothesis=(
            "J of full column rank (no more joints than independent task rows): then JᵀJ is invertible and "
            "(JᵀJ)⁻¹Jᵀ = J⁺; a redundant arm (J 6 × 7, the case §4.3 studies) has full row rank instead, J⁺ ="
            " Jᵀ(JJᵀ)⁻¹"
        ),
    ),
    Erratum(
        section="4.1",
        title="‖Jᵀf‖ ≤ ε* bounds ‖f‖ only where J has full row rank",
        printed=(
            "We can then iteratively update: x_{k+1} = x_k + α p_k until we obtain ‖J(x)ᵀ f(x)‖ ≤ ε*, where "
            "ε* > 0 is a fixed precision we aim at achieving. This iterative method is known as the "
            "Newton-Raphson method."
        ),
        corrected=(
            "‖J(x)ᵀf(x)‖ ≤ ε* is the first-order (stationarity) test of min ½‖f‖², right as a stopping test; "
            "it bounds the residual, ‖f‖ ≤ ε*/σ_min(J), where J has full row rank. At a stationary point with"
            " f ≠ 0 (a singular configuration with f ⊥ range J, an unreachable target) it stops with ‖f‖ "
            "large, so success is ‖f(q_k)‖ ≤ ε, checked when it stops"
        ),
        explanation=(
            "The gradient test is the standard one for least squares, and ε* is its precision on the "
            "gradient. The gradient Jᵀf also vanishes wherever f is orthogonal to the range of J: a planar 2R"
            " arm stretched or folded with its target on the arm's line, a UR5 in its singular zero posture "
            "with a target along the lost direction. There the test stops at once with the target 0.05 m to "
            "1.5 m away: alone, it cannot tell success from a stationary failure."
        ),
        metric=(
            "pose error ‖f‖ [m; rad] (by Pinocchio) where the test declares convergence, max over runs with "
            "ε = 1e-10: 3 planar_2r position targets 0.1–1.5 m away on the line of a stretched or folded "
            "start, 2 ur5 pose targets ‖f‖ ∈ [0.05, 0.2] from q = 0 with J_eᵀf = 0 (f mapped by Jlog6ᵀ "
            "onto the left null vector of J_local), and 8 reachable targets from generic starts (2R, and ur5 "
            "from 0.2 rad away); printed: ‖Jᵀf‖ ≤ ε (steps −J⁺f); corrected: "
            "robokit.textbook.ik.solve (success iff ‖f‖ ≤ ε, which reports the stationary "
            "starts as failures)"
        ),
        check=_check_stopping_test,
        threshold=0.01,
        tolerance=1e-09,
        kind="remark",
        hypothesis=(
            "J(q) of full row rank where the test fires (σ_min(J) > 0): then ‖f‖ ≤ ‖Jᵀf‖/σ_min(J) ≤ "
            "ε*/σ_min(J), and the gradient's precision is a precision on the pose"
        ),
    ),
    Erratum(
        section="4.1",
        title="q_{k+1} = q_l ⊕ α p_k: the iterate to step from is q_k, not q_l",
        printed=("If we work on a differential manifold, we can use instead: q_{k+1} = q_l ⊕ α p_k"),
        corrected=(
            "q_{k+1} = q_k ⊕ α p_k, p_k = −J(q_k)⁺ f(q_k): the step computed at q_k is taken from q_k (the "
            "manifold form of x_{k+1} = x_k + α p_k just above)"
        ),
        explanation=(
            "l is defined nowhere, and the step p_k is computed at q_k: taken from any other iterate it is "
            "not a Newton step. From a fixed q_l (the start) the printed update swings between the start and "
            "one step away from it; from the previous iterate q_{k−1} it diverges (Fibonacci-like, "
            "d_{k+1} = d_{k−1} − d_k near the solution). Either way the printed iteration does not converge."
        ),
        metric=(
            "ur5 ('tool0'), 6 reachable targets M* = K(q*) (σ_min(J(q*)) ≥ 0.1) from q₀ = q* + N(0, 0.1²) per "
            "joint, 40 steps (α = 1, p_k = −J⁺f by the SVD); the larger pose error ‖f‖ (by Pinocchio) of the "
            "last two iterates over that of q₀ (both ≈ 0 when the iteration converges; ≈ 1 back at the "
            "start); printed: the better of the readings "
            "l = 0 and l = k − 1, min over the targets; corrected: q_{k+1} = q_k ⊕ p_k, max"
        ),
        check=_check_manifold_iteration,
        threshold=0.1,
        tolerance=1e-09,
        kind="error",
        evaluates=(
            "printed_manifold_iteration(robot, target, frame, q₀, 40, reading): q_{k+1} = q_l ⊕ α p_k with l "
            "read as the start (l = 0) or the previous iterate (l = k − 1), its best reading, on ur5 "
            "('tool0') from 0.1 rad per joint away"
        ),
        truth="the pose error f = log6(M*⁻¹M(q)) of the last two iterates by Pinocchio (pin.log6): 0 at the target",
    ),
    Erratum(
        section="4.2",
        title="ė = J q̇ − v* holds to first order in e: Jlog6 and the transport of v* are dropped",
        printed=(
            "The error in velocity space is given by: ė(t, q(t), q̇(t)) = v(q(t), q̇(t)) − v*(t) = "
            "J(q(t))q̇(t) − v*(t)"
        ),
        corrected=(
            "ė = Jlog6(M*⁻¹M) (J_local(q) q̇ − Ad(M⁻¹M*) v*), with v* = (M*⁻¹Ṁ*)^∨ the desired twist in the "
            "desired frame's axes and J_local the frame's local Jacobian; it reduces to J q̇ − v* only at "
            "e = 0 (M = M*), and only with both twists in local axes"
        ),
        explanation=(
            "e = log(M*⁻¹M) moves with the derivative of the log (Jlog6 = I + O(‖e‖)), and v and v* are "
            "twists of two different frames, M and M*, which differ as soon as e ≠ 0: the printed identity "
            "errs by O(‖e‖) in its best (local) reading, by O(1) in the world one."
        ),
        metric=(
            "panda ('panda_hand'), 8 random (q, q̇, v*) with ‖e‖ ∈ [0.05, 0.5]; relative error against ė by "
            "central differences (h = 1e-6) of e(t) = log6(M*(t)⁻¹M(q + t q̇)), M*(t) = M* exp6(t v*), all "
            "by Pinocchio; printed: the best of the LOCAL / WORLD / LOCAL_WORLD_ALIGNED readings of J and "
            "v*, max over the samples; corrected: robokit.textbook.ik.error_rate, max"
        ),
        check=_check_error_rate,
        threshold=0.01,
        tolerance=1e-06,
        kind="remark",
        hypothesis=(
            "a small error e: to first order in ‖e‖, Jlog6(M*⁻¹M) = I and the frames M and M* coincide, so v "
            "− v* is ė when J and v* are both in local axes (exact at e = 0 only)"
        ),
    ),
    Erratum(
        section="4.2",
        title="b = v* − λe: with the printed +λe the error grows as e^{λt}",
        printed=(
            "min_q̇ ½‖J(q(t))q̇(t) − v*(t) + λ(M(q) ⊖ M*)‖² … with A = J(q(t)) and b = v*(t) + λ(M(q) ⊖ M*)"
        ),
        corrected=(
            "ė + λe = J q̇ − (v* − λe): A = J(q) and b = v* − λ(M(q) ⊖ M*), with v* moved to the current "
            "frame's axes (previous erratum): q̇ = J_local⁺(Ad(M⁻¹M*) v* − λe), which gives ė = −λe exactly "
            "(Jlog6(X) e = e) when J_local has full row rank"
        ),
        explanation=(
            "The norm as displayed is ė + λe, but the b read off from it has the sign of λ flipped: "
            "A q̇ = b then gives ė = +λe, and the tracking error grows exponentially instead of decaying."
        ),
        metric=(
            "panda ('panda_hand'), closed loop over T = 1/λ (λ ∈ [2, 4] s⁻¹, RK4, 30 steps) from random q(0) "
            "with σ_min(J_local) ≥ 0.1 and ‖e(0)‖ ∈ [0.05, 0.15], one still target and two screw motions "
            "M*(t) = M*₀exp6(t v*), ‖v*‖ ∈ [0.05, 0.2]; "
            "deviation from the profile ‖e(T) − e^{−λT}e(0)‖/‖e(0)‖ (e by Pinocchio); printed: q̇ = "
            "J_local⁺(v* + λe) (its local reading), min over the runs (≈ e − 1/e = 2.35 for a still target); "
            "corrected: robokit.textbook.ik.tracking_velocity, max"
        ),
        check=_check_tracking_sign,
        threshold=0.5,
        tolerance=1e-05,
        kind="error",
        evaluates=(
            "printed_tracking_velocity(J, e, v*, λ) = J_local⁺(v* + λe) (its local reading; the "
            "pseudo-inverse by the SVD, so that only b is the print's), run in closed loop over T = 1/λ on "
            "panda ('panda_hand')"
        ),
        truth=(
            "the profile e(T) = e^{−λT}e(0) that ė = −λe prescribes, with e(T) = log6(M*(T)⁻¹M(q(T))) by "
            "Pinocchio"
        ),
    ),
    Erratum(
        section="4.3.1",
        title="α₁ ≫ α₂ ill-conditions only the normal equations: the target is still reached",
        printed=(
            "Given α₁ ≫ α₂ > 0, we might want to minimize: min_x α₁‖A₁x + b₁‖² + α₂‖A₂x + b₂‖² However, this "
            "approach does not guarantee that the first task will be strictly prioritized over the second "
            "one. … To ensure that the robot stays in a safe position, we need to strictly prioritize the "
            "first task, resulting in a much higher α₁ than α₂. This would lead to a numerically unstable "
            "problem, and the robot would likely not reach the target position."
        ),
        corrected=(
            "min_x α₁‖A₁x − b₁‖² + α₂‖A₂x − b₂‖² (the sign of §4.2 and §4.3.2, reading-based). As α₁/α₂ → ∞ "
            "its solution tends to the strict one at a distance O(α₂/α₁) and reaches the target as well as "
            "the strict hierarchy does; the first task is kept only to O(α₂/α₁), never exactly. Solved as "
            "one stacked least-squares problem [√α₁A₁; √α₂A₂] (QR / SVD) it stays accurate at any ratio; "
            "only the normal equations (Σ αᵢAᵢᵀAᵢ, condition number ∝ α₁/α₂) lose digits, enough to matter "
            "beyond α₁/α₂ ≈ 1e12"
        ),
        explanation=(
            "The notes are right that a finite weight gives no strict priority, and that a large ratio makes "
            "the normal equations ill-conditioned (what they call unstable). But the weighted solution tends "
            "to the strict one as α₁/α₂ → ∞, and solved by the normal equations up to α₁/α₂ = 1e10 it gets as"
            " close to the target as the strict hierarchy: “would likely not reach the target” holds only "
            "beyond the ratios that double precision carries in the normal equations."
        ),
        metric=(
            "6 random conflicting task pairs (A₁ m₁ × 7, A₂ m₂ × 7, m₁ + m₂ > 7, Gaussian); printed: the "
            "fraction of the strict hierarchy's progress toward task 2 (from x₁ = A₁⁺b₁, which ignores it) "
            "that the weighted solution by the normal equations achieves, min over α₁/α₂ ∈ {1e4, 1e6, 1e8, "
            "1e10} and the samples (the claim says ≈ 0; 1 = as close as the strict one); corrected: "
            "‖x_w − x*‖/‖x*‖ for robokit.textbook.ik.solve_weighted at α₁/α₂ = 1e12 against nested least squares, "
            "max"
        ),
        check=_check_weighted_claim,
        threshold=0.5,
        tolerance=1e-09,
        kind="remark",
        hypothesis=(
            "“numerically unstable” read as the ill-conditioning of the normal equations Σ αᵢAᵢᵀAᵢ (condition"
            " number ∝ α₁/α₂): it costs the target only beyond α₁/α₂ ≈ 1e12 in double precision, and never "
            "with a stacked least-squares solve"
        ),
    ),
    Erratum(
        section="4.3.2",
        title="y = Ã₂⁺b̃₂ solves Ã₂y = b̃₂ only for compatible tasks: it is the least-squares solution",
        printed=(
            "min_x ‖A₂x + b₂‖² s.t. A₁x = b … A₂(A₁⁺b₁ + (I − A₁⁺A₁)y) = b₂ ⇔ A₂(I − A₁⁺A₁)y = b₂ − "
            "A₂A₁⁺b₁ ⇔ y = Ã₂⁺b̃₂"
        ),
        corrected=(
            "min_x ‖A₂x − b₂‖² over the minimisers of ‖A₁x − b₁‖ (the set A₁x = b₁ when it is not empty; "
            "sign and index reading-based); y = Ã₂⁺b̃₂ minimises ‖Ã₂y − b̃₂‖ (the minimum-norm least-squares "
            "solution): when the tasks conflict Ã₂y = b̃₂ has no solution at all, and when it has, every y "
            "in Ã₂⁺b̃₂ + ker Ã₂ solves it. The final x* = A₁⁺b₁ + (I − A₁⁺A₁)Ã₂⁺b̃₂ is right"
        ),
        explanation=(
            "With m₁ + m₂ > n (a pose task on a 7-joint arm and another 3-D task) the second task cannot be "
            "met in the null space of the first: the equation the “⇔” starts from is false for every y, yet "
            "the y it ends with exists. The formula is right because it solves the least-squares problem."
        ),
        metric=(
            "random tasks (Gaussian, n = 7): 4 conflicting pairs (m₁ + m₂ > 7), 1 compatible (m₁ = 2, m₂ = "
            "3), 1 with A₁ of rank 2 (4 × 7, A₁x = b₁ infeasible); printed: relative residual ‖Ã₂y − "
            "b̃₂‖/‖b̃₂‖ of y = Ã₂⁺b̃₂ on the conflicting pairs, max (one counterexample refutes the “⇔”); "
            "corrected: the larger of ‖x* − x_nested‖/‖x_nested‖ (robokit.textbook.ik.prioritized against "
            "brute-force nested least squares) and y's excess residual over numpy.linalg.lstsq's, max over "
            "all six"
        ),
        check=_check_projector,
        threshold=0.05,
        tolerance=1e-09,
        kind="remark",
        hypothesis=(
            "the second task compatible with the first (b̃₂ in the range of Ã₂), with the last “⇔” read as "
            "“⇐” (one solution among Ã₂⁺b̃₂ + ker Ã₂); in general y = Ã₂⁺b̃₂ is the minimum-norm "
            "least-squares solution, and the final x* is right either way"
        ),
    ),
)
