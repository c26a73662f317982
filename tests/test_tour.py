"""The tour runs headless, prints every chapter, and writes index.html with one self-contained page per scene."""

from __future__ import annotations

import re
from pathlib import Path

from robokit.tour import run_tour


def test_tour_writes_the_pages(tmp_path: Path) -> None:
    out: list[str] = []
    assert run_tour(str(tmp_path / "tour"), quick=True, echo=out.append) == 0
    text = "\n".join(out)
    for heading in ("Chapter 2", "Chapter 3", "Errata"):
        assert heading in text
    assert "nan " not in text.replace("printed       nan", "")  # only a printed formula may produce NaN
    index = (tmp_path / "tour" / "index.html").read_text(encoding="utf-8")
    pages = re.findall(r"<iframe src='([^']+)'", index)
    assert len(pages) >= 2
    for page in pages:
        html = (tmp_path / "tour" / page).read_text(encoding="utf-8")
        assert len(html) > 10_000 and "<script" in html  # a self-contained Meshcat page
