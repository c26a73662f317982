"""What every example shares: the ``--headless`` flag and keeping a viewer open until the user is done."""

from __future__ import annotations

import argparse


def parse_args(doc: str | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    parser.add_argument(
        "--headless", action="store_true", help="print only, open no viewer (used by the tests)"
    )
    return parser.parse_args()


def show(viewer_factory, scene) -> None:  # type: ignore[no-untyped-def]
    """Open a Meshcat viewer, draw ``scene(viewer)`` and wait for Enter; the server ends with the block."""
    with viewer_factory() as viewer:
        scene(viewer)
        print(f"\nMeshcat viewer: {viewer.url}  (open it in your browser; press Enter to quit)")
        input()
