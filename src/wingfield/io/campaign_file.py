"""Campaign spec files (TOML): parse and validate into a :class:`CampaignSpec`.

Errors are :class:`~wingfield.io.scenario_file.ScenarioError`, naming the file, the dotted
field and the bad value, like scenario files. The ``[guidance]`` table takes the same
keys as in scenario files. See ``docs/campaigns.md`` for the format.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from wingfield.campaign.spec import (
    DEFAULT_BATCH_SIZE,
    DEFAULT_VOLUMES,
    CampaignSpec,
    FaultSpec,
    MultiEncounter,
    PairwiseEncounter,
)
from wingfield.io.scenario_file import (
    ScenarioError,
    _check_keys,
    _guidance,
    _guidance_values,
    _is_number,
    _name,
    _number,
    _parse_toml,
    _read_file,
    _rejected,
    _table,
    _text,
    _Where,
)

__all__ = ["load_campaign", "parse_campaign"]

_TOP_KEYS = (
    "name",
    "description",
    "runs",
    "seed",
    "dt_s",
    "batch_size",
    "bootstrap_samples",
    "encounter",
    "guidance",
    "faults",
    "volumes",
)
_KINDS = ("pairwise", "multi")
#: File key -> (field, converts degrees) of a pairwise [lo, hi] range.
_PAIRWISE_RANGES = {
    "own_airspeed_mps": ("own_airspeed", False),
    "intruder_airspeed_mps": ("intruder_airspeed", False),
    "crossing_angle_deg": ("crossing_angle", True),
    "miss_distance_m": ("miss_distance", False),
    "time_to_cpa_s": ("time_to_cpa", False),
}
_PAIRWISE_NUMBERS = {
    "protected_radius_m": "protected_radius",
    "time_after_cpa_s": "time_after_cpa",
}
_MULTI_NUMBERS = {
    "area_m": "area",
    "protected_radius_m": "protected_radius",
    "min_start_separation_m": "min_start_separation",
    "min_path_length_m": "min_path_length",
}
_FAULT_KEYS = {
    "position_noise_m": "position_noise",
    "latency_s": "latency",
    "update_rate_hz": "update_rate",
    "dropout_probability": "dropout_probability",
}
_TOP_FIELD_TO_KEY = {
    "name": "name",
    "runs": "runs",
    "seed": "seed",
    "dt": "dt_s",
    "batch_size": "batch_size",
    "bootstrap_samples": "bootstrap_samples",
}


def _blamed(
    error: ValueError, where: _Where, table: Mapping[str, object], field_to_key: Mapping[str, str]
) -> ScenarioError:
    """A constructor's ``ValueError`` as a :class:`ScenarioError` on the file's key.

    The constructors' messages start with the field's name (or, in the file's units, its
    key), which the error already names.
    """
    blamed = _rejected(error, where, table, field_to_key)
    words = blamed.problem.split(maxsplit=1)
    named = len(words) == 2 and (words[0] in field_to_key or words[0] in field_to_key.values())
    if named and blamed.field != where.path:
        blamed.problem = words[1]
    return blamed


def _integer(value: object, where: _Where, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise where.error(key, "expected an integer", value)
    return value


def _range(value: object, where: _Where, key: str, degrees: bool) -> tuple[float, float]:
    """A ``[lo, hi]`` pair, or one number for a fixed value."""
    if _is_number(value):
        number = _number(value, where, key)
        pair = (number, number)
    elif isinstance(value, list | tuple) and len(value) == 2:
        pair = (_number(value[0], where, key), _number(value[1], where, key))
    else:
        raise where.error(key, "expected [lo, hi] or a number", value)
    if pair[0] > pair[1]:
        raise where.error(key, "lo must not exceed hi", value)
    return (math.radians(pair[0]), math.radians(pair[1])) if degrees else pair


def _levels(value: object, where: _Where, key: str) -> tuple[float, ...]:
    """A number, or a list of levels (one drawn per run)."""
    items = value if isinstance(value, list | tuple) else [value]
    if not items:
        raise where.error(key, "expected a number or a non-empty list of levels", value)
    levels = tuple(_number(item, where, key) for item in items)
    if len(set(levels)) != len(levels):
        raise where.error(key, "levels must not repeat", value)
    return levels


def _encounter(table: Mapping[str, object], where: _Where) -> PairwiseEncounter | MultiEncounter:
    kind = table.get("kind", "pairwise")
    if kind not in _KINDS:
        raise where.error("kind", f"must be one of {', '.join(map(repr, _KINDS))}", kind)
    values: dict[str, Any] = {}
    field_to_key: dict[str, str] = {}
    if kind == "pairwise":
        known = ("kind", "intruder", *_PAIRWISE_RANGES, *_PAIRWISE_NUMBERS)
        _check_keys(table, where, known)
        if "intruder" in table:
            values["intruder"] = _text(table["intruder"], where, "intruder")
            field_to_key["intruder"] = "intruder"
        for key, (name, degrees) in _PAIRWISE_RANGES.items():
            field_to_key[name] = key
            if key in table:
                values[name] = _range(table[key], where, key, degrees)
        for key, name in _PAIRWISE_NUMBERS.items():
            field_to_key[name] = key
            if key in table:
                values[name] = _number(table[key], where, key)
        builder: type[PairwiseEncounter] | type[MultiEncounter] = PairwiseEncounter
    else:
        known = ("kind", "agents", "airspeed_mps", *_MULTI_NUMBERS)
        _check_keys(table, where, known)
        field_to_key = {"agents": "agents", "airspeed": "airspeed_mps"}
        if "agents" in table:
            values["agents"] = _integer(table["agents"], where, "agents")
        if "airspeed_mps" in table:
            values["airspeed"] = _range(table["airspeed_mps"], where, "airspeed_mps", False)
        for key, name in _MULTI_NUMBERS.items():
            field_to_key[name] = key
            if key in table:
                values[name] = _number(table[key], where, key)
        builder = MultiEncounter
    try:
        return builder(**values)
    except ValueError as error:
        raise _blamed(error, where, table, field_to_key) from None


def _faults(table: Mapping[str, object], where: _Where) -> FaultSpec:
    _check_keys(table, where, tuple(_FAULT_KEYS))
    values = {_FAULT_KEYS[key]: _levels(value, where, key) for key, value in table.items()}
    try:
        return FaultSpec(**values)
    except ValueError as error:
        raise _blamed(error, where, table, {v: k for k, v in _FAULT_KEYS.items()}) from None


def _volumes(table: Mapping[str, object], where: _Where) -> tuple[tuple[str, float], ...]:
    volumes = []
    for key, value in table.items():
        radius = _number(value, where, str(key))
        if radius <= 0.0:
            raise where.error(str(key), "must be a positive radius in metres", value)
        volumes.append((str(key), radius))
    if not volumes:
        raise ScenarioError(where.source, where.path, "needs at least one volume")
    return tuple(volumes)


def parse_campaign(data: Mapping[str, object], source: str) -> CampaignSpec:
    """Validate the contents of a campaign file and build the :class:`CampaignSpec`.

    Parameters
    ----------
    data : mapping
        The file's tables, as returned by :func:`tomllib.loads`.
    source : str
        The file path, used in error messages.

    Returns
    -------
    CampaignSpec

    Raises
    ------
    ScenarioError
        Naming the field and the bad value.

    Examples
    --------
    >>> spec = parse_campaign({"name": "c", "runs": 10, "seed": 1}, "c.toml")
    >>> spec.encounter.kind, spec.faults.swept
    ('pairwise', ())
    >>> parse_campaign({"name": "c", "runs": 0, "seed": 1}, "c.toml")
    Traceback (most recent call last):
    ...
    wingfield.io.scenario_file.ScenarioError: c.toml: runs: must be a positive integer (got 0)
    """
    top = _Where(source, "")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "expected a table of campaign keys", data)
    _check_keys(data, top, _TOP_KEYS, required=("name", "runs", "seed"))
    name = _name(data["name"], top, "name")
    description = _text(data.get("description", ""), top, "description")
    runs = _integer(data["runs"], top, "runs")
    seed = _integer(data["seed"], top, "seed")
    batch_size = _integer(data.get("batch_size", DEFAULT_BATCH_SIZE), top, "batch_size")
    bootstrap = _integer(data.get("bootstrap_samples", 2000), top, "bootstrap_samples")
    dt = _number(data.get("dt_s", 0.05), top, "dt_s")
    encounter = _encounter(
        _table(data.get("encounter", {}), top, "encounter"), _Where(source, "encounter")
    )
    guidance_table = _table(data.get("guidance", {}), top, "guidance")
    guidance_where = _Where(source, "guidance")
    guidance = _guidance(
        _guidance_values(guidance_table, guidance_where), [(guidance_where, guidance_table)]
    )
    faults = _faults(_table(data.get("faults", {}), top, "faults"), _Where(source, "faults"))
    volumes = DEFAULT_VOLUMES
    if "volumes" in data:
        volumes = _volumes(_table(data["volumes"], top, "volumes"), _Where(source, "volumes"))
    try:
        return CampaignSpec(
            name=name,
            description=description,
            runs=runs,
            seed=seed,
            encounter=encounter,
            guidance=guidance,
            faults=faults,
            dt=dt,
            batch_size=batch_size,
            volumes=volumes,
            bootstrap_samples=bootstrap,
        )
    except ValueError as error:
        message = str(error)
        if message.startswith("method "):
            raise guidance_where.error(
                "method", message.removeprefix("method "), guidance_table.get("method")
            ) from None
        raise _blamed(error, top, data, _TOP_FIELD_TO_KEY) from None


def load_campaign(path: str | os.PathLike[str]) -> CampaignSpec:
    """Read, parse and validate a campaign spec file.

    Raises
    ------
    ScenarioError
        When the file cannot be read, is not TOML, or is not a valid campaign.
    """
    source = os.fspath(path)
    data = _parse_toml(_read_file(Path(source), source), source)
    return parse_campaign(data, source)
