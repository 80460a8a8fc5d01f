"""Declared constraints of parameter fields, checked at construction.

Every frozen parameter class of the package declares, on each of its fields, what the
field holds: a quantity in an SI unit within an interval, one of a few names, a flag, a
2-vector, a ``[lo, hi]`` range, a list of levels, a count or a name. Its
``__post_init__`` calls :func:`check_fields`, which checks each value against its
declaration and raises :class:`FieldError` naming the field, the bad value and the
constraint. The file layer (:mod:`wingfield.io.schema`) reads the same declarations to
name the file's keys (``max_bank`` in radians is ``max_bank_deg`` in a file), convert
their units and say what is wrong in the file's own units, so a constraint is written
once, here, beside its field.

Examples
--------
>>> from dataclasses import dataclass
>>> @dataclass(frozen=True, kw_only=True)
... class Turn:
...     max_bank: float = quantity(0.61, unit="rad", low=0.0, high=1.5707963267948966,
...                                low_open=True, high_open=True)
...     def __post_init__(self) -> None:
...         check_fields(self)
>>> Turn(max_bank=2.0)
Traceback (most recent call last):
...
wingfield.validation.FieldError: max_bank must lie in (0, 1.5708) rad, got 2.0
"""

from __future__ import annotations

import dataclasses
import math
import unicodedata
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Choice",
    "Count",
    "FieldError",
    "Flag",
    "Interval",
    "Levels",
    "Quantity",
    "Range",
    "Spec",
    "Text",
    "Vector",
    "check_fields",
    "choice",
    "count",
    "declared_fields",
    "flag",
    "hidden_character",
    "levels",
    "quantity",
    "span",
    "text",
    "vector",
]

_KEY = "wingfield"


