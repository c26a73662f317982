"""``robokit sweep ik | plan | sim``: tiny sweeps exit 0, print their table and write their files; bad robots,
frames and engines exit 2 with a message; without dask the default engine falls back to processes with a note,
and ``--scheduler`` says how to install dask."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robokit import batch
from robokit.cli import main


def test_sweep_ik_writes_the_map_and_its_picture(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ik"
    code = main(
        [
            "sweep",
            "ik",
            "panda",
            "panda_hand",
            "--targets",
            "30",
            "--engine",
            "serial",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    printed = capsys.readouterr().out
    assert code == 0
    for name in ("reachability.npz", "reachability.png", "summary.md", "summary.json"):
        assert (out / name).is_file(), name
        assert f"wrote {out / name}" in printed
    assert (out / "cells" / "manifest.json").is_file()
    assert "reachable" in printed and "panda / panda_hand" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"] == "serial" and 20 <= summary["cells"] <= 45
    # the same command again resumes from the store: nothing left to compute, the same map
    assert (
        main(
            [
                "sweep",
                "ik",
                "panda",
                "panda_hand",
                "--targets",
                "30",
                "--engine",
                "serial",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    assert json.loads((out / "summary.json").read_text())["reachable"] == summary["reachable"]


def test_sweep_plan_and_sim(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = tmp_path / "plan"
    code = main(
        [
            "sweep",
            "plan",
            "planar",
            "--problems",
            "2",
            "--seeds",
            "1",
            "--planners",
            "rrt_connect,rrt",
            "--engine",
            "serial",
            "--out",
            str(plan),
            "--no-progress",
        ]
    )
    printed = capsys.readouterr().out
    assert code == 0 and "rrt_connect" in printed and "median length" in printed
    assert (plan / "planning.npz").is_file() and (plan / "summary.md").is_file()
    sim = tmp_path / "sim"
    code = main(
        [
            "sweep",
            "sim",
            "--angles",
            "15,40",
            "--mu",
            "0.5",
            "--dt",
            "0.005",
            "--duration",
            "0.2",
            "--engine",
            "serial",
            "--out",
            str(sim),
            "--no-progress",
        ]
    )
    printed = capsys.readouterr().out
    assert code == 0 and "Coulomb" in printed and "sticks" in printed and "slides" in printed
    assert (sim / "simulation.npz").is_file()
    other = ["sweep", "sim", "--angles", "30", "--dt", "0.005", "--duration", "0.2", "--engine", "serial"]
    other += ["--out", str(sim), "--no-progress"]
    assert main(other) == 2  # another grid into the same folder: refused, saying how to start again
    assert "--fresh" in capsys.readouterr().err
    assert main([*other, "--fresh"]) == 0
    assert "30.0" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "ik", "pandaa", "panda_hand"], "unknown robot model 'pandaa'"),
        (["sweep", "ik", "panda", "panda_hnd"], "unknown frame 'panda_hnd'"),
        (["sweep", "plan", "plannar"], "scene"),
        (["sweep", "plan", "planar", "--planners", "rrt_conect"], "planner"),
        (["sweep", "sim", "--angles", "ten"], "--angles"),
        (
            ["sweep", "sim", "--angles", "95"],
            "--angles: expected incline angles in [0, 90) degrees, received 95",
        ),
        (["sweep", "sim", "--angles", "10,90,-5"], "in [0, 90) degrees, received 90, -5"),
        (
            ["sweep", "ik", "panda", "panda_hand", "--scheduler", "tcp://127.0.0.1:1", "--engine", "serial"],
            "--scheduler needs the dask engine",
        ),
        (["sweep", "ik", "panda", "panda_hand", "--workers", "0", "--engine", "processes"], "workers"),
    ],
)
def test_errors_exit_2_with_a_message(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("robokit: error:") and message in err, err
    assert not (tmp_path / "out" / "summary.md").exists()


def test_without_dask_scheduler_says_how_to_install_it(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(batch, "dask_available", lambda: False)
    argv = [
        "sweep",
        "ik",
        "panda",
        "panda_hand",
        "--scheduler",
        "tcp://127.0.0.1:8786",
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == 2
    assert 'pip install "robokit[dask]"' in capsys.readouterr().err


def test_without_dask_the_default_engine_is_processes(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(batch, "dask_available", lambda: False)
    argv = [
        "sweep",
        "sim",
        "--angles",
        "40",
        "--mu",
        "0.5",
        "--dt",
        "0.005",
        "--duration",
        "0.1",
        "--workers",
        "1",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert printed.splitlines()[0].startswith("dask.distributed is not installed: the processes engine runs")
    assert json.loads((tmp_path / "summary.json").read_text())["engine"] == "processes"
