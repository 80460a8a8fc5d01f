"""The guidance laws by name, and how a law is built from flat parameter values.

Every law is registered as a :class:`LawEntry`: its name (the ``method`` of a scenario
file), the parameter classes of its stages (whose declared fields are the law's keys in
files, :mod:`wingfield.validation`), and the function that builds the law from instances
of them. :data:`LAWS` is the table; a new law is one module (its stage classes and the
law) and one entry here.

Laws are built from *flat* values, field name to value in SI units, as a file or a
variant gives them: :func:`build_law` hands each stage class the values of its own
fields (a name shared by two stages, such as ``jitter_suppression``, reaches both), and
:func:`law_values` is the inverse.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from wingfield.guidance.attraction import Attraction
from wingfield.guidance.confidence import TurnConfidence
from wingfield.guidance.potential_field import PotentialFieldLaw
from wingfield.guidance.protocol import GuidanceLaw
from wingfield.guidance.repulsion import CauchyRepulsion, KhatibRepulsion, NoRepulsion
from wingfield.guidance.velocity_obstacle import VelocityObstacle, VelocityObstacleLaw

__all__ = [
    "DEFAULT_METHOD",
    "LAWS",
    "METHODS",
    "LawEntry",
    "build_law",
    "law_entry",
    "law_values",
    "with_changes",
]


@dataclass(frozen=True)
class LawEntry:
    """A registered guidance law.

    Parameters
    ----------
    name : str
        The law's name (a scenario file's ``method``).
    stages : mapping of str to type
        Keyword of the builder -> the frozen parameter class of that stage.
    build : callable
        ``build(**stages) -> GuidanceLaw``, called with one instance of each class.
    description : str
        One line for listings.
    """

    name: str
    stages: Mapping[str, type]
    build: Callable[..., GuidanceLaw]
    description: str

    def field_names(self) -> tuple[str, ...]:
        """Every parameter of the law, in stage order, each once."""
        names: dict[str, None] = {}
        for stage in self.stages.values():
            names.update((item.name, None) for item in dataclasses.fields(stage))
        return tuple(names)


def _potential_field(name: str, repulsion: type, description: str) -> LawEntry:
    def build(**stages: Any) -> GuidanceLaw:
        repulse = stages.pop("repulsion", NoRepulsion())
        return PotentialFieldLaw(method=name, repulsion=repulse, **stages)

    stages: dict[str, type] = {"attraction": Attraction}
    if repulsion is not NoRepulsion:
        stages["repulsion"] = repulsion
    stages["confidence"] = TurnConfidence
    return LawEntry(name, stages, build, description)


#: The laws, by name. The first is the default.
LAWS: Mapping[str, LawEntry] = {
    entry.name: entry
    for entry in (
        _potential_field(
            "cauchy", CauchyRepulsion, "the paper's velocity-adaptive elliptical field"
        ),
        _potential_field("khatib", KhatibRepulsion, "Khatib's classic potential field"),
        _potential_field("none", NoRepulsion, "no avoidance: straight to the goal"),
        LawEntry(
            "velocity-obstacle",
            {"avoidance": VelocityObstacle},
            VelocityObstacleLaw.build,
            "sampled velocity obstacle: the course of least cost at constant airspeed",
        ),
    )
}
#: The registered names.
METHODS: tuple[str, ...] = tuple(LAWS)
#: The law of a file or a spec that names none.
DEFAULT_METHOD = "cauchy"


def law_entry(method: str) -> LawEntry:
    """The registered entry of ``method``; ``ValueError`` naming the known ones."""
    try:
        return LAWS[method]
    except KeyError:
        known = ", ".join(map(repr, METHODS))
        raise ValueError(f"method must be one of {known}, got {method!r}") from None


def build_law(method: str = DEFAULT_METHOD, values: Mapping[str, Any] | None = None) -> Any:
    """The law ``method`` with the given parameter values (the rest at their defaults).

    Parameters
    ----------
    method : str
        A registered name.
    values : mapping of str to object, optional
        Field name -> value, SI units (``{"max_attraction": 2.0}``).

    Returns
    -------
    GuidanceLaw

    Raises
    ------
    ValueError
        For an unknown method, a value no stage of the law takes, or a value a stage
        rejects (:class:`wingfield.validation.FieldError`).

    Examples
    --------
    >>> build_law("cauchy", {"form": "paper"}).repulsion.form
    'paper'
    """
    entry = law_entry(method)
    given = dict(values or {})
    unknown = sorted(set(given) - set(entry.field_names()))
    if unknown:
        raise ValueError(f"method {method!r} takes no parameter {', '.join(unknown)}")
    stages = {}
    for keyword, stage in entry.stages.items():
        own = {item.name for item in dataclasses.fields(stage)}
        stages[keyword] = stage(**{key: value for key, value in given.items() if key in own})
    return entry.build(**stages)


def law_values(law: GuidanceLaw) -> dict[str, Any]:
    """Every parameter of a registered law, field name to value (SI units)."""
    entry = law_entry(law.name)
    values: dict[str, Any] = {}
    for item in dataclasses.fields(law):  # type: ignore[arg-type]
        stage = getattr(law, item.name)
        if dataclasses.is_dataclass(stage) and not isinstance(stage, type):
            values.update(
                (field.name, getattr(stage, field.name)) for field in dataclasses.fields(stage)
            )
    return {key: value for key, value in values.items() if key in entry.field_names()}


def with_changes(law: GuidanceLaw, changes: Mapping[str, Any]) -> Any:
    """The law with some parameters changed, or another law with the same parameters.

    ``changes`` may hold ``"method"``: the new law keeps every parameter of the old one
    it also has. Other keys must be parameters of the (new) law.

    Examples
    --------
    >>> khatib = with_changes(build_law("cauchy", {"k_att": 0.01}), {"method": "khatib"})
    >>> khatib.name, khatib.attraction.k_att
    ('khatib', 0.01)
    """
    method = str(changes.get("method", law.name))
    entry = law_entry(method)
    kept = {key: value for key, value in law_values(law).items() if key in entry.field_names()}
    kept.update((key, value) for key, value in changes.items() if key != "method")
    return build_law(method, kept)
