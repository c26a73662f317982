"""Output files are written whole or not at all, and failures are typed errors."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from robokit._io import write_text_atomic
from robokit.cli import main
from robokit.errors import OutputError


def test_atomic_write_creates_the_parent_and_replaces(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "out.json"
    write_text_atomic(target, "one")
    write_text_atomic(target, "two")
    assert target.read_text() == "two"
    assert [p.name for p in target.parent.iterdir()] == ["out.json"]  # no temporary left
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask  # the usual mode, not mkstemp's private 0600


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "adir"
    target.mkdir()  # a directory where a file is expected
    with pytest.raises(OutputError) as info:
        write_text_atomic(target, "x")
    assert isinstance(info.value, OSError)
    assert list(tmp_path.iterdir()) == [target] and not any(target.iterdir())


def test_cli_reports_an_unwritable_json_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "adir"
    target.mkdir()
    assert main(["map", "--json", str(target)]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert not any(target.iterdir())
    ok = tmp_path / "map.json"
    assert main(["map", "--json", str(ok)]) == 0
    assert json.loads(ok.read_text())
