"""Scenario files: TOML text parsed once, at the edge, into a validated :class:`Scenario`.

A scenario file names its quantities in the units a person writes (``duration_s``,
``max_bank_deg``); the parser converts them to SI units and radians, checks every value,
and builds the frozen dataclasses of :mod:`wingfield.sim.scenario`, the guidance law of
:mod:`wingfield.guidance` and the vehicle model of :mod:`wingfield.models`. The keys, their
units and their constraints come from the declarations of those classes
(:mod:`wingfield.io.schema`). Every problem is raised as a :class:`ScenarioError` that
names the file, the dotted path of the field and the bad value, for example
``head-on.toml: agents[1].airspeed_mps: must be positive (got -3.0)``; a key in degrees is
explained in degrees (``guidance.max_bank_deg: must lie in (0, 90) deg (got 95)``).

The format::

    name = "head-on"              # required
    description = "..."           # optional
    duration_s = 200.0            # required, > 0
    dt_s = 0.05                   # optional (DEFAULT_DT), > 0 and <= duration_s

    [guidance]                    # optional: the law every agent runs
    method = "cauchy"             # a registered law (wingfield.guidance.METHODS)
    max_bank_deg = 35.0           # -> the autopilot's max_bank [rad]
    # ... the keys of the law's stages and of the vehicle's autopilot (guidance_defaults())

    [vehicle]                     # optional: how every agent flies
    model = "kinematic"           # a registered model (wingfield.models.VEHICLES)
    # ... the model's own keys (vehicle_defaults())

    [[agents]]                    # at least one
    id = "uav1"                   # required, unique among agents and obstacles
    start = [0.0, 0.0]            # required [m]
    goal = [800.0, 800.0]         # required [m]
    airspeed_mps = 15.0           # optional (DEFAULT_AIRSPEED), > 0
    protected_radius_m = 30.0     # optional (DEFAULT_AGENT_RADIUS), > 0
    heading_deg = 45.0            # optional; default: toward the goal
    goal_radius_m = 40.0          # optional, > 0

    [agents.guidance]             # optional: overrides [guidance] for this agent
    form = "paper"

    [agents.vehicle]              # optional: overrides [vehicle] for this agent

    [[obstacles]]                 # optional
    id = "tower"                  # required
    position = [500.0, 550.0]     # required [m]
    velocity = [0.0, 0.0]         # optional, [m/s]
    protected_radius_m = 11.0     # required, > 0

The ``[guidance]`` table holds the law and the heading-to-bank stage of the vehicle (bank
limit, heading gain, the shaping of jitter suppression): together they are what the paper
calls the guidance law. Their defaults, in file units:

>>> import math
>>> from wingfield.models import HeadingAutopilot
>>> defaults = guidance_defaults()
>>> defaults["max_bank_deg"] == round(math.degrees(HeadingAutopilot().max_bank), 10)
True
>>> defaults["form"]
'gradient'

Integers are accepted where numbers are expected, booleans are not; ``inf`` and ``nan``
are rejected. Unknown keys are errors at every level. Agents may not start or end inside
a static obstacle, nor start closer to each other than the larger of their protected
radii.

:func:`load_scenario` reads a built-in scenario (a ``.toml`` file shipped in
:mod:`wingfield.scenarios`) or a file, applies ``--set KEY=VALUE`` overrides
(:func:`apply_overrides`) and parses the result.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib.resources
import os
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from wingfield.guidance.protocol import GuidanceLaw
from wingfield.guidance.registry import DEFAULT_METHOD, METHODS, build_law, law_entry
from wingfield.io.schema import (
    Key,
    ScenarioError,
    Where,
    build,
    check_keys,
    keys_of,
    read_table,
    restate,
    table_of,
    to_file_units,
)
from wingfield.models.protocol import VehicleModel
from wingfield.models.registry import DEFAULT_VEHICLE, VEHICLES, build_vehicle, vehicle_entry
from wingfield.sim.scenario import (
    DEFAULT_AGENT_RADIUS,
    DEFAULT_AIRSPEED,
    AgentSpec,
    ObstacleSpec,
    Scenario,
    split_guidance,
)
from wingfield.validation import FieldError

__all__ = [
    "DEFAULT_AGENT_RADIUS",
    "DEFAULT_AIRSPEED",
    "ScenarioError",
    "apply_overrides",
    "builtin_scenario_names",
    "builtin_scenario_path_text",
    "guidance_defaults",
    "guidance_keys",
    "list_builtin_scenarios",
    "load_scenario",
    "parse_scenario",
    "parse_toml",
    "read_guidance",
    "read_text_file",
    "vehicle_defaults",
    "vehicle_keys",
]

_BUILTIN_PACKAGE = "wingfield.scenarios"
_SUFFIX = ".toml"


# --- the law and the vehicle ---------------------------------------------------------------


def guidance_keys(method: str = DEFAULT_METHOD, model: str = DEFAULT_VEHICLE) -> dict[str, Key]:
    """The keys of a ``[guidance]`` table for ``method`` on ``model``: those of the law's
    stages, then those of the vehicle's heading-to-bank stage (``method`` itself aside)."""
    stages = [*law_entry(method).stages.values(), *vehicle_entry(model).stages.values()]
    return keys_of(stages)


