"""How a benchmark's time grows with a size n: the exponent k of t ∝ n^k, its metrics and its log-log plot.

One definition for every topic that times a concept over sizes (``dynamics``: forward dynamics on serial
chains; ``contact``: Delassus' matrix on serial chains; ``collision`` fits its broad phase with
:func:`fit_exponent`). A topic describes its scaling cases once, as a :class:`Scaling` (the prefix of the
records' names, the implementations in display order, the smallest n of the reported fit, the plot's file
name, title and labels, which implementations are textbook), and its ``summary`` calls
:meth:`Scaling.summarise`: the median times collected from the records, the exponents fitted
(:class:`Exponents`), written into the records as metrics ``scaling_exponent`` (n ≥ ``fit_min_n``, at least
two sizes) with ``scaling_exponent_points``, ``last_segment_exponent`` and ``all_n_exponent``, and the plot
written beside the JSON file (:meth:`Scaling.plot_path`).
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["Exponents", "Fitted", "Scaling", "fit_exponent"]


def fit_exponent(points: list[tuple[float, float]]) -> float | None:
    """Slope k of the least-squares line log t = k log n + c through the points (n, t), t > 0 only
    (``None``: fewer than two distinct n)."""
    pts = [(n, t) for n, t in points if t > 0.0]
    if len({n for n, _ in pts}) < 2:
        return None
    return float(np.polyfit(np.log([n for n, _ in pts]), np.log([t for _, t in pts]), 1)[0])


class Exponents(NamedTuple):
    """The exponents k of t ∝ n^k of one scaling implementation (``None``: too few sizes)."""

    #: least-squares k over n ≥ :attr:`Scaling.fit_min_n` (at least two sizes), and those sizes
    large_n: float | None
    large_n_sizes: tuple[int, ...]
    #: slope log(t₂/t₁) / log(n₂/n₁) between the two largest sizes (n₁, n₂)
    last_segment: float | None
    last_segment_sizes: tuple[int, ...]
    #: least-squares k over every size (flattened by the fixed per-call cost at small n)
    all_n: float | None


class Fitted(NamedTuple):
    """What :meth:`Scaling.summarise` found: impl → {n: median time [s]}, impl → its exponents, the plot's path."""

    times: dict[str, dict[int, float]]
    exponents: dict[str, Exponents]
    plot: pathlib.Path


