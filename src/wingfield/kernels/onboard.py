"""The law of one UAV among bodies, compiled for onboard use (a guidance call in microseconds).

:func:`onboard_command` is one guidance call of the two-phase step for a single UAV: its
net force from every body it is given (the compiled law of
:mod:`~wingfield.kernels.law`), the course command, its authority and the heading-to-bank
autopilot (:mod:`~wingfield.kernels.autopilot`), without threads and without a world.
It takes the compiled records (:func:`~wingfield.kernels.law.law_record`,
:func:`~wingfield.kernels.autopilot.autopilot_record`) once, and the UAV's memory in and
out, so that a companion computer can call it at its own rate.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.kernels.arithmetic import Record, kernel
from wingfield.kernels.autopilot import bank_command
from wingfield.kernels.law import (
    Motion,
    Obstacles,
    attraction_force,
    guidance_command,
    obstacle_repulsion,
    pair_parameters,
)

__all__ = ["OnboardMemory", "onboard_command"]


class OnboardMemory(NamedTuple):
    """What one UAV's guidance remembers: the last bank command held [rad] and the
    low-passed unit vector along its net force (NaN before the first call)."""

    bank_command: float = math.nan
    force_east: float = math.nan
    force_north: float = math.nan


@kernel()
def onboard_command(
    own: tuple[float, float, float, float],
    goal: tuple[float, float],
    bodies: Obstacles,
    records: tuple[Record, Record],
    memory: OnboardMemory,
    gravity: float,
) -> OnboardMemory:
    """One guidance call for one UAV: the bank command to hold and the new memory.

    Parameters
    ----------
    own : (float, float, float, float)
        The UAV's position east, north [m], course [rad] and airspeed [m/s].
    goal : (float, float)
        [m]
    bodies : Obstacles
        The bodies around it (``cutoff_squared`` inf: all count).
    records : (record, record)
        Its compiled law and autopilot.
    memory : OnboardMemory
        From the last call (the default: none yet).
    gravity : float
        [m/s^2]

    Returns
    -------
    OnboardMemory
        Holding the new bank command [rad], to send now and to pass to the next call.
    """
    law, autopilot = records
    x, y, course, airspeed = own
    motion = Motion(x, y, airspeed * math.cos(course), airspeed * math.sin(course))
    pull_x, pull_y = attraction_force(motion, goal[0], goal[1], law)
    force_x = pull_x
    force_y = pull_y
    if law.repel:
        push_x, push_y = obstacle_repulsion(
            motion, 0, bodies.radius.shape[0], bodies.position, bodies.velocity,
            bodies.radius, bodies.cutoff_squared, pair_parameters(law),
        )  # fmt: skip
        force_x = pull_x + push_x
        force_y = pull_y + push_y
    course_command, authority, east, north = guidance_command(
        (force_x, force_y), (pull_x, pull_y), motion, law, (memory.force_east, memory.force_north)
    )
    bank = bank_command(
        (course_command, authority), course, airspeed, autopilot, memory.bank_command, gravity
    )
    return OnboardMemory(bank, east, north)


def bodies_of(position: FloatArray, velocity: FloatArray, radius: FloatArray) -> Obstacles:
    """Bodies for :func:`onboard_command` from positions ``(M, 2)`` [m], velocities
    ``(M, 2)`` [m/s] and protected radii ``(M,)`` [m]."""
    count = np.shape(radius)[0]
    return Obstacles(
        np.ascontiguousarray(position, dtype=np.float64),
        np.ascontiguousarray(velocity, dtype=np.float64),
        np.ascontiguousarray(radius, dtype=np.float64),
        np.full(count, np.inf),
    )
