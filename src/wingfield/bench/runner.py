"""Run the benchmark cases, each in a fresh subprocess, and compare them side by side.

Each job (a case, an engine, a size) runs as ``python -m wingfield.bench.runner --child``
in its own process, so that its peak resident memory (``ru_maxrss``) is its own and no
compiled code or cache warmth leaks from one case into another's clock. The parent
adds the ratios that the performance page reports:

- ``allpairs`` kernel against plain numpy, against the compute-bound probe measured in
  the same run, and against the reference bound of 9e8 pair evaluations/s (the
  estimate for the Cauchy pair on this kind of 2-core machine);
- ``swarm`` kernel against numpy + scipy's cKDTree; against RVO2 flown on the same
  circle in the same run, on as many threads (where RVO2's sources and a C++ compiler
  are at hand, :mod:`wingfield.bench.rvo2`); and against the figures the issue quotes
  for RVO2 on this machine kind: 1.7e6 agent-steps/s on one thread, 2.9-4.9e6 on two.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__ = [
    "FULL_JOBS",
    "KERNEL_ENGINES",
    "QUICK_JOBS",
    "REFERENCE",
    "add_ratios",
    "format_table",
    "main",
    "merge_rounds",
    "run_job",
    "run_jobs",
]

Record = dict[str, Any]
Job = tuple[str, str, int]

#: ``(case, engine, size)`` of a full run. ``size`` is agents, obstacles for latency,
#: encounters for encounters, rows of the probe. ``kernel@1``: the compiled kernel on
#: one thread (``NUMBA_NUM_THREADS=1``); ``kernel@spin``: on two, with GNU OpenMP's own
#: wait policy (threads spin up to ``GOMP_SPINCOUNT=300000`` times between parallel
#: regions) instead of wingfield's short spin (3000), as on a machine the swarm has to
#: itself; ``kernel@passive``: threads that sleep at once (``OMP_WAIT_POLICY=PASSIVE``).
#: ``rvo2`` right after the kernel it is compared with; that group runs
#: :data:`COMPARISON_ROUNDS` times in turn (this machine's speed drifts from one minute to
#: the next), and :func:`run_jobs` keeps each job's best round. Without RVO2 its records
#: say why and carry no figures.
COMPARISON_ROUNDS = 5
_SWARM_COMPARISON: tuple[Job, ...] = (
    ("swarm", "kernel", 5000),
    ("swarm", "rvo2", 5000),
    ("swarm", "kernel@1", 5000),
    ("swarm", "rvo2@1", 5000),
    ("swarm", "kernel@spin", 5000),
)
FULL_JOBS: tuple[Job, ...] = (
    ("allpairs", "kernel", 1000),
    ("allpairs", "numpy", 1000),
    ("allpairs", "probe", 1000),
    ("allpairs", "kernel", 5000),
    ("allpairs", "kernel@1", 5000),
    ("allpairs", "numpy", 5000),
    ("swarm", "kernel", 1000),
    ("swarm", "numpy+ckdtree", 1000),
    *(_SWARM_COMPARISON * COMPARISON_ROUNDS),
    ("swarm", "kernel@passive", 5000),
    ("swarm", "numpy+ckdtree", 5000),
    ("traffic", "kernel", 1000),
    ("latency", "kernel", 200),
    ("latency", "numpy", 200),
    ("encounters", "kernel", 4096),
    ("encounters", "numpy", 8),
)
#: A quick run: small sizes, a few steps.
QUICK_JOBS: tuple[Job, ...] = (
    ("allpairs", "kernel", 1000),
    ("allpairs", "numpy", 1000),
    ("allpairs", "probe", 1000),
    ("swarm", "kernel", 1000),
    ("swarm", "numpy+ckdtree", 1000),
    ("swarm", "rvo2", 1000),
    ("traffic", "kernel", 100),
    ("latency", "kernel", 200),
    ("latency", "numpy", 200),
    ("encounters", "kernel", 256),
    ("encounters", "numpy", 2),
)
#: Reference figures quoted, not measured here [per second].
REFERENCE = {
    "compute_bound_pair_evals": 9e8,
    "rvo2_circle_1_thread": 1.7e6,
    "rvo2_circle_2_threads_low": 2.9e6,
    "rvo2_circle_2_threads_high": 4.9e6,
}


def _peak_rss_mb() -> float:
    # Linux reports kilobytes
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


#: The variants of a job (``engine@variant``): the suffix of its records' engine name,
#: the environment it runs with, and the variables taken out of it.
_VARIANTS: dict[str, tuple[str, dict[str, str], tuple[str, ...]]] = {
    "1": ("-1-thread", {"NUMBA_NUM_THREADS": "1"}, ()),
    "spin": ("-spin", {"GOMP_SPINCOUNT": "300000"}, ("OMP_WAIT_POLICY",)),
    "passive": ("-passive", {"OMP_WAIT_POLICY": "PASSIVE"}, ("GOMP_SPINCOUNT",)),
}
#: The engine names of the kernel records (its variants included), which get ratios.
KERNEL_ENGINES = ("kernel", *(f"kernel{suffix}" for suffix, _, _ in _VARIANTS.values()))


def _child(case: str, engine: str, size: int, quick: bool) -> list[Record]:
    from wingfield.bench.cases import CASES

    base, _, variant = engine.partition("@")
    records = CASES[case](size, base, quick)
    for record in records:
        if variant:
            record["engine"] = base + _VARIANTS[variant][0]
        record["peak_rss_mb"] = round(_peak_rss_mb(), 1)
        record["quick"] = quick
    return records


def run_job(job: Job, quick: bool) -> list[Record]:
    """Run one job in a fresh Python process and return its records."""
    case, engine, size = job
    environment = dict(os.environ)
    _, _, variant = engine.partition("@")
    if variant:
        _, setting, removed = _VARIANTS[variant]
        for name in removed:
            environment.pop(name, None)
        environment.update(setting)
    command = [sys.executable, "-m", "wingfield.bench.runner", "--child", case, engine, str(size)]
    if quick:
        command.append("--quick")
    completed = subprocess.run(
        command, capture_output=True, text=True, check=False, env=environment
    )
    if completed.returncode != 0:
        message = completed.stderr.strip().splitlines()
        raise RuntimeError(
            f"benchmark {case}/{engine}/{size} failed: {message[-1] if message else '?'}"
        )
    records: list[Record] = json.loads(completed.stdout)
    return records


def _rate(record: Record) -> float | None:
    value = record.get("agent_steps_per_s")
    if value is None:
        value = record.get("pair_evals_per_s")
    return None if value is None else float(value)


def merge_rounds(records: Sequence[Record]) -> list[Record]:
    """One record per ``(case, engine, n_agents)``: the best of a job's rounds.

    A job that ran more than once (see :data:`COMPARISON_ROUNDS`) keeps the record of its
    fastest round, in the place of its first, with ``round_rates`` (each round's rate,
    in order), ``round_seconds`` (each round's start, seconds into the run) and
    ``round_load_averages``, so that rounds of two engines run next to each other can be
    paired.
    """
    merged: dict[tuple[str, str, int], Record] = {}
    rounds: dict[tuple[str, str, int], list[Record]] = {}
    for record in records:
        key = (record["case"], record["engine"], record["n_agents"])
        rounds.setdefault(key, []).append(record)
        best = merged.get(key)
        rate = _rate(record)
        if best is None or (rate is not None and (_rate(best) or 0.0) < rate):
            merged[key] = record
    result = []
    for key, best in merged.items():
        if len(rounds[key]) > 1:
            best = dict(best)
            best["round_rates"] = [_rate(record) for record in rounds[key]]
            best["round_seconds"] = [record.get("started_s") for record in rounds[key]]
            best["round_load_averages"] = [record.get("load_average") for record in rounds[key]]
        result.append(best)
    return result


def run_jobs(
    jobs: Sequence[Job], quick: bool, progress: Callable[[Job], None] | None = None
) -> list[Record]:
    """Run every job in turn (each in its own process), merge repeated jobs' rounds
    (:func:`merge_rounds`) and add the ratios."""
    records: list[Record] = []
    start = time.perf_counter()
    for job in jobs:
        if progress is not None:
            progress(job)
        started = round(time.perf_counter() - start, 1)
        # the machine's load when the job began (1-minute average): a busy host explains
        # a slow row
        load = round(os.getloadavg()[0], 2)
        for record in run_job(job, quick):
            record["started_s"] = started
            record["load_average"] = load
            records.append(record)
    return add_ratios(merge_rounds(records))


def _find(records: Sequence[Record], case: str, engine: str, n_agents: int) -> Record | None:
    for record in records:
        if (record["case"], record["engine"], record["n_agents"]) == (case, engine, n_agents):
            return record
    return None


def _paired_ratios(record: Record, other: Record) -> list[float]:
    """Round by round, ``record``'s rate over ``other``'s (rounds run side by side)."""
    mine = record.get("round_rates") or []
    theirs = other.get("round_rates") or []
    return [
        first / second
        for first, second in zip(mine, theirs, strict=False)
        if first is not None and second
    ]


def add_ratios(records: list[Record]) -> list[Record]:
    """Add a ``ratios`` mapping to the kernel records that have something to compare to."""
    for record in records:
        if record["engine"] not in KERNEL_ENGINES:
            continue
        ratios: dict[str, float] = {}
        n_agents = record["n_agents"]
        if record["case"] == "allpairs":
            rate = record["pair_evals_per_s"]
            numpy = _find(records, "allpairs", "numpy", n_agents)
            probe = _find(records, "allpairs", "probe", 1000)
            if numpy is not None:
                ratios["vs_numpy"] = rate / numpy["pair_evals_per_s"]
            if probe is not None:
                ratios["vs_probe"] = rate / probe["pair_evals_per_s"]
            ratios["vs_bound_9e8"] = rate / REFERENCE["compute_bound_pair_evals"]
        elif record["case"] == "swarm":
            rate = record["agent_steps_per_s"]
            tree = _find(records, "swarm", "numpy+ckdtree", n_agents)
            if tree is not None:
                ratios["vs_numpy_ckdtree"] = rate / tree["agent_steps_per_s"]
            measured = _find(
                records,
                "swarm",
                "rvo2-1-thread" if record["engine"] == "kernel-1-thread" else "rvo2",
                n_agents,
            )
            if measured is not None and measured["agent_steps_per_s"] is not None:
                ratios["vs_rvo2_measured"] = rate / measured["agent_steps_per_s"]
                paired = _paired_ratios(record, measured)
                if paired:
                    ratios["vs_rvo2_measured_round_median"] = statistics.median(paired)
            ratios["vs_rvo2_1_thread_1.7e6"] = rate / REFERENCE["rvo2_circle_1_thread"]
            if record["engine"] != "kernel-1-thread":
                ratios["vs_rvo2_2_threads_2.9e6"] = rate / REFERENCE["rvo2_circle_2_threads_low"]
                ratios["vs_rvo2_2_threads_4.9e6"] = rate / REFERENCE["rvo2_circle_2_threads_high"]
        elif record["case"] in ("latency", "encounters"):
            numpy = _find(records, record["case"], "numpy", n_agents)
            if numpy is not None and record["case"] == "latency":
                ratios["numpy_p99_over_kernel_p99"] = numpy["p99_us"] / record["p99_us"]
            if numpy is not None and record["case"] == "encounters":
                ratios["vs_numpy"] = record["encounters_per_s"] / numpy["encounters_per_s"]
        if ratios:
            record["ratios"] = {key: round(value, 3) for key, value in ratios.items()}
    return records


def _number(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    return f"{value:.3g}"


def format_table(records: Sequence[Record]) -> str:
    """A plain-text table of the records, then their ratios."""
    columns = (
        ("case", "case"),
        ("engine", "engine"),
        ("N", "n_agents"),
        ("steps", "steps"),
        ("agent-steps/s", "agent_steps_per_s"),
        ("pairs/s", "pair_evals_per_s"),
        ("p50 us", "p50_us"),
        ("p99 us", "p99_us"),
        ("enc/s", "encounters_per_s"),
        ("reached", "all_reached"),
        ("violations", "violations"),
        ("compile s", "compile_s"),
        ("RSS MB", "peak_rss_mb"),
    )
    rows = [[title for title, _ in columns]]
    for record in records:
        rows.append(
            [
                record[key] if key in ("case", "engine") else _number(record.get(key))
                for _, key in columns
            ]
        )
    widths = [max(len(str(row[index])) for row in rows) for index in range(len(columns))]
    lines = []
    for row in rows:
        lines.append(
            "  ".join(str(cell).rjust(width) for cell, width in zip(row, widths, strict=True))
        )
    for record in records:
        for name, value in record.get("ratios", {}).items():
            lines.append(f"{record['case']} N={record['n_agents']}: {name} = {value:.3g}")
        if record.get("unavailable"):
            lines.append(
                f"{record['case']} {record['engine']} N={record['n_agents']} not run: "
                f"{record['unavailable']}"
            )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m wingfield.bench`` (and the child mode the runner uses)."""
    parser = argparse.ArgumentParser(
        prog="python -m wingfield.bench", description="Run wingfield's benchmarks."
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="small sizes: about a minute (two on a first run, which compiles the kernels)",
    )
    parser.add_argument("--json", action="store_true", help="print a JSON list of records")
    parser.add_argument("--child", nargs=3, metavar=("CASE", "ENGINE", "SIZE"), help="internal")
    arguments = parser.parse_args(argv)
    if arguments.child is not None:
        case, engine, size = arguments.child
        json.dump(_child(case, engine, int(size), arguments.quick), sys.stdout)
        return 0
    records = run_jobs(
        QUICK_JOBS if arguments.quick else FULL_JOBS,
        arguments.quick,
        progress=lambda job: print(f"running {job[0]} {job[1]} {job[2]}", file=sys.stderr),
    )
    if arguments.json:
        json.dump(records, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(format_table(records))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
