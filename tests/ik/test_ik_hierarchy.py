"""§4.3 redundancy: weighted (§4.3.1), strict by null-space projection (§4.3.2) with any number of levels, the
hierarchical QP with bounds; against the notes' projector formula, the recursive textbook projector, brute-force
nested least squares (KKT by scipy) and SLSQP; the measured demonstration of §4.3.1; bad inputs."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
import scipy.optimize
from conftest import cached_robot

import robokit
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput, RobokitError
from robokit.ik.hierarchy import (
    hierarchical_qp,
    solve_hqp,
    solve_strict,
    solve_weighted,
    stack,
    step,
    strict,
    velocity_bounds,
    weighted,
)
from robokit.ik.limits import limited_coordinates
from robokit.ik.priority import PANDA_FINGERS, PriorityDemonstration, default_posture, priority_demonstration
from robokit.ik.tasks import JointLimitTask, PositionTask, PostureTask
from robokit.kinematics import frame_placement

Terms = list[tuple[np.ndarray, np.ndarray]]


def panda() -> robokit.Robot:
    return cached_robot("panda", PANDA_FINGERS)


def random_levels(rng: np.random.Generator, n: int, rows: Sequence[int]) -> Terms:
    return [(rng.normal(size=(m, n)), rng.normal(size=m)) for m in rows]


# -- reference solutions written here ----------------------------------------------------------------------


def pinv(A: np.ndarray, scale: float | None = None) -> np.ndarray:
    """Moore-Penrose pseudo-inverse dropping σ ≤ 1e-10 · ``scale`` (default σ_max(A)).

    The recursion needs an absolute ``scale`` (that of the un-projected Aₖ): once the null space is used
    up, AₖPₖ₋₁ is rounding noise whose own σ_max is ~1e-16, and a cutoff relative to it inverts the noise."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    cutoff = 1e-10 * (s[0] if scale is None and s.size else scale or 0.0)
    keep = s > cutoff
    return Vt[keep].T @ ((U[:, keep]) / s[keep]).T


def notes_two_levels(A1: np.ndarray, b1: np.ndarray, A2: np.ndarray, b2: np.ndarray) -> np.ndarray:
    """§4.3.2 as printed: x* = A₁⁺b₁ + (I − A₁⁺A₁) Ã₂⁺ b̃₂, Ã₂ = A₂(I − A₁⁺A₁), b̃₂ = b₂ − A₂A₁⁺b₁."""
    P1 = np.eye(A1.shape[1]) - pinv(A1) @ A1
    A2t, b2t = A2 @ P1, b2 - A2 @ pinv(A1) @ b1
    return pinv(A1) @ b1 + P1 @ pinv(A2t) @ b2t


def textbook_recursive(levels: Terms) -> np.ndarray:
    """xₖ = xₖ₋₁ + (AₖPₖ₋₁)⁺(bₖ − Aₖxₖ₋₁), Pₖ = Pₖ₋₁ − (AₖPₖ₋₁)⁺AₖPₖ₋₁ (Siciliano & Slotine), with explicit P."""
    n = levels[0][0].shape[1]
    x, P = np.zeros(n), np.eye(n)
    for A, b in levels:
        AP_pinv = pinv(A @ P, scale=np.linalg.norm(A, 2))
        x = x + AP_pinv @ (b - A @ x)
        P = P - AP_pinv @ A @ P
    return x


def brute_force_lexicographic(levels: Terms) -> tuple[np.ndarray, list[float]]:
    """Nested least squares by KKT systems (scipy lstsq): level k minimises ‖Aₖx − bₖ‖² subject to
    Aⱼx = Aⱼxₖ₋₁ (j < k); the least-norm point closes. Returns x and each level's optimal residual."""
    n = levels[0][0].shape[1]
    x = np.zeros(n)
    E = np.zeros((0, n))
    optimal = []
    for A, b in levels:
        m = E.shape[0]
        K = np.block([[A.T @ A, E.T], [E, np.zeros((m, m))]])
        rhs = np.concatenate([A.T @ b, E @ x])
        x = scipy.linalg.lstsq(K, rhs)[0][:n]
        optimal.append(float(np.linalg.norm(A @ x - b)))
        E = np.vstack([E, A])
    m = E.shape[0]
    K = np.block([[np.eye(n), E.T], [E, np.zeros((m, m))]])
    x = scipy.linalg.lstsq(K, np.concatenate([np.zeros(n), E @ x]))[0][:n]
    return x, optimal


