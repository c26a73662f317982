"""The tour runs headless, prints every chapter, and writes index.html with one self-contained page per scene."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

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


def test_serve_keeps_live_viewers_until_terminated() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "robokit", "tour", "--serve", "--quick"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        stdin=subprocess.DEVNULL,
    )
    urls: list[str] = []
    with proc:
        try:
            deadline = time.monotonic() + 60
            assert proc.stdout is not None
            while time.monotonic() < deadline:
                line = proc.stdout.readline()
                urls += re.findall(r"(http://127\.0\.0\.1:\d+/static/)", line)
                if "Live viewers are open" in line or not line:
                    break
            assert len(urls) >= 2
            for url in urls:
                with urllib.request.urlopen(url, timeout=5) as page:
                    assert page.status == 200
            proc.send_signal(signal.SIGTERM)
            assert proc.wait(timeout=20) == 0
        finally:
            if proc.poll() is None:  # a failed assertion above: end the tour we started
                proc.kill()
    for url in urls:  # the servers ended with the tour
        with pytest.raises(urllib.error.URLError):
            urllib.request.urlopen(url, timeout=2)
