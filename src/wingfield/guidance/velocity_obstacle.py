"""A sampled velocity-obstacle law: the course, at constant airspeed, that best balances
the way to the goal against the conflicts it would fly into.

A fixed-wing UAV keeps its airspeed, so its choice is a course alone. Each step the law
samples :attr:`VelocityObstacle.candidates` courses evenly around the course to the goal
and scores every one as if the UAV flew it straight from now, each other body keeping its
velocity (the velocity obstacle of Fiorini and Shiller, sampled as in the reciprocal
velocity obstacles of van den Berg et al., without the reciprocity: every body is taken
to hold its course):

- a body is in conflict with a course when, flown straight, the UAV would enter the body's
  disc of radius ``safety_factor * b`` within ``time_horizon``; one that is inside its
  disc already is in conflict with the courses that close on it and with none that open;
- a conflict that begins ``t`` seconds ahead costs ``avoidance_weight / max(t, dt)``:
  near conflicts cost much, those at the horizon little, and conflicts with several
  bodies add up;
- the way to the goal costs the angle between the course and the course to the goal
  [rad], and a change from the current course costs ``hold_weight`` times its angle.

The course of least cost is commanded with full authority. Candidates are taken in the
order 0, one step clockwise, one step anticlockwise, two steps clockwise, ... from the
course to the goal, and the first of equal costs wins: of two mirror-image choices, the
law turns right, as the rules of the air ask.

The law sees what the potential-field laws see (:class:`~wingfield.guidance.Observation`)
and keeps no memory: every quantity of the score is relative, so a rotated and shifted
scene gets the rotated command. It is a baseline to compare the field against; the
compiled engine has no twin of it (it flies on the numpy engine).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from wingfield.geometry import FloatArray, wrap_angle
from wingfield.guidance.protocol import GuidanceCommand, Observation, checked_observation
from wingfield.validation import check_fields, count, quantity

__all__ = ["NoMemory", "VelocityObstacle", "VelocityObstacleLaw", "candidate_offsets"]


class NoMemory(NamedTuple):
    """The memory of a law that keeps none (no arrays)."""


def candidate_offsets(candidates: int) -> FloatArray:
    """Course offsets from the course to the goal, in the order they are preferred [rad].

    ``0, -step, +step, -2 step, +2 step, ...`` with ``step = 2 pi / candidates`` (negative:
    clockwise, a right turn), and half a turn last when ``candidates`` is even.

    Examples
    --------
    >>> np.degrees(candidate_offsets(4)).round(6).tolist()
    [0.0, -90.0, 90.0, -180.0]
    """
    step = 2.0 * math.pi / candidates
    multiples = [0.0]
    for k in range(1, candidates // 2 + 1):
        multiples.append(-float(k))
        if len(multiples) < candidates:
            multiples.append(float(k))
    offsets: FloatArray = np.array(multiples[:candidates]) * step
    return offsets


def entry_time(offset: FloatArray, motion: FloatArray, radius: FloatArray) -> FloatArray:
    """When a point at ``offset`` moving at ``motion`` enters a disc of ``radius`` about
    the origin [s]: 0 when it is inside and closing, ``inf`` when it never enters
    (inside and opening, or passing clear, or still).

    Parameters
    ----------
    offset : ndarray, shape (..., 2)
        [m]
    motion : ndarray, shape (..., 2)
        [m/s]
    radius : ndarray, shape (...)
        [m], positive.

    Returns
    -------
    ndarray, shape (...)
    """
    closing = np.sum(offset * motion, axis=-1)  # negative while the distance shrinks
    speed_squared = np.sum(motion * motion, axis=-1)
    excess = np.sum(offset * offset, axis=-1) - radius * radius
    discriminant = closing * closing - speed_squared * excess
    moving = speed_squared > 0.0
    root = np.sqrt(np.maximum(discriminant, 0.0))
    time = np.where(moving, -(closing + root) / np.where(moving, speed_squared, 1.0), np.inf)
    outside = np.where((closing < 0.0) & (discriminant > 0.0), np.maximum(time, 0.0), np.inf)
    return np.where(excess < 0.0, np.where(closing < 0.0, 0.0, np.inf), outside)


@dataclass(frozen=True, kw_only=True)
class VelocityObstacle:
    """Parameters of the sampled velocity-obstacle law (see the module docstring).

    Parameters
    ----------
    time_horizon : float
        How far ahead a conflict counts [s].
    candidates : int
        Courses sampled around the course to the goal, at least 8 (72: every 5 degrees).
    safety_factor : float
        The disc of a conflict, in protected radii ``b`` of the body, at least 1.
    avoidance_weight : float
        Cost of a conflict one second ahead [rad s]: a conflict ``t`` seconds ahead costs
        this over ``t``.
    hold_weight : float
        Cost of a course change per radian, against chattering between near-equal courses.
    """

    time_horizon: float = quantity(20.0, unit="s", low=0.0, low_open=True)
    candidates: int = count(72, low=8)
    safety_factor: float = quantity(1.5, low=1.0)
    avoidance_weight: float = quantity(20.0, unit="rad s", low=0.0)
    hold_weight: float = quantity(0.3, low=0.0)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, kw_only=True)
class VelocityObstacleLaw:
    """The sampled velocity-obstacle law, registered as ``"velocity-obstacle"``.

    Parameters
    ----------
    avoidance : VelocityObstacle
    """

    avoidance: VelocityObstacle = field(default_factory=VelocityObstacle)

    @property
    def name(self) -> str:
        """``"velocity-obstacle"``."""
        return "velocity-obstacle"

    def initial_memory(self, shape: tuple[int, ...]) -> NoMemory:
        """The law keeps no memory."""
        return NoMemory()

    def costs(self, observation: Observation, dt: float) -> tuple[FloatArray, FloatArray]:
        """The candidate courses of each UAV and the cost of each.

        Returns
        -------
        course : ndarray, shape (..., C)
            [rad], in the order of :func:`candidate_offsets`.
        cost : ndarray, shape (..., C)
        """
        observation = checked_observation(observation)
        parameters = self.avoidance
        position = observation.position
        velocity = observation.velocity
        to_goal = observation.goal - position
        goal_course = np.arctan2(to_goal[..., 1], to_goal[..., 0])
        current = np.arctan2(velocity[..., 1], velocity[..., 0])
        speed = np.hypot(velocity[..., 0], velocity[..., 1])
        offsets = candidate_offsets(parameters.candidates)
        course = goal_course[..., None] + offsets
        cost = np.abs(offsets) + parameters.hold_weight * np.abs(
            wrap_angle(course - current[..., None])
        )
        # (..., C, 1, 2) candidate velocities against (..., 1, K, 2) bodies
        heading = np.stack((np.cos(course), np.sin(course)), axis=-1)
        own = (speed[..., None, None] * heading)[..., None, :]
        bodies = observation.body_position
        offset = (position[..., None, :] - bodies)[..., None, :, :]
        motion = own - observation.body_velocity[..., None, :, :]
        radius = parameters.safety_factor * observation.body_radius
        entry = entry_time(offset, motion, radius[..., None, :])
        counted = np.asarray(observation.body_mask, dtype=bool)[..., None, :]
        conflict = counted & (entry <= parameters.time_horizon)
        penalty = parameters.avoidance_weight / np.maximum(entry, dt)
        cost = cost + np.sum(np.where(conflict, penalty, 0.0), axis=-1)
        return np.broadcast_to(course, cost.shape), cost

    def command(
        self, observation: Observation, memory: NoMemory, dt: float
    ) -> tuple[GuidanceCommand, NoMemory]:
        """The candidate course of least cost, with full authority."""
        course, cost = self.costs(observation, dt)
        best = np.argmin(cost, axis=-1)
        chosen = np.take_along_axis(course, best[..., None], axis=-1)[..., 0]
        return GuidanceCommand(wrap_angle(chosen), np.ones_like(chosen)), memory

    @classmethod
    def build(cls, avoidance: VelocityObstacle) -> VelocityObstacleLaw:
        """The law of a registry entry's stage."""
        return cls(avoidance=avoidance)