def brute_force_box_level(
    A: np.ndarray, b: np.ndarray, E: np.ndarray, c: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> float:
    """min ‖Ax − b‖ s.t. Ex = c, lower ≤ x ≤ upper, by enumerating the active sets (each bounded coordinate
    free, at its lower or at its upper bound): an equality-constrained least squares (KKT, scipy lstsq) each;
    the smallest residual among the feasible candidates is the optimum (the optimum has some active set)."""
    n = A.shape[1]
    choices = [(0, 1, 2) if np.isfinite(lower[i]) else (0,) for i in range(n)]
    best = np.inf
    for code in itertools.product(*choices):
        fixed = [i for i in range(n) if code[i]]
        S = np.eye(n)[fixed]
        values = np.array([lower[i] if code[i] == 1 else upper[i] for i in fixed])
        C = np.vstack([E, S])
        m = C.shape[0]
        K = np.block([[A.T @ A, C.T], [C, np.zeros((m, m))]])
        x = scipy.linalg.lstsq(K, np.concatenate([A.T @ b, c, values]))[0][:n]
        feasible = np.all(x >= lower - 1e-9) and np.all(x <= upper + 1e-9)
        if feasible and np.allclose(C @ x, np.concatenate([c, values]), atol=1e-9):
            best = min(best, float(np.linalg.norm(A @ x - b)))
    return best


# -- strict ------------------------------------------------------------------------------------------------


def test_strict_two_levels_is_the_notes_formula(rng) -> None:
    for rows in [(3, 4), (3, 3), (6, 7)]:
        (A1, b1), (A2, b2) = levels = random_levels(rng, 7, rows)
        res = solve_strict(levels)
        np.testing.assert_allclose(res.qdot, notes_two_levels(A1, b1, A2, b2), atol=1e-10)
        assert res.residuals[0] < 1e-12  # level 1 is feasible (3 or 6 independent rows on 7 DoF)
        assert res.ranks == (rows[0], min(rows[1], 7 - rows[0])) and res.success


@pytest.mark.parametrize("rows", [(2, 2, 2), (3, 2, 4), (2, 6, 3), (5, 1, 1, 1, 1)])
def test_strict_any_number_of_levels_against_textbook_and_brute_force(rows: tuple[int, ...], rng) -> None:
    levels = random_levels(rng, 7, rows)
    res = solve_strict(levels)
    np.testing.assert_allclose(res.qdot, textbook_recursive(levels), atol=1e-9)
    x_bf, optimal = brute_force_lexicographic(levels)
    np.testing.assert_allclose(res.qdot, x_bf, atol=1e-8)
    np.testing.assert_allclose(res.residuals, optimal, atol=1e-9)
    assert res.residuals[0] < 1e-12
    assert sum(res.ranks) == min(7, sum(rows))


def test_lower_levels_are_optimal_in_the_null_space(rng) -> None:
    levels = random_levels(rng, 7, (3, 3, 4))
    x = solve_strict(levels).qdot
    (A1, b1), (A2, b2), (A3, b3) = levels
    N1 = scipy.linalg.null_space(A1)
    N12 = scipy.linalg.null_space(np.vstack([A1, A2]))
    for _ in range(20):  # no motion that keeps the levels above can lower a level's residual
        y = N1 @ rng.normal(size=N1.shape[1])
        assert np.linalg.norm(A1 @ (x + y) - b1) < 1e-10
        assert np.linalg.norm(A2 @ (x + y) - b2) >= np.linalg.norm(A2 @ x - b2) - 1e-12
        z = N12 @ rng.normal(size=N12.shape[1])
        assert np.linalg.norm(A3 @ (x + z) - b3) >= np.linalg.norm(A3 @ x - b3) - 1e-12


def test_strict_is_rank_aware() -> None:
    """A repeated row, a level wholly in conflict with the one above, a level with no freedom left."""
    A1 = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]])  # rank 2, consistent
    b1 = np.array([1.0, 1.0, 2.0])
    A2 = np.array([[1.0, 1.0, 0, 0]])  # inside the row space of level 1: in conflict, gets nothing
    b2 = np.array([10.0])
    A3 = np.eye(4)[2:]  # the two free directions
    b3 = np.array([3.0, 4.0])
    A4 = np.ones((1, 4))
    b4 = np.array([100.0])
    res = solve_strict([(A1, b1), (A2, b2), (A3, b3), (A4, b4)])
    np.testing.assert_allclose(res.qdot, [1.0, 2.0, 3.0, 4.0], atol=1e-12)
    assert res.ranks == (2, 0, 2, 0)
    assert res.statuses == ("solved", "solved", "solved", "no_freedom")
    np.testing.assert_allclose(res.residuals, [0.0, 7.0, 0.0, 90.0], atol=1e-12)


