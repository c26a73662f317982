"""Errors and remarks (issue 11, §7): every entry has a kind; every error evaluates the printed formula or
claim itself (a ``printed_*`` transcription, or the claim as stated) against an independent truth and measures
their disagreement above its threshold; every remark states the hypothesis the print leaves unsaid; the table,
its JSON and the tour show the errors first; the entries that scored a reading the notes do not make are
withdrawn or rewritten; and every exception of ``robokit.errata`` is a ``RobokitError``."""

from __future__ import annotations

import inspect
import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from robokit import errata
from robokit.cli import main
from robokit.errata import chapter2, chapter3, chapter4, chapter5, chapter5_contacts, chapter6, chapter7
from robokit.errors import InvalidArgument, RobokitError

NOTES = Path(
    os.environ.get("ROBOKIT_NOTES", Path(__file__).resolve().parents[2].parent / "shared" / "course-notes.md")
)
CHAPTERS = (chapter2, chapter3, chapter4, chapter5, chapter5_contacts, chapter6, chapter7)
MODULE_OF = {id(e): module for module in CHAPTERS for e in module.ERRATA}
ERRORS = [e for e in errata.ERRATA if e.kind == "error"]
REMARKS = [e for e in errata.ERRATA if e.kind == "remark"]


@pytest.fixture(scope="module", params=(0, 20241119))
def results(request: pytest.FixtureRequest) -> list[errata.ErratumResult]:
    return errata.compute(request.param)


def test_every_entry_has_a_kind_and_both_kinds_occur() -> None:
    assert errata.KINDS == ("error", "remark")
    assert all(e.kind in errata.KINDS for e in errata.ERRATA)
    assert len(ERRORS) + len(REMARKS) == len(errata.ERRATA) and ERRORS and REMARKS
    # the counts are a tally of the table, whatever it holds (no snapshot of the numbers)
    per = errata.counts(errata.ERRATA)
    assert list(per) == sorted(per, key=int)
    for chapter, tally in per.items():
        for kind in errata.KINDS:
            in_chapter = [e for e in errata.ERRATA if e.section.split(".")[0] == chapter and e.kind == kind]
            assert tally[kind] == len(in_chapter), (chapter, kind)
    assert sum(t["error"] for t in per.values()) == len(ERRORS)
    summary = errata.summary_line(errata.ERRATA)
    assert summary.startswith(f"{len(ERRORS)} errors and {len(REMARKS)} remarks")


@pytest.mark.parametrize("erratum", ERRORS, ids=[f"{e.section} {e.title}" for e in ERRORS])
def test_each_error_evaluates_the_print_itself_against_an_independent_truth(erratum: errata.Erratum) -> None:
    module = MODULE_OF[id(erratum)]
    # what is evaluated: a transcription of the print (printed_*) that exists, or the claim as stated; never a
    # reading_* (what a statement would say under a stricter reading than the notes')
    names = re.findall(r"\b(printed_\w+)\b", erratum.evaluates)
    assert names or erratum.evaluates.startswith("the claim"), erratum.evaluates
    assert all(callable(getattr(module, name, None)) for name in names), names
    source = inspect.getsource(erratum.check)
    assert all(name in source for name in names), names  # the check runs the transcription it names
    assert "reading_" not in erratum.evaluates and "reading_" not in inspect.getsource(erratum.check)
    # the truth is independent of the print: it names no transcription of it
    assert erratum.truth.strip() and "printed_" not in erratum.truth
    sources = ("pin.", "Pinocchio", "Coal", "coal.", "scipy", "numpy", "SVD")
    assert any(source in erratum.truth for source in sources), erratum.truth
    assert not erratum.hypothesis


@pytest.mark.parametrize("erratum", REMARKS, ids=[f"{e.section} {e.title}" for e in REMARKS])
def test_each_remark_states_its_hypothesis(erratum: errata.Erratum) -> None:
    assert len(erratum.hypothesis.split()) >= 8, erratum.hypothesis
    assert not erratum.evaluates and not erratum.truth


