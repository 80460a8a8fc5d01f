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

from wingfield.geometry import GRAVITY, FloatArray
from wingfield.models.autopilot import HeadingAutopilot
from wingfield.models.fixed_wing import BankToTurnModel, RollResponse
from wingfield.validation import quantity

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

    @property
    def name(self) -> str:
        """``"first-order-roll"``."""
        return "first-order-roll"

    def roll_response(self, substep: float) -> RollResponse:
        """The first-order lag over one sub-step, exactly; the roll rate is the bank's
        derivative at the sub-step's end."""
        decay = math.exp(-substep / self.roll_time_constant)
        tau = self.roll_time_constant

        def advance(
            bank: FloatArray, roll_rate: FloatArray, command: FloatArray
        ) -> tuple[FloatArray, FloatArray]:
            new_bank = command + (bank - command) * decay
            return new_bank, (command - new_bank) / tau

        return advance