def test_strict_with_the_robot_matches_the_formula_on_the_stacked_terms(rng) -> None:
    robot = panda()
    q = robot.random_configuration(rng)
    p_star = frame_placement(robot, q, "panda_hand").translation + np.array([0.05, -0.02, 0.03])
    levels = [
        PositionTask(p_star, "panda_hand", gain=5.0),
        [PostureTask(robot.q0), JointLimitTask(margin=0.3)],
    ]
    terms = [stack(robot, q, level) for level in levels]
    assert terms[1].A.shape == (14, 7)
    res = strict(robot, q, levels)
    np.testing.assert_allclose(res.qdot, notes_two_levels(*terms[0], *terms[1]), atol=1e-10)
    assert res.residuals[0] < 1e-12 and res.ranks == (3, 4)


def test_damping_bounds_the_velocity_near_a_singularity() -> None:
    A1 = np.array([[1.0, 0.0, 0.0], [1.0, 1e-9, 0.0]])  # nearly rank 1: the exact solution is huge
    b1 = np.array([0.0, 1.0])
    exact = solve_strict([(A1, b1)], rank_tolerance=1e-12)
    assert np.linalg.norm(exact.qdot) > 1e8 and exact.condition > 1e9
    lam = 0.1
    damped = solve_strict([(A1, b1)], damping=lam)
    assert np.linalg.norm(damped.qdot) <= np.linalg.norm(b1) / (2 * lam)  # ‖σ/(σ²+λ²)‖ ≤ 1/(2λ)
    # the default tolerance drops the 1e-9 direction: least squares on the rank-1 part
    truncated = solve_strict([(A1, b1)])
    np.testing.assert_allclose(truncated.qdot, [0.5, 0.0, 0.0], atol=1e-9)
    assert truncated.ranks == (1,)
    # damped least squares solves min ‖A x − b‖² + λ²‖x‖²
    np.testing.assert_allclose(
        damped.qdot, np.linalg.solve(A1.T @ A1 + lam**2 * np.eye(3), A1.T @ b1), atol=1e-12
    )


# -- weighted ----------------------------------------------------------------------------------------------


def test_weighted_is_the_weighted_least_squares(rng) -> None:
    (A1, b1), (A2, b2) = levels = random_levels(rng, 7, (3, 7))
    res = solve_weighted(levels, [4.0, 0.5], regularization=1e-3)
    H = 4.0 * A1.T @ A1 + 0.5 * A2.T @ A2 + 1e-3 * np.eye(7)
    x = np.linalg.solve(H, 4.0 * A1.T @ b1 + 0.5 * A2.T @ b2)
    np.testing.assert_allclose(res.qdot, x, atol=1e-10)
    np.testing.assert_allclose(
        solve_weighted(levels, [4.0, 0.5], regularization=1e-3, method="normal").qdot, x
    )
    assert res.condition == pytest.approx(np.linalg.cond(H))
    assert res.residuals[0] > 1e-3  # not prioritised: task 1 is not met


