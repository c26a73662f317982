"""Every example runs headless (prints its lesson, opens no viewer) and exits cleanly."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted(p for p in (Path(__file__).parents[1] / "examples").glob("ch*/*.py"))


def test_examples_exist() -> None:
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_example_headless(path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, str(path), "--headless"],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip(), "an example must print its lesson"
    assert "nan" not in proc.stdout.lower().split(), proc.stdout
