"""Errata of the course notes, found by computation (Chapters 2, 3, 4, 5 (§5–5.2) and 7, with §6.2).

Each printed formula of the notes is transcribed as printed (``printed_<thing>`` in :mod:`.chapter2`,
:mod:`.chapter3`, :mod:`.chapter4`, :mod:`.chapter5` and :mod:`.chapter7`) and evaluated against Pinocchio or
Coal (the ground truth), or against ``scipy``, exact geometry, closed forms or finite differences where that
is the truth, on random and near-singular inputs.
Where the printed formula and the truth disagree, the textbook layer (:mod:`robokit.textbook`) keeps the
corrected formula, and an :class:`Erratum` here records both, with a ``check`` that measures the error of each
on the same inputs.
Claims of the text that a computation shows false (not only formulas) are errata too: for those, the printed
error is the measured violation of the claim and the corrected error that of the corrected statement.

Nothing is hard-coded but the formulas: every number is measured when :func:`compute` runs. A printed error is
NaN only when the printed formula itself returned NaN on some input (e.g. 0/0 at angle π); a check whose sample
came out empty measured nothing, and :func:`compute` raises :class:`EmptySample` for it rather than report it.

- :class:`Erratum`        one mistake: where, what is printed, the correction, and the ``check``.
- :class:`ErratumResult`  an erratum with the errors measured on one run, and whether it is ``confirmed``.
- :func:`max_error`, :func:`min_error`  the reductions the checks use (NaN-propagating; empty raises).
- :class:`EmptySample`    raised when a check's sample is empty (a check that tested nothing).
- :data:`ERRATA`          all errata of Chapters 2, 3, 4, 5 (§5–5.2) and 7 (with §6.2), sorted by section.
- :func:`compute`         runs every check with a seeded generator; :func:`to_records` (JSON-ready dicts);
  :func:`format_table` (the plain-text table of the CLI).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import SupportsFloat

import numpy as np

__all__ = [
    "ERRATA",
    "EmptySample",
    "Erratum",
    "ErratumResult",
    "compute",
    "format_table",
    "max_error",
    "min_error",
    "to_records",
]


@dataclass(frozen=True)
class Erratum:
    """One mistake of the notes and the computation that shows it.

    Attributes:
        section: section of the notes, e.g. ``"2.4"``.
        title: short title.
        printed: the formula or claim as printed (plain text / unicode).
        corrected: the correction.
        explanation: one or two sentences: what goes wrong, where.
        metric: what the two errors measure (inputs, norm, ground truth).
        check: ``check(rng) -> (printed_error, corrected_error)``, measured on inputs drawn from ``rng``.
        threshold: the erratum is confirmed when printed_error > threshold (or is NaN, which only means that
            the printed formula returned NaN on some input: an empty sample raises :class:`EmptySample`) ...
        tolerance: ... and corrected_error < tolerance.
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


@dataclass(frozen=True)
class ErratumResult:
    """An :class:`Erratum` (without its check) with the errors measured on one run."""

    section: str
    title: str
    printed: str
    corrected: str
    explanation: str
    metric: str
    threshold: float
    tolerance: float
    printed_error: float
    corrected_error: float
    confirmed: bool


class EmptySample(RuntimeError):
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


from robokit.errata import chapter2, chapter3, chapter4, chapter5, chapter7  # noqa: E402  (the chapters import Erratum from here)

#: Every erratum of Chapters 2, 3, 4, 5 (§5–5.2) and 7 (with §6.2), sorted by section (stable: a section
#: keeps its printed order).
ERRATA: tuple[Erratum, ...] = tuple(
    sorted(
        (*chapter2.ERRATA, *chapter3.ERRATA, *chapter4.ERRATA, *chapter5.ERRATA, *chapter7.ERRATA),
        key=lambda e: _section_key(e.section),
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
                printed=erratum.printed,
                corrected=erratum.corrected,
                explanation=erratum.explanation,
                metric=erratum.metric,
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

    Keys: section, title, printed, corrected, explanation, metric, threshold, tolerance, printed_error,
    corrected_error, confirmed.
    """
    return [
        {
            "section": r.section,
            "title": r.title,
            "printed": r.printed,
            "corrected": r.corrected,
            "explanation": r.explanation,
            "metric": r.metric,
            "threshold": _json_float(r.threshold),
            "tolerance": _json_float(r.tolerance),
            "printed_error": _json_float(r.printed_error),
            "corrected_error": _json_float(r.corrected_error),
            "confirmed": r.confirmed,
        }
        for r in results
    ]


def _fmt(x: float) -> str:
    return f"{x:.2e}" if math.isfinite(x) else str(x)


def format_table(results: Iterable[ErratumResult]) -> str:
    """A plain-text table: section / title / printed error / corrected error, then each explanation."""
    results = list(results)
    head = ("section", "title", "printed error", "corrected error", "")
    rows = [
        (
            r.section,
            r.title,
            _fmt(r.printed_error),
            _fmt(r.corrected_error),
            "" if r.confirmed else "NOT CONFIRMED",
        )
        for r in results
    ]
    widths = [max(len(row[i]) for row in (head, *rows)) for i in range(4)]

    def line(row: tuple[str, ...]) -> str:
        cells = [
            row[0].ljust(widths[0]),
            row[1].ljust(widths[1]),
            row[2].rjust(widths[2]),
            row[3].rjust(widths[3]),
        ]
        return "  ".join(cells + ([row[4]] if row[4] else [])).rstrip()

    out = [line(head), "  ".join("-" * w for w in widths)]
    out += [line(row) for row in rows]
    out.append("")
    for r in results:
        out.append(f"§{r.section} {r.title}")
        out.append(f"  printed:   {r.printed}")
        out.append(f"  corrected: {r.corrected}")
        out.append(f"  {r.explanation}")
        out.append(f"  measured:  {r.metric}")
        out.append(f"  confirmed when printed error > {r.threshold:g} and corrected error < {r.tolerance:g}")
    return "\n".join(out)
