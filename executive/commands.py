"""The evaluation commands of the executive: `sweep`, `study` and `bench`.

Each has an `add_*_arguments(parser)` that executive/cli.py calls and a
`cmd_*(args) -> exit status`. The work is in executive/sweep.py (running),
executive/report.py (aggregating), executive/study.py and
executive/bench.py; this module only turns arguments into calls.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from executive.errors import EXIT_OK, BadInput

DEFAULT_POLICIES = "principled,autonomous,operator,threshold:1,threshold:2,threshold:3,oracle"
DEFAULT_OPERATORS = "novice,intermediate,expert"


def _names(text: str, what: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise BadInput(f"--{what} needs at least one name")
    return names


def add_sweep_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("mission", metavar="MISSION")
    p.add_argument("--runs", type=int, required=True, help="campaigns per policy and operator")
    p.add_argument("--policies", default=DEFAULT_POLICIES, help=f"default {DEFAULT_POLICIES}")
    p.add_argument("--operators", default=DEFAULT_OPERATORS, help=f"default {DEFAULT_OPERATORS}")
    p.add_argument("--seed", type=int, default=0, help="the sweep's seed (default 0)")
    p.add_argument(
        "--campaign",
        type=int,
        default=1,
        metavar="K",
        help="missions in a row sharing a store, so operators learn across them (default 1)",
    )
    p.add_argument("--out", default="sweep", metavar="DIR", help="output folder (default sweep)")
    p.add_argument("--engine", choices=("local", "dask"), default="local")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler (default: local cluster)")
    p.add_argument("--chunk", type=int, default=None, help="work units per task sent to a worker")
    p.add_argument("--resume", action="store_true", help="run only what DIR does not hold yet")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def cmd_sweep(args: argparse.Namespace) -> int:
    from executive import report
    from executive.engines import make_engine
    from executive.sweep import SweepSpec, check_spec, execute

    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be at least 1, got {args.workers}")
    if args.chunk is not None and args.chunk < 1:
        raise BadInput(f"--chunk must be at least 1, got {args.chunk}")
    spec = SweepSpec(
        mission=os.path.abspath(args.mission),
        runs=args.runs,
        policies=_names(args.policies, "policies"),
        operators=_names(args.operators, "operators"),
        seed=args.seed,
        campaign=args.campaign,
    )
    check_spec(spec)

    def progress(done: int, total: int, seconds: float) -> None:
        if not args.quiet:
            print(f"\r{done}/{total} units, {seconds:.0f} s", end="", file=sys.stderr, flush=True)

    engine = make_engine(args.engine, args.workers, args.scheduler)
    try:
        counts = execute(spec, args.out, engine, resume=args.resume, chunk=args.chunk,
                         progress=progress)  # fmt: skip
    except BaseException:
        engine.abort()
        if not args.quiet:
            print(file=sys.stderr)
        raise
    engine.close()
    if not args.quiet:
        print(file=sys.stderr)
    summary = report.write_outputs(spec, args.out, plots=not args.no_plots)
    print(report.table_text(summary))
    print(
        f"\n{counts['ran']} units run, {counts['skipped']} already done "
        f"({spec.campaign} missions each) on {args.engine} with {engine.workers} workers "
        f"in {counts['wall_seconds']:.1f} s; results in {args.out}/"
    )
    return EXIT_OK


def add_study_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--operators", type=int, default=200, help="simulated operators per family")
    p.add_argument("--trials", type=int, default=20, help="trials per operator")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", metavar="DIR", help="write study.json and learning_error.png here")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def cmd_study(args: argparse.Namespace) -> int:
    from executive import study

    if args.operators < 1:
        raise BadInput(f"--operators must be at least 1, got {args.operators}")
    if args.trials < study.START + 2:
        raise BadInput(f"--trials must be at least {study.START + 2}, got {args.trials}")
    result = study.run_study(args.operators, args.trials, args.seed)
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "study.json"), "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)
        study.plot_by_trial(result, os.path.join(args.out, "learning_error.png"))
    print(json.dumps(result) if args.json else study.text(result))
    return EXIT_OK


def add_bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("mission", metavar="MISSION")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument(
        "--sweep-runs", type=int, default=8, help="missions in the throughput figure (default 8)"
    )


def cmd_bench(args: argparse.Namespace) -> int:
    from executive import bench

    if args.sweep_runs < 2:
        raise BadInput(f"--sweep-runs must be at least 2, got {args.sweep_runs}")
    figures = bench.run_bench(args.mission, seed=args.seed, sweep_runs=args.sweep_runs)
    print(json.dumps(figures) if args.json else bench.text(figures))
    return EXIT_OK
