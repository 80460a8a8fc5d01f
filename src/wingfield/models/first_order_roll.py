"""The coordinated-turn model with a first-order roll response: a slower airframe.

The same constant-airspeed kinematics as :mod:`wingfield.models.fixed_wing`, but the bank
follows its command as a first-order lag of time constant ``tau``:

.. code-block:: text

    x'   = V cos(psi)
    y'   = V sin(psi)
    psi' = (g / V) tan(phi)
    phi' = (phi_c - phi) / tau

MATLAB's roll loop of the kinematic model settles in about 17 ms; small fixed-wing
airframes take a few tenths of a second to roll into a turn. This model, with ``tau =
0.5 s`` by default, shows how much of the avoidance depends on rolling in at once.

The bank is integrated exactly for the command held over each sub-step
(``phi_c + (phi - phi_c) exp(-h / tau)``; the roll rate is its derivative at the end of
the sub-step), and the course and position with :func:`~wingfield.models.fixed_wing.turn_substep`,
as in the kinematic model. The bank command comes from the same heading-to-bank autopilot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import GRAVITY, wrap_angle
from wingfield.models.autopilot import HeadingAutopilot
from wingfield.models.fixed_wing import BankToTurnModel, check_gravity, substeps, turn_substep
from wingfield.models.protocol import FixedWingState
from wingfield.validation import check_fields, quantity

__all__ = ["FirstOrderRoll"]


@dataclass(frozen=True, kw_only=True)
class FirstOrderRoll(BankToTurnModel):
    """The coordinated-turn model whose bank lags its command by ``roll_time_constant``.

    Parameters
    ----------
    roll_time_constant : float
        ``tau`` of the roll response [s].
    max_substep : float
        Longest integration sub-step [s].
    autopilot : HeadingAutopilot
        The heading-to-bank stage.
    gravity : float
        [m/s^2]
    """

    roll_time_constant: float = quantity(0.5, unit="s", low=0.0, low_open=True)
    max_substep: float = quantity(0.01, unit="s", low=0.0, low_open=True)
    autopilot: HeadingAutopilot = field(default_factory=HeadingAutopilot)
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        check_fields(self)
        check_gravity(self.gravity)

    @property
    def name(self) -> str:
        """``"first-order-roll"``."""
        return "first-order-roll"

    def integrate(
        self, state: FixedWingState, bank_command: ArrayLike, dt: float
    ) -> FixedWingState:
        """Advance the UAVs by ``dt`` [s] with ``bank_command`` [rad] held (zero-order hold).

        Returns a new state (the input is not modified) whose ``bank_command`` is the one
        held.
        """
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite, got {dt!r}")
        count, substep = substeps(dt, self.max_substep)
        decay = math.exp(-substep / self.roll_time_constant)
        command = np.asarray(bank_command, dtype=np.float64)
        turn_rate_scale = self.gravity / state.airspeed
        position = state.position.copy()
        course = state.course
        bank = state.bank
        tan_bank = np.tan(bank)
        for _ in range(count):
            bank = command + (bank - command) * decay
            new_tan_bank = np.tan(bank)
            course = turn_substep(
                position,
                course,
                state.airspeed,
                (tan_bank, new_tan_bank),
                turn_rate_scale,
                substep,
            )
            tan_bank = new_tan_bank
        roll_rate = (command - bank) / self.roll_time_constant
        held = np.broadcast_to(command, np.shape(bank)).copy()
        return FixedWingState(position, wrap_angle(course), bank, roll_rate, state.airspeed, held)
