"""The ``robokit`` command: every subcommand has --help, writes valid JSON, and fails cleanly on bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from robokit.cli import main

COMMANDS = ["models", "map", "errata", "bench", "tour"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "robokit", *args],
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )


@pytest.mark.parametrize("command", COMMANDS)
def test_help(command: str) -> None:
    proc = run(command, "--help")
    assert proc.returncode == 0 and "usage: robokit" in proc.stdout


def test_models_lists_course_and_erd_robots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["models", "--json", str(tmp_path / "m.json")]) == 0
    names = {m["name"] for m in json.loads((tmp_path / "m.json").read_text())}
    assert {
        "planar_2r",
        "planar_3r",
        "planar_double_pendulum",
        "free_cube",
        "panda",
        "ur5",
        "talos",
        "solo12",
        "double_pendulum",
    } <= names


def test_map_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "--json", str(tmp_path / "map.json")]) == 0
    records = json.loads((tmp_path / "map.json").read_text())
    assert records[0]["section"] == "2.2" and records[-1]["section"] == "8"
    assert "2.2" in capsys.readouterr().out


def test_errata_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["errata", "--json", str(tmp_path / "errata.json")]) == 0
    records = json.loads((tmp_path / "errata.json").read_text())
    assert records and all(
        {"section", "title", "printed_error", "corrected_error", "explanation"} <= set(r) for r in records
    )


def test_bench_quick_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bench.json"
    assert main(["bench", "spatial", "--quick", "--no-progress", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    records = doc["records"]
    assert {r["impl"] for r in records} == {"robokit", "pinocchio", "textbook"}
    for r in records:
        assert {"topic", "name", "section", "impl", "median_s", "max_error", "ratio_to_robokit"} <= set(r)
        assert r["median_s"] > 0
    textbook_errors = [r["max_error"] for r in records if r["impl"] == "textbook"]
    assert (
        max(textbook_errors) < 1e-6
    )  # the textbook layer agrees with the fast path, singular inputs included


def test_bench_unknown_topic_is_a_clean_error(tmp_path: Path) -> None:
    proc = run("bench", "nope", "--json", str(tmp_path / "x.json"))
    assert proc.returncode == 2 and "unknown benchmark topic" in proc.stderr
    assert not (tmp_path / "x.json").exists()
