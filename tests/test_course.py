"""The course map covers every section of the notes, and what it registers exists and is tested."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

from robokit import bench
from robokit.course import SECTIONS, course_map, resolve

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
    keys = {"section", "title", "status", "fast", "textbook", "tests", "benchmark", "example"}
    assert all(set(r) == keys for r in records)
    assert all(
        isinstance(r[k], list) for r in records for k in ("fast", "textbook", "tests", "benchmark", "example")
    )
