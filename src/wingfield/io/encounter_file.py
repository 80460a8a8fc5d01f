"""Encounter files: recorded aircraft tracks in rows, imported as scenarios.

The row layout of DAIDALUS's ``.daa`` files and of MIT Lincoln Laboratory's encounter
model outputs: one line of column names, one line of units, then one row per aircraft
per time, values separated by commas and/or blanks (lines that are empty or start with
``#`` are skipped)::

    NAME,     east,   north,  alt,   trk,   gs,     vs,     time
    unitless, [ft],   [ft],   [ft],  [rad], [ftps], [ftps], [s]
    OWNSHIP,  0.000,  0.000,  2759., 0.00,  156.23, 0.00,   0.0
    INTRUDER, 16863., 14052., 2487., 5.22,  127.72, 0.00,   0.0
    ...

Columns (names are case-insensitive; others, such as DAIDALUS's ``alerter`` or its
uncertainty columns, are ignored):

- ``NAME``: the aircraft (unit ``none`` or ``unitless``);
- a horizontal position: ``lat`` and ``lon`` (angles; converted to east and north about
  the own aircraft's first position on the WGS-84 ellipsoid, through Earth-centred
  coordinates, with ``alt`` when there is one), else ``sx`` and ``sy``, else ``east`` and
  ``north`` (lengths);
- a horizontal velocity: ``trk`` (track angle from north, clockwise) and ``gs`` (ground
  speed), else ``vx`` and ``vy`` (east and north components);
- ``time``.

Altitudes and vertical speeds (``alt``, ``sz``, ``vs``, ``vz``) are not flown: wingfield
is two-dimensional, so an encounter is its horizontal projection (``alt``, when present,
is read and kept for information, :attr:`AircraftTrack.altitude`).

Units (in brackets or bare, case-insensitive) are read from the second line and are never
guessed: lengths ``m``, ``ft``, ``nmi``, ``km``; speeds ``m/s``, ``mps``, ``knot``
(``kn``, ``kts``), ``ftps``, ``fpm``; angles ``deg``, ``rad``; times ``s``. Any other
unit, or one of the wrong kind (``gs`` in ``[ft]``), is refused, naming the file, line 2,
the column and the unit.

The scenario (:func:`encounter_scenario`): the own aircraft (the first in the file, or the
one named by ``own``) is a UAV that flies the guidance law from its first recorded
position, course and ground speed toward its last recorded position (the goal); the others
are non-cooperative intruders that replay their recorded tracks
(:class:`~wingfield.sim.track.RecordedTrack`: straight between samples, so their turns
are flown). Time zero is the own aircraft's first sample; the origin its first position.
The flight lasts :data:`DURATION_FACTOR` times the own aircraft's recorded span, so that a
detour has time to arrive. Every body's protected radius is
:data:`~wingfield.sim.scenario.DEFAULT_AGENT_RADIUS` (30 m).

Scaling (``speed`` or ``ratio``): a manned encounter becomes a small-UAV one with the
same geometry and the same turns in proportion: with the speed ratio ``k`` (given, or the
target speed over the own aircraft's first recorded ground speed), speeds are multiplied
by ``k``, distances by ``k**2`` and times by ``k`` (a coordinated turn's radius
``V**2 / (g tan(phi))`` scales as ``k**2`` and its duration as ``k`` at the same bank).
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.io.geodesy import GeoOrigin
from wingfield.io.scenario_file import apply_overrides, parse_scenario, read_text_file
from wingfield.io.schema import ScenarioError, is_number
from wingfield.sim.scenario import DEFAULT_AGENT_RADIUS, DEFAULT_DT, Scenario
from wingfield.sim.track import RecordedTrack
from wingfield.validation import FieldError

__all__ = [
    "DURATION_FACTOR",
    "ENCOUNTER_SUFFIXES",
    "IMPORT_KEYS",
    "AircraftTrack",
    "Encounter",
    "encounter_scenario",
    "encounter_scenario_data",
    "is_encounter_file",
    "load_encounter",
    "load_encounter_folder",
    "parse_encounter",
    "read_encounter",
    "split_import_overrides",
]

#: File suffixes that ``wingfield run`` reads as encounter files.
ENCOUNTER_SUFFIXES: tuple[str, ...] = (".daa", ".txt", ".csv")
#: The flight lasts this many times the own aircraft's recorded span.
DURATION_FACTOR = 2.0
#: The ``--set`` keys of an import (the others are those of scenario files).
IMPORT_KEYS: tuple[str, ...] = ("scale.speed_mps", "scale.ratio", "encounter.own")

_KNOT = 1852.0 / 3600.0
_FOOT = 0.3048
#: kind -> unit -> SI per unit.
_UNITS: Mapping[str, Mapping[str, float]] = {
    "length": {"m": 1.0, "ft": _FOOT, "nmi": 1852.0, "km": 1000.0},
    "speed": {
        "m/s": 1.0,
        "mps": 1.0,
        "knot": _KNOT,
        "kn": _KNOT,
        "kts": _KNOT,
        "ftps": _FOOT,
        "fpm": _FOOT / 60.0,
    },
    "angle": {"deg": math.pi / 180.0, "rad": 1.0},
    "time": {"s": 1.0},
    "none": {"none": 1.0, "unitless": 1.0},
}
#: column -> the kind of unit it takes.
_KINDS: Mapping[str, str] = {
    "name": "none",
    "lat": "angle",
    "lon": "angle",
    "sx": "length",
    "sy": "length",
    "east": "length",
    "north": "length",
    "alt": "length",
    "trk": "angle",
    "gs": "speed",
    "vx": "speed",
    "vy": "speed",
    "time": "time",
}
_POSITIONS = (("lat", "lon"), ("sx", "sy"), ("east", "north"))
_VELOCITIES = (("trk", "gs"), ("vx", "vy"))
_SEPARATOR = re.compile(r"[,\s]+")
_BRACKETS = re.compile(r"^\[(.*)\]$")


@dataclass(frozen=True, eq=False)
class AircraftTrack:
    """One aircraft's rows of an encounter file, in SI units.

    Attributes
    ----------
    name : str
    line : ndarray of int64, shape (S,)
        The file line of each sample (1-based).
    time : ndarray, shape (S,)
        [s], strictly increasing.
    position : ndarray, shape (S, 2)
        ENU [m] (about the own aircraft's first position for ``lat``/``lon`` files; as
        recorded otherwise).
    velocity : ndarray, shape (S, 2)
        ENU ground velocity [m/s].
    altitude : ndarray, shape (S,), or None
        The ``alt`` column [m], when there is one (not flown; for information).
    """

    name: str
    line: np.ndarray[Any, np.dtype[np.int64]]
    time: FloatArray
    position: FloatArray
    velocity: FloatArray
    altitude: FloatArray | None = None


@dataclass(frozen=True, eq=False)
class Encounter:
    """The aircraft of an encounter file, in the order they first appear."""

    source: str
    aircraft: tuple[AircraftTrack, ...]

    def find(self, name: str | None) -> AircraftTrack:
        """The aircraft called ``name`` (``None``: the first).

        Raises
        ------
        ScenarioError
            When there is none of that name.
        """
        if name is None:
            return self.aircraft[0]
        for aircraft in self.aircraft:
            if aircraft.name == name:
                return aircraft
        names = ", ".join(repr(aircraft.name) for aircraft in self.aircraft)
        raise ScenarioError(
            self.source, "encounter.own", f"no aircraft of that name (aircraft: {names})", name
        )


def _unit_of(token: str) -> str:
    match = _BRACKETS.match(token)
    return (match.group(1) if match else token).strip().lower()


def _tokens(line: str) -> list[str]:
    return [token for token in _SEPARATOR.split(line.strip()) if token]


def _column_error(line: int, column: int, name: str) -> str:
    return f"line {line}, column {column} ({name})"


def parse_encounter(text: str, source: str) -> Encounter:
    """Parse the text of an encounter file (see the module docstring).

    Parameters
    ----------
    text : str
    source : str
        The file's path, named in errors.

    Returns
    -------
    Encounter

    Raises
    ------
    ScenarioError
        Naming the file, the line and the column: a missing column, an unknown unit or
        one of the wrong kind, a row of the wrong length, a value that is not a finite
        number, times that do not increase for an aircraft, fewer than two aircraft.
    """
    lines = [
        (number, line)
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if len(lines) < 2:
        raise ScenarioError(
            source, "", "needs a line of column names and a line of units, then the rows"
        )
    (header_line, header), (units_line, units_text) = lines[0], lines[1]
    names = _tokens(header)
    units = _tokens(units_text)
    columns: dict[str, int] = {}
    for index, name in enumerate(names):
        if name.lower() in columns:
            where = _column_error(header_line, index + 1, name)
            raise ScenarioError(source, where, "repeats a column name", name)
        columns[name.lower()] = index
    if len(units) != len(names):
        raise ScenarioError(
            source,
            f"line {units_line}",
            f"has {len(units)} units for the {len(names)} columns of line {header_line}",
            units_text.strip(),
        )

    def missing(wanted: str) -> ScenarioError:
        return ScenarioError(
            source,
            f"line {header_line}",
            f"missing column {wanted} (columns: {', '.join(names)})",
        )

    for required in ("name", "time"):
        if required not in columns:
            raise missing(repr(required.upper() if required == "name" else required))
    position = next((pair for pair in _POSITIONS if all(c in columns for c in pair)), None)
    if position is None:
        raise missing("pair for the position: lat and lon, sx and sy, or east and north")
    velocity = next((pair for pair in _VELOCITIES if all(c in columns for c in pair)), None)
    if velocity is None:
        raise missing("pair for the velocity: trk and gs, or vx and vy")
    used = ["name", *position, *velocity, "time"]
    if "alt" in columns:
        used.append("alt")
    scale: dict[str, float] = {}
    for column in used:
        index = columns[column]
        kind = _KINDS[column]
        unit = _unit_of(units[index])
        where = _column_error(units_line, index + 1, names[index])
        if unit not in _UNITS[kind]:
            other = next((k for k, table in _UNITS.items() if unit in table), None)
            known = ", ".join(_UNITS[kind])
            problem = (
                f"{unit!r} is a unit of {other}, not of {kind}"
                if other is not None and kind != "none"
                else f"unknown unit for {'a name' if kind == 'none' else kind} (known: {known})"
            )
            raise ScenarioError(source, where, problem, units[index])
        scale[column] = _UNITS[kind][unit]

    rows: dict[str, list[tuple[int, list[float]]]] = {}
    numeric = used[1:]
    for number, line in lines[2:]:
        values = _tokens(line)
        if len(values) != len(names):
            raise ScenarioError(
                source,
                f"line {number}",
                f"has {len(values)} values; line {header_line} names {len(names)} columns",
            )
        row = []
        for column in numeric:
            index = columns[column]
            try:
                value = float(values[index])
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                where = _column_error(number, index + 1, names[index])
                raise ScenarioError(source, where, "expected a finite number", values[index])
            row.append(value * scale[column])
        name = values[columns["name"]]
        rows.setdefault(name, []).append((number, row))
    if not rows:
        raise ScenarioError(source, f"line {units_line}", "no rows follow the line of units")
    time_index = numeric.index("time")
    time_column = columns["time"] + 1
    for name, samples in rows.items():
        for (before, previous), (number, row) in itertools.pairwise(samples):
            if row[time_index] <= previous[time_index]:
                raise ScenarioError(
                    source,
                    _column_error(number, time_column, names[columns["time"]]),
                    f"times of aircraft {name!r} must increase: "
                    f"{row[time_index]:g} s follows {previous[time_index]:g} s (line {before})",
                    row[time_index],
                )
    if len(rows) < 2:
        (only,) = rows
        first_line = rows[only][0][0]
        raise ScenarioError(
            source,
            _column_error(first_line, columns["name"] + 1, names[columns["name"]]),
            "every row names the same aircraft: an encounter needs at least two",
            only,
        )
    return Encounter(source, _tracks(rows, numeric, position, velocity))


def _tracks(
    rows: Mapping[str, list[tuple[int, list[float]]]],
    numeric: Sequence[str],
    position: tuple[str, str],
    velocity: tuple[str, str],
) -> tuple[AircraftTrack, ...]:
    """The aircraft of the parsed rows, positions in ENU (latitudes and longitudes about
    the first aircraft's first sample, :class:`~wingfield.io.geodesy.GeoOrigin`)."""
    arrays = {
        name: np.array([row for _, row in samples], dtype=np.float64)
        for name, samples in rows.items()
    }

    def column(values: FloatArray, name: str) -> FloatArray:
        result: FloatArray = values[:, numeric.index(name)]
        return result

    first = next(iter(arrays.values()))
    origin = None
    if position == ("lat", "lon"):
        height = column(first, "alt")[0] if "alt" in numeric else 0.0
        origin = GeoOrigin(
            math.degrees(float(column(first, "lat")[0])),
            math.degrees(float(column(first, "lon")[0])),
            float(height),
        )
    result = []
    for name, values in arrays.items():
        if origin is not None:
            height = column(values, "alt") if "alt" in numeric else np.zeros(len(values))
            latitude, longitude = (
                np.degrees(column(values, "lat")),
                np.degrees(column(values, "lon")),
            )
            enu = origin.to_enu(latitude, longitude, height)
            where = enu[:, :2]
        else:
            where = np.stack((column(values, position[0]), column(values, position[1])), -1)
        if velocity == ("trk", "gs"):
            track, speed = column(values, "trk"), column(values, "gs")
            ground = np.stack((speed * np.sin(track), speed * np.cos(track)), axis=-1)
        else:
            ground = np.stack((column(values, "vx"), column(values, "vy")), axis=-1)
        result.append(
            AircraftTrack(
                name=name,
                line=np.array([number for number, _ in rows[name]], dtype=np.int64),
                time=column(values, "time").copy(),
                position=np.ascontiguousarray(where),
                velocity=np.ascontiguousarray(ground),
                altitude=column(values, "alt").copy() if "alt" in numeric else None,
            )
        )
    return tuple(result)


def read_encounter(path: str | os.PathLike[str]) -> Encounter:
    """Read and parse an encounter file (:func:`parse_encounter`).

    Raises
    ------
    ScenarioError
        When the file cannot be read or is not a valid encounter file.
    """
    source = os.fspath(path)
    return parse_encounter(read_text_file(Path(source), source), source)


def encounter_scenario_data(
    encounter: Encounter,
    *,
    own: str | None = None,
    speed: float | None = None,
    ratio: float | None = None,
    name: str | None = None,
    protected_radius: float = DEFAULT_AGENT_RADIUS,
) -> tuple[dict[str, Any], tuple[RecordedTrack, ...], float]:
    """The scenario of an encounter as the tables of a scenario file, the intruders'
    recorded tracks (in the order of ``obstacles``) and the speed ratio ``k``.

    Parameters
    ----------
    encounter : Encounter
    own : str, optional
        The aircraft that becomes the UAV (default: the first).
    speed : float, optional
        Scale so that the UAV flies at this speed [m/s] (``k = speed / gs0``).
    ratio : float, optional
        Scale by this speed ratio ``k`` (not with ``speed``).
    name : str, optional
        The scenario's name (default: the file's stem).
    protected_radius : float
        ``b`` of the UAV and of every intruder [m].

    Raises
    ------
    ScenarioError
        When the own aircraft is unknown, has no speed or one sample only, or both
        ``speed`` and ``ratio`` are given.
    """
    source = encounter.source
    uav = encounter.find(own)
    if uav.time.size < 2:
        raise ScenarioError(
            source,
            f"line {int(uav.line[0])}",
            f"aircraft {uav.name!r} has one row: the own aircraft needs a start and an end",
        )
    initial_speed = float(np.hypot(*uav.velocity[0]))
    if initial_speed <= 0.0:
        raise ScenarioError(
            source,
            f"line {int(uav.line[0])}",
            f"the own aircraft {uav.name!r} has no ground speed at its first row",
        )
    if speed is not None and ratio is not None:
        raise ScenarioError(
            source, "--set scale.ratio", "give scale.speed_mps or scale.ratio, not both", ratio
        )
    for key, value in (("scale.speed_mps", speed), ("scale.ratio", ratio)):
        if value is not None and not (math.isfinite(value) and value > 0.0):
            raise ScenarioError(source, f"--set {key}", "must be a positive number", value)
    k = 1.0 if speed is None and ratio is None else (ratio or (speed or 0.0) / initial_speed)
    origin = uav.position[0]
    start_time = float(uav.time[0])

    def place(points: FloatArray) -> list[float]:
        return [float(value) for value in (points - origin) * k**2]

    span = k * float(uav.time[-1] - start_time)
    course = math.atan2(float(uav.velocity[0, 1]), float(uav.velocity[0, 0]))
    agents = [
        {
            "id": uav.name,
            "start": place(uav.position[0]),
            "goal": place(uav.position[-1]),
            "airspeed_mps": speed if speed is not None else k * initial_speed,
            "heading_deg": math.degrees(course),
            "protected_radius_m": protected_radius,
        }
    ]
    obstacles = []
    tracks = []
    for aircraft in encounter.aircraft:
        if aircraft is uav:
            continue
        track = RecordedTrack(
            time=k * (aircraft.time - start_time),
            position=(aircraft.position - origin) * k**2,
            start_velocity=tuple(float(v) for v in k * aircraft.velocity[0]),  # type: ignore[arg-type]
            end_velocity=tuple(float(v) for v in k * aircraft.velocity[-1]),  # type: ignore[arg-type]
        )
        tracks.append(track)
        obstacles.append(
            {
                "id": aircraft.name,
                "position": [float(v) for v in track.position_at(0.0)],
                "velocity": [float(v) for v in track.velocity_at(0.0)],
                "protected_radius_m": protected_radius,
            }
        )
    stem = name or Path(source).stem
    scaled = f", scaled by k = {k:.6g}" if k != 1.0 else ""
    data: dict[str, Any] = {
        "name": stem,
        "description": f"imported from {Path(source).name}: {uav.name!r} flies the law, "
        f"{len(tracks)} intruder(s) replay their tracks{scaled}",
        "duration_s": DURATION_FACTOR * span,
        "dt_s": DEFAULT_DT,
        "agents": agents,
        "obstacles": obstacles,
    }
    return data, tuple(tracks), k


def encounter_scenario(
    encounter: Encounter,
    overrides: Sequence[str] = (),
    *,
    own: str | None = None,
    speed: float | None = None,
    ratio: float | None = None,
    name: str | None = None,
    protected_radius: float = DEFAULT_AGENT_RADIUS,
) -> Scenario:
    """The :class:`Scenario` of an encounter (see the module docstring), with scenario-file
    ``overrides`` (``KEY=VALUE``, :func:`~wingfield.io.scenario_file.apply_overrides`)
    applied to its tables: ``guidance.*``, ``vehicle.*``, ``dt_s``, ``duration_s``,
    ``agents.NAME.protected_radius_m``, ``obstacles.NAME.protected_radius_m``, ...

    Raises
    ------
    ScenarioError
        As :func:`encounter_scenario_data` and the scenario parser; an override of an
        intruder's ``position`` or ``velocity`` (they come from its track) is refused.
    """
    data, tracks, _ = encounter_scenario_data(
        encounter, own=own, speed=speed, ratio=ratio, name=name, protected_radius=protected_radius
    )
    source = encounter.source
    scenario = parse_scenario(apply_overrides(data, overrides, source), source)
    obstacles = []
    for index, (obstacle, track) in enumerate(zip(scenario.obstacles, tracks, strict=True)):
        try:
            obstacles.append(replace(obstacle, track=track))
        except FieldError as error:
            raise ScenarioError(
                source, f"obstacles[{index}].{error.field}", error.problem, error.value
            ) from None
    return replace(scenario, obstacles=tuple(obstacles))


def split_import_overrides(
    overrides: Sequence[str], source: str
) -> tuple[dict[str, Any], list[str]]:
    """Separate the import options (:data:`IMPORT_KEYS`) from scenario-file overrides.

    Returns
    -------
    options : dict
        ``own``, ``speed`` [m/s] and ``ratio``, as given.
    rest : list of str
        The other overrides, in order.

    Raises
    ------
    ScenarioError
        For an import option with a bad value, or an unknown ``scale.``/``encounter.`` key.

    Examples
    --------
    >>> split_import_overrides(["scale.speed_mps=15", "guidance.form=paper"], "1.txt")
    ({'speed': 15.0}, ['guidance.form=paper'])
    """
    options: dict[str, Any] = {}
    rest = []
    for override in overrides:
        key, _, text = override.partition("=")
        key = key.strip()
        if not key.startswith(("scale.", "encounter.")):
            rest.append(override)
            continue
        field = f"--set {key}"
        if key not in IMPORT_KEYS:
            known = ", ".join(IMPORT_KEYS)
            raise ScenarioError(source, field, f"unknown import key (known: {known})", override)
        value: object = text.strip()
        if key == "encounter.own":
            if not text.strip():
                raise ScenarioError(source, field, "expected an aircraft name", override)
            options["own"] = text.strip().strip('"')
            continue
        with contextlib.suppress(ValueError):
            value = float(text)
        if not (is_number(value) and math.isfinite(value) and value > 0.0):
            raise ScenarioError(source, field, "must be a positive number", text.strip())
        options["speed" if key == "scale.speed_mps" else "ratio"] = float(value)
    return options, rest


def is_encounter_file(name_or_path: str | os.PathLike[str]) -> bool:
    """Whether ``wingfield run`` reads this path as an encounter file (by its suffix,
    :data:`ENCOUNTER_SUFFIXES`)."""
    return Path(name_or_path).suffix.lower() in ENCOUNTER_SUFFIXES


def load_encounter(path: str | os.PathLike[str], overrides: Sequence[str] = ()) -> Scenario:
    """Read an encounter file and build its scenario, with ``--set`` overrides: the
    import keys (:data:`IMPORT_KEYS`: ``scale.speed_mps``, ``scale.ratio``,
    ``encounter.own``) and any scenario-file key.

    Raises
    ------
    ScenarioError
        Naming the file, the line and the column of a bad file, or the bad override.
    """
    source = os.fspath(path)
    options, rest = split_import_overrides(overrides, source)
    return encounter_scenario(read_encounter(source), rest, **options)


def load_encounter_folder(
    folder: Path,
    pattern: str,
    *,
    dt: float,
    own: str | None = None,
    speed: float | None = None,
    protected_radius: float = DEFAULT_AGENT_RADIUS,
) -> tuple[tuple[str, ...], tuple[str, ...], tuple[Scenario, ...]]:
    """Import every file of ``folder`` matching ``pattern``, sorted by name, with time step
    ``dt`` [s] (a campaign's recorded encounters).

    Returns
    -------
    files, digests, scenarios : tuple
        The file names, the SHA-256 of each file's bytes, and each file's scenario.

    Raises
    ------
    ScenarioError
        Naming the bad file (see :func:`parse_encounter`), or a file that holds another
        number of aircraft than the first (a campaign batch flies one shape).
    """
    import hashlib

    paths = sorted(path for path in folder.glob(pattern) if path.is_file())
    files: list[str] = []
    digests: list[str] = []
    scenarios: list[Scenario] = []
    for path in paths:
        source = os.fspath(path)
        text = read_text_file(path, source)
        encounter = parse_encounter(text, source)
        scenario = encounter_scenario(
            encounter,
            [f"dt_s={dt!r}"],
            own=own,
            speed=speed,
            protected_radius=protected_radius,
        )
        if scenarios and len(scenario.obstacles) != len(scenarios[0].obstacles):
            raise ScenarioError(
                source,
                "",
                f"holds {len(scenario.obstacles) + 1} aircraft and {files[0]} "
                f"{len(scenarios[0].obstacles) + 1}: the files of a campaign's folder must "
                "hold as many aircraft each",
            )
        files.append(path.name)
        digests.append(hashlib.sha256(text.encode("utf-8")).hexdigest())
        scenarios.append(scenario)
    return tuple(files), tuple(digests), tuple(scenarios)
