"""Scenario files: TOML text parsed once, at the edge, into a validated :class:`Scenario`.

A scenario file names its quantities in the units a person writes (``duration_s``,
``max_bank_deg``); the parser converts them to SI units and radians, checks every value,
and builds the frozen dataclasses of :mod:`wingfield.sim.scenario`. Every problem is
raised as a :class:`ScenarioError` that names the file, the dotted path of the field and
the bad value, for example ``head-on.toml: agents[1].airspeed_mps: must be positive
(got -3.0)``; a key in degrees is explained in degrees (``guidance.max_bank_deg:
max_bank_deg must lie in (0, 90) deg (got 95)``).

The format::

    name = "head-on"              # required
    description = "..."           # optional
    duration_s = 200.0            # required, > 0
    dt_s = 0.05                   # optional (DEFAULT_DT), > 0 and <= duration_s

    [guidance]                    # optional: the law every agent runs
    method = "cauchy"             # one of wingfield.guidance.METHODS
    max_bank_deg = 35.0           # -> GuidanceParams.max_bank [rad]
    # ... any key of guidance_defaults()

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

    [[obstacles]]                 # optional
    id = "tower"                  # required
    position = [500.0, 550.0]     # required [m]
    velocity = [0.0, 0.0]         # optional, [m/s]
    protected_radius_m = 11.0     # required, > 0

The ``[guidance]`` keys, their :class:`~wingfield.guidance.GuidanceParams` fields and
unit conversions live in one table; their defaults are those of ``GuidanceParams``,
shown in file units by :func:`guidance_defaults`:

>>> import math
>>> from wingfield.guidance import GuidanceParams
>>> defaults = guidance_defaults()
>>> defaults["max_bank_deg"] == round(math.degrees(GuidanceParams().max_bank), 10)
True
>>> defaults["form"] == GuidanceParams().form
True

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
import difflib
import importlib.resources
import math
import os
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeGuard

from wingfield.fields.cauchy import FORCE_FORMS
from wingfield.guidance import ATTRACTIONS, CONTOURS, METHODS, GuidanceParams
from wingfield.sim.scenario import DEFAULT_DT, AgentSpec, ObstacleSpec, Scenario

__all__ = [
    "DEFAULT_AGENT_RADIUS",
    "DEFAULT_AIRSPEED",
    "ScenarioError",
    "apply_overrides",
    "builtin_scenario_names",
    "builtin_scenario_path_text",
    "guidance_defaults",
    "list_builtin_scenarios",
    "load_scenario",
    "parse_scenario",
]

#: Airspeed of an agent whose file gives no ``airspeed_mps`` [m/s].
DEFAULT_AIRSPEED = 15.0
#: Protected radius of an agent whose file gives no ``protected_radius_m`` [m].
DEFAULT_AGENT_RADIUS = 30.0

_BUILTIN_PACKAGE = "wingfield.scenarios"
_SUFFIX = ".toml"


class ScenarioError(Exception):
    """A scenario file, built-in scenario or override that cannot be used.

    Parameters
    ----------
    source : str
        The file path or built-in scenario name.
    field : str
        Dotted path of the offending field (``agents[1].airspeed_mps``,
        ``guidance.form``, ``--set KEY``), or ``""`` for a problem with the whole file.
    problem : str
        What is wrong, in a few words.
    value : object, optional
        The bad value; ``None`` when there is none to show (e.g. a missing key).

    Examples
    --------
    >>> str(ScenarioError("a.toml", "duration_s", "must be positive", -1.0))
    'a.toml: duration_s: must be positive (got -1.0)'
    >>> str(ScenarioError("a.toml", "", "file not found"))
    'a.toml: file not found'
    """

    def __init__(self, source: str, field: str, problem: str, value: object = None) -> None:
        super().__init__(source, field, problem, value)
        self.source = source
        self.field = field
        self.problem = problem
        self.value = value

    def __str__(self) -> str:
        parts = [part for part in (self.source, self.field) if part]
        text = ": ".join([*parts, self.problem])
        if self.value is not None:
            text += f" (got {self.value!r})"
        return text


# --- reading single values ---------------------------------------------------------------


@dataclass(frozen=True)
class _Where:
    """Where a value comes from: the source and the dotted path of its table."""

    source: str
    path: str

    def at(self, key: str) -> str:
        """The dotted path of ``key`` in this table."""
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, problem: str, value: object = None) -> ScenarioError:
        """A :class:`ScenarioError` for ``key`` of this table."""
        return ScenarioError(self.source, self.at(key), problem, value)


def _is_number(value: object) -> TypeGuard[int | float]:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number(value: object, where: _Where, key: str) -> float:
    if not _is_number(value):
        raise where.error(key, "expected a number", value)
    number = float(value)
    if not math.isfinite(number):
        raise where.error(key, "must be finite", value)
    return number


def _positive(value: object, where: _Where, key: str) -> float:
    number = _number(value, where, key)
    if number <= 0.0:
        raise where.error(key, "must be positive", value)
    return number


def _degrees(value: object, where: _Where, key: str) -> float:
    return math.radians(_number(value, where, key))


def _boolean(value: object, where: _Where, key: str) -> bool:
    if not isinstance(value, bool):
        raise where.error(key, "expected true or false", value)
    return value


def _text(value: object, where: _Where, key: str) -> str:
    if not isinstance(value, str):
        raise where.error(key, "expected a string", value)
    return value


def _name(value: object, where: _Where, key: str) -> str:
    text = _text(value, where, key)
    if not text.strip():
        raise where.error(key, "must not be empty", value)
    return text


def _choice(options: Sequence[str]) -> Callable[[object, _Where, str], str]:
    def read(value: object, where: _Where, key: str) -> str:
        text = _text(value, where, key)
        if text not in options:
            raise where.error(key, f"must be one of {', '.join(map(repr, options))}", value)
        return text

    return read


def _vector(value: object, where: _Where, key: str) -> tuple[float, float]:
    if not isinstance(value, list | tuple):
        raise where.error(key, "expected a list of 2 numbers [x, y]", value)
    if len(value) != 2:
        raise where.error(key, f"expected 2 numbers [x, y], not {len(value)}", value)
    components = []
    for component in value:
        if not _is_number(component):
            raise where.error(key, "expected a list of 2 numbers [x, y]", value)
        if not math.isfinite(component):
            raise where.error(key, "must be finite", value)
        components.append(float(component))
    return (components[0], components[1])


def _same(value: Any) -> object:
    return value


def _to_degrees(value: Any) -> object:
    return round(math.degrees(value), 10)


# --- the [guidance] table ------------------------------------------------------------------


@dataclass(frozen=True)
class _GuidanceKey:
    """How one ``[guidance]`` key maps onto a :class:`GuidanceParams` field.

    ``read`` checks the file's value and converts it to the field's units; ``to_file``
    converts a field value back to file units (for :func:`guidance_defaults`).
    """

    field: str
    read: Callable[[object, _Where, str], object]
    to_file: Callable[[Any], object] = _same


#: File key -> GuidanceParams field and conversion. A new key is one line here.
_GUIDANCE_KEYS: Mapping[str, _GuidanceKey] = {
    "method": _GuidanceKey("method", _choice(METHODS)),
    "form": _GuidanceKey("form", _choice(FORCE_FORMS)),
    "contours": _GuidanceKey("contours", _choice(CONTOURS)),
    "attraction": _GuidanceKey("attraction", _choice(ATTRACTIONS)),
    "k_att": _GuidanceKey("k_att", _number),
    "max_attraction": _GuidanceKey("max_attraction", _number),
    "k_rep0": _GuidanceKey("k_rep0", _number),
    "gamma": _GuidanceKey("gamma", _number),
    "max_bank_deg": _GuidanceKey("max_bank", _degrees, _to_degrees),
    "heading_gain": _GuidanceKey("heading_gain", _number),
    "head_on_tie_break": _GuidanceKey("head_on_tie_break", _boolean),
    "tie_break_band": _GuidanceKey("tie_break_band", _number),
    "khatib_gain": _GuidanceKey("khatib_gain", _number),
    "khatib_influence": _GuidanceKey("khatib_influence", _number),
    "course_at_infinity_deg": _GuidanceKey("course_at_infinity", _degrees, _to_degrees),
    "k_path": _GuidanceKey("k_path", _number),
    "reference_radius_m": _GuidanceKey("reference_radius", _number),
    "jitter_suppression": _GuidanceKey("jitter_suppression", _boolean),
    "reversal_taper_deg": _GuidanceKey("reversal_taper", _degrees, _to_degrees),
    "reversal_hysteresis_deg": _GuidanceKey("reversal_hysteresis", _degrees, _to_degrees),
    "course_dead_zone_deg": _GuidanceKey("course_dead_zone", _degrees, _to_degrees),
    "force_confidence": _GuidanceKey("force_confidence", _number),
    "direction_filter_time_s": _GuidanceKey("direction_filter_time", _number),
    "steady_direction": _GuidanceKey("steady_direction", _number),
    "bank_dead_zone_deg": _GuidanceKey("bank_dead_zone", _degrees, _to_degrees),
    "command_filter_time_s": _GuidanceKey("command_filter_time", _number),
    "near_boost": _GuidanceKey("near_boost", _number),
    "near_reach": _GuidanceKey("near_reach", _number),
}


def guidance_defaults() -> dict[str, object]:
    """The default of every ``[guidance]`` key, in file units.

    Returns
    -------
    dict
        File key (e.g. ``"max_bank_deg"``) -> the :class:`GuidanceParams` default
        converted to the file's units, in the order of the format table.
    """
    params = GuidanceParams()
    return {key: spec.to_file(getattr(params, spec.field)) for key, spec in _GUIDANCE_KEYS.items()}


# --- tables ------------------------------------------------------------------------------


def _table(value: object, where: _Where, key: str) -> Mapping[str, object]:
    if not isinstance(value, Mapping):
        raise where.error(key, "expected a table", value)
    return value


def _check_keys(
    table: Mapping[str, object],
    where: _Where,
    known: Sequence[str],
    required: Sequence[str] = (),
) -> None:
    for key, value in table.items():
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise where.error(str(key), f"unknown key{hint}", value)
    for key in required:
        if key not in table:
            raise where.error(key, "missing required key")


def _strip_got(message: str) -> str:
    return re.sub(r",? got .*$", "", message)


def _in_file_units(problem: str, key: str, field_to_key: Mapping[str, str]) -> str:
    """``problem`` in the units of the file's ``key``.

    The constructors check angles in radians; for a key in degrees (``..._deg``) the
    bounds (``pi/2``, ``0.61 rad``) are given in degrees and the angle fields it names by
    their file keys, so that the message reads in the units of the value it quotes.
    """
    if not key.endswith("_deg"):
        return problem
    for field, file_key in field_to_key.items():
        if file_key.endswith("_deg"):
            problem = re.sub(rf"\b{field}\b", file_key, problem)
    problem = re.sub(
        r"([-+]?\d[\d.]*(?:e[-+]?\d+)?) rad\b",
        lambda number: f"{math.degrees(float(number.group(1))):.10g} deg",
        problem,
    )
    problem = re.sub(r"\bpi/2\b", "90", problem)
    problem = re.sub(r"\bpi\b", "180", problem)
    return re.sub(r"\brad\b", "deg", problem)


def _rejected(
    error: ValueError,
    where: _Where,
    table: Mapping[str, object],
    field_to_key: Mapping[str, str],
) -> ScenarioError:
    """Turn a dataclass constructor's ``ValueError`` into a :class:`ScenarioError`.

    The constructors name the offending field first (``"max_bank must ..."``); when that
    field is known, the error points at its file key and value, otherwise at the table.
    """
    message = str(error)
    words = message.split(maxsplit=1)
    key = field_to_key.get(words[0]) if words else None
    if key is not None and key in table:
        return where.error(key, _in_file_units(_strip_got(message), key, field_to_key), table[key])
    return ScenarioError(where.source, where.path, message)


def _guidance_values(table: Mapping[str, object], where: _Where) -> dict[str, object]:
    _check_keys(table, where, tuple(_GUIDANCE_KEYS))
    return {
        _GUIDANCE_KEYS[key].field: _GUIDANCE_KEYS[key].read(value, where, key)
        for key, value in table.items()
    }


_GUIDANCE_FIELD_TO_KEY = {spec.field: key for key, spec in _GUIDANCE_KEYS.items()}


def _guidance(
    values: Mapping[str, object],
    wheres: Sequence[tuple[_Where, Mapping[str, object]]],
) -> GuidanceParams:
    """Build ``GuidanceParams`` from ``values``, blaming the last table that set a field."""
    try:
        return GuidanceParams(**values)  # type: ignore[arg-type]
    except ValueError as error:
        words = str(error).split(maxsplit=1)
        key = _GUIDANCE_FIELD_TO_KEY.get(words[0]) if words else None
        blamed = [pair for pair in wheres if key is not None and key in pair[1]] or wheres
        where, table = blamed[-1]
        raise _rejected(error, where, table, _GUIDANCE_FIELD_TO_KEY) from None


_TOP_KEYS = ("name", "description", "duration_s", "dt_s", "guidance", "agents", "obstacles")
_AGENT_KEYS = (
    "id",
    "start",
    "goal",
    "airspeed_mps",
    "protected_radius_m",
    "heading_deg",
    "goal_radius_m",
    "guidance",
)
_AGENT_FIELD_TO_KEY = {
    "id": "id",
    "start": "start",
    "goal": "goal",
    "airspeed": "airspeed_mps",
    "protected_radius": "protected_radius_m",
    "course": "heading_deg",
    "goal_radius": "goal_radius_m",
}
_OBSTACLE_KEYS = ("id", "position", "velocity", "protected_radius_m")
_OBSTACLE_FIELD_TO_KEY = {
    "id": "id",
    "position": "position",
    "velocity": "velocity",
    "protected_radius": "protected_radius_m",
}
_SCENARIO_FIELD_TO_KEY = {"duration": "duration_s", "dt": "dt_s", "name": "name"}


def _tables(data: Mapping[str, object], where: _Where, key: str) -> list[Mapping[str, object]]:
    value = data.get(key, [])
    if not isinstance(value, list | tuple):
        raise where.error(key, "expected an array of tables ([[" + key + "]])", value)
    item_where = _Where(where.source, "")
    return [_table(item, item_where, f"{key}[{index}]") for index, item in enumerate(value)]


def _agent(
    table: Mapping[str, object],
    where: _Where,
    guidance_values: Mapping[str, object],
    scenario_guidance: tuple[_Where, Mapping[str, object]],
) -> AgentSpec:
    _check_keys(table, where, _AGENT_KEYS, required=("id", "start", "goal"))
    own = _table(table.get("guidance", {}), where, "guidance")
    own_where = _Where(where.source, where.at("guidance"))
    merged = {**guidance_values, **_guidance_values(own, own_where)}
    params = _guidance(merged, [scenario_guidance, (own_where, own)])
    heading = table.get("heading_deg")
    goal_radius = table.get("goal_radius_m")
    try:
        return AgentSpec(
            id=_name(table["id"], where, "id"),
            start=_vector(table["start"], where, "start"),
            goal=_vector(table["goal"], where, "goal"),
            airspeed=_positive(table.get("airspeed_mps", DEFAULT_AIRSPEED), where, "airspeed_mps"),
            protected_radius=_positive(
                table.get("protected_radius_m", DEFAULT_AGENT_RADIUS), where, "protected_radius_m"
            ),
            course=None if heading is None else _degrees(heading, where, "heading_deg"),
            goal_radius=(
                None if goal_radius is None else _positive(goal_radius, where, "goal_radius_m")
            ),
            guidance=params,
        )
    except ValueError as error:
        raise _rejected(error, where, table, _AGENT_FIELD_TO_KEY) from None


def _obstacle(table: Mapping[str, object], where: _Where) -> ObstacleSpec:
    _check_keys(table, where, _OBSTACLE_KEYS, required=("id", "position", "protected_radius_m"))
    try:
        return ObstacleSpec(
            id=_name(table["id"], where, "id"),
            position=_vector(table["position"], where, "position"),
            velocity=_vector(table.get("velocity", [0.0, 0.0]), where, "velocity"),
            protected_radius=_positive(table["protected_radius_m"], where, "protected_radius_m"),
        )
    except ValueError as error:
        raise _rejected(error, where, table, _OBSTACLE_FIELD_TO_KEY) from None


def _check_unique_ids(
    agents: Sequence[AgentSpec], obstacles: Sequence[ObstacleSpec], source: str
) -> None:
    seen: dict[str, str] = {}
    paths = [f"agents[{i}]" for i in range(len(agents))]
    paths += [f"obstacles[{i}]" for i in range(len(obstacles))]
    ids = [agent.id for agent in agents] + [obstacle.id for obstacle in obstacles]
    for path, body_id in zip(paths, ids, strict=True):
        if body_id in seen:
            raise ScenarioError(
                source, f"{path}.id", f"duplicate id, already used by {seen[body_id]}", body_id
            )
        seen[body_id] = path


def _check_geometry(
    agents: Sequence[AgentSpec], obstacles: Sequence[ObstacleSpec], source: str
) -> None:
    static = [
        (index, obstacle)
        for index, obstacle in enumerate(obstacles)
        if obstacle.velocity == (0.0, 0.0)
    ]
    for agent_index, agent in enumerate(agents):
        for key, point in (("start", agent.start), ("goal", agent.goal)):
            for _, obstacle in static:
                distance = math.dist(point, obstacle.position)
                if distance < obstacle.protected_radius:
                    raise ScenarioError(
                        source,
                        f"agents[{agent_index}].{key}",
                        f"inside static obstacle {obstacle.id!r}: {distance:.3g} m from its "
                        f"centre, protected radius {obstacle.protected_radius:.3g} m",
                        list(point),
                    )
    for second_index, second in enumerate(agents):
        for first in agents[:second_index]:
            distance = math.dist(first.start, second.start)
            needed = max(first.protected_radius, second.protected_radius)
            if distance < needed:
                raise ScenarioError(
                    source,
                    f"agents[{second_index}].start",
                    f"agents {first.id!r} and {second.id!r} start {distance:.3g} m apart, "
                    f"closer than the larger protected radius {needed:.3g} m",
                    list(second.start),
                )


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
    wingfield.io.scenario_file.ScenarioError: demo.toml: duration_s: must be positive (got 0)
    """
    top = _Where(source, "")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "expected a table of scenario keys", data)
    _check_keys(data, top, _TOP_KEYS, required=("name", "duration_s"))
    name = _name(data["name"], top, "name")
    description = _text(data.get("description", ""), top, "description")
    duration = _positive(data["duration_s"], top, "duration_s")
    dt = _positive(data.get("dt_s", DEFAULT_DT), top, "dt_s")
    if dt > duration:
        raise top.error("dt_s", f"must not exceed duration_s ({duration:g})", data.get("dt_s"))

    guidance_table = _table(data.get("guidance", {}), top, "guidance")
    guidance_where = _Where(source, "guidance")
    guidance_values = _guidance_values(guidance_table, guidance_where)
    _guidance(guidance_values, [(guidance_where, guidance_table)])

    agent_tables = _tables(data, top, "agents")
    if not agent_tables:
        raise top.error("agents", "at least one [[agents]] table is required")
    agents = tuple(
        _agent(
            table,
            _Where(source, f"agents[{index}]"),
            guidance_values,
            (guidance_where, guidance_table),
        )
        for index, table in enumerate(agent_tables)
    )
    obstacles = tuple(
        _obstacle(table, _Where(source, f"obstacles[{index}]"))
        for index, table in enumerate(_tables(data, top, "obstacles"))
    )
    _check_unique_ids(agents, obstacles, source)
    _check_geometry(agents, obstacles, source)
    try:
        return Scenario(
            name=name,
            description=description,
            duration=duration,
            dt=dt,
            agents=agents,
            obstacles=obstacles,
        )
    except ValueError as error:
        raise _rejected(error, top, data, _SCENARIO_FIELD_TO_KEY) from None


# --- overrides ---------------------------------------------------------------------------

_INDEX = re.compile(r"-?[0-9]+")
_CREATABLE_TABLES = ("guidance",)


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
        missing ``guidance`` tables are created. ``VALUE`` is read as a TOML value
        (``20``, ``true``, ``[1, 2]``, ``"text"``), or taken as a bare string when it is
        not one (``paper``).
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


def _parse_toml(text: str, source: str) -> dict[str, Any]:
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
        data = _parse_toml(builtin_scenario_path_text(name), name)
        description = data.get("description", "")
        listing.append(
            {"name": name, "description": description if isinstance(description, str) else ""}
        )
    return listing


def _read_file(path: Path, source: str) -> str:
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
        return raw.decode("utf-8")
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
        text = _read_file(Path(source), source)
    data = _parse_toml(text, source)
    return parse_scenario(apply_overrides(data, overrides, source), source)
