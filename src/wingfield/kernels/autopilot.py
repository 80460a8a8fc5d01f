"""The compiled twin of the heading-to-bank autopilot (:mod:`wingfield.models.autopilot`).

An autopilot is compiled into one record per UAV (:data:`AUTOPILOT`) by
:func:`autopilot_record`; :func:`bank_command` gives, for one UAV, the bank command of
:meth:`wingfield.models.HeadingAutopilot.command`, to rounding (tested).
"""

from __future__ import annotations

import math

import numpy as np

from wingfield.kernels.arithmetic import Record, kernel, sign, turn_error_scalar, wrap_scalar
from wingfield.models.autopilot import HeadingAutopilot

__all__ = ["AUTOPILOT", "autopilot_record", "bank_command"]

#: The compiled autopilot of one UAV (see :func:`autopilot_record`).
AUTOPILOT = np.dtype(
    [
        ("max_bank", np.float64),
        ("heading_gain", np.float64),
        ("course_dead_zone", np.float64),
        ("bank_dead_zone", np.float64),
        ("taper", np.float64),
        ("hysteresis", np.float64),
        ("filter_weight", np.float64),
        ("follows_authority", np.bool_),
    ],
    align=True,
)


def autopilot_record(autopilot: HeadingAutopilot, dt: float) -> Record:
    """The compiled autopilot for step ``dt`` [s].

    Fields: ``max_bank`` [rad], ``heading_gain`` [1/s]; the shaping of jitter suppression,
    each 0 without it: ``course_dead_zone``, ``bank_dead_zone``, ``taper`` (the taper's
    width) and ``hysteresis`` [rad]; ``filter_weight``, ``1 - exp(-dt / tau)`` of the lag
    (-1: no lag); ``follows_authority``: whether the law's authority scales the heading
    error (with jitter suppression only).
    """
    shaped = autopilot.jitter_suppression
    record = np.zeros((), dtype=AUTOPILOT)
    record["max_bank"] = autopilot.max_bank
    record["heading_gain"] = autopilot.heading_gain
    record["course_dead_zone"] = autopilot.course_dead_zone if shaped else 0.0
    record["bank_dead_zone"] = autopilot.bank_dead_zone if shaped else 0.0
    record["taper"] = autopilot.reversal_taper if shaped else 0.0
    record["hysteresis"] = autopilot.reversal_hysteresis if shaped else 0.0
    lagged = shaped and autopilot.command_filter_time > 0.0
    record["filter_weight"] = -math.expm1(-dt / autopilot.command_filter_time) if lagged else -1.0
    record["follows_authority"] = shaped
    result: Record = record[()]
    return result


@kernel(inline=True)
def bank_command(
    command: tuple[float, float],
    course: float,
    airspeed: float,
    autopilot: Record,
    previous_bank: float,
    gravity: float,
) -> float:
    """The bank command to hold over the step [rad] for one UAV.

    Parameters
    ----------
    command : (float, float)
        The law's course command [rad] and its authority.
    course, airspeed : float
        The UAV's course [rad] and airspeed [m/s].
    autopilot : record of :data:`AUTOPILOT`
    previous_bank : float
        The command held over the last step (NaN: none yet).
    gravity : float
        [m/s^2]
    """
    course_command, authority = command
    error = turn_error_scalar(course_command, course)
    magnitude = abs(error)
    effective = sign(error) * max(magnitude - autopilot.course_dead_zone, 0.0)
    if autopilot.follows_authority:
        effective = effective * authority
    max_bank = autopilot.max_bank
    bank = math.atan(airspeed * autopilot.heading_gain * effective / gravity)
    bank = min(max_bank, max(-max_bank, bank))
    dead_zone = autopilot.bank_dead_zone
    stretch = max_bank / (max_bank - dead_zone)
    bank = sign(bank) * max(abs(bank) - dead_zone, 0.0) * stretch
    taper = autopilot.taper
    if taper > 0.0:
        shifted = error
        hysteresis = autopilot.hysteresis
        if hysteresis > 0.0 and magnitude > 0.5 * math.pi:
            held = previous_bank if not math.isnan(previous_bank) else 0.0
            side = sign(held) if held != 0.0 else (1.0 if error > 0.0 else -1.0)
            shifted = wrap_scalar(error - side * hysteresis)
        factor = min(1.0, max(0.0, (math.pi - abs(shifted)) / taper))
        bank = sign(shifted) * abs(bank) * factor
    lag = autopilot.filter_weight
    if lag >= 0.0 and not math.isnan(previous_bank):
        bank = previous_bank + lag * (bank - previous_bank)
    return float(bank)
