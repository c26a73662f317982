"""What the three sweeps share: a run on :func:`robokit.batch.map` (its arguments, the clock, the seed and the
folder, the ``how`` of the summaries) and its report (the records as arrays, the markdown table, the ``.npz``,
``summary.md`` / ``summary.json`` and the files written)."""

from __future__ import annotations

import io
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from robokit import _validate, batch
from robokit._io import write_bytes_atomic, write_text_atomic
from robokit.errors import InvalidArgument


class Run:
    """One sweep's call of :func:`robokit.batch.map`: the engine arguments, the seed (an int ≥ 0) and the output
    folder, both checked here, and the clock, started here (the sweep's ``time_s`` runs from its first draw to
    the last record)."""

    def __init__(
        self,
        *,
        engine: str,
        workers: int | None,
        client: Any,
        rng: Any,
        out: Any,
        progress: bool | None,
        resume: bool,
        chunk_size: int | None,
    ) -> None:
        self.seed: int = _validate.integer(rng, "rng", minimum=0)
        if out is not None and not isinstance(out, (str, os.PathLike)):
            raise InvalidArgument(f"out: expected a folder path or None, received {type(out).__name__}")
        self.folder: Path | None = None if out is None else Path(out)
        self.engine, self.workers, self.client = engine, workers, client
        self.progress, self.resume, self.chunk_size = progress, resume, chunk_size
        self.store: str | None = None
        self.elapsed = math.nan
        self._t0 = time.perf_counter()

    def map(
        self,
        task: Callable[..., Any],
        items: Sequence[Any],
        *,
        robot: Any,
        rng: Any,
        store: str,
        **kwargs: Any,
    ) -> list[Any]:
        """``batch.map(task, items, …)`` with this run's engine, its store ``folder/store``; stops the clock."""
        self.store = store
        records = batch.map(
            task,
            items,
            robot=robot,
            engine=self.engine,
            workers=self.workers,
            client=self.client,
            rng=rng,
            chunk_size=self.chunk_size,
            store=None if self.folder is None else str(self.folder / store),
            resume=self.resume,
            progress=self.progress,
            **kwargs,
        )
        self.elapsed = time.perf_counter() - self._t0
        return list(records)

    @property
    def how(self) -> str:
        """The engine, and the workers when given: ``"processes, 2 workers"``."""
        return self.engine + ("" if self.workers is None else f", {self.workers} workers")

    def record(self) -> dict[str, Any]:
        """How it ran, for ``summary.json``: ``engine``, ``workers``, ``seed``, ``time_s``."""
        return {"engine": self.engine, "workers": self.workers, "seed": self.seed, "time_s": self.elapsed}

    def write(
        self,
        files: dict[str, Path],
        *,
        npz: str,
        arrays: Mapping[str, np.ndarray],
        title: str,
        table: str,
        payload: Mapping[str, Any],
        pictures: Mapping[str, Callable[[], bytes]] | None = None,
    ) -> None:
        """Into the folder (nothing without one), each path added to ``files``: the store (when it was written),
        ``npz`` (``arrays``), each of ``pictures`` (name → its bytes, made only here), ``summary.md`` (``title``
        and ``table``) and ``summary.json`` (``payload``, NaN as null)."""
        folder = self.folder
        if folder is None:
            return
        if self.store is not None and (folder / self.store).exists():
            files[self.store] = folder / self.store
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]  # numpy's stub types **kwds as bool
        files[npz] = write_bytes_atomic(folder / npz, buffer.getvalue())
        for name, picture in (pictures or {}).items():
            files[name] = write_bytes_atomic(folder / name, picture())
        files["summary.md"] = write_text_atomic(folder / "summary.md", f"# {title}\n\n{table}\n")
        text = json.dumps(_json_value(payload), indent=1, ensure_ascii=False) + "\n"
        files["summary.json"] = write_text_atomic(folder / "summary.json", text)


class Columns(NamedTuple):
    """Records of :func:`robokit.batch.map` as arrays: ``arrays`` field → (*shape, *the field's shape);
    ``failed`` (*shape) the :class:`~robokit.batch.Failed` entries; ``errors`` their messages, in order."""

    arrays: dict[str, np.ndarray]
    failed: np.ndarray
    errors: list[str]


def columns(
    records: Sequence[Any], shape: tuple[int, ...], fields: Mapping[str, tuple[Any, Any, tuple[int, ...]]]
) -> Columns:
    """The ``fields`` (name → (dtype, fill, the field's own shape)) of ``records``, item i in cell i of a grid of
    ``shape`` (C order); a Failed entry's cells keep the fill."""
    count = len(records)
    arrays = {
        name: np.full((count, *tail), fill, dtype=dtype) for name, (dtype, fill, tail) in fields.items()
    }
    failed = np.zeros(count, dtype=bool)
    errors: list[str] = []
    for i, r in enumerate(records):
        if isinstance(r, batch.Failed):
            failed[i] = True
            errors.append(str(r))
            continue
        for name, column in arrays.items():
            column[i] = r[name]
    return Columns(
        {name: a.reshape(*shape, *a.shape[1:]) for name, a in arrays.items()}, failed.reshape(shape), errors
    )


def median(x: Any) -> float:
    """The median of the finite values of ``x``; NaN when there are none."""
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.median(a)) if a.size else math.nan


def num(x: float, spec: str = ".3g") -> str:
    """``x`` formatted by ``spec`` for a table; "–" when not finite."""
    return "–" if not math.isfinite(x) else format(x, spec)


def markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table, its columns padded to their widest cell."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return "\n".join(
        [line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *(line(r) for r in rows)]
    )


def _json_value(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return _json_value(x.item())
    if isinstance(x, Mapping):
        return {k: _json_value(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_value(v) for v in x]
    return x
