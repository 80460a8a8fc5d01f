"""The ``wingfield`` command line: a thin shell over the library.

Heavy modules (numpy, matplotlib) are imported inside the handlers, so ``--help``
stays fast. Bad input exits with code 2 and one line on standard error.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from wingfield.metrics import ScenarioMetrics
    from wingfield.sim import Scenario, Trajectory

__all__ = ["main"]

#: Exit code for bad input.
EXIT_BAD_INPUT = 2
#: The scenarios ``wingfield demo`` flies: the paper's four, then the head-on variants.
DEMO_SCENARIOS = (
    "head-on",
    "narrow-gap",
    "four-uav-crossing",
    "buildings-and-intruder",
    "head-on-uavs",
    "head-on-intruder",
)


class InputError(Exception):
    """A problem with what the user asked for; printed as one line, exit code 2."""


def _print_json(value: Any) -> None:
    json.dump(value, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def _load(name_or_path: str, overrides: Sequence[str]) -> Scenario:
    from wingfield.io import load_scenario

    return load_scenario(name_or_path, overrides)


def _simulate(scenario: Scenario, show_progress: bool) -> Trajectory:
    from tqdm import tqdm

    from wingfield.sim import simulate

    steps = max(1, math.ceil(scenario.duration / scenario.dt - 1e-9))
    with tqdm(
        total=steps,
        desc=scenario.name,
        unit="step",
        disable=None if show_progress else True,
        leave=False,
        file=sys.stderr,
    ) as bar:

        def advance(done: int, total: int) -> None:
            bar.update(done - bar.n)

        return simulate(scenario, progress=advance)


def _write_outputs(
    trajectory: Trajectory, metrics: ScenarioMetrics, out: Path, file_format: str
) -> list[Path]:
    from wingfield.io.atomic import write_text_atomic
    from wingfield.io.results import metrics_to_dict, write_trajectory
    from wingfield.viz import plot_roll, plot_trajectories, save_figure

    name = _file_stem(trajectory.scenario.name)
    written = [
        save_figure(
            plot_trajectories(trajectory, metrics=metrics), out / f"{name}-trajectories.png"
        ),
        save_figure(plot_roll(trajectory), out / f"{name}-roll.png"),
        write_trajectory(
            trajectory, out / f"{name}-trajectory.{file_format}", file_format=file_format
        ),
        write_text_atomic(
            out / f"{name}-summary.json", json.dumps(metrics_to_dict(metrics), indent=2) + "\n"
        ),
    ]
    return written


def _file_stem(name: str) -> str:
    """A scenario name made safe as the start of a file name inside the output folder."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", name).lstrip(".")
    return stem or "scenario"


def _summary_rows(results: Sequence[ScenarioMetrics]) -> str:
    header = (
        "scenario",
        "method",
        "reached",
        "violations",
        "min sep [m]",
        "min sep / b",
        "max bank [deg]",
        "reversals/min",
    )
    rows = [header]
    for metrics in results:
        rows.append(
            (
                metrics.scenario,
                metrics.method,
                f"{sum(a.reached_goal for a in metrics.agents)}/{len(metrics.agents)}",
                str(metrics.violations),
                f"{metrics.min_separation:.1f}",
                f"{metrics.min_separation_ratio:.2f}",
                f"{max(math.degrees(a.max_bank) for a in metrics.agents):.1f}",
                f"{max(a.bank_reversals_per_min for a in metrics.agents):.1f}",
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = [
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True))
        for row in rows
    ]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


def _command_scenarios(arguments: argparse.Namespace) -> int:
    from wingfield.io import list_builtin_scenarios

    scenarios = list_builtin_scenarios()
    if arguments.json:
        _print_json(scenarios)
    else:
        width = max(len(entry["name"]) for entry in scenarios)
        for entry in scenarios:
            print(f"{entry['name'].ljust(width)}  {entry['description']}")
    return 0


def _command_run(arguments: argparse.Namespace) -> int:
    from wingfield.io.results import metrics_to_dict
    from wingfield.metrics import scenario_metrics

    overrides = list(arguments.set or [])
    if arguments.method is not None:
        overrides.append(f"guidance.method={arguments.method}")
    scenario = _load(arguments.scenario, overrides)
    if arguments.method is not None:
        scenario = _with_method(scenario, arguments.method)
    trajectory = _simulate(scenario, show_progress=not arguments.json)
    metrics = scenario_metrics(trajectory)
    written = []
    if arguments.out is not None:
        written = _write_outputs(trajectory, metrics, Path(arguments.out), arguments.format)
    if arguments.json:
        _print_json(metrics_to_dict(metrics))
    else:
        print(_summary_rows([metrics]))
        for path in written:
            print(f"wrote {path}")
    return 0


def _with_method(scenario: Scenario, method: str) -> Scenario:
    """``--method`` applies to every agent, also those with a guidance table of their own."""
    from dataclasses import replace

    agents = tuple(
        replace(agent, guidance=replace(agent.guidance, method=method))
        for agent in scenario.agents
    )
    return replace(scenario, agents=agents)


