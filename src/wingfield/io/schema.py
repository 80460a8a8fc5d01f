"""The file schema: how the declared fields of the parameter classes appear in files.

Every parameter class declares its fields' constraints (:mod:`wingfield.validation`). This
module derives from those declarations, and from nothing else, the keys a TOML file
writes, their units, how a file's value is read and converted to SI units, and how a
rejected value is explained in the file's own terms:

- a field's key is its name (or its declared ``file_name``) with the suffix of its unit:
  ``_m`` for metres, ``_s`` for seconds, ``_mps`` for m/s, ``_hz`` for hertz, and ``_deg``
  for an angle, which the file gives in degrees (``max_bank`` -> ``max_bank_deg``); other
  units have no suffix (``k_att`` in 1/m);
- a value is checked for its type (a number, never a bool; ``true``/``false``; a string;
  ``[x, y]``; ``[lo, hi]`` or one number; one number or a list of levels; an integer) and
  converted; the class's constructor then checks the rest, and a
  :class:`~wingfield.validation.FieldError` is restated with the key, the bounds in the
  key's units and the value as the file wrote it.

Errors are :class:`ScenarioError`: one line naming the file, the dotted path of the
field and the bad value.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeGuard

from wingfield.validation import (
    Choice,
    Count,
    FieldError,
    Flag,
    Interval,
    Levels,
    Quantity,
    Range,
    Spec,
    Text,
    Vector,
    declared_fields,
)

__all__ = [
    "Key",
    "ScenarioError",
    "Where",
    "build",
    "check_keys",
    "is_number",
    "keys_of",
    "read_table",
    "read_value",
    "restate",
    "table_of",
    "to_file_units",
]

#: SI unit -> (suffix of the file key, file units per SI unit, name of the file's unit).
_UNITS: Mapping[str, tuple[str, float, str]] = {
    "m": ("_m", 1.0, "m"),
    "s": ("_s", 1.0, "s"),
    "m/s": ("_mps", 1.0, "m/s"),
    "Hz": ("_hz", 1.0, "Hz"),
    "rad": ("_deg", 180.0 / math.pi, "deg"),
}


class ScenarioError(Exception):
    """A scenario or campaign file, built-in scenario or override that cannot be used.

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


@dataclass(frozen=True)
class Where:
    """Where a table comes from: the source and the dotted path of the table."""

    source: str
    path: str

    def at(self, key: str) -> str:
        """The dotted path of ``key`` in this table."""
        return f"{self.path}.{key}" if self.path else key

    def inside(self, key: str) -> Where:
        """The table ``key`` of this one."""
        return Where(self.source, self.at(key))

    def error(self, key: str, problem: str, value: object = None) -> ScenarioError:
        """A :class:`ScenarioError` for ``key`` of this table (``""``: the table)."""
        return ScenarioError(self.source, self.at(key) if key else self.path, problem, value)


@dataclass(frozen=True)
class Key:
    """One file key: the field it sets, its declaration, and its unit in the file."""

    name: str
    field: str
    spec: Spec
    scale: float = 1.0
    unit: str = ""

    def to_file(self, value: Any) -> Any:
        """A field value (SI) in the file's units."""
        if value is None or self.scale == 1.0:
            return value
        if isinstance(value, tuple):
            return [round(item * self.scale, 10) for item in value]
        return round(value * self.scale, 10)


