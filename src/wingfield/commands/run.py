"""``wingfield run``: fly a scenario and report its metrics."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from wingfield.commands.common import (
    InputError,
    check_output_folder,
    fly,
    print_json,
    require_extra,
    summary_rows,
    write_outputs,
)

__all__ = ["add_parser"]


def _command(arguments: argparse.Namespace) -> int:
    from wingfield.io import load_scenario
    from wingfield.io.results import metrics_to_dict
    from wingfield.metrics import scenario_metrics

    if arguments.out is None and arguments.format is not None:
        raise InputError(
            f"--format {arguments.format}: names the data files of --out DIR; give --out"
        )
    file_format = arguments.format or "csv"
    if arguments.out is not None:
        check_output_folder(arguments.out)
        if file_format == "parquet":
            require_extra(("pyarrow",), "parquet", "wingfield run --format parquet")
    from wingfield.io.encounter_file import is_encounter_file, load_encounter

    overrides = list(arguments.set or [])
    if is_encounter_file(arguments.scenario):
        scenario = load_encounter(arguments.scenario, overrides)
    else:
        scenario = load_scenario(arguments.scenario, overrides)
    if arguments.method is not None:
        scenario = _with_method(scenario, arguments.method)
    trajectory = fly(scenario, show_progress=not arguments.json, engine=arguments.engine)
    metrics = scenario_metrics(trajectory)
    written = []
    if arguments.out is not None:
        written = write_outputs(trajectory, metrics, Path(arguments.out), file_format)
    if arguments.json:
        print_json(metrics_to_dict(metrics))
    else:
        print(summary_rows([metrics]))
        for path in written:
            print(f"wrote {path}")
    return 0


def _with_method(scenario: Any, method: str) -> Any:
    """``--method`` applies to every agent, also those with a guidance table of their own."""
    from dataclasses import replace

    from wingfield.guidance import METHODS

    if method not in METHODS:
        known = ", ".join(METHODS)
        raise InputError(f"--method: unknown guidance law {method!r} (registered: {known})")
    agents = tuple(agent.with_guidance({"method": method}) for agent in scenario.agents)
    return replace(scenario, agents=agents)


def add_parser(commands: Any) -> None:
    """Add the ``run`` subcommand."""
    run = commands.add_parser(
        "run",
        help="fly a scenario and report its metrics",
        description="Fly a built-in scenario (by name), a scenario file (TOML) or an "
        "encounter file (.daa, .txt or .csv: recorded tracks in rows, as DAIDALUS and the MIT "
        "Lincoln Laboratory encounter models write them; the first aircraft flies the law "
        "toward where its track ends, the others replay their tracks; see docs/encounters.md) "
        "and report separation, arrival and control metrics.",
    )
    run.add_argument(
        "scenario",
        metavar="SCENARIO",
        help="a built-in name, a path to a .toml file, or an encounter file (.daa, .txt, .csv)",
    )
    run.add_argument(
        "--method",
        metavar="LAW",
        help="guidance law for every agent, by its registered name: cauchy (the paper's "
        "field), khatib, none, velocity-obstacle, or any law registered since (default: "
        "the scenario's, else cauchy)",
    )
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario key by dotted path, e.g. guidance.form=paper, "
        "agents.0.airspeed_mps=20 or agents.uav1.goal=[900,900] (repeatable); for an "
        "encounter file also scale.speed_mps=V (scale it so that the own UAV flies at V m/s: "
        "speeds by k, distances by k^2, times by k), scale.ratio=K and encounter.own=NAME",
    )
    run.add_argument(
        "--engine",
        choices=("auto", "numpy", "compiled"),
        default="auto",
        help="numpy (any law), compiled (the laws and models with a compiled twin; says "
        "so otherwise), or auto (default: compiled from 100 UAVs when it can)",
    )
    run.add_argument(
        "--out",
        metavar="DIR",
        help="write NAME-trajectories.png, NAME-roll.png, NAME-trajectory.csv|parquet and "
        "NAME-summary.json into DIR",
    )
    run.add_argument(
        "--format",
        choices=("csv", "parquet"),
        help="trajectory data format with --out (default: csv; parquet needs wingfield[parquet])",
    )
    run.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    run.set_defaults(handler=_command)