def _command_field(arguments: argparse.Namespace) -> int:
    from wingfield.viz import plot_field, save_figure

    figure = plot_field(
        arguments.a,
        arguments.b,
        theta=math.radians(arguments.theta_deg),
        k_rep=arguments.k_rep,
        gamma=arguments.gamma,
        form=arguments.form,
    )
    path = save_figure(figure, arguments.out)
    print(f"wrote {path}")
    return 0


def _command_demo(arguments: argparse.Namespace) -> int:
    from wingfield.metrics import scenario_metrics
    from wingfield.viz import plot_field, save_figure

    out = Path(arguments.out)
    results = []
    for name in DEMO_SCENARIOS:
        trajectory = _simulate(_load(name, ()), show_progress=True)
        metrics = scenario_metrics(trajectory)
        _write_outputs(trajectory, metrics, out, "csv")
        results.append(metrics)
    save_figure(plot_field(14.0, 34.0), out / "field-a14-b34.png")
    save_figure(plot_field(8.0, 6.0, theta=math.pi / 6), out / "field-a8-b6-30deg.png")
    print(_summary_rows(results))
    print(f"figures and trajectories in {out}/")
    failed = [m.scenario for m in results if not m.all_reached or m.violations]
    if failed:
        print(f"not all promises kept: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _float_argument(text: str, *, positive: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or (positive and value <= 0.0):
        kind = "a positive finite number" if positive else "finite"
        raise argparse.ArgumentTypeError(f"must be {kind}, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    return _float_argument(text, positive=True)


def _finite_float(text: str) -> float:
    return _float_argument(text, positive=False)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wingfield`` command."""
    parser = argparse.ArgumentParser(
        prog="wingfield",
        description="Reactive collision avoidance for fixed-wing UAVs: the velocity-adaptive "
        "elliptical (Cauchy) potential field, a fixed-wing simulator and the paper's scenarios.",
    )
    parser.add_argument("--version", action="version", version=_version())
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    listing = commands.add_parser("scenarios", help="list the built-in scenarios")
    listing.add_argument(
        "--json", action="store_true", help="print a JSON list of {name, description}"
    )
    listing.set_defaults(handler=_command_scenarios)

    run = commands.add_parser(
        "run",
        help="fly a scenario and report its metrics",
        description="Fly a built-in scenario (by name) or a scenario file (TOML) and report "
        "separation, arrival and control metrics.",
    )
    run.add_argument(
        "scenario", metavar="SCENARIO", help="a built-in name or a path to a .toml file"
    )
    run.add_argument(
        "--method",
        choices=("cauchy", "khatib", "none"),
        help="guidance method for every agent (default: the scenario's, else cauchy)",
    )
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario key by dotted path, e.g. guidance.form=paper, "
        "agents.0.airspeed_mps=20 or agents.uav1.goal=[900,900] (repeatable)",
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
        default="csv",
        help="trajectory data format with --out (default: csv; parquet needs wingfield[parquet])",
    )
    run.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    run.set_defaults(handler=_command_run)

    field = commands.add_parser(
        "field",
        help="draw the repulsive field (surface, contours, force arrows)",
        description="Draw the Cauchy repulsive field of one obstacle with a fixed ellipse, "
        "like the paper's Figs. 1-2.",
    )
    field.add_argument(
        "--a", type=_positive_float, default=14.0, help="semi-major axis [m] (default 14)"
    )
    field.add_argument(
        "--b", type=_positive_float, default=34.0, help="semi-minor axis [m] (default 34)"
    )
    field.add_argument(
        "--theta-deg",
        type=_finite_float,
        default=0.0,
        help="major-axis inclination [deg] (default 0)",
    )
    field.add_argument(
        "--k-rep", type=_positive_float, default=30.0, help="amplitude (default 30)"
    )
    field.add_argument(
        "--gamma", type=_positive_float, default=0.34, help="Gamma of eq. 9 (default 0.34)"
    )
    field.add_argument(
        "--form",
        choices=("gradient", "paper"),
        default="gradient",
        help="force form (default gradient)",
    )
    field.add_argument(
        "--out", default="field.png", metavar="FILE", help="image file (default field.png)"
    )
    field.set_defaults(handler=_command_field)

    demo = commands.add_parser(
        "demo",
        help="fly the paper's scenarios, write their figures, print a summary table",
    )
    demo.add_argument("--out", default="out", metavar="DIR", help="output folder (default out)")
    demo.set_defaults(handler=_command_demo)

    from importlib import import_module

    from wingfield.commands import COMMAND_MODULES

    for name in COMMAND_MODULES:
        import_module(f"wingfield.commands.{name}").add_parser(commands)
    return parser


def _version() -> str:
    from wingfield import __version__

    return f"wingfield {__version__}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    arguments = parser.parse_args(argv)
    handler: Callable[[argparse.Namespace], int] = arguments.handler
    from wingfield.io.scenario_file import ScenarioError

    try:
        return handler(arguments)
    except (ScenarioError, InputError, ValueError) as error:
        print(f"wingfield: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # the reader went away (``wingfield run X --json | head``): nothing left to say
        sys.stderr.close()
        return 0
    except OSError as error:
        print(
            f"wingfield: error: {error.strerror or error}: {error.filename or ''}".rstrip(": "),
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("wingfield: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
