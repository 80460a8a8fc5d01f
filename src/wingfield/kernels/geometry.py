"""The compiled twin of :mod:`wingfield.geometry`: the geometry of one step, on scalars.

:func:`segment_distance` is :func:`wingfield.geometry.closest_approach` (its distance),
:func:`arrival` the simulator's arrival test with :func:`wingfield.geometry.entry_fraction`.
"""

from __future__ import annotations

import math

from wingfield.kernels.arithmetic import kernel, vector_length

__all__ = ["arrival", "segment_distance"]


@kernel(inline=True)
def arrival(
    old_x: float,
    old_y: float,
    new_x: float,
    new_y: float,
    goal_x: float,
    goal_y: float,
    radius: float,
) -> tuple[bool, float]:
    """Whether the step's track comes within ``radius`` of the goal, and the entry fraction.

    :func:`wingfield.geometry.closest_approach` and :func:`wingfield.geometry.entry_fraction`.
    """
    start_x = old_x - goal_x
    start_y = old_y - goal_y
    motion_x = (new_x - goal_x) - start_x
    motion_y = (new_y - goal_y) - start_y
    length_squared = motion_x * motion_x + motion_y * motion_y
    fraction = 0.0
    if length_squared > 0.0:
        fraction = -(start_x * motion_x + start_y * motion_y) / length_squared
    fraction = min(1.0, max(0.0, fraction))
    closest = vector_length(start_x + fraction * motion_x, start_y + fraction * motion_y)
    arrived = closest <= radius
    move_x = new_x - old_x
    move_y = new_y - old_y
    a = move_x * move_x + move_y * move_y
    b = start_x * move_x + start_y * move_y
    c = start_x * start_x + start_y * start_y - radius * radius
    discriminant = max(b * b - a * c, 0.0)
    root = (-b - math.sqrt(discriminant)) / a if a > 0.0 else 0.0
    entry = 0.0 if c <= 0.0 else min(1.0, max(0.0, root))
    return arrived, entry


@kernel(inline=True)
def segment_distance(start_x: float, start_y: float, end_x: float, end_y: float) -> float:
    """Closest approach to the origin of a point moving linearly from start to end [m]."""
    motion_x = end_x - start_x
    motion_y = end_y - start_y
    length_squared = motion_x * motion_x + motion_y * motion_y
    fraction = 0.0
    if length_squared > 0.0:
        fraction = -(start_x * motion_x + start_y * motion_y) / length_squared
    fraction = min(1.0, max(0.0, fraction))
    return vector_length(start_x + fraction * motion_x, start_y + fraction * motion_y)
