"""``wingfield run``: fly a scenario and report its metrics."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wingfield.commands.common import (
    InputError,
    check_output_folder,
    file_stem,
    fly,
    number_option,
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
    extras = _check_extras(arguments)  # every option, before any flying or writing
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
    if extras.animation is not None:
        check_frame_count(extras.animation, scenario.duration, scenario.name)
    trajectory = fly(scenario, show_progress=not arguments.json, engine=arguments.engine)
    metrics = scenario_metrics(trajectory)
    written = []
    if arguments.out is not None:
        out = Path(arguments.out)
        written = write_outputs(trajectory, metrics, out, file_format)
        written.extend(_write_extras(trajectory, out, extras))
    if arguments.json:
        print_json(metrics_to_dict(metrics))
    else:
        print(summary_rows([metrics]))
        for path in written:
            print(f"wrote {path}")
    return 0


@dataclass(frozen=True)
class _Extras:
    """What ``--animate``, ``--acmi`` and ``--kml`` ask for, checked."""

    animation: Any  # AnimationOptions or None
    acmi: bool
    kml: bool
    origin: Any  # GeoOrigin


def _check_extras(arguments: argparse.Namespace) -> _Extras:
    """Check ``--animate``, ``--speed-up``, ``--fps``, ``--acmi``, ``--kml`` and
    ``--geo-origin`` before any work.

    Raises
    ------
    InputError
        Naming the option and its value.
    """
    wanted = [
        name
        for name, given in (
            ("--animate", arguments.animate),
            ("--acmi", arguments.acmi),
            ("--kml", arguments.kml),
        )
        if given
    ]
    if wanted and arguments.out is None:
        raise InputError(f"{wanted[0]}: needs --out DIR, the folder to write into")
    origin = parse_geo_origin(arguments.geo_origin)
    animation = None
    speed_up = number_option("--speed-up", arguments.speed_up)
    fps = int(number_option("--fps", arguments.fps, maximum=_max_fps(), whole=True))
    if arguments.animate:
        from wingfield.viz.animation import AnimationOptions

        animation = AnimationOptions(speed_up=speed_up, fps=fps)
    return _Extras(animation=animation, acmi=arguments.acmi, kml=arguments.kml, origin=origin)


def _max_fps() -> int:
    from wingfield.viz.animation import MAX_FPS

    return MAX_FPS


def parse_geo_origin(text: str) -> Any:
    """``--geo-origin LAT,LON`` [deg] as a :class:`~wingfield.io.geodesy.GeoOrigin`.

    Raises
    ------
    InputError
        ``--geo-origin TEXT: ...``: not two numbers, or out of range.
    """
    from wingfield.io.geodesy import GeoOrigin

    parts = text.split(",")
    try:
        latitude, longitude = (float(part) for part in parts)
    except ValueError:
        raise InputError(
            f"--geo-origin {text}: expected LAT,LON in degrees, such as 52.0,5.0"
        ) from None
    try:
        return GeoOrigin(latitude, longitude)
    except ValueError as error:
        raise InputError(f"--geo-origin {text}: {error}") from None


def check_frame_count(options: Any, duration: float, name: str) -> None:
    """Refuse, before flying, an animation of more than ``MAX_FRAMES`` frames."""
    from wingfield.viz.animation import MAX_FRAMES

    frames = options.frame_count(duration)
    if frames > MAX_FRAMES:
        raise InputError(
            f"--speed-up {options.speed_up:g} with --fps {options.fps}: up to {frames} "
            f"frames for the {duration:g} s of {name} (at most {MAX_FRAMES}); raise "
            "--speed-up or lower --fps"
        )


def _write_extras(trajectory: Any, out: Path, extras: _Extras) -> list[Path]:
    """The animation and the exports of ``--animate``, ``--acmi`` and ``--kml``."""
    name = file_stem(trajectory.scenario.name)
    written: list[Path] = []
    if extras.animation is not None:
        from wingfield.viz.animation import write_animations

        written.extend(write_animations(trajectory, out / name, extras.animation))
    if extras.acmi or extras.kml:
        from wingfield.io.acmi import write_acmi
        from wingfield.io.kml import write_kml
        from wingfield.io.tracks import geo_tracks

        tracks = geo_tracks(trajectory, extras.origin)
        title = trajectory.scenario.name
        if extras.acmi:
            written.append(
                write_acmi(tracks, out / f"{name}.acmi", origin=extras.origin, title=title)
            )
        if extras.kml:
            written.append(
                write_kml(tracks, out / f"{name}.kml", origin=extras.origin, name=title)
            )
    return written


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
    run.add_argument(
        "--animate",
        action="store_true",
        help="with --out: also write NAME.gif, an animation of the flight (and NAME.mp4 "
        "when an ffmpeg is found: on the PATH, or from wingfield[video])",
    )
    run.add_argument(
        "--speed-up",
        metavar="X",
        default="10",
        help="--animate: seconds of flight per second of playback (default 10)",
    )
    run.add_argument(
        "--fps",
        metavar="N",
        default="15",
        help="--animate: frames per second of playback, at most 50 (default 15)",
    )
    run.add_argument(
        "--acmi",
        action="store_true",
        help="with --out: also write NAME.acmi, a Tacview ACMI 2.2 text recording",
    )
    run.add_argument(
        "--kml",
        action="store_true",
        help="with --out: also write NAME.kml, one gx:Track per body for Google Earth",
    )
    run.add_argument(
        "--geo-origin",
        metavar="LAT,LON",
        default="52.0,5.0",
        help="--acmi, --kml: where the scenario's origin is on the Earth, WGS-84 latitude "
        "and longitude [deg] (default 52.0,5.0: flat land near Utrecht); the flights are "
        "placed 120 m above its tangent plane",
    )
    run.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    run.set_defaults(handler=_command)
