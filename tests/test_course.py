"""The course map covers every section of the notes, and what it registers exists and is tested."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

from robokit import bench
from robokit.course import SECTIONS, course_map, format_map, resolve

ROOT = Path(__file__).parents[1]
NOTES = Path(os.environ.get("ROBOKIT_NOTES", ROOT.parent / "shared" / "course-notes.md"))


def notes_sections() -> list[tuple[str, str]]:
    """The numbered entries 2.2 … 8 of the notes' table of contents (``number<TAB>title<TAB>page``)."""
    toc = []
    for line in NOTES.read_text(encoding="utf-8").splitlines():
        if line.startswith("Abstract"):
            break
        m = re.match(r"^(\d+(?:\.\d+)*)\t(.+?)\t\d+$", line)
        if m:
            toc.append((m.group(1), m.group(2).strip()))
    return [(n, t) for n, t in toc if tuple(map(int, n.split("."))) >= (2, 2)]


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_every_section_of_the_notes_is_in_the_map() -> None:
    expected = notes_sections()
    assert len(expected) > 60
    assert list(SECTIONS) == expected


def test_map_lists_each_section_once_in_order() -> None:
    numbers = [e.section for e in course_map()]
    assert numbers == [n for n, _ in SECTIONS]
    assert len(set(numbers)) == len(numbers)
    assert {e.status for e in course_map()} <= {"done", "planned"}


DONE = [e for e in course_map() if e.status == "done"]


@pytest.mark.parametrize("entry", DONE, ids=lambda e: e.section)
def test_registered_code_exists_and_is_tested(entry) -> None:  # type: ignore[no-untyped-def]
    c = entry.coverage
    assert c.fast and c.tests and c.benchmark and c.example
    sources = ""
    for t in c.tests:
        path = ROOT / t
        assert path.exists(), f"§{entry.section}: test file {t} is missing"
        sources += path.read_text(encoding="utf-8")
    for dotted in (*c.fast, *c.textbook):
        assert callable(resolve(dotted)), dotted
        short = dotted.rsplit(".", 1)[1]
        assert re.search(rf"\b{re.escape(short)}\b", sources), (
            f"§{entry.section}: {dotted} has no test in {c.tests}"
        )
    for topic in c.benchmark:
        assert topic in bench.TOPICS
    for ex in c.example:
        assert (ROOT / ex).exists(), ex


def test_records_are_json() -> None:
    records = json.loads(json.dumps([e.record() for e in course_map()]))
    keys = {"section", "title", "status", "fast", "textbook", "tests", "benchmark", "example", "no_textbook"}
    assert all(set(r) == keys for r in records)
    assert all(
        isinstance(r[k], list) for r in records for k in ("fast", "textbook", "tests", "benchmark", "example")
    )


@pytest.mark.parametrize("entry", DONE, ids=lambda e: e.section)
def test_every_done_section_has_a_textbook_twin_or_says_why_not(entry) -> None:
    """Each section either names its numpy twins or states, in one sentence, why none is needed — never both."""
    c = entry.coverage
    assert bool(c.textbook) != bool(c.no_textbook), entry.section
    if c.no_textbook:
        assert c.no_textbook.startswith("no textbook twin is needed: ")
        assert c.no_textbook.count(". ") == 0  # one sentence


@pytest.mark.parametrize("section", ["7.1.1", "7.1.2"])
def test_bounding_volumes_state_why_they_have_no_textbook_twin(section: str) -> None:
    """§7.1.1–7.1.2: the fast bounding volumes are themselves numpy on the textbook support function, which the
    map says; the support function it names exists in the textbook layer."""
    entry = next(e for e in course_map() if e.section == section)
    assert not entry.coverage.textbook
    assert "robokit.textbook.collision.support" in entry.coverage.no_textbook
    assert callable(resolve("robokit.textbook.collision.support"))
    assert "textbook: none" in format_map([entry])


def test_dynamics_twins_share_names_with_the_fast_path() -> None:
    """§5.2: forward_dynamics is ABA in both layers; the naive O(n³) route has its own name."""
    entry = next(e for e in course_map() if e.section == "5.2")
    short = {n.rsplit(".", 1)[1] for n in entry.coverage.textbook}
    assert {"inverse_dynamics", "forward_dynamics", "forward_dynamics_naive", "joint_forces"} <= short
    assert "articulated_body" not in short


#: A citation key in a docstring: [Author 1999], [A, B, C 1999], [Author et al. 1999], [van den Author 1999],
#: optionally followed by a locator, [Author 2008, ch. 7], or several separated by "; ".
CITATION = re.compile(r"\[((?:[A-Z]|van |de )[^\[\]\n]*? (?:1[89]|20)\d\d[a-z]?)(?:, [^\[\]\n]*)?\]")


def test_every_cited_key_is_in_the_references() -> None:
    """Every short key cited anywhere in robokit/ has an entry ``**[key]**`` in docs/references.md."""
    references = (ROOT / "docs" / "references.md").read_text(encoding="utf-8")
    listed = set(re.findall(r"^- \*\*\[([^\]]+)\]\*\*", references, flags=re.M))
    cited: dict[str, str] = {}
    for path in sorted((ROOT / "robokit").rglob("*.py")):
        for group in CITATION.findall(path.read_text(encoding="utf-8")):
            for key in group.split("; "):  # [A 2017; B 2018] cites two
                cited.setdefault(key, str(path.relative_to(ROOT)))
    for key in ("Featherstone 2008", "Luh, Walker, Paul 1980", "Gilbert, Johnson, Keerthi 1988"):
        assert key in cited  # the regular expression does find the keys
    missing = {key: where for key, where in cited.items() if key not in listed}
    assert not missing, f"cited but not in docs/references.md: {missing}"
    stale = sorted(listed - set(cited))
    assert not stale, f"listed in docs/references.md but cited nowhere in robokit/: {stale}"


@pytest.mark.parametrize(
    ("module", "keys"),
    [
        (
            "robokit/textbook/dynamics.py",
            ["Luh, Walker, Paul 1980", "Walker, Orin 1982", "Featherstone 1983"],
        ),
        ("robokit/textbook/collision.py", ["Gilbert, Johnson, Keerthi 1988", "van den Bergen 2001"]),
        ("robokit/textbook/collision.py", ["Frank, Wolfe 1956"]),
    ],
)
def test_named_algorithms_cite_their_original_papers(module: str, keys: list[str]) -> None:
    text = (ROOT / module).read_text(encoding="utf-8")
    for key in keys:
        assert f"[{key}" in text, (module, key)


def test_textbook_dynamics_cites_the_numbered_equation_of_motion() -> None:
    """(5.1.3), the notes' only numbered equation of §5.1–5.2, is cited where the textbook writes it."""
    from robokit.textbook import dynamics as td

    for fn in (td.inverse_dynamics, td.forward_dynamics, td.mass_matrix, td.coriolis_matrix):
        assert "(5.1.3)" in (fn.__doc__ or ""), fn.__name__
