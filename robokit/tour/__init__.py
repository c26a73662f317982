"""The guided tour (``make tour`` / ``robokit tour``): the chapters that exist, computed and animated.

Each chapter module builds a :class:`Chapter`: lines of text whose every number is computed in this run,
Meshcat scenes and PNG images (plots). :func:`run_tour` prints the text, exports each scene as a
self-contained HTML page, writes each image, and writes ``tour/index.html`` that embeds them; ``--serve``
keeps live viewers open instead (the images are still written).
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from robokit.robot import Robot


@dataclass(frozen=True)
class Scene:
    name: str  #: file stem of the exported page
    title: str
    robot: Robot
    build: Callable[..., None]  #: build(viewer): display, markers, animation


@dataclass(frozen=True)
class Image:
    name: str  #: file stem of the written PNG
    title: str
    png: bytes  #: the encoded PNG file


@dataclass(frozen=True)
class Chapter:
    number: str  #: "" for a part that is not a chapter of the notes (the errata)
    title: str

    @property
    def heading(self) -> str:
        return f"Chapter {self.number} — {self.title}" if self.number else self.title

    lines: list[str] = field(default_factory=list)
    scenes: list[Scene] = field(default_factory=list)
    images: list[Image] = field(default_factory=list)


def chapters(quick: bool = False) -> list[Chapter]:
    from robokit.tour import (
        chapter2,
        chapter3,
        chapter4,
        chapter5,
        chapter5_contacts,
        chapter6_planning,
        chapter7,
        chapter8_control,
    )

    return [
        chapter2.build(quick),
        chapter3.build(quick),
        chapter4.build(quick),
        chapter5.build(quick),
        chapter5_contacts.build(quick),
        chapter6_planning.build(quick),
        chapter7.build(quick),
        chapter8_control.build(quick),
        errata_chapter(),
    ]


def errata_chapter() -> Chapter:
    """The notes' mistakes in the chapters above, recomputed now (``robokit errata`` has the details)."""
    from robokit import errata

    results = errata.compute(0)  # the errors first, then the remarks
    lines = [
        f"{sum(r.confirmed for r in results)} of {len(results)} errata confirmed by computation in this run: "
        + errata.summary_line(results)
    ]
    width = max(len(r.title) for r in results)
    for kind in errata.KINDS:
        group = [r for r in results if r.kind == kind]
        lines.append(f"{len(group)} {errata.GROUP_TITLES[kind]}:")
        lines += [
            f"  §{r.section:<6} {r.title:<{width}}  printed {r.printed_error:9.2e}   corrected {r.corrected_error:9.2e}"
            for r in group
        ]
    lines.append(
        "Each error runs the printed formula or claim as printed against a ground truth (Pinocchio, Coal, "
        "scipy or finite differences); each remark states the hypothesis the print leaves unsaid and measures "
        "what goes wrong without it. `robokit errata` explains each."
    )
    return Chapter("", "Errata found by computation", lines)


def run_tour(
    out_dir: str = "tour", *, serve: bool = False, quick: bool = False, echo: Callable[[str], None] = print
) -> int:
    """Print every chapter, then export the scenes and ``index.html`` to ``out_dir`` (or serve them live)."""
    from robokit.tour.page import write_index
    from robokit.viewer import Viewer

    t0 = time.perf_counter()
    built = chapters(quick)
    for ch in built:
        echo(f"\n=== {ch.heading}")
        for line in ch.lines:
            echo(f"  {line}")
    if serve:
        for path in write_images(out_dir, built).values():
            echo(f"image written: {os.path.join(out_dir, path)}")
        return _serve(built, echo)
    os.makedirs(out_dir, exist_ok=True)
    pages: dict[str, str] = {}
    for ch in built:
        for scene in ch.scenes:
            with Viewer(scene.robot) as viewer:
                scene.build(viewer)
                path = os.path.join(out_dir, f"{scene.name}.html")
                viewer.save_html(path)
            pages[scene.name] = os.path.basename(path)
    images = write_images(out_dir, built)
    index = write_index(out_dir, built, pages, images)
    echo(
        f"\nTour written to {index} ({sum(len(c.scenes) for c in built)} animated scenes, {len(images)} "
        f"images, {time.perf_counter() - t0:.1f} s). Open it in a browser; `robokit tour --serve` shows live "
        "viewers."
    )
    return 0


def write_images(out_dir: str, built: list[Chapter]) -> dict[str, str]:
    """Write every chapter's images as ``out_dir/<name>.png`` (atomically); returns name → file name."""
    from robokit._io import write_bytes_atomic

    written: dict[str, str] = {}
    for ch in built:
        for image in ch.images:
            path = write_bytes_atomic(os.path.join(out_dir, f"{image.name}.png"), image.png)
            written[image.name] = path.name
    return written


def _stop(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _serve(built: list[Chapter], echo: Callable[[str], None]) -> int:
    from robokit.viewer import Viewer

    viewers = []
    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}  # Ctrl-C or kill
    try:
        for ch in built:
            for scene in ch.scenes:
                viewer = Viewer(scene.robot)
                viewers.append(viewer)
                scene.build(viewer)
                echo(f"{ch.heading}: {scene.title}: {viewer.url}")
        echo("Live viewers are open (127.0.0.1 only). Press Ctrl-C to end them.")
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        echo("ending the viewers")
    finally:
        for viewer in viewers:
            viewer.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
