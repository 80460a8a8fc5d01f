"""``wingfield campaign`` and ``wingfield report``: Monte Carlo safety campaigns."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from wingfield.commands.common import (
    InputError,
    Progress,
    check_output_folder,
    prepare_kernels,
    require_extra,
    worker_count,
)

__all__ = ["add_parser"]


def _command_campaign(arguments: argparse.Namespace) -> int:
    from wingfield.campaign import run_campaign
    from wingfield.campaign.runs import engine_of
    from wingfield.io.campaign_file import load_campaign

    if arguments.workers is not None and arguments.scheduler is not None:
        raise ValueError("--workers and --scheduler exclude each other: the cluster has its own")
    # before any work: nothing is flown or written that could not be stored
    require_extra(("pyarrow",), "campaign", "wingfield campaign")
    check_output_folder(arguments.out)
    if arguments.scheduler is not None:
        require_extra(("dask", "distributed"), "dask", "wingfield campaign --scheduler")
    spec = load_campaign(arguments.spec)
    if engine_of(spec) == "compiled":
        # once, here, before the workers start: they load the kernels from the cache
        prepare_kernels(("step",))
    with Progress(spec.runs, spec.name, "run", enabled=not arguments.json) as progress:
        outcome = run_campaign(
            spec,
            arguments.out,
            workers=arguments.workers,
            scheduler=arguments.scheduler,
            resume=arguments.resume,
            progress=progress.update_to,
        )
    summary = outcome.summary
    if arguments.json:
        json.dump(summary, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(_summary_text(summary))
        print(f"results in {Path(arguments.out) / 'runs'}/, summary in {outcome.out}/summary.json")
    return 0


def _summary_text(summary: dict[str, Any]) -> str:
    from wingfield.reports.campaign import format_interval

    if not summary.get("completed"):
        return f"{summary['name']}: no completed runs"
    ratio = summary["risk_ratio"]
    lines = [
        f"{summary['name']}: {summary['completed']} of {summary['runs']} runs",
        f"violations with avoidance: {summary['violations']} "
        f"(rate {summary['violation_rate']:.4g}, "
        f"95% {format_interval(summary['violation_rate_95'], 4)})",
        *(
            [
                f"  of which avoidable: {summary['avoidable_violations']}, unavoidable: "
                f"{summary['unavoidable_violations']} (no escape found)"
            ]
            if "avoidable_violations" in summary
            else []
        ),
        f"violations unmitigated:    {summary['unmitigated_violations']} "
        f"(rate {summary['unmitigated_violation_rate']:.4g})",
        "risk ratio: "
        + ("undefined (no unmitigated violation)" if ratio is None else f"{ratio:.4g}")
        + f", 95% {format_interval(summary['risk_ratio_95'], 4)}",
    ]
    for name, volume in summary["volumes"].items():
        lines.append(
            f"{name} ({volume['radius_m']:g} m): {volume['count']} with avoidance, "
            f"{volume['unmitigated_count']} unmitigated"
        )
    return "\n".join(lines)


def _command_report(arguments: argparse.Namespace) -> int:
    from wingfield.reports.campaign import write_report

    animate = arguments.animate
    try:
        count = int(animate)
    except ValueError:
        count = -1
    if count < 0 or str(count) != animate.strip():
        raise InputError(f"--animate {animate}: must be a whole number, 0 or more")
    require_extra(("pyarrow",), "campaign", "wingfield report")
    path = write_report(Path(arguments.dir), animate=count)
    print(f"wrote {path}")
    return 0


def add_parser(commands: Any) -> None:
    """Add the ``campaign`` and ``report`` subcommands."""
    campaign = commands.add_parser(
        "campaign",
        help="fly a Monte Carlo safety campaign (each run with and without avoidance)",
        description="Fly the encounters of a campaign spec (TOML), each with the guidance law "
        "and unmitigated, into Parquet part files in DIR/runs/ and statistics in "
        "DIR/summary.json.",
    )
    campaign.add_argument("spec", metavar="SPEC", help="campaign spec file (.toml)")
    campaign.add_argument("--out", required=True, metavar="DIR", help="campaign folder")
    campaign.add_argument(
        "--workers",
        type=worker_count,
        metavar="N",
        help="local worker processes (default: all cores; 1: in this process)",
    )
    campaign.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="send the batches to this Dask scheduler instead (needs wingfield[dask])",
    )
    campaign.add_argument(
        "--resume",
        action="store_true",
        help="finish the campaign in DIR: fly only the batches without a part file",
    )
    campaign.add_argument("--json", action="store_true", help="print the summary as JSON")
    campaign.set_defaults(handler=_command_campaign)

    report = commands.add_parser(
        "report",
        help="write a Markdown report with plots of a campaign",
        description="Write DIR/report.md and its PNG plots from a campaign folder.",
    )
    report.add_argument("dir", metavar="DIR", help="campaign folder")
    report.add_argument(
        "--animate",
        metavar="N",
        default="3",
        help="fly the N worst encounters (smallest separation over b) again and write "
        "DIR/worst-K-run-ID.gif of each (default 3; 0: none)",
    )
    report.set_defaults(handler=_command_report)
