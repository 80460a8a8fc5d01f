"""Recorded tracks: a non-cooperative body that replays where it was, sample by sample.

A :class:`RecordedTrack` is a time-sampled path (an imported encounter's intruder, for
example, :mod:`wingfield.io.encounter_file`). Between samples the body moves in a straight
line at constant speed (piecewise-linear interpolation in time), so a recorded turn is
flown as the chain of its samples, not as the straight line of its first velocity. Before
the first sample and after the last, it flies straight on at the velocity recorded there.

This is the one home of where a recorded body is at a given time;
:class:`~wingfield.sim.scenario.ObstacleSpec` holds one, and
:class:`~wingfield.sim.world.World` samples it once per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray

__all__ = ["RecordedTrack"]


@dataclass(frozen=True, eq=False)
class RecordedTrack:
    """A body's recorded positions at increasing times.

    Two tracks are equal only when they are the same object (their arrays are not
    compared).

    Parameters
    ----------
    time : ndarray, shape (S,)
        Sample times [s], strictly increasing; time zero is the start of the flight.
    position : ndarray, shape (S, 2)
        ENU positions [m] at those times.
    start_velocity, end_velocity : tuple of float
        ENU velocities [m/s] before the first sample and after the last (with one sample,
        the two must be equal).

    Raises
    ------
    ValueError
        For shapes that do not match, non-finite values, or times that do not increase.

    Examples
    --------
    >>> track = RecordedTrack(
    ...     time=np.array([0.0, 10.0, 20.0]),
    ...     position=np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]]),
    ...     start_velocity=(10.0, 0.0),
    ...     end_velocity=(0.0, 10.0),
    ... )
    >>> track.position_at([5.0, 15.0, 30.0]).tolist()
    [[50.0, 0.0], [100.0, 50.0], [100.0, 200.0]]
    >>> track.velocity_at([5.0, 15.0]).tolist()
    [[10.0, 0.0], [0.0, 10.0]]
    """

    time: FloatArray
    position: FloatArray
    start_velocity: tuple[float, float]
    end_velocity: tuple[float, float]

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=np.float64)
        position = np.asarray(self.position, dtype=np.float64)
        if time.ndim != 1 or time.size == 0:
            raise ValueError(f"time must be a non-empty 1-D array, got shape {time.shape}")
        if position.shape != (time.size, 2):
            raise ValueError(
                f"position must have shape ({time.size}, 2) to match time, got {position.shape}"
            )
        if not (np.all(np.isfinite(time)) and np.all(np.isfinite(position))):
            raise ValueError("time and position must be finite")
        if not np.all(np.isfinite(self.start_velocity + self.end_velocity)):
            raise ValueError("start_velocity and end_velocity must be finite")
        if time.size > 1 and not np.all(np.diff(time) > 0.0):
            raise ValueError("time must increase strictly")
        if time.size == 1 and self.start_velocity != self.end_velocity:
            raise ValueError("a track of one sample needs one velocity")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "position", position)

    def top_speed(self) -> float:
        """The largest speed along the track [m/s]: of its segments and its end velocities."""
        speeds = [math.hypot(*self.start_velocity), math.hypot(*self.end_velocity)]
        if self.time.size > 1:
            segment = np.diff(self.position, axis=0) / np.diff(self.time)[:, None]
            speeds.append(float(np.hypot(segment[:, 0], segment[:, 1]).max()))
        return max(speeds)

    def _segment(self, at: FloatArray) -> FloatArray:
        """Index of the segment ``[time[i], time[i + 1])`` holding each time, clipped."""
        index: FloatArray = np.clip(
            np.searchsorted(self.time, at, side="right") - 1, 0, max(self.time.size - 2, 0)
        )
        return index

    def position_at(self, time: ArrayLike) -> FloatArray:
        """Positions ``(..., 2)`` [m] at times ``(...)`` [s]."""
        at = np.asarray(time, dtype=np.float64)
        inside = np.stack(
            (
                np.interp(at, self.time, self.position[:, 0]),
                np.interp(at, self.time, self.position[:, 1]),
            ),
            axis=-1,
        )
        before = self.position[0] + np.multiply.outer(at - self.time[0], self.start_velocity)
        after = self.position[-1] + np.multiply.outer(at - self.time[-1], self.end_velocity)
        result: FloatArray = np.where(
            (at < self.time[0])[..., None],
            before,
            np.where((at > self.time[-1])[..., None], after, inside),
        )
        return result

    def velocity_at(self, time: ArrayLike) -> FloatArray:
        """Velocities ``(..., 2)`` [m/s] at times ``(...)`` [s]: that of the segment
        between the samples around each time (the one that starts there, at a sample),
        and the recorded end velocities outside the samples."""
        at = np.asarray(time, dtype=np.float64)
        start = np.broadcast_to(np.asarray(self.start_velocity), (*at.shape, 2))
        end = np.broadcast_to(np.asarray(self.end_velocity), (*at.shape, 2))
        if self.time.size == 1:
            return np.where((at < self.time[0])[..., None], start, end)
        index = self._segment(at).astype(np.intp)
        span = (self.time[index + 1] - self.time[index])[..., None]
        inside = (self.position[index + 1] - self.position[index]) / span
        result: FloatArray = np.where(
            (at < self.time[0])[..., None],
            start,
            np.where((at >= self.time[-1])[..., None], end, inside),
        )
        return result