def vehicle_keys(model: str = DEFAULT_VEHICLE) -> dict[str, Key]:
    """The keys of a ``[vehicle]`` table for ``model`` (``model`` itself aside)."""
    entry = vehicle_entry(model)
    return {
        name: key
        for name, key in keys_of([entry.model]).items()
        if key.field in entry.own_field_names()
    }


def guidance_defaults(
    method: str = DEFAULT_METHOD, model: str = DEFAULT_VEHICLE
) -> dict[str, object]:
    """The default of every ``[guidance]`` key, in file units, ``method`` first."""
    law = build_law(method)
    vehicle = build_vehicle(model)
    keys = guidance_keys(method, model)
    values = {item.field: _default_of(law, vehicle, item.field) for item in keys.values()}
    return {"method": method, **to_file_units(keys, values)}


def vehicle_defaults(model: str = DEFAULT_VEHICLE) -> dict[str, object]:
    """The default of every ``[vehicle]`` key, in file units, ``model`` first."""
    vehicle = build_vehicle(model)
    keys = vehicle_keys(model)
    values = {item.field: getattr(vehicle, item.field) for item in keys.values()}
    return {"model": model, **to_file_units(keys, values)}


def _default_of(law: GuidanceLaw, vehicle: VehicleModel, field: str) -> Any:
    for owner in (law, vehicle):
        for stage in vars(owner).values():
            if dataclasses.is_dataclass(stage) and hasattr(stage, field):
                return getattr(stage, field)
    raise KeyError(field)  # pragma: no cover - every key belongs to a stage


def _elsewhere(method: str, model: str) -> dict[str, str]:
    """Keys of other laws and models, and where they belong (for the unknown-key hint)."""
    here = set(guidance_keys(method, model)) | set(vehicle_keys(model))
    hints: dict[str, str] = {}
    for other in METHODS:
        for key in guidance_keys(other, model):
            if key not in here:
                hints.setdefault(key, f"a key of method {other!r}, not of {method!r}")
    for other in VEHICLES:
        for key in vehicle_keys(other):
            if key not in here:
                hints.setdefault(key, f"a key of vehicle model {other!r}")
    for key in vehicle_keys(model):
        hints[key] = "a key of the [vehicle] table"
    return hints


def _choice(
    table: Mapping[str, object], where: Where, key: str, options: Sequence[str], default: str
) -> str:
    value = table.get(key, default)
    if not isinstance(value, str) or value not in options:
        raise where.error(key, f"must be one of {', '.join(map(repr, options))}", value)
    return value


