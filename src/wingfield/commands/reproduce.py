"""``wingfield reproduce``: every figure of the paper and the reproduction report."""

from __future__ import annotations

import argparse
import os
from typing import Any

from wingfield.commands.common import (
    Progress,
    check_output_folder,
    elapsed_reporter,
    prepare_kernels,
    worker_count,
)

__all__ = ["add_parser"]


def add_parser(commands: Any) -> None:
    """Add the ``reproduce`` subcommand to the ``wingfield`` sub-parsers ``commands``."""
    parser = commands.add_parser(
        "reproduce",
        help="regenerate every figure of the paper and the reproduction report",
        description="Fly the built-in scenarios with the default law and the variants that "
        "settle the paper's ambiguities (force form, attraction, Gamma, tie-break, circular "
        "contours, classic APF, jitter suppression, gain sensitivity), write the figures "
        "fig1a ... fig6b and reproduction.md into DIR. Flights run on the compiled engine "
        "where it has their law (equal to the numpy engine to rounding), so the first run "
        "compiles the kernels.",
    )
    parser.add_argument(
        "--out", default="reproduction", metavar="DIR", help="output folder (default reproduction)"
    )
    parser.add_argument(
        "--workers",
        type=worker_count,
        default=os.cpu_count() or 1,
        help="worker processes for the flights (default: all cores); the report does not "
        "depend on it",
    )
    parser.set_defaults(handler=_run)


def _run(arguments: argparse.Namespace) -> int:
    from wingfield.reports.reproduction import reproduce

    check_output_folder(arguments.out)
    prepare_kernels(("step",))
    with Progress(0, "flying", "flight", interval=5.0) as flights:
        result = reproduce(
            arguments.out,
            workers=arguments.workers,
            progress=elapsed_reporter(),
            flights_progress=flights.update_to,
        )
    for path in result.figures:
        print(f"wrote {path}")
    print(f"wrote {result.report}")
    return 0
