"""What a sweep does when a worker or a result goes wrong, and robots that only their models describe (found in
review): a result type of the caller's script, a result that does not pickle, an item that kills its worker
process, a bad scheduler address, a robot whose recipe does not rebuild it, a model changed in memory."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import robokit
from robokit import batch
from robokit.batch import engines
from robokit.errors import InvalidArgument


def lock_for_one(robot: robokit.Robot, item: int) -> Any:
    return threading.Lock() if item == 1 else item


def exit_on_three(robot: robokit.Robot, item: int) -> int:
    if item == 3:
        os._exit(1)  # the interpreter ends: no exception reaches robokit
    return item


def mass_matrix_trace(robot: robokit.Robot, q: np.ndarray) -> float:
    import pinocchio as pin

    return float(np.trace(pin.crba(robot.model, robot.data, q)))


def tip_height(robot: robokit.Robot, item: float) -> float:
    import pinocchio as pin

    q = robot.q0.copy()
    q[0] = item
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return float(robot.data.oMf[-1].translation[2])


def test_a_result_type_of_the_callers_script_comes_back(tmp_path: Path) -> None:
    """Items and results travel by cloudpickle: a dataclass defined in ``__main__`` comes back from processes."""
    script = tmp_path / "sweep.py"
    script.write_text(
        textwrap.dedent(
            """
            from dataclasses import dataclass
            from robokit import batch

            @dataclass
            class Height:
                value: float

            def double(robot, x):
                return Height(2.0 * x)

            if __name__ == "__main__":
                print(batch.map(double, [1, 2], robot="planar_2r", engine="processes", workers=2))
            """
        )
    )
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL
    )
    assert proc.returncode == 0, proc.stderr
    assert "[Height(value=2.0), Height(value=4.0)]" in proc.stdout


@pytest.mark.parametrize("engine", ["processes", "dask"])
def test_a_result_that_does_not_pickle_is_a_failed_entry(engine: str, request: pytest.FixtureRequest) -> None:
    client = request.getfixturevalue("dask_client") if engine == "dask" else None
    results = batch.map(
        lock_for_one, [0, 1, 2], robot="planar_2r", engine=engine, workers=None, client=client
    )
    assert results[0] == 0 and results[2] == 2
    assert isinstance(results[1], batch.Failed) and "does not pickle" in results[1].message


def test_an_item_that_kills_its_process_is_a_failed_entry(monkeypatch: pytest.MonkeyPatch) -> None:
    """After the pool broke (here at once: no restart allowed), what is left runs one item at a time, so the item
    during which the process died is known: a WorkerDied entry; every other item has its result."""
    monkeypatch.setattr(engines, "POOL_RESTARTS", 0)
    results = batch.map(exit_on_three, list(range(6)), robot="planar_2r", engine="processes", workers=2)
    assert [r for i, r in enumerate(results) if i != 3] == [0, 1, 2, 4, 5]
    assert isinstance(results[3], batch.Failed) and results[3].type == "WorkerDied"


def test_an_item_that_kills_its_dask_workers_is_the_same_failed_entry(dask_client: Any) -> None:
    """Dask gives up on a chunk after its allowed failures; its items then run one per task, and only the item
    that kills the workers fails — as on the processes engine (the nannies start new workers)."""
    results = batch.map(
        exit_on_three, list(range(6)), robot="planar_2r", engine="dask", client=dask_client, chunk_size=3
    )
    assert [r for i, r in enumerate(results) if i != 3] == [0, 1, 2, 4, 5]
    assert isinstance(results[3], batch.Failed) and results[3].type == "WorkerDied"


def test_a_scheduler_address_that_is_not_one() -> None:
    with pytest.raises(InvalidArgument, match="not a scheduler address"):
        batch.map(tip_height, [0.0], robot="planar_2r", engine="dask", client="nonsense")


def test_a_robot_its_recipe_does_not_rebuild_goes_as_its_models() -> None:
    """The pendulum-wall scene adds a geometry by hand to a loaded robot: its recipe cannot rebuild it."""
    from robokit.simulation import scenes

    robot = scenes.pendulum_wall()[0]
    assert batch.describe(robot).kind == "models"
    items = [0.0, 0.5, 1.0]
    assert batch.map(tip_height, items, robot=robot, engine="processes", workers=1) == batch.map(
        tip_height, items, robot=robot
    )


def test_a_model_changed_in_memory_goes_as_its_models() -> None:
    """The armature enters M(q) (CRBA) but no file: the fingerprint sees it, and the workers get the models."""
    robot = robokit.load("planar_2r")
    plain = batch.describe(robot)
    robot.model.armature[:] = 0.1
    changed = batch.describe(robot)
    assert plain.kind == "load" and changed.kind == "models"
    qs = [np.array([0.1, 0.2]), np.array([0.3, -0.4])]
    serial = batch.map(mass_matrix_trace, qs, robot=robot)
    assert batch.map(mass_matrix_trace, qs, robot=robot, engine="processes", workers=1) == serial


def test_another_function_of_the_same_name_is_another_sweep(tmp_path: Path) -> None:
    """The store knows a function by its code too: another lambda into the same folder is refused."""
    store = str(tmp_path / "store")
    assert batch.map(lambda robot, x: x * x, [1, 2, 3], robot="planar_2r", store=store) == [1, 4, 9]
    with pytest.raises(batch.StoreMismatch, match="function digest"):
        batch.map(lambda robot, x: x * x * x, [1, 2, 3], robot="planar_2r", store=store)


def test_records_round_trip_zero_d_arrays_and_nul_strings(tmp_path: Path) -> None:
    def record(robot: robokit.Robot, x: int) -> dict[str, Any]:
        return {"a": np.array(1.5 * x), "s": f"{x}\x00", "v": np.arange(2.0) * x, "b": bool(x % 2)}

    computed = batch.map(record, [1, 2], robot="planar_2r", store=str(tmp_path / "s"))
    for stored, fresh in zip(batch.read(tmp_path / "s"), computed, strict=True):
        assert stored.keys() == fresh.keys() and stored["s"] == fresh["s"] and stored["b"] is fresh["b"]
        assert np.shape(stored["a"]) == () and isinstance(stored["a"], np.ndarray)
        assert np.array_equal(stored["v"], fresh["v"]) and stored["a"] == fresh["a"]