def read_guidance(
    tables: Sequence[tuple[Where, Mapping[str, object]]],
    vehicle_tables: Sequence[tuple[Where, Mapping[str, object]]],
) -> tuple[GuidanceLaw, VehicleModel]:
    """The law and the vehicle model of ``[guidance]`` and ``[vehicle]`` tables.

    Parameters
    ----------
    tables, vehicle_tables : sequence of (Where, table)
        The ``[guidance]`` (``[vehicle]``) tables that apply, outermost first: a later
        table's keys override an earlier one's (an agent's own over the scenario's).

    Raises
    ------
    ScenarioError
        Naming the table's key and the bad value.
    """
    model = DEFAULT_VEHICLE
    for where, table in vehicle_tables:
        model = _choice(table, where, "model", tuple(VEHICLES), model)
    method = DEFAULT_METHOD
    for where, table in tables:
        method = _choice(table, where, "method", METHODS, method)
    keys = guidance_keys(method, model)
    own_keys = vehicle_keys(model)
    hints = _elsewhere(method, model)
    values: dict[str, Any] = {}
    for where, table in tables:
        check_keys(table, where, ("method", *keys), elsewhere=hints)
        values.update(read_table(table, where, keys))
    vehicle_hints = hints | {key: "a key of the [guidance] table" for key in keys}
    vehicle_values: dict[str, Any] = {}
    for where, table in vehicle_tables:
        check_keys(table, where, ("model", *own_keys), elsewhere=vehicle_hints)
        vehicle_values.update(read_table(table, where, own_keys))
    law_part, stage_part = split_guidance(method, model, values)
    try:
        law = build_law(method, law_part)
    except FieldError as error:
        raise restate(error, keys, tables) from None
    try:
        vehicle = build_vehicle(model, {**vehicle_values, **stage_part})
    except FieldError as error:
        raise restate(error, {**keys, **own_keys}, [*vehicle_tables, *tables]) from None
    return law, vehicle


# --- tables ----------------------------------------------------------------------------------

_SCENARIO_KEYS = keys_of([Scenario])
_TOP_KEYS = (
    "name",
    "description",
    "duration_s",
    "dt_s",
    "guidance",
    "vehicle",
    "agents",
    "obstacles",
)
_AGENT_KEYS = {name: key for name, key in keys_of([AgentSpec]).items()}
_OBSTACLE_KEYS = keys_of([ObstacleSpec])


def _tables(data: Mapping[str, object], where: Where, key: str) -> list[Mapping[str, object]]:
    value = data.get(key, [])
    if not isinstance(value, list | tuple):
        raise where.error(key, "expected an array of tables ([[" + key + "]])", value)
    item_where = Where(where.source, "")
    return [table_of(item, item_where, f"{key}[{index}]") for index, item in enumerate(value)]


def _agent(
    table: Mapping[str, object],
    where: Where,
    scenario_tables: tuple[tuple[Where, Mapping[str, object]], tuple[Where, Mapping[str, object]]],
) -> AgentSpec:
    check_keys(
        table, where, (*_AGENT_KEYS, "guidance", "vehicle"), required=("id", "start", "goal")
    )
    guidance, vehicle = scenario_tables
    own = table_of(table.get("guidance", {}), where, "guidance")
    own_vehicle = table_of(table.get("vehicle", {}), where, "vehicle")
    law, model = read_guidance(
        [guidance, (where.inside("guidance"), own)],
        [vehicle, (where.inside("vehicle"), own_vehicle)],
    )
    values = read_table(table, where, _AGENT_KEYS)
    values.setdefault("airspeed", DEFAULT_AIRSPEED)
    values.setdefault("protected_radius", DEFAULT_AGENT_RADIUS)
    agent: AgentSpec = build(
        AgentSpec, {**values, "guidance": law, "vehicle": model}, _AGENT_KEYS, [(where, table)]
    )
    return agent


