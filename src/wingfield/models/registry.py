"""The vehicle models by name, and how a model is built from flat parameter values.

Every model is registered as a :class:`VehicleEntry`: its name (the ``model`` of a
scenario file's ``[vehicle]`` table), its class, whose declared fields are the model's own
keys, and the parameter classes of its nested stages (the heading-to-bank autopilot,
whose keys a file gives in its ``[guidance]`` table). :data:`VEHICLES` is the table; a
new model is one module (its class) and one entry here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from wingfield.models.autopilot import HeadingAutopilot
from wingfield.models.first_order_roll import FirstOrderRoll
from wingfield.models.fixed_wing import CoordinatedTurn
from wingfield.models.protocol import VehicleModel

__all__ = [
    "DEFAULT_VEHICLE",
    "VEHICLES",
    "VehicleEntry",
    "build_vehicle",
    "vehicle_entry",
    "vehicle_values",
    "vehicle_with_changes",
]


@dataclass(frozen=True)
class VehicleEntry:
    """A registered vehicle model.

    Parameters
    ----------
    name : str
        The model's name.
    model : type
        Its class: a frozen dataclass built with keyword arguments.
    stages : mapping of str to type
        The model's fields that hold a nested stage -> that stage's parameter class.
    description : str
        One line for listings.
    """

    name: str
    model: type
    stages: Mapping[str, type]
    description: str

    def own_field_names(self) -> tuple[str, ...]:
        """The model's own declared parameters (not those of its stages)."""
        return tuple(
            item.name
            for item in dataclasses.fields(self.model)
            if item.name not in self.stages and item.init and item.metadata
        )

    def stage_field_names(self) -> tuple[str, ...]:
        """The parameters of its stages, in stage order."""
        names: dict[str, None] = {}
        for stage in self.stages.values():
            names.update((item.name, None) for item in dataclasses.fields(stage))
        return tuple(names)

    def field_names(self) -> tuple[str, ...]:
        """Every parameter: the model's own, then its stages'."""
        return self.own_field_names() + self.stage_field_names()


#: The models, by name. The first is the default.
VEHICLES: Mapping[str, VehicleEntry] = {
    entry.name: entry
    for entry in (
        VehicleEntry(
            "kinematic",
            CoordinatedTurn,
            {"autopilot": HeadingAutopilot},
            "coordinated turn, MATLAB's second-order roll loop",
        ),
        VehicleEntry(
            "first-order-roll",
            FirstOrderRoll,
            {"autopilot": HeadingAutopilot},
            "coordinated turn, the bank lagging its command (first order)",
        ),
    )
}
#: The model of a file or a spec that names none.
DEFAULT_VEHICLE = "kinematic"


def vehicle_entry(model: str) -> VehicleEntry:
    """The registered entry of ``model``; ``ValueError`` naming the known ones."""
    try:
        return VEHICLES[model]
    except KeyError:
        known = ", ".join(map(repr, VEHICLES))
        raise ValueError(f"model must be one of {known}, got {model!r}") from None


def build_vehicle(model: str = DEFAULT_VEHICLE, values: Mapping[str, Any] | None = None) -> Any:
    """The vehicle ``model`` with the given parameter values (the rest at their defaults).

    Parameters
    ----------
    model : str
        A registered name.
    values : mapping of str to object, optional
        Field name -> value, SI units, for the model and its stages
        (``{"max_bank": 0.5, "roll_damping": 100.0}``).

    Returns
    -------
    VehicleModel

    Examples
    --------
    >>> build_vehicle("kinematic", {"max_bank": 0.5}).max_bank
    0.5
    """
    entry = vehicle_entry(model)
    given = dict(values or {})
    unknown = sorted(set(given) - set(entry.field_names()))
    if unknown:
        raise ValueError(f"vehicle model {model!r} takes no parameter {', '.join(unknown)}")
    arguments: dict[str, Any] = {
        key: value for key, value in given.items() if key in entry.own_field_names()
    }
    for keyword, stage in entry.stages.items():
        own = {item.name for item in dataclasses.fields(stage)}
        arguments[keyword] = stage(**{key: value for key, value in given.items() if key in own})
    return entry.model(**arguments)


def vehicle_values(vehicle: VehicleModel) -> dict[str, Any]:
    """Every parameter of a registered model, field name to value (SI units)."""
    entry = vehicle_entry(vehicle.name)
    values = {name: getattr(vehicle, name) for name in entry.own_field_names()}
    for keyword in entry.stages:
        stage = getattr(vehicle, keyword)
        values.update((item.name, getattr(stage, item.name)) for item in dataclasses.fields(stage))
    return values


def vehicle_with_changes(vehicle: VehicleModel, changes: Mapping[str, Any]) -> Any:
    """The model with some parameters changed, or another model (``changes["model"]``)
    with every parameter of the old one it also has."""
    model = str(changes.get("model", vehicle.name))
    entry = vehicle_entry(model)
    kept = {
        key: value for key, value in vehicle_values(vehicle).items() if key in entry.field_names()
    }
    kept.update((key, value) for key, value in changes.items() if key != "model")
    return build_vehicle(model, kept)
