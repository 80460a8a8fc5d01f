"""The law of one UAV among bodies, compiled for onboard use (a guidance call in microseconds).

:func:`onboard_command` is one guidance call of the two-phase step for a single UAV: its
net force from every body it is given (the compiled law of
:mod:`~wingfield.kernels.law`), the course command, its authority and the heading-to-bank
autopilot (:mod:`~wingfield.kernels.autopilot`), without threads and without a world.
It takes the UAV's compiled law and autopilot as one record (:func:`onboard_records`,
built once), and its memory in and out, so that a companion computer can call it at its
own rate.

Every argument is a plain tuple of floats or an array, so that numba's dispatcher types
the call from its fast path: a call costs about as much as the arithmetic of a few
dozen bodies, not the several microseconds that named tuples and bare records take.
"""

from __future__ import annotations

import math

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.guidance.protocol import GuidanceLaw
from wingfield.kernels.arithmetic import RecordArray, kernel
from wingfield.kernels.autopilot import AUTOPILOT, autopilot_record, bank_command
from wingfield.kernels.law import (
    LAW,
    Motion,
    attraction_force,
    guidance_command,
    law_record,
    obstacle_repulsion,
    pair_parameters,
)
from wingfield.models.autopilot import HeadingAutopilot

__all__ = ["NO_MEMORY", "ONBOARD", "onboard_command", "onboard_records"]

#: The compiled law and autopilot of one UAV (see :func:`onboard_records`).
ONBOARD = np.dtype([("law", LAW), ("autopilot", AUTOPILOT)], align=True)

#: A UAV's memory before its first call: ``(bank_command, force_east, force_north)``, no
#: command held and no low-passed force direction yet.
NO_MEMORY = (math.nan, math.nan, math.nan)


def onboard_records(law: GuidanceLaw, autopilot: HeadingAutopilot, dt: float) -> RecordArray:
    """The compiled law and autopilot of one UAV called every ``dt`` [s]: an array of one
    :data:`ONBOARD` record, for :func:`onboard_command`."""
    records = np.zeros(1, dtype=ONBOARD)
    records[0]["law"] = law_record(law, dt)
    records[0]["autopilot"] = autopilot_record(autopilot, dt)
    return records


@kernel()
def onboard_command(
    own: tuple[float, float, float, float],
    goal: tuple[float, float],
    body_position: FloatArray,
    body_velocity: FloatArray,
    body_radius: FloatArray,
    records: RecordArray,
    memory: tuple[float, float, float],
    gravity: float,
) -> tuple[float, float, float]:
    """One guidance call for one UAV: the bank command to hold and the new memory.

    Parameters
    ----------
    own : (float, float, float, float)
        The UAV's position east, north [m], course [rad] and airspeed [m/s].
    goal : (float, float)
        [m]
    body_position, body_velocity : ndarray, shape (M, 2)
        The bodies around it [m], [m/s]; every one counts.
    body_radius : ndarray, shape (M,)
        Their protected radii [m].
    records : ndarray of :data:`ONBOARD`, shape (1,)
        Its compiled law and autopilot (:func:`onboard_records`).
    memory : (float, float, float)
        ``(bank_command, force_east, force_north)`` from the last call (the bank command
        held [rad] and the low-passed unit vector along the net force), or
        :data:`NO_MEMORY`.
    gravity : float
        [m/s^2]

    Returns
    -------
    (float, float, float)
        The new memory: the bank command [rad] to send now, first, and the force
        direction; pass it whole to the next call.

    Raises
    ------
    ValueError
        When the own state, the goal or a body holds NaN or infinity (the memory may
        hold NaN: :data:`NO_MEMORY`).
    """
    law = records[0].law
    autopilot = records[0].autopilot
    x, y, course, airspeed = own
    if not (
        math.isfinite(x)
        and math.isfinite(y)
        and math.isfinite(course)
        and math.isfinite(airspeed)
        and math.isfinite(goal[0])
        and math.isfinite(goal[1])
    ):
        raise ValueError("onboard_command: the own state and the goal must be finite")
    for body in range(body_radius.shape[0]):
        if not (
            math.isfinite(body_position[body, 0])
            and math.isfinite(body_position[body, 1])
            and math.isfinite(body_velocity[body, 0])
            and math.isfinite(body_velocity[body, 1])
            and math.isfinite(body_radius[body])
        ):
            raise ValueError(
                "onboard_command: every body's position, velocity and radius must be finite"
            )
    motion = Motion(x, y, airspeed * math.cos(course), airspeed * math.sin(course))
    pull_x, pull_y = attraction_force(motion, goal[0], goal[1], law)
    force_x = pull_x
    force_y = pull_y
    count = body_radius.shape[0]
    if law.repel and count > 0:
        push_x, push_y = obstacle_repulsion(
            motion, 0, count, body_position, body_velocity, body_radius,
            np.full(count, np.inf), pair_parameters(law),
        )  # fmt: skip
        force_x = pull_x + push_x
        force_y = pull_y + push_y
    held, east_before, north_before = memory
    course_command, authority, east, north = guidance_command(
        (force_x, force_y), (pull_x, pull_y), motion, law, (east_before, north_before)
    )
    bank = bank_command((course_command, authority), course, airspeed, autopilot, held, gravity)
    return float(bank), east, north