def test_weighted_tends_to_strict_as_the_ratio_grows(rng) -> None:
    levels = random_levels(rng, 7, (3, 7))
    x_strict = solve_strict(levels).qdot
    ratios = 10.0 ** np.arange(0, 9, 2)
    deviation = np.array(
        [np.linalg.norm(solve_weighted(levels, [r, 1.0], regularization=0.0).qdot - x_strict) for r in ratios]
    )
    assert np.all(np.diff(deviation) < 0)
    np.testing.assert_allclose(deviation[2:] * ratios[2:], deviation[2] * ratios[2], rtol=0.05)  # O(α₂/α₁)
    assert deviation[-1] < 1e-6 * np.linalg.norm(x_strict)


def test_normal_equations_lose_the_digits_that_the_ratio_costs(rng) -> None:
    """cond(H) ∝ α₁/α₂; Cholesky on H loses about log₁₀ cond(H) digits, SVD least squares does not."""
    levels = random_levels(rng, 7, (3, 7))
    x_strict = solve_strict(levels).qdot
    r = 1e14
    lstsq = solve_weighted(levels, [r, 1.0], regularization=0.0)
    normal = solve_weighted(levels, [r, 1.0], regularization=0.0, method="normal")
    assert lstsq.condition > 1e13
    assert np.linalg.norm(lstsq.qdot - x_strict) < 1e-9
    assert np.linalg.norm(normal.qdot - x_strict) > 100 * np.linalg.norm(lstsq.qdot - x_strict)


def test_weighted_with_the_robot(rng) -> None:
    robot = panda()
    q = robot.random_configuration(rng)
    tasks = [PositionTask(np.array([0.4, 0.1, 0.5]), "panda_hand"), PostureTask(robot.q0)]
    res = weighted(robot, q, tasks, [10.0, 1.0])
    terms = [t.compute(robot, q) for t in tasks]
    np.testing.assert_allclose(res.qdot, solve_weighted(terms, [10.0, 1.0]).qdot)
    assert res.residuals.shape == (2,) and res.method == "weighted"


# -- hierarchical QP ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("rows", [(3, 4), (3, 2, 4), (2, 6, 3), (5, 1, 1, 1, 1)])
@pytest.mark.parametrize("damping", [0.0, 0.3])
def test_hqp_without_inequalities_equals_strict(rows: tuple[int, ...], damping: float, rng) -> None:
    levels = random_levels(rng, 7, rows)
    hqp = solve_hqp(levels, damping=damping)
    ref = solve_strict(levels, damping=damping)
    assert hqp.success and hqp.method == "hqp"
    np.testing.assert_allclose(hqp.qdot, ref.qdot, atol=1e-7)
    np.testing.assert_allclose(hqp.residuals, ref.residuals, atol=1e-7)
    assert hqp.ranks == ref.ranks


@pytest.mark.parametrize("box", ["every coordinate cut", "three coordinates cut"])
def test_hqp_respects_bounds_and_is_lexicographically_optimal(box: str, rng) -> None:
    levels = random_levels(rng, 7, (3, 3, 7))
    free = solve_strict(levels).qdot
    if box == "every coordinate cut":  # level 1's optimum is then often a vertex: no freedom below
        lower, upper = -0.3 * np.abs(free), 0.3 * np.abs(free)
    else:  # ≤ 3 bounds + 3 rows: level 2 keeps some freedom
        lower, upper = np.full(7, -np.inf), np.full(7, np.inf)
        for i in np.argsort(-np.abs(free))[:3]:
            lower[i], upper[i] = sorted([0.5 * free[i], -10 * free[i]])  # free[i] is outside
    res = solve_hqp(levels, lower=lower, upper=upper)
    x = res.qdot
    assert res.success and res.statuses[0] == "solved"
    assert set(res.statuses) <= {"solved", "no_freedom"}
    if box == "three coordinates cut":
        assert res.statuses[1] == "solved"
    assert np.all(x >= lower) and np.all(x <= upper)
    # level 1: the bounded least squares optimum of scipy's own solver
    (A1, b1) = levels[0]
    best1 = scipy.optimize.lsq_linear(A1, b1, bounds=(lower, upper), tol=1e-12).cost
    assert 0.5 * res.residuals[0] ** 2 == pytest.approx(best1, abs=1e-8)
    # every level: the brute-force optimum under the levels above (kept at their values) and the bounds
    E = np.zeros((0, 7))
    for k, (A, b) in enumerate(levels):
        assert res.residuals[k] == pytest.approx(
            brute_force_box_level(A, b, E, E @ x, lower, upper), abs=1e-7
        )
        E = np.vstack([E, A])
    active = (np.abs(x - lower) < 1e-8) | (np.abs(x - upper) < 1e-8)
    assert active.any() and np.linalg.norm(x - free) > 1e-3  # the bounds do change the solution


