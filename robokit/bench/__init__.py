"""Benchmarks: robokit's fast path, the textbook path and the raw Pinocchio call, side by side in one process.

``robokit bench [TOPIC ...] [--json FILE] [--quick]`` runs :func:`run`. Each topic module yields
:class:`Case` objects: one concept (a function of the notes) with its implementations as zero-argument
callables, the accuracy of each against the fast path measured on a sample of inputs (near-singular ones
included), and optional speed targets. Times are medians of interleaved rounds (:mod:`robokit.bench.timing`);
what matters are the ratios (medians of per-round ratios), which the JSON records carry next to the medians.
"""

from __future__ import annotations

import gc
import json
import math
import os
import platform
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from robokit._io import write_text_atomic
from robokit.bench.timing import compare, ratio

#: Implementation names, in display order.
IMPLS = ("robokit", "pinocchio", "textbook")


@dataclass(frozen=True)
class Target:
    """``impl`` must run within ``factor`` × the time of ``baseline`` (as measured by this benchmark)."""

    impl: str
    baseline: str
    factor: float


@dataclass(frozen=True)
class Case:
    topic: str
    name: str
    section: str
    robot: str
    impls: dict[str, Callable[[], object]]
    max_error: dict[str, float] = field(default_factory=dict)  #: per impl, against the robokit fast path
    targets: tuple[Target, ...] = ()
    note: str = ""
    #: the impl every ``ratio_to_baseline`` divides by (cases whose impls are not robokit/pinocchio/textbook,
    #: e.g. the broad-phase methods, are shown in a table of their own, one line per impl)
    baseline: str = "robokit"
    #: per impl, further measured quantities shown and recorded beside the time (iterations, pairs, ...)
    metrics: dict[str, dict[str, float]] = field(default_factory=dict)
    #: rounds for this case (``None``: the run's default); slow cases (N = 10 000 objects) take fewer
    rounds: int | None = None
    #: per impl, fields set at the top level of its record, over the harness's (``final_cost``, ``iterations``,
    #: ...); an impl named here and not in ``impls`` (timed by the topic itself, or by a peer in its own
    #: process) gets a record of the case's fields and these alone, its ``median_s`` among them
    fields: dict[str, dict[str, object]] = field(default_factory=dict)


def _topics() -> dict[str, Callable[[bool, np.random.Generator], Iterator[Case]]]:
    from robokit.bench import batch, collision, contact, control, dynamics, ik, kinematics, planning, spatial

    return {
        "spatial": spatial.cases,
        "kinematics": kinematics.cases,
        "dynamics": dynamics.cases,
        "collision": collision.cases,
        "ik": ik.cases,
        "contact": contact.cases,
        "planning": planning.cases,
        "control": control.cases,
        "batch": batch.cases,
    }


def _summaries(json_path: str | None = None) -> dict[str, Callable[[list[dict[str, object]]], str]]:
    """Per topic (optional): ``summary(records) -> str``, called on the topic's timed records; it may add
    derived fields to their ``metrics`` (e.g. fitted scaling exponents) and returns lines echoed after the
    topic's table ("" for none). ``json_path``: the run's JSON file, beside which plots go."""
    from functools import partial

    from robokit.bench import batch, collision, contact, control, dynamics, ik, planning

    return {
        "collision": collision.summary,
        "dynamics": partial(dynamics.summary, json_path=json_path),
        "ik": ik.summary,
        "contact": partial(contact.summary, json_path=json_path),
        "planning": planning.summary,
        "control": control.summary,
        "batch": batch.summary,
    }


TOPICS = ("spatial", "kinematics", "dynamics", "collision", "ik", "contact", "planning", "control", "batch")


