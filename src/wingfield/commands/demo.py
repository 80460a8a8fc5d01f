"""``wingfield demo``: fly the paper's scenarios, write their figures, print a summary."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from wingfield.commands.common import check_output_folder, fly, summary_rows, write_outputs

__all__ = ["DEMO_SCENARIOS", "add_parser"]

#: The scenarios ``wingfield demo`` flies: the paper's four, then the head-on variants.
DEMO_SCENARIOS = (
    "head-on",
    "narrow-gap",
    "four-uav-crossing",
    "buildings-and-intruder",
    "head-on-uavs",
    "head-on-intruder",
)


def _command(arguments: argparse.Namespace) -> int:
    from wingfield.io import load_scenario
    from wingfield.metrics import scenario_metrics
    from wingfield.viz import plot_field, save_figure

    out = check_output_folder(arguments.out)
    results = []
    for name in DEMO_SCENARIOS:
        trajectory = fly(load_scenario(name), show_progress=True)
        metrics = scenario_metrics(trajectory)
        write_outputs(trajectory, metrics, out, "csv")
        results.append(metrics)
    save_figure(plot_field(14.0, 34.0), out / "field-a14-b34.png")
    save_figure(plot_field(8.0, 6.0, theta=math.pi / 6), out / "field-a8-b6-30deg.png")
    print(summary_rows(results))
    print(f"figures and trajectories in {out}/")
    failed = [m.scenario for m in results if not m.all_reached or m.violations]
    if failed:
        print(f"not all promises kept: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def add_parser(commands: Any) -> None:
    """Add the ``demo`` subcommand."""
    demo = commands.add_parser(
        "demo",
        help="fly the paper's scenarios, write their figures, print a summary table",
        description="Fly the paper's scenarios with the default law, write each one's "
        "trajectory and roll figures and data, and two field figures, into DIR, and print "
        "one summary table; exit 1 if a promise (every UAV arrives, no violation) is broken.",
    )
    demo.add_argument("--out", default="out", metavar="DIR", help="output folder (default out)")
    demo.set_defaults(handler=_command)
