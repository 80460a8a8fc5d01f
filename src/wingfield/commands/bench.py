"""``wingfield bench``: run the benchmark suite (see :mod:`wingfield.bench`)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from wingfield.commands.common import prepare_kernels

__all__ = ["add_parser"]

#: The kernel families the benchmarks run.
FAMILIES_TO_PREPARE = ("step", "onboard", "field", "neighbours")


def _command_bench(arguments: argparse.Namespace) -> int:
    from wingfield.bench.runner import FULL_JOBS, QUICK_JOBS, format_table, run_jobs

    jobs = QUICK_JOBS if arguments.quick else FULL_JOBS
    if arguments.case:
        known = {case for case, _, _ in FULL_JOBS}
        unknown = sorted(set(arguments.case) - known)
        if unknown:
            raise ValueError(
                f"--case: unknown case {', '.join(unknown)} (known: {', '.join(sorted(known))})"
            )
        jobs = tuple(job for job in jobs if job[0] in arguments.case)

    def progress(job: tuple[str, str, int]) -> None:
        print(f"bench: {job[0]} {job[1]} {job[2]}", file=sys.stderr, flush=True)

    # every kernel family once, before the jobs (each in a fresh process) load them
    prepare_kernels(FAMILIES_TO_PREPARE, parallel=True)

    records: list[dict[str, Any]] = run_jobs(jobs, arguments.quick, progress=progress)
    if arguments.json:
        json.dump(records, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(format_table(records))
    return 0


def add_parser(commands: Any) -> None:
    """Add the ``bench`` subcommand to the CLI's sub-parsers."""
    bench = commands.add_parser(
        "bench",
        help="run the speed benchmarks (compiled kernels against numpy and the limits)",
        description="Run the benchmark cases (allpairs, swarm, traffic, latency, encounters), "
        "each in a fresh process, and print a table or JSON records with the ratios. The "
        "swarm case also flies RVO2 (ORCA) on its circle where RVO2's sources are installed "
        "(pip install 'wingfield[rvo2]') and a C++ compiler with OpenMP is at hand.",
    )
    bench.add_argument(
        "--quick",
        action="store_true",
        help="small sizes: about a minute (two on a first run, which compiles the kernels)",
    )
    bench.add_argument("--json", action="store_true", help="print a JSON list of records")
    bench.add_argument(
        "--case",
        action="append",
        metavar="NAME",
        help="run only this case (repeatable): allpairs, swarm, traffic, latency, encounters",
    )
    bench.set_defaults(handler=_command_bench)
