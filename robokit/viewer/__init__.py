"""Meshcat viewer for robokit robots, served on 127.0.0.1 only, with static HTML export.

- :class:`Viewer`: a robot in Meshcat (display, frames, markers, live ``play``, exported ``animate``, camera,
  ``save_html``); a context manager that ends its server process.
- :class:`MeshcatServer`: the server process robokit starts instead of meshcat's (which binds 0.0.0.0).
- :func:`find_chromium`, :func:`screenshot_file`, :func:`screenshot_url`, :class:`HeadlessChromium`:
  headless Chromium to turn a static page or the live viewer into a PNG (tests, documentation, CI).
"""

from __future__ import annotations

from robokit.viewer.browser import HeadlessChromium, find_chromium, screenshot_file, screenshot_url
from robokit.viewer.server import MeshcatServer
from robokit.viewer.viewer import Viewer

__all__ = [
    "HeadlessChromium",
    "MeshcatServer",
    "Viewer",
    "find_chromium",
    "screenshot_file",
    "screenshot_url",
]
