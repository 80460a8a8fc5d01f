"""Vehicle models: how a UAV moves under a guidance law's course command.

- :mod:`~wingfield.models.protocol`: the :class:`VehicleModel` protocol, the
  :class:`FixedWingState` every model keeps, and :func:`check_vehicle_model`;
- :mod:`~wingfield.models.autopilot`: the heading-to-bank :class:`HeadingAutopilot` every
  fixed-wing model flies (bank limit, gain, the shaping that suppresses jitter);
- :mod:`~wingfield.models.fixed_wing`: the coordinated-turn model with MATLAB's roll loop
  (``"kinematic"``) and what every fixed-wing model shares (:class:`BankToTurnModel`);
- :mod:`~wingfield.models.first_order_roll`: the same turn with a first-order roll lag
  (``"first-order-roll"``);
- :mod:`~wingfield.models.registry`: the models by name (:data:`VEHICLES`).
"""

from wingfield.models.autopilot import HeadingAutopilot
from wingfield.models.first_order_roll import FirstOrderRoll
from wingfield.models.fixed_wing import (
    BankToTurnModel,
    CoordinatedTurn,
    level_flight,
    roll_transition,
    substeps,
    turn_substep,
)
from wingfield.models.protocol import FixedWingState, VehicleModel, check_vehicle_model
from wingfield.models.registry import (
    DEFAULT_VEHICLE,
    VEHICLES,
    VehicleEntry,
    build_vehicle,
    vehicle_entry,
    vehicle_values,
    vehicle_with_changes,
)

__all__ = [
    "DEFAULT_VEHICLE",
    "VEHICLES",
    "BankToTurnModel",
    "CoordinatedTurn",
    "FirstOrderRoll",
    "FixedWingState",
    "HeadingAutopilot",
    "VehicleEntry",
    "VehicleModel",
    "build_vehicle",
    "check_vehicle_model",
    "level_flight",
    "roll_transition",
    "substeps",
    "turn_substep",
    "vehicle_entry",
    "vehicle_values",
    "vehicle_with_changes",
]
