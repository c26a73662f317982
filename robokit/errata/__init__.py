"""Errata of the course notes, found by computation (Chapters 2, 3, 4, 5 (§5–5.6), 6 and 7).

Each printed formula of the notes is transcribed as printed (``printed_<thing>`` in :mod:`.chapter2`,
:mod:`.chapter3`, :mod:`.chapter4`, :mod:`.chapter5` (§5–5.2), :mod:`.chapter5_contacts` (§5.3–5.6),
:mod:`.chapter6` (§6.1, §6.3, §6.4) and :mod:`.chapter7` (with §6.2)) and evaluated against Pinocchio or Coal
(the ground truth), or against ``scipy``, exact geometry, closed forms or finite differences where that is the
truth, on random and near-singular inputs. Where the printed formula and the truth disagree, the textbook layer
(:mod:`robokit.textbook`) keeps the corrected formula, and an :class:`Erratum` here records both, with a
``check`` that measures the error of each on the same inputs.

Every entry has a ``kind``, read under the notes' most natural reading:

- ``"error"``: the printed formula or claim is wrong (a wrong formula, sign, factor, a missing transpose or
  term, a false statement). Its ``evaluates`` says what of the print the check runs as printed, its ``truth``
  the independent ground truth it is compared with; the printed error is their measured disagreement.
- ``"remark"``: the print is true but imprecise (a missing hypothesis, a numerical hazard, a terminology
  slip). Its ``hypothesis`` states what the print leaves unsaid; the printed error measures what goes wrong
  where that hypothesis fails, the corrected error that the stated correction holds.

:data:`ERRATA` lists the errors first, then the remarks, each group by section; ``robokit errata`` and the tour
show the two groups apart.

Nothing is hard-coded but the formulas: every number is measured when :func:`compute` runs. A printed error is
NaN only when the printed formula itself returned NaN on some input (e.g. 0/0 at angle π); a check whose sample
came out empty measured nothing, and :func:`compute` raises :class:`EmptySample` for it rather than report it.

- :class:`Erratum`        one entry: where, its kind, what is printed, the correction, and the ``check``.
- :class:`ErratumResult`  an entry with the errors measured on one run, and whether it is ``confirmed``.
- :func:`max_error`, :func:`min_error`  the reductions the checks use (NaN-propagating; empty raises).
- :class:`EmptySample`    raised when a check's sample is empty (a check that tested nothing).
- :data:`ERRATA`          all entries of Chapters 2, 3, 4, 5 (§5–5.6), 6 and 7: errors, then remarks.
- :func:`compute`         runs every check with a seeded generator; :func:`to_records` (JSON-ready dicts);
  :func:`format_table` (the plain-text table of the CLI); :func:`counts` (errors and remarks per chapter).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import SupportsFloat

import numpy as np

from robokit import _validate
from robokit.errors import InvalidArgument, RobokitError

__all__ = [
    "ERRATA",
    "GROUP_TITLES",
    "KINDS",
    "EmptySample",
    "Erratum",
    "ErratumResult",
    "compute",
    "counts",
    "format_table",
    "max_error",
    "min_error",
    "summary_line",
    "to_records",
]


#: The two kinds of entry, in the order they are shown.
KINDS: tuple[str, ...] = ("error", "remark")


@dataclass(frozen=True)
class Erratum:
    """One entry of the table: a mistake (``kind="error"``) or an imprecision (``kind="remark"``) of the notes,
    and the computation that shows it.

    Attributes:
        section: section of the notes, e.g. ``"2.4"``.
        title: short title.
        printed: the formula or claim as printed (plain text / unicode), the whole sentence.
        corrected: the correction.
        explanation: one or two sentences: what goes wrong, where.
        metric: what the two errors measure (inputs, norm, ground truth).
        check: ``check(rng) -> (printed_error, corrected_error)``, measured on inputs drawn from ``rng``.
        threshold: the entry is confirmed when printed_error > threshold (or is NaN, which only means that
            the printed formula returned NaN on some input: an empty sample raises :class:`EmptySample`) ...
        tolerance: ... and corrected_error < tolerance.
        kind: ``"error"`` (the print is wrong) or ``"remark"`` (true but imprecise).
        evaluates: for an error, what of the print the check evaluates as printed: the transcription
            (``printed_<thing>`` of the chapter module) or the claim, and on what.
        truth: for an error, the independent ground truth it is compared with.
        hypothesis: for a remark, the hypothesis (or the numerical condition, or the term) that the print
            leaves unstated and under which it is right.

    Raises:
        InvalidArgument: ``kind`` is not one of :data:`KINDS`; an error without ``evaluates`` or ``truth``; a
            remark without ``hypothesis``; ``threshold`` ≤ ``tolerance`` or ``tolerance`` ≤ 0.
    """

    section: str
    title: str
    printed: str
    corrected: str
    explanation: str
    metric: str
    check: Callable[[np.random.Generator], tuple[float, float]]
    threshold: float
    tolerance: float
    kind: str
    evaluates: str = ""
    truth: str = ""
    hypothesis: str = ""

    def __post_init__(self) -> None:
        what = f"erratum §{self.section} “{self.title}”"
        _validate.choice(self.kind, KINDS, f"{what}: kind")
        tolerance = _validate.scalar(self.tolerance, f"{what}: tolerance", positive=True)
        threshold = _validate.scalar(self.threshold, f"{what}: threshold", positive=True)
        if threshold <= tolerance:
            raise InvalidArgument(f"{what}: threshold {threshold:g} must exceed tolerance {tolerance:g}")
        if self.kind == "error" and not (self.evaluates.strip() and self.truth.strip()):
            raise InvalidArgument(
                f"{what}: an error says what it evaluates as printed and against what truth"
            )
        if self.kind == "remark" and not self.hypothesis.strip():
            raise InvalidArgument(f"{what}: a remark states the hypothesis the print leaves unsaid")


@dataclass(frozen=True)
class ErratumResult:
    """An :class:`Erratum` (without its check) with the errors measured on one run."""

    section: str
    title: str
    kind: str
    printed: str
    corrected: str
    explanation: str
    metric: str
    evaluates: str
    truth: str
    hypothesis: str
    threshold: float
    tolerance: float
    printed_error: float
    corrected_error: float
    confirmed: bool


class EmptySample(RobokitError, RuntimeError):
    """A check's sample came out empty: it measured nothing, so it can confirm nothing.

    :func:`max_error` and :func:`min_error` raise it; :func:`compute` re-raises it naming the erratum.
    """


def _values(values: Iterable[SupportsFloat], what: str) -> np.ndarray:
    arr = np.asarray([float(x) for x in values], dtype=float)
    if arr.size == 0:
        raise EmptySample(f"empty sample ({what}): the check measured nothing")
    return arr


def max_error(values: Iterable[SupportsFloat], what: str = "errors") -> float:
    """The largest of ``values``; NaN if any value is NaN (a formula that returned NaN is not "small").

    Raises:
        EmptySample: ``values`` is empty (``what`` names the sample in the message).
    """
    arr = _values(values, what)
    return math.nan if np.isnan(arr).any() else float(arr.max())


def min_error(values: Iterable[SupportsFloat], what: str = "errors") -> float:
    """The smallest of ``values``; NaN if any value is NaN.

    Raises:
        EmptySample: ``values`` is empty (``what`` names the sample in the message).
    """
    arr = _values(values, what)
    return math.nan if np.isnan(arr).any() else float(arr.min())


def _section_key(section: str) -> tuple[int, ...]:
    return tuple(int(part) for part in section.split("."))


from robokit.errata import (  # noqa: E402  (the chapters import Erratum from here)
    chapter2,
    chapter3,
    chapter4,
    chapter5,
    chapter5_contacts,
    chapter6,
    chapter7,
)


def _order(erratum: Erratum) -> tuple[int, tuple[int, ...]]:
    return KINDS.index(erratum.kind), _section_key(erratum.section)


#: Every entry of Chapters 2, 3, 4, 5 (§5–5.6), 6 and 7: the errors first, then the remarks, each
#: group sorted by section (stable: a section keeps its printed order).
ERRATA: tuple[Erratum, ...] = tuple(
    sorted(
        (
            *chapter2.ERRATA,
            *chapter3.ERRATA,
            *chapter4.ERRATA,
            *chapter5.ERRATA,
            *chapter5_contacts.ERRATA,
            *chapter6.ERRATA,
            *chapter7.ERRATA,
        ),
        key=_order,
    )
)


def _confirmed(erratum: Erratum, printed_error: float, corrected_error: float) -> bool:
    # NaN printed: the printed formula returned NaN on some input (an empty sample never gets here: it raises)
    printed_wrong = math.isnan(printed_error) or printed_error > erratum.threshold
    return bool(printed_wrong and corrected_error < erratum.tolerance)


def compute(rng: int | np.random.Generator | None = 0) -> list[ErratumResult]:
    """Run the check of every erratum of :data:`ERRATA` and return the measured errors.

    Args:
        rng: seed or generator. Each erratum gets its own child generator (``Generator.spawn``), so its inputs
            do not depend on the other errata; a fixed seed gives the same results on every run.

    Raises:
        EmptySample: the sample of some erratum's check came out empty (the message names the erratum).
    """
    gen = np.random.default_rng(rng)
    results = []
    for erratum, child in zip(ERRATA, gen.spawn(len(ERRATA)), strict=True):
        try:
            printed_error, corrected_error = (float(x) for x in erratum.check(child))
        except EmptySample as exc:
            raise EmptySample(f"erratum §{erratum.section} “{erratum.title}”: {exc}") from exc
        results.append(
            ErratumResult(
                section=erratum.section,
                title=erratum.title,
                kind=erratum.kind,
                printed=erratum.printed,
                corrected=erratum.corrected,
                explanation=erratum.explanation,
                metric=erratum.metric,
                evaluates=erratum.evaluates,
                truth=erratum.truth,
                hypothesis=erratum.hypothesis,
                threshold=erratum.threshold,
                tolerance=erratum.tolerance,
                printed_error=printed_error,
                corrected_error=corrected_error,
                confirmed=_confirmed(erratum, printed_error, corrected_error),
            )
        )
    return results


def _json_float(x: float) -> float | str:
    """A float for JSON: finite values as is, non-finite ones as the strings "inf", "-inf", "nan"."""
    return x if math.isfinite(x) else str(x)


def to_records(results: Iterable[ErratumResult]) -> list[dict[str, object]]:
    """The results as JSON-serialisable dicts (non-finite errors become the strings "inf" / "nan").

    Keys: section, title, kind ("error" or "remark"), printed, corrected, explanation, metric, evaluates and
    truth (errors; "" for a remark), hypothesis (remarks; "" for an error), threshold, tolerance,
    printed_error, corrected_error, confirmed. The order is that of ``results`` (for :func:`compute`: the
    errors first, then the remarks).
    """
    return [
        {
            "section": r.section,
            "title": r.title,
            "kind": r.kind,
            "printed": r.printed,
            "corrected": r.corrected,
            "explanation": r.explanation,
            "metric": r.metric,
            "evaluates": r.evaluates,
            "truth": r.truth,
            "hypothesis": r.hypothesis,
            "threshold": _json_float(r.threshold),
            "tolerance": _json_float(r.tolerance),
            "printed_error": _json_float(r.printed_error),
            "corrected_error": _json_float(r.corrected_error),
            "confirmed": r.confirmed,
        }
        for r in results
    ]


def counts(results: Iterable[ErratumResult | Erratum]) -> dict[str, dict[str, int]]:
    """The number of errors and remarks per chapter: ``{"2": {"error": 8, "remark": 9}, ...}`` (chapters in
    order; §6.2 counts as chapter 6)."""
    out: dict[str, dict[str, int]] = {}
    for r in sorted(results, key=lambda r: _section_key(r.section)):
        chapter = out.setdefault(r.section.split(".")[0], dict.fromkeys(KINDS, 0))
        chapter[r.kind] += 1
    return out


def _fmt(x: float) -> str:
    return f"{x:.2e}" if math.isfinite(x) else str(x)


#: The heading of each group in the table and the tour.
GROUP_TITLES = {
    "error": "errors: the printed formula or claim is wrong",
    "remark": "remarks: true as printed, but a hypothesis, a numerical hazard or a term is missing",
}


def _groups(results: Iterable[ErratumResult]) -> list[tuple[str, list[ErratumResult]]]:
    """The results split by kind, errors first (each group keeps its order)."""
    results = list(results)
    return [(kind, [r for r in results if r.kind == kind]) for kind in KINDS]


def summary_line(results: Iterable[ErratumResult | Erratum]) -> str:
    """E.g. "18 errors and 21 remarks (chapter 2: 8 + 9, chapter 3: ...)"."""
    per = counts(results)
    errors = sum(c["error"] for c in per.values())
    remarks = sum(c["remark"] for c in per.values())
    chapters = ", ".join(f"chapter {ch}: {c['error']} + {c['remark']}" for ch, c in per.items())
    return f"{errors} errors and {remarks} remarks (errors + remarks per chapter: {chapters})"


def format_table(results: Iterable[ErratumResult]) -> str:
    """A plain-text table in two groups, the errors first, then the remarks: section / title / printed error /
    corrected error; then each entry's details (the errors' first), and the counts per chapter."""
    results = list(results)
    head = ("section", "title", "printed error", "corrected error", "")

    def row(r: ErratumResult) -> tuple[str, ...]:
        return (
            r.section,
            r.title,
            _fmt(r.printed_error),
            _fmt(r.corrected_error),
            "" if r.confirmed else "NOT CONFIRMED",
        )

    rows = [row(r) for r in results]
    widths = [max(len(x[i]) for x in (head, *rows)) for i in range(4)]

    def line(cells: tuple[str, ...]) -> str:
        parts = [
            cells[0].ljust(widths[0]),
            cells[1].ljust(widths[1]),
            cells[2].rjust(widths[2]),
            cells[3].rjust(widths[3]),
        ]
        return "  ".join(parts + ([cells[4]] if cells[4] else [])).rstrip()

    groups = [(kind, group) for kind, group in _groups(results) if group]
    out = [line(head), "  ".join("-" * w for w in widths)]
    for kind, group in groups:
        out.append(f"{len(group)} {GROUP_TITLES[kind]}")
        out += [line(row(r)) for r in group]
    out.append(summary_line(results))
    for kind, group in groups:
        out += ["", f"== {len(group)} {GROUP_TITLES[kind]}"]
        for r in group:
            out.append(f"§{r.section} [{r.kind}] {r.title}")
            out.append(f"  printed:    {r.printed}")
            out.append(f"  corrected:  {r.corrected}")
            out.append(f"  {r.explanation}")
            if r.kind == "error":
                out.append(f"  evaluates:  {r.evaluates}")
                out.append(f"  truth:      {r.truth}")
            else:
                out.append(f"  hypothesis: {r.hypothesis}")
            out.append(f"  measured:   {r.metric}")
            out.append(
                f"  confirmed when printed error > {r.threshold:g} and corrected error < {r.tolerance:g}"
            )
    return "\n".join(out)
