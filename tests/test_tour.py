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

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image as PILImage

from robokit import load
from robokit.tour import chapter5, run_tour

_NUMBER = r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"


def _chapter(text: str, heading: str) -> str:
    """The printed lines of one chapter (from its heading to the next one)."""
    return text.split(f"=== {heading}")[1].split("\n===")[0]


def _check_chapter5(text: str, out: Path, index: str) -> None:
    """Chapter 5's lines carry numbers computed in the run; its energy plots are valid PNGs in the page."""
    ch5 = _chapter(text, "Chapter 5")
    residual = float(re.search(r"max \|τ − RNEA\(q, q̇, ABA\(q, q̇, τ\)\)\| = " + _NUMBER, ch5)[1])
    identity = float(re.search(r"max \|M q̈ \+ nle − τ\| = " + _NUMBER, ch5)[1])
    d_tau = float(re.search(r"max \|Δτ\| = " + _NUMBER, ch5)[1])
    d_acc = float(re.search(r"max \|Δq̈\| = " + _NUMBER, ch5)[1])
    assert all(0.0 <= x < 1e-9 for x in (residual, identity, d_tau, d_acc))  # fast = textbook, ABA = RNEA⁻¹
    assert re.search(r"\(nv = 9\)", ch5) and "nq = 4, nv = 2" in ch5 and "nq = nv = 7" in ch5
    assert (
        "Δt = 5 ms for 10 s (2000 steps" in ch5 and "Δt = 1 ms for 3 s:" in ch5 and "RK4 (3000 steps" in ch5
    )
    drifts = [float(x) for x in re.findall(r"max \|E − E₀\| = " + _NUMBER + " J", ch5)]
    euler_panda = float(re.search(r"semi-implicit Euler: " + _NUMBER + " J", ch5)[1])
    rk4_pendulum, euler_pendulum, rk4_panda = drifts
    assert 0.0 < rk4_pendulum < 1e-2 < euler_pendulum  # RK4 keeps E, Euler at the same step does not
    assert 0.0 < rk4_panda < 1e-3 < euler_panda
    seconds = [float(x) for x in re.findall(r"steps, " + _NUMBER + " s, ", ch5)]
    assert len(seconds) == 2 and all(s > 0.0 for s in seconds)  # the RK4 runs' wall-clock times (3 digits)
    assert "nan" not in ch5.lower()
    # the rods and the finger slides are described from the models, not from constants
    assert f"nv = 2: {chapter5._rods(load('planar_double_pendulum'))})" in ch5
    assert f"along their {chapter5._slides(load('panda'), chapter5.FINGERS)} slides" in ch5
    images = re.findall(r"<img src='([^']+)' alt='([^']+)'", index)
    names = {src for src, _ in images}
    assert {"ch5_double_pendulum_energy.png", "ch5_panda_energy.png"} <= names
    assert all(title for _, title in images)
    for src in names:
        with PILImage.open(out / src) as png:
            assert png.format == "PNG" and png.size[0] >= 600 and png.size[1] >= 400
            png.verify()
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]  # written atomically


def test_tour_writes_the_pages(tmp_path: Path) -> None:
    out: list[str] = []
    assert run_tour(str(tmp_path / "tour"), quick=True, echo=out.append) == 0
    text = "\n".join(out)
    for heading in ("Chapter 2", "Chapter 3", "Chapter 5", "Chapter 7", "Errata"):
        assert heading in text
    assert text.index("Chapter 3") < text.index("Chapter 5") < text.index("Chapter 7")
    assert "nan " not in text.replace("printed       nan", "")  # only a printed formula may produce NaN
    index = (tmp_path / "tour" / "index.html").read_text(encoding="utf-8")
    pages = re.findall(r"<iframe src='([^']+)'", index)
    assert len(pages) >= 2
    assert {"ch5_double_pendulum.html", "ch5_panda_fall.html"} <= set(pages)
    _check_chapter5(text, tmp_path / "tour", index)
    for page in pages:
        html = (tmp_path / "tour" / page).read_text(encoding="utf-8")
        assert len(html) > 10_000 and "<script" in html  # a self-contained Meshcat page


def test_chapter5_reads_rods_and_slides_from_the_model() -> None:
    pendulum = load("planar_double_pendulum")
    assert chapter5._rods(pendulum) == "two 1 kg, 1 m rods"
    pendulum.model.inertias[2] = pin.Inertia(2.5, np.array([0.0, 0.0, -0.3]), 0.01 * np.eye(3))
    tip = pendulum.model.frames[pendulum.frame_id("tip")]
    tip.placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.6]))
    pendulum.model.frames[pendulum.frame_id("tip")] = tip
    assert chapter5._rods(pendulum) == "a 1 kg, 1 m rod and a 2.5 kg, 0.6 m rod"
    panda = load("panda")
    assert chapter5._slides(panda, chapter5.FINGERS) == "4 cm"
    upper = panda.model.upperPositionLimit.copy()
    upper[panda.model.joints[panda.joint_id(chapter5.FINGERS[1])].idx_q] = 0.05
    panda.model.upperPositionLimit = upper
    assert chapter5._slides(panda, chapter5.FINGERS) == "4 and 5 cm"


def test_serve_keeps_live_viewers_until_terminated(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "robokit", "tour", "--serve", "--quick", "--out", str(tmp_path)],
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
            # the images are written (not served): the energy plots of Chapter 5
            assert {"ch5_double_pendulum_energy.png", "ch5_panda_energy.png"} <= {
                p.name for p in tmp_path.iterdir()
            }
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
