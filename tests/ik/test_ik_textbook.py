"""The textbook layer of Chapter 4 (robokit.textbook.ik): q ⊕ v, the error f and its Jacobian, Newton–Raphson
IK, the tracking law and the task hierarchies, against Pinocchio, finite differences, closed forms (the planar
2R arm's analytic IK) and brute-force nested least squares; the fast and textbook layers called the same way
(robokit.ik.solve / solve_weighted / solve_strict); and every bad input raises a typed error."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot, every_joint_kind

import robokit
from robokit.errata import chapter4 as ch4
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    NotARotation,
    UnsupportedJoint,
)
from robokit.ik import hierarchy as fast_hierarchy
from robokit.textbook import ik
from robokit.textbook import kinematics as tbk

L1, L2 = 1.0, 0.8  # planar_2r's links [m]


def _robots() -> dict[str, tuple[robokit.Robot, str]]:
    return {
        "panda": (ch4._panda(), "panda_hand"),
        "ur5": (ch4._ur5(), "tool0"),
        "planar_2r": (cached_robot("planar_2r"), "ee"),
        "free_cube": (cached_robot("free_cube"), "cube"),
    }


def _placement(robot: robokit.Robot, q: np.ndarray, frame: str) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(frame)].copy()


def _random_q(robot: robokit.Robot, rng: np.random.Generator) -> np.ndarray:
    return robot.random_configuration(rng)


# -- q ⊕ v ---------------------------------------------------------------------------------------------------


def test_integrate_matches_pinocchio_for_every_joint_kind(rng: np.random.Generator) -> None:
    for jm in every_joint_kind():
        model = pin.Model()
        model.addJoint(0, jm, pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)), "j")
        robot = robokit.Robot(model)
        for _ in range(5):
            q = robot.random_configuration(rng)
            v = rng.normal(scale=2.0, size=model.nv)
            np.testing.assert_allclose(ik.integrate(robot, q, v), pin.integrate(model, q, v), atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "ur5", "free_cube"])
def test_integrate_matches_pinocchio_on_robots(name: str, rng: np.random.Generator) -> None:
    robot, _ = _robots()[name]
    for _ in range(5):
        q, v = _random_q(robot, rng), rng.normal(size=robot.nv)
        np.testing.assert_allclose(ik.integrate(robot, q, v), pin.integrate(robot.model, q, v), atol=1e-12)
        np.testing.assert_array_equal(ik.integrate(robot, q, np.zeros(robot.nv)), q)


def test_integrate_rejects_composites_with_quaternions() -> None:
    model = pin.Model()
    composite = pin.JointModelComposite()
    composite.addJoint(pin.JointModelSpherical())
    model.addJoint(0, composite, pin.SE3.Identity(), "c")
    robot = robokit.Robot(model)
    with pytest.raises(UnsupportedJoint, match="composite"):
        ik.integrate(robot, pin.neutral(model), np.zeros(3))


# -- §4.1 the error and its Jacobian -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["panda", "ur5", "free_cube"])
def test_residual_matches_pinocchio(name: str, rng: np.random.Generator) -> None:
    robot, frame = _robots()[name]
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(frame)
    for _ in range(5):
        q, target = _random_q(robot, rng), _placement(robot, _random_q(robot, rng), frame)
        X = target.inverse() * _placement(robot, q, frame)
        J_local = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
        f, J = ik.residual(robot, q, target, frame)
        np.testing.assert_allclose(f, pin.log6(X).vector, atol=1e-10)
        np.testing.assert_allclose(J, pin.Jlog6(X) @ J_local, atol=1e-9)
        f, J = ik.residual(robot, q, target.translation, fid)  # position: world error, LWA rows
        M = _placement(robot, q, frame)
        np.testing.assert_allclose(f, M.translation - target.translation, atol=1e-12)
        J_lwa = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J, J_lwa[:3], atol=1e-12)
        f, J = ik.residual(robot, q, target.rotation, frame)
        Rerr = target.rotation.T @ M.rotation
        np.testing.assert_allclose(f, pin.log3(Rerr), atol=1e-10)
        np.testing.assert_allclose(J, pin.Jlog3(Rerr) @ J_local[3:], atol=1e-9)


@pytest.mark.parametrize("name", ["panda", "free_cube"])
def test_residual_jacobian_is_the_derivative_along_q_plus_p(name: str, rng: np.random.Generator) -> None:
    """J = ∂f(q ⊕ p)/∂p at p = 0, by central differences, for the three kinds of target."""
    robot, frame = _robots()[name]
    h = 1e-6
    for _ in range(3):
        q, goal = _random_q(robot, rng), _placement(robot, _random_q(robot, rng), frame)
        for target in (goal, goal.translation, goal.rotation):
            _, J = ik.residual(robot, q, target, frame)
            fd = np.column_stack(
                [
                    (
                        ik.residual(robot, ik.integrate(robot, q, h * d), target, frame)[0]
                        - ik.residual(robot, ik.integrate(robot, q, -h * d), target, frame)[0]
                    )
                    / (2 * h)
                    for d in np.eye(robot.nv)
                ]
            )
            np.testing.assert_allclose(J, fd, atol=1e-7)


def test_the_printed_log_of_4_1_1_has_the_norm_of_the_error(rng: np.random.Generator) -> None:
    # (4.1.1) ‖log(⁰K_n(q)⁻¹ M*)‖ vs e = log(M*⁻¹ M): opposite vectors, one norm (§4.1 right as printed)
    # seeded placements (pin.SE3.Random is not); near a half-turn log₆ loses digits, hence rel 1e-9
    def placement() -> pin.SE3:
        return pin.SE3(pin.exp3(rng.uniform(-np.pi, np.pi) * _unit(rng)), rng.uniform(-1.0, 1.0, 3))

    for _ in range(20):
        M, Ms = placement(), placement()
        printed = pin.log6(M.inverse() * Ms).vector
        e = pin.log6(Ms.inverse() * M).vector
        np.testing.assert_allclose(printed, -e, atol=1e-10)
        assert np.linalg.norm(printed) == pytest.approx(np.linalg.norm(e), rel=1e-9)


def _unit(rng: np.random.Generator) -> np.ndarray:
    x = rng.normal(size=3)
    return x / np.linalg.norm(x)


def test_the_error_is_a_fixed_vector_of_jlog6(rng: np.random.Generator) -> None:
    """Jlog6(X) log X = log X (and Jlog3(R) log R = log R = Jlog3(R)ᵀ log R): why Jlog6 does not change a
    full-row-rank Gauss–Newton step; on SE(3) the transpose does not fix log X, so the gradient changes."""
    moved = 0.0
    for _ in range(20):
        X = pin.exp6(rng.normal(size=6) * rng.uniform(0.1, 1.0))
        e = pin.log6(X).vector
        np.testing.assert_allclose(pin.Jlog6(X) @ e, e, atol=1e-10)
        moved = max(moved, float(np.linalg.norm(pin.Jlog6(X).T @ e - e)))
        assert np.linalg.norm(pin.Jlog6(X) - np.eye(6)) > 0.05  # and yet Jlog6 is not the identity
        w = e[3:]
        R = pin.exp3(w)
        np.testing.assert_allclose(pin.Jlog3(R) @ w, w, atol=1e-10)
        np.testing.assert_allclose(pin.Jlog3(R).T @ w, w, atol=1e-10)
    assert moved > 0.01


# -- §4.1 Newton–Raphson -------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_newton_raphson_reaches_reachable_poses_quadratically(name: str, rng: np.random.Generator) -> None:
    robot, frame = _robots()[name]
    for _ in range(5):
        q_goal = _random_q(robot, rng)
        target = _placement(robot, q_goal, frame)
        result = ik.solve(robot, target, frame, q0=q_goal + rng.normal(scale=0.2, size=robot.nv))
        assert result.success and result.reason == "converged"
        assert result.errors.shape == (result.iterations + 1,) and result.errors[-1] <= 1e-10
        assert result.iterations < 15
        M = _placement(robot, result.q, frame)
        assert np.linalg.norm(pin.log6(target.inverse() * M).vector) < 1e-9  # checked by Pinocchio
        # quadratic convergence: e_{k+1} ≤ C e_k² over the last steps (C bounded, e_k < 0.1)
        e = result.errors
        tail = [(e[k + 1], e[k]) for k in range(len(e) - 1) if 1e-7 < e[k] < 0.1]
        assert tail and all(a <= 1e3 * b * b for a, b in tail)  # a linear rate fails this below 1e-3


def test_newton_raphson_position_and_rotation_targets(rng: np.random.Generator) -> None:
    robot, frame = _robots()["panda"]
    for _ in range(3):
        q_goal = _random_q(robot, rng)
        goal = _placement(robot, q_goal, frame)
        q0 = q_goal + rng.normal(scale=0.3, size=7)
        result = ik.solve(robot, goal.translation, frame, q0=q0)
        assert result.success
        np.testing.assert_allclose(
            _placement(robot, result.q, frame).translation, goal.translation, atol=1e-9
        )
        result = ik.solve(robot, goal.rotation, frame, q0=q0)
        assert result.success
        R = _placement(robot, result.q, frame).rotation
        assert np.linalg.norm(pin.log3(goal.rotation.T @ R)) < 1e-9


def _analytic_2r(x: float, z: float) -> list[np.ndarray]:
    """The two closed-form solutions of planar_2r for a tip at (x, 0, z): with (X, Y) = (x, −z) the arm is
    the usual planar 2R, cos q₂ = (X² + Y² − l₁² − l₂²)/(2 l₁ l₂), q₁ = atan2(Y, X) − atan2(l₂ sin q₂, l₁ + l₂
    cos q₂)."""
    X, Y = x, -z
    c2 = (X * X + Y * Y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    out = []
    for q2 in (math.acos(c2), -math.acos(c2)):
        q1 = math.atan2(Y, X) - math.atan2(L2 * math.sin(q2), L1 + L2 * math.cos(q2))
        out.append(np.array([q1, q2]))
    return out


def _wrap(q: np.ndarray) -> np.ndarray:
    return np.arctan2(np.sin(q), np.cos(q))


def test_planar_2r_matches_the_analytic_solution(rng: np.random.Generator) -> None:
    robot, frame = _robots()["planar_2r"]
    solved = 0
    for _ in range(20):
        r, theta = rng.uniform(0.3, 1.75), rng.uniform(-np.pi, np.pi)
        target = np.array([r * math.cos(theta), 0.0, -r * math.sin(theta)])
        result = ik.solve(robot, target, frame, q0=robot.random_configuration(rng))
        if not result.success:  # a far start may wander off: then it says so
            assert result.errors[-1] > 1e-10
            continue
        solved += 1
        distances = [np.linalg.norm(_wrap(result.q - s)) for s in _analytic_2r(target[0], target[2])]
        assert min(distances) < 1e-8
        for s in _analytic_2r(target[0], target[2]):  # the closed form itself reaches the target
            np.testing.assert_allclose(_placement(robot, s, frame).translation, target, atol=1e-12)
    assert solved >= 15


def test_stationary_starts_are_failures_not_convergence(rng: np.random.Generator) -> None:
    robot, frame = _robots()["planar_2r"]
    for folded, reach in ((False, 1.2), (False, 2.5), (True, 0.9)):
        theta = rng.uniform(-np.pi, np.pi)
        target = reach * np.array([math.cos(theta), 0.0, -math.sin(theta)])
        q0 = np.array([theta, math.pi if folded else 0.0])
        result = ik.solve(robot, target, frame, q0=q0)
        assert not result.success and result.reason == "stationary point" and result.iterations == 0
        assert result.errors[0] == pytest.approx(abs(reach - (L1 - L2 if folded else L1 + L2)), abs=1e-12)
        # the printed test ‖Jᵀf‖ ≤ ε* calls the same start converged
        f, J = ik.residual(robot, q0, target, frame)
        assert ch4.printed_converged(J, f, 1e-10) and np.linalg.norm(f) > 0.05


def test_unreachable_target_converges_to_the_closest_point_with_damping(rng: np.random.Generator) -> None:
    robot, frame = _robots()["planar_2r"]
    for _ in range(3):
        reach, theta = rng.uniform(2.0, 3.0), rng.uniform(-np.pi, np.pi)
        target = reach * np.array([math.cos(theta), 0.0, -math.sin(theta)])
        q0 = np.array([theta + 0.5, 0.7])
        plain = ik.solve(robot, target, frame, q0=q0, max_iterations=50)
        assert not plain.success  # J⁺ steps chatter near the boundary: never a false success
        result = ik.solve(robot, target, frame, q0=q0, damping=0.3, max_iterations=500)
        assert not result.success and result.reason == "stationary point"
        assert result.errors[-1] == pytest.approx(reach - (L1 + L2), abs=1e-6)  # stretched toward the target
        assert abs(_wrap(result.q)[1]) < 1e-3


def test_damped_step_is_the_levenberg_marquardt_step(rng: np.random.Generator) -> None:
    for m, n in ((6, 7), (6, 6), (3, 2)):
        J, f = rng.normal(size=(m, n)), rng.normal(size=m)
        mu = 0.3
        want = -np.linalg.solve(J.T @ J + mu * np.eye(n), J.T @ f)
        np.testing.assert_allclose(ik._step(J, f, mu), want, atol=1e-12)
        np.testing.assert_allclose(ik._step(J, f, 0.0), -np.linalg.pinv(J) @ f, atol=1e-12)


def test_a_smaller_step_still_converges_but_linearly(rng: np.random.Generator) -> None:
    robot, frame = _robots()["ur5"]
    q_goal = _random_q(robot, rng)
    target = _placement(robot, q_goal, frame)
    q0 = q_goal + rng.normal(scale=0.1, size=6)
    full = ik.solve(robot, target, frame, q0=q0)
    half = ik.solve(robot, target, frame, q0=q0, step=0.5, max_iterations=200)
    assert full.success and half.success and half.iterations > full.iterations
    ratios = half.errors[-6:-1] / half.errors[-7:-2]
    np.testing.assert_allclose(ratios, 0.5, atol=0.05)  # e_{k+1} ≈ (1 − α) e_k


def test_without_jlog6_the_iterates_are_the_same_for_full_row_rank(rng: np.random.Generator) -> None:
    """Candidate (e), rejected: Gauss–Newton with J_local in place of Jlog6·J_local takes the same steps."""
    for name in ("panda", "ur5"):
        robot, frame = _robots()[name]
        for _ in range(3):
            q_goal = _random_q(robot, rng)
            target = _placement(robot, q_goal, frame)
            q = q_goal + rng.normal(scale=0.5, size=robot.nv)
            for _ in range(4):
                f, J = ik.residual(robot, q, target, frame)
                J_local = tbk.frame_jacobian(robot, q, frame, "local")
                step, step_local = -np.linalg.pinv(J) @ f, -np.linalg.pinv(J_local) @ f
                np.testing.assert_allclose(step_local, step, atol=1e-9 * (1 + np.linalg.norm(step)))
                q = q + step
            # orientation targets: Jlog3ᵀ f = f too, so even the gradients agree
            f, J = ik.residual(robot, q, target.rotation, frame)
            J_ang = tbk.frame_jacobian(robot, q, frame, "local")[3:]
            np.testing.assert_allclose(J_ang.T @ f, J.T @ f, atol=1e-12)
    # where J p = −f has no exact solution (a 6-D pose on a 2-joint arm) the two steps differ
    robot, frame = _robots()["planar_2r"]
    q = np.array([0.3, 0.8])
    target = pin.SE3(pin.exp3(np.array([0.2, 0.1, 0.3])), np.array([0.5, 0.2, -0.4]))
    f, J = ik.residual(robot, q, target, frame)
    J_local = tbk.frame_jacobian(robot, q, frame, "local")
    assert np.linalg.norm(np.linalg.pinv(J) @ f - np.linalg.pinv(J_local) @ f) > 1e-3


# -- §4.2 tracking -------------------------------------------------------------------------------------------


def _well_conditioned(robot: robokit.Robot, frame: str, rng: np.random.Generator) -> np.ndarray:
    while True:
        q = _random_q(robot, rng)
        if np.linalg.svd(tbk.frame_jacobian(robot, q, frame, "local"))[1][-1] > 0.1:
            return q


def test_error_rate_matches_finite_differences(rng: np.random.Generator) -> None:
    robot, frame = _robots()["panda"]
    h = 1e-6
    for _ in range(5):
        q = _random_q(robot, rng)
        Ms = _placement(robot, q, frame) * pin.exp6(rng.normal(scale=0.3, size=6))
        qd, vs = rng.normal(size=7), rng.normal(size=6)

        def e(t: float, q=q, qd=qd, Ms=Ms, vs=vs) -> np.ndarray:
            return pin.log6((Ms * pin.exp6(t * vs)).inverse() * _placement(robot, q + t * qd, frame)).vector

        truth = (e(h) - e(-h)) / (2 * h)
        np.testing.assert_allclose(ik.error_rate(robot, q, qd, Ms, frame, velocity=vs), truth, atol=1e-7)
        # at e = 0 the printed ė = J q̇ − v* (local axes) is exact
        M = _placement(robot, q, frame)
        J = pin.computeFrameJacobian(
            robot.model, robot.model.createData(), q, robot.frame_id(frame), pin.LOCAL
        )
        np.testing.assert_allclose(
            ik.error_rate(robot, q, qd, M, frame, velocity=vs), ch4.printed_error_rate(J, qd, vs), atol=1e-10
        )


def test_printed_error_rate_errs_in_proportion_to_the_error(rng: np.random.Generator) -> None:
    robot, frame = _robots()["panda"]
    fid = robot.frame_id(frame)
    q = _random_q(robot, rng)
    J = pin.computeFrameJacobian(robot.model, robot.model.createData(), q, fid, pin.LOCAL)
    qd, vs, direction = rng.normal(size=7), rng.normal(size=6), rng.normal(size=6)
    direction /= np.linalg.norm(direction)
    gaps = []
    for size in (0.02, 0.04, 0.08):
        Ms = _placement(robot, q, frame) * pin.exp6(-size * direction)
        gaps.append(
            np.linalg.norm(
                ch4.printed_error_rate(J, qd, vs) - ik.error_rate(robot, q, qd, Ms, fid, velocity=vs)
            )
        )
    np.testing.assert_allclose(np.array(gaps[1:]) / gaps[:-1], 2.0, rtol=0.05)  # O(‖e‖)


def test_tracking_velocity_gives_the_exponential_profile(rng: np.random.Generator) -> None:
    robot, frame = _robots()["panda"]
    for moving in (False, True):
        q = _well_conditioned(robot, frame, rng)
        e0 = rng.normal(size=6)
        e0 *= 0.1 / np.linalg.norm(e0)
        Ms = _placement(robot, q, frame) * pin.exp6(-e0)
        vs = rng.normal(scale=0.2, size=6) if moving else np.zeros(6)
        lam = 3.0
        qd = ik.tracking_velocity(robot, q, Ms, frame, gain=lam, velocity=vs)
        np.testing.assert_allclose(ik.error_rate(robot, q, qd, Ms, frame, velocity=vs), -lam * e0, atol=1e-10)
        # the same q̇ as the Jlog6 form J_e q̇ = Jlog6 Ad(M⁻¹M*) v* − λe (both minimum norm, one solution set)
        X = Ms.inverse() * _placement(robot, q, frame)
        f, J_e = ik.residual(robot, q, Ms, frame)
        b = pin.Jlog6(X) @ X.inverse().action @ vs - lam * f
        np.testing.assert_allclose(np.linalg.pinv(J_e) @ b, qd, atol=1e-9)
        # the printed law: ė = +λe for a still target
        J = tbk.frame_jacobian(robot, q, frame, "local")
        qd_printed = ch4.printed_tracking_velocity(J, f, vs, lam)
        if not moving:
            np.testing.assert_allclose(
                ik.error_rate(robot, q, qd_printed, Ms, frame, velocity=vs), lam * e0, atol=1e-10
            )


def test_closed_loop_grows_with_the_printed_sign_and_decays_with_the_corrected(
    rng: np.random.Generator,
) -> None:
    robot, frame = _robots()["panda"]
    fid = robot.frame_id(frame)
    q0 = _well_conditioned(robot, frame, rng)
    e0 = rng.normal(size=6)
    e0 *= 0.05 / np.linalg.norm(e0)
    Ms = _placement(robot, q0, frame) * pin.exp6(-e0)
    lam, T = 2.0, 0.5

    def printed(q: np.ndarray, _t: float) -> np.ndarray:
        f, _ = ik.residual(robot, q, Ms, fid)
        return ch4.printed_tracking_velocity(tbk.frame_jacobian(robot, q, fid, "local"), f, np.zeros(6), lam)

    def corrected(q: np.ndarray, _t: float) -> np.ndarray:
        return ik.tracking_velocity(robot, q, Ms, fid, gain=lam, velocity=np.zeros(6))

    for law, rate in ((printed, lam), (corrected, -lam)):
        eT = ik.residual(robot, ch4._rk4(law, q0, T, 40), Ms, fid)[0]
        np.testing.assert_allclose(eT, math.exp(rate * T) * e0, rtol=1e-6, atol=1e-9)


# -- §4.3 hierarchies ----------------------------------------------------------------------------------------


def _kkt(A1: np.ndarray, b1: np.ndarray, A2: np.ndarray, b2: np.ndarray) -> np.ndarray:
    """min ‖A₂x − b₂‖² s.t. A₁x = b₁ by its KKT system (unique solution assumed)."""
    n, m1 = A1.shape[1], A1.shape[0]
    K = np.block([[2 * A2.T @ A2, A1.T], [A1, np.zeros((m1, m1))]])
    return np.linalg.solve(K, np.concatenate([2 * A2.T @ b2, b1]))[:n]


def test_prioritized_matches_kkt_and_nested_least_squares(rng: np.random.Generator) -> None:
    for m1, m2 in ((3, 6), (2, 6), (4, 4)):  # conflicting: the solution is unique
        levels = ch4._random_tasks(rng, m1, m2)
        (A1, b1), (A2, b2) = levels
        x = ik.prioritized(A1, b1, A2, b2)
        np.testing.assert_allclose(x, _kkt(A1, b1, A2, b2), atol=1e-10)
        np.testing.assert_allclose(x, ch4.nested_least_squares(levels), atol=1e-10)
        np.testing.assert_allclose(A1 @ x, b1, atol=1e-10)  # the first task is kept exactly
    # compatible and redundant: both tasks met, x the minimum-norm such point
    (A1, b1), (A2, b2) = ch4._random_tasks(rng, 2, 3)
    x = ik.prioritized(A1, b1, A2, b2)
    np.testing.assert_allclose(np.vstack([A1, A2]) @ x, np.concatenate([b1, b2]), atol=1e-10)
    np.testing.assert_allclose(x, np.linalg.pinv(np.vstack([A1, A2])) @ np.concatenate([b1, b2]), atol=1e-10)


def test_the_projector_in_front_of_the_second_pseudo_inverse_is_redundant(rng: np.random.Generator) -> None:
    (A1, _), (A2, _) = ch4._random_tasks(rng, 3, 5)
    P1 = np.eye(7) - np.linalg.pinv(A1) @ A1
    np.testing.assert_allclose(P1 @ P1, P1, atol=1e-12)
    np.testing.assert_allclose(P1, P1.T, atol=1e-12)
    np.testing.assert_allclose(A1 @ P1, 0, atol=1e-12)  # P₁ = P_ker(A₁)
    A2t_pinv = np.linalg.pinv(A2 @ P1)
    np.testing.assert_allclose(P1 @ A2t_pinv, A2t_pinv, atol=1e-12)


def test_solve_strict_is_the_nested_least_squares_solution(rng: np.random.Generator) -> None:
    for sizes in ((2, 2, 5), (3, 2, 2, 4), (1, 6)):
        levels = [(rng.normal(size=(m, 7)), rng.normal(size=m)) for m in sizes]
        x = ik.solve_strict(levels).qdot
        np.testing.assert_allclose(x, ch4.nested_least_squares(levels), atol=1e-9)
        if len(levels) == 2:
            np.testing.assert_allclose(x, ik.prioritized(*levels[0], *levels[1]), atol=1e-12)
    # three levels: the first two kept exactly (2 + 2 < 7), the third as well as their null space allows
    levels = [(rng.normal(size=(m, 7)), rng.normal(size=m)) for m in (2, 2, 6)]
    x = ik.solve_strict(levels).qdot
    for A, b in levels[:2]:
        np.testing.assert_allclose(A @ x, b, atol=1e-10)
    np.testing.assert_allclose(ik.solve_strict(levels[:1]).qdot, np.linalg.pinv(levels[0][0]) @ levels[0][1])
    # an infeasible first level (rank 2, 4 rows) is met in least squares, not exactly
    levels = ch4._random_tasks(rng, 4, 4, rank1=2)
    x = ik.solve_strict(levels).qdot
    np.testing.assert_allclose(x, ch4.nested_least_squares(levels), atol=1e-9)
    A1, b1 = levels[0]
    assert np.linalg.norm(A1 @ x - b1) > 1e-3
    np.testing.assert_allclose(A1.T @ (A1 @ x - b1), 0, atol=1e-9)  # normal equations of level 1


def test_weighted_tends_to_the_strict_solution(rng: np.random.Generator) -> None:
    levels = ch4._random_tasks(rng, 3, 6)
    strict = ch4.nested_least_squares(levels)
    gaps = [
        np.linalg.norm(ik.solve_weighted(levels, (ratio, 1.0)).qdot - strict) for ratio in (1e2, 1e4, 1e6)
    ]
    np.testing.assert_allclose(np.array(gaps[1:]) / gaps[:-1], 1e-2, rtol=0.05)  # O(α₂/α₁)
    assert (
        np.linalg.norm(ik.solve_weighted(levels, (1e15, 1.0)).qdot - strict)
        < 1e-12 * np.linalg.norm(strict) * 1e3
    )
    # equal weights: the plain stacked least-squares solution; the weights only scale the rows
    A = np.vstack([a for a, _ in levels])
    b = np.concatenate([v for _, v in levels])
    np.testing.assert_allclose(
        ik.solve_weighted(levels, (1.0, 1.0)).qdot, np.linalg.lstsq(A, b, rcond=None)[0]
    )
    np.testing.assert_allclose(
        ik.solve_weighted(levels, (3.0, 3.0)).qdot, ik.solve_weighted(levels, (1.0, 1.0)).qdot, atol=1e-12
    )


# -- the fast and textbook layers, called the same way ---------------------------------------------------


def _field_names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def test_results_have_the_field_names_of_the_fast_layer() -> None:
    fast = _field_names(robokit.ik.IKResult)
    assert _field_names(ik.IKResult)[: len(fast)] == fast and _field_names(ik.IKResult)[len(fast) :] == [
        "errors"
    ]
    assert _field_names(ik.HierarchyResult) == _field_names(robokit.ik.HierarchyResult)
    assert ik.TARGET_KINDS == robokit.ik.solver.TARGET_KINDS


_SOLVERS = pytest.mark.parametrize("impl", [robokit.ik.solve, ik.solve], ids=["fast", "textbook"])


@_SOLVERS
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_both_layers_reach_reachable_targets_with_the_same_call(
    impl: Callable[..., Any], name: str, rng: np.random.Generator
) -> None:
    robot, frame = _robots()[name]
    for _ in range(3):
        q_goal = _random_q(robot, rng)
        goal = _placement(robot, q_goal, frame)
        q0 = q_goal + rng.normal(scale=0.1, size=robot.nv)
        for target, kind in ((goal, "pose"), (goal.translation, "position"), (goal.rotation, "orientation")):
            result = impl(robot, target, frame, q0=q0)
            assert result.success and result.reason == "converged" and result.kind == kind
            M = _placement(robot, result.q, frame)  # checked by Pinocchio
            if kind != "orientation":  # robokit.ik's default tolerances: 1e-4 m, 1e-3 rad
                assert result.position_error <= 1e-4
                assert np.linalg.norm(M.translation - goal.translation) == pytest.approx(
                    result.position_error
                )
            else:
                assert math.isnan(result.position_error)
            if kind != "position":
                assert result.rotation_error <= 1e-3
                angle = np.linalg.norm(pin.log3(goal.rotation.T @ M.rotation))
                assert angle == pytest.approx(result.rotation_error, abs=1e-12)
            else:
                assert math.isnan(result.rotation_error)
            assert result.restarts == 0 and result.iterations >= 1 and result.time_s >= 0.0


def test_textbook_solve_reports_its_errors_and_starts_from_q0(rng: np.random.Generator) -> None:
    robot, frame = _robots()["ur5"]
    goal = _placement(robot, _random_q(robot, rng), frame)
    result = ik.solve(robot, goal, frame, q0=robot.q0, max_iterations=3)
    assert result.backend == "textbook" and result.reason in ik.REASONS
    np.testing.assert_array_equal(
        ik.solve(robot, goal, frame, max_iterations=3).q, result.q
    )  # q0=None: robot.q0
    here = ik.solve(robot, _placement(robot, robot.q0, frame), frame)
    assert (
        here.success and here.iterations == 0 and here.position_error < 1e-12 and here.rotation_error < 1e-12
    )
    with pytest.raises(dataclasses.FrozenInstanceError):
        here.success = False  # type: ignore[misc]


def test_frame_first_calls_say_that_the_target_comes_first() -> None:
    robot, frame = _robots()["panda"]
    goal = _placement(robot, robot.q0, frame)
    with pytest.raises(InvalidArgument, match="target comes before the frame"):
        ik.solve(robot, frame, goal)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="target comes before the frame"):
        ik.residual(robot, robot.q0, robot.frame_id(frame), goal)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="target comes before the frame"):
        ik.tracking_velocity(robot, robot.q0, frame, goal, gain=1.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        ik.tracking_velocity(robot, robot.q0, goal, frame, 1.0)  # type: ignore[misc]  # gain is keyword-only


def test_a_still_target_is_velocity_none(rng: np.random.Generator) -> None:
    robot, frame = _robots()["panda"]
    q = _random_q(robot, rng)
    Ms = _placement(robot, q, frame) * pin.exp6(rng.normal(scale=0.05, size=6))
    np.testing.assert_array_equal(
        ik.tracking_velocity(robot, q, Ms, frame, gain=2.0),
        ik.tracking_velocity(robot, q, Ms, frame, gain=2.0, velocity=np.zeros(6)),
    )
    qd = rng.normal(size=7)
    np.testing.assert_array_equal(
        ik.error_rate(robot, q, qd, Ms, frame), ik.error_rate(robot, q, qd, Ms, frame, velocity=np.zeros(6))
    )


_WEIGHTED = pytest.mark.parametrize(
    "impl", [fast_hierarchy.solve_weighted, ik.solve_weighted], ids=["fast", "textbook"]
)
_STRICT = pytest.mark.parametrize(
    "impl", [fast_hierarchy.solve_strict, ik.solve_strict], ids=["fast", "textbook"]
)


@_WEIGHTED
def test_both_layers_solve_the_weighted_sum_with_the_same_call(
    impl: Callable[..., Any], rng: np.random.Generator
) -> None:
    levels = ch4._random_tasks(rng, 3, 6)  # 9 rows, 7 columns: full column rank, a unique minimiser
    for weights in ((1.0, 1.0), (100.0, 1.0), (1.0, 0.01)):
        out = impl(levels, weights)
        A = np.vstack([math.sqrt(w) * a for w, (a, _) in zip(weights, levels, strict=True)])
        b = np.concatenate([math.sqrt(w) * v for w, (_, v) in zip(weights, levels, strict=True)])
        x = np.linalg.lstsq(A, b, rcond=None)[0]
        np.testing.assert_allclose(out.qdot, x, atol=1e-5)  # the fast layer adds 1e-9‖x‖²
        np.testing.assert_allclose(out.residuals, [np.linalg.norm(a @ out.qdot - v) for a, v in levels])
        assert out.success and out.reason == "" and out.method == "weighted"
        assert out.ranks == (3, 6) and out.statuses == ("solved", "solved")
        H = sum(w * a.T @ a for w, (a, _) in zip(weights, levels, strict=True))
        assert out.condition == pytest.approx(np.linalg.cond(H), rel=1e-6)


@_STRICT
def test_both_layers_solve_the_strict_hierarchy_with_the_same_call(
    impl: Callable[..., Any], rng: np.random.Generator
) -> None:
    levels = [(rng.normal(size=(m, 7)), rng.normal(size=m)) for m in (2, 3, 4)]
    out = impl(levels)
    np.testing.assert_allclose(out.qdot, ch4.nested_least_squares(levels), atol=1e-9)
    assert out.ranks == (2, 3, 2) and out.statuses == ("solved",) * 3 and out.method == "strict"
    assert out.success and out.reason == "" and math.isfinite(out.condition) and out.condition >= 1.0
    np.testing.assert_allclose(out.residuals[:2], 0.0, atol=1e-10)
    # an empty level, and a level below one that uses up every degree of freedom
    full = (rng.normal(size=(7, 7)), rng.normal(size=7))
    out = impl([(np.zeros((0, 7)), np.zeros(0)), full, levels[0]])
    assert out.statuses == ("empty", "solved", "no_freedom") and out.ranks == (0, 7, 0)
    np.testing.assert_allclose(out.qdot, np.linalg.solve(*full), atol=1e-9)


def test_solve_strict_rank_tolerance() -> None:
    A = np.diag([1.0, 1e-9, 0.0])
    assert ik.solve_strict([(A, np.ones(3))]).ranks == (2,)
    assert ik.solve_strict([(A, np.ones(3))], rank_tolerance=1e-6).ranks == (1,)
    for bad in (0.0, 1.0, -1e-3):
        with pytest.raises(InvalidArgument, match="rank_tolerance"):
            ik.solve_strict([(A, np.ones(3))], rank_tolerance=bad)


# -- bad inputs ----------------------------------------------------------------------------------------------


def test_bad_inputs_raise_typed_errors() -> None:
    robot, frame = _robots()["panda"]
    q = robot.q0.copy()
    goal = _placement(robot, q, frame)
    with pytest.raises(FrameNotFound):
        ik.solve(robot, goal, "no_such_frame", q0=q)
    with pytest.raises(DimensionError, match="target"):
        ik.solve(robot, np.zeros(2), frame, q0=q)
    with pytest.raises(NotARotation):
        ik.solve(robot, 2 * np.eye(3), frame, q0=q)
    bad = goal.homogeneous.copy()
    bad[3, 0] = 1.0
    with pytest.raises(InvalidConfiguration):
        ik.solve(robot, bad, frame, q0=q)
    with pytest.raises(NonFiniteInput):
        ik.solve(robot, np.array([0.1, np.nan, 0.2]), frame, q0=q)
    with pytest.raises(DimensionError):
        ik.solve(robot, goal, frame, q0=np.zeros(6))
    with pytest.raises(NonFiniteInput):
        ik.solve(robot, goal, frame, q0=np.full(7, np.inf))
    with pytest.raises(InvalidArgument, match="robot"):
        ik.solve(robot.model, goal, frame, q0=q)
    for option in ({"step": 0.0}, {"step": 1.5}, {"tolerance": -1.0}, {"stationary_tolerance": 0.0}):
        with pytest.raises(InvalidArgument):
            ik.solve(robot, goal, frame, q0=q, **option)
    for option in ({"max_iterations": -1}, {"max_iterations": 2.5}, {"damping": -0.1}):
        with pytest.raises(InvalidArgument):
            ik.solve(robot, goal, frame, q0=q, **option)
    with pytest.raises(NonFiniteInput):
        ik.solve(robot, goal, frame, q0=q, step=math.nan)
    with pytest.raises(FrameNotFound):
        ik.residual(robot, q, goal, "nope")
    with pytest.raises(DimensionError):
        ik.integrate(robot, q, np.zeros(6))
    for gain in (0.0, -1.0):
        with pytest.raises(InvalidArgument, match="gain"):
            ik.tracking_velocity(robot, q, goal, frame, gain=gain, velocity=np.zeros(6))
    with pytest.raises(DimensionError, match="velocity"):
        ik.tracking_velocity(robot, q, goal, frame, gain=1.0, velocity=np.zeros(3))
    with pytest.raises(NotARotation):
        ik.tracking_velocity(robot, q, np.diag([2.0, 1.0, 1.0, 1.0]), frame, gain=1.0, velocity=np.zeros(6))
    with pytest.raises(DimensionError):
        ik.error_rate(robot, q, np.zeros(3), goal, frame, velocity=np.zeros(6))


def test_bad_tasks_raise_typed_errors(rng: np.random.Generator) -> None:
    A1, b1, A2, b2 = rng.normal(size=(3, 7)), rng.normal(size=3), rng.normal(size=(4, 7)), rng.normal(size=4)
    with pytest.raises(DimensionError):
        ik.prioritized(A1, b1, rng.normal(size=(4, 6)), b2)  # columns differ
    with pytest.raises(DimensionError):
        ik.prioritized(A1, b2, A2, b2)  # b₁ of the wrong size
    with pytest.raises(DimensionError):
        ik.prioritized(np.zeros(7), b1, A2, b2)  # A₁ not a matrix
    with pytest.raises(NonFiniteInput):
        ik.prioritized(np.full((3, 7), np.nan), b1, A2, b2)
    with pytest.raises(InvalidArgument):
        ik.prioritized(np.full((3, 7), "a"), b1, A2, b2)
    with pytest.raises(InvalidArgument):
        ik.solve_strict([])
    with pytest.raises(InvalidArgument):
        ik.solve_strict([(A1, b1, b1)])
    with pytest.raises(InvalidArgument):
        ik.solve_strict("levels")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="weights"):
        ik.solve_weighted([(A1, b1), (A2, b2)], (1.0,))
    with pytest.raises(InvalidArgument):
        ik.solve_weighted([(A1, b1), (A2, b2)], (1.0, 0.0))
    with pytest.raises(NonFiniteInput):
        ik.solve_weighted([(A1, b1), (A2, b2)], (1.0, math.inf))
