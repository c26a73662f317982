"""The ``robokit`` command (also ``python -m robokit``).

Subcommands: ``models``, ``map``, ``errata``, ``bench``, ``sweep``, ``tour``. Each has ``--help``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence


def _write_json(path: str, payload: object) -> None:
    from robokit._io import write_text_atomic

    write_text_atomic(path, json.dumps(payload, indent=1, ensure_ascii=False))
    print(f"wrote {path}")


def _cmd_models(args: argparse.Namespace) -> int:
    from robokit import available_models

    models = available_models()
    if args.json:
        _write_json(
            args.json,
            [
                {"name": m.name, "source": m.source, "description": m.description, "free_flyer": m.free_flyer}
                for m in models
            ],
        )
        return 0
    print(f"{'name':<28} {'source':<20} {'root':<11} description")
    for m in models:
        print(f"{m.name:<28} {m.source:<20} {'free-flyer' if m.free_flyer else 'fixed':<11} {m.description}")
    print(f"\n{len(models)} models; load one with robokit.load(name), or pass a URDF path.")
    return 0


def _cmd_map(args: argparse.Namespace) -> int:
    from robokit.course import course_map, format_map

    entries = course_map()
    print(format_map(entries))
    if args.json:
        _write_json(args.json, [e.record() for e in entries])
    return 0


def _cmd_errata(args: argparse.Namespace) -> int:
    from robokit import errata

    results = errata.compute(args.seed)
    print(errata.format_table(results))
    if args.json:
        _write_json(args.json, errata.to_records(results))
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from robokit import bench

    bench.run(
        args.topics or bench.TOPICS,
        quick=args.quick,
        json_path=args.json,
        seed=args.seed,
        progress=not args.no_progress,
    )
    if args.json:
        print(f"wrote {args.json}")
    return 0


def _cmd_tour(args: argparse.Namespace) -> int:
    from robokit.tour import run_tour

    return run_tour(out_dir=args.out, serve=args.serve, quick=args.quick)


def _cmd_sweep(args: argparse.Namespace) -> int:
    import math

    from robokit import batch
    from robokit.batch import sweeps
    from robokit.errors import DaskUnavailable, InvalidArgument

    engine, client = args.engine, None
    if args.scheduler is not None:  # a running `dask scheduler`
        if engine not in (None, "dask"):
            raise InvalidArgument(f"--scheduler needs the dask engine, not --engine {engine}")
        if not batch.dask_available():
            raise DaskUnavailable(
                f"--scheduler {args.scheduler}: connecting to a Dask scheduler needs dask.distributed, which is "
                f"not installed: {batch.DASK_INSTALL} (or run without --scheduler: the processes engine)"
            )
        engine, client = "dask", args.scheduler
    elif engine is None:
        engine = "dask" if batch.dask_available() else "processes"
        if engine == "processes":
            print(
                f"dask.distributed is not installed: the processes engine runs ({batch.DASK_INSTALL} for Dask)"
            )
    common = {
        "engine": engine,
        "workers": None if engine == "serial" or client is not None else args.workers,
        "client": client,
        "rng": args.seed,
        "chunk_size": args.chunk_size,
        "progress": False if args.no_progress else None,
        "resume": not args.fresh,
    }
    if args.sweep == "ik":
        import robokit

        robot = robokit.load(args.robot, free_flyer=False)  # a reachability map is of a fixed base
        robot.frame_id(args.frame)  # an unknown frame fails before any worker starts
        out = args.out or f"sweeps/ik-{robot.name}"
        result: object = sweeps.reachability(robot, args.frame, targets=args.targets, out=out, **common)
    elif args.sweep == "plan":
        out = args.out or f"sweeps/plan-{args.scene}"
        result = sweeps.planning_benchmark(
            args.scene,
            planners=tuple(p for p in args.planners.split(",") if p),
            problems=args.problems,
            seeds=args.seeds,
            time_limit=args.time_limit,
            max_iterations=args.max_iterations or None,
            out=out,
            **common,
        )
    else:
        degrees = _numbers(args.angles, "--angles")
        bad = ", ".join(f"{a:g}" for a in degrees if not 0.0 <= a < 90.0)  # in degrees, as the user gave them
        if bad:
            raise InvalidArgument(f"--angles: expected incline angles in [0, 90) degrees, received {bad}")
        out = args.out or "sweeps/sim-incline"
        result = sweeps.simulation_grid(
            angles=tuple(math.radians(a) for a in degrees),
            mus=_numbers(args.mu, "--mu"),
            dts=_numbers(args.dt, "--dt"),
            duration=args.duration,
            out=out,
            **common,
        )
    print(result.table)  # type: ignore[attr-defined]
    for path in result.files.values():  # type: ignore[attr-defined]
        print(f"wrote {path}")
    return 0


def _numbers(text: str, option: str) -> tuple[float, ...]:
    from robokit.errors import InvalidArgument

    try:
        return tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise InvalidArgument(f"{option}: expected numbers separated by commas, received {text!r}") from None


def _add_sweep_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a sweep on robokit.batch (serial, processes or Dask): a reachability map, a planning "
        "benchmark, a simulation grid",
        description="A sweep over many items on one engine: the same results on serial, processes and Dask. "
        "With dask installed and no --scheduler, a LocalCluster on 127.0.0.1 runs it; on a real cluster, start "
        "`dask scheduler`, then `dask worker ADDRESS` on each machine, then `robokit sweep ... --scheduler "
        "ADDRESS`.",
    )
    kinds = p.add_subparsers(dest="sweep", required=True, metavar="SWEEP")

    def common(q: argparse.ArgumentParser, out: str) -> None:
        where = q.add_mutually_exclusive_group()
        where.add_argument(
            "--workers", type=int, metavar="K", help="worker processes (default: the number of CPUs)"
        )
        where.add_argument(
            "--scheduler",
            metavar="ADDRESS",
            help="a running Dask scheduler (tcp://HOST:8786): its workers run it",
        )
        q.add_argument(
            "--engine",
            choices=("serial", "processes", "dask"),
            help="default: dask when installed (a LocalCluster), else processes",
        )
        q.add_argument("--out", metavar="DIR", help=f"output folder (default: {out})")
        q.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
        q.add_argument("--chunk-size", type=int, metavar="C", help="items per task (default: automatic)")
        q.add_argument("--no-progress", action="store_true", help="no progress bar")
        q.add_argument(
            "--fresh",
            action="store_true",
            help="start again: delete the results a previous run left in --out (default: resume from them)",
        )
        q.set_defaults(func=_cmd_sweep)

    q = kinds.add_parser(
        "ik",
        help="a reachability map: position-only IK on a workspace grid, success and manipulability per cell, "
        "a PNG slice",
    )
    q.add_argument(
        "robot",
        metavar="ROBOT",
        help="a model name (robokit models) or a URDF path, loaded with a fixed base",
    )
    q.add_argument("frame", metavar="FRAME", help="the frame placed on each cell's centre (panda_hand)")
    q.add_argument("--targets", type=int, default=2000, metavar="N", help="about N grid cells (default 2000)")
    common(q, "sweeps/ik-ROBOT")

    q = kinds.add_parser("plan", help="a planning benchmark: problems × seeds × planners on a planning scene")
    q.add_argument(
        "scene", metavar="SCENE", help="panda, talos_arm_shelves, free_flyer_wall, planar, pyroboplan_panda"
    )
    q.add_argument(
        "--planners",
        default="rrt_connect,rrt,prm",
        help="comma-separated planner names (default rrt_connect,rrt,prm)",
    )
    q.add_argument("--problems", type=int, default=5, metavar="N", help="start/goal pairs (default 5)")
    q.add_argument("--seeds", type=int, default=2, metavar="K", help="plans per pair and planner (default 2)")
    q.add_argument(
        "--max-iterations",
        type=int,
        default=5000,
        metavar="M",
        help="iteration budget per plan (default 5000; 0: none, the time limit decides and results depend on "
        "the machine)",
    )
    q.add_argument(
        "--time-limit", type=float, default=10.0, metavar="S", help="seconds per plan (default 10)"
    )
    common(q, "sweeps/plan-SCENE")

    q = kinds.add_parser(
        "sim", help="a simulation grid: the box on an incline over angle × μ × Δt against Coulomb's law"
    )
    q.add_argument("--angles", default="10,20,30,40", help="incline angles [deg] (default 10,20,30,40)")
    q.add_argument("--mu", default="0.3,0.5", help="friction coefficients (default 0.3,0.5)")
    q.add_argument("--dt", default="0.002,0.005", help="time steps [s] (default 0.002,0.005)")
    q.add_argument("--duration", type=float, default=0.4, help="simulated time per cell [s] (default 0.4)")
    common(q, "sweeps/sim-incline")


def build_parser() -> argparse.ArgumentParser:
    from robokit.bench import TOPICS

    parser = argparse.ArgumentParser(
        prog="robokit",
        description="The course notes 'Introduction to Robotics' as a toolkit: models, course map, errata, "
        "benchmarks and a guided tour.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("models", help="list the robot models robokit.load accepts by name")
    p.add_argument("--json", metavar="FILE", help="also write the list as JSON")
    p.set_defaults(func=_cmd_models)

    p = sub.add_parser("map", help="the course map: each section of the notes and what covers it")
    p.add_argument("--json", metavar="FILE", help="write the map as a JSON list of sections")
    p.set_defaults(func=_cmd_map)

    p = sub.add_parser(
        "errata", help="the notes' errors, then remarks: printed vs corrected formulas, measured now"
    )
    p.add_argument("--json", metavar="FILE", help="write the table as a JSON list (each entry has a kind)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random inputs (default 0)")
    p.set_defaults(func=_cmd_errata)

    p = sub.add_parser("bench", help="fast vs textbook vs raw Pinocchio, side by side (medians, ratios)")
    p.add_argument(
        "topics", nargs="*", metavar="TOPIC", help=f"topics to run: {', '.join(TOPICS)} (default: all)"
    )
    p.add_argument("--json", metavar="FILE", help="write the machine-readable records")
    p.add_argument("--quick", action="store_true", help="fewer rounds and inputs (a smoke run, noisier)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random inputs (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("tour", help="walk the chapters and write tour/index.html with the animated scenes")
    p.add_argument("--out", default="tour", metavar="DIR", help="output folder (default: tour)")
    p.add_argument(
        "--serve", action="store_true", help="keep a live Meshcat viewer open instead (Ctrl-C ends)"
    )
    p.add_argument("--quick", action="store_true", help="shorter animations (used by the tests)")
    p.set_defaults(func=_cmd_tour)

    _add_sweep_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from robokit.errors import RobokitError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except RobokitError as exc:
        print(f"robokit: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `robokit errata | head`: the reader left, which is not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