def is_number(value: object) -> TypeGuard[int | float]:
    """A TOML number: an int or a float, not a bool."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def _unit(spec: Spec) -> str:
    return getattr(spec, "unit", "") if isinstance(spec, Quantity | Range | Levels) else ""


def keys_of(classes: Iterable[type]) -> dict[str, Key]:
    """The file keys of the declared fields of some parameter classes, by key.

    Examples
    --------
    >>> from wingfield.models import HeadingAutopilot
    >>> keys = keys_of([HeadingAutopilot])
    >>> keys["max_bank_deg"].field, keys["heading_gain"].unit
    ('max_bank', '1/s')
    """
    keys: dict[str, Key] = {}
    for cls in classes:
        for item, spec in declared_fields(cls):
            unit = _unit(spec)
            suffix, scale, file_unit = _UNITS.get(unit, ("", 1.0, unit))
            stem = (spec.file_name if isinstance(spec, Quantity) else None) or item.name
            keys[stem + suffix] = Key(stem + suffix, item.name, spec, scale, file_unit)
    return keys


def to_file_units(keys: Mapping[str, Key], values: Mapping[str, Any]) -> dict[str, Any]:
    """Field values (SI) as a file would write them, by key, in the order of ``keys``."""
    return {
        name: key.to_file(values[key.field]) for name, key in keys.items() if key.field in values
    }


def _number(value: object, where: Where, key: str) -> float:
    if not is_number(value):
        raise where.error(key, "expected a number", value)
    number = float(value)
    if not math.isfinite(number):
        raise where.error(key, "must be finite", value)
    return number


def read_value(key: Key, value: object, where: Where) -> Any:
    """Check a file's value for its type and convert it to the field's SI units."""
    spec = key.spec
    name = key.name
    if isinstance(spec, Quantity):
        return _number(value, where, name) / key.scale
    if isinstance(spec, Flag):
        if not isinstance(value, bool):
            raise where.error(name, "expected true or false", value)
        return value
    if isinstance(spec, Choice | Text):
        if not isinstance(value, str):
            raise where.error(name, "expected a string", value)
        if isinstance(spec, Choice) and value not in spec.options:
            options = ", ".join(map(repr, spec.options))
            raise where.error(name, f"must be one of {options}", value)
        return value
    if isinstance(spec, Vector):
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise where.error(name, "expected a list of 2 numbers [x, y]", value)
        if not all(is_number(component) for component in value):
            raise where.error(name, "expected a list of 2 numbers [x, y]", value)
        if not all(math.isfinite(component) for component in value):
            raise where.error(name, "must be finite", value)
        return (float(value[0]), float(value[1]))
    if isinstance(spec, Range):
        if is_number(value):
            number = _number(value, where, name) / key.scale
            return (number, number)
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise where.error(name, "expected [lo, hi] or a number", value)
        low, high = (_number(item, where, name) / key.scale for item in value)
        if low > high:
            raise where.error(name, "lo must not exceed hi", value)
        return (low, high)
    if isinstance(spec, Levels):
        items = value if isinstance(value, list | tuple) else [value]
        if not items:
            raise where.error(name, "expected a number or a non-empty list of levels", value)
        return tuple(_number(item, where, name) / key.scale for item in items)
    if isinstance(spec, Count):
        if isinstance(value, bool) or not isinstance(value, int):
            raise where.error(name, "expected an integer", value)
        return value
    return value  # pragma: no cover - every declaration is handled above


def check_keys(
    table: Mapping[str, object],
    where: Where,
    known: Sequence[str],
    required: Sequence[str] = (),
    elsewhere: Mapping[str, str] | None = None,
) -> None:
    """Refuse unknown keys (with the closest known one, or where the key belongs, in the
    message) and missing required ones."""
    for key, value in table.items():
        if key not in known:
            if elsewhere and key in elsewhere:
                raise where.error(str(key), f"unknown key here ({elsewhere[key]})", value)
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise where.error(str(key), f"unknown key{hint}", value)
    for key in required:
        if key not in table:
            raise where.error(key, "missing required key")


def table_of(value: object, where: Where, key: str) -> Mapping[str, object]:
    """``value`` as a table, or an error naming ``key``."""
    if not isinstance(value, Mapping):
        raise where.error(key, "expected a table", value)
    return value


def read_table(
    table: Mapping[str, object], where: Where, keys: Mapping[str, Key]
) -> dict[str, Any]:
    """The fields (SI) a table sets, for keys of ``keys`` (the caller checks unknown keys)."""
    return {
        keys[name].field: read_value(keys[name], value, where)
        for name, value in table.items()
        if name in keys
    }


def restate(
    error: FieldError,
    keys: Mapping[str, Key],
    wheres: Sequence[tuple[Where, Mapping[str, object]]],
) -> ScenarioError:
    """A constructor's :class:`FieldError` in the file's terms.

    Parameters
    ----------
    error : FieldError
    keys : mapping
        The keys the tables could set.
    wheres : sequence of (Where, table)
        The tables that set the values, in order: the last that holds the field's key is
        blamed (an agent's own ``[agents.guidance]`` before the scenario's ``[guidance]``).
    """
    by_field = {key.field: key for key in keys.values()}
    key = by_field.get(error.field)
    if key is None:
        where = wheres[-1][0] if wheres else Where("", "")
        return ScenarioError(where.source, where.at(error.field), error.problem, error.value)
    blamed = wheres[-1][0]
    written: object = key.to_file(error.value)
    for where, table in reversed(wheres):
        if key.name in table:
            blamed, written = where, table[key.name]
            break
    problem = error.problem
    if error.interval is not None:
        interval: Interval = error.interval.scaled(key.scale)
        problem = interval.describe(key.unit if key.unit not in ("", "1") else "")
    related = []
    for field, value in error.related.items():
        other = by_field.get(field)
        shown = value if other is None else other.to_file(value)
        text = str(shown).lower() if isinstance(shown, bool) else f"{shown:g}"
        related.append(f"{other.name if other is not None else field} = {text}")
    if related:
        problem += f" (given {', '.join(related)})"
    return blamed.error(key.name, problem, written)


def build(
    cls: Any,
    values: Mapping[str, Any],
    keys: Mapping[str, Key],
    wheres: Sequence[tuple[Where, Mapping[str, object]]],
) -> Any:
    """``cls(**values)``, its :class:`FieldError` restated in the file's terms."""
    try:
        return cls(**values)
    except FieldError as error:
        raise restate(error, keys, wheres) from None


def field_names(cls: type) -> tuple[str, ...]:
    """The names of a dataclass's fields."""
    return tuple(item.name for item in dataclasses.fields(cls))