def test_each_error_measures_a_disagreement_above_its_threshold(results: list[errata.ErratumResult]) -> None:
    for r in results:
        if r.kind == "error":  # the printed evaluation itself disagrees with the truth (finite, not a NaN)
            assert math.isfinite(r.printed_error) and r.printed_error > r.threshold, r.title
        assert r.confirmed, r.title


def test_an_erratum_is_validated() -> None:
    def make(**kw: object) -> errata.Erratum:
        base: dict[str, object] = dict(
            section="2.4",
            title="t",
            printed="p",
            corrected="c",
            explanation="e",
            metric="m",
            check=lambda _rng: (1.0, 0.0),
            threshold=0.1,
            tolerance=1e-9,
        )
        return errata.Erratum(**{**base, **kw})  # type: ignore[arg-type]

    assert make(kind="error", evaluates="printed_x", truth="pin.x").kind == "error"
    assert make(kind="remark", hypothesis="h").kind == "remark"
    with pytest.raises(InvalidArgument, match="kind"):
        make(kind="mistake", hypothesis="h")
    with pytest.raises(InvalidArgument, match="truth"):
        make(kind="error", evaluates="printed_x")
    with pytest.raises(InvalidArgument, match="hypothesis"):
        make(kind="remark")
    with pytest.raises(InvalidArgument, match="threshold"):
        make(kind="remark", hypothesis="h", threshold=1e-12)
    with pytest.raises(InvalidArgument):
        make(kind="remark", hypothesis="h", tolerance="0.5")


