"""The tour runs headless, prints every chapter, and writes index.html with one self-contained page per scene."""

from __future__ import annotations

import itertools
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
from robokit.robot import PANDA_FINGERS
from robokit.tour import chapter4, chapter5, run_tour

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
    assert f"along their {chapter5._slides(load('panda'), PANDA_FINGERS)} slides" in ch5
    images = re.findall(r"<img src='([^']+)' alt='([^']+)'", index)
    names = {src for src, _ in images}
    assert {"ch5_double_pendulum_energy.png", "ch5_panda_energy.png"} <= names
    assert all(title for _, title in images)
    for src in names:
        with PILImage.open(out / src) as png:
            assert png.format == "PNG" and png.size[0] >= 600 and png.size[1] >= 400
            png.verify()
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]  # written atomically


def _floats(pattern: str, text: str) -> list[float]:
    match = re.search(pattern, text)
    assert match, pattern
    return [float(x) for x in match.groups()]


def _scene_commands(html: str) -> list[dict]:
    """The Meshcat commands embedded in a static page (base64 + msgpack), in page order."""
    import base64

    import umsgpack

    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _line_vertices(commands: list[dict], path: str) -> tuple[str, np.ndarray]:
    """(three.js type, (N, 3) float32 vertices) of the last line object set at ``path``."""
    obj = [c["object"] for c in commands if c["type"] == "set_object" and c["path"] == path][-1]
    array = obj["geometries"][0]["data"]["attributes"]["position"]["array"]
    return obj["object"]["type"], np.frombuffer(array.data, dtype="<f4").reshape(-1, 3).astype(float)