def test_hqp_with_the_robot_keeps_the_joint_and_velocity_limits(rng) -> None:
    robot = panda()
    _, _, lo, hi = limited_coordinates(robot)
    q = 0.5 * (lo + hi)
    q[3] = hi[3] - 0.01  # joint 4 one centiradian below its upper limit
    dt = 0.05
    p_star = frame_placement(robot, q, "panda_hand").translation
    q_star = q.copy()
    q_star[3] = hi[3] + 1.0  # the posture pulls joint 4 through its limit
    levels = [PositionTask(p_star, "panda_hand", gain=5.0), PostureTask(q_star, gain=2.0)]
    free = strict(robot, q, levels)
    assert pin.integrate(robot.model, q, dt * free.qdot)[3] > hi[3] + 0.01  # strict crosses the limit
    vmax = 0.5
    res = hierarchical_qp(robot, q, levels, dt=dt, velocity_limit=vmax)
    q_next = step(robot, q, res.qdot, dt=dt)
    assert res.success
    assert np.all(q_next <= hi + 1e-9) and np.all(q_next >= lo - 1e-9)
    assert np.all(np.abs(res.qdot) <= vmax + 1e-9)
    assert res.residuals[0] < 1e-7  # the hand task is still met exactly
    np.testing.assert_allclose(  # and without bounds the QP is the strict solution
        hierarchical_qp(robot, q, levels, dt=dt, position_limits=False).qdot, free.qdot, atol=1e-7
    )


def test_hqp_equals_strict_on_the_robot_with_a_joint_limit_level(rng) -> None:
    robot = panda()
    _, _, lo, hi = limited_coordinates(robot)
    for inside in (True, False):
        q = np.clip(robot.random_configuration(rng), lo + 0.25, hi - 0.25)  # clear of the 0.2 margins
        if not inside:
            q[1] = lo[1] + 0.05  # joint 2 inside the margin: the top level acts on it
        p_star = frame_placement(robot, q, "panda_hand").translation + np.array([0.05, 0.0, -0.05])
        levels = [
            JointLimitTask(margin=0.2, gain=2.0),
            PositionTask(p_star, "panda_hand"),
            PostureTask(robot.q0),
        ]
        ref = strict(robot, q, levels)
        res = hierarchical_qp(robot, q, levels, dt=0.01, position_limits=False)
        np.testing.assert_allclose(res.qdot, ref.qdot, atol=1e-7)
        assert res.ranks == ref.ranks and res.ranks[0] == (0 if inside else 1)
        assert res.residuals[0] < 1e-9 and res.residuals[1] < 1e-7