@dataclass(frozen=True)
class Interval:
    """A set of admissible numbers ``low .. high``, each end open or closed.

    Examples
    --------
    >>> Interval(0.0, 1.0, low_open=True).describe()
    'must lie in (0, 1]'
    >>> Interval(0.0, low_open=True).describe()
    'must be positive'
    """

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the interval (never for NaN)."""
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def scaled(self, factor: float) -> Interval:
        """The interval in another unit: both ends times ``factor`` (positive)."""
        return Interval(self.low * factor, self.high * factor, self.low_open, self.high_open)

    def describe(self, unit: str = "") -> str:
        """What a value must satisfy, in words: ``must be positive``, ``must lie in
        (0, 90) deg``."""
        if self.high == math.inf and self.low == 0.0:
            return "must be positive" if self.low_open else "must not be negative"
        if self.high == math.inf and self.low == -math.inf:
            return "must be finite"
        if self.high == math.inf:
            words = f"must {'exceed' if self.low_open else 'be at least'} {self.low:.6g}"
        elif self.low == -math.inf:
            words = f"must {'be below' if self.high_open else 'not exceed'} {self.high:.6g}"
        else:
            opening = "(" if self.low_open else "["
            closing = ")" if self.high_open else "]"
            words = f"must lie in {opening}{self.low:.6g}, {self.high:.6g}{closing}"
        return f"{words} {unit}" if unit else words


class FieldError(ValueError):
    """A field that does not satisfy its declaration.

    Parameters
    ----------
    field : str
        The field's name (in SI units: ``max_bank``, not ``max_bank_deg``).
    value : object
        The rejected value.
    problem : str
        What is wrong, in SI units, starting with a verb (``must be positive``).
    interval : Interval, optional
        The admissible interval, when the problem is a number out of it (the file layer
        restates it in the file's units).
    unit : str
        The field's SI unit (``"rad"``, ``"m"``, ``""``).
    related : mapping of str to object
        Other fields the admissible interval depends on, with their values (``max_bank``
        bounds ``bank_dead_zone``).

    Examples
    --------
    >>> str(FieldError("airspeed", -3.0, "must be positive"))
    'airspeed must be positive, got -3.0'
    >>> str(FieldError("bank_dead_zone", 0.7, "must lie in [0, 0.61) rad",
    ...                related={"max_bank": 0.61}))
    'bank_dead_zone must lie in [0, 0.61) rad (given max_bank = 0.61), got 0.7'
    """

    def __init__(
        self,
        field: str,
        value: object,
        problem: str,
        *,
        interval: Interval | None = None,
        unit: str = "",
        related: Mapping[str, Any] | None = None,
    ) -> None:
        super().__init__(field, value, problem)
        self.field = field
        self.value = value
        self.problem = problem
        self.interval = interval
        self.unit = unit
        self.related = dict(related or {})

    def __str__(self) -> str:
        pairs = ", ".join(f"{name} = {value!r}" for name, value in self.related.items())
        given = f" (given {pairs})" if pairs else ""
        return f"{self.field} {self.problem}{given}, got {self.value!r}"


class Spec:
    """What one field holds; :meth:`check` raises :class:`FieldError` if it does not."""

    def check(self, field: str, value: Any) -> None:  # pragma: no cover - overridden
        """Check ``value`` of ``field``."""
        raise NotImplementedError


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


@dataclass(frozen=True)
class Quantity(Spec):
    """A finite number in ``unit`` (SI, or ``""`` for none) within ``interval``.

    ``file_name`` is the stem of the file key where it is not the field's name (the
    course of an agent is written ``heading_deg``).
    """

    unit: str = ""
    interval: Interval = Interval()
    file_name: str | None = None
    optional: bool = False

    def check(self, field: str, value: Any) -> None:
        """Finite, within the interval (or ``None`` where ``optional``)."""
        if value is None and self.optional:
            return
        if not _is_number(value):
            raise FieldError(field, value, "must be a number", unit=self.unit)
        if not math.isfinite(value):
            raise FieldError(field, value, "must be finite", unit=self.unit)
        if not self.interval.contains(float(value)):
            raise FieldError(
                field,
                value,
                self.interval.describe(self.unit),
                interval=self.interval,
                unit=self.unit,
            )


@dataclass(frozen=True)
class Choice(Spec):
    """One of ``options``."""

    options: tuple[str, ...]

    def check(self, field: str, value: Any) -> None:
        """One of the options."""
        if value not in self.options:
            listed = ", ".join(map(repr, self.options))
            raise FieldError(field, value, f"must be one of {listed}")


@dataclass(frozen=True)
class Flag(Spec):
    """``True`` or ``False``."""

    def check(self, field: str, value: Any) -> None:
        """A bool."""
        if not isinstance(value, bool):
            raise FieldError(field, value, "must be true or false")


#: Unicode categories a name may not hold: controls (NUL, escape, line breaks), format
#: characters (the right-to-left override and other invisible direction marks),
#: surrogates, private-use and unassigned code points.
_HIDDEN_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Co", "Cn"})


def hidden_character(value: str, *, allowed: str = "") -> str | None:
    r"""The first character of ``value`` that prints as nothing or rearranges the text
    around it (``"U+202E at 3"``), or ``None``; characters of ``allowed`` pass.

    Examples
    --------
    >>> hidden_character("uav\u202e1")
    'U+202E at 3'
    >>> hidden_character("line one\nline two", allowed="\n\t") is None
    True
    """
    for index, character in enumerate(value):
        if character in allowed:
            continue
        if unicodedata.category(character) in _HIDDEN_CATEGORIES:
            return f"U+{ord(character):04X} at {index}"
    return None


@dataclass(frozen=True)
class Text(Spec):
    """A string, not empty (nor only white space) when ``required``, with no control or
    invisible formatting character (tabs and line breaks only where ``multiline``)."""

    required: bool = True
    multiline: bool = False

    def check(self, field: str, value: Any) -> None:
        """A string, not blank if required, holding only printable characters."""
        if not isinstance(value, str):
            raise FieldError(field, value, "must be a string")
        if self.required and not value.strip():
            raise FieldError(field, value, "must not be empty")
        hidden = hidden_character(value, allowed="\n\t" if self.multiline else "")
        if hidden is not None:
            raise FieldError(
                field, value, f"must not hold control or formatting characters ({hidden})"
            )


@dataclass(frozen=True)
class Vector(Spec):
    """Two finite numbers ``(x, y)`` in ``unit``, each of magnitude at most ``limit``."""

    unit: str = "m"
    limit: float = math.inf

    def check(self, field: str, value: Any) -> None:
        """A pair of finite numbers within the limit."""
        if not isinstance(value, tuple | list) or len(value) != 2:
            raise FieldError(field, value, "must have 2 components (x, y)")
        for component in value:
            if not _is_number(component) or not math.isfinite(component):
                raise FieldError(field, value, "must have 2 finite components")
        if any(abs(component) > self.limit for component in value):
            raise FieldError(
                field, value, f"must have components within +-{self.limit:g} {self.unit}"
            )


@dataclass(frozen=True)
class Range(Spec):
    """A pair ``(lo, hi)``, ``lo <= hi``, both within ``interval`` in ``unit``."""

    unit: str = ""
    interval: Interval = Interval()

    def check(self, field: str, value: Any) -> None:
        """A sorted pair of admissible numbers."""
        if not isinstance(value, tuple) or len(value) != 2:
            raise FieldError(field, value, "must be a [lo, hi] pair")
        for bound in value:
            Quantity(self.unit, self.interval).check(field, bound)
        if value[0] > value[1]:
            raise FieldError(field, value, "must have lo <= hi")


@dataclass(frozen=True)
class Levels(Spec):
    """A non-empty tuple of distinct admissible numbers (one drawn per run)."""

    unit: str = ""
    interval: Interval = Interval()

    def check(self, field: str, value: Any) -> None:
        """Distinct admissible levels, at least one."""
        if not isinstance(value, tuple) or not value:
            raise FieldError(field, value, "needs at least one level")
        for level in value:
            Quantity(self.unit, self.interval).check(field, level)
        if len(set(value)) != len(value):
            raise FieldError(field, value, "must not repeat a level")


@dataclass(frozen=True)
class Count(Spec):
    """A whole number (not a bool) of at least ``low`` and at most ``high``."""

    low: int = 1
    high: int | None = None

    def describe(self) -> str:
        """What a value must be, in words."""
        if self.high is not None:
            return f"must be an integer from {self.low} to {self.high}"
        if self.low == 1:
            return "must be a positive integer"
        if self.low == 0:
            return "must be a non-negative integer"
        return f"must be an integer of at least {self.low}"

    def check(self, field: str, value: Any) -> None:
        """An int within bounds."""
        if isinstance(value, bool) or not isinstance(value, int):
            raise FieldError(field, value, self.describe())
        if value < self.low or (self.high is not None and value > self.high):
            raise FieldError(field, value, self.describe())


def _declared(default: Any, spec: Spec, factory: Any = None) -> Any:
    metadata = {_KEY: spec}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=metadata)
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def quantity(
    default: Any = dataclasses.MISSING,
    *,
    unit: str = "",
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
    file_name: str | None = None,
    optional: bool = False,
) -> Any:
    """A dataclass field holding a :class:`Quantity` (``default`` omitted: required;
    ``optional``: ``None`` is allowed too)."""
    interval = Interval(low, high, low_open, high_open)
    return _declared(default, Quantity(unit, interval, file_name, optional))


def choice(default: Any, options: Sequence[str]) -> Any:
    """A dataclass field holding one of ``options``."""
    return _declared(default, Choice(tuple(options)))


def flag(default: bool) -> Any:
    """A dataclass field holding a bool."""
    return _declared(default, Flag())


def text(
    default: Any = dataclasses.MISSING, *, required: bool = True, multiline: bool = False
) -> Any:
    """A dataclass field holding a string (not blank when ``required``; tabs and line
    breaks only when ``multiline``)."""
    return _declared(default, Text(required, multiline))


def vector(default: Any = dataclasses.MISSING, *, unit: str = "m", limit: float = math.inf) -> Any:
    """A dataclass field holding a 2-vector ``(x, y)``, components within ``limit``."""
    return _declared(default, Vector(unit, limit))


def span(
    default: Any,
    *,
    unit: str = "",
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
) -> Any:
    """A dataclass field holding a ``(lo, hi)`` :class:`Range`."""
    return _declared(default, Range(unit, Interval(low, high, low_open, high_open)))


def levels(
    default: Any,
    *,
    unit: str = "",
    low: float = -math.inf,
    high: float = math.inf,
    high_open: bool = False,
) -> Any:
    """A dataclass field holding :class:`Levels`."""
    return _declared(default, Levels(unit, Interval(low, high, False, high_open)))


def count(default: Any = dataclasses.MISSING, *, low: int = 1, high: int | None = None) -> Any:
    """A dataclass field holding a :class:`Count`."""
    return _declared(default, Count(low, high))


def declared_fields(cls_or_instance: Any) -> Iterator[tuple[dataclasses.Field[Any], Spec]]:
    """The fields of a dataclass that carry a declaration, with it, in field order."""
    for item in dataclasses.fields(cls_or_instance):
        spec = item.metadata.get(_KEY)
        if isinstance(spec, Spec):
            yield item, spec


def check_fields(instance: Any) -> None:
    """Check every declared field of a dataclass instance; raise :class:`FieldError`."""
    for item, spec in declared_fields(instance):
        spec.check(item.name, getattr(instance, item.name))
