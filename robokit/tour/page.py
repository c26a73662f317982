"""``tour/index.html``: each chapter's computed text next to its images (plots) and exported scenes."""

from __future__ import annotations

import html
import os
from typing import TYPE_CHECKING

from robokit._io import write_text_atomic

if TYPE_CHECKING:
    from robokit.tour import Chapter

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }
pre { background: #f6f6f6; padding: 1em; overflow-x: auto; font-size: 13px; }
iframe { width: 100%; height: 520px; border: 1px solid #ccc; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ccc; }
figcaption { font-size: 14px; color: #555; }
h2 { border-bottom: 1px solid #ddd; padding-bottom: .2em; }
"""


def write_index(
    out_dir: str, chapters: list[Chapter], pages: dict[str, str], images: dict[str, str] | None = None
) -> str:
    """Write ``out_dir/index.html``; ``pages`` and ``images`` map a scene's or image's name to its file."""
    images = images or {}
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>robokit tour</title>",
        f"<style>{_STYLE}</style></head><body>",
        "<h1>robokit — a tour of the course notes</h1>",
        "<p>Every number below was computed when this page was written. Each scene is a self-contained "
        "Meshcat page: drag to orbit, and use the <em>Animations</em> menu to replay.</p>",
    ]
    for ch in chapters:
        parts.append(f"<h2>{html.escape(ch.heading)}</h2>")
        parts.append("<pre>" + html.escape("\n".join(ch.lines)) + "</pre>")
        for image in ch.images:
            src = images.get(image.name)
            if src:
                title = html.escape(image.title)
                parts.append(
                    f"<figure><img src='{html.escape(src)}' alt='{title}' loading='lazy'>"
                    f"<figcaption>{title}</figcaption></figure>"
                )
        for scene in ch.scenes:
            page = pages.get(scene.name)
            if page:
                parts.append(f"<h3>{html.escape(scene.title)}</h3>")
                parts.append(
                    f"<p><a href='{page}'>open full page</a></p><iframe src='{page}' loading='lazy'></iframe>"
                )
    parts.append("</body></html>")
    return str(write_text_atomic(os.path.join(out_dir, "index.html"), "\n".join(parts)))
