"""The errata of Chapters 2 and 3: every erratum is confirmed by computation, the table is reproducible and
serialisable, and the printed formulas are faithful transcriptions (they agree with Pinocchio where the print
is right), so that an erratum measures the notes and not a strawman."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robokit import errata
from robokit.course import SECTIONS
from robokit.errata import chapter2 as ch2
from robokit.errata import chapter3 as ch3
from robokit.errata import chapter4 as ch4
from robokit.errata import chapter5 as ch5
from robokit.errata import chapter5_contacts as ch5c
from robokit.errata import chapter6 as ch6
from robokit.errata import chapter7 as ch7
from robokit.errors import RobokitError
from robokit.textbook import kinematics as tbk

SEEDS = (0, 20241119)
NOTES = Path(
    os.environ.get("ROBOKIT_NOTES", Path(__file__).resolve().parents[2].parent / "shared" / "course-notes.md")
)


@pytest.fixture(scope="module", params=SEEDS)
def results(request: pytest.FixtureRequest) -> list[errata.ErratumResult]:
    return errata.compute(request.param)


def _unit(rng: np.random.Generator, n: int = 1) -> np.ndarray:
    x = rng.normal(size=(n, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


# -- the table ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "index", range(len(errata.ERRATA)), ids=[f"{e.section} {e.title}" for e in errata.ERRATA]
)
def test_each_erratum_is_confirmed(results: list[errata.ErratumResult], index: int) -> None:
    r = results[index]
    assert math.isnan(r.printed_error) or r.printed_error > r.threshold, r
    assert r.corrected_error < r.tolerance, r
    assert r.confirmed


def test_errata_cover_every_chapter_and_are_sorted() -> None:
    # the errors first, then the remarks, each group sorted by section
    kinds = [e.kind for e in errata.ERRATA]
    assert kinds == sorted(kinds, key=errata.KINDS.index) and set(kinds) == set(errata.KINDS)
    for kind in errata.KINDS:
        keys = [tuple(int(p) for p in e.section.split(".")) for e in errata.ERRATA if e.kind == kind]
        assert keys == sorted(keys)
    sections = [e.section for e in errata.ERRATA]
    assert {s.split(".")[0] for s in sections} == {"2", "3", "4", "5", "6", "7"}
    assert len(errata.ERRATA) == (
        len(ch2.ERRATA)
        + len(ch3.ERRATA)
        + len(ch4.ERRATA)
        + len(ch5.ERRATA)
        + len(ch5c.ERRATA)
        + len(ch6.ERRATA)
        + len(ch7.ERRATA)
    )
    assert len({e.title for e in errata.ERRATA}) == len(errata.ERRATA)
    for e in errata.ERRATA:
        assert e.threshold > e.tolerance > 0
        assert all(getattr(e, f).strip() for f in ("title", "printed", "corrected", "explanation", "metric"))


def test_compute_is_deterministic_for_a_seed() -> None:
    a = json.dumps(errata.to_records(errata.compute(7)))
    b = json.dumps(errata.to_records(errata.compute(np.random.default_rng(7))))
    assert a == b


def test_errors_are_measured_not_fixed() -> None:
    a, b = errata.compute(1), errata.compute(2)
    changed = [x.title for x, y in zip(a, b, strict=True) if x.corrected_error != y.corrected_error]
    assert len(changed) >= len(a) // 2  # the inputs, hence the measured errors, depend on the seed
    changed = [x.title for x, y in zip(a, b, strict=True) if x.printed_error != y.printed_error]
    assert len(changed) >= len(a) // 2


def test_each_check_depends_only_on_its_generator() -> None:
    for e in errata.ERRATA:
        first = e.check(np.random.default_rng(3))
        np.random.default_rng(99).normal(size=10)  # unrelated draws elsewhere change nothing
        second = e.check(np.random.default_rng(3))
        assert json.dumps(first) == json.dumps(second), e.title


def test_to_records_is_json_serialisable(results: list[errata.ErratumResult]) -> None:
    records = errata.to_records(results)
    text = json.dumps(records, allow_nan=False, ensure_ascii=False)
    assert json.loads(text) == records
    required = {
        "section",
        "title",
        "printed_error",
        "corrected_error",
        "explanation",
        "printed",
        "corrected",
        "metric",
        "confirmed",
        "threshold",
        "tolerance",
    }
    for rec, res in zip(records, results, strict=True):
        assert required <= rec.keys()
        for key in ("printed_error", "corrected_error"):
            value, measured = rec[key], getattr(res, key)
            if math.isfinite(measured):
                assert value == measured
            else:
                assert value == str(measured) and value in {"inf", "-inf", "nan"}


def test_format_table_lists_every_erratum(results: list[errata.ErratumResult]) -> None:
    table = errata.format_table(results)
    header = table.splitlines()[0]
    for column in ("section", "title", "printed error", "corrected error"):
        assert column in header
    for r in results:
        assert r.title in table and r.explanation in table
    assert "NOT CONFIRMED" not in table


def test_confirmation_rule(monkeypatch: pytest.MonkeyPatch) -> None:
    def make(title: str, errors: tuple[float, float]) -> errata.Erratum:
        return errata.Erratum(
            "2.4",
            title,
            "p",
            "c",
            "e",
            "m",
            lambda _rng: errors,
            threshold=0.1,
            tolerance=1e-9,
            kind="error",
            evaluates="printed_thing(x)",
            truth="pin.thing(x)",
        )

    fake = (
        make("nan printed", (math.nan, 0.0)),
        make("small printed", (0.01, 0.0)),
        make("nan corrected", (1.0, math.nan)),
        make("ok", (1.0, 1e-12)),
    )
    monkeypatch.setattr(errata, "ERRATA", fake)
    got = {r.title: r.confirmed for r in errata.compute(0)}
    assert got == {"nan printed": True, "small printed": False, "nan corrected": False, "ok": True}
    records = errata.to_records(errata.compute(0))
    assert records[0]["printed_error"] == "nan" and records[2]["corrected_error"] == "nan"
    assert "NOT CONFIRMED" in errata.format_table(errata.compute(0))


def test_max_and_min_error() -> None:
    assert errata.max_error([1.0, 3.0, 2.0]) == 3.0
    assert errata.min_error([1.0, 3.0, 2.0]) == 1.0
    assert math.isnan(errata.max_error([1.0, math.nan]))
    assert math.isnan(errata.min_error([math.nan, 1.0]))
    assert errata.max_error([math.inf, 1.0]) == math.inf
    for reduce in (errata.max_error, errata.min_error):
        with pytest.raises(errata.EmptySample, match="accepted maps"):
            reduce([], "accepted maps")
    assert issubclass(errata.EmptySample, RuntimeError) and issubclass(errata.EmptySample, RobokitError)


def test_an_empty_sample_is_never_confirmed(monkeypatch: pytest.MonkeyPatch) -> None:
    # a fake check whose sample is empty: compute raises, naming the erratum, instead of reporting a result
    def empty_check(_rng: np.random.Generator) -> tuple[float, float]:
        return errata.max_error([], "no input passed the filter"), 0.0

    fake = errata.Erratum(
        "2.4",
        "tests nothing",
        "p",
        "c",
        "e",
        "m",
        empty_check,
        threshold=0.1,
        tolerance=1e-9,
        kind="remark",
        hypothesis="h",
    )
    with monkeypatch.context() as m:
        m.setattr(errata, "ERRATA", (fake,))
        with pytest.raises(RuntimeError, match=r"§2\.4 “tests nothing”.*no input passed the filter"):
            errata.compute(0)
    # a real check whose filter lets nothing through: the printed SO(3) criterion made to reject everything
    monkeypatch.setattr(ch2, "printed_is_rotation", lambda _R, tol=1e-9: False)
    with pytest.raises(RuntimeError, match=r"§2\.2\.3 .*printed criterion accepts"):
        errata.compute(0)


def test_every_section_exists_in_the_notes() -> None:
    # robokit.course.SECTIONS is the notes' table of contents (tests/test_course.py checks it against the notes)
    toc = {number for number, _ in SECTIONS}
    for e in errata.ERRATA:
        assert e.section in toc, e.section


# -- chapter 2: the printed formulas are faithful where the print is right -----------------------------------


def test_printed_is_rotation_accepts_rotations_and_rejects_non_orthogonal(rng: np.random.Generator) -> None:
    for w in _unit(rng, 20) * rng.uniform(0, np.pi, (20, 1)):
        assert ch2.printed_is_rotation(pin.exp3(w))
        assert ch2.printed_is_rotation(-pin.exp3(w))  # the erratum: a reflection passes too
        assert not ch2.printed_is_rotation(1.01 * pin.exp3(w))


def test_printed_euler_angles_agree_with_pinocchio_away_from_gimbal_lock(rng: np.random.Generator) -> None:
    for _ in range(50):
        g, a = rng.uniform(-np.pi, np.pi, 2)
        b = rng.uniform(-1.5, 1.5)
        R = ch2.printed_rpy_to_matrix(g, b, a)
        np.testing.assert_allclose(R, pin.rpy.rpyToMatrix(g, b, a), atol=1e-14)
        np.testing.assert_allclose(ch2.printed_matrix_to_rpy(R), pin.rpy.matrixToRpy(R), atol=1e-12)


def test_printed_euler_angles_fail_at_gimbal_lock() -> None:
    R = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])  # R_Z(π/2) R_Y(π/2), exact entries
    assert np.linalg.norm(pin.rpy.rpyToMatrix(np.array(ch2.printed_matrix_to_rpy(R))) - R) > 1.0
    assert np.linalg.norm(pin.rpy.rpyToMatrix(pin.rpy.matrixToRpy(R)) - R) < 1e-12


def test_printed_quaternion_formulas_agree_with_pinocchio_away_from_pi(rng: np.random.Generator) -> None:
    for w in _unit(rng, 50) * rng.uniform(0, 3.0, (50, 1)):
        R = pin.exp3(w)
        quat = pin.Quaternion(R).coeffs()  # (x, y, z, w)
        np.testing.assert_allclose(ch2.printed_quat_to_matrix(quat), R, atol=1e-14)
        eps = ch2.printed_matrix_to_quat(R)
        np.testing.assert_allclose(eps * np.sign(eps[3] * quat[3]), quat, atol=1e-12)


def test_printed_quaternion_from_matrix_is_nan_at_pi() -> None:
    with np.errstate(divide="ignore", invalid="ignore"):
        eps = ch2.printed_matrix_to_quat(np.diag([1.0, -1.0, -1.0]))  # rotation of π about x
    assert eps[3] == 0 and np.isnan(eps[:3]).any()


def test_printed_hat_and_identities_hold_for_unit_w(rng: np.random.Generator) -> None:
    for w in _unit(rng, 20):
        W = ch2.printed_hat(w)
        np.testing.assert_array_equal(W, pin.skew(w))
        np.testing.assert_allclose(W @ W, ch2.printed_hat_squared(w), atol=1e-14)
        np.testing.assert_allclose(W @ W @ W, ch2.printed_hat_cubed(w), atol=1e-14)


def test_printed_exp3_is_right_at_t_equal_1(rng: np.random.Generator) -> None:
    for k in _unit(rng, 20):
        np.testing.assert_allclose(ch2.printed_exp3(k, 1.0), pin.exp3(k), atol=1e-14)
        t = rng.uniform(1.5, 3.0)
        assert np.linalg.norm(ch2.printed_exp3(k, t) - pin.exp3(t * k)) > 1e-2


def test_printed_log3_agrees_with_pinocchio_away_from_0_and_pi(rng: np.random.Generator) -> None:
    for w in _unit(rng, 50) * rng.uniform(1e-3, 3.0, (50, 1)):
        np.testing.assert_allclose(ch2.printed_log3(pin.exp3(w)), w, atol=1e-12)
    with np.errstate(divide="ignore", invalid="ignore"):
        assert np.isnan(ch2.printed_log3(np.eye(3))).all()


def test_printed_ode_solution_is_right_when_w_and_r0_commute(rng: np.random.Generator) -> None:
    w = rng.normal(size=3)
    R0 = pin.exp3(0.7 * w)  # a rotation about w commutes with ŵ
    np.testing.assert_allclose(
        ch2.printed_rotation_ode_solution(R0, pin.skew(w), 1.3), pin.exp3(2.0 * w), atol=1e-12
    )


def test_printed_angular_velocity_is_skew_only_at_identity(rng: np.random.Generator) -> None:
    w = rng.normal(size=3)
    X = ch2.printed_angular_velocity(pin.skew(w) @ np.eye(3))  # Ṙ of exp3(ws) at s = 0
    np.testing.assert_allclose(X, -X.T, atol=0)


def test_printed_rigid_motion_criterion_accepts_isometries_only(rng: np.random.Generator) -> None:
    R, t = pin.exp3(rng.normal(size=3)), rng.normal(size=3)
    points = rng.normal(size=(20, 3))
    assert ch2.printed_is_rigid_motion(lambda x: R @ x + t, points)
    assert not ch2.printed_is_rigid_motion(lambda x: 1.1 * R @ x + t, points)


def test_the_set_equality_of_2_6_1_is_withdrawn_and_its_typo_noted() -> None:
    # SE(3) = ℝ³ × SO(3) = {(t, R)} is a set equality the notes print correctly: no entry scores it as a group
    # law; its stray "x" is mentioned in the §2.6.1 error beside it
    assert not [e for e in errata.ERRATA if "⋊" in e.title or "ℝ³ × SO(3)" in e.title]
    assert not hasattr(ch2, "reading_direct_product")
    (e,) = [e for e in errata.ERRATA if e.section == "2.6.1"]
    assert e.kind == "error" and "typo" in e.explanation and "ℝ³ × SO(3)" in e.explanation


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_the_withdrawn_set_equality_is_printed_as_a_set() -> None:
    text = NOTES.read_text(encoding="utf-8")
    section = text[text.index("2.6.1 Definition\n") : text.index("2.6.2 Homogeneous transformations\n")]
    assert (
        r"SE(3) = \mathbb{R}^3 x \times SO(3) = \left\{ (t, R) \mid t \in \mathbb{R}^3, R \in SO(3)"
        in section
    )
    assert "t_1 + t_2" not in section  # no group law is printed in §2.6.1


def test_the_angular_velocity_remark_quotes_the_whole_paragraph() -> None:
    (e,) = [e for e in errata.ERRATA if e.section == "2.4" and "ṘRᵀ" in e.title]
    assert e.kind == "remark"
    assert "The angular velocity of a body is a vector that describes the rotation" in e.printed
    assert "…" not in e.printed and "..." not in e.printed
    assert "R = I" in e.hypothesis


def test_printed_se3_inverse_agrees_with_pinocchio() -> None:
    M = pin.SE3.Random()
    np.testing.assert_allclose(ch2.printed_se3_inverse(M.homogeneous), M.inverse().homogeneous, atol=1e-14)


def test_printed_twist_of_curve_differs_from_truth_exactly_by_the_misprints(rng: np.random.Generator) -> None:
    xi = rng.normal(size=6)
    M = pin.SE3.Random()  # the curve M(s) = exp6(sξ) M at s = 0 has ṀM⁻¹ = ξ̂
    R, t = M.rotation, M.translation
    R_dot, t_dot = pin.skew(xi[3:]) @ R, pin.skew(xi[3:]) @ t + xi[:3]
    truth = np.zeros((4, 4))
    truth[:3, :3], truth[:3, 3] = pin.skew(xi[3:]), xi[:3]
    diff = ch2.printed_twist_of_curve(R, R_dot, t, t_dot) - truth
    expected = np.zeros((4, 4))
    expected[:3, 3], expected[3, 3] = t - t_dot, 1.0  # t printed for ṫ, and 1 for 0
    np.testing.assert_allclose(diff, expected, atol=1e-13)


def test_printed_exp6_and_log6_are_right_for_unit_w(rng: np.random.Generator) -> None:
    for k in _unit(rng, 20):
        nu = np.concatenate([rng.normal(size=3), k])
        M = pin.exp6(nu)
        np.testing.assert_allclose(ch2.printed_exp6(nu), M.homogeneous, atol=1e-13)
        np.testing.assert_allclose(ch2.printed_log6(M.homogeneous), nu, atol=1e-12)
        half = np.concatenate([nu[:3], 0.5 * k])  # ‖w‖ = ½: the printed 1/‖w‖ is wrong
        assert np.linalg.norm(ch2.printed_exp6(half) - pin.exp6(half).homogeneous) > 1e-3


def test_printed_exp6_is_nan_at_w_zero() -> None:
    with np.errstate(divide="ignore", invalid="ignore"):
        assert np.isnan(ch2.printed_exp6(np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0]))[:3, 3]).all()


def test_printed_se3_distance_is_symmetric_and_left_invariant(rng: np.random.Generator) -> None:
    A, B, G = (pin.exp6(rng.normal(size=6)) for _ in range(3))
    d = ch2.printed_se3_distance(A.homogeneous, B.homogeneous)
    assert d == pytest.approx(np.linalg.norm(pin.log6(A.inverse() * B).vector), abs=1e-12)
    assert d == pytest.approx(ch2.printed_se3_distance(B.homogeneous, A.homogeneous), abs=1e-12)
    assert d == pytest.approx(ch2.printed_se3_distance((G * A).homogeneous, (G * B).homogeneous), abs=1e-12)


# -- chapter 3 -----------------------------------------------------------------------------------------------


def test_printed_revolute_joint_agrees_with_pinocchio_and_textbook(panda, rng: np.random.Generator) -> None:
    assert panda.model.joints[panda.joint_id("panda_joint2")].shortname() == "JointModelRZ"
    for q in rng.uniform(-np.pi, np.pi, 10):
        K = ch3.printed_revolute_K(q)
        np.testing.assert_allclose(K, pin.exp6(np.array([0, 0, 0, 0, 0, q])).homogeneous, atol=1e-14)
        np.testing.assert_allclose(K, tbk.joint_transform(panda, "panda_joint2", [q]), atol=1e-14)
        np.testing.assert_allclose(
            ch3.printed_revolute_S(q), tbk.joint_motion_subspace(panda, "panda_joint2", [q]), atol=1e-14
        )


def test_printed_joint_speed_is_right_only_for_unit_speed() -> None:
    _, twist = ch3.printed_revolute_joint_speed(0.3, 1.0)
    np.testing.assert_array_equal(twist, ch3.printed_revolute_S(0.3) @ [1.0])
    _, twist = ch3.printed_revolute_joint_speed(0.3, 2.0)
    assert np.linalg.norm(twist - ch3.printed_revolute_S(0.3) @ [2.0]) == pytest.approx(1.0)


def test_configuration_space_product_is_withdrawn_and_folded_into_the_circle_remark() -> None:
    # Q = ⨉ Qᵢ ≃ ℝ^{Σnᵢ} follows from §3.1.1's convention (joints parameterised by reals): no entry of its own
    assert [e.section for e in ch3.ERRATA] == ["3.1.1", "3.1.2", "3.2.2"]
    assert not hasattr(ch3, "reading_configuration_step")
    (circle,) = [e for e in ch3.ERRATA if e.section == "3.1.1"]
    assert circle.kind == "remark" and "Q = ⨉ᵢ Qᵢ ≃ ℝ^{Σnᵢ}" in circle.hypothesis


def test_angle_distance_reading_is_right_unless_the_pair_is_more_than_pi_apart(
    rng: np.random.Generator,
) -> None:
    model = ch3._continuous_joint_model()
    for t1, t2 in np.pi - rng.uniform(0.0, 2 * np.pi, (100, 2)):
        q1, q2 = (np.array([np.cos(t), np.sin(t)]) for t in (t1, t2))
        geodesic = pin.distance(model, q1, q2)
        assert ch3._circle_distance(t1, t2) == pytest.approx(geodesic, abs=1e-12)
        if abs(t2 - t1) <= np.pi - 1e-9:
            assert ch3.reading_angle_distance(t1, t2) == pytest.approx(geodesic, abs=1e-12)
        elif abs(t2 - t1) > np.pi + 1e-9:
            assert ch3.reading_angle_distance(t1, t2) == pytest.approx(2 * np.pi - geodesic, abs=1e-12)
    # either side of the cut at ±π: a small rotation on 𝕊¹, almost 2π on the line
    assert ch3.reading_angle_distance(np.pi - 1e-3, -np.pi + 1e-3) == pytest.approx(2 * np.pi - 2e-3)
    assert ch3._circle_distance(np.pi - 1e-3, -np.pi + 1e-3) == pytest.approx(2e-3)


def test_circle_erratum_is_measured_on_the_random_pairs() -> None:
    (e,) = [e for e in errata.ERRATA if e.section == "3.1.1"]
    runs = [e.check(np.random.default_rng(seed)) for seed in range(4)]
    printed = [p for p, _ in runs]
    assert len(set(printed)) == len(printed)  # comes out of the data, not fixed by construction
    assert all(e.threshold < p < 2 * np.pi for p in printed)
    assert all(c < e.tolerance for _, c in runs)


def test_printed_jacobian_is_right_for_one_joint_and_parallel_axes(panda, rng: np.random.Generator) -> None:
    q = panda.random_configuration(rng)
    fid = panda.frame_id("panda_joint1")  # the frame of joint 1: the chain is one joint
    np.testing.assert_allclose(
        ch3.printed_jacobian(panda, q, "panda_joint1"),
        pin.computeFrameJacobian(panda.model, panda.data, q, fid, pin.LOCAL),
        atol=1e-14,
    )
    arm = ch3._robot("planar_3r")  # three parallel axes: the angular rows are right, the linear ones are not
    q = arm.random_configuration(rng)
    J = pin.computeFrameJacobian(arm.model, arm.data, q, arm.frame_id("ee"), pin.LOCAL)
    J_printed = ch3.printed_jacobian(arm, q, "ee")
    np.testing.assert_allclose(J_printed[3:], J[3:], atol=1e-14)
    assert np.linalg.norm(J_printed[:3] - J[:3]) > 0.1