def test_velocity_bounds() -> None:
    robot = panda()
    _, _, lo, hi = limited_coordinates(robot)
    q = 0.5 * (lo + hi)
    dt = 0.1
    lower, upper = velocity_bounds(robot, q, dt)
    np.testing.assert_allclose(lower, (lo - q) / dt)
    np.testing.assert_allclose(upper, (hi - q) / dt)
    lower, upper = velocity_bounds(robot, q, dt, velocity_limit="model")
    vmax = robot.model.velocityLimit
    np.testing.assert_allclose(upper, np.minimum((hi - q) / dt, vmax))
    lower, upper = velocity_bounds(robot, q, dt, velocity_limit=1.0, position_limits=False)
    np.testing.assert_array_equal(lower, -np.ones(7))
    q_out = q.copy()
    q_out[0] = lo[0] - 1.0  # far below the limit: the box is not empty, it moves back at full speed
    lower, upper = velocity_bounds(robot, q_out, dt, velocity_limit=2.0)
    assert lower[0] == upper[0] == 2.0
    lower, upper = velocity_bounds(cached_robot("free_cube"), cached_robot("free_cube").q0, dt)
    assert np.all(np.isinf(lower)) and np.all(np.isinf(upper))  # a free-flyer has no position limits


def test_model_velocity_limit_of_zero_or_dbl_max_means_no_bound() -> None:
    """A URDF without velocity limit gives velocityLimit = 0 (double_pendulum, romeo) and a free-flyer ±DBL_MAX:
    no bound there, as in ``tracking.track``; the other joints keep theirs."""
    robot = panda()
    model = pin.Model(robot.model)
    vmax = model.velocityLimit.copy()
    vmax[3] = 0.0
    model.velocityLimit = vmax
    unlimited = robokit.Robot(model, q0=robot.q0)
    _, _, lo, hi = limited_coordinates(unlimited)
    q, dt = robot.q0, 0.1
    lower, upper = velocity_bounds(unlimited, q, dt, velocity_limit="model")
    assert lower[3] == (lo[3] - q[3]) / dt and upper[3] == (hi[3] - q[3]) / dt  # position limits only
    np.testing.assert_array_equal(np.delete(upper, 3), np.delete(vmax, 3))
    far = q.copy()
    far[3] = hi[3] - 0.01
    res = hierarchical_qp(unlimited, q, [PostureTask(far, gain=5.0)], dt=dt, velocity_limit="model")
    assert res.success and abs(res.qdot[3]) > vmax[0]  # joint 4 is not held to 0 rad/s, nor to 2.175
    talos = cached_robot("talos")
    lower, upper = velocity_bounds(talos, talos.q0, dt, velocity_limit="model", position_limits=False)
    assert np.all(np.isinf(upper[:6])) and np.all(upper[6:] == talos.model.velocityLimit[6:])


def test_weighted_with_overflowing_weights_says_so(rng) -> None:
    """α₁ = 1e308 overflows H = Σ αᵢAᵢᵀAᵢ: no warning, cond(H) = inf, the normal equations fail with the
    reason, the SVD least squares (on √αᵢAᵢ) still meets the top task."""
    levels = random_levels(rng, 6, (3, 6))
    lstsq = solve_weighted(levels, [1e308, 1.0], regularization=0.0)
    assert lstsq.success and lstsq.condition == np.inf and lstsq.residuals[0] < 1e-12
    normal = solve_weighted(levels, [1e308, 1.0], method="normal")
    assert not normal.success and "overflows" in normal.reason and np.all(normal.qdot == 0.0)


def test_hqp_reports_a_level_that_proxsuite_does_not_solve(rng) -> None:
    levels = random_levels(rng, 7, (3, 3, 2))
    res = solve_hqp(levels, lower=-0.01 * np.ones(7), upper=0.01 * np.ones(7), max_iter=1)
    assert not res.success
    assert res.statuses[0] == "max_iter_reached" and res.statuses[1:] == ("not_run", "not_run")
    assert "level 0" in res.reason


def test_step_is_integrate_on_the_manifold(rng) -> None:
    robot = cached_robot("solo12")
    q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
    q_next = step(robot, q, v, dt=0.02)
    np.testing.assert_allclose(q_next, pin.integrate(robot.model, q, 0.02 * v))
    np.testing.assert_allclose(pin.difference(robot.model, q, q_next), 0.02 * v, atol=1e-12)


# -- the demonstration of §4.3.1 ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo() -> PriorityDemonstration:
    return priority_demonstration(panda(), "panda_hand", default_posture(panda()))


