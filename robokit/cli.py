"""The ``robokit`` command (also ``python -m robokit``).

Subcommands: ``models``, ``map``, ``errata``, ``bench``, ``tour``. Each has ``--help``.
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
