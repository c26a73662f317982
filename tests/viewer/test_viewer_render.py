"""Headless Chromium screenshots: the robot is really drawn, on the static page and on the live viewer.

The blank-canvas check (:func:`assert_robot_drawn`) compares a screenshot with a *reference* screenshot of the
same page, same camera, with the robot hidden (``viz.displayVisuals(False)``): background gradient, grid and
axes are then identical, and the pixels that differ are the robot. A pixel differs when one RGB channel
moves by more than 48/255. The robot is drawn when

1. the reference is not blank itself (pixel std > 10: WebGL rendered the background and grid);
2. 1 % – 50 % of the pixels differ (0 %: nothing drawn; most of them: a blank or broken canvas);
3. the differing pixels form one object: the largest 8-connected region holds ≥ 80 % of them, and it fills
   ≥ 15 % of its bounding box, which spans 5 % – 90 % of the image in each direction (not scattered noise,
   not a full-screen change).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image
from scipy import ndimage

import robokit
from robokit.viewer import Viewer, find_chromium, screenshot_file, screenshot_url

needs_browser = pytest.mark.skipif(
    find_chromium() is None,
    reason="no headless Chromium (`apt-get install chromium`, or set ROBOKIT_CHROMIUM)",
)

#: A camera that frames the Panda at q0: the robot covers about 5 % of a 1024×768 image.
CAMERA = {"position": (0.9, 0.7, 0.75), "target": (0.15, 0.0, 0.45)}
THRESHOLD = 48


@dataclass(frozen=True)
class Difference:
    fraction: float  #: share of the image's pixels that differ
    largest_share: float  #: share of the differing pixels in the largest connected region
    fill: float  #: share of the largest region's bounding box that it covers
    span: tuple[float, float]  #: bounding box (width, height) of the largest region / image (width, height)


def rgb(path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


def difference(image: np.ndarray, reference: np.ndarray) -> Difference:
    assert image.shape == reference.shape
    mask = np.abs(image - reference).max(axis=2) > THRESHOLD
    if not mask.any():
        return Difference(0.0, 0.0, 0.0, (0.0, 0.0))
    labels, _ = ndimage.label(mask, structure=np.ones((3, 3)))
    sizes = np.bincount(labels.ravel())[1:]
    big = int(np.argmax(sizes)) + 1
    ys, xs = np.nonzero(labels == big)
    w, h = xs.max() - xs.min() + 1, ys.max() - ys.min() + 1
    return Difference(
        fraction=float(mask.mean()),
        largest_share=float(sizes.max() / mask.sum()),
        fill=float(sizes.max() / (w * h)),
        span=(w / mask.shape[1], h / mask.shape[0]),
    )


def robot_drawn(image: np.ndarray, reference: np.ndarray) -> tuple[bool, Difference]:
    d = difference(image, reference)
    ok = (
        reference.std() > 10.0
        and 0.01 <= d.fraction <= 0.5
        and d.largest_share >= 0.8
        and d.fill >= 0.15
        and all(0.05 <= s <= 0.9 for s in d.span)
    )
    return ok, d


def assert_robot_drawn(png, reference_png) -> Difference:
    ok, d = robot_drawn(rgb(png), rgb(reference_png))
    assert ok, f"robot not drawn: {d}"
    return d


# -- the decision rule itself, on synthetic images ------------------------------------------------------


@pytest.fixture(scope="module")
def synthetic_reference() -> np.ndarray:
    h, w = 240, 320
    ramp = np.linspace(200, 40, h)[:, None, None] * np.ones((1, w, 1))
    img = np.concatenate([ramp * 0.5, ramp * 0.7, np.full((h, w, 1), 220.0)], axis=2)
    img[::24, :, :] = 150  # grid lines
    return img.astype(np.int16)


def test_check_accepts_one_object_of_plausible_size(synthetic_reference):
    img = synthetic_reference.copy()
    img[60:200, 140:180] = 235  # a light "robot" of 140×40 px, 7 % of the image
    ok, d = robot_drawn(img, synthetic_reference)
    assert ok, d
    assert d.fraction == pytest.approx(140 * 40 / (240 * 320))


def test_check_rejects_blank_and_unchanged_canvases(synthetic_reference, rng):
    assert not robot_drawn(synthetic_reference.copy(), synthetic_reference)[0]  # nothing drawn
    blank = np.full_like(synthetic_reference, 255)
    assert not robot_drawn(blank, synthetic_reference)[0]  # white canvas: nearly every pixel differs
    black = np.zeros_like(synthetic_reference)
    assert not robot_drawn(black, synthetic_reference)[0]
    noisy = synthetic_reference.copy()
    hit = rng.random(noisy.shape[:2]) < 0.05  # 5 % scattered pixels: right amount, no object
    noisy[hit] = 255
    ok, d = robot_drawn(noisy, synthetic_reference)
    assert not ok and d.largest_share < 0.8
    tiny = synthetic_reference.copy()
    tiny[100:104, 100:104] = 255  # a speck
    assert not robot_drawn(tiny, synthetic_reference)[0]
    flat = np.full_like(synthetic_reference, 128)
    img = flat.copy()
    img[60:200, 140:180] = 235
    assert not robot_drawn(img, flat)[0]  # the reference itself is blank: WebGL drew nothing


# -- real screenshots -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def scene_viewer(panda):
    with Viewer(panda) as viewer:
        viewer.set_camera(**CAMERA)
        viewer.display(panda.q0)
        yield viewer


@pytest.fixture(scope="module")
def empty_png(scene_viewer, tmp_path_factory):
    """Reference: the same page with the robot hidden."""
    out = tmp_path_factory.mktemp("empty")
    scene_viewer.viz.displayVisuals(False)
    try:
        html = scene_viewer.save_html(out / "empty.html")
    finally:
        scene_viewer.viz.displayVisuals(True)
    return screenshot_file(html, out / "empty.png")


@pytest.fixture(scope="module")
def static_png(scene_viewer, tmp_path_factory):
    out = tmp_path_factory.mktemp("static")
    html = scene_viewer.save_html(out / "panda.html")
    t0 = time.perf_counter()
    png = screenshot_file(html, out / "panda.png")
    print(
        f"screenshot_file of the Panda page ({html.stat().st_size / 1e6:.1f} MB): {time.perf_counter() - t0:.1f} s"
    )
    return png


@pytest.mark.browser
@needs_browser
def test_static_page_draws_the_robot(static_png, empty_png):
    """`save_html` at q0 → screenshot_file: the robot is there, compared with the robot-less page."""
    with Image.open(static_png) as im:
        assert im.size == (1024, 768)
    d = assert_robot_drawn(static_png, empty_png)
    print(f"static page: {d}")


@pytest.mark.browser
@needs_browser
def test_live_page_draws_the_robot(scene_viewer, panda, static_png, empty_png, tmp_path):
    """`screenshot_url` of the live viewer after display(q0): same check; it also matches the static page."""
    scene_viewer.display(panda.q0)
    t0 = time.perf_counter()
    live = screenshot_url(scene_viewer.url, tmp_path / "live.png", wait_s=8.0)
    print(f"screenshot_url (wait 8 s): {time.perf_counter() - t0:.1f} s")
    d = assert_robot_drawn(live, empty_png)
    print(f"live page: {d}")
    assert difference(rgb(live), rgb(static_png)).fraction < 0.005  # live and exported pages agree


@pytest.mark.browser
@needs_browser
def test_exported_animation_plays_to_its_last_frame(tmp_path):
    """Animate(q0 → q1) + save_html: the page plays the motion and rests at q1.

    The page's stored transforms are those of q0 (animate displays qs[0]); only the animation can bring the
    arm to q1. So its screenshot must match a plain page at q1 and differ from the plain page at q0. (The
    planar 3R arm of primitives keeps the three pages light: ~1.5 s per screenshot instead of ~4.5 s.)
    """
    robot = robokit.load("planar_3r")
    q0 = robot.q0.copy()
    q1 = q0 + np.array([0.8, -0.7, 0.5])
    qs = np.array([pin.interpolate(robot.model, q0, q1, s) for s in np.linspace(0.0, 1.0, 31)])
    with Viewer(robot) as viewer:
        viewer.set_camera(position=(0.0, -2.5, 0.6), target=(0.0, 0.0, 0.5))
        at_q0 = screenshot_file(viewer.save_html(tmp_path / "q0.html"), tmp_path / "q0.png")
        viewer.display(q1)
        at_q1 = screenshot_file(viewer.save_html(tmp_path / "q1.html"), tmp_path / "q1.png")
        viewer.animate(qs, dt=1 / 30)
        html = viewer.save_html(tmp_path / "anim.html")
    played = screenshot_file(html, tmp_path / "anim.png")
    moved = difference(rgb(at_q1), rgb(at_q0)).fraction
    assert moved > 0.003  # the arm visibly moves between q0 and q1
    assert difference(rgb(played), rgb(at_q1)).fraction < 0.1 * moved
    assert difference(rgb(played), rgb(at_q0)).fraction > 0.5 * moved
