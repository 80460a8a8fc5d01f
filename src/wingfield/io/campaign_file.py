"""Campaign spec files (TOML): parse and validate into a :class:`CampaignSpec`.

Errors are :class:`~wingfield.io.schema.ScenarioError`, naming the file, the dotted field
and the bad value, like scenario files. The ``[guidance]`` and ``[vehicle]`` tables take
the same keys as in scenario files; the keys of the other tables come from the
declarations of the campaign's classes (:mod:`wingfield.io.schema`). See
``docs/campaigns.md`` for the format.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from wingfield.campaign.spec import (
    DEFAULT_VOLUMES,
    CampaignSpec,
    FaultSpec,
    FileEncounter,
    MultiEncounter,
    PairwiseEncounter,
)
from wingfield.io.scenario_file import parse_toml, read_guidance, read_text_file
from wingfield.io.schema import (
    ScenarioError,
    Where,
    build,
    check_keys,
    is_number,
    keys_of,
    read_table,
    restate,
    table_of,
)
from wingfield.validation import FieldError

__all__ = ["load_campaign", "parse_campaign"]

_SPEC_KEYS = {
    name: key
    for name, key in keys_of([CampaignSpec]).items()
    if key.field
    in ("name", "description", "runs", "seed", "dt", "batch_size", "bootstrap_samples")
}
_TOP_KEYS = (*_SPEC_KEYS, "encounter", "guidance", "vehicle", "faults", "volumes")
_ENCOUNTERS: Mapping[str, type] = {
    "pairwise": PairwiseEncounter,
    "multi": MultiEncounter,
    "file": FileEncounter,
}
_FILE_KEYS = {
    name: key
    for name, key in keys_of([FileEncounter]).items()
    if key.field not in ("files", "digests", "scenarios")
}
_FAULT_KEYS = keys_of([FaultSpec])


def _encounter(
    table: Mapping[str, object], where: Where, dt: float
) -> PairwiseEncounter | MultiEncounter | FileEncounter:
    kind = table.get("kind", "pairwise")
    if not isinstance(kind, str) or kind not in _ENCOUNTERS:
        raise where.error("kind", f"must be one of {', '.join(map(repr, _ENCOUNTERS))}", kind)
    if kind == "file":
        return _file_encounter(table, where, dt)
    cls = _ENCOUNTERS[str(kind)]
    keys = keys_of([cls])
    check_keys(table, where, ("kind", *keys))
    values = read_table(table, where, keys)
    return build(cls, values, keys, [(where, table)])  # type: ignore[no-any-return]


def _file_encounter(table: Mapping[str, object], where: Where, dt: float) -> FileEncounter:
    """The recorded encounters of ``[encounter] kind = "file"``: the folder's files,
    imported (:func:`~wingfield.io.encounter_file.load_encounter_folder`)."""
    from wingfield.io.encounter_file import load_encounter_folder

    check_keys(table, where, ("kind", *_FILE_KEYS), required=("folder",))
    values = read_table(table, where, _FILE_KEYS)
    for key in _FILE_KEYS.values():
        if key.field in values:
            try:  # before the files are read with them
                key.spec.check(key.field, values[key.field])
            except FieldError as error:
                raise restate(error, _FILE_KEYS, [(where, table)]) from None
    folder_text = values["folder"]
    folder = Path(where.source).parent / str(folder_text)
    if not folder.is_dir():
        raise where.error("folder", f"no such folder ({folder})", folder_text)
    defaults = {item.name: item.default for item in dataclasses.fields(FileEncounter)}
    pattern = str(values.get("pattern", defaults["pattern"]))
    files, digests, scenarios = load_encounter_folder(
        folder,
        pattern,
        dt=dt,
        own=str(values["own"]) if values.get("own") else None,
        speed=values.get("speed"),
        protected_radius=float(values.get("protected_radius", defaults["protected_radius"])),
    )
    if not files:
        raise where.error("folder", f"holds no file matching {pattern!r} ({folder})", folder_text)
    encounter: FileEncounter = build(
        FileEncounter,
        {**values, "files": files, "digests": digests, "scenarios": scenarios},
        _FILE_KEYS,
        [(where, table)],
    )
    return encounter


def _faults(table: Mapping[str, object], where: Where) -> FaultSpec:
    check_keys(table, where, tuple(_FAULT_KEYS))
    values = read_table(table, where, _FAULT_KEYS)
    return build(FaultSpec, values, _FAULT_KEYS, [(where, table)])  # type: ignore[no-any-return]


def _volumes(table: Mapping[str, object], where: Where) -> tuple[tuple[str, float], ...]:
    volumes = []
    for key, value in table.items():
        if not is_number(value) or not (float(value) > 0.0 and float(value) < float("inf")):
            raise where.error(str(key), "must be a positive radius in metres", value)
        volumes.append((str(key), float(value)))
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
    wingfield.io.schema.ScenarioError: c.toml: runs: must be a positive integer (got 0)
    """
    top = Where(source, "")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "expected a table of campaign keys", data)
    check_keys(data, top, _TOP_KEYS, required=("name", "runs", "seed"))
    values: dict[str, Any] = read_table(data, top, _SPEC_KEYS)
    dt = values.get(
        "dt", {item.name: item.default for item in dataclasses.fields(CampaignSpec)}["dt"]
    )
    values["encounter"] = _encounter(
        table_of(data.get("encounter", {}), top, "encounter"), top.inside("encounter"), dt
    )
    guidance = (top.inside("guidance"), table_of(data.get("guidance", {}), top, "guidance"))
    vehicle = (top.inside("vehicle"), table_of(data.get("vehicle", {}), top, "vehicle"))
    values["guidance"], values["vehicle"] = read_guidance([guidance], [vehicle])
    values["faults"] = _faults(
        table_of(data.get("faults", {}), top, "faults"), top.inside("faults")
    )
    values["volumes"] = DEFAULT_VOLUMES
    if "volumes" in data:
        values["volumes"] = _volumes(
            table_of(data["volumes"], top, "volumes"), top.inside("volumes")
        )
    try:
        return CampaignSpec(**values)
    except FieldError as error:
        if error.field == "method":
            where, table = guidance
            raise where.error("method", error.problem, table.get("method")) from None
        raise restate(error, _SPEC_KEYS, [(top, data)]) from None


def load_campaign(path: str | os.PathLike[str]) -> CampaignSpec:
    """Read, parse and validate a campaign spec file.

    Raises
    ------
    ScenarioError
        When the file cannot be read, is not TOML, or is not a valid campaign.
    """
    source = os.fspath(path)
    data = parse_toml(read_text_file(Path(source), source), source)
    return parse_campaign(data, source)