def _obstacle(table: Mapping[str, object], where: Where) -> ObstacleSpec:
    check_keys(
        table, where, tuple(_OBSTACLE_KEYS), required=("id", "position", "protected_radius_m")
    )
    values = read_table(table, where, _OBSTACLE_KEYS)
    obstacle: ObstacleSpec = build(ObstacleSpec, values, _OBSTACLE_KEYS, [(where, table)])
    return obstacle


def parse_scenario(data: Mapping[str, object], source: str) -> Scenario:
    """Validate the contents of a scenario file and build the :class:`Scenario`.

    Parameters
    ----------
    data : mapping
        The file's tables, as returned by :func:`tomllib.loads`.
    source : str
        The file path or built-in name, used in error messages.

    Returns
    -------
    Scenario
        In SI units and radians.

    Raises
    ------
    ScenarioError
        On any unknown key, missing key, wrong type, out-of-range value, duplicate id or
        impossible geometry, naming the field and the bad value.

    Examples
    --------
    >>> scenario = parse_scenario(
    ...     {"name": "demo", "duration_s": 60,
    ...      "agents": [{"id": "uav1", "start": [0, 0], "goal": [500, 0]}]},
    ...     "demo.toml",
    ... )
    >>> scenario.agents[0].airspeed == DEFAULT_AIRSPEED
    True
    >>> parse_scenario({"name": "demo", "duration_s": 0, "agents": []}, "demo.toml")
    Traceback (most recent call last):
    ...
    wingfield.io.schema.ScenarioError: demo.toml: agents: at least one [[agents]] table is required
    """
    top = Where(source, "")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "expected a table of scenario keys", data)
    check_keys(data, top, _TOP_KEYS, required=("name", "duration_s"))
    values = read_table(
        {key: data[key] for key in data if key in _SCENARIO_KEYS}, top, _SCENARIO_KEYS
    )
    guidance = (top.inside("guidance"), table_of(data.get("guidance", {}), top, "guidance"))
    vehicle = (top.inside("vehicle"), table_of(data.get("vehicle", {}), top, "vehicle"))
    read_guidance([guidance], [vehicle])
    agent_tables = _tables(data, top, "agents")
    if not agent_tables:
        raise top.error("agents", "at least one [[agents]] table is required")
    agents = tuple(
        _agent(table, Where(source, f"agents[{index}]"), (guidance, vehicle))
        for index, table in enumerate(agent_tables)
    )
    obstacles = tuple(
        _obstacle(table, Where(source, f"obstacles[{index}]"))
        for index, table in enumerate(_tables(data, top, "obstacles"))
    )
    values.update(agents=agents, obstacles=obstacles)
    scenario: Scenario = build(Scenario, values, _SCENARIO_KEYS, [(top, data)])
    return scenario


# --- overrides ---------------------------------------------------------------------------

_INDEX = re.compile(r"-?[0-9]+")
_CREATABLE_TABLES = ("guidance", "vehicle")


def _override_value(text: str) -> object:
    """A ``--set`` value: a TOML value if it parses as one, else the bare string."""
    try:
        parsed = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text.strip()
    if set(parsed) != {"v"}:
        return text.strip()
    return parsed["v"]


def _list_element(items: list[Any], segment: str, fail: Callable[[str], ScenarioError]) -> int:
    if _INDEX.fullmatch(segment):
        index = int(segment)
        if not 0 <= index < len(items):
            count = f"{len(items)} element" + ("" if len(items) == 1 else "s")
            raise fail(f"index {index} out of range, the list has {count}")
        return index
    ids = [item.get("id") for item in items if isinstance(item, dict)]
    for index, item in enumerate(items):
        if isinstance(item, dict) and item.get("id") == segment:
            return index
    known = ", ".join(repr(body_id) for body_id in ids if body_id is not None) or "none"
    raise fail(f"no entry with id {segment!r} (ids: {known})")