def run(
    topics: Iterable[str] = TOPICS,
    *,
    quick: bool = False,
    json_path: str | None = None,
    seed: int = 0,
    progress: bool = True,
    echo: Callable[[str], None] = print,
) -> list[dict[str, object]]:
    """Run the benchmark topics and return (and optionally write) the JSON records.

    Each record: ``{topic, name, section, robot, impl, median_s, max_error, ratio_to_robokit,
    ratio_to_pinocchio, rounds, calls_per_round}``; each :class:`Target` adds a record field
    ``targets`` on the impl it concerns: ``[{baseline, factor, ratio, met}]``.
    """
    available = _topics()
    unknown = [t for t in topics if t not in available]
    if unknown:
        from robokit.errors import InvalidArgument

        raise InvalidArgument(f"unknown benchmark topic(s) {unknown}; choose from {sorted(available)}")
    summaries = _summaries(json_path)
    rng = np.random.default_rng(seed)
    # one BLAS thread, like Pinocchio: dense linear algebra timed on a shared machine is otherwise dominated by
    # thread contention (a 100 × 100 inverse measured 300× slower with two threads on a loaded 2-core VM)
    with threadpool_limits(limits=1):
        records = _run_topics(topics, available, summaries, rng, quick=quick, progress=progress, echo=echo)
        # what the pools were while timing, read at the end so that a library loaded during the run is listed
        # (threadpool_limits only limits the ones loaded when it is entered); numpy and scipy each ship an
        # OpenBLAS, told apart by the file name
        blas_threads: list[dict[str, object]] = [
            {
                "library": os.path.basename(str(pool.get("filepath", ""))),
                "user_api": pool.get("user_api"),
                "internal_api": pool.get("internal_api"),
                "num_threads": pool.get("num_threads"),
            }
            for pool in threadpool_info()
        ]
    if json_path:
        write_json(json_path, records, quick=quick, seed=seed, blas_threads=blas_threads)
    return records


def _run_topics(
    topics: Iterable[str],
    available: dict[str, Callable[[bool, np.random.Generator], Iterator[Case]]],
    summaries: dict[str, Callable[[list[dict[str, object]]], str]],
    rng: np.random.Generator,
    *,
    quick: bool,
    progress: bool,
    echo: Callable[[str], None],
) -> list[dict[str, object]]:
    from tqdm import tqdm

    rounds = 7 if quick else 41
    records: list[dict[str, object]] = []
    for topic in topics:
        cases = list(available[topic](quick, rng))
        bar = tqdm(cases, desc=f"bench {topic}", unit="case", disable=not progress, leave=False)
        topic_records = []
        for case in bar:
            bar.set_postfix_str(f"{case.name} {case.robot}".strip())
            case_rounds = rounds if case.rounds is None else min(rounds, case.rounds)
            # no garbage-collector pause inside a timed batch (as timeit does): a full collection of a large
            # heap (the collision topic's scenes of 10 000 objects) takes 0.1 s and would land on one impl
            gc.collect()
            gc_was_enabled = gc.isenabled()
            gc.disable()
            try:
                timings = compare(case.impls, rounds=case_rounds, batch_s=1e-3 if quick else 4e-3)
            finally:
                if gc_was_enabled:
                    gc.enable()
            for impl, t in timings.items():
                rec: dict[str, object] = {
                    "topic": case.topic,
                    "name": case.name,
                    "section": case.section,
                    "robot": case.robot,
                    "impl": impl,
                    "median_s": t.median_s,
                    "max_error": case.max_error.get(impl, 0.0 if impl == "robokit" else None),
                    "ratio_to_robokit": ratio(t, timings.get("robokit")),
                    "ratio_to_pinocchio": ratio(t, timings.get("pinocchio")),
                    "baseline": case.baseline,
                    "ratio_to_baseline": ratio(t, timings.get(case.baseline)),
                    "rounds": t.rounds,
                    "calls_per_round": t.calls_per_round,
                }
                tg = [
                    {"baseline": g.baseline, "factor": g.factor, "ratio": r, "met": r <= g.factor}
                    for g in case.targets
                    if g.impl == impl and g.baseline in timings
                    for r in (ratio(t, timings[g.baseline]) or math.inf,)
                ]
                if tg:
                    rec["targets"] = tg
                if case.note:
                    rec["note"] = case.note
                if impl in case.metrics:
                    rec["metrics"] = dict(case.metrics[impl])
                rec.update(case.fields.get(impl, {}))
                topic_records.append(rec)
            for impl, extra in case.fields.items():
                if impl not in timings:
                    rec = {
                        "topic": case.topic,
                        "name": case.name,
                        "section": case.section,
                        "robot": case.robot,
                    }
                    rec.update(impl=impl, max_error=case.max_error.get(impl), baseline=case.baseline)
                    if case.note:
                        rec["note"] = case.note
                    if impl in case.metrics:
                        rec["metrics"] = dict(case.metrics[impl])
                    topic_records.append({**rec, **extra})
        bar.close()
        echo(format_table(topic, topic_records))
        summarize = summaries.get(topic)
        text = summarize(topic_records) if summarize is not None else ""
        if text:
            echo(text)
        records.extend(topic_records)
    return records