@dataclass(frozen=True)
class Scaling:
    """One topic's scaling cases: records named ``f"{prefix}[n={n}]"`` with metric ``n``, one per size."""

    #: the start of the scaling records' names
    prefix: str
    #: the implementations, in display order (others are ignored)
    impls: tuple[str, ...]
    #: smallest n of the reported fit (below it a call's fixed cost dominates)
    fit_min_n: int
    #: the plot goes to ``<json stem>_<plot_name>.png`` beside the JSON file, or ``bench-results/<plot_name>.png``
    plot_name: str
    title: str
    xlabel: str
    #: impl → its legend entry in the plot
    legend: Callable[[str, Exponents], str]
    #: the implementation the grey reference slopes n¹, n², n³ go through (at its largest n)
    reference: str
    #: the textbook implementations: their fitted line is drawn over all n, the others' over n ≥ fit_min_n
    textbook: frozenset[str] = frozenset()
    #: the implementations drawn with squares and a dashed line
    dashed: frozenset[str] = frozenset()
    figsize: tuple[float, float] = (12.0, 6.0)
    #: shade the sizes below fit_min_n, with a note that they are not fitted
    shade_unfitted: bool = False

    def plot_path(self, json_path: str | os.PathLike[str] | None) -> pathlib.Path:
        """Where the scaling plot goes: ``<json stem>_<plot_name>.png`` beside the JSON file, or
        ``bench-results/<plot_name>.png`` (relative to the working folder) without one."""
        if json_path is None:
            return pathlib.Path("bench-results") / f"{self.plot_name}.png"
        p = pathlib.Path(json_path)
        return p.with_name(f"{p.stem}_{self.plot_name}.png")

    def times(self, records: list[dict[str, object]]) -> dict[str, dict[int, float]]:
        """impl → {n: median time [s]} of the scaling records, in the order of :attr:`impls`."""
        times: dict[str, dict[int, float]] = {}
        for r in records:
            metrics, t = r.get("metrics"), r.get("median_s")
            if str(r["name"]).startswith(self.prefix) and isinstance(metrics, dict) and isinstance(t, float):
                times.setdefault(str(r["impl"]), {})[int(metrics["n"])] = t
        return {impl: times[impl] for impl in self.impls if impl in times}

    def exponents(self, times: dict[str, dict[int, float]]) -> dict[str, Exponents]:
        """impl → its :class:`Exponents`."""
        out: dict[str, Exponents] = {}
        for impl, by_n in times.items():
            sizes = sorted(by_n)
            large = tuple(n for n in sizes if n >= self.fit_min_n)
            last = tuple(sizes[-2:]) if len(sizes) >= 2 else ()
            out[impl] = Exponents(
                large_n=fit_exponent([(float(n), by_n[n]) for n in large]) if len(large) >= 2 else None,
                large_n_sizes=large if len(large) >= 2 else (),
                last_segment=fit_exponent([(float(n), by_n[n]) for n in last]) if last else None,
                last_segment_sizes=last,
                all_n=fit_exponent([(float(n), t) for n, t in by_n.items()]),
            )
        return out

    def write_metrics(self, records: list[dict[str, object]], exponents: dict[str, Exponents]) -> None:
        """Write each implementation's exponents into its scaling records' metrics (those that exist)."""
        for r in records:
            impl = str(r["impl"])
            if str(r["name"]).startswith(self.prefix) and impl in exponents:
                e = exponents[impl]
                derived = {
                    "scaling_exponent": e.large_n,
                    "scaling_exponent_points": float(len(e.large_n_sizes)) if e.large_n is not None else None,
                    "last_segment_exponent": e.last_segment,
                    "all_n_exponent": e.all_n,
                }
                for key, k in derived.items():
                    if k is not None:
                        r["metrics"][key] = k  # type: ignore[index]

    def plot(self, times: dict[str, dict[int, float]], exponents: dict[str, Exponents]) -> bytes:
        """A PNG: log-log median time vs n per implementation, the exponents in the legend, the fitted line dotted
        over the sizes it was fitted on (n ≥ :attr:`fit_min_n`; the textbook's over all n), and grey reference
        slopes n¹, n², n³ over the last decade, through :attr:`reference`'s time at the largest n."""
        import io

        from matplotlib.backends.backend_agg import FigureCanvasAgg  # the Agg backend, no pyplot, no display
        from matplotlib.figure import Figure

        fig = Figure(figsize=self.figsize, dpi=100, layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        sizes = sorted({n for by_n in times.values() for n in by_n})
        if self.shade_unfitted and sizes and sizes[0] < self.fit_min_n:
            ax.axvspan(sizes[0], min(self.fit_min_n, sizes[-1]), color="0.93", zorder=0)
            ax.annotate(
                f"n < {self.fit_min_n}: fixed per-call cost dominates, not fitted",
                (sizes[0], 0.98),
                xycoords=("data", "axes fraction"),
                fontsize=8,
                color="0.4",
                va="top",
            )
        for (impl, by_n), color in zip(times.items(), [f"C{i}" for i in range(10)], strict=False):
            n = np.array(sorted(by_n), dtype=float)
            t = np.array([by_n[int(x)] for x in n]) * 1e6
            e = exponents[impl]
            if impl in self.textbook:
                k, fitted = e.all_n, n
            else:
                k, fitted = e.large_n, np.array(e.large_n_sizes, dtype=float)
            style = "s--" if impl in self.dashed else "o-"
            ax.loglog(n, t, style, color=color, label=self.legend(impl, e), markersize=4)
            if k is not None:
                tf = np.array([by_n[int(x)] for x in fitted]) * 1e6
                c = np.mean(np.log(tf) - k * np.log(fitted))
                ax.loglog(fitted, np.exp(c) * fitted**k, ":", color=color, linewidth=1.5)
        if self.reference in times:
            ref = times[self.reference]
            n_max = max(ref)
            n = np.array([max(min(ref), n_max / 10), n_max], dtype=float)  # one decade
            for k, power in ((1, ""), (2, "²"), (3, "³")):
                t = ref[n_max] * 1e6 * (n / n_max) ** k
                ax.loglog(n, t, "-", color="0.6", linewidth=0.8)
                ax.annotate(f"∝ n{power}", (n[0], t[0]), color="0.4", fontsize=8, ha="right", va="center")
        ax.set_xlabel(self.xlabel)
        ax.set_ylabel("median time per call [µs]")
        ax.set_title(self.title, fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)  # outside: no line hidden
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png")
        return buffer.getvalue()

    def summarise(
        self, records: list[dict[str, object]], *, json_path: str | os.PathLike[str] | None = None
    ) -> Fitted | None:
        """The scaling records' times and exponents, the exponents written into the records
        (:meth:`write_metrics`) and the plot written to :meth:`plot_path` (raises
        :class:`~robokit.errors.OutputError` when it cannot be); ``None`` without scaling records."""
        from robokit._io import write_bytes_atomic

        times = self.times(records)
        if not times:
            return None
        exponents = self.exponents(times)
        self.write_metrics(records, exponents)
        path = write_bytes_atomic(self.plot_path(json_path), self.plot(times, exponents))
        return Fitted(times, exponents, path)
