"""A sweep's results on disk, one ``.npz`` file per finished chunk, so that an interrupted sweep resumes.

A store is a folder::

    manifest.json                     what sweep it holds: the number of items, the function and a digest of
                                      its code, digests of the items and arguments, the robot's fingerprint
                                      and the seed (another sweep is refused)
    chunk-00000000-00000250.npz       the results of items 0 … 249, written when that chunk finished
    ...

Each chunk file is written whole or not at all (a temporary file renamed into place), by the calling process
only, as the chunks come back; a sweep stopped at any moment (Ctrl-C, a killed job) leaves finished chunks that
a new :func:`robokit.batch.map` with the same arguments does not compute again.

Why ``.npz``: numpy is already a dependency (Parquet would need pyarrow, ~100 MB, for the same columns), a
chunk file is one ``np.load`` away for any user, and the results of robokit's sweeps are *records* — dicts of
names to numbers, strings, flags and arrays — which are written as columns (``np.load(path)`` reads them
without pickle: ``index`` and one array per field). Failed items are columns too (``failed_index``,
``failed_type``, ``failed_message``, ``failed_traceback``). Results of any other type (an ``IKResult``, a
``PlanResult``) are pickled (cloudpickle) into the byte array ``objects``, which :func:`read` unpickles — open
only the stores you wrote.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import pathlib
import pickle
from collections.abc import Iterable, Mapping
from typing import Any

import cloudpickle
import numpy as np

from robokit._io import write_bytes_atomic, write_text_atomic
from robokit.batch.failed import Failed
from robokit.errors import OutputError, StoreMismatch

__all__ = ["FORMAT", "Store", "read"]

#: The ``format`` of a store's manifest.
FORMAT = "robokit.batch store 1"

_SCALARS = (bool, int, float, str)


def _kind(value: Any) -> str | None:
    """How a record field is written: ``py-<type>`` (a Python scalar), ``np`` (a numpy scalar), ``array``."""
    if isinstance(value, str) and value.endswith("\x00"):  # numpy's strings drop trailing NULs: not a column
        return None
    for t in _SCALARS:
        if type(value) is t:
            return f"py-{t.__name__}"
    if isinstance(value, (np.generic, np.ndarray)) and value.dtype.kind in "biufcU":
        return "array" if isinstance(value, np.ndarray) else "np"
    return None


def _columns(values: list[Any]) -> tuple[dict[str, np.ndarray], dict[str, str]] | None:
    """The records ``values`` as columns and the kind of each field, or None if they are not records of the
    same fields, kinds, dtypes and shapes."""
    first = values[0]
    if not isinstance(first, Mapping) or not first or not all(isinstance(k, str) for k in first):
        return None
    kinds = {k: _kind(v) for k, v in first.items()}
    if None in kinds.values():
        return None
    columns: dict[str, np.ndarray] = {}
    for key, kind in kinds.items():
        column = []
        for v in values:
            if not isinstance(v, Mapping) or v.keys() != first.keys() or _kind(v[key]) != kind:
                return None
            column.append(v[key])
        if kind in ("np", "array"):
            ref = np.asarray(first[key])
            if any(np.asarray(c).dtype != ref.dtype or np.shape(c) != ref.shape for c in column):
                return None
        columns[key] = np.array(column)
        if columns[key].dtype.kind not in "biufcU":  # Python ints beyond 64 bits, ...: not a column
            return None
    return columns, {k: str(v) for k, v in kinds.items()}


def _encode(outcomes: list[tuple[int, Any]]) -> bytes:
    ok = [(i, v) for i, v in outcomes if not isinstance(v, Failed)]
    failed = [v for _, v in outcomes if isinstance(v, Failed)]
    arrays: dict[str, Any] = {
        "failed_index": np.array([f.index for f in failed], dtype=np.int64),
        "failed_type": np.array([f.type for f in failed], dtype=str),
        "failed_message": np.array([f.message for f in failed], dtype=str),
        "failed_traceback": np.array([f.traceback for f in failed], dtype=str),
        "index": np.array([i for i, _ in ok], dtype=np.int64),
    }
    values = [v for _, v in ok]
    columns = _columns(values) if values else ({}, {})
    if columns is None:  # by cloudpickle, as the results came from the workers
        arrays["objects"] = np.frombuffer(cloudpickle.dumps(values), dtype=np.uint8)
    else:
        arrays["fields"] = np.array(json.dumps(columns[1]))
        arrays.update({f"field:{k}": v for k, v in columns[0].items()})
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def _decode(path: pathlib.Path) -> list[tuple[int, Any]]:
    with np.load(path, allow_pickle=False) as f:
        index = f["index"].tolist()
        if "objects" in f:
            values = list(pickle.loads(f["objects"].tobytes()))
        else:
            kinds: dict[str, str] = json.loads(f["fields"].item()) if "fields" in f else {}
            cols = {k: f[f"field:{k}"] for k in kinds}
            values = []
            for row in range(len(index)):
                record = {}
                for k, kind in kinds.items():
                    cell = cols[k][row]
                    if kind.startswith("py-"):
                        record[k] = cell.item()
                    else:  # a numpy scalar as it was, an array (0-d included) as a new array
                        record[k] = np.array(cell) if kind == "array" else cell
                values.append(record)
        failed = [
            Failed(int(i), str(t), str(m), str(tb))
            for i, t, m, tb in zip(
                f["failed_index"], f["failed_type"], f["failed_message"], f["failed_traceback"], strict=True
            )
        ]
    return [*zip(index, values, strict=True), *((x.index, x) for x in failed)]


class Store:
    """The results folder of one sweep (see the module's docstring).

    Args:
        path: the folder (created if needed).
        n: the number of items.
        identity: what identifies the sweep (its function, digests of its items and arguments, its robot and
            seed), written to the manifest.
        fresh: delete what a store of any sweep holds in the folder first, and start again.

    Attributes:
        done: index → result of the items already in the folder.

    Raises:
        StoreMismatch: the folder holds another sweep. OutputError: it cannot be written.
    """

    def __init__(
        self, path: str | os.PathLike[str], n: int, identity: Mapping[str, Any], *, fresh: bool = False
    ) -> None:
        self.path = pathlib.Path(path)
        manifest = {"format": FORMAT, "items": n, **identity}
        existing = _manifest(self.path)
        if fresh and existing is not None:  # start again: this store's files go (nothing else in the folder)
            for file in [
                *self.path.glob("chunk-*.npz"),
                *self.path.glob(".chunk-*.tmp"),
                self.path / "manifest.json",
            ]:
                file.unlink()
            existing = None
        if existing is None:
            if self.path.exists() and any(self.path.glob("chunk-*.npz")):
                raise StoreMismatch(
                    f"{self.path} holds chunk files and no manifest.json: not a robokit sweep"
                )
            write_text_atomic(self.path / "manifest.json", json.dumps(manifest, indent=1))
        elif existing != manifest:
            differ = sorted(k for k in {*manifest, *existing} if manifest.get(k) != existing.get(k))
            raise StoreMismatch(
                f"{self.path} holds another sweep (it differs in: {', '.join(differ)}); give another folder, "
                "or start again with resume=False (robokit sweep --fresh)"
            )
        for stale in self.path.glob(".chunk-*.tmp"):  # left by a process killed while writing
            with contextlib.suppress(OSError):
                stale.unlink()
        self.done: dict[int, Any] = dict(_outcomes(self.path))

    def write(self, outcomes: Iterable[tuple[int, Any]]) -> None:
        """Write one finished chunk: (index, result or :class:`Failed`) pairs."""
        outcomes = sorted(outcomes, key=lambda o: o[0])
        if not outcomes:
            return
        name = f"chunk-{outcomes[0][0]:08d}-{outcomes[-1][0] + 1:08d}.npz"
        write_bytes_atomic(self.path / name, _encode(outcomes))
        self.done.update(outcomes)


def _manifest(path: pathlib.Path) -> dict[str, Any] | None:
    file = path / "manifest.json"
    if not file.exists():
        return None
    try:
        manifest = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise StoreMismatch(f"{file} cannot be read as a store's manifest: {exc}") from exc
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise StoreMismatch(f"{file} is not the manifest of a robokit sweep (format {FORMAT!r})")
    return manifest


def _outcomes(path: pathlib.Path) -> Iterable[tuple[int, Any]]:
    for file in sorted(path.glob("chunk-*.npz")):
        try:
            yield from _decode(file)
        except Exception as exc:
            raise OutputError(f"cannot read the chunk file {file}: {exc}") from exc


def read(path: str | os.PathLike[str], *, partial: bool = False) -> list[Any]:
    """The results stored in the folder ``path`` by :func:`robokit.batch.map` (``store=``), in item order.

    ``partial=True`` returns None for the items not computed yet; otherwise missing items raise.

    Raises:
        StoreMismatch: ``path`` is not a store; BatchError: items are missing (``partial=False``).
    """
    from robokit.errors import BatchError

    folder = pathlib.Path(path)
    manifest = _manifest(folder)
    if manifest is None:
        raise StoreMismatch(f"{folder} has no manifest.json: not a robokit sweep")
    results: list[Any] = [None] * int(manifest["items"])
    seen = set()
    for i, value in _outcomes(folder):
        results[i] = value
        seen.add(i)
    missing = len(results) - len(seen)
    if missing and not partial:
        raise BatchError(
            f"{folder}: {missing} of {len(results)} items are not computed yet (partial=True reads the rest)"
        )
    return results