def test_demonstration_weighted_loses_the_top_task_strict_and_hqp_keep_it(
    demo: PriorityDemonstration,
) -> None:
    T = demo.t.size
    assert demo.t[-1] == pytest.approx(3.0) and demo.top_error_weighted.shape == (4, T)
    assert demo.q_weighted.shape == (4, T, 7) and demo.q_strict.shape == demo.q_hqp.shape == (T, 7)
    assert demo.top_error_weighted[:, 0].max() < 1e-12  # all start on the target
    # weighted: the hand drifts (error grows) and the drift shrinks only like α₂/α₁
    w = demo.top_error_weighted
    assert np.all(w[:, -1] > w[:, 5])
    assert w[0, -1] > 0.05 and np.all(np.diff(w[:, -1]) < 0)
    decade = w[:-1, -1] / w[1:, -1]  # ratios 1, 10, 100, 1000
    assert np.all((decade > 4) & (decade < 15))
    # strict and HQP keep it within the Euler step's error
    for top in (demo.top_error_strict, demo.top_error_hqp):
        assert top.max() < 5e-4
        assert w[0].max() > 100 * top.max()
        assert w[-1, -1] > 10 * top[-1]  # even α₁/α₂ = 1000 ends an order of magnitude worse
    # the default posture sends joint 6 beyond its limit: only the HQP keeps the limits
    assert demo.limit_violation_strict.max() > 0.3 and demo.limit_violation_weighted.max() > 0.3
    assert demo.limit_violation_hqp.max() < 1e-9
    assert demo.posture_error_strict[-1] < demo.posture_error_strict[0]  # level 2 still progresses


def test_demonstration_conditioning_sweep(demo: PriorityDemonstration) -> None:
    r, cond = demo.sweep_ratios, demo.sweep_condition
    np.testing.assert_allclose(cond[4:15] / r[4:15], cond[10] / r[10], rtol=0.05)  # cond(H) ∝ α₁/α₂
    lstsq, normal = demo.sweep_deviation_lstsq, demo.sweep_deviation_normal
    assert lstsq[-1] < 1e-7  # SVD least squares converges to strict (up to ε = 1e-9)
    best = int(np.argmin(normal))
    assert 4 <= best <= 12 and normal[-1] > 1e3 * normal[best]  # normal equations: V-shaped error
    assert np.all(np.diff(demo.sweep_top_residual[:12]) < 0)


# -- bad inputs --------------------------------------------------------------------------------------------


