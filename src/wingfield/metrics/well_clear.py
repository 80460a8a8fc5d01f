"""Alerting and well-clear figures of a pair of bodies, with the conventions of DO-365 and
DAIDALUS, in the horizontal plane.

For an own UAV and another body, ``s`` is the position of the own UAV relative to the
other one and ``v`` its velocity relative to the other one (both ENU, [m] and [m/s]); both
fly straight from the moment of evaluation. Then:

- range ``r = |s|``; horizontal closure rate ``|v|``, the magnitude of the relative
  velocity (as DAIDALUS reports it, not the range rate);
- time to the closest point of approach ``t_cpa = max(-s.v / v.v, 0)``: zero once the
  CPA has passed (diverging), and zero without relative motion;
- distance at CPA ``d_cpa = |s + t_cpa v|``; the horizontal miss distance within a
  look-ahead ``T`` is ``|s + min(t_cpa, T) v|`` (the CPA may lie beyond the look-ahead);
- modified tau with the distance modifier ``DMOD``: ``tau_mod = (DMOD^2 - r^2) / (s.v)``
  while closing (``s.v < 0``) outside ``DMOD``; 0 within ``DMOD``; infinite when not
  closing (no alert by time);
- a loss of well clear (:class:`WellClearVolume`, DO-365's horizontal definition with
  ``HMD* = DMOD``): ``r <= DMOD``, or ``d_cpa <= DMOD`` and ``0 <= tau_mod <= tau_mod*``.

Every function takes arrays of any leading shape, with the vector on the trailing axis,
and returns finite figures for finite input (``tau_mod`` is ``inf`` when not closing, by
definition).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import BoolArray, FloatArray, as_vectors, norm

__all__ = [
    "DEFAULT_LOOKAHEAD",
    "DEFAULT_WELL_CLEAR_RADII",
    "AlertingFigures",
    "WellClearVolume",
    "alerting_figures",
    "first_loss_of_well_clear",
    "loses_well_clear",
]

#: The look-ahead of the horizontal miss distance [s].
DEFAULT_LOOKAHEAD = 60.0

#: The default well-clear distance, in protected radii: a cylinder four times the radius
#: a pair must keep (the ratio of the small-UAS well clear to its near mid-air collision
#: radius, 2000 ft to 500 ft), with no time threshold.
DEFAULT_WELL_CLEAR_RADII = 4.0

# below this squared relative speed [m^2/s^2] the bodies are taken as not moving apart
# or together: 1e-12 m/s
_STILL = 1e-24


@dataclass(frozen=True)
class WellClearVolume:
    """A horizontal well-clear volume: DO-365's, with ``HMD* = DMOD``.

    Parameters
    ----------
    distance : float
        ``DMOD`` [m]: the pair is not well clear within it, nor while its CPA lies within
        it and comes within ``tau_mod`` by modified tau.
    tau_mod : float
        ``tau_mod*`` [s], at least 0 (0: a plain cylinder of radius ``distance``).

    Raises
    ------
    ValueError
        For a distance not finite and positive, or a time threshold not finite and at
        least 0.
    """

    distance: float
    tau_mod: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.distance) and self.distance > 0.0):
            raise ValueError(f"distance must be finite and positive [m], got {self.distance!r}")
        if not (math.isfinite(self.tau_mod) and self.tau_mod >= 0.0):
            raise ValueError(f"tau_mod must be finite and at least 0 [s], got {self.tau_mod!r}")

    @classmethod
    def for_radius(cls, protected_radius: float) -> WellClearVolume:
        """The default volume of a pair that must keep ``protected_radius`` [m]:
        :data:`DEFAULT_WELL_CLEAR_RADII` radii, no time threshold."""
        return cls(DEFAULT_WELL_CLEAR_RADII * protected_radius)


class AlertingFigures(NamedTuple):
    """The alerting figures of pairs, arrays of their leading shape (see the module).

    Attributes
    ----------
    range : ndarray
        [m]
    time_to_cpa : ndarray
        [s], at least 0.
    distance_at_cpa : ndarray
        [m]
    horizontal_miss_distance : ndarray
        [m], within the look-ahead.
    tau_mod : ndarray
        [s]; ``inf`` when not closing.
    closure_rate : ndarray
        [m/s], the magnitude of the relative velocity.
    """

    range: FloatArray
    time_to_cpa: FloatArray
    distance_at_cpa: FloatArray
    horizontal_miss_distance: FloatArray
    tau_mod: FloatArray
    closure_rate: FloatArray


def _time_to_cpa(position: FloatArray, velocity: FloatArray) -> FloatArray:
    closing = -np.sum(position * velocity, axis=-1)
    speed_squared = np.sum(velocity * velocity, axis=-1)
    moving = speed_squared > _STILL
    time = np.where(moving, closing / np.where(moving, speed_squared, 1.0), 0.0)
    result: FloatArray = np.maximum(time, 0.0)
    return result


def _tau_mod(position: FloatArray, velocity: FloatArray, dmod: FloatArray) -> FloatArray:
    along = np.sum(position * velocity, axis=-1)
    range_squared = np.sum(position * position, axis=-1)
    closing = along < 0.0
    outside = range_squared > dmod * dmod
    tau = (dmod * dmod - range_squared) / np.where(closing, along, -1.0)
    result: FloatArray = np.where(closing, np.where(outside, tau, 0.0), np.inf)
    return result


def alerting_figures(
    relative_position: ArrayLike,
    relative_velocity: ArrayLike,
    dmod: ArrayLike,
    lookahead: float = DEFAULT_LOOKAHEAD,
) -> AlertingFigures:
    """The alerting figures of pairs flying straight (see the module for each definition).

    Parameters
    ----------
    relative_position, relative_velocity : array_like, shape (..., 2)
        The own UAV relative to the other body [m], [m/s].
    dmod : array_like, shape (...) or broadcastable
        The distance modifier of modified tau [m].
    lookahead : float
        The look-ahead of the horizontal miss distance [s].

    Returns
    -------
    AlertingFigures

    Examples
    --------
    Head-on at 30 m/s closing from 600 m, offset 40 m: the CPA in 20 s at 40 m.

    >>> figures = alerting_figures([[-600.0, 40.0]], [[30.0, 0.0]], dmod=120.0)
    >>> float(figures.time_to_cpa[0]), float(figures.distance_at_cpa[0])
    (20.0, 40.0)
    """
    position = as_vectors(relative_position, "relative_position")
    velocity = as_vectors(relative_velocity, "relative_velocity")
    position, velocity = np.broadcast_arrays(position, velocity)
    time = _time_to_cpa(position, velocity)
    horizon = np.minimum(time, lookahead)
    return AlertingFigures(
        range=norm(position),
        time_to_cpa=time,
        distance_at_cpa=norm(position + time[..., None] * velocity),
        horizontal_miss_distance=norm(position + horizon[..., None] * velocity),
        tau_mod=_tau_mod(position, velocity, np.asarray(dmod, dtype=np.float64)),
        closure_rate=norm(velocity),
    )


def loses_well_clear(
    relative_position: ArrayLike, relative_velocity: ArrayLike, volume: WellClearVolume
) -> BoolArray:
    """Whether pairs are not well clear of ``volume`` (see the module), shape (...).

    Examples
    --------
    >>> volume = WellClearVolume(distance=120.0, tau_mod=10.0)
    >>> loses_well_clear([[-400.0, 0.0], [-400.0, 0.0]], [[40.0, 0.0], [20.0, 0.0]], volume)
    array([ True, False])
    """
    figures = alerting_figures(relative_position, relative_velocity, volume.distance)
    within = figures.range <= volume.distance
    by_time = (figures.distance_at_cpa <= volume.distance) & (figures.tau_mod <= volume.tau_mod)
    result: BoolArray = within | by_time
    return result


def first_loss_of_well_clear(
    time: ArrayLike,
    relative_position: ArrayLike,
    relative_velocity: ArrayLike,
    volume: WellClearVolume,
) -> float:
    """The first sample time at which one pair is not well clear [s] (NaN: never).

    Parameters
    ----------
    time : array_like, shape (T,)
        [s]
    relative_position, relative_velocity : array_like, shape (T, 2)
        The own UAV relative to the other body at each sample [m], [m/s].
    volume : WellClearVolume
    """
    lost = loses_well_clear(relative_position, relative_velocity, volume)
    if not lost.any():
        return math.nan
    return float(np.asarray(time, dtype=np.float64)[int(np.argmax(lost))])
