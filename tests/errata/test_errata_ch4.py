"""The errata of Chapter 4 (§4.1, §4.2, §4.3): every erratum is confirmed by computation with a seeded
generator, the checks are reproducible, the module's errata are merged into ``robokit.errata.ERRATA``, and the
transcriptions are faithful (they agree with the truth where the print is right), so that each erratum measures
the notes and not a strawman. The candidates found correct as printed are checked here too."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robokit import errata
from robokit.cli import main
from robokit.errata import chapter4 as ch4
from robokit.errors import DimensionError, InvalidArgument
from robokit.textbook import ik
from robokit.textbook import kinematics as tbk

SEEDS = (0, 7, 20241119)
NOTES = Path(
    os.environ.get("ROBOKIT_NOTES", Path(__file__).resolve().parents[2].parent / "shared" / "course-notes.md")
)


def _placement(robot, q: np.ndarray, frame: str) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(frame)].copy()


def _local_jacobian(robot, q: np.ndarray, frame: str) -> np.ndarray:
    return pin.computeFrameJacobian(
        robot.model, robot.model.createData(), q, robot.frame_id(frame), pin.LOCAL
    )


# -- the table ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("erratum", ch4.ERRATA, ids=[f"{e.section} {e.title}" for e in ch4.ERRATA])
def test_each_chapter4_erratum_is_confirmed(erratum: errata.Erratum, seed: int) -> None:
    printed, corrected = erratum.check(np.random.default_rng(seed))
    assert math.isfinite(printed) and printed > erratum.threshold, (erratum.title, printed)
    assert corrected < erratum.tolerance, (erratum.title, corrected)


def test_chapter4_errata_sections() -> None:
    """The merged table (order, counts, fields, sections in the notes) is checked in test_errata_ch2_ch3.py."""
    assert [e.section for e in ch4.ERRATA] == ["4.1", "4.1", "4.1", "4.1", "4.2", "4.2", "4.3.1", "4.3.2"]


@pytest.mark.parametrize("erratum", ch4.ERRATA, ids=[f"{e.section} {e.title}" for e in ch4.ERRATA])
def test_each_check_is_deterministic_for_a_seed(erratum: errata.Erratum) -> None:
    first = erratum.check(np.random.default_rng(11))
    np.random.default_rng(99).normal(size=10)  # unrelated draws elsewhere change nothing
    assert json.dumps(first) == json.dumps(erratum.check(np.random.default_rng(11)))


def test_errors_come_out_of_the_data() -> None:
    for e in ch4.ERRATA:
        runs = [e.check(np.random.default_rng(seed)) for seed in range(3)]
        assert len({p for p, _ in runs}) > 1, e.title
        assert len({c for _, c in runs}) > 1, e.title


def test_cli_lists_the_chapter4_errata(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["errata", "--seed", "5"]) == 0
    out = capsys.readouterr().out
    for e in ch4.ERRATA:
        assert e.title in out
    assert "NOT CONFIRMED" not in out


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_quotes_are_in_the_notes() -> None:
    text = re.sub(r"\s+", " ", NOTES.read_text(encoding="utf-8"))
    for quote in (
        r"\min_{q \in Q} \|\log({}^0K_n(q)^{-1}M^*)\| \quad (4.1.1)",
        r"\min_{p \in \mathbb{R}^n} \frac{1}{2} \|f(x_0 + p)\|_2^2",
        r"p^* = -(J(x)^\top J(x))^{-1} J(x) f(x)",
        r"p^* = -J(x)^+ f(x)",
        r"\|J(x)^\top f(x)\| \leq \varepsilon^*",
        r"q_{k+1} = q_l \oplus \alpha p_k",
        r"M(q(t)) = \bigtimes_{i=0}^n K_i(q_i(t))",
        r"= v(q(t), \dot{q}(t)) - v^*(t) = J(q(t))\dot{q}(t) - v^*(t)",
        r"b = v^*(t) + \lambda(M(q) \ominus M^*)",
        r"x^* = A^+ b = (A^\top A)^{-1} A^\top b",
        "we can minimize the energy consumption of the robot by minimizing the norm of the joint speeds",
        r"\min_x \alpha_1 \|A_1 x + b_1\|_2^2 + \alpha_2 \|A_2 x + b_2\|_2^2",
        "This would lead to a numerically unstable problem, and the robot would likely not reach the target "
        "position.",
        r"\min_x \|A_2 x + b_2\|_2^2 \quad \text{s.t. } A_1 x = b",
        r"\iff & y = \tilde{A}_2^+ \tilde{b}_2",
        r"x^* = A_1^+ b_1 + (I - A_1^+ A_1)\tilde{A}_2^+ \tilde{b}_2",
    ):
        assert quote in text, quote


def test_reading_based_remarks_are_folded_into_the_errata_of_their_formulas() -> None:
    step, _, stopping, slip, _, _, weighted, projector = ch4.ERRATA
    assert "x₀ + p" in step.printed and "not x₀" in step.corrected and "reading-based" in step.printed
    # the q_l slip is no reading-based remark: it makes the printed iteration wrong, an error of its own
    assert "q_l" not in stopping.printed and slip.kind == "error" and "q_l ⊕" in slip.printed
    assert "‖A₁x + b₁‖²" in weighted.printed and "reading-based" in weighted.corrected
    assert "‖A₂x + b₂‖² s.t. A₁x = b …" in projector.printed and "reading-based" in projector.corrected
    assert "§4.2" in ch4.ERRATA[1].printed  # (AᵀA)⁻¹Aᵀ of the tracking law, folded into the §4.1 one


def test_rejected_candidates_are_documented() -> None:
    doc = ch4.__doc__
    assert "(4.1.1)" in doc and "no erratum of §4.1" in doc and "Newton–Raphson" in doc
    assert "⨉_{i=0}^n K_i" in doc and "energy consumption" in doc
    assert not [e for e in ch4.ERRATA if "Jlog6, not J_local" in e.title]


# -- §4.1 transcriptions ---------------------------------------------------------------------------------------


def test_printed_manifold_iteration_steps_from_q_l(rng: np.random.Generator) -> None:
    robot = ch4._ur5()
    q_goal = robot.random_configuration(rng)
    target = _placement(robot, q_goal, "tool0")
    q0 = q_goal + rng.normal(scale=0.2, size=6)
    start = ch4.printed_manifold_iteration(robot, target, "tool0", q0, 6, reading="start")
    previous = ch4.printed_manifold_iteration(robot, target, "tool0", q0, 6, reading="previous")
    # the first step is the Newton step from q₀ under both readings; the second one starts from q₀ again
    np.testing.assert_allclose(start[1], previous[1], atol=1e-12)
    f1, J1 = ik.residual(robot, start[1], target, "tool0")
    np.testing.assert_allclose(start[2], q0 - np.linalg.pinv(J1) @ f1, atol=1e-12)
    np.testing.assert_allclose(previous[2], start[2], atol=1e-12)  # q₋₁ … q₁: l = k − 1 = 0 at k = 1
    for iterates in (start, previous):  # neither reading converges: the last two iterates are not both near
        errors = [np.linalg.norm(ik.residual(robot, q, target, "tool0")[0]) for q in iterates[-2:]]
        assert max(errors) > 1e-3
    with pytest.raises(InvalidArgument, match="reading"):
        ch4.printed_manifold_iteration(robot, target, "tool0", q0, 2, reading="current")


def test_printed_newton_step_is_right_only_for_a_symmetric_square_j(rng: np.random.Generator) -> None:
    B = rng.normal(size=(6, 6))
    J, f = B + B.T, rng.normal(size=6)  # J = Jᵀ: then J f = Jᵀ f and the print is right
    np.testing.assert_allclose(ch4.printed_newton_step(J, f), -np.linalg.solve(J.T @ J, J.T @ f), atol=1e-10)
    J = rng.normal(size=(6, 6))
    assert np.linalg.norm(ch4.printed_newton_step(J, f) - (-np.linalg.solve(J, f))) > 0.1
    for shape in ((6, 7), (3, 2), (6, 2)):
        with pytest.raises(DimensionError, match="printed"):
            ch4.printed_newton_step(rng.normal(size=shape), rng.normal(size=shape[0]))


def test_printed_pseudo_inverse_is_right_for_full_column_rank(rng: np.random.Generator) -> None:
    for shape in ((6, 2), (6, 6), (3, 2)):
        J = rng.normal(size=shape)
        np.testing.assert_allclose(ch4.printed_pseudo_inverse(J), np.linalg.pinv(J), atol=1e-10)


def test_on_the_panda_jtj_is_singular_and_the_printed_inverse_is_not_j_plus(rng: np.random.Generator) -> None:
    robot = ch4._panda()
    raised, wrong = 0, []
    for _ in range(60):
        J = _local_jacobian(robot, robot.random_configuration(rng), "panda_hand")
        assert np.linalg.matrix_rank(J.T @ J) == 6 and np.linalg.cond(J.T @ J) > 1e15
        X = ch4.printed_pseudo_inverse(J)
        if np.isinf(X).all():
            raised += 1  # LAPACK found the zero pivot
            continue
        J_plus = np.linalg.pinv(J)
        wrong.append(np.linalg.norm(X - J_plus) / np.linalg.norm(J_plus))
        # the LU solve returns a right inverse, J⁺ plus a rounding-made part in ker J (not the minimum norm)
        np.testing.assert_allclose(J @ X, np.eye(6), atol=1e-8)
        np.testing.assert_allclose(J @ (X - J_plus), 0.0, atol=1e-8)
        # the explicit inverse of JᵀJ is not even that
        explicit = np.linalg.inv(J.T @ J) @ J.T
        assert np.linalg.norm(J @ explicit - np.eye(6)) > 1e-3
    assert raised >= 1 and min(wrong) > 1e-3


def test_normal_equations_step_is_the_newton_step_for_a_square_j(rng: np.random.Generator) -> None:
    robot = ch4._ur5()
    q = robot.random_configuration(rng)
    f, J = ik.residual(robot, q, _placement(robot, robot.random_configuration(rng), "tool0"), "tool0")
    np.testing.assert_allclose(-np.linalg.solve(J.T @ J, J.T @ f), -np.linalg.solve(J, f), atol=1e-9)
    np.testing.assert_allclose(-np.linalg.solve(J, f), ik._step(J, f, 0.0), atol=1e-9)


def test_stationary_targets_of_the_stopping_check(rng: np.random.Generator) -> None:
    ur5 = ch4._ur5()
    q0 = np.zeros(6)
    J = _local_jacobian(ur5, q0, "tool0")
    assert np.linalg.matrix_rank(J) == 5  # the singular zero posture
    u = np.linalg.svd(J)[0][:, -1]
    s = 0.15
    xi = s * u
    for _ in range(40):
        xi = pin.Jexp6(xi).T @ (s * u)
    target = _placement(ur5, q0, "tool0") * pin.exp6(-xi)
    f, J_e = ik.residual(ur5, q0, target, "tool0")
    np.testing.assert_allclose(f, xi, atol=1e-12)
    assert np.linalg.norm(J_e.T @ f) < 1e-14 and np.linalg.norm(f) > 0.1
    assert ch4.printed_converged(J_e, f, 1e-10)
    np.testing.assert_allclose(pin.Jlog6(pin.exp6(xi)).T @ xi, s * u, atol=1e-14)
    # the printed test at those starts, and the textbook's verdict
    _, k, stopped = ch4.printed_newton_raphson(ur5, target, "tool0", q0, 1e-10, 10)
    assert stopped and k == 0
    assert ik.solve(ur5, target, "tool0", q0=q0).reason == "stationary point"


def test_printed_newton_raphson_agrees_with_the_textbook_on_regular_targets(rng: np.random.Generator) -> None:
    robot = ch4._ur5()
    q_goal = robot.random_configuration(rng)
    target = _placement(robot, q_goal, "tool0")
    q0 = q_goal + rng.normal(scale=0.1, size=6)
    q, k, stopped = ch4.printed_newton_raphson(robot, target, "tool0", q0, 1e-12, 50)
    result = ik.solve(robot, target, "tool0", q0=q0, tolerance=1e-12)
    assert stopped and result.success and abs(k - result.iterations) <= 1
    np.testing.assert_allclose(q, result.q, atol=1e-9)


# -- §4.2 ------------------------------------------------------------------------------------------------------


def test_forward_kinematics_product_reading(rng: np.random.Generator) -> None:
    """§4.2's M(q) = ⨉ Kᵢ(qᵢ), not recorded: right with Kᵢ read as §3.1's relative placement ⁱ⁻¹Pᵢ Kᵢ(qᵢ)
    (up to the last joint), wrong with Kᵢ the joint motion alone (§3.2.1's notation)."""
    robot = ch4._panda()
    model, data = robot.model, robot.model.createData()
    for _ in range(5):
        q = robot.random_configuration(rng)
        pin.forwardKinematics(model, data, q)
        relative, motion = np.eye(4), np.eye(4)
        for j in range(1, model.njoints):
            K = tbk.joint_transform(robot, j, q[model.joints[j].idx_q : model.joints[j].idx_q + 1])
            relative = relative @ model.jointPlacements[j].homogeneous @ K
            motion = motion @ K
        np.testing.assert_allclose(relative, data.oMi[model.njoints - 1].homogeneous, atol=1e-12)
        assert np.linalg.norm(motion[:3, 3]) == 0.0  # revolute motions alone: the hand at the base
        assert np.linalg.norm(data.oMi[model.njoints - 1].translation) > 0.2


def test_printed_error_rate_readings(rng: np.random.Generator) -> None:
    robot = ch4._panda()
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id("panda_hand")
    q = robot.random_configuration(rng)
    M = _placement(robot, q, "panda_hand")
    qd, vs = rng.normal(size=7), rng.normal(size=6)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
    exact = ik.error_rate(robot, q, qd, M, fid, velocity=vs)
    # at e = 0 the local reading is exact, the world one is not (twists at the world origin)
    np.testing.assert_allclose(ch4.printed_error_rate(J, qd, vs), exact, atol=1e-10)
    Jw = pin.computeFrameJacobian(model, data, q, fid, pin.WORLD)
    assert np.linalg.norm(ch4.printed_error_rate(Jw, qd, M.action @ vs) - exact) > 0.1 * np.linalg.norm(exact)
    np.testing.assert_allclose(
        M.action @ ch4.printed_error_rate(J, qd, vs), Jw @ qd - M.action @ vs, atol=1e-10
    )


def test_printed_tracking_velocity_is_the_pseudo_inverse_of_the_printed_b(rng: np.random.Generator) -> None:
    J, e, vs = rng.normal(size=(6, 7)), rng.normal(size=6), rng.normal(size=6)
    qd = ch4.printed_tracking_velocity(J, e, vs, 2.0)
    np.testing.assert_allclose(J @ qd, vs + 2.0 * e, atol=1e-12)  # ė (printed model) = +λe


# -- §4.3 ------------------------------------------------------------------------------------------------------


def test_weighted_normal_equations_and_where_they_fail(rng: np.random.Generator) -> None:
    levels = ch4._random_tasks(rng, 3, 6)
    strict = ch4.nested_least_squares(levels)
    for ratio in (1.0, 1e2, 1e6):
        np.testing.assert_allclose(
            ch4.weighted_normal_equations(levels, (ratio, 1.0)),
            ik.solve_weighted(levels, (ratio, 1.0)).qdot,
            atol=1e-8,
        )
    # the part of the claim that holds: the normal equations' conditioning grows as α₁/α₂, and far enough
    # (1e16) they lose every digit, while the stacked least squares stays on the strict solution
    H = [sum(w * A.T @ A for w, (A, _) in zip((r, 1.0), levels, strict=True)) for r in (1e2, 1e6)]
    assert np.linalg.cond(H[1]) / np.linalg.cond(H[0]) == pytest.approx(1e4, rel=0.05)
    far = ch4.weighted_normal_equations(levels, (1e16, 1.0))
    assert np.linalg.norm(far - strict) > 1e-3 * np.linalg.norm(strict)
    stacked = ik.solve_weighted(levels, (1e16, 1.0)).qdot
    assert np.linalg.norm(stacked - strict) < 1e-12 * np.linalg.norm(strict)


def test_reach_fraction_bounds(rng: np.random.Generator) -> None:
    levels = ch4._random_tasks(rng, 3, 6)
    strict = ch4.nested_least_squares(levels)
    first_only = np.linalg.pinv(levels[0][0]) @ levels[0][1]
    assert ch4.reach_fraction(levels, first_only, strict) == pytest.approx(0.0, abs=1e-12)
    assert ch4.reach_fraction(levels, strict, strict) == pytest.approx(1.0, abs=1e-12)
    # a small weight on the first task reaches further than the strict hierarchy (it gives up task 1)
    assert ch4.reach_fraction(levels, ik.solve_weighted(levels, (1e-2, 1.0)).qdot, strict) > 1.0


def test_nested_least_squares_is_the_lexicographic_solution(rng: np.random.Generator) -> None:
    from scipy.optimize import minimize

    (A1, b1), (A2, b2) = levels = ch4._random_tasks(rng, 3, 6)
    x = ch4.nested_least_squares(levels)
    # against a generic constrained solver: min ‖A₂x − b₂‖² s.t. A₁x = b₁ (feasible: A₁ is 3 × 7)
    res = minimize(
        lambda z: float(np.sum((A2 @ z - b2) ** 2)),
        np.zeros(7),
        constraints=[{"type": "eq", "fun": lambda z: A1 @ z - b1}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    np.testing.assert_allclose(x, res.x, atol=1e-6)


def test_the_strict_solution_beats_any_other_point_that_keeps_the_first_task(
    rng: np.random.Generator,
) -> None:
    (A1, b1), (A2, b2) = levels = ch4._random_tasks(rng, 3, 6)
    x = ik.prioritized(A1, b1, A2, b2)
    N = ch4._null_space(A1)
    best = np.linalg.norm(A2 @ x - b2)
    for _ in range(50):
        other = x + N @ rng.normal(size=N.shape[1])
        np.testing.assert_allclose(A1 @ other, b1, atol=1e-10)
        assert np.linalg.norm(A2 @ other - b2) >= best - 1e-12
    np.testing.assert_allclose(x, ch4.nested_least_squares(levels), atol=1e-10)


def test_minimum_norm_speeds_are_not_minimum_energy(rng: np.random.Generator) -> None:
    """§4.3's "minimise the energy by minimising ‖q̇‖", not recorded: measured here, the kinetic energy of
    J⁺v against the least kinetic energy M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹v, for the same hand twist v."""
    robot = ch4._panda()
    model, data = robot.model, robot.model.createData()
    excess = []
    for _ in range(12):
        q = robot.random_configuration(rng)
        J = _local_jacobian(robot, q, "panda_hand")
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        v = rng.normal(size=6)
        q_norm = np.linalg.pinv(J) @ v
        Minv_Jt = np.linalg.solve(M, J.T)
        q_energy = Minv_Jt @ np.linalg.solve(J @ Minv_Jt, v)
        np.testing.assert_allclose(J @ q_energy, v, atol=1e-9)
        kinetic = [0.5 * x @ M @ x for x in (q_norm, q_energy)]
        assert (
            kinetic[0] >= kinetic[1] * (1 - 1e-12)
            and np.linalg.norm(q_norm) <= np.linalg.norm(q_energy) + 1e-12
        )
        excess.append(kinetic[0] / kinetic[1] - 1)
    assert max(excess) > 0.05 and min(excess) < max(excess) / 5  # from slight to large, depending on q
