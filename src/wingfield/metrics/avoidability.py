"""Avoidability: whether some feasible manoeuvre keeps a UAV clear of straight-line traffic.

An encounter is the own UAV (start, course, airspeed, vehicle model with its bank limit
and roll dynamics, goal) and intruders flying straight at constant velocity. The search
flies the own UAV, on its own vehicle model, through every member of one family of
manoeuvres:

    fly straight until t0; then hold a turn at the bank limit to the left or the right
    (or stay level) for a duration; then head for the goal,

with ``t0`` every 2 s from the moment the first intruder comes within the sensing range
(on the straight-line prediction; the start if it already is) to its straight-line
closest approach, and the durations those of heading changes of 30, 60, 90, 135 and 180
degrees at the bank limit (:class:`EscapeFamily`). A manoeuvre is safe when the own
UAV's separation from every intruder (the closest approach within each step, both moving
linearly between samples, as in :mod:`wingfield.metrics.scenario`) stays at or above the
intruder's protected radius until the own UAV arrives or the horizon ends.

Every manoeuvre flown is a trajectory of the vehicle model, so a safe one found shows
that the encounter is avoidable: the search is a sound lower bound on avoidability. The
manoeuvres are flown with a step of their own (:attr:`EscapeFamily.step`, 0.25 s), and
between samples the own UAV's path is taken as linear; the true path, curving at up to
``V^2 / R`` (``R`` the turn radius at the bank limit), lies within ``V^2 step^2 / (8 R)`` of
that line (5 cm at 15 m/s and 35 degrees), which is taken off every separation measured,
so that the bound stays sound. An
encounter it finds no escape for may still be avoidable by a manoeuvre outside the
family (a later reversal, a turn at less than the bank limit), so "unavoidable" means
"no escape in this family".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray, as_vectors, closest_approach
from wingfield.guidance.protocol import GuidanceCommand
from wingfield.metrics.well_clear import alerting_figures
from wingfield.models.protocol import VehicleModel

__all__ = [
    "DEFAULT_SENSING_RANGE",
    "Escape",
    "EscapeFamily",
    "detection_time",
    "search_escape",
]

#: The range at which the own UAV first knows of an intruder [m].
DEFAULT_SENSING_RANGE = 2000.0


@dataclass(frozen=True)
class EscapeFamily:
    """The grid of the manoeuvre family searched.

    Parameters
    ----------
    start_spacing : float
        Spacing of the turn's start ``t0`` [s], positive.
    heading_changes : tuple of float
        Heading changes of the turn at the bank limit [rad], each positive; each gives a
        duration ``change / (g tan(max_bank) / V)``.
    step : float
        The step the manoeuvres are flown with [s] (the autopilot's command is held
        over it; the vehicle model integrates within it as it always does).
    """

    start_spacing: float = 2.0
    heading_changes: tuple[float, ...] = tuple(
        math.radians(angle) for angle in (30, 60, 90, 135, 180)
    )
    step: float = 0.25

    def __post_init__(self) -> None:
        if not (math.isfinite(self.step) and self.step > 0.0):
            raise ValueError(f"step must be positive [s], got {self.step!r}")
        if not (math.isfinite(self.start_spacing) and self.start_spacing > 0.0):
            raise ValueError(f"start_spacing must be positive [s], got {self.start_spacing!r}")
        if not self.heading_changes or not all(
            math.isfinite(change) and change > 0.0 for change in self.heading_changes
        ):
            raise ValueError(
                f"heading_changes must be positive angles [rad], got {self.heading_changes!r}"
            )


@dataclass(frozen=True)
class Escape:
    """The outcome of :func:`search_escape`.

    Attributes
    ----------
    avoidable : bool
        Whether a manoeuvre of the family kept every separation at or above its radius.
    min_separation : float
        The best manoeuvre's smallest separation [m] (the largest over the family), less
        the margin of the linear path between samples: a lower bound.
    min_separation_ratio : float
        The same in protected radii (the smallest distance-over-radius over intruders).
    start_time : float
        When the best manoeuvre's turn starts [s].
    direction : int
        +1 a left turn, -1 a right turn, 0 level.
    duration : float
        How long the turn is held [s] (0 level).
    candidates : int
        Manoeuvres flown.
    """

    avoidable: bool
    min_separation: float
    min_separation_ratio: float
    start_time: float
    direction: int
    duration: float
    candidates: int


def detection_time(
    own_position: ArrayLike,
    own_velocity: ArrayLike,
    intruder_position: ArrayLike,
    intruder_velocity: ArrayLike,
    sensing_range: float,
) -> float:
    """The first time [s] at or after 0 at which any intruder is within ``sensing_range``
    of the own UAV, both flying straight (``inf``: never).

    Parameters
    ----------
    own_position, own_velocity : array_like, shape (2,)
        [m], [m/s]
    intruder_position, intruder_velocity : array_like, shape (M, 2)
        [m], [m/s]
    sensing_range : float
        [m]

    Examples
    --------
    >>> detection_time([0.0, 0.0], [15.0, 0.0], [[3000.0, 0.0]], [[-15.0, 0.0]], 2000.0)
    33.333333333333336
    """
    relative = as_vectors(intruder_position, "intruder_position") - as_vectors(
        own_position, "own_position"
    )
    motion = as_vectors(intruder_velocity, "intruder_velocity") - as_vectors(
        own_velocity, "own_velocity"
    )
    # |r + v t| = R: a t^2 + 2 b t + c = 0 with a = v.v, b = r.v, c = r.r - R^2
    a = np.sum(motion * motion, axis=-1)
    b = np.sum(relative * motion, axis=-1)
    c = np.sum(relative * relative, axis=-1) - sensing_range**2
    discriminant = b * b - a * c
    moving = a > 0.0
    root = np.sqrt(np.maximum(discriminant, 0.0))
    entry = np.where(moving, (-b - root) / np.where(moving, a, 1.0), np.inf)
    leave = np.where(moving, (-b + root) / np.where(moving, a, 1.0), np.inf)
    inside = c <= 0.0
    reaches = moving & (discriminant >= 0.0) & (leave >= 0.0)
    times = np.where(inside, 0.0, np.where(reaches, np.maximum(entry, 0.0), np.inf))
    return float(np.min(times, initial=math.inf))


def search_escape(
    vehicle: VehicleModel,
    own: tuple[ArrayLike, float, float],
    goal: ArrayLike,
    intruders: tuple[ArrayLike, ArrayLike, ArrayLike],
    horizon: float,
    *,
    sensing_range: float = DEFAULT_SENSING_RANGE,
    family: EscapeFamily | None = None,
) -> Escape:
    """Search the manoeuvre family (see the module) for an escape from straight-line traffic.

    Parameters
    ----------
    vehicle : VehicleModel
        The own UAV's model (its autopilot, bank limit and roll dynamics fly every
        manoeuvre).
    own : (array_like, float, float)
        Start position ``(2,)`` [m], course [rad] and airspeed [m/s].
    goal : array_like, shape (2,)
        [m]; the own UAV stops at it (within the model's turn radius), as in the simulator.
    intruders : (array_like, array_like, array_like)
        Positions ``(M, 2)`` [m] at time 0, velocities ``(M, 2)`` [m/s] and protected radii
        ``(M,)`` [m].
    horizon : float
        How long the manoeuvres are flown [s] (the own UAV stops earlier at its goal).
    sensing_range : float
        [m], see :func:`detection_time`.
    family : EscapeFamily, optional
        The grid (default: :class:`EscapeFamily`).

    Returns
    -------
    Escape
    """
    family = family or EscapeFamily()
    if not (math.isfinite(horizon) and horizon > 0.0):
        raise ValueError(f"horizon must be finite and positive [s], got {horizon!r}")
    position, course, airspeed = own
    start = as_vectors(position, "own position")
    target = as_vectors(goal, "goal")
    body_position = as_vectors(intruders[0], "intruder positions").reshape(-1, 2)
    body_velocity = as_vectors(intruders[1], "intruder velocities").reshape(-1, 2)
    body_radius = np.asarray(intruders[2], dtype=np.float64).reshape(-1)
    velocity = airspeed * np.array([math.cos(course), math.sin(course)])
    if body_radius.size == 0:
        return Escape(True, math.inf, math.inf, 0.0, 0, 0.0, 0)
    detected = detection_time(start, velocity, body_position, body_velocity, sensing_range)
    if not math.isfinite(detected):
        detected = 0.0
    # the distance modifier plays no part in the time to CPA
    cpa = alerting_figures(start - body_position, velocity - body_velocity, 1.0).time_to_cpa
    last_start = min(max(float(np.max(cpa)), detected), horizon)
    starts = np.arange(detected, last_start + 0.5 * family.start_spacing, family.start_spacing)
    # the turn rate at the bank limit, V / R
    rate = airspeed / float(vehicle.turn_radius(airspeed))
    durations = np.array(family.heading_changes) / rate
    turns = [
        array.reshape(-1)
        for array in np.meshgrid(starts, np.array([1.0, -1.0]), durations, indexing="ij")
    ]
    # and level: straight until t0, then for the goal
    grid_start = np.concatenate((turns[0], starts))
    grid_direction = np.concatenate((turns[1], np.zeros(starts.size)))
    grid_duration = np.concatenate((turns[2], np.zeros(starts.size)))
    outcome = _fly(
        vehicle,
        (start, course, airspeed, target),
        (body_position, body_velocity, body_radius),
        (grid_start, grid_direction, grid_duration),
        (family.step, horizon),
    )
    best = int(np.argmax(outcome[1]))
    distance, ratio = outcome
    return Escape(
        avoidable=bool(ratio[best] >= 1.0),
        min_separation=float(distance[best]),
        min_separation_ratio=float(ratio[best]),
        start_time=float(grid_start[best]),
        direction=int(grid_direction[best]),
        duration=float(grid_duration[best]),
        candidates=int(grid_start.size),
    )


def _fly(
    vehicle: VehicleModel,
    own: tuple[FloatArray, float, float, FloatArray],
    bodies: tuple[FloatArray, FloatArray, FloatArray],
    grid: tuple[FloatArray, FloatArray, FloatArray],
    timing: tuple[float, float],
) -> tuple[FloatArray, FloatArray]:
    """Every manoeuvre of ``grid`` flown: the smallest separation [m] and the smallest
    separation over radius of each, over the intruders and the steps flown, each less
    the margin of the module docstring."""
    start, course, airspeed, goal = own
    body_position, body_velocity, body_radius = bodies
    turn_start, direction, duration = grid
    dt, horizon = timing
    count = turn_start.size
    # how far the curved path can lie from the line between two samples
    turn_radius = float(vehicle.turn_radius(airspeed))
    margin = airspeed**2 * dt**2 / (8.0 * turn_radius)
    state = vehicle.initial_state(
        np.broadcast_to(start, (count, 2)), np.full(count, course), np.full(count, airspeed)
    )
    arrival = turn_radius
    flying = np.ones(count, dtype=bool)
    closest = np.full(count, np.inf)
    ratio = np.full(count, np.inf)
    authority = np.ones(count)
    steps = math.ceil(horizon / dt - 1e-9)
    for step in range(steps):
        time = step * dt
        to_goal = goal - state.position
        toward_goal = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        turning = (time >= turn_start) & (time < turn_start + duration)
        command = np.where(
            time < turn_start,
            state.course,
            np.where(turning, state.course + direction * 0.5 * math.pi, toward_goal),
        )
        moved = vehicle.step(state, GuidanceCommand(command, authority), dt)
        before = state.position[:, None, :] - (body_position + time * body_velocity)[None]
        after = moved.position[:, None, :] - (body_position + (time + dt) * body_velocity)[None]
        distance, _ = closest_approach(before, after)
        distance = np.where(flying[:, None], distance - margin, np.inf)
        closest = np.minimum(closest, np.min(distance, axis=1))
        ratio = np.minimum(ratio, np.min(distance / body_radius[None], axis=1))
        arrived, _ = closest_approach(state.position - goal, moved.position - goal)
        flying = flying & (arrived > arrival)
        state = moved
        if not flying.any():
            break
    return closest, ratio