def write_json(
    path: str,
    records: list[dict[str, object]],
    *,
    quick: bool,
    seed: int,
    blas_threads: list[dict[str, object]] | None = None,
) -> None:
    """Write the records with a small header (machine, versions); non-finite floats become strings.

    ``blas_threads``: the thread pools (BLAS, OpenMP) as threadpoolctl reported them while the records were
    timed (:func:`run` passes what it read inside its one-thread limit); ``None`` is written as ``null``,
    unknown."""
    import pinocchio

    def clean(x: object) -> object:
        if isinstance(x, float) and not math.isfinite(x):
            return str(x)
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, list):
            return [clean(v) for v in x]
        return x

    doc = {
        "machine": {
            "python": platform.python_version(),
            "processor": platform.machine(),
            "cpus": os.cpu_count(),
            "pinocchio": pinocchio.__version__,
            "numpy": np.__version__,
            "blas_threads": blas_threads,
        },
        "quick": quick,
        "seed": seed,
        "records": clean(records),
    }
    write_text_atomic(path, json.dumps(doc, indent=1))


def _cell(record: dict[str, object], key: str, spec: str, scale: float = 1.0) -> str:
    value = record.get(key)
    width = int(spec.split(".")[0])
    return format(float(value) * scale, spec) if isinstance(value, (int, float)) else f"{'—':>{width}}"


def format_table(topic: str, records: list[dict[str, object]]) -> str:
    """One line per (case, robot): medians in µs, ratios to robokit and to raw Pinocchio, textbook accuracy.

    Cases with other implementations (methods compared with each other) get one line per implementation:
    median, ratio to the case's baseline, error, and the case's further metrics.
    """
    rows: dict[tuple[str, str], dict[str, dict[str, object]]] = {}
    for r in records:
        rows.setdefault((str(r["name"]), str(r["robot"])), {})[str(r["impl"])] = r
    lines = [
        f"\n== bench {topic} (medians of interleaved rounds; ratios are medians of per-round ratios; "
        "compare ratios, not absolute times)"
    ]
    standard = {k: v for k, v in rows.items() if set(v) <= set(IMPLS)}
    wide = max([24, *(len(name) for name, _ in standard)])  # the concept column fits the longest name
    if standard:
        lines.append(
            f"{'concept':<{wide}} {'robot':<8} {'robokit µs':>10} {'raw pin µs':>10} {'robokit/raw':>11} "
            f"{'textbook µs':>11} {'textbook/robokit':>16} {'textbook err':>12}  target"
        )
    for (name, robot), by in standard.items():
        rk, raw, tb = by.get("robokit", {}), by.get("pinocchio", {}), by.get("textbook", {})
        lines.append(
            f"{name:<{wide}} {robot:<8} {_cell(rk, 'median_s', '10.3f', 1e6)} {_cell(raw, 'median_s', '10.3f', 1e6)} "
            f"{_cell(rk, 'ratio_to_pinocchio', '11.2f')} {_cell(tb, 'median_s', '11.3f', 1e6)} "
            f"{_cell(tb, 'ratio_to_robokit', '16.1f')} {_cell(tb, 'max_error', '12.1e')}  {_targets(by)}"
        )
    for (name, robot), by in rows.items():
        if (name, robot) in standard:
            continue
        base = next(iter(by.values()))["baseline"]
        lines.append(f"{name} {robot}".strip() + f"   (ratios to {base})")
        for impl, r in by.items():
            metrics = "  ".join(f"{k}={v:.4g}" for k, v in r.get("metrics", {}).items())  # type: ignore[attr-defined]
            lines.append(
                f"    {impl:<22} {_cell(r, 'median_s', '12.3f', 1e6)} µs {_cell(r, 'ratio_to_baseline', '9.2f')}× "
                f"err {_cell(r, 'max_error', '9.1e')}  {metrics}  {_targets({impl: r})}".rstrip()
            )
    return "\n".join(lines)


def _targets(by: dict[str, dict[str, object]]) -> str:
    return " ".join(
        f"{r['impl']}/{g['baseline']} ≤ {g['factor']}×: {'met' if g['met'] else 'MISSED'}"
        for r in by.values()
        for g in r.get("targets", [])  # type: ignore[attr-defined]
    )