def _apply_one(data: dict[str, Any], override: str, source: str) -> None:
    key, equals, text = override.partition("=")
    key = key.strip()
    field = f"--set {key}" if key else "--set"

    def fail(problem: str) -> ScenarioError:
        return ScenarioError(source, field, problem, override)

    if not equals:
        raise fail("expected KEY=VALUE")
    segments = key.split(".")
    if not key or not all(segments):
        raise fail("empty key or key part")
    container: Any = data
    walked: list[str] = []
    for position, segment in enumerate(segments):
        last = position == len(segments) - 1
        if isinstance(container, dict):
            if last:
                container[segment] = _override_value(text)
                if segment == "method" and walked[-1:] == ["guidance"]:
                    _keep_keys_of_method(container, data)
                return
            if segment not in container:
                if segment not in _CREATABLE_TABLES:
                    raise fail(f"no table {'.'.join([*walked, segment])!r} to set a key in")
                container[segment] = {}
            container = container[segment]
        elif isinstance(container, list):
            index = _list_element(container, segment, fail)
            if last:
                container[index] = _override_value(text)
                return
            container = container[index]
        else:
            raise fail(f"{'.'.join(walked)!r} is a value, not a table or list")
        walked.append(segment)


def _keep_keys_of_method(table: dict[str, Any], data: Mapping[str, Any]) -> None:
    """After ``--set guidance.method=...``: drop the table's keys of the law it replaces.

    Like ``--method``, switching the law keeps every key the new law also has; keys of no
    law stay, so that the parser still names a misspelt key.
    """
    method = table["method"]
    if not isinstance(method, str) or method not in METHODS:
        return  # the parser names the bad method
    vehicle = data.get("vehicle")
    model = (
        vehicle.get("model", DEFAULT_VEHICLE) if isinstance(vehicle, Mapping) else DEFAULT_VEHICLE
    )
    if not isinstance(model, str) or model not in VEHICLES:
        return
    kept = set(guidance_keys(method, model))
    of_other_laws = {key for other in METHODS for key in guidance_keys(other, model)} - kept
    for key in of_other_laws & set(table):
        del table[key]


def apply_overrides(
    data: Mapping[str, Any], overrides: Sequence[str], source: str
) -> dict[str, Any]:
    """Apply ``--set KEY=VALUE`` overrides to the contents of a scenario file.

    Parameters
    ----------
    data : mapping
        The file's tables (not modified).
    overrides : sequence of str
        ``KEY=VALUE`` each, applied in order. ``KEY`` is a dotted path; a part that
        follows a list is an index (``agents.0.airspeed_mps``) when it is an integer,
        otherwise the ``id`` of an element (``agents.uav1.airspeed_mps``). A missing key
        inside an existing table is added (the parser then decides whether it is known);
        missing ``guidance`` and ``vehicle`` tables are created. ``VALUE`` is read as a TOML value
        (``20``, ``true``, ``[1, 2]``, ``"text"``), or taken as a bare string when it is
        not one (``paper``). Setting ``guidance.method`` switches the law as ``--method``
        does: the table's keys of the former law that the new one lacks are dropped.
    source : str
        The file path or built-in name, used in error messages.

    Returns
    -------
    dict
        A new, deep-copied dict with the overrides applied.

    Raises
    ------
    ScenarioError
        With field ``--set KEY`` for an override with no ``=``, an empty key, an index
        out of range, an unknown id, or a path through a missing table or a plain value.

    Examples
    --------
    >>> data = {"agents": [{"id": "uav1", "airspeed_mps": 15.0}]}
    >>> apply_overrides(data, ["agents.uav1.airspeed_mps=20", "guidance.form=paper"], "x")
    {'agents': [{'id': 'uav1', 'airspeed_mps': 20}], 'guidance': {'form': 'paper'}}
    >>> data["agents"][0]["airspeed_mps"]
    15.0
    """
    result: dict[str, Any] = copy.deepcopy(dict(data))
    for override in overrides:
        _apply_one(result, override, source)
    return result