def bad_calls(robot: robokit.Robot) -> dict[str, tuple[Callable[[], object], type[RobokitError]]]:
    q = robot.q0
    task = PostureTask(robot.q0)
    good = [(np.eye(3), np.zeros(3))]
    return {
        "no levels": (lambda: strict(robot, q, []), InvalidArgument),
        "a task as levels": (lambda: strict(robot, q, task), InvalidArgument),  # type: ignore[arg-type]
        "not a task": (lambda: strict(robot, q, [task, "posture"]), InvalidArgument),  # type: ignore[list-item]
        "empty level": (lambda: hierarchical_qp(robot, q, [task, []], dt=0.1), InvalidArgument),
        "weights count": (lambda: weighted(robot, q, [task, task], [1.0]), DimensionError),
        "weight ≤ 0": (lambda: weighted(robot, q, [task, task], [1.0, 0.0]), InvalidArgument),
        "weight nan": (lambda: weighted(robot, q, [task], [np.nan]), NonFiniteInput),
        "regularization": (lambda: weighted(robot, q, [task], [1.0], regularization=-1.0), InvalidArgument),
        "method": (lambda: solve_weighted(good, [1.0], method="qr"), InvalidArgument),  # type: ignore[arg-type]
        "damping": (lambda: strict(robot, q, [task], damping=-0.1), InvalidArgument),
        "rank_tolerance": (lambda: solve_strict(good, rank_tolerance=2.0), InvalidArgument),
        "dt": (lambda: hierarchical_qp(robot, q, [task], dt=0.0), InvalidArgument),
        "velocity_limit ≤ 0": (
            lambda: hierarchical_qp(robot, q, [task], dt=0.1, velocity_limit=-1.0),
            InvalidArgument,
        ),
        "velocity_limit name": (
            lambda: velocity_bounds(robot, q, 0.1, velocity_limit="max"),
            InvalidArgument,
        ),
        "velocity_limit size": (
            lambda: velocity_bounds(robot, q, 0.1, velocity_limit=np.ones(3)),
            DimensionError,
        ),
        "lower > upper": (lambda: solve_hqp(good, lower=np.ones(3), upper=np.zeros(3)), InvalidArgument),
        "bound size": (lambda: solve_hqp(good, lower=np.ones(2)), DimensionError),
        "max_iter": (lambda: solve_hqp(good, max_iter=0), InvalidArgument),
        "A not 2-D": (lambda: solve_strict([(np.ones(3), np.ones(3))]), InvalidArgument),
        "columns differ": (lambda: solve_strict([*good, (np.ones((1, 4)), np.ones(1))]), DimensionError),
        "b size": (lambda: solve_strict([(np.eye(3), np.zeros(2))]), DimensionError),
        "A nan": (lambda: solve_hqp([(np.full((1, 3), np.nan), np.zeros(1))]), NonFiniteInput),
        "A ragged": (lambda: solve_strict([([[1.0, 2.0], [3.0]], [0.0, 0.0])]), InvalidArgument),
        "bound strings": (lambda: solve_hqp(good, lower="abc"), InvalidArgument),
        "bound complex": (lambda: solve_hqp(good, upper=np.full(3, 1j)), InvalidArgument),
        "lower +inf": (lambda: solve_hqp(good, lower=[0.0, np.inf, 0.0]), InvalidArgument),
        "upper −inf": (lambda: solve_hqp(good, upper=[0.0, 0.0, -np.inf]), InvalidArgument),
        "velocity_limit strings": (
            lambda: velocity_bounds(robot, q, 0.1, velocity_limit=["fast"] * 7),
            InvalidArgument,
        ),
        "default posture of another robot": (lambda: default_posture(cached_robot("ur5")), InvalidArgument),
        "not a pair": (lambda: solve_strict([np.eye(3)]), InvalidArgument),
        "q size": (lambda: strict(robot, np.zeros(3), [task]), DimensionError),
        "qdot size": (lambda: step(robot, q, np.zeros(3), dt=0.1), DimensionError),
        "step dt": (lambda: step(robot, q, np.zeros(7), dt=-0.1), InvalidArgument),
        "demo ratios": (
            lambda: priority_demonstration(robot, "panda_hand", q, ratios=[0.0]),
            InvalidArgument,
        ),
        "demo robot without frame": (lambda: priority_demonstration(robot), InvalidArgument),
    }


@pytest.mark.parametrize("case", list(bad_calls(cached_robot("panda", PANDA_FINGERS))))
def test_bad_inputs_raise_typed_errors(case: str) -> None:
    call, error = bad_calls(panda())[case]
    with pytest.raises(error):
        call()


@pytest.mark.parametrize("method", ["weighted", "strict", "hqp"])
def test_the_kinematics_run_once_per_q_however_many_tasks(method: str, rng, kinematics_calls) -> None:
    """Every task of every level is evaluated on one Configuration: one forward kinematics, one pass of
    joint Jacobians for a call."""
    robot = panda()
    q = robot.random_configuration(rng)
    p = frame_placement(robot, q, "panda_hand").translation
    tasks = [PositionTask(p, "panda_hand"), PositionTask(p, "panda_link4"), PostureTask(robot.q0)]
    calls = kinematics_calls
    if method == "weighted":
        weighted(robot, q, tasks, [1.0, 1.0, 1.0])
    elif method == "strict":
        strict(robot, q, [tasks[0], tasks[1:]])
    else:
        hierarchical_qp(robot, q, [tasks[0], tasks[1:]], dt=0.01)
    assert calls == {"fk": 1, "jacobians": 1}
