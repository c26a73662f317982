"""Every bad input to the viewer and the browser helpers raises robokit's typed errors."""

from __future__ import annotations

import numpy as np
import pytest

import robokit
from robokit.errors import (
    BrowserNotFound,
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    NotARotation,
    RobokitError,
    ViewerError,
)
from robokit.viewer import Viewer, browser, find_chromium, screenshot_file, screenshot_url


@pytest.fixture(scope="module")
def viewer(panda):
    with Viewer(panda) as v:
        yield v


@pytest.mark.parametrize(
    ("q", "error"),
    [
        (np.zeros(8), DimensionError),
        (np.zeros((9, 1)), DimensionError),
        ([0.0] * 10, DimensionError),
        (np.r_[np.zeros(8), np.nan], NonFiniteInput),
        (np.r_[np.inf, np.zeros(8)], NonFiniteInput),
        (["a"] * 9, InvalidArgument),
    ],
)
def test_display_rejects_bad_configurations(viewer, q, error):
    before = viewer.q.copy()
    with pytest.raises(error) as info:
        viewer.display(q)
    assert isinstance(info.value, RobokitError)
    np.testing.assert_array_equal(viewer.q, before)  # nothing displayed


def test_display_rejects_unnormalised_quaternions():
    cube = robokit.load("free_cube")
    q = cube.neutral()
    q[3:7] = [0.0, 0.0, 0.0, 2.0]
    with Viewer(cube) as v:
        with pytest.raises(InvalidConfiguration, match="normalised"):
            v.display(q)
        v.display(cube.neutral())


def test_dimension_error_says_expected_and_received(viewer):
    with pytest.raises(DimensionError) as info:
        viewer.display(np.zeros(3))
    assert info.value.expected == (9,) and info.value.received == (3,)


def test_unknown_frame_lists_the_closest_names(viewer):
    with pytest.raises(FrameNotFound) as info:
        viewer.show_frames(["panda_hnd"])
    assert "panda_hand" in info.value.closest
    assert isinstance(info.value, KeyError)
    with pytest.raises(FrameNotFound):
        viewer.show_frames([10_000])
    with pytest.raises(InvalidArgument):
        viewer.show_frames(["panda_hand"], axis_length=0.0)


@pytest.mark.parametrize(
    ("qs", "error"),
    [
        (np.zeros(9), DimensionError),  # one configuration, not a sequence
        (np.zeros((4, 8)), DimensionError),
        (np.zeros((0, 9)), DimensionError),
        (np.zeros((2, 3, 9)), DimensionError),
        (np.vstack([np.zeros((2, 9)), np.full((1, 9), np.nan)]), NonFiniteInput),
        ([[0.0] * 9, [0.0] * 8], InvalidArgument),  # ragged
    ],
)
@pytest.mark.parametrize("method", ["play", "animate"])
def test_trajectories_are_checked(viewer, qs, error, method):
    with pytest.raises(error):
        getattr(viewer, method)(qs, dt=0.01)


def test_nonfinite_row_is_named(viewer, panda):
    qs = np.tile(panda.q0, (4, 1))
    qs[2, 5] = np.nan
    with pytest.raises(NonFiniteInput, match=r"qs\[2\]"):
        viewer.animate(qs, dt=0.1)


@pytest.mark.parametrize(
    ("dt", "error"),
    [
        (0.0, InvalidArgument),
        (-0.1, InvalidArgument),
        ("fast", InvalidArgument),
        ("0.5", InvalidArgument),  # a string is not a number, even one that float() would read
        (True, InvalidArgument),  # nor is a bool
        (np.bool_(True), InvalidArgument),
        (None, InvalidArgument),
        (np.nan, NonFiniteInput),
        (np.inf, NonFiniteInput),
    ],
)
def test_time_step_must_be_positive(viewer, panda, dt, error):
    qs = np.tile(panda.q0, (2, 1))
    with pytest.raises(error, match="dt"):
        viewer.play(qs, dt=dt)
    with pytest.raises(error, match="dt"):
        viewer.animate(qs, dt=dt)


@pytest.mark.parametrize("repetitions", [0, -1, 1.5, True, "2"])
def test_repetitions_must_be_a_positive_integer(viewer, panda, repetitions):
    with pytest.raises(InvalidArgument, match="repetitions"):
        viewer.animate(np.tile(panda.q0, (2, 1)), dt=0.1, repetitions=repetitions)


@pytest.mark.parametrize("play", [1, "yes", None])
def test_play_must_be_a_bool(viewer, panda, play):
    with pytest.raises(InvalidArgument, match="play: expected a bool"):
        viewer.animate(np.tile(panda.q0, (2, 1)), dt=0.1, play=play)


