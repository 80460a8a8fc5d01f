"""Vehicle models: how a UAV moves under a bank command."""

from wingfield.models.fixed_wing import (
    FixedWingParams,
    FixedWingState,
    coordinated_turn_step,
    initial_state,
    minimum_turn_radius,
    roll_transition_matrix,
)

__all__ = [
    "FixedWingParams",
    "FixedWingState",
    "coordinated_turn_step",
    "initial_state",
    "minimum_turn_radius",
    "roll_transition_matrix",
]
