"""Side-by-side timing: several implementations of one concept measured in the same process, interleaved.

The machine is shared and noisy, so absolute times mean little. Each *round* times a batch of calls of every
implementation in turn, back to back, in an order shuffled from round to round. The reported time of an implementation is the median over rounds of its
per-call time; the ratio of two implementations is the median over rounds of the ratio of their per-call
times in the same round (:func:`ratio`), a paired comparison in which a slow phase of the machine, which hits
both sides of a round alike, cancels.
"""

from __future__ import annotations

import random
import statistics
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Timing:
    median_s: float  #: median over rounds of the per-call time [s]
    rounds: int
    calls_per_round: int
    samples: tuple[float, ...]  #: per-call time of each round [s]


def ratio(a: Timing, b: Timing | None) -> float | None:
    """Median over rounds of a's per-call time divided by b's in the same round (None without b)."""
    if b is None:
        return None
    return statistics.median(x / y for x, y in zip(a.samples, b.samples, strict=True))


def _calls_for(fn: Callable[[], object], target_s: float) -> int:
    """Number of calls so that one batch of ``fn`` lasts about ``target_s``.

    ``fn`` runs once untimed first: a cold first call (caches, lazily built requests) would otherwise make
    the batch one call long, and a one-call batch pays alone for the caches its predecessor in the round
    left cold (measured: 2× on a 60 µs call after a 40 ms one).
    """
    fn()
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt >= target_s / 4 or n >= 1 << 20:
            return max(1, int(n * target_s / max(dt, 1e-9)))
        n *= 4


def compare(
    impls: Mapping[str, Callable[[], object]], *, rounds: int = 15, batch_s: float = 2e-3
) -> dict[str, Timing]:
    """Time every zero-argument callable of ``impls`` side by side; see the module docstring."""
    sizes = {name: _calls_for(fn, batch_s) for name, fn in impls.items()}
    samples: dict[str, list[float]] = {name: [] for name in impls}
    perf = time.perf_counter
    names, shuffle = list(impls), random.Random(0)
    for _ in range(rounds):
        # a fresh order each round (seeded): no implementation always runs after the same neighbour (a slow one
        # leaves caches, branch predictors and the allocator in a state that its successor pays for)
        for name in shuffle.sample(names, len(names)):
            fn = impls[name]
            n = sizes[name]
            t0 = perf()
            for _ in range(n):
                fn()
            samples[name].append((perf() - t0) / n)
    return {name: Timing(statistics.median(s), rounds, sizes[name], tuple(s)) for name, s in samples.items()}