# --- files and built-ins -----------------------------------------------------------------


def builtin_scenario_names() -> list[str]:
    """Names of the built-in scenarios (the ``.toml`` files of :mod:`wingfield.scenarios`).

    Returns
    -------
    list of str
        Sorted, without the ``.toml`` suffix.
    """
    folder = importlib.resources.files(_BUILTIN_PACKAGE)
    return sorted(
        entry.name.removesuffix(_SUFFIX)
        for entry in folder.iterdir()
        if entry.name.endswith(_SUFFIX) and entry.is_file()
    )


def builtin_scenario_path_text(name: str) -> str:
    """The TOML text of a built-in scenario.

    Parameters
    ----------
    name : str
        One of :func:`builtin_scenario_names`.

    Returns
    -------
    str

    Raises
    ------
    ScenarioError
        When there is no built-in scenario of that name.
    """
    names = builtin_scenario_names()
    if name not in names:
        raise ScenarioError(
            name, "", f"no built-in scenario of that name (built-ins: {', '.join(names)})"
        )
    resource = importlib.resources.files(_BUILTIN_PACKAGE).joinpath(name + _SUFFIX)
    return resource.read_text(encoding="utf-8")


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """The tables of a TOML text, or a :class:`ScenarioError` naming ``source``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(source, "", f"not valid TOML: {error}") from None


def list_builtin_scenarios() -> list[dict[str, str]]:
    """Names and descriptions of the built-in scenarios.

    Returns
    -------
    list of dict
        ``{"name": ..., "description": ...}`` for each, sorted by name; the description
        is the file's ``description`` key (``""`` when it has none).
    """
    listing = []
    for name in builtin_scenario_names():
        data = parse_toml(builtin_scenario_path_text(name), name)
        description = data.get("description", "")
        listing.append(
            {"name": name, "description": description if isinstance(description, str) else ""}
        )
    return listing


def read_text_file(path: Path, source: str) -> str:
    """The UTF-8 text of a scenario or campaign file, or a :class:`ScenarioError` saying why
    it cannot be read (naming ``source``)."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        hint = ""
        if not path.suffix and len(path.parts) == 1:
            names = ", ".join(builtin_scenario_names()) or "none"
            hint = f", nor a built-in scenario (built-ins: {names})"
        raise ScenarioError(source, "", f"file not found{hint}") from None
    except IsADirectoryError:
        raise ScenarioError(source, "", "is a directory, not a scenario file") from None
    except OSError as error:
        if path.is_dir():
            raise ScenarioError(source, "", "is a directory, not a scenario file") from None
        raise ScenarioError(source, "", f"cannot read file: {error.strerror or error}") from None
    try:
        # a byte-order mark is a UTF-8 signature some editors write, not part of the text
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise ScenarioError(
            source, "", f"not UTF-8 text (byte {error.start}): not a TOML file"
        ) from None


def load_scenario(name_or_path: str | os.PathLike[str], overrides: Sequence[str] = ()) -> Scenario:
    """Load a built-in scenario or a scenario file, apply overrides and validate it.

    Parameters
    ----------
    name_or_path : str or path-like
        A string that is one of :func:`builtin_scenario_names` loads that built-in;
        anything else (and every ``os.PathLike``) is a path to a TOML file.
    overrides : sequence of str
        ``KEY=VALUE`` overrides (see :func:`apply_overrides`).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        When the file cannot be read, is not TOML, or its contents (after the
        overrides) are not a valid scenario. ``source`` is the built-in name or the path.
    """
    if isinstance(name_or_path, str) and name_or_path in builtin_scenario_names():
        source = name_or_path
        text = builtin_scenario_path_text(name_or_path)
    else:
        source = os.fspath(name_or_path)
        text = read_text_file(Path(source), source)
    data = parse_toml(text, source)
    return parse_scenario(apply_overrides(data, overrides, source), source)