def _check_chapter4(text: str, out: Path, index: str) -> None:
    """Chapter 4's lines carry numbers computed in the run, consistent with the theory they quote; its plots
    are valid PNGs and its circle scene draws the target circle and the hand's trace."""
    ch4 = _chapter(text, "Chapter 4")
    n = chapter4.RANDOM_STARTS
    # (a) IK: a success within the tolerances and the limits, from q0 and from every random start
    pos, rot = _floats(
        r"from q0: success True \(converged\), position error (\S+) m, rotation error (\S+) rad", ch4
    )
    assert 0.0 <= pos <= 1e-4 and 0.0 <= rot <= 1e-3
    iterations, restarts, ms, margin = _floats(
        r"(\d+) iterations, (\d+) restarts, (\S+) ms \(\w+ search\); smallest margin to a joint limit (\S+) rad",
        ch4,
    )
    assert iterations >= 1 and restarts >= 0 and ms > 0.0 and margin >= 0.0
    assert f"{n}/{n} successes within the limits" in ch4
    target = chapter4.target_pose(load("panda", locked_joints=PANDA_FINGERS))
    assert "p* = ({:.3f}, {:.3f}, {:.3f}) m".format(*target.translation) in ch4
    converged, outside, excess, wrapped = _floats(
        r"same starts: (\d+)/\d+ reach ‖f‖ ≤ 1e-10, but (\d+) of them end beyond a joint limit \(by up to "
        r"(\S+) rad\), (\d+) even with",
        ch4,
    )
    assert 0 <= wrapped <= outside <= converged <= n and (excess > 0.0) == (outside > 0)
    # (b) tracking: the initial error decays at the rate λ, then stays near ‖a*‖Δt/2λ; without v* it lags
    t_reach, t_pred = _floats(
        r"falls below 0.0001 m at t = (\S+) s \(ė = −λe: ln\(e₀/0.0001\)/λ = (\S+) s\)", ch4
    )
    assert abs(t_reach - t_pred) < 0.05
    settled, steady = _floats(r"max position error (\S+) m \(‖a\*‖Δt/2λ = (\S+) m\)", ch4)
    assert 0.0 < settled < 1e-4 and 0.5 < settled / steady < 2.0
    assert re.search(r"max rotation error \S+ rad; success True", ch4)
    lagging, lag = _floats(r"median position error (\S+) m \(the lag ‖v\*‖/λ = (\S+) m\); success False", ch4)
    assert 0.9 < lagging / lag < 1.1
    trace, circumference = _floats(r"the hand's trace: (\S+) m \(the circle: (\S+) m\)", ch4)
    assert (
        circumference == pytest.approx(2 * np.pi * chapter4.CIRCLE_RADIUS, abs=1e-3) and trace > circumference
    )
    # (c) priority: weights only shrink the top task's error like α₂/α₁; strict keeps it, the QP keeps the limits
    weighted = [float(x) for x in re.findall(r"α₁/α₂ = \d+: (\S+) m", ch4)]
    assert len(weighted) == len(chapter4.RATIOS)
    assert all(3.0 < a / b < 30.0 for a, b in itertools.pairwise(weighted))
    strict_max, strict_end, beyond = _floats(
        r"max error (\S+) m, at the end (\S+) m; but panda_joint6 ends (\S+) rad beyond its limit", ch4
    )
    assert strict_end < min(weighted) / 10 and strict_max < 1e-3 and beyond > 0.1
    hqp_max, hqp_excess = _floats(
        r"QP \(ProxSuite, limits as bounds\): max error (\S+) m, largest excess beyond a limit (\S+) rad", ch4
    )
    assert hqp_max < 1e-3 and hqp_excess == 0.0
    assert "nan" not in ch4.lower()
    images = set(re.findall(r"<img src='([^']+)'", index))
    assert {"ch4_tracking_error.png", "ch4_priority.png"} <= images
    for src in ("ch4_tracking_error.png", "ch4_priority.png"):
        with PILImage.open(out / src) as png:
            assert png.format == "PNG" and png.size[0] >= 600 and png.size[1] >= 400
            png.verify()
    # the circle scene: the desired circle (closed, every vertex at r from the centre, in the plane x = cst)
    # and the hand's trace, one vertex per tracking sample
    commands = _scene_commands((out / "ch4_circle.html").read_text(encoding="utf-8"))
    kind, circle = _line_vertices(commands, "/meshcat/robokit/paths/target_circle")
    assert kind == "LineLoop" and len(circle) > 100
    centre = circle.mean(axis=0)
    np.testing.assert_allclose(np.linalg.norm(circle - centre, axis=1), chapter4.CIRCLE_RADIUS, atol=2e-3)
    np.testing.assert_allclose(circle[:, 0], circle[0, 0], atol=1e-6)
    kind, hand = _line_vertices(commands, "/meshcat/robokit/paths/hand_trace")
    assert kind == "Line" and len(hand) == len(circle)
    assert np.linalg.norm(hand[0] - circle[0]) == pytest.approx(chapter4.CIRCLE_OFFSET, abs=1e-4)
    assert np.max(np.linalg.norm(hand[len(hand) // 2 :] - circle[len(hand) // 2 :], axis=1)) < 1e-3


def test_tour_writes_the_pages(tmp_path: Path) -> None:
    out: list[str] = []
    assert run_tour(str(tmp_path / "tour"), quick=True, echo=out.append) == 0
    text = "\n".join(out)
    for heading in ("Chapter 2", "Chapter 3", "Chapter 4", "Chapter 5", "Chapter 7", "Errata"):
        assert heading in text
    assert (
        text.index("Chapter 3") < text.index("Chapter 4") < text.index("Chapter 5") < text.index("Chapter 7")
    )
    assert "nan " not in text.replace("printed       nan", "")  # only a printed formula may produce NaN
    index = (tmp_path / "tour" / "index.html").read_text(encoding="utf-8")
    pages = re.findall(r"<iframe src='([^']+)'", index)
    assert len(pages) >= 2
    assert {"ch5_double_pendulum.html", "ch5_panda_fall.html"} <= set(pages)
    assert {"ch4_ik_target.html", "ch4_circle.html", "ch4_priority.html"} <= set(pages)
    _check_chapter4(text, tmp_path / "tour", index)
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
    assert chapter5._slides(panda, PANDA_FINGERS) == "4 cm"
    upper = panda.model.upperPositionLimit.copy()
    upper[panda.model.joints[panda.joint_id(PANDA_FINGERS[1])].idx_q] = 0.05
    panda.model.upperPositionLimit = upper
    assert chapter5._slides(panda, PANDA_FINGERS) == "4 and 5 cm"


def test_chapter4_helpers_measure_limits_and_motion() -> None:
    robot = load("panda", locked_joints=PANDA_FINGERS)
    lo, hi = robot.lower_limits, robot.upper_limits
    q = robot.q0.copy()
    assert np.all(chapter4.limit_excess(robot, q) < 0.0)  # q0 is strictly inside
    q[5] = lo[5] - 0.3  # joint 6 below its lower limit by 0.3 rad
    excess = chapter4.limit_excess(robot, q)
    assert excess[5] == pytest.approx(0.3) and np.all(np.delete(excess, 5) < 0.0)
    # −0.3175 rad is outside joint 6's range [−0.0175, 3.7525] also modulo 2π (2π − 0.3175 = 5.97 > 3.75)
    assert chapter4.beyond_modulo_2pi(robot, q)
    q = robot.q0.copy()
    q[0] = 2.0 + 2.0 * np.pi  # beyond joint 1's upper limit 2.8973, but the same angle as 2.0 rad, inside
    assert chapter4.limit_excess(robot, q)[0] == pytest.approx(2.0 + 2.0 * np.pi - hi[0])
    assert not chapter4.beyond_modulo_2pi(robot, q)
    rng = np.random.default_rng(8)
    q1 = robot.random_configuration(rng)
    qs = chapter4.reach_motion(robot, robot.q0, q1, 11)
    np.testing.assert_allclose(qs[0], robot.q0, atol=1e-15)
    np.testing.assert_allclose(qs[-1], q1, atol=1e-12)
    np.testing.assert_allclose(qs[5], 0.5 * (robot.q0 + q1), atol=1e-12)  # s(½) = ½, revolute joints
    steps = np.linalg.norm(np.diff(qs, axis=0), axis=1)
    assert steps[0] < steps[5] and steps[-1] < steps[5]  # quintic: slow at both ends
    hand = chapter4.hand_positions(robot, qs[[0, -1]])
    np.testing.assert_allclose(
        hand[1], chapter4.kinematics.frame_placement(robot, q1, "panda_hand").translation
    )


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