def test_marker_and_triad_inputs(viewer):
    for name in ("", "/x", "a//b", "a/", 3, None):
        with pytest.raises(InvalidArgument):
            viewer.add_marker(name, [0.0, 0.0, 0.0])
    with pytest.raises(DimensionError):
        viewer.add_marker("m", [0.0, 0.0])
    for not_numbers in (["0", "0", "0"], [[1.0, 0.0], [0.0]], [True, False, True]):
        with pytest.raises(InvalidArgument, match="real numbers"):
            viewer.add_marker("m", not_numbers)
    with pytest.raises(NonFiniteInput):
        viewer.add_marker("m", [0.0, np.nan, 0.0])
    with pytest.raises(NotARotation):
        viewer.add_marker("m", np.diag([2.0, 1.0, 1.0, 1.0]))
    bad_last_row = np.eye(4)
    bad_last_row[3, 0] = 1.0
    with pytest.raises(InvalidConfiguration):
        viewer.add_triad("t", bad_last_row)
    for radius in (0.0, -1.0, "0.03", True):
        with pytest.raises(InvalidArgument, match="radius"):
            viewer.add_marker("m", [0.0, 0.0, 0.0], radius=radius)
    with pytest.raises(NonFiniteInput, match="radius"):
        viewer.add_marker("m", [0.0, 0.0, 0.0], radius=np.nan)
    for color in (-1, 0x1000000, "red", 1.5, True):
        with pytest.raises(InvalidArgument, match="color"):
            viewer.add_marker("m", [0.0, 0.0, 0.0], color=color)
    for scale in (-0.1, "0.1", np.bool_(True)):
        with pytest.raises(InvalidArgument, match="scale"):
            viewer.add_triad("t", np.eye(4), scale=scale)
    with pytest.raises(InvalidArgument):
        viewer.remove("")


def test_camera_inputs(viewer):
    with pytest.raises(InvalidArgument, match="coincide"):
        viewer.set_camera([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
    with pytest.raises(DimensionError):
        viewer.set_camera([1.0, 1.0], [0.0, 0.0, 0.0])
    with pytest.raises(NonFiniteInput):
        viewer.set_camera([1.0, np.inf, 1.0])


def test_a_closed_viewer_raises_viewer_error(panda):
    v = Viewer(panda)
    v.close()
    assert v.closed and "closed" in repr(v)
    for call in (
        lambda: v.display(panda.q0),
        lambda: v.add_marker("m", [0.0, 0.0, 0.0]),
        v.static_html,
        lambda: v.set_camera([1.0, 0.0, 0.0]),
    ):
        with pytest.raises(ViewerError, match="closed"):
            call()


def test_browser_not_found_says_how_to_install(monkeypatch, tmp_path):
    monkeypatch.setenv(browser.ENV_VAR, str(tmp_path / "no-such-chromium"))
    assert find_chromium() is None
    with pytest.raises(BrowserNotFound, match="apt-get install chromium") as info:
        browser.require_chromium()
    assert browser.ENV_VAR in str(info.value)
    assert isinstance(info.value, ViewerError)
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    with pytest.raises(BrowserNotFound):
        screenshot_file(page, tmp_path / "shot.png")
    with pytest.raises(BrowserNotFound):
        screenshot_url("http://127.0.0.1:1/", tmp_path / "shot.png", wait_s=0.0)
    monkeypatch.setenv("PATH", str(tmp_path))  # nothing in PATH either
    monkeypatch.delenv(browser.ENV_VAR)
    assert find_chromium() is None
    with pytest.raises(BrowserNotFound, match="apt-get install chromium"):
        browser.require_chromium()


def test_env_var_overrides_the_search(monkeypatch, tmp_path):
    fake = tmp_path / "my-chrome"
    fake.write_text("#!/bin/sh\nexit 0\n")
    fake.chmod(0o755)
    monkeypatch.setenv(browser.ENV_VAR, str(fake))
    assert find_chromium() == str(fake)


def test_screenshot_arguments_are_checked(tmp_path):
    with pytest.raises(InvalidArgument, match="no such file"):
        screenshot_file(tmp_path / "missing.html", tmp_path / "x.png")
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    for size in ((0, 100), (100,), (10.5, 10), "big", (100, 100_000), (True, 100), ("100", 100), None):
        with pytest.raises(InvalidArgument, match="size"):
            screenshot_file(page, tmp_path / "x.png", size=size)
    for budget in (0, -5, "long", "30000", True, 1.5):
        with pytest.raises(InvalidArgument, match="budget_ms"):
            screenshot_file(page, tmp_path / "x.png", budget_ms=budget)
    for timeout in (0.0, "10", False):
        with pytest.raises(InvalidArgument, match="timeout_s"):
            screenshot_file(page, tmp_path / "x.png", timeout_s=timeout)
    with pytest.raises(NonFiniteInput, match="timeout_s"):
        screenshot_file(page, tmp_path / "x.png", timeout_s=np.nan)
    for wait in (-1.0, "1", True):
        with pytest.raises(InvalidArgument, match="wait_s"):
            screenshot_url("http://127.0.0.1:1/", tmp_path / "x.png", wait_s=wait)
    with pytest.raises(NonFiniteInput, match="wait_s"):
        screenshot_url("http://127.0.0.1:1/", tmp_path / "x.png", wait_s=np.inf)


@pytest.mark.parametrize(
    ("timeout", "error"), [(0.0, InvalidArgument), ("5", InvalidArgument), (np.nan, NonFiniteInput)]
)
def test_server_timeout_is_checked_before_anything_starts(timeout, error):
    from robokit.viewer.server import MeshcatServer

    with pytest.raises(error, match="timeout_s"):
        MeshcatServer.start(timeout_s=timeout)