def test_the_cli_shows_the_errors_first(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "errata.json"
    assert main(["errata", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    table = out[: out.index("\n== ")]  # the table, before the details
    first_remark = min(table.index(e.title) for e in REMARKS)
    assert max(table.index(e.title) for e in ERRORS) < first_remark
    assert table.index(errata.GROUP_TITLES["error"]) < table.index(errata.GROUP_TITLES["remark"])
    details = out[out.index("\n== ") :]
    assert (
        details.index("[error]") < details.index("[remark]")
        and "[error]" not in details.split("[remark]", 1)[1]
    )
    assert errata.summary_line(errata.ERRATA) in out
    records = json.loads(path.read_text())
    kinds = [r["kind"] for r in records]
    assert kinds == ["error"] * len(ERRORS) + ["remark"] * len(REMARKS)
    for r in records:
        assert {"kind", "evaluates", "truth", "hypothesis"} <= set(r)
        assert (r["evaluates"] and r["truth"]) if r["kind"] == "error" else r["hypothesis"]


def test_the_tour_shows_the_errors_first() -> None:
    from robokit.tour import errata_chapter

    lines = errata_chapter().lines
    text = "\n".join(lines)
    assert text.index(errata.GROUP_TITLES["error"]) < text.index(errata.GROUP_TITLES["remark"])
    assert max(text.index(e.title) for e in ERRORS) < min(text.index(e.title) for e in REMARKS)
    assert "errors and" in lines[0] and "remarks" in lines[0]


# -- the eight entries of issue 11 that scored a reading the notes do not make --------------------------------


def _one(section: str, word: str) -> errata.Erratum:
    (e,) = [e for e in errata.ERRATA if e.section == section and word in e.title]
    return e


def test_the_eight_are_withdrawn_or_rewritten_as_remarks() -> None:
    # withdrawn: §2.6.1 ℝ³ × SO(3) (set equality printed right), §3.2.1 Q = ⨉ Qᵢ (follows from §3.1.1's
    # convention), §5 inverse dynamics (task-space inverse dynamics, §5.6)
    assert not [e for e in errata.ERRATA if e.section in ("3.2.1", "5")]
    assert [e.title for e in errata.ERRATA if e.section == "2.6.1"] == [_one("2.6.1", "E(3)").title]
    # rewritten as remarks, keeping what is genuinely loose in them
    assert _one("2.4", "ṘRᵀ").kind == "remark"
    stopping = _one("4.1", "‖Jᵀf‖ ≤ ε*")
    assert stopping.kind == "remark" and "q_l" not in stopping.printed + stopping.title
    assert _one("4.3.1", "α₁ ≫ α₂").kind == "remark"
    assert _one("5.1", "(5.1.3)").kind == "remark"
    assert _one("7.2.1", "penetration depth").kind == "remark"
    # and what is genuinely wrong in them is kept as an error of its own: the index slip that makes §4.1's
    # printed iteration step from the wrong iterate, and §5.2's "integrating over time" (forward dynamics)
    slip = _one("4.1", "q_l")
    assert slip.kind == "error" and "q_{k+1} = q_l ⊕ α p_k" in slip.printed
    assert "printed_manifold_iteration" in slip.evaluates and "q_k ⊕ α p_k" in slip.corrected
    rnea = _one("5.2", "RNEA")
    assert rnea.kind == "error" and "integrating the equations of motion over time" in rnea.printed
    assert rnea.evaluates.startswith("the claim") and "pin.rnea" in rnea.truth


def test_the_gains_of_5_6_are_an_error_against_its_own_profile() -> None:
    # an earlier session's note: §5.6's objective ‖ë + K_p ė + K_v e‖ swaps the gains of its (5.6.2)
    gains = _one("5.6", "gains")
    assert gains.kind == "error" and "K_p ė + K_v e" in gains.printed and "K_v ė + K_p e" in gains.corrected
    assert "(5.6.2)" in gains.truth and "printed_task_space_acceleration" in gains.evaluates


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_the_rewritten_entries_quote_whole_sentences_of_the_notes() -> None:
    text = re.sub(r"\s+", " ", NOTES.read_text(encoding="utf-8"))
    for section, word, quote in (
        (
            "2.4",
            "ṘRᵀ",
            "The angular velocity of a body is a vector that describes the rotation of the body in space. It is "
            "defined as the derivative of the rotation matrix with respect to time. Angular velocity matrices "
            "are skew-symmetric matrices",
        ),
        (
            "4.1",
            "‖Jᵀf‖ ≤ ε*",
            "is a fixed precision we aim at achieving. This iterative method is known as the *Newton-Raphson* "
            "method.",
        ),
        ("4.1", "q_l", "If we work on a differential manifold, we can use instead:"),
        ("2.4", "nilpotent", "We can use the fact that any skew-symmetric matrix"),
        ("2.4", "R₀exp(Wt)", "is the solution of the differential equation"),
        ("5.6", "gains", "We can then solve the following optimization problem:"),
        (
            "7.2.2",
            "½",
            "Hence, we can formally rewrite the optimization problem as a Minimum Norm Point (MNP)",
        ),
        ("6.2.2", "SE(2)", "Let us consider the workspace"),
        (
            "4.3.1",
            "α₁ ≫ α₂",
            "resulting in a much higher α_1 than α_2 . This would lead to a numerically unstable problem, and "
            "the robot would likely not reach the target position.",
        ),
        (
            "5.1",
            "least only",
            "Almost all physical problems, from mechanics to relativity, follow the *least-action principle*.",
        ),
        (
            "5.2",
            "RNEA",
            "Conversely, the *inverse dynamics* problem consists in finding the forces applied to the robot "
            "given its motion.",
        ),
        (
            "7.2.1",
            "penetration depth",
            "If the minimum is zero, then the two objects are in contact. The solution to this problem is the "
            "contact point.",
        ),
    ):
        assert quote in text, quote
        printed = _one(section, word).printed
        plain = quote.replace("*", "").replace("α_1", "α₁").replace("α_2", "α₂").replace(" .", ".")
        first_sentence = plain.split(". ")[0]
        assert first_sentence.split(":")[0] in printed, (section, first_sentence)


# -- the error tree -------------------------------------------------------------------------------------------


def test_every_exception_of_errata_is_a_robokit_error() -> None:
    modules = (errata, *CHAPTERS)
    classes = [
        obj
        for module in modules
        for obj in vars(module).values()
        if inspect.isclass(obj)
        and issubclass(obj, BaseException)
        and obj.__module__.startswith("robokit.errata")
    ]
    assert errata.EmptySample in classes
    assert all(issubclass(cls, RobokitError) for cls in classes)


def test_a_leaf_has_no_children_is_a_typed_error() -> None:
    leaf = chapter7.TreeNode(np.zeros(3), np.ones(3), (0,))
    with pytest.raises(InvalidArgument, match="leaf"):
        _ = leaf.children
